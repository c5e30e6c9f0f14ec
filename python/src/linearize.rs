//! `linearize`: the exact Jacobians of the scenario's plant at an operating
//! point, as state-space matrices (A, B, C, D) with the names of their
//! states, inputs and outputs — of eq. 16 (`hst_core::model::jacobians`)
//! or of the two-line plant (`hst_core::two_line::jacobians`).

use crate::errors::{run_error, scenario_error, ScenarioError};
use crate::scenario::build;
use crate::signals::{cancelled, interruptible};
use hst_core::model::{self, ExtraDisturbance, OperatingPoint};
use hst_core::two_line::{self, TwoLinePoint};
use hst_scenario::vehicle::PlantModel;
use hst_scenario::Scenario;
use hst_sim::runner::run_until;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::ops::ControlFlow;

/// The state of eq. 16's linear model, in order.
pub const STATES: [&str; 4] = ["alpha_p", "alpha_m", "dp_pa", "omega_m_rad_s"];
/// The state of the two-line plant's linear model, in order (θ_M, which no
/// rate depends on, is left out).
pub const TWO_LINE_STATES: [&str; 5] = ["alpha_p", "alpha_m", "p_a_pa", "p_b_pa", "omega_m_rad_s"];
/// The inputs of either.
pub const INPUTS: [&str; 2] = ["u_p", "u_m"];
/// The outputs of eq. 16's (what the sensors see of the state: Δp, ω_M).
pub const OUTPUTS: [&str; 2] = ["dp_pa", "omega_m_rad_s"];
/// The outputs of the two-line plant's: Δp = p_A − p_B, ω_M and the line
/// pressures.
pub const TWO_LINE_OUTPUTS: [&str; 4] = ["dp_pa", "omega_m_rad_s", "p_a_pa", "p_b_pa"];
/// The pump speed: held, a parameter of the point (a key of `state`).
const PUMP_SPEED: &str = "omega_p_rad_s";

/// Which model is linearised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Linear {
    /// eq. 11–16.
    ControlOriented,
    /// `hst_core::two_line`.
    TwoLine,
}

impl Linear {
    /// The names `model` takes, as `plant.model` spells them.
    const NAMES: [&'static str; 2] = ["control-oriented", "two-line"];

    /// `model` by name, or the scenario's `plant.model`.
    fn of(model: Option<&str>, sc: &Scenario) -> PyResult<Self> {
        match model {
            None => Ok(match sc.plant.model {
                PlantModel::ControlOriented => Self::ControlOriented,
                PlantModel::TwoLine => Self::TwoLine,
            }),
            Some("control-oriented") => Ok(Self::ControlOriented),
            Some("two-line") => Ok(Self::TwoLine),
            Some(other) => Err(ScenarioError::new_err(format!(
                "model = {other:?}: one of {} (default: the scenario's plant.model)",
                Self::NAMES.map(|n| format!("\"{n}\"")).join(", ")
            ))),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::ControlOriented => Self::NAMES[0],
            Self::TwoLine => Self::NAMES[1],
        }
    }

    fn states(self) -> &'static [&'static str] {
        match self {
            Self::ControlOriented => &STATES,
            Self::TwoLine => &TWO_LINE_STATES,
        }
    }

    fn outputs(self) -> &'static [&'static str] {
        match self {
            Self::ControlOriented => &OUTPUTS,
            Self::TwoLine => &TWO_LINE_OUTPUTS,
        }
    }
}

/// An operating point by name: every quantity either model reads, SI.
#[derive(Clone, Debug)]
struct Point {
    /// The time of the run's sample it was taken at, s.
    t_s: f64,
    values: BTreeMap<&'static str, f64>,
}

impl Point {
    fn get(&self, name: &str) -> f64 {
        self.values.get(name).copied().unwrap_or(f64::NAN)
    }
}

/// A 2-D array of rows.
fn matrix<'py, R: AsRef<[f64]>>(
    py: Python<'py>,
    rows: &[R],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = rows.iter().map(|r| r.as_ref().to_vec()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The operating point of a run of the scenario at its first sample at or
/// after `t_s`: its true state, pump speed and commands. The run stops
/// there; Ctrl-C stops it too.
fn point_of_run(py: Python<'_>, name: &str, sc: &Scenario, t_s: f64) -> PyResult<Point> {
    if !(t_s.is_finite() && t_s >= 0.0 && t_s <= sc.duration_s) {
        return Err(ScenarioError::new_err(format!(
            "t_s = {t_s}: must lie within [0, duration_s = {}]",
            sc.duration_s
        )));
    }
    let (result, point) = interruptible(py, |cancel| {
        let mut point = None;
        let result = run_until(sc, |r| {
            if cancelled(cancel) {
                return ControlFlow::Break(());
            }
            if r.t_s < t_s {
                return ControlFlow::Continue(());
            }
            let values = [
                ("alpha_p", r.alpha_p),
                ("alpha_m", r.alpha_m),
                ("dp_pa", r.dp_bar * 1e5),
                ("p_a_pa", r.p_a_bar * 1e5),
                ("p_b_pa", r.p_b_bar * 1e5),
                ("omega_m_rad_s", r.omega_rad_s),
                (PUMP_SPEED, r.omega_p_rad_s),
                ("u_p", r.u_p),
                ("u_m", r.u_m),
            ];
            point = Some(Point {
                t_s: r.t_s,
                values: values.into_iter().collect(),
            });
            ControlFlow::Break(())
        });
        (result, point)
    })?;
    match (result, point) {
        (_, Some(p)) => Ok(p),
        (Err(e), None) => Err(run_error(py, name, &e)),
        (Ok(_), None) => Err(ScenarioError::new_err(format!(
            "t_s = {t_s}: after the run's last sample"
        ))),
    }
}

/// Why a value given for `key` cannot be part of the point, if it cannot:
/// not finite, a tilt angle beyond its stops, a line pressure below the
/// vapour floor.
fn refusal(key: &str, v: f64, sc: &Scenario) -> Option<String> {
    if !v.is_finite() {
        return Some("must be finite".into());
    }
    let p = &sc.plant;
    let within = |lo: f64, hi: f64, what: &str| {
        (!(lo..=hi).contains(&v)).then(|| format!("must lie within {what} [{lo}, {hi}]"))
    };
    match key {
        "alpha_p" => within(-1.0, 1.0, "the pump's stops"),
        "alpha_m" => within(p.motor_min_displacement, 1.0, "the motor's stops"),
        "p_a_pa" | "p_b_pa" => {
            let floor = p.vapour_pressure_bar * 1e5;
            (v < floor)
                .then(|| format!("below the vapour floor plant.vapour_pressure_bar = {floor} Pa"))
        }
        _ => None,
    }
}

/// Sets the entries of `point` named in `values` (`what`: the argument);
/// a name not in `names` or a value [`refusal`] refuses is a
/// `ScenarioError` naming it.
fn apply(
    point: &mut Point,
    values: &BTreeMap<String, f64>,
    what: &str,
    names: &[&'static str],
    sc: &Scenario,
) -> PyResult<()> {
    for (k, &v) in values {
        let Some(&name) = names.iter().find(|n| **n == k.as_str()) else {
            return Err(ScenarioError::new_err(format!(
                "{what}: unknown key `{k}` (one of {})",
                names.join(", ")
            )));
        };
        if let Some(why) = refusal(k, v, sc) {
            return Err(ScenarioError::new_err(format!(
                "{what}: `{k}` = {v}: {why}"
            )));
        }
        point.values.insert(name, v);
    }
    Ok(())
}

/// C of the outputs over the states: a state read as it is, Δp as
/// p_A − p_B where the lines are states.
fn output_matrix(states: &[&str], outputs: &[&str]) -> Vec<Vec<f64>> {
    outputs
        .iter()
        .map(|y| {
            let mut row = vec![0.0; states.len()];
            let mut set = |name: &str, v: f64| {
                if let Some(i) = states.iter().position(|s| *s == name) {
                    row[i] = v;
                }
            };
            if *y == "dp_pa" && !states.contains(&"dp_pa") {
                set("p_a_pa", 1.0);
                set("p_b_pa", -1.0);
            } else {
                set(y, 1.0);
            }
            row
        })
        .collect()
}

/// The rows of a matrix.
fn rows<const N: usize>(m: &[[f64; N]]) -> Vec<Vec<f64>> {
    m.iter().map(|r| r.to_vec()).collect()
}

/// A, B (rows of the state), ẋ at the point, for the model and point.
fn jacobians_at(
    linear: Linear,
    sc: &Scenario,
    x: &Point,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<f64>) {
    // the states and inputs both models share
    let (alpha_p, alpha_m, omega_m_rad_s) =
        (x.get("alpha_p"), x.get("alpha_m"), x.get("omega_m_rad_s"));
    let (pump_speed_rad_s, u_p, u_m) = (x.get(PUMP_SPEED), x.get("u_p"), x.get("u_m"));
    match linear {
        Linear::ControlOriented => {
            let op = OperatingPoint {
                alpha_p,
                alpha_m,
                dp_pa: x.get("dp_pa"),
                omega_m_rad_s,
                pump_speed_rad_s,
                u_p,
                u_m,
            };
            let p = sc.plant.to_drive_params();
            let j = model::jacobians(&p, &op);
            (rows(&j.a), rows(&j.b), model::rate(&p, &op).to_vec())
        }
        Linear::TwoLine => {
            let op = TwoLinePoint {
                alpha_p,
                alpha_m,
                p_a_pa: x.get("p_a_pa"),
                p_b_pa: x.get("p_b_pa"),
                omega_m_rad_s,
                pump_speed_rad_s,
                u_p,
                u_m,
            };
            let p = sc.plant.to_two_line_params();
            let none = ExtraDisturbance::default();
            let j = two_line::jacobians(&p, &op, &none);
            (
                rows(&j.a),
                rows(&j.b),
                two_line::rate(&p, &op, &none).to_vec(),
            )
        }
    }
}

/// A, B, C, D of the scenario's plant (`[plant]`: its parameters, and its
/// `plant.model` unless `model` names one) at an operating point: the run's
/// at `t_s` (default 0), with the entries of `state` and `inputs`
/// replacing its own. A dict: `a`, `b`, `c`, `d` (2-D float64), `states`,
/// `inputs`, `outputs` (their names), `model`, `x0`, `u0` (the point),
/// `rate` (ẋ there), `omega_p_rad_s` (the pump speed held), `t_s` (the
/// run's sample the point was taken at).
#[pyfunction]
#[pyo3(signature = (scenario, set = Vec::new(), t_s = None, state = None, inputs = None, model = None))]
pub fn linearize<'py>(
    py: Python<'py>,
    scenario: &str,
    set: Vec<String>,
    t_s: Option<f64>,
    state: Option<BTreeMap<String, f64>>,
    inputs: Option<BTreeMap<String, f64>>,
    model: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let (name, sc) = py
        .detach(|| build(scenario, &set))
        .map_err(|e| scenario_error(&e))?;
    let linear = Linear::of(model, &sc)?;
    let states = linear.states();
    let state_keys = [states, &[PUMP_SPEED]].concat();
    // refuse bad keys before the run
    let mut point = Point {
        t_s: f64::NAN,
        values: BTreeMap::new(),
    };
    if let Some(s) = &state {
        apply(&mut point, s, "state", &state_keys, &sc)?;
    }
    if let Some(u) = &inputs {
        apply(&mut point, u, "inputs", &INPUTS, &sc)?;
    }
    let given = point.values;
    let mut point = point_of_run(py, &name, &sc, t_s.unwrap_or(0.0))?;
    point.values.extend(given);
    let (a, b, rate) = jacobians_at(linear, &sc, &point);
    let outputs = linear.outputs();
    let c = output_matrix(states, outputs);
    let d = vec![vec![0.0; INPUTS.len()]; outputs.len()];
    let x0: Vec<f64> = states.iter().map(|s| point.get(s)).collect();
    let u0: Vec<f64> = INPUTS.iter().map(|s| point.get(s)).collect();
    let out = PyDict::new(py);
    out.set_item("a", matrix(py, &a)?)?;
    out.set_item("b", matrix(py, &b)?)?;
    out.set_item("c", matrix(py, &c)?)?;
    out.set_item("d", matrix(py, &d)?)?;
    out.set_item("states", states.to_vec())?;
    out.set_item("inputs", INPUTS.to_vec())?;
    out.set_item("outputs", outputs.to_vec())?;
    out.set_item("model", linear.name())?;
    out.set_item("x0", PyArray1::from_vec(py, x0))?;
    out.set_item("u0", PyArray1::from_vec(py, u0))?;
    out.set_item("rate", PyArray1::from_vec(py, rate))?;
    out.set_item(PUMP_SPEED, point.get(PUMP_SPEED))?;
    out.set_item("t_s", point.t_s)?;
    Ok(out)
}
