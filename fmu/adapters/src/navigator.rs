//! The navigator as an FMI model: its variable table and its step.
//!
//! The parameters come from the navigator's own [`navigator::params::TABLE`]; this module
//! adds the inputs and outputs around them.

use std::path::Path;

use fmi_shell::variables::{BoolRef, IntRef, RealRef, TableBuilder, Valid, Variability, Variable};
use fmi_shell::{DefaultExperiment, Description, Error, Model, Report, Store};

use crate::config::{Layout, apply_starts};
use navigator::geometry::{Planar, pose2};
use navigator::params::table::{self, Access};
use navigator::params::{Range, Spec, TABLE};
use navigator::{Navigator, Params, Status};

/// The FMU's `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "KobukiNavigator";
/// The pose inputs, odometry then goal, in their value-reference order.
pub const POSE_INPUTS: [&str; 6] = [
    "odom.x",
    "odom.y",
    "odom.theta",
    "goal.x",
    "goal.y",
    "goal.theta",
];
/// The configuration file the packager writes into `resources/`.
pub const CONFIG_FILE: &str = "navigator.cfg";

/// Slots of every variable in the store.
#[derive(Clone, Debug)]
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
    filter_status: IntRef,
    filter_slack: RealRef,
    /// One slot per row of the navigator's parameter table, in its order.
    params: Box<[Slot]>,
}

/// Where a parameter lives in the store, with the table's setter for it.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Real(RealRef, fn(&mut Params, f64)),
    Boolean(BoolRef, fn(&mut Params, bool)),
    Integer(IntRef, fn(&mut Params, i32)),
}

/// Declares one parameter of the table, with its default from `base`.
fn declare(t: &mut TableBuilder, row: &Spec, base: &Params) -> Slot {
    let var = match row.variability {
        table::Variability::Fixed => Variability::Fixed,
        table::Variability::Tunable => Variability::Tunable,
    };
    let (name, d) = (row.name, row.description);
    match row.access {
        Access::Real {
            unit,
            range,
            get,
            set,
        } => Slot::Real(
            t.real_parameter(name, unit, get(base), valid(range), var, d),
            set,
        ),
        Access::Boolean { get, set } => {
            Slot::Boolean(t.boolean_parameter(name, get(base), var, d), set)
        }
        Access::Choice { max, get, set } => {
            Slot::Integer(t.integer_parameter(name, get(base), (0, max), var, d), set)
        }
    }
}

/// The shell's valid set for a table range. `(0, b]` is `[smallest normal positive, b]`;
/// the table has no other open bound (a positive `a` would take its next double).
fn valid(range: Range) -> Valid {
    match range {
        Range::Finite => Valid::Finite,
        Range::Positive => Valid::Positive,
        Range::NonNegative => Valid::NonNegative,
        Range::Negative => Valid::Negative,
        Range::Closed(a, b) => Valid::Closed(a, b),
        Range::OpenClosed(0.0, b) => Valid::Closed(f64::MIN_POSITIVE, b),
        Range::OpenClosed(a, b) => Valid::Closed(f64::from_bits(a.to_bits() + 1), b),
    }
}

/// Builds the variable table for `beams` lidar beams. The order of declaration fixes the
/// value references; names and units follow the project's interface contract.
fn table(beams: usize) -> (Vec<Variable>, Refs) {
    use Valid::*;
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
    let lidar_first = t.real_input_array(
        "lidar.range",
        beams,
        m,
        0.0,
        Any,
        "Lidar range of this beam [m]; inf, NaN, 0, or outside [range_min, range_max]: no return",
    );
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

    // The parameters, in the table's order. The interface of version 0.1 declared the two
    // filter outputs among them, after `filter.cbf`; they keep their value references.
    let base = Params::with_beams(beams);
    let mut params = Vec::with_capacity(TABLE.len());
    let mut filter_outputs = None;
    for row in TABLE {
        params.push(declare(&mut t, row, &base));
        if row.name == "filter.cbf" {
            filter_outputs = Some((
                t.integer_output("filter.status", "0 passed through, 1 solved, 2 a row relaxed (safety kept over the acceleration limits), 3 solver failure: braking, 4 filter disabled"),
                t.real_output(
                    "filter.slack",
                    None,
                    "Largest slack of the QP filter's solve; non-zero: a row was relaxed",
                ),
            ));
        }
    }
    let (filter_status, filter_slack) = filter_outputs.expect("the table has filter.cbf");
    let refs = Refs {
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
        filter_status,
        filter_slack,
        params: params.into_boxed_slice(),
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

/// How the description follows from `resources/navigator.cfg`.
pub const LAYOUT: Layout = Layout {
    file: CONFIG_FILE,
    table: |beams| table(beams).0,
    describe,
};

/// The navigator bound to the FMI shell.
#[derive(Clone, Debug)]
pub struct NavigatorFmu {
    refs: Refs,
    beams: usize,
    nav: Navigator,
    /// The bits of every parameter slot as last applied to `nav`, in table order; `None`
    /// before the first apply. A step whose parameters are unchanged skips building and
    /// validating them again.
    applied: Option<Vec<u64>>,
}

impl NavigatorFmu {
    /// The parameters as currently set in the store.
    fn params(&self, s: &Store) -> Params {
        let mut p = Params::with_beams(self.beams);
        for slot in &self.refs.params {
            match *slot {
                Slot::Real(r, set) => set(&mut p, s.real(r)),
                Slot::Boolean(r, set) => set(&mut p, s.boolean(r)),
                Slot::Integer(r, set) => set(&mut p, s.integer(r)),
            }
        }
        p
    }

    /// Validates and applies the store's parameters, unless they are the ones applied
    /// last. Invalid parameters are not recorded as applied, so every step reports them
    /// until they are corrected.
    fn apply_params(&mut self, s: &Store) -> Result<(), Error> {
        let bits = |slot: &Slot| match *slot {
            Slot::Real(r, _) => s.real(r).to_bits(),
            Slot::Boolean(r, _) => u64::from(s.boolean(r)),
            Slot::Integer(r, _) => u64::from(s.integer(r) as u32),
        };
        if let Some(applied) = &self.applied
            && applied
                .iter()
                .zip(&self.refs.params)
                .all(|(a, slot)| *a == bits(slot))
        {
            return Ok(());
        }
        let p = self.params(s);
        self.nav.set_params(p).map_err(Error::model)?;
        self.applied = Some(self.refs.params.iter().map(bits).collect());
        Ok(())
    }
}

impl Model for NavigatorFmu {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;

    fn instantiate(resources: Option<&Path>) -> Result<(Self, Description), Error> {
        let cfg = LAYOUT.read(resources).map_err(Error::model)?;
        let beams = cfg.beams;
        let (mut vars, refs) = table(beams);
        apply_starts(&mut vars, &cfg.starts).map_err(Error::model)?;
        let desc = describe(vars);
        let nav = Navigator::new(Params::with_beams(beams)).map_err(Error::model)?;
        Ok((
            Self {
                refs,
                beams,
                nav,
                applied: None,
            },
            desc,
        ))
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
        let r = &self.refs;
        let raw = |p: [RealRef; 3]| [store.real(p[0]), store.real(p[1]), store.real(p[2])];
        let (o, g) = (raw(r.odom), raw(r.goal));
        let odom = pose2(o[0], o[1], o[2]);
        let goal = pose2(g[0], g[1], g[2]);
        let out = self
            .nav
            .step(odom, goal, store.real_slice(r.lidar_first, self.beams), h_s);
        let mut report = Report::ok();
        if out.status == Status::InvalidInput {
            let values = [o[0], o[1], o[2], g[0], g[1], g[2]];
            for (n, v) in POSE_INPUTS.iter().zip(values) {
                if !v.is_finite() {
                    report.warnings.push(format!(
                        "input `{n}` = {v} is invalid: valid range is finite; safe stop (zero wheel speeds, status.code = 3)"
                    ));
                }
            }
            if report.warnings.is_empty() {
                report.warnings.push(
                    "inputs so large that the navigator's arithmetic overflows: safe stop (zero wheel speeds, status.code = 3)".into(),
                );
            }
        }
        let f = out.field.total();
        let reals = [
            (r.wheel[0], out.wheels.left_rad_s),
            (r.wheel[1], out.wheels.right_rad_s),
            (r.cmd[0], out.command.v_m_s),
            (r.cmd[1], out.command.omega_rad_s),
            (r.polar_cmd[0], out.polar_command.v_m_s),
            (r.polar_cmd[1], out.polar_command.omega_rad_s),
            (r.polar[0], out.polar.rho_m),
            (r.polar[1], out.polar.alpha_rad),
            (r.polar[2], out.polar.beta_rad),
            (r.mid[0], out.target.x()),
            (r.mid[1], out.target.y()),
            (r.mid[2], out.target.theta()),
            (r.force[0], f.x),
            (r.force[1], f.y),
            (r.attractive[0], out.field.attractive.x),
            (r.attractive[1], out.field.attractive.y),
            (r.repulsive[0], out.field.repulsive.x),
            (r.repulsive[1], out.field.repulsive.y),
            (r.obstacle_distance, out.obstacle_distance_m),
            (r.filter_slack, out.filter_slack),
        ];
        for (x, v) in reals {
            store.set_real(x, v);
        }
        store.set_integer(r.obstacle_count, self.nav.obstacles().len() as i32);
        store.set_integer(r.status, out.status.code());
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
        self.nav.load(bytes).map_err(Error::model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    #[test]
    fn config_file_sets_beams_and_start_values_and_bad_files_are_named() {
        let dir = std::env::temp_dir().join(format!("kobuki-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(LAYOUT.read(None).unwrap(), Config::default());
        assert_eq!(
            LAYOUT.read(Some(&dir)).unwrap().beams,
            360,
            "no file: the default"
        );
        std::fs::write(
            dir.join(CONFIG_FILE),
            Config::with_beams(720).text(MODEL_IDENTIFIER),
        )
        .unwrap();
        assert_eq!(LAYOUT.read(Some(&dir)).unwrap().beams, 720);
        let tuned = Config {
            beams: 360,
            starts: vec![("k_rho".into(), 0.61), ("escape.enabled".into(), 0.0)],
        };
        std::fs::write(dir.join(CONFIG_FILE), tuned.text(MODEL_IDENTIFIER)).unwrap();
        assert_eq!(LAYOUT.read(Some(&dir)).unwrap(), tuned);
        let desc = LAYOUT.configured(&tuned).unwrap();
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
            let e = LAYOUT.read(Some(&dir)).unwrap_err().to_string();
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
