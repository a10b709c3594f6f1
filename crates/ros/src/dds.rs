//! The DDS side: a ROS 2 context on RustDDS, and typed topics for [`RosMessage`]s.

use crate::RosError;
use crate::msgs::RosMessage;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use serde::{Deserialize, Serialize};
use std::net::IpAddr;

/// Which DDS domain, and which interfaces, a node uses.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DdsConfig {
    /// The ROS domain, 0 to 232 (absent: `ROS_DOMAIN_ID` from the environment, else 0).
    pub domain_id: Option<u16>,
    /// Only these local addresses for discovery and data (e.g. `["127.0.0.1"]` to keep every
    /// packet on the machine); empty: every interface.
    pub only_networks: Vec<String>,
}

impl DdsConfig {
    /// The domain: the config's, else `ROS_DOMAIN_ID`, else 0.
    pub fn domain(&self) -> Result<u16, String> {
        let d = match self.domain_id {
            Some(d) => d,
            None => match std::env::var("ROS_DOMAIN_ID") {
                Ok(v) if !v.trim().is_empty() => v
                    .trim()
                    .parse()
                    .map_err(|_| format!("ROS_DOMAIN_ID = {v:?}: expected 0 to 232"))?,
                _ => 0,
            },
        };
        if d > 232 {
            return Err(format!("dds.domain_id = {d}: expected 0 to 232"));
        }
        Ok(d)
    }

    pub fn validate(&self) -> Result<(), String> {
        self.domain()?;
        for (i, a) in self.only_networks.iter().enumerate() {
            a.parse::<IpAddr>()
                .map_err(|e| format!("dds.only_networks[{i}] = {a:?}: {e}"))?;
        }
        Ok(())
    }
}

/// A ROS 2 node named `name` (a plain name, e.g. `gracht_roboat1`) in domain and interfaces of
/// `dds`.
pub fn open_node(dds: &DdsConfig, name: &str) -> Result<Node, RosError> {
    dds.validate().map_err(RosError::Config)?;
    let domain = dds.domain().map_err(RosError::Config)?;
    let mut builder = rustdds::DomainParticipantBuilder::new(domain);
    if !dds.only_networks.is_empty() {
        let addrs: Vec<IpAddr> = dds
            .only_networks
            .iter()
            .filter_map(|a| a.parse().ok())
            .collect();
        builder = builder.with_only_networks(addrs);
    }
    let dp = builder
        .build()
        .map_err(|e| RosError::Dds(format!("DDS participant in domain {domain}: {e}")))?;
    let context = Context::from_domain_participant(dp)
        .map_err(|e| RosError::Dds(format!("ROS 2 context: {e}")))?;
    let node_name = NodeName::new("/", name)
        .map_err(|e| RosError::Config(format!("node name `{name}`: {e}")))?;
    context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| RosError::Dds(format!("node `{name}`: {e}")))
}

/// A topic name as ROS writes it (`roboat1/odometry/filtered` or `/clock`), made absolute.
fn topic_name(topic: &str) -> Result<Name, RosError> {
    let full = if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("/{topic}")
    };
    Name::parse(&full).map_err(|e| RosError::Config(format!("topic `{topic}`: {e}")))
}

fn topic_of<M: RosMessage>(
    node: &Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, RosError> {
    node.create_topic(
        &topic_name(topic)?,
        MessageTypeName::new(M::PACKAGE, M::NAME),
        qos,
    )
    .map_err(|e| RosError::Dds(format!("topic `{topic}`: {e}")))
}

/// Sensor data (odometry, thrusts): best effort, the latest only — it matches reliable and
/// best-effort publishers alike.
pub fn sensor_qos() -> QosProfile {
    QosProfile::subscription_default()
}

/// What a node publishes: reliable, the latest only.
pub fn publisher_qos() -> QosProfile {
    QosProfile::publisher_default()
}

/// A subscription to `topic` with messages of type `M`.
pub fn subscribe<M: RosMessage>(node: &mut Node, topic: &str) -> Result<Subscription<M>, RosError> {
    let qos = sensor_qos();
    let t = topic_of::<M>(node, topic, &qos)?;
    node.create_subscription::<M>(&t, Some(qos))
        .map_err(|e| RosError::Dds(format!("subscription to `{topic}`: {e}")))
}

/// A publisher of `M` on `topic`.
pub fn advertise<M: RosMessage>(node: &mut Node, topic: &str) -> Result<Publisher<M>, RosError> {
    let qos = publisher_qos();
    let t = topic_of::<M>(node, topic, &qos)?;
    node.create_publisher::<M>(&t, Some(qos))
        .map_err(|e| RosError::Dds(format!("publisher on `{topic}`: {e}")))
}

/// The latest message waiting on `sub`, if any (older ones are dropped); a message that does
/// not decode is an error naming the topic.
pub fn latest<M: RosMessage>(sub: &Subscription<M>, topic: &str) -> Result<Option<M>, RosError> {
    let mut last = None;
    loop {
        match sub.take() {
            Ok(Some((m, _))) => last = Some(m),
            Ok(None) => return Ok(last),
            Err(e) => return Err(RosError::Dds(format!("`{topic}`: {e}"))),
        }
    }
}
