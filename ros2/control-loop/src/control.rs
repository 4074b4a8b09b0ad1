//! One control tick, without DDS: the latest inputs and their freshness, one `fmi2DoStep`,
//! and the brake with the reason it says.
//!
//! [`Control`] takes messages as they arrive ([`Control::on_scan`], [`Control::on_odom`],
//! [`Control::on_goal`]) and is ticked at the control rate ([`Control::tick`]). Every time is
//! a monotonic clock reading in seconds, passed in, so the logic runs in tests without a clock.
//!
//! The robot is braked (a zero Twist) when a goal is missing or invalid, when the latest scan
//! or odometry is invalid, when no scan came for `scan_timeout_s` or no odometry for
//! `odom_timeout_s`, and when the FMU reports an error. Each brake episode is logged once,
//! when it starts (and when it changes cause), with its cause; its end is logged once too.
//! While braked, the FMU is not stepped. When driving resumes, the FMU is reset and
//! initialised again, so that its velocity filter starts from rest, as the braked robot does
//! (the FMU's acceleration limits act on its own last command).

use std::time::Instant;

use crate::resample::{self, Beams, Resampler};
pub use crate::settings::Config;
pub use ros2_msgs::markers::View;
use ros2_msgs::msgs::{LaserScan, Odometry, Pose, PoseStamped, Twist};

/// The status codes the node publishes: the FMU's own `status.code` while it drives, or one
/// of these while the node brakes.
pub mod code {
    /// No goal has been received yet.
    pub const NO_GOAL: i32 = 10;
    /// The latest goal is invalid (not finite, no planar heading, or another frame).
    pub const INVALID_GOAL: i32 = 11;
    /// No scan yet, or none for longer than the scan timeout.
    pub const SCAN_STALE: i32 = 12;
    /// The latest scan is malformed.
    pub const INVALID_SCAN: i32 = 13;
    /// No odometry yet, or none for longer than the odometry timeout.
    pub const ODOM_STALE: i32 = 14;
    /// The latest odometry is not finite or has no planar heading.
    pub const INVALID_ODOM: i32 = 15;
    /// The FMU returned an error, or could not be reset.
    pub const FMU_ERROR: i32 = 16;
}

/// Why the robot is braked. The text names the cause and, for a bad message, the field and
/// the value.
#[derive(Clone, Debug, PartialEq)]
pub enum Brake {
    /// No goal yet.
    NoGoal,
    /// The goal is invalid.
    InvalidGoal(String),
    /// No scan yet (`None`), or the newest is this old (s).
    ScanStale(Option<f64>),
    /// The newest scan is malformed.
    InvalidScan(String),
    /// No odometry yet (`None`), or the newest is this old (s).
    OdomStale(Option<f64>),
    /// The newest odometry is invalid.
    InvalidOdom(String),
    /// The FMU failed.
    Fmu(String),
}

impl Brake {
    /// The status code published for it ([`code`]).
    pub fn code(&self) -> i32 {
        match self {
            Self::NoGoal => code::NO_GOAL,
            Self::InvalidGoal(_) => code::INVALID_GOAL,
            Self::ScanStale(_) => code::SCAN_STALE,
            Self::InvalidScan(_) => code::INVALID_SCAN,
            Self::OdomStale(_) => code::ODOM_STALE,
            Self::InvalidOdom(_) => code::INVALID_ODOM,
            Self::Fmu(_) => code::FMU_ERROR,
        }
    }

    /// The text published for it, with the timeouts of `cfg`.
    pub fn text(&self, cfg: &Config) -> String {
        match self {
            Self::NoGoal => "braking: no goal yet (publish a geometry_msgs/PoseStamped)".into(),
            Self::InvalidGoal(e) => format!("braking: invalid goal: {e}"),
            Self::ScanStale(None) => "braking: no scan received yet".into(),
            Self::ScanStale(Some(age)) => format!(
                "braking: no scan for {age:.2} s (scan timeout {} s)",
                cfg.scan_timeout_s
            ),
            Self::InvalidScan(e) => format!("braking: invalid scan: {e}"),
            Self::OdomStale(None) => "braking: no odometry received yet".into(),
            Self::OdomStale(Some(age)) => format!(
                "braking: no odometry for {age:.2} s (odometry timeout {} s)",
                cfg.odom_timeout_s
            ),
            Self::InvalidOdom(e) => format!("braking: invalid odometry: {e}"),
            Self::Fmu(e) => format!("braking: FMU error: {e}"),
        }
    }

    /// The same kind of cause, whatever its details (an episode is one kind).
    fn same_kind(&self, other: &Self) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }
}

/// What one FMU step answers: the navigator interface's [`Control`](navigator_interface::ports::Control).
pub use navigator_interface::ports::Control as Step;

/// The navigator the node steps: the FMU, or the navigator in-process.
pub use navigator_interface::stepper::Stepper;

/// What one tick publishes.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// The command: the FMU's `cmd.v`/`cmd.omega`, or zero while braked.
    pub twist: Twist,
    /// The FMU's `status.code`, or the brake's [`code`].
    pub status: i32,
    /// The FMU's `filter.status`; −1 while braked (the filter did not run).
    pub filter_status: i32,
    /// The current middle goal in the odometry frame (x (m), y (m), θ (rad)), when the FMU
    /// stepped.
    pub mid: Option<(f64, f64, f64)>,
    /// "driving", or why the robot is braked.
    pub text: String,
    /// Lines to log this tick: a brake episode's start, change and end, once each.
    pub log: Vec<String>,
    /// Wall time of the `fmi2DoStep` call (set, step, get) (s), when the FMU stepped.
    pub step_s: Option<f64>,
}

/// The latest of one kind of input: a value with its arrival time, or why the latest
/// message was refused.
#[derive(Clone, Debug)]
enum Latest<T> {
    None,
    Valid { value: T, at_s: f64 },
    Invalid(String),
}

/// The control loop's state.
pub struct Control<N: Stepper> {
    nav: N,
    cfg: Config,
    beams: Beams,
    resampler: Option<Resampler>,
    ranges: Vec<f64>,
    scan: Latest<()>,
    odom: Latest<(f64, f64, f64)>,
    odom_frame: String,
    goal: Latest<(f64, f64, f64)>,
    /// The newest goal's frame, without a leading slash.
    goal_frame: String,
    brake: Option<Brake>,
    /// The FMU must be reset before its next step.
    reset_pending: bool,
    last_tick_s: Option<f64>,
    fmu_time_s: f64,
    /// Header stamp of the newest scan (s since the epoch), until a tick uses it.
    fresh_scan_stamp_s: Option<f64>,
}

/// The planar pose (x (m), y (m), yaw (rad)) of `p`, or why it has none: a position that is
/// not finite, or an orientation without a planar heading. `field` names `p` in the message.
fn planar(p: &Pose, field: &str) -> Result<(f64, f64, f64), String> {
    for (axis, v) in [("x", p.position.x), ("y", p.position.y)] {
        if !v.is_finite() {
            return Err(format!(
                "{field}.position.{axis} = {v}: valid is a finite number"
            ));
        }
    }
    let q = p.orientation;
    let yaw = q.yaw().ok_or_else(|| {
        format!(
            "{field}.orientation = ({}, {}, {}, {}) has no planar heading: valid is a finite \
             quaternion of non-zero norm",
            q.x, q.y, q.z, q.w
        )
    })?;
    Ok((p.position.x, p.position.y, yaw))
}

/// The frame without a leading slash (ROS 1 style names).
fn frame(f: &str) -> &str {
    f.strip_prefix('/').unwrap_or(f)
}

impl<N: Stepper> Control<N> {
    /// A loop around `nav`, braked until a goal, a scan and odometry arrive.
    pub fn new(nav: N, cfg: Config) -> Self {
        let beams = nav.beams();
        Self {
            nav,
            cfg,
            beams,
            resampler: None,
            ranges: vec![f64::INFINITY; beams.count],
            scan: Latest::None,
            odom: Latest::None,
            odom_frame: String::new(),
            goal: Latest::None,
            goal_frame: String::new(),
            brake: None,
            reset_pending: false,
            last_tick_s: None,
            fmu_time_s: 0.0,
            fresh_scan_stamp_s: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The configuration, to change between ticks.
    pub fn config_mut(&mut self) -> &mut Config {
        &mut self.cfg
    }

    /// The navigator.
    pub fn navigator(&self) -> &N {
        &self.nav
    }

    /// The navigator, to set its parameters between ticks.
    pub fn navigator_mut(&mut self) -> &mut N {
        &mut self.nav
    }

    /// The ranges (m) the FMU gets (after resampling the newest valid scan).
    pub fn ranges(&self) -> &[f64] {
        &self.ranges
    }

    /// A scan arrived at `now_s`.
    pub fn on_scan(&mut self, scan: &LaserScan, now_s: f64) {
        if let Err(e) = resample::check(scan) {
            self.scan = Latest::Invalid(e.to_string());
            return;
        }
        if !self.resampler.as_ref().is_some_and(|r| r.fits(scan)) {
            self.resampler = Some(Resampler::new(scan, self.beams));
        }
        if let Some(r) = &self.resampler {
            r.apply(scan, &mut self.ranges);
        }
        self.scan = Latest::Valid {
            value: (),
            at_s: now_s,
        };
        self.fresh_scan_stamp_s = Some(scan.header.stamp.as_secs_f64());
    }

    /// Odometry arrived at `now_s`.
    pub fn on_odom(&mut self, odom: &Odometry, now_s: f64) {
        self.odom = match planar(&odom.pose.pose, "Odometry.pose.pose") {
            Ok(value) => {
                self.odom_frame = frame(&odom.header.frame_id).to_string();
                Latest::Valid { value, at_s: now_s }
            }
            Err(e) => Latest::Invalid(e),
        };
    }

    /// A goal arrived at `now_s`. It replaces the current goal at once, valid or not.
    pub fn on_goal(&mut self, goal: &PoseStamped, now_s: f64) {
        self.goal = match planar(&goal.pose, "PoseStamped.pose") {
            Ok(value) => Latest::Valid { value, at_s: now_s },
            Err(e) => Latest::Invalid(e),
        };
        self.goal_frame = frame(&goal.header.frame_id).to_string();
    }

    /// Why the goal's frame cannot be used, if it cannot: the node has no transforms, so the
    /// goal must be in the odometry frame (checked whenever either changes, whichever came
    /// first).
    fn goal_frame_error(&self) -> Option<String> {
        let (g, o) = (&self.goal_frame, &self.odom_frame);
        (!self.cfg.any_goal_frame && !g.is_empty() && !o.is_empty() && g != o).then(|| {
            format!(
                "PoseStamped.header.frame_id = `{g}`, but the odometry frame is `{o}`: the node \
                 has no transforms; send goals in `{o}` (RViz: Fixed Frame), or start it with \
                 --any-goal-frame"
            )
        })
    }

    /// Why the robot must brake at `now_s`, if it must (before stepping the FMU).
    fn input_brake(&self, now_s: f64) -> Option<Brake> {
        match &self.goal {
            Latest::None => return Some(Brake::NoGoal),
            Latest::Invalid(e) => return Some(Brake::InvalidGoal(e.clone())),
            Latest::Valid { .. } => {
                if let Some(e) = self.goal_frame_error() {
                    return Some(Brake::InvalidGoal(e));
                }
            }
        }
        match &self.scan {
            Latest::None => return Some(Brake::ScanStale(None)),
            Latest::Invalid(e) => return Some(Brake::InvalidScan(e.clone())),
            Latest::Valid { at_s, .. } if now_s - at_s > self.cfg.scan_timeout_s => {
                return Some(Brake::ScanStale(Some(now_s - at_s)));
            }
            Latest::Valid { .. } => {}
        }
        match &self.odom {
            Latest::None => Some(Brake::OdomStale(None)),
            Latest::Invalid(e) => Some(Brake::InvalidOdom(e.clone())),
            Latest::Valid { at_s, .. } if now_s - at_s > self.cfg.odom_timeout_s => {
                Some(Brake::OdomStale(Some(now_s - at_s)))
            }
            Latest::Valid { .. } => None,
        }
    }

    /// The header stamp (s since the epoch) of the scan this tick used for the first time.
    pub fn take_fresh_scan_stamp(&mut self) -> Option<f64> {
        self.fresh_scan_stamp_s.take()
    }

    /// One control tick at `now_s`.
    pub fn tick(&mut self, now_s: f64) -> Output {
        let period = 1.0 / self.cfg.rate_hz;
        // The step is the time since the last tick, at most two periods: after a stall the
        // acceleration limits then allow no more change than two ticks would.
        let h_s = self
            .last_tick_s
            .map_or(period, |t| (now_s - t).clamp(1e-6, 2.0 * period));
        self.last_tick_s = Some(now_s);
        let mut log = Vec::new();
        let mut step_s = None;
        let mut brake = self.input_brake(now_s);
        let mut stepped = None;
        if brake.is_none() && self.reset_pending {
            match self.nav.reset() {
                Ok(()) => {
                    self.reset_pending = false;
                    // A reset FMU starts its time at 0 again.
                    self.fmu_time_s = 0.0;
                }
                Err(e) => brake = Some(Brake::Fmu(e)),
            }
        }
        if brake.is_none() {
            let (Latest::Valid { value: odom, .. }, Latest::Valid { value: goal, .. }) =
                (&self.odom, &self.goal)
            else {
                unreachable!("input_brake checked both")
            };
            let t0 = Instant::now();
            let inputs = navigator_interface::ports::Inputs {
                odom: *odom,
                goal: *goal,
                ranges: &self.ranges,
                h_s,
            };
            let r = self.nav.step(self.fmu_time_s, inputs);
            step_s = Some(t0.elapsed().as_secs_f64());
            match r {
                Ok(s) if s.v_m_s.is_finite() && s.omega_rad_s.is_finite() => {
                    self.fmu_time_s += h_s;
                    stepped = Some(s);
                }
                Ok(s) => {
                    brake = Some(Brake::Fmu(format!(
                        "non-finite command cmd.v = {}, cmd.omega = {}",
                        s.v_m_s, s.omega_rad_s
                    )))
                }
                Err(e) => brake = Some(Brake::Fmu(e)),
            }
        }
        match (&self.brake, &brake) {
            (None, Some(b)) => log.push(b.text(&self.cfg)),
            (Some(old), Some(b)) if !old.same_kind(b) => log.push(b.text(&self.cfg)),
            (Some(old), None) => log.push(format!(
                "driving again after: {}",
                old.text(&self.cfg).trim_start_matches("braking: ")
            )),
            _ => {}
        }
        if brake.is_some() {
            // The FMU starts from rest when driving resumes (and recovers after an error).
            self.reset_pending = true;
        }
        self.brake = brake;
        match (&self.brake, stepped) {
            (Some(b), _) => Output {
                twist: Twist::default(),
                status: b.code(),
                filter_status: -1,
                mid: None,
                text: b.text(&self.cfg),
                log,
                step_s,
            },
            (None, Some(s)) => Output {
                twist: Twist::planar(s.v_m_s, s.omega_rad_s),
                status: s.status,
                filter_status: s.filter_status,
                mid: Some(s.mid),
                text: match s.status {
                    1 => "arrived".into(),
                    2 => "stopped: stuck or unreachable (the FMU's status.code 2)".into(),
                    3 => "stopped: the FMU refused an input (status.code 3)".into(),
                    4 => "driving: escaping a local minimum".into(),
                    _ => "driving".into(),
                },
                log,
                step_s,
            },
            (None, None) => unreachable!("no brake means a step"),
        }
    }

    /// The newest valid odometry pose (x (m), y (m), yaw (rad)).
    pub fn odom(&self) -> Option<(f64, f64, f64)> {
        match self.odom {
            Latest::Valid { value, .. } => Some(value),
            _ => None,
        }
    }

    /// The odometry frame (for the middle goal's header), `odom` until odometry names one.
    pub fn odom_frame(&self) -> &str {
        if self.odom_frame.is_empty() {
            "odom"
        } else {
            &self.odom_frame
        }
    }
}
