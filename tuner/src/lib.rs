//! On top of the navigator and the plant: the closed loop ([`sim`]), its metrics
//! ([`metrics`]) and pictures ([`plot`]). The batch tuner builds on these.

pub mod metrics;
pub mod plot;
pub mod sim;

pub use metrics::Metrics;
pub use sim::{Control, Controller, InProcess, SimError, SimOptions, Trajectory, simulate};
