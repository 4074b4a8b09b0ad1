//! One FMU instance: the call-order state machine and time bookkeeping (this module),
//! its states (`phase`), logging (`logger`), value access (`values`) and FMU states
//! (`snapshot`).

mod logger;
mod phase;
mod snapshot;
mod values;

use std::ffi::CString;
use std::sync::Arc;

pub use logger::Logger;
pub use phase::{Phase, mask};
pub use snapshot::{Snapshot, instance_magic};

use crate::types::*;
use crate::variables::{self, Store};
use crate::{Description, Error, Model, Report, Standard};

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
    pub(super) fn f(&self, fmi2: &'static str, fmi3: &'static str) -> &'static str {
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

    /// The FMU's time (s): the end of the last completed step.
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

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        start_s: f64,
        stop_s: Option<f64>,
    ) -> Result<fmi2Status, Error> {
        self.experiment("fmi2SetupExperiment", start_s, stop_s)
    }

    /// Checks and sets the start and stop times (s).
    pub(super) fn experiment(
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

    /// `fmi3EnterInitializationMode`: the start and stop times (s) of FMI 2.0's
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

    pub(super) fn report(&self, r: Report) -> fmi2Status {
        for w in &r.warnings {
            self.log(fmi2Status::fmi2Warning, w);
        }
        if r.warnings.is_empty() {
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Warning
        }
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
}
