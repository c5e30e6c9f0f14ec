//! `Controller` (the deployable `DriveController` of a scenario) and
//! `Plant` (the scenario's truth, [`PlantStepper`]), for closing a loop in
//! Python around either.

use crate::errors::{run_error, scenario_error};
use crate::scenario::build;
use hst_core::controller::Measurements;
use hst_core::driving::{Direction, OperatorInput};
use hst_core::trajectory::{Segment, SpeedReference};
use hst_scenario::Scenario;
use hst_sim::closed_loop::operator_view;
use hst_sim::controller::{ControllerStep, ScenarioController, Tracked};
use hst_sim::plant::{PlantStepper, Reading};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The deployable controller configured from a scenario
/// (`Scenario::controller_config`), stepped once per sample as the runner
/// steps it ([`ScenarioController`]).
#[pyclass(module = "hst_drive._native")]
pub struct Controller {
    controller: ScenarioController,
    scenario: Scenario,
    segments: Vec<Segment>,
}

/// A step's output as a dict (SI, units in the keys).
fn step_dict<'py>(py: Python<'py>, step: &ControllerStep) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (out, reference) = (&step.output, &step.reference);
    let (s, dp_ref, disturbance) = (&out.status, &out.dp_ref, &out.disturbance);
    let floats = [
        ("u_p", step.u_p),
        ("u_m", step.u_m),
        ("dp_ref_pa", dp_ref.dp_pa),
        ("dp_ref_dot_pa_s", dp_ref.dp_dot),
        ("dp_ref_ddot_pa_s2", dp_ref.dp_ddot),
        ("dp_pa", out.dp_pa),
        ("omega_hat_rad_s", out.omega_hat_rad_s),
        ("s_p_pa_s", out.s_p),
        ("s_m_rad_s2", out.s_m),
        ("q_u_hat_m3_s", disturbance.q_u_m3_s),
        ("tau_u_hat_nm", disturbance.tau_u_nm),
        ("omega_ref_rad_s", reference.omega_rad_s),
        ("omega_ref_dot_rad_s2", reference.omega_dot),
        ("omega_ref_ddot_rad_s3", reference.omega_ddot),
        ("omega_ref_dddot_rad_s4", reference.omega_dddot),
        ("reference_delay_s", step.delay_s),
        ("dp_cap_pa", step.dp_cap_pa),
    ];
    for (k, v) in floats {
        d.set_item(k, v)?;
    }
    for (k, v) in [
        ("pump_saturated", s.pump_saturated),
        ("motor_saturated", s.motor_saturated),
        ("dp_ref_limited", s.dp_ref_limited),
        ("speed_valid", s.speed_valid),
    ] {
        d.set_item(k, v)?;
    }
    d.set_item("rejected", s.rejected)?;
    d.set_item("fault", s.fault)?;
    Ok(d)
}

#[pymethods]
impl Controller {
    /// The controller of `scenario` (a built-in name, a path or TOML text)
    /// with the `key=value` overrides `set`.
    #[new]
    #[pyo3(signature = (scenario, set = Vec::new()))]
    fn new(scenario: &str, set: Vec<String>) -> PyResult<Self> {
        let (_, sc) = build(scenario, &set).map_err(|e| scenario_error(&e))?;
        let controller =
            ScenarioController::new(&sc).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self {
            controller,
            segments: sc.reference.core_segments(),
            scenario: sc,
        })
    }

    /// The controller's sample time T_s, s: `step` is to be called every T_s.
    #[getter]
    fn sample_time_s(&self) -> f64 {
        self.scenario.controller.sample_time_s
    }

    /// One sample: the measurements (SI) and the reference, either
    /// `reference = (ω_Md, ω̇_Md, ω̈_Md, ω⃛_Md)` in rad/s, rad/s², rad/s³,
    /// rad/s⁴, or `t_s`, the time of the sample, to take the scenario's plan
    /// at t (re-timed by its governor with `reference.retime`, or made by
    /// the driving functions from `[operator]`'s pedals at t, as `hst run`
    /// does; the samples then T_s apart), or `operator = (pedal, direction,
    /// inching)`, the operator's input at this sample through the driving
    /// functions of `[operator]`'s settings (direction 1 forward, −1
    /// reverse, any other value neutral). Returns a dict of the commands
    /// `u_p`, `u_m` (to hold until the next sample), what led to them, the
    /// reference tracked and the status flags.
    #[pyo3(signature = (*, p_a_pa, p_b_pa, encoder_count, alpha_p, alpha_m, pump_speed_rad_s, t_s = None, reference = None, operator = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        p_a_pa: f64,
        p_b_pa: f64,
        encoder_count: i32,
        alpha_p: f64,
        alpha_m: f64,
        pump_speed_rad_s: f64,
        t_s: Option<f64>,
        reference: Option<(f64, f64, f64, f64)>,
        operator: Option<(f64, i32, f64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = Measurements {
            p_a_pa,
            p_b_pa,
            encoder_count,
            alpha_p,
            alpha_m,
            pump_speed_rad_s,
        };
        let plan = self
            .scenario
            .reference
            .plan(&self.segments)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let (t, tracked) = match (t_s, reference, operator) {
            (None, None, Some((pedal, direction, inching))) => (
                0.0,
                Tracked::Operator(OperatorInput {
                    pedal,
                    direction: Direction::from_code(direction),
                    inching,
                }),
            ),
            (None, Some((w, wd, wdd, wddd)), None) => (
                0.0,
                Tracked::Given(SpeedReference {
                    omega_rad_s: w,
                    omega_dot: wd,
                    omega_ddot: wdd,
                    omega_dddot: wddd,
                }),
            ),
            (Some(t), None, None) if t.is_finite() => {
                match operator_view(&self.scenario)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?
                {
                    Some(op) => (t, Tracked::Operator(op.at(t))),
                    None => (t, Tracked::Plan(&plan)),
                }
            }
            (Some(t), None, None) => {
                return Err(PyValueError::new_err(format!(
                    "t_s = {t}: the time of a sample must be finite"
                )))
            }
            _ => {
                return Err(PyValueError::new_err(
                    "give exactly one of t_s (the plan at that time), reference \
                     (omega, its 1st, 2nd, 3rd derivative) and operator (pedal 0..1, \
                     direction 1 forward / -1 reverse / else neutral, inching 0..1)",
                ))
            }
        };
        let tables = self
            .scenario
            .controller
            .input_tables()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let step = self.controller.step(t, &m, tracked, tables);
        step_dict(py, &step)
    }

    /// Back to the state after construction (estimators, integrals, the
    /// latched faults, the governor).
    fn reset(&mut self) {
        self.controller.reset();
    }
}

/// The truth plant of a scenario (`plant.model`, `[truth]`, `[engine]`,
/// `[[disturbance]]`, `[sensors]`, `[[fault]]`, `[integrator]`), stepped by
/// the caller.
#[pyclass(module = "hst_drive._native")]
pub struct Plant {
    name: String,
    stepper: PlantStepper,
    reading: Reading,
}

/// A reading as a dict: `t_s`, `state` (the true quantities) and
/// `sensors` (the measurements, the keyword arguments of
/// `Controller.step`).
fn reading_dict<'py>(py: Python<'py>, r: &Reading) -> PyResult<Bound<'py, PyDict>> {
    let y = &r.outputs;
    let state = PyDict::new(py);
    for (k, v) in [
        ("p_a_pa", y.p_a_pa),
        ("p_b_pa", y.p_b_pa),
        ("dp_pa", y.dp_pa()),
        ("omega_m_rad_s", y.omega_m_rad_s),
        ("theta_m_rad", y.theta_m_rad),
        ("omega_p_rad_s", y.pump_speed_rad_s),
        ("alpha_p", r.alpha_p),
        ("alpha_m", r.alpha_m),
    ] {
        state.set_item(k, v)?;
    }
    let m = &r.measurements;
    let sensors = PyDict::new(py);
    sensors.set_item("p_a_pa", m.p_a_pa)?;
    sensors.set_item("p_b_pa", m.p_b_pa)?;
    sensors.set_item("encoder_count", m.encoder_count)?;
    sensors.set_item("alpha_p", m.alpha_p)?;
    sensors.set_item("alpha_m", m.alpha_m)?;
    sensors.set_item("pump_speed_rad_s", m.pump_speed_rad_s)?;
    let d = PyDict::new(py);
    d.set_item("t_s", r.t_s)?;
    d.set_item("state", state)?;
    d.set_item("sensors", sensors)?;
    Ok(d)
}

#[pymethods]
impl Plant {
    /// The truth of `scenario` (a built-in name, a path or TOML text) with
    /// the `key=value` overrides `set`, at t = 0.
    #[new]
    #[pyo3(signature = (scenario, set = Vec::new()))]
    fn new(py: Python<'_>, scenario: &str, set: Vec<String>) -> PyResult<Self> {
        let (name, sc) = build(scenario, &set).map_err(|e| scenario_error(&e))?;
        let (stepper, reading) = PlantStepper::new(&sc).map_err(|e| run_error(py, &name, &e))?;
        Ok(Self {
            name,
            stepper,
            reading,
        })
    }

    /// The scenario's sample time T_s, s (the default step).
    #[getter]
    fn sample_time_s(&self) -> f64 {
        self.stepper.sample_time_s()
    }

    /// The current time, s.
    #[getter]
    fn t_s(&self) -> f64 {
        self.stepper.t_s()
    }

    /// The names of the integrated state's components.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.stepper.state_names().to_vec()
    }

    /// The integrated state, in the order of `state_names`.
    #[getter]
    fn state(&self) -> Vec<f64> {
        self.stepper.state()
    }

    /// The reading at the current time (as the last `step` returned it; at
    /// t = 0 the first).
    #[getter]
    fn reading<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        reading_dict(py, &self.reading)
    }

    /// Holds the valve commands `u_p`, `u_m` over `dt_s` (default: the
    /// sample time), integrates the truth and returns the reading at the
    /// end: `{"t_s", "state": {...}, "sensors": {...}}`. A state that
    /// leaves physics raises `SimulationError`.
    #[pyo3(signature = (u_p, u_m, dt_s = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u_p: f64,
        u_m: f64,
        dt_s: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dt = dt_s.unwrap_or(self.stepper.sample_time_s());
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt_s = {dt}: the step must be finite and > 0"
            )));
        }
        self.reading = self
            .stepper
            .step(u_p, u_m, dt)
            .map_err(|e| run_error(py, &self.name, &e))?;
        reading_dict(py, &self.reading)
    }
}
