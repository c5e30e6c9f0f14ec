//! The plant of a scenario driven by a log's inputs, from one log row to the
//! next: what `hst replay` and `hst fit` simulate.
//!
//! * The model is the scenario's `[plant]` (`plant.model`: eq. 11–16, or
//!   the two-line plant), with its `[engine]` and its `[[disturbance]]`
//!   events. `[truth]` is not applied: a replay asks whether `[plant]`
//!   describes the machine that made the log. No sensor model either: the
//!   log holds the measurements.
//! * Inputs ([`Drive`]): the valve commands, held from their row to the
//!   next (an ECU's zero-order hold), through the actuators of eq. 13–14 in
//!   closed form; or the measured angles, linear between rows (the
//!   actuators are then not simulated). A logged pump speed and load torque
//!   are linear between rows; without them the pump speed is the
//!   scenario's (constant, or its governed engine).
//! * Between two rows, however far apart, the state is integrated by RK4
//!   with equal steps of at most [`MAX_STEP_S`]: the result depends on the
//!   log's times, not on hst's sample time, and is a smooth function of the
//!   parameters (fixed steps), as a least-squares fit needs.

use crate::log::LogRow;
use hst_core::actuator::ActuatorPath;
use hst_core::engine::EngineParams;
use hst_core::integrate::OdeSystem;
use hst_core::model::line_pressures;
use hst_core::params::{AngleLimits, DriveParams};
use hst_scenario::vehicle::{PlantModel, VehicleParams};
use hst_scenario::{Disturbance, EngineModel, Scenario};
use hst_sim::error::RunError;
use hst_sim::plant::initial_pump_speed;
use hst_sim::step::{settle, Integrator, RunStats};
use hst_sim::truth::{extra_disturbance, ControlOriented, Truth, TwoLine, Wheels};

/// The longest RK4 step between two log rows, s (0.25 ms; the test
/// `replay_converges_in_the_step` measures what halving it moves).
pub const MAX_STEP_S: f64 = 2.5e-4;

/// The plant evaluations RK4 takes from `t0` to `t1` (4 per step).
pub fn evaluations_between(t0: f64, t1: f64) -> u64 {
    4 * steps_between(t0, t1)
}

fn steps_between(t0: f64, t1: f64) -> u64 {
    // t1 > t0, both finite (the log's rule): at least one step
    ((t1 - t0) / MAX_STEP_S).ceil().clamp(1.0, u32::MAX as f64) as u64
}

/// What drives the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// The valve commands `u_p`, `u_m` through the actuators.
    Commands,
    /// The measured angles `alpha_p`, `alpha_m`.
    Angles,
}

impl Drive {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Drive::Commands => "commands",
            Drive::Angles => "angles",
        }
    }

    /// The log's columns it needs.
    pub fn columns(self) -> [&'static str; 2] {
        match self {
            Drive::Commands => ["u_p", "u_m"],
            Drive::Angles => ["alpha_p", "alpha_m"],
        }
    }
}

/// The plant a log drives: a scenario's `[plant]`, engine and events.
#[derive(Clone, Debug)]
pub struct LogPlant {
    /// `[plant]`.
    pub params: VehicleParams,
    /// The governed engine, or `None` for a constant pump speed.
    pub engine: Option<EngineParams>,
    /// `[[disturbance]]`.
    pub events: Vec<Disturbance>,
}

impl LogPlant {
    /// The plant of `scenario` (module docs).
    pub fn of(scenario: &Scenario) -> Self {
        Self {
            params: scenario.plant.clone(),
            engine: match scenario.engine.model {
                EngineModel::Constant => None,
                EngineModel::Governed => Some(scenario.engine.to_engine_params()),
            },
            events: scenario.disturbance.clone(),
        }
    }
}

/// The simulated quantities after a step, SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Simulated {
    /// p_A (gauge), Pa.
    pub p_a_pa: f64,
    /// p_B (gauge), Pa.
    pub p_b_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// θ_M since the first row, rad.
    pub theta_m_rad: f64,
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

impl Simulated {
    /// Δp, Pa.
    pub fn dp_pa(&self) -> f64 {
        self.p_a_pa - self.p_b_pa
    }
}

/// The plant stepping from row to row.
pub struct LogSimulator {
    model: Model,
}

enum Model {
    ControlOriented(Stepper<4, ControlOriented>),
    TwoLine(Stepper<5, TwoLine>),
}

impl LogSimulator {
    /// The plant at the first row, in the state `first` (the estimate of
    /// [`crate::channels::initial_state`]): Δp (or p_A, p_B), the speed, and
    /// the angles (without angles: the first commands, within the stops,
    /// as if at rest); θ_M = 0; the pump speed as logged or the scenario's.
    pub fn new(plant: &LogPlant, drive: Drive, first: &LogRow) -> Self {
        let omega0_rad_s = first.omega_m_rad_s;
        let base = plant.params.to_drive_params();
        let (pump_limits, motor_limits) = (base.pump_limits(), base.motor_limits());
        let known = |v: f64, fallback: f64| if v.is_finite() { v } else { fallback };
        let alpha_p = known(
            first.alpha_p,
            first.u_p.clamp(pump_limits.min, pump_limits.max),
        );
        let alpha_m = known(
            first.alpha_m,
            first.u_m.clamp(motor_limits.min, motor_limits.max),
        );
        let dp = first.dp_pa;
        let pump_speed_logged = first.pump_speed_rad_s.is_finite();
        let inputs = Inputs {
            drive,
            pump_speed_logged,
            params: base,
            pump_limits,
            motor_limits,
            events: plant.events.clone(),
        };
        let wheels = Wheels::of(&plant.params);
        let extra0 = extra_disturbance(&plant.events, first.t_s, wheels.travel(0.0, omega0_rad_s));
        let model = match plant.params.model {
            PlantModel::ControlOriented => {
                let truth = ControlOriented {
                    params: base,
                    engine: plant.engine,
                    relief_pa: plant.params.relief_pressure_pa(),
                    wheels,
                };
                let wp0 = known(
                    first.pump_speed_rad_s,
                    initial_pump_speed(
                        &plant.params,
                        plant.engine.as_ref(),
                        base.pump_displacement_m3_per_rad * alpha_p * dp,
                        &extra0,
                    ),
                );
                Model::ControlOriented(Stepper::new(
                    truth,
                    [dp, omega0_rad_s, 0.0, wp0],
                    alpha_p,
                    alpha_m,
                    inputs,
                ))
            }
            PlantModel::TwoLine => {
                let params = plant.params.to_two_line_params();
                let (pa, pb) = if first.p_a_pa.is_finite() {
                    (first.p_a_pa, first.p_b_pa)
                } else {
                    line_pressures(dp, params.base.charge_pressure_pa)
                };
                let wp0 = known(
                    first.pump_speed_rad_s,
                    initial_pump_speed(
                        &plant.params,
                        plant.engine.as_ref(),
                        params.pump_displacement(alpha_p) * dp,
                        &extra0,
                    ),
                );
                let truth = TwoLine {
                    params,
                    engine: plant.engine,
                    wheels,
                };
                Model::TwoLine(Stepper::new(
                    truth,
                    [pa, pb, omega0_rad_s, 0.0, wp0],
                    alpha_p,
                    alpha_m,
                    inputs,
                ))
            }
        };
        Self { model }
    }

    /// The simulated quantities now.
    pub fn outputs(&self) -> Simulated {
        match &self.model {
            Model::ControlOriented(s) => s.outputs(),
            Model::TwoLine(s) => s.outputs(),
        }
    }

    /// Starts anew from the Δp (or p_A, p_B) and the speed of `state` (an
    /// estimate as [`Self::new`] takes), keeping the angles, the shaft
    /// angle and the pump speed: a segment of multiple shooting.
    pub fn restart(&mut self, state: &LogRow) {
        match &mut self.model {
            Model::ControlOriented(s) => {
                s.x[0] = state.dp_pa;
                s.x[1] = state.omega_m_rad_s;
            }
            Model::TwoLine(s) => {
                let (pa, pb) = if state.p_a_pa.is_finite() {
                    (state.p_a_pa, state.p_b_pa)
                } else {
                    line_pressures(state.dp_pa, s.truth.params.base.charge_pressure_pa)
                };
                s.x[0] = pa;
                s.x[1] = pb;
                s.x[2] = state.omega_m_rad_s;
            }
        }
    }

    /// Integrates from row `from` to row `to` (`to.t_s > from.t_s`) under
    /// `from`'s commands (or the angles, pump speed and load between the
    /// two rows); a state that leaves physics stops with the time and the
    /// state.
    pub fn advance(&mut self, from: &LogRow, to: &LogRow) -> Result<Simulated, RunError> {
        match &mut self.model {
            Model::ControlOriented(s) => s.advance(from, to),
            Model::TwoLine(s) => s.advance(from, to),
        }
    }
}

/// What every step needs besides the model.
struct Inputs {
    drive: Drive,
    pump_speed_logged: bool,
    params: DriveParams,
    pump_limits: AngleLimits,
    motor_limits: AngleLimits,
    events: Vec<Disturbance>,
}

struct Stepper<const N: usize, T> {
    truth: T,
    x: [f64; N],
    /// RK4, its substeps set for each interval ([`MAX_STEP_S`]).
    integrator: Integrator<N>,
    alpha_p: f64,
    alpha_m: f64,
    inputs: Inputs,
}

impl<const N: usize, T: Truth<N>> Stepper<N, T> {
    fn new(truth: T, x: [f64; N], alpha_p: f64, alpha_m: f64, inputs: Inputs) -> Self {
        Self {
            truth,
            x,
            integrator: Integrator::rk4(1, u64::MAX),
            alpha_p,
            alpha_m,
            inputs,
        }
    }

    fn outputs(&self) -> Simulated {
        let y = self.truth.outputs(&self.x);
        Simulated {
            p_a_pa: y.p_a_pa,
            p_b_pa: y.p_b_pa,
            omega_m_rad_s: y.omega_m_rad_s,
            theta_m_rad: y.theta_m_rad,
            alpha_p: self.alpha_p,
            alpha_m: self.alpha_m,
            pump_speed_rad_s: y.pump_speed_rad_s,
        }
    }

    fn advance(&mut self, from: &LogRow, to: &LogRow) -> Result<Simulated, RunError> {
        let inp = &self.inputs;
        let h = to.t_s - from.t_s;
        let (pump, motor) = match inp.drive {
            Drive::Commands => (
                AnglePath::Actuator(ActuatorPath::new(
                    self.alpha_p,
                    from.u_p,
                    inp.params.pump_time_constant_s,
                    inp.pump_limits,
                )),
                AnglePath::Actuator(ActuatorPath::new(
                    self.alpha_m,
                    from.u_m,
                    inp.params.motor_time_constant_s,
                    inp.motor_limits,
                )),
            ),
            Drive::Angles => (
                AnglePath::linear(from.alpha_p, to.alpha_p, h),
                AnglePath::linear(from.alpha_m, to.alpha_m, h),
            ),
        };
        if inp.pump_speed_logged {
            self.x[N - 1] = from.pump_speed_rad_s;
        }
        let sys = Interval {
            truth: &self.truth,
            events: &inp.events,
            t0: from.t_s,
            pump: &pump,
            motor: &motor,
            pump_speed: inp
                .pump_speed_logged
                .then(|| Ramp::new(from.pump_speed_rad_s, to.pump_speed_rad_s, h)),
            load: Ramp::new(from.load_torque_nm, to.load_torque_nm, h),
        };
        let steps = u32::try_from(steps_between(from.t_s, to.t_s)).unwrap_or(u32::MAX);
        self.integrator.set_substeps(steps);
        let angles = (self.alpha_p, self.alpha_m);
        let rate0 = sys.rate(from.t_s, &self.x);
        let diverged = |x: &[f64; N], t_s: f64, angles: (f64, f64), reason: String| {
            RunError::diverged(t_s, &self.truth.outputs(x), angles, reason)
        };
        let mut x = self
            .integrator
            .advance(&sys, from.t_s, &self.x, &rate0, h, &mut RunStats::default())
            .map_err(|reason| diverged(&self.x, from.t_s, angles, reason))?;
        let angles = (pump.at(h), motor.at(h));
        let settled = settle(&self.truth, &inp.events, to.t_s, &mut x);
        (self.x, (self.alpha_p, self.alpha_m)) = (x, angles);
        settled.map_err(|reason| diverged(&x, to.t_s, angles, reason))?;
        Ok(self.outputs())
    }
}

/// An angle over one interval.
enum AnglePath {
    /// Under a held command (eq. 13–14, closed form).
    Actuator(ActuatorPath),
    /// Linear between two logged values.
    Linear(Ramp),
}

impl AnglePath {
    fn linear(a0: f64, a1: f64, h: f64) -> Self {
        Self::Linear(Ramp::new(a0, a1, h))
    }

    fn at(&self, tau: f64) -> f64 {
        match self {
            Self::Actuator(p) => p.at(tau),
            Self::Linear(r) => r.at(tau),
        }
    }
}

/// A value linear over an interval: v0 + slope τ.
#[derive(Clone, Copy)]
struct Ramp {
    v0: f64,
    slope: f64,
}

impl Ramp {
    fn new(v0: f64, v1: f64, h: f64) -> Self {
        Self {
            v0,
            slope: (v1 - v0) / h,
        }
    }

    fn at(&self, tau: f64) -> f64 {
        self.v0 + self.slope * tau
    }
}

/// The plant over one log interval.
struct Interval<'a, T> {
    truth: &'a T,
    events: &'a [Disturbance],
    t0: f64,
    pump: &'a AnglePath,
    motor: &'a AnglePath,
    /// The logged pump speed, which replaces the state's.
    pump_speed: Option<Ramp>,
    load: Ramp,
}

impl<const N: usize, T: Truth<N>> OdeSystem<N> for Interval<'_, T> {
    fn rate(&self, t: f64, x: &[f64; N]) -> [f64; N] {
        let tau = t - self.t0;
        let mut extra = extra_disturbance(self.events, t, self.truth.travel(x));
        extra.load_torque_nm += self.load.at(tau);
        let mut xs = *x;
        if let Some(w) = self.pump_speed {
            xs[N - 1] = w.at(tau);
        }
        let mut r = self
            .truth
            .rate(&xs, self.pump.at(tau), self.motor.at(tau), &extra);
        if let Some(w) = self.pump_speed {
            // the state follows the logged speed exactly (RK4 integrates a
            // constant rate exactly)
            r[N - 1] = w.slope;
        }
        r
    }
}
