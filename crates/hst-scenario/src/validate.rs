//! [`Scenario::validate`]: each section's own rules (its `validate`), the
//! rules that relate sections, the core's rules of the controller
//! configuration, whose errors are translated to the scenario key
//! ([`Scenario::origin`]) instead of being checked here again, and the size
//! of the run against `[limits]`.

use crate::error::Check;
use crate::vehicle::VehicleParams;
use crate::{ControllerKind, Scenario, ScenarioError};
use hst_core::controller::ConfigError;

/// `[plant]`: every key ([`VehicleParams::check`]), and the relief setting
/// above the charge pressure.
fn validate_plant(plant: &VehicleParams, at: &Check) -> Result<(), ScenarioError> {
    plant
        .check()
        .map_err(|(k, v, why)| at.invalid(&format!("plant.{k}"), &v, why))?;
    if plant.charge_pressure_bar >= plant.relief_pressure_bar {
        return Err(at.invalid(
            "plant.charge_pressure_bar",
            &plant.charge_pressure_bar,
            "must be below relief_pressure_bar",
        ));
    }
    Ok(())
}

impl Scenario {
    /// Checks every value that physics or the loop constrains; the error
    /// names `source_name`, the key, the value as given and the reason.
    ///
    /// The controller's settings are checked by the core
    /// ([`hst_core::controller::ControllerConfig::validate`]) on the
    /// configuration of every closed-loop kind, whichever kind the scenario
    /// runs: every gain of `[controller]` is valid, so a kind switched by an
    /// override or a tuned-gains layer (`hst compare`, a campaign) cannot
    /// meet an invalid one later. Last, the size of the run is checked
    /// against `[limits]` (the samples, the plant evaluations).
    pub fn validate(&self, source_name: &str) -> Result<(), ScenarioError> {
        let at = Check::new(source_name);
        at.positive("duration_s", self.duration_s)?;
        let from = self.metrics.from_s;
        if !(from.is_finite() && from >= 0.0 && from < self.duration_s) {
            return Err(at.invalid("metrics.from_s", &from, "must lie within [0, duration_s)"));
        }
        validate_plant(&self.plant, &at)?;
        self.truth.validate(&self.plant, &at)?;
        for (i, d) in self.disturbance.iter().enumerate() {
            d.validate(i, self.engine.model, &at)?;
        }
        for (i, f) in self.fault.iter().enumerate() {
            f.validate(i, &at)?;
        }
        self.engine.validate(&at)?;
        self.sensors.validate(&at)?;
        self.controller.validate(&at)?;
        let c = &self.controller;
        if c.sample_time_s > self.duration_s {
            return Err(at.invalid(
                "controller.sample_time_s",
                &c.sample_time_s,
                "exceeds duration_s",
            ));
        }
        for kind in ControllerKind::CLOSED_LOOP {
            self.controller_config_for(kind)
                .validate()
                .map_err(|e| self.core_error(e, &at))?;
        }
        let relief = self.plant.relief_pressure_bar;
        let dp_max = c.pressure_reference.dp_max_bar;
        if dp_max > relief {
            return Err(at.invalid(
                "controller.pressure_reference.dp_max_bar",
                &dp_max,
                "must not exceed plant.relief_pressure_bar",
            ));
        }
        self.reference.validate(&at)?;
        if let Some(op) = &self.operator {
            op.validate(&at, &self.plant, &self.engine.full_load_torque)?;
            if c.kind == ControllerKind::OpenLoop {
                return Err(at.invalid(
                    "operator",
                    &"[...]",
                    "the driving functions need a closed-loop controller.kind",
                ));
            }
        }
        self.integrator.validate(&at)?;
        let init = &self.initial;
        init.validate(&at)?;
        let eps = self.truth_params().motor_min_displacement;
        if !(init.alpha_m.is_finite() && init.alpha_m >= eps && init.alpha_m <= 1.0) {
            return Err(at.invalid(
                "initial.alpha_m",
                &init.alpha_m,
                &format!("must lie within [{eps}, 1] (the motor's stops)"),
            ));
        }
        if !(init.dp_bar.is_finite() && init.dp_bar.abs() < relief) {
            return Err(at.invalid(
                "initial.dp_bar",
                &init.dp_bar,
                "must be finite and below plant.relief_pressure_bar",
            ));
        }
        self.validate_limits(&at)
    }

    /// The core's error as the scenario's: the key and value the field comes
    /// from, the requirement with any other field named by its key.
    fn core_error(&self, e: ConfigError, at: &Check) -> ScenarioError {
        let origin = self.origin(e.field);
        let requirement = e.requirement.describe(|f| self.origin(f).key);
        let reason = if origin.derived {
            format!("gives the controller's `{}`, which {requirement}", e.field)
        } else {
            requirement.to_string()
        };
        at.invalid(origin.key, &origin.value, &reason)
    }
}
