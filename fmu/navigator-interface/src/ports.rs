//! The interface table: every input and output of the navigator FMU once, with its name,
//! value reference, unit, description and kind, as [`crate::params::table`] is for the
//! parameters. How each output is read from a step is the navigator's own table beside
//! this one (`navigator::interface::READERS`), which the compiler checks row for row
//! against this one.
//!
//! Everything else derives from it: the FMU's variables (and so the XML of both standards,
//! the binary's get/set dispatch and the guide's interface tables), and the names and
//! references that importers use ([`POSE_INPUTS`], [`LIDAR_RANGE`] and the row constants).
//!
//! **Value references** are explicit. Rows before the scan have a fixed reference; the scan
//! `lidar.range` takes `beams` consecutive references from [`SCAN_FIRST`]; rows after it
//! count from the end of the scan ([`Ref::AfterScan`]). The parameters take, in their
//! table's order, every reference that no row here claims.
//!
//! Adding an output: one row here with the first free reference after every other row (so
//! that no reference moves), and its reader in the navigator's table.

use Kind::{Boolean, Integer, Pose, Real, RealArray, Scan};
use Ref::{AfterScan, At};

/// The navigator FMU's `modelIdentifier`: its binary's name and, with `.fmu`, its file's.
pub const MODEL_IDENTIFIER: &str = "KobukiNavigator";

/// The value reference of the scan's first element (`lidar.range[1]`); in FMI 3.0 the
/// reference of the whole `lidar.range` array.
pub const SCAN_FIRST: u32 = 6;

/// A value reference, for a navigator with `beams` lidar beams.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ref {
    /// A reference before the scan's elements.
    At(u32),
    /// The `k`-th reference after the scan's elements: `SCAN_FIRST + beams + k`.
    AfterScan(u32),
}

impl Ref {
    /// The FMI 2.0 value reference.
    pub const fn resolve(self, beams: usize) -> u32 {
        match self {
            Ref::At(vr) => vr,
            Ref::AfterScan(k) => SCAN_FIRST + beams as u32 + k,
        }
    }
}

/// The type and causality of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A pose input: its index in (odom.x, odom.y, odom.theta, goal.x, goal.y, goal.theta).
    Pose(usize),
    /// The lidar scan: `beams` Real inputs, one per beam.
    Scan,
    /// A continuous Real output.
    Real,
    /// A discrete Integer output.
    Integer,
    /// A discrete Boolean output.
    Boolean,
    /// A continuous Real output array of this many elements, `name[1]`…, every element
    /// written and finite.
    RealArray(usize),
}

/// One input or output of the navigator FMU.
#[derive(Clone, Copy, Debug)]
pub struct Port {
    /// The FMU variable's name.
    pub name: &'static str,
    /// Its value reference (the scan's: its first element's).
    pub vr: Ref,
    /// Its unit, declared in the XML; `None` for a number without one.
    pub unit: Option<&'static str>,
    /// Its description in the XML and the docs.
    pub description: &'static str,
    /// Its type and causality.
    pub kind: Kind,
}

impl Port {
    /// True for an input (the pose inputs and the scan), false for an output.
    pub const fn is_input(&self) -> bool {
        matches!(self.kind, Kind::Pose(_) | Kind::Scan)
    }

    /// The FMI 2.0 value reference for `beams` beams.
    pub const fn vr(&self, beams: usize) -> u32 {
        self.vr.resolve(beams)
    }

    /// The number of value references it takes: the beams for the scan, the length of an
    /// array, else one.
    pub const fn len(&self, beams: usize) -> usize {
        match self.kind {
            Kind::Scan => beams,
            Kind::RealArray(n) => n,
            _ => 1,
        }
    }
}

const M: Option<&str> = Some("m");
const RAD: Option<&str> = Some("rad");
const RAD_S: Option<&str> = Some("rad/s");
const M_S: Option<&str> = Some("m/s");

/// One row of the table.
const fn row(
    name: &'static str,
    vr: Ref,
    unit: Option<&'static str>,
    description: &'static str,
    kind: Kind,
) -> Port {
    Port {
        name,
        vr,
        unit,
        description,
        kind,
    }
}

/// Declares each row as a named constant, and [`PORTS`] with every row in declaration
/// order.
macro_rules! ports {
    ($($(#[$doc:meta])* $name:ident = $row:expr;)*) => {
        $($(#[$doc])* pub const $name: Port = $row;)*
        /// Every input and output, in value-reference order.
        pub const PORTS: [Port; [$(stringify!($name)),*].len()] = [$($name),*];
    };
}

#[rustfmt::skip]
ports! {
    /// `odom.x` (m).
    ODOM_X = row("odom.x", At(0), M, "Odometry x position in the world frame [m]; non-finite: safe stop", Pose(0));
    /// `odom.y` (m).
    ODOM_Y = row("odom.y", At(1), M, "Odometry y position in the world frame [m]; non-finite: safe stop", Pose(1));
    /// `odom.theta` (rad).
    ODOM_THETA = row("odom.theta", At(2), RAD, "Odometry heading, counter-clockwise from world x [rad]; non-finite: safe stop", Pose(2));
    /// `goal.x` (m).
    GOAL_X = row("goal.x", At(3), M, "Goal x position in the world frame [m]; non-finite: safe stop", Pose(3));
    /// `goal.y` (m).
    GOAL_Y = row("goal.y", At(4), M, "Goal y position in the world frame [m]; non-finite: safe stop", Pose(4));
    /// `goal.theta` (rad).
    GOAL_THETA = row("goal.theta", At(5), RAD, "Goal heading [rad]; non-finite: safe stop", Pose(5));
    /// `lidar.range`, one Real per beam (m) (`lidar.range[1]` … in FMI 2.0).
    LIDAR_RANGE = row("lidar.range", At(SCAN_FIRST), M, "Lidar range of this beam [m]; inf, NaN, 0, or outside [range_min, range_max]: no return", Scan);
    /// `wheel.left` (rad/s).
    WHEEL_LEFT = row("wheel.left", AfterScan(0), RAD_S, "Left wheel angular speed command, positive forward [rad/s]", Real);
    /// `wheel.right` (rad/s).
    WHEEL_RIGHT = row("wheel.right", AfterScan(1), RAD_S, "Right wheel angular speed command, positive forward [rad/s]", Real);
    /// `cmd.v` (m/s).
    CMD_V = row("cmd.v", AfterScan(2), M_S, "Linear speed after the velocity filter [m/s]", Real);
    /// `cmd.omega` (rad/s).
    CMD_OMEGA = row("cmd.omega", AfterScan(3), RAD_S, "Angular speed after the velocity filter [rad/s]", Real);
    /// `polar.v` (m/s).
    POLAR_V = row("polar.v", AfterScan(4), M_S, "Polar law linear speed v = k_rho*rho, before the filter [m/s]", Real);
    /// `polar.omega` (rad/s).
    POLAR_OMEGA = row("polar.omega", AfterScan(5), RAD_S, "Polar law angular speed k_alpha*alpha + k_beta*beta, before the filter [rad/s]", Real);
    /// `polar.rho` (m).
    POLAR_RHO = row("polar.rho", AfterScan(6), M, "Distance to the current target, eq. 1 [m]", Real);
    /// `polar.alpha` (rad).
    POLAR_ALPHA = row("polar.alpha", AfterScan(7), RAD, "Bearing of the target relative to the heading, eq. 2 [rad]", Real);
    /// `polar.beta` (rad).
    POLAR_BETA = row("polar.beta", AfterScan(8), RAD, "Target heading minus the bearing, eq. 3 [rad]", Real);
    /// `mid.x` (m).
    MID_X = row("mid.x", AfterScan(9), M, "Current target x: a middle goal, or the goal itself [m]", Real);
    /// `mid.y` (m).
    MID_Y = row("mid.y", AfterScan(10), M, "Current target y [m]", Real);
    /// `mid.theta` (rad).
    MID_THETA = row("mid.theta", AfterScan(11), RAD, "Current target heading [rad]", Real);
    /// `apf.force.x`, the total force.
    APF_FORCE_X = row("apf.force.x", AfterScan(12), M, "Total force -grad(U_att + U_rep), world x [m]", Real);
    /// `apf.force.y`.
    APF_FORCE_Y = row("apf.force.y", AfterScan(13), M, "Total force, world y [m]", Real);
    /// `apf.attractive.x`.
    APF_ATTRACTIVE_X = row("apf.attractive.x", AfterScan(14), M, "Attractive force zeta*(q_goal - q), world x [m]", Real);
    /// `apf.attractive.y`.
    APF_ATTRACTIVE_Y = row("apf.attractive.y", AfterScan(15), M, "Attractive force, world y [m]", Real);
    /// `apf.repulsive.x`.
    APF_REPULSIVE_X = row("apf.repulsive.x", AfterScan(16), M, "Repulsive force summed over obstacle clusters within q_star, world x [m]", Real);
    /// `apf.repulsive.y`.
    APF_REPULSIVE_Y = row("apf.repulsive.y", AfterScan(17), M, "Repulsive force, world y [m]", Real);
    /// `obstacle.distance` (m); `lidar.range_max` before the first step.
    OBSTACLE_DISTANCE = row("obstacle.distance", AfterScan(18), M, "Distance from the base origin to the nearest valid return, or lidar.range_max without one [m]", Real);
    /// `obstacle.clusters`.
    OBSTACLE_CLUSTERS = row("obstacle.clusters", AfterScan(19), None, "Number of obstacle clusters in the last scan", Integer);
    /// `status.code`.
    STATUS_CODE = row("status.code", AfterScan(20), None, "0 driving, 1 arrived, 2 stuck or unreachable, 3 invalid input (safe stop), 4 escaping a local minimum", Integer);
    /// `filter.active`.
    FILTER_ACTIVE = row("filter.active", AfterScan(21), None, "True when the velocity filter changed the command in this step", Boolean);
    /// `filter.status`. Its reference lies among the parameters', after `filter.cbf`.
    FILTER_STATUS = row("filter.status", AfterScan(59), None, "0 passed through, 1 solved, 2 a row relaxed (safety kept over the acceleration limits), 3 solver failure: braking, 4 filter disabled", Integer);
    /// `filter.slack`, beside `filter.status`.
    FILTER_SLACK = row("filter.slack", AfterScan(60), None, "Largest slack of the QP filter's solve; non-zero: a row was relaxed", Real);
    /// `obstacle.x[k]` (m).
    OBSTACLE_X = row("obstacle.x", AfterScan(74), M, "World x of the obstacle points of the APF (of each cluster the return nearest to the base), nearest first, for the first min(obstacle.clusters, 16); 0 past them [m]", RealArray(OBSTACLES_OUT));
    /// `obstacle.y[k]` (m).
    OBSTACLE_Y = row("obstacle.y", AfterScan(74 + OBSTACLES_OUT as u32), M, "World y of the APF's obstacle points, as obstacle.x [m]", RealArray(OBSTACLES_OUT));
    /// `plan.x[k]` (m).
    PLAN_X = row("plan.x", AfterScan(74 + 2 * OBSTACLES_OUT as u32), M, "While escaping: world x of the planned path, the middle goal then the descent of the navigation function to the goal, one point per 0.25 m, for the first plan.points; 0 past them [m]", RealArray(PLAN_OUT));
    /// `plan.y[k]` (m).
    PLAN_Y = row("plan.y", AfterScan(74 + 2 * OBSTACLES_OUT as u32 + PLAN_OUT as u32), M, "While escaping: world y of the planned path, as plan.x [m]", RealArray(PLAN_OUT));
    /// `plan.points`.
    PLAN_POINTS = row("plan.points", AfterScan(74 + 2 * OBSTACLES_OUT as u32 + 2 * PLAN_OUT as u32), None, "Points of the planned path in plan.x and plan.y: 0 unless escaping (status.code 4)", Integer);
}

/// The obstacle points `obstacle.x`/`obstacle.y` hold: the nearest clusters.
pub const OBSTACLES_OUT: usize = 16;
/// The points `plan.x`/`plan.y` hold.
pub const PLAN_OUT: usize = 32;
/// The spacing of the planned path's points (m).
pub const PLAN_SPACING_M: f64 = 0.25;

/// The pose inputs, odometry then goal, in their value-reference order.
pub const POSE_INPUTS: [Port; 6] = [ODOM_X, ODOM_Y, ODOM_THETA, GOAL_X, GOAL_Y, GOAL_THETA];

/// The goal inputs, which a system sets once (an initial value or a parameter binding).
pub const GOAL_INPUTS: [Port; 3] = [GOAL_X, GOAL_Y, GOAL_THETA];

/// What a closed loop sets each step: the navigator FMU's inputs.
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// Odometry: x, y (m), θ (rad), world frame.
    pub odom: (f64, f64, f64),
    /// Goal: x, y (m), θ (rad), world frame.
    pub goal: (f64, f64, f64),
    /// Lidar ranges (m), beam 1 first.
    pub ranges: &'a [f64],
    /// The communication step (s).
    pub h_s: f64,
}

impl Inputs<'_> {
    /// The pose inputs' values, in [`POSE_INPUTS`] order.
    pub fn poses(&self) -> [f64; 6] {
        let (o, g) = (self.odom, self.goal);
        [o.0, o.1, o.2, g.0, g.1, g.2]
    }
}

/// What a closed loop reads back each step: the wheel speeds it applies and the command,
/// target, force and statuses it records. In-process and through an FMU it comes from the
/// same rows ([`CONTROL_REALS`], [`CONTROL_INTEGERS`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Control {
    /// Left wheel speed command (rad/s).
    pub wheel_left_rad_s: f64,
    /// Right wheel speed command (rad/s).
    pub wheel_right_rad_s: f64,
    /// Commanded v (m/s).
    pub v_m_s: f64,
    /// Commanded ω (rad/s).
    pub omega_rad_s: f64,
    /// The current target (x, y (m), θ (rad)).
    pub mid: (f64, f64, f64),
    /// The total APF force (x, y).
    pub force: (f64, f64),
    /// The navigator's `status.code`.
    pub status: i32,
    /// The velocity filter's `filter.status`.
    pub filter_status: i32,
}

/// The Real outputs a [`Control`] is read from, in the order of [`Control::from_values`].
pub const CONTROL_REALS: [Port; 9] = [
    WHEEL_LEFT,
    WHEEL_RIGHT,
    CMD_V,
    CMD_OMEGA,
    MID_X,
    MID_Y,
    MID_THETA,
    APF_FORCE_X,
    APF_FORCE_Y,
];

/// The Integer outputs a [`Control`] is read from.
pub const CONTROL_INTEGERS: [Port; 2] = [STATUS_CODE, FILTER_STATUS];

impl Control {
    /// The control from the values of [`CONTROL_REALS`] and [`CONTROL_INTEGERS`].
    pub fn from_values(r: &[f64; 9], i: [i32; 2]) -> Self {
        Self {
            wheel_left_rad_s: r[0],
            wheel_right_rad_s: r[1],
            v_m_s: r[2],
            omega_rad_s: r[3],
            mid: (r[4], r[5], r[6]),
            force: (r[7], r[8]),
            status: i[0],
            filter_status: i[1],
        }
    }
}

/// The FMI 2.0 name of beam `i` (1-based): `lidar.range[i]`.
pub fn beam_name(i: usize) -> String {
    format!("{}[{i}]", LIDAR_RANGE.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TABLE;

    #[test]
    fn rows_are_in_reference_order_and_leave_the_parameters_a_gap_free_remainder() {
        for beams in [1, 360, 720] {
            let mut last = None;
            for p in &PORTS {
                let vr = p.vr(beams);
                assert!(last.is_none_or(|l| vr > l), "{} out of order", p.name);
                last = Some(vr + p.len(beams) as u32 - 1);
            }
            // Every reference up to the last row's is a row's or a parameter's.
            let claimed: usize = PORTS.iter().map(|p| p.len(beams)).sum();
            assert!(
                (last.unwrap() as usize) < claimed + TABLE.len(),
                "{beams} beams: the rows leave a gap past the parameters"
            );
        }
    }

    #[test]
    fn names_are_unique_and_the_pose_inputs_come_first() {
        for (i, a) in PORTS.iter().enumerate() {
            assert!(
                PORTS[i + 1..].iter().all(|b| b.name != a.name),
                "{}",
                a.name
            );
        }
        for (i, p) in POSE_INPUTS.iter().enumerate() {
            assert!(matches!(p.kind, Kind::Pose(k) if k == i));
            assert_eq!(p.vr(360), i as u32);
        }
        assert_eq!(beam_name(3), "lidar.range[3]");
    }
}
