//! Scenario files: parsing, layering, overrides, and clear errors for bad input.

use hst_sim::scenario::{ControllerKind, Disturbance, Scenario, ScenarioError, BUILTIN};

fn err(text: &str, sets: &[&str]) -> ScenarioError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml(text, "test.toml", &sets).expect_err("must be rejected")
}

fn invalid_key(e: &ScenarioError) -> &str {
    match e {
        ScenarioError::Invalid { key, .. } => key,
        other => panic!("expected an invalid value, got {other}"),
    }
}

#[test]
fn every_builtin_parses_and_validates() {
    for (name, _) in BUILTIN {
        let sc = Scenario::builtin(name, &[]).unwrap().unwrap();
        assert!(!sc.description.is_empty(), "{name} has no description");
    }
}

#[test]
fn paper_has_the_papers_deviations() {
    let sc = Scenario::builtin("paper", &[]).unwrap().unwrap();
    assert_eq!(sc.truth.scale.pump_time_constant_s, 0.5);
    assert_eq!(sc.truth.scale.motor_time_constant_s, 0.5);
    assert_eq!(sc.truth.scale.vehicle_mass_kg, 1.1);
    assert_eq!(sc.sensors.pressure_noise_std_bar, 0.1);
    assert_eq!(sc.sensors.encoder_counts_per_rev, 4096);
    let leak = Scenario::builtin("paper-leak", &[]).unwrap().unwrap();
    assert_eq!(leak.truth, sc.truth, "paper-leak is paper plus the leak");
    assert!(
        matches!(leak.disturbance[..], [Disturbance::ExtraLeakage { at_s, .. }] if at_s == 4.5)
    );
    let nominal = Scenario::builtin("nominal", &[]).unwrap().unwrap();
    assert_eq!(nominal.truth_params(), nominal.plant);
    assert_eq!(nominal.sensors.pressure_noise_std_bar, 0.0);
}

#[test]
fn show_output_parses_back_to_the_same_scenario() {
    for (name, _) in BUILTIN {
        let sc = Scenario::builtin(name, &[]).unwrap().unwrap();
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
    let sets = [
        "controller.sample_time_s=0.002".to_string(),
        "integrator.method=dopri5".to_string(),
        "controller.smc.switching=\"sign\"".to_string(),
        "sensors.seed=42".to_string(),
        "reference.segments=[{from_s=0.5, to_s=3.0, omega_rad_s=-50.0}]".to_string(),
    ];
    let sc = Scenario::builtin("paper", &sets).unwrap().unwrap();
    assert_eq!(sc.controller.sample_time_s, 0.002);
    assert_eq!(
        sc.integrator.method,
        hst_sim::scenario::IntegratorMethod::Dopri5
    );
    assert_eq!(
        sc.controller.smc.switching,
        hst_sim::scenario::SwitchingKind::Sign
    );
    assert_eq!(sc.sensors.seed, 42);
    assert_eq!(sc.reference.segments.len(), 1);
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err("duration_s = 10.0\n[plant\nvehicle_mass_kg = 1\n", &[]);
    let text = e.to_string();
    assert!(matches!(e, ScenarioError::Syntax { .. }), "{text}");
    assert!(text.starts_with("test.toml:"), "{text}");
    assert!(text.contains("line 2"), "{text}");
    assert!(text.contains("column"), "{text}");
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
}

#[test]
fn wrong_types_are_errors_naming_the_key() {
    let e = err("duration_s = \"long\"\n", &[]);
    assert!(e.to_string().contains("duration_s"), "{e}");
}

#[test]
fn non_physical_values_are_rejected_with_their_key() {
    assert_eq!(
        invalid_key(&err("[plant]\nvehicle_mass_kg = -6000.0\n", &[])),
        "plant.vehicle_mass_kg"
    );
    assert_eq!(
        invalid_key(&err("[plant]\nmotor_min_displacement = 1.0\n", &[])),
        "plant.motor_min_displacement"
    );
    assert_eq!(
        invalid_key(&err("[plant]\nmotor_min_displacement = 0.0\n", &[])),
        "plant.motor_min_displacement"
    );
    assert_eq!(
        invalid_key(&err("[controller]\nsample_time_s = 0.0\n", &[])),
        "controller.sample_time_s"
    );
    assert_eq!(
        invalid_key(&err("[controller]\nsample_time_s = -0.001\n", &[])),
        "controller.sample_time_s"
    );
    assert_eq!(
        invalid_key(&err(
            "duration_s = 1.0\n[controller]\nsample_time_s = 2.0\n",
            &[]
        )),
        "controller.sample_time_s"
    );
    assert_eq!(invalid_key(&err("duration_s = 0.0\n", &[])), "duration_s");
    assert_eq!(
        invalid_key(&err(
            "[reference]\nsegments = [{ from_s = 3.0, to_s = 1.0, omega_rad_s = 10.0 }]\n",
            &[]
        )),
        "reference.segments[0].to_s"
    );
    assert_eq!(
        invalid_key(&err(
            "[reference]\nsegments = [{ from_s = 0.0, to_s = 2.0, omega_rad_s = 10.0 }, { from_s = 1.0, to_s = 3.0, omega_rad_s = 0.0 }]\n",
            &[]
        )),
        "reference.segments[1].from_s"
    );
    assert_eq!(
        invalid_key(&err("[truth.scale]\nvehicle_mass_kg = 0.0\n", &[])),
        "truth.scale.vehicle_mass_kg"
    );
    assert_eq!(
        invalid_key(&err("[sensors]\npressure_noise_std_bar = -1.0\n", &[])),
        "sensors.pressure_noise_std_bar"
    );
    assert_eq!(
        invalid_key(&err("[integrator]\nsubsteps = 0\n", &[])),
        "integrator.substeps"
    );
    assert_eq!(
        invalid_key(&err("[initial]\nalpha_m = 0.1\n", &[])),
        "initial.alpha_m"
    );
    assert_eq!(
        invalid_key(&err("[controller.observer]\ns_b1_per_s = 2000.0\n", &[])),
        "controller.observer.s_b1_per_s"
    );
    assert_eq!(
        invalid_key(&err("[controller.pressure_reference]\nu_md = 1.5\n", &[])),
        "controller.pressure_reference.u_md"
    );
    let e = err("[plant]\nvehicle_mass_kg = -6000.0\n", &[]);
    let text = e.to_string();
    assert!(
        text.contains("test.toml") && text.contains("-6000") && text.contains("greater than 0"),
        "{text}"
    );
}

#[test]
fn open_loop_needs_its_tables_and_closed_loop_rejects_them() {
    let e = err("[controller]\nkind = \"open-loop\"\n", &[]);
    assert_eq!(invalid_key(&e), "controller.u_p");
    let e = err("[controller]\nu_p = [[0.0, 0.1]]\n", &[]);
    assert_eq!(invalid_key(&e), "controller.u_p");
    let e = err(
        "[controller]\nkind = \"open-loop\"\nu_p = [[1.0, 0.1], [0.5, 0.2]]\nu_m = [[0.0, 0.8]]\n",
        &[],
    );
    assert_eq!(invalid_key(&e), "controller.u_p[1]");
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
}
