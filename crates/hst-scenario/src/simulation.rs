//! How a run is simulated and evaluated: `[integrator]`, `[initial]` and
//! `[metrics]`, with their own rules (those relating them to `[plant]` and
//! `duration_s` are [`crate::Scenario::validate`]'s).

use crate::error::Check;
use crate::ScenarioError;
use serde::{Deserialize, Serialize};

/// `rk4` or `dopri5`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorMethod {
    /// Classic Runge–Kutta, fixed substeps per sample.
    Rk4,
    /// Dormand–Prince 5(4), adaptive.
    Dopri5,
}

/// Integration of the plant between samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Integrator {
    /// `rk4` or `dopri5`.
    pub method: IntegratorMethod,
    /// RK4: steps per controller sample.
    pub substeps: u32,
    /// DP5: relative tolerance.
    pub rel_tol: f64,
    /// DP5: absolute tolerance of Δp, bar.
    pub abs_tol_dp_bar: f64,
    /// DP5: absolute tolerance of ω_M, rad/s.
    pub abs_tol_omega_rad_s: f64,
}

impl Default for Integrator {
    fn default() -> Self {
        Self {
            method: IntegratorMethod::Rk4,
            substeps: 1,
            rel_tol: 1e-8,
            abs_tol_dp_bar: 1e-6,
            abs_tol_omega_rad_s: 1e-8,
        }
    }
}

/// Most RK4 substeps per sample: 0.1 µs steps at the default 1 ms sample
/// time, already far below what the convergence study needs (1 substep).
pub const MAX_SUBSTEPS: u32 = 10_000;

impl Integrator {
    /// 1 to [`MAX_SUBSTEPS`] RK4 substeps, and DP5 tolerances > 0.
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        if self.substeps == 0 {
            return Err(at.invalid("integrator.substeps", &0, "must be at least 1"));
        }
        if self.substeps > MAX_SUBSTEPS {
            return Err(at.invalid(
                "integrator.substeps",
                &self.substeps,
                &format!("must be at most {MAX_SUBSTEPS} per sample"),
            ));
        }
        at.positive("integrator.rel_tol", self.rel_tol)?;
        at.positive("integrator.abs_tol_dp_bar", self.abs_tol_dp_bar)?;
        at.positive("integrator.abs_tol_omega_rad_s", self.abs_tol_omega_rad_s)
    }

    /// Plant evaluations over one sample interval: RK4's 4 per substep; for
    /// DP5 the fewest it can take (the first stage and one step of 6), its
    /// adaptive steps add more.
    pub fn evaluations_per_interval(&self) -> u64 {
        match self.method {
            IntegratorMethod::Rk4 => 4 * u64::from(self.substeps),
            IntegratorMethod::Dopri5 => 7,
        }
    }
}

/// Initial state of the simulated plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// α̃_P at t = 0.
    pub alpha_p: f64,
    /// α̃_M at t = 0.
    pub alpha_m: f64,
    /// ω_M at t = 0, rad/s: the plant's, independent of the reference (a
    /// measured cycle that does not start at rest starts ω_Md at its
    /// smoothed value at 0, which this may or may not match).
    pub omega_rad_s: f64,
    /// Start Δp at the pressure reference's first value (the paper) instead of `dp_bar`.
    pub dp_from_reference: bool,
    /// Δp at t = 0 when `dp_from_reference` is false, bar.
    pub dp_bar: f64,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            alpha_p: 0.0,
            alpha_m: 0.8,
            omega_rad_s: 0.0,
            dp_from_reference: true,
            dp_bar: 0.0,
        }
    }
}

impl Initial {
    /// α̃_P within its stops and a finite speed.
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        if !(self.alpha_p.is_finite() && (-1.0..=1.0).contains(&self.alpha_p)) {
            return Err(at.invalid("initial.alpha_p", &self.alpha_p, "must lie within [-1, 1]"));
        }
        at.finite("initial.omega_rad_s", self.omega_rad_s)
    }
}

/// How a run is evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSettings {
    /// Errors are evaluated over t ≥ this, s (the start-up before is left out).
    pub from_s: f64,
}

impl Default for MetricsSettings {
    fn default() -> Self {
        Self { from_s: 0.5 }
    }
}
