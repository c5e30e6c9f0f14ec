//! The simulated truth: the plant models the runner integrates between
//! samples, behind one small trait.
//!
//! * [`ControlOriented`]: the controller's model (eq. 11–16), state
//!   [Δp, ω_M, θ_M, ω_P].
//! * [`TwoLine`]: [`hst_core::two_line`], state [p_A, p_B, ω_M, θ_M, ω_P].
//!
//! Both carry the pump speed ω_P as their last state: constant, or driven by
//! the governed engine ([`hst_core::engine`]) under the pump's torque.

use crate::scenario::Disturbance;
use hst_core::actuator::ActuatorPath;
use hst_core::engine::EngineParams;
use hst_core::integrate::OdeSystem;
use hst_core::model::{self, line_pressures, ExtraDisturbance, HydroMechState};
use hst_core::params::DriveParams;
use hst_core::two_line::{TwoLineParams, TwoLineState};

/// The disturbance events active at time `t_s`, summed.
pub fn extra_disturbance(events: &[Disturbance], t_s: f64) -> ExtraDisturbance {
    let mut e = ExtraDisturbance::default();
    for d in events {
        match *d {
            Disturbance::ExtraLeakage {
                at_s,
                coefficient_m3_per_s_pa,
            } if t_s >= at_s => {
                e.cross_leakage_m3_per_s_pa += coefficient_m3_per_s_pa;
            }
            Disturbance::LoadTorqueStep { at_s, torque_nm } if t_s >= at_s => {
                e.load_torque_nm += torque_nm;
            }
            Disturbance::ShaftLocked { at_s } if t_s >= at_s => e.shaft_locked = true,
            _ => {}
        }
    }
    e
}

/// `extra` with a caller's load torque added (none added for 0: a run's
/// sums stay as they are, bit for bit).
pub fn with_load(mut extra: ExtraDisturbance, load_torque_nm: f64) -> ExtraDisturbance {
    if load_torque_nm != 0.0 {
        extra.load_torque_nm += load_torque_nm;
    }
    extra
}

/// What the sensors and the trace read off a truth state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// p_A (gauge), Pa.
    pub p_a_pa: f64,
    /// p_B (gauge), Pa.
    pub p_b_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// θ_M, rad.
    pub theta_m_rad: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

impl Outputs {
    /// Δp = p_A − p_B, Pa.
    pub fn dp_pa(&self) -> f64 {
        self.p_a_pa - self.p_b_pa
    }
}

/// A plant model the runner can simulate.
pub trait Truth<const N: usize> {
    /// ẋ at time `t` with the given tilt angles and disturbances.
    fn rate(&self, x: &[f64; N], alpha_p: f64, alpha_m: f64, extra: &ExtraDisturbance) -> [f64; N];
    /// The measurable quantities of a state.
    fn outputs(&self, x: &[f64; N]) -> Outputs;
    /// (Δṗ, ω̇_M) from a rate vector.
    fn dp_and_omega_rate(&self, rate: &[f64; N]) -> (f64, f64);
    /// After each step: limits the state to physics (vapour floor) and
    /// blocks the shaft when it is locked.
    fn project(&self, x: &mut [f64; N], extra: &ExtraDisturbance);
    /// Why the state has left physics, if it has.
    fn check(&self, x: &[f64; N]) -> Option<String>;
}

/// ω̇_P of the engine, or 0 for a constant pump speed.
fn engine_rate(engine: Option<&EngineParams>, omega_p: f64, pump_torque_nm: f64) -> f64 {
    engine.map_or(0.0, |e| e.speed_rate(omega_p, pump_torque_nm))
}

/// The control-oriented model as the truth.
#[derive(Clone, Debug)]
pub struct ControlOriented {
    /// Truth parameters.
    pub params: DriveParams,
    /// The governed engine, or `None` for a constant pump speed.
    pub engine: Option<EngineParams>,
    /// Relief setting: beyond it the model no longer describes the machine, Pa.
    pub relief_pa: f64,
}

impl Truth<4> for ControlOriented {
    #[inline]
    fn rate(&self, x: &[f64; 4], alpha_p: f64, alpha_m: f64, extra: &ExtraDisturbance) -> [f64; 4] {
        let s = HydroMechState {
            dp_pa: x[0],
            omega_m_rad_s: x[1],
            theta_m_rad: x[2],
        };
        let r = model::hydro_mech_rate(&self.params, extra, alpha_p, alpha_m, x[3], &s);
        let pump_torque = self.params.pump_displacement_m3_per_rad * alpha_p * x[0];
        [
            r.dp_pa,
            r.omega_m_rad_s,
            r.theta_m_rad,
            engine_rate(self.engine.as_ref(), x[3], pump_torque),
        ]
    }

    fn outputs(&self, x: &[f64; 4]) -> Outputs {
        let (p_a_pa, p_b_pa) = line_pressures(x[0], self.params.charge_pressure_pa);
        Outputs {
            p_a_pa,
            p_b_pa,
            omega_m_rad_s: x[1],
            theta_m_rad: x[2],
            pump_speed_rad_s: x[3],
        }
    }

    fn dp_and_omega_rate(&self, rate: &[f64; 4]) -> (f64, f64) {
        (rate[0], rate[1])
    }

    fn project(&self, x: &mut [f64; 4], extra: &ExtraDisturbance) {
        if extra.shaft_locked {
            x[1] = 0.0;
        }
    }

    fn check(&self, x: &[f64; 4]) -> Option<String> {
        (x[0].abs() > self.relief_pa).then(|| {
            format!(
                "|Δp| beyond the relief setting of {:.0} bar: the control-oriented model has no relief valve, so it no longer describes the machine (plant.model = \"two-line\" has one)",
                self.relief_pa * 1e-5
            )
        })
    }
}

/// The two-line model as the truth.
#[derive(Clone, Debug)]
pub struct TwoLine {
    /// Truth parameters.
    pub params: TwoLineParams,
    /// The governed engine, or `None` for a constant pump speed.
    pub engine: Option<EngineParams>,
}

impl TwoLine {
    fn state(x: &[f64; 5]) -> TwoLineState {
        TwoLineState {
            p_a_pa: x[0],
            p_b_pa: x[1],
            omega_m_rad_s: x[2],
            theta_m_rad: x[3],
        }
    }
}

impl Truth<5> for TwoLine {
    #[inline]
    fn rate(&self, x: &[f64; 5], alpha_p: f64, alpha_m: f64, extra: &ExtraDisturbance) -> [f64; 5] {
        let s = Self::state(x);
        let (pa_dot, pb_dot, omega_dot) = self
            .params
            .hydro_mech_rate(&s, alpha_p, alpha_m, x[4], extra);
        let pump_torque = self.params.pump_torque(&s, alpha_p);
        [
            pa_dot,
            pb_dot,
            omega_dot,
            x[2],
            engine_rate(self.engine.as_ref(), x[4], pump_torque),
        ]
    }

    fn outputs(&self, x: &[f64; 5]) -> Outputs {
        Outputs {
            p_a_pa: x[0],
            p_b_pa: x[1],
            omega_m_rad_s: x[2],
            theta_m_rad: x[3],
            pump_speed_rad_s: x[4],
        }
    }

    fn dp_and_omega_rate(&self, rate: &[f64; 5]) -> (f64, f64) {
        (rate[0] - rate[1], rate[2])
    }

    fn project(&self, x: &mut [f64; 5], extra: &ExtraDisturbance) {
        x[0] = x[0].max(self.params.vapour_pa);
        x[1] = x[1].max(self.params.vapour_pa);
        if extra.shaft_locked {
            x[2] = 0.0;
        }
    }

    fn check(&self, x: &[f64; 5]) -> Option<String> {
        let limit = 2.0 * (self.params.relief_pa + self.params.base.charge_pressure_pa);
        (x[0] > limit || x[1] > limit).then(|| {
            format!(
                "a line pressure beyond {:.0} bar, twice what the relief valves allow: the integration has failed",
                limit * 1e-5
            )
        })
    }
}

/// The truth over one sample: the actuator paths under the held commands and
/// the disturbance events; an [`OdeSystem`] for the integrators.
pub struct SampleSystem<'a, T> {
    /// The model.
    pub truth: &'a T,
    /// The scenario's events.
    pub events: &'a [Disturbance],
    /// The sample instant, s.
    pub t0: f64,
    /// α̃_P(τ).
    pub pump: ActuatorPath,
    /// α̃_M(τ).
    pub motor: ActuatorPath,
    /// The last (τ, α̃_P, α̃_M): RK4 asks twice for the midpoint.
    cache: core::cell::Cell<(f64, f64, f64)>,
    /// Known decays (τ, e^{−τ/T_P}, e^{−τ/T_M}) for the integrator's stage times.
    decays: [(f64, f64, f64); 2],
    /// A load torque at the motor shaft beyond the events', N·m (a caller's
    /// input, [`crate::stepper::PlantStepper::set_load_torque_nm`]; 0 in a run).
    pub load_torque_nm: f64,
}

/// The decays e^{−τ/T} of both actuators at the midpoint and the end of a
/// one-substep RK4 sample, computed once per run: the actuator paths then
/// cost no `exp` in the loop.
pub fn stage_decays(
    sample_s: f64,
    pump_time_constant_s: f64,
    motor_time_constant_s: f64,
) -> [(f64, f64, f64); 2] {
    let d = |tau: f64| {
        (
            tau,
            hst_core::actuator::decay(tau, pump_time_constant_s),
            hst_core::actuator::decay(tau, motor_time_constant_s),
        )
    };
    [d(0.5 * sample_s), d(sample_s)]
}

impl<'a, T> SampleSystem<'a, T> {
    /// The truth over the sample from `t0` under the actuator paths.
    pub fn new(
        truth: &'a T,
        events: &'a [Disturbance],
        t0: f64,
        pump: ActuatorPath,
        motor: ActuatorPath,
        decays: [(f64, f64, f64); 2],
    ) -> Self {
        Self {
            truth,
            events,
            t0,
            pump,
            motor,
            cache: core::cell::Cell::new((f64::NAN, 0.0, 0.0)),
            decays,
            load_torque_nm: 0.0,
        }
    }

    /// (α̃_P, α̃_M) at τ after the sample instant.
    #[inline]
    pub fn angles(&self, tau: f64) -> (f64, f64) {
        let (t, a, b) = self.cache.get();
        if t == tau {
            return (a, b);
        }
        // a stage time known to within rounding (τ = (t0 + h/2) − t0 is not
        // exactly h/2): its precomputed decays, exact to 1e-15
        let known = self.decays.iter().find(|d| (tau - d.0).abs() <= 1e-9 * d.0);
        let (a, b) = match known {
            Some(&(_, dp, dm)) => (
                self.pump.at_decayed(tau, dp),
                self.motor.at_decayed(tau, dm),
            ),
            None => (self.pump.at(tau), self.motor.at(tau)),
        };
        self.cache.set((tau, a, b));
        (a, b)
    }
}

impl<const N: usize, T: Truth<N>> OdeSystem<N> for SampleSystem<'_, T> {
    #[inline]
    fn rate(&self, t: f64, x: &[f64; N]) -> [f64; N] {
        let (alpha_p, alpha_m) = self.angles(t - self.t0);
        let extra = with_load(extra_disturbance(self.events, t), self.load_torque_nm);
        self.truth.rate(x, alpha_p, alpha_m, &extra)
    }
}
