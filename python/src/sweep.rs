//! `trackplan.sweep`: the experiments of the paper's Section 4, through the library's
//! `sweep::run_layout` and `sweep::summarize`, as a table of numpy columns.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use rayon::prelude::*;
use trackplan::scenario::{Preset, RawScenario, DEFAULT_SEED, DEFAULT_STATION_COUNT};
use trackplan::sweep::{
    parse_counts, parse_range, run_layout, summarize, RunRow, SummaryRow, SweepError, SweepSpec,
};

use crate::columns::{f64_opt, f64s, i64_opt, i64s, strs, u64s, Columns};
use crate::errors::{non_negative, value_error};
use crate::scenario::{budget_of, PyScenario};
use crate::work::{self, OnInterrupt};

/// Default label budget of a sweep: the domain's, as for the CLI.
pub use trackplan::budgets::DEFAULT_SWEEP_BUDGET_LABELS;

/// A list argument: a sequence of numbers, or the CLI's text form (`"5..35:5"`, `"5,10,15"`).
fn numbers(arg: &Bound<'_, PyAny>, field: &str, counts: bool) -> PyResult<Vec<f64>> {
    if let Ok(s) = arg.cast::<PyString>() {
        let text = s.to_str()?;
        let parsed = if counts {
            parse_counts(text).map(|v| v.into_iter().map(|c| c as f64).collect())
        } else {
            parse_range(text)
        };
        return parsed.map_err(|e| value_error(format!("{field}: {e}")));
    }
    arg.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{field}: give a sequence of numbers or a range such as \"5..35:5\""
        ))
    })
}

fn station_counts(arg: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(arg) = arg else {
        return Ok((1..=7).map(|k| 5 * k).collect());
    };
    numbers(arg, "bs", true)?
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            if v >= 1.0 && v.fract() == 0.0 && v <= 1e6 {
                Ok(v as usize)
            } else {
                Err(value_error(format!(
                    "bs[{i}]: station counts must be whole numbers in [1, 1000000], got {v}"
                )))
            }
        })
        .collect()
}

fn deltas_of(arg: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
    let deltas = match arg {
        None => (1..=9).map(|k| k as f64 / 10.0).collect(),
        Some(arg) => numbers(arg, "deltas", false)?,
    };
    Ok(deltas)
}

fn base_of(arg: &Bound<'_, PyAny>) -> PyResult<RawScenario> {
    if let Ok(s) = arg.cast::<PyScenario>() {
        return Ok(s.get().raw.clone());
    }
    if let Ok(name) = arg.extract::<String>() {
        let preset: Preset = name.parse().map_err(value_error)?;
        return Ok(RawScenario::preset(
            preset,
            DEFAULT_STATION_COUNT,
            DEFAULT_SEED,
        ));
    }
    Err(PyTypeError::new_err(
        "scenario: give a preset name (\"paper\", \"demo\") or a trackplan.Scenario",
    ))
}

/// Runs a sweep: for every station count in `bs` and every run, a random layout of that many
/// stations (its seed derived from `seed`, the count and the run, as in `trackplan sweep`), its
/// loss map computed once, and every delta in `deltas` planned on it.
///
/// - `scenario`: a preset name (`"paper"`, `"demo"`) or a `Scenario`, whose stations are replaced
///   by the random layouts;
/// - `bs`, `deltas`: sequences of numbers, or the CLI's text (`"5..35:5"`, `"0.2,0.4"`); the
///   defaults are the CLI's (`5..35:5` and `0.1..0.9:0.1`);
/// - `runs`: layouts per station count; `seed`: the base seed;
/// - `budget_ms`, `budget_labels`: the search budget of every instance (`None` or 0: no limit;
///   the default is the CLI's 20 million labels and no time limit, deterministic);
/// - `jobs`: worker threads (`None`: all cores); `timing`: fill `solve_ms` (else NaN, so that
///   the table is reproducible);
/// - `table`: `"summary"` (default: one row per station count and delta, the columns of
///   `summary.csv`) or `"runs"` (one row per instance, the columns of `runs.csv`).
///
/// Returns a `Table` (a `dict` of numpy columns, `pandas.DataFrame(table)`-ready). Missing values
/// are NaN in float columns and -1 in integer ones (`hops`, `lower_bound_hops`); rows are those
/// of the CLI's files, at their precision (the rows are rounded as `runs.csv` writes them).
///
/// Summary columns: `bs`, `runs` (int64), `delta`, `feasible_share`, `proven_share`,
/// `mean_length_m`, `median_length_m`, `ci95_low_m`, `ci95_high_m`, `mean_ratio_to_shortest`
/// (float64). Runs columns: `bs`, `run` (int64), `seed` (uint64), `delta` (float64), `status`
/// (str), `hops` (int64), `length_m`, `delay_s`, `delivery_ratio`, `shortest_length_m` (float64),
/// `lower_bound_hops` (int64), `solve_ms` (float64).
///
/// Runs with the GIL released; Ctrl-C raises `KeyboardInterrupt` after the layouts being planned
/// finish (no new layout starts), and nothing is returned.
#[pyfunction]
#[pyo3(
    signature = (scenario, bs = None, deltas = None, runs = 20, seed = 1, *, budget_ms = None, budget_labels = Some(DEFAULT_SWEEP_BUDGET_LABELS as i64), jobs = None, timing = false, table = "summary"),
    text_signature = "(scenario, bs=None, deltas=None, runs=20, seed=1, *, budget_ms=None, budget_labels=20000000, jobs=None, timing=False, table='summary')"
)]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    bs: Option<&Bound<'py, PyAny>>,
    deltas: Option<&Bound<'py, PyAny>>,
    runs: i64,
    seed: i64,
    budget_ms: Option<i64>,
    budget_labels: Option<i64>,
    jobs: Option<i64>,
    timing: bool,
    table: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let base = base_of(scenario)?;
    if table != "summary" && table != "runs" {
        return Err(value_error(format!(
            "table: give \"summary\" or \"runs\", got {table:?}"
        )));
    }
    trackplan::sweep::check_base(&base).map_err(|e| value_error(format!("scenario: {e}")))?;
    let spec = SweepSpec {
        station_counts: station_counts(bs)?,
        deltas: deltas_of(deltas)?,
        runs: non_negative("runs", runs)? as usize,
        seed: non_negative("seed", seed)?,
    };
    // The domain's rule, with Python's argument names.
    spec.check(|field| match field.strip_prefix("delta") {
        Some(index) => format!("deltas{index}"),
        None => field.to_string(),
    })
    .map_err(value_error)?;
    let budget = budget_of(budget_ms, budget_labels)?;
    let threads = match jobs {
        None => 0,
        Some(j) => {
            let j = usize::try_from(j).map_err(|_| {
                value_error(format!(
                    "jobs: give 1 to {}, got {j}",
                    trackplan::sweep::MAX_JOBS
                ))
            })?;
            trackplan::sweep::check_jobs("jobs", j).map_err(value_error)?
        }
    };
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let stop = move || cancel.store(true, Ordering::Relaxed);
    let rows = work::run(py, OnInterrupt::CancelAndJoin(&stop), move || {
        run_all(&base, &spec, &budget, timing, threads, &flag)
    })??;
    let mut t = Columns::new(py);
    if table == "runs" {
        runs_columns(py, &mut t, &rows)?;
    } else {
        summary_columns(py, &mut t, &summarize(&rows))?;
    }
    t.into_table()
}

/// Plans every layout on a pool of `threads` threads (0: all cores), skipping the layouts not
/// started when `cancel` is set. Rows come back sorted by (station count, run, delta), the order
/// of the CLI's `runs.csv`.
fn run_all(
    base: &RawScenario,
    spec: &SweepSpec,
    budget: &trackplan::planner::Budget,
    timing: bool,
    threads: usize,
    cancel: &AtomicBool,
) -> PyResult<Vec<RunRow>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("trackplan-sweep-{i}"))
        .build()
        .map_err(|e| value_error(format!("jobs: cannot start the worker threads: {e}")))?;
    let layouts = spec.layouts();
    let done: Result<Vec<Option<Vec<RunRow>>>, SweepError> = pool.install(|| {
        layouts
            .par_iter()
            .map(|&layout| {
                if cancel.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                run_layout(base, spec, layout, &spec.deltas, budget, timing).map(Some)
            })
            .collect()
    });
    let mut rows: Vec<RunRow> = done
        .map_err(value_error)?
        .into_iter()
        .flatten()
        .flatten()
        .collect();
    rows.sort_by_key(|r| r.key());
    Ok(rows)
}

fn runs_columns<'py>(py: Python<'py>, t: &mut Columns<'py>, rows: &[RunRow]) -> PyResult<()> {
    t.add("bs", i64s(py, rows.iter().map(|r| r.bs as i64)))?;
    t.add("run", i64s(py, rows.iter().map(|r| r.run as i64)))?;
    t.add("seed", u64s(py, rows.iter().map(|r| r.seed)))?;
    t.add("delta", f64s(py, rows.iter().map(|r| r.delta)))?;
    t.add(
        "status",
        strs(py, rows.iter().map(|r| r.status.as_str()).collect())?,
    )?;
    t.add("hops", i64_opt(py, rows.iter().map(|r| r.hops)))?;
    t.add("length_m", f64_opt(py, rows.iter().map(|r| r.length_m)))?;
    t.add("delay_s", f64_opt(py, rows.iter().map(|r| r.delay_s)))?;
    t.add(
        "delivery_ratio",
        f64_opt(py, rows.iter().map(|r| r.delivery_ratio)),
    )?;
    t.add(
        "shortest_length_m",
        f64_opt(py, rows.iter().map(|r| r.shortest_length_m)),
    )?;
    t.add(
        "lower_bound_hops",
        i64_opt(py, rows.iter().map(|r| r.lower_bound_hops)),
    )?;
    t.add("solve_ms", f64_opt(py, rows.iter().map(|r| r.solve_ms)))?;
    Ok(())
}

fn summary_columns<'py>(
    py: Python<'py>,
    t: &mut Columns<'py>,
    rows: &[SummaryRow],
) -> PyResult<()> {
    t.add("bs", i64s(py, rows.iter().map(|r| r.bs as i64)))?;
    t.add("delta", f64s(py, rows.iter().map(|r| r.delta)))?;
    t.add("runs", i64s(py, rows.iter().map(|r| r.runs as i64)))?;
    t.add(
        "feasible_share",
        f64s(py, rows.iter().map(|r| r.feasible_share)),
    )?;
    t.add(
        "proven_share",
        f64s(py, rows.iter().map(|r| r.proven_share)),
    )?;
    t.add(
        "mean_length_m",
        f64_opt(py, rows.iter().map(|r| r.mean_length_m)),
    )?;
    t.add(
        "median_length_m",
        f64_opt(py, rows.iter().map(|r| r.median_length_m)),
    )?;
    t.add("ci95_low_m", f64_opt(py, rows.iter().map(|r| r.ci95_low_m)))?;
    t.add(
        "ci95_high_m",
        f64_opt(py, rows.iter().map(|r| r.ci95_high_m)),
    )?;
    t.add(
        "mean_ratio_to_shortest",
        f64_opt(py, rows.iter().map(|r| r.mean_ratio_to_shortest)),
    )?;
    Ok(())
}
