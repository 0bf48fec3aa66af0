//! Properties over the input space (no DDS): random receivers from random start poses,
//! through the policy, the executor's planning and the fake HSR's controllers and joints,
//! the way the `handover_policy` and `dmp_executor` nodes and `fake_hsr` chain them.
//!
//! For every context the suite either plans (and then no commanded or measured joint
//! position leaves its URDF limits, no joint velocity exceeds its limit, the hand never
//! moves faster than speed and separation monitoring allows where it is, and the fake
//! robot accepts every command) or refuses with a reason. Deterministic per seed: set
//! `HSR_PROPERTY_SEED` to replay a failure (the seed is in every failure message);
//! `HSR_PROPERTY_CONTEXTS` changes how many contexts are tried (default 10,000);
//! `HSR_PROPERTY_SHOW=<outcome>` prints the story (the task's log, the object) of every
//! simulated hand-over whose outcome contains that text (e.g. `ABORTED`).

use std::collections::BTreeMap;

use nalgebra::{Vector2, Vector3};

use hsr_handover::{
    handover::{params::ExecutorParams, task::TaskConfig},
    motion::{
        executor::{self, ExecutorConfig, JointPlan, MotionStart},
        kinematics::{
            base_pose, whole_body, HsrKinematics, WholeBody, DEFAULT_URDF, WHOLE_BODY_JOINTS,
        },
        limiters::SeparationZone,
        poses::NamedPose,
    },
    perception::{anthropometry::Body, posture::Posture},
    policy::meet_hand::{meet, Hand, MeetHand},
    policy::{context::HandoverContext, exploration::Exploration, upper_level::LinearPolicy},
    rng::Rng,
    robot::{
        controller::Waypoint,
        fake_hsr::{FakeHsr, FakeHsrSettings, ARM, BASE},
        object::ObjectState,
        receiver::Behaviour,
        simulation::{self, MessageFaults, Scenario},
    },
    skill::dmp::PositionDmp,
};
use hsr_handover::{
    motion::{
        base_clearance::{
            plan_keeping_clear, BaseClearance, ClearanceConfig, Obstacles, Shortening, UNSEEN_SLACK,
        },
        collision::{self, receiver_body, ArmClearance, ArmConfig},
    },
    perception::laser::Scan,
    robot::world::{LaserSpec, Obstacle, Shape, World},
};
use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult;
use hsr_handover_nodes::handover_policy::load_policy;
use hsr_handover_tests::repo;

/// The widest exploration a policy node allows (`exploration: 1.0`, the default box).
fn full_exploration() -> Exploration {
    Exploration {
        scale: 1.0,
        ..Exploration::default()
    }
}

/// Start poses; contexts are spread evenly over them.
const START_POSES: usize = 100;
/// Receivers this close (m, in `base_footprint`) are within the arm's reach.
const NEAR: f64 = 1.3;
/// Joint position and velocity slack for rounding (rad, m, rad/s, m/s).
const EPS: f64 = 1e-9;

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A start pose: the whole arm range (half of them) or around the carry pose the demo
/// starts from (the other half); the base anywhere in a 4 m square, any heading.
fn start_pose(kin: &HsrKinematics, rng: &mut Rng, k: usize) -> WholeBody {
    let mut q = kin.random_configuration(rng, 2.0);
    if k % 2 == 1 {
        let carry = TaskConfig::default().carry_pose;
        let l = kin.limits();
        for (i, c) in carry.iter().enumerate() {
            let j = 3 + i;
            let spread = 0.15 * (l[j].upper - l[j].lower);
            q[j] = (c + rng.range(-spread, spread)).clamp(l[j].lower, l[j].upper);
        }
    }
    q
}

/// A receiver anywhere, as the thesis' context knows them (no body).
fn thesis_context(rng: &mut Rng) -> HandoverContext {
    HandoverContext {
        posture: Posture::KNOWN[(rng.next_u64() % Posture::KNOWN.len() as u64) as usize],
        receiver: Vector2::new(rng.range(0.4, 3.0), rng.range(-1.5, 1.5)),
        fragility: rng.uniform(),
        counter: rng.uniform() < 0.5,
        body: Body::UNKNOWN,
    }
}

/// A receiver anywhere, of any size: a quarter of unknown body, a quarter with only a
/// stature (some beyond the 1.0-2.0 m trained for), half seen whole (a head on a seat or
/// bed from a low stool to a high hospital bed).
fn random_context(rng: &mut Rng) -> HandoverContext {
    let c = thesis_context(rng);
    HandoverContext {
        body: match rng.next_u64() % 4 {
            0 => Body::UNKNOWN,
            1 => Body {
                stature: Some(rng.range(0.8, 2.3)),
                head_height: None,
            },
            _ => Body::of(c.posture, rng.range(0.9, 2.1), rng.range(0.3, 0.8)),
        },
        ..c
    }
}

/// A hand held out 0.1-0.8 m in front of the receiver toward the robot, up to 0.3 m to
/// either side, at 0.2-1.7 m (some beyond what the point may follow), in `base_footprint`.
fn random_hand(rng: &mut Rng, ctx: &HandoverContext) -> Hand {
    let r = Vector3::new(ctx.receiver.x, ctx.receiver.y, 0.0);
    let toward = -Vector2::new(r.x, r.y).normalize();
    let side = Vector2::new(-toward.y, toward.x);
    let (ahead, aside) = (rng.range(0.1, 0.8), rng.range(-0.3, 0.3));
    let xy = Vector2::new(r.x, r.y) + toward * ahead + side * aside;
    Hand {
        position: Vector3::new(xy.x, xy.y, rng.range(0.2, 1.7)),
        reaching_out: true,
    }
}

/// The plan's points around `t`, for a failure message.
fn plan_near(plan: &JointPlan, t: f64) -> String {
    let k = plan.t.partition_point(|&pt| pt < t);
    (k.saturating_sub(3)..(k + 3).min(plan.t.len()))
        .map(|i| {
            let v = if i > 0 {
                (plan.hand[i] - plan.hand[i - 1]).norm() / (plan.t[i] - plan.t[i - 1])
            } else {
                0.0
            };
            format!(
                "  point {i}: t {:.4} s, hand speed from the previous point {v:.4} m/s, q {:?}, qd {:?}",
                plan.t[i],
                plan.q[i].as_slice(),
                plan.qd[i].as_slice()
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// What one context led to.
enum Outcome {
    /// Planned and executed on the fake robot: commanded points, simulated steps, whether
    /// the arm reconfigured first.
    Executed {
        points: usize,
        steps: usize,
        reconfigured: bool,
    },
    /// Refused, with the kind of refusal (the message up to its first ':').
    Refused(String),
}

/// The first part of a refusal message, which names the kind of limit.
fn kind_of(reason: &str) -> String {
    reason
        .split(':')
        .next()
        .unwrap_or(reason)
        .trim()
        .to_string()
}

struct Checker<'a> {
    kin: &'a HsrKinematics,
    cfg: &'a ExecutorConfig,
    seed: u64,
    case: String,
}

impl Checker<'_> {
    fn fail(&self, what: String) -> ! {
        panic!(
            "{what}\n  {}\n  replay with HSR_PROPERTY_SEED={}",
            self.case, self.seed
        )
    }

    fn joints_ok(&self, q: &WholeBody, qd: &[f64], source: &str, t: f64) {
        for (j, l) in self.kin.limits().iter().enumerate() {
            if !(q[j] >= l.lower - EPS && q[j] <= l.upper + EPS) {
                self.fail(format!(
                    "{source} {} = {} at t = {t:.3} s is outside [{}, {}]",
                    l.name, q[j], l.lower, l.upper
                ));
            }
            let within = qd[j].abs() <= l.velocity * (1.0 + 1e-9) + EPS; // false for NaN
            if !within {
                self.fail(format!(
                    "{source} {} velocity {} at t = {t:.3} s is over its limit {}",
                    l.name, qd[j], l.velocity
                ));
            }
        }
    }

    /// The commanded plan: every point within the joint limits, and the hand speed
    /// between points within what speed and separation monitoring allows there.
    fn plan_ok(&self, plan: &JointPlan, zone: &SeparationZone) {
        let speed = self.cfg.hand_speed(Some(*zone));
        for k in 0..plan.t.len() {
            self.joints_ok(&plan.q[k], plan.qd[k].as_slice(), "commanded", plan.t[k]);
            if k > 0 {
                let dt = plan.t[k] - plan.t[k - 1];
                if dt.is_nan() || dt <= 0.0 {
                    self.fail(format!("plan point {k}: time does not increase ({dt} s)"));
                }
                let v = (plan.hand[k] - plan.hand[k - 1]).norm() / dt;
                let allowed = speed
                    .allowed_at(&plan.hand[k - 1])
                    .min(speed.allowed_at(&plan.hand[k]));
                if v > allowed * (1.0 + 1e-6) {
                    self.fail(format!(
                        "commanded hand speed {v:.4} m/s at t = {:.3} s is over the {allowed:.4} m/s allowed there",
                        plan.t[k]
                    ));
                }
            }
        }
    }

    /// Sends the plan to the fake HSR's arm and base controllers as the executor does
    /// (point 0 is the start state) and follows it at the controller period: the robot
    /// accepts the commands, and the measured joints and hand stay within the limits.
    fn execute(&self, start: &WholeBody, plan: &JointPlan, zone: &SeparationZone) -> usize {
        let mut settings = FakeHsrSettings::default();
        let mut pose: BTreeMap<String, f64> = settings.initial_pose.clone();
        for (i, n) in WHOLE_BODY_JOINTS.iter().enumerate() {
            pose.insert(n.to_string(), start[i]);
        }
        settings.initial_pose = pose;
        // base speed limits as the executor plans them
        for (i, l) in self.kin.limits()[..3].iter().enumerate() {
            settings.base_max_velocity[i] = l.velocity;
        }
        let mut world = FakeHsr::new(DEFAULT_URDF, &settings)
            .unwrap_or_else(|e| self.fail(format!("the fake HSR: {e}")));
        let t0 = 0.0;
        for (i, range) in [(ARM, 3..8), (BASE, 0..3)] {
            if i == BASE && !plan.uses_base {
                continue;
            }
            let points: Vec<Waypoint> = (1..plan.t.len())
                .map(|k| Waypoint {
                    t: plan.t[k],
                    positions: plan.q[k].as_slice()[range.clone()].to_vec(),
                    velocities: plan.qd[k].as_slice()[range.clone()].to_vec(),
                    accelerations: vec![],
                })
                .collect();
            if points.is_empty() {
                return 0;
            }
            let joint_names = world.controllers[i].follower.joint_names();
            let traj = world
                .validate(i, &joint_names, points, Some(t0))
                .unwrap_or_else(|e| self.fail(format!("the fake HSR refused the plan: {e}")));
            world.accept(i, traj, t0);
        }
        let speed = self.cfg.hand_speed(Some(*zone));
        let dt = self.cfg.dt;
        let steps = (plan.duration() / dt).ceil() as usize + 2;
        let mut hand = world.hand();
        for s in 1..=steps {
            let now = t0 + s as f64 * dt;
            world.step(now, dt);
            let q = world.whole_body();
            let mut qd = [0.0; 8];
            qd[..3].copy_from_slice(world.controllers[BASE].joints.velocities());
            qd[3..].copy_from_slice(world.controllers[ARM].joints.velocities());
            self.joints_ok(&q, &qd, "measured", now);
            let h = world.hand();
            let v = (h - hand).norm() / dt;
            let allowed = speed.allowed_at(&hand).min(speed.allowed_at(&h));
            if v > allowed * (1.0 + 1e-6) {
                self.fail(format!(
                    "measured hand speed {v:.4} m/s at t = {now:.3} s is over the {allowed:.4} m/s allowed there\n{}",
                    plan_near(plan, now)
                ));
            }
            hand = h;
        }
        steps
    }

    fn run(
        &self,
        policy: &LinearPolicy,
        dmp: &PositionDmp,
        start: &WholeBody,
        ctx: &HandoverContext,
        draw: &[f64],
        hand: Option<&Hand>,
    ) -> Outcome {
        let planned = match policy.plan_explored(dmp, ctx, draw) {
            Ok(p) => p,
            Err(e) => return self.refused(format!("policy: {e}")),
        };
        // a receiver holding out their hand is met there, as the policy node does
        let planned = match meet(&planned, dmp, hand, &MeetHand::default()) {
            Ok(Some(met)) => met.plan,
            Ok(None) => planned,
            Err(e) => return self.refused(format!("meet_hand: {e}")),
        };
        let goal = planned.dmp.goal();
        let receiver = Vector3::new(ctx.receiver.x, ctx.receiver.y, 0.9);
        // as the executor plans: from the start, or through a reconfiguration
        let plan = match executor::plan_from_any_start(
            self.kin,
            self.cfg,
            &MotionStart::at_rest(*start),
            &goal,
            Some(&receiver),
            &planned.dmp,
            ctx.fragility,
        ) {
            Ok(p) => p,
            Err(e) => return self.refused(e.to_string()),
        };
        let base = base_pose(&[start[0], start[1], start[2]]);
        let zone = SeparationZone {
            handover_point: base.transform_point(&goal.into()).coords,
            receiver: Some(base.transform_point(&receiver.into()).coords),
        };
        self.plan_ok(&plan, &zone);
        self.reconfiguration_ok(&plan, &zone);
        let steps = self.execute(start, &plan, &zone);
        Outcome::Executed {
            points: plan.t.len(),
            steps,
            reconfigured: plan.transition.is_some(),
        }
    }

    /// Whether the arm, in the carry pose on `start`'s base, gets a plan for `ctx`.
    fn reachable_from_carry(
        &self,
        policy: &LinearPolicy,
        dmp: &PositionDmp,
        start: &WholeBody,
        ctx: &HandoverContext,
        draw: &[f64],
    ) -> bool {
        let Ok(planned) = policy.plan_explored(dmp, ctx, draw) else {
            return false;
        };
        let carry = whole_body([start[0], start[1], start[2]], NamedPose::Carry.arm());
        let receiver = Vector3::new(ctx.receiver.x, ctx.receiver.y, 0.9);
        let goal = planned.dmp.goal();
        executor::plan(
            self.kin,
            self.cfg,
            &carry,
            &goal,
            Some(&receiver),
            &planned.dmp,
        )
        .is_ok()
    }

    /// A reconfiguration keeps its promises: it starts at the start at rest, the hand is not
    /// brought within `separation_near` of the receiver unless it started there (then no
    /// nearer), and it is over before the hand-over point is reached.
    fn reconfiguration_ok(&self, plan: &JointPlan, zone: &SeparationZone) {
        let Some(tr) = &plan.transition else {
            return;
        };
        let r = self.cfg.speed.receiver_radius;
        let near = self.cfg.speed.separation_near;
        let start = zone.separation(&plan.hand[0], r);
        for (h, t) in plan.hand.iter().zip(&plan.t) {
            if *t > tr.ends {
                break;
            }
            let s = zone.separation(h, r);
            if s < near.min(start) - executor::transition::SWEEP_SLACK - EPS {
                self.fail(format!(
                    "the reconfiguration through {} brought the hand {:.0} mm from the receiver at t = {t:.2} s (it started {:.0} mm away)",
                    tr.via,
                    s * 1e3,
                    start * 1e3
                ));
            }
        }
        let reach = plan.time_to_reach(1e-3);
        if tr.ends > reach {
            self.fail(format!(
                "the reconfiguration ends at {:.2} s, after the hand-over point is reached ({reach:.2} s)",
                tr.ends
            ));
        }
    }

    /// As [`Self::run`], among `world`'s furniture: the executor sees it through the base
    /// laser's scan from the start (REP 117 ranges, the HSR's 721 beams) and plans keeping
    /// the base clear; the base's planned footprint never comes nearer than the margin (less
    /// the beams' spacing) to anything the laser sees, nor touches anything at all.
    #[allow(clippy::too_many_arguments)]
    fn run_among(
        &self,
        policy: &LinearPolicy,
        dmp: &PositionDmp,
        start: &WholeBody,
        ctx: &HandoverContext,
        world: &World,
        clearance: &ClearanceConfig,
        arm_cfg: &ArmConfig,
    ) -> Outcome {
        let planned = match policy.plan_explored(dmp, ctx, &[]) {
            Ok(p) => p,
            Err(e) => return self.refused(format!("policy: {e}")),
        };
        let goal = planned.dmp.goal();
        let receiver = Vector3::new(ctx.receiver.x, ctx.receiver.y, 0.9);
        let base0 = [start[0], start[1], start[2]];
        let msg = world.laser_scan(base0, Default::default(), 0.05);
        let scan = Scan::read(&msg, Some(721))
            .unwrap_or_else(|e| self.fail(format!("the fake laser's scan: {e}")));
        let obstacles = Obstacles::from_scan(&scan, base0);
        let clear = BaseClearance::new(&obstacles, clearance);
        // the executor knows the furniture (its scene file) and sees the receiver
        let r_odom = base_pose(&base0).transform_point(&receiver.into());
        let body = receiver_body(ctx.posture, [r_odom.x, r_odom.y], [base0[0], base0[1]]);
        let arm = ArmClearance {
            kin: self.kin,
            cfg: arm_cfg,
            scene: &world.obstacles,
            receiver: body.as_ref(),
            handover_point: None,
        };
        let plan = match plan_keeping_clear(
            self.kin,
            self.cfg,
            &MotionStart::at_rest(*start),
            &goal,
            Some(&receiver),
            &planned.dmp,
            ctx.fragility,
            Some(&clear),
            Some(&arm),
        ) {
            Ok((p, how)) => {
                if how != Shortening::None {
                    // the rest of the checks say how the plan was shortened
                    let shortened = Checker {
                        case: format!("{}; shortened: {how}", self.case),
                        ..*self
                    };
                    return shortened.check_among(start, world, clearance, &arm, &p, &receiver);
                }
                p
            }
            Err(e) => return self.refused(e.to_string()),
        };
        self.check_among(start, world, clearance, &arm, &plan, &receiver)
    }

    fn check_among(
        &self,
        start: &WholeBody,
        world: &World,
        clearance: &ClearanceConfig,
        arm: &ArmClearance,
        plan: &JointPlan,
        receiver: &Vector3<f64>,
    ) -> Outcome {
        let base0 = [start[0], start[1], start[2]];
        let base = base_pose(&base0);
        // (a point lifted over furniture is the plan's goal)
        let zone = SeparationZone {
            handover_point: plan.goal_odom,
            receiver: Some(base.transform_point(&(*receiver).into()).coords),
        };
        self.plan_ok(plan, &zone);
        self.reconfiguration_ok(plan, &zone);
        let laser_z = LaserSpec::HSR_MOUNT[2];
        // the beams' spacing where the nearest furniture is (the laser sees points on it
        // 0.0058 rad apart): how far a corner between two beams may stand out
        let spacing = 3.0 * LaserSpec::HSR.increment();
        // the arm: no contact with the furniture or the robot itself, the margins kept (less
        // the check's step between two checked configurations), the receiver's body kept
        // clear but by the hand at the hand-over point
        // (from a start already nearer than a margin, no nearer than there)
        let (self0, scene0, _) = arm_gap_to(arm, start, None);
        for (k, q) in plan.q.iter().enumerate() {
            if let Some((what, depth)) = world.arm_contact(self.kin, q) {
                self.fail(format!(
                    "the planned arm: {what} ({:.0} mm deep) at t = {:.2} s",
                    depth * 1e3,
                    plan.t[k]
                ));
            }
            let (self_gap, scene_gap, what) = arm_gap_to(arm, q, Some(plan.goal_odom));
            let step = hsr_handover::motion::collision::CHECK_STEP;
            if self_gap < arm.cfg.self_margin.min(self0) - step - 1e-3
                || scene_gap < arm.cfg.margin.min(scene0) - step - 1e-3
            {
                self.fail(format!(
                    "the planned arm comes {:.0} mm from {what} at t = {:.2} s (margins {:.0}/{:.0} mm)",
                    self_gap.min(scene_gap) * 1e3,
                    plan.t[k],
                    arm.cfg.self_margin * 1e3,
                    arm.cfg.margin * 1e3
                ));
            }
        }
        for (k, q) in plan.q.iter().enumerate() {
            let xy = [q[0], q[1]];
            if let Some((name, depth)) = world.base_contact(xy, clearance.footprint_radius) {
                self.fail(format!(
                    "the planned base touches {name} ({:.0} mm deep) at t = {:.2} s",
                    depth * 1e3,
                    plan.t[k]
                ));
            }
            if plan.uses_base {
                if let Some(d) = world.distance_at_height(xy, laser_z) {
                    let c = d - clearance.footprint_radius;
                    let from_laser = (xy[0] - start[0]).hypot(xy[1] - start[1]) + d + 0.5;
                    // (what the laser cannot see, behind the base, the base may come
                    // up to UNSEEN_SLACK nearer to, see base_clearance)
                    if c < clearance.margin - UNSEEN_SLACK - spacing * from_laser - 1e-3 {
                        self.fail(format!(
                            "the planned base comes {:.0} mm from the furniture at t = {:.2} s (margin {:.0} mm)",
                            c * 1e3,
                            plan.t[k],
                            clearance.margin * 1e3
                        ));
                    }
                }
            }
        }
        let steps = self.execute(start, plan, &zone);
        Outcome::Executed {
            points: plan.t.len(),
            steps,
            reconfigured: plan.transition.is_some(),
        }
    }

    fn refused(&self, reason: String) -> Outcome {
        if kind_of(&reason).is_empty() || reason.len() < 10 {
            self.fail(format!("a refusal without a reason: {reason:?}"));
        }
        Outcome::Refused(reason)
    }
}

/// The shipped policy, its DMP, the `dmp_executor` node's task settings and the robot
/// model.
fn suite() -> (LinearPolicy, PositionDmp, TaskConfig, HsrKinematics) {
    let (policy, dmp) = load_policy(&repo("params/models/handover_policy.yaml")).expect("policy");
    let task = ExecutorParams::from_params_file(&repo("params/dmp_executor.yaml"), "dmp_executor")
        .expect("params")
        .task_config()
        .expect("config");
    let kin = HsrKinematics::from_urdf_str(DEFAULT_URDF).expect("URDF");
    (policy, dmp, task, kin)
}

/// Found by the property below (seed 2026, start pose 40, context 1): the wrist at its
/// flex limit, the path IK restarted on the flipped wrist branch and the plan joined the
/// two branches by one 3 s segment; the robot's joint interpolation then swept the hand
/// off the path at 0.226 m/s where 0.224 m/s was allowed (a 150 mm sweep no limiter saw).
/// The planner now refuses a path whose IK jumps.
#[test]
fn an_ik_branch_jump_on_the_path_is_refused_not_swept() {
    let (policy, dmp, task, kin) = suite();
    let cfg = task.executor;
    let (seed, k) = (2026, 40);
    let mut rng = Rng::new(seed ^ (k as u64).wrapping_mul(0x9E37));
    let start = start_pose(&kin, &mut rng, k);
    // (recorded before contexts had a body)
    let _ = thesis_context(&mut rng);
    let ctx = thesis_context(&mut rng);
    assert_eq!(ctx.posture, Posture::Lying, "the recorded case");
    let checker = Checker {
        kin: &kin,
        cfg: &cfg,
        seed,
        case: format!("start pose {k}, context 1: {ctx:?}"),
    };
    match checker.run(&policy, &dmp, &start, &ctx, &[], None) {
        Outcome::Refused(reason) => assert!(
            reason.starts_with("discontinuous: "),
            "refused for another reason: {reason}"
        ),
        Outcome::Executed { .. } => {} // a continuous plan that passed every check
    }
}

#[test]
fn random_receivers_from_random_poses_stay_within_every_limit() {
    let seed = env_u64("HSR_PROPERTY_SEED", 2026);
    let contexts = env_u64("HSR_PROPERTY_CONTEXTS", 10_000) as usize;
    let (policy, dmp, task, kin) = suite();
    let cfg = task.executor;
    let started = std::time::Instant::now();

    // The same work split over the cores, deterministically: pose k gets contexts from
    // its own generator.
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4);
    let per_pose = contexts.div_ceil(START_POSES);
    let results: Vec<Tally> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let (policy, dmp, cfg, kin) = (&policy, &dmp, &cfg, &kin);
                s.spawn(move || {
                    let mut tally = Tally::default();
                    for k in (w..START_POSES).step_by(threads) {
                        let mut rng = Rng::new(seed ^ (k as u64).wrapping_mul(0x9E37));
                        let start = start_pose(kin, &mut rng, k);
                        for c in 0..per_pose.min(contexts.saturating_sub(k * per_pose)) {
                            let ctx = random_context(&mut rng);
                            let checker = Checker {
                                kin,
                                cfg,
                                seed,
                                case: format!(
                                    "start pose {k} {:?}, context {c}: {:?} receiver at ({:.3}, {:.3}) m, fragility {:.3}, counter {}",
                                    start.as_slice(),
                                    ctx.posture,
                                    ctx.receiver.x,
                                    ctx.receiver.y,
                                    ctx.fragility,
                                    ctx.counter
                                ),
                            };
                            // three in four with an exploration draw at the most a
                            // policy node allows (the full learned Sigma, clipped to its
                            // box), from their own generator (the contexts stay those of
                            // the seed)
                            let draw = if c % 4 == 0 {
                                Vec::new()
                            } else {
                                let mut r = Rng::new(seed ^ 0xE4_9107 ^ ((k * 100_000 + c) as u64));
                                policy
                                    .mean_omega(&ctx)
                                    .map(|m| full_exploration().draw(policy, &m, &mut r))
                                    .unwrap_or_default()
                            };
                            // one in three holds out a hand anywhere in front of them (from
                            // its own generator): the plan meets it
                            let mut r = Rng::new(seed ^ 0x4A_4D ^ ((k * 100_000 + c) as u64));
                            let hand = (c % 3 == 1).then(|| random_hand(&mut r, &ctx));
                            tally.add(&checker, policy, dmp, &start, &ctx, &draw, hand.as_ref());
                        }
                    }
                    tally
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    let mut t = Tally::default();
    for r in results {
        t.merge(r);
    }
    let refused: usize = t.refusals.values().map(|r| r.0).sum();
    println!(
        "{contexts} contexts ({} with an exploration draw, {} met at a hand held out) from {START_POSES} start poses (seed {seed}) in {:.1} s: {} executed on the fake HSR ({} after a reconfiguration; {} commanded points, {} controller steps checked), {refused} refused, 0 limit, speed or separation violations",
        t.explored,
        t.hands,
        started.elapsed().as_secs_f64(),
        t.executed,
        t.reconfigured,
        t.points,
        t.steps
    );
    for (kind, (n, example)) in &t.refusals {
        println!("  refused {n:5}: {kind} (e.g. {example})");
    }
    assert_eq!(t.executed + refused, contexts, "every context was tried");
    println!(
        "  receivers within {NEAR} m: {} of {} executed",
        t.near[1], t.near[0]
    );
    let [reachable, moved] = t.from_carry;
    println!(
        "  reachable from the carry pose on the same base: {reachable}; of them {moved} ({:.2} %) got a motion from the start pose",
        100.0 * moved as f64 / reachable.max(1) as f64
    );
    for (kind, (n, example)) in &t.left {
        println!("    left {n:5}: {kind} (e.g. {example})");
    }
    // The properties are about limits, but a suite that refused everything would have
    // them too: most receivers within the arm's reach get a hand-over (further ones are
    // out of the workspace box: the task waits for them to come closer).
    assert!(
        t.near[1] * 2 >= t.near[0],
        "only {} of {} receivers within {NEAR} m were planned (seed {seed})",
        t.near[1],
        t.near[0]
    );
    // A receiver the carry pose reaches gets a motion from wherever the arm is.
    assert!(
        moved as f64 >= 0.995 * reachable as f64,
        "only {moved} of {reachable} receivers reachable from the carry pose got a motion (seed {seed}): {:?}",
        t.left
    );
}

/// What the random receivers led to (one worker's share, then the sum).
#[derive(Default)]
struct Tally {
    executed: usize,
    /// Contexts planned with an exploration draw, and with a hand held out.
    explored: usize,
    hands: usize,
    reconfigured: usize,
    points: usize,
    steps: usize,
    /// Refusals by kind: how many, one example.
    refusals: BTreeMap<String, (usize, String)>,
    /// Receivers within [`NEAR`]: tried, executed.
    near: [usize; 2],
    /// Receivers the carry pose on the start's base reaches: tried, executed from the start.
    from_carry: [usize; 2],
    /// Why those that the carry pose reaches were refused from the start.
    left: BTreeMap<String, (usize, String)>,
}

impl Tally {
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        checker: &Checker,
        policy: &LinearPolicy,
        dmp: &PositionDmp,
        start: &WholeBody,
        ctx: &HandoverContext,
        draw: &[f64],
        hand: Option<&Hand>,
    ) {
        let is_near = ctx.receiver.norm() <= NEAR;
        self.near[0] += usize::from(is_near);
        self.explored += usize::from(!draw.is_empty());
        // (the policy's point: a hand held out elsewhere may be beyond the arm)
        let from_carry =
            hand.is_none() && checker.reachable_from_carry(policy, dmp, start, ctx, draw);
        self.from_carry[0] += usize::from(from_carry);
        self.hands += usize::from(hand.is_some());
        match checker.run(policy, dmp, start, ctx, draw, hand) {
            Outcome::Executed {
                points,
                steps,
                reconfigured,
            } => {
                self.executed += 1;
                self.reconfigured += usize::from(reconfigured);
                self.near[1] += usize::from(is_near);
                self.from_carry[1] += usize::from(from_carry);
                self.points += points;
                self.steps += steps;
            }
            Outcome::Refused(reason) => {
                if from_carry {
                    let example = format!("{reason}; {}", checker.case);
                    let e = self.left.entry(kind_of(&reason)).or_insert((0, example));
                    e.0 += 1;
                }
                let e = self.refusals.entry(kind_of(&reason)).or_insert((0, reason));
                e.0 += 1;
            }
        }
    }

    fn merge(&mut self, o: Tally) {
        self.executed += o.executed;
        self.explored += o.explored;
        self.hands += o.hands;
        self.reconfigured += o.reconfigured;
        self.points += o.points;
        self.steps += o.steps;
        for i in 0..2 {
            self.near[i] += o.near[i];
            self.from_carry[i] += o.from_carry[i];
        }
        for (into, from) in [(&mut self.refusals, o.refusals), (&mut self.left, o.left)] {
            for (k, (n, example)) in from {
                into.entry(k).or_insert((0, example)).0 += n;
            }
        }
    }
}

/// Furniture at random around a start pose (in its `base_footprint`, then `odom`): one to
/// four boxes (a bed, a table's solid side, a cabinet: 0.1–1.2 m) or cylinders (a leg, a
/// pole, a bin: 0.02–0.3 m radius), from the floor to 0.3–2.0 m, 0.45–2.5 m from the base,
/// none within the margin of where the base stands.
/// The arm's least gap to the robot itself and to the scene and the receiver (but the
/// hand and wrist within the exempt distance of `handover_point`), and what the nearer is.
/// Gaps from this on are not searched for exactly (more than any margin).
const GAP_CAP: f64 = 0.2;

fn arm_gap_to(
    arm: &ArmClearance,
    q: &WholeBody,
    handover_point: Option<Vector3<f64>>,
) -> (f64, f64, String) {
    let b = collision::body(arm.kin, q);
    let (part, with, self_gap) = b.self_gap();
    let mut scene = (
        f64::INFINITY,
        format!("the robot's {with} ({})", part.name()),
    );
    let exempt = handover_point.is_some_and(|h| (b.palm - h).norm() < arm.cfg.receiver_exempt);
    for (o, is_receiver) in arm
        .scene
        .iter()
        .map(|o| (o, false))
        .chain(arm.receiver.map(|o| (o, true)))
    {
        for (p, c) in collision::Part::ALL.iter().zip(&b.parts) {
            if is_receiver && exempt && *p != collision::Part::UpperArm {
                continue;
            }
            // (only gaps below the margins matter: larger ones are not searched for)
            if let Some(g) = c.gap_below(&o.shape, scene.0.min(GAP_CAP)) {
                scene = (g, format!("{} ({})", o.name, p.name()));
            }
        }
    }
    let what = if self_gap < scene.0 {
        format!("the robot's {with} ({})", part.name())
    } else {
        scene.1
    };
    (self_gap, scene.0, what)
}

fn random_world(
    rng: &mut Rng,
    kin: &HsrKinematics,
    start: &WholeBody,
    margin: f64,
    arm_margin: f64,
) -> World {
    let base = base_pose(&[start[0], start[1], start[2]]);
    let mut obstacles = Vec::new();
    let n = 1 + (rng.next_u64() % 4) as usize;
    while obstacles.len() < n {
        let (r, a) = (
            rng.range(0.45, 2.5),
            rng.range(-std::f64::consts::PI, std::f64::consts::PI),
        );
        let c = base.transform_point(&nalgebra::Point3::new(r * a.cos(), r * a.sin(), 0.0));
        let z = [0.0, rng.range(0.3, 2.0)];
        let shape = if rng.uniform() < 0.5 {
            Shape::Box {
                center: [c.x, c.y],
                size: [rng.range(0.1, 1.2), rng.range(0.1, 1.2)],
                yaw: rng.range(-1.6, 1.6),
                z,
            }
        } else {
            Shape::Cylinder {
                center: [c.x, c.y],
                radius: rng.range(0.02, 0.3),
                z,
            }
        };
        // clear of the base, and of the arm where it starts
        let arm_gap = World::new(vec![Obstacle {
            name: String::new(),
            shape: shape.clone(),
            after_base_moved: None,
        }])
        .arm_clearance(kin, start);
        if shape.distance_2d([start[0], start[1]]) > 0.215 + margin
            && (arm_gap.2.starts_with("the robot's") || arm_gap.0 > arm_margin)
        {
            obstacles.push(Obstacle {
                name: format!("furniture {}", obstacles.len()),
                shape,
                after_base_moved: None,
            });
        }
    }
    World::new(obstacles)
}

/// One worker's count: tried, executed, refusals by kind (how many, an example), blocked,
/// executed within [`NEAR`].
type WorldTally = (
    usize,
    usize,
    BTreeMap<String, (usize, String)>,
    usize,
    usize,
);

/// Random furniture × random receivers × random start poses (10,000 cases; the seed and
/// count as above, `HSR_PROPERTY_WORLDS` for the count): the executor plans keeping the
/// base clear of what its laser sees and the arm clear of the furniture (known to it as its
/// scene), the receiver's body and the robot itself, and every plan stays within every
/// limit, keeps the margins and touches nothing (the fake HSR's collision model: base, arm
/// and self); the share of hand-overs still possible is reported.
#[test]
fn random_furniture_random_receivers_random_starts_keep_the_base_and_the_arm_clear() {
    let seed = env_u64("HSR_PROPERTY_SEED", 2026);
    let cases = env_u64("HSR_PROPERTY_WORLDS", 10_000) as usize;
    let (policy, dmp, task, kin) = suite();
    let cfg = task.executor;
    let clearance = task.clearance;
    let arm_cfg = task.arm;
    let only: Option<(usize, usize)> = std::env::var("HSR_PROPERTY_ONLY").ok().and_then(|v| {
        let (k, c) = v.split_once(':')?;
        Some((k.parse().ok()?, c.parse().ok()?))
    });
    let started = std::time::Instant::now();
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4);
    let per_pose = cases.div_ceil(START_POSES);
    let results: Vec<WorldTally> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
                .map(|w| {
                    let (policy, dmp, cfg, kin, clearance, arm_cfg, only) = (&policy, &dmp, &cfg, &kin, &clearance, &arm_cfg, &only);
                    s.spawn(move || {
                        let (mut tried, mut executed, mut with_base, mut near_ok) = (0, 0, 0, 0);
                        let mut refusals: BTreeMap<String, (usize, String)> = BTreeMap::new();
                        for k in (w..START_POSES).step_by(threads) {
                            let mut rng = Rng::new(seed ^ 0xF0_0D ^ (k as u64).wrapping_mul(0x9E37));
                            // (a start the collision model calls touching the robot itself
                            // is drawn again: a robot does not stand in one)
                            let start = loop {
                                let s = start_pose(kin, &mut rng, k);
                                if collision::self_gap(kin, &s).2 > arm_cfg.self_margin {
                                    break s;
                                }
                            };
                            for c in 0..per_pose.min(cases.saturating_sub(k * per_pose)) {
                                // receivers where a hand-over may be possible (the other
                                // property covers the whole box)
                                // (and not where the arm already is: a robot does not start
                                // with its hand inside a person)
                                let ctx = loop {
                                    let mut ctx = random_context(&mut rng);
                                    ctx.receiver = Vector2::new(rng.range(0.6, 1.6), rng.range(-0.5, 0.5));
                                    let b = base_pose(&[start[0], start[1], start[2]]);
                                    let r = b.transform_point(&nalgebra::Point3::new(ctx.receiver.x, ctx.receiver.y, 0.0));
                                    let body = receiver_body(ctx.posture, [r.x, r.y], [start[0], start[1]]);
                                    let clear = body.is_none_or(|o| {
                                        collision::body(kin, &start)
                                            .parts
                                            .iter()
                                            .all(|c| c.gap(&o.shape) > arm_cfg.margin)
                                    });
                                    if clear {
                                        break ctx;
                                    }
                                };
                                let world = random_world(&mut rng, kin, &start, clearance.margin, arm_cfg.margin);
                                let checker = Checker {
                                    kin,
                                    cfg,
                                    seed,
                                    case: format!(
                                        "start pose {k} {:?}, case {c}: {:?} receiver at ({:.3}, {:.3}) m; world {:?}",
                                        start.as_slice(),
                                        ctx.posture,
                                        ctx.receiver.x,
                                        ctx.receiver.y,
                                        world.obstacles
                                    ),
                                };
                                // HSR_PROPERTY_ONLY=K:C replays start pose K's case C alone
                                if only.is_some_and(|o| o != (k, c)) {
                                    tried += 1;
                                    continue;
                                }
                                tried += 1;
                                match checker.run_among(policy, dmp, &start, &ctx, &world, clearance, arm_cfg) {
                                    Outcome::Executed { .. } => {
                                        executed += 1;
                                        near_ok += usize::from(ctx.receiver.norm() <= NEAR);
                                    }
                                    Outcome::Refused(reason) => {
                                        with_base += usize::from(reason.starts_with("blocked"));
                                        let kind = if reason.starts_with("blocked: the base would move into space") {
                                            "blocked (unseen space)".to_string()
                                        } else if reason.starts_with("blocked: an obstacle") {
                                            "blocked (within the margin)".to_string()
                                        } else if reason.starts_with("blocked") {
                                            "blocked (the arm: furniture or the receiver)".to_string()
                                        } else {
                                            kind_of(&reason)
                                        };
                                        if std::env::var("HSR_PROPERTY_SHOW").is_ok_and(|v| kind.contains(&v)) {
                                            println!("{kind}: {reason}\n  {}", checker.case);
                                        }
                                        let e = refusals.entry(kind).or_insert((0, reason));
                                        e.0 += 1;
                                    }
                                }
                            }
                        }
                        (tried, executed, refusals, with_base, near_ok)
                    })
                })
                .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    let (mut tried, mut executed, mut blocked, mut near_ok) = (0, 0, 0, 0);
    let mut refusals: BTreeMap<String, (usize, String)> = BTreeMap::new();
    for (t, e, r, b, n) in results {
        tried += t;
        executed += e;
        blocked += b;
        near_ok += n;
        for (k, (n, ex)) in r {
            refusals.entry(k).or_insert((0, ex)).0 += n;
        }
    }
    println!(
        "{tried} random worlds x receivers x start poses (seed {seed}) in {:.1} s: {executed} ({:.1} %) executed on the fake HSR with the base clear, {blocked} blocked by furniture or the receiver, 0 contacts (base, arm, self), 0 limit, speed or margin violations; {near_ok} of the executed within {NEAR} m",
        started.elapsed().as_secs_f64(),
        100.0 * executed as f64 / tried.max(1) as f64
    );
    for (kind, (n, example)) in &refusals {
        println!("  refused {n:5}: {kind} (e.g. {example})");
    }
    assert_eq!(tried, cases, "every case was tried");
    assert!(
        only.is_some() || (executed > 0 && blocked > 0),
        "a test that exercises both: {executed} executed, {blocked} blocked"
    );
}

/// The policy over the whole context box, behind and far from the robot too: every
/// hand-over point it gives is in front of the robot with a speed and shape it was trained
/// for (outside its training domain it is evaluated at the nearest trained receiver and
/// the point moves with the receiver), or it refuses, naming the receiver. A point beyond the
/// arm's reach goes to the executor, whose workspace box refuses it as out of reach.
#[test]
fn the_policy_never_answers_with_a_point_behind_the_robot() {
    let (policy, dmp, task, kin) = suite();
    let cfg = task.executor;
    let domain = policy
        .file
        .domain
        .clone()
        .expect("the shipped policy knows its domain");
    let (mut planned, mut refused, mut out_of_reach) = (0, 0, 0);
    let trained_tau = |posture, fragility| {
        let inside = HandoverContext {
            posture,
            receiver: Vector2::new(1.0, 0.078),
            fragility,
            counter: false,
            body: Default::default(),
        };
        policy.motion(&inside).unwrap().tau.unwrap()
    };
    for posture in Posture::KNOWN {
        for ix in 0..=40 {
            for iy in 0..=30 {
                for (fragility, counter) in [(0.0, false), (1.0, true)] {
                    let ctx = HandoverContext {
                        posture,
                        receiver: Vector2::new(-3.0 + 0.2 * ix as f64, -3.0 + 0.2 * iy as f64),
                        fragility,
                        counter,
                        body: Default::default(),
                    };
                    match policy.plan(&dmp, &ctx) {
                        Ok(p) => {
                            planned += 1;
                            let g = p.dmp.goal();
                            assert!(
                                g.x >= 0.1 && g.iter().all(|v| v.is_finite()),
                                "{ctx:?}: {g}"
                            );
                            // tau is a trained one: within 10 % of the range at the training receiver
                            let (fast, slow) =
                                (trained_tau(posture, 0.0), trained_tau(posture, 1.0));
                            let tau = p.dmp.tau();
                            assert!(
                                tau >= fast.min(slow) * 0.9 && tau <= fast.max(slow) * 1.1,
                                "{ctx:?}: tau {tau} outside the trained {fast}..{slow}"
                            );
                            let inside_box = g.x <= cfg.workspace_max.x
                                && g.y.abs() <= cfg.workspace_max.y
                                && g.z >= cfg.workspace_min.z
                                && g.z <= cfg.workspace_max.z;
                            if !inside_box {
                                out_of_reach += 1;
                                let start = whole_body([0.0; 3], NamedPose::Carry.arm());
                                let r = Vector3::new(ctx.receiver.x, ctx.receiver.y, 0.9);
                                let e = executor::plan(&kin, &cfg, &start, &g, Some(&r), &p.dmp)
                                    .expect_err("outside the box");
                                assert!(e.is_out_of_reach(), "{ctx:?}: {e}");
                            }
                        }
                        Err(e) => {
                            refused += 1;
                            let text = e.to_string();
                            assert!(
                                text.contains(&format!(
                                    "({:.2}, {:.2}) m",
                                    ctx.receiver.x, ctx.receiver.y
                                )) && text.contains(&domain.describe()),
                                "{ctx:?}: {text}"
                            );
                        }
                    }
                }
            }
        }
    }
    println!(
        "the policy over receivers x -3..5 m, y -3..3 m: {planned} hand-over points in front of the robot ({out_of_reach} beyond the arm's reach, refused by the executor as out of reach), {refused} refused as behind it"
    );
    assert!(planned > 0 && refused > 0);
}

/// A random hand-over: any receiver behaviour and posture, mostly within reach, random
/// object, pull and bump, sometimes a receiver who leaves, an operator who cancels or
/// nobody at all; and a lossy network: measurements, contexts and plans lost,
/// duplicated, late and reordered.
fn random_scenario(seed: u64, i: u64) -> Scenario {
    let mut rng = Rng::new(seed ^ i.wrapping_mul(0x5851_F42D_4C95_7F2D));
    let behaviours = [
        Behaviour::Takes,
        Behaviour::NeverPulls,
        Behaviour::GrabsEarly,
        Behaviour::Bumps,
    ];
    let receiver = if rng.uniform() < 0.8 {
        Vector2::new(rng.range(0.9, 1.2), rng.range(-0.1, 0.25))
    } else {
        Vector2::new(rng.range(0.4, 3.0), rng.range(-1.5, 1.5))
    };
    // where the arm starts: the carry pose, hsrb_interface's go or neutral, or anywhere
    let start_arm = match rng.next_u64() % 5 {
        0 | 1 => NamedPose::Carry.arm(),
        2 => NamedPose::Go.arm(),
        3 => NamedPose::Neutral.arm(),
        _ => {
            let q = HsrKinematics::default_model().random_configuration(&mut rng, 0.0);
            [q[3], q[4], q[5], q[6], q[7]]
        }
    };
    let mut maybe = |p: f64, lo: f64, hi: f64| (rng.uniform() < p).then(|| rng.range(lo, hi));
    let lose_receiver_at = maybe(0.15, 0.5, 8.0);
    let cancel_at = maybe(0.1, 0.2, 8.0);
    Scenario {
        start_arm,
        posture: Posture::KNOWN[(rng.next_u64() % Posture::KNOWN.len() as u64) as usize],
        receiver,
        behaviour: behaviours[(rng.next_u64() % 4) as usize],
        fragility: rng.uniform(),
        counter: rng.uniform() < 0.5,
        object_mass: rng.range(0.1, 1.0),
        pull_lift: rng.range(0.0, 1.5),
        pull_sideways: rng.range(-1.0, 1.0),
        bump_angle: rng.range(-std::f64::consts::PI, std::f64::consts::PI),
        lose_receiver_at,
        cancel_at,
        no_receiver: rng.uniform() < 0.05,
        receiver_timeout: 5.0,
        pull_timeout: 3.0,
        faults: MessageFaults {
            drop: rng.range(0.0, 0.2),
            duplicate: rng.range(0.0, 0.2),
            delay: rng.range(0.0, 0.2),
            max_delay: rng.range(0.02, 0.3),
            shuffle: rng.uniform() < 0.5,
        },
        seed: i,
        ..Scenario::default()
    }
}

/// The hand-over task (with the release detector) over a lossy network, against every
/// kind of receiver: the fake robot accepts every command it sends, every goal ends with
/// one result, the object is never dropped nor released to someone not holding it, it
/// is handed over exactly when the result says so, and no joint or hand speed limit is
/// exceeded.
#[test]
fn handovers_over_a_lossy_network_keep_every_promise() {
    let seed = env_u64("HSR_PROPERTY_SEED", 2026);
    let n = env_u64("HSR_PROPERTY_HANDOVERS", 1_000);
    let (policy, dmp, task, _) = suite();
    let speed_far = task.executor.speed.speed_far;
    // HSR_PROPERTY_ONLY=i replays hand-over i alone
    let only = std::env::var("HSR_PROPERTY_ONLY")
        .ok()
        .and_then(|v| v.parse::<u64>().ok());
    let started = std::time::Instant::now();
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4) as u64;
    let tallies: Vec<BTreeMap<String, usize>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let (policy, dmp, task, only) = (&policy, &dmp, &task, only);
                s.spawn(move || {
                    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
                    for i in (w..n).step_by(threads as usize) {
                        if only.is_some_and(|o| o != i) {
                            continue;
                        }
                        let mut sc = random_scenario(seed, i);
                        if std::env::var_os("HSR_PROPERTY_NO_FAULTS").is_some() {
                            sc.faults = MessageFaults::default();
                        }
                        let fail = |what: String| -> ! {
                            panic!(
                                "hand-over {i}: {what}\n  {sc:?}\n  replay with HSR_PROPERTY_SEED={seed}"
                            )
                        };
                        let r = simulation::run(&sc, policy, dmp, task)
                            .unwrap_or_else(|e| fail(format!("{e}")));
                        let Some(result) = &r.result else {
                            fail(format!("no result after {} s", sc.max_time));
                        };
                        // A receiver who walks away while the gripper opens lets go of the
                        // object (the simulated person vanishes): theirs, not the robot's.
                        let let_go = sc.lose_receiver_at.is_some_and(|t| {
                            r.gripper_command.is_some_and(|g| {
                                let lost = simulation::GOAL_AT + t;
                                lost >= g - 0.05 && lost <= g + task.gripper_open_time + 0.1
                            })
                        });
                        if let_go {
                            if r.false_release {
                                fail("the gripper opened with nobody holding the object".into());
                            }
                            *outcomes.entry("(receiver left while the gripper opened)".into()).or_default() += 1;
                            continue;
                        }
                        let story = || {
                            r.log
                                .iter()
                                .map(|(t, l)| format!("    {t:6.2} s  {l}"))
                                .collect::<Vec<_>>()
                                .join("\n")
                        };
                        if r.false_release || r.object == ObjectState::Fell {
                            fail(format!(
                                "released to nobody (object {}): {result:?}\n{}",
                                r.object.name(),
                                story()
                            ));
                        }
                        let handed = result.outcome == ExecuteHandoverResult::HANDED_OVER;
                        if handed != (r.object == ObjectState::Taken) {
                            fail(format!(
                                "the result says {} but the object is {}",
                                ExecuteHandoverResult::outcome_name(result.outcome),
                                r.object.name()
                            ));
                        }
                        if handed && (sc.behaviour == Behaviour::NeverPulls || sc.no_receiver) {
                            fail("handed over to a receiver who never took it".into());
                        }
                        if result.reason.trim().is_empty() {
                            fail(format!("a result without a reason: {result:?}"));
                        }
                        if r.peak_joint_speed_ratio > 1.0 + 1e-6 {
                            fail(format!(
                                "a joint moved at {:.4}x its velocity limit",
                                r.peak_joint_speed_ratio
                            ));
                        }
                        if r.peak_hand_speed > speed_far * (1.0 + 1e-6) {
                            fail(format!(
                                "the hand moved at {:.4} m/s, over the {speed_far} m/s allowed anywhere",
                                r.peak_hand_speed
                            ));
                        }
                        let name = ExecuteHandoverResult::outcome_name(result.outcome);
                        let key = match result.outcome {
                            // the faults: say which
                            ExecuteHandoverResult::ABORTED | ExecuteHandoverResult::REFUSED => {
                                format!("{name} ({})", kind_of(&result.reason))
                            }
                            _ => name.to_string(),
                        };
                        if std::env::var("HSR_PROPERTY_SHOW").is_ok_and(|o| key.contains(&o)) {
                            println!("CASE {i} {key}\n  {sc:?}\n{}", story());
                        }
                        *outcomes.entry(key).or_default() += 1;
                    }
                    outcomes
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
    for t in tallies {
        for (k, v) in t {
            *outcomes.entry(k).or_default() += v;
        }
    }
    println!(
        "{n} hand-overs over a lossy network (seed {seed}) in {:.1} s: outcomes {outcomes:?}; 0 refused commands, 0 missing results, 0 false releases, 0 speed violations",
        started.elapsed().as_secs_f64()
    );
    if only.is_some() {
        return;
    }
    assert_eq!(
        outcomes.values().sum::<usize>() as u64,
        n,
        "every hand-over was tried"
    );
    assert!(
        outcomes.get("HANDED_OVER").copied().unwrap_or(0) * 3 >= n as usize,
        "too few hand-overs succeed under faults: {outcomes:?}"
    );
}
