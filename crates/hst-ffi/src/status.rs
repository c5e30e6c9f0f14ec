//! The return codes (`hst_status`) and their names. (The status bits and
//! sensor masks of the controller's output, HST_STATUS_* and HST_SENSOR_*,
//! are the controller's: [`crate::controller`], where the header has them,
//! after the configuration's enumerations.)

use core::ffi::c_char;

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
