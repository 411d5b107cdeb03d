//! FMU-state handling shared by the FMI 2 and FMI 3 entry points: the importer's opaque
//! state pointer is a boxed [`Snapshot`]; these functions check the pointers and move
//! snapshots in and out of the instance.

use std::ffi::c_void;

use crate::fmi2::{bad_pointer, slice};
use crate::instance::{Fail, Instance, Snapshot, Status};

/// `GetFMUstate`: a new box in `*state`, or the existing one overwritten.
pub(crate) unsafe fn get(inst: &Instance, state: *mut *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    let snap = inst.snapshot();
    if (*state).is_null() {
        *state = Box::into_raw(Box::new(snap)) as *mut c_void;
    } else {
        *(*state as *mut Snapshot) = snap;
    }
    Ok(())
}

pub(crate) unsafe fn set(inst: &mut Instance, state: *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    inst.restore(&*(state as *const Snapshot));
    Ok(())
}

pub(crate) unsafe fn free(state: *mut *mut c_void) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    if !(*state).is_null() {
        drop(Box::from_raw(*state as *mut Snapshot));
        *state = std::ptr::null_mut();
    }
    Ok(())
}

pub(crate) unsafe fn size(
    inst: &Instance,
    state: *mut c_void,
    size: *mut usize,
) -> Result<(), Fail> {
    if state.is_null() || size.is_null() {
        return Err(bad_pointer("FMU state or size"));
    }
    *size = inst.serialize(&*(state as *const Snapshot)).len();
    Ok(())
}

pub(crate) unsafe fn serialize(
    inst: &Instance,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Result<(), Fail> {
    if state.is_null() || bytes.is_null() {
        return Err(bad_pointer("FMU state or serialized state"));
    }
    let data = inst.serialize(&*(state as *const Snapshot));
    if data.len() > size {
        return Err(Fail {
            status: Status::Error,
            message: format!(
                "buffer of {size} bytes; the state needs {} (SerializedFMUStateSize)",
                data.len()
            ),
        });
    }
    std::ptr::copy_nonoverlapping(data.as_ptr(), bytes, data.len());
    Ok(())
}

pub(crate) unsafe fn deserialize(
    inst: &Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Result<(), Fail> {
    if state.is_null() {
        return Err(bad_pointer("FMU state"));
    }
    let data = slice(bytes, size).ok_or_else(|| bad_pointer("serialized state"))?;
    let snap = inst.deserialize(data)?;
    if !(*state).is_null() {
        drop(Box::from_raw(*state as *mut Snapshot));
    }
    *state = Box::into_raw(Box::new(snap)) as *mut c_void;
    Ok(())
}
