//! `nav_msgs`: Odometry.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{PoseWithCovariance, TwistWithCovariance};
use crate::std_msgs::Header;

/// `nav_msgs/msg/Odometry` (e.g. `/omni_base_controller/wheel_odom`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Odometry {
    /// Stamp; `frame_id` is the frame of `pose` (e.g. `odom`).
    pub header: Header,
    /// Frame of `twist` (e.g. `base_footprint`).
    pub child_frame_id: String,
    /// Pose of `child_frame_id` in `header.frame_id` (m, rad).
    pub pose: PoseWithCovariance,
    /// Velocity in `child_frame_id` (m/s, rad/s).
    pub twist: TwistWithCovariance,
}

impl_ros_message!(
    Odometry,
    "nav_msgs",
    "msg",
    "Odometry",
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    [Header, PoseWithCovariance, TwistWithCovariance]
);
