//! The node's DDS plumbing over `ros2-client`: ROS names, the QoS profiles, the context and
//! node, typed publishers and subscriptions, and taking what has arrived.

use anyhow::Result;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
    qos::{Durability, History, WhenFull},
};

use crate::msgs::RosType;

/// A ROS name from a topic string such as `/commands/velocity` or `scan`.
pub fn topic_name(topic: &str) -> Result<Name> {
    Name::parse(topic).map_err(|e| anyhow::anyhow!("topic name `{topic}` is invalid: {e:?}"))
}

/// Sensor input: best effort, so that it matches best-effort drivers (the lidar's
/// sensor-data QoS) and reliable ones alike.
pub fn sensor_qos() -> QosProfile {
    QosProfile::subscription_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}

/// Commands, goals and status: reliable, volatile, as rclcpp's and RViz's defaults.
pub fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// A ROS 2 context on `domain_id` (as `ROS_DOMAIN_ID` gives it) and a node in it.
pub fn make_node(domain_id: u16, namespace: &str, name: &str) -> Result<(Context, Node)> {
    let ctx = Context::with_options(ros2_client::dds::ContextOptions::new().domain_id(domain_id))
        .map_err(|e| anyhow::anyhow!("starting DDS on domain {domain_id}: {e:?}"))?;
    let node = ctx
        .new_node(
            NodeName::new(namespace, name)
                .map_err(|e| anyhow::anyhow!("node name `{namespace}/{name}`: {e:?}"))?,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(|e| anyhow::anyhow!("creating the node: {e:?}"))?;
    Ok((ctx, node))
}

/// The topic `topic` of `M`'s type.
fn topic_of<M: RosType>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic> {
    let (pkg, ty) = M::TYPE;
    node.create_topic(&topic_name(topic)?, MessageTypeName::new(pkg, ty), qos)
        .map_err(|e| anyhow::anyhow!("topic {topic}: {e:?}"))
}

/// A publisher of `M` on `topic`.
pub fn publisher<M: RosType + serde::Serialize>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<ros2_client::Publisher<M>> {
    let t = topic_of::<M>(node, topic, qos)?;
    node.create_publisher(&t, None)
        .map_err(|e| anyhow::anyhow!("publisher on {topic}: {e:?}"))
}

/// A subscription to `M` on `topic`.
pub fn subscription<M: RosType + serde::de::DeserializeOwned + 'static>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<ros2_client::Subscription<M>> {
    let t = topic_of::<M>(node, topic, qos)?;
    node.create_subscription(&t, None)
        .map_err(|e| anyhow::anyhow!("subscription to {topic}: {e:?}"))
}

/// Takes every message that has arrived (at most 1000 a tick); returns the newest. A
/// message that cannot be deserialised is counted in `bad`, and the first one on each topic
/// is logged.
pub fn newest<M: 'static + serde::de::DeserializeOwned>(
    sub: &ros2_client::Subscription<M>,
    topic: &str,
    bad: &mut u64,
    log: &mut impl FnMut(&str),
) -> Option<M> {
    newest_each(sub, topic, bad, log, &mut |_| {})
}

/// [`newest`], calling `each` with every message taken, in order.
pub fn newest_each<M: 'static + serde::de::DeserializeOwned>(
    sub: &ros2_client::Subscription<M>,
    topic: &str,
    bad: &mut u64,
    log: &mut impl FnMut(&str),
    each: &mut dyn FnMut(&M),
) -> Option<M> {
    let mut last = None;
    for _ in 0..1000 {
        match sub.take() {
            Ok(Some((m, _info))) => {
                each(&m);
                last = Some(m);
            }
            Ok(None) => break,
            Err(e) => {
                *bad += 1;
                if *bad == 1 {
                    log(&format!(
                        "undecodable message on {topic}, skipped: {e:?} (further ones are \
                         counted, not logged)"
                    ));
                }
            }
        }
    }
    last
}
