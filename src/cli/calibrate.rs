//! `trackplan calibrate`: a measurement log in, a fitted scenario (and a report, a residual map)
//! out; or, with `--synthesize`, a seeded synthetic log drawn from the scenario's own model.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use trackplan::calibrate::{
    calibrate, parse_log, residual_map, synthesize, CalibrateOptions, LogFormat, SynthSpec,
};
use trackplan::scenario::to_toml;

use super::files::{bad, read_text};
use super::input::{inputs_of, plane_of, ScenarioInput};
use super::maps;
use super::output::{check_paths, Outputs};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// G-NetTrack when the header is tab-separated with `Timestamp` and `Level`, else CSV.
    Auto,
    /// trackplan's CSV: time_s, lat_deg, lon_deg (or x_m, y_m), alt_m, cell, rsrp_dbm, serving.
    Csv,
    /// The G-NetTrack Pro tab-separated export.
    Gnettrack,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub input: ScenarioInput,
    /// The measurement log (one row per logged cell per position; or a G-NetTrack export).
    #[arg(long, value_name = "LOG.csv", required_unless_present = "synthesize")]
    pub measurements: Option<PathBuf>,
    /// Format of the log.
    #[arg(long, value_enum, default_value = "auto")]
    pub format: FormatArg,
    /// `id,cell` map from the log's cell identifiers (G-NetTrack cell IDs and PCIs) to
    /// `<station>:<sector>`.
    #[arg(long, value_name = "MAP.csv")]
    pub cell_map: Option<PathBuf>,
    /// Geographic origin (the area's south-west corner) of the log's latitudes and longitudes, if
    /// the scenario has none.
    #[arg(long, value_name = "LAT,LON", allow_hyphen_values = true)]
    pub origin: Option<String>,
    /// The fitted scenario (TOML); with --synthesize, the synthetic log (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the report (JSON): offset, sigma, standard errors, cross-validation.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Also draw the residuals over the area: .png or .svg.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Hexagon circumradius of the residual map, m (at least the scenario's AU radius).
    #[arg(long, default_value_t = 100.0, requires = "map")]
    pub map_bin_m: f64,
    /// Folds of the spatially blocked cross-validation (0: none).
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Side of the cross-validation's square blocks, m.
    #[arg(long, default_value_t = 500.0)]
    pub block_m: f64,
    /// Seed of the assignment of blocks to folds (recorded in the report).
    #[arg(long, default_value_t = 0)]
    pub cv_seed: u64,
    /// Also fit per-station offsets (in the report), shrunk towards the network's by a Gaussian
    /// prior of this standard deviation, dB.
    #[arg(long, value_name = "TAU_DB")]
    pub station_prior_db: Option<f64>,
    /// Write a synthetic log drawn from the scenario's model to --out instead of fitting.
    #[arg(long, conflicts_with_all = ["measurements", "report", "map", "cell_map", "station_prior_db"])]
    pub synthesize: bool,
    /// Positions of the synthetic log.
    #[arg(long, default_value_t = 3000, requires = "synthesize")]
    pub positions: usize,
    /// Neighbour cells logged beside the serving one in the synthetic log.
    #[arg(long, default_value_t = 3, requires = "synthesize")]
    pub neighbours: usize,
    /// True path-loss offset of the synthetic log, dB.
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        requires = "synthesize"
    )]
    pub true_offset_db: f64,
    /// True shadowing scale of the synthetic log.
    #[arg(long, default_value_t = 1.0, requires = "synthesize")]
    pub true_shadowing_scale: f64,
    /// Altitudes of the synthetic log, drawn uniformly in LO,HI m above ground.
    #[arg(
        long,
        value_name = "LO,HI",
        default_value = "30,120",
        requires = "synthesize"
    )]
    pub altitudes: String,
    /// Seed of the synthetic log.
    #[arg(long, default_value_t = 1, requires = "synthesize")]
    pub synth_seed: u64,
}

fn altitudes(text: &str) -> Result<(f64, f64)> {
    let parse = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match text.split_once(',') {
        Some((a, b)) => match (parse(a), parse(b)) {
            (Some(a), Some(b)) if a <= b => Ok((a, b)),
            _ => Err(bad(format!(
                "--altitudes: expected LO,HI with LO <= HI, got {text:?}"
            ))),
        },
        None => Err(bad(format!("--altitudes: expected LO,HI, got {text:?}"))),
    }
}

pub fn run(a: &CalibrateArgs) -> Result<()> {
    let mut outputs = vec![("--out", a.out.as_path())];
    outputs.extend(a.report.iter().map(|p| ("--report", p.as_path())));
    outputs.extend(a.map.iter().map(|p| ("--map", p.as_path())));
    let mut inputs = inputs_of(
        &a.input,
        a.measurements.as_deref().map(|p| ("--measurements", p)),
    );
    inputs.extend(a.cell_map.iter().map(|p| ("--cell-map", p.as_path())));
    check_paths(&outputs, &inputs)?;
    let map_format = a.map.as_deref().map(maps::format_of).transpose()?;
    if a.map.is_some() && a.folds == 0 {
        return Err(bad(
            "--map draws the held-out residuals: it needs --folds 2 or more",
        ));
    }
    if !(a.map_bin_m.is_finite() && a.map_bin_m > 0.0) {
        return Err(bad(format!(
            "--map-bin-m: must be a positive length, got {}",
            a.map_bin_m
        )));
    }
    let scenario = a.input.load()?;
    let plane = match (&a.origin, scenario.plane()) {
        (None, None) => None,
        _ => Some(plane_of(a.origin.as_deref(), &scenario, "the log")?),
    };
    let mut files = Outputs::default();
    if a.synthesize {
        let spec = SynthSpec {
            positions: a.positions,
            neighbours: a.neighbours,
            offset_db: a.true_offset_db,
            shadowing_scale: a.true_shadowing_scale,
            altitude_m: altitudes(&a.altitudes)?,
            seed: a.synth_seed,
        };
        let text = synthesize(&scenario, &spec, plane.as_ref()).map_err(bad)?;
        files.add(&a.out, text.into_bytes());
        files.write()?;
        eprintln!(
            "{} positions x {} cells drawn (offset {} dB, shadowing scale {}, seed {})",
            a.positions,
            1 + a.neighbours,
            a.true_offset_db,
            a.true_shadowing_scale,
            a.synth_seed
        );
        return Ok(());
    }
    let path = a
        .measurements
        .as_ref()
        .expect("clap requires --measurements without --synthesize");
    let text = read_text(path)?;
    let cell_map = a.cell_map.as_deref().map(read_text).transpose()?;
    let format = match a.format {
        FormatArg::Auto => LogFormat::detect(&text),
        FormatArg::Csv => LogFormat::Csv,
        FormatArg::Gnettrack => LogFormat::GNetTrack,
    };
    let log = parse_log(
        &scenario,
        &text,
        format,
        plane.as_ref(),
        cell_map.as_deref(),
    )
    .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let options = CalibrateOptions {
        folds: a.folds,
        block_m: a.block_m,
        seed: a.cv_seed,
        station_prior_db: a.station_prior_db,
    };
    let cal = calibrate(&scenario, &log, &options).map_err(bad)?;
    files.add(&a.out, to_toml(&cal.scenario).into_bytes());
    if let Some(p) = &a.report {
        files.add(p, cal.report.to_json().into_bytes());
    }
    if let (Some(p), Some(format)) = (&a.map, map_format) {
        let map = residual_map(&cal.scenario, &cal.residuals, a.map_bin_m);
        files.add(p, maps::render(&map, format)?);
    }
    files.write()?;
    let r = &cal.report;
    let cv = match &r.cross_validation {
        Some(cv) => format!(
            "; held-out serving RSRP bias {:.2} -> {:.2} dB, RMSE {:.2} -> {:.2} dB",
            cv.before.bias_db, cv.after.bias_db, cv.before.rmse_db, cv.after.rmse_db
        ),
        None => String::new(),
    };
    eprintln!(
        "{} positions, {} cells: offset {:.2} ± {:.2} dB, shadowing scale {:.3} ± {:.3} (sigma {:.2} dB); \
         naive offset {:.2} dB{cv}",
        r.positions,
        r.cells,
        r.offset_db,
        r.offset_se_db,
        r.shadowing_scale,
        r.shadowing_scale_se,
        r.sigma_db,
        r.naive_offset_db,
    );
    Ok(())
}
