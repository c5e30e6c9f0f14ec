//! `sweep`: a campaign's runs as `hst sweep` runs them (each run's row is
//! `Sweep::run_one`, the row of `runs.csv`), in parallel, returned as
//! columns. The rows are held in memory (unlike `hst sweep`, which streams
//! them to `runs.csv`): at most [`MAX_HELD_RUNS`] of them, some 200 B each.

use crate::errors::ScenarioError;
use hst_campaign::sweep::{RunRow, Sweep, SweepError, METRIC_NAMES};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::path::Path;

/// The most runs a call holds: a larger campaign is for `hst sweep`,
/// which streams its rows to `runs.csv`.
pub const MAX_HELD_RUNS: u64 = 1_000_000;

/// The runs between two looks for a pending signal, per worker thread.
const RUNS_PER_CHECK_PER_THREAD: u64 = 16;

/// The name of a spec given as TOML text.
const TEXT_NAME: &str = "sweep";

/// A sweep's error as Python sees it: bad input is a `ScenarioError`.
fn sweep_error(e: &SweepError) -> PyErr {
    if e.is_input() {
        ScenarioError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// The spec named `arg`: a built-in sweep, else an existing file, else
/// TOML text if it looks like TOML, else the CLI's error.
fn spec(arg: &str) -> Result<(String, Sweep), SweepError> {
    let is_builtin = hst_campaign::sweep::builtin_sweep(arg).is_some();
    if !is_builtin && !Path::new(arg).exists() && (arg.contains('=') || arg.contains('\n')) {
        return Ok((
            TEXT_NAME.to_string(),
            Sweep::from_toml(arg, TEXT_NAME, None)?,
        ));
    }
    Sweep::from_arg(arg)
}

/// Why a sweep gave no result.
enum Failure {
    Sweep(SweepError),
    Threads(String),
    TooLarge(String, u64),
    Interrupted(PyErr),
}

/// Every run of the campaign on `threads` workers, in index order; every
/// so many runs the GIL is taken for a moment to run the signal handlers.
fn run_all(arg: &str, threads: Option<usize>) -> Result<(String, Sweep, Vec<RunRow>), Failure> {
    let (name, sweep) = spec(arg).map_err(Failure::Sweep)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let n = threads.unwrap_or(cores);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Failure::Threads(e.to_string()))?;
    let total = sweep.total_runs();
    if total > MAX_HELD_RUNS {
        return Err(Failure::TooLarge(name, total));
    }
    let chunk = RUNS_PER_CHECK_PER_THREAD * n as u64;
    let mut rows = Vec::new();
    let mut start = 0;
    while start < total {
        let end = (start + chunk).min(total);
        let done: Vec<RunRow> = pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|i| sweep.run_one(i))
                .collect()
        });
        rows.extend(done);
        start = end;
        Python::attach(|py| py.check_signals()).map_err(Failure::Interrupted)?;
    }
    Ok((name, sweep, rows))
}

/// A column of strings, or of floats where every value is a number.
fn value_column<'py>(py: Python<'py>, values: Vec<String>) -> PyResult<Bound<'py, PyAny>> {
    let numbers: Option<Vec<f64>> = values.iter().map(|v| v.parse::<f64>().ok()).collect();
    Ok(match numbers {
        Some(v) => PyArray1::from_vec(py, v).into_any(),
        None => values.into_pyobject(py)?.into_any(),
    })
}

/// Runs a campaign (a built-in sweep, a spec file or TOML text) on
/// `threads` worker threads (default: one per core); a dict with `name`,
/// `spec` (its TOML) and `runs`: the columns of `runs.csv` (but the
/// checksum), `index` and `seed` as uint64 arrays, each varied key as a
/// float64 array (a list of str where its values are not numbers),
/// `status` and `error` as lists of str, each metric a float64 array (NaN
/// where the run did not finish). The same rows whatever the thread count.
#[pyfunction]
#[pyo3(signature = (spec, threads = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    spec: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "threads = 0: at least one worker thread",
        ));
    }
    let (name, sweep, rows) = py.detach(|| run_all(spec, threads)).map_err(|f| match f {
        Failure::Sweep(e) => sweep_error(&e),
        Failure::Threads(e) => PyRuntimeError::new_err(format!("cannot start the workers: {e}")),
        Failure::TooLarge(name, n) => PyValueError::new_err(format!(
            "{name}: {n} runs, more than the {MAX_HELD_RUNS} a call holds in memory \
             (`hst sweep` streams them to runs.csv)"
        )),
        Failure::Interrupted(e) => e,
    })?;
    let runs = PyDict::new(py);
    runs.set_item(
        "index",
        PyArray1::from_vec(py, rows.iter().map(|r| r.index).collect()),
    )?;
    runs.set_item(
        "seed",
        PyArray1::from_vec(py, rows.iter().map(|r| r.seed).collect()),
    )?;
    for (k, key) in sweep.layout().keys.iter().enumerate() {
        let values = rows
            .iter()
            .map(|r| r.values.get(k).cloned().unwrap_or_default())
            .collect();
        runs.set_item(&key.name, value_column(py, values)?)?;
    }
    let status: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
    runs.set_item("status", status)?;
    for (m, metric) in METRIC_NAMES.iter().enumerate() {
        let column = rows
            .iter()
            .map(|r| r.metrics.map_or(f64::NAN, |v| v[m]))
            .collect();
        runs.set_item(metric, PyArray1::from_vec(py, column))?;
    }
    let errors: Vec<&str> = rows.iter().map(|r| r.error.as_str()).collect();
    runs.set_item("error", errors)?;
    let out = PyDict::new(py);
    out.set_item("name", name)?;
    out.set_item("spec", sweep.spec_text())?;
    out.set_item("runs", runs)?;
    Ok(out)
}
