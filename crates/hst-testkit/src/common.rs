//! Helpers shared by the scenario and simulation tests: a file written for a
//! test, a built-in scenario with overrides, run to its rows and metrics,
//! and the key a scenario that must be rejected is rejected for.

use hst_scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource};
use hst_sim::metrics::{metrics_of_run, Metrics};
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use std::path::{Path, PathBuf};

fn owned(sets: &[&str]) -> Vec<String> {
    sets.iter().map(|s| s.to_string()).collect()
}

/// `text` written to the file `name` in the folder `dir`; its path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    path
}

/// The built-in scenario `name` with the overrides `sets` (`key=value`).
pub fn scenario(name: &str, sets: &[&str]) -> Scenario {
    Scenario::builtin(name, &owned(sets))
        .unwrap_or_else(|| panic!("{name} is not built in"))
        .unwrap_or_else(|e| panic!("{name} {sets:?}: {e}"))
}

/// The built-in scenario `name` with the shipped tuned gains of `kind` on top.
pub fn with_tuned_gains(name: &str, kind: ControllerKind) -> Scenario {
    ScenarioSource::builtin(name)
        .unwrap_or_else(|| panic!("{name} is not built in"))
        .and_then(|s| s.with_tuned_gains(kind))
        .and_then(|s| s.build(&[]))
        .unwrap_or_else(|e| panic!("{name}, {}: {e}", kind.name()))
}

/// Every row of a run of `sc`; `what` names it if the run fails.
pub fn run_rows(sc: &Scenario, what: &str) -> Vec<TraceRow> {
    run(sc).unwrap_or_else(|e| panic!("{what}: {e}")).0
}

/// Every row of a run of the built-in `name` with the overrides `sets`.
pub fn rows(name: &str, sets: &[&str]) -> Vec<TraceRow> {
    run_rows(&scenario(name, sets), &format!("{name} {sets:?}"))
}

/// The rows and the metrics (from the scenario's `metrics.from_s`) of a run
/// of the built-in `name` with the overrides `sets`.
pub fn run_metrics(name: &str, sets: &[&str]) -> (Vec<TraceRow>, Metrics) {
    let sc = scenario(name, sets);
    let rows = run_rows(&sc, &format!("{name} {sets:?}"));
    let m = metrics_of_run(&rows, &sc);
    (rows, m)
}

/// Every value of every row is finite.
pub fn all_finite(rows: &[TraceRow]) -> bool {
    rows.iter()
        .all(|r| r.values().iter().all(|v| v.is_finite()))
}

/// The error of a scenario that must be rejected: TOML `text` (named
/// `test.toml`) with the overrides `sets`.
pub fn rejected(text: &str, sets: &[&str]) -> ScenarioError {
    match Scenario::from_toml(text, "test.toml", &owned(sets)) {
        Ok(_) => panic!("must be rejected: {text:?} {sets:?}"),
        Err(e) => e,
    }
}

/// The key of an invalid value, and the whole message.
pub fn invalid_key(e: &ScenarioError) -> (&str, String) {
    match e {
        ScenarioError::Invalid { key, .. } => (key, e.to_string()),
        other => panic!("expected an invalid value, got {other}"),
    }
}

/// The loop of `sc` stepped a sample at a time ([`hst_sim::closed_loop::ClosedLoop`])
/// gives every column of the run's rows bit for bit; `what` names it.
pub fn assert_the_stepped_loop_is_the_run(sc: &Scenario, what: &str) {
    let (rows, _) = run(sc).unwrap_or_else(|e| panic!("{what}: {e}"));
    let mut lp =
        hst_sim::closed_loop::ClosedLoop::new(sc).unwrap_or_else(|e| panic!("{what}: {e}"));
    for (k, r) in rows.iter().enumerate() {
        if k > 0 {
            lp.step().unwrap_or_else(|e| panic!("{what}: {e}"));
        }
        assert_eq!(
            r.values().map(f64::to_bits),
            lp.row().values().map(f64::to_bits),
            "{what} at {}",
            r.t_s
        );
    }
}
