//! Records of finished runs, as the comparison and the HTML report take them.

use hst_sim::metrics::Metrics;
use hst_sim::trace::TraceRow;

/// One finished run: which scenario, which controller, its trace and metrics,
/// and the resolved scenario (with the gains used) as TOML.
#[derive(Clone, Copy, Debug)]
pub struct RunRecord<'a> {
    /// Scenario name (built-in name or file stem).
    pub scenario: &'a str,
    /// Controller kind (`smc-observer`, `smc`, `inverse-dynamics`, `super-twisting`, `pi-scheduled`, `open-loop`).
    pub controller: &'a str,
    /// One row per controller sample.
    pub rows: &'a [TraceRow],
    /// The run's metrics.
    pub metrics: &'a Metrics,
    /// The resolved scenario, every key, as TOML (what `hst show` prints).
    pub scenario_toml: &'a str,
    /// `None` for a run that completed; the error of one that failed (its
    /// rows and metrics then cover the time up to the failure).
    pub failure: Option<&'a str>,
}
