//! `control_msgs` (Humble, control_msgs 4.x): the FollowJointTrajectory action, joint
//! tolerances and the joint trajectory controller's state.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::std_msgs::Header;
use crate::trajectory_msgs::{
    JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint,
};
use crate::RosAction;

/// `control_msgs/msg/JointTolerance`: tolerances of one joint; 0 = use the controller's default,
/// negative = no limit.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointTolerance {
    /// Joint name.
    pub name: String,
    /// Position tolerance (m or rad).
    pub position: f64,
    /// Velocity tolerance (m/s or rad/s).
    pub velocity: f64,
    /// Acceleration tolerance (m/s² or rad/s²).
    pub acceleration: f64,
}

impl_ros_message!(
    JointTolerance,
    "control_msgs",
    "msg",
    "JointTolerance",
    "string name\nfloat64 position\nfloat64 velocity\nfloat64 acceleration\n",
    []
);

/// `control_msgs/msg/JointComponentTolerance`: tolerance of one component of a multi-DOF joint.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointComponentTolerance {
    /// Joint name.
    pub joint_name: String,
    /// Which component ([`Self::X_AXIS`] … [`Self::ROTATION`]).
    pub component: u16,
    /// Position tolerance.
    pub position: f64,
    /// Velocity tolerance.
    pub velocity: f64,
    /// Acceleration tolerance.
    pub acceleration: f64,
}

impl JointComponentTolerance {
    pub const X_AXIS: u16 = 1;
    pub const Y_AXIS: u16 = 2;
    pub const Z_AXIS: u16 = 3;
    pub const TRANSLATION: u16 = 4;
    pub const ROTATION: u16 = 5;
}

impl_ros_message!(
    JointComponentTolerance,
    "control_msgs",
    "msg",
    "JointComponentTolerance",
    "uint16 X_AXIS=1\nuint16 Y_AXIS=2\nuint16 Z_AXIS=3\nuint16 TRANSLATION=4\nuint16 ROTATION=5\nstring joint_name\nuint16 component\nfloat64 position\nfloat64 velocity\nfloat64 acceleration\n",
    []
);

/// `control_msgs/action/FollowJointTrajectory` (e.g.
/// `/arm_trajectory_controller/follow_joint_trajectory`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FollowJointTrajectory;

impl RosAction for FollowJointTrajectory {
    const TYPE_NAME: &'static str = "control_msgs/action/FollowJointTrajectory";
    const PACKAGE: &'static str = "control_msgs";
    const NAME: &'static str = "FollowJointTrajectory";
    type Goal = FollowJointTrajectoryGoal;
    type Result = FollowJointTrajectoryResult;
    type Feedback = FollowJointTrajectoryFeedback;
}

/// Goal of `control_msgs/action/FollowJointTrajectory`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct FollowJointTrajectoryGoal {
    /// The trajectory of the revolute / prismatic joints.
    pub trajectory: JointTrajectory,
    /// The trajectory of planar / floating joints (usually empty).
    pub multi_dof_trajectory: MultiDOFJointTrajectory,
    /// Tolerances during execution (violation aborts with `PATH_TOLERANCE_VIOLATED`).
    pub path_tolerance: Vec<JointTolerance>,
    /// Per-component path tolerances of multi-DOF joints.
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// Tolerances at the end (violation aborts with `GOAL_TOLERANCE_VIOLATED`).
    pub goal_tolerance: Vec<JointTolerance>,
    /// Per-component goal tolerances of multi-DOF joints.
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// Extra time after the trajectory's end allowed to reach the goal tolerance.
    pub goal_time_tolerance: Duration,
}

impl_ros_message!(
    FollowJointTrajectoryGoal,
    "control_msgs",
    "action",
    "FollowJointTrajectory_Goal",
    "trajectory_msgs/JointTrajectory trajectory\ntrajectory_msgs/MultiDOFJointTrajectory multi_dof_trajectory\ncontrol_msgs/JointTolerance[] path_tolerance\ncontrol_msgs/JointComponentTolerance[] component_path_tolerance\ncontrol_msgs/JointTolerance[] goal_tolerance\ncontrol_msgs/JointComponentTolerance[] component_goal_tolerance\nbuiltin_interfaces/Duration goal_time_tolerance\n",
    [JointTrajectory, MultiDOFJointTrajectory, JointTolerance, JointComponentTolerance, Duration]
);

/// Result of `control_msgs/action/FollowJointTrajectory`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq, Default)]
pub struct FollowJointTrajectoryResult {
    /// [`Self::SUCCESSFUL`] or one of the negative error codes.
    pub error_code: i32,
    /// Human-readable detail of the error.
    pub error_string: String,
}

impl FollowJointTrajectoryResult {
    pub const SUCCESSFUL: i32 = 0;
    pub const INVALID_GOAL: i32 = -1;
    pub const INVALID_JOINTS: i32 = -2;
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;

    /// The constant's name for an error code (`"UNKNOWN"` for other values).
    pub fn error_code_name(code: i32) -> &'static str {
        match code {
            Self::SUCCESSFUL => "SUCCESSFUL",
            Self::INVALID_GOAL => "INVALID_GOAL",
            Self::INVALID_JOINTS => "INVALID_JOINTS",
            Self::OLD_HEADER_TIMESTAMP => "OLD_HEADER_TIMESTAMP",
            Self::PATH_TOLERANCE_VIOLATED => "PATH_TOLERANCE_VIOLATED",
            Self::GOAL_TOLERANCE_VIOLATED => "GOAL_TOLERANCE_VIOLATED",
            _ => "UNKNOWN",
        }
    }

    /// Whether the goal succeeded.
    pub fn is_success(&self) -> bool {
        self.error_code == Self::SUCCESSFUL
    }
}

impl_ros_message!(
    FollowJointTrajectoryResult,
    "control_msgs",
    "action",
    "FollowJointTrajectory_Result",
    "int32 error_code\nint32 SUCCESSFUL = 0\nint32 INVALID_GOAL = -1\nint32 INVALID_JOINTS = -2\nint32 OLD_HEADER_TIMESTAMP = -3\nint32 PATH_TOLERANCE_VIOLATED = -4\nint32 GOAL_TOLERANCE_VIOLATED = -5\nstring error_string\n",
    []
);

/// Feedback of `control_msgs/action/FollowJointTrajectory`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct FollowJointTrajectoryFeedback {
    /// Stamp of the feedback.
    pub header: Header,
    /// Joint names of the points below.
    pub joint_names: Vec<String>,
    /// Desired state now.
    pub desired: JointTrajectoryPoint,
    /// Measured state now.
    pub actual: JointTrajectoryPoint,
    /// `desired - actual`.
    pub error: JointTrajectoryPoint,
    /// Multi-DOF joint names.
    pub multi_dof_joint_names: Vec<String>,
    /// Desired multi-DOF state.
    pub multi_dof_desired: MultiDOFJointTrajectoryPoint,
    /// Measured multi-DOF state.
    pub multi_dof_actual: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
}

impl_ros_message!(
    FollowJointTrajectoryFeedback,
    "control_msgs",
    "action",
    "FollowJointTrajectory_Feedback",
    "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint desired\ntrajectory_msgs/JointTrajectoryPoint actual\ntrajectory_msgs/JointTrajectoryPoint error\nstring[] multi_dof_joint_names\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error\n",
    [Header, JointTrajectoryPoint, MultiDOFJointTrajectoryPoint]
);

/// `control_msgs/msg/JointTrajectoryControllerState` in the Humble layout (control_msgs 4.x
/// after the "JTC state" update: `reference`/`feedback`/`output` plus the deprecated
/// `desired`/`actual`, which the Humble controller still fills).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct JointTrajectoryControllerState {
    /// Update time of the controller state.
    pub header: Header,
    /// Joint names of the points below.
    pub joint_names: Vec<String>,
    /// Set point (desired state).
    pub reference: JointTrajectoryPoint,
    /// Measured state.
    pub feedback: JointTrajectoryPoint,
    /// `reference - feedback`.
    pub error: JointTrajectoryPoint,
    /// Controller output.
    pub output: JointTrajectoryPoint,
    /// Deprecated: same as `reference`.
    pub desired: JointTrajectoryPoint,
    /// Deprecated: same as `feedback`.
    pub actual: JointTrajectoryPoint,
    /// Multi-DOF joint names.
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF set point.
    pub multi_dof_reference: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF measured state.
    pub multi_dof_feedback: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF output.
    pub multi_dof_output: MultiDOFJointTrajectoryPoint,
    /// Deprecated: same as `multi_dof_reference`.
    pub multi_dof_desired: MultiDOFJointTrajectoryPoint,
    /// Deprecated: same as `multi_dof_feedback`.
    pub multi_dof_actual: MultiDOFJointTrajectoryPoint,
}

impl_ros_message!(
    JointTrajectoryControllerState,
    "control_msgs",
    "msg",
    "JointTrajectoryControllerState",
    "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint reference\ntrajectory_msgs/JointTrajectoryPoint feedback\ntrajectory_msgs/JointTrajectoryPoint error\ntrajectory_msgs/JointTrajectoryPoint output\ntrajectory_msgs/JointTrajectoryPoint desired\ntrajectory_msgs/JointTrajectoryPoint actual\nstring[] multi_dof_joint_names\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired\ntrajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual\n",
    [Header, JointTrajectoryPoint, MultiDOFJointTrajectoryPoint]
);
