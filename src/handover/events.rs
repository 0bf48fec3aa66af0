//! What the hand-over state machine (`task.rs`) is told and what it does:
//! events in (time, joint states, odometry, receiver context, wrist force, plans, the goal
//! and its cancel, ratings), commands out (trajectories, the task for the policy, feedback,
//! status, the result, the episode).

use nalgebra::Vector3;

use hsr_handover_msgs::hsr_handover_msgs::{
    ExecuteHandoverFeedback as Feedback, ExecuteHandoverGoal as Goal,
    ExecuteHandoverResult as Outcome, ExecutionStatus, HandoverEpisode, HandoverPlan,
};

use crate::{
    motion::{
        executor::JointPlan,
        kinematics::{HsrKinematics, ARM_JOINTS, BASE_JOINTS},
    },
    perception::posture::Posture,
};

/// The gripper joint.
pub const GRIPPER_JOINT: &str = "hand_motor_joint";

/// What the machine is told.
#[derive(Debug, Clone)]
pub enum Event<'a> {
    /// The periodic tick (monitoring, streaming, timeouts, feedback).
    Tick,
    /// The robot model (at start or from `/robot_description`).
    Model(Box<HsrKinematics>),
    /// Measured arm joints (ARM_JOINTS order) and the gripper joint, if in the message, and
    /// when they were measured (the stamp, s on the task's clock; `None`: on arrival).
    JointState {
        arm: [f64; 5],
        gripper: Option<f64>,
        stamp: Option<f64>,
    },
    /// The base pose `(x, y, yaw)` in `odom`.
    Odometry([f64; 3]),
    /// A base laser scan (read as REP 117 says), measured with the base where the latest
    /// odometry has it.
    Scan(crate::perception::laser::Scan),
    /// The receiver context: posture and position in `base_footprint`.
    Context {
        posture: Posture,
        position: Option<Vector3<f64>>,
    },
    /// The wrist force in the sensor frame (N), and when the sensor measured it (the
    /// message's stamp, s on the task's clock; `None`: when it arrives).
    Wrench {
        force: Vector3<f64>,
        stamp: Option<f64>,
    },
    /// A plan from the policy.
    Plan(&'a HandoverPlan),
    /// A new goal with its id.
    Goal { id: String, goal: Goal },
    /// Cancel the goal with this id (empty: whatever runs).
    Cancel { id: String, reason: String },
    /// A controller refused or failed a command.
    ControllerFailed(String),
    /// An operator's rating of goal `goal_id` (empty: the one running, or else the last).
    Rating { goal_id: String, rating: u8 },
}

/// Which controller a trajectory is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    Arm,
    Base,
    Gripper,
}

impl Controller {
    pub fn joints(self) -> &'static [&'static str] {
        match self {
            Controller::Arm => &ARM_JOINTS,
            Controller::Base => &BASE_JOINTS,
            Controller::Gripper => &[GRIPPER_JOINT],
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Controller::Arm => "arm",
            Controller::Base => "base",
            Controller::Gripper => "gripper",
        }
    }
}

/// One trajectory point: time from the start (s), positions, velocities.
pub type Point = (f64, Vec<f64>, Vec<f64>);

/// What the machine does.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// A trajectory for a controller starting at `start` (the machine's clock; `None` =
    /// now); `stop` marks a stop (its outcome does not fail the motion).
    Trajectory {
        controller: Controller,
        start: Option<f64>,
        points: Vec<Point>,
        stop: bool,
    },
    /// The task for the policy (`active = false`: none).
    Task {
        active: bool,
        id: String,
        fragility: f64,
        counter_present: bool,
    },
    Feedback(Feedback),
    /// The goal `id` ended.
    Result {
        id: String,
        result: Outcome,
    },
    /// The motion executor's status (`/handover/status`).
    Status(ExecutionStatus),
    /// A new motion (for markers: the planned hand path).
    Planned(JointPlan),
    /// A log line (info, warn or error).
    Log(Level, String),
    /// A goal ended (or an ended one was rated): its episode (`/handover/episodes`).
    Episode(Box<HandoverEpisode>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// The phase of the running goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    WaitingForReceiver,
    Approaching,
    Presenting,
    Releasing,
    Retracting,
}

impl Phase {
    pub fn to_msg(self) -> u8 {
        match self {
            Phase::WaitingForReceiver => Feedback::WAITING_FOR_RECEIVER,
            Phase::Approaching => Feedback::APPROACHING,
            Phase::Presenting => Feedback::PRESENTING,
            Phase::Releasing => Feedback::RELEASING,
            Phase::Retracting => Feedback::RETRACTING,
        }
    }
}
