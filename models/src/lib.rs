//! What the navigator drives and senses, beside it (this crate does not depend on it):
//!
//! * [`plant`]: the Kobuki base, with motor lag, speed and acceleration limits, exact arc
//!   motion, and encoder odometry kept apart from ground truth;
//! * [`lidar`] and [`raycast`]: the RPLidar A2 simulated by ray casting with a grid index;
//! * [`world`]: worlds from TOML or Gazebo SDF;
//! * [`scenario`]: start, goal, limits and success rule, from TOML, and the BARN protocol;
//! * [`profile`]: the ideal robot, or a realistic Kobuki and RPLidar A2 (range noise,
//!   dropped beams, odometry scale error, gyro bias, latency), seeded per run.
//!
//! It is pure simulation: the plant as an FMI model is `fmu-adapters`' `plant`.

mod circle_grid;
pub mod lidar;
pub mod plant;
pub mod profile;
pub mod raycast;
pub mod scenario;
pub mod world;

/// The paper's Fig. 4 world (two boxes), as shipped in `worlds/paper-fig4.toml`: the world
/// the packaged plant FMU carries.
pub const PAPER_FIG4_WORLD: &str = include_str!("../worlds/paper-fig4.toml");

/// The paper's Fig. 2 scenario, as shipped in `scenarios/paper-fig2.toml`: the tuner's
/// built-in demonstration.
pub const PAPER_FIG2_SCENARIO: &str = include_str!("../scenarios/paper-fig2.toml");

/// A differential-drive robot's true pose: `x`, `y` (m) and `theta` (rad), world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiffDrive {
    /// x position (m).
    pub x: f64,
    /// y position (m).
    pub y: f64,
    /// Heading (rad), wrapped to (−π, π].
    pub theta: f64,
}

impl DiffDrive {
    /// A robot at `x`, `y` (m) facing `theta` (rad).
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// Moves for `dt_s` (s) with constant wheel speeds `left`, `right` (rad/s) on the Kobuki
    /// geometry. The motion is integrated exactly: an arc of a circle, or a straight line.
    pub fn advance(&mut self, left_rad_s: f64, right_rad_s: f64, dt_s: f64) {
        use kobuki::base::{WHEEL_RADIUS_M, WHEEL_SEPARATION_M};
        let (v, w) =
            kobuki::drive::twist(WHEEL_RADIUS_M, WHEEL_SEPARATION_M, left_rad_s, right_rad_s);
        self.advance_twist(v, w, dt_s);
    }

    /// Moves for `dt_s` (s) with constant `v` (m/s) and `omega` (rad/s), exactly.
    pub fn advance_twist(&mut self, v_m_s: f64, omega_rad_s: f64, dt_s: f64) {
        let dth = omega_rad_s * dt_s;
        let (s0, c0) = self.theta.sin_cos();
        if dth.abs() < 1e-9 {
            // Straight line, with the second-order term of the arc for continuity.
            let d = v_m_s * dt_s;
            self.x += d * (c0 - 0.5 * dth * s0);
            self.y += d * (s0 + 0.5 * dth * c0);
        } else {
            let r = v_m_s / omega_rad_s;
            let (s1, c1) = (self.theta + dth).sin_cos();
            self.x += r * (s1 - s0);
            self.y += r * (c0 - c1);
        }
        let t = self.theta + dth;
        self.theta = (t + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        if self.theta == -std::f64::consts::PI {
            self.theta = std::f64::consts::PI;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn full_circle_returns_to_start() {
        let mut r = DiffDrive::default();
        for _ in 0..100 {
            r.advance_twist(0.2, 2.0 * PI / 10.0, 0.1);
        }
        assert!(r.x.abs() < 1e-9 && r.y.abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn quarter_arc_lands_on_the_circle() {
        let mut r = DiffDrive::default();
        r.advance_twist(1.0, 1.0, PI / 2.0); // radius 1, a quarter turn
        assert!((r.x - 1.0).abs() < 1e-12 && (r.y - 1.0).abs() < 1e-12);
        assert!((r.theta - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn wheel_speeds_map_to_forward_motion() {
        let mut r = DiffDrive::default();
        r.advance(10.0, 10.0, 1.0); // 0.35 m/s
        assert!((r.x - 0.35).abs() < 1e-12 && r.y.abs() < 1e-15);
    }
}
