//! `--record FILE`: what the node received and sent, as an MCAP recording with ROS 2
//! channels (see the `ros2-bag` crate), written on a background thread so that a tick never
//! waits for the disk.
//!
//! Every scan, odometry and goal is recorded as it was taken from its subscription: its log
//! time the node's clock then (the system clock, or `/clock` with `use_sim_time`), its
//! publish time its header stamp. Every Twist, status, filter status, status text, middle
//! goal and marker array is recorded as published, at its stamp. The parameters the node
//! started with are a metadata record, `kobuki_navigator.parameters`; those set while it ran
//! are on `/parameter_events`. Each tick's control clock is on `<node>/tick`, between the
//! tick's inputs and its outputs, which is what a replay needs to step the same way. SIGINT and SIGTERM
//! close the file with its summary and index; a node killed otherwise leaves a file that is
//! readable up to its last complete chunk (64 KiB, about a second).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use ros2_bag::{Background, BagWriter, encode};
use ros2_control_loop::recording;
use ros2_msgs::msgs::{
    Float64, Int32, LaserScan, MarkerArray, Odometry, ParameterEvent, PoseStamped, RosType, Text,
    Time, Twist,
};

use crate::params::Table;
use crate::topics::Topics;

/// The chunk size (bytes): what a killed node can lose at most.
const CHUNK_BYTES: u64 = 64 * 1024;
pub use ros2_control_loop::recording::PARAMETERS;

/// The recorded channels.
#[derive(Clone, Copy, Debug)]
pub enum Channel {
    /// The scans received.
    Scan,
    /// The odometry received.
    Odom,
    /// The goals received.
    Goal,
    /// The Twists published.
    CmdVel,
    /// The status published.
    Status,
    /// The filter status published.
    FilterStatus,
    /// The status text published.
    StatusText,
    /// The middle goals published.
    MiddleGoal,
    /// The marker arrays published.
    Markers,
    /// The control clock of each tick (s) (`std_msgs/msg/Float64` on `<node>/tick`), written
    /// after the tick's inputs and before its outputs, so that a replay steps at the same
    /// instants with the same inputs.
    Tick,
    /// The parameters set while the node ran, as announced on `/parameter_events`.
    ParameterEvents,
}

fn ns(t: Time) -> u64 {
    u64::try_from(t.sec).map_or(0, |s| s * 1_000_000_000 + u64::from(t.nanosec))
}

/// A recording in progress.
pub struct Recorder {
    bg: Background,
    ids: [u16; 11],
    /// Time spent in [`Recorder::record`] so far (encoding and queueing).
    spent: std::cell::Cell<std::time::Duration>,
}

impl Recorder {
    /// Starts recording into `path`, with the node's resolved `topics`, its fully qualified
    /// name `fqn`, its parameters `params` as metadata.
    pub fn start(path: &Path, topics: &Topics, fqn: &str, params: &Table) -> Result<Self> {
        let mut w = BagWriter::create(
            path,
            concat!("kobuki-navigator-node ", env!("CARGO_PKG_VERSION")),
            CHUNK_BYTES,
        )?;
        let ids = [
            w.channel::<LaserScan>(&topics.scan)?,
            w.channel::<Odometry>(&topics.odom)?,
            w.channel::<PoseStamped>(&topics.goal)?,
            w.channel::<Twist>(&topics.cmd_vel)?,
            w.channel::<Int32>(&topics.status)?,
            w.channel::<Int32>(&topics.filter_status)?,
            w.channel::<Text>(&topics.status_text)?,
            w.channel::<PoseStamped>(&topics.middle_goal)?,
            w.channel::<MarkerArray>(&topics.markers)?,
            w.channel::<Float64>(&recording::tick_topic(fqn))?,
            w.channel::<ParameterEvent>(recording::PARAMETER_EVENTS)?,
        ];
        let entries: BTreeMap<String, String> = params
            .iter()
            .map(|p| (p.name.clone(), p.value.show()))
            .collect();
        w.metadata(PARAMETERS, entries)?;
        Ok(Self {
            bg: Background::start(w),
            ids,
            spent: std::cell::Cell::new(std::time::Duration::ZERO),
        })
    }

    /// Queues `m` on `channel`, logged at `log` and published at `stamp`. False when the
    /// writer has stopped on an error (which [`Recorder::finish`] returns).
    pub fn record<M: serde::Serialize + RosType>(
        &self,
        channel: Channel,
        log: Time,
        stamp: Time,
        m: &M,
    ) -> bool {
        let t0 = std::time::Instant::now();
        let ok = match encode(m) {
            Ok(cdr) => self
                .bg
                .send(self.ids[channel as usize], ns(log), ns(stamp), cdr),
            Err(_) => false,
        };
        self.spent.set(self.spent.get() + t0.elapsed());
        ok
    }

    /// The time spent in [`Recorder::record`] so far, on the calling thread's clock.
    pub fn spent(&self) -> std::time::Duration {
        self.spent.get()
    }

    /// Writes what is queued, the summary and the index.
    pub fn finish(self) -> Result<()> {
        Ok(self.bg.finish()?)
    }
}
