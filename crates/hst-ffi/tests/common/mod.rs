//! What the C API's tests share: caller-provided controller memory, the
//! default configuration, and what it is as a scenario.
#![allow(dead_code)] // each test file uses a part

use hst_ffi::*;
use hst_sim::scenario::Scenario;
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

/// `hst_config_default`'s choices as overrides of the built-in `paper`
/// scenario (stated, so that the comparisons do not depend on the
/// scenario's own: the paper's front end, the first-order torque filter,
/// no pressure priority).
pub const C_DEFAULT: &[&str] = &[
    "controller.estimator=paper",
    "controller.pressure_reference.torque_filter=first-order",
    "controller.smc.pressure_priority=false",
];

/// The built-in `paper` scenario with [`C_DEFAULT`], then `sets`: what
/// `hst_config_default` must equal, changed by `sets`.
pub fn c_default_scenario(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = C_DEFAULT
        .iter()
        .chain(sets)
        .map(|s| s.to_string())
        .collect();
    Scenario::builtin("paper", &sets)
        .expect("built in")
        .expect("valid")
}
