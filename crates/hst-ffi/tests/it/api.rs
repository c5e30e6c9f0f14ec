//! The C API from Rust: the defaults against the `paper` scenario, every
//! law against its scenario, the error paths, and the FFI step against the
//! Rust controller.

use crate::common::{c_default_scenario, check, default_config, error_name, Mem};
use std::ffi::CStr;

use hst_core::controller::{ControllerConfig, DriveController, Measurements};
use hst_core::trajectory::SpeedReference;
use hst_ffi::hst_status::*;
use hst_ffi::*;

/// A change to a configuration.
type Edit = fn(&mut hst_config);

/// The `paper` scenario's controller with what hst_config_default selects
/// (the paper's front end, the first-order torque filter, no pressure
/// priority: stated, so that
/// the comparison does not depend on the scenario's choice), then `sets`.
fn scenario_config(sets: &[&str]) -> ControllerConfig {
    c_default_scenario(sets).controller_config()
}

/// Field by field, and bit for bit (`{:?}` prints the shortest string that
/// round-trips, so equal text is equal bits).
fn assert_same(ffi: &ControllerConfig, sim: &ControllerConfig) {
    let n = (&ffi.nominal, &sim.nominal);
    macro_rules! fields {
        ($a:expr, $b:expr; $($f:ident),* $(,)?) => {
            $(assert_eq!(
                format!("{:?}", $a.$f),
                format!("{:?}", $b.$f),
                concat!("field ", stringify!($f))
            );)*
        };
    }
    fields!(n.0, n.1;
        pump_displacement_m3_per_rad, motor_displacement_m3_per_rad, capacitance_m3_per_pa,
        internal_leakage_m3_per_s_pa, external_leakage_a_m3_per_s_pa,
        external_leakage_b_m3_per_s_pa, charge_pressure_pa, pump_time_constant_s,
        motor_time_constant_s, motor_min_displacement, inertia_kg_m2, damping_nm_s_per_rad,
        motor_friction_nm, gearbox_friction_nm, gearbox_ratio, friction_smoothing_rad_s,
        load_torque_nm);
    fields!(ffi, sim;
        sample_time_s, law, observer_s_b1_per_s, observer_s_b2_per_s, encoder_counts_per_rev,
        speed_method, speed_estimator_bandwidth_rad_s, pump_speed_estimator_bandwidth_rad_s,
        u_md, dp_ref_max_pa, reference_torque_filter_s, estimator, reference_torque_filter);
    let s = (&ffi.supervision, &sim.supervision);
    fields!(s.0, s.1;
        pressure_min_pa, pressure_max_pa, charge_pressure_pa, low_line_tolerance_pa,
        angle_tolerance, motor_min_displacement, pump_speed_max_rad_s, encoder_max_step,
        frozen_time_s, ramp_to_neutral_s, leakage_max_m3_s, disturbance_torque_max_nm);
    // and nothing else
    assert_eq!(ffi, sim);
}

/// The `paper` scenario with the Kalman front end and hst_config_default's
/// kalman_* values (the scenario's own leakage-coefficient walk is
/// 0.001 L/min/bar/√s, the C default 0.0001).
const KALMAN: &[&str] = &[
    "controller.estimator=kalman",
    "controller.kalman.leakage_coefficient_walk_l_min_bar_per_sqrt_s=0.0001",
];

/// [`KALMAN`] and the critically damped torque filter.
const KALMAN_CRITICALLY_DAMPED: &[&str] = &[
    "controller.estimator=kalman",
    "controller.kalman.leakage_coefficient_walk_l_min_bar_per_sqrt_s=0.0001",
    "controller.pressure_reference.torque_filter=critically-damped",
];

fn kalman_critically_damped(c: &mut hst_config) {
    c.estimator = HST_ESTIMATOR_KALMAN;
    c.reference_torque_filter = HST_TORQUE_FILTER_CRITICALLY_DAMPED;
}

#[test]
fn defaults_are_the_paper_scenario() {
    let cfg = default_config();
    assert_eq!(cfg, hst_config::default());
    let ffi = cfg.to_valid_controller_config().expect("valid defaults");
    assert_same(&ffi, &scenario_config(&[]));
}

#[test]
fn every_law_and_option_is_its_scenario() {
    let cases: [(&[&str], Edit); 11] = [
        (&["controller.kind=smc"], |c| c.law = HST_LAW_SMC),
        (&["controller.kind=inverse-dynamics"], |c| {
            c.law = HST_LAW_INVERSE_DYNAMICS
        }),
        (&["controller.kind=super-twisting"], |c| {
            c.law = HST_LAW_SUPER_TWISTING
        }),
        (&["controller.kind=pi-scheduled"], |c| {
            c.law = HST_LAW_PI_SCHEDULED
        }),
        (&["controller.smc.switching=sign"], |c| {
            c.switching = HST_SWITCHING_SIGN
        }),
        (
            &["controller.kind=smc", "controller.smc.switching=sign"],
            |c| {
                c.law = HST_LAW_SMC;
                c.switching = HST_SWITCHING_SIGN;
            },
        ),
        (&["controller.speed_estimator.method=difference"], |c| {
            c.speed_method = HST_SPEED_DIFFERENCE
        }),
        (KALMAN, |c| c.estimator = HST_ESTIMATOR_KALMAN),
        (
            &["controller.pressure_reference.torque_filter=critically-damped"],
            |c| c.reference_torque_filter = HST_TORQUE_FILTER_CRITICALLY_DAMPED,
        ),
        (KALMAN_CRITICALLY_DAMPED, kalman_critically_damped),
        (&["controller.smc.pressure_priority=true"], |c| {
            c.smc_pressure_priority = HST_PRESSURE_PRIORITY_ON
        }),
    ];
    for (sets, set) in cases {
        let mut cfg = default_config();
        set(&mut cfg);
        let ffi = cfg.to_valid_controller_config().expect("valid");
        assert_same(&ffi, &scenario_config(sets));
    }
}

#[test]
fn sizes_and_alignment() {
    assert!(hst_controller_size() <= HST_CONTROLLER_SIZE);
    assert!(hst_controller_size() > std::mem::size_of::<DriveController>());
    assert_eq!(hst_controller_align(), HST_CONTROLLER_ALIGN);
}

#[test]
fn every_code_has_its_name() {
    for code in hst_status::ALL {
        assert_eq!(error_name(code as i32), format!("{code:?}"));
        assert_eq!(hst_status::from_code(code as i32), Some(code));
    }
    assert_eq!(error_name(1), "HST_ERR_UNKNOWN");
    assert_eq!(error_name(-13), "HST_ERR_UNKNOWN");
    assert_eq!(error_name(i32::MIN), "HST_ERR_UNKNOWN");
}

#[test]
fn invalid_configurations_name_the_kind_and_the_field() {
    assert_eq!(check(&default_config()), (HST_OK, String::new()));
    fn pi(c: &mut hst_config) {
        c.law = HST_LAW_PI_SCHEDULED;
    }
    fn twisting(c: &mut hst_config) {
        c.law = HST_LAW_SUPER_TWISTING;
    }
    fn kalman(c: &mut hst_config) {
        c.estimator = HST_ESTIMATOR_KALMAN;
    }
    // `field = value` (after `pre`: the law or front end that reads the
    // field) is refused with `code`, naming the field
    macro_rules! refused {
        ($pre:ident, $field:ident = $value:expr, $code:expr) => {
            (
                |c: &mut hst_config| {
                    $pre(c);
                    c.$field = $value;
                },
                $code,
                stringify!($field),
            )
        };
        ($field:ident = $value:expr, $code:expr) => {
            (
                |c: &mut hst_config| c.$field = $value,
                $code,
                stringify!($field),
            )
        };
    }
    let cases: [(Edit, hst_status, &str); 42] = [
        refused!(sample_time_s = 0.0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(sample_time_s = f64::NAN, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(inertia_kg_m2 = -1.0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(damping_nm_s_per_rad = -1.0, HST_ERR_CONFIG_NEGATIVE),
        refused!(capacitance_m3_per_pa = 0.0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(u_md = 1.5, HST_ERR_CONFIG_OUT_OF_RANGE),
        refused!(motor_min_displacement = 1.0, HST_ERR_CONFIG_OUT_OF_RANGE),
        refused!(encoder_counts_per_rev = 0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(smc_lambda_p_per_s = 0.0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(smc_eta_p_pa_per_s2 = -1.0, HST_ERR_CONFIG_NEGATIVE),
        refused!(
            smc_time_constant_ratio_min = 1.2,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            smc_time_constant_ratio_max = 0.9,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            smc_boundary_layer_m_rad_per_s2 = 0.0,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            twisting,
            super_twisting_beta_m_rad_per_s4 = -1.0,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            pi,
            pi_ki_high_per_s = f64::INFINITY,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(pi, pi_corner_fraction = 0.0, HST_ERR_CONFIG_NOT_POSITIVE),
        refused!(observer_s_b2_per_s = 1000.0, HST_ERR_CONFIG_OUT_OF_RANGE),
        refused!(
            supervision_pressure_max_pa = -2e5,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            supervision_encoder_max_step_counts = 0,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            supervision_leakage_max_m3_s = f64::NAN,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            supervision_disturbance_torque_max_nm = 0.0,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(law = 5, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(switching = -1, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(speed_method = 2, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(estimator = 2, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(estimator = -1, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(reference_torque_filter = 2, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(smc_pressure_priority = 2, HST_ERR_CONFIG_UNKNOWN_ENUM),
        refused!(
            kalman,
            kalman_pressure_noise_std_pa = f64::NAN,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            kalman,
            kalman_pressure_noise_std_pa = 0.0,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            kalman,
            kalman_pressure_noise_std_pa = 0.5,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ), // below 1 Pa
        refused!(
            kalman,
            kalman_leakage_walk_m3_s_per_sqrt_s = -1e-7,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            kalman,
            kalman_leakage_walk_m3_s_per_sqrt_s = 11.0,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            kalman,
            kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s = f64::NAN,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            kalman,
            kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s = 1e-6,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            kalman,
            kalman_torque_walk_nm_per_sqrt_s = -1.0,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            kalman,
            kalman_torque_walk_nm_per_sqrt_s = f64::INFINITY,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            kalman,
            kalman_torque_rate_walk_nm_s_per_sqrt_s = f64::NAN,
            HST_ERR_CONFIG_NEGATIVE
        ),
        refused!(
            kalman,
            kalman_torque_rate_walk_nm_s_per_sqrt_s = 1e11,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            kalman,
            kalman_leakage_jump_threshold = -25.0,
            HST_ERR_CONFIG_NOT_POSITIVE
        ),
        refused!(
            kalman,
            kalman_leakage_jump_threshold = 0.5,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
        refused!(
            kalman,
            kalman_leakage_jump_threshold = 1e13,
            HST_ERR_CONFIG_OUT_OF_RANGE
        ),
    ];
    for (set, code, field) in cases {
        let mut cfg = default_config();
        set(&mut cfg);
        assert_eq!(check(&cfg), (code, field.to_string()));
        let mut mem = Mem::new();
        // SAFETY: valid memory of the stated size, a valid config.
        assert_eq!(
            unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg) },
            code
        );
    }
    // switching is ignored by the laws without a switching choice
    let mut cfg = default_config();
    cfg.law = HST_LAW_PI_SCHEDULED;
    cfg.switching = 99;
    assert_eq!(check(&cfg).0, HST_OK);
    // the kalman_* settings are checked only with the Kalman front end
    let mut cfg = default_config();
    cfg.kalman_pressure_noise_std_pa = f64::NAN;
    cfg.kalman_leakage_jump_threshold = -1.0;
    assert_eq!(check(&cfg), (HST_OK, String::new()));
    cfg.estimator = HST_ESTIMATOR_KALMAN;
    assert_eq!(
        check(&cfg),
        (
            HST_ERR_CONFIG_NOT_POSITIVE,
            "kalman_pressure_noise_std_pa".to_string()
        )
    );
}

/// The configurations hst_config_check used to accept and
/// hst_controller_step then answered with HST_OK and NaN commands: each is
/// rejected now, naming its field, and no controller is made of it.
#[test]
fn the_configurations_that_gave_nan_commands_are_rejected() {
    let cases: [(Edit, &str); 7] = [
        (
            |c| c.pump_displacement_m3_per_rad = 1e308,
            "pump_displacement_m3_per_rad",
        ),
        (
            |c| c.motor_displacement_m3_per_rad = 1e308,
            "motor_displacement_m3_per_rad",
        ),
        (
            |c| c.capacitance_m3_per_pa = 5e-324,
            "capacitance_m3_per_pa",
        ),
        (|c| c.inertia_kg_m2 = 1e-300, "inertia_kg_m2"),
        (|c| c.damping_nm_s_per_rad = 1e308, "damping_nm_s_per_rad"),
        (|c| c.smc_lambda_p_per_s = 1e200, "smc_lambda_p_per_s"),
        (|c| c.smc_lambda_m_per_s = 1e200, "smc_lambda_m_per_s"),
    ];
    for (set, field) in cases {
        let mut cfg = default_config();
        set(&mut cfg);
        assert_eq!(
            check(&cfg),
            (HST_ERR_CONFIG_OUT_OF_RANGE, field.to_string())
        );
        let mut mem = Mem::new();
        // SAFETY: valid memory of the stated size, a valid config.
        assert_eq!(
            unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg) },
            HST_ERR_CONFIG_OUT_OF_RANGE
        );
        assert_eq!(step(mem.ptr(), 0).0, HST_ERR_NOT_INITIALISED);
    }
}

#[test]
fn the_field_name_is_truncated_to_the_buffer() {
    let mut cfg = default_config();
    cfg.observer_s_b1_per_s = 2000.0; // × 1 ms ≥ 1
    let full = "observer_s_b1_per_s";
    assert_eq!(check(&cfg), (HST_ERR_CONFIG_OUT_OF_RANGE, full.to_string()));
    for size in [1usize, 2, 10, 19, 20, 21, 64] {
        let mut buf = vec![0x55 as std::ffi::c_char; size + 4];
        // SAFETY: `size` writable bytes.
        let code = unsafe { hst_config_check(&cfg, buf.as_mut_ptr(), size) };
        assert_eq!(code, HST_ERR_CONFIG_OUT_OF_RANGE);
        // SAFETY: NUL-terminated within `size` bytes (checked below).
        let got = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_bytes();
        assert_eq!(
            got,
            &full.as_bytes()[..full.len().min(size - 1)],
            "size {size}"
        );
        assert!(
            buf[size..].iter().all(|b| *b == 0x55),
            "wrote past {size} bytes"
        );
    }
    let mut buf = [0 as std::ffi::c_char; 22];
    // null or empty buffers are not written
    // SAFETY: null buffer, zero size.
    unsafe {
        assert_eq!(
            hst_config_check(&cfg, std::ptr::null_mut(), 64),
            HST_ERR_CONFIG_OUT_OF_RANGE
        );
        assert_eq!(
            hst_config_check(&cfg, buf.as_mut_ptr(), 0),
            HST_ERR_CONFIG_OUT_OF_RANGE
        );
        assert_eq!(
            hst_config_check(std::ptr::null(), std::ptr::null_mut(), 0),
            HST_ERR_NULL
        );
    }
}

fn healthy(k: i32) -> (hst_measurements, hst_reference) {
    let ripple = f64::from((k * 37) % 11 - 5) * 100.0;
    (
        hst_measurements {
            p_a_pa: 2e6 + 4e6 + ripple + f64::from(k) * 1e3,
            p_b_pa: 2e6 - ripple,
            encoder_count: k * 3,
            alpha_p: 0.01 + 1e-4 * f64::from(k),
            alpha_m: 0.8 - 1e-5 * f64::from(k),
            pump_speed_rad_s: 209.0,
        },
        hst_reference {
            omega_rad_s: 0.1 * f64::from(k),
            omega_dot_rad_s2: 10.0,
            omega_ddot_rad_s3: 0.0,
            omega_dddot_rad_s4: 0.0,
        },
    )
}

fn step(c: *mut hst_controller, k: i32) -> (hst_status, hst_output) {
    let (m, r) = healthy(k);
    let mut out = hst_output::default();
    // SAFETY: valid pointers; `c` is the caller's.
    let code = unsafe { hst_controller_step(c, &m, &r, &mut out) };
    (code, out)
}

#[test]
fn memory_errors_are_named() {
    let cfg = default_config();
    let null = std::ptr::null_mut::<hst_controller>();
    let mut mem = Mem::new();
    let size = hst_controller_size();
    // SAFETY: every pointer is null or valid for the size stated.
    unsafe {
        assert_eq!(
            hst_controller_init(null, HST_CONTROLLER_SIZE, &cfg),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, std::ptr::null()),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_controller_init(mem.ptr(), size - 1, &cfg),
            HST_ERR_BUFFER_TOO_SMALL
        );
        assert_eq!(
            hst_controller_init(mem.ptr(), 0, &cfg),
            HST_ERR_BUFFER_TOO_SMALL
        );
        for offset in [1, 2, 4] {
            let odd = mem.0.as_mut_ptr().add(offset).cast::<hst_controller>();
            assert_eq!(hst_controller_init(odd, size, &cfg), HST_ERR_MISALIGNED);
            assert_eq!(hst_controller_reset(odd), HST_ERR_MISALIGNED);
            assert_eq!(step(odd, 0).0, HST_ERR_MISALIGNED);
        }
        // none of that touched the memory
        assert!(mem.0.iter().all(|b| *b == 0));
        // exactly the size is enough
        assert_eq!(hst_controller_init(mem.ptr(), size, &cfg), HST_OK);
    }
}

#[test]
fn an_uninitialised_or_null_controller_is_refused() {
    let mut mem = Mem::new(); // zeroed, as static C memory is
    let null = std::ptr::null_mut::<hst_controller>();
    assert_eq!(step(mem.ptr(), 0).0, HST_ERR_NOT_INITIALISED);
    assert_eq!(step(null, 0).0, HST_ERR_NULL);
    // SAFETY: null or zeroed memory of HST_CONTROLLER_SIZE bytes.
    unsafe {
        assert_eq!(hst_controller_reset(mem.ptr()), HST_ERR_NOT_INITIALISED);
        assert_eq!(hst_controller_reset(null), HST_ERR_NULL);
        assert_eq!(hst_controller_status(mem.ptr()), HST_STATUS_NOT_INITIALISED);
        assert_eq!(hst_controller_status(null), HST_STATUS_NOT_INITIALISED);
        assert_eq!(hst_controller_fault(mem.ptr()), HST_FAULT_INVALID_HANDLE);
        assert_eq!(hst_controller_fault(null), HST_FAULT_INVALID_HANDLE);
    }
    // garbage is not a controller either
    mem.0.fill(0xa5);
    assert_eq!(step(mem.ptr(), 0).0, HST_ERR_NOT_INITIALISED);
}

#[test]
fn step_arguments_are_checked_before_anything_runs() {
    let cfg = default_config();
    let mut mem = Mem::new();
    // SAFETY: valid memory and config.
    assert_eq!(
        unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg) },
        HST_OK
    );
    let (m, r) = healthy(0);
    let mut out = hst_output::default();
    // SAFETY: each call has one null pointer, the others valid.
    unsafe {
        assert_eq!(
            hst_controller_step(mem.ptr(), std::ptr::null(), &r, &mut out),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_controller_step(mem.ptr(), &m, std::ptr::null(), &mut out),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_controller_step(mem.ptr(), &m, &r, std::ptr::null_mut()),
            HST_ERR_NULL
        );
    }
    // a non-finite reference: refused, the controller does not advance
    let mut twin = Mem::new();
    // SAFETY: valid memory and config.
    assert_eq!(
        unsafe { hst_controller_init(twin.ptr(), HST_CONTROLLER_SIZE, &cfg) },
        HST_OK
    );
    for k in 0..30 {
        if k == 10 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let (m, mut r) = healthy(k);
                r.omega_dddot_rad_s4 = bad;
                let mut out = hst_output {
                    u_p: 7.0,
                    ..hst_output::default()
                };
                // SAFETY: valid pointers.
                let code = unsafe { hst_controller_step(mem.ptr(), &m, &r, &mut out) };
                assert_eq!(code, HST_ERR_REFERENCE_NOT_FINITE);
                assert_eq!(out.u_p, 7.0, "out untouched");
            }
        }
        let (a, b) = (step(mem.ptr(), k), step(twin.ptr(), k));
        assert_eq!(a.0, HST_OK);
        assert_eq!(format!("{:?}", a.1), format!("{:?}", b.1), "sample {k}");
    }
}

#[test]
fn a_failed_init_invalidates_the_old_controller() {
    let mut cfg = default_config();
    let mut mem = Mem::new();
    // SAFETY: valid memory and config.
    unsafe {
        assert_eq!(
            hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg),
            HST_OK
        );
        assert_eq!(step(mem.ptr(), 0).0, HST_OK);
        cfg.sample_time_s = -1.0;
        assert_eq!(
            hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg),
            HST_ERR_CONFIG_NOT_POSITIVE
        );
        assert_eq!(step(mem.ptr(), 1).0, HST_ERR_NOT_INITIALISED);
    }
}

#[test]
fn ffi_steps_are_the_rust_controller_s_and_faults_latch_until_reset() {
    let cfg = default_config();
    let mut rust = DriveController::new(cfg.to_valid_controller_config().unwrap()).unwrap();
    let mut mem = Mem::new();
    // SAFETY: valid memory and config.
    assert_eq!(
        unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg) },
        HST_OK
    );
    // SAFETY: an initialised controller.
    assert_eq!(unsafe { hst_controller_status(mem.ptr()) }, 0);
    let mut saw = 0u32;
    for pass in 0..2 {
        for k in 0..200 {
            let (mut m, r) = healthy(k);
            if k == 150 {
                m.alpha_m = 2.0; // the motor angle sensor fails
            }
            let want = rust.step(&Measurements::from(&m), &SpeedReference::from(&r));
            let (code, out) = step_with(mem.ptr(), &m, &r);
            assert_eq!(code, HST_OK);
            assert_eq!(
                format!("{:?}", out),
                format!("{:?}", hst_output::from(&want))
            );
            assert_eq!(out.u_p.to_bits(), want.u_p.to_bits());
            assert_eq!(out.u_m.to_bits(), want.u_m.to_bits());
            // SAFETY: an initialised controller.
            let (status, fault) = unsafe {
                (
                    hst_controller_status(mem.ptr()),
                    hst_controller_fault(mem.ptr()),
                )
            };
            assert_eq!(status, out.status);
            assert_eq!(fault, out.fault);
            saw |= out.status;
            if k < 150 {
                assert_eq!(
                    out.status & (HST_STATUS_FAULT | HST_STATUS_REJECTED),
                    0,
                    "k {k}"
                );
                assert_eq!(out.status & HST_STATUS_SPEED_VALID != 0, k > 0, "k {k}");
            } else {
                assert_eq!(out.fault, HST_SENSOR_MOTOR_ANGLE);
                assert_ne!(out.status & HST_STATUS_FAULT, 0);
                assert_eq!(out.status & HST_STATUS_REJECTED != 0, k == 150, "k {k}");
                assert!(out.dp_pa.is_nan() && out.omega_hat_rad_s.is_nan());
                assert!(out.q_u_hat_m3_s.is_nan() && out.tau_u_hat_nm.is_nan());
                assert_eq!(
                    (out.dp_ref_pa, out.s_p_pa_s, out.s_m_rad_s2),
                    (0.0, 0.0, 0.0)
                );
                assert!(out.u_p.is_finite() && out.u_m.is_finite());
            }
        }
        // SAFETY: an initialised controller.
        unsafe {
            assert_eq!(hst_controller_reset(mem.ptr()), HST_OK);
            assert_eq!(hst_controller_status(mem.ptr()), 0);
            assert_eq!(hst_controller_fault(mem.ptr()), 0);
        }
        rust.reset();
        let _ = pass;
    }
    assert_ne!(saw & HST_STATUS_SPEED_VALID, 0);
}

/// The Kalman front end and the critically damped torque filter selected
/// through hst_config: the same commands as the Rust controller of the same
/// scenario, bit for bit (and not the paper front end's), the fault latched
/// at the same sample, and the same again after a reset.
#[test]
fn ffi_steps_with_the_kalman_filter_are_the_rust_controller_s() {
    let mut cfg = default_config();
    kalman_critically_damped(&mut cfg);
    let rust_cfg = scenario_config(KALMAN_CRITICALLY_DAMPED);
    assert_same(&cfg.to_valid_controller_config().expect("valid"), &rust_cfg);
    let mut rust = DriveController::new(rust_cfg).expect("valid");
    let mut paper = DriveController::new(scenario_config(&[])).expect("valid");
    let mut mem = Mem::new();
    // SAFETY: valid memory and config.
    assert_eq!(
        unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &cfg) },
        HST_OK
    );
    let mut differs = 0;
    for _pass in 0..2 {
        for k in 0..200 {
            let (mut m, r) = healthy(k);
            if k == 150 {
                m.alpha_m = 2.0; // the motor angle sensor fails
            }
            let (mm, rr) = (Measurements::from(&m), SpeedReference::from(&r));
            let want = rust.step(&mm, &rr);
            let other = paper.step(&mm, &rr);
            let (code, out) = step_with(mem.ptr(), &m, &r);
            assert_eq!(code, HST_OK);
            assert_eq!(
                format!("{:?}", out),
                format!("{:?}", hst_output::from(&want)),
                "sample {k}"
            );
            assert_eq!(out.u_p.to_bits(), want.u_p.to_bits());
            assert_eq!(out.u_m.to_bits(), want.u_m.to_bits());
            // SAFETY: an initialised controller.
            let (status, fault) = unsafe {
                (
                    hst_controller_status(mem.ptr()),
                    hst_controller_fault(mem.ptr()),
                )
            };
            assert_eq!((status, fault), (out.status, out.fault));
            if (
                out.u_p.to_bits(),
                out.u_m.to_bits(),
                out.q_u_hat_m3_s.to_bits(),
            ) != (
                other.u_p.to_bits(),
                other.u_m.to_bits(),
                other.disturbance.q_u_m3_s.to_bits(),
            ) {
                differs += 1;
            }
            if k >= 150 {
                assert_ne!(out.fault & HST_SENSOR_MOTOR_ANGLE, 0, "k {k}");
                assert_ne!(out.status & HST_STATUS_FAULT, 0, "k {k}");
                assert!(out.u_p.is_finite() && out.u_m.is_finite());
            }
        }
        // SAFETY: an initialised controller.
        unsafe {
            assert_eq!(hst_controller_reset(mem.ptr()), HST_OK);
            assert_eq!(hst_controller_fault(mem.ptr()), 0);
        }
        rust.reset();
        paper.reset();
    }
    assert!(
        differs > 100,
        "the Kalman front end ran: {differs} samples differ"
    );
}

fn step_with(
    c: *mut hst_controller,
    m: &hst_measurements,
    r: &hst_reference,
) -> (hst_status, hst_output) {
    let mut out = hst_output::default();
    // SAFETY: valid pointers.
    let code = unsafe { hst_controller_step(c, m, r, &mut out) };
    (code, out)
}

#[test]
fn a_copied_controller_carries_on_identically() {
    let mut kalman = default_config();
    kalman_critically_damped(&mut kalman);
    for cfg in [default_config(), kalman] {
        copied_controller_carries_on_identically(&cfg);
    }
}

fn copied_controller_carries_on_identically(cfg: &hst_config) {
    let mut a = Mem::new();
    // SAFETY: valid memory and config.
    assert_eq!(
        unsafe { hst_controller_init(a.ptr(), HST_CONTROLLER_SIZE, cfg) },
        HST_OK
    );
    for k in 0..50 {
        assert_eq!(step(a.ptr(), k).0, HST_OK);
    }
    let mut b = Mem::new();
    b.0.copy_from_slice(&a.0); // memcpy, as C would
    for k in 50..100 {
        let (x, y) = (step(a.ptr(), k), step(b.ptr(), k));
        assert_eq!(format!("{x:?}"), format!("{y:?}"));
    }
}

#[test]
fn unaligned_inputs_and_outputs_are_fine() {
    let cfg = default_config();
    let mut mem = Mem::new();
    // an hst_config at an odd address
    let mut raw = vec![0u8; std::mem::size_of::<hst_config>() + 1];
    let odd_cfg = raw[1..].as_mut_ptr().cast::<hst_config>();
    // SAFETY: odd_cfg has size_of::<hst_config>() writable bytes; the API
    // reads and writes unaligned.
    unsafe {
        hst_config_default(odd_cfg);
        assert_eq!(odd_cfg.read_unaligned(), cfg);
        assert_eq!(
            hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, odd_cfg),
            HST_OK
        );
    }
    let (m, r) = healthy(0);
    let mut m_raw = vec![0u8; std::mem::size_of::<hst_measurements>() + 3];
    let mut r_raw = vec![0u8; std::mem::size_of::<hst_reference>() + 5];
    let mut o_raw = vec![0u8; std::mem::size_of::<hst_output>() + 7];
    // SAFETY: each buffer has room for its struct at the odd offset.
    unsafe {
        let mp = m_raw[3..].as_mut_ptr().cast::<hst_measurements>();
        let rp = r_raw[5..].as_mut_ptr().cast::<hst_reference>();
        let op = o_raw[7..].as_mut_ptr().cast::<hst_output>();
        mp.write_unaligned(m);
        rp.write_unaligned(r);
        assert_eq!(hst_controller_step(mem.ptr(), mp, rp, op), HST_OK);
        assert!(op.read_unaligned().u_m.is_finite());
    }
}

#[test]
fn a_capped_step_is_the_rust_controller_s_and_holds_dp_ref_to_the_cap() {
    let cfg = default_config();
    let mut rust = DriveController::new(cfg.to_valid_controller_config().unwrap()).unwrap();
    let mut capped = Mem::new();
    let mut free = Mem::new();
    // SAFETY: valid memory and config.
    unsafe {
        assert_eq!(
            hst_controller_init(capped.ptr(), HST_CONTROLLER_SIZE, &cfg),
            HST_OK
        );
        assert_eq!(
            hst_controller_init(free.ptr(), HST_CONTROLLER_SIZE, &cfg),
            HST_OK
        );
    }
    let cap = 3e6;
    let mut limited = 0;
    for k in 0..200 {
        let (m, r) = healthy(k);
        let want = rust.step_capped(&Measurements::from(&m), &SpeedReference::from(&r), cap);
        let mut out = hst_output::default();
        // SAFETY: valid pointers to an initialised controller.
        let code = unsafe { hst_controller_step_capped(capped.ptr(), &m, &r, cap, &mut out) };
        assert_eq!(code, HST_OK);
        assert_eq!(format!("{out:?}"), format!("{:?}", hst_output::from(&want)));
        assert!(out.dp_ref_pa.abs() <= cap, "{}", out.dp_ref_pa);
        if out.status & HST_STATUS_DP_REF_LIMITED != 0 {
            limited += 1;
        }
        // an infinite cap is the plain step, bit for bit
        let mut a = hst_output::default();
        let mut b = hst_output::default();
        let mut twin = Mem::new();
        twin.0 = free.0;
        // SAFETY: valid pointers to initialised controllers.
        unsafe {
            assert_eq!(hst_controller_step(free.ptr(), &m, &r, &mut a), HST_OK);
            assert_eq!(
                hst_controller_step_capped(twin.ptr(), &m, &r, f64::INFINITY, &mut b),
                HST_OK
            );
        }
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    assert!(limited > 100, "the cap bit: {limited} of 200");
    // null pointers are refused before anything runs
    let (m, r) = healthy(0);
    let mut out = hst_output::default();
    // SAFETY: null pointers are what is tested.
    unsafe {
        assert_eq!(
            hst_controller_step_capped(std::ptr::null_mut(), &m, &r, cap, &mut out),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_controller_step_capped(capped.ptr(), std::ptr::null(), &r, cap, &mut out),
            HST_ERR_NULL
        );
    }
}
