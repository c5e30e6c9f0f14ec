//! Checking a configuration: why one is rejected ([`ConfigIssue`], and
//! [`c_field`], the `hst_config` field of a field of the core's
//! configuration), and the bodies of the C functions on configurations
//! ([`write_default`] of every `*_config_default`, [`check_config`] of every
//! `*_config_check`).

use core::ffi::c_char;

use hst_core::controller::{ConfigError, ConfigField, Requirement};

use crate::status::hst_status::{self, *};

/// Why an [`hst_config`](crate::hst_config) (or
/// [`hst_governor_config`](crate::hst_governor_config),
/// [`hst_driving_config`](crate::hst_driving_config), or an argument of
/// hst_driving_init) is rejected: the return code and the name of the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigIssue {
    /// An HST_ERR_CONFIG_* code.
    pub code: hst_status,
    /// The field, e.g. `smc_lambda_p_per_s` of [`hst_config`](crate::hst_config).
    pub field: &'static str,
}

impl From<ConfigError> for ConfigIssue {
    /// The code of the requirement, and the C field the core's field is
    /// copied from ([`hst_config::to_controller_config`](crate::hst_config::to_controller_config)).
    fn from(e: ConfigError) -> Self {
        Self {
            code: match e.requirement {
                Requirement::Positive | Requirement::NonZero => HST_ERR_CONFIG_NOT_POSITIVE,
                Requirement::NonNegative => HST_ERR_CONFIG_NEGATIVE,
                Requirement::Finite
                | Requirement::Within(_)
                | Requirement::TimesBelowOne(_)
                | Requirement::WithinFieldToOne(_)
                | Requirement::Above(_) => HST_ERR_CONFIG_OUT_OF_RANGE,
            },
            field: c_field(e.field),
        }
    }
}

/// The [`hst_config`](crate::hst_config) field a
/// [`ControllerConfig`](hst_core::controller::ControllerConfig) field is
/// copied from: the inverse of
/// [`hst_config::to_controller_config`](crate::hst_config::to_controller_config).
pub fn c_field(field: ConfigField) -> &'static str {
    use ConfigField as F;
    match field {
        F::NominalPumpDisplacement => "pump_displacement_m3_per_rad",
        F::NominalMotorDisplacement => "motor_displacement_m3_per_rad",
        F::NominalCapacitance => "capacitance_m3_per_pa",
        F::NominalInternalLeakage => "internal_leakage_m3_per_s_pa",
        F::NominalExternalLeakageA => "external_leakage_a_m3_per_s_pa",
        F::NominalExternalLeakageB => "external_leakage_b_m3_per_s_pa",
        F::NominalChargePressure | F::SupervisionChargePressure => "charge_pressure_pa",
        F::NominalInertia => "inertia_kg_m2",
        F::NominalDamping => "damping_nm_s_per_rad",
        F::NominalPumpTimeConstant => "pump_time_constant_s",
        F::NominalMotorTimeConstant => "motor_time_constant_s",
        F::NominalMotorMinDisplacement | F::SupervisionMotorMinDisplacement => {
            "motor_min_displacement"
        }
        F::NominalMotorFriction => "motor_friction_nm",
        F::NominalGearboxFriction => "gearbox_friction_nm",
        F::NominalGearboxRatio => "gearbox_ratio",
        F::NominalFrictionSmoothing => "friction_smoothing_rad_s",
        F::NominalLoadTorque => "load_torque_nm",
        F::SampleTime => "sample_time_s",
        F::LawLambdaP => "smc_lambda_p_per_s",
        F::LawLambdaM => "smc_lambda_m_per_s",
        F::LawEtaP => "smc_eta_p_pa_per_s2",
        F::LawEtaM => "smc_eta_m_rad_per_s3",
        F::LawTimeConstantRatioMin => "smc_time_constant_ratio_min",
        F::LawTimeConstantRatioMax => "smc_time_constant_ratio_max",
        F::LawSwitchingPhiP => "smc_boundary_layer_p_pa_per_s",
        F::LawSwitchingPhiM => "smc_boundary_layer_m_rad_per_s2",
        F::LawSwitchingAlphaP => "super_twisting_alpha_p_pa_per_s2",
        F::LawSwitchingBetaP => "super_twisting_beta_p_pa_per_s3",
        F::LawSwitchingAlphaM => "super_twisting_alpha_m_rad_per_s3",
        F::LawSwitchingBetaM => "super_twisting_beta_m_rad_per_s4",
        F::LawMotorGainDpMin => "smc_motor_gain_dp_min_pa",
        F::LawKpLow => "pi_kp_low",
        F::LawKpHigh => "pi_kp_high",
        F::LawKiLow => "pi_ki_low_per_s",
        F::LawKiHigh => "pi_ki_high_per_s",
        F::LawCornerFraction => "pi_corner_fraction",
        F::LawPressureDamping => "pi_pressure_damping_per_pa",
        F::LawDampingFilter => "pi_damping_filter_s",
        F::ObserverSB1 => "observer_s_b1_per_s",
        F::ObserverSB2 => "observer_s_b2_per_s",
        F::EncoderCountsPerRev => "encoder_counts_per_rev",
        F::SpeedEstimatorBandwidth => "speed_estimator_bandwidth_rad_s",
        F::PumpSpeedEstimatorBandwidth => "pump_speed_estimator_bandwidth_rad_s",
        F::UMd => "u_md",
        F::DpRefMax => "dp_ref_max_pa",
        F::ReferenceTorqueFilter => "reference_torque_filter_s",
        F::KalmanPressureNoise => "kalman_pressure_noise_std_pa",
        F::KalmanLeakageWalk => "kalman_leakage_walk_m3_s_per_sqrt_s",
        F::KalmanLeakageCoefficientWalk => "kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s",
        F::KalmanTorqueWalk => "kalman_torque_walk_nm_per_sqrt_s",
        F::KalmanTorqueRateWalk => "kalman_torque_rate_walk_nm_s_per_sqrt_s",
        F::KalmanLeakageJumpThreshold => "kalman_leakage_jump_threshold",
        F::SupervisionPressureMin => "supervision_pressure_min_pa",
        F::SupervisionPressureMax => "supervision_pressure_max_pa",
        F::SupervisionLowLineTolerance => "supervision_low_line_tolerance_pa",
        F::SupervisionAngleTolerance => "supervision_angle_tolerance",
        F::SupervisionPumpSpeedMax => "supervision_pump_speed_max_rad_s",
        F::SupervisionEncoderMaxStep => "supervision_encoder_max_step_counts",
        F::SupervisionFrozenTime => "supervision_frozen_time_s",
        F::SupervisionRampToNeutral => "supervision_ramp_to_neutral_s",
        F::SupervisionLeakageMax => "supervision_leakage_max_m3_s",
        F::SupervisionDisturbanceTorqueMax => "supervision_disturbance_torque_max_nm",
    }
}

/// The body of a `*_config_default` function: `T::default()` into `*out`;
/// nothing if `out` is null.
///
/// # Safety
///
/// `out` is null or points to writable memory of a `T` (any alignment).
pub(crate) unsafe fn write_default<T: Default>(out: *mut T) {
    if !out.is_null() {
        // SAFETY: non-null, and the caller guarantees it is writable.
        unsafe { out.write_unaligned(T::default()) };
    }
}

/// Copies `name` into `buf` (capacity `size` bytes) NUL-terminated,
/// truncated at a character boundary if need be. Nothing if `buf` is null
/// or `size` is 0.
///
/// # Safety
///
/// `buf` is null or points to `size` writable bytes.
unsafe fn copy_name(name: &str, buf: *mut c_char, size: usize) {
    if buf.is_null() || size == 0 {
        return;
    }
    let room = size.saturating_sub(1);
    let mut n = 0;
    for (i, ch) in name.char_indices() {
        let end = i.saturating_add(ch.len_utf8());
        if end > room {
            break;
        }
        n = end;
    }
    let bytes = name.as_bytes().get(..n).unwrap_or_default();
    // SAFETY: n ≤ size − 1 bytes plus the NUL fit into the caller's `size`
    // bytes at `buf`; `name` does not overlap them (it is Rust's static data).
    unsafe {
        core::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
        buf.add(n).write(0);
    }
}

/// The body of a `*_check` function: HST_ERR_NULL for a null `cfg`, else
/// the code of `convert` on it, with the name of the field it is about (""
/// if none) copied to `field`.
///
/// # Safety
///
/// `cfg` is null or points to a readable `T` (any alignment); `field` is
/// null or points to `field_size` writable bytes.
pub(crate) unsafe fn check_config<T, R>(
    cfg: *const T,
    field: *mut c_char,
    field_size: usize,
    convert: impl FnOnce(T) -> Result<R, ConfigIssue>,
) -> hst_status {
    let (code, name) = if cfg.is_null() {
        (HST_ERR_NULL, "")
    } else {
        // SAFETY: non-null, readable by the caller's contract; read unaligned.
        match convert(unsafe { cfg.read_unaligned() }) {
            Ok(_) => (HST_OK, ""),
            Err(issue) => (issue.code, issue.field),
        }
    };
    // SAFETY: the caller's contract for `field`.
    unsafe { copy_name(name, field, field_size) };
    code
}

#[cfg(test)]
mod tests {
    use super::copy_name;
    use core::ffi::c_char;

    #[test]
    fn names_are_cut_at_a_character_boundary() {
        let mut buf = [0x55 as c_char; 4];
        // SAFETY: 4 writable bytes; 3 are offered.
        unsafe { copy_name("a×b", buf.as_mut_ptr(), 3) };
        // "×" is two bytes: with room for two, only "a" fits whole
        assert_eq!(buf, [b'a' as c_char, 0, 0x55, 0x55]);
    }
}
