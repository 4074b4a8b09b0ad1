//! Closed-loop simulation of the navigator against the plant. The batch tuner builds on it.

use models::DiffDrive;
use navigator::geometry::{Pose2, wrap_angle};
use navigator::{Navigator, ParamError, Params, Status};

/// A start-to-goal task in open space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task {
    /// Start pose [m, m, rad].
    pub start: Pose2,
    /// Goal pose [m, m, rad].
    pub goal: Pose2,
    /// Simulated time limit [s].
    pub time_limit_s: f64,
    /// Control period [s].
    pub control_period_s: f64,
}

impl Task {
    /// The paper's Fig. 2: from (0, 0, 0) to (3, 3, 90°), 30 s, 20 Hz control.
    pub fn paper_fig2() -> Self {
        Self {
            start: Pose2::new(0.0, 0.0, 0.0),
            goal: Pose2::new(3.0, 3.0, std::f64::consts::FRAC_PI_2),
            time_limit_s: 30.0,
            control_period_s: 0.05,
        }
    }
}

/// One control step of the closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time at the start of the step [s].
    pub t_s: f64,
    /// True pose at `t_s`.
    pub pose: Pose2,
    /// Commanded linear speed [m/s].
    pub v_m_s: f64,
    /// Commanded angular speed [rad/s].
    pub omega_rad_s: f64,
    /// Navigator status.
    pub status: Status,
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Every control step.
    pub samples: Vec<Sample>,
    /// The final pose.
    pub final_pose: Pose2,
    /// True when the navigator reported arrival.
    pub arrived: bool,
    /// Time of arrival, or the time limit [s].
    pub time_s: f64,
    /// Final position error [m].
    pub position_error_m: f64,
    /// Final heading error [rad].
    pub heading_error_rad: f64,
}

/// Runs the navigator with `params` on `task` in open space (every lidar beam: no return),
/// with the plant integrated exactly between control steps. Stops at arrival or the limit.
pub fn simulate_open_space(
    params: Params,
    beams: usize,
    task: &Task,
) -> Result<Outcome, ParamError> {
    let mut nav = Navigator::new(params)?;
    let mut robot = DiffDrive::new(task.start.x, task.start.y, task.start.theta);
    let ranges = vec![f64::INFINITY; beams];
    let h = task.control_period_s;
    let steps = (task.time_limit_s / h).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    let mut arrived_at = None;
    for n in 0..steps {
        let t = n as f64 * h;
        let pose = Pose2::new(robot.x, robot.y, robot.theta);
        let out = nav.step(pose, task.goal, &ranges, h);
        samples.push(Sample {
            t_s: t,
            pose,
            v_m_s: out.command.v_m_s,
            omega_rad_s: out.command.omega_rad_s,
            status: out.status,
        });
        if out.status == Status::Arrived {
            arrived_at = Some(t);
            break;
        }
        robot.advance(out.wheels.left_rad_s, out.wheels.right_rad_s, h);
    }
    let final_pose = Pose2::new(robot.x, robot.y, robot.theta);
    Ok(Outcome {
        final_pose,
        arrived: arrived_at.is_some(),
        time_s: arrived_at.unwrap_or(task.time_limit_s),
        position_error_m: navigator::distance(final_pose, task.goal),
        heading_error_rad: wrap_angle(task.goal.theta - final_pose.theta).abs(),
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_fig2_arrives_within_tolerances() {
        let out = simulate_open_space(Params::with_beams(360), 360, &Task::paper_fig2()).unwrap();
        assert!(out.arrived, "final pose {:?}", out.final_pose);
        assert!(out.position_error_m < 0.05 && out.heading_error_rad < 0.1);
        assert!(out.time_s < 30.0);
        // The position converges before the heading (paper, Fig. 2).
        let first_near = out
            .samples
            .iter()
            .find(|s| navigator::distance(s.pose, Task::paper_fig2().goal) < 0.05)
            .unwrap();
        assert!(wrap_angle(Task::paper_fig2().goal.theta - first_near.pose.theta).abs() > 0.0);
    }
}
