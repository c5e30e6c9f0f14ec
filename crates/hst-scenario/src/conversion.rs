//! The conversion of a scenario's settings (data-sheet units) to the core's
//! SI types: the controller configuration, the engine, the reference
//! segments; and back ([`Scenario::origin`]): the scenario key a field of the
//! core's configuration comes from, to name it when the core rejects it.

use crate::{
    ControllerKind, Engine, EstimatorKind, Reference, Scenario, SpeedMethodKind, SwitchingKind,
    TorqueFilterKind,
};
use hst_core::controller::{ConfigField, ControllerConfig, Estimator, Law, TorqueFilter};
use hst_core::estimator::SpeedMethod;
use hst_core::kalman::KalmanConfig;
use hst_core::pi::PiConfig;
use hst_core::smc::{SmcConfig, SuperTwisting, Switching};
use hst_core::supervisor::SupervisionConfig;
use hst_core::trajectory::Segment;

/// One L/min per bar in m³/(s·Pa).
const L_MIN_BAR: f64 = 1e-3 / 60.0 / 1e5;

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
            stall_speed_rad_s: self.stall_rpm * rpm,
            full_load,
            curve_len: self
                .full_load_torque
                .len()
                .min(hst_core::engine::MAX_CURVE_POINTS),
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

/// Where a field of the core's configuration comes from in a scenario.
pub(super) struct Origin {
    /// The scenario key.
    pub key: &'static str,
    /// Its value as the scenario gives it (data-sheet units).
    pub value: String,
    /// The core's value is computed from this key and others (not only a
    /// change of unit).
    pub derived: bool,
}

impl Scenario {
    /// The controller configuration in SI, for the core. An open-loop
    /// scenario gets the smc-observer configuration (it runs in shadow mode).
    pub fn controller_config(&self) -> ControllerConfig {
        self.controller_config_for(self.controller.kind)
    }

    /// The configuration of `kind` from this scenario's settings: bar → Pa
    /// (×10⁵), rpm → rad/s (×2π/60), L/min → m³/s (×10⁻³/60), and the
    /// encoder step ⌈ω_max T_s N/(2π)⌉ ≥ 1 from the largest motor speed.
    pub(super) fn controller_config_for(&self, kind: ControllerKind) -> ControllerConfig {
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
                pressure_priority: g.pressure_priority,
            })
        };
        let configured = match g.switching {
            SwitchingKind::Sign => Switching::Sign,
            SwitchingKind::BoundaryLayer => Switching::BoundaryLayer { phi_p, phi_m },
        };
        let law = match kind {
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
            estimator: match c.estimator {
                EstimatorKind::Paper => Estimator::Paper,
                EstimatorKind::Kalman => Estimator::Kalman(KalmanConfig {
                    pressure_noise_std_pa: c.kalman.pressure_noise_std_bar * 1e5,
                    leakage_walk_m3_s_per_sqrt_s: c.kalman.leakage_walk_l_min_per_sqrt_s * 1e-3
                        / 60.0,
                    torque_walk_nm_per_sqrt_s: c.kalman.torque_walk_nm_per_sqrt_s,
                    torque_rate_walk_nm_s_per_sqrt_s: c.kalman.torque_rate_walk_nm_s_per_sqrt_s,
                    leakage_coefficient_walk_m3_s_pa_per_sqrt_s: c
                        .kalman
                        .leakage_coefficient_walk_l_min_bar_per_sqrt_s
                        * L_MIN_BAR,
                    leakage_jump_threshold: c.kalman.leakage_jump_threshold,
                }),
            },
            observer_s_b1_per_s: c.observer.s_b1_per_s,
            observer_s_b2_per_s: c.observer.s_b2_per_s,
            encoder_counts_per_rev: self.sensors.encoder_counts_per_rev,
            speed_method: match c.speed_estimator.method {
                SpeedMethodKind::TrackingObserver => SpeedMethod::TrackingObserver,
                SpeedMethodKind::Difference => SpeedMethod::Difference,
            },
            speed_estimator_bandwidth_rad_s: c.speed_estimator.bandwidth_rad_s,
            pump_speed_estimator_bandwidth_rad_s: c.speed_estimator.pump_bandwidth_rad_s,
            u_md: c.pressure_reference.u_md,
            dp_ref_max_pa: c.pressure_reference.dp_max_bar * 1e5,
            reference_torque_filter_s: c.pressure_reference.torque_filter_s,
            reference_torque_filter: match c.pressure_reference.torque_filter {
                TorqueFilterKind::FirstOrder => TorqueFilter::FirstOrder,
                TorqueFilterKind::CriticallyDamped => TorqueFilter::CriticallyDamped,
            },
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

    /// The scenario key `field` of [`Scenario::controller_config`] is
    /// converted from, and its value: the inverse of the conversion above.
    pub(super) fn origin(&self, field: ConfigField) -> Origin {
        use ConfigField as F;
        let key = match field {
            // the controller's and the supervision's copy of one value
            F::NominalChargePressure | F::SupervisionChargePressure => "plant.charge_pressure_bar",
            F::NominalMotorMinDisplacement | F::SupervisionMotorMinDisplacement => {
                "plant.motor_min_displacement"
            }
            F::NominalPumpDisplacement => "plant.pump_displacement_cc",
            F::NominalMotorDisplacement => "plant.motor_displacement_cc",
            F::NominalCapacitance => "plant.line_volume_l",
            F::NominalInternalLeakage => "plant.internal_leakage_m3_per_s_pa",
            F::NominalExternalLeakageA => "plant.external_leakage_a_m3_per_s_pa",
            F::NominalExternalLeakageB => "plant.external_leakage_b_m3_per_s_pa",
            F::NominalInertia => "plant.vehicle_mass_kg",
            F::NominalDamping => "plant.shaft_damping_nm_s_per_rad",
            F::NominalPumpTimeConstant => "plant.pump_time_constant_s",
            F::NominalMotorTimeConstant => "plant.motor_time_constant_s",
            F::NominalMotorFriction => "plant.motor_friction_nm",
            F::NominalGearboxFriction => "plant.gearbox_friction_nm",
            F::NominalGearboxRatio => "plant.gearbox_ratio",
            F::NominalFrictionSmoothing => "plant.friction_smoothing_rad_s",
            F::NominalLoadTorque => "plant.rolling_resistance",
            F::SampleTime => "controller.sample_time_s",
            F::LawLambdaP => "controller.smc.lambda_p_per_s",
            F::LawLambdaM => "controller.smc.lambda_m_per_s",
            F::LawEtaP => "controller.smc.eta_p_bar_per_s2",
            F::LawEtaM => "controller.smc.eta_m_rad_per_s3",
            F::LawTimeConstantRatioMin => "controller.smc.time_constant_ratio_min",
            F::LawTimeConstantRatioMax => "controller.smc.time_constant_ratio_max",
            F::LawSwitchingPhiP => "controller.smc.boundary_layer_p_bar_per_s",
            F::LawSwitchingPhiM => "controller.smc.boundary_layer_m_rad_per_s2",
            F::LawSwitchingAlphaP => "controller.super_twisting.alpha_p_bar_per_s2",
            F::LawSwitchingBetaP => "controller.super_twisting.beta_p_bar_per_s3",
            F::LawSwitchingAlphaM => "controller.super_twisting.alpha_m_rad_per_s3",
            F::LawSwitchingBetaM => "controller.super_twisting.beta_m_rad_per_s4",
            F::LawMotorGainDpMin => "controller.smc.motor_gain_dp_min_bar",
            F::LawKpLow => "controller.pi.kp_low",
            F::LawKpHigh => "controller.pi.kp_high",
            F::LawKiLow => "controller.pi.ki_low_per_s",
            F::LawKiHigh => "controller.pi.ki_high_per_s",
            F::LawCornerFraction => "controller.pi.corner_fraction",
            F::LawPressureDamping => "controller.pi.pressure_damping_per_bar",
            F::LawDampingFilter => "controller.pi.damping_filter_s",
            F::ObserverSB1 => "controller.observer.s_b1_per_s",
            F::ObserverSB2 => "controller.observer.s_b2_per_s",
            F::EncoderCountsPerRev => "sensors.encoder_counts_per_rev",
            F::SpeedEstimatorBandwidth => "controller.speed_estimator.bandwidth_rad_s",
            F::PumpSpeedEstimatorBandwidth => "controller.speed_estimator.pump_bandwidth_rad_s",
            F::UMd => "controller.pressure_reference.u_md",
            F::DpRefMax => "controller.pressure_reference.dp_max_bar",
            F::ReferenceTorqueFilter => "controller.pressure_reference.torque_filter_s",
            F::KalmanPressureNoise => "controller.kalman.pressure_noise_std_bar",
            F::KalmanLeakageWalk => "controller.kalman.leakage_walk_l_min_per_sqrt_s",
            F::KalmanLeakageCoefficientWalk => {
                "controller.kalman.leakage_coefficient_walk_l_min_bar_per_sqrt_s"
            }
            F::KalmanTorqueWalk => "controller.kalman.torque_walk_nm_per_sqrt_s",
            F::KalmanTorqueRateWalk => "controller.kalman.torque_rate_walk_nm_s_per_sqrt_s",
            F::KalmanLeakageJumpThreshold => "controller.kalman.leakage_jump_threshold",
            F::SupervisionPressureMin => "controller.supervision.pressure_min_bar",
            F::SupervisionPressureMax => "controller.supervision.pressure_max_bar",
            F::SupervisionLowLineTolerance => "controller.supervision.low_line_tolerance_bar",
            F::SupervisionAngleTolerance => "controller.supervision.angle_tolerance",
            F::SupervisionPumpSpeedMax => "controller.supervision.pump_speed_max_rpm",
            F::SupervisionEncoderMaxStep => "controller.supervision.motor_speed_max_rad_s",
            F::SupervisionFrozenTime => "controller.supervision.frozen_time_s",
            F::SupervisionRampToNeutral => "controller.supervision.ramp_to_neutral_s",
            F::SupervisionLeakageMax => "controller.supervision.leakage_max_l_min",
            F::SupervisionDisturbanceTorqueMax => {
                "controller.supervision.disturbance_torque_max_nm"
            }
        };
        Origin {
            key,
            value: crate::value_of(self, key).map_or_else(String::new, |v| v.to_string()),
            derived: matches!(
                field,
                F::NominalCapacitance
                    | F::NominalInertia
                    | F::NominalDamping
                    | F::NominalLoadTorque
                    | F::SupervisionEncoderMaxStep
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{EstimatorKind, Scenario};
    use hst_core::controller::{ControllerConfig, Estimator};
    use hst_core::kalman::KalmanConfig;
    use hst_core::supervisor::SupervisionConfig;

    /// The defaults written in the keys' units where the core's SI value
    /// does not convert back exactly (the Kalman filter's L/min, the
    /// largest motor speed behind the encoder step) are the core's, bit
    /// for bit.
    #[test]
    fn the_defaults_in_data_sheet_units_are_the_cores_constants() {
        let mut sc = Scenario::default();
        sc.controller.estimator = EstimatorKind::Kalman;
        let c = sc.controller_config();
        assert_eq!(c.estimator, Estimator::Kalman(KalmanConfig::DEFAULT));
        assert_eq!(c.supervision, SupervisionConfig::REFERENCE);
        assert_eq!(c.nominal, ControllerConfig::PAPER.nominal);
    }

    /// Every field's key names a value of the scenario, given as the
    /// scenario gives it.
    #[test]
    fn every_field_comes_from_a_key_with_a_value() {
        let sc = Scenario::default();
        for &field in hst_core::controller::ConfigField::ALL {
            let origin = sc.origin(field);
            assert!(!origin.value.is_empty(), "{field}: {}", origin.key);
        }
        let origin = sc.origin(hst_core::controller::ConfigField::EncoderCountsPerRev);
        assert_eq!(origin.value, sc.sensors.encoder_counts_per_rev.to_string());
        let origin = sc.origin(hst_core::controller::ConfigField::LawLambdaP);
        assert_eq!(origin.value, sc.controller.smc.lambda_p_per_s.to_string());
    }
}
