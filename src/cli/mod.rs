//! Command-line interface: raw flags (clap) -> validated inputs -> library calls -> files.

pub mod bench;
pub mod calibrate;
pub mod exit;
pub mod fgb;
pub mod files;
pub mod limits;
pub mod maps;
pub mod output;
pub mod serve;
pub mod stations;
pub mod sweep;

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, Parser, Subcommand, ValueEnum};

use trackplan::formats::{self, PlanFileOptions};
use trackplan::maps::{self as map_input, count};
use trackplan::pipeline::{self, PlanRequest, Prepared};
use trackplan::plan::{PathReport, Plan};
use trackplan::planner::{write_lp, write_lp_paper, Budget, Instance};
use trackplan::scenario::{self, Preset, RawScenario, Scenario, DEFAULT_SEED};
use trackplan::simulate::{simulate_plan, SimulationReport};

use files::{bad, create_folder, extension, read_text};
use limits::{Deadline, Work};
use output::{check_paths, write_stdout, Outputs};

/// Plans UAV flights that stay trackable over terrestrial wireless networks.
#[derive(Parser, Debug)]
#[command(name = "trackplan", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Most memory a command may use (e.g. 512M, 16G) [default: the memory available now, from
    /// /proc/meminfo]. A command whose estimate is larger is refused before it starts (exit code 3).
    #[arg(long, global = true, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The paper's illustration (Fig. 3-4): maps and plans at delta = 0.1 and 0.9, into a folder.
    Demo(DemoArgs),
    /// Print (or write) a complete, commented scenario file (from a file, a preset, or `paper` by
    /// default), optionally with stations read from a base-station file.
    Scenario(ScenarioCmd),
    /// Compute the loss map: one row per AU (CSV, or JSON by extension).
    Coverage(CoverageArgs),
    /// Plan the fastest path that meets delta, beside the shortest path.
    Plan(PlanArgs),
    /// The whole link budget at one point: every station (sector), the serving one, SINR, MCS, loss.
    Probe(ProbeArgs),
    /// Write the planning instance (JSON) and ILP models (CPLEX LP format).
    Export(ExportArgs),
    /// Run the experiments of Section 4 (Fig. 5 and 6): station counts x deltas x runs.
    Sweep(sweep::SweepArgs),
    /// Join the outputs of sharded sweeps into the files a single run would have written.
    Merge(sweep::MergeArgs),
    /// Fit the cellular model's path-loss offset and shadowing to a measurement log (drone or
    /// drive-test): a fitted scenario, a report and a residual map out.
    Calibrate(calibrate::CalibrateArgs),
    /// Measure the speed targets (coverage maps, planner, sweep) and print the figures.
    Bench(bench::BenchArgs),
    /// Plan interactively in the browser: a local web page and a JSON API (127.0.0.1 by default).
    Serve(serve::ServeArgs),
}

/// Where a scenario comes from: a TOML file or a built-in preset.
#[derive(Args, Debug, Clone)]
pub struct ScenarioInput {
    /// Scenario file (TOML); see `trackplan scenario` for a complete example.
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario instead of a file.
    #[arg(long, value_parser = preset_parser(), conflicts_with = "scenario")]
    pub preset: Option<Preset>,
    /// Number of randomly placed stations (with --preset) [default: 25].
    #[arg(long, requires = "preset")]
    pub bs: Option<usize>,
    /// Seed of the random station layout (with --preset) [default: 7].
    #[arg(long, requires = "preset")]
    pub seed: Option<u64>,
}

impl ScenarioInput {
    /// The raw scenario (for commands that change it before validation).
    pub fn raw(&self) -> Result<RawScenario> {
        match (&self.scenario, self.preset) {
            (Some(path), _) => RawScenario::from_toml(&read_text(path)?)
                .map_err(|e| bad(format!("{}: {e}", path.display()))),
            (None, Some(preset)) => RawScenario::preset_with(preset, self.bs, self.seed)
                .map_err(|e| bad(format!("--{e}"))),
            (None, None) => Err(bad("give a scenario file or --preset paper|demo")),
        }
    }

    /// The validated scenario.
    pub fn load(&self) -> Result<Scenario> {
        let raw = self.raw()?;
        let what = match &self.scenario {
            Some(p) => p.display().to_string(),
            None => format!("preset {}", raw.name),
        };
        let scenario = raw.validate().map_err(|e| bad(format!("{what}: {e}")))?;
        self.attach_terrain(scenario)
    }

    /// Reads the elevation model that `[terrain]` names (relative to the scenario file's folder)
    /// and attaches it to the scenario.
    fn attach_terrain(&self, scenario: Scenario) -> Result<Scenario> {
        let (Some(spec), Some(plane)) = (scenario.terrain_spec(), scenario.plane()) else {
            return Ok(scenario);
        };
        let dem = Path::new(&spec.dem);
        let path = match self.scenario.as_deref().and_then(Path::parent) {
            Some(dir) if dem.is_relative() => dir.join(dem),
            _ => dem.to_path_buf(),
        };
        let bytes = files::read_bytes(&path)?;
        let area = scenario.area();
        let terrain = trackplan::terrain::Terrain::from_geotiff(
            &path.display().to_string(),
            &bytes,
            plane,
            area.width_m,
            area.height_m,
            scenario.terrain_extent(TERRAIN_MARGIN_M),
        )
        .map_err(|e| bad(format!("terrain.dem: {e}")))?;
        scenario
            .with_terrain(terrain)
            .map_err(|e| bad(format!("terrain.dem: {e}")))
    }
}

/// Margin of the elevation model's obstruction surface around the area and the stations, m.
const TERRAIN_MARGIN_M: f64 = 200.0;

/// `--preset NAME`: the library's presets, with their descriptions in `--help`.
fn preset_parser() -> impl clap::builder::TypedValueParser<Value = Preset> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(Preset::ALL.map(|p| PossibleValue::new(p.name()).help(p.about())))
        .try_map(|name| name.parse::<Preset>())
}

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "trackplan-demo")]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct ScenarioCmd {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Write to this file instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub stations: stations::StationFileArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MapValue {
    /// SINR in dB (AUs without a link in grey).
    Sinr,
    /// Packet loss P_i.
    Loss,
}

impl From<MapValue> for map_input::MapValue {
    fn from(v: MapValue) -> Self {
        match v {
            MapValue::Sinr => map_input::MapValue::Sinr,
            MapValue::Loss => map_input::MapValue::Loss,
        }
    }
}

#[derive(Args, Debug)]
pub struct CoverageArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Output file: .csv or .json, .geojson or .fgb (FlatGeobuf) hexagons in WGS84 (needs a
    /// geographic origin), or .tif (a GeoTIFF with a loss and a SINR band per altitude: EPSG:4326
    /// with a geographic origin, else the area's metres).
    #[arg(long)]
    pub out: PathBuf,
    /// Pixel size of a .tif output, m [default: half the AU radius].
    #[arg(long, value_name = "M")]
    pub pixel_m: Option<f64>,
    /// Also write the stations as a GeoJSON point layer (needs a geographic origin).
    #[arg(long, value_name = "FILE.geojson")]
    pub stations: Option<PathBuf>,
    /// Geographic origin (the area's south-west corner) for GeoJSON layers, if the scenario has none.
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// Also draw the map: .png or .svg.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// What the map shows.
    #[arg(long, value_enum, default_value = "sinr")]
    pub map_value: MapValue,
    /// Fly at this altitude instead of the scenario's, m.
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub altitude: Option<f64>,
    /// Indent the GeoJSON layers (compact by default).
    #[arg(long)]
    pub pretty: bool,
}

#[derive(Args, Debug)]
pub struct ProbeArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// The point: X,Y in metres on the area's plane, or X,Y,Z with the altitude.
    #[arg(long, value_name = "X,Y[,Z]", allow_hyphen_values = true)]
    pub at: String,
    /// Fly at this altitude instead of the scenario's, m (or give it as the third value of --at).
    #[arg(long, value_name = "Z", allow_hyphen_values = true)]
    pub altitude: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Default time budget of `plan`: a minute.
pub const DEFAULT_PLAN_BUDGET_MS: u64 = 60_000;
/// Default label budget of `sweep` and `bench`: deterministic, a few seconds of search.
pub const DEFAULT_SWEEP_BUDGET_LABELS: u64 = 20_000_000;

#[derive(Args, Debug)]
pub struct BudgetArgs {
    /// Stop the exact search after this many milliseconds (the best path and a proven bound are kept)
    /// [default: 60000 for `plan`, none for `sweep`]. 0: no time limit.
    #[arg(long)]
    pub budget_ms: Option<u64>,
    /// Stop the exact search after this many labels (deterministic, unlike a time budget)
    /// [default: none for `plan`, 20000000 for `sweep`]. 0: no label limit.
    #[arg(long)]
    pub budget_labels: Option<u64>,
}

impl BudgetArgs {
    /// The budget, with `default` for what the flags leave unset; 0 means unlimited.
    pub fn budget_or(&self, default: Budget) -> Budget {
        let pick = |flag: Option<u64>, def: Option<u64>| match flag {
            Some(0) => None,
            Some(v) => Some(v),
            None => def,
        };
        Budget {
            time_ms: pick(self.budget_ms, default.time_ms),
            max_labels: pick(self.budget_labels, default.max_labels),
            ..Budget::default()
        }
    }
}

/// The budget of `plan` when no flag is given.
pub fn default_plan_budget() -> Budget {
    Budget {
        time_ms: Some(DEFAULT_PLAN_BUDGET_MS),
        max_labels: None,
        ..Budget::default()
    }
}

/// The budget of `sweep` and `bench` when no flag is given.
pub fn default_sweep_budget() -> Budget {
    Budget {
        time_ms: None,
        max_labels: Some(DEFAULT_SWEEP_BUDGET_LABELS),
        ..Budget::default()
    }
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Plan on a planning instance (JSON, from `trackplan export --instance`) instead of a scenario.
    #[arg(long, conflicts_with_all = ["scenario", "preset"])]
    pub instance: Option<PathBuf>,
    /// Required delivery ratio, in (0, 1] (overrides the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<f64>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Write the plan as JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the map with both paths: .png or .svg.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// What the map shows.
    #[arg(long, value_enum, default_value = "sinr")]
    pub map_value: MapValue,
    /// Draw the profile along the planned path (altitude, loss, battery against distance): .png or .svg.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Write the planned path as a mission: .plan (QGroundControl), .waypoints (Mission Planner),
    /// .kml or .geojson.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// Geographic origin (the area's south-west corner) for --export, if the scenario has none.
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// Autopilot of the mission file (`.plan` firmwareType).
    #[arg(long, value_enum, default_value = "px4")]
    pub firmware: FirmwareArg,
    /// Airframe of the mission file (`.plan` vehicleType; take-off and landing commands).
    #[arg(long, value_enum, default_value = "multirotor")]
    pub vehicle: VehicleArg,
    /// How the mission ends: land at D, or return to launch.
    #[arg(long, value_enum, default_value = "land")]
    pub end: EndArg,
    /// Glide slope of a fixed-wing landing approach, degrees in (0, 45] (PX4's FW_LND_ANG).
    #[arg(long, value_name = "DEG", default_value_t = trackplan::geo::DEFAULT_LANDING_SLOPE_DEG, allow_hyphen_values = true)]
    pub landing_slope: f64,
    /// Fly the planned path N times and compare the simulated delivery ratio with the analytic one.
    #[arg(long, value_name = "N")]
    pub simulate: Option<u64>,
    /// Seed of the simulation [default: the scenario's seed].
    #[arg(long)]
    pub sim_seed: Option<u64>,
    /// Leave stats.solve_ms out of the JSON (null), so that the file is reproducible byte for byte.
    #[arg(long)]
    pub no_timing: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FirmwareArg {
    /// PX4 (MAV_AUTOPILOT 12).
    Px4,
    /// ArduPilot (MAV_AUTOPILOT 3).
    Ardupilot,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum VehicleArg {
    /// A multirotor (MAV_TYPE 2).
    Multirotor,
    /// A fixed wing (MAV_TYPE 1).
    FixedWing,
    /// A VTOL quad-plane (MAV_TYPE 22).
    Vtol,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EndArg {
    /// Land at D.
    Land,
    /// Return to launch (O) and land there.
    Rtl,
}

impl PlanArgs {
    fn mission_options(&self) -> trackplan::geo::MissionOptions {
        use trackplan::geo::{Firmware, MissionEnd, MissionOptions, Vehicle};
        MissionOptions {
            firmware: match self.firmware {
                FirmwareArg::Px4 => Firmware::Px4,
                FirmwareArg::Ardupilot => Firmware::ArduPilot,
            },
            vehicle: match self.vehicle {
                VehicleArg::Multirotor => Vehicle::Multirotor,
                VehicleArg::FixedWing => Vehicle::FixedWing,
                VehicleArg::Vtol => Vehicle::Vtol,
            },
            end: match self.end {
                EndArg::Land => MissionEnd::Land,
                EndArg::Rtl => MissionEnd::ReturnToLaunch,
            },
            landing_slope_deg: self.landing_slope,
            ..MissionOptions::default()
        }
    }
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// Required delivery ratio, in (0, 1] (overrides the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<f64>,
    /// Write the planning instance (JSON): nodes, moves, o, d, delta.
    #[arg(long)]
    pub instance: Option<PathBuf>,
    /// Write the correct ILP (Miller-Tucker-Zemlin subtour elimination), CPLEX LP format.
    #[arg(long)]
    pub lp: Option<PathBuf>,
    /// Write the ILP exactly as printed in the paper (eq. 1a-1g), which admits subtours.
    #[arg(long)]
    pub lp_paper: Option<PathBuf>,
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    let max_memory = cli
        .max_memory
        .as_deref()
        .map(limits::parse_size)
        .transpose()?;
    match cli.command {
        Command::Demo(a) => demo(&a),
        Command::Scenario(a) => scenario_cmd(&a),
        Command::Coverage(a) => coverage(&a, max_memory),
        Command::Plan(a) => plan(&a, max_memory),
        Command::Probe(a) => probe(&a),
        Command::Export(a) => export(&a, max_memory),
        Command::Sweep(a) => sweep::sweep(&a),
        Command::Merge(a) => sweep::merge(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Bench(a) => bench::bench(&a),
        Command::Serve(a) => serve::serve(&a),
    }
}

fn check_delta(delta: f64) -> Result<f64> {
    scenario::check_delta("--delta", delta).map_err(bad)
}

fn scenario_cmd(a: &ScenarioCmd) -> Result<()> {
    // Without a scenario or a preset, the base is the `paper` preset (Table 1).
    let mut input = a.input.clone();
    if input.scenario.is_none() && input.preset.is_none() {
        input.preset = Some(Preset::Paper);
    }
    let outputs: Vec<(&str, &Path)> = a.out.iter().map(|p| ("--out", p.as_path())).collect();
    check_paths(
        &outputs,
        &inputs_of(
            &a.input,
            a.stations.bs_file.as_deref().map(|p| ("--bs-file", p)),
        ),
    )?;
    let mut raw = input.raw()?;
    let mut notes = Vec::new();
    if a.stations.bs_file.is_some() {
        notes = stations::apply_station_file(&a.stations, &mut raw)?;
    } else if a.stations.origin.is_some() || a.stations.size.is_some() {
        stations::apply_origin_and_size(&a.stations, &mut raw)?;
    }
    let what = match (&a.input.scenario, &a.stations.bs_file) {
        (_, Some(f)) => format!("scenario with stations from {}", f.display()),
        (Some(p), None) => p.display().to_string(),
        (None, None) => format!("preset {}", raw.name),
    };
    let sc = raw.validate().map_err(|e| bad(format!("{what}: {e}")))?;
    let text = scenario::to_toml(&sc);
    for n in notes {
        eprintln!("{n}");
    }
    match &a.out {
        Some(path) => output::write_atomic(path, text.as_bytes()),
        None => write_stdout(text.as_bytes()),
    }
}

/// The input files of a command (for [`check_paths`]).
fn inputs_of<'a>(
    input: &'a ScenarioInput,
    extra: Option<(&'static str, &'a Path)>,
) -> Vec<(&'static str, &'a Path)> {
    let mut v: Vec<(&'static str, &'a Path)> = Vec::new();
    if let Some(p) = &input.scenario {
        v.push(("SCENARIO.toml", p.as_path()));
    }
    v.extend(extra);
    v
}

/// Refuses a scenario if `work` would need more memory than allowed.
fn check_scenario_memory(
    sc: &Scenario,
    what: &str,
    work: Work,
    max_memory: Option<u64>,
) -> Result<()> {
    let fl = sc.flight();
    let est = limits::estimate_flight(
        limits::au_count(sc),
        fl.altitudes_m.len() as u64,
        fl.speeds_m_per_s.len() as u64,
        work,
    );
    limits::check_memory(what, &est, max_memory)
}

/// Loads the scenario and refuses it if `work` would need more memory than allowed.
fn load_within_memory(
    input: &ScenarioInput,
    what: &str,
    work: Work,
    max_memory: Option<u64>,
) -> Result<Scenario> {
    let sc = input.load()?;
    check_scenario_memory(&sc, what, work, max_memory)?;
    Ok(sc)
}

fn coverage(a: &CoverageArgs, max_memory: Option<u64>) -> Result<()> {
    // A device or FIFO (`--out /dev/stdout`) has no extension: CSV.
    let ext = match extension(&a.out) {
        e if e.is_empty() && output::is_stream(&a.out) => "csv".to_string(),
        e => e,
    };
    let ext = if ext == "tiff" {
        "tif".to_string()
    } else {
        ext
    };
    if !["csv", "json", "geojson", "fgb", "tif"].contains(&ext.as_str()) {
        return Err(bad(format!(
            "--out {}: use a .csv, .json, .geojson, .fgb (FlatGeobuf) or .tif (GeoTIFF) file",
            a.out.display()
        )));
    }
    if a.pixel_m.is_some() && ext != "tif" {
        return Err(bad("--pixel-m: only for a .tif --out"));
    }
    if let Some(p) = a.pixel_m {
        if !(p > 0.0 && p.is_finite()) {
            return Err(bad(format!(
                "--pixel-m {p}: use a positive number of metres"
            )));
        }
    }
    if a.stations
        .as_deref()
        .is_some_and(|p| extension(p) != "geojson")
    {
        return Err(bad(
            "--stations: the stations layer is GeoJSON; use a .geojson file",
        ));
    }
    let map_format = a.map.as_deref().map(maps::format_of).transpose()?;
    let mut outputs = vec![("--out", a.out.as_path())];
    outputs.extend(a.map.iter().map(|p| ("--map", p.as_path())));
    outputs.extend(a.stations.iter().map(|p| ("--stations", p.as_path())));
    check_paths(&outputs, &inputs_of(&a.input, None))?;
    let svg = map_format == Some(maps::SVG);
    let work = Work {
        coverage: true,
        text_bytes_per_au: limits::coverage_text_per_au(&ext)
            + if svg { limits::SVG_TEXT_PER_AU } else { 0 },
        ..Work::default()
    };
    let mut scenario = load_within_memory(&a.input, "coverage", work, max_memory)?;
    if let Some(z) = a.altitude {
        scenario = scenario.with_altitude(z).map_err(bad)?;
    }
    let prepared = Prepared::new(scenario);
    let out_layer = ext == "geojson" || ext == "fgb";
    let needs_plane = out_layer || a.stations.is_some();
    let plane = if ext == "tif" && !needs_plane {
        // A GeoTIFF is in WGS84 when a frame is known, else in the area's metres.
        match a.origin.as_deref() {
            Some(_) => Some(plane_of(
                a.origin.as_deref(),
                prepared.scenario(),
                "--out .tif",
            )?),
            None => prepared.scenario().plane(),
        }
    } else if needs_plane {
        let what = match (out_layer, a.stations.is_some()) {
            (true, true) => format!("--out .{ext} and --stations"),
            (true, false) => format!("--out .{ext}"),
            _ => "--stations".to_string(),
        };
        Some(plane_of(a.origin.as_deref(), prepared.scenario(), &what)?)
    } else {
        None
    };
    let layers: Vec<(f64, &trackplan::coverage::CoverageMap)> = match a.altitude {
        Some(z) => vec![(z, prepared.coverage())],
        None => prepared.layers().collect(),
    };
    let bytes = match (ext.as_str(), &plane) {
        ("tif", plane) => {
            let pixel_m = a
                .pixel_m
                .unwrap_or(prepared.scenario().area().au_radius_m / 2.0);
            formats::coverage_geotiff(&layers, prepared.grid(), plane.as_ref(), pixel_m)
                .map_err(|e| bad(format!("--out {}: {e}", a.out.display())))?
        }
        ("fgb", Some(plane)) => {
            let layer =
                trackplan::missions::coverage_layer(&prepared, plane, false).map_err(bad)?;
            fgb::geojson_to_fgb(&layer)?
        }
        ("json", _) => formats::coverage_json(prepared.coverage()).into_bytes(),
        ("geojson", Some(plane)) => trackplan::missions::coverage_layer(&prepared, plane, a.pretty)
            .map_err(bad)?
            .into_bytes(),
        // A flight with several layers: every layer, with an altitude_m column (unless --altitude
        // picked one).
        _ if a.altitude.is_none() => formats::coverage_csv_layers(&layers).into_bytes(),
        _ => formats::coverage_csv(prepared.coverage()).into_bytes(),
    };
    let mut outputs = Outputs::default();
    outputs.add(&a.out, bytes);
    if let (Some(path), Some(plane)) = (&a.stations, &plane) {
        let layer = trackplan::missions::stations_layer(&prepared, plane, a.pretty).map_err(bad)?;
        outputs.add(path, layer.into_bytes());
    }
    if let (Some(path), Some(format)) = (&a.map, map_format) {
        let map = map_input::coverage_map(&prepared, a.map_value.into(), None);
        outputs.add(path, maps::render(&map, format)?);
    }
    outputs.write()?;
    let s = prepared.coverage().summary();
    eprintln!(
        "{} AUs, {:.1}% with a link, mean loss {:.4}, SINR {:.1} to {:.1} dB ({}, seed {})",
        s.aus,
        100.0 * s.linked_share,
        s.mean_p_loss,
        s.min_sinr_db,
        s.max_sinr_db,
        count(prepared.scenario().stations().len(), "station"),
        prepared.scenario().seed()
    );
    Ok(())
}

/// The geographic frame for `what`: `--origin LAT,LON` if given, else the scenario's `[geo]` table.
fn plane_of(
    origin: Option<&str>,
    scenario: &Scenario,
    what: &str,
) -> Result<trackplan::geo::LocalTangentPlane> {
    match (origin, scenario.plane()) {
        (Some(text), _) => {
            let (lat, lon) =
                trackplan::geo::parse_lat_lon(text).map_err(|e| bad(format!("--origin: {e}")))?;
            trackplan::geo::LocalTangentPlane::new(lat, lon, 0.0)
                .map_err(|e| bad(format!("--origin: {e}")))
        }
        (None, Some(plane)) => Ok(plane),
        (None, None) => Err(bad(format!(
            "{what} needs a geographic origin: a [geo] table in the scenario or --origin LAT,LON"
        ))),
    }
}

/// What `plan` plans on.
enum Source {
    Scenario(Box<Prepared>),
    Instance(Box<Instance>),
}

fn load_instance(path: &Path) -> Result<Instance> {
    trackplan::instance_file::parse(&read_text(path)?)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Most simulated position messages of one `plan --simulate` (flights times messages per flight):
/// about 10 s of work on one core.
pub const MAX_SIMULATED_MESSAGES: f64 = 1.0e9;

/// Estimated memory of planning on an instance file of `bytes` bytes: the text, the parsed
/// instance (no larger than its text) and the planner's graph and tables (about as large again).
fn instance_file_estimate(bytes: u64) -> limits::Estimate {
    // An instance file holds about INSTANCE_TEXT_PER_AU bytes per node.
    let nodes = bytes / limits::INSTANCE_TEXT_PER_AU + 1;
    let mut est = limits::estimate(
        nodes,
        Work {
            plan: true,
            ..Work::default()
        },
    );
    est.parts
        .push(("instance text and parsed instance", bytes * 2));
    est
}

fn plan(a: &PlanArgs, max_memory: Option<u64>) -> Result<()> {
    let budget = a.budget.budget_or(default_plan_budget());
    // Every phase counts against the time budget, reading and the loss map included.
    let deadline = Deadline::new(budget.time_ms);
    let map_format = a.map.as_deref().map(maps::format_of).transpose()?;
    let export_format = a
        .export
        .as_deref()
        .map(|p| trackplan::geo::MissionFormat::from_path(p).map_err(bad))
        .transpose()?;
    if a.out
        .as_deref()
        .is_some_and(|p| extension(p) != "json" && !output::is_stream(p))
    {
        return Err(bad("--out: the plan is written as JSON; use a .json file"));
    }
    if a.export.is_some() && a.instance.is_some() {
        return Err(bad(
            "--export needs a scenario (for the altitude and the origin), not --instance",
        ));
    }
    let slope = a.landing_slope;
    if !(slope > 0.0 && slope <= 45.0) {
        return Err(bad(format!(
            "--landing-slope: landing_slope_deg {slope} must be in (0, 45] degrees"
        )));
    }
    if let Some(n) = a
        .simulate
        .filter(|&n| n == 0 || n > trackplan::simulate::MAX_FLIGHTS)
    {
        return Err(bad(format!(
            "--simulate: give 1 to {} flights, got {n}",
            trackplan::simulate::MAX_FLIGHTS
        )));
    }
    if a.origin.is_some() && a.export.is_none() {
        return Err(bad("--origin is only used with --export"));
    }
    if let Some(d) = a.delta {
        check_delta(d)?;
    }
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    outputs.extend(a.out.iter().map(|p| ("--out", p.as_path())));
    outputs.extend(a.map.iter().map(|p| ("--map", p.as_path())));
    outputs.extend(a.profile.iter().map(|p| ("--profile", p.as_path())));
    outputs.extend(a.export.iter().map(|p| ("--export", p.as_path())));
    check_paths(
        &outputs,
        &inputs_of(&a.input, a.instance.as_deref().map(|p| ("--instance", p))),
    )?;
    let delta = a.delta.map(check_delta).transpose()?;
    let (source, plan) = match &a.instance {
        Some(path) => {
            if let Ok(m) = std::fs::metadata(path) {
                limits::check_memory("plan", &instance_file_estimate(m.len()), max_memory)?;
            }
            let mut instance = load_instance(path)?;
            if let Some(d) = delta {
                instance.delta = d;
            }
            if instance.o == instance.d {
                return Err(bad(format!(
                    "the origin and the destination are the same node ({}): there is nothing to plan",
                    instance.o
                )));
            }
            let solver_budget = Budget {
                time_ms: deadline.remaining_ms(),
                ..budget
            };
            let plan = pipeline::plan_instance(&instance, &solver_budget).map_err(bad)?;
            (Source::Instance(Box::new(instance)), plan)
        }
        None => {
            let svg = map_format == Some(maps::SVG);
            let work = Work {
                coverage: true,
                instance: true,
                plan: true,
                text_bytes_per_au: if svg { limits::SVG_TEXT_PER_AU } else { 0 },
            };
            let sc = load_within_memory(&a.input, "plan", work, max_memory)?;
            let prepared = match deadline.at() {
                Some(at) => Prepared::new_until(sc, at)
                    .ok_or_else(|| deadline.ran_out("computing the loss map"))?,
                None => Prepared::new(sc),
            };
            if deadline.passed() {
                return Err(deadline.ran_out("computing the loss map"));
            }
            let mut request = PlanRequest::new().with_budget(Budget {
                time_ms: deadline.remaining_ms(),
                ..budget
            });
            if let Some(d) = delta {
                request = request.with_delta(d).map_err(bad)?;
            }
            let plan = prepared.plan(&request).map_err(bad)?;
            (Source::Scenario(Box::new(prepared)), plan)
        }
    };
    let simulation = match (a.simulate, plan.planned()) {
        (Some(flights), Some(planned)) => {
            // An instance file records no message period: one message a second is assumed.
            let period_s = match &source {
                Source::Scenario(p) => p.scenario().uav().message_period_s,
                Source::Instance(_) => 1.0,
            };
            let seed = a.sim_seed.or(plan.seed()).unwrap_or(DEFAULT_SEED);
            let per_flight = planned.delay_s / period_s + 1.0;
            if flights as f64 * per_flight > MAX_SIMULATED_MESSAGES {
                return Err(bad(format!(
                    "--simulate {flights}: {flights} flights of about {per_flight:.0} position messages each \
                     are more than the {MAX_SIMULATED_MESSAGES:.0e} simulated messages allowed; give at most {} flights",
                    ((MAX_SIMULATED_MESSAGES / per_flight).floor() as u64).max(1)
                )));
            }
            simulate_plan(planned, period_s, flights, seed)
        }
        _ => None,
    };
    let mut outputs = Outputs::default();
    let mut legs = None;
    let mut notes = Vec::new();
    if let (Some(path), Some(format)) = (&a.export, export_format) {
        let Source::Scenario(p) = &source else {
            return Err(bad(
                "--export needs a scenario (for the altitude and the origin), not --instance",
            ));
        };
        let plane = plane_of(a.origin.as_deref(), p.scenario(), "--export")?;
        let Some(planned) = plan.planned().filter(|p| !p.path.is_empty()) else {
            return Err(bad("--export: there is no planned path to export"));
        };
        let name = format!("trackplan {} delta {}", p.scenario().name(), plan.delta());
        let file = trackplan::missions::mission_file(
            p,
            planned,
            &plane,
            format,
            a.mission_options(),
            name,
        )
        .map_err(|e| bad(format!("--export: {e}")))?;
        legs = Some(file.legs);
        notes = file.notes;
        if a.origin.is_some() {
            notes.push(format!(
                "home at {} m above mean sea level: --origin gives no ground altitude ([geo] ground_alt_m does)",
                plane.origin_alt_m()
            ));
        }
        outputs.add(path, file.text.into_bytes());
    }
    if let Some(path) = &a.out {
        let options = PlanFileOptions {
            timing: !a.no_timing,
            scenario: match &source {
                Source::Scenario(p) => Some(p.scenario().name()),
                Source::Instance(_) => None,
            },
            simulation: simulation.as_ref(),
            legs: legs.as_ref(),
        };
        outputs.add(path, formats::plan_file_json(&plan, &options).into_bytes());
    }
    if let Some(path) = &a.profile {
        let format = maps::format_of(path)?;
        let Source::Scenario(p) = &source else {
            return Err(bad("--profile needs a scenario, not --instance"));
        };
        let Some(profile) = map_input::profile(p, &plan) else {
            return Err(bad("--profile: there is no planned path to draw"));
        };
        outputs.add(
            path,
            trackplan::render::render_profile(&profile, format, 900, 560)?,
        );
    }
    if let (Some(path), Some(format)) = (&a.map, map_format) {
        let map = match &source {
            Source::Scenario(p) => map_input::coverage_map(p, a.map_value.into(), Some(&plan)),
            Source::Instance(instance) => map_input::instance_map(instance, Some(&plan)),
        };
        outputs.add(path, maps::render(&map, format)?);
    }
    outputs.write()?;
    print_plan_summary(&plan, a.simulate.is_some(), simulation.as_ref());
    if let Some(l) = &legs {
        eprintln!(
            "  mission: {} waypoints, {} legs ({:.1} to {:.1} m, acceptance radius {:.1} m); flown {:.1} m, {:.1} s, delivery {:.4} (planned {:.1} m, {:.1} s, {:.4})",
            l.flown.waypoints,
            l.flown.legs,
            l.flown.shortest_leg_m,
            l.flown.longest_leg_m,
            l.acceptance_radius_m,
            l.flown.length_m,
            l.flown.time_s,
            l.flown.delivery_ratio,
            l.planned.length_m,
            l.planned.time_s,
            l.planned.delivery_ratio
        );
    }
    for n in &notes {
        eprintln!("  mission: {n}");
    }
    Ok(())
}

fn print_plan_summary(plan: &Plan, simulated: bool, simulation: Option<&SimulationReport>) {
    let line = |name: &str, p: &PathReport| {
        eprintln!(
            "  {name:<9} {:>5} hops {:>9.1} m {:>8.1} s  delivery {:.4}",
            p.hops, p.length_m, p.delay_s, p.delivery_ratio
        );
        if let Some(f) = p.flight {
            eprintln!(
                "  {:<9} energy {:.1} kJ{}, longest gap {:.1} s",
                "",
                f.energy_j / 1000.0,
                f.battery_left_wh
                    .map(|wh| format!(", battery left {wh:.1} Wh"))
                    .unwrap_or_default(),
                f.longest_gap_s
            );
        }
    };
    eprintln!(
        "status: {}{} (delta = {})",
        plan.status(),
        plan.reason().map(|r| format!(": {r}")).unwrap_or_default(),
        plan.delta()
    );
    if plan.status() == trackplan::plan::PlanStatus::Budget && plan.planned().is_some() {
        eprintln!(
            "  {}; the most delivering of the least-time paths is not proven",
            if plan.least_time_proven() {
                "the planned path's time is proven least"
            } else {
                "the planned path's time is not proven least"
            }
        );
    }
    if let Some(s) = plan.shortest() {
        line("shortest", s);
    }
    if let Some(p) = plan.planned() {
        line("planned", p);
    }
    if plan.is_flight() {
        if let Some(lb) = plan.lower_bound_s() {
            eprintln!("  lower bound: {lb:.1} s");
        }
    } else if let Some(lb) = plan.lower_bound_hops() {
        eprintln!("  lower bound: {lb} hops");
    }
    if simulated && simulation.is_none() && plan.planned().is_some_and(|p| p.hops == 0) {
        eprintln!("  simulation: the path has no move, so no message to simulate");
    }
    if let Some(sim) = simulation {
        eprintln!(
            "  simulated delivery {:.4} (95% interval {:.4} to {:.4}) over {} flights, seed {}",
            sim.delivery_ratio, sim.ci95.0, sim.ci95.1, sim.flights, sim.seed
        );
    }
    let stats = plan.stats();
    eprintln!(
        "  solved in {:.1} ms ({}, {})",
        stats.solve_ms,
        count(stats.labels as usize, "label"),
        count(stats.iterations as usize, "iteration")
    );
}

fn probe(a: &ProbeArgs) -> Result<()> {
    let values: Vec<f64> =
        a.at.split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad(format!("--at {}: give X,Y or X,Y,Z in metres", a.at)))?;
    let (x, y, z) = match values.as_slice() {
        [x, y] => (*x, *y, a.altitude),
        [x, y, z] if a.altitude.is_none() => (*x, *y, Some(*z)),
        [_, _, _] => return Err(bad("--at X,Y,Z and --altitude: give the altitude once")),
        _ => return Err(bad(format!("--at {}: give X,Y or X,Y,Z in metres", a.at))),
    };
    let mut scenario = a.input.load()?;
    let area = scenario.area();
    if !(0.0..=area.width_m).contains(&x) || !(0.0..=area.height_m).contains(&y) {
        return Err(bad(format!(
            "--at {}: ({x}, {y}) lies outside the area [0, {}] x [0, {}] m",
            a.at, area.width_m, area.height_m
        )));
    }
    if let Some(z) = z {
        scenario = scenario.with_altitude(z).map_err(bad)?;
    }
    let p = trackplan::probe::probe(&scenario, trackplan::hex::PointM::new(x, y), None);
    let text = if a.json {
        let mut t = serde_json::to_string_pretty(&p)?;
        t.push('\n');
        t
    } else {
        trackplan::formats::probe_text(&p)
    };
    write_stdout(text.as_bytes())
}

fn export(a: &ExportArgs, max_memory: Option<u64>) -> Result<()> {
    if a.instance.is_none() && a.lp.is_none() && a.lp_paper.is_none() {
        return Err(bad(
            "nothing to export: give --instance, --lp and/or --lp-paper",
        ));
    }
    if let Some(d) = a.delta {
        check_delta(d)?;
    }
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    outputs.extend(a.instance.iter().map(|p| ("--instance", p.as_path())));
    outputs.extend(a.lp.iter().map(|p| ("--lp", p.as_path())));
    outputs.extend(a.lp_paper.iter().map(|p| ("--lp-paper", p.as_path())));
    check_paths(&outputs, &inputs_of(&a.input, None))?;
    let text_bytes_per_au = a
        .instance
        .as_ref()
        .map_or(0, |_| limits::INSTANCE_TEXT_PER_AU)
        + a.lp.as_ref().map_or(0, |_| limits::LP_TEXT_PER_AU)
        + a.lp_paper.as_ref().map_or(0, |_| limits::LP_TEXT_PER_AU);
    let work = Work {
        coverage: true,
        instance: true,
        plan: false,
        text_bytes_per_au,
    };
    let prepared = Prepared::new(load_within_memory(&a.input, "export", work, max_memory)?);
    let mut request = PlanRequest::new();
    if let Some(d) = a.delta {
        request = request.with_delta(d).map_err(bad)?;
    }
    let instance = prepared.instance(&request).map_err(bad)?;
    let mut outputs = Outputs::default();
    if let Some(path) = &a.instance {
        outputs.add(
            path,
            trackplan::instance_file::to_json(&instance).into_bytes(),
        );
    }
    if let Some(path) = &a.lp {
        outputs.add(path, write_lp(&instance).into_bytes());
    }
    if let Some(path) = &a.lp_paper {
        outputs.add(path, write_lp_paper(&instance).into_bytes());
    }
    outputs.write()?;
    eprintln!("{}", instance.summary());
    Ok(())
}

/// The demo: Fig. 3-4 of the paper on the `demo` preset.
pub const DEMO_STATIONS: usize = 25;
/// The demo's layout seed.
pub const DEMO_SEED: u64 = 11;

fn demo(a: &DemoArgs) -> Result<()> {
    create_folder(&a.out)?;
    let sc = Scenario::preset(Preset::Demo, DEMO_STATIONS, DEMO_SEED).map_err(bad)?;
    let prepared = Prepared::new(sc);
    let s = prepared.coverage().summary();
    // Every file is staged and written at the end, all or none; the table is printed after.
    let mut files = Outputs::default();
    let mut text = String::new();
    use std::fmt::Write as _;
    files.add(
        &a.out.join("coverage.csv"),
        formats::coverage_csv(prepared.coverage()).into_bytes(),
    );
    let sinr = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, None);
    files.add(&a.out.join("sinr.png"), maps::render(&sinr, maps::PNG)?);
    let scenario_text = scenario::to_toml(prepared.scenario());
    files.add(&a.out.join("scenario.toml"), scenario_text.into_bytes());
    writeln!(text,
        "trackplan demo: preset `demo` (Table 1 with EIRP capped at 20 dBm: 0 dBi antennas), {} stations, seed {}",
        DEMO_STATIONS, DEMO_SEED
    )?;
    writeln!(
        text,
        "{} AUs, {:.1}% with a link, mean loss {:.3}",
        s.aus,
        100.0 * s.linked_share,
        s.mean_p_loss
    )?;
    writeln!(text)?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>5} {:>9} {:>9}   {:>5} {:>9} {:>9}  {:>8}",
        "delta",
        "status",
        "hops",
        "length_m",
        "delivery",
        "hops",
        "length_m",
        "delivery",
        "solve_ms"
    )?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>25}   {:>25}",
        "", "", "planned", "shortest"
    )?;
    for delta in [0.1, 0.9] {
        let request = PlanRequest::new()
            .with_delta(delta)
            .map_err(bad)?
            .with_budget(default_sweep_budget());
        let plan = prepared.plan(&request).map_err(bad)?;
        // Timings vary from run to run; the demo's files must not (the JSON leaves them out).
        let solve_ms = plan.stats().solve_ms;
        let name = format!("plan-{delta}");
        files.add(
            &a.out.join(format!("{name}.json")),
            formats::plan_json(&plan).into_bytes(),
        );
        let map = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, Some(&plan));
        files.add(
            &a.out.join(format!("{name}.png")),
            maps::render(&map, maps::PNG)?,
        );
        files.add(
            &a.out.join(format!("{name}.svg")),
            maps::render(&map, maps::SVG)?,
        );
        let sh = plan.shortest();
        let planned = plan.planned();
        let dash = "-".to_string();
        writeln!(
            text,
            "{:>5}  {:<10} {:>5} {:>9} {:>9}   {:>5} {:>9} {:>9}  {:>8.1}",
            delta,
            plan.status().as_str(),
            planned.map(|p| p.hops.to_string()).unwrap_or(dash.clone()),
            planned
                .map(|p| format!("{:.1}", p.length_m))
                .unwrap_or(dash.clone()),
            planned
                .map(|p| format!("{:.3}", p.delivery_ratio))
                .unwrap_or(dash.clone()),
            sh.map(|p| p.hops.to_string()).unwrap_or(dash.clone()),
            sh.map(|p| format!("{:.1}", p.length_m))
                .unwrap_or(dash.clone()),
            sh.map(|p| format!("{:.3}", p.delivery_ratio))
                .unwrap_or(dash.clone()),
            solve_ms
        )?;
    }
    writeln!(text)?;
    demo_3d(&a.out, &mut files, &mut text)?;
    writeln!(text)?;
    writeln!(text, "files in {}: scenario.toml, coverage.csv, sinr.png, plan-0.1.{{json,png,svg}}, plan-0.9.{{json,png,svg}};", a.out.display())?;
    writeln!(text, "3-D: scenario-3d.toml, coverage-3d.csv, plan-3d-0.8.{{json,png}}, plan-3d-0.9.{{json,png}}, profile-3d-0.9.png, mission-3d-0.9.plan")?;
    files.write()?;
    write_stdout(text.as_bytes())
}

/// Label budget of each 3-D plan of the demo: deterministic, about a second.
const DEMO_3D_LABELS: u64 = 3_000_000;
/// Geographic origin of the 3-D demo's mission file (any city would do).
const DEMO_3D_ORIGIN: (f64, f64) = (48.137, 11.575);
/// Ground altitude there, m above mean sea level (Munich's centre).
const DEMO_3D_GROUND_ALT_M: f64 = 519.0;

/// The demo's 3-D part: the `city` preset with four altitude layers, two speeds, a battery and a
/// no-fly zone.
fn demo_3d(out: &Path, files: &mut Outputs, text: &mut String) -> Result<()> {
    use std::fmt::Write as _;
    let mut raw = scenario::city_3d_demo(DEMO_SEED);
    // The mission's origin and ground altitude, so that scenario-3d.toml re-makes the mission.
    raw.geo = Some(scenario::RawGeo {
        origin_lat_deg: DEMO_3D_ORIGIN.0,
        origin_lon_deg: DEMO_3D_ORIGIN.1,
        ground_alt_m: DEMO_3D_GROUND_ALT_M,
    });
    let sc = raw.validate().map_err(bad)?;
    let prepared = Prepared::new(sc);
    let fl = prepared.scenario().flight();
    writeln!(
        text,
        "3-D: preset `city` (19 LTE sites, UMa-AV, uplink and downlink) at a = 25 m; layers {:?} m, speeds {:?} m/s, a {} Wh battery, no-fly zone `stadium` up to 100 m",
        fl.altitudes_m,
        fl.speeds_m_per_s,
        fl.battery_wh.unwrap_or(0.0)
    )?;
    for (z, map) in prepared.layers() {
        let s = map.summary();
        writeln!(
            text,
            "  at {z:>5.0} m: mean loss {:.3}, SINR {:.1} to {:.1} dB",
            s.mean_p_loss, s.min_sinr_db, s.max_sinr_db
        )?;
    }
    let layers: Vec<(f64, &trackplan::coverage::CoverageMap)> = prepared.layers().collect();
    files.add(
        &out.join("coverage-3d.csv"),
        formats::coverage_csv_layers(&layers).into_bytes(),
    );
    files.add(
        &out.join("scenario-3d.toml"),
        scenario::to_toml(prepared.scenario()).into_bytes(),
    );
    writeln!(
        text,
        "{:>5}  {:<10} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}   {:>6} {:>9}",
        "delta",
        "status",
        "time_s",
        "bound_s",
        "delivery",
        "energy_kj",
        "gap_s",
        "layers",
        "time_s",
        "delivery"
    )?;
    writeln!(
        text,
        "{:>5}  {:<10} {:>60}   {:>16}",
        "", "", "planned", "shortest"
    )?;
    let budget = Budget {
        time_ms: None,
        max_labels: Some(DEMO_3D_LABELS),
        ..Budget::default()
    };
    for delta in [0.8, 0.9] {
        let request = PlanRequest::new()
            .with_delta(delta)
            .map_err(bad)?
            .with_budget(budget.clone());
        let plan = prepared.plan(&request).map_err(bad)?;
        let name = format!("plan-3d-{delta}");
        files.add(
            &out.join(format!("{name}.json")),
            formats::plan_json(&plan).into_bytes(),
        );
        let map = map_input::coverage_map(&prepared, map_input::MapValue::Sinr, Some(&plan));
        files.add(
            &out.join(format!("{name}.png")),
            maps::render(&map, maps::PNG)?,
        );
        let dash = || "-".to_string();
        let planned = plan.planned();
        let fig = planned.and_then(|p| p.flight);
        let used: Vec<f64> = planned.map_or(Vec::new(), |p| {
            let mut z: Vec<f64> = p
                .path
                .iter()
                .filter_map(|pt| pt.flight.map(|f| f.z_m))
                .filter(|&z| z > 0.0)
                .collect();
            z.sort_by(f64::total_cmp);
            z.dedup();
            z
        });
        writeln!(
            text,
            "{:>5}  {:<10} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}   {:>6} {:>9}",
            delta,
            plan.status().as_str(),
            planned.map_or(dash(), |p| format!("{:.1}", p.delay_s)),
            plan.lower_bound_s().map_or(dash(), |b| format!("{b:.1}")),
            planned.map_or(dash(), |p| format!("{:.3}", p.delivery_ratio)),
            fig.map_or(dash(), |f| format!("{:.1}", f.energy_j / 1000.0)),
            fig.map_or(dash(), |f| format!("{:.1}", f.longest_gap_s)),
            used.iter()
                .map(|z| format!("{z:.0}"))
                .collect::<Vec<_>>()
                .join("/"),
            plan.shortest()
                .map_or(dash(), |p| format!("{:.1}", p.delay_s)),
            plan.shortest()
                .map_or(dash(), |p| format!("{:.3}", p.delivery_ratio)),
        )?;
        if delta == 0.9 {
            if let Some(profile) = map_input::profile(&prepared, &plan) {
                let png = trackplan::render::render_profile(&profile, maps::PNG, 900, 560)?;
                files.add(&out.join("profile-3d-0.9.png"), png);
            }
            if let Some(planned) = planned {
                let plane = prepared
                    .scenario()
                    .plane()
                    .ok_or_else(|| bad("the 3-D demo scenario has no [geo] table"))?;
                let mission = trackplan::missions::mission_file(
                    &prepared,
                    planned,
                    &plane,
                    trackplan::geo::MissionFormat::QgcPlan,
                    trackplan::geo::MissionOptions::default(),
                    "trackplan city-3d delta 0.9".to_string(),
                )
                .map_err(bad)?;
                files.add(&out.join("mission-3d-0.9.plan"), mission.text.into_bytes());
            }
        }
    }
    Ok(())
}
