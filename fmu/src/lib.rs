//! `KobukiNavigator.fmu`: the [`navigator`] crate in the generic [`fmi2_shell`], and the
//! packager that zips it.
//!
//! The shared library built from this crate exports every FMI 2.0 common and
//! Co-Simulation function for [`model::NavigatorFmu`]. The packager (`cargo run --release
//! -p fmu --bin package`) writes the XML from the same variable table the binary uses.

pub mod model;
pub mod package;

pub use model::{DEFAULT_BEAMS, MODEL_IDENTIFIER, NavigatorFmu, description};

fmi2_shell::export_fmi2!(model::NavigatorFmu);
