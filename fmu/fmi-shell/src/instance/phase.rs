//! The call-order state machine's states, and the mask of the states each function is
//! allowed in.

use crate::Standard;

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

    pub(super) fn from_u8(v: u8) -> Option<Phase> {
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
