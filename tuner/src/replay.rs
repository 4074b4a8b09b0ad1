//! `tuner replay`: a recording's inputs fed back through the navigator at the recorded tick
//! times, and the commands compared with the recorded ones.
//!
//! The replay runs the node's own control tick ([`ros2_control_loop::control::Control`]): the
//! newest scan, odometry and goal a tick took, their freshness, the brake, one navigator
//! step. So a recording of `kobuki-navigator-node --record` replays bit for bit against the
//! FMU it was made with:
//!
//! - the parameters come from the recording's metadata ([`recording::PARAMETERS`]), the ones
//!   set while the node ran from `/parameter_events`, at the tick they were set before;
//! - each tick steps at the control clock on the tick channel ([`recording::tick_topic`]),
//!   with the messages recorded before it since the last tick.
//!
//! A recording without a tick channel (`tuner simulate --mcap`) ticks at each recorded
//! command's log time; its steps then come from differences of whole nanoseconds, so the
//! comparison shows how close the replay comes rather than identity.
//!
//! With other parameters (`--gains`, `--set`), which win over the recorded ones, the replay
//! is an open-loop what-if: what the navigator would have commanded on the same inputs.

use std::collections::BTreeMap;
use std::path::Path;

use crate::recording::Topic;
use ros2_bag::{BagError, BagWriter, Recorded, Recording};
use ros2_control_loop::control::{Config, Control, Output, Stepper};
use ros2_control_loop::recording;
use ros2_msgs::msgs::{
    Float64, Int32, LaserScan, Odometry, ParameterEvent, PoseStamped, Twist, type_name,
};

/// Why a recording cannot be replayed. Each message names the file, the channel or the
/// parameter.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file could not be read or written.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The recording lacks what a replay needs, or holds what it cannot use.
    #[error("{0}")]
    Recording(String),
    /// The navigator refused a parameter or could not be made.
    #[error("{0}")]
    Navigator(String),
}

/// Where one tick's replayed command first differs from the recorded one.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// The tick's control clock (s).
    pub t_s: f64,
    /// The recorded command (v (m/s), ω (rad/s)) and status.
    pub recorded: (f64, f64, i32),
    /// The replayed command and status.
    pub replayed: (f64, f64, i32),
}

/// What a replay found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Ticks replayed.
    pub ticks: usize,
    /// Ticks with a recorded command to compare with.
    pub compared: usize,
    /// Compared ticks whose command or status differs in any bit.
    pub differing: usize,
    /// The first of them.
    pub first: Option<Difference>,
    /// The largest |Δv| (m/s) and |Δω| (rad/s) over the compared ticks.
    pub max_abs_diff: (f64, f64),
    /// True when the ticks came from the tick channel; false when from the commands' times.
    pub tick_channel: bool,
    /// Parameter sets taken from `/parameter_events`.
    pub parameter_sets: usize,
    /// Recorded parameter sets skipped because `--gains` or `--set` overrides them.
    pub parameter_sets_overridden: usize,
    /// Why the recording ends early, when it does ([`Recording::truncated`]).
    pub truncated: Option<String>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(why) = &self.truncated {
            writeln!(
                f,
                "truncated recording: {why}; replayed what is there (a recorder that was killed leaves its last incomplete chunk out)"
            )?;
        }
        let source = if self.tick_channel {
            "the recorded control clock"
        } else {
            "the recorded commands' times (no tick channel: steps from whole nanoseconds, so \
             a simulation's commands come back within rounding, not bit for bit)"
        };
        writeln!(
            f,
            "{} ticks replayed at {source}; {} parameter sets from /parameter_events{}",
            self.ticks,
            self.parameter_sets,
            if self.parameter_sets_overridden > 0 {
                format!(
                    " ({} more skipped: overridden by --gains/--set)",
                    self.parameter_sets_overridden
                )
            } else {
                String::new()
            }
        )?;
        match &self.first {
            None => write!(
                f,
                "commands identical to the recording: {} of {} ticks, bit for bit",
                self.compared, self.compared
            ),
            Some(d) => write!(
                f,
                "commands differ in {} of {} ticks; first at t = {:.3} s: recorded v = {} m/s, \
                 omega = {} rad/s, status {}; replayed v = {} m/s, omega = {} rad/s, status {}; \
                 largest |dv| = {:.3e} m/s, |domega| = {:.3e} rad/s",
                self.differing,
                self.compared,
                d.t_s,
                d.recorded.0,
                d.recorded.1,
                d.recorded.2,
                d.replayed.0,
                d.replayed.1,
                d.replayed.2,
                self.max_abs_diff.0,
                self.max_abs_diff.1
            ),
        }
    }
}

/// The channels of a recording that a replay reads, by topic.
#[derive(Clone, Debug)]
pub struct Channels {
    /// The scans (`sensor_msgs/msg/LaserScan`).
    pub scan: String,
    /// The odometry (`nav_msgs/msg/Odometry`).
    pub odom: String,
    /// The goals (`geometry_msgs/msg/PoseStamped`).
    pub goal: String,
    /// The commands (`geometry_msgs/msg/Twist`).
    pub cmd_vel: String,
    /// The status (`std_msgs/msg/Int32`), when recorded.
    pub status: Option<String>,
    /// The control clock, in a node's recording.
    pub tick: Option<String>,
}

impl Channels {
    /// The channels of `rec`: the node's topics as its parameters name them, or the ones
    /// `tuner simulate --mcap` writes. An error names the channel missing, and says when
    /// the file is truncated.
    pub fn of(rec: &Recording) -> Result<Self, ReplayError> {
        let table = rec.metadata.get(recording::PARAMETERS);
        // The node's topic parameter, or the channel `tuner simulate --mcap` writes.
        let topic = |key: &str, default: Topic| {
            table
                .and_then(|t| t.get(key))
                .map(|t| t.trim_matches('\'').to_string())
                .unwrap_or_else(|| default.name().to_string())
        };
        let tick_topics: Vec<String> = topics_of(rec, &type_name::<Float64>())
            .into_iter()
            .filter(|t| t.rsplit('/').next() == Some(recording::TICK))
            .collect();
        if tick_topics.len() > 1 {
            return Err(ReplayError::Recording(format!(
                "several tick channels: {tick_topics:?}"
            )));
        }
        let torn = |e: ReplayError| match (&rec.truncated, e) {
            (Some(why), ReplayError::Recording(m)) => {
                ReplayError::Recording(format!("{m}; the recording is truncated: {why}"))
            }
            (_, e) => e,
        };
        Ok(Self {
            scan: channel::<LaserScan>(rec, &topic("scan_topic", Topic::Scan)).map_err(torn)?,
            odom: channel::<Odometry>(rec, &topic("odom_topic", Topic::Odom)).map_err(torn)?,
            goal: channel::<PoseStamped>(rec, &topic("goal_topic", Topic::Goal)).map_err(torn)?,
            cmd_vel: channel::<Twist>(rec, &topic("cmd_vel_topic", Topic::CmdVel)).map_err(torn)?,
            // Relative: the node's status under any namespace.
            status: channel::<Int32>(rec, Topic::Status.name().trim_start_matches('/')).ok(),
            tick: tick_topics.into_iter().next(),
        })
    }
}

/// The topics of `rec` of the ROS type `ty`.
fn topics_of(rec: &Recording, ty: &str) -> Vec<String> {
    let mut v: Vec<String> = rec
        .messages
        .iter()
        .filter(|m| m.type_name == ty)
        .map(|m| m.topic.clone())
        .collect();
    v.sort();
    v.dedup();
    v
}

/// Whether the resolved `topic` is the ROS name `name` (absolute, or relative to any
/// namespace).
fn names(topic: &str, name: &str) -> bool {
    match name.strip_prefix('/') {
        Some(_) => topic == name,
        None => topic == format!("/{name}") || topic.ends_with(&format!("/{name}")),
    }
}

/// The one topic of type `M` named `name`, or an error naming what there is.
fn channel<M: ros2_msgs::msgs::RosType>(
    rec: &Recording,
    name: &str,
) -> Result<String, ReplayError> {
    let ty = type_name::<M>();
    let all = topics_of(rec, &ty);
    let hits: Vec<&String> = all.iter().filter(|t| names(t, name)).collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        _ => Err(ReplayError::Recording(format!(
            "no single {ty} channel named `{name}` in the recording (its {ty} channels: {all:?})"
        ))),
    }
}

/// A recorded value of the node's parameter table, as [`Config::set`] and the navigator
/// take it: Booleans as 0 or 1; `None` for text.
pub fn parse_value(text: &str) -> Option<f64> {
    match text {
        "true" => Some(1.0),
        "false" => Some(0.0),
        t => t.parse().ok(),
    }
}

/// The node settings and navigator parameters a recording started with.
fn start_parameters(rec: &Recording) -> (Config, Vec<(String, f64)>) {
    let mut cfg = Config::default();
    let mut nav = Vec::new();
    let table = rec
        .metadata
        .get(recording::PARAMETERS)
        .cloned()
        .unwrap_or_default();
    for (name, text) in &table {
        let Some(v) = parse_value(text) else {
            continue;
        };
        if name == "use_sim_time" || cfg.set(name, v) {
            continue;
        }
        nav.push((name.clone(), v));
    }
    (cfg, nav)
}

/// The value a recording's parameters record gives `name` ([`parse_value`]), if it has one.
pub fn recorded_parameter(rec: &Recording, name: &str) -> Option<f64> {
    rec.metadata
        .get(recording::PARAMETERS)?
        .get(name)
        .and_then(|t| parse_value(t))
}

/// The value of a `/parameter_events` parameter as a number (Booleans as 0 or 1).
fn event_value(v: &ros2_msgs::msgs::ParameterValue) -> Option<f64> {
    match v.type_ {
        1 => Some(f64::from(u8::from(v.bool_value))),
        2 => Some(v.integer_value as f64),
        3 => Some(v.double_value),
        _ => None,
    }
}

fn decode<M: ros2_msgs::msgs::RosType + serde::de::DeserializeOwned>(
    m: &Recorded,
) -> Result<M, ReplayError> {
    m.decode::<M>().map_err(ReplayError::Recording)
}

/// Seconds from whole nanoseconds.
fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// The newest scan, odometry and goal recorded since the last tick.
type Pending = (Option<LaserScan>, Option<Odometry>, Option<PoseStamped>);

/// The replayed output of one tick and the recorded command it is compared with.
struct Tick {
    t_s: f64,
    log_ns: u64,
    out: Output,
    recorded_twist: Option<Twist>,
    recorded_status: Option<i32>,
}

/// The replay's output file: the writer, the command and status channels.
type Out = (BagWriter, u16, u16);

/// One tick at `t_s` (s) with the inputs taken since the last one, in the node's order.
fn run_tick<N: Stepper>(
    t_s: f64,
    log_ns: u64,
    pending: &mut Pending,
    control: &mut Control<N>,
) -> Tick {
    if let Some(m) = pending.0.take() {
        control.on_scan(&m, t_s);
    }
    if let Some(m) = pending.1.take() {
        control.on_odom(&m, t_s);
    }
    if let Some(m) = pending.2.take() {
        control.on_goal(&m, t_s);
    }
    Tick {
        t_s,
        log_ns,
        out: control.tick(t_s),
        recorded_twist: None,
        recorded_status: None,
    }
}

/// Writes a finished tick's command and compares it with the recorded one.
fn finish_tick(tick: Tick, report: &mut Report, out: &mut Option<Out>) -> Result<(), ReplayError> {
    let o = &tick.out;
    if let Some((w, cmd, status)) = out {
        w.message(*cmd, tick.log_ns, &o.twist)?;
        w.message(*status, tick.log_ns, &Int32 { data: o.status })?;
    }
    let Some(r) = tick.recorded_twist else {
        return Ok(());
    };
    report.compared += 1;
    let recorded = (
        r.linear.x,
        r.angular.z,
        tick.recorded_status.unwrap_or(o.status),
    );
    let replayed = (o.twist.linear.x, o.twist.angular.z, o.status);
    let (dv, dw) = (
        (recorded.0 - replayed.0).abs(),
        (recorded.1 - replayed.1).abs(),
    );
    report.max_abs_diff.0 = report.max_abs_diff.0.max(dv);
    report.max_abs_diff.1 = report.max_abs_diff.1.max(dw);
    let same = recorded.0.to_bits() == replayed.0.to_bits()
        && recorded.1.to_bits() == replayed.1.to_bits()
        && recorded.2 == replayed.2;
    if !same {
        report.differing += 1;
        report.first.get_or_insert(Difference {
            t_s: tick.t_s,
            recorded,
            replayed,
        });
    }
    Ok(())
}

/// Replays `rec` through the navigator that `make` builds from the navigator parameters
/// (the recorded ones, then `overrides`, which win), and writes the replayed commands to
/// `out` when given: `/cmd_vel` and `/navigator/status` under the recording's names, at the
/// ticks' log times.
pub fn replay<N: Stepper>(
    rec: &Recording,
    make: impl FnOnce(&[(String, f64)]) -> Result<N, String>,
    overrides: &[(String, f64)],
    out: Option<&Path>,
) -> Result<Report, ReplayError> {
    let (mut cfg, mut params) = start_parameters(rec);
    let channels = Channels::of(rec)?;
    for (name, v) in overrides {
        if !cfg.set(name, *v) {
            params.retain(|(n, _)| n != name);
            params.push((name.clone(), *v));
        }
    }
    let overridden = |name: &str| overrides.iter().any(|(n, _)| n == name);
    let nav = make(&params).map_err(ReplayError::Navigator)?;
    let mut control = Control::new(nav, cfg);
    let mut report = Report {
        tick_channel: channels.tick.is_some(),
        truncated: rec.truncated.clone(),
        ..Report::default()
    };
    let mut writer: Option<Out> = match out {
        Some(path) => {
            let mut w = BagWriter::create(
                path,
                concat!("tuner replay ", env!("CARGO_PKG_VERSION")),
                1 << 20,
            )?;
            let cmd = w.channel::<Twist>(&channels.cmd_vel)?;
            let status =
                w.channel::<Int32>(channels.status.as_deref().unwrap_or(Topic::Status.name()))?;
            let entries: BTreeMap<String, String> = params
                .iter()
                .map(|(n, v)| (n.clone(), format!("{v:?}")))
                .collect();
            w.metadata(REPLAY_PARAMETERS, entries)?;
            Some((w, cmd, status))
        }
        None => None,
    };
    let mut pending: Pending = (None, None, None);
    let mut current: Option<Tick> = None;
    for m in &rec.messages {
        let topic = m.topic.as_str();
        let new_tick = if topic == channels.scan {
            pending.0 = Some(decode(m)?);
            None
        } else if topic == channels.odom {
            pending.1 = Some(decode(m)?);
            None
        } else if topic == channels.goal {
            pending.2 = Some(decode(m)?);
            None
        } else if Some(topic) == channels.tick.as_deref() {
            Some(decode::<Float64>(m)?.data)
        } else if topic == channels.cmd_vel && channels.tick.is_none() {
            Some(secs(m.log_ns))
        } else {
            None
        };
        if let Some(t_s) = new_tick {
            if let Some(done) = current.take() {
                finish_tick(done, &mut report, &mut writer)?;
            }
            current = Some(run_tick(t_s, m.log_ns, &mut pending, &mut control));
            report.ticks += 1;
        }
        if topic == channels.cmd_vel {
            let twist: Twist = decode(m)?;
            if let Some(c) = current.as_mut().filter(|c| c.recorded_twist.is_none()) {
                c.recorded_twist = Some(twist);
            }
        } else if Some(topic) == channels.status.as_deref() {
            let s: Int32 = decode(m)?;
            if let Some(c) = current.as_mut().filter(|c| c.recorded_status.is_none()) {
                c.recorded_status = Some(s.data);
            }
        } else if topic == recording::PARAMETER_EVENTS {
            let e: ParameterEvent = decode(m)?;
            for p in &e.changed_parameters {
                let Some(v) = event_value(&p.value) else {
                    continue;
                };
                if overridden(&p.name) {
                    report.parameter_sets_overridden += 1;
                    continue;
                }
                report.parameter_sets += 1;
                if !control.config_mut().set(&p.name, v) {
                    control
                        .navigator_mut()
                        .set_parameter(&p.name, v)
                        .map_err(|err| {
                            ReplayError::Navigator(format!(
                                "the recorded set of `{}` = {v} at {:.3} s: {err}",
                                p.name,
                                e.stamp.as_secs_f64()
                            ))
                        })?;
                }
            }
        }
    }
    if let Some(done) = current.take() {
        finish_tick(done, &mut report, &mut writer)?;
    }
    if let Some((w, _, _)) = writer {
        w.finish()?;
    }
    Ok(report)
}

/// The metadata record of a replay's output: the navigator parameters it ran with.
pub const REPLAY_PARAMETERS: &str = "kobuki_navigator.replay_parameters";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::testing;
    use crate::sim::InProcess;

    #[test]
    fn a_simulated_run_replays_within_rounding_and_other_gains_command_otherwise() {
        let dir = testing::dir("replay");
        let path = dir.join("fig4.mcap");
        let traj = testing::record(&testing::scenario("paper-fig4.toml"), &path);
        let commands: Vec<(f64, f64)> = traj
            .samples
            .iter()
            .map(|s| (s.control.v_m_s, s.control.omega_rad_s))
            .collect();
        let rec = ros2_bag::read(&path).unwrap();
        let out = dir.join("fig4.replay.mcap");
        let same = replay(&rec, InProcess::from_names, &[], Some(&out)).unwrap();
        assert!(!same.tick_channel && same.truncated.is_none());
        assert_eq!(same.ticks, commands.len());
        assert_eq!(same.compared, commands.len());
        assert!(
            same.max_abs_diff.0 < 1e-5 && same.max_abs_diff.1 < 1e-5,
            "{same}"
        );
        // The replayed commands are in the output, one per tick.
        let written = ros2_bag::read(&out).unwrap();
        let twists: Vec<Twist> = written
            .messages
            .iter()
            .filter(|m| m.topic == Topic::CmdVel.name())
            .map(|m| m.decode().unwrap())
            .collect();
        assert_eq!(twists.len(), commands.len());
        for (t, c) in twists.iter().zip(&commands) {
            assert!((t.linear.x - c.0).abs() < 1e-5 && (t.angular.z - c.1).abs() < 1e-5);
        }
        // A what-if: half the recorded k_rho commands otherwise on the same inputs.
        let slow = replay(&rec, InProcess::from_names, &[("k_rho".into(), 0.05)], None).unwrap();
        assert!(slow.differing > commands.len() / 2, "{slow}");
        assert!(slow.max_abs_diff.0 > 0.05, "{slow}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_recording_without_a_channel_the_replay_needs_is_refused_naming_it() {
        let rec = Recording::default();
        let e = replay(&rec, InProcess::from_names, &[], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sensor_msgs/msg/LaserScan channel named `/scan`"),
            "{e}"
        );
        let torn = Recording {
            truncated: Some("the file ends early".into()),
            ..Recording::default()
        };
        let e = replay(&torn, InProcess::from_names, &[], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("the recording is truncated: the file ends early"),
            "{e}"
        );
    }
}
