//! The parameter table: every navigator parameter once, with its FMU name, unit, valid
//! range, variability, description and accessor into [`Params`]. Its defaults are the
//! [`Params`] defaults, read through the accessors.
//!
//! Everything else derives from this table: [`Params::validate`] and
//! [`Params::set_by_name`], the FMU's variable table (and so its XML, its get/set dispatch
//! and the guide's interface tables), the value references (the FMU declares the rows in
//! this order), and the tuner's gain names ([`GAINS`]).
//!
//! Adding a parameter: a field with its default in [`Params`] and one row here.

use std::f64::consts::PI;

use super::{Params, Repulsion};

/// The valid values of a Real parameter; every one of them is finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// Any finite value.
    Finite,
    /// `> 0`.
    Positive,
    /// `>= 0`.
    NonNegative,
    /// `< 0`.
    Negative,
    /// `[min, max]`.
    Closed(f64, f64),
    /// `(min, max]`.
    OpenClosed(f64, f64),
}

impl Range {
    /// True when `v` is finite and in the range.
    pub fn accepts(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Finite => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Negative => v < 0.0,
                Range::Closed(a, b) => v >= a && v <= b,
                Range::OpenClosed(a, b) => v > a && v <= b,
            }
    }

    /// The range in words, for error messages: `> 0`, `[-2*pi, 2*pi]`, `(0, pi]`.
    pub fn describe(self) -> String {
        match self {
            Range::Finite => "finite".into(),
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Negative => "< 0".into(),
            Range::Closed(a, b) => format!("[{}, {}]", words(a), words(b)),
            Range::OpenClosed(a, b) => format!("({}, {}]", words(a), words(b)),
        }
    }
}

/// A bound in words: multiples of π by name.
fn words(v: f64) -> String {
    match v {
        _ if v == PI => "pi".into(),
        _ if v == -PI => "-pi".into(),
        _ if v == 2.0 * PI => "2*pi".into(),
        _ if v == -2.0 * PI => "-2*pi".into(),
        _ => format!("{v}"),
    }
}

/// May the parameter change during the simulation (FMI `tunable`) or only before it
/// (`fixed`)?
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation only.
    Fixed,
    /// May change between steps.
    Tunable,
}

/// How a parameter is typed and reached in [`Params`].
#[derive(Clone, Copy, Debug)]
pub enum Access {
    /// A Real with its unit (FMI unit name) and range.
    Real {
        /// The unit, e.g. `m/s2`; `None` for a pure number.
        unit: Option<&'static str>,
        /// The valid values.
        range: Range,
        /// Reads it.
        get: fn(&Params) -> f64,
        /// Writes it (unchecked; [`Params::validate`] checks).
        set: fn(&mut Params, f64),
    },
    /// A Boolean.
    Boolean {
        /// Reads it.
        get: fn(&Params) -> bool,
        /// Writes it.
        set: fn(&mut Params, bool),
    },
    /// An Integer choice in `0..=max`.
    Choice {
        /// The largest code.
        max: i32,
        /// Reads it.
        get: fn(&Params) -> i32,
        /// Writes it; a code outside the choices selects the first.
        set: fn(&mut Params, i32),
    },
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct Spec {
    /// The FMU variable name, e.g. `k_rho`.
    pub name: &'static str,
    /// Fixed or tunable.
    pub variability: Variability,
    /// What it is, with its unit in brackets: the FMU's description.
    pub description: &'static str,
    /// Type and accessor.
    pub access: Access,
}

impl Spec {
    /// The unit of a Real parameter.
    pub fn unit(&self) -> Option<&'static str> {
        match self.access {
            Access::Real { unit, .. } => unit,
            _ => None,
        }
    }

    /// The valid values of a Real parameter.
    pub fn range(&self) -> Option<Range> {
        match self.access {
            Access::Real { range, .. } => Some(range),
            _ => None,
        }
    }

    /// The value in `p`, as a number (Booleans 0 or 1).
    pub fn value(&self, p: &Params) -> f64 {
        match self.access {
            Access::Real { get, .. } => get(p),
            Access::Boolean { get, .. } => f64::from(u8::from(get(p))),
            Access::Choice { get, .. } => f64::from(get(p)),
        }
    }

    /// Writes `v` into `p`: Booleans are true unless 0; a choice is its code when `v` is
    /// one, else the first.
    pub fn set_value(&self, p: &mut Params, v: f64) {
        match self.access {
            Access::Real { set, .. } => set(p, v),
            Access::Boolean { set, .. } => set(p, v != 0.0),
            Access::Choice { set, max, .. } => {
                let code = (0..=max).find(|c| f64::from(*c) == v).unwrap_or(0);
                set(p, code)
            }
        }
    }
}

macro_rules! real {
    ($name:literal, get $get:expr, set $set:expr, $unit:expr, $range:expr, $var:ident, $desc:literal) => {
        Spec {
            name: $name,
            variability: Variability::$var,
            description: $desc,
            access: Access::Real {
                unit: $unit,
                range: $range,
                get: $get,
                set: $set,
            },
        }
    };
    ($name:literal, $($field:ident).+, $unit:expr, $range:expr, $var:ident, $desc:literal) => {
        real!($name, get |p| p.$($field).+, set |p, v| p.$($field).+ = v, $unit, $range, $var, $desc)
    };
}

macro_rules! boolean {
    ($name:literal, $($field:ident).+, $var:ident, $desc:literal) => {
        Spec {
            name: $name,
            variability: Variability::$var,
            description: $desc,
            access: Access::Boolean {
                get: |p| p.$($field).+,
                set: |p, v| p.$($field).+ = v,
            },
        }
    };
}

const M: Option<&str> = Some("m");
const RAD: Option<&str> = Some("rad");
const PER_S: Option<&str> = Some("1/s");
const S: Option<&str> = Some("s");

use Range::{Closed, Finite, Negative, NonNegative, OpenClosed, Positive};

/// Every navigator parameter, in the FMU's declaration order.
#[rustfmt::skip]
pub const TABLE: &[Spec] = &[
    real!("k_rho", gains.k_rho, PER_S, Positive, Tunable, "Polar gain k_rho > 0, v = k_rho*rho [1/s]"),
    real!("k_alpha", gains.k_alpha, PER_S, Positive, Tunable, "Polar gain k_alpha > k_rho [1/s]"),
    real!("k_beta", gains.k_beta, PER_S, Negative, Tunable, "Polar gain k_beta < 0 [1/s]"),
    real!("zeta", gains.zeta, None, NonNegative, Tunable, "Attractive gain zeta, force zeta*(q_goal - q) [1]"),
    real!("eta", gains.eta, Some("m3"), NonNegative, Tunable, "Repulsive gain eta, force eta*(1/D - 1/q_star)/D^2 [m^3]"),
    real!("q_star", gains.q_star_m, M, Positive, Tunable, "Repulsive range of influence Q* [m]"),
    real!("robot.wheel_radius", robot.wheel_radius_m, M, Positive, Fixed, "Wheel radius [m]"),
    real!("robot.wheel_separation", robot.wheel_separation_m, M, Positive, Fixed, "Distance between the wheels [m]"),
    real!("robot.radius", robot.radius_m, M, NonNegative, Fixed, "Body radius [m]"),
    real!("limit.v_max", limits.v_max_m_s, Some("m/s"), Positive, Tunable, "Maximum |v| [m/s]"),
    real!("limit.omega_max", limits.omega_max_rad_s, Some("rad/s"), Positive, Tunable, "Maximum |omega| [rad/s]"),
    real!("limit.wheel_max", limits.wheel_max_rad_s, Some("rad/s"), Positive, Tunable, "Maximum |wheel speed| [rad/s]"),
    real!("limit.accel", limits.accel_m_s2, Some("m/s2"), Positive, Tunable, "Maximum |dv/dt| [m/s^2]"),
    real!("limit.alpha", limits.alpha_rad_s2, Some("rad/s2"), Positive, Tunable, "Maximum |d omega/dt| [rad/s^2]"),
    real!("lidar.angle_min", lidar.angle_min_rad, RAD, Closed(-2.0 * PI, 2.0 * PI), Fixed, "Angle of beam 1 in the lidar frame [rad]"),
    real!("lidar.angle_increment", lidar.angle_increment_rad, RAD, OpenClosed(0.0, 2.0 * PI), Fixed, "Angle between adjacent beams [rad]"),
    real!("lidar.range_min", lidar.range_min_m, M, NonNegative, Fixed, "Ranges below this are no return [m]"),
    real!("lidar.range_max", lidar.range_max_m, M, Positive, Fixed, "Ranges above this are no return [m]"),
    real!("lidar.mount.x", lidar.mount.x_m, M, Finite, Fixed, "Lidar frame x in the base frame [m]"),
    real!("lidar.mount.y", lidar.mount.y_m, M, Finite, Fixed, "Lidar frame y in the base frame [m]"),
    real!("lidar.mount.yaw", get |p| p.lidar.mount.yaw(), set |p, v| p.lidar.mount.set_yaw(v), RAD, Finite, Fixed, "Lidar frame yaw in the base frame [rad]"),
    real!("lidar.cluster_gap", lidar.cluster_gap_m, M, Positive, Tunable, "Adjacent returns closer than this form one obstacle [m]"),
    real!("apf.step_max", planner.step_max_m, M, Positive, Tunable, "Largest distance from the robot to a middle goal [m]"),
    Spec {
        name: "apf.repulsion",
        variability: Variability::Tunable,
        description: "Repulsive field: 0 classic (eqs. 8-9), 1 Ge-Cui goal-distance scaled",
        access: Access::Choice {
            max: 1,
            get: |p| match p.planner.repulsion {
                Repulsion::Classic => 0,
                Repulsion::GeCui => 1,
            },
            set: |p, v| {
                p.planner.repulsion = if v == 1 {
                    Repulsion::GeCui
                } else {
                    Repulsion::Classic
                }
            },
        },
    },
    real!("apf.ge_cui_exponent", planner.ge_cui_exponent, None, Closed(0.0, 10.0), Tunable, "Ge-Cui exponent n of the goal distance [1]"),
    real!("goal.tolerance", planner.goal_tolerance_m, M, Positive, Tunable, "Arrival: position error reached this; then the final rotation, while within twice this [m]"),
    real!("goal.heading_tolerance", planner.goal_heading_tolerance_rad, RAD, OpenClosed(0.0, PI), Tunable, "Arrival: heading error at most this [rad]"),
    real!("stuck.window", planner.stuck_window_s, S, Positive, Tunable, "Stuck when the goal distance has not shrunk by stuck.progress within this time [s]"),
    real!("stuck.progress", planner.stuck_progress_m, M, NonNegative, Tunable, "Progress required within stuck.window [m]"),
    boolean!("filter.enabled", filter_enabled, Tunable, "QP velocity filter on (wheel, speed and acceleration limits, safety rows); off: the polar command goes to the wheels unlimited"),
    real!("filter.weight_v", filter.weight_v, Some("s2/m2"), NonNegative, Tunable, "QP filter weight of (v - v_des)^2 [s^2/m^2]"),
    real!("filter.weight_omega", filter.weight_omega, Some("s2/rad2"), NonNegative, Tunable, "QP filter weight of (omega - omega_des)^2 [s^2/rad^2]"),
    real!("filter.weight_curvature", filter.weight_curvature, None, NonNegative, Tunable, "QP filter weight of the distance from the ray through the desired command: keeps the curvature omega/v [1]"),
    real!("filter.cbf_gamma", filter.cbf_gamma, PER_S, Positive, Tunable, "Safety rows: decay rate gamma of the barrier, dh/dt >= -gamma*h [1/s]"),
    real!("filter.lookahead", filter.lookahead_m, M, Positive, Tunable, "Safety rows: look-ahead distance of the safety point ahead of the base [m]"),
    real!("filter.d_safe", filter.d_safe_m, M, Positive, Tunable, "Safety rows: distance the safety point keeps from every obstacle return [m]"),
    boolean!("filter.cbf", filter.cbf, Tunable, "Safety rows (control barrier function) in the QP filter"),
    boolean!("escape.enabled", escape.enabled, Tunable, "Local-minimum escape on (a navigation function on a map of the scans takes over when the field is trapped); off: the paper's plain method"),
    real!("escape.window", escape.window_s, S, Positive, Tunable, "A trap: the goal distance has not shrunk by stuck.progress for this long, with a return within Q* or the filter's reach [s]"),
    real!("escape.cell", escape.cell_m, M, Closed(0.02, 1.0), Tunable, "Map cell side; a new goal starts a new map [m]"),
    real!("escape.margin", escape.margin_m, M, Closed(0.0, 100.0), Tunable, "The map covers the box around start and goal grown by this on each side [m]"),
    real!("escape.map_range", escape.map_range_m, M, Positive, Tunable, "Returns farther than this are not mapped [m]"),
    real!("escape.inflation", escape.inflation_m, M, Closed(0.0, 5.0), Tunable, "Clearance a planned escape path keeps from mapped returns [m]"),
    real!("escape.band", escape.band_m, M, Closed(0.0, 5.0), Tunable, "Width of the costlier band beyond the inflation, which centres paths in gaps [m]"),
    real!("escape.leave", escape.leave_m, M, NonNegative, Tunable, "Back to the plain field once the goal distance is this far below the trap's best and the segment to the goal is clear [m]"),
    real!("escape.budget", escape.budget_s, S, Positive, Tunable, "Most time spent escaping for one goal; then status.code 2 and a stop [s]"),
    real!("escape.replan", escape.replan_s, S, NonNegative, Tunable, "Shortest time between two plans while the map grows [s]"),
    boolean!("lidar.bridge", lidar.bridge, Tunable, "A single beam without a return between two returns whose ranges differ by at most lidar.cluster_gap gets their mean: a dropped beam does not split an obstacle"),
    real!("robot.latency", robot.latency_s, S, Closed(0.0, 1.0), Tunable, "Time from a command to the wheels; the navigator plans from the pose predicted that far ahead along the command in flight (0: none) [s]"),
    // Appended last, so that the value references of the rows above stay as they were.
    real!("escape.stall", escape.stall_s, S, Positive, Tunable, "While escaping, the passage ahead is closed when the robot has neither moved nor turned its rim by stuck.progress for this long [s]"),
    real!("escape.clear_depth", escape.clear_depth_m, M, Closed(0.0, 1000.0), Tunable, "A mapped beam takes evidence from the cells it crosses up to this far in front of its return, so that returns that moved fade; 0: the map only grows, which is faster. The default, the RPLidar A2's longest range, clears whole beams [m]"),
    real!("goal.brake", planner.goal_brake, None, Closed(0.0, 1.0), Tunable, "Final approach: within the braking distance from limit.v_max, the command is slowed to at most sqrt(2*goal.brake*limit.accel*d), d the goal distance, its turn rate in proportion, so that the robot stops at the goal, not past it; 0: no braking [1]"),
];

/// The six gains of the method by their FMU names, the table's first rows: the polar
/// law's kρ, kα, kβ (1/s) and the field's ζ (1), η (m³) and Q* (m). The tuner chooses these.
pub const GAINS: [&str; 6] = {
    let mut names = [""; 6];
    let mut i = 0;
    while i < 6 {
        names[i] = TABLE[i].name;
        i += 1;
    }
    names
};

/// The row of the parameter named `name`.
pub fn spec(name: &str) -> Option<&'static Spec> {
    TABLE.iter().find(|s| s.name == name)
}

/// Every parameter name, in table order.
pub fn names() -> impl Iterator<Item = &'static str> {
    TABLE.iter().map(|s| s.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_reaches_its_own_field_and_no_other() {
        let base = Params::with_beams(360);
        for (i, row) in TABLE.iter().enumerate() {
            let mut p = base;
            let v = match row.access {
                Access::Real { get, .. } => get(&base) + 0.125,
                Access::Boolean { get, .. } => f64::from(u8::from(!get(&base))),
                Access::Choice { get, .. } => f64::from(1 - get(&base)),
            };
            row.set_value(&mut p, v);
            assert_eq!(row.value(&p), v, "{}", row.name);
            assert_ne!(p, base, "{} changes Params", row.name);
            for (j, other) in TABLE.iter().enumerate() {
                if i != j {
                    assert_eq!(
                        other.value(&p).to_bits(),
                        other.value(&base).to_bits(),
                        "setting {} changed {}",
                        row.name,
                        other.name
                    );
                }
            }
        }
        let names: std::collections::HashSet<_> = names().collect();
        assert_eq!(names.len(), TABLE.len(), "unique names");
    }

    #[test]
    fn defaults_are_in_range_and_ranges_read_as_written() {
        let p = Params::with_beams(360);
        for row in TABLE {
            if let Access::Real { range, get, .. } = row.access {
                assert!(range.accepts(get(&p)), "{}", row.name);
            }
        }
        assert_eq!(Closed(-2.0 * PI, 2.0 * PI).describe(), "[-2*pi, 2*pi]");
        assert_eq!(OpenClosed(0.0, PI).describe(), "(0, pi]");
        assert_eq!(Closed(0.02, 1.0).describe(), "[0.02, 1]");
        assert!(!Positive.accepts(f64::INFINITY) && !Finite.accepts(f64::NAN));
        assert_eq!(
            GAINS,
            ["k_rho", "k_alpha", "k_beta", "zeta", "eta", "q_star"]
        );
    }
}
