//! `std_msgs`: Header, String, ColorRGBA.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;

/// `std_msgs/msg/Header`: stamp and coordinate frame of stamped data.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Header {
    /// Time the data refers to (acquisition time for sensor data).
    pub stamp: Time,
    /// Coordinate frame the data is expressed in.
    pub frame_id: std::string::String,
}

impl Header {
    /// A header in `frame_id` stamped `stamp`.
    pub fn new(frame_id: impl Into<std::string::String>, stamp: Time) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

impl_ros_message!(
    Header,
    "std_msgs",
    "msg",
    "Header",
    "builtin_interfaces/Time stamp\nstring frame_id\n",
    [Time]
);

/// `std_msgs/msg/String` (e.g. `/robot_description`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq, Default)]
pub struct String {
    /// The text.
    pub data: std::string::String,
}

impl String {
    /// Wraps a text.
    pub fn new(data: impl Into<std::string::String>) -> Self {
        Self { data: data.into() }
    }
}

impl_ros_message!(String, "std_msgs", "msg", "String", "string data\n", []);

/// `std_msgs/msg/ColorRGBA`: a colour, components in `[0, 1]`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct ColorRGBA {
    /// Red, `[0, 1]`.
    pub r: f32,
    /// Green, `[0, 1]`.
    pub g: f32,
    /// Blue, `[0, 1]`.
    pub b: f32,
    /// Opacity, `[0, 1]` (0 is invisible).
    pub a: f32,
}

impl ColorRGBA {
    /// A colour from its components.
    pub const fn new(r: f32, g: f32, b: f32, a: f32) -> Self {
        Self { r, g, b, a }
    }
}

impl_ros_message!(
    ColorRGBA,
    "std_msgs",
    "msg",
    "ColorRGBA",
    "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    []
);
