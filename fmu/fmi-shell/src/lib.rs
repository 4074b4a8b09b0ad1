//! A generic FMI 2.0 and FMI 3.0 Co-Simulation shell.
//!
//! A model supplies a variable table and a step function through [`Model`]; the shell does
//! the rest, the same way for every model and for both standards:
//!
//! * [`variables`]: one table drives get/set dispatch, per-variable range checks, and
//!   [`xml::model_description`], units included, so the binary and its XML cannot drift.
//! * [`instance`]: the call-order state machine (each function has a mask of allowed states;
//!   a wrong order is logged as "Illegal call sequence" and returns `fmi2Error`), time
//!   bookkeeping, logging through the importer's callback, FMU state get/set/serialize.
//! * [`export`]: the `extern "C"` functions. Each checks its pointers, builds slices with
//!   checked lengths, calls a safe function that returns `Result`, and maps the result to an
//!   `fmi2Status`. A panic is caught and becomes `fmi2Fatal`. [`export_fmi2!`] emits every
//!   common and Co-Simulation function of FMI 2.0 for one model type.
//! * [`fmi3`]: the same for FMI 3.0 over the same [`Instance`], so the same call-order
//!   checks, all-or-nothing sets, range checks and FMU states: its own C types, its XML
//!   (an array of the table, such as `lidar.range[1..n]`, is one variable there), its value
//!   references (those of FMI 2.0, an array taking its first element's), and
//!   [`export_fmi3!`], which emits every function of `fmi3Functions.h`.
//!
//! The shell keeps no global mutable state: instances are independent and may run in
//! parallel threads.

pub mod export;
pub mod fmi3;
pub mod instance;
pub mod serial;
pub mod types;
pub mod variables;
pub mod xml;

use std::path::{Path, PathBuf};

pub use instance::Instance;
pub use types::fmi2Status;
pub use variables::{Store, Variable};

/// The FMI standard an instance was created through: it picks the names of functions,
/// types and states in messages, and the importer's callback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Standard {
    /// FMI 2.0.
    Fmi2 = 0,
    /// FMI 3.0.
    Fmi3 = 1,
}

impl Standard {
    /// `fmi2` or `fmi3`, whichever is this standard's (a function's name, say).
    pub fn pick<T>(self, fmi2: T, fmi3: T) -> T {
        match self {
            Standard::Fmi2 => fmi2,
            Standard::Fmi3 => fmi3,
        }
    }
}

/// Log categories declared in the XML and accepted by `fmi2SetDebugLogging`.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logStatusWarning",
        "Warnings: input that was replaced by a safe value",
    ),
    ("logStatusError", "Errors: rejected calls and values"),
    ("logStatusFatal", "Fatal errors: internal failures"),
    ("logAll", "Everything, including informational messages"),
];

/// Everything the shell's errors can say. Each message names what was wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A function was called in a state that does not allow it.
    #[error("Illegal call sequence: {function} is not allowed in state {state}")]
    IllegalCall {
        /// The FMI function.
        function: &'static str,
        /// The instance's phase, by the standard's name for that state of its state
        /// machine.
        state: &'static str,
    },
    /// A NULL pointer where one is required.
    #[error("{function}: argument `{argument}` is NULL")]
    Null {
        /// The FMI function.
        function: &'static str,
        /// The argument.
        argument: &'static str,
    },
    /// No variable has this value reference.
    #[error("unknown value reference {vr}")]
    UnknownReference {
        /// The reference.
        vr: u32,
    },
    /// A value reference of another type.
    #[error("variable `{name}` (vr {vr}) is {actual}, not {requested}")]
    WrongType {
        /// Its name.
        name: String,
        /// Its value reference.
        vr: u32,
        /// Its type.
        actual: &'static str,
        /// The type of the call.
        requested: &'static str,
    },
    /// The variable cannot be set now.
    #[error("variable `{name}` ({causality}, {variability}) cannot be set in state {state}")]
    NotSettable {
        /// Its name.
        name: String,
        /// Its causality.
        causality: &'static str,
        /// Its variability.
        variability: &'static str,
        /// The instance's phase, by the standard's name for that state of its state
        /// machine.
        state: &'static str,
    },
    /// A value outside the variable's valid range.
    #[error("variable `{name}` = {value} is invalid: valid range is {range}")]
    OutOfRange {
        /// Its name.
        name: String,
        /// The rejected value.
        value: String,
        /// The valid range.
        range: String,
    },
    /// A bad argument of an FMI function (step size, time, state bytes…).
    #[error("{function}: {message}")]
    Argument {
        /// The FMI function.
        function: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An error reported by the model: its own typed error, or a message.
    #[error("{0}")]
    Model(Box<dyn std::error::Error + Send + Sync>),
    /// A feature this FMU does not provide.
    #[error("{0} is not supported by this FMU")]
    Unsupported(&'static str),
}

impl Error {
    /// A model's error, typed or a message.
    pub fn model(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self::Model(e.into())
    }
}

/// The model's answer from a successful step or initialisation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Warnings to log; any warning makes the call return `fmi2Warning`.
    pub warnings: Vec<String>,
}

impl Report {
    /// No warnings.
    pub fn ok() -> Self {
        Self::default()
    }
}

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// Start time (s).
    pub start_time_s: f64,
    /// Stop time (s).
    pub stop_time_s: f64,
    /// Communication step (s).
    pub step_size_s: f64,
}

/// Everything `modelDescription.xml` says, plus the variable table.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// `modelName`.
    pub model_name: String,
    /// `modelIdentifier`: the binary's base name.
    pub model_identifier: String,
    /// `description`.
    pub description: String,
    /// `version`.
    pub version: String,
    /// `generationTool`.
    pub generation_tool: String,
    /// `guid`: derived from the structure by [`structural_guid`].
    pub guid: String,
    /// `<DefaultExperiment>`.
    pub default_experiment: Option<DefaultExperiment>,
    /// The variable table.
    pub variables: Vec<Variable>,
}

impl Description {
    /// A description whose GUID is derived from its identifier and variable table.
    pub fn new(
        model_name: &str,
        model_identifier: &str,
        description: &str,
        version: &str,
        default_experiment: Option<DefaultExperiment>,
        variables: Vec<Variable>,
    ) -> Self {
        let guid = structural_guid(model_identifier, &variables);
        Self {
            model_name: model_name.into(),
            model_identifier: model_identifier.into(),
            description: description.into(),
            version: version.into(),
            generation_tool: format!("fmi-shell {}", env!("CARGO_PKG_VERSION")),
            guid,
            default_experiment,
            variables,
        }
    }

    /// The FMI 2.0 `modelDescription.xml` text.
    pub fn to_xml(&self) -> String {
        xml::model_description(self)
    }

    /// The FMI 3.0 `modelDescription.xml` text, from the same table.
    pub fn to_fmi3_xml(&self) -> String {
        fmi3::xml::model_description(self)
    }
}

/// A GUID that changes whenever a variable's name, reference, type, causality or
/// variability changes, and only then: start values may be edited (e.g. by a tuner) without
/// breaking the binary's GUID check.
pub fn structural_guid(model_identifier: &str, vars: &[Variable]) -> String {
    let mut text = format!("{model_identifier}\n");
    for v in vars {
        text.push_str(&format!(
            "{}|{}|{}|{}|{}\n",
            v.name,
            v.vr,
            v.kind.type_name(),
            v.causality.as_str(),
            v.variability.as_str()
        ));
    }
    let a = serial::fnv1a64(text.as_bytes(), 0xcbf2_9ce4_8422_2325);
    let b = serial::fnv1a64(text.as_bytes(), 0x8422_2325_cbf2_9ce4);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// A model the shell can export.
///
/// The shell owns the variable values (a [`Store`]) and checks every set against the table;
/// the model reads its inputs and parameters from the store and writes its outputs to it.
pub trait Model: Clone + Send + Sized + 'static {
    /// The `modelIdentifier`, also the binary's base name.
    const MODEL_IDENTIFIER: &'static str;

    /// Builds a model and its description. `resources` is the FMU's `resources/` folder, when
    /// the importer gave a resource location.
    fn instantiate(resources: Option<&Path>) -> Result<(Self, Description), Error>;

    /// The GUID an instance built from `resources` would have. The default builds one;
    /// override it when that is expensive.
    fn guid(resources: Option<&Path>) -> Result<String, Error> {
        Self::instantiate(resources).map(|(_, d)| d.guid)
    }

    /// `fmi2ExitInitializationMode`: checks the parameters as a whole and writes initial
    /// outputs. An error leaves the instance in initialisation mode.
    fn initialize(&mut self, store: &mut Store) -> Result<Report, Error>;

    /// One communication step from `t_s` to `t_s + h_s` (s), `h_s > 0`. Inputs are those set
    /// before the call. An error leaves outputs and memory as they were.
    fn do_step(&mut self, store: &mut Store, t_s: f64, h_s: f64) -> Result<Report, Error>;

    /// Called after `fmi2SetFMUstate` with the restored store, for models that derive data
    /// from their parameters (a state deserialised into another instance carries only the
    /// store and the model's saved memory). An error leaves the instance as it was.
    fn after_restore(&mut self, store: &Store) -> Result<(), Error> {
        let _ = store;
        Ok(())
    }

    /// `fmi2Reset`: back to the state right after instantiation (the shell resets the store).
    fn reset(&mut self);

    /// Appends the model's memory (beyond the store) to `out`, for serialisation.
    fn save(&self, out: &mut Vec<u8>);

    /// Restores memory written by [`Model::save`].
    fn load(&mut self, bytes: &[u8]) -> Result<(), Error>;
}

/// Parses an FMI resource location (`file:///abs/path`, `file:/abs/path`,
/// `file://localhost/abs/path`, or a plain path) into a folder path. Percent escapes are
/// decoded. `None` for other schemes.
pub fn resource_path(location: &str) -> Option<PathBuf> {
    let rest = if let Some(r) = location.strip_prefix("file://") {
        let r = r.strip_prefix("localhost").unwrap_or(r);
        if !r.starts_with('/') {
            return None;
        }
        r
    } else if let Some(r) = location.strip_prefix("file:") {
        r
    } else if location.starts_with('/') {
        location
    } else {
        return None;
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    Some(Path::new(&s).to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_locations_parse() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources"),
            Some("/tmp/a b/resources".into())
        );
        assert_eq!(resource_path("file:/tmp/x"), Some("/tmp/x".into()));
        assert_eq!(
            resource_path("file://localhost/tmp/x/"),
            Some("/tmp/x/".into())
        );
        assert_eq!(resource_path("/tmp/y"), Some("/tmp/y".into()));
        assert_eq!(resource_path("http://example.com/x"), None);
        assert_eq!(resource_path("file://host/x"), None);
        assert_eq!(resource_path("file:///bad%zz"), None);
    }
}
