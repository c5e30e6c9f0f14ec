//! The drive controller as one deployable component: [`DriveController::step`]
//! takes what an ECU measures (line pressures, encoder count, tilt angles,
//! pump speed) and the desired speed, and returns the valve commands. The
//! simulation calls exactly this; there is no second implementation.
//!
//! Every law shares the same front end: the encoder speed estimator and the
//! pump-speed estimator (ω̂_P, ω̇̂_P; [`crate::estimator`]), the disturbance
//! observer (eq. 37–42, [`crate::observer`]) and the pressure reference Δp_d
//! (eq. 43–45) from a low-passed τ̂_U. The law is the paper's sliding-mode family
//! ([`crate::smc`]: with or without disturbance compensation, sgn, boundary
//! layer, no switching, super-twisting) or the industrial scheduled PI
//! ([`crate::pi`]).
//!
//! This module holds the controller itself and its states. What it is made
//! from and what it exchanges are plain data in the modules below it, re-
//! exported here under the paths the crates above import: the
//! configuration ([`ControllerConfig`], [`Law`], [`Estimator`],
//! [`TorqueFilter`]; [`crate::config`]), its rules and errors
//! ([`ConfigError`], [`ConfigField`], [`Requirement`];
//! [`crate::config_check`]) and a step's input and output ([`Measurements`],
//! [`StepOutput`], [`Status`]; [`crate::io`]).

use crate::estimator::{PumpSpeedEstimator, SpeedEstimator};
use crate::kalman::{DriveKalman, KalmanInput};
use crate::math::sgn;
use crate::model;
use crate::observer::{DisturbanceEstimate, DisturbanceObserver, ObserverInput};
use crate::params::DriveParams;
use crate::pi::{pi_scheduled_law, PiInput};
use crate::smc::{sliding_mode_law, LawInput, MismatchBound, Switching};
use crate::supervisor::{sensor, Supervisor};
use crate::trajectory::{
    pressure_reference_of_torque, PressureReference, SpeedReference, TorqueReference,
};

pub use crate::config::{ControllerConfig, Estimator, Law, TorqueFilter};
pub use crate::config_check::{ConfigError, ConfigField, Requirement};
pub use crate::io::{Measurements, Status, StepOutput};

/// Samples of tilt-angle history the safe state starts its ramps from
/// (64 ms at 1 kHz: longer than the default `frozen_time_s` plus detection).
pub const COMMAND_HISTORY: usize = 64;

/// The state of the front end ([`Estimator`]). The Kalman variant is the
/// larger by far; it is not boxed: the controller allocates nothing, and
/// its size is fixed either way (`HST_CONTROLLER_SIZE` of the C API).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum FrontEnd {
    /// The paper's.
    Paper(PaperFrontEnd),
    /// The Kalman filter.
    Kalman(DriveKalman),
}

/// The paper's front end: the speed estimator, the disturbance observer
/// and the model acceleration ω̇_M the speed estimator is fed with.
#[derive(Clone, Debug)]
struct PaperFrontEnd {
    speed: SpeedEstimator,
    observer: DisturbanceObserver,
    accel_prev: f64,
}

/// What the front end gives the law and the pressure reference at a sample.
struct FrontEndEstimate {
    dp_pa: f64,
    omega_rad_s: f64,
    disturbance: DisturbanceEstimate,
}

impl FrontEnd {
    fn new(cfg: &ControllerConfig) -> Self {
        match cfg.estimator {
            Estimator::Paper => Self::Paper(PaperFrontEnd {
                speed: SpeedEstimator::with_method(
                    cfg.speed_method,
                    cfg.encoder_counts_per_rev,
                    cfg.sample_time_s,
                    cfg.speed_estimator_bandwidth_rad_s,
                ),
                observer: DisturbanceObserver::new(
                    &cfg.nominal,
                    cfg.observer_s_b1_per_s,
                    cfg.observer_s_b2_per_s,
                    cfg.sample_time_s,
                ),
                accel_prev: 0.0,
            }),
            Estimator::Kalman(k) => Self::Kalman(DriveKalman::new(
                &k,
                cfg.encoder_counts_per_rev,
                cfg.sample_time_s,
                cfg.supervision.leakage_max_m3_s,
                cfg.supervision.disturbance_torque_max_nm,
            )),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Paper(f) => f.reset(),
            Self::Kalman(k) => k.reset(),
        }
    }

    /// One sample of the front end on the measurements `m`, with ω̂_P.
    fn update(&mut self, p: &DriveParams, m: &Measurements, wp: f64) -> FrontEndEstimate {
        match self {
            Self::Paper(f) => f.update(p, m, wp),
            Self::Kalman(k) => {
                k.update(
                    p,
                    &KalmanInput {
                        dp_pa: m.p_a_pa - m.p_b_pa,
                        encoder_count: m.encoder_count,
                        alpha_p: m.alpha_p,
                        alpha_m: m.alpha_m,
                        pump_speed_rad_s: wp,
                    },
                );
                let x = k.state();
                FrontEndEstimate {
                    dp_pa: x[crate::kalman::DP],
                    omega_rad_s: x[crate::kalman::OMEGA],
                    disturbance: DisturbanceEstimate {
                        q_u_m3_s: k.leakage_m3_s(p),
                        tau_u_nm: k.torque_nm(),
                    },
                }
            }
        }
    }

    /// The rates (q̇_U in m³/s², τ̇_U in N·m/s) of the disturbances `d` the
    /// law uses at Δp, ω_M, along the model: (0, 0) for the paper's front
    /// end (neglected, as in the paper); for the Kalman filter the nominal
    /// parts' rates q_U,nom'(Δp) Δṗ and τ_U,nom'(ω_M) ω̇_M, plus the
    /// filter's δτ̇ when the law compensates the deviations (`compensate`).
    fn disturbance_rates(
        &self,
        p: &DriveParams,
        m: &Measurements,
        wp: f64,
        (dp, omega): (f64, f64),
        d: &DisturbanceEstimate,
        compensate: bool,
    ) -> (f64, f64) {
        let Self::Kalman(k) = self else {
            return (0.0, 0.0);
        };
        let dp_dot = model::dp_rate(p, m.alpha_p, m.alpha_m, wp, omega, d.q_u_m3_s);
        let omega_dot = model::omega_rate(p, m.alpha_m, dp, omega, d.tau_u_nm);
        let (_, friction_slope) = k.nominal_torque_and_slope();
        let deviation = if compensate {
            k.state()[crate::kalman::TORQUE_RATE]
        } else {
            0.0
        };
        (
            k.leakage_slope_m3_s_pa(p) * dp_dot,
            friction_slope * omega_dot + deviation,
        )
    }

    /// The nominal model's disturbances at Δp, ω_M (eq. 12, 15): what the
    /// law uses without compensation (the Kalman filter's friction at ω̂_M
    /// is already at hand).
    fn nominal_disturbance(
        &self,
        p: &DriveParams,
        dp_pa: f64,
        omega_rad_s: f64,
    ) -> DisturbanceEstimate {
        match self {
            Self::Paper(_) => nominal_disturbance(p, dp_pa, omega_rad_s),
            Self::Kalman(k) => DisturbanceEstimate {
                q_u_m3_s: model::leakage_flow(p, dp_pa),
                tau_u_nm: k.nominal_torque_and_slope().0,
            },
        }
    }

    /// Whether the speed estimate has had a measurement to go on: one
    /// encoder difference (the paper's front end), one update after the
    /// start (the Kalman filter).
    fn speed_valid(&self) -> bool {
        match self {
            Self::Paper(f) => f.speed.has_difference(),
            Self::Kalman(k) => k.has_updated(),
        }
    }

    /// Whether every state the next sample uses is finite.
    fn is_finite(&self) -> bool {
        match self {
            Self::Paper(f) => f.accel_prev.is_finite(),
            Self::Kalman(k) => k.is_finite(),
        }
    }
}

impl PaperFrontEnd {
    fn reset(&mut self) {
        self.speed.reset();
        self.observer.reset();
        self.accel_prev = 0.0;
    }

    /// One sample on the measurements `m`, with ω̂_P: ω̂_M from the encoder
    /// fed with the last model acceleration, then the observer (eq. 37–42).
    fn update(&mut self, p: &DriveParams, m: &Measurements, wp: f64) -> FrontEndEstimate {
        let dp = m.p_a_pa - m.p_b_pa;
        let omega = self.speed.update(m.encoder_count, self.accel_prev);
        let y = ObserverInput {
            dp_pa: dp,
            omega_m_rad_s: omega,
            alpha_p: m.alpha_p,
            alpha_m: m.alpha_m,
            pump_speed_rad_s: wp,
        };
        // the observer starts at the nominal model's disturbances
        let est = self
            .observer
            .update(p, &y, || nominal_disturbance(p, dp, omega));
        self.accel_prev = model::omega_rate(p, m.alpha_m, dp, omega, est.tau_u_nm);
        FrontEndEstimate {
            dp_pa: dp,
            omega_rad_s: omega,
            disturbance: est,
        }
    }
}

/// The nominal model's disturbances at Δp, ω_M (eq. 12, 15): the paper's
/// observer's start, and what the law uses without compensation.
fn nominal_disturbance(p: &DriveParams, dp_pa: f64, omega_rad_s: f64) -> DisturbanceEstimate {
    DisturbanceEstimate {
        q_u_m3_s: model::leakage_flow(p, dp_pa),
        tau_u_nm: model::disturbance_torque(p, omega_rad_s),
    }
}

/// The deployable controller: the front end (speed estimator and
/// disturbance observer, or the Kalman filter), the pressure reference and
/// the control law with its states.
#[derive(Clone, Debug)]
pub struct DriveController {
    cfg: ControllerConfig,
    /// The switching gains' worst case over the time-constant box (SMC;
    /// the PI has none: a box of one point).
    bound: MismatchBound,
    front_end: FrontEnd,
    pump_speed: PumpSpeedEstimator,
    /// ∫e_P dt (SMC), Pa·s.
    integral_p: f64,
    /// ∫e_M dt (SMC) or ∫e_ω dt (PI), rad.
    integral_m: f64,
    /// Super-twisting states w_P, w_M.
    twisting: [f64; 2],
    /// Low-passed Δp of the PI's pressure feedback, Pa.
    dp_lowpass: f64,
    supervisor: Supervisor,
    /// Latched fault mask, the commands it froze, and the time since.
    fault: u8,
    safe_commands: (f64, f64),
    fault_time_s: f64,
    /// The commands of the last sample.
    last_commands: (f64, f64),
    /// The measured tilt angles of the last [`COMMAND_HISTORY`] plausible
    /// samples (ring buffer; `history_next` is the oldest).
    history: [(f64, f64); COMMAND_HISTORY],
    history_next: usize,
    history_filled: bool,
    /// The reference's torque filter: τ_f in N·m, τ̇_f in N·m/s (the
    /// first-order filter keeps τ̇_f at 0).
    tau_ref: [f64; 2],
    /// e^{−T_s/T_f}: the critically damped filter's decay over a sample.
    tau_ref_decay: f64,
    started: bool,
}

impl DriveController {
    /// A controller from a checked configuration.
    pub fn new(cfg: ControllerConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let bound = match &cfg.law {
            Law::SlidingMode(smc) => smc.mismatch_bound(),
            Law::PiScheduled(_) => MismatchBound::new(1.0, 1.0),
        };
        Ok(Self {
            bound,
            front_end: FrontEnd::new(&cfg),
            pump_speed: PumpSpeedEstimator::new(
                cfg.sample_time_s,
                cfg.pump_speed_estimator_bandwidth_rad_s,
            ),
            cfg,
            integral_p: 0.0,
            integral_m: 0.0,
            twisting: [0.0; 2],
            dp_lowpass: 0.0,
            supervisor: Supervisor::new(cfg.supervision, cfg.sample_time_s),
            fault: 0,
            safe_commands: (0.0, 0.0),
            fault_time_s: 0.0,
            last_commands: (0.0, cfg.nominal.motor_min_displacement),
            history: [(0.0, cfg.nominal.motor_min_displacement); COMMAND_HISTORY],
            history_next: 0,
            history_filled: false,
            tau_ref: [0.0; 2],
            tau_ref_decay: if cfg.reference_torque_filter_s > 0.0 {
                libm::exp(-cfg.sample_time_s / cfg.reference_torque_filter_s)
            } else {
                0.0
            },
            started: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The integral states: (∫e_P dt in Pa·s, ∫e_M dt in rad) of s_P and s_M,
    /// or (0, ∫e_ω dt) for the PI.
    pub fn integrals(&self) -> (f64, f64) {
        (self.integral_p, self.integral_m)
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.front_end.reset();
        self.pump_speed.reset();
        self.integral_p = 0.0;
        self.integral_m = 0.0;
        self.twisting = [0.0; 2];
        self.dp_lowpass = 0.0;
        self.supervisor.reset();
        self.fault = 0;
        self.safe_commands = (0.0, 0.0);
        self.fault_time_s = 0.0;
        self.last_commands = (0.0, self.cfg.nominal.motor_min_displacement);
        self.history = [(0.0, self.cfg.nominal.motor_min_displacement); COMMAND_HISTORY];
        self.history_next = 0;
        self.history_filled = false;
        self.tau_ref = [0.0; 2];
        self.started = false;
    }

    /// One controller sample: measurements and the desired speed in, valve
    /// commands out. Call once per sample time.
    ///
    /// Total: the commands are finite and within their stops whatever the
    /// inputs. A measurement the supervision rejects latches a fault
    /// ([`crate::supervisor`]); so does any intermediate that comes out
    /// non-finite (the law's commands, sliding variables and states, the
    /// estimates, the pressure reference, e.g. from a non-finite reference):
    /// that latches [`sensor::MODEL`]. In either case the step returns the
    /// safe ramp.
    pub fn step(&mut self, m: &Measurements, r: &SpeedReference) -> StepOutput {
        self.step_capped(m, r, f64::INFINITY)
    }

    /// [`DriveController::step`] with |Δp_d| held to at most `dp_cap_pa`
    /// at this sample as well as to `dp_ref_max_pa` (eq. 43 limited): the
    /// driving functions' cap (inching, anti-stall, [`crate::driving`]). A
    /// cap that is not a number, or negative, is taken as 0 (no pressure
    /// asked for): the step stays total.
    pub fn step_capped(
        &mut self,
        m: &Measurements,
        r: &SpeedReference,
        dp_cap_pa: f64,
    ) -> StepOutput {
        // NaN fails `>`, so it is 0 as well
        let cap = if dp_cap_pa > 0.0 { dp_cap_pa } else { 0.0 };
        let limit = if cap < self.cfg.dp_ref_max_pa {
            cap
        } else {
            self.cfg.dp_ref_max_pa
        };
        if self.fault != 0 {
            let rejected = self.supervisor.check(m, self.last_commands);
            self.fault |= rejected;
            return self.safe_state(rejected);
        }
        let rejected = self.supervisor.check(m, self.last_commands);
        if rejected != 0 {
            return self.enter_safe_state(rejected);
        }
        let out = self.control(m, r, limit);
        // the observer's estimates must stay plausible (supervisor docs), and
        // nothing the step computed or keeps may be non-finite
        let rejected = self
            .supervisor
            .check_estimates(out.disturbance.q_u_m3_s, out.disturbance.tau_u_nm)
            | if self.is_finite(&out) {
                0
            } else {
                sensor::MODEL
            };
        if rejected != 0 {
            return self.enter_safe_state(rejected);
        }
        self.last_commands = (out.u_p, out.u_m);
        if !self.history_filled {
            // before 64 samples have passed, the oldest angles are the first ones
            self.history = [(m.alpha_p, m.alpha_m); COMMAND_HISTORY];
            self.history_filled = true;
        }
        // the index is kept reduced, so no bounds check can fail
        self.history[self.history_next % COMMAND_HISTORY] = (m.alpha_p, m.alpha_m);
        self.history_next = (self.history_next + 1) % COMMAND_HISTORY;
        out
    }

    /// Whether the output of a step and every state the next one uses are
    /// finite (NaN and ±∞ are not).
    fn is_finite(&self, out: &StepOutput) -> bool {
        [
            out.u_p,
            out.u_m,
            out.dp_ref.dp_pa,
            out.dp_ref.dp_dot,
            out.dp_ref.dp_ddot,
            out.omega_hat_rad_s,
            out.s_p,
            out.s_m,
            self.integral_p,
            self.integral_m,
            self.twisting[0],
            self.twisting[1],
            self.dp_lowpass,
            self.tau_ref[0],
            self.tau_ref[1],
        ]
        .iter()
        .all(|x| x.is_finite())
            && self.front_end.is_finite()
    }

    /// The safe start of the ramps: the tilt angles measured
    /// [`COMMAND_HISTORY`] samples ago (the oldest in the history). A wrong
    /// but plausible measurement may have been used for a while before it
    /// was caught (up to `frozen_time_s`), and in that time the law may have
    /// stroked the pump up; the physical swashplate of before is a start
    /// without a jump of its own (the commands themselves chatter).
    fn safe_commands(&self) -> (f64, f64) {
        let (alpha_p, alpha_m) = self.history[self.history_next % COMMAND_HISTORY];
        // measured angles may lie up to the supervision's tolerance beyond the stops
        let (pump, motor) = (
            self.cfg.nominal.pump_limits(),
            self.cfg.nominal.motor_limits(),
        );
        (
            crate::math::clamp(alpha_p, pump.min, pump.max),
            crate::math::clamp(alpha_m, motor.min, motor.max),
        )
    }

    fn enter_safe_state(&mut self, rejected: u8) -> StepOutput {
        self.safe_commands = self.safe_commands();
        self.fault_time_s = 0.0;
        self.fault = rejected;
        self.safe_state(rejected)
    }

    /// The safe reaction to a fault: ramp u_P to neutral and u_M to full
    /// displacement, from the safe commands, within `ramp_to_neutral_s`.
    fn safe_state(&mut self, rejected: u8) -> StepOutput {
        let ramp = self.cfg.supervision.ramp_to_neutral_s;
        self.fault_time_s += self.cfg.sample_time_s;
        // a smooth ramp (zero slope at both ends) excites the hydraulic-
        // mechanical resonance least
        let x = if ramp > 0.0 {
            crate::math::clamp(self.fault_time_s / ramp, 0.0, 1.0)
        } else {
            1.0
        };
        let left = 1.0 - x * x * (3.0 - 2.0 * x);
        let u_p = self.safe_commands.0 * left;
        // the motor swings out to full displacement along the same ramp: the
        // braking torque then needs the least pressure
        let u_m = 1.0 - (1.0 - self.safe_commands.1) * left;
        self.last_commands = (u_p, u_m);
        StepOutput {
            u_p,
            u_m,
            dp_ref: PressureReference::default(),
            dp_pa: f64::NAN,
            omega_hat_rad_s: f64::NAN,
            s_p: 0.0,
            s_m: 0.0,
            disturbance: DisturbanceEstimate {
                q_u_m3_s: f64::NAN,
                tau_u_nm: f64::NAN,
            },
            status: Status {
                rejected,
                fault: self.fault,
                ..Status::default()
            },
        }
    }

    /// The torque of the pressure reference at this sample from τ̂_U
    /// ([`TorqueFilter`]); advances the filter over the next sample.
    fn reference_torque(&mut self, tau_hat: f64) -> TorqueReference {
        let t_f = self.cfg.reference_torque_filter_s;
        if !self.started || t_f <= 0.0 {
            self.tau_ref = [tau_hat, 0.0];
            return TorqueReference::constant(tau_hat);
        }
        match self.cfg.reference_torque_filter {
            TorqueFilter::FirstOrder => {
                let ts = self.cfg.sample_time_s;
                self.tau_ref[0] += ts / (t_f + ts) * (tau_hat - self.tau_ref[0]);
                TorqueReference::constant(self.tau_ref[0])
            }
            TorqueFilter::CriticallyDamped => {
                let [tau, tau_dot] = self.tau_ref;
                let w = 1.0 / t_f;
                let out = TorqueReference {
                    tau_nm: tau,
                    tau_dot,
                    tau_ddot: w * w * (tau_hat - tau) - 2.0 * w * tau_dot,
                };
                // e(t) = (e₀ + (v₀ + w e₀) t) e^{−wt}, e = τ_f − τ̂_U, v = τ̇_f
                let (e0, h) = (tau - tau_hat, self.cfg.sample_time_s);
                let b = tau_dot + w * e0;
                self.tau_ref = [
                    tau_hat + self.tau_ref_decay * (e0 + b * h),
                    self.tau_ref_decay * (tau_dot - w * b * h),
                ];
                out
            }
        }
    }

    fn control(&mut self, m: &Measurements, r: &SpeedReference, dp_limit_pa: f64) -> StepOutput {
        let p = self.cfg.nominal;
        let ts = self.cfg.sample_time_s;
        // ω̂_P and ω̇̂_P from the engine-speed reading (estimator docs)
        let (wp, wp_dot) = self.pump_speed.update(m.pump_speed_rad_s);

        // Δp, ω_M and the disturbances from the front end
        let FrontEndEstimate {
            dp_pa: dp,
            omega_rad_s: omega,
            disturbance: est,
        } = self.front_end.update(&p, m, wp);
        let compensate = match &self.cfg.law {
            Law::SlidingMode(smc) => smc.disturbance_compensation,
            Law::PiScheduled(_) => true,
        };
        // Without compensation the law sees the nominal model's disturbances.
        let (q_hat, tau_hat) = if compensate {
            (est.q_u_m3_s, est.tau_u_nm)
        } else {
            let n = self.front_end.nominal_disturbance(&p, dp, omega);
            (n.q_u_m3_s, n.tau_u_nm)
        };
        let rates = self.front_end.disturbance_rates(
            &p,
            m,
            wp,
            (dp, omega),
            &DisturbanceEstimate {
                q_u_m3_s: q_hat,
                tau_u_nm: tau_hat,
            },
            compensate,
        );
        // Pressure reference (eq. 43–45) from a smoothed τ̂_U, at u_Md (SMC)
        // or at the scheduled motor displacement (PI).
        let torque = self.reference_torque(tau_hat);
        let first = !self.started;
        self.started = true;
        let u_md = match &self.cfg.law {
            Law::SlidingMode(_) => self.cfg.u_md,
            Law::PiScheduled(pi) => pi.motor_schedule(&p, wp, r.omega_rad_s),
        };
        let reference = |limit: f64| {
            pressure_reference_of_torque(
                p.inertia_kg_m2,
                p.damping_nm_s_per_rad,
                p.motor_displacement_m3_per_rad,
                u_md,
                &torque,
                r,
                limit,
            )
        };
        let dp_ref = reference(dp_limit_pa);
        let dp_ref_limited = reference(f64::INFINITY).dp_pa != dp_ref.dp_pa;

        let (u_p, u_m, s_p, s_m, pump_saturated, motor_saturated) = match self.cfg.law {
            Law::SlidingMode(smc) => {
                let law = sliding_mode_law(
                    &smc,
                    &p,
                    &self.bound,
                    &LawInput {
                        dp_pa: dp,
                        omega_m_rad_s: omega,
                        alpha_p: m.alpha_p,
                        alpha_m: m.alpha_m,
                        pump_speed_rad_s: wp,
                        pump_accel_rad_s2: wp_dot,
                        q_u_hat_m3_s: q_hat,
                        tau_u_hat_nm: tau_hat,
                        q_u_rate_m3_s2: rates.0,
                        tau_u_rate_nm_s: rates.1,
                        speed: *r,
                        pressure: dp_ref,
                        integral_p: self.integral_p,
                        integral_m: self.integral_m,
                        twisting_p: self.twisting[0],
                        twisting_m: self.twisting[1],
                    },
                );
                let pump_sat = law.u_p != law.u_p_raw;
                let motor_sat = law.u_m != law.u_m_raw;
                // Conditional integration: a state stops while its command is
                // at a stop and the state would push it further; u rises with
                // ∫e and w times the sign of g.
                let pushes_m = |x: f64| motor_sat && x * (law.u_m_raw - law.u_m) * law.g_m > 0.0;
                let pushes_p = |x: f64| pump_sat && x * (law.u_p_raw - law.u_p) * law.g_p > 0.0;
                if !pushes_m(law.e_m) {
                    self.integral_m += ts * law.e_m;
                }
                if !pushes_p(law.e_p) {
                    self.integral_p += ts * law.e_p;
                }
                if let Switching::SuperTwisting(st) = smc.switching {
                    if !pushes_m(sgn(law.s_m)) {
                        self.twisting[1] += ts * st.beta_m * sgn(law.s_m);
                    }
                    if !pushes_p(sgn(law.s_p)) {
                        self.twisting[0] += ts * st.beta_p * sgn(law.s_p);
                    }
                }
                (law.u_p, law.u_m, law.s_p, law.s_m, pump_sat, motor_sat)
            }
            Law::PiScheduled(pi) => {
                // the pressure's deviation from what the reference motion needs
                let deviation = dp - dp_ref.dp_pa;
                if first {
                    self.dp_lowpass = deviation;
                } else {
                    self.dp_lowpass +=
                        ts / (pi.damping_filter_s + ts) * (deviation - self.dp_lowpass);
                }
                let out = pi_scheduled_law(
                    &pi,
                    &p,
                    &PiInput {
                        omega_m_rad_s: omega,
                        omega_ref_rad_s: r.omega_rad_s,
                        omega_ref_dot: r.omega_dot,
                        pump_speed_rad_s: wp,
                        integral: self.integral_m,
                        dp_highpass_pa: deviation - self.dp_lowpass,
                    },
                );
                let pump_sat = out.u_p != out.u_p_raw;
                if !(pump_sat && out.e * (out.u_p_raw - out.u_p) > 0.0) {
                    self.integral_m += ts * out.e;
                }
                (out.u_p, out.u_m, 0.0, 0.0, pump_sat, false)
            }
        };

        StepOutput {
            u_p,
            u_m,
            dp_ref,
            dp_pa: dp,
            omega_hat_rad_s: omega,
            s_p,
            s_m,
            disturbance: est,
            status: Status {
                pump_saturated,
                motor_saturated,
                dp_ref_limited,
                speed_valid: self.front_end.speed_valid(),
                rejected: 0,
                fault: 0,
            },
        }
    }
}
