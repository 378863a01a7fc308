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

use crate::pipeline::{plan, PlanningError, Prepared};
use crate::scenario::{RawRandomLayout, RawScenario, ScenarioError};

/// Why a layout of a sweep could not be run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The layout's scenario is invalid (the message names the field).
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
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
    let mut instance = prepared.instance();
    let mut rows = Vec::with_capacity(deltas.len());
    for &delta in deltas {
        instance.delta = delta;
        let plan = plan(&instance, budget)?;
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
            }
        })
        .collect()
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

/// `summary.csv` from summary rows.
pub fn summary_csv(rows: &[SummaryRow]) -> String {
    let mut out = String::from(SUMMARY_HEADER);
    out.push('\n');
    let o = |v: Option<f64>, p: usize| opt(v, |x| format!("{x:.p$}"));
    for r in rows {
        out.push_str(&format!(
            "{},{},{},{:.4},{:.4},{},{},{},{},{}\n",
            r.bs,
            r.delta,
            r.runs,
            r.feasible_share,
            r.proven_share,
            o(r.mean_length_m, 3),
            o(r.median_length_m, 3),
            o(r.ci95_low_m, 3),
            o(r.ci95_high_m, 3),
            o(r.mean_ratio_to_shortest, 4),
        ));
    }
    out
}

fn deltas_of(summary: &[SummaryRow], wanted: Option<&[f64]>) -> Vec<f64> {
    let mut ds: Vec<f64> = summary.iter().map(|r| r.delta).collect();
    ds.sort_by(f64::total_cmp);
    ds.dedup();
    if let Some(w) = wanted {
        let kept: Vec<f64> = ds
            .iter()
            .copied()
            .filter(|d| w.iter().any(|x| (x - d).abs() < 1e-9))
            .collect();
        if !kept.is_empty() {
            return kept;
        }
    }
    ds
}

/// Fig. 5: mean planned path length against the station count, one curve per delta in
/// {0.2, 0.4, 0.6, 0.8} (all deltas if the sweep has none of those), with 95% intervals.
pub fn figure5(summary: &[SummaryRow], title: &str) -> LineChart {
    let series = deltas_of(summary, Some(&[0.2, 0.4, 0.6, 0.8]))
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
    }
}

/// Fig. 6: share of runs with a feasible path (%) against the station count, one curve per delta.
pub fn figure6(summary: &[SummaryRow], title: &str) -> LineChart {
    let series = deltas_of(summary, None)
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
        y_range: Some((0.0, 100.0)),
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
}
