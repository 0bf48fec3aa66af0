//! Whole-body inverse kinematics: weighted, adaptively damped least squares with joint
//! limits as hard bounds.
//!
//! # Method
//!
//! Each iteration linearises the task `J(q) Δq = e` (position rows, plus 3 orientation
//! rows for [`OrientationGoal::Full`] or 2 for [`OrientationGoal::Upright`]) and takes the
//! step that minimises
//!
//! ```text
//!     |J Δq − e|² + λ² Δqᵀ W Δq          W = diag(weights)
//! ```
//!
//! i.e. `Δq = W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹ e`, computed by a Cholesky solve of the 6×6
//! matrix `J W⁻¹ Jᵀ + λ² I`.
//!
//! **Weights are costs.** A large weight makes a joint *expensive* to move: it enters as
//! `W⁻¹` in the weighted pseudo-inverse, so the joint takes a smaller share of the motion.
//! This is the sense of Toyota's own numeric whole-body IK (`tmc_robot_kinematics_model`,
//! `NumericIKSolver`): a Levenberg–Marquardt step after Sugihara (2009),
//! `Δq = (JᵀJ + (eᵀe + w̄) W)⁻¹ Jᵀ e`, where the weight matrix `W` multiplies the damping
//! term — algebraically the same as the weighted DLS above with
//! `λ² = eᵀe + w̄`. The defaults are the HSR Cartesian controller's weights:
//! base `[200, 30, 5]` for `odom_x, odom_y, odom_t` and arm `[200, 5, 1, 1, 1]` for
//! `arm_lift..wrist_roll` — the base and the lift are expensive, the wrist is cheap.
//! Weights are normalised by the smallest weight of the joints in use, so only their
//! ratios matter.
//!
//! * **Adaptive damping** `λ`, chosen each iteration: start from `λ² = λ₀² + c·|e|²` (a
//!   small floor plus the Sugihara-style error term, which vanishes at convergence so the
//!   last iterations are Gauss–Newton), and raise it (log-bisection over `λ²`) until no
//!   joint moves more than `max_joint_step` in the step. Away from singularities this changes nothing; as the
//!   smallest singular value `σ_min → 0` the undamped `1/σ_min` term would explode and
//!   `λ` grows automatically (a Levenberg–Marquardt trust region). A fixed
//!   `σ_min < ε` switch was tried first and rejected: with weights spanning 200:1 the
//!   weighted `σ_min` is small at perfectly regular poses and the switch slowed
//!   convergence there.
//! * **Joint limits** are hard bounds: a clamping loop (active set) removes any joint whose
//!   step would leave its range, moves it exactly to the bound, subtracts its contribution
//!   from the task and re-solves with the remaining joints; the iterate is always inside
//!   the limits.
//! * **Seed.** The solver starts at the seed (clamped into the limits) and adds a pull
//!   toward the seed projected onto the task null space (weighted metric), so among all
//!   solutions it stays close to the current state; `IkOptions::rest` adds a weak pull
//!   toward a rest posture in the same null space (repeatability along back-and-forth
//!   paths).
//! * Task-space error is clamped per iteration (`max_position_step`,
//!   `max_orientation_step`) and a backtracking line search on `|e_p|² + |e_r|²` makes every
//!   accepted step decrease the error.
//! * **Cold starts.** A seed whose hand is far from the target (`cold_start_distance`,
//!   `cold_start_angle`) carries no useful information about the solution, and the solver
//!   would spend most of its iterations unwinding it. The first attempt then begins at
//!   the closest entry of a table of pre-solved arm configurations (`start_table.rs`: the
//!   seed's base if the target is within its reach, else a base placed under the
//!   target), pulled toward that start rather than the seed; the seed is the second
//!   attempt. Cold whole-body solves take 2 iterations instead of 15 (median), and the
//!   solution is farther from the seed: for a warm start, where closeness matters, the
//!   table is not used.
//! * **Restarts.** If the attempt from the seed ends in a local minimum (typically a
//!   joint pinned at a limit), the solver retries from the seed's other wrist branch
//!   (`arm_roll ± π, −wrist_flex, wrist_roll ± π`, the same hand pose) and then from
//!   deterministic pseudo-random arm configurations (`IkOptions::restarts`, base kept at
//!   the seed; for a cold start the table's next closest entries come first). Restarts
//!   are skipped when the target is provably out of reach ([`HsrKinematics::may_reach`]),
//!   so clearly unreachable targets fail fast.
//! * Stops with success only when both tolerances are met; otherwise (iteration cap,
//!   stall, failed restarts) returns [`IkError::Unreachable`] with the best iterate —
//!   never a silent approximate answer.

use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3, Vector6};

use super::start_table::StartGoal;
use super::{base_of, HsrKinematics, Matrix6x8, WholeBody, ARM_OFFSET, HAND_UP_AXIS};

/// What to do with the hand's orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrientationGoal {
    /// Position only (3 task rows).
    Free,
    /// Full orientation of `hand_palm_link` in `odom` (6 task rows).
    Full(UnitQuaternion<f64>),
    /// Keep the held object upright: the hand's up axis (`IkOptions::hand_up_axis`,
    /// default [`HAND_UP_AXIS`] = hand +x) must point along `axis_world` (in `odom`; need
    /// not be normalised, usually +z); rotation about that axis is free (5 task rows).
    Upright { axis_world: Vector3<f64> },
}

/// An IK goal for `hand_palm_link`, in `odom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTarget {
    pub position: Vector3<f64>,
    pub orientation: OrientationGoal,
}

impl IkTarget {
    /// Position-only target.
    pub fn position(position: Vector3<f64>) -> Self {
        Self {
            position,
            orientation: OrientationGoal::Free,
        }
    }

    /// Full pose target.
    pub fn pose(pose: &Isometry3<f64>) -> Self {
        Self {
            position: pose.translation.vector,
            orientation: OrientationGoal::Full(pose.rotation),
        }
    }

    /// Position with the held object upright (hand up axis along odom +z).
    pub fn upright(position: Vector3<f64>) -> Self {
        Self {
            position,
            orientation: OrientationGoal::Upright {
                axis_world: Vector3::z(),
            },
        }
    }
}

/// Solver settings. `Default` = the HSR Cartesian controller's weights, 1e-4 m / 1e-3 rad.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Cost weights in `WHOLE_BODY_JOINTS` order (larger = moves less), all > 0.
    pub weights: [f64; 8],
    /// Arm-only IK: the base joints keep the seed's values.
    pub lock_base: bool,
    /// Iteration cap per attempt.
    pub max_iterations: usize,
    /// Success tolerance on the hand position (m).
    pub position_tolerance: f64,
    /// Success tolerance on the orientation error (rad): rotation angle for `Full`,
    /// angle between the axes for `Upright`.
    pub orientation_tolerance: f64,
    /// The hand axis (in `hand_palm_link`) that `Upright` aligns.
    pub hand_up_axis: Vector3<f64>,
    /// Largest position error used in one linearised step (m).
    pub max_position_step: f64,
    /// Largest orientation error used in one linearised step (rad).
    pub max_orientation_step: f64,
    /// Damping floor `λ₀`.
    pub min_damping: f64,
    /// Coefficient `c` of the error-dependent (Levenberg–Marquardt) damping `c·|e|²`.
    pub error_damping: f64,
    /// Trust region: largest change of any single joint in one iteration (m or rad). The
    /// damping is raised above `λ₀² + c·|e|²` until the step respects it, which is what
    /// tames the `1/σ` blow-up near singularities.
    pub max_joint_step: f64,
    /// Gain (0..1) of the null-space pull toward the seed per iteration.
    pub seed_pull_gain: f64,
    /// A preferred value per joint (`None` = no preference) and the gain (0..1) of a
    /// null-space pull toward it per iteration. Redundant IK warm-started along a path is
    /// not repeatable: going back and forth between two hand positions drifts the
    /// redundant joints (the base yaw, arm roll and wrist roll of a hand whose yaw is free)
    /// a little each time until one reaches its limit. A weak pull toward a rest posture,
    /// in the null space so the hand is not disturbed, bounds that drift.
    pub rest: [Option<f64>; 8],
    pub rest_pull_gain: f64,
    /// Give up an attempt after this many consecutive iterations in which the squared
    /// residual fell by less than `stall_ratio` (relative).
    pub stall_iterations: usize,
    /// Relative decrease of the squared residual per iteration that counts as progress.
    pub stall_ratio: f64,
    /// Extra attempts from deterministically perturbed arm seeds if the first fails
    /// (the base part of the seed is kept).
    pub restarts: usize,
    /// A seed whose hand is farther than this from the target (m), or whose orientation
    /// is off by more than `cold_start_angle` (rad), is a cold start: the first attempt
    /// begins at the closest entry of the start table (pre-solved arm configurations, see
    /// `start_table.rs`), the seed is the second. `f64::INFINITY` turns the table off.
    pub cold_start_distance: f64,
    pub cold_start_angle: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            weights: [200.0, 30.0, 5.0, 200.0, 5.0, 1.0, 1.0, 1.0],
            lock_base: false,
            max_iterations: 300,
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            hand_up_axis: HAND_UP_AXIS,
            max_position_step: 0.2,
            max_orientation_step: 0.5,
            min_damping: 1e-4,
            error_damping: 0.1,
            max_joint_step: 0.4,
            seed_pull_gain: 0.1,
            rest: [None; 8],
            rest_pull_gain: 0.0,
            stall_iterations: 10,
            stall_ratio: 1e-3,
            restarts: 16,
            cold_start_distance: 0.3,
            cold_start_angle: 1.0,
        }
    }
}

impl IkOptions {
    /// Defaults with the base locked (arm-only IK).
    pub fn arm_only() -> Self {
        Self {
            lock_base: true,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<(), IkError> {
        let bad = |m: String| Err(IkError::InvalidOptions(m));
        if self.weights.iter().any(|w| !w.is_finite() || *w <= 0.0) {
            return bad(format!(
                "weights must be positive and finite: {:?}",
                self.weights
            ));
        }
        for (name, v) in [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("max_position_step", self.max_position_step),
            ("max_orientation_step", self.max_orientation_step),
            ("max_joint_step", self.max_joint_step),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(format!("{name} must be positive and finite, got {v}"));
            }
        }
        for (name, v) in [
            ("cold_start_distance", self.cold_start_distance),
            ("cold_start_angle", self.cold_start_angle),
        ] {
            if v.is_nan() || v <= 0.0 {
                return bad(format!("{name} must be positive (inf = never), got {v}"));
            }
        }
        for (name, v) in [
            ("min_damping", self.min_damping),
            ("error_damping", self.error_damping),
            ("stall_ratio", self.stall_ratio),
            ("seed_pull_gain", self.seed_pull_gain),
            ("rest_pull_gain", self.rest_pull_gain),
        ] {
            if !v.is_finite() || v < 0.0 {
                return bad(format!("{name} must be non-negative and finite, got {v}"));
            }
        }
        if self.seed_pull_gain > 1.0 || self.rest_pull_gain > 1.0 {
            return bad(format!(
                "seed_pull_gain and rest_pull_gain must be at most 1, got {} and {}",
                self.seed_pull_gain, self.rest_pull_gain
            ));
        }
        if self.rest.iter().flatten().any(|v| !v.is_finite()) {
            return bad(format!("rest values must be finite: {:?}", self.rest));
        }
        if self.max_iterations == 0 || self.stall_iterations == 0 {
            return bad("max_iterations and stall_iterations must be at least 1".into());
        }
        if !self.hand_up_axis.iter().all(|v| v.is_finite()) || self.hand_up_axis.norm() < 1e-9 {
            return bad(format!(
                "hand_up_axis must be a finite non-zero vector, got {}",
                self.hand_up_axis
            ));
        }
        Ok(())
    }
}

/// A converged IK solution (within both tolerances and the joint limits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    pub q: WholeBody,
    /// Iterations used, summed over all attempts.
    pub iterations: usize,
    /// The hand's (`hand_palm_link`) position at `q`, in `odom` (m).
    pub position: Vector3<f64>,
    /// Remaining hand position error (m).
    pub position_error: f64,
    /// Remaining orientation error (rad; 0 for `Free`).
    pub orientation_error: f64,
}

/// Why IK gave no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// No configuration within the limits met the tolerances; `best` is the closest one
    /// found (within the limits).
    #[error("IK target unreachable: residual {residual_m:.4} m, {residual_rad:.4} rad")]
    Unreachable {
        residual_m: f64,
        residual_rad: f64,
        best: WholeBody,
    },
    /// NaN/inf or degenerate target.
    #[error("invalid IK target: {0}")]
    InvalidTarget(String),
    /// NaN/inf in the seed.
    #[error("invalid IK seed: {0}")]
    InvalidSeed(String),
    /// Out-of-range solver options.
    #[error("invalid IK options: {0}")]
    InvalidOptions(String),
}

/// Validated orientation goal.
#[derive(Debug, Clone, Copy)]
enum Goal {
    Free,
    Full(UnitQuaternion<f64>),
    Upright {
        axis_world: Unit<Vector3<f64>>,
        hand_axis: Unit<Vector3<f64>>,
    },
}

impl Goal {
    fn start_goal(&self) -> StartGoal {
        match self {
            Goal::Free => StartGoal::Free,
            Goal::Full(r) => StartGoal::Full(r.to_rotation_matrix()),
            Goal::Upright {
                axis_world,
                hand_axis,
            } => StartGoal::Upright {
                hand_axis: hand_axis.into_inner(),
                axis_world: axis_world.into_inner(),
            },
        }
    }
}

/// Task at one configuration: error rows and Jacobian rows (unused rows are zero).
#[derive(Clone, Copy)]
struct Task {
    /// The hand position at the task's configuration.
    position: Vector3<f64>,
    e: Vector6<f64>,
    jac: Matrix6x8,
    pos_err: f64,
    rot_err: f64,
}

/// Result of one attempt.
struct Attempt {
    q: WholeBody,
    /// The hand position at `q`.
    position: Vector3<f64>,
    iterations: usize,
    pos_err: f64,
    rot_err: f64,
    converged: bool,
}

/// Any unit vector perpendicular to `a`.
fn perpendicular(a: &Vector3<f64>) -> Vector3<f64> {
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    a.cross(&helper).normalize()
}

/// Rotation error for `Upright`: (angle between the axes, unit rotation direction).
fn axis_error(a: &Vector3<f64>, target: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let c = a.cross(target);
    let s = c.norm();
    let angle = s.atan2(a.dot(target));
    let dir = if s > 1e-12 { c / s } else { perpendicular(a) };
    (angle, dir)
}

fn clamp_norm<const N: usize>(v: &mut nalgebra::SVector<f64, N>, max: f64) {
    let n = v.norm();
    if n > max {
        *v *= max / n;
    }
}

/// The seed's "other wrist branch": `arm_roll`, `wrist_flex`, `wrist_roll` form a
/// roll–pitch–roll wrist whose axes meet in one point, so `(a, b, c)` and
/// `(a ± π, −b, c ± π)` give the same hand pose. Starting there lets the solver reach a
/// solution whose branch is cut off from the seed by joint limits. (For a model without
/// that structure this is just another start point.) Clamped into the limits.
pub(crate) fn wrist_flipped(seed: &WholeBody, lo: &WholeBody, hi: &WholeBody) -> WholeBody {
    use std::f64::consts::PI;
    let flip = |i: usize, v: f64| {
        let (up, down) = (v + PI, v - PI);
        if up <= hi[i] {
            up
        } else if down >= lo[i] {
            down
        } else if up - hi[i] < lo[i] - down {
            hi[i]
        } else {
            lo[i]
        }
    };
    let mut q = *seed;
    q[ARM_OFFSET + 2] = flip(ARM_OFFSET + 2, seed[ARM_OFFSET + 2]);
    q[ARM_OFFSET + 3] = (-seed[ARM_OFFSET + 3]).clamp(lo[ARM_OFFSET + 3], hi[ARM_OFFSET + 3]);
    q[ARM_OFFSET + 4] = flip(ARM_OFFSET + 4, seed[ARM_OFFSET + 4]);
    q
}

impl HsrKinematics {
    fn validate_target(&self, target: &IkTarget, opts: &IkOptions) -> Result<Goal, IkError> {
        if !target.position.iter().all(|v| v.is_finite()) {
            return Err(IkError::InvalidTarget(format!(
                "position is not finite: {}",
                target.position
            )));
        }
        match target.orientation {
            OrientationGoal::Free => Ok(Goal::Free),
            OrientationGoal::Full(r) => {
                let c = r.as_ref().coords;
                let n = c.norm();
                if !c.iter().all(|v| v.is_finite()) || !(0.5..=2.0).contains(&n) {
                    return Err(IkError::InvalidTarget(format!(
                        "orientation is not a finite unit quaternion: {c}"
                    )));
                }
                Ok(Goal::Full(UnitQuaternion::new_normalize(*r.as_ref())))
            }
            OrientationGoal::Upright { axis_world } => {
                if !axis_world.iter().all(|v| v.is_finite()) || axis_world.norm() < 1e-9 {
                    return Err(IkError::InvalidTarget(format!(
                        "upright axis must be finite and non-zero: {axis_world}"
                    )));
                }
                Ok(Goal::Upright {
                    axis_world: Unit::new_normalize(axis_world),
                    hand_axis: Unit::new_normalize(opts.hand_up_axis),
                })
            }
        }
    }

    /// Position error vector and orientation error angle at `q` (FK only).
    fn residual(&self, q: &WholeBody, p_goal: &Vector3<f64>, goal: &Goal) -> (f64, f64) {
        let pose = self.hand_pose(q);
        let pos = (p_goal - pose.translation.vector).norm();
        let rot = match goal {
            Goal::Free => 0.0,
            Goal::Full(r) => pose.rotation.angle_to(r),
            Goal::Upright {
                axis_world,
                hand_axis,
            } => axis_error(&(pose.rotation * hand_axis.into_inner()), axis_world).0,
        };
        (pos, rot)
    }

    fn task(&self, q: &WholeBody, p_goal: &Vector3<f64>, goal: &Goal) -> Task {
        let (pose, j) = self.pose_and_jacobian(q);
        let mut e = Vector6::zeros();
        let mut jac = Matrix6x8::zeros();
        let dp = p_goal - pose.translation.vector;
        e.fixed_rows_mut::<3>(0).copy_from(&dp);
        jac.fixed_rows_mut::<3>(0).copy_from(&j.fixed_rows::<3>(0));
        let rot_err = match goal {
            Goal::Free => 0.0,
            Goal::Full(r) => {
                let w = (r * pose.rotation.inverse()).scaled_axis();
                e.fixed_rows_mut::<3>(3).copy_from(&w);
                jac.fixed_rows_mut::<3>(3).copy_from(&j.fixed_rows::<3>(3));
                w.norm()
            }
            Goal::Upright {
                axis_world,
                hand_axis,
            } => {
                let a = pose.rotation * hand_axis.into_inner();
                let (angle, b1) = axis_error(&a, axis_world);
                let b2 = a.cross(&b1).normalize();
                let jw = j.fixed_rows::<3>(3);
                e[3] = angle;
                jac.row_mut(3).copy_from(&(b1.transpose() * jw));
                jac.row_mut(4).copy_from(&(b2.transpose() * jw));
                angle
            }
        };
        Task {
            position: pose.translation.vector,
            e,
            jac,
            pos_err: dp.norm(),
            rot_err,
        }
    }

    /// Whole-body IK for `hand_palm_link` (see the `ik` module docs for the method).
    ///
    /// `seed` is the current state (clamped into the limits before use); with
    /// `opts.lock_base` the base joints keep the seed's values. The returned `q` is always
    /// within the joint limits.
    ///
    /// # Errors
    /// [`IkError::InvalidTarget`] / [`IkError::InvalidSeed`] / [`IkError::InvalidOptions`]
    /// for NaN/inf or out-of-range input; [`IkError::Unreachable`] if no configuration
    /// within the limits meets both tolerances (with the closest one found).
    pub fn ik(
        &self,
        target: &IkTarget,
        seed: &WholeBody,
        opts: &IkOptions,
    ) -> Result<IkSolution, IkError> {
        opts.validate()?;
        let goal = self.validate_target(target, opts)?;
        if !seed.iter().all(|v| v.is_finite()) {
            return Err(IkError::InvalidSeed(format!("seed is not finite: {seed}")));
        }
        let seed = self.clamp_to_limits(seed);
        let (lo, hi) = self.position_bounds();
        let mut iterations = 0;
        let mut best: Option<Attempt> = None;
        let mut rng = crate::rng::Rng::from_state(0x00C0_FFEE);
        // restarts cannot help a target that is out of reach: one attempt for `best`
        let reachable = self.may_reach(
            &target.position,
            opts.lock_base.then(|| base_of(&seed)).as_ref(),
        );
        let restarts = if reachable { opts.restarts } else { 0 };
        // a seed far from the target is no better a start than any other: begin at the
        // start table's closest entry and keep the seed for the next attempt
        let seed_task = self.task(&seed, &target.position, &goal);
        let cold = reachable
            && (seed_task.pos_err > opts.cold_start_distance
                || seed_task.rot_err > opts.cold_start_angle);
        // cold: the table's closest entry, the seed, its wrist flip, the table's next
        // closest entries, then random arms; warm: the same without the table
        let table = cold.then(|| {
            let place_base =
                !opts.lock_base && !self.may_reach(&target.position, Some(&base_of(&seed)));
            self.start_table()
                .starts(&target.position, &goal.start_goal(), &seed, place_base)
        });
        let first = usize::from(!cold);
        for attempt_no in first..=restarts + 1 {
            let from_table = table.as_ref().and_then(|t| match attempt_no {
                0 => t.get(0),
                3.. => t.get(attempt_no - 2),
                _ => None,
            });
            let start = match (attempt_no, from_table) {
                (_, Some(s)) => s,
                (1, None) => seed,
                (2, None) => wrist_flipped(&seed, &lo, &hi),
                _ => {
                    // a pseudo-random arm configuration; the base stays at the seed
                    WholeBody::from_fn(|i, _| {
                        if i < ARM_OFFSET {
                            seed[i]
                        } else {
                            rng.range(lo[i], hi[i])
                        }
                    })
                }
            };
            // the table's start is far from the seed on purpose: pulling back toward the
            // seed through the null space would undo it
            let pull_to = if from_table.is_some() { start } else { seed };
            let start_task = (attempt_no == 1).then_some(seed_task);
            let a = self.attempt(
                &target.position,
                &goal,
                &start,
                start_task,
                &pull_to,
                opts,
                &lo,
                &hi,
            );
            iterations += a.iterations;
            if a.converged {
                return Ok(IkSolution {
                    q: a.q,
                    position: a.position,
                    iterations,
                    position_error: a.pos_err,
                    orientation_error: a.rot_err,
                });
            }
            let better = best.as_ref().is_none_or(|b| {
                a.pos_err * a.pos_err + a.rot_err * a.rot_err
                    < b.pos_err * b.pos_err + b.rot_err * b.rot_err
            });
            if better {
                best = Some(a);
            }
        }
        let (residual_m, residual_rad, best) = match best {
            Some(b) => (b.pos_err, b.rot_err, b.q),
            None => {
                let (p, r) = self.residual(&seed, &target.position, &goal);
                (p, r, seed)
            }
        };
        Err(IkError::Unreachable {
            residual_m,
            residual_rad,
            best,
        })
    }

    /// Arm-only IK first (base locked at the seed); if that fails and `opts` does not lock
    /// the base, whole-body IK from the same seed. This is what an executor wants when the
    /// base should move only if the arm alone cannot reach.
    ///
    /// # Errors
    /// As [`HsrKinematics::ik`]; `Unreachable` carries the whole-body attempt's residual.
    pub fn ik_prefer_arm(
        &self,
        target: &IkTarget,
        seed: &WholeBody,
        opts: &IkOptions,
    ) -> Result<IkSolution, IkError> {
        let arm = IkOptions {
            lock_base: true,
            ..opts.clone()
        };
        match self.ik(target, seed, &arm) {
            Ok(s) => Ok(s),
            Err(IkError::Unreachable { .. }) if !opts.lock_base => self.ik(target, seed, opts),
            Err(e) => Err(e),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn attempt(
        &self,
        p_goal: &Vector3<f64>,
        goal: &Goal,
        start: &WholeBody,
        start_task: Option<Task>,
        seed: &WholeBody,
        opts: &IkOptions,
        lo: &WholeBody,
        hi: &WholeBody,
    ) -> Attempt {
        let base_active = !opts.lock_base;
        let active0: [bool; 8] = std::array::from_fn(|i| i >= ARM_OFFSET || base_active);
        let w_min = opts
            .weights
            .iter()
            .zip(active0)
            .filter(|(_, a)| *a)
            .map(|(w, _)| *w)
            .fold(f64::INFINITY, f64::min);
        let w_isqrt: [f64; 8] = std::array::from_fn(|i| (w_min / opts.weights[i]).sqrt());

        let mut q = *start;
        let mut task = start_task.unwrap_or_else(|| self.task(&q, p_goal, goal));
        let mut stall = 0;
        let mut iterations = 0;
        loop {
            if task.pos_err <= opts.position_tolerance && task.rot_err <= opts.orientation_tolerance
            {
                return Attempt {
                    q,
                    position: task.position,
                    iterations,
                    pos_err: task.pos_err,
                    rot_err: task.rot_err,
                    converged: true,
                };
            }
            if iterations >= opts.max_iterations || stall >= opts.stall_iterations {
                break;
            }
            iterations += 1;
            let merit = task.pos_err * task.pos_err + task.rot_err * task.rot_err;

            let mut e = task.e;
            {
                let mut ep = e.fixed_rows::<3>(0).into_owned();
                clamp_norm(&mut ep, opts.max_position_step);
                e.fixed_rows_mut::<3>(0).copy_from(&ep);
                let mut er = e.fixed_rows::<3>(3).into_owned();
                clamp_norm(&mut er, opts.max_orientation_step);
                e.fixed_rows_mut::<3>(3).copy_from(&er);
            }
            let pull = WholeBody::from_fn(|i, _| {
                if active0[i] {
                    let rest = opts.rest[i].map_or(0.0, |r| opts.rest_pull_gain * (r - q[i]));
                    opts.seed_pull_gain * (seed[i] - q[i]) + rest
                } else {
                    0.0
                }
            });

            let mut accepted = None;
            for use_pull in [true, false] {
                if !use_pull && pull.iter().all(|v| *v == 0.0) {
                    break;
                }
                let step = self.bounded_step(
                    &task,
                    &e,
                    &q,
                    active0,
                    &w_isqrt,
                    use_pull.then_some(&pull),
                    opts,
                    lo,
                    hi,
                );
                let mut alpha = 1.0;
                for k in 0..10 {
                    let qn =
                        WholeBody::from_fn(|i, _| (q[i] + alpha * step[i]).clamp(lo[i], hi[i]));
                    // the full step is nearly always taken: its task (pose and Jacobian)
                    // serves the next iteration; shorter ones only need the pose
                    let (pe, re, t) = if k == 0 {
                        let t = self.task(&qn, p_goal, goal);
                        (t.pos_err, t.rot_err, Some(t))
                    } else {
                        let (pe, re) = self.residual(&qn, p_goal, goal);
                        (pe, re, None)
                    };
                    if pe * pe + re * re < merit {
                        accepted = Some((qn, pe * pe + re * re, t));
                        break;
                    }
                    alpha *= 0.5;
                }
                if accepted.is_some() {
                    break;
                }
            }
            let Some((qn, merit_new, task_new)) = accepted else {
                break; // no descent direction left: local minimum of the residual
            };
            if merit - merit_new < opts.stall_ratio * merit {
                stall += 1;
            } else {
                stall = 0;
            }
            q = qn;
            task = task_new.unwrap_or_else(|| self.task(&q, p_goal, goal));
        }
        Attempt {
            q,
            position: task.position,
            iterations,
            pos_err: task.pos_err,
            rot_err: task.rot_err,
            converged: false,
        }
    }

    /// One weighted DLS step with the joint limits enforced by a clamping loop.
    #[allow(clippy::too_many_arguments)]
    fn bounded_step(
        &self,
        task: &Task,
        e: &Vector6<f64>,
        q: &WholeBody,
        mut active: [bool; 8],
        w_isqrt: &[f64; 8],
        pull: Option<&WholeBody>,
        opts: &IkOptions,
        lo: &WholeBody,
        hi: &WholeBody,
    ) -> WholeBody {
        let mut fixed = WholeBody::zeros();
        let mut e_work = *e;
        let mut dq = WholeBody::zeros();
        for _ in 0..=8 {
            dq = dls_step(&task.jac, &e_work, &active, w_isqrt, pull, opts);
            let mut hit = false;
            for j in 0..8 {
                if !active[j] {
                    continue;
                }
                let qn = q[j] + dq[j];
                if qn > hi[j] || qn < lo[j] {
                    let d = qn.clamp(lo[j], hi[j]) - q[j];
                    fixed[j] = d;
                    active[j] = false;
                    e_work -= task.jac.column(j) * d;
                    dq[j] = 0.0;
                    hit = true;
                }
            }
            if !hit {
                break;
            }
        }
        dq + fixed
    }
}

/// `Δq = W^{-1/2} (J_w⁺ e + N_w · W^{1/2} pull)` with `J_w = J W^{-1/2}` (inactive columns
/// zeroed), damped pseudo-inverse `J_w⁺ = Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ`, and `N_w` the projector
/// onto the null space of `J_w`.
///
/// `λ² = λ₀² + c·|e|²`, raised (log-bisection on `ln λ²`) until no joint of
/// the task step exceeds `max_joint_step`: away from singularities this is plain
/// Levenberg–Marquardt, near one the small `σᵢ` would blow the step up and `λ` grows.
fn dls_step(
    jac: &Matrix6x8,
    e: &Vector6<f64>,
    active: &[bool; 8],
    w_isqrt: &[f64; 8],
    pull: Option<&WholeBody>,
    opts: &IkOptions,
) -> WholeBody {
    let mut jw = *jac;
    let mut scale = [0.0; 8];
    for c in 0..8 {
        if active[c] {
            scale[c] = w_isqrt[c];
        }
        jw.column_mut(c).scale_mut(scale[c]);
    }
    if !jw.iter().all(|v| v.is_finite()) || !e.iter().all(|v| v.is_finite()) {
        return WholeBody::zeros(); // cannot happen for validated input; never feed NaN to the solver
    }
    // `J_w⁺ e = J_wᵀ (J_w J_wᵀ + λ² I)⁻¹ e`: a Cholesky solve of the 6×6 Gram matrix per
    // damping value costs a small fraction of the SVD of `J_w` (or the eigen-decomposition
    // of the Gram matrix), even with the few re-solves the trust region needs. Task rows
    // that are not in use (zero in `J_w` and `e`) get a unit diagonal so the matrix stays
    // positive definite without damping; their solution is 0.
    let mut gram = jw * jw.transpose();
    for r in 0..6 {
        if jw.row(r).iter().all(|v| *v == 0.0) {
            gram[(r, r)] = 1.0;
        }
    }
    // a relative floor so an undamped solve of a singular Gram matrix still factorises
    let floor = 1e-12 * gram.trace().max(1e-300);
    let solve = |lam2: f64, rhs: &Vector6<f64>| {
        let mut m = gram;
        for r in 0..6 {
            m[(r, r)] += lam2.max(floor);
        }
        nalgebra::Cholesky::new(m).map(|c| c.solve(rhs))
    };
    let task_step = |lam2: f64| {
        let Some(y) = solve(lam2, e) else {
            return WholeBody::zeros();
        };
        let dz = jw.tr_mul(&y);
        WholeBody::from_fn(|i, _| dz[i] * scale[i])
    };
    let too_big = |dq: &WholeBody| dq.amax() > opts.max_joint_step;
    let lam2_0 = opts.min_damping * opts.min_damping + opts.error_damping * e.norm_squared();
    let mut dq = task_step(lam2_0);
    if too_big(&dq) {
        // bracket, then bisect ln λ² for the smallest damping that respects the trust
        // region (to 1/1000 of a factor e⁴: the bound, not λ, is what matters)
        let mut lo_l = lam2_0.max(1e-16).ln();
        let mut hi_l = lo_l;
        for _ in 0..20 {
            hi_l += 4.0;
            if !too_big(&task_step(hi_l.exp())) {
                break;
            }
            lo_l = hi_l;
        }
        for _ in 0..12 {
            let mid = 0.5 * (lo_l + hi_l);
            if too_big(&task_step(mid.exp())) {
                lo_l = mid;
            } else {
                hi_l = mid;
            }
        }
        dq = task_step(hi_l.exp());
    }
    if let Some(pull) = pull {
        let mut pz = WholeBody::from_fn(|i, _| {
            if scale[i] > 0.0 {
                pull[i] / scale[i]
            } else {
                0.0
            }
        });
        // remove the row-space part: pz −= J_wᵀ (J_w J_wᵀ)⁻¹ J_w pz (floor-regularised)
        if let Some(y) = solve(0.0, &(jw * pz)) {
            pz -= jw.tr_mul(&y);
        }
        dq += WholeBody::from_fn(|i, _| pz[i] * scale[i]);
    }
    dq
}

#[cfg(test)]
mod tests {
    use super::super::tests::official;
    use super::super::{arm_of, base_of, whole_body};
    use super::*;
    use crate::rng::Rng;

    fn check_within(k: &HsrKinematics, q: &WholeBody) {
        assert!(k.within_limits(q, 1e-12), "outside limits: {q}");
    }

    /// Round trip: FK of random configurations, solved from an independent random seed.
    fn round_trip(mode: &str, lock_base: bool, n: usize, seed: u64) -> (usize, usize) {
        let k = HsrKinematics::default_model();
        let mut rng = Rng::from_state(seed);
        let opts = IkOptions {
            lock_base,
            ..IkOptions::default()
        };
        let mut ok = 0;
        let mut iters = 0;
        for _ in 0..n {
            let q_true = k.random_configuration(&mut rng, 1.0);
            let mut q_seed = k.random_configuration(&mut rng, 1.0);
            if lock_base {
                // arm-only: the target must be reachable from the seed's base pose
                for i in 0..3 {
                    q_seed[i] = q_true[i];
                }
            }
            let pose = k.hand_pose(&q_true);
            let target = match mode {
                "free" => IkTarget::position(pose.translation.vector),
                "full" => IkTarget::pose(&pose),
                _ => IkTarget {
                    position: pose.translation.vector,
                    orientation: OrientationGoal::Upright {
                        axis_world: pose.rotation * HAND_UP_AXIS,
                    },
                },
            };
            match k.ik(&target, &q_seed, &opts) {
                Ok(sol) => {
                    check_within(&k, &sol.q);
                    let got = k.hand_pose(&sol.q);
                    let dp = (got.translation.vector - pose.translation.vector).norm();
                    assert!(dp < 1e-3, "{mode}: reported success but off by {dp} m");
                    assert!(sol.position_error <= opts.position_tolerance);
                    assert!((got.translation.vector - sol.position).norm() < 1e-12);
                    let dr = match mode {
                        "free" => 0.0,
                        "full" => got.rotation.angle_to(&pose.rotation),
                        _ => {
                            axis_error(
                                &(got.rotation * HAND_UP_AXIS),
                                &(pose.rotation * HAND_UP_AXIS),
                            )
                            .0
                        }
                    };
                    assert!(dr < 1f64.to_radians(), "{mode}: off by {dr} rad");
                    if lock_base {
                        assert_eq!(base_of(&sol.q), base_of(&q_seed), "base moved");
                    }
                    ok += 1;
                    iters += sol.iterations;
                }
                Err(IkError::Unreachable { best, .. }) => check_within(&k, &best),
                Err(e) => panic!("unexpected error {e}"),
            }
        }
        (ok, iters)
    }

    fn assert_rate(mode: &str, lock_base: bool, n: usize, seed: u64) {
        let (ok, iters) = round_trip(mode, lock_base, n, seed);
        let rate = ok as f64 / n as f64;
        eprintln!(
            "{mode} lock_base={lock_base}: {ok}/{n} ({:.1} %), mean iterations {:.1}",
            100.0 * rate,
            iters as f64 / ok.max(1) as f64
        );
        assert!(rate >= 0.99, "{mode} success rate {rate}");
    }

    #[test]
    fn ik_round_trip_full() {
        assert_rate("full", false, 400, 11);
    }

    #[test]
    fn ik_round_trip_upright() {
        assert_rate("upright", false, 400, 12);
    }

    #[test]
    fn ik_round_trip_free() {
        assert_rate("free", false, 400, 13);
    }

    #[test]
    fn ik_round_trip_arm_only() {
        assert_rate("upright", true, 400, 14);
        assert_rate("free", true, 400, 15);
    }

    #[test]
    fn ik_official_model_agrees() {
        let ours = HsrKinematics::default_model();
        let theirs = official();
        let target = IkTarget::upright(Vector3::new(0.5, 0.078, 0.8));
        let q0 = WholeBody::zeros();
        let a = ours.ik(&target, &q0, &IkOptions::default()).expect("ours");
        let b = theirs
            .ik(&target, &q0, &IkOptions::default())
            .expect("official");
        assert!((a.q - b.q).norm() < 1e-6, "{} vs {}", a.q, b.q);
    }

    #[test]
    fn handover_targets_from_the_thesis() {
        // spec §2: standing / seated / lying / default hand-over positions in base_link
        let k = HsrKinematics::default_model();
        let neutral = whole_body([0.0; 3], [0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0]);
        for p in [
            Vector3::new(0.4, 0.078, 1.0),
            Vector3::new(0.5, 0.078, 0.7),
            Vector3::new(0.7, 0.078, 0.7),
            Vector3::new(0.5, 0.078, 0.8),
        ] {
            let target = IkTarget::upright(p);
            let sol = k
                .ik_prefer_arm(&target, &neutral, &IkOptions::default())
                .unwrap_or_else(|e| panic!("{p}: {e}"));
            check_within(&k, &sol.q);
            let got = k.hand_pose(&sol.q);
            assert!((got.translation.vector - p).norm() < 1e-3);
            let up = got.rotation * HAND_UP_AXIS;
            assert!(up.angle(&Vector3::z()) < 1e-3);
            // a target in reach of the arm must not move the base
            if p.x <= 0.5 {
                assert_eq!(base_of(&sol.q), [0.0; 3], "{p}: base moved: {}", sol.q);
            }
        }
    }

    #[test]
    fn solution_stays_close_to_seed() {
        // a target 1 cm from the current hand position: the solution is a small motion
        let k = HsrKinematics::default_model();
        let mut rng = Rng::from_state(99);
        for _ in 0..100 {
            let seed = k.random_configuration(&mut rng, 1.0);
            let pose = k.hand_pose(&seed);
            let target = IkTarget::pose(&Isometry3::from_parts(
                (pose.translation.vector + Vector3::new(0.01, 0.0, 0.0)).into(),
                pose.rotation,
            ));
            let Ok(sol) = k.ik(&target, &seed, &IkOptions::default()) else {
                continue; // near a limit the small move may be infeasible
            };
            let dq = sol.q - seed;
            assert!(dq.norm() < 0.2, "jumped: {dq}");
        }
    }

    #[test]
    fn weights_are_costs() {
        // 15 cm forward of the carry pose: the arm or the base can do it
        let k = HsrKinematics::default_model();
        let seed = whole_body([0.0; 3], [0.2, -0.3, 0.0, -1.27, 0.0]);
        let p = k.hand_pose(&seed).translation.vector + Vector3::new(0.15, 0.0, 0.0);
        let target = IkTarget::upright(p);
        let solve = |w_base_x: f64| {
            let mut opts = IkOptions::default();
            opts.weights[0] = w_base_x;
            k.ik(&target, &seed, &opts).expect("reachable")
        };
        let expensive_base = solve(1e4);
        let cheap_base = solve(1e-2);
        assert!(expensive_base.q[0].abs() < 0.01, "{}", expensive_base.q);
        assert!(cheap_base.q[0] > 0.1, "{}", cheap_base.q);
    }

    #[test]
    fn reach_bound_is_conservative() {
        let k = HsrKinematics::default_model();
        let mut rng = Rng::from_state(5);
        for _ in 0..2000 {
            let q = k.random_configuration(&mut rng, 2.0);
            let p = k.hand_pose(&q).translation.vector;
            assert!(k.may_reach(&p, None));
            assert!(k.may_reach(&p, Some(&base_of(&q))));
        }
        assert!(!k.may_reach(&Vector3::new(0.3, 0.0, 3.0), None));
        assert!(!k.may_reach(&Vector3::new(5.0, 0.0, 0.8), Some(&[0.0; 3])));
        assert!(k.may_reach(&Vector3::new(5.0, 0.0, 0.8), None));
    }

    #[test]
    fn unreachable_targets_are_errors() {
        let k = HsrKinematics::default_model();
        let q0 = WholeBody::zeros();
        for target in [
            IkTarget::position(Vector3::new(0.3, 0.0, 3.0)),
            IkTarget::upright(Vector3::new(0.3, 0.0, 3.0)),
        ] {
            match k.ik(&target, &q0, &IkOptions::default()) {
                Err(IkError::Unreachable {
                    residual_m, best, ..
                }) => {
                    assert!(residual_m > 1.0, "{residual_m}");
                    check_within(&k, &best);
                }
                other => panic!("expected Unreachable, got {other:?}"),
            }
        }
        // 5 m away with the base locked
        let far = IkTarget::position(Vector3::new(5.0, 0.0, 0.8));
        match k.ik(&far, &q0, &IkOptions::arm_only()) {
            Err(IkError::Unreachable {
                residual_m, best, ..
            }) => {
                assert!(residual_m > 3.5, "{residual_m}");
                check_within(&k, &best);
                assert_eq!(base_of(&best), [0.0; 3]);
            }
            other => panic!("expected Unreachable, got {other:?}"),
        }
        // ... but reachable with the base
        let sol = k
            .ik(&far, &q0, &IkOptions::default())
            .expect("base can drive");
        assert!(sol.q[0] > 4.0);
    }

    #[test]
    fn invalid_inputs_are_errors() {
        let k = HsrKinematics::default_model();
        let q0 = WholeBody::zeros();
        let opts = IkOptions::default();
        let nan = IkTarget::position(Vector3::new(f64::NAN, 0.0, 1.0));
        assert!(matches!(
            k.ik(&nan, &q0, &opts),
            Err(IkError::InvalidTarget(_))
        ));
        let inf = IkTarget::upright(Vector3::new(0.5, f64::INFINITY, 1.0));
        assert!(matches!(
            k.ik(&inf, &q0, &opts),
            Err(IkError::InvalidTarget(_))
        ));
        let zero_axis = IkTarget {
            position: Vector3::new(0.5, 0.0, 0.8),
            orientation: OrientationGoal::Upright {
                axis_world: Vector3::zeros(),
            },
        };
        assert!(matches!(
            k.ik(&zero_axis, &q0, &opts),
            Err(IkError::InvalidTarget(_))
        ));
        let bad_q =
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        let t = IkTarget {
            position: Vector3::new(0.5, 0.0, 0.8),
            orientation: OrientationGoal::Full(bad_q),
        };
        assert!(matches!(
            k.ik(&t, &q0, &opts),
            Err(IkError::InvalidTarget(_))
        ));
        let mut seed = q0;
        seed[4] = f64::NAN;
        let ok_target = IkTarget::position(Vector3::new(0.5, 0.078, 0.8));
        assert!(matches!(
            k.ik(&ok_target, &seed, &opts),
            Err(IkError::InvalidSeed(_))
        ));
        let bad_opts = IkOptions {
            weights: [1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            ..IkOptions::default()
        };
        assert!(matches!(
            k.ik(&ok_target, &q0, &bad_opts),
            Err(IkError::InvalidOptions(_))
        ));
    }

    #[test]
    fn out_of_limit_seed_is_clamped() {
        let k = HsrKinematics::default_model();
        let seed = whole_body([0.0; 3], [0.8, 0.3, 0.0, -1.57, 0.0]); // lift > 0.69, flex > 0
        let sol = k
            .ik(
                &IkTarget::upright(Vector3::new(0.45, 0.078, 0.9)),
                &seed,
                &IkOptions::default(),
            )
            .expect("reachable");
        check_within(&k, &sol.q);
        assert!(arm_of(&sol.q)[0] <= 0.69);
    }
}
