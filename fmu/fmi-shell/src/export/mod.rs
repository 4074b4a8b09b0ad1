//! The `extern "C"` layer, generic over the model. [`export_fmi2!`](crate::export_fmi2)
//! instantiates it with `#[no_mangle]` symbols for one model type.
//!
//! Every function here
//! 1. checks its pointers for NULL,
//! 2. builds slices with checked lengths,
//! 3. calls a safe [`Instance`] method that returns `Result`,
//! 4. maps the result to an `fmi2Status`, logging the error's message.
//!
//! A panic anywhere below is caught: the instance becomes Fatal, the panic message is
//! logged, and the function returns `fmi2Fatal`. Nothing unwinds into the importer.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

use crate::instance::{Instance, Logger, Phase};
use crate::types::*;
use crate::{Error, Model, Standard};

/// The largest number of values accepted in one get/set call. A larger count cannot come
/// from a real variable table and is taken for a corrupted length.
pub const MAX_VALUES_PER_CALL: usize = 1 << 24;

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".into()
    }
}

/// Runs `f` on the FMI 2.0 instance behind `c`, with the four steps of the module docs.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] and not yet freed.
pub unsafe fn guard<M: Model>(
    c: fmi2Component,
    function: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Error>,
) -> fmi2Status {
    // SAFETY: the caller's promise.
    unsafe { guard_in(c, Standard::Fmi2, function, f) }
}

/// Runs `f` on the instance behind `c`, created through `standard`'s functions, with the
/// four steps of the module docs; `fmi2Error` when `c` is no live instance of that kind.
/// The status is FMI 2.0's; FMI 3.0's has the same values.
///
/// # Safety
/// `c` must be NULL or a pointer returned by an instantiate function of this shell and not
/// yet freed.
pub unsafe fn guard_in<M: Model>(
    c: *mut c_void,
    standard: Standard,
    function: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Error>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    let inst = c.cast::<Instance<M>>();
    // SAFETY: the caller promises `c` came from an instantiate function.
    if !unsafe { &*inst }.is_valid(standard) {
        return fmi2Status::fmi2Error;
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as above; the borrow ends before the panic handler below re-borrows.
        let inst = unsafe { &mut *inst };
        if inst.phase() == Phase::Fatal {
            return Err(Error::IllegalCall {
                function,
                state: "Fatal",
            });
        }
        f(inst)
    }));
    // SAFETY: the closure's borrow has ended.
    let inst = unsafe { &mut *inst };
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(e)) => {
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.log(fmi2Status::fmi2Error, &e.to_string())
            }));
            fmi2Status::fmi2Error
        }
        Err(payload) => {
            inst.phase = Phase::Fatal;
            let msg = format!(
                "{function}: internal error (panic): {}",
                panic_message(&*payload)
            );
            let _ = catch_unwind(AssertUnwindSafe(|| inst.log(fmi2Status::fmi2Fatal, &msg)));
            fmi2Status::fmi2Fatal
        }
    }
}

/// A slice from a C pointer and length; NULL is allowed only for length 0.
///
/// # Safety
/// When non-NULL, `ptr` must point to `n` valid values.
pub unsafe fn slice<'a, T>(
    ptr: *const T,
    n: usize,
    function: &'static str,
    argument: &'static str,
) -> Result<&'a [T], Error> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(!ptr.is_null(), n, function, argument)?;
    // SAFETY: non-NULL, and the caller promises `n` values.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// A mutable slice from a C pointer and length; NULL is allowed only for length 0.
///
/// # Safety
/// When non-NULL, `ptr` must point to `n` writable values.
pub unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    function: &'static str,
    argument: &'static str,
) -> Result<&'a mut [T], Error> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(!ptr.is_null(), n, function, argument)?;
    // SAFETY: non-NULL, and the caller promises `n` writable values.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A C string argument, or an error naming it.
///
/// # Safety
/// When non-NULL, `s` must be a NUL-terminated string.
pub unsafe fn string<'a>(
    s: fmi2String,
    function: &'static str,
    argument: &'static str,
) -> Result<&'a str, Error> {
    non_null(!s.is_null(), function, argument)?;
    // SAFETY: non-NULL and NUL-terminated by the caller's promise.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| Error::Argument {
            function,
            message: format!("`{argument}` is not UTF-8"),
        })
}

/// `Err(Error::Null)` for `argument` of `function` unless `present`.
pub(crate) fn non_null(
    present: bool,
    function: &'static str,
    argument: &'static str,
) -> Result<(), Error> {
    if present {
        Ok(())
    } else {
        Err(Error::Null { function, argument })
    }
}

/// The checks of a non-empty array argument: present, and at most
/// `MAX_VALUES_PER_CALL` long.
fn check_array(
    present: bool,
    n: usize,
    function: &'static str,
    argument: &'static str,
) -> Result<(), Error> {
    non_null(present, function, argument)?;
    if n > MAX_VALUES_PER_CALL {
        return Err(Error::Argument {
            function,
            message: format!(
                "`{argument}` length {n} is invalid: valid range is [0, {MAX_VALUES_PER_CALL}]"
            ),
        });
    }
    Ok(())
}

/// `fmi2GetTypesPlatform`.
pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`. Checks the GUID and the interface type, parses the resource
/// location; returns NULL, after logging why when a logger was given, on failure.
///
/// # Safety
/// Pointer arguments must be NULL or valid per the FMI standard.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the caller's promise.
        let callbacks = unsafe { functions.as_ref() }.copied();
        // SAFETY: the importer passes NULL or a NUL-terminated string; `string` rejects
        // NULL.
        let name = unsafe { string(instance_name, "fmi2Instantiate", "instanceName") }
            .map(str::to_owned)
            .unwrap_or_else(|_| "unnamed".into());
        let logger = Logger::Fmi2(callbacks);
        let fail = |message: String| {
            let n = std::ffi::CString::new(name.replace('\0', " ")).unwrap_or_default();
            logger.send(&n, fmi2Status::fmi2Error, &message);
            std::ptr::null_mut()
        };
        if callbacks.is_none() {
            return std::ptr::null_mut();
        }
        if fmu_type != fmi2Type::fmi2CoSimulation as c_int {
            return fail(format!(
                "fmi2Instantiate: fmuType = {fmu_type} is not supported: {} is a Co-Simulation FMU only (fmuType 1)",
                M::MODEL_IDENTIFIER
            ));
        }
        // SAFETY: the importer passes NULL or a NUL-terminated string, as FMI 2.0 requires
        // of it; `string` rejects NULL.
        let guid = match unsafe { string(guid, "fmi2Instantiate", "fmuGUID") } {
            Ok(g) => g,
            Err(e) => return fail(e.to_string()),
        };
        let resources = if resource_location.is_null() {
            None
        } else {
            // SAFETY: the importer passes NULL or a NUL-terminated string, as FMI 2.0
            // requires of it; `string` rejects NULL.
            match unsafe { string(resource_location, "fmi2Instantiate", "fmuResourceLocation") } {
                Ok("") => None,
                Ok(loc) => match crate::resource_path(loc) {
                    Some(p) => Some(p),
                    None => {
                        return fail(format!(
                            "fmi2Instantiate: fmuResourceLocation `{loc}` is not a file URI"
                        ));
                    }
                },
                Err(e) => return fail(e.to_string()),
            }
        };
        match create::<M>(
            "fmi2Instantiate",
            "fmuGUID",
            &name,
            guid,
            resources,
            logger,
            logging_on != 0,
        ) {
            Ok(c) => c,
            Err(message) => fail(message),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// Builds an instance of `M` for the importer's GUID (`argument` of `function`) and
/// resource folder, and hands it out as a pointer; the error says why not.
pub(crate) fn create<M: Model>(
    function: &'static str,
    argument: &'static str,
    name: &str,
    guid: &str,
    resources: Option<std::path::PathBuf>,
    logger: Logger,
    logging_on: bool,
) -> Result<*mut c_void, String> {
    let (model, desc) =
        M::instantiate(resources.as_deref()).map_err(|e| format!("{function}: {e}"))?;
    if guid != desc.guid {
        let noun = match function.starts_with("fmi2") {
            true => "GUID",
            false => "instantiation token",
        };
        return Err(format!(
            "{function}: {argument} {guid} does not match this binary's {noun} {} (modelDescription.xml and binary come from different builds)",
            desc.guid
        ));
    }
    let inst = Box::new(Instance::with_logger(
        name,
        logger,
        logging_on,
        model,
        Arc::new(desc),
    ));
    inst.log(
        fmi2Status::fmi2OK,
        &format!("instantiated {}", M::MODEL_IDENTIFIER),
    );
    Ok(Box::into_raw(inst).cast::<c_void>())
}

/// True when `c` is a live FMI 2.0 instance of model `M` (its tag at offset 0 matches).
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] of any model of this binary.
pub unsafe fn is_instance_of<M: Model>(c: fmi2Component) -> bool {
    // SAFETY: the caller's promise.
    unsafe { is_instance_in::<M>(c, Standard::Fmi2) }
}

/// True when `c` is a live instance of model `M` created through `standard`'s functions.
///
/// # Safety
/// `c` must be NULL or a pointer returned by an instantiate function of this binary.
pub unsafe fn is_instance_in<M: Model>(c: *mut c_void, standard: Standard) -> bool {
    // SAFETY: instances are `#[repr(C)]` with the u64 tag first.
    !c.is_null() && unsafe { *c.cast::<u64>() } == crate::instance::instance_magic::<M>(standard)
}

/// True when `guid` is the GUID of model `M` for this resource location.
///
/// # Safety
/// Pointer arguments must be NULL or NUL-terminated strings.
pub unsafe fn guid_matches<M: Model>(guid: fmi2String, resource_location: fmi2String) -> bool {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer passes NULL or a NUL-terminated string, as FMI 2.0 requires
        // of it; `string` rejects NULL.
        let Ok(g) = (unsafe { string(guid, "fmi2Instantiate", "fmuGUID") }) else {
            return false;
        };
        let res = if resource_location.is_null() {
            None
        } else {
            // SAFETY: the importer passes NULL or a NUL-terminated string, as FMI 2.0
            // requires of it; `string` rejects NULL.
            match unsafe { string(resource_location, "fmi2Instantiate", "fmuResourceLocation") } {
                Ok(loc) => crate::resource_path(loc),
                Err(_) => None,
            }
        };
        M::guid(res.as_deref()).is_ok_and(|expected| expected == g)
    }))
    .unwrap_or(false)
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` must be NULL or a live instance; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: the caller's promise.
    unsafe { free_instance_in::<M>(c, Standard::Fmi2) }
}

/// Frees an instance created through `standard`'s functions (`fmi2FreeInstance`,
/// `fmi3FreeInstance`).
///
/// # Safety
/// `c` must be NULL or a live instance; it is invalid afterwards.
pub unsafe fn free_instance_in<M: Model>(c: *mut c_void, standard: Standard) {
    if c.is_null() {
        return;
    }
    let inst = c.cast::<Instance<M>>();
    // SAFETY: caller's promise.
    if !unsafe { &*inst }.is_valid(standard) {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: caller's promise; mark first so a double free is caught.
        unsafe { (*inst).invalidate() };
        // SAFETY: `inst` came from `Box::into_raw` in an instantiate function, and the
        // standard lets the importer free it once; it was invalidated just above, so that a stale pointer
        // fails `is_valid` in every other function instead of being used.
        drop(unsafe { Box::from_raw(inst) });
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; the importer promises `categories` holds `n`
    // NUL-terminated strings, and `slice`/`string` reject NULL.
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", |inst| {
            let cats = slice(categories, n, "fmi2SetDebugLogging", "categories")?;
            let cats = cats
                .iter()
                .map(|s| string(*s, "fmi2SetDebugLogging", "categories[i]").map(str::to_owned))
                .collect::<Result<Vec<_>, _>>()?;
            inst.set_debug_logging(on != 0, &cats)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    // SAFETY: the importer passes a component from fmi2Instantiate, as `guard` requires;
    // `guard` checks its tag before use.
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(start, (stop_defined != 0).then_some(stop))
        })
    }
}

macro_rules! simple {
    ($(#[$doc:meta])* $fn_name:ident, $fmi:literal, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// FMI pointer rules.
        pub unsafe fn $fn_name<M: Model>(c: fmi2Component) -> fmi2Status {
            // SAFETY: the importer passes a component from fmi2Instantiate, as `guard`
            // requires; `guard` checks its tag before use.
            unsafe { guard::<M>(c, $fmi, |inst| inst.$method()) }
        }
    };
}

simple!(
    /// `fmi2EnterInitializationMode`.
    enter_initialization_mode, "fmi2EnterInitializationMode", enter_initialization_mode
);
simple!(
    /// `fmi2ExitInitializationMode`.
    exit_initialization_mode, "fmi2ExitInitializationMode", exit_initialization_mode
);
simple!(
    /// `fmi2Terminate`.
    terminate, "fmi2Terminate", terminate
);
simple!(
    /// `fmi2Reset`.
    reset, "fmi2Reset", reset
);

/// `fmi2Get<Type>` and `fmi2Set<Type>`, one pair per type: the arguments checked, then the
/// body on the instance with the value references and values as slices.
macro_rules! accessor {
    ($(#[$doc:meta])* $name:ident, $fmi:literal, $value:ty, $slice:ident,
     |$inst:ident, $vrs:ident, $vals:ident| $body:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// FMI pointer rules.
        pub unsafe fn $name<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: $value,
        ) -> fmi2Status {
            // SAFETY: `guard` checks `c`; the importer promises `vr` and `value` hold `nvr`
            // elements (strings NUL-terminated), and `slice`, `slice_mut` and `string`
            // reject NULL.
            unsafe {
                guard::<M>(c, $fmi, |$inst| {
                    let $vrs = slice(vr, nvr, $fmi, "vr")?;
                    let $vals = $slice(value, nvr, $fmi, "value")?;
                    $body
                })
            }
        }
    };
}

accessor!(
    /// `fmi2GetReal`.
    get_real, "fmi2GetReal", *mut fmi2Real, slice_mut, |inst, vrs, out| inst.get_real(vrs, out)
);
accessor!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", *mut fmi2Integer, slice_mut, |inst, vrs, out| inst.get_integer(vrs, out)
);
accessor!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", *mut fmi2Boolean, slice_mut, |inst, vrs, out| {
        let mut tmp = vec![false; vrs.len()];
        let s = inst.get_boolean(vrs, &mut tmp)?;
        for (o, b) in out.iter_mut().zip(tmp) {
            *o = if b { FMI2_TRUE } else { FMI2_FALSE };
        }
        Ok(s)
    }
);
accessor!(
    /// `fmi2GetString`. The strings stay valid until the next call on this instance.
    get_string, "fmi2GetString", *mut fmi2String, slice_mut, |inst, vrs, out| {
        let cstrings: Vec<std::ffi::CString> = inst
            .get_string(vrs)?
            .into_iter()
            .map(|s| std::ffi::CString::new(s.replace('\0', " ")).unwrap_or_default())
            .collect();
        inst.string_buffer = cstrings;
        for (o, s) in out.iter_mut().zip(&inst.string_buffer) {
            *o = s.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    }
);
accessor!(
    /// `fmi2SetReal`.
    set_real, "fmi2SetReal", *const fmi2Real, slice, |inst, vrs, vals| inst.set_real(vrs, vals)
);
accessor!(
    /// `fmi2SetInteger`.
    set_integer, "fmi2SetInteger", *const fmi2Integer, slice, |inst, vrs, vals| inst.set_integer(vrs, vals)
);
accessor!(
    /// `fmi2SetBoolean`.
    set_boolean, "fmi2SetBoolean", *const fmi2Boolean, slice, |inst, vrs, vals| {
        let vals: Vec<bool> = vals.iter().map(|b| *b != 0).collect();
        inst.set_boolean(vrs, &vals)
    }
);
accessor!(
    /// `fmi2SetString`.
    set_string, "fmi2SetString", *const fmi2String, slice, |inst, vrs, vals| {
        let vals = vals
            .iter()
            .map(|s| string(*s, "fmi2SetString", "value[i]").map(str::to_owned))
            .collect::<Result<Vec<_>, _>>()?;
        inst.set_string(vrs, &vals)
    }
);

/// `fmi2DoStep`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the importer passes a component from fmi2Instantiate, as `guard` requires;
    // `guard` checks its tag before use.
    unsafe { guard::<M>(c, "fmi2DoStep", |inst| inst.do_step(t, h)) }
}

/// Functions this FMU declares it does not provide: they log and return `fmi2Error`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn unsupported<M: Model>(c: fmi2Component, function: &'static str) -> fmi2Status {
    // SAFETY: the importer passes a component from fmi2Instantiate, as `guard` requires;
    // `guard` checks its tag before use.
    unsafe { guard::<M>(c, function, |_| Err(Error::Unsupported(function))) }
}

/// `fmi2GetStatus` and `fmi2GetStringStatus`: there is no asynchronous step, so no status
/// of that kind exists; returns `fmi2Discard`.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn no_async_status<M: Model>(
    c: fmi2Component,
    function: &'static str,
    kind: c_int,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; an output pointer is checked for NULL before it is
    // written.
    unsafe {
        guard::<M>(c, function, |inst| {
            inst.check(function, crate::instance::mask::STATUS)?;
            inst.log(
                fmi2Status::fmi2Warning,
                &format!("{function}: status kind {kind} is not available (steps are synchronous)"),
            );
            Ok(fmi2Status::fmi2Discard)
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is supported.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; an output pointer is checked for NULL before it is
    // written.
    unsafe {
        guard::<M>(c, "fmi2GetRealStatus", |inst| {
            non_null(!value.is_null(), "fmi2GetRealStatus", "value")?;
            if kind != fmi2StatusKind::fmi2LastSuccessfulTime as c_int {
                return Err(Error::Argument {
                    function: "fmi2GetRealStatus",
                    message: format!(
                        "status kind {kind} is invalid: only fmi2LastSuccessfulTime (2) is a Real status"
                    ),
                });
            }
            *value = inst.last_successful_time()?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status exists.
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> fmi2Status {
    // SAFETY: `guard` (inside) checks `c`; `value` is never written: there is no Integer
    // status.
    unsafe { no_async_status::<M>(c, "fmi2GetIntegerStatus", kind) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is supported (always false).
///
/// # Safety
/// FMI pointer rules.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `guard` checks `c`; an output pointer is checked for NULL before it is
    // written.
    unsafe {
        guard::<M>(c, "fmi2GetBooleanStatus", |inst| {
            non_null(!value.is_null(), "fmi2GetBooleanStatus", "value")?;
            if kind != fmi2StatusKind::fmi2Terminated as c_int {
                return Err(Error::Argument {
                    function: "fmi2GetBooleanStatus",
                    message: format!(
                        "status kind {kind} is invalid: only fmi2Terminated (3) is a Boolean status"
                    ),
                });
            }
            *value = if inst.terminated_status()? {
                FMI2_TRUE
            } else {
                FMI2_FALSE
            };
            Ok(fmi2Status::fmi2OK)
        })
    }
}

mod fmu_state;
mod symbols;

pub use fmu_state::*;
