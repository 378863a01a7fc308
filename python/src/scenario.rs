//! `trackplan.Scenario`: a validated scenario, its loss map and its plans.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use pyo3::prelude::*;
use pyo3::types::PyString;
use trackplan::coverage::CoverageMap;
use trackplan::pipeline::{PlanRequest, Prepared};
use trackplan::planner::Budget;
use trackplan::scenario::{self, Preset, RawScenario, Scenario};

use crate::columns::{f64s, i64_opt, i64s, Columns};
use crate::errors::{io_error, non_negative, value_error};
use crate::plan::{PlanContext, PyPlan, DEFAULT_PLAN_BUDGET_MS};
use crate::work::{self, OnInterrupt};

/// A validated scenario: the area, the drone, the radio, the base stations and the mission.
///
/// Build one with `Scenario.preset(...)` or `Scenario.from_toml(...)`; a scenario never changes
/// (`with_delta` and `with_altitude` return new ones). Its loss map is computed once, on the first
/// call that needs it, and shared by later `coverage()` and `plan()` calls.
#[pyclass(frozen, name = "Scenario", module = "trackplan")]
pub struct PyScenario {
    /// The scenario as written (kept to derive changed scenarios through the same validation).
    pub raw: RawScenario,
    /// The validated scenario.
    pub scenario: Arc<Scenario>,
    prepared: OnceLock<Arc<Prepared>>,
    /// The folder the maps it names (`[terrain] dem`, `[buildings] file`) are read from: the
    /// scenario file's (`None`: the working folder).
    dir: Option<PathBuf>,
}

impl PyScenario {
    /// Validates `raw`; a refused field raises `ValueError` naming it.
    pub fn from_raw(raw: RawScenario) -> PyResult<PyScenario> {
        PyScenario::from_raw_in(raw, None)
    }

    /// Validates `raw` and attaches the maps it names, read relative to `dir` (the library's
    /// `Scenario::attach_maps`, as the CLI does).
    fn from_raw_in(raw: RawScenario, dir: Option<PathBuf>) -> PyResult<PyScenario> {
        PyScenario::from_raw_prefixed(raw, dir, "")
    }

    /// [`Self::from_raw_in`], messages prefixed by `prefix`.
    fn from_raw_prefixed(
        raw: RawScenario,
        dir: Option<PathBuf>,
        prefix: &str,
    ) -> PyResult<PyScenario> {
        let pre = |e: &dyn std::fmt::Display| value_error(format!("{prefix}{e}"));
        let scenario = raw.clone().validate().map_err(|e| pre(&e))?;
        let scenario = scenario
            .attach_maps(|name| {
                let file = std::path::Path::new(name);
                let path = match &dir {
                    Some(d) if file.is_relative() => d.join(file),
                    _ => file.to_path_buf(),
                };
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                Ok((path.display().to_string(), bytes))
            })
            .map_err(|e| pre(&e))?;
        Ok(PyScenario {
            raw,
            scenario: Arc::new(scenario),
            prepared: OnceLock::new(),
            dir,
        })
    }

    /// The grid and the loss map, computed on first use (with the GIL released, interruptible).
    pub fn prepared(&self, py: Python<'_>) -> PyResult<Arc<Prepared>> {
        if let Some(p) = self.prepared.get() {
            return Ok(p.clone());
        }
        let scenario = self.scenario.clone();
        let prepared = work::run(py, OnInterrupt::Detach, move || {
            Arc::new(Prepared::new((*scenario).clone()))
        })?;
        Ok(self.prepared.get_or_init(|| prepared).clone())
    }

    fn derived(&self, change: impl FnOnce(&mut RawScenario)) -> PyResult<PyScenario> {
        let mut raw = self.raw.clone();
        change(&mut raw);
        PyScenario::from_raw_in(raw, self.dir.clone())
    }
}

/// Reads a scenario argument: a path (`os.PathLike`, or a `str` with no newline and no `=`) or
/// the TOML text itself.
enum Source {
    Path(PathBuf),
    Text(String),
}

fn source_of(arg: &Bound<'_, PyAny>) -> PyResult<Source> {
    if let Ok(s) = arg.cast::<PyString>() {
        let text = s.to_str()?;
        if text.contains('\n') || text.contains('=') {
            return Ok(Source::Text(text.to_string()));
        }
        return Ok(Source::Path(PathBuf::from(text)));
    }
    Ok(Source::Path(arg.extract::<PathBuf>()?))
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario with `bs` base stations placed at random from `seed`.
    ///
    /// `name` is one of `trackplan.PRESETS`: `"paper"` (Table 1 of the paper as printed),
    /// `"demo"` (Table 1 with the EIRP capped at 20 dBm, so with coverage holes) or `"city"` (19
    /// tri-sector LTE sites, UMa-AV; its layout is fixed, so it takes no `bs`). The same as
    /// `trackplan ... --preset NAME --bs BS --seed SEED`; `bs=None` is the CLI's default, 25.
    ///
    /// Raises `ValueError` for an unknown name, a station count out of range, or a station count
    /// for `city`.
    #[staticmethod]
    #[pyo3(
        signature = (name, bs = None, seed = scenario::DEFAULT_SEED as i64),
        text_signature = "(name, bs=None, seed=7)"
    )]
    fn preset(name: &str, bs: Option<i64>, seed: i64) -> PyResult<PyScenario> {
        let preset: Preset = name.parse().map_err(value_error)?;
        let bs = bs
            .map(|bs| usize::try_from(non_negative("bs", bs)?).map_err(value_error))
            .transpose()?;
        let seed = non_negative("seed", seed)?;
        PyScenario::from_raw(RawScenario::preset_with(preset, bs, Some(seed)).map_err(value_error)?)
    }

    /// Parses and validates a scenario file (TOML, as written by `trackplan scenario`).
    ///
    /// `source` is a path (an `os.PathLike`, or a `str` with neither a newline nor `=`) or the
    /// TOML text itself. Raises `ValueError` with the library's message, which names the field
    /// (`mission.delta: must be in (0, 1], got 1.5`), prefixed by the path when read from a file;
    /// `OSError` when the file cannot be read.
    ///
    /// The maps it names (`[terrain] dem`, `[buildings] file`) are read and applied as by the CLI,
    /// relative to the file's folder (the working folder for TOML text); a map that cannot be
    /// read or used raises `ValueError` naming the field and the file.
    #[staticmethod]
    fn from_toml(source: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        match source_of(source)? {
            Source::Text(text) => {
                PyScenario::from_raw(RawScenario::from_toml(&text).map_err(value_error)?)
            }
            Source::Path(path) => {
                let text = std::fs::read_to_string(&path).map_err(|e| io_error(&path, e))?;
                let prefix =
                    |e: scenario::ScenarioError| value_error(format!("{}: {e}", path.display()));
                let raw = RawScenario::from_toml(&text).map_err(prefix)?;
                let dir = path.parent().map(std::path::Path::to_path_buf);
                PyScenario::from_raw_prefixed(raw, dir, &format!("{}: ", path.display()))
            }
        }
    }

    /// The scenario as a complete, commented TOML file (the same text as `trackplan scenario`);
    /// `Scenario.from_toml` reads it back to the same scenario. A random layout is written as its
    /// list of stations.
    fn to_toml(&self) -> String {
        scenario::to_toml(&self.scenario)
    }

    /// The cellular model fitted to a measurement log: `(fitted_scenario, report)`.
    ///
    /// `log` is a path (an `os.PathLike`, or a `str` without a newline) or the log's text, in
    /// trackplan's CSV or a G-NetTrack Pro export (detected by its header); `origin` is the
    /// `(lat, lon)` of the area's south-west corner where the scenario has no `[geo]` origin;
    /// `cell_map` an `id,cell` map (path or text) for G-NetTrack identifiers. The fitted scenario
    /// carries `[radio] pathloss_offset_db` and `shadowing_scale`; the report is the dict of
    /// `trackplan calibrate --report`. Raises `ValueError` naming the line of a bad log, or for
    /// a scenario that is not cellular.
    #[pyo3(signature = (log, *, origin = None, cell_map = None, folds = 5, block_m = 500.0, cv_seed = 0, station_prior_db = None))]
    #[allow(clippy::too_many_arguments)]
    fn calibrate(
        &self,
        py: Python<'_>,
        log: &Bound<'_, PyAny>,
        origin: Option<(f64, f64)>,
        cell_map: Option<&Bound<'_, PyAny>>,
        folds: usize,
        block_m: f64,
        cv_seed: u64,
        station_prior_db: Option<f64>,
    ) -> PyResult<(PyScenario, Py<PyAny>)> {
        let (fitted, report) = crate::calibrate::calibrate_scenario(
            py,
            Arc::clone(&self.scenario),
            log,
            origin,
            cell_map,
            folds,
            block_m,
            cv_seed,
            station_prior_db,
        )?;
        Ok((PyScenario::from_raw(fitted)?, report))
    }

    /// The same scenario with another delivery threshold (`mission.delta`, in (0, 1]).
    fn with_delta(&self, delta: f64) -> PyResult<PyScenario> {
        self.derived(|raw| raw.mission.delta = delta)
    }

    /// The same scenario flown at another altitude above ground (`uav.altitude_m`, m).
    fn with_altitude(&self, altitude_m: f64) -> PyResult<PyScenario> {
        self.derived(|raw| raw.uav.altitude_m = altitude_m)
    }

    /// The scenario's name (recorded in plan files).
    #[getter]
    fn name(&self) -> &str {
        self.scenario.name()
    }

    /// The seed recorded in every output.
    #[getter]
    fn seed(&self) -> u64 {
        self.scenario.seed()
    }

    /// The mission's delivery threshold delta, in (0, 1].
    #[getter]
    fn delta(&self) -> f64 {
        self.scenario.mission().delta
    }

    /// The flight altitude above ground, m.
    #[getter]
    fn altitude_m(&self) -> f64 {
        self.scenario.uav().altitude_m
    }

    /// The area: `(width_m, height_m, au_radius_m)`, metres.
    #[getter]
    fn area(&self) -> (f64, f64, f64) {
        let a = self.scenario.area();
        (a.width_m, a.height_m, a.au_radius_m)
    }

    /// The number of base stations.
    #[getter]
    fn station_count(&self) -> usize {
        self.scenario.stations().len()
    }

    /// The stations as a `Table`: `x_m`, `y_m`, `height_m`, `antenna_gain_dbi` (float64).
    fn stations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let st = self.scenario.stations();
        let mut t = Columns::new(py);
        t.add("x_m", f64s(py, st.iter().map(|s| s.x_m)))?;
        t.add("y_m", f64s(py, st.iter().map(|s| s.y_m)))?;
        t.add("height_m", f64s(py, st.iter().map(|s| s.height_m)))?;
        t.add(
            "antenna_gain_dbi",
            f64s(py, st.iter().map(|s| s.antenna_gain.0)),
        )?;
        t.into_table()
    }

    /// The geographic origin of the area's south-west corner, `(lat_deg, lon_deg)`, or `None`
    /// when the scenario has no `[geo]` table.
    #[getter]
    fn origin(&self) -> Option<(f64, f64)> {
        self.scenario.geo().map(|g| (g.lat_deg, g.lon_deg))
    }

    /// The loss map: one row per Area Unit and altitude layer (layers lowest first, AUs in id
    /// order within a layer), as a `Table` of numpy columns (the columns of `trackplan coverage`):
    ///
    /// - `altitude_m` (float64): the layer's altitude above ground, m (only for a flight with
    ///   several layers, as in the CLI's table);
    /// - `id`, `q`, `r` (int64): the AU and its axial coordinates;
    /// - `x_m`, `y_m` (float64): its centre, m;
    /// - `serving_bs` (int64): index of the serving station;
    /// - `rx_power_dbm`, `sinr_db` (float64): mean received power and SINR of that link;
    /// - `mcs` (int64): index in the AMC table, **-1 where there is no link** (SINR below the
    ///   lowest threshold; the CSV leaves it empty);
    /// - `ber`, `frame_success`, `p_loss` (float64): bit error rate, message success, `P_i`.
    ///
    /// `altitude` (m) computes the map at one other flight altitude (the same as
    /// `with_altitude(altitude).coverage()`, for a flight at one altitude); `None`: every layer of
    /// the scenario. Runs with the GIL released; Ctrl-C raises `KeyboardInterrupt` (the map being
    /// computed is dropped).
    #[pyo3(signature = (altitude = None))]
    fn coverage<'py>(&self, py: Python<'py>, altitude: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let prepared = match altitude {
            None => self.prepared(py)?,
            Some(alt) => self.with_altitude(alt)?.prepared(py)?,
        };
        let layers: Vec<(f64, &CoverageMap)> = prepared.layers().collect();
        coverage_table(py, &layers)
    }

    /// Plans the fastest path from O to D whose expected delivery ratio is at least `delta`,
    /// beside the shortest path: the same as `trackplan plan` on this scenario.
    ///
    /// - `delta`: the threshold, in (0, 1]; `None`: the scenario's (`mission.delta`);
    /// - `budget_ms`: stop the exact search after this many milliseconds (the best path found and
    ///   a proven bound are kept; the status is then `"budget"`); `None` or 0: no time limit.
    ///   The default, 60000, is the CLI's;
    /// - `budget_labels`: stop after this many labels (deterministic, unlike time); `None` or 0:
    ///   no label limit.
    ///
    /// Runs with the GIL released. Ctrl-C raises `KeyboardInterrupt` at once; the search itself
    /// has no cancel point, so it goes on in the background until it ends or meets its budget, and
    /// its result is dropped.
    #[pyo3(
        signature = (delta = None, budget_ms = Some(DEFAULT_PLAN_BUDGET_MS as i64), budget_labels = None),
        text_signature = "($self, delta=None, budget_ms=60000, budget_labels=None)"
    )]
    fn plan(
        &self,
        py: Python<'_>,
        delta: Option<f64>,
        budget_ms: Option<i64>,
        budget_labels: Option<i64>,
    ) -> PyResult<PyPlan> {
        let mut request = PlanRequest::new().with_budget(budget_of(budget_ms, budget_labels)?);
        if let Some(d) = delta {
            request = request.with_delta(d).map_err(value_error)?;
        }
        let prepared = self.prepared(py)?;
        let worker = prepared.clone();
        let plan = work::run(py, OnInterrupt::Detach, move || worker.plan(&request))?
            .map_err(value_error)?;
        PyPlan::new(py, plan, PlanContext::of(&self.scenario, prepared))
    }

    fn __repr__(&self) -> String {
        let a = self.scenario.area();
        format!(
            "Scenario(name={:?}, stations={}, seed={}, area={}x{} m, au_radius_m={}, altitude_m={}, delta={})",
            self.scenario.name(),
            self.scenario.stations().len(),
            self.scenario.seed(),
            a.width_m,
            a.height_m,
            a.au_radius_m,
            self.scenario.uav().altitude_m,
            self.scenario.mission().delta
        )
    }
}

/// A budget from the Python arguments: `None` or 0 means no limit (as the CLI's 0).
pub fn budget_of(budget_ms: Option<i64>, budget_labels: Option<i64>) -> PyResult<Budget> {
    let limit = |field: &str, v: Option<i64>| -> PyResult<Option<u64>> {
        Ok(match v {
            None => None,
            Some(v) => Some(non_negative(field, v)?).filter(|&v| v > 0),
        })
    };
    Ok(Budget {
        time_ms: limit("budget_ms", budget_ms)?,
        max_labels: limit("budget_labels", budget_labels)?,
        ..Budget::default()
    })
}

fn coverage_table<'py>(
    py: Python<'py>,
    layers: &[(f64, &CoverageMap)],
) -> PyResult<Bound<'py, PyAny>> {
    let rows = || {
        layers
            .iter()
            .flat_map(|&(z, map)| map.cells().iter().map(move |c| (z, c)))
    };
    let mut t = Columns::new(py);
    // As the CLI's table: the altitude column only where there are several layers.
    if layers.len() > 1 {
        t.add("altitude_m", f64s(py, rows().map(|(z, _)| z)))?;
    }
    t.add("id", i64s(py, rows().map(|(_, c)| c.id.index() as i64)))?;
    t.add("q", i64s(py, rows().map(|(_, c)| c.q as i64)))?;
    t.add("r", i64s(py, rows().map(|(_, c)| c.r as i64)))?;
    t.add("x_m", f64s(py, rows().map(|(_, c)| c.x_m)))?;
    t.add("y_m", f64s(py, rows().map(|(_, c)| c.y_m)))?;
    t.add(
        "serving_bs",
        i64s(py, rows().map(|(_, c)| c.serving_bs as i64)),
    )?;
    t.add(
        "rx_power_dbm",
        f64s(py, rows().map(|(_, c)| c.rx_power_dbm)),
    )?;
    t.add("sinr_db", f64s(py, rows().map(|(_, c)| c.sinr_db)))?;
    t.add("mcs", i64_opt(py, rows().map(|(_, c)| c.mcs)))?;
    t.add("ber", f64s(py, rows().map(|(_, c)| c.ber)))?;
    t.add(
        "frame_success",
        f64s(py, rows().map(|(_, c)| c.frame_success)),
    )?;
    t.add("p_loss", f64s(py, rows().map(|(_, c)| c.p_loss)))?;
    t.into_table()
}
