//! `cargo bench -p hst-sim --bench paper_run`: the time of a `paper` run
//! (10 s simulated at 1 kHz), of one controller step and of one plant
//! right-hand-side evaluation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hst_core::controller::{DriveController, Measurements};
use hst_core::model::{hydro_mech_rate, ExtraDisturbance, HydroMechState};
use hst_core::trajectory::SpeedReference;
use hst_sim::metrics::MetricsAccumulator;
use hst_sim::runner::{run, run_with};
use hst_sim::scenario::Scenario;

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
            let mut acc = MetricsAccumulator::new(0.5);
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
    let mut ctrl = DriveController::new(sc.controller_config()).expect("valid");
    let r = SpeedReference {
        omega_rad_s: 100.0,
        omega_dot: 10.0,
        omega_ddot: 1.0,
        omega_dddot: 0.0,
    };
    let mut count = 0i32;
    c.bench_function("controller step (estimator + observer + SMC)", |b| {
        b.iter(|| {
            count = count.wrapping_add(65);
            let m = Measurements {
                p_a_pa: 1.7e7,
                p_b_pa: 2e6,
                encoder_count: count,
                alpha_p: 0.6,
                alpha_m: 0.8,
                pump_speed_rad_s: 209.44,
            };
            ctrl.step(black_box(&m), black_box(&r))
        })
    });
}

criterion_group!(benches, bench_run, bench_parts);
criterion_main!(benches);
