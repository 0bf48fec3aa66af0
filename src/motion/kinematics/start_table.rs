//! Cold-start table for the IK: pre-solved arm configurations over the workspace.
//!
//! A damped least-squares solve from an unrelated seed spends most of its iterations
//! turning the wrist and the arm roll around before the position error starts to fall.
//! The table holds `N` arm configurations spread over the joint limits (a deterministic
//! low-discrepancy sequence) with the hand pose each one gives in `base_footprint` — FK
//! solved in advance. A cold solve starts from the entry whose hand pose is closest to
//! the target:
//!
//! * **Base kept** (arm-only IK, or the target within the arm's reach of the seed's
//!   base): the target in the seed's base frame is compared with each entry's hand
//!   position and orientation; the start is the seed's base with the entry's arm.
//! * **Base placed** (whole-body IK of a target beyond the seed base's reach): the base
//!   can turn and drive, so only what the base cannot change is compared — the hand
//!   height and the orientation's tilt (the hand's up axis against the world's vertical
//!   for `Upright`, the world vertical seen from the hand for `Full`). The start's yaw
//!   then lines the entry up with the goal's heading (the seed's yaw if the heading is
//!   free) and its `x, y` put the hand exactly above or below the target.
//!
//! The scan is linear (a few hundred entries, a few multiply-adds each) and ranks the
//! [`RANKS`] closest entries at once: cheaper than one solver iteration.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{base_of, base_pose, whole_body, HsrKinematics, WholeBody, ARM_OFFSET};

/// Entries in the table. 512 spreads the 5 arm joints ~3.5 values apart per joint; more
/// entries cut the iterations little and cost scan time (measured in the `kinematics`
/// bench: 256 → 512 → 1024).
const ENTRIES: usize = 512;

/// How many of the closest entries a solve may try (the first one, then restarts).
const RANKS: usize = 4;

/// What the orientation part of the goal asks for, in the form the scan compares.
#[derive(Debug, Clone, Copy)]
pub(super) enum StartGoal {
    Free,
    /// The hand axis (in the hand frame) that must point along `axis_world`.
    Upright {
        hand_axis: Vector3<f64>,
        axis_world: Vector3<f64>,
    },
    Full(Rotation3<f64>),
}

/// One pre-solved arm configuration and its hand pose in `base_footprint`.
#[derive(Debug, Clone)]
struct Entry {
    arm: [f64; 5],
    p: Vector3<f64>,
    rot: Matrix3<f64>,
}

/// Arm configurations and their hand poses in `base_footprint`.
#[derive(Debug, Clone)]
pub(super) struct StartTable {
    entries: Vec<Entry>,
}

/// The `i`-th point of the 5-D Halton sequence (bases 2, 3, 5, 7, 11) in `[0, 1)⁵`.
fn halton(i: usize) -> [f64; 5] {
    const BASES: [usize; 5] = [2, 3, 5, 7, 11];
    BASES.map(|b| {
        let (mut f, mut r, mut n) = (1.0, 0.0, i + 1);
        while n > 0 {
            f /= b as f64;
            r += f * (n % b) as f64;
            n /= b;
        }
        r
    })
}

impl StartTable {
    pub(super) fn build(k: &HsrKinematics) -> Self {
        let (lo, hi) = k.position_bounds();
        let entries = (0..ENTRIES)
            .map(|i| {
                let u = halton(i);
                let arm: [f64; 5] = std::array::from_fn(|j| {
                    let (l, h) = (lo[ARM_OFFSET + j], hi[ARM_OFFSET + j]);
                    l + u[j] * (h - l)
                });
                let pose = k.hand_pose_in_base(&arm);
                Entry {
                    arm,
                    p: pose.translation.vector,
                    rot: pose.rotation.to_rotation_matrix().into_inner(),
                }
            })
            .collect();
        Self { entries }
    }

    /// The starts for a cold solve of `p_goal`/`goal` from `seed` (see the module docs),
    /// closest entry first; `place_base` = the base may be moved to put the hand at the
    /// target. The table is scanned once; each start is made when asked for.
    pub(super) fn starts<'a>(
        &'a self,
        p_goal: &Vector3<f64>,
        goal: &StartGoal,
        seed: &WholeBody,
        place_base: bool,
    ) -> Starts<'a> {
        let base = base_of(seed);
        let ranked = if place_base {
            // only what the base cannot change: the height and the tilt
            let dz = |e: &Entry| (e.p.z - p_goal.z).powi(2);
            match goal {
                StartGoal::Free => self.ranked(dz),
                StartGoal::Upright {
                    hand_axis,
                    axis_world,
                } => {
                    let d = axis_world.normalize();
                    self.ranked(|e| dz(e) + ((e.rot * hand_axis).z - d.z).powi(2))
                }
                StartGoal::Full(rot) => {
                    // the world vertical in the hand frame: the third row of R
                    let v = rot.matrix().row(2);
                    self.ranked(|e| dz(e) + (e.rot.row(2) - v).norm_squared())
                }
            }
        } else {
            let to_base = base_pose(&base).inverse();
            let p = (to_base * nalgebra::Point3::from(*p_goal)).coords;
            let r_base = to_base.rotation.to_rotation_matrix();
            // orientation mismatch in rad² (≈ squared angle for small angles), so metres
            // and radians weigh like the solver's merit |e_p|² + |e_r|²
            match goal {
                StartGoal::Free => self.ranked(|e| (e.p - p).norm_squared()),
                StartGoal::Upright {
                    hand_axis,
                    axis_world,
                } => {
                    let a = r_base * axis_world;
                    self.ranked(|e| {
                        (e.p - p).norm_squared() + (e.rot * hand_axis - a).norm_squared()
                    })
                }
                StartGoal::Full(rot) => {
                    let m = (r_base * rot).into_inner();
                    // ‖R_i − R‖²_F = 2 (3 − tr(Rᵀ R_i)) ≈ 2 θ²
                    self.ranked(|e| (e.p - p).norm_squared() + 3.0 - e.rot.dot(&m))
                }
            }
        };
        Starts {
            ranked,
            p_goal: *p_goal,
            goal: *goal,
            seed_base: base,
            place_base,
        }
    }

    /// The [`RANKS`] entries with the smallest `score`, ascending.
    fn ranked(&self, score: impl Fn(&Entry) -> f64) -> [&Entry; RANKS] {
        let mut top = [(0usize, f64::INFINITY); RANKS];
        for (i, e) in self.entries.iter().enumerate() {
            let s = score(e);
            if s < top[RANKS - 1].1 {
                let mut j = RANKS - 1;
                while j > 0 && top[j - 1].1 > s {
                    top[j] = top[j - 1];
                    j -= 1;
                }
                top[j] = (i, s);
            }
        }
        top.map(|(i, _)| &self.entries[i])
    }
}

/// A cold solve's start candidates, closest first ([`StartTable::starts`]).
pub(super) struct Starts<'a> {
    ranked: [&'a Entry; RANKS],
    p_goal: Vector3<f64>,
    goal: StartGoal,
    seed_base: [f64; 3],
    place_base: bool,
}

impl Starts<'_> {
    /// The `rank`-th closest start (0 = closest); `None` past the last.
    pub(super) fn get(&self, rank: usize) -> Option<WholeBody> {
        let e = self.ranked.get(rank)?;
        if !self.place_base {
            return Some(whole_body(self.seed_base, e.arm));
        }
        // the yaw that turns the entry's heading onto the goal's (None: the heading is free)
        let heading = match &self.goal {
            StartGoal::Free => None,
            StartGoal::Upright {
                hand_axis,
                axis_world,
            } => {
                let (a, d) = (e.rot * hand_axis, axis_world);
                // a (near-)vertical axis has no heading: keep the seed's yaw
                (a.xy().norm() > 1e-6 && d.xy().norm() > 1e-6)
                    .then(|| d.y.atan2(d.x) - a.y.atan2(a.x))
            }
            StartGoal::Full(rot) => {
                // heading of the hand's x axis (its y axis if x is near vertical)
                let c = if e.rot[(2, 0)].abs() < 0.9 { 0 } else { 1 };
                let (h, g) = (e.rot.column(c), rot.matrix().column(c));
                Some(g.y.atan2(g.x) - h.y.atan2(h.x))
            }
        };
        // the representative of that yaw nearest the seed's yaw
        let seed_yaw = self.seed_base[2];
        let yaw = heading.map_or(seed_yaw, |y| {
            seed_yaw + (y - seed_yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI
        });
        let (s, c) = yaw.sin_cos();
        let p = &self.p_goal;
        let x = p.x - (c * e.p.x - s * e.p.y);
        let y = p.y - (s * e.p.x + c * e.p.y);
        Some(whole_body([x, y, yaw], e.arm))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_within_the_limits_and_spread() {
        let k = HsrKinematics::default_model();
        let t = StartTable::build(&k);
        assert_eq!(t.entries.len(), ENTRIES);
        let (lo, hi) = k.position_bounds();
        for e in &t.entries {
            let a = e.arm;
            assert!(k.within_limits(&whole_body([0.0; 3], a), 0.0), "{a:?}");
        }
        // every joint's range is covered end to end
        for j in 0..5 {
            let (min, max) = t
                .entries
                .iter()
                .map(|e| e.arm)
                .fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q[j]), b.max(q[j])));
            let span = hi[ARM_OFFSET + j] - lo[ARM_OFFSET + j];
            assert!(
                min - lo[ARM_OFFSET + j] < 0.02 * span,
                "joint {j} min {min}"
            );
            assert!(
                hi[ARM_OFFSET + j] - max < 0.02 * span,
                "joint {j} max {max}"
            );
        }
    }

    #[test]
    fn a_table_pose_is_its_own_start() {
        // the target is an entry's own hand pose: the start reproduces it exactly
        let k = HsrKinematics::default_model();
        let t = StartTable::build(&k);
        let seed = whole_body([0.3, -0.2, 0.7], [0.0; 5]);
        for i in [0, 17, 255, 511] {
            let q = whole_body(base_of(&seed), t.entries[i].arm);
            let pose = k.hand_pose(&q);
            let goal = StartGoal::Full(pose.rotation.to_rotation_matrix());
            let s = t
                .starts(&pose.translation.vector, &goal, &seed, false)
                .get(0)
                .unwrap();
            assert_eq!(s, q);
        }
    }

    #[test]
    fn a_placed_base_puts_the_hand_on_the_target() {
        // whole body, far away: the start's hand is exactly above or below the target,
        // and what the base cannot change (height and tilt) is as close as 512 entries
        // allow: the worst mismatch √(Δz² + Δangle²) over 50 targets per goal kind
        let k = HsrKinematics::default_model();
        let t = StartTable::build(&k);
        let seed = whole_body([0.0; 3], [0.0; 5]);
        let mut rng = crate::rng::Rng::from_state(7);
        let mut worst = [0.0f64; 3];
        for _ in 0..50 {
            let q = k.random_configuration(&mut rng, 5.0);
            let pose = k.hand_pose(&q);
            let p = pose.translation.vector;
            let goals = [
                StartGoal::Free,
                StartGoal::Upright {
                    hand_axis: super::super::HAND_UP_AXIS,
                    axis_world: pose.rotation * super::super::HAND_UP_AXIS,
                },
                StartGoal::Full(pose.rotation.to_rotation_matrix()),
            ];
            for (kind, goal) in goals.into_iter().enumerate() {
                let s = t.starts(&p, &goal, &seed, true).get(0).unwrap();
                assert!(k.within_limits(&s, 1e-12), "{s}");
                let got = k.hand_pose(&s);
                let d = got.translation.vector - p;
                assert!(d.xy().norm() < 1e-9, "{goal:?}: {d}");
                let angle = match goal {
                    StartGoal::Free => 0.0,
                    StartGoal::Upright { hand_axis, .. } => {
                        (got.rotation * hand_axis).angle(&(pose.rotation * hand_axis))
                    }
                    StartGoal::Full(_) => got.rotation.angle_to(&pose.rotation),
                };
                worst[kind] = worst[kind].max(d.z.hypot(angle));
            }
        }
        eprintln!("worst start mismatch (free, upright, full): {worst:?}");
        assert!(worst[0] < 0.02, "{worst:?}");
        assert!(worst[1] < 0.3, "{worst:?}");
        assert!(worst[2] < 0.5, "{worst:?}");
    }
}
