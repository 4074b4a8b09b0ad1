//! Planar geometry in nalgebra's types (ROS REP 103: x forward, y left, angles
//! counter-clockwise positive): positions are [`Point2`] (m), directions and forces
//! [`Vector2`], poses [`Pose2`], an [`Isometry2`]: a translation (m) and a rotation, read as
//! the heading θ (rad) in (−π, π].

pub use nalgebra::{Isometry2, Point2, UnitComplex, Vector2};

/// A pose in the plane: nalgebra's isometry (translation x, y (m); rotation θ (rad)).
pub type Pose2 = Isometry2<f64>;

/// The pose at x, y (m) with heading θ (rad).
pub fn pose2(x: f64, y: f64, theta: f64) -> Pose2 {
    Isometry2::new(Vector2::new(x, y), theta)
}

/// The pose at x, y (m) whose rotation is the unit complex number re + i·im, as FMU states
/// store poses, so that they read back bit for bit; `None` when re + i·im is not of unit
/// length (to 1e-9), NaN included.
pub fn pose_from_complex(x: f64, y: f64, re: f64, im: f64) -> Option<Pose2> {
    let unit = (re * re + im * im - 1.0).abs() <= 1e-9;
    if !unit {
        return None; // not a rotation (NaN included)
    }
    let rotation = UnitComplex::new_unchecked(nalgebra::Complex::new(re, im));
    Some(Isometry2::from_parts(Vector2::new(x, y).into(), rotation))
}

/// What the navigator reads of a pose.
pub trait Planar {
    /// x position (m).
    fn x(&self) -> f64;
    /// y position (m).
    fn y(&self) -> f64;
    /// Heading (rad), in (−π, π].
    fn theta(&self) -> f64;
    /// The position (m).
    fn position(&self) -> Point2<f64>;
    /// True when translation and rotation are finite.
    fn is_finite(&self) -> bool;
    /// (sin θ, cos θ), as the rotation stores them: no trigonometry.
    fn heading_sin_cos(&self) -> (f64, f64);
}

impl Planar for Pose2 {
    fn x(&self) -> f64 {
        self.translation.x
    }

    fn y(&self) -> f64 {
        self.translation.y
    }

    fn theta(&self) -> f64 {
        wrap_angle(self.rotation.angle())
    }

    fn position(&self) -> Point2<f64> {
        Point2::new(self.translation.x, self.translation.y)
    }

    fn heading_sin_cos(&self) -> (f64, f64) {
        let c = self.rotation.complex();
        (c.im, c.re)
    }

    fn is_finite(&self) -> bool {
        let c = self.rotation.complex();
        self.translation.x.is_finite()
            && self.translation.y.is_finite()
            && c.re.is_finite()
            && c.im.is_finite()
    }
}

/// Direction angle of a vector, atan2(y, x), in (−π, π] (rad).
pub fn direction(v: Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
}

/// True when both components are finite.
pub fn finite(v: Vector2<f64>) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

/// Wraps an angle (rad) into (−π, π]: the robot crate's [`kobuki::angle::wrap`].
pub use kobuki::angle::wrap as wrap_angle;

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn poses_compose_rotation_then_translation() {
        let base = pose2(1.0, 2.0, PI / 2.0);
        let p = base * Point2::new(1.0, 0.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12);
        let c = base * pose2(0.0, 1.0, PI / 2.0);
        assert!((c.x() - 0.0).abs() < 1e-12 && (c.y() - 2.0).abs() < 1e-12);
        assert!((c.theta() - PI).abs() < 1e-12);
        assert_eq!(pose2(0.0, 0.0, -PI).theta(), PI, "(−π, π]");
        assert!(!pose2(0.0, 0.0, f64::INFINITY).is_finite());
        assert_eq!(direction(Vector2::new(0.0, 2.0)), PI / 2.0);
    }
}
