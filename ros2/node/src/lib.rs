//! A ROS 2 node that hosts the packaged `KobukiNavigator.fmu` on a robot: `/scan`, `/odom`
//! and `/goal_pose` in, `/cmd_vel` out, over DDS with the pure-Rust `ros2-client`, so that
//! neither building nor running it needs a ROS installation.
//!
//! - [`msgs`]: the ROS 2 messages, field by field as their IDL declares them (the
//!   `ros2-msgs` crate's).
//! - [`resample`], [`control`]: one control tick without DDS (the `ros2-control-loop` crate's):
//!   the latest inputs, their freshness, the FMU step, and the brake with its reason.
//! - [`rosargs`]: the `--ros-args` command line: remaps, parameters, parameter files.
//! - [`params`]: the ROS parameters and their services.
//! - [`markers`]: what RViz shows: the forces, obstacle points, middle goal and plan (the
//!   `ros2-msgs` crate's).
//! - [`logging`]: the node's logger, which keeps the FMU's last error for a refused set.
//! - [`record`]: `--record`: what the node received and sent, as an MCAP recording.
//! - [`topics`], [`dds`]: the topic names; names, QoS, publishers and subscriptions over
//!   `ros2-client`.
//! - [`stats`]: what the loop measures.
//! - [`node`]: the timer, the ticks and the signals around them.

pub use ros2_control_loop::{control, resample, settings};
pub mod dds;
pub mod logging;
pub use ros2_msgs::markers;
pub use ros2_msgs::msgs;
pub mod node;
pub mod params;
pub mod record;
pub mod rosargs;
pub mod stats;
pub mod topics;
