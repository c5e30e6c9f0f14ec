//! The `[reference]` section: the desired motor speed ω_Md as rest-to-rest
//! segments or as a measured cycle (`csv`, smoothed: [`crate::cycle`]), and
//! whether the reference governor re-times the plan (`retime`,
//! `[reference.governor]`). The segments' order and overlap are the core's
//! rules ([`SpeedTrajectory::new`]), and so are the governor's ranges
//! ([`GovernorConfig::validate`]), translated here to their keys; the
//! cycle's file is read when the scenario is built (`files.rs`).

use crate::cycle::SmoothedCycle;
use crate::error::Check;
use crate::tables::Loaded;
use crate::ScenarioError;
use hst_core::governor::GovernorConfig;
use hst_core::trajectory::{SpeedTrajectory, TrajectoryError};
use serde::{Deserialize, Serialize};

/// The smoothing h of a measured cycle when `reference.csv_smoothing_s` is
/// not given, s: −3 dB at 1.7 Hz ([`crate::cycle`]).
pub const DEFAULT_CSV_SMOOTHING_S: f64 = 0.1;

/// The desired motor speed ω_Md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Reference {
    /// ω_Md before the first segment, rad/s (0 with `csv`: the cycle
    /// gives ω_Md from its first row).
    pub initial_omega_rad_s: f64,
    /// Whether the plan is re-timed where it would need more pressure or
    /// flow than there is (`hst_core::governor`); on by default: a
    /// feasible plan is then followed exactly as planned.
    pub retime: bool,
    /// A measured cycle as the plan instead of `segments`: a CSV file with
    /// the columns `t_s` and `omega_ref_rad_s` (others ignored), relative to
    /// the folder of the scenario file that names it (to the current folder
    /// in an override), stored absolute once the scenario is built. Before
    /// its first row and after its last the cycle holds their values (a
    /// file need not cover [0, `duration_s`]); ω_Md(0) is the smoothed
    /// cycle at 0, and the plant starts at `initial.omega_rad_s` (0 unless
    /// set: match it to a cycle that does not start at rest).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// The smoothing h of the cycle, s ([`crate::cycle`]; with `csv` only;
    /// [`DEFAULT_CSV_SMOOTHING_S`] if not given, and written so once built).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv_smoothing_s: Option<f64>,
    /// Rest-to-rest moves, in time order: the plan.
    pub segments: Vec<SegmentConfig>,
    /// The governor's settings (used with `retime`, checked always).
    pub governor: GovernorSettings,
    /// The cycle of `csv` as read when the scenario was built.
    #[serde(skip)]
    pub(super) cycle: Option<Loaded<SmoothedCycle>>,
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
            csv: None,
            csv_smoothing_s: None,
            governor: GovernorSettings::default(),
            cycle: None,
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
    /// The end of the last segment, or of a cycle its last row's time, s (0
    /// without segments, or with a cycle not read): where the re-timed
    /// plan's delay is measured (`arrival_delay_s`).
    pub fn end_s(&self) -> f64 {
        match self.cycle() {
            Ok(Some(c)) => c.end_s(),
            _ => self.segments.last().map_or(0.0, |s| s.to_s),
        }
    }

    /// The smoothing of the cycle, s: `csv_smoothing_s` or its default.
    pub fn smoothing_s(&self) -> f64 {
        self.csv_smoothing_s.unwrap_or(DEFAULT_CSV_SMOOTHING_S)
    }

    /// A finite initial speed, segments that make a trajectory, the
    /// governor's settings within their ranges, and one plan: a cycle
    /// (`csv`, its smoothing > 0, no segments, no initial speed of its own)
    /// or segments.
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
        self.validate_cycle(at)?;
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

    /// The rules of `csv` and `csv_smoothing_s` (the file itself is read
    /// when the scenario is built).
    fn validate_cycle(&self, at: &Check) -> Result<(), ScenarioError> {
        let Some(csv) = &self.csv else {
            return match self.csv_smoothing_s {
                Some(h) => Err(at.invalid(
                    "reference.csv_smoothing_s",
                    &h,
                    "belongs to reference.csv, which is not given",
                )),
                None => Ok(()),
            };
        };
        if csv.is_empty() {
            return Err(at.invalid("reference.csv", &"\"\"", "must name a CSV file"));
        }
        if !self.segments.is_empty() {
            return Err(at.invalid(
                "reference.segments",
                &format!("[{} segments]", self.segments.len()),
                "reference.csv and reference.segments are two plans: give one \
                 (reference.segments = [] to run the cycle)",
            ));
        }
        if self.initial_omega_rad_s != 0.0 {
            return Err(at.invalid(
                "reference.initial_omega_rad_s",
                &self.initial_omega_rad_s,
                "with reference.csv the cycle gives ω_Md from its first row: leave it 0",
            ));
        }
        at.positive("reference.csv_smoothing_s", self.smoothing_s())
    }
}
