//! The tuning cost: one number per scenario run, and their aggregate over a scenario set.
//!
//! # Per scenario
//! With t_opt the optimal time (the BARN reference path, or the straight line from start to
//! goal, at the Kobuki's `limit.v_max` = 0.7 m/s), the run's cost is the weighted sum
//!
//! | term | value | weight |
//! |---|---|---|
//! | failure | 1 when the run did not succeed (collision, timeout, stuck or diverged), else 0 | 10 |
//! | collision | 1 on a collision (on top of the failure) | 10 |
//! | time | t_end / t_opt, at most 10 | 1 |
//! | closeness | time with less than `close_m` (0.1 m) between body and obstacle, / t_opt, at most 10 | 2 |
//! | smoothness | mean \|dv/dt\| / 0.5 m/s² + mean \|dω/dt\| / 3.5 rad/s², at most 10 | 0.5 |
//! | pose error | final position error / tolerance + final heading error / 0.1 rad, each at most 5 | 0.2 |
//!
//! A non-finite term (a diverged run) takes its cap, so the cost is always finite.
//!
//! # Over a set
//! J = mean(c) + 0.25·max(c): one bad scenario cannot hide behind many good ones. The sum
//! runs in scenario order, so J does not depend on the thread count.

use models::scenario::Scenario;

use crate::metrics::Metrics;
use crate::sim::{End, Trajectory};

/// Speed of the optimal time t_opt [m/s] (the Kobuki's `limit.v_max`).
pub const OPTIMAL_SPEED_M_S: f64 = 0.7;
/// Body–obstacle distance below which time counts as "close" [m].
pub const CLOSE_M: f64 = 0.1;
/// Weight of the worst scenario in the set's cost.
pub const WORST_WEIGHT: f64 = 0.25;

/// The terms of one run's cost (module docs), before weighting.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Terms {
    /// 1 on failure.
    pub failure: f64,
    /// 1 on collision.
    pub collision: f64,
    /// t_end / t_opt.
    pub time: f64,
    /// Close time / t_opt.
    pub closeness: f64,
    /// Normalised mean accelerations.
    pub smoothness: f64,
    /// Normalised final pose error.
    pub pose_error: f64,
}

impl Terms {
    /// The weighted sum.
    pub fn cost(&self) -> f64 {
        10.0 * self.failure
            + 10.0 * self.collision
            + self.time
            + 2.0 * self.closeness
            + 0.5 * self.smoothness
            + 0.2 * self.pose_error
    }
}

/// t_opt of a scenario [s].
pub fn optimal_time_s(s: &Scenario) -> f64 {
    let length = match s.barn {
        Some(b) => b.path_length_m,
        None => (s.goal.0 - s.start.0).hypot(s.goal.1 - s.start.1),
    };
    (length / OPTIMAL_SPEED_M_S).max(s.control_period_s)
}

fn capped(v: f64, cap: f64) -> f64 {
    if v.is_finite() {
        v.clamp(0.0, cap)
    } else {
        cap
    }
}

/// The cost terms of one run.
pub fn terms(s: &Scenario, traj: &Trajectory, m: &Metrics) -> Terms {
    let t_opt = optimal_time_s(s);
    let close_s = traj
        .samples
        .iter()
        .filter(|x| x.clearance_m.is_nan() || x.clearance_m < CLOSE_M)
        .count() as f64
        * s.control_period_s;
    let heading_tol = s.success.heading_tolerance_rad.unwrap_or(0.1);
    Terms {
        failure: f64::from(u8::from(!m.success || traj.end == End::Diverged)),
        collision: f64::from(u8::from(m.collision)),
        time: capped(m.time_s / t_opt, 10.0),
        closeness: capped(close_s / t_opt, 10.0),
        smoothness: capped(
            m.mean_abs_accel_m_s2 / 0.5 + m.mean_abs_angular_accel_rad_s2 / 3.5,
            10.0,
        ),
        pose_error: capped(
            m.final_position_error_m / s.success.position_tolerance_m,
            5.0,
        ) + capped(m.final_heading_error_rad / heading_tol, 5.0),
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
}
