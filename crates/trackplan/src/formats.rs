//! The output files as strings: the coverage table (CSV, JSON) and the plan (JSON).
//!
//! These formats are a compatibility promise (the README documents them): the serialisation structs
//! live here, at the edge, and the domain types do not change them.

use serde::Serialize;

use crate::coverage::CoverageMap;
use crate::pipeline::{PathPoint, PathReport, Plan};
use crate::simulate::SimulationReport;

/// The header of the coverage CSV.
pub const COVERAGE_CSV_HEADER: &str =
    "id,q,r,x_m,y_m,serving_bs,rx_power_dbm,sinr_db,mcs,ber,frame_success,p_loss";

/// The coverage CSV: one row per AU, in id order, with the columns of [`COVERAGE_CSV_HEADER`].
/// Positions and dB values have 4 decimals; probabilities are in shortest exponent form; `mcs` is
/// empty where there is no link.
pub fn coverage_csv(coverage: &CoverageMap) -> String {
    let mut out = String::from(COVERAGE_CSV_HEADER);
    out.push('\n');
    for c in coverage.cells() {
        out.push_str(&format!(
            "{},{},{},{:.4},{:.4},{},{:.4},{:.4},{},{:e},{:e},{:e}\n",
            c.id,
            c.q,
            c.r,
            c.x_m,
            c.y_m,
            c.serving_bs,
            c.rx_power_dbm,
            c.sinr_db,
            c.mcs.map(|m| m.to_string()).unwrap_or_default(),
            c.ber,
            c.frame_success,
            c.p_loss
        ));
    }
    out
}

/// The coverage JSON: an array of objects with the CSV's columns (`mcs` null where there is no link).
pub fn coverage_json(coverage: &CoverageMap) -> String {
    pretty(&coverage.cells())
}

/// The plan as written to JSON: the planned path's fields flattened beside the status, then the
/// shortest path and the statistics.
#[derive(Serialize)]
struct PlanJson<'a> {
    status: &'static str,
    reason: Option<String>,
    delta: f64,
    path: &'a [PathPoint],
    hops: Option<usize>,
    length_m: Option<f64>,
    delay_s: Option<f64>,
    delivery_ratio: Option<f64>,
    lower_bound_hops: Option<usize>,
    shortest: Option<&'a PathReport>,
    stats: StatsJson,
    seed: Option<u64>,
}

#[derive(Serialize)]
struct StatsJson {
    /// `None` where the output must be reproducible byte for byte.
    solve_ms: Option<f64>,
    labels: u64,
    iterations: u64,
}

impl<'a> PlanJson<'a> {
    fn new(plan: &'a Plan, timing: bool) -> PlanJson<'a> {
        let planned = plan.planned();
        let stats = plan.stats();
        PlanJson {
            status: plan.status().as_str(),
            reason: plan.reason().map(|r| r.to_string()),
            delta: plan.delta(),
            path: planned.map(|p| p.path.as_slice()).unwrap_or_default(),
            hops: planned.map(|p| p.hops),
            length_m: planned.map(|p| p.length_m),
            delay_s: planned.map(|p| p.delay_s),
            delivery_ratio: planned.map(|p| p.delivery_ratio),
            lower_bound_hops: plan.lower_bound_hops(),
            shortest: plan.shortest(),
            stats: StatsJson {
                solve_ms: timing.then_some(stats.solve_ms),
                labels: stats.labels,
                iterations: stats.iterations,
            },
            seed: plan.seed(),
        }
    }
}

/// What `trackplan plan --out` records beside the plan.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlanFileOptions<'a> {
    /// Record the wall-clock solve time (`false`: `stats.solve_ms` is null, for reproducible bytes).
    pub timing: bool,
    /// The scenario's name, when planning a scenario (not an instance file).
    pub scenario: Option<&'a str>,
    /// The Monte Carlo check of the plan, if one was run.
    pub simulation: Option<&'a SimulationReport>,
}

/// The plan file of `trackplan plan --out`: the plan's fields with `scenario` and `simulation`
/// added, keys in alphabetical order at every level, pretty-printed, with a final newline.
pub fn plan_file_json(plan: &Plan, options: &PlanFileOptions) -> String {
    let mut value = serde_json::to_value(PlanJson::new(plan, options.timing))
        .expect("a plan serialises to JSON");
    if let Some(name) = options.scenario {
        value["scenario"] = serde_json::Value::String(name.to_string());
    }
    if let Some(sim) = options.simulation {
        value["simulation"] = serde_json::to_value(sim).expect("a simulation serialises to JSON");
    }
    pretty(&value)
}

/// A plan as the demo writes it: the plan's fields in their documented order, no timing,
/// pretty-printed, with a final newline.
pub fn plan_json(plan: &Plan) -> String {
    pretty(&PlanJson::new(plan, false))
}

fn pretty<T: Serialize + ?Sized>(value: &T) -> String {
    let mut text = serde_json::to_string_pretty(value).expect("outputs serialise to JSON");
    text.push('\n');
    text
}
