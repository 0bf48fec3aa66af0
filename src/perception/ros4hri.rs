//! ROS4HRI (REP 155) input: the bodies a human perception pipeline (`hri_fullbody` or any
//! REP 155 detector) tracks, as the context estimator sees them.
//!
//! - `/humans/bodies/tracked` (`hri_msgs/IdsList`): which bodies exist; a body not in the
//!   newest list is gone (its posture and frames are forgotten).
//! - `/humans/bodies/<id>/posture` (`hri_msgs/BodyPosture`): STANDING, SITTING, LAYING are
//!   the suite's three postures; CROUCHING counts as sitting (a low body: the hand-over point
//!   of a seated receiver suits it); OTHER says nothing.
//! - `/tf`, `/tf_static`: the body's frames. `body_<id>` gives its position in the robot
//!   frame, `head_<id>` its height (stature: the head frame, at the eyes, over
//!   [`Ros4HriParams::eye_height_fraction`]; only while standing), `l_wrist_<id>` /
//!   `r_wrist_<id>` its hands (held out toward the robot: [`Ros4HriParams::reach_out`]).
//!
//! This module keeps that state and turns it into [`Body`] observations; which body is the
//! receiver and how its posture is fused with the boxes' evidence is
//! `estimation`'s job.

use std::collections::HashMap;

use hsr_handover_msgs::{
    hri_msgs::{BodyPosture, IdsList},
    tf2_msgs::TFMessage,
};
use serde::{Deserialize, Serialize};

use crate::perception::{posture::Posture, tf_buffer::TfBuffer};

/// How ROS4HRI input counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros4HriParams {
    /// Probability the estimator gives a body's stated posture being right (the rest is
    /// spread over the others): how far `BodyPosture` is trusted against the boxes.
    pub posture_confidence: f64,
    /// Weight of one second of `BodyPosture` against one second of boxes (0.5: where a
    /// confident box and the detector's label disagree, the box leads).
    pub posture_weight: f64,
    /// A body frame older than this (s) is not used (the detector lost it).
    pub max_frame_age: f64,
    /// Standing eye height as a fraction of stature: the head frame (REP 155: between the
    /// eyes) over it is the stature. 0.936 (Drillis and Contini, 1966, as tabulated in
    /// Winter, *Biomechanics and Motor Control of Human Movement*).
    pub eye_height_fraction: f64,
    /// A wrist this far ahead of the body frame toward the robot (m, horizontally) is held
    /// out: the receiver reaches for the object (a hand hanging by the side is about 0.1 m
    /// ahead at most, an arm held out 0.3-0.6 m).
    pub reach_out: f64,
    /// ...for this long (s), so a swinging arm is not a reach.
    pub reach_out_dwell: f64,
}

impl Default for Ros4HriParams {
    fn default() -> Self {
        Ros4HriParams {
            posture_confidence: 0.8,
            posture_weight: 0.5,
            max_frame_age: 0.5,
            eye_height_fraction: 0.936,
            reach_out: 0.25,
            reach_out_dwell: 0.3,
        }
    }
}

impl Ros4HriParams {
    pub fn validate(&self) -> Result<(), String> {
        let k = self.posture_confidence;
        if !(k.is_finite() && (1.0 / 3.0..1.0).contains(&k)) {
            return Err(format!(
                "ros4hri.posture_confidence must be in [1/3, 1), got {k}"
            ));
        }
        if !(self.posture_weight.is_finite() && self.posture_weight >= 0.0) {
            return Err("ros4hri.posture_weight must be ≥ 0".into());
        }
        if !(self.max_frame_age.is_finite() && self.max_frame_age > 0.0) {
            return Err("ros4hri.max_frame_age must be > 0".into());
        }
        let f = self.eye_height_fraction;
        if !(f.is_finite() && (0.8..1.0).contains(&f)) {
            return Err(format!(
                "ros4hri.eye_height_fraction must be in [0.8, 1), got {f}"
            ));
        }
        if !(self.reach_out.is_finite() && self.reach_out > 0.0) {
            return Err(format!(
                "ros4hri.reach_out must be > 0, got {}",
                self.reach_out
            ));
        }
        if !(self.reach_out_dwell.is_finite() && self.reach_out_dwell >= 0.0) {
            return Err(format!(
                "ros4hri.reach_out_dwell must be ≥ 0, got {}",
                self.reach_out_dwell
            ));
        }
        Ok(())
    }
}

/// The suite's posture for a `BodyPosture` value (`None`: says nothing).
pub fn posture_of(msg: &BodyPosture) -> Option<Posture> {
    match msg.posture {
        BodyPosture::STANDING => Some(Posture::Standing),
        BodyPosture::SITTING | BodyPosture::CROUCHING => Some(Posture::Sitting),
        BodyPosture::LAYING => Some(Posture::Lying),
        _ => None,
    }
}

/// One tracked body as seen now.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The REP 155 body id.
    pub id: String,
    /// `body_<id>` in the robot frame (m), if its frame is fresh.
    pub position: Option<[f64; 3]>,
    /// The posture the detector states, if any.
    pub posture: Option<Posture>,
    /// Height of `head_<id>` above the robot frame's ground (m), if fresh.
    pub head_height: Option<f64>,
    /// `l_wrist_<id>`, `r_wrist_<id>` in the robot frame (m), those that are fresh.
    pub wrists: Vec<[f64; 3]>,
}

/// The REP 155 bodies: tracked ids, their stated postures, the TF tree.
#[derive(Debug, Clone, Default)]
pub struct Bodies {
    tracked: Vec<String>,
    postures: HashMap<String, Posture>,
    tf: TfBuffer,
}

/// An id usable in a topic name and a frame name (REP 155: `[a-z0-9]`-ish; a detector that
/// sends slashes or spaces would make the per-body topics unresolvable).
pub fn valid_id(id: &str) -> bool {
    !id.is_empty() && id.len() <= 64 && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Bodies {
    /// A new `/humans/bodies/tracked` list: returns `(appeared, gone)` ids. Ids that cannot
    /// name a topic are skipped (their names are returned in the third list).
    pub fn set_tracked(&mut self, msg: &IdsList) -> (Vec<String>, Vec<String>, Vec<String>) {
        let (ok, bad): (Vec<String>, Vec<String>) =
            msg.ids.iter().cloned().partition(|id| valid_id(id));
        let appeared: Vec<String> = ok
            .iter()
            .filter(|id| !self.tracked.contains(id))
            .cloned()
            .collect();
        let gone: Vec<String> = self
            .tracked
            .iter()
            .filter(|id| !ok.contains(id))
            .cloned()
            .collect();
        for id in &gone {
            self.postures.remove(id);
        }
        self.tracked = ok;
        self.tracked.dedup();
        (appeared, gone, bad)
    }

    /// The ids tracked now.
    pub fn tracked(&self) -> &[String] {
        &self.tracked
    }

    /// A body's `BodyPosture`; ignored for a body not tracked.
    pub fn set_posture(&mut self, id: &str, msg: &BodyPosture) {
        if !self.tracked.iter().any(|t| t == id) {
            return;
        }
        match posture_of(msg) {
            Some(p) => self.postures.insert(id.to_string(), p),
            None => self.postures.remove(id),
        };
    }

    /// A `/tf` (or `/tf_static`) message; returns why transforms were refused.
    pub fn add_tf(&mut self, msg: &TFMessage, is_static: bool) -> Vec<String> {
        self.tf.insert(msg, is_static)
    }

    /// The tracked bodies at time `now` (s, the transforms' clock), positions in
    /// `robot_frame`.
    pub fn bodies(&self, now: f64, robot_frame: &str, p: &Ros4HriParams) -> Vec<Body> {
        let fresh = |frame: String| {
            self.tf
                .lookup(robot_frame, &frame)
                .filter(|l| now - l.stamp <= p.max_frame_age)
                .map(|l| l.pose.translation.vector)
        };
        self.tracked
            .iter()
            .map(|id| Body {
                id: id.clone(),
                position: fresh(format!("body_{id}")).map(|v| [v.x, v.y, v.z]),
                posture: self.postures.get(id).copied(),
                head_height: fresh(format!("head_{id}")).map(|v| v.z),
                wrists: ["l", "r"]
                    .iter()
                    .filter_map(|s| fresh(format!("{s}_wrist_{id}")))
                    .map(|v| [v.x, v.y, v.z])
                    .collect(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsr_handover_msgs::{
        builtin_interfaces::Time,
        geometry_msgs::{Transform, TransformStamped},
        std_msgs::Header,
    };

    fn tf(parent: &str, child: &str, xyz: [f64; 3], t: f64) -> TransformStamped {
        let mut tr = Transform::default();
        (tr.translation.x, tr.translation.y, tr.translation.z) = (xyz[0], xyz[1], xyz[2]);
        tr.rotation.w = 1.0;
        TransformStamped {
            header: Header::new(parent, Time::from_secs_f64(t)),
            child_frame_id: child.into(),
            transform: tr,
        }
    }

    fn ids(list: &[&str]) -> IdsList {
        IdsList {
            header: Header::default(),
            ids: list.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn bodies_appear_and_go_with_their_frames_and_postures() {
        let mut b = Bodies::default();
        let p = Ros4HriParams::default();
        let (appeared, gone, bad) = b.set_tracked(&ids(&["abc", "x/y", "def"]));
        assert_eq!(
            (appeared, gone, bad),
            (vec!["abc".into(), "def".into()], vec![], vec!["x/y".into()])
        );
        b.add_tf(
            &TFMessage {
                transforms: vec![
                    tf("base_footprint", "camera", [0.1, 0.0, 1.0], f64::INFINITY),
                    tf("camera", "body_abc", [1.4, 0.2, -0.1], 10.0),
                    tf("camera", "head_abc", [1.4, 0.2, 0.55], 10.0),
                    tf("camera", "body_def", [3.0, 0.0, -0.1], 9.0),
                ],
            },
            false,
        );
        b.set_posture(
            "abc",
            &BodyPosture {
                header: Header::default(),
                posture: BodyPosture::STANDING,
            },
        );
        b.set_posture(
            "def",
            &BodyPosture {
                header: Header::default(),
                posture: BodyPosture::CROUCHING,
            },
        );
        b.set_posture(
            "ghost",
            &BodyPosture {
                header: Header::default(),
                posture: BodyPosture::LAYING,
            },
        );
        let now = b.bodies(10.2, "base_footprint", &p);
        assert_eq!(now.len(), 2);
        let abc = &now[0];
        let pos = abc.position.unwrap();
        assert!(
            (pos[0] - 1.5).abs() < 1e-12 && (pos[2] - 0.9).abs() < 1e-12,
            "{pos:?}"
        );
        assert!((abc.head_height.unwrap() - 1.55).abs() < 1e-12);
        assert_eq!(abc.posture, Some(Posture::Standing));
        // body_def's frame is 1.2 s old: not used; crouching counts as sitting
        assert_eq!(now[1].position, None);
        assert_eq!(now[1].posture, Some(Posture::Sitting));
        // abc leaves: its posture is forgotten, and coming back it has none until told
        let (_, gone, _) = b.set_tracked(&ids(&["def"]));
        assert_eq!(gone, vec!["abc".to_string()]);
        b.set_tracked(&ids(&["def", "abc"]));
        let again = b.bodies(10.2, "base_footprint", &p);
        assert_eq!(again[1].id, "abc");
        assert_eq!(again[1].posture, None);
        // OTHER says nothing
        b.set_posture(
            "def",
            &BodyPosture {
                header: Header::default(),
                posture: BodyPosture::OTHER,
            },
        );
        assert_eq!(b.bodies(10.2, "base_footprint", &p)[0].posture, None);
        assert!(Ros4HriParams {
            posture_confidence: 1.0,
            ..p
        }
        .validate()
        .is_err());
    }
}
