//! `dmp_executor`: serves the hand-over action and runs each hand-over on the HSR — a thin
//! adapter from ROS topics and the action to `hsr_handover::handover::task`, the pure
//! state machine (phases, supervision, outcomes).
//!
//! Serves `/handover/execute` (`hsr_handover_msgs/action/ExecuteHandover`, the name is the
//! `action_name` parameter; a second goal while one runs is rejected). Subscribes to
//! `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`, only plans for the running
//! goal's task, and only from the `plan_source` node: see [`PlanSource`]), `/joint_states`
//! (`sensor_msgs/msg/JointState`, arm and `hand_motor_joint`), `/omni_base_controller/wheel_odom` (`nav_msgs/msg/Odometry`),
//! `/handover/receiver_context`, `wrist_wrench/raw` (`geometry_msgs/msg/WrenchStamped`,
//! best effort), `/scan` (`sensor_msgs/msg/LaserScan`, sensor QoS: the base laser, read as
//! REP 117 says; the base keeps `base.margin` from its returns, a scan older than
//! `base.scan_timeout` stops a moving base; a scan with the wrong geometry is refused with
//! the reason, once per reason, and counts as none), `/handover/cancel` (`std_msgs/msg/String`, the reason: cancels whatever
//! runs) and, with `use_robot_description`, `/robot_description` (transient-local).
//! Publishes `/handover/task` (`hsr_handover_msgs/msg/HandoverTask`, transient-local: the
//! policy plans only for an active task), `trajectory_msgs/msg/JointTrajectory` on
//! `/arm_trajectory_controller/joint_trajectory`, `/omni_base_controller/joint_trajectory`
//! and `/gripper_controller/joint_trajectory` (or, with `command_interface: action`, goals of
//! their `follow_joint_trajectory` actions: a rejected or failed goal aborts the hand-over
//! with the controller's reason), `/handover/status` (`hsr_handover_msgs/msg/ExecutionStatus`)
//! and `/handover/markers` (`visualization_msgs/msg/MarkerArray`: the planned hand path and
//! hand-over point, ns `handover`; the furniture of `arm.scene_file`, ns `scene`).
//!
//! Every plan's arm keeps `arm.self_margin` from the robot's own base, torso and head and
//! `arm.margin` from the furniture of `arm.scene_file` (read with the parameters; a file
//! that does not parse is refused by name) and the receiver's body
//! (`hsr_handover::motion::collision`).
//!
//! Joint states and wrist wrenches are ordered by their header stamps: a repeated, late or
//! reordered message is skipped (wrenches older than 0.1 s too); unstamped messages, or
//! stamps more than 1 s off this node's clock (`use_sim_time` on one node only: warned
//! once), count at their arrival.

use std::{collections::BTreeMap, pin::pin, sync::Arc};

use futures::StreamExt;
use hsr_handover::{
    handover::{
        params::ExecutorParams,
        task::{Command, Controller, Event, HandoverTask, Level},
    },
    motion::{
        executor::JointPlan,
        kinematics::{HsrKinematics, ARM_JOINTS},
        scene::{Obstacle, Shape},
    },
    perception::posture::Posture,
};
use hsr_handover_msgs::{
    builtin_interfaces::Time,
    control_msgs::{
        FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
        FollowJointTrajectoryResult,
    },
    geometry_msgs::{Point, Pose, Quaternion, Vector3 as V3, WrenchStamped},
    hsr_handover_msgs::{
        ExecuteHandover, ExecuteHandoverFeedback, ExecuteHandoverGoal, ExecuteHandoverResult,
        ExecutionStatus, HandoverEpisode, HandoverPlan, HandoverRating, HandoverTask as TaskMsg,
        ReceiverContext,
    },
    nav_msgs::Odometry,
    sensor_msgs::{JointState, LaserScan},
    std_msgs::{ColorRGBA, Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
    visualization_msgs::{Marker, MarkerArray},
};
use ros2_client::{
    action::{ActionClient, AsyncActionServer, GoalEndStatus, GoalId, GoalStatusEnum},
    Gid, RmwRequestId,
};
use tokio::sync::{mpsc, oneshot};

use crate::{
    convert,
    ros::{qos, writers::WriterOwners, DdsOptions, Logger, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "dmp_executor";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "dmp_executor";
/// Parameters (`params/dmp_executor.yaml`), documented in `hsr_handover::handover::params`.
pub type Params = ExecutorParams;

impl crate::ros::NodeParams for Params {
    fn thread_priority(&self) -> i64 {
        self.thread_priority
    }
    const FILE: &'static str = include_str!("../../params/dmp_executor.yaml");
    /// Applied between hand-overs (a running one keeps the settings it started with).
    const LIVE: &'static [&'static str] = &[
        "auto_start",
        "receiver_timeout",
        "pull_timeout",
        "object_mass",
        "speed.near",
        "speed.far",
        "speed.separation_near",
        "speed.separation_far",
        "speed.receiver_radius",
        "goal_tolerance",
        "goal_time_tolerance",
        "joint_state_timeout",
        "context_timeout",
        "wrench_timeout",
        "max_tracking_error",
        "release.detector",
        "release.drift",
        "release.noise_factor",
        "release.clip",
        "release.threshold",
        "release.confirm_time",
        "release.timeout",
        "base.margin",
        "base.footprint_radius",
        "base.scan_timeout",
        "arm.margin",
        "arm.self_margin",
        "arm.receiver_exempt",
    ];
    fn check(&self) -> Result<(), String> {
        crate::ros::session::service_mapping(&self.service_mapping)
            .map_err(|e| format!("service_mapping: {e}"))?;
        if !matches!(self.command_interface.as_str(), "topic" | "action") {
            return Err(format!(
                "command_interface must be \"topic\" or \"action\", got {:?}",
                self.command_interface
            ));
        }
        if !(self.monitor_rate_hz > 0.0 && self.monitor_rate_hz <= 1000.0) {
            return Err(format!(
                "monitor_rate_hz must be in (0, 1000], got {}",
                self.monitor_rate_hz
            ));
        }
        self.task_config().map(|_| ()).map_err(|e| e.to_string())
    }
    fn range(name: &str) -> Option<(f64, f64)> {
        match name {
            "speed.near" | "speed.far" => Some((0.0, 1.0)),
            "object_mass" => Some((0.0, 1.2)),
            _ => None,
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
    Sent(RmwRequestId),
    Running(RmwRequestId),
}

struct PendingGoal {
    goal_id: GoalId,
    stage: GoalStage,
    /// A stop: its outcome does not fail the motion.
    is_stop: bool,
}

/// The seam to one controller: its `joint_trajectory` topic or its
/// `follow_joint_trajectory` action (only the latest goal is followed; each new one
/// preempts the previous one).
enum Link {
    Topic(Box<ros2_client::Publisher<JointTrajectory>>),
    Action {
        client: Box<FjtClient>,
        latest: Option<PendingGoal>,
    },
}

impl Link {
    /// Sends a trajectory; an error is the reason it could not be sent.
    fn send(&mut self, traj: JointTrajectory, is_stop: bool) -> Result<(), String> {
        match self {
            Link::Topic(p) => p.publish(traj).map_err(|e| format!("publish failed: {e}")),
            Link::Action { client, latest } => {
                let goal = FollowJointTrajectoryGoal {
                    trajectory: traj,
                    ..Default::default()
                };
                let (req, goal_id) = client
                    .send_goal(goal)
                    .map_err(|e| format!("goal could not be sent: {e:?}"))?;
                *latest = Some(PendingGoal {
                    goal_id,
                    stage: GoalStage::Sent(req),
                    is_stop,
                });
                Ok(())
            }
        }
    }

    /// Follows the latest action goal: a rejected goal, or one that ended in an error, is
    /// the failure returned.
    fn poll(&mut self) -> Option<String> {
        let Link::Action { client, latest } = self else {
            return None;
        };
        let g = latest.as_mut()?;
        match g.stage {
            GoalStage::Sent(req) => match client.receive_goal_response(req) {
                Ok(Some(r)) if r.accepted => match client.request_result(g.goal_id) {
                    Ok(rr) => {
                        g.stage = GoalStage::Running(rr);
                        None
                    }
                    Err(e) => Some(format!("result request failed: {e:?}")),
                },
                Ok(Some(_)) => {
                    *latest = None;
                    Some("the controller rejected the goal (see its log)".into())
                }
                Ok(None) => None,
                Err(e) => Some(format!("goal response: {e:?}")),
            },
            GoalStage::Running(rr) => match client.receive_result(rr) {
                Ok(Some((status, result))) => {
                    let is_stop = g.is_stop;
                    *latest = None;
                    (!is_stop && (status != GoalStatusEnum::Succeeded || !result.is_success()))
                        .then(|| {
                            format!(
                                "the controller ended the goal {:?}: {} {}",
                                status,
                                FollowJointTrajectoryResult::error_code_name(result.error_code),
                                result.error_string
                            )
                        })
                }
                Ok(None) => None,
                Err(e) => Some(format!("goal result: {e:?}")),
            },
        }
    }
}

/// From the action server task to the node's loop.
enum ActionIn {
    Goal {
        id: String,
        goal: ExecuteHandoverGoal,
        reply: oneshot::Sender<bool>,
    },
    Cancel {
        id: String,
    },
}

/// From the node's loop to the action server task.
enum ActionOut {
    Feedback(String, ExecuteHandoverFeedback),
    Result(String, ExecuteHandoverResult),
}

type HandoverServer =
    AsyncActionServer<ExecuteHandoverGoal, ExecuteHandoverResult, ExecuteHandoverFeedback>;

/// Serves the `ExecuteHandover` action: goals go to the loop, which accepts (idle) or
/// rejects (busy) them; cancels, feedback and results go through.
async fn serve_action(
    server: Arc<HandoverServer>,
    tx: mpsc::Sender<ActionIn>,
    mut rx: mpsc::Receiver<ActionOut>,
    log: Logger,
) {
    let mut executing = BTreeMap::new();
    loop {
        tokio::select! {
            h = server.receive_new_goal() => {
                let Ok(h) = h else { continue };
                let Some(goal) = server.get_new_goal(h.clone()) else { continue };
                let id = format!("{:?}", h.goal_id());
                let (reply, answer) = oneshot::channel();
                if tx.send(ActionIn::Goal { id: id.clone(), goal, reply }).await.is_err() {
                    return;
                }
                if answer.await.unwrap_or(false) {
                    let Ok(accepted) = server.accept_goal(h).await else { continue };
                    let Ok(e) = server.start_executing_goal(accepted).await else { continue };
                    executing.insert(id, e);
                } else {
                    log.warn(format!("hand-over goal {id} rejected: a hand-over is running"));
                    let _ = server.reject_goal(h).await;
                }
            }
            c = server.receive_cancel_request() => {
                let Ok(c) = c else { continue };
                let ids: Vec<GoalId> = c.goals().filter(|g| executing.contains_key(&format!("{g:?}"))).collect();
                let _ = server.respond_to_cancel_requests(&c, ids.iter().copied()).await;
                for g in ids {
                    if tx.send(ActionIn::Cancel { id: format!("{g:?}") }).await.is_err() {
                        return;
                    }
                }
            }
            Some(out) = rx.recv() => match out {
                ActionOut::Feedback(id, fb) => {
                    if let Some(h) = executing.get(&id) {
                        let _ = server.publish_feedback(h.clone(), fb).await;
                    }
                }
                ActionOut::Result(id, result) => {
                    if let Some(h) = executing.remove(&id) {
                        let status = match result.outcome {
                            ExecuteHandoverResult::HANDED_OVER => GoalEndStatus::Succeeded,
                            ExecuteHandoverResult::CANCELED => GoalEndStatus::Canceled,
                            _ => GoalEndStatus::Aborted,
                        };
                        let s = server.clone();
                        // the client may never ask for the result: do not wait for ever
                        tokio::spawn(async move {
                            let _ = tokio::time::timeout(std::time::Duration::from_secs(60), s.send_result_response(h, status, result)).await;
                        });
                    }
                }
            },
        }
    }
}

/// The node's ROS side: publishers, controller links, the action channel.
struct Io {
    log: Logger,
    clock: crate::ros::Clock,
    arm: Link,
    base: Link,
    gripper: Link,
    status: ros2_client::Publisher<ExecutionStatus>,
    markers: ros2_client::Publisher<MarkerArray>,
    task: ros2_client::Publisher<TaskMsg>,
    episodes: ros2_client::Publisher<HandoverEpisode>,
    action: mpsc::Sender<ActionOut>,
    /// The id of the goal feedback is for.
    running: String,
}

impl Io {
    /// Sends the task's commands; `scene` is the furniture the arm knows (drawn with each
    /// plan's markers).
    fn execute(&mut self, mut commands: Vec<Command>, scene: &[Obstacle]) {
        // The controllers' commands go out first, in their order; status, markers, logs
        // and feedback after them (each publish takes its time, and the robot should not
        // wait for telemetry).
        commands.sort_by_key(|c| !matches!(c, Command::Trajectory { .. }));
        for c in commands {
            match c {
                Command::Trajectory {
                    controller,
                    start,
                    points,
                    stop,
                } => {
                    let traj = JointTrajectory {
                        // zero stamp: start now
                        header: Header::new("", start.map(Time::from_secs_f64).unwrap_or_default()),
                        joint_names: controller.joints().iter().map(|s| s.to_string()).collect(),
                        points: points
                            .into_iter()
                            .map(|(t, p, v)| convert::point_msg(t, p, v))
                            .collect(),
                    };
                    let link = match controller {
                        Controller::Arm => &mut self.arm,
                        Controller::Base => &mut self.base,
                        Controller::Gripper => &mut self.gripper,
                    };
                    if let Err(e) = link.send(traj, stop) {
                        self.log
                            .error(format!("{} trajectory: {e}", controller.name()));
                    }
                }
                Command::Task {
                    active,
                    id,
                    fragility,
                    counter_present,
                } => {
                    let msg = TaskMsg {
                        header: Header::new("", self.clock.stamp()),
                        active,
                        task_id: id,
                        fragility,
                        counter_present,
                    };
                    if let Err(e) = self.task.publish(msg) {
                        self.log.error(format!("task publish failed: {e}"));
                    }
                }
                Command::Feedback(fb) => {
                    let _ = self
                        .action
                        .try_send(ActionOut::Feedback(self.running.clone(), fb));
                }
                Command::Result { id, result } => {
                    let _ = self.action.try_send(ActionOut::Result(id, result));
                }
                Command::Status(mut s) => {
                    s.header.stamp = self.clock.stamp();
                    if let Err(e) = self.status.publish(s) {
                        self.log.warn(format!("status publish failed: {e}"));
                    }
                }
                Command::Planned(plan) => self.markers(&plan, scene),
                Command::Episode(e) => {
                    if let Err(e) = self.episodes.publish(*e) {
                        self.log.error(format!("episode publish failed: {e}"));
                    }
                }
                Command::Log(level, text) => match level {
                    Level::Info => self.log.info(text),
                    Level::Warn => self.log.warn(text),
                    Level::Error => self.log.error(text),
                },
            }
        }
    }

    fn markers(&self, plan: &JointPlan, scene: &[Obstacle]) {
        let header = Header::new("odom", self.clock.stamp());
        let unit = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };
        let path = Marker {
            header: header.clone(),
            ns: "handover".into(),
            id: 0,
            r#type: Marker::LINE_STRIP,
            action: Marker::ADD,
            pose: Pose {
                orientation: unit,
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
            points: plan.hand.iter().map(convert::point).collect(),
            ..Default::default()
        };
        let goal = Marker {
            header: header.clone(),
            ns: "handover".into(),
            id: 1,
            r#type: Marker::SPHERE,
            action: Marker::ADD,
            pose: Pose {
                position: convert::point(&plan.goal_odom),
                orientation: unit,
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
        // the furniture the arm keeps clear of (arm.scene_file), translucent
        let furniture = scene.iter().enumerate().map(|(i, o)| {
            let [lo, hi] = o.shape.z_span();
            let (kind, center, yaw, size) = match &o.shape {
                Shape::Box {
                    center, size, yaw, ..
                } => (Marker::CUBE, center, *yaw, [size[0], size[1]]),
                Shape::Cylinder { center, radius, .. } => {
                    (Marker::CYLINDER, center, 0.0, [2.0 * radius, 2.0 * radius])
                }
            };
            Marker {
                header: header.clone(),
                ns: "scene".into(),
                id: i as i32,
                r#type: kind,
                action: Marker::ADD,
                pose: Pose {
                    position: Point {
                        x: center[0],
                        y: center[1],
                        z: 0.5 * (lo + hi),
                    },
                    orientation: Quaternion {
                        z: (0.5 * yaw).sin(),
                        w: (0.5 * yaw).cos(),
                        ..unit
                    },
                },
                scale: V3 {
                    x: size[0],
                    y: size[1],
                    z: hi - lo,
                },
                color: ColorRGBA {
                    r: 0.6,
                    g: 0.6,
                    b: 0.6,
                    a: 0.4,
                },
                text: o.name.clone(),
                ..Default::default()
            }
        });
        let _ = self.markers.publish(MarkerArray {
            markers: [path, goal.clone()].into_iter().chain(furniture).collect(),
        });
    }
}

/// Arm joints (ARM_JOINTS order) and the gripper of a joint state; an error for a
/// malformed message, `None` arm if it does not carry all arm joints.
fn joints_from(js: &JointState) -> Result<(Option<[f64; 5]>, Option<f64>), String> {
    if !js.position.is_empty() && js.position.len() != js.name.len() {
        return Err(format!(
            "joint state has {} names but {} positions",
            js.name.len(),
            js.position.len()
        ));
    }
    let mut arm = [0.0; 5];
    let mut complete = true;
    for (i, n) in ARM_JOINTS.iter().enumerate() {
        match js.position_of(n) {
            Some(v) if v.is_finite() => arm[i] = v,
            Some(v) => return Err(format!("{n} position is {v}")),
            None => complete = false,
        }
    }
    let gripper = js
        .position_of(hsr_handover::handover::task::GRIPPER_JOINT)
        .filter(|v| v.is_finite());
    Ok((complete.then_some(arm), gripper))
}

/// Plans are executed only from the `plan_source` node's writers, as the nodes announce
/// them on `ros_discovery_info` ([`crate::ros::writers`]); plans from other nodes are
/// ignored (said once per writer). A plan from a writer nobody has announced yet waits up
/// to [`PlanSource::ANNOUNCE_WAIT`] for the announcement (it normally comes with
/// discovery, long before the first plan).
pub struct PlanSource {
    /// Fully qualified node name; `None`: any node.
    want: Option<String>,
    owners: WriterOwners,
    waiting: Option<(f64, Gid, Box<HandoverPlan>)>,
    told: std::collections::HashSet<Gid>,
}

/// What to do with a plan.
#[derive(Debug, PartialEq)]
pub enum Verdict {
    Execute,
    /// Not from `plan_source`: the reason.
    Ignore(String),
    /// Its writer is not announced yet.
    Wait,
}

impl PlanSource {
    /// How long a plan from an unannounced writer waits for its announcement (s).
    pub const ANNOUNCE_WAIT: f64 = 1.0;

    /// `plan_source` resolved against `namespace` (`""`: any node).
    pub fn new(plan_source: &str, namespace: &str, owners: WriterOwners) -> PlanSource {
        let want = match plan_source.trim() {
            "" => None,
            s if s.starts_with('/') => Some(s.to_string()),
            s => Some(crate::ros::writers::fully_qualified(namespace, s)),
        };
        PlanSource {
            want,
            owners,
            waiting: None,
            told: Default::default(),
        }
    }

    /// The node plans are taken from (`None`: any).
    pub fn wanted(&self) -> Option<&str> {
        self.want.as_deref()
    }

    /// Whether a plan from `writer` is executed.
    pub fn judge(&self, writer: &Gid) -> Verdict {
        let Some(want) = &self.want else {
            return Verdict::Execute;
        };
        match self.owners.owner(writer) {
            Some(node) if &node == want => Verdict::Execute,
            Some(node) => Verdict::Ignore(format!(
                "plan from {node} ignored: plans are executed only from {want} (parameter plan_source)"
            )),
            None => Verdict::Wait,
        }
    }

    /// A plan arrived at `now`: the plan to execute now, if any; a warning goes to `warn`
    /// (once per writer).
    pub fn offer(
        &mut self,
        now: f64,
        writer: Gid,
        plan: HandoverPlan,
        warn: impl FnMut(String),
    ) -> Option<HandoverPlan> {
        match self.judge(&writer) {
            Verdict::Execute => {
                self.waiting = None;
                Some(plan)
            }
            Verdict::Ignore(why) => {
                self.tell(writer, why, warn);
                None
            }
            Verdict::Wait => {
                self.waiting = Some((now, writer, Box::new(plan)));
                None
            }
        }
    }

    /// The waiting plan, once its writer is announced as `plan_source` (or dropped, once
    /// announced as another node or after [`Self::ANNOUNCE_WAIT`]).
    pub fn poll(&mut self, now: f64, warn: impl FnMut(String)) -> Option<HandoverPlan> {
        let (since, writer, _) = self.waiting.as_ref()?;
        let (since, writer) = (*since, *writer);
        match self.judge(&writer) {
            Verdict::Execute => self.waiting.take().map(|(_, _, p)| *p),
            Verdict::Ignore(why) => {
                self.waiting = None;
                self.tell(writer, why, warn);
                None
            }
            Verdict::Wait if now - since > Self::ANNOUNCE_WAIT => {
                self.waiting = None;
                let want = self.want.clone().unwrap_or_default();
                self.tell(
                    writer,
                    format!(
                        "plan from writer {writer:?} ignored: no ROS node has announced it on ros_discovery_info within {} s (plans are executed only from {want}, parameter plan_source)",
                        Self::ANNOUNCE_WAIT
                    ),
                    warn,
                );
                None
            }
            Verdict::Wait => None,
        }
    }

    fn tell(&mut self, writer: Gid, why: String, mut warn: impl FnMut(String)) {
        if self.told.insert(writer) {
            warn(why);
        }
    }
}

/// The `dmp_executor` binary's `main`: [`crate::node_main`] with [`run`].
pub fn main() -> std::process::ExitCode {
    crate::node_main(NAME, run)
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let cfg = p
        .task_config()
        .map_err(|e| NodeError::Config(e.to_string()))?;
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
    let owners = WriterOwners::follow(node.discovery_info()?);
    let mut sources = PlanSource::new(&p.plan_source, node.namespace(), owners);
    let js_sub = node.subscription::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_sub =
        node.subscription::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let ctx_sub =
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let wrench_sub = node.subscription::<WrenchStamped>("wrist_wrench/raw", qos::sensor())?;
    let cancel_sub = node.subscription::<StringMsg>("/handover/cancel", qos::reliable(10))?;
    let scan_sub = node.subscription::<LaserScan>("/scan", qos::sensor())?;
    let scan_beams = usize::try_from(p.base.scan_beams).ok().filter(|b| *b > 0);
    let mut scan_refusals = std::collections::HashSet::new();
    let rating_sub = node.subscription::<HandoverRating>("/handover/ratings", qos::reliable(10))?;
    let desc_sub = node.subscription::<StringMsg>("/robot_description", qos::latched())?;
    let mapping = crate::ros::session::service_mapping(&p.service_mapping)
        .map_err(|e| NodeError::Config(format!("service_mapping: {e}")))?;
    let mut link = |controller: &str| -> Result<Link, NodeError> {
        if p.command_interface == "action" {
            Ok(Link::Action {
                client: Box::new(node.action_client::<FollowJointTrajectory>(
                    &format!("/{controller}/follow_joint_trajectory"),
                    mapping,
                )?),
                latest: None,
            })
        } else {
            Ok(Link::Topic(Box::new(node.publisher(
                &format!("/{controller}/joint_trajectory"),
                qos::reliable(10),
            )?)))
        }
    };
    let (arm, base, gripper) = (
        link("arm_trajectory_controller")?,
        link("omni_base_controller")?,
        link("gripper_controller")?,
    );
    let server = node.action_server::<ExecuteHandover>(&p.action_name, mapping)?;
    let (in_tx, mut action_in) = mpsc::channel::<ActionIn>(8);
    let (out_tx, out_rx) = mpsc::channel::<ActionOut>(64);
    tokio::spawn(serve_action(
        Arc::new(AsyncActionServer::new(server)),
        in_tx,
        out_rx,
        node.log.clone(),
    ));
    let mut io = Io {
        log: node.log.clone(),
        clock: node.clock(),
        arm,
        base,
        gripper,
        status: node.publisher("/handover/status", qos::reliable(10))?,
        markers: node.publisher("/handover/markers", qos::reliable(10))?,
        task: node.publisher("/handover/task", qos::latched())?,
        episodes: node.publisher("/handover/episodes", qos::history(qos::EPISODE_HISTORY))?,
        action: out_tx,
        running: String::new(),
    };
    let mut task = HandoverTask::new(cfg, kin);
    io.execute(
        vec![Command::Task {
            active: false,
            id: String::new(),
            fragility: 0.0,
            counter_present: false,
        }],
        &[],
    );
    io.log.info(format!(
        "hand-over action on {} ({} mode, {} interface): hand speed {:.2} m/s near the receiver, {:.2} m/s far{}",
        node.resolve(&p.action_name),
        p.command_mode,
        p.command_interface,
        p.speed.near,
        p.speed.far,
        if p.auto_start { "; auto_start: hand-overs start without a goal" } else { "" }
    ));
    match sources.wanted() {
        Some(n) => io
            .log
            .info(format!("executing plans from {n} only (plan_source)")),
        None => io
            .log
            .warn("plan_source is empty: executing plans from any node"),
    }
    let mut plans = pin!(plan_sub.async_stream());
    let mut states = pin!(js_sub.async_stream());
    let mut odoms = pin!(odom_sub.async_stream());
    let mut contexts = pin!(ctx_sub.async_stream());
    let mut wrenches = pin!(wrench_sub.async_stream());
    let mut scans = pin!(scan_sub.async_stream());
    let mut cancels = pin!(cancel_sub.async_stream());
    let mut ratings = pin!(rating_sub.async_stream());
    let mut descriptions = pin!(desc_sub.async_stream());
    let mut tick =
        tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / p.monitor_rate_hz));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut bad_state_reported = false;
    let mut live = node
        .live_params::<Params>()
        .ok_or_else(|| NodeError::Config("live parameters".into()))?;
    let mut pending: Option<Box<hsr_handover::handover::task::TaskConfig>> = None;
    loop {
        // Every event is handled at the time it arrives (`io.clock.now_secs()` in each
        // arm), not when the wait for it began.
        let cmds = tokio::select! {
            // a cancel is served first: it must stop the robot within one control period
            biased;
            Some(m) = cancels.next() => match m {
                Ok((c, _)) => task.handle(io.clock.now_secs(), Event::Cancel { id: String::new(), reason: c.data }),
                Err(e) => { io.log.warn(format!("undecodable cancel ignored: {e}")); vec![] }
            },
            Some(a) = action_in.recv() => match a {
                ActionIn::Goal { id, goal, reply } => {
                    let accept = !task.busy();
                    let _ = reply.send(accept);
                    if accept {
                        io.running = id.clone();
                        task.handle(io.clock.now_secs(), Event::Goal { id, goal })
                    } else {
                        vec![]
                    }
                }
                ActionIn::Cancel { id } => task.handle(io.clock.now_secs(), Event::Cancel { id, reason: "action cancel".into() }),
            },
            Some(m) = states.next() => match m {
                Ok((js, _)) => match joints_from(&js) {
                    Ok((Some(arm), gripper)) => {
                        bad_state_reported = false;
                        let stamp = convert::stamp_secs(&js.header.stamp);
                        task.handle(io.clock.now_secs(), Event::JointState { arm, gripper, stamp })
                    }
                    Ok((None, _)) => vec![],
                    Err(e) => { if !bad_state_reported { io.log.error(format!("joint state ignored: {e}")); bad_state_reported = true; } vec![] }
                },
                Err(e) => { io.log.warn(format!("undecodable joint state ignored: {e}")); vec![] }
            },
            Some(m) = odoms.next() => match m {
                Ok((o, _)) => {
                    let q = &o.pose.pose;
                    match convert::yaw_of(&q.orientation) {
                        Some(yaw) if q.position.x.is_finite() && q.position.y.is_finite() => task.handle(io.clock.now_secs(), Event::Odometry([q.position.x, q.position.y, yaw])),
                        _ => { io.log.warn("odometry with a non-finite pose ignored"); vec![] }
                    }
                }
                Err(e) => { io.log.warn(format!("undecodable odometry ignored: {e}")); vec![] }
            },
            Some(m) = wrenches.next() => match m {
                Ok((w, _)) => {
                    // the sensor's stamp: late, repeated and reordered readings are told apart
                    let stamp = convert::stamp_secs(&w.header.stamp);
                    task.handle(io.clock.now_secs(), Event::Wrench { force: convert::vector3(&w.wrench.force), stamp })
                }
                Err(e) => { io.log.warn(format!("undecodable wrist wrench ignored: {e}")); vec![] }
            },
            Some(m) = scans.next() => match m {
                Ok((s, _)) => match hsr_handover::perception::laser::Scan::read(&s, scan_beams) {
                    Ok(scan) => task.handle(io.clock.now_secs(), Event::Scan(scan)),
                    Err(e) => {
                        // (said once per kind of refusal: a broken driver sends it 20 times a second)
                        if scan_refusals.insert(std::mem::discriminant(&e)) {
                            io.log.error(format!("laser scan on /scan refused ({} beams, frame {:?}): {e}; the base does not move without a valid scan", s.ranges.len(), s.header.frame_id));
                        }
                        vec![]
                    }
                },
                Err(e) => { io.log.warn(format!("undecodable laser scan ignored: {e}")); vec![] }
            },
            Some(m) = plans.next() => match m {
                Ok((msg, info)) => match sources.offer(io.clock.now_secs(), info.publisher_gid(), msg, |w| io.log.warn(w)) {
                    Some(msg) => task.handle(io.clock.now_secs(), Event::Plan(&msg)),
                    None => vec![],
                },
                Err(e) => { io.log.warn(format!("undecodable plan ignored: {e}")); vec![] }
            },
            Some(m) = contexts.next() => match m {
                Ok((c, _)) => {
                    let posture = Posture::from_msg(c.posture).unwrap_or(Posture::Unknown);
                    let r = convert::vector(&c.receiver_position);
                    task.handle(io.clock.now_secs(), Event::Context { posture, position: r.iter().all(|v| v.is_finite()).then_some(r) })
                }
                Err(e) => { io.log.warn(format!("undecodable receiver context ignored: {e}")); vec![] }
            },
            Some(m) = ratings.next() => match m {
                Ok((r, _)) => task.handle(io.clock.now_secs(), Event::Rating { goal_id: r.goal_id, rating: r.rating }),
                Err(e) => { io.log.warn(format!("undecodable rating ignored: {e}")); vec![] }
            },
            Some(m) = descriptions.next() => match m {
                Ok((d, _)) if p.use_robot_description => match HsrKinematics::from_urdf_str(&d.data) {
                    Ok(k) => { io.log.info("robot model from /robot_description"); task.handle(io.clock.now_secs(), Event::Model(Box::new(k))) }
                    Err(e) => { io.log.error(format!("/robot_description ignored ({} bytes): {e}", d.data.len())); vec![] }
                },
                Ok(_) => vec![],
                Err(e) => { io.log.warn(format!("undecodable /robot_description ignored: {e}")); vec![] }
            },
            _ = tick.tick() => {
                let mut cmds = Vec::new();
                for (c, l) in [("arm", &mut io.arm), ("base", &mut io.base), ("gripper", &mut io.gripper)] {
                    if let Some(reason) = l.poll() {
                        cmds.extend(task.handle(io.clock.now_secs(), Event::ControllerFailed(format!("the {c} controller: {reason}"))));
                    }
                }
                if let Some(msg) = sources.poll(io.clock.now_secs(), |w| io.log.warn(w)) {
                    cmds.extend(task.handle(io.clock.now_secs(), Event::Plan(&msg)));
                }
                cmds.extend(task.handle(io.clock.now_secs(), Event::Tick));
                cmds
            },
            Ok(()) = live.changed() => {
                // checked by the parameter services exactly as at start-up
                match live.borrow_and_update().task_config() {
                    Ok(c) => {
                        if task.busy() {
                            io.log.info("parameter change accepted: it applies when the running hand-over ends");
                        }
                        pending = Some(Box::new(c));
                    }
                    Err(e) => io.log.error(format!("parameter change not applied: {e}")),
                }
                vec![]
            }
        };
        io.execute(cmds, &task.config().scene);
        if let Some(c) = pending.take() {
            match task.reconfigure(*c) {
                Ok(()) => io.log.info("new parameters in effect"),
                // a hand-over is running: it keeps the settings it started with
                Err(c) => pending = Some(c),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gid(b: u8) -> Gid {
        Gid::from([b; 16])
    }

    fn sources(plan_source: &str) -> (PlanSource, WriterOwners) {
        let owners = WriterOwners::default();
        owners.update(
            gid(1),
            [
                ("/handover_policy".to_string(), vec![gid(10)]),
                ("/intruder".to_string(), vec![gid(11)]),
            ],
        );
        (PlanSource::new(plan_source, "/", owners.clone()), owners)
    }

    #[test]
    fn only_the_plan_source_is_obeyed_and_each_other_writer_is_told_once() {
        let (mut s, _) = sources("handover_policy");
        assert_eq!(s.wanted(), Some("/handover_policy"));
        let mut warned = Vec::new();
        assert!(s
            .offer(0.0, gid(10), HandoverPlan::default(), |w| warned.push(w))
            .is_some());
        for t in [0.1, 0.2] {
            assert!(s
                .offer(t, gid(11), HandoverPlan::default(), |w| warned.push(w))
                .is_none());
        }
        assert_eq!(warned.len(), 1, "{warned:?}");
        assert!(
            warned[0].contains("/intruder") && warned[0].contains("plan_source"),
            "{}",
            warned[0]
        );
        // empty: anyone
        let (mut any, _) = sources("");
        assert!(any
            .offer(0.0, gid(11), HandoverPlan::default(), |_| {})
            .is_some());
        // relative names resolve against the executor's namespace
        let ns = PlanSource::new("handover_policy", "/robot", WriterOwners::default());
        assert_eq!(ns.wanted(), Some("/robot/handover_policy"));
        assert_eq!(
            PlanSource::new("/a/b", "/robot", WriterOwners::default()).wanted(),
            Some("/a/b")
        );
    }

    #[test]
    fn a_plan_from_an_unannounced_writer_waits_for_its_announcement_then_gives_up() {
        let (mut s, owners) = sources("/handover_policy");
        let mut warned = Vec::new();
        assert!(s
            .offer(0.0, gid(20), HandoverPlan::default(), |w| warned.push(w))
            .is_none());
        assert!(s.poll(0.5, |w| warned.push(w)).is_none());
        // announced as the policy: executed now
        owners.update(gid(2), [("/handover_policy".to_string(), vec![gid(20)])]);
        assert!(s.poll(0.6, |w| warned.push(w)).is_some());
        assert!(s.poll(0.7, |w| warned.push(w)).is_none(), "once");
        // never announced: dropped after the wait, with the reason
        assert!(s
            .offer(1.0, gid(30), HandoverPlan::default(), |w| warned.push(w))
            .is_none());
        assert!(s.poll(1.9, |w| warned.push(w)).is_none());
        assert!(warned.is_empty());
        assert!(s.poll(2.1, |w| warned.push(w)).is_none());
        assert_eq!(warned.len(), 1);
        assert!(
            warned[0].contains("no ROS node has announced"),
            "{}",
            warned[0]
        );
        assert!(s.poll(5.0, |w| warned.push(w)).is_none());
    }
}
