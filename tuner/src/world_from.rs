//! `tuner world-from`: the place a recording was made, as a scenario to simulate and tune on.
//!
//! Every recorded scan is placed by the odometry whose header stamp is nearest its own, and
//! the lidar's mount on the base (`lidar.mount.*`, from the recording's parameters). Each
//! return inside the scan's valid range, and short of its `range_max` (which a lidar reports
//! for no return), is a point in the odometry frame. The points fall into square cells of the
//! chosen resolution; a cell with at least `min_hits` points becomes one circle, at the mean
//! of its points, of radius half the resolution. So a surface is a chain of touching circles,
//! and an obstacle grows by at most half a cell into free space. A cell the robot's body
//! covered at a recorded pose is free, whatever was seen there (a passer-by, a reflection).
//!
//! The scenario starts at the first recorded odometry pose and ends at the last goal, both in
//! the odometry frame, which is the world frame of the scenario.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use ros2_bag::Recording;
use ros2_msgs::msgs::{LaserScan, Odometry, PoseStamped};

use crate::replay::{Channels, ReplayError, recorded_parameter};

/// How the world is made.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The cell size (m), > 0.
    pub resolution_m: f64,
    /// Points a cell needs to be an obstacle, ≥ 1.
    pub min_hits: usize,
    /// The body radius whose footprint at each recorded pose is free (m); `None`: the
    /// recording's `robot.radius`, or the Kobuki's.
    pub robot_radius_m: Option<f64>,
    /// The scenario's position tolerance (m).
    pub position_tolerance_m: f64,
    /// The scenario's time limit (s); `None`: twice the recording's duration, at least 60 s.
    pub time_limit_s: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            min_hits: 2,
            robot_radius_m: None,
            position_tolerance_m: 0.1,
            time_limit_s: None,
        }
    }
}

/// A world made from a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Made {
    /// The obstacles: (x (m), y (m), r (m)) in the odometry frame.
    pub circles: Vec<(f64, f64, f64)>,
    /// The first recorded odometry pose (x (m), y (m), θ (rad)).
    pub start: (f64, f64, f64),
    /// The last recorded goal.
    pub goal: (f64, f64, f64),
    /// The recording's duration, first to last odometry stamp (s).
    pub duration_s: f64,
    /// Scans placed.
    pub scans: usize,
    /// Returns placed.
    pub points: usize,
    /// Cells left free because the body covered them.
    pub carved: usize,
    /// The options it was made with.
    pub options: Options,
}

fn err(m: String) -> ReplayError {
    ReplayError::Recording(m)
}

/// The world of `rec`, made as [`Options`] say.
pub fn world_from(rec: &Recording, options: &Options) -> Result<Made, ReplayError> {
    if !(options.resolution_m.is_finite() && options.resolution_m > 0.0) {
        return Err(err(format!(
            "--resolution {} is invalid: valid range is > 0 m",
            options.resolution_m
        )));
    }
    let channels = Channels::of(rec)?;
    let mut odom: Vec<(f64, (f64, f64, f64))> = Vec::new();
    let mut scans: Vec<LaserScan> = Vec::new();
    let mut goal = None;
    for m in &rec.messages {
        if m.topic == channels.odom {
            let o: Odometry = m.decode().map_err(err)?;
            let p = &o.pose.pose;
            if let (Some(yaw), true) = (
                p.orientation.yaw(),
                p.position.x.is_finite() && p.position.y.is_finite(),
            ) {
                odom.push((
                    o.header.stamp.as_secs_f64(),
                    (p.position.x, p.position.y, yaw),
                ));
            }
        } else if m.topic == channels.scan {
            scans.push(m.decode().map_err(err)?);
        } else if m.topic == channels.goal {
            let g: PoseStamped = m.decode().map_err(err)?;
            if let Some(yaw) = g.pose.orientation.yaw() {
                goal = Some((g.pose.position.x, g.pose.position.y, yaw));
            }
        }
    }
    let start = odom
        .first()
        .map(|o| o.1)
        .ok_or_else(|| err(format!("no valid odometry on {}", channels.odom)))?;
    let goal = goal.ok_or_else(|| err(format!("no valid goal on {}", channels.goal)))?;
    odom.sort_by(|a, b| a.0.total_cmp(&b.0));
    let duration_s = odom.last().map_or(0.0, |o| o.0) - odom[0].0;
    let mount = ["lidar.mount.x", "lidar.mount.y", "lidar.mount.yaw"]
        .map(|n| recorded_parameter(rec, n).unwrap_or(0.0));
    let radius = options.robot_radius_m.unwrap_or_else(|| {
        recorded_parameter(rec, "robot.radius")
            .unwrap_or(navigator::Params::default().robot.radius_m)
    });
    let res = options.resolution_m;
    let cell = |x: f64, y: f64| ((x / res).floor() as i64, (y / res).floor() as i64);
    // Per cell: the sum of its points and their count.
    let mut cells: BTreeMap<(i64, i64), (f64, f64, usize)> = BTreeMap::new();
    let mut points = 0;
    for s in &scans {
        let t = s.header.stamp.as_secs_f64();
        let k = odom.partition_point(|o| o.0 < t);
        let nearest = [k.checked_sub(1), (k < odom.len()).then_some(k)]
            .into_iter()
            .flatten()
            .min_by(|&a, &b| (odom[a].0 - t).abs().total_cmp(&(odom[b].0 - t).abs()));
        let Some((x, y, th)) = nearest.map(|i| odom[i].1) else {
            continue;
        };
        let (c, sn) = (th.cos(), th.sin());
        let lx = x + c * mount[0] - sn * mount[1];
        let ly = y + sn * mount[0] + c * mount[1];
        let (lo, hi) = (f64::from(s.range_min), f64::from(s.range_max));
        for (i, r) in s.ranges.iter().enumerate() {
            let r = f64::from(*r);
            if !(r.is_finite() && r >= lo && r < hi) {
                continue;
            }
            let a =
                th + mount[2] + f64::from(s.angle_min) + i as f64 * f64::from(s.angle_increment);
            let (px, py) = (lx + r * a.cos(), ly + r * a.sin());
            let e = cells.entry(cell(px, py)).or_insert((0.0, 0.0, 0));
            e.0 += px;
            e.1 += py;
            e.2 += 1;
            points += 1;
        }
    }
    // The body's footprint at every recorded pose is free.
    let mut free = std::collections::BTreeSet::new();
    let reach = (radius / res).ceil() as i64 + 1;
    for (_, (x, y, _)) in &odom {
        let (cx, cy) = cell(*x, *y);
        for dx in -reach..=reach {
            for dy in -reach..=reach {
                let (qx, qy) = ((cx + dx) as f64 * res, (cy + dy) as f64 * res);
                // The cell's nearest point to the pose is inside the body.
                let nx = x.clamp(qx, qx + res) - x;
                let ny = y.clamp(qy, qy + res) - y;
                if nx.hypot(ny) < radius {
                    free.insert((cx + dx, cy + dy));
                }
            }
        }
    }
    let mut carved = 0;
    let mut circles = Vec::new();
    for (k, (sx, sy, n)) in &cells {
        if *n < options.min_hits.max(1) {
            continue;
        }
        if free.contains(k) {
            carved += 1;
            continue;
        }
        circles.push((sx / *n as f64, sy / *n as f64, res / 2.0));
    }
    Ok(Made {
        circles,
        start,
        goal,
        duration_s,
        scans: scans.len(),
        points,
        carved,
        options: options.clone(),
    })
}

/// A number as TOML writes it, so that it reads back as the same f64.
fn num(v: f64) -> String {
    format!("{v:?}")
}

impl Made {
    /// The world as a TOML world file named `name`: one `[[circle]]` per obstacle.
    pub fn world_toml(&self, name: &str, source: &str) -> String {
        let mut t = format!(
            "# Made by `tuner world-from` from {source}: {} scans, {} returns, cells of {} m \
             with at least {} returns, one circle each.\nname = \"{name}\"\n",
            self.scans, self.points, self.options.resolution_m, self.options.min_hits
        );
        for (x, y, r) in &self.circles {
            let _ = write!(
                t,
                "\n[[circle]]\nx = {}\ny = {}\nr = {}\n",
                num(*x),
                num(*y),
                num(*r)
            );
        }
        t
    }

    /// The scenario as TOML: `name`, the world file `world` (relative to the scenario), the
    /// recording's start and goal.
    pub fn scenario_toml(&self, name: &str, world: &str, source: &str) -> String {
        let limit = self
            .options
            .time_limit_s
            .unwrap_or((2.0 * self.duration_s).max(60.0));
        let pose = |p: (f64, f64, f64)| format!("[{}, {}, {}]", num(p.0), num(p.1), num(p.2));
        format!(
            "name = \"{name}\"\ndescription = \"The place of {source}, from its scans and odometry.\"\n\
             world = \"{world}\"\nstart = {}\ngoal = {}\ntime_limit_s = {}\n\n[success]\n\
             position_tolerance_m = {}\n",
            pose(self.start),
            pose(self.goal),
            num(limit),
            num(self.options.position_tolerance_m),
        )
    }

    /// Writes the scenario to `scenario` and its world beside it
    /// (`<stem>-world.toml`).
    pub fn write(&self, scenario: &Path, source: &str) -> Result<(), crate::files::FileError> {
        let stem = scenario
            .file_stem()
            .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
        let world_name = format!("{stem}-world.toml");
        let world = scenario.with_file_name(&world_name);
        if let Some(dir) = scenario.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(crate::files::io(dir))?;
        }
        crate::files::write_atomic(&world, self.world_toml(&stem, source).as_bytes())?;
        crate::files::write_atomic(
            scenario,
            self.scenario_toml(&stem, &world_name, source).as_bytes(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gains::GainsFile;
    use crate::recording::testing;
    use crate::sim::{End, InProcess, SimOptions, simulate};
    use models::scenario::Scenario;

    #[test]
    fn a_recorded_barn_world_becomes_a_scenario_the_shipped_gains_drive_through() {
        let dir = testing::dir("world-from");
        let path = dir.join("barn0.mcap");
        let barn = testing::scenario("barn/world_0.toml");
        let recorded = testing::record(&barn, &path);
        assert_eq!(recorded.end, End::Reached);
        let rec = ros2_bag::read(&path).unwrap();
        let options = Options::default();
        let made = world_from(&rec, &options).unwrap();
        let close = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            (a.0 - b.0).abs() + (a.1 - b.1).abs() + (a.2 - b.2).abs() < 1e-12
        };
        assert!(
            close(made.start, barn.start) && close(made.goal, barn.goal),
            "{made:?}"
        );
        assert!(made.circles.len() > 500, "{} circles", made.circles.len());
        // Each circle sits on a surface of the real world: within a cell of it.
        for &(x, y, r) in &made.circles {
            assert_eq!(r, options.resolution_m / 2.0);
            let d = barn.world.distance(x, y);
            assert!(
                d.abs() <= options.resolution_m,
                "({x}, {y}) is {d} m from the world"
            );
        }
        let file = dir.join("made.toml");
        made.write(&file, "barn0.mcap").unwrap();
        let scenario = Scenario::load(&file).unwrap();
        assert_eq!(scenario.world.shapes.len(), made.circles.len());
        let opts = SimOptions::default();
        let params =
            crate::eval::run_params(&scenario, &GainsFile::defaults(), &opts, opts.lidar.beams)
                .unwrap();
        let run = simulate(&scenario, &mut InProcess::new(params).unwrap(), &opts).unwrap();
        assert_eq!(run.end, End::Reached, "the made world is driven through");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_body_s_recorded_footprint_is_free_and_bad_options_are_named() {
        let dir = testing::dir("world-from-carve");
        let path = dir.join("fig4.mcap");
        testing::record(&testing::scenario("paper-fig4.toml"), &path);
        let rec = ros2_bag::read(&path).unwrap();
        let made = world_from(&rec, &Options::default()).unwrap();
        let odom: Vec<(f64, f64)> = rec
            .messages
            .iter()
            .filter(|m| m.topic == "/odom")
            .map(|m| {
                let o: Odometry = m.decode().unwrap();
                (o.pose.pose.position.x, o.pose.pose.position.y)
            })
            .collect();
        let radius = navigator::Params::default().robot.radius_m;
        for &(x, y, _) in &made.circles {
            let nearest = odom
                .iter()
                .map(|p| (p.0 - x).hypot(p.1 - y))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest >= radius - 0.05,
                "a circle at ({x}, {y}) under the body"
            );
        }
        let bad = Options {
            resolution_m: 0.0,
            ..Options::default()
        };
        let e = world_from(&rec, &bad).unwrap_err().to_string();
        assert!(e.contains("--resolution 0") && e.contains("> 0 m"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
