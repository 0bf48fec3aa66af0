//! The safety limits a planned motion passes through, each its own small part (as OpenRR
//! `arci`'s limiter decorators): a limiter either **refuses** a path (a joint position
//! outside its limits, a hand point outside the workspace box) or says how much each
//! segment must be **slowed down** (joint velocities, the hand speed that speed and
//! separation monitoring allows near the receiver). [`apply`] runs a chain of them over a
//! sampled path: the first refusal wins, and the speed caps are the tightest of all.
//!
//! # Speed and separation monitoring (ISO/TS 15066)
//!
//! The hand may move at `speed_far` while it is at least `separation_far` from the
//! receiver, at `speed_near` within `separation_near`, and in between at a speed that falls
//! linearly with the separation. The separation is the distance from the hand to the
//! receiver's body, a vertical cylinder of `receiver_radius` around the receiver's
//! position (they wait for the object to be presented before they reach for it); with no
//! position for the receiver, the distance to the hand-over point stands in for it, and
//! with no zone at all the whole motion runs at `speed_near`.

use nalgebra::{Isometry3, Vector3};

use super::{limits::JointLimit, plan_error::PlanError};
use crate::motion::kinematics::{WholeBody, WHOLE_BODY_JOINTS};

/// Hand speed allowed as a function of the separation from the receiver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSeparation {
    /// Hand speed within `separation_near` of the receiver (m/s).
    pub speed_near: f64,
    /// Hand speed beyond `separation_far` (m/s).
    pub speed_far: f64,
    /// (m)
    pub separation_near: f64,
    /// (m)
    pub separation_far: f64,
    /// Radius of the receiver's body around their position (m).
    pub receiver_radius: f64,
}

impl Default for SpeedSeparation {
    fn default() -> Self {
        SpeedSeparation {
            speed_near: 0.15,
            speed_far: 0.35,
            separation_near: 0.25,
            separation_far: 0.5,
            receiver_radius: 0.2,
        }
    }
}

impl SpeedSeparation {
    /// Checks the parameters: positive speeds with `speed_near <= speed_far`, separations
    /// `0 <= near <= far`, radius `>= 0`.
    pub fn validate(&self) -> Result<(), String> {
        let ok = self.speed_near > 0.0
            && self.speed_near <= self.speed_far
            && self.speed_far.is_finite()
            && self.separation_near >= 0.0
            && self.separation_near <= self.separation_far
            && self.separation_far.is_finite()
            && self.receiver_radius >= 0.0
            && self.receiver_radius.is_finite();
        if ok {
            Ok(())
        } else {
            Err(format!(
                "speed and separation: need 0 < speed_near <= speed_far, 0 <= separation_near <= separation_far, receiver_radius >= 0 (got {self:?})"
            ))
        }
    }

    /// The hand speed allowed at separation `d` (m/s).
    pub fn allowed(&self, d: f64) -> f64 {
        // (NaN counts as touching)
        if d.is_nan() || d <= self.separation_near {
            return self.speed_near;
        }
        if d >= self.separation_far {
            return self.speed_far;
        }
        let s = (d - self.separation_near) / (self.separation_far - self.separation_near);
        self.speed_near + s * (self.speed_far - self.speed_near)
    }
}

/// Where the receiver is, for speed and separation monitoring (both in `odom`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationZone {
    /// Where the receiver's hand will take the object.
    pub handover_point: Vector3<f64>,
    /// The receiver's position (only x and y count: their body is a vertical cylinder).
    pub receiver: Option<Vector3<f64>>,
}

impl SeparationZone {
    /// Distance from `hand` to the receiver's body, or, without their position, to the
    /// hand-over point (m).
    pub fn separation(&self, hand: &Vector3<f64>, radius: f64) -> f64 {
        match self.receiver {
            Some(r) => ((hand.xy() - r.xy()).norm() - radius).max(0.0),
            None => (hand - self.handover_point).norm(),
        }
    }
}

/// A sampled path as the limiters see it: whole-body points, hand positions in `odom`, and
/// the time of each point.
#[derive(Debug, Clone, Copy)]
pub struct SampledPath<'a> {
    pub t: &'a [f64],
    pub q: &'a [WholeBody],
    pub hand: &'a [Vector3<f64>],
}

/// The tightest speed cap of a path, per segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedCaps {
    /// `cap[k]` for the segment from point `k` to `k + 1`: the factor (`<= 1`) its speed
    /// must be multiplied with to meet every limit (1 = within all of them).
    pub cap: Vec<f64>,
    /// The limiter that sets each cap (`None` where no limit binds).
    pub by: Vec<Option<&'static str>>,
}

impl SpeedCaps {
    fn new(segments: usize) -> SpeedCaps {
        SpeedCaps {
            cap: vec![1.0; segments],
            by: vec![None; segments],
        }
    }

    /// Lowers segment `k`'s cap to `c` if that is tighter.
    pub fn lower(&mut self, k: usize, c: f64, by: &'static str) {
        if c < self.cap[k] {
            self.cap[k] = c;
            self.by[k] = Some(by);
        }
    }

    /// The limiter that slows the path down most.
    pub fn most_limiting(&self) -> Option<&'static str> {
        self.cap
            .iter()
            .zip(&self.by)
            .filter(|(_, b)| b.is_some())
            .min_by(|a, b| a.0.total_cmp(b.0))
            .and_then(|(_, b)| *b)
    }
}

/// One safety limit of a planned motion.
pub trait Limiter {
    /// A short name for logs and refusals.
    fn name(&self) -> &'static str;

    /// Refuses a path that breaks the limit (positions); the default accepts it.
    fn check(&self, _path: &SampledPath) -> Result<(), PlanError> {
        Ok(())
    }

    /// Lowers the caps of the segments that would be too fast; the default changes none.
    fn limit(&self, _path: &SampledPath, _caps: &mut SpeedCaps) {}
}

/// Joint positions within their limits (refuses).
pub struct JointPositions<'a>(pub &'a [JointLimit; 8]);

impl Limiter for JointPositions<'_> {
    fn name(&self) -> &'static str {
        "joint position"
    }
    fn check(&self, path: &SampledPath) -> Result<(), PlanError> {
        for q in path.q {
            for (j, l) in self.0.iter().enumerate() {
                if !l.contains(q[j], 1e-9) {
                    return Err(PlanError::JointLimit {
                        joint: l.name.clone(),
                        value: q[j],
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Every hand point inside a box in `base_footprint` at plan time (refuses).
pub struct Workspace {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
    /// `base_footprint` in `odom` at plan time.
    pub base: Isometry3<f64>,
}

impl Workspace {
    /// Checks one point given in `base_footprint`.
    pub fn check_point(&self, p: &Vector3<f64>) -> Result<(), PlanError> {
        for (i, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            let (v, lo, hi) = (p[i], self.min[i], self.max[i]);
            if !(v >= lo && v <= hi) {
                return Err(PlanError::Workspace {
                    axis,
                    value: v,
                    min: lo,
                    max: hi,
                });
            }
        }
        Ok(())
    }
}

impl Limiter for Workspace {
    fn name(&self) -> &'static str {
        "workspace"
    }
    fn check(&self, path: &SampledPath) -> Result<(), PlanError> {
        for h in path.hand {
            let hb = self.base.inverse_transform_point(&(*h).into()).coords;
            self.check_point(&hb)?;
        }
        Ok(())
    }
}

/// Joint velocities within `margin` of their limits (slows).
pub struct JointVelocities<'a> {
    pub limits: &'a [JointLimit; 8],
    pub margin: f64,
}

impl Limiter for JointVelocities<'_> {
    fn name(&self) -> &'static str {
        "joint velocity"
    }
    fn limit(&self, path: &SampledPath, caps: &mut SpeedCaps) {
        for k in 0..caps.cap.len() {
            let dt = path.t[k + 1] - path.t[k];
            for (j, l) in self.limits.iter().enumerate() {
                let v = (path.q[k + 1][j] - path.q[k][j]).abs() / dt;
                if v > 0.0 {
                    caps.lower(k, l.velocity * self.margin / v, WHOLE_BODY_JOINTS[j]);
                }
            }
        }
    }
}

/// The hand speed speed and separation monitoring allows, within `margin` (slows).
pub struct HandSpeed {
    pub speed: SpeedSeparation,
    pub zone: Option<SeparationZone>,
    pub margin: f64,
}

impl HandSpeed {
    /// The speed allowed at `hand` (m/s), without the margin.
    pub fn allowed_at(&self, hand: &Vector3<f64>) -> f64 {
        match &self.zone {
            Some(z) => self
                .speed
                .allowed(z.separation(hand, self.speed.receiver_radius)),
            None => self.speed.speed_near,
        }
    }
}

impl Limiter for HandSpeed {
    fn name(&self) -> &'static str {
        "hand speed"
    }
    fn limit(&self, path: &SampledPath, caps: &mut SpeedCaps) {
        for k in 0..caps.cap.len() {
            let dt = path.t[k + 1] - path.t[k];
            let v = (path.hand[k + 1] - path.hand[k]).norm() / dt;
            if v > 0.0 {
                // the tighter of the two ends of the segment
                let allowed = self
                    .allowed_at(&path.hand[k])
                    .min(self.allowed_at(&path.hand[k + 1]));
                caps.lower(k, allowed * self.margin / v, "end-effector speed");
            }
        }
    }
}

/// The hand's acceleration along the path within `max` (slows: a multiplier `w` scales the
/// path's acceleration by about `w²`). Measured from the second difference of the hand
/// positions around each point; applies to the segments on both sides of it.
pub struct HandAcceleration {
    /// (m/s²)
    pub max: f64,
}

impl Limiter for HandAcceleration {
    fn name(&self) -> &'static str {
        "hand acceleration"
    }
    fn limit(&self, path: &SampledPath, caps: &mut SpeedCaps) {
        let n = path.hand.len();
        for k in 1..n.saturating_sub(1) {
            let (h1, h2) = (path.t[k] - path.t[k - 1], path.t[k + 1] - path.t[k]);
            let v1 = (path.hand[k] - path.hand[k - 1]) / h1;
            let v2 = (path.hand[k + 1] - path.hand[k]) / h2;
            let a = (v2 - v1).norm() / (0.5 * (h1 + h2));
            if a > 0.0 {
                let c = (self.max / a).sqrt();
                caps.lower(k - 1, c, "end-effector acceleration");
                caps.lower(k, c, "end-effector acceleration");
            }
        }
    }
}

/// Runs `limiters` over `path`: the first refusal, or the tightest speed cap per segment.
pub fn apply(limiters: &[&dyn Limiter], path: &SampledPath) -> Result<SpeedCaps, PlanError> {
    for l in limiters {
        l.check(path)?;
    }
    let mut caps = SpeedCaps::new(path.q.len().saturating_sub(1));
    for l in limiters {
        l.limit(path, &mut caps);
    }
    Ok(caps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allowed_speed_falls_with_the_separation() {
        let s = SpeedSeparation::default();
        assert_eq!(s.allowed(0.0), 0.15);
        assert_eq!(s.allowed(0.25), 0.15);
        assert!((s.allowed(0.375) - 0.25).abs() < 1e-12);
        assert_eq!(s.allowed(0.5), 0.35);
        assert_eq!(s.allowed(3.0), 0.35);
        assert_eq!(s.allowed(f64::NAN), 0.15);
        assert!(SpeedSeparation {
            speed_near: 0.5,
            ..s
        }
        .validate()
        .is_err());
    }

    #[test]
    fn separation_is_to_the_receivers_body() {
        let z = SeparationZone {
            handover_point: Vector3::new(0.4, 0.0, 1.0),
            receiver: Some(Vector3::new(1.0, 0.0, 0.9)),
        };
        // at the hand-over point: 0.6 m from the centre, 0.4 m from the body
        assert!((z.separation(&Vector3::new(0.4, 0.0, 1.0), 0.2) - 0.4).abs() < 1e-12);
        // beside the receiver's body, at any height
        assert!((z.separation(&Vector3::new(1.0, 0.5, 0.5), 0.2) - 0.3).abs() < 1e-12);
        assert_eq!(z.separation(&Vector3::new(1.1, 0.0, 0.5), 0.2), 0.0);
        // without their position: the hand-over point stands in
        let unknown = SeparationZone {
            receiver: None,
            ..z
        };
        assert!((unknown.separation(&Vector3::new(1.0, 0.5, 1.0), 0.2) - 0.781).abs() < 1e-3);
    }

    #[test]
    fn the_chain_refuses_first_and_takes_the_tightest_cap() {
        let kin = crate::motion::kinematics::HsrKinematics::default_model();
        let limits = kin.limits();
        let mut q0 = WholeBody::zeros();
        q0[3] = 0.1;
        let mut q1 = q0;
        q1[3] = 0.11; // lift 1 cm in 10 ms: 1 m/s, limit 0.2
        let t = [0.0, 0.01];
        let hand = [
            kin.hand_pose(&q0).translation.vector,
            kin.hand_pose(&q1).translation.vector,
        ];
        let q = [q0, q1];
        let path = SampledPath {
            t: &t,
            q: &q,
            hand: &hand,
        };
        let hs = HandSpeed {
            speed: SpeedSeparation::default(),
            zone: None,
            margin: 1.0,
        };
        let jv = JointVelocities {
            limits,
            margin: 1.0,
        };
        let caps = apply(&[&JointPositions(limits), &jv, &hs], &path).unwrap();
        // 1 m/s hand and lift: the hand's 0.15 m/s is tighter than the lift's 0.2 m/s
        assert!((caps.cap[0] - 0.15).abs() < 1e-9, "{caps:?}");
        assert_eq!(caps.most_limiting(), Some("end-effector speed"));
        let mut bad = q1;
        bad[3] = 0.9;
        let q = [q0, bad];
        let path = SampledPath {
            t: &t,
            q: &q,
            hand: &hand,
        };
        assert!(matches!(
            apply(&[&JointPositions(limits), &jv], &path),
            Err(PlanError::JointLimit { .. })
        ));
    }
}
