//! Property-based test of the C interface over random configurations and
//! random measurement sequences: hst_config_check either rejects a
//! configuration, naming a field of hst_config, or hst_controller_init
//! accepts it; then every hst_controller_step returns HST_OK (or
//! HST_ERR_REFERENCE_NOT_FINITE for a non-finite reference, and only then)
//! with finite commands within their stops. Never a panic.
//!
//! The default run is small; for a campaign:
//!
//! ```sh
//! PROPTEST_CASES=100000 cargo test --release -p hst-ffi --test it fuzz_api -- --nocapture
//! ```
//!
//! prints the number of cases, accepted configurations and steps.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use crate::common::{check, Mem};
use hst_core::controller::ConfigField;
use hst_ffi::hst_status::*;
use hst_ffi::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// Cases of a default run (`PROPTEST_CASES` overrides).
const DEFAULT_CASES: u32 = 64;

/// An f64 field of hst_config: its name and where it is.
type Field = (&'static str, fn(&mut hst_config) -> &mut f64);

macro_rules! f64_fields {
    ($($name:ident),* $(,)?) => {
        [$((stringify!($name), (|c: &mut hst_config| &mut c.$name) as fn(&mut hst_config) -> &mut f64)),*]
    };
}

/// Every f64 field of hst_config.
const F64_FIELDS: &[Field] = &f64_fields![
    pump_displacement_m3_per_rad,
    motor_displacement_m3_per_rad,
    capacitance_m3_per_pa,
    internal_leakage_m3_per_s_pa,
    external_leakage_a_m3_per_s_pa,
    external_leakage_b_m3_per_s_pa,
    charge_pressure_pa,
    pump_time_constant_s,
    motor_time_constant_s,
    motor_min_displacement,
    inertia_kg_m2,
    damping_nm_s_per_rad,
    motor_friction_nm,
    gearbox_friction_nm,
    gearbox_ratio,
    friction_smoothing_rad_s,
    load_torque_nm,
    sample_time_s,
    smc_lambda_p_per_s,
    smc_lambda_m_per_s,
    smc_eta_p_pa_per_s2,
    smc_eta_m_rad_per_s3,
    smc_time_constant_ratio_min,
    smc_time_constant_ratio_max,
    smc_boundary_layer_p_pa_per_s,
    smc_boundary_layer_m_rad_per_s2,
    smc_motor_gain_dp_min_pa,
    super_twisting_alpha_p_pa_per_s2,
    super_twisting_beta_p_pa_per_s3,
    super_twisting_alpha_m_rad_per_s3,
    super_twisting_beta_m_rad_per_s4,
    pi_kp_low,
    pi_kp_high,
    pi_ki_low_per_s,
    pi_ki_high_per_s,
    pi_corner_fraction,
    pi_pressure_damping_per_pa,
    pi_damping_filter_s,
    observer_s_b1_per_s,
    observer_s_b2_per_s,
    speed_estimator_bandwidth_rad_s,
    pump_speed_estimator_bandwidth_rad_s,
    u_md,
    dp_ref_max_pa,
    reference_torque_filter_s,
    kalman_pressure_noise_std_pa,
    kalman_leakage_walk_m3_s_per_sqrt_s,
    kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s,
    kalman_torque_walk_nm_per_sqrt_s,
    kalman_torque_rate_walk_nm_s_per_sqrt_s,
    kalman_leakage_jump_threshold,
    supervision_pressure_min_pa,
    supervision_pressure_max_pa,
    supervision_low_line_tolerance_pa,
    supervision_angle_tolerance,
    supervision_pump_speed_max_rad_s,
    supervision_frozen_time_s,
    supervision_ramp_to_neutral_s,
    supervision_leakage_max_m3_s,
    supervision_disturbance_torque_max_nm,
];

/// The values that broke the old check, and the other edges of f64.
const SPECIAL: [f64; 14] = [
    1e308,
    -1e308,
    5e-324,
    -5e-324,
    1e-300,
    1e200,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    -1.0,
    f64::MAX,
    f64::MIN_POSITIVE,
];

/// Any f64 of interest: a special one, or ± 10^x for x in [−40, 40].
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(SPECIAL.to_vec()),
        (any::<bool>(), -40.0..40.0f64)
            .prop_map(|(neg, x)| if neg { -1.0 } else { 1.0 } * 10f64.powf(x)),
    ]
}

/// A value within [min, max], log-uniform where the range allows it.
fn within(min: f64, max: f64, u: f64) -> f64 {
    if min > 0.0 {
        min * (max / min).powf(u)
    } else if u < 0.05 {
        min.max(0.0)
    } else {
        // ± 10^(−12 … 0) of the larger bound, on the admitted side
        let top = max.abs().max(min.abs());
        let x = top * 10f64.powf(-12.0 * (1.0 - u) / 0.95);
        if min < 0.0 && u < 0.5 {
            (-x).max(min)
        } else {
            x.min(max)
        }
    }
}

/// The range of each f64 field, from the core's check.
fn ranges() -> BTreeMap<&'static str, (f64, f64)> {
    ConfigField::ALL
        .iter()
        .map(|&f| (c_field(f), (f.range().min, f.range().max)))
        .collect()
}

/// How a configuration is drawn.
#[derive(Clone, Debug)]
enum ConfigDraw {
    /// The default, each field scaled by 10^[−0.3, 0.3] with the given
    /// chance, then some fields set to wild values.
    Perturbed(Vec<f64>, Vec<(usize, f64)>),
    /// Every field anywhere within its range (log-uniform), the relational
    /// rules met most of the time; with `true`, the supervision's limits at
    /// their widest (so that the law runs on whatever comes in).
    InRange(Vec<f64>, bool),
    /// Every field wild.
    Wild(Vec<f64>),
}

#[derive(Clone, Debug)]
struct Draw {
    config: ConfigDraw,
    law: i32,
    switching: i32,
    speed_method: i32,
    estimator: i32,
    reference_torque_filter: i32,
    counts: (u32, u32),
}

fn draw() -> impl Strategy<Value = Draw> {
    let n = F64_FIELDS.len();
    let unit = prop::collection::vec(0.0..1.0f64, n);
    let config = prop_oneof![
        4 => (
            prop::collection::vec(prop_oneof![3 => Just(0.0), 1 => -0.3..0.3f64], n),
            prop::collection::vec((0..n, wild()), 0..4),
        )
            .prop_map(|(s, w)| ConfigDraw::Perturbed(s, w)),
        4 => (unit, any::<bool>()).prop_map(|(u, wide)| ConfigDraw::InRange(u, wide)),
        1 => prop::collection::vec(wild(), n).prop_map(ConfigDraw::Wild),
    ];
    let count = prop_oneof![
        1 => Just(0u32),
        1 => Just(u32::MAX),
        12 => (0.0..9.0f64).prop_map(|x| 10f64.powf(x) as u32),
    ];
    (
        config,
        prop_oneof![8 => 0..5i32, 1 => any::<i32>()],
        prop_oneof![8 => 0..2i32, 1 => any::<i32>()],
        prop_oneof![8 => 0..2i32, 1 => any::<i32>()],
        prop_oneof![8 => 0..2i32, 1 => any::<i32>()],
        prop_oneof![8 => 0..2i32, 1 => any::<i32>()],
        (count.clone(), count),
    )
        .prop_map(
            |(config, law, switching, speed_method, estimator, reference_torque_filter, counts)| {
                Draw {
                    config,
                    law,
                    switching,
                    speed_method,
                    estimator,
                    reference_torque_filter,
                    counts,
                }
            },
        )
}

impl Draw {
    fn config(&self, ranges: &BTreeMap<&str, (f64, f64)>) -> hst_config {
        let mut c = hst_config::default();
        match &self.config {
            ConfigDraw::Perturbed(scales, wild) => {
                for ((_, at), s) in F64_FIELDS.iter().zip(scales) {
                    *at(&mut c) *= 10f64.powf(*s);
                }
                for &(i, v) in wild {
                    *F64_FIELDS[i].1(&mut c) = v;
                }
            }
            ConfigDraw::InRange(u, wide) => {
                for ((name, at), &u) in F64_FIELDS.iter().zip(u) {
                    let (min, max) = ranges[name];
                    *at(&mut c) = within(min, max, u);
                }
                // mostly within the rules that involve a second field
                let ts = c.sample_time_s;
                c.u_md = c.motor_min_displacement + (1.0 - c.motor_min_displacement) * u[0];
                c.observer_s_b1_per_s = within(1e-3, (0.999 / ts).min(1e5), u[1]);
                c.observer_s_b2_per_s = within(1e-3, (0.999 / ts).min(1e5), u[2]);
                c.supervision_pressure_max_pa = c.supervision_pressure_min_pa
                    + (1e8 - c.supervision_pressure_min_pa) * u[3].max(1e-9);
                if *wide {
                    for (name, at) in F64_FIELDS {
                        if name.starts_with("supervision_") {
                            *at(&mut c) = ranges[name].1;
                        }
                    }
                    c.supervision_pressure_min_pa = ranges["supervision_pressure_min_pa"].0;
                    c.supervision_ramp_to_neutral_s = 3.0;
                    c.supervision_encoder_max_step_counts =
                        ranges["supervision_encoder_max_step_counts"].1 as u32;
                }
            }
            ConfigDraw::Wild(values) => {
                for ((_, at), &v) in F64_FIELDS.iter().zip(values) {
                    *at(&mut c) = v;
                }
            }
        }
        c.law = self.law;
        c.switching = self.switching;
        c.speed_method = self.speed_method;
        c.estimator = self.estimator;
        c.reference_torque_filter = self.reference_torque_filter;
        match self.config {
            ConfigDraw::Perturbed(..) => {}
            ConfigDraw::InRange(_, true) => c.encoder_counts_per_rev = self.counts.0,
            _ => {
                (
                    c.encoder_counts_per_rev,
                    c.supervision_encoder_max_step_counts,
                ) = self.counts
            }
        }
        c
    }
}

/// One sample's inputs: a plausible operating point of the configuration
/// that moves by a random walk, or anything.
#[derive(Clone, Debug)]
struct Sample {
    /// The walk's steps (times the case's roughness) of the fractions that
    /// place each measurement within its plausible range.
    walk: [f64; 6],
    /// Measurement fields replaced by wild values.
    wild: Vec<(usize, f64)>,
    reference: [f64; 4],
}

fn sample() -> impl Strategy<Value = Sample> {
    (
        prop::array::uniform6(-1.0..1.0f64),
        prop_oneof![20 => Just(vec![]), 1 => prop::collection::vec((0..6usize, wild()), 1..3)],
        prop_oneof![
            12 => prop::array::uniform4(-1e3..1e3f64),
            1 => prop::array::uniform4(wild()),
        ],
    )
        .prop_map(|(walk, wild, reference)| Sample {
            walk,
            wild,
            reference,
        })
}

/// Where the walk of a case is: the fractions, the encoder count.
struct Walk {
    u: [f64; 6],
    count: i32,
    roughness: f64,
}

impl Sample {
    fn inputs(&self, c: &hst_config, walk: &mut Walk) -> (hst_measurements, hst_reference) {
        for (u, d) in walk.u.iter_mut().zip(self.walk) {
            *u = (*u + walk.roughness * d).clamp(0.0, 1.0);
        }
        let u = &walk.u;
        let dp = (u[0] - 0.3) * 0.8 * c.supervision_pressure_max_pa.clamp(0.0, 1e8);
        let charge = c.charge_pressure_pa;
        let step = (f64::from(c.supervision_encoder_max_step_counts.min(1 << 20)) * (u[2] - 0.5))
            .round() as i32;
        walk.count = walk.count.wrapping_add(step);
        let mut m = hst_measurements {
            p_a_pa: charge + dp.max(0.0),
            p_b_pa: charge - dp.min(0.0),
            encoder_count: walk.count,
            alpha_p: 2.0 * u[3] - 1.0,
            alpha_m: c.motor_min_displacement + (1.0 - c.motor_min_displacement) * u[4],
            pump_speed_rad_s: u[5] * c.supervision_pump_speed_max_rad_s,
        };
        for &(i, v) in &self.wild {
            match i {
                0 => m.p_a_pa = v,
                1 => m.p_b_pa = v,
                2 => m.encoder_count = v as i32,
                3 => m.alpha_p = v,
                4 => m.alpha_m = v,
                _ => m.pump_speed_rad_s = v,
            }
        }
        let [omega, dot, ddot, dddot] = self.reference;
        let r = hst_reference {
            omega_rad_s: omega,
            omega_dot_rad_s2: dot,
            omega_ddot_rad_s3: ddot,
            omega_dddot_rad_s4: dddot,
        };
        (m, r)
    }
}

#[test]
fn every_step_of_every_accepted_configuration_gives_finite_commands() {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    let ranges = ranges();
    let mut names: Vec<&str> = ConfigField::ALL.iter().map(|&f| c_field(f)).collect();
    names.extend([
        "law",
        "switching",
        "speed_method",
        "estimator",
        "reference_torque_filter",
    ]);
    let (accepted, steps, safe, model) = (
        AtomicU64::new(0),
        AtomicU64::new(0),
        AtomicU64::new(0),
        AtomicU64::new(0),
    );
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let start = Instant::now();
    let strategy = (
        draw(),
        prop::array::uniform6(0.0..1.0f64),
        -5.0..0.0f64,
        prop::collection::vec(sample(), 1..300),
    );
    let result = runner.run(&strategy, |(d, start, roughness, samples)| {
        let cfg = d.config(&ranges);
        let (code, field) = check(&cfg);
        let mut mem = Mem::new();
        let c = mem.ptr();
        // SAFETY: valid memory of the stated size, a valid config.
        let init = unsafe { hst_controller_init(c, HST_CONTROLLER_SIZE, &cfg) };
        prop_assert_eq!(init, code, "init and check disagree");
        if code != HST_OK {
            prop_assert!(
                matches!(
                    code,
                    HST_ERR_CONFIG_NOT_POSITIVE
                        | HST_ERR_CONFIG_NEGATIVE
                        | HST_ERR_CONFIG_OUT_OF_RANGE
                        | HST_ERR_CONFIG_UNKNOWN_ENUM
                ),
                "code {:?}",
                code
            );
            prop_assert!(names.contains(&field.as_str()), "field `{}`", field);
            return Ok(());
        }
        prop_assert_eq!(field, "");
        accepted.fetch_add(1, Ordering::Relaxed);
        let mut walk = Walk {
            u: start,
            count: 0,
            roughness: 10f64.powf(roughness),
        };
        for s in &samples {
            let (m, r) = s.inputs(&cfg, &mut walk);
            let mut out = hst_output::default();
            // SAFETY: an initialised controller, valid pointers.
            let rc = unsafe { hst_controller_step(c, &m, &r, &mut out) };
            let finite_reference = s.reference.iter().all(|v| v.is_finite());
            if !finite_reference {
                prop_assert_eq!(rc, HST_ERR_REFERENCE_NOT_FINITE);
                continue;
            }
            prop_assert_eq!(rc, HST_OK);
            steps.fetch_add(1, Ordering::Relaxed);
            let eps = cfg.motor_min_displacement;
            prop_assert!(
                out.u_p.is_finite() && (-1.0..=1.0).contains(&out.u_p),
                "u_p = {} ({:?} {:?})",
                out.u_p,
                m,
                r
            );
            prop_assert!(
                out.u_m.is_finite() && (eps..=1.0).contains(&out.u_m),
                "u_m = {} ({:?} {:?})",
                out.u_m,
                m,
                r
            );
            prop_assert_eq!(out.status & !63, 0, "unknown status bits");
            prop_assert_eq!(out.fault != 0, out.status & HST_STATUS_FAULT != 0);
            prop_assert_eq!(out.rejected & !out.fault, 0, "rejected but not latched");
            if out.fault != 0 {
                safe.fetch_add(1, Ordering::Relaxed);
            }
            if out.rejected & HST_SENSOR_MODEL != 0 {
                model.fetch_add(1, Ordering::Relaxed);
            }
        }
        Ok::<(), TestCaseError>(())
    });
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "fuzz_api: {cases} cases in {seconds:.1} s: {} configurations accepted, {} steps run, \
         {} of them in the safe state, {} MODEL rejections",
        accepted.into_inner(),
        steps.into_inner(),
        safe.into_inner(),
        model.into_inner()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
