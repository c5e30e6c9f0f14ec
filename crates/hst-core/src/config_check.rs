//! The rules a [`ControllerConfig`] must meet ([`ControllerConfig::validate`]),
//! and [`ConfigError`]: the first field that breaks one, named by its path in
//! `ControllerConfig` ([`ConfigField`]), and the rule it breaks
//! ([`Requirement`]).
//!
//! # Ranges
//!
//! Every numeric field has a range of physically meaningful values
//! ([`ConfigField::range`], SI), wide enough for every real machine: pumps
//! and motors from 0.06 cm³/rev to 600 L/rev, vehicles from 100 kg to 100 t
//! and more, sample times from 10 µs to 100 ms. The rates and gains of the
//! law are bounded by what a sampled loop can express at all: with line
//! pressures below p_max = 10⁸ Pa (1000 bar, twice the rating of the
//! strongest hydrostatic components), shaft speeds below ω_max = 10⁴ rad/s
//! (95 000 rpm) and samples no shorter than T_min = 10 µs, s_P cannot exceed
//! p_max/T_min = 10¹³ Pa/s, its rate p_max/T_min² = 10¹⁸ Pa/s², and so on;
//! the speed loop likewise with ω_max. Within these ranges every
//! intermediate of [`crate::controller::DriveController::step`] stays far
//! from the limits of f64 (which the step checks nevertheless: a non-finite
//! intermediate latches a fault, [`crate::supervisor::sensor::MODEL`]).
//!
//! | field | range (SI) | why |
//! |---|---|---|
//! | Ṽ_P, Ṽ_M (`*_displacement_m3_per_rad`) | [10⁻⁸, 0.1] m³/rad | 0.06 cm³/rev … 630 L/rev (the largest radial-piston motors) |
//! | C_H (`capacitance_m3_per_pa`) | [10⁻¹⁵, 10⁻⁶] m³/Pa | V/β from 1 mL of stiff oil to 1 m³ of aerated oil |
//! | k_IL, k_ELA, k_ELB (`*_leakage_*`) | [0, 10⁻⁹] m³/(s·Pa) | up to 6000 L/min at 1000 bar |
//! | p_c (`charge_pressure_pa`, also supervision's) | [0, 10⁷] Pa | 0 … 100 bar |
//! | T̂_uP, T̂_uM (`*_time_constant_s`) | [10⁻⁴, 10] s | direct proportional valve … slow servo |
//! | ε_M (`motor_min_displacement`, also supervision's) | [10⁻³, 0.999] | a motor that can destroke, not a fixed one |
//! | J_V (`inertia_kg_m2`) | [10⁻⁵, 10⁶] kg·m² | a bare small motor … 100 t and more through a low ratio |
//! | d_V (`damping_nm_s_per_rad`) | [0, 10⁶] N·m·s/rad | |
//! | τ_Mf, τ_gf (`*_friction_nm`) | [0, 10⁷] N·m | beyond the largest motor's torque |
//! | i_g (`gearbox_ratio`) | [0.01, 1000] | |
//! | ε (`friction_smoothing_rad_s`) | [10⁻⁶, 1000] rad/s | |
//! | τ_L (`load_torque_nm`) | [−10⁷, 10⁷] N·m | (a load may drive) |
//! | T_s (`sample_time_s`) | [10⁻⁵, 0.1] s | 100 kHz … 10 Hz |
//! | λ_P, λ_M | [10⁻³, 10⁵] 1/s | up to 1/T_min |
//! | η_P, a_P (super-twisting) | [0, 10¹⁸] Pa/s² | p_max/T_min² |
//! | b_P | [0, 10²³] Pa/s³ | p_max/T_min³ |
//! | Φ_P | [10⁻³, 10¹³] Pa/s | p_max/T_min |
//! | η_M, a_M | [0, 10¹⁴] rad/s³ | ω_max/T_min² |
//! | b_M | [0, 10¹⁹] rad/s⁴ | ω_max/T_min³ |
//! | Φ_M | [10⁻⁶, 10⁹] rad/s² | ω_max/T_min |
//! | ρ_min, ρ_max (`time_constant_ratio_*`) | [0.01, 1], [1, 100] | an actuator 100× off its data sheet is not a known one |
//! | Δp_min (`motor_gain_dp_min_pa`) | [1, 10⁷] Pa | |
//! | PI K_p, K_i | [0, 10⁴], [0, 10⁴] 1/s | |
//! | PI corner fraction | [0.01, 10] | |
//! | PI K_d (`pressure_damping_per_pa`) | [0, 10⁻³] 1/Pa | a full stroke per 10 Pa |
//! | PI T_d (`damping_filter_s`) | [10⁻⁴, 1000] s | |
//! | s_B1, s_B2 | [10⁻³, 10⁵] 1/s, and s_B T_s < 1 | |
//! | encoder counts per rev | [1, 10⁸] | beyond 26-bit absolute encoders |
//! | ω_b, ω_f (estimator bandwidths) | [0.01, 10⁵] rad/s | |
//! | u_Md | [10⁻³, 1], and ≥ ε_M | |
//! | Δp_d,max (`dp_ref_max_pa`) | [10⁴, 10⁸] Pa | 0.1 … 1000 bar |
//! | reference torque filter | [0, 100] s | |
//! | Kalman σ_p (`pressure_noise_std_pa`) | [1, 10⁷] Pa | |
//! | Kalman √S_q, √S_k | [0, 10] m³/s/√s, [0, 10⁻⁹] m³/(s·Pa)/√s | |
//! | Kalman √S_τ, √S_r | [0, 10⁸] N·m/√s, [0, 10¹⁰] N·m/s/√s | |
//! | Kalman jump threshold h | [1, 10¹²] | 10¹²: never |
//! | supervision p_min, p_max | [−10⁶, 10⁸] Pa, and p_max > p_min | |
//! | low-line tolerance | [1, 10⁸] Pa | |
//! | angle tolerance | [0, 1] | |
//! | ω_P,max (`pump_speed_max_rad_s`) | [1, 10⁴] rad/s | |
//! | encoder step (counts per sample) | [1, 10⁹] | within an i32 counter's difference |
//! | frozen time | [10⁻⁴, 10⁶] s | |
//! | ramp to neutral | [0, 1000] s | |
//! | q̂_U,max (`leakage_max_m3_s`) | [10⁻⁹, 10] m³/s | |
//! | τ̂_U,max (`disturbance_torque_max_nm`) | [10⁻³, 10⁸] N·m | |
//!
//! A field that must also be > 0 or ≥ 0 is checked for that first (so that
//! the C interface keeps its error codes); then its range.
//!
//! The crates above translate the field into their own names (hst-sim: the
//! scenario key, in data-sheet units; hst-ffi: the field of `hst_config`)
//! instead of checking the same rules again. [`ConfigField`] and
//! [`Requirement`] are deliberately not `#[non_exhaustive]`: those
//! translations match exhaustively, so a new rule cannot go unnamed.

use crate::config::{ControllerConfig, Estimator, Law};
use crate::pi::PiConfig;
use crate::smc::{SmcConfig, Switching};
use core::fmt;

/// Declares [`ConfigField`] with its variants' paths and [`ConfigField::ALL`]:
/// one list, so that none can be left out of either.
macro_rules! config_fields {
    ($($(#[$doc:meta])* $variant:ident => $path:literal,)*) => {
        /// A checked field of [`ControllerConfig`], by its path there.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum ConfigField {
            $($(#[$doc])* $variant,)*
        }

        impl ConfigField {
            /// Every field.
            pub const ALL: &'static [ConfigField] = &[$(Self::$variant,)*];

            /// The field's path in [`ControllerConfig`], e.g. `law.lambda_p_per_s`.
            pub fn path(self) -> &'static str {
                match self {
                    $(Self::$variant => $path,)*
                }
            }
        }
    };
}

config_fields! {
    /// `nominal.pump_displacement_m3_per_rad`.
    NominalPumpDisplacement => "nominal.pump_displacement_m3_per_rad",
    /// `nominal.motor_displacement_m3_per_rad`.
    NominalMotorDisplacement => "nominal.motor_displacement_m3_per_rad",
    /// `nominal.capacitance_m3_per_pa`.
    NominalCapacitance => "nominal.capacitance_m3_per_pa",
    /// `nominal.internal_leakage_m3_per_s_pa`.
    NominalInternalLeakage => "nominal.internal_leakage_m3_per_s_pa",
    /// `nominal.external_leakage_a_m3_per_s_pa`.
    NominalExternalLeakageA => "nominal.external_leakage_a_m3_per_s_pa",
    /// `nominal.external_leakage_b_m3_per_s_pa`.
    NominalExternalLeakageB => "nominal.external_leakage_b_m3_per_s_pa",
    /// `nominal.charge_pressure_pa`.
    NominalChargePressure => "nominal.charge_pressure_pa",
    /// `nominal.inertia_kg_m2`.
    NominalInertia => "nominal.inertia_kg_m2",
    /// `nominal.damping_nm_s_per_rad`.
    NominalDamping => "nominal.damping_nm_s_per_rad",
    /// `nominal.pump_time_constant_s`.
    NominalPumpTimeConstant => "nominal.pump_time_constant_s",
    /// `nominal.motor_time_constant_s`.
    NominalMotorTimeConstant => "nominal.motor_time_constant_s",
    /// `nominal.motor_min_displacement`.
    NominalMotorMinDisplacement => "nominal.motor_min_displacement",
    /// `nominal.motor_friction_nm`.
    NominalMotorFriction => "nominal.motor_friction_nm",
    /// `nominal.gearbox_friction_nm`.
    NominalGearboxFriction => "nominal.gearbox_friction_nm",
    /// `nominal.gearbox_ratio`.
    NominalGearboxRatio => "nominal.gearbox_ratio",
    /// `nominal.friction_smoothing_rad_s`.
    NominalFrictionSmoothing => "nominal.friction_smoothing_rad_s",
    /// `nominal.load_torque_nm`.
    NominalLoadTorque => "nominal.load_torque_nm",
    /// `sample_time_s`.
    SampleTime => "sample_time_s",
    /// `law.lambda_p_per_s` (sliding mode).
    LawLambdaP => "law.lambda_p_per_s",
    /// `law.lambda_m_per_s` (sliding mode).
    LawLambdaM => "law.lambda_m_per_s",
    /// `law.eta_p` (sliding mode).
    LawEtaP => "law.eta_p",
    /// `law.eta_m` (sliding mode).
    LawEtaM => "law.eta_m",
    /// `law.time_constant_ratio_min` (sliding mode).
    LawTimeConstantRatioMin => "law.time_constant_ratio_min",
    /// `law.time_constant_ratio_max` (sliding mode).
    LawTimeConstantRatioMax => "law.time_constant_ratio_max",
    /// `law.switching.phi_p`: Φ_P of the boundary layer or of super-twisting.
    LawSwitchingPhiP => "law.switching.phi_p",
    /// `law.switching.phi_m`: Φ_M of the boundary layer or of super-twisting.
    LawSwitchingPhiM => "law.switching.phi_m",
    /// `law.switching.alpha_p` (super-twisting).
    LawSwitchingAlphaP => "law.switching.alpha_p",
    /// `law.switching.beta_p` (super-twisting).
    LawSwitchingBetaP => "law.switching.beta_p",
    /// `law.switching.alpha_m` (super-twisting).
    LawSwitchingAlphaM => "law.switching.alpha_m",
    /// `law.switching.beta_m` (super-twisting).
    LawSwitchingBetaM => "law.switching.beta_m",
    /// `law.motor_gain_dp_min_pa` (sliding mode).
    LawMotorGainDpMin => "law.motor_gain_dp_min_pa",
    /// `law.kp_low` (scheduled PI).
    LawKpLow => "law.kp_low",
    /// `law.kp_high` (scheduled PI).
    LawKpHigh => "law.kp_high",
    /// `law.ki_low_per_s` (scheduled PI).
    LawKiLow => "law.ki_low_per_s",
    /// `law.ki_high_per_s` (scheduled PI).
    LawKiHigh => "law.ki_high_per_s",
    /// `law.corner_fraction` (scheduled PI).
    LawCornerFraction => "law.corner_fraction",
    /// `law.pressure_damping_per_pa` (scheduled PI).
    LawPressureDamping => "law.pressure_damping_per_pa",
    /// `law.damping_filter_s` (scheduled PI).
    LawDampingFilter => "law.damping_filter_s",
    /// `observer_s_b1_per_s`.
    ObserverSB1 => "observer_s_b1_per_s",
    /// `observer_s_b2_per_s`.
    ObserverSB2 => "observer_s_b2_per_s",
    /// `encoder_counts_per_rev`.
    EncoderCountsPerRev => "encoder_counts_per_rev",
    /// `speed_estimator_bandwidth_rad_s`.
    SpeedEstimatorBandwidth => "speed_estimator_bandwidth_rad_s",
    /// `pump_speed_estimator_bandwidth_rad_s`.
    PumpSpeedEstimatorBandwidth => "pump_speed_estimator_bandwidth_rad_s",
    /// `u_md`.
    UMd => "u_md",
    /// `dp_ref_max_pa`.
    DpRefMax => "dp_ref_max_pa",
    /// `reference_torque_filter_s`.
    ReferenceTorqueFilter => "reference_torque_filter_s",
    /// `estimator.pressure_noise_std_pa` (Kalman).
    KalmanPressureNoise => "estimator.pressure_noise_std_pa",
    /// `estimator.leakage_walk_m3_s_per_sqrt_s` (Kalman).
    KalmanLeakageWalk => "estimator.leakage_walk_m3_s_per_sqrt_s",
    /// `estimator.leakage_coefficient_walk_m3_s_pa_per_sqrt_s` (Kalman).
    KalmanLeakageCoefficientWalk => "estimator.leakage_coefficient_walk_m3_s_pa_per_sqrt_s",
    /// `estimator.torque_walk_nm_per_sqrt_s` (Kalman).
    KalmanTorqueWalk => "estimator.torque_walk_nm_per_sqrt_s",
    /// `estimator.torque_rate_walk_nm_s_per_sqrt_s` (Kalman).
    KalmanTorqueRateWalk => "estimator.torque_rate_walk_nm_s_per_sqrt_s",
    /// `estimator.leakage_jump_threshold` (Kalman).
    KalmanLeakageJumpThreshold => "estimator.leakage_jump_threshold",
    /// `supervision.pressure_min_pa`.
    SupervisionPressureMin => "supervision.pressure_min_pa",
    /// `supervision.pressure_max_pa`.
    SupervisionPressureMax => "supervision.pressure_max_pa",
    /// `supervision.charge_pressure_pa`.
    SupervisionChargePressure => "supervision.charge_pressure_pa",
    /// `supervision.low_line_tolerance_pa`.
    SupervisionLowLineTolerance => "supervision.low_line_tolerance_pa",
    /// `supervision.angle_tolerance`.
    SupervisionAngleTolerance => "supervision.angle_tolerance",
    /// `supervision.motor_min_displacement`.
    SupervisionMotorMinDisplacement => "supervision.motor_min_displacement",
    /// `supervision.pump_speed_max_rad_s`.
    SupervisionPumpSpeedMax => "supervision.pump_speed_max_rad_s",
    /// `supervision.encoder_max_step`.
    SupervisionEncoderMaxStep => "supervision.encoder_max_step",
    /// `supervision.frozen_time_s`.
    SupervisionFrozenTime => "supervision.frozen_time_s",
    /// `supervision.ramp_to_neutral_s`.
    SupervisionRampToNeutral => "supervision.ramp_to_neutral_s",
    /// `supervision.leakage_max_m3_s`.
    SupervisionLeakageMax => "supervision.leakage_max_m3_s",
    /// `supervision.disturbance_torque_max_nm`.
    SupervisionDisturbanceTorqueMax => "supervision.disturbance_torque_max_nm",
}

/// A closed interval of physically meaningful values of a field, in its SI
/// unit (module docs: the table and the reasons).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The smallest admitted value.
    pub min: f64,
    /// The largest admitted value.
    pub max: f64,
    /// The SI unit of the bounds ("" for a number without unit).
    pub unit: &'static str,
}

impl Range {
    const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    /// Whether `x` lies within the range (NaN does not).
    pub fn contains(&self, x: f64) -> bool {
        x >= self.min && x <= self.max
    }
}

/// A bound as people write it: plain from 10⁻³ to below 10⁴, else with an exponent.
fn bound(x: f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    let a = crate::math::abs(x);
    if x == 0.0 || (1e-3..1e4).contains(&a) {
        write!(f, "{x}")
    } else {
        write!(f, "{x:e}")
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("[")?;
        bound(self.min, f)?;
        f.write_str(", ")?;
        bound(self.max, f)?;
        f.write_str("]")?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

impl ConfigField {
    /// The field's range of physically meaningful values, SI (module docs).
    pub fn range(self) -> Range {
        // p_max = 1e8 Pa, ω_max = 1e4 rad/s, T_min = 1e-5 s (module docs)
        const DISPLACEMENT: Range = Range::new(1e-8, 0.1, "m³/rad");
        const LEAKAGE: Range = Range::new(0.0, 1e-9, "m³/(s·Pa)");
        const CHARGE: Range = Range::new(0.0, 1e7, "Pa");
        const TIME_CONSTANT: Range = Range::new(1e-4, 10.0, "s");
        const MOTOR_MIN: Range = Range::new(1e-3, 0.999, "");
        const TORQUE: Range = Range::new(0.0, 1e7, "N·m");
        const LAMBDA: Range = Range::new(1e-3, 1e5, "1/s");
        const RATE_P: Range = Range::new(0.0, 1e18, "Pa/s²"); // p_max/T_min²
        const RATE_M: Range = Range::new(0.0, 1e14, "rad/s³"); // ω_max/T_min²
        const PI_GAIN: Range = Range::new(0.0, 1e4, "");
        const PI_INTEGRAL: Range = Range::new(0.0, 1e4, "1/s");
        const DECAY: Range = Range::new(1e-3, 1e5, "1/s");
        const BANDWIDTH: Range = Range::new(1e-2, 1e5, "rad/s");
        const PRESSURE: Range = Range::new(-1e6, 1e8, "Pa");
        use ConfigField as F;
        match self {
            F::NominalPumpDisplacement | F::NominalMotorDisplacement => DISPLACEMENT,
            F::NominalCapacitance => Range::new(1e-15, 1e-6, "m³/Pa"),
            F::NominalInternalLeakage | F::NominalExternalLeakageA | F::NominalExternalLeakageB => {
                LEAKAGE
            }
            F::NominalChargePressure | F::SupervisionChargePressure => CHARGE,
            F::NominalPumpTimeConstant | F::NominalMotorTimeConstant => TIME_CONSTANT,
            F::NominalMotorMinDisplacement | F::SupervisionMotorMinDisplacement => MOTOR_MIN,
            F::NominalInertia => Range::new(1e-5, 1e6, "kg·m²"),
            F::NominalDamping => Range::new(0.0, 1e6, "N·m·s/rad"),
            F::NominalMotorFriction | F::NominalGearboxFriction => TORQUE,
            F::NominalGearboxRatio => Range::new(1e-2, 1e3, ""),
            F::NominalFrictionSmoothing => Range::new(1e-6, 1e3, "rad/s"),
            F::NominalLoadTorque => Range::new(-1e7, 1e7, "N·m"),
            F::SampleTime => Range::new(1e-5, 0.1, "s"),
            F::LawLambdaP | F::LawLambdaM => LAMBDA,
            F::LawEtaP | F::LawSwitchingAlphaP => RATE_P,
            F::LawEtaM | F::LawSwitchingAlphaM => RATE_M,
            F::LawTimeConstantRatioMin => Range::new(0.01, 1.0, ""),
            F::LawTimeConstantRatioMax => Range::new(1.0, 100.0, ""),
            F::LawSwitchingPhiP => Range::new(1e-3, 1e13, "Pa/s"), // p_max/T_min
            F::LawSwitchingPhiM => Range::new(1e-6, 1e9, "rad/s²"), // ω_max/T_min
            F::LawSwitchingBetaP => Range::new(0.0, 1e23, "Pa/s³"), // p_max/T_min³
            F::LawSwitchingBetaM => Range::new(0.0, 1e19, "rad/s⁴"), // ω_max/T_min³
            F::LawMotorGainDpMin => Range::new(1.0, 1e7, "Pa"),
            F::LawKpLow | F::LawKpHigh => PI_GAIN,
            F::LawKiLow | F::LawKiHigh => PI_INTEGRAL,
            F::LawCornerFraction => Range::new(1e-2, 10.0, ""),
            F::LawPressureDamping => Range::new(0.0, 1e-3, "1/Pa"),
            F::LawDampingFilter => Range::new(1e-4, 1e3, "s"),
            F::ObserverSB1 | F::ObserverSB2 => DECAY,
            F::EncoderCountsPerRev => Range::new(1.0, 1e8, ""),
            F::SpeedEstimatorBandwidth | F::PumpSpeedEstimatorBandwidth => BANDWIDTH,
            F::UMd => Range::new(1e-3, 1.0, ""),
            F::DpRefMax => Range::new(1e4, 1e8, "Pa"),
            F::ReferenceTorqueFilter => Range::new(0.0, 100.0, "s"),
            F::KalmanPressureNoise => Range::new(1.0, 1e7, "Pa"),
            F::KalmanLeakageWalk => Range::new(0.0, 10.0, "m³/s/√s"),
            F::KalmanLeakageCoefficientWalk => Range::new(0.0, 1e-9, "m³/(s·Pa)/√s"),
            F::KalmanTorqueWalk => Range::new(0.0, 1e8, "N·m/√s"),
            F::KalmanTorqueRateWalk => Range::new(0.0, 1e10, "N·m/s/√s"),
            F::KalmanLeakageJumpThreshold => Range::new(1.0, 1e12, ""),
            F::SupervisionPressureMin | F::SupervisionPressureMax => PRESSURE,
            F::SupervisionLowLineTolerance => Range::new(1.0, 1e8, "Pa"),
            F::SupervisionAngleTolerance => Range::new(0.0, 1.0, ""),
            F::SupervisionPumpSpeedMax => Range::new(1.0, 1e4, "rad/s"),
            F::SupervisionEncoderMaxStep => Range::new(1.0, 1e9, ""), // below 2^31
            F::SupervisionFrozenTime => Range::new(1e-4, 1e6, "s"),
            F::SupervisionRampToNeutral => Range::new(0.0, 1e3, "s"),
            F::SupervisionLeakageMax => Range::new(1e-9, 10.0, "m³/s"),
            F::SupervisionDisturbanceTorqueMax => Range::new(1e-3, 1e8, "N·m"),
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
    /// Finite (the crates above word their own rules as the core's).
    Finite,
    /// Within the range of physically meaningful values of the named field
    /// (the field the error is about: [`ConfigField::range`]).
    Within(ConfigField),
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
    pub fn describe<N: Fn(ConfigField) -> &'static str>(self, name: N) -> Described<Self, N> {
        Described { rule: self, name }
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.describe(ConfigField::path).fmt(f)
    }
}

/// A rule in words with the other field it involves named by the caller:
/// a [`Requirement`] ([`Requirement::describe`]) or a
/// [`crate::driving::DrivingRule`] (`DrivingRule::describe`).
pub struct Described<R, N> {
    pub(crate) rule: R,
    pub(crate) name: N,
}

impl<N: Fn(ConfigField) -> &'static str> fmt::Display for Described<Requirement, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.rule {
            Requirement::Positive => f.write_str("must be a finite number greater than 0"),
            Requirement::NonNegative => f.write_str("must be a finite number of at least 0"),
            Requirement::NonZero => f.write_str("must be at least 1"),
            Requirement::Finite => f.write_str("must be finite"),
            Requirement::Within(field) => write!(
                f,
                "must lie within {} (the controller's range, in SI units)",
                field.range()
            ),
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

/// `x` within the range of `field`.
fn within(x: f64, field: ConfigField) -> Result<(), ConfigError> {
    rule(field.range().contains(x), field, Requirement::Within(field))
}

/// `x` > 0 and finite, then within the range of `field`.
fn positive(x: f64, field: ConfigField) -> Result<(), ConfigError> {
    rule(x.is_finite() && x > 0.0, field, Requirement::Positive)?;
    within(x, field)
}

/// `x` ≥ 0 and finite, then within the range of `field`.
fn non_negative(x: f64, field: ConfigField) -> Result<(), ConfigError> {
    rule(x.is_finite() && x >= 0.0, field, Requirement::NonNegative)?;
    within(x, field)
}

/// A count of at least 1, then within the range of `field`.
fn count(n: u32, field: ConfigField) -> Result<(), ConfigError> {
    rule(n != 0, field, Requirement::NonZero)?;
    within(f64::from(n), field)
}

impl SmcConfig {
    fn validate(&self) -> Result<(), ConfigError> {
        use ConfigField as F;
        positive(self.lambda_p_per_s, F::LawLambdaP)?;
        positive(self.lambda_m_per_s, F::LawLambdaM)?;
        non_negative(self.eta_p, F::LawEtaP)?;
        non_negative(self.eta_m, F::LawEtaM)?;
        positive(self.time_constant_ratio_min, F::LawTimeConstantRatioMin)?;
        within(self.time_constant_ratio_max, F::LawTimeConstantRatioMax)?;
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
        for (k, field) in [
            (n.internal_leakage_m3_per_s_pa, F::NominalInternalLeakage),
            (n.external_leakage_a_m3_per_s_pa, F::NominalExternalLeakageA),
            (n.external_leakage_b_m3_per_s_pa, F::NominalExternalLeakageB),
        ] {
            non_negative(k, field)?;
        }
        non_negative(n.charge_pressure_pa, F::NominalChargePressure)?;
        positive(n.inertia_kg_m2, F::NominalInertia)?;
        non_negative(n.damping_nm_s_per_rad, F::NominalDamping)?;
        positive(n.pump_time_constant_s, F::NominalPumpTimeConstant)?;
        positive(n.motor_time_constant_s, F::NominalMotorTimeConstant)?;
        within(n.motor_min_displacement, F::NominalMotorMinDisplacement)?;
        non_negative(n.motor_friction_nm, F::NominalMotorFriction)?;
        non_negative(n.gearbox_friction_nm, F::NominalGearboxFriction)?;
        positive(n.gearbox_ratio, F::NominalGearboxRatio)?;
        positive(n.friction_smoothing_rad_s, F::NominalFrictionSmoothing)?;
        within(n.load_torque_nm, F::NominalLoadTorque)?;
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
        count(self.encoder_counts_per_rev, F::EncoderCountsPerRev)?;
        positive(
            self.speed_estimator_bandwidth_rad_s,
            F::SpeedEstimatorBandwidth,
        )?;
        positive(
            self.pump_speed_estimator_bandwidth_rad_s,
            F::PumpSpeedEstimatorBandwidth,
        )?;
        rule(
            self.u_md >= n.motor_min_displacement && self.u_md <= 1.0,
            F::UMd,
            Requirement::WithinFieldToOne(F::NominalMotorMinDisplacement),
        )?;
        positive(self.dp_ref_max_pa, F::DpRefMax)?;
        non_negative(self.reference_torque_filter_s, F::ReferenceTorqueFilter)?;
        if let Estimator::Kalman(k) = &self.estimator {
            positive(k.pressure_noise_std_pa, F::KalmanPressureNoise)?;
            non_negative(k.leakage_walk_m3_s_per_sqrt_s, F::KalmanLeakageWalk)?;
            non_negative(
                k.leakage_coefficient_walk_m3_s_pa_per_sqrt_s,
                F::KalmanLeakageCoefficientWalk,
            )?;
            non_negative(k.torque_walk_nm_per_sqrt_s, F::KalmanTorqueWalk)?;
            non_negative(k.torque_rate_walk_nm_s_per_sqrt_s, F::KalmanTorqueRateWalk)?;
            positive(k.leakage_jump_threshold, F::KalmanLeakageJumpThreshold)?;
        }
        let sv = &self.supervision;
        within(sv.pressure_min_pa, F::SupervisionPressureMin)?;
        rule(
            sv.pressure_max_pa.is_finite() && sv.pressure_max_pa > sv.pressure_min_pa,
            F::SupervisionPressureMax,
            Requirement::Above(F::SupervisionPressureMin),
        )?;
        within(sv.pressure_max_pa, F::SupervisionPressureMax)?;
        non_negative(sv.charge_pressure_pa, F::SupervisionChargePressure)?;
        positive(sv.low_line_tolerance_pa, F::SupervisionLowLineTolerance)?;
        non_negative(sv.angle_tolerance, F::SupervisionAngleTolerance)?;
        within(
            sv.motor_min_displacement,
            F::SupervisionMotorMinDisplacement,
        )?;
        positive(sv.pump_speed_max_rad_s, F::SupervisionPumpSpeedMax)?;
        positive(sv.frozen_time_s, F::SupervisionFrozenTime)?;
        non_negative(sv.ramp_to_neutral_s, F::SupervisionRampToNeutral)?;
        count(sv.encoder_max_step, F::SupervisionEncoderMaxStep)?;
        positive(sv.leakage_max_m3_s, F::SupervisionLeakageMax)?;
        positive(
            sv.disturbance_torque_max_nm,
            F::SupervisionDisturbanceTorqueMax,
        )
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    /// Every field has a proper interval of finite bounds, and a range
    /// prints as people write it.
    #[test]
    fn ranges_are_intervals_and_print_readably() {
        use ConfigField as F;
        for f in ConfigField::ALL {
            let r = f.range();
            assert!(
                r.min.is_finite() && r.max.is_finite() && r.min < r.max,
                "{f}"
            );
        }
        assert_eq!(F::NominalInertia.range().to_string(), "[1e-5, 1e6] kg·m²");
        assert_eq!(F::SampleTime.range().to_string(), "[1e-5, 0.1] s");
        assert_eq!(F::LawTimeConstantRatioMin.range().to_string(), "[0.01, 1]");
        assert_eq!(F::LawEtaP.range().to_string(), "[0, 1e18] Pa/s²");
    }
}
