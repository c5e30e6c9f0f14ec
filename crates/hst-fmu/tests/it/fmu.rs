//! The FMUs' variables and the C functions, without an importer (FMPy runs
//! them in tests/fmu).

use hst_fmu::fmi2::*;
use hst_fmu::model_description::guid;
use hst_fmu::package::{write_fmu, FmuSpec};
use hst_fmu::variables::{unit_of, variables, Causality, Part, Role, Value};
use hst_scenario::Scenario;
use std::ffi::CString;
use std::ptr::{null, null_mut};

fn scenario(name: &str) -> Scenario {
    Scenario::builtin(name, &[]).unwrap().unwrap()
}

#[test]
fn the_plants_readings_are_the_controllers_inputs_by_name() {
    for name in ["nominal", "paper-two-line"] {
        let sc = scenario(name);
        let plant = variables(Part::Plant, &sc);
        let ctrl = variables(Part::Controller, &sc);
        let names = |vs: &[hst_fmu::variables::Variable], c| {
            vs.iter()
                .filter(|v| v.causality == c)
                .map(|v| (v.name.clone(), std::mem::discriminant(&v.start)))
                .collect::<Vec<_>>()
        };
        let readings = names(&plant, Causality::Output);
        let measurements = names(&ctrl, Causality::Input);
        // the six measurements of the C interface, of the same type
        for m in [
            "p_a_pa",
            "p_b_pa",
            "encoder_count",
            "alpha_p",
            "alpha_m",
            "pump_speed_rad_s",
        ] {
            let r = readings.iter().find(|(n, _)| n == m);
            let i = measurements.iter().find(|(n, _)| n == m);
            assert!(r.is_some() && r == i, "{name}: {m}");
        }
        // the commands on both sides
        for c in ["u_p", "u_m"] {
            assert!(names(&plant, Causality::Input).iter().any(|(n, _)| n == c));
            assert!(names(&ctrl, Causality::Output).iter().any(|(n, _)| n == c));
        }
    }
}

#[test]
fn every_parameter_is_a_scenario_key_that_takes_its_start_value() {
    let sc = scenario("paper");
    let vars = variables(Part::ClosedLoop, &sc);
    let params: Vec<_> = vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.role == Role::ScenarioKey)
        .collect();
    assert!(params.len() > 100, "{}", params.len());
    // the one parameter that is not a scenario key
    let others: Vec<&str> = vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.role != Role::ScenarioKey)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(others, ["operator_from_inputs"]);
    for key in [
        "plant.vehicle_mass_kg",
        "truth.scale.vehicle_mass_kg",
        "sensors.seed",
        "controller.smc.lambda_p_per_s",
        "controller.sample_time_s",
        "reference.retime",
    ] {
        assert!(params.iter().any(|p| p.name == key), "{key}");
    }
    // as overrides, all at once: the scenario itself
    let sets: Vec<String> = params
        .iter()
        .map(|p| match p.start {
            Value::Real(x) => format!("{}={x:?}", p.name),
            Value::Integer(n) => format!("{}={n}", p.name),
            Value::Boolean(b) => format!("{}={b}", p.name),
        })
        .collect();
    let again = Scenario::builtin("paper", &sets).unwrap().unwrap();
    assert_eq!(again, sc);
}

#[test]
fn units_follow_the_names_and_factors_are_unitless() {
    assert_eq!(unit_of("dp_bar").unwrap().name, "bar");
    assert_eq!(
        unit_of("plant.internal_leakage_m3_per_s_pa").unwrap().name,
        "m3/(s.Pa)"
    );
    assert_eq!(unit_of("omega_ref_dot_rad_s2").unwrap().name, "rad/s2");
    assert_eq!(
        unit_of("controller.pi.pressure_damping_per_bar")
            .unwrap()
            .name,
        "1/bar"
    );
    assert!(unit_of("controller.kalman.torque_walk_nm_per_sqrt_s").is_none());
    assert!(unit_of("truth.scale.pump_speed_rpm").is_none());
    assert!(unit_of("alpha_p").is_none());
    // the factors to SI
    assert_eq!(
        unit_of("high_idle_rpm").unwrap().factor,
        2.0 * std::f64::consts::PI / 60.0
    );
    assert_eq!(unit_of("pump_displacement_cc").unwrap().factor, 1e-6);
}

#[test]
fn the_guid_follows_the_part_and_the_scenario() {
    let a = guid(Part::Plant, "x = 1\n");
    assert_eq!(a, guid(Part::Plant, "x = 1\n"));
    assert_ne!(a, guid(Part::Controller, "x = 1\n"));
    assert_ne!(a, guid(Part::Plant, "x = 2\n"));
    assert_eq!(a.len(), 38);
}

/// Unpacks the FMU `path` (by `unzip`) into `dir`: its resource URI.
fn unpacked(dir: &std::path::Path, part: Part, name: &str) -> (String, String) {
    let sc = scenario(name);
    let library = dir.join("lib.so");
    std::fs::write(
        &library,
        b"not a library: these tests call the functions directly",
    )
    .unwrap();
    let fmu = dir.join("x.fmu");
    let packed = write_fmu(
        &fmu,
        &FmuSpec {
            part,
            scenario_name: name,
            scenario: &sc,
            library: &library,
        },
    )
    .unwrap();
    let file = std::fs::File::open(&fmu).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    zip.extract(dir.join("x")).unwrap();
    let uri = format!("file://{}/x/resources", dir.display());
    (uri, packed.guid)
}

#[test]
fn the_c_functions_run_an_instance_and_refuse_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let (uri, guid) = unpacked(dir.path(), Part::ClosedLoop, "nominal");
    let (uri, guid, name) = (
        CString::new(uri).unwrap(),
        CString::new(guid).unwrap(),
        CString::new("a").unwrap(),
    );
    unsafe {
        // a wrong GUID, a model-exchange request, no resources: no instance
        let wrong = CString::new("{0}").unwrap();
        assert!(
            fmi2Instantiate(name.as_ptr(), 1, wrong.as_ptr(), uri.as_ptr(), null(), 0, 0).is_null()
        );
        assert!(
            fmi2Instantiate(name.as_ptr(), 0, guid.as_ptr(), uri.as_ptr(), null(), 0, 0).is_null()
        );
        assert!(fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0).is_null());
        // null components are errors, not crashes
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 0.001, 0), 3);
        assert_eq!(fmi2GetReal(null_mut(), null(), 0, null_mut()), 3);

        let c = fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), null(), 0, 0);
        assert!(!c.is_null());
        // a step before initialisation is an error
        assert_eq!(fmi2DoStep(c, 0.0, 0.001, 0), 3);
        fmi2Reset(c);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        // a null array with values asked for, an unknown reference
        assert_eq!(fmi2GetReal(c, null(), 1, null_mut()), 3);
        let mut x = [0.0];
        assert_eq!(
            fmi2GetReal(c, [1_000_000u32].as_ptr(), 1, x.as_mut_ptr()),
            3
        );
        // not a whole number of samples; a step not where the last ended
        fmi2Reset(c);
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        assert_eq!(fmi2DoStep(c, 0.0, 0.0015, 0), 3);
        fmi2Reset(c);
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        assert_eq!(fmi2DoStep(c, 0.5, 0.001, 0), 3);
        // a run: ten samples in one step
        fmi2Reset(c);
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 0), 0);
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(c, 2, &mut t), 0);
        assert!((t - 0.01).abs() < 1e-15);
        fmi2FreeInstance(c);
    }
}
