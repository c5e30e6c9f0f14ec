//! The sensors between the plant and the controller: `[sensors]` (noise,
//! encoder, seed) and `[[fault]]` (sensor faults), with their own rules.

use crate::error::Check;
use crate::ScenarioError;
use serde::{Deserialize, Serialize};

/// Sensors: a pressure sensor per line, an incremental encoder on the motor,
/// the pump (engine) speed as the engine's control unit sends it (steps of
/// its resolution, noise); tilt angles are measured as they are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sensors {
    /// Standard deviation of the Gaussian noise of each line-pressure sensor, bar.
    pub pressure_noise_std_bar: f64,
    /// Encoder resolution, counts per motor revolution.
    pub encoder_counts_per_rev: u32,
    /// Resolution of the pump-speed reading, rpm: the reading is rounded to
    /// a multiple of it (0: not quantised). The default 0.125 rpm is the
    /// resolution of the engine speed on CAN (SAE J1939, EEC1).
    pub pump_speed_resolution_rpm: f64,
    /// Standard deviation of the Gaussian noise of the pump-speed reading
    /// (before the rounding), rpm.
    pub pump_speed_noise_std_rpm: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            pressure_noise_std_bar: 0.0,
            encoder_counts_per_rev: 4096,
            pump_speed_resolution_rpm: 0.125,
            pump_speed_noise_std_rpm: 0.0,
            seed: 1,
        }
    }
}

impl Sensors {
    /// Noise standard deviations and the pump-speed resolution ≥ 0. (The
    /// encoder resolution is a rule of the core's configuration,
    /// [`hst_core::controller::ControllerConfig::validate`].)
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        at.non_negative(
            "sensors.pressure_noise_std_bar",
            self.pressure_noise_std_bar,
        )?;
        at.non_negative(
            "sensors.pump_speed_resolution_rpm",
            self.pump_speed_resolution_rpm,
        )?;
        at.non_negative(
            "sensors.pump_speed_noise_std_rpm",
            self.pump_speed_noise_std_rpm,
        )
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

impl Fault {
    /// `[[fault]]` entry `index`: a start at or after 0, a finite offset,
    /// and an offset only for `sensor-offset`.
    pub(super) fn validate(&self, index: usize, at: &Check) -> Result<(), ScenarioError> {
        at.non_negative(&format!("fault[{index}].at_s"), self.at_s)?;
        let key = format!("fault[{index}].offset");
        at.finite(&key, self.offset)?;
        if self.kind != FaultKind::SensorOffset && self.offset != 0.0 {
            return Err(at.invalid(&key, &self.offset, "belongs to kind = \"sensor-offset\""));
        }
        Ok(())
    }
}
