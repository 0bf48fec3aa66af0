//! The suite's QoS profiles, explicit on every topic (ros2-client's defaults are not rclcpp's).

use ros2_client::{
    action::{ActionClientQosPolicies, ActionServerQosPolicies},
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};

/// rclcpp's default: reliable, volatile, keep-last `depth`. Commands, states, plans, status.
pub const fn reliable(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Wait(std::time::Duration::from_millis(20)),
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Sensor data (rclcpp `SensorDataQoS`): best-effort, volatile, keep-last 5. Detections.
/// A best-effort reader also matches reliable writers.
pub const fn sensor() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}

/// rclcpp's `ClockQoS`: best-effort, volatile, keep-last 1. `/clock`.
pub const fn clock() -> QosProfile {
    sensor().history(History::KeepLast { depth: 1 })
}

/// Latched (transient-local, reliable, keep-last 1): `/robot_description`, last plan.
pub const fn latched() -> QosProfile {
    reliable(1).durability(Durability::TransientLocal)
}

/// A history late joiners read (transient-local, reliable, keep-last `depth`): the
/// hand-over episodes, so a recorder started after some goals still gets them.
pub const fn history(depth: usize) -> QosProfile {
    reliable(depth).durability(Durability::TransientLocal)
}

/// Depth of [`history`] for `/handover/episodes`.
pub const EPISODE_HISTORY: usize = 100;

/// rclcpp's action client QoS: goal/result/cancel services and feedback reliable,
/// volatile, depth 10; status transient-local, depth 1.
pub fn action_client() -> ActionClientQosPolicies {
    ActionClientQosPolicies {
        goal_service: reliable(10),
        result_service: reliable(10),
        cancel_service: reliable(10),
        feedback_subscription: reliable(10),
        status_subscription: latched(),
    }
}

/// rclcpp's action server QoS (as [`action_client`]).
pub fn action_server() -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: reliable(10),
        result_service: reliable(10),
        cancel_service: reliable(10),
        feedback_publisher: reliable(10),
        status_publisher: latched(),
    }
}
