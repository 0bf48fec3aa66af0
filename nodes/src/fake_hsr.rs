//! `fake_hsr`: a kinematic stand-in for the HSR-B.
//!
//! Subscribes (reliable) to the controllers' command topics
//! `/arm_trajectory_controller/joint_trajectory`, `/head_trajectory_controller/joint_trajectory`,
//! `/gripper_controller/joint_trajectory` and `/omni_base_controller/joint_trajectory`
//! (`trajectory_msgs/msg/JointTrajectory`, joint_trajectory_controller semantics, see
//! `hsr_handover::trajectory`), and publishes `/joint_states` (`sensor_msgs/msg/JointState`,
//! 100 Hz), `/omni_base_controller/wheel_odom` (`nav_msgs/msg/Odometry`), each controller's
//! `state` (`control_msgs/msg/JointTrajectoryControllerState`) and `/robot_description`
//! (`std_msgs/msg/String`, transient-local). Joints never leave their URDF position limits
//! and move no faster than their velocity limits.
//!
//! Realism (parameters): command latency, first-order tracking lag, Gaussian joint-state
//! noise and dropped `/joint_states` messages, so tests can exercise an executor's monitoring.

use std::{collections::BTreeMap, pin::pin};

use futures::StreamExt;
use hsr_handover::{
    fake_robot::{Delayed, KinematicJoints, Sensor},
    joint_limits,
    kinematics::{ARM_JOINTS, BASE_JOINTS},
    trajectory::{JointLimit, TrajectoryFollower},
};
use hsr_handover_msgs::{
    control_msgs::JointTrajectoryControllerState,
    geometry_msgs::{Point, Pose, PoseWithCovariance, Twist, TwistWithCovariance, Vector3 as V3},
    nav_msgs::Odometry,
    sensor_msgs::JointState,
    std_msgs::{Header, String as StringMsg},
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use serde::{Deserialize, Serialize};

use crate::{
    convert::{self, now_secs, stamp_now},
    ros::{qos, DdsOptions, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "fake_hsr";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "fake_hsr";

/// Parameters (`params/fake_hsr.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// `/joint_states` rate (Hz).
    pub rate_hz: f64,
    /// Controller `state` topics rate (Hz).
    pub state_rate_hz: f64,
    /// Start pose: joint name → position (m or rad). Base: odom_x, odom_y, odom_t.
    pub initial_pose: BTreeMap<String, f64>,
    /// URDF to take limits from; empty = the embedded `urdf/hsrb.urdf`.
    pub urdf_file: String,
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
    /// Seed of the noise and drop generator (runs are reproducible).
    pub noise_seed: i64,
}

/// The HSR "holding an object in front of the chest" pose the demo starts from.
pub fn default_pose() -> BTreeMap<String, f64> {
    [
        ("odom_x", 0.0),
        ("odom_y", 0.0),
        ("odom_t", 0.0),
        ("arm_lift_joint", 0.05),
        ("arm_flex_joint", -0.7),
        ("arm_roll_joint", 0.0),
        ("wrist_flex_joint", -0.87),
        ("wrist_roll_joint", 0.0),
        ("head_pan_joint", 0.0),
        ("head_tilt_joint", -0.3),
        ("hand_motor_joint", 0.0),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

impl Default for Params {
    fn default() -> Self {
        Params {
            rate_hz: 100.0,
            state_rate_hz: 20.0,
            initial_pose: default_pose(),
            urdf_file: String::new(),
            tracking_lag: 0.0,
            base_max_velocity: vec![0.2, 0.2, 0.5],
            command_latency: 0.0,
            joint_state_noise: 0.0,
            joint_state_drop_rate: 0.0,
            noise_seed: 1,
        }
    }
}

/// One simulated controller.
struct Controller {
    name: &'static str,
    follower: TrajectoryFollower,
    joints: KinematicJoints,
}

fn limits_from(
    urdf: &BTreeMap<String, JointLimit>,
    names: &[&str],
    base_vel: &[f64],
) -> Result<Vec<JointLimit>, NodeError> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| match *n {
            "odom_x" | "odom_y" | "odom_t" => Ok(JointLimit {
                name: n.to_string(),
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: base_vel[i],
            }),
            _ => urdf
                .get(*n)
                .cloned()
                .ok_or_else(|| NodeError::Config(format!("URDF has no joint {n}"))),
        })
        .collect()
}

/// Runs the node until the task is dropped.
pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    if !(p.rate_hz > 0.0 && p.rate_hz <= 1000.0)
        || !(p.state_rate_hz > 0.0)
        || p.base_max_velocity.len() != 3
        || p.base_max_velocity.iter().any(|v| !(*v > 0.0))
    {
        return Err(NodeError::Config(
            "rate_hz must be in (0, 1000], state_rate_hz > 0, base_max_velocity 3 positive numbers"
                .into(),
        ));
    }
    if !(p.command_latency >= 0.0 && p.command_latency <= 10.0)
        || !(p.joint_state_noise >= 0.0 && p.joint_state_noise.is_finite())
        || !(0.0..=1.0).contains(&p.joint_state_drop_rate)
        || !(p.tracking_lag >= 0.0 && p.tracking_lag.is_finite())
    {
        return Err(NodeError::Config(
            "command_latency must be in [0, 10] s, joint_state_noise and tracking_lag >= 0, joint_state_drop_rate in [0, 1]"
                .into(),
        ));
    }
    let urdf_text = if p.urdf_file.is_empty() {
        hsr_handover::kinematics::DEFAULT_URDF.to_string()
    } else {
        std::fs::read_to_string(&p.urdf_file)
            .map_err(|e| NodeError::Config(format!("cannot read urdf_file {}: {e}", p.urdf_file)))?
    };
    let urdf_limits =
        joint_limits::from_urdf(&urdf_text).map_err(|e| NodeError::Config(format!("urdf: {e}")))?;
    for name in p.initial_pose.keys() {
        if !is_controlled(name) {
            return Err(NodeError::Config(format!(
                "initial_pose: unknown joint {name:?} (known: {:?})",
                CONTROLLERS
                    .iter()
                    .flat_map(|(_, js)| js.iter())
                    .collect::<Vec<_>>()
            )));
        }
    }
    let mut controllers = Vec::new();
    for (name, joints) in CONTROLLERS {
        let limits = limits_from(&urdf_limits, joints, &p.base_max_velocity)?;
        let init: Vec<f64> = joints
            .iter()
            .map(|j| p.initial_pose.get(*j).copied().unwrap_or(0.0))
            .collect();
        controllers.push(Controller {
            name,
            follower: TrajectoryFollower::new(limits.clone(), &init),
            joints: KinematicJoints::new(limits, &init, p.tracking_lag),
        });
    }

    let js_pub = node.publisher::<JointState>("/joint_states", qos::reliable(10))?;
    let odom_pub =
        node.publisher::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))?;
    let desc_pub = node.publisher::<StringMsg>("/robot_description", qos::latched())?;
    let mut state_pubs = Vec::new();
    let mut subs = Vec::new();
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
    node.log.info(format!(
        "fake HSR up: {} Hz joint states, controllers {:?}",
        p.rate_hz,
        CONTROLLERS.iter().map(|c| c.0).collect::<Vec<_>>()
    ));

    // One merged stream of (controller index, message) so the loop can select on it.
    let streams = subs
        .iter()
        .enumerate()
        .map(|(i, s)| s.async_stream().map(move |m| (i, m)).boxed());
    let mut commands = pin!(futures::stream::select_all(streams));
    let mut tick = tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / p.rate_hz));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let state_every = (p.rate_hz / p.state_rate_hz).round().max(1.0) as u64;
    let mut last = now_secs();
    let mut ticks: u64 = 0;
    let mut inbox: Delayed<(usize, JointTrajectory)> = Delayed::new(p.command_latency);
    let mut sensor = Sensor::new(
        p.joint_state_noise,
        p.joint_state_drop_rate,
        p.noise_seed as u64,
    );
    loop {
        tokio::select! {
            _ = tick.tick() => {
                let now = now_secs();
                let dt = (now - last).clamp(0.0, 0.1);
                last = now;
                // Commands whose latency has passed reach their controller now.
                while let Some((due, (i, msg))) = inbox.pop_due(now) {
                    let c = &mut controllers[i];
                    let points = convert::waypoints(&msg);
                    match c.follower.validate(&msg.joint_names, points, convert::start_time(&msg.header.stamp)) {
                        Ok(t) => {
                            node.log.debug(format!("{}: accepted a trajectory of {} points for {:?}", c.name, msg.points.len(), msg.joint_names));
                            c.follower.accept(t, due);
                        }
                        Err(e) => node.log.error(format!("{}: trajectory rejected, robot holds: {e}", c.name)),
                    }
                }
                for c in controllers.iter_mut() {
                    let reference = c.follower.sample(now).0.to_vec();
                    c.joints.step(&reference, dt);
                }
                let stamp = stamp_now();
                let mut js = joint_state(&controllers, &stamp);
                if let Some(noisy) = sensor.observe(&js.position) {
                    js.position = noisy;
                    if let Err(e) = js_pub.publish(js) {
                        node.log.warn(format!("joint_states publish failed: {e}"));
                    }
                }
                let _ = odom_pub.publish(odometry(&controllers[BASE], &stamp));
                ticks += 1;
                if ticks.is_multiple_of(state_every) {
                    for (c, pubr) in controllers.iter().zip(&state_pubs) {
                        let _ = pubr.publish(controller_state(c, &stamp));
                    }
                }
            }
            Some((i, m)) = commands.next() => match m {
                Ok((msg, _)) => inbox.push(now_secs(), (i, msg)),
                Err(e) => node.log.error(format!("{}: undecodable trajectory message ignored: {e}", controllers[i].name)),
            },
        }
    }
}

const BASE: usize = 3;
const CONTROLLERS: [(&str, &[&str]); 4] = [
    ("arm_trajectory_controller", &ARM_JOINTS),
    (
        "head_trajectory_controller",
        &["head_pan_joint", "head_tilt_joint"],
    ),
    ("gripper_controller", &["hand_motor_joint"]),
    ("omni_base_controller", &BASE_JOINTS),
];

fn is_controlled(joint: &str) -> bool {
    CONTROLLERS.iter().any(|(_, js)| js.contains(&joint))
}

/// `/joint_states`: arm, head, gripper and the torso (mimics arm_lift × 0.5), like the HSR.
fn joint_state(
    cs: &[Controller],
    stamp: &hsr_handover_msgs::builtin_interfaces::Time,
) -> JointState {
    let mut msg = JointState {
        header: Header::new("", *stamp),
        ..Default::default()
    };
    for (c, (_, names)) in cs.iter().zip(CONTROLLERS.iter()).take(BASE) {
        for (k, n) in names.iter().enumerate() {
            msg.name.push(n.to_string());
            msg.position.push(c.joints.positions()[k]);
            msg.velocity.push(c.joints.velocities()[k]);
        }
    }
    msg.name.push("torso_lift_joint".into());
    msg.position.push(0.5 * cs[0].joints.positions()[0]);
    msg.velocity.push(0.5 * cs[0].joints.velocities()[0]);
    msg.effort = vec![0.0; msg.name.len()];
    msg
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
