//! Extraction of the serial chain `base_footprint → hand_palm_link` from a URDF tree.
//!
//! Every number (origins, axes, limits) is read from the URDF; nothing about the HSR's
//! geometry is hard-coded here. Fixed joints (and moving joints that are not part of the
//! arm group but whose limits pin them, `lower == upper`, such as the official model's
//! `wrist_ft_sensor_frame_joint`) are folded into the constant transform in front of the
//! next arm joint, so forward kinematics costs one constant product plus one joint
//! motion per arm joint.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{KinematicsError, ARM_JOINTS, BASE_FRAME, HAND_FRAME};

/// How an arm joint moves along/about its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Motion {
    Prismatic,
    Revolute,
}

/// One actuated joint of the chain with the constant transform that precedes it.
#[derive(Debug, Clone)]
pub(crate) struct ChainJoint {
    /// Transform from the previous actuated joint's (moved) frame to this joint's frame
    /// (joint origin, with any fixed joints in between folded in).
    pub pre: Isometry3<f64>,
    /// Unit joint axis in this joint's frame.
    pub axis: Unit<Vector3<f64>>,
    pub motion: Motion,
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl ChainJoint {
    /// The joint's own motion for position `q`.
    #[inline]
    pub fn motion_transform(&self, q: f64) -> Isometry3<f64> {
        match self.motion {
            Motion::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            Motion::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
        }
    }
}

/// The extracted arm chain: five actuated joints in [`ARM_JOINTS`] order and the constant
/// transform from the last one (`wrist_roll_joint`) to `hand_palm_link`.
#[derive(Debug, Clone)]
pub(crate) struct Chain {
    pub joints: [ChainJoint; 5],
    pub tip: Isometry3<f64>,
    /// `hand_palm_link` in the wrist force/torque sensor's frame ([`SENSOR_FRAME`]), if the
    /// URDF has it on the chain.
    pub sensor_to_hand: Option<Isometry3<f64>>,
}

/// The wrist force/torque sensor's frame (`wrist_wrench/raw` is expressed in it).
pub const SENSOR_FRAME: &str = "wrist_ft_sensor_frame";

fn bad(joint: &str, reason: impl Into<String>) -> KinematicsError {
    KinematicsError::BadJoint {
        joint: joint.to_owned(),
        reason: reason.into(),
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// URDF `<origin xyz rpy>` as an isometry (rpy = fixed-axis roll, pitch, yaw, i.e.
/// `Rz(yaw) * Ry(pitch) * Rx(roll)`, which is nalgebra's `from_euler_angles`).
fn origin_iso(joint: &urdf_rs::Joint) -> Result<Isometry3<f64>, KinematicsError> {
    let xyz = &joint.origin.xyz.0;
    let rpy = &joint.origin.rpy.0;
    if !finite3(xyz) || !finite3(rpy) {
        return Err(bad(&joint.name, "origin has a non-finite value"));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn joint_axis(joint: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>, KinematicsError> {
    let a = &joint.axis.xyz.0;
    let v = Vector3::new(a[0], a[1], a[2]);
    if !finite3(a) || v.norm() < 1e-9 {
        return Err(bad(&joint.name, "axis is zero or not finite"));
    }
    Ok(Unit::new_normalize(v))
}

/// Extracts the chain from a parsed URDF.
pub(crate) fn extract(robot: &urdf_rs::Robot) -> Result<Chain, KinematicsError> {
    for frame in [BASE_FRAME, HAND_FRAME] {
        if !robot.links.iter().any(|l| l.name == frame) {
            return Err(KinematicsError::MissingLink(frame.to_owned()));
        }
    }
    // child link -> joint (a link with two parent joints is not a tree)
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        if parent_joint.insert(j.child.link.as_str(), j).is_some() {
            return Err(KinematicsError::NoChain(format!(
                "link {:?} is the child of more than one joint",
                j.child.link
            )));
        }
    }
    // walk from the hand up to the base
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut link = HAND_FRAME;
    while link != BASE_FRAME {
        let Some(j) = parent_joint.get(link) else {
            return Err(KinematicsError::NoChain(format!(
                "link {link:?} has no parent joint before reaching {BASE_FRAME:?}"
            )));
        };
        path.push(j);
        if path.len() > robot.joints.len() {
            return Err(KinematicsError::NoChain("cycle in the joint graph".into()));
        }
        link = j.parent.link.as_str();
    }
    path.reverse();

    let mut joints: Vec<ChainJoint> = Vec::with_capacity(ARM_JOINTS.len());
    let mut acc = Isometry3::identity();
    // from the sensor frame on, the (constant) transform to the hand
    let mut sensor: Option<Isometry3<f64>> = None;
    for j in path {
        let origin = origin_iso(j)?;
        if let Some(t) = sensor.as_mut() {
            *t *= origin;
        }
        let arm_index = ARM_JOINTS.iter().position(|n| *n == j.name);
        use urdf_rs::JointType as T;
        match (&j.joint_type, arm_index) {
            (T::Fixed, None) => {
                acc *= origin;
                if j.child.link == SENSOR_FRAME {
                    sensor = Some(Isometry3::identity());
                }
            }
            (T::Fixed, Some(_)) => return Err(bad(&j.name, "arm joint must not be fixed")),
            (T::Revolute | T::Continuous | T::Prismatic, Some(i)) => {
                if i != joints.len() {
                    return Err(bad(
                        &j.name,
                        format!(
                            "arm joints out of order on the chain (expected {:?})",
                            ARM_JOINTS.get(joints.len())
                        ),
                    ));
                }
                if j.mimic.is_some() {
                    return Err(bad(&j.name, "arm joint must not be a mimic joint"));
                }
                let motion = if j.joint_type == T::Prismatic {
                    Motion::Prismatic
                } else {
                    Motion::Revolute
                };
                let expected = if i == 0 {
                    Motion::Prismatic
                } else {
                    Motion::Revolute
                };
                if motion != expected {
                    return Err(bad(&j.name, format!("expected a {expected:?} joint")));
                }
                let (lower, upper) = if j.joint_type == T::Continuous {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    (j.limit.lower, j.limit.upper)
                };
                if lower.is_nan() || upper.is_nan() || lower > upper {
                    return Err(bad(&j.name, "invalid position limits"));
                }
                let velocity = j.limit.velocity;
                if velocity.is_nan() || velocity <= 0.0 {
                    return Err(bad(&j.name, "velocity limit must be positive"));
                }
                joints.push(ChainJoint {
                    pre: acc * origin,
                    axis: joint_axis(j)?,
                    motion,
                    lower,
                    upper,
                    velocity,
                    effort: j.limit.effort,
                });
                acc = Isometry3::identity();
            }
            (T::Revolute | T::Prismatic, None)
                if j.mimic.is_none()
                    && j.limit.lower == j.limit.upper
                    && j.limit.lower.is_finite() =>
            {
                // a "moving" joint pinned by its limits: constant at that position
                let pinned = ChainJoint {
                    pre: Isometry3::identity(),
                    axis: joint_axis(j)?,
                    motion: if j.joint_type == T::Prismatic {
                        Motion::Prismatic
                    } else {
                        Motion::Revolute
                    },
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                };
                acc = acc * origin * pinned.motion_transform(j.limit.lower);
                if let Some(t) = sensor.as_mut() {
                    *t *= pinned.motion_transform(j.limit.lower);
                }
                if j.child.link == SENSOR_FRAME {
                    sensor = Some(Isometry3::identity());
                }
            }
            (_, None) => {
                return Err(bad(
                    &j.name,
                    "a moving joint that is not an arm joint lies on the base→hand chain",
                ))
            }
            (_, Some(_)) => return Err(bad(&j.name, "unsupported joint type for an arm joint")),
        }
    }
    let found = joints.len();
    let joints: [ChainJoint; 5] = joints.try_into().map_err(|_| {
        KinematicsError::NoChain(format!(
            "found {found} of the 5 arm joints between {BASE_FRAME:?} and {HAND_FRAME:?}"
        ))
    })?;
    Ok(Chain {
        joints,
        tip: acc,
        sensor_to_hand: sensor,
    })
}
