//! `compare`: controllers on scenarios as `hst compare` runs them (the
//! shipped tuned gains of each kind, then the overrides; the same seed),
//! each run's trace as columns and its row of `comparison.json`; Ctrl-C
//! stops the runs under way at their next sample
//! ([`crate::signals::interruptible`], `Comparison::run_cancellable`).

use crate::errors::ScenarioError;
use crate::scenario::source;
use crate::signals::interruptible;
use hst_campaign::compare::{default_scenarios, CompareError, Comparison};
use hst_scenario::{ControllerKind, ScenarioError as LibScenarioError};
use hst_sim::metrics::METRIC_TABLE;
use hst_sim::trace::{TraceRow, TraceSink, TRACE_COLUMNS};
use numpy::PyArray1;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::AtomicBool;

/// A run's rows as columns of [`TRACE_COLUMNS`].
struct Columns(Vec<Vec<f64>>);

impl TraceSink for Columns {
    fn push(&mut self, row: &TraceRow) {
        for (c, v) in self.0.iter_mut().zip(row.values()) {
            c.push(v);
        }
    }
}

/// Why a comparison gave no result.
enum Failure {
    Scenario(LibScenarioError),
    Compare(CompareError),
    /// The cancel flag was set (the caller raises the signal's error).
    Cancelled,
}

/// Resolves and runs the comparison (in parallel, in a fixed order) until
/// `cancel` is set.
fn compare_detached(
    scenarios: Option<&[String]>,
    controllers: Option<&[String]>,
    set: &[String],
    cancel: &AtomicBool,
) -> Result<Vec<hst_campaign::compare::ComparedRun<Columns>>, Failure> {
    let names: Vec<String> = match scenarios {
        Some(s) => s.to_vec(),
        None => default_scenarios().into_iter().map(String::from).collect(),
    };
    let kinds: Vec<ControllerKind> = match controllers {
        Some(c) => c
            .iter()
            .map(|k| ControllerKind::parse(k))
            .collect::<Result<_, _>>()
            .map_err(Failure::Scenario)?,
        None => ControllerKind::CLOSED_LOOP.to_vec(),
    };
    let sources = names
        .iter()
        .map(|n| source(n))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Scenario)?;
    let comparison = Comparison::new(&sources, &kinds, set).map_err(Failure::Compare)?;
    let runs = comparison.run_cancellable(
        |sc| {
            let n = usize::try_from(sc.samples()).unwrap_or(0);
            Columns(
                TRACE_COLUMNS
                    .iter()
                    .map(|_| {
                        let mut c = Vec::new();
                        // A failed reservation only means that the column grows.
                        let _ = c.try_reserve_exact(n);
                        c
                    })
                    .collect(),
            )
        },
        cancel,
    );
    runs.ok_or(Failure::Cancelled)
}

/// Runs every controller on every scenario as `hst compare` does: a list
/// of dicts, one per (scenario, controller) in its order, with the keys of
/// a `comparison.json` row (`scenario`, `controller`, the compared metrics
/// — None where the run failed — and `status`: `ok` or the error), plus
/// `trace` (its columns, up to a failure) and `scenario_toml`.
#[pyfunction]
#[pyo3(signature = (scenarios = None, controllers = None, set = Vec::new()))]
pub fn compare<'py>(
    py: Python<'py>,
    scenarios: Option<Vec<String>>,
    controllers: Option<Vec<String>>,
    set: Vec<String>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let runs = interruptible(py, |cancel| {
        compare_detached(scenarios.as_deref(), controllers.as_deref(), &set, cancel)
    })?
    .map_err(|f| match f {
        Failure::Scenario(e) => ScenarioError::new_err(e.to_string()),
        Failure::Compare(e) => ScenarioError::new_err(e.to_string()),
        // set only with a signal's error, which `interruptible` raised
        Failure::Cancelled => PyRuntimeError::new_err("the comparison was cancelled"),
    })?;
    let mut out = Vec::with_capacity(runs.len());
    for run in runs {
        let d = PyDict::new(py);
        d.set_item("scenario", &run.scenario)?;
        d.set_item("controller", run.kind.name())?;
        for m in METRIC_TABLE.iter().filter(|m| m.compared) {
            let value = run.failure.is_none().then(|| (m.value)(&run.metrics));
            d.set_item(m.name, value)?;
        }
        d.set_item("status", run.failure.as_deref().unwrap_or("ok"))?;
        let trace = PyDict::new(py);
        for (name, column) in TRACE_COLUMNS.iter().zip(run.trace.0) {
            trace.set_item(name, PyArray1::from_vec(py, column))?;
        }
        d.set_item("trace", trace)?;
        d.set_item("scenario_toml", run.scenario_toml)?;
        out.push(d);
    }
    Ok(out)
}
