//! `trajectory_msgs`: joint-space and multi-DOF trajectories.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::geometry_msgs::{Transform, Twist};
use crate::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one waypoint; each array is empty or has one
/// entry per joint of the trajectory.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointTrajectoryPoint {
    /// Positions (m or rad).
    pub positions: Vec<f64>,
    /// Velocities (m/s or rad/s).
    pub velocities: Vec<f64>,
    /// Accelerations (m/s² or rad/s²).
    pub accelerations: Vec<f64>,
    /// Efforts (N or N·m).
    pub effort: Vec<f64>,
    /// Time of this point relative to the trajectory's `header.stamp`.
    pub time_from_start: Duration,
}

impl_ros_message!(
    JointTrajectoryPoint,
    "trajectory_msgs",
    "msg",
    "JointTrajectoryPoint",
    "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n",
    [Duration]
);

/// `trajectory_msgs/msg/JointTrajectory` (e.g. `/arm_trajectory_controller/joint_trajectory`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointTrajectory {
    /// Start time (zero = start now) and frame.
    pub header: Header,
    /// Joint names, in the order of the points' arrays.
    pub joint_names: Vec<String>,
    /// Waypoints, `time_from_start` increasing.
    pub points: Vec<JointTrajectoryPoint>,
}

impl_ros_message!(
    JointTrajectory,
    "trajectory_msgs",
    "msg",
    "JointTrajectory",
    "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint[] points\n",
    [Header, JointTrajectoryPoint]
);

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`: one waypoint of multi-DOF joints.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct MultiDOFJointTrajectoryPoint {
    /// One transform per joint.
    pub transforms: Vec<Transform>,
    /// Velocities (empty or one per joint).
    pub velocities: Vec<Twist>,
    /// Accelerations (empty or one per joint).
    pub accelerations: Vec<Twist>,
    /// Time of this point relative to the trajectory's `header.stamp`.
    pub time_from_start: Duration,
}

impl_ros_message!(
    MultiDOFJointTrajectoryPoint,
    "trajectory_msgs",
    "msg",
    "MultiDOFJointTrajectoryPoint",
    "geometry_msgs/Transform[] transforms\ngeometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\nbuiltin_interfaces/Duration time_from_start\n",
    [Transform, Twist, Duration]
);

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct MultiDOFJointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Waypoints.
    pub points: Vec<MultiDOFJointTrajectoryPoint>,
}

impl_ros_message!(
    MultiDOFJointTrajectory,
    "trajectory_msgs",
    "msg",
    "MultiDOFJointTrajectory",
    "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/MultiDOFJointTrajectoryPoint[] points\n",
    [Header, MultiDOFJointTrajectoryPoint]
);
