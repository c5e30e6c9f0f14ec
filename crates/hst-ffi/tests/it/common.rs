//! What the C API's tests share: caller-provided controller memory, the
//! default configuration, and what it is as a scenario.

use hst_ffi::*;
use hst_sim::scenario::{defaults_of_format, Scenario};
use std::mem::MaybeUninit;

/// Controller memory as a C caller would provide it.
#[repr(C, align(8))]
pub struct Mem(pub [u8; HST_CONTROLLER_SIZE]);

impl Mem {
    pub fn new() -> Box<Self> {
        Box::new(Mem([0; HST_CONTROLLER_SIZE]))
    }
    pub fn ptr(&mut self) -> *mut hst_controller {
        self.0.as_mut_ptr().cast()
    }
}

/// What `hst_config_default` writes.
pub fn default_config() -> hst_config {
    let mut cfg = MaybeUninit::<hst_config>::uninit();
    // SAFETY: a writable hst_config.
    unsafe {
        hst_config_default(cfg.as_mut_ptr());
        cfg.assume_init()
    }
}

/// The built-in `paper` scenario as format 1 meant it (the paper's front
/// end, the first-order torque filter, no pressure priority, the gains of
/// then: `hst_sim::scenario::defaults_of_format`), then `sets`: what
/// `hst_config_default` must equal, changed by `sets`.
pub fn c_default_scenario(sets: &[&str]) -> Scenario {
    let mut all = defaults_of_format(1);
    all.extend(sets.iter().map(|s| s.to_string()));
    Scenario::builtin("paper", &all)
        .expect("built in")
        .expect("valid")
}
