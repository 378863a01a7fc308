//! `trackplan export`: the planning instance (JSON) and the ILP models (CPLEX LP).

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use trackplan::pipeline::{PlanRequest, Prepared};
use trackplan::planner::{write_lp, write_lp_paper};

use super::files::bad;
use super::input::{check_delta, inputs_of, load_within_memory, ScenarioInput};
use super::limits::{self, Work};
use super::output::{check_paths, Outputs};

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

pub fn run(a: &ExportArgs, max_memory: Option<u64>) -> Result<()> {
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
