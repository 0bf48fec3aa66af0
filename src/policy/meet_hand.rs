//! Meeting a receiver who is already reaching out: the hand-over point moves to their hand.
//!
//! A person who holds out their hand before the robot arrives has said where they want the
//! object; presenting it at the policy's point instead makes them move their hand to it.
//! Where a wrist is perceived (REP 155 `l_wrist_<id>` / `r_wrist_<id>`,
//! `crate::perception::estimation`), `hsr_handover_msgs/ReceiverContext.context` carries
//! it after the policy's entries:
//!
//! | label          | meaning                                                                 |
//! |----------------|-------------------------------------------------------------------------|
//! | `hand_x`, `hand_y`, `hand_z` | the receiver's foremost wrist in the context's frame (m); NaN = no wrist perceived |
//! | `reaching_out` | 1 if that wrist is held out toward the robot (ahead of the body), 0 if not, NaN = unknown |
//!
//! The policy does not condition on them (its feature maps read the first
//! [`CONTEXT_DIM`](super::context::CONTEXT_DIM) entries). When the receiver reaches out,
//! [`meet`] replaces the plan's goal by the hand, kept within [`MeetHand::max_shift`] of the
//! policy's point and within [`MeetHand::height`]; tau and the shape stay the policy's. A
//! hand nearer the robot than the policy's point is met sooner; one farther away (held out
//! less far than the policy would present) later, by the extra way at the speed allowed
//! near the person: the robot does not hurry near someone to save time. The executor then
//! checks the
//! plan as any other (joint limits, reach, speed near the person, separation, the arm's
//! clearance from the receiver's body): a hand it cannot reach is refused there, with the
//! reason, not presented elsewhere.

use nalgebra::Vector3;

use super::upper_level::{apply_motion, Plan, PolicyError};
use crate::skill::dmp::PositionDmp;

/// Labels of the hand entries, after the policy's context entries.
pub const HAND_LABELS: [&str; 4] = ["hand_x", "hand_y", "hand_z", "reaching_out"];

/// The receiver's perceived hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hand {
    /// In the context's frame (`base_footprint`), m.
    pub position: Vector3<f64>,
    /// Held out toward the robot.
    pub reaching_out: bool,
}

/// The hand entries of a context message (NaN where nothing is perceived).
pub fn hand_entries(hand: Option<&Hand>) -> [f64; 4] {
    match hand {
        Some(h) => [
            h.position.x,
            h.position.y,
            h.position.z,
            if h.reaching_out { 1.0 } else { 0.0 },
        ],
        None => [f64::NAN; 4],
    }
}

/// The hand a labelled context vector carries: `None` without the entries or with any of
/// the position NaN. A non-finite (inf) or partial position, or a `reaching_out` other than
/// 0, 1 or NaN, is an error.
pub fn hand_from_labelled(values: &[f64], labels: &[String]) -> Result<Option<Hand>, String> {
    let get = super::context::labelled(values, labels).map_err(|e| e.to_string())?;
    let entries: Vec<Option<f64>> = HAND_LABELS.iter().map(|l| get(l)).collect();
    let xyz: Vec<f64> = entries[..3].iter().map(|v| v.unwrap_or(f64::NAN)).collect();
    if xyz.iter().all(|v| v.is_nan()) {
        return Ok(None);
    }
    if !xyz.iter().all(|v| v.is_finite()) {
        return Err(format!(
            "hand position ({}, {}, {}) is not finite",
            xyz[0], xyz[1], xyz[2]
        ));
    }
    let reaching_out = match entries[3] {
        None => false,
        Some(v) if v.is_nan() || v == 0.0 => false,
        Some(1.0) => true,
        Some(v) => return Err(format!("reaching_out is {v}, not 0, 1 or NaN")),
    };
    Ok(Some(Hand {
        position: Vector3::new(xyz[0], xyz[1], xyz[2]),
        reaching_out,
    }))
}

/// How far the hand-over point may follow a hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeetHand {
    /// At most this far from the policy's point (m): a hand farther away (a wave, a wrist
    /// frame on the wrong body) moves the point this far toward it.
    pub max_shift: f64,
    /// Heights the point may be moved to (m above the floor).
    pub height: [f64; 2],
}

impl Default for MeetHand {
    fn default() -> Self {
        MeetHand {
            max_shift: 0.4,
            height: [0.3, 1.5],
        }
    }
}

impl MeetHand {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.max_shift.is_finite() && self.max_shift >= 0.0) {
            return Err(format!(
                "meet_hand.max_shift must be ≥ 0, got {}",
                self.max_shift
            ));
        }
        let [lo, hi] = self.height;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "meet_hand.height must be [low, high] with low < high, got [{lo}, {hi}]"
            ));
        }
        Ok(())
    }

    /// Where the point goes for a hand held out at `hand` when the policy's point is `at`.
    pub fn target(&self, at: &Vector3<f64>, hand: &Vector3<f64>) -> Vector3<f64> {
        let mut to = *hand;
        to.z = to.z.clamp(self.height[0], self.height[1]);
        let d = to - at;
        if d.norm() > self.max_shift {
            at + d * (self.max_shift / d.norm())
        } else {
            to
        }
    }
}

/// A plan met at the hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Met {
    pub plan: Plan,
    /// The policy's point it replaced.
    pub policy_goal: Vector3<f64>,
    /// The hand was farther than `max_shift` (or outside the heights): the point stopped
    /// short of it.
    pub limited: bool,
}

/// `plan` with its goal at the receiver's hand if they reach out (see the module);
/// `None` if they do not. `dmp` is the demonstrated DMP the plan was made from.
pub fn meet(
    plan: &Plan,
    dmp: &PositionDmp,
    hand: Option<&Hand>,
    cfg: &MeetHand,
) -> Result<Option<Met>, PolicyError> {
    let Some(hand) = hand.filter(|h| h.reaching_out) else {
        return Ok(None);
    };
    let at = plan.motion.goal;
    let target = cfg.target(&at, &hand.position);
    let mut out = plan.clone();
    out.motion.goal = target;
    out.dmp = apply_motion(dmp, &out.motion)?;
    Ok(Some(Met {
        plan: out,
        policy_goal: at,
        limited: (target - hand.position).norm() > 1e-9,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(extra: &[&str]) -> Vec<String> {
        super::super::context::CONTEXT_LABELS
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn hand_entries_round_trip_and_bad_ones_are_refused() {
        let base = [0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, f64::NAN, f64::NAN];
        let l = labels(&HAND_LABELS);
        let hand = Hand {
            position: Vector3::new(0.7, 0.05, 0.95),
            reaching_out: true,
        };
        let v: Vec<f64> = base
            .iter()
            .chain(&hand_entries(Some(&hand)))
            .copied()
            .collect();
        assert_eq!(hand_from_labelled(&v, &l).unwrap(), Some(hand));
        // nothing perceived, or a context from before hands: no hand
        let none: Vec<f64> = base.iter().chain(&hand_entries(None)).copied().collect();
        assert_eq!(hand_from_labelled(&none, &l).unwrap(), None);
        assert_eq!(hand_from_labelled(&base, &labels(&[])).unwrap(), None);
        // a wrist seen, not held out
        let mut down = v.clone();
        down[base.len() + 3] = 0.0;
        assert!(!hand_from_labelled(&down, &l).unwrap().unwrap().reaching_out);
        // bad input: refused with the reason
        let mut inf = v.clone();
        inf[base.len() + 1] = f64::INFINITY;
        assert!(hand_from_labelled(&inf, &l)
            .unwrap_err()
            .contains("not finite"));
        let mut half = v.clone();
        half[base.len() + 2] = f64::NAN;
        assert!(hand_from_labelled(&half, &l).is_err());
        let mut two = v.clone();
        two[base.len() + 3] = 2.0;
        assert!(hand_from_labelled(&two, &l)
            .unwrap_err()
            .contains("reaching_out"));
        assert!(hand_from_labelled(&v[..5], &l).is_err());
    }

    #[test]
    fn the_point_follows_the_hand_within_its_limits() {
        let cfg = MeetHand::default();
        let at = Vector3::new(0.5, 0.0, 0.7);
        let near = Vector3::new(0.62, 0.1, 0.85);
        assert_eq!(cfg.target(&at, &near), near);
        // a hand 1 m away: 0.4 m toward it
        let far = Vector3::new(1.5, 0.0, 0.7);
        let t = cfg.target(&at, &far);
        assert!((t - Vector3::new(0.9, 0.0, 0.7)).norm() < 1e-12, "{t}");
        // a wrist frame on the floor: not lower than 0.3 m
        let low = Vector3::new(0.5, 0.0, 0.05);
        assert!((cfg.target(&at, &low).z - 0.3).abs() < 1e-12);
        assert!(MeetHand {
            max_shift: f64::NAN,
            ..cfg
        }
        .validate()
        .is_err());
        assert!(MeetHand {
            height: [1.0, 0.5],
            ..cfg
        }
        .validate()
        .is_err());
    }

    #[test]
    fn a_plan_meets_a_hand_held_out_and_keeps_its_speed() {
        use crate::{perception::posture::Posture, policy::context::HandoverContext};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let policy = super::super::upper_level::LinearPolicy::load(
            &root.join("params/models/handover_policy.yaml"),
        )
        .unwrap();
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(&policy.dmp_path)
            .unwrap()
            .0
            .position()
            .clone();
        let ctx = HandoverContext {
            posture: Posture::Standing,
            receiver: nalgebra::Vector2::new(1.0, 0.078),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        let plan = policy.plan(&dmp, &ctx).unwrap();
        let hand = Hand {
            position: Vector3::new(0.62, 0.15, 0.92),
            reaching_out: true,
        };
        let cfg = MeetHand::default();
        let met = meet(&plan, &dmp, Some(&hand), &cfg).unwrap().unwrap();
        assert!((met.plan.dmp.goal() - hand.position).norm() < 1e-9);
        assert_eq!(met.policy_goal, plan.motion.goal);
        assert!(!met.limited);
        assert_eq!(met.plan.motion.tau, plan.motion.tau);
        assert_eq!(met.plan.omega, plan.omega, "omega stays the policy's");
        // a wrist seen but not held out, or none: the policy's plan
        let down = Hand {
            reaching_out: false,
            ..hand
        };
        assert_eq!(meet(&plan, &dmp, Some(&down), &cfg).unwrap(), None);
        assert_eq!(meet(&plan, &dmp, None, &cfg).unwrap(), None);
    }
}
