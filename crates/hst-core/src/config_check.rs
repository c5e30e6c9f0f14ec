//! The rules a [`ControllerConfig`] must meet ([`ControllerConfig::validate`]),
//! and [`ConfigError`]: the first field that breaks one, named by its path in
//! `ControllerConfig` ([`ConfigField`]), and the rule it breaks
//! ([`Requirement`]).
//!
//! The crates above translate the field into their own names (hst-sim: the
//! scenario key, in data-sheet units; hst-ffi: the field of `hst_config`)
//! instead of checking the same rules again. [`ConfigField`] and
//! [`Requirement`] are deliberately not `#[non_exhaustive]`: those
//! translations match exhaustively, so a new rule cannot go unnamed.

use crate::controller::{ControllerConfig, Law};
use crate::pi::PiConfig;
use crate::smc::{SmcConfig, Switching};
use core::fmt;

/// A checked field of [`ControllerConfig`], by its path there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigField {
    /// `nominal.pump_displacement_m3_per_rad`.
    NominalPumpDisplacement,
    /// `nominal.motor_displacement_m3_per_rad`.
    NominalMotorDisplacement,
    /// `nominal.capacitance_m3_per_pa`.
    NominalCapacitance,
    /// `nominal.inertia_kg_m2`.
    NominalInertia,
    /// `nominal.damping_nm_s_per_rad`.
    NominalDamping,
    /// `nominal.pump_time_constant_s`.
    NominalPumpTimeConstant,
    /// `nominal.motor_time_constant_s`.
    NominalMotorTimeConstant,
    /// `nominal.motor_min_displacement`.
    NominalMotorMinDisplacement,
    /// `sample_time_s`.
    SampleTime,
    /// `law.lambda_p_per_s` (sliding mode).
    LawLambdaP,
    /// `law.lambda_m_per_s` (sliding mode).
    LawLambdaM,
    /// `law.eta_p` (sliding mode).
    LawEtaP,
    /// `law.eta_m` (sliding mode).
    LawEtaM,
    /// `law.time_constant_ratio_min` (sliding mode).
    LawTimeConstantRatioMin,
    /// `law.time_constant_ratio_max` (sliding mode).
    LawTimeConstantRatioMax,
    /// `law.switching.phi_p`: Φ_P of the boundary layer or of super-twisting.
    LawSwitchingPhiP,
    /// `law.switching.phi_m`: Φ_M of the boundary layer or of super-twisting.
    LawSwitchingPhiM,
    /// `law.switching.alpha_p` (super-twisting).
    LawSwitchingAlphaP,
    /// `law.switching.beta_p` (super-twisting).
    LawSwitchingBetaP,
    /// `law.switching.alpha_m` (super-twisting).
    LawSwitchingAlphaM,
    /// `law.switching.beta_m` (super-twisting).
    LawSwitchingBetaM,
    /// `law.motor_gain_dp_min_pa` (sliding mode).
    LawMotorGainDpMin,
    /// `law.kp_low` (scheduled PI).
    LawKpLow,
    /// `law.kp_high` (scheduled PI).
    LawKpHigh,
    /// `law.ki_low_per_s` (scheduled PI).
    LawKiLow,
    /// `law.ki_high_per_s` (scheduled PI).
    LawKiHigh,
    /// `law.corner_fraction` (scheduled PI).
    LawCornerFraction,
    /// `law.pressure_damping_per_pa` (scheduled PI).
    LawPressureDamping,
    /// `law.damping_filter_s` (scheduled PI).
    LawDampingFilter,
    /// `observer_s_b1_per_s`.
    ObserverSB1,
    /// `observer_s_b2_per_s`.
    ObserverSB2,
    /// `encoder_counts_per_rev`.
    EncoderCountsPerRev,
    /// `speed_estimator_bandwidth_rad_s`.
    SpeedEstimatorBandwidth,
    /// `u_md`.
    UMd,
    /// `dp_ref_max_pa`.
    DpRefMax,
    /// `reference_torque_filter_s`.
    ReferenceTorqueFilter,
    /// `supervision.pressure_min_pa`.
    SupervisionPressureMin,
    /// `supervision.pressure_max_pa`.
    SupervisionPressureMax,
    /// `supervision.low_line_tolerance_pa`.
    SupervisionLowLineTolerance,
    /// `supervision.angle_tolerance`.
    SupervisionAngleTolerance,
    /// `supervision.pump_speed_max_rad_s`.
    SupervisionPumpSpeedMax,
    /// `supervision.encoder_max_step`.
    SupervisionEncoderMaxStep,
    /// `supervision.frozen_time_s`.
    SupervisionFrozenTime,
    /// `supervision.ramp_to_neutral_s`.
    SupervisionRampToNeutral,
    /// `supervision.leakage_max_m3_s`.
    SupervisionLeakageMax,
    /// `supervision.disturbance_torque_max_nm`.
    SupervisionDisturbanceTorqueMax,
}

impl ConfigField {
    /// The field's path in [`ControllerConfig`], e.g. `law.lambda_p_per_s`.
    pub fn path(self) -> &'static str {
        match self {
            Self::NominalPumpDisplacement => "nominal.pump_displacement_m3_per_rad",
            Self::NominalMotorDisplacement => "nominal.motor_displacement_m3_per_rad",
            Self::NominalCapacitance => "nominal.capacitance_m3_per_pa",
            Self::NominalInertia => "nominal.inertia_kg_m2",
            Self::NominalDamping => "nominal.damping_nm_s_per_rad",
            Self::NominalPumpTimeConstant => "nominal.pump_time_constant_s",
            Self::NominalMotorTimeConstant => "nominal.motor_time_constant_s",
            Self::NominalMotorMinDisplacement => "nominal.motor_min_displacement",
            Self::SampleTime => "sample_time_s",
            Self::LawLambdaP => "law.lambda_p_per_s",
            Self::LawLambdaM => "law.lambda_m_per_s",
            Self::LawEtaP => "law.eta_p",
            Self::LawEtaM => "law.eta_m",
            Self::LawTimeConstantRatioMin => "law.time_constant_ratio_min",
            Self::LawTimeConstantRatioMax => "law.time_constant_ratio_max",
            Self::LawSwitchingPhiP => "law.switching.phi_p",
            Self::LawSwitchingPhiM => "law.switching.phi_m",
            Self::LawSwitchingAlphaP => "law.switching.alpha_p",
            Self::LawSwitchingBetaP => "law.switching.beta_p",
            Self::LawSwitchingAlphaM => "law.switching.alpha_m",
            Self::LawSwitchingBetaM => "law.switching.beta_m",
            Self::LawMotorGainDpMin => "law.motor_gain_dp_min_pa",
            Self::LawKpLow => "law.kp_low",
            Self::LawKpHigh => "law.kp_high",
            Self::LawKiLow => "law.ki_low_per_s",
            Self::LawKiHigh => "law.ki_high_per_s",
            Self::LawCornerFraction => "law.corner_fraction",
            Self::LawPressureDamping => "law.pressure_damping_per_pa",
            Self::LawDampingFilter => "law.damping_filter_s",
            Self::ObserverSB1 => "observer_s_b1_per_s",
            Self::ObserverSB2 => "observer_s_b2_per_s",
            Self::EncoderCountsPerRev => "encoder_counts_per_rev",
            Self::SpeedEstimatorBandwidth => "speed_estimator_bandwidth_rad_s",
            Self::UMd => "u_md",
            Self::DpRefMax => "dp_ref_max_pa",
            Self::ReferenceTorqueFilter => "reference_torque_filter_s",
            Self::SupervisionPressureMin => "supervision.pressure_min_pa",
            Self::SupervisionPressureMax => "supervision.pressure_max_pa",
            Self::SupervisionLowLineTolerance => "supervision.low_line_tolerance_pa",
            Self::SupervisionAngleTolerance => "supervision.angle_tolerance",
            Self::SupervisionPumpSpeedMax => "supervision.pump_speed_max_rad_s",
            Self::SupervisionEncoderMaxStep => "supervision.encoder_max_step",
            Self::SupervisionFrozenTime => "supervision.frozen_time_s",
            Self::SupervisionRampToNeutral => "supervision.ramp_to_neutral_s",
            Self::SupervisionLeakageMax => "supervision.leakage_max_m3_s",
            Self::SupervisionDisturbanceTorqueMax => "supervision.disturbance_torque_max_nm",
        }
    }
}

impl fmt::Display for ConfigField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.path())
    }
}

/// The rule a field breaks. Rules that involve a second field name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// A count of at least 1.
    NonZero,
    /// Finite.
    Finite,
    /// In the open interval (0, 1).
    BetweenZeroAndOne,
    /// At most 1.
    AtMostOne,
    /// Finite and ≥ 1.
    AtLeastOne,
    /// The value times the named field is below 1: the forward-Euler
    /// discretisation of the observer (eq. 42) is stable only for s_B T_s < 1.
    TimesBelowOne(ConfigField),
    /// Within [the named field, 1].
    WithinFieldToOne(ConfigField),
    /// Finite and above the named field.
    Above(ConfigField),
}

impl Requirement {
    /// The requirement in words, naming the other field it involves (if any)
    /// by `name`: a crate above passes its own names for the fields.
    pub fn describe<N: Fn(ConfigField) -> &'static str>(self, name: N) -> Described<N> {
        Described {
            requirement: self,
            name,
        }
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.describe(ConfigField::path).fmt(f)
    }
}

/// A [`Requirement`] in words with the other field named by the caller
/// ([`Requirement::describe`]).
pub struct Described<N> {
    requirement: Requirement,
    name: N,
}

impl<N: Fn(ConfigField) -> &'static str> fmt::Display for Described<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.requirement {
            Requirement::Positive => f.write_str("must be a finite number greater than 0"),
            Requirement::NonNegative => f.write_str("must be a finite number of at least 0"),
            Requirement::NonZero => f.write_str("must be at least 1"),
            Requirement::Finite => f.write_str("must be finite"),
            Requirement::BetweenZeroAndOne => f.write_str("must lie strictly between 0 and 1"),
            Requirement::AtMostOne => {
                f.write_str("must be at most 1 (the nominal value is admitted)")
            }
            Requirement::AtLeastOne => f.write_str("must be at least 1"),
            Requirement::TimesBelowOne(other) => write!(
                f,
                "times {} must be below 1 (the discrete observer would be unstable)",
                (self.name)(other)
            ),
            Requirement::WithinFieldToOne(other) => {
                write!(f, "must lie within [{}, 1]", (self.name)(other))
            }
            Requirement::Above(other) => {
                write!(f, "must be finite and above {}", (self.name)(other))
            }
        }
    }
}

/// Why a configuration cannot make a controller: the first field that breaks
/// a rule, and the rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The field.
    pub field: ConfigField,
    /// What it must be.
    pub requirement: Requirement,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` {}", self.field.path(), self.requirement)
    }
}

impl core::error::Error for ConfigError {}

/// `Ok` if `ok`, else the error of `field` breaking `requirement`.
fn rule(ok: bool, field: ConfigField, requirement: Requirement) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError { field, requirement })
    }
}

fn positive(x: f64, field: ConfigField) -> Result<(), ConfigError> {
    rule(x.is_finite() && x > 0.0, field, Requirement::Positive)
}

fn non_negative(x: f64, field: ConfigField) -> Result<(), ConfigError> {
    rule(x.is_finite() && x >= 0.0, field, Requirement::NonNegative)
}

impl SmcConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        use ConfigField as F;
        positive(self.lambda_p_per_s, F::LawLambdaP)?;
        positive(self.lambda_m_per_s, F::LawLambdaM)?;
        non_negative(self.eta_p, F::LawEtaP)?;
        non_negative(self.eta_m, F::LawEtaM)?;
        positive(self.time_constant_ratio_min, F::LawTimeConstantRatioMin)?;
        rule(
            self.time_constant_ratio_min <= 1.0,
            F::LawTimeConstantRatioMin,
            Requirement::AtMostOne,
        )?;
        rule(
            self.time_constant_ratio_max.is_finite() && self.time_constant_ratio_max >= 1.0,
            F::LawTimeConstantRatioMax,
            Requirement::AtLeastOne,
        )?;
        match self.switching {
            Switching::BoundaryLayer { phi_p, phi_m } => {
                positive(phi_p, F::LawSwitchingPhiP)?;
                positive(phi_m, F::LawSwitchingPhiM)?;
            }
            Switching::SuperTwisting(st) => {
                positive(st.phi_p, F::LawSwitchingPhiP)?;
                positive(st.phi_m, F::LawSwitchingPhiM)?;
                non_negative(st.alpha_p, F::LawSwitchingAlphaP)?;
                non_negative(st.beta_p, F::LawSwitchingBetaP)?;
                non_negative(st.alpha_m, F::LawSwitchingAlphaM)?;
                non_negative(st.beta_m, F::LawSwitchingBetaM)?;
            }
            Switching::Sign | Switching::Off => {}
        }
        positive(self.motor_gain_dp_min_pa, F::LawMotorGainDpMin)
    }
}

impl PiConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        use ConfigField as F;
        non_negative(self.kp_low, F::LawKpLow)?;
        non_negative(self.kp_high, F::LawKpHigh)?;
        non_negative(self.ki_low_per_s, F::LawKiLow)?;
        non_negative(self.ki_high_per_s, F::LawKiHigh)?;
        non_negative(self.pressure_damping_per_pa, F::LawPressureDamping)?;
        positive(self.damping_filter_s, F::LawDampingFilter)?;
        positive(self.corner_fraction, F::LawCornerFraction)
    }
}

impl ControllerConfig {
    /// Checks every field; the error names the first bad one and its rule.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigField as F;
        let n = &self.nominal;
        positive(n.pump_displacement_m3_per_rad, F::NominalPumpDisplacement)?;
        positive(n.motor_displacement_m3_per_rad, F::NominalMotorDisplacement)?;
        positive(n.capacitance_m3_per_pa, F::NominalCapacitance)?;
        positive(n.inertia_kg_m2, F::NominalInertia)?;
        non_negative(n.damping_nm_s_per_rad, F::NominalDamping)?;
        positive(n.pump_time_constant_s, F::NominalPumpTimeConstant)?;
        positive(n.motor_time_constant_s, F::NominalMotorTimeConstant)?;
        rule(
            n.motor_min_displacement > 0.0 && n.motor_min_displacement < 1.0,
            F::NominalMotorMinDisplacement,
            Requirement::BetweenZeroAndOne,
        )?;
        positive(self.sample_time_s, F::SampleTime)?;
        match &self.law {
            Law::SlidingMode(smc) => smc.validate()?,
            Law::PiScheduled(pi) => pi.validate()?,
        }
        for (s_b, field) in [
            (self.observer_s_b1_per_s, F::ObserverSB1),
            (self.observer_s_b2_per_s, F::ObserverSB2),
        ] {
            positive(s_b, field)?;
            rule(
                s_b * self.sample_time_s < 1.0,
                field,
                Requirement::TimesBelowOne(F::SampleTime),
            )?;
        }
        rule(
            self.encoder_counts_per_rev != 0,
            F::EncoderCountsPerRev,
            Requirement::NonZero,
        )?;
        positive(
            self.speed_estimator_bandwidth_rad_s,
            F::SpeedEstimatorBandwidth,
        )?;
        // ε_M > 0 is checked above, so u_Md > 0 too
        rule(
            self.u_md >= n.motor_min_displacement && self.u_md <= 1.0,
            F::UMd,
            Requirement::WithinFieldToOne(F::NominalMotorMinDisplacement),
        )?;
        positive(self.dp_ref_max_pa, F::DpRefMax)?;
        non_negative(self.reference_torque_filter_s, F::ReferenceTorqueFilter)?;
        let sv = &self.supervision;
        rule(
            sv.pressure_min_pa.is_finite(),
            F::SupervisionPressureMin,
            Requirement::Finite,
        )?;
        rule(
            sv.pressure_max_pa.is_finite() && sv.pressure_max_pa > sv.pressure_min_pa,
            F::SupervisionPressureMax,
            Requirement::Above(F::SupervisionPressureMin),
        )?;
        positive(sv.low_line_tolerance_pa, F::SupervisionLowLineTolerance)?;
        non_negative(sv.angle_tolerance, F::SupervisionAngleTolerance)?;
        positive(sv.pump_speed_max_rad_s, F::SupervisionPumpSpeedMax)?;
        positive(sv.frozen_time_s, F::SupervisionFrozenTime)?;
        non_negative(sv.ramp_to_neutral_s, F::SupervisionRampToNeutral)?;
        rule(
            sv.encoder_max_step != 0,
            F::SupervisionEncoderMaxStep,
            Requirement::NonZero,
        )?;
        positive(sv.leakage_max_m3_s, F::SupervisionLeakageMax)?;
        positive(
            sv.disturbance_torque_max_nm,
            F::SupervisionDisturbanceTorqueMax,
        )
    }
}
