//! Command-line interface: raw flags (clap) -> validated inputs -> library calls -> files.

pub mod bench;
pub mod calibrate;
pub mod coverage;
pub mod demo;
pub mod exit;
pub mod export;
pub mod fgb;
pub mod files;
pub mod input;
pub mod limits;
pub mod maps;
pub mod output;
pub mod plan;
pub mod probe;
pub mod scenario;
pub mod serve;
pub mod stations;
pub mod sweep;

use anyhow::Result;
use clap::{Parser, Subcommand};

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
    Demo(demo::DemoArgs),
    /// Print (or write) a complete, commented scenario file (from a file, a preset, or `paper` by
    /// default), optionally with stations read from a base-station file.
    Scenario(scenario::ScenarioCmd),
    /// Compute the loss map: one row per AU (CSV, or JSON by extension).
    Coverage(coverage::CoverageArgs),
    /// Plan the fastest path that meets delta, beside the shortest path.
    Plan(plan::PlanArgs),
    /// The whole link budget at one point: every station (sector), the serving one, SINR, MCS, loss.
    Probe(probe::ProbeArgs),
    /// Write the planning instance (JSON) and ILP models (CPLEX LP format).
    Export(export::ExportArgs),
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

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    let max_memory = cli
        .max_memory
        .as_deref()
        .map(limits::parse_size)
        .transpose()?;
    match cli.command {
        Command::Demo(a) => demo::run(&a),
        Command::Scenario(a) => scenario::run(&a),
        Command::Coverage(a) => coverage::run(&a, max_memory),
        Command::Plan(a) => plan::run(&a, max_memory),
        Command::Probe(a) => probe::run(&a),
        Command::Export(a) => export::run(&a, max_memory),
        Command::Sweep(a) => sweep::sweep(&a),
        Command::Merge(a) => sweep::merge(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Bench(a) => bench::bench(&a),
        Command::Serve(a) => serve::serve(&a),
    }
}
