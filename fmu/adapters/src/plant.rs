//! The Kobuki plant as an FMI model for the generic shell: `KobukiPlant.fmu`.
//!
//! Its variables mirror the navigator's in the other direction, so the two connect name to
//! name: inputs `wheel.left`, `wheel.right` (rad/s); outputs `odom.*`, `lidar.range[i]`,
//! plus the true pose `pose.*`, `collision` and `clearance`. The world is the file named by
//! the `world.file` parameter (absolute, or relative to the FMU's `resources/`), or
//! `resources/world.toml` when the parameter is empty; without either, the world is empty.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi_shell::variables::{
    BoolRef, IntRef, RealRef, StrRef, TableBuilder, Valid, Variability, Variable,
};
use fmi_shell::{Description, Error, Model, Report, Store};

use models::lidar::{Lidar, LidarSpec};
use models::plant::{Kobuki, KobukiParams};
use models::profile::{CommandDelay, Profile};
use models::raycast::RayCaster;
use models::world::{DistanceIndex, World};
use state_codec::{Reader, Writer};

use crate::config::Layout;

/// The plant FMU's `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "KobukiPlant";
/// The configuration file the packager writes into `resources/` (see [`crate::config`]).
pub const CONFIG_FILE: &str = "plant.cfg";
/// The world the packager puts into `resources/`.
pub const WORLD_FILE: &str = "world.toml";

/// What an input or output of the plant carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// A wheel speed command: 0 left, 1 right.
    Wheel(usize),
    /// An odometry output: 0 x, 1 y, 2 θ.
    Odom(usize),
    /// The lidar scan, one Real output per beam.
    Scan,
    /// A true-pose output: 0 x, 1 y, 2 θ.
    Pose(usize),
    /// True while the body overlaps an obstacle.
    Collision,
    /// The distance from the body's edge to the nearest obstacle.
    Clearance,
}

/// One input or output of the plant FMU. Its value reference is its position, counting
/// the scan's elements; the parameters follow.
#[derive(Clone, Copy, Debug)]
pub struct Port {
    /// The FMU variable's name.
    pub name: &'static str,
    /// Its unit; `None` for a Boolean.
    pub unit: Option<&'static str>,
    /// Its description in the XML and the docs.
    pub description: &'static str,
    /// What it carries.
    pub access: Access,
}

impl Port {
    /// True for the true pose, `collision` and `clearance`: the plant's truth, which no
    /// other model reads.
    pub const fn is_truth(&self) -> bool {
        matches!(
            self.access,
            Access::Pose(_) | Access::Collision | Access::Clearance
        )
    }
}

const fn port(
    name: &'static str,
    unit: Option<&'static str>,
    description: &'static str,
    access: Access,
) -> Port {
    Port {
        name,
        unit,
        description,
        access,
    }
}

/// Every input and output of the plant, in value-reference order: the navigator's names in
/// the other direction (wheel speeds in; odometry and the scan out), then the true pose,
/// `collision` and `clearance`.
pub const PORTS: [Port; 11] = {
    const M: Option<&str> = Some("m");
    const RAD: Option<&str> = Some("rad");
    const RAD_S: Option<&str> = Some("rad/s");
    [
        port(
            "wheel.left",
            RAD_S,
            "Left wheel speed command, positive forward [rad/s]; non-finite: 0",
            Access::Wheel(0),
        ),
        port(
            "wheel.right",
            RAD_S,
            "Right wheel speed command, positive forward [rad/s]; non-finite: 0",
            Access::Wheel(1),
        ),
        port(
            "odom.x",
            M,
            "Odometry x from the wheel encoders [m]",
            Access::Odom(0),
        ),
        port("odom.y", M, "Odometry y [m]", Access::Odom(1)),
        port("odom.theta", RAD, "Odometry heading [rad]", Access::Odom(2)),
        port(
            "lidar.range",
            M,
            "Lidar range of this beam [m]; lidar.no_return (default 0): no return",
            Access::Scan,
        ),
        port("pose.x", M, "True x position [m]", Access::Pose(0)),
        port("pose.y", M, "True y position [m]", Access::Pose(1)),
        port("pose.theta", RAD, "True heading [rad]", Access::Pose(2)),
        port(
            "collision",
            None,
            "True while the robot's body overlaps an obstacle",
            Access::Collision,
        ),
        port(
            "clearance",
            M,
            "Distance from the robot's edge to the nearest obstacle; negative: overlap [m]",
            Access::Clearance,
        ),
    ]
};

/// Slots of every variable in the store (what the model reads and writes; opaque to
/// other crates).
#[derive(Clone, Copy, Debug)]
pub struct Refs {
    wheel: [RealRef; 2],
    odom: [RealRef; 3],
    lidar_first: RealRef,
    pose: [RealRef; 3],
    collision: BoolRef,
    clearance: RealRef,
    start: [RealRef; 3],
    world_file: StrRef,
    plant: [RealRef; 4],
    quantize: BoolRef,
    slip_std: RealRef,
    lidar: [RealRef; 9],
    seed: IntRef,
    no_return: RealRef,
    profile: IntRef,
}

fn table(beams: usize) -> (Vec<Variable>, Refs) {
    use Valid::*;
    use Variability::Fixed;
    let mut t = TableBuilder::new();
    let m = Some("m");
    let rad = Some("rad");
    let (mut wheel, mut odom, mut pose) = ([RealRef(0); 2], [RealRef(0); 3], [RealRef(0); 3]);
    let (mut lidar_first, mut collision, mut clearance) = (RealRef(0), BoolRef(0), RealRef(0));
    for p in &PORTS {
        let (n, u, d) = (p.name, p.unit, p.description);
        match p.access {
            Access::Wheel(i) => wheel[i] = t.real_input(n, u, 0.0, Any, d),
            Access::Odom(i) => odom[i] = t.real_output(n, u, d),
            Access::Scan => lidar_first = t.real_output_array(n, beams, u, d),
            Access::Pose(i) => pose[i] = t.real_output(n, u, d),
            Access::Collision => collision = t.boolean_output(n, d),
            Access::Clearance => clearance = t.real_output(n, u, d),
        }
    }
    let par = |t: &mut TableBuilder, n: &str, u, s: f64, v: Valid, d: &str| {
        t.real_parameter(n, u, s, v, Fixed, d)
    };
    let start = [
        par(&mut t, "start.x", m, 0.0, Finite, "Start x [m]"),
        par(&mut t, "start.y", m, 0.0, Finite, "Start y [m]"),
        par(
            &mut t,
            "start.theta",
            rad,
            0.0,
            Finite,
            "Start heading [rad]",
        ),
    ];
    let world_file = t.string_parameter(
        "world.file",
        "",
        Fixed,
        "World file (TOML or SDF), absolute or relative to resources/; empty: resources/world.toml",
    );
    let k = KobukiParams::default();
    let plant = [
        par(
            &mut t,
            "plant.motor_time_constant",
            Some("s"),
            k.motor_time_constant_s,
            NonNegative,
            "First-order wheel motor lag [s]",
        ),
        par(
            &mut t,
            "plant.wheel_max",
            Some("rad/s"),
            k.wheel_max_rad_s,
            Positive,
            "Wheel speed saturation [rad/s]",
        ),
        par(
            &mut t,
            "plant.accel",
            Some("m/s2"),
            k.accel_m_s2,
            Positive,
            "Built-in limiter |dv/dt| [m/s^2]",
        ),
        par(
            &mut t,
            "plant.alpha",
            Some("rad/s2"),
            k.alpha_rad_s2,
            Positive,
            "Built-in limiter |d omega/dt| [rad/s^2]",
        ),
    ];
    let quantize = t.boolean_parameter(
        "odom.quantize",
        true,
        Fixed,
        "Odometry from whole encoder ticks (2578.33 per turn)",
    );
    let slip_std = par(
        &mut t,
        "odom.slip_std",
        None,
        0.0,
        Closed(0.0, 0.5),
        "Standard deviation of the relative wheel slip in odometry [1]",
    );
    let l = LidarSpec::rplidar_a2(beams);
    let lidar = [
        par(
            &mut t,
            "lidar.angle_min",
            rad,
            l.angle_min_rad,
            Closed(-2.0 * PI, 2.0 * PI),
            "Angle of beam 1 in the lidar frame [rad]",
        ),
        par(
            &mut t,
            "lidar.angle_increment",
            rad,
            l.angle_increment_rad,
            Closed(f64::MIN_POSITIVE, 2.0 * PI),
            "Angle between beams [rad]",
        ),
        par(
            &mut t,
            "lidar.range_min",
            m,
            l.range_min_m,
            NonNegative,
            "Closer hits are no return [m]",
        ),
        par(
            &mut t,
            "lidar.range_max",
            m,
            l.range_max_m,
            Positive,
            "Farther hits are no return [m]",
        ),
        par(
            &mut t,
            "lidar.noise_std",
            m,
            0.0,
            NonNegative,
            "Standard deviation of the range noise [m]",
        ),
        par(
            &mut t,
            "lidar.mount.x",
            m,
            0.0,
            Finite,
            "Lidar frame x in the base frame [m]",
        ),
        par(
            &mut t,
            "lidar.mount.y",
            m,
            0.0,
            Finite,
            "Lidar frame y in the base frame [m]",
        ),
        par(
            &mut t,
            "lidar.mount.yaw",
            rad,
            0.0,
            Finite,
            "Lidar frame yaw in the base frame [rad]",
        ),
        par(
            &mut t,
            "lidar.scan_period",
            Some("s"),
            l.scan_period_s,
            Positive,
            "Time between scans, held in between [s]",
        ),
    ];
    let seed = t.integer_parameter(
        "seed",
        0,
        (0, i32::MAX),
        Fixed,
        "Seed of the odometry and range noise",
    );
    // Last in the table, so that the value references before it stay as they were.
    let no_return = par(
        &mut t,
        "lidar.no_return",
        m,
        0.0,
        Any,
        "Range written for a beam with no return [m]: 0 (the RPLidar SDK's invalid \
         measurement; finite, as every output by default) or inf (the ROS LaserScan \
         convention); any value below lidar.range_min or above lidar.range_max, not NaN",
    );
    let profile = t.integer_parameter(
        "profile",
        0,
        (0, 1),
        Fixed,
        "0 ideal; 1 realistic: lidar noise 1 % of the range + 3 mm and 3 % dropped beams, \
         odometry scale error (1 %) and gyro heading bias (0.0005 rad/s) drawn per run from \
         `seed`, and one communication step of latency between wheel input and wheels; it \
         replaces odom.slip_std, lidar.noise_std and the noise seeds",
    );
    (
        t.finish(),
        Refs {
            wheel,
            odom,
            lidar_first,
            pose,
            collision,
            clearance,
            start,
            world_file,
            plant,
            quantize,
            slip_std,
            lidar,
            seed,
            no_return,
            profile,
        },
    )
}

/// The plant FMU's description for `beams` lidar beams.
pub fn description(beams: usize) -> Description {
    LAYOUT.description(beams)
}

/// How the description follows from `resources/plant.cfg`.
pub const LAYOUT: Layout<Refs> = Layout {
    model_identifier: MODEL_IDENTIFIER,
    description: "Kobuki base (motor lag, speed and acceleration limits, encoder odometry) with a simulated RPLidar A2 in a static world",
    stop_time_s: 60.0,
    file: CONFIG_FILE,
    table,
};

/// The plant bound to the FMI shell.
#[derive(Clone, Debug)]
pub struct PlantFmu {
    refs: Refs,
    beams: usize,
    resources: Option<PathBuf>,
    /// The world file the world was loaded from (`None`: empty world).
    world_source: Option<PathBuf>,
    /// True once [`PlantFmu::configure`] ran.
    configured: bool,
    /// What a beam with no return reads (m) (`lidar.no_return`).
    no_return_m: f64,
    /// The world, for the clearance.
    nearest: Arc<DistanceIndex>,
    caster: Arc<RayCaster>,
    robot: Kobuki,
    lidar: Lidar,
    /// Steps between a wheel input and the wheels (`profile` 1: one).
    latency_steps: usize,
    /// The wheel inputs on their way to the wheels.
    delay: CommandDelay,
}

impl PlantFmu {
    fn world_path(&self, store: &Store) -> Option<PathBuf> {
        let name = store.string(self.refs.world_file);
        if name.is_empty() {
            let p = self.resources.as_ref()?.join(WORLD_FILE);
            return p.is_file().then_some(p);
        }
        let p = Path::new(name);
        Some(if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.resources.clone().unwrap_or_default().join(p)
        })
    }

    /// Loads the world and the plant and lidar settings from the parameters in `store`;
    /// the world is loaded only when its file changed.
    fn configure(&mut self, store: &Store) -> Result<(), Error> {
        let r = self.refs;
        let source = self.world_path(store);
        if source != self.world_source || !self.configured {
            let world = match &source {
                None => World::default(),
                Some(p) => World::load(p)
                    .map_err(|e| Error::model(format!("parameter `world.file`: {e}")))?,
            };
            self.caster = Arc::new(RayCaster::new(&world));
            self.nearest = Arc::new(DistanceIndex::new(&world));
            self.world_source = source;
        }
        let v = |x: RealRef| store.real(x);
        let mut params = KobukiParams {
            motor_time_constant_s: v(r.plant[0]),
            wheel_max_rad_s: v(r.plant[1]),
            accel_m_s2: v(r.plant[2]),
            alpha_rad_s2: v(r.plant[3]),
            quantize_encoders: store.boolean(r.quantize),
            slip_std: v(r.slip_std),
            seed: store.integer(r.seed) as u64,
            ..KobukiParams::default()
        };
        let mut spec = LidarSpec {
            beams: self.beams,
            angle_min_rad: v(r.lidar[0]),
            angle_increment_rad: v(r.lidar[1]),
            range_min_m: v(r.lidar[2]),
            range_max_m: v(r.lidar[3]),
            noise_std_m: v(r.lidar[4]),
            noise_rel: 0.0,
            dropout: 0.0,
            mount: (v(r.lidar[5]), v(r.lidar[6]), v(r.lidar[7])),
            scan_period_s: v(r.lidar[8]),
            seed: store.integer(r.seed) as u64 ^ 0x5eed,
        };
        if spec.range_max_m <= spec.range_min_m {
            return Err(Error::model(format!(
                "parameter `lidar.range_max` = {} is invalid: valid range is > lidar.range_min = {}",
                spec.range_max_m, spec.range_min_m
            )));
        }
        let no_return = v(r.no_return);
        if no_return.is_nan() || (spec.range_min_m..=spec.range_max_m).contains(&no_return) {
            return Err(Error::model(format!(
                "parameter `lidar.no_return` = {no_return} is invalid: valid range is below \
                 lidar.range_min = {} or above lidar.range_max = {} (e.g. 0 or inf), not NaN",
                spec.range_min_m, spec.range_max_m
            )));
        }
        self.no_return_m = no_return;
        let profile = match store.integer(r.profile) {
            1 => Profile::Realistic,
            _ => Profile::Ideal,
        };
        profile.apply(store.integer(r.seed) as u64, &mut params, &mut spec);
        self.latency_steps = profile.latency_periods();
        self.robot.params = params;
        self.lidar.spec = spec;
        self.configured = true;
        Ok(())
    }

    fn write_outputs(&self, store: &mut Store) {
        let r = self.refs;
        let o = [self.robot.odom.x, self.robot.odom.y, self.robot.odom.theta];
        let p = [self.robot.pose.x, self.robot.pose.y, self.robot.pose.theta];
        for i in 0..3 {
            store.set_real(r.odom[i], o[i]);
            store.set_real(r.pose[i], p[i]);
        }
        // The lidar model reads inf for no return; the FMU writes `lidar.no_return`.
        for (i, v) in self.lidar.ranges().iter().enumerate() {
            let range = if v.is_finite() { *v } else { self.no_return_m };
            store.set_real(RealRef(r.lidar_first.0 + i), range);
        }
        let clearance = self.nearest.distance(p[0], p[1]) - self.robot.params.radius_m;
        store.set_real(
            r.clearance,
            if clearance.is_finite() {
                clearance
            } else {
                self.lidar.spec.range_max_m
            },
        );
        store.set_boolean(r.collision, clearance < 0.0);
    }
}

impl Model for PlantFmu {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;

    fn instantiate(resources: Option<&Path>) -> Result<(Self, Description), Error> {
        let (beams, refs, desc) = LAYOUT.instantiate(resources).map_err(Error::model)?;
        let world = World::default();
        let caster = Arc::new(RayCaster::new(&world));
        let nearest = Arc::new(DistanceIndex::new(&world));
        let spec = LidarSpec::rplidar_a2(beams);
        Ok((
            Self {
                refs,
                beams,
                resources: resources.map(Path::to_path_buf),
                world_source: None,
                configured: false,
                no_return_m: 0.0,
                nearest,
                caster,
                robot: Kobuki::new(KobukiParams::default(), (0.0, 0.0, 0.0)),
                lidar: Lidar::new(spec),
                latency_steps: 0,
                delay: CommandDelay::default(),
            },
            desc,
        ))
    }

    fn guid(resources: Option<&Path>) -> Result<String, Error> {
        Ok(description(LAYOUT.read(resources).map_err(Error::model)?.beams).guid)
    }

    fn initialize(&mut self, store: &mut Store) -> Result<Report, Error> {
        self.configure(store)?;
        let r = self.refs;
        let v = |x: RealRef| store.real(x);
        self.robot = Kobuki::new(
            self.robot.params,
            (v(r.start[0]), v(r.start[1]), v(r.start[2])),
        );
        self.lidar = Lidar::new(self.lidar.spec);
        self.delay = CommandDelay::new(self.latency_steps);
        let pose = (self.robot.pose.x, self.robot.pose.y, self.robot.pose.theta);
        self.lidar.update(&self.caster, pose, 0.0);
        self.write_outputs(store);
        Ok(Report::ok())
    }

    fn after_restore(&mut self, store: &Store) -> Result<(), Error> {
        // A state restored into another instance (deserialised bytes) carries the
        // parameters in its store: rebuild the world and the settings from them, keeping
        // the restored motion and scan.
        let robot = self.robot.save();
        let lidar = self.lidar.save();
        self.configure(store)?;
        self.lidar = Lidar::new(self.lidar.spec);
        if !self.robot.load(&robot)
            || !self.lidar.load(&lidar)
            || self.delay.periods() != self.latency_steps
        {
            return Err(Error::model("plant memory does not match its parameters"));
        }
        Ok(())
    }

    fn do_step(&mut self, store: &mut Store, t_s: f64, h_s: f64) -> Result<Report, Error> {
        let r = self.refs;
        let mut report = Report::ok();
        let mut cmd = [store.real(r.wheel[0]), store.real(r.wheel[1])];
        for (c, name) in cmd.iter_mut().zip(["wheel.left", "wheel.right"]) {
            if !c.is_finite() {
                report.warnings.push(format!(
                    "input `{name}` = {c} is invalid: valid range is finite; using 0"
                ));
                *c = 0.0;
            }
        }
        let wheels = self.delay.pass(cmd);
        self.robot.advance(wheels, h_s);
        let pose = (self.robot.pose.x, self.robot.pose.y, self.robot.pose.theta);
        self.lidar.update(&self.caster, pose, t_s + h_s);
        self.write_outputs(store);
        Ok(report)
    }

    fn reset(&mut self) {}

    fn save(&self, out: &mut Vec<u8>) {
        let a = self.robot.save();
        let b = self.lidar.save();
        let c = self.delay.save();
        let mut w = Writer(out);
        w.u32(a.len() as u32);
        w.u32(b.len() as u32);
        for v in a.iter().chain(&b).chain(&c) {
            w.f64(*v);
        }
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let bad = |m: &str| Error::model(format!("plant memory: {m}"));
        let mut r = Reader::new(bytes);
        let (na, nb) = match (r.u32(), r.u32()) {
            (Ok(a), Ok(b)) if r.remaining().is_multiple_of(8) => (a as usize, b as usize),
            _ => return Err(bad("wrong length")),
        };
        let vals: Vec<f64> = (0..r.remaining() / 8)
            .map(|_| r.f64().expect("a whole number of values"))
            .collect();
        if na + nb > vals.len()
            || !self.robot.load(&vals[..na])
            || !self.lidar.load(&vals[na..na + nb])
            || !self.delay.load(&vals[na + nb..])
        {
            return Err(bad("wrong length"));
        }
        Ok(())
    }
}
