//! Turning a hand-over plan into a limited whole-body joint trajectory (no DDS).
//!
//! 1. The DMP starts at the measured hand position (FK of the current joints) and ends at
//!    the plan's goal, moved from `base_footprint` at plan time into `odom`.
//! 2. It is rolled out at the controller period and every point is mapped through IK,
//!    warm-started from the previous point. If the arm alone reaches the goal the base
//!    stays put for the whole motion; otherwise whole-body IK moves the base as needed.
//!    The object is kept upright: the hand's "up" axis turns smoothly from where it is at
//!    the start to vertical.
//! 3. Limits: the goal must lie in the workspace box, every point must be reachable and
//!    within the joint position limits, else the plan is **refused** with the reason.
//!    Joint velocity limits (URDF, capped at the controller's 1 rad/s) and the end-effector
//!    speed limit are met by **slowing the whole motion down** uniformly (time scaling: the
//!    path is unchanged); if that needs more than `max_time_scale`, the plan is refused.

use nalgebra::Vector3;

use crate::{
    dmp::PositionDmp,
    kinematics::{
        base_of, base_pose, HsrKinematics, IkOptions, IkTarget, OrientationGoal, WholeBody,
        WHOLE_BODY_JOINTS,
    },
};

/// Limits and settings of the executor (the `dmp_executor` node's parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutorConfig {
    /// Controller period (s).
    pub dt: f64,
    /// Maximum hand speed (m/s).
    pub ee_speed_limit: f64,
    /// Fraction of each joint's velocity limit the plan may use (headroom for tracking).
    pub velocity_margin: f64,
    /// Workspace box for the goal, in `base_footprint` at plan time (m).
    pub workspace_min: Vector3<f64>,
    pub workspace_max: Vector3<f64>,
    /// Refuse plans that would need more slow-down than this.
    pub max_time_scale: f64,
    /// Keep the held object upright.
    pub upright: bool,
    /// Extra roll-out time after tau for the DMP to settle (fraction of tau).
    pub settle_fraction: f64,
    pub ik: IkOptions,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        ExecutorConfig {
            dt: 0.01,
            ee_speed_limit: 0.15,
            velocity_margin: 0.9,
            workspace_min: Vector3::new(0.0, -0.8, 0.2),
            workspace_max: Vector3::new(1.2, 0.8, 1.35),
            max_time_scale: 6.0,
            upright: true,
            settle_fraction: 1.5,
            // 1 mm / 0.6° is exact enough for a hand-over and keeps IK robust mid-motion.
            ik: IkOptions {
                position_tolerance: 1e-3,
                orientation_tolerance: 1e-2,
                ..IkOptions::default()
            },
        }
    }
}

/// Why a plan was refused. Nothing is commanded for a refused plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("invalid plan: {0}")]
    Invalid(String),
    #[error("workspace limit: goal {axis} = {value:.3} m is outside [{min:.3}, {max:.3}] m (base_footprint)")]
    Workspace {
        axis: char,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("unreachable: IK failed at t = {t:.2} s for hand position ({:.3}, {:.3}, {:.3}) m: {reason}", target.x, target.y, target.z)]
    Unreachable {
        t: f64,
        target: Vector3<f64>,
        reason: String,
    },
    #[error("joint limit: {joint} would reach {value:.3} outside [{lower:.3}, {upper:.3}]")]
    JointLimit {
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("{limit} limit: the motion would have to be slowed down {scale:.1}x (max {max:.1}x)")]
    TooSlow { limit: String, scale: f64, max: f64 },
    #[error("DMP: {0}")]
    Dmp(String),
}

/// A time-parameterised whole-body joint trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPlan {
    /// Times from the start (s).
    pub t: Vec<f64>,
    /// Whole-body joints (`WHOLE_BODY_JOINTS` order).
    pub q: Vec<WholeBody>,
    pub qd: Vec<WholeBody>,
    /// Hand positions in `odom`.
    pub hand: Vec<Vector3<f64>>,
    /// The goal in `odom`.
    pub goal_odom: Vector3<f64>,
    /// Whether the base moves.
    pub uses_base: bool,
    /// Uniform slow-down applied to meet the velocity limits (≥ 1).
    pub time_scale: f64,
    /// Which limit set the time scale ("none" if none).
    pub limiting: String,
}

impl JointPlan {
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }
    /// Peak hand speed (m/s).
    pub fn peak_speed(&self) -> f64 {
        self.hand
            .windows(2)
            .zip(self.t.windows(2))
            .map(|(p, t)| (p[1] - p[0]).norm() / (t[1] - t[0]).max(1e-9))
            .fold(0.0, f64::max)
    }
}

/// Plans the motion of a hand-over. `dmp` carries the shape weights, `tau` and the
/// hyper-parameters; its start and goal are set here.
pub fn plan(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    current: &WholeBody,
    goal_base: &Vector3<f64>,
    dmp: &PositionDmp,
) -> Result<JointPlan, PlanError> {
    if !current.iter().all(|v| v.is_finite()) {
        return Err(PlanError::Invalid(
            "current joint state is not finite".into(),
        ));
    }
    if !goal_base.iter().all(|v| v.is_finite()) {
        return Err(PlanError::Invalid("goal is not finite".into()));
    }
    if !(cfg.dt > 0.0 && cfg.ee_speed_limit > 0.0 && cfg.velocity_margin > 0.0) {
        return Err(PlanError::Invalid(
            "dt, ee_speed_limit and velocity_margin must be positive".into(),
        ));
    }
    for (i, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
        let (v, lo, hi) = (goal_base[i], cfg.workspace_min[i], cfg.workspace_max[i]);
        if v < lo || v > hi {
            return Err(PlanError::Workspace {
                axis,
                value: v,
                min: lo,
                max: hi,
            });
        }
    }
    let base = base_pose(&base_of(current));
    let goal_odom = base.transform_point(&(*goal_base).into()).coords;
    let start_pose = kin.hand_pose(current);
    let start = start_pose.translation.vector;

    let mut dmp = dmp.clone();
    dmp.set_start(start)
        .map_err(|e| PlanError::Dmp(e.to_string()))?;
    dmp.set_goal(goal_odom)
        .map_err(|e| PlanError::Dmp(e.to_string()))?;
    let tau = dmp.tau();
    let traj = dmp
        .rollout_for(cfg.dt, tau * (1.0 + cfg.settle_fraction))
        .map_err(|e| PlanError::Dmp(e.to_string()))?;

    // Orientation: the hand's up axis turns from its current direction to vertical.
    let up_hand = cfg.ik.hand_up_axis.normalize();
    let up0 = start_pose.rotation * up_hand;
    let orientation_at = |s: f64| -> OrientationGoal {
        if !cfg.upright {
            return OrientationGoal::Free;
        }
        let z = Vector3::z();
        let a = slerp_dir(&up0, &z, s);
        OrientationGoal::Upright { axis_world: a }
    };

    // Arm only if the arm reaches the whole path; otherwise whole body for the whole motion
    // (never switching mid-way, which would make the joints jump).
    let arm_opts = IkOptions {
        lock_base: true,
        ..cfg.ik.clone()
    };
    let body_opts = IkOptions {
        lock_base: false,
        ..cfg.ik.clone()
    };
    let goal_target = IkTarget {
        position: goal_odom,
        orientation: orientation_at(1.0),
    };
    let total = (goal_odom - start).norm().max(1e-9);
    let map_path = |opts: &IkOptions| -> Result<(Vec<WholeBody>, Vec<Vector3<f64>>), PlanError> {
        let mut q = Vec::with_capacity(traj.len());
        let mut hand = Vec::with_capacity(traj.len());
        let mut seed = *current;
        for (k, p) in traj.pos.iter().enumerate() {
            if k == 0 {
                q.push(*current);
                hand.push(start);
                continue;
            }
            // Progress along the path for the orientation blend (by distance to the goal).
            let s = (1.0 - (goal_odom - p).norm() / total).clamp(0.0, 1.0);
            let target = IkTarget {
                position: *p,
                orientation: orientation_at(s),
            };
            let sol = kin
                .ik(&target, &seed, opts)
                .map_err(|e| PlanError::Unreachable {
                    t: traj.t[k],
                    target: *p,
                    reason: e.to_string(),
                })?;
            seed = sol.q;
            q.push(sol.q);
            hand.push(kin.hand_pose(&sol.q).translation.vector);
        }
        Ok((q, hand))
    };
    let arm_path = if kin.ik(&goal_target, current, &arm_opts).is_ok() {
        Some(map_path(&arm_opts))
    } else {
        None
    };
    let (uses_base, (q, hand)) = match arm_path {
        Some(Ok(path)) => (false, path),
        _ => (true, map_path(&body_opts)?),
    };
    let n = q.len();

    // Position limits (IK keeps them; checked again because this is what gets commanded).
    let limits = kin.limits();
    for qk in &q {
        for (j, l) in limits.iter().enumerate() {
            if !l.contains(qk[j], 1e-9) {
                return Err(PlanError::JointLimit {
                    joint: l.name.to_string(),
                    value: qk[j],
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
    }

    // Velocities at the nominal timing, then the uniform slow-down.
    let dt = cfg.dt;
    let mut scale = 1.0_f64;
    let mut limiting = "none".to_string();
    for k in 1..n {
        let dq = (q[k] - q[k - 1]) / dt;
        for (j, l) in limits.iter().enumerate() {
            let r = dq[j].abs() / (l.velocity * cfg.velocity_margin);
            if r > scale {
                scale = r;
                limiting = format!("{} velocity", WHOLE_BODY_JOINTS[j]);
            }
        }
        let v = (hand[k] - hand[k - 1]).norm() / dt;
        let r = v / (cfg.ee_speed_limit * cfg.velocity_margin);
        if r > scale {
            scale = r;
            limiting = "end-effector speed".into();
        }
    }
    if scale > cfg.max_time_scale {
        return Err(PlanError::TooSlow {
            limit: limiting,
            scale,
            max: cfg.max_time_scale,
        });
    }
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt * scale).collect();
    let mut qd = vec![WholeBody::zeros(); n];
    for k in 1..n.saturating_sub(1) {
        qd[k] = (q[k + 1] - q[k - 1]) / (2.0 * dt * scale);
    }
    // Trim the slowly settling tail once the hand is within 3 mm of the goal, and end
    // exactly at the goal with one more point, timed so no limit is exceeded.
    let mut end = n;
    while end > 2 && (hand[end - 2] - goal_odom).norm() < 3e-3 {
        end -= 1;
    }
    let (mut t, mut q, mut qd, mut hand) = (t, q, qd, hand);
    t.truncate(end);
    q.truncate(end);
    qd.truncate(end);
    hand.truncate(end);
    let last_q = q[end - 1];
    let gap = (hand[end - 1] - goal_odom).norm();
    if gap > 1e-4 {
        let opts = if uses_base { &body_opts } else { &arm_opts };
        let sol = kin
            .ik(&goal_target, &last_q, opts)
            .map_err(|e| PlanError::Unreachable {
                t: t[end - 1],
                target: goal_odom,
                reason: e.to_string(),
            })?;
        let mut dt_last = (1.5 * gap / (cfg.ee_speed_limit * cfg.velocity_margin)).max(dt * scale);
        for (j, l) in limits.iter().enumerate() {
            dt_last = dt_last
                .max(1.5 * (sol.q[j] - last_q[j]).abs() / (l.velocity * cfg.velocity_margin));
        }
        t.push(t[end - 1] + dt_last);
        q.push(sol.q);
        qd.push(WholeBody::zeros());
        hand.push(kin.hand_pose(&sol.q).translation.vector);
    }
    if let Some(last) = qd.last_mut() {
        *last = WholeBody::zeros();
    }
    Ok(JointPlan {
        t,
        q,
        qd,
        hand,
        goal_odom,
        uses_base,
        time_scale: scale,
        limiting,
    })
}

/// Spherical interpolation between two directions.
fn slerp_dir(a: &Vector3<f64>, b: &Vector3<f64>, s: f64) -> Vector3<f64> {
    let a = a.normalize();
    let b = b.normalize();
    let dot = a.dot(&b).clamp(-1.0, 1.0);
    let angle = dot.acos();
    if angle < 1e-9 {
        return b;
    }
    let axis = a.cross(&b);
    let axis = if axis.norm() < 1e-9 {
        a.cross(&Vector3::x())
            .try_normalize(1e-9)
            .unwrap_or(Vector3::y())
    } else {
        axis.normalize()
    };
    nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), angle * s) * a
}
