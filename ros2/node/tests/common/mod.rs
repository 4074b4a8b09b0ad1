//! What the node's tests share: the node as a child process (stopped by its pid, always),
//! a test participant on the same DDS domain, and the project's Kobuki plant and lidar
//! publishing into it.

#![allow(dead_code)]

use std::f64::consts::PI;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use models::lidar::{Lidar, LidarSpec};
use models::plant::{Kobuki, KobukiParams};
use models::raycast::RayCaster;
use models::scenario::Scenario;
use ros2_node::msgs::{Header, Int32, LaserScan, Odometry, Pose, PoseStamped, Text, Time, Twist};
use ros2_node::node::{self, publisher, reliable_qos, sensor_qos, subscription};

/// The packaged navigator FMU, packaged from this checkout once per test process.
pub fn fmu_path() -> PathBuf {
    fmu_packager::packaged::dir().join("KobukiNavigator.fmu")
}

/// A shipped scenario of the models crate.
pub fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/scenarios")
        .join(name);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// `kobuki-navigator-node` as a child process. Dropping it stops it by its pid: SIGTERM,
/// then SIGKILL if it has not exited within 5 s.
pub struct NodeProcess {
    child: Option<Child>,
    log: PathBuf,
}

impl NodeProcess {
    /// Starts the node on `domain` with the packaged FMU and `args`; its stderr goes to a file.
    pub fn start(domain: u16, tag: &str, args: &[&str]) -> Self {
        let log = std::env::temp_dir().join(format!(
            "kobuki-node-{tag}-{}-{domain}.log",
            std::process::id()
        ));
        let err = File::create(&log).expect("log file");
        let child = Command::new(env!("CARGO_BIN_EXE_kobuki-navigator-node"))
            .arg("--fmu")
            .arg(fmu_path())
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_DISTRO", "jazzy")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err)
            .spawn()
            .expect("starting kobuki-navigator-node");
        Self {
            child: Some(child),
            log,
        }
    }

    /// The node's pid.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    /// What the node has written to stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// True while the process runs.
    pub fn running(&mut self) -> bool {
        self.child
            .as_mut()
            .is_some_and(|c| matches!(c.try_wait(), Ok(None)))
    }

    /// Sends SIGTERM to the pid, without waiting.
    pub fn terminate(&self) {
        if let Some(c) = &self.child {
            // SAFETY: signalling our own child by its pid.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
        }
    }

    /// Sends SIGTERM to the pid and waits up to `within`; SIGKILL after that. Returns the
    /// exit status (None if it had to be killed) and the stderr.
    pub fn stop(&mut self, within: Duration) -> (Option<ExitStatus>, String) {
        let Some(mut child) = self.child.take() else {
            return (None, self.stderr());
        };
        let pid = child.id() as libc::pid_t;
        // SAFETY: signalling our own child by its pid.
        unsafe { libc::kill(pid, libc::SIGTERM) };
        let t0 = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break Some(s),
                Ok(None) if t0.elapsed() < within => std::thread::sleep(Duration::from_millis(20)),
                _ => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break None;
                }
            }
        };
        (status, self.stderr())
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        let _ = self.stop(Duration::from_secs(5));
        let _ = std::fs::remove_file(&self.log);
    }
}

/// A message under `LaserScan`'s type name that is not one: four bytes, which no scan
/// decodes from.
#[derive(Debug, serde::Serialize)]
pub struct NotAScan(pub i32);

impl ros2_node::msgs::RosType for NotAScan {
    const TYPE: (&'static str, &'static str) = LaserScan::TYPE;
    const DEFINITION: &'static str = "int32 data\n";
}

/// The test's own participant: publishes what the robot's drivers would, listens to the
/// node.
pub struct Bus {
    _ctx: ros2_client::Context,
    _node: ros2_client::Node,
    scan: ros2_client::Publisher<LaserScan>,
    not_a_scan: ros2_client::Publisher<NotAScan>,
    odom: ros2_client::Publisher<Odometry>,
    goal: ros2_client::Publisher<PoseStamped>,
    cmd: ros2_client::Subscription<Twist>,
    status: ros2_client::Subscription<Int32>,
    text: ros2_client::Subscription<Text>,
    mid: ros2_client::Subscription<PoseStamped>,
    /// The newest command received, and when.
    pub last_cmd: Option<(Twist, Instant)>,
    /// The newest status received.
    pub last_status: Option<i32>,
    /// The newest status text received.
    pub last_text: Option<String>,
    /// The newest middle goal received.
    pub last_mid: Option<PoseStamped>,
}

/// The newest message that has arrived on `s` (undecodable ones are skipped).
fn newest<M: 'static + serde::de::DeserializeOwned>(s: &ros2_client::Subscription<M>) -> Option<M> {
    node::newest(s, "", &mut 0, &mut |_| {})
}

impl Bus {
    /// A participant on `domain` with the node's default topics.
    pub fn new(domain: u16, cmd_topic: &str) -> Self {
        let (ctx, mut n) = node::make_node(domain, "/", "test_robot").expect("test node");
        // The Kobuki driver and RViz publish reliably; the RPLidar driver publishes best
        // effort (sensor data), as the lidar does here.
        let r = reliable_qos();
        Self {
            scan: publisher(&mut n, "/scan", &sensor_qos()).unwrap(),
            not_a_scan: publisher(&mut n, "/scan", &sensor_qos()).unwrap(),
            odom: publisher(&mut n, "/odom", &r).unwrap(),
            goal: publisher(&mut n, "/goal_pose", &r).unwrap(),
            cmd: subscription(&mut n, cmd_topic, &r).unwrap(),
            status: subscription(&mut n, "/navigator/status", &r).unwrap(),
            text: subscription(&mut n, "/navigator/status_text", &r).unwrap(),
            mid: subscription(&mut n, "/navigator/middle_goal", &r).unwrap(),
            _ctx: ctx,
            _node: n,
            last_cmd: None,
            last_status: None,
            last_text: None,
            last_mid: None,
        }
    }

    /// Takes what the node has published; true when a new command arrived.
    pub fn poll(&mut self) -> bool {
        if let Some(s) = newest(&self.status) {
            self.last_status = Some(s.data);
        }
        if let Some(t) = newest(&self.text) {
            self.last_text = Some(t.data);
        }
        if let Some(m) = newest(&self.mid) {
            self.last_mid = Some(m);
        }
        match newest(&self.cmd) {
            Some(c) => {
                self.last_cmd = Some((c, Instant::now()));
                true
            }
            None => false,
        }
    }

    /// Publishes odometry at (x, y (m), θ (rad)) in `odom`.
    pub fn odom(&self, x: f64, y: f64, theta: f64) {
        let mut m = Odometry {
            header: Header {
                stamp: Time::now(),
                frame_id: "odom".into(),
            },
            child_frame_id: "base_footprint".into(),
            ..Odometry::default()
        };
        m.pose.pose = pose(x, y, theta);
        self.odom.publish(m).expect("publishing odometry");
    }

    /// Publishes raw odometry.
    pub fn odom_msg(&self, m: Odometry) {
        self.odom.publish(m).expect("publishing odometry");
    }

    /// Publishes a goal (x, y (m), θ (rad)) in `frame`.
    pub fn goal(&self, x: f64, y: f64, theta: f64, frame: &str) {
        self.goal
            .publish(PoseStamped {
                header: Header {
                    stamp: Time::now(),
                    frame_id: frame.into(),
                },
                pose: pose(x, y, theta),
            })
            .expect("publishing the goal");
    }

    /// Publishes a scan.
    pub fn scan(&self, m: LaserScan) {
        self.scan.publish(m).expect("publishing the scan");
    }

    /// Publishes four bytes on the scan topic, under the scan's type name.
    pub fn not_a_scan(&self) {
        self.not_a_scan
            .publish(NotAScan(7))
            .expect("publishing junk");
    }
}

/// A planar pose.
pub fn pose(x: f64, y: f64, theta: f64) -> Pose {
    Pose::planar(x, y, theta)
}

/// A 360° scan of `n` beams from `angle_min` (rad), every range from `range(angle)`, stamped
/// now; inf is no return, as the RPLidar ROS driver publishes it.
pub fn scan_msg(n: usize, angle_min: f64, ranges: impl Fn(usize) -> f64) -> LaserScan {
    let inc = 2.0 * PI / n as f64;
    LaserScan {
        header: Header {
            stamp: Time::now(),
            frame_id: "laser".into(),
        },
        angle_min: angle_min as f32,
        angle_max: (angle_min + inc * (n - 1) as f64) as f32,
        angle_increment: inc as f32,
        time_increment: (0.1 / n as f64) as f32,
        scan_time: 0.1,
        range_min: 0.15,
        range_max: 12.0,
        ranges: (0..n).map(|k| ranges(k) as f32).collect(),
        intensities: Vec::new(),
    }
}

/// The project's Kobuki and RPLidar in a scenario's world, run in wall-clock time: odometry
/// every 20 ms, a scan every 100 ms of `beams` beams from `angle_min`.
pub struct Robot {
    /// The plant.
    pub kobuki: Kobuki,
    lidar: Lidar,
    caster: RayCaster,
    /// The scenario.
    pub scenario: Scenario,
    beams: usize,
    angle_min: f64,
    next_odom_s: f64,
    /// Least clearance of the true body from any obstacle so far (m).
    pub min_clearance_m: f64,
}

impl Robot {
    /// The robot at the scenario's start, its lidar with `beams` beams from `angle_min`.
    pub fn new(scenario: Scenario, beams: usize, angle_min: f64) -> Self {
        let mut spec = LidarSpec::rplidar_a2(beams);
        spec.angle_min_rad = angle_min;
        Self {
            kobuki: Kobuki::new(KobukiParams::default(), scenario.start),
            lidar: Lidar::new(spec),
            caster: RayCaster::new(&scenario.world),
            scenario,
            beams,
            angle_min,
            next_odom_s: 0.0,
            min_clearance_m: f64::INFINITY,
        }
    }

    /// Advances by `dt_s` (s) with the Twist, publishes what is due.
    pub fn advance(&mut self, bus: &Bus, cmd: Twist, dt_s: f64) {
        let k = &mut self.kobuki;
        let (r, l) = (k.params.wheel_radius_m, k.params.wheel_separation_m);
        let (v, w) = (cmd.linear.x, cmd.angular.z);
        k.advance([(v - 0.5 * w * l) / r, (v + 0.5 * w * l) / r], dt_s);
        let p = k.pose;
        let clearance = self.scenario.world.distance(p.x, p.y) - k.params.radius_m;
        self.min_clearance_m = self.min_clearance_m.min(clearance);
        let t = k.time_s;
        if t >= self.next_odom_s {
            self.next_odom_s = t + 0.02;
            bus.odom(k.odom.x, k.odom.y, k.odom.theta);
        }
        if self.lidar.update(&self.caster, (p.x, p.y, p.theta), t) {
            let r = self.lidar.ranges().to_vec();
            bus.scan(scan_msg(self.beams, self.angle_min, |i| r[i]));
        }
    }

    /// The true pose (x, y (m), θ (rad)).
    pub fn pose(&self) -> (f64, f64, f64) {
        let p = self.kobuki.pose;
        (p.x, p.y, p.theta)
    }
}

/// Runs `robot` against the node in wall-clock time until `done(robot, bus)` or `limit`;
/// `each` runs every loop (e.g. to change the goal). Returns the wall time taken.
pub fn drive(
    bus: &mut Bus,
    robot: &mut Robot,
    limit: Duration,
    mut each: impl FnMut(&mut Bus, &Robot, Duration),
    mut done: impl FnMut(&Robot, &Bus) -> bool,
) -> Option<Duration> {
    let t0 = Instant::now();
    let mut last = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(5));
        let now = Instant::now();
        let dt = (now - last).as_secs_f64();
        last = now;
        bus.poll();
        let cmd = bus.last_cmd.map_or(Twist::default(), |c| c.0);
        robot.advance(bus, cmd, dt);
        each(bus, robot, t0.elapsed());
        if done(robot, bus) {
            return Some(t0.elapsed());
        }
        if t0.elapsed() > limit {
            return None;
        }
    }
}

/// Waits until `cond(bus)` holds, polling, at most `limit`; runs `each` in between (e.g. to
/// keep publishing).
pub fn wait_for(
    bus: &mut Bus,
    limit: Duration,
    mut each: impl FnMut(&Bus),
    mut cond: impl FnMut(&Bus) -> bool,
) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        bus.poll();
        if cond(bus) {
            return true;
        }
        each(bus);
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}
