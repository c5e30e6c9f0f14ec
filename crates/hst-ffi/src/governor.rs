//! The reference governor: its memory (`hst_governor`), its settings
//! (`hst_governor_config`), the plan (`hst_segment`) and
//! `hst_governor_init`, `_step`, `_reset`.

use core::ffi::c_char;
use core::mem::{align_of, size_of};

use hst_core::governor::{GovernorConfig, GovernorError, GovernorInput, ReferenceGovernor};
use hst_core::trajectory::{Segment, SpeedTrajectory};

use crate::check::{check_config, write_default, ConfigIssue};
use crate::config::hst_config;
use crate::controller::hst_reference;
use crate::handle::{self, marked_slot_mut, read, status_of, Handle};
use crate::status::hst_status::{self, *};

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

/// What the caller's memory holds after `hst_governor_init`: the governor.
impl Handle for hst_governor {
    type State = ReferenceGovernor;
    /// "HSTGOVR1": marks memory that `hst_governor_init` has set up.
    const MAGIC: u64 = 0x4853_5447_4f56_5231;
    const SIZE: usize = HST_GOVERNOR_SIZE;
    const ALIGN: usize = HST_GOVERNOR_ALIGN;
}

const _: () = handle::fits::<hst_governor>();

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
/// The bytes a governor needs in this build (≤ HST_GOVERNOR_SIZE): a
/// start-up check that the header and the library agree.
#[no_mangle]
pub extern "C" fn hst_governor_size() -> usize {
    handle::size::<hst_governor>()
}

/// The alignment, in bytes, a governor's memory needs in this build
/// (≤ HST_GOVERNOR_ALIGN).
#[no_mangle]
pub extern "C" fn hst_governor_align() -> usize {
    handle::align::<hst_governor>()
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
    // SAFETY: the caller's contract, passed on.
    unsafe { write_default(out) }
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
    // SAFETY: `controller` and `cfg` are null or readable (the caller's contract).
    let inputs = unsafe { read(controller).zip(read(cfg)) };
    // SAFETY: the caller's contract for `mem`.
    unsafe {
        handle::init(mem, mem_size, inputs, |(controller, cfg)| {
            let c = controller.to_valid_controller_config()?;
            Ok(ReferenceGovernor::new(&c, cfg.to_governor_config())?)
        })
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
    status_of(|| {
        // SAFETY: the caller's contract for `g`.
        let governor = unsafe { marked_slot_mut(g) }?;
        if segments.is_null() || out.is_null() || delay_s.is_null() {
            return Err(HST_ERR_NULL);
        }
        if !segments.addr().is_multiple_of(align_of::<hst_segment>()) {
            return Err(HST_ERR_MISALIGNED);
        }
        if n_segments > HST_GOVERNOR_MAX_SEGMENTS {
            return Err(HST_ERR_TOO_MANY_SEGMENTS);
        }
        if !(initial_omega_rad_s.is_finite() && t_s.is_finite()) {
            return Err(HST_ERR_REFERENCE_NOT_FINITE);
        }
        // SAFETY: non-null and aligned (checked); `n_segments` readable
        // hst_segment that are not written during the call (contract), at most
        // HST_GOVERNOR_MAX_SEGMENTS of them (far below isize::MAX bytes);
        // hst_segment has Segment's size, alignment and field offsets (checked
        // at compile time), and every bit pattern is a valid f64.
        let list = unsafe { core::slice::from_raw_parts(segments.cast::<Segment>(), n_segments) };
        let Ok(plan) = SpeedTrajectory::new(initial_omega_rad_s, list) else {
            return Err(HST_ERR_SEGMENT_INVALID);
        };
        let mut next = governor.clone();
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
            return Err(HST_ERR_REFERENCE_NOT_FINITE);
        }
        *governor = next;
        // SAFETY: non-null and writable by the contract; written unaligned.
        unsafe {
            out.write_unaligned(reference);
            delay_s.write_unaligned(r.delay_s);
        }
        Ok(())
    })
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
    match unsafe { marked_slot_mut(g) } {
        Ok(governor) => {
            governor.reset();
            HST_OK
        }
        Err(e) => e,
    }
}
