//! Differential-drive kinematics, and the curvature-preserving speed scale the QP filter
//! ([`crate::filter`]) uses to stay inside the speed limits.
//!
//! Wheel angular speeds (rad/s), positive forward, with wheel radius r and separation L:
//! ω_left = (v − ω·L/2)/r, ω_right = (v + ω·L/2)/r, and back v = r(ω_r + ω_l)/2,
//! ω = r(ω_r − ω_l)/L.

use crate::params::{Limits, Robot};
use crate::polar::Twist;

/// Wheel angular speeds (rad/s), positive forward.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelSpeeds {
    /// Left wheel (rad/s).
    pub left_rad_s: f64,
    /// Right wheel (rad/s).
    pub right_rad_s: f64,
}

/// Inverse kinematics: twist → wheel speeds.
pub fn wheel_speeds(robot: &Robot, t: Twist) -> WheelSpeeds {
    let (left_rad_s, right_rad_s) = kobuki::drive::wheel_speeds(
        robot.wheel_radius_m,
        robot.wheel_separation_m,
        t.v_m_s,
        t.omega_rad_s,
    );
    WheelSpeeds {
        left_rad_s,
        right_rad_s,
    }
}

/// Forward kinematics: wheel speeds → twist.
pub fn body_twist(robot: &Robot, w: WheelSpeeds) -> Twist {
    let (v, omega) = kobuki::drive::twist(
        robot.wheel_radius_m,
        robot.wheel_separation_m,
        w.left_rad_s,
        w.right_rad_s,
    );
    Twist::new(v, omega)
}

/// The largest s ∈ [0, 1] with `s·t` inside the speed and wheel limits.
pub fn speed_scale(robot: &Robot, limits: &Limits, t: Twist) -> f64 {
    let w = wheel_speeds(robot, t);
    let ratio = |value: f64, max: f64| {
        if value.abs() > max {
            max / value.abs()
        } else {
            1.0
        }
    };
    ratio(t.v_m_s, limits.v_max_m_s)
        .min(ratio(t.omega_rad_s, limits.omega_max_rad_s))
        .min(ratio(w.left_rad_s, limits.wheel_max_rad_s))
        .min(ratio(w.right_rad_s, limits.wheel_max_rad_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_and_inverse_kinematics_agree() {
        let robot = Robot::default();
        let t = Twist::new(0.3, -1.2);
        let back = body_twist(&robot, wheel_speeds(&robot, t));
        assert!(
            (back.v_m_s - t.v_m_s).abs() < 1e-12
                && (back.omega_rad_s - t.omega_rad_s).abs() < 1e-12
        );
        let w = wheel_speeds(&robot, Twist::new(0.35, 0.0));
        assert!((w.left_rad_s - 10.0).abs() < 1e-12 && (w.right_rad_s - 10.0).abs() < 1e-12);
    }

    #[test]
    fn the_speed_scale_meets_the_binding_limit_exactly() {
        let robot = Robot::default();
        let limits = Limits::default();
        let desired = Twist::new(2.0, 3.0);
        let s = speed_scale(&robot, &limits, desired);
        let out = Twist::new(desired.v_m_s * s, desired.omega_rad_s * s);
        let w = wheel_speeds(&robot, out);
        assert!(w.left_rad_s.abs() <= limits.wheel_max_rad_s + 1e-12);
        assert!(w.right_rad_s.abs() <= limits.wheel_max_rad_s + 1e-12);
        assert!(out.v_m_s <= limits.v_max_m_s + 1e-12);
        let binding = (out.v_m_s / limits.v_max_m_s)
            .max(out.omega_rad_s / limits.omega_max_rad_s)
            .max(w.right_rad_s.abs() / limits.wheel_max_rad_s);
        assert!((binding - 1.0).abs() < 1e-12, "{binding}");
        assert_eq!(speed_scale(&robot, &limits, Twist::new(0.1, 0.1)), 1.0);
    }
}
