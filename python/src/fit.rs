//! `fit`: a scenario's `[plant]` keys fitted to a measured log as `hst fit`
//! fits them (output-error least squares, `hst_measured::fit`), the
//! result as `fit.json` holds it; Ctrl-C stops it within a simulation's
//! row ([`crate::signals::interruptible`], `fit_cancellable`).

use crate::errors::ScenarioError;
use crate::scenario::source;
use crate::signals::interruptible;
use hst_measured::fit::{
    fit_cancellable, FitError, FitReport, FitSpec, ParamError, ParamReason, ParamWarning,
    MAX_FIT_ROWS,
};
use hst_measured::plant::Drive;
use hst_measured::replay::{ReplayError, Window};
use hst_scenario::ScenarioError as LibScenarioError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Why a fit gave no result.
enum Failure {
    Scenario(LibScenarioError),
    Fit(FitError),
}

/// A fit's error as this package says it: the arguments of [`fit`] by
/// their names.
fn fit_message(e: &FitError) -> String {
    match e {
        FitError::Param(ParamError { entry, reason }) => match reason {
            ParamReason::NoParams => format!("params: {reason}"),
            ParamReason::NotPositive { key, .. } => {
                format!("params `{entry}`: {reason} (set one with set={{\"{key}\": …}})")
            }
            _ => format!("params `{entry}`: {reason}"),
        },
        FitError::Segments(e) => format!("segments {}: {e}", e.segments),
        FitError::TooManyRows { log, rows } => format!(
            "{log}: {rows} rows in the window, more than the {MAX_FIT_ROWS} a fit holds in \
             memory: fit a window (from_s, to_s)"
        ),
        FitError::Start(why) => format!(
            "the plant at the start does not replay the log: {why} (multiple shooting, \
             segments > 1, follows a log that single shooting cannot; or start closer with \
             set)"
        ),
        FitError::Log(ReplayError::DriveColumns { log, drive }) => {
            let [a, b] = drive.columns();
            format!(
                "{log}: drive = \"{}\" needs the columns `{a}` and `{b}`",
                drive.name()
            )
        }
        FitError::Log(ReplayError::Evaluations { log, over }) => format!(
            "{log}: {over}: raise the limit in the scenario, or fit a window (from_s, to_s)"
        ),
        e => e.to_string(),
    }
}

/// A fitted parameter's warning as this package says it.
fn param_warning(w: &ParamWarning) -> String {
    match w {
        ParamWarning::AtBound { key, lower, upper } => format!(
            "at its bound [{lower:e}, {upper:e}]: widen the bounds (params=\"{key}=LO:HI\")"
        ),
        w => w.to_string(),
    }
}

/// The NRMSE per channel, as `fit.json` keys them.
fn nrmse<'py>(py: Python<'py>, r: &FitReport, v: &[Option<f64>]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (c, n) in r.channels.iter().zip(v) {
        d.set_item(c.name(), *n)?;
    }
    Ok(d)
}

/// Fits the keys `params` (`KEY` or `KEY=LO:HI`, as `--params`) of the
/// scenario to the log, as `hst fit LOG --scenario SCENARIO --params …`
/// does; a dict with the keys of `fit.json` (`log`, `drive`, `rows`,
/// `unused_columns`, `params`, `correlation`, `nrmse_before`,
/// `nrmse_after`, `simulations`, `termination`, `newey_west_lag_rows`,
/// `residuals`, `warnings`, `fit_time_s`), plus `overrides` (the fitted
/// values as `key=value`) and `scenario` (the fitted scenario's TOML).
#[pyfunction]
#[pyo3(signature = (log, scenario, params, set = Vec::new(), drive = None, from_s = None, to_s = None, segments = 1))]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    log: PathBuf,
    scenario: &str,
    params: Vec<String>,
    set: Vec<String>,
    drive: Option<&str>,
    from_s: Option<f64>,
    to_s: Option<f64>,
    segments: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let drive = match drive {
        None => None,
        Some("commands") => Some(Drive::Commands),
        Some("angles") => Some(Drive::Angles),
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "drive = {other:?}: one of \"commands\", \"angles\""
            )))
        }
    };
    for (name, v) in [("from_s", from_s), ("to_s", to_s)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{name} must be a finite time in s"
            )));
        }
    }
    let window = Window {
        from_s: from_s.unwrap_or(f64::NEG_INFINITY),
        to_s: to_s.unwrap_or(f64::INFINITY),
    };
    if window.from_s > window.to_s {
        return Err(PyValueError::new_err(format!(
            "from_s = {} lies after to_s = {}",
            window.from_s, window.to_s
        )));
    }
    let result = interruptible(py, |cancel| {
        let (_, src) = source(scenario).map_err(Failure::Scenario)?;
        let spec = FitSpec {
            source: src.clone(),
            overrides: set.clone(),
            log,
            drive,
            window,
            params,
            segments,
        };
        let started = std::time::Instant::now();
        let report = fit_cancellable(&spec, &|_, _| {}, cancel).map_err(Failure::Fit)?;
        let seconds = started.elapsed().as_secs_f64();
        let mut overrides = set.clone();
        overrides.extend(report.overrides());
        let fitted = src.build(&overrides).map_err(Failure::Scenario)?;
        Ok((report, seconds, fitted.to_toml()))
    })?;
    let (r, seconds, fitted) = result.map_err(|f| match f {
        Failure::Scenario(e) => ScenarioError::new_err(e.to_string()),
        Failure::Fit(e) if e.is_input() => ScenarioError::new_err(fit_message(&e)),
        Failure::Fit(e) => PyRuntimeError::new_err(fit_message(&e)),
    })?;
    let mut params = Vec::with_capacity(r.params.len());
    for p in &r.params {
        let d = PyDict::new(py);
        d.set_item("key", &p.param.key)?;
        d.set_item("start", p.param.start)?;
        d.set_item("lower", p.param.lower)?;
        d.set_item("upper", p.param.upper)?;
        d.set_item("value", p.value)?;
        d.set_item("standard_error", p.standard_error)?;
        d.set_item("interval_95", [p.interval_95.0, p.interval_95.1])?;
        let warnings: Vec<String> = p.issues.iter().map(param_warning).collect();
        d.set_item("warnings", warnings)?;
        params.push(d);
    }
    let out = PyDict::new(py);
    out.set_item("log", &r.scan.log)?;
    out.set_item("drive", r.scan.drive.name())?;
    out.set_item("rows", r.scan.rows)?;
    out.set_item("unused_columns", &r.scan.unused)?;
    out.set_item("params", params)?;
    out.set_item("correlation", &r.correlation)?;
    out.set_item("nrmse_before", nrmse(py, &r, &r.nrmse_before)?)?;
    out.set_item("nrmse_after", nrmse(py, &r, &r.nrmse_after)?)?;
    out.set_item("simulations", r.simulations)?;
    out.set_item("termination", &r.termination)?;
    out.set_item("newey_west_lag_rows", r.lag_rows)?;
    out.set_item("residuals", r.residuals)?;
    out.set_item("warnings", &r.warnings)?;
    out.set_item("fit_time_s", seconds)?;
    out.set_item("overrides", r.overrides())?;
    out.set_item("scenario", fitted)?;
    Ok(out)
}
