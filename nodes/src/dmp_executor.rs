//! `dmp_executor`: hand-over plan + robot state → limited joint trajectories for the HSR.
//!
//! Subscribes to `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`), `/joint_states`
//! (`sensor_msgs/msg/JointState`), `/omni_base_controller/wheel_odom` (`nav_msgs/msg/Odometry`),
//! `/handover/receiver_context`, `/handover/cancel` (`std_msgs/msg/String`, the reason) and,
//! with `use_robot_description`, `/robot_description` (transient-local); publishes `trajectory_msgs/msg/JointTrajectory` on
//! `/arm_trajectory_controller/joint_trajectory` (and `/omni_base_controller/joint_trajectory`
//! when the base must move), `/handover/status` (`hsr_handover_msgs/msg/ExecutionStatus`) and
//! `/handover/markers` (`visualization_msgs/msg/MarkerArray`: planned hand path and hand-over
//! point). All reliable. With `command_interface: action` the trajectories go as goals of
//! the controllers' `follow_joint_trajectory` actions (`control_msgs/action/FollowJointTrajectory`)
//! instead; a rejected goal or one that ends in an error fails the motion with the
//! controller's reason.
//!
//! Semantics: a new plan replaces the running motion and starts from the running command's
//! position and velocity at its start time, so the joints do not jump
//! (`hsr_handover::motion::executor::plan_from`: limits, time scaling, refusals). `command_mode`
//! `trajectory` sends the whole plan at once; `stream` sends a rolling horizon
//! (`horizon` seconds ahead, re-sent at `monitor_rate_hz`), so the controllers stop on
//! their own within `horizon` if the executor goes away. While moving: stale
//! `/joint_states` (older than `joint_state_timeout`), a lost receiver (context unknown or
//! older than `context_timeout`), stale odometry while the base moves, a tracking error
//! above `max_tracking_error` or a cancel
//! → the executor commands a stop (one point at rest, reached at constant deceleration in
//! `stop_time`, accepted by any joint_trajectory_controller) and reports HOLDING with the
//! reason. The motion is DONE when its time has elapsed and the hand is within
//! `goal_tolerance` of the hand-over point, FAILED if it is not within
//! `goal_time_tolerance` after that.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::{
    motion::executor::{self, horizon, ExecutorConfig, JointPlan, MotionStart},
    motion::kinematics::{
        whole_body, HsrKinematics, IkOptions, WholeBody, ARM_JOINTS, BASE_JOINTS, WHOLE_BODY_JOINTS,
    },
    perception::posture::Posture,
};
use hsr_handover_msgs::{
    builtin_interfaces::{Duration as DurationMsg, Time},
    control_msgs::{
        FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
        FollowJointTrajectoryResult,
    },
    geometry_msgs::{Pose, Quaternion, Vector3 as V3},
    hsr_handover_msgs::{ExecutionStatus, HandoverPlan, ReceiverContext},
    nav_msgs::Odometry,
    sensor_msgs::JointState,
    std_msgs::{ColorRGBA, Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
    visualization_msgs::{Marker, MarkerArray},
};
use nalgebra::Vector3;
use ros2_client::{
    action::{ActionClient, GoalId, GoalStatusEnum},
    RmwRequestId,
};
use serde::{Deserialize, Serialize};

use crate::{
    convert::{self, now_secs, stamp_now},
    ros::{qos, DdsOptions, Logger, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "dmp_executor";

/// Lead time of a trajectory's start (s): arm and base controllers start it together.
const START_DELAY: f64 = 0.1;
/// How long after a stop has ended a new plan still starts from the stopping point (the
/// controller's hold position) rather than from the measured joints (s).
const STOP_MEMORY: f64 = 1.0;
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "dmp_executor";

/// Parameters (`params/dmp_executor.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Controller period (s): the DMP is integrated at this step.
    pub control_period: f64,
    /// Speed and separation monitoring: hand speed within `separation_near` of the receiver
    /// (m/s)...
    pub speed_near: f64,
    /// ...beyond `separation_far` (m/s), and linearly in between.
    pub speed_far: f64,
    /// (m)
    pub separation_near: f64,
    /// (m)
    pub separation_far: f64,
    /// Radius of the receiver's body around their detected position (m).
    pub receiver_radius: f64,
    /// How fast a slowed-down stretch may change its speed multiplier (1/s).
    pub speed_change_rate: f64,
    /// Hand acceleration along a path (m/s²).
    pub max_hand_acceleration: f64,
    /// Fraction of each joint velocity limit the plan may use.
    pub velocity_margin: f64,
    /// Workspace box for the hand-over point in base_footprint (m): [x, y, z] min and max.
    pub workspace_min: Vec<f64>,
    pub workspace_max: Vec<f64>,
    /// Refuse plans that need more slow-down than this.
    pub max_time_scale: f64,
    /// Keep the object upright.
    pub keep_upright: bool,
    /// IK cost weights: arm [lift, flex, roll, wrist_flex, wrist_roll], base [x, y, yaw].
    pub arm_weights: Vec<f64>,
    pub base_weights: Vec<f64>,
    /// Hold if `/joint_states` is older than this while moving (s).
    pub joint_state_timeout: f64,
    /// Hold if the receiver context is unknown or older than this while moving (s); 0 = off.
    pub context_timeout: f64,
    /// Hand within this distance of the hand-over point = done (m).
    pub goal_tolerance: f64,
    /// Time after the planned duration to reach the tolerance before failing (s).
    pub goal_time_tolerance: f64,
    /// Status/monitoring rate (Hz).
    pub monitor_rate_hz: f64,
    /// URDF for the kinematics; empty = embedded `urdf/hsrb.urdf`.
    pub urdf_file: String,
    /// Take the kinematics from the robot's `/robot_description` (plans are refused until
    /// it has arrived); `urdf_file` is then ignored.
    pub use_robot_description: bool,
    /// `trajectory`: send the whole plan at once; `stream`: a rolling horizon.
    pub command_mode: String,
    /// Rolling horizon: how far ahead each streamed command reaches (s).
    pub horizon: f64,
    /// A stop decelerates to rest in this time (s).
    pub stop_time: f64,
    /// Hold if a joint is further than this from its command (m or rad).
    pub max_tracking_error: f64,
    /// `topic`: the controllers' `joint_trajectory` topics; `action`: their
    /// `follow_joint_trajectory` actions (control_msgs/action/FollowJointTrajectory).
    pub command_interface: String,
    /// DDS mapping of the action services: `enhanced` (rmw_fastrtps), `cyclone`, `basic`.
    pub service_mapping: String,
}

impl Default for Params {
    fn default() -> Self {
        let c = ExecutorConfig::default();
        Params {
            control_period: c.dt,
            speed_near: c.speed.speed_near,
            speed_far: c.speed.speed_far,
            separation_near: c.speed.separation_near,
            separation_far: c.speed.separation_far,
            receiver_radius: c.speed.receiver_radius,
            speed_change_rate: c.speed_change_rate,
            max_hand_acceleration: c.max_hand_acceleration,
            velocity_margin: c.velocity_margin,
            workspace_min: c.workspace_min.as_slice().to_vec(),
            workspace_max: c.workspace_max.as_slice().to_vec(),
            max_time_scale: c.max_time_scale,
            keep_upright: c.upright,
            arm_weights: c.ik.weights[3..].to_vec(),
            base_weights: c.ik.weights[..3].to_vec(),
            joint_state_timeout: 0.2,
            context_timeout: 1.5,
            goal_tolerance: 0.02,
            goal_time_tolerance: 2.0,
            monitor_rate_hz: 20.0,
            urdf_file: String::new(),
            use_robot_description: false,
            command_mode: "trajectory".into(),
            horizon: 0.5,
            stop_time: 0.2,
            max_tracking_error: 0.1,
            command_interface: "topic".into(),
            service_mapping: "enhanced".into(),
        }
    }
}

/// How plans are sent to the controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Trajectory,
    Stream,
}

impl Params {
    fn mode(&self) -> Result<Mode, NodeError> {
        match self.command_mode.as_str() {
            "trajectory" => Ok(Mode::Trajectory),
            "stream" => Ok(Mode::Stream),
            other => Err(NodeError::Config(format!(
                "command_mode must be \"trajectory\" or \"stream\", got {other:?}"
            ))),
        }
    }

    fn config(&self) -> Result<ExecutorConfig, NodeError> {
        let v3 = |name: &str, v: &[f64]| -> Result<Vector3<f64>, NodeError> {
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                return Err(NodeError::Config(format!(
                    "{name} must be 3 finite numbers"
                )));
            }
            Ok(Vector3::new(v[0], v[1], v[2]))
        };
        if self.arm_weights.len() != 5 || self.base_weights.len() != 3 {
            return Err(NodeError::Config(
                "arm_weights needs 5 and base_weights 3 numbers".into(),
            ));
        }
        for (n, v) in [
            ("control_period", self.control_period),
            ("speed_change_rate", self.speed_change_rate),
            ("max_hand_acceleration", self.max_hand_acceleration),
            ("velocity_margin", self.velocity_margin),
            ("joint_state_timeout", self.joint_state_timeout),
            ("goal_tolerance", self.goal_tolerance),
            ("monitor_rate_hz", self.monitor_rate_hz),
            ("horizon", self.horizon),
            ("stop_time", self.stop_time),
            ("max_tracking_error", self.max_tracking_error),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(NodeError::Config(format!("{n} must be positive, got {v}")));
            }
        }
        let mut weights = [0.0; 8];
        weights[..3].copy_from_slice(&self.base_weights);
        weights[3..].copy_from_slice(&self.arm_weights);
        Ok(ExecutorConfig {
            dt: self.control_period,
            speed: hsr_handover::motion::limiters::SpeedSeparation {
                speed_near: self.speed_near,
                speed_far: self.speed_far,
                separation_near: self.separation_near,
                separation_far: self.separation_far,
                receiver_radius: self.receiver_radius,
            },
            speed_change_rate: self.speed_change_rate,
            max_hand_acceleration: self.max_hand_acceleration,
            velocity_margin: self.velocity_margin,
            workspace_min: v3("workspace_min", &self.workspace_min)?,
            workspace_max: v3("workspace_max", &self.workspace_max)?,
            max_time_scale: self.max_time_scale,
            upright: self.keep_upright,
            ik: IkOptions {
                weights,
                ..ExecutorConfig::default().ik
            },
            ..ExecutorConfig::default()
        })
    }
}

/// The robot state as last measured.
#[derive(Default)]
struct RobotState {
    arm: Option<[f64; 5]>,
    base: Option<[f64; 3]>,
    /// Wall time of the last complete joint state.
    stamp: f64,
    /// Wall time of the last odometry (the base pose).
    odom_stamp: f64,
}

impl RobotState {
    fn joints(&self) -> Option<WholeBody> {
        Some(whole_body(self.base.unwrap_or([0.0; 3]), self.arm?))
    }
}

/// A motion being executed.
struct Motion {
    plan_stamp: Time,
    posture: Posture,
    plan: JointPlan,
    /// Absolute (wall) start time of the plan.
    started: f64,
    holding: Option<String>,
    /// Streaming: the plan's last point has been sent.
    sent_all: bool,
}

/// The two controllers the executor commands.
#[derive(Debug, Clone, Copy)]
enum Controller {
    Arm,
    Base,
}

impl Controller {
    fn name(self) -> &'static str {
        match self {
            Controller::Arm => "arm",
            Controller::Base => "base",
        }
    }
}

type FjtClient = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;

/// Where the latest goal of a controller is.
#[derive(Debug, Clone, Copy)]
enum GoalStage {
    /// Sent, waiting for accept/reject.
    Sent(RmwRequestId),
    /// Accepted, result requested.
    Running(RmwRequestId),
}

struct PendingGoal {
    goal_id: GoalId,
    stage: GoalStage,
    /// A stop: its outcome does not fail the motion.
    is_stop: bool,
}

/// `command_interface: action`: one controller's `follow_joint_trajectory` client.
struct ActionLink {
    client: FjtClient,
    /// Only the latest goal is followed (each new one preempts the previous one).
    latest: Option<PendingGoal>,
}

struct Executor {
    log: Logger,
    arm_action: Option<ActionLink>,
    base_action: Option<ActionLink>,
    /// `None` until `/robot_description` has arrived (with `use_robot_description`).
    kin: Option<HsrKinematics>,
    cfg: ExecutorConfig,
    mode: Mode,
    p: Params,
    arm_pub: ros2_client::Publisher<JointTrajectory>,
    base_pub: ros2_client::Publisher<JointTrajectory>,
    status_pub: ros2_client::Publisher<ExecutionStatus>,
    marker_pub: ros2_client::Publisher<MarkerArray>,
    state: RobotState,
    motion: Option<Motion>,
    last_status: (u8, String),
    receiver: (Posture, f64),
    /// The last stop commanded (its start time and its motion).
    stop: Option<(f64, JointPlan)>,
}

fn arm_from(js: &JointState) -> Result<Option<[f64; 5]>, String> {
    if !js.position.is_empty() && js.position.len() != js.name.len() {
        return Err(format!(
            "joint state has {} names but {} positions",
            js.name.len(),
            js.position.len()
        ));
    }
    let mut arm = [0.0; 5];
    for (i, n) in ARM_JOINTS.iter().enumerate() {
        match js.position_of(n) {
            Some(v) if v.is_finite() => arm[i] = v,
            Some(v) => return Err(format!("{n} position is {v}")),
            None => return Ok(None),
        }
    }
    Ok(Some(arm))
}

impl Executor {
    fn status(
        &mut self,
        state: u8,
        reason: impl Into<String>,
        plan_stamp: Time,
        target: Vector3<f64>,
        progress: f64,
    ) {
        let reason = reason.into();
        let hand = self
            .state
            .joints()
            .zip(self.kin.as_ref())
            .map(|(q, k)| k.hand_pose(&q).translation.vector)
            .unwrap_or(Vector3::repeat(f64::NAN));
        if (state, reason.clone()) != self.last_status {
            let name = ExecutionStatus::state_name(state);
            match state {
                ExecutionStatus::FAILED => self.log.error(format!("{name}: {reason}")),
                ExecutionStatus::HOLDING => self.log.warn(format!("{name}: {reason}")),
                _ => self.log.info(format!(
                    "{name}{}{reason}",
                    if reason.is_empty() { "" } else { ": " }
                )),
            }
            self.last_status = (state, reason.clone());
        }
        let msg = ExecutionStatus {
            header: Header::new("odom", stamp_now()),
            state,
            reason,
            plan_stamp,
            target: convert::point(&target),
            hand: convert::point(&hand),
            position_error: (hand - target).norm(),
            progress,
        };
        if let Err(e) = self.status_pub.publish(msg) {
            self.log.warn(format!("status publish failed: {e}"));
        }
    }

    /// The command of the running motion at absolute time `t` (position, velocity), if a
    /// motion is running (not holding).
    ///
    /// After a stop, the stop's command (decelerating, then at rest at the stopping point,
    /// where the controller holds) for a while, so a plan right after a stop starts where
    /// the controller's reference is, too.
    fn commanded_at(&self, t: f64) -> Option<(WholeBody, WholeBody)> {
        if let Some(m) = self.motion.as_ref().filter(|m| m.holding.is_none()) {
            return Some(horizon::sample(&m.plan, t - m.started));
        }
        let (started, stop) = self.stop.as_ref()?;
        (t - started <= stop.duration() + STOP_MEMORY).then(|| horizon::sample(stop, t - started))
    }

    /// Stops the robot: one point at rest where the current command stops at constant
    /// deceleration within `stop_time` (the measured joints if nothing is commanded), so any
    /// joint_trajectory_controller accepts it and decelerates smoothly. The base is only
    /// commanded if the motion moved it (its commanded pose is then known).
    fn hold(&mut self, reason: String) {
        let now = now_secs();
        let (Some(kin), Some(m)) = (self.kin.as_ref(), self.motion.as_ref()) else {
            return;
        };
        if m.holding.is_some() {
            return;
        }
        let uses_base = m.plan.uses_base;
        let (q, qd) = match self.commanded_at(now) {
            Some(c) => c,
            None => match self.state.joints() {
                Some(q) => (q, WholeBody::zeros()),
                None => return,
            },
        };
        let stop = horizon::stop_point(kin, &q, &qd, self.p.stop_time);
        // what the controller will do: decelerate linearly to `stop` in stop_time
        self.stop = Some((
            now,
            JointPlan {
                t: vec![0.0, self.p.stop_time],
                q: vec![q, stop],
                qd: vec![qd, WholeBody::zeros()],
                hand: vec![
                    kin.hand_pose(&q).translation.vector,
                    kin.hand_pose(&stop).translation.vector,
                ],
                goal_odom: m.plan.goal_odom,
                uses_base,
                time_scale: 1.0,
                limiting: "stop".into(),
            },
        ));
        let msg = |names: &[&str], range: std::ops::Range<usize>| JointTrajectory {
            // zero stamp: start now
            header: Header::new("", Time::default()),
            joint_names: names.iter().map(|s| s.to_string()).collect(),
            points: vec![convert::point_msg(
                self.p.stop_time,
                stop.as_slice()[range.clone()].to_vec(),
                vec![0.0; range.len()],
            )],
        };
        let (arm, base) = (msg(&ARM_JOINTS, 3..8), msg(&BASE_JOINTS, 0..3));
        self.command(Controller::Arm, arm, true);
        if uses_base {
            self.command(Controller::Base, base, true);
        }
        if let Some(m) = self.motion.as_mut() {
            m.holding = Some(reason);
        }
    }

    /// Sends a trajectory to a controller: on its `joint_trajectory` topic, or as a
    /// `follow_joint_trajectory` goal (which preempts the previous one).
    fn command(&mut self, c: Controller, traj: JointTrajectory, is_stop: bool) {
        let (link, publisher) = match c {
            Controller::Arm => (self.arm_action.as_mut(), &self.arm_pub),
            Controller::Base => (self.base_action.as_mut(), &self.base_pub),
        };
        match link {
            None => {
                if let Err(e) = publisher.publish(traj) {
                    self.log
                        .error(format!("{} trajectory publish failed: {e}", c.name()));
                }
            }
            Some(link) => {
                let goal = FollowJointTrajectoryGoal {
                    trajectory: traj,
                    ..Default::default()
                };
                match link.client.send_goal(goal) {
                    Ok((req, goal_id)) => {
                        link.latest = Some(PendingGoal {
                            goal_id,
                            stage: GoalStage::Sent(req),
                            is_stop,
                        })
                    }
                    Err(e) => self
                        .log
                        .error(format!("{} goal could not be sent: {e:?}", c.name())),
                }
            }
        }
    }

    /// Follows the latest action goal of each controller: a rejected goal, or one that
    /// ended in an error, stops the motion with the controller's reason.
    fn poll_actions(&mut self) {
        let mut failure = None;
        for c in [Controller::Arm, Controller::Base] {
            let link = match c {
                Controller::Arm => self.arm_action.as_mut(),
                Controller::Base => self.base_action.as_mut(),
            };
            let Some(link) = link else { continue };
            let Some(g) = link.latest.as_mut() else {
                continue;
            };
            match g.stage {
                GoalStage::Sent(req) => match link.client.receive_goal_response(req) {
                    Ok(Some(r)) if r.accepted => match link.client.request_result(g.goal_id) {
                        Ok(rr) => g.stage = GoalStage::Running(rr),
                        Err(e) => {
                            failure = Some(format!("{} result request failed: {e:?}", c.name()))
                        }
                    },
                    Ok(Some(_)) => {
                        failure = Some(format!(
                            "the {} controller rejected the goal (see its log)",
                            c.name()
                        ));
                        link.latest = None;
                    }
                    Ok(None) => {}
                    Err(e) => failure = Some(format!("{} goal response: {e:?}", c.name())),
                },
                GoalStage::Running(rr) => match link.client.receive_result(rr) {
                    Ok(Some((status, result))) => {
                        let is_stop = g.is_stop;
                        link.latest = None;
                        if !is_stop && (status != GoalStatusEnum::Succeeded || !result.is_success())
                        {
                            failure = Some(format!(
                                "the {} controller ended the goal {:?}: {} {}",
                                c.name(),
                                status,
                                FollowJointTrajectoryResult::error_code_name(result.error_code),
                                result.error_string
                            ));
                        }
                    }
                    Ok(None) => {}
                    Err(e) => failure = Some(format!("{} goal result: {e:?}", c.name())),
                },
            }
        }
        if let Some(reason) = failure {
            let Some(m) = self.motion.as_ref() else {
                self.log.warn(reason);
                return;
            };
            let (stamp, goal) = (m.plan_stamp, m.plan.goal_odom);
            self.hold(reason.clone());
            self.status(ExecutionStatus::FAILED, reason, stamp, goal, 0.0);
            self.motion = None;
        }
    }

    fn on_cancel(&mut self, reason: String) {
        let Some(m) = self.motion.as_ref() else {
            self.log.info("cancel received with no motion running");
            return;
        };
        let (stamp, goal) = (m.plan_stamp, m.plan.goal_odom);
        let reason = format!(
            "cancelled{}: stopped",
            if reason.trim().is_empty() {
                String::new()
            } else {
                format!(" ({})", reason.trim())
            }
        );
        self.hold(reason.clone());
        self.status(ExecutionStatus::HOLDING, reason, stamp, goal, 0.0);
        self.motion = None;
    }

    fn on_plan(&mut self, msg: HandoverPlan) {
        let target_nominal = convert::vector(&msg.goal);
        let stamp = msg.header.stamp;
        self.status(ExecutionStatus::PLANNING, "", stamp, target_nominal, 0.0);
        let fail = |s: &mut Executor, reason: String| {
            s.status(
                ExecutionStatus::FAILED,
                format!("plan refused: {reason}"),
                stamp,
                target_nominal,
                0.0,
            );
        };
        let Some(kin) = self.kin.clone() else {
            return fail(
                self,
                "no robot model yet (waiting for /robot_description)".into(),
            );
        };
        let posture = Posture::from_msg(msg.context.posture).unwrap_or(Posture::Unknown);
        if posture == Posture::Unknown {
            return fail(self, "the plan's receiver posture is unknown".into());
        }
        let Some(measured) = self.state.joints() else {
            return fail(self, "no joint state received yet".into());
        };
        let now = now_secs();
        let age = now - self.state.stamp;
        if age > self.p.joint_state_timeout {
            return fail(
                self,
                format!("joint states are stale ({:.0} ms old)", age * 1e3),
            );
        }
        let goal_base = match msg.header.frame_id.as_str() {
            "base_footprint" | "base_link" | "" => target_nominal,
            other => return fail(self, format!("plan frame {other:?} is not base_footprint")),
        };
        let dmp = match hsr_handover::skill::dmp::PositionDmp::from_plan_msg(&msg) {
            Ok(d) => d,
            Err(e) => return fail(self, e.to_string()),
        };
        // A running motion is replaced from its command at the new start time (continuous
        // position and velocity); otherwise the motion starts at rest where the robot is.
        let start_at = now + START_DELAY;
        let running_goal = self
            .motion
            .as_ref()
            .filter(|m| m.holding.is_none())
            .map(|m| m.plan.goal_odom);
        // (only if the robot is where it was commanded to be)
        let tracking = |q: &WholeBody| {
            (3..8)
                .map(|i| (q[i] - measured[i]).abs())
                .fold(0.0, f64::max)
                <= self.p.max_tracking_error
        };
        let start = match self.commanded_at(start_at).filter(|(q, _)| tracking(q)) {
            Some((q, qd)) => MotionStart {
                q,
                qd,
                goal_from: running_goal,
            },
            None => MotionStart::at_rest(measured),
        };
        let receiver = convert::vector(&msg.context.receiver_position);
        let plan =
            match executor::plan_from(&kin, &self.cfg, &start, &goal_base, Some(&receiver), &dmp) {
                Ok(p) => p,
                Err(e) => {
                    // The old motion continues only if it is still a valid command.
                    return fail(self, e.to_string());
                }
            };
        // A plan that moves the base needs to know where the base is: without fresh
        // odometry its joint trajectory would start from a made-up pose.
        let odom_age = now_secs() - self.state.odom_stamp;
        if plan.uses_base && (self.state.base.is_none() || odom_age > self.p.joint_state_timeout) {
            return fail(
                self,
                format!(
                    "the hand-over point needs the base to move, but there is no fresh odometry on /omni_base_controller/wheel_odom ({})",
                    if self.state.base.is_none() {
                        "none received".to_string()
                    } else {
                        format!("{:.0} ms old", odom_age * 1e3)
                    }
                ),
            );
        }
        let late = now_secs() - start_at;
        if late > 0.0 {
            self.log.warn(format!(
                "planning took {:.0} ms, {:.0} ms past the start: the first points are skipped",
                (now_secs() - now) * 1e3,
                late * 1e3
            ));
        }
        self.markers(&plan);
        self.log.info(format!(
            "moving to ({:.3}, {:.3}, {:.3}) odom for a {posture} receiver: {:.2} s, {} points, base {}, time scale {:.2} ({}), {}",
            plan.goal_odom.x, plan.goal_odom.y, plan.goal_odom.z, plan.duration(), plan.t.len(),
            if plan.uses_base { "moves" } else { "still" }, plan.time_scale, plan.limiting,
            if start.qd == WholeBody::zeros() { "from rest" } else { "replanned mid-motion" }
        ));
        let goal = plan.goal_odom;
        self.stop = None;
        self.motion = Some(Motion {
            plan_stamp: stamp,
            posture,
            plan,
            started: start_at,
            holding: None,
            sent_all: false,
        });
        self.send(start_at);
        self.status(ExecutionStatus::MOVING, "", stamp, goal, 0.0);
    }

    /// Sends the running motion's points from `now` on: all of them (`trajectory`) or the
    /// rolling-horizon window (`stream`). Arm and base share the plan's start time as their
    /// header stamp, so both controllers follow the same clock and the hand the planned path.
    fn send(&mut self, now: f64) {
        let mode = self.mode;
        let horizon_s = self.p.horizon;
        let Some(m) = self.motion.as_mut() else {
            return;
        };
        if m.holding.is_some() || m.sent_all {
            return;
        }
        let plan = &m.plan;
        let n = plan.t.len();
        // Point 0 is the start state, where the controller's reference is at the start time.
        let range = match mode {
            Mode::Trajectory => 1.min(n)..n,
            Mode::Stream => {
                let w = horizon::window(plan, now - m.started, horizon_s);
                w.start.max(1).min(w.end)..w.end
            }
        };
        if range.is_empty() {
            return;
        }
        m.sent_all = range.end == n;
        let header = Header::new("", Time::from_secs_f64(m.started));
        let mut arm = JointTrajectory {
            header: header.clone(),
            joint_names: ARM_JOINTS.iter().map(|s| s.to_string()).collect(),
            points: vec![],
        };
        let mut base = JointTrajectory {
            header,
            joint_names: BASE_JOINTS.iter().map(|s| s.to_string()).collect(),
            points: vec![],
        };
        for k in range {
            let (q, qd) = (&plan.q[k], &plan.qd[k]);
            arm.points.push(convert::point_msg(
                plan.t[k],
                q.as_slice()[3..].to_vec(),
                qd.as_slice()[3..].to_vec(),
            ));
            base.points.push(convert::point_msg(
                plan.t[k],
                q.as_slice()[..3].to_vec(),
                qd.as_slice()[..3].to_vec(),
            ));
        }
        let uses_base = plan.uses_base;
        self.command(Controller::Arm, arm, false);
        if uses_base {
            self.command(Controller::Base, base, false);
        }
    }

    /// Largest |command − measurement| over the joints the motion commands, with its joint.
    fn tracking_error(&self, now: f64) -> Option<(f64, &'static str)> {
        let m = self.motion.as_ref()?;
        let (q_cmd, _) = self.commanded_at(now)?;
        let arm = self.state.arm?;
        let mut worst = (0.0, "");
        for (i, v) in arm.iter().enumerate() {
            let e = (q_cmd[3 + i] - v).abs();
            if e > worst.0 {
                worst = (e, WHOLE_BODY_JOINTS[3 + i]);
            }
        }
        if m.plan.uses_base {
            if let Some(b) = self.state.base {
                for (i, v) in b.iter().enumerate() {
                    let e = (q_cmd[i] - v).abs();
                    if e > worst.0 {
                        worst = (e, WHOLE_BODY_JOINTS[i]);
                    }
                }
            }
        }
        Some(worst)
    }

    fn markers(&self, plan: &JointPlan) {
        let header = Header::new("odom", stamp_now());
        let path = Marker {
            header: header.clone(),
            ns: "handover".into(),
            id: 0,
            r#type: Marker::LINE_STRIP,
            action: Marker::ADD,
            pose: Pose {
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
                ..Default::default()
            },
            scale: V3 {
                x: 0.01,
                y: 0.0,
                z: 0.0,
            },
            color: ColorRGBA {
                r: 0.1,
                g: 0.6,
                b: 1.0,
                a: 1.0,
            },
            lifetime: DurationMsg::default(),
            points: plan.hand.iter().map(convert::point).collect(),
            ..Default::default()
        };
        let goal = Marker {
            header,
            ns: "handover".into(),
            id: 1,
            r#type: Marker::SPHERE,
            action: Marker::ADD,
            pose: Pose {
                position: convert::point(&plan.goal_odom),
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
            scale: V3 {
                x: 0.05,
                y: 0.05,
                z: 0.05,
            },
            color: ColorRGBA {
                r: 1.0,
                g: 0.5,
                b: 0.0,
                a: 1.0,
            },
            ..Default::default()
        };
        let _ = self.marker_pub.publish(MarkerArray {
            markers: vec![path, goal],
        });
    }

    fn monitor(&mut self) {
        self.poll_actions();
        let now = now_secs();
        let Some(m) = self.motion.as_ref() else {
            return;
        };
        let (stamp, goal, duration, started) =
            (m.plan_stamp, m.plan.goal_odom, m.plan.duration(), m.started);
        let progress = ((now - started) / duration.max(1e-6)).clamp(0.0, 1.0);
        if let Some(reason) = m.holding.clone() {
            self.status(ExecutionStatus::HOLDING, reason, stamp, goal, progress);
            return;
        }
        let hold = |s: &mut Executor, reason: String| {
            s.hold(reason.clone());
            s.status(ExecutionStatus::HOLDING, reason, stamp, goal, progress);
        };
        let age = now - self.state.stamp;
        if age > self.p.joint_state_timeout {
            let reason = format!(
                "joint states stale ({:.0} ms > {:.0} ms): holding position",
                age * 1e3,
                self.p.joint_state_timeout * 1e3
            );
            return hold(self, reason);
        }
        if self.p.context_timeout > 0.0 {
            let (posture, seen) = self.receiver;
            let lost = posture == Posture::Unknown || now - seen > self.p.context_timeout;
            if lost && now - started < duration {
                let reason = if posture == Posture::Unknown {
                    "receiver lost (posture unknown): holding position".to_string()
                } else {
                    format!(
                        "receiver context stale ({:.1} s): holding position",
                        now - seen
                    )
                };
                return hold(self, reason);
            }
        }
        let uses_base = self.motion.as_ref().is_some_and(|m| m.plan.uses_base);
        let odom_age = now - self.state.odom_stamp;
        if uses_base && odom_age > self.p.joint_state_timeout {
            let reason = format!(
                "odometry stale ({:.0} ms > {:.0} ms) while the base moves: holding position",
                odom_age * 1e3,
                self.p.joint_state_timeout * 1e3
            );
            return hold(self, reason);
        }
        if let Some((err, joint)) = self.tracking_error(now) {
            if err > self.p.max_tracking_error {
                let reason = format!(
                    "tracking error: {joint} is {err:.3} from its command (max {:.3}): holding position",
                    self.p.max_tracking_error
                );
                return hold(self, reason);
            }
        }
        self.send(now);
        let (Some(q), Some(kin)) = (self.state.joints(), self.kin.as_ref()) else {
            return;
        };
        let err = (kin.hand_pose(&q).translation.vector - goal).norm();
        if now - started >= duration {
            if err <= self.p.goal_tolerance {
                self.status(
                    ExecutionStatus::DONE,
                    format!(
                        "hand-over position for the {} receiver reached ({:.1} mm)",
                        self.motion
                            .as_ref()
                            .map(|m| m.posture.name())
                            .unwrap_or("?"),
                        err * 1e3
                    ),
                    stamp,
                    goal,
                    1.0,
                );
                self.motion = None;
            } else if now - started >= duration + self.p.goal_time_tolerance {
                self.status(
                    ExecutionStatus::FAILED,
                    format!(
                        "goal tolerance violated: hand {:.1} mm from the hand-over position",
                        err * 1e3
                    ),
                    stamp,
                    goal,
                    1.0,
                );
                self.motion = None;
            } else {
                self.status(ExecutionStatus::MOVING, "", stamp, goal, progress);
            }
        } else {
            self.status(ExecutionStatus::MOVING, "", stamp, goal, progress);
        }
    }

    fn on_robot_description(&mut self, urdf: &str) {
        match HsrKinematics::from_urdf_str(urdf) {
            Ok(k) => {
                if self.kin.is_none() {
                    self.log
                        .info("robot model from /robot_description: plans accepted");
                } else {
                    self.log.info("robot model updated from /robot_description");
                }
                self.kin = Some(k);
            }
            Err(e) => self.log.error(format!(
                "/robot_description ignored ({} bytes): {e}",
                urdf.len()
            )),
        }
    }
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let cfg = p.config()?;
    let mode = p.mode()?;
    if mode == Mode::Stream && p.horizon < 2.0 / p.monitor_rate_hz {
        return Err(NodeError::Config(format!(
            "horizon {} s must cover at least two re-send periods (2 / monitor_rate_hz = {} s)",
            p.horizon,
            2.0 / p.monitor_rate_hz
        )));
    }
    let kin = if p.use_robot_description {
        None
    } else if p.urdf_file.is_empty() {
        Some(HsrKinematics::default_model())
    } else {
        Some(
            HsrKinematics::from_urdf_file(std::path::Path::new(&p.urdf_file))
                .map_err(|e| NodeError::Config(format!("urdf_file {}: {e}", p.urdf_file)))?,
        )
    };
    let plan_sub = node.subscription::<HandoverPlan>("/handover/plan", qos::reliable(10))?;
    let js_sub = node.subscription::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_sub =
        node.subscription::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let ctx_sub =
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let cancel_sub = node.subscription::<StringMsg>("/handover/cancel", qos::reliable(10))?;
    let desc_sub = node.subscription::<StringMsg>("/robot_description", qos::latched())?;
    let use_actions = match p.command_interface.as_str() {
        "topic" => false,
        "action" => true,
        other => {
            return Err(NodeError::Config(format!(
                "command_interface must be \"topic\" or \"action\", got {other:?}"
            )))
        }
    };
    let (arm_action, base_action) = if use_actions {
        let mapping = crate::ros::session::service_mapping(&p.service_mapping)
            .map_err(|e| NodeError::Config(format!("service_mapping: {e}")))?;
        let mut link = |name: &str| -> Result<ActionLink, NodeError> {
            Ok(ActionLink {
                client: node.action_client::<FollowJointTrajectory>(name, mapping)?,
                latest: None,
            })
        };
        (
            Some(link("/arm_trajectory_controller/follow_joint_trajectory")?),
            Some(link("/omni_base_controller/follow_joint_trajectory")?),
        )
    } else {
        (None, None)
    };
    let mut ex = Executor {
        log: node.log.clone(),
        arm_action,
        base_action,
        kin,
        cfg,
        mode,
        arm_pub: node.publisher(
            "/arm_trajectory_controller/joint_trajectory",
            qos::reliable(10),
        )?,
        base_pub: node.publisher("/omni_base_controller/joint_trajectory", qos::reliable(10))?,
        status_pub: node.publisher("/handover/status", qos::reliable(10))?,
        marker_pub: node.publisher("/handover/markers", qos::reliable(10))?,
        state: RobotState::default(),
        motion: None,
        last_status: (u8::MAX, String::new()),
        receiver: (Posture::Unknown, f64::NEG_INFINITY),
        stop: None,
        p: p.clone(),
    };
    ex.log.info(format!(
        "executing hand-over plans ({} mode): hand speed {:.2} m/s near the receiver, {:.2} m/s far, joint-state timeout {:.0} ms, model {}",
        p.command_mode,
        p.speed_near,
        p.speed_far,
        p.joint_state_timeout * 1e3,
        if p.use_robot_description { "from /robot_description" } else if p.urdf_file.is_empty() { "embedded urdf/hsrb.urdf" } else { p.urdf_file.as_str() }
    ));
    let mut plans = pin!(plan_sub.async_stream());
    let mut states = pin!(js_sub.async_stream());
    let mut odoms = pin!(odom_sub.async_stream());
    let mut contexts = pin!(ctx_sub.async_stream());
    let mut cancels = pin!(cancel_sub.async_stream());
    let mut descriptions = pin!(desc_sub.async_stream());
    let mut tick =
        tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / p.monitor_rate_hz));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut bad_state_reported = false;
    loop {
        tokio::select! {
            // A cancel is served first: it must stop the robot within one control period.
            biased;
            Some(m) = cancels.next() => match m {
                Ok((c, _)) => ex.on_cancel(c.data),
                Err(e) => ex.log.warn(format!("undecodable cancel ignored: {e}")),
            },
            Some(m) = states.next() => match m {
                Ok((js, _)) => match arm_from(&js) {
                    Ok(Some(arm)) => { ex.state.arm = Some(arm); ex.state.stamp = now_secs(); bad_state_reported = false; }
                    Ok(None) => {}
                    Err(e) => if !bad_state_reported { ex.log.error(format!("joint state ignored: {e}")); bad_state_reported = true; },
                },
                Err(e) => ex.log.warn(format!("undecodable joint state ignored: {e}")),
            },
            Some(m) = odoms.next() => match m {
                Ok((o, _)) => {
                    let p = &o.pose.pose;
                    match convert::yaw_of(&p.orientation) {
                        Some(yaw) if p.position.x.is_finite() && p.position.y.is_finite() => { ex.state.base = Some([p.position.x, p.position.y, yaw]); ex.state.odom_stamp = now_secs(); }
                        _ => ex.log.warn("odometry with a non-finite pose ignored"),
                    }
                }
                Err(e) => ex.log.warn(format!("undecodable odometry ignored: {e}")),
            },
            Some(m) = plans.next() => match m {
                Ok((msg, _)) => ex.on_plan(msg),
                Err(e) => ex.log.warn(format!("undecodable plan ignored: {e}")),
            },
            Some(m) = contexts.next() => if let Ok((c, _)) = m {
                ex.receiver = (Posture::from_msg(c.posture).unwrap_or(Posture::Unknown), now_secs());
            },
            Some(m) = descriptions.next() => match m {
                Ok((d, _)) if p.use_robot_description => ex.on_robot_description(&d.data),
                Ok(_) => {}
                Err(e) => ex.log.warn(format!("undecodable /robot_description ignored: {e}")),
            },
            _ = tick.tick() => ex.monitor(),
        }
    }
}
