//! Reward of a rehearsed hand-over (the `targets:` and `rewards:` sections of
//! `params/training/train.yaml`).
//!
//! `R = -Σ_k w_k cost_k`, every cost dimensionless through a stated unit:
//!
//! | term | cost | unit |
//! |---|---|---|
//! | `position` | `(|p - p*| / 1 cm)²`, `p` = final hand (FK of the executed plan; the goal if refused), `p*` = preferred position | cm² |
//! | `shape` | `(PWTD to the demonstrated shape / 1 cm)²` | cm² |
//! | `jerk` | `max(0, DLJ_demo - DLJ)` (less smooth than the demonstrated shape) | DLJ units |
//! | `clearance` | `(deepest point of the path inside the counter box grown by the clearance / 1 cm)²`, counter contexts only | cm² |
//! | `duration` | `((T - T*) / T* / 10 %)²`, `T` = the executor's predicted time to the hand-over point (within its goal tolerance) | (10 %)² |
//! | `speed_limit` | `((s - 1) / 10 %)²`, `s` = how much the executor's limits slow the plan down (duration over nominal; 1 = none) | (10 %)² |
//! | `refused` | 1 if the executor refuses the plan (unreachable, joint limit, workspace, too slow) | – |
//!
//! Preferred hand-over position for a receiver at `(r_x, r_y)` (base_footprint):
//! `p* = (r_x - reach(posture), r_y, height(posture))` — spec §2's targets for the training
//! receiver at `(1.0, 0.078)` are reach 0.6/0.5/0.3 m and height 1.0/0.7/0.7 m. With
//! `follow_body: true` the height is that of the receiver's body: the spec's for the 1.7 m
//! adult, `0.588 S` standing, the seat plus `0.147 S` seated, the bed plus 0.1 m lying
//! (`crate::perception::anthropometry`). The reach stays the posture's.
//! Target duration `T* = T(posture) + fragility * fragility_extra_duration` (fragile or
//! full object, frail receiver → slower). The counter is a box between robot and receiver,
//! `x in [r_x - near, r_x - far]`, all `y`, top at `top`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{
    learning::rehearsal::Rollout, perception::anthropometry::height_shift,
    perception::posture::Posture, policy::context::HandoverContext,
};

/// Preferred position and duration for one posture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureTarget {
    /// Hand-over point this far in front of the receiver, toward the robot (m).
    pub reach: f64,
    /// Hand-over height (m).
    pub height: f64,
    /// Target duration with fragility 0 (s).
    pub duration: f64,
}

/// The counter box (relative to the receiver).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterGeometry {
    /// Near edge at `r_x - near` (m).
    pub near: f64,
    /// Far edge at `r_x - far` (m).
    pub far: f64,
    /// Top height (m).
    pub top: f64,
    /// Required clearance above the top (m).
    pub clearance: f64,
}

/// What each context should get.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// One target per posture class, keyed by its name (`standing: {reach, height,
    /// duration}`, …); [`Targets::validate`] checks that every class of
    /// [`POSTURES`](crate::perception::posture::POSTURES) has one and nothing else is there.
    #[serde(flatten)]
    pub postures: std::collections::BTreeMap<String, PostureTarget>,
    /// The heights above are the anchor adult's (1.7 m, a 0.45 m chair, a 0.6 m bed) and
    /// follow each receiver's body (`crate::perception::anthropometry::height_shift`);
    /// `false`: the same height for everyone of a posture (the thesis).
    #[serde(default)]
    pub follow_body: bool,
    /// Extra duration at fragility 1 (s).
    pub fragility_extra_duration: f64,
    pub counter: CounterGeometry,
}

/// One value per cost term: the weights `w_k` (config) and the costs of a roll-out share it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerTerm {
    pub position: f64,
    pub shape: f64,
    pub jerk: f64,
    pub clearance: f64,
    pub duration: f64,
    pub speed_limit: f64,
    pub refused: f64,
}

impl PerTerm {
    fn values(&self) -> [f64; 7] {
        [
            self.position,
            self.shape,
            self.jerk,
            self.clearance,
            self.duration,
            self.speed_limit,
            self.refused,
        ]
    }
}

/// Weights `w_k` of the cost terms.
pub type RewardWeights = PerTerm;

/// The cost terms of one roll-out (before weighting).
pub type RewardTerms = PerTerm;

impl Targets {
    pub fn for_posture(&self, p: Posture) -> Option<&PostureTarget> {
        p.class().and_then(|c| self.postures.get(c.name))
    }

    /// Preferred hand-over position (base_footprint, m); `None` for an unknown posture.
    pub fn position(&self, c: &HandoverContext) -> Option<Vector3<f64>> {
        let t = self.for_posture(c.posture)?;
        let dz = if self.follow_body {
            height_shift(c.posture, t.height, c.body.resolve(c.posture))
        } else {
            0.0
        };
        Some(Vector3::new(
            c.receiver.x - t.reach,
            c.receiver.y,
            t.height + dz,
        ))
    }

    /// Target duration (s).
    pub fn duration(&self, c: &HandoverContext) -> Option<f64> {
        let t = self.for_posture(c.posture)?;
        Some(t.duration + c.fragility * self.fragility_extra_duration)
    }

    /// Deepest penetration (m) of the path into the counter box grown by the clearance.
    pub fn counter_penetration(&self, c: &HandoverContext, path: &[Vector3<f64>]) -> f64 {
        if !c.counter {
            return 0.0;
        }
        let g = &self.counter;
        let (x0, x1) = (c.receiver.x - g.near, c.receiver.x - g.far);
        let z = g.top + g.clearance;
        path.iter()
            .filter(|p| p.x >= x0 && p.x <= x1)
            .map(|p| (z - p.z).max(0.0))
            .fold(0.0, f64::max)
    }

    pub fn validate(&self) -> Result<(), String> {
        for n in self.postures.keys() {
            if n.parse::<Posture>()
                .ok()
                .and_then(Posture::class)
                .map(|c| c.name)
                != Some(n)
            {
                return Err(format!(
                    "targets.{n}: not a posture class nor a target setting (postures: {})",
                    Posture::KNOWN.map(Posture::name).join(", ")
                ));
            }
        }
        for p in Posture::KNOWN {
            let Some(t) = self.for_posture(p) else {
                return Err(format!("targets: no target for the {p} receiver"));
            };
            if !(t.reach.is_finite() && t.height.is_finite() && t.duration > 0.0) {
                return Err(format!("targets.{p}: reach/height finite, duration > 0"));
            }
        }
        let g = &self.counter;
        if !(self.fragility_extra_duration >= 0.0
            && g.near > g.far
            && g.top.is_finite()
            && g.clearance >= 0.0)
        {
            return Err(
                "targets: fragility_extra_duration >= 0, counter near > far, clearance >= 0".into(),
            );
        }
        Ok(())
    }
}

impl RewardWeights {
    pub fn validate(&self) -> Result<(), String> {
        if self.values().iter().all(|w| w.is_finite() && *w >= 0.0) {
            Ok(())
        } else {
            Err(format!("reward weights must be finite and >= 0: {self:?}"))
        }
    }

    /// `R = -sum_k w_k c_k`.
    pub fn total(&self, t: &RewardTerms) -> f64 {
        -self
            .values()
            .iter()
            .zip(t.values())
            .map(|(w, c)| w * c)
            .sum::<f64>()
    }
}

/// The cost terms of a roll-out in a context; `None` for an unknown posture.
pub fn terms(targets: &Targets, c: &HandoverContext, r: &Rollout) -> Option<RewardTerms> {
    let p_star = targets.position(c)?;
    let t_star = targets.duration(c)?;
    let hand = r.presented();
    let cm = 0.01;
    let mut t = RewardTerms {
        position: ((hand - p_star).norm() / cm).powi(2),
        shape: (r.pwtd / cm).powi(2),
        jerk: (r.dlj_demo - r.dlj).max(0.0),
        clearance: (targets.counter_penetration(c, &r.path) / cm).powi(2),
        ..RewardTerms::default()
    };
    match (r.duration, r.time_scale, &r.refused) {
        (Some(d), Some(s), None) => {
            t.duration = ((d - t_star) / t_star / 0.1).powi(2);
            t.speed_limit = ((s - 1.0).max(0.0) / 0.1).powi(2);
        }
        _ => {
            // Refused (or not run on the robot): the DMP's own timing stands in for the
            // duration, so the reward still says which way tau should go.
            t.refused = if r.refused.is_some() { 1.0 } else { 0.0 };
            let nominal = r.tau * NOMINAL_DURATION_PER_TAU;
            t.duration = ((nominal - t_star) / t_star / 0.1).powi(2);
        }
    }
    Some(t)
}

/// Time to the hand-over point (within 2 cm) per unit `tau` when no limit slows the plan
/// down (measured on the rehearsal model: 0.807 for tau 4–12 s).
pub const NOMINAL_DURATION_PER_TAU: f64 = 0.81;

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    pub(crate) fn targets() -> Targets {
        let t = |reach, height, duration| PostureTarget {
            reach,
            height,
            duration,
        };
        Targets {
            postures: [
                ("standing", t(0.6, 1.0, 14.0)),
                ("sitting", t(0.5, 0.7, 11.0)),
                ("lying", t(0.3, 0.7, 12.0)),
            ]
            .into_iter()
            .map(|(n, t)| (n.to_string(), t))
            .collect(),
            follow_body: false,
            fragility_extra_duration: 8.0,
            counter: CounterGeometry {
                near: 0.45,
                far: 0.32,
                top: 0.62,
                clearance: 0.05,
            },
        }
    }

    #[test]
    fn spec_targets_at_the_training_receiver() {
        let t = targets();
        let c = |posture| HandoverContext {
            posture,
            receiver: Vector2::new(1.0, 0.078),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        assert!(
            (t.position(&c(Posture::Standing)).unwrap() - Vector3::new(0.4, 0.078, 1.0)).norm()
                < 1e-12
        );
        assert!(
            (t.position(&c(Posture::Sitting)).unwrap() - Vector3::new(0.5, 0.078, 0.7)).norm()
                < 1e-12
        );
        assert!(
            (t.position(&c(Posture::Lying)).unwrap() - Vector3::new(0.7, 0.078, 0.7)).norm()
                < 1e-12
        );
        assert!(t.position(&c(Posture::Unknown)).is_none());
        let fragile = HandoverContext {
            fragility: 1.0,
            ..c(Posture::Sitting)
        };
        assert!(t.duration(&fragile).unwrap() / t.duration(&c(Posture::Sitting)).unwrap() > 1.5);
    }

    #[test]
    fn counter_penetration_only_with_a_counter_and_inside_its_span() {
        let t = targets();
        let mut c = HandoverContext {
            posture: Posture::Lying,
            receiver: Vector2::new(1.0, 0.0),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        let path = [Vector3::new(0.6, 0.0, 0.60), Vector3::new(0.9, 0.0, 0.1)];
        assert_eq!(t.counter_penetration(&c, &path), 0.0);
        c.counter = true;
        assert!((t.counter_penetration(&c, &path) - 0.07).abs() < 1e-12);
    }
}
