//! `dmp_executor`: hand-over plan + robot state → limited joint trajectories for the HSR.
//!
//! Subscribes to `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`), `/joint_states`
//! (`sensor_msgs/msg/JointState`), `/omni_base_controller/wheel_odom` (`nav_msgs/msg/Odometry`)
//! and `/handover/receiver_context`; publishes `trajectory_msgs/msg/JointTrajectory` on
//! `/arm_trajectory_controller/joint_trajectory` (and `/omni_base_controller/joint_trajectory`
//! when the base must move), `/handover/status` (`hsr_handover_msgs/msg/ExecutionStatus`) and
//! `/handover/markers` (`visualization_msgs/msg/MarkerArray`: planned hand path and hand-over
//! point). All reliable.
//!
//! Semantics: a new plan replaces the running motion (the controller switches from its
//! current state). Planning is `hsr_handover::executor::plan` (limits, time scaling,
//! refusals). While moving: stale `/joint_states` (older than `joint_state_timeout`) or a lost
//! receiver (context unknown or older than `context_timeout`) → the executor sends an empty
//! trajectory (the controllers hold position) and reports HOLDING with the reason. The motion
//! is DONE when its time has elapsed and the hand is within `goal_tolerance` of the hand-over
//! point, FAILED if it is not within `goal_time_tolerance` after that.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::{
    executor::{self, ExecutorConfig, JointPlan},
    kinematics::{whole_body, HsrKinematics, IkOptions, WholeBody, ARM_JOINTS, BASE_JOINTS},
    posture::Posture,
};
use hsr_handover_msgs::{
    builtin_interfaces::{Duration as DurationMsg, Time},
    geometry_msgs::{Pose, Quaternion, Vector3 as V3},
    hsr_handover_msgs::{ExecutionStatus, HandoverPlan, ReceiverContext},
    nav_msgs::Odometry,
    sensor_msgs::JointState,
    std_msgs::{ColorRGBA, Header},
    trajectory_msgs::JointTrajectory,
    visualization_msgs::{Marker, MarkerArray},
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{
    convert::{self, now_secs, stamp_now},
    ros::{qos, DdsOptions, Logger, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "dmp_executor";

/// Lead time of a trajectory's start (s): arm and base controllers start it together.
const START_DELAY: f64 = 0.1;
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "dmp_executor";

/// Parameters (`params/dmp_executor.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Controller period (s): the DMP is integrated at this step.
    pub control_period: f64,
    /// Maximum hand speed near the receiver (m/s).
    pub ee_speed_limit: f64,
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
}

impl Default for Params {
    fn default() -> Self {
        let c = ExecutorConfig::default();
        Params {
            control_period: c.dt,
            ee_speed_limit: c.ee_speed_limit,
            velocity_margin: c.velocity_margin,
            workspace_min: c.workspace_min.as_slice().to_vec(),
            workspace_max: c.workspace_max.as_slice().to_vec(),
            max_time_scale: c.max_time_scale,
            keep_upright: c.upright,
            arm_weights: vec![200.0, 5.0, 1.0, 1.0, 1.0],
            base_weights: vec![200.0, 30.0, 5.0],
            joint_state_timeout: 0.2,
            context_timeout: 1.5,
            goal_tolerance: 0.02,
            goal_time_tolerance: 2.0,
            monitor_rate_hz: 20.0,
            urdf_file: String::new(),
        }
    }
}

impl Params {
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
            ("ee_speed_limit", self.ee_speed_limit),
            ("velocity_margin", self.velocity_margin),
            ("joint_state_timeout", self.joint_state_timeout),
            ("goal_tolerance", self.goal_tolerance),
            ("monitor_rate_hz", self.monitor_rate_hz),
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
            ee_speed_limit: self.ee_speed_limit,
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
    started: f64,
    holding: Option<String>,
}

struct Executor {
    log: Logger,
    kin: HsrKinematics,
    cfg: ExecutorConfig,
    p: Params,
    arm_pub: ros2_client::Publisher<JointTrajectory>,
    base_pub: ros2_client::Publisher<JointTrajectory>,
    status_pub: ros2_client::Publisher<ExecutionStatus>,
    marker_pub: ros2_client::Publisher<MarkerArray>,
    state: RobotState,
    motion: Option<Motion>,
    last_status: (u8, String),
    receiver: (Posture, f64),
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
            .map(|q| self.kin.hand_pose(&q).translation.vector)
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

    fn hold(&mut self, reason: String) {
        let empty = JointTrajectory {
            header: Header::new("", Time::default()),
            joint_names: vec![],
            points: vec![],
        };
        let _ = self.arm_pub.publish(empty.clone());
        let _ = self.base_pub.publish(empty);
        if let Some(m) = self.motion.as_mut() {
            m.holding = Some(reason);
        }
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
        let posture = Posture::from_msg(msg.context.posture).unwrap_or(Posture::Unknown);
        if posture == Posture::Unknown {
            return fail(self, "the plan's receiver posture is unknown".into());
        }
        let Some(current) = self.state.joints() else {
            return fail(self, "no joint state received yet".into());
        };
        let age = now_secs() - self.state.stamp;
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
        let dmp = match convert::dmp_from_plan(&msg) {
            Ok(d) => d,
            Err(e) => return fail(self, e),
        };
        let plan = match executor::plan(&self.kin, &self.cfg, &current, &goal_base, &dmp) {
            Ok(p) => p,
            Err(e) => return fail(self, e.to_string()),
        };
        let started = self.send(&plan);
        self.markers(&plan);
        self.log.info(format!(
            "moving to ({:.3}, {:.3}, {:.3}) odom for a {posture} receiver: {:.2} s, {} points, base {}, time scale {:.2} ({})",
            plan.goal_odom.x, plan.goal_odom.y, plan.goal_odom.z, plan.duration(), plan.t.len(), if plan.uses_base { "moves" } else { "still" }, plan.time_scale, plan.limiting
        ));
        let goal = plan.goal_odom;
        self.motion = Some(Motion {
            plan_stamp: stamp,
            posture,
            plan,
            started,
            holding: None,
        });
        self.status(ExecutionStatus::MOVING, "", stamp, goal, 0.0);
    }

    /// Sends the arm and base parts with one common start time a little in the future, so
    /// both controllers start together and the hand follows the planned path.
    fn send(&self, plan: &JointPlan) -> f64 {
        let start = now_secs() + START_DELAY;
        let header = Header::new("", Time::from_secs_f64(start));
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
        for k in 0..plan.t.len() {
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
        // The first point is the current state: JTC starts from where the robot is.
        if arm.points.len() > 1 {
            arm.points.remove(0);
            base.points.remove(0);
        }
        if let Err(e) = self.arm_pub.publish(arm) {
            self.log
                .error(format!("arm trajectory publish failed: {e}"));
        }
        if plan.uses_base {
            if let Err(e) = self.base_pub.publish(base) {
                self.log
                    .error(format!("base trajectory publish failed: {e}"));
            }
        }
        start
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
        let age = now - self.state.stamp;
        if age > self.p.joint_state_timeout {
            let reason = format!(
                "joint states stale ({:.0} ms > {:.0} ms): holding position",
                age * 1e3,
                self.p.joint_state_timeout * 1e3
            );
            self.hold(reason.clone());
            self.status(ExecutionStatus::HOLDING, reason, stamp, goal, progress);
            return;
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
                self.hold(reason.clone());
                self.status(ExecutionStatus::HOLDING, reason, stamp, goal, progress);
                return;
            }
        }
        let Some(q) = self.state.joints() else { return };
        let err = (self.kin.hand_pose(&q).translation.vector - goal).norm();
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
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let cfg = p.config()?;
    let kin = if p.urdf_file.is_empty() {
        HsrKinematics::default_model()
    } else {
        HsrKinematics::from_urdf_file(std::path::Path::new(&p.urdf_file))
            .map_err(|e| NodeError::Config(format!("urdf_file {}: {e}", p.urdf_file)))?
    };
    let plan_sub = node.subscription::<HandoverPlan>("/handover/plan", qos::reliable(10))?;
    let js_sub = node.subscription::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_sub =
        node.subscription::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let ctx_sub =
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let mut ex = Executor {
        log: node.log.clone(),
        kin,
        cfg,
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
        p: p.clone(),
    };
    ex.log.info(format!(
        "executing hand-over plans: ee speed limit {:.2} m/s, joint-state timeout {:.0} ms",
        p.ee_speed_limit,
        p.joint_state_timeout * 1e3
    ));
    let mut plans = pin!(plan_sub.async_stream());
    let mut states = pin!(js_sub.async_stream());
    let mut odoms = pin!(odom_sub.async_stream());
    let mut contexts = pin!(ctx_sub.async_stream());
    let mut tick =
        tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / p.monitor_rate_hz));
    let mut bad_state_reported = false;
    loop {
        tokio::select! {
            Some(m) = plans.next() => match m {
                Ok((msg, _)) => ex.on_plan(msg),
                Err(e) => ex.log.warn(format!("undecodable plan ignored: {e}")),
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
                        Some(yaw) if p.position.x.is_finite() && p.position.y.is_finite() => ex.state.base = Some([p.position.x, p.position.y, yaw]),
                        _ => ex.log.warn("odometry with a non-finite pose ignored"),
                    }
                }
                Err(e) => ex.log.warn(format!("undecodable odometry ignored: {e}")),
            },
            Some(m) = contexts.next() => if let Ok((c, _)) = m {
                ex.receiver = (Posture::from_msg(c.posture).unwrap_or(Posture::Unknown), now_secs());
            },
            _ = tick.tick() => ex.monitor(),
        }
    }
}
