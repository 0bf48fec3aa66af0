//! Turning a hand-over plan into a limited whole-body joint trajectory (no DDS).
//!
//! 1. The DMP starts at the measured hand position (FK of the current joints) and ends at
//!    the plan's goal, moved from `base_footprint` at plan time into `odom`.
//! 2. It is rolled out at the controller period and every point is mapped through IK,
//!    warm-started from the previous point. If the arm alone reaches the goal the base
//!    stays put for the whole motion; otherwise whole-body IK moves the base as needed.
//!    The object is kept upright: the hand's "up" axis turns smoothly from where it is at
//!    the start to vertical.
//! 3. The path passes the [`limiters`](crate::motion::limiters): joint positions and the
//!    workspace box **refuse** it (with the reason), joint velocities and the hand speed
//!    that speed and separation monitoring allows near the receiver **slow it down where
//!    they bind** ([`retime`]): the path is unchanged, its timing stretched there and only
//!    there, so the hand moves fast far from the receiver and slowly near them. A plan
//!    that would last more than `max_time_scale` times its nominal duration is refused.
//! 4. A replan mid-motion ([`plan_from`]) starts from the running command's position and
//!    velocity, so the joint velocities do not jump. [`horizon`] samples a plan in time
//!    (the command at any instant, rolling-horizon windows, the stopping point), and
//!    [`plan_joint_move`] plans a joint-space move (the retreat to the carry pose) through
//!    the same limiters.
//! 5. A plan the start itself cannot follow (from hsrb_interface's `go` pose, say: the path
//!    IK jumps at once) is planned through a reconfiguration of the arm first
//!    ([`transition`]).

pub mod horizon;
pub mod retime;
pub mod transition;

pub use transition::{plan_from_any_start, Transition};

use nalgebra::Vector3;

use crate::{
    motion::kinematics::{
        base_of, base_pose, HsrKinematics, IkOptions, IkTarget, OrientationGoal, WholeBody,
    },
    motion::limiters::{
        self, HandAcceleration, HandSpeed, JointPositions, JointVelocities, Limiter, SampledPath,
        SeparationZone, SpeedSeparation, Workspace,
    },
    motion::limits::JointLimit,
    motion::poses::NamedPose,
    skill::dmp::PositionDmp,
};

pub use crate::motion::plan_error::PlanError;

/// Limits and settings of the executor (the `dmp_executor` node's parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutorConfig {
    /// Controller period (s).
    pub dt: f64,
    /// Hand speed allowed by the separation from the receiver.
    pub speed: SpeedSeparation,
    /// Fraction of each joint's velocity limit and of the allowed hand speed the plan may
    /// use (headroom for tracking).
    pub velocity_margin: f64,
    /// How fast the speed multiplier of a slowed-down stretch may change (1/s).
    pub speed_change_rate: f64,
    /// The hand's acceleration along a path (m/s²).
    pub max_hand_acceleration: f64,
    /// Workspace box for every hand position, in `base_footprint` at plan time (m).
    pub workspace_min: Vector3<f64>,
    pub workspace_max: Vector3<f64>,
    /// Refuse plans that would last more than this times their nominal duration.
    pub max_time_scale: f64,
    /// Keep the held object upright.
    pub upright: bool,
    /// Arm poses ([`ARM_JOINTS`](crate::motion::kinematics::ARM_JOINTS) order) a plan may
    /// reconfigure through when the start cannot follow the DMP's path
    /// ([`transition`]): the carry pose and `neutral` by default.
    pub via_poses: Vec<(&'static str, [f64; 5])>,
    /// The held object's tilt rate in a reconfiguration (rad/s); a fragile object's is
    /// `1 − 0.75 × fragility` of it.
    pub tilt_rate: f64,
    /// How far a reconfiguration may tilt a full cup (fragility 1) beyond its tilt at the
    /// start and at the via pose (rad); see [`ExecutorConfig::tilt_allowance`].
    pub fragile_tilt: f64,
    /// Extra roll-out time after tau for the DMP to settle (fraction of tau).
    pub settle_fraction: f64,
    pub ik: IkOptions,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        ExecutorConfig {
            dt: 0.01,
            speed: SpeedSeparation::default(),
            velocity_margin: 0.9,
            speed_change_rate: 1.0,
            max_hand_acceleration: 0.8,
            workspace_min: Vector3::new(0.0, -0.8, 0.2),
            workspace_max: Vector3::new(1.2, 0.8, 1.35),
            max_time_scale: 6.0,
            upright: true,
            via_poses: vec![
                ("carry", NamedPose::Carry.arm()),
                ("neutral", NamedPose::Neutral.arm()),
            ],
            // a person turns a held cup at about a radian per second; a full one slower
            tilt_rate: 1.0,
            // 15°: a full cup spills little below it
            fragile_tilt: 15f64.to_radians(),
            settle_fraction: 1.5,
            // Tight tolerances: each point is solved warm-started from the previous one, a
            // step of about 1 mm; an IK that stopped anywhere within a 1 mm tolerance would
            // make the commanded path stair-step (velocity spikes of 0.1 m/s at 100 Hz).
            // Arm and wrist roll rest at 0 (the carry pose's): repeated replans would
            // otherwise drift them, with the base yaw, to a limit (see IkOptions::rest).
            ik: IkOptions {
                position_tolerance: 1e-5,
                orientation_tolerance: 1e-4,
                rest: [None, None, None, None, None, Some(0.0), None, Some(0.0)],
                rest_pull_gain: 0.01,
                ..IkOptions::default()
            },
        }
    }
}

impl ExecutorConfig {
    /// Steps of a plan's roll-out for a DMP of time constant `tau`: `tau (1 +
    /// settle_fraction)` at the controller period.
    pub fn rollout_steps(&self, tau: f64) -> usize {
        ((tau * (1.0 + self.settle_fraction)) / self.dt).ceil() as usize
    }

    /// How far a reconfiguration may tilt an object of `fragility` (0..1) beyond its tilt
    /// at both ends (rad): from 90° for a robust object down to `fragile_tilt` for a full
    /// cup, linearly.
    pub fn tilt_allowance(&self, fragility: f64) -> f64 {
        let f = fragility.clamp(0.0, 1.0);
        self.fragile_tilt + (1.0 - f) * (std::f64::consts::FRAC_PI_2 - self.fragile_tilt).max(0.0)
    }

    /// Checks the settings a plan depends on.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !(self.dt > 0.0
            && self.velocity_margin > 0.0
            && self.speed_change_rate > 0.0
            && self.max_hand_acceleration > 0.0
            && self.tilt_rate > 0.0
            && self.fragile_tilt >= 0.0)
        {
            return Err(PlanError::Invalid(
                "dt, velocity_margin, speed_change_rate, max_hand_acceleration and tilt_rate must be positive, fragile_tilt >= 0"
                    .into(),
            ));
        }
        if self.max_time_scale.is_nan() || self.max_time_scale < 1.0 {
            return Err(PlanError::Invalid(
                "max_time_scale must be at least 1".into(),
            ));
        }
        self.speed.validate().map_err(PlanError::Invalid)
    }

    /// The hand-speed limiter for a motion toward `zone`.
    pub fn hand_speed(&self, zone: Option<SeparationZone>) -> HandSpeed {
        HandSpeed {
            speed: self.speed,
            zone,
            margin: self.velocity_margin,
        }
    }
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
    /// Duration over the nominal duration (≥ 1): how much the limits slowed it down.
    pub time_scale: f64,
    /// Which limit slowed it down most ("none" if none).
    pub limiting: String,
    /// The reconfiguration it starts with, if the start could not follow the DMP's path.
    pub transition: Option<Transition>,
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
    /// The first time the hand is within `tolerance` of the goal (s).
    pub fn time_to_reach(&self, tolerance: f64) -> f64 {
        self.hand
            .iter()
            .zip(&self.t)
            .find(|(h, _)| (*h - self.goal_odom).norm() <= tolerance)
            .map_or(self.duration(), |(_, t)| *t)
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
/// `tau` and the hyper-parameters; its start and goal are set here. `receiver` (in
/// `base_footprint`, like the goal) is where the receiver stands, for speed and separation
/// monitoring.
pub fn plan(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    current: &WholeBody,
    goal_base: &Vector3<f64>,
    receiver_base: Option<&Vector3<f64>>,
    dmp: &PositionDmp,
) -> Result<JointPlan, PlanError> {
    plan_from(
        kin,
        cfg,
        &MotionStart::at_rest(*current),
        goal_base,
        receiver_base,
        dmp,
    )
}

/// Base velocities below this (m/s, rad/s) count as "the base is still".
const BASE_STILL: f64 = 1e-6;

/// How far the hand may leave the straight line between two consecutive path points when
/// the joints move linearly between them (m): far more than a small IK step's curvature
/// (well under 0.1 mm), far less than a reconfiguration's sweep.
const MAX_PATH_DEVIATION: f64 = 2e-3;
/// A plan ends with the first point from which the hand stays this close to the goal (m),
/// then one point at the goal.
const SETTLED: f64 = 2e-3;

/// How far outside a joint limit a start state may be and still be planned from (clamped
/// first): the overshoot of a cubic between two command points at a limit (m or rad).
const START_LIMIT_SLACK: f64 = 1e-4;

/// Plans the motion of a hand-over from `start` (positions and velocities). The DMP starts
/// at the hand pose of `start.q` with the hand velocity `J(q) q̇` and ends at `goal_base`
/// (in `base_footprint` of `start.q`, moved into `odom`).
pub fn plan_from(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    goal_base: &Vector3<f64>,
    receiver_base: Option<&Vector3<f64>>,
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
    cfg.validate()?;
    // A start sampled from a running command (cubic between its points, as a controller
    // interpolates) may lie a hair outside a limit the path touched: clamp that, refuse
    // anything more.
    let limits = kin.limits();
    let mut clamped = start.q;
    for (j, l) in limits.iter().enumerate() {
        if !l.contains(start.q[j], START_LIMIT_SLACK) {
            return Err(PlanError::JointLimit {
                joint: l.name.clone(),
                value: start.q[j],
                lower: l.lower,
                upper: l.upper,
            });
        }
        clamped[j] = start.q[j].clamp(l.lower, l.upper);
    }
    let current = &clamped;
    let base = base_pose(&base_of(current));
    let workspace = workspace_at(cfg, current);
    workspace.check_point(goal_base)?;
    let goal_odom = base.transform_point(&(*goal_base).into()).coords;
    let zone = SeparationZone {
        handover_point: goal_odom,
        receiver: receiver_base
            .filter(|r| r.iter().all(|v| v.is_finite()))
            .map(|r| base.transform_point(&(*r).into()).coords),
    };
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
    let dt = cfg.dt;

    // The DMP rolled out at its nominal time constant from the start state, every point
    // mapped through IK warm-started from the previous one — up to where the trim below
    // would cut the settled tail anyway: from the point on which every later one is within
    // SETTLED of the goal (less twice the IK's position tolerance, so a solved hand point
    // there is within SETTLED too), the next point is the last one solved. The trim then sees
    // exactly what it would have seen had every point been solved.
    let steps = cfg.rollout_steps(tau);
    let nominal_duration = steps as f64 * dt;
    let states = dmp.states_from(&dmp.moving_start_state(v0, start.goal_from), dt, steps)?;
    // (arm_opts and body_opts share the tolerance: one cut serves both attempts)
    let solve = points_to_solve(
        &start_p,
        states.iter().map(|s| s.y),
        &goal_odom,
        SETTLED - 2.0 * cfg.ik.position_tolerance,
    );
    let map_path = |opts: &IkOptions| -> Result<(Vec<WholeBody>, Vec<Vector3<f64>>), PlanError> {
        let mut q = Vec::with_capacity(solve + 1);
        let mut hand = Vec::with_capacity(solve + 1);
        q.push(*current);
        hand.push(start_p);
        let mut seed = *current;
        for state in &states[..solve] {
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
            let h = sol.position;
            // Continuity: between two points the controller interpolates the joints, so
            // the hand follows the path only if the joints moved a small step. An IK that
            // converged to another branch (a wrist flip, a restart) would sweep the hand
            // off the path, at a speed no limiter sees.
            let prev_hand = hand.last().copied().unwrap_or(h);
            let mid_q = (seed + sol.q) * 0.5;
            let deviation =
                (kin.hand_pose(&mid_q).translation.vector - (prev_hand + h) * 0.5).norm();
            if deviation > MAX_PATH_DEVIATION {
                return Err(PlanError::Discontinuous {
                    t: state.t,
                    deviation,
                });
            }
            seed = sol.q;
            q.push(sol.q);
            hand.push(h);
        }
        Ok((q, hand))
    };
    let (uses_base, (q, hand)) = if arm_reaches {
        match map_path(&arm_opts) {
            Ok(p) => (false, p),
            Err(_) => (true, map_path(&body_opts)?),
        }
    } else {
        (true, map_path(&body_opts)?)
    };
    let nominal_t: Vec<f64> = (0..q.len()).map(|k| k as f64 * dt).collect();
    let limits = kin.limits();
    let hand_speed = cfg.hand_speed(Some(zone));
    let chain: [&dyn Limiter; 5] = [
        &JointPositions(limits),
        &workspace,
        &JointVelocities {
            limits,
            margin: cfg.velocity_margin,
        },
        &hand_speed,
        &HandAcceleration {
            max: cfg.max_hand_acceleration,
        },
    ];
    let moving = start.qd.amax() > BASE_STILL;
    let (t, limiting, time_scale) =
        slow_down(cfg, &chain, &nominal_t, nominal_duration, &q, &hand, moving)?;

    // Trim the slowly settling tail once the hand is within 2 mm of the goal, and end
    // exactly at the goal with one more point, timed so that the hand keeps decelerating
    // smoothly (the cubic from the last velocity to rest over `2 · gap / v` is a linear
    // deceleration) and no limit is exceeded.
    let n = q.len();
    let mut end = n;
    while end > 2 && (hand[end - 2] - goal_odom).norm() < SETTLED {
        end -= 1;
    }
    let (mut t, mut q, mut hand) = (t, q, hand);
    t.truncate(end);
    q.truncate(end);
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
        JointPositions(limits).check(&SampledPath {
            t: &[0.0],
            q: &[sol.q],
            hand: &[goal_odom],
        })?;
        let v_end = if end >= 2 {
            (hand[end - 1] - hand[end - 2]).norm() / (t[end - 1] - t[end - 2])
        } else {
            0.0
        };
        let allowed = hand_speed.allowed_at(&goal_odom) * cfg.velocity_margin;
        let mut dt_last = (1.5 * gap / allowed).max(dt);
        if v_end > 1e-6 {
            dt_last = dt_last.max((2.0 * gap / v_end).min(1.0));
        }
        for (j, l) in limits.iter().enumerate() {
            dt_last = dt_last
                .max(1.5 * (sol.q[j] - last_q[j]).abs() / (l.velocity * cfg.velocity_margin));
        }
        t.push(t[end - 1] + dt_last);
        q.push(sol.q);
        hand.push(kin.hand_pose(&sol.q).translation.vector);
    }
    let qd = velocities(&t, &q, start.qd);
    Ok(JointPlan {
        t,
        q,
        qd,
        hand,
        goal_odom,
        uses_base,
        time_scale,
        limiting,
        transition: None,
    })
}

/// The workspace box of a plan from `q` (its base is `base_footprint` at plan time).
fn workspace_at(cfg: &ExecutorConfig, q: &WholeBody) -> Workspace {
    Workspace {
        min: cfg.workspace_min,
        max: cfg.workspace_max,
        base: base_pose(&base_of(q)),
    }
}

/// The nominal duration of a joint move by `delta` (s): the slowest joint at `margin` of its
/// velocity limit under the minimum-jerk peak (1.875 × the mean velocity), at least 0.2 s.
fn joint_move_duration(limits: &[JointLimit; 8], delta: &WholeBody, margin: f64) -> f64 {
    limits
        .iter()
        .enumerate()
        .map(|(j, l)| 1.875 * delta[j].abs() / (l.velocity * margin))
        .fold(0.2, f64::max)
}

/// The offset at `s` (0..1) of a minimum-jerk move of `duration` that starts at `delta` with
/// velocity `v0` and ends at zero at rest (zero acceleration at both ends): a quintic blend
/// of `delta`, plus the quintic that has `v0` at the start and fades it out.
fn min_jerk_offset(delta: &WholeBody, v0: &WholeBody, duration: f64, s: f64) -> WholeBody {
    let (s3, s4, s5) = (s.powi(3), s.powi(4), s.powi(5));
    let blend = 10.0 * s3 - 15.0 * s4 + 6.0 * s5;
    let fade = (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5) * duration;
    delta * (1.0 - blend) + v0 * fade
}

/// How many points of a roll-out (after its `start`) a plan solves: all up to the first
/// point of the run at the end that stays within `settled` of `goal`, and one more (the
/// trim keeps the point after the last one outside; the rest it would cut).
fn points_to_solve<I>(start: &Vector3<f64>, rollout: I, goal: &Vector3<f64>, settled: f64) -> usize
where
    I: DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator,
{
    let n = rollout.len();
    let run = rollout
        .rev()
        .take_while(|y| (y - goal).norm() < settled)
        .count();
    // the run's first point, counting the start as point 0 (n + 1: no run)
    let first = if run == n && (start - goal).norm() < settled {
        0
    } else {
        n + 1 - run
    };
    (first + 1).min(n)
}

/// Runs the limiter chain over a path sampled at `nominal_t` and slows it down where it
/// binds: the new times, the most limiting limit and the overall slow-down of the whole
/// roll-out, `nominal_duration` long (its settled tail beyond `nominal_t`, not solved, keeps
/// its nominal speed).
fn slow_down(
    cfg: &ExecutorConfig,
    chain: &[&dyn Limiter],
    nominal_t: &[f64],
    nominal_duration: f64,
    q: &[WholeBody],
    hand: &[Vector3<f64>],
    moving_start: bool,
) -> Result<(Vec<f64>, String, f64), PlanError> {
    let caps = limiters::apply(
        chain,
        &SampledPath {
            t: nominal_t,
            q,
            hand,
        },
    )?;
    let dt: Vec<f64> = nominal_t.windows(2).map(|w| w[1] - w[0]).collect();
    let w = retime::multipliers(&dt, &caps.cap, cfg.speed_change_rate, moving_start);
    let t = retime::retimed(nominal_t, &w);
    let tail = (nominal_duration - nominal_t.last().copied().unwrap_or(0.0)).max(0.0);
    let nominal = nominal_duration.max(0.0);
    let actual = t.last().copied().unwrap_or(0.0) + tail;
    let scale = if nominal > 0.0 { actual / nominal } else { 1.0 };
    let limiting = match caps.most_limiting() {
        Some(l) if scale > 1.0 + 1e-9 => l.to_string(),
        _ => "none".to_string(),
    };
    if scale > cfg.max_time_scale {
        return Err(PlanError::TooSlow {
            limit: limiting,
            scale,
            max: cfg.max_time_scale,
        });
    }
    Ok((t, limiting, scale))
}

/// Joint velocities at the points of a path: `first` at the start, rest at the end, the
/// non-uniform central difference between.
fn velocities(t: &[f64], q: &[WholeBody], first: WholeBody) -> Vec<WholeBody> {
    let n = q.len();
    let mut qd = vec![WholeBody::zeros(); n];
    if n > 0 {
        qd[0] = first;
    }
    for (k, v) in qd.iter_mut().enumerate().take(n.saturating_sub(1)).skip(1) {
        *v = retime::velocity_at(t, q, k);
    }
    qd
}

/// Plans a joint-space move from `start` to `target` (e.g. the retreat to the carry pose,
/// the base back where it was): a minimum-jerk blend of every joint, nominally as fast as
/// the joint velocity limits allow, then through the same limiters as a hand-over motion
/// (the hand slows down near `zone`'s receiver). Target outside the joint limits: refused.
pub fn plan_joint_move(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    target: &WholeBody,
    zone: Option<SeparationZone>,
) -> Result<JointPlan, PlanError> {
    if !start
        .q
        .iter()
        .chain(start.qd.iter())
        .chain(target.iter())
        .all(|v| v.is_finite())
    {
        return Err(PlanError::Invalid(
            "joint move with non-finite joints".into(),
        ));
    }
    cfg.validate()?;
    let limits = kin.limits();
    JointPositions(limits).check(&SampledPath {
        t: &[0.0],
        q: &[*target],
        hand: &[Vector3::zeros()],
    })?;
    let delta = target - start.q;
    let dt = cfg.dt;
    let steps = (joint_move_duration(limits, &delta, cfg.velocity_margin) / dt)
        .ceil()
        .max(1.0) as usize;
    let duration = steps as f64 * dt;
    // minimum jerk from (q0, v0) to (q1, 0): the target plus an offset that fades out
    let v0 = start.qd;
    let q: Vec<WholeBody> = (0..=steps)
        .map(|k| target + min_jerk_offset(&(-delta), &v0, duration, k as f64 / steps as f64))
        .collect();
    let hand: Vec<Vector3<f64>> = q
        .iter()
        .map(|q| kin.hand_pose(q).translation.vector)
        .collect();
    let nominal_t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let hand_speed = cfg.hand_speed(zone);
    let velocities_limit = JointVelocities {
        limits,
        margin: cfg.velocity_margin,
    };
    // the workspace box bounds hand-over points, not a retreat toward the robot's body:
    // positions, velocities and the hand speed apply
    let acceleration = HandAcceleration {
        max: cfg.max_hand_acceleration,
    };
    let chain: [&dyn Limiter; 4] = [
        &JointPositions(limits),
        &velocities_limit,
        &hand_speed,
        &acceleration,
    ];
    let (t, limiting, time_scale) = slow_down(
        &ExecutorConfig {
            max_time_scale: f64::INFINITY,
            ..cfg.clone()
        },
        &chain,
        &nominal_t,
        nominal_t.last().copied().unwrap_or(0.0),
        &q,
        &hand,
        v0.amax() > BASE_STILL,
    )?;
    let qd = velocities(&t, &q, v0);
    let uses_base =
        delta.fixed_rows::<3>(0).amax() > BASE_STILL || v0.fixed_rows::<3>(0).amax() > BASE_STILL;
    let goal_odom = *hand.last().unwrap_or(&Vector3::zeros());
    Ok(JointPlan {
        t,
        q,
        qd,
        hand,
        goal_odom,
        uses_base,
        time_scale,
        limiting,
        transition: None,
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
        super::plan(&kin, cfg, &carry(), &Vector3::from(FRONT), None, &dmp(tau))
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
    fn only_the_settled_tail_goes_unsolved() {
        let g = Vector3::new(1.0, 0.0, 0.5);
        let at = |d: f64| g + Vector3::new(d, 0.0, 0.0);
        let solve = |start: f64, d: &[f64]| {
            let path: Vec<Vector3<f64>> = d.iter().map(|d| at(*d)).collect();
            points_to_solve(&at(start), path.into_iter(), &g, 0.01)
        };
        // nothing settles: every point
        assert_eq!(solve(0.5, &[0.4, 0.3, 0.2, 0.1]), 4);
        // the last three settle: up to the first of them, and one more
        assert_eq!(solve(0.5, &[0.4, 0.3, 0.005, 0.002, 0.001]), 4);
        // a point that leaves the ball again: only the run at the end counts
        assert_eq!(solve(0.5, &[0.005, 0.02, 0.005, 0.002, 0.001, 0.0]), 4);
        // the whole roll-out within, the start not: the first point and one more
        assert_eq!(solve(0.5, &[0.005, 0.002, 0.001]), 2);
        // everything within, the start too: the first point only
        assert_eq!(solve(0.001, &[0.005, 0.002, 0.001]), 1);
        // short roll-outs never ask for more points than they have
        assert_eq!(solve(0.5, &[0.001]), 1);
        assert_eq!(solve(0.5, &[]), 0);
    }

    #[test]
    fn fast_plans_are_slowed_down_to_the_limits_and_are_smooth() {
        let cfg = ExecutorConfig::default();
        // tau = 1 s for ~0.3 m is far too fast: it must be slowed down, not refused
        let p = front_plan(&cfg, 1.0).unwrap();
        assert!(p.time_scale > 1.2, "{}", p.time_scale);
        assert_eq!(p.limiting, "end-effector speed");
        assert!(p.peak_speed() <= cfg.speed.speed_far * cfg.velocity_margin * 1.001);
        // (no receiver position: the hand-over point stands in for them) near it no faster
        // than the near speed
        for (h, w) in p.hand.windows(2).zip(p.t.windows(2)) {
            if (h[0] - p.goal_odom).norm() <= cfg.speed.separation_near {
                let v = (h[1] - h[0]).norm() / (w[1] - w[0]);
                assert!(
                    v <= cfg.speed.speed_near * cfg.velocity_margin * 1.001,
                    "{v}"
                );
            }
        }
        // no stair-stepping: consecutive hand speeds differ little (10 ms apart)
        let v: Vec<f64> = p
            .hand
            .windows(2)
            .zip(p.t.windows(2))
            .map(|(h, t)| (h[1] - h[0]).norm() / (t[1] - t[0]))
            .collect();
        // (including the last segment, which ends the motion at the goal)
        // the hand's acceleration between consecutive segments within the limit (plus
        // the speed multiplier's own change, with slack for the discrete estimate)
        let a_max = (cfg.max_hand_acceleration + cfg.speed_change_rate * cfg.speed.speed_far) * 1.5;
        for k in 1..v.len() - 1 {
            let dt = 0.5 * (p.t[k + 1] - p.t[k - 1]);
            assert!(
                (v[k] - v[k - 1]).abs() / dt < a_max,
                "acceleration at {k}: {} -> {} in {dt} s",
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
            None,
            &dmp(4.0),
        ) {
            Err(PlanError::Workspace { axis: 'z', .. }) => {}
            other => panic!("expected a workspace refusal, got {other:?}"),
        }
        let strict = ExecutorConfig {
            max_time_scale: 1.2,
            ..cfg.clone()
        };
        match plan(
            &kin,
            &strict,
            &carry(),
            &Vector3::from(FRONT),
            None,
            &dmp(1.0),
        ) {
            Err(PlanError::TooSlow { limit, .. }) => assert_eq!(limit, "end-effector speed"),
            other => panic!("expected a too-slow refusal, got {other:?}"),
        }
        let mut nan = carry();
        nan[4] = f64::NAN;
        assert!(matches!(
            plan(&kin, &cfg, &nan, &Vector3::from(FRONT), None, &dmp(4.0)),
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
            None,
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

    #[test]
    fn back_and_forth_replans_keep_the_redundant_joints_near_rest() {
        // A receiver whose posture flickers between sitting and standing: every plan
        // replaces the running one 150 ms in, between two hand-over points fixed in odom.
        // Without the rest pull the arm roll settled near -1 rad (and with a goal that moved
        // with the base, ran into its limit); with it, roll and wrist roll come back to 0.
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let (learned, _) = crate::skill::dmp::CartesianDmp::load_yaml(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/params/models/handover_dmp.yaml"
        ))
        .unwrap();
        let dmp = learned.position().clone();
        let mut start = MotionStart::at_rest(carry());
        let receiver_odom = Vector3::new(1.0, 0.078, 0.0);
        for i in 0..60 {
            let goal_odom = if i % 2 == 0 {
                Vector3::new(0.5, 0.078, 0.7)
            } else {
                Vector3::new(0.4, 0.078, 1.0)
            };
            let b = base_pose(&base_of(&start.q));
            let goal = b.inverse_transform_point(&goal_odom.into()).coords;
            let receiver = b.inverse_transform_point(&receiver_odom.into()).coords;
            let p = plan_from(&kin, &cfg, &start, &goal, Some(&receiver), &dmp)
                .unwrap_or_else(|e| panic!("replan {i}: {e}"));
            let (q, qd) = horizon::sample(&p, 0.15);
            start = MotionStart {
                q,
                qd,
                goal_from: Some(p.goal_odom),
            };
        }
        let (roll, wrist_roll) = (start.q[5], start.q[7]);
        assert!(
            roll.abs() < 0.05 && wrist_roll.abs() < 0.05,
            "roll {roll}, wrist roll {wrist_roll}"
        );
    }
}
