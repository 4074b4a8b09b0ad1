//! Planar geometry: vectors, poses and angle wrapping (ROS REP 103: x forward, y left,
//! angles counter-clockwise positive).

use std::f64::consts::PI;
use std::ops::{Add, Mul, Neg, Sub};

/// A planar vector. Its unit depends on use: metres for positions, force units for fields.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// A vector from its components.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean norm.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Squared Euclidean norm.
    pub fn norm_squared(self) -> f64 {
        self.x * self.x + self.y * self.y
    }

    /// Direction angle, `atan2(y, x)`, in (−π, π] [rad].
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }

    /// True when both components are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, s: f64) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}

/// A planar pose: position [m] and heading `theta` [rad] in a world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose2 {
    /// x position [m].
    pub x: f64,
    /// y position [m].
    pub y: f64,
    /// Heading [rad], counter-clockwise from the x axis.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its components: `x`, `y` [m], `theta` [rad].
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The position part [m].
    pub fn position(self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// True when all three components are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// Maps a point given in this pose's frame into the parent frame.
    pub fn transform_point(self, p: Vec2) -> Vec2 {
        let (s, c) = self.theta.sin_cos();
        Vec2::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y)
    }

    /// Composes `self ∘ child`: the pose `child`, given in this pose's frame, in the parent frame.
    pub fn compose(self, child: Pose2) -> Pose2 {
        let p = self.transform_point(child.position());
        Pose2::new(p.x, p.y, wrap_angle(self.theta + child.theta))
    }
}

/// Wraps an angle [rad] into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut w = a.rem_euclid(2.0 * PI); // [0, 2π)
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(2.5 * PI) - 0.5 * PI).abs() < 1e-12);
        assert!((wrap_angle(-2.5 * PI) + 0.5 * PI).abs() < 1e-12);
        for i in -100..100 {
            let w = wrap_angle(i as f64 * 0.37);
            assert!(w > -PI && w <= PI, "{w}");
        }
    }

    #[test]
    fn compose_applies_rotation_then_translation() {
        let base = Pose2::new(1.0, 2.0, PI / 2.0);
        let p = base.transform_point(Vec2::new(1.0, 0.0));
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12);
        let c = base.compose(Pose2::new(0.0, 1.0, PI / 2.0));
        assert!((c.x - 0.0).abs() < 1e-12 && (c.y - 2.0).abs() < 1e-12);
        assert!((c.theta - PI).abs() < 1e-12);
    }
}
