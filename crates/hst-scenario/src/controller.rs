//! The `[controller]` section: the kind, the sample time, the open-loop
//! tables (inline, or a CSV file: `inputs_csv`, read in `files.rs`), and
//! the settings of every law and of the shared front end (observer, speed
//! estimator, pressure reference, supervision), in
//! data-sheet units. The rules of the gains and settings are the core's
//! ([`hst_core::controller::ControllerConfig::validate`], translated to these
//! keys in `validate.rs`); [`Controller::validate`] holds the rules only the
//! scenario knows.

use crate::error::Check;
use crate::tables::{InputTables, Loaded};
use crate::ScenarioError;
use hst_core::controller::ControllerConfig;
use hst_core::kalman::KalmanConfig;
use hst_core::pi::PiConfig;
use hst_core::smc::SuperTwisting;
use hst_core::supervisor::SupervisionConfig;
use serde::{Deserialize, Serialize};

/// The defaults the core holds once, in SI (`hst_core`'s `PAPER`,
/// `REFERENCE` and `DEFAULT` constants), read here in the keys' units.
const PAPER: ControllerConfig = ControllerConfig::PAPER;
const SV: SupervisionConfig = SupervisionConfig::REFERENCE;
const KALMAN: KalmanConfig = KalmanConfig::DEFAULT;
const ST: SuperTwisting = SuperTwisting::DEFAULT;
const PI: PiConfig = PiConfig::DEFAULT;
/// Pa per bar.
const BAR: f64 = 1e5;
/// Which controller drives the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The paper's observer-based sliding-mode controller.
    SmcObserver,
    /// The same sliding-mode law without disturbance compensation.
    Smc,
    /// Feed-forward and error dynamics with the observer, no switching term (k = 0).
    InverseDynamics,
    /// Super-twisting (second-order sliding mode) on the same sliding variables, with the observer.
    SuperTwisting,
    /// The industrial baseline: gain-scheduled PI speed control, primary then secondary.
    PiScheduled,
    /// Piecewise-linear input tables u_p(t), u_m(t), sampled and held.
    OpenLoop,
}

impl ControllerKind {
    /// Every closed-loop kind, in the order of the comparison.
    pub const CLOSED_LOOP: [ControllerKind; 5] = [
        ControllerKind::SmcObserver,
        ControllerKind::Smc,
        ControllerKind::InverseDynamics,
        ControllerKind::SuperTwisting,
        ControllerKind::PiScheduled,
    ];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::SmcObserver => "smc-observer",
            ControllerKind::Smc => "smc",
            ControllerKind::InverseDynamics => "inverse-dynamics",
            ControllerKind::SuperTwisting => "super-twisting",
            ControllerKind::PiScheduled => "pi-scheduled",
            ControllerKind::OpenLoop => "open-loop",
        }
    }

    /// The kind of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::CLOSED_LOOP
            .into_iter()
            .chain([ControllerKind::OpenLoop])
            .find(|k| k.name() == name)
    }

    /// The kind of a name, or an error listing the names.
    pub fn parse(name: &str) -> Result<Self, ScenarioError> {
        Self::from_name(name).ok_or_else(|| ScenarioError::UnknownController {
            name: name.to_string(),
        })
    }
}

/// The controller section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Controller {
    /// `smc-observer` or `open-loop`.
    pub kind: ControllerKind,
    /// Sample time of the controller (and of the held inputs), s.
    pub sample_time_s: f64,
    /// The front end: `kalman` (the default: the Kalman filter,
    /// `[controller.kalman]`) or `paper` (the encoder's tracking loop and the
    /// observer of eq. 37–42; what a file of an earlier release, without
    /// `format`, means: `format.rs`).
    pub estimator: EstimatorKind,
    /// Open loop: u_P over time as `[[t_s, value], ...]`, linear between points, held beyond.
    pub u_p: Vec<[f64; 2]>,
    /// Open loop: u_M over time as `[[t_s, value], ...]`.
    pub u_m: Vec<[f64; 2]>,
    /// Open loop: both tables from a CSV file instead (columns `t_s`,
    /// `u_p`, `u_m`; [`InputTables`]), its path as `reference.csv`'s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inputs_csv: Option<String>,
    /// Sliding-mode gains (smc-observer, smc, inverse-dynamics, super-twisting).
    pub smc: SmcGains,
    /// Super-twisting gains.
    pub super_twisting: SuperTwistingGains,
    /// Scheduled PI gains.
    pub pi: PiGains,
    /// Disturbance observer.
    pub observer: ObserverGains,
    /// Encoder speed estimator.
    pub speed_estimator: SpeedEstimatorSettings,
    /// The Kalman filter's noise settings (`estimator = "kalman"`).
    pub kalman: KalmanSettings,
    /// Pressure reference (eq. 43–45).
    pub pressure_reference: PressureReferenceSettings,
    /// Plausibility checks and the safe reaction.
    pub supervision: SupervisionSettings,
    /// The tables of `inputs_csv` as read when the scenario was built.
    #[serde(skip)]
    pub(super) inputs: Option<Loaded<InputTables>>,
}

impl Default for Controller {
    fn default() -> Self {
        Self {
            kind: ControllerKind::SmcObserver,
            sample_time_s: PAPER.sample_time_s,
            estimator: EstimatorKind::Kalman,
            u_p: Vec::new(),
            u_m: Vec::new(),
            inputs_csv: None,
            smc: SmcGains::default(),
            super_twisting: SuperTwistingGains::default(),
            pi: PiGains::default(),
            observer: ObserverGains::default(),
            speed_estimator: SpeedEstimatorSettings::default(),
            kalman: KalmanSettings::default(),
            pressure_reference: PressureReferenceSettings::default(),
            supervision: SupervisionSettings::default(),
            inputs: None,
        }
    }
}

impl Controller {
    /// The open-loop tables (present, times increasing, finite; or
    /// `inputs_csv` instead, never both) for `open-loop` and absent
    /// otherwise, and the largest plausible motor speed > 0 (the core sees
    /// only the encoder step it gives).
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        match &self.inputs_csv {
            Some(csv) => self.validate_inputs_csv(csv, at)?,
            None => self.validate_tables(at)?,
        }
        at.positive(
            "controller.supervision.motor_speed_max_rad_s",
            self.supervision.motor_speed_max_rad_s,
        )
    }

    /// `inputs_csv`: open loop only, a path, and no inline table besides.
    fn validate_inputs_csv(&self, csv: &str, at: &Check) -> Result<(), ScenarioError> {
        if self.kind != ControllerKind::OpenLoop {
            return Err(at.invalid(
                "controller.inputs_csv",
                &format!("\"{csv}\""),
                "input tables belong to kind = \"open-loop\"",
            ));
        }
        if csv.is_empty() {
            return Err(at.invalid("controller.inputs_csv", &"\"\"", "must name a CSV file"));
        }
        for (key, table) in [("controller.u_p", &self.u_p), ("controller.u_m", &self.u_m)] {
            if !table.is_empty() {
                return Err(at.invalid(
                    key,
                    &"[...]",
                    "controller.inputs_csv gives the input tables: give them inline \
                     (controller.u_p, controller.u_m) or in controller.inputs_csv, not both",
                ));
            }
        }
        Ok(())
    }

    /// The inline tables: open loop only, present, times increasing, finite.
    fn validate_tables(&self, at: &Check) -> Result<(), ScenarioError> {
        for (key, table) in [("controller.u_p", &self.u_p), ("controller.u_m", &self.u_m)] {
            if self.kind != ControllerKind::OpenLoop {
                if !table.is_empty() {
                    return Err(at.invalid(
                        key,
                        &"[...]",
                        "input tables belong to kind = \"open-loop\"",
                    ));
                }
                continue;
            }
            if table.is_empty() {
                return Err(at.invalid(
                    key,
                    &"[]",
                    "open-loop needs at least one [t_s, value] point (or controller.inputs_csv)",
                ));
            }
            for (i, w) in table.windows(2).enumerate() {
                if w[1][0] <= w[0][0] || w[1][0].is_nan() {
                    return Err(at.invalid(
                        &format!("{key}[{}]", i + 1),
                        &w[1][0],
                        "times must increase",
                    ));
                }
            }
            if table.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
                return Err(at.invalid(key, &"…", "every time and value must be finite"));
            }
        }
        Ok(())
    }
}

/// `sign` (eq. 35) or `boundary-layer` (sat(s/Φ)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwitchingKind {
    /// sgn(s).
    Sign,
    /// sat(s/Φ).
    BoundaryLayer,
}

/// Gains of the sliding-mode law (eq. 21–36).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SmcGains {
    /// λ of the pressure loop, 1/s.
    pub lambda_p_per_s: f64,
    /// λ of the speed loop, 1/s.
    pub lambda_m_per_s: f64,
    /// η_P, bar/s².
    pub eta_p_bar_per_s2: f64,
    /// η_M, rad/s³.
    pub eta_m_rad_per_s3: f64,
    /// Smallest admitted ratio of true to nominal actuator time constant.
    pub time_constant_ratio_min: f64,
    /// Largest admitted ratio of true to nominal actuator time constant.
    pub time_constant_ratio_max: f64,
    /// `sign` or `boundary-layer`.
    pub switching: SwitchingKind,
    /// Φ_P of the boundary layer, bar/s.
    pub boundary_layer_p_bar_per_s: f64,
    /// Φ_M of the boundary layer, rad/s².
    pub boundary_layer_m_rad_per_s2: f64,
    /// Δp_min of the damped inverse of g_M, bar.
    pub motor_gain_dp_min_bar: f64,
    /// Pressure first: while the pump is at its stop, the motor's command
    /// moves only as far as the pump can supply the flow it changes
    /// (`hst_core::smc`); `false` as in the paper (and in a file without
    /// `format`).
    pub pressure_priority: bool,
}

impl Default for SmcGains {
    fn default() -> Self {
        Self {
            // gains/smc-observer.toml: tuned for the Kalman front end from
            // the hand-chosen gains that earlier formats meant (30, 20,
            // 20000, 50, 200, 5: format.rs)
            lambda_p_per_s: 113.13072478341789,
            lambda_m_per_s: 24.305555688598712,
            eta_p_bar_per_s2: 28694.393445615307,
            eta_m_rad_per_s3: 33.08165582919572,
            time_constant_ratio_min: 0.5,
            time_constant_ratio_max: 1.5,
            switching: SwitchingKind::BoundaryLayer,
            boundary_layer_p_bar_per_s: 149.50153706887684,
            boundary_layer_m_rad_per_s2: 4.529618522823325,
            motor_gain_dp_min_bar: 5.0,
            pressure_priority: true,
        }
    }
}

/// Gains of the super-twisting term ν = a √(|s|/Φ) sgn(s) + w, ẇ = b sgn(s),
/// with Φ the `boundary_layer_*` of `[controller.smc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuperTwistingGains {
    /// a_P, bar/s².
    pub alpha_p_bar_per_s2: f64,
    /// b_P, bar/s³.
    pub beta_p_bar_per_s3: f64,
    /// a_M, rad/s³.
    pub alpha_m_rad_per_s3: f64,
    /// b_M, rad/s⁴.
    pub beta_m_rad_per_s4: f64,
}

impl Default for SuperTwistingGains {
    fn default() -> Self {
        Self {
            alpha_p_bar_per_s2: ST.alpha_p / BAR,
            beta_p_bar_per_s3: ST.beta_p / BAR,
            alpha_m_rad_per_s3: ST.alpha_m,
            beta_m_rad_per_s4: ST.beta_m,
        }
    }
}

/// Gains of the scheduled PI baseline (`hst_core::pi`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PiGains {
    /// K_p at standstill (flow-equivalent rad/s per rad/s of speed error).
    pub kp_low: f64,
    /// K_p at and above the corner speed.
    pub kp_high: f64,
    /// K_i at standstill, 1/s.
    pub ki_low_per_s: f64,
    /// K_i at and above the corner speed, 1/s.
    pub ki_high_per_s: f64,
    /// Corner speed (motor starts to destroke) as a fraction of the speed at
    /// full pump stroke and full motor displacement.
    pub corner_fraction: f64,
    /// K_d of the active damping: pump command per bar of high-passed pressure, 1/bar.
    pub pressure_damping_per_bar: f64,
    /// T_d: time constant of the pressure high-pass, s.
    pub damping_filter_s: f64,
}

impl Default for PiGains {
    fn default() -> Self {
        Self {
            kp_low: PI.kp_low,
            kp_high: PI.kp_high,
            ki_low_per_s: PI.ki_low_per_s,
            ki_high_per_s: PI.ki_high_per_s,
            corner_fraction: PI.corner_fraction,
            pressure_damping_per_bar: PI.pressure_damping_per_pa * BAR,
            damping_filter_s: PI.damping_filter_s,
        }
    }
}

/// Gains of the disturbance observer (eq. 42).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObserverGains {
    /// s_B1: decay rate of the leakage estimation error, 1/s.
    pub s_b1_per_s: f64,
    /// s_B2: decay rate of the torque estimation error, 1/s.
    pub s_b2_per_s: f64,
}

impl Default for ObserverGains {
    fn default() -> Self {
        Self {
            s_b1_per_s: PAPER.observer_s_b1_per_s,
            s_b2_per_s: PAPER.observer_s_b2_per_s,
        }
    }
}

/// `tracking-observer` (default) or `difference` (counts over one sample, for comparison).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedMethodKind {
    /// Angle tracking observer with the model's acceleration.
    TrackingObserver,
    /// Encoder counts differenced over one sample.
    Difference,
}

/// The encoder speed estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpeedEstimatorSettings {
    /// `tracking-observer` or `difference`.
    pub method: SpeedMethodKind,
    /// Bandwidth ω_b of the tracking observer, rad/s.
    pub bandwidth_rad_s: f64,
    /// Bandwidth ω_f of the pump-speed estimator (ω̂_P and ω̇̂_P from the
    /// engine-speed reading), rad/s.
    pub pump_bandwidth_rad_s: f64,
}

impl Default for SpeedEstimatorSettings {
    fn default() -> Self {
        Self {
            method: SpeedMethodKind::TrackingObserver,
            bandwidth_rad_s: PAPER.speed_estimator_bandwidth_rad_s,
            pump_bandwidth_rad_s: PAPER.pump_speed_estimator_bandwidth_rad_s,
        }
    }
}

/// `paper` (the default) or `kalman`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// The measured Δp, the encoder's tracking loop and the disturbance
    /// observer of eq. 37–42.
    Paper,
    /// The Kalman filter on the drive's model (`hst_core::kalman`).
    Kalman,
}

/// The noise settings of the Kalman filter (`hst_core::kalman`): the
/// controller's own, not the simulation's `[sensors]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KalmanSettings {
    /// σ of each line-pressure sensor as the filter assumes it, bar.
    pub pressure_noise_std_bar: f64,
    /// Intensity of the random walk of the leakage's deviation from the
    /// nominal model, L/min per √s.
    pub leakage_walk_l_min_per_sqrt_s: f64,
    /// Intensity of the random walk of the torque's deviation, N·m per √s.
    pub torque_walk_nm_per_sqrt_s: f64,
    /// Intensity of the random walk of the torque deviation's rate, N·m/s per √s.
    pub torque_rate_walk_nm_s_per_sqrt_s: f64,
    /// Intensity of the random walk of the leakage coefficient's deviation
    /// (a leak grows with Δp), L/min per bar per √s.
    pub leakage_coefficient_walk_l_min_bar_per_sqrt_s: f64,
    /// The likelihood ratio of the Δp innovations above which the filter
    /// takes them for a step of the leakage.
    pub leakage_jump_threshold: f64,
}

impl Default for KalmanSettings {
    fn default() -> Self {
        Self {
            pressure_noise_std_bar: KALMAN.pressure_noise_std_pa / BAR,
            // in L/min (hst-core holds these in SI, where the conversion
            // back is not exact; a test holds the two equal)
            leakage_walk_l_min_per_sqrt_s: 0.05,
            torque_walk_nm_per_sqrt_s: KALMAN.torque_walk_nm_per_sqrt_s,
            torque_rate_walk_nm_s_per_sqrt_s: KALMAN.torque_rate_walk_nm_s_per_sqrt_s,
            leakage_coefficient_walk_l_min_bar_per_sqrt_s: 0.0001,
            leakage_jump_threshold: KALMAN.leakage_jump_threshold,
        }
    }
}

/// The pressure reference Δp_d (eq. 43–45).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PressureReferenceSettings {
    /// u_Md, the desired motor input.
    pub u_md: f64,
    /// Largest |Δp_d|, bar (below the relief setting).
    pub dp_max_bar: f64,
    /// Low-pass time constant on τ̂_U where it enters Δp_d, s (0: none).
    pub torque_filter_s: f64,
    /// `critically-damped` (the default: 1/(1 + s T)², its derivatives in
    /// Δṗ_d, Δp̈_d) or `first-order` (τ̂_U's derivatives neglected in Δṗ_d,
    /// Δp̈_d, as in the paper; what a file without `format` means).
    pub torque_filter: TorqueFilterKind,
}

/// How τ̂_U is smoothed where it enters Δp_d (`hst_core::controller::TorqueFilter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TorqueFilterKind {
    /// First-order low-pass, derivatives neglected.
    FirstOrder,
    /// Critically damped second-order low-pass, derivatives included.
    CriticallyDamped,
}

impl Default for PressureReferenceSettings {
    fn default() -> Self {
        Self {
            u_md: PAPER.u_md,
            dp_max_bar: PAPER.dp_ref_max_pa / BAR,
            torque_filter_s: PAPER.reference_torque_filter_s,
            torque_filter: TorqueFilterKind::CriticallyDamped,
        }
    }
}

/// Plausibility of the measurements and the safe reaction (`hst_core::supervisor`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SupervisionSettings {
    /// Lowest plausible line pressure (gauge), bar.
    pub pressure_min_bar: f64,
    /// Highest plausible line pressure, bar.
    pub pressure_max_bar: f64,
    /// Allowed deviation of the low line from `plant.charge_pressure_bar`, bar.
    pub low_line_tolerance_bar: f64,
    /// Allowed excursion of a tilt angle beyond its stops (normalised).
    pub angle_tolerance: f64,
    /// Highest plausible pump speed, rpm.
    pub pump_speed_max_rpm: f64,
    /// Highest plausible motor speed (limits the encoder step), rad/s.
    pub motor_speed_max_rad_s: f64,
    /// How long a reading may stay unchanged while it should move, s.
    pub frozen_time_s: f64,
    /// Time in which the pump ramps to neutral after a fault, s.
    pub ramp_to_neutral_s: f64,
    /// Largest plausible leakage estimate |q̂_U|, L/min.
    pub leakage_max_l_min: f64,
    /// Largest plausible disturbance-torque estimate |τ̂_U|, N·m.
    pub disturbance_torque_max_nm: f64,
}

impl Default for SupervisionSettings {
    fn default() -> Self {
        Self {
            pressure_min_bar: SV.pressure_min_pa / BAR,
            pressure_max_bar: SV.pressure_max_pa / BAR,
            low_line_tolerance_bar: SV.low_line_tolerance_pa / BAR,
            angle_tolerance: SV.angle_tolerance,
            pump_speed_max_rpm: SV.pump_speed_max_rad_s * 60.0 / std::f64::consts::TAU,
            motor_speed_max_rad_s: 400.0,
            frozen_time_s: SV.frozen_time_s,
            ramp_to_neutral_s: SV.ramp_to_neutral_s,
            leakage_max_l_min: SV.leakage_max_m3_s * 60.0 / 1e-3,
            disturbance_torque_max_nm: SV.disturbance_torque_max_nm,
        }
    }
}
