//! Closed loop under the driving functions (`[operator]`): a shuttle at
//! full speed, the speed limit, inching, anti-stall against a load the
//! engine cannot carry, and what a bad `[operator]` is told.

use hst_sim::trace::TraceRow;
use hst_testkit::common::{rows, scenario};

const RPM: f64 = std::f64::consts::TAU / 60.0;
/// Motor rad/s per vehicle km/h on the reference vehicle (r 0.6 m, i 2.5 · 10).
const PER_KMH: f64 = 25.0 / 0.6 / 3.6;

fn max_of(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> f64 {
    rows.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
}
fn min_of(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> f64 {
    rows.iter().map(f).fold(f64::INFINITY, f64::min)
}

#[test]
fn a_shuttle_at_full_speed_brakes_below_relief_through_zero_and_reverses() {
    let r = rows(
        "nominal",
        &[
            "duration_s=16.0",
            "operator={pedal=[[0.0,0.0],[0.5,1.0]], direction=[[0.0,1.0],[8.0,-1.0]]}",
        ],
    );
    let top = 14.0 * PER_KMH;
    let at = |t: f64| &r[(t * 1000.0) as usize];
    assert!(
        (at(7.9).omega_rad_s - top).abs() < 0.5,
        "{}",
        at(7.9).omega_rad_s
    );
    assert!(
        (at(16.0).omega_rad_s + top).abs() < 0.5,
        "{}",
        at(16.0).omega_rad_s
    );
    // the brake pressure within dp_max_bar (400), below the relief (450)
    let dp = max_of(&r, |x| x.dp_bar.abs());
    assert!(dp < 400.5, "{dp}");
    // through zero once, without a jerk spike: ω̈_Md within 0.448 a / T
    // (a = 1.5 m/s², T = 0.1 s), tracked to within 0.5 rad/s
    let crossings = r
        .windows(2)
        .filter(|w| w[0].omega_rad_s > 0.0 && w[1].omega_rad_s <= 0.0)
        .count();
    assert_eq!(crossings, 1);
    let jerk = max_of(&r, |x| x.omega_ref_ddot_rad_s3.abs());
    assert!(jerk <= 0.448 * 1.5 * 25.0 / 0.6 / 0.1 + 1e-9, "{jerk}");
    let error = max_of(&r, |x| (x.omega_rad_s - x.omega_ref_rad_s).abs());
    assert!(error < 0.5, "{error}");
}

#[test]
fn the_vehicle_never_exceeds_the_speed_limit() {
    for limit in [5.0, 9.0] {
        let r = rows(
            "paper",
            &[
                "duration_s=10.0",
                &format!("operator={{pedal=[[0.0,1.0]], max_speed_km_h={limit}}}"),
            ],
        );
        let fastest = max_of(&r, |x| x.omega_rad_s) / PER_KMH;
        assert!(fastest <= limit * 1.005, "{fastest} km/h against {limit}");
        assert!(
            fastest >= limit * 0.99,
            "{fastest} km/h: the limit is reached"
        );
    }
}

#[test]
fn inching_caps_the_pressure_against_a_load() {
    // a load the drive would carry at 300 bar; full inching caps at 50 bar
    let run = |inching: f64| {
        rows(
            "nominal",
            &[
                "duration_s=6.0",
                &format!("operator={{pedal=[[0.0,1.0]], inching=[[0.0,0.0],[2.0,{inching}]]}}"),
                "disturbance=[{kind=\"load-torque-step\",at_s=3.0,torque_nm=300.0}]",
            ],
        )
    };
    let free = run(0.0);
    let inched = run(0.8);
    let cap = 400.0 - 0.8 * (400.0 - 50.0);
    let late = |r: &[TraceRow]| max_of(&r[2500..], |x| x.dp_bar.abs());
    assert!(late(&free) > 250.0, "{}", late(&free));
    // Δp_d within the cap exactly, Δp within 10 bar of it (the pressure
    // loop's transient at the load step), and at the cap once it settles
    assert!(
        late(&inched) <= cap + 10.0,
        "{} against {cap}",
        late(&inched)
    );
    assert!(
        (inched[5900].dp_bar - cap).abs() < 1.0,
        "{}",
        inched[5900].dp_bar
    );
    assert!(max_of(&inched[2500..], |x| x.dp_ref_bar.abs()) <= cap + 1e-9);
}

#[test]
fn anti_stall_keeps_the_engine_above_its_threshold_where_it_would_stall() {
    // an engine of 160 N·m and a load of 380 N·m at the motor from 6 s at
    // full speed: the pump would ask more than the engine has
    let run = |anti_stall: bool| {
        rows(
            "paper-two-line",
            &[
                "duration_s=12.0",
                &format!("operator={{pedal=[[0.0,0.0],[0.5,1.0]], anti_stall={anti_stall}}}"),
                "engine.full_load_torque=[[800.0,160.0],[2200.0,160.0]]",
                "disturbance=[{kind=\"load-torque-step\",at_s=6.0,torque_nm=380.0}]",
            ],
        )
    };
    let with = run(true);
    let without = run(false);
    let lowest = |r: &[TraceRow]| min_of(r, |x| x.omega_p_rad_s) / RPM;
    assert!(
        lowest(&with) > 1100.0,
        "with anti-stall the engine fell to {} rpm",
        lowest(&with)
    );
    assert!(
        lowest(&without) < 500.0,
        "without it the engine stalls: {} rpm",
        lowest(&without)
    );
    // a stalled engine stays stopped and does not turn backwards
    assert!(lowest(&without) >= 0.0);
    assert!(
        without[11000..].iter().all(|x| x.omega_p_rad_s == 0.0),
        "{}",
        without[11000].omega_p_rad_s
    );
}

#[test]
fn the_stepped_loop_under_the_operator_is_the_run() {
    let sc = scenario(
        "paper-two-line",
        &[
            "duration_s=2.0",
            "operator={pedal=[[0.0,0.0],[0.3,1.0]], direction=[[0.0,1.0],[1.2,-1.0]]}",
        ],
    );
    hst_testkit::common::assert_the_stepped_loop_is_the_run(&sc, "the operator's shuttle");
}

/// `sets` on the built-in `name` are refused, the message naming `key`.
fn refused(name: &str, sets: &[&str], key: &str) {
    let e = hst_scenario::Scenario::builtin(
        name,
        &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
    .unwrap()
    .expect_err("must be refused")
    .to_string();
    assert!(e.contains(key), "{sets:?}: {e}");
}

#[test]
fn a_bad_operator_is_refused_with_its_key() {
    for (set, key) in [
        ("operator={pedal=[[0.0,1.5]]}", "operator.pedal[0][1]"),
        (
            "operator={direction=[[0.0,2.0]]}",
            "operator.direction[0][1]",
        ),
        (
            "operator={inching=[[1.0,0.5],[0.5,0.2]]}",
            "operator.inching[1][0]",
        ),
        ("operator={pedal_dead_band=1.0}", "operator.pedal_dead_band"),
        (
            "operator={stall_speed_rpm=1600.0, anti_stall_onset_rpm=1500.0}",
            "operator.anti_stall_onset_rpm",
        ),
        ("operator={accel_m_s2=0.0}", "operator.accel_m_s2"),
        ("operator={no_such=1}", "no_such"),
    ] {
        refused("nominal", &[set], key);
    }
    refused(
        "nominal",
        &[
            "operator={pedal=[[0.0,1.0]]}",
            "controller.kind=\"open-loop\"",
            "controller.u_p=[[0.0,0.0]]",
            "controller.u_m=[[0.0,1.0]]",
        ],
        "closed-loop",
    );
}

/// Every setting of `[operator]` broken in turn: the message names its
/// key, the value as given (vehicle units) and the rule, worded as before
/// the core checked them (`hst_core::driving::DrivingConfig::check`).
#[test]
fn a_bad_operator_setting_is_told_its_key_value_and_rule() {
    let positive = "must be a finite number greater than 0";
    for (set, told) in [
        (
            "max_speed_km_h=0.0",
            format!("`operator.max_speed_km_h` = 0: {positive}"),
        ),
        (
            "full_pedal_km_h=-3.0",
            format!("`operator.full_pedal_km_h` = -3: {positive}"),
        ),
        (
            "pedal_dead_band=-0.1",
            "`operator.pedal_dead_band` = -0.1: must lie within [0, 1)".into(),
        ),
        (
            "pedal_exponent=5.5",
            "`operator.pedal_exponent` = 5.5: must lie within [1, 5]".into(),
        ),
        (
            "accel_m_s2=nan",
            format!("`operator.accel_m_s2` = NaN: {positive}"),
        ),
        (
            "decel_m_s2=0.0",
            format!("`operator.decel_m_s2` = 0: {positive}"),
        ),
        (
            "smoothing_s=-inf",
            format!("`operator.smoothing_s` = -inf: {positive}"),
        ),
        (
            "inching_dp_bar=-1.0",
            "`operator.inching_dp_bar` = -1: must be a finite number of at least 0".into(),
        ),
        (
            "stall_speed_rpm=0.0",
            format!("`operator.stall_speed_rpm` = 0: {positive}"),
        ),
        (
            "anti_stall_onset_rpm=1100.0",
            "`operator.anti_stall_onset_rpm` = 1100: must be above operator.stall_speed_rpm".into(),
        ),
    ] {
        let sets = [format!("operator={{{set}}}")];
        let e = hst_scenario::Scenario::builtin("nominal", &sets)
            .unwrap()
            .expect_err("must be refused")
            .to_string();
        assert!(e.ends_with(&told), "{set}: {e}");
    }
}

#[test]
fn the_operator_from_a_csv_is_the_operator_inline() {
    use hst_scenario::ScenarioSource;
    use hst_testkit::common::write_file;
    let dir = tempfile::tempdir().unwrap();
    let csv =
        "t_s,pedal,direction,inching,comment\n0.0,0.0,1,0.0,x\n0.5,1.0,1,0.0,y\n3.0,1.0,-1,0.2,z\n";
    write_file(dir.path(), "ops.csv", csv);
    // `nominal` with `[operator]` as `operator`, in the folder of the CSV
    let source = |duration: &str, operator: &str| {
        let text = format!("base = \"nominal\"\n{duration}[operator]\n{operator}\n");
        ScenarioSource::from_toml(&text, "ops.toml", Some(dir.path())).and_then(|s| s.build(&[]))
    };
    let build =
        |operator: &str| source("duration_s = 5.0\n", operator).unwrap_or_else(|e| panic!("{e}"));
    let refusal = |operator: &str| source("", operator).unwrap_err().to_string();
    let from_file = build("csv = \"ops.csv\"");
    let inline = build(
        "pedal = [[0.0, 0.0], [0.5, 1.0], [3.0, 1.0]]\n\
         direction = [[0.0, 1.0], [0.5, 1.0], [3.0, -1.0]]\n\
         inching = [[0.0, 0.0], [0.5, 0.0], [3.0, 0.2]]",
    );
    let a = hst_sim::runner::run(&from_file).unwrap().0;
    let b = hst_sim::runner::run(&inline).unwrap().0;
    assert_eq!(a, b);
    assert!(a[2900].omega_rad_s > 100.0 && a[5000].omega_rad_s < a[2900].omega_rad_s);
    // a value out of range names the file's table; a missing column the file
    write_file(dir.path(), "bad.csv", "t_s,pedal\n0.0,0.5\n1.0,1.5\n");
    let e = refusal("csv = \"bad.csv\"");
    assert!(
        e.contains("operator.csv.pedal[1][1]") && e.contains("1.5"),
        "{e}"
    );
    write_file(dir.path(), "none.csv", "t_s,throttle\n0.0,0.5\n");
    let e = refusal("csv = \"none.csv\"");
    assert!(e.contains("none.csv") && e.contains("pedal"), "{e}");
    // both inline and a file: refused
    let e = refusal("csv = \"ops.csv\"\npedal = [[0.0, 1.0]]");
    assert!(e.contains("operator.csv") && e.contains("not both"), "{e}");
}
