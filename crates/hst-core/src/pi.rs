//! The industrial baseline: a gain-scheduled PI speed controller with flow
//! feed-forward, "primary then secondary control".
//!
//! This is how hydrostatic drives are controlled on machines today (the
//! paper's ref. \[5\]; Manring & Fales, *Hydraulic Control Systems*, 2nd ed.,
//! Wiley 2019, ch. on hydrostatic transmissions; the automotive/ECU drive
//! functions of pump and motor suppliers work the same way):
//!
//! * **Secondary control, scheduled on speed.** The motor stays at full
//!   displacement while the pump can deliver the flow; above the corner speed
//!   ω_c = c Ṽ_P ω_P/Ṽ_M (pump at full stroke, motor at full displacement,
//!   c < 1 leaves a margin) the motor destrokes as α̃_M = ω_c/|ω_Md|, down to
//!   ε_M: "pump strokes first, then the motor destrokes".
//! * **Primary control with flow feed-forward.** The pump command is the
//!   displacement that delivers the flow of the desired speed, corrected by a
//!   PI on the speed error, both in flow units:
//!
//!   u_P = (Ṽ_M α̃_M,s/(Ṽ_P ω_P)) (ω_Md + T̂_uP ω̇_Md + K_p e_ω + K_i ∫e_ω dt)
//!
//!   with T̂_uP ω̇_Md compensating the nominal lag of the swashplate servo (its
//!   data-sheet time constant) in the feed-forward.
//!   The factor in front normalises the plant gain from pump angle to motor
//!   speed at the operating point (α̃_M, ω_P), and K_p, K_i are scheduled
//!   linearly in |ω_Md|/ω_c between their values at standstill and at the
//!   corner speed. The integral stops while u_P is saturated and the error
//!   would push it further.
//! * **Active damping by pressure feedback.** The pump-to-speed path has the
//!   lightly damped hydraulic-mechanical resonance ω_h = √(2(Ṽ_M α̃_M)²/(C_H J_V))
//!   (5.4 rad/s at α̃_M = 0.8), which a speed PI alone cannot damp. As on
//!   machines, a high-passed pressure signal is fed back to the pump:
//!   u_P −= K_d (δ − δ_lp), δ = Δp − Δp_d the pressure's deviation from what
//!   the reference motion needs (eq. 43 at α̃_M,s) and δ_lp its first-order
//!   low-pass with time constant T_d: pressure rising above its trend
//!   reduces the pump flow, a virtual leakage that damps the resonance.
//!
//! The baseline knows the nominal displacements and the pump speed, nothing
//! of the actuator lag, the leakage, the friction or the load: the integral
//! covers them.

use crate::math::clamp;
use crate::params::DriveParams;

/// Gains of the scheduled PI controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiConfig {
    /// K_p at standstill (rad/s of flow-equivalent speed per rad/s of error).
    pub kp_low: f64,
    /// K_p at and above the corner speed.
    pub kp_high: f64,
    /// K_i at standstill, 1/s.
    pub ki_low_per_s: f64,
    /// K_i at and above the corner speed, 1/s.
    pub ki_high_per_s: f64,
    /// c: corner speed as a fraction of the speed at full pump stroke and
    /// full motor displacement.
    pub corner_fraction: f64,
    /// K_d: pump command per Pa of high-passed pressure, 1/Pa.
    pub pressure_damping_per_pa: f64,
    /// T_d: time constant of the pressure high-pass, s.
    pub damping_filter_s: f64,
}

impl PiConfig {
    /// The scheduled PI baseline's defaults (`[controller.pi]`, which are
    /// also `hst_config_default`'s `pi_*`): K_p = 0.5 and K_i = 1/s at
    /// standstill and above the corner speed, the corner at 0.9 of the speed
    /// at full stroke, K_d = 0.002 per bar (2·10⁻⁸ /Pa) of high-passed
    /// pressure through T_d = 1 s.
    pub const DEFAULT: PiConfig = PiConfig {
        kp_low: 0.5,
        kp_high: 0.5,
        ki_low_per_s: 1.0,
        ki_high_per_s: 1.0,
        corner_fraction: 0.9,
        pressure_damping_per_pa: 0.002 * 1e-5,
        damping_filter_s: 1.0,
    };
}

/// What the PI acts on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PiInput {
    /// ω̂_M, rad/s.
    pub omega_m_rad_s: f64,
    /// ω_Md, rad/s.
    pub omega_ref_rad_s: f64,
    /// ω̇_Md, rad/s².
    pub omega_ref_dot: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
    /// ∫e_ω dt, rad.
    pub integral: f64,
    /// δ − δ_lp, the high-passed pressure deviation, Pa.
    pub dp_highpass_pa: f64,
}

/// What the PI computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PiOutput {
    /// u_P within [−1, 1].
    pub u_p: f64,
    /// u_P before the limit.
    pub u_p_raw: f64,
    /// u_M = α̃_M,s (within [ε_M, 1]).
    pub u_m: f64,
    /// e_ω = ω_Md − ω̂_M, rad/s.
    pub e: f64,
}

impl PiConfig {
    /// The corner speed ω_c, rad/s.
    pub fn corner_speed(&self, p: &DriveParams, pump_speed_rad_s: f64) -> f64 {
        self.corner_fraction * p.pump_displacement_m3_per_rad * pump_speed_rad_s
            / p.motor_displacement_m3_per_rad
    }

    /// The scheduled motor displacement α̃_M,s(ω_Md).
    pub fn motor_schedule(&self, p: &DriveParams, pump_speed_rad_s: f64, omega_ref: f64) -> f64 {
        let wc = self.corner_speed(p, pump_speed_rad_s);
        let w = crate::math::abs(omega_ref);
        let limits = p.motor_limits();
        if w <= wc {
            limits.max
        } else {
            clamp(wc / w, limits.min, limits.max)
        }
    }
}

/// The scheduled PI law (module docs). Pure: the integral and the pressure
/// filter are inputs.
pub fn pi_scheduled_law(cfg: &PiConfig, p: &DriveParams, x: &PiInput) -> PiOutput {
    let wp = x.pump_speed_rad_s;
    let u_m = cfg.motor_schedule(p, wp, x.omega_ref_rad_s);
    let wc = cfg.corner_speed(p, wp);
    let sigma = if wc > 0.0 {
        clamp(crate::math::abs(x.omega_ref_rad_s) / wc, 0.0, 1.0)
    } else {
        1.0
    };
    let kp = cfg.kp_low + sigma * (cfg.kp_high - cfg.kp_low);
    let ki = cfg.ki_low_per_s + sigma * (cfg.ki_high_per_s - cfg.ki_low_per_s);
    let e = x.omega_ref_rad_s - x.omega_m_rad_s;
    // plant gain normalisation; a stalled engine gets the value at 1 rad/s
    let flow_to_angle = p.motor_displacement_m3_per_rad * u_m
        / (p.pump_displacement_m3_per_rad * libm::fmax(wp, 1.0));
    let feed_forward = x.omega_ref_rad_s + p.pump_time_constant_s * x.omega_ref_dot;
    let u_p_raw = flow_to_angle * (feed_forward + kp * e + ki * x.integral)
        - cfg.pressure_damping_per_pa * x.dp_highpass_pa;
    let limits = p.pump_limits();
    PiOutput {
        u_p: clamp(u_p_raw, limits.min, limits.max),
        u_p_raw,
        u_m,
        e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference vehicle without leakage, friction and load.
    fn vehicle() -> DriveParams {
        DriveParams {
            internal_leakage_m3_per_s_pa: 0.0,
            external_leakage_a_m3_per_s_pa: 0.0,
            external_leakage_b_m3_per_s_pa: 0.0,
            motor_friction_nm: 0.0,
            gearbox_friction_nm: 0.0,
            load_torque_nm: 0.0,
            ..DriveParams::REFERENCE
        }
    }

    const PI: PiConfig = PiConfig {
        kp_low: 1.0,
        kp_high: 3.0,
        ki_low_per_s: 0.5,
        ki_high_per_s: 1.5,
        corner_fraction: 0.9,
        pressure_damping_per_pa: 0.0,
        damping_filter_s: 1.0,
    };

    #[test]
    fn pump_strokes_first_then_the_motor_destrokes() {
        let p = vehicle();
        let wp = 209.44;
        let wc = PI.corner_speed(&p, wp);
        let full = p.pump_displacement_m3_per_rad * wp / p.motor_displacement_m3_per_rad;
        assert!((wc - 0.9 * full).abs() < 1e-9);
        assert_eq!(PI.motor_schedule(&p, wp, 0.0), 1.0);
        assert_eq!(PI.motor_schedule(&p, wp, 0.99 * wc), 1.0);
        assert!((PI.motor_schedule(&p, wp, 2.0 * wc) - 0.5).abs() < 1e-12);
        assert!(
            (PI.motor_schedule(&p, wp, -2.0 * wc) - 0.5).abs() < 1e-12,
            "reverse is symmetric"
        );
        assert_eq!(PI.motor_schedule(&p, wp, 10.0 * wc), 0.25, "limited at ε_M");
    }

    #[test]
    fn feed_forward_delivers_the_flow_of_the_desired_speed() {
        let p = vehicle();
        let x = PiInput {
            omega_m_rad_s: 50.0,
            omega_ref_rad_s: 50.0,
            pump_speed_rad_s: 209.44,
            ..Default::default()
        };
        let out = pi_scheduled_law(&PI, &p, &x);
        let flow = out.u_p * p.pump_displacement_m3_per_rad * 209.44;
        assert!((flow - p.motor_displacement_m3_per_rad * 1.0 * 50.0).abs() < 1e-12);
        assert_eq!(out.e, 0.0);
    }

    #[test]
    fn gains_are_scheduled_on_speed_and_the_output_saturates() {
        let p = vehicle();
        let wc = PI.corner_speed(&p, 209.44);
        let at = |w: f64| {
            let x = PiInput {
                omega_m_rad_s: w - 1.0,
                omega_ref_rad_s: w,
                pump_speed_rad_s: 209.44,
                ..Default::default()
            };
            let ff = PiInput {
                omega_m_rad_s: w,
                ..x
            };
            pi_scheduled_law(&PI, &p, &x).u_p_raw - pi_scheduled_law(&PI, &p, &ff).u_p_raw
        };
        let norm = p.motor_displacement_m3_per_rad / (p.pump_displacement_m3_per_rad * 209.44);
        assert!((at(0.0) - norm * 1.0).abs() < 1e-12, "K_p at standstill");
        assert!((at(0.5 * wc) - norm * 2.0).abs() < 1e-12, "halfway");
        let big = PiInput {
            omega_m_rad_s: 0.0,
            omega_ref_rad_s: 140.0,
            pump_speed_rad_s: 209.44,
            integral: 50.0,
            ..Default::default()
        };
        let out = pi_scheduled_law(&PI, &p, &big);
        assert_eq!(out.u_p, 1.0);
        assert!(out.u_p_raw > 1.0);
    }
}
