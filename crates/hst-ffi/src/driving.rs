//! The driving functions (pedals and lever to the speed reference and the
//! pressure cap): their memory (`hst_driving`), their settings
//! (`hst_driving_config`), inputs and outputs, and `hst_driving_init`,
//! `_step`, `_reset`.

use core::ffi::c_char;

use hst_core::driving::{
    Direction, DriveState, DrivingConfig, DrivingConfigIssue, DrivingError, DrivingFunctions,
    DrivingOutput, DrivingRule, OperatorInput,
};
use hst_core::engine::MAX_CURVE_POINTS;

use crate::check::{check_config, write_default, ConfigIssue};
use crate::config::hst_config;
use crate::controller::hst_reference;
use crate::handle::{self, inputs, marked_slot_mut, read, status_of, Handle};
use crate::status::hst_status::{self, *};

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

/// What the caller's memory holds after `hst_driving_init`: the driving
/// functions.
impl Handle for hst_driving {
    type State = DrivingFunctions;
    /// "HSTDRIV1": marks memory that `hst_driving_init` has set up.
    const MAGIC: u64 = 0x4853_5444_5249_5631;
    const SIZE: usize = HST_DRIVING_SIZE;
    const ALIGN: usize = HST_DRIVING_ALIGN;
}

const _: () = handle::fits::<hst_driving>();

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
    /// (`hst_scenario::Operator::default`) on the reference vehicle
    /// (wheel 0.6 m, gearbox 2.5, axle 10) and engine (`[engine]`'s
    /// full-load curve), converted exactly as
    /// `hst_scenario::Operator::to_driving_config` does.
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
    handle::size::<hst_driving>()
}

/// The alignment, in bytes, the driving functions' memory needs in this
/// build (≤ HST_DRIVING_ALIGN).
#[no_mangle]
pub extern "C" fn hst_driving_align() -> usize {
    handle::align::<hst_driving>()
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
    // SAFETY: the caller's contract, passed on.
    unsafe { write_default(out) }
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
    // SAFETY: `controller` and `cfg` are null or readable (the caller's contract).
    let inputs = unsafe { read(controller).zip(read(cfg)) };
    // SAFETY: the caller's contract for `mem`.
    unsafe {
        handle::init(mem, mem_size, inputs, |(controller, cfg)| {
            let c = controller.to_valid_controller_config()?;
            Ok(DrivingFunctions::try_new(
                cfg.to_driving_config(),
                c.nominal,
                c.u_md,
                c.dp_ref_max_pa,
                c.sample_time_s,
                omega0_rad_s,
            )?)
        })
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
    status_of(|| {
        // SAFETY: the caller's contract for `d`.
        let driving = unsafe { marked_slot_mut(d) }?;
        // SAFETY: the caller's contract for `op` and `drive`.
        let (op, drive) = unsafe { inputs(op, drive, out) }.ok_or(HST_ERR_NULL)?;
        let mut next = driving.clone();
        let o = next.step(&OperatorInput::from(&op), &DriveState::from(&drive));
        let o = hst_driving_output::from(&o);
        if !(o.reference.is_finite() && o.dp_cap_pa.is_finite() && o.demand_rad_s.is_finite()) {
            return Err(HST_ERR_REFERENCE_NOT_FINITE);
        }
        *driving = next;
        // SAFETY: non-null and writable by the contract; written unaligned.
        unsafe { out.write_unaligned(o) };
        Ok(())
    })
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
    status_of(|| {
        // SAFETY: the caller's contract for `d`.
        let driving = unsafe { marked_slot_mut(d) }?;
        if !omega0_rad_s.is_finite() {
            return Err(HST_ERR_REFERENCE_NOT_FINITE);
        }
        driving.reset(omega0_rad_s);
        Ok(())
    })
}
