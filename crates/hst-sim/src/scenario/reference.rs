//! The `[reference]` section: the desired motor speed ω_Md as rest-to-rest
//! segments. Their order and overlap are the core's rules
//! ([`SpeedTrajectory::new`]), translated here to the segment's key.

use super::error::Check;
use super::ScenarioError;
use hst_core::trajectory::{SpeedTrajectory, TrajectoryError};
use serde::{Deserialize, Serialize};

/// The desired motor speed ω_Md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Reference {
    /// ω_Md before the first segment, rad/s.
    pub initial_omega_rad_s: f64,
    /// Rest-to-rest moves, in time order.
    pub segments: Vec<SegmentConfig>,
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
    /// A finite initial speed, and segments that make a trajectory.
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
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
