//! Hand-overs from wherever the arm is: a reconfiguration before the DMP when the DMP's path
//! cannot be followed from the start on one IK branch.
//!
//! An HSR arrives in its own poses (hsrb_interface's `move_to_go`, arm roll −1.57 and the
//! wrist flexed sideways; `move_to_neutral`), or anywhere else. From some of them the path
//! IK of the DMP jumps to another branch within the first centimetres (the arm would
//! reconfigure, sweeping the hand off the path), or meets a joint limit. The receiver is
//! not out of reach: the start is. [`plan_from_any_start`] then:
//!
//! 1. plans the DMP from each of the configured *via* poses (`ExecutorConfig::via_poses`:
//!    the carry pose and `neutral`) and from the start with its two roll joints at 0, on the
//!    start's base, as a plan from rest ([`plan_from`](super::plan_from));
//! 2. blends from the start onto that plan: the arm's offset from the via pose fades out
//!    along a minimum-jerk quintic (smooth at both ends: zero velocity and acceleration of
//!    the offset at its end, the start's velocity at its beginning), timed like a joint move
//!    ([`plan_joint_move`](super::plan_joint_move)) and overlapped with the DMP's slow start
//!    where that is safe: the DMP waits `dmp_delay` for it, the least of a few tried for which
//!    * the reconfiguration is over before the DMP's hand comes within `separation_near` of
//!      the receiver, and never brings the hand there itself (it is done while still away
//!      from them; a hand that starts nearer comes no nearer),
//!    * within `separation_far` of the receiver (their body, or without one the hand-over
//!      point), the hand is never nearer to them than both the DMP's own hand at that
//!      instant and the start, less [`SWEEP_SLACK`] (the reconfiguration never sweeps the
//!      hand toward the person; beyond `separation_far` the hand moves freely, as in any
//!      motion),
//!    * the held object tilts beyond its tilt at both ends by at most
//!      [`ExecutorConfig::tilt_allowance`] (a full cup, fragility 1: `fragile_tilt`),
//!    * every joint stays within its limits;
//! 3. runs the whole motion through the same limiters as a DMP plan (joint positions and
//!    velocities, the hand speed of speed and separation monitoring, the hand acceleration)
//!    and the object's tilt rate ([`ObjectTilt`], slower for a fragile object), and keeps the
//!    quickest to reach the hand-over point.
//!
//! The base does not take part in the blend (a moving base's velocity fades out with it);
//! the DMP's plan moves it as needed, also while the arm is still reconfiguring. A receiver
//! is out of reach only if they are out of reach from every via pose; a start from which no
//! blend passes is its own refusal, [`PlanError::StartPose`].

use nalgebra::Vector3;

use super::{
    horizon, joint_move_duration, min_jerk_offset, plan_from, slow_down, velocities,
    ExecutorConfig, JointPlan, MotionStart, BASE_STILL,
};
use crate::motion::{
    kinematics::{arm_of, base_of, base_pose, whole_body, wrist_flipped, HsrKinematics, WholeBody},
    limiters::{
        HandAcceleration, JointPositions, JointVelocities, Limiter, SampledPath, SeparationZone,
        SpeedCaps,
    },
    plan_error::PlanError,
};

/// How much nearer than both the DMP's own hand and the start the reconfiguring hand may
/// come to the receiver (m): the blend of two joint configurations is not a straight line
/// of the hand, and a centimetre is within the tracking of any controller.
pub const SWEEP_SLACK: f64 = 0.01;

/// How far the base may back away from the receiver to reconfigure the arm, tried in this
/// order until a reconfiguration passes (m).
const BACKOFFS: [f64; 4] = [0.0, 0.15, 0.3, 0.5];

/// The share of the reconfiguration in which the base backs away.
const BASE_LEAD: f64 = 0.5;

/// The DMP's waits for the reconfiguration tried after the shortest safe one (s).
const DELAY_STEP: f64 = 0.25;

/// The blend's nominal duration over a joint move's ([`joint_move_duration`]: the
/// minimum-jerk peak at the velocity limits): shorter, and the limiters slow it down where it
/// and the DMP's own motion together are too fast, which flattens the peak (from `go`, the
/// arm roll's 1.57 rad take 2.35 s instead of 3.28 s).
const BLEND_TIME: f64 = 0.6;

/// A reconfiguration at the start of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// The via pose the arm reconfigured to (where the DMP starts).
    pub via: &'static str,
    /// How far the base backed away from the receiver meanwhile (m; 0 = it stayed).
    pub backoff: f64,
    /// Whole-body configuration of the via pose.
    pub via_q: WholeBody,
    /// Plan time at which the reconfiguration is over (s): from then on the arm is on the
    /// DMP's path.
    pub ends: f64,
    /// How long after the plan's start the DMP starts (s, nominal).
    pub dmp_delay: f64,
    /// The largest tilt of the held object from upright during it (rad), and at its ends.
    pub max_tilt: f64,
    /// Why the plan from the start itself was refused.
    pub why: String,
}

impl Transition {
    /// Whether plan time `t` (s) falls within the reconfiguration of `plan`.
    pub fn covers(plan: &JointPlan, t: f64) -> bool {
        plan.transition.as_ref().is_some_and(|tr| t < tr.ends)
    }
}

/// The held object's tilt rate (the change of its up axis, rad/s), capped (slows).
pub struct ObjectTilt<'a> {
    pub kin: &'a HsrKinematics,
    pub up_hand: Vector3<f64>,
    /// (rad/s)
    pub max_rate: f64,
}

impl ObjectTilt<'_> {
    fn up(&self, q: &WholeBody) -> Vector3<f64> {
        self.kin.hand_pose(q).rotation * self.up_hand
    }
}

impl Limiter for ObjectTilt<'_> {
    fn name(&self) -> &'static str {
        "object tilt rate"
    }
    fn limit(&self, path: &SampledPath, caps: &mut SpeedCaps) {
        let mut prev = path.q.first().map(|q| self.up(q));
        for k in 0..caps.cap.len() {
            let next = self.up(&path.q[k + 1]);
            if let Some(p) = prev {
                let rate = p.angle(&next) / (path.t[k + 1] - path.t[k]);
                if rate > 0.0 {
                    caps.lower(k, self.max_rate / rate, "object tilt rate");
                }
            }
            prev = Some(next);
        }
    }
}

/// Angle of the held object's up axis from vertical at `q` (rad).
pub fn tilt(kin: &HsrKinematics, up_hand: &Vector3<f64>, q: &WholeBody) -> f64 {
    (kin.hand_pose(q).rotation * up_hand).angle(&Vector3::z())
}

/// The name of a via pose's other wrist branch.
fn flipped_name(name: &str) -> &'static str {
    match name {
        "carry" => "carry with the wrist on its other side",
        "neutral" => "neutral with the wrist on its other side",
        _ => "a via pose with the wrist on its other side",
    }
}

/// Whether a refusal of the plan from the start could be the start's fault (a path the IK
/// cannot follow from there, a joint limit on the way, a hand point out of the box, a plan
/// slowed too much), as opposed to bad input.
fn start_may_be_the_cause(e: &PlanError) -> bool {
    !matches!(e, PlanError::Invalid(_) | PlanError::Dmp(_))
}

/// Plans a hand-over from `start` as [`plan_from`] does, and if the start itself is what
/// makes the plan fail, through a reconfiguration (see the module's documentation).
/// `fragility` (0..1) is the held object's.
#[allow(clippy::too_many_arguments)]
pub fn plan_from_any_start(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    goal_base: &Vector3<f64>,
    receiver_base: Option<&Vector3<f64>>,
    dmp: &crate::skill::dmp::PositionDmp,
    fragility: f64,
) -> Result<JointPlan, PlanError> {
    let direct = match plan_from(kin, cfg, start, goal_base, receiver_base, dmp) {
        Ok(p) => return Ok(p),
        Err(e) => e,
    };
    if !start_may_be_the_cause(&direct) || !(0.0..=1.0).contains(&fragility) {
        return Err(direct);
    }
    // (the hand-over point outside the box is no start's fault)
    super::workspace_at(cfg, &start.q).check_point(goal_base)?;
    let base = base_of(&start.q);
    let mut vias: Vec<(&'static str, [f64; 5])> = cfg.via_poses.clone();
    let mut rolls_at_zero = arm_of(&start.q);
    rolls_at_zero[2] = 0.0;
    rolls_at_zero[4] = 0.0;
    vias.push(("the start with its rolls at 0", rolls_at_zero));
    // A wrist on the other side: a via pose's other wrist branch (the same hand pose, see
    // `wrist_flipped`) where it is nearer to the start than the pose itself.
    let (lo, hi) = kin.position_bounds();
    let arm_distance = |a: &[f64; 5]| {
        let s = arm_of(&start.q);
        (0..5).map(|i| (a[i] - s[i]).abs()).sum::<f64>()
    };
    for (name, arm) in cfg.via_poses.iter() {
        let q = whole_body(base, *arm);
        let flipped = wrist_flipped(&q, &lo, &hi);
        let same_hand = (kin.hand_pose(&flipped).translation.vector
            - kin.hand_pose(&q).translation.vector)
            .norm()
            < 1e-6;
        if same_hand && arm_distance(&arm_of(&flipped)) < arm_distance(arm) {
            vias.push((flipped_name(name), arm_of(&flipped)));
        }
    }
    vias.dedup_by(|a, b| a.1 == b.1);
    // Backing the base away from the receiver (or, without one, from the hand-over point)
    // makes room where the arm would otherwise reconfigure next to them.
    let b = base_pose(&base);
    let away = {
        let toward = receiver_base.copied().unwrap_or(*goal_base);
        let d = Vector3::new(toward.x, toward.y, 0.0);
        let d = if d.norm() > 1e-6 {
            d.normalize()
        } else {
            Vector3::x()
        };
        -(b.rotation * d)
    };

    let why = direct.to_string();
    let mut best: Option<(f64, JointPlan)> = None;
    let mut from_via: Option<PlanError> = None;
    let mut stuck: Option<(&'static str, String)> = None;
    for backoff in BACKOFFS {
        let via_base = [
            base[0] + backoff * away.x,
            base[1] + backoff * away.y,
            base[2],
        ];
        let vb = base_pose(&via_base);
        // the hand-over point and the receiver stay where they are in odom
        let rebase = |p: &Vector3<f64>| {
            vb.inverse_transform_point(&(b * nalgebra::Point3::from(*p)))
                .coords
        };
        let (goal_via, receiver_via) = (rebase(goal_base), receiver_base.map(rebase));
        for (name, arm) in &vias {
            let via = whole_body(via_base, *arm);
            if (via - start.q).amax() < 1e-6 || !kin.within_limits(&via, 0.0) {
                continue;
            }
            let d = match plan_from(
                kin,
                cfg,
                &MotionStart::at_rest(via),
                &goal_via,
                receiver_via.as_ref(),
                dmp,
            ) {
                Ok(d) => d,
                Err(e) => {
                    from_via.get_or_insert(e);
                    continue;
                }
            };
            match blend(
                kin,
                cfg,
                start,
                name,
                backoff,
                &d,
                receiver_base,
                fragility,
                &why,
                false,
            ) {
                Ok(p) => {
                    let reach = p.time_to_reach(super::SETTLED);
                    if best.as_ref().is_none_or(|(b, _)| reach < *b) {
                        best = Some((reach, p));
                    }
                }
                Err(e) => {
                    stuck.get_or_insert((name, e));
                }
            }
        }
        if best.is_some() {
            break;
        }
    }
    match (best, stuck, from_via) {
        (Some((_, p)), _, _) => Ok(p),
        (None, Some((via, transition)), _) => Err(PlanError::StartPose {
            direct: why,
            via: via.to_string(),
            transition,
        }),
        // out of reach (or refused) from every via pose too
        (None, None, Some(e)) => Err(e),
        (None, None, None) => Err(direct),
    }
}

/// The hand-over from `start` through one given arm pose `via` on the start's base (the
/// arm lifted over a table first, the `collision` module): the DMP
/// planned from rest there and blended onto from the start as above.
#[allow(clippy::too_many_arguments)]
pub fn plan_through(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    name: &'static str,
    via: [f64; 5],
    goal_base: &Vector3<f64>,
    receiver_base: Option<&Vector3<f64>>,
    dmp: &crate::skill::dmp::PositionDmp,
    fragility: f64,
) -> Result<JointPlan, PlanError> {
    let via = whole_body(base_of(&start.q), via);
    if !kin.within_limits(&via, 0.0) {
        return Err(PlanError::Invalid(format!(
            "{name} is outside the joint limits"
        )));
    }
    let d = plan_from(
        kin,
        cfg,
        &MotionStart::at_rest(via),
        goal_base,
        receiver_base,
        dmp,
    )?;
    blend(
        kin,
        cfg,
        start,
        name,
        0.0,
        &d,
        receiver_base,
        fragility,
        "the hand must clear what is in front of it first",
        true,
    )
    .map_err(|transition| PlanError::StartPose {
        direct: "the hand must clear what is in front of it first".into(),
        via: name.into(),
        transition,
    })
}

/// The plan that blends from `start` onto `d` (planned from rest at a via pose), or why no
/// blend passes.
#[allow(clippy::too_many_arguments)]
fn blend(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    via: &'static str,
    backoff: f64,
    d: &JointPlan,
    receiver_base: Option<&Vector3<f64>>,
    fragility: f64,
    why: &str,
    wait_all: bool,
) -> Result<JointPlan, String> {
    let limits = kin.limits();
    let dt = cfg.dt;
    let base = base_pose(&base_of(&start.q));
    let zone = SeparationZone {
        handover_point: d.goal_odom,
        receiver: receiver_base
            .filter(|r| r.iter().all(|v| v.is_finite()))
            .map(|r| base.transform_point(&(*r).into()).coords),
    };
    let radius = cfg.speed.receiver_radius;
    let sep = |h: &Vector3<f64>| zone.separation(h, radius);
    let up_hand = cfg.ik.hand_up_axis.normalize();
    let tilt_at = |q: &WholeBody| tilt(kin, &up_hand, q);
    let delta = start.q - d.q[0];
    let v0 = start.qd;
    let steps = (joint_move_duration(limits, &delta, cfg.velocity_margin) * BLEND_TIME / dt)
        .ceil()
        .max(1.0) as usize;
    let duration = steps as f64 * dt;
    // The base's part (backing away) leads: it is over in the first half, so the room is
    // there before the arm swings through it.
    let offsets: Vec<WholeBody> = (0..=steps)
        .map(|k| {
            let s = k as f64 / steps as f64;
            let arm = min_jerk_offset(&delta, &v0, duration, s);
            let lead = min_jerk_offset(&delta, &v0, BASE_LEAD * duration, (s / BASE_LEAD).min(1.0));
            let mut o = arm;
            o.fixed_rows_mut::<3>(0).copy_from(&lead.fixed_rows::<3>(0));
            o
        })
        .collect();
    // the DMP's command and hand on the same grid (its delays are whole steps)
    let path: Vec<(WholeBody, Vector3<f64>)> = (0..=steps)
        .map(|k| {
            let (q, _) = horizon::sample(d, k as f64 * dt);
            (q, kin.hand_pose(&q).translation.vector)
        })
        .collect();
    // the DMP's hand comes within separation_near of the receiver at t_near (plan time of d)
    let t_near = d
        .hand
        .iter()
        .zip(&d.t)
        .find(|(h, _)| sep(h) < cfg.speed.separation_near)
        .map_or(d.duration(), |(_, t)| *t);
    let (near, far) = (cfg.speed.separation_near, cfg.speed.separation_far);
    let shortest = ((duration - t_near).max(0.0) / dt).ceil() as usize;
    let step = (DELAY_STEP / dt).round().max(1.0) as usize;
    let start_hand = kin.hand_pose(&start.q).translation.vector;
    let (tilt_start, tilt_via) = (tilt_at(&start.q), tilt_at(&d.q[0]));
    let allowance = cfg.tilt_allowance(fragility);
    let mut refusal: String;
    // (waiting all of it: the DMP starts once the arm is there)
    let mut delay_steps = if wait_all { steps } else { shortest.min(steps) };
    'delays: loop {
        let delay = delay_steps as f64 * dt;
        // the reconfiguration: the DMP's command `delay` late plus the fading offset
        let mut q = Vec::with_capacity(steps + d.t.len());
        let mut hand = Vec::with_capacity(steps + d.t.len());
        let mut nominal_t = Vec::with_capacity(steps + d.t.len());
        let mut max_tilt = tilt_start.max(tilt_via);
        let next = (delay_steps < steps).then(|| (delay_steps + step).min(steps));
        for (k, offset) in offsets.iter().enumerate() {
            let t = k as f64 * dt;
            let (on_path, own) = &path[k.saturating_sub(delay_steps)];
            let qk = on_path + offset;
            if let Some((j, l)) = limits
                .iter()
                .enumerate()
                .find(|(j, l)| !l.contains(qk[*j], 1e-9))
            {
                refusal = format!(
                    "would take {} to {:.3} outside [{:.3}, {:.3}]",
                    l.name, qk[j], l.lower, l.upper
                );
                match next {
                    Some(n) => {
                        delay_steps = n;
                        continue 'delays;
                    }
                    None => break 'delays,
                }
            }
            let pose = kin.hand_pose(&qk);
            let h = pose.translation.vector;
            let nearest = sep(own).min(sep(&start_hand)) - SWEEP_SLACK;
            let tk = (pose.rotation * up_hand).angle(&Vector3::z());
            // (beyond separation_far the hand is free to move, as in any motion)
            let why = if sep(&h) < nearest && sep(&h) < far {
                Some(format!(
                    "would sweep the hand toward the receiver ({:.0} mm from them at t = {t:.2} s, nearer than the {:.0} mm of its start and of the DMP's path)",
                    sep(&h) * 1e3,
                    (nearest + SWEEP_SLACK) * 1e3
                ))
            } else if sep(&h) < near.min(sep(&start_hand)) - SWEEP_SLACK {
                Some(format!(
                    "would bring the hand within {:.0} mm of the receiver while reconfiguring ({:.0} mm at t = {t:.2} s)",
                    near * 1e3,
                    sep(&h) * 1e3
                ))
            } else if tk > tilt_start.max(tilt_via) + allowance {
                Some(format!(
                    "would tilt the object {:.0}° (at its ends {:.0}° and {:.0}°; fragility {fragility:.2} allows {:.0}° more)",
                    tk.to_degrees(),
                    tilt_start.to_degrees(),
                    tilt_via.to_degrees(),
                    allowance.to_degrees()
                ))
            } else {
                None
            };
            if let Some(why) = why {
                refusal = why;
                match next {
                    Some(n) => {
                        delay_steps = n;
                        continue 'delays;
                    }
                    None => break 'delays,
                }
            }
            max_tilt = max_tilt.max(tk);
            q.push(qk);
            hand.push(h);
            nominal_t.push(t);
        }
        // then the DMP's own points, once the offset is gone
        for (tk, qk) in d.t.iter().zip(&d.q) {
            if tk + delay > duration + 1e-9 {
                nominal_t.push(tk + delay);
                q.push(*qk);
                hand.push(kin.hand_pose(qk).translation.vector);
            }
        }
        let hand_speed = cfg.hand_speed(Some(zone));
        let tilt_rate = ObjectTilt {
            kin,
            up_hand,
            max_rate: cfg.tilt_rate * (1.0 - 0.75 * fragility),
        };
        let chain: [&dyn Limiter; 5] = [
            &JointPositions(limits),
            &JointVelocities {
                limits,
                margin: cfg.velocity_margin,
            },
            &hand_speed,
            &HandAcceleration {
                max: cfg.max_hand_acceleration,
            },
            &tilt_rate,
        ];
        let nominal = nominal_t.last().copied().unwrap_or(0.0);
        let unlimited = ExecutorConfig {
            max_time_scale: f64::INFINITY,
            ..cfg.clone()
        };
        let (t, limiting, _) = slow_down(
            &unlimited,
            &chain,
            &nominal_t,
            nominal,
            &q,
            &hand,
            v0.amax() > BASE_STILL,
        )
        .map_err(|e| e.to_string())?;
        let qd = velocities(&t, &q, v0);
        let ends = t.get(steps).copied().unwrap_or(0.0);
        let limiting = if limiting == "none" {
            d.limiting.clone()
        } else {
            limiting
        };
        return Ok(JointPlan {
            uses_base: d.uses_base || backoff > 0.0 || v0.fixed_rows::<3>(0).amax() > BASE_STILL,
            goal_odom: d.goal_odom,
            time_scale: d.time_scale,
            limiting,
            transition: Some(Transition {
                via,
                backoff,
                via_q: d.q[0],
                ends,
                dmp_delay: delay,
                max_tilt,
                why: why.to_string(),
            }),
            t,
            q,
            qd,
            hand,
        });
    }
    Err(refusal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{kinematics::HsrKinematics, poses::NamedPose};

    fn learned_dmp() -> crate::skill::dmp::PositionDmp {
        let (d, _) = crate::skill::dmp::CartesianDmp::load_yaml(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/params/models/handover_dmp.yaml"
        ))
        .unwrap();
        d.position().clone()
    }

    /// The thesis' sitting point and a receiver 1 m ahead.
    const SITTING: [f64; 3] = [0.5, 0.078, 0.7];
    const RECEIVER: [f64; 3] = [1.0, 0.078, 0.9];

    fn plan_at(start: NamedPose, goal: [f64; 3], fragility: f64) -> Result<JointPlan, PlanError> {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let mut dmp = learned_dmp();
        dmp.set_tau(2.0).unwrap();
        plan_from_any_start(
            &kin,
            &cfg,
            &MotionStart::at_rest(whole_body([0.0; 3], start.arm())),
            &Vector3::from(goal),
            Some(&Vector3::from(RECEIVER)),
            &dmp,
            fragility,
        )
    }

    #[test]
    fn from_go_the_arm_reconfigures_smoothly_then_runs_the_dmp() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        // from go the path IK jumps at once: no plan from the start itself
        let mut dmp = learned_dmp();
        dmp.set_tau(2.0).unwrap();
        let go = whole_body([0.0; 3], NamedPose::Go.arm());
        let direct = super::super::plan(
            &kin,
            &cfg,
            &go,
            &Vector3::from(SITTING),
            Some(&Vector3::from(RECEIVER)),
            &dmp,
        );
        assert!(
            matches!(direct, Err(PlanError::Discontinuous { .. })),
            "{direct:?}"
        );
        let p = plan_at(NamedPose::Go, SITTING, 0.0).unwrap();
        let tr = p.transition.as_ref().expect("a reconfiguration");
        assert!(tr.why.starts_with("discontinuous"), "{}", tr.why);
        // starts where the arm is, at rest, and ends at the hand-over point
        assert_eq!(p.q[0], go);
        assert!((p.hand.last().unwrap() - p.goal_odom).norm() < 1e-4);
        // every joint within its position and velocity limits, no velocity jump (the
        // commanded velocities change by at most a small step between points)
        let lim = kin.limits();
        for k in 0..p.t.len() {
            assert!(kin.within_limits(&p.q[k], 1e-9));
            for (v, l) in p.qd[k].iter().zip(lim) {
                assert!(v.abs() <= l.velocity * cfg.velocity_margin * 1.02);
            }
        }
        let tr = p.transition.as_ref().expect("a reconfiguration");
        for k in (1..p.t.len() - 1).take_while(|k| p.t[*k] <= tr.ends) {
            let a = (p.qd[k] - p.qd[k - 1]).amax() / (p.t[k] - p.t[k - 1]);
            assert!(a < 4.0, "joint acceleration {a} rad/s² at point {k}");
        }
        // the hand is never faster than speed and separation monitoring allows
        let zone = SeparationZone {
            handover_point: p.goal_odom,
            receiver: Some(Vector3::from(RECEIVER)),
        };
        let speed = cfg.hand_speed(Some(zone));
        for k in 1..p.t.len() {
            let v = (p.hand[k] - p.hand[k - 1]).norm() / (p.t[k] - p.t[k - 1]);
            let allowed = speed
                .allowed_at(&p.hand[k])
                .min(speed.allowed_at(&p.hand[k - 1]));
            assert!(v <= allowed * 1.0001, "{v} > {allowed} at {k}");
        }
        // the reconfiguration is over before the hand is near the receiver
        let end = p.transition.as_ref().unwrap().ends;
        let k_end = p.t.partition_point(|t| *t < end);
        assert!(zone.separation(&p.hand[k_end], 0.2) >= cfg.speed.separation_near);
        assert!(Transition::covers(&p, 0.5 * end) && !Transition::covers(&p, end + 0.01));
    }

    #[test]
    fn a_full_cup_gets_a_slower_reconfiguration_that_keeps_it_upright() {
        let cup = plan_at(NamedPose::Go, SITTING, 1.0).unwrap();
        let any = plan_at(NamedPose::Go, SITTING, 0.0).unwrap();
        let (c, a) = (
            cup.transition.as_ref().unwrap(),
            any.transition.as_ref().unwrap(),
        );
        let cfg = ExecutorConfig::default();
        assert!(
            c.max_tilt <= cfg.fragile_tilt + 1e-9,
            "{}",
            c.max_tilt.to_degrees()
        );
        assert!(c.max_tilt <= a.max_tilt + 1e-9);
        // its tilt turns at a quarter of the rate (with the retiming's slack)
        let kin = HsrKinematics::default_model();
        let up = |q: &WholeBody| kin.hand_pose(q).rotation * cfg.ik.hand_up_axis;
        let peak = |p: &JointPlan, end: f64| {
            (1..p.t.len())
                .take_while(|k| p.t[*k] <= end)
                .map(|k| up(&p.q[k]).angle(&up(&p.q[k - 1])) / (p.t[k] - p.t[k - 1]))
                .fold(0.0, f64::max)
        };
        assert!(
            peak(&cup, c.ends) <= 0.25 * cfg.tilt_rate * 1.01,
            "{}",
            peak(&cup, c.ends)
        );
        assert!(peak(&any, a.ends) <= cfg.tilt_rate * 1.01);
    }

    #[test]
    fn a_receiver_right_at_the_robot_gets_room_the_base_backs_away() {
        // a receiver right in front of the robot in go: every via pose on the spot puts the
        // hand within separation_near of them (the carry pose's is inside their body); the
        // base backs away while the arm reconfigures
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let mut dmp = learned_dmp();
        dmp.set_tau(2.0).unwrap();
        let go = whole_body([0.0; 3], NamedPose::Go.arm());
        let receiver = Vector3::new(0.6, 0.078, 0.9);
        let p = plan_from_any_start(
            &kin,
            &cfg,
            &MotionStart::at_rest(go),
            &Vector3::from(SITTING),
            Some(&receiver),
            &dmp,
            0.0,
        )
        .unwrap();
        let tr = p.transition.as_ref().expect("a reconfiguration");
        assert!(tr.backoff > 0.0 && p.uses_base, "{tr:?}");
        let zone = SeparationZone {
            handover_point: p.goal_odom,
            receiver: Some(receiver),
        };
        let r = cfg.speed.receiver_radius;
        let start = zone.separation(&p.hand[0], r);
        for (h, t) in p.hand.iter().zip(&p.t).take_while(|(_, t)| **t <= tr.ends) {
            let s = zone.separation(h, r);
            assert!(
                s >= cfg.speed.separation_near.min(start) - SWEEP_SLACK,
                "{s} m from the receiver at {t} s"
            );
        }
    }

    #[test]
    fn a_start_the_planner_cannot_leave_is_named_so() {
        // the arm reaching down in front with a full cup tilted 54°: every way up tilts it
        // further than a full cup may be (found by the property tests, seed 7)
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let mut dmp = learned_dmp();
        dmp.set_tau(2.0).unwrap();
        let start = whole_body([0.0; 3], [0.137, -2.35, 0.658, -1.336, 3.22]);
        let e = plan_from_any_start(
            &kin,
            &cfg,
            &MotionStart::at_rest(start),
            &Vector3::new(0.7, 0.078, 0.7),
            Some(&Vector3::new(0.965, 0.233, 0.9)),
            &dmp,
            1.0,
        )
        .unwrap_err();
        assert!(matches!(e, PlanError::StartPose { .. }), "{e}");
        assert!(!e.is_out_of_reach());
        let text = e.to_string();
        assert!(text.starts_with("start pose: "), "{text}");
        assert!(text.contains("would tilt the object"), "{text}");
    }

    #[test]
    fn a_plan_the_start_can_follow_is_not_reconfigured_and_bad_input_is_not_retried() {
        let p = plan_at(NamedPose::Carry, SITTING, 0.0).unwrap();
        assert!(p.transition.is_none());
        assert!(matches!(
            plan_at(NamedPose::Go, [f64::NAN, 0.0, 0.7], 0.0),
            Err(PlanError::Invalid(_))
        ));
        // a hand-over point outside the box is out of reach from everywhere
        assert!(matches!(
            plan_at(NamedPose::Go, [0.5, 0.078, 1.6], 0.0),
            Err(PlanError::Workspace { .. })
        ));
    }
}
