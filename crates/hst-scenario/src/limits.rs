//! `[limits]`: how much work one run may be. A scenario beyond them is
//! refused when it is validated, before anything runs, so that a slip in
//! `duration_s`, `controller.sample_time_s` or `integrator.substeps` is an
//! error naming the key instead of a run that fills the disk or never ends;
//! a study that means to go further raises the limit in the scenario.

use crate::error::Check;
use crate::{IntegratorMethod, Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// The largest run a scenario may ask for.
///
/// The defaults are generous for real studies. 10⁷ samples are 2.8 h
/// simulated at 1 kHz: a `trace.csv` of about 3.5 GB and about a minute of
/// `hst run` (measured: 10⁶ samples of `paper`, 355 MB in 4.3 s). 4·10⁸
/// plant evaluations are 10 RK4 substeps on each of those samples, about
/// 20 s of simulation on top.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Most controller samples of one run (rows of its trace): one per
    /// `controller.sample_time_s` over `duration_s`, and the one at t = 0.
    pub max_samples: u64,
    /// Most evaluations of the plant's right-hand side in one run: RK4 takes
    /// 4 per substep and sample interval, checked up front; DP5 at least 7 per
    /// interval, checked up front, and its adaptive steps are held to it
    /// while it runs.
    pub max_plant_evaluations: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_samples: 10_000_000,
            max_plant_evaluations: 400_000_000,
        }
    }
}

impl Scenario {
    /// Sample intervals of a run: `duration_s / controller.sample_time_s`,
    /// rounded to a whole number (saturating).
    pub fn sample_intervals(&self) -> u64 {
        (self.duration_s / self.controller.sample_time_s).round() as u64
    }

    /// Controller samples of a run, the rows of its trace: one at t = 0 and
    /// one at the end of each sample interval.
    pub fn samples(&self) -> u64 {
        self.sample_intervals().saturating_add(1)
    }

    /// `samples` within `limits.max_samples`, and the plant evaluations
    /// (exact for RK4, the fewest possible for DP5) within
    /// `limits.max_plant_evaluations`.
    pub(super) fn validate_limits(&self, at: &Check) -> Result<(), ScenarioError> {
        let limits = &self.limits;
        let samples = self.samples();
        if samples > limits.max_samples {
            return Err(at.invalid(
                "duration_s",
                &self.duration_s,
                &format!(
                    "with controller.sample_time_s = {} s the run has {samples} samples, more \
                     than limits.max_samples = {} (raise limits.max_samples for a run that long)",
                    self.controller.sample_time_s, limits.max_samples
                ),
            ));
        }
        let intervals = self.sample_intervals();
        let per_interval = self.integrator.evaluations_per_interval();
        let evaluations = intervals.saturating_mul(per_interval);
        if evaluations > limits.max_plant_evaluations {
            let (key, value, how): (_, &dyn std::fmt::Display, _) = match self.integrator.method {
                IntegratorMethod::Rk4 => (
                    "integrator.substeps",
                    &self.integrator.substeps,
                    format!("RK4 takes {per_interval} plant evaluations per sample interval"),
                ),
                IntegratorMethod::Dopri5 => (
                    "integrator.method",
                    &"dopri5",
                    format!(
                        "DP5 takes at least {per_interval} plant evaluations per sample interval"
                    ),
                ),
            };
            return Err(at.invalid(
                key,
                value,
                &format!(
                    "{how}, {evaluations} over {intervals} intervals: more than \
                     limits.max_plant_evaluations = {} (raise limits.max_plant_evaluations for \
                     a run that long)",
                    limits.max_plant_evaluations
                ),
            ));
        }
        Ok(())
    }
}
