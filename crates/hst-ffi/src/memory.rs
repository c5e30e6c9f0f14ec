//! The controller's memory: what the caller provides for an `hst_controller`
//! (HST_CONTROLLER_SIZE bytes aligned to HST_CONTROLLER_ALIGN) and what it
//! holds. Its own module, ahead of the return codes and the configuration,
//! because that is where the header has it: cbindgen emits the items in the
//! order of the `mod` lines (the controller's functions are in
//! [`crate::controller`]).

use hst_core::controller::DriveController;

use crate::handle::{self, Handle};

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

/// What the slot of an `hst_controller` holds after the magic (the layout of
/// a `#[repr(C)]` struct: the fields in this order).
#[repr(C)]
pub(crate) struct ControllerState {
    /// Status bits of the last step.
    pub(crate) status: u32,
    /// Latched fault mask of the last step.
    pub(crate) fault: u8,
    pub(crate) controller: DriveController,
}

impl Handle for hst_controller {
    type State = ControllerState;
    /// "HSTCTRL1": marks memory that `hst_controller_init` has set up.
    const MAGIC: u64 = 0x4853_5443_5452_4c31;
    const SIZE: usize = HST_CONTROLLER_SIZE;
    const ALIGN: usize = HST_CONTROLLER_ALIGN;
}

const _: () = handle::fits::<hst_controller>();

/// The bytes a controller needs in this build (≤ HST_CONTROLLER_SIZE): a
/// start-up check that the header and the library agree.
#[no_mangle]
pub extern "C" fn hst_controller_size() -> usize {
    handle::size::<hst_controller>()
}

/// The alignment, in bytes, a controller's memory needs in this build
/// (≤ HST_CONTROLLER_ALIGN).
#[no_mangle]
pub extern "C" fn hst_controller_align() -> usize {
    handle::align::<hst_controller>()
}
