//! [`export_fmi3!`](crate::export_fmi3): every function of `fmi3Functions.h` under its
//! `#[no_mangle]` name, dispatched by the instance's model tag.

/// Calls `fmi3::export::$f::<M>$args` for the model `M` whose FMI 3.0 instance `$c` is;
/// `fmi3Error` for a pointer that is no live FMI 3.0 instance of any of the models.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_dispatch {
    ($c:expr, $f:ident $args:tt, $($m:ty),+) => {{
        // SAFETY: the importer passes NULL or an instance this binary created, which
        // `is_instance_in` requires.
        $(if unsafe { $crate::export::is_instance_in::<$m>($c, $crate::Standard::Fmi3) } {
            // SAFETY: `c` is an FMI 3.0 instance of this model (checked just above); the
            // caller upholds the FMI pointer rules the callee requires.
            return unsafe { $crate::fmi3::export::$f::<$m> $args };
        })+
        $crate::fmi3::types::fmi3Status::fmi3Error
    }};
}

/// A function of an unsupported capability: logs `$why` and returns `fmi3Error`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no {
    (($($m:ty),+), $name:ident($($arg:ident: $ty:ty),*), $why:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::fmi3::types::fmi3Instance,
            $($arg: $ty),*
        ) -> $crate::fmi3::types::fmi3Status {
            $(let _ = $arg;)*
            $crate::__fmi3_dispatch!(c, unsupported(c, $why), $($m),+)
        }
    };
}

/// `fmi3Get<Type>` and `fmi3Set<Type>` of a type no variable of these FMUs has.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_none_of {
    (($($m:ty),+), $get:ident, $set:ident, $ty:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: $crate::fmi3::types::fmi3Instance,
            vr: *const $crate::fmi3::types::fmi3ValueReference,
            nvr: usize,
            _values: *mut $ty,
            _n_values: usize,
        ) -> $crate::fmi3::types::fmi3Status {
            $crate::__fmi3_dispatch!(c, no_such_type(c, stringify!($get), $name, false, vr, nvr), $($m),+)
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: $crate::fmi3::types::fmi3Instance,
            vr: *const $crate::fmi3::types::fmi3ValueReference,
            nvr: usize,
            _values: *const $ty,
            _n_values: usize,
        ) -> $crate::fmi3::types::fmi3Status {
            $crate::__fmi3_dispatch!(c, no_such_type(c, stringify!($set), $name, true, vr, nvr), $($m),+)
        }
    };
}

/// Emits every FMI 3.0 function, `#[no_mangle]`, for one or more [`Model`](crate::Model)
/// types: the common and Co-Simulation functions, and those of Model Exchange and
/// Scheduled Execution, which log why they are not supported and return `fmi3Error` (or
/// NULL). Invoke once, in the crate that builds the shared library, beside
/// [`export_fmi2!`](crate::export_fmi2): the symbol names do not overlap.
///
/// With several models, `fmi3InstantiateCoSimulation` picks the model whose instantiation
/// token the importer passes, and every other call dispatches on the instance's tag.
#[macro_export]
macro_rules! export_fmi3 {
    ($first:ty $(, $rest:ty)* $(,)?) => {
        const _: () = {
            use ::std::ffi::c_char;
            use $crate::fmi3::export as e;
            use $crate::fmi3::types::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char { e::version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(c: fmi3Instance, on: fmi3Boolean, n: usize, cats: *const fmi3String) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_debug_logging(c, on, n, cats), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String, token: fmi3String, res: fmi3String, visible: fmi3Boolean,
                logging: fmi3Boolean, event_mode: fmi3Boolean, early_return: fmi3Boolean,
                required: *const fmi3ValueReference, n_required: usize,
                env: fmi3InstanceEnvironment, log: Option<fmi3LogMessageCallback>,
                update: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer passes NULL or NUL-terminated strings, which
                // `token_matches` requires.
                $(if unsafe { e::token_matches::<$rest>(token, res) } {
                    // SAFETY: the token names this model; the importer upholds FMI 3.0's
                    // pointer rules, which `instantiate_co_simulation` requires.
                    return unsafe { e::instantiate_co_simulation::<$rest>(name, token, res, visible, logging, event_mode, early_return, required, n_required, env, log, update) };
                })*
                // The first model also reports a token that matches no model.
                // SAFETY: the importer upholds FMI 3.0's pointer rules.
                unsafe { e::instantiate_co_simulation::<$first>(name, token, res, visible, logging, event_mode, early_return, required, n_required, env, log, update) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: fmi3Boolean,
                _logging: fmi3Boolean, env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer passes NULL or a NUL-terminated name.
                unsafe { e::instantiate_other::<$first>("fmi3InstantiateModelExchange", "Model Exchange", name, env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: fmi3Boolean,
                _logging: fmi3Boolean, env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
                _clock_update: Option<fmi3ClockUpdateCallback>,
                _lock: Option<fmi3PreemptionCallback>, _unlock: Option<fmi3PreemptionCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer passes NULL or a NUL-terminated name.
                unsafe { e::instantiate_other::<$first>("fmi3InstantiateScheduledExecution", "Scheduled Execution", name, env, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: the importer passes NULL or an instance this binary created.
                if unsafe { $crate::export::is_instance_in::<$first>(c, $crate::Standard::Fmi3) } {
                    // SAFETY: an FMI 3.0 instance of this model (checked just above).
                    return unsafe { e::free_instance::<$first>(c) };
                }
                // SAFETY: as above.
                $(if unsafe { $crate::export::is_instance_in::<$rest>(c, $crate::Standard::Fmi3) } {
                    // SAFETY: an FMI 3.0 instance of this model (checked just above).
                    return unsafe { e::free_instance::<$rest>(c) };
                })*
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(c: fmi3Instance, tol_def: fmi3Boolean, tol: f64, start: f64, stop_def: fmi3Boolean, stop: f64) -> fmi3Status { $crate::__fmi3_dispatch!(c, enter_initialization_mode(c, tol_def, tol, start, stop_def, stop), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status { $crate::__fmi3_dispatch!(c, exit_initialization_mode(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status { $crate::__fmi3_dispatch!(c, terminate(c), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status { $crate::__fmi3_dispatch!(c, reset(c), $first $(, $rest)*) }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, get_float64(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_float64(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int32, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, get_int32(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int32, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_int32(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Boolean, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, get_boolean(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Boolean, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_boolean(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3String, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, get_string(c, vr, nvr, v, nv), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3String, nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_string(c, vr, nvr, v, nv), $first $(, $rest)*) }
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetFloat32, fmi3SetFloat32, f32, "Float32");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetInt8, fmi3SetInt8, i8, "Int8");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetInt16, fmi3SetInt16, i16, "Int16");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetInt64, fmi3SetInt64, i64, "Int64");
            $crate::__fmi3_none_of!(($first $(, $rest)*), fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64");
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *mut usize, _v: *mut fmi3Binary, _nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, no_such_type(c, "fmi3GetBinary", "Binary", false, vr, nvr), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *const usize, _v: *const fmi3Binary, _nv: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, no_such_type(c, "fmi3SetBinary", "Binary", true, vr, nvr), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Clock) -> fmi3Status { $crate::__fmi3_dispatch!(c, no_such_type(c, "fmi3GetClock", "Clock", false, vr, nvr), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3Clock) -> fmi3Status { $crate::__fmi3_dispatch!(c, no_such_type(c, "fmi3SetClock", "Clock", true, vr, nvr), $first $(, $rest)*) }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { $crate::__fmi3_dispatch!(c, get_fmu_state(c, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status { $crate::__fmi3_dispatch!(c, set_fmu_state(c, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { $crate::__fmi3_dispatch!(c, free_fmu_state(c, s), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, serialized_fmu_state_size(c, s, size), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, b: *mut fmi3Byte, size: usize) -> fmi3Status { $crate::__fmi3_dispatch!(c, serialize_fmu_state(c, s, b, size), $first $(, $rest)*) }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: fmi3Instance, b: *const fmi3Byte, size: usize, s: *mut fmi3FMUState) -> fmi3Status { $crate::__fmi3_dispatch!(c, deserialize_fmu_state(c, b, size, s), $first $(, $rest)*) }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(c: fmi3Instance, t: f64, h: f64, no_prior: fmi3Boolean, event: *mut fmi3Boolean, terminate: *mut fmi3Boolean, early: *mut fmi3Boolean, last: *mut f64) -> fmi3Status { $crate::__fmi3_dispatch!(c, do_step(c, t, h, no_prior, event, terminate, early, last), $first $(, $rest)*) }

            $crate::__fmi3_no!(($first $(, $rest)*), fmi3EnterEventMode(), "fmi3EnterEventMode (the FMU has no event mode: hasEventMode = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3EnterStepMode(), "fmi3EnterStepMode (the FMU has no event mode: hasEventMode = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3EnterConfigurationMode(), "fmi3EnterConfigurationMode (the FMU has no structural parameters)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3ExitConfigurationMode(), "fmi3ExitConfigurationMode (the FMU has no structural parameters)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3EvaluateDiscreteStates(), "fmi3EvaluateDiscreteStates (providesEvaluateDiscreteStates = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3UpdateDiscreteStates(a: *mut fmi3Boolean, b: *mut fmi3Boolean, d: *mut fmi3Boolean, e: *mut fmi3Boolean, f: *mut fmi3Boolean, g: *mut f64), "fmi3UpdateDiscreteStates (the FMU has no event mode: hasEventMode = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetNumberOfVariableDependencies(vr: fmi3ValueReference, n: *mut usize), "fmi3GetNumberOfVariableDependencies (providesPerElementDependencies = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetVariableDependencies(vr: fmi3ValueReference, a: *mut usize, b: *mut fmi3ValueReference, d: *mut usize, k: *mut ::std::ffi::c_int, n: usize), "fmi3GetVariableDependencies (providesPerElementDependencies = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetDirectionalDerivative(u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize), "fmi3GetDirectionalDerivative (providesDirectionalDerivatives = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetAdjointDerivative(u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize), "fmi3GetAdjointDerivative (providesAdjointDerivatives = false)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetOutputDerivatives(vr: *const fmi3ValueReference, nvr: usize, o: *const fmi3Int32, v: *mut f64, nv: usize), "fmi3GetOutputDerivatives (maxOutputDerivativeOrder = 0)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetIntervalDecimal(vr: *const fmi3ValueReference, n: usize, i: *mut f64, q: *mut ::std::ffi::c_int), "fmi3GetIntervalDecimal (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetIntervalFraction(vr: *const fmi3ValueReference, n: usize, i: *mut u64, r: *mut u64, q: *mut ::std::ffi::c_int), "fmi3GetIntervalFraction (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetShiftDecimal(vr: *const fmi3ValueReference, n: usize, s: *mut f64), "fmi3GetShiftDecimal (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetShiftFraction(vr: *const fmi3ValueReference, n: usize, s: *mut u64, r: *mut u64), "fmi3GetShiftFraction (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetIntervalDecimal(vr: *const fmi3ValueReference, n: usize, i: *const f64), "fmi3SetIntervalDecimal (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetIntervalFraction(vr: *const fmi3ValueReference, n: usize, i: *const u64, r: *const u64), "fmi3SetIntervalFraction (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetShiftDecimal(vr: *const fmi3ValueReference, n: usize, s: *const f64), "fmi3SetShiftDecimal (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetShiftFraction(vr: *const fmi3ValueReference, n: usize, s: *const u64, r: *const u64), "fmi3SetShiftFraction (the FMU has no clocks)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3EnterContinuousTimeMode(), "fmi3EnterContinuousTimeMode (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3CompletedIntegratorStep(n: fmi3Boolean, e: *mut fmi3Boolean, t: *mut fmi3Boolean), "fmi3CompletedIntegratorStep (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetTime(t: f64), "fmi3SetTime (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3SetContinuousStates(x: *const f64, n: usize), "fmi3SetContinuousStates (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetContinuousStateDerivatives(x: *mut f64, n: usize), "fmi3GetContinuousStateDerivatives (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetEventIndicators(x: *mut f64, n: usize), "fmi3GetEventIndicators (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetContinuousStates(x: *mut f64, n: usize), "fmi3GetContinuousStates (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize), "fmi3GetNominalsOfContinuousStates (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetNumberOfEventIndicators(n: *mut usize), "fmi3GetNumberOfEventIndicators (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3GetNumberOfContinuousStates(n: *mut usize), "fmi3GetNumberOfContinuousStates (Model Exchange)");
            $crate::__fmi3_no!(($first $(, $rest)*), fmi3ActivateModelPartition(vr: fmi3ValueReference, t: f64), "fmi3ActivateModelPartition (Scheduled Execution)");
        };
    };
}
