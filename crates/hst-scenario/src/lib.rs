//! # hst-scenario
//!
//! Scenarios: every parameter and setting of a study, as TOML; the
//! vehicle's parameters in data-sheet units ([`vehicle`]) and a measured
//! cycle as a plan ([`cycle`]).
//!
//! A scenario file is layered on the defaults (the reference vehicle, the
//! paper's reference trajectory, no deviation, no noise), optionally on a
//! built-in scenario named by `base = "paper"` and on files or shipped gains
//! named by `include = [...]`, and then on overrides (dotted `key=value`, the
//! value parsed as TOML, a bare word as a string; the command line's
//! `--set`). Unknown keys are errors, and [`Scenario::validate`] checks every
//! value that physics or the loop constrains. `hst show NAME` prints the
//! resolved scenario with every key.
//!
//! One concern per file: the sections' schemas and their own rules
//! (`plant.rs`: `[truth]`, `[engine]`, `[[disturbance]]`; `sensors.rs`;
//! `controller.rs`; `reference.rs`; `simulation.rs`: `[integrator]`,
//! `[initial]`, `[metrics]`; `limits.rs`: `[limits]`, the size of a run),
//! the errors (`error.rs`), where the TOML comes from and how it is layered
//! (`source.rs`), the files it names, read once when it is built
//! (`files.rs`: a measured cycle, open-loop inputs), the format and the
//! migration of files of earlier releases (`format.rs`), the embedded tables
//! (`builtin.rs`), the conversion to the core's types and back
//! (`conversion.rs`), and the validation of the whole (`validate.rs`).

mod builtin;
mod controller;
mod conversion;
pub mod cycle;
mod error;
mod files;
mod format;
mod limits;
mod operator;
mod plant;
mod reference;
mod sensors;
mod simulation;
mod source;
mod tables;
mod validate;
pub mod vehicle;

pub use builtin::{builtin, named, tuned_gains, BUILTIN, TUNED_GAINS};
pub use controller::{
    Controller, ControllerKind, EstimatorKind, KalmanSettings, ObserverGains, PiGains,
    PressureReferenceSettings, SmcGains, SpeedEstimatorSettings, SpeedMethodKind,
    SuperTwistingGains, SupervisionSettings, SwitchingKind, TorqueFilterKind,
};
pub use error::ScenarioError;
pub use files::Plan;
pub use format::{defaults_of_format, FORMAT};
pub use limits::Limits;
pub use operator::{Operator, OperatorTables, OperatorView};
pub use plant::{Disturbance, Engine, EngineModel, TruthSettings};
pub use reference::{Reference, SegmentConfig, DEFAULT_CSV_SMOOTHING_S};
pub use sensors::{Fault, FaultKind, SensorName, Sensors};
pub use simulation::{Initial, Integrator, IntegratorMethod, MetricsSettings, MAX_SUBSTEPS};
pub use source::{ScenarioSource, MAX_INCLUDE_DEPTH, MAX_SCENARIO_LAYERS};
pub use tables::{table_value, InputTable, InputTables, NotLoaded};

use crate::vehicle::VehicleParams;
use serde::{Deserialize, Serialize};

/// A whole study: plant, truth deviations, sensors, controller, reference, integrator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The scenario format ([`FORMAT`]; a file without it is migrated from
    /// an earlier release's: `format.rs`).
    pub format: i64,
    /// One line saying what the scenario is for.
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Nominal parameters: the controller's model, and the truth before scaling.
    pub plant: VehicleParams,
    /// How the simulated truth deviates from the nominal parameters.
    pub truth: TruthSettings,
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
    /// The largest run it may ask for.
    pub limits: Limits,
    /// The operator's pedals and lever and the driving functions: with it,
    /// the reference is made online from them instead of `[reference]`'s
    /// segments.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator: Option<Operator>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            format: FORMAT,
            description: String::new(),
            duration_s: 10.0,
            plant: VehicleParams::default(),
            truth: TruthSettings::default(),
            engine: Engine::default(),
            disturbance: Vec::new(),
            fault: Vec::new(),
            sensors: Sensors::default(),
            controller: Controller::default(),
            reference: Reference::default(),
            integrator: Integrator::default(),
            initial: Initial::default(),
            metrics: MetricsSettings::default(),
            limits: Limits::default(),
            operator: None,
        }
    }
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
}

/// The value of a dotted key of a scenario (a number), if it exists.
pub fn value_of(scenario: &Scenario, key: &str) -> Option<f64> {
    let mut v = toml::Value::try_from(scenario).ok()?;
    for part in key.split('.') {
        v = v.get(part)?.clone();
    }
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}
