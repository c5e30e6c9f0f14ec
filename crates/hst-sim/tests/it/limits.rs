//! `[limits]`: a run beyond them is refused when its scenario is validated,
//! naming the key, its value and the limit; a raised limit admits it; DP5's
//! adaptive steps are held to the limit while they run.

use hst_scenario::{Limits, Scenario, ScenarioError};
use hst_sim::error::RunError;
use hst_sim::runner::run;
use hst_testkit::common::scenario;

/// The built-in `paper` with `sets` is refused for `key`, with a message
/// that says each of `says`.
fn refused(sets: &[&str], key: &str, says: &[&str]) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Scenario::builtin("paper", &sets).unwrap() {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let text = e.to_string();
            let ScenarioError::Invalid { key: got, .. } = e else {
                unreachable!()
            };
            assert_eq!(got, key, "{sets:?}: {text}");
            for s in says {
                assert!(text.contains(s), "{sets:?}: `{s}` not in: {text}");
            }
        }
        other => panic!("{sets:?}: expected an invalid scenario, got {other:?}"),
    }
}

#[test]
fn the_defaults_are_generous_and_every_built_in_is_within_them() {
    let limits = Limits::default();
    assert_eq!(
        (limits.max_samples, limits.max_plant_evaluations),
        (10_000_000, 400_000_000)
    );
    for (name, _) in hst_scenario::BUILTIN {
        assert!(Scenario::builtin(name, &[]).unwrap().is_ok(), "{name}");
    }
    // 10⁷ samples at 1 kHz, 10 RK4 substeps on each: still admitted
    let long = scenario("paper", &["duration_s=9999", "integrator.substeps=10"]);
    assert_eq!(long.samples(), 9_999_001);
}

#[test]
fn too_many_samples_are_refused_naming_the_keys_and_the_limit() {
    refused(
        &["duration_s=1e9"],
        "duration_s",
        &[
            "`duration_s` = 1000000000",
            "1000000000001 samples",
            "limits.max_samples = 10000000",
        ],
    );
    refused(
        &["duration_s=1000", "controller.sample_time_s=2e-5"],
        "duration_s",
        &["controller.sample_time_s = 0.00002 s", "50000001 samples"],
    );
    // below the controller's range, a sample time is refused by the core's rule first
    refused(
        &["controller.sample_time_s=1e-9"],
        "controller.sample_time_s",
        &["must lie within [1e-5, 0.1] s"],
    );
    // raised, the same run is a valid scenario (validation only: it does not run here)
    let sc = scenario("paper", &["duration_s=1e5", "limits.max_samples=100000001"]);
    assert_eq!(sc.samples(), 100_000_001);
    refused(
        &["duration_s=1e5", "limits.max_samples=100000000"],
        "duration_s",
        &["limits.max_samples = 100000000"],
    );
}

#[test]
fn substeps_are_bounded_and_plant_evaluations_limited() {
    refused(
        &["integrator.substeps=1000000000"],
        "integrator.substeps",
        &["at most 10000"],
    );
    refused(
        &["integrator.substeps=200", "duration_s=1000"],
        "integrator.substeps",
        &[
            "800 plant evaluations per sample interval",
            "800000000 over 1000000 intervals",
            "limits.max_plant_evaluations = 400000000",
        ],
    );
    scenario(
        "paper",
        &[
            "integrator.substeps=200",
            "duration_s=1000",
            "limits.max_plant_evaluations=800000000",
        ],
    );
    // DP5: at least 7 per interval, up front
    refused(
        &[
            "integrator.method=dopri5",
            "limits.max_plant_evaluations=69999",
        ],
        "integrator.method",
        &["at least 7", "70000 over 10000"],
    );
}

#[test]
fn dp5_is_held_to_the_limit_while_it_runs() {
    // Tight tolerances: DP5 takes more than one step in some intervals.
    let tight = [
        "integrator.method=dopri5",
        "integrator.rel_tol=1e-12",
        "integrator.abs_tol_dp_bar=1e-9",
        "integrator.abs_tol_omega_rad_s=1e-11",
    ];
    let (_, stats) = run(&scenario("paper", &tight)).unwrap();
    let needed = stats.rate_evaluations;
    assert!(needed > 70_000, "{needed}");
    let exact = format!("limits.max_plant_evaluations={needed}");
    let mut sets = tight.to_vec();
    sets.push(&exact);
    assert_eq!(run(&scenario("paper", &sets)).unwrap().1, stats);
    let short = format!("limits.max_plant_evaluations={}", needed - 1);
    sets.pop();
    sets.push(&short);
    match run(&scenario("paper", &sets)) {
        Err(e @ RunError::Diverged { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("limits.max_plant_evaluations")
                    && text.contains("t = ")
                    && text.contains("Δp = "),
                "{text}"
            );
        }
        other => panic!("expected the limit, got {other:?}"),
    }
}
