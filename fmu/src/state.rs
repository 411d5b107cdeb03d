//! FMU states for the FMI 2 and FMI 3 entry points: the importer's opaque state pointer
//! is a boxed [`Snapshot`]; these functions check the pointers and move snapshots in and
//! out of the instance.
//!
//! Every function's contract: a state pointer is null or one these functions boxed and
//! have not freed (FMI hands back only states the FMU made), and byte arrays are valid for
//! their lengths.

use std::ffi::c_void;

use crate::ffi::{bad_pointer, slice};
use crate::instance::{Fail, Instance, Snapshot, Status};

/// `GetFMUstate`: a new box in `*state`, or the existing one overwritten.
///
/// # Safety
/// `state` is null or writable; `*state` is null or a live state of this module.
pub(crate) unsafe fn get(inst: &Instance, state: *mut *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    let snap = inst.snapshot();
    // SAFETY: `state` is non-null and writable; a non-null `*state` is a live boxed
    // Snapshot (the contract above), so it may be overwritten in place.
    unsafe {
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snap)) as *mut c_void;
        } else {
            *(*state as *mut Snapshot) = snap;
        }
    }
    Ok(())
}

/// `SetFMUstate`: the instance restored from `state`.
///
/// # Safety
/// `state` is null or a live state of this module.
pub(crate) unsafe fn set(inst: &mut Instance, state: *mut c_void) -> Result<(), Fail> {
    // SAFETY: null, or a live boxed Snapshot (the contract above).
    let snap = unsafe { snapshot(state) }?;
    inst.restore(snap);
    Ok(())
}

/// `FreeFMUstate`: frees `*state` and nulls it.
///
/// # Safety
/// `state` is null or writable; `*state` is null or a live state of this module.
pub(crate) unsafe fn free(state: *mut *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    // SAFETY: `state` is non-null and writable, `*state` null or a Box this module made.
    unsafe {
        if !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
            *state = std::ptr::null_mut();
        }
    }
    Ok(())
}

/// `SerializedFMUstateSize`.
///
/// # Safety
/// `state` is null or a live state of this module; `size` is null or writable.
pub(crate) unsafe fn size(
    inst: &Instance,
    state: *mut c_void,
    size: *mut usize,
) -> Result<(), Fail> {
    if size.is_null() {
        return Err(bad_pointer("size"));
    }
    // SAFETY: the contract above for `state`; `size` is non-null and writable.
    unsafe { *size = inst.serialize(snapshot(state)?).len() };
    Ok(())
}

/// `SerializeFMUstate`: the state's bytes into `bytes` (`size` of them available).
///
/// # Safety
/// `state` is null or a live state of this module; `bytes` is null or writable for `size`.
pub(crate) unsafe fn serialize(
    inst: &Instance,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Result<(), Fail> {
    if bytes.is_null() {
        return Err(bad_pointer("serialized state"));
    }
    // SAFETY: the contract above for `state`.
    let data = inst.serialize(unsafe { snapshot(state) }?);
    if data.len() > size {
        return Err(Fail {
            status: Status::Error,
            message: format!(
                "buffer of {size} bytes; the state needs {} (SerializedFMUStateSize)",
                data.len()
            ),
        });
    }
    // SAFETY: `bytes` is writable for `size` ≥ `data.len()` bytes, and cannot overlap the
    // freshly allocated `data`.
    unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), bytes, data.len()) };
    Ok(())
}

/// `DeSerializeFMUstate`: a new state in `*state` from `size` bytes (a previous one there
/// is freed).
///
/// # Safety
/// `bytes` is null or readable for `size`; `state` is null or writable, `*state` null or a
/// live state of this module.
pub(crate) unsafe fn deserialize(
    inst: &Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    // SAFETY: `bytes` readable for `size` (the contract above).
    let data = unsafe { slice(bytes, size) }.ok_or_else(|| bad_pointer("serialized state"))?;
    let snap = inst.deserialize(data)?;
    // SAFETY: `state` non-null and writable; a non-null `*state` is a Box of this module.
    unsafe {
        if !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
        }
        *state = Box::into_raw(Box::new(snap)) as *mut c_void;
    }
    Ok(())
}

/// The snapshot behind a state pointer.
///
/// # Safety
/// `state` is null or a live boxed [`Snapshot`] that outlives `'a`.
unsafe fn snapshot<'a>(state: *mut c_void) -> Result<&'a Snapshot, Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    // SAFETY: non-null, hence a live Snapshot by the contract above.
    Ok(unsafe { &*(state as *const Snapshot) })
}
