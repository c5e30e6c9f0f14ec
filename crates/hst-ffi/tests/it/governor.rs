//! The reference governor through the C API: the FFI governor and
//! controller along a simulated run against the Rust `ReferenceGovernor`
//! and `DriveController`, bit for bit (a plan that needs re-timing, and a
//! feasible one that passes through as planned), and the error paths.

use crate::common::{
    assert_passes_and_refuses_null, c_default_scenario, check, default_config,
    default_governor_config, error_name, measurements, GovMem, Mem,
};

use hst_core::controller::{ControllerConfig, DriveController, Measurements};
use hst_core::governor::{GovernorConfig, GovernorField, GovernorInput, ReferenceGovernor};
use hst_core::trajectory::{Segment, SpeedReference, SpeedTrajectory};
use hst_ffi::hst_status::*;
use hst_ffi::*;
use hst_scenario::Scenario;
use proptest::prelude::*;

/// The `paper` scenario with what hst_config_default selects (stated), then `sets`.
fn scenario(sets: &[&str]) -> Scenario {
    c_default_scenario(sets)
}

/// The twice-as-heavy vehicle: as planned, its acceleration needs more
/// than dp_ref_max_pa (crates/hst-sim/tests/it/closed_loop.rs).
const HEAVY: &str = "plant.vehicle_mass_kg=12000.0";

/// hst_config_default with the vehicle of `cfg` (the vehicle mass enters
/// the inertia and the load torque only), checked to be `cfg`.
fn c_config(cfg: &ControllerConfig) -> hst_config {
    let mut c = default_config();
    c.inertia_kg_m2 = cfg.nominal.inertia_kg_m2;
    c.load_torque_nm = cfg.nominal.load_torque_nm;
    assert_eq!(c.to_valid_controller_config().expect("valid"), *cfg);
    c
}

fn c_segments(segments: &[Segment]) -> Vec<hst_segment> {
    segments
        .iter()
        .map(|s| hst_segment {
            from_s: s.from_s,
            to_s: s.to_s,
            omega_rad_s: s.omega_rad_s,
        })
        .collect()
}

fn init_governor(
    mem: &mut GovMem,
    controller: &hst_config,
    cfg: &hst_governor_config,
) -> hst_status {
    // SAFETY: valid memory of its real size, valid configurations.
    unsafe { hst_governor_init(mem.ptr(), HST_GOVERNOR_SIZE, controller, cfg) }
}

#[allow(clippy::too_many_arguments)]
fn gov_step(
    g: *mut hst_governor,
    segments: &[hst_segment],
    initial: f64,
    t: f64,
    tau: f64,
    q: f64,
    pump: f64,
) -> (hst_status, hst_reference, f64) {
    let mut r = hst_reference::default();
    let mut delay = -1.0;
    // SAFETY: valid pointers (the segments' real length).
    let code = unsafe {
        hst_governor_step(
            g,
            segments.as_ptr(),
            segments.len(),
            initial,
            t,
            tau,
            q,
            pump,
            &mut r,
            &mut delay,
        )
    };
    (code, r, delay)
}

fn same_reference(a: &hst_reference, b: &SpeedReference) -> bool {
    let bits = |r: &hst_reference| {
        [
            r.omega_rad_s.to_bits(),
            r.omega_dot_rad_s2.to_bits(),
            r.omega_ddot_rad_s3.to_bits(),
            r.omega_dddot_rad_s4.to_bits(),
        ]
    };
    bits(a) == bits(&hst_reference::from(b))
}

/// What a closed loop of governor and controller gives along a run.
struct Loop {
    /// Samples where the reference is not the plan's.
    re_timed: usize,
    /// The delay at the end, s.
    delay_s: f64,
}

/// The FFI governor and controller against the Rust ones along the
/// measurements `meas`, sample by sample, bit for bit; the governor takes
/// the previous controller step's q̂_U, τ̂_U and the measured pump speed, as
/// the simulation does (crates/hst-sim/src/runner.rs).
fn ffi_loop_is_the_rust_loop(
    cfg: &ControllerConfig,
    gcfg: &GovernorConfig,
    plan: &SpeedTrajectory,
    meas: &[hst_measurements],
) -> Loop {
    let c = c_config(cfg);
    let gc = hst_governor_config::from(gcfg);
    let mut rust_c = DriveController::new(*cfg).expect("valid");
    let mut rust_g = ReferenceGovernor::new(cfg, *gcfg).expect("valid");
    let (mut mem, mut gmem) = (Mem::new(), GovMem::new());
    // SAFETY: valid memory and configuration.
    assert_eq!(
        unsafe { hst_controller_init(mem.ptr(), HST_CONTROLLER_SIZE, &c) },
        HST_OK
    );
    assert_eq!(init_governor(&mut gmem, &c, &gc), HST_OK);
    let segments = c_segments(plan.segments);
    let ts = cfg.sample_time_s;
    let mut result = Loop {
        re_timed: 0,
        delay_s: 0.0,
    };
    for pass in 0..2 {
        let mut estimates = (f64::NAN, f64::NAN);
        let mut out = hst_output {
            q_u_hat_m3_s: f64::NAN,
            tau_u_hat_nm: f64::NAN,
            ..hst_output::default()
        };
        let mut last_delay = 0.0;
        // the second pass after a reset: a shorter stretch, the same again
        let n = if pass == 0 {
            meas.len()
        } else {
            meas.len() / 4
        };
        for (k, m) in meas.iter().take(n).enumerate() {
            let t = k as f64 * ts;
            let want = rust_g.step(
                plan,
                t,
                &GovernorInput {
                    tau_u_hat_nm: estimates.1,
                    q_u_hat_m3_s: estimates.0,
                    pump_speed_rad_s: m.pump_speed_rad_s,
                },
            );
            let (code, r, delay) = gov_step(
                gmem.ptr(),
                &segments,
                plan.initial_omega_rad_s,
                t,
                out.tau_u_hat_nm,
                out.q_u_hat_m3_s,
                m.pump_speed_rad_s,
            );
            assert_eq!(code, HST_OK, "sample {k}");
            assert!(same_reference(&r, &want.reference), "sample {k}");
            assert_eq!(delay.to_bits(), want.delay_s.to_bits(), "sample {k}");
            assert!(delay >= last_delay, "sample {k}: the delay only grows");
            last_delay = delay;
            if !same_reference(&r, &plan.at(t)) {
                result.re_timed += 1;
            }
            let step = rust_c.step(&Measurements::from(m), &want.reference);
            estimates = (step.disturbance.q_u_m3_s, step.disturbance.tau_u_nm);
            // SAFETY: valid pointers.
            let code = unsafe { hst_controller_step(mem.ptr(), m, &r, &mut out) };
            assert_eq!(code, HST_OK, "sample {k}");
            assert_eq!(
                format!("{out:?}"),
                format!("{:?}", hst_output::from(&step)),
                "sample {k}"
            );
            assert_eq!(out.q_u_hat_m3_s.to_bits(), estimates.0.to_bits());
            assert_eq!(out.tau_u_hat_nm.to_bits(), estimates.1.to_bits());
            assert_eq!(out.status & HST_STATUS_FAULT, 0, "sample {k}");
        }
        if pass == 0 {
            result.delay_s = last_delay;
        }
        // SAFETY: initialised handles.
        unsafe {
            assert_eq!(hst_governor_reset(gmem.ptr()), HST_OK);
            assert_eq!(hst_controller_reset(mem.ptr()), HST_OK);
        }
        rust_g.reset();
        rust_c.reset();
    }
    result
}

/// The heavy vehicle's plan needs re-timing: along the measurements of its
/// simulated run, the FFI governor and controller are the Rust ones, bit
/// for bit, and the plan ends up delayed.
#[test]
fn ffi_governor_and_controller_are_the_rust_ones_along_a_re_timed_run() {
    let s = scenario(&[HEAVY]);
    assert!(s.reference.retime);
    let cfg = s.controller_config();
    let gcfg = s.reference.governor.to_core();
    assert_eq!(gcfg, GovernorConfig::DEFAULT);
    let (rows, _) = hst_sim::runner::run(&s).expect("the run");
    assert!(
        rows.last().expect("rows").reference_delay_s > 0.0,
        "the simulated run is re-timed"
    );
    let segments = s.reference.core_segments();
    let plan = SpeedTrajectory::new(s.reference.initial_omega_rad_s, &segments).expect("plan");
    let meas = measurements(&rows, cfg.encoder_counts_per_rev);
    let run = ffi_loop_is_the_rust_loop(&cfg, &gcfg, &plan, &meas);
    assert!(run.delay_s > 0.0, "delay at the end {}", run.delay_s);
    assert!(run.re_timed > 100, "{} samples re-timed", run.re_timed);
    // and about as much as in the simulation itself (whose controller saw
    // the sensors' noise: these measurements are the true values)
    let sim_delay = rows.last().expect("rows").reference_delay_s;
    assert!(
        (run.delay_s - sim_delay).abs() < 0.05,
        "{} s here, {sim_delay} s in the simulation",
        run.delay_s
    );
}

/// A feasible plan (the reference vehicle, a gentle move and back) is
/// passed through: the references are `SpeedTrajectory::at`, bit for bit,
/// with no delay, along the measurements of its simulated run.
#[test]
fn a_feasible_plan_passes_through_bit_for_bit() {
    let plan_key = "reference.segments=[{from_s=0.5,to_s=5.5,omega_rad_s=60.0},\
                    {from_s=6.5,to_s=9.5,omega_rad_s=20.0}]";
    let s = scenario(&[plan_key]);
    let cfg = s.controller_config();
    let gcfg = GovernorConfig::DEFAULT;
    let (rows, _) = hst_sim::runner::run(&s).expect("the run");
    assert!(rows.iter().all(|r| r.reference_delay_s == 0.0));
    let segments = s.reference.core_segments();
    let plan = SpeedTrajectory::new(s.reference.initial_omega_rad_s, &segments).expect("plan");
    let meas = measurements(&rows, cfg.encoder_counts_per_rev);
    let run = ffi_loop_is_the_rust_loop(&cfg, &gcfg, &plan, &meas);
    assert_eq!(run.re_timed, 0);
    assert_eq!(run.delay_s, 0.0);
    // and with inputs as they come: none yet, then steady ones
    let c = c_config(&cfg);
    let mut gmem = GovMem::new();
    assert_eq!(
        init_governor(&mut gmem, &c, &default_governor_config()),
        HST_OK
    );
    let cs = c_segments(&segments);
    for k in 0..2000 {
        let t = f64::from(k) * cfg.sample_time_s;
        let (tau, q) = if k == 0 {
            (f64::NAN, f64::NAN)
        } else {
            (20.0, 1e-6)
        };
        let (code, r, delay) = gov_step(gmem.ptr(), &cs, 0.0, t, tau, q, 209.0);
        assert_eq!(code, HST_OK);
        assert!(same_reference(&r, &plan.at(t)), "t {t}");
        assert_eq!(delay, 0.0);
    }
    // an empty plan holds its initial level
    let one = [hst_segment::default()];
    assert_eq!(
        init_governor(&mut gmem, &c, &default_governor_config()),
        HST_OK
    );
    // SAFETY: a valid handle and pointers; no segment is read.
    let (code, r, delay) = unsafe {
        let (mut r, mut delay) = (hst_reference::default(), -1.0);
        let code = hst_governor_step(
            gmem.ptr(),
            one.as_ptr(),
            0,
            12.5,
            1.0,
            0.0,
            0.0,
            209.0,
            &mut r,
            &mut delay,
        );
        (code, r, delay)
    };
    assert_eq!(code, HST_OK);
    assert_eq!(
        r,
        hst_reference {
            omega_rad_s: 12.5,
            ..hst_reference::default()
        }
    );
    assert_eq!(delay, 0.0);
}

#[test]
fn sizes_alignment_defaults_and_names() {
    assert!(hst_governor_size() <= HST_GOVERNOR_SIZE);
    assert!(hst_governor_size() > std::mem::size_of::<ReferenceGovernor>());
    assert_eq!(hst_governor_align(), HST_GOVERNOR_ALIGN);
    let d = default_governor_config();
    assert_eq!(d, hst_governor_config::default());
    assert_eq!(d.to_valid_governor_config(), Ok(GovernorConfig::DEFAULT));
    assert_eq!(
        scenario(&[]).reference.governor.to_core(),
        d.to_governor_config()
    );
    assert_eq!(
        error_name(HST_ERR_SEGMENT_INVALID as i32),
        "HST_ERR_SEGMENT_INVALID"
    );
    assert_eq!(
        error_name(HST_ERR_TOO_MANY_SEGMENTS as i32),
        "HST_ERR_TOO_MANY_SEGMENTS"
    );
    // SAFETY: null is allowed.
    unsafe { hst_governor_config_default(std::ptr::null_mut()) };
}

fn set(c: &mut hst_governor_config, field: GovernorField, value: f64) {
    match field {
        GovernorField::PressureMargin => c.pressure_margin = value,
        GovernorField::FlowMargin => c.flow_margin = value,
        GovernorField::LambdaMin => c.lambda_min = value,
        GovernorField::RateDown => c.rate_down_per_s = value,
        GovernorField::RateUp => c.rate_up_per_s = value,
        GovernorField::Smoothing => c.smoothing_s = value,
    }
}

#[test]
fn out_of_range_settings_are_refused_and_named() {
    let c = default_config();
    assert_passes_and_refuses_null(&default_governor_config());
    let mut gmem = GovMem::new();
    for field in GovernorField::ALL {
        let (min, max) = field.range();
        assert!(field.name().len() < 31);
        for bad in [
            min - 1e-3 * (max - min),
            max + 1e-3 * (max - min),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0 - min.abs() - 1.0,
        ] {
            let mut g = default_governor_config();
            set(&mut g, field, bad);
            let want = (HST_ERR_CONFIG_OUT_OF_RANGE, field.name().to_string());
            assert_eq!(check(&g), want, "{field:?} = {bad}");
            // a good governor there before is no longer usable
            assert_eq!(
                init_governor(&mut gmem, &c, &default_governor_config()),
                HST_OK
            );
            assert_eq!(
                init_governor(&mut gmem, &c, &g),
                HST_ERR_CONFIG_OUT_OF_RANGE
            );
            let seg = [hst_segment::default()];
            let (code, ..) = gov_step(gmem.ptr(), &seg[..0], 0.0, 0.0, 0.0, 0.0, 0.0);
            assert_eq!(code, HST_ERR_NOT_INITIALISED);
        }
        for good in [min, max] {
            let mut g = default_governor_config();
            set(&mut g, field, good);
            assert_eq!(check(&g), (HST_OK, String::new()));
            assert_eq!(init_governor(&mut gmem, &c, &g), HST_OK);
        }
    }
    // the controller's configuration is checked first, as hst_controller_init does
    let mut bad_c = default_config();
    bad_c.sample_time_s = 0.0;
    let (want, _) = check(&bad_c);
    assert_ne!(want, HST_OK);
    let mut bad_g = default_governor_config();
    bad_g.lambda_min = 0.0;
    assert_eq!(init_governor(&mut gmem, &bad_c, &bad_g), want);
    bad_c = default_config();
    bad_c.law = 99;
    assert_eq!(
        init_governor(&mut gmem, &bad_c, &default_governor_config()),
        HST_ERR_CONFIG_UNKNOWN_ENUM
    );
}

#[test]
fn init_arguments_are_checked() {
    let c = default_config();
    let g = default_governor_config();
    let mut gmem = GovMem::new();
    let null = std::ptr::null_mut::<hst_governor>();
    // SAFETY: every pointer null or valid; sizes the real ones or smaller.
    unsafe {
        assert_eq!(
            hst_governor_init(null, HST_GOVERNOR_SIZE, &c, &g),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_governor_init(gmem.ptr(), HST_GOVERNOR_SIZE, std::ptr::null(), &g),
            HST_ERR_NULL
        );
        assert_eq!(
            hst_governor_init(gmem.ptr(), HST_GOVERNOR_SIZE, &c, std::ptr::null()),
            HST_ERR_NULL
        );
        let odd = gmem.0.as_mut_ptr().add(4).cast::<hst_governor>();
        assert_eq!(
            hst_governor_init(odd, HST_GOVERNOR_SIZE - 4, &c, &g),
            HST_ERR_MISALIGNED
        );
        gmem.0.fill(0xAB);
        assert_eq!(
            hst_governor_init(gmem.ptr(), hst_governor_size() - 1, &c, &g),
            HST_ERR_BUFFER_TOO_SMALL
        );
        assert!(gmem.0.iter().all(|&b| b == 0xAB), "memory not touched");
        // not set up: every function refuses it
        assert_eq!(hst_governor_reset(gmem.ptr()), HST_ERR_NOT_INITIALISED);
        assert_eq!(hst_governor_reset(null), HST_ERR_NULL);
        assert_eq!(hst_governor_reset(odd), HST_ERR_MISALIGNED);
        assert_eq!(
            hst_governor_init(gmem.ptr(), hst_governor_size(), &c, &g),
            HST_OK
        );
        assert_eq!(hst_governor_reset(gmem.ptr()), HST_OK);
    }
}

/// Every bad argument of hst_governor_step is refused before anything
/// runs: the governor does not advance (the next good step is a fresh
/// governor's), the outputs are untouched.
#[test]
fn step_arguments_are_checked_before_anything_runs() {
    let c = default_config();
    let g = default_governor_config();
    let mut gmem = GovMem::new();
    assert_eq!(init_governor(&mut gmem, &c, &g), HST_OK);
    // the handle, as C holds it (every call below goes through it)
    let gp = gmem.ptr();
    let mut fresh = ReferenceGovernor::new(
        &c.to_valid_controller_config().expect("valid"),
        GovernorConfig::DEFAULT,
    )
    .expect("valid");
    // a plan the heavy torque makes infeasible: the governor's state matters
    let good = [
        hst_segment {
            from_s: 0.0,
            to_s: 0.5,
            omega_rad_s: 150.0,
        },
        hst_segment {
            from_s: 1.0,
            to_s: 2.0,
            omega_rad_s: 0.0,
        },
    ];
    let core: Vec<Segment> = good
        .iter()
        .map(|s| Segment {
            from_s: s.from_s,
            to_s: s.to_s,
            omega_rad_s: s.omega_rad_s,
        })
        .collect();
    let plan = SpeedTrajectory::new(0.0, &core).expect("plan");
    let input = GovernorInput {
        tau_u_hat_nm: 50.0,
        q_u_hat_m3_s: 1e-5,
        pump_speed_rad_s: 209.0,
    };
    let with = |segs: &[hst_segment], edit: fn(&mut hst_segment)| {
        let mut v = segs.to_vec();
        edit(&mut v[1]);
        v
    };
    let bad_plans: Vec<Vec<hst_segment>> = vec![
        with(&good, |s| s.from_s = 0.25),          // overlaps the first
        with(&good, |s| s.to_s = s.from_s),        // ends as it starts
        with(&good, |s| s.to_s = 0.9),             // ends before it starts
        with(&good, |s| s.from_s = f64::NAN),      // NaN
        with(&good, |s| s.to_s = f64::NAN),        // NaN
        with(&good, |s| s.omega_rad_s = f64::NAN), // NaN speed
        with(&good, |s| s.to_s = f64::INFINITY),   // not finite
        with(&good, |s| s.omega_rad_s = f64::NEG_INFINITY),
        vec![good[1], good[0]], // unordered
    ];
    let big = vec![good[0]; HST_GOVERNOR_MAX_SEGMENTS + 1];
    let ts = c.sample_time_s;
    let sentinel = hst_reference {
        omega_rad_s: -7.0,
        omega_dot_rad_s2: -7.0,
        omega_ddot_rad_s3: -7.0,
        omega_dddot_rad_s4: -7.0,
    };
    let mut misaligned = vec![0u8; std::mem::size_of_val(&good) + 8];
    let mut re_timed = false;
    for k in 0..1500 {
        let t = f64::from(k) * ts;
        // every refused call, at every sample
        let refuse = |segs: *const hst_segment, n: usize, initial: f64, t: f64, want| {
            let (mut r, mut delay) = (sentinel, -7.0);
            // SAFETY: `segs` null or valid for `n` (or n too large: not read).
            let code = unsafe {
                hst_governor_step(
                    gp,
                    segs,
                    n,
                    initial,
                    t,
                    input.tau_u_hat_nm,
                    input.q_u_hat_m3_s,
                    input.pump_speed_rad_s,
                    &mut r,
                    &mut delay,
                )
            };
            assert_eq!(code, want, "sample {k}");
            assert_eq!((r, delay), (sentinel, -7.0), "outputs untouched");
        };
        if k % 100 == 7 {
            for p in &bad_plans {
                refuse(p.as_ptr(), p.len(), 0.0, t, HST_ERR_SEGMENT_INVALID);
            }
            refuse(big.as_ptr(), big.len(), 0.0, t, HST_ERR_TOO_MANY_SEGMENTS);
            refuse(good.as_ptr(), usize::MAX, 0.0, t, HST_ERR_TOO_MANY_SEGMENTS);
            refuse(std::ptr::null(), 0, 0.0, t, HST_ERR_NULL);
            refuse(good.as_ptr(), 2, f64::NAN, t, HST_ERR_REFERENCE_NOT_FINITE);
            refuse(
                good.as_ptr(),
                2,
                f64::INFINITY,
                t,
                HST_ERR_REFERENCE_NOT_FINITE,
            );
            refuse(
                good.as_ptr(),
                2,
                0.0,
                f64::NAN,
                HST_ERR_REFERENCE_NOT_FINITE,
            );
            refuse(
                good.as_ptr(),
                2,
                0.0,
                f64::NEG_INFINITY,
                HST_ERR_REFERENCE_NOT_FINITE,
            );
            let base = misaligned.as_mut_ptr();
            let odd = base
                .wrapping_add(8 - base.addr() % 8 + 4)
                .cast::<hst_segment>();
            refuse(odd, 1, 0.0, t, HST_ERR_MISALIGNED);
            // null outputs and handles
            // SAFETY: valid or null pointers.
            unsafe {
                let (mut r, mut delay) = (sentinel, -7.0);
                let args = (good.as_ptr(), good.len(), 0.0, t, 50.0, 1e-5, 209.0);
                let call = |g: *mut hst_governor, r: *mut hst_reference, d: *mut f64| {
                    hst_governor_step(
                        g, args.0, args.1, args.2, args.3, args.4, args.5, args.6, r, d,
                    )
                };
                assert_eq!(call(gp, std::ptr::null_mut(), &mut delay), HST_ERR_NULL);
                assert_eq!(call(gp, &mut r, std::ptr::null_mut()), HST_ERR_NULL);
                assert_eq!(call(std::ptr::null_mut(), &mut r, &mut delay), HST_ERR_NULL);
                assert_eq!((r, delay), (sentinel, -7.0));
            }
        }
        let want = fresh.step(&plan, t, &input);
        let (code, r, delay) = gov_step(
            gp,
            &good,
            0.0,
            t,
            input.tau_u_hat_nm,
            input.q_u_hat_m3_s,
            input.pump_speed_rad_s,
        );
        assert_eq!(code, HST_OK);
        assert!(same_reference(&r, &want.reference), "sample {k}");
        assert_eq!(delay.to_bits(), want.delay_s.to_bits());
        re_timed |= delay > 0.0;
    }
    assert!(re_timed, "the plan was re-timed: the state was exercised");
    // the most segments allowed are fine
    let many: Vec<hst_segment> = (0..HST_GOVERNOR_MAX_SEGMENTS)
        .map(|i| hst_segment {
            from_s: i as f64,
            to_s: i as f64 + 0.5,
            omega_rad_s: (i % 7) as f64,
        })
        .collect();
    let (code, _, _) = gov_step(gp, &many, 0.0, 3.0, 0.0, 0.0, 209.0);
    assert_eq!(code, HST_OK);
}

/// Plans and inputs at the edges of the doubles: an answer (finite) or
/// HST_ERR_REFERENCE_NOT_FINITE with the governor not advanced, never a
/// panic (which would abort the test).
#[test]
fn extreme_plans_and_inputs_never_panic() {
    let c = default_config();
    let mut gmem = GovMem::new();
    assert_eq!(
        init_governor(&mut gmem, &c, &default_governor_config()),
        HST_OK
    );
    let big = f64::MAX;
    let plans: [Vec<hst_segment>; 4] = [
        vec![hst_segment {
            from_s: -big,
            to_s: big,
            omega_rad_s: big,
        }],
        vec![hst_segment {
            from_s: 0.0,
            to_s: 1e-300,
            omega_rad_s: -big,
        }],
        vec![hst_segment {
            from_s: 0.0,
            to_s: 5e-324,
            omega_rad_s: 1.0,
        }],
        vec![
            hst_segment {
                from_s: 0.0,
                to_s: 1.0,
                omega_rad_s: big,
            },
            hst_segment {
                from_s: 1.0,
                to_s: 2.0,
                omega_rad_s: -big,
            },
        ],
    ];
    let inputs = [f64::NAN, 0.0, -big, big, f64::INFINITY, 1e-300];
    for p in &plans {
        for &initial in &[0.0, big, -big] {
            for (k, &x) in inputs.iter().enumerate() {
                for t in [0.0, 1e-300, 0.5, 1.0, 1.5, 1e300, -1e300] {
                    let (code, r, delay) = gov_step(gmem.ptr(), p, initial, t, x, x, x);
                    match code {
                        HST_OK => {
                            assert!(
                                r.omega_rad_s.is_finite()
                                    && r.omega_dot_rad_s2.is_finite()
                                    && r.omega_ddot_rad_s3.is_finite()
                                    && r.omega_dddot_rad_s4.is_finite()
                                    && delay.is_finite(),
                                "{r:?} {delay}"
                            );
                        }
                        HST_ERR_REFERENCE_NOT_FINITE => {
                            assert_eq!(delay, -1.0, "untouched");
                        }
                        other => panic!("{other:?} for input {k} at {t}"),
                    }
                }
            }
        }
    }
}

/// A double as a fuzzer picks it: mostly ordinary, sometimes special.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -200.0..200.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(0.0),
        1 => Just(5e-324),
    ]
}

/// Plans of ordered segments (mostly valid), at times a random edit.
fn any_plan() -> impl Strategy<Value = Vec<hst_segment>> {
    (
        prop::collection::vec((0.01..3.0f64, 0.0..2.0f64, -150.0..150.0f64), 0..8),
        prop::option::of((0..8usize, 0..3usize, any_value())),
    )
        .prop_map(|(moves, edit)| {
            let mut t = 0.0;
            let mut plan: Vec<hst_segment> = moves
                .into_iter()
                .map(|(span, gap, omega)| {
                    let s = hst_segment {
                        from_s: t + gap,
                        to_s: t + gap + span,
                        omega_rad_s: omega,
                    };
                    t = s.to_s;
                    s
                })
                .collect();
            if let Some((i, field, v)) = edit {
                let n = plan.len();
                if let Some(s) = plan.get_mut(i % n.max(1)) {
                    match field {
                        0 => s.from_s = v,
                        1 => s.to_s = v,
                        _ => s.omega_rad_s = v,
                    }
                }
            }
            plan
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random settings and plans, random inputs: init agrees with the
    /// check, every step returns the code its arguments call for, and when
    /// it runs, it is the Rust governor, bit for bit. Never a panic.
    #[test]
    fn random_plans_and_inputs_are_the_rust_governor_s(
        settings in prop::collection::vec(prop_oneof![4 => Just(None), 1 => any_value().prop_map(Some)], 6),
        plan in any_plan(),
        initial in prop_oneof![9 => -100.0..100.0f64, 1 => any_value()],
        inputs in prop::collection::vec((any_value(), any_value(), prop_oneof![3 => 0.0..400.0f64, 1 => any_value()]), 1..300),
        bad_time in prop::option::of((0..300usize, any_value())),
    ) {
        let c = default_config();
        let mut g = default_governor_config();
        for (field, v) in GovernorField::ALL.into_iter().zip(&settings) {
            if let Some(v) = v {
                set(&mut g, field, *v);
            }
        }
        let (code, field) = check(&g);
        let mut gmem = GovMem::new();
        prop_assert_eq!(init_governor(&mut gmem, &c, &g), code);
        let Ok(core) = g.to_valid_governor_config() else {
            prop_assert_eq!(code, HST_ERR_CONFIG_OUT_OF_RANGE);
            prop_assert!(GovernorField::ALL.iter().any(|f| f.name() == field));
            return Ok(());
        };
        prop_assert_eq!((code, field.as_str()), (HST_OK, ""));
        let cc = c.to_valid_controller_config().expect("valid");
        let mut rust = ReferenceGovernor::new(&cc, core).expect("valid");
        let segments: Vec<Segment> = plan
            .iter()
            .map(|s| Segment { from_s: s.from_s, to_s: s.to_s, omega_rad_s: s.omega_rad_s })
            .collect();
        let valid = SpeedTrajectory::new(initial, &segments);
        let gp = gmem.ptr();
        for (k, &(tau, q, pump)) in inputs.iter().enumerate() {
            let mut t = k as f64 * cc.sample_time_s;
            if let Some((at, v)) = bad_time {
                if at == k {
                    t = v;
                }
            }
            let (code, r, delay) = gov_step(gp, &plan, initial, t, tau, q, pump);
            if !(initial.is_finite() && t.is_finite()) {
                prop_assert_eq!(code, HST_ERR_REFERENCE_NOT_FINITE);
                continue;
            }
            let Ok(traj) = valid else {
                prop_assert_eq!(code, HST_ERR_SEGMENT_INVALID);
                continue;
            };
            let mut next = rust.clone();
            let want = next.step(&traj, t, &GovernorInput {
                tau_u_hat_nm: tau,
                q_u_hat_m3_s: q,
                pump_speed_rad_s: pump,
            });
            let finite = [
                want.reference.omega_rad_s,
                want.reference.omega_dot,
                want.reference.omega_ddot,
                want.reference.omega_dddot,
                want.delay_s,
            ]
            .iter()
            .all(|v| v.is_finite());
            if !finite {
                prop_assert_eq!(code, HST_ERR_REFERENCE_NOT_FINITE);
                prop_assert_eq!(delay, -1.0);
                continue;
            }
            rust = next;
            prop_assert_eq!(code, HST_OK);
            prop_assert!(same_reference(&r, &want.reference), "sample {}", k);
            prop_assert_eq!(delay.to_bits(), want.delay_s.to_bits());
            prop_assert!(delay >= 0.0);
        }
    }
}
