//! The closed-loop (or open-loop) runner: the sampled-data loop of a
//! scenario, a loop over its [`ClosedLoop`].
//!
//! At each sample instant t_k = k T_s the sensors look at the simulated
//! truth, the controller (`DriveController::step`, the deployable one)
//! computes the valve commands, and the plant is integrated to t_{k+1} with
//! the commands held (zero-order hold): the actuators in closed form
//! (`ActuatorPath`), Δp, ω_M and θ_M by RK4 or DP5, restarted every sample
//! ([`crate::step`]).
//!
//! The plan is a `SpeedPlan`: the scenario's segments, or its measured
//! cycle smoothed (`reference.csv`). With `reference.retime` the controller
//! tracks the plan through the reference governor, which takes what the
//! ECU has at the sample: the time, the previous step's τ̂_U and q̂_U, and
//! the measured pump speed ([`crate::controller`]). Open loop applies the
//! scenario's input tables (inline or `controller.inputs_csv`).

use crate::closed_loop::ClosedLoop;
use crate::error::RunError;
use crate::step::RunStats;
use crate::trace::TraceRow;
use hst_scenario::Scenario;
use std::ops::ControlFlow;

/// Runs a validated scenario; calls `sink` with each sample's row.
///
/// Validation has held the samples and (for RK4, exactly) the plant
/// evaluations to the scenario's `[limits]`; DP5's adaptive steps are held
/// to `limits.max_plant_evaluations` here, as they go: beyond it the run
/// stops with [`RunError::Diverged`], naming the time and the state.
pub fn run_with<F: FnMut(&TraceRow)>(
    scenario: &Scenario,
    mut sink: F,
) -> Result<RunStats, RunError> {
    run_until(scenario, |row| {
        sink(row);
        ControlFlow::Continue(())
    })
}

/// [`run_with`], with a sink that may stop the run: after a row for which
/// it returns [`ControlFlow::Break`], the run ends with
/// [`RunError::Stopped`] (an interrupted caller, say). `samples` of the
/// counters is the rows taken.
pub fn run_until<F: FnMut(&TraceRow) -> ControlFlow<()>>(
    scenario: &Scenario,
    mut sink: F,
) -> Result<RunStats, RunError> {
    let mut lp = ClosedLoop::new(scenario)?;
    let intervals = scenario.sample_intervals();
    loop {
        let row = lp.row();
        if sink(row).is_break() {
            return Err(RunError::Stopped { t_s: row.t_s });
        }
        if lp.stats().samples == intervals {
            break;
        }
        lp.step()?;
    }
    let stats = lp.stats();
    Ok(RunStats {
        samples: stats.samples + 1,
        ..stats
    })
}

/// Runs a validated scenario and keeps every row: at most
/// `limits.max_samples` of them (224 B each), which validation holds it to.
/// The rows are reserved up front where the memory can be had, never at the
/// risk of aborting; a run that does not need them all in memory streams
/// them with [`run_with`].
pub fn run(scenario: &Scenario) -> Result<(Vec<TraceRow>, RunStats), RunError> {
    let mut rows = Vec::new();
    if let Ok(n) = usize::try_from(scenario.samples()) {
        // A failed reservation only means that the rows grow as they come.
        let _ = rows.try_reserve_exact(n);
    }
    let stats = run_with(scenario, |r| rows.push(*r))?;
    Ok((rows, stats))
}
