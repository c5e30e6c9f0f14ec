//! Records of finished runs, as the comparison and the HTML report take them.

use crate::plot::TraceSeries;
use hst_sim::metrics::{MetricInfo, Metrics, METRIC_TABLE};

/// One finished run: which scenario, which controller, what the figures keep
/// of its trace, its metrics, and the resolved scenario (with the gains
/// used) as TOML.
#[derive(Clone, Copy, Debug)]
pub struct RunRecord<'a> {
    /// Scenario name (built-in name or file stem).
    pub scenario: &'a str,
    /// Controller kind (`smc-observer`, `smc`, `inverse-dynamics`, `super-twisting`, `pi-scheduled`, `open-loop`).
    pub controller: &'a str,
    /// Its rows as the figures draw them (and how many there were).
    pub trace: &'a TraceSeries,
    /// The run's metrics.
    pub metrics: &'a Metrics,
    /// The resolved scenario, every key, as TOML (what `hst show` prints).
    pub scenario_toml: &'a str,
    /// `None` for a run that completed; the error of one that failed (its
    /// rows and metrics then cover the time up to the failure).
    pub failure: Option<&'a str>,
}

/// The metrics that a comparison shows, in the order of [`METRIC_TABLE`]:
/// the columns of `comparison.csv`, `comparison.json` and the comparison
/// report.
pub(crate) fn compared_metrics() -> impl Iterator<Item = &'static MetricInfo> {
    METRIC_TABLE.iter().filter(|m| m.compared)
}

/// How many metrics a comparison shows.
pub(crate) const N_COMPARED: usize = {
    let (mut i, mut n) = (0, 0);
    while i < METRIC_TABLE.len() {
        if METRIC_TABLE[i].compared {
            n += 1;
        }
        i += 1;
    }
    n
};
