//! # hst-ffi
//!
//! The deployable drive controller ([`hst_core::controller::DriveController`]),
//! the reference governor and the driving functions
//! ([`hst_core::driving::DrivingFunctions`]: pedals and lever to the
//! reference and the pressure cap) as a C component: `extern "C"` functions over `#[repr(C)]` structs, no
//! global state, no allocation (the caller provides the controller's
//! memory), no reachable panic. The C header `include/hst.h` is generated from
//! this file by cbindgen (the test `tests/header.rs` checks it is current).
//!
//! # Panics and `no_std`
//!
//! The crate is `#![no_std]` and never allocates. On bare-metal targets
//! (`target_os = "none"`, e.g. `thumbv7em-none-eabihf`, whose panic strategy
//! is `abort`) it defines a `#[panic_handler]` that loops forever: a static
//! library for such a target must contain one, and cargo builds the
//! `staticlib` crate type whenever it builds this crate, so the handler
//! cannot be left to the user (a Rust firmware uses `hst-core` directly).
//! No panic is reachable from the API: there is no unwrap, expect, panic,
//! slice indexing or integer arithmetic that can fail (clippy denies them
//! here), and the feature `panic-link-check` proves it at link time: the
//! handler then calls `hst_ffi_panic_is_reachable`, which no object defines,
//! so a final link of the static library that keeps any panic path fails.
//! On hosted targets the crate links `std`, which provides the handler, so
//! the host static library needs the system libraries `std` needs
//! (`-lm -lpthread -ldl` on Linux; `cargo rustc -p hst-ffi --lib --crate-type
//! staticlib -- --print native-static-libs` lists them).
//!
//! # Safety contract of the C API
//!
//! Every pointer argument may be null (that is reported as
//! [`HST_ERR_NULL`]); a non-null pointer must point to readable (or, for
//! outputs, writable) memory of the pointed-to type. Input and output
//! structs are read and written unaligned, so any address works. The
//! controller handle must be aligned to [`HST_CONTROLLER_ALIGN`] and hold at
//! least [`hst_controller_size`] bytes (a governor handle: aligned to
//! [`HST_GOVERNOR_ALIGN`], at least [`hst_governor_size`] bytes; a driving
//! handle: aligned to [`HST_DRIVING_ALIGN`], at least [`hst_driving_size`]
//! bytes); it must not
//! be used from two threads or interrupt levels at the same time (no
//! function takes a lock).
#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing,
    clippy::arithmetic_side_effects,
    clippy::undocumented_unsafe_blocks
)]
#![warn(missing_docs)]
// The C names are the Rust names: what the header shows is what this file says.
#![allow(non_camel_case_types)]

#[cfg(not(target_os = "none"))]
extern crate std;

use core::ffi::c_char;
use core::mem::{align_of, size_of};

use hst_core::controller::{
    ConfigError, ConfigField, ControllerConfig, DriveController, Law, Measurements, Requirement,
    Status, StepOutput,
};
use hst_core::controller::{Estimator, TorqueFilter};
use hst_core::driving::{
    Direction, DriveState, DrivingConfig, DrivingConfigIssue, DrivingError, DrivingFunctions,
    DrivingOutput, DrivingRule, OperatorInput,
};
use hst_core::engine::MAX_CURVE_POINTS;
use hst_core::estimator::SpeedMethod;
use hst_core::governor::{GovernorConfig, GovernorError, GovernorInput, ReferenceGovernor};
use hst_core::kalman::KalmanConfig;
use hst_core::params::DriveParams;
use hst_core::pi::PiConfig;
use hst_core::smc::{SmcConfig, SuperTwisting, Switching};
use hst_core::supervisor::{sensor, SupervisionConfig};
use hst_core::trajectory::{Segment, SpeedReference, SpeedTrajectory};

#[cfg(all(target_os = "none", not(feature = "panic-link-check")))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    // Unreachable from the C API; a watchdog resets an ECU that got here.
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(all(target_os = "none", feature = "panic-link-check"))]
extern "C" {
    /// Deliberately undefined: see the `panic-link-check` feature.
    fn hst_ffi_panic_is_reachable() -> !;
}

#[cfg(all(target_os = "none", feature = "panic-link-check"))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    // SAFETY: a final link that keeps this call fails (undefined symbol);
    // one that succeeds has proved the call unreachable.
    unsafe { hst_ffi_panic_is_reachable() }
}

// ---------------------------------------------------------------------------
// Memory
// ---------------------------------------------------------------------------

/// Bytes of memory a controller needs (an upper bound for every target; the
/// exact figure of this build is hst_controller_size()). Provide it, aligned
/// to HST_CONTROLLER_ALIGN, e.g. `static uint64_t mem[HST_CONTROLLER_SIZE / 8];`.
/// The library never allocates. (2696 bytes are used on x86_64 and 2688 on
/// Cortex-M with the Kalman filter's state; the rest is headroom, so that
/// the state may grow without a new figure here.)
pub const HST_CONTROLLER_SIZE: usize = 3072;

/// Alignment, in bytes, the controller memory must have.
pub const HST_CONTROLLER_ALIGN: usize = 8;

/// A controller: opaque, it lives in memory the caller provides (at least
/// HST_CONTROLLER_SIZE bytes aligned to HST_CONTROLLER_ALIGN; cast that
/// memory to `hst_controller *`) and is set up by hst_controller_init. It
/// holds no pointers: the bytes may be copied to make a second controller in
/// the same state.
pub struct hst_controller {
    _opaque: [u8; 0],
}

/// What the caller's memory holds after `hst_controller_init`.
#[repr(C)]
struct Slot {
    /// [`MAGIC`] once initialised.
    magic: u64,
    /// Status bits of the last step.
    status: u32,
    /// Latched fault mask of the last step.
    fault: u8,
    controller: DriveController,
}

/// "HSTCTRL1": marks memory that `hst_controller_init` has set up.
const MAGIC: u64 = 0x4853_5443_5452_4c31;

const _: () = assert!(size_of::<Slot>() <= HST_CONTROLLER_SIZE);
const _: () = assert!(align_of::<Slot>() <= HST_CONTROLLER_ALIGN);
const _: () = assert!(HST_CONTROLLER_SIZE.is_multiple_of(HST_CONTROLLER_ALIGN));

/// The bytes a controller needs in this build (≤ HST_CONTROLLER_SIZE): a
/// start-up check that the header and the library agree.
#[no_mangle]
pub extern "C" fn hst_controller_size() -> usize {
    size_of::<Slot>()
}

/// The alignment, in bytes, a controller's memory needs in this build
/// (≤ HST_CONTROLLER_ALIGN).
#[no_mangle]
pub extern "C" fn hst_controller_align() -> usize {
    align_of::<Slot>()
}

// ---------------------------------------------------------------------------
// Return codes
// ---------------------------------------------------------------------------

/// Return codes: HST_OK (0) or a negative error (an int32_t in C).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum hst_status {
    /// Success.
    HST_OK = 0,
    /// A pointer argument is null.
    HST_ERR_NULL = -1,
    /// The controller memory is smaller than hst_controller_size() (the
    /// governor memory than hst_governor_size(), the driving functions'
    /// than hst_driving_size()).
    HST_ERR_BUFFER_TOO_SMALL = -2,
    /// The controller memory is not aligned to HST_CONTROLLER_ALIGN (the
    /// governor memory to HST_GOVERNOR_ALIGN, the driving functions' to
    /// HST_DRIVING_ALIGN, the segments of hst_governor_step to the
    /// alignment of hst_segment).
    HST_ERR_MISALIGNED = -3,
    /// The controller memory has not been set up by a successful
    /// hst_controller_init (the governor memory by hst_governor_init, the
    /// driving functions' by hst_driving_init), or has been overwritten since.
    HST_ERR_NOT_INITIALISED = -4,
    /// Configuration: a value that must be finite and > 0 is not.
    HST_ERR_CONFIG_NOT_POSITIVE = -5,
    /// Configuration: a value that must be finite and ≥ 0 is not.
    HST_ERR_CONFIG_NEGATIVE = -6,
    /// Configuration: a value lies outside its range of physically
    /// meaningful values (the "Range:" of each hst_config and
    /// hst_governor_config field, e.g. inertia_kg_m2 within [1e-5, 1e6];
    /// NaN lies in none), or breaks a rule
    /// that involves another field (u_md not in [motor_min_displacement, 1],
    /// an observer decay rate × sample_time_s ≥ 1,
    /// supervision_pressure_max_pa not above supervision_pressure_min_pa),
    /// or breaks the "Rule:" of an hst_driving_config field that is neither
    /// "> 0" nor "≥ 0" (pedal_dead_band, pedal_exponent,
    /// anti_stall_onset_rad_s, full_load, curve_len).
    HST_ERR_CONFIG_OUT_OF_RANGE = -7,
    /// Configuration: `law`, `switching`, `speed_method`, `estimator` or
    /// `reference_torque_filter` is not one of its HST_LAW_*,
    /// HST_SWITCHING_*, HST_SPEED_*, HST_ESTIMATOR_*, HST_TORQUE_FILTER_* values.
    HST_ERR_CONFIG_UNKNOWN_ENUM = -8,
    /// Configuration: rejected for a reason without a code of its own (no
    /// rule of this version gives it; kept so that the codes stay as they are).
    HST_ERR_CONFIG_INVALID = -9,
    /// hst_controller_step: a value of the speed reference is NaN or
    /// infinite. The controller has not run (its state is unchanged, `out`
    /// untouched): the caller must hold its actuators safe itself.
    /// hst_governor_step: initial_omega_rad_s or t_s is NaN or infinite, or
    /// the re-timed reference came out so (a plan of values near the largest
    /// double): the governor has not advanced, the outputs are untouched.
    /// hst_driving_init, hst_driving_reset: omega0_rad_s is NaN or infinite
    /// (nothing set up, nothing reset); hst_driving_step: the reference
    /// came out so: the driving functions have not advanced, `out` is
    /// untouched.
    HST_ERR_REFERENCE_NOT_FINITE = -10,
    /// hst_governor_step: a segment of the plan is not one: from_s or to_s
    /// is not finite, to_s is not after from_s, the segment starts before
    /// the one before it ends, or omega_rad_s is not finite. The governor
    /// has not run (its state is unchanged, the outputs untouched).
    HST_ERR_SEGMENT_INVALID = -11,
    /// hst_governor_step: n_segments is above HST_GOVERNOR_MAX_SEGMENTS.
    /// The governor has not run (its state is unchanged, the outputs
    /// untouched).
    HST_ERR_TOO_MANY_SEGMENTS = -12,
}

use hst_status::*;

impl hst_status {
    /// Every return code.
    pub const ALL: [hst_status; 13] = [
        HST_OK,
        HST_ERR_NULL,
        HST_ERR_BUFFER_TOO_SMALL,
        HST_ERR_MISALIGNED,
        HST_ERR_NOT_INITIALISED,
        HST_ERR_CONFIG_NOT_POSITIVE,
        HST_ERR_CONFIG_NEGATIVE,
        HST_ERR_CONFIG_OUT_OF_RANGE,
        HST_ERR_CONFIG_UNKNOWN_ENUM,
        HST_ERR_CONFIG_INVALID,
        HST_ERR_REFERENCE_NOT_FINITE,
        HST_ERR_SEGMENT_INVALID,
        HST_ERR_TOO_MANY_SEGMENTS,
    ];

    /// The code with this value, if there is one.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as i32 == code)
    }

    /// The name of the code, as in the header.
    pub const fn name(self) -> &'static core::ffi::CStr {
        match self {
            HST_OK => c"HST_OK",
            HST_ERR_NULL => c"HST_ERR_NULL",
            HST_ERR_BUFFER_TOO_SMALL => c"HST_ERR_BUFFER_TOO_SMALL",
            HST_ERR_MISALIGNED => c"HST_ERR_MISALIGNED",
            HST_ERR_NOT_INITIALISED => c"HST_ERR_NOT_INITIALISED",
            HST_ERR_CONFIG_NOT_POSITIVE => c"HST_ERR_CONFIG_NOT_POSITIVE",
            HST_ERR_CONFIG_NEGATIVE => c"HST_ERR_CONFIG_NEGATIVE",
            HST_ERR_CONFIG_OUT_OF_RANGE => c"HST_ERR_CONFIG_OUT_OF_RANGE",
            HST_ERR_CONFIG_UNKNOWN_ENUM => c"HST_ERR_CONFIG_UNKNOWN_ENUM",
            HST_ERR_CONFIG_INVALID => c"HST_ERR_CONFIG_INVALID",
            HST_ERR_REFERENCE_NOT_FINITE => c"HST_ERR_REFERENCE_NOT_FINITE",
            HST_ERR_SEGMENT_INVALID => c"HST_ERR_SEGMENT_INVALID",
            HST_ERR_TOO_MANY_SEGMENTS => c"HST_ERR_TOO_MANY_SEGMENTS",
        }
    }
}

/// The name of a return code ("HST_OK", "HST_ERR_NULL", ...), a static
/// NUL-terminated string; "HST_ERR_UNKNOWN" for a code that is none of them.
#[no_mangle]
pub extern "C" fn hst_error_name(code: i32) -> *const c_char {
    hst_status::from_code(code)
        .map_or(c"HST_ERR_UNKNOWN", hst_status::name)
        .as_ptr()
}

// ---------------------------------------------------------------------------
// Enumerations of the configuration (int32_t fields)
// ---------------------------------------------------------------------------

/// hst_config.law: the paper's sliding-mode control with the disturbance
/// observer's estimates in the law and in the pressure reference.
pub const HST_LAW_SMC_OBSERVER: i32 = 0;
/// hst_config.law: the same sliding-mode law with the nominal model's
/// leakage and friction instead of the observer's estimates.
pub const HST_LAW_SMC: i32 = 1;
/// hst_config.law: feed-forward and error dynamics with the observer, no
/// switching term (uses smc_lambda_*).
pub const HST_LAW_INVERSE_DYNAMICS: i32 = 2;
/// hst_config.law: second-order sliding mode (super_twisting_* gains, the
/// boundary layers smc_boundary_layer_* as the scales of s), with the observer.
pub const HST_LAW_SUPER_TWISTING: i32 = 3;
/// hst_config.law: the industrial gain-scheduled PI with flow feed-forward
/// and pressure-feedback damping (pi_* gains).
pub const HST_LAW_PI_SCHEDULED: i32 = 4;

/// hst_config.switching (HST_LAW_SMC_OBSERVER, HST_LAW_SMC): k·sat(s/Φ)
/// with the layers smc_boundary_layer_p_pa_per_s and smc_boundary_layer_m_rad_per_s2.
pub const HST_SWITCHING_BOUNDARY_LAYER: i32 = 0;
/// hst_config.switching (HST_LAW_SMC_OBSERVER, HST_LAW_SMC): k·sgn(s), the
/// paper's eq. 35 (more chattering).
pub const HST_SWITCHING_SIGN: i32 = 1;

/// hst_config.speed_method: second-order angle tracking observer on the
/// encoder with the model's acceleration as feed-forward (the default).
pub const HST_SPEED_TRACKING_OBSERVER: i32 = 0;
/// hst_config.speed_method: encoder counts differenced over one sample (for
/// comparison only: ±2π/(N·T_s) quantisation noise).
pub const HST_SPEED_DIFFERENCE: i32 = 1;

/// hst_config.estimator: the paper's front end (the default): the measured
/// p_A − p_B, ω̂_M from the encoder's tracking loop (speed_method) and q̂_U,
/// τ̂_U from the disturbance observer (observer_s_b1_per_s, observer_s_b2_per_s).
pub const HST_ESTIMATOR_PAPER: i32 = 0;
/// hst_config.estimator: the extended Kalman filter on the drive's model:
/// Δp̂, ω̂_M, q̂_U and τ̂_U from both line pressures, the encoder, the tilt
/// angles and the pump speed (its noise settings: the kalman_* fields).
pub const HST_ESTIMATOR_KALMAN: i32 = 1;

/// hst_config.reference_torque_filter: a first-order low-pass on τ̂_U where
/// it enters Δp_d (the default); its derivatives are neglected in Δṗ_d and
/// Δp̈_d, as in the paper.
pub const HST_TORQUE_FILTER_FIRST_ORDER: i32 = 0;
/// hst_config.smc_pressure_priority: off, as in the paper (the default).
pub const HST_PRESSURE_PRIORITY_OFF: i32 = 0;
/// hst_config.smc_pressure_priority: on (`controller.smc.pressure_priority`
/// of a scenario, its default).
pub const HST_PRESSURE_PRIORITY_ON: i32 = 1;
/// hst_config.reference_torque_filter: the critically damped low-pass
/// 1/(1 + s·T_f)², whose derivatives enter Δṗ_d and Δp̈_d.
pub const HST_TORQUE_FILTER_CRITICALLY_DAMPED: i32 = 1;

// ---------------------------------------------------------------------------
// Status bits and sensor masks
// ---------------------------------------------------------------------------

/// hst_output.status: u_p was limited to [−1, 1].
pub const HST_STATUS_PUMP_SATURATED: u32 = 1u32 << 0;
/// hst_output.status: u_m was limited to [motor_min_displacement, 1].
pub const HST_STATUS_MOTOR_SATURATED: u32 = 1u32 << 1;
/// hst_output.status: |Δp_d| was limited to dp_ref_max_pa (the reference
/// asks for more acceleration than the circuit can give; the speed lags).
pub const HST_STATUS_DP_REF_LIMITED: u32 = 1u32 << 2;
/// hst_output.status: the speed estimate has seen at least one encoder
/// difference (clear on the first sample after init or reset).
pub const HST_STATUS_SPEED_VALID: u32 = 1u32 << 3;
/// hst_output.status: a measurement was rejected at this sample
/// (hst_output.rejected names the sensors).
pub const HST_STATUS_REJECTED: u32 = 1u32 << 4;
/// hst_output.status: a fault is latched (hst_output.fault names the
/// sensors): the controller is in its safe state and uses no measurement;
/// the commands ramp u_p to 0 and u_m to 1 within
/// supervision_ramp_to_neutral_s. Only hst_controller_reset (or a new
/// hst_controller_init) clears it.
pub const HST_STATUS_FAULT: u32 = 1u32 << 5;
/// hst_controller_status(): the handle is null, misaligned or not initialised.
pub const HST_STATUS_NOT_INITIALISED: u32 = 1u32 << 31;

/// Sensor mask bit (hst_output.rejected, hst_output.fault): line pressure A.
pub const HST_SENSOR_PRESSURE_A: u8 = 1 << 0;
/// Sensor mask bit: line pressure B.
pub const HST_SENSOR_PRESSURE_B: u8 = 1 << 1;
/// Sensor mask bit: motor encoder.
pub const HST_SENSOR_ENCODER: u8 = 1 << 2;
/// Sensor mask bit: pump tilt angle.
pub const HST_SENSOR_PUMP_ANGLE: u8 = 1 << 3;
/// Sensor mask bit: motor tilt angle.
pub const HST_SENSOR_MOTOR_ANGLE: u8 = 1 << 4;
/// Sensor mask bit: pump (engine) speed.
pub const HST_SENSOR_PUMP_SPEED: u8 = 1 << 5;
/// Sensor mask bit: the measurements contradict the model (the disturbance
/// observer's estimates left their plausible range): a pressure or speed
/// signal that is wrong but within its range. Also set when an intermediate
/// of the step came out non-finite (e.g. from a reference near the largest
/// double): the commands are then the safe ramp, never NaN.
pub const HST_SENSOR_MODEL: u8 = 1 << 6;
/// hst_controller_fault(): the handle is null, misaligned or not initialised
/// (no sensor uses this bit).
pub const HST_FAULT_INVALID_HANDLE: u8 = 1 << 7;

const _: () = {
    assert!(HST_SENSOR_PRESSURE_A == sensor::PRESSURE_A);
    assert!(HST_SENSOR_PRESSURE_B == sensor::PRESSURE_B);
    assert!(HST_SENSOR_ENCODER == sensor::ENCODER);
    assert!(HST_SENSOR_PUMP_ANGLE == sensor::PUMP_ANGLE);
    assert!(HST_SENSOR_MOTOR_ANGLE == sensor::MOTOR_ANGLE);
    assert!(HST_SENSOR_PUMP_SPEED == sensor::PUMP_SPEED);
    assert!(HST_SENSOR_MODEL == sensor::MODEL);
};

// ---------------------------------------------------------------------------
// Structs
// ---------------------------------------------------------------------------

/// Configuration of a controller, SI units (the unit ends each name; no unit:
/// dimensionless). hst_config_default fills the reference
/// vehicle (Rexroth A4VG 56 pump, A6VM 80 motor, 6 t vehicle) with the
/// smc-observer gains of the `paper` scenario as scenario format 1 meant it
/// (the paper's front end, the first-order torque filter, no pressure
/// priority, λ_P 30, λ_M 20). Integer fields named `law`, `switching`,
/// `speed_method`, `estimator` and `reference_torque_filter` take the
/// HST_LAW_*, HST_SWITCHING_*, HST_SPEED_*, HST_ESTIMATOR_* and
/// HST_TORQUE_FILTER_* values.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct hst_config {
    // --- the nominal model the controller is designed on -------------------
    /// Ṽ_P: pump displacement at normalised angle 1, per radian, m³/rad.
    /// Range: [1e-8, 0.1] m³/rad.
    pub pump_displacement_m3_per_rad: f64,
    /// Ṽ_M: motor displacement at normalised angle 1, per radian, m³/rad.
    /// Range: [1e-8, 0.1] m³/rad.
    pub motor_displacement_m3_per_rad: f64,
    /// C_H = V/β: hydraulic capacitance of one line, m³/Pa.
    /// Range: [1e-15, 1e-6] m³/Pa.
    pub capacitance_m3_per_pa: f64,
    /// k_IL: internal (cross-port) leakage coefficient, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub internal_leakage_m3_per_s_pa: f64,
    /// k_ELA: external leakage of line A, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub external_leakage_a_m3_per_s_pa: f64,
    /// k_ELB: external leakage of line B, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub external_leakage_b_m3_per_s_pa: f64,
    /// p_c: charge pressure that holds the low-pressure line (gauge), Pa.
    /// Also the supervision's low-line reference.
    /// Range: [0, 1e7] Pa.
    pub charge_pressure_pa: f64,
    /// T̂_uP: time constant of the pump's swashplate servo, s.
    /// Range: [1e-4, 10] s.
    pub pump_time_constant_s: f64,
    /// T̂_uM: time constant of the motor's bent-axis servo, s.
    /// Range: [1e-4, 10] s.
    pub motor_time_constant_s: f64,
    /// ε_M: lower stop of the normalised motor angle. Also the
    /// supervision's lower motor-angle limit.
    /// Range: [0.001, 0.999].
    pub motor_min_displacement: f64,
    /// J_V: inertia of vehicle and drive train at the motor shaft, kg·m².
    /// Range: [1e-5, 1e6] kg·m².
    pub inertia_kg_m2: f64,
    /// d_V: viscous damping at the motor shaft, N·m·s/rad.
    /// Range: [0, 1e6] N·m·s/rad.
    pub damping_nm_s_per_rad: f64,
    /// τ_Mf: Coulomb friction of the motor, N·m.
    /// Range: [0, 1e7] N·m.
    pub motor_friction_nm: f64,
    /// τ_gf: Coulomb friction of the gearbox at the motor shaft, N·m.
    /// Range: [0, 1e7] N·m.
    pub gearbox_friction_nm: f64,
    /// i_g: gearbox ratio (the gearbox friction switches with ω_M/i_g).
    /// Range: [0.01, 1000].
    pub gearbox_ratio: f64,
    /// ε: smoothing speed of the friction's tanh, rad/s.
    /// Range: [1e-6, 1000] rad/s.
    pub friction_smoothing_rad_s: f64,
    /// τ_L/(i_a i_g): load torque at the motor shaft, N·m.
    /// Range: [-1e7, 1e7] N·m.
    pub load_torque_nm: f64,

    // --- sampling and law ---------------------------------------------------
    /// T_s: the controller's sample time, s. hst_controller_step must be
    /// called once every sample_time_s, at a fixed rate.
    /// Range: [1e-5, 0.1] s.
    pub sample_time_s: f64,
    /// The control law: an HST_LAW_* value.
    pub law: i32,
    /// The switching term of HST_LAW_SMC_OBSERVER and HST_LAW_SMC: an
    /// HST_SWITCHING_* value (ignored by the other laws).
    pub switching: i32,

    // --- sliding-mode gains (every law but HST_LAW_PI_SCHEDULED) ------------
    /// λ_P of the pressure loop, 1/s.
    /// Range: [0.001, 1e5] 1/s.
    pub smc_lambda_p_per_s: f64,
    /// λ_M of the speed loop, 1/s.
    /// Range: [0.001, 1e5] 1/s.
    pub smc_lambda_m_per_s: f64,
    /// η_P: reaching rate of s_P, Pa/s².
    /// Range: [0, 1e18] Pa/s².
    pub smc_eta_p_pa_per_s2: f64,
    /// η_M: reaching rate of s_M, rad/s³.
    /// Range: [0, 1e14] rad/s³.
    pub smc_eta_m_rad_per_s3: f64,
    /// ρ_min: smallest admitted ratio of true to nominal actuator time constant.
    /// Range: [0.01, 1].
    pub smc_time_constant_ratio_min: f64,
    /// ρ_max: largest admitted ratio of true to nominal actuator time constant.
    /// Range: [1, 100].
    pub smc_time_constant_ratio_max: f64,
    /// Φ_P: boundary layer of s_P (and the scale of s_P for super-twisting), Pa/s.
    /// Range: [0.001, 1e13] Pa/s.
    pub smc_boundary_layer_p_pa_per_s: f64,
    /// Φ_M: boundary layer of s_M (and the scale of s_M for super-twisting), rad/s².
    /// Range: [1e-6, 1e9] rad/s².
    pub smc_boundary_layer_m_rad_per_s2: f64,
    /// Δp_min of the damped inverse of the motor gain (g_M → 0 at Δp = 0), Pa.
    /// Range: [1, 1e7] Pa.
    pub smc_motor_gain_dp_min_pa: f64,
    /// Pressure first (HST_PRESSURE_PRIORITY_*): while the pump is at its
    /// stop, the motor's command moves only as far as the pump can supply
    /// the flow it changes. HST_PRESSURE_PRIORITY_OFF (the default) as in
    /// the paper.
    pub smc_pressure_priority: i32,

    // --- super-twisting gains (HST_LAW_SUPER_TWISTING) ------------------------
    /// a_P, Pa/s².
    /// Range: [0, 1e18] Pa/s².
    pub super_twisting_alpha_p_pa_per_s2: f64,
    /// b_P, Pa/s³.
    /// Range: [0, 1e23] Pa/s³.
    pub super_twisting_beta_p_pa_per_s3: f64,
    /// a_M, rad/s³.
    /// Range: [0, 1e14] rad/s³.
    pub super_twisting_alpha_m_rad_per_s3: f64,
    /// b_M, rad/s⁴.
    /// Range: [0, 1e19] rad/s⁴.
    pub super_twisting_beta_m_rad_per_s4: f64,

    // --- scheduled PI gains (HST_LAW_PI_SCHEDULED) ----------------------------
    /// K_p at standstill (flow-equivalent rad/s per rad/s of speed error).
    /// Range: [0, 1e4].
    pub pi_kp_low: f64,
    /// K_p at and above the corner speed.
    /// Range: [0, 1e4].
    pub pi_kp_high: f64,
    /// K_i at standstill, 1/s.
    /// Range: [0, 1e4] 1/s.
    pub pi_ki_low_per_s: f64,
    /// K_i at and above the corner speed, 1/s.
    /// Range: [0, 1e4] 1/s.
    pub pi_ki_high_per_s: f64,
    /// Corner speed as a fraction of the speed at full pump stroke and full
    /// motor displacement.
    /// Range: [0.01, 10].
    pub pi_corner_fraction: f64,
    /// K_d: pump command per Pa of high-passed pressure, 1/Pa.
    /// Range: [0, 0.001] 1/Pa.
    pub pi_pressure_damping_per_pa: f64,
    /// T_d: time constant of the pressure high-pass, s.
    /// Range: [1e-4, 1000] s.
    pub pi_damping_filter_s: f64,

    // --- front end: observer, speed estimator, pressure reference -----------
    /// Which front end estimates Δp, ω_M, q_U and τ_U: an HST_ESTIMATOR_*
    /// value. HST_ESTIMATOR_KALMAN uses the kalman_* fields instead of
    /// observer_s_b*_per_s and the speed estimator's settings.
    pub estimator: i32,
    /// How τ̂_U is smoothed where it enters Δp_d (time constant
    /// reference_torque_filter_s): an HST_TORQUE_FILTER_* value.
    pub reference_torque_filter: i32,
    /// s_B1: decay rate of the leakage estimation error, 1/s (s_B1·T_s < 1).
    /// Range: [0.001, 1e5] 1/s.
    pub observer_s_b1_per_s: f64,
    /// s_B2: decay rate of the torque estimation error, 1/s (s_B2·T_s < 1).
    /// Range: [0.001, 1e5] 1/s.
    pub observer_s_b2_per_s: f64,
    /// Encoder resolution, counts per motor revolution.
    /// Range: [1, 1e8].
    pub encoder_counts_per_rev: u32,
    /// How the speed is obtained from the encoder: an HST_SPEED_* value.
    pub speed_method: i32,
    /// ω_b: bandwidth of the speed estimator, rad/s.
    /// Range: [0.01, 1e5] rad/s.
    pub speed_estimator_bandwidth_rad_s: f64,
    /// ω_f: bandwidth of the pump-speed estimator, rad/s: ω̂_P and ω̇̂_P
    /// (for the law's f_P1) from pump_speed_rad_s by a second-order tracking
    /// loop, so that steps and noise of an engine-speed signal (e.g. J1939,
    /// 0.125 rpm) are not differentiated.
    /// Range: [0.01, 1e5] rad/s.
    pub pump_speed_estimator_bandwidth_rad_s: f64,
    /// u_Md: the desired motor input of the pressure reference, in
    /// [motor_min_displacement, 1].
    /// Range: [0.001, 1].
    pub u_md: f64,
    /// Largest |Δp_d|, Pa (below the relief setting).
    /// Range: [1e4, 1e8] Pa.
    pub dp_ref_max_pa: f64,
    /// Time constant of the low-pass on τ̂_U where it enters Δp_d, s (0: none).
    /// Range: [0, 100] s.
    pub reference_torque_filter_s: f64,

    // --- Kalman filter (HST_ESTIMATOR_KALMAN; checked only then) -------------
    /// σ_p: standard deviation of each line-pressure sensor as the filter
    /// assumes it, Pa.
    /// Range: [1, 1e7] Pa.
    pub kalman_pressure_noise_std_pa: f64,
    /// √S_q: intensity of the random walk of the leakage flow's deviation
    /// from the nominal model, m³/s per √s.
    /// Range: [0, 10] m³/s/√s.
    pub kalman_leakage_walk_m3_s_per_sqrt_s: f64,
    /// √S_k: intensity of the random walk of the leakage coefficient's
    /// deviation (a leak that grows with Δp), m³/(s·Pa) per √s.
    /// Range: [0, 1e-9] m³/(s·Pa)/√s.
    pub kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s: f64,
    /// √S_τ: intensity of the random walk of the torque's deviation, N·m per √s.
    /// Range: [0, 1e8] N·m/√s.
    pub kalman_torque_walk_nm_per_sqrt_s: f64,
    /// √S_r: intensity of the random walk of the torque deviation's rate,
    /// N·m/s per √s.
    /// Range: [0, 1e10] N·m/s/√s.
    pub kalman_torque_rate_walk_nm_s_per_sqrt_s: f64,
    /// h: the likelihood ratio of the Δp innovations above which the filter
    /// takes them for a step of the leakage (1e12: never).
    /// Range: [1, 1e12].
    pub kalman_leakage_jump_threshold: f64,

    // --- supervision: plausibility limits and the safe reaction -------------
    /// Lowest plausible line pressure (gauge), Pa.
    /// Range: [-1e6, 1e8] Pa.
    pub supervision_pressure_min_pa: f64,
    /// Highest plausible line pressure, Pa, above supervision_pressure_min_pa.
    /// Range: [-1e6, 1e8] Pa.
    pub supervision_pressure_max_pa: f64,
    /// Allowed deviation of the low line from charge_pressure_pa, Pa.
    /// Range: [1, 1e8] Pa.
    pub supervision_low_line_tolerance_pa: f64,
    /// Allowed excursion of a tilt angle beyond its stops (normalised).
    /// Range: [0, 1].
    pub supervision_angle_tolerance: f64,
    /// Highest plausible pump speed, rad/s.
    /// Range: [1, 1e4] rad/s.
    pub supervision_pump_speed_max_rad_s: f64,
    /// Most encoder counts one sample may advance.
    /// Range: [1, 1e9].
    pub supervision_encoder_max_step_counts: u32,
    /// How long a reading may stay bit-identical while it should move, s.
    /// Range: [1e-4, 1e6] s.
    pub supervision_frozen_time_s: f64,
    /// Time in which the commands ramp to the safe state after a fault, s.
    /// Range: [0, 1000] s.
    pub supervision_ramp_to_neutral_s: f64,
    /// Largest plausible |q̂_U|, m³/s.
    /// Range: [1e-9, 10] m³/s.
    pub supervision_leakage_max_m3_s: f64,
    /// Largest plausible |τ̂_U|, N·m.
    /// Range: [0.001, 1e8] N·m.
    pub supervision_disturbance_torque_max_nm: f64,
}

/// What the ECU measures at a sample instant, SI.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_measurements {
    /// Pressure of line A (gauge), Pa.
    pub p_a_pa: f64,
    /// Pressure of line B (gauge), Pa.
    pub p_b_pa: f64,
    /// Motor encoder counter (may wrap: only differences are used), counts.
    pub encoder_count: i32,
    /// Measured normalised pump angle α̃_P, in [−1, 1].
    pub alpha_p: f64,
    /// Measured normalised motor angle α̃_M, in [motor_min_displacement, 1].
    pub alpha_m: f64,
    /// Pump (engine) speed ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

/// The desired motor speed ω_Md and its first three time derivatives at this
/// sample instant (a smooth trajectory: Δp_d needs ω⃛_Md).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_reference {
    /// ω_Md, rad/s.
    pub omega_rad_s: f64,
    /// ω̇_Md, rad/s².
    pub omega_dot_rad_s2: f64,
    /// ω̈_Md, rad/s³.
    pub omega_ddot_rad_s3: f64,
    /// ω⃛_Md, rad/s⁴.
    pub omega_dddot_rad_s4: f64,
}

/// What one step computed. u_p and u_m are always finite. While a fault is
/// latched (HST_STATUS_FAULT) the controller uses no measurement: the
/// commands ramp from the tilt angles measured 64 samples before the fault
/// (within their stops ± supervision_angle_tolerance) to u_p = 0, u_m = 1;
/// dp_pa, omega_hat_rad_s, q_u_hat_m3_s and tau_u_hat_nm are NaN and
/// dp_ref_*, s_p_pa_s, s_m_rad_s2 are 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_output {
    /// Pump valve command u_P in [−1, 1] (the normalised swashplate angle
    /// it asks for); apply it now and hold it until the next step.
    pub u_p: f64,
    /// Motor valve command u_M in [motor_min_displacement, 1]; apply it now
    /// and hold it until the next step.
    pub u_m: f64,
    /// HST_STATUS_* bits.
    pub status: u32,
    /// Sensors rejected at this sample (HST_SENSOR_* bits).
    pub rejected: u8,
    /// Sensors rejected since the last reset: non-zero while the fault is
    /// latched (HST_SENSOR_* bits).
    pub fault: u8,
    /// Δp_d, the pressure reference, Pa.
    pub dp_ref_pa: f64,
    /// dΔp_d/dt, Pa/s.
    pub dp_ref_dot_pa_s: f64,
    /// d²Δp_d/dt², Pa/s².
    pub dp_ref_ddot_pa_s2: f64,
    /// Δp = p_A − p_B used by the law, Pa.
    pub dp_pa: f64,
    /// ω̂_M, the estimated motor speed, rad/s.
    pub omega_hat_rad_s: f64,
    /// q̂_U, the estimated lumped leakage flow, m³/s (hst_governor_step's
    /// q_u_hat_m3_s at the next sample).
    pub q_u_hat_m3_s: f64,
    /// τ̂_U, the estimated lumped disturbance torque at the motor shaft, N·m
    /// (hst_governor_step's tau_u_hat_nm at the next sample).
    pub tau_u_hat_nm: f64,
    /// Sliding variable s_P, Pa/s (0 for HST_LAW_PI_SCHEDULED).
    pub s_p_pa_s: f64,
    /// Sliding variable s_M, rad/s² (0 for HST_LAW_PI_SCHEDULED).
    pub s_m_rad_s2: f64,
}

// ---------------------------------------------------------------------------
// Conversions (Rust API, used by the C functions and the tests)
// ---------------------------------------------------------------------------

/// Why an [`hst_config`] (or [`hst_governor_config`], [`hst_driving_config`],
/// or an argument of hst_driving_init) is rejected: the return code and the
/// name of the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigIssue {
    /// An HST_ERR_CONFIG_* code.
    pub code: hst_status,
    /// The field, e.g. `smc_lambda_p_per_s` of [`hst_config`].
    pub field: &'static str,
}

impl From<ConfigError> for ConfigIssue {
    /// The code of the requirement, and the C field the core's field is
    /// copied from ([`hst_config::to_controller_config`]).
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

/// The [`hst_config`] field a [`ControllerConfig`] field is copied from: the
/// inverse of [`hst_config::to_controller_config`].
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

impl Default for hst_config {
    /// The reference vehicle with the smc-observer gains: the `paper`
    /// scenario's plant and controller as format 1 meant them
    /// (`hst_sim::scenario::defaults_of_format(1)`), each converted to SI
    /// exactly as `hst_sim::scenario::Scenario::controller_config` does.
    fn default() -> Self {
        use core::f64::consts::TAU;
        // [plant], data-sheet units
        let pump_displacement_cc = 56.0;
        let motor_displacement_cc = 80.0;
        let line_volume_l = 2.0;
        let bulk_modulus_bar = 10000.0;
        let charge_pressure_bar = 20.0;
        let (ig, ia, r) = (2.5, 10.0, 0.6); // gearbox, axle ratio; wheel radius, m
        let (motor_inertia, gearbox_inertia, axle_inertia) = (0.008, 0.5, 1.0); // kg·m²
        let vehicle_mass_kg = 6000.0;
        let shaft_damping_nm_s_per_rad = 5.0;
        let rolling_resistance = 0.03;
        let gravity_m_s2 = 9.81;
        // [controller.smc] and [controller.super_twisting], bar-based
        let bar = 1e5;
        // [controller.kalman], L/min- and bar-based
        let l_min_bar = 1e-3 / 60.0 / 1e5;
        // [controller.supervision]
        let sample_time_s = 0.001;
        let encoder_counts_per_rev: u32 = 4096;
        let motor_speed_max_rad_s = 400.0;
        let encoder_max_step = libm::fmax(
            libm::ceil(
                motor_speed_max_rad_s * sample_time_s * f64::from(encoder_counts_per_rev) / TAU,
            ),
            1.0,
        ) as u32;
        Self {
            pump_displacement_m3_per_rad: pump_displacement_cc * 1e-6 / TAU,
            motor_displacement_m3_per_rad: motor_displacement_cc * 1e-6 / TAU,
            capacitance_m3_per_pa: line_volume_l * 1e-3 / (bulk_modulus_bar * 1e5),
            internal_leakage_m3_per_s_pa: 1.5e-12,
            external_leakage_a_m3_per_s_pa: 5e-13,
            external_leakage_b_m3_per_s_pa: 5e-13,
            charge_pressure_pa: charge_pressure_bar * 1e5,
            pump_time_constant_s: 0.1,
            motor_time_constant_s: 0.1,
            motor_min_displacement: 0.25,
            inertia_kg_m2: motor_inertia
                + gearbox_inertia / (ig * ig)
                + (axle_inertia + vehicle_mass_kg * r * r) / (ia * ia * ig * ig),
            damping_nm_s_per_rad: shaft_damping_nm_s_per_rad / (ig * ig),
            motor_friction_nm: 10.0,
            gearbox_friction_nm: 5.0,
            gearbox_ratio: ig,
            friction_smoothing_rad_s: 0.1,
            load_torque_nm: rolling_resistance * vehicle_mass_kg * gravity_m_s2 * r / (ia * ig),
            sample_time_s,
            law: HST_LAW_SMC_OBSERVER,
            switching: HST_SWITCHING_BOUNDARY_LAYER,
            smc_lambda_p_per_s: 30.0,
            smc_lambda_m_per_s: 20.0,
            smc_eta_p_pa_per_s2: 20000.0 * bar,
            smc_eta_m_rad_per_s3: 50.0,
            smc_time_constant_ratio_min: 0.5,
            smc_time_constant_ratio_max: 1.5,
            smc_boundary_layer_p_pa_per_s: 200.0 * bar,
            smc_boundary_layer_m_rad_per_s2: 5.0,
            smc_motor_gain_dp_min_pa: 5.0 * bar,
            smc_pressure_priority: HST_PRESSURE_PRIORITY_OFF,
            super_twisting_alpha_p_pa_per_s2: 20000.0 * bar,
            super_twisting_beta_p_pa_per_s3: 100000.0 * bar,
            super_twisting_alpha_m_rad_per_s3: 50.0,
            super_twisting_beta_m_rad_per_s4: 500.0,
            pi_kp_low: 0.5,
            pi_kp_high: 0.5,
            pi_ki_low_per_s: 1.0,
            pi_ki_high_per_s: 1.0,
            pi_corner_fraction: 0.9,
            pi_pressure_damping_per_pa: 0.002 * 1e-5,
            pi_damping_filter_s: 1.0,
            observer_s_b1_per_s: 300.0,
            observer_s_b2_per_s: 20.0,
            encoder_counts_per_rev,
            estimator: HST_ESTIMATOR_PAPER,
            reference_torque_filter: HST_TORQUE_FILTER_FIRST_ORDER,
            speed_method: HST_SPEED_TRACKING_OBSERVER,
            speed_estimator_bandwidth_rad_s: 60.0,
            pump_speed_estimator_bandwidth_rad_s: 50.0,
            u_md: 0.8,
            dp_ref_max_pa: 400.0 * 1e5,
            reference_torque_filter_s: 0.05,
            kalman_pressure_noise_std_pa: 0.1 * bar,
            kalman_leakage_walk_m3_s_per_sqrt_s: 0.05 * 1e-3 / 60.0,
            kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s: 0.0001 * l_min_bar,
            kalman_torque_walk_nm_per_sqrt_s: 1.0,
            kalman_torque_rate_walk_nm_s_per_sqrt_s: 20.0,
            kalman_leakage_jump_threshold: 25.0,
            supervision_pressure_min_pa: -1e5,
            supervision_pressure_max_pa: 600.0 * 1e5,
            supervision_low_line_tolerance_pa: 10.0 * 1e5,
            supervision_angle_tolerance: 0.05,
            supervision_pump_speed_max_rad_s: 3500.0 * TAU / 60.0,
            supervision_encoder_max_step_counts: encoder_max_step,
            supervision_frozen_time_s: 0.05,
            supervision_ramp_to_neutral_s: 3.0,
            supervision_leakage_max_m3_s: 30.0 * 1e-3 / 60.0,
            supervision_disturbance_torque_max_nm: 600.0,
        }
    }
}

impl hst_config {
    /// The core's configuration (not yet validated: see
    /// [`ControllerConfig::validate`]). Fails only on an unknown enum value.
    pub fn to_controller_config(&self) -> Result<ControllerConfig, ConfigIssue> {
        let c = self;
        let unknown = |field| ConfigIssue {
            code: HST_ERR_CONFIG_UNKNOWN_ENUM,
            field,
        };
        let phi_p = c.smc_boundary_layer_p_pa_per_s;
        let phi_m = c.smc_boundary_layer_m_rad_per_s2;
        let pressure_priority = match c.smc_pressure_priority {
            HST_PRESSURE_PRIORITY_OFF => false,
            HST_PRESSURE_PRIORITY_ON => true,
            _ => return Err(unknown("smc_pressure_priority")),
        };
        let smc = |switching: Switching, disturbance_compensation: bool| {
            Law::SlidingMode(SmcConfig {
                lambda_p_per_s: c.smc_lambda_p_per_s,
                lambda_m_per_s: c.smc_lambda_m_per_s,
                eta_p: c.smc_eta_p_pa_per_s2,
                eta_m: c.smc_eta_m_rad_per_s3,
                time_constant_ratio_min: c.smc_time_constant_ratio_min,
                time_constant_ratio_max: c.smc_time_constant_ratio_max,
                switching,
                motor_gain_dp_min_pa: c.smc_motor_gain_dp_min_pa,
                disturbance_compensation,
                pressure_priority,
            })
        };
        let configured = || match c.switching {
            HST_SWITCHING_BOUNDARY_LAYER => Ok(Switching::BoundaryLayer { phi_p, phi_m }),
            HST_SWITCHING_SIGN => Ok(Switching::Sign),
            _ => Err(unknown("switching")),
        };
        let law = match c.law {
            HST_LAW_SMC_OBSERVER => smc(configured()?, true),
            HST_LAW_SMC => smc(configured()?, false),
            HST_LAW_INVERSE_DYNAMICS => smc(Switching::Off, true),
            HST_LAW_SUPER_TWISTING => smc(
                Switching::SuperTwisting(SuperTwisting {
                    phi_p,
                    phi_m,
                    alpha_p: c.super_twisting_alpha_p_pa_per_s2,
                    beta_p: c.super_twisting_beta_p_pa_per_s3,
                    alpha_m: c.super_twisting_alpha_m_rad_per_s3,
                    beta_m: c.super_twisting_beta_m_rad_per_s4,
                }),
                true,
            ),
            HST_LAW_PI_SCHEDULED => Law::PiScheduled(PiConfig {
                kp_low: c.pi_kp_low,
                kp_high: c.pi_kp_high,
                ki_low_per_s: c.pi_ki_low_per_s,
                ki_high_per_s: c.pi_ki_high_per_s,
                corner_fraction: c.pi_corner_fraction,
                pressure_damping_per_pa: c.pi_pressure_damping_per_pa,
                damping_filter_s: c.pi_damping_filter_s,
            }),
            _ => return Err(unknown("law")),
        };
        let speed_method = match c.speed_method {
            HST_SPEED_TRACKING_OBSERVER => SpeedMethod::TrackingObserver,
            HST_SPEED_DIFFERENCE => SpeedMethod::Difference,
            _ => return Err(unknown("speed_method")),
        };
        let estimator = match c.estimator {
            HST_ESTIMATOR_PAPER => Estimator::Paper,
            HST_ESTIMATOR_KALMAN => Estimator::Kalman(KalmanConfig {
                pressure_noise_std_pa: c.kalman_pressure_noise_std_pa,
                leakage_walk_m3_s_per_sqrt_s: c.kalman_leakage_walk_m3_s_per_sqrt_s,
                torque_walk_nm_per_sqrt_s: c.kalman_torque_walk_nm_per_sqrt_s,
                torque_rate_walk_nm_s_per_sqrt_s: c.kalman_torque_rate_walk_nm_s_per_sqrt_s,
                leakage_coefficient_walk_m3_s_pa_per_sqrt_s: c
                    .kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s,
                leakage_jump_threshold: c.kalman_leakage_jump_threshold,
            }),
            _ => return Err(unknown("estimator")),
        };
        let reference_torque_filter = match c.reference_torque_filter {
            HST_TORQUE_FILTER_FIRST_ORDER => TorqueFilter::FirstOrder,
            HST_TORQUE_FILTER_CRITICALLY_DAMPED => TorqueFilter::CriticallyDamped,
            _ => return Err(unknown("reference_torque_filter")),
        };
        Ok(ControllerConfig {
            nominal: DriveParams {
                pump_displacement_m3_per_rad: c.pump_displacement_m3_per_rad,
                motor_displacement_m3_per_rad: c.motor_displacement_m3_per_rad,
                capacitance_m3_per_pa: c.capacitance_m3_per_pa,
                internal_leakage_m3_per_s_pa: c.internal_leakage_m3_per_s_pa,
                external_leakage_a_m3_per_s_pa: c.external_leakage_a_m3_per_s_pa,
                external_leakage_b_m3_per_s_pa: c.external_leakage_b_m3_per_s_pa,
                charge_pressure_pa: c.charge_pressure_pa,
                pump_time_constant_s: c.pump_time_constant_s,
                motor_time_constant_s: c.motor_time_constant_s,
                motor_min_displacement: c.motor_min_displacement,
                inertia_kg_m2: c.inertia_kg_m2,
                damping_nm_s_per_rad: c.damping_nm_s_per_rad,
                motor_friction_nm: c.motor_friction_nm,
                gearbox_friction_nm: c.gearbox_friction_nm,
                gearbox_ratio: c.gearbox_ratio,
                friction_smoothing_rad_s: c.friction_smoothing_rad_s,
                load_torque_nm: c.load_torque_nm,
            },
            sample_time_s: c.sample_time_s,
            law,
            estimator,
            observer_s_b1_per_s: c.observer_s_b1_per_s,
            observer_s_b2_per_s: c.observer_s_b2_per_s,
            encoder_counts_per_rev: c.encoder_counts_per_rev,
            speed_method,
            speed_estimator_bandwidth_rad_s: c.speed_estimator_bandwidth_rad_s,
            pump_speed_estimator_bandwidth_rad_s: c.pump_speed_estimator_bandwidth_rad_s,
            u_md: c.u_md,
            dp_ref_max_pa: c.dp_ref_max_pa,
            reference_torque_filter_s: c.reference_torque_filter_s,
            reference_torque_filter,
            supervision: SupervisionConfig {
                pressure_min_pa: c.supervision_pressure_min_pa,
                pressure_max_pa: c.supervision_pressure_max_pa,
                charge_pressure_pa: c.charge_pressure_pa,
                low_line_tolerance_pa: c.supervision_low_line_tolerance_pa,
                angle_tolerance: c.supervision_angle_tolerance,
                motor_min_displacement: c.motor_min_displacement,
                pump_speed_max_rad_s: c.supervision_pump_speed_max_rad_s,
                encoder_max_step: c.supervision_encoder_max_step_counts,
                frozen_time_s: c.supervision_frozen_time_s,
                ramp_to_neutral_s: c.supervision_ramp_to_neutral_s,
                leakage_max_m3_s: c.supervision_leakage_max_m3_s,
                disturbance_torque_max_nm: c.supervision_disturbance_torque_max_nm,
            },
        })
    }

    /// The core's configuration, validated.
    pub fn to_valid_controller_config(&self) -> Result<ControllerConfig, ConfigIssue> {
        let cfg = self.to_controller_config()?;
        cfg.validate()?;
        Ok(cfg)
    }
}

impl From<&hst_measurements> for Measurements {
    fn from(m: &hst_measurements) -> Self {
        Self {
            p_a_pa: m.p_a_pa,
            p_b_pa: m.p_b_pa,
            encoder_count: m.encoder_count,
            alpha_p: m.alpha_p,
            alpha_m: m.alpha_m,
            pump_speed_rad_s: m.pump_speed_rad_s,
        }
    }
}

impl From<&hst_reference> for SpeedReference {
    fn from(r: &hst_reference) -> Self {
        Self {
            omega_rad_s: r.omega_rad_s,
            omega_dot: r.omega_dot_rad_s2,
            omega_ddot: r.omega_ddot_rad_s3,
            omega_dddot: r.omega_dddot_rad_s4,
        }
    }
}

impl hst_reference {
    fn is_finite(&self) -> bool {
        self.omega_rad_s.is_finite()
            && self.omega_dot_rad_s2.is_finite()
            && self.omega_ddot_rad_s3.is_finite()
            && self.omega_dddot_rad_s4.is_finite()
    }
}

/// The HST_STATUS_* bits of a step's status.
pub fn status_bits(s: &Status) -> u32 {
    let bit = |on: bool, b: u32| if on { b } else { 0 };
    bit(s.pump_saturated, HST_STATUS_PUMP_SATURATED)
        | bit(s.motor_saturated, HST_STATUS_MOTOR_SATURATED)
        | bit(s.dp_ref_limited, HST_STATUS_DP_REF_LIMITED)
        | bit(s.speed_valid, HST_STATUS_SPEED_VALID)
        | bit(s.rejected != 0, HST_STATUS_REJECTED)
        | bit(s.fault != 0, HST_STATUS_FAULT)
}

impl From<&StepOutput> for hst_output {
    fn from(o: &StepOutput) -> Self {
        Self {
            u_p: o.u_p,
            u_m: o.u_m,
            status: status_bits(&o.status),
            rejected: o.status.rejected,
            fault: o.status.fault,
            dp_ref_pa: o.dp_ref.dp_pa,
            dp_ref_dot_pa_s: o.dp_ref.dp_dot,
            dp_ref_ddot_pa_s2: o.dp_ref.dp_ddot,
            dp_pa: o.dp_pa,
            omega_hat_rad_s: o.omega_hat_rad_s,
            q_u_hat_m3_s: o.disturbance.q_u_m3_s,
            tau_u_hat_nm: o.disturbance.tau_u_nm,
            s_p_pa_s: o.s_p,
            s_m_rad_s2: o.s_m,
        }
    }
}

// ---------------------------------------------------------------------------
// The C functions
// ---------------------------------------------------------------------------

/// Fills `*out` with the reference vehicle and the smc-observer gains of the
/// `paper` scenario as scenario format 1 meant it (converted to SI): the
/// paper's front end (HST_ESTIMATOR_PAPER), the first-order torque filter,
/// no pressure priority and the gains of then (λ_P 30, λ_M 20; the defaults
/// of `hst run` are tuned for the Kalman front end), and
/// kalman_* settings for a caller that selects HST_ESTIMATOR_KALMAN (σ_p 0.1 bar, leakage walk 0.05 L/min/√s,
/// coefficient walk 0.0001 L/min/bar/√s, torque walks 1 N·m/√s and
/// 20 N·m/s/√s, jump threshold 25). Does nothing if `out` is null.
///
/// # Safety
///
/// `out` is null or points to writable memory of an hst_config (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_config_default(out: *mut hst_config) {
    if !out.is_null() {
        // SAFETY: non-null, and the caller guarantees it is writable.
        unsafe { out.write_unaligned(hst_config::default()) };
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

/// Checks a configuration without making a controller: HST_OK, or the
/// HST_ERR_CONFIG_* code of the first bad field (HST_ERR_NULL if `cfg` is
/// null). If `field` is not null, the name of that hst_config field is
/// copied into it (e.g. "sample_time_s", "inertia_kg_m2",
/// "smc_lambda_p_per_s", "observer_s_b1_per_s"; NUL-terminated, at most
/// `field_size` bytes with the NUL; "" on success).
///
/// # Safety
///
/// `cfg` is null or points to a readable hst_config (any alignment); `field`
/// is null or points to `field_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn hst_config_check(
    cfg: *const hst_config,
    field: *mut c_char,
    field_size: usize,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { check_config(cfg, field, field_size, |c| c.to_valid_controller_config()) }
}

/// The body of a `*_check` function: HST_ERR_NULL for a null `cfg`, else
/// the code of `convert` on it, with the name of the field it is about (""
/// if none) copied to `field`.
///
/// # Safety
///
/// `cfg` is null or points to a readable `T` (any alignment); `field` is
/// null or points to `field_size` writable bytes.
unsafe fn check_config<T, R>(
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

/// Checks that `mem` can hold `needed` bytes aligned to `align`: HST_OK or
/// an error code.
fn check_storage<T>(mem: *const T, size: usize, align: usize, needed: usize) -> hst_status {
    if mem.is_null() {
        HST_ERR_NULL
    } else if !mem.addr().is_multiple_of(align) {
        HST_ERR_MISALIGNED
    } else if size < needed {
        HST_ERR_BUFFER_TOO_SMALL
    } else {
        HST_OK
    }
}

/// Checks that `mem` can hold a controller: HST_OK or an error code.
fn check_memory(mem: *const hst_controller, size: usize) -> hst_status {
    check_storage(mem, size, HST_CONTROLLER_ALIGN, size_of::<Slot>())
}

/// The memory behind a handle `p` as the slot `S` that an `*_init` marked
/// with `magic` (a u64, the slot's first field: `S` is repr(C)), if it did:
/// else the error of the pointer, its alignment to `align`, or
/// HST_ERR_NOT_INITIALISED. The one check behind the controller's, the
/// governor's and the driving functions' handles.
///
/// # Safety
///
/// `p` is null or points to readable memory of at least `size_of::<S>()`
/// bytes that nothing writes to during `'a`.
unsafe fn marked_slot<'a, H, S>(
    p: *const H,
    align: usize,
    magic: u64,
) -> Result<&'a S, hst_status> {
    match check_storage(p, size_of::<S>(), align, size_of::<S>()) {
        HST_OK => {}
        e => return Err(e),
    }
    let slot = p.cast::<S>();
    // SAFETY: non-null and aligned (checked), readable by the contract; the
    // first field is a u64 at offset 0 (repr(C)).
    let found = unsafe { slot.cast::<u64>().read() };
    if found != magic {
        return Err(HST_ERR_NOT_INITIALISED);
    }
    // SAFETY: the magic says the init function wrote an `S` here.
    Ok(unsafe { &*slot })
}

/// [`marked_slot`], mutable.
///
/// # Safety
///
/// As [`marked_slot`], and the memory is writable and not aliased during `'a`.
unsafe fn marked_slot_mut<'a, H, S>(
    p: *mut H,
    align: usize,
    magic: u64,
) -> Result<&'a mut S, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot::<H, S>(p, align, magic) }?;
    // SAFETY: checked pointer, alignment and the magic; the caller
    // guarantees exclusive, writable access.
    Ok(unsafe { &mut *p.cast::<S>() })
}

/// The controller behind a handle, if `hst_controller_init` set it up.
///
/// # Safety
///
/// As [`marked_slot`].
unsafe fn slot<'a>(c: *const hst_controller) -> Result<&'a Slot, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot(c, HST_CONTROLLER_ALIGN, MAGIC) }
}

/// [`slot`], mutable.
///
/// # Safety
///
/// As [`marked_slot_mut`].
unsafe fn slot_mut<'a>(c: *mut hst_controller) -> Result<&'a mut Slot, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot_mut(c, HST_CONTROLLER_ALIGN, MAGIC) }
}

/// Sets up a controller in the caller's memory `mem` of `mem_size` bytes
/// (at least hst_controller_size(), aligned to HST_CONTROLLER_ALIGN) from
/// `*cfg`. Returns HST_OK, HST_ERR_NULL (`mem` or `cfg` null),
/// HST_ERR_MISALIGNED, HST_ERR_BUFFER_TOO_SMALL (the memory is then not
/// touched), or an HST_ERR_CONFIG_* code (see hst_config_check for the
/// field): then `mem` is marked as not initialised, so that a controller that
/// was there before is no longer usable. The controller starts as after
/// hst_controller_reset. No allocation; `*cfg` is copied and not referenced
/// afterwards.
///
/// # Safety
///
/// `mem` is null or points to `mem_size` writable bytes not otherwise in use;
/// `cfg` is null or points to a readable hst_config (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_controller_init(
    mem: *mut hst_controller,
    mem_size: usize,
    cfg: *const hst_config,
) -> hst_status {
    match check_memory(mem, mem_size) {
        HST_OK => {}
        e => return e,
    }
    if cfg.is_null() {
        return HST_ERR_NULL;
    }
    let slot = mem.cast::<Slot>();
    // SAFETY: non-null, readable by the caller's contract; read unaligned.
    let cfg = unsafe { cfg.read_unaligned() };
    let made = cfg
        .to_controller_config()
        .and_then(|c| DriveController::new(c).map_err(ConfigIssue::from));
    match made {
        Ok(controller) => {
            // SAFETY: aligned, large enough and writable (checked / contract).
            unsafe {
                slot.write(Slot {
                    magic: MAGIC,
                    status: 0,
                    fault: 0,
                    controller,
                });
            }
            HST_OK
        }
        Err(issue) => {
            // SAFETY: aligned, at least 8 bytes and writable (checked / contract).
            unsafe { slot.cast::<u64>().write(0) };
            issue.code
        }
    }
}

/// One controller sample: the measurements `*m` taken at this sample instant
/// and the reference `*r` for it in, the commands and diagnostics out in
/// `*out`. Call it exactly once every sample_time_s, at a fixed rate, and
/// apply out->u_p and out->u_m at once; hold them until the next call (the
/// controller's observer, estimator and integrals assume this zero-order
/// hold). Returns HST_OK (`*out` written, also in the safe state: apply those
/// commands too), HST_ERR_NULL, HST_ERR_MISALIGNED, HST_ERR_NOT_INITIALISED
/// or HST_ERR_REFERENCE_NOT_FINITE (then nothing ran and `*out` is
/// untouched). Measurements are never an error: implausible ones are
/// rejected by the supervision (out->rejected, out->fault, HST_STATUS_*).
/// Runs in bounded time: no allocation, no loop whose length depends on data.
///
/// # Safety
///
/// `c` is null or an hst_controller (see hst_controller_init) not in use
/// elsewhere during the call; `m`, `r` are null or point to a readable
/// hst_measurements, hst_reference; `out` is null or points to a writable
/// hst_output (any alignment for the three).
#[no_mangle]
pub unsafe extern "C" fn hst_controller_step(
    c: *mut hst_controller,
    m: *const hst_measurements,
    r: *const hst_reference,
    out: *mut hst_output,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { step_with_cap(c, m, r, f64::INFINITY, out) }
}

/// hst_controller_step with |Δp_d| held to at most `dp_cap_pa` at this
/// sample as well as to dp_ref_max_pa: the cap of the driving functions
/// (inching, anti-stall; `hst_core::driving`), out->status then carrying
/// HST_STATUS_DP_REF_LIMITED where it bites. A cap that is not a number, or
/// negative, is 0 (no pressure asked for); INFINITY is hst_controller_step.
/// Returns as hst_controller_step; bounded time, no allocation.
///
/// # Safety
///
/// As hst_controller_step.
#[no_mangle]
pub unsafe extern "C" fn hst_controller_step_capped(
    c: *mut hst_controller,
    m: *const hst_measurements,
    r: *const hst_reference,
    dp_cap_pa: f64,
    out: *mut hst_output,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { step_with_cap(c, m, r, dp_cap_pa, out) }
}

/// The step of both: see hst_controller_step.
///
/// # Safety
///
/// As hst_controller_step.
unsafe fn step_with_cap(
    c: *mut hst_controller,
    m: *const hst_measurements,
    r: *const hst_reference,
    dp_cap_pa: f64,
    out: *mut hst_output,
) -> hst_status {
    // SAFETY: the caller's contract for `c`.
    let slot = match unsafe { slot_mut(c) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    if m.is_null() || r.is_null() || out.is_null() {
        return HST_ERR_NULL;
    }
    // SAFETY: non-null and readable by the contract; read unaligned.
    let (m, r) = unsafe { (m.read_unaligned(), r.read_unaligned()) };
    if !r.is_finite() {
        return HST_ERR_REFERENCE_NOT_FINITE;
    }
    let step = slot.controller.step_capped(
        &Measurements::from(&m),
        &SpeedReference::from(&r),
        dp_cap_pa,
    );
    let o = hst_output::from(&step);
    slot.status = o.status;
    slot.fault = o.fault;
    // SAFETY: non-null and writable by the contract; written unaligned.
    unsafe { out.write_unaligned(o) };
    HST_OK
}

/// Back to the state right after hst_controller_init (same configuration):
/// clears the estimator, observer, integrals and a latched fault. Returns
/// HST_OK, HST_ERR_NULL, HST_ERR_MISALIGNED or HST_ERR_NOT_INITIALISED.
///
/// # Safety
///
/// `c` is null or an hst_controller not in use elsewhere during the call.
#[no_mangle]
pub unsafe extern "C" fn hst_controller_reset(c: *mut hst_controller) -> hst_status {
    // SAFETY: the caller's contract for `c`.
    match unsafe { slot_mut(c) } {
        Ok(slot) => {
            slot.controller.reset();
            slot.status = 0;
            slot.fault = 0;
            HST_OK
        }
        Err(e) => e,
    }
}

/// The HST_STATUS_* bits of the last step (0 after init or reset);
/// HST_STATUS_NOT_INITIALISED if `c` is null, misaligned or not initialised.
///
/// # Safety
///
/// `c` is null or an hst_controller not written elsewhere during the call.
#[no_mangle]
pub unsafe extern "C" fn hst_controller_status(c: *const hst_controller) -> u32 {
    // SAFETY: the caller's contract for `c`.
    match unsafe { slot(c) } {
        Ok(slot) => slot.status,
        Err(_) => HST_STATUS_NOT_INITIALISED,
    }
}

/// The latched fault mask (HST_SENSOR_* bits) as of the last step: 0 while
/// no fault is latched; HST_FAULT_INVALID_HANDLE if `c` is null, misaligned
/// or not initialised.
///
/// # Safety
///
/// `c` is null or an hst_controller not written elsewhere during the call.
#[no_mangle]
pub unsafe extern "C" fn hst_controller_fault(c: *const hst_controller) -> u8 {
    // SAFETY: the caller's contract for `c`.
    match unsafe { slot(c) } {
        Ok(slot) => slot.fault,
        Err(_) => HST_FAULT_INVALID_HANDLE,
    }
}

// ---------------------------------------------------------------------------
// The reference governor
// ---------------------------------------------------------------------------

/// Bytes of memory a reference governor needs (an upper bound for every
/// target; the exact figure of this build is hst_governor_size()). Provide
/// it aligned to HST_GOVERNOR_ALIGN, e.g.
/// `static uint64_t gmem[HST_GOVERNOR_SIZE / 8];`. The library never
/// allocates. (184 bytes are used on x86_64 and on Cortex-M; the rest is
/// headroom, so that the state may grow without a new figure here.)
pub const HST_GOVERNOR_SIZE: usize = 512;

/// Alignment, in bytes, the governor memory must have.
pub const HST_GOVERNOR_ALIGN: usize = 8;

/// The most segments a plan passed to hst_governor_step may have (each step
/// costs time linear in the plan's segments: keep it short).
pub const HST_GOVERNOR_MAX_SEGMENTS: usize = 1024;

/// A reference governor: opaque, it lives in memory the caller provides (at
/// least HST_GOVERNOR_SIZE bytes aligned to HST_GOVERNOR_ALIGN; cast that
/// memory to `hst_governor *`) and is set up by hst_governor_init. It re-times
/// a speed plan (hst_segment) online where the plan would need more pressure
/// than dp_ref_max_pa or more flow than the pump has: the plan runs slower
/// there (its pace λ within [lambda_min, 1], smooth), and the rest of it
/// follows later by the delay accumulated so far. A feasible plan passes
/// through unchanged, bit for bit. It holds no pointers: the bytes may be
/// copied to make a second governor in the same state.
pub struct hst_governor {
    _opaque: [u8; 0],
}

/// What the caller's memory holds after `hst_governor_init`.
#[repr(C)]
struct GovernorSlot {
    /// [`GOVERNOR_MAGIC`] once initialised.
    magic: u64,
    governor: ReferenceGovernor,
}

/// "HSTGOVR1": marks memory that `hst_governor_init` has set up.
const GOVERNOR_MAGIC: u64 = 0x4853_5447_4f56_5231;

const _: () = assert!(size_of::<GovernorSlot>() <= HST_GOVERNOR_SIZE);
const _: () = assert!(align_of::<GovernorSlot>() <= HST_GOVERNOR_ALIGN);
const _: () = assert!(HST_GOVERNOR_SIZE.is_multiple_of(HST_GOVERNOR_ALIGN));

/// Settings of the reference governor (hst_governor_init), SI (no unit:
/// dimensionless). hst_governor_config_default fills the defaults of
/// `hst show` (`[reference.governor]` of a scenario).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct hst_governor_config {
    /// m_p: the fraction of dp_ref_max_pa the re-timed reference keeps free.
    /// Range: [0, 0.5].
    pub pressure_margin: f64,
    /// m_q: the fraction of the pump's flow Ṽ_P |ω_P| it keeps free.
    /// Range: [0, 0.5].
    pub flow_margin: f64,
    /// λ_min: the slowest the plan may run, as a fraction of its planned
    /// pace (> 0: it never stops; 1: never re-timed).
    /// Range: [0.001, 1].
    pub lambda_min: f64,
    /// r_down: the fastest the pace's command λ_c falls, 1/s.
    /// Range: [0.01, 100] 1/s.
    pub rate_down_per_s: f64,
    /// r_up: the fastest the pace's command λ_c rises, 1/s.
    /// Range: [0.01, 100] 1/s.
    pub rate_up_per_s: f64,
    /// τ: the time constant of each of the two lags that smooth the pace
    /// (λ_c to λ), s.
    /// Range: [0.001, 10] s.
    pub smoothing_s: f64,
}

impl From<&GovernorConfig> for hst_governor_config {
    fn from(c: &GovernorConfig) -> Self {
        Self {
            pressure_margin: c.pressure_margin,
            flow_margin: c.flow_margin,
            lambda_min: c.lambda_min,
            rate_down_per_s: c.rate_down_per_s,
            rate_up_per_s: c.rate_up_per_s,
            smoothing_s: c.smoothing_s,
        }
    }
}

impl Default for hst_governor_config {
    /// [`GovernorConfig::DEFAULT`].
    fn default() -> Self {
        Self::from(&GovernorConfig::DEFAULT)
    }
}

impl hst_governor_config {
    /// The core's settings (not yet validated: see [`GovernorConfig::validate`]).
    pub fn to_governor_config(&self) -> GovernorConfig {
        GovernorConfig {
            pressure_margin: self.pressure_margin,
            flow_margin: self.flow_margin,
            lambda_min: self.lambda_min,
            rate_down_per_s: self.rate_down_per_s,
            rate_up_per_s: self.rate_up_per_s,
            smoothing_s: self.smoothing_s,
        }
    }

    /// The core's settings, validated.
    pub fn to_valid_governor_config(&self) -> Result<GovernorConfig, ConfigIssue> {
        let cfg = self.to_governor_config();
        cfg.validate()?;
        Ok(cfg)
    }
}

impl From<GovernorError> for ConfigIssue {
    /// Every governor setting has a range (NaN lies in none): the field of
    /// [`hst_governor_config`], named as in the core.
    fn from(e: GovernorError) -> Self {
        Self {
            code: HST_ERR_CONFIG_OUT_OF_RANGE,
            field: e.field.name(),
        }
    }
}

/// One rest-to-rest move of a speed plan: ω_Md moves from the level before
/// it (initial_omega_rad_s, or the previous segment's omega_rad_s) to
/// omega_rad_s between from_s and to_s along a 7th-order polynomial (ω̇, ω̈
/// and ω⃛ zero at both ends); between and after the segments the level is
/// held. A plan is an array of them in time order, not overlapping.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_segment {
    /// Start of the move (plan time), s; finite.
    pub from_s: f64,
    /// End of the move, s; finite and after from_s.
    pub to_s: f64,
    /// Speed level at the end of the move, rad/s; finite.
    pub omega_rad_s: f64,
}

// hst_segment is the core's Segment, field for field: a caller's array is
// borrowed as a plan without a copy.
const _: () = {
    use core::mem::offset_of;
    assert!(size_of::<hst_segment>() == size_of::<Segment>());
    assert!(align_of::<hst_segment>() == align_of::<Segment>());
    assert!(offset_of!(hst_segment, from_s) == offset_of!(Segment, from_s));
    assert!(offset_of!(hst_segment, to_s) == offset_of!(Segment, to_s));
    assert!(offset_of!(hst_segment, omega_rad_s) == offset_of!(Segment, omega_rad_s));
};

impl From<&SpeedReference> for hst_reference {
    fn from(r: &SpeedReference) -> Self {
        Self {
            omega_rad_s: r.omega_rad_s,
            omega_dot_rad_s2: r.omega_dot,
            omega_ddot_rad_s3: r.omega_ddot,
            omega_dddot_rad_s4: r.omega_dddot,
        }
    }
}

/// The bytes a governor needs in this build (≤ HST_GOVERNOR_SIZE): a
/// start-up check that the header and the library agree.
#[no_mangle]
pub extern "C" fn hst_governor_size() -> usize {
    size_of::<GovernorSlot>()
}

/// The alignment, in bytes, a governor's memory needs in this build
/// (≤ HST_GOVERNOR_ALIGN).
#[no_mangle]
pub extern "C" fn hst_governor_align() -> usize {
    align_of::<GovernorSlot>()
}

/// Fills `*out` with the governor's defaults (`hst show`,
/// `[reference.governor]`): pressure_margin 0.05, flow_margin 0.1,
/// lambda_min 0.005, rate_down_per_s 1, rate_up_per_s 0.5, smoothing_s 0.1.
/// Does nothing if `out` is null.
///
/// # Safety
///
/// `out` is null or points to writable memory of an hst_governor_config
/// (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_governor_config_default(out: *mut hst_governor_config) {
    if !out.is_null() {
        // SAFETY: non-null, and the caller guarantees it is writable.
        unsafe { out.write_unaligned(hst_governor_config::default()) };
    }
}

/// Checks governor settings without making a governor: HST_OK, or
/// HST_ERR_CONFIG_OUT_OF_RANGE for the first field outside its "Range:"
/// (HST_ERR_NULL if `cfg` is null). If `field` is not null, the name of
/// that hst_governor_config field is copied into it (e.g. "lambda_min";
/// NUL-terminated, at most `field_size` bytes with the NUL; "" on success).
///
/// # Safety
///
/// `cfg` is null or points to a readable hst_governor_config (any
/// alignment); `field` is null or points to `field_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn hst_governor_config_check(
    cfg: *const hst_governor_config,
    field: *mut c_char,
    field_size: usize,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { check_config(cfg, field, field_size, |c| c.to_valid_governor_config()) }
}

/// Checks that `mem` can hold a governor: HST_OK or an error code.
fn check_governor_memory(mem: *const hst_governor, size: usize) -> hst_status {
    check_storage(mem, size, HST_GOVERNOR_ALIGN, size_of::<GovernorSlot>())
}

/// The governor behind a handle, if `hst_governor_init` set it up.
///
/// # Safety
///
/// `g` is null or points to readable and writable memory of at least
/// `hst_governor_size()` bytes, not otherwise accessed during `'a`.
unsafe fn governor_slot_mut<'a>(g: *mut hst_governor) -> Result<&'a mut GovernorSlot, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot_mut(g, HST_GOVERNOR_ALIGN, GOVERNOR_MAGIC) }
}

/// Sets up a reference governor in the caller's memory `mem` of `mem_size`
/// bytes (at least hst_governor_size(), aligned to HST_GOVERNOR_ALIGN) for
/// the controller configured by `*controller` (its nominal model, u_md,
/// dp_ref_max_pa, sample_time_s and reference_torque_filter_s: pass the
/// hst_config of the hst_controller the references are for) with the
/// settings `*cfg`. Returns HST_OK, HST_ERR_NULL (`mem`, `controller` or
/// `cfg` null), HST_ERR_MISALIGNED, HST_ERR_BUFFER_TOO_SMALL (the memory is
/// then not touched), or an HST_ERR_CONFIG_* code: of `*controller` first
/// (hst_config_check names the field), then HST_ERR_CONFIG_OUT_OF_RANGE of
/// `*cfg` (hst_governor_config_check names the field); then `mem` is marked
/// as not initialised, so that a governor that was there before is no
/// longer usable. The governor starts as after hst_governor_reset (pace 1,
/// no delay). No allocation; both configurations are copied and not
/// referenced afterwards.
///
/// # Safety
///
/// `mem` is null or points to `mem_size` writable bytes not otherwise in use;
/// `controller` and `cfg` are null or point to a readable hst_config and
/// hst_governor_config (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_governor_init(
    mem: *mut hst_governor,
    mem_size: usize,
    controller: *const hst_config,
    cfg: *const hst_governor_config,
) -> hst_status {
    match check_governor_memory(mem, mem_size) {
        HST_OK => {}
        e => return e,
    }
    if controller.is_null() || cfg.is_null() {
        return HST_ERR_NULL;
    }
    let slot = mem.cast::<GovernorSlot>();
    // SAFETY: non-null, readable by the caller's contract; read unaligned.
    let (controller, cfg) = unsafe { (controller.read_unaligned(), cfg.read_unaligned()) };
    let made = controller.to_valid_controller_config().and_then(|c| {
        ReferenceGovernor::new(&c, cfg.to_governor_config()).map_err(ConfigIssue::from)
    });
    match made {
        Ok(governor) => {
            // SAFETY: aligned, large enough and writable (checked / contract).
            unsafe {
                slot.write(GovernorSlot {
                    magic: GOVERNOR_MAGIC,
                    governor,
                });
            }
            HST_OK
        }
        Err(issue) => {
            // SAFETY: aligned, at least 8 bytes and writable (checked / contract).
            unsafe { slot.cast::<u64>().write(0) };
            issue.code
        }
    }
}

/// One governor sample at time `t_s`, s: the plan (`n_segments` segments at
/// `segments`, starting from `initial_omega_rad_s`, rad/s) re-timed, into
/// `*out` (the reference for hst_controller_step at this sample) and
/// `*delay_s` (how far the re-timed plan lags the plan, s: ≥ 0, never
/// decreasing).
///
/// Call it once per controller sample, right before hst_controller_step,
/// with t_s advancing by sample_time_s per call (t_s = k·sample_time_s from
/// the plan's time origin), the same plan each time, and what the ECU has
/// then: the previous hst_controller_step's out.tau_u_hat_nm (τ̂_U, N·m) and
/// out.q_u_hat_m3_s (q̂_U, m³/s), and the measured pump speed
/// `pump_speed_rad_s` (ω_P, rad/s). An input that is not finite (NaN before
/// the first controller step, or in the controller's safe state) holds the
/// pace where it is.
///
/// Returns HST_OK (`*out`, `*delay_s` written), HST_ERR_NULL,
/// HST_ERR_MISALIGNED (the governor, or `segments` not aligned as an
/// hst_segment array), HST_ERR_NOT_INITIALISED, HST_ERR_TOO_MANY_SEGMENTS
/// (n_segments > HST_GOVERNOR_MAX_SEGMENTS), HST_ERR_SEGMENT_INVALID or
/// HST_ERR_REFERENCE_NOT_FINITE (initial_omega_rad_s or t_s not finite):
/// on an error the governor has not advanced and `*out`, `*delay_s` are
/// untouched. Runs in bounded time, linear in n_segments; no allocation.
///
/// # Safety
///
/// `g` is null or an hst_governor (see hst_governor_init) not in use
/// elsewhere during the call; `segments` is null or points to `n_segments`
/// readable hst_segment (a C array), not written during the call; `out` and
/// `delay_s` are null or point to a writable hst_reference and double (any
/// alignment), not overlapping `segments`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn hst_governor_step(
    g: *mut hst_governor,
    segments: *const hst_segment,
    n_segments: usize,
    initial_omega_rad_s: f64,
    t_s: f64,
    tau_u_hat_nm: f64,
    q_u_hat_m3_s: f64,
    pump_speed_rad_s: f64,
    out: *mut hst_reference,
    delay_s: *mut f64,
) -> hst_status {
    // SAFETY: the caller's contract for `g`.
    let slot = match unsafe { governor_slot_mut(g) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    if segments.is_null() || out.is_null() || delay_s.is_null() {
        return HST_ERR_NULL;
    }
    if !segments.addr().is_multiple_of(align_of::<hst_segment>()) {
        return HST_ERR_MISALIGNED;
    }
    if n_segments > HST_GOVERNOR_MAX_SEGMENTS {
        return HST_ERR_TOO_MANY_SEGMENTS;
    }
    if !(initial_omega_rad_s.is_finite() && t_s.is_finite()) {
        return HST_ERR_REFERENCE_NOT_FINITE;
    }
    // SAFETY: non-null and aligned (checked); `n_segments` readable
    // hst_segment that are not written during the call (contract), at most
    // HST_GOVERNOR_MAX_SEGMENTS of them (far below isize::MAX bytes);
    // hst_segment has Segment's size, alignment and field offsets (checked
    // at compile time), and every bit pattern is a valid f64.
    let list = unsafe { core::slice::from_raw_parts(segments.cast::<Segment>(), n_segments) };
    let Ok(plan) = SpeedTrajectory::new(initial_omega_rad_s, list) else {
        return HST_ERR_SEGMENT_INVALID;
    };
    let mut next = slot.governor.clone();
    let r = next.step(
        &plan,
        t_s,
        &GovernorInput {
            tau_u_hat_nm,
            q_u_hat_m3_s,
            pump_speed_rad_s,
        },
    );
    let reference = hst_reference::from(&r.reference);
    if !(reference.is_finite() && r.delay_s.is_finite()) {
        return HST_ERR_REFERENCE_NOT_FINITE;
    }
    slot.governor = next;
    // SAFETY: non-null and writable by the contract; written unaligned.
    unsafe {
        out.write_unaligned(reference);
        delay_s.write_unaligned(r.delay_s);
    }
    HST_OK
}

/// Back to the state right after hst_governor_init (same settings): pace 1,
/// no delay. Returns HST_OK, HST_ERR_NULL, HST_ERR_MISALIGNED or
/// HST_ERR_NOT_INITIALISED. Reset it with the controller
/// (hst_controller_reset), and start the plan's time again.
///
/// # Safety
///
/// `g` is null or an hst_governor not in use elsewhere during the call.
#[no_mangle]
pub unsafe extern "C" fn hst_governor_reset(g: *mut hst_governor) -> hst_status {
    // SAFETY: the caller's contract for `g`.
    match unsafe { governor_slot_mut(g) } {
        Ok(slot) => {
            slot.governor.reset();
            HST_OK
        }
        Err(e) => e,
    }
}

// ---------------------------------------------------------------------------
// The driving functions
// ---------------------------------------------------------------------------

/// Bytes of memory the driving functions need (an upper bound for every
/// target; the exact figure of this build is hst_driving_size()). Provide it
/// aligned to HST_DRIVING_ALIGN, e.g.
/// `static uint64_t dmem[HST_DRIVING_SIZE / 8];`. The library never
/// allocates. (712 bytes are used on x86_64 and on Cortex-M; the rest is headroom, so that the state may
/// grow without a new figure here.)
pub const HST_DRIVING_SIZE: usize = 1024;

/// Alignment, in bytes, the driving functions' memory must have.
pub const HST_DRIVING_ALIGN: usize = 8;

/// The most points of an engine's full-load curve (hst_driving_config.full_load).
pub const HST_MAX_CURVE_POINTS: usize = 16;

const _: () = assert!(HST_MAX_CURVE_POINTS == MAX_CURVE_POINTS);

/// hst_operator.direction: forward.
pub const HST_DIRECTION_FORWARD: i32 = 1;
/// hst_operator.direction: neutral (no drive demand).
pub const HST_DIRECTION_NEUTRAL: i32 = 0;
/// hst_operator.direction: reverse.
pub const HST_DIRECTION_REVERSE: i32 = -1;

/// hst_driving_output.status: the demand was held to speed_limit_rad_s.
pub const HST_DRIVING_SPEED_LIMITED: u32 = 1u32 << 0;
/// hst_driving_output.status: the demand was held to what the pump
/// delivers at the measured engine speed.
pub const HST_DRIVING_FLOW_LIMITED: u32 = 1u32 << 1;
/// hst_driving_output.status: the anti-stall cap is below the inching cap
/// (and dp_ref_max_pa): the pump may take no more than the engine's
/// full-load torque at its measured speed.
pub const HST_DRIVING_ANTI_STALL: u32 = 1u32 << 2;
/// hst_driving_output.status: the ramp's rate was held to what the capped
/// pressure can give.
pub const HST_DRIVING_RAMP_LIMITED: u32 = 1u32 << 3;

/// The driving functions: opaque, they live in memory the caller provides
/// (at least HST_DRIVING_SIZE bytes aligned to HST_DRIVING_ALIGN; cast that
/// memory to `hst_driving *`) and are set up by hst_driving_init. They turn
/// the operator's pedals and direction lever (hst_operator) into the speed
/// reference online, and the pressure cap of inching and anti-stall, for
/// hst_controller_step_capped. They hold no pointers: the bytes may be
/// copied to make a second instance in the same state.
pub struct hst_driving {
    _opaque: [u8; 0],
}

/// What the caller's memory holds after `hst_driving_init`.
#[repr(C)]
struct DrivingSlot {
    /// [`DRIVING_MAGIC`] once initialised.
    magic: u64,
    driving: DrivingFunctions,
}

/// "HSTDRIV1": marks memory that `hst_driving_init` has set up.
const DRIVING_MAGIC: u64 = 0x4853_5444_5249_5631;

const _: () = assert!(size_of::<DrivingSlot>() <= HST_DRIVING_SIZE);
const _: () = assert!(align_of::<DrivingSlot>() <= HST_DRIVING_ALIGN);
const _: () = assert!(HST_DRIVING_SIZE.is_multiple_of(HST_DRIVING_ALIGN));

/// What the operator gives at a sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_operator {
    /// Drive pedal, 0 (released) … 1 (floored); held to [0, 1], NaN or
    /// infinite: 0.
    pub pedal: f64,
    /// Direction lever: HST_DIRECTION_FORWARD (1), HST_DIRECTION_NEUTRAL (0)
    /// or HST_DIRECTION_REVERSE (−1); any other value is neutral (no drive
    /// demand: a lever signal that is not one of the three does not drive).
    pub direction: i32,
    /// Inching pedal, 0 (released) … 1 (floored); held to [0, 1], NaN or
    /// infinite: 0.
    pub inching: f64,
}

/// A point of the engine's full-load curve.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_curve_point {
    /// Engine (pump) speed, rad/s.
    pub speed_rad_s: f64,
    /// Full-load torque at that speed, N·m.
    pub torque_nm: f64,
}

/// Settings of the driving functions (hst_driving_init), SI, speeds at the
/// motor shaft (vehicle speed × gearbox and axle ratio / wheel radius), no
/// unit: dimensionless. hst_driving_config_default fills the defaults of a
/// scenario's `[operator]` on the reference vehicle (14 km/h at full pedal
/// and at most, 1 m/s² up, 1.5 m/s² down, 50 bar at full inching, anti-stall
/// from 1500 rpm down to 1100 rpm on the 75 kW engine's curve).
/// hst_driving_config_check names a field that breaks its "Rule:".
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct hst_driving_config {
    /// ω_full: motor speed at full pedal, rad/s.
    /// Rule: must be a finite number greater than 0.
    pub full_pedal_rad_s: f64,
    /// b: pedal travel without demand.
    /// Rule: must lie within [0, 1).
    pub pedal_dead_band: f64,
    /// γ: progression of the pedal map ((p − b)/(1 − b))^γ (1: linear; 1.5:
    /// finer at low speed).
    /// Rule: must lie within [1, 5].
    pub pedal_exponent: f64,
    /// ω_lim: the speed limit as motor speed, rad/s.
    /// Rule: must be a finite number greater than 0.
    pub speed_limit_rad_s: f64,
    /// Comfort acceleration of the ramp, rad/s².
    /// Rule: must be a finite number greater than 0.
    pub accel_rad_s2: f64,
    /// Deceleration of the ramp (pedal released, direction changed), rad/s².
    /// Rule: must be a finite number greater than 0.
    pub decel_rad_s2: f64,
    /// T: time constant of each of the four lags smoothing the ramp, s (the
    /// jerk is at most 0.448 a/T for a rate a).
    /// Rule: must be a finite number greater than 0.
    pub smoothing_s: f64,
    /// Δp_inch: the pressure cap at full inching, Pa.
    /// Rule: must be a finite number of at least 0.
    pub inching_dp_pa: f64,
    /// ω_stall: engine speed at which the pump may take no torque, rad/s.
    /// Rule: must be a finite number greater than 0.
    pub stall_speed_rad_s: f64,
    /// ω_on: engine speed from which the pump may take the full-load
    /// torque, rad/s.
    /// Rule: must be above stall_speed_rad_s.
    pub anti_stall_onset_rad_s: f64,
    /// The engine's full-load curve τ_max(ω), ascending in speed, linear
    /// between its points and held beyond its ends; the first curve_len
    /// points are used (the others are not read).
    /// Rule: must be finite points of strictly ascending speed and a torque of at least 0.
    pub full_load: [hst_curve_point; HST_MAX_CURVE_POINTS],
    /// Points of full_load used; 0: no anti-stall (no pressure cap but
    /// inching's).
    /// Rule: must be at most 16.
    pub curve_len: u32,
}

/// What the driving functions read of the drive at a sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_drive_state {
    /// The measured engine (pump) speed ω_P, rad/s (hst_measurements.pump_speed_rad_s).
    pub pump_speed_rad_s: f64,
    /// The measured normalised pump angle α̃_P (hst_measurements.alpha_p).
    pub alpha_p: f64,
    /// The estimated motor speed ω̂_M of the previous controller step, rad/s
    /// (hst_output.omega_hat_rad_s; NaN before the first step or in the safe
    /// state: the reference's own speed is taken).
    pub omega_rad_s: f64,
    /// τ̂_U of the previous controller step, N·m (hst_output.tau_u_hat_nm;
    /// NaN before the first step or in the safe state: 0 is taken).
    pub tau_u_hat_nm: f64,
}

/// What the driving functions give at a sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hst_driving_output {
    /// The speed reference and its derivatives: hst_controller_step_capped's `r`.
    pub reference: hst_reference,
    /// The pressure cap |Δp_d| ≤ dp_cap_pa, Pa (≥ 0, at most dp_ref_max_pa
    /// unless inching_dp_pa is above it): hst_controller_step_capped's
    /// `dp_cap_pa`.
    pub dp_cap_pa: f64,
    /// The demand before the ramp (pedal map, direction, limits, inching), rad/s.
    pub demand_rad_s: f64,
    /// HST_DRIVING_* bits.
    pub status: u32,
}

impl hst_driving_config {
    /// The core's settings (not yet checked: see [`DrivingConfig::check`]).
    pub fn to_driving_config(&self) -> DrivingConfig {
        let mut full_load = [(0.0, 0.0); MAX_CURVE_POINTS];
        for (slot, p) in full_load.iter_mut().zip(&self.full_load) {
            *slot = (p.speed_rad_s, p.torque_nm);
        }
        DrivingConfig {
            full_pedal_rad_s: self.full_pedal_rad_s,
            pedal_dead_band: self.pedal_dead_band,
            pedal_exponent: self.pedal_exponent,
            speed_limit_rad_s: self.speed_limit_rad_s,
            accel_rad_s2: self.accel_rad_s2,
            decel_rad_s2: self.decel_rad_s2,
            smoothing_s: self.smoothing_s,
            inching_dp_pa: self.inching_dp_pa,
            stall_speed_rad_s: self.stall_speed_rad_s,
            anti_stall_onset_rad_s: self.anti_stall_onset_rad_s,
            full_load,
            // a count no usize holds is too many points as well
            curve_len: usize::try_from(self.curve_len).unwrap_or(usize::MAX),
        }
    }

    /// The core's settings, checked.
    pub fn to_valid_driving_config(&self) -> Result<DrivingConfig, ConfigIssue> {
        let cfg = self.to_driving_config();
        cfg.check()?;
        Ok(cfg)
    }
}

impl Default for hst_driving_config {
    /// The defaults of a scenario's `[operator]`
    /// (`hst_sim::scenario::Operator::default`) on the reference vehicle
    /// (wheel 0.6 m, gearbox 2.5, axle 10) and engine (`[engine]`'s
    /// full-load curve), converted exactly as
    /// `hst_sim::scenario::Operator::to_driving_config` does.
    fn default() -> Self {
        use core::f64::consts::TAU;
        let (ig, ia, r) = (2.5, 10.0, 0.6); // gearbox, axle ratio; wheel radius, m
        let k = ig * ia / r; // motor rad/s per vehicle m/s
        let kmh = 1.0 / 3.6;
        let rpm = TAU / 60.0;
        // [engine] full_load_torque, rpm and N·m
        let curve = [
            [1000.0, 300.0],
            [1400.0, 420.0],
            [1800.0, 400.0],
            [2200.0, 330.0],
        ];
        let mut full_load = [hst_curve_point::default(); HST_MAX_CURVE_POINTS];
        for (slot, p) in full_load.iter_mut().zip(curve) {
            *slot = hst_curve_point {
                speed_rad_s: p[0] * rpm,
                torque_nm: p[1],
            };
        }
        Self {
            full_pedal_rad_s: 14.0 * kmh * k,
            pedal_dead_band: 0.05,
            pedal_exponent: 1.5,
            speed_limit_rad_s: 14.0 * kmh * k,
            accel_rad_s2: 1.0 * k,
            decel_rad_s2: 1.5 * k,
            smoothing_s: 0.1,
            inching_dp_pa: 50.0 * 1e5,
            stall_speed_rad_s: 1100.0 * rpm,
            anti_stall_onset_rad_s: 1500.0 * rpm,
            full_load,
            curve_len: 4,
        }
    }
}

impl From<DrivingConfigIssue> for ConfigIssue {
    /// The code of the field's rule, and the field of
    /// [`hst_driving_config`] (named as in the core).
    fn from(issue: DrivingConfigIssue) -> Self {
        Self {
            code: match issue.field.rule() {
                DrivingRule::Positive => HST_ERR_CONFIG_NOT_POSITIVE,
                DrivingRule::NonNegative => HST_ERR_CONFIG_NEGATIVE,
                DrivingRule::Within(_)
                | DrivingRule::Above(_)
                | DrivingRule::AtMostCurvePoints
                | DrivingRule::AscendingCurve => HST_ERR_CONFIG_OUT_OF_RANGE,
            },
            field: issue.field.name(),
        }
    }
}

impl From<DrivingError> for ConfigIssue {
    /// A field of [`hst_driving_config`], a field of [`hst_config`] (which
    /// hst_config_check refuses first), or the initial speed
    /// (HST_ERR_REFERENCE_NOT_FINITE).
    fn from(e: DrivingError) -> Self {
        let (code, field) = match e {
            DrivingError::Config(issue) => return issue.into(),
            DrivingError::SampleTime => (HST_ERR_CONFIG_NOT_POSITIVE, "sample_time_s"),
            DrivingError::DpMax => (HST_ERR_CONFIG_NOT_POSITIVE, "dp_ref_max_pa"),
            DrivingError::UMd => (HST_ERR_CONFIG_OUT_OF_RANGE, "u_md"),
            DrivingError::InitialSpeed => (HST_ERR_REFERENCE_NOT_FINITE, "omega0_rad_s"),
        };
        Self { code, field }
    }
}

impl From<&hst_operator> for OperatorInput {
    fn from(o: &hst_operator) -> Self {
        Self {
            pedal: o.pedal,
            direction: Direction::from_code(o.direction),
            inching: o.inching,
        }
    }
}

impl From<&hst_drive_state> for DriveState {
    fn from(d: &hst_drive_state) -> Self {
        Self {
            pump_speed_rad_s: d.pump_speed_rad_s,
            alpha_p: d.alpha_p,
            omega_rad_s: d.omega_rad_s,
            tau_u_hat_nm: d.tau_u_hat_nm,
        }
    }
}

impl From<&DrivingOutput> for hst_driving_output {
    fn from(o: &DrivingOutput) -> Self {
        let bit = |on: bool, b: u32| if on { b } else { 0 };
        let s = &o.status;
        Self {
            reference: hst_reference::from(&o.reference),
            dp_cap_pa: o.dp_cap_pa,
            demand_rad_s: o.demand_rad_s,
            status: bit(s.speed_limited, HST_DRIVING_SPEED_LIMITED)
                | bit(s.flow_limited, HST_DRIVING_FLOW_LIMITED)
                | bit(s.anti_stall, HST_DRIVING_ANTI_STALL)
                | bit(s.ramp_limited, HST_DRIVING_RAMP_LIMITED),
        }
    }
}

/// The bytes the driving functions need in this build (≤ HST_DRIVING_SIZE):
/// a start-up check that the header and the library agree.
#[no_mangle]
pub extern "C" fn hst_driving_size() -> usize {
    size_of::<DrivingSlot>()
}

/// The alignment, in bytes, the driving functions' memory needs in this
/// build (≤ HST_DRIVING_ALIGN).
#[no_mangle]
pub extern "C" fn hst_driving_align() -> usize {
    align_of::<DrivingSlot>()
}

/// Fills `*out` with the defaults of a scenario's `[operator]` on the
/// reference vehicle (motor rad/s = 41.67 × vehicle m/s): full_pedal_rad_s
/// and speed_limit_rad_s 162.04 (14 km/h), pedal_dead_band 0.05,
/// pedal_exponent 1.5, accel_rad_s2 41.667 (1 m/s²), decel_rad_s2 62.5
/// (1.5 m/s²), smoothing_s 0.1, inching_dp_pa 5e6 (50 bar),
/// stall_speed_rad_s 115.19 (1100 rpm), anti_stall_onset_rad_s 157.08
/// (1500 rpm), and the 75 kW engine's full-load curve (300, 420, 400,
/// 330 N·m at 1000, 1400, 1800, 2200 rpm; curve_len 4). Does nothing if
/// `out` is null.
///
/// # Safety
///
/// `out` is null or points to writable memory of an hst_driving_config
/// (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_driving_config_default(out: *mut hst_driving_config) {
    if !out.is_null() {
        // SAFETY: non-null, and the caller guarantees it is writable.
        unsafe { out.write_unaligned(hst_driving_config::default()) };
    }
}

/// Checks settings of the driving functions without setting them up:
/// HST_OK, or the HST_ERR_CONFIG_* code of the first field that breaks its
/// "Rule:" (HST_ERR_CONFIG_NOT_POSITIVE for "> 0", HST_ERR_CONFIG_NEGATIVE
/// for "≥ 0", else HST_ERR_CONFIG_OUT_OF_RANGE; HST_ERR_NULL if `cfg` is
/// null). If `field` is not null, the name of that hst_driving_config field
/// is copied into it (e.g. "smoothing_s", "full_load"; NUL-terminated, at
/// most `field_size` bytes with the NUL; "" on success).
///
/// # Safety
///
/// `cfg` is null or points to a readable hst_driving_config (any
/// alignment); `field` is null or points to `field_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn hst_driving_config_check(
    cfg: *const hst_driving_config,
    field: *mut c_char,
    field_size: usize,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { check_config(cfg, field, field_size, |c| c.to_valid_driving_config()) }
}

/// Checks that `mem` can hold the driving functions: HST_OK or an error code.
fn check_driving_memory(mem: *const hst_driving, size: usize) -> hst_status {
    check_storage(mem, size, HST_DRIVING_ALIGN, size_of::<DrivingSlot>())
}

/// The driving functions behind a handle, if `hst_driving_init` set them up.
///
/// # Safety
///
/// `d` is null or points to readable and writable memory of at least
/// `hst_driving_size()` bytes, not otherwise accessed during `'a`.
unsafe fn driving_slot_mut<'a>(d: *mut hst_driving) -> Result<&'a mut DrivingSlot, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot_mut(d, HST_DRIVING_ALIGN, DRIVING_MAGIC) }
}

/// Sets up the driving functions in the caller's memory `mem` of `mem_size`
/// bytes (at least hst_driving_size(), aligned to HST_DRIVING_ALIGN) for the
/// controller configured by `*controller` (its nominal model, u_md,
/// dp_ref_max_pa and sample_time_s: pass the hst_config of the
/// hst_controller the references are for) with the settings `*cfg`, at rest
/// at the motor speed `omega0_rad_s` (rad/s; 0 for a vehicle standing).
/// Returns HST_OK, HST_ERR_NULL (`mem`, `controller` or `cfg` null),
/// HST_ERR_MISALIGNED, HST_ERR_BUFFER_TOO_SMALL (the memory is then not
/// touched), an HST_ERR_CONFIG_* code of `*controller` first
/// (hst_config_check names the field), then of `*cfg`
/// (hst_driving_config_check names the field), or
/// HST_ERR_REFERENCE_NOT_FINITE (omega0_rad_s is NaN or infinite): then
/// `mem` is marked as not initialised, so that driving functions that were
/// there before are no longer usable. No allocation; both configurations
/// are copied and not referenced afterwards.
///
/// # Safety
///
/// `mem` is null or points to `mem_size` writable bytes not otherwise in use;
/// `controller` and `cfg` are null or point to a readable hst_config and
/// hst_driving_config (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_driving_init(
    mem: *mut hst_driving,
    mem_size: usize,
    controller: *const hst_config,
    cfg: *const hst_driving_config,
    omega0_rad_s: f64,
) -> hst_status {
    match check_driving_memory(mem, mem_size) {
        HST_OK => {}
        e => return e,
    }
    if controller.is_null() || cfg.is_null() {
        return HST_ERR_NULL;
    }
    let slot = mem.cast::<DrivingSlot>();
    // SAFETY: non-null, readable by the caller's contract; read unaligned.
    let (controller, cfg) = unsafe { (controller.read_unaligned(), cfg.read_unaligned()) };
    let made = controller.to_valid_controller_config().and_then(|c| {
        DrivingFunctions::try_new(
            cfg.to_driving_config(),
            c.nominal,
            c.u_md,
            c.dp_ref_max_pa,
            c.sample_time_s,
            omega0_rad_s,
        )
        .map_err(ConfigIssue::from)
    });
    match made {
        Ok(driving) => {
            // SAFETY: aligned, large enough and writable (checked / contract).
            unsafe {
                slot.write(DrivingSlot {
                    magic: DRIVING_MAGIC,
                    driving,
                });
            }
            HST_OK
        }
        Err(issue) => {
            // SAFETY: aligned, at least 8 bytes and writable (checked / contract).
            unsafe { slot.cast::<u64>().write(0) };
            issue.code
        }
    }
}

/// One sample of the driving functions, right before the controller's:
/// the operator `*op` and the drive `*drive` (the measured pump speed and
/// angle of this sample, the previous controller step's ω̂_M and τ̂_U) in,
/// the reference, the pressure cap and the demand out in `*out`. Then
/// `hst_controller_step_capped(c, &m, &out->reference, out->dp_cap_pa, &o)`,
/// and o.omega_hat_rad_s and o.tau_u_hat_nm go into the next `*drive`. Call
/// it once every sample_time_s of the controller's hst_config.
///
/// Inputs are never an error: pedals are held to [0, 1], a pedal or
/// reading that is not finite is taken as released, a stopped engine or no
/// estimate. Returns HST_OK (`*out` written: a finite reference, a cap ≥ 0),
/// HST_ERR_NULL, HST_ERR_MISALIGNED, HST_ERR_NOT_INITIALISED, or
/// HST_ERR_REFERENCE_NOT_FINITE (the reference came out NaN or infinite,
/// as settings far from any machine can make it, e.g. smoothing_s below
/// 1e-100 s): then the functions have not advanced and `*out` is untouched.
/// Runs in bounded time; no allocation.
///
/// # Safety
///
/// `d` is null or an hst_driving (see hst_driving_init) not in use elsewhere
/// during the call; `op` and `drive` are null or point to a readable
/// hst_operator and hst_drive_state; `out` is null or points to a writable
/// hst_driving_output (any alignment for the three).
#[no_mangle]
pub unsafe extern "C" fn hst_driving_step(
    d: *mut hst_driving,
    op: *const hst_operator,
    drive: *const hst_drive_state,
    out: *mut hst_driving_output,
) -> hst_status {
    // SAFETY: the caller's contract for `d`.
    let slot = match unsafe { driving_slot_mut(d) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    if op.is_null() || drive.is_null() || out.is_null() {
        return HST_ERR_NULL;
    }
    // SAFETY: non-null and readable by the contract; read unaligned.
    let (op, drive) = unsafe { (op.read_unaligned(), drive.read_unaligned()) };
    let mut next = slot.driving.clone();
    let o = next.step(&OperatorInput::from(&op), &DriveState::from(&drive));
    let o = hst_driving_output::from(&o);
    if !(o.reference.is_finite() && o.dp_cap_pa.is_finite() && o.demand_rad_s.is_finite()) {
        return HST_ERR_REFERENCE_NOT_FINITE;
    }
    slot.driving = next;
    // SAFETY: non-null and writable by the contract; written unaligned.
    unsafe { out.write_unaligned(o) };
    HST_OK
}

/// Back to rest at the motor speed `omega0_rad_s` (rad/s), the settings
/// kept: after a pause, with hst_controller_reset. Returns HST_OK,
/// HST_ERR_NULL, HST_ERR_MISALIGNED, HST_ERR_NOT_INITIALISED or
/// HST_ERR_REFERENCE_NOT_FINITE (omega0_rad_s NaN or infinite: nothing
/// changed).
///
/// # Safety
///
/// `d` is null or an hst_driving not in use elsewhere during the call.
#[no_mangle]
pub unsafe extern "C" fn hst_driving_reset(d: *mut hst_driving, omega0_rad_s: f64) -> hst_status {
    // SAFETY: the caller's contract for `d`.
    let slot = match unsafe { driving_slot_mut(d) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    if !omega0_rad_s.is_finite() {
        return HST_ERR_REFERENCE_NOT_FINITE;
    }
    slot.driving.reset(omega0_rad_s);
    HST_OK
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
