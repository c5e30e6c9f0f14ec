//! `run`: one scenario run as `hst run` runs it, the trace into numpy
//! arrays, with the GIL released and Ctrl-C honoured
//! ([`crate::signals::interruptible`]).

use crate::errors::{run_error, scenario_error};
use crate::scenario::build;
use crate::signals::{cancelled, interruptible};
use hst_scenario::ScenarioError;
use hst_sim::error::RunError;
use hst_sim::metrics::{Metrics, MetricsAccumulator, METRIC_TABLE};
use hst_sim::runner::run_until;
use hst_sim::step::RunStats;
use hst_sim::trace::TRACE_COLUMNS;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

/// Why a run gave no result.
enum Failure {
    Scenario(ScenarioError),
    Run(String, RunError),
}

/// What a finished run hands to Python.
struct Finished {
    name: String,
    columns: Vec<Vec<f64>>,
    metrics: Metrics,
    toml: String,
    stats: RunStats,
}

/// Builds and runs the scenario (without the GIL); the run stops at the
/// next sample once `cancel` is set ([`crate::signals::interruptible`]).
fn run_detached(scenario: &str, set: &[String], cancel: &AtomicBool) -> Result<Finished, Failure> {
    let (name, sc) = build(scenario, set).map_err(Failure::Scenario)?;
    let n = usize::try_from(sc.samples()).unwrap_or(0);
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(TRACE_COLUMNS.len());
    for _ in TRACE_COLUMNS {
        let mut c = Vec::new();
        // A failed reservation only means that the column grows as it comes.
        let _ = c.try_reserve_exact(n);
        columns.push(c);
    }
    let mut acc = MetricsAccumulator::for_scenario(&sc);
    let result = run_until(&sc, |row| {
        for (c, v) in columns.iter_mut().zip(row.values()) {
            c.push(v);
        }
        acc.push(row);
        if cancelled(cancel) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    match result {
        Err(e) => Err(Failure::Run(name, e)),
        Ok(stats) => Ok(Finished {
            name,
            columns,
            metrics: acc.finish(),
            toml: sc.to_toml(),
            stats,
        }),
    }
}

/// The metrics as `metrics.json` holds them: `from_s`, then every metric
/// of [`METRIC_TABLE`] in its order; a value that is not finite is None
/// (`null` in the JSON).
pub fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let finite = |v: f64| v.is_finite().then_some(v);
    d.set_item("from_s", finite(m.from_s))?;
    for info in &METRIC_TABLE {
        d.set_item(info.name, finite((info.value)(m)))?;
    }
    // a bool in metrics.json, 0/1 in the table's numeric columns
    d.set_item("stalled", m.stalled)?;
    Ok(d)
}

/// Runs a scenario (a built-in name, a file path or TOML text) with the
/// `key=value` overrides; a dict with `name`, `trace` (column name → 1-D
/// float64 array), `metrics` (as `metrics.json`), `scenario` (the resolved
/// TOML) and `stats` (samples, plant evaluations, rejected DP5 steps).
#[pyfunction]
#[pyo3(signature = (scenario, set = Vec::new()))]
pub fn run<'py>(py: Python<'py>, scenario: &str, set: Vec<String>) -> PyResult<Bound<'py, PyDict>> {
    let done =
        interruptible(py, |cancel| run_detached(scenario, &set, cancel))?.map_err(|f| match f {
            Failure::Scenario(e) => scenario_error(&e),
            Failure::Run(name, e) => run_error(py, &name, &e),
        })?;
    let trace = PyDict::new(py);
    for (name, column) in TRACE_COLUMNS.iter().zip(done.columns) {
        trace.set_item(name, PyArray1::from_vec(py, column))?;
    }
    let metrics = metrics_dict(py, &done.metrics)?;
    let stats = PyDict::new(py);
    stats.set_item("samples", done.stats.samples)?;
    stats.set_item("rate_evaluations", done.stats.rate_evaluations)?;
    stats.set_item("rejected_steps", done.stats.rejected_steps)?;
    let out = PyDict::new(py);
    out.set_item("name", done.name)?;
    out.set_item("trace", trace)?;
    out.set_item("metrics", metrics)?;
    out.set_item("scenario", done.toml)?;
    out.set_item("stats", stats)?;
    Ok(out)
}
