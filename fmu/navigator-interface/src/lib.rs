//! The navigator FMU's interface without its algorithm, for every crate that drives or
//! configures the navigator without running it:
//!
//! - [`ports`]: every input and output of the FMU once (name, value reference, unit,
//!   description, kind), the inputs of a step ([`ports::Inputs`]) and what a closed loop
//!   reads back ([`ports::Control`]);
//! - [`params`]: every parameter (the structs, their defaults and ranges, and
//!   [`params::TABLE`], the one table that names each one for the FMU, `--set`, the ROS
//!   parameters and the docs);
//! - [`stepper`]: [`stepper::Stepper`], the one trait of a navigator that a caller steps,
//!   in-process or as an FMU, with its beams and the [`stepper::View`] of a step.
//!
//! It links no solver and no linear algebra: the navigator crate runs the method, and
//! re-exports this crate's modules under its own name.

pub mod params;
pub mod ports;
pub mod stepper;
