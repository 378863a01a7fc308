//! `trackplan sweep` and `trackplan merge`: scheduling, journaling, resuming, sharding.
//!
//! Files in the output folder:
//! - `sweep.json`: what the sweep is (base scenario, station counts, deltas, runs, seed, shard);
//! - `journal.csv`: rows appended as layouts finish, one `write` per layout; on a resume, complete
//!   lines are kept and a half-written last line is dropped;
//! - at the end, written whole (temporary file, then rename): `runs.csv` (sorted), `summary.csv`,
//!   `fig5.png/.svg`, `fig6.png/.svg`; the journal is then removed.

use std::collections::BTreeMap;
use std::fs::OpenOptions;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use trackplan::render::{render_chart, Format};
use trackplan::scenario::RawScenario;
use trackplan::sweep::{
    figure5, figure6, parse_counts, parse_range, run_layout, runs_csv, summarize, summary_csv,
    LayoutKey, RunRow, SweepSpec, RUNS_HEADER,
};

use super::files::{bad, create_folder, read_text, write_atomic};
use super::{BudgetArgs, ScenarioInput};

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Scenario file (TOML): its stations are replaced by the random layouts.
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario instead of a file.
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub preset: Option<trackplan::scenario::Preset>,
    /// Station counts: A..B:STEP or A,B,C.
    #[arg(long, default_value = "5..35:5")]
    pub bs: String,
    /// Deltas: A..B:STEP or A,B,C.
    #[arg(long, default_value = "0.1..0.9:0.1")]
    pub delta: String,
    /// Runs (random layouts) per station count.
    #[arg(long, default_value_t = 20)]
    pub runs: usize,
    /// Base seed; each layout's seed is derived from it, the station count and the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run one share of the layouts: I/N, 0 <= I < N (e.g. a Slurm array task).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Leave solve_ms empty, so that the files are byte-for-byte reproducible.
    #[arg(long)]
    pub no_timing: bool,
    /// Output folder (created; an interrupted sweep in it is resumed).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Output folders of the shards.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Folder for the merged files.
    #[arg(long)]
    pub out: PathBuf,
}

/// The contents of `sweep.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepRecord {
    spec: SweepSpec,
    base: RawScenario,
    /// `[index, count]`, or absent for the whole sweep.
    shard: Option<[usize; 2]>,
    budget_ms: Option<u64>,
    budget_labels: Option<u64>,
    timing: bool,
}

impl SweepRecord {
    /// Exactly the same sweep (compared through JSON: the raw scenario holds floats).
    fn same(&self, other: &SweepRecord) -> bool {
        serde_json::to_string(self).ok() == serde_json::to_string(other).ok()
    }

    /// The name of the first setting that differs from `other` (for messages).
    fn first_difference(&self, other: &SweepRecord) -> &'static str {
        if self.spec.station_counts != other.spec.station_counts {
            "--bs"
        } else if self.spec.deltas != other.spec.deltas {
            "--delta"
        } else if self.spec.runs != other.spec.runs {
            "--runs"
        } else if self.spec.seed != other.spec.seed {
            "--seed"
        } else if self.shard != other.shard {
            "--shard"
        } else if (self.budget_ms, self.budget_labels) != (other.budget_ms, other.budget_labels) {
            "the budget"
        } else if self.timing != other.timing {
            "--no-timing"
        } else {
            "the scenario"
        }
    }

    /// The same sweep, ignoring the shard (for merging).
    fn same_sweep(&self, other: &SweepRecord) -> bool {
        let strip = |r: &SweepRecord| SweepRecord {
            shard: None,
            ..r.clone()
        };
        // Compare through JSON: the raw scenario has floats, and equality of the JSON is what matters.
        serde_json::to_string(&strip(self)).ok() == serde_json::to_string(&strip(other)).ok()
    }
}

fn parse_shard(text: &str) -> Result<[usize; 2]> {
    let err = || {
        bad(format!(
            "--shard {text}: expected I/N with 0 <= I < N, e.g. 0/4"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(err)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| err())?,
        n.trim().parse().map_err(|_| err())?,
    );
    if n == 0 || i >= n {
        return Err(err());
    }
    Ok([i, n])
}

/// Reads rows from a CSV written by the sweep: complete lines only; a last line without its newline
/// was being written when the sweep stopped and is dropped. Returns the rows and the byte length of
/// the complete part.
fn read_rows(path: &Path) -> Result<(Vec<RunRow>, usize)> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let complete = text.rfind('\n').map(|k| k + 1).unwrap_or(0);
    let mut rows = Vec::new();
    for (k, line) in text[..complete].lines().enumerate() {
        if line.is_empty() || line == RUNS_HEADER {
            continue;
        }
        let row = RunRow::parse(line)
            .map_err(|e| bad(format!("{} line {}: {e}", path.display(), k + 1)))?;
        rows.push(row);
    }
    Ok((rows, complete))
}

fn progress_bar(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} instances, ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

pub fn sweep(a: &SweepArgs) -> Result<()> {
    let base = ScenarioInput {
        scenario: a.scenario.clone(),
        preset: a.preset,
        bs: None,
        seed: None,
    }
    .raw()?;
    // Validate the base once, with a placeholder layout, so that errors name the file's fields.
    {
        let mut probe = base.clone();
        probe.stations.list.clear();
        probe.stations.random = Some(trackplan::scenario::RawRandomLayout {
            count: 1,
            seed: Some(0),
        });
        probe
            .validate()
            .map_err(|e| bad(format!("scenario: {e}")))?;
    }
    let spec = SweepSpec {
        station_counts: parse_counts(&a.bs).map_err(|e| bad(format!("--bs {e}")))?,
        deltas: parse_range(&a.delta).map_err(|e| bad(format!("--delta {e}")))?,
        runs: a.runs,
        seed: a.seed,
    };
    if spec.runs == 0 || spec.runs > 1_000_000 {
        return Err(bad(format!("--runs: give 1 to 1000000, got {}", spec.runs)));
    }
    if spec
        .station_counts
        .len()
        .saturating_mul(spec.runs)
        .saturating_mul(spec.deltas.len())
        > 10_000_000
    {
        return Err(bad(
            "--bs x --runs x --delta: at most 10 million instances in one sweep (use --shard)",
        ));
    }
    for &d in &spec.deltas {
        trackplan::scenario::check_delta("--delta", d).map_err(bad)?;
    }
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if let Some(j) = a.jobs.filter(|&j| j == 0 || j > 1024) {
        return Err(bad(format!("--jobs: give 1 to 1024, got {j}")));
    }
    let record = SweepRecord {
        spec: spec.clone(),
        base: base.clone(),
        shard,
        budget_ms: a.budget.budget_or(super::default_sweep_budget()).time_ms,
        budget_labels: a.budget.budget_or(super::default_sweep_budget()).max_labels,
        timing: !a.no_timing,
    };
    create_folder(&a.out)?;
    let record_path = a.out.join("sweep.json");
    if record_path.exists() {
        let old: SweepRecord = serde_json::from_str(&read_text(&record_path)?)
            .map_err(|e| bad(format!("{}: {e}", record_path.display())))?;
        if !old.same(&record) {
            return Err(bad(format!(
                "{} holds a different sweep ({} differs; see its sweep.json); use the same settings to resume it, or another --out",
                a.out.display(),
                old.first_difference(&record)
            )));
        }
    } else {
        write_atomic(
            &record_path,
            (serde_json::to_string_pretty(&record)? + "\n").as_bytes(),
        )?;
    }

    // What is done already.
    let runs_path = a.out.join("runs.csv");
    let journal_path = a.out.join("journal.csv");
    let (mut rows, _) = read_rows(&runs_path)?;
    let (journal_rows, complete_len) = read_rows(&journal_path)?;
    rows.extend(journal_rows);
    let mut done: BTreeMap<(usize, usize, u64), RunRow> = BTreeMap::new();
    for r in rows {
        done.insert(r.key(), r);
    }
    let layouts = match shard {
        Some([i, n]) => spec.shard(i, n),
        None => spec.layouts(),
    };
    let key_of = |l: LayoutKey, d: f64| (l.bs, l.run, (d * 1e9).round() as u64);
    let todo: Vec<(LayoutKey, Vec<f64>)> = layouts
        .iter()
        .map(|&l| {
            let missing: Vec<f64> = spec
                .deltas
                .iter()
                .copied()
                .filter(|&d| !done.contains_key(&key_of(l, d)))
                .collect();
            (l, missing)
        })
        .filter(|(_, m)| !m.is_empty())
        .collect();
    let total: usize = layouts.len() * spec.deltas.len();
    let remaining: usize = todo.iter().map(|(_, m)| m.len()).sum();
    if remaining < total {
        eprintln!(
            "resuming: {} of {} instances already done",
            total - remaining,
            total
        );
    }

    // Truncate a half-written journal line, then append.
    if journal_path.exists() {
        let f = OpenOptions::new()
            .write(true)
            .open(&journal_path)
            .with_context(|| format!("cannot open {}", journal_path.display()))?;
        f.set_len(complete_len as u64)?;
    }
    let mut journal = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&journal_path)
        .with_context(|| format!("cannot open {}", journal_path.display()))?;

    let bar = progress_bar(remaining as u64);
    let start = std::time::Instant::now();
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let budget = a.budget.budget_or(super::default_sweep_budget());
    let timing = !a.no_timing;
    let (tx, rx) = mpsc::channel::<Result<Vec<RunRow>, String>>();
    let mut failure: Option<String> = None;
    std::thread::scope(|scope| -> Result<()> {
        let todo = &todo;
        let base = &base;
        let spec = &spec;
        scope.spawn(move || {
            pool.install(|| {
                todo.par_iter().for_each_with(tx, |tx, (layout, deltas)| {
                    let result = run_layout(base, spec, *layout, deltas, &budget, timing)
                        .map_err(|e| e.to_string());
                    let _ = tx.send(result);
                });
            });
        });
        for result in rx {
            match result {
                Ok(new_rows) => {
                    let mut text = String::new();
                    for r in &new_rows {
                        text.push_str(&r.to_csv());
                        text.push('\n');
                    }
                    journal
                        .write_all(text.as_bytes())
                        .and_then(|_| journal.flush())
                        .with_context(|| format!("cannot write {}", journal_path.display()))?;
                    bar.inc(new_rows.len() as u64);
                    for r in new_rows {
                        done.insert(r.key(), r);
                    }
                }
                Err(e) => {
                    failure.get_or_insert(e);
                }
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    if let Some(e) = failure {
        return Err(bad(e));
    }
    let rows: Vec<RunRow> = done.into_values().collect();
    write_outputs(&a.out, &rows, title_of(&base))?;
    let _ = std::fs::remove_file(&journal_path);
    let elapsed = start.elapsed().as_secs_f64();
    let proven = rows.iter().filter(|r| r.status != "budget").count();
    eprintln!(
        "{} instances ({} computed now in {:.1} s on {} threads), {} proven optimal or infeasible; files in {}",
        rows.len(),
        remaining,
        elapsed,
        jobs,
        proven,
        a.out.display()
    );
    Ok(())
}

/// The figures' title: the scenario's name (the same for a sweep and for its merged shards).
fn title_of(base: &RawScenario) -> String {
    format!("scenario {}", base.name)
}

/// Writes `runs.csv`, `summary.csv` and the figures, all or none (staged, then renamed).
fn write_outputs(dir: &Path, rows: &[RunRow], title: String) -> Result<()> {
    let mut files = super::output::Outputs::default();
    files.add(&dir.join("runs.csv"), runs_csv(rows).into_bytes());
    let summary = summarize(rows);
    files.add(&dir.join("summary.csv"), summary_csv(&summary).into_bytes());
    for (name, chart) in [
        ("fig5", figure5(&summary, &title)),
        ("fig6", figure6(&summary, &title)),
    ] {
        for (ext, format) in [("png", Format::Png), ("svg", Format::Svg)] {
            let bytes = render_chart(&chart, format, 900, 600)?;
            files.add(&dir.join(format!("{name}.{ext}")), bytes);
        }
    }
    files.write()
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    if let Some(dir) = a.shards.iter().find(|d| same_folder(d, &a.out)) {
        return Err(bad(format!(
            "--out {} is one of the shards ({}); merge into another folder",
            a.out.display(),
            dir.display()
        )));
    }
    let mut first: Option<SweepRecord> = None;
    let mut rows: BTreeMap<(usize, usize, u64), RunRow> = BTreeMap::new();
    for dir in &a.shards {
        let record_path = dir.join("sweep.json");
        let record: SweepRecord = serde_json::from_str(&read_text(&record_path)?)
            .map_err(|e| bad(format!("{}: {e}", record_path.display())))?;
        if let Some(f) = &first {
            if !f.same_sweep(&record) {
                return Err(bad(format!(
                    "{} is a shard of another sweep than {}",
                    dir.display(),
                    a.shards[0].display()
                )));
            }
        } else {
            first = Some(record.clone());
        }
        let runs_path = dir.join("runs.csv");
        if !runs_path.exists() {
            return Err(bad(format!(
                "{}: no runs.csv; that shard has not finished (run it again to resume)",
                dir.display()
            )));
        }
        let (shard_rows, _) = read_rows(&runs_path)?;
        for r in shard_rows {
            if let Some(old) = rows.get(&r.key()) {
                if old.status != r.status || old.hops != r.hops {
                    return Err(bad(format!(
                        "{}: bs {} run {} delta {} disagrees with another shard",
                        dir.display(),
                        r.bs,
                        r.run,
                        r.delta
                    )));
                }
            }
            rows.insert(r.key(), r);
        }
    }
    let Some(record) = first else {
        return Err(bad("merge: give at least one shard folder"));
    };
    let expected = record.spec.instances();
    if rows.len() != expected {
        eprintln!(
            "warning: {} of {} instances present; the merged files are incomplete",
            rows.len(),
            expected
        );
    }
    create_folder(&a.out)?;
    let merged = SweepRecord {
        shard: None,
        ..record
    };
    write_atomic(
        &a.out.join("sweep.json"),
        (serde_json::to_string_pretty(&merged)? + "\n").as_bytes(),
    )?;
    let rows: Vec<RunRow> = rows.into_values().collect();
    write_outputs(&a.out, &rows, title_of(&merged.base))?;
    eprintln!(
        "merged {} shards: {} instances into {}",
        a.shards.len(),
        rows.len(),
        a.out.display()
    );
    Ok(())
}

/// Whether two paths name the same existing folder.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
