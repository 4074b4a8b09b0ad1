//! Navigator parameters, their defaults, and their validation.
//!
//! Every field carries its unit. The [`table`] lists every parameter once, by its FMU name,
//! with its unit, range and accessor; [`Params::validate`] checks each value against the
//! table's range and the polar law's stability conditions, and names the offending
//! parameter by its FMU variable name, so that the same message reaches an FMU user.

use std::f64::consts::PI;

use kobuki::{base, lidar};

pub mod table;

pub use table::{GAINS, Range, Spec, TABLE};

/// A rejected parameter: its FMU name, the value given, and the valid range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value} is invalid: valid range is {range}")]
pub struct ParamError {
    /// The FMU variable name, e.g. `k_rho`.
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The valid range, in words, e.g. `> 0`.
    pub range: String,
}

/// The six gains of the method: polar law (eqs. 4–5) and potential field (eqs. 6–9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// kρ (1/s): linear speed per metre of distance to the target, eq. 4.
    pub k_rho: f64,
    /// kα (1/s): angular speed per radian of bearing error, eq. 5.
    pub k_alpha: f64,
    /// kβ (1/s): angular speed per radian of final-heading error, eq. 5 (negative).
    pub k_beta: f64,
    /// ζ (1): attractive gain, eq. 6; the attractive force is ζ·(q_goal − q) (m).
    pub zeta: f64,
    /// η (m³): repulsive gain, eq. 8; the repulsive force magnitude is η(1/D − 1/Q*)/D² (m).
    pub eta: f64,
    /// Q* (m): the repulsive field's range of influence, eq. 8.
    pub q_star_m: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self {
            k_rho: 0.5,
            k_alpha: 1.5,
            k_beta: -0.3,
            zeta: 0.5,
            eta: 0.5,
            q_star_m: 1.0,
        }
    }
}

/// Kobuki geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Wheel radius (m).
    pub wheel_radius_m: f64,
    /// Distance between the wheel contact points (m).
    pub wheel_separation_m: f64,
    /// Body radius (m), for safety margins.
    pub radius_m: f64,
    /// Time from a command to the wheels (s): the navigator plans from the pose predicted
    /// that far ahead along the command in flight. 0: no prediction.
    pub latency_s: f64,
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            wheel_radius_m: base::WHEEL_RADIUS_M,
            wheel_separation_m: base::WHEEL_SEPARATION_M,
            radius_m: base::BODY_RADIUS_M,
            latency_s: 0.0,
        }
    }
}

/// Speed and acceleration limits of the Kobuki base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Maximum |v| (m/s).
    pub v_max_m_s: f64,
    /// Maximum |ω| (rad/s).
    pub omega_max_rad_s: f64,
    /// Maximum |wheel angular speed| (rad/s).
    pub wheel_max_rad_s: f64,
    /// Maximum |dv/dt| (m/s²).
    pub accel_m_s2: f64,
    /// Maximum |dω/dt| (rad/s²).
    pub alpha_rad_s2: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            v_max_m_s: base::V_MAX_M_S,
            omega_max_rad_s: base::OMEGA_MAX_RAD_S,
            wheel_max_rad_s: base::WHEEL_MAX_RAD_S,
            accel_m_s2: base::ACCEL_M_S2,
            alpha_rad_s2: base::ALPHA_RAD_S2,
        }
    }
}

/// A frame's pose in the robot base frame: its position (m) and its heading as the unit
/// complex number cos + i·sin, the form a planar rotation keeps, so that a pose built from
/// it holds these very bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    /// x position (m).
    pub x_m: f64,
    /// y position (m).
    pub y_m: f64,
    /// cos of the heading.
    pub cos: f64,
    /// sin of the heading.
    pub sin: f64,
}

impl Mount {
    /// The pose at `x_m`, `y_m` (m) with heading `yaw_rad` (rad).
    pub fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        let mut m = Self {
            x_m,
            y_m,
            cos: 1.0,
            sin: 0.0,
        };
        m.set_yaw(yaw_rad);
        m
    }

    /// The heading (rad), in (−π, π].
    pub fn yaw(&self) -> f64 {
        kobuki::angle::wrap(self.sin.atan2(self.cos))
    }

    /// Turns the frame to the heading `yaw_rad` (rad).
    pub fn set_yaw(&mut self, yaw_rad: f64) {
        (self.sin, self.cos) = yaw_rad.sin_cos();
    }
}

impl Default for Mount {
    /// The base frame itself.
    fn default() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }
}

/// The lidar's beam layout and mount, in `sensor_msgs/LaserScan` terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lidar {
    /// Angle of beam 1 in the lidar frame (rad).
    pub angle_min_rad: f64,
    /// Angle between adjacent beams (rad).
    pub angle_increment_rad: f64,
    /// Ranges below this are no return (m).
    pub range_min_m: f64,
    /// Ranges above this are no return (m).
    pub range_max_m: f64,
    /// Pose of the lidar frame in the robot base frame (`lidar.mount.{x,y,yaw}`).
    pub mount: Mount,
    /// Two adjacent returns closer than this belong to one obstacle cluster (m).
    pub cluster_gap_m: f64,
    /// When true, a single beam without a return between two returns whose ranges differ by
    /// at most `cluster_gap_m` reads their mean in the obstacle extraction: a beam the sensor
    /// dropped does not split an obstacle. (The escape map takes it as no evidence.)
    pub bridge: bool,
}

impl Lidar {
    /// The RPLidar A2 layout with `beams` beams over 360°, starting at −π.
    pub fn with_beams(beams: usize) -> Self {
        Self {
            angle_min_rad: -PI,
            angle_increment_rad: 2.0 * PI / beams.max(1) as f64,
            range_min_m: lidar::RANGE_MIN_M,
            range_max_m: lidar::RANGE_MAX_M,
            mount: Mount::default(),
            cluster_gap_m: 0.2,
            bridge: true,
        }
    }
}

impl Default for Lidar {
    fn default() -> Self {
        Self::with_beams(DEFAULT_BEAMS)
    }
}

/// How the repulsive field is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Repulsion {
    /// The paper's eqs. 8–9.
    #[default]
    Classic,
    /// Ge & Cui (2000): the repulsive potential is scaled by ρ_g^n, the goal distance to the
    /// power n, so that it vanishes at the goal and a goal beside an obstacle stays reachable.
    GeCui,
}

/// Middle-goal, arrival and stuck-detection settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planner {
    /// Largest distance from the robot to a middle goal (m).
    pub step_max_m: f64,
    /// The Ge–Cui exponent n (1), used when `repulsion` is [`Repulsion::GeCui`].
    pub ge_cui_exponent: f64,
    /// The repulsive field variant.
    pub repulsion: Repulsion,
    /// Arrival: the position error came to or below this (m); the final rotation follows,
    /// while it stays within twice this.
    pub goal_tolerance_m: f64,
    /// Arrival: heading error at or below this (rad).
    pub goal_heading_tolerance_rad: f64,
    /// The final approach's braking, as a share of `limit.accel` (1): within the distance
    /// in which the robot can brake from `limit.v_max` at that deceleration, the command
    /// is slowed to at most √(2·goal_brake·limit.accel·d), d the distance to the goal, its
    /// turn rate in proportion, so that the robot stops at the goal instead of past it.
    /// 0: no braking.
    pub goal_brake: f64,
    /// Stuck: the best goal distance must shrink by `stuck_progress_m` within this time (s).
    pub stuck_window_s: f64,
    /// Stuck: the progress required within `stuck_window_s` (m).
    pub stuck_progress_m: f64,
}

impl Default for Planner {
    fn default() -> Self {
        Self {
            step_max_m: 0.6,
            ge_cui_exponent: 2.0,
            repulsion: Repulsion::Classic,
            goal_tolerance_m: 0.03,
            goal_heading_tolerance_rad: 0.05,
            goal_brake: 0.8,
            stuck_window_s: 10.0,
            stuck_progress_m: 0.1,
        }
    }
}

/// The local-minimum escape's settings (the navigator's `escape`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EscapeParams {
    /// Escape on; off reproduces the paper's plain method (`escape.enabled`).
    pub enabled: bool,
    /// A trap: no progress of `stuck.progress` toward the goal for this long (s).
    pub window_s: f64,
    /// While escaping, a passage is closed when the robot has neither moved nor turned its
    /// rim by `stuck.progress` for this long (s) (`escape.stall`).
    pub stall_s: f64,
    /// Map cell side (m).
    pub cell_m: f64,
    /// The map box around start and goal is grown by this on each side (m).
    pub margin_m: f64,
    /// Returns farther than this are not mapped (m).
    pub map_range_m: f64,
    /// A mapped beam takes evidence from the cells it crosses up to this far in front of its
    /// return (m); 0: beams only add evidence, and the map only grows (`escape.clear_depth`).
    pub clear_depth_m: f64,
    /// Clearance a planned path keeps from mapped returns (m).
    pub inflation_m: f64,
    /// Width of the costlier band beyond the inflation (m).
    pub band_m: f64,
    /// Back to the plain field once the goal distance is this far below the trap's best (m).
    pub leave_m: f64,
    /// Most time spent escaping for one goal before status 2 (s).
    pub budget_s: f64,
    /// Shortest time between two plans while the map grows (s).
    pub replan_s: f64,
}

impl Default for EscapeParams {
    fn default() -> Self {
        Self {
            enabled: true,
            window_s: 0.5,
            stall_s: 2.0,
            cell_m: 0.1,
            margin_m: 3.0,
            map_range_m: 4.0,
            clear_depth_m: lidar::RANGE_MAX_M,
            inflation_m: 0.2,
            band_m: 0.3,
            leave_m: 0.5,
            budget_s: 120.0,
            replan_s: 0.25,
        }
    }
}

/// The QP velocity filter's settings (the navigator's `filter`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterParams {
    /// Weight of (v − v_des)² (s²/m²).
    pub weight_v: f64,
    /// Weight of (ω − ω_des)² (s²/rad²).
    pub weight_omega: f64,
    /// Weight of the distance from the ray through u_des (keeps the curvature ω/v) (1).
    pub weight_curvature: f64,
    /// Safety rows (control barrier function) on.
    pub cbf: bool,
    /// CBF decay rate γ (1/s).
    pub cbf_gamma: f64,
    /// Look-ahead distance l of the safety point (m).
    pub lookahead_m: f64,
    /// Safety distance from the look-ahead point to an obstacle (m). The default, 0.30 m, is
    /// the body radius (0.178 m) plus the look-ahead (0.1 m) plus 2.2 cm: the body keeps at
    /// least that from every return, in any direction, and 0.105 m from a return beside it,
    /// also while a robot blocked ahead turns and its body swings toward an obstacle.
    pub d_safe_m: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        Self {
            weight_v: 1.0,
            weight_omega: 0.1,
            weight_curvature: 10.0,
            cbf: true,
            cbf_gamma: 2.0,
            lookahead_m: 0.1,
            d_safe_m: 0.30,
        }
    }
}

/// The beam count of the navigator's default lidar layout: the FMU's `lidar.range[1]` …
/// `lidar.range[360]`, one beam per degree from −π.
pub const DEFAULT_BEAMS: usize = 360;

/// Everything the navigator is configured with. The default is [`Params::with_beams`] of
/// [`DEFAULT_BEAMS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// The six gains.
    pub gains: Gains,
    /// Robot geometry.
    pub robot: Robot,
    /// Speed and acceleration limits.
    pub limits: Limits,
    /// Lidar layout.
    pub lidar: Lidar,
    /// Middle goal, arrival and stuck detection.
    pub planner: Planner,
    /// When false, the polar command goes to the wheels unlimited.
    pub filter_enabled: bool,
    /// The QP filter's settings.
    pub filter: FilterParams,
    /// The local-minimum escape.
    pub escape: EscapeParams,
}

impl Default for Params {
    fn default() -> Self {
        Self::with_beams(DEFAULT_BEAMS)
    }
}

impl Params {
    /// The defaults for a lidar with `beams` beams: the velocity filter on, every other
    /// part at its own default.
    pub fn with_beams(beams: usize) -> Self {
        Self {
            gains: Gains::default(),
            robot: Robot::default(),
            limits: Limits::default(),
            lidar: Lidar::with_beams(beams),
            planner: Planner::default(),
            filter_enabled: true,
            filter: FilterParams::default(),
            escape: EscapeParams::default(),
        }
    }

    /// Checks every value against its range in the [`TABLE`], then the rules between
    /// parameters: the polar law's stability conditions (Siegwart: kρ > 0, kβ < 0,
    /// kα − kρ > 0), `lidar.range_max` above `lidar.range_min`, and a non-zero filter weight.
    /// The first violation is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        for row in TABLE {
            if let table::Access::Real { range, get, .. } = row.access {
                let value = get(self);
                if !range.accepts(value) {
                    return Err(ParamError {
                        name: row.name,
                        value,
                        range: range.describe(),
                    });
                }
            }
        }
        let g = &self.gains;
        check(
            "k_alpha",
            g.k_alpha,
            "> k_rho (stability: k_alpha - k_rho > 0)",
            g.k_alpha > g.k_rho,
        )?;
        let s = &self.lidar;
        check(
            "lidar.range_max",
            s.range_max_m,
            "> lidar.range_min",
            s.range_max_m > s.range_min_m,
        )?;
        let f = &self.filter;
        check(
            "filter.weight_v",
            f.weight_v,
            "> 0 or filter.weight_omega > 0",
            f.weight_v > 0.0 || f.weight_omega > 0.0,
        )
    }

    /// Sets one parameter by its FMU name (Booleans and `apf.repulsion` as numbers: 0 or 1).
    /// Values are checked by [`Params::validate`], not here.
    pub fn set_by_name(&mut self, name: &str, v: f64) -> Result<(), UnknownParameter> {
        let row = table::spec(name).ok_or_else(|| UnknownParameter(name.to_string()))?;
        row.set_value(self, v);
        Ok(())
    }
}

/// An unknown parameter name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("unknown navigator parameter `{0}`")]
pub struct UnknownParameter(pub String);

/// Fails with a [`ParamError`] unless `ok` (a rule between parameters).
fn check(name: &'static str, value: f64, range: &str, ok: bool) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            range: range.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_default_beam_count_with_the_filter_on() {
        assert_eq!(Params::default(), Params::with_beams(DEFAULT_BEAMS));
        assert!(Params::default().filter_enabled);
        assert_eq!(Lidar::default(), Lidar::with_beams(DEFAULT_BEAMS));
    }

    #[test]
    fn defaults_are_valid_and_strongly_stable() {
        let p = Params::with_beams(360);
        p.validate().unwrap();
        let g = p.gains;
        // Siegwart's strong condition: no change of driving direction.
        assert!(g.k_alpha + 5.0 / 3.0 * g.k_beta - 2.0 / PI * g.k_rho > 0.0);
    }

    #[test]
    fn every_listed_name_can_be_set() {
        let mut p = Params::with_beams(360);
        for n in table::names() {
            p.set_by_name(n, 1.0).unwrap();
        }
        assert_eq!(p.gains.q_star_m, 1.0);
        assert!(p.set_by_name("k_gamma", 1.0).is_err());
    }

    #[test]
    fn errors_name_variable_value_and_range() {
        let mut p = Params::with_beams(360);
        p.gains.k_rho = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "k_rho");
        assert_eq!(
            e.to_string(),
            "parameter `k_rho` = -1 is invalid: valid range is > 0"
        );

        let mut p = Params::with_beams(360);
        p.gains.k_alpha = 0.4;
        assert_eq!(p.validate().unwrap_err().name, "k_alpha");

        let mut p = Params::with_beams(360);
        p.limits.accel_m_s2 = f64::NAN;
        assert_eq!(p.validate().unwrap_err().name, "limit.accel");

        let mut p = Params::with_beams(360);
        p.gains.q_star_m = 0.0;
        assert_eq!(p.validate().unwrap_err().name, "q_star");
    }
}
