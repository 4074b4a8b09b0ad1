//! The C types of the FMI 3.0 standard (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`), as
//! far as the shell needs them.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_void};

use crate::types::fmi2Status;

/// `fmi3Instance`: the instance pointer handed to the importer.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer, passed back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: a saved state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`.
pub type fmi3ValueReference = u32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3Boolean`, a C `bool`. Read as a byte, so that no value an importer passes is
/// undefined behaviour here: 0 is false, anything else true.
pub type fmi3Boolean = u8;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`.
pub type fmi3String = *const fmi3Char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`.
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock`, a C `bool` (read as a byte, as [`fmi3Boolean`]).
pub type fmi3Clock = u8;

/// `fmi3True`.
pub const FMI3_TRUE: fmi3Boolean = 1;
/// `fmi3False`.
pub const FMI3_FALSE: fmi3Boolean = 0;

/// `fmi3Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum fmi3Status {
    /// All well.
    fmi3OK = 0,
    /// Something is not right, but the computation can go on.
    fmi3Warning = 1,
    /// The call was not carried out; the importer may retry.
    fmi3Discard = 2,
    /// The call failed; the instance can be reset or freed.
    fmi3Error = 3,
    /// The instance is unusable; only `fmi3FreeInstance` is allowed.
    fmi3Fatal = 4,
}

impl From<fmi2Status> for fmi3Status {
    /// The shell's statuses keep their meaning; FMI 3.0 has no pending status, and the
    /// shell never returns one.
    fn from(s: fmi2Status) -> Self {
        match s {
            fmi2Status::fmi2OK => fmi3Status::fmi3OK,
            fmi2Status::fmi2Warning => fmi3Status::fmi3Warning,
            fmi2Status::fmi2Discard => fmi3Status::fmi3Discard,
            fmi2Status::fmi2Error | fmi2Status::fmi2Pending => fmi3Status::fmi3Error,
            fmi2Status::fmi2Fatal => fmi3Status::fmi3Fatal,
        }
    }
}

/// `fmi3LogMessageCallback`.
pub type fmi3LogMessageCallback = unsafe extern "C" fn(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
);

/// `fmi3IntermediateUpdateCallback` (never called: the FMUs provide no intermediate
/// update).
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    environment: fmi3InstanceEnvironment,
    intermediate_update_time: fmi3Float64,
    intermediate_variable_set_requested: fmi3Boolean,
    intermediate_variable_get_allowed: fmi3Boolean,
    intermediate_step_finished: fmi3Boolean,
    can_return_early: fmi3Boolean,
    early_return_requested: *mut fmi3Boolean,
    early_return_time: *mut fmi3Float64,
);

/// `fmi3ClockUpdateCallback` (Scheduled Execution, not supported).
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(environment: fmi3InstanceEnvironment);

/// `fmi3LockPreemptionCallback` and `fmi3UnlockPreemptionCallback` (Scheduled Execution,
/// not supported).
pub type fmi3PreemptionCallback = unsafe extern "C" fn();
