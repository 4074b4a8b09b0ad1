//! The ROS 2 messages the navigator's tools speak, field by field as their IDL declares
//! them, with their type names and `ros2msg` definitions; and what RViz shows of a
//! navigator step. Plain serde types: the node publishes them over DDS, and the tuner writes
//! them into MCAP recordings, with the same bytes.
//!
//! - [`msgs`]: the messages and [`msgs::RosType`].
//! - [`markers`]: a navigator step's forces, obstacle points, middle goal and plan as a
//!   `visualization_msgs/MarkerArray` and a `nav_msgs/Path`.

pub mod markers;
pub mod msgs;
