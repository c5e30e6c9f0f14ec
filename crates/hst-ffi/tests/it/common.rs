//! What the C API's tests share: caller-provided memory of the three
//! handles, the defaults the `*_config_default` functions write, a
//! `*_config_check` call and an error's name as strings, what the ECU
//! measures along a simulated run, and the default configuration as a
//! scenario.

use hst_ffi::hst_status::{HST_ERR_NULL, HST_OK};
use hst_ffi::*;
use hst_scenario::{defaults_of_format, Scenario};
use hst_sim::trace::TraceRow;
use std::f64::consts::TAU;
use std::ffi::{c_char, CStr};
use std::marker::PhantomData;
use std::mem::MaybeUninit;

/// `N` bytes of memory for a handle `H`, as a C caller would provide it
/// (`static uint64_t mem[N / 8];`): aligned to 8, zeroed.
#[repr(C, align(8))]
pub struct Memory<const N: usize, H>(pub [u8; N], PhantomData<H>);

impl<const N: usize, H> Memory<N, H> {
    pub fn new() -> Box<Self> {
        Box::new(Self([0; N], PhantomData))
    }
    pub fn ptr(&mut self) -> *mut H {
        self.0.as_mut_ptr().cast()
    }
}

/// Controller memory as a C caller would provide it.
pub type Mem = Memory<HST_CONTROLLER_SIZE, hst_controller>;
/// Governor memory as a C caller would provide it.
pub type GovMem = Memory<HST_GOVERNOR_SIZE, hst_governor>;
/// Driving functions' memory as a C caller would provide it.
pub type DrivingMem = Memory<HST_DRIVING_SIZE, hst_driving>;

/// What a `*_config_default` function writes.
fn written_by<T>(default: unsafe extern "C" fn(*mut T)) -> T {
    let mut cfg = MaybeUninit::<T>::uninit();
    // SAFETY: a writable T, which the function fills.
    unsafe {
        default(cfg.as_mut_ptr());
        cfg.assume_init()
    }
}

/// What `hst_config_default` writes.
pub fn default_config() -> hst_config {
    written_by(hst_config_default)
}

/// What `hst_governor_config_default` writes.
pub fn default_governor_config() -> hst_governor_config {
    written_by(hst_governor_config_default)
}

/// What `hst_driving_config_default` writes.
pub fn default_driving_config() -> hst_driving_config {
    written_by(hst_driving_config_default)
}

/// A `*_config_check` function.
pub type CheckFn<T> = unsafe extern "C" fn(*const T, *mut c_char, usize) -> hst_status;

/// A configuration of the C API and its `*_config_check` function.
pub trait Checked: Sized {
    const CHECK: CheckFn<Self>;
}

impl Checked for hst_config {
    const CHECK: CheckFn<Self> = hst_config_check;
}

impl Checked for hst_governor_config {
    const CHECK: CheckFn<Self> = hst_governor_config_check;
}

impl Checked for hst_driving_config {
    const CHECK: CheckFn<Self> = hst_driving_config_check;
}

/// Its `*_config_check` on `cfg` (null or valid): the code and the field it
/// names (into a 64-byte buffer that is not zero before: the NUL is the
/// function's).
pub fn check<T: Checked>(cfg: *const T) -> (hst_status, String) {
    let mut field = [0x55 as c_char; 64];
    // SAFETY: `cfg` null or valid; the buffer's real size.
    let code = unsafe { T::CHECK(cfg, field.as_mut_ptr(), field.len()) };
    // SAFETY: NUL-terminated within the buffer.
    let field = unsafe { CStr::from_ptr(field.as_ptr()) };
    (code, field.to_str().expect("UTF-8").to_string())
}

/// Its `*_config_check` passes `defaults` and refuses null, naming no field.
pub fn assert_passes_and_refuses_null<T: Checked>(defaults: &T) {
    assert_eq!(check(defaults), (HST_OK, String::new()));
    assert_eq!(check(std::ptr::null::<T>()), (HST_ERR_NULL, String::new()));
}

/// `hst_error_name(code)`.
pub fn error_name(code: i32) -> String {
    // SAFETY: hst_error_name returns a static NUL-terminated string.
    unsafe { CStr::from_ptr(hst_error_name(code)) }
        .to_str()
        .expect("ASCII")
        .to_string()
}

/// What the ECU measured along the run `rows` (the trace's pressures, tilt
/// angles and pump speed; the encoder counts of its motor speed, integrated).
pub fn measurements(rows: &[TraceRow], counts_per_rev: u32) -> Vec<hst_measurements> {
    let mut theta = 0.0;
    let mut prev: Option<&TraceRow> = None;
    rows.iter()
        .map(|r| {
            if let Some(p) = prev {
                theta += 0.5 * (r.t_s - p.t_s) * (r.omega_rad_s + p.omega_rad_s);
            }
            prev = Some(r);
            hst_measurements {
                p_a_pa: r.p_a_bar * 1e5,
                p_b_pa: r.p_b_bar * 1e5,
                encoder_count: (theta / TAU * f64::from(counts_per_rev)).floor() as i64 as i32,
                alpha_p: r.alpha_p,
                alpha_m: r.alpha_m,
                pump_speed_rad_s: r.omega_p_rad_s,
            }
        })
        .collect()
}

/// The built-in `paper` scenario as format 1 meant it (the paper's front
/// end, the first-order torque filter, no pressure priority, the gains of
/// then: `hst_scenario::defaults_of_format`), then `sets`: what
/// `hst_config_default` must equal, changed by `sets`.
pub fn c_default_scenario(sets: &[&str]) -> Scenario {
    let mut all = defaults_of_format(1);
    all.extend(sets.iter().map(|s| s.to_string()));
    Scenario::builtin("paper", &all)
        .expect("built in")
        .expect("valid")
}
