//! The kinematic fake HSR as a world model (no DDS): four controllers with
//! joint_trajectory_controller semantics (arm, head, gripper, omni base), joints that follow
//! them within their limits, the held object, the wrist force/torque sensor and a simulated
//! receiver. The `fake_hsr` node publishes it; the simulator steps it directly.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::{
    controller::{Trajectory, TrajectoryError, TrajectoryFollower, Waypoint},
    joints::KinematicJoints,
    object::{HeldObject, ObjectSettings, ObjectState},
    population::Member,
    receiver::{ReceiverSettings, SimReceiver},
    wrist::{WristSensor, WristSettings},
};
use crate::motion::{
    kinematics::{whole_body, HsrKinematics, WholeBody, ARM_JOINTS, BASE_JOINTS},
    limits::{self, JointLimit},
    poses::NamedPose,
};

/// The HSR's controllers and their joints, in the order of [`FakeHsr`]'s indices.
pub const CONTROLLERS: [(&str, &[&str]); 4] = [
    ("arm_trajectory_controller", &ARM_JOINTS),
    (
        "head_trajectory_controller",
        &["head_pan_joint", "head_tilt_joint"],
    ),
    ("gripper_controller", &["hand_motor_joint"]),
    ("omni_base_controller", &BASE_JOINTS),
];
/// Indices into [`CONTROLLERS`].
pub const ARM: usize = 0;
pub const GRIPPER: usize = 2;
pub const BASE: usize = 3;

/// Whether `joint` is driven by one of the controllers.
pub fn is_controlled(joint: &str) -> bool {
    CONTROLLERS.iter().any(|(_, js)| js.contains(&joint))
}

/// The HSR "holding an object in front of the chest" pose the demo starts from.
pub fn default_pose() -> BTreeMap<String, f64> {
    named_pose(NamedPose::Carry)
}

/// Every joint of the fake HSR in one of the [named poses](NamedPose), the base at the
/// origin and the gripper closed.
pub fn named_pose(pose: NamedPose) -> BTreeMap<String, f64> {
    [("odom_x", 0.0), ("odom_y", 0.0), ("odom_t", 0.0)]
        .into_iter()
        .chain(pose.joints())
        .chain([("hand_motor_joint", 0.0)])
        .map(|(k, v)| (k.to_string(), v))
        .collect()
}

/// Settings of the world.
#[derive(Debug, Clone, PartialEq)]
pub struct FakeHsrSettings {
    pub initial_pose: BTreeMap<String, f64>,
    /// First-order tracking lag of every joint (s).
    pub tracking_lag: f64,
    /// odom_x, odom_y (m/s), odom_t (rad/s).
    pub base_max_velocity: [f64; 3],
    pub object: ObjectSettings,
    /// The gripper holds an object at the start.
    pub object_in_gripper: bool,
    pub receiver: ReceiverSettings,
    /// The receiver is this person of a population ([`SimReceiver::set_person`]).
    pub person: Option<Member>,
    pub wrist: WristSettings,
    pub seed: u64,
}

impl Default for FakeHsrSettings {
    fn default() -> Self {
        FakeHsrSettings {
            initial_pose: default_pose(),
            tracking_lag: 0.0,
            base_max_velocity: [0.2, 0.2, 0.5],
            object: ObjectSettings::default(),
            object_in_gripper: true,
            receiver: ReceiverSettings::default(),
            person: None,
            wrist: WristSettings::default(),
            seed: 1,
        }
    }
}

/// Why the world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum FakeHsrError {
    #[error(transparent)]
    Limits(#[from] limits::LimitsError),
    #[error(transparent)]
    Kinematics(#[from] crate::motion::kinematics::KinematicsError),
    #[error("the URDF has no joint {0}")]
    MissingJoint(String),
    #[error("initial_pose: unknown joint {0:?} (known: {1})")]
    UnknownJoint(String, String),
}

/// One simulated controller.
#[derive(Debug, Clone)]
pub struct Controller {
    pub name: &'static str,
    pub follower: TrajectoryFollower,
    pub joints: KinematicJoints,
}

/// What changed in a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldEvent {
    /// The object's state changed.
    Object(ObjectState),
}

/// The fake HSR and its surroundings.
#[derive(Debug, Clone)]
pub struct FakeHsr {
    pub kin: HsrKinematics,
    pub controllers: Vec<Controller>,
    pub object: HeldObject,
    pub receiver: SimReceiver,
    pub wrist: WristSensor,
    /// The last three hand positions and times (acceleration, speed).
    hand_history: [(f64, Vector3<f64>); 3],
    /// The receiver's force on the object now (world frame).
    touch: Vector3<f64>,
}

impl FakeHsr {
    /// The world from URDF text (limits, kinematics) and the settings.
    pub fn new(urdf: &str, settings: &FakeHsrSettings) -> Result<FakeHsr, FakeHsrError> {
        let urdf_limits = limits::from_urdf(urdf)?;
        let kin = HsrKinematics::from_urdf_str(urdf)?;
        for name in settings.initial_pose.keys() {
            if !is_controlled(name) {
                let known: Vec<&str> = CONTROLLERS
                    .iter()
                    .flat_map(|(_, j)| j.iter().copied())
                    .collect();
                return Err(FakeHsrError::UnknownJoint(name.clone(), known.join(", ")));
            }
        }
        let mut controllers = Vec::new();
        for (name, joints) in CONTROLLERS {
            let limits = joints
                .iter()
                .enumerate()
                .map(|(i, n)| match BASE_JOINTS.iter().position(|b| b == n) {
                    Some(_) => Ok(JointLimit::unbounded(n, settings.base_max_velocity[i])),
                    None => urdf_limits
                        .get(*n)
                        .cloned()
                        .ok_or_else(|| FakeHsrError::MissingJoint(n.to_string())),
                })
                .collect::<Result<Vec<_>, _>>()?;
            let init: Vec<f64> = joints
                .iter()
                .map(|j| settings.initial_pose.get(*j).copied().unwrap_or(0.0))
                .collect();
            controllers.push(Controller {
                name,
                follower: TrajectoryFollower::new(limits.clone(), &init),
                joints: KinematicJoints::new(limits, &init, settings.tracking_lag),
            });
        }
        let mut world = FakeHsr {
            kin,
            controllers,
            object: HeldObject::new(settings.object, settings.object_in_gripper),
            receiver: SimReceiver::new(settings.receiver),
            wrist: WristSensor::new(settings.wrist, settings.seed ^ 0x57_1257),
            hand_history: [(0.0, Vector3::zeros()); 3],
            touch: Vector3::zeros(),
        };
        world.receiver.set_person(settings.person.clone());
        let h = world.hand();
        world.hand_history = [(-0.02, h), (-0.01, h), (0.0, h)];
        Ok(world)
    }

    /// Index of a controller by name.
    pub fn controller(name: &str) -> Option<usize> {
        CONTROLLERS.iter().position(|(n, _)| *n == name)
    }

    /// Checks a trajectory for controller `i` (joint_trajectory_controller rules).
    pub fn validate(
        &self,
        i: usize,
        joint_names: &[String],
        points: Vec<Waypoint>,
        start: Option<f64>,
    ) -> Result<Trajectory, TrajectoryError> {
        self.controllers[i]
            .follower
            .validate(joint_names, points, start)
    }

    /// Controller `i` takes over `traj` at time `now`.
    pub fn accept(&mut self, i: usize, traj: Trajectory, now: f64) {
        self.controllers[i].follower.accept(traj, now);
    }

    /// The whole-body joints (base and arm).
    pub fn whole_body(&self) -> WholeBody {
        let p = |i: usize| self.controllers[i].joints.positions();
        let (b, a) = (p(BASE), p(ARM));
        whole_body([b[0], b[1], b[2]], [a[0], a[1], a[2], a[3], a[4]])
    }

    /// The hand position in `odom`.
    pub fn hand(&self) -> Vector3<f64> {
        self.kin.hand_pose(&self.whole_body()).translation.vector
    }

    /// The gripper's aperture (`hand_motor_joint`, rad).
    pub fn gripper(&self) -> f64 {
        self.controllers[GRIPPER].joints.positions()[0]
    }

    /// The hand's speed and acceleration from the last steps.
    fn hand_motion(&self) -> (f64, Vector3<f64>) {
        let [(t0, p0), (t1, p1), (t2, p2)] = self.hand_history;
        let (h1, h2) = (t1 - t0, t2 - t1);
        if h1 <= 0.0 || h2 <= 0.0 {
            return (0.0, Vector3::zeros());
        }
        let (v1, v2) = ((p1 - p0) / h1, (p2 - p1) / h2);
        (v2.norm(), (v2 - v1) / (0.5 * (h1 + h2)))
    }

    /// Advances the world to `now` by `dt`: controllers, joints, the receiver and the
    /// object.
    pub fn step(&mut self, now: f64, dt: f64) -> Vec<WorldEvent> {
        for c in self.controllers.iter_mut() {
            let reference = c.follower.sample(now).0.to_vec();
            c.joints.step(&reference, dt);
        }
        let hand = self.hand();
        self.hand_history = [self.hand_history[1], self.hand_history[2], (now, hand)];
        let (speed, _) = self.hand_motion();
        let touch = self.receiver.step(now, hand, speed, self.object.state());
        self.touch = touch.force;
        let mut events = Vec::new();
        if let Some(s) = self.object.step(self.gripper(), touch.holds) {
            events.push(WorldEvent::Object(s));
            if matches!(s, ObjectState::InGripper) && !touch.holds {
                // the next object: the receiver is ready again
                self.receiver.reset();
            }
        }
        events
    }

    /// One wrist force/torque reading (sensor frame, N).
    pub fn wrench(&mut self) -> Vector3<f64> {
        let q = self.whole_body();
        let rotation = self
            .kin
            .sensor_pose(&q)
            .map(|p| p.rotation)
            .unwrap_or_else(|| self.kin.hand_pose(&q).rotation);
        let (_, acceleration) = self.hand_motion();
        let mass = self.object.carried_mass();
        let external = if self.object.state().in_gripper() {
            self.touch
        } else {
            Vector3::zeros()
        };
        self.wrist
            .measure(&rotation, &acceleration, mass, &external)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_still_and_the_wrist_reads_the_weight() {
        let mut w = FakeHsr::new(
            crate::motion::kinematics::DEFAULT_URDF,
            &FakeHsrSettings {
                wrist: WristSettings {
                    noise: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            },
        )
        .unwrap();
        let q0 = w.whole_body();
        for k in 1..50 {
            w.step(k as f64 * 0.01, 0.01);
        }
        assert_eq!(w.whole_body(), q0);
        let f = w.wrench() - WristSettings::default().bias;
        assert!((f.norm() - 0.3 * 9.80665).abs() < 1e-6, "{f}");
        assert_eq!(w.object.state(), ObjectState::InGripper);
        assert!(matches!(
            FakeHsr::new(
                crate::motion::kinematics::DEFAULT_URDF,
                &FakeHsrSettings {
                    initial_pose: [("elbow".to_string(), 0.0)].into_iter().collect(),
                    ..Default::default()
                }
            ),
            Err(FakeHsrError::UnknownJoint(..))
        ));
    }
}
