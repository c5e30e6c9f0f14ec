//! The driving functions on the built-in working cycles (`short-loading-cycle`,
//! `shuttle`, `hill-hold`) and on variants the built-ins do not show:
//! heavier piles, weaker engines, other grades, seeds and pedal patterns.
//! Each check can fail: the engine stalls without anti-stall, the
//! vehicle rolls back on a grade without the observer's hold.

use hst_scenario::{ControllerKind, Scenario, ScenarioSource};
use hst_sim::metrics::{metrics_of_run, Metrics};
use hst_sim::trace::TraceRow;
use hst_testkit::common::{run_metrics, run_rows, scenario};

/// The relief setting of the reference vehicle, bar.
const RELIEF_BAR: f64 = 450.0;

/// A run of the built-in `name` with overrides: rows and metrics; the
/// controller must not have faulted.
fn clean_run(name: &str, sets: &[&str]) -> (Vec<TraceRow>, Metrics) {
    let (rows, m) = run_metrics(name, sets);
    let faulted = rows.iter().find(|r| r.fault != 0.0);
    assert!(
        faulted.is_none(),
        "{name} {sets:?}: the controller faulted at {:?} s",
        faulted.map(|r| r.t_s)
    );
    (rows, m)
}

/// The vehicle's travel at each row from the true speed, m.
fn travel_m(rows: &[TraceRow]) -> Vec<f64> {
    let mut x = 0.0;
    let mut prev_t = rows[0].t_s;
    rows.iter()
        .map(|r| {
            x += r.vehicle_speed_km_h / 3.6 * (r.t_s - prev_t);
            prev_t = r.t_s;
            x
        })
        .collect()
}

#[test]
fn the_loading_cycle_runs_its_phases_within_the_limits() {
    let (rows, m) = clean_run("short-loading-cycle", &[]);
    let x = travel_m(&rows);
    let at = |t: f64| (t * 1000.0).round() as usize;
    // phase 1 and 2: into the pile (at 8 m), and some way in
    let deepest = x[..at(10.5)].iter().copied().fold(f64::MIN, f64::max);
    assert!(deepest > 8.5 && deepest < 12.0, "{deepest} m");
    // phase 3: reversed out; phase 4: the truck short of the pile
    let truck = x[at(21.0)..at(23.0)]
        .iter()
        .copied()
        .fold(f64::MIN, f64::max);
    assert!(truck > 4.0 && truck < 8.0, "the truck at {truck} m");
    // phase 5: back near the start, at rest at the end
    assert!(x[x.len() - 1] < 4.0, "{} m", x[x.len() - 1]);
    assert!(rows[rows.len() - 1].vehicle_speed_km_h.abs() < 0.1);
    assert!(!m.stalled);
    assert!(
        m.engine_speed_min_rpm > 1500.0,
        "{}",
        m.engine_speed_min_rpm
    );
    assert!(m.dp_peak_bar < RELIEF_BAR, "{} bar", m.dp_peak_bar);
    assert!(
        m.cycle_time_s > 25.0 && m.cycle_time_s < 29.0,
        "{}",
        m.cycle_time_s
    );
    assert!(m.vehicle_speed_max_km_h < 8.5);
    assert!(m.engine_energy_kj > 100.0 && m.engine_energy_kj < 1000.0);
    // the pedal's demand reaches the reference: 0.7 is 7.9 km/h
    assert!((m.vehicle_speed_max_km_h - 7.92).abs() < 0.1);
}

/// The cycle's load on an engine of `torque_nm` flat full-load torque,
/// with a pile of `pile.0` N/m at most `pile.1` N and the working
/// hydraulics' 140 N·m while the bucket loads, with and without
/// anti-stall.
fn weak_engine(torque_nm: f64, pile: (f64, f64), anti_stall: bool) -> Metrics {
    let sets = [
        format!("engine.full_load_torque=[[800.0,{torque_nm:?}],[2200.0,{torque_nm:?}]]"),
        format!("operator.anti_stall={anti_stall}"),
        format!(
            "disturbance=[{{kind=\"pile\",at_m=8.0,stiffness_n_per_m={:?},max_force_n={:?}}},\
             {{kind=\"hydraulics\",at_s=7.0,until_s=11.0,torque_nm=140.0}}]",
            pile.0, pile.1
        ),
    ];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let sc = scenario("short-loading-cycle", &sets);
    let rows = run_rows(&sc, &format!("{sets:?}"));
    if anti_stall {
        assert!(rows.iter().all(|r| r.fault == 0.0), "{sets:?}: a fault");
    }
    metrics_of_run(&rows, &sc)
}

#[test]
fn anti_stall_keeps_the_engine_running_in_the_pile_where_it_stalls_without() {
    // the operator's stall threshold (`operator.stall_speed_rpm`, default)
    let threshold_rpm = 1100.0;
    // the built-in pile, a heavier and stiffer one, and a weaker engine
    for (torque, pile) in [
        (150.0, (60_000.0, 18_000.0)),
        (145.0, (30_000.0, 18_000.0)),
        (140.0, (60_000.0, 18_000.0)),
    ] {
        let with = weak_engine(torque, pile, true);
        assert!(
            !with.stalled && with.engine_speed_min_rpm > threshold_rpm,
            "{torque} N·m, {pile:?}: {} rpm with anti-stall",
            with.engine_speed_min_rpm
        );
        let without = weak_engine(torque, pile, false);
        assert!(
            without.stalled,
            "{torque} N·m, {pile:?}: {} rpm without anti-stall",
            without.engine_speed_min_rpm
        );
    }
}

#[test]
fn a_shuttle_at_full_speed_on_the_uncertain_plant_stays_below_relief() {
    for seed in ["1", "7"] {
        let set = format!("sensors.seed={seed}");
        let (rows, m) = clean_run("shuttle", &[&set]);
        assert!(m.dp_peak_bar < RELIEF_BAR - 20.0, "{}", m.dp_peak_bar);
        assert!((m.vehicle_speed_max_km_h - 14.0).abs() < 0.1);
        let at = |t: f64| &rows[(t * 1000.0).round() as usize];
        assert!((at(7.9).vehicle_speed_km_h - 14.0).abs() < 0.1);
        assert!((at(16.0).vehicle_speed_km_h + 14.0).abs() < 0.1);
        // through zero once, with the reference's jerk bounded
        let k = 2.5 * 10.0 / 0.6;
        let jerk = rows
            .iter()
            .map(|r| (r.omega_ref_ddot_rad_s3 / k).abs())
            .fold(0.0, f64::max);
        assert!(jerk < 5.0, "{jerk} m/s³");
        let crossings = rows
            .windows(2)
            .filter(|w| w[0].vehicle_speed_km_h > 0.0 && w[1].vehicle_speed_km_h <= 0.0)
            .count();
        assert_eq!(crossings, 1, "seed {seed}");
    }
}

/// The longest travel while the reference rests, from where the vehicle
/// was when it came to rest, over `rows` from `from_s` on, m.
fn creep_from(rows: &[TraceRow], from_s: f64) -> f64 {
    let x = travel_m(rows);
    let mut start = None;
    let mut worst: f64 = 0.0;
    for (r, xi) in rows.iter().zip(&x) {
        if r.t_s < from_s {
            continue;
        }
        if r.omega_ref_rad_s.abs() <= 1e-3 {
            let s = *start.get_or_insert(*xi);
            worst = worst.max((xi - s).abs());
        } else {
            start = None;
        }
    }
    worst
}

#[test]
fn the_drive_holds_the_vehicle_on_a_grade_without_a_brake() {
    // The documented bounds: from an unpressurised start on the grade the
    // vehicle rolls back at most 8 cm; after a stop it creeps at most 1 cm.
    for (grade, seed) in [(15.0, 1), (10.0, 2), (20.0, 3), (-15.0, 1)] {
        let sets = [
            format!("disturbance=[{{kind=\"grade\",at_s=0.0,grade_percent={grade:?}}}]"),
            format!("sensors.seed={seed}"),
        ];
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let (rows, m) = clean_run("hill-hold", &sets);
        let after_stop = creep_from(&rows, 8.0);
        assert!(
            after_stop < 0.01,
            "{grade} %: {after_stop} m after the stop"
        );
        assert!(m.hold_creep_m < 0.08, "{grade} %: {} m", m.hold_creep_m);
        assert!(m.hold_creep_m >= after_stop);
        // it did drive up (or down) the grade in between
        let x = travel_m(&rows);
        assert!(x[x.len() - 1] > 2.0, "{grade} %: {} m", x[x.len() - 1]);
    }
    // the check can fail: without the observer's disturbance compensation
    // the same hold rolls back far more
    let (_, m) = run_metrics("hill-hold", &["controller.kind=\"smc\""]);
    assert!(m.hold_creep_m > 0.08, "{} m", m.hold_creep_m);
}

#[test]
fn other_pedal_patterns_stay_within_the_speed_limit_and_the_cap() {
    // a nervous operator: pedal pumping, a shuttle without release,
    // inching while moving, on the cycle's plant and loads
    let op = "operator={pedal=[[0.0,0.0],[1.0,1.0],[2.0,0.3],[3.0,1.0],[4.0,0.0],[5.0,1.0],\
              [12.0,1.0],[12.5,0.5]], direction=[[0.0,1.0],[6.0,-1.0],[9.0,1.0]], \
              inching=[[0.0,0.0],[10.0,0.0],[10.5,1.0],[11.0,1.0],[11.5,0.0]], max_speed_km_h=10.0}";
    let (rows, m) = clean_run("short-loading-cycle", &[op, "duration_s=15.0"]);
    assert!(
        m.vehicle_speed_max_km_h <= 10.0 + 0.05,
        "{}",
        m.vehicle_speed_max_km_h
    );
    assert!(m.dp_peak_bar < RELIEF_BAR);
    // full inching: the cap at inching_dp_bar (50) and the speed demand 0
    let r = &rows[11_000];
    assert!((r.dp_cap_bar - 50.0).abs() < 1e-9, "{}", r.dp_cap_bar);
    assert!(r.dp_ref_bar.abs() <= 50.0 + 1e-9);
}

/// The cycle under `pi-scheduled` with its shipped gains and `sets`.
fn pi_cycle(sets: &[&str]) -> (Vec<TraceRow>, Scenario) {
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = ScenarioSource::builtin("short-loading-cycle")
        .unwrap()
        .and_then(|s| s.with_tuned_gains(ControllerKind::PiScheduled))
        .and_then(|s| s.build(&owned))
        .unwrap_or_else(|e| panic!("{e}"));
    (run_rows(&sc, "pi-scheduled"), sc)
}

#[test]
fn pi_scheduled_runs_the_same_cycle_through_the_same_driving_functions() {
    // At the pile the PI law's pressure rises so fast that the lumped
    // model's flow balance is off by over 100 l/min: the supervision's
    // plausibility check (80 l/min in this cycle) takes it for a leak.
    let (rows, _) = pi_cycle(&[]);
    let fault = rows.iter().find(|r| r.fault != 0.0).expect("no fault");
    assert_eq!(fault.fault, 64.0, "the model check");
    assert!(fault.t_s > 6.5 && fault.t_s < 7.5, "{}", fault.t_s);
    // with the check at 200 l/min it runs the cycle
    let (rows, sc) = pi_cycle(&["controller.supervision.leakage_max_l_min=200.0"]);
    assert!(rows.iter().all(|r| r.fault == 0.0));
    let m = metrics_of_run(&rows, &sc);
    assert!(!m.stalled);
    assert!(m.cycle_time_s > 25.0 && m.cycle_time_s < 29.0);
    // the same operator, the same pedal map: the same top speed
    let smc: Scenario = scenario("short-loading-cycle", &[]);
    let m_smc = metrics_of_run(&run_rows(&smc, "smc"), &smc);
    assert!((m.vehicle_speed_max_km_h - m_smc.vehicle_speed_max_km_h).abs() < 0.3);
}
