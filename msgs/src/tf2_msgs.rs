//! `tf2_msgs`: TFMessage, what `/tf` and `/tf_static` carry.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::TransformStamped;

/// `tf2_msgs/msg/TFMessage`: a batch of transforms (one per parent → child edge).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct TFMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl_ros_message!(
    TFMessage,
    "tf2_msgs",
    "msg",
    "TFMessage",
    "geometry_msgs/TransformStamped[] transforms\n",
    [TransformStamped]
);
