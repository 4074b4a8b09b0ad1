//! The polar-coordinate feedback law, eqs. 1–5.
//!
//! * ρ = √((x_d − x)² + (y_d − y)²)
//! * α = atan2(y_d − y, x_d − x) − θ
//! * β = −atan2(y_d − y, x_d − x) + θ_d
//! * v = kρ·ρ, ω = kα·α + kβ·β
//!
//! α and β are wrapped to (−π, π].
//!
//! **Targets behind the robot.** The paper uses the law for α ≤ π/2 (target in front). When
//! |α| > π/2 the robot turns in place toward the target: v = 0, ω = kα·α. It never reverses,
//! so it never changes driving direction.

use std::f64::consts::FRAC_PI_2;

use crate::geometry::{Planar, Pose2, wrap_angle};
use crate::params::Gains;

/// Polar coordinates of a target relative to the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Polar {
    /// Distance to the target (m), eq. 1.
    pub rho_m: f64,
    /// Bearing of the target relative to the heading (rad), eq. 2.
    pub alpha_rad: f64,
    /// Minus the bearing plus the target heading (rad), eq. 3.
    pub beta_rad: f64,
}

/// A body twist command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Linear speed, forward positive (m/s).
    pub v_m_s: f64,
    /// Angular speed, counter-clockwise positive (rad/s).
    pub omega_rad_s: f64,
}

impl Twist {
    /// Standing still.
    pub const ZERO: Twist = Twist {
        v_m_s: 0.0,
        omega_rad_s: 0.0,
    };

    /// A twist from `v` (m/s) and `ω` (rad/s).
    pub const fn new(v_m_s: f64, omega_rad_s: f64) -> Self {
        Self { v_m_s, omega_rad_s }
    }
}

/// Eqs. 1–3 for the robot `pose` and the `target` pose.
pub fn polar_coordinates(pose: Pose2, target: Pose2) -> Polar {
    let dx = target.x() - pose.x();
    let dy = target.y() - pose.y();
    let bearing = dy.atan2(dx);
    Polar {
        rho_m: dx.hypot(dy),
        alpha_rad: wrap_angle(bearing - pose.theta()),
        beta_rad: wrap_angle(target.theta() - bearing),
    }
}

/// Eqs. 4–5, with the rule for targets behind the robot (module docs).
pub fn polar_law(gains: &Gains, p: Polar) -> Twist {
    if p.alpha_rad.abs() > FRAC_PI_2 {
        return Twist::new(0.0, gains.k_alpha * p.alpha_rad);
    }
    Twist::new(
        gains.k_rho * p.rho_m,
        gains.k_alpha * p.alpha_rad + gains.k_beta * p.beta_rad,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose2;
    use std::f64::consts::PI;

    #[test]
    fn paper_fig2_start_values() {
        // From (0, 0, 0) to (3, 3, 90°): ρ = 3√2, α = 45°, β = 45°.
        let p = polar_coordinates(Pose2::default(), pose2(3.0, 3.0, PI / 2.0));
        assert!((p.rho_m - 18f64.sqrt()).abs() < 1e-12);
        assert!((p.alpha_rad - PI / 4.0).abs() < 1e-12);
        assert!((p.beta_rad - PI / 4.0).abs() < 1e-12);
        let g = Gains::default();
        let t = polar_law(&g, p);
        assert!((t.v_m_s - 0.5 * 18f64.sqrt()).abs() < 1e-12);
        assert!((t.omega_rad_s - (1.5 - 0.3) * PI / 4.0).abs() < 1e-12);
    }

    #[test]
    fn angles_are_wrapped() {
        let p = polar_coordinates(pose2(0.0, 0.0, 3.0), pose2(-1.0, -0.1, -3.0));
        assert!(p.alpha_rad > -PI && p.alpha_rad <= PI);
        assert!(p.beta_rad > -PI && p.beta_rad <= PI);
        assert!(p.alpha_rad.abs() < 0.3);
    }

    #[test]
    fn target_behind_turns_in_place() {
        let p = polar_coordinates(Pose2::default(), pose2(-2.0, 0.1, 0.0));
        let t = polar_law(&Gains::default(), p);
        assert_eq!(t.v_m_s, 0.0);
        assert!(t.omega_rad_s > 0.0);
    }
}
