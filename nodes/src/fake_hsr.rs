//! `fake_hsr`: a kinematic stand-in for the HSR-B.
//!
//! Subscribes (reliable) to the controllers' command topics
//! `/arm_trajectory_controller/joint_trajectory`, `/head_trajectory_controller/joint_trajectory`,
//! `/gripper_controller/joint_trajectory` and `/omni_base_controller/joint_trajectory`
//! (`trajectory_msgs/msg/JointTrajectory`, joint_trajectory_controller semantics, see
//! `hsr_handover::robot::controller`), and publishes `/joint_states` (`sensor_msgs/msg/JointState`,
//! 100 Hz), `/omni_base_controller/wheel_odom` (`nav_msgs/msg/Odometry`), each controller's
//! `state` (`control_msgs/msg/JointTrajectoryControllerState`) and `/robot_description`
//! (`std_msgs/msg/String`, transient-local), and, as the HSR's robot_state_publisher and
//! base driver do, `/tf_static` (the URDF's fixed joints) and `/tf` (`odom →
//! base_footprint` and every moving joint, `tf2_msgs/msg/TFMessage`, at `tf_rate_hz`), so
//! Foxglove or RViz draws the robot, and `/scan` (`sensor_msgs/msg/LaserScan`, sensor QoS, at
//! `scan_rate_hz`): the base laser ray-cast in the `world_file`'s boxes and cylinders with its
//! real angles and beam count. Joints never leave their URDF position limits
//! and move no faster than their velocity limits.
//!
//! Each controller also serves `/<controller>/follow_joint_trajectory`
//! (`control_msgs/action/FollowJointTrajectory`): goals are validated like topic commands
//! (rejected with the reason logged), publish feedback (desired, actual, error at the
//! `state_rate_hz`), preempt each other and topic commands, succeed when
//! the joints are within 0.01 of the end, abort with GOAL_TOLERANCE_VIOLATED 1 s after
//! otherwise, and a cancel holds position.
//!
//! Realism (parameters): command latency, first-order tracking lag, Gaussian joint-state
//! noise, and `/joint_states` messages dropped, delayed (so also reordered) and doubled, so
//! tests can exercise an executor's monitoring. With `use_sim_time`, a `/clock` that jumps
//! (back, or ahead by more than 1 s between two ticks) moves nothing: the controllers and
//! joints go on by one step over it (ros2_control's JTC would head for where the trajectory
//! is at the new time).
//!
//! The loop closes around a hand-over (`hsr_handover::robot::fake_hsr`): the gripper holds
//! an object (`object.mass`), `wrist_wrench/raw` (`geometry_msgs/msg/WrenchStamped`, frame
//! `wrist_ft_sensor_frame`, at `rate_hz`) carries its weight in the sensor frame, its
//! inertial force, a bias and noise, and a simulated receiver — at `receiver.position`, or
//! the nearest person of `/person_detections_3d` — grasps and pulls once the object is
//! presented within reach (`receiver.behaviour`: takes, never_pulls, grabs_early, bumps).
//! The object goes to the receiver when the gripper opens while they hold it and falls
//! when nobody does; `/fake_hsr/object_state` (`std_msgs/msg/String`, transient-local) says
//! which (`in_gripper`, `held_by_both`, `taken`, `fell`, `empty`). Closing the empty gripper
//! loads the next object.

use std::{collections::BTreeMap, pin::pin};

use futures::StreamExt;
use hsr_handover::{
    handover::task::{CLOCK_JUMP, CLOCK_JUMP_AHEAD},
    motion::{kinematics::SENSOR_FRAME, poses::NamedPose},
    robot::{
        fake_hsr::{
            default_pose, named_pose, Controller, FakeHsr, FakeHsrSettings, WorldEvent, ARM, BASE,
            CONTROLLERS,
        },
        joints::{Delayed, Sensor, SensorFaults},
        object::{ObjectSettings, ObjectState},
        population::Population,
        receiver::ReceiverSettings,
        state_publisher::{FrameTransform, StatePublisher},
        world::World,
        wrist::WristSettings,
    },
};
use hsr_handover_msgs::{
    control_msgs::{
        FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
        FollowJointTrajectoryResult, JointTrajectoryControllerState,
    },
    geometry_msgs::{
        Point, Pose, PoseWithCovariance, Twist, TwistWithCovariance, Vector3 as V3, Wrench,
        WrenchStamped,
    },
    nav_msgs::Odometry,
    sensor_msgs::{JointState, LaserScan},
    std_msgs::{Header, String as StringMsg},
    tf2_msgs::TFMessage,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
    vision_msgs::Detection3DArray,
};
use ros2_client::action::{AsyncActionServer, GoalEndStatus, GoalId};
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, oneshot};

use crate::{
    convert,
    ros::{qos, DdsOptions, Logger, RosArgs, RosNode},
    NodeError,
};

/// A trajectory on its way to a controller (through the command latency).
struct Command {
    controller: usize,
    trajectory: JointTrajectory,
    /// Set for `follow_joint_trajectory` goals: told how the goal ended.
    done: Option<oneshot::Sender<GoalDone>>,
}

/// How an action goal ended.
struct GoalDone {
    status: GoalEndStatus,
    result: FollowJointTrajectoryResult,
}

/// The goal a controller is executing.
struct ActiveGoal {
    done: oneshot::Sender<GoalDone>,
    #[allow(dead_code)]
    generation: u64,
    /// When the trajectory's time ran out (the goal tolerance is then checked).
    ended_at: Option<f64>,
}

impl ActiveGoal {
    fn finish(self, status: GoalEndStatus, error_code: i32, error_string: &str) {
        let _ = self.done.send(GoalDone {
            status,
            result: FollowJointTrajectoryResult {
                error_code,
                error_string: error_string.to_string(),
            },
        });
    }
}

/// From an action server task to the control loop.
enum ActionRequest {
    /// A new goal: the loop validates it and replies with the receiver of its end.
    Goal {
        controller: usize,
        trajectory: JointTrajectory,
        reply: oneshot::Sender<Result<oneshot::Receiver<GoalDone>, String>>,
    },
    /// Cancel the controller's goal: it holds position.
    Cancel { controller: usize },
}

type FjtServer = AsyncActionServer<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;

/// Serves one controller's `follow_joint_trajectory` action: goals are validated by the
/// control loop (rejected with the reason logged, as joint_trajectory_controller does),
/// accepted ones end when their trajectory has been executed, is preempted or cancelled.
async fn serve_actions(
    server: std::sync::Arc<FjtServer>,
    controller: usize,
    tx: mpsc::Sender<ActionRequest>,
    feedback: tokio::sync::watch::Receiver<FollowJointTrajectoryFeedback>,
    log: Logger,
) {
    loop {
        tokio::select! {
            h = server.receive_new_goal() => {
                let Ok(h) = h else { continue };
                let Some(goal) = server.get_new_goal(h.clone()) else { continue };
                let (reply, answer) = oneshot::channel();
                if tx.send(ActionRequest::Goal { controller, trajectory: goal.trajectory, reply }).await.is_err() {
                    return;
                }
                match answer.await {
                    Ok(Ok(done)) => {
                        let Ok(accepted) = server.accept_goal(h).await else { continue };
                        let Ok(executing) = server.start_executing_goal(accepted).await else { continue };
                        let s = server.clone();
                        let mut fb = feedback.clone();
                        tokio::spawn(async move {
                            let stopped = || GoalDone {
                                status: GoalEndStatus::Aborted,
                                result: FollowJointTrajectoryResult { error_code: FollowJointTrajectoryResult::INVALID_GOAL, error_string: "controller stopped".into() },
                            };
                            // feedback (desired, actual, error) while the goal runs
                            let mut done = done;
                            fb.mark_unchanged();
                            let d = loop {
                                tokio::select! {
                                    d = &mut done => break d.unwrap_or_else(|_| stopped()),
                                    ch = fb.changed() => {
                                        if ch.is_err() {
                                            break stopped();
                                        }
                                        let f = fb.borrow_and_update().clone();
                                        let _ = s.publish_feedback(executing.clone(), f).await;
                                    }
                                }
                            };
                            // The client may never ask for the result (a preempting client
                            // follows only its latest goal): give up after a while, soon for
                            // a preempted goal, so waiting goals do not pile up.
                            let wait = if d.status == GoalEndStatus::Canceled { 1.0 } else { 10.0 };
                            let _ = tokio::time::timeout(std::time::Duration::from_secs_f64(wait), s.send_result_response(executing, d.status, d.result)).await;
                        });
                    }
                    Ok(Err(reason)) => {
                        log.debug(format!("goal rejected: {reason}"));
                        let _ = server.reject_goal(h).await;
                    }
                    Err(_) => return,
                }
            }
            c = server.receive_cancel_request() => {
                let Ok(c) = c else { continue };
                let ids: Vec<GoalId> = c.goals().collect();
                let _ = server.respond_to_cancel_requests(&c, ids.iter().copied()).await;
                if !ids.is_empty() && tx.send(ActionRequest::Cancel { controller }).await.is_err() {
                    return;
                }
            }
        }
    }
}

pub const NAME: &str = "fake_hsr";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "fake_hsr";

/// The held object.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectParams {
    /// Mass (kg).
    pub mass: f64,
    /// The gripper holds one at the start.
    pub in_gripper: bool,
    /// It leaves the gripper above this aperture of hand_motor_joint (rad).
    pub release_aperture: f64,
}

/// The wrist force/torque sensor.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WristParams {
    /// Bias in the sensor frame (N).
    pub bias: Vec<f64>,
    /// Noise per axis (N).
    pub noise: f64,
}

/// The simulated receiver.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReceiverParams {
    /// takes, never_pulls, grabs_early or bumps.
    pub behaviour: String,
    /// Where they stand in odom (x, y; m); empty = the nearest person of `detections_topic`.
    pub position: Vec<f64>,
    /// The 3-D person detections (robot frame at the start = odom) that place them.
    pub detections_topic: String,
    /// Horizontal reach (m); `grabs_early` leans out to `early_reach`.
    pub reach: f64,
    pub early_reach: f64,
    /// From presented to the grasp (s).
    pub reaction_time: f64,
    /// The pull: final force (N), rise time (s).
    pub pull_force: f64,
    pub pull_rise: f64,
    /// The bump of `bumps`: peak force (N), duration (s).
    pub bump_force: f64,
    pub bump_duration: f64,
    /// A population file (params/receivers/*.yaml): the receiver is its member `name` (empty
    /// = the first), with their preferred point, reach time and the distance beyond which
    /// they do not take the object; empty = no preference (they take whatever is presented
    /// within reach after `reaction_time`).
    pub receivers_file: String,
    pub name: String,
}

impl Default for ObjectParams {
    fn default() -> Self {
        let o = ObjectSettings::default();
        ObjectParams {
            mass: o.mass,
            in_gripper: true,
            release_aperture: o.release_aperture,
        }
    }
}

impl Default for WristParams {
    fn default() -> Self {
        let w = WristSettings::default();
        WristParams {
            bias: w.bias.as_slice().to_vec(),
            noise: w.noise,
        }
    }
}

impl Default for ReceiverParams {
    fn default() -> Self {
        let r = ReceiverSettings::default();
        ReceiverParams {
            behaviour: "takes".into(),
            position: vec![],
            detections_topic: "/person_detections_3d".into(),
            reach: r.reach,
            early_reach: r.early_reach,
            reaction_time: r.reaction_time,
            pull_force: r.pull_force,
            pull_rise: r.pull_rise,
            bump_force: r.bump_force,
            bump_duration: r.bump_duration,
            receivers_file: String::new(),
            name: String::new(),
        }
    }
}

/// Where the fake HSR starts: a named pose, or every joint given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum InitialPose {
    /// `carry`, `go` or `neutral` ([`NamedPose`]).
    Named(String),
    /// Joint name → position; joints not named keep the carry pose's.
    Joints(BTreeMap<String, f64>),
}

/// Parameters (`params/fake_hsr.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// `/joint_states` and `wrist_wrench/raw` rate (Hz).
    pub rate_hz: f64,
    /// Controller `state` topics rate (Hz).
    pub state_rate_hz: f64,
    /// `/tf` rate (Hz; at most `rate_hz`); 0 = publish neither `/tf` nor `/tf_static` (a
    /// robot_state_publisher runs beside the fake HSR).
    pub tf_rate_hz: f64,
    /// Start pose: a name (`carry`, or hsrb_interface's `go` and `neutral`) or joint name →
    /// position (m or rad; base: odom_x, odom_y, odom_t).
    pub initial_pose: InitialPose,
    /// URDF to take limits from; empty = the embedded `urdf/hsrb.urdf`.
    pub urdf_file: String,
    /// World file (boxes and cylinders in `odom`, `hsr_handover::robot::world`); empty = an
    /// empty room.
    pub world_file: String,
    /// `/scan` rate (Hz; the base laser ray-cast in the world, 721 beams over ±2.1 rad);
    /// 0 = no `/scan`.
    pub scan_rate_hz: f64,
    /// First-order tracking lag of every joint (s); 0 = ideal tracking.
    pub tracking_lag: f64,
    /// Base velocity limits for odom_x, odom_y (m/s) and odom_t (rad/s).
    pub base_max_velocity: Vec<f64>,
    /// Delay between a trajectory's arrival and the controller acting on it (s).
    pub command_latency: f64,
    /// Standard deviation of the Gaussian noise on the published joint positions (m or rad).
    pub joint_state_noise: f64,
    /// Share of `/joint_states` messages that are dropped, in [0, 1].
    pub joint_state_drop_rate: f64,
    /// Each `/joint_states` message is published late by a uniform share of this (s; so
    /// they also arrive out of order), in [0, 1].
    pub joint_state_delay: f64,
    /// Share of `/joint_states` messages published twice, in [0, 1].
    pub joint_state_duplicate_rate: f64,
    /// Seed of the noise and drop generators (runs are reproducible).
    pub noise_seed: i64,
    /// DDS mapping of the `follow_joint_trajectory` action services: `enhanced`
    /// (rmw_fastrtps), `cyclone` (rmw_cyclonedds) or `basic`.
    pub service_mapping: String,
    pub object: ObjectParams,
    pub wrist: WristParams,
    pub receiver: ReceiverParams,
    /// `SCHED_FIFO` priority of the node's process (1..=99; 0 = the normal scheduler), read at
    /// start-up; see the nodes' `ros::realtime`.
    pub thread_priority: i64,
}

impl Params {
    /// The `/joint_states` link's imperfections.
    pub fn sensor_faults(&self) -> SensorFaults {
        SensorFaults {
            noise_std: self.joint_state_noise,
            drop_rate: self.joint_state_drop_rate,
            max_delay: self.joint_state_delay,
            duplicate_rate: self.joint_state_duplicate_rate,
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            thread_priority: 0,
            rate_hz: 100.0,
            state_rate_hz: 20.0,
            tf_rate_hz: 50.0,
            initial_pose: InitialPose::Joints(default_pose()),
            urdf_file: String::new(),
            world_file: String::new(),
            scan_rate_hz: 20.0,
            tracking_lag: 0.0,
            base_max_velocity: vec![0.2, 0.2, 0.5],
            command_latency: 0.0,
            joint_state_noise: 0.0,
            joint_state_drop_rate: 0.0,
            joint_state_delay: 0.0,
            joint_state_duplicate_rate: 0.0,
            noise_seed: 1,
            service_mapping: "enhanced".into(),
            object: ObjectParams::default(),
            wrist: WristParams::default(),
            receiver: ReceiverParams::default(),
        }
    }
}

impl crate::ros::NodeParams for Params {
    fn thread_priority(&self) -> i64 {
        self.thread_priority
    }
    const FILE: &'static str = include_str!("../../params/fake_hsr.yaml");
    const LIVE: &'static [&'static str] = &[
        "rate_hz",
        "state_rate_hz",
        "joint_state_noise",
        "joint_state_drop_rate",
        "joint_state_delay",
        "joint_state_duplicate_rate",
    ];
    fn check(&self) -> Result<(), String> {
        crate::ros::session::service_mapping(&self.service_mapping)
            .map_err(|e| format!("service_mapping: {e}"))?;
        self.world().map(|_| ()).map_err(|e| match e {
            NodeError::Config(m) => m,
            other => other.to_string(),
        })
    }
    fn range(name: &str) -> Option<(f64, f64)> {
        match name {
            "rate_hz" => Some((1.0, 1000.0)),
            "state_rate_hz" => Some((0.1, 1000.0)),
            "tf_rate_hz" => Some((0.0, 1000.0)),
            "joint_state_drop_rate" | "joint_state_duplicate_rate" | "joint_state_delay" => {
                Some((0.0, 1.0))
            }
            "joint_state_noise" => Some((0.0, 0.1)),
            _ => None,
        }
    }
}

impl Params {
    /// The world's settings, validated.
    fn world(&self) -> Result<FakeHsrSettings, NodeError> {
        let bad = |m: String| Err(NodeError::Config(m));
        if !(self.rate_hz > 0.0 && self.rate_hz <= 1000.0) || !(self.state_rate_hz > 0.0) {
            return bad("rate_hz must be in (0, 1000] and state_rate_hz > 0".into());
        }
        if !(self.scan_rate_hz >= 0.0 && self.scan_rate_hz <= self.rate_hz) {
            return bad(format!(
                "scan_rate_hz must be in [0, rate_hz = {}] (0: no /scan)",
                self.rate_hz
            ));
        }
        if !(self.tf_rate_hz >= 0.0 && self.tf_rate_hz <= self.rate_hz) {
            return bad(format!(
                "tf_rate_hz must be in [0, rate_hz = {}] (0: no /tf)",
                self.rate_hz
            ));
        }
        if !(self.command_latency >= 0.0 && self.command_latency <= 10.0)
            || !(self.joint_state_noise >= 0.0 && self.joint_state_noise.is_finite())
            || !(0.0..=1.0).contains(&self.joint_state_drop_rate)
            || !(0.0..=1.0).contains(&self.joint_state_delay)
            || !(0.0..=1.0).contains(&self.joint_state_duplicate_rate)
            || !(self.tracking_lag >= 0.0 && self.tracking_lag.is_finite())
        {
            return bad("command_latency must be in [0, 10] s, joint_state_noise and tracking_lag >= 0, joint_state_drop_rate, joint_state_delay and joint_state_duplicate_rate in [0, 1]".into());
        }
        let base = match <[f64; 3]>::try_from(self.base_max_velocity.as_slice()) {
            Ok(b) if b.iter().all(|v| *v > 0.0 && v.is_finite()) => b,
            _ => return bad("base_max_velocity needs 3 positive numbers".into()),
        };
        let bias = match <[f64; 3]>::try_from(self.wrist.bias.as_slice()) {
            Ok(b) if b.iter().all(|v| v.is_finite()) => b,
            _ => return bad("wrist.bias needs 3 finite numbers".into()),
        };
        if !(self.wrist.noise >= 0.0 && self.wrist.noise.is_finite()) {
            return bad("wrist.noise must be >= 0".into());
        }
        if !(self.object.mass >= 0.0 && self.object.mass.is_finite()) {
            return bad("object.mass must be >= 0 kg".into());
        }
        let r = &self.receiver;
        if !r.position.is_empty()
            && (r.position.len() != 2 || r.position.iter().any(|v| !v.is_finite()))
        {
            return bad("receiver.position is empty (from the detections) or x, y".into());
        }
        let behaviour = r.behaviour.parse().map_err(NodeError::Config)?;
        for (n, v) in [
            ("receiver.reach", r.reach),
            ("receiver.early_reach", r.early_reach),
            ("receiver.pull_rise", r.pull_rise),
            ("receiver.bump_duration", r.bump_duration),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(format!("{n} must be positive"));
            }
        }
        for (n, v) in [
            ("receiver.reaction_time", r.reaction_time),
            ("receiver.pull_force", r.pull_force),
            ("receiver.bump_force", r.bump_force),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(format!("{n} must be >= 0"));
            }
        }
        let person = if r.receivers_file.is_empty() {
            None
        } else {
            let population = Population::load(std::path::Path::new(&r.receivers_file))
                .map_err(|e| NodeError::Config(format!("receiver.receivers_file: {e}")))?;
            let found = if r.name.is_empty() {
                population.receivers.first()
            } else {
                population.receivers.iter().find(|m| m.name == r.name)
            };
            match found {
                Some(m) => Some(m.clone()),
                None => {
                    let names: Vec<&str> = population
                        .receivers
                        .iter()
                        .map(|m| m.name.as_str())
                        .collect();
                    return bad(format!(
                        "receiver.name {:?} is not in {} (it has {names:?})",
                        r.name, r.receivers_file
                    ));
                }
            }
        };
        let initial_pose = match &self.initial_pose {
            InitialPose::Joints(j) => j.clone(),
            InitialPose::Named(name) => named_pose(
                name.parse::<NamedPose>()
                    .map_err(|e| NodeError::Config(format!("initial_pose: {e}")))?,
            ),
        };
        Ok(FakeHsrSettings {
            initial_pose,
            tracking_lag: self.tracking_lag,
            base_max_velocity: base,
            object: ObjectSettings {
                mass: self.object.mass,
                release_aperture: self.object.release_aperture,
                ..ObjectSettings::default()
            },
            object_in_gripper: self.object.in_gripper,
            receiver: ReceiverSettings {
                behaviour,
                reach: r.reach,
                early_reach: r.early_reach,
                reaction_time: r.reaction_time,
                pull_force: r.pull_force,
                pull_rise: r.pull_rise,
                bump_force: r.bump_force,
                bump_duration: r.bump_duration,
                ..ReceiverSettings::default()
            },
            person,
            wrist: WristSettings {
                bias: nalgebra::Vector3::from(bias),
                noise: self.wrist.noise,
            },
            seed: self.noise_seed as u64,
        })
    }
}

/// The nearest person of a 3-D detection array (world frame = the robot's at the start).
fn nearest_person(d: &Detection3DArray) -> Option<nalgebra::Vector3<f64>> {
    d.detections
        .iter()
        .filter(|x| x.results.iter().any(|h| h.hypothesis.class_id == "person"))
        .map(|x| convert::vector(&x.bbox.center.position))
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .min_by(|a, b| a.xy().norm().total_cmp(&b.xy().norm()))
}

/// The `fake_hsr` binary's `main`: [`crate::node_main`] with [`run`].
pub fn main() -> std::process::ExitCode {
    crate::node_main(NAME, run)
}

/// Runs the node until the task is dropped.
pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let settings = p.world()?;
    let urdf_text = if p.urdf_file.is_empty() {
        hsr_handover::motion::kinematics::DEFAULT_URDF.to_string()
    } else {
        std::fs::read_to_string(&p.urdf_file)
            .map_err(|e| NodeError::Config(format!("cannot read urdf_file {}: {e}", p.urdf_file)))?
    };
    let mut world =
        FakeHsr::new(&urdf_text, &settings).map_err(|e| NodeError::Config(e.to_string()))?;
    if let [x, y] = p.receiver.position[..] {
        world
            .receiver
            .set_position(Some(nalgebra::Vector3::new(x, y, 0.0)));
    }

    let js_pub = node.publisher::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_pub =
        node.publisher::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let desc_pub = node.publisher::<StringMsg>("/robot_description", qos::latched())?;
    let wrench_pub = node.publisher::<WrenchStamped>("wrist_wrench/raw", qos::sensor())?;
    let object_pub = node.publisher::<StringMsg>("/fake_hsr/object_state", qos::latched())?;
    // the base laser in the world (sensor QoS, as the HSR's driver publishes it)
    let mut room = if p.world_file.is_empty() {
        World::default()
    } else {
        World::load(std::path::Path::new(&p.world_file)).map_err(NodeError::Config)?
    };
    node.log.info(format!(
        "world: {} obstacle(s){}{}",
        room.obstacles.len(),
        if p.world_file.is_empty() {
            String::new()
        } else {
            format!(" from {}", p.world_file)
        },
        if p.scan_rate_hz > 0.0 {
            format!("; /scan at {} Hz", p.scan_rate_hz)
        } else {
            "; no /scan".into()
        }
    ));
    let scan_pub = if p.scan_rate_hz > 0.0 {
        Some(node.publisher::<LaserScan>("/scan", qos::sensor())?)
    } else {
        None
    };
    // every contact between the robot and the world, as it begins (and in the log)
    let contact_pub = node.publisher::<StringMsg>("/fake_hsr/contacts", qos::reliable(10))?;
    let mut touching: Option<String> = None;
    let mut arm_touching: Option<String> = None;
    // tf2's broadcaster QoS: reliable, volatile, keep-last 100; static: transient-local
    let tf = if p.tf_rate_hz > 0.0 {
        let tree = StatePublisher::from_urdf_str(&urdf_text)
            .map_err(|e| NodeError::Config(format!("the URDF as a /tf tree: {e}")))?;
        let tf_pub = node.publisher::<TFMessage>("/tf", qos::reliable(100))?;
        let static_pub = node.publisher::<TFMessage>("/tf_static", qos::latched())?;
        Some((tree, tf_pub, static_pub))
    } else {
        None
    };
    let detections = if p.receiver.detections_topic.is_empty() || !p.receiver.position.is_empty() {
        None
    } else {
        Some(node.subscription::<Detection3DArray>(&p.receiver.detections_topic, qos::sensor())?)
    };
    let mut state_pubs = Vec::new();
    let mut subs = Vec::new();
    let mapping = crate::ros::session::service_mapping(&p.service_mapping)
        .map_err(|e| NodeError::Config(format!("service_mapping: {e}")))?;
    let (action_tx, mut action_rx) = tokio::sync::mpsc::channel::<ActionRequest>(16);
    let mut feedback_txs = Vec::new();
    for (i, (name, _)) in CONTROLLERS.iter().enumerate() {
        let server = node.action_server::<FollowJointTrajectory>(
            &format!("/{name}/follow_joint_trajectory"),
            mapping,
        )?;
        let (fb_tx, fb_rx) = tokio::sync::watch::channel(FollowJointTrajectoryFeedback::default());
        feedback_txs.push(fb_tx);
        tokio::spawn(serve_actions(
            std::sync::Arc::new(AsyncActionServer::new(server)),
            i,
            action_tx.clone(),
            fb_rx,
            node.log.clone(),
        ));
    }
    drop(action_tx);
    let mut goals: Vec<Option<ActiveGoal>> = (0..CONTROLLERS.len()).map(|_| None).collect();
    let mut generation = [0_u64; CONTROLLERS.len()];
    for (name, _) in CONTROLLERS {
        state_pubs.push(node.publisher::<JointTrajectoryControllerState>(
            &format!("/{name}/state"),
            qos::reliable(10),
        )?);
        subs.push(node.subscription::<JointTrajectory>(
            &format!("/{name}/joint_trajectory"),
            qos::reliable(10),
        )?);
    }
    if let Err(e) = desc_pub.publish(StringMsg { data: urdf_text }) {
        node.log
            .warn(format!("could not publish /robot_description: {e}"));
    }
    let publish_object = |state: ObjectState| {
        let _ = object_pub.publish(StringMsg {
            data: state.name().to_string(),
        });
    };
    publish_object(world.object.state());
    if let Some((tree, _, static_pub)) = &tf {
        let stamp = node.clock().stamp();
        let transforms = tree
            .fixed()
            .iter()
            .map(|e| convert::transform_stamped(e, stamp))
            .collect();
        if let Err(e) = static_pub.publish(TFMessage { transforms }) {
            node.log.warn(format!("could not publish /tf_static: {e}"));
        }
    }
    node.log.info(format!(
        "fake HSR up: {} Hz joint states and wrist wrench, controllers {:?}, object {:.2} kg {}, receiver {}",
        p.rate_hz,
        CONTROLLERS.iter().map(|c| c.0).collect::<Vec<_>>(),
        p.object.mass,
        world.object.state().name(),
        p.receiver.behaviour
    ));
    if let Some(m) = &settings.person {
        node.log.info(format!(
            "the receiver is {} of {} ({}, {:.2} m tall, likes the object {:.2} m toward the robot, {:.2} m to their left, {:.2} m high; not taken beyond {:.2} m from there)",
            m.name, p.receiver.receivers_file, m.posture, m.height, m.preferred.toward_robot,
            m.preferred.sideways, m.preferred.height, m.max_distance
        ));
    }

    // One merged stream of (controller index, message) so the loop can select on it.
    let streams = subs
        .iter()
        .enumerate()
        .map(|(i, s)| s.async_stream().map(move |m| (i, m)).boxed());
    let mut commands = pin!(futures::stream::select_all(streams));
    let mut people = match &detections {
        Some(s) => s.async_stream().boxed(),
        None => futures::stream::pending().boxed(),
    };
    let clock = node.clock();
    // the controllers' period, on the node's clock (simulated time with use_sim_time)
    let ticker = |rate_hz: f64| clock.ticker(std::time::Duration::from_secs_f64(1.0 / rate_hz));
    let mut tick = ticker(p.rate_hz);
    let mut state_every = (p.rate_hz / p.state_rate_hz).round().max(1.0) as u64;
    let mut tf_every = (p.rate_hz / p.tf_rate_hz.max(1e-3)).round().max(1.0) as u64;
    let mut scan_every = (p.rate_hz / p.scan_rate_hz.max(1e-3)).round().max(1.0) as u64;
    let mut live = node
        .live_params::<Params>()
        .ok_or_else(|| NodeError::Config("live parameters".into()))?;
    let now_secs = || clock.now_secs();
    let mut last = now_secs();
    let mut last_step = 1.0 / p.rate_hz;
    let mut ticks: u64 = 0;
    let mut inbox: Delayed<Command> = Delayed::new(p.command_latency);
    let mut sensor: Sensor<JointState> = Sensor::new(p.sensor_faults(), p.noise_seed as u64);
    loop {
        tokio::select! {
            _ = tick.tick() => {
                // The joints are stepped to this instant, and every message of this tick
                // carries it as its stamp (as a driver stamps the encoder reading), not
                // the later time it is published at: a delay between the two (a busy
                // machine) would otherwise show as a velocity spike to anyone
                // differentiating the joint states.
                let stamp = clock.stamp();
                let now = stamp.to_secs_f64();
                // Ticks come at rate_hz, so a gap outside these bounds is the clock
                // jumping (`use_sim_time`): no time the robot moved for. Controllers and
                // joints go on by one step over it (JTC would head for where the
                // trajectory is at the new time).
                let gap = now - last;
                let dt = if (-CLOCK_JUMP..=CLOCK_JUMP_AHEAD).contains(&gap) {
                    if gap > 0.0 {
                        last_step = gap;
                    }
                    gap.clamp(0.0, 0.1)
                } else {
                    for c in world.controllers.iter_mut() {
                        c.follower.shift(gap - last_step);
                    }
                    last_step
                };
                last = now;
                // Commands whose latency has passed reach their controller now.
                while let Some((due, cmd)) = inbox.pop_due(now) {
                    let (i, msg) = (cmd.controller, cmd.trajectory);
                    let name = world.controllers[i].name;
                    match world.validate(i, &msg.joint_names, convert::waypoints(&msg), convert::stamp_secs(&msg.header.stamp)) {
                        Ok(t) => {
                            node.log.debug(format!("{name}: accepted a trajectory of {} points for {:?}", msg.points.len(), msg.joint_names));
                            world.accept(i, t, due);
                            // a new trajectory (topic or action) preempts the running goal
                            generation[i] += 1;
                            if let Some(g) = goals[i].take() {
                                g.finish(GoalEndStatus::Canceled, 0, "preempted by a new trajectory");
                            }
                            if let Some(done) = cmd.done {
                                goals[i] = Some(ActiveGoal { done, generation: generation[i], ended_at: None });
                            }
                        }
                        Err(e) => {
                            node.log.error(format!("{name}: trajectory rejected, robot holds: {e}"));
                            if let Some(done) = cmd.done {
                                let _ = done.send(GoalDone { status: GoalEndStatus::Aborted, result: FollowJointTrajectoryResult { error_code: FollowJointTrajectoryResult::INVALID_GOAL, error_string: e.to_string() } });
                            }
                        }
                    }
                }
                // action goals end when their trajectory has been executed (joints within
                // 1 cm / 0.01 rad of the end within 1 s) or fail
                for (i, c) in world.controllers.iter().enumerate() {
                    let Some(g) = goals[i].as_mut() else { continue };
                    if c.follower.is_moving() {
                        continue;
                    }
                    let ended = *g.ended_at.get_or_insert(now);
                    let err = c.follower.reference().iter().zip(c.joints.positions()).map(|(r, m)| (r - m).abs()).fold(0.0, f64::max);
                    if err <= 0.01 {
                        if let Some(g) = goals[i].take() { g.finish(GoalEndStatus::Succeeded, FollowJointTrajectoryResult::SUCCESSFUL, ""); }
                    } else if now - ended > 1.0 {
                        if let Some(g) = goals[i].take() { g.finish(GoalEndStatus::Aborted, FollowJointTrajectoryResult::GOAL_TOLERANCE_VIOLATED, &format!("a joint is {err:.3} from the goal 1 s after the trajectory ended")); }
                    }
                }
                for e in world.step(now, dt) {
                    let WorldEvent::Object(s) = e;
                    match s {
                        ObjectState::Fell => node.log.error("the object fell: the gripper opened while nobody held it"),
                        ObjectState::Taken => node.log.info("the receiver took the object"),
                        other => node.log.info(format!("object: {}", other.name())),
                    }
                    publish_object(s);
                }
                let mut js = joint_state(&world, &stamp);
                let measured = std::mem::take(&mut js.position);
                sensor.observe(now, &measured, |noisy| JointState { position: noisy, ..js });
                for js in sensor.due(now) {
                    if let Err(e) = js_pub.publish(js) {
                        node.log.warn(format!("joint_states publish failed: {e}"));
                    }
                }
                let f = world.wrench();
                let _ = wrench_pub.publish(WrenchStamped {
                    header: Header::new(SENSOR_FRAME, stamp),
                    wrench: Wrench { force: V3 { x: f.x, y: f.y, z: f.z }, torque: V3::default() },
                });
                let _ = odom_pub.publish(odometry(&world.controllers[BASE], &stamp));
                if let Some((tree, tf_pub, _)) = &tf {
                    if ticks.is_multiple_of(tf_every) {
                        let _ = tf_pub.publish(tf_message(tree, &world, stamp));
                    }
                }
                let q = world.controllers[BASE].joints.positions();
                room.base_at([q[0], q[1]]);
                if let Some(scan_pub) = &scan_pub {
                    if ticks.is_multiple_of(scan_every) {
                        let _ = scan_pub.publish(room.laser_scan([q[0], q[1], q[2]], stamp, 1.0 / p.scan_rate_hz));
                    }
                }
                match room.base_contact([q[0], q[1]], hsr_handover::motion::base_clearance::HSR_FOOTPRINT_RADIUS) {
                    Some((name, depth)) if touching.as_deref() != Some(name) => {
                        let text = format!("contact: the base touches {name} ({:.0} mm deep) at ({:.3}, {:.3}) odom", depth * 1e3, q[0], q[1]);
                        node.log.error(&text);
                        let _ = contact_pub.publish(StringMsg { data: text });
                        touching = Some(name.to_string());
                    }
                    Some(_) => {}
                    None => touching = None,
                }
                // the arm against the world and the robot itself (the collision model)
                match room.arm_contact(&world.kin, &world.whole_body()) {
                    Some((what, depth)) if arm_touching.as_deref() != Some(what.as_str()) => {
                        let text = format!("contact: {what} ({:.0} mm deep)", depth * 1e3);
                        node.log.error(&text);
                        let _ = contact_pub.publish(StringMsg { data: text });
                        arm_touching = Some(what);
                    }
                    Some(_) => {}
                    None => arm_touching = None,
                }
                ticks += 1;
                if ticks.is_multiple_of(state_every) {
                    for ((c, pubr), fb) in world.controllers.iter().zip(&state_pubs).zip(&feedback_txs) {
                        let st = controller_state(c, &stamp);
                        // the same state is the feedback of a running action goal
                        fb.send_replace(FollowJointTrajectoryFeedback {
                            header: st.header.clone(),
                            joint_names: st.joint_names.clone(),
                            desired: st.reference.clone(),
                            actual: st.feedback.clone(),
                            error: st.error.clone(),
                            ..Default::default()
                        });
                        let _ = pubr.publish(st);
                    }
                }
            }
            Some(req) = action_rx.recv() => match req {
                ActionRequest::Goal { controller, trajectory, reply } => {
                    let name = world.controllers[controller].name;
                    let checked = if trajectory.points.is_empty() {
                        Err("the goal's trajectory is empty".to_string())
                    } else {
                        world
                            .validate(controller, &trajectory.joint_names, convert::waypoints(&trajectory), convert::stamp_secs(&trajectory.header.stamp))
                            .map(|_| ())
                            .map_err(|e| e.to_string())
                    };
                    match checked {
                        Ok(()) => {
                            let (done_tx, done_rx) = tokio::sync::oneshot::channel();
                            inbox.push(now_secs(), Command { controller, trajectory, done: Some(done_tx) });
                            let _ = reply.send(Ok(done_rx));
                        }
                        Err(e) => {
                            node.log.error(format!("{name}: follow_joint_trajectory goal rejected: {e}"));
                            let _ = reply.send(Err(e));
                        }
                    }
                }
                ActionRequest::Cancel { controller } => {
                    let now = now_secs();
                    if let Ok(hold) = world.validate(controller, &[], vec![], None) {
                        world.accept(controller, hold, now);
                    }
                    generation[controller] += 1;
                    if let Some(g) = goals[controller].take() {
                        g.finish(GoalEndStatus::Canceled, FollowJointTrajectoryResult::SUCCESSFUL, "cancelled: holding position");
                    }
                    node.log.info(format!("{}: goal cancelled, holding position", world.controllers[controller].name));
                }
            },
            Some((i, m)) = commands.next() => match m {
                Ok((msg, _)) => inbox.push(now_secs(), Command { controller: i, trajectory: msg, done: None }),
                Err(e) => node.log.error(format!("{}: undecodable trajectory message ignored: {e}", world.controllers[i].name)),
            },
            Some(m) = people.next() => {
                if let Ok((d, _)) = m {
                    world.receiver.set_position(nearest_person(&d));
                }
            }
            Ok(()) = live.changed() => {
                // the parameter services checked it exactly as at start-up
                let q = live.borrow_and_update().clone();
                tick = ticker(q.rate_hz);
                state_every = (q.rate_hz / q.state_rate_hz).round().max(1.0) as u64;
                tf_every = (q.rate_hz / p.tf_rate_hz.max(1e-3)).round().max(1.0) as u64;
                scan_every = (q.rate_hz / p.scan_rate_hz.max(1e-3)).round().max(1.0) as u64;
                sensor = Sensor::new(q.sensor_faults(), q.noise_seed as u64);
                node.log.info(format!("now {} Hz joint states, {} Hz controller states", q.rate_hz, q.state_rate_hz));
            }
        }
    }
}

/// `/joint_states`: arm, head, gripper and the torso (mimics arm_lift × 0.5), like the HSR.
fn joint_state(world: &FakeHsr, stamp: &hsr_handover_msgs::builtin_interfaces::Time) -> JointState {
    let mut msg = JointState {
        header: Header::new("", *stamp),
        ..Default::default()
    };
    for (c, (_, names)) in world.controllers.iter().zip(CONTROLLERS.iter()).take(BASE) {
        for (k, n) in names.iter().enumerate() {
            msg.name.push(n.to_string());
            msg.position.push(c.joints.positions()[k]);
            msg.velocity.push(c.joints.velocities()[k]);
        }
    }
    let arm = &world.controllers[ARM].joints;
    msg.name.push("torso_lift_joint".into());
    msg.position.push(0.5 * arm.positions()[0]);
    msg.velocity.push(0.5 * arm.velocities()[0]);
    msg.effort = vec![0.0; msg.name.len()];
    msg
}

/// `/tf`: `odom → base_footprint` (the base's odometry) and the moving joints' transforms
/// for the true joint positions (the `/joint_states` before their simulated faults).
fn tf_message(
    tree: &StatePublisher,
    world: &FakeHsr,
    stamp: hsr_handover_msgs::builtin_interfaces::Time,
) -> TFMessage {
    let js = joint_state(world, &stamp);
    let q = world.controllers[BASE].joints.positions();
    let base = FrameTransform {
        parent: "odom".into(),
        child: hsr_handover::motion::kinematics::BASE_FRAME.into(),
        transform: hsr_handover::motion::kinematics::base_pose(&[q[0], q[1], q[2]]),
    };
    TFMessage {
        transforms: std::iter::once(base)
            .chain(tree.moving(&js.name, &js.position))
            .map(|e| convert::transform_stamped(&e, stamp))
            .collect(),
    }
}

fn odometry(base: &Controller, stamp: &hsr_handover_msgs::builtin_interfaces::Time) -> Odometry {
    let q = base.joints.positions();
    let v = base.joints.velocities();
    let (s, c) = q[2].sin_cos();
    Odometry {
        header: Header::new("odom", *stamp),
        child_frame_id: "base_footprint".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: q[0],
                    y: q[1],
                    z: 0.0,
                },
                orientation: convert::yaw_quaternion(q[2]),
            },
            covariance: [0.0; 36],
        },
        // Twist in the child frame.
        twist: TwistWithCovariance {
            twist: Twist {
                linear: V3 {
                    x: c * v[0] + s * v[1],
                    y: -s * v[0] + c * v[1],
                    z: 0.0,
                },
                angular: V3 {
                    x: 0.0,
                    y: 0.0,
                    z: v[2],
                },
            },
            covariance: [0.0; 36],
        },
    }
}

fn controller_state(
    c: &Controller,
    stamp: &hsr_handover_msgs::builtin_interfaces::Time,
) -> JointTrajectoryControllerState {
    let reference = JointTrajectoryPoint {
        positions: c.follower.reference().to_vec(),
        ..Default::default()
    };
    let feedback = JointTrajectoryPoint {
        positions: c.joints.positions().to_vec(),
        velocities: c.joints.velocities().to_vec(),
        ..Default::default()
    };
    let error = JointTrajectoryPoint {
        positions: reference
            .positions
            .iter()
            .zip(&feedback.positions)
            .map(|(r, f)| r - f)
            .collect(),
        ..Default::default()
    };
    // Humble's JTC fills both the new (reference/feedback) and the deprecated (desired/actual) fields.
    JointTrajectoryControllerState {
        header: Header::new("", *stamp),
        joint_names: c.follower.joint_names(),
        desired: reference.clone(),
        actual: feedback.clone(),
        output: reference.clone(),
        reference,
        feedback,
        error,
        ..Default::default()
    }
}
