//! The tuning cost: one number per scenario run, and their aggregate over a scenario set.
//!
//! # Per scenario
//! With t_opt the optimal time (the BARN reference path, or the straight line from start to
//! goal, at the navigator's default `limit.v_max`, 0.7 m/s), the run's cost is the weighted
//! sum
//!
//! | term | value | weight |
//! |---|---|---|
//! | failure | 1 when the run did not succeed (collision, timeout, stuck or diverged), else 0 | [`W_FAILURE`] = 10 |
//! | collision | 1 on a collision (on top of the failure) | [`W_COLLISION`] = 10 |
//! | time | t_end / t_opt, at most [`CAP`] | [`W_TIME`] = 1 |
//! | closeness | time with less than [`CLOSE_M`] (0.1 m) between body and obstacle, / t_opt, at most [`CAP`] | [`W_CLOSENESS`] = 2 |
//! | near miss | (F − the run's smallest body–obstacle distance) / F with F the clearance floor (`--clearance-floor`, default [`CLEARANCE_FLOOR_M`], 0.05 m), within [0, 1] | [`W_NEAR_MISS`] = 10 |
//! | smoothness | mean \|dv/dt\| / `limit.accel` + mean \|dω/dt\| / `limit.alpha` (the defaults, 0.5 m/s² and 3.5 rad/s²), at most [`CAP`] | [`W_SMOOTHNESS`] = 0.5 |
//! | pose error | final position error / tolerance + final heading error / tolerance (0.1 rad without one), each at most [`POSE_CAP`] | [`W_POSE_ERROR`] = 0.2 |
//!
//! A non-finite term (a diverged run) takes its cap, so the cost is always finite.
//!
//! The near-miss term is there because collisions are rare events: a few seeds per
//! scenario seldom show one, so gains that graze obstacles look as good as gains that keep
//! clear, until a seed the tuner never saw collides. Grazing costs as a failure does, and
//! the closer the graze the more, so the search keeps a margin it can see.
//!
//! # Over a set
//! J = mean(c) + 0.25·max(c): one bad scenario cannot hide behind many good ones. The sum
//! runs in scenario order, so J does not depend on the thread count.

use models::scenario::Scenario;

use navigator::params::Limits;

use crate::metrics::Metrics;
use crate::sim::{End, Trajectory};

/// Body–obstacle distance below which time counts as "close" (m).
pub const CLOSE_M: f64 = 0.1;
/// Weight of the worst scenario in the set's cost.
pub const WORST_WEIGHT: f64 = 0.25;
/// Weight of a failed run (collision, timeout, stuck or diverged).
pub const W_FAILURE: f64 = 10.0;
/// Weight of a collision, on top of the failure.
pub const W_COLLISION: f64 = 10.0;
/// Weight of t_end / t_opt.
pub const W_TIME: f64 = 1.0;
/// Weight of the close time / t_opt.
pub const W_CLOSENESS: f64 = 2.0;
/// The default clearance floor: the body–obstacle distance below which a run's closest
/// approach costs, and the run counts as a near collision (m).
pub const CLEARANCE_FLOOR_M: f64 = 0.05;
/// Weight of the near miss (a touch costs as much as a failure).
pub const W_NEAR_MISS: f64 = 10.0;
/// Weight of the normalised mean accelerations.
pub const W_SMOOTHNESS: f64 = 0.5;
/// Weight of the normalised final pose error.
pub const W_POSE_ERROR: f64 = 0.2;
/// Cap of the time, closeness and smoothness terms.
pub const CAP: f64 = 10.0;
/// Cap of each half of the pose-error term.
pub const POSE_CAP: f64 = 5.0;
/// Heading tolerance of the pose-error term when the scenario gives none (rad).
pub const HEADING_TOLERANCE_RAD: f64 = 0.1;

/// Speed of the optimal time t_opt (m/s): the navigator's default `limit.v_max`.
pub fn optimal_speed_m_s() -> f64 {
    Limits::default().v_max_m_s
}

/// The terms of one run's cost (module docs), before weighting.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Terms {
    /// 1 on failure.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub failure: f64,
    /// 1 on collision.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub collision: f64,
    /// t_end / t_opt.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub time: f64,
    /// Close time / t_opt.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub closeness: f64,
    /// How far inside the clearance floor the closest approach came, in [0, 1].
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub near_miss: f64,
    /// Normalised mean accelerations.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub smoothness: f64,
    /// Normalised final pose error.
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub pose_error: f64,
}

impl Terms {
    /// The weighted sum.
    pub fn cost(&self) -> f64 {
        W_FAILURE * self.failure
            + W_COLLISION * self.collision
            + W_TIME * self.time
            + W_CLOSENESS * self.closeness
            + W_NEAR_MISS * self.near_miss
            + W_SMOOTHNESS * self.smoothness
            + W_POSE_ERROR * self.pose_error
    }
}

/// t_opt of a scenario (s).
pub fn optimal_time_s(s: &Scenario) -> f64 {
    let length = match s.barn {
        Some(b) => b.path_length_m,
        None => (s.goal.0 - s.start.0).hypot(s.goal.1 - s.start.1),
    };
    (length / optimal_speed_m_s()).max(s.control_period_s)
}

fn capped(v: f64, cap: f64) -> f64 {
    if v.is_finite() {
        v.clamp(0.0, cap)
    } else {
        cap
    }
}

/// The near-miss term of a run whose body came within `min_clearance_m` of an obstacle
/// (+∞ in a world without one: no near miss; NaN, a diverged run: the cap), for the
/// clearance floor `floor_m` (> 0).
fn near_miss(min_clearance_m: f64, floor_m: f64) -> f64 {
    if min_clearance_m == f64::INFINITY {
        return 0.0;
    }
    capped((floor_m - min_clearance_m) / floor_m, 1.0)
}

/// The cost terms of one run, with the clearance floor `floor_m` (m) (> 0).
pub fn terms(s: &Scenario, traj: &Trajectory, m: &Metrics, floor_m: f64) -> Terms {
    let t_opt = optimal_time_s(s);
    let close_s = traj
        .samples
        .iter()
        .filter(|x| x.clearance_m.is_nan() || x.clearance_m < CLOSE_M)
        .count() as f64
        * s.control_period_s;
    let heading_tol = s
        .success
        .heading_tolerance_rad
        .unwrap_or(HEADING_TOLERANCE_RAD);
    let limits = Limits::default();
    Terms {
        failure: f64::from(u8::from(!m.success || traj.end == End::Diverged)),
        collision: f64::from(u8::from(m.collision)),
        time: capped(m.time_s / t_opt, CAP),
        closeness: capped(close_s / t_opt, CAP),
        near_miss: near_miss(m.min_clearance_m, floor_m),
        smoothness: capped(
            m.mean_abs_accel_m_s2 / limits.accel_m_s2
                + m.mean_abs_angular_accel_rad_s2 / limits.alpha_rad_s2,
            CAP,
        ),
        pose_error: capped(
            m.final_position_error_m / s.success.position_tolerance_m,
            POSE_CAP,
        ) + capped(m.final_heading_error_rad / heading_tol, POSE_CAP),
    }
}

/// The set's cost J from per-scenario costs (module docs); +∞ for an empty set.
pub fn aggregate(costs: &[f64]) -> f64 {
    if costs.is_empty() {
        return f64::INFINITY;
    }
    let mean = costs.iter().sum::<f64>() / costs.len() as f64;
    let worst = costs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    mean + WORST_WEIGHT * worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_scenario_counts_on_its_own() {
        let good = vec![1.0; 19];
        let mut one_bad = good.clone();
        one_bad.push(21.0);
        let mut all_fine = good.clone();
        all_fine.push(1.0);
        assert!((aggregate(&all_fine) - 1.25).abs() < 1e-12);
        // The bad scenario adds 1.0 through the mean and 5.0 through the max.
        assert!((aggregate(&one_bad) - (2.0 + 0.25 * 21.0)).abs() < 1e-12);
        assert_eq!(aggregate(&[]), f64::INFINITY);
        assert_eq!(capped(f64::NAN, 10.0), 10.0);
    }

    #[test]
    fn a_graze_costs_up_to_a_failure() {
        let f = CLEARANCE_FLOOR_M;
        assert_eq!(near_miss(0.2, f), 0.0);
        assert_eq!(near_miss(f, f), 0.0);
        assert!((near_miss(0.5 * f, f) - 0.5).abs() < 1e-12);
        assert_eq!(near_miss(0.0, f), 1.0);
        assert_eq!(near_miss(-0.01, f), 1.0);
        assert_eq!(near_miss(f64::INFINITY, f), 0.0, "no obstacle in the world");
        // A higher floor charges a clearance the default lets pass.
        assert_eq!(near_miss(0.08, f), 0.0);
        assert!((near_miss(0.08, 0.1) - 0.2).abs() < 1e-12);
        assert_eq!(near_miss(f64::NAN, f), 1.0, "a diverged run");
        assert_eq!(W_NEAR_MISS, W_FAILURE);
    }
}
