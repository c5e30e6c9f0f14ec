//! The core's configuration ranges and the pump-speed sensor, seen from the
//! scenarios: a value out of its range names the scenario key; every
//! built-in with every shipped gain set lies within the ranges; an
//! engine-speed reading with J1939 steps and jitter does not reach the law
//! through a differenced ω̇_P.

use hst_scenario::{defaults_of_format, ControllerKind, BUILTIN};
use hst_testkit::common::{invalid_key, rejected, run_metrics, scenario, with_tuned_gains};

#[test]
fn a_value_out_of_the_cores_range_names_its_scenario_key() {
    for (set, key, reason) in [
        (
            "plant.pump_displacement_cc=1e12",
            "plant.pump_displacement_cc",
            "must lie within [1e-8, 0.1] m³/rad (the controller's range, in SI units)",
        ),
        (
            "plant.vehicle_mass_kg=1e15",
            "plant.vehicle_mass_kg",
            "gives the controller's `nominal.inertia_kg_m2`, which must lie within \
             [1e-5, 1e6] kg·m² (the controller's range, in SI units)",
        ),
        (
            "plant.gearbox_friction_nm=1e9",
            "plant.gearbox_friction_nm",
            "must lie within [0, 1e7] N·m",
        ),
        (
            "controller.smc.lambda_p_per_s=1e200",
            "controller.smc.lambda_p_per_s",
            "must lie within [0.001, 1e5] 1/s",
        ),
        (
            "controller.speed_estimator.pump_bandwidth_rad_s=0.0",
            "controller.speed_estimator.pump_bandwidth_rad_s",
            "must be a finite number greater than 0",
        ),
        (
            "sensors.pump_speed_resolution_rpm=-0.125",
            "sensors.pump_speed_resolution_rpm",
            "must be a finite number of at least 0",
        ),
        (
            "sensors.pump_speed_noise_std_rpm=nan",
            "sensors.pump_speed_noise_std_rpm",
            "must be a finite number of at least 0",
        ),
    ] {
        let e = rejected("", &[set]);
        let (got, text) = invalid_key(&e);
        assert_eq!(got, key, "{text}");
        assert!(text.contains(reason), "{set}: {text}");
    }
}

#[test]
fn every_builtin_with_every_shipped_gain_set_lies_within_the_ranges() {
    // (an open-loop scenario's input tables belong to it alone)
    let closed = BUILTIN
        .iter()
        .filter(|(name, _)| scenario(name, &[]).controller.kind != ControllerKind::OpenLoop);
    for (name, _) in closed {
        for kind in ControllerKind::CLOSED_LOOP {
            // builds and validates, the core's check of every kind included
            with_tuned_gains(name, kind);
        }
    }
}

/// `paper-two-line` (a governed engine whose speed drops under load) with
/// the engine speed read in 0.125 rpm steps (the default) and 1 rpm of
/// jitter: through the pump-speed estimator the pump's chattering is that
/// of an ideal reading (the paper's front end with its gains; within a tenth with the
/// Kalman filter, whose prediction also takes ω̂_P); differenced (a bandwidth far above the sample rate
/// makes the estimator a difference quotient) it is a fifth more.
#[test]
fn the_engine_speed_reading_does_not_reach_the_law_differenced() {
    for (estimator, tolerance) in [("paper", 0.02), ("kalman", 0.1)] {
        let mut front_end = vec![format!("controller.estimator={estimator}")];
        if estimator == "paper" {
            // the gains of the paper's front end (format 2's; today's
            // defaults are tuned for the Kalman filter)
            front_end.extend(defaults_of_format(2));
        }
        let chatter = |sets: &[&str]| {
            let mut all = vec!["sensors.pump_speed_noise_std_rpm=1.0"];
            all.extend(front_end.iter().map(String::as_str));
            all.extend_from_slice(sets);
            run_metrics("paper-two-line", &all).1.chatter_u_p_per_s
        };
        let estimated = chatter(&[]);
        let ideal = chatter(&[
            "sensors.pump_speed_noise_std_rpm=0.0",
            "sensors.pump_speed_resolution_rpm=0.0",
        ]);
        let differenced = chatter(&["controller.speed_estimator.pump_bandwidth_rad_s=1e5"]);
        // the Kalman filter also predicts Δp with ω̂_P: a little more of it shows
        assert!(
            (estimated / ideal - 1.0).abs() < tolerance,
            "{estimator}: estimated {estimated}, ideal {ideal}"
        );
        assert!(
            differenced > 1.15 * estimated,
            "{estimator}: differenced {differenced}, estimated {estimated}"
        );
    }
}
