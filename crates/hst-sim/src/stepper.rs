//! A scenario's truth plant and its controller, each stepped by its caller,
//! one interval at a time: for a controller or a plant that is not hst's
//! (the Python package's `Plant` and `Controller`, the FMUs).
//!
//! [`PlantStepper`]: the pieces are the runner's ([`crate::runner`]): the
//! truth and its initial state ([`TruthSetup`]), the sensors and the
//! scenario's sensor faults, the disturbance events, the actuators in closed
//! form under the held command ([`SampleSystem`]), RK4 or DP5 over the
//! interval, the projection and the divergence checks. Stepped every
//! `controller.sample_time_s` with the commands of hst's own controller, it
//! gives the run's truth bit for bit (a test closes the loop both ways).
//!
//! A reading is taken once per instant, as the runner does: at t = 0 by
//! [`PlantStepper::new`], then after each [`PlantStepper::step`] (the noise
//! streams advance once per reading).
//!
//! [`ScenarioController`]: the deployable controller of a scenario with what
//! the runner puts around it at every sample: the plan re-timed by the
//! reference governor (fed with the previous step's estimates and the
//! measured pump speed), or a reference the caller gives, and the open-loop
//! tables. The runner steps one itself.

use crate::runner::{table_value, trace_row, true_disturbances, RunError, RunStats, TruthSetup};
use crate::scenario::{
    ControllerKind, Disturbance, InputTable, IntegratorMethod, OperatorView, Scenario,
};
use crate::sensors::{FaultInjector, Sensors, TrueOutputs};
use crate::trace::TraceRow;
use crate::truth::{
    engine_torque_nm, extra_disturbance, stage_decays, with_load, Outputs, SampleSystem, Truth,
};
use hst_core::actuator::ActuatorPath;
use hst_core::controller::{DriveController, Measurements, StepOutput};
use hst_core::driving::{DriveState, DrivingFunctions, DrivingOutput, OperatorInput};
use hst_core::governor::{GovernorInput, ReferenceGovernor};
use hst_core::integrate::{Dopri5, IntegrateError, Rk4};
use hst_core::params::DriveParams;
use hst_core::trajectory::{Segment, SpeedPlan, SpeedReference};
use std::sync::Arc;

/// What the plant is at an instant, and what its sensors read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The instant, s.
    pub t_s: f64,
    /// The true line pressures, speeds and shaft angle.
    pub outputs: Outputs,
    /// The true normalised tilt angles α̃_P, α̃_M.
    pub alpha_p: f64,
    /// See `alpha_p`.
    pub alpha_m: f64,
    /// What the sensors give the controller (noise, encoder, faults).
    pub measurements: Measurements,
}

/// How time is kept: as the runner keeps it (k T_s) while every step is
/// one sample, else summed.
#[derive(Clone, Copy, Debug)]
enum Clock {
    Samples(u64),
    Free(f64),
}

/// One truth model stepped ([`PlantStepper`] holds one of the two).
#[derive(Clone)]
struct Stepped<const N: usize, T: Truth<N>> {
    truth: T,
    x: [f64; N],
    rk4: Rk4,
    dp5: Dopri5<N>,
    dp5_max_steps: u32,
}

/// The scenario's truth as the caller steps it. Plain data: a clone is a
/// snapshot.
#[derive(Clone)]
pub struct PlantStepper {
    model: Model,
    events: Vec<Disturbance>,
    truth_params: DriveParams,
    alpha_p: f64,
    alpha_m: f64,
    sensors: Sensors,
    faults: FaultInjector,
    method: IntegratorMethod,
    sample_time_s: f64,
    substeps: u32,
    /// The actuators' decays at the stages of one sample.
    decays: [(f64, f64, f64); 2],
    max_evaluations: u64,
    stats: RunStats,
    clock: Clock,
    /// The caller's load torque at the motor shaft beyond the events', N·m.
    load_torque_nm: f64,
}

/// The truth model and its state.
#[derive(Clone)]
enum Model {
    ControlOriented(Stepped<4, crate::truth::ControlOriented>),
    TwoLine(Stepped<5, crate::truth::TwoLine>),
}

impl<const N: usize, T: Truth<N>> Stepped<N, T> {
    fn new(truth: T, x: [f64; N], abs_tol: [f64; N], scenario: &Scenario) -> Self {
        let it = &scenario.integrator;
        let dp5 = Dopri5::new(it.rel_tol, abs_tol);
        Self {
            truth,
            x,
            rk4: Rk4 {
                substeps: it.substeps,
            },
            dp5_max_steps: dp5.max_steps,
            dp5,
        }
    }
}

/// The state of a diverged plant, as the runner words it.
fn diverged(t_s: f64, y: &Outputs, alpha_p: f64, alpha_m: f64, reason: String) -> RunError {
    RunError::Diverged {
        t_s,
        reason,
        dp_bar: y.dp_pa() * 1e-5,
        omega_rad_s: y.omega_m_rad_s,
        alpha_p,
        alpha_m,
    }
}

impl PlantStepper {
    /// The truth of a validated scenario at t = 0, and its first reading.
    pub fn new(scenario: &Scenario) -> Result<(Self, Reading), RunError> {
        Self::starting(scenario, None)
    }

    /// [`PlantStepper::new`] with the pump held at `pump_speed_rad_s`
    /// instead of the scenario's constant speed (then
    /// [`PlantStepper::set_pump_speed_rad_s`] moves it); an error with the
    /// governed engine, which drives the pump itself.
    pub fn with_pump_speed(
        scenario: &Scenario,
        pump_speed_rad_s: f64,
    ) -> Result<(Self, Reading), RunError> {
        Self::starting(scenario, Some(pump_speed_rad_s))
    }

    fn starting(
        scenario: &Scenario,
        pump_speed_rad_s: Option<f64>,
    ) -> Result<(Self, Reading), RunError> {
        let segments = scenario.reference.core_segments();
        let plan = scenario
            .reference
            .plan(&segments)
            .map_err(RunError::NotLoaded)?;
        let model = match TruthSetup::of(scenario, &plan) {
            TruthSetup::ControlOriented(truth, x0, tol) => {
                Model::ControlOriented(Stepped::new(truth, x0, tol, scenario))
            }
            TruthSetup::TwoLine(truth, x0, tol) => {
                Model::TwoLine(Stepped::new(truth, x0, tol, scenario))
            }
        };
        let truth_params = scenario.truth_params().to_drive_params();
        let sample_time_s = scenario.controller.sample_time_s;
        let substeps = scenario.integrator.substeps.max(1);
        let mut plant = Self {
            model,
            events: scenario.disturbance.clone(),
            truth_params,
            alpha_p: scenario.initial.alpha_p,
            alpha_m: scenario.initial.alpha_m,
            sensors: Sensors::new(&scenario.sensors),
            faults: FaultInjector::new(&scenario.fault),
            method: scenario.integrator.method,
            sample_time_s,
            substeps,
            decays: stage_decays(
                sample_time_s / f64::from(substeps),
                truth_params.pump_time_constant_s,
                truth_params.motor_time_constant_s,
            ),
            max_evaluations: scenario.limits.max_plant_evaluations,
            stats: RunStats::default(),
            clock: Clock::Samples(0),
            load_torque_nm: 0.0,
        };
        if let Some(w) = pump_speed_rad_s {
            plant.set_pump_speed_rad_s(w)?;
        }
        let first = plant.read()?;
        Ok((plant, first))
    }

    /// The current time, s.
    pub fn t_s(&self) -> f64 {
        match self.clock {
            Clock::Samples(k) => k as f64 * self.sample_time_s,
            Clock::Free(t) => t,
        }
    }

    /// The scenario's sample time T_s, s: the step a run takes.
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// The counters so far: `samples` counts the intervals stepped, with
    /// the plant evaluations and DP5's rejected steps.
    pub fn stats(&self) -> RunStats {
        self.stats
    }

    /// The names of the state's components, SI units in the names.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self.model {
            Model::ControlOriented(_) => {
                &["dp_pa", "omega_m_rad_s", "theta_m_rad", "omega_p_rad_s"]
            }
            Model::TwoLine(_) => &[
                "p_a_pa",
                "p_b_pa",
                "omega_m_rad_s",
                "theta_m_rad",
                "omega_p_rad_s",
            ],
        }
    }

    /// A load torque at the motor shaft beyond the scenario's events, N·m,
    /// held over the following steps (finite: the caller's to check).
    pub fn set_load_torque_nm(&mut self, load_torque_nm: f64) {
        self.load_torque_nm = load_torque_nm;
    }

    /// Whether the pump's speed is the governed engine's (a state of the
    /// plant) rather than held where the scenario or the caller puts it.
    pub fn has_engine(&self) -> bool {
        match &self.model {
            Model::ControlOriented(m) => m.truth.engine.is_some(),
            Model::TwoLine(m) => m.truth.engine.is_some(),
        }
    }

    /// Holds the pump at `pump_speed_rad_s` (> 0, finite) from now on:
    /// the speed of a pump driven by a caller's engine model. An error with
    /// the governed engine of the scenario, which drives the pump itself.
    pub fn set_pump_speed_rad_s(&mut self, pump_speed_rad_s: f64) -> Result<(), RunError> {
        if self.has_engine() {
            let y = self.outputs();
            return Err(diverged(
                self.t_s(),
                &y,
                self.alpha_p,
                self.alpha_m,
                "the pump speed is the governed engine's (engine.model = \"governed\"): \
                 it cannot be set from outside"
                    .into(),
            ));
        }
        match &mut self.model {
            Model::ControlOriented(m) => m.x[3] = pump_speed_rad_s,
            Model::TwoLine(m) => m.x[4] = pump_speed_rad_s,
        }
        Ok(())
    }

    /// The lumped disturbances (q_U, τ_U) of the truth now, as the nominal
    /// model `nominal` sees them ([`crate::runner::true_disturbances`]): what
    /// the trace's `q_u_true_m3_s`, `tau_u_true_nm` hold.
    pub fn true_disturbances(&self, nominal: &DriveParams) -> (f64, f64) {
        let angles = (self.alpha_p, self.alpha_m);
        let y = self.outputs();
        let rates = match &self.model {
            Model::ControlOriented(m) => self.rates_now(m, angles),
            Model::TwoLine(m) => self.rates_now(m, angles),
        };
        true_disturbances(nominal, &y, angles, rates)
    }

    /// The torque the engine delivers now: the pump's and the working
    /// hydraulics' ([`crate::truth::engine_torque_nm`]), N·m.
    pub fn engine_torque_nm(&self) -> f64 {
        match &self.model {
            Model::ControlOriented(m) => self.engine_torque_of(m),
            Model::TwoLine(m) => self.engine_torque_of(m),
        }
    }

    fn engine_torque_of<const N: usize, T: Truth<N>>(&self, m: &Stepped<N, T>) -> f64 {
        let extra = extra_disturbance(&self.events, self.t_s(), m.truth.travel(&m.x));
        engine_torque_nm(&m.truth, &m.x, self.alpha_p, &extra)
    }

    /// (Δṗ, ω̇_M) of `m` now under the events and the caller's load torque.
    fn rates_now<const N: usize, T: Truth<N>>(
        &self,
        m: &Stepped<N, T>,
        (alpha_p, alpha_m): (f64, f64),
    ) -> (f64, f64) {
        let extra = with_load(
            extra_disturbance(&self.events, self.t_s(), m.truth.travel(&m.x)),
            self.load_torque_nm,
        );
        m.truth
            .dp_and_omega_rate(&m.truth.rate(&m.x, alpha_p, alpha_m, &extra))
    }

    /// The integrated state, in the order of [`PlantStepper::state_names`].
    pub fn state(&self) -> Vec<f64> {
        match &self.model {
            Model::ControlOriented(m) => m.x.to_vec(),
            Model::TwoLine(m) => m.x.to_vec(),
        }
    }

    /// Holds `u_p`, `u_m` over `dt_s` (> 0, finite: the caller's to check),
    /// integrates, and reads the plant at the end. A non-finite command or
    /// a state that leaves physics is [`RunError::Diverged`]; the plant is
    /// then not to be stepped further.
    pub fn step(&mut self, u_p: f64, u_m: f64, dt_s: f64) -> Result<Reading, RunError> {
        let t = self.t_s();
        if !(u_p.is_finite() && u_m.is_finite()) {
            let y = self.outputs();
            return Err(diverged(
                t,
                &y,
                self.alpha_p,
                self.alpha_m,
                "the command is not finite".into(),
            ));
        }
        let one_sample = dt_s == self.sample_time_s;
        let decays = if one_sample {
            self.decays
        } else {
            stage_decays(
                dt_s / f64::from(self.substeps),
                self.truth_params.pump_time_constant_s,
                self.truth_params.motor_time_constant_s,
            )
        };
        let pump = ActuatorPath::new(
            self.alpha_p,
            u_p,
            self.truth_params.pump_time_constant_s,
            self.truth_params.pump_limits(),
        );
        let motor = ActuatorPath::new(
            self.alpha_m,
            u_m,
            self.truth_params.motor_time_constant_s,
            self.truth_params.motor_limits(),
        );
        let angles = match &mut self.model {
            Model::ControlOriented(m) => advance(
                m,
                (&self.events, self.load_torque_nm),
                t,
                dt_s,
                (pump, motor, decays),
                (self.method, self.max_evaluations, &mut self.stats),
                (self.alpha_p, self.alpha_m),
            ),
            Model::TwoLine(m) => advance(
                m,
                (&self.events, self.load_torque_nm),
                t,
                dt_s,
                (pump, motor, decays),
                (self.method, self.max_evaluations, &mut self.stats),
                (self.alpha_p, self.alpha_m),
            ),
        }?;
        (self.alpha_p, self.alpha_m) = angles;
        self.clock = match self.clock {
            Clock::Samples(k) if one_sample => Clock::Samples(k + 1),
            _ => Clock::Free(t + dt_s),
        };
        self.read()
    }

    /// The outputs of the current state.
    fn outputs(&self) -> Outputs {
        match &self.model {
            Model::ControlOriented(m) => m.truth.outputs(&m.x),
            Model::TwoLine(m) => m.truth.outputs(&m.x),
        }
    }

    /// At the current time: the events' projection, the checks, the
    /// sensors (once per instant).
    fn read(&mut self) -> Result<Reading, RunError> {
        let t = self.t_s();
        let checked = match &mut self.model {
            Model::ControlOriented(m) => project_and_check(m, &self.events, t),
            Model::TwoLine(m) => project_and_check(m, &self.events, t),
        };
        let y = self.outputs();
        if let Err(reason) = checked {
            return Err(diverged(t, &y, self.alpha_p, self.alpha_m, reason));
        }
        let measurements = self.faults.apply(
            t,
            self.sensors.measure(&TrueOutputs {
                p_a_pa: y.p_a_pa,
                p_b_pa: y.p_b_pa,
                theta_m_rad: y.theta_m_rad,
                alpha_p: self.alpha_p,
                alpha_m: self.alpha_m,
                pump_speed_rad_s: y.pump_speed_rad_s,
            }),
        );
        Ok(Reading {
            t_s: t,
            outputs: y,
            alpha_p: self.alpha_p,
            alpha_m: self.alpha_m,
            measurements,
        })
    }
}

/// The runner's checks at a sample instant `t`, after the projection
/// under the events then.
fn project_and_check<const N: usize, T: Truth<N>>(
    m: &mut Stepped<N, T>,
    events: &[Disturbance],
    t: f64,
) -> Result<(), String> {
    let extra = extra_disturbance(events, t, m.truth.travel(&m.x));
    m.truth.project(&mut m.x, &extra);
    if m.x.iter().any(|v| !v.is_finite()) {
        return Err("the state is not finite".into());
    }
    match m.truth.check(&m.x) {
        Some(reason) => Err(reason),
        None => Ok(()),
    }
}

/// Integrates `m` from `t` over `dt` under the actuator paths, as the
/// runner does (RK4 from the first stage, or DP5 within the evaluations
/// left); the angles at the end.
fn advance<const N: usize, T: Truth<N>>(
    m: &mut Stepped<N, T>,
    (events, load_torque_nm): (&[Disturbance], f64),
    t: f64,
    dt: f64,
    (pump, motor, decays): (ActuatorPath, ActuatorPath, [(f64, f64, f64); 2]),
    (method, max_evaluations, stats): (IntegratorMethod, u64, &mut RunStats),
    (alpha_p, alpha_m): (f64, f64),
) -> Result<(f64, f64), RunError> {
    let extra = with_load(
        extra_disturbance(events, t, m.truth.travel(&m.x)),
        load_torque_nm,
    );
    let mut sys = SampleSystem::new(&m.truth, events, t, pump, motor, decays);
    sys.load_torque_nm = load_torque_nm;
    let fail = |m: &Stepped<N, T>, reason: String| {
        diverged(t, &m.truth.outputs(&m.x), alpha_p, alpha_m, reason)
    };
    m.x = match method {
        IntegratorMethod::Rk4 => {
            let rate0 = m.truth.rate(&m.x, alpha_p, alpha_m, &extra);
            stats.rate_evaluations += 4 * u64::from(m.rk4.substeps);
            m.rk4.advance_from(&sys, t, &m.x, &rate0, dt)
        }
        IntegratorMethod::Dopri5 => {
            // The steps left within the limit: an interval takes one
            // evaluation for its first stage and 6 per step.
            let left = max_evaluations.saturating_sub(stats.rate_evaluations);
            let budget = u32::try_from(left.saturating_sub(1) / 6).unwrap_or(u32::MAX);
            m.dp5.max_steps = m.dp5_max_steps.min(budget);
            let (xn, s) = match m.dp5.advance(&sys, t, &m.x, dt) {
                Ok(r) => r,
                Err(IntegrateError::TooManySteps { .. }) if budget < m.dp5_max_steps => {
                    return Err(fail(
                        m,
                        format!(
                            "DP5's adaptive steps need more plant evaluations than \
                             limits.max_plant_evaluations = {max_evaluations} (raise it \
                             for a run that takes that many)"
                        ),
                    ))
                }
                Err(e) => return Err(fail(m, format!("DP5 {e}"))),
            };
            stats.rate_evaluations += u64::from(s.evaluations);
            stats.rejected_steps += u64::from(s.rejected);
            xn
        }
    };
    stats.samples += 1;
    Ok(sys.angles(dt))
}

/// What the controller tracks at a sample.
#[derive(Clone, Copy)]
pub enum Tracked<'a> {
    /// The scenario's plan at the sample's time, re-timed by the governor
    /// where `reference.retime` says so.
    Plan(&'a dyn SpeedPlan),
    /// A reference the caller gives (ω_Md and three derivatives).
    Given(SpeedReference),
    /// The operator's pedals and lever through the driving functions
    /// (`[operator]`'s settings, [`hst_core::driving`]): the reference made
    /// online, with its pressure cap.
    Operator(OperatorInput),
}

/// One sample of a [`ScenarioController`].
#[derive(Clone, Copy, Debug)]
pub struct ControllerStep {
    /// The commands to hold until the next sample: the controller's, or
    /// the open-loop tables' at the sample's time.
    pub u_p: f64,
    /// See `u_p`.
    pub u_m: f64,
    /// Everything the controller returned.
    pub output: StepOutput,
    /// The reference tracked (re-timed, or the caller's).
    pub reference: SpeedReference,
    /// The plan at the sample's time before re-timing (the caller's
    /// reference where given).
    pub planned: SpeedReference,
    /// The governor's delay t − σ, s (0 without it).
    pub delay_s: f64,
    /// The driving functions' answer (with [`Tracked::Operator`]).
    pub driving: Option<DrivingOutput>,
    /// What the operator gave (with [`Tracked::Operator`]).
    pub operator: Option<OperatorInput>,
    /// The cap on |Δp_d| in effect, Pa: `dp_ref_max_pa`, or the driving
    /// functions' where lower.
    pub dp_cap_pa: f64,
}

/// The controller of a scenario as the runner steps it ([module docs](self)).
/// Plain data: a clone is a snapshot.
#[derive(Clone, Debug)]
pub struct ScenarioController {
    controller: DriveController,
    /// The reference governor (`reference.retime`).
    governor: Option<ReferenceGovernor>,
    /// q̂_U, τ̂_U and ω̂_M of the previous step (NaN before the first):
    /// what the governor and the driving functions take.
    estimates: (f64, f64, f64),
    open_loop: bool,
    /// The driving functions of `[operator]` (its defaults without one).
    driving: DrivingFunctions,
    /// Their state at t = 0: at rest at `initial.omega_rad_s`.
    omega0_rad_s: f64,
    /// The controller's own cap `dp_ref_max_pa`.
    dp_max_pa: f64,
}

impl ScenarioController {
    /// The controller of a validated scenario (`Scenario::controller_config`).
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let cfg = scenario.controller_config();
        let controller = DriveController::new(cfg).map_err(RunError::Config)?;
        let governor = scenario
            .reference
            .retime
            .then(|| ReferenceGovernor::new(&cfg, scenario.reference.governor.to_core()))
            .transpose()
            .map_err(RunError::Governor)?;
        let operator = scenario.operator.clone().unwrap_or_default();
        let omega0_rad_s = scenario.initial.omega_rad_s;
        let driving = DrivingFunctions::new(
            operator.to_driving_config(&scenario.plant, &scenario.engine.full_load_torque),
            cfg.nominal,
            cfg.u_md,
            cfg.dp_ref_max_pa,
            cfg.sample_time_s,
            omega0_rad_s,
        );
        Ok(Self {
            controller,
            governor,
            estimates: (f64::NAN, f64::NAN, f64::NAN),
            open_loop: scenario.controller.kind == ControllerKind::OpenLoop,
            driving,
            omega0_rad_s,
            dp_max_pa: cfg.dp_ref_max_pa,
        })
    }

    /// The sample at `t_s` (the samples T_s apart, from 0): the
    /// measurements and what to track in, the commands out. `tables` are
    /// the scenario's open-loop inputs (`Controller::input_tables`), read
    /// for `controller.kind = "open-loop"` only.
    pub fn step(
        &mut self,
        t_s: f64,
        measurements: &Measurements,
        tracked: Tracked<'_>,
        tables: (&InputTable, &InputTable),
    ) -> ControllerStep {
        let mut driving = None;
        let mut operator = None;
        let (planned, reference, delay_s) = match tracked {
            Tracked::Given(r) => (r, r, 0.0),
            Tracked::Operator(op) => {
                let d = self.driving.step(
                    &op,
                    &DriveState {
                        pump_speed_rad_s: measurements.pump_speed_rad_s,
                        alpha_p: measurements.alpha_p,
                        omega_rad_s: self.estimates.2,
                        tau_u_hat_nm: self.estimates.1,
                    },
                );
                driving = Some(d);
                operator = Some(op);
                let demand = SpeedReference {
                    omega_rad_s: d.demand_rad_s,
                    omega_dot: 0.0,
                    omega_ddot: 0.0,
                    omega_dddot: 0.0,
                };
                (demand, d.reference, 0.0)
            }
            Tracked::Plan(plan) => {
                let planned = plan.at(t_s);
                match self.governor.as_mut() {
                    Some(g) => {
                        let r = g.step(
                            plan,
                            t_s,
                            &GovernorInput {
                                tau_u_hat_nm: self.estimates.1,
                                q_u_hat_m3_s: self.estimates.0,
                                pump_speed_rad_s: measurements.pump_speed_rad_s,
                            },
                        );
                        (planned, r.reference, r.delay_s)
                    }
                    None => (planned, planned, 0.0),
                }
            }
        };
        let output = match driving {
            Some(d) => self
                .controller
                .step_capped(measurements, &reference, d.dp_cap_pa),
            None => self.controller.step(measurements, &reference),
        };
        self.estimates = (
            output.disturbance.q_u_m3_s,
            output.disturbance.tau_u_nm,
            output.omega_hat_rad_s,
        );
        let (u_p, u_m) = if self.open_loop {
            (table_value(tables.0, t_s), table_value(tables.1, t_s))
        } else {
            (output.u_p, output.u_m)
        };
        ControllerStep {
            u_p,
            u_m,
            output,
            reference,
            planned,
            delay_s,
            driving,
            operator,
            dp_cap_pa: driving.map_or(self.dp_max_pa, |d| d.dp_cap_pa.min(self.dp_max_pa)),
        }
    }

    /// Back to the state after construction (estimators, integrals, the
    /// latched faults, the governor).
    pub fn reset(&mut self) {
        self.controller.reset();
        if let Some(g) = self.governor.as_mut() {
            g.reset();
        }
        self.driving.reset(self.omega0_rad_s);
        self.estimates = (f64::NAN, f64::NAN, f64::NAN);
    }
}

/// The whole closed loop of a scenario, stepped one sample at a time by its
/// caller: [`PlantStepper`] under [`ScenarioController`], the runner's loop
/// (a test holds them equal bit for bit), with its rows. Plain data: a
/// clone is a snapshot.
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
        let step = {
            let plan = scenario
                .reference
                .plan(&segments)
                .map_err(RunError::NotLoaded)?;
            let tables = scenario
                .controller
                .input_tables()
                .map_err(RunError::NotLoaded)?;
            let tracked = match (operator_input, operator_view(scenario)?) {
                (Some(op), _) => Tracked::Operator(op),
                (None, Some(op)) => Tracked::Operator(op.at(0.0)),
                (None, None) => Tracked::Plan(&plan),
            };
            controller.step(0.0, &reading.measurements, tracked, tables)
        };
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
            return Err(RunError::Diverged {
                t_s: r.t_s,
                reason: "the controller returned a non-finite command".into(),
                dp_bar: r.outputs.dp_pa() * 1e-5,
                omega_rad_s: r.outputs.omega_m_rad_s,
                alpha_p: r.alpha_p,
                alpha_m: r.alpha_m,
            });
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
        let sc = &self.scenario;
        let plan = sc
            .reference
            .plan(&self.segments)
            .map_err(RunError::NotLoaded)?;
        let tables = sc.controller.input_tables().map_err(RunError::NotLoaded)?;
        let t = self.reading.t_s;
        let tracked = match (self.operator_input, operator_view(sc)?) {
            (Some(op), _) => Tracked::Operator(op),
            (None, Some(op)) => Tracked::Operator(op.at(t)),
            (None, None) => Tracked::Plan(&plan),
        };
        self.step = self
            .controller
            .step(t, &self.reading.measurements, tracked, tables);
        self.row = self.row_now()?;
        Ok(&self.row)
    }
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
