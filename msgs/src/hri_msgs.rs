//! `hri_msgs` (ROS4HRI, REP 155): the two messages the context estimator reads from a human
//! perception pipeline (`hri_fullbody` or any REP 155 detector), with ros4hri/hri_msgs'
//! definitions (`tests/type_hashes.rs` compares their hashes with rosidl's, built from
//! `tests/ros_pkgs/hri_msgs`).

use serde::{Deserialize, Serialize};

use crate::std_msgs::Header;

/// `hri_msgs/msg/IdsList`'s definition.
pub const IDS_LIST_MSG: &str = "std_msgs/Header header\nstring[] ids\n";
/// `hri_msgs/msg/BodyPosture`'s definition.
pub const BODY_POSTURE_MSG: &str = "std_msgs/Header header\n\
uint8 STANDING = 1\nuint8 SITTING = 2\nuint8 CROUCHING = 3\nuint8 LAYING = 4\n\
uint8 OTHER = 0\nuint8 posture\n";

/// `hri_msgs/msg/IdsList`: the IDs currently tracked (`/humans/bodies/tracked`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct IdsList {
    pub header: Header,
    pub ids: Vec<String>,
}

impl_ros_message!(
    IdsList,
    "hri_msgs",
    "msg",
    "IdsList",
    IDS_LIST_MSG,
    [Header]
);

/// `hri_msgs/msg/BodyPosture`: a body's posture (`/humans/bodies/<id>/posture`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct BodyPosture {
    pub header: Header,
    /// One of the constants below.
    pub posture: u8,
}

impl BodyPosture {
    pub const OTHER: u8 = 0;
    pub const STANDING: u8 = 1;
    pub const SITTING: u8 = 2;
    pub const CROUCHING: u8 = 3;
    pub const LAYING: u8 = 4;
}

impl_ros_message!(
    BodyPosture,
    "hri_msgs",
    "msg",
    "BodyPosture",
    BODY_POSTURE_MSG,
    [Header]
);
