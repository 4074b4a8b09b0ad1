//! The FMI 3.0 `extern "C"` layer, generic over the model, with the guarantees of the
//! FMI 2.0 one ([`crate::export`]): pointers checked, slices of checked length, a safe
//! [`Instance`] method returning `Result`, errors logged through the importer's
//! `fmi3LogMessageCallback`, and a panic caught and turned into `fmi3Fatal`.
//! [`export_fmi3!`](crate::export_fmi3) puts it under the `#[no_mangle]` names.

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use super::types::*;
use crate::export::{create, guard_in, non_null, slice, slice_mut, string};
use crate::instance::{Instance, Logger, mask};
use crate::{Error, Model, Standard, fmi2Status};

/// Runs `f` on the FMI 3.0 instance behind `c` (see [`crate::export::guard_in`]).
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate_co_simulation`] and not yet
/// freed.
pub unsafe fn guard<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Error>,
) -> fmi3Status {
    // SAFETY: the caller's promise.
    fmi3Status::from(unsafe { guard_in::<M>(c, Standard::Fmi3, function, f) })
}

/// `fmi3GetVersion`.
pub fn version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The resource folder from FMI 3.0's `resourcePath`: a native path (not a URI), NULL or
/// empty when the importer gives none.
///
/// # Safety
/// `path` must be NULL or NUL-terminated.
unsafe fn resource_folder(
    path: fmi3String,
    function: &'static str,
) -> Result<Option<PathBuf>, Error> {
    if path.is_null() {
        return Ok(None);
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's promise.
    let p = unsafe { string(path, function, "resourcePath") }?;
    Ok((!p.is_empty()).then(|| PathBuf::from(p)))
}

/// `fmi3InstantiateCoSimulation`. Checks the instantiation token and the arguments this
/// FMU cannot honour (event mode, intermediate variables); returns NULL, after logging why,
/// on failure.
///
/// # Safety
/// Pointer arguments must be NULL or valid per the FMI standard.
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    let result = catch_unwind(AssertUnwindSafe(|| {
        let logger = Logger::Fmi3 {
            environment,
            log_message,
        };
        // SAFETY: the importer passes NULL or a NUL-terminated string; `string` rejects
        // NULL.
        let name = unsafe { string(instance_name, F, "instanceName") }
            .map(str::to_owned)
            .unwrap_or_else(|_| "unnamed".into());
        let fail = |message: String| {
            let n = CString::new(name.replace('\0', " ")).unwrap_or_default();
            logger.send(&n, fmi2Status::fmi2Error, &message);
            std::ptr::null_mut()
        };
        if event_mode_used != 0 {
            return fail(format!(
                "{F}: eventModeUsed = true is not supported: {} has no event mode (hasEventMode = false)",
                M::MODEL_IDENTIFIER
            ));
        }
        if n_required_intermediate_variables != 0 {
            return fail(format!(
                "{F}: nRequiredIntermediateVariables = {n_required_intermediate_variables} is invalid: {} provides no intermediate update (valid: 0)",
                M::MODEL_IDENTIFIER
            ));
        }
        // SAFETY: the importer passes NULL or a NUL-terminated string, as FMI 3.0 requires
        // of it; `string` rejects NULL.
        let token = match unsafe { string(instantiation_token, F, "instantiationToken") } {
            Ok(t) => t,
            Err(e) => return fail(e.to_string()),
        };
        // SAFETY: as for the token.
        let resources = match unsafe { resource_folder(resource_path, F) } {
            Ok(r) => r,
            Err(e) => return fail(e.to_string()),
        };
        let logging = logging_on != 0;
        match create::<M>(
            F,
            "instantiationToken",
            &name,
            token,
            resources,
            logger,
            logging,
        ) {
            Ok(c) => c,
            Err(message) => fail(message),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// True when `token` is the instantiation token of model `M` for this resource folder.
///
/// # Safety
/// Pointer arguments must be NULL or NUL-terminated strings.
pub unsafe fn token_matches<M: Model>(token: fmi3String, resource_path: fmi3String) -> bool {
    const F: &str = "fmi3InstantiateCoSimulation";
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer passes NULL or NUL-terminated strings; both functions
        // reject NULL where it is not allowed.
        let (Ok(t), Ok(res)) = (unsafe { string(token, F, "instantiationToken") }, unsafe {
            resource_folder(resource_path, F)
        }) else {
            return false;
        };
        M::guid(res.as_deref()).is_ok_and(|expected| expected == t)
    }))
    .unwrap_or(false)
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: these FMUs are
/// Co-Simulation only. Logs why and returns NULL.
///
/// # Safety
/// `instance_name` must be NULL or NUL-terminated.
pub unsafe fn instantiate_other<M: Model>(
    function: &'static str,
    interface: &'static str,
    instance_name: fmi3String,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's promise; `string` rejects NULL.
        let name = unsafe { string(instance_name, function, "instanceName") }.unwrap_or("unnamed");
        let n = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let logger = Logger::Fmi3 {
            environment,
            log_message,
        };
        logger.send(
            &n,
            fmi2Status::fmi2Error,
            &format!(
                "{function}: {interface} is not supported: {} is a Co-Simulation FMU only",
                M::MODEL_IDENTIFIER
            ),
        );
    }));
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
///
/// # Safety
/// `c` must be NULL or a live instance; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: the caller's promise.
    unsafe { crate::export::free_instance_in::<M>(c, Standard::Fmi3) }
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
    // SAFETY: `guard` checks `c`; the importer promises `categories` holds `n`
    // NUL-terminated strings, and `slice`/`string` reject NULL.
    unsafe {
        guard::<M>(c, F, |inst| {
            let cats = slice(categories, n, F, "categories")?;
            let cats = cats
                .iter()
                .map(|s| string(*s, F, "categories[i]").map(str::to_owned))
                .collect::<Result<Vec<_>, _>>()?;
            inst.set_debug_logging(on != 0, &cats)
        })
    }
}

/// `fmi3EnterInitializationMode`: the start and stop times, then initialisation mode.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: f64,
    start_s: f64,
    stop_defined: fmi3Boolean,
    stop_s: f64,
) -> fmi3Status {
    // SAFETY: `guard` checks `c`.
    unsafe {
        guard::<M>(c, "fmi3EnterInitializationMode", |inst| {
            inst.enter_initialization_mode_at(start_s, (stop_defined != 0).then_some(stop_s))
        })
    }
}

macro_rules! simple {
    ($(#[$doc:meta])* $fn_name:ident, $fmi:literal, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// FMI pointer rules.
        pub unsafe fn $fn_name<M: Model>(c: fmi3Instance) -> fmi3Status {
            // SAFETY: `guard` checks `c`.
            unsafe { guard::<M>(c, $fmi, |inst| inst.$method()) }
        }
    };
}

simple!(
    /// `fmi3ExitInitializationMode`: into Step Mode (there is no event mode).
    exit_initialization_mode, "fmi3ExitInitializationMode", exit_initialization_mode
);
simple!(
    /// `fmi3Terminate`.
    terminate, "fmi3Terminate", terminate
);
simple!(
    /// `fmi3Reset`.
    reset, "fmi3Reset", reset
);

/// A function this FMU declares it does not provide (`why` says which capability): it
/// logs and returns `fmi3Error`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn unsupported<M: Model>(c: fmi3Instance, why: &'static str) -> fmi3Status {
    // SAFETY: `guard` checks `c`.
    unsafe { guard::<M>(c, why, |_| Err(Error::Unsupported(why))) }
}

/// `fmi3Get<Type>` and `fmi3Set<Type>` of the types the table has: the arguments checked,
/// then the body on the instance with the value references and values as slices.
macro_rules! accessor {
    ($(#[$doc:meta])* $name:ident, $fmi:literal, $value:ty, $slice:ident,
     |$inst:ident, $vrs:ident, $vals:ident| $body:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// FMI pointer rules.
        pub unsafe fn $name<M: Model>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: $value,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: `guard` checks `c`; the importer promises `vr` holds `nvr` and
            // `values` `n_values` elements (strings NUL-terminated), and `slice`,
            // `slice_mut` and `string` reject NULL.
            unsafe {
                guard::<M>(c, $fmi, |$inst| {
                    let $vrs = slice(vr, nvr, $fmi, "valueReferences")?;
                    let $vals = $slice(values, n_values, $fmi, "values")?;
                    $body
                })
            }
        }
    };
}

accessor!(
    /// `fmi3GetFloat64`.
    get_float64, "fmi3GetFloat64", *mut fmi3Float64, slice_mut, |inst, vrs, out| inst.get_float64(vrs, out)
);
accessor!(
    /// `fmi3SetFloat64`.
    set_float64, "fmi3SetFloat64", *const fmi3Float64, slice, |inst, vrs, vals| inst.set_float64(vrs, vals)
);
accessor!(
    /// `fmi3GetInt32`.
    get_int32, "fmi3GetInt32", *mut fmi3Int32, slice_mut, |inst, vrs, out| {
        let elements = inst.elements3("fmi3GetInt32", "Int32", vrs, out.len(), false)?;
        inst.get_integer(&elements, out)
    }
);
accessor!(
    /// `fmi3SetInt32`.
    set_int32, "fmi3SetInt32", *const fmi3Int32, slice, |inst, vrs, vals| {
        let elements = inst.elements3("fmi3SetInt32", "Int32", vrs, vals.len(), true)?;
        inst.set_integer(&elements, vals)
    }
);
accessor!(
    /// `fmi3GetBoolean`.
    get_boolean, "fmi3GetBoolean", *mut fmi3Boolean, slice_mut, |inst, vrs, out| {
        let elements = inst.elements3("fmi3GetBoolean", "Boolean", vrs, out.len(), false)?;
        let mut tmp = vec![false; elements.len()];
        let s = inst.get_boolean(&elements, &mut tmp)?;
        for (o, b) in out.iter_mut().zip(tmp) {
            *o = if b { FMI3_TRUE } else { FMI3_FALSE };
        }
        Ok(s)
    }
);
accessor!(
    /// `fmi3SetBoolean`.
    set_boolean, "fmi3SetBoolean", *const fmi3Boolean, slice, |inst, vrs, vals| {
        let elements = inst.elements3("fmi3SetBoolean", "Boolean", vrs, vals.len(), true)?;
        let vals: Vec<bool> = vals.iter().map(|b| *b != 0).collect();
        inst.set_boolean(&elements, &vals)
    }
);
accessor!(
    /// `fmi3GetString`. The strings stay valid until the next call on this instance.
    get_string, "fmi3GetString", *mut fmi3String, slice_mut, |inst, vrs, out| {
        let elements = inst.elements3("fmi3GetString", "String", vrs, out.len(), false)?;
        let cstrings: Vec<CString> = inst
            .get_string(&elements)?
            .into_iter()
            .map(|s| CString::new(s.replace('\0', " ")).unwrap_or_default())
            .collect();
        inst.string_buffer = cstrings;
        for (o, s) in out.iter_mut().zip(&inst.string_buffer) {
            *o = s.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    }
);
accessor!(
    /// `fmi3SetString`.
    set_string, "fmi3SetString", *const fmi3String, slice, |inst, vrs, vals| {
        let elements = inst.elements3("fmi3SetString", "String", vrs, vals.len(), true)?;
        let vals = vals
            .iter()
            .map(|s| string(*s, "fmi3SetString", "values[i]").map(str::to_owned))
            .collect::<Result<Vec<_>, _>>()?;
        inst.set_string(&elements, &vals)
    }
);

/// A get or set of a type no variable has (`Float32`, the other integers, `Binary`,
/// `Clock`): `fmi3OK` for no value references; otherwise an error that names the first
/// one and its type. The value arguments are never touched.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn no_such_type<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    requested: &'static str,
    set: bool,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    let allowed = if set { mask::SET } else { mask::GET };
    // SAFETY: `guard` checks `c`; the importer promises `vr` holds `nvr` elements, and
    // `slice` rejects NULL.
    unsafe {
        guard::<M>(c, function, |inst| {
            let vrs = slice(vr, nvr, function, "valueReferences")?;
            inst.no_such_type(function, requested, allowed, vrs)
        })
    }
}

/// `fmi3DoStep`: never returns early, never asks for event handling or termination; the
/// last successful time is the FMU's time after the call.
///
/// # Safety
/// FMI pointer rules.
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t_s: f64,
    h_s: f64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut f64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    // SAFETY: `guard` checks `c`; every output pointer is checked for NULL before it is
    // written, and the importer promises it points to one value.
    unsafe {
        guard::<M>(c, F, |inst| {
            non_null(!event_handling_needed.is_null(), F, "eventHandlingNeeded")?;
            non_null(!terminate_simulation.is_null(), F, "terminateSimulation")?;
            non_null(!early_return.is_null(), F, "earlyReturn")?;
            non_null(!last_successful_time.is_null(), F, "lastSuccessfulTime")?;
            let result = inst.do_step(t_s, h_s);
            *event_handling_needed = FMI3_FALSE;
            *terminate_simulation = FMI3_FALSE;
            *early_return = FMI3_FALSE;
            *last_successful_time = inst.time_s();
            result
        })
    }
}

/// The FMU-state functions: FMI 2.0's, which take the caller's standard, with FMI 3.0's
/// pointer types and status.
macro_rules! state_fn {
    ($(#[$doc:meta])* $name:ident($($arg:ident: $ty:ty => $conv:expr),*)) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// FMI pointer rules.
        pub unsafe fn $name<M: Model>(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            // SAFETY: the shared function checks `c` and every pointer as FMI 2.0's does;
            // the pointer types differ only in name (`fmi3Byte` and `fmi2Byte` are bytes).
            fmi3Status::from(unsafe {
                crate::export::$name::<M>(c, Standard::Fmi3, $($conv),*)
            })
        }
    };
}

state_fn!(
    /// `fmi3GetFMUState`.
    get_fmu_state(state: *mut fmi3FMUState => state)
);
state_fn!(
    /// `fmi3SetFMUState`.
    set_fmu_state(state: fmi3FMUState => state)
);
state_fn!(
    /// `fmi3FreeFMUState`.
    free_fmu_state(state: *mut fmi3FMUState => state)
);
state_fn!(
    /// `fmi3SerializedFMUStateSize`.
    serialized_fmu_state_size(state: fmi3FMUState => state, size: *mut usize => size)
);
state_fn!(
    /// `fmi3SerializeFMUState`.
    serialize_fmu_state(state: fmi3FMUState => state, bytes: *mut fmi3Byte => bytes.cast(), size: usize => size)
);
state_fn!(
    /// `fmi3DeserializeFMUState`.
    deserialize_fmu_state(bytes: *const fmi3Byte => bytes.cast(), size: usize => size, state: *mut fmi3FMUState => state)
);
