//! What the tests of hst-core share: the reference vehicle and a
//! sliding-mode configuration on it with the supervision out of the way.

use hst_core::controller::{ControllerConfig, Law};
use hst_core::params::DriveParams;
use hst_core::smc::{SmcConfig, Switching};

/// The reference vehicle's lumped parameters (reference-parameters.md).
pub fn reference() -> DriveParams {
    DriveParams::REFERENCE
}

/// The paper's sliding-mode gains, admitted ratios [0.5, 1.5].
pub fn smc(switching: Switching) -> SmcConfig {
    SmcConfig {
        lambda_p_per_s: 30.0,
        lambda_m_per_s: 20.0,
        eta_p: 2e9,
        eta_m: 50.0,
        time_constant_ratio_min: 0.5,
        time_constant_ratio_max: 1.5,
        switching,
        // tiny: the damped inverse is 1/g to rounding here
        motor_gain_dp_min_pa: 1.0,
        disturbance_compensation: true,
        pressure_priority: false,
    }
}

/// The paper's controller on the reference vehicle, the supervision at the
/// ends of its ranges: these tests feed measurements no plant would give.
pub fn config(switching: Switching) -> ControllerConfig {
    ControllerConfig {
        nominal: reference(),
        sample_time_s: 1e-3,
        law: Law::SlidingMode(smc(switching)),
        estimator: hst_core::controller::Estimator::Paper,
        observer_s_b1_per_s: 300.0,
        observer_s_b2_per_s: 20.0,
        encoder_counts_per_rev: 4096,
        speed_method: hst_core::estimator::SpeedMethod::TrackingObserver,
        speed_estimator_bandwidth_rad_s: 60.0,
        pump_speed_estimator_bandwidth_rad_s: 50.0,
        u_md: 0.8,
        dp_ref_max_pa: 4e7,
        reference_torque_filter_s: 0.0,
        reference_torque_filter: hst_core::controller::TorqueFilter::FirstOrder,
        // the supervision out of the way: these tests feed the law
        // measurements that no plant would give (frozen, inconsistent)
        supervision: hst_core::supervisor::SupervisionConfig {
            pressure_min_pa: -1e5,
            pressure_max_pa: 6e7,
            charge_pressure_pa: 2e6,
            low_line_tolerance_pa: 1e6,
            angle_tolerance: 0.05,
            motor_min_displacement: 0.25,
            pump_speed_max_rad_s: 400.0,
            encoder_max_step: 300,
            frozen_time_s: 1e6,
            ramp_to_neutral_s: 3.0,
            leakage_max_m3_s: 10.0,
            disturbance_torque_max_nm: 1e8,
        },
    }
}
