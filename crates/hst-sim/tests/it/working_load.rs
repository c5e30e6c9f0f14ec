//! The working loads of a wheel loader on the simulated truth: a pile the
//! bucket pushes into (`kind = "pile"`: a tractive resistance by the
//! penetration) and the working hydraulics on the engine (`kind =
//! "hydraulics"`), on both plant models, through the runner and the
//! stepper alike.

use hst_core::model::disturbance_torque;
use hst_scenario::Scenario;
use hst_sim::closed_loop::ClosedLoop;
use hst_sim::plant::Reading;
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use hst_sim::truth::{pile_engagement, pile_force_n};
use hst_testkit::common::{invalid_key, rejected};

/// The pump command that pushes the vehicle: a slow creep (≈ 0.08 m/s on
/// the reference vehicle), whose stall pressure in the control-oriented
/// model (the pump's flow all leaking) is ≈ 250 bar.
const PUSH: f64 = 0.0234;
/// Where the bucket meets the pile, m.
const PILE_AT_M: f64 = 0.1;
/// The pile's stiffness, N/m: 30 kN at 0.5 m.
const STIFFNESS: f64 = 60_000.0;
/// The pile's default creep speed v_c, m/s.
const CREEP_M_S: f64 = 0.05;

/// An open-loop scenario on the reference vehicle from rest: `u_p` and
/// `u_m` as tables, the plant `model`, `extra` TOML (events, engine) last.
fn open_loop(model: &str, duration_s: f64, u_p: &str, extra: &str) -> Scenario {
    let text = format!(
        "format = 3\nduration_s = {duration_s}\n[plant]\nmodel = \"{model}\"\n\
         [controller]\nkind = \"open-loop\"\nu_p = {u_p}\nu_m = [[0.0, 1.0]]\n\
         [initial]\nalpha_m = 1.0\ndp_from_reference = false\ndp_bar = 0.0\n\
         [reference]\nsegments = []\n{extra}"
    );
    Scenario::from_toml(&text, "test.toml", &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn pile(at_m: f64, max_force: Option<f64>) -> String {
    let limit = max_force.map_or(String::new(), |f| format!("max_force_n = {f:?}\n"));
    format!(
        "[[disturbance]]\nkind = \"pile\"\nat_m = {at_m:?}\nstiffness_n_per_m = {STIFFNESS:?}\n{limit}"
    )
}

/// The governed engine, and on it the working hydraulics' torque `tau_h`
/// over `window` (`at_s`, perhaps `until_s`, as TOML lines).
fn hydraulics_on_the_governed_engine(window: &str, tau_h: f64) -> String {
    format!(
        "[engine]\nmodel = \"governed\"\n\
         [[disturbance]]\nkind = \"hydraulics\"\n{window}torque_nm = {tau_h:?}\n"
    )
}

/// Every sample of a scenario through [`ClosedLoop`]: the row and the
/// plant's reading (which has θ_M, the trace does not).
fn lockstep(sc: &Scenario) -> Vec<(TraceRow, Reading)> {
    let mut lp = ClosedLoop::new(sc).unwrap_or_else(|e| panic!("{e}"));
    let mut out = vec![(*lp.row(), *lp.reading())];
    for _ in 0..sc.sample_intervals() {
        let row = *lp.step().unwrap_or_else(|e| panic!("{e}"));
        out.push((row, *lp.reading()));
    }
    out
}

/// Two rows alike bit for bit (an open loop's estimates are NaN).
fn same(a: &TraceRow, b: &TraceRow) -> bool {
    a.values().map(f64::to_bits) == b.values().map(f64::to_bits)
}

/// The vehicle's travel at a reading, m.
fn position_m(sc: &Scenario, r: &Reading) -> f64 {
    r.outputs.theta_m_rad * sc.truth_params().travel_m_per_rad()
}

/// The vehicle's speed at a reading, m/s.
fn speed_m_s(sc: &Scenario, r: &Reading) -> f64 {
    r.outputs.omega_m_rad_s * sc.truth_params().travel_m_per_rad()
}

/// The force of a pile at `at_m` (no limit) on the vehicle at a reading, N.
fn pile_force_at(sc: &Scenario, r: &Reading, at_m: f64) -> f64 {
    pile_force_n(STIFFNESS, None, position_m(sc, r) - at_m)
        * pile_engagement(speed_m_s(sc, r), CREEP_M_S)
}

/// The pile's share of the trace's τ_U: what the nominal model (here the
/// truth) does not explain by its friction and rolling resistance, N·m.
fn pile_share_nm(sc: &Scenario, row: &TraceRow) -> f64 {
    row.tau_u_true_nm - disturbance_torque(&sc.plant.to_drive_params(), row.omega_rad_s)
}

/// The vehicle, pushed at a constant command `u_p` into a pile at `at_m`,
/// slows until the pile's resistance balances the drive: F(d) σ(v) =
/// (Ṽ_M α_M Δp − τ_L)/(r_w/(i_g i_a)) (α_M = 1: Ṽ_M rated in either
/// model), creeping on at v = v_c F_T/F(d) < v_c as the material gives
/// way. `flow_balance`: check Δp against the control-oriented model's
/// flows at the creep speed.
/// Returns the penetration, m, and Δp, Pa.
fn slows_where_the_forces_balance(
    model: &str,
    (u_p, at_m, duration_s): (&str, f64, f64),
    flow_balance: bool,
) -> (f64, f64) {
    let sc = open_loop(model, duration_s, u_p, &pile(at_m, None));
    let steps = lockstep(&sc);
    let (row, last) = steps.last().unwrap();
    let v = sc.truth_params();
    let p = v.to_drive_params();
    let lever = v.travel_m_per_rad();
    let d = position_m(&sc, last) - at_m;
    let dp = last.outputs.dp_pa();
    let speed = speed_m_s(&sc, last);
    assert!(
        speed > 0.0 && speed < 0.25 * CREEP_M_S,
        "{model}: the vehicle creeps on at {speed} m/s"
    );
    // the available tractive force at the wheels, α_M = 1, less the
    // friction and rolling resistance at the creep speed
    let losses = disturbance_torque(&p, last.outputs.omega_m_rad_s);
    let tractive_n = (p.motor_displacement_m3_per_rad * dp - losses) / lever;
    assert!(tractive_n > 5_000.0, "{model}: {tractive_n} N");
    let balance = pile_force_at(&sc, last, at_m);
    assert!(
        (balance - tractive_n).abs() <= 1e-3 * tractive_n,
        "{model}: F(d) σ(v) = {balance} N against a tractive force of {tractive_n} N (d = {d} m)"
    );
    // the creep speed is the balance's: v = v_c F_T / F(d)
    let creep = CREEP_M_S * tractive_n / (STIFFNESS * d);
    assert!(
        (speed - creep).abs() <= 2e-3 * creep,
        "{model}: {speed} m/s, the balance's {creep} m/s"
    );
    if flow_balance {
        // the pump's flow leaks or turns the motor at the creep speed:
        // 2 Ṽ_P α_P ω_P = (2 k_IL + k_ELA) Δp + 2 Ṽ_M ω_M (k_ELA = k_ELB:
        // the charge pressure's terms cancel)
        assert_eq!(
            p.external_leakage_a_m3_per_s_pa,
            p.external_leakage_b_m3_per_s_pa
        );
        let dp_s = 2.0
            * (p.pump_displacement_m3_per_rad * last.alpha_p * v.pump_speed_rad_s()
                - p.motor_displacement_m3_per_rad * last.outputs.omega_m_rad_s)
            / (2.0 * p.internal_leakage_m3_per_s_pa + p.external_leakage_a_m3_per_s_pa);
        assert!(
            (dp - dp_s).abs() <= 2e-3 * dp_s,
            "{model}: Δp {dp} Pa, the flows' balance {dp_s} Pa"
        );
    }
    // the trace's τ_U carries the pile's torque F(d) σ(v) r_w/(i_g i_a)
    let share = pile_share_nm(&sc, row);
    assert!(
        (share - balance * lever).abs() <= 1e-6 * balance * lever,
        "{model}: τ_U beyond the nominal {share} N·m, the pile's {} N·m",
        balance * lever
    );
    (d, dp)
}

/// The creep at [`PUSH`] into the pile at [`PILE_AT_M`]: the stall settles
/// as the leakage lets the pressure rise (τ ≈ 6 s), so 150 s.
fn creep() -> String {
    format!("[[0.0, {PUSH}]]")
}

#[test]
fn a_pile_slows_the_vehicle_until_its_resistance_balances_the_drive() {
    let (pen, _) =
        slows_where_the_forces_balance("control-oriented", (&creep(), PILE_AT_M, 150.0), true);
    assert!(pen > 0.5 && pen < 3.0, "{pen} m");
}

#[test]
fn a_pile_slows_the_two_line_plant_until_its_resistance_balances_the_drive() {
    let (pen, _) = slows_where_the_forces_balance("two-line", (&creep(), PILE_AT_M, 150.0), false);
    assert!(pen > 0.5 && pen < 3.0, "{pen} m");
    // pushed hard (α_P = 0.3, ≈ 1.7 m/s at the pile): the vehicle slows to
    // a creep with the relief valve open, ≈ 22 kN at the wheels
    let relief = open_loop("two-line", 1.0, "[[0.0, 0.0]]", "").truth_params();
    let full = ("[[0.0, 0.0], [1.0, 0.3]]", 1.0, 80.0);
    let (pen, dp) = slows_where_the_forces_balance("two-line", full, false);
    assert!(
        dp > relief.relief_pressure_pa() && dp < relief.relief_pressure_pa() + 2e6,
        "{dp} Pa"
    );
    assert!(pen > 0.37 && pen < 4.0, "{pen} m");
}

/// The pile is not felt before the bucket meets it: the run with the pile
/// is the run without it, bit for bit, while the vehicle is short of
/// `at_m`; and the trace's τ_U holds the pile's torque at every sample.
fn not_felt_before_at_m(model: &str) {
    let free = open_loop(model, 6.0, &format!("[[0.0, {PUSH}]]"), "");
    let piled = open_loop(model, 6.0, &format!("[[0.0, {PUSH}]]"), &pile(0.3, None));
    let (a, b) = (lockstep(&free), lockstep(&piled));
    let lever = piled.truth_params().travel_m_per_rad();
    let mut before = 0;
    let mut felt = false;
    for ((ra, ya), (rb, yb)) in a.iter().zip(&b) {
        let x = position_m(&piled, yb);
        if position_m(&free, ya) < 0.3 - 1e-3 && !felt {
            assert!(
                same(ra, rb),
                "{model}: the rows differ at {} s, {x} m",
                ra.t_s
            );
            assert_eq!(
                ya.outputs, yb.outputs,
                "{model}: the plants differ at {} s",
                ra.t_s
            );
            before += 1;
        } else {
            felt = true;
        }
        let expected = pile_force_at(&piled, yb, 0.3) * lever;
        let share = pile_share_nm(&piled, rb);
        assert!(
            (share - expected).abs() <= 1e-6 * (1.0 + expected),
            "{model} at {} s, {x} m: τ_U beyond the nominal {share} N·m, the pile's {expected} N·m",
            rb.t_s
        );
    }
    // the vehicle reaches the pile in ≈ 4 s and is some cm into it at 6 s
    assert!(before > 2000 && felt, "{model}: {before} samples before");
    let (row, last) = b.last().unwrap();
    let x = position_m(&piled, last);
    let share = pile_share_nm(&piled, row);
    assert!(x > 0.31 && share > 10.0, "{model}: {x} m, {share} N·m");
}

#[test]
fn the_pile_is_not_felt_before_the_bucket_meets_it() {
    not_felt_before_at_m("control-oriented");
    not_felt_before_at_m("two-line");
}

/// Pushed into the pile until 60 s, then the pump reversed: the vehicle
/// backs out, and once the bucket is out it moves as freely as a vehicle
/// that never met a pile.
fn reversing_out_frees_the_vehicle(model: &str) {
    let u_p = format!("[[0.0, {PUSH}], [60.0, {PUSH}], [61.0, {}]]", -PUSH);
    let free = lockstep(&open_loop(model, 80.0, &u_p, ""));
    let sc = open_loop(model, 80.0, &u_p, &pile(PILE_AT_M, None));
    let piled = lockstep(&sc);
    let stuck = &piled[60_000].1;
    let creep = speed_m_s(&sc, stuck);
    assert!(
        creep > 0.0 && creep < 0.25 * CREEP_M_S && position_m(&sc, stuck) > PILE_AT_M + 0.1,
        "{model}: not creeping in the pile at 60 s: {creep} m/s"
    );
    // the pile never pushes back: no force while the vehicle does not
    // move into it, and its work on the vehicle is never positive
    let mut work_j = 0.0;
    for pair in piled.windows(2) {
        let ((row, y), (_, next)) = (&pair[0], &pair[1]);
        let share = pile_share_nm(&sc, row);
        if y.outputs.omega_m_rad_s <= 0.0 {
            assert!(share.abs() < 1e-6, "{model} at {} s: {share} N·m", row.t_s);
        }
        work_j -= share * (next.outputs.theta_m_rad - y.outputs.theta_m_rad);
    }
    assert!(
        work_j < -1e3,
        "{model}: the pile's work on the vehicle {work_j} J"
    );
    let (row, last) = piled.last().unwrap();
    let x = position_m(&sc, last);
    assert!(x < PILE_AT_M - 0.5, "{model}: still at {x} m");
    // out of the pile: no torque of it, and the free vehicle's speed (the
    // last of the transient of backing out decays with the leakage)
    assert!(pile_share_nm(&sc, row).abs() < 1e-6, "{model}");
    let w_free = free.last().unwrap().1.outputs.omega_m_rad_s;
    let w = last.outputs.omega_m_rad_s;
    assert!(w_free < -1.0, "{model}: {w_free}");
    assert!(
        (w - w_free).abs() <= 1e-4 * w_free.abs(),
        "{model}: backing out at {w} rad/s, free at {w_free} rad/s"
    );
    // and the runner's trace is the stepper's, bit for bit
    let (rows, _) = run(&sc).unwrap();
    assert!(
        rows.iter().zip(&piled).all(|(a, (b, _))| same(a, b)),
        "{model}"
    );
}

#[test]
fn reversing_out_of_the_pile_frees_the_vehicle() {
    reversing_out_frees_the_vehicle("control-oriented");
    reversing_out_frees_the_vehicle("two-line");
}

#[test]
fn a_pile_with_a_limit_resists_at_most_its_limit() {
    // 5 kN: less than the drive can push, so the vehicle goes on through
    let sc = open_loop(
        "control-oriented",
        30.0,
        &format!("[[0.0, {PUSH}]]"),
        &pile(PILE_AT_M, Some(5_000.0)),
    );
    let steps = lockstep(&sc);
    let (row, last) = steps.last().unwrap();
    let lever = sc.truth_params().travel_m_per_rad();
    assert!(position_m(&sc, last) > PILE_AT_M + 1.0);
    assert!(
        last.outputs.omega_m_rad_s > 1.0,
        "{}",
        last.outputs.omega_m_rad_s
    );
    let share = pile_share_nm(&sc, row);
    let expected = 5_000.0 * pile_engagement(speed_m_s(&sc, last), CREEP_M_S) * lever;
    assert!(
        (share - expected).abs() < 1e-6 * share,
        "{share} N·m, the limit's {expected} N·m"
    );
    assert_eq!(pile_force_n(STIFFNESS, Some(5_000.0), 1.0), 5_000.0);
    assert_eq!(pile_force_n(STIFFNESS, Some(5_000.0), 0.05), 3_000.0);
    assert_eq!(pile_force_n(STIFFNESS, None, 0.0), 0.0);
    assert_eq!(pile_force_n(STIFFNESS, None, -0.5), 0.0);
}

/// The working hydraulics' torque `tau_h` on the governed engine from 1 s
/// to 4 s, the vehicle idle (α_P = 0: the drive pump takes no torque):
/// the engine speed drops to the droop governor's steady speed under
/// `tau_h` and comes back once it ends.
fn hydraulics_pull_the_engine_down(model: &str) {
    let tau_h = 150.0;
    let zero_stroke = "[[0.0, 0.0]]";
    let load = hydraulics_on_the_governed_engine("at_s = 1.0\nuntil_s = 4.0\n", tau_h);
    let sc = open_loop(model, 6.0, zero_stroke, &load);
    let e = sc.engine.to_engine_params();
    let (idle, loaded) = (e.steady_speed(0.0), e.steady_speed(tau_h));
    // the droop line: τ_E = τ_max(ω) (ω_hi − ω)/(δ ω_hi) = τ_H
    let drop = e.high_idle_rad_s - loaded;
    let predicted = e.droop * e.high_idle_rad_s * tau_h / e.full_load_torque(loaded);
    assert!(
        (drop - predicted).abs() < 1e-9 * predicted,
        "{drop} {predicted}"
    );
    assert!(drop > 5.0, "{drop} rad/s");
    let steps = lockstep(&sc);
    let at = |t: f64| {
        steps[(t * 1000.0).round() as usize]
            .1
            .outputs
            .pump_speed_rad_s
    };
    let close = |w: f64, to: f64, what: &str| {
        assert!(
            (w - to).abs() <= 1e-6 * to,
            "{model}, {what}: {w} rad/s, the governor's steady speed {to} rad/s"
        )
    };
    close(at(0.0), idle, "before");
    close(at(0.999), idle, "before");
    close(at(3.999), loaded, "loaded");
    close(at(6.0), idle, "after");
    assert!(at(1.05) < idle - 0.3 * drop, "{model}: no drop");
    // the runner's trace is the stepper's, bit for bit
    let (rows, _) = run(&sc).unwrap();
    assert!(
        rows.iter().zip(&steps).all(|(a, (b, _))| same(a, b)),
        "{model}"
    );
    assert!((rows[3999].omega_p_rad_s - loaded).abs() <= 1e-6 * loaded);

    // on from t = 0: the engine starts at its steady speed under the load
    let load = hydraulics_on_the_governed_engine("at_s = 0.0\n", tau_h);
    let sc = open_loop(model, 1.0, zero_stroke, &load);
    let steps = lockstep(&sc);
    assert_eq!(steps[0].1.outputs.pump_speed_rad_s, loaded, "{model}");
    close(
        steps.last().unwrap().1.outputs.pump_speed_rad_s,
        loaded,
        "from 0",
    );
}

#[test]
fn the_working_hydraulics_pull_the_engine_down_the_droop_line() {
    hydraulics_pull_the_engine_down("control-oriented");
    hydraulics_pull_the_engine_down("two-line");
}

#[test]
fn the_working_hydraulics_add_to_the_drive_pump_on_the_engine() {
    // pushing into the pile, the drive pump's torque Ṽ_P α_P Δp and the
    // hydraulics' share the engine: its speed is the steady speed under both
    let sc = open_loop(
        "control-oriented",
        40.0,
        &format!("[[0.0, {PUSH}]]"),
        &format!(
            "{}{}",
            pile(PILE_AT_M, None),
            hydraulics_on_the_governed_engine("at_s = 0.0\n", 100.0)
        ),
    );
    let steps = lockstep(&sc);
    let last = &steps.last().unwrap().1;
    let d = sc.truth_params().to_drive_params();
    let pump_torque = d.pump_displacement_m3_per_rad * last.alpha_p * last.outputs.dp_pa();
    assert!(pump_torque > 4.0, "{pump_torque}");
    let e = sc.engine.to_engine_params();
    let w = e.steady_speed(pump_torque + 100.0);
    let wp = last.outputs.pump_speed_rad_s;
    assert!((wp - w).abs() <= 1e-6 * w, "{wp} {w}");
    assert!((wp - e.steady_speed(pump_torque)).abs() > 1.0);
}

#[test]
fn the_working_hydraulics_need_a_governed_engine() {
    let text = "[[disturbance]]\nkind = \"hydraulics\"\nat_s = 1.0\ntorque_nm = 100.0\n";
    let e = rejected(text, &[]);
    let (key, msg) = invalid_key(&e);
    assert_eq!(key, "disturbance[0].kind");
    assert!(msg.contains("needs engine.model = \"governed\""), "{msg}");
    let governed = format!("[engine]\nmodel = \"governed\"\n{text}");
    Scenario::from_toml(&governed, "test.toml", &[]).unwrap();
    // an override that makes the engine constant again is refused too
    let e = rejected(&governed, &["engine.model=constant"]);
    let (key, _) = invalid_key(&e);
    assert_eq!(key, "disturbance[0].kind");
}

#[test]
fn every_value_of_the_new_kinds_is_checked_by_its_key() {
    let pile = |v: &str| format!("[[disturbance]]\nkind = \"pile\"\n{v}\n");
    let hyd = |v: &str| {
        format!("[engine]\nmodel = \"governed\"\n[[disturbance]]\nkind = \"hydraulics\"\n{v}\n")
    };
    let grade = |v: &str| format!("[[disturbance]]\nkind = \"grade\"\n{v}\n");
    Scenario::from_toml(
        &grade("at_s = 0.0\ngrade_percent = -15.0"),
        "test.toml",
        &[],
    )
    .unwrap();
    let ok = "at_m = 2.0\nstiffness_n_per_m = 60000.0";
    Scenario::from_toml(&pile(ok), "test.toml", &[]).unwrap();
    Scenario::from_toml(&pile(&format!("{ok}\nmax_force_n = 4e4")), "test.toml", &[]).unwrap();
    for (text, key) in [
        (
            pile("at_m = -1.0\nstiffness_n_per_m = 6e4"),
            "disturbance[0].at_m",
        ),
        (
            pile("at_m = nan\nstiffness_n_per_m = 6e4"),
            "disturbance[0].at_m",
        ),
        (
            pile("at_m = inf\nstiffness_n_per_m = 6e4"),
            "disturbance[0].at_m",
        ),
        (
            pile("at_m = 1.0\nstiffness_n_per_m = 0.0"),
            "disturbance[0].stiffness_n_per_m",
        ),
        (
            pile("at_m = 1.0\nstiffness_n_per_m = inf"),
            "disturbance[0].stiffness_n_per_m",
        ),
        (
            pile(&format!("{ok}\nmax_force_n = 0.0")),
            "disturbance[0].max_force_n",
        ),
        (
            pile(&format!("{ok}\nmax_force_n = nan")),
            "disturbance[0].max_force_n",
        ),
        (
            pile(&format!("{ok}\ncreep_speed_m_s = 0.0")),
            "disturbance[0].creep_speed_m_s",
        ),
        (
            pile(&format!("{ok}\ncreep_speed_m_s = nan")),
            "disturbance[0].creep_speed_m_s",
        ),
        (
            grade("at_s = 0.0\ngrade_percent = 101.0"),
            "disturbance[0].grade_percent",
        ),
        (
            grade("at_s = 0.0\ngrade_percent = nan"),
            "disturbance[0].grade_percent",
        ),
        (
            grade("at_s = -1.0\ngrade_percent = 15.0"),
            "disturbance[0].at_s",
        ),
        (hyd("at_s = -1.0\ntorque_nm = 100.0"), "disturbance[0].at_s"),
        (
            hyd("at_s = 1.0\ntorque_nm = -1.0"),
            "disturbance[0].torque_nm",
        ),
        (
            hyd("at_s = 1.0\ntorque_nm = inf"),
            "disturbance[0].torque_nm",
        ),
        (
            hyd("at_s = 1.0\nuntil_s = 1.0\ntorque_nm = 1.0"),
            "disturbance[0].until_s",
        ),
        (
            hyd("at_s = 1.0\nuntil_s = nan\ntorque_nm = 1.0"),
            "disturbance[0].until_s",
        ),
    ] {
        let e = rejected(&text, &[]);
        let (k, msg) = invalid_key(&e);
        assert_eq!(k, key, "{text}: {msg}");
    }
    // unknown keys and missing ones are TOML errors, as for every kind
    for text in [
        pile("at_m = 1.0"),
        pile(&format!("{ok}\nat_s = 1.0")),
        hyd("at_s = 1.0"),
    ] {
        assert!(
            Scenario::from_toml(&text, "test.toml", &[]).is_err(),
            "{text}"
        );
    }
}

#[test]
fn the_new_kinds_round_trip_through_the_scenario_toml() {
    let text = "[engine]\nmodel = \"governed\"\n\
                [[disturbance]]\nkind = \"pile\"\nat_m = 2.0\nstiffness_n_per_m = 60000.0\n\
                [[disturbance]]\nkind = \"pile\"\nat_m = 3.0\nstiffness_n_per_m = 1e5\nmax_force_n = 4e4\n\
                [[disturbance]]\nkind = \"hydraulics\"\nat_s = 1.0\nuntil_s = 2.0\ntorque_nm = 80.0\n\
                [[disturbance]]\nkind = \"hydraulics\"\nat_s = 1.0\ntorque_nm = 80.0\n";
    let sc = Scenario::from_toml(text, "test.toml", &[]).unwrap();
    let again = Scenario::from_toml(&sc.to_toml(), "again.toml", &[]).unwrap();
    assert_eq!(sc.disturbance, again.disturbance);
    assert_eq!(sc.disturbance.len(), 4);
}
