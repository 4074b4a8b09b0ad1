//! The macros that put the generic layer under the `#[no_mangle]` names an importer looks
//! up: [`export_fmi2!`](crate::export_fmi2) for a binary's models, and the dispatch by an
//! instance's model tag.

/// Calls `export::$f::<M>$args` for the model `M` whose instance `$c` is; `fmi2Error` for a
/// pointer that is no live instance of any of the models.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_dispatch {
    ($c:expr, $f:ident $args:tt, $($m:ty),+) => {{
        // SAFETY: the importer passes NULL or a component this binary instantiated, which
        // `is_instance_of` requires.
        $(if unsafe { $crate::export::is_instance_of::<$m>($c) } {
            // SAFETY: `c` is an instance of this model (checked just above); the caller
            // upholds the FMI pointer rules the callee requires.
            return unsafe { $crate::export::$f::<$m> $args };
        })+
        $crate::types::fmi2Status::fmi2Error
    }};
}

/// Emits every FMI 2.0 common and Co-Simulation function, `#[no_mangle]`, for one or more
/// [`Model`](crate::Model) types. Invoke once, in the crate that builds the shared library.
///
/// With several models, one binary serves several FMUs (each `.fmu` carries a copy named
/// after its `modelIdentifier`): `fmi2Instantiate` picks the model whose GUID the importer
/// passes, and every other call dispatches on the instance's tag.
#[macro_export]
macro_rules! export_fmi2 {
    ($first:ty $(, $rest:ty)* $(,)?) => {
        const _: () = {
            use ::std::ffi::{c_char, c_int};
            use $crate::export as e;
            use $crate::types::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char { e::types_platform() }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char { e::version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_debug_logging(c, on, n, cats), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(name: fmi2String, ty: c_int, guid: fmi2String, res: fmi2String, f: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component {
                // SAFETY: the importer passes NULL or NUL-terminated strings, which
                // `guid_matches` requires.
                $(if unsafe { e::guid_matches::<$rest>(guid, res) } {
                    // SAFETY: the GUID names this model; the importer upholds FMI 2.0's
                    // pointer rules for fmi2Instantiate, which `instantiate` requires.
                    return unsafe { e::instantiate::<$rest>(name, ty, guid, res, f, visible, logging) };
                })*
                // The first model also reports a GUID that matches no model.
                // SAFETY: the importer upholds FMI 2.0's pointer rules for fmi2Instantiate,
                // which `instantiate` requires.
                unsafe { e::instantiate::<$first>(name, ty, guid, res, f, visible, logging) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: the importer passes NULL or a component this binary instantiated,
                // which `is_instance_of` requires.
                if unsafe { e::is_instance_of::<$first>(c) } {
                    // SAFETY: `c` is an instance of this model (checked just above), as
                    // `free_instance` requires.
                    return unsafe { e::free_instance::<$first>(c) };
                }
                // SAFETY: the importer passes NULL or a component this binary instantiated,
                // which `is_instance_of` requires.
                $(if unsafe { e::is_instance_of::<$rest>(c) } {
                    // SAFETY: `c` is an instance of this model (checked just above), as
                    // `free_instance` requires.
                    return unsafe { e::free_instance::<$rest>(c) };
                })*
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: fmi2Component, tol_def: fmi2Boolean, tol: f64, start: f64, stop_def: fmi2Boolean, stop: f64) -> fmi2Status { $crate::__fmi2_dispatch!(c, setup_experiment(c, tol_def, tol, start, stop_def, stop), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status { $crate::__fmi2_dispatch!(c, enter_initialization_mode(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status { $crate::__fmi2_dispatch!(c, exit_initialization_mode(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status { $crate::__fmi2_dispatch!(c, terminate(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status { $crate::__fmi2_dispatch!(c, reset(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_real(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_integer(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_boolean(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_string(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_real(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_integer(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_boolean(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_string(c, vr, n, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_fmu_state(c, $crate::Standard::Fmi2, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status { $crate::__fmi2_dispatch!(c, set_fmu_state(c, $crate::Standard::Fmi2, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { $crate::__fmi2_dispatch!(c, free_fmu_state(c, $crate::Standard::Fmi2, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status { $crate::__fmi2_dispatch!(c, serialized_fmu_state_size(c, $crate::Standard::Fmi2, s, size), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, size: usize) -> fmi2Status { $crate::__fmi2_dispatch!(c, serialize_fmu_state(c, $crate::Standard::Fmi2, s, b, size), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, b: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status { $crate::__fmi2_dispatch!(c, deserialize_fmu_state(c, $crate::Standard::Fmi2, b, size, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: fmi2Component, _u: *const fmi2ValueReference, _nu: usize, _z: *const fmi2ValueReference, _nz: usize, _dv: *const fmi2Real, _dz: *mut fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, unsupported(c, "fmi2GetDirectionalDerivative"), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, unsupported(c, "fmi2SetRealInputDerivatives"), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, unsupported(c, "fmi2GetRealOutputDerivatives"), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, t: f64, h: f64, no_prior: fmi2Boolean) -> fmi2Status { $crate::__fmi2_dispatch!(c, do_step(c, t, h, no_prior), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status { $crate::__fmi2_dispatch!(c, unsupported(c, "fmi2CancelStep (steps are synchronous)"), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, k: c_int, _v: *mut fmi2Status) -> fmi2Status { $crate::__fmi2_dispatch!(c, no_async_status(c, "fmi2GetStatus", k), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, k: c_int, v: *mut fmi2Real) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_real_status(c, k, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, k: c_int, v: *mut fmi2Integer) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_integer_status(c, k, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, k: c_int, v: *mut fmi2Boolean) -> fmi2Status { $crate::__fmi2_dispatch!(c, get_boolean_status(c, k, v), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, k: c_int, _v: *mut fmi2String) -> fmi2Status { $crate::__fmi2_dispatch!(c, no_async_status(c, "fmi2GetStringStatus", k), $first $(, $rest)*) }
        };
    };
}
