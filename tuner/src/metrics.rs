//! What a run achieved, as numbers users compare.

use kobuki::angle::wrap;
use models::scenario::Scenario;
use serde::{Deserialize, Serialize};

use crate::sim::{End, Trajectory};

/// The metrics of one run (all in SI units, named with them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// Reached the goal by the success rule, without collision, within the time limit.
    pub success: bool,
    /// Touched an obstacle.
    pub collision: bool,
    /// How the run ended.
    pub end: End,
    /// Time of the end of the run (s).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub time_s: f64,
    /// Length of the true path (m).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub path_length_m: f64,
    /// Smallest distance from the robot's edge to an obstacle (m) (inf without obstacles).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub min_clearance_m: f64,
    /// Final distance to the goal position (m).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub final_position_error_m: f64,
    /// Final |heading error| (rad).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub final_heading_error_rad: f64,
    /// Mean |Δv|/Δt over the run (m/s²).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub mean_abs_accel_m_s2: f64,
    /// Mean |Δω|/Δt over the run (rad/s²).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub mean_abs_angular_accel_rad_s2: f64,
    /// Time with status 2 (stuck) (s).
    #[serde(deserialize_with = "crate::batch::nan_if_null")]
    pub stuck_time_s: f64,
    /// The navigator's last status code.
    pub final_status: i32,
    /// BARN score, success · t_opt / clip(t, 2·t_opt, 8·t_opt), for BARN runs.
    pub barn_score: Option<f64>,
}

impl Metrics {
    /// The metrics of a run that produced no trajectory (its controller failed at once):
    /// a failure at t = 0 with the whole distance to go.
    pub fn failed(scenario: &Scenario) -> Self {
        let (s, g) = (scenario.start, scenario.goal);
        Self {
            scenario: scenario.name.clone(),
            success: false,
            collision: false,
            end: End::Diverged,
            time_s: scenario.time_limit_s,
            path_length_m: 0.0,
            min_clearance_m: f64::NAN,
            final_position_error_m: (s.0 - g.0).hypot(s.1 - g.1),
            final_heading_error_rad: wrap(s.2 - g.2).abs(),
            mean_abs_accel_m_s2: 0.0,
            mean_abs_angular_accel_rad_s2: 0.0,
            stuck_time_s: 0.0,
            final_status: -1,
            barn_score: scenario.barn.map(|_| 0.0),
        }
    }

    /// The metrics of `traj` on `scenario`.
    pub fn of(scenario: &Scenario, traj: &Trajectory) -> Self {
        let s = &traj.samples;
        let last = s.last().expect("a run has at least one sample");
        let path_length_m = s
            .windows(2)
            .map(|w| (w[1].pose.0 - w[0].pose.0).hypot(w[1].pose.1 - w[0].pose.1))
            .sum();
        let min_clearance_m = s
            .iter()
            .map(|x| x.clearance_m)
            .fold(f64::INFINITY, f64::min);
        let dt = scenario.control_period_s;
        let n = (s.len().max(2) - 1) as f64;
        let mean_abs_accel_m_s2 = s
            .windows(2)
            .map(|w| (w[1].control.v_m_s - w[0].control.v_m_s).abs() / dt)
            .sum::<f64>()
            / n;
        let mean_abs_angular_accel_rad_s2 = s
            .windows(2)
            .map(|w| (w[1].control.omega_rad_s - w[0].control.omega_rad_s).abs() / dt)
            .sum::<f64>()
            / n;
        let success = traj.end == End::Reached;
        let collision = traj.end == End::Collision;
        let barn_score = scenario.barn.map(|b| {
            let t_opt = b.path_length_m / b.reference_speed_m_s;
            if success {
                t_opt / last.t_s.clamp(2.0 * t_opt, 8.0 * t_opt)
            } else {
                0.0
            }
        });
        Self {
            scenario: scenario.name.clone(),
            success,
            collision,
            end: traj.end,
            time_s: last.t_s,
            path_length_m,
            min_clearance_m,
            final_position_error_m: (last.pose.0 - scenario.goal.0)
                .hypot(last.pose.1 - scenario.goal.1),
            final_heading_error_rad: wrap(last.pose.2 - scenario.goal.2).abs(),
            mean_abs_accel_m_s2,
            mean_abs_angular_accel_rad_s2,
            stuck_time_s: s.iter().filter(|x| x.control.status == 2).count() as f64 * dt,
            final_status: last.control.status,
            barn_score,
        }
    }
}

/// The trajectory as CSV, one row per control period.
pub fn trajectory_csv(traj: &Trajectory) -> String {
    let mut out = String::from(
        "t_s,x_m,y_m,theta_rad,odom_x_m,odom_y_m,odom_theta_rad,v_m_s,omega_rad_s,wheel_left_rad_s,wheel_right_rad_s,mid_x_m,mid_y_m,mid_theta_rad,force_x,force_y,status,clearance_m\n",
    );
    for s in &traj.samples {
        let c = &s.control;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            s.t_s,
            s.pose.0,
            s.pose.1,
            s.pose.2,
            s.odom.0,
            s.odom.1,
            s.odom.2,
            c.v_m_s,
            c.omega_rad_s,
            c.wheel_left_rad_s,
            c.wheel_right_rad_s,
            c.mid.0,
            c.mid.1,
            c.mid.2,
            c.force.0,
            c.force.1,
            c.status,
            s.clearance_m
        ));
    }
    out
}
