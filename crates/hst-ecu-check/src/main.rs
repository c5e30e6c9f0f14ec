//! Link-time proof that the deployable controller cannot panic, and a
//! measure of its flash and RAM on a Cortex-M4F.
//!
//! The binary runs `DriveController::new` and `ReferenceGovernor::new`, and
//! then forever the governor's `step` on a plan and the controller's `step`
//! on the reference it gives, on inputs read with volatile loads (so
//! nothing is folded away at compile time), and writes the commands with
//! volatile stores. Which front end (the paper's or the Kalman filter) and
//! which torque filter the controller is made with is a volatile read too,
//! so both front ends and both filters are linked, and proven. Its panic
//! handler calls
//! `hst_core_panic_is_reachable`, which no object file defines: if the
//! optimised code still contains any path to a panic (an overflow check, an
//! index out of bounds, an `unwrap`), the linker fails on that undefined
//! symbol. A successful link is the proof.
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};
use hst_core::controller::{
    ControllerConfig, DriveController, Estimator, Law, Measurements, StepOutput, TorqueFilter,
};
use hst_core::governor::{GovernorConfig, GovernorInput, ReferenceGovernor};
use hst_core::kalman::KalmanConfig;
use hst_core::smc::SmcConfig;
use hst_core::supervisor::SupervisionConfig;
use hst_core::trajectory::{Segment, SpeedTrajectory, PAPER_SEGMENTS};

extern "C" {
    /// Deliberately undefined.
    fn hst_core_panic_is_reachable() -> !;
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // SAFETY: never called if the link succeeds; that is the point.
    unsafe { hst_core_panic_is_reachable() }
}

/// The reference vehicle and the paper's controller (`ControllerConfig::PAPER`,
/// SI) with pressure priority on, and the pump-speed limit of 3500 rpm
/// rounded to 366.5 rad/s, as this check has always had it (read volatile:
/// the value does not change what is linked).
static mut CONFIG: ControllerConfig = ControllerConfig {
    law: Law::SlidingMode(SmcConfig {
        pressure_priority: true,
        ..SmcConfig::PAPER
    }),
    supervision: SupervisionConfig {
        pump_speed_max_rad_s: 366.5,
        ..SupervisionConfig::REFERENCE
    },
    ..ControllerConfig::PAPER
};

/// The Kalman filter's settings (`KalmanConfig::DEFAULT`: hst_config_default's
/// kalman_* values, SI).
static mut KALMAN: KalmanConfig = KalmanConfig::DEFAULT;

/// Selects the Kalman filter instead of the paper's front end (with the
/// settings [`KALMAN`]) at run time.
static mut USE_KALMAN: bool = true;

/// Selects the critically damped torque filter instead of the first-order one.
static mut CRITICALLY_DAMPED: bool = true;

static mut MEASUREMENTS: Measurements = Measurements {
    p_a_pa: 6e6,
    p_b_pa: 2e6,
    encoder_count: 0,
    alpha_p: 0.0,
    alpha_m: 0.8,
    pump_speed_rad_s: 209.44,
};

/// The governor's settings (`hst show paper`, `[reference.governor]`).
static mut GOVERNOR_CONFIG: GovernorConfig = GovernorConfig::DEFAULT;

/// The plan: the paper's speed trajectory.
static mut SEGMENTS: [Segment; 2] = PAPER_SEGMENTS;

/// The sample time, s, and what the governor takes besides it.
static mut TIME_S: f64 = 0.0;
static mut GOVERNOR_INPUT: GovernorInput = GovernorInput {
    tau_u_hat_nm: 80.0,
    q_u_hat_m3_s: 1e-5,
    pump_speed_rad_s: 209.44,
};

static mut OUTPUT: Option<StepOutput> = None;

static mut CONTROLLER: Option<DriveController> = None;

static mut GOVERNOR: Option<ReferenceGovernor> = None;

#[cfg(feature = "reachable-panic")]
static mut INDEX: usize = 3;

/// The entry point.
#[no_mangle]
pub extern "C" fn _start() -> ! {
    // SAFETY: single-threaded bare-metal program; the statics are only
    // touched here, through raw pointers with volatile access.
    unsafe {
        let mut cfg = read_volatile(addr_of!(CONFIG));
        if read_volatile(addr_of!(USE_KALMAN)) {
            cfg.estimator = Estimator::Kalman(read_volatile(addr_of!(KALMAN)));
        }
        if read_volatile(addr_of!(CRITICALLY_DAMPED)) {
            cfg.reference_torque_filter = TorqueFilter::CriticallyDamped;
        }
        write_volatile(addr_of_mut!(CONTROLLER), DriveController::new(cfg).ok());
        let governor_cfg = read_volatile(addr_of!(GOVERNOR_CONFIG));
        write_volatile(
            addr_of_mut!(GOVERNOR),
            ReferenceGovernor::new(&cfg, governor_cfg).ok(),
        );
        let controller = &mut *addr_of_mut!(CONTROLLER);
        let governor = &mut *addr_of_mut!(GOVERNOR);
        loop {
            let segments = read_volatile(addr_of!(SEGMENTS));
            // an invalid plan is not run
            if let (Some(c), Some(g), Ok(plan)) = (
                controller.as_mut(),
                governor.as_mut(),
                SpeedTrajectory::new(0.0, &segments),
            ) {
                let t = read_volatile(addr_of!(TIME_S));
                let input = read_volatile(addr_of!(GOVERNOR_INPUT));
                let m = read_volatile(addr_of!(MEASUREMENTS));
                let r = g.step(&plan, t, &input).reference;
                write_volatile(addr_of_mut!(OUTPUT), Some(c.step(&m, &r)));
            }
            #[cfg(feature = "reachable-panic")]
            {
                let table = [1.0f64, 2.0, 3.0];
                let i = read_volatile(addr_of!(INDEX));
                write_volatile(addr_of_mut!(SEGMENTS[0].omega_rad_s), table[i]);
            }
        }
    }
}
