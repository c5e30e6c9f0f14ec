//! The driving functions through the C API: the defaults against the
//! scenario's `[operator]`, the C step against the Rust `DrivingFunctions`
//! bit for bit over pedal, shuttle and inching, the ECU loop (driving step,
//! then `hst_controller_step_capped`) against the Rust loop along a
//! simulated run, every bad setting refused by its name, the pointer
//! errors, and hostile inputs (proptest).

use crate::common::{
    assert_passes_and_refuses_null, c_default_scenario, check, default_config,
    default_driving_config, measurements, DrivingMem, Mem,
};
use std::f64::consts::TAU;

use hst_core::controller::{DriveController, Measurements};
use hst_core::driving::{
    Direction, DriveState, DrivingConfig, DrivingField, DrivingFunctions, DrivingOutput,
    DrivingRule, OperatorInput,
};
use hst_core::engine::MAX_CURVE_POINTS;
use hst_ffi::hst_status::*;
use hst_ffi::*;
use proptest::prelude::*;

const RPM: f64 = TAU / 60.0;

/// The C settings of the core's `cfg`.
fn c_driving(cfg: &DrivingConfig) -> hst_driving_config {
    let mut full_load = [hst_curve_point::default(); HST_MAX_CURVE_POINTS];
    for (slot, &(w, t)) in full_load.iter_mut().zip(&cfg.full_load) {
        *slot = hst_curve_point {
            speed_rad_s: w,
            torque_nm: t,
        };
    }
    hst_driving_config {
        full_pedal_rad_s: cfg.full_pedal_rad_s,
        pedal_dead_band: cfg.pedal_dead_band,
        pedal_exponent: cfg.pedal_exponent,
        speed_limit_rad_s: cfg.speed_limit_rad_s,
        accel_rad_s2: cfg.accel_rad_s2,
        decel_rad_s2: cfg.decel_rad_s2,
        smoothing_s: cfg.smoothing_s,
        inching_dp_pa: cfg.inching_dp_pa,
        stall_speed_rad_s: cfg.stall_speed_rad_s,
        anti_stall_onset_rad_s: cfg.anti_stall_onset_rad_s,
        full_load,
        curve_len: cfg.curve_len as u32,
    }
}

fn init(
    mem: &mut DrivingMem,
    controller: &hst_config,
    cfg: &hst_driving_config,
    omega0: f64,
) -> hst_status {
    // SAFETY: valid memory of its real size, valid configurations.
    unsafe { hst_driving_init(mem.ptr(), HST_DRIVING_SIZE, controller, cfg, omega0) }
}

/// A C step; the output is all −7 unless the step writes it.
fn step(
    d: *mut hst_driving,
    op: &hst_operator,
    s: &hst_drive_state,
) -> (hst_status, hst_driving_output) {
    let mut out = untouched();
    // SAFETY: valid pointers; `d` is the caller's.
    let code = unsafe { hst_driving_step(d, op, s, &mut out) };
    (code, out)
}

fn untouched() -> hst_driving_output {
    hst_driving_output {
        reference: hst_reference {
            omega_rad_s: -7.0,
            omega_dot_rad_s2: -7.0,
            omega_ddot_rad_s3: -7.0,
            omega_dddot_rad_s4: -7.0,
        },
        dp_cap_pa: -7.0,
        demand_rad_s: -7.0,
        status: 7,
    }
}

/// The C output the Rust output must give: field by field, the status bits
/// by their names.
fn expected(o: &DrivingOutput) -> hst_driving_output {
    let s = &o.status;
    let bits = [
        (s.speed_limited, HST_DRIVING_SPEED_LIMITED),
        (s.flow_limited, HST_DRIVING_FLOW_LIMITED),
        (s.anti_stall, HST_DRIVING_ANTI_STALL),
        (s.ramp_limited, HST_DRIVING_RAMP_LIMITED),
    ];
    hst_driving_output {
        reference: hst_reference {
            omega_rad_s: o.reference.omega_rad_s,
            omega_dot_rad_s2: o.reference.omega_dot,
            omega_ddot_rad_s3: o.reference.omega_ddot,
            omega_dddot_rad_s4: o.reference.omega_dddot,
        },
        dp_cap_pa: o.dp_cap_pa,
        demand_rad_s: o.demand_rad_s,
        status: bits.iter().filter(|(on, _)| *on).fold(0, |a, (_, b)| a | b),
    }
}

/// Equal text is equal bits (`{:?}` prints the shortest round-trip string).
fn same(c: &hst_driving_output, rust: &DrivingOutput) -> bool {
    format!("{c:?}") == format!("{:?}", expected(rust))
}

fn c_operator(op: &OperatorInput) -> hst_operator {
    hst_operator {
        pedal: op.pedal,
        direction: op.direction.sign() as i32,
        inching: op.inching,
    }
}

/// The operator the C one is, by the header's words: 1 forward, −1
/// reverse, any other lever value neutral.
fn rust_operator(op: &hst_operator) -> OperatorInput {
    OperatorInput {
        pedal: op.pedal,
        direction: match op.direction {
            1 => Direction::Forward,
            -1 => Direction::Reverse,
            _ => Direction::Neutral,
        },
        inching: op.inching,
    }
}

fn c_state(s: &DriveState) -> hst_drive_state {
    hst_drive_state {
        pump_speed_rad_s: s.pump_speed_rad_s,
        alpha_p: s.alpha_p,
        omega_rad_s: s.omega_rad_s,
        tau_u_hat_nm: s.tau_u_hat_nm,
    }
}

/// The Rust driving functions hst_driving_init makes of `d` for the
/// default controller.
fn rust_of(d: &hst_driving_config, omega0: f64) -> DrivingFunctions {
    let c = default_config()
        .to_valid_controller_config()
        .expect("valid");
    DrivingFunctions::try_new(
        d.to_driving_config(),
        c.nominal,
        c.u_md,
        c.dp_ref_max_pa,
        c.sample_time_s,
        omega0,
    )
    .expect("valid")
}

#[test]
fn defaults_are_the_scenario_operator_on_the_reference_vehicle() {
    let d = default_driving_config();
    assert_eq!(d, hst_driving_config::default());
    let s = c_default_scenario(&[]);
    let want = s
        .operator
        .clone()
        .unwrap_or_default()
        .to_driving_config(&s.plant, &s.engine.full_load_torque);
    let got = d.to_valid_driving_config().expect("valid defaults");
    assert_eq!(format!("{got:?}"), format!("{want:?}"), "bit for bit");
    // the figures hst_driving_config_default's comment states
    for (value, stated) in [
        (d.full_pedal_rad_s, 162.04),
        (d.speed_limit_rad_s, 162.04),
        (d.accel_rad_s2, 41.667),
        (d.decel_rad_s2, 62.5),
        (d.inching_dp_pa, 5e6),
        (d.stall_speed_rad_s, 115.19),
        (d.anti_stall_onset_rad_s, 157.08),
    ] {
        assert!((value - stated).abs() <= 0.005, "{value} against {stated}");
    }
    assert_eq!(d.curve_len, 4);
    assert_eq!(d.full_load[1].torque_nm, 420.0);
    assert_eq!(d.full_load[1].speed_rad_s, 1400.0 * RPM);
    // SAFETY: null is allowed.
    unsafe { hst_driving_config_default(std::ptr::null_mut()) };
}

#[test]
fn sizes_and_alignment() {
    assert!(hst_driving_size() <= HST_DRIVING_SIZE);
    assert!(hst_driving_size() > std::mem::size_of::<DrivingFunctions>());
    assert_eq!(hst_driving_align(), HST_DRIVING_ALIGN);
    assert_eq!(HST_MAX_CURVE_POINTS, MAX_CURVE_POINTS);
}

/// The operator at sample `k` (1 kHz) of a 9 s sequence: the pedal floored
/// forward, inching, a shuttle to reverse at speed, neutral, half pedal
/// forward; the lever sometimes a value that is none of the three (C) and
/// neutral (Rust).
fn operator_at(k: usize) -> (hst_operator, OperatorInput) {
    let t = k as f64 * 1e-3;
    let pedal = (t / 0.5).min(1.0);
    let inching = if (2.0..3.0).contains(&t) { 0.7 } else { 0.0 };
    let (c_dir, dir) = match t {
        t if t < 4.0 => (HST_DIRECTION_FORWARD, Direction::Forward),
        t if t < 6.0 => (HST_DIRECTION_REVERSE, Direction::Reverse),
        t if t < 6.5 => (HST_DIRECTION_NEUTRAL, Direction::Neutral),
        t if t < 7.0 => (5, Direction::Neutral),
        _ => (HST_DIRECTION_FORWARD, Direction::Forward),
    };
    let pedal = if t >= 7.0 { 0.5 } else { pedal };
    (
        hst_operator {
            pedal,
            direction: c_dir,
            inching,
        },
        OperatorInput {
            pedal,
            direction: dir,
            inching,
        },
    )
}

/// Along the sequence of [`operator_at`], with a drive that follows the
/// reference, an engine that sags to 1150 rpm for a second, a load and a
/// speed limit below full pedal, the C step is the Rust step bit for bit;
/// every status bit occurs; a copy of the memory carries on identically;
/// after a reset both start again alike.
#[test]
fn the_c_step_is_the_rust_step_bit_for_bit() {
    let c = default_config();
    let d = hst_driving_config {
        speed_limit_rad_s: 120.0,
        ..default_driving_config()
    };
    let mut mem = DrivingMem::new();
    assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
    let mut rust = rust_of(&d, 0.0);
    let mut seen = 0;
    let mut omega = 0.0;
    for pass in 0..2 {
        for k in 0..9000 {
            let (c_op, op) = operator_at(k);
            let t = k as f64 * 1e-3;
            let pump_rpm = if (1.0..2.0).contains(&t) {
                1150.0
            } else {
                2000.0
            };
            let state = DriveState {
                pump_speed_rad_s: pump_rpm * RPM,
                alpha_p: (0.02 + omega / 200.0_f64).abs().min(1.0),
                omega_rad_s: if k == 0 { f64::NAN } else { omega },
                tau_u_hat_nm: if k == 0 { f64::NAN } else { 60.0 },
            };
            let want = rust.step(&op, &state);
            let (code, out) = step(mem.ptr(), &c_op, &c_state(&state));
            assert_eq!(code, HST_OK, "sample {k}");
            assert!(same(&out, &want), "sample {k}: {out:?}\n{want:?}");
            seen |= out.status;
            omega = out.reference.omega_rad_s;
            if pass == 0 && k == 4321 {
                // a copy of the bytes is a second instance in the same state
                let mut twin = DrivingMem::new();
                twin.0 = mem.0;
                let (c_op, _) = operator_at(k + 1);
                let s = c_state(&state);
                assert_eq!(
                    format!("{:?}", step(twin.ptr(), &c_op, &s)),
                    format!("{:?}", step(mem.ptr(), &c_op, &s))
                );
                rust.step(&operator_at(k + 1).1, &state);
            }
        }
        // SAFETY: an initialised handle.
        assert_eq!(unsafe { hst_driving_reset(mem.ptr(), 3.0) }, HST_OK);
        rust.reset(3.0);
        omega = 3.0;
    }
    for bit in [
        HST_DRIVING_SPEED_LIMITED,
        HST_DRIVING_FLOW_LIMITED,
        HST_DRIVING_ANTI_STALL,
        HST_DRIVING_RAMP_LIMITED,
    ] {
        assert_ne!(seen & bit, 0, "status bit {bit} never set");
    }
}

/// The ECU loop in C (hst_driving_step, then hst_controller_step_capped
/// with its reference and cap, its ω̂_M and τ̂_U into the next drive state)
/// is the Rust loop (`DrivingFunctions::step`, `DriveController::step_capped`)
/// bit for bit, along the measurements of a simulated run under an
/// operator (floored, inching, shuttle at full speed) with an engine of
/// 100 N·m, whose anti-stall cap is the lower one at speed.
#[test]
fn the_c_loop_is_the_rust_loop_along_a_run_under_the_operator() {
    let s = c_default_scenario(&[
        "duration_s=10.0",
        "operator={pedal=[[0.0,0.0],[0.5,1.0]], direction=[[0.0,1.0],[6.5,-1.0]], \
         inching=[[0.0,0.0],[1.0,0.0],[1.2,0.8],[1.8,0.8],[2.0,0.0]]}",
        "engine.full_load_torque=[[800.0,100.0],[2200.0,100.0]]",
    ]);
    let cfg = s.controller_config();
    let operator = s.operator.clone().expect("[operator]");
    let dcfg = operator.to_driving_config(&s.plant, &s.engine.full_load_torque);
    let view = operator.view().expect("inline tables");
    let (rows, _) = hst_sim::runner::run(&s).expect("the run");
    let meas = measurements(&rows, cfg.encoder_counts_per_rev);
    let c = default_config();
    assert_eq!(c.to_valid_controller_config().expect("valid"), cfg);
    let d = c_driving(&dcfg);
    assert_eq!(d.to_valid_driving_config().expect("valid"), dcfg);

    let mut rust_d = DrivingFunctions::try_new(
        dcfg,
        cfg.nominal,
        cfg.u_md,
        cfg.dp_ref_max_pa,
        cfg.sample_time_s,
        0.0,
    )
    .expect("valid");
    let mut rust_c = DriveController::new(cfg).expect("valid");
    let (mut dmem, mut cmem) = (DrivingMem::new(), Mem::new());
    assert_eq!(init(&mut dmem, &c, &d, 0.0), HST_OK);
    // SAFETY: valid memory and configuration.
    assert_eq!(
        unsafe { hst_controller_init(cmem.ptr(), HST_CONTROLLER_SIZE, &c) },
        HST_OK
    );
    let mut out = hst_output {
        omega_hat_rad_s: f64::NAN,
        tau_u_hat_nm: f64::NAN,
        ..hst_output::default()
    };
    let (mut anti_stall, mut capped, mut fastest) = (0, 0, 0.0_f64);
    for (k, m) in meas.iter().enumerate() {
        let t = k as f64 * cfg.sample_time_s;
        assert!((rows[k].t_s - t).abs() < 1e-9, "a row per sample");
        let op = view.at(t);
        let state = hst_drive_state {
            pump_speed_rad_s: m.pump_speed_rad_s,
            alpha_p: m.alpha_p,
            omega_rad_s: out.omega_hat_rad_s,
            tau_u_hat_nm: out.tau_u_hat_nm,
        };
        let want_d = rust_d.step(&op, &DriveState::from(&state));
        let (code, dr) = step(dmem.ptr(), &c_operator(&op), &state);
        assert_eq!(code, HST_OK, "sample {k}");
        assert!(same(&dr, &want_d), "sample {k}");
        let want = rust_c.step_capped(&Measurements::from(m), &want_d.reference, want_d.dp_cap_pa);
        // SAFETY: valid pointers to an initialised controller.
        let code = unsafe {
            hst_controller_step_capped(cmem.ptr(), m, &dr.reference, dr.dp_cap_pa, &mut out)
        };
        assert_eq!(code, HST_OK, "sample {k}");
        assert_eq!(
            format!("{out:?}"),
            format!("{:?}", hst_output::from(&want)),
            "sample {k}"
        );
        assert_eq!(out.status & HST_STATUS_FAULT, 0, "sample {k}");
        anti_stall += usize::from(dr.status & HST_DRIVING_ANTI_STALL != 0);
        capped += usize::from(out.status & HST_STATUS_DP_REF_LIMITED != 0);
        fastest = fastest.max(dr.reference.omega_rad_s.abs());
    }
    assert!(anti_stall > 100, "anti-stall at {anti_stall} samples");
    assert!(capped > 10, "the cap bit at {capped} samples");
    // and the loop drove as the simulation's did: as fast, within 5 %
    let sim_fastest = rows
        .iter()
        .map(|r| r.omega_ref_rad_s.abs())
        .fold(0.0, f64::max);
    assert!(
        (fastest - sim_fastest).abs() < 0.05 * sim_fastest,
        "{fastest} here, {sim_fastest} in the simulation"
    );
}

/// `c` with `field` set to `value` (`curve_len`: its integer part, at most
/// u32::MAX; `full_load`: the second point's speed).
fn set(c: &mut hst_driving_config, field: DrivingField, value: f64) {
    use DrivingField as F;
    match field {
        F::FullPedal => c.full_pedal_rad_s = value,
        F::PedalDeadBand => c.pedal_dead_band = value,
        F::PedalExponent => c.pedal_exponent = value,
        F::SpeedLimit => c.speed_limit_rad_s = value,
        F::Accel => c.accel_rad_s2 = value,
        F::Decel => c.decel_rad_s2 = value,
        F::Smoothing => c.smoothing_s = value,
        F::InchingDp => c.inching_dp_pa = value,
        F::StallSpeed => c.stall_speed_rad_s = value,
        F::AntiStallOnset => c.anti_stall_onset_rad_s = value,
        F::CurveLen => c.curve_len = value as u32,
        F::FullLoad => c.full_load[1].speed_rad_s = value,
    }
}

/// Values that break each field's rule in the defaults (the onset against
/// the stall speed, 1100 rpm; the curve's second speed against its first
/// and third, 1000 and 1800 rpm).
fn bad_values(field: DrivingField) -> Vec<f64> {
    let special = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    let mut v = match field {
        DrivingField::PedalDeadBand => vec![-1e-12, 1.0, 7.0],
        DrivingField::PedalExponent => vec![0.999, 5.001, 0.0],
        DrivingField::InchingDp => vec![-1e-300, -1.0],
        DrivingField::AntiStallOnset => vec![1100.0 * RPM, 0.0, -1.0],
        DrivingField::CurveLen => return vec![17.0, 1e3, f64::from(u32::MAX)],
        DrivingField::FullLoad => vec![1000.0 * RPM, 500.0 * RPM, 1800.0 * RPM],
        _ => vec![0.0, -0.0, -1.0, -f64::MAX],
    };
    v.extend(special);
    v
}

/// Each field broken in turn is refused by hst_driving_config_check and
/// hst_driving_init with its name and the code of its rule, and a good
/// instance there before is no longer usable; the edges of each rule pass.
#[test]
fn every_bad_setting_is_refused_by_its_name() {
    let c = default_config();
    assert_passes_and_refuses_null(&default_driving_config());
    let mut mem = DrivingMem::new();
    let op = hst_operator::default();
    let s = hst_drive_state::default();
    for field in DrivingField::ALL {
        let code = match field.rule() {
            DrivingRule::Positive => HST_ERR_CONFIG_NOT_POSITIVE,
            DrivingRule::NonNegative => HST_ERR_CONFIG_NEGATIVE,
            _ => HST_ERR_CONFIG_OUT_OF_RANGE,
        };
        for bad in bad_values(field) {
            let mut d = default_driving_config();
            set(&mut d, field, bad);
            let want = (code, field.name().to_string());
            assert_eq!(check(&d), want, "{field:?} = {bad}");
            assert_eq!(init(&mut mem, &c, &default_driving_config(), 0.0), HST_OK);
            assert_eq!(init(&mut mem, &c, &d, 0.0), code, "{field:?} = {bad}");
            assert_eq!(step(mem.ptr(), &op, &s).0, HST_ERR_NOT_INITIALISED);
        }
    }
    // a negative torque; a point beyond curve_len is not read
    let mut d = default_driving_config();
    d.full_load[3].torque_nm = -1.0;
    assert_eq!(
        check(&d),
        (HST_ERR_CONFIG_OUT_OF_RANGE, "full_load".to_string())
    );
    let mut d = default_driving_config();
    d.full_load[4] = hst_curve_point {
        speed_rad_s: f64::NAN,
        torque_nm: -1.0,
    };
    assert_eq!(check(&d), (HST_OK, String::new()));
    for (field, good) in [
        (DrivingField::PedalDeadBand, 0.0),
        (DrivingField::PedalDeadBand, 0.99),
        (DrivingField::PedalExponent, 1.0),
        (DrivingField::PedalExponent, 5.0),
        (DrivingField::InchingDp, 0.0),
        (DrivingField::CurveLen, 0.0),
        (DrivingField::CurveLen, 16.0),
        (DrivingField::AntiStallOnset, 1100.01 * RPM),
    ] {
        let mut d = default_driving_config();
        set(&mut d, field, good);
        if field == DrivingField::CurveLen && good == 16.0 {
            for (i, p) in d.full_load.iter_mut().enumerate() {
                p.speed_rad_s = 100.0 + i as f64;
            }
        }
        assert_eq!(check(&d), (HST_OK, String::new()), "{field:?} = {good}");
        assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
    }
}

/// The controller's configuration is checked first, as hst_controller_init
/// does; then the settings; then the initial speed.
#[test]
fn init_checks_the_controller_then_the_settings_then_the_speed() {
    let mut mem = DrivingMem::new();
    let d = default_driving_config();
    let mut bad_d = d;
    bad_d.smoothing_s = 0.0;
    let mut bad_c = default_config();
    bad_c.sample_time_s = 0.0;
    let (want, _) = check(&bad_c);
    assert_eq!(want, HST_ERR_CONFIG_NOT_POSITIVE);
    assert_eq!(init(&mut mem, &bad_c, &bad_d, f64::NAN), want);
    bad_c = default_config();
    bad_c.law = 99;
    assert_eq!(init(&mut mem, &bad_c, &d, 0.0), HST_ERR_CONFIG_UNKNOWN_ENUM);
    let c = default_config();
    assert_eq!(
        init(&mut mem, &c, &bad_d, f64::NAN),
        HST_ERR_CONFIG_NOT_POSITIVE
    );
    for w in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
        assert_eq!(init(&mut mem, &c, &d, w), HST_ERR_REFERENCE_NOT_FINITE);
        let (code, _) = step(
            mem.ptr(),
            &hst_operator::default(),
            &hst_drive_state::default(),
        );
        assert_eq!(code, HST_ERR_NOT_INITIALISED, "a failed init invalidates");
    }
    // at rest at a speed: the reference starts there
    assert_eq!(init(&mut mem, &c, &d, -12.5), HST_OK);
    let (code, out) = step(
        mem.ptr(),
        &hst_operator::default(),
        &hst_drive_state::default(),
    );
    assert_eq!(code, HST_OK);
    assert!(out.reference.omega_rad_s < -12.0, "{out:?}");
}

#[test]
fn null_misaligned_small_and_uninitialised_memory_is_refused() {
    let (c, d) = (default_config(), default_driving_config());
    let mut mem = DrivingMem::new();
    let null = std::ptr::null_mut::<hst_driving>();
    let (op, s) = (hst_operator::default(), hst_drive_state::default());
    // SAFETY: every pointer null or valid; sizes the real ones or smaller.
    unsafe {
        assert_eq!(
            hst_driving_init(null, HST_DRIVING_SIZE, &c, &d, 0.0),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_driving_init(mem.ptr(), HST_DRIVING_SIZE, std::ptr::null(), &d, 0.0),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_driving_init(mem.ptr(), HST_DRIVING_SIZE, &c, std::ptr::null(), 0.0),
            HST_ERR_NULL
        );
        mem.0.fill(0xAB);
        for offset in [1, 2, 4] {
            let odd = mem.0.as_mut_ptr().add(offset).cast::<hst_driving>();
            assert_eq!(
                hst_driving_init(odd, HST_DRIVING_SIZE - 8, &c, &d, 0.0),
                HST_ERR_MISALIGNED
            );
            assert_eq!(step(odd, &op, &s).0, HST_ERR_MISALIGNED);
            assert_eq!(hst_driving_reset(odd, 0.0), HST_ERR_MISALIGNED);
        }
        assert_eq!(
            hst_driving_init(mem.ptr(), hst_driving_size() - 1, &c, &d, 0.0),
            HST_ERR_BUFFER_TOO_SMALL
        );
        assert!(mem.0.iter().all(|&b| b == 0xAB), "memory not touched");
        // garbage and zeroes are not driving functions
        assert_eq!(step(mem.ptr(), &op, &s).0, HST_ERR_NOT_INITIALISED);
        assert_eq!(hst_driving_reset(mem.ptr(), 0.0), HST_ERR_NOT_INITIALISED);
        mem.0.fill(0);
        assert_eq!(step(mem.ptr(), &op, &s).0, HST_ERR_NOT_INITIALISED);
        assert_eq!(step(null, &op, &s).0, HST_ERR_NULL);
        assert_eq!(hst_driving_reset(null, 0.0), HST_ERR_NULL);
        // exactly the size is enough
        assert_eq!(
            hst_driving_init(mem.ptr(), hst_driving_size(), &c, &d, 0.0),
            HST_OK
        );
    }
}

/// A refused step or reset changes nothing: the next good step is a fresh
/// instance's, the outputs are untouched. Inputs and outputs may sit at
/// any address.
#[test]
fn step_and_reset_arguments_are_checked_before_anything_runs() {
    let (c, d) = (default_config(), default_driving_config());
    let mut mem = DrivingMem::new();
    assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
    let dp = mem.ptr();
    let mut rust = rust_of(&default_driving_config(), 0.0);
    let op = hst_operator {
        pedal: 1.0,
        direction: HST_DIRECTION_FORWARD,
        inching: 0.0,
    };
    let s = hst_drive_state {
        pump_speed_rad_s: 2000.0 * RPM,
        alpha_p: 0.6,
        omega_rad_s: f64::NAN,
        tau_u_hat_nm: f64::NAN,
    };
    for k in 0..500 {
        if k % 100 == 50 {
            let mut out = untouched();
            // SAFETY: one null pointer in each call, the others valid.
            unsafe {
                assert_eq!(
                    hst_driving_step(dp, std::ptr::null(), &s, &mut out),
                    HST_ERR_NULL
                );
                assert_eq!(
                    hst_driving_step(dp, &op, std::ptr::null(), &mut out),
                    HST_ERR_NULL
                );
                assert_eq!(
                    hst_driving_step(dp, &op, &s, std::ptr::null_mut()),
                    HST_ERR_NULL
                );
                for w in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    assert_eq!(hst_driving_reset(dp, w), HST_ERR_REFERENCE_NOT_FINITE);
                }
            }
            assert_eq!(format!("{out:?}"), format!("{:?}", untouched()));
        }
        let want = rust.step(&rust_operator(&op), &DriveState::from(&s));
        // inputs and output at odd addresses, as a packed C buffer may hold them
        let mut buf = vec![0u8; 3 * 64 + 3];
        let base = buf.as_mut_ptr();
        let (po, ps, pout) = (
            base.wrapping_add(1).cast::<hst_operator>(),
            base.wrapping_add(65).cast::<hst_drive_state>(),
            base.wrapping_add(131).cast::<hst_driving_output>(),
        );
        // SAFETY: each pointer has room for its struct within `buf`; read and
        // written unaligned.
        let out = unsafe {
            po.write_unaligned(op);
            ps.write_unaligned(s);
            assert_eq!(hst_driving_step(dp, po, ps, pout), HST_OK);
            pout.read_unaligned()
        };
        assert!(same(&out, &want), "sample {k}");
    }
}

/// Settings far from any machine can make the reference non-finite (lags
/// of 1e-200 s: their discretisation overflows): the step says so and
/// writes nothing, as the Rust step gives NaN.
#[test]
fn a_reference_that_comes_out_non_finite_is_refused() {
    let c = default_config();
    let mut d = default_driving_config();
    d.smoothing_s = 1e-200;
    assert_eq!(check(&d), (HST_OK, String::new()));
    let mut mem = DrivingMem::new();
    assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
    let mut rust = DrivingFunctions::try_new(
        d.to_driving_config(),
        c.to_valid_controller_config().expect("valid").nominal,
        c.u_md,
        c.dp_ref_max_pa,
        c.sample_time_s,
        0.0,
    )
    .expect("valid settings");
    let op = hst_operator {
        pedal: 1.0,
        direction: HST_DIRECTION_FORWARD,
        inching: 0.0,
    };
    let s = hst_drive_state::default();
    let want = rust.step(&rust_operator(&op), &DriveState::from(&s));
    assert!(want.reference.omega_rad_s.is_nan(), "{want:?}");
    let (code, out) = step(mem.ptr(), &op, &s);
    assert_eq!(code, HST_ERR_REFERENCE_NOT_FINITE);
    assert_eq!(format!("{out:?}"), format!("{:?}", untouched()));
}

/// A double as a fuzzer picks it: mostly ordinary, sometimes special.
fn any_value(ordinary: std::ops::Range<f64>) -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => ordinary,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(0.0),
        1 => Just(5e-324),
        1 => Just(-5e-324),
    ]
}

/// An operator and a drive state as hostile inputs may give them.
fn any_input() -> impl Strategy<Value = (hst_operator, hst_drive_state)> {
    (
        any_value(-0.5..1.5),
        prop_oneof![4 => -1..=1i32, 1 => any::<i32>()],
        any_value(-0.5..1.5),
        any_value(0.0..300.0),
        any_value(-1.2..1.2),
        any_value(-200.0..200.0),
        any_value(-2000.0..2000.0),
    )
        .prop_map(|(pedal, direction, inching, pump, alpha, omega, tau)| {
            (
                hst_operator {
                    pedal,
                    direction,
                    inching,
                },
                hst_drive_state {
                    pump_speed_rad_s: pump,
                    alpha_p: alpha,
                    omega_rad_s: omega,
                    tau_u_hat_nm: tau,
                },
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Hostile operators and drive states (NaN, ±inf, ±f64::MAX, values
    /// beyond the pedals' and the lever's range) on the defaults: every step
    /// is HST_OK with a finite reference and demand and a cap ≥ 0, and is the
    /// Rust step, bit for bit. Never a panic.
    #[test]
    fn hostile_inputs_give_finite_outputs(inputs in prop::collection::vec(any_input(), 1..400)) {
        let (c, d) = (default_config(), default_driving_config());
        let mut mem = DrivingMem::new();
        prop_assert_eq!(init(&mut mem, &c, &d, 0.0), HST_OK);
        let mut rust = rust_of(&default_driving_config(), 0.0);
        for (k, (op, s)) in inputs.iter().enumerate() {
            let want = rust.step(&rust_operator(op), &DriveState::from(s));
            let (code, out) = step(mem.ptr(), op, s);
            prop_assert_eq!(code, HST_OK, "sample {}", k);
            let r = &out.reference;
            prop_assert!(
                [r.omega_rad_s, r.omega_dot_rad_s2, r.omega_ddot_rad_s3, r.omega_dddot_rad_s4,
                 out.demand_rad_s, out.dp_cap_pa]
                    .iter()
                    .all(|v| v.is_finite()),
                "sample {}: {:?}", k, out
            );
            prop_assert!(out.dp_cap_pa >= 0.0, "sample {}: {:?}", k, out);
            prop_assert!(same(&out, &want), "sample {}", k);
        }
    }
}
