//! The sliding-mode law of the paper (eq. 17–36) and its variants: without
//! disturbance compensation (plain SMC), without switching (inverse dynamics,
//! the approach of the paper's refs. \[6\], \[7\]), and with a super-twisting
//! (second-order sliding-mode) term on the same sliding variables.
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
//! ṡ_M = −r_M ν_M + (1 − r_M)φ_M                                (30)
//! ṡ_P = −r_P ν_P + (1 − r_P)φ_P + (1 − r_M) f_P2/T̂_uM            (29)
//!
//! with ν_i = k_i sw(s_i) the switching term.
//!
//! # The switching gains: the worst case over the box (eq. 31–34)
//!
//! The admitted mismatch is a box: each ratio ρ_i = T_ui/T̂_ui = 1/r_i of
//! true to nominal time constant lies in [ρ_min, ρ_max] (eq. 31), the pump's
//! and the motor's independently. With ν_i = k_i sgn(s_i), dividing by r_i:
//!
//! ṡ_M s_M ≤ −r_M |s_M| (k_M − |ρ_M − 1| |φ_M|)
//! ṡ_P s_P ≤ −r_P |s_P| (k_P − |ρ_P − 1| |φ_P| − ρ_P |1 − 1/ρ_M| |f_P2|/T̂_uM)
//!
//! (|1 − r|/r = |ρ − 1| and |1 − r_M|/r_P = ρ_P |1 − 1/ρ_M|). The reaching
//! condition ṡ_i s_i ≤ −r_i η_i |s_i| (eq. 36) holds for every (ρ_P, ρ_M)
//! in the box iff k_i covers the largest bracket over it:
//!
//! * k_M = η_M + κ |φ_M|, κ = max |ρ − 1| = max(1 − ρ_min, ρ_max − 1)
//!   (eq. 33–34): |ρ − 1| is convex, largest at an end.
//! * In k_P the two ratios enter separately. |1 − 1/ρ_M| falls on (0, 1] and
//!   rises on [1, ∞), so over ρ_M it is largest at an end:
//!   μ = max(1/ρ_min − 1, 1 − 1/ρ_max). What is left,
//!   |ρ_P − 1| |φ_P| + ρ_P μ |f_P2|/T̂_uM, is convex in ρ_P, largest at an end:
//!
//!   k_P = η_P + max over ρ_P ∈ {ρ_min, ρ_max} of (|ρ_P − 1| |φ_P| + ρ_P μ |f_P2|/T̂_uM)
//!
//! For the paper's box [0.5, 1.5]: κ = 0.5, μ = 1 and
//! k_P = η_P + 0.5 |φ_P| + 1.5 |f_P2|/T̂_uM, the corner ρ_P = 1.5 (a slow
//! pump) with ρ_M = 0.5 (a fast motor). A single κ for both terms,
//! κ(|φ_P| + |f_P2|/T̂_uM), holds only when ρ_P = ρ_M: at that corner it
//! leaves ρ_P |1 − 1/ρ_M| − κ = 1 of |f_P2|/T̂_uM uncovered.
//! [`MismatchBound`] holds κ and μ; `crates/hst-core/tests/it/paper_notes.rs`
//! checks the reaching condition at all four corners by differentiating s
//! along the model's flow.
//!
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
//! * **ω̇_P** in f_P1 comes from [`crate::estimator::PumpSpeedEstimator`], a
//!   tracking loop of bandwidth ω_f on the engine-speed reading, not from
//!   differencing the reading (a 1 rpm step of it would put half of η_P
//!   into f_P1 for a sample).
//!
//! # Variants of the switching term
//!
//! With v_i = φ_i + ν_i the command is u_i = α̃_i + (T̂_ui/g_i) v_i and the
//! loop gives ṡ_i = −r_i ν_i + (1 − r_i)φ_i (+ the f_P2 term). ν_i is
//!
//! * `Sign`: k_i sgn(s_i) (eq. 34–35),
//! * `BoundaryLayer`: k_i sat(s_i/Φ_i),
//! * `Off`: 0 — the inverse dynamics with error dynamics only; the integral
//!   in s_i then plays no role,
//! * `SuperTwisting`: a_i √(|s_i|/Φ_i) sgn(s_i) + w_i with ẇ_i = b_i sgn(s_i)
//!   (Levant's super-twisting algorithm; Moreno & Osorio 2012): continuous
//!   in time, so no boundary layer is needed; w_i stops while the command
//!   is saturated.
//!
//! # Pressure first (`pressure_priority`, beyond the paper)
//!
//! The motor's command enters the pressure loop through f_P2: a change of
//! α̃_M changes the flow Ṽ_M α̃_M ω_M the pump must supply. Where u_P is
//! beyond its stop, the pump cannot, and Δp falls away from Δp_d (braking
//! through Δp = 0 with a fast motor and a slow pump: the speed loop's g_M
//! is small there, so its u_M is large). With `pressure_priority` the
//! motor's change u_M − α̃_M is then scaled down by the share s ∈ [0, 1]
//! that brings u_P to its stop (u_P is close to affine in u_M: s from u_P
//! at u_M and at u_M = α̃_M), or held (s = 0) if even that does not; it is
//! never reversed, and nothing changes while u_P is within its stops. At
//! Δp ≈ 0 the motor has little torque to give the speed loop anyway.

use crate::math::{abs, clamp, sat_unit, sgn};
use crate::model;
use crate::params::DriveParams;
use crate::trajectory::{PressureReference, SpeedReference};

/// Gains of the super-twisting term (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwisting {
    /// Φ_P: scale of s_P, Pa/s.
    pub phi_p: f64,
    /// Φ_M: scale of s_M, rad/s².
    pub phi_m: f64,
    /// a_P, Pa/s².
    pub alpha_p: f64,
    /// b_P, Pa/s³.
    pub beta_p: f64,
    /// a_M, rad/s³.
    pub alpha_m: f64,
    /// b_M, rad/s⁴.
    pub beta_m: f64,
}

impl SuperTwisting {
    /// The super-twisting gains of the `super-twisting` controller's
    /// defaults (`[controller.super_twisting]`, which are also
    /// `hst_config_default`'s `super_twisting_*`) on the paper's boundary
    /// layer (Φ of [`SmcConfig::PAPER`]): a_P = 2·10⁹ Pa/s² (20 000 bar/s²),
    /// b_P = 10¹⁰ Pa/s³ (100 000 bar/s³), a_M = 50 rad/s³, b_M = 500 rad/s⁴.
    pub const DEFAULT: SuperTwisting = SuperTwisting {
        phi_p: 2e7,
        phi_m: 5.0,
        alpha_p: 2e9,
        beta_p: 1e10,
        alpha_m: 50.0,
        beta_m: 500.0,
    };
}

/// How the switching term acts on the sliding variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Switching {
    /// k sgn(s), eq. 35.
    Sign,
    /// k sat(s/Φ) with layer widths Φ_P (Pa/s) and Φ_M (rad/s²).
    BoundaryLayer {
        /// Φ_P, Pa/s.
        phi_p: f64,
        /// Φ_M, rad/s².
        phi_m: f64,
    },
    /// No switching term (k = 0): inverse dynamics with error dynamics.
    Off,
    /// Super-twisting.
    SuperTwisting(SuperTwisting),
}

/// Gains of the sliding-mode family, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcConfig {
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
    /// The switching term.
    pub switching: Switching,
    /// Δp_min of the damped inverse of g_M, Pa.
    pub motor_gain_dp_min_pa: f64,
    /// Use the observer's estimates in the law and in Δp_d (the paper);
    /// `false` uses the nominal model's q_U(Δp) and τ_U(ω_M) (eq. 12, 15)
    /// there instead (plain SMC: the switching gain and the integral of s
    /// must cover every deviation of the truth from the nominal model).
    pub disturbance_compensation: bool,
    /// Pressure first: while the pump is at its stop, the motor's command
    /// moves only as far as the pump can supply the flow it changes (see
    /// [`sliding_mode_law`]); `false` as in the paper.
    pub pressure_priority: bool,
}

impl SmcConfig {
    /// The paper's sliding-mode law with the gains hst has run it with on
    /// the reference vehicle (`docs/reference-parameters.md`): the `paper`
    /// scenario's `[controller.smc]` as scenario formats 1 and 2 meant it
    /// (README, "Format"), which is also `hst_config_default` of the C
    /// interface. SI: λ_P = 30/s, λ_M = 20/s (eq. 21–22); η_P = 2·10⁹ Pa/s²
    /// (20 000 bar/s²), η_M = 50 rad/s³ (eq. 34, 36); the admitted box of
    /// time-constant ratios [0.5, 1.5] (eq. 31), which holds the paper's
    /// −50 % actuators; the boundary layer Φ_P = 2·10⁷ Pa/s (200 bar/s),
    /// Φ_M = 5 rad/s²; Δp_min = 5·10⁵ Pa (5 bar) for the damped inverse of
    /// g_M (module docs, "Where the paper is silent"); the observer's
    /// estimates in the law, as in the paper, and no pressure priority.
    pub const PAPER: SmcConfig = SmcConfig {
        lambda_p_per_s: 30.0,
        lambda_m_per_s: 20.0,
        eta_p: 2e9,
        eta_m: 50.0,
        time_constant_ratio_min: 0.5,
        time_constant_ratio_max: 1.5,
        switching: Switching::BoundaryLayer {
            phi_p: 2e7,
            phi_m: 5.0,
        },
        motor_gain_dp_min_pa: 5e5,
        disturbance_compensation: true,
        pressure_priority: false,
    };

    /// The worst case of the actuator mismatch over the configured box.
    pub fn mismatch_bound(&self) -> MismatchBound {
        MismatchBound::new(self.time_constant_ratio_min, self.time_constant_ratio_max)
    }
}

/// The worst case of the actuator mismatch over the box
/// [ρ_min, ρ_max]² of true to nominal time-constant ratios, and the
/// switching gains that cover it (module docs, eq. 31–34).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MismatchBound {
    rho_min: f64,
    rho_max: f64,
    kappa: f64,
    mu: f64,
}

impl MismatchBound {
    /// The bound of the box [ρ_min, ρ_max]² (0 < ρ_min ≤ 1 ≤ ρ_max).
    pub fn new(rho_min: f64, rho_max: f64) -> Self {
        Self {
            rho_min,
            rho_max,
            kappa: libm::fmax(1.0 - rho_min, rho_max - 1.0),
            mu: libm::fmax(1.0 / rho_min - 1.0, 1.0 - 1.0 / rho_max),
        }
    }

    /// κ = max |ρ − 1|: the factor of |φ_i| (eq. 33).
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// μ = max |1 − 1/ρ_M|: the motor's mismatch in the pressure loop.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// k_M = η_M + κ |φ_M| (eq. 34).
    pub fn motor_gain(&self, eta_m: f64, phi_m: f64) -> f64 {
        eta_m + self.kappa * abs(phi_m)
    }

    /// k_P = η_P + max over ρ_P ∈ {ρ_min, ρ_max} of
    /// |ρ_P − 1| |φ_P| + ρ_P μ |f_P2/T̂_uM| (eq. 34 over the box).
    pub fn pump_gain(&self, eta_p: f64, phi_p: f64, f_p2_over_t: f64) -> f64 {
        let corner = |rho: f64| abs(rho - 1.0) * abs(phi_p) + rho * self.mu * abs(f_p2_over_t);
        eta_p + libm::fmax(corner(self.rho_min), corner(self.rho_max))
    }
}

/// The damped inverse g/(g² + g_min²): 1/g for |g| ≫ g_min, 0 at g = 0.
#[inline]
pub fn damped_inverse(g: f64, g_min: f64) -> f64 {
    g / (g * g + g_min * g_min)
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
    /// ω_P, rad/s (the controller passes its estimate ω̂_P).
    pub pump_speed_rad_s: f64,
    /// ω̇_P, rad/s² (the controller passes its estimate,
    /// [`crate::estimator::PumpSpeedEstimator`]).
    pub pump_accel_rad_s2: f64,
    /// q̂_U used by the law, m³/s.
    pub q_u_hat_m3_s: f64,
    /// τ̂_U used by the law, N·m.
    pub tau_u_hat_nm: f64,
    /// q̂̇_U, the rate of the q̂_U the law uses, m³/s² (0: neglected, as in
    /// the paper's f_P1).
    pub q_u_rate_m3_s2: f64,
    /// τ̂̇_U, the rate of the τ̂_U the law uses, N·m/s (0: neglected, as in
    /// the paper's f_M and f_P1).
    pub tau_u_rate_nm_s: f64,
    /// ω_Md and derivatives.
    pub speed: SpeedReference,
    /// Δp_d and derivatives.
    pub pressure: PressureReference,
    /// ∫e_P dt, Pa·s.
    pub integral_p: f64,
    /// ∫e_M dt, rad.
    pub integral_m: f64,
    /// Super-twisting state w_P, Pa/s² (0 for the other switchings).
    pub twisting_p: f64,
    /// Super-twisting state w_M, rad/s³.
    pub twisting_m: f64,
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
    /// k_P ([`MismatchBound::pump_gain`]), Pa/s².
    pub k_p: f64,
    /// k_M = η_M + κ|φ_M| ([`MismatchBound::motor_gain`]), rad/s³.
    pub k_m: f64,
    /// g_P = 2 Ṽ_P ω_P/C_H.
    pub g_p: f64,
    /// g_M = Ṽ_M Δp/J_V.
    pub g_m: f64,
}

/// The sliding-mode law of eq. 19–36 with the explicit functions of
/// paper-notes §1–2 (see the module docs): the motor command first, then the
/// pump command with the limited u_M in f_P2. Pure: the integral and
/// super-twisting states are inputs; the caller advances them.
pub fn sliding_mode_law(
    cfg: &SmcConfig,
    nominal: &DriveParams,
    bound: &MismatchBound,
    x: &LawInput,
) -> LawOutput {
    let p = nominal;
    let (dp, omega, alpha_p, alpha_m, wp) = (
        x.dp_pa,
        x.omega_m_rad_s,
        x.alpha_p,
        x.alpha_m,
        x.pump_speed_rad_s,
    );
    let r = &x.speed;
    // ν = k sw(s), or the super-twisting term (module docs)
    let nu = |s: f64, k: f64, loop_p: bool| match cfg.switching {
        Switching::Sign => k * sgn(s),
        Switching::BoundaryLayer { phi_p, phi_m } => {
            k * sat_unit(s / if loop_p { phi_p } else { phi_m })
        }
        Switching::Off => 0.0,
        Switching::SuperTwisting(st) => {
            let (a, phi, w) = if loop_p {
                (st.alpha_p, st.phi_p, x.twisting_p)
            } else {
                (st.alpha_m, st.phi_m, x.twisting_m)
            };
            a * libm::sqrt(abs(s) / phi) * sgn(s) + w
        }
    };

    // Model derivatives with the estimates (paper-notes §1).
    let dp_dot = model::dp_rate(p, alpha_p, alpha_m, wp, omega, x.q_u_hat_m3_s);
    let omega_dot = model::omega_rate(p, alpha_m, dp, omega, x.tau_u_hat_nm);

    // Speed loop through the motor (eq. 18, 22, 26, 28).
    let vm = p.motor_displacement_m3_per_rad;
    let lm = cfg.lambda_m_per_s;
    let e_m = r.omega_rad_s - omega;
    let e_m_dot = r.omega_dot - omega_dot;
    let f_m = (vm * alpha_m * dp_dot - p.damping_nm_s_per_rad * omega_dot - x.tau_u_rate_nm_s)
        / p.inertia_kg_m2;
    let g_m = vm * dp / p.inertia_kg_m2;
    let g_m_min = vm * cfg.motor_gain_dp_min_pa / p.inertia_kg_m2;
    let phi_m = r.omega_ddot + 2.0 * lm * e_m_dot + lm * lm * e_m - f_m;
    let s_m = e_m_dot + 2.0 * lm * e_m + lm * lm * x.integral_m;
    let k_m = bound.motor_gain(cfg.eta_m, phi_m);
    let v_m = nu(s_m, k_m, false) + phi_m;
    let u_m_raw = alpha_m + p.motor_time_constant_s * damped_inverse(g_m, g_m_min) * v_m;
    let motor = p.motor_limits();
    let u_m = clamp(u_m_raw, motor.min, motor.max);

    // Pressure loop through the pump (eq. 17, 21, 25, 27), with u_M known.
    let vp = p.pump_displacement_m3_per_rad;
    let ch = p.capacitance_m3_per_pa;
    let lp = cfg.lambda_p_per_s;
    let e_p = x.pressure.dp_pa - dp;
    let e_p_dot = x.pressure.dp_dot - dp_dot;
    let f_p1 = 2.0 / ch * (vp * alpha_p * x.pump_accel_rad_s2 - vm * alpha_m * omega_dot)
        - x.q_u_rate_m3_s2 / ch;
    let g_p = 2.0 * vp * wp / ch;
    // g_P vanishes only with the engine stopped: the same damped inverse, at 1 rad/s.
    let g_p_min = 2.0 * vp / ch;
    let s_p = e_p_dot + 2.0 * lp * e_p + lp * lp * x.integral_p;
    let pump = p.pump_limits();
    // the pump's command for a motor command u_m: (u_P raw, φ_P, k_P)
    let pump_law = |u_m: f64| {
        let f_p2 = -2.0 * vm * omega / ch * (u_m - alpha_m);
        let phi_p = x.pressure.dp_ddot + 2.0 * lp * e_p_dot + lp * lp * e_p
            - f_p1
            - f_p2 / p.motor_time_constant_s;
        // ṡ_P = −r_P k_P sw(s_P) + (1 − r_P)φ_P + (1 − r_M) f_P2/T̂_uM (eq. 29):
        // the gain covers both over the box (module docs)
        let k_p = bound.pump_gain(cfg.eta_p, phi_p, f_p2 / p.motor_time_constant_s);
        let v_p = nu(s_p, k_p, true) + phi_p;
        (
            alpha_p + p.pump_time_constant_s * damped_inverse(g_p, g_p_min) * v_p,
            phi_p,
            k_p,
        )
    };
    let beyond = |u: f64| libm::fmax(u - pump.max, pump.min - u);
    let mut u_m = u_m;
    let (mut u_p_raw, mut phi_p, mut k_p) = pump_law(u_m);
    if cfg.pressure_priority && beyond(u_p_raw) > 0.0 {
        // Pressure first: the pump is at its stop, so the motor's change of
        // flow is held back by as much as it makes the pump's task harder
        // (the motor held, u_M = α̃_M, at the most; never reversed).
        let held = pump_law(alpha_m);
        if beyond(held.0) < beyond(u_p_raw) {
            let share = if beyond(held.0) >= 0.0 {
                0.0
            } else {
                // the pump's command is close to affine in u_M: the share
                // of the motor's change that brings it to its stop
                -beyond(held.0) / (beyond(u_p_raw) - beyond(held.0))
            };
            u_m = alpha_m + share * (u_m - alpha_m);
            (u_p_raw, phi_p, k_p) = pump_law(u_m);
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The worst case over the box (module docs): on the paper's
    /// [0.5, 1.5]² the f_P2 term needs 1.5, the φ terms 0.5; on a box
    /// skewed to fast actuators ([0.2, 1.1]²) the corners differ and the
    /// gain takes the larger.
    #[test]
    fn the_gains_cover_the_worst_corner_of_the_box() {
        let paper = MismatchBound::new(0.5, 1.5);
        assert_eq!((paper.kappa(), paper.mu()), (0.5, 1.0));
        assert_eq!(paper.motor_gain(50.0, -10.0), 55.0);
        assert_eq!(paper.pump_gain(2e9, -4e8, 2e8), 2e9 + 0.5 * 4e8 + 1.5 * 2e8);
        let fast = MismatchBound::new(0.2, 1.1);
        assert!((fast.kappa() - 0.8).abs() < 1e-15 && (fast.mu() - 4.0).abs() < 1e-12);
        // ρ_P = 0.2: 0.8 |φ| + 0.8 |f|; ρ_P = 1.1: 0.1 |φ| + 4.4 |f|
        let k = |phi: f64, f: f64| fast.pump_gain(0.0, phi, f);
        assert!((k(1.0, 0.0) - 0.8).abs() < 1e-12);
        assert!((k(0.0, 1.0) - 4.4).abs() < 1e-12);
        assert!((k(10.0, 1.0) - 8.8).abs() < 1e-12);
    }

    /// The super-twisting term a √(|s|/Φ) sgn(s) + w is continuous in s:
    /// no jump at s = 0, unlike sgn.
    #[test]
    fn super_twisting_term_is_continuous_through_zero() {
        let p = DriveParams::REFERENCE;
        let st = SuperTwisting::DEFAULT;
        let cfg = |switching| SmcConfig {
            switching,
            ..SmcConfig::PAPER
        };
        // vary ω_M so that s_M passes through 0 and watch u_M
        let u_m_at = |switching, omega: f64| {
            sliding_mode_law(
                &cfg(switching),
                &p,
                &MismatchBound::new(0.5, 1.5),
                &LawInput {
                    dp_pa: 1.5e7,
                    omega_m_rad_s: omega,
                    alpha_p: 0.6,
                    alpha_m: 0.8,
                    pump_speed_rad_s: 209.44,
                    tau_u_hat_nm: 60.0,
                    speed: SpeedReference {
                        omega_rad_s: 100.0,
                        ..Default::default()
                    },
                    ..Default::default()
                },
            )
        };
        let max_jump = |switching| {
            let mut prev = u_m_at(switching, 99.0);
            let mut jump: f64 = 0.0;
            let mut crossed = false;
            for k in 1..=20_000 {
                let law = u_m_at(switching, 99.0 + k as f64 * 1e-4);
                crossed |= law.s_m.signum() != prev.s_m.signum();
                jump = jump.max((law.u_m_raw - prev.u_m_raw).abs());
                prev = law;
            }
            assert!(crossed, "s_M must change sign in this test");
            jump
        };
        let twisting = max_jump(Switching::SuperTwisting(st));
        let sign = max_jump(Switching::Sign);
        assert!(sign > 0.01, "sgn jumps: {sign}");
        assert!(
            twisting < sign / 20.0,
            "super-twisting {twisting} vs sign {sign}"
        );
    }
}
