//! One control tick of the Kobuki navigator's ROS 2 node, without DDS, so that the node and
//! a replay of its recordings run the same code.
//!
//! - [`resample`]: any `LaserScan` onto the navigator's beams, by angle.
//! - [`control`]: the latest inputs, their freshness, one navigator step, and the brake with
//!   its reason.
//! - [`settings`]: the node's own settings, each declared once.
//! - `fmu` (feature `fmu`): the packaged FMU as the stepped navigator.
//! - [`recording`]: the names a node's recording and its replay share.

pub mod control;
#[cfg(feature = "fmu")]
pub mod fmu;
pub mod resample;
pub mod settings;

/// The names a node's recording (`kobuki-navigator-node --record`) and its replay share.
pub mod recording {
    /// The metadata record of the parameters a run started with: every parameter by name
    /// (the node's ROS parameters, or a simulation's navigator parameters), its value as
    /// YAML writes it.
    pub const PARAMETERS: &str = "kobuki_navigator.parameters";

    /// The channel of the control clock, `<node's fully qualified name>/tick`
    /// (`std_msgs/msg/Float64`, (s)): one message per tick, after the messages the tick took
    /// and before what it published.
    pub fn tick_topic(fqn: &str) -> String {
        format!("{}/{TICK}", fqn.trim_end_matches('/'))
    }

    /// The last name of the tick channel.
    pub const TICK: &str = "tick";

    /// The channel of the parameters set while the node ran (`rcl_interfaces/msg/ParameterEvent`).
    pub const PARAMETER_EVENTS: &str = "/parameter_events";
}
