//! Turning a hand-over plan into a limited whole-body joint trajectory (no DDS).
//!
//! 1. The DMP starts at the measured hand position (FK of the current joints) and ends at
//!    the plan's goal, moved from `base_footprint` at plan time into `odom`.
//! 2. It is rolled out at the controller period and every point is mapped through IK,
//!    warm-started from the previous point. If the arm alone reaches the goal the base
//!    stays put for the whole motion; otherwise whole-body IK moves the base as needed.
//!    The object is kept upright: the hand's "up" axis turns smoothly from where it is at
//!    the start to vertical.
//! 3. Limits: every hand position must lie in the workspace box, every point must be reachable and
//!    within the joint position limits, else the plan is **refused** with the reason.
//!    Joint velocity limits (URDF, capped at the controller's 1 rad/s) and the end-effector
//!    speed limit are met by **slowing the whole motion down** (a larger DMP time constant:
//!    from rest the path is unchanged); if that needs more than `max_time_scale`, the plan
//!    is refused.
//! 4. A replan mid-motion ([`plan_from`]) starts from the running command's position and
//!    velocity, so the joint velocities do not jump. [`horizon`] samples a plan in time
//!    (the command at any instant, rolling-horizon windows, the stopping point).

pub mod horizon;

use nalgebra::Vector3;

use crate::{
    motion::kinematics::{
        base_of, base_pose, HsrKinematics, IkError, IkOptions, IkTarget, OrientationGoal,
        WholeBody, WHOLE_BODY_JOINTS,
    },
    motion::limits::JointLimit,
    skill::dmp::DmpError,
    skill::dmp::PositionDmp,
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
    /// Workspace box for every hand position, in `base_footprint` at plan time (m).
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
            // Tight tolerances: each point is solved warm-started from the previous one, a
            // step of about 1 mm; an IK that stopped anywhere within a 1 mm tolerance would
            // make the commanded path stair-step (velocity spikes of 0.1 m/s at 100 Hz).
            ik: IkOptions {
                position_tolerance: 1e-5,
                orientation_tolerance: 1e-4,
                ..IkOptions::default()
            },
        }
    }
}

/// Why a plan was refused. Nothing is commanded for a refused plan.
#[derive(Debug, thiserror::Error)]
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
    #[error("unreachable: IK failed at t = {t:.2} s for hand position ({:.3}, {:.3}, {:.3}) m: {source}", target.x, target.y, target.z)]
    Unreachable {
        t: f64,
        target: Vector3<f64>,
        #[source]
        source: IkError,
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
    Dmp(#[from] DmpError),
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

/// Where a motion starts: the commanded joint positions and velocities at its start time.
/// A motion from rest starts at the measured joints; a replan mid-motion starts from the
/// running plan's command at the new start time, so the joint velocities are continuous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionStart {
    pub q: WholeBody,
    pub qd: WholeBody,
    /// The goal (in `odom`) the running motion was heading for, if any: the new DMP's
    /// filtered goal starts there and moves to the new goal at the DMP's goal-filter rate
    /// (`alpha_g`), a DMP goal change, so the acceleration does not jump either.
    pub goal_from: Option<Vector3<f64>>,
}

impl MotionStart {
    pub fn at_rest(q: WholeBody) -> MotionStart {
        MotionStart {
            q,
            qd: WholeBody::zeros(),
            goal_from: None,
        }
    }
}

/// Plans the motion of a hand-over from rest at `current`. `dmp` carries the shape weights,
/// `tau` and the hyper-parameters; its start and goal are set here.
pub fn plan(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    current: &WholeBody,
    goal_base: &Vector3<f64>,
    dmp: &PositionDmp,
) -> Result<JointPlan, PlanError> {
    plan_from(kin, cfg, &MotionStart::at_rest(*current), goal_base, dmp)
}

/// Base velocities below this (m/s, rad/s) count as "the base is still".
const BASE_STILL: f64 = 1e-6;

/// Plans the motion of a hand-over from `start` (positions and velocities). The DMP starts
/// at the hand pose of `start.q` with the hand velocity `J(q) q̇` and ends at `goal_base`
/// (in `base_footprint` of `start.q`, moved into `odom`).
///
/// Time scaling is a larger DMP time constant (`tau · s`): from rest this is exactly the
/// demonstrated path, slowed down uniformly; the initial velocity is given in real time,
/// so it stays continuous whatever `s` is. `s` is found by fixed-point iteration
/// (the required slow-down of the path planned with the previous `s`).
pub fn plan_from(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    goal_base: &Vector3<f64>,
    dmp: &PositionDmp,
) -> Result<JointPlan, PlanError> {
    if !start
        .q
        .iter()
        .chain(start.qd.iter())
        .chain(start.goal_from.iter().flat_map(|g| g.iter()))
        .all(|v| v.is_finite())
    {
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
    if cfg.max_time_scale.is_nan() || cfg.max_time_scale < 1.0 {
        return Err(PlanError::Invalid(
            "max_time_scale must be at least 1".into(),
        ));
    }
    check_workspace(cfg, goal_base)?;
    let current = &start.q;
    let base = base_pose(&base_of(current));
    let goal_odom = base.transform_point(&(*goal_base).into()).coords;
    let (start_pose, jac) = kin.pose_and_jacobian(current);
    let start_p = start_pose.translation.vector;
    let v0: Vector3<f64> = (jac * start.qd).fixed_rows::<3>(0).into_owned();

    let mut dmp = dmp.clone();
    dmp.set_start(start_p)?;
    dmp.set_goal(goal_odom)?;
    let tau = dmp.tau();

    // Orientation: the hand's up axis turns from its current direction to vertical.
    let up_hand = cfg.ik.hand_up_axis.normalize();
    let up0 = start_pose.rotation * up_hand;
    let orientation_at = |s: f64| -> OrientationGoal {
        if !cfg.upright {
            return OrientationGoal::Free;
        }
        let a = slerp_dir(&up0, &Vector3::z(), s);
        OrientationGoal::Upright { axis_world: a }
    };

    // Arm only if the arm reaches the whole path and the base is not moving; otherwise
    // whole body for the whole motion (never switching mid-way, which would make the
    // joints jump).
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
    let base_moving = start.qd.fixed_rows::<3>(0).amax() > BASE_STILL;
    let arm_reaches = !base_moving && kin.ik(&goal_target, current, &arm_opts).is_ok();
    let total = (goal_odom - start_p).norm().max(1e-9);
    let limits = kin.limits();
    let dt = cfg.dt;

    // The DMP rolled out with time constant tau·s from the start state, every point
    // mapped through IK warm-started from the previous one.
    let map_path =
        |s: f64, opts: &IkOptions| -> Result<(Vec<WholeBody>, Vec<Vector3<f64>>), PlanError> {
            let mut d = dmp.clone();
            d.set_tau(tau * s)?;
            let mut state = d.moving_start_state(v0, start.goal_from);
            let steps = ((tau * s * (1.0 + cfg.settle_fraction)) / dt).ceil() as usize;
            let mut q = Vec::with_capacity(steps + 1);
            let mut hand = Vec::with_capacity(steps + 1);
            q.push(*current);
            hand.push(start_p);
            let mut seed = *current;
            for _ in 0..steps {
                d.step(&mut state, dt, 0.0)?;
                let p = state.y;
                // Progress along the path for the orientation blend (by distance to the goal).
                let prog = (1.0 - (goal_odom - p).norm() / total).clamp(0.0, 1.0);
                let target = IkTarget {
                    position: p,
                    orientation: orientation_at(prog),
                };
                let sol = kin
                    .ik(&target, &seed, opts)
                    .map_err(|e| PlanError::Unreachable {
                        t: state.t,
                        target: p,
                        source: e,
                    })?;
                seed = sol.q;
                q.push(sol.q);
                hand.push(kin.hand_pose(&sol.q).translation.vector);
            }
            Ok((q, hand))
        };
    // How much faster than allowed a path is (≤ 1: within every limit) and which limit.
    let required_scale = |q: &[WholeBody], hand: &[Vector3<f64>]| -> (f64, String) {
        let mut r = 0.0_f64;
        let mut limiting = "none".to_string();
        for k in 1..q.len() {
            let dq = (q[k] - q[k - 1]) / dt;
            for (j, l) in limits.iter().enumerate() {
                let x = dq[j].abs() / (l.velocity * cfg.velocity_margin);
                if x > r {
                    r = x;
                    limiting = format!("{} velocity", WHOLE_BODY_JOINTS[j]);
                }
            }
            let x =
                (hand[k] - hand[k - 1]).norm() / dt / (cfg.ee_speed_limit * cfg.velocity_margin);
            if x > r {
                r = x;
                limiting = "end-effector speed".into();
            }
        }
        (r, limiting)
    };
    let mut s = 1.0_f64;
    let mut uses_base = !arm_reaches;
    let mut result = None;
    for _ in 0..8 {
        let path = if uses_base {
            map_path(s, &body_opts)?
        } else {
            match map_path(s, &arm_opts) {
                Ok(p) => p,
                Err(_) => {
                    uses_base = true;
                    map_path(s, &body_opts)?
                }
            }
        };
        let (r, limiting) = required_scale(&path.0, &path.1);
        // 1 % slack: the iteration converges from above, never accepts a violation.
        if r <= 1.0 {
            result = Some((path, limiting));
            break;
        }
        let next = s * r * 1.01;
        if next > cfg.max_time_scale {
            return Err(PlanError::TooSlow {
                limit: limiting,
                scale: next,
                max: cfg.max_time_scale,
            });
        }
        s = next;
    }
    let Some(((q, hand), limiting)) = result else {
        return Err(PlanError::TooSlow {
            limit: "time scaling did not converge".into(),
            scale: s,
            max: cfg.max_time_scale,
        });
    };
    let limiting = if s > 1.0 { limiting } else { "none".into() };
    let n = q.len();

    // Position limits (IK keeps them; checked again because this is what gets commanded),
    // and the workspace box for every hand position, in base_footprint at plan time.
    for qk in &q {
        check_positions(limits, qk)?;
    }
    for h in &hand {
        let hb = base.inverse_transform_point(&(*h).into()).coords;
        check_workspace(cfg, &hb)?;
    }

    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let mut qd = vec![WholeBody::zeros(); n];
    qd[0] = start.qd;
    for k in 1..n.saturating_sub(1) {
        qd[k] = (q[k + 1] - q[k - 1]) / (2.0 * dt);
    }
    // Trim the slowly settling tail once the hand is within 2 mm of the goal, and end
    // exactly at the goal with one more point, timed so that the hand keeps decelerating
    // smoothly (the cubic from the last velocity to rest over `2 · gap / v` is a linear
    // deceleration) and no limit is exceeded.
    let mut end = n;
    while end > 2 && (hand[end - 2] - goal_odom).norm() < 2e-3 {
        end -= 1;
    }
    let (mut t, mut q, mut qd, mut hand) = (t, q, qd, hand);
    t.truncate(end);
    q.truncate(end);
    qd.truncate(end);
    hand.truncate(end);
    let last_q = q[end - 1];
    let gap = (hand[end - 1] - goal_odom).norm();
    if gap > 1e-5 {
        let opts = if uses_base { &body_opts } else { &arm_opts };
        let sol = kin
            .ik(&goal_target, &last_q, opts)
            .map_err(|e| PlanError::Unreachable {
                t: t[end - 1],
                target: goal_odom,
                source: e,
            })?;
        check_positions(limits, &sol.q)?;
        let v_end = if end >= 2 {
            (hand[end - 1] - hand[end - 2]).norm() / dt
        } else {
            0.0
        };
        let mut dt_last = (1.5 * gap / (cfg.ee_speed_limit * cfg.velocity_margin)).max(dt);
        if v_end > 1e-6 {
            dt_last = dt_last.max((2.0 * gap / v_end).min(1.0));
        }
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
        time_scale: s,
        limiting,
    })
}

fn check_workspace(cfg: &ExecutorConfig, p: &Vector3<f64>) -> Result<(), PlanError> {
    for (i, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
        let (v, lo, hi) = (p[i], cfg.workspace_min[i], cfg.workspace_max[i]);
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

fn check_positions(limits: &[JointLimit; 8], q: &WholeBody) -> Result<(), PlanError> {
    for (j, l) in limits.iter().enumerate() {
        if !l.contains(q[j], 1e-9) {
            return Err(PlanError::JointLimit {
                joint: l.name.to_string(),
                value: q[j],
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    Ok(())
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

/// Fixtures shared by the executor's tests (here and in `horizon`).
#[cfg(test)]
pub(crate) mod fixtures {
    use super::{PositionDmp, WholeBody};
    use crate::motion::kinematics::whole_body;
    use nalgebra::{DMatrix, Vector3};

    /// fake_hsr's initial pose: holding the object in front of the chest.
    pub(crate) fn carry() -> WholeBody {
        whole_body([0.0; 3], [0.05, -0.7, 0.0, -0.87, 0.0])
    }

    /// A hand-over point in front of the robot, reachable by the arm alone.
    pub(crate) const FRONT: [f64; 3] = [0.45, 0.078, 0.9];

    /// The plan from [`carry`] to [`FRONT`] along [`dmp`]`(tau)` with the default model.
    pub(crate) fn front_plan(
        cfg: &super::ExecutorConfig,
        tau: f64,
    ) -> Result<super::JointPlan, super::PlanError> {
        let kin = crate::motion::kinematics::HsrKinematics::default_model();
        super::plan(&kin, cfg, &carry(), &Vector3::from(FRONT), &dmp(tau))
    }

    /// A straight 10 cm DMP (no shape) with time constant `tau`.
    pub(crate) fn dmp(tau: f64) -> PositionDmp {
        PositionDmp::new(
            crate::skill::dmp::DmpParams {
                num_basis: 10,
                ..Default::default()
            },
            tau,
            Vector3::zeros(),
            Vector3::new(0.1, 0.0, 0.0),
            DMatrix::zeros(3, 10),
        )
        .unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{carry, dmp, front_plan, FRONT};
    use super::*;

    #[test]
    fn fast_plans_are_slowed_down_to_the_limits_and_are_smooth() {
        let cfg = ExecutorConfig::default();
        // tau = 1 s for ~0.3 m is far too fast: it must be slowed down, not refused
        let p = front_plan(&cfg, 1.0).unwrap();
        assert!(p.time_scale > 1.5, "{}", p.time_scale);
        assert_eq!(p.limiting, "end-effector speed");
        assert!(p.peak_speed() <= cfg.ee_speed_limit * cfg.velocity_margin * 1.001);
        // no stair-stepping: consecutive hand speeds differ little (10 ms apart)
        let v: Vec<f64> = p
            .hand
            .windows(2)
            .zip(p.t.windows(2))
            .map(|(h, t)| (h[1] - h[0]).norm() / (t[1] - t[0]))
            .collect();
        // (including the last segment, which ends the motion at the goal)
        for k in 1..v.len() {
            assert!(
                (v[k] - v[k - 1]).abs() < 5e-3,
                "speed jumps at {k}: {} -> {}",
                v[k - 1],
                v[k]
            );
        }
        assert!((p.hand.last().unwrap() - p.goal_odom).norm() < 1e-4);
        assert!(!p.uses_base);
    }

    #[test]
    fn violations_are_refused_with_the_limit_named() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        match plan(
            &kin,
            &cfg,
            &carry(),
            &Vector3::new(0.5, 0.0, 1.6),
            &dmp(4.0),
        ) {
            Err(PlanError::Workspace { axis: 'z', .. }) => {}
            other => panic!("expected a workspace refusal, got {other:?}"),
        }
        let strict = ExecutorConfig {
            max_time_scale: 1.2,
            ..cfg.clone()
        };
        match plan(&kin, &strict, &carry(), &Vector3::from(FRONT), &dmp(1.0)) {
            Err(PlanError::TooSlow { limit, .. }) => assert_eq!(limit, "end-effector speed"),
            other => panic!("expected a too-slow refusal, got {other:?}"),
        }
        let mut nan = carry();
        nan[4] = f64::NAN;
        assert!(matches!(
            plan(&kin, &cfg, &nan, &Vector3::from(FRONT), &dmp(4.0)),
            Err(PlanError::Invalid(_))
        ));
    }

    #[test]
    fn far_goals_move_the_base() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let p = plan(
            &kin,
            &cfg,
            &carry(),
            &Vector3::new(1.0, 0.078, 0.7),
            &dmp(4.0),
        )
        .unwrap();
        assert!(p.uses_base);
        assert!((p.hand.last().unwrap() - p.goal_odom).norm() < 1e-4);
        let lim = kin.limits();
        for (w, t) in p.q.windows(2).zip(p.t.windows(2)) {
            let dq = (w[1] - w[0]) / (t[1] - t[0]);
            for j in 0..8 {
                assert!(dq[j].abs() <= lim[j].velocity + 1e-9, "{}", lim[j].name);
            }
        }
    }
}
