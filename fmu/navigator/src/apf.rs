//! The artificial potential field, eqs. 6–9.
//!
//! * Attractive, eqs. 6–7: U_att = ½ζ·d²(q, q_goal), so −∇U_att = ζ·(q_goal − q).
//! * Repulsive, eqs. 8–9: U_rep = ½η(1/D − 1/Q*)² for D ≤ Q*, 0 beyond, with D the distance
//!   from the base origin to an obstacle. −∇U_rep = η(1/D − 1/Q*)/D² · (q − o)/D, pointing
//!   away from the obstacle. It is summed over the obstacle clusters of the scan.
//! * Ge & Cui (2000) variant: U_rep = ½η(1/D − 1/Q*)²·ρ_gⁿ, with ρ_g the goal distance. Its
//!   negative gradient has a component away from the obstacle, η(1/D − 1/Q*)ρ_gⁿ/D², and one
//!   toward the goal, (n/2)η(1/D − 1/Q*)²ρ_gⁿ⁻¹, so the field vanishes at the goal.

use crate::geometry::{Planar, Point2, Pose2, Vector2};
use crate::params::{Gains, Repulsion};
use crate::scan::Obstacle;

/// The field at the robot's position, world frame. Forces have the unit of ζ·m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Field {
    /// −∇U_att.
    pub attractive: Vector2<f64>,
    /// −∇U_rep, summed over obstacles.
    pub repulsive: Vector2<f64>,
}

impl Field {
    /// The total force −∇U_att − ∇U_rep.
    pub fn total(&self) -> Vector2<f64> {
        self.attractive + self.repulsive
    }
}

/// −∇U_att = ζ·(q_goal − q), eq. 7.
pub fn attractive(zeta: f64, q: Point2<f64>, goal: Point2<f64>) -> Vector2<f64> {
    (goal - q) * zeta
}

/// −∇U_rep of one obstacle point `o`, eq. 9. Zero beyond Q* and at D = 0.
pub fn repulsive(eta: f64, q_star_m: f64, q: Point2<f64>, o: Point2<f64>) -> Vector2<f64> {
    let away = q - o;
    let d = away.norm();
    if d > q_star_m || d <= 0.0 {
        return Vector2::zeros();
    }
    let magnitude = eta * (1.0 / d - 1.0 / q_star_m) / (d * d);
    away * (magnitude / d)
}

/// −∇U_rep of one obstacle point with the Ge–Cui goal-distance scaling (module docs).
pub fn repulsive_ge_cui(
    eta: f64,
    q_star_m: f64,
    n: f64,
    q: Point2<f64>,
    o: Point2<f64>,
    goal: Point2<f64>,
) -> Vector2<f64> {
    let away = q - o;
    let d = away.norm();
    if d > q_star_m || d <= 0.0 {
        return Vector2::zeros();
    }
    let to_goal = goal - q;
    let rho_g = to_goal.norm();
    let k = 1.0 / d - 1.0 / q_star_m;
    let f1 = away * (eta * k * rho_g.powf(n) / (d * d * d));
    if rho_g <= 0.0 {
        return f1;
    }
    let f2 = to_goal * (0.5 * n * eta * k * k * rho_g.powf(n - 1.0) / rho_g);
    f1 + f2
}

/// The whole field at `q` for a goal and a set of obstacles.
pub fn field(
    gains: &Gains,
    repulsion: Repulsion,
    n: f64,
    q: Point2<f64>,
    goal: Pose2,
    obstacles: &[Obstacle],
) -> Field {
    let g = goal.position();
    let repulsive = obstacles
        .iter()
        .filter(|o| o.distance_m <= gains.q_star_m)
        .fold(Vector2::zeros(), |acc, o| {
            acc + match repulsion {
                Repulsion::Classic => repulsive(gains.eta, gains.q_star_m, q, o.point),
                Repulsion::GeCui => repulsive_ge_cui(gains.eta, gains.q_star_m, n, q, o.point, g),
            }
        });
    Field {
        attractive: attractive(gains.zeta, q, g),
        repulsive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central-difference gradient of a scalar potential.
    fn grad(u: impl Fn(Point2<f64>) -> f64, q: Point2<f64>) -> Vector2<f64> {
        let h = 1e-6;
        Vector2::new(
            (u(q + Vector2::new(h, 0.0)) - u(q - Vector2::new(h, 0.0))) / (2.0 * h),
            (u(q + Vector2::new(0.0, h)) - u(q - Vector2::new(0.0, h))) / (2.0 * h),
        )
    }

    #[test]
    fn forces_are_negative_gradients_of_the_potentials() {
        let (zeta, eta, qs, n) = (0.7, 0.9, 1.2, 2.0);
        let goal = Point2::new(3.0, -1.0);
        let o = Point2::new(0.5, 0.2);
        let q = Point2::new(0.1, -0.4);
        let u_att = |q: Point2<f64>| 0.5 * zeta * (q - goal).norm_squared();
        let u_rep = |q: Point2<f64>| {
            let d = (q - o).norm();
            if d <= qs {
                0.5 * eta * (1.0 / d - 1.0 / qs).powi(2)
            } else {
                0.0
            }
        };
        let u_gc = |q: Point2<f64>| u_rep(q) * (q - goal).norm().powf(n);
        for (f, u) in [
            (
                attractive(zeta, q, goal),
                &u_att as &dyn Fn(Point2<f64>) -> f64,
            ),
            (repulsive(eta, qs, q, o), &u_rep),
            (repulsive_ge_cui(eta, qs, n, q, o, goal), &u_gc),
        ] {
            let g = grad(u, q);
            assert!(
                (f.x + g.x).abs() < 1e-5 && (f.y + g.y).abs() < 1e-5,
                "{f:?} vs {g:?}"
            );
        }
    }

    #[test]
    fn repulsion_vanishes_beyond_q_star_and_points_away() {
        assert_eq!(
            repulsive(1.0, 1.0, Point2::origin(), Point2::new(1.01, 0.0)),
            Vector2::zeros()
        );
        let f = repulsive(1.0, 1.0, Point2::origin(), Point2::new(0.5, 0.0));
        assert!(f.x < 0.0 && f.y == 0.0);
        // η(1/D − 1/Q*)/D² = (2 − 1)/0.25 = 4.
        assert!((f.x + 4.0).abs() < 1e-12);
    }

    #[test]
    fn ge_cui_repulsion_vanishes_at_the_goal() {
        let o = Point2::new(0.3, 0.0);
        assert_eq!(
            repulsive_ge_cui(1.0, 1.0, 2.0, Point2::origin(), o, Point2::origin()),
            Vector2::zeros()
        );
    }
}
