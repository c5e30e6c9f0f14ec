//! Comparing controllers (`hst compare`): every controller kind, each with
//! its shipped tuned gains, on every scenario, with the same seed.
//!
//! [`Comparison::new`] resolves every (scenario, controller) pair first, so
//! that bad input fails before any run; [`Comparison::run`] then runs them
//! in parallel (rayon) and returns them in the fixed order scenario-major,
//! controller-minor, whatever the thread count. A run that fails is a
//! [`ComparedRun`] with its error and its trace up to the failure, not an
//! error of the comparison. What is kept of each run's rows is the caller's
//! [`TraceSink`] (the figures' series, say): never the rows themselves.

use crate::metrics::{Metrics, MetricsAccumulator};
use crate::runner::run_with;
use crate::scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN};
use crate::trace::TraceSink;
use rayon::prelude::*;

/// Why a comparison cannot start. Every variant is bad input.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A scenario, or a scenario with a controller's gains and the overrides, is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// `open-loop` has no controller to compare.
    #[error("open-loop is not a controller to compare")]
    OpenLoop,
    /// Nothing to compare.
    #[error("no {0} to compare")]
    Empty(&'static str),
}

impl CompareError {
    /// Whether the error is the user's input (all of them are).
    pub fn is_input(&self) -> bool {
        true
    }
}

/// One finished run of a comparison.
#[derive(Clone, Debug)]
pub struct ComparedRun<T> {
    /// Scenario name (built-in name or file stem).
    pub scenario: String,
    /// The controller.
    pub kind: ControllerKind,
    /// What the sink kept of its rows (up to the failure, if it failed).
    pub trace: T,
    /// Its metrics over those rows.
    pub metrics: Metrics,
    /// The resolved scenario with the controller's gains, every key, as TOML.
    pub scenario_toml: String,
    /// `None` for a completed run, else its error.
    pub failure: Option<String>,
}

/// The built-in scenarios that are closed-loop studies (not the open-loop
/// `relief`): what `hst compare` runs by default.
pub fn default_scenarios() -> Vec<&'static str> {
    BUILTIN
        .iter()
        .filter(|(n, t)| {
            Scenario::from_toml(t, n, &[])
                .is_ok_and(|s| s.controller.kind != ControllerKind::OpenLoop)
        })
        .map(|(n, _)| *n)
        .collect()
}

/// A resolved comparison: every (scenario, controller) as a valid scenario.
#[derive(Clone, Debug)]
pub struct Comparison {
    kinds: Vec<ControllerKind>,
    jobs: Vec<(String, ControllerKind, Scenario)>,
}

impl Comparison {
    /// Puts each kind's shipped tuned gains on each scenario, then the
    /// overrides (`key=value`, as in a scenario's `--set`), and validates
    /// every pair. `scenarios` are (name, source) pairs.
    pub fn new(
        scenarios: &[(String, ScenarioSource)],
        kinds: &[ControllerKind],
        overrides: &[String],
    ) -> Result<Self, CompareError> {
        if scenarios.is_empty() {
            return Err(CompareError::Empty("scenario"));
        }
        if kinds.is_empty() {
            return Err(CompareError::Empty("controller"));
        }
        if kinds.contains(&ControllerKind::OpenLoop) {
            return Err(CompareError::OpenLoop);
        }
        let mut jobs = Vec::with_capacity(scenarios.len() * kinds.len());
        for (name, src) in scenarios {
            for &kind in kinds {
                let sc = src.with_tuned_gains(kind)?.build(overrides)?;
                jobs.push((name.clone(), kind, sc));
            }
        }
        Ok(Self {
            kinds: kinds.to_vec(),
            jobs,
        })
    }

    /// The controllers compared, in order.
    pub fn kinds(&self) -> &[ControllerKind] {
        &self.kinds
    }

    /// Runs every pair in parallel, each into the sink `sink_for` makes for
    /// its scenario; the results in the fixed order.
    pub fn run<T: TraceSink + Send>(
        &self,
        sink_for: impl Fn(&Scenario) -> T + Sync,
    ) -> Vec<ComparedRun<T>> {
        self.jobs
            .par_iter()
            .map(|(scenario, kind, sc)| {
                let mut trace = sink_for(sc);
                let mut acc = MetricsAccumulator::for_scenario(sc);
                let outcome = run_with(sc, |r| {
                    trace.push(r);
                    acc.push(r);
                });
                ComparedRun {
                    scenario: scenario.clone(),
                    kind: *kind,
                    trace,
                    metrics: acc.finish(),
                    scenario_toml: sc.to_toml(),
                    failure: outcome.err().map(|e| e.to_string()),
                }
            })
            .collect()
    }
}
