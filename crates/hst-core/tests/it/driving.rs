//! The driving functions (`hst_core::driving`): the pedal map, the limits,
//! the ramp's derivatives and bounds, the shuttle through zero, the caps.

use hst_core::driving::{
    Direction, DriveState, DrivingConfig, DrivingConfigIssue, DrivingError, DrivingField,
    DrivingFunctions, DrivingOutput, DrivingRule, OperatorInput,
};
use hst_core::engine::MAX_CURVE_POINTS;
use hst_core::params::DriveParams;

const TS: f64 = 1e-3;
const RPM: f64 = std::f64::consts::TAU / 60.0;

/// The drive at rest, the engine at 2000 rpm, the pump at half stroke, no load.
const AT_REST: DriveState = DriveState {
    pump_speed_rad_s: 2000.0 * RPM,
    alpha_p: 0.5,
    omega_rad_s: 0.0,
    tau_u_hat_nm: 0.0,
};

fn config() -> DrivingConfig {
    let mut full_load = [(0.0, 0.0); MAX_CURVE_POINTS];
    for (i, (rpm, nm)) in [
        (1000.0, 300.0),
        (1400.0, 420.0),
        (1800.0, 400.0),
        (2200.0, 330.0),
    ]
    .into_iter()
    .enumerate()
    {
        full_load[i] = (rpm * RPM, nm);
    }
    DrivingConfig {
        full_pedal_rad_s: 150.0,
        pedal_dead_band: 0.05,
        pedal_exponent: 1.5,
        speed_limit_rad_s: 120.0,
        accel_rad_s2: 40.0,
        decel_rad_s2: 60.0,
        smoothing_s: 0.1,
        inching_dp_pa: 5e6,
        stall_speed_rad_s: 1200.0 * RPM,
        anti_stall_onset_rad_s: 1600.0 * RPM,
        full_load,
        curve_len: 4,
    }
}

fn functions(cfg: DrivingConfig) -> DrivingFunctions {
    DrivingFunctions::new(cfg, DriveParams::REFERENCE, 0.8, 4e7, TS, 0.0)
}

fn op(pedal: f64, direction: Direction, inching: f64) -> OperatorInput {
    OperatorInput {
        pedal,
        direction,
        inching,
    }
}

/// A drive that follows the reference exactly, its engine at 2000 rpm,
/// no disturbance.
fn follow(out: &DrivingOutput) -> DriveState {
    DriveState {
        omega_rad_s: out.reference.omega_rad_s,
        ..AT_REST
    }
}

/// Steps `n` samples of `input(k)`; the outputs.
fn drive(
    f: &mut DrivingFunctions,
    n: usize,
    input: impl Fn(usize) -> OperatorInput,
    state: impl Fn(&DrivingOutput) -> DriveState,
) -> Vec<DrivingOutput> {
    let mut out = Vec::with_capacity(n);
    let mut state_now = AT_REST;
    for k in 0..n {
        let o = f.step(&input(k), &state_now);
        state_now = state(&o);
        out.push(o);
    }
    out
}

#[test]
fn the_pedal_map_has_its_dead_band_progression_direction_and_inching() {
    let f = functions(config());
    let d = |p, dir, i| f.pedal_demand(&op(p, dir, i));
    assert_eq!(d(0.04, Direction::Forward, 0.0), 0.0);
    assert_eq!(d(1.0, Direction::Forward, 0.0), 150.0);
    assert_eq!(d(1.0, Direction::Reverse, 0.0), -150.0);
    assert_eq!(d(1.0, Direction::Neutral, 0.0), 0.0);
    let half = d(0.525, Direction::Forward, 0.0);
    assert!((half - 150.0 * 0.5f64.powf(1.5)).abs() < 1e-9, "{half}");
    // inching scales after the limit (`step`), not in the map
    assert_eq!(d(1.0, Direction::Forward, 0.25), 150.0);
    // beyond the ends, and not numbers: held, no demand
    assert_eq!(d(7.0, Direction::Forward, 0.0), 150.0);
    assert_eq!(d(f64::NAN, Direction::Forward, 0.0), 0.0);
    assert_eq!(Direction::from_value(0.9), Direction::Forward);
    assert_eq!(Direction::from_value(-1.0), Direction::Reverse);
    assert_eq!(Direction::from_value(f64::NAN), Direction::Neutral);
}

#[test]
fn the_ramps_derivatives_are_those_of_its_speed_and_within_their_bounds() {
    let cfg = config();
    let mut f = functions(cfg);
    // full pedal, then released, then half: 8 s
    let pedal = |k: usize| match k {
        0..=3999 => 1.0,
        4000..=6499 => 0.0,
        _ => 0.6,
    };
    let out = drive(
        &mut f,
        8000,
        |k| op(pedal(k), Direction::Forward, 0.0),
        follow,
    );
    let r: Vec<_> = out.iter().map(|o| o.reference).collect();
    let (mut worst_acc, mut worst_jerk) = (0.0f64, 0.0f64);
    for w in r.windows(2) {
        // each derivative is the slope of the one above (trapezoid), to 1e-3 of its scale
        let slope = |a: f64, b: f64| (b - a) / TS;
        assert!(
            (slope(w[0].omega_rad_s, w[1].omega_rad_s) - 0.5 * (w[0].omega_dot + w[1].omega_dot))
                .abs()
                < 1e-3 * 60.0
        );
        assert!(
            (slope(w[0].omega_dot, w[1].omega_dot) - 0.5 * (w[0].omega_ddot + w[1].omega_ddot))
                .abs()
                < 1e-3 * 300.0
        );
        assert!(
            (slope(w[0].omega_ddot, w[1].omega_ddot) - 0.5 * (w[0].omega_dddot + w[1].omega_dddot))
                .abs()
                < 1e-2 * 3000.0
        );
        worst_acc = worst_acc.max(w[1].omega_dot.abs());
        worst_jerk = worst_jerk.max(w[1].omega_ddot.abs());
    }
    // the speed limit holds, the rate limit bounds ω̇, and 0.448 a/T bounds ω̈
    assert!(r.iter().all(|x| x.omega_rad_s <= 120.0 + 1e-9));
    assert!(out[3999].reference.omega_rad_s > 119.0, "reached the limit");
    assert!(out.iter().take(4000).any(|o| o.status.speed_limited));
    assert!(worst_acc <= cfg.decel_rad_s2 + 1e-9, "{worst_acc}");
    let bound = 0.448 * cfg.decel_rad_s2 / cfg.smoothing_s;
    assert!(worst_jerk <= bound, "{worst_jerk} > {bound}");
    assert!(
        worst_jerk > 0.5 * bound,
        "the bound is not far off: {worst_jerk}"
    );
}

#[test]
fn a_shuttle_at_full_speed_brakes_through_zero_without_a_jerk_spike() {
    let cfg = config();
    let mut f = functions(cfg);
    let dir = |k: usize| {
        if k < 4000 {
            Direction::Forward
        } else {
            Direction::Reverse
        }
    };
    let out = drive(&mut f, 11000, |k| op(1.0, dir(k), 0.0), follow);
    let r: Vec<_> = out.iter().map(|o| o.reference).collect();
    assert!(r[3999].omega_rad_s > 119.0);
    assert!(r[10999].omega_rad_s < -119.0, "{}", r[10999].omega_rad_s);
    // through zero: the braking at most the deceleration, ω⃛ continuous
    // (its change per sample small against its range)
    let crossing = r
        .windows(2)
        .position(|w| w[0].omega_rad_s > 0.0 && w[1].omega_rad_s <= 0.0)
        .unwrap();
    assert!(crossing > 4000);
    let max_dddot = r.iter().map(|x| x.omega_dddot.abs()).fold(0.0, f64::max);
    let max_step = r
        .windows(2)
        .map(|w| (w[1].omega_dddot - w[0].omega_dddot).abs())
        .fold(0.0, f64::max);
    assert!(max_step < 0.05 * max_dddot, "{max_step} of {max_dddot}");
    assert!(r
        .iter()
        .all(|x| x.omega_dot.abs() <= cfg.decel_rad_s2 + 1e-9));
    // at zero, still at least at the acceleration: no pause at zero
    assert!(
        r[crossing].omega_dot < -0.9 * cfg.accel_rad_s2,
        "{}",
        r[crossing].omega_dot
    );
}

#[test]
fn inching_scales_the_demand_and_caps_the_pressure() {
    let mut f = functions(config());
    let state = AT_REST;
    let free = f.step(&op(1.0, Direction::Forward, 0.0), &state);
    let half = f.step(&op(1.0, Direction::Forward, 0.5), &state);
    let full = f.step(&op(1.0, Direction::Forward, 1.0), &state);
    assert_eq!(free.dp_cap_pa, 4e7);
    assert!((half.dp_cap_pa - 2.25e7).abs() < 1.0, "{}", half.dp_cap_pa);
    assert_eq!(full.dp_cap_pa, 5e6);
    assert!(
        (half.demand_rad_s - 0.5 * 120.0).abs() < 1e-9,
        "{}",
        half.demand_rad_s
    );
    assert_eq!(full.demand_rad_s, 0.0);
}

#[test]
fn anti_stall_gives_the_pump_the_engines_torque_and_none_at_the_stall_speed() {
    let cfg = config();
    let f = functions(cfg);
    let vp = DriveParams::REFERENCE.pump_displacement_m3_per_rad;
    // at and below the stall speed: nothing
    assert_eq!(f.anti_stall_cap_pa(1200.0 * RPM, 0.5), 0.0);
    assert_eq!(f.anti_stall_cap_pa(900.0 * RPM, 0.5), 0.0);
    // from the onset on: the full-load torque (400 N·m at 1800 rpm)
    let full = f.anti_stall_cap_pa(1800.0 * RPM, 0.5);
    assert!(
        (full * vp * 0.5 - 400.0).abs() < 1e-6,
        "{}",
        full * vp * 0.5
    );
    // half-way: half of the full-load torque there (420 → 410 N·m at 1400..1800)
    let mid = f.anti_stall_cap_pa(1400.0 * RPM, 0.5);
    assert!((mid * vp * 0.5 - 0.5 * 420.0).abs() < 1e-6);
    // a drive whose engine sags: the cap falls below dp_ref_max, the ramp is held
    let mut g = functions(cfg);
    let sagging = DriveState {
        pump_speed_rad_s: 1300.0 * RPM,
        alpha_p: 0.9,
        ..AT_REST
    };
    let o = g.step(&op(1.0, Direction::Forward, 0.0), &sagging);
    assert!(o.status.anti_stall && o.dp_cap_pa < 0.35 * 4e7, "{o:?}");
    // without a curve, no anti-stall
    let none = functions(DrivingConfig {
        curve_len: 0,
        ..cfg
    });
    assert_eq!(none.anti_stall_cap_pa(1000.0 * RPM, 0.5), f64::INFINITY);
}

#[test]
fn a_load_the_cap_cannot_drive_holds_the_reference_to_the_vehicle() {
    let mut f = functions(config());
    let p = DriveParams::REFERENCE;
    // a pile: 1.5 times the torque the cap gives at u_Md
    let pile = 1.5 * p.motor_displacement_m3_per_rad * 0.8 * 4e7;
    let mut speed = 0.0f64;
    let mut worst_gap = 0.0f64;
    let state = AT_REST;
    // up to speed free, then into the pile: the vehicle decelerates at
    // what the capped pressure leaves; the reference must not run ahead
    let mut last = f.step(&op(1.0, Direction::Forward, 0.0), &state);
    for k in 0..6000 {
        let load = if k >= 3000 { pile } else { 0.0 };
        // a vehicle whose speed loop (20/s) tracks the reference within
        // the capped pressure
        let cap_torque = p.motor_displacement_m3_per_rad * 0.8 * last.dp_cap_pa;
        let wanted = p.inertia_kg_m2
            * (last.reference.omega_dot + 20.0 * (last.reference.omega_rad_s - speed))
            + load
            + p.damping_nm_s_per_rad * speed;
        let a = (wanted.clamp(-cap_torque, cap_torque) - load - p.damping_nm_s_per_rad * speed)
            / p.inertia_kg_m2;
        speed = (speed + a * TS).max(0.0);
        last = f.step(
            &op(1.0, Direction::Forward, 0.0),
            &DriveState {
                omega_rad_s: speed,
                tau_u_hat_nm: load,
                ..state
            },
        );
        if k > 3500 {
            worst_gap = worst_gap.max(last.reference.omega_rad_s - speed);
        }
    }
    assert!(speed < 1.0, "the pile stops the vehicle: {speed}");
    assert!(
        worst_gap < 15.0,
        "the reference ran ahead by {worst_gap} rad/s"
    );
    assert!(last.status.ramp_limited);
}

#[test]
fn the_demand_is_held_to_the_pumps_flow_at_the_engine_speed() {
    let mut f = functions(config());
    let p = DriveParams::REFERENCE;
    let slow = DriveState {
        pump_speed_rad_s: 800.0 * RPM,
        ..AT_REST
    };
    let o = f.step(&op(1.0, Direction::Forward, 0.0), &slow);
    let flow_max = 0.95 * p.pump_displacement_m3_per_rad * 800.0 * RPM
        / (p.motor_displacement_m3_per_rad * 0.8);
    assert!(o.status.flow_limited);
    assert!((o.demand_rad_s - flow_max).abs() < 1e-9);
}

#[test]
fn step_capped_holds_the_pressure_reference_to_the_cap() {
    use hst_core::controller::{DriveController, Measurements};
    use hst_core::smc::Switching;
    use hst_core::trajectory::SpeedReference;
    let mut c = DriveController::new(crate::common::config(Switching::BoundaryLayer {
        phi_p: 1e7,
        phi_m: 50.0,
    }))
    .unwrap();
    let m = Measurements {
        p_a_pa: 2e6,
        p_b_pa: 2e6,
        encoder_count: 0,
        alpha_p: 0.0,
        alpha_m: 1.0,
        pump_speed_rad_s: 2000.0 * RPM,
    };
    let hard = SpeedReference {
        omega_rad_s: 0.0,
        omega_dot: 500.0,
        omega_ddot: 0.0,
        omega_dddot: 0.0,
    };
    let free = c.clone().step(&m, &hard);
    let capped = c.clone().step_capped(&m, &hard, 1e7);
    let none = c.step_capped(&m, &hard, f64::NAN);
    assert!(free.dp_ref.dp_pa > 1e7, "{}", free.dp_ref.dp_pa);
    assert_eq!(capped.dp_ref.dp_pa, 1e7);
    assert!(capped.status.dp_ref_limited);
    assert_eq!(none.dp_ref.dp_pa, 0.0);
}

/// `cfg` with `field` set to `value` (`curve_len`: its integer part; a
/// point of `full_load`: its second speed, then its torque, `value`).
fn with(mut cfg: DrivingConfig, field: DrivingField, value: f64) -> DrivingConfig {
    use DrivingField as F;
    match field {
        F::FullPedal => cfg.full_pedal_rad_s = value,
        F::PedalDeadBand => cfg.pedal_dead_band = value,
        F::PedalExponent => cfg.pedal_exponent = value,
        F::SpeedLimit => cfg.speed_limit_rad_s = value,
        F::Accel => cfg.accel_rad_s2 = value,
        F::Decel => cfg.decel_rad_s2 = value,
        F::Smoothing => cfg.smoothing_s = value,
        F::InchingDp => cfg.inching_dp_pa = value,
        F::StallSpeed => cfg.stall_speed_rad_s = value,
        F::AntiStallOnset => cfg.anti_stall_onset_rad_s = value,
        F::CurveLen => cfg.curve_len = value as usize,
        F::FullLoad => cfg.full_load[1].0 = value,
    }
    cfg
}

/// Values that break each field's rule in [`config`] (the onset against
/// the stall speed of 1200 rpm, the curve's second speed against its first
/// and third, 1000 and 1800 rpm).
fn bad_values(field: DrivingField) -> Vec<f64> {
    use DrivingField as F;
    let not_finite = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let mut v = match field.rule() {
        DrivingRule::Positive => vec![0.0, -0.0, -1.0, -f64::MAX],
        DrivingRule::NonNegative => vec![-1e-300, -1.0],
        DrivingRule::Within("[0, 1)") => vec![-1e-12, 1.0, 2.0],
        DrivingRule::Within("[1, 5]") => vec![0.999, 5.001, 0.0],
        DrivingRule::Above(F::StallSpeed) => vec![1200.0 * RPM, 0.0, -1.0],
        DrivingRule::AtMostCurvePoints => vec![MAX_CURVE_POINTS as f64 + 1.0, 1e9],
        DrivingRule::AscendingCurve => vec![1000.0 * RPM, 900.0 * RPM, 1800.0 * RPM, 1e9],
        other => panic!("no bad values for {other:?}"),
    };
    if field != F::CurveLen {
        v.extend(not_finite);
    }
    v
}

/// Every field broken in turn is refused, named by the first issue, and
/// `try_new` refuses it the same; values at the edges of each rule pass.
#[test]
fn every_bad_field_is_refused_by_its_name() {
    use DrivingField as F;
    assert_eq!(config().check(), Ok(()));
    for field in DrivingField::ALL {
        for bad in bad_values(field) {
            let cfg = with(config(), field, bad);
            let issue = DrivingConfigIssue { field };
            assert_eq!(cfg.check(), Err(issue), "{field:?} = {bad}");
            assert!(matches!(
                DrivingFunctions::try_new(cfg, DriveParams::REFERENCE, 0.8, 4e7, TS, 0.0),
                Err(DrivingError::Config(i)) if i == issue
            ));
        }
    }
    // a torque below 0, and an unused point, which is not checked
    let mut cfg = config();
    cfg.full_load[2].1 = -1.0;
    assert_eq!(cfg.check(), Err(DrivingConfigIssue { field: F::FullLoad }));
    let mut cfg = config();
    cfg.full_load[4] = (f64::NAN, -1.0);
    assert_eq!(cfg.check(), Ok(()));
    for (field, good) in [
        (F::PedalDeadBand, 0.0),
        (F::PedalDeadBand, 0.999),
        (F::PedalExponent, 1.0),
        (F::PedalExponent, 5.0),
        (F::InchingDp, 0.0),
        (F::FullPedal, 5e-324),
        (F::AntiStallOnset, 1200.0001 * RPM),
        (F::CurveLen, 0.0),
        (F::FullLoad, 1000.0001 * RPM),
    ] {
        assert_eq!(
            with(config(), field, good).check(),
            Ok(()),
            "{field:?} = {good}"
        );
    }
    let mut full = config();
    full.curve_len = MAX_CURVE_POINTS;
    for (i, p) in full.full_load.iter_mut().enumerate() {
        *p = (100.0 + i as f64, 50.0);
    }
    assert_eq!(full.check(), Ok(()));
}

#[test]
fn an_issue_names_its_field_and_rule() {
    use DrivingField as F;
    let shown = [
        F::Smoothing,
        F::PedalDeadBand,
        F::AntiStallOnset,
        F::CurveLen,
    ]
    .map(|field| DrivingConfigIssue { field }.to_string());
    assert_eq!(
        shown,
        [
            "`smoothing_s` must be a finite number greater than 0",
            "`pedal_dead_band` must lie within [0, 1)",
            "`anti_stall_onset_rad_s` must be above stall_speed_rad_s",
            "`curve_len` must be at most 16",
        ]
    );
    let names: std::collections::BTreeSet<_> = DrivingField::ALL.iter().map(|f| f.name()).collect();
    assert_eq!(names.len(), DrivingField::ALL.len(), "names are distinct");
    // the other field as the caller names it
    assert_eq!(
        DrivingRule::Above(DrivingField::StallSpeed)
            .describe(|_| "operator.stall_speed_rpm")
            .to_string(),
        "must be above operator.stall_speed_rpm"
    );
}

/// `try_new` checks the controller's values it takes, then is `new`.
#[test]
fn try_new_checks_its_arguments() {
    let p = DriveParams::REFERENCE;
    let make = |u_md, dp_max, ts, omega0| {
        DrivingFunctions::try_new(config(), p, u_md, dp_max, ts, omega0).map(|_| ())
    };
    for ts in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(
            make(0.8, 4e7, ts, 0.0),
            Err(DrivingError::SampleTime),
            "{ts}"
        );
    }
    for dp in [0.0, -4e7, f64::NAN, f64::INFINITY] {
        assert_eq!(make(0.8, dp, TS, 0.0), Err(DrivingError::DpMax), "{dp}");
    }
    for u in [0.0, -0.5, 1.0001, f64::NAN] {
        assert_eq!(make(u, 4e7, TS, 0.0), Err(DrivingError::UMd), "{u}");
    }
    for w in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(
            make(0.8, 4e7, TS, w),
            Err(DrivingError::InitialSpeed),
            "{w}"
        );
    }
    assert_eq!(make(1.0, 4e7, TS, -30.0), Ok(()));
    assert_eq!(
        DrivingError::UMd.to_string(),
        "`u_md` must lie within (0, 1]"
    );
    assert_eq!(
        DrivingError::InitialSpeed.to_string(),
        "`omega0_rad_s` must be finite"
    );
    // and then it is `new`, sample for sample
    let mut checked = DrivingFunctions::try_new(config(), p, 0.8, 4e7, TS, 5.0).expect("valid");
    let mut plain = DrivingFunctions::new(config(), p, 0.8, 4e7, TS, 5.0);
    let input = |k: usize| op(if k < 300 { 1.0 } else { 0.2 }, Direction::Forward, 0.0);
    let a = drive(&mut checked, 600, input, follow);
    let b = drive(&mut plain, 600, input, follow);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}
