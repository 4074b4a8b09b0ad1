//! Middle goals: the next target the polar law drives to.
//!
//! The paper decomposes the total force F into magnitude and direction and takes a
//! "semi-desired position" at each iteration. Here the middle goal is
//! `q + min(|F|, step_max)·F/|F|`, with heading `atan2(F)`, recomputed every control step.
//! When the goal lies within one step (`|q_goal − q| ≤ step_max`) and no obstacle lies
//! inside Q*, the target is the goal pose itself, so that the robot arrives with θ_goal.

use crate::geometry::{Planar, Pose2, Vector2, direction, pose2};

/// What the current target is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TargetKind {
    /// A middle goal along the force.
    Middle,
    /// The goal pose itself (final approach).
    Goal,
}

/// The target pose and its kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Target pose in the world frame (m, m, rad).
    pub pose: Pose2,
    /// Middle goal or the goal itself.
    pub kind: TargetKind,
}

/// Chooses the target (module docs). `pose` is the robot's, `force` the total field F.
/// With F = 0 the middle goal is the robot's own pose: the polar law then stands still, and
/// stuck detection takes over.
pub fn middle_goal(
    pose: Pose2,
    goal: Pose2,
    force: Vector2<f64>,
    step_max_m: f64,
    obstacle_in_range: bool,
) -> Target {
    let q = pose.position();
    if !obstacle_in_range && (goal.position() - q).norm() <= step_max_m {
        return Target {
            pose: goal,
            kind: TargetKind::Goal,
        };
    }
    let magnitude = force.norm();
    if magnitude <= f64::MIN_POSITIVE || !magnitude.is_finite() {
        return Target {
            pose,
            kind: TargetKind::Middle,
        };
    }
    let step = magnitude.min(step_max_m);
    let p = q + force * (step / magnitude);
    Target {
        pose: pose2(p.x, p.y, direction(force)),
        kind: TargetKind::Middle,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_is_bounded_and_along_the_force() {
        let t = middle_goal(
            pose2(1.0, 1.0, 0.0),
            pose2(10.0, 1.0, 0.0),
            Vector2::new(0.0, 5.0),
            0.5,
            false,
        );
        assert_eq!(t.kind, TargetKind::Middle);
        assert!((t.pose.x() - 1.0).abs() < 1e-12 && (t.pose.y() - 1.5).abs() < 1e-12);
        assert!((t.pose.theta() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let t = middle_goal(
            Pose2::default(),
            pose2(10.0, 0.0, 0.0),
            Vector2::new(0.2, 0.0),
            0.5,
            false,
        );
        assert!((t.pose.x() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn final_approach_only_when_close_and_clear() {
        let goal = pose2(0.3, 0.0, 1.0);
        let f = Vector2::new(0.1, 0.0);
        assert_eq!(
            middle_goal(Pose2::default(), goal, f, 0.5, false).pose,
            goal
        );
        assert_eq!(
            middle_goal(Pose2::default(), goal, f, 0.5, true).kind,
            TargetKind::Middle
        );
        assert_eq!(
            middle_goal(Pose2::default(), goal, f, 0.2, false).kind,
            TargetKind::Middle
        );
    }
}
