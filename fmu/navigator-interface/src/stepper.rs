//! One stepping trait for every navigator a caller drives, in-process or as an FMU: the
//! tuner's closed loop, the node's control loop and the replay of recordings all step a
//! [`Stepper`].

use crate::ports::{Control, Inputs};

/// The beam geometry a navigator reads (its `lidar.*` parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beams {
    /// Beam count N.
    pub count: usize,
    /// Angle of beam 1 in the lidar frame (rad).
    pub angle_min_rad: f64,
    /// Angle between adjacent beams (rad), > 0.
    pub angle_increment_rad: f64,
}

/// What a step shows besides its control, as the FMU outputs it: positions in the
/// odometry frame (m); forces as the FMU gives them ((m): ζ times a distance, and the
/// repulsive sum).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct View {
    /// `apf.attractive.x`, `.y`.
    pub attractive: (f64, f64),
    /// `apf.repulsive.x`, `.y`.
    pub repulsive: (f64, f64),
    /// `apf.force.x`, `.y`: the total.
    pub total: (f64, f64),
    /// `obstacle.x[k]`, `obstacle.y[k]` for the first min(`obstacle.clusters`, 16).
    pub obstacles: Vec<(f64, f64)>,
    /// `plan.x[k]`, `plan.y[k]` for the first `plan.points`.
    pub plan: Vec<(f64, f64)>,
}

/// A navigator that a caller steps: the navigator in-process, or the packaged FMU.
pub trait Stepper {
    /// Its beam geometry.
    fn beams(&self) -> Beams;
    /// One step from the communication point `t_s` (s) by `inputs.h_s`: for an FMU, one
    /// `fmi2DoStep(t_s, h_s)`, so `t_s` must be the FMU's time (the sum of the steps since
    /// the last reset).
    fn step(&mut self, t_s: f64, inputs: Inputs<'_>) -> Result<Control, String>;
    /// Back to the state after initialisation, parameters kept.
    fn reset(&mut self) -> Result<(), String>;
    /// Sets the parameter `name` to `value` (Booleans: 0 or 1) on the running navigator,
    /// for the next step and after a reset; the navigator keeps its value when it refuses,
    /// with the reason.
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let _ = value;
        Err(format!(
            "parameter `{name}` cannot be set on this navigator"
        ))
    }
    /// What the last step shows ([`View`]); `None` when the navigator has nothing to show.
    fn view(&mut self) -> Result<Option<View>, String> {
        Ok(None)
    }
}
