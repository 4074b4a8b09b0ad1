//! The ROS 2 side: topics, QoS, the control timer and the statistics.
//!
//! Each tick takes every message that has arrived since the last one (the newest of each kind
//! wins), runs [`Control::tick`], and publishes the command, the status, the filter status,
//! the status text and the middle goal. Ticks are scheduled at fixed instants
//! `start + k / rate`, on the system clock or on `/clock`; a tick that comes late is not
//! made up for. Between ticks the node answers its parameter services.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use ros2_client::{
    Node, QosProfile,
    qos::{Durability, History},
};

use crate::control::{Config, Control, Stepper};
pub use crate::dds::{
    make_node, newest, newest_each, publisher, reliable_qos, sensor_qos, subscription, topic_name,
};
use crate::markers;
use crate::msgs::{
    Clock, Float64, Header, Int32, LaserScan, MarkerArray, Odometry, Path, Pose, PoseStamped, Text,
    Time, Twist,
};
use crate::params::{Kind, Owner, Param, Services, Table};
use crate::record::{Channel, Recorder};
use crate::rosargs::Value;
use crate::settings;
pub use crate::stats::Stats;
use crate::stats::record;
pub use crate::topics::Topics;

/// The node's own ROS parameters, from `cfg`, the resolved `topics` and `use_sim_time`:
/// the control rate and timeouts (changeable while it runs), the topics and the clock (set
/// at start).
pub fn node_parameters(cfg: &Config, topics: &Topics, use_sim_time: bool) -> Vec<Param> {
    let double = |name: &str, min, max, v, description: &str| Param {
        name: name.into(),
        kind: Kind::Double { min, max },
        description: description.into(),
        read_only: false,
        value: Value::Double(v),
        owner: Owner::Node,
    };
    let topic = |name: &str, v: &str, description: &str| Param {
        name: name.into(),
        kind: Kind::Text,
        description: description.into(),
        read_only: true,
        value: Value::Text(v.into()),
        owner: Owner::Node,
    };
    let mut params: Vec<Param> = settings::ALL
        .iter()
        .map(|s| match s.kind {
            settings::Kind::Real { min, max, .. } => {
                double(s.name, min, max, (s.get)(cfg), s.description)
            }
            settings::Kind::Bool { .. } => Param {
                name: s.name.into(),
                kind: Kind::Bool,
                description: s.description.into(),
                read_only: false,
                value: Value::Bool((s.get)(cfg) != 0.0),
                owner: Owner::Node,
            },
        })
        .collect();
    params.extend([
        Param {
            name: "use_sim_time".into(),
            kind: Kind::Bool,
            description: "Run on /clock (rosgraph_msgs/msg/Clock) instead of the system clock"
                .into(),
            read_only: true,
            value: Value::Bool(use_sim_time),
            owner: Owner::Node,
        },
        topic("scan_topic", &topics.scan, "sensor_msgs/msg/LaserScan in"),
        topic("odom_topic", &topics.odom, "nav_msgs/msg/Odometry in"),
        topic(
            "goal_topic",
            &topics.goal,
            "geometry_msgs/msg/PoseStamped in",
        ),
        topic(
            "cmd_vel_topic",
            &topics.cmd_vel,
            "geometry_msgs/msg/Twist out",
        ),
    ]);
    params
}

/// Sets the node's own parameter `name` (checked by its [`Param`]) on `cfg`.
pub fn apply_node_parameter(cfg: &mut Config, name: &str, v: &Value) {
    if let Some(x) = v.as_f64() {
        cfg.set(name, x);
    }
}

/// The node's clock now: simulated time when there is one, else the system clock.
fn stamp_now(sim: Option<f64>) -> Time {
    sim.map_or_else(Time::now, Time::from_secs_f64)
}

/// How the node runs besides its topics.
pub struct Options {
    /// Its ROS parameters, served while it runs.
    pub params: Table,
    /// Its fully qualified name, e.g. `/kobuki_navigator`.
    pub fqn: String,
    /// Tick on `/clock` instead of the system clock.
    pub use_sim_time: bool,
    /// Record what the node receives and sends into this MCAP file.
    pub record: Option<std::path::PathBuf>,
}

/// Best effort, newest only: a subscription that matches every `/clock` publisher.
fn clock_qos() -> QosProfile {
    QosProfile::subscription_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 })
}

/// Runs the node until `stop` is set: subscribes, ticks at the control rate, publishes, and
/// answers the parameter services between ticks. With `use_sim_time` the ticks run on
/// `/clock`: none until the first clock message, then one per period of simulated time,
/// with every age and stamp in simulated time. On the way out it publishes one zero Twist,
/// so the robot stops now and not at its driver's command timeout. `log` gets every line to
/// log.
pub fn run<N: Stepper>(
    node: &mut Node,
    topics: &Topics,
    mut control: Control<N>,
    mut opts: Options,
    stop: &AtomicBool,
    mut log: impl FnMut(&str),
) -> Result<Stats> {
    let sensor = sensor_qos();
    let reliable = reliable_qos();
    let scan_sub = subscription::<LaserScan>(node, &topics.scan, &sensor)?;
    let odom_sub = subscription::<Odometry>(node, &topics.odom, &sensor)?;
    let goal_sub = subscription::<PoseStamped>(node, &topics.goal, &reliable)?;
    let clock_sub = if opts.use_sim_time {
        Some(subscription::<Clock>(node, "/clock", &clock_qos())?)
    } else {
        None
    };
    let cmd_pub = publisher::<Twist>(node, &topics.cmd_vel, &reliable)?;
    let status_pub = publisher::<Int32>(node, &topics.status, &reliable)?;
    let filter_pub = publisher::<Int32>(node, &topics.filter_status, &reliable)?;
    let text_pub = publisher::<Text>(node, &topics.status_text, &reliable)?;
    let mid_pub = publisher::<PoseStamped>(node, &topics.middle_goal, &reliable)?;
    let markers_pub = publisher::<MarkerArray>(node, &topics.markers, &reliable)?;
    let plan_pub = publisher::<Path>(node, &topics.plan, &reliable)?;
    let mut next_markers = f64::NEG_INFINITY;
    let mut plan_shown = false;
    let services = Services::new(node, &opts.fqn)?;
    let recorder = match &opts.record {
        Some(path) => Some(Recorder::start(path, topics, &opts.fqn, &opts.params)?),
        None => None,
    };
    let mut record_failed = false;
    // A write to the recording failed between ticks.
    let mut record_failed_now = false;

    let wall = Instant::now();
    let mut sim_now: Option<f64> = None;
    let mut next: Option<f64> = None;
    let mut stats = Stats::default();
    let mut publish_failures = 0u64;
    // Undecodable messages on the scan, odometry, goal and clock topics.
    let mut bad = [0u64; 4];
    let mut waiting_logged = false;
    while !stop.load(Ordering::Relaxed) {
        let event = services.poll(
            &mut opts.params,
            stamp_now(sim_now),
            &mut |p, v| match p.owner {
                Owner::Fmu => control
                    .navigator_mut()
                    .set_parameter(&p.name, v.as_f64().unwrap_or(f64::NAN)),
                Owner::Node => {
                    apply_node_parameter(control.config_mut(), &p.name, v);
                    Ok(())
                }
            },
        );
        if let (Some(r), Some(e)) = (&recorder, &event) {
            let stamp = stamp_now(sim_now);
            if !r.record(Channel::ParameterEvents, stamp, e.stamp, e) {
                record_failed_now = true;
            }
        }
        let now = match &clock_sub {
            None => wall.elapsed().as_secs_f64(),
            Some(sub) => {
                if let Some(c) = newest(sub, "/clock", &mut bad[3], &mut log) {
                    sim_now = Some(c.clock.as_secs_f64());
                }
                match sim_now {
                    Some(t) => t,
                    None => {
                        if !waiting_logged {
                            log("use_sim_time: waiting for the first message on /clock");
                            waiting_logged = true;
                        }
                        std::thread::sleep(Duration::from_millis(2));
                        continue;
                    }
                }
            }
        };
        let period = 1.0 / control.config().rate_hz;
        let due = *next.get_or_insert(now);
        if now < due - 2.0 * period {
            // The clock went back (a simulation restarted): start the schedule again.
            next = Some(now);
            continue;
        }
        if now < due {
            let wait = if sim_now.is_some() {
                Duration::from_millis(1)
            } else {
                Duration::from_secs_f64(due - now).min(Duration::from_millis(10))
            };
            std::thread::sleep(wait);
            continue;
        }
        let mut due = due;
        if now - due > period {
            stats.late_ticks += 1;
            due = now;
        }
        next = Some(due + period);
        let woke = Instant::now();
        let recorded_before = recorder.as_ref().map(Recorder::spent);
        let t = now;
        let taken = stamp_now(sim_now);
        let mut rec_ok = true;
        if let Some(m) = newest_each(&scan_sub, &topics.scan, &mut bad[0], &mut log, &mut |m| {
            if let Some(r) = &recorder {
                rec_ok &= r.record(Channel::Scan, taken, m.header.stamp, m);
            }
        }) {
            control.on_scan(&m, t);
        }
        if let Some(m) = newest_each(&odom_sub, &topics.odom, &mut bad[1], &mut log, &mut |m| {
            if let Some(r) = &recorder {
                rec_ok &= r.record(Channel::Odom, taken, m.header.stamp, m);
            }
        }) {
            control.on_odom(&m, t);
        }
        if let Some(m) = newest_each(&goal_sub, &topics.goal, &mut bad[2], &mut log, &mut |m| {
            if let Some(r) = &recorder {
                rec_ok &= r.record(Channel::Goal, taken, m.header.stamp, m);
            }
        }) {
            control.on_goal(&m, t);
        }
        stats.bad_messages = bad.iter().sum();
        if let Some(r) = &recorder {
            rec_ok &= r.record(Channel::Tick, taken, taken, &Float64 { data: t });
        }
        let out = control.tick(t);
        for line in &out.log {
            log(line);
        }
        let stamp = stamp_now(sim_now);
        let status = Int32 { data: out.status };
        let filter_status = Int32 {
            data: out.filter_status,
        };
        let text = Text { data: out.text };
        if let Some(r) = &recorder {
            rec_ok &= r.record(Channel::CmdVel, stamp, stamp, &out.twist);
            rec_ok &= r.record(Channel::Status, stamp, stamp, &status);
            rec_ok &= r.record(Channel::FilterStatus, stamp, stamp, &filter_status);
            rec_ok &= r.record(Channel::StatusText, stamp, stamp, &text);
        }
        let mut ok = cmd_pub.publish(out.twist).is_ok();
        ok &= status_pub.publish(status).is_ok();
        ok &= filter_pub.publish(filter_status).is_ok();
        ok &= text_pub.publish(text).is_ok();
        if let Some((x, y, th)) = out.mid {
            let mid = PoseStamped {
                header: Header {
                    stamp,
                    frame_id: control.odom_frame().to_string(),
                },
                pose: Pose::planar(x, y, th),
            };
            if let Some(r) = &recorder {
                rec_ok &= r.record(Channel::MiddleGoal, stamp, stamp, &mid);
            }
            ok &= mid_pub.publish(mid).is_ok();
        }
        if let (true, Some(mid), Some(robot)) = (control.config().markers, out.mid, control.odom())
            && t >= next_markers
        {
            next_markers = t + 1.0 / control.config().markers_rate_hz;
            match control.navigator_mut().view() {
                Ok(Some(view)) => {
                    let header = Header {
                        stamp,
                        frame_id: control.odom_frame().to_string(),
                    };
                    // Three periods: a node that stops leaves no markers behind for long.
                    let lifetime = 3.0 / control.config().markers_rate_hz;
                    let array = markers::marker_array(&view, robot, mid, &header, lifetime);
                    if let Some(r) = &recorder {
                        rec_ok &= r.record(Channel::Markers, stamp, stamp, &array);
                    }
                    ok &= markers_pub.publish(array).is_ok();
                    if !view.plan.is_empty() || plan_shown {
                        ok &= plan_pub
                            .publish(markers::plan_path(&view, robot, &header))
                            .is_ok();
                        plan_shown = !view.plan.is_empty();
                    }
                }
                Ok(None) => {}
                Err(e) => log(&format!("reading the markers' outputs failed: {e}")),
            }
        }
        rec_ok &= !std::mem::take(&mut record_failed_now);
        if !rec_ok && !record_failed {
            record_failed = true;
            log(
                "recording stopped on a write error; the node drives on (the error follows at the end)",
            );
        }
        if !ok {
            publish_failures += 1;
            if publish_failures == 1 {
                log("publishing failed (DDS write); retrying every tick, logged once");
            }
        }
        let done = Instant::now();
        if let Some(scan_stamp) = control.take_fresh_scan_stamp() {
            let age = stamp_now(sim_now).as_secs_f64() - scan_stamp;
            if (0.0..10.0).contains(&age) {
                record(&mut stats.scan_to_twist_s, age);
            }
        }
        stats.ticks += 1;
        record(&mut stats.tick_s, (done - woke).as_secs_f64());
        if let (Some(r), Some(before)) = (&recorder, recorded_before) {
            record(&mut stats.record_s, (r.spent() - before).as_secs_f64());
        }
        if let Some(s) = out.step_s {
            record(&mut stats.step_s, s);
        }
    }
    cmd_pub
        .publish(Twist::default())
        .context("publishing the last zero Twist")?;
    if let Some(r) = recorder {
        let stamp = stamp_now(sim_now);
        r.record(Channel::CmdVel, stamp, stamp, &Twist::default());
        r.finish().context("closing the recording")?;
    }
    // Give reliable delivery of the last Twist a moment before the writer goes away.
    std::thread::sleep(Duration::from_millis(100));
    Ok(stats)
}
