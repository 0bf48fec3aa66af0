//! Which detected person is the receiver, and keeping that choice while they stay in view.
//!
//! Among several people the receiver is the *preferred* candidate: the nearest one for 3-D
//! boxes, the largest and most central one for image boxes. Once chosen it is followed by its
//! detection id (or, for detectors that give no stable id, by overlap with its last box), so
//! the choice does not jump to a bystander who comes closer or to a passer-by in a frame where
//! the receiver is missing. Only after the receiver has been out of view for `reacquire_after`
//! seconds is a new one chosen.

use serde::{Deserialize, Serialize};

/// A person detection that can be the receiver.
pub trait Candidate: Clone {
    /// The detector's id (empty if it gives none).
    fn id(&self) -> &str;
    /// Higher = a better receiver when choosing afresh.
    fn preference(&self) -> f64;
    /// Whether this detection is plausibly the same person as `previous` (used when ids are
    /// missing or change).
    fn same_person(&self, previous: &Self) -> bool;
}

/// Tracking parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingParams {
    /// Seconds the tracked receiver may be out of view before another person is chosen.
    pub reacquire_after: f64,
    /// 3-D: a detection within this distance (m) of the last receiver position is the same person.
    pub association_gate: f64,
    /// 2-D: a box overlapping the last receiver box by at least this IoU is the same person.
    pub min_iou: f64,
    /// 3-D: people farther than this (m, horizontal, robot frame) are not receivers.
    pub max_receiver_distance: f64,
}

impl Default for TrackingParams {
    fn default() -> Self {
        TrackingParams {
            reacquire_after: 0.5,
            association_gate: 0.6,
            min_iou: 0.3,
            max_receiver_distance: 3.0,
        }
    }
}

/// The tracker's answer for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// The tracked receiver is candidate `i`.
    Tracked(usize),
    /// A (new) receiver was chosen: candidate `i`. The previous one, if any, was dropped.
    Acquired(usize),
    /// The tracked receiver is not in this frame (the others are not it).
    Missing,
    /// Nobody to track.
    None,
}

impl Choice {
    pub fn index(self) -> Option<usize> {
        match self {
            Choice::Tracked(i) | Choice::Acquired(i) => Some(i),
            Choice::Missing | Choice::None => None,
        }
    }
}

/// Follows one receiver over frames.
#[derive(Debug, Clone)]
pub struct ReceiverTracker<C> {
    current: Option<C>,
    last_seen: f64,
    reacquire_after: f64,
}

impl<C: Candidate> ReceiverTracker<C> {
    pub fn new(reacquire_after: f64) -> Self {
        ReceiverTracker {
            current: None,
            last_seen: f64::NEG_INFINITY,
            reacquire_after,
        }
    }

    /// The receiver as last seen.
    pub fn current(&self) -> Option<&C> {
        self.current.as_ref()
    }

    /// Time the receiver was last seen (`-inf` if never).
    pub fn last_seen(&self) -> f64 {
        self.last_seen
    }

    /// Forgets the receiver.
    pub fn reset(&mut self) {
        self.current = None;
        self.last_seen = f64::NEG_INFINITY;
    }

    /// Picks the receiver among this frame's candidates at time `t` (s).
    pub fn update(&mut self, t: f64, candidates: &[C]) -> Choice {
        if let Some(cur) = &self.current {
            let by_id = (!cur.id().is_empty())
                .then(|| candidates.iter().position(|c| c.id() == cur.id()))
                .flatten();
            let by_overlap = || {
                candidates
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.same_person(cur))
                    // An id the detector gives another person is not this receiver.
                    .filter(|(_, c)| cur.id().is_empty() || c.id().is_empty() || c.id() == cur.id())
                    .max_by(|a, b| a.1.preference().total_cmp(&b.1.preference()))
                    .map(|(i, _)| i)
            };
            if let Some(i) = by_id.or_else(by_overlap) {
                self.current = Some(candidates[i].clone());
                self.last_seen = t;
                return Choice::Tracked(i);
            }
            if t - self.last_seen < self.reacquire_after {
                return Choice::Missing;
            }
        }
        let best = candidates
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.preference().total_cmp(&b.1.preference()))
            .map(|(i, _)| i);
        match best {
            Some(i) => {
                self.current = Some(candidates[i].clone());
                self.last_seen = t;
                Choice::Acquired(i)
            }
            None => {
                if self.current.is_some() {
                    Choice::Missing
                } else {
                    Choice::None
                }
            }
        }
    }
}

/// A person box in the robot frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Person3d {
    pub id: String,
    pub score: f64,
    /// Box centre (m, robot frame).
    pub center: [f64; 3],
    /// Box size x, y, z (m).
    pub size: [f64; 3],
    pub gate: f64,
}

impl Candidate for Person3d {
    fn id(&self) -> &str {
        &self.id
    }
    /// Nearest first.
    fn preference(&self) -> f64 {
        -self.center[0].hypot(self.center[1])
    }
    fn same_person(&self, previous: &Self) -> bool {
        let d = (self.center[0] - previous.center[0]).hypot(self.center[1] - previous.center[1]);
        d <= self.gate
    }
}

/// A person box in the image (pixels).
#[derive(Debug, Clone, PartialEq)]
pub struct Person2d {
    pub id: String,
    pub score: f64,
    /// Box centre (px).
    pub center: [f64; 2],
    /// Box width, height (px).
    pub size: [f64; 2],
    /// Image width, height (px); zeros if unknown.
    pub image: [f64; 2],
    pub min_iou: f64,
}

impl Person2d {
    /// `[u0, v0, u1, v1]`.
    pub fn corners(&self) -> [f64; 4] {
        [
            self.center[0] - self.size[0] / 2.0,
            self.center[1] - self.size[1] / 2.0,
            self.center[0] + self.size[0] / 2.0,
            self.center[1] + self.size[1] / 2.0,
        ]
    }

    pub fn iou(&self, other: &Person2d) -> f64 {
        let (a, b) = (self.corners(), other.corners());
        let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
        let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
        let inter = w * h;
        let union = self.size[0] * self.size[1] + other.size[0] * other.size[1] - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

impl Candidate for Person2d {
    fn id(&self) -> &str {
        &self.id
    }
    /// Largest, then most central: area (as a fraction of the image when its size is known)
    /// discounted by up to half for a box at the image corner.
    fn preference(&self) -> f64 {
        let area = self.size[0] * self.size[1];
        if self.image[0] > 0.0 && self.image[1] > 0.0 {
            let half_diag = 0.5 * self.image[0].hypot(self.image[1]);
            let off =
                (self.center[0] - self.image[0] / 2.0).hypot(self.center[1] - self.image[1] / 2.0);
            area / (self.image[0] * self.image[1]) * (1.0 - 0.5 * (off / half_diag).min(1.0))
        } else {
            area
        }
    }
    fn same_person(&self, previous: &Self) -> bool {
        self.iou(previous) >= self.min_iou
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p3(id: &str, x: f64, y: f64) -> Person3d {
        Person3d {
            id: id.into(),
            score: 0.9,
            center: [x, y, 0.9],
            size: [0.3, 0.5, 1.7],
            gate: 0.6,
        }
    }

    #[test]
    fn nearest_is_chosen_then_followed_by_id_even_when_someone_comes_closer() {
        let mut t = ReceiverTracker::new(0.5);
        assert_eq!(
            t.update(0.0, &[p3("a", 2.0, 0.0), p3("b", 1.2, 0.3)]),
            Choice::Acquired(1)
        );
        // "a" walks closer than "b": the choice stays with "b".
        assert_eq!(
            t.update(0.1, &[p3("a", 0.9, 0.0), p3("b", 1.2, 0.3)]),
            Choice::Tracked(1)
        );
        // "b" missing in one frame: nobody else is taken.
        assert_eq!(t.update(0.2, &[p3("a", 0.9, 0.0)]), Choice::Missing);
        assert_eq!(t.current().unwrap().id, "b");
        // Gone for longer than reacquire_after: "a" becomes the receiver.
        assert_eq!(t.update(0.8, &[p3("a", 0.9, 0.0)]), Choice::Acquired(0));
        assert_eq!(t.current().unwrap().id, "a");
    }

    #[test]
    fn without_ids_the_receiver_is_followed_by_position() {
        let mut t = ReceiverTracker::new(0.5);
        assert_eq!(
            t.update(0.0, &[p3("", 1.0, 0.0), p3("", 1.5, 1.0)]),
            Choice::Acquired(0)
        );
        // The receiver steps back 0.3 m; the other person is nearer now but far from the track.
        assert_eq!(
            t.update(0.1, &[p3("", 1.3, 0.0), p3("", 1.1, 1.0)]),
            Choice::Tracked(0)
        );
        // A detection whose id belongs to someone else is not the receiver even if close.
        let mut t = ReceiverTracker::new(0.5);
        t.update(0.0, &[p3("a", 1.0, 0.0)]);
        assert_eq!(t.update(0.1, &[p3("b", 1.05, 0.0)]), Choice::Missing);
    }

    #[test]
    fn image_boxes_prefer_large_and_central_and_track_by_overlap() {
        let b = |id: &str, u: f64, w: f64, h: f64| Person2d {
            id: id.into(),
            score: 0.9,
            center: [u, 240.0],
            size: [w, h],
            image: [640.0, 480.0],
            min_iou: 0.3,
        };
        let mut t = ReceiverTracker::new(0.5);
        // Same size: the central one.
        assert_eq!(
            t.update(0.0, &[b("", 40.0, 80.0, 300.0), b("", 320.0, 80.0, 300.0)]),
            Choice::Acquired(1)
        );
        // Tracked by overlap when it drifts; a larger box elsewhere does not steal it.
        assert_eq!(
            t.update(
                0.1,
                &[b("", 100.0, 200.0, 400.0), b("", 330.0, 80.0, 300.0)]
            ),
            Choice::Tracked(1)
        );
        assert!(b("", 0.0, 10.0, 10.0).iou(&b("", 100.0, 10.0, 10.0)) == 0.0);
    }
}
