//! The FMI models: the navigator ([`navigator`], `KobukiNavigator.fmu`) and the Kobuki
//! plant ([`plant`], `KobukiPlant.fmu`), each bound to the generic [`fmi_shell`], side by
//! side, with the one reader of their `resources/*.cfg` build settings ([`config`]).
//!
//! The shared library built from this crate exports every FMI 2.0 common and
//! Co-Simulation function for both models; each `.fmu` carries a copy named after its
//! `modelIdentifier`, and `fmi2Instantiate` picks the model by GUID. It links no packaging
//! code: the packager (`cargo run --release -p fmu-packager --bin package`) is the `fmu-packager` crate, and
//! writes each XML from the same variable tables the binary uses.

pub mod config;
pub mod navigator;
pub mod plant;

pub use config::{Config, ConfigError, DEFAULT_BEAMS, MAX_BEAMS};
pub use navigator::NavigatorFmu;
pub use plant::PlantFmu;

fmi_shell::export_fmi2!(navigator::NavigatorFmu, plant::PlantFmu);
fmi_shell::export_fmi3!(navigator::NavigatorFmu, plant::PlantFmu);
