//! Why a run, a stepped plant or a log's simulation stopped.

use crate::truth::Outputs;
use hst_core::controller::ConfigError;
use hst_core::governor::GovernorError;
use hst_scenario::NotLoaded;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The controller configuration was rejected by the core.
    #[error("controller configuration: {0}")]
    Config(ConfigError),
    /// The reference governor's settings were rejected by the core.
    #[error("reference governor: {0}")]
    Governor(GovernorError),
    /// A file the scenario names was not read as it now stands.
    #[error(transparent)]
    NotLoaded(NotLoaded),
    /// The caller's sink asked the run to stop (`runner::run_until`).
    #[error("the run was stopped by its caller at t = {t_s:.4} s")]
    Stopped {
        /// The time of the last row taken, s.
        t_s: f64,
    },
    /// The simulation left the physically meaningful region
    /// ([`RunError::diverged`]).
    #[error("simulation diverged at t = {t_s:.4} s: {reason} (Δp = {dp_bar:.3} bar, ω_M = {omega_rad_s:.4} rad/s, α̃_P = {alpha_p:.4}, α̃_M = {alpha_m:.4})")]
    Diverged {
        /// Time, s.
        t_s: f64,
        /// What was wrong.
        reason: String,
        /// Δp, bar.
        dp_bar: f64,
        /// ω_M, rad/s.
        omega_rad_s: f64,
        /// α̃_P.
        alpha_p: f64,
        /// α̃_M.
        alpha_m: f64,
    },
}

impl RunError {
    /// The plant left the physically meaningful region at `t_s` (or cannot
    /// go on), with the outputs `y` and the angles (α̃_P, α̃_M) then: the
    /// time and the state with the reason.
    pub fn diverged(t_s: f64, y: &Outputs, (alpha_p, alpha_m): (f64, f64), reason: String) -> Self {
        RunError::Diverged {
            t_s,
            reason,
            dp_bar: y.dp_pa() * 1e-5,
            omega_rad_s: y.omega_m_rad_s,
            alpha_p,
            alpha_m,
        }
    }
}
