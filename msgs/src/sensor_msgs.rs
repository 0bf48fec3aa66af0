//! `sensor_msgs`: JointState, CompressedImage.

use serde::{Deserialize, Serialize};

use crate::std_msgs::Header;

/// `sensor_msgs/msg/JointState` (`/joint_states`): per-joint position (m or rad), velocity
/// (m/s or rad/s) and effort (N or N·m); the arrays are either empty or as long as `name`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointState {
    /// Stamp of the measurement.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (m for prismatic, rad for revolute joints).
    pub position: Vec<f64>,
    /// Velocities (m/s or rad/s).
    pub velocity: Vec<f64>,
    /// Efforts (N or N·m).
    pub effort: Vec<f64>,
}

impl JointState {
    fn index_of(&self, joint: &str) -> Option<usize> {
        self.name.iter().position(|n| n == joint)
    }

    /// The position of `joint`, if it is listed and has a position.
    pub fn position_of(&self, joint: &str) -> Option<f64> {
        self.index_of(joint)
            .and_then(|i| self.position.get(i).copied())
    }

    /// The velocity of `joint`, if it is listed and has a velocity.
    pub fn velocity_of(&self, joint: &str) -> Option<f64> {
        self.index_of(joint)
            .and_then(|i| self.velocity.get(i).copied())
    }

    /// The effort of `joint`, if it is listed and has an effort.
    pub fn effort_of(&self, joint: &str) -> Option<f64> {
        self.index_of(joint)
            .and_then(|i| self.effort.get(i).copied())
    }
}

impl_ros_message!(
    JointState,
    "sensor_msgs",
    "msg",
    "JointState",
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    [Header]
);

/// `sensor_msgs/msg/CompressedImage` (used by `visualization_msgs/Marker` textures).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct CompressedImage {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// Compression format, e.g. `"jpeg"` or `"png"`.
    pub format: String,
    /// The compressed image bytes.
    pub data: Vec<u8>,
}

impl_ros_message!(
    CompressedImage,
    "sensor_msgs",
    "msg",
    "CompressedImage",
    "std_msgs/Header header\nstring format\nuint8[] data\n",
    [Header]
);
