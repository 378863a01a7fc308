//! `trackplan sweep` and `trackplan merge`: scheduling, journaling, resuming, sharding, Slurm.
//!
//! Files in the output folder:
//! - `sweep.json`: what the sweep is (base scenario, station counts, deltas, runs, seed, shard;
//!   after an incomplete merge, the number of missing instances);
//! - `journal.csv`: a head line with the fingerprint of `sweep.json`'s settings, the column names,
//!   then rows appended (and synced) as layouts finish, one `write` per layout. On a resume every
//!   complete line is checked (the settings' fingerprint, each row against the grid and for
//!   consistency) and a half-written last line is dropped;
//! - at the end, written whole (temporary file, then rename): `runs.csv` (sorted), `summary.csv`,
//!   `fig5.png/.svg`, `fig6.png/.svg`; the journal is then removed.
//!
//! A folder with rows but no `sweep.json` is never resumed: nothing says which sweep they are of.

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
    estimate_tasks, figure5, figure6, fingerprint, journal_header, parse_counts, parse_journal,
    parse_range, parse_runs, run_layout, runs_csv, summarize, summarize_grid, summary_csv,
    LayoutKey, RowCheck, RunRow, SweepSpec, TaskEstimate,
};

use super::files::{bad, create_folder};
use super::input::{BudgetArgs, ScenarioInput};
use super::output::write_atomic;
use trackplan::budgets::default_sweep_budget;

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
    /// Run one share of the layouts: I/N, 0 <= I < N; or `slurm`: the task of a Slurm job array
    /// (I and N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_MIN/MAX or _COUNT).
    #[arg(long, value_name = "I/N|slurm")]
    pub shard: Option<String>,
    /// Write an sbatch script that runs this sweep as a Slurm job array and merges it, instead of
    /// running it (--out is then the folder of the cluster's results).
    #[arg(long, value_name = "FILE", conflicts_with = "shard")]
    pub slurm_script: Option<PathBuf>,
    /// Tasks of the job array [default: from the estimated size, about 10 minutes of work each].
    #[arg(long, value_name = "N", requires = "slurm_script")]
    pub slurm_tasks: Option<usize>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Leave solve_ms empty, so that the files are byte-for-byte reproducible.
    #[arg(long)]
    pub no_timing: bool,
    /// Check the sweep in --out instead of running one: recompute its rows (of runs.csv, else of
    /// its journal) from its sweep.json and name every row that differs; exit 2 if one does.
    #[arg(long)]
    pub verify: bool,
    /// With --verify: recompute only N rows, drawn with --verify-seed.
    #[arg(long, value_name = "N", requires = "verify")]
    pub verify_sample: Option<usize>,
    /// With --verify-sample: the seed of the draw.
    #[arg(long, default_value_t = 1, requires = "verify_sample")]
    pub verify_seed: u64,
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
    /// Merge even if shards are missing or unfinished (their journals' rows are taken); sweep.json
    /// and summary.csv then say how many instances are missing.
    #[arg(long)]
    pub allow_incomplete: bool,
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
    /// Instances the sweep lacks: set only by an incomplete merge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    missing_instances: Option<usize>,
}

impl SweepRecord {
    /// The settings alone: no shard, no count of missing instances.
    fn settings(&self) -> SweepRecord {
        SweepRecord {
            shard: None,
            missing_instances: None,
            ..self.clone()
        }
    }

    /// Exactly the same sweep and shard (compared through JSON: the raw scenario holds floats); an
    /// incomplete merge counts as the sweep it is part of, so that running it finishes it.
    fn same(&self, other: &SweepRecord) -> bool {
        let strip = |r: &SweepRecord| SweepRecord {
            missing_instances: None,
            ..r.clone()
        };
        serde_json::to_string(&strip(self)).ok() == serde_json::to_string(&strip(other)).ok()
    }

    /// The same sweep, ignoring the shard (for merging).
    fn same_sweep(&self, other: &SweepRecord) -> bool {
        serde_json::to_string(&self.settings()).ok()
            == serde_json::to_string(&other.settings()).ok()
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

    /// The text of `sweep.json`.
    fn to_file(&self) -> Result<String> {
        Ok(serde_json::to_string_pretty(self)? + "\n")
    }

    /// The fingerprint that a journal of this sweep (or shard) carries: of the text of its
    /// `sweep.json` without a count of missing instances (that is, of the file as the sweep wrote
    /// it).
    fn fingerprint(&self) -> u64 {
        let strip = SweepRecord {
            missing_instances: None,
            ..self.clone()
        };
        fingerprint(&strip.to_file().unwrap_or_default())
    }

    /// The check of this sweep's (or shard's) rows.
    fn row_check(&self) -> Result<RowCheck> {
        RowCheck::for_base(&self.spec, self.shard, &self.base)
            .map_err(|e| bad(format!("scenario: {e}")))
    }
}

fn parse_shard(text: &str) -> Result<[usize; 2]> {
    if text == "slurm" {
        return slurm_shard(|name| std::env::var(name).ok());
    }
    let err = || {
        bad(format!(
            "--shard {text}: expected I/N with 0 <= I < N (e.g. 0/4), or slurm"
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

/// `--shard slurm`: shard `ID - MIN` of `MAX - MIN + 1` (or of `COUNT`) from the job array's
/// environment; both counts, when given, must agree (an array with a step or a list of indices
/// cannot be mapped onto shards).
fn slurm_shard(env: impl Fn(&str) -> Option<String>) -> Result<[usize; 2]> {
    let get = |name: &str| -> Result<Option<usize>> {
        match env(name) {
            None => Ok(None),
            Some(v) => v.trim().parse().map(Some).map_err(|_| {
                bad(format!(
                    "--shard slurm: {name}={v:?} is not a whole number >= 0"
                ))
            }),
        }
    };
    let Some(id) = get("SLURM_ARRAY_TASK_ID")? else {
        return Err(bad(
            "--shard slurm: SLURM_ARRAY_TASK_ID is not set, so this is not a task of a Slurm job array; submit with sbatch --array=0-N (see --slurm-script), or give --shard I/N",
        ));
    };
    let min = get("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let span = match get("SLURM_ARRAY_TASK_MAX")? {
        Some(max) if max >= min => Some(max - min + 1),
        Some(max) => {
            return Err(bad(format!(
                "--shard slurm: SLURM_ARRAY_TASK_MAX={max} is below SLURM_ARRAY_TASK_MIN={min}"
            )))
        }
        None => None,
    };
    let task_count = get("SLURM_ARRAY_TASK_COUNT")?;
    if task_count == Some(0) {
        return Err(bad(
            "--shard slurm: SLURM_ARRAY_TASK_COUNT=0: a job array has at least one task",
        ));
    }
    let count = match (span, task_count) {
        (Some(s), Some(c)) if s != c => {
            return Err(bad(format!(
                "--shard slurm: the array has {c} tasks spread over {s} indices (a step or a list); use a plain range such as --array=0-{}",
                c - 1
            )))
        }
        (Some(n), _) | (None, Some(n)) => n,
        (None, None) => {
            return Err(bad(
                "--shard slurm: neither SLURM_ARRAY_TASK_MAX nor SLURM_ARRAY_TASK_COUNT is set",
            ))
        }
    };
    if id < min || id - min >= count {
        return Err(bad(format!(
            "--shard slurm: SLURM_ARRAY_TASK_ID={id} is outside the array ({min} to {})",
            min + count - 1
        )));
    }
    Ok([id - min, count])
}

/// Reads a file of the sweep, or `None` if there is none; a folder or an unreadable file in its
/// place is bad input.
fn read_optional(path: &Path) -> Result<Option<Vec<u8>>> {
    if path.is_dir() {
        return Err(bad(format!(
            "{}: a folder where the sweep keeps a file",
            path.display()
        )));
    }
    match std::fs::read(path) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(bad(format!("cannot read {}: {e}", path.display()))),
    }
}

/// The checked rows of a finished sweep's (or shard's) `runs.csv`, if there is one.
fn read_runs(path: &Path, check: &RowCheck) -> Result<Option<Vec<RunRow>>> {
    let Some(bytes) = read_optional(path)? else {
        return Ok(None);
    };
    parse_runs(&bytes, check)
        .map(Some)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// A sweep's hold on its folder: the file `sweep.lock` (the process id and host that hold it),
/// made with `create_new` so that a second sweep into the same folder is refused while the first
/// runs; removed when the sweep ends, fails or is stopped by a signal. A lock left by a process
/// that no longer runs on this host (killed with SIGKILL, a crash) is taken over.
struct SweepLock {
    path: std::path::PathBuf,
}

impl SweepLock {
    fn take(dir: &Path) -> Result<SweepLock> {
        let path = dir.join("sweep.lock");
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map(|h| h.trim().to_string())
            .unwrap_or_default();
        let me = format!("{} {host}\n", std::process::id());
        for _ in 0..2 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    super::output::register(&path);
                    f.write_all(me.as_bytes())
                        .and_then(|_| f.sync_data())
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    return Ok(SweepLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let held = std::fs::read_to_string(&path).unwrap_or_default();
                    let mut words = held.split_whitespace();
                    let pid: Option<u32> = words.next().and_then(|w| w.parse().ok());
                    let same_host = words.next().unwrap_or("") == host;
                    let gone = pid.is_some_and(|pid| {
                        same_host && !Path::new(&format!("/proc/{pid}")).exists()
                    });
                    if !gone {
                        return Err(bad(format!(
                            "{} is in use by another sweep (process {} on {}, see {}); wait for it to end, or remove {} if no sweep runs there",
                            dir.display(),
                            pid.map_or("?".to_string(), |p| p.to_string()),
                            if same_host { "this host".to_string() } else { format!("host {:?}", held.split_whitespace().nth(1).unwrap_or("?")) },
                            path.display(),
                            path.display()
                        )));
                    }
                    // Left by a process that has gone: taken over.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(
                        anyhow::Error::new(e).context(format!("cannot create {}", path.display()))
                    )
                }
            }
        }
        Err(bad(format!(
            "{}: another sweep took the lock at the same moment",
            path.display()
        )))
    }
}

impl Drop for SweepLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        super::output::unregister(&self.path);
    }
}

/// The checked rows of a journal and the length of its part to keep (0: write its head anew).
fn read_journal(
    path: &Path,
    record: &SweepRecord,
    check: &RowCheck,
) -> Result<(Vec<RunRow>, usize)> {
    let Some(bytes) = read_optional(path)? else {
        return Ok((Vec::new(), 0));
    };
    let j = parse_journal(&bytes, record.fingerprint(), check).map_err(|e| {
        bad(format!(
            "{}: {e}; move it away to start this sweep anew",
            path.display()
        ))
    })?;
    Ok((j.rows, j.keep_len))
}

/// The record of a folder: `sweep.json`, if there is one.
fn read_record(dir: &Path) -> Result<Option<SweepRecord>> {
    let path = dir.join("sweep.json");
    let Some(bytes) = read_optional(&path)? else {
        return Ok(None);
    };
    let text =
        String::from_utf8(bytes).map_err(|_| bad(format!("{}: not text", path.display())))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Adds `new` rows to `done`; an instance already there with another result is bad input.
fn take_rows(
    done: &mut BTreeMap<(usize, usize, u64), RunRow>,
    new: Vec<RunRow>,
    what: &Path,
) -> Result<()> {
    for r in new {
        if let Some(old) = done.get(&r.key()) {
            if old.to_csv() != r.to_csv() {
                return Err(bad(format!(
                    "{}: bs {} run {} delta {} disagrees with the same instance elsewhere in the sweep",
                    what.display(),
                    r.bs,
                    r.run,
                    r.delta
                )));
            }
        }
        done.insert(r.key(), r);
    }
    Ok(())
}

/// `sweep --verify --out DIR`: recomputes the rows of the sweep in `DIR` (all, or a seeded sample)
/// with the settings of its `sweep.json` and compares every field but `solve_ms`. A row whose
/// stored or recomputed status is `budget` depends on the clock and is counted apart, not
/// compared. Differences are bad input naming each row.
fn verify(a: &SweepArgs) -> Result<()> {
    let dir = &a.out;
    let record = read_record(dir)?.ok_or_else(|| {
        bad(format!(
            "--verify {}: no sweep.json there, so nothing says which sweep its rows are of",
            dir.display()
        ))
    })?;
    let check = record.row_check()?;
    let runs_path = dir.join("runs.csv");
    let journal_path = dir.join("journal.csv");
    let (rows, source) = match read_runs(&runs_path, &check)? {
        Some(rows) => (rows, runs_path),
        None => (
            read_journal(&journal_path, &record, &check)?.0,
            journal_path,
        ),
    };
    if rows.is_empty() {
        return Err(bad(format!(
            "--verify {}: no rows to verify",
            source.display()
        )));
    }
    let mut rows = rows;
    if let Some(n) = a.verify_sample {
        // A seeded draw: the rows with the n smallest SplitMix64 scores of (seed, key).
        let score = |r: &RunRow| {
            let (bs, run, d) = r.key();
            let mut z = a.verify_seed
                ^ (bs as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ (run as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9)
                ^ d.wrapping_mul(0x94d0_49bb_1331_11eb);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        rows.sort_by_key(|r| (score(r), r.key()));
        rows.truncate(n.max(1));
        rows.sort_by_key(RunRow::key);
    }
    let mut by_layout: BTreeMap<(usize, usize), Vec<RunRow>> = BTreeMap::new();
    for r in rows {
        by_layout.entry((r.bs, r.run)).or_default().push(r);
    }
    let budget = trackplan::planner::Budget {
        time_ms: record.budget_ms,
        max_labels: record.budget_labels,
        ..Default::default()
    };
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let groups: Vec<(&(usize, usize), &Vec<RunRow>)> = by_layout.iter().collect();
    let recomputed: Vec<Result<Vec<RunRow>, String>> = pool.install(|| {
        groups
            .par_iter()
            .map(|(&(bs, run), stored)| {
                let deltas: Vec<f64> = stored.iter().map(|r| r.delta).collect();
                run_layout(
                    &record.base,
                    &record.spec,
                    LayoutKey { bs, run },
                    &deltas,
                    &budget,
                    false,
                )
                .map_err(|e| e.to_string())
            })
            .collect()
    });
    let (mut compared, mut clocked) = (0usize, 0usize);
    let mut differ: Vec<String> = Vec::new();
    for ((_, stored), again) in groups.iter().zip(recomputed) {
        let again = again.map_err(|e| bad(format!("--verify {}: {e}", source.display())))?;
        for (s, r) in stored.iter().zip(&again) {
            if s.status == "budget" || r.status == "budget" {
                clocked += 1;
                continue;
            }
            compared += 1;
            let s_row = RunRow {
                solve_ms: None,
                ..s.clone()
            };
            if s_row != *r {
                differ.push(format!(
                    "bs={} run={} delta={}: stored {:?}, recomputed {:?}",
                    s.bs,
                    s.run,
                    s.delta,
                    s_row.to_csv(),
                    r.to_csv()
                ));
            }
        }
    }
    let clocked_note = if clocked > 0 {
        format!(", {clocked} ended by the budget (clock-dependent, not compared)")
    } else {
        String::new()
    };
    if !differ.is_empty() {
        return Err(bad(format!(
            "--verify {}: {} of {compared} rows differ from a recomputation{clocked_note}:\n  {}",
            source.display(),
            differ.len(),
            differ.join("\n  ")
        )));
    }
    eprintln!(
        "verified {}: {compared} rows recomputed, all equal{clocked_note}",
        source.display()
    );
    Ok(())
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

/// A list of station counts or deltas with no value twice.
pub fn sweep(a: &SweepArgs) -> Result<()> {
    if a.verify {
        return verify(a);
    }
    let base = ScenarioInput {
        scenario: a.scenario.clone(),
        preset: a.preset,
        bs: None,
        seed: None,
    }
    .raw()?;
    // Validate the base once, with a placeholder layout, so that errors name the file's fields.
    probe_validated(&base)?;
    let spec = SweepSpec {
        station_counts: parse_counts(&a.bs).map_err(|e| bad(format!("--bs {e}")))?,
        deltas: parse_range(&a.delta).map_err(|e| bad(format!("--delta {e}")))?,
        runs: a.runs,
        seed: a.seed,
    };
    // The CLI names a list by its flag (`--delta`, not `--delta[2]`).
    spec.check(|field| format!("--{}", field.split('[').next().unwrap_or(field)))
        .map_err(bad)?;
    if let Some(j) = a.jobs {
        trackplan::sweep::check_jobs("--jobs", j).map_err(bad)?;
    }
    if let Some(script) = &a.slurm_script {
        return write_slurm_script(a, &base, &spec, script);
    }
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if let (Some(text), Some([i, n])) = (a.shard.as_deref(), shard) {
        if text == "slurm" {
            eprintln!(
                "Slurm array task {}: shard {i}/{n}",
                std::env::var("SLURM_ARRAY_TASK_ID").unwrap_or_default()
            );
        }
    }
    let record = SweepRecord {
        spec: spec.clone(),
        base: base.clone(),
        shard,
        budget_ms: a.budget.budget_or(default_sweep_budget()).time_ms,
        budget_labels: a.budget.budget_or(default_sweep_budget()).max_labels,
        timing: !a.no_timing,
        missing_instances: None,
    };
    create_folder(&a.out)?;
    let _lock = SweepLock::take(&a.out)?;
    let record_path = a.out.join("sweep.json");
    let runs_path = a.out.join("runs.csv");
    let journal_path = a.out.join("journal.csv");
    let old = read_record(&a.out)?;
    match &old {
        Some(old) if !old.same(&record) => {
            return Err(bad(format!(
                "{} holds a different sweep ({} differs; see its sweep.json); use the same settings to resume it, or another --out",
                a.out.display(),
                old.first_difference(&record)
            )));
        }
        Some(_) => {}
        None => {
            for path in [&runs_path, &journal_path] {
                if path.exists() {
                    return Err(bad(format!(
                        "{} has {} but no sweep.json, so nothing says which sweep its rows are of; move it away, or use another --out",
                        a.out.display(),
                        path.file_name().and_then(|n| n.to_str()).unwrap_or("rows"),
                    )));
                }
            }
            write_atomic(&record_path, record.to_file()?.as_bytes())?;
        }
    }
    let incomplete_merge = old.as_ref().is_some_and(|o| o.missing_instances.is_some());

    // What is done already: every row checked against the grid and for consistency.
    let check = record.row_check()?;
    let mut done: BTreeMap<(usize, usize, u64), RunRow> = BTreeMap::new();
    if let Some(rows) = read_runs(&runs_path, &check)? {
        take_rows(&mut done, rows, &runs_path)?;
    }
    let (journal_rows, keep_len) = read_journal(&journal_path, &record, &check)?;
    take_rows(&mut done, journal_rows, &journal_path)?;
    let layouts = check.layouts();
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

    // Keep the checked part of the journal (a half-written last line is cut), then append.
    let mut journal = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&journal_path)
        .with_context(|| format!("cannot open {}", journal_path.display()))?;
    journal
        .set_len(keep_len as u64)
        .with_context(|| format!("cannot cut {}", journal_path.display()))?;
    if keep_len == 0 {
        journal
            .write_all(journal_header(record.fingerprint()).as_bytes())
            .and_then(|_| journal.sync_data())
            .with_context(|| format!("cannot write {}", journal_path.display()))?;
    }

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
    let budget = a.budget.budget_or(default_sweep_budget());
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
                    // Synced, so that a node that fails keeps what its journal says is done.
                    journal
                        .write_all(text.as_bytes())
                        .and_then(|_| journal.sync_data())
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
    write_outputs(&a.out, &rows, None, title_of(&base))?;
    if incomplete_merge {
        // The merge that left instances out is now complete.
        write_atomic(&record_path, record.to_file()?.as_bytes())?;
    }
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

/// A word for a POSIX shell: as it is when it has only safe characters, else in single quotes.
fn shell_word(text: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "_./:,=+-@%".contains(c);
    if !text.is_empty() && text.chars().all(safe) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// A path made absolute (against the current folder), as text for a script.
fn absolute_text(path: &Path, what: &str) -> Result<String> {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .context("cannot read the current folder")?
            .join(path)
    };
    let abs = abs.canonicalize().unwrap_or(abs);
    let text = abs
        .to_str()
        .ok_or_else(|| bad(format!("{what} {}: not UTF-8", path.display())))?;
    if text.contains(['\n', '\r', '"', '$', '`', '\\']) {
        return Err(bad(format!(
            "{what} {text}: a newline, quote, $, ` or \\ in a path of a cluster script"
        )));
    }
    Ok(text.to_string())
}

/// Slurm's time format: `D-HH:MM:SS`, or `HH:MM:SS` under a day.
fn slurm_time(seconds: u64) -> String {
    let (d, rest) = (seconds / 86_400, seconds % 86_400);
    let hms = format!(
        "{:02}:{:02}:{:02}",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    );
    if d > 0 {
        format!("{d}-{hms}")
    } else {
        hms
    }
}

fn human_s(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", s * 1000.0)
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// `--slurm-script FILE`: an sbatch script that runs the sweep as a job array (one shard per task,
/// `--shard slurm`) and submits a merge that waits for the whole array.
fn write_slurm_script(
    a: &SweepArgs,
    base: &RawScenario,
    spec: &SweepSpec,
    script: &Path,
) -> Result<()> {
    if let Some(n) = a.slurm_tasks.filter(|&n| n == 0 || n > 1000) {
        return Err(bad(format!("--slurm-tasks: give 1 to 1000, got {n}")));
    }
    let scenario = probe_validated(base)?;
    let area = scenario.area();
    let threads = a.jobs.unwrap_or(1);
    let budget = a.budget.budget_or(default_sweep_budget());
    let est: TaskEstimate = estimate_tasks(
        spec,
        (area.width_m, area.height_m, area.au_radius_m),
        &budget,
        threads,
        a.slurm_tasks,
    );
    let exe = std::env::current_exe().context("cannot find the trackplan binary")?;
    let exe = absolute_text(&exe, "the trackplan binary")?;
    let out = absolute_text(&a.out, "--out")?;
    let mut args: Vec<String> = vec!["sweep".into()];
    match (&a.scenario, a.preset) {
        (Some(path), _) => args.push(absolute_text(path, "the scenario")?),
        (None, Some(p)) => args.extend(["--preset".into(), p.name().to_string()]),
        (None, None) => return Err(bad("give a scenario file or --preset paper|demo")),
    }
    args.extend([
        "--bs".into(),
        a.bs.clone(),
        "--delta".into(),
        a.delta.clone(),
        "--runs".into(),
        a.runs.to_string(),
        "--seed".into(),
        a.seed.to_string(),
    ]);
    if let Some(ms) = a.budget.budget_ms {
        args.extend(["--budget-ms".into(), ms.to_string()]);
    }
    if let Some(labels) = a.budget.budget_labels {
        args.extend(["--budget-labels".into(), labels.to_string()]);
    }
    if a.no_timing {
        args.push("--no-timing".into());
    }
    let sweep_words: Vec<String> = args.iter().map(|w| shell_word(w)).collect();
    let layouts = spec.layouts().len();
    let script_name = script
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("sweep.sh");
    let t = est.tasks;
    let text = format!(
        r#"#!/bin/bash
# A trackplan sweep as a Slurm job array, written by `trackplan sweep --slurm-script`.
#
#   bash {script_name}     submits the array, then a merge job that waits for all of it (afterok)
#   sbatch {script_name}   submits the array alone (create {out}/logs first); merge by hand afterwards:
#                     trackplan merge {out}/shards/* --out {out}
#
# The sweep: scenario {name}, station counts {bs}, {runs} runs, deltas {delta}:
# {instances} instances in {layouts} layouts, over {t} tasks; task I computes layouts I, I + {t},
# I + 2 x {t}, ... of the canonical order (station count, then run), in {out}/shards/I
# (its log: {out}/logs/shard-I.log). Merged results, byte for byte those of one run:
# {out}/runs.csv, summary.csv, fig5 and fig6 (.png, .svg).
#
# Faults: a task that is killed (time limit, preemption, node failure, scancel) keeps the journal
# of what it finished. Submit the same script again: finished tasks compute nothing, the others
# resume their shard, and a new merge runs. A merge whose array failed is cancelled by Slurm
# (--kill-on-invalid-dep). `merge` refuses missing, duplicated or foreign shards.
#
# Estimate per task (edit the #SBATCH lines freely; the rule is trackplan's, its constants measured
# on one 2-core machine): {aus} AUs, {inst} per instance, {cov} of coverage per layout; the whole
# sweep about {total} on one thread; the largest task {lpt} layouts ({ipt} instances) on {threads}
# thread(s). time = 3 x its work / threads + 2 min, in whole minutes, at least 10;
# memory = 64 MB + 16 kB per AU and thread, at least 256 MB.
#
#SBATCH --job-name=trackplan-sweep
#SBATCH --array=0-{last}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task={threads}
#SBATCH --time={time}
#SBATCH --mem={mem}M
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output={out}/logs/shard-%a.log

set -euo pipefail
TRACKPLAN="${{TRACKPLAN:-{exe}}}"
OUT="{out}"
SWEEP=({sweep})

if [ -z "${{SLURM_ARRAY_TASK_ID:-}}" ]; then
    # Not a task of the array: submit the array, then the merge that waits for it.
    mkdir -p "$OUT/logs" "$OUT/shards"
    export TRACKPLAN OUT
    array=$(sbatch --parsable "$0")
    array=${{array%%;*}}
    merge=$(sbatch --parsable --job-name=trackplan-merge --dependency=afterok:"$array" \
        --kill-on-invalid-dep=yes --export=ALL --ntasks=1 --cpus-per-task=1 --time=00:30:00 \
        --mem={merge_mem}M --open-mode=append --output="$OUT/logs/merge.log" <<'MERGE'
#!/bin/bash
set -euo pipefail
exec "$TRACKPLAN" merge "$OUT"/shards/* --out "$OUT"
MERGE
    )
    echo "submitted the array job $array ({t} tasks) and the merge job $merge; results in $OUT"
    exit 0
fi

exec "$TRACKPLAN" "${{SWEEP[@]}}" --shard slurm --jobs "${{SLURM_CPUS_PER_TASK:-1}}" \
    --out "$OUT/shards/$SLURM_ARRAY_TASK_ID"
"#,
        name = base.name.replace(['\n', '\r'], " "),
        bs = a.bs,
        runs = a.runs,
        delta = a.delta,
        instances = spec.instances(),
        aus = est.aus,
        inst = human_s(est.instance_s),
        cov = human_s(est.layout_s),
        total = human_s(est.total_s),
        lpt = est.layouts_per_task,
        ipt = est.instances_per_task,
        last = t - 1,
        time = slurm_time(est.task_time_s),
        mem = est.task_memory_mb,
        merge_mem = (256 + spec.instances() as u64 / 2_000).next_multiple_of(64),
        sweep = sweep_words.join(" "),
    );
    write_atomic(script, text.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(meta) = std::fs::metadata(script) {
            if meta.is_file() {
                let mut perms = meta.permissions();
                perms.set_mode(perms.mode() | ((perms.mode() & 0o444) >> 2));
                let _ = std::fs::set_permissions(script, perms);
            }
        }
    }
    eprintln!(
        "wrote {}: {t} tasks of at most {} instances, {} and {} MB each; submit with: bash {}",
        script.display(),
        est.instances_per_task,
        slurm_time(est.task_time_s),
        est.task_memory_mb,
        script.display()
    );
    Ok(())
}

/// The base scenario validated with a placeholder layout.
fn probe_validated(base: &RawScenario) -> Result<trackplan::scenario::Scenario> {
    trackplan::sweep::check_base(base).map_err(|e| bad(format!("scenario: {e}")))
}

/// The figures' title: the scenario's name (the same for a sweep and for its merged shards).
fn title_of(base: &RawScenario) -> String {
    format!("scenario {}", base.name)
}

/// Writes `runs.csv`, `summary.csv` and the figures, all or none (staged, then renamed). With
/// `incomplete` (the sweep's grid, and the count of its missing instances), the summary has a row
/// for every cell and a column of missing runs, and the figures' titles say what is missing.
fn write_outputs(
    dir: &Path,
    rows: &[RunRow],
    incomplete: Option<(&SweepSpec, usize)>,
    title: String,
) -> Result<()> {
    let mut files = super::output::Outputs::default();
    files.add(&dir.join("runs.csv"), runs_csv(rows).into_bytes());
    let (summary, title) = match incomplete {
        Some((spec, missing)) => (
            summarize_grid(rows, spec),
            format!(
                "{title}; incomplete: {missing} of {} instances missing",
                spec.instances()
            ),
        ),
        None => (summarize(rows), title),
    };
    files.add(&dir.join("summary.csv"), summary_csv(&summary).into_bytes());
    let plotted: Vec<_> = summary.iter().filter(|r| r.runs > 0).cloned().collect();
    for (name, chart) in [
        ("fig5", figure5(&plotted, &title)),
        ("fig6", figure6(&plotted, &title)),
    ] {
        for (ext, format) in [("png", Format::Png), ("svg", Format::Svg)] {
            let bytes = render_chart(&chart, format, 900, 600)?;
            files.add(&dir.join(format!("{name}.{ext}")), bytes);
        }
    }
    files.write()
}

/// One folder given to `merge`.
struct Shard {
    dir: PathBuf,
    record: SweepRecord,
}

impl Shard {
    fn name(&self) -> String {
        match self.record.shard {
            Some([i, n]) => format!("{} (shard {i}/{n})", self.dir.display()),
            None => format!("{} (a whole sweep)", self.dir.display()),
        }
    }
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    if let Some(dir) = a.shards.iter().find(|d| same_folder(d, &a.out)) {
        return Err(bad(format!(
            "--out {} is one of the shards ({}); merge into another folder",
            a.out.display(),
            dir.display()
        )));
    }
    // Every folder a shard of one sweep, each shard once.
    let mut shards: Vec<Shard> = Vec::new();
    for dir in &a.shards {
        if let Some(other) = shards.iter().find(|s| same_folder(&s.dir, dir)) {
            return Err(bad(format!(
                "duplicated shard: {} and {} are the same folder",
                other.dir.display(),
                dir.display()
            )));
        }
        let Some(record) = read_record(dir)? else {
            return Err(bad(format!(
                "{}: no sweep.json; not the folder of a sweep or of a shard",
                dir.display()
            )));
        };
        let shard = Shard {
            dir: dir.clone(),
            record,
        };
        if let Some(first) = shards.first() {
            if !first.record.same_sweep(&shard.record) {
                return Err(bad(format!(
                    "foreign shard: {} is of another sweep than {} ({} differs)",
                    shard.name(),
                    first.name(),
                    first
                        .record
                        .settings()
                        .first_difference(&shard.record.settings())
                )));
            }
            match (first.record.shard, shard.record.shard) {
                (Some([_, n]), Some([_, m])) if n != m => {
                    return Err(bad(format!(
                        "foreign shard: {} and {} are shards of different splits ({n} and {m} shards)",
                        first.name(),
                        shard.name()
                    )))
                }
                (Some(_), Some(_)) => {}
                _ => {
                    return Err(bad(format!(
                        "duplicated shard: {} and {} hold the same instances (a whole sweep merges alone)",
                        first.name(),
                        shard.name()
                    )))
                }
            }
            if let Some(twin) = shards.iter().find(|s| s.record.shard == shard.record.shard) {
                return Err(bad(format!(
                    "duplicated shard: {} and {}",
                    twin.name(),
                    shard.name()
                )));
            }
        }
        shards.push(shard);
    }
    let Some(first) = shards.first() else {
        return Err(bad("merge: give at least one shard folder"));
    };
    let settings = first.record.settings();
    let mut problems: Vec<String> = Vec::new();
    if let Some([_, n]) = first.record.shard {
        let missing: Vec<String> = (0..n)
            .filter(|i| !shards.iter().any(|s| s.record.shard == Some([*i, n])))
            .map(|i| format!("{i}/{n}"))
            .collect();
        if !missing.is_empty() {
            problems.push(format!(
                "missing shard{} {} (no folder given for {})",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                if missing.len() > 1 { "them" } else { "it" }
            ));
        }
    }
    // Rows: a finished shard's runs.csv, else (with --allow-incomplete) its journal's rows.
    let mut rows: BTreeMap<(usize, usize, u64), RunRow> = BTreeMap::new();
    for s in &shards {
        let check = s.record.row_check()?;
        let runs_path = s.dir.join("runs.csv");
        let journal_path = s.dir.join("journal.csv");
        let (found, whence) = match read_runs(&runs_path, &check)? {
            Some(r) => (r, &runs_path),
            None => (
                read_journal(&journal_path, &s.record, &check)?.0,
                &journal_path,
            ),
        };
        if found.len() < check.instances() {
            problems.push(format!(
                "{} has not finished: {} of {} instances{} (run it again to resume it)",
                s.name(),
                found.len(),
                check.instances(),
                if whence == &journal_path {
                    " in its journal"
                } else {
                    " in its runs.csv"
                }
            ));
        }
        take_rows(&mut rows, found, whence)?;
    }
    let expected = settings.spec.instances();
    let missing = expected - rows.len().min(expected);
    if !problems.is_empty() && !a.allow_incomplete {
        return Err(bad(format!(
            "{}; {missing} of {expected} instances missing (merge with --allow-incomplete to write what there is)",
            problems.join("; ")
        )));
    }
    create_folder(&a.out)?;
    let merged = SweepRecord {
        missing_instances: (missing > 0).then_some(missing),
        ..settings
    };
    write_atomic(&a.out.join("sweep.json"), merged.to_file()?.as_bytes())?;
    let rows: Vec<RunRow> = rows.into_values().collect();
    write_outputs(
        &a.out,
        &rows,
        (missing > 0).then_some((&merged.spec, missing)),
        title_of(&merged.base),
    )?;
    if missing > 0 {
        for p in &problems {
            eprintln!("warning: {p}");
        }
        eprintln!(
            "warning: incomplete: {missing} of {expected} instances missing; sweep.json (missing_instances) and summary.csv (missing_runs) say so; running the sweep with --out {} computes them",
            a.out.display()
        );
    }
    eprintln!(
        "merged {} shards: {} instances into {}",
        shards.len(),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn slurm_shards_come_from_the_array_variables() {
        let ok = |vars: &[(&str, &str)]| slurm_shard(env(vars)).unwrap();
        assert_eq!(
            ok(&[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
            ]),
            [3, 8]
        );
        // An array 1-4: task 1 is shard 0 of 4.
        assert_eq!(
            ok(&[
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "4"),
            ]),
            [0, 4]
        );
        assert_eq!(
            ok(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "3")
            ]),
            [2, 3]
        );
        for vars in [
            &[][..],
            &[("SLURM_ARRAY_TASK_ID", "2")][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "6"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "3"),
                ("SLURM_ARRAY_TASK_MAX", "1"),
            ][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "-1"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "0"),
            ][..],
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "0"),
            ][..],
        ] {
            let e = slurm_shard(env(vars)).unwrap_err().to_string();
            assert!(e.starts_with("--shard slurm: "), "{vars:?}: {e}");
            // No count wrapped around below zero.
            assert!(!e.contains("18446744073709551615"), "{vars:?}: {e}");
        }
    }

    #[test]
    fn script_words_and_times() {
        assert_eq!(shell_word("5..35:5"), "5..35:5");
        assert_eq!(shell_word("/a b/c.toml"), "'/a b/c.toml'");
        assert_eq!(shell_word("it's"), r"'it'\''s'");
        assert_eq!(shell_word(""), "''");
        assert_eq!(slurm_time(600), "00:10:00");
        assert_eq!(slurm_time(3 * 3600 + 61), "03:01:01");
        assert_eq!(slurm_time(2 * 86_400 + 3600), "2-01:00:00");
    }
}
