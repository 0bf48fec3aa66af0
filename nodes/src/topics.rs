//! Every topic the suite publishes or consumes, with its type and QoS (one table, used by
//! the recorder, the player and the docs).

use hsr_handover::io::bag::QosProfileDesc;
use ros2_client::QosProfile;

use crate::ros::qos;

/// QoS classes used by the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosKind {
    /// reliable, volatile, keep-last 10.
    Reliable,
    /// best-effort, volatile, keep-last 5 (sensor data).
    Sensor,
    /// reliable, transient-local, keep-last 1.
    Latched,
    /// A discovered topic of unknown QoS: subscribed best-effort (matches any publisher),
    /// recorded as rclcpp's default (reliable, volatile, keep-last 10) for replay.
    Discovered,
    /// A discovered topic with the QoS its publisher offers: subscribed with that
    /// reliability and durability (depth at least 10), recorded as offered.
    Offered {
        reliable: bool,
        transient_local: bool,
        depth: u32,
    },
}

impl QosKind {
    pub fn profile(self) -> QosProfile {
        match self {
            QosKind::Reliable => qos::reliable(10),
            QosKind::Sensor => qos::sensor(),
            QosKind::Latched => qos::latched(),
            QosKind::Discovered => qos::sensor(),
            QosKind::Offered {
                reliable,
                transient_local,
                depth,
            } => {
                let d = (depth as usize).max(10);
                let base = if reliable {
                    qos::reliable(d)
                } else {
                    qos::sensor().history(ros2_client::qos::History::KeepLast { depth: d })
                };
                if transient_local {
                    base.durability(ros2_client::qos::Durability::TransientLocal)
                } else {
                    base
                }
            }
        }
    }
    pub fn desc(self) -> QosProfileDesc {
        match self {
            QosKind::Reliable | QosKind::Discovered => QosProfileDesc {
                reliable: true,
                transient_local: false,
                depth: 10,
            },
            QosKind::Sensor => QosProfileDesc {
                reliable: false,
                transient_local: false,
                depth: 5,
            },
            QosKind::Latched => QosProfileDesc {
                reliable: true,
                transient_local: true,
                depth: 1,
            },
            QosKind::Offered {
                reliable,
                transient_local,
                depth,
            } => QosProfileDesc {
                reliable,
                transient_local,
                depth,
            },
        }
    }
    /// For a discovered topic: what its discovery data offers, else [`QosKind::Discovered`].
    pub fn offered(t: &crate::ros::session::DiscoveredTopic) -> QosKind {
        match t.reliable {
            Some(reliable) => QosKind::Offered {
                reliable,
                transient_local: t.transient_local.unwrap_or(false),
                depth: t
                    .depth
                    .and_then(|d| u32::try_from(d).ok())
                    .unwrap_or(10)
                    .max(1),
            },
            None => QosKind::Discovered,
        }
    }

    /// From a bag's recorded QoS.
    pub fn from_desc(d: &QosProfileDesc) -> QosKind {
        match (d.reliable, d.transient_local) {
            (_, true) => QosKind::Latched,
            (true, false) => QosKind::Reliable,
            (false, false) => QosKind::Sensor,
        }
    }
}

/// `(topic, type, qos)` of everything the suite talks.
pub const SUITE_TOPICS: &[(&str, &str, QosKind)] = &[
    (
        "/person_detections",
        "vision_msgs/msg/Detection2DArray",
        QosKind::Sensor,
    ),
    (
        "/person_detections_3d",
        "vision_msgs/msg/Detection3DArray",
        QosKind::Sensor,
    ),
    (
        "/handover/receiver_context",
        "hsr_handover_msgs/msg/ReceiverContext",
        QosKind::Reliable,
    ),
    (
        "/handover/plan",
        "hsr_handover_msgs/msg/HandoverPlan",
        QosKind::Reliable,
    ),
    (
        "/handover/status",
        "hsr_handover_msgs/msg/ExecutionStatus",
        QosKind::Reliable,
    ),
    ("/handover/cancel", "std_msgs/msg/String", QosKind::Reliable),
    (
        "/handover/task",
        "hsr_handover_msgs/msg/HandoverTask",
        QosKind::Latched,
    ),
    (
        "/handover/episodes",
        "hsr_handover_msgs/msg/HandoverEpisode",
        QosKind::Offered {
            reliable: true,
            transient_local: true,
            depth: crate::ros::qos::EPISODE_HISTORY as u32,
        },
    ),
    (
        "/handover/ratings",
        "hsr_handover_msgs/msg/HandoverRating",
        QosKind::Reliable,
    ),
    (
        "/handover/execute/_action/status",
        "action_msgs/msg/GoalStatusArray",
        QosKind::Latched,
    ),
    (
        "/handover/execute/_action/feedback",
        "hsr_handover_msgs/action/ExecuteHandover_FeedbackMessage",
        QosKind::Reliable,
    ),
    (
        "/wrist_wrench/raw",
        "geometry_msgs/msg/WrenchStamped",
        QosKind::Sensor,
    ),
    (
        "/fake_hsr/object_state",
        "std_msgs/msg/String",
        QosKind::Latched,
    ),
    (
        "/fake_hsr/contacts",
        "std_msgs/msg/String",
        QosKind::Reliable,
    ),
    ("/scan", "sensor_msgs/msg/LaserScan", QosKind::Sensor),
    (
        "/handover/markers",
        "visualization_msgs/msg/MarkerArray",
        QosKind::Reliable,
    ),
    (
        "/joint_states",
        "sensor_msgs/msg/JointState",
        QosKind::Reliable,
    ),
    (
        "/omni_base_controller/wheel_odom",
        "nav_msgs/msg/Odometry",
        QosKind::Reliable,
    ),
    (
        "/arm_trajectory_controller/joint_trajectory",
        "trajectory_msgs/msg/JointTrajectory",
        QosKind::Reliable,
    ),
    (
        "/omni_base_controller/joint_trajectory",
        "trajectory_msgs/msg/JointTrajectory",
        QosKind::Reliable,
    ),
    (
        "/head_trajectory_controller/joint_trajectory",
        "trajectory_msgs/msg/JointTrajectory",
        QosKind::Reliable,
    ),
    (
        "/gripper_controller/joint_trajectory",
        "trajectory_msgs/msg/JointTrajectory",
        QosKind::Reliable,
    ),
    (
        "/arm_trajectory_controller/state",
        "control_msgs/msg/JointTrajectoryControllerState",
        QosKind::Reliable,
    ),
    (
        "/omni_base_controller/state",
        "control_msgs/msg/JointTrajectoryControllerState",
        QosKind::Reliable,
    ),
    (
        "/head_trajectory_controller/state",
        "control_msgs/msg/JointTrajectoryControllerState",
        QosKind::Reliable,
    ),
    (
        "/gripper_controller/state",
        "control_msgs/msg/JointTrajectoryControllerState",
        QosKind::Reliable,
    ),
    (
        "/robot_description",
        "std_msgs/msg/String",
        QosKind::Latched,
    ),
    // tf2's broadcaster QoS: /tf reliable, volatile, keep-last 100; /tf_static
    // transient-local, keep-last 1 (one message with every fixed joint)
    (
        "/tf",
        "tf2_msgs/msg/TFMessage",
        QosKind::Offered {
            reliable: true,
            transient_local: false,
            depth: 100,
        },
    ),
    ("/tf_static", "tf2_msgs/msg/TFMessage", QosKind::Latched),
    // ROS4HRI (REP 155), read by the context estimator with input: ros4hri or both; each
    // body's /humans/bodies/<id>/posture is recorded when discovered
    (
        "/humans/bodies/tracked",
        "hri_msgs/msg/IdsList",
        QosKind::Sensor,
    ),
];

/// Calls `$f::<T>($args...)` for the message type named `$ty` (`pkg/msg/Type`), or evaluates
/// `$otherwise` for a type the suite does not know.
#[macro_export]
macro_rules! dispatch_msg_type {
    ($ty:expr, $f:ident ( $($arg:expr),* ), $otherwise:expr) => {{
        use hsr_handover_msgs as m;
        match $ty {
            "vision_msgs/msg/Detection2DArray" => $f::<m::vision_msgs::Detection2DArray>($($arg),*),
            "vision_msgs/msg/Detection3DArray" => $f::<m::vision_msgs::Detection3DArray>($($arg),*),
            "hsr_handover_msgs/msg/ReceiverContext" => $f::<m::hsr_handover_msgs::ReceiverContext>($($arg),*),
            "hsr_handover_msgs/msg/HandoverPlan" => $f::<m::hsr_handover_msgs::HandoverPlan>($($arg),*),
            "hsr_handover_msgs/msg/ExecutionStatus" => $f::<m::hsr_handover_msgs::ExecutionStatus>($($arg),*),
            "hsr_handover_msgs/msg/HandoverTask" => $f::<m::hsr_handover_msgs::HandoverTask>($($arg),*),
            "hsr_handover_msgs/msg/HandoverEpisode" => $f::<m::hsr_handover_msgs::HandoverEpisode>($($arg),*),
            "hsr_handover_msgs/msg/HandoverRating" => $f::<m::hsr_handover_msgs::HandoverRating>($($arg),*),
            "hsr_handover_msgs/action/ExecuteHandover_FeedbackMessage" => $f::<m::hsr_handover_msgs::ExecuteHandoverFeedbackMessage>($($arg),*),
            "action_msgs/msg/GoalStatusArray" => $f::<m::action_msgs::GoalStatusArray>($($arg),*),
            "visualization_msgs/msg/MarkerArray" => $f::<m::visualization_msgs::MarkerArray>($($arg),*),
            "sensor_msgs/msg/JointState" => $f::<m::sensor_msgs::JointState>($($arg),*),
            "nav_msgs/msg/Odometry" => $f::<m::nav_msgs::Odometry>($($arg),*),
            "trajectory_msgs/msg/JointTrajectory" => $f::<m::trajectory_msgs::JointTrajectory>($($arg),*),
            "control_msgs/msg/JointTrajectoryControllerState" => $f::<m::control_msgs::JointTrajectoryControllerState>($($arg),*),
            "std_msgs/msg/String" => $f::<m::std_msgs::String>($($arg),*),
            "geometry_msgs/msg/PoseStamped" => $f::<m::geometry_msgs::PoseStamped>($($arg),*),
            "geometry_msgs/msg/WrenchStamped" => $f::<m::geometry_msgs::WrenchStamped>($($arg),*),
            "geometry_msgs/msg/Twist" => $f::<m::geometry_msgs::Twist>($($arg),*),
            "tf2_msgs/msg/TFMessage" => $f::<m::tf2_msgs::TFMessage>($($arg),*),
            "hri_msgs/msg/IdsList" => $f::<m::hri_msgs::IdsList>($($arg),*),
            "sensor_msgs/msg/LaserScan" => $f::<m::sensor_msgs::LaserScan>($($arg),*),
            "hri_msgs/msg/BodyPosture" => $f::<m::hri_msgs::BodyPosture>($($arg),*),
            "rosgraph_msgs/msg/Clock" => $f::<m::rosgraph_msgs::Clock>($($arg),*),
            _ => $otherwise,
        }
    }};
}
