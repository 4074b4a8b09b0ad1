//! The navigator as an FMI model: its variable table and its step.
//!
//! The inputs and outputs come from the navigator's interface table
//! ([`navigator::interface::PORTS`]) and the parameters from its parameter table
//! ([`navigator::params::TABLE`]); this module binds both to the shell's store.

use std::path::Path;

use fmi_shell::variables::{BoolRef, IntRef, RealRef, TableBuilder, Valid, Variability, Variable};
use fmi_shell::{Description, Error, Model, Report, Store};

use crate::config::Layout;
use navigator::geometry::pose2;
use navigator::interface::{Kind, OBSTACLE_DISTANCE, PORTS, POSE_INPUTS, Read, read};
use navigator::params::table::{self, Access as ParamAccess};
use navigator::params::{Range, Spec, TABLE};
use navigator::{Navigator, Params, Status, StepOutput};

pub use navigator::interface::MODEL_IDENTIFIER;
/// The configuration file the packager writes into `resources/`.
pub const CONFIG_FILE: &str = "navigator.cfg";

/// Slots of every variable in the store (what the model reads and writes; opaque to
/// other crates).
#[derive(Clone, Debug)]
pub struct Refs {
    /// The pose inputs, in [`POSE_INPUTS`] order.
    pose: [RealRef; 6],
    lidar_first: RealRef,
    /// `obstacle.distance`, which initialisation sets to `lidar.range_max`.
    obstacle_distance: RealRef,
    /// One slot per output row of the interface table, in its order.
    outputs: Box<[Output]>,
    /// One slot per row of the navigator's parameter table, in its order.
    params: Box<[Slot]>,
}

/// Where an output lives in the store, with the interface table's accessor for it.
#[derive(Clone, Copy, Debug)]
enum Output {
    Real(RealRef, fn(&Navigator, &StepOutput) -> f64),
    Integer(IntRef, fn(&Navigator, &StepOutput) -> i32),
    Boolean(BoolRef, fn(&Navigator, &StepOutput) -> bool),
    RealArray(RealRef, usize, fn(&Navigator, &StepOutput, &mut [f64])),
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
        ParamAccess::Real {
            unit,
            range,
            get,
            set,
        } => Slot::Real(
            t.real_parameter(name, unit, get(base), valid(range), var, d),
            set,
        ),
        ParamAccess::Boolean { get, set } => {
            Slot::Boolean(t.boolean_parameter(name, get(base), var, d), set)
        }
        ParamAccess::Choice { max, get, set } => {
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

/// Builds the variable table for `beams` lidar beams: the interface table's rows at their
/// value references, the parameter table's rows, in order, at every other one.
fn table(beams: usize) -> (Vec<Variable>, Refs) {
    let mut t = TableBuilder::new();
    let base = Params::with_beams(beams);
    let mut params = TABLE.iter();
    let mut param_slots = Vec::with_capacity(TABLE.len());
    let mut pose = [RealRef(0); 6];
    let (mut lidar_first, mut obstacle_distance) = (None, None);
    let mut outputs = Vec::with_capacity(PORTS.len());
    for port in &PORTS {
        let vr = port.vr(beams) as usize;
        while t.len() < vr {
            let row = params
                .next()
                .unwrap_or_else(|| panic!("no parameter left for the gap before `{}`", port.name));
            param_slots.push(declare(&mut t, row, &base));
        }
        assert_eq!(
            t.len(),
            vr,
            "`{}` claims a taken value reference",
            port.name
        );
        let (name, unit, d) = (port.name, port.unit, port.description);
        match port.kind {
            Kind::Pose(i) => pose[i] = t.real_input(name, unit, 0.0, Valid::Any, d),
            Kind::Scan => {
                lidar_first = Some(t.real_input_array(name, beams, unit, 0.0, Valid::Any, d))
            }
            kind => match (kind, read(port)) {
                (_, Read::Real(get)) => {
                    let r = t.real_output(name, unit, d);
                    if port.vr == OBSTACLE_DISTANCE.vr {
                        obstacle_distance = Some(r);
                    }
                    outputs.push(Output::Real(r, get));
                }
                (_, Read::Integer(get)) => {
                    outputs.push(Output::Integer(t.integer_output(name, d), get))
                }
                (_, Read::Boolean(get)) => {
                    outputs.push(Output::Boolean(t.boolean_output(name, d), get))
                }
                (Kind::RealArray(len), Read::RealArray(fill)) => {
                    let first = t.real_output_array(name, len, unit, d);
                    outputs.push(Output::RealArray(first, len, fill));
                }
                (kind, _) => unreachable!("`{}`: a {kind:?} row read as an array", port.name),
            },
        }
    }
    param_slots.extend(params.map(|row| declare(&mut t, row, &base)));
    let refs = Refs {
        pose,
        lidar_first: lidar_first.expect("the interface table has the scan"),
        obstacle_distance: obstacle_distance.expect("the interface table has obstacle.distance"),
        outputs: outputs.into_boxed_slice(),
        params: param_slots.into_boxed_slice(),
    };
    (t.finish(), refs)
}

/// The FMU's description for `beams` lidar beams (what the packager writes as XML).
pub fn description(beams: usize) -> Description {
    LAYOUT.description(beams)
}

/// How the description follows from `resources/navigator.cfg`.
pub const LAYOUT: Layout<Refs> = Layout {
    model_identifier: MODEL_IDENTIFIER,
    description: "Kobuki navigator: artificial potential field middle goals followed by a polar-coordinate feedback law, from lidar and odometry to wheel speeds",
    stop_time_s: 30.0,
    file: CONFIG_FILE,
    table,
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
        let (beams, refs, desc) = LAYOUT.instantiate(resources).map_err(Error::model)?;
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
        let p = r.pose.map(|x| store.real(x));
        let odom = pose2(p[0], p[1], p[2]);
        let goal = pose2(p[3], p[4], p[5]);
        let out = self
            .nav
            .step(odom, goal, store.real_slice(r.lidar_first, self.beams), h_s);
        let mut report = Report::ok();
        if out.status == Status::InvalidInput {
            for (port, v) in POSE_INPUTS.iter().zip(p) {
                if !v.is_finite() {
                    report.warnings.push(format!(
                        "input `{}` = {v} is invalid: valid range is finite; safe stop (zero wheel speeds, status.code = 3)",
                        port.name
                    ));
                }
            }
            if report.warnings.is_empty() {
                report.warnings.push(
                    "inputs so large that the navigator's arithmetic overflows: safe stop (zero wheel speeds, status.code = 3)".into(),
                );
            }
        }
        for output in &r.outputs {
            match *output {
                Output::Real(x, get) => store.set_real(x, get(&self.nav, &out)),
                Output::Integer(x, get) => store.set_integer(x, get(&self.nav, &out)),
                Output::Boolean(x, get) => store.set_boolean(x, get(&self.nav, &out)),
                Output::RealArray(first, len, fill) => {
                    fill(&self.nav, &out, &mut store.reals[first.0..first.0 + len]);
                }
            }
        }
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
