//! A simulated run as an MCAP recording with ROS 2 channels, as `ros2 bag record` writes
//! them: profile `ros2`, schemas in `ros2msg`, messages in CDR, one channel per topic, every
//! time simulated time. Foxglove opens it, and rosbag2's MCAP storage reads it.
//!
//! | topic | type | what |
//! |---|---|---|
//! | `/scan` | `sensor_msgs/msg/LaserScan` | each scan the lidar model took, at its time (no return: +∞) |
//! | `/odom` | `nav_msgs/msg/Odometry` | the odometry the navigator got, so drift shows against the truth |
//! | `/ground_truth` | `nav_msgs/msg/Odometry` | the plant's true pose |
//! | `/goal_pose` | `geometry_msgs/msg/PoseStamped` | the goal, at the start |
//! | `/cmd_vel` | `geometry_msgs/msg/Twist` | the command after the velocity filter |
//! | `/navigator/status` | `std_msgs/msg/Int32` | `status.code` |
//! | `/navigator/markers` | `visualization_msgs/msg/MarkerArray` | the world's obstacles (once), and at [`MARKERS_HZ`] the obstacle points, forces, middle goal and escape path |
//!
//! Every pose is in the frame `odom`, which is the world frame of the scenario: the
//! odometry starts at the start pose. The navigator's parameters, every one by its FMU name,
//! are the metadata record `kobuki_navigator.parameters`, as in a node's recording.

use std::f64::consts::PI;
use std::path::Path;

use models::lidar::LidarSpec;
use models::scenario::Scenario;
use models::world::Shape;
pub use ros2_bag::BagError as RecordingError;
use ros2_bag::BagWriter;
use ros2_msgs::markers::{View, marker_array};
use ros2_msgs::msgs::{
    ColorRgba, Covariance, Header, Int32, LaserScan, Marker, MarkerArray, Odometry, Point, Pose,
    PoseStamped, PoseWithCovariance, Time, Twist, TwistWithCovariance, Vector3,
};

use crate::sim::Sample;

/// The rate of the navigator's markers (Hz) (the control rate is a multiple of it).
pub const MARKERS_HZ: f64 = 5.0;
/// The frame of every pose.
pub const FRAME: &str = "odom";
/// The recording's chunk size (bytes).
const CHUNK_BYTES: u64 = 1 << 20;

/// The channels, in the order they are added (the module docs' table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    /// `/scan`.
    Scan,
    /// `/odom`.
    Odom,
    /// `/ground_truth`.
    GroundTruth,
    /// `/goal_pose`.
    Goal,
    /// `/cmd_vel`.
    CmdVel,
    /// `/navigator/status`.
    Status,
    /// `/navigator/markers`.
    Markers,
}

impl Topic {
    /// The channel's topic.
    pub fn name(self) -> &'static str {
        TOPICS[self as usize].1
    }
}

const TOPICS: [(Topic, &str); 7] = [
    (Topic::Scan, "/scan"),
    (Topic::Odom, "/odom"),
    (Topic::GroundTruth, "/ground_truth"),
    (Topic::Goal, "/goal_pose"),
    (Topic::CmdVel, "/cmd_vel"),
    (Topic::Status, "/navigator/status"),
    (Topic::Markers, "/navigator/markers"),
];

/// A run being written.
pub struct Recorder {
    writer: BagWriter,
    channels: [u16; 7],
    first: bool,
    lidar: LidarSpec,
    goal: (f64, f64, f64),
    world: Marker,
    next_markers_s: f64,
}

fn header(t_s: f64, frame: &str) -> Header {
    Header {
        stamp: Time::from_secs_f64(t_s),
        frame_id: frame.into(),
    }
}

fn odometry(t_s: f64, pose: (f64, f64, f64), twist: (f64, f64)) -> Odometry {
    Odometry {
        header: header(t_s, FRAME),
        child_frame_id: "base_footprint".into(),
        pose: PoseWithCovariance {
            pose: Pose::planar(pose.0, pose.1, pose.2),
            covariance: Covariance::default(),
        },
        twist: TwistWithCovariance {
            twist: Twist::planar(twist.0, twist.1),
            covariance: Covariance::default(),
        },
    }
}

/// The world's obstacles as one `LINE_LIST` marker (`ns` `world`): each polygon's and
/// segment's edges, and each circle as a 24-gon.
pub fn world_marker(scenario: &Scenario) -> Marker {
    let mut points = Vec::new();
    let mut edge = |a: (f64, f64), b: (f64, f64)| {
        points.push(Point {
            x: a.0,
            y: a.1,
            z: 0.0,
        });
        points.push(Point {
            x: b.0,
            y: b.1,
            z: 0.0,
        });
    };
    for s in &scenario.world.shapes {
        match s {
            Shape::Circle { x, y, r } => {
                let at = |k: usize| {
                    let a = 2.0 * PI * k as f64 / 24.0;
                    (x + r * a.cos(), y + r * a.sin())
                };
                for k in 0..24 {
                    edge(at(k), at(k + 1));
                }
            }
            Shape::Polygon(v) => {
                for k in 0..v.len() {
                    edge(v[k], v[(k + 1) % v.len()]);
                }
            }
            Shape::Segment(a, b) => edge(*a, *b),
        }
    }
    Marker {
        header: header(0.0, FRAME),
        ns: "world".into(),
        id: 0,
        r#type: LINE_LIST,
        action: Marker::ADD,
        scale: Vector3 {
            x: 0.02,
            ..Vector3::default()
        },
        color: ColorRgba {
            r: 0.3,
            g: 0.3,
            b: 0.3,
            a: 1.0,
        },
        points,
        ..Marker::default()
    }
}

/// `visualization_msgs/Marker` `LINE_LIST`.
const LINE_LIST: i32 = 5;

impl Recorder {
    /// Starts a recording of `scenario` at `path`, with the scan geometry of `lidar`.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        lidar: LidarSpec,
        params: &navigator::Params,
    ) -> Result<Self, RecordingError> {
        let mut writer = BagWriter::create(
            path,
            concat!("kobuki tuner ", env!("CARGO_PKG_VERSION")),
            CHUNK_BYTES,
        )?;
        let mut channels = [0u16; 7];
        for (i, (topic, name)) in TOPICS.iter().enumerate() {
            channels[i] = match topic {
                Topic::Scan => writer.channel::<LaserScan>(name)?,
                Topic::Odom | Topic::GroundTruth => writer.channel::<Odometry>(name)?,
                Topic::Goal => writer.channel::<PoseStamped>(name)?,
                Topic::CmdVel => writer.channel::<Twist>(name)?,
                Topic::Status => writer.channel::<Int32>(name)?,
                Topic::Markers => writer.channel::<MarkerArray>(name)?,
            };
        }
        let entries = navigator::params::TABLE
            .iter()
            .map(|row| (row.name.to_string(), format!("{:?}", row.value(params))))
            .collect();
        writer.metadata(ros2_control_loop::recording::PARAMETERS, entries)?;
        Ok(Self {
            writer,
            channels,
            first: true,
            lidar,
            goal: scenario.goal,
            world: world_marker(scenario),
            next_markers_s: 0.0,
        })
    }

    fn write<M: serde::Serialize>(
        &mut self,
        topic: Topic,
        t_s: f64,
        m: &M,
    ) -> Result<(), RecordingError> {
        let time_ns = (t_s * 1e9).round() as u64;
        self.writer
            .message(self.channels[topic as usize], time_ns, m)
    }

    /// Records one control period: what the navigator got (`sample`'s odometry, and
    /// `ranges` when `scanned` says the lidar took them in this period, as a driver publishes
    /// each scan once) and answered, the true pose, and at [`MARKERS_HZ`] what it saw
    /// (`view`).
    pub fn step(
        &mut self,
        sample: &Sample,
        ranges: &[f64],
        scanned: bool,
        view: Option<&View>,
    ) -> Result<(), RecordingError> {
        let t = sample.t_s;
        let c = &sample.control;
        if self.first {
            self.first = false;
            let goal = PoseStamped {
                header: header(t, FRAME),
                pose: Pose::planar(self.goal.0, self.goal.1, self.goal.2),
            };
            self.write(Topic::Goal, t, &goal)?;
        }
        if scanned {
            let spec = self.lidar;
            let scan = LaserScan {
                header: header(t, "laser"),
                angle_min: spec.angle_min_rad as f32,
                angle_max: (spec.angle_min_rad
                    + (ranges.len().max(1) - 1) as f64 * spec.angle_increment_rad)
                    as f32,
                angle_increment: spec.angle_increment_rad as f32,
                time_increment: 0.0,
                scan_time: spec.scan_period_s as f32,
                range_min: spec.range_min_m as f32,
                range_max: spec.range_max_m as f32,
                ranges: ranges
                    .iter()
                    .map(|&r| {
                        if r.is_finite() && r >= spec.range_min_m && r <= spec.range_max_m {
                            r as f32
                        } else {
                            f32::INFINITY
                        }
                    })
                    .collect(),
                intensities: Vec::new(),
            };
            self.write(Topic::Scan, t, &scan)?;
        }
        let twist = (c.v_m_s, c.omega_rad_s);
        self.write(Topic::Odom, t, &odometry(t, sample.odom, twist))?;
        self.write(Topic::GroundTruth, t, &odometry(t, sample.pose, twist))?;
        self.write(Topic::CmdVel, t, &Twist::planar(c.v_m_s, c.omega_rad_s))?;
        self.write(Topic::Status, t, &Int32 { data: c.status })?;
        if let Some(v) = view.filter(|_| t + 1e-9 >= self.next_markers_s) {
            let first = t == 0.0;
            self.next_markers_s = t + 1.0 / MARKERS_HZ;
            let mut array = marker_array(v, sample.odom, c.mid, &header(t, FRAME), 0.0);
            if first {
                array.markers.insert(0, self.world.clone());
            }
            self.write(Topic::Markers, t, &array)?;
        }
        Ok(())
    }

    /// Writes the summary and the index, and closes the file.
    pub fn finish(self) -> Result<(), RecordingError> {
        self.writer.finish()
    }
}

/// Simulates `scenario` with `controller` (as [`crate::sim::simulate`]) and records the run
/// into `path`; `params` are the navigator's, written as the recording's metadata.
pub fn simulate_recorded(
    path: &Path,
    scenario: &Scenario,
    controller: &mut dyn crate::sim::Stepper,
    opts: &crate::sim::SimOptions,
    params: &navigator::Params,
) -> Result<crate::sim::Trajectory, crate::SimError> {
    let observer = |e: RecordingError| crate::SimError::Observer(Box::new(e));
    let mut rec =
        Recorder::create(path, scenario, opts.for_run(scenario).lidar, params).map_err(observer)?;
    let traj = crate::sim::simulate_observed(scenario, controller, opts, &mut |s, r, new, c| {
        let view = c.view().map_err(crate::SimError::controller)?;
        rec.step(s, r, new, view.as_ref()).map_err(observer)
    })?;
    rec.finish().map_err(observer)?;
    Ok(traj)
}

/// For the tests of what reads recordings back.
#[cfg(test)]
pub(crate) mod testing {
    use std::path::{Path, PathBuf};

    use models::scenario::Scenario;

    use crate::gains::GainsFile;
    use crate::sim::{InProcess, SimOptions, Trajectory};

    /// The scenario file `name` of the shipped ones (`models/scenarios/…`).
    pub fn scenario(name: &str) -> Scenario {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../models/scenarios")
            .join(name);
        Scenario::load(&file).unwrap()
    }

    /// A fresh folder for one test.
    pub fn dir(test: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tuner-{test}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// `scenario` simulated in-process with the default gains on the ideal robot, and
    /// recorded into `path`.
    pub fn record(scenario: &Scenario, path: &Path) -> Trajectory {
        let opts = SimOptions::default();
        let params =
            crate::eval::run_params(scenario, &GainsFile::defaults(), &opts, opts.lidar.beams)
                .unwrap();
        let mut ctl = InProcess::new(params).unwrap();
        super::simulate_recorded(path, scenario, &mut ctl, &opts, &params).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_world_marker_draws_every_edge_of_every_shape() {
        let text = "name = \"t\"\n[[circle]]\nx = 1.0\ny = 2.0\nr = 0.5\n[[box]]\nx = 0.0\ny = 0.0\nsize = [2.0, 1.0]\n[[segment]]\nfrom = [0.0, 5.0]\nto = [1.0, 5.0]\n";
        let world = models::world::World::from_toml(text, Path::new("t.toml")).unwrap();
        let s = Scenario {
            world,
            ..Scenario::barn(models::world::World::default(), Path::new("w.world"))
        };
        let m = world_marker(&s);
        assert_eq!(m.r#type, LINE_LIST);
        assert_eq!(m.points.len(), 2 * (24 + 4 + 1), "a 24-gon, a box, a wall");
        // The circle's points lie on it.
        for p in &m.points[..48] {
            assert!(((p.x - 1.0).hypot(p.y - 2.0) - 0.5).abs() < 1e-12);
        }
    }
}
