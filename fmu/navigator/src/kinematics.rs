//! Differential-drive kinematics, and the simple curvature-preserving limiter that the QP
//! filter ([`crate::filter`]) replaced; it is kept as a reference and for its speed scale.
//!
//! Wheel angular speeds [rad/s], positive forward, with wheel radius r and separation L:
//! ω_left = (v − ω·L/2)/r, ω_right = (v + ω·L/2)/r, and back v = r(ω_r + ω_l)/2,
//! ω = r(ω_r − ω_l)/L.
//!
//! # Simple limiter
//! 1. *Speed limits, curvature preserving:* the desired twist is scaled by one factor
//!    s ∈ [0, 1], the largest for which |v| ≤ v_max, |ω| ≤ ω_max and both |wheel| ≤ wheel_max.
//! 2. *Acceleration limits:* the command moves from the previous command toward the scaled
//!    one along the straight segment between them, as far as |Δv| ≤ a·h and |Δω| ≤ α·h allow.
//!    Both ends satisfy the speed limits and the feasible set is convex, so the result does.
//! 3. If the previous command broke the speed limits (the limits were lowered), the result
//!    is scaled once more: speed limits take priority over acceleration limits.

use crate::params::{Limits, Robot};
use crate::polar::Twist;

/// Wheel angular speeds [rad/s], positive forward.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelSpeeds {
    /// Left wheel [rad/s].
    pub left_rad_s: f64,
    /// Right wheel [rad/s].
    pub right_rad_s: f64,
}

/// Inverse kinematics: twist → wheel speeds.
pub fn wheel_speeds(robot: &Robot, t: Twist) -> WheelSpeeds {
    let half = 0.5 * robot.wheel_separation_m * t.omega_rad_s;
    WheelSpeeds {
        left_rad_s: (t.v_m_s - half) / robot.wheel_radius_m,
        right_rad_s: (t.v_m_s + half) / robot.wheel_radius_m,
    }
}

/// Forward kinematics: wheel speeds → twist.
pub fn body_twist(robot: &Robot, w: WheelSpeeds) -> Twist {
    let r = robot.wheel_radius_m;
    Twist::new(
        0.5 * r * (w.right_rad_s + w.left_rad_s),
        r * (w.right_rad_s - w.left_rad_s) / robot.wheel_separation_m,
    )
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

/// The limiter (module docs): the command sent for `desired`, given the previous command
/// `previous` and the step `h_s` [s].
pub fn limit(robot: &Robot, limits: &Limits, desired: Twist, previous: Twist, h_s: f64) -> Twist {
    let s = speed_scale(robot, limits, desired);
    let target = Twist::new(desired.v_m_s * s, desired.omega_rad_s * s);
    let dv = target.v_m_s - previous.v_m_s;
    let dw = target.omega_rad_s - previous.omega_rad_s;
    let ratio = |delta: f64, max: f64| {
        if delta.abs() > max {
            max / delta.abs()
        } else {
            1.0
        }
    };
    let k = ratio(dv, limits.accel_m_s2 * h_s).min(ratio(dw, limits.alpha_rad_s2 * h_s));
    let mut out = if k >= 1.0 {
        target
    } else {
        Twist::new(previous.v_m_s + k * dv, previous.omega_rad_s + k * dw)
    };
    let s2 = speed_scale(robot, limits, out);
    if s2 < 1.0 {
        out = Twist::new(out.v_m_s * s2, out.omega_rad_s * s2);
    }
    out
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
    fn scaling_preserves_curvature_and_respects_wheel_limits() {
        let robot = Robot::default();
        let limits = Limits::default();
        let desired = Twist::new(2.0, 3.0);
        let out = limit(&robot, &limits, desired, desired, 1.0);
        assert!((out.omega_rad_s / out.v_m_s - 1.5).abs() < 1e-12);
        let w = wheel_speeds(&robot, out);
        assert!(w.left_rad_s.abs() <= limits.wheel_max_rad_s + 1e-12);
        assert!(w.right_rad_s.abs() <= limits.wheel_max_rad_s + 1e-12);
        assert!(out.v_m_s <= limits.v_max_m_s + 1e-12);
    }

    #[test]
    fn acceleration_is_limited_per_step() {
        let robot = Robot::default();
        let limits = Limits::default();
        let out = limit(&robot, &limits, Twist::new(0.5, 2.0), Twist::ZERO, 0.05);
        assert!(out.v_m_s.abs() <= 0.5 * 0.05 + 1e-15);
        assert!(out.omega_rad_s.abs() <= 3.5 * 0.05 + 1e-15);
    }
}
