//! What every command shares: where the scenario comes from (a file or a preset, with its terrain),
//! the map value, the budget flags, the memory check and the geographic frame.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, ValueEnum};

use trackplan::budgets::budget_with;
use trackplan::maps as map_input;
use trackplan::planner::Budget;
use trackplan::scenario::{self, Preset, RawScenario, Scenario};

use super::files::{self, bad, read_text};
use super::limits::{self, Work};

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
        budget_with(self.budget_ms, self.budget_labels, &default)
    }
}

/// `--delta`, checked by the domain's rule.
pub fn check_delta(delta: f64) -> Result<f64> {
    scenario::check_delta("--delta", delta).map_err(bad)
}

/// The input files of a command (for [`super::output::check_paths`]).
pub fn inputs_of<'a>(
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
pub fn check_scenario_memory(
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
pub fn load_within_memory(
    input: &ScenarioInput,
    what: &str,
    work: Work,
    max_memory: Option<u64>,
) -> Result<Scenario> {
    let sc = input.load()?;
    check_scenario_memory(&sc, what, work, max_memory)?;
    Ok(sc)
}

/// The geographic frame for `what`: `--origin LAT,LON` if given, else the scenario's `[geo]` table.
pub fn plane_of(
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
