//! The FMUs: `KobukiNavigator.fmu` (the [`navigator`] crate in the generic [`fmi2_shell`])
//! and `KobukiPlant.fmu` (the plant of the `models` crate in the same shell), and the
//! packager that zips them and writes the co-simulation system folder.
//!
//! The shared library built from this crate exports every FMI 2.0 common and
//! Co-Simulation function for both models; each `.fmu` carries a copy named after its
//! `modelIdentifier`, and `fmi2Instantiate` picks the model by GUID. The packager
//! (`cargo run --release -p fmu --bin package`) writes each XML from the same variable table
//! the binary uses.

pub mod model;
pub mod package;
pub mod ssp;

pub use model::{DEFAULT_BEAMS, MODEL_IDENTIFIER, NavigatorFmu, description};

fmi2_shell::export_fmi2!(model::NavigatorFmu, models::plant_fmu::PlantFmu);
