//! The controller's guarantees: every configuration value within its
//! physical range, a total step (finite commands whatever comes in), and a
//! pump-speed reading whose steps do not reach the law.

use crate::common::config;
use hst_core::controller::{
    ConfigError, ConfigField, ControllerConfig, DriveController, Law, Measurements, Requirement,
};
use hst_core::smc::SmcConfig;
use hst_core::supervisor::sensor;
use hst_core::trajectory::SpeedReference;

fn paper() -> ControllerConfig {
    config(SmcConfig::PAPER.switching)
}

/// The configurations the C interface used to accept and then answer with
/// NaN commands and no fault: each is now rejected, naming its field and
/// its range (λ_M as λ_P: the C API's test has both).
#[test]
fn the_configurations_that_gave_nan_commands_are_rejected() {
    type Edit = fn(&mut ControllerConfig);
    let cases: [(Edit, ConfigField, &str); 5] = [
        (
            |c| c.nominal.pump_displacement_m3_per_rad = 1e308,
            ConfigField::NominalPumpDisplacement,
            "`nominal.pump_displacement_m3_per_rad` must lie within [1e-8, 0.1] m³/rad \
             (the controller's range, in SI units)",
        ),
        (
            |c| c.nominal.capacitance_m3_per_pa = 5e-324,
            ConfigField::NominalCapacitance,
            "`nominal.capacitance_m3_per_pa` must lie within [1e-15, 1e-6] m³/Pa \
             (the controller's range, in SI units)",
        ),
        (
            |c| c.nominal.inertia_kg_m2 = 1e-300,
            ConfigField::NominalInertia,
            "`nominal.inertia_kg_m2` must lie within [1e-5, 1e6] kg·m² \
             (the controller's range, in SI units)",
        ),
        (
            |c| c.nominal.damping_nm_s_per_rad = 1e308,
            ConfigField::NominalDamping,
            "`nominal.damping_nm_s_per_rad` must lie within [0, 1e6] N·m·s/rad \
             (the controller's range, in SI units)",
        ),
        (
            |c| {
                if let Law::SlidingMode(smc) = &mut c.law {
                    smc.lambda_p_per_s = 1e200;
                }
            },
            ConfigField::LawLambdaP,
            "`law.lambda_p_per_s` must lie within [0.001, 1e5] 1/s \
             (the controller's range, in SI units)",
        ),
    ];
    for (edit, field, message) in cases {
        let mut cfg = paper();
        edit(&mut cfg);
        let e = DriveController::new(cfg).unwrap_err();
        assert_eq!(
            e,
            ConfigError {
                field,
                requirement: Requirement::Within(field),
            }
        );
        assert_eq!(e.to_string(), message);
    }
    // the sign rules come first, with their own requirement
    let mut cfg = paper();
    cfg.nominal.inertia_kg_m2 = -1.0;
    assert_eq!(
        DriveController::new(cfg).unwrap_err().requirement,
        Requirement::Positive
    );
}

/// Every value at the ends of every range makes a valid configuration
/// where no other rule is involved (the ranges are what the check admits).
#[test]
fn the_ends_of_each_range_are_admitted() {
    let mut cfg = paper();
    cfg.nominal.pump_displacement_m3_per_rad = 0.1;
    cfg.nominal.motor_displacement_m3_per_rad = 1e-8;
    cfg.nominal.capacitance_m3_per_pa = 1e-15;
    cfg.nominal.inertia_kg_m2 = 1e6;
    cfg.nominal.damping_nm_s_per_rad = 1e6;
    cfg.nominal.load_torque_nm = -1e7;
    cfg.sample_time_s = 1e-5;
    assert!(DriveController::new(cfg).is_ok());
    cfg.nominal.inertia_kg_m2 = 1e6 * (1.0 + 1e-15);
    assert_eq!(
        DriveController::new(cfg).unwrap_err().field,
        ConfigField::NominalInertia
    );
}

fn at_rest() -> Measurements {
    Measurements {
        p_a_pa: 4e6,
        p_b_pa: 2e6,
        encoder_count: 0,
        alpha_p: 0.3,
        alpha_m: 0.7,
        pump_speed_rad_s: 209.44,
    }
}

/// A non-finite intermediate (here from a NaN or infinite reference, which
/// the Rust API passes on) latches `MODEL` and yields the safe ramp: the
/// commands stay finite, start from the measured angles and end at pump
/// neutral and full motor displacement.
#[test]
fn a_non_finite_intermediate_latches_a_fault_and_yields_the_safe_ramp() {
    for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e308] {
        let mut c = DriveController::new(paper()).unwrap();
        for _ in 0..100 {
            let out = c.step(&at_rest(), &SpeedReference::default());
            assert_eq!(out.status.fault, 0);
        }
        let reference = SpeedReference {
            omega_ddot: bad,
            ..SpeedReference::default()
        };
        let out = c.step(&at_rest(), &reference);
        assert_eq!(
            (out.status.rejected, out.status.fault),
            (sensor::MODEL, sensor::MODEL),
            "ω̈_Md = {bad}"
        );
        assert!(out.u_p.is_finite() && out.u_m.is_finite());
        assert!((out.u_p - 0.3).abs() < 1e-3 && (out.u_m - 0.7).abs() < 1e-3);
        // the ramp: 3 s to u_P = 0, u_M = 1, finite all the way
        let mut last = out;
        for _ in 0..3100 {
            last = c.step(&at_rest(), &SpeedReference::default());
            assert!(last.u_p.is_finite() && last.u_m.is_finite());
            assert_eq!(last.status.fault, sensor::MODEL);
        }
        assert_eq!((last.u_p, last.u_m), (0.0, 1.0));
    }
}

/// A 1 rpm step of the engine-speed reading (one J1939 value to the next
/// 8) barely moves the pump command: the step reaches the law through
/// ω̇_P only as a filtered derivative (0.09 % of the pump's stroke).
/// Differenced over one sample it moved u_P by 2.5 % of the stroke.
#[test]
fn a_one_rpm_step_of_the_pump_speed_barely_moves_the_pump_command() {
    let rpm = core::f64::consts::TAU / 60.0;
    let run = |step_rad_s: f64| {
        let mut c = DriveController::new(paper()).unwrap();
        (0..700)
            .map(|k| {
                let m = Measurements {
                    pump_speed_rad_s: 209.44 + if k >= 500 { step_rad_s } else { 0.0 },
                    ..at_rest()
                };
                c.step(&m, &SpeedReference::default()).u_p
            })
            .collect::<Vec<_>>()
    };
    let (still, stepped) = (run(0.0), run(rpm));
    let worst = still
        .iter()
        .zip(&stepped)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "u_P moved by {worst}");
}
