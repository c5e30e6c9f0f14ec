//! What a controller step takes and gives, as plain data: the
//! [`Measurements`] of a sample in, the [`StepOutput`] with its [`Status`]
//! flags out ([`crate::controller::DriveController::step`]). The
//! supervision ([`crate::supervisor`]) checks the same [`Measurements`];
//! [`crate::controller`] re-exports these types.

use crate::observer::DisturbanceEstimate;
use crate::trajectory::PressureReference;

/// What the ECU measures at a sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurements {
    /// Pressure of line A, Pa.
    pub p_a_pa: f64,
    /// Pressure of line B, Pa.
    pub p_b_pa: f64,
    /// Motor encoder counter (may wrap).
    pub encoder_count: i32,
    /// Measured normalised pump angle α̃_P.
    pub alpha_p: f64,
    /// Measured normalised motor angle α̃_M.
    pub alpha_m: f64,
    /// Pump (engine) speed ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

/// Status flags of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// u_P was limited to [−1, 1].
    pub pump_saturated: bool,
    /// u_M was limited to [ε_M, 1].
    pub motor_saturated: bool,
    /// |Δp_d| was limited to its maximum.
    pub dp_ref_limited: bool,
    /// The speed estimate has had at least one encoder difference.
    pub speed_valid: bool,
    /// Sensors whose measurement was rejected at this sample ([`crate::supervisor::sensor`] bits).
    pub rejected: u8,
    /// Sensors that have been rejected since the last reset: while non-zero
    /// the controller is in its safe state (pump ramping to neutral).
    pub fault: u8,
}

/// Everything a step computed: the commands and what led to them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutput {
    /// Pump valve command u_P, to hold until the next sample.
    pub u_p: f64,
    /// Motor valve command u_M, to hold until the next sample.
    pub u_m: f64,
    /// Δp_d and its derivatives, Pa, Pa/s, Pa/s².
    pub dp_ref: PressureReference,
    /// Δp used by the law, Pa: p_A − p_B as measured (the paper's front
    /// end) or Δp̂ (the Kalman filter).
    pub dp_pa: f64,
    /// Estimated motor speed ω̂_M, rad/s.
    pub omega_hat_rad_s: f64,
    /// Sliding variable s_P, Pa/s (0 for the PI).
    pub s_p: f64,
    /// Sliding variable s_M, rad/s² (0 for the PI).
    pub s_m: f64,
    /// Disturbance estimates.
    pub disturbance: DisturbanceEstimate,
    /// Status flags.
    pub status: Status,
}
