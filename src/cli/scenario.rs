//! `trackplan scenario`: a complete, commented scenario file from a file, a preset or a station file.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use trackplan::scenario::{self, Preset};

use super::files::bad;
use super::input::{inputs_of, ScenarioInput};
use super::output::{self, check_paths, write_stdout};
use super::stations;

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

pub fn run(a: &ScenarioCmd) -> Result<()> {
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
