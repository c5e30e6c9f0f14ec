//! `linearize`: the exact Jacobians of eq. 16 of the nominal model at an
//! operating point, as state-space matrices (A, B, C, D).

use crate::errors::{run_error, scenario_error};
use crate::scenario::build;
use hst_core::model::{jacobians, OperatingPoint};
use hst_sim::runner::run_until;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::ops::ControlFlow;

/// The state of the linear model, in order.
pub const STATES: [&str; 4] = ["alpha_p", "alpha_m", "dp_pa", "omega_m_rad_s"];
/// Its inputs.
pub const INPUTS: [&str; 2] = ["u_p", "u_m"];
/// Its outputs (what the sensors see of the state: Δp, ω_M).
pub const OUTPUTS: [&str; 2] = ["dp_pa", "omega_m_rad_s"];

/// A 2-D array of rows.
fn matrix<'py, const C: usize>(
    py: Python<'py>,
    rows: &[[f64; C]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = rows.iter().map(|r| r.to_vec()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The operating point of a run of the scenario at the first sample at or
/// after `t_s`: its true state, pump speed and commands.
fn point_of_run(
    py: Python<'_>,
    name: &str,
    sc: &hst_sim::scenario::Scenario,
    t_s: f64,
) -> PyResult<OperatingPoint> {
    if !(t_s.is_finite() && t_s >= 0.0 && t_s <= sc.duration_s) {
        return Err(PyValueError::new_err(format!(
            "t_s = {t_s}: must lie within [0, duration_s = {}]",
            sc.duration_s
        )));
    }
    let mut point = None;
    let result = py.detach(|| {
        run_until(sc, |r| {
            if r.t_s < t_s {
                return ControlFlow::Continue(());
            }
            point = Some(OperatingPoint {
                alpha_p: r.alpha_p,
                alpha_m: r.alpha_m,
                dp_pa: r.dp_bar * 1e5,
                omega_m_rad_s: r.omega_rad_s,
                pump_speed_rad_s: r.omega_p_rad_s,
                u_p: r.u_p,
                u_m: r.u_m,
            });
            ControlFlow::Break(())
        })
    });
    match (result, point) {
        (_, Some(p)) => Ok(p),
        (Err(e), None) => Err(run_error(py, name, &e)),
        (Ok(_), None) => Err(PyValueError::new_err(format!(
            "t_s = {t_s}: after the run's last sample"
        ))),
    }
}

/// The field of `point` called `name`.
fn field<'a>(point: &'a mut OperatingPoint, name: &str) -> Option<&'a mut f64> {
    match name {
        "alpha_p" => Some(&mut point.alpha_p),
        "alpha_m" => Some(&mut point.alpha_m),
        "dp_pa" => Some(&mut point.dp_pa),
        "omega_m_rad_s" => Some(&mut point.omega_m_rad_s),
        "omega_p_rad_s" => Some(&mut point.pump_speed_rad_s),
        "u_p" => Some(&mut point.u_p),
        "u_m" => Some(&mut point.u_m),
        _ => None,
    }
}

/// Sets the fields of `point` named in `values` (`what`: the argument);
/// a name not in `names` or a value that is not finite is an error naming
/// it.
fn apply(
    point: &mut OperatingPoint,
    values: &BTreeMap<String, f64>,
    what: &str,
    names: &[&str],
) -> PyResult<()> {
    for (k, &v) in values {
        let unknown = || {
            PyValueError::new_err(format!(
                "{what}: unknown key `{k}` (one of {})",
                names.join(", ")
            ))
        };
        if !names.contains(&k.as_str()) {
            return Err(unknown());
        }
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{what}: `{k}` = {v}: must be finite"
            )));
        }
        *field(point, k).ok_or_else(unknown)? = v;
    }
    Ok(())
}

/// A, B, C, D of eq. 16 of the scenario's nominal model (`[plant]`, what
/// the controllers are designed on) at an operating point: the run's at
/// `t_s` (default 0), with the entries of `state` and `inputs` replacing
/// its own.
#[pyfunction]
#[pyo3(signature = (scenario, set = Vec::new(), t_s = None, state = None, inputs = None))]
#[allow(clippy::type_complexity)]
pub fn linearize<'py>(
    py: Python<'py>,
    scenario: &str,
    set: Vec<String>,
    t_s: Option<f64>,
    state: Option<BTreeMap<String, f64>>,
    inputs: Option<BTreeMap<String, f64>>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let (name, sc) = build(scenario, &set).map_err(|e| scenario_error(&e))?;
    let mut point = point_of_run(py, &name, &sc, t_s.unwrap_or(0.0))?;
    let state_names = [&STATES[..], &["omega_p_rad_s"]].concat();
    if let Some(s) = &state {
        apply(&mut point, s, "state", &state_names)?;
    }
    if let Some(u) = &inputs {
        apply(&mut point, u, "inputs", &INPUTS)?;
    }
    let jac = jacobians(&sc.plant.to_drive_params(), &point);
    let c = [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let d = [[0.0; 2]; 2];
    Ok((
        matrix(py, &jac.a)?,
        matrix(py, &jac.b)?,
        matrix(py, &c)?,
        matrix(py, &d)?,
    ))
}
