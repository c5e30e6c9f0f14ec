//! The `[reference]` section: the desired motor speed ω_Md as rest-to-rest
//! segments, and whether the reference governor re-times them
//! (`retime`, `[reference.governor]`). The segments' order and overlap are
//! the core's rules ([`SpeedTrajectory::new`]), and so are the governor's
//! ranges ([`GovernorConfig::validate`]), translated here to their keys.

use super::error::Check;
use super::ScenarioError;
use hst_core::governor::GovernorConfig;
use hst_core::trajectory::{SpeedTrajectory, TrajectoryError};
use serde::{Deserialize, Serialize};

/// The desired motor speed ω_Md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Reference {
    /// ω_Md before the first segment, rad/s.
    pub initial_omega_rad_s: f64,
    /// Whether the plan is re-timed where it would need more pressure or
    /// flow than there is (`hst_core::governor`); on by default: a
    /// feasible plan is then followed exactly as planned.
    pub retime: bool,
    /// Rest-to-rest moves, in time order: the plan.
    pub segments: Vec<SegmentConfig>,
    /// The governor's settings (used with `retime`, checked always).
    pub governor: GovernorSettings,
}

/// `[reference.governor]`: [`GovernorConfig`] under the same names.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GovernorSettings {
    /// The fraction of `controller.pressure_reference.dp_max_bar` kept free.
    pub pressure_margin: f64,
    /// The fraction of the pump's flow kept free.
    pub flow_margin: f64,
    /// The slowest the plan may run, as a fraction of its planned pace.
    pub lambda_min: f64,
    /// The fastest the pace's command falls, 1/s.
    pub rate_down_per_s: f64,
    /// The fastest it rises, 1/s.
    pub rate_up_per_s: f64,
    /// The time constant of each of the two lags that smooth it, s.
    pub smoothing_s: f64,
}

impl Default for GovernorSettings {
    fn default() -> Self {
        let c = GovernorConfig::DEFAULT;
        Self {
            pressure_margin: c.pressure_margin,
            flow_margin: c.flow_margin,
            lambda_min: c.lambda_min,
            rate_down_per_s: c.rate_down_per_s,
            rate_up_per_s: c.rate_up_per_s,
            smoothing_s: c.smoothing_s,
        }
    }
}

impl GovernorSettings {
    /// The core's settings.
    pub fn to_core(self) -> GovernorConfig {
        GovernorConfig {
            pressure_margin: self.pressure_margin,
            flow_margin: self.flow_margin,
            lambda_min: self.lambda_min,
            rate_down_per_s: self.rate_down_per_s,
            rate_up_per_s: self.rate_up_per_s,
            smoothing_s: self.smoothing_s,
        }
    }
}

/// One rest-to-rest move `{ from_s, to_s, omega_rad_s }`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// Start, s.
    pub from_s: f64,
    /// End, s.
    pub to_s: f64,
    /// Level reached at the end, rad/s.
    pub omega_rad_s: f64,
}

impl Default for Reference {
    fn default() -> Self {
        Self {
            initial_omega_rad_s: 0.0,
            retime: true,
            governor: GovernorSettings::default(),
            segments: vec![
                SegmentConfig {
                    from_s: 0.5,
                    to_s: 5.5,
                    omega_rad_s: 120.0,
                },
                SegmentConfig {
                    from_s: 6.5,
                    to_s: 9.5,
                    omega_rad_s: 40.0,
                },
            ],
        }
    }
}

impl Reference {
    /// The end of the last segment, s (0 without segments): where the
    /// re-timed plan's delay is measured (`arrival_delay_s`).
    pub fn end_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.to_s)
    }

    /// A finite initial speed, segments that make a trajectory, and the
    /// governor's settings within their ranges.
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        self.governor.to_core().validate().map_err(|e| {
            let (min, max) = e.field.range();
            at.invalid(
                &format!("reference.governor.{}", e.field.name()),
                &e.value,
                &format!("must lie within [{min}, {max}]{}", e.field.unit()),
            )
        })?;
        at.finite("reference.initial_omega_rad_s", self.initial_omega_rad_s)?;
        let segs = self.core_segments();
        SpeedTrajectory::new(self.initial_omega_rad_s, &segs).map_err(|e| match e {
            TrajectoryError::EndsBeforeStart { index } => at.invalid(
                &format!("reference.segments[{index}].to_s"),
                &segs[index].to_s,
                &format!("must be finite and after from_s = {}", segs[index].from_s),
            ),
            TrajectoryError::Overlaps { index } => at.invalid(
                &format!("reference.segments[{index}].from_s"),
                &segs[index].from_s,
                &format!(
                    "starts before the previous segment ends at {}",
                    segs[index - 1].to_s
                ),
            ),
            TrajectoryError::NonFiniteSpeed { index } => at.invalid(
                &format!("reference.segments[{index}].omega_rad_s"),
                &segs[index].omega_rad_s,
                "must be finite",
            ),
        })?;
        Ok(())
    }
}
