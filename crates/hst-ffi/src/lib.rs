//! # hst-ffi
//!
//! The deployable drive controller ([`hst_core::controller::DriveController`]),
//! the reference governor and the driving functions
//! ([`hst_core::driving::DrivingFunctions`]: pedals and lever to the
//! reference and the pressure cap) as a C component: `extern "C"` functions over `#[repr(C)]` structs, no
//! global state, no allocation (the caller provides the controller's
//! memory), no reachable panic. The C header `include/hst.h` is generated from
//! this crate's source by cbindgen (the test `header` of `tests/it` checks it
//! is current): this file's items first, then the modules' in the order of
//! their `mod` lines below.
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
//! [`HST_ERR_NULL`](hst_status::HST_ERR_NULL)); a non-null pointer must
//! point to readable (or, for outputs, writable) memory of the pointed-to
//! type. Input and output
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
// The C names are the Rust names: what the header shows is what the source says.
#![allow(non_camel_case_types)]

#[cfg(not(target_os = "none"))]
extern crate std;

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

// The modules in the header's order: cbindgen emits the constants and the
// functions of each module in turn, in the order of these lines (one a
// group, so that rustfmt, which sorts `mod` lines within a group, keeps it).

// HST_CONTROLLER_SIZE, HST_CONTROLLER_ALIGN, hst_controller and its memory.
mod memory;

// hst_status, hst_error_name.
mod status;

// HST_LAW_* and the other enumerations, hst_config, hst_config_default,
// hst_config_check.
mod config;

// HST_STATUS_*, HST_SENSOR_*, hst_measurements, hst_reference, hst_output,
// hst_controller_init, _step, _step_capped, _reset, _status, _fault.
mod controller;

// HST_GOVERNOR_*, hst_governor, hst_governor_config, hst_segment,
// hst_governor_*.
mod governor;

// HST_DRIVING_*, HST_DIRECTION_*, hst_driving, hst_operator,
// hst_driving_config, hst_drive_state, hst_driving_output, hst_driving_*.
mod driving;

// The handles' slot and init protocol (no C items).
mod handle;

// ConfigIssue, c_field, the bodies of the *_config_default and
// *_config_check functions (no C items).
mod check;

pub use check::*;
pub use config::*;
pub use controller::*;
pub use driving::*;
pub use governor::*;
pub use memory::*;
pub use status::*;
