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

use std::path::Path;
use std::time::Instant;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::traits::FmiImport;
use fmu_importer::{Fmi2, Refs, Standard as _, Variables};

use crate::params::{Kind, Owner, Param};
use crate::resample::{self, Beams, Resampler};
use crate::rosargs::Value;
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

/// The node's timing and checks.
#[derive(Clone, Debug)]
pub struct Config {
    /// Control rate [Hz].
    pub rate_hz: f64,
    /// Brake when the newest scan is older than this [s].
    pub scan_timeout_s: f64,
    /// Brake when the newest odometry is older than this [s].
    pub odom_timeout_s: f64,
    /// Accept goals in any frame. Off: a goal's `frame_id` must be empty or the odometry's,
    /// because the node has no transforms and the FMU plans in the odometry frame.
    pub any_goal_frame: bool,
    /// Publish the RViz markers and the escape path.
    pub markers: bool,
    /// Their rate [Hz].
    pub markers_rate_hz: f64,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            scan_timeout_s: 0.5,
            odom_timeout_s: 0.2,
            any_goal_frame: false,
            markers: true,
            markers_rate_hz: 5.0,
        }
    }
}

/// Why the robot is braked. The text names the cause and, for a bad message, the field and
/// the value.
#[derive(Clone, Debug, PartialEq)]
pub enum Brake {
    /// No goal yet.
    NoGoal,
    /// The goal is invalid.
    InvalidGoal(String),
    /// No scan yet (`None`), or the newest is this old [s].
    ScanStale(Option<f64>),
    /// The newest scan is malformed.
    InvalidScan(String),
    /// No odometry yet (`None`), or the newest is this old [s].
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

/// What one FMU step answers: the navigator interface's [`fmu_importer::Control`].
pub use fmu_importer::Control as Step;

/// The navigator the node steps: the FMU, or anything with its step and reset.
pub trait Navigator {
    /// The FMU's beam geometry.
    fn beams(&self) -> Beams;
    /// One `fmi2DoStep` from `t_s` [s] by `inputs.h_s`.
    fn step(&mut self, t_s: f64, inputs: fmu_importer::Inputs<'_>) -> Result<Step, String>;
    /// Back to the state after initialisation, parameters kept.
    fn reset(&mut self) -> Result<(), String>;
    /// Sets the parameter `name` to `value` (Booleans: 0 or 1) on the running navigator,
    /// for the next step and after a reset; the navigator keeps its value when it refuses,
    /// with the reason.
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let _ = value;
        Err(format!(
            "parameter `{name}` cannot be set on this navigator"
        ))
    }
    /// What the last step shows ([`View`]); `None` when the navigator has nothing to show.
    fn view(&mut self) -> Result<Option<View>, String> {
        Ok(None)
    }
}

/// The value references a [`View`] is read from.
#[derive(Clone, Debug)]
struct ViewRefs {
    /// attractive x, y, repulsive x, y, total x, y.
    forces: [u32; 6],
    /// `obstacle.clusters`, `plan.points`.
    counts: [u32; 2],
    obstacle_x: Vec<u32>,
    obstacle_y: Vec<u32>,
    plan_x: Vec<u32>,
    plan_y: Vec<u32>,
}

impl ViewRefs {
    fn of(vars: &Variables) -> Result<Self, fmu_importer::Error> {
        use navigator::interface as i;
        let one = |p: &i::Port| vars.get(p.name);
        let array = |p: &i::Port, n: usize| {
            (1..=n)
                .map(|k| vars.get(&format!("{}[{k}]", p.name)))
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(Self {
            forces: [
                one(&i::APF_ATTRACTIVE_X)?,
                one(&i::APF_ATTRACTIVE_Y)?,
                one(&i::APF_REPULSIVE_X)?,
                one(&i::APF_REPULSIVE_Y)?,
                one(&i::APF_FORCE_X)?,
                one(&i::APF_FORCE_Y)?,
            ],
            counts: [one(&i::OBSTACLE_CLUSTERS)?, one(&i::PLAN_POINTS)?],
            obstacle_x: array(&i::OBSTACLE_X, i::OBSTACLES_OUT)?,
            obstacle_y: array(&i::OBSTACLE_Y, i::OBSTACLES_OUT)?,
            plan_x: array(&i::PLAN_X, i::PLAN_OUT)?,
            plan_y: array(&i::PLAN_Y, i::PLAN_OUT)?,
        })
    }
}

/// The packaged FMU through the `fmi` crate's importer, as the tests load it.
pub struct FmuNavigator {
    // Field order: the instance is dropped (fmi2FreeInstance) before the import unloads the
    // library.
    inst: InstanceCS,
    _import: Fmi2Import,
    vars: Variables,
    refs: Refs,
    /// `None` for an FMU without the view's outputs (an older interface).
    view_refs: Option<ViewRefs>,
    params: Vec<(String, f64)>,
    beams: Beams,
    /// Scratch for the inputs of a step.
    values: Vec<f64>,
}

/// The parameters of an FMI 2.0 `modelDescription.xml` as ROS parameters: name, type,
/// range from `min` and `max` (unbounded without them), description with the unit, the
/// start value, and the `fixed` ones read-only.
pub fn fmu_parameters(xml: &str) -> Result<Vec<Param>, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let mut out = Vec::new();
    for v in doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        if v.attribute("causality") != Some("parameter") {
            continue;
        }
        let name = v.attribute("name").unwrap_or_default().to_string();
        let Some(ty) = v.children().find(|c| c.is_element()) else {
            continue;
        };
        let num = |a: &str| ty.attribute(a).and_then(|s| s.parse::<f64>().ok());
        let (kind, value) = match ty.tag_name().name() {
            "Real" => (
                Kind::Double {
                    min: num("min").unwrap_or(-f64::MAX),
                    max: num("max").unwrap_or(f64::MAX),
                },
                Value::Double(num("start").unwrap_or(0.0)),
            ),
            "Integer" => (
                Kind::Integer {
                    min: num("min").map_or(i64::from(i32::MIN), |m| m as i64),
                    max: num("max").map_or(i64::from(i32::MAX), |m| m as i64),
                },
                Value::Integer(num("start").unwrap_or(0.0) as i64),
            ),
            "Boolean" => (
                Kind::Bool,
                Value::Bool(matches!(ty.attribute("start"), Some("true" | "1"))),
            ),
            _ => continue,
        };
        let mut description = v.attribute("description").unwrap_or_default().to_string();
        if let Some(u) = ty.attribute("unit")
            && !description.contains(&format!("[{u}]"))
        {
            description = format!("{description} [{u}]");
        }
        out.push(Param {
            name,
            kind,
            description,
            read_only: v.attribute("variability") == Some("fixed"),
            value,
            owner: Owner::Fmu,
        });
    }
    Ok(out)
}

impl FmuNavigator {
    /// The parameters of the FMU at `path` ([`fmu_parameters`]), without instantiating it.
    pub fn describe(path: &Path) -> anyhow::Result<Vec<Param>> {
        let import = Fmi2::load(path)?;
        let xml = import.archive_path().join("modelDescription.xml");
        let text =
            std::fs::read_to_string(&xml).map_err(|e| anyhow::anyhow!("{}: {e}", xml.display()))?;
        fmu_parameters(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// Loads `path`, instantiates it as `instance`, sets `params` (FMU names; Booleans as 0
    /// or 1) and initialises it. Every refused parameter is an error naming it.
    pub fn load(path: &Path, instance: &str, params: Vec<(String, f64)>) -> anyhow::Result<Self> {
        use anyhow::Context as _;
        let import = Fmi2::load(path)?;
        let md = import.model_description();
        let vars = Fmi2::variables(&import)?;
        let count = vars.beams;
        let start = |name: &str| -> anyhow::Result<f64> {
            if let Some((_, v)) = params.iter().rev().find(|(n, _)| n == name) {
                return Ok(*v);
            }
            md.get_model_variables()
                .find(|v| v.name == name)
                .and_then(|v| match &v.elem {
                    fmi::fmi2::schema::ScalarVariableElement::Real(r) => r.start,
                    _ => None,
                })
                .with_context(|| format!("{}: no Real start value of `{name}`", path.display()))
        };
        if count == 0 {
            anyhow::bail!(
                "{}: no lidar.range[i] inputs: not a KobukiNavigator FMU",
                path.display()
            );
        }
        let beams = Beams {
            count,
            angle_min_rad: start("lidar.angle_min")?,
            angle_increment_rad: start("lidar.angle_increment")?,
        };
        let refs = Refs::new::<Fmi2>(&vars)?;
        let mut inst = Fmi2::instantiate(&import, instance, true)
            .map_err(|e| anyhow::anyhow!("{}: instantiating: {e}", path.display()))?;
        fmu_importer::initialise::<Fmi2>(&mut inst, &vars, &params)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        Ok(Self {
            inst,
            _import: import,
            view_refs: ViewRefs::of(&vars).ok(),
            vars,
            refs,
            params,
            beams,
            values: Vec::new(),
        })
    }
}

impl Navigator for FmuNavigator {
    fn beams(&self) -> Beams {
        self.beams
    }

    fn step(&mut self, t_s: f64, inputs: fmu_importer::Inputs<'_>) -> Result<Step, String> {
        fmu_importer::step::<Fmi2>(&mut self.inst, &self.refs, t_s, inputs, &mut self.values)
            .map_err(|e| e.to_string())
    }

    fn reset(&mut self) -> Result<(), String> {
        Common::reset(&mut self.inst).map_err(|e| format!("fmi2Reset: {e}"))?;
        fmu_importer::initialise::<Fmi2>(&mut self.inst, &self.vars, &self.params)
            .map_err(|e| e.to_string())
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let vr = self.vars.get(name).map_err(|e| e.to_string())?;
        let boolean = self.vars.booleans.contains(&vr);
        crate::logging::take_fmu_error();
        Fmi2::set_parameter(&mut self.inst, vr, value, boolean).map_err(|e| {
            crate::logging::take_fmu_error().unwrap_or_else(|| format!("`{name}` = {value}: {e}"))
        })?;
        self.params.retain(|(n, _)| n != name);
        self.params.push((name.to_string(), value));
        Ok(())
    }

    fn view(&mut self) -> Result<Option<View>, String> {
        let Some(r) = &self.view_refs else {
            return Ok(None);
        };
        let e = |e: fmu_importer::Error| e.to_string();
        let mut f = [0.0; 6];
        Fmi2::get_reals(&mut self.inst, &r.forces, &mut f).map_err(e)?;
        let mut counts = [0; 2];
        Fmi2::get_integers(&mut self.inst, &r.counts, &mut counts).map_err(e)?;
        let mut points = |xs: &[u32], ys: &[u32], n: i32| -> Result<Vec<(f64, f64)>, String> {
            let n = (n.max(0) as usize).min(xs.len());
            let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
            Fmi2::get_reals(&mut self.inst, &xs[..n], &mut x).map_err(e)?;
            Fmi2::get_reals(&mut self.inst, &ys[..n], &mut y).map_err(e)?;
            Ok(x.into_iter().zip(y).collect())
        };
        let obstacles = points(&r.obstacle_x, &r.obstacle_y, counts[0])?;
        let plan = points(&r.plan_x, &r.plan_y, counts[1])?;
        Ok(Some(View {
            attractive: (f[0], f[1]),
            repulsive: (f[2], f[3]),
            total: (f[4], f[5]),
            obstacles,
            plan,
        }))
    }
}

/// What one tick publishes.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// The command: the FMU's `cmd.v`/`cmd.omega`, or zero while braked.
    pub twist: Twist,
    /// The FMU's `status.code`, or the brake's [`code`].
    pub status: i32,
    /// The FMU's `filter.status`; −1 while braked (the filter did not run).
    pub filter_status: i32,
    /// The current middle goal in the odometry frame (x [m], y [m], θ [rad]), when the FMU
    /// stepped.
    pub mid: Option<(f64, f64, f64)>,
    /// "driving", or why the robot is braked.
    pub text: String,
    /// Lines to log this tick: a brake episode's start, change and end, once each.
    pub log: Vec<String>,
    /// Wall time of the `fmi2DoStep` call (set, step, get) [s], when the FMU stepped.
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
pub struct Control<N: Navigator> {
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
    /// Header stamp of the newest scan [s since the epoch], until a tick uses it.
    fresh_scan_stamp_s: Option<f64>,
}

/// The planar pose (x [m], y [m], yaw [rad]) of `p`, or why it has none: a position that is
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

impl<N: Navigator> Control<N> {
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

    /// The ranges [m] the FMU gets (after resampling the newest valid scan).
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

    /// The header stamp [s since the epoch] of the scan this tick used for the first time.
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
            let inputs = fmu_importer::Inputs {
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

    /// The newest valid odometry pose (x [m], y [m], yaw [rad]).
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
