//! The QoS a bag records for a topic (`offered_qos_profiles`).

use super::*;

/// The QoS a topic was offered with, as far as a bag records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QosProfileDesc {
    /// Reliable (`true`) or best effort.
    pub reliable: bool,
    /// Transient local (latched, `true`) or volatile.
    pub transient_local: bool,
    /// History depth (keep last); 0 = unknown (as `ros2 bag record` writes it).
    pub depth: u32,
}

impl Default for QosProfileDesc {
    /// rclcpp's default: reliable, volatile, keep last 10.
    fn default() -> Self {
        Self::reliable(10)
    }
}

impl QosProfileDesc {
    /// Reliable, volatile, keep last `depth`.
    pub const fn reliable(depth: u32) -> Self {
        Self {
            reliable: true,
            transient_local: false,
            depth,
        }
    }

    /// Best effort, volatile, keep last `depth` (sensor data).
    pub const fn best_effort(depth: u32) -> Self {
        Self {
            reliable: false,
            transient_local: false,
            depth,
        }
    }

    /// Reliable, transient local, keep last 1 (e.g. `/robot_description`).
    pub const fn latched() -> Self {
        Self {
            reliable: true,
            transient_local: true,
            depth: 1,
        }
    }

    /// The `offered_qos_profiles` string rosbag2 (Humble) writes: a YAML list of one profile
    /// (history 1 = keep last with `depth`, or 3 = unknown if `depth` is 0; reliability
    /// 1 = reliable, 2 = best effort; durability 1 = transient local, 2 = volatile; infinite
    /// deadline, lifespan and lease; liveliness 1 = automatic).
    pub fn to_rosbag2_yaml(&self) -> String {
        const INFINITE: &str = "\n    sec: 2147483647\n    nsec: 4294967295";
        let history = if self.depth == 0 { 3 } else { 1 };
        let reliability = if self.reliable { 1 } else { 2 };
        let durability = if self.transient_local { 1 } else { 2 };
        format!(
            "- history: {history}\n  depth: {}\n  reliability: {reliability}\n  durability: {durability}\n  deadline:{INFINITE}\n  lifespan:{INFINITE}\n  liveliness: 1\n  liveliness_lease_duration:{INFINITE}\n  avoid_ros_namespace_conventions: false",
            self.depth
        )
    }

    /// Parses an `offered_qos_profiles` string (one entry per publisher; empty = none).
    /// Unknown / system-default reliability counts as reliable, durability as volatile.
    pub fn from_rosbag2_yaml(yaml: &str) -> Result<Vec<Self>, BagError> {
        if yaml.trim().is_empty() {
            return Ok(Vec::new());
        }
        let bad = |reason: String| BagError::BadQos { reason };
        let value: serde_yaml::Value =
            serde_yaml::from_str(yaml).map_err(|e| bad(e.to_string()))?;
        let list = value
            .as_sequence()
            .ok_or_else(|| bad("not a YAML list of profiles".into()))?;
        list.iter()
            .map(|p| {
                let int = |key: &str| p.get(key).and_then(serde_yaml::Value::as_u64);
                let reliability = int("reliability")
                    .ok_or_else(|| bad(format!("profile without reliability: {p:?}")))?;
                let durability = int("durability")
                    .ok_or_else(|| bad(format!("profile without durability: {p:?}")))?;
                let depth = int("depth").unwrap_or(0);
                Ok(Self {
                    reliable: reliability != 2,
                    transient_local: durability == 1,
                    depth: u32::try_from(depth)
                        .map_err(|_| bad(format!("depth {depth} out of range")))?,
                })
            })
            .collect()
    }
}
