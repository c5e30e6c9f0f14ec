//! The handles (`hst_controller`, `hst_governor`, `hst_driving`): memory the
//! caller provides, one checked slot in it and one init protocol for all
//! three. A handle type says what its slot holds ([`Handle`]); the rest is
//! generic: [`size`] and [`align`] (the `*_size` and `*_align` functions),
//! [`fits`] (the compile-time check against the header's figures),
//! [`init`] (the `*_init` functions) and [`marked_slot`],
//! [`marked_slot_mut`] (every other function's check of its handle), with
//! [`read`] and [`inputs`] for their inputs and [`status_of`] for their
//! result.

use core::mem::{align_of, size_of};

use crate::check::ConfigIssue;
use crate::status::hst_status::{self, *};

/// An opaque C handle: what its memory holds once its `*_init` has set it up.
pub(crate) trait Handle {
    /// The state in the slot, after the magic.
    type State;
    /// Marks memory that the handle's `*_init` has set up (eight ASCII
    /// characters, e.g. "HSTCTRL1").
    const MAGIC: u64;
    /// HST_*_SIZE: the bytes the header tells the caller to provide.
    const SIZE: usize;
    /// HST_*_ALIGN: the alignment the caller's memory must have.
    const ALIGN: usize;
}

/// What the caller's memory of a handle holds after its `*_init`: the magic
/// first (at offset 0, whatever the state), then the state.
#[repr(C)]
struct Slot<S> {
    /// [`Handle::MAGIC`] once initialised.
    magic: u64,
    state: S,
}

/// The bytes a handle `H` needs in this build (≤ `H::SIZE`).
pub(crate) const fn size<H: Handle>() -> usize {
    size_of::<Slot<H::State>>()
}

/// The alignment, in bytes, a handle `H`'s memory needs in this build
/// (≤ `H::ALIGN`).
pub(crate) const fn align<H: Handle>() -> usize {
    align_of::<Slot<H::State>>()
}

/// Compile-time check (`const _: () = fits::<H>();`) that the header's
/// figures hold `H`'s slot: at most `H::SIZE` bytes, aligned to at most
/// `H::ALIGN`, and `H::SIZE` a multiple of `H::ALIGN` (an array of u64 of
/// `H::SIZE / 8` elements is the memory).
pub(crate) const fn fits<H: Handle>() {
    assert!(size::<H>() <= H::SIZE);
    assert!(align::<H>() <= H::ALIGN);
    assert!(H::SIZE.is_multiple_of(H::ALIGN));
}

/// Checks that `mem` can hold `needed` bytes aligned to `align`: HST_OK or
/// an error code.
fn check_storage<T>(mem: *const T, size: usize, align: usize, needed: usize) -> hst_status {
    if mem.is_null() {
        HST_ERR_NULL
    } else if !mem.addr().is_multiple_of(align) {
        HST_ERR_MISALIGNED
    } else if size < needed {
        HST_ERR_BUFFER_TOO_SMALL
    } else {
        HST_OK
    }
}

/// `*p` (any alignment), or `None` if `p` is null: an input of an `*_init`.
///
/// # Safety
///
/// `p` is null or points to a readable `T`.
pub(crate) unsafe fn read<T>(p: *const T) -> Option<T> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null, readable by the caller's contract; read unaligned.
        Some(unsafe { p.read_unaligned() })
    }
}

/// The two inputs `a`, `b` of a step (any alignment), if neither they nor
/// its output `out` is null.
///
/// # Safety
///
/// `a` and `b` are null or point to a readable `A` and `B`.
pub(crate) unsafe fn inputs<A, B, O>(a: *const A, b: *const B, out: *mut O) -> Option<(A, B)> {
    if out.is_null() {
        return None;
    }
    // SAFETY: the caller's contract, passed on.
    unsafe { Some((read(a)?, read(b)?)) }
}

/// The status of a function on a handle: HST_OK when its `body` has done
/// its work, else the error it stopped at.
pub(crate) fn status_of(body: impl FnOnce() -> Result<(), hst_status>) -> hst_status {
    match body() {
        Ok(()) => HST_OK,
        Err(e) => e,
    }
}

/// The `*_init` of every handle. Returns the error of `mem` (null,
/// misaligned to `H::ALIGN`, `mem_size` below [`size`]) with the memory not
/// touched; HST_ERR_NULL if an input pointer was null (`inputs` is `None`:
/// see [`read`]), the memory not touched; else what `make` makes of the
/// inputs: the state, written to `mem` and marked (HST_OK), or an issue,
/// whose code is returned with `mem` marked as not initialised, so that a
/// handle that was there before is no longer usable.
///
/// # Safety
///
/// `mem` is null or points to `mem_size` writable bytes not otherwise in use.
pub(crate) unsafe fn init<H: Handle, I>(
    mem: *mut H,
    mem_size: usize,
    inputs: Option<I>,
    make: impl FnOnce(I) -> Result<H::State, ConfigIssue>,
) -> hst_status {
    match check_storage(mem, mem_size, H::ALIGN, size::<H>()) {
        HST_OK => {}
        e => return e,
    }
    let Some(inputs) = inputs else {
        return HST_ERR_NULL;
    };
    let slot = mem.cast::<Slot<H::State>>();
    match make(inputs) {
        Ok(state) => {
            // SAFETY: aligned, large enough and writable (checked / contract).
            unsafe {
                slot.write(Slot {
                    magic: H::MAGIC,
                    state,
                });
            }
            HST_OK
        }
        Err(issue) => {
            // SAFETY: aligned, at least 8 bytes and writable (checked / contract).
            unsafe { slot.cast::<u64>().write(0) };
            issue.code
        }
    }
}

/// The state behind a handle `p` that its `*_init` set up (the magic says
/// so), if it did: else the error of the pointer, its alignment to
/// `H::ALIGN`, or HST_ERR_NOT_INITIALISED. The one check behind the
/// controller's, the governor's and the driving functions' handles.
///
/// # Safety
///
/// `p` is null or points to readable memory of at least [`size`] bytes that
/// nothing writes to during `'a`.
pub(crate) unsafe fn marked_slot<'a, H: Handle>(p: *const H) -> Result<&'a H::State, hst_status> {
    match check_storage(p, size::<H>(), H::ALIGN, size::<H>()) {
        HST_OK => {}
        e => return Err(e),
    }
    let slot = p.cast::<Slot<H::State>>();
    // SAFETY: non-null and aligned (checked), readable by the contract; the
    // magic is a u64 at offset 0 (repr(C)).
    let found = unsafe { slot.cast::<u64>().read() };
    if found != H::MAGIC {
        return Err(HST_ERR_NOT_INITIALISED);
    }
    // SAFETY: the magic says `init` wrote a slot of `H` here.
    Ok(unsafe { &(*slot).state })
}

/// [`marked_slot`], mutable.
///
/// # Safety
///
/// As [`marked_slot`], and the memory is writable and not aliased during `'a`.
pub(crate) unsafe fn marked_slot_mut<'a, H: Handle>(
    p: *mut H,
) -> Result<&'a mut H::State, hst_status> {
    // SAFETY: forwarded contract.
    unsafe { marked_slot::<H>(p) }?;
    // SAFETY: checked pointer, alignment and the magic; the caller
    // guarantees exclusive, writable access.
    Ok(unsafe { &mut (*p.cast::<Slot<H::State>>()).state })
}
