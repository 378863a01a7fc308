//! `trackplan.Plan`, `trackplan.Path` and `trackplan.SolveStats`: a plan's answer as Python
//! objects, its file (`to_json`) and its mission export.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use std::sync::Arc;
use trackplan::formats::{plan_file_json, PlanFileOptions};

use trackplan::geo::{LocalTangentPlane, MissionFormat};
use trackplan::missions::mission_file;
use trackplan::pipeline::Prepared;
use trackplan::plan::{PathReport, Plan};
use trackplan::scenario::Scenario;

use crate::columns::{f64s, frozen, i64s, Columns};
use crate::errors::{io_error, value_error};

/// Default time budget of `Scenario.plan`, ms: the domain's, as for the CLI.
pub use trackplan::budgets::DEFAULT_PLAN_BUDGET_MS;

/// What a plan needs of its scenario: the name for its file, the altitude and speed of a flat
/// flight, and the origin for its mission.
#[derive(Clone, Debug)]
pub struct PlanContext {
    name: String,
    altitude_m: f64,
    speed_m_per_s: f64,
    plane: Option<LocalTangentPlane>,
    prepared: Arc<Prepared>,
}

impl PlanContext {
    /// The context of a plan of `scenario`, prepared as `prepared`.
    pub fn of(scenario: &Scenario, prepared: Arc<Prepared>) -> PlanContext {
        PlanContext {
            name: scenario.name().to_string(),
            altitude_m: scenario.uav().altitude_m,
            speed_m_per_s: scenario.uav().speed_m_per_s,
            plane: scenario.plane(),
            prepared,
        }
    }
}

/// A path from O to D: its Area Units as numpy arrays (one entry per AU, O first) and its figures.
///
/// `x`, `y` are the AU centres (float64, metres east and north of the area's south-west corner);
/// `z` is the altitude above ground at each point (float64, m: 0 on the ground at O and D of a
/// 3-D flight); `speed` the speed of the move that reaches each point (float64, m/s: a climb or
/// descent rate for a vertical move, 0 at O); `t` the time since take-off (float64, s); `id`,
/// `q`, `r` (int64) are the nodes (AU ids for a flight at one altitude) and their axial
/// coordinates. The arrays are read-only: a plan does not change.
#[pyclass(frozen, name = "Path", module = "trackplan")]
pub struct PyPath {
    x: Py<PyArray1<f64>>,
    y: Py<PyArray1<f64>>,
    z: Py<PyArray1<f64>>,
    speed: Py<PyArray1<f64>>,
    t: Py<PyArray1<f64>>,
    id: Py<PyArray1<i64>>,
    q: Py<PyArray1<i64>>,
    r: Py<PyArray1<i64>>,
    /// Number of moves (one fewer than the points).
    #[pyo3(get)]
    hops: usize,
    /// Length along the AU centres, m.
    #[pyo3(get)]
    length_m: f64,
    /// Flight time (the sum of the move costs), s.
    #[pyo3(get)]
    delay_s: f64,
    /// Expected ratio of delivered position messages.
    #[pyo3(get)]
    delivery_ratio: f64,
}

impl PyPath {
    fn new(py: Python<'_>, report: &PathReport, context: &PlanContext) -> PyResult<PyPath> {
        let p = &report.path;
        // A flight at one altitude and speed: its points carry neither.
        let z = p
            .iter()
            .map(|q| q.flight.map_or(context.altitude_m, |f| f.z_m));
        let speed = p.iter().enumerate().map(|(k, q)| {
            q.flight
                .map_or(if k == 0 { 0.0 } else { context.speed_m_per_s }, |f| {
                    f.speed_m_per_s
                })
        });
        let mut t_s = 0.0;
        let t = std::iter::once(0.0).chain(report.move_times_s.iter().map(|dt| {
            t_s += dt;
            t_s
        }));
        Ok(PyPath {
            x: frozen(f64s(py, p.iter().map(|q| q.x_m))).unbind(),
            y: frozen(f64s(py, p.iter().map(|q| q.y_m))).unbind(),
            z: frozen(f64s(py, z)).unbind(),
            speed: frozen(f64s(py, speed)).unbind(),
            t: frozen(f64s(py, t)).unbind(),
            id: frozen(i64s(py, p.iter().map(|q| q.id as i64))).unbind(),
            q: frozen(i64s(py, p.iter().map(|q| q.q as i64))).unbind(),
            r: frozen(i64s(py, p.iter().map(|q| q.r as i64))).unbind(),
            hops: report.hops,
            length_m: report.length_m,
            delay_s: report.delay_s,
            delivery_ratio: report.delivery_ratio,
        })
    }
}

#[pymethods]
impl PyPath {
    /// Metres east of the area's south-west corner, one per AU (float64, read-only).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.x.bind(py).clone()
    }

    /// Metres north of the area's south-west corner, one per AU (float64, read-only).
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.y.bind(py).clone()
    }

    /// Altitude above ground at each point, m (float64, read-only).
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.z.bind(py).clone()
    }

    /// Speed of the move that reaches each point, m/s (float64, read-only; 0 at O).
    #[getter]
    fn speed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.speed.bind(py).clone()
    }

    /// Time since take-off at each point, s (float64, read-only).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.t.bind(py).clone()
    }

    /// The AU ids (int64, read-only).
    #[getter]
    fn id<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.id.bind(py).clone()
    }

    /// Axial columns of the AUs (int64, read-only).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.q.bind(py).clone()
    }

    /// Axial rows of the AUs (int64, read-only).
    #[getter]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.r.bind(py).clone()
    }

    /// The points as a `Table` with the columns `id`, `q`, `r`, `x`, `y`, `z`, `speed`, `t`.
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut t = Columns::new(py);
        t.add("id", self.id.bind(py))?;
        t.add("q", self.q.bind(py))?;
        t.add("r", self.r.bind(py))?;
        t.add("x", self.x.bind(py))?;
        t.add("y", self.y.bind(py))?;
        t.add("z", self.z.bind(py))?;
        t.add("speed", self.speed.bind(py))?;
        t.add("t", self.t.bind(py))?;
        t.into_table()
    }

    /// The number of points (AUs), `hops + 1`.
    fn __len__(&self) -> usize {
        self.hops + 1
    }

    fn __repr__(&self) -> String {
        format!(
            "Path(hops={}, length_m={:.1}, delay_s={:.1}, delivery_ratio={:.4})",
            self.hops, self.length_m, self.delay_s, self.delivery_ratio
        )
    }
}

/// The exact search's statistics.
#[pyclass(frozen, get_all, name = "SolveStats", module = "trackplan")]
pub struct PySolveStats {
    /// Wall-clock solve time, ms.
    solve_ms: f64,
    /// Labels (partial paths) the search created.
    labels: u64,
    /// Deepening iterations run.
    iterations: u64,
}

#[pymethods]
impl PySolveStats {
    fn __repr__(&self) -> String {
        format!(
            "SolveStats(solve_ms={:.3}, labels={}, iterations={})",
            self.solve_ms, self.labels, self.iterations
        )
    }
}

/// The answer of `Scenario.plan`: what was proven, the planned path and the shortest path.
///
/// `status` is `"optimal"` (the planned path is the fastest that meets delta), `"infeasible"`
/// (proven: no path meets delta; `reason` says why) or `"budget"` (the budget ran out: `path` is
/// the best found, if any, and `lower_bound_hops` a proven bound). Every figure that
/// `trackplan plan` reports is an attribute; `to_json()` is its `--out` file.
#[pyclass(frozen, name = "Plan", module = "trackplan")]
pub struct PyPlan {
    plan: Plan,
    context: PlanContext,
    path: Option<Py<PyPath>>,
    shortest: Option<Py<PyPath>>,
}

impl PyPlan {
    /// Wraps a library plan; converts its paths to arrays once.
    pub fn new(py: Python<'_>, plan: Plan, context: PlanContext) -> PyResult<PyPlan> {
        let path_of = |r: Option<&PathReport>| -> PyResult<Option<Py<PyPath>>> {
            r.map(|r| Py::new(py, PyPath::new(py, r, &context)?))
                .transpose()
        };
        Ok(PyPlan {
            path: path_of(plan.planned())?,
            shortest: path_of(plan.shortest())?,
            plan,
            context,
        })
    }
}

#[pymethods]
impl PyPlan {
    /// `"optimal"`, `"infeasible"` or `"budget"`.
    #[getter]
    fn status(&self) -> &'static str {
        self.plan.status().as_str()
    }

    /// Whether the answer is proven (optimal or infeasible), not cut by the budget.
    #[getter]
    fn proven(&self) -> bool {
        self.plan.status().is_proven()
    }

    /// Why there is no proven optimal path (`None` when optimal), as the CLI prints it.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.plan.reason().map(|r| r.to_string())
    }

    /// The delivery threshold planned for.
    #[getter]
    fn delta(&self) -> f64 {
        self.plan.delta()
    }

    /// The planned path (optimal, or the best found when the budget ran out); `None` when there
    /// is none.
    #[getter]
    fn path(&self, py: Python<'_>) -> Option<Py<PyPath>> {
        self.path.as_ref().map(|p| p.clone_ref(py))
    }

    /// The shortest path (Dijkstra on the move costs), whatever its delivery ratio; `None` when D
    /// cannot be reached.
    #[getter]
    fn shortest(&self, py: Python<'_>) -> Option<Py<PyPath>> {
        self.shortest.as_ref().map(|p| p.clone_ref(py))
    }

    /// Moves of the planned path (`None` without one).
    #[getter]
    fn hops(&self) -> Option<usize> {
        self.plan.planned().map(|p| p.hops)
    }

    /// Length of the planned path along the AU centres, m (`None` without one).
    #[getter]
    fn length_m(&self) -> Option<f64> {
        self.plan.planned().map(|p| p.length_m)
    }

    /// Flight time of the planned path, s (`None` without one).
    #[getter]
    fn delay_s(&self) -> Option<f64> {
        self.plan.planned().map(|p| p.delay_s)
    }

    /// Expected ratio of delivered position messages of the planned path (`None` without one).
    #[getter]
    fn delivery_ratio(&self) -> Option<f64> {
        self.plan.planned().map(|p| p.delivery_ratio)
    }

    /// Proven lower bound on the hops of any elementary path that meets delta (`None` when the
    /// search proved none).
    #[getter]
    fn lower_bound_hops(&self) -> Option<usize> {
        self.plan.lower_bound_hops()
    }

    /// The same as `lower_bound_hops`.
    #[getter]
    fn lower_bound(&self) -> Option<usize> {
        self.plan.lower_bound_hops()
    }

    /// Proven lower bound on the flight time of any path that meets every constraint, s (the
    /// bound of a 3-D flight, whose moves differ in time).
    #[getter]
    fn lower_bound_s(&self) -> Option<f64> {
        self.plan.lower_bound_s()
    }

    /// Energy of the planned flight, J (`None` without a path, or where the flight has no energy
    /// model: a flight at one altitude without a gap limit).
    #[getter]
    fn energy_j(&self) -> Option<f64> {
        self.plan
            .planned()
            .and_then(|p| p.flight)
            .map(|f| f.energy_j)
    }

    /// Battery left at D, Wh (`None` without a path or a battery).
    #[getter]
    fn battery_left_wh(&self) -> Option<f64> {
        self.plan
            .planned()
            .and_then(|p| p.flight)
            .and_then(|f| f.battery_left_wh)
    }

    /// Longest run of time in outage moves along the planned path, s (`None` as for `energy_j`).
    #[getter]
    fn longest_gap_s(&self) -> Option<f64> {
        self.plan
            .planned()
            .and_then(|p| p.flight)
            .map(|f| f.longest_gap_s)
    }

    /// The exact search's statistics: `solve_ms`, `labels`, `iterations`.
    #[getter]
    fn stats(&self) -> PySolveStats {
        let s = self.plan.stats();
        PySolveStats {
            solve_ms: s.solve_ms,
            labels: s.labels,
            iterations: s.iterations,
        }
    }

    /// The seed recorded in the plan (the scenario's).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.plan.seed()
    }

    /// The name of the planned scenario.
    #[getter]
    fn scenario(&self) -> &str {
        &self.context.name
    }

    /// The plan file: the same text as `trackplan plan --out FILE.json` (keys sorted, pretty,
    /// final newline). `timing=False` (the default) leaves `stats.solve_ms` null, like
    /// `--no-timing`, so that the text is reproducible byte for byte.
    #[pyo3(signature = (timing = false))]
    fn to_json(&self, timing: bool) -> String {
        plan_file_json(
            &self.plan,
            &PlanFileOptions {
                timing,
                scenario: Some(&self.context.name),
                simulation: None,
                legs: None,
            },
        )
    }

    /// Writes the planned path as a mission file, chosen by the extension of `path`: `.plan`
    /// (QGroundControl), `.waypoints` (Mission Planner), `.kml` or `.geojson`; the same bytes as
    /// `trackplan plan --export PATH`.
    ///
    /// The waypoints need a geographic origin for the area's south-west corner: the scenario's
    /// `[geo]` table, or `origin=(lat_deg, lon_deg)` (which takes precedence, at ground altitude
    /// 0). Raises `ValueError` for an unknown extension, a missing or invalid origin, or a plan
    /// without a path; `OSError` when the file cannot be written.
    #[pyo3(signature = (path, origin = None))]
    fn export(&self, path: PathBuf, origin: Option<(f64, f64)>) -> PyResult<()> {
        let text = self.mission_text(&path, origin)?;
        std::fs::write(&path, text).map_err(|e| io_error(&path, e))
    }

    fn __repr__(&self) -> String {
        match self.plan.planned() {
            Some(p) => format!(
                "Plan(status={:?}, delta={}, hops={}, length_m={:.1}, delivery_ratio={:.4})",
                self.status(),
                self.plan.delta(),
                p.hops,
                p.length_m,
                p.delivery_ratio
            ),
            None => format!(
                "Plan(status={:?}, delta={}, no path)",
                self.status(),
                self.plan.delta()
            ),
        }
    }
}

impl PyPlan {
    fn mission_text(&self, path: &std::path::Path, origin: Option<(f64, f64)>) -> PyResult<String> {
        let format = MissionFormat::from_path(path).map_err(value_error)?;
        let plane = match (origin, self.context.plane) {
            (Some((lat, lon)), _) => LocalTangentPlane::new(lat, lon, 0.0)
                .map_err(|e| value_error(format!("origin: {e}")))?,
            (None, Some(plane)) => plane,
            (None, None) => {
                return Err(value_error(
                    "origin: the scenario has no [geo] table; give origin=(lat_deg, lon_deg)",
                ))
            }
        };
        let Some(planned) = self.plan.planned().filter(|p| !p.path.is_empty()) else {
            return Err(value_error(format!(
                "export: there is no planned path to export (status {})",
                self.plan.status()
            )));
        };
        let name = format!(
            "trackplan {} delta {}",
            self.context.name,
            self.plan.delta()
        );
        mission_file(
            &self.context.prepared,
            planned,
            &plane,
            format,
            trackplan::missions::mission_options(self.context.prepared.scenario()),
            name,
        )
        .map(|m| m.text)
        .map_err(value_error)
    }
}
