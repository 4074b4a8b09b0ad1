//! One FMU instance: the call-order state machine, value access through the variable
//! table, time bookkeeping, logging, and FMU states.

use std::ffi::CString;
use std::sync::Arc;

use crate::fmi3::types::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
use crate::serial::{self, Reader, Writer};
use crate::types::*;
use crate::variables::{self, Causality, Kind, Store, Variability};
use crate::{Description, Error, LOG_CATEGORIES, Model, Report, Standard};

/// The states of Co-Simulation, FMI 2.0 and FMI 3.0 alike (the shell steps synchronously
/// and has no event mode, so no "step in progress", "canceled", event or configuration
/// state is ever entered).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready for `fmi2DoStep` (FMI 3.0: Step Mode).
    StepComplete,
    /// The last step failed; outputs may be inspected.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an internal failure that left the instance inconsistent.
    Error,
    /// After a panic: only `fmi2FreeInstance` is allowed.
    Fatal,
}

impl Phase {
    /// The state's bit in a [`mask`].
    pub const fn bit(self) -> u32 {
        1 << self as u32
    }

    /// The state's name in `standard`, for messages.
    pub fn name(self, standard: Standard) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::InitializationMode => "InitializationMode",
            Phase::StepComplete => standard.pick("StepComplete", "StepMode"),
            Phase::StepFailed => "StepFailed",
            Phase::Terminated => "Terminated",
            Phase::Error => "Error",
            Phase::Fatal => "Fatal",
        }
    }

    fn from_u8(v: u8) -> Option<Phase> {
        Some(match v {
            0 => Phase::Instantiated,
            1 => Phase::InitializationMode,
            2 => Phase::StepComplete,
            3 => Phase::StepFailed,
            4 => Phase::Terminated,
            5 => Phase::Error,
            6 => Phase::Fatal,
            _ => return None,
        })
    }
}

/// The states in which each function may be called.
pub mod mask {
    use super::Phase::*;

    const fn m(states: &[super::Phase]) -> u32 {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        bits
    }

    /// Every state but Fatal.
    pub const ALIVE: u32 = m(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    /// `fmi2SetupExperiment`, `fmi2EnterInitializationMode`.
    pub const SETUP: u32 = m(&[Instantiated]);
    /// `fmi2ExitInitializationMode`.
    pub const EXIT_INIT: u32 = m(&[InitializationMode]);
    /// `fmi2Terminate`.
    pub const TERMINATE: u32 = m(&[StepComplete, StepFailed]);
    /// `fmi2GetReal` and friends.
    pub const GET: u32 = m(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
    /// `fmi2SetReal` and friends (which variables depends on the state too).
    pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete]);
    /// `fmi2DoStep`.
    pub const DO_STEP: u32 = m(&[StepComplete]);
    /// `fmi2Get*Status`.
    pub const STATUS: u32 = m(&[StepComplete, StepFailed, Terminated]);
    /// `fmi2GetFMUstate`, `fmi2SetFMUstate`, serialisation.
    pub const FMU_STATE: u32 = m(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
    ]);
}

/// A saved FMU state (`fmi2FMUstate` points to one of these).
#[derive(Clone, Debug)]
pub struct Snapshot<M> {
    magic: u64,
    phase: Phase,
    time_s: f64,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    store: Store,
    model: M,
}

const INSTANCE_MAGIC: [u64; 2] = [
    0x464d_4932_494e_5354, // "FMI2INST"
    0x464d_4933_494e_5354, // "FMI3INST"
];
const SNAPSHOT_MAGIC: u64 = 0x464d_4932_534e_4150; // "FMI2SNAP"

/// The tag at the start of every live instance of model `M` created through `standard`'s
/// functions; it differs between models and between standards, so that one binary
/// exporting several models through both standards can tell their instances apart.
pub fn instance_magic<M: Model>(standard: Standard) -> u64 {
    INSTANCE_MAGIC[standard as usize]
        ^ serial::fnv1a64(M::MODEL_IDENTIFIER.as_bytes(), 0xcbf2_9ce4_8422_2325)
}

/// Where an instance sends its messages: the importer's callback of the standard it was
/// instantiated through.
#[derive(Clone, Copy, Debug)]
pub enum Logger {
    /// FMI 2.0: `fmi2CallbackFunctions` (its logger may be NULL).
    Fmi2(Option<fmi2CallbackFunctions>),
    /// FMI 3.0: `fmi3LogMessageCallback` (may be NULL) and the instance environment.
    Fmi3 {
        /// Passed back to the callback.
        environment: fmi3InstanceEnvironment,
        /// The callback.
        log_message: Option<fmi3LogMessageCallback>,
    },
}

impl Logger {
    /// The standard whose functions created the instance.
    pub fn standard(&self) -> Standard {
        match self {
            Logger::Fmi2(_) => Standard::Fmi2,
            Logger::Fmi3 { .. } => Standard::Fmi3,
        }
    }

    /// Sends one message, with its category, to the importer.
    pub fn send(&self, instance_name: &std::ffi::CStr, status: fmi2Status, message: &str) {
        let category: &std::ffi::CStr = match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Pending => c"logAll",
            fmi2Status::fmi2Warning | fmi2Status::fmi2Discard => c"logStatusWarning",
            fmi2Status::fmi2Error => c"logStatusError",
            fmi2Status::fmi2Fatal => c"logStatusFatal",
        };
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        match *self {
            Logger::Fmi2(callbacks) => {
                let Some(cb) = callbacks else { return };
                let Some(logger) = cb.logger else { return };
                // SAFETY: the logger is the importer's; "%s" makes a '%' in the message
                // harmless.
                unsafe {
                    logger(
                        cb.componentEnvironment,
                        instance_name.as_ptr(),
                        status,
                        category.as_ptr(),
                        c"%s".as_ptr(),
                        msg.as_ptr(),
                    )
                };
            }
            Logger::Fmi3 {
                environment,
                log_message,
            } => {
                let Some(log) = log_message else { return };
                // SAFETY: the callback is the importer's, called with its own environment
                // and NUL-terminated strings that outlive the call.
                unsafe {
                    log(
                        environment,
                        fmi3Status::from(status),
                        category.as_ptr(),
                        msg.as_ptr(),
                    )
                };
            }
        }
    }
}

/// One instance of a model. `#[repr(C)]` keeps the magic tag at offset 0.
#[repr(C)]
pub struct Instance<M: Model> {
    magic: u64,
    name: CString,
    logger: Logger,
    logging_on: bool,
    pub(crate) phase: Phase,
    time_s: f64,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    desc: Arc<Description>,
    store: Store,
    model: M,
    pristine: M,
    /// Keeps the strings of the last `fmi2GetString` alive for the importer.
    pub(crate) string_buffer: Vec<CString>,
}

impl<M: Model> Instance<M> {
    /// A new FMI 2.0 instance in state Instantiated.
    pub fn new(
        name: &str,
        callbacks: Option<fmi2CallbackFunctions>,
        logging_on: bool,
        model: M,
        desc: Arc<Description>,
    ) -> Self {
        Self::with_logger(name, Logger::Fmi2(callbacks), logging_on, model, desc)
    }

    /// A new instance in state Instantiated that logs through `logger`, and so speaks the
    /// standard of that logger in its messages.
    pub fn with_logger(
        name: &str,
        logger: Logger,
        logging_on: bool,
        model: M,
        desc: Arc<Description>,
    ) -> Self {
        let store = variables::initial_store(&desc.variables);
        Self {
            magic: instance_magic::<M>(logger.standard()),
            name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
            logger,
            logging_on,
            phase: Phase::Instantiated,
            time_s: 0.0,
            start_time_s: 0.0,
            stop_time_s: None,
            desc,
            store,
            pristine: model.clone(),
            model,
            string_buffer: Vec::new(),
        }
    }

    /// True when this looks like a live instance created through `standard`'s functions
    /// (a guard against stale pointers).
    pub fn is_valid(&self, standard: Standard) -> bool {
        self.magic == instance_magic::<M>(standard)
    }

    /// The standard whose functions created this instance.
    pub fn standard(&self) -> Standard {
        self.logger.standard()
    }

    /// The name of a function in this instance's standard.
    fn f(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
        self.standard().pick(fmi2, fmi3)
    }

    /// The current phase's name in this instance's standard.
    pub fn phase_name(&self) -> &'static str {
        self.phase.name(self.standard())
    }

    /// Marks the instance as freed.
    pub(crate) fn invalidate(&mut self) {
        self.magic = 0;
    }

    /// The current phase of the call-order state machine.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The FMU's time [s]: the end of the last completed step.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The description this instance was built from.
    pub fn description(&self) -> &Description {
        &self.desc
    }

    /// The variable values.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Sends a message to the importer's logger. Info messages are sent only with debug
    /// logging on; warnings and errors always.
    pub fn log(&self, status: fmi2Status, message: &str) {
        if status == fmi2Status::fmi2OK && !self.logging_on {
            return;
        }
        self.logger.send(&self.name, status, message);
    }

    /// Fails with "Illegal call sequence" unless the state is in `allowed`.
    pub fn check(&self, function: &'static str, allowed: u32) -> Result<(), Error> {
        if allowed & self.phase.bit() == 0 {
            Err(Error::IllegalCall {
                function,
                state: self.phase_name(),
            })
        } else {
            Ok(())
        }
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[String],
    ) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2SetDebugLogging", "fmi3SetDebugLogging");
        self.check(function, mask::ALIVE)?;
        for c in categories {
            if !LOG_CATEGORIES.iter().any(|(n, _)| n == c) {
                let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                return Err(Error::Argument {
                    function,
                    message: format!("unknown log category `{c}`; known: {}", known.join(", ")),
                });
            }
        }
        self.logging_on = on;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        start_s: f64,
        stop_s: Option<f64>,
    ) -> Result<fmi2Status, Error> {
        self.experiment("fmi2SetupExperiment", start_s, stop_s)
    }

    /// Checks and sets the start and stop times [s].
    fn experiment(
        &mut self,
        function: &'static str,
        start_s: f64,
        stop_s: Option<f64>,
    ) -> Result<fmi2Status, Error> {
        self.check(function, mask::SETUP)?;
        let bad = |message: String| Error::Argument { function, message };
        if !start_s.is_finite() {
            return Err(bad(format!(
                "startTime = {start_s} is invalid: must be finite"
            )));
        }
        if let Some(stop) = stop_s
            && !(stop.is_finite() && stop >= start_s)
        {
            return Err(bad(format!(
                "stopTime = {stop} is invalid: must be finite and >= startTime = {start_s}"
            )));
        }
        self.start_time_s = start_s;
        self.time_s = start_s;
        self.stop_time_s = stop_s;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        self.check(function, mask::SETUP)?;
        self.phase = Phase::InitializationMode;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi3EnterInitializationMode`: the start and stop times [s] of FMI 2.0's
    /// `fmi2SetupExperiment`, then initialisation mode.
    pub fn enter_initialization_mode_at(
        &mut self,
        start_s: f64,
        stop_s: Option<f64>,
    ) -> Result<fmi2Status, Error> {
        self.experiment("fmi3EnterInitializationMode", start_s, stop_s)?;
        self.enter_initialization_mode()
    }

    /// `fmi2ExitInitializationMode`: the model checks its parameters; on error the instance
    /// stays in initialisation mode so that the importer can correct them.
    pub fn exit_initialization_mode(&mut self) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        self.check(function, mask::EXIT_INIT)?;
        let report = self.model.initialize(&mut self.store)?;
        self.phase = Phase::StepComplete;
        Ok(self.report(report))
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<fmi2Status, Error> {
        self.check(self.f("fmi2Terminate", "fmi3Terminate"), mask::TERMINATE)?;
        self.phase = Phase::Terminated;
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2Reset`: as if freshly instantiated.
    pub fn reset(&mut self) -> Result<fmi2Status, Error> {
        self.check(self.f("fmi2Reset", "fmi3Reset"), mask::ALIVE)?;
        self.model = self.pristine.clone();
        self.model.reset();
        self.store = variables::initial_store(&self.desc.variables);
        self.phase = Phase::Instantiated;
        self.time_s = 0.0;
        self.start_time_s = 0.0;
        self.stop_time_s = None;
        Ok(fmi2Status::fmi2OK)
    }

    fn report(&self, r: Report) -> fmi2Status {
        for w in &r.warnings {
            self.log(fmi2Status::fmi2Warning, w);
        }
        if r.warnings.is_empty() {
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Warning
        }
    }

    /// The variable `vr` when it is of type `requested` (by its FMI 2.0 name).
    fn lookup(&self, vr: u32, requested: &'static str) -> Result<&variables::Variable, Error> {
        let v = variables::lookup(&self.desc.variables, vr)?;
        let same = matches!(
            (&v.kind, requested),
            (Kind::Real { .. }, "Real")
                | (Kind::Integer { .. }, "Integer")
                | (Kind::Boolean { .. }, "Boolean")
                | (Kind::String { .. }, "String")
        );
        if !same {
            let standard = self.standard();
            return Err(Error::WrongType {
                name: v.name.clone(),
                vr,
                actual: v.kind.type_name_in(standard),
                requested: variables::type_name_in(requested, standard),
            });
        }
        Ok(v)
    }

    /// Whether `v` may be set in the current state (FMI 2.0, section 4.2.4).
    fn settable(&self, v: &variables::Variable) -> Result<(), Error> {
        let ok = match (v.causality, self.phase) {
            (Causality::Output, _) => false,
            (Causality::Parameter, Phase::Instantiated | Phase::InitializationMode) => true,
            (Causality::Parameter, Phase::StepComplete) => v.variability == Variability::Tunable,
            (
                Causality::Input,
                Phase::Instantiated | Phase::InitializationMode | Phase::StepComplete,
            ) => true,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(Error::NotSettable {
                name: v.name.clone(),
                causality: v.causality.as_str(),
                variability: v.variability.as_str(),
                state: self.phase_name(),
            })
        }
    }

    /// Reads `vrs` of one type into `out`, checking the state and every reference.
    fn get_values<T: Copy>(
        &self,
        function: &'static str,
        type_name: &'static str,
        vrs: &[u32],
        out: &mut [T],
        column: impl Fn(&Store) -> &Vec<T>,
    ) -> Result<fmi2Status, Error> {
        self.check(function, mask::GET)?;
        let col = column(&self.store);
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = col[self.lookup(*vr, type_name)?.kind.slot()];
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetReal", "fmi3GetFloat64");
        self.get_values(function, "Real", vrs, out, |s| &s.reals)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetInteger", "fmi3GetInt32");
        self.get_values(function, "Integer", vrs, out, |s| &s.integers)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetBoolean", "fmi3GetBoolean");
        self.get_values(function, "Boolean", vrs, out, |s| &s.booleans)
    }

    /// `fmi2GetString`: the values stay valid until the next call on this instance.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<&str>, Error> {
        self.check(self.f("fmi2GetString", "fmi3GetString"), mask::GET)?;
        vrs.iter()
            .map(|vr| Ok(self.store.strings[self.lookup(*vr, "String")?.kind.slot()].as_str()))
            .collect()
    }

    /// Writes `values` to `vrs` of one type. Every reference, the state, and every value
    /// (`invalid` returns the valid range of a rejected one) are checked before any value
    /// is written: a rejected call changes nothing.
    fn set_values<T: Clone + ToString>(
        &mut self,
        function: &'static str,
        type_name: &'static str,
        vrs: &[u32],
        values: &[T],
        invalid: impl Fn(&Kind, &T) -> Option<String>,
        column: impl Fn(&mut Store) -> &mut Vec<T>,
    ) -> Result<fmi2Status, Error> {
        self.check(function, mask::SET)?;
        for (&vr, value) in vrs.iter().zip(values) {
            let v = self.lookup(vr, type_name)?;
            self.settable(v)?;
            if let Some(range) = invalid(&v.kind, value) {
                return Err(Error::OutOfRange {
                    name: v.name.clone(),
                    value: value.to_string(),
                    range,
                });
            }
        }
        let vars = &self.desc.variables;
        let col = column(&mut self.store);
        for (&vr, value) in vrs.iter().zip(values) {
            col[vars[vr as usize].kind.slot()] = value.clone();
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetReal`, all or nothing; each value is checked against its variable's range.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<fmi2Status, Error> {
        let invalid = |k: &Kind, x: &f64| match k {
            Kind::Real { valid, .. } if !valid.accepts(*x) => Some(valid.describe()),
            _ => None,
        };
        let function = self.f("fmi2SetReal", "fmi3SetFloat64");
        self.set_values(function, "Real", vrs, values, invalid, |s| &mut s.reals)
    }

    /// `fmi2SetInteger`, all or nothing; each value is checked against `[min, max]`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<fmi2Status, Error> {
        let invalid = |k: &Kind, x: &i32| match k {
            Kind::Integer {
                range: Some((lo, hi)),
                ..
            } if !(lo..=hi).contains(&x) => Some(format!("[{lo}, {hi}]")),
            _ => None,
        };
        let function = self.f("fmi2SetInteger", "fmi3SetInt32");
        self.set_values(function, "Integer", vrs, values, invalid, |s| {
            &mut s.integers
        })
    }

    /// `fmi2SetBoolean`, all or nothing.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<fmi2Status, Error> {
        self.set_values(
            self.f("fmi2SetBoolean", "fmi3SetBoolean"),
            "Boolean",
            vrs,
            values,
            |_, _| None,
            |s| &mut s.booleans,
        )
    }

    /// `fmi2SetString`, all or nothing.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<fmi2Status, Error> {
        self.set_values(
            self.f("fmi2SetString", "fmi3SetString"),
            "String",
            vrs,
            values,
            |_, _| None,
            |s| &mut s.strings,
        )
    }

    /// `fmi2DoStep`. The communication point must equal the FMU's time (to a relative
    /// 1e-9), the step must be positive and finite, and it must not pass the stop time.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2DoStep", "fmi3DoStep");
        self.check(function, mask::DO_STEP)?;
        let bad = |message: String| Error::Argument { function, message };
        if !(h_s.is_finite() && h_s > 0.0) {
            return Err(bad(format!(
                "communicationStepSize = {h_s} is invalid: valid range is > 0 (finite)"
            )));
        }
        let tol = 1e-9 * self.time_s.abs().max(1.0);
        if !t_s.is_finite() || (t_s - self.time_s).abs() > tol {
            return Err(bad(format!(
                "currentCommunicationPoint = {t_s} does not match the FMU's time {} (valid: that time within {tol:e})",
                self.time_s
            )));
        }
        if let Some(stop) = self.stop_time_s
            && t_s + h_s > stop + tol
        {
            return Err(bad(format!(
                "the step to {} passes stopTime = {stop}",
                t_s + h_s
            )));
        }
        let report = self.model.do_step(&mut self.store, t_s, h_s)?;
        self.time_s = t_s + h_s;
        Ok(self.report(report))
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> Result<f64, Error> {
        self.check("fmi2GetRealStatus", mask::STATUS)?;
        Ok(self.time_s)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: this FMU never asks to terminate.
    pub fn terminated_status(&self) -> Result<bool, Error> {
        self.check("fmi2GetBooleanStatus", mask::STATUS)?;
        Ok(false)
    }

    /// `fmi2GetFMUstate`.
    pub fn snapshot(&self) -> Result<Snapshot<M>, Error> {
        self.check(
            self.f("fmi2GetFMUstate", "fmi3GetFMUState"),
            mask::FMU_STATE,
        )?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase: self.phase,
            time_s: self.time_s,
            start_time_s: self.start_time_s,
            stop_time_s: self.stop_time_s,
            store: self.store.clone(),
            model: self.model.clone(),
        })
    }

    /// `fmi2SetFMUstate`.
    pub fn restore(&mut self, s: &Snapshot<M>) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2SetFMUstate", "fmi3SetFMUState");
        self.check(function, mask::FMU_STATE)?;
        if s.magic != SNAPSHOT_MAGIC {
            return Err(Error::Argument {
                function,
                message: "FMUstate is not a state of this FMU (freed or foreign)".into(),
            });
        }
        if s.store.reals.len() != self.store.reals.len() {
            return Err(Error::Argument {
                function,
                message: "FMUstate belongs to an FMU with another variable table".into(),
            });
        }
        let mut model = s.model.clone();
        model.after_restore(&s.store)?;
        self.phase = s.phase;
        self.time_s = s.time_s;
        self.start_time_s = s.start_time_s;
        self.stop_time_s = s.stop_time_s;
        self.store.clone_from(&s.store);
        self.model = model;
        Ok(fmi2Status::fmi2OK)
    }

    /// Checks that a pointer handed back by the importer holds a live snapshot.
    pub fn check_snapshot(s: &Snapshot<M>, function: &'static str) -> Result<(), Error> {
        if s.magic == SNAPSHOT_MAGIC {
            Ok(())
        } else {
            Err(Error::Argument {
                function,
                message: "FMUstate is not a state of this FMU (freed or foreign)".into(),
            })
        }
    }

    /// Marks a snapshot as freed, so that a second use is caught.
    pub fn invalidate_snapshot(s: &mut Snapshot<M>) {
        s.magic = 0;
    }

    /// `fmi2SerializeFMUstate`: the byte format of [`crate::serial`].
    pub fn serialize(&self, s: &Snapshot<M>) -> Result<Vec<u8>, Error> {
        let function = self.f("fmi2SerializeFMUstate", "fmi3SerializeFMUState");
        self.check(function, mask::FMU_STATE)?;
        Self::check_snapshot(s, function)?;
        let mut w = Writer::default();
        w.buf.extend_from_slice(serial::MAGIC);
        w.u32(serial::FORMAT_VERSION);
        w.bytes(self.desc.guid.as_bytes());
        w.u8(s.phase as u8);
        w.f64(s.time_s);
        w.f64(s.start_time_s);
        w.u8(u8::from(s.stop_time_s.is_some()));
        w.f64(s.stop_time_s.unwrap_or(0.0));
        w.u32(s.store.reals.len() as u32);
        s.store.reals.iter().for_each(|v| w.f64(*v));
        w.u32(s.store.integers.len() as u32);
        s.store.integers.iter().for_each(|v| w.i32(*v));
        w.u32(s.store.booleans.len() as u32);
        s.store.booleans.iter().for_each(|v| w.u8(u8::from(*v)));
        w.u32(s.store.strings.len() as u32);
        s.store.strings.iter().for_each(|v| w.bytes(v.as_bytes()));
        let mut blob = Vec::new();
        s.model.save(&mut blob);
        w.bytes(&blob);
        let sum = serial::checksum(&w.buf);
        w.u64(sum);
        Ok(w.buf)
    }

    /// `fmi2DeSerializeFMUstate`: checks magic, version, checksum, GUID and sizes.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, Error> {
        let function = self.f("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState");
        self.check(function, mask::FMU_STATE)?;
        let bad = |message: String| Error::Argument { function, message };
        if bytes.len() < serial::MAGIC.len() + 4 + 8 || &bytes[..8] != serial::MAGIC {
            return Err(bad(
                "bytes are not a serialised state of this shell (bad magic or too short)".into(),
            ));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let version = u32::from_le_bytes(body[8..12].try_into().expect("4 bytes"));
        if version != serial::FORMAT_VERSION {
            return Err(bad(format!(
                "state format version {version} is not supported (this FMU reads version {})",
                serial::FORMAT_VERSION
            )));
        }
        let sum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
        if sum != serial::checksum(body) {
            return Err(bad(
                "state bytes are corrupt or truncated (checksum mismatch)".into(),
            ));
        }
        let trunc = |e: serial::Truncated| bad(e.to_string());
        let mut r = Reader::new(&body[12..]);
        let guid = r.bytes().map_err(trunc)?;
        if guid != self.desc.guid.as_bytes() {
            return Err(bad(format!(
                "state was saved by another FMU (GUID {}, expected {})",
                String::from_utf8_lossy(guid),
                self.desc.guid
            )));
        }
        let fsm = Phase::from_u8(r.u8().map_err(trunc)?)
            .ok_or_else(|| bad("invalid instance state byte".into()))?;
        let time_s = r.f64().map_err(trunc)?;
        let start_time_s = r.f64().map_err(trunc)?;
        let has_stop = r.u8().map_err(trunc)? != 0;
        let stop = r.f64().map_err(trunc)?;
        let mut store = self.store.clone();
        let count = |r: &mut Reader, expected: usize, what: &str| -> Result<(), Error> {
            let n = r.u32().map_err(trunc)? as usize;
            if n != expected {
                return Err(bad(format!(
                    "state has {n} {what} values, this FMU has {expected}"
                )));
            }
            Ok(())
        };
        count(&mut r, store.reals.len(), "Real")?;
        for v in &mut store.reals {
            *v = r.f64().map_err(trunc)?;
        }
        count(&mut r, store.integers.len(), "Integer")?;
        for v in &mut store.integers {
            *v = r.i32().map_err(trunc)?;
        }
        count(&mut r, store.booleans.len(), "Boolean")?;
        for v in &mut store.booleans {
            *v = r.u8().map_err(trunc)? != 0;
        }
        count(&mut r, store.strings.len(), "String")?;
        for v in &mut store.strings {
            let b = r.bytes().map_err(trunc)?;
            *v = String::from_utf8(b.to_vec())
                .map_err(|_| bad("a String value is not UTF-8".into()))?;
        }
        let blob = r.bytes().map_err(trunc)?;
        if r.remaining() != 0 {
            return Err(bad(format!("{} unexpected trailing bytes", r.remaining())));
        }
        let mut model = self.model.clone();
        model.load(blob).map_err(|e| match e {
            Error::Model(m) => bad(m.to_string()),
            other => other,
        })?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase: fsm,
            time_s,
            start_time_s,
            stop_time_s: has_stop.then_some(stop),
            store,
            model,
        })
    }
}
