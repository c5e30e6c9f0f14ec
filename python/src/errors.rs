//! The package's exceptions and the conversion of the library's errors.

use hst_sim::error::RunError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyString};

pyo3::create_exception!(
    hst_drive,
    ScenarioError,
    PyValueError,
    "A scenario (its name, file, TOML or overrides) that cannot be used: \
     the message is the one `hst` prints for it."
);

pyo3::create_exception!(
    hst_drive,
    SimulationError,
    PyRuntimeError,
    "A run that stopped: it left physics (diverged), or its controller \
     configuration was rejected. For a diverged run the message names the \
     time and the state, and the attributes `t_s`, `reason`, `dp_bar`, \
     `omega_rad_s`, `alpha_p`, `alpha_m` hold them (None otherwise)."
);

/// A scenario error as [`ScenarioError`], worded as the CLI words it.
pub fn scenario_error(e: &hst_scenario::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// The attributes of a [`SimulationError`], in this order.
const STATE_ATTRIBUTES: [&str; 6] = [
    "t_s",
    "reason",
    "dp_bar",
    "omega_rad_s",
    "alpha_p",
    "alpha_m",
];

/// A run's error as [`SimulationError`]: the message as `hst run` prints
/// it (`scenario NAME: …`), the diverged state as attributes.
pub fn run_error(py: Python<'_>, name: &str, e: &RunError) -> PyErr {
    let err = SimulationError::new_err(format!("scenario {name}: {e}"));
    let value = err.value(py);
    let values: [Option<Bound<'_, PyAny>>; 6] = match e {
        RunError::Diverged {
            t_s,
            reason,
            dp_bar,
            omega_rad_s,
            alpha_p,
            alpha_m,
        } => [
            Some(PyFloat::new(py, *t_s).into_any()),
            Some(PyString::new(py, reason).into_any()),
            Some(PyFloat::new(py, *dp_bar).into_any()),
            Some(PyFloat::new(py, *omega_rad_s).into_any()),
            Some(PyFloat::new(py, *alpha_p).into_any()),
            Some(PyFloat::new(py, *alpha_m).into_any()),
        ],
        _ => [None, None, None, None, None, None],
    };
    for (key, v) in STATE_ATTRIBUTES.into_iter().zip(values) {
        // An attribute that cannot be set leaves the message, which says it all.
        let _ = value.setattr(key, v.unwrap_or_else(|| py.None().into_bound(py)));
    }
    err
}
