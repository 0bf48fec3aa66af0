//! A TF buffer as the context estimator needs it: the newest transform of each edge of the
//! tree received on `/tf` and `/tf_static`, and lookups of a frame in another by chaining
//! them (as `tf2::BufferCore::lookupTransform` at "latest" does). No interpolation in time:
//! a body frame is used as last broadcast, and its stamp says how old it is.

use std::collections::HashMap;

use hsr_handover_msgs::{geometry_msgs::TransformStamped, tf2_msgs::TFMessage};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// One edge: the child's pose in the parent, and when it was broadcast (s).
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    pose: Isometry3<f64>,
    stamp: f64,
}

/// The newest transform per child frame.
#[derive(Debug, Clone, Default)]
pub struct TfBuffer {
    edges: HashMap<String, Edge>,
}

/// A frame's pose in another, and the stamp of the oldest edge it was chained from (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub pose: Isometry3<f64>,
    pub stamp: f64,
}

fn edge(t: &TransformStamped) -> Result<(String, Edge), String> {
    let (parent, child) = (
        t.header.frame_id.trim_start_matches('/'),
        t.child_frame_id.trim_start_matches('/'),
    );
    if parent.is_empty() || child.is_empty() {
        return Err("a transform with an empty frame id".into());
    }
    if parent == child {
        return Err(format!("a transform from {parent} to itself"));
    }
    let (v, q) = (&t.transform.translation, &t.transform.rotation);
    let all = [v.x, v.y, v.z, q.x, q.y, q.z, q.w];
    if !all.iter().all(|x| x.is_finite()) {
        return Err(format!("the transform {parent} -> {child} is not finite"));
    }
    let q = Quaternion::new(q.w, q.x, q.y, q.z);
    let norm = q.norm();
    if !(0.9..=1.1).contains(&norm) {
        return Err(format!(
            "the transform {parent} -> {child} has a rotation of norm {norm:.3}, not a unit quaternion"
        ));
    }
    let pose = Isometry3::from_parts(
        Translation3::new(v.x, v.y, v.z),
        UnitQuaternion::from_quaternion(q),
    );
    let stamp = t.header.stamp.sec as f64 + t.header.stamp.nanosec as f64 * 1e-9;
    Ok((
        child.to_string(),
        Edge {
            parent: parent.to_string(),
            pose,
            stamp,
        },
    ))
}

impl TfBuffer {
    /// Takes a `/tf` or `/tf_static` message: every valid transform replaces its child's
    /// edge (a static one is stamped `+inf`: never old). Returns the reasons the others were
    /// refused; a refused transform changes nothing.
    pub fn insert(&mut self, msg: &TFMessage, is_static: bool) -> Vec<String> {
        let mut refused = vec![];
        for t in &msg.transforms {
            match edge(t) {
                Ok((child, mut e)) => {
                    if is_static {
                        e.stamp = f64::INFINITY;
                    }
                    self.edges.insert(child, e);
                }
                Err(reason) => refused.push(reason),
            }
        }
        refused
    }

    /// Sets the edge `parent → child` (the child's pose in the parent), broadcast at `stamp`
    /// (s; `+inf` for a static one), as a robot_state_publisher's transform would.
    pub fn set(&mut self, parent: &str, child: &str, pose: Isometry3<f64>, stamp: f64) {
        self.edges.insert(
            child.to_string(),
            Edge {
                parent: parent.to_string(),
                pose,
                stamp,
            },
        );
    }

    /// `frame`'s pose in `root`, if the received edges connect them (`frame` below `root`
    /// in the tree, or both below a common ancestor).
    pub fn lookup(&self, root: &str, frame: &str) -> Option<Lookup> {
        let up = |start: &str| {
            let mut link = start.to_string();
            // the chain from `link` up to the tree's root: (frame, pose in it, oldest stamp)
            let mut chain = vec![(link.clone(), Isometry3::identity(), f64::INFINITY)];
            let mut pose = Isometry3::identity();
            let mut stamp = f64::INFINITY;
            for _ in 0..=self.edges.len() {
                let Some(e) = self.edges.get(&link) else {
                    break;
                };
                pose = e.pose * pose;
                stamp = stamp.min(e.stamp);
                link = e.parent.clone();
                chain.push((link.clone(), pose, stamp));
            }
            chain
        };
        let from_frame = up(frame);
        let from_root = up(root);
        for (anc, pose_f, stamp_f) in &from_frame {
            if let Some((_, pose_r, stamp_r)) = from_root.iter().find(|(a, _, _)| a == anc) {
                return Some(Lookup {
                    pose: pose_r.inverse() * pose_f,
                    stamp: stamp_f.min(*stamp_r),
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsr_handover_msgs::{builtin_interfaces::Time, geometry_msgs::Transform, std_msgs::Header};

    fn tf(parent: &str, child: &str, xyz: [f64; 3], yaw: f64, t: f64) -> TransformStamped {
        let mut tr = Transform::default();
        (tr.translation.x, tr.translation.y, tr.translation.z) = (xyz[0], xyz[1], xyz[2]);
        (tr.rotation.z, tr.rotation.w) = ((yaw / 2.0).sin(), (yaw / 2.0).cos());
        TransformStamped {
            header: Header::new(parent, Time::from_secs_f64(t)),
            child_frame_id: child.into(),
            transform: tr,
        }
    }

    #[test]
    fn chains_edges_across_a_common_ancestor_and_refuses_bad_ones() {
        let mut b = TfBuffer::default();
        let refused = b.insert(
            &TFMessage {
                transforms: vec![
                    tf(
                        "odom",
                        "base_footprint",
                        [1.0, 0.0, 0.0],
                        std::f64::consts::FRAC_PI_2,
                        5.0,
                    ),
                    tf("odom", "camera", [0.0, 0.0, 1.0], 0.0, 6.0),
                    tf("camera", "body_a", [2.0, 0.0, -1.0], 0.0, 4.0),
                    tf("camera", "bad", [f64::NAN, 0.0, 0.0], 0.0, 4.0),
                    tf("", "empty", [0.0; 3], 0.0, 4.0),
                ],
            },
            false,
        );
        assert_eq!(refused.len(), 2, "{refused:?}");
        // body_a is at odom (2, 0, 0); base_footprint at odom (1, 0, 0) facing +y:
        // in base_footprint the body is 1 m to the right (-y)
        let l = b.lookup("base_footprint", "body_a").unwrap();
        let p = l.pose.translation.vector;
        assert!(
            (p - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12,
            "{p}"
        );
        assert_eq!(l.stamp, 4.0);
        assert!(b.lookup("base_footprint", "bad").is_none());
        assert!(b.lookup("base_footprint", "nowhere").is_none());
        // a static edge is never old; a newer broadcast replaces an edge
        b.insert(
            &TFMessage {
                transforms: vec![tf("camera", "body_a", [3.0, 0.0, -1.0], 0.0, 7.0)],
            },
            false,
        );
        b.insert(
            &TFMessage {
                transforms: vec![tf("odom", "camera", [0.0, 0.0, 1.0], 0.0, 0.0)],
            },
            true,
        );
        let l = b.lookup("base_footprint", "body_a").unwrap();
        assert!((l.pose.translation.vector.y + 2.0).abs() < 1e-12);
        assert_eq!(l.stamp, 5.0);
    }
}
