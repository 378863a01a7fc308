//! `Scenario.calibrate(log)`: the cellular model fitted to a measurement log (the library's
//! `trackplan::calibrate`), returning the fitted scenario and the report as a dict.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyString;
use trackplan::calibrate::{self, CalibrateOptions, LogFormat};
use trackplan::geo::LocalTangentPlane;
use trackplan::scenario::{to_toml, RawScenario, Scenario};

use crate::errors::{io_error, value_error};
use crate::work::{self, OnInterrupt};

/// The text of a log argument: a path (`os.PathLike`, or a `str` without a newline) or the text.
fn text_of(arg: &Bound<'_, PyAny>) -> PyResult<(String, Option<PathBuf>)> {
    if let Ok(s) = arg.cast::<PyString>() {
        let text = s.to_str()?;
        if text.contains('\n') {
            return Ok((text.to_string(), None));
        }
        let path = PathBuf::from(text);
        return std::fs::read_to_string(&path)
            .map(|t| (t, Some(path.clone())))
            .map_err(|e| io_error(&path, e));
    }
    let path: PathBuf = arg.extract()?;
    std::fs::read_to_string(&path)
        .map(|t| (t, Some(path.clone())))
        .map_err(|e| io_error(&path, e))
}

/// Fits `scenario` to `log` (see `Scenario.calibrate`): the fitted scenario as a raw scenario
/// (for `Scenario` to wrap), and the report as a dict through Python's `json` module.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_scenario(
    py: Python<'_>,
    scenario: Arc<Scenario>,
    log: &Bound<'_, PyAny>,
    origin: Option<(f64, f64)>,
    cell_map: Option<&Bound<'_, PyAny>>,
    folds: usize,
    block_m: f64,
    cv_seed: u64,
    station_prior_db: Option<f64>,
) -> PyResult<(RawScenario, Py<PyAny>)> {
    let (text, path) = text_of(log)?;
    let cell_map = cell_map.map(text_of).transpose()?.map(|(t, _)| t);
    let plane = match origin {
        Some((lat, lon)) => Some(LocalTangentPlane::new(lat, lon, 0.0).map_err(value_error)?),
        None => scenario.plane(),
    };
    let options = CalibrateOptions {
        folds,
        block_m,
        seed: cv_seed,
        station_prior_db,
    };
    let result = work::run(py, OnInterrupt::Detach, move || {
        let format = LogFormat::detect(&text);
        let parsed = calibrate::parse_log(
            &scenario,
            &text,
            format,
            plane.as_ref(),
            cell_map.as_deref(),
        )
        .map_err(|e| match &path {
            Some(p) => format!("{}: {e}", p.display()),
            None => e.to_string(),
        })?;
        calibrate::calibrate(&scenario, &parsed, &options).map_err(|e| e.to_string())
    })?
    .map_err(value_error)?;
    let raw = RawScenario::from_toml(&to_toml(&result.scenario)).map_err(value_error)?;
    let json = result.report.to_json();
    let report = py.import("json")?.call_method1("loads", (json,))?.unbind();
    Ok((raw, report))
}
