//! Each claim of `docs/paper-notes.md` §1–3, checked.

use approx::assert_relative_eq;
use hst_core::controller::{
    ConfigError, ConfigField, ControllerConfig, DriveController, Measurements, Requirement,
};
use hst_core::model;
use hst_core::observer::{DisturbanceEstimate, DisturbanceObserver, ObserverInput};
use hst_core::params::DriveParams;
use hst_core::smc::{sliding_mode_law, LawInput, LawOutput, SmcConfig, Switching};
use hst_core::trajectory::{
    pressure_reference, PressureReference, Segment, SpeedTrajectory, PAPER_SEGMENTS,
};

use crate::common::{config, reference, smc};

const PUMP_SPEED: f64 = 209.44;
const Q_HAT: f64 = 3e-5;
const TAU_HAT: f64 = 55.0;

/// The model the law is built on, with the disturbances at their estimates
/// (constant) and true actuator time constants T̂_uP/r.0, T̂_uM/r.1:
/// x = [α_P, α_M, Δp, ω_M].
fn rate(p: &DriveParams, r: (f64, f64), u: (f64, f64), x: &[f64; 4]) -> [f64; 4] {
    [
        (u.0 - x[0]) * r.0 / p.pump_time_constant_s,
        (u.1 - x[1]) * r.1 / p.motor_time_constant_s,
        model::dp_rate(p, x[0], x[1], PUMP_SPEED, x[3], Q_HAT),
        model::omega_rate(p, x[1], x[2], x[3], TAU_HAT),
    ]
}

fn rk4(p: &DriveParams, r: (f64, f64), u: (f64, f64), x: &[f64; 4], h: f64) -> [f64; 4] {
    let add = |a: &[f64; 4], k: &[f64; 4], s: f64| core::array::from_fn(|i| a[i] + s * k[i]);
    let k1 = rate(p, r, u, x);
    let k2 = rate(p, r, u, &add(x, &k1, h / 2.0));
    let k3 = rate(p, r, u, &add(x, &k2, h / 2.0));
    let k4 = rate(p, r, u, &add(x, &k3, h));
    core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

struct Setup {
    cfg: ControllerConfig,
    smc: SmcConfig,
    segs: [Segment; 1],
}

impl Setup {
    fn law_at(&self, t: f64, x: &[f64; 4], integral: (f64, f64)) -> LawOutput {
        let traj = SpeedTrajectory::new(0.0, &self.segs).unwrap();
        let speed = traj.at(t);
        let p = &self.cfg.nominal;
        let pressure = pressure_reference(
            p.inertia_kg_m2,
            p.damping_nm_s_per_rad,
            p.motor_displacement_m3_per_rad,
            0.8,
            TAU_HAT,
            &speed,
            f64::INFINITY,
        );
        sliding_mode_law(
            &self.smc,
            &self.cfg.nominal,
            &self.smc.mismatch_bound(),
            &LawInput {
                dp_pa: x[2],
                omega_m_rad_s: x[3],
                alpha_p: x[0],
                alpha_m: x[1],
                pump_speed_rad_s: PUMP_SPEED,
                pump_accel_rad_s2: 0.0,
                q_u_hat_m3_s: Q_HAT,
                tau_u_hat_nm: TAU_HAT,
                speed,
                pressure,
                integral_p: integral.0,
                integral_m: integral.1,
                ..Default::default()
            },
        )
    }
}

/// ṡ along the model's flow under the law's (held) command, by central differences.
fn s_dot_numeric(
    setup: &Setup,
    r: (f64, f64),
    t: f64,
    x: &[f64; 4],
    integral: (f64, f64),
) -> (f64, f64, LawOutput) {
    let law = setup.law_at(t, x, integral);
    let u = (law.u_p, law.u_m);
    let h = 1e-6;
    let xp = rk4(&setup.cfg.nominal, r, u, x, h);
    let xm = rk4(&setup.cfg.nominal, r, u, x, -h);
    let ip = (integral.0 + h * law.e_p, integral.1 + h * law.e_m);
    let im = (integral.0 - h * law.e_p, integral.1 - h * law.e_m);
    let lp = setup.law_at(t + h, &xp, ip);
    let lm = setup.law_at(t - h, &xm, im);
    (
        (lp.s_p - lm.s_p) / (2.0 * h),
        (lp.s_m - lm.s_m) / (2.0 * h),
        law,
    )
}

fn mid_acceleration_state() -> (Setup, f64, [f64; 4], (f64, f64)) {
    mid_acceleration_state_with(SmcConfig::PAPER.switching)
}

fn mid_acceleration_state_with(switching: Switching) -> (Setup, f64, [f64; 4], (f64, f64)) {
    let setup = Setup {
        cfg: config(switching),
        smc: smc(switching),
        segs: [PAPER_SEGMENTS[0]],
    };
    // near the reference at t = 2 s, a little off it: the motor at u_Md, the
    // pump delivering the flow the reference needs, Δp 0.5 bar high, ω 0.05 rad/s low
    let t = 2.0;
    let p = &setup.cfg.nominal;
    let traj = SpeedTrajectory::new(0.0, &setup.segs).unwrap();
    let r = traj.at(t);
    let pr = pressure_reference(
        p.inertia_kg_m2,
        p.damping_nm_s_per_rad,
        p.motor_displacement_m3_per_rad,
        0.8,
        TAU_HAT,
        &r,
        f64::INFINITY,
    );
    let flow = p.motor_displacement_m3_per_rad * 0.8 * r.omega_rad_s
        + 0.5 * (Q_HAT + p.capacitance_m3_per_pa * pr.dp_dot);
    let alpha_p = flow / (p.pump_displacement_m3_per_rad * PUMP_SPEED);
    let x = [alpha_p + 0.002, 0.8, pr.dp_pa + 5e4, r.omega_rad_s - 0.05];
    (setup, t, x, (20.0, 0.001))
}

/// paper-notes §1–2: with T̂ = T the closed loop gives ṡ_i = −k_i sw(s_i)
/// exactly (this checks f_M, g_M, f_P1, f_P2, g_P and the order of the loops).
#[test]
fn nominal_actuators_give_s_dot_equal_minus_k_switch() {
    let (setup, t, x, integral) = mid_acceleration_state();
    let (sdp, sdm, law) = s_dot_numeric(&setup, (1.0, 1.0), t, &x, integral);
    assert!(
        law.u_p == law.u_p_raw && law.u_m == law.u_m_raw,
        "the check needs unsaturated commands"
    );
    let sw_p = (law.s_p / 2e7).clamp(-1.0, 1.0);
    let sw_m = (law.s_m / 5.0).clamp(-1.0, 1.0);
    assert!(
        sw_p.abs() > 0.05 && sw_m.abs() > 0.05,
        "the state must be off the surfaces"
    );
    assert_relative_eq!(sdm, -law.k_m * sw_m, max_relative = 1e-5);
    // the pump's damped inverse at a stalled engine, g/(g² + g_min²) with
    // g_min at 1 rad/s, differs from 1/g by (1/ω_P)² = 2.3e-5 at 2000 rpm
    assert_relative_eq!(sdp, -law.k_p * sw_p, max_relative = 5e-5);
}

/// paper-notes §2: with T = T̂/r, ṡ_M = −r k_M sw + (1 − r)φ_M and
/// ṡ_P = −r k_P sw + (1 − r)(φ_P + f_P2/T̂_uM) (eq. 29–30).
#[test]
fn actuator_mismatch_enters_as_one_minus_r_times_phi() {
    let (setup, t, x, integral) = mid_acceleration_state();
    let p = setup.cfg.nominal;
    for r in [2.0, 0.5] {
        let (sdp, sdm, law) = s_dot_numeric(&setup, (r, r), t, &x, integral);
        let sw_p = (law.s_p / 2e7).clamp(-1.0, 1.0);
        let sw_m = (law.s_m / 5.0).clamp(-1.0, 1.0);
        let f_p2 = -2.0 * p.motor_displacement_m3_per_rad * x[3] / p.capacitance_m3_per_pa
            * (law.u_m - x[1]);
        assert_relative_eq!(
            sdm,
            -r * law.k_m * sw_m + (1.0 - r) * law.phi_m,
            max_relative = 1e-5
        );
        assert_relative_eq!(
            sdp,
            -r * law.k_p * sw_p + (1.0 - r) * (law.phi_p + f_p2 / p.motor_time_constant_s),
            max_relative = 5e-5
        );
        // and the gains of eq. 33-34 dominate the mismatch for r in [1/1.5, 1/0.5]:
        // sign of ṡ opposes s (reaching) for both loops
        if (0.5..=2.0).contains(&r) {
            assert!(
                sdm * law.s_m < 0.0 && sdp * law.s_p < 0.0,
                "r = {r}: not reaching"
            );
        }
    }
}

/// paper-notes §3: the observer gains h₁ = −s_B1 C_H, h₂ = −s_B2 J_V make a
/// constant disturbance's estimation error decay as (1 − s_B T)^k ≈ e^{−s_B t};
/// the printed sign (h₁ = +s_B1 C_H) makes it grow.
#[test]
fn observer_error_decays_at_s_b_and_the_printed_sign_diverges() {
    let p = reference();
    let (ts, s1, s2) = (1e-3, 50.0, 20.0);
    // An exact steady state: at rest, the motor holds the load, the pump
    // replaces the leakage (friction tanh(0) = 0).
    let alpha_m = 0.8;
    let dp = p.load_torque_nm / (p.motor_displacement_m3_per_rad * alpha_m);
    let q_u = model::leakage_flow(&p, dp);
    let alpha_p = q_u / (2.0 * p.pump_displacement_m3_per_rad * PUMP_SPEED);
    let y = ObserverInput {
        dp_pa: dp,
        omega_m_rad_s: 0.0,
        alpha_p,
        alpha_m,
        pump_speed_rad_s: PUMP_SPEED,
    };
    assert!(model::dp_rate(&p, alpha_p, alpha_m, PUMP_SPEED, 0.0, q_u).abs() < 1e-3);
    let tau_u = model::disturbance_torque(&p, 0.0);
    let (dq0, dt0) = (2e-5, 10.0);
    let initial = DisturbanceEstimate {
        q_u_m3_s: q_u + dq0,
        tau_u_nm: tau_u + dt0,
    };

    let mut obs = DisturbanceObserver::new(&p, s1, s2, ts);
    let (h1, h2) = obs.gains();
    assert_relative_eq!(h1, -s1 * p.capacitance_m3_per_pa);
    assert_relative_eq!(h2, -s2 * p.inertia_kg_m2);
    let mut est = obs.update(&p, &y, || initial);
    for _ in 0..100 {
        est = obs.update(&p, &y, || initial);
    }
    // 100 steps of (1 − s_B T)
    assert_relative_eq!(
        est.q_u_m3_s - q_u,
        dq0 * (1.0 - s1 * ts).powi(100),
        max_relative = 1e-6
    );
    assert_relative_eq!(
        est.tau_u_nm - tau_u,
        dt0 * (1.0 - s2 * ts).powi(100),
        max_relative = 1e-6
    );
    // … which is e^{−s_B t} to within the discretisation: decay rate within 3 %
    let rate_q = -((est.q_u_m3_s - q_u) / dq0).ln() / 0.1;
    let rate_t = -((est.tau_u_nm - tau_u) / dt0).ln() / 0.1;
    assert_relative_eq!(rate_q, s1, max_relative = 0.03);
    assert_relative_eq!(rate_t, s2, max_relative = 0.03);

    // the paper's printed sign: h₁ = +s_B1 C_H, h₂ = +s_B2 J_V
    let mut printed = DisturbanceObserver::new(&p, -s1, -s2, ts);
    let mut bad = printed.update(&p, &y, || initial);
    for _ in 0..100 {
        bad = printed.update(&p, &y, || initial);
    }
    assert!(
        (bad.q_u_m3_s - q_u).abs() > 100.0 * dq0,
        "printed sign should diverge"
    );
    assert!((bad.tau_u_nm - tau_u).abs() > 5.0 * dt0);
}

/// paper-notes §3: eq. 45 means the third derivative of ω_Md.
#[test]
fn pressure_reference_second_derivative_uses_the_jerk() {
    let segs = [Segment {
        from_s: 0.0,
        to_s: 4.0,
        omega_rad_s: 100.0,
    }];
    let traj = SpeedTrajectory::new(0.0, &segs).unwrap();
    let p = reference();
    let pr = |t: f64| -> PressureReference {
        pressure_reference(
            p.inertia_kg_m2,
            p.damping_nm_s_per_rad,
            p.motor_displacement_m3_per_rad,
            0.8,
            50.0,
            &traj.at(t),
            f64::INFINITY,
        )
    };
    let h = 1e-5;
    for t in [0.3, 1.1, 2.5, 3.6] {
        let d1 = (pr(t + h).dp_pa - pr(t - h).dp_pa) / (2.0 * h);
        let d2 = (pr(t + h).dp_dot - pr(t - h).dp_dot) / (2.0 * h);
        assert_relative_eq!(pr(t).dp_dot, d1, max_relative = 1e-6);
        assert_relative_eq!(pr(t).dp_ddot, d2, max_relative = 1e-5);
    }
}

fn measurements(dp: f64) -> Measurements {
    let (pa, pb) = model::line_pressures(dp, 2e6);
    Measurements {
        p_a_pa: pa,
        p_b_pa: pb,
        encoder_count: 0,
        alpha_p: 0.3,
        alpha_m: 0.7,
        pump_speed_rad_s: PUMP_SPEED,
    }
}

/// paper-notes §3: g_M = Ṽ_M Δp/J_V vanishes at Δp = 0; the motor command
/// stays finite and continuous through the sign change and is held there.
#[test]
fn dp_sign_change_keeps_motor_command_finite() {
    // the paper's gains with their Δp_min of 5 bar, where the damped inverse acts
    let cfg = SmcConfig::PAPER;
    let p = reference();
    let law_at = |dp: f64| {
        sliding_mode_law(
            &cfg,
            &p,
            &cfg.mismatch_bound(),
            &LawInput {
                dp_pa: dp,
                omega_m_rad_s: 80.0,
                alpha_p: 0.4,
                alpha_m: 0.7,
                pump_speed_rad_s: PUMP_SPEED,
                speed: hst_core::trajectory::SpeedReference {
                    omega_rad_s: 81.0,
                    omega_dot: -30.0,
                    omega_ddot: 5.0,
                    omega_dddot: 0.0,
                },
                tau_u_hat_nm: 50.0,
                ..Default::default()
            },
        )
    };
    assert_eq!(
        law_at(0.0).u_m_raw,
        0.7,
        "at Δp = 0 the motor command is held at α_M"
    );
    // |u − α| ≤ T̂ |v| /(2 g_min) everywhere, and u is Lipschitz in Δp with
    // constant T̂ |v| (Ṽ_M/J_V)/g_min² (the damped inverse's steepest slope)
    let g_min = p.motor_displacement_m3_per_rad * cfg.motor_gain_dp_min_pa / p.inertia_kg_m2;
    let step = 1e3; // −20 bar … +20 bar in 0.01-bar steps
    let mut prev = law_at(-2e6);
    for k in 1..=4000 {
        let dp = -2e6 + k as f64 * step;
        let law = law_at(dp);
        let v = (law.u_m_raw - 0.7) * law.g_m / p.motor_time_constant_s
            * (law.g_m * law.g_m + g_min * g_min)
            / (law.g_m * law.g_m).max(1e-300);
        assert!(law.u_m_raw.is_finite() && law.u_m.is_finite());
        let bound = p.motor_time_constant_s * (law.k_m + law.phi_m.abs()) / (2.0 * g_min);
        assert!(
            (law.u_m_raw - 0.7).abs() <= bound * (1.0 + 1e-12),
            "at Δp = {dp} Pa"
        );
        let lipschitz = p.motor_time_constant_s
            * (law.k_m + law.phi_m.abs())
            * (p.motor_displacement_m3_per_rad / p.inertia_kg_m2)
            / (g_min * g_min);
        assert!(
            (law.u_m_raw - prev.u_m_raw).abs() <= 1.05 * lipschitz * step + 1e-9,
            "jump of u_M at Δp = {dp} Pa: {} → {} (v = {v})",
            prev.u_m_raw,
            law.u_m_raw
        );
        prev = law;
    }
}

/// paper-notes §3: the integral of s does not wind up while the command is saturated.
#[test]
fn integral_does_not_wind_up_while_pump_saturated() {
    let cfg = config(SmcConfig::PAPER.switching);
    let mut c = DriveController::new(cfg).unwrap();
    // Δp far below a reference that asks for much more pressure: u_P at +1
    let r = hst_core::trajectory::SpeedReference {
        omega_rad_s: 0.0,
        omega_dot: 50.0,
        omega_ddot: 0.0,
        omega_dddot: 0.0,
    };
    let mut frozen: Option<f64> = None;
    let mut saturated = 0;
    for _ in 0..500 {
        let out = c.step(&measurements(1e6), &r);
        if out.status.pump_saturated && out.u_p == 1.0 {
            saturated += 1;
            // from the first saturated step on, ∫e_P must not move
            let i = c.integrals().0;
            let first = *frozen.get_or_insert(i);
            assert_eq!(i, first, "∫e_P wound up while u_P is at its stop");
        } else {
            assert!(frozen.is_none(), "the pump left saturation");
        }
    }
    assert!(
        saturated > 400,
        "the test needs a saturated pump ({saturated})"
    );
    // coming out of saturation (Δp above the reference) the integral moves again
    for _ in 0..50 {
        c.step(&measurements(3.5e7), &r);
    }
    assert!(c.integrals().0 < 0.0);
}

/// The controller's first step with the plant at its start gives finite
/// commands within their stops, and the speed estimate is not yet valid.
#[test]
fn first_step_is_finite_and_within_stops() {
    let mut c = DriveController::new(config(Switching::Sign)).unwrap();
    let out = c.step(&measurements(4e6), &Default::default());
    assert!(out.u_p.is_finite() && (-1.0..=1.0).contains(&out.u_p));
    assert!(out.u_m.is_finite() && (0.25..=1.0).contains(&out.u_m));
    assert!(!out.status.speed_valid);
    let out = c.step(&measurements(4e6), &Default::default());
    assert!(out.status.speed_valid);
}

#[test]
fn bad_configuration_names_the_field() {
    let mut cfg = config(Switching::Sign);
    cfg.sample_time_s = 0.0;
    assert_eq!(
        DriveController::new(cfg).unwrap_err(),
        ConfigError {
            field: ConfigField::SampleTime,
            requirement: Requirement::Positive,
        }
    );
    assert_eq!(
        DriveController::new(cfg).unwrap_err().to_string(),
        "`sample_time_s` must be a finite number greater than 0"
    );
    let mut cfg = config(Switching::Sign);
    cfg.observer_s_b1_per_s = 2000.0;
    let e = DriveController::new(cfg).unwrap_err();
    assert_eq!(
        e.requirement,
        Requirement::TimesBelowOne(ConfigField::SampleTime)
    );
    assert_eq!(
        e.to_string(),
        "`observer_s_b1_per_s` times sample_time_s must be below 1 (the discrete observer would be unstable)"
    );
    let mut cfg = config(Switching::Sign);
    cfg.nominal.motor_min_displacement = 1.0;
    assert_eq!(
        DriveController::new(cfg).unwrap_err().field,
        ConfigField::NominalMotorMinDisplacement
    );
}

/// smc docs, "the switching gains: the worst case over the box" (eq. 29–36):
/// with sgn switching, ṡ_i s_i ≤ −r_i η_i |s_i| for both sliding variables
/// at every corner (ρ_P, ρ_M) ∈ {ρ_min, ρ_max}² of the box, from states on
/// both sides of both surfaces with the motor's command on both sides of
/// its angle (both signs of f_P2). ṡ is differentiated along the model's
/// flow under the held commands. At the corner of a slow pump and a fast
/// motor (1.5, 0.5) the bound is attained: the f_P2 term needs
/// ρ_P |1 − 1/ρ_M| = 1.5 there, a single κ = 0.5 for both terms falls short.
#[test]
fn reaching_holds_at_every_corner_of_the_box() {
    let (setup, t, x0, integral) = mid_acceleration_state_with(Switching::Sign);
    let eta = (setup.smc.eta_p, setup.smc.eta_m);
    // (Δα_M, ΔΔp in Pa, Δω_M in rad/s) off the state near the reference
    let offsets = [
        (0.1, -5e4, -0.5), // s_P > 0, s_M > 0, u_M > α_M
        (-0.1, 5e4, 0.5),  // s_P < 0, s_M < 0, u_M < α_M
        (-0.1, -5e5, 0.5), // s_P > 0, s_M < 0, u_M < α_M
        (0.05, 5e5, -0.5), // s_P < 0, s_M > 0, u_M > α_M
    ];
    let (mut signs, mut attained) = ([false; 6], false);
    for (d_alpha_m, d_dp, d_omega) in offsets {
        let x = [x0[0], x0[1] + d_alpha_m, x0[2] + d_dp, x0[3] + d_omega];
        for rho in [(0.5, 0.5), (0.5, 1.5), (1.5, 0.5), (1.5, 1.5)] {
            let r = (1.0 / rho.0, 1.0 / rho.1);
            let (sdp, sdm, law) = s_dot_numeric(&setup, r, t, &x, integral);
            assert!(
                law.u_p == law.u_p_raw && law.u_m == law.u_m_raw,
                "the check needs unsaturated commands"
            );
            signs[usize::from(law.s_p > 0.0)] = true;
            signs[2 + usize::from(law.s_m > 0.0)] = true;
            signs[4 + usize::from(law.u_m > x[1])] = true;
            // ṡ s + r η |s| ≤ 0, to the numerical differentiation and the
            // pump's damped inverse (relative 5e-5, see above) of r k |s|
            for (name, s_dot, s, r, eta, k) in [
                ("s_P", sdp, law.s_p, r.0, eta.0, law.k_p),
                ("s_M", sdm, law.s_m, r.1, eta.1, law.k_m),
            ] {
                let margin = s_dot * s + r * eta * s.abs();
                assert!(
                    margin <= 1e-4 * r * k * s.abs(),
                    "{name} at ρ = {rho:?}, offset {:?}: ṡ·s = {:e}, −r η |s| = {:e}",
                    (d_alpha_m, d_dp, d_omega),
                    s_dot * s,
                    -r * eta * s.abs()
                );
                if name == "s_P" && rho == (1.5, 0.5) {
                    attained |= margin >= -1e-3 * r * k * s.abs();
                }
            }
        }
    }
    assert_eq!(signs, [true; 6], "both signs of s_P, s_M and u_M − α_M");
    assert!(attained, "the worst corner attains the bound");
}
