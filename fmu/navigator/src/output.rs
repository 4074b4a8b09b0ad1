//! What one step produces: the wheel speeds, the commands and every diagnostic, and the
//! progress report.

use crate::geometry::{Planar, Pose2};
use crate::kinematics::WheelSpeeds;
use crate::polar::{Polar, Twist};
use crate::{apf, filter};

/// What the navigator reports about its progress (`status.code` in the FMU).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// Driving toward the goal.
    #[default]
    Driving = 0,
    /// At the goal: the position came within `goal.tolerance` and has stayed within twice
    /// it since, and the heading is within `goal.heading_tolerance`.
    Arrived = 1,
    /// The goal is not reached and will not be: with the escape on, the map shows no path or
    /// `escape.budget` is spent (the robot brakes to a stop); with the escape off, no
    /// progress toward the goal over `stuck.window`.
    Stuck = 2,
    /// Odometry or goal not finite: safe stop with zero wheel speeds.
    InvalidInput = 3,
    /// Escaping a local minimum: middle goals come from the navigation function.
    Escaping = 4,
}

impl Status {
    /// The integer code of the FMU's `status.code`.
    pub fn code(self) -> i32 {
        self as i32
    }
}

/// Everything one step produces, outputs and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutput {
    /// The wheel speeds to apply (rad/s).
    pub wheels: WheelSpeeds,
    /// The limited command, consistent with `wheels`.
    pub command: Twist,
    /// The polar law's command before the limiter.
    pub polar_command: Twist,
    /// ρ, α, β to the current target.
    pub polar: Polar,
    /// The current target (middle goal or goal) (m, m, rad).
    pub target: Pose2,
    /// The potential field at the robot.
    pub field: apf::Field,
    /// Distance from the base origin to the nearest valid return, or `range_max` (m).
    pub obstacle_distance_m: f64,
    /// Progress report.
    pub status: Status,
    /// True when the filter changed the command.
    pub filter_active: bool,
    /// What the filter did.
    pub filter_status: filter::FilterStatus,
    /// The filter's largest slack (non-zero: a row was relaxed).
    pub filter_slack: f64,
}

impl StepOutput {
    /// True when every number in it is finite.
    pub fn is_finite(&self) -> bool {
        let f = self.field.total();
        [
            self.wheels.left_rad_s,
            self.wheels.right_rad_s,
            self.command.v_m_s,
            self.command.omega_rad_s,
            self.polar_command.v_m_s,
            self.polar_command.omega_rad_s,
            self.polar.rho_m,
            self.polar.alpha_rad,
            self.polar.beta_rad,
            f.x,
            f.y,
            self.field.attractive.x,
            self.field.attractive.y,
            self.field.repulsive.x,
            self.field.repulsive.y,
            self.obstacle_distance_m,
            self.filter_slack,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.target.is_finite()
    }
}
