//! The experiments of the paper's Section 4 (`docs/model.md`, "The sweep"): station counts x runs x deltas.
//!
//! A *layout* is one (station count, run) pair: its stations are drawn from a seed derived from the
//! sweep's base seed, the station count and the run index ([`layout_seed`]), so every layout is the
//! same whatever the thread count, the shard or the order of work. The coverage map is computed once
//! per layout; every delta is then planned on it. This module computes rows and tables; the binary
//! schedules layouts over threads, journals rows and writes files.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use trackplan_planner::Budget;
use trackplan_render::{LineChart, Series};

use crate::pipeline::{PlanRequest, Prepared};
use crate::plan::PlanningError;
use crate::scenario::{RawRandomLayout, RawScenario, ScenarioError};

/// Why a layout of a sweep could not be run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The layout's scenario is invalid (the message names the field).
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// The sweep's own settings are out of range (the message names the field).
    #[error("{0}")]
    Spec(String),
    /// The planner refused the layout's instance.
    #[error("{0}")]
    Planning(#[from] PlanningError),
}

/// What a sweep covers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Station counts of the layouts.
    pub station_counts: Vec<usize>,
    /// Delivery thresholds planned on every layout.
    pub deltas: Vec<f64>,
    /// Random layouts per station count.
    pub runs: usize,
    /// Base seed; each layout's seed derives from it ([`layout_seed`]).
    pub seed: u64,
}

/// One (station count, run) pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LayoutKey {
    /// Station count.
    pub bs: usize,
    /// Run index, from 0.
    pub run: usize,
}

impl SweepSpec {
    /// Every layout in the canonical order: station count ascending, then run.
    pub fn layouts(&self) -> Vec<LayoutKey> {
        let mut out = Vec::new();
        for &bs in &self.station_counts {
            for run in 0..self.runs {
                out.push(LayoutKey { bs, run });
            }
        }
        out
    }

    /// The layouts of shard `index` of `count` (0-based): every `count`-th layout of the canonical
    /// order, starting at `index`.
    pub fn shard(&self, index: usize, count: usize) -> Vec<LayoutKey> {
        self.layouts()
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % count == index)
            .map(|(_, l)| l)
            .collect()
    }

    /// Number of planning instances (layouts x deltas).
    pub fn instances(&self) -> usize {
        self.station_counts.len() * self.runs * self.deltas.len()
    }

    /// Checks the sweep's size and values: 1 to [`MAX_RUNS`] runs, at most [`MAX_INSTANCES`]
    /// instances, every delta in (0, 1], no station count or delta given twice. `name` gives the
    /// front end's name of a field (`"bs"`, `"delta"`, `"delta[2]"`, `"runs"`) for the messages,
    /// e.g. `--runs` for the CLI.
    pub fn check(&self, name: impl Fn(&str) -> String) -> Result<(), SweepError> {
        let spec = |m: String| Err(SweepError::Spec(m));
        if self.runs == 0 || self.runs > MAX_RUNS {
            return spec(format!(
                "{}: give 1 to {MAX_RUNS}, got {}",
                name("runs"),
                self.runs
            ));
        }
        let instances = self
            .station_counts
            .len()
            .saturating_mul(self.runs)
            .saturating_mul(self.deltas.len());
        if instances > MAX_INSTANCES {
            return spec(format!(
                "{} x {} x {}: at most {} million instances in one sweep, got {instances} (shard it)",
                name("bs"),
                name("runs"),
                name("delta"),
                MAX_INSTANCES / 1_000_000
            ));
        }
        for (i, &d) in self.deltas.iter().enumerate() {
            crate::scenario::check_delta(&name(&format!("delta[{i}]")), d)?;
        }
        repeats(&name("bs"), &self.station_counts)?;
        repeats(&name("delta"), &self.deltas)
    }
}

/// Validates a sweep's base scenario once, with a one-station placeholder layout in place of its
/// stations (each layout draws its own), so that an error names the base's field.
pub fn check_base(base: &RawScenario) -> Result<crate::scenario::Scenario, ScenarioError> {
    let mut probe = base.clone();
    probe.stations.list.clear();
    probe.stations.random = Some(RawRandomLayout {
        count: 1,
        seed: Some(0),
    });
    probe.validate()
}

/// Most random layouts per station count in one sweep.
pub const MAX_RUNS: usize = 1_000_000;
/// Most planning instances (station counts x runs x deltas) in one sweep or shard.
pub const MAX_INSTANCES: usize = 10_000_000;
/// Most worker threads a sweep may be given.
pub const MAX_JOBS: usize = 1024;

/// Checks a worker-thread count: 1 to [`MAX_JOBS`]; `name` is the front end's name of the field.
pub fn check_jobs(name: &str, jobs: usize) -> Result<usize, SweepError> {
    if jobs == 0 || jobs > MAX_JOBS {
        return Err(SweepError::Spec(format!(
            "{name}: give 1 to {MAX_JOBS}, got {jobs}"
        )));
    }
    Ok(jobs)
}

fn repeats<T: PartialEq + std::fmt::Display>(name: &str, values: &[T]) -> Result<(), SweepError> {
    match values
        .iter()
        .enumerate()
        .find(|(k, v)| values[..*k].contains(v))
    {
        Some((_, v)) => Err(SweepError::Spec(format!("{name}: {v} is given twice"))),
        None => Ok(()),
    }
}

/// The seed of a layout: SplitMix64 of the base seed mixed with the station count and the run.
pub fn layout_seed(base_seed: u64, key: LayoutKey) -> u64 {
    let mut z = base_seed
        ^ (key.bs as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (key.run as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Parses `A..B:STEP` (inclusive), `A,B,C` or a single value. Values are rounded to 1e-9 so that
/// `0.1..0.9:0.1` gives 0.3, not 0.30000000000000004.
pub fn parse_range(text: &str) -> Result<Vec<f64>, String> {
    let bad = |why: &str| format!("`{text}`: {why} (expected A..B:STEP, A,B,C or one number)");
    let num = |s: &str| -> Result<f64, String> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{s}` is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad("not finite"))
        }
    };
    let round = |v: f64| (v * 1e9).round() / 1e9;
    if let Some((range, step)) = text.split_once(':') {
        let (a, b) = range.split_once("..").ok_or_else(|| bad("missing `..`"))?;
        let (a, b, step) = (num(a)?, num(b)?, num(step)?);
        if step <= 0.0 || b < a {
            return Err(bad("needs A <= B and STEP > 0"));
        }
        let n = ((b - a) / step + 1e-9).floor() as usize;
        if n > 100_000 {
            return Err(bad("too many values"));
        }
        Ok((0..=n).map(|k| round(a + k as f64 * step)).collect())
    } else {
        text.split(',').map(|s| num(s).map(round)).collect()
    }
}

/// Parses a list of station counts with the same syntax as [`parse_range`].
pub fn parse_counts(text: &str) -> Result<Vec<usize>, String> {
    parse_range(text)?
        .into_iter()
        .map(|v| {
            if v >= 1.0 && v.fract() == 0.0 && v <= 1e6 {
                Ok(v as usize)
            } else {
                Err(format!(
                    "`{text}`: station counts must be whole numbers >= 1, got {v}"
                ))
            }
        })
        .collect()
}

/// One row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Station count.
    pub bs: usize,
    /// Run index.
    pub run: usize,
    /// Seed of the layout.
    pub seed: u64,
    /// Delivery threshold.
    pub delta: f64,
    /// `optimal`, `infeasible` or `budget`.
    pub status: String,
    /// Moves of the planned path.
    pub hops: Option<usize>,
    /// Length of the planned path, m.
    pub length_m: Option<f64>,
    /// Flight time of the planned path, s.
    pub delay_s: Option<f64>,
    /// Expected delivery ratio of the planned path.
    pub delivery_ratio: Option<f64>,
    /// Length of the shortest path, m.
    pub shortest_length_m: Option<f64>,
    /// Proven lower bound on the hops.
    pub lower_bound_hops: Option<usize>,
    /// Wall-clock solve time; `None` when the sweep runs without timing.
    pub solve_ms: Option<f64>,
}

/// The header of `runs.csv`.
pub const RUNS_HEADER: &str = "bs,run,seed,delta,status,hops,length_m,delay_s,delivery_ratio,shortest_length_m,lower_bound_hops,solve_ms";

fn opt<T>(v: Option<T>, f: impl Fn(T) -> String) -> String {
    v.map(f).unwrap_or_default()
}

impl RunRow {
    /// The sort key: layout, then delta.
    pub fn key(&self) -> (usize, usize, u64) {
        (self.bs, self.run, (self.delta * 1e9).round() as u64)
    }

    /// The row as a CSV line, without the newline.
    pub fn to_csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.bs,
            self.run,
            self.seed,
            self.delta,
            self.status,
            opt(self.hops, |v| v.to_string()),
            opt(self.length_m, |v| format!("{v:.3}")),
            opt(self.delay_s, |v| format!("{v:.3}")),
            opt(self.delivery_ratio, |v| format!("{v:.6}")),
            opt(self.shortest_length_m, |v| format!("{v:.3}")),
            opt(self.lower_bound_hops, |v| v.to_string()),
            opt(self.solve_ms, |v| format!("{v:.3}")),
        )
    }

    /// The row at the precision of `runs.csv`, so that summaries of fresh rows and of rows read back
    /// (a resumed sweep, merged shards) are the same.
    pub fn quantized(self) -> RunRow {
        RunRow::parse(&self.to_csv()).unwrap_or(self)
    }

    /// Parses a line written by [`RunRow::to_csv`].
    pub fn parse(line: &str) -> Result<RunRow, String> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 12 {
            return Err(format!("expected 12 fields, found {}", f.len()));
        }
        fn req<T: std::str::FromStr>(s: &str, name: &str) -> Result<T, String> {
            s.parse().map_err(|_| format!("{name}: `{s}` is not valid"))
        }
        fn optional<T: std::str::FromStr>(s: &str, name: &str) -> Result<Option<T>, String> {
            if s.is_empty() {
                Ok(None)
            } else {
                req(s, name).map(Some)
            }
        }
        let status = f[4].to_string();
        if !matches!(status.as_str(), "optimal" | "infeasible" | "budget") {
            return Err(format!(
                "status: `{status}` is not optimal, infeasible or budget"
            ));
        }
        Ok(RunRow {
            bs: req(f[0], "bs")?,
            run: req(f[1], "run")?,
            seed: req(f[2], "seed")?,
            delta: req(f[3], "delta")?,
            status,
            hops: optional(f[5], "hops")?,
            length_m: optional(f[6], "length_m")?,
            delay_s: optional(f[7], "delay_s")?,
            delivery_ratio: optional(f[8], "delivery_ratio")?,
            shortest_length_m: optional(f[9], "shortest_length_m")?,
            lower_bound_hops: optional(f[10], "lower_bound_hops")?,
            solve_ms: optional(f[11], "solve_ms")?,
        })
    }
}

/// Why a row read back from a journal, a `runs.csv` or a shard cannot belong to the sweep.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RowError {
    /// A field of the row is outside the sweep's grid.
    #[error("{field} {value} is not in the sweep (allowed: {allowed})")]
    NotInGrid {
        /// `bs`, `run` or `delta`.
        field: &'static str,
        /// The row's value.
        value: String,
        /// The sweep's values.
        allowed: String,
    },
    /// The row's layout belongs to another shard.
    #[error("bs {bs} run {run} belongs to shard {owner}/{count}, not to shard {index}/{count}")]
    OtherShard {
        /// Station count.
        bs: usize,
        /// Run index.
        run: usize,
        /// The shard that owns the layout.
        owner: usize,
        /// The shard being read.
        index: usize,
        /// Shards in the sweep.
        count: usize,
    },
    /// The row's seed is not the seed of its layout ([`layout_seed`]).
    #[error("seed {found} is not the seed {expected} of layout bs {bs} run {run}")]
    WrongSeed {
        /// Station count.
        bs: usize,
        /// Run index.
        run: usize,
        /// The row's seed.
        found: u64,
        /// The layout's seed.
        expected: u64,
    },
    /// The row contradicts itself (the message names the fields).
    #[error("{0}")]
    Inconsistent(String),
}

/// Absolute tolerance on lengths and delays read back at the 3 decimals of `runs.csv` (half a unit
/// of the last digit, doubled), m or s.
const READ_BACK_TOL: f64 = 1e-3;

/// Tolerance on a delivery ratio read back at the 6 decimals of `runs.csv`.
const RATIO_TOL: f64 = 1e-6;

/// What every row of one sweep (or one shard of it) must satisfy: its layout, delta and seed come
/// from the sweep's grid, and its figures agree with each other and with the grid's move length.
#[derive(Clone, Debug)]
pub struct RowCheck {
    spec: SweepSpec,
    shard: Option<[usize; 2]>,
    move_length_m: f64,
    speed_m_per_s: f64,
    max_moves: f64,
    /// Whether the sweep's flights are the paper's (one layer, one speed): then every move is
    /// `sqrt(3) a` long and flown at one speed, which the length and delay checks rely on.
    flat: bool,
}

impl RowCheck {
    /// The check of the rows of `spec` (of shard `[index, count]` of it, if given) on an area of
    /// `width_m` x `height_m` cut in AUs of radius `au_radius_m`, flown at `speed_m_per_s`.
    ///
    /// Moves are `sqrt(3) a` long. A path is elementary, so it has fewer moves than the grid has
    /// AUs, at most `(X / 1.5 a + 2) (Y / sqrt(3) a + 2)` (columns 1.5 a apart, rows sqrt(3) a).
    pub fn new(
        spec: &SweepSpec,
        shard: Option<[usize; 2]>,
        (width_m, height_m, au_radius_m): (f64, f64, f64),
        speed_m_per_s: f64,
    ) -> RowCheck {
        let layout = trackplan_hex::HexLayout::new(au_radius_m);
        let max_moves = (width_m / (1.5 * au_radius_m) + 2.0).ceil()
            * (height_m / layout.move_length_m() + 2.0).ceil();
        RowCheck {
            spec: spec.clone(),
            shard,
            move_length_m: layout.move_length_m(),
            speed_m_per_s,
            max_moves,
            flat: true,
        }
    }

    /// The check of a sweep over `base` (its AU radius and speed; its stations are ignored).
    pub fn for_base(
        spec: &SweepSpec,
        shard: Option<[usize; 2]>,
        base: &RawScenario,
    ) -> Result<RowCheck, ScenarioError> {
        let scenario = probe(base).validate()?;
        let area = scenario.area();
        let mut check = RowCheck::new(
            spec,
            shard,
            (area.width_m, area.height_m, area.au_radius_m),
            scenario.uav().speed_m_per_s,
        );
        let flight = scenario.flight();
        if flight.is_3d() {
            // 3-D flights: moves of several lengths (vertical ones, take-off and landing) and
            // speeds, on a graph of layers x AUs + 2 nodes.
            check.flat = false;
            check.max_moves *= flight.altitudes_m.len() as f64 + 1.0;
        }
        Ok(check)
    }

    /// The layouts this check admits (the shard's, or all).
    pub fn layouts(&self) -> Vec<LayoutKey> {
        match self.shard {
            Some([i, n]) => self.spec.shard(i, n),
            None => self.spec.layouts(),
        }
    }

    /// Instances this check admits: layouts x deltas.
    pub fn instances(&self) -> usize {
        self.layouts().len() * self.spec.deltas.len()
    }

    /// Checks one row: grid, shard, seed, then consistency:
    /// - `optimal` has a path (hops, length, delay, ratio), `infeasible` none, `budget` all or none;
    /// - a path has fewer moves than the grid has AUs, `length = hops sqrt(3) a` and
    ///   `delay = length / S` (within the 3 decimals of the file, and the rounding of a sum of
    ///   that many moves), a delivery ratio in `[delta, 1]` (within 1e-6), and is no shorter than
    ///   the shortest path, itself a whole number of moves, as few;
    /// - the lower bound is at most the hops, and equal to them when optimal;
    /// - every number is finite and non-negative.
    pub fn check(&self, row: &RunRow) -> Result<(), RowError> {
        let spec = &self.spec;
        let Some(pos) = spec.station_counts.iter().position(|&b| b == row.bs) else {
            return Err(RowError::NotInGrid {
                field: "bs",
                value: row.bs.to_string(),
                allowed: join(&spec.station_counts),
            });
        };
        if row.run >= spec.runs {
            return Err(RowError::NotInGrid {
                field: "run",
                value: row.run.to_string(),
                allowed: format!("0 to {}", spec.runs - 1),
            });
        }
        // Exactly a delta of the grid (they are rounded to 1e-9 and written in full), so that a row
        // read back writes the bytes of a fresh one.
        if !spec.deltas.contains(&row.delta) {
            return Err(RowError::NotInGrid {
                field: "delta",
                value: row.delta.to_string(),
                allowed: join(&spec.deltas),
            });
        }
        if let Some([index, count]) = self.shard {
            let owner = (pos * spec.runs + row.run) % count;
            if owner != index {
                return Err(RowError::OtherShard {
                    bs: row.bs,
                    run: row.run,
                    owner,
                    index,
                    count,
                });
            }
        }
        let key = LayoutKey {
            bs: row.bs,
            run: row.run,
        };
        let expected = layout_seed(spec.seed, key);
        if row.seed != expected {
            return Err(RowError::WrongSeed {
                bs: row.bs,
                run: row.run,
                found: row.seed,
                expected,
            });
        }
        self.consistent(row).map_err(RowError::Inconsistent)
    }

    fn consistent(&self, row: &RunRow) -> Result<(), String> {
        for (name, v) in [
            ("length_m", row.length_m),
            ("delay_s", row.delay_s),
            ("delivery_ratio", row.delivery_ratio),
            ("shortest_length_m", row.shortest_length_m),
            ("solve_ms", row.solve_ms),
        ] {
            if let Some(v) = v {
                if !v.is_finite() || v.is_sign_negative() {
                    return Err(format!("{name} {v} is not a finite number >= 0"));
                }
            }
        }
        let path = [
            row.hops.is_some(),
            row.length_m.is_some(),
            row.delay_s.is_some(),
            row.delivery_ratio.is_some(),
        ];
        let has_path = path.iter().all(|&p| p);
        if !has_path && path.iter().any(|&p| p) {
            return Err(
                "hops, length_m, delay_s and delivery_ratio must be all given or all empty".into(),
            );
        }
        match (row.status.as_str(), has_path) {
            ("optimal", false) => return Err("status optimal without a path".into()),
            ("infeasible", true) => return Err("status infeasible with a path".into()),
            _ => {}
        }
        // The file's 3 decimals, and the rounding of a sum of at most max_moves moves (4e-16 is
        // about 2 units in the last place of an f64 per addition).
        let tol = |x: f64| READ_BACK_TOL + 4e-16 * self.max_moves * x.abs();
        if let (Some(hops), Some(length), Some(delay), Some(ratio)) =
            (row.hops, row.length_m, row.delay_s, row.delivery_ratio)
        {
            if hops == 0 || hops as f64 >= self.max_moves {
                return Err(format!(
                    "hops {hops} is not between 1 and the grid's AUs ({})",
                    self.max_moves
                ));
            }
            let expected = hops as f64 * self.move_length_m;
            if self.flat && (length - expected).abs() > tol(expected) {
                return Err(format!(
                    "length_m {length} is not hops {hops} x the move length {:.6} m (= {expected:.3})",
                    self.move_length_m
                ));
            }
            let expected_s = expected / self.speed_m_per_s;
            if self.flat && (delay - expected_s).abs() > tol(expected_s) {
                return Err(format!(
                    "delay_s {delay} is not length_m / speed (= {expected_s:.3})"
                ));
            }
            if ratio > 1.0 + RATIO_TOL || ratio < row.delta - RATIO_TOL {
                return Err(format!(
                    "delivery_ratio {ratio} is not in [delta {}, 1]",
                    row.delta
                ));
            }
            if let Some(shortest) = row.shortest_length_m {
                if length < shortest - tol(shortest) {
                    return Err(format!(
                        "length_m {length} is below the shortest length {shortest}"
                    ));
                }
            }
            match row.lower_bound_hops {
                Some(lb) if lb > hops => {
                    return Err(format!("lower_bound_hops {lb} exceeds hops {hops}"))
                }
                Some(lb) if self.flat && row.status == "optimal" && lb != hops => {
                    return Err(format!(
                        "status optimal with lower_bound_hops {lb} below hops {hops}"
                    ))
                }
                None if row.status == "optimal" => {
                    return Err("status optimal without lower_bound_hops".into())
                }
                _ => {}
            }
        }
        if let Some(shortest) = row.shortest_length_m {
            let moves = (shortest / self.move_length_m).round();
            if moves >= self.max_moves
                || (shortest - moves * self.move_length_m).abs() > tol(shortest)
            {
                return Err(format!(
                    "shortest_length_m {shortest} is not a whole number of moves of {:.6} m",
                    self.move_length_m
                ));
            }
        }
        Ok(())
    }
}

/// The key of a delta: nanounits, so that deltas read back from text compare exactly.
fn delta_key(d: f64) -> u64 {
    (d * 1e9).round() as u64
}

fn join<T: std::fmt::Display>(values: &[T]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The base scenario with a placeholder layout of one station, to validate everything else.
fn probe(base: &RawScenario) -> RawScenario {
    let mut probe = base.clone();
    probe.stations.list.clear();
    probe.stations.random = Some(RawRandomLayout {
        count: 1,
        seed: Some(0),
    });
    probe
}

/// FNV-1a (64-bit) of `text`: the fingerprint that ties a journal to its sweep's settings. It
/// identifies, it does not authenticate.
pub fn fingerprint(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The first line of a journal, before its fingerprint.
pub const JOURNAL_MAGIC: &str = "# trackplan sweep journal, settings ";

/// The head of a journal: a line with the fingerprint of the sweep's settings, then [`RUNS_HEADER`].
pub fn journal_header(fingerprint: u64) -> String {
    format!("{JOURNAL_MAGIC}{fingerprint:016x}\n{RUNS_HEADER}\n")
}

/// Why a journal or a `runs.csv` cannot be resumed or merged. Line numbers count from 1.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JournalError {
    /// Bytes that are not UTF-8 text.
    #[error("not text (invalid UTF-8 at byte {0})")]
    NotText(usize),
    /// A first line that is not a journal's.
    #[error(
        "line 1 is not `{JOURNAL_MAGIC}<fingerprint>`; not a journal of this version of trackplan"
    )]
    NoHeader,
    /// A journal of other settings.
    #[error("a journal of another sweep (settings {found}, this sweep's are {expected:016x})")]
    Foreign {
        /// The fingerprint in the file.
        found: String,
        /// This sweep's.
        expected: u64,
    },
    /// A line that is not [`RUNS_HEADER`] where it must be.
    #[error("line {0}: expected the header `{RUNS_HEADER}`")]
    NoColumns(usize),
    /// A line that is not a row.
    #[error("line {line}: {why}")]
    BadLine {
        /// Line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// A row that cannot belong to the sweep.
    #[error("line {line}: {error}")]
    BadRow {
        /// Line number.
        line: usize,
        /// What is wrong.
        error: RowError,
    },
    /// Two rows of one instance.
    #[error("line {line}: bs {bs} run {run} delta {delta} appears twice{}", if *.differ { " with different results" } else { "" })]
    Duplicate {
        /// Line number of the second one.
        line: usize,
        /// Station count.
        bs: usize,
        /// Run index.
        run: usize,
        /// Delta.
        delta: f64,
        /// Whether the two rows differ.
        differ: bool,
    },
    /// A file that does not end with a newline where a complete file is expected.
    #[error("the last line has no newline (the file was cut)")]
    Truncated,
}

/// The rows of a journal that can be resumed.
#[derive(Clone, Debug, PartialEq)]
pub struct JournalRows {
    /// Rows in file order, each checked.
    pub rows: Vec<RunRow>,
    /// Bytes of the file to keep: the complete, checked lines. 0 when even the head is missing or
    /// cut (the journal is then written anew).
    pub keep_len: usize,
}

fn text_of(bytes: &[u8]) -> Result<&str, JournalError> {
    std::str::from_utf8(bytes).map_err(|e| JournalError::NotText(e.valid_up_to()))
}

/// Parses and checks the rows of `lines` (numbered from `first_line`): each a row of `check`,
/// none repeated. An identical repetition is dropped when `allow_same` (a journal appended to
/// after a crash); any other is an error.
fn parse_rows<'a>(
    lines: impl Iterator<Item = &'a str>,
    first_line: usize,
    check: &RowCheck,
    allow_same: bool,
) -> Result<Vec<RunRow>, JournalError> {
    let mut seen: std::collections::HashMap<(usize, usize, u64), String> = Default::default();
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let line_no = first_line + k;
        let row =
            RunRow::parse(line).map_err(|why| JournalError::BadLine { line: line_no, why })?;
        check.check(&row).map_err(|error| JournalError::BadRow {
            line: line_no,
            error,
        })?;
        let text = row.to_csv();
        if let Some(old) = seen.get(&row.key()) {
            let differ = *old != text;
            if differ || !allow_same {
                return Err(JournalError::Duplicate {
                    line: line_no,
                    bs: row.bs,
                    run: row.run,
                    delta: row.delta,
                    differ,
                });
            }
            continue;
        }
        seen.insert(row.key(), text);
        rows.push(row);
    }
    Ok(rows)
}

/// Parses a journal written by a sweep whose settings have fingerprint `fingerprint`: the head
/// ([`journal_header`]), then rows, each checked by `check`. A last line without its newline was
/// being written when the sweep stopped and is dropped; so is a head cut short.
pub fn parse_journal(
    bytes: &[u8],
    fingerprint: u64,
    check: &RowCheck,
) -> Result<JournalRows, JournalError> {
    let text = text_of(bytes)?;
    let complete = text.rfind('\n').map(|k| k + 1).unwrap_or(0);
    let head = journal_header(fingerprint);
    if complete < head.len() {
        // Nothing but (part of) the head: the journal had just been created.
        if head.starts_with(text) {
            return Ok(JournalRows {
                rows: Vec::new(),
                keep_len: 0,
            });
        }
    }
    let mut lines = text[..complete].lines();
    let first = lines.next().unwrap_or(text);
    let Some(found) = first.strip_prefix(JOURNAL_MAGIC) else {
        return Err(JournalError::NoHeader);
    };
    if found != format!("{fingerprint:016x}") {
        return Err(JournalError::Foreign {
            found: found.chars().take(40).collect(),
            expected: fingerprint,
        });
    }
    if lines.next() != Some(RUNS_HEADER) {
        return Err(JournalError::NoColumns(2));
    }
    let rows = parse_rows(lines, 3, check, true)?;
    Ok(JournalRows {
        rows,
        keep_len: complete,
    })
}

/// Parses and checks a `runs.csv` of the sweep (or shard) of `check`: [`RUNS_HEADER`], then one
/// row per instance, none repeated, the file complete.
pub fn parse_runs(bytes: &[u8], check: &RowCheck) -> Result<Vec<RunRow>, JournalError> {
    let text = text_of(bytes)?;
    if !text.ends_with('\n') {
        return Err(JournalError::Truncated);
    }
    let mut lines = text.lines();
    if lines.next() != Some(RUNS_HEADER) {
        return Err(JournalError::NoColumns(1));
    }
    parse_rows(lines, 2, check, false)
}

/// Planning time per instance, quadratic in the AUs: `t = PLAN_S_PER_AU2 x AUs^2`, s. Measured
/// with `--jobs 1` on this project's 2-core development machine (shared, load about 8 per core):
/// mean 0.019 s at 986 AUs (250 m x 250 m, a = 5 m), 0.12 s at 3,900 AUs (500 m), 2.4 s at 15,500
/// AUs (1 km), over deltas 0.1 to 0.9 and 5 or 25 stations, the default 20 M-label budget.
pub const PLAN_S_PER_AU2: f64 = 1e-8;

/// Work per instance outside the search (graph, shortest path, bounds): `t = PREP_S_PER_AU x AUs`,
/// s; an upper bound of the easy instances above (0.3 ms at 986 AUs, 10 ms at 15,500 AUs).
pub const PREP_S_PER_AU: f64 = 2e-6;

/// Search time per label when an instance exhausts its label budget, s: 20 M labels took 9.6 to
/// 19 s at 15,500 AUs on the same machine.
pub const SEARCH_S_PER_LABEL: f64 = 1e-6;

/// Coverage time per AU and station, once per layout, s: 50 stations over 15,500 AUs took 0.2 s.
pub const COVERAGE_S_PER_AU_STATION: f64 = 3e-7;

/// Peak memory per worker thread and AU, bytes: 7.3 to 9.7 kB/AU measured (9.6 MB at 986 AUs, 31 MB
/// at 3,900, 114 MB at 15,500), doubled.
pub const MEMORY_B_PER_AU: f64 = 16_384.0;

/// The factor between the estimated work of a task and the time it asks for.
pub const TIME_SAFETY: f64 = 3.0;

/// The work a task should get when the task count is not given (before [`TIME_SAFETY`]), s.
pub const TARGET_TASK_S: f64 = 600.0;

/// What a sweep split over a job array needs per task, from its size ([`estimate_tasks`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskEstimate {
    /// AUs of the area, `X Y / (3 sqrt(3) / 2 a^2)` (edges not counted).
    pub aus: usize,
    /// Estimated time of one instance, s.
    pub instance_s: f64,
    /// Estimated coverage time of one layout of the largest station count, s.
    pub layout_s: f64,
    /// Estimated time of the whole sweep on one thread, s.
    pub total_s: f64,
    /// Tasks of the array.
    pub tasks: usize,
    /// Layouts of the largest task.
    pub layouts_per_task: usize,
    /// Instances of the largest task.
    pub instances_per_task: usize,
    /// Time to ask for per task, s: whole minutes, at least 10.
    pub task_time_s: u64,
    /// Memory to ask for per task, MB: a multiple of 64, at least 256.
    pub task_memory_mb: u64,
}

/// Estimates the time and memory of each task of `spec` split over `tasks` array tasks (or as many
/// as give each about [`TARGET_TASK_S`] of work, at most one per layout and 1,000), each task with
/// `threads` worker threads, on an area of `width_m` x `height_m` with AUs of radius `au_radius_m`,
/// planned with `budget`:
///
/// - instance: `t_i = min(PLAN_S_PER_AU2 AUs^2, labels SEARCH_S_PER_LABEL, budget_ms / 1000)
///   + PREP_S_PER_AU AUs`;
/// - layout: `t_l = COVERAGE_S_PER_AU_STATION AUs max(bs)`;
/// - task: `TIME_SAFETY (layouts t_l + instances t_i) / min(threads, layouts) + 120 s`, rounded up
///   to minutes, at least 10 minutes;
/// - memory: `64 MB + threads MEMORY_B_PER_AU AUs`, rounded up to 64 MB, at least 256 MB.
///
/// The constants were measured on one machine; a task that runs out of time is killed and resumes
/// its shard when the array is submitted again, so the estimate errs on the long side.
pub fn estimate_tasks(
    spec: &SweepSpec,
    (width_m, height_m, au_radius_m): (f64, f64, f64),
    budget: &Budget,
    threads: usize,
    tasks: Option<usize>,
) -> TaskEstimate {
    let layout = trackplan_hex::HexLayout::new(au_radius_m);
    let aus_f = (width_m * height_m / layout.area_m2()).ceil().max(1.0);
    let aus = aus_f.min(usize::MAX as f64) as usize;
    let mut search_s = PLAN_S_PER_AU2 * aus_f * aus_f;
    if let Some(labels) = budget.max_labels {
        search_s = search_s.min(labels as f64 * SEARCH_S_PER_LABEL);
    }
    if let Some(ms) = budget.time_ms {
        search_s = search_s.min(ms as f64 / 1000.0);
    }
    let instance_s = search_s + PREP_S_PER_AU * aus_f;
    let max_bs = spec.station_counts.iter().copied().max().unwrap_or(1) as f64;
    let layout_s = COVERAGE_S_PER_AU_STATION * aus_f * max_bs;
    let layouts = spec.layouts().len().max(1);
    let per_layout_s = layout_s + spec.deltas.len() as f64 * instance_s;
    let total_s = layouts as f64 * per_layout_s;
    let threads = threads.max(1);
    let tasks = tasks
        .unwrap_or_else(|| (total_s / (TARGET_TASK_S * threads as f64)).ceil() as usize)
        .clamp(1, layouts.min(1000));
    let layouts_per_task = layouts.div_ceil(tasks);
    let work_s = TIME_SAFETY * layouts_per_task as f64 * per_layout_s
        / threads.min(layouts_per_task) as f64
        + 120.0;
    let minutes = (work_s / 60.0).ceil().clamp(10.0, 1e9) as u64;
    let memory_mb = 64.0 + threads as f64 * MEMORY_B_PER_AU * aus_f / 1e6;
    let task_memory_mb = ((memory_mb / 64.0).ceil() as u64 * 64).max(256);
    TaskEstimate {
        aus,
        instance_s,
        layout_s,
        total_s,
        tasks,
        layouts_per_task,
        instances_per_task: layouts_per_task * spec.deltas.len(),
        task_time_s: minutes * 60,
        task_memory_mb,
    }
}

/// Computes the coverage of one layout once and plans every delta in `deltas` on it.
pub fn run_layout(
    base: &RawScenario,
    spec: &SweepSpec,
    key: LayoutKey,
    deltas: &[f64],
    budget: &Budget,
    timing: bool,
) -> Result<Vec<RunRow>, SweepError> {
    let seed = layout_seed(spec.seed, key);
    let mut raw = base.clone();
    raw.seed = seed;
    raw.stations.list.clear();
    raw.stations.random = Some(RawRandomLayout {
        count: key.bs,
        seed: Some(seed),
    });
    let scenario = raw.validate()?;
    let prepared = Prepared::new(scenario);
    let mut rows = Vec::with_capacity(deltas.len());
    for &delta in deltas {
        let request = PlanRequest::new()
            .with_delta(delta)?
            .with_budget(budget.clone());
        let plan = prepared.plan(&request)?;
        let planned = plan.planned();
        rows.push(
            RunRow {
                bs: key.bs,
                run: key.run,
                seed,
                delta,
                status: plan.status().as_str().to_string(),
                hops: planned.map(|p| p.hops),
                length_m: planned.map(|p| p.length_m),
                delay_s: planned.map(|p| p.delay_s),
                delivery_ratio: planned.map(|p| p.delivery_ratio),
                shortest_length_m: plan.shortest().map(|s| s.length_m),
                lower_bound_hops: plan.lower_bound_hops(),
                solve_ms: timing.then_some(plan.stats().solve_ms),
            }
            .quantized(),
        );
    }
    Ok(rows)
}

/// `runs.csv` from rows, sorted by key.
pub fn runs_csv(rows: &[RunRow]) -> String {
    let mut sorted: Vec<&RunRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.key());
    let mut out = String::from(RUNS_HEADER);
    out.push('\n');
    for r in sorted {
        out.push_str(&r.to_csv());
        out.push('\n');
    }
    out
}

/// One row of `summary.csv`: a (station count, delta) cell over its runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Station count.
    pub bs: usize,
    /// Delivery threshold.
    pub delta: f64,
    /// Runs in the cell.
    pub runs: usize,
    /// Share of runs with a path that meets delta.
    pub feasible_share: f64,
    /// Share of runs whose answer is proven (optimal or infeasible).
    pub proven_share: f64,
    /// Mean planned length over feasible runs, m.
    pub mean_length_m: Option<f64>,
    /// Median planned length over feasible runs, m.
    pub median_length_m: Option<f64>,
    /// 95% bootstrap interval of the mean length over feasible runs ([`bootstrap_mean_interval`]).
    pub ci95_low_m: Option<f64>,
    /// Upper end of that interval, m.
    pub ci95_high_m: Option<f64>,
    /// Mean of length / shortest length over feasible runs.
    pub mean_ratio_to_shortest: Option<f64>,
    /// Runs of the cell that the sweep should have and the rows lack (an incomplete merge).
    pub missing_runs: usize,
}

/// The header of `summary.csv`.
pub const SUMMARY_HEADER: &str = "bs,delta,runs,feasible_share,proven_share,mean_length_m,median_length_m,ci95_low_m,ci95_high_m,mean_ratio_to_shortest";

/// Summarizes rows per (station count, delta), in that order.
pub fn summarize(rows: &[RunRow]) -> Vec<SummaryRow> {
    let mut keys: Vec<(usize, u64)> = rows.iter().map(|r| (r.bs, r.key().2)).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|(bs, dk)| {
            let cell: Vec<&RunRow> = rows
                .iter()
                .filter(|r| r.bs == bs && r.key().2 == dk)
                .collect();
            let delta = cell[0].delta;
            let mut lengths: Vec<f64> = cell.iter().filter_map(|r| r.length_m).collect();
            lengths.sort_by(f64::total_cmp);
            let ratios: Vec<f64> = cell
                .iter()
                .filter_map(|r| Some(r.length_m? / r.shortest_length_m?))
                .filter(|v| v.is_finite())
                .collect();
            let n = lengths.len();
            let mean = (n > 0).then(|| lengths.iter().sum::<f64>() / n as f64);
            let median = (n > 0).then(|| {
                if n % 2 == 1 {
                    lengths[n / 2]
                } else {
                    (lengths[n / 2 - 1] + lengths[n / 2]) / 2.0
                }
            });
            let (lo, hi) = match bootstrap_mean_interval(&lengths, bs as u64 ^ dk) {
                Some((lo, hi)) => (Some(lo), Some(hi)),
                None => (None, None),
            };
            SummaryRow {
                bs,
                delta,
                runs: cell.len(),
                feasible_share: n as f64 / cell.len() as f64,
                proven_share: cell.iter().filter(|r| r.status != "budget").count() as f64
                    / cell.len() as f64,
                mean_length_m: mean,
                median_length_m: median,
                ci95_low_m: lo,
                ci95_high_m: hi,
                mean_ratio_to_shortest: (!ratios.is_empty())
                    .then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
                missing_runs: 0,
            }
        })
        .collect()
}

/// Summarizes rows per cell of the grid of `spec`: [`summarize`], plus, for every cell, the runs
/// it lacks, and a row with 0 runs for a cell that has none.
pub fn summarize_grid(rows: &[RunRow], spec: &SweepSpec) -> Vec<SummaryRow> {
    let mut out = summarize(rows);
    let mut counts = spec.station_counts.clone();
    counts.sort();
    counts.dedup();
    for &bs in &counts {
        for &delta in &spec.deltas {
            match out
                .iter_mut()
                .find(|r| r.bs == bs && delta_key(r.delta) == delta_key(delta))
            {
                Some(r) => r.missing_runs = spec.runs.saturating_sub(r.runs),
                None => out.push(SummaryRow {
                    bs,
                    delta,
                    runs: 0,
                    feasible_share: 0.0,
                    proven_share: 0.0,
                    mean_length_m: None,
                    median_length_m: None,
                    ci95_low_m: None,
                    ci95_high_m: None,
                    mean_ratio_to_shortest: None,
                    missing_runs: spec.runs,
                }),
            }
        }
    }
    out.sort_by_key(|r| (r.bs, delta_key(r.delta)));
    out
}

/// Resamples of the bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// 95% percentile-bootstrap interval of the mean of `values`: the 2.5% and 97.5% quantiles of the
/// means of [`BOOTSTRAP_RESAMPLES`] resamples with replacement, drawn from a ChaCha8 stream seeded
/// with `seed` (deterministic). Unlike a Student-t interval it never leaves the range of the data,
/// which matters for path lengths: they are skewed and bounded below by the shortest path.
/// `None` for no value; a single value gives a zero-width interval.
pub fn bootstrap_mean_interval(values: &[f64], seed: u64) -> Option<(f64, f64)> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    if n == 1 {
        return Some((values[0], values[0]));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| (0..n).map(|_| values[rng.random_range(0..n)]).sum::<f64>() / n as f64)
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| {
        means
            [((q * (BOOTSTRAP_RESAMPLES - 1) as f64).round() as usize).min(BOOTSTRAP_RESAMPLES - 1)]
    };
    Some((at(0.025), at(0.975)))
}

/// `summary.csv` from summary rows. When a row lacks runs ([`SummaryRow::missing_runs`]), the file
/// has a last column `missing_runs`, and the shares of a cell without runs are left empty; a
/// complete sweep's file has neither.
pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let incomplete = rows.iter().any(|r| r.missing_runs > 0);
    let mut out = String::from(SUMMARY_HEADER);
    if incomplete {
        out.push_str(",missing_runs");
    }
    out.push('\n');
    let o = |v: Option<f64>, p: usize| opt(v, |x| format!("{x:.p$}"));
    let share = |v: f64, runs: usize| {
        if runs == 0 {
            String::new()
        } else {
            format!("{v:.4}")
        }
    };
    for r in rows {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}",
            r.bs,
            r.delta,
            r.runs,
            share(r.feasible_share, r.runs),
            share(r.proven_share, r.runs),
            o(r.mean_length_m, 3),
            o(r.median_length_m, 3),
            o(r.ci95_low_m, 3),
            o(r.ci95_high_m, 3),
            o(r.mean_ratio_to_shortest, 4),
        ));
        if incomplete {
            out.push_str(&format!(",{}", r.missing_runs));
        }
        out.push('\n');
    }
    out
}

fn deltas_of(summary: &[SummaryRow]) -> Vec<f64> {
    let mut ds: Vec<f64> = summary.iter().map(|r| r.delta).collect();
    ds.sort_by(f64::total_cmp);
    ds.dedup();
    ds
}

/// Fig. 5: mean planned path length against the station count, one curve per delta of the sweep,
/// with 95% intervals.
pub fn figure5(summary: &[SummaryRow], title: &str) -> LineChart {
    let series = deltas_of(summary)
        .into_iter()
        .map(|d| {
            let cells: Vec<&SummaryRow> = summary
                .iter()
                .filter(|r| (r.delta - d).abs() < 1e-9 && r.mean_length_m.is_some())
                .collect();
            Series {
                label: format!("delta = {d}"),
                points: cells
                    .iter()
                    .map(|r| (r.bs as f64, r.mean_length_m.unwrap_or(f64::NAN)))
                    .collect(),
                intervals: cells
                    .iter()
                    .map(|r| Some((r.ci95_low_m?, r.ci95_high_m?)))
                    .collect(),
            }
        })
        .collect();
    LineChart {
        title: format!("Fig. 5: path length vs number of BSs ({title})"),
        x_label: "number of base stations".into(),
        y_label: "planned path length (m), mean and 95% interval".into(),
        series,
        y_range: None,
        x_integer: true,
    }
}

/// Fig. 6: share of runs with a feasible path (%) against the station count, one curve per delta.
pub fn figure6(summary: &[SummaryRow], title: &str) -> LineChart {
    let series = deltas_of(summary)
        .into_iter()
        .map(|d| {
            let cells: Vec<&SummaryRow> = summary
                .iter()
                .filter(|r| (r.delta - d).abs() < 1e-9)
                .collect();
            Series {
                label: format!("delta = {d}"),
                points: cells
                    .iter()
                    .map(|r| (r.bs as f64, 100.0 * r.feasible_share))
                    .collect(),
                intervals: vec![None; cells.len()],
            }
        })
        .collect();
    LineChart {
        title: format!("Fig. 6: admissible solutions ({title})"),
        x_label: "number of base stations".into(),
        y_label: "runs with a feasible path (%)".into(),
        series,
        // A little above 100%, so that curves at 100% are not drawn on the frame.
        y_range: Some((0.0, 104.0)),
        x_integer: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_exactly() {
        assert_eq!(
            parse_range("0.1..0.9:0.1").unwrap(),
            vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
        );
        assert_eq!(
            parse_counts("5..35:5").unwrap(),
            vec![5, 10, 15, 20, 25, 30, 35]
        );
        assert_eq!(parse_counts("5,7").unwrap(), vec![5, 7]);
        assert!(parse_counts("0.5").is_err());
        assert!(parse_range("1..0:1").is_err());
        assert!(parse_range("a").is_err());
    }

    #[test]
    fn shards_partition_the_layouts() {
        let spec = SweepSpec {
            station_counts: vec![5, 10, 15],
            deltas: vec![0.5],
            runs: 4,
            seed: 1,
        };
        let mut all: Vec<LayoutKey> = (0..3).flat_map(|i| spec.shard(i, 3)).collect();
        all.sort();
        assert_eq!(all, spec.layouts());
        assert_ne!(
            layout_seed(1, LayoutKey { bs: 5, run: 0 }),
            layout_seed(1, LayoutKey { bs: 5, run: 1 })
        );
    }

    #[test]
    fn bootstrap_interval_is_deterministic_and_shrinks_with_n() {
        let few: Vec<f64> = (0..5).map(|k| 400.0 + 50.0 * k as f64).collect();
        let many: Vec<f64> = (0..80).map(|k| 400.0 + 50.0 * (k % 5) as f64).collect();
        let a = bootstrap_mean_interval(&few, 3).unwrap();
        assert_eq!(Some(a), bootstrap_mean_interval(&few, 3));
        let b = bootstrap_mean_interval(&many, 3).unwrap();
        assert!(a.0 < 500.0 && 500.0 < a.1 && b.0 < 500.0 && 500.0 < b.1);
        assert!(b.1 - b.0 < (a.1 - a.0) / 2.0, "{a:?} {b:?}");
        assert_eq!(bootstrap_mean_interval(&[7.0], 1), Some((7.0, 7.0)));
        assert_eq!(bootstrap_mean_interval(&[], 1), None);
    }

    #[test]
    fn rows_round_trip_through_csv() {
        let row = RunRow {
            bs: 5,
            run: 3,
            seed: 42,
            delta: 0.3,
            status: "optimal".into(),
            hops: Some(30),
            length_m: Some(259.808),
            delay_s: Some(25.981),
            delivery_ratio: Some(0.5),
            shortest_length_m: Some(250.0),
            lower_bound_hops: Some(30),
            solve_ms: None,
        };
        assert_eq!(RunRow::parse(&row.to_csv()).unwrap(), row);
        assert!(RunRow::parse("5,3,42").is_err());
    }

    #[test]
    fn summary_counts_feasible_runs() {
        let mk = |run, len: Option<f64>| RunRow {
            bs: 5,
            run,
            seed: 0,
            delta: 0.5,
            status: if len.is_some() {
                "optimal"
            } else {
                "infeasible"
            }
            .into(),
            hops: len.map(|_| 1),
            length_m: len,
            delay_s: None,
            delivery_ratio: None,
            shortest_length_m: Some(100.0),
            lower_bound_hops: None,
            solve_ms: None,
        };
        let rows = vec![
            mk(0, Some(100.0)),
            mk(1, Some(200.0)),
            mk(2, None),
            mk(3, Some(300.0)),
        ];
        let s = summarize(&rows);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].feasible_share, 0.75);
        assert_eq!(s[0].median_length_m, Some(200.0));
        assert_eq!(s[0].mean_ratio_to_shortest, Some(2.0));
        let (lo, hi) = (s[0].ci95_low_m.unwrap(), s[0].ci95_high_m.unwrap());
        // Means of resamples of {100, 200, 300} lie in [100, 300]; the interval holds the mean.
        assert!(
            (100.0..200.0).contains(&lo) && (200.0..=300.0).contains(&hi),
            "{lo} {hi}"
        );
    }

    /// A check of the demo's geometry (a = 5 m, 10 m/s) on a 2 x 2 x 3 grid.
    fn demo_check(shard: Option<[usize; 2]>) -> (SweepSpec, RowCheck) {
        let spec = SweepSpec {
            station_counts: vec![5, 15],
            deltas: vec![0.5, 0.9],
            runs: 3,
            seed: 4,
        };
        let check = RowCheck::new(&spec, shard, (250.0, 250.0, 5.0), 10.0);
        (spec, check)
    }

    fn good_row(spec: &SweepSpec) -> RunRow {
        let key = LayoutKey { bs: 5, run: 1 };
        RunRow {
            bs: 5,
            run: 1,
            seed: layout_seed(spec.seed, key),
            delta: 0.5,
            status: "optimal".into(),
            hops: Some(45),
            // 45 x 5 sqrt(3) = 389.7114317 m, / 10 m/s = 38.971 s.
            length_m: Some(389.711),
            delay_s: Some(38.971),
            delivery_ratio: Some(0.655556),
            shortest_length_m: Some(389.711),
            lower_bound_hops: Some(45),
            solve_ms: None,
        }
    }

    #[test]
    fn row_check_accepts_real_rows_and_names_what_is_wrong() {
        let (spec, check) = demo_check(None);
        let row = good_row(&spec);
        assert_eq!(check.check(&row), Ok(()));
        let infeasible = RunRow {
            status: "infeasible".into(),
            hops: None,
            length_m: None,
            delay_s: None,
            delivery_ratio: None,
            lower_bound_hops: None,
            ..row.clone()
        };
        assert_eq!(check.check(&infeasible), Ok(()));
        // Found by the journal fuzz: an absurd shortest length passed a tolerance relative to it.
        let absurd = RunRow {
            shortest_length_m: Some(2_506_146_343_009_075.0),
            ..infeasible.clone()
        };
        assert!(check.check(&absurd).is_err());
        let long = RunRow {
            hops: Some(1_000_000),
            lower_bound_hops: Some(1_000_000),
            length_m: Some(8_660_254.038),
            delay_s: Some(866_025.404),
            ..row.clone()
        };
        assert!(check
            .check(&long)
            .unwrap_err()
            .to_string()
            .contains("grid's AUs"));
        let bad = |r: RunRow, needle: &str| {
            let e = check.check(&r).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        };
        bad(
            RunRow {
                delta: 0.15,
                ..row.clone()
            },
            "delta 0.15",
        );
        bad(
            RunRow {
                bs: 7,
                ..row.clone()
            },
            "bs 7",
        );
        bad(
            RunRow {
                run: 3,
                ..row.clone()
            },
            "run 3",
        );
        bad(
            RunRow {
                seed: row.seed ^ 1,
                ..row.clone()
            },
            "seed",
        );
        bad(
            RunRow {
                status: "infeasible".into(),
                ..row.clone()
            },
            "infeasible with a path",
        );
        bad(
            RunRow {
                hops: Some(46),
                lower_bound_hops: Some(46),
                ..row.clone()
            },
            "hops 46",
        );
        bad(
            RunRow {
                delay_s: Some(40.0),
                ..row.clone()
            },
            "delay_s",
        );
        bad(
            RunRow {
                delivery_ratio: Some(0.4),
                ..row.clone()
            },
            "delivery_ratio",
        );
        bad(
            RunRow {
                delivery_ratio: Some(f64::NAN),
                ..row.clone()
            },
            "finite",
        );
        bad(
            RunRow {
                lower_bound_hops: Some(44),
                ..row.clone()
            },
            "lower_bound_hops",
        );
        bad(
            RunRow {
                hops: None,
                ..row.clone()
            },
            "all given or all empty",
        );
        bad(
            RunRow {
                shortest_length_m: Some(380.0),
                ..row.clone()
            },
            "whole number of moves",
        );
        // Layout (5, 1) is the 2nd of the canonical order: shard 1 of 2.
        let (_, shard0) = demo_check(Some([0, 2]));
        let (_, shard1) = demo_check(Some([1, 2]));
        assert!(shard0
            .check(&row)
            .unwrap_err()
            .to_string()
            .contains("shard 1/2"));
        assert_eq!(shard1.check(&row), Ok(()));
        assert_eq!(shard1.instances() + shard0.instances(), spec.instances());
    }

    #[test]
    fn journals_resume_only_their_own_sweep() {
        let (spec, check) = demo_check(None);
        let row = good_row(&spec);
        let fp = fingerprint("settings");
        let head = journal_header(fp);
        let text = format!("{head}{}\n{}", row.to_csv(), &row.to_csv()[..9]);
        let parsed = parse_journal(text.as_bytes(), fp, &check).unwrap();
        assert_eq!(parsed.rows, vec![row.clone()]);
        assert_eq!(parsed.keep_len, head.len() + row.to_csv().len() + 1);
        // A head cut short is a new journal; another sweep's or none is refused.
        let cut = parse_journal(&head.as_bytes()[..10], fp, &check).unwrap();
        assert_eq!((cut.rows.len(), cut.keep_len), (0, 0));
        assert!(matches!(
            parse_journal(journal_header(fp + 1).as_bytes(), fp, &check),
            Err(JournalError::Foreign { .. })
        ));
        let bare = format!("{RUNS_HEADER}\n{}\n", row.to_csv());
        assert_eq!(
            parse_journal(bare.as_bytes(), fp, &check),
            Err(JournalError::NoHeader)
        );
        assert!(matches!(
            parse_journal(b"\xff\xfe\n", fp, &check),
            Err(JournalError::NotText(0))
        ));
        // The same row twice is kept once; two different rows of one instance are refused.
        let twice = format!("{head}{0}\n{0}\n", row.to_csv());
        assert_eq!(
            parse_journal(twice.as_bytes(), fp, &check)
                .unwrap()
                .rows
                .len(),
            1
        );
        let other = RunRow {
            delivery_ratio: Some(0.7),
            ..row.clone()
        };
        let clash = format!("{head}{}\n{}\n", row.to_csv(), other.to_csv());
        let e = parse_journal(clash.as_bytes(), fp, &check).unwrap_err();
        assert!(
            e.to_string().contains("line 4") && e.to_string().contains("different"),
            "{e}"
        );
        // runs.csv: complete, no repeats.
        let runs = format!("{RUNS_HEADER}\n{}\n", row.to_csv());
        assert_eq!(
            parse_runs(runs.as_bytes(), &check).unwrap(),
            vec![row.clone()]
        );
        assert_eq!(
            parse_runs(&runs.as_bytes()[..runs.len() - 1], &check),
            Err(JournalError::Truncated)
        );
        let rep = format!("{RUNS_HEADER}\n{0}\n{0}\n", row.to_csv());
        assert!(parse_runs(rep.as_bytes(), &check).is_err());
    }

    #[test]
    fn fingerprint_is_fnv1a() {
        // Published FNV-1a 64-bit test vectors (Fowler, Noll, Vo: "a" and "foobar").
        assert_eq!(fingerprint(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fingerprint("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fingerprint("foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_sweep_spec_is_checked_with_the_front_ends_names() {
        let ok = SweepSpec {
            station_counts: vec![5, 10],
            deltas: vec![0.1, 0.9],
            runs: 3,
            seed: 1,
        };
        let cli = |f: &str| format!("--{}", f.split('[').next().unwrap());
        assert!(ok.check(cli).is_ok());
        let msg = |spec: SweepSpec| spec.check(cli).unwrap_err().to_string();
        let runs0 = SweepSpec {
            runs: 0,
            ..ok.clone()
        };
        assert_eq!(msg(runs0), "--runs: give 1 to 1000000, got 0");
        let twice = SweepSpec {
            station_counts: vec![5, 10, 5],
            ..ok.clone()
        };
        assert_eq!(msg(twice), "--bs: 5 is given twice");
        let bad_delta = SweepSpec {
            deltas: vec![0.5, 1.5],
            ..ok.clone()
        };
        assert!(msg(bad_delta).starts_with("--delta"), "names the flag");
        let huge = SweepSpec {
            station_counts: (1..=100).collect(),
            runs: 1_000_000,
            ..ok.clone()
        };
        assert!(msg(huge).contains("at most 10 million"));
        assert!(check_jobs("--jobs", 0).is_err() && check_jobs("--jobs", 1025).is_err());
        assert_eq!(check_jobs("--jobs", 2).unwrap(), 2);
    }

    #[test]
    fn a_grid_summary_counts_what_is_missing() {
        let (spec, _) = demo_check(None);
        let row = good_row(&spec);
        let s = summarize_grid(&[row], &spec);
        assert_eq!(s.len(), 4, "every cell of 2 counts x 2 deltas");
        assert_eq!((s[0].bs, s[0].runs, s[0].missing_runs), (5, 1, 2));
        assert!(s[1..].iter().all(|r| r.runs == 0 && r.missing_runs == 3));
        let csv = summary_csv(&s);
        assert!(csv.lines().next().unwrap().ends_with(",missing_runs"));
        assert!(
            csv.lines().nth(2).unwrap().starts_with("5,0.9,0,,,"),
            "{csv}"
        );
        // A complete sweep's summary has no such column.
        let full: Vec<SummaryRow> = summarize(&[good_row(&spec)]);
        assert!(!summary_csv(&full).contains("missing"));
    }

    #[test]
    fn task_estimates_follow_the_stated_rule() {
        let spec = SweepSpec {
            station_counts: vec![5, 10, 15, 20, 25, 30, 35],
            deltas: (1..=9).map(|k| k as f64 / 10.0).collect(),
            runs: 20,
            seed: 1,
        };
        let budget = Budget {
            time_ms: None,
            max_labels: Some(20_000_000),
            ..Budget::default()
        };
        // The paper's area: 250 m x 250 m at a = 5 m, 62500 / 64.95 = 962.3 -> 963 AUs.
        let e = estimate_tasks(&spec, (250.0, 250.0, 5.0), &budget, 1, Some(10));
        assert_eq!(e.aus, 963);
        let inst = 1e-8 * 963.0f64.powi(2) + 2e-6 * 963.0;
        assert!((e.instance_s - inst).abs() < 1e-12);
        assert_eq!(
            (e.tasks, e.layouts_per_task, e.instances_per_task),
            (10, 14, 126)
        );
        let per_layout = 3e-7 * 963.0 * 35.0 + 9.0 * inst;
        assert!((e.total_s - 140.0 * per_layout).abs() < 1e-9);
        // 3 x 14 x 0.11 s + 120 s = 125 s: the 10-minute floor; 64 + 16 MB: the 256 MB floor.
        assert_eq!((e.task_time_s, e.task_memory_mb), (600, 256));
        // A 2 km square: 61,584 AUs, the search capped by 20 M labels x 1 us = 20 s.
        let big = estimate_tasks(&spec, (2000.0, 2000.0, 5.0), &budget, 2, None);
        assert!((big.instance_s - (20.0 + 2e-6 * big.aus as f64)).abs() < 1e-9);
        let per_layout = 3e-7 * big.aus as f64 * 35.0 + 9.0 * big.instance_s;
        let tasks = (140.0 * per_layout / 1200.0).ceil() as usize;
        assert_eq!(big.tasks, tasks);
        let minutes =
            ((3.0 * big.layouts_per_task as f64 * per_layout / 2.0 + 120.0) / 60.0).ceil();
        assert_eq!(big.task_time_s, minutes as u64 * 60);
        let mb = 64.0 + 2.0 * 16384.0 * big.aus as f64 / 1e6;
        assert_eq!(big.task_memory_mb, (mb / 64.0).ceil() as u64 * 64);
        // A time budget caps the instance; the task count never exceeds the layouts.
        let timed = Budget {
            time_ms: Some(1000),
            max_labels: None,
            ..Budget::default()
        };
        let t = estimate_tasks(&spec, (2000.0, 2000.0, 5.0), &timed, 1, Some(5000));
        assert!((t.instance_s - (1.0 + 2e-6 * t.aus as f64)).abs() < 1e-9);
        assert_eq!((t.tasks, t.layouts_per_task), (140, 1));
    }
}
