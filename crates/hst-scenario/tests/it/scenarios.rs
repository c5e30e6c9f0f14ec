//! Scenario files: parsing, layering, overrides, and clear errors for bad input.

use hst_scenario::{ControllerKind, Disturbance, Scenario, ScenarioError, BUILTIN};
use hst_testkit::common::{invalid_key, rejected as err, scenario};

#[test]
fn every_builtin_parses_and_validates() {
    for (name, _) in BUILTIN {
        let sc = scenario(name, &[]);
        assert!(!sc.description.is_empty(), "{name} has no description");
    }
}

#[test]
fn paper_has_the_papers_deviations() {
    let sc = scenario("paper", &[]);
    assert_eq!(sc.truth.scale.pump_time_constant_s, 0.5);
    assert_eq!(sc.truth.scale.motor_time_constant_s, 0.5);
    assert_eq!(sc.truth.scale.vehicle_mass_kg, 1.1);
    assert_eq!(sc.sensors.pressure_noise_std_bar, 0.1);
    assert_eq!(sc.sensors.encoder_counts_per_rev, 4096);
    let leak = scenario("paper-leak", &[]);
    assert_eq!(leak.truth, sc.truth, "paper-leak is paper plus the leak");
    assert!(
        matches!(leak.disturbance[..], [Disturbance::ExtraLeakage { at_s, .. }] if at_s == 4.5)
    );
    let nominal = scenario("nominal", &[]);
    assert_eq!(nominal.truth_params(), nominal.plant);
    assert_eq!(nominal.sensors.pressure_noise_std_bar, 0.0);
}

#[test]
fn show_output_parses_back_to_the_same_scenario() {
    for (name, _) in BUILTIN {
        let sc = scenario(name, &[]);
        let text = sc.to_toml();
        let again = Scenario::from_toml(&text, name, &[]).unwrap();
        assert_eq!(again, sc, "{name}");
        // every key is there
        assert!(text.contains("vehicle_mass_kg"));
        assert!(text.contains("[controller.smc]"));
        assert!(text.contains("[integrator]"));
        assert!(text.contains("internal_leakage_m3_per_s_pa = 1.5e-12"));
    }
}

#[test]
fn overrides_are_parsed_as_toml_with_bare_words_as_strings() {
    let sc = scenario(
        "paper",
        &[
            "controller.sample_time_s=0.002",
            "integrator.method=dopri5",
            "controller.smc.switching=\"sign\"",
            "sensors.seed=42",
            "reference.segments=[{from_s=0.5, to_s=3.0, omega_rad_s=-50.0}]",
        ],
    );
    assert_eq!(sc.controller.sample_time_s, 0.002);
    assert_eq!(sc.integrator.method, hst_scenario::IntegratorMethod::Dopri5);
    assert_eq!(
        sc.controller.smc.switching,
        hst_scenario::SwitchingKind::Sign
    );
    assert_eq!(sc.sensors.seed, 42);
    assert_eq!(sc.reference.segments.len(), 1);
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err("duration_s = 10.0\n[plant\nvehicle_mass_kg = 1\n", &[]);
    let text = e.to_string();
    assert!(matches!(e, ScenarioError::Syntax { .. }), "{text}");
    // the file, the line, the column and the parser's message; not the line
    assert_eq!(
        text,
        "test.toml: line 2, column 7: invalid table header; expected `.`, `]`"
    );
}

#[test]
fn unknown_keys_are_errors_naming_the_key() {
    let e = err("[plant]\nvehicle_mas_kg = 6000.0\n", &[]);
    let text = e.to_string();
    assert!(matches!(e, ScenarioError::Schema { .. }), "{text}");
    assert!(text.contains("vehicle_mas_kg"), "{text}");
    assert!(text.contains("plant"), "{text}");
    let e = err("", &["controller.smc.lambda=3"]);
    assert!(e.to_string().contains("lambda"), "{e}");
    let e = err("[[disturbance]]\nkind = \"earthquake\"\nat_s = 1.0\n", &[]);
    assert!(e.to_string().contains("earthquake"), "{e}");
    let e = err(
        "",
        &["fault=[{kind=\"sensor-stuck\",sensor=\"gyro\",at_s=1.0}]"],
    );
    assert!(matches!(e, ScenarioError::Schema { .. }), "{e}");
    assert!(e.to_string().contains("gyro"), "{e}");
}

#[test]
fn wrong_types_are_errors_naming_the_key() {
    let e = err("duration_s = \"long\"\n", &[]);
    assert!(e.to_string().contains("duration_s"), "{e}");
}

/// A scenario that breaks one rule: TOML text or one override.
enum Bad {
    Toml(&'static str),
    Set(&'static str),
}

/// One row per rule, in every section, with the key it must name: the
/// sections' own rules, the rules relating sections, and the core's rules of
/// the controller configuration translated to the scenario's keys.
const INVALID: &[(Bad, &str)] = {
    use Bad::{Set, Toml};
    &[
        (Set("duration_s=0.0"), "duration_s"),
        (Set("metrics.from_s=10.0"), "metrics.from_s"),
        (Set("metrics.from_s=-1.0"), "metrics.from_s"),
        // [plant]: VehicleParams::check and the relief setting
        (Toml("[plant]\nvehicle_mass_kg = -6000.0\n"), "plant.vehicle_mass_kg"),
        (Toml("[plant]\nmotor_min_displacement = 1.0\n"), "plant.motor_min_displacement"),
        (Toml("[plant]\nmotor_min_displacement = 0.0\n"), "plant.motor_min_displacement"),
        (Set("plant.charge_pressure_bar=500.0"), "plant.charge_pressure_bar"),
        // the core's rule on what the keys give: C_H = V/β underflows to 0
        (Set("plant.line_volume_l=1e-320"), "plant.line_volume_l"),
        // [truth]
        (Toml("[truth.scale]\nvehicle_mass_kg = 0.0\n"), "truth.scale.vehicle_mass_kg"),
        (Set("truth.scale.motor_min_displacement=5.0"), "truth.scale.motor_min_displacement"),
        // [engine]
        (Set("engine.inertia_kg_m2=0.0"), "engine.inertia_kg_m2"),
        (Set("engine.high_idle_rpm=-1.0"), "engine.high_idle_rpm"),
        (Set("engine.drag_torque_nm=-1.0"), "engine.drag_torque_nm"),
        (Set("engine.droop=1.0"), "engine.droop"),
        (Set("engine.full_load_torque=[]"), "engine.full_load_torque"),
        (Set("engine.full_load_torque=[[1000.0, 300.0], [900.0, 400.0]]"), "engine.full_load_torque[1]"),
        (Set("engine.full_load_torque=[[1000.0, -1.0]]"), "engine.full_load_torque[0]"),
        // [[disturbance]], [[fault]]
        (Set("disturbance=[{kind=\"extra-leakage\",at_s=-1.0,coefficient_m3_per_s_pa=0.0}]"), "disturbance[0].at_s"),
        (Set("disturbance=[{kind=\"extra-leakage\",at_s=1.0,coefficient_m3_per_s_pa=-1e-12}]"), "disturbance[0].coefficient_m3_per_s_pa"),
        (Set("disturbance=[{kind=\"load-torque-step\",at_s=1.0,torque_nm=nan}]"), "disturbance[0].torque_nm"),
        (Set("fault=[{kind=\"sensor-stuck\",sensor=\"encoder\",at_s=-1.0}]"), "fault[0].at_s"),
        (Set("fault=[{kind=\"sensor-stuck\",sensor=\"encoder\",at_s=1.0,offset=2.0}]"), "fault[0].offset"),
        (Set("fault=[{kind=\"sensor-offset\",sensor=\"pressure-a\",at_s=1.0,offset=inf}]"), "fault[0].offset"),
        // [sensors]
        (Toml("[sensors]\npressure_noise_std_bar = -1.0\n"), "sensors.pressure_noise_std_bar"),
        (Set("sensors.encoder_counts_per_rev=0"), "sensors.encoder_counts_per_rev"),
        // [controller]: sample time, open-loop tables
        (Toml("[controller]\nsample_time_s = 0.0\n"), "controller.sample_time_s"),
        (Toml("[controller]\nsample_time_s = -0.001\n"), "controller.sample_time_s"),
        (Toml("duration_s = 1.0\n[controller]\nsample_time_s = 2.0\n"), "controller.sample_time_s"),
        (Toml("[controller]\nkind = \"open-loop\"\n"), "controller.u_p"),
        (Toml("[controller]\nu_p = [[0.0, 0.1]]\n"), "controller.u_p"),
        (Toml("[controller]\nkind = \"open-loop\"\nu_p = [[1.0, 0.1], [0.5, 0.2]]\nu_m = [[0.0, 0.8]]\n"), "controller.u_p[1]"),
        (Toml("[controller]\nkind = \"open-loop\"\nu_p = [[0.0, 0.1]]\nu_m = [[0.0, nan]]\n"), "controller.u_m"),
        // [controller.smc]; the boundary layer also under sign switching
        // (super-twisting uses it), every law whichever kind runs
        (Set("controller.smc.lambda_p_per_s=0.0"), "controller.smc.lambda_p_per_s"),
        (Set("controller.smc.lambda_m_per_s=nan"), "controller.smc.lambda_m_per_s"),
        (Set("controller.smc.eta_p_bar_per_s2=-5.0"), "controller.smc.eta_p_bar_per_s2"),
        (Set("controller.smc.eta_m_rad_per_s3=-1.0"), "controller.smc.eta_m_rad_per_s3"),
        (Set("controller.smc.time_constant_ratio_min=0.0"), "controller.smc.time_constant_ratio_min"),
        (Set("controller.smc.time_constant_ratio_min=1.5"), "controller.smc.time_constant_ratio_min"),
        (Set("controller.smc.time_constant_ratio_max=0.5"), "controller.smc.time_constant_ratio_max"),
        (Set("controller.smc.boundary_layer_p_bar_per_s=0.0"), "controller.smc.boundary_layer_p_bar_per_s"),
        (Toml("[controller.smc]\nswitching = \"sign\"\nboundary_layer_m_rad_per_s2 = 0.0\n"), "controller.smc.boundary_layer_m_rad_per_s2"),
        (Set("controller.smc.motor_gain_dp_min_bar=0.0"), "controller.smc.motor_gain_dp_min_bar"),
        // [controller.super_twisting], [controller.pi] (kind smc-observer)
        (Set("controller.super_twisting.alpha_p_bar_per_s2=-1.0"), "controller.super_twisting.alpha_p_bar_per_s2"),
        (Set("controller.super_twisting.beta_p_bar_per_s3=-1.0"), "controller.super_twisting.beta_p_bar_per_s3"),
        (Set("controller.super_twisting.alpha_m_rad_per_s3=-1.0"), "controller.super_twisting.alpha_m_rad_per_s3"),
        (Set("controller.super_twisting.beta_m_rad_per_s4=inf"), "controller.super_twisting.beta_m_rad_per_s4"),
        (Set("controller.pi.kp_low=-1.0"), "controller.pi.kp_low"),
        (Set("controller.pi.kp_high=-1.0"), "controller.pi.kp_high"),
        (Set("controller.pi.ki_low_per_s=-1.0"), "controller.pi.ki_low_per_s"),
        (Set("controller.pi.ki_high_per_s=-1.0"), "controller.pi.ki_high_per_s"),
        (Set("controller.pi.corner_fraction=0.0"), "controller.pi.corner_fraction"),
        (Set("controller.pi.pressure_damping_per_bar=-1.0"), "controller.pi.pressure_damping_per_bar"),
        (Set("controller.pi.damping_filter_s=0.0"), "controller.pi.damping_filter_s"),
        // the front end
        (Toml("[controller.observer]\ns_b1_per_s = 2000.0\n"), "controller.observer.s_b1_per_s"),
        (Set("controller.observer.s_b2_per_s=0.0"), "controller.observer.s_b2_per_s"),
        (Set("controller.speed_estimator.bandwidth_rad_s=0.0"), "controller.speed_estimator.bandwidth_rad_s"),
        (Toml("[controller.pressure_reference]\nu_md = 1.5\n"), "controller.pressure_reference.u_md"),
        (Set("controller.pressure_reference.u_md=0.1"), "controller.pressure_reference.u_md"),
        (Set("controller.pressure_reference.dp_max_bar=0.0"), "controller.pressure_reference.dp_max_bar"),
        (Set("controller.pressure_reference.dp_max_bar=500.0"), "controller.pressure_reference.dp_max_bar"),
        (Set("controller.pressure_reference.torque_filter_s=-1.0"), "controller.pressure_reference.torque_filter_s"),
        // [controller.supervision]
        (Set("controller.supervision.pressure_min_bar=nan"), "controller.supervision.pressure_min_bar"),
        (Set("controller.supervision.pressure_max_bar=-5.0"), "controller.supervision.pressure_max_bar"),
        (Set("controller.supervision.low_line_tolerance_bar=0.0"), "controller.supervision.low_line_tolerance_bar"),
        (Set("controller.supervision.angle_tolerance=-0.1"), "controller.supervision.angle_tolerance"),
        (Set("controller.supervision.pump_speed_max_rpm=0.0"), "controller.supervision.pump_speed_max_rpm"),
        (Set("controller.supervision.motor_speed_max_rad_s=0.0"), "controller.supervision.motor_speed_max_rad_s"),
        (Set("controller.supervision.frozen_time_s=0.0"), "controller.supervision.frozen_time_s"),
        (Set("controller.supervision.ramp_to_neutral_s=-1.0"), "controller.supervision.ramp_to_neutral_s"),
        (Set("controller.supervision.leakage_max_l_min=0.0"), "controller.supervision.leakage_max_l_min"),
        (Set("controller.supervision.disturbance_torque_max_nm=-1.0"), "controller.supervision.disturbance_torque_max_nm"),
        // [reference]: the core's SpeedTrajectory::new
        (Set("reference.initial_omega_rad_s=nan"), "reference.initial_omega_rad_s"),
        (Toml("[reference]\nsegments = [{ from_s = 3.0, to_s = 1.0, omega_rad_s = 10.0 }]\n"), "reference.segments[0].to_s"),
        (Toml("[reference]\nsegments = [{ from_s = 0.0, to_s = 2.0, omega_rad_s = 10.0 }, { from_s = 1.0, to_s = 3.0, omega_rad_s = 0.0 }]\n"), "reference.segments[1].from_s"),
        (Set("reference.segments=[{from_s=0.5, to_s=3.0, omega_rad_s=inf}]"), "reference.segments[0].omega_rad_s"),
        // [reference.governor]: the core's GovernorConfig::validate, also without retime
        (Set("reference.governor.pressure_margin=0.6"), "reference.governor.pressure_margin"),
        (Set("reference.governor.flow_margin=-0.1"), "reference.governor.flow_margin"),
        (Set("reference.governor.lambda_min=0.0"), "reference.governor.lambda_min"),
        (Toml("[reference]\nretime = false\n[reference.governor]\nrate_down_per_s = nan\n"), "reference.governor.rate_down_per_s"),
        (Set("reference.governor.rate_up_per_s=1000.0"), "reference.governor.rate_up_per_s"),
        (Set("reference.governor.smoothing_s=0.0"), "reference.governor.smoothing_s"),
        // [integrator], [initial]
        (Toml("[integrator]\nsubsteps = 0\n"), "integrator.substeps"),
        (Set("integrator.rel_tol=0.0"), "integrator.rel_tol"),
        (Set("integrator.abs_tol_dp_bar=-1.0"), "integrator.abs_tol_dp_bar"),
        (Set("integrator.abs_tol_omega_rad_s=0.0"), "integrator.abs_tol_omega_rad_s"),
        (Set("initial.alpha_p=2.0"), "initial.alpha_p"),
        (Toml("[initial]\nalpha_m = 0.1\n"), "initial.alpha_m"),
        (Set("initial.omega_rad_s=nan"), "initial.omega_rad_s"),
        (Set("initial.dp_bar=1000.0"), "initial.dp_bar"),
    ]
};

#[test]
fn every_rule_names_its_key_the_value_and_the_file() {
    for (bad, key) in INVALID {
        let (e, value) = match bad {
            Bad::Toml(text) => (err(text, &[]), text.rsplit(" = ").next().unwrap_or("")),
            Bad::Set(set) => (err("", &[set]), set.split_once('=').map_or("", |(_, v)| v)),
        };
        let (got, text) = invalid_key(&e);
        assert_eq!(got, *key, "{text}");
        assert!(
            text.starts_with(&format!("test.toml: `{key}` = ")),
            "{text}"
        );
        // a scalar value is shown as given (a truth rule shows the truth
        // value its factor gives)
        if let (Ok(v), false) = (value.trim().parse::<f64>(), key.starts_with("truth.")) {
            assert!(text.contains(&format!("= {v}: ")), "{text}");
        }
    }
}

#[test]
fn the_cores_rules_are_worded_in_the_scenarios_keys_and_units() {
    let reason = |sets: &[&str]| invalid_key(&err("", sets)).1;
    assert_eq!(
        reason(&["controller.observer.s_b1_per_s=2000.0"]),
        "test.toml: `controller.observer.s_b1_per_s` = 2000: times controller.sample_time_s \
         must be below 1 (the discrete observer would be unstable)"
    );
    assert_eq!(
        reason(&["controller.pressure_reference.u_md=0.1"]),
        "test.toml: `controller.pressure_reference.u_md` = 0.1: must lie within \
         [plant.motor_min_displacement, 1]"
    );
    assert_eq!(
        reason(&["controller.supervision.pressure_max_bar=-5.0"]),
        "test.toml: `controller.supervision.pressure_max_bar` = -5: must be finite and above \
         controller.supervision.pressure_min_bar"
    );
    assert!(
        reason(&["plant.line_volume_l=1e-320"]).ends_with(
            ": gives the controller's `nominal.capacitance_m3_per_pa`, which must be a finite \
             number greater than 0"
        ),
        "{}",
        reason(&["plant.line_volume_l=1e-320"])
    );
    // bar as given, not the core's Pa
    assert_eq!(
        reason(&["controller.smc.eta_p_bar_per_s2=-5.0"]),
        "test.toml: `controller.smc.eta_p_bar_per_s2` = -5: must be a finite number of at least 0"
    );
    // the pi's gains are checked while smc-observer runs, and the other way round
    let pi = [
        "controller.kind=pi-scheduled",
        "controller.smc.lambda_p_per_s=0.0",
    ];
    assert_eq!(
        invalid_key(&err("", &pi)).0,
        "controller.smc.lambda_p_per_s"
    );
    let e = err("[plant]\nvehicle_mass_kg = -6000.0\n", &[]);
    let text = e.to_string();
    assert!(
        text.contains("test.toml") && text.contains("-6000") && text.contains("greater than 0"),
        "{text}"
    );
}

#[test]
fn open_loop_with_its_tables_is_valid() {
    let ok = Scenario::from_toml(
        "[controller]\nkind = \"open-loop\"\nu_p = [[0.0, 0.0], [1.0, 0.5]]\nu_m = [[0.0, 0.8]]\n",
        "t",
        &[],
    )
    .unwrap();
    assert_eq!(ok.controller.kind, ControllerKind::OpenLoop);
}

#[test]
fn base_must_name_a_builtin() {
    let e = err("base = \"papr\"\n", &[]);
    assert!(matches!(e, ScenarioError::UnknownBase { .. }), "{e}");
    let sc = Scenario::from_toml("base = \"paper\"\nduration_s = 3.0\n", "t", &[]).unwrap();
    assert_eq!(sc.duration_s, 3.0);
    assert_eq!(sc.truth.scale.vehicle_mass_kg, 1.1);
}

#[test]
fn malformed_override_is_an_error() {
    let e = err("", &["duration_s"]);
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
    let e = err("duration_s = 5.0", &["duration_s.x=1"]);
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
    let e = err("", &["duration_s.x=1"]);
    assert!(e.to_string().contains("duration_s"), "{e}");
    assert_eq!(
        err("", &["novalue"]).to_string(),
        "override `novalue`: expected key=value"
    );
}
