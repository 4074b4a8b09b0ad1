//! `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` and their serialisation: the
//! FMU-state functions of the `extern "C"` layer, with the same guarantees as the rest of it.
//! FMI 3.0's `fmi3GetFMUState` and the others have the same arguments; each function takes
//! the standard of its caller, which names it in messages.

use super::{guard_in, non_null, slice, slice_mut};
use crate::Error;
use crate::{Model, Standard};

use crate::instance::{Instance, Snapshot};
use crate::types::*;

/// `fmi2GetFMUstate`: allocates a new state, or overwrites `*state` when it is one.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn get_fmu_state<M: Model>(
    c: fmi2Component,
    standard: Standard,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = standard.pick("fmi2GetFMUstate", "fmi3GetFMUState");
    // SAFETY: `guard` checks `c`; `state` is checked for NULL, and `*state` is NULL or a
    // snapshot this FMU made, which `check_snapshot` verifies before it is written.
    unsafe {
        guard_in::<M>(c, standard, function, |inst| {
            non_null(!state.is_null(), function, "FMUstate")?;
            let snap = inst.snapshot()?;
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(Box::new(snap)).cast();
            } else {
                Instance::<M>::check_snapshot(&*existing, function)?;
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
pub unsafe fn set_fmu_state<M: Model>(
    c: fmi2Component,
    standard: Standard,
    state: fmi2FMUstate,
) -> fmi2Status {
    let function = standard.pick("fmi2SetFMUstate", "fmi3SetFMUState");
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard_in::<M>(c, standard, function, |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), function, "FMUstate")?;
            inst.restore(&*snap)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn free_fmu_state<M: Model>(
    c: fmi2Component,
    standard: Standard,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = standard.pick("fmi2FreeFMUstate", "fmi3FreeFMUState");
    // SAFETY: `guard` checks `c`; `*state` is NULL or a snapshot this FMU allocated with
    // `Box::into_raw`, which `check_snapshot` verifies and `invalidate_snapshot` marks
    // before it is freed once.
    unsafe {
        guard_in::<M>(c, standard, function, |_inst| {
            non_null(!state.is_null(), function, "FMUstate")?;
            let snap = (*state).cast::<Snapshot<M>>();
            if snap.is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            Instance::<M>::check_snapshot(&*snap, function)?;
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
    standard: Standard,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let function = standard.pick("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize");
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard_in::<M>(c, standard, function, |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), function, "FMUstate")?;
            non_null(!size.is_null(), function, "size")?;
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
    standard: Standard,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let function = standard.pick("fmi2SerializeFMUstate", "fmi3SerializeFMUState");
    // SAFETY: `guard` checks `c`; the snapshot pointer is checked for NULL and is one this
    // FMU made (`restore`/`serialize` verify its tag), and output pointers are checked for
    // NULL and hold what the importer promises.
    unsafe {
        guard_in::<M>(c, standard, function, |inst| {
            let snap = state.cast::<Snapshot<M>>();
            non_null(!snap.is_null(), function, "FMUstate")?;
            let data = inst.serialize(&*snap)?;
            if size != data.len() {
                return Err(Error::Argument {
                    function,
                    message: format!(
                        "size = {size} is invalid: the state needs exactly {} bytes",
                        data.len()
                    ),
                });
            }
            let out = slice_mut(bytes.cast::<u8>(), size, function, "serializedState")?;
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
    standard: Standard,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let function = standard.pick("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState");
    // SAFETY: `guard` checks `c`; `state` is checked for NULL, and `*state` is NULL or a
    // snapshot this FMU made, which `check_snapshot` verifies before it is written.
    unsafe {
        guard_in::<M>(c, standard, function, |inst| {
            non_null(!state.is_null(), function, "FMUstate")?;
            let data = slice(bytes.cast::<u8>(), size, function, "serializedState")?;
            let snap = inst.deserialize(data)?;
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(Box::new(snap)).cast();
            } else {
                Instance::<M>::check_snapshot(&*existing, function)?;
                *existing = snap;
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}
