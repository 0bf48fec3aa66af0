//! robot_state_publisher's job, without DDS: every joint of a URDF as a parent → child
//! transform, fixed joints once (`/tf_static`) and moving ones for the joint positions
//! (`/tf`), so a viewer (Foxglove, RViz) can draw the robot from `/robot_description`.
//!
//! The semantics are robot_state_publisher's: a moving joint whose position is not given
//! gets no transform (a viewer then shows its subtree as stale, rather than at a made-up
//! position); a joint with a `<mimic>` follows its leader (`multiplier * q + offset`)
//! when the leader's position is given and its own is not; continuous joints turn like
//! revolute ones; a joint whose limits pin it (`lower == upper`) is fixed there. Floating and planar joints have no single position and are refused by
//! name when the tree is built.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// One edge of the transform tree: `child`'s pose in `parent`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTransform {
    pub parent: String,
    pub child: String,
    pub transform: Isometry3<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Fixed,
    Revolute,
    Prismatic,
}

#[derive(Debug, Clone)]
struct Joint {
    name: String,
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    kind: Kind,
    /// `(leader, multiplier, offset)`.
    mimic: Option<(String, f64, f64)>,
}

/// Why a URDF cannot be published as a transform tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatePublisherError {
    #[error("the URDF does not parse: {0}")]
    Parse(String),
    #[error("joint {joint}: {reason}")]
    BadJoint { joint: String, reason: String },
}

/// The motion of a joint pinned at `lower == upper` (identity for the others).
fn pinned_motion(j: &urdf_rs::Joint, pinned: bool) -> Isometry3<f64> {
    let a = Vector3::new(j.axis.xyz.0[0], j.axis.xyz.0[1], j.axis.xyz.0[2]);
    let (Some(axis), true) = (Unit::try_new(a, 1e-9), pinned) else {
        return Isometry3::identity();
    };
    match j.joint_type {
        urdf_rs::JointType::Prismatic => Isometry3::from_parts(
            Translation3::from(axis.into_inner() * j.limit.lower),
            UnitQuaternion::identity(),
        ),
        urdf_rs::JointType::Revolute => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&axis, j.limit.lower),
        ),
        _ => Isometry3::identity(),
    }
}

/// The URDF's joints, ready to turn joint positions into transforms.
#[derive(Debug, Clone)]
pub struct StatePublisher {
    joints: Vec<Joint>,
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl StatePublisher {
    /// From URDF text (`/robot_description`).
    ///
    /// # Errors
    /// [`StatePublisherError`] if the text is not a URDF, a joint has a non-finite origin
    /// or axis, a zero axis, or is floating or planar.
    pub fn from_urdf_str(urdf: &str) -> Result<Self, StatePublisherError> {
        let robot = urdf_rs::read_from_string(urdf)
            .map_err(|e| StatePublisherError::Parse(e.to_string()))?;
        Self::from_robot(&robot)
    }

    /// From a parsed URDF.
    ///
    /// # Errors
    /// As [`Self::from_urdf_str`].
    pub fn from_robot(robot: &urdf_rs::Robot) -> Result<Self, StatePublisherError> {
        let bad = |j: &urdf_rs::Joint, reason: &str| StatePublisherError::BadJoint {
            joint: j.name.clone(),
            reason: reason.to_owned(),
        };
        let mut joints = Vec::with_capacity(robot.joints.len());
        for j in &robot.joints {
            let (xyz, rpy, a) = (&j.origin.xyz.0, &j.origin.rpy.0, &j.axis.xyz.0);
            if !finite3(xyz) || !finite3(rpy) || !finite3(a) {
                return Err(bad(j, "origin or axis has a non-finite value"));
            }
            // a moving joint whose limits pin it (the official model's
            // wrist_ft_sensor_frame_joint) is fixed at that position
            let pinned = j.limit.lower == j.limit.upper && j.limit.lower.is_finite();
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => Kind::Fixed,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic if pinned => {
                    Kind::Fixed
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Kind::Revolute,
                urdf_rs::JointType::Prismatic => Kind::Prismatic,
                urdf_rs::JointType::Floating | urdf_rs::JointType::Planar => {
                    return Err(bad(j, "floating and planar joints have no single position"))
                }
                urdf_rs::JointType::Spherical => {
                    return Err(bad(j, "spherical joints have no single position"))
                }
            };
            let axis = Vector3::new(a[0], a[1], a[2]);
            if kind != Kind::Fixed && axis.norm() < 1e-9 {
                return Err(bad(j, "the axis is zero"));
            }
            let mimic = j.mimic.as_ref().map(|m| {
                (
                    m.joint.clone(),
                    m.multiplier.unwrap_or(1.0),
                    m.offset.unwrap_or(0.0),
                )
            });
            if mimic
                .as_ref()
                .is_some_and(|(_, k, o)| !k.is_finite() || !o.is_finite())
            {
                return Err(bad(j, "the mimic's multiplier or offset is not finite"));
            }
            joints.push(Joint {
                name: j.name.clone(),
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: Isometry3::from_parts(
                    Translation3::new(xyz[0], xyz[1], xyz[2]),
                    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
                ) * pinned_motion(j, pinned),
                axis: Unit::try_new(axis, 1e-9).unwrap_or(Vector3::z_axis()),
                kind,
                mimic,
            });
        }
        Ok(Self { joints })
    }

    /// The fixed joints' transforms (what robot_state_publisher latches on `/tf_static`).
    pub fn fixed(&self) -> Vec<FrameTransform> {
        self.joints
            .iter()
            .filter(|j| j.kind == Kind::Fixed)
            .map(|j| FrameTransform {
                parent: j.parent.clone(),
                child: j.child.clone(),
                transform: j.origin,
            })
            .collect()
    }

    /// The moving joints' transforms for the named positions (m or rad); joints without a
    /// finite position (their own, or their mimic leader's) are left out.
    pub fn moving(&self, names: &[String], positions: &[f64]) -> Vec<FrameTransform> {
        let given: HashMap<&str, f64> = names
            .iter()
            .map(String::as_str)
            .zip(positions.iter().copied())
            .filter(|(_, q)| q.is_finite())
            .collect();
        self.joints
            .iter()
            .filter(|j| j.kind != Kind::Fixed)
            .filter_map(|j| {
                let q = given.get(j.name.as_str()).copied().or_else(|| {
                    let (leader, k, o) = j.mimic.as_ref()?;
                    given.get(leader.as_str()).map(|q| k * q + o)
                })?;
                let motion = match j.kind {
                    Kind::Prismatic => Isometry3::from_parts(
                        Translation3::from(j.axis.into_inner() * q),
                        UnitQuaternion::identity(),
                    ),
                    _ => Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&j.axis, q),
                    ),
                };
                Some(FrameTransform {
                    parent: j.parent.clone(),
                    child: j.child.clone(),
                    transform: j.origin * motion,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::kinematics::{
        HsrKinematics, ARM_JOINTS, BASE_FRAME, DEFAULT_URDF, HAND_FRAME,
    };
    use crate::perception::tf_buffer::TfBuffer;
    use crate::rng::Rng;

    /// `frame`'s pose in `root` through the edges, as a tf2 listener given them finds it.
    fn lookup(
        edges: &[FrameTransform],
        root: &str,
        frame: &str,
    ) -> Option<nalgebra::Isometry3<f64>> {
        let mut tf = TfBuffer::default();
        for e in edges {
            tf.set(&e.parent, &e.child, e.transform, f64::INFINITY);
        }
        tf.lookup(root, frame).map(|l| l.pose)
    }

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_tree_puts_the_hand_where_forward_kinematics_does() {
        let sp = StatePublisher::from_urdf_str(DEFAULT_URDF).unwrap();
        let kin = HsrKinematics::default_model();
        let mut rng = Rng::new(7);
        for _ in 0..200 {
            let q = kin.random_configuration(&mut rng, 0.0);
            let arm = crate::motion::kinematics::arm_of(&q);
            let mut edges = sp.fixed();
            edges.extend(sp.moving(&names(&ARM_JOINTS), &arm));
            let hand = lookup(&edges, BASE_FRAME, HAND_FRAME).expect("the hand is in the tree");
            let fk = kin.hand_pose_in_base(&arm);
            assert!((hand.translation.vector - fk.translation.vector).norm() < 1e-9);
            assert!(hand.rotation.angle_to(&fk.rotation) < 1e-9);
        }
    }

    #[test]
    fn the_official_models_tree_agrees_with_ours() {
        let path = crate::motion::kinematics::tests::OFFICIAL_URDF;
        let official = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{path}: {e} (the tests need ../shared/reference)"));
        let theirs = StatePublisher::from_urdf_str(&official).unwrap();
        let ours = StatePublisher::from_urdf_str(DEFAULT_URDF).unwrap();
        let q = [0.3, -1.1, 0.4, -0.6, 0.9];
        let tree = |sp: &StatePublisher| {
            let mut e = sp.fixed();
            e.extend(sp.moving(&names(&ARM_JOINTS), &q));
            lookup(&e, BASE_FRAME, HAND_FRAME).unwrap()
        };
        let (a, b) = (tree(&theirs), tree(&ours));
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
    }

    #[test]
    fn a_mimic_joint_follows_its_leader_and_a_missing_joint_is_left_out() {
        let sp = StatePublisher::from_urdf_str(DEFAULT_URDF).unwrap();
        let edges = sp.moving(&names(&["arm_lift_joint"]), &[0.4]);
        let torso = edges
            .iter()
            .find(|e| e.child == "torso_lift_link")
            .expect("torso_lift_joint mimics arm_lift_joint");
        let lift = edges.iter().find(|e| e.child == "arm_lift_link").unwrap();
        let base = sp
            .fixed()
            .into_iter()
            .chain(edges.clone())
            .collect::<Vec<_>>();
        assert!(lookup(&base, "base_link", "torso_lift_link").is_some());
        assert!((torso.transform.translation.z - (0.752 + 0.2)).abs() < 1e-12);
        assert!((lift.transform.translation.z - (0.340 + 0.4)).abs() < 1e-12);
        // no head positions given: no head transforms, so the head is not drawn anywhere
        assert!(!edges.iter().any(|e| e.child.starts_with("head_")));
        // a NaN position is no position
        let nan = sp.moving(&names(&["arm_flex_joint"]), &[f64::NAN]);
        assert!(nan.is_empty());
    }

    #[test]
    fn joints_without_a_single_position_are_refused_by_name() {
        let urdf = r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
        match StatePublisher::from_urdf_str(urdf) {
            Err(StatePublisherError::BadJoint { joint, .. }) => assert_eq!(joint, "free"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            StatePublisher::from_urdf_str("<robot"),
            Err(StatePublisherError::Parse(_))
        ));
    }
}
