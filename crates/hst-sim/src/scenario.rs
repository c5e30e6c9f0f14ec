//! Scenarios: every parameter and setting of a study, as TOML.
//!
//! A scenario file is layered on the defaults (the reference vehicle, the
//! paper's reference trajectory, no deviation, no noise), optionally on a
//! built-in scenario named by `base = "paper"`, and then on `--set key=value`
//! overrides (dotted keys, the value parsed as TOML, a bare word as a string).
//! Unknown keys are errors, and [`Scenario::validate`] checks every value
//! that physics or the loop constrains. `hst show NAME` prints the resolved
//! scenario with every key.

use crate::vehicle::{VehicleParams, VehicleScale};
use hst_core::controller::{ControllerConfig, Law};
use hst_core::estimator::SpeedMethod;
use hst_core::pi::PiConfig;
use hst_core::smc::{SmcConfig, SuperTwisting, Switching};
use hst_core::supervisor::SupervisionConfig;
use hst_core::trajectory::{Segment, SpeedTrajectory, TrajectoryError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A whole study: plant, truth deviations, sensors, controller, reference, integrator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// One line saying what the scenario is for.
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Nominal parameters: the controller's model, and the truth before scaling.
    pub plant: VehicleParams,
    /// How the simulated truth deviates from the nominal parameters.
    pub truth: Truth,
    /// The engine driving the pump (simulated truth only).
    pub engine: Engine,
    /// Events acting on the simulated plant only.
    pub disturbance: Vec<Disturbance>,
    /// Sensor faults (between the plant and the controller).
    pub fault: Vec<Fault>,
    /// Sensors between the plant and the controller.
    pub sensors: Sensors,
    /// The controller or the open-loop inputs.
    pub controller: Controller,
    /// Desired motor speed.
    pub reference: Reference,
    /// How the plant is integrated between samples.
    pub integrator: Integrator,
    /// Initial state of the simulated plant.
    pub initial: Initial,
    /// How the run is evaluated.
    pub metrics: MetricsSettings,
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

/// The simulated truth.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Truth {
    /// Truth = nominal × these factors, per key.
    pub scale: VehicleScale,
}

/// An event acting on the simulated plant from `at_s` on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Disturbance {
    /// An extra cross-port flow k·Δp from the high- to the low-pressure line
    /// (a relief valve that does not close).
    ExtraLeakage {
        /// Start, s.
        at_s: f64,
        /// k, m³/(s·Pa).
        coefficient_m3_per_s_pa: f64,
    },
    /// An extra load torque at the motor shaft.
    LoadTorqueStep {
        /// Start, s.
        at_s: f64,
        /// Torque, N·m (positive opposes forward motion).
        torque_nm: f64,
    },
    /// The motor shaft is blocked from `at_s` on (the vehicle against a wall):
    /// ω_M is set to 0 at the first sample instant from then and held.
    ShaftLocked {
        /// Start, s.
        at_s: f64,
    },
}

/// `constant` (the pump turns at `plant.pump_speed_rpm`) or `governed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineModel {
    /// Fixed pump speed.
    Constant,
    /// A diesel engine with a droop governor and a full-load curve (`hst_core::engine`).
    Governed,
}

/// The engine driving the pump.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Engine {
    /// `constant` or `governed`.
    pub model: EngineModel,
    /// Inertia of engine, flywheel and pump at the pump shaft, kg·m².
    pub inertia_kg_m2: f64,
    /// Governor high-idle speed, rpm.
    pub high_idle_rpm: f64,
    /// Governor droop: full-load torque is asked for at high idle × (1 − droop).
    pub droop: f64,
    /// Drag torque of the engine without fuel (above high idle), N·m.
    pub drag_torque_nm: f64,
    /// Full-load torque curve `[[rpm, N·m], ...]`, ascending in speed.
    pub full_load_torque: Vec<[f64; 2]>,
}

impl Default for Engine {
    /// A 75 kW class diesel: 420 N·m at 1400 rpm, 375 N·m at 1900 rpm.
    fn default() -> Self {
        Self {
            model: EngineModel::Constant,
            inertia_kg_m2: 1.5,
            high_idle_rpm: 2100.0,
            droop: 0.1,
            drag_torque_nm: 40.0,
            full_load_torque: vec![
                [1000.0, 300.0],
                [1400.0, 420.0],
                [1800.0, 400.0],
                [2200.0, 330.0],
            ],
        }
    }
}

impl Engine {
    /// The core's engine parameters, SI.
    pub fn to_engine_params(&self) -> hst_core::engine::EngineParams {
        let rpm = std::f64::consts::TAU / 60.0;
        let mut full_load = [(0.0, 0.0); hst_core::engine::MAX_CURVE_POINTS];
        for (slot, p) in full_load.iter_mut().zip(&self.full_load_torque) {
            *slot = (p[0] * rpm, p[1]);
        }
        hst_core::engine::EngineParams {
            inertia_kg_m2: self.inertia_kg_m2,
            high_idle_rad_s: self.high_idle_rpm * rpm,
            droop: self.droop,
            drag_torque_nm: self.drag_torque_nm,
            full_load,
            curve_len: self
                .full_load_torque
                .len()
                .min(hst_core::engine::MAX_CURVE_POINTS),
        }
    }
}

impl Disturbance {
    /// When the event starts, s.
    pub fn at_s(&self) -> f64 {
        match self {
            Disturbance::ExtraLeakage { at_s, .. }
            | Disturbance::LoadTorqueStep { at_s, .. }
            | Disturbance::ShaftLocked { at_s } => *at_s,
        }
    }
}

/// Sensors: a pressure sensor per line, an incremental encoder on the motor;
/// tilt angles and pump speed are measured as they are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sensors {
    /// Standard deviation of the Gaussian noise of each line-pressure sensor, bar.
    pub pressure_noise_std_bar: f64,
    /// Encoder resolution, counts per motor revolution.
    pub encoder_counts_per_rev: u32,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            pressure_noise_std_bar: 0.0,
            encoder_counts_per_rev: 4096,
            seed: 1,
        }
    }
}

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
}

/// The controller section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Controller {
    /// `smc-observer` or `open-loop`.
    pub kind: ControllerKind,
    /// Sample time of the controller (and of the held inputs), s.
    pub sample_time_s: f64,
    /// Open loop: u_P over time as `[[t_s, value], ...]`, linear between points, held beyond.
    pub u_p: Vec<[f64; 2]>,
    /// Open loop: u_M over time as `[[t_s, value], ...]`.
    pub u_m: Vec<[f64; 2]>,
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
    /// Pressure reference (eq. 43–45).
    pub pressure_reference: PressureReferenceSettings,
    /// Plausibility checks and the safe reaction.
    pub supervision: SupervisionSettings,
}

impl Default for Controller {
    fn default() -> Self {
        Self {
            kind: ControllerKind::SmcObserver,
            sample_time_s: 0.001,
            u_p: Vec::new(),
            u_m: Vec::new(),
            smc: SmcGains::default(),
            super_twisting: SuperTwistingGains::default(),
            pi: PiGains::default(),
            observer: ObserverGains::default(),
            speed_estimator: SpeedEstimatorSettings::default(),
            pressure_reference: PressureReferenceSettings::default(),
            supervision: SupervisionSettings::default(),
        }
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
}

impl Default for SmcGains {
    fn default() -> Self {
        Self {
            lambda_p_per_s: 30.0,
            lambda_m_per_s: 20.0,
            eta_p_bar_per_s2: 20000.0,
            eta_m_rad_per_s3: 50.0,
            time_constant_ratio_min: 0.5,
            time_constant_ratio_max: 1.5,
            switching: SwitchingKind::BoundaryLayer,
            boundary_layer_p_bar_per_s: 200.0,
            boundary_layer_m_rad_per_s2: 5.0,
            motor_gain_dp_min_bar: 5.0,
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
            alpha_p_bar_per_s2: 20000.0,
            beta_p_bar_per_s3: 100000.0,
            alpha_m_rad_per_s3: 50.0,
            beta_m_rad_per_s4: 500.0,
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
            kp_low: 0.5,
            kp_high: 0.5,
            ki_low_per_s: 1.0,
            ki_high_per_s: 1.0,
            corner_fraction: 0.9,
            pressure_damping_per_bar: 0.002,
            damping_filter_s: 1.0,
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
            s_b1_per_s: 300.0,
            s_b2_per_s: 20.0,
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
}

impl Default for SpeedEstimatorSettings {
    fn default() -> Self {
        Self {
            method: SpeedMethodKind::TrackingObserver,
            bandwidth_rad_s: 60.0,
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
}

impl Default for PressureReferenceSettings {
    fn default() -> Self {
        Self {
            u_md: 0.8,
            dp_max_bar: 400.0,
            torque_filter_s: 0.05,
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
            pressure_min_bar: -1.0,
            pressure_max_bar: 600.0,
            low_line_tolerance_bar: 10.0,
            angle_tolerance: 0.05,
            pump_speed_max_rpm: 3500.0,
            motor_speed_max_rad_s: 400.0,
            frozen_time_s: 0.05,
            ramp_to_neutral_s: 3.0,
            leakage_max_l_min: 30.0,
            disturbance_torque_max_nm: 600.0,
        }
    }
}

/// Which sensor a fault acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorName {
    /// Line pressure A.
    PressureA,
    /// Line pressure B.
    PressureB,
    /// Motor encoder.
    Encoder,
    /// Pump tilt angle.
    PumpAngle,
    /// Motor tilt angle.
    MotorAngle,
    /// Pump speed.
    PumpSpeed,
}

/// What goes wrong with the sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// The reading freezes at its value at `at_s`.
    SensorStuck,
    /// The signal is lost: an analog reading becomes NaN (the ECU's input
    /// conditioning flags it), the encoder counter stops.
    SensorDropout,
    /// A constant offset is added: bar for pressures, counts for the encoder,
    /// normalised for angles, rpm for the pump speed.
    SensorOffset,
}

/// A sensor fault from `at_s` on (acts on what the controller sees only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// `sensor-stuck`, `sensor-dropout` or `sensor-offset`.
    pub kind: FaultKind,
    /// `pressure-a`, `pressure-b`, `encoder`, `pump-angle`, `motor-angle` or `pump-speed`.
    pub sensor: SensorName,
    /// Start, s.
    pub at_s: f64,
    /// For `sensor-offset`: the offset in the sensor's unit.
    #[serde(default)]
    pub offset: f64,
}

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
    /// The segments as the core's type.
    pub fn core_segments(&self) -> Vec<Segment> {
        self.segments
            .iter()
            .map(|s| Segment {
                from_s: s.from_s,
                to_s: s.to_s,
                omega_rad_s: s.omega_rad_s,
            })
            .collect()
    }
}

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

/// Initial state of the simulated plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// α̃_P at t = 0.
    pub alpha_p: f64,
    /// α̃_M at t = 0.
    pub alpha_m: f64,
    /// ω_M at t = 0, rad/s.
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

impl Default for Scenario {
    fn default() -> Self {
        Self {
            description: String::new(),
            duration_s: 10.0,
            plant: VehicleParams::default(),
            truth: Truth::default(),
            engine: Engine::default(),
            disturbance: Vec::new(),
            fault: Vec::new(),
            sensors: Sensors::default(),
            controller: Controller::default(),
            reference: Reference::default(),
            integrator: Integrator::default(),
            initial: Initial::default(),
            metrics: MetricsSettings::default(),
        }
    }
}

/// What is wrong with a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Not valid TOML (the message carries line and column).
    #[error("{source_name}: {message}")]
    Syntax {
        /// File or scenario name.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// A key that does not exist or a value of the wrong type.
    #[error("{source_name}: key `{key}`: {message}")]
    Schema {
        /// File or scenario name.
        source_name: String,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A value that is not physical or not usable.
    #[error("{source_name}: `{key}` = {value}: {reason}")]
    Invalid {
        /// File or scenario name.
        source_name: String,
        /// Dotted key.
        key: String,
        /// The value as given.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A `--set` argument that is not `key=value`.
    #[error("--set {arg}: {reason}")]
    Override {
        /// The argument.
        arg: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A scenario file cannot be read.
    #[error("cannot read scenario file {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// An `include` cannot be resolved.
    #[error("{source_name}: include `{include}`: {reason}")]
    Include {
        /// File or scenario name.
        source_name: String,
        /// The include as resolved.
        include: String,
        /// Why.
        reason: String,
    },
    /// `base = "..."` names no built-in scenario.
    #[error(
        "{source_name}: `base` = \"{base}\": no built-in scenario of that name (try `hst list`)"
    )]
    UnknownBase {
        /// File or scenario name.
        source_name: String,
        /// The name given.
        base: String,
    },
}

/// The built-in scenarios: name, TOML text.
pub const BUILTIN: [(&str, &str); 5] = [
    ("paper", include_str!("../../../scenarios/paper.toml")),
    (
        "paper-leak",
        include_str!("../../../scenarios/paper-leak.toml"),
    ),
    ("nominal", include_str!("../../../scenarios/nominal.toml")),
    (
        "paper-two-line",
        include_str!("../../../scenarios/paper-two-line.toml"),
    ),
    ("relief", include_str!("../../../scenarios/relief.toml")),
];

/// The TOML text of a built-in scenario.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// `key = 0.0000000000015` → `key = 1.5e-12`: small values in exponent form.
fn readable_float_line(line: &str) -> String {
    if let Some((key, value)) = line.split_once(" = ") {
        if let Ok(v) = value.parse::<f64>() {
            if value.contains('.') && v != 0.0 && v.abs() < 1e-4 {
                return format!("{key} = {v:e}");
            }
        }
    }
    line.to_string()
}

fn merge(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

fn parse_table(text: &str, source_name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Syntax {
            source_name: source_name.to_string(),
            message: e.to_string().trim_end().to_string(),
        })
}

/// The tuned gains that ship with hst (`gains/<kind>.toml`, written by
/// `hst tune`), as TOML fragments a scenario includes with
/// `include = ["gains:<kind>"]`.
pub const TUNED_GAINS: [(&str, &str); 5] = [
    (
        "smc-observer",
        include_str!("../../../gains/smc-observer.toml"),
    ),
    ("smc", include_str!("../../../gains/smc.toml")),
    (
        "inverse-dynamics",
        include_str!("../../../gains/inverse-dynamics.toml"),
    ),
    (
        "super-twisting",
        include_str!("../../../gains/super-twisting.toml"),
    ),
    (
        "pi-scheduled",
        include_str!("../../../gains/pi-scheduled.toml"),
    ),
];

/// The shipped tuned gains of a controller kind.
pub fn tuned_gains(kind: &str) -> Option<&'static str> {
    TUNED_GAINS
        .iter()
        .find(|(k, _)| *k == kind)
        .map(|(_, t)| *t)
}

fn schema_error(source_name: &str, key: &str, message: &str) -> ScenarioError {
    ScenarioError::Schema {
        source_name: source_name.to_string(),
        key: key.to_string(),
        message: message.to_string(),
    }
}

/// Resolves `base = "..."` (a built-in) and `include = [...]` (files
/// relative to `dir`, or `"gains:<kind>"`) into one table: base first, then
/// the includes in order, then the table's own keys.
fn resolve(
    mut table: toml::Table,
    source_name: &str,
    dir: Option<&Path>,
    depth: usize,
) -> Result<toml::Table, ScenarioError> {
    if depth > 8 {
        return Err(schema_error(
            source_name,
            "base/include",
            "nested more than 8 deep (a cycle?)",
        ));
    }
    let mut resolved = toml::Table::new();
    if let Some(base) = table.remove("base") {
        let toml::Value::String(base) = base else {
            return Err(schema_error(
                source_name,
                "base",
                "must be the name of a built-in scenario (a string)",
            ));
        };
        let text = builtin(&base).ok_or_else(|| ScenarioError::UnknownBase {
            source_name: source_name.to_string(),
            base: base.clone(),
        })?;
        resolved = resolve(parse_table(text, &base)?, &base, None, depth + 1)?;
    }
    if let Some(include) = table.remove("include") {
        let list = match include {
            toml::Value::Array(a) => a,
            _ => {
                return Err(schema_error(
                    source_name,
                    "include",
                    "must be a list of file paths or \"gains:<kind>\"",
                ))
            }
        };
        for item in list {
            let toml::Value::String(item) = item else {
                return Err(schema_error(
                    source_name,
                    "include",
                    "every entry must be a string",
                ));
            };
            let (text, name, sub_dir) = if let Some(kind) = item.strip_prefix("gains:") {
                let text = tuned_gains(kind).ok_or_else(|| ScenarioError::Include {
                    source_name: source_name.to_string(),
                    include: item.clone(),
                    reason: format!(
                        "no shipped gains for `{kind}` (one of {})",
                        TUNED_GAINS.map(|(k, _)| k).join(", ")
                    ),
                })?;
                (text.to_string(), item.clone(), None)
            } else {
                let path = dir
                    .map(|d| d.join(&item))
                    .unwrap_or_else(|| PathBuf::from(&item));
                let text = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Include {
                    source_name: source_name.to_string(),
                    include: path.display().to_string(),
                    reason: e.to_string(),
                })?;
                let parent = path.parent().map(Path::to_path_buf);
                (text, path.display().to_string(), parent)
            };
            let t = resolve(
                parse_table(&text, &name)?,
                &name,
                sub_dir.as_deref(),
                depth + 1,
            )?;
            merge(&mut resolved, t);
        }
    }
    merge(&mut resolved, table);
    Ok(resolved)
}

/// A scenario's TOML with `base` and `include` resolved, before overrides
/// and validation: further layers (tuned gains) can go on top.
#[derive(Clone, Debug)]
pub struct ScenarioSource {
    name: String,
    table: toml::Table,
}

impl ScenarioSource {
    /// From TOML text; `dir` is where relative includes are looked up.
    pub fn from_toml(text: &str, name: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let table = resolve(parse_table(text, name)?, name, dir, 0)?;
        Ok(Self {
            name: name.to_string(),
            table,
        })
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Result<Self, ScenarioError>> {
        builtin(name).map(|text| Self::from_toml(text, name, None))
    }

    /// A scenario file.
    pub fn file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string(), path.parent())
    }

    /// The name errors are prefixed with.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Puts the shipped tuned gains of `kind` on top (what `hst compare` runs).
    pub fn with_tuned_gains(&self, kind: ControllerKind) -> Result<Self, ScenarioError> {
        let mut out = self.clone();
        let mut layer = toml::Table::new();
        layer.insert("kind".into(), toml::Value::String(kind.name().into()));
        let mut controller = toml::Table::new();
        controller.insert("controller".into(), toml::Value::Table(layer));
        if let Some(text) = tuned_gains(kind.name()) {
            let name = format!("gains:{}", kind.name());
            let gains = resolve(parse_table(text, &name)?, &name, None, 1)?;
            merge(&mut out.table, gains);
        }
        merge(&mut out.table, controller);
        Ok(out)
    }

    /// Applies the overrides, deserialises and validates.
    pub fn build(&self, overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let mut table = self.table.clone();
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let source_name = &self.name;
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Schema {
                source_name: source_name.to_string(),
                key: e.path().to_string(),
                message: e
                    .inner()
                    .to_string()
                    .lines()
                    .filter(|l| !l.starts_with("in `"))
                    .collect::<Vec<_>>()
                    .join(" ")
                    .trim_end()
                    .to_string(),
            })?;
        scenario.validate(source_name)?;
        Ok(scenario)
    }
}

/// Applies one `key=value` override to the table.
fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let bad = |reason: &str| ScenarioError::Override {
        arg: arg.to_string(),
        reason: reason.to_string(),
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected key=value"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(bad("the key is empty"));
    }
    // The value parsed as TOML; a bare word that is not TOML is a string.
    let value = match format!("v = {}", raw.trim()).parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").ok_or_else(|| bad("no value"))?,
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(bad(&format!("`{p}` is not a table"))),
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

impl Scenario {
    /// Parses a scenario from TOML text, resolves `base`, applies the
    /// overrides (`key=value` strings), and validates the result.
    /// `source_name` (a file path or a built-in name) prefixes every error.
    pub fn from_toml(
        text: &str,
        source_name: &str,
        overrides: &[String],
    ) -> Result<Self, ScenarioError> {
        ScenarioSource::from_toml(text, source_name, None)?.build(overrides)
    }

    /// A built-in scenario by name, with overrides.
    pub fn builtin(name: &str, overrides: &[String]) -> Option<Result<Self, ScenarioError>> {
        builtin(name).map(|text| Self::from_toml(text, name, overrides))
    }

    /// The complete TOML with every key.
    pub fn to_toml(&self) -> String {
        match toml::to_string(self) {
            Ok(text) => {
                text.lines()
                    .map(readable_float_line)
                    .collect::<Vec<_>>()
                    .join("\n")
                    + "\n"
            }
            Err(e) => format!("# cannot serialise: {e}\n"),
        }
    }

    /// The nominal parameters (the controller's model).
    pub fn nominal(&self) -> VehicleParams {
        self.plant.clone()
    }

    /// The simulated truth's parameters.
    pub fn truth_params(&self) -> VehicleParams {
        self.plant.scaled(&self.truth.scale)
    }

    /// The controller configuration in SI, for the core. An open-loop
    /// scenario gets the smc-observer configuration (it runs in shadow mode).
    pub fn controller_config(&self) -> ControllerConfig {
        let c = &self.controller;
        let g = &c.smc;
        let phi_p = g.boundary_layer_p_bar_per_s * 1e5;
        let phi_m = g.boundary_layer_m_rad_per_s2;
        let st = &c.super_twisting;
        let smc = |switching: Switching, disturbance_compensation: bool| {
            Law::SlidingMode(SmcConfig {
                lambda_p_per_s: g.lambda_p_per_s,
                lambda_m_per_s: g.lambda_m_per_s,
                eta_p: g.eta_p_bar_per_s2 * 1e5,
                eta_m: g.eta_m_rad_per_s3,
                time_constant_ratio_min: g.time_constant_ratio_min,
                time_constant_ratio_max: g.time_constant_ratio_max,
                switching,
                motor_gain_dp_min_pa: g.motor_gain_dp_min_bar * 1e5,
                disturbance_compensation,
            })
        };
        let configured = match g.switching {
            SwitchingKind::Sign => Switching::Sign,
            SwitchingKind::BoundaryLayer => Switching::BoundaryLayer { phi_p, phi_m },
        };
        let law = match c.kind {
            ControllerKind::SmcObserver | ControllerKind::OpenLoop => smc(configured, true),
            ControllerKind::Smc => smc(configured, false),
            ControllerKind::InverseDynamics => smc(Switching::Off, true),
            ControllerKind::SuperTwisting => smc(
                Switching::SuperTwisting(SuperTwisting {
                    phi_p,
                    phi_m,
                    alpha_p: st.alpha_p_bar_per_s2 * 1e5,
                    beta_p: st.beta_p_bar_per_s3 * 1e5,
                    alpha_m: st.alpha_m_rad_per_s3,
                    beta_m: st.beta_m_rad_per_s4,
                }),
                true,
            ),
            ControllerKind::PiScheduled => Law::PiScheduled(PiConfig {
                kp_low: c.pi.kp_low,
                kp_high: c.pi.kp_high,
                ki_low_per_s: c.pi.ki_low_per_s,
                ki_high_per_s: c.pi.ki_high_per_s,
                corner_fraction: c.pi.corner_fraction,
                pressure_damping_per_pa: c.pi.pressure_damping_per_bar * 1e-5,
                damping_filter_s: c.pi.damping_filter_s,
            }),
        };
        ControllerConfig {
            nominal: self.plant.to_drive_params(),
            sample_time_s: c.sample_time_s,
            law,
            observer_s_b1_per_s: c.observer.s_b1_per_s,
            observer_s_b2_per_s: c.observer.s_b2_per_s,
            encoder_counts_per_rev: self.sensors.encoder_counts_per_rev,
            speed_method: match c.speed_estimator.method {
                SpeedMethodKind::TrackingObserver => SpeedMethod::TrackingObserver,
                SpeedMethodKind::Difference => SpeedMethod::Difference,
            },
            speed_estimator_bandwidth_rad_s: c.speed_estimator.bandwidth_rad_s,
            u_md: c.pressure_reference.u_md,
            dp_ref_max_pa: c.pressure_reference.dp_max_bar * 1e5,
            reference_torque_filter_s: c.pressure_reference.torque_filter_s,
            supervision: {
                let sv = &c.supervision;
                let counts = f64::from(self.sensors.encoder_counts_per_rev);
                SupervisionConfig {
                    pressure_min_pa: sv.pressure_min_bar * 1e5,
                    pressure_max_pa: sv.pressure_max_bar * 1e5,
                    charge_pressure_pa: self.plant.charge_pressure_bar * 1e5,
                    low_line_tolerance_pa: sv.low_line_tolerance_bar * 1e5,
                    angle_tolerance: sv.angle_tolerance,
                    motor_min_displacement: self.plant.motor_min_displacement,
                    pump_speed_max_rad_s: sv.pump_speed_max_rpm * std::f64::consts::TAU / 60.0,
                    encoder_max_step: (sv.motor_speed_max_rad_s * c.sample_time_s * counts
                        / std::f64::consts::TAU)
                        .ceil()
                        .max(1.0) as u32,
                    frozen_time_s: sv.frozen_time_s,
                    ramp_to_neutral_s: sv.ramp_to_neutral_s,
                    leakage_max_m3_s: sv.leakage_max_l_min * 1e-3 / 60.0,
                    disturbance_torque_max_nm: sv.disturbance_torque_max_nm,
                }
            },
        }
    }

    /// Checks every value that physics or the loop constrains.
    pub fn validate(&self, source_name: &str) -> Result<(), ScenarioError> {
        let invalid =
            |key: &str, value: &dyn std::fmt::Display, reason: &str| ScenarioError::Invalid {
                source_name: source_name.to_string(),
                key: key.to_string(),
                value: value.to_string(),
                reason: reason.to_string(),
            };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, &v, "must be a finite number greater than 0"))
            }
        };
        let non_negative = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(key, &v, "must be a finite number of at least 0"))
            }
        };
        positive("duration_s", self.duration_s)?;
        if !(self.metrics.from_s.is_finite()
            && self.metrics.from_s >= 0.0
            && self.metrics.from_s < self.duration_s)
        {
            return Err(invalid(
                "metrics.from_s",
                &self.metrics.from_s,
                "must lie within [0, duration_s)",
            ));
        }
        self.plant
            .check()
            .map_err(|(k, v, why)| invalid(&format!("plant.{k}"), &v, why))?;
        self.truth
            .scale
            .check()
            .map_err(|(k, v, why)| invalid(&format!("truth.scale.{k}"), &v, why))?;
        self.truth_params().check().map_err(|(k, v, why)| {
            invalid(
                &format!("truth.scale.{k}"),
                &v,
                &format!("gives a truth value that {why}"),
            )
        })?;
        let relief = self.plant.relief_pressure_bar;
        if self.plant.charge_pressure_bar >= relief {
            return Err(invalid(
                "plant.charge_pressure_bar",
                &self.plant.charge_pressure_bar,
                "must be below relief_pressure_bar",
            ));
        }
        for (i, d) in self.disturbance.iter().enumerate() {
            let key = format!("disturbance[{i}]");
            non_negative(&format!("{key}.at_s"), d.at_s())?;
            match d {
                Disturbance::ExtraLeakage {
                    coefficient_m3_per_s_pa,
                    ..
                } => non_negative(
                    &format!("{key}.coefficient_m3_per_s_pa"),
                    *coefficient_m3_per_s_pa,
                )?,
                Disturbance::LoadTorqueStep { torque_nm, .. } => {
                    if !torque_nm.is_finite() {
                        return Err(invalid(
                            &format!("{key}.torque_nm"),
                            torque_nm,
                            "must be finite",
                        ));
                    }
                }
                Disturbance::ShaftLocked { .. } => {}
            }
        }
        for (i, f) in self.fault.iter().enumerate() {
            non_negative(&format!("fault[{i}].at_s"), f.at_s)?;
            if !f.offset.is_finite() {
                return Err(invalid(
                    &format!("fault[{i}].offset"),
                    &f.offset,
                    "must be finite",
                ));
            }
            if f.kind != FaultKind::SensorOffset && f.offset != 0.0 {
                return Err(invalid(
                    &format!("fault[{i}].offset"),
                    &f.offset,
                    "belongs to kind = \"sensor-offset\"",
                ));
            }
        }
        let sv = &self.controller.supervision;
        if !(sv.pressure_min_bar.is_finite()
            && sv.pressure_max_bar.is_finite()
            && sv.pressure_min_bar < sv.pressure_max_bar)
        {
            return Err(invalid(
                "controller.supervision.pressure_max_bar",
                &sv.pressure_max_bar,
                "must be finite and above pressure_min_bar",
            ));
        }
        positive(
            "controller.supervision.low_line_tolerance_bar",
            sv.low_line_tolerance_bar,
        )?;
        non_negative("controller.supervision.angle_tolerance", sv.angle_tolerance)?;
        positive(
            "controller.supervision.pump_speed_max_rpm",
            sv.pump_speed_max_rpm,
        )?;
        positive(
            "controller.supervision.motor_speed_max_rad_s",
            sv.motor_speed_max_rad_s,
        )?;
        positive("controller.supervision.frozen_time_s", sv.frozen_time_s)?;
        non_negative(
            "controller.supervision.ramp_to_neutral_s",
            sv.ramp_to_neutral_s,
        )?;
        positive(
            "controller.supervision.leakage_max_l_min",
            sv.leakage_max_l_min,
        )?;
        positive(
            "controller.supervision.disturbance_torque_max_nm",
            sv.disturbance_torque_max_nm,
        )?;
        let e = &self.engine;
        positive("engine.inertia_kg_m2", e.inertia_kg_m2)?;
        positive("engine.high_idle_rpm", e.high_idle_rpm)?;
        non_negative("engine.drag_torque_nm", e.drag_torque_nm)?;
        if !(e.droop > 0.0 && e.droop < 1.0) {
            return Err(invalid(
                "engine.droop",
                &e.droop,
                "must lie strictly between 0 and 1",
            ));
        }
        if e.full_load_torque.is_empty()
            || e.full_load_torque.len() > hst_core::engine::MAX_CURVE_POINTS
        {
            return Err(invalid(
                "engine.full_load_torque",
                &e.full_load_torque.len(),
                &format!(
                    "needs 1 to {} [rpm, N*m] points",
                    hst_core::engine::MAX_CURVE_POINTS
                ),
            ));
        }
        for (i, p) in e.full_load_torque.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] > 0.0 && p[1] >= 0.0) {
                return Err(invalid(
                    &format!("engine.full_load_torque[{i}]"),
                    &format!("{p:?}"),
                    "needs a speed > 0 and a torque >= 0",
                ));
            }
            if i > 0 && p[0] <= e.full_load_torque[i - 1][0] {
                return Err(invalid(
                    &format!("engine.full_load_torque[{i}]"),
                    &p[0],
                    "speeds must increase",
                ));
            }
        }
        non_negative(
            "sensors.pressure_noise_std_bar",
            self.sensors.pressure_noise_std_bar,
        )?;
        if self.sensors.encoder_counts_per_rev == 0 {
            return Err(invalid(
                "sensors.encoder_counts_per_rev",
                &0,
                "must be at least 1",
            ));
        }
        let c = &self.controller;
        positive("controller.sample_time_s", c.sample_time_s)?;
        if c.sample_time_s > self.duration_s {
            return Err(invalid(
                "controller.sample_time_s",
                &c.sample_time_s,
                "exceeds duration_s",
            ));
        }
        match c.kind {
            ControllerKind::OpenLoop => {
                for (key, table) in [("controller.u_p", &c.u_p), ("controller.u_m", &c.u_m)] {
                    if table.is_empty() {
                        return Err(invalid(
                            key,
                            &"[]",
                            "open-loop needs at least one [t_s, value] point",
                        ));
                    }
                    for (i, w) in table.windows(2).enumerate() {
                        if w[1][0] <= w[0][0] || w[1][0].is_nan() {
                            return Err(invalid(
                                &format!("{key}[{}]", i + 1),
                                &w[1][0],
                                "times must increase",
                            ));
                        }
                    }
                    if table.iter().any(|p| !p[0].is_finite() || !p[1].is_finite()) {
                        return Err(invalid(key, &"…", "every time and value must be finite"));
                    }
                }
            }
            _ => {
                for (key, table) in [("controller.u_p", &c.u_p), ("controller.u_m", &c.u_m)] {
                    if !table.is_empty() {
                        return Err(invalid(
                            key,
                            &"[...]",
                            "input tables belong to kind = \"open-loop\"",
                        ));
                    }
                }
            }
        }
        // The controller runs in open loop too (in shadow mode, for its estimates).
        {
            let st = &c.super_twisting;
            for (key, v) in [
                (
                    "controller.super_twisting.alpha_p_bar_per_s2",
                    st.alpha_p_bar_per_s2,
                ),
                (
                    "controller.super_twisting.beta_p_bar_per_s3",
                    st.beta_p_bar_per_s3,
                ),
                (
                    "controller.super_twisting.alpha_m_rad_per_s3",
                    st.alpha_m_rad_per_s3,
                ),
                (
                    "controller.super_twisting.beta_m_rad_per_s4",
                    st.beta_m_rad_per_s4,
                ),
                ("controller.pi.kp_low", c.pi.kp_low),
                ("controller.pi.kp_high", c.pi.kp_high),
                ("controller.pi.ki_low_per_s", c.pi.ki_low_per_s),
                ("controller.pi.ki_high_per_s", c.pi.ki_high_per_s),
            ] {
                non_negative(key, v)?;
            }
            positive("controller.pi.corner_fraction", c.pi.corner_fraction)?;
            non_negative(
                "controller.pi.pressure_damping_per_bar",
                c.pi.pressure_damping_per_bar,
            )?;
            positive("controller.pi.damping_filter_s", c.pi.damping_filter_s)?;
            let g = &c.smc;
            positive("controller.smc.lambda_p_per_s", g.lambda_p_per_s)?;
            positive("controller.smc.lambda_m_per_s", g.lambda_m_per_s)?;
            non_negative("controller.smc.eta_p_bar_per_s2", g.eta_p_bar_per_s2)?;
            non_negative("controller.smc.eta_m_rad_per_s3", g.eta_m_rad_per_s3)?;
            positive(
                "controller.smc.time_constant_ratio_min",
                g.time_constant_ratio_min,
            )?;
            if g.time_constant_ratio_min > 1.0 {
                return Err(invalid(
                    "controller.smc.time_constant_ratio_min",
                    &g.time_constant_ratio_min,
                    "must be at most 1 (the nominal value is admitted)",
                ));
            }
            if !(g.time_constant_ratio_max.is_finite() && g.time_constant_ratio_max >= 1.0) {
                return Err(invalid(
                    "controller.smc.time_constant_ratio_max",
                    &g.time_constant_ratio_max,
                    "must be at least 1",
                ));
            }
            positive(
                "controller.smc.boundary_layer_p_bar_per_s",
                g.boundary_layer_p_bar_per_s,
            )?;
            positive(
                "controller.smc.boundary_layer_m_rad_per_s2",
                g.boundary_layer_m_rad_per_s2,
            )?;
            positive(
                "controller.smc.motor_gain_dp_min_bar",
                g.motor_gain_dp_min_bar,
            )?;
            for (key, v) in [
                ("controller.observer.s_b1_per_s", c.observer.s_b1_per_s),
                ("controller.observer.s_b2_per_s", c.observer.s_b2_per_s),
            ] {
                positive(key, v)?;
                if v * c.sample_time_s >= 1.0 {
                    return Err(invalid(key, &v, "times controller.sample_time_s must be below 1 (the discrete observer would be unstable)"));
                }
            }
            positive(
                "controller.speed_estimator.bandwidth_rad_s",
                c.speed_estimator.bandwidth_rad_s,
            )?;
            let pr = &c.pressure_reference;
            if !(pr.u_md >= self.plant.motor_min_displacement && pr.u_md <= 1.0) {
                return Err(invalid(
                    "controller.pressure_reference.u_md",
                    &pr.u_md,
                    "must lie within [plant.motor_min_displacement, 1]",
                ));
            }
            positive("controller.pressure_reference.dp_max_bar", pr.dp_max_bar)?;
            if pr.dp_max_bar > relief {
                return Err(invalid(
                    "controller.pressure_reference.dp_max_bar",
                    &pr.dp_max_bar,
                    "must not exceed plant.relief_pressure_bar",
                ));
            }
            non_negative(
                "controller.pressure_reference.torque_filter_s",
                pr.torque_filter_s,
            )?;
        }
        if !self.reference.initial_omega_rad_s.is_finite() {
            return Err(invalid(
                "reference.initial_omega_rad_s",
                &self.reference.initial_omega_rad_s,
                "must be finite",
            ));
        }
        let segs = self.reference.core_segments();
        if let Err(e) = SpeedTrajectory::new(self.reference.initial_omega_rad_s, &segs) {
            return Err(match e {
                TrajectoryError::EndsBeforeStart { index } => invalid(
                    &format!("reference.segments[{index}].to_s"),
                    &segs[index].to_s,
                    &format!("must be finite and after from_s = {}", segs[index].from_s),
                ),
                TrajectoryError::Overlaps { index } => invalid(
                    &format!("reference.segments[{index}].from_s"),
                    &segs[index].from_s,
                    &format!(
                        "starts before the previous segment ends at {}",
                        segs[index - 1].to_s
                    ),
                ),
                _ => invalid("reference.segments", &"…", "a target speed is not finite"),
            });
        }
        let i = &self.integrator;
        if i.substeps == 0 {
            return Err(invalid("integrator.substeps", &0, "must be at least 1"));
        }
        positive("integrator.rel_tol", i.rel_tol)?;
        positive("integrator.abs_tol_dp_bar", i.abs_tol_dp_bar)?;
        positive("integrator.abs_tol_omega_rad_s", i.abs_tol_omega_rad_s)?;
        let init = &self.initial;
        if !(init.alpha_p.is_finite() && (-1.0..=1.0).contains(&init.alpha_p)) {
            return Err(invalid(
                "initial.alpha_p",
                &init.alpha_p,
                "must lie within [-1, 1]",
            ));
        }
        let eps = self.truth_params().motor_min_displacement;
        if !(init.alpha_m.is_finite() && init.alpha_m >= eps && init.alpha_m <= 1.0) {
            return Err(invalid(
                "initial.alpha_m",
                &init.alpha_m,
                &format!("must lie within [{eps}, 1] (the motor's stops)"),
            ));
        }
        if !init.omega_rad_s.is_finite() {
            return Err(invalid(
                "initial.omega_rad_s",
                &init.omega_rad_s,
                "must be finite",
            ));
        }
        if !(init.dp_bar.is_finite() && init.dp_bar.abs() < relief) {
            return Err(invalid(
                "initial.dp_bar",
                &init.dp_bar,
                "must be finite and below plant.relief_pressure_bar",
            ));
        }
        Ok(())
    }
}
