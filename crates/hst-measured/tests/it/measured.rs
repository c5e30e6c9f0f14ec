//! Measured data in: logs of a rig that is not hst (`rig/`: its own
//! equations, integrator, sampling and sensors) replayed through a
//! scenario's plant and fitted.

use hst_testkit::common::write_file;
use hst_testkit::rig;

use hst_measured::channels::{Channel, ENCODER_WINDOW_ROWS};
use hst_measured::fit::{fit, fit_cancellable, FitError, FitSpec, FittedParam};
use hst_measured::log::LogReader;
use hst_measured::plant::{Drive, LogPlant, LogSimulator};
use hst_measured::replay::{replay, scan, LogSpec, ReplayReport, Window};
use hst_scenario::{Scenario, ScenarioSource};
use rig::{Logging, Machine};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The rig's log of `machine` under `logging`, written to `dir/rig.csv`.
fn write_log(dir: &Path, machine: &Machine, logging: &Logging) -> PathBuf {
    let (csv, _) = rig::log(machine, logging);
    write_file(dir, "rig.csv", &csv)
}

/// The default logging with the noise of `seed`.
fn seeded(seed: u64) -> Logging {
    Logging {
        seed,
        ..Logging::default()
    }
}

/// The default logging, for `duration_s`.
fn lasting(duration_s: f64) -> Logging {
    Logging {
        duration_s,
        ..Logging::default()
    }
}

fn nominal(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::builtin("nominal", &sets).unwrap().unwrap()
}

fn replayed(log: &Path, scenario: &Scenario, drive: Option<Drive>) -> ReplayReport {
    let spec = LogSpec {
        log,
        scenario,
        drive,
        window: Window::default(),
    };
    let s = scan(&spec).unwrap();
    replay(&spec, &s, |_| {}).unwrap()
}

fn nrmse(report: &ReplayReport, channel: Channel) -> f64 {
    report
        .channels
        .iter()
        .find(|(c, _)| *c == channel)
        .and_then(|(_, s)| s.nrmse())
        .unwrap_or_else(|| panic!("no {}", channel.name()))
}

#[test]
fn a_log_of_the_same_machine_replays_to_within_its_noise() {
    let dir = tempfile::tempdir().unwrap();
    let machine = Machine::reference();
    for (label, logging) in [
        ("1 kHz, encoder, both lines", Logging::default()),
        (
            "2 ms with 40 % jitter, speed and dp logged",
            Logging {
                interval_s: 2e-3,
                jitter: 0.4,
                encoder: false,
                dp_only: true,
                seed: 7,
                ..Logging::default()
            },
        ),
    ] {
        let log = write_log(dir.path(), &machine, &logging);
        for drive in [Drive::Angles, Drive::Commands] {
            let r = replayed(&log, &nominal(&[]), Some(drive));
            let (dp, w) = (nrmse(&r, Channel::Dp), nrmse(&r, Channel::Omega));
            eprintln!("{label}, {}: NRMSE dp {dp:.4}, omega {w:.4}", drive.name());
            assert!(dp < 0.05 && w < 0.05, "{label}, {}: {dp} {w}", drive.name());
        }
    }
}

#[test]
fn the_rig_and_the_plant_agree_exactly_at_the_truth() {
    // a noise-free log with the speed logged, the plant at the machine's
    // values from the rig's own first row (at rest, exact): what is left
    // is the two integrators' error and the log's 4 and 6 decimals (a fit
    // whose standard errors are 10⁻⁴ of the values sees a mismatch of
    // 10⁻³ bar: the rig's commands once were rounded only in the log)
    let dir = tempfile::tempdir().unwrap();
    let machine = different_machine();
    let (csv, truth) = rig::log(
        &machine,
        &Logging {
            pressure_noise_bar: 0.0,
            angle_noise: 0.0,
            encoder: false,
            ..Logging::default()
        },
    );
    let path = dir.path().join("rig.csv");
    std::fs::write(&path, csv).unwrap();
    let sets: Vec<String> = five_keys(&machine)
        .iter()
        .map(|(k, v)| format!("{k}={v:e}"))
        .collect();
    let scenario = Scenario::builtin("nominal", &sets).unwrap().unwrap();
    let mut reader = LogReader::open(&path).unwrap();
    let mut rows = Vec::new();
    while let Some(r) = reader.next_row().unwrap() {
        rows.push(r);
    }
    assert_eq!(rows.len(), truth.len());
    let mut sim = LogSimulator::new(&LogPlant::of(&scenario), Drive::Commands, &rows[0]);
    let (mut dp, mut omega, mut angle) = (0.0f64, 0.0f64, 0.0f64);
    for (k, pair) in rows.windows(2).enumerate() {
        let y = sim.advance(&pair[0], &pair[1]).unwrap();
        let (dp_bar, omega_rad_s) = truth[k + 1];
        dp = dp.max((y.dp_pa() * 1e-5 - dp_bar).abs());
        omega = omega.max((y.omega_m_rad_s - omega_rad_s).abs());
        angle = angle
            .max((y.alpha_p - pair[1].alpha_p).abs())
            .max((y.alpha_m - pair[1].alpha_m).abs());
    }
    eprintln!("largest differences: Δp {dp:.2e} bar, ω_M {omega:.2e} rad/s, angles {angle:.2e}");
    assert!(dp < 1e-6 && omega < 1e-6, "Δp {dp} bar, ω_M {omega} rad/s");
    // the angles as logged, to 6 decimals
    assert!(angle < 1e-6, "{angle}");
}

/// A machine whose parameters differ from the reference vehicle by up to
/// ±40 %.
fn different_machine() -> Machine {
    Machine {
        mass_kg: 6000.0 * 1.35,
        internal_leakage: 1.5e-12 * 0.65,
        bulk_modulus_bar: 10000.0 * 1.25,
        pump_time_constant_s: 0.1 * 0.7,
        motor_time_constant_s: 0.1 * 1.3,
        ..Machine::reference()
    }
}

/// The five keys a rig log identifies with the commands driving, and
/// `machine`'s true values of them.
fn five_keys(machine: &Machine) -> [(&'static str, f64); 5] {
    [
        ("plant.vehicle_mass_kg", machine.mass_kg),
        (
            "plant.internal_leakage_m3_per_s_pa",
            machine.internal_leakage,
        ),
        ("plant.bulk_modulus_bar", machine.bulk_modulus_bar),
        ("plant.pump_time_constant_s", machine.pump_time_constant_s),
        ("plant.motor_time_constant_s", machine.motor_time_constant_s),
    ]
}

/// `keys` as `--params` takes them.
fn params_of(keys: &[(&str, f64)]) -> String {
    keys.iter().map(|k| k.0).collect::<Vec<_>>().join(",")
}

/// Each fitted parameter against its truth: printed, within 10 % (asserted),
/// and how far outside its 95 % interval the truth lies, in half-widths of
/// the interval (`None`: inside).
fn recovered(label: &str, params: &[FittedParam], truth: &[(&str, f64)]) -> Vec<Option<f64>> {
    params
        .iter()
        .zip(truth)
        .map(|(p, &(key, true_value))| {
            assert_eq!(p.param.key, key);
            let (lo, hi) = p.interval_95;
            eprintln!(
                "{label} {key}: {:.5e} (true {true_value:.5e}, start {:.5e}) 95 % [{lo:.5e}, {hi:.5e}] {:?}",
                p.value, p.param.start, p.warnings
            );
            assert!(
                (p.value / true_value - 1.0).abs() < 0.10,
                "{label}, {key}: {} against {true_value}",
                p.value
            );
            (!(lo <= true_value && true_value <= hi)).then(|| {
                let half = (hi / lo).ln() / 2.0;
                ((true_value / p.value).ln().abs() - half) / half
            })
        })
        .collect()
}

/// [`recovered`], every truth inside its interval.
fn all_recovered(label: &str, params: &[FittedParam], truth: &[(&str, f64)]) {
    let misses = recovered(label, params, truth);
    assert!(
        misses.iter().all(Option::is_none),
        "{label}: outside by {misses:?} half-widths"
    );
}

fn fit_spec(log: &Path, params: &str, drive: Option<Drive>) -> FitSpec {
    FitSpec {
        source: ScenarioSource::builtin("nominal").unwrap().unwrap(),
        overrides: Vec::new(),
        log: log.to_path_buf(),
        drive,
        window: Window::default(),
        params: vec![params.to_string()],
        segments: 1,
    }
}

#[test]
fn a_fit_recovers_the_machine_within_its_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let machine = different_machine();
    let truth = five_keys(&machine);
    for seed in [1, 2] {
        let log = write_log(dir.path(), &machine, &seeded(seed));
        let keys = params_of(&truth);
        let started = std::time::Instant::now();
        let report = fit(&fit_spec(&log, &keys, Some(Drive::Commands)), &|_, _| {}).unwrap();
        eprintln!(
            "seed {seed}: {} simulations, {:.1} s, lag {} rows, {}; NRMSE {:?} -> {:?}",
            report.simulations,
            started.elapsed().as_secs_f64(),
            report.lag_rows,
            report.termination,
            report.nrmse_before,
            report.nrmse_after
        );
        all_recovered(&format!("seed {seed}"), &report.params, &truth);
        for p in &report.params {
            assert!(p.warnings.is_empty(), "{}: {:?}", p.param.key, p.warnings);
        }
    }
}

#[test]
fn a_fit_on_another_grid_with_the_angles_and_a_swinging_engine() {
    // 2 ms rows with 40 % jitter, Δp and the speed logged, the engine's speed
    // swinging by ±150 rpm and logged, the measured angles driving
    let dir = tempfile::tempdir().unwrap();
    let machine = different_machine();
    let log = write_log(
        dir.path(),
        &machine,
        &Logging {
            interval_s: 2e-3,
            jitter: 0.4,
            dp_only: true,
            encoder: false,
            pump_speed_swing_rpm: 150.0,
            seed: 3,
            ..Logging::default()
        },
    );
    let truth = &five_keys(&machine)[..3];
    let keys = params_of(truth);
    let report = fit(&fit_spec(&log, &keys, None), &|_, _| {}).unwrap();
    assert_eq!(report.scan.drive, Drive::Angles);
    all_recovered("2 ms grid", &report.params, truth);
}

#[test]
fn multiple_shooting_follows_where_single_shooting_fails() {
    // a start at 30 t: simulated from the first row alone the plant passes
    // 450 bar within 1.3 s; in 12 segments it converges to the truth
    let dir = tempfile::tempdir().unwrap();
    let machine = different_machine();
    let log = write_log(dir.path(), &machine, &Logging::default());
    let truth = &five_keys(&machine)[..3];
    let mut spec = fit_spec(&log, &params_of(truth), None);
    spec.overrides = vec!["plant.vehicle_mass_kg=30000".into()];
    let e = fit(&spec, &|_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("does not replay the log") && e.contains("multiple shooting"),
        "{e}"
    );
    spec.segments = 12;
    let report = fit(&spec, &|_, _| {}).unwrap();
    all_recovered("12 segments", &report.params, truth);
    // too many segments for the log
    spec.segments = 1000;
    let e = fit(&spec, &|_, _| {}).unwrap_err();
    assert!(
        matches!(&e, FitError::Segments(s) if s.segments == 1000 && s.most < 1000),
        "{e}"
    );
    let e = e.to_string();
    assert!(
        e.starts_with("1000 shooting segments: between 1 (single shooting) and"),
        "{e}"
    );
}

/// A fit of mass and bulk modulus on a 4 s log of the different machine
/// written into `dir`.
fn short_fit(dir: &Path) -> FitSpec {
    let log = write_log(dir, &different_machine(), &lasting(4.0));
    fit_spec(&log, "plant.vehicle_mass_kg,plant.bulk_modulus_bar", None)
}

#[test]
fn a_fit_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let spec = short_fit(dir.path());
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| fit(&spec, &|_, _| {})).unwrap();
    let two = pool(2).install(|| fit(&spec, &|_, _| {})).unwrap();
    assert_eq!(one.params, two.params);
    assert_eq!(one.simulations, two.simulations);
}

#[test]
fn a_cancelled_fit_stops_at_once_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let spec = short_fit(dir.path());
    let whole = fit(&spec, &|_, _| {}).unwrap();
    // never set: the fit itself
    let flag = AtomicBool::new(false);
    let same = fit_cancellable(&spec, &|_, _| {}, &flag).unwrap();
    assert_eq!(same.params, whole.params);
    // set after the first evaluation of the search: no further one
    let evaluations = AtomicUsize::new(0);
    let cancelled = fit_cancellable(
        &spec,
        &|_, _| {
            evaluations.fetch_add(1, Ordering::Relaxed);
            flag.store(true, Ordering::Relaxed);
        },
        &flag,
    );
    assert!(
        matches!(cancelled, Err(FitError::Cancelled)),
        "{cancelled:?}"
    );
    assert_eq!(evaluations.load(Ordering::Relaxed), 1);
    assert!(whole.simulations > 10, "{}", whole.simulations);
}

#[test]
fn a_log_that_cannot_tell_a_parameter_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path(), &different_machine(), &Logging::default());
    // the gearbox's and the axle's inertia enter only through J_V
    let report = fit(
        &fit_spec(
            &log,
            "plant.gearbox_inertia_kg_m2,plant.axle_inertia_kg_m2",
            None,
        ),
        &|_, _| {},
    )
    .unwrap();
    for p in &report.params {
        eprintln!("{}: {:?}", p.param.key, p.warnings);
        assert!(!p.warnings.is_empty(), "{}: no warning", p.param.key);
    }
    // driven by the measured angles, the servos' time constants do not act
    let report = fit(
        &fit_spec(&log, "plant.pump_time_constant_s", Some(Drive::Angles)),
        &|_, _| {},
    )
    .unwrap();
    eprintln!("{:?}", report.params[0].warnings);
    assert!(report.params[0].warnings[0].contains("not identifiable"));
}

#[test]
fn bad_parameters_and_logs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path(), &Machine::reference(), &lasting(0.5));
    for (params, want) in [
        ("controller.smc.lambda_p_per_s", "a numeric [plant] key"),
        ("plant.no_such_key", "no such numeric key"),
        ("plant.vehicle_mass_kg=9000:1000", "bounds are `LO:HI`"),
        (
            "plant.vehicle_mass_kg=7000:9000",
            "must lie strictly within",
        ),
        ("plant.vehicle_mass_kg,plant.vehicle_mass_kg", "named twice"),
        (
            "plant.entrained_air_fraction",
            "a fit starts from a positive value",
        ),
    ] {
        let e = fit(&fit_spec(&log, params, None), &|_, _| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{params}: {e}");
    }
    let scenario = nominal(&[]);
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "t_s,u_p,u_m,dp_bar,omega_m_rad_s\n0,0,1,0,0\n0.001,0,1,x,0\n",
    )
    .unwrap();
    let e = scan(&LogSpec {
        log: &bad,
        scenario: &scenario,
        drive: None,
        window: Window::default(),
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bad.csv, line 3, column `dp_bar`: `x` is not a number"),
        "{e}"
    );
    let e = scan(&LogSpec {
        log: &log,
        scenario: &scenario,
        drive: Some(Drive::Angles),
        window: Window {
            from_s: 0.2,
            to_s: 0.2,
        },
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("1 row(s) in the window [0.2, 0.2] s"), "{e}");
}

#[test]
fn machines_drawn_from_the_40_percent_box_are_recovered() {
    // twenty machines, each parameter drawn within ±40 % of the reference
    // (a fixed-seed generator), logs with their own seeds: 100 intervals
    // (`cargo run --release --example fit_coverage -- N` draws the same
    // machines, these the first twenty, and measures more). Every estimate
    // within 10 %. Every Newey–West lag the encoder's own (its difference
    // quotient is the rig's only correlated noise): an unfitted initial
    // angle, or the smooth part the estimate's error leaves in a channel,
    // once took it to 1200 rows, where the intervals claim too much. A
    // 95 % interval misses the truth one time in twenty by its nature, and
    // a machine's five estimates are correlated, so that the misses come
    // together (these twenty: 90 of 100 held when this was written; 94.6 %
    // of 480 over the first hundred machines): at least 88 must hold, and a
    // miss be by at most one more half-width
    let dir = tempfile::tempdir().unwrap();
    let (mut inside, mut intervals) = (0, 0);
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut draw = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        0.6 + 0.8 * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    for case in 0..20 {
        let r = Machine::reference();
        let machine = Machine {
            mass_kg: r.mass_kg * draw(),
            internal_leakage: r.internal_leakage * draw(),
            bulk_modulus_bar: r.bulk_modulus_bar * draw(),
            pump_time_constant_s: r.pump_time_constant_s * draw(),
            motor_time_constant_s: r.motor_time_constant_s * draw(),
            ..r
        };
        let log = write_log(dir.path(), &machine, &seeded(10 + case));
        let truth = five_keys(&machine);
        let keys = params_of(&truth);
        let report = fit(&fit_spec(&log, &keys, Some(Drive::Commands)), &|_, _| {})
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        assert!(
            report.warnings.is_empty(),
            "case {case}: {:?}",
            report.warnings
        );
        assert!(
            report.lag_rows <= 2 * ENCODER_WINDOW_ROWS,
            "case {case}: lag {} rows",
            report.lag_rows
        );
        for miss in recovered(&format!("case {case}"), &report.params, &truth) {
            intervals += 1;
            match miss {
                None => inside += 1,
                Some(beyond) => assert!(beyond < 1.0, "case {case}: {beyond} half-widths beyond"),
            }
        }
    }
    eprintln!("{inside} of {intervals} intervals hold the truth");
    assert!(inside >= 88, "{inside} of {intervals}");
}

#[test]
fn a_fit_whose_plant_leaves_the_model_says_so() {
    // this log reaches 456 bar, beyond the 450 bar relief setting that the
    // control-oriented model has no valve for: the fit cannot follow it
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path(), &different_machine(), &seeded(100));
    let spec = fit_spec(
        &log,
        &params_of(&five_keys(&different_machine())),
        Some(Drive::Commands),
    );
    match fit(&spec, &|_, _| {}) {
        Ok(report) => {
            eprintln!("{:?}", report.warnings);
            assert!(
                report.warnings[0].contains("does not follow the log"),
                "{:?}",
                report.warnings
            );
        }
        Err(e) => assert!(e.to_string().contains("relief"), "{e}"),
    }
}

#[test]
fn a_log_replays_through_the_two_line_plant_and_a_governed_engine() {
    // the rig is the control-oriented model: the two-line plant (tan/sin
    // displacements, charge circuit) replays it, worse but to the end
    let dir = tempfile::tempdir().unwrap();
    let log = write_log(dir.path(), &Machine::reference(), &Logging::default());
    let same = replayed(&log, &nominal(&[]), None);
    for scenario in [
        nominal(&["plant.model=two-line"]),
        Scenario::builtin("paper-two-line", &[]).unwrap().unwrap(),
    ] {
        let r = replayed(&log, &scenario, None);
        let (dp, w) = (nrmse(&r, Channel::Dp), nrmse(&r, Channel::Omega));
        assert!(dp.is_finite() && w.is_finite());
        assert!(dp > nrmse(&same, Channel::Dp), "{dp}");
        // every row compared: the replay got to the end
        assert_eq!(r.channels[0].1.rows, r.scan.rows);
    }
}
