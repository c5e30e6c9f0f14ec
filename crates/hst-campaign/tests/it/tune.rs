//! Tuning: deterministic, within its budget, never worse than its start,
//! independent of the thread count; and the shipped tuned gains.

use hst_campaign::tune::{tune, tuned_keys, CostWeights, TuneError, TuneSpec, TuneStart};
use hst_scenario::{ControllerKind, EstimatorKind, ScenarioSource};
use hst_sim::metrics::metrics;
use hst_testkit::common::{all_finite, run_rows, with_tuned_gains, write_file};

fn spec(kind: ControllerKind, budget: usize) -> TuneSpec {
    TuneSpec {
        scenarios: vec![ScenarioSource::builtin("paper").unwrap().unwrap()],
        kind,
        start: TuneStart::Shipped,
        budget,
        overrides: vec!["duration_s=3.0".into(), "sensors.seed=2".into()],
        weights: CostWeights::default(),
    }
}

#[test]
fn tuning_is_deterministic_within_budget_and_never_worse_than_the_start() {
    let s = spec(ControllerKind::InverseDynamics, 40);
    let a = tune(&s, &|_, _| {}).unwrap();
    assert_eq!(a.evaluations, 40);
    assert!(a.best_cost <= a.initial_cost);
    // the gains as written lose nothing against the search's best
    assert!(a.cost <= a.best_cost, "{} > {}", a.cost, a.best_cost);
    assert!((4..=17).contains(&a.digits), "{}", a.digits);
    assert_eq!(
        a.gains.len(),
        tuned_keys(ControllerKind::InverseDynamics, EstimatorKind::Kalman).len()
    );
    let b = tune(&s, &|_, _| {}).unwrap();
    assert_eq!(a, b);
    // the observer's rates only where the observer runs
    let observer = |e| {
        tuned_keys(ControllerKind::SmcObserver, e)
            .iter()
            .filter(|k| k.starts_with("controller.observer."))
            .count()
    };
    assert_eq!(
        (
            observer(EstimatorKind::Paper),
            observer(EstimatorKind::Kalman)
        ),
        (2, 0)
    );
}

#[test]
fn tuning_does_not_depend_on_the_thread_count() {
    let mut s = spec(ControllerKind::PiScheduled, 30);
    s.scenarios
        .push(ScenarioSource::builtin("nominal").unwrap().unwrap());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| tune(&s, &|_, _| {})).unwrap();
    let b = two.install(|| tune(&s, &|_, _| {})).unwrap();
    assert_eq!(a, b);
}

#[test]
fn too_small_a_budget_is_an_error() {
    let e = tune(&spec(ControllerKind::SmcObserver, 5), &|_, _| {}).unwrap_err();
    assert!(matches!(e, TuneError::BudgetTooSmall { .. }), "{e}");
    let e = tune(&spec(ControllerKind::OpenLoop, 50), &|_, _| {}).unwrap_err();
    assert!(matches!(e, TuneError::NotTunable(_)), "{e}");
}

#[test]
fn every_kind_runs_finite_with_its_shipped_gains() {
    for kind in ControllerKind::CLOSED_LOOP {
        for name in ["paper", "paper-leak", "nominal"] {
            let sc = with_tuned_gains(name, kind);
            assert_eq!(sc.controller.kind, kind);
            assert!(all_finite(&run_rows(
                &sc,
                &format!("{name}, {}", kind.name())
            )));
        }
    }
}

/// The comparison's headline, as a regression: with the shipped gains and
/// the same (Kalman) front end the paper's controller tracks the speed
/// better than the industrial baseline and the pressure far better (the PI
/// has no pressure loop: Δp_d is not what it tracks).
#[test]
fn smc_observer_beats_the_scheduled_pi_on_the_papers_scenarios() {
    let m = |name: &str, kind: ControllerKind| {
        let sc = with_tuned_gains(name, kind);
        metrics(
            &run_rows(&sc, name),
            sc.metrics.from_s,
            sc.reference.end_s(),
        )
    };
    for name in ["paper", "paper-leak"] {
        let smc = m(name, ControllerKind::SmcObserver);
        let pi = m(name, ControllerKind::PiScheduled);
        assert!(smc.omega_iae < pi.omega_iae, "{name}: {smc:?} vs {pi:?}");
        assert!(smc.dp_iae < 0.1 * pi.dp_iae, "{name}: {smc:?} vs {pi:?}");
    }
}

#[test]
fn include_layers_a_gains_file_under_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let gains = "[controller]\nkind = \"pi-scheduled\"\n[controller.pi]\nkp_low = 0.7\n";
    write_file(dir.path(), "gains.toml", gains);
    let text = "base = \"paper\"\ninclude = [\"gains.toml\"]\n[controller.pi]\nkp_high = 0.9\n";
    let path = write_file(dir.path(), "s.toml", text);
    let sc = ScenarioSource::file(&path).unwrap().build(&[]).unwrap();
    assert_eq!(sc.controller.kind, ControllerKind::PiScheduled);
    assert_eq!(sc.controller.pi.kp_low, 0.7);
    assert_eq!(
        sc.controller.pi.kp_high, 0.9,
        "the file's own keys go on top"
    );
    assert_eq!(
        sc.truth.scale.vehicle_mass_kg, 1.1,
        "base below the include"
    );
    let shipped = ScenarioSource::from_toml("include = [\"gains:pi-scheduled\"]\n", "t", None)
        .unwrap()
        .build(&[])
        .unwrap();
    assert_eq!(shipped.controller.kind, ControllerKind::PiScheduled);
    let missing = write_file(dir.path(), "m.toml", "include = [\"nope.toml\"]\n");
    let missing = ScenarioSource::file(&missing).unwrap_err();
    assert!(missing.to_string().contains("nope.toml"), "{missing}");
    let unknown = ScenarioSource::from_toml("include = [\"gains:lqr\"]\n", "t", None).unwrap_err();
    assert!(unknown.to_string().contains("lqr"), "{unknown}");
}
