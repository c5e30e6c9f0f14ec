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

use hst_scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN};
use hst_sim::metrics::{Metrics, MetricsAccumulator};
use hst_sim::runner::run_until;
use hst_sim::trace::TraceSink;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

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
            .map(|job| run_job(job, &sink_for, None))
            .collect()
    }

    /// [`Self::run`] that gives up once `cancel` is set (by another thread:
    /// a Ctrl-C handler, say): no run starts after it, the runs under way
    /// stop at their next sample, and the result is `None`.
    pub fn run_cancellable<T: TraceSink + Send>(
        &self,
        sink_for: impl Fn(&Scenario) -> T + Sync,
        cancel: &AtomicBool,
    ) -> Option<Vec<ComparedRun<T>>> {
        let runs: Vec<Option<ComparedRun<T>>> = self
            .jobs
            .par_iter()
            .map(|job| (!is_set(cancel)).then(|| run_job(job, &sink_for, Some(cancel))))
            .collect();
        if is_set(cancel) {
            return None;
        }
        runs.into_iter().collect()
    }
}

fn is_set(cancel: &AtomicBool) -> bool {
    cancel.load(Ordering::Relaxed)
}

/// One (scenario, controller) of a comparison into its sink; with `cancel`
/// set it stops at the next sample (its failure: stopped).
fn run_job<T: TraceSink>(
    (scenario, kind, sc): &(String, ControllerKind, Scenario),
    sink_for: &impl Fn(&Scenario) -> T,
    cancel: Option<&AtomicBool>,
) -> ComparedRun<T> {
    let mut trace = sink_for(sc);
    let mut acc = MetricsAccumulator::for_scenario(sc);
    let outcome = run_until(sc, |r| {
        trace.push(r);
        acc.push(r);
        if cancel.is_some_and(is_set) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    ComparedRun {
        scenario: scenario.clone(),
        kind: *kind,
        trace,
        metrics: acc.finish(),
        scenario_toml: sc.to_toml(),
        failure: outcome.err().map(|e| e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hst_sim::trace::TraceRow;

    /// Counts rows; sets `stop` at row `stop_at`.
    struct Count<'a> {
        rows: usize,
        stop_at: usize,
        stop: &'a AtomicBool,
    }

    impl TraceSink for Count<'_> {
        fn push(&mut self, _: &TraceRow) {
            self.rows += 1;
            if self.rows == self.stop_at {
                self.stop.store(true, Ordering::Relaxed);
            }
        }
    }

    #[test]
    fn a_cancelled_comparison_stops_its_runs_and_gives_none() {
        let (name, src) = ScenarioSource::from_arg("paper").unwrap();
        let kinds = &ControllerKind::CLOSED_LOOP[..1];
        let c = Comparison::new(&[(name, src)], kinds, &["duration_s=1.0".into()]).unwrap();
        let flag = AtomicBool::new(false);
        let sink = |stop_at: usize| {
            let flag = &flag;
            move |_: &Scenario| Count {
                rows: 0,
                stop_at,
                stop: flag,
            }
        };
        let plain = c.run(sink(usize::MAX));
        let same = c.run_cancellable(sink(usize::MAX), &flag).unwrap();
        assert_eq!(plain.len(), 1);
        assert_eq!(same[0].trace.rows, plain[0].trace.rows);
        assert_eq!(same[0].failure, None);
        assert!(plain[0].trace.rows > 100);
        // set by the sink at row 50: the run stops at its next sample
        assert!(c.run_cancellable(sink(50), &flag).is_none());
        // set before: no run starts
        assert!(c.run_cancellable(sink(usize::MAX), &flag).is_none());
    }
}
