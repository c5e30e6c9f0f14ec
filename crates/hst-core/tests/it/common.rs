//! What the tests of hst-core share: the reference vehicle and a
//! sliding-mode configuration on it with the supervision out of the way.

use hst_core::controller::{ControllerConfig, Law};
use hst_core::params::DriveParams;
use hst_core::smc::{SmcConfig, Switching};
use hst_core::supervisor::SupervisionConfig;

/// The reference vehicle's lumped parameters (reference-parameters.md).
pub fn reference() -> DriveParams {
    DriveParams::REFERENCE
}

/// The paper's sliding-mode gains, admitted ratios [0.5, 1.5].
pub fn smc(switching: Switching) -> SmcConfig {
    SmcConfig {
        switching,
        // tiny: the damped inverse is 1/g to rounding here
        motor_gain_dp_min_pa: 1.0,
        ..SmcConfig::PAPER
    }
}

/// The paper's controller on the reference vehicle, the supervision at the
/// ends of its ranges: these tests feed measurements no plant would give.
pub fn config(switching: Switching) -> ControllerConfig {
    ControllerConfig {
        law: Law::SlidingMode(smc(switching)),
        reference_torque_filter_s: 0.0,
        // the supervision out of the way: these tests feed the law
        // measurements that no plant would give (frozen, inconsistent)
        supervision: SupervisionConfig {
            pump_speed_max_rad_s: 400.0,
            encoder_max_step: 300,
            frozen_time_s: 1e6,
            leakage_max_m3_s: 10.0,
            disturbance_torque_max_nm: 1e8,
            ..SupervisionConfig::REFERENCE
        },
        ..ControllerConfig::PAPER
    }
}
