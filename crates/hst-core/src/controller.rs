//! The observer-based sliding-mode controller (paper eq. 17–36) as one
//! deployable component: [`DriveController::step`] takes what an ECU
//! measures and returns the valve commands. The simulation calls exactly
//! this; there is no second implementation.
//!
//! # The law (paper-notes §1–2)
//!
//! With the disturbance estimates in place of the disturbances, the model
//! derivatives are Δṗ = (2/C_H)(Ṽ_P α̃_P ω_P − Ṽ_M α̃_M ω_M) − q̂_U/C_H and
//! J_V ω̇_M = Ṽ_M Δp α̃_M − d_V ω_M − τ̂_U. Differentiating once more and
//! inserting T_ui α̇_i = u_i − α̃_i (eq. 13):
//!
//! ω̈_M = f_M + (g_M/T_uM)(u_M − α̃_M)                          (18)
//!   f_M = (Ṽ_M α̃_M Δṗ − d_V ω̇_M)/J_V,   g_M = Ṽ_M Δp/J_V
//! Δp̈ = f_P1 + f_P2/T_uM + (g_P/T_uP)(u_P − α̃_P)              (17)
//!   f_P1 = (2/C_H)(Ṽ_P α̃_P ω̇_P − Ṽ_M α̃_M ω̇_M)
//!   f_P2 = −(2 Ṽ_M ω_M/C_H)(u_M − α̃_M),   g_P = 2 Ṽ_P ω_P/C_H
//!
//! With e_P = Δp_d − Δp (19), e_M = ω_Md − ω_M (20), the errors' derivatives
//! taken from the model (never by differentiating a noisy measurement) and
//! s_i = ė_i + 2λ_i e_i + λ_i² ∫e_i (21–22):
//!
//! u_M = α̃_M + (T̂_uM/g_M)(k_M sw(s_M) + φ_M),  φ_M = ω̈_Md + 2λė_M + λ²e_M − f_M        (26, 28)
//! u_P = α̃_P + (T̂_uP/g_P)(k_P sw(s_P) + φ_P),  φ_P = Δp̈_d + 2λė_P + λ²e_P − f_P1 − f_P2/T̂_uM  (25, 27)
//!
//! f_P2 contains u_M, so the motor command is computed first. With the true
//! time constants T_ui = T̂_ui/r_i the loops give
//!
//! ṡ_M = −r_M k_M sw(s_M) + (1 − r_M)φ_M                                (30)
//! ṡ_P = −r_P k_P sw(s_P) + (1 − r_P)φ_P + (1 − r_M) f_P2/T̂_uM            (29)
//!
//! so the switching gains are k_M = η_M + κ|φ_M| and
//! k_P = η_P + κ(|φ_P| + |f_P2|/T̂_uM) (eq. 33–34), with κ = max |ρ − 1| over
//! the admitted ratios ρ = T/T̂ ∈ [ρ_min, ρ_max] (eq. 31–32; |1 − r|/r = |ρ − 1|):
//! then ṡ_i s_i ≤ −r_i η_i |s_i|.
//! sw is sgn (eq. 35) or the boundary layer sat(s/Φ).
//!
//! # Where the paper is silent
//!
//! * **g_M → 0** at Δp = 0 (standstill without load, every change between
//!   driving and braking). 1/g_M is replaced by the damped inverse
//!   g_M/(g_M² + g_min²), g_min = Ṽ_M Δp_min/J_V: equal to 1/g_M for
//!   |Δp| ≫ Δp_min, zero at Δp = 0, where the motor has no authority over
//!   ω̈_M and its command is held at its position. Bounded by
//!   1/(2 g_min) everywhere, and continuous (no sign flips on noise).
//!   The same is done for g_P at a stalled engine.
//! * **Saturation and windup.** u_P ∈ [−1, 1], u_M ∈ [ε_M, 1]; the integral
//!   of e_i stops while the command is saturated and the error would drive
//!   it further (conditional integration).
//! * **Speed.** ω_M comes from [`crate::estimator`], fed with the model
//!   acceleration ω̇_M.

use crate::estimator::{SpeedEstimator, SpeedMethod};
use crate::math::{abs, clamp, sat_unit, sgn};
use crate::model;
use crate::observer::{DisturbanceEstimate, DisturbanceObserver, ObserverInput};
use crate::params::DriveParams;
use crate::trajectory::{pressure_reference, PressureReference, SpeedReference};

/// How the switching term acts on the sliding variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Switching {
    /// sgn(s), eq. 35.
    Sign,
    /// sat(s/Φ) with layer widths Φ_P (Pa/s) and Φ_M (rad/s²).
    BoundaryLayer {
        /// Φ_P, Pa/s.
        phi_p: f64,
        /// Φ_M, rad/s².
        phi_m: f64,
    },
}

/// Gains and settings of the controller, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The nominal model the controller is designed on (T̂_ui are its time constants).
    pub nominal: DriveParams,
    /// Controller sample time T_s, s.
    pub sample_time_s: f64,
    /// λ of the pressure loop, 1/s (eq. 21).
    pub lambda_p_per_s: f64,
    /// λ of the speed loop, 1/s (eq. 22).
    pub lambda_m_per_s: f64,
    /// η_P: reaching rate of s_P, Pa/s² (eq. 34, 36).
    pub eta_p: f64,
    /// η_M: reaching rate of s_M, rad/s³ (eq. 34, 36).
    pub eta_m: f64,
    /// ρ_min: smallest admitted ratio T_ui/T̂_ui of true to nominal actuator time constant (eq. 31).
    pub time_constant_ratio_min: f64,
    /// ρ_max: largest admitted ratio T_ui/T̂_ui (eq. 31).
    pub time_constant_ratio_max: f64,
    /// sgn or boundary layer.
    pub switching: Switching,
    /// Δp_min of the damped inverse of g_M, Pa.
    pub motor_gain_dp_min_pa: f64,
    /// s_B1: decay rate of the leakage estimation error, 1/s (eq. 42).
    pub observer_s_b1_per_s: f64,
    /// s_B2: decay rate of the torque estimation error, 1/s (eq. 42).
    pub observer_s_b2_per_s: f64,
    /// Use the observer's estimates in the law (the paper); `false` sets
    /// q̂_U = τ̂_U = 0 in the law and in Δp_d (plain SMC).
    pub disturbance_compensation: bool,
    /// Encoder resolution, counts per motor revolution.
    pub encoder_counts_per_rev: u32,
    /// How the speed is obtained from the encoder.
    pub speed_method: SpeedMethod,
    /// Bandwidth ω_b of the speed estimator, rad/s.
    pub speed_estimator_bandwidth_rad_s: f64,
    /// u_Md: the desired motor input of the pressure reference (eq. 43–45).
    pub u_md: f64,
    /// Largest |Δp_d|, Pa (below the relief setting).
    pub dp_ref_max_pa: f64,
    /// Time constant of the low-pass on τ̂_U where it enters Δp_d (eq. 43), s
    /// (0: none). The paper neglects τ̂̇_U in eq. 44–45; the filter makes that true.
    pub reference_torque_filter_s: f64,
}

/// Why a configuration cannot make a controller. Each names the field.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value must be finite and > 0.
    NotPositive(&'static str),
    /// A value must be finite and ≥ 0.
    Negative(&'static str),
    /// A value lies outside its range.
    OutOfRange(&'static str),
}

/// What the ECU measures at a sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurements {
    /// Pressure of line A, Pa.
    pub p_a_pa: f64,
    /// Pressure of line B, Pa.
    pub p_b_pa: f64,
    /// Motor encoder counter (may wrap).
    pub encoder_count: i32,
    /// Measured normalised pump angle α̃_P.
    pub alpha_p: f64,
    /// Measured normalised motor angle α̃_M.
    pub alpha_m: f64,
    /// Pump (engine) speed ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

/// Status flags of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// u_P was limited to [−1, 1].
    pub pump_saturated: bool,
    /// u_M was limited to [ε_M, 1].
    pub motor_saturated: bool,
    /// |Δp_d| was limited to its maximum.
    pub dp_ref_limited: bool,
    /// The speed estimate has had at least one encoder difference.
    pub speed_valid: bool,
}

/// Everything a step computed: the commands and what led to them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutput {
    /// Pump valve command u_P, to hold until the next sample.
    pub u_p: f64,
    /// Motor valve command u_M, to hold until the next sample.
    pub u_m: f64,
    /// Δp_d and its derivatives, Pa, Pa/s, Pa/s².
    pub dp_ref: PressureReference,
    /// Δp used by the law (from the line pressures), Pa.
    pub dp_pa: f64,
    /// Estimated motor speed ω̂_M, rad/s.
    pub omega_hat_rad_s: f64,
    /// Sliding variable s_P, Pa/s.
    pub s_p: f64,
    /// Sliding variable s_M, rad/s².
    pub s_m: f64,
    /// Disturbance estimates.
    pub disturbance: DisturbanceEstimate,
    /// Status flags.
    pub status: Status,
}

/// The deployable controller: speed estimator, disturbance observer,
/// pressure reference and the two sliding-mode loops.
#[derive(Clone, Debug)]
pub struct DriveController {
    cfg: ControllerConfig,
    kappa: f64,
    estimator: SpeedEstimator,
    observer: DisturbanceObserver,
    integral_p: f64,
    integral_m: f64,
    accel_prev: f64,
    pump_speed_prev: f64,
    tau_ref: f64,
    started: bool,
}

fn positive(x: f64, name: &'static str) -> Result<(), ConfigError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive(name))
    }
}

fn non_negative(x: f64, name: &'static str) -> Result<(), ConfigError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Negative(name))
    }
}

/// The damped inverse g/(g² + g_min²): 1/g for |g| ≫ g_min, 0 at g = 0.
#[inline]
fn damped_inverse(g: f64, g_min: f64) -> f64 {
    g / (g * g + g_min * g_min)
}

impl ControllerConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = &self.nominal;
        positive(n.pump_displacement_m3_per_rad, "pump_displacement")?;
        positive(n.motor_displacement_m3_per_rad, "motor_displacement")?;
        positive(n.capacitance_m3_per_pa, "capacitance")?;
        positive(n.inertia_kg_m2, "inertia")?;
        non_negative(n.damping_nm_s_per_rad, "damping")?;
        positive(n.pump_time_constant_s, "pump_time_constant")?;
        positive(n.motor_time_constant_s, "motor_time_constant")?;
        if !(n.motor_min_displacement > 0.0 && n.motor_min_displacement < 1.0) {
            return Err(ConfigError::OutOfRange("motor_min_displacement"));
        }
        positive(self.sample_time_s, "sample_time_s")?;
        positive(self.lambda_p_per_s, "lambda_p_per_s")?;
        positive(self.lambda_m_per_s, "lambda_m_per_s")?;
        non_negative(self.eta_p, "eta_p")?;
        non_negative(self.eta_m, "eta_m")?;
        positive(self.time_constant_ratio_min, "time_constant_ratio_min")?;
        positive(self.time_constant_ratio_max, "time_constant_ratio_max")?;
        if self.time_constant_ratio_min > 1.0 || self.time_constant_ratio_max < 1.0 {
            return Err(ConfigError::OutOfRange("time_constant_ratio_min/max"));
        }
        if let Switching::BoundaryLayer { phi_p, phi_m } = self.switching {
            positive(phi_p, "boundary_layer_p")?;
            positive(phi_m, "boundary_layer_m")?;
        }
        positive(self.motor_gain_dp_min_pa, "motor_gain_dp_min")?;
        positive(self.observer_s_b1_per_s, "observer_s_b1_per_s")?;
        positive(self.observer_s_b2_per_s, "observer_s_b2_per_s")?;
        if self.observer_s_b1_per_s * self.sample_time_s >= 1.0
            || self.observer_s_b2_per_s * self.sample_time_s >= 1.0
        {
            // forward Euler of the observer needs s_B T_s < 1
            return Err(ConfigError::OutOfRange(
                "observer_s_b*_per_s × sample_time_s",
            ));
        }
        if self.encoder_counts_per_rev == 0 {
            return Err(ConfigError::NotPositive("encoder_counts_per_rev"));
        }
        positive(
            self.speed_estimator_bandwidth_rad_s,
            "speed_estimator_bandwidth_rad_s",
        )?;
        if !(self.u_md > 0.0 && self.u_md <= 1.0 && self.u_md >= n.motor_min_displacement) {
            return Err(ConfigError::OutOfRange("u_md"));
        }
        positive(self.dp_ref_max_pa, "dp_ref_max")?;
        non_negative(self.reference_torque_filter_s, "reference_torque_filter_s")?;
        Ok(())
    }
}

impl DriveController {
    /// A controller from a checked configuration.
    pub fn new(cfg: ControllerConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let kappa = libm::fmax(
            abs(cfg.time_constant_ratio_min - 1.0),
            abs(cfg.time_constant_ratio_max - 1.0),
        );
        Ok(Self {
            kappa,
            estimator: SpeedEstimator::with_method(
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
            cfg,
            integral_p: 0.0,
            integral_m: 0.0,
            accel_prev: 0.0,
            pump_speed_prev: 0.0,
            tau_ref: 0.0,
            started: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// κ of the switching gain k_i = η_i + κ|φ_i|.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// The integral states (∫e_P dt in Pa·s, ∫e_M dt in rad) of s_P and s_M.
    pub fn integrals(&self) -> (f64, f64) {
        (self.integral_p, self.integral_m)
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.estimator.reset();
        self.observer.reset();
        self.integral_p = 0.0;
        self.integral_m = 0.0;
        self.accel_prev = 0.0;
        self.tau_ref = 0.0;
        self.started = false;
    }

    /// One controller sample: measurements and the desired speed in, valve
    /// commands out. Call once per sample time.
    pub fn step(&mut self, m: &Measurements, r: &SpeedReference) -> StepOutput {
        let p = self.cfg.nominal;
        let ts = self.cfg.sample_time_s;
        let dp = m.p_a_pa - m.p_b_pa;
        let alpha_p = m.alpha_p;
        let alpha_m = m.alpha_m;
        let wp = m.pump_speed_rad_s;

        // Speed estimate and disturbance observer (eq. 37–42).
        let omega = self.estimator.update(m.encoder_count, self.accel_prev);
        let y = ObserverInput {
            dp_pa: dp,
            omega_m_rad_s: omega,
            alpha_p,
            alpha_m,
            pump_speed_rad_s: wp,
        };
        let initial = DisturbanceEstimate {
            q_u_m3_s: model::leakage_flow(&p, dp),
            tau_u_nm: model::disturbance_torque(&p, omega),
        };
        let est = self.observer.update(&p, &y, initial);
        let (q_hat, tau_hat) = if self.cfg.disturbance_compensation {
            (est.q_u_m3_s, est.tau_u_nm)
        } else {
            (0.0, 0.0)
        };
        let wp_dot = if self.started {
            (wp - self.pump_speed_prev) / ts
        } else {
            0.0
        };
        self.pump_speed_prev = wp;

        // Pressure reference (eq. 43–45) from a smoothed τ̂_U.
        if !self.started || self.cfg.reference_torque_filter_s <= 0.0 {
            self.tau_ref = tau_hat;
        } else {
            let a = ts / (self.cfg.reference_torque_filter_s + ts);
            self.tau_ref += a * (tau_hat - self.tau_ref);
        }
        self.started = true;
        let unlimited = pressure_reference(
            p.inertia_kg_m2,
            p.damping_nm_s_per_rad,
            p.motor_displacement_m3_per_rad,
            self.cfg.u_md,
            self.tau_ref,
            r,
            f64::INFINITY,
        );
        let dp_ref = pressure_reference(
            p.inertia_kg_m2,
            p.damping_nm_s_per_rad,
            p.motor_displacement_m3_per_rad,
            self.cfg.u_md,
            self.tau_ref,
            r,
            self.cfg.dp_ref_max_pa,
        );

        self.accel_prev = model::omega_rate(&p, alpha_m, dp, omega, est.tau_u_nm);
        let law = sliding_mode_law(
            &self.cfg,
            self.kappa,
            &LawInput {
                dp_pa: dp,
                omega_m_rad_s: omega,
                alpha_p,
                alpha_m,
                pump_speed_rad_s: wp,
                pump_accel_rad_s2: wp_dot,
                q_u_hat_m3_s: q_hat,
                tau_u_hat_nm: tau_hat,
                speed: *r,
                pressure: dp_ref,
                integral_p: self.integral_p,
                integral_m: self.integral_m,
            },
        );
        let (u_p, u_m) = (law.u_p, law.u_m);
        let pump_saturated = law.u_p != law.u_p_raw;
        let motor_saturated = law.u_m != law.u_m_raw;
        let (s_p, s_m) = (law.s_p, law.s_m);

        // Conditional integration: u rises with ∫e times the sign of g.
        if !(motor_saturated && (law.u_m_raw - u_m) * law.e_m * law.g_m > 0.0) {
            self.integral_m += ts * law.e_m;
        }
        if !(pump_saturated && (law.u_p_raw - u_p) * law.e_p * law.g_p > 0.0) {
            self.integral_p += ts * law.e_p;
        }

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
                dp_ref_limited: unlimited.dp_pa != dp_ref.dp_pa,
                speed_valid: self.estimator.has_difference(),
            },
        }
    }
}

/// What the sliding-mode law acts on at one sample, SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawInput {
    /// Δp, Pa.
    pub dp_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
    /// ω̇_P, rad/s².
    pub pump_accel_rad_s2: f64,
    /// q̂_U used by the law, m³/s.
    pub q_u_hat_m3_s: f64,
    /// τ̂_U used by the law, N·m.
    pub tau_u_hat_nm: f64,
    /// ω_Md and derivatives.
    pub speed: SpeedReference,
    /// Δp_d and derivatives.
    pub pressure: PressureReference,
    /// ∫e_P dt, Pa·s.
    pub integral_p: f64,
    /// ∫e_M dt, rad.
    pub integral_m: f64,
}

/// Everything the law computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawOutput {
    /// u_P within [−1, 1].
    pub u_p: f64,
    /// u_M within [ε_M, 1].
    pub u_m: f64,
    /// u_P before the limit.
    pub u_p_raw: f64,
    /// u_M before the limit.
    pub u_m_raw: f64,
    /// e_P, Pa (eq. 19).
    pub e_p: f64,
    /// e_M, rad/s (eq. 20).
    pub e_m: f64,
    /// ė_P from the model, Pa/s.
    pub e_p_dot: f64,
    /// ė_M from the model, rad/s².
    pub e_m_dot: f64,
    /// s_P, Pa/s (eq. 21).
    pub s_p: f64,
    /// s_M, rad/s² (eq. 22).
    pub s_m: f64,
    /// φ_P, Pa/s² (eq. 27).
    pub phi_p: f64,
    /// φ_M, rad/s³ (eq. 28).
    pub phi_m: f64,
    /// k_P = η_P + κ(|φ_P| + |f_P2|/T̂_uM).
    pub k_p: f64,
    /// k_M = η_M + κ|φ_M|.
    pub k_m: f64,
    /// g_P = 2 Ṽ_P ω_P/C_H.
    pub g_p: f64,
    /// g_M = Ṽ_M Δp/J_V.
    pub g_m: f64,
}

/// The sliding-mode law of eq. 19–36 with the explicit functions of
/// paper-notes §1–2 (see the module docs): the motor command first, then the
/// pump command with the limited u_M in f_P2. Pure: no state.
pub fn sliding_mode_law(cfg: &ControllerConfig, kappa: f64, x: &LawInput) -> LawOutput {
    let p = &cfg.nominal;
    let (dp, omega, alpha_p, alpha_m, wp) = (
        x.dp_pa,
        x.omega_m_rad_s,
        x.alpha_p,
        x.alpha_m,
        x.pump_speed_rad_s,
    );
    let r = &x.speed;
    let switch = |s: f64, layer: f64| match cfg.switching {
        Switching::Sign => sgn(s),
        Switching::BoundaryLayer { .. } => sat_unit(s / layer),
    };
    let (layer_p, layer_m) = match cfg.switching {
        Switching::BoundaryLayer { phi_p, phi_m } => (phi_p, phi_m),
        Switching::Sign => (1.0, 1.0),
    };

    // Model derivatives with the estimates (paper-notes §1).
    let dp_dot = model::dp_rate(p, alpha_p, alpha_m, wp, omega, x.q_u_hat_m3_s);
    let omega_dot = model::omega_rate(p, alpha_m, dp, omega, x.tau_u_hat_nm);

    // Speed loop through the motor (eq. 18, 22, 26, 28).
    let vm = p.motor_displacement_m3_per_rad;
    let lm = cfg.lambda_m_per_s;
    let e_m = r.omega_rad_s - omega;
    let e_m_dot = r.omega_dot - omega_dot;
    let f_m = (vm * alpha_m * dp_dot - p.damping_nm_s_per_rad * omega_dot) / p.inertia_kg_m2;
    let g_m = vm * dp / p.inertia_kg_m2;
    let g_m_min = vm * cfg.motor_gain_dp_min_pa / p.inertia_kg_m2;
    let phi_m = r.omega_ddot + 2.0 * lm * e_m_dot + lm * lm * e_m - f_m;
    let s_m = e_m_dot + 2.0 * lm * e_m + lm * lm * x.integral_m;
    let k_m = cfg.eta_m + kappa * abs(phi_m);
    let v_m = k_m * switch(s_m, layer_m) + phi_m;
    let u_m_raw = alpha_m + p.motor_time_constant_s * damped_inverse(g_m, g_m_min) * v_m;
    let motor = p.motor_limits();
    let u_m = clamp(u_m_raw, motor.min, motor.max);

    // Pressure loop through the pump (eq. 17, 21, 25, 27), with u_M known.
    let vp = p.pump_displacement_m3_per_rad;
    let ch = p.capacitance_m3_per_pa;
    let lp = cfg.lambda_p_per_s;
    let e_p = x.pressure.dp_pa - dp;
    let e_p_dot = x.pressure.dp_dot - dp_dot;
    let f_p1 = 2.0 / ch * (vp * alpha_p * x.pump_accel_rad_s2 - vm * alpha_m * omega_dot);
    let f_p2 = -2.0 * vm * omega / ch * (u_m - alpha_m);
    let g_p = 2.0 * vp * wp / ch;
    // g_P vanishes only with the engine stopped: the same damped inverse, at 1 rad/s.
    let g_p_min = 2.0 * vp / ch;
    let phi_p = x.pressure.dp_ddot + 2.0 * lp * e_p_dot + lp * lp * e_p
        - f_p1
        - f_p2 / p.motor_time_constant_s;
    let s_p = e_p_dot + 2.0 * lp * e_p + lp * lp * x.integral_p;
    // ṡ_P = −r_P k_P sw(s_P) + (1 − r_P)φ_P + (1 − r_M) f_P2/T̂_uM (eq. 29: ψ_pP and ψ_pM).
    let k_p = cfg.eta_p + kappa * (abs(phi_p) + abs(f_p2 / p.motor_time_constant_s));
    let v_p = k_p * switch(s_p, layer_p) + phi_p;
    let u_p_raw = alpha_p + p.pump_time_constant_s * damped_inverse(g_p, g_p_min) * v_p;
    let pump = p.pump_limits();
    let u_p = clamp(u_p_raw, pump.min, pump.max);

    LawOutput {
        u_p,
        u_m,
        u_p_raw,
        u_m_raw,
        e_p,
        e_m,
        e_p_dot,
        e_m_dot,
        s_p,
        s_m,
        phi_p,
        phi_m,
        k_p,
        k_m,
        g_p,
        g_m,
    }
}
