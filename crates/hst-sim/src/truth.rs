//! The simulated truth: the plant models the runner integrates between
//! samples, behind one small trait.
//!
//! * [`ControlOriented`]: the controller's model (eq. 11–16), state
//!   [Δp, ω_M, θ_M, ω_P].
//! * [`TwoLine`]: [`hst_core::two_line`], state [p_A, p_B, ω_M, θ_M, ω_P].
//!
//! Both carry the pump speed ω_P as their last state: constant, or driven by
//! the governed engine ([`hst_core::engine`]) under the pump's torque (and
//! the working hydraulics', [`Disturbance::Hydraulics`]).
//!
//! The scenario's events act on the truth only, through
//! [`extra_disturbance`], evaluated at every evaluation of the right-hand
//! side from the time and the vehicle's position ([`Truth::travel`]: θ_M
//! r_w/(i_g i_a) with the truth's own wheel radius and ratios, for a
//! [`Disturbance::Pile`]).

use hst_core::actuator::ActuatorPath;
use hst_core::engine::EngineParams;
use hst_core::integrate::OdeSystem;
use hst_core::model::{self, line_pressures, ExtraDisturbance, HydroMechState};
use hst_core::params::DriveParams;
use hst_core::two_line::{TwoLineParams, TwoLineState};
use hst_scenario::vehicle::VehicleParams;
use hst_scenario::Disturbance;

/// Where the vehicle is and how it moves, for the events that act by
/// position, speed or weight ([`Disturbance::Pile`], [`Disturbance::Grade`]):
/// its travel, its speed and the lever between the wheels and the motor
/// shaft, from the truth's own mass, wheel radius and ratios.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Travel {
    /// x = θ_M r_w/(i_g i_a): the travel from the position at t = 0, m
    /// (forward = positive θ_M).
    pub position_m: f64,
    /// v = ω_M r_w/(i_g i_a), m/s.
    pub speed_m_s: f64,
    /// r_w/(i_g i_a), m/rad: travel per radian of the motor shaft, and the
    /// lever of a force at the wheels at the motor shaft (τ = F r_w/(i_g i_a)).
    pub m_per_rad: f64,
    /// The vehicle's mass m, kg.
    pub mass_kg: f64,
}

/// The truth's vehicle as [`Travel`] sees it: the lever r_w/(i_g i_a) and
/// the mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheels {
    /// r_w/(i_g i_a), m/rad.
    pub m_per_rad: f64,
    /// m, kg.
    pub mass_kg: f64,
}

impl Wheels {
    /// The lever r_w/(i_g i_a) and the mass of `vehicle`
    /// ([`VehicleParams::travel_m_per_rad`], `vehicle_mass_kg`).
    pub fn of(vehicle: &VehicleParams) -> Self {
        Self {
            m_per_rad: vehicle.travel_m_per_rad(),
            mass_kg: vehicle.vehicle_mass_kg,
        }
    }

    /// The vehicle at the motor shaft angle `theta_m_rad` and speed
    /// `omega_m_rad_s`.
    #[inline]
    pub fn travel(&self, theta_m_rad: f64, omega_m_rad_s: f64) -> Travel {
        Travel {
            position_m: theta_m_rad * self.m_per_rad,
            speed_m_s: omega_m_rad_s * self.m_per_rad,
            m_per_rad: self.m_per_rad,
            mass_kg: self.mass_kg,
        }
    }
}

/// F(d) of a pile ([`Disturbance::Pile`]) at the penetration
/// `penetration_m` = x − `at_m`, N: 0 for d ≤ 0, k d for d > 0, at most
/// `max_force_n` when given. Continuous everywhere (a kink at d = 0 and
/// where k d reaches F_max): what the integrators see is no step.
#[inline]
pub fn pile_force_n(stiffness_n_per_m: f64, max_force_n: Option<f64>, penetration_m: f64) -> f64 {
    if penetration_m <= 0.0 {
        return 0.0;
    }
    let f = stiffness_n_per_m * penetration_m;
    max_force_n.map_or(f, |limit| f.min(limit))
}

/// σ(v) = clamp(v/v_c, 0, 1): the share of a pile's resistance at the
/// speed `speed_m_s` into it ([`Disturbance::Pile`]).
#[inline]
pub fn pile_engagement(speed_m_s: f64, creep_speed_m_s: f64) -> f64 {
    (speed_m_s / creep_speed_m_s).clamp(0.0, 1.0)
}

/// g, m/s² (standard gravity).
pub const GRAVITY_M_S2: f64 = 9.806_65;

/// The force along the road of a grade of `grade_percent` on a vehicle of
/// `mass_kg`, N: m g sin(atan(G/100)) ([`Disturbance::Grade`]).
#[inline]
pub fn grade_force_n(mass_kg: f64, grade_percent: f64) -> f64 {
    let g = grade_percent / 100.0;
    mass_kg * GRAVITY_M_S2 * g / (1.0 + g * g).sqrt()
}

/// The disturbance events at time `t_s` with the vehicle at `travel`,
/// summed: the one place each event's rule is evaluated (the runner, the
/// [`crate::stepper`], replay). A pile's force is a load torque at the
/// motor shaft, τ = F(x − at_m) σ(v) r_w/(i_g i_a) ([`pile_force_n`],
/// [`pile_engagement`]), a grade's τ = m g sin(atan(G/100)) r_w/(i_g i_a)
/// ([`grade_force_n`]); the working hydraulics' torque is a load on the
/// engine.
pub fn extra_disturbance(events: &[Disturbance], t_s: f64, travel: Travel) -> ExtraDisturbance {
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
            Disturbance::Pile {
                at_m,
                stiffness_n_per_m,
                max_force_n,
                creep_speed_m_s,
            } => {
                let force = pile_force_n(stiffness_n_per_m, max_force_n, travel.position_m - at_m)
                    * pile_engagement(travel.speed_m_s, creep_speed_m_s);
                e.load_torque_nm += force * travel.m_per_rad;
            }
            Disturbance::Grade {
                at_s,
                grade_percent,
            } if t_s >= at_s => {
                e.load_torque_nm += grade_force_n(travel.mass_kg, grade_percent) * travel.m_per_rad;
            }
            Disturbance::Hydraulics {
                at_s,
                until_s,
                torque_nm,
            } if t_s >= at_s && until_s.is_none_or(|end| t_s < end) => {
                e.engine_load_torque_nm += torque_nm;
            }
            _ => {}
        }
    }
    e
}

/// The torque the engine delivers in state `x`: the pump's τ_P and the
/// working hydraulics' τ_H (`extra.engine_load_torque_nm`), N·m. Times ω_P
/// it is the trace's `engine_power_kw`.
pub fn engine_torque_nm<const N: usize, T: Truth<N>>(
    truth: &T,
    x: &[f64; N],
    alpha_p: f64,
    extra: &ExtraDisturbance,
) -> f64 {
    truth.pump_torque_nm(x, alpha_p) + extra.engine_load_torque_nm
}

/// `extra` with a caller's load torque added (none added for 0: a run's
/// sums stay as they are, bit for bit).
pub fn with_load(mut extra: ExtraDisturbance, load_torque_nm: f64) -> ExtraDisturbance {
    if load_torque_nm != 0.0 {
        extra.load_torque_nm += load_torque_nm;
    }
    extra
}

/// The lumped disturbances q_U (eq. 12) and τ_U (eq. 15) of the truth as the
/// nominal model sees them, m³/s and N·m: what the observer estimates. From
/// the true outputs, the tilt angles and the truth's (Δṗ, ω̇_M).
pub fn true_disturbances(
    nominal: &DriveParams,
    y: &Outputs,
    (alpha_p, alpha_m): (f64, f64),
    (dp_dot, omega_dot): (f64, f64),
) -> (f64, f64) {
    let dp = y.dp_pa();
    let q_u = 2.0
        * (nominal.pump_displacement_m3_per_rad * alpha_p * y.pump_speed_rad_s
            - nominal.motor_displacement_m3_per_rad * alpha_m * y.omega_m_rad_s)
        - nominal.capacitance_m3_per_pa * dp_dot;
    let tau_u = nominal.motor_displacement_m3_per_rad * alpha_m * dp
        - nominal.damping_nm_s_per_rad * y.omega_m_rad_s
        - nominal.inertia_kg_m2 * omega_dot;
    (q_u, tau_u)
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
    /// τ_P: the torque the pump takes from the engine in state `x` at the
    /// pump angle `alpha_p` (ideal pump, eq. 15 of the pump side), N·m.
    fn pump_torque_nm(&self, x: &[f64; N], alpha_p: f64) -> f64;
    /// Where the vehicle is in state `x` (from θ_M and ω_M), for the events
    /// that act by position, speed or weight.
    fn travel(&self, x: &[f64; N]) -> Travel;
}

/// A stalled engine does not turn backwards: ω_P held at 0 or above.
fn stopped_engine(engine: Option<&EngineParams>, omega_p: &mut f64) {
    if engine.is_some() && *omega_p < 0.0 {
        *omega_p = 0.0;
    }
}

/// ω̇_P of the engine under the pump's torque and the other loads on it
/// (`extra.engine_load_torque_nm`: the working hydraulics), or 0 for a
/// constant pump speed.
fn engine_rate(
    engine: Option<&EngineParams>,
    omega_p: f64,
    pump_torque_nm: f64,
    extra: &ExtraDisturbance,
) -> f64 {
    engine.map_or(0.0, |e| {
        e.speed_rate(omega_p, pump_torque_nm + extra.engine_load_torque_nm)
    })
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
    /// The truth's lever and mass ([`Travel`]).
    pub wheels: Wheels,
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
        let pump_torque = self.pump_torque_nm(x, alpha_p);
        [
            r.dp_pa,
            r.omega_m_rad_s,
            r.theta_m_rad,
            engine_rate(self.engine.as_ref(), x[3], pump_torque, extra),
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
        stopped_engine(self.engine.as_ref(), &mut x[3]);
    }

    fn check(&self, x: &[f64; 4]) -> Option<String> {
        (x[0].abs() > self.relief_pa).then(|| {
            format!(
                "|Δp| beyond the relief setting of {:.0} bar: the control-oriented model has no relief valve, so it no longer describes the machine (plant.model = \"two-line\" has one)",
                self.relief_pa * 1e-5
            )
        })
    }

    #[inline]
    fn pump_torque_nm(&self, x: &[f64; 4], alpha_p: f64) -> f64 {
        self.params.pump_displacement_m3_per_rad * alpha_p * x[0]
    }

    fn travel(&self, x: &[f64; 4]) -> Travel {
        self.wheels.travel(x[2], x[1])
    }
}

/// The two-line model as the truth.
#[derive(Clone, Debug)]
pub struct TwoLine {
    /// Truth parameters.
    pub params: TwoLineParams,
    /// The governed engine, or `None` for a constant pump speed.
    pub engine: Option<EngineParams>,
    /// The truth's lever and mass ([`Travel`]).
    pub wheels: Wheels,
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
        let pump_torque = self.pump_torque_nm(x, alpha_p);
        [
            pa_dot,
            pb_dot,
            omega_dot,
            x[2],
            engine_rate(self.engine.as_ref(), x[4], pump_torque, extra),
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
        stopped_engine(self.engine.as_ref(), &mut x[4]);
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

    #[inline]
    fn pump_torque_nm(&self, x: &[f64; 5], alpha_p: f64) -> f64 {
        self.params.pump_torque(&Self::state(x), alpha_p)
    }

    fn travel(&self, x: &[f64; 5]) -> Travel {
        self.wheels.travel(x[3], x[2])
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
    /// input, [`crate::plant::PlantStepper::set_load_torque_nm`]; 0 in a run).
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
        let extra = with_load(
            extra_disturbance(self.events, t, self.truth.travel(x)),
            self.load_torque_nm,
        );
        self.truth.rate(x, alpha_p, alpha_m, &extra)
    }
}
