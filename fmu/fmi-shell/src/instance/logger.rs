//! Where an instance's messages go: the importer's callback of the standard it was
//! instantiated through, and the instance's debug-logging switch.

use std::ffi::CString;

use super::{Instance, mask};
use crate::fmi3::types::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
use crate::types::*;
use crate::{Error, LOG_CATEGORIES, Model, Standard};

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

impl<M: Model> Instance<M> {
    /// Sends a message to the importer's logger. Info messages are sent only with debug
    /// logging on; warnings and errors always.
    pub fn log(&self, status: fmi2Status, message: &str) {
        if status == fmi2Status::fmi2OK && !self.logging_on {
            return;
        }
        self.logger.send(&self.name, status, message);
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
}
