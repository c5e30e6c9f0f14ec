//! Closed-loop behaviour of the built-in scenarios and the robustness cases
//! of the issue, on the deployable controller.

use hst_sim::error::RunError;
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use hst_testkit::common::{all_finite, run_metrics, scenario};

#[test]
fn paper_and_paper_leak_stay_within_the_issue_bounds() {
    for name in ["paper", "paper-leak"] {
        let (rows, m) = run_metrics(name, &[]);
        assert_eq!(rows.len(), 10_001);
        assert!(all_finite(&rows));
        assert!(m.omega_err_max_rad_s < 0.5, "{name}: {m:?}");
        assert!(m.dp_err_max_bar < 2.0, "{name}: {m:?}");
    }
}

#[test]
fn nominal_tracks_at_least_as_well_as_paper() {
    let (_, nominal) = run_metrics("nominal", &[]);
    let (_, paper) = run_metrics("paper", &[]);
    assert!(nominal.omega_err_rms_rad_s <= paper.omega_err_rms_rad_s);
    assert!(nominal.dp_err_rms_bar <= paper.dp_err_rms_bar);
    assert!(
        nominal.omega_err_max_rad_s < 0.5 && nominal.dp_err_max_bar < 2.0,
        "{nominal:?}"
    );
}

#[test]
fn observer_tracks_the_true_disturbances() {
    let (rows, m) = run_metrics("paper", &[]);
    // τ_U (friction, load and the +10 % mass as the nominal model sees it) spans ~40 N·m
    assert!(m.tau_u_err_rms_nm < 2.0, "{m:?}");
    // leakage flow is ~5e-5 m³/s at the speed plateau; its RMS error is below a quarter of it
    let plateau: Vec<&TraceRow> = rows
        .iter()
        .filter(|r| (5.5..6.5).contains(&r.t_s))
        .collect();
    let mean_q = plateau.iter().map(|r| r.q_u_true_m3_s).sum::<f64>() / plateau.len() as f64;
    let mean_q_hat = plateau.iter().map(|r| r.q_u_hat_m3_s).sum::<f64>() / plateau.len() as f64;
    assert!(
        (mean_q_hat - mean_q).abs() < 0.05 * mean_q,
        "{mean_q_hat} vs {mean_q}"
    );
}

#[test]
fn extra_leakage_is_estimated_after_it_starts() {
    let (rows, _) = run_metrics("paper-leak", &[]);
    let mean = |from: f64, to: f64, f: fn(&TraceRow) -> f64| {
        let w: Vec<f64> = rows
            .iter()
            .filter(|r| (from..to).contains(&r.t_s))
            .map(f)
            .collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    // from 4.5 s on q_U carries 2·2e-12·Δp more, and q̂_U follows it
    let before = mean(4.3, 4.5, |r| r.q_u_true_m3_s);
    let after = mean(5.0, 5.2, |r| r.q_u_true_m3_s);
    let after_hat = mean(5.0, 5.2, |r| r.q_u_hat_m3_s);
    assert!(after - before > 4e-5, "{before} → {after}");
    assert!(
        (after_hat - after).abs() < 0.03 * after,
        "{after_hat} vs {after}"
    );
}

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let a = run_metrics("paper", &[]).0;
    let b = run_metrics("paper", &[]).0;
    let bits = |rows: &[TraceRow]| {
        rows.iter()
            .flat_map(|r| r.values().map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    let c = run_metrics("paper", &["sensors.seed=2"]).0;
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn rk4_and_dopri5_agree_on_paper() {
    let (rk4, m_rk4) = run_metrics("paper", &[]);
    let (dp5, m_dp5) = run_metrics("paper", &["integrator.method=dopri5"]);
    // the largest difference of a column `f` between the two runs
    let largest = |f: fn(&TraceRow) -> f64| {
        let differences = rk4.iter().zip(&dp5).map(|(a, b)| (f(a) - f(b)).abs());
        differences.fold(0.0, f64::max)
    };
    let max_dp = largest(|r| r.dp_bar);
    let max_w = largest(|r| r.omega_rad_s);
    // the loop closes through a quantising encoder, so tiny integration
    // differences may flip a count: agreement to far below the noise level
    assert!(max_dp < 0.01, "max |Δp_rk4 − Δp_dp5| = {max_dp} bar");
    assert!(max_w < 1e-3, "max |ω_rk4 − ω_dp5| = {max_w} rad/s");
    assert!((m_rk4.dp_err_max_bar - m_dp5.dp_err_max_bar).abs() < 0.01);
}

#[test]
fn reverse_driving_is_stable_with_the_same_gains() {
    let back = "{from_s=0.5,to_s=5.5,omega_rad_s=-120.0},{from_s=6.5,to_s=9.5,omega_rad_s=-40.0}";
    let (rows, m) = run_metrics("paper", &[&format!("reference.segments=[{back}]")]);
    assert!(all_finite(&rows));
    assert!(rows.last().unwrap().omega_rad_s < -39.0);
    assert!(
        m.omega_err_max_rad_s < 0.5 && m.dp_err_max_bar < 2.0,
        "{m:?}"
    );
}

/// The twice-as-heavy vehicle: nominal and truth (+10 %) twice as heavy.
const HEAVY: &str = "plant.vehicle_mass_kg=12000.0";

#[test]
fn twice_as_heavy_vehicle_is_re_timed_and_tracks_within_the_bound() {
    // as planned, the acceleration needs more than dp_max_bar = 400 bar:
    // without re-timing Δp_d is held at the limit and ω_M lags by 4.7 rad/s
    let (_, held) = run_metrics("paper", &[HEAVY, "reference.retime=false"]);
    assert!(held.omega_err_max_rad_s > 4.0, "{held:?}");
    assert_eq!(held.arrival_delay_s, 0.0);
    // re-timed: the errors against what the controller is asked to track
    let (rows, m) = run_metrics("paper", &[HEAVY]);
    assert!(all_finite(&rows));
    assert!(m.omega_err_max_rad_s <= 0.5, "{m:?}");
    // Δp (true) never beyond dp_max_bar and a small margin
    let dp_max = rows.iter().map(|r| r.dp_bar.abs()).fold(0.0, f64::max);
    assert!(dp_max <= 402.0, "{dp_max} bar");
    // 120 rad/s within 3 s of the plan (5.5 s): the reference and ω_M
    let first = |p: &dyn Fn(&TraceRow) -> bool| rows.iter().find(|r| p(r)).map(|r| r.t_s);
    let planned = first(&|r| r.omega_plan_rad_s >= 120.0).unwrap();
    assert!((planned - 5.5).abs() < 1e-9, "{planned}");
    let reference = first(&|r| r.omega_ref_rad_s >= 120.0).unwrap();
    let reached = first(&|r| r.omega_rad_s >= 119.5).unwrap();
    assert!(
        reference > planned && reference <= planned + 3.0,
        "{reference}"
    );
    assert!(reached <= planned + 3.0, "{reached}");
    // the delay only grows, and the metric is it at the plan's end (here:
    // the run ends first, so it is the delay at the end)
    assert!(rows
        .windows(2)
        .all(|w| w[1].reference_delay_s >= w[0].reference_delay_s));
    let end = rows.last().unwrap();
    assert!(end.t_s - end.reference_delay_s < 9.5);
    assert_eq!(m.arrival_delay_s, end.reference_delay_s);
    assert!(m.arrival_delay_s > 0.5 && m.arrival_delay_s < 3.0, "{m:?}");
    // a longer run gets there: the same delay
    let (_, long) = run_metrics("paper", &[HEAVY, "duration_s=12.0"]);
    assert!(
        (long.arrival_delay_s - m.arrival_delay_s).abs() < 1e-12,
        "{long:?}"
    );
}

#[test]
fn the_re_timed_references_derivatives_are_those_of_its_value() {
    let (rows, _) = run_metrics("paper", &[HEAVY]);
    let ts = rows[1].t_s - rows[0].t_s;
    let mut re_timed = 0;
    for w in rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        // each value grows by the trapezoid of its derivative (to the rule's
        // error: crates/hst-core/tests/it/governor.rs)
        let moved = |x: f64, y: f64, dx: f64, dy: f64| ((y - x) - 0.5 * ts * (dx + dy)).abs() / ts;
        let e = [
            moved(
                a.omega_ref_rad_s,
                b.omega_ref_rad_s,
                a.omega_ref_dot_rad_s2,
                b.omega_ref_dot_rad_s2,
            ),
            moved(
                a.omega_ref_dot_rad_s2,
                b.omega_ref_dot_rad_s2,
                a.omega_ref_ddot_rad_s3,
                b.omega_ref_ddot_rad_s3,
            ),
            moved(
                a.omega_ref_ddot_rad_s3,
                b.omega_ref_ddot_rad_s3,
                a.omega_ref_dddot_rad_s4,
                b.omega_ref_dddot_rad_s4,
            ),
        ];
        assert!(e[0] < 1e-4 && e[1] < 2e-3 && e[2] < 0.5, "{e:?} at {b:?}");
        if b.reference_delay_s > a.reference_delay_s {
            re_timed += 1;
        }
    }
    assert!(re_timed > 2000, "{re_timed} re-timed samples");
}

#[test]
fn a_plan_beyond_the_pumps_flow_is_re_timed_short_of_it() {
    // 200 rad/s needs more flow at u_Md than the pump has at 2000 rpm
    let fast = "reference.segments=[{from_s=0.5,to_s=5.5,omega_rad_s=200.0}]";
    let (_, held) = run_metrics("paper", &[fast, "reference.retime=false"]);
    assert!(held.omega_err_max_rad_s > 10.0, "{held:?}");
    let (rows, m) = run_metrics("paper", &[fast]);
    assert!(all_finite(&rows));
    assert!(m.omega_err_max_rad_s <= 0.5, "{m:?}");
    // the pump is never at its stop, and the reference stops below 170 rad/s
    let stroke = rows.iter().map(|r| r.alpha_p).fold(0.0, f64::max);
    assert!(stroke < 0.98, "{stroke}");
    let top = rows.iter().map(|r| r.omega_ref_rad_s).fold(0.0, f64::max);
    assert!(top > 150.0 && top < 170.0, "{top}");
    assert!(m.arrival_delay_s > 4.0, "{m:?}");
}

#[test]
fn re_timing_leaves_every_feasible_builtin_bit_for_bit() {
    for (name, sets) in [
        ("paper", &[][..]),
        ("paper-leak", &[]),
        ("nominal", &[]),
        ("paper-two-line", &[]),
        ("paper", &["controller.kind=pi-scheduled"]),
        ("paper", &["reference.segments=[{from_s=0.5,to_s=5.5,omega_rad_s=-120.0},{from_s=6.5,to_s=9.5,omega_rad_s=-40.0}]"]),
    ] {
        let off: Vec<&str> = sets.iter().copied().chain(["reference.retime=false"]).collect();
        let bits = |rows: Vec<TraceRow>| -> Vec<u64> {
            rows.iter().flat_map(|r| r.values().map(f64::to_bits)).collect()
        };
        let (on, m) = run_metrics(name, sets);
        assert_eq!(m.arrival_delay_s, 0.0, "{name} {sets:?}");
        assert!(on.iter().all(|r| r.omega_plan_rad_s.to_bits() == r.omega_ref_rad_s.to_bits()));
        assert!(bits(on) == bits(run_metrics(name, &off).0), "{name} {sets:?}");
    }
}

#[test]
fn two_millisecond_sample_time_is_stable_with_the_same_gains() {
    // the pump's switching gain covers the motor's mismatch at the worst
    // corner of the box (hst_core::smc), 1.5 |f_P2|/T̂_uM: at 2 ms that term
    // carries more of the motor's chattering into the pump (2.4 bar during
    // the braking at 7.3 s), within 3 bar
    let (rows, m) = run_metrics("paper", &["controller.sample_time_s=0.002"]);
    assert_eq!(rows.len(), 5_001);
    assert!(all_finite(&rows));
    assert!(
        m.omega_err_max_rad_s < 0.5 && m.dp_err_max_bar < 3.0,
        "{m:?}"
    );
}

#[test]
fn load_torque_step_is_rejected_by_the_observer() {
    let step = "{kind=\"load-torque-step\",at_s=3.0,torque_nm=30.0}";
    let (rows, m) = run_metrics("paper", &[&format!("disturbance=[{step}]")]);
    assert!(all_finite(&rows));
    assert!(m.omega_err_max_rad_s < 0.5, "{m:?}");
    // one second later τ̂_U has absorbed the extra 30 N·m
    let r = rows.iter().find(|r| r.t_s >= 4.0).unwrap();
    assert!((r.tau_u_hat_nm - r.tau_u_true_nm).abs() < 3.0, "{r:?}");
}

#[test]
fn tracking_observer_beats_encoder_differencing_in_closed_loop() {
    // the paper's front end: the speed estimator is its (the Kalman filter has its own)
    let paper = "controller.estimator=paper";
    let (_, observer) = run_metrics("paper", &[paper]);
    let (_, difference) = run_metrics(
        "paper",
        &[paper, "controller.speed_estimator.method=difference"],
    );
    assert!(
        difference.omega_err_rms_rad_s > 5.0 * observer.omega_err_rms_rad_s,
        "{difference:?} vs {observer:?}"
    );
    assert!(difference.chatter_u_m_per_s > 2.0 * observer.chatter_u_m_per_s);
}

#[test]
fn sign_switching_tracks_but_chatters_more_than_the_boundary_layer() {
    let (_, layer) = run_metrics("paper", &[]);
    let (rows, sign) = run_metrics("paper", &["controller.smc.switching=sign"]);
    assert!(all_finite(&rows));
    assert!(
        sign.omega_err_max_rad_s < 0.5 && sign.dp_err_max_bar < 2.0,
        "{sign:?}"
    );
    assert!(sign.chatter_u_p_per_s > layer.chatter_u_p_per_s);
}

#[test]
fn actuators_stay_within_their_stops() {
    // a hard start: the reference jumps to 170 rad/s in 1 s, not re-timed
    // (Δp_d held at its limit, the speed lags); the pump saturates
    let (rows, _) = run_metrics(
        "paper",
        &[
            "reference.segments=[{from_s=0.5,to_s=1.5,omega_rad_s=170.0}]",
            "reference.retime=false",
            "duration_s=4.0",
        ],
    );
    assert!(
        rows.iter().any(|r| r.u_p >= 1.0),
        "the pump must saturate in this test"
    );
    for r in &rows {
        assert!((-1.0..=1.0).contains(&r.alpha_p), "{r:?}");
        assert!((0.25..=1.0).contains(&r.alpha_m), "{r:?}");
    }
}

#[test]
fn open_loop_tables_are_sampled_and_held_through_the_first_order_lag() {
    let sc = scenario(
        "nominal",
        &[
            "controller.kind=open-loop",
            "controller.u_p=[[0.0, 0.0], [0.2, 0.0], [0.2001, 0.02]]",
            "controller.u_m=[[0.0, 0.8]]",
            "duration_s=1.0",
        ],
    );
    let (rows, _) = run(&sc).unwrap();
    // u_P is 0 up to 0.2 s and 0.02 from the first sample after 0.2001 s on
    let t0 = rows.iter().find(|r| r.u_p == 0.02).unwrap().t_s;
    assert!((t0 - 0.201).abs() < 1e-9, "{t0}");
    for r in rows.iter().filter(|r| r.t_s > t0) {
        let expect = 0.02 * (1.0 - (-(r.t_s - t0) / 0.1).exp());
        assert!(
            (r.alpha_p - expect).abs() < 1e-12,
            "t = {}: {} vs {expect}",
            r.t_s,
            r.alpha_p
        );
    }
}

#[test]
fn a_run_beyond_physics_stops_with_time_and_state() {
    // full pump stroke into a motor held by 10 kN·m: Δp climbs past the relief setting
    let sc = scenario(
        "nominal",
        &[
            "controller.kind=open-loop",
            "controller.u_p=[[0.0, 1.0]]",
            "controller.u_m=[[0.0, 0.25]]",
            "disturbance=[{kind=\"load-torque-step\",at_s=0.0,torque_nm=10000.0}]",
            "initial.alpha_m=0.25",
        ],
    );
    match run(&sc) {
        Err(e @ RunError::Diverged { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("t = ") && text.contains("Δp = ") && text.contains("relief"),
                "{text}"
            );
            let RunError::Diverged { t_s, dp_bar, .. } = e else {
                unreachable!()
            };
            assert!(t_s > 0.0 && t_s < 1.0 && dp_bar > 450.0);
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn pressure_priority_holds_the_motor_back_while_the_pump_is_at_its_stop() {
    // the corner of the paper box that left 2 bar: a heavier vehicle, a slow
    // pump and a fast motor; braking through Δp = 0 the motor's displacement
    // rises faster than the pump can follow
    let corner = [
        "truth.scale.vehicle_mass_kg=1.254",
        "truth.scale.pump_time_constant_s=1.481",
        "truth.scale.motor_time_constant_s=0.502",
        "truth.scale.internal_leakage_m3_per_s_pa=2.537",
    ];
    let with = |on: bool| {
        let flag = format!("controller.smc.pressure_priority={on}");
        let sets: Vec<&str> = corner.iter().copied().chain([flag.as_str()]).collect();
        run_metrics("paper", &sets)
    };
    let (rows, on) = with(true);
    let (_, off) = with(false);
    assert!(off.dp_err_max_bar > 10.0, "{off:?}");
    assert!(on.dp_err_max_bar < 0.3 * off.dp_err_max_bar, "{on:?}");
    assert!(on.omega_err_max_rad_s < 0.5, "{on:?}");
    assert!(
        rows.iter().any(|r| r.u_p >= 1.0),
        "the pump reaches its stop"
    );
    // where the pump never reaches its stop nothing changes, bit for bit
    let bits = |rows: Vec<TraceRow>| -> Vec<u64> {
        rows.iter()
            .flat_map(|r| r.values().map(f64::to_bits))
            .collect()
    };
    let (calm, _) = run_metrics("nominal", &["controller.smc.pressure_priority=true"]);
    assert!(calm.iter().all(|r| r.u_p.abs() < 1.0));
    assert!(
        bits(calm) == bits(run_metrics("nominal", &["controller.smc.pressure_priority=false"]).0)
    );
}

#[test]
fn the_pressure_references_rate_is_the_rate_of_the_reference_it_tracks() {
    // Δp_d(t_{k+1}) − Δp_d(t_k) against the trapezoid of Δṗ_d: with the
    // critically damped torque filter (its derivatives in Δṗ_d) they agree;
    // the first-order filter's Δṗ_d neglects τ̂̇_U (eq. 44) and is off by
    // tens of bar/s on `paper`
    let mismatch = |filter: &str| {
        let (rows, _) = run_metrics(
            "paper",
            &[&format!(
                "controller.pressure_reference.torque_filter={filter}"
            )],
        );
        let ts = rows[1].t_s - rows[0].t_s;
        rows.windows(2)
            .filter(|w| w[0].t_s >= 0.5)
            .map(|w| {
                ((w[1].dp_ref_bar - w[0].dp_ref_bar) / ts
                    - 0.5 * (w[0].dp_ref_dot_bar_s + w[1].dp_ref_dot_bar_s))
                    .abs()
            })
            .fold(0.0, f64::max)
    };
    let consistent = mismatch("critically-damped");
    let neglected = mismatch("first-order");
    assert!(consistent < 0.05, "{consistent} bar/s");
    assert!(neglected > 30.0, "{neglected} bar/s");
}

/// hst's controller ([`ScenarioController`]: the plan re-timed by the
/// governor where the scenario says so) closed around [`PlantStepper`] as a
/// caller would close them, one sample at a time: the rows the runner
/// gives, bit for bit.
fn stepped_rows(sc: &hst_scenario::Scenario) -> Vec<[f64; 6]> {
    use hst_sim::controller::{ScenarioController, Tracked};
    use hst_sim::plant::PlantStepper;

    let mut controller = ScenarioController::new(sc).unwrap();
    let segments = sc.reference.core_segments();
    let plan = sc.reference.plan(&segments).unwrap();
    let tables = sc.controller.input_tables().unwrap();
    let (mut plant, mut reading) = PlantStepper::new(sc).unwrap();
    let mut rows = Vec::new();
    for k in 0..=sc.sample_intervals() {
        let t = k as f64 * plant.sample_time_s();
        assert_eq!(reading.t_s, t);
        let step = controller.step(t, &reading.measurements, Tracked::Plan(&plan), tables);
        let y = reading.outputs;
        rows.push([
            t,
            y.omega_m_rad_s,
            y.dp_pa() * 1e-5,
            reading.alpha_p,
            step.u_p,
            step.u_m,
        ]);
        if k < sc.sample_intervals() {
            reading = plant
                .step(step.u_p, step.u_m, plant.sample_time_s())
                .unwrap();
        }
    }
    rows
}

/// Scenarios the stepped plant and the stepped loop are run on: each
/// model, a leak, a sensor fault, the adaptive integrator, open loop.
fn stepped_cases() -> Vec<(&'static str, Vec<&'static str>)> {
    let open_loop = |duration, u_m| {
        let u_p = "controller.u_p=[[0.0, 0.0], [0.5, 0.1]]";
        vec![duration, "controller.kind=\"open-loop\"", u_p, u_m]
    };
    let dropout = "fault=[{kind=\"sensor-dropout\",sensor=\"encoder\",at_s=1.0}]";
    vec![
        ("paper", vec![]),
        ("paper", vec!["duration_s=3.0"]),
        ("paper-two-line", vec!["duration_s=1.0"]),
        ("paper-leak", vec!["duration_s=5.0"]),
        ("paper-leak", vec!["duration_s=6.0"]),
        ("paper", vec!["duration_s=2.0", dropout]),
        (
            "paper",
            vec!["integrator.method=\"dopri5\"", "duration_s=1.0"],
        ),
        (
            "nominal",
            open_loop("duration_s=1.0", "controller.u_m=[[0.0, 1.0], [0.8, 0.9]]"),
        ),
        (
            "nominal",
            open_loop("duration_s=0.8", "controller.u_m=[[0.0, 1.0]]"),
        ),
    ]
}

#[test]
fn the_stepped_plant_under_hsts_controller_is_the_run_bit_for_bit() {
    for (name, sets) in stepped_cases() {
        let sc = scenario(name, &sets);
        let stepped = stepped_rows(&sc);
        let (rows, _) = run(&sc).unwrap();
        assert_eq!(rows.len(), stepped.len(), "{name} {sets:?}");
        for (r, s) in rows.iter().zip(&stepped) {
            let want = [r.t_s, r.omega_rad_s, r.dp_bar, r.alpha_p, r.u_p, r.u_m];
            assert_eq!(
                want.map(f64::to_bits),
                s.map(f64::to_bits),
                "{name} {sets:?} at {}",
                r.t_s
            );
        }
    }
}

#[test]
fn the_stepped_closed_loop_gives_every_column_of_the_run_bit_for_bit() {
    for (name, sets) in stepped_cases() {
        hst_testkit::common::assert_the_stepped_loop_is_the_run(
            &scenario(name, &sets),
            &format!("{name} {sets:?}"),
        );
    }
}
