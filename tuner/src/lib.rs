//! On top of the navigator and the plant: the closed loop ([`sim`]), its metrics
//! ([`metrics`]) and pictures ([`plot`]); and the batch tuner: the gains and their search
//! space ([`gains`]), the cost ([`cost`]), parallel scoring on a scenario set with the
//! in-process navigator or the packaged FMU ([`eval`], [`fmu`]), the argmin searches
//! ([`search`]), and the outputs of a tuning run ([`report`]); and recordings: a run as an
//! MCAP file with ROS 2 channels ([`recording`]), a recording fed back through the navigator
//! ([`replay`]), and the place it was made as a scenario ([`world_from`]).

pub mod batch;
pub mod checkpoint;
pub mod cost;
pub mod eval;
pub mod files;
#[cfg(feature = "fmu-backend")]
pub mod fmu;
pub mod gains;
pub mod metrics;
pub mod plot;
pub mod recording;
pub mod replay;
pub mod report;
pub mod search;
pub mod sim;
pub mod world_from;

pub use metrics::Metrics;
pub use sim::{Control, InProcess, Inputs, SimError, SimOptions, Stepper, Trajectory, simulate};
