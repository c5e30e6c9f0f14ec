//! `cargo bench -p hst-sim --bench paper_run`: the time of a `paper` run
//! (10 s simulated at 1 kHz), of one controller step and of one plant
//! right-hand-side evaluation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hst_core::actuator::ActuatorPath;
use hst_core::controller::{DriveController, Measurements};
use hst_core::integrate::OdeSystem;
use hst_core::model::{hydro_mech_rate, ExtraDisturbance, HydroMechState};
use hst_core::trajectory::SpeedReference;
use hst_scenario::Scenario;
use hst_sim::metrics::MetricsAccumulator;
use hst_sim::runner::{run, run_with};
use hst_sim::truth::{stage_decays, ControlOriented, SampleSystem, Wheels};

fn paper() -> Scenario {
    Scenario::builtin("paper", &[])
        .expect("built-in")
        .expect("valid")
}

fn bench_run(c: &mut Criterion) {
    let sc = paper();
    c.bench_function("paper run, 10 s at 1 kHz, with trace", |b| {
        b.iter(|| run(black_box(&sc)).expect("runs"))
    });
    c.bench_function("paper run, 10 s at 1 kHz, metrics only", |b| {
        b.iter(|| {
            let mut acc = MetricsAccumulator::for_scenario(&sc);
            run_with(black_box(&sc), |r| acc.push(r)).expect("runs");
            acc.finish()
        })
    });
}

fn bench_parts(c: &mut Criterion) {
    let sc = paper();
    let truth = sc.truth_params().to_drive_params();
    let extra = ExtraDisturbance::default();
    let x = HydroMechState {
        dp_pa: 1.5e7,
        omega_m_rad_s: 100.0,
        theta_m_rad: 3.0,
    };
    // the derivative as the integrator calls it: actuator paths, events,
    // model (eq. 11, 15) and pump speed
    let truth_model = ControlOriented {
        params: truth,
        engine: None,
        relief_pa: 4.5e7,
        wheels: Wheels::of(&sc.truth_params()),
    };
    let limits = truth.pump_limits();
    let sys = SampleSystem::new(
        &truth_model,
        &sc.disturbance,
        5.0,
        ActuatorPath::new(0.6, 0.65, 0.05, limits),
        ActuatorPath::new(0.8, 0.78, 0.05, truth.motor_limits()),
        stage_decays(1e-3, 0.05, 0.05),
    );
    let x4 = [1.5e7, 100.0, 3.0, 209.44];
    let mut tau = 0.0;
    c.bench_function(
        "plant derivative as integrated (actuators, events, eq. 11, 15)",
        |b| {
            b.iter(|| {
                // a new stage time each call: no cache hit
                tau = if tau >= 1e-3 { 1e-9 } else { tau + 1.3e-7 };
                sys.rate(black_box(5.0 + tau), black_box(&x4))
            })
        },
    );
    c.bench_function("plant right-hand side (eq. 11, 15)", |b| {
        b.iter(|| {
            hydro_mech_rate(
                black_box(&truth),
                &extra,
                black_box(0.6),
                0.8,
                209.44,
                black_box(&x),
            )
        })
    });
    // The measurements of a real `paper` run (true line pressures, tilt
    // angles, pump speed, the encoder count of the true angle), replayed in
    // order: plausible for the supervision, so the full law runs every step.
    let (rows, _) = run(&sc).expect("runs");
    let counts = f64::from(sc.sensors.encoder_counts_per_rev);
    let mut theta = 0.0;
    let mut prev_omega = rows[0].omega_rad_s;
    let measurements: Vec<(Measurements, SpeedReference)> = rows
        .iter()
        .map(|r| {
            theta += 0.5 * (prev_omega + r.omega_rad_s) * sc.controller.sample_time_s;
            prev_omega = r.omega_rad_s;
            let m = Measurements {
                p_a_pa: r.p_a_bar * 1e5,
                p_b_pa: r.p_b_bar * 1e5,
                encoder_count: (theta / std::f64::consts::TAU * counts).floor() as i64 as i32,
                alpha_p: r.alpha_p,
                alpha_m: r.alpha_m,
                pump_speed_rad_s: r.omega_p_rad_s,
            };
            let reference = SpeedReference {
                omega_rad_s: r.omega_ref_rad_s,
                omega_dot: r.omega_ref_dot_rad_s2,
                omega_ddot: r.omega_ref_ddot_rad_s3,
                omega_dddot: r.omega_ref_dddot_rad_s4,
            };
            (m, reference)
        })
        .collect();
    // the default front end (the Kalman filter) and the paper's
    let mut faults = 0u8;
    for (label, estimator) in [
        (
            "controller step (supervision + Kalman filter + SMC)",
            "kalman",
        ),
        (
            "controller step (supervision + estimator + observer + SMC)",
            "paper",
        ),
    ] {
        let sc = Scenario::builtin("paper", &[format!("controller.estimator={estimator}")])
            .expect("built-in")
            .expect("valid");
        let mut ctrl = DriveController::new(sc.controller_config()).expect("valid");
        let mut i = 0;
        c.bench_function(label, |b| {
            b.iter(|| {
                if i == measurements.len() {
                    ctrl.reset();
                    i = 0;
                }
                let (m, r) = &measurements[i];
                i += 1;
                let out = ctrl.step(black_box(m), black_box(r));
                faults |= out.status.fault;
                out
            })
        });
    }
    assert_eq!(faults, 0, "the benchmark must not run the safe state");
}

criterion_group!(benches, bench_run, bench_parts);
criterion_main!(benches);
