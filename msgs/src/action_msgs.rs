//! `action_msgs` and `unique_identifier_msgs`: what an action server publishes on its
//! `_action/status` topic (the bag records it).

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;

/// `unique_identifier_msgs/msg/UUID`: a goal's id.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[allow(clippy::upper_case_acronyms)]
pub struct UUID {
    pub uuid: [u8; 16],
}

impl_ros_message!(
    UUID,
    "unique_identifier_msgs",
    "msg",
    "UUID",
    "uint8[16] uuid\n",
    []
);

/// `action_msgs/msg/GoalInfo`: a goal's id and when it was accepted.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct GoalInfo {
    pub goal_id: UUID,
    pub stamp: Time,
}

impl_ros_message!(
    GoalInfo,
    "action_msgs",
    "msg",
    "GoalInfo",
    "unique_identifier_msgs/UUID goal_id\nbuiltin_interfaces/Time stamp\n",
    [UUID, Time]
);

/// `action_msgs/msg/GoalStatus`: a goal and its state.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct GoalStatus {
    pub goal_info: GoalInfo,
    pub status: i8,
}

impl GoalStatus {
    pub const STATUS_UNKNOWN: i8 = 0;
    pub const STATUS_ACCEPTED: i8 = 1;
    pub const STATUS_EXECUTING: i8 = 2;
    pub const STATUS_CANCELING: i8 = 3;
    pub const STATUS_SUCCEEDED: i8 = 4;
    pub const STATUS_CANCELED: i8 = 5;
    pub const STATUS_ABORTED: i8 = 6;
}

impl_ros_message!(
    GoalStatus,
    "action_msgs",
    "msg",
    "GoalStatus",
    "int8 STATUS_UNKNOWN   = 0\nint8 STATUS_ACCEPTED  = 1\nint8 STATUS_EXECUTING = 2\nint8 STATUS_CANCELING = 3\nint8 STATUS_SUCCEEDED = 4\nint8 STATUS_CANCELED  = 5\nint8 STATUS_ABORTED   = 6\nGoalInfo goal_info\nint8 status\n",
    [GoalInfo]
);

/// `action_msgs/msg/GoalStatusArray`: the statuses an action server publishes.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq, Default)]
pub struct GoalStatusArray {
    pub status_list: Vec<GoalStatus>,
}

impl_ros_message!(
    GoalStatusArray,
    "action_msgs",
    "msg",
    "GoalStatusArray",
    "GoalStatus[] status_list\n",
    [GoalStatus]
);
