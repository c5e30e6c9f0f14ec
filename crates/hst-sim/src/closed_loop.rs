//! The whole closed loop of a scenario, stepped one sample at a time
//! ([`ClosedLoop`]): [`PlantStepper`] under [`ScenarioController`], with
//! the trace row of each sample. The runner ([`crate::runner`]) is a loop
//! over it; the FMUs and the Python package step one themselves.

use crate::controller::{ControllerStep, ScenarioController, Tracked};
use crate::error::RunError;
use crate::plant::{PlantStepper, Reading};
use crate::step::RunStats;
use crate::trace::TraceRow;
use crate::truth::Outputs;
use hst_core::driving::OperatorInput;
use hst_core::params::DriveParams;
use hst_core::trajectory::Segment;
use hst_scenario::{OperatorView, Scenario};
use std::sync::Arc;

/// The whole closed loop of a scenario, stepped one sample at a time by its
/// caller: [`PlantStepper`] under [`ScenarioController`], with its rows.
/// Plain data: a clone is a snapshot.
#[derive(Clone)]
pub struct ClosedLoop {
    scenario: Arc<Scenario>,
    segments: Arc<[Segment]>,
    nominal: DriveParams,
    plant: PlantStepper,
    controller: ScenarioController,
    reading: Reading,
    /// The step at the current sample: its commands are held over the next.
    step: ControllerStep,
    row: TraceRow,
    /// km/h of the vehicle per rad/s of the motor (the truth's).
    km_h_per_rad_s: f64,
    /// The operator's input from the caller, instead of the scenario's
    /// plan or `[operator]` tables ([`ClosedLoop::set_operator_input`]).
    operator_input: Option<OperatorInput>,
}

impl ClosedLoop {
    /// The loop of a validated scenario at t = 0, its first sample taken.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        Self::with_operator_input(scenario, None)
    }

    /// As [`ClosedLoop::new`], with the operator's input from the caller
    /// (`Some`) at the first sample and on, through the driving functions
    /// of `[operator]`'s settings (its defaults without one), instead of the
    /// scenario's plan or tables.
    pub fn with_operator_input(
        scenario: &Scenario,
        operator_input: Option<OperatorInput>,
    ) -> Result<Self, RunError> {
        let (plant, reading) = PlantStepper::new(scenario)?;
        let mut controller = ScenarioController::new(scenario)?;
        let segments: Arc<[Segment]> = scenario.reference.core_segments().into();
        let nominal = scenario.plant.to_drive_params();
        let step = control(
            scenario,
            &segments,
            &mut controller,
            &reading,
            operator_input,
        )?;
        let mut lp = Self {
            scenario: Arc::new(scenario.clone()),
            segments,
            nominal,
            plant,
            controller,
            reading,
            step,
            row: TraceRow::default(),
            km_h_per_rad_s: scenario.truth_params().km_h_per_motor_rad_s(),
            operator_input,
        };
        lp.row = lp.row_now()?;
        Ok(lp)
    }

    /// The row of the current sample (as `trace.csv` has it).
    pub fn row(&self) -> &TraceRow {
        &self.row
    }

    /// The plant's reading at the current sample.
    pub fn reading(&self) -> &Reading {
        &self.reading
    }

    /// The counters so far: `samples` counts the intervals stepped, with
    /// the plant evaluations and DP5's rejected steps.
    pub fn stats(&self) -> RunStats {
        self.plant.stats()
    }

    /// The scenario's sample time T_s, s.
    pub fn sample_time_s(&self) -> f64 {
        self.plant.sample_time_s()
    }

    /// The caller's load torque at the motor shaft beyond the events', N·m
    /// ([`PlantStepper::set_load_torque_nm`]).
    pub fn set_load_torque_nm(&mut self, load_torque_nm: f64) {
        self.plant.set_load_torque_nm(load_torque_nm);
    }

    fn row_now(&self) -> Result<TraceRow, RunError> {
        let r = &self.reading;
        if !(self.step.u_p.is_finite() && self.step.u_m.is_finite()) {
            let reason = "the controller returned a non-finite command".into();
            return Err(RunError::diverged(
                r.t_s,
                &r.outputs,
                (r.alpha_p, r.alpha_m),
                reason,
            ));
        }
        Ok(trace_row(
            r.t_s,
            &self.step,
            &r.outputs,
            (r.alpha_p, r.alpha_m),
            self.plant.true_disturbances(&self.nominal),
            self.plant.engine_torque_nm(),
            self.km_h_per_rad_s,
        ))
    }

    /// The operator's input from the next sample on (`None`: the
    /// scenario's plan or `[operator]` tables again).
    pub fn set_operator_input(&mut self, operator_input: Option<OperatorInput>) {
        self.operator_input = operator_input;
    }

    /// One sample: the current commands held over T_s, then the sensors
    /// and the controller at the next instant; its row.
    pub fn step(&mut self) -> Result<&TraceRow, RunError> {
        let ts = self.plant.sample_time_s();
        self.reading = self.plant.step(self.step.u_p, self.step.u_m, ts)?;
        self.step = control(
            &self.scenario,
            &self.segments,
            &mut self.controller,
            &self.reading,
            self.operator_input,
        )?;
        self.row = self.row_now()?;
        Ok(&self.row)
    }
}

/// The controller's sample at `reading`, tracking the caller's operator
/// input, else `[operator]`'s tables, else the plan.
fn control(
    scenario: &Scenario,
    segments: &[Segment],
    controller: &mut ScenarioController,
    reading: &Reading,
    operator_input: Option<OperatorInput>,
) -> Result<ControllerStep, RunError> {
    let plan = scenario
        .reference
        .plan(segments)
        .map_err(RunError::NotLoaded)?;
    let tables = scenario
        .controller
        .input_tables()
        .map_err(RunError::NotLoaded)?;
    let t = reading.t_s;
    let tracked = match (operator_input, operator_view(scenario)?) {
        (Some(op), _) => Tracked::Operator(op),
        (None, Some(op)) => Tracked::Operator(op.at(t)),
        (None, None) => Tracked::Plan(&plan),
    };
    Ok(controller.step(t, &reading.measurements, tracked, tables))
}

/// The operator's tables of a scenario with `[operator]`: what a loop
/// follows instead of the plan.
pub fn operator_view(scenario: &Scenario) -> Result<Option<OperatorView<'_>>, RunError> {
    scenario
        .operator
        .as_ref()
        .map(|o| o.view())
        .transpose()
        .map_err(RunError::NotLoaded)
}
/// The trace row of a sample at `t_s`: the controller's step, the truth's
/// outputs and tilt angles, and its true disturbances (q_U, τ_U:
/// [`crate::truth::true_disturbances`]).
pub fn trace_row(
    t_s: f64,
    step: &ControllerStep,
    y: &Outputs,
    (alpha_p, alpha_m): (f64, f64),
    (q_u_true, tau_u_true): (f64, f64),
    engine_torque_nm: f64,
    km_h_per_rad_s: f64,
) -> TraceRow {
    let (out, reference, planned) = (&step.output, &step.reference, &step.planned);
    let op = step.operator;
    TraceRow {
        t_s,
        omega_ref_rad_s: reference.omega_rad_s,
        omega_ref_dot_rad_s2: reference.omega_dot,
        omega_ref_ddot_rad_s3: reference.omega_ddot,
        omega_ref_dddot_rad_s4: reference.omega_dddot,
        omega_plan_rad_s: planned.omega_rad_s,
        reference_delay_s: step.delay_s,
        omega_rad_s: y.omega_m_rad_s,
        omega_meas_rad_s: out.omega_hat_rad_s,
        dp_ref_bar: out.dp_ref.dp_pa * 1e-5,
        dp_ref_dot_bar_s: out.dp_ref.dp_dot * 1e-5,
        dp_ref_ddot_bar_s2: out.dp_ref.dp_ddot * 1e-5,
        dp_bar: y.dp_pa() * 1e-5,
        dp_meas_bar: out.dp_pa * 1e-5,
        p_a_bar: y.p_a_pa * 1e-5,
        p_b_bar: y.p_b_pa * 1e-5,
        omega_p_rad_s: y.pump_speed_rad_s,
        alpha_p,
        alpha_m,
        u_p: step.u_p,
        u_m: step.u_m,
        s_p: out.s_p * 1e-5,
        s_m: out.s_m,
        q_u_true_m3_s: q_u_true,
        q_u_hat_m3_s: out.disturbance.q_u_m3_s,
        tau_u_true_nm: tau_u_true,
        tau_u_hat_nm: out.disturbance.tau_u_nm,
        fault: f64::from(out.status.fault),
        vehicle_speed_km_h: y.omega_m_rad_s * km_h_per_rad_s,
        engine_speed_rpm: y.pump_speed_rad_s * (60.0 / std::f64::consts::TAU),
        pedal: op.map_or(0.0, |o| o.pedal),
        direction: op.map_or(0.0, |o| o.direction.sign()),
        inching: op.map_or(0.0, |o| o.inching),
        dp_cap_bar: step.dp_cap_pa * 1e-5,
        engine_power_kw: engine_torque_nm * y.pump_speed_rad_s * 1e-3,
    }
}
