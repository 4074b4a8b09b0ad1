//! The packager of `KobukiNavigator.fmu` and `KobukiPlant.fmu`, FMI 2.0 and FMI 3.0
//! ([`package`]), the OSP system
//! folder and the SSP archive ([`ssp`]); [`packaged`] packages them for the workspace's own
//! tests.
//!
//! The FMUs' binary is the `fmu-adapters` crate's shared library (re-exported here as
//! [`adapters`]), which links none of this packaging code; each XML is written from the
//! same variable tables the binary uses. `cargo run --release -p fmu-packager --bin package` builds
//! the library and packages it.

pub mod archive;
pub mod icon;
pub mod package;
pub mod packaged;
pub mod ssp;

pub use fmi_shell::Standard;
pub use fmu_adapters as adapters;
pub use fmu_adapters::{Config, DEFAULT_BEAMS, MAX_BEAMS};
