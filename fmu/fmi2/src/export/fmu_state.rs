//! `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` and their serialisation: the
//! FMU-state functions of the `extern "C"` layer, with the same guarantees as the rest of it.

use super::{guard, non_null, slice, slice_mut};
use crate::Error;
use crate::Model;
use crate::instance::{Instance, Snapshot};
use crate::types::*;

/// `fmi2GetFMUstate`: allocates a new state, or overwrites `*state` when it is one.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `guard` checks `c`; `state` is checked for NULL, and `*state` is NULL or a
    // snapshot this FMU made, which `check_snapshot` verifies before it is written.
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", |inst| {
            non_null(!state.is_null(), "fmi2GetFMUstate", "FMUstate")?;
            let snap = inst.snapshot()?;
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(Box::new(snap)).cast();
            } else {
                Instance::<M>::check_snapshot(&*existing, "fmi2GetFMUstate")?;
                *existing = snap;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), "fmi2SetFMUstate", "FMUstate")?;
            inst.restore(&*snap)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `guard` checks `c`; `*state` is NULL or a snapshot this FMU allocated with
    // `Box::into_raw`, which `check_snapshot` verifies and `invalidate_snapshot` marks
    // before it is freed once.
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", |_inst| {
            non_null(!state.is_null(), "fmi2FreeFMUstate", "FMUstate")?;
            let snap = (*state).cast::<Snapshot<M>>();
            if snap.is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            Instance::<M>::check_snapshot(&*snap, "fmi2FreeFMUstate")?;
            Instance::<M>::invalidate_snapshot(&mut *snap);
            drop(Box::from_raw(snap));
            *state = std::ptr::null_mut();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), "fmi2SerializedFMUstateSize", "FMUstate")?;
            non_null(!size.is_null(), "fmi2SerializedFMUstateSize", "size")?;
            *size = inst.serialize(&*snap)?.len();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be the size reported by
/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), "fmi2SerializeFMUstate", "FMUstate")?;
            let data = inst.serialize(&*snap)?;
            if size != data.len() {
                return Err(Error::Argument {
                    function: "fmi2SerializeFMUstate",
                    message: format!(
                        "size = {size} is invalid: the state needs exactly {} bytes",
                        data.len()
                    ),
                });
            }
            let out = slice_mut(
                bytes.cast::<u8>(),
                size,
                "fmi2SerializeFMUstate",
                "serializedState",
            )?;
            out.copy_from_slice(&data);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a new state from bytes, or overwrites `*state`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; `state` is checked for NULL, and `*state` is NULL or a
    // snapshot this FMU made, which `check_snapshot` verifies before it is written.
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
            non_null(!state.is_null(), "fmi2DeSerializeFMUstate", "FMUstate")?;
            let data = slice(
                bytes.cast::<u8>(),
                size,
                "fmi2DeSerializeFMUstate",
                "serializedState",
            )?;
            let snap = inst.deserialize(data)?;
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(Box::new(snap)).cast();
            } else {
                Instance::<M>::check_snapshot(&*existing, "fmi2DeSerializeFMUstate")?;
                *existing = snap;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}
