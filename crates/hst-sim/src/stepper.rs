//! A scenario's truth plant stepped by its caller, one interval at a time:
//! for a controller that is not hst's (the Python package's `Plant`).
//!
//! The pieces are the runner's ([`crate::runner`]): the truth and its
//! initial state ([`TruthSetup`]), the sensors and the scenario's sensor
//! faults, the disturbance events, the actuators in closed form under the
//! held command ([`SampleSystem`]), RK4 or DP5 over the interval, the
//! projection and the divergence checks. Stepped every
//! `controller.sample_time_s` with the commands of hst's own controller, it
//! gives the run's truth bit for bit (a test closes the loop both ways).
//!
//! A reading is taken once per instant, as the runner does: at t = 0 by
//! [`PlantStepper::new`], then after each [`PlantStepper::step`] (the noise
//! streams advance once per reading).

use crate::runner::{RunError, RunStats, TruthSetup};
use crate::scenario::{Disturbance, IntegratorMethod, Scenario};
use crate::sensors::{FaultInjector, Sensors, TrueOutputs};
use crate::truth::{extra_disturbance, stage_decays, Outputs, SampleSystem, Truth};
use hst_core::actuator::ActuatorPath;
use hst_core::controller::Measurements;
use hst_core::integrate::{Dopri5, IntegrateError, Rk4};
use hst_core::params::DriveParams;
use hst_core::trajectory::{SpeedPlan, SpeedTrajectory};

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
struct Stepped<const N: usize, T: Truth<N>> {
    truth: T,
    x: [f64; N],
    rk4: Rk4,
    dp5: Dopri5<N>,
    dp5_max_steps: u32,
}

/// The scenario's truth as the caller steps it.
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
}

/// The truth model and its state.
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
        let segments = scenario.reference.core_segments();
        let trajectory = SpeedTrajectory {
            initial_omega_rad_s: scenario.reference.initial_omega_rad_s,
            segments: &segments,
        };
        let plan: &dyn SpeedPlan = match scenario.reference.cycle().map_err(RunError::NotLoaded)? {
            Some(cycle) => cycle,
            None => &trajectory,
        };
        let model = match TruthSetup::of(scenario, plan) {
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
        };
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
                &self.events,
                t,
                dt_s,
                (pump, motor, decays),
                (self.method, self.max_evaluations, &mut self.stats),
                (self.alpha_p, self.alpha_m),
            ),
            Model::TwoLine(m) => advance(
                m,
                &self.events,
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
        let extra = extra_disturbance(&self.events, t);
        let checked = match &mut self.model {
            Model::ControlOriented(m) => project_and_check(m, &extra),
            Model::TwoLine(m) => project_and_check(m, &extra),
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

/// The runner's checks at a sample instant, after the projection.
fn project_and_check<const N: usize, T: Truth<N>>(
    m: &mut Stepped<N, T>,
    extra: &hst_core::model::ExtraDisturbance,
) -> Result<(), String> {
    m.truth.project(&mut m.x, extra);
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
    events: &[Disturbance],
    t: f64,
    dt: f64,
    (pump, motor, decays): (ActuatorPath, ActuatorPath, [(f64, f64, f64); 2]),
    (method, max_evaluations, stats): (IntegratorMethod, u64, &mut RunStats),
    (alpha_p, alpha_m): (f64, f64),
) -> Result<(f64, f64), RunError> {
    let extra = extra_disturbance(events, t);
    let sys = SampleSystem::new(&m.truth, events, t, pump, motor, decays);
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
