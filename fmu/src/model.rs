//! The navigator as an FMI model: its variable table and its step.

use std::f64::consts::PI;
use std::path::Path;

use fmi2_shell::variables::{BoolRef, IntRef, RealRef, TableBuilder, Valid, Variability, Variable};
use fmi2_shell::{DefaultExperiment, Description, Error, Model, Report, Store};
use navigator::geometry::Pose2;
use navigator::params::{Gains, Lidar, Limits, Planner, Repulsion, Robot};
use navigator::{Navigator, Params, Status};

/// The FMU's `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "KobukiNavigator";
/// The default number of lidar beams.
pub const DEFAULT_BEAMS: usize = 360;
/// The largest supported number of lidar beams.
pub const MAX_BEAMS: usize = 8192;
/// The configuration file the packager writes into `resources/`.
pub const CONFIG_FILE: &str = "navigator.cfg";

/// Slots of every variable in the store.
#[derive(Clone, Copy, Debug)]
struct Refs {
    odom: [RealRef; 3],
    goal: [RealRef; 3],
    lidar_first: RealRef,
    wheel: [RealRef; 2],
    cmd: [RealRef; 2],
    polar_cmd: [RealRef; 2],
    polar: [RealRef; 3],
    mid: [RealRef; 3],
    force: [RealRef; 2],
    attractive: [RealRef; 2],
    repulsive: [RealRef; 2],
    obstacle_distance: RealRef,
    obstacle_count: IntRef,
    status: IntRef,
    filter_active: BoolRef,
    gains: [RealRef; 6],
    robot: [RealRef; 3],
    limits: [RealRef; 5],
    lidar: [RealRef; 8],
    step_max: RealRef,
    repulsion: IntRef,
    ge_cui_exponent: RealRef,
    goal_tol: [RealRef; 2],
    stuck: [RealRef; 2],
    filter_enabled: BoolRef,
    filter: [RealRef; 6],
    filter_cbf: BoolRef,
    filter_status: IntRef,
    filter_slack: RealRef,
    escape_enabled: BoolRef,
    escape: [RealRef; 9],
}

/// Builds the variable table for `beams` lidar beams. The order of declaration fixes the
/// value references; names and units follow the project's interface contract.
fn table(beams: usize) -> (Vec<Variable>, Refs) {
    use Valid::*;
    use Variability::{Fixed, Tunable};
    let mut t = TableBuilder::new();
    let m = Some("m");
    let rad = Some("rad");
    let inp = |t: &mut TableBuilder, n: &str, u, d: &str| t.real_input(n, u, 0.0, Any, d);
    let odom = [
        inp(
            &mut t,
            "odom.x",
            m,
            "Odometry x position in the world frame [m]; non-finite: safe stop",
        ),
        inp(
            &mut t,
            "odom.y",
            m,
            "Odometry y position in the world frame [m]; non-finite: safe stop",
        ),
        inp(
            &mut t,
            "odom.theta",
            rad,
            "Odometry heading, counter-clockwise from world x [rad]; non-finite: safe stop",
        ),
    ];
    let goal = [
        inp(
            &mut t,
            "goal.x",
            m,
            "Goal x position in the world frame [m]; non-finite: safe stop",
        ),
        inp(
            &mut t,
            "goal.y",
            m,
            "Goal y position in the world frame [m]; non-finite: safe stop",
        ),
        inp(
            &mut t,
            "goal.theta",
            rad,
            "Goal heading [rad]; non-finite: safe stop",
        ),
    ];
    let lidar_first = RealRef(odom[0].0 + 6);
    for i in 1..=beams {
        let r = inp(
            &mut t,
            &format!("lidar.range[{i}]"),
            m,
            "Lidar range of this beam [m]; inf, NaN, 0, or outside [range_min, range_max]: no return",
        );
        debug_assert_eq!(r.0, lidar_first.0 + i - 1);
    }
    let out = |t: &mut TableBuilder, n: &str, u, d: &str| t.real_output(n, u, d);
    let wheel = [
        out(
            &mut t,
            "wheel.left",
            Some("rad/s"),
            "Left wheel angular speed command, positive forward [rad/s]",
        ),
        out(
            &mut t,
            "wheel.right",
            Some("rad/s"),
            "Right wheel angular speed command, positive forward [rad/s]",
        ),
    ];
    let cmd = [
        out(
            &mut t,
            "cmd.v",
            Some("m/s"),
            "Linear speed after the velocity filter [m/s]",
        ),
        out(
            &mut t,
            "cmd.omega",
            Some("rad/s"),
            "Angular speed after the velocity filter [rad/s]",
        ),
    ];
    let polar_cmd = [
        out(
            &mut t,
            "polar.v",
            Some("m/s"),
            "Polar law linear speed v = k_rho*rho, before the filter [m/s]",
        ),
        out(
            &mut t,
            "polar.omega",
            Some("rad/s"),
            "Polar law angular speed k_alpha*alpha + k_beta*beta, before the filter [rad/s]",
        ),
    ];
    let polar = [
        out(
            &mut t,
            "polar.rho",
            m,
            "Distance to the current target, eq. 1 [m]",
        ),
        out(
            &mut t,
            "polar.alpha",
            rad,
            "Bearing of the target relative to the heading, eq. 2 [rad]",
        ),
        out(
            &mut t,
            "polar.beta",
            rad,
            "Target heading minus the bearing, eq. 3 [rad]",
        ),
    ];
    let mid = [
        out(
            &mut t,
            "mid.x",
            m,
            "Current target x: a middle goal, or the goal itself [m]",
        ),
        out(&mut t, "mid.y", m, "Current target y [m]"),
        out(&mut t, "mid.theta", rad, "Current target heading [rad]"),
    ];
    let force = [
        out(
            &mut t,
            "apf.force.x",
            Some("m"),
            "Total force -grad(U_att + U_rep), world x [m]",
        ),
        out(&mut t, "apf.force.y", Some("m"), "Total force, world y [m]"),
    ];
    let attractive = [
        out(
            &mut t,
            "apf.attractive.x",
            Some("m"),
            "Attractive force zeta*(q_goal - q), world x [m]",
        ),
        out(
            &mut t,
            "apf.attractive.y",
            Some("m"),
            "Attractive force, world y [m]",
        ),
    ];
    let repulsive = [
        out(
            &mut t,
            "apf.repulsive.x",
            Some("m"),
            "Repulsive force summed over obstacle clusters within q_star, world x [m]",
        ),
        out(
            &mut t,
            "apf.repulsive.y",
            Some("m"),
            "Repulsive force, world y [m]",
        ),
    ];
    let obstacle_distance = out(
        &mut t,
        "obstacle.distance",
        m,
        "Distance from the base origin to the nearest valid return, or lidar.range_max without one [m]",
    );
    let obstacle_count = t.integer_output(
        "obstacle.clusters",
        "Number of obstacle clusters in the last scan",
    );
    let status = t.integer_output(
        "status.code",
        "0 driving, 1 arrived, 2 stuck or unreachable, 3 invalid input (safe stop), 4 escaping a local minimum",
    );
    let filter_active = t.boolean_output(
        "filter.active",
        "True when the velocity filter changed the command in this step",
    );

    let g = Gains::default();
    let par = |t: &mut TableBuilder, n: &str, u, s: f64, v: Valid, var, d: &str| {
        t.real_parameter(n, u, s, v, var, d)
    };
    let gains = [
        par(
            &mut t,
            "k_rho",
            Some("1/s"),
            g.k_rho,
            Positive,
            Tunable,
            "Polar gain k_rho > 0, v = k_rho*rho [1/s]",
        ),
        par(
            &mut t,
            "k_alpha",
            Some("1/s"),
            g.k_alpha,
            Positive,
            Tunable,
            "Polar gain k_alpha > k_rho [1/s]",
        ),
        par(
            &mut t,
            "k_beta",
            Some("1/s"),
            g.k_beta,
            Negative,
            Tunable,
            "Polar gain k_beta < 0 [1/s]",
        ),
        par(
            &mut t,
            "zeta",
            None,
            g.zeta,
            NonNegative,
            Tunable,
            "Attractive gain zeta, force zeta*(q_goal - q) [1]",
        ),
        par(
            &mut t,
            "eta",
            Some("m3"),
            g.eta,
            NonNegative,
            Tunable,
            "Repulsive gain eta, force eta*(1/D - 1/q_star)/D^2 [m^3]",
        ),
        par(
            &mut t,
            "q_star",
            m,
            g.q_star_m,
            Positive,
            Tunable,
            "Repulsive range of influence Q* [m]",
        ),
    ];
    let r = Robot::default();
    let robot = [
        par(
            &mut t,
            "robot.wheel_radius",
            m,
            r.wheel_radius_m,
            Positive,
            Fixed,
            "Wheel radius [m]",
        ),
        par(
            &mut t,
            "robot.wheel_separation",
            m,
            r.wheel_separation_m,
            Positive,
            Fixed,
            "Distance between the wheels [m]",
        ),
        par(
            &mut t,
            "robot.radius",
            m,
            r.radius_m,
            NonNegative,
            Fixed,
            "Body radius [m]",
        ),
    ];
    let l = Limits::default();
    let limits = [
        par(
            &mut t,
            "limit.v_max",
            Some("m/s"),
            l.v_max_m_s,
            Positive,
            Tunable,
            "Maximum |v| [m/s]",
        ),
        par(
            &mut t,
            "limit.omega_max",
            Some("rad/s"),
            l.omega_max_rad_s,
            Positive,
            Tunable,
            "Maximum |omega| [rad/s]",
        ),
        par(
            &mut t,
            "limit.wheel_max",
            Some("rad/s"),
            l.wheel_max_rad_s,
            Positive,
            Tunable,
            "Maximum |wheel speed| [rad/s]",
        ),
        par(
            &mut t,
            "limit.accel",
            Some("m/s2"),
            l.accel_m_s2,
            Positive,
            Tunable,
            "Maximum |dv/dt| [m/s^2]",
        ),
        par(
            &mut t,
            "limit.alpha",
            Some("rad/s2"),
            l.alpha_rad_s2,
            Positive,
            Tunable,
            "Maximum |d omega/dt| [rad/s^2]",
        ),
    ];
    let ld = Lidar::with_beams(beams);
    let lidar = [
        par(
            &mut t,
            "lidar.angle_min",
            rad,
            ld.angle_min_rad,
            Closed(-2.0 * PI, 2.0 * PI),
            Fixed,
            "Angle of beam 1 in the lidar frame [rad]",
        ),
        par(
            &mut t,
            "lidar.angle_increment",
            rad,
            ld.angle_increment_rad,
            Closed(f64::MIN_POSITIVE, 2.0 * PI),
            Fixed,
            "Angle between adjacent beams [rad]",
        ),
        par(
            &mut t,
            "lidar.range_min",
            m,
            ld.range_min_m,
            NonNegative,
            Fixed,
            "Ranges below this are no return [m]",
        ),
        par(
            &mut t,
            "lidar.range_max",
            m,
            ld.range_max_m,
            Positive,
            Fixed,
            "Ranges above this are no return [m]",
        ),
        par(
            &mut t,
            "lidar.mount.x",
            m,
            0.0,
            Finite,
            Fixed,
            "Lidar frame x in the base frame [m]",
        ),
        par(
            &mut t,
            "lidar.mount.y",
            m,
            0.0,
            Finite,
            Fixed,
            "Lidar frame y in the base frame [m]",
        ),
        par(
            &mut t,
            "lidar.mount.yaw",
            rad,
            0.0,
            Finite,
            Fixed,
            "Lidar frame yaw in the base frame [rad]",
        ),
        par(
            &mut t,
            "lidar.cluster_gap",
            m,
            ld.cluster_gap_m,
            Positive,
            Tunable,
            "Adjacent returns closer than this form one obstacle [m]",
        ),
    ];
    let p = Planner::default();
    let step_max = par(
        &mut t,
        "apf.step_max",
        m,
        p.step_max_m,
        Positive,
        Tunable,
        "Largest distance from the robot to a middle goal [m]",
    );
    let repulsion = t.integer_parameter(
        "apf.repulsion",
        0,
        (0, 1),
        Tunable,
        "Repulsive field: 0 classic (eqs. 8-9), 1 Ge-Cui goal-distance scaled",
    );
    let ge_cui_exponent = par(
        &mut t,
        "apf.ge_cui_exponent",
        None,
        p.ge_cui_exponent,
        Closed(0.0, 10.0),
        Tunable,
        "Ge-Cui exponent n of the goal distance [1]",
    );
    let goal_tol = [
        par(
            &mut t,
            "goal.tolerance",
            m,
            p.goal_tolerance_m,
            Positive,
            Tunable,
            "Arrival: position error at most this; then the final rotation [m]",
        ),
        par(
            &mut t,
            "goal.heading_tolerance",
            rad,
            p.goal_heading_tolerance_rad,
            Closed(f64::MIN_POSITIVE, PI),
            Tunable,
            "Arrival: heading error at most this [rad]",
        ),
    ];
    let stuck = [
        par(
            &mut t,
            "stuck.window",
            Some("s"),
            p.stuck_window_s,
            Positive,
            Tunable,
            "Stuck when the goal distance has not shrunk by stuck.progress within this time [s]",
        ),
        par(
            &mut t,
            "stuck.progress",
            m,
            p.stuck_progress_m,
            NonNegative,
            Tunable,
            "Progress required within stuck.window [m]",
        ),
    ];
    let filter_enabled = t.boolean_parameter("filter.enabled", true, Tunable, "QP velocity filter on (wheel, speed and acceleration limits, safety rows); off: the polar command goes to the wheels unlimited");
    let fd = navigator::params::FilterParams::default();
    let filter = [
        par(
            &mut t,
            "filter.weight_v",
            Some("s2/m2"),
            fd.weight_v,
            NonNegative,
            Tunable,
            "QP filter weight of (v - v_des)^2 [s^2/m^2]",
        ),
        par(
            &mut t,
            "filter.weight_omega",
            Some("s2/rad2"),
            fd.weight_omega,
            NonNegative,
            Tunable,
            "QP filter weight of (omega - omega_des)^2 [s^2/rad^2]",
        ),
        par(
            &mut t,
            "filter.weight_curvature",
            None,
            fd.weight_curvature,
            NonNegative,
            Tunable,
            "QP filter weight of the distance from the ray through the desired command: keeps the curvature omega/v [1]",
        ),
        par(
            &mut t,
            "filter.cbf_gamma",
            Some("1/s"),
            fd.cbf_gamma,
            Positive,
            Tunable,
            "Safety rows: decay rate gamma of the barrier, dh/dt >= -gamma*h [1/s]",
        ),
        par(
            &mut t,
            "filter.lookahead",
            m,
            fd.lookahead_m,
            Positive,
            Tunable,
            "Safety rows: look-ahead distance of the safety point ahead of the base [m]",
        ),
        par(
            &mut t,
            "filter.d_safe",
            m,
            fd.d_safe_m,
            Positive,
            Tunable,
            "Safety rows: distance the safety point keeps from every obstacle return [m]",
        ),
    ];
    let filter_cbf = t.boolean_parameter(
        "filter.cbf",
        fd.cbf,
        Tunable,
        "Safety rows (control barrier function) in the QP filter",
    );
    let filter_status = t.integer_output("filter.status", "0 passed through, 1 solved, 2 a row relaxed (safety kept over the acceleration limits), 3 solver failure: braking, 4 filter disabled");
    let filter_slack = t.real_output(
        "filter.slack",
        None,
        "Largest slack of the QP filter's solve; non-zero: a row was relaxed",
    );
    let ed = navigator::params::EscapeParams::default();
    let escape_enabled = t.boolean_parameter(
        "escape.enabled",
        ed.enabled,
        Tunable,
        "Local-minimum escape on (a navigation function on a map of the scans takes over when the field is trapped); off: the paper's plain method",
    );
    let escape = [
        par(
            &mut t,
            "escape.window",
            Some("s"),
            ed.window_s,
            Positive,
            Tunable,
            "A trap: the goal distance has not shrunk by stuck.progress for this long [s]",
        ),
        par(
            &mut t,
            "escape.cell",
            m,
            ed.cell_m,
            Closed(0.02, 1.0),
            Tunable,
            "Map cell side; a new goal starts a new map [m]",
        ),
        par(
            &mut t,
            "escape.margin",
            m,
            ed.margin_m,
            Closed(0.0, 100.0),
            Tunable,
            "The map covers the box around start and goal grown by this on each side [m]",
        ),
        par(
            &mut t,
            "escape.map_range",
            m,
            ed.map_range_m,
            Positive,
            Tunable,
            "Returns farther than this are not mapped [m]",
        ),
        par(
            &mut t,
            "escape.inflation",
            m,
            ed.inflation_m,
            Closed(0.0, 5.0),
            Tunable,
            "Clearance a planned escape path keeps from mapped returns [m]",
        ),
        par(
            &mut t,
            "escape.band",
            m,
            ed.band_m,
            Closed(0.0, 5.0),
            Tunable,
            "Width of the costlier band beyond the inflation, which centres paths in gaps [m]",
        ),
        par(
            &mut t,
            "escape.leave",
            m,
            ed.leave_m,
            NonNegative,
            Tunable,
            "Back to the plain field once the goal distance is this far below the trap's best and the segment to the goal is clear [m]",
        ),
        par(
            &mut t,
            "escape.budget",
            Some("s"),
            ed.budget_s,
            Positive,
            Tunable,
            "Most time spent escaping for one goal; then status.code 2 and a stop [s]",
        ),
        par(
            &mut t,
            "escape.replan",
            Some("s"),
            ed.replan_s,
            NonNegative,
            Tunable,
            "Shortest time between two plans while the map grows [s]",
        ),
    ];
    let refs = Refs {
        escape_enabled,
        escape,
        odom,
        goal,
        lidar_first,
        wheel,
        cmd,
        polar_cmd,
        polar,
        mid,
        force,
        attractive,
        repulsive,
        obstacle_distance,
        obstacle_count,
        status,
        filter_active,
        gains,
        robot,
        limits,
        lidar,
        step_max,
        repulsion,
        ge_cui_exponent,
        goal_tol,
        stuck,
        filter_enabled,
        filter,
        filter_cbf,
        filter_status,
        filter_slack,
    };
    (t.finish(), refs)
}

/// The FMU's description for `beams` lidar beams (what the packager writes as XML).
pub fn description(beams: usize) -> Description {
    describe(table(beams).0)
}

/// The description around a variable table: what the XML and the binary both use.
fn describe(vars: Vec<Variable>) -> Description {
    Description::new(
        MODEL_IDENTIFIER,
        MODEL_IDENTIFIER,
        "Kobuki navigator: artificial potential field middle goals followed by a polar-coordinate feedback law, from lidar and odometry to wheel speeds",
        env!("CARGO_PKG_VERSION"),
        Some(DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 30.0,
            step_size_s: 0.05,
        }),
        vars,
    )
}

/// The build configuration in `resources/navigator.cfg`: the beam count, and start values
/// that replace the parameters' defaults (a tuned FMU carries its gains this way).
///
/// ```text
/// beams = 360
/// start.k_rho = 0.62
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Lidar beams, [1, MAX_BEAMS].
    pub beams: usize,
    /// Parameter start values by FMU name, in file order.
    pub starts: Vec<(String, f64)>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            beams: DEFAULT_BEAMS,
            starts: Vec::new(),
        }
    }
}

impl Config {
    /// The default configuration for `beams` beams.
    pub fn with_beams(beams: usize) -> Self {
        Self {
            beams,
            starts: Vec::new(),
        }
    }

    /// Parses the file's text; `origin` names it in errors (`origin:line: …`).
    pub fn parse(text: &str, origin: &str) -> Result<Self, String> {
        let mut cfg = Self::default();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let at = format!("{origin}:{}", n + 1);
            let (k, v) = line
                .split_once('=')
                .ok_or_else(|| format!("{at}: expected `key = value`, found `{line}`"))?;
            let (k, v) = (k.trim(), v.trim());
            if k == "beams" {
                cfg.beams = v
                    .parse::<usize>()
                    .ok()
                    .filter(|b| (1..=MAX_BEAMS).contains(b))
                    .ok_or_else(|| {
                        format!("{at}: beams = {v} is invalid: valid range is [1, {MAX_BEAMS}]")
                    })?;
            } else if let Some(name) = k.strip_prefix("start.") {
                let value = v
                    .parse::<f64>()
                    .map_err(|_| format!("{at}: {k} = {v} is not a number"))?;
                cfg.starts.push((name.to_string(), value));
            } else {
                return Err(format!(
                    "{at}: unknown key `{k}` (known: beams, start.<parameter>)"
                ));
            }
        }
        // The names and values are checked against the variable table.
        let mut vars = table(cfg.beams).0;
        apply_starts(&mut vars, &cfg.starts).map_err(|e| format!("{origin}: {e}"))?;
        Ok(cfg)
    }

    /// The file's text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "# KobukiNavigator build configuration, read at fmi2Instantiate\nbeams = {}\n",
            self.beams
        );
        for (name, v) in &self.starts {
            s.push_str(&format!("start.{name} = {v:?}\n"));
        }
        s
    }

    /// The FMU's description with these start values.
    pub fn description(&self) -> Result<Description, String> {
        let mut vars = table(self.beams).0;
        apply_starts(&mut vars, &self.starts)?;
        Ok(describe(vars))
    }
}

/// Replaces the start values of Real and Boolean parameters (Booleans as 0 or 1). Every name
/// must be a parameter and every value in its valid range.
fn apply_starts(vars: &mut [Variable], starts: &[(String, f64)]) -> Result<(), String> {
    use fmi2_shell::variables::{Causality, Kind};
    for (name, value) in starts {
        let var = vars
            .iter_mut()
            .find(|v| v.name == *name && v.causality == Causality::Parameter)
            .ok_or_else(|| format!("start value for `{name}`: no such parameter"))?;
        match &mut var.kind {
            Kind::Real { start, valid, .. } => {
                if !valid.accepts(*value) {
                    return Err(format!(
                        "start value `{name}` = {value} is invalid: valid range is {}",
                        valid.describe()
                    ));
                }
                *start = Some(*value);
            }
            Kind::Boolean { start, .. } if *value == 0.0 || *value == 1.0 => {
                *start = Some(*value == 1.0);
            }
            _ => {
                return Err(format!(
                    "start value `{name}` = {value} is invalid: a Real, or 0/1 for a Boolean"
                ));
            }
        }
    }
    Ok(())
}

/// Reads `resources/navigator.cfg`; the default configuration without one.
pub fn read_config(resources: Option<&Path>) -> Result<Config, String> {
    let Some(dir) = resources else {
        return Ok(Config::default());
    };
    let path = dir.join(CONFIG_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => Config::parse(&text, &path.display().to_string()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Config::default()),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// The text of `resources/navigator.cfg` for `beams` beams and default start values.
pub fn config_text(beams: usize) -> String {
    Config::with_beams(beams).text()
}

/// The navigator bound to the FMI shell.
#[derive(Clone, Debug)]
pub struct NavigatorFmu {
    refs: Refs,
    beams: usize,
    nav: Navigator,
}

impl NavigatorFmu {
    /// The parameters as currently set in the store.
    fn params(&self, s: &Store) -> Params {
        let r = &self.refs;
        let v = |x: RealRef| s.real(x);
        Params {
            gains: Gains {
                k_rho: v(r.gains[0]),
                k_alpha: v(r.gains[1]),
                k_beta: v(r.gains[2]),
                zeta: v(r.gains[3]),
                eta: v(r.gains[4]),
                q_star_m: v(r.gains[5]),
            },
            robot: Robot {
                wheel_radius_m: v(r.robot[0]),
                wheel_separation_m: v(r.robot[1]),
                radius_m: v(r.robot[2]),
            },
            limits: Limits {
                v_max_m_s: v(r.limits[0]),
                omega_max_rad_s: v(r.limits[1]),
                wheel_max_rad_s: v(r.limits[2]),
                accel_m_s2: v(r.limits[3]),
                alpha_rad_s2: v(r.limits[4]),
            },
            lidar: Lidar {
                angle_min_rad: v(r.lidar[0]),
                angle_increment_rad: v(r.lidar[1]),
                range_min_m: v(r.lidar[2]),
                range_max_m: v(r.lidar[3]),
                mount: Pose2::new(v(r.lidar[4]), v(r.lidar[5]), v(r.lidar[6])),
                cluster_gap_m: v(r.lidar[7]),
            },
            planner: Planner {
                step_max_m: v(r.step_max),
                ge_cui_exponent: v(r.ge_cui_exponent),
                repulsion: if s.integer(r.repulsion) == 1 {
                    Repulsion::GeCui
                } else {
                    Repulsion::Classic
                },
                goal_tolerance_m: v(r.goal_tol[0]),
                goal_heading_tolerance_rad: v(r.goal_tol[1]),
                stuck_window_s: v(r.stuck[0]),
                stuck_progress_m: v(r.stuck[1]),
            },
            filter_enabled: s.boolean(r.filter_enabled),
            filter: navigator::params::FilterParams {
                weight_v: v(r.filter[0]),
                weight_omega: v(r.filter[1]),
                weight_curvature: v(r.filter[2]),
                cbf: s.boolean(r.filter_cbf),
                cbf_gamma: v(r.filter[3]),
                lookahead_m: v(r.filter[4]),
                d_safe_m: v(r.filter[5]),
            },
            escape: navigator::params::EscapeParams {
                enabled: s.boolean(r.escape_enabled),
                window_s: v(r.escape[0]),
                cell_m: v(r.escape[1]),
                margin_m: v(r.escape[2]),
                map_range_m: v(r.escape[3]),
                inflation_m: v(r.escape[4]),
                band_m: v(r.escape[5]),
                leave_m: v(r.escape[6]),
                budget_s: v(r.escape[7]),
                replan_s: v(r.escape[8]),
            },
        }
    }

    /// Validates and applies the store's parameters.
    fn apply_params(&mut self, s: &Store) -> Result<(), Error> {
        let p = self.params(s);
        self.nav
            .set_params(p)
            .map_err(|e| Error::Model(e.to_string()))
    }
}

impl Model for NavigatorFmu {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;

    fn instantiate(resources: Option<&Path>) -> Result<(Self, Description), String> {
        let cfg = read_config(resources)?;
        let beams = cfg.beams;
        let (mut vars, refs) = table(beams);
        apply_starts(&mut vars, &cfg.starts)?;
        let desc = describe(vars);
        let nav = Navigator::new(Params::with_beams(beams)).map_err(|e| e.to_string())?;
        Ok((Self { refs, beams, nav }, desc))
    }

    fn initialize(&mut self, store: &mut Store) -> Result<Report, Error> {
        self.apply_params(store)?;
        self.nav.reset();
        let range_max = self.nav.params().lidar.range_max_m;
        store.set_real(self.refs.obstacle_distance, range_max);
        Ok(Report::ok())
    }

    fn do_step(&mut self, store: &mut Store, _t_s: f64, h_s: f64) -> Result<Report, Error> {
        self.apply_params(store)?;
        let r = self.refs;
        let pose =
            |p: [RealRef; 3]| Pose2::new(store.real(p[0]), store.real(p[1]), store.real(p[2]));
        let odom = pose(r.odom);
        let goal = pose(r.goal);
        let out = self
            .nav
            .step(odom, goal, store.real_slice(r.lidar_first, self.beams), h_s);
        let mut report = Report::ok();
        if out.status == Status::InvalidInput {
            let names = [
                "odom.x",
                "odom.y",
                "odom.theta",
                "goal.x",
                "goal.y",
                "goal.theta",
            ];
            let values = [odom.x, odom.y, odom.theta, goal.x, goal.y, goal.theta];
            for (n, v) in names.iter().zip(values) {
                if !v.is_finite() {
                    report.warnings.push(format!(
                        "input `{n}` = {v} is invalid: valid range is finite; safe stop (zero wheel speeds, status.code = 3)"
                    ));
                }
            }
        }
        let f = out.field.total();
        let mut reals = [
            (r.wheel[0], out.wheels.left_rad_s),
            (r.wheel[1], out.wheels.right_rad_s),
            (r.cmd[0], out.command.v_m_s),
            (r.cmd[1], out.command.omega_rad_s),
            (r.polar_cmd[0], out.polar_command.v_m_s),
            (r.polar_cmd[1], out.polar_command.omega_rad_s),
            (r.polar[0], out.polar.rho_m),
            (r.polar[1], out.polar.alpha_rad),
            (r.polar[2], out.polar.beta_rad),
            (r.mid[0], out.target.x),
            (r.mid[1], out.target.y),
            (r.mid[2], out.target.theta),
            (r.force[0], f.x),
            (r.force[1], f.y),
            (r.attractive[0], out.field.attractive.x),
            (r.attractive[1], out.field.attractive.y),
            (r.repulsive[0], out.field.repulsive.x),
            (r.repulsive[1], out.field.repulsive.y),
            (r.obstacle_distance, out.obstacle_distance_m),
            (r.filter_slack, out.filter_slack),
        ];
        let mut status = out.status.code();
        if reals.iter().any(|(_, v)| !v.is_finite()) {
            // Finite inputs so large that the arithmetic overflows (e.g. |goal - odom| near
            // 1e308): no output may be non-finite (some importers stop on one), so this is
            // the invalid-input safe stop.
            report.warnings.push(
                "inputs so large that the navigator's arithmetic overflows: safe stop (zero wheel speeds, status.code = 3)".into(),
            );
            let range_max = self.nav.params().lidar.range_max_m;
            for (x, v) in &mut reals {
                *v = if *x == r.obstacle_distance {
                    range_max
                } else {
                    0.0
                };
            }
            status = Status::InvalidInput.code();
        }
        for (x, v) in reals {
            store.set_real(x, v);
        }
        store.set_integer(r.obstacle_count, self.nav.obstacles().len() as i32);
        store.set_integer(r.status, status);
        store.set_boolean(r.filter_active, out.filter_active);
        store.set_integer(r.filter_status, out.filter_status as i32);
        if out.filter_status == navigator::filter::FilterStatus::Fallback {
            report.warnings.push("filter: the QP solver failed; braking within the acceleration limits (filter.status = 3)".into());
        }
        Ok(report)
    }

    fn reset(&mut self) {
        self.nav.reset();
    }

    fn save(&self, out: &mut Vec<u8>) {
        self.nav.save(out);
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.nav.load(bytes).map_err(|message| Error::Argument {
            function: "fmi2DeSerializeFMUstate",
            message,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_file_sets_beams_and_start_values_and_bad_files_are_named() {
        let dir = std::env::temp_dir().join(format!("kobuki-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(read_config(None).unwrap(), Config::default());
        assert_eq!(
            read_config(Some(&dir)).unwrap().beams,
            360,
            "no file: the default"
        );
        std::fs::write(dir.join(CONFIG_FILE), config_text(720)).unwrap();
        assert_eq!(read_config(Some(&dir)).unwrap().beams, 720);
        let tuned = Config {
            beams: 360,
            starts: vec![("k_rho".into(), 0.61), ("escape.enabled".into(), 0.0)],
        };
        std::fs::write(dir.join(CONFIG_FILE), tuned.text()).unwrap();
        assert_eq!(read_config(Some(&dir)).unwrap(), tuned);
        let desc = tuned.description().unwrap();
        assert_eq!(
            desc.guid,
            description(360).guid,
            "start values keep the GUID"
        );
        for (text, needle) in [
            (
                "beams = 0\n",
                "navigator.cfg:1: beams = 0 is invalid: valid range is [1, 8192]",
            ),
            ("colour = red\n", "navigator.cfg:1: unknown key `colour`"),
            (
                "beams = 360\nstart.k_rho = fast\n",
                "navigator.cfg:2: start.k_rho = fast is not a number",
            ),
            (
                "start.k_gamma = 1\n",
                "start value for `k_gamma`: no such parameter",
            ),
            (
                "start.k_beta = 0.5\n",
                "start value `k_beta` = 0.5 is invalid: valid range is < 0",
            ),
            ("start.wheel.left = 1\n", "no such parameter"),
        ] {
            std::fs::write(dir.join(CONFIG_FILE), text).unwrap();
            let e = read_config(Some(&dir)).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_guid_follows_the_structure_not_the_start_values() {
        let a = description(360);
        assert_eq!(a.guid, description(360).guid);
        assert_ne!(a.guid, description(720).guid);
        let (_, b) = NavigatorFmu::instantiate(None).unwrap();
        assert_eq!(a.guid, b.guid, "binary and packager agree");
    }
}
