//! The Kalman front end on its own: a plant simulated here (eq. 11, 15 by
//! RK4 at ten substeps per sample, the tilt angles as given inputs), noisy
//! line pressures and a quantised encoder, and the filter's estimates
//! against the truth. Independent of hst-sim's integrator and sensors.

use crate::common::reference;
use core::f64::consts::TAU;
use hst_core::kalman::{DriveKalman, KalmanConfig, KalmanInput, DP, OMEGA, STATES};
use hst_core::model::{self, hydro_mech_rate, ExtraDisturbance, HydroMechState};
use hst_core::params::DriveParams;

const TS: f64 = 1e-3;
const COUNTS: u32 = 4096;
const SIGMA_PA: f64 = 1e4; // 0.1 bar per line

/// The filter's defaults, its σ_p the sensors' noise simulated here.
fn kalman_config() -> KalmanConfig {
    KalmanConfig {
        pressure_noise_std_pa: SIGMA_PA,
        ..KalmanConfig::DEFAULT
    }
}

/// Gaussian noise from a fixed-seed xorshift and Box–Muller: reproducible
/// without a dependency.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
    }
}

/// One sample of the simulation: truth, what the filter saw, what it estimated.
struct Sample {
    t_s: f64,
    dp_pa: f64,
    omega_rad_s: f64,
    q_u_m3_s: f64,
    tau_u_nm: f64,
    dp_meas_pa: f64,
    dp_hat_pa: f64,
    omega_hat_rad_s: f64,
    q_hat_m3_s: f64,
    tau_hat_nm: f64,
    covariance_ok: bool,
}

/// The truth is the nominal model but for `truth` (J_V, leakage …) and an
/// extra cross-port leak `leak` from `leak_at_s`; α_P ramps from 0 to 0.5
/// over 2 s and back to 0.2 by 4 s, α_M is 0.8, ω_P 2000 rpm.
fn simulate(
    truth: DriveParams,
    leak: f64,
    leak_at_s: f64,
    seed: u64,
    noise_pa: f64,
) -> Vec<Sample> {
    let nominal = reference();
    let mut filter = DriveKalman::new(&kalman_config(), COUNTS, TS, 1e-3, 1e4);
    let mut noise = Noise(seed);
    let mut x = HydroMechState {
        dp_pa: 0.0,
        omega_m_rad_s: 0.0,
        theta_m_rad: 0.0,
    };
    let wp = 2000.0 * TAU / 60.0;
    let alpha_p = |t: f64| {
        if t < 2.0 {
            0.25 * t
        } else if t < 4.0 {
            0.5 - 0.15 * (t - 2.0)
        } else {
            0.2
        }
    };
    let alpha_m = 0.8;
    let mut out = Vec::new();
    let n = 6000;
    for k in 0..=n {
        let t = k as f64 * TS;
        let extra = ExtraDisturbance {
            cross_leakage_m3_per_s_pa: if t >= leak_at_s { leak } else { 0.0 },
            ..Default::default()
        };
        let dp_meas = x.dp_pa + noise_pa * (noise.gauss() - noise.gauss());
        let count = (x.theta_m_rad / TAU * f64::from(COUNTS)).floor() as i64 as i32;
        filter.update(
            &nominal,
            &KalmanInput {
                dp_pa: dp_meas,
                encoder_count: count,
                alpha_p: alpha_p(t),
                alpha_m,
                pump_speed_rad_s: wp,
            },
        );
        let rate = hydro_mech_rate(&truth, &extra, alpha_p(t), alpha_m, wp, &x);
        // the disturbances as the nominal model sees them (trace.csv's q_u_true)
        let q_u = 2.0
            * (nominal.pump_displacement_m3_per_rad * alpha_p(t) * wp
                - nominal.motor_displacement_m3_per_rad * alpha_m * x.omega_m_rad_s)
            - nominal.capacitance_m3_per_pa * rate.dp_pa;
        let tau_u = nominal.motor_displacement_m3_per_rad * alpha_m * x.dp_pa
            - nominal.damping_nm_s_per_rad * x.omega_m_rad_s
            - nominal.inertia_kg_m2 * rate.omega_m_rad_s;
        let cov = filter.covariance();
        let covariance_ok = (0..STATES).all(|i| {
            cov[i][i] >= 0.0
                && (0..STATES).all(|j| {
                    (cov[i][j] - cov[j][i]).abs() <= 1e-9 * (cov[i][i] * cov[j][j]).sqrt()
                        && cov[i][j].is_finite()
                })
        });
        out.push(Sample {
            t_s: t,
            dp_pa: x.dp_pa,
            omega_rad_s: x.omega_m_rad_s,
            q_u_m3_s: q_u,
            tau_u_nm: tau_u,
            dp_meas_pa: dp_meas,
            dp_hat_pa: filter.state()[DP],
            omega_hat_rad_s: filter.state()[OMEGA],
            q_hat_m3_s: filter.leakage_m3_s(&nominal),
            tau_hat_nm: filter.torque_nm(),
            covariance_ok,
        });
        // RK4 over the sample in ten substeps, the inputs at the sample's start
        let h = TS / 10.0;
        for _ in 0..10 {
            let f =
                |s: &HydroMechState| hydro_mech_rate(&truth, &extra, alpha_p(t), alpha_m, wp, s);
            let add = |a: &HydroMechState, b: &HydroMechState, c: f64| HydroMechState {
                dp_pa: a.dp_pa + c * b.dp_pa,
                omega_m_rad_s: a.omega_m_rad_s + c * b.omega_m_rad_s,
                theta_m_rad: a.theta_m_rad + c * b.theta_m_rad,
            };
            let k1 = f(&x);
            let k2 = f(&add(&x, &k1, h / 2.0));
            let k3 = f(&add(&x, &k2, h / 2.0));
            let k4 = f(&add(&x, &k3, h));
            x.dp_pa += h / 6.0 * (k1.dp_pa + 2.0 * k2.dp_pa + 2.0 * k3.dp_pa + k4.dp_pa);
            x.omega_m_rad_s += h / 6.0
                * (k1.omega_m_rad_s
                    + 2.0 * k2.omega_m_rad_s
                    + 2.0 * k3.omega_m_rad_s
                    + k4.omega_m_rad_s);
            x.theta_m_rad += h / 6.0
                * (k1.theta_m_rad + 2.0 * k2.theta_m_rad + 2.0 * k3.theta_m_rad + k4.theta_m_rad);
        }
    }
    out
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for x in v {
        s += x * x;
        n += 1.0;
    }
    (s / n).sqrt()
}

/// The heavier truth (+10 % J_V, the paper's study) with twice the leakage.
fn uncertain_truth() -> DriveParams {
    let mut truth = reference();
    truth.inertia_kg_m2 *= 1.1;
    truth.internal_leakage_m3_per_s_pa *= 2.0;
    truth
}

#[test]
fn the_pressure_estimate_is_well_below_the_sensor_noise() {
    for seed in [1, 2, 3] {
        let s = simulate(uncertain_truth(), 0.0, f64::INFINITY, seed, SIGMA_PA);
        let late = || s.iter().filter(|x| x.t_s >= 0.5);
        let measured = rms(late().map(|x| x.dp_meas_pa - x.dp_pa));
        let estimated = rms(late().map(|x| x.dp_hat_pa - x.dp_pa));
        // the difference of two sensors: √2 σ
        assert!(
            (measured / (SIGMA_PA * 2f64.sqrt()) - 1.0).abs() < 0.05,
            "{measured}"
        );
        assert!(
            estimated < 0.35 * measured,
            "seed {seed}: {estimated} Pa against {measured}"
        );
        assert!(s.iter().all(|x| x.covariance_ok));
    }
}

#[test]
fn the_disturbances_are_estimated_with_the_truths_deviation() {
    let s = simulate(uncertain_truth(), 0.0, f64::INFINITY, 4, SIGMA_PA);
    let late = || s.iter().filter(|x| x.t_s >= 1.0);
    // q_U twice the nominal's leakage; τ_U carries the +10 % inertia's ΔJ ω̇
    let q_scale = rms(late().map(|x| x.q_u_m3_s));
    let q_err = rms(late().map(|x| x.q_hat_m3_s - x.q_u_m3_s));
    assert!(q_err < 0.05 * q_scale, "{q_err} of {q_scale} m³/s");
    let tau_err = rms(late().map(|x| x.tau_hat_nm - x.tau_u_nm));
    let nominal_err =
        rms(late().map(|x| model::disturbance_torque(&reference(), x.omega_rad_s) - x.tau_u_nm));
    assert!(
        tau_err < 0.3 * nominal_err,
        "{tau_err} against {nominal_err} N·m"
    );
}

#[test]
fn the_speed_from_rest_does_not_wait_for_encoder_counts() {
    // noise-free pressures: at 20 ms the shaft has not turned one count
    // (0.0015 rad) yet, but the flow it takes shows in Δp
    let s = simulate(reference(), 0.0, f64::INFINITY, 5, 0.0);
    let count = TAU / f64::from(COUNTS);
    for x in s.iter().filter(|x| x.t_s > 0.05 && x.t_s < 1.0) {
        let tol = 0.02 * x.omega_rad_s.abs() + 0.2 * count / TS;
        assert!(
            (x.omega_hat_rad_s - x.omega_rad_s).abs() < tol,
            "at {} s: {} against {}",
            x.t_s,
            x.omega_hat_rad_s,
            x.omega_rad_s
        );
    }
}

#[test]
fn a_leak_that_opens_at_once_is_taken_within_a_few_samples() {
    let leak = 2e-12;
    let at = 1.5;
    for seed in [6, 7, 8] {
        let s = simulate(reference(), leak, at, seed, SIGMA_PA);
        let step = 2.0 * leak * s.iter().find(|x| x.t_s >= at).unwrap().dp_pa;
        // within 10 ms the estimate has taken 80 % of the step
        let x = s.iter().find(|x| x.t_s >= at + 0.010).unwrap();
        let before = s.iter().rev().find(|x| x.t_s < at).unwrap();
        let taken = (x.q_hat_m3_s - before.q_hat_m3_s) / step;
        assert!(
            taken > 0.8 && taken < 1.2,
            "seed {seed}: {taken} of the step"
        );
        // and the leak follows Δp afterwards (it is a coefficient)
        let after = || s.iter().filter(|x| x.t_s >= at + 0.5);
        let scale = rms(after().map(|x| x.q_u_m3_s));
        let err = rms(after().map(|x| x.q_hat_m3_s - x.q_u_m3_s));
        assert!(err < 0.05 * scale, "seed {seed}: {err} of {scale}");
    }
}

#[test]
fn no_false_leak_steps_on_noise_alone() {
    // steady state, noise only: the estimate of q_U moves by less than a
    // tenth of the paper-leak step over 5 s
    let s = simulate(reference(), 0.0, f64::INFINITY, 9, SIGMA_PA);
    let late: Vec<_> = s.iter().filter(|x| x.t_s >= 4.5).collect();
    let step = 2.0 * 2e-12 * late[0].dp_pa;
    let err = late
        .iter()
        .map(|x| (x.q_hat_m3_s - x.q_u_m3_s).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.1 * step, "{err} against {step}");
}

#[test]
fn non_finite_measurements_leave_the_filter_non_finite_not_panicking() {
    let mut f = DriveKalman::new(&kalman_config(), COUNTS, TS, 1e-3, 1e4);
    let nominal = reference();
    let ok = KalmanInput {
        dp_pa: 1e6,
        encoder_count: 0,
        alpha_p: 0.1,
        alpha_m: 0.8,
        pump_speed_rad_s: 209.0,
    };
    f.update(&nominal, &ok);
    f.update(&nominal, &ok);
    assert!(f.is_finite());
    f.update(
        &nominal,
        &KalmanInput {
            dp_pa: f64::NAN,
            ..ok
        },
    );
    assert!(!f.is_finite());
    f.reset();
    f.update(&nominal, &ok);
    assert!(f.is_finite());
}
