//! One interval of the simulated truth: the state advanced over it and
//! checked at its end. The one place this is done: the plant a caller
//! steps ([`crate::plant::PlantStepper`], and through it the closed loop,
//! the runner, the FMUs and the Python package) and the plant a log drives
//! (`hst replay`, `hst fit`) all call [`Integrator::advance`] and
//! [`settle`].
//!
//! * [`Integrator`]: RK4 with fixed substeps, from the interval's first
//!   stage (the rate the caller evaluated at the instant for the trace), or
//!   adaptive Dormand–Prince 5(4) within the plant evaluations left of
//!   `limits.max_plant_evaluations`; both restart at each interval (the
//!   inputs jump at the sample instant).
//! * [`settle`]: at an instant, the state projected under the events then
//!   (vapour floor, a locked shaft, a stalled engine), then checked: finite,
//!   and within what the model describes ([`Truth::check`]).

use crate::truth::{extra_disturbance, Truth};
use hst_core::integrate::{Dopri5, IntegrateError, OdeSystem, Rk4};
use hst_scenario::{Disturbance, IntegratorMethod};

/// Counters of a run or of a stepped plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// A run: its controller samples (rows). A stepped plant: the
    /// intervals stepped.
    pub samples: u64,
    /// Evaluations of the plant's right-hand side by the integrator.
    pub rate_evaluations: u64,
    /// DP5 only: rejected steps.
    pub rejected_steps: u64,
}

/// How the truth is integrated over an interval (`[integrator]`), within
/// the plant evaluations a run may take (`limits.max_plant_evaluations`).
/// Plain data: a clone is a snapshot (DP5 carries its last step size on).
#[derive(Clone, Debug)]
pub struct Integrator<const N: usize> {
    method: IntegratorMethod,
    rk4: Rk4,
    dp5: Dopri5<N>,
    /// DP5's own limit of steps per interval.
    dp5_max_steps: u32,
    max_evaluations: u64,
}

impl<const N: usize> Integrator<N> {
    /// The integrator of `settings`, DP5 with the absolute tolerances
    /// `abs_tol` per state, held to `max_evaluations` plant evaluations.
    pub fn new(
        settings: &hst_scenario::Integrator,
        max_evaluations: u64,
        abs_tol: [f64; N],
    ) -> Self {
        Self::with_method(
            settings.method,
            settings.substeps,
            settings.rel_tol,
            max_evaluations,
            abs_tol,
        )
    }

    /// RK4 with `substeps` equal steps per interval (DP5's settings unused).
    pub fn rk4(substeps: u32, max_evaluations: u64) -> Self {
        Self::with_method(
            IntegratorMethod::Rk4,
            substeps,
            1e-6,
            max_evaluations,
            [1.0; N],
        )
    }

    fn with_method(
        method: IntegratorMethod,
        substeps: u32,
        rel_tol: f64,
        max_evaluations: u64,
        abs_tol: [f64; N],
    ) -> Self {
        let dp5 = Dopri5::new(rel_tol, abs_tol);
        Self {
            method,
            rk4: Rk4 { substeps },
            dp5_max_steps: dp5.max_steps,
            dp5,
            max_evaluations,
        }
    }

    /// RK4's substeps per interval.
    pub fn substeps(&self) -> u32 {
        self.rk4.substeps
    }

    /// Sets RK4's substeps for the intervals that follow (a log's rows are
    /// as far apart as the log has them).
    pub fn set_substeps(&mut self, substeps: u32) {
        self.rk4.substeps = substeps;
    }

    /// `x` advanced from `t` over `dt` through `sys` (the truth under the
    /// interval's inputs), `rate0` its rate at (`t`, `x`), counted in
    /// `stats` (`rate_evaluations`, `rejected_steps`; `samples` is the
    /// caller's). DP5 gives up where it would take more evaluations than
    /// are left of the limit, or more steps than its own; the reason is
    /// the error, for the caller to word with the time and the state.
    pub fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        x: &[f64; N],
        rate0: &[f64; N],
        dt: f64,
        stats: &mut RunStats,
    ) -> Result<[f64; N], String> {
        match self.method {
            IntegratorMethod::Rk4 => {
                stats.rate_evaluations += 4 * u64::from(self.rk4.substeps);
                Ok(self.rk4.advance_from(sys, t, x, rate0, dt))
            }
            IntegratorMethod::Dopri5 => {
                // The steps left within the limit: an interval takes one
                // evaluation for its first stage and 6 per step.
                let left = self.max_evaluations.saturating_sub(stats.rate_evaluations);
                let budget = u32::try_from(left.saturating_sub(1) / 6).unwrap_or(u32::MAX);
                self.dp5.max_steps = self.dp5_max_steps.min(budget);
                match self.dp5.advance(sys, t, x, dt) {
                    Ok((xn, s)) => {
                        stats.rate_evaluations += u64::from(s.evaluations);
                        stats.rejected_steps += u64::from(s.rejected);
                        Ok(xn)
                    }
                    Err(IntegrateError::TooManySteps { .. }) if budget < self.dp5_max_steps => {
                        Err(format!(
                            "DP5's adaptive steps need more plant evaluations than \
                             limits.max_plant_evaluations = {} (raise it for a run \
                             that takes that many)",
                            self.max_evaluations
                        ))
                    }
                    Err(e) => Err(format!("DP5 {e}")),
                }
            }
        }
    }
}

/// At the instant `t_s`: `x` projected under the events then (the vapour
/// floor, a locked shaft, a stalled engine: [`Truth::project`]), then
/// checked: every component finite, and within what the model describes
/// ([`Truth::check`]). The reason where it is not.
pub fn settle<const N: usize, T: Truth<N>>(
    truth: &T,
    events: &[Disturbance],
    t_s: f64,
    x: &mut [f64; N],
) -> Result<(), String> {
    let extra = extra_disturbance(events, t_s, truth.travel(x));
    truth.project(x, &extra);
    if x.iter().any(|v| !v.is_finite()) {
        return Err("the state is not finite".into());
    }
    match truth.check(x) {
        Some(reason) => Err(reason),
        None => Ok(()),
    }
}
