//! `hst_drive._native`: the Rust half of the Python package `hst_drive`.
//!
//! Thin: every function resolves its arguments through the same library
//! calls as the `hst` binary (`ScenarioSource::from_arg` / `from_toml`,
//! `build` with the overrides, `hst_sim::runner`), and converts the result
//! to Python objects (numpy arrays, dicts). The Python layer
//! (`hst_drive/__init__.py`) wraps them into the public classes.
//!
//! Errors never cross the boundary as panics: bad input is
//! [`ScenarioError`] (a `ValueError`) with the message the CLI prints, a
//! run that leaves physics is [`SimulationError`].

mod compare;
mod controller;
mod errors;
mod fit;
mod linearize;
mod run;
mod scenario;
mod signals;
mod sweep;

use pyo3::prelude::*;

/// The module `hst_drive._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("TRACE_COLUMNS", hst_sim::trace::TRACE_COLUMNS.to_vec())?;
    m.add_function(wrap_pyfunction!(scenario::list_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::show, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(linearize::linearize, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add("LINEAR_STATES", linearize::STATES.to_vec())?;
    m.add("LINEAR_INPUTS", linearize::INPUTS.to_vec())?;
    m.add("LINEAR_OUTPUTS", linearize::OUTPUTS.to_vec())?;
    m.add(
        "LINEAR_STATES_TWO_LINE",
        linearize::TWO_LINE_STATES.to_vec(),
    )?;
    m.add(
        "LINEAR_OUTPUTS_TWO_LINE",
        linearize::TWO_LINE_OUTPUTS.to_vec(),
    )?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<controller::Plant>()?;
    Ok(())
}
