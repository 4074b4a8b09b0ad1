//! The navigator of *Control of a mobile robot based on Potential field and Polar control*
//! (Kobuki, RPLidar A2), as pure Rust: no FFI, no I/O.
//!
//! One control step runs the data flow
//!
//! ```text
//! lidar scan + odometry → APF force → middle goal → polar law → velocity limiter → wheel speeds
//! ```
//!
//! * [`scan`]: no-return beams are dropped, returns go through the lidar mount into the
//!   world frame, and adjacent returns are clustered into obstacles.
//! * [`apf`]: attractive force ζ(q_goal − q) (eqs. 6–7) plus the repulsive force
//!   η(1/D − 1/Q*)/D² away from each cluster's nearest return within Q* (eqs. 8–9), or the
//!   Ge–Cui goal-scaled variant.
//! * [`middle_goal`]: a target along F with a bounded step; the goal pose itself on the final
//!   approach.
//! * [`polar`]: ρ, α, β and v = kρ·ρ, ω = kα·α + kβ·β (eqs. 1–5).
//! * [`filter`]: the QP velocity filter (Clarabel): wheel, speed and acceleration limits,
//!   and control-barrier-function safety rows.
//! * [`kinematics`]: (v, ω) ↔ wheel speeds.
//! * [`output`]: what a step produces, [`StepOutput`], and its progress report, [`Status`].
//! * [`escape`]: trap detection, and middle goals from a navigation function on a map of
//!   the scans while the plain field is trapped.
//!
//! Around the law, [`Navigator`] adds arrival (a position tolerance, then a final rotation to
//! θ_goal), the escape from local minima, and a safe stop on invalid odometry or goal.

pub mod apf;
pub mod escape;
pub mod filter;
pub mod geometry;
pub mod interface;
pub mod kinematics;
pub mod memory;
pub mod middle_goal;
pub mod output;
pub use navigator_interface::{params, stepper};
pub mod polar;
pub mod scan;

use geometry::{Planar, Point2, Pose2, pose2, wrap_angle};
pub use memory::MemoryError;
use middle_goal::TargetKind;
pub use output::{Status, StepOutput};
use params::Lidar;
pub use params::{ParamError, Params};
use polar::{Polar, Twist};
use scan::{BeamTable, Obstacle};

/// The navigator's memory between steps. Saved and restored with the FMU state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Memory {
    /// The command sent in the previous step, for the acceleration limits.
    pub previous: Twist,
    /// Time since start, the sum of step sizes (s).
    pub time_s: f64,
    /// Best goal distance seen in the current stuck window (m).
    pub best_distance_m: f64,
    /// Time at which `best_distance_m` was last improved by `stuck.progress` (s).
    pub best_time_s: f64,
    /// The goal the stuck tracker refers to.
    pub tracked_goal: Pose2,
    /// True while in the final rotation to θ_goal: from the step the goal distance came
    /// within `goal.tolerance` until it exceeds twice that.
    pub final_rotation: bool,
    /// Status of the previous step.
    pub status: Status,
}

impl Memory {
    /// Number of `f64` values in [`Memory::to_array`].
    pub const LEN: usize = 11;

    /// The memory as plain numbers, for serialisation. The tracked goal's rotation is
    /// stored as its unit complex number (cos θ at 7, sin θ at 10), so that it reads back
    /// bit for bit.
    pub fn to_array(&self) -> [f64; Self::LEN] {
        let r = self.tracked_goal.rotation.complex();
        [
            self.previous.v_m_s,
            self.previous.omega_rad_s,
            self.time_s,
            self.best_distance_m,
            self.best_time_s,
            self.tracked_goal.x(),
            self.tracked_goal.y(),
            r.re,
            f64::from(u8::from(self.final_rotation)),
            f64::from(self.status.code()),
            r.im,
        ]
    }

    /// The inverse of [`Memory::to_array`]; `None` for an invalid array.
    pub fn from_array(a: &[f64; Self::LEN]) -> Option<Self> {
        let status = match a[9] as i32 {
            0 => Status::Driving,
            1 => Status::Arrived,
            2 => Status::Stuck,
            3 => Status::InvalidInput,
            4 => Status::Escaping,
            _ => return None,
        };
        let tracked_goal = geometry::pose_from_complex(a[5], a[6], a[7], a[10])?;
        Some(Self {
            previous: Twist::new(a[0], a[1]),
            time_s: a[2],
            best_distance_m: a[3],
            best_time_s: a[4],
            tracked_goal,
            final_rotation: a[8] != 0.0,
            status,
        })
    }
}

/// The goal as the progress tracker sees it this step.
#[derive(Clone, Copy, Debug)]
struct Track {
    /// Distance to the goal (m).
    goal_distance_m: f64,
    /// θ_goal − θ, wrapped (rad).
    heading_error_rad: f64,
    /// Time since the best goal distance last shrank by `stuck.progress` (s).
    since_progress_s: f64,
    /// The goal moved beyond the goal tolerances.
    new_goal: bool,
}

/// The target of this step, its polar coordinates and the polar law's command.
#[derive(Clone, Copy, Debug)]
struct Aim {
    target: Pose2,
    polar: Polar,
    command: Twist,
}

/// The navigator: parameters, memory, and scratch buffers. One per robot.
#[derive(Clone, Debug)]
pub struct Navigator {
    params: Params,
    memory: Memory,
    beams: BeamTable,
    obstacles: Vec<Obstacle>,
    filter: filter::SafetyFilter,
    escape: escape::Escape,
    /// The scan of the previous step and the odometry pose it was taken at: a scan held
    /// between lidar updates is placed where it was taken, not at later poses.
    scan_memory: ScanMemory,
}

/// The last scan, where it was taken, and its clusters.
#[derive(Clone, Debug, Default)]
struct ScanMemory {
    ranges: Vec<f64>,
    /// The odometry pose at the step the scan first arrived.
    pose: Pose2,
    /// Scans seen since the start: the escape's map tells a held scan from a new one by it.
    serial: u64,
    /// The scan's clusters, derived (not saved): a held scan is clustered once.
    clusters: scan::Clusters,
    /// The lidar settings `clusters` were built with; `None`: not built for this scan.
    clustered_with: Option<Lidar>,
}

impl ScanMemory {
    /// Appends the scan and its pose to `w`, for FMU states.
    fn save(&self, w: &mut memory::Writer<'_>) {
        w.u64(self.serial);
        w.u64(self.ranges.len() as u64);
        for r in &self.ranges {
            w.f64(*r);
        }
        // The rotation as its unit complex number, so that it reads back bit for bit.
        let c = self.pose.rotation.complex();
        for v in [self.pose.x(), self.pose.y(), c.re, c.im] {
            w.f64(v);
        }
    }

    /// Reads what [`ScanMemory::save`] wrote.
    fn load(r: &mut memory::Reader<'_>) -> Result<Self, MemoryError> {
        let serial = r.u64()?;
        let beams = r.u64()? as usize;
        if beams > 1 << 20 {
            return Err(MemoryError::Invalid("an implausible scan length"));
        }
        let ranges = (0..beams).map(|_| r.f64()).collect::<Result<Vec<_>, _>>()?;
        let (x, y, re, im) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        let pose = geometry::pose_from_complex(x, y, re, im)
            .filter(|p| p.is_finite())
            .ok_or(MemoryError::Invalid("scan pose"))?;
        Ok(Self {
            ranges,
            pose,
            serial,
            ..Self::default()
        })
    }

    /// Remembers `ranges` as taken at `odom` unless they are the held scan (bit for bit the
    /// previous step's).
    fn update(&mut self, ranges: &[f64], odom: Pose2) {
        if !scan::same_scan(ranges, &self.ranges) {
            self.ranges.clear();
            self.ranges.extend_from_slice(ranges);
            self.pose = odom;
            self.serial += 1;
            self.clustered_with = None;
        }
    }

    /// The scan's clusters with these lidar settings, built once per scan and settings;
    /// `table` must have been updated for the scan's beams and `lidar`.
    fn clusters(&mut self, lidar: &Lidar, table: &BeamTable) -> &scan::Clusters {
        if self.clustered_with != Some(*lidar) {
            self.clusters.build(&self.ranges, lidar, table);
            self.clustered_with = Some(*lidar);
        }
        &self.clusters
    }
}

impl Navigator {
    /// A navigator with validated parameters.
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            memory: Memory {
                best_distance_m: f64::INFINITY,
                ..Memory::default()
            },
            beams: BeamTable::default(),
            obstacles: Vec::with_capacity(64),
            filter: filter::SafetyFilter::default(),
            escape: escape::Escape::default(),
            scan_memory: ScanMemory::default(),
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Replaces the parameters after validating them; memory is kept.
    pub fn set_params(&mut self, params: Params) -> Result<(), ParamError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// The memory between steps.
    pub fn memory(&self) -> &Memory {
        &self.memory
    }

    /// Restores memory saved with [`Navigator::memory`].
    pub fn set_memory(&mut self, memory: Memory) {
        self.memory = memory;
    }

    /// Forgets everything since construction.
    pub fn reset(&mut self) {
        self.memory = Memory {
            best_distance_m: f64::INFINITY,
            ..Memory::default()
        };
        self.escape.reset();
        self.scan_memory = ScanMemory::default();
    }

    /// The escape's map and mode.
    pub fn escape(&self) -> &escape::Escape {
        &self.escape
    }

    /// Appends the navigator's memory ([`Memory`], the last scan and where it was taken,
    /// and the escape map) to `out`, for FMU states.
    pub fn save(&self, out: &mut Vec<u8>) {
        let mut w = memory::Writer(out);
        for v in self.memory.to_array() {
            w.f64(v);
        }
        self.scan_memory.save(&mut w);
        self.escape.save(&mut w);
    }

    /// Restores memory written by [`Navigator::save`]; the whole slice must be read. On
    /// error nothing changes.
    pub fn load(&mut self, bytes: &[u8]) -> Result<(), MemoryError> {
        let mut r = memory::Reader::new(bytes);
        let mut a = [0.0; Memory::LEN];
        for v in &mut a {
            *v = r.f64()?;
        }
        let memory = Memory::from_array(&a).ok_or(MemoryError::Invalid("status code"))?;
        let scan_memory = ScanMemory::load(&mut r)?;
        let escape = escape::Escape::load(&mut r)?;
        memory::ReadExt::finish(r)?;
        self.memory = memory;
        self.scan_memory = scan_memory;
        self.escape = escape;
        Ok(())
    }

    /// The obstacles found in the last step's scan.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// One control step of length `h_s` (s) (> 0), from odometry, goal and lidar ranges (m).
    ///
    /// Non-finite odometry or goal gives a safe stop: zero wheel speeds and
    /// [`Status::InvalidInput`], and so do finite ones so large that the arithmetic
    /// overflows: every output is finite. Non-finite, negative or out-of-range ranges are no
    /// returns.
    ///
    /// The step is the chain scan → field → target → polar → filter → status; each stage
    /// below is one call.
    pub fn step(&mut self, odom: Pose2, goal: Pose2, ranges: &[f64], h_s: f64) -> StepOutput {
        if !odom.is_finite() || !goal.is_finite() {
            return self.safe_stop(h_s);
        }
        let p = self.params;
        // Poses are isometries: their headings are wrapped by construction. The scan was
        // taken at `odom`; the new command acts from `pose`, where the command in flight
        // brings the robot after `robot.latency`.
        let pose = self.predicted(odom);
        self.scan_memory.update(ranges, odom);
        let nearest = self.scan(ranges, pose);
        let field = apf::field(
            &p.gains,
            p.planner.repulsion,
            p.planner.ge_cui_exponent,
            pose.position(),
            goal,
            &self.obstacles,
        );
        let track = self.track(pose, goal, h_s);
        let decision = self.escape_decision(ranges, pose, goal, &track, nearest, h_s);
        let aim = self.aim(pose, goal, &field, nearest, decision, &track);
        // Arrival is stateful: the position counts as reached from the step it came within
        // `goal.tolerance` until the latch releases, so that a robot that brakes to a stop a
        // little beyond the tolerance, in the final rotation, still arrives.
        let arrived = self.memory.final_rotation
            && track.heading_error_rad.abs() <= p.planner.goal_heading_tolerance_rad;
        let desired = if arrived {
            Twist::ZERO
        } else {
            self.approach(aim.command, track.goal_distance_m)
        };
        let filtered = self.limit(desired, pose, h_s);
        let command = filtered.command;
        self.memory.previous = command;
        let status = self.status(arrived, track.since_progress_s);
        self.memory.status = status;
        let out = StepOutput {
            wheels: kinematics::wheel_speeds(&p.robot, command),
            command,
            polar_command: aim.command,
            polar: aim.polar,
            target: aim.target,
            field,
            obstacle_distance_m: nearest,
            status,
            filter_active: command != desired,
            filter_status: filtered.status,
            filter_slack: filtered.slack,
        };
        if out.is_finite() {
            out
        } else {
            // Finite inputs so large that the arithmetic overflows (|goal − odom| near
            // 1e308, say): the same safe stop as for non-finite ones.
            self.safe_stop(0.0)
        }
    }

    /// The safe stop on invalid odometry or goal; the clock advances by `h_s` (s).
    fn safe_stop(&mut self, h_s: f64) -> StepOutput {
        self.memory.previous = Twist::ZERO;
        self.memory.status = Status::InvalidInput;
        self.memory.time_s += h_s;
        StepOutput {
            obstacle_distance_m: self.params.lidar.range_max_m,
            status: Status::InvalidInput,
            ..StepOutput::default()
        }
    }

    /// Stage 1, the scan: the obstacle clusters of `ranges`, placed where the scan was
    /// taken (the scan memory's pose), each with its return nearest to the filter's
    /// look-ahead point of `pose`, where the command acts; returns the distance from where
    /// the scan was taken to the nearest return (m) (`lidar.range_max` without one).
    fn scan(&mut self, ranges: &[f64], pose: Pose2) -> f64 {
        let p = &self.params;
        let scan_pose = self.scan_memory.pose;
        self.beams.update(ranges.len(), &p.lidar);
        let l = p.filter.lookahead_m;
        let ahead = if scan_pose == pose {
            Point2::new(l, 0.0)
        } else {
            scan_pose.inverse_transform_point(&pose.transform_point(&Point2::new(l, 0.0)))
        };
        self.scan_memory.clusters(&p.lidar, &self.beams).place(
            scan_pose,
            ahead,
            &mut self.obstacles,
        )
    }

    /// The clock, the final-rotation latch and the progress tracker, advanced by one step.
    fn track(&mut self, pose: Pose2, goal: Pose2, h_s: f64) -> Track {
        let q = pose.position();
        let goal_distance_m = (goal.position() - q).norm();
        let heading_error_rad = wrap_angle((goal.rotation / pose.rotation).angle());
        let tol = self.params.planner.goal_tolerance_m;
        if goal_distance_m <= tol {
            self.memory.final_rotation = true;
        } else if goal_distance_m > 2.0 * tol {
            self.memory.final_rotation = false;
        }
        self.memory.time_s += h_s;
        let new_goal = self.goal_changed(goal);
        let since_progress_s = self.progress(goal, goal_distance_m, new_goal);
        Track {
            goal_distance_m,
            heading_error_rad,
            since_progress_s,
            new_goal,
        }
    }

    /// The pose the robot will be at when a command sent now reaches the wheels: `odom`
    /// moved along the exact arc of the command in flight for `robot.latency`. With no
    /// latency, `odom` itself.
    fn predicted(&self, odom: Pose2) -> Pose2 {
        let tau = self.params.robot.latency_s;
        if tau <= 0.0 {
            return odom;
        }
        let Twist {
            v_m_s: v,
            omega_rad_s: w,
        } = self.memory.previous;
        let (s0, c0) = odom.heading_sin_cos();
        let th1 = odom.theta() + w * tau;
        let (x, y) = if (w * tau).abs() < 1e-9 {
            (odom.x() + v * tau * c0, odom.y() + v * tau * s0)
        } else {
            let (s1, c1) = th1.sin_cos();
            (odom.x() + v / w * (s1 - s0), odom.y() - v / w * (c1 - c0))
        };
        pose2(x, y, th1)
    }

    /// The escape's map and mode, and its decision for this step: the scan is mapped from
    /// where it was taken (the scan memory's pose); the robot plans from `pose`.
    fn escape_decision(
        &mut self,
        ranges: &[f64],
        pose: Pose2,
        goal: Pose2,
        track: &Track,
        nearest_m: f64,
        h_s: f64,
    ) -> escape::Decision {
        let p = &self.params;
        if !p.escape.enabled {
            return escape::Decision::Plain;
        }
        let q = pose.position();
        self.escape
            .track_goal(q, goal.position(), track.new_goal, &p.escape);
        self.escape.map_scan(
            ranges,
            self.scan_memory.serial,
            &p.lidar,
            &self.beams,
            self.scan_memory.pose,
            escape::MapReach::of(&p.escape),
        );
        if self.memory.final_rotation {
            self.escape.settle();
            return escape::Decision::Plain;
        }
        let progress = escape::Progress {
            goal_distance_m: track.goal_distance_m,
            best_distance_m: self.memory.best_distance_m,
            since_progress_s: track.since_progress_s,
            nearest_obstacle_m: nearest_m,
        };
        let clock = escape::Clock {
            time_s: self.memory.time_s,
            h_s,
        };
        self.escape.decide(pose, goal, progress, clock, p)
    }

    /// Stages 2 to 4, field → target → polar: the target (a middle goal, the goal, or an
    /// escape target), its polar coordinates and the polar law's command. In the final
    /// rotation the robot holds position and turns to θ_goal.
    fn aim(
        &self,
        pose: Pose2,
        goal: Pose2,
        field: &apf::Field,
        nearest_m: f64,
        decision: escape::Decision,
        track: &Track,
    ) -> Aim {
        let p = &self.params;
        if self.memory.final_rotation {
            // ρ → 0: hold position and rotate to θ_goal.
            return Aim {
                target: goal,
                polar: polar::polar_coordinates(pose, goal),
                command: Twist::new(0.0, p.gains.k_alpha * track.heading_error_rad),
            };
        }
        let (target, kind) = match decision {
            escape::Decision::Plain => {
                let in_range = nearest_m <= p.gains.q_star_m;
                let t = middle_goal::middle_goal(
                    pose,
                    goal,
                    field.total(),
                    p.planner.step_max_m,
                    in_range,
                );
                (t.pose, t.kind)
            }
            escape::Decision::Target(t, true) => (t, TargetKind::Goal),
            escape::Decision::Target(t, false) => (t, TargetKind::Middle),
            // Brake: the robot's own pose as the target.
            escape::Decision::Stop => (pose, TargetKind::Middle),
        };
        let polar = polar::polar_coordinates(pose, target);
        let mut command = polar::polar_law(&p.gains, polar);
        if kind == TargetKind::Middle && polar.rho_m == 0.0 {
            command = Twist::ZERO;
        }
        Aim {
            target,
            polar,
            command,
        }
    }

    /// Stage 4b, the final approach's braking (`goal.brake`): a command faster than the
    /// robot can brake from at `goal.brake`·`limit.accel` within `goal_distance_m` (m) is
    /// slowed to that speed, and its turn rate in proportion, so that it keeps its
    /// curvature: the robot follows the polar law's path and stops at the goal. The polar
    /// law's v = kρ·ρ alone asks for more deceleration than the base has once kρ² ρ exceeds
    /// it, and the filter's acceleration limit then carries the robot past the goal. The
    /// cap applies only where it lies below `limit.v_max`: farther out the filter's speed
    /// limit is the tighter one.
    fn approach(&self, command: Twist, goal_distance_m: f64) -> Twist {
        let p = &self.params;
        // Squared speeds [m²/s²]: no square root on the steps far from the goal.
        let cap2 = 2.0 * p.planner.goal_brake * p.limits.accel_m_s2 * goal_distance_m;
        let v = command.v_m_s;
        if p.planner.goal_brake > 0.0
            && v > 0.0
            && v * v > cap2
            && cap2 < p.limits.v_max_m_s.powi(2)
        {
            let cap = cap2.sqrt();
            Twist::new(cap, command.omega_rad_s * (cap / v))
        } else {
            command
        }
    }

    /// Stage 5, the filter: the desired command within the limits and the safety rows.
    fn limit(&mut self, desired: Twist, pose: Pose2, h_s: f64) -> filter::Filtered {
        let p = &self.params;
        if !p.filter_enabled {
            return filter::Filtered {
                command: desired,
                status: filter::FilterStatus::Disabled,
                slack: 0.0,
            };
        }
        self.filter.filter(
            &p.robot,
            &p.limits,
            &p.filter,
            filter::Request {
                desired,
                previous: self.memory.previous,
                h_s,
                pose,
            },
            &self.obstacles,
        )
    }

    /// Stage 6, the status.
    fn status(&self, arrived: bool, since_progress_s: f64) -> Status {
        if arrived {
            return Status::Arrived;
        }
        match self.escape.mode() {
            _ if !self.params.escape.enabled => self.plain_status(since_progress_s),
            escape::Mode::Escaping => Status::Escaping,
            escape::Mode::Unreachable | escape::Mode::BudgetSpent => Status::Stuck,
            escape::Mode::Plain => self.plain_status(since_progress_s),
        }
    }

    /// True when the goal differs from the tracked one by more than the goal tolerances.
    fn goal_changed(&self, goal: Pose2) -> bool {
        let p = &self.params.planner;
        let s = &self.memory;
        (goal.position() - s.tracked_goal.position()).norm() > p.goal_tolerance_m
            || (goal.rotation / s.tracked_goal.rotation).angle().abs()
                > p.goal_heading_tolerance_rad
    }

    /// The progress tracker: the best goal distance, improved by at least `stuck.progress`.
    /// A new goal, arrival or the final rotation restart it. Returns the time since the last
    /// improvement (s).
    fn progress(&mut self, goal: Pose2, goal_distance: f64, new_goal: bool) -> f64 {
        let p = &self.params.planner;
        let s = &mut self.memory;
        if new_goal || s.final_rotation || goal_distance < s.best_distance_m - p.stuck_progress_m {
            s.tracked_goal = goal;
            s.best_distance_m = goal_distance;
            s.best_time_s = s.time_s;
        }
        s.time_s - s.best_time_s
    }

    /// The plain method's status: stuck after `stuck.window` without progress.
    fn plain_status(&self, since_progress_s: f64) -> Status {
        if due(since_progress_s, self.params.planner.stuck_window_s) {
            Status::Stuck
        } else {
            Status::Driving
        }
    }
}

/// The timers' tolerance (s): a timer that is due within it is due.
const CLOCK_TOLERANCE_S: f64 = 1e-9;

/// True when `elapsed_s` (s) has reached a timer's `period_s` (s), within
/// [`CLOCK_TOLERANCE_S`]. The clock sums step sizes that hosts derive from times in whole
/// nanoseconds (ROS time, FMI communication points), so the same run reaches a timer's end
/// a rounding error early or late, and a decision must not hang on that.
pub(crate) fn due(elapsed_s: f64, period_s: f64) -> bool {
    elapsed_s >= period_s - CLOCK_TOLERANCE_S
}

/// Helper for callers that hold a goal and a robot pose: the straight-line distance (m).
pub fn distance(a: Pose2, b: Pose2) -> f64 {
    (a.position() - b.position()).norm()
}
