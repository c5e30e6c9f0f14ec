//! The controller: its inputs and outputs (`hst_measurements`,
//! `hst_reference`, `hst_output` with the HST_STATUS_* bits and the
//! HST_SENSOR_* masks), their conversions to and from the core's, and
//! `hst_controller_init`, `_step`, `_step_capped`, `_reset`, `_status`,
//! `_fault` (its memory: [`crate::memory`]).

use hst_core::controller::{DriveController, Measurements, Status, StepOutput};
use hst_core::supervisor::sensor;
use hst_core::trajectory::SpeedReference;

use crate::check::ConfigIssue;
use crate::config::hst_config;
use crate::handle::{self, inputs, marked_slot, marked_slot_mut, read, status_of};
use crate::memory::{hst_controller, ControllerState};
use crate::status::hst_status::{self, *};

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
    /// Whether every value is finite.
    pub(crate) fn is_finite(&self) -> bool {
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
    // SAFETY: `cfg` is null or readable (the caller's contract).
    let cfg = unsafe { read(cfg) };
    // SAFETY: the caller's contract for `mem`.
    unsafe {
        handle::init(mem, mem_size, cfg, |cfg| {
            let controller = cfg
                .to_controller_config()
                .and_then(|c| DriveController::new(c).map_err(ConfigIssue::from))?;
            Ok(ControllerState {
                status: 0,
                fault: 0,
                controller,
            })
        })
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
    unsafe { hst_controller_step_capped(c, m, r, f64::INFINITY, out) }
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
    status_of(|| {
        // SAFETY: the caller's contract for `c`.
        let slot = unsafe { marked_slot_mut(c) }?;
        // SAFETY: the caller's contract for `m` and `r`.
        let (m, r) = unsafe { inputs(m, r, out) }.ok_or(HST_ERR_NULL)?;
        if !r.is_finite() {
            return Err(HST_ERR_REFERENCE_NOT_FINITE);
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
        Ok(())
    })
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
    match unsafe { marked_slot_mut(c) } {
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
    match unsafe { marked_slot(c) } {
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
    match unsafe { marked_slot(c) } {
        Ok(slot) => slot.fault,
        Err(_) => HST_FAULT_INVALID_HANDLE,
    }
}
