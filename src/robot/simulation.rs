//! Whole hand-overs in simulation, without DDS: the hand-over [task](crate::handover::task)
//! commands the [fake HSR](super::fake_hsr) (controllers, joints, object, wrist sensor,
//! simulated receiver) at 100 Hz, the policy plans for the task as the `handover_policy`
//! node does, and perception is exact. Used to measure the release detector over many
//! hand-overs (`handover simulate`) and to test every outcome quickly.

use nalgebra::{Vector2, Vector3};

use hsr_handover_msgs::{
    builtin_interfaces::Time,
    hsr_handover_msgs::{
        ExecuteHandoverGoal, ExecuteHandoverResult, HandoverPlan, ReceiverContext,
    },
    std_msgs::Header,
};

use super::{
    controller::Waypoint,
    fake_hsr::{FakeHsr, FakeHsrError, FakeHsrSettings, ARM, BASE, GRIPPER},
    object::ObjectState,
    receiver::Behaviour,
};
use crate::{
    handover::task::{Command, Controller, Event, HandoverTask, TaskConfig},
    motion::kinematics::{base_pose, ARM_JOINTS, DEFAULT_URDF},
    motion::poses::NamedPose,
    perception::posture::Posture,
    policy::{
        context::HandoverContext,
        meet_hand::{meet, Hand, MeetHand},
        upper_level::LinearPolicy,
    },
    rng::Rng,
    skill::dmp::PositionDmp,
};

/// One simulated hand-over.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The arm's start pose ([`ARM_JOINTS`](crate::motion::kinematics::ARM_JOINTS) order).
    pub start_arm: [f64; 5],
    pub posture: Posture,
    /// The receiver's position in the world (`odom`, the robot starts at the origin).
    pub receiver: Vector2<f64>,
    pub behaviour: Behaviour,
    pub fragility: f64,
    pub counter: bool,
    /// The object's true mass (kg) and the one the goal tells the robot (0 = its default).
    pub object_mass: f64,
    pub goal_mass: f64,
    /// Wrist sensor noise per axis (N).
    pub noise: f64,
    /// The receiver's pull: force (N), lift (vertical over horizontal), sideways turn (rad).
    pub pull_force: f64,
    pub pull_lift: f64,
    pub pull_sideways: f64,
    /// Direction of a bump (rad about the vertical from toward the robot).
    pub bump_angle: f64,
    /// The receiver disappears from perception at this time (s after the goal).
    pub lose_receiver_at: Option<f64>,
    /// The goal is canceled at this time (s after the goal).
    pub cancel_at: Option<f64>,
    /// Nobody is there at all.
    pub no_receiver: bool,
    pub seed: u64,
    /// Goal timeouts (0 = the task's defaults).
    pub receiver_timeout: f64,
    pub pull_timeout: f64,
    /// Give up after this much simulated time (s).
    pub max_time: f64,
    /// Lost, duplicated, late and reordered measurements and plans.
    pub faults: MessageFaults,
    /// The exploration draw the policy adds to its mean (its outputs order; empty: the
    /// mean), as the `handover_policy` node's `exploration` makes it.
    pub exploration: Vec<f64>,
    /// Where the receiver likes to take the object ([`population`](super::population)).
    pub preference: Option<super::population::Preference>,
    /// `(at, back)`: the task's clock (and the stamps it receives) jumps back by `back` s at
    /// `at` s after the goal, as `/clock` does when a bag is played again (a negative `back`
    /// jumps ahead); the fake robot's controllers keep real time (commands' start times are
    /// translated).
    pub clock_jump: Option<(f64, f64)>,
    /// The furniture around (`odom`): the base laser scans it at 20 Hz, the base must not
    /// touch it.
    pub world: super::world::World,
    /// The base laser goes silent at this time (s after the goal).
    pub laser_stops_at: Option<f64>,
    /// The receiver holds out their hand here (`odom`) from the start, perceived as
    /// reaching out: the policy's plan meets it (`policy::meet_hand`).
    pub hand: Option<Vector3<f64>>,
}

/// What a lossy, duplicating, reordering network does to the messages the task receives
/// (joint states, odometry, wrist wrench, receiver contexts and plans). All zero: every
/// message arrives once, in order, at once.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MessageFaults {
    /// Probability that a message is lost.
    pub drop: f64,
    /// Probability that a message arrives twice.
    pub duplicate: f64,
    /// Probability that a message arrives late, after newer ones, by up to `max_delay`.
    pub delay: f64,
    /// (s)
    pub max_delay: f64,
    /// Deliver each step's messages in a random order.
    pub shuffle: bool,
}

impl MessageFaults {
    fn any(&self) -> bool {
        self.drop > 0.0 || self.duplicate > 0.0 || self.delay > 0.0 || self.shuffle
    }
}

/// A measurement or perception message in flight: an event the task takes as it is, or a
/// plan (which the event borrows).
#[derive(Debug, Clone)]
enum Message {
    Event(Event<'static>),
    Plan(Box<HandoverPlan>),
}

/// The network between the world and the task.
struct Network {
    faults: MessageFaults,
    rng: Rng,
    late: Vec<(f64, Message)>,
}

impl Network {
    /// The messages that arrive at `now`: late ones now due, then `sent` after the faults.
    fn deliver(&mut self, now: f64, mut sent: Vec<Message>) -> Vec<Message> {
        if !self.faults.any() {
            return sent;
        }
        let mut out = Vec::new();
        let mut k = 0;
        while k < self.late.len() {
            if self.late[k].0 <= now {
                out.push(self.late.remove(k).1);
            } else {
                k += 1;
            }
        }
        if self.faults.shuffle {
            for i in (1..sent.len()).rev() {
                let j = (self.rng.next_u64() % (i as u64 + 1)) as usize;
                sent.swap(i, j);
            }
        }
        let f = self.faults;
        for m in sent {
            if self.rng.uniform() < f.drop {
                continue;
            }
            if self.rng.uniform() < f.delay {
                let due = now + self.rng.range(0.0, f.max_delay);
                self.late.push((due, m));
                continue;
            }
            if self.rng.uniform() < f.duplicate {
                out.push(m.clone());
            }
            out.push(m);
        }
        out
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            start_arm: NamedPose::Carry.arm(),
            posture: Posture::Standing,
            receiver: Vector2::new(1.0, 0.078),
            behaviour: Behaviour::Takes,
            fragility: 0.0,
            counter: false,
            object_mass: 0.3,
            goal_mass: 0.0,
            noise: 0.5,
            pull_force: 5.0,
            pull_lift: 0.5,
            pull_sideways: 0.0,
            bump_angle: 0.0,
            lose_receiver_at: None,
            cancel_at: None,
            no_receiver: false,
            seed: 1,
            receiver_timeout: 0.0,
            pull_timeout: 0.0,
            max_time: 60.0,
            faults: MessageFaults::default(),
            exploration: Vec::new(),
            preference: None,
            clock_jump: None,
            world: Default::default(),
            laser_stops_at: None,
            hand: None,
        }
    }
}

/// What happened.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub result: Option<ExecuteHandoverResult>,
    /// Where the object ended.
    pub object: ObjectState,
    /// When the receiver began to pull and when the gripper was commanded open (s).
    pub pull_onset: Option<f64>,
    pub gripper_command: Option<f64>,
    /// The gripper was commanded open while the receiver did not hold the object.
    pub false_release: bool,
    /// The peak hand speed (m/s) and the largest joint speed over its limit (ratio).
    pub peak_hand_speed: f64,
    pub peak_joint_speed_ratio: f64,
    /// Simulated time at the end (s).
    pub duration: f64,
    /// What the task logged and what the object did, with the simulated time (s): the
    /// story of a failed case.
    pub log: Vec<(f64, String)>,
    /// The goal's episode, as the executor publishes it.
    pub episode: Option<hsr_handover_msgs::hsr_handover_msgs::HandoverEpisode>,
    /// The least distance between the base's footprint and the furniture it could touch
    /// (m; infinite in an empty world), and the first contact (time, obstacle).
    pub min_base_clearance: f64,
    pub base_contact: Option<(f64, String)>,
    /// The least gap between the arm and the furniture or the robot itself (m, what), and
    /// the first contact (time, what).
    pub min_arm_clearance: (f64, String),
    pub arm_contact: Option<(f64, String)>,
    /// Where the object was (`odom`) when the receiver began to pull.
    pub object_at_pull: Option<Vector3<f64>>,
}

impl Report {
    /// From the pull's onset to the gripper command (s).
    pub fn detection_delay(&self) -> Option<f64> {
        Some(self.gripper_command? - self.pull_onset?)
    }
    pub fn outcome(&self) -> Option<u8> {
        self.result.as_ref().map(|r| r.outcome)
    }
}

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    #[error(transparent)]
    World(#[from] FakeHsrError),
    #[error("a command the fake robot refused: {0}")]
    Refused(String),
}

/// The world's settings for a scenario.
pub fn world_settings(s: &Scenario) -> FakeHsrSettings {
    let mut w = FakeHsrSettings::default();
    for (name, v) in ARM_JOINTS.iter().zip(s.start_arm) {
        w.initial_pose.insert(name.to_string(), v);
    }
    w.object.mass = s.object_mass;
    w.receiver.behaviour = s.behaviour;
    w.receiver.pull_force = s.pull_force;
    w.receiver.pull_lift = s.pull_lift;
    w.receiver.pull_sideways = s.pull_sideways;
    w.receiver.bump_angle = s.bump_angle;
    w.receiver.preference = s.preference;
    w.wrist.noise = s.noise;
    w.seed = s.seed;
    w
}

/// When the goal is sent (simulated s): after the wrist sensor has settled.
pub const GOAL_AT: f64 = 0.5;

/// Runs one hand-over: the goal is sent at [`GOAL_AT`].
pub fn run(
    scenario: &Scenario,
    policy: &LinearPolicy,
    dmp: &PositionDmp,
    cfg: &TaskConfig,
) -> Result<Report, SimulationError> {
    let mut world = FakeHsr::new(DEFAULT_URDF, &world_settings(scenario))?;
    let receiver_world = Vector3::new(scenario.receiver.x, scenario.receiver.y, 0.9);
    if !scenario.no_receiver {
        world.receiver.set_position(Some(receiver_world));
    }
    let mut task = HandoverTask::new(cfg.clone(), Some(world.kin.clone()));
    let mut room = scenario.world.clone();
    let dt = 0.01;
    let goal_at = GOAL_AT;
    let mut now = 0.0;
    let mut report = Report {
        result: None,
        object: world.object.state(),
        pull_onset: None,
        object_at_pull: None,
        gripper_command: None,
        false_release: false,
        peak_hand_speed: 0.0,
        peak_joint_speed_ratio: 0.0,
        duration: 0.0,
        log: Vec::new(),
        episode: None,
        min_base_clearance: f64::INFINITY,
        base_contact: None,
        min_arm_clearance: (f64::INFINITY, String::new()),
        arm_contact: None,
    };
    let mut task_active: Option<(String, f64, bool)> = None;
    let mut planned_posture: Option<Posture> = None;
    let mut goal_sent = false;
    let mut cancel_sent = false;
    let mut last_hand = world.hand();
    let mut step: u64 = 0;
    let mut network = Network {
        faults: scenario.faults,
        rng: Rng::new(scenario.seed ^ 0x4E_7707),
        late: Vec::new(),
    };
    // the task's clock is `now - offset`
    let mut offset = 0.0;
    while now < scenario.max_time {
        now += dt;
        step += 1;
        world.step(now, dt);
        if let Some((at, back)) = scenario.clock_jump {
            if offset == 0.0 && now - goal_at >= at {
                offset = back;
            }
        }
        let clock = now - offset;
        // measurements
        let q = world.whole_body();
        let hand = world.hand();
        report.peak_hand_speed = report.peak_hand_speed.max((hand - last_hand).norm() / dt);
        last_hand = hand;
        for i in [ARM, BASE] {
            let c = &world.controllers[i];
            for (v, l) in c.joints.velocities().iter().zip(c.follower.limits()) {
                report.peak_joint_speed_ratio =
                    report.peak_joint_speed_ratio.max(v.abs() / l.velocity);
            }
        }
        let mut commands = Vec::new();
        let arm = [q[3], q[4], q[5], q[6], q[7]];
        let mut sent = vec![
            Message::Event(Event::JointState {
                arm,
                gripper: Some(world.gripper()),
                stamp: Some(clock),
            }),
            Message::Event(Event::Odometry([q[0], q[1], q[2]])),
            Message::Event(Event::Wrench {
                force: world.wrench(),
                stamp: Some(clock),
            }),
        ];
        let since_goal = now - goal_at;
        let radius = crate::motion::base_clearance::HSR_FOOTPRINT_RADIUS;
        room.base_at([q[0], q[1]]);
        if let Some((_, d)) = room.base_clearance([q[0], q[1]], radius) {
            report.min_base_clearance = report.min_base_clearance.min(d);
        }
        if report.base_contact.is_none() {
            if let Some((name, depth)) = room.base_contact([q[0], q[1]], radius) {
                report.base_contact = Some((since_goal, name.to_string()));
                report.log.push((
                    since_goal,
                    format!(
                        "CONTACT: the base touches {name} ({:.0} mm deep)",
                        depth * 1e3
                    ),
                ));
            }
        }
        let (gap, part, with) = room.arm_clearance(&world.kin, &q);
        if gap < report.min_arm_clearance.0 {
            report.min_arm_clearance = (gap, format!("the {part} to {with}"));
        }
        if report.arm_contact.is_none() {
            if let Some((what, depth)) = room.arm_contact(&world.kin, &q) {
                report.log.push((
                    since_goal,
                    format!("CONTACT: {what} ({:.0} mm deep)", depth * 1e3),
                ));
                report.arm_contact = Some((since_goal, what));
            }
        }
        let perceive = step.is_multiple_of(5);
        if perceive {
            // the base laser at 20 Hz
            let scan = room.laser_scan(
                [q[0], q[1], q[2]],
                Time::from_secs_f64(clock.max(0.0)),
                0.05,
            );
            let silent = scenario.laser_stops_at.is_some_and(|t| since_goal >= t);
            if let (Ok(scan), false) = (
                crate::perception::laser::Scan::read(&scan, Some(721)),
                silent,
            ) {
                sent.push(Message::Event(Event::Scan(scan)));
            }
            // perception at 20 Hz: the receiver in base_footprint
            let lost =
                scenario.no_receiver || scenario.lose_receiver_at.is_some_and(|t| since_goal >= t);
            if lost {
                // they walked away
                world.receiver.set_position(None);
            }
            let base = base_pose(&[q[0], q[1], q[2]]);
            let rel = base.inverse_transform_point(&receiver_world.into()).coords;
            let (posture, position) = if lost {
                (Posture::Unknown, None)
            } else {
                (scenario.posture, Some(rel))
            };
            sent.push(Message::Event(Event::Context { posture, position }));
            // the policy: a plan for the active task when the receiver is known and new
            if let Some((id, fragility, counter)) = task_active.clone() {
                if posture != Posture::Unknown && planned_posture != Some(posture) {
                    let ctx = HandoverContext {
                        posture,
                        receiver: Vector2::new(rel.x, rel.y),
                        fragility,
                        counter,
                        body: Default::default(),
                    };
                    let hand = scenario.hand.map(|h| Hand {
                        position: base.inverse_transform_point(&h.into()).coords,
                        reaching_out: true,
                    });
                    let planned = policy
                        .plan_explored(dmp, &ctx, &scenario.exploration)
                        .and_then(|p| {
                            Ok(meet(&p, dmp, hand.as_ref(), &MeetHand::default())?
                                .map_or(p, |m| m.plan))
                        });
                    if let Ok(planned) = planned {
                        let context = ReceiverContext {
                            header: Header::new("base_footprint", Time::default()),
                            posture: posture.to_msg(),
                            confidence: 1.0,
                            receiver_position: hsr_handover_msgs::geometry_msgs::Point {
                                x: rel.x,
                                y: rel.y,
                                z: rel.z,
                            },
                            fragility,
                            counter_present: counter,
                            ..Default::default()
                        };
                        let mut msg = planned.to_msg(
                            policy,
                            context,
                            Header::new("base_footprint", Time::from_secs_f64(clock)),
                        );
                        msg.task_id = id;
                        planned_posture = Some(posture);
                        sent.push(Message::Plan(Box::new(msg)));
                    }
                }
            }
        }
        for m in network.deliver(now, sent) {
            commands.extend(match m {
                Message::Event(e) => task.handle(clock, e),
                Message::Plan(msg) => task.handle(clock, Event::Plan(&msg)),
            });
        }
        if perceive {
            if !goal_sent && now >= goal_at {
                goal_sent = true;
                commands.extend(task.handle(
                    clock,
                    Event::Goal {
                        id: format!("sim-{}", scenario.seed),
                        goal: ExecuteHandoverGoal {
                            fragility: scenario.fragility,
                            counter_present: scenario.counter,
                            object_mass: scenario.goal_mass,
                            receiver_timeout: scenario.receiver_timeout,
                            pull_timeout: scenario.pull_timeout,
                        },
                    },
                ));
            }
            if !cancel_sent && scenario.cancel_at.is_some_and(|t| since_goal >= t) {
                cancel_sent = true;
                commands.extend(task.handle(
                    clock,
                    Event::Cancel {
                        id: String::new(),
                        reason: "simulated operator".into(),
                    },
                ));
            }
            commands.extend(task.handle(clock, Event::Tick));
        }
        for c in commands {
            match c {
                Command::Trajectory {
                    controller,
                    start,
                    points,
                    ..
                } => {
                    let i = match controller {
                        Controller::Arm => ARM,
                        Controller::Base => BASE,
                        Controller::Gripper => GRIPPER,
                    };
                    if controller == Controller::Gripper && report.gripper_command.is_none() {
                        report.gripper_command = Some(now);
                        report.false_release = world.object.state() != ObjectState::HeldByBoth;
                    }
                    let names: Vec<String> =
                        controller.joints().iter().map(|s| s.to_string()).collect();
                    let wps = points
                        .into_iter()
                        .map(|(t, p, v)| Waypoint {
                            t,
                            positions: p,
                            velocities: v,
                            accelerations: vec![],
                        })
                        .collect();
                    let traj = world
                        .validate(i, &names, wps, Some(start.map_or(now, |s| s + offset)))
                        .map_err(|e| {
                            SimulationError::Refused(format!("{}: {e}", controller.name()))
                        })?;
                    world.accept(i, traj, now);
                }
                Command::Task {
                    active,
                    id,
                    fragility,
                    counter_present,
                } => {
                    task_active = active.then_some((id, fragility, counter_present));
                    planned_posture = None;
                }
                Command::Result { result, .. } => {
                    report.result = Some(result);
                }
                Command::Log(_, text) => report.log.push((now, text)),
                Command::Episode(e) => report.episode = Some(*e),
                _ => {}
            }
        }
        if report.pull_onset.is_none() {
            report.pull_onset = world.receiver.pull_onset();
            if let Some(t) = report.pull_onset {
                report.object_at_pull = Some(world.hand());
                report.log.push((t, "(the receiver starts to pull)".into()));
            }
        }
        if report.object != world.object.state() {
            report.object = world.object.state();
            report
                .log
                .push((now, format!("(the object is {})", report.object.name())));
        }
        if report.result.is_some() {
            break;
        }
    }
    report.object = world.object.state();
    report.duration = now;
    Ok(report)
}

/// Statistics over many simulated hand-overs of one kind (`handover simulate` prints them).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Batch {
    pub label: String,
    pub runs: usize,
    /// How the goals ended, by result (`HANDED_OVER`, `NOT_TAKEN`, …): what the robot said.
    pub results: std::collections::BTreeMap<String, usize>,
    /// Where the object ended: what happened. A result may say `HANDED_OVER` for an object
    /// that fell (the task sees the wrist unloaded after the gripper opened; the original
    /// detector opens it on a bump), so the two are counted apart.
    pub object: ObjectCount,
    /// The gripper opened while nobody held the object.
    pub false_releases: usize,
    /// From the receiver's pull to the gripper command (ms), over the hand-overs with both.
    pub pull_to_release_ms: Option<Quantiles>,
}

/// Where the objects of a batch ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ObjectCount {
    /// With the receiver.
    pub taken: usize,
    /// On the floor.
    pub fell: usize,
    /// Still in the gripper (or held by both when the run ended).
    pub kept: usize,
    /// Results that said HANDED_OVER while the object fell.
    pub handed_over_but_fell: usize,
}

/// Median, 95th percentile and maximum, rounded to 0.1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Quantiles {
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Quantiles {
    /// Of `v` (sorted here); `None` when empty.
    pub fn of(mut v: Vec<f64>) -> Option<Quantiles> {
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        let r = |x: f64| (x * 10.0).round() / 10.0;
        Some(Quantiles {
            median: r(q(0.5)),
            p95: r(q(0.95)),
            max: r(v[v.len() - 1]),
        })
    }
}

/// Runs `n` scenarios from `make(seed)` and summarises them.
pub fn batch(
    label: &str,
    n: usize,
    make: impl Fn(u64) -> Scenario,
    policy: &LinearPolicy,
    dmp: &PositionDmp,
    cfg: &TaskConfig,
) -> Result<Batch, SimulationError> {
    let mut delays = Vec::new();
    let mut out = Batch {
        label: label.to_string(),
        runs: n,
        results: Default::default(),
        object: ObjectCount::default(),
        false_releases: 0,
        pull_to_release_ms: None,
    };
    for seed in 0..n as u64 {
        let r = run(&make(seed), policy, dmp, cfg)?;
        let name = r
            .outcome()
            .map_or("none", ExecuteHandoverResult::outcome_name)
            .to_string();
        *out.results.entry(name).or_default() += 1;
        let o = &mut out.object;
        match r.object {
            ObjectState::Taken => o.taken += 1,
            ObjectState::Fell => {
                o.fell += 1;
                o.handed_over_but_fell +=
                    usize::from(r.outcome() == Some(ExecuteHandoverResult::HANDED_OVER));
            }
            _ => o.kept += 1,
        }
        out.false_releases += usize::from(r.false_release);
        if let Some(d) = r.detection_delay() {
            delays.push(d * 1e3);
        }
    }
    out.pull_to_release_ms = Quantiles::of(delays);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::handover::task::CommandMode;
    use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult as R;

    fn setup() -> (LinearPolicy, PositionDmp, TaskConfig) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let policy = LinearPolicy::load(&root.join("params/models/handover_policy.yaml")).unwrap();
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(&policy.dmp_path)
            .unwrap()
            .0
            .position()
            .clone();
        (policy, dmp, TaskConfig::default())
    }

    #[test]
    fn a_standing_receiver_takes_the_object() {
        let (p, d, c) = setup();
        let r = run(&Scenario::default(), &p, &d, &c).unwrap();
        assert_eq!(r.outcome(), Some(R::HANDED_OVER), "{r:?}");
        assert_eq!(r.object, ObjectState::Taken);
        assert!(!r.false_release);
        let delay = r.detection_delay().unwrap();
        assert!((0.0..0.2).contains(&delay), "{delay}");
        assert!(r.peak_joint_speed_ratio <= 1.0 + 1e-9, "{r:?}");
    }

    /// Issue 27: a receiver already holding out their hand gets the object there (at most
    /// 5 cm from the hand when they take it). A hand nearer the robot than the policy's
    /// point is met no later than the point would have been; one farther away later, by at
    /// most the extra way at the speed allowed near the person (0.1 m/s within 0.5 m of
    /// them, `ExecutorConfig`'s separation zones). Hands at arm's length in front of
    /// standing and seated receivers, at chest and elbow height, to either side.
    #[test]
    fn a_receiver_reaching_out_gets_the_object_at_their_hand() {
        let (p, d, c) = setup();
        let cases = [
            // held out far (0.58-0.65 m): nearer the robot than the policy's point
            (Posture::Standing, [1.2, 0.078], [0.55, 0.078, 1.05]),
            (Posture::Standing, [1.2, -0.05], [0.62, -0.12, 0.95]),
            (Posture::Sitting, [1.2, 0.078], [0.6, 0.0, 0.75]),
            // held out less far than the policy presents
            (Posture::Standing, [1.0, 0.078], [0.65, 0.078, 1.05]),
            (Posture::Standing, [1.0, 0.078], [0.6, 0.2, 0.9]),
            (Posture::Sitting, [1.1, 0.15], [0.75, 0.2, 0.85]),
        ];
        for (posture, receiver, hand) in cases {
            let base = Scenario {
                posture,
                receiver: Vector2::from(receiver),
                ..Scenario::default()
            };
            let policy_point = run(&base, &p, &d, &c).unwrap();
            let hand = Vector3::from(hand);
            let met = run(
                &Scenario {
                    hand: Some(hand),
                    ..base.clone()
                },
                &p,
                &d,
                &c,
            )
            .unwrap();
            let what = format!("{posture} at {receiver:?}, hand at {hand:?}");
            assert_eq!(met.outcome(), Some(R::HANDED_OVER), "{what}: {met:?}");
            let gap = (met.object_at_pull.unwrap() - hand).norm();
            assert!(gap <= 0.05, "{what}: the object {gap:.3} m from the hand");
            let (r_met, r_policy) = (
                met.result.as_ref().unwrap(),
                policy_point.result.as_ref().unwrap(),
            );
            let (t_met, t_policy) = (r_met.approach_time, r_policy.approach_time);
            // how much farther from the robot's start the hand is than the policy's point
            let point = |r: &ExecuteHandoverResult| {
                Vector2::new(r.handover_point.x, r.handover_point.y).norm()
            };
            let farther = (point(r_met) - point(r_policy)).max(0.0);
            println!(
                "{what}: object {:.1} cm from the hand; approach {t_met:.2} s (policy's point {t_policy:.2} s, the hand {:+.2} m farther)",
                gap * 100.0, point(r_met) - point(r_policy)
            );
            assert!(
                t_met <= t_policy + farther / 0.1,
                "{what}: {t_met:.2} s > {t_policy:.2} s + {farther:.2} m at 0.1 m/s"
            );
            if farther == 0.0 {
                assert!(t_met <= t_policy, "{what}: {t_met:.2} s > {t_policy:.2} s");
            }
            assert!(met.peak_joint_speed_ratio <= 1.0 + 1e-9, "{what}");
            assert!(met.peak_hand_speed <= 0.35 + 1e-3, "{what}");
        }
    }

    /// From hsrb_interface's `go` and `neutral` as from the carry pose: every posture is
    /// handed over, the arm reconfiguring first where the DMP's path cannot be followed
    /// from the start; the wrist turning the object (1.2 kg where the robot is told 0.3) is
    /// no pull, and a grab during the approach still is.
    #[test]
    fn every_posture_is_handed_over_from_every_named_start_pose() {
        let (p, d, c) = setup();
        for start in NamedPose::ALL {
            for posture in Posture::KNOWN {
                for (mass, behaviour) in [
                    (0.3, Behaviour::Takes),
                    (1.2, Behaviour::Takes),
                    (0.3, Behaviour::GrabsEarly),
                ] {
                    let s = Scenario {
                        start_arm: start.arm(),
                        posture,
                        object_mass: mass,
                        behaviour,
                        ..Default::default()
                    };
                    let r = run(&s, &p, &d, &c).unwrap();
                    let what = format!("{start} {posture:?} {mass} kg {behaviour:?}");
                    assert_eq!(r.outcome(), Some(R::HANDED_OVER), "{what}: {r:?}");
                    assert_eq!(r.object, ObjectState::Taken, "{what}");
                    assert!(!r.false_release, "{what}: {r:?}");
                    assert!(r.peak_joint_speed_ratio <= 1.0 + 1e-9, "{what}: {r:?}");
                    assert!(r.peak_hand_speed <= 0.35 + 1e-3, "{what}: {r:?}");
                }
            }
        }
    }

    /// In stream mode the plan goes on while the object is presented (its last
    /// centimetres, the redundant joints settling): the rolling horizon keeps streaming it to
    /// the end. (Before, streaming stopped at presenting and the plan's command ran on
    /// without the arm: a tracking error after the horizon, ABORTED instead of NOT_TAKEN.)
    #[test]
    fn a_presented_object_waits_for_the_pull_in_stream_mode() {
        let (p, d, c) = setup();
        let c = TaskConfig {
            mode: CommandMode::Stream,
            ..c
        };
        // (found by the lossy-network property test, seed 2026, case 42: the plan's tail
        // turns the wrist roll on after the hand is within the goal tolerance)
        let s = Scenario {
            receiver: Vector2::new(1.2, 0.04),
            fragility: 0.4,
            counter: true,
            behaviour: Behaviour::NeverPulls,
            pull_timeout: 3.0,
            ..Default::default()
        };
        let r = run(&s, &p, &d, &c).unwrap();
        assert_eq!(r.outcome(), Some(R::NOT_TAKEN), "{:?}", r.log);
    }

    #[test]
    fn a_receiver_out_of_reach_is_waited_for_then_reported() {
        let (p, d, c) = setup();
        let s = Scenario {
            receiver: Vector2::new(2.4, 0.0),
            receiver_timeout: 2.0,
            ..Default::default()
        };
        let r = run(&s, &p, &d, &c).unwrap();
        let result = r.result.as_ref().expect("a result");
        assert_eq!(result.outcome, R::NO_RECEIVER, "{r:?}");
        assert!(result.reason.contains("out of reach"), "{}", result.reason);
        assert!(r.duration >= 2.0, "waited for the receiver: {r:?}");
        assert_eq!(r.gripper_command, None);
        assert!(r.peak_hand_speed < 1e-6, "nothing moved: {r:?}");
        assert_eq!(r.object, ObjectState::InGripper);
    }

    /// `/clock` jumps back 5 s (a bag played again), or ahead 5 s, 1.5 s into the approach:
    /// the task stops the arm smoothly where it is and ends ABORTED with the reason; nothing
    /// over a joint's speed or the hand speed limit, the robot refuses nothing, the object
    /// is kept. (Before: after a jump back, joint states from the new clock looked older
    /// than the last one and were skipped, while the motion's timeline pointed seconds back
    /// along the path; after a jump ahead, the trajectories' start times were 5 s in the
    /// past and the controller raced along the path at 0.376 m/s.)
    #[test]
    fn a_clock_jumping_stops_the_arm_smoothly() {
        let (p, d, c) = setup();
        for (mode, back, says) in [
            (CommandMode::Trajectory, 5.0, "clock jumped back 4.99 s"),
            (CommandMode::Stream, 5.0, "clock jumped back 4.99 s"),
            (CommandMode::Trajectory, -5.0, "clock jumped ahead 5.01 s"),
            (CommandMode::Stream, -5.0, "clock jumped ahead 5.01 s"),
        ] {
            let c = TaskConfig { mode, ..c.clone() };
            let s = Scenario {
                clock_jump: Some((1.5, back)),
                ..Default::default()
            };
            let r = run(&s, &p, &d, &c).unwrap();
            let result = r.result.as_ref().expect("a result");
            assert_eq!(result.outcome, R::ABORTED, "{mode:?} {back}: {r:?}");
            assert!(result.reason.contains(says), "{}", result.reason);
            assert!(
                r.peak_joint_speed_ratio <= 1.0 + 1e-9,
                "{mode:?} {back}: {r:?}"
            );
            // the far speed limit (0.35 m/s) holds, the stop included
            assert!(r.peak_hand_speed <= 0.35 + 1e-3, "{mode:?} {back}: {r:?}");
            assert!(r.object.in_gripper(), "{mode:?} {back}: {r:?}");
            assert_eq!(r.gripper_command, None);
        }
    }

    #[test]
    fn every_outcome() {
        let (p, d, c) = setup();
        let cases = [
            (
                Scenario {
                    no_receiver: true,
                    receiver_timeout: 2.0,
                    ..Default::default()
                },
                R::NO_RECEIVER,
                ObjectState::InGripper,
            ),
            (
                Scenario {
                    lose_receiver_at: Some(1.0),
                    ..Default::default()
                },
                R::RECEIVER_LOST,
                ObjectState::InGripper,
            ),
            (
                Scenario {
                    behaviour: Behaviour::NeverPulls,
                    pull_timeout: 2.0,
                    ..Default::default()
                },
                R::NOT_TAKEN,
                ObjectState::InGripper,
            ),
            (
                Scenario {
                    cancel_at: Some(1.0),
                    ..Default::default()
                },
                R::CANCELED,
                ObjectState::InGripper,
            ),
            (
                Scenario {
                    behaviour: Behaviour::GrabsEarly,
                    ..Default::default()
                },
                R::HANDED_OVER,
                ObjectState::Taken,
            ),
            (
                Scenario {
                    behaviour: Behaviour::Bumps,
                    ..Default::default()
                },
                R::HANDED_OVER,
                ObjectState::Taken,
            ),
            (
                Scenario {
                    object_mass: 1.2,
                    ..Default::default()
                },
                R::HANDED_OVER,
                ObjectState::Taken,
            ),
        ];
        for (s, want, object) in cases {
            let r = run(&s, &p, &d, &c).unwrap();
            assert_eq!(r.outcome(), Some(want), "{s:?}: {r:?}");
            // kept: still in the gripper (a receiver may still hold on to it)
            let kept = object == ObjectState::InGripper && r.object.in_gripper();
            assert!(kept || r.object == object, "{s:?}: {r:?}");
            assert!(!r.false_release, "{s:?}: {r:?}");
        }
    }
}
