//! `sensor_msgs`: JointState, CompressedImage, LaserScan.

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

/// `sensor_msgs/msg/LaserScan` (`/scan`, the HSR's base laser): one planar sweep. REP 117:
/// a range of `+inf` is no return within `range_max`, `-inf` an object closer than
/// `range_min`, NaN an invalid measurement.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct LaserScan {
    /// Acquisition time of the first beam; the laser's frame.
    pub header: Header,
    /// Angle of the first beam (rad, about the frame's z axis; 0 = x).
    pub angle_min: f32,
    /// Angle of the last beam (rad).
    pub angle_max: f32,
    /// Between beams (rad).
    pub angle_increment: f32,
    /// Between measurements (s).
    pub time_increment: f32,
    /// Between scans (s).
    pub scan_time: f32,
    /// Minimum range value (m).
    pub range_min: f32,
    /// Maximum range value (m).
    pub range_max: f32,
    /// Range per beam (m).
    pub ranges: Vec<f32>,
    /// Intensity per beam (device units), or empty.
    pub intensities: Vec<f32>,
}

impl_ros_message!(
    LaserScan,
    "sensor_msgs",
    "msg",
    "LaserScan",
    "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n",
    [Header]
);
