//! The configuration of a [`DriveController`](crate::controller::DriveController),
//! as plain data: [`ControllerConfig`] with its choices of control law
//! ([`Law`]), front end ([`Estimator`]) and torque filter of the pressure
//! reference ([`TorqueFilter`]). The law's gains ([`crate::smc::SmcConfig`],
//! [`crate::pi::PiConfig`]), the Kalman filter's settings
//! ([`crate::kalman::KalmanConfig`]) and the supervision's limits
//! ([`crate::supervisor::SupervisionConfig`]) live with the code they
//! configure. The rules a configuration must meet are
//! [`crate::config_check`]'s; [`crate::controller`] re-exports these types.
//!
//! [`ControllerConfig::PAPER`] is the paper's controller on the reference
//! vehicle, in one place: built from [`DriveParams::REFERENCE`],
//! [`SmcConfig::PAPER`] and [`SupervisionConfig::REFERENCE`].

use crate::estimator::SpeedMethod;
use crate::kalman::KalmanConfig;
use crate::params::DriveParams;
use crate::pi::PiConfig;
use crate::smc::SmcConfig;
use crate::supervisor::SupervisionConfig;

/// Which control law, with its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// The sliding-mode family of the paper.
    SlidingMode(SmcConfig),
    /// The industrial gain-scheduled PI.
    PiScheduled(PiConfig),
}

/// Which front end estimates Δp, ω_M and the disturbances q_U, τ_U for the
/// law and the pressure reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Estimator {
    /// The paper's: the measured p_A − p_B as it is, ω̂_M from the encoder's
    /// tracking loop ([`crate::estimator`]) and q̂_U, τ̂_U from the
    /// disturbance observer of eq. 37–42 ([`crate::observer`]).
    Paper,
    /// The extended Kalman filter on the drive's model ([`crate::kalman`]):
    /// Δp̂, ω̂_M, q̂_U and τ̂_U from both line pressures, the encoder, the
    /// tilt angles and the pump speed.
    Kalman(KalmanConfig),
}

/// How τ̂_U is smoothed where it enters the pressure reference Δp_d
/// (eq. 43–45), with the time constant T_f = `reference_torque_filter_s`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorqueFilter {
    /// τ_f += T_s/(T_f + T_s) (τ̂_U − τ_f) (a first-order low-pass); its
    /// derivatives are neglected in Δṗ_d and Δp̈_d, as the paper neglects
    /// τ̂̇_U in eq. 44–45.
    FirstOrder,
    /// The critically damped low-pass 1/(1 + s T_f)²: τ̈_f = (τ̂_U − τ_f)/T_f²
    /// − 2τ̇_f/T_f, discretised exactly with τ̂_U held over the sample. τ_f
    /// and τ̇_f are its states and τ̈_f follows from its input, so Δp_d,
    /// Δṗ_d and Δp̈_d (eq. 43–45 with τ_f, τ̇_f, τ̈_f) are the derivatives of
    /// one another. T_f = 0: τ̂_U as it is, derivatives neglected.
    CriticallyDamped,
}

/// Configuration of a controller, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The nominal model the controller is designed on (T̂_ui are its time constants).
    pub nominal: DriveParams,
    /// Controller sample time T_s, s.
    pub sample_time_s: f64,
    /// The control law and its gains.
    pub law: Law,
    /// The front end: the paper's estimators or the Kalman filter.
    pub estimator: Estimator,
    /// s_B1: decay rate of the leakage estimation error, 1/s (eq. 42).
    pub observer_s_b1_per_s: f64,
    /// s_B2: decay rate of the torque estimation error, 1/s (eq. 42).
    pub observer_s_b2_per_s: f64,
    /// Encoder resolution, counts per motor revolution.
    pub encoder_counts_per_rev: u32,
    /// How the speed is obtained from the encoder.
    pub speed_method: SpeedMethod,
    /// Bandwidth ω_b of the speed estimator, rad/s.
    pub speed_estimator_bandwidth_rad_s: f64,
    /// Bandwidth ω_f of the pump-speed estimator (ω̂_P and ω̇̂_P from the
    /// engine-speed reading, [`PumpSpeedEstimator`](crate::estimator::PumpSpeedEstimator)), rad/s.
    pub pump_speed_estimator_bandwidth_rad_s: f64,
    /// u_Md: the desired motor input of the pressure reference (eq. 43–45).
    pub u_md: f64,
    /// Largest |Δp_d|, Pa (below the relief setting).
    pub dp_ref_max_pa: f64,
    /// Time constant of the low-pass on τ̂_U where it enters Δp_d (eq. 43), s
    /// (0: none). The paper neglects τ̂̇_U in eq. 44–45; the filter makes that true.
    pub reference_torque_filter_s: f64,
    /// How τ̂_U is smoothed there ([`TorqueFilter`]).
    pub reference_torque_filter: TorqueFilter,
    /// Plausibility checks and the safe reaction ([`crate::supervisor`]).
    pub supervision: SupervisionConfig,
}

impl ControllerConfig {
    /// The paper's controller on the reference vehicle: the `paper`
    /// scenario's controller as scenario format 1 meant it (README,
    /// "Format"), which is also `hst_config_default` of the C interface.
    /// SI: the nominal model [`DriveParams::REFERENCE`]; the sample time of
    /// 1 ms and the 4096-count encoder of the paper's scenario
    /// (`docs/reference-parameters.md`); the law [`SmcConfig::PAPER`]; the
    /// paper's front end: the speed estimator's tracking loop at
    /// ω_b = 60 rad/s, the pump-speed estimator at ω_f = 50 rad/s, the
    /// disturbance observer with s_B1 = 300/s, s_B2 = 20/s (eq. 42); the
    /// pressure reference at u_Md = 0.8 (eq. 43–45), |Δp_d| up to 4·10⁷ Pa
    /// (400 bar), τ̂_U through the first-order filter of T_f = 50 ms; the
    /// supervision [`SupervisionConfig::REFERENCE`].
    pub const PAPER: ControllerConfig = ControllerConfig {
        nominal: DriveParams::REFERENCE,
        sample_time_s: 0.001,
        law: Law::SlidingMode(SmcConfig::PAPER),
        estimator: Estimator::Paper,
        observer_s_b1_per_s: 300.0,
        observer_s_b2_per_s: 20.0,
        encoder_counts_per_rev: 4096,
        speed_method: SpeedMethod::TrackingObserver,
        speed_estimator_bandwidth_rad_s: 60.0,
        pump_speed_estimator_bandwidth_rad_s: 50.0,
        u_md: 0.8,
        dp_ref_max_pa: 4e7,
        reference_torque_filter_s: 0.05,
        reference_torque_filter: TorqueFilter::FirstOrder,
        supervision: SupervisionConfig::REFERENCE,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's configuration is one the controller accepts, and its
    /// supervision fits its vehicle and encoder: the low line at the nominal
    /// charge pressure, the encoder step what 400 rad/s gives in a sample.
    #[test]
    fn the_paper_configuration_is_valid_and_consistent() {
        let c = ControllerConfig::PAPER;
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(
            c.supervision.charge_pressure_pa,
            c.nominal.charge_pressure_pa
        );
        assert_eq!(
            c.supervision.motor_min_displacement,
            c.nominal.motor_min_displacement
        );
        let counts =
            400.0 * c.sample_time_s * f64::from(c.encoder_counts_per_rev) / core::f64::consts::TAU;
        assert_eq!(c.supervision.encoder_max_step, libm::ceil(counts) as u32);
    }
}
