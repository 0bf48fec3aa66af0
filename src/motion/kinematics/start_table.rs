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
//! The scan is linear over a structure-of-arrays layout (a few hundred entries, a few
//! multiply-adds each), cheaper than one solver iteration.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{base_of, base_pose, whole_body, HsrKinematics, WholeBody, ARM_OFFSET};

/// Entries in the table. 512 spreads the 5 arm joints ~3.5 values apart per joint; more
/// entries cut the iterations little and cost scan time (measured in the `kinematics`
/// bench: 256 → 512 → 1024).
const ENTRIES: usize = 512;

/// How many of the closest entries a solve may try (the first one, then restarts).
pub(super) const RANKS: usize = 4;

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

/// Arm configurations and their hand poses in `base_footprint`, structure of arrays.
#[derive(Debug, Clone)]
pub(super) struct StartTable {
    arm: Vec<[f64; 5]>,
    px: Vec<f64>,
    py: Vec<f64>,
    pz: Vec<f64>,
    /// Hand rotation in `base_footprint`, row-major.
    rot: Vec<[f64; 9]>,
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
        let mut t = Self {
            arm: Vec::with_capacity(ENTRIES),
            px: Vec::with_capacity(ENTRIES),
            py: Vec::with_capacity(ENTRIES),
            pz: Vec::with_capacity(ENTRIES),
            rot: Vec::with_capacity(ENTRIES),
        };
        for i in 0..ENTRIES {
            let u = halton(i);
            let arm: [f64; 5] = std::array::from_fn(|j| {
                let (l, h) = (lo[ARM_OFFSET + j], hi[ARM_OFFSET + j]);
                l + u[j] * (h - l)
            });
            let pose = k.hand_pose_in_base(&arm);
            let p = pose.translation.vector;
            let m: Matrix3<f64> = pose.rotation.to_rotation_matrix().into_inner();
            t.arm.push(arm);
            t.px.push(p.x);
            t.py.push(p.y);
            t.pz.push(p.z);
            t.rot.push(std::array::from_fn(|j| m[(j / 3, j % 3)]));
        }
        t
    }

    /// The start for a cold solve of `p_goal`/`goal` from `seed` (see the module docs):
    /// the `rank`-th closest entry (0 = closest, at most [`RANKS`] − 1); `place_base` =
    /// the base may be moved to put the hand at the target.
    pub(super) fn start(
        &self,
        p_goal: &Vector3<f64>,
        goal: &StartGoal,
        seed: &WholeBody,
        place_base: bool,
        rank: usize,
    ) -> WholeBody {
        if place_base {
            self.placed(p_goal, goal, seed, rank)
        } else {
            self.kept(p_goal, goal, seed, rank)
        }
    }

    /// Index of the `rank`-th smallest `score` (0 = best; `rank` < [`RANKS`]).
    fn best(&self, rank: usize, score: impl Fn(usize) -> f64) -> usize {
        // the RANKS best so far, ascending by score
        let mut top = [(0usize, f64::INFINITY); RANKS];
        for i in 0..self.arm.len() {
            let s = score(i);
            if s < top[RANKS - 1].1 {
                let mut j = RANKS - 1;
                while j > 0 && top[j - 1].1 > s {
                    top[j] = top[j - 1];
                    j -= 1;
                }
                top[j] = (i, s);
            }
        }
        top[rank.min(RANKS - 1)].0
    }

    fn kept(
        &self,
        p_goal: &Vector3<f64>,
        goal: &StartGoal,
        seed: &WholeBody,
        rank: usize,
    ) -> WholeBody {
        let base = base_of(seed);
        let to_base = base_pose(&base).inverse();
        let p = to_base * nalgebra::Point3::from(*p_goal);
        let r_base = to_base.rotation.to_rotation_matrix();
        // orientation mismatch in rad² (≈ squared angle for small angles), so metres
        // and radians weigh like the solver's merit |e_p|² + |e_r|²
        let i = match goal {
            StartGoal::Free => self.best(rank, |i| self.dist2(i, &p.coords)),
            StartGoal::Upright {
                hand_axis,
                axis_world,
            } => {
                let a = r_base * axis_world;
                self.best(rank, |i| {
                    let r = &self.rot[i];
                    let ax = r[0] * hand_axis.x + r[1] * hand_axis.y + r[2] * hand_axis.z;
                    let ay = r[3] * hand_axis.x + r[4] * hand_axis.y + r[5] * hand_axis.z;
                    let az = r[6] * hand_axis.x + r[7] * hand_axis.y + r[8] * hand_axis.z;
                    let d = (ax - a.x).powi(2) + (ay - a.y).powi(2) + (az - a.z).powi(2);
                    self.dist2(i, &p.coords) + d
                })
            }
            StartGoal::Full(rot) => {
                let m = (r_base * rot).into_inner();
                self.best(rank, |i| {
                    // ‖R_i − R‖²_F = 2 (3 − tr(Rᵀ R_i)) ≈ 2 θ²
                    let r = &self.rot[i];
                    let tr: f64 = (0..9).map(|j| r[j] * m[(j / 3, j % 3)]).sum();
                    self.dist2(i, &p.coords) + 0.5 * (6.0 - 2.0 * tr)
                })
            }
        };
        whole_body(base, self.arm[i])
    }

    fn placed(
        &self,
        p_goal: &Vector3<f64>,
        goal: &StartGoal,
        seed: &WholeBody,
        rank: usize,
    ) -> WholeBody {
        let seed_yaw = seed[2];
        let dz = |i: usize| (self.pz[i] - p_goal.z).powi(2);
        // (entry, yaw): the yaw turns the entry's heading onto the goal's
        let (i, yaw) = match goal {
            StartGoal::Free => (self.best(rank, dz), None),
            StartGoal::Upright {
                hand_axis,
                axis_world,
            } => {
                let d = axis_world.normalize();
                let i = self.best(rank, |i| {
                    let r = &self.rot[i];
                    let az = r[6] * hand_axis.x + r[7] * hand_axis.y + r[8] * hand_axis.z;
                    dz(i) + (az - d.z).powi(2)
                });
                let r = &self.rot[i];
                let ax = r[0] * hand_axis.x + r[1] * hand_axis.y + r[2] * hand_axis.z;
                let ay = r[3] * hand_axis.x + r[4] * hand_axis.y + r[5] * hand_axis.z;
                // a (near-)vertical axis has no heading: keep the seed's yaw
                let heading = (ax.hypot(ay) > 1e-6 && d.x.hypot(d.y) > 1e-6)
                    .then(|| d.y.atan2(d.x) - ay.atan2(ax));
                (i, heading)
            }
            StartGoal::Full(rot) => {
                let m = rot.matrix();
                // the world vertical in the goal's hand frame: third row of R
                let v = Vector3::new(m[(2, 0)], m[(2, 1)], m[(2, 2)]);
                let i = self.best(rank, |i| {
                    let r = &self.rot[i];
                    dz(i) + (r[6] - v.x).powi(2) + (r[7] - v.y).powi(2) + (r[8] - v.z).powi(2)
                });
                // heading of the hand's x axis (or y if x is vertical)
                let r = &self.rot[i];
                let (ex, ey, gx, gy) = if r[6].abs() < 0.9 {
                    (r[0], r[3], m[(0, 0)], m[(1, 0)])
                } else {
                    (r[1], r[4], m[(0, 1)], m[(1, 1)])
                };
                (i, Some(gy.atan2(gx) - ey.atan2(ex)))
            }
        };
        let yaw = yaw.map_or(seed_yaw, |y| {
            // the representative of y nearest the seed's yaw
            let two_pi = std::f64::consts::TAU;
            seed_yaw + (y - seed_yaw + std::f64::consts::PI).rem_euclid(two_pi)
                - std::f64::consts::PI
        });
        let (s, c) = yaw.sin_cos();
        let (hx, hy) = (self.px[i], self.py[i]);
        let x = p_goal.x - (c * hx - s * hy);
        let y = p_goal.y - (s * hx + c * hy);
        whole_body([x, y, yaw], self.arm[i])
    }

    fn dist2(&self, i: usize, p: &Vector3<f64>) -> f64 {
        (self.px[i] - p.x).powi(2) + (self.py[i] - p.y).powi(2) + (self.pz[i] - p.z).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_within_the_limits_and_spread() {
        let k = HsrKinematics::default_model();
        let t = StartTable::build(&k);
        assert_eq!(t.arm.len(), ENTRIES);
        let (lo, hi) = k.position_bounds();
        for a in &t.arm {
            assert!(k.within_limits(&whole_body([0.0; 3], *a), 0.0), "{a:?}");
        }
        // every joint's range is covered end to end
        for j in 0..5 {
            let (min, max) = t
                .arm
                .iter()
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
            let q = whole_body(base_of(&seed), t.arm[i]);
            let pose = k.hand_pose(&q);
            let goal = StartGoal::Full(pose.rotation.to_rotation_matrix());
            let s = t.start(&pose.translation.vector, &goal, &seed, false, 0);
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
                let s = t.start(&p, &goal, &seed, true, 0);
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
