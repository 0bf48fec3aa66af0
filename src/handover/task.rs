//! The hand-over as one pure state machine: events in (time, joint states, odometry,
//! receiver context, wrist force, plans, the goal and its cancel), commands out (arm, base
//! and gripper trajectories, the task for the policy, feedback, status, the result). The
//! `dmp_executor` node is a thin adapter over it; tests and the simulator drive it
//! directly, with any clock.
//!
//! # Phases of a goal
//!
//! 1. **Waiting for a receiver**: the goal is accepted (the gripper must hold something,
//!    the joint states must be fresh), the task goes to the policy, the release detector
//!    learns the wrist force at rest. The policy plans only for a known receiver; no plan
//!    within `receiver_timeout` → `NO_RECEIVER`. A plan out of reach (workspace, IK) is reported
//!    (status FAILED with the reason) and the goal keeps waiting for the receiver to come
//!    closer; any other refused plan → `REFUSED`.
//! 2. **Approaching**: the plan runs (fast far from the receiver, slow near them). A new
//!    plan for the same task replaces it from the running command. A lost receiver
//!    (posture unknown or context older than `context_timeout`) → a smooth stop and the
//!    retreat (`RECEIVER_LOST`); a pull already now (an early grab) → stop and release.
//! 3. **Presenting**: the hand is within `goal_tolerance` of the hand-over point; the robot
//!    holds still and waits `pull_timeout` for the pull (then `NOT_TAKEN`, retreat). A new
//!    plan (the receiver moved) sends it approaching again.
//! 4. **Releasing**: the detector fired: the gripper opens (`gripper_open`, the URDF's upper
//!    limit of `hand_motor_joint`), the arm holds; the object has left when the wrist no
//!    longer carries its weight.
//! 5. **Retracting**: a joint-space move to the carry pose with the base back where the
//!    goal started, through the same limiters (slow while still near the receiver); then
//!    the result: `HANDED_OVER`, or the outcome that sent it back.
//!
//! A cancel stops smoothly, keeps the object and retreats (`CANCELED`). A second goal while
//! one runs is rejected (the adapter answers the goal request with "rejected"). Stale joint
//! states stop the robot where it is (`ABORTED`, no retreat: the robot's state is unknown);
//! stale wrist force, stale odometry while the base moves, a tracking error or a failed
//! controller stop it and retreat (`ABORTED`). Every stop is one point at rest reached at
//! constant deceleration in `stop_time`, which any joint_trajectory_controller accepts.
//!
//! Without a goal nothing moves toward people; `auto_start` makes the machine start a goal
//! of its own whenever it is idle (the suite's old automatic behaviour).

use nalgebra::Vector3;

use hsr_handover_msgs::hsr_handover_msgs::{
    ExecuteHandoverFeedback as Feedback, ExecuteHandoverGoal as Goal,
    ExecuteHandoverResult as Outcome, ExecutionStatus, HandoverPlan,
};

pub use super::config::{CommandMode, DetectorKind, TaskConfig};
pub use super::events::{Command, Controller, Event, Level, Phase, Point, GRIPPER_JOINT};
use super::{
    episode,
    payload::SensorMotion,
    release::{Detection, ReleaseDetector},
};
use crate::{
    motion::{
        base_clearance::{self, Obstacles},
        collision,
        executor::{self, horizon, JointPlan, MotionStart},
        kinematics::{
            base_of, base_pose, whole_body, HsrKinematics, WholeBody, ARM_JOINTS, BASE_JOINTS,
        },
        limiters::SeparationZone,
    },
    perception::posture::Posture,
    skill::dmp::PositionDmp,
};

mod base_watch;
mod plan_intake;
mod retreat;

/// The reason a goal or plan is refused with before the first joint state has arrived
/// (a client that gets it may simply ask again once the robot's state is flowing).
pub const NO_JOINT_STATE: &str = "no joint state received yet";

/// A motion being executed.
#[derive(Debug, Clone)]
struct Motion {
    plan: JointPlan,
    /// Absolute start time.
    started: f64,
    /// Streaming: the plan's last point has been sent.
    sent_all: bool,
    /// The plan's stamp (for the status).
    plan_stamp: hsr_handover_msgs::builtin_interfaces::Time,
}

/// The goal being worked on.
#[derive(Debug, Clone)]
struct Active {
    id: String,
    phase: Phase,
    accepted: f64,
    receiver_timeout: f64,
    pull_timeout: f64,
    /// Where the goal started (the base returns there).
    start_q: WholeBody,
    posture: Posture,
    /// The first plan's arrival, arrival at the hand-over point.
    first_plan: Option<f64>,
    arrived: Option<f64>,
    handover_point: Option<Vector3<f64>>,
    zone: Option<SeparationZone>,
    /// The outcome the retreat ends with, and its reason.
    ending: Option<(u8, String)>,
    /// Releasing: the detector's onset estimate, when the gripper was commanded, when the
    /// weight was first gone.
    release_onset: Option<f64>,
    gripper_commanded: Option<f64>,
    unloaded_since: Option<f64>,
    presenting_since: Option<f64>,
    /// Waiting: why the last plan was out of reach (the receiver may still come closer).
    out_of_reach: Option<String>,
    /// What its episode records beyond the result.
    notes: episode::Notes,
    /// The latest plan for it and the base pose it was made from (re-planned from a stop
    /// for an obstacle, its points kept where they are in `odom`).
    last_plan: Option<(Box<HandoverPlan>, [f64; 3])>,
    /// Stopped mid-approach for an obstacle in the base's way: since when, why; the next
    /// re-plan is tried at `retry_at`.
    blocked: Option<(f64, String)>,
    retry_at: f64,
    /// The retreat leaves the base where it is (its way back is blocked, or unseen).
    base_stays: bool,
}

/// The hand-over state machine.
pub struct HandoverTask {
    cfg: TaskConfig,
    kin: Option<HsrKinematics>,
    now: f64,
    arm: Option<[f64; 5]>,
    gripper: Option<f64>,
    joints_at: f64,
    base: Option<[f64; 3]>,
    odom_at: f64,
    /// The latest scan's returns in `odom`, and when it came.
    obstacles: Option<Obstacles>,
    scan_at: f64,
    scan_unplaced_warned: bool,
    scan_blind_warned: bool,
    /// Where the base has been since the goal started (`odom`, every 2 cm): its footprint
    /// there is known free.
    trail: Vec<[f64; 2]>,
    receiver: (Posture, Option<Vector3<f64>>),
    receiver_at: f64,
    /// When the newest wrist force the detector used was measured.
    wrench_at: f64,
    /// A message stamp from another clock was reported.
    clock_warned: bool,
    detector: Box<dyn ReleaseDetector + Send>,
    last_detection: Detection,
    motion: Option<Motion>,
    /// The last stop (its start and motion), so a following plan starts from it.
    stop: Option<(f64, JointPlan)>,
    holding: Option<String>,
    active: Option<Active>,
    /// The episodes of the goals that ended (for ratings that come later).
    episodes: episode::EpisodeLog,
    auto_count: u64,
    last_status: (u8, String),
    out: Vec<Command>,
}

/// How long after a stop has ended a new plan still starts from the stopping point (s).
const STOP_MEMORY: f64 = 1.0;

/// A wrist force measured longer ago than this when it arrives describes an arm that has
/// moved on (its orientation and acceleration are not the ones the detector would
/// compensate): it is skipped (s).
const MAX_WRENCH_AGE: f64 = 0.1;

/// Message stamps further than this from the task's clock come from another clock (one
/// node on simulated time, the other not): arrival times are used instead (s).
const CLOCK_TOLERANCE: f64 = 1.0;

/// The task's clock going back by more than this is a jump (s): `/clock` restarting or
/// looping (a bag played again), or the system clock set back. Normal clocks only go on.
pub const CLOCK_JUMP: f64 = 0.05;

/// While a hand-over runs, events come at least at the monitor rate (20 Hz); the clock
/// moving on by more than this between two is a jump ahead, or the node stalled (s).
pub const CLOCK_JUMP_AHEAD: f64 = 1.0;

/// A reading measured at `t` adds nothing after one measured at `last`: it is the same or
/// older. (A stamp far behind the last is the clock jumping back, a replay restarting: new.)
fn not_newer(t: f64, last: f64) -> bool {
    t <= last && last - t < CLOCK_TOLERANCE
}

impl HandoverTask {
    pub fn new(cfg: TaskConfig, kin: Option<HsrKinematics>) -> HandoverTask {
        let detector = cfg.detector.make(cfg.release);
        HandoverTask {
            cfg,
            kin,
            now: 0.0,
            arm: None,
            gripper: None,
            joints_at: f64::NEG_INFINITY,
            base: None,
            odom_at: f64::NEG_INFINITY,
            obstacles: None,
            scan_at: f64::NEG_INFINITY,
            scan_unplaced_warned: false,
            scan_blind_warned: false,
            trail: Vec::new(),
            receiver: (Posture::Unknown, None),
            receiver_at: f64::NEG_INFINITY,
            wrench_at: f64::NEG_INFINITY,
            clock_warned: false,
            detector,
            last_detection: Detection::default(),
            motion: None,
            stop: None,
            holding: None,
            active: None,
            episodes: episode::EpisodeLog::default(),
            auto_count: 0,
            last_status: (u8::MAX, String::new()),
            out: Vec::new(),
        }
    }

    pub fn config(&self) -> &TaskConfig {
        &self.cfg
    }

    /// Replaces the configuration (a parameter change) between hand-overs. While one runs it
    /// keeps the limits, timeouts and detector it started with: the change is refused and
    /// handed back, for the caller to apply when [`HandoverTask::busy`] turns false.
    pub fn reconfigure(&mut self, cfg: TaskConfig) -> Result<(), Box<TaskConfig>> {
        if self.busy() {
            return Err(Box::new(cfg));
        }
        self.detector = cfg.detector.make(cfg.release);
        self.cfg = cfg;
        Ok(())
    }

    /// The phase of the running goal, if any.
    pub fn phase(&self) -> Option<Phase> {
        self.active.as_ref().map(|a| a.phase)
    }

    /// Whether a goal is running (a second one is rejected).
    pub fn busy(&self) -> bool {
        self.active.is_some()
    }

    /// The id of the running goal.
    pub fn active_id(&self) -> Option<&str> {
        self.active.as_ref().map(|a| a.id.as_str())
    }

    /// Handles one event at time `now` (monotonic seconds of the caller's clock) and
    /// returns what to do.
    pub fn handle(&mut self, now: f64, event: Event) -> Vec<Command> {
        if now < self.now - CLOCK_JUMP
            || (now > self.now + CLOCK_JUMP_AHEAD && self.active.is_some())
        {
            self.clock_jumped(now);
        }
        self.now = now;
        match event {
            Event::Tick => self.tick(),
            Event::Model(k) => {
                self.kin = Some(*k);
            }
            Event::JointState {
                arm,
                gripper,
                stamp,
            } => {
                let t = self.message_time(stamp, "joint state");
                if not_newer(t, self.joints_at) {
                    // a late or repeated state would move the robot back in time
                    return std::mem::take(&mut self.out);
                }
                if arm.iter().all(|v| v.is_finite()) {
                    self.arm = Some(arm);
                    self.joints_at = t;
                }
                if let Some(g) = gripper.filter(|g| g.is_finite()) {
                    self.gripper = Some(g);
                }
                if self.check_arrival() {
                    self.feedback();
                }
            }
            Event::Odometry(b) => self.on_odometry(now, b),
            Event::Scan(scan) => self.on_scan(now, &scan),
            Event::Context { posture, position } => {
                self.receiver = (
                    posture,
                    position.filter(|p| p.iter().all(|v| v.is_finite())),
                );
                self.receiver_at = now;
                if let Some(a) = self.active.as_mut() {
                    if posture != Posture::Unknown && a.phase == Phase::WaitingForReceiver {
                        a.posture = posture;
                    }
                }
            }
            Event::Wrench { force, stamp } => self.on_wrench(force, stamp),
            Event::Plan(p) => self.on_plan(p),
            Event::Goal { id, goal } => self.on_goal(id, goal),
            Event::Cancel { id, reason } => self.on_cancel(&id, &reason),
            Event::ControllerFailed(reason) => self.on_controller_failed(reason),
            Event::Rating { goal_id, rating } => self.on_rating(&goal_id, rating),
        }
        std::mem::take(&mut self.out)
    }

    /// The clock jumped to `now`: back (by more than [`CLOCK_JUMP`]), or ahead by more
    /// than [`CLOCK_JUMP_AHEAD`] while a hand-over runs (or this node stalled). Every time
    /// the task keeps (message times, the motion's timeline, timeouts) is on the old clock,
    /// and a controller on the new one heads for where the trajectory is at the new time. A
    /// running hand-over stops where the arm is — from its command at the last time of the
    /// old clock, so the stop is smooth — and ends ABORTED. After a jump back the message
    /// times start over, so the next goal runs on the new clock.
    fn clock_jumped(&mut self, now: f64) {
        let jump = now - self.now;
        let reason = if jump < 0.0 {
            format!(
                "the clock jumped back {:.2} s (a /clock that restarted or looped?): stopped where it is",
                -jump
            )
        } else {
            format!(
                "the clock jumped ahead {jump:.2} s (a /clock jump, or this node stalled): stopped where it is"
            )
        };
        if self.active.is_some() {
            self.hold(reason.clone());
            // the stop starts now on the new clock (the controller's trajectory start is
            // "now" either way)
            if let Some(stop) = self.stop.as_mut() {
                stop.0 += jump;
            }
            self.end(Outcome::ABORTED, reason);
        } else {
            self.log(Level::Warn, reason);
        }
        if jump < 0.0 {
            self.joints_at = f64::NEG_INFINITY;
            self.odom_at = f64::NEG_INFINITY;
            self.receiver_at = f64::NEG_INFINITY;
            self.wrench_at = f64::NEG_INFINITY;
        }
    }

    fn log(&mut self, level: Level, text: impl Into<String>) {
        self.out.push(Command::Log(level, text.into()));
    }

    fn joints(&self) -> Option<WholeBody> {
        Some(whole_body(self.base.unwrap_or([0.0; 3]), self.arm?))
    }

    fn hand(&self) -> Option<Vector3<f64>> {
        let (q, k) = (self.joints()?, self.kin.as_ref()?);
        Some(k.hand_pose(&q).translation.vector)
    }

    /// Where the wrist sensor is and how the hand accelerates at `t` (from the command).
    fn sensor_motion(&self, t: f64) -> SensorMotion {
        let (Some(q), Some(k)) = (self.joints(), self.kin.as_ref()) else {
            return SensorMotion::still();
        };
        let hand = k.hand_pose(&q);
        let rotation = k
            .sensor_pose(&q)
            .map(|p| p.rotation)
            .unwrap_or(hand.rotation);
        let acceleration = match self.commanded_at(t) {
            Some(_) => {
                let h = 0.01;
                let at = |t: f64| {
                    self.commanded_at(t)
                        .map(|(q, _)| k.hand_pose(&q).translation.vector)
                };
                match (at(t - h), at(t), at(t + h)) {
                    (Some(a), Some(b), Some(c)) => (a - 2.0 * b + c) / (h * h),
                    _ => Vector3::zeros(),
                }
            }
            None => Vector3::zeros(),
        };
        // the receiver's detected position (base frame) seen from the hand, horizontally;
        // none when the hand is (nearly) above them
        let toward_receiver = self.receiver.1.and_then(|r| {
            let r = base_pose(&base_of(&q)) * nalgebra::Point3::from(r);
            let h = hand.translation.vector;
            let d = Vector3::new(r.x - h.x, r.y - h.y, 0.0);
            let n = d.norm();
            (n > 0.1).then(|| d / n)
        });
        SensorMotion {
            rotation,
            acceleration,
            toward_receiver,
        }
    }

    /// When a message's content was measured: its stamp, or its arrival if it has none
    /// or one from another clock (said once).
    fn message_time(&mut self, stamp: Option<f64>, what: &str) -> f64 {
        match stamp.filter(|s| s.is_finite()) {
            Some(s) if (s - self.now).abs() <= CLOCK_TOLERANCE => s,
            Some(s) => {
                if !self.clock_warned {
                    self.clock_warned = true;
                    self.log(
                        Level::Warn,
                        format!(
                            "{what} stamps are {:.1} s off this node's clock (use_sim_time set on one node only?): using arrival times",
                            s - self.now
                        ),
                    );
                }
                self.now
            }
            None => self.now,
        }
    }

    fn on_wrench(&mut self, f: Vector3<f64>, stamp: Option<f64>) {
        if !f.iter().all(|v| v.is_finite()) {
            self.log(Level::Warn, "wrist force with a non-finite value ignored");
            return;
        }
        let t = self.message_time(stamp, "wrist wrench");
        // A repeated or reordered reading (the detector has seen a newer one), or one too
        // old to compensate: skipped, the detector's statistic stays as it is.
        if not_newer(t, self.wrench_at) || self.now - t > MAX_WRENCH_AGE {
            return;
        }
        self.wrench_at = t;
        let motion = self.sensor_motion(t);
        let d = self.detector.update(t, &f, &motion);
        self.last_detection = d;
        if let Some(a) = self.active.as_mut() {
            if matches!(a.phase, Phase::Presenting | Phase::Releasing) {
                a.notes.peak_force = a.notes.peak_force.max(d.force_change);
            }
        }
        let Some(a) = self.active.as_ref() else {
            return;
        };
        match a.phase {
            Phase::Approaching | Phase::Presenting | Phase::WaitingForReceiver if d.fired => {
                let onset = d.onset.unwrap_or(self.now);
                let phase = a.phase;
                self.log(
                    Level::Info,
                    format!(
                        "pull detected ({:.1} N, onset {:.0} ms ago) while {}: releasing",
                        d.force_change,
                        (self.now - onset) * 1e3,
                        Feedback::phase_name(phase.to_msg())
                    ),
                );
                self.release(onset);
            }
            Phase::Releasing => {
                // the object is free of the gripper once the gripper is open
                let open = self
                    .gripper
                    .is_some_and(|g| g > self.cfg.gripper_holding_max);
                let a = self.active.as_mut().expect("checked");
                if open {
                    let since = *a.unloaded_since.get_or_insert(self.now);
                    if self.now - since >= self.cfg.release_confirm_time {
                        self.finish_release();
                    }
                } else {
                    a.unloaded_since = None;
                }
            }
            _ => {}
        }
    }

    fn on_goal(&mut self, id: String, goal: Goal) {
        if let Some(a) = &self.active {
            // the adapter rejects it; report and ignore
            let text = format!("goal {id} ignored: goal {} is running", a.id);
            self.log(Level::Warn, text);
            return;
        }
        let refuse = |s: &mut HandoverTask, reason: String| {
            s.log(Level::Error, format!("hand-over refused: {reason}"));
            s.out.push(Command::Result {
                id: id.clone(),
                result: Outcome {
                    outcome: Outcome::REFUSED,
                    reason,
                    approach_time: f64::NAN,
                    release_delay: f64::NAN,
                    total_time: 0.0,
                    ..Outcome::default()
                },
            });
        };
        let finite_nonneg = |v: f64| v.is_finite() && v >= 0.0;
        if !(goal.fragility.is_finite() && (0.0..=1.0).contains(&goal.fragility)) {
            return refuse(
                self,
                format!("fragility {} is outside [0, 1]", goal.fragility),
            );
        }
        for (name, v) in [
            ("object_mass", goal.object_mass),
            ("receiver_timeout", goal.receiver_timeout),
            ("pull_timeout", goal.pull_timeout),
        ] {
            if !finite_nonneg(v) {
                return refuse(self, format!("{name} {v} must be finite and >= 0"));
            }
        }
        if self.kin.is_none() {
            return refuse(
                self,
                "no robot model yet (waiting for /robot_description)".into(),
            );
        }
        let Some(q) = self.joints() else {
            return refuse(self, NO_JOINT_STATE.into());
        };
        if self.now - self.joints_at > self.cfg.joint_state_timeout {
            return refuse(
                self,
                format!(
                    "joint states are stale ({:.0} ms old)",
                    (self.now - self.joints_at) * 1e3
                ),
            );
        }
        match self.gripper {
            Some(g) if g <= self.cfg.gripper_holding_max => {}
            Some(g) => {
                return refuse(
                    self,
                    format!("the gripper is open ({GRIPPER_JOINT} at {g:.2} rad): it holds nothing to hand over"),
                )
            }
            None => return refuse(self, format!("no {GRIPPER_JOINT} position in the joint states")),
        }
        if self.now - self.wrench_at > self.cfg.wrench_timeout {
            return refuse(
                self,
                "no recent wrist force (wrist_wrench/raw): the release could not be detected"
                    .into(),
            );
        }
        let mut settings = self.cfg.release;
        if goal.object_mass > 0.0 {
            settings.payload.mass = goal.object_mass;
        }
        // the detector starts afresh for this object and learns it at rest
        self.detector = self.cfg.detector.make(settings);
        self.detector.arm(self.now);
        self.last_detection = Detection::default();
        let or = |v: f64, d: f64| if v > 0.0 { v } else { d };
        self.trail = vec![[q[0], q[1]]];
        self.active = Some(Active {
            receiver_timeout: or(goal.receiver_timeout, self.cfg.receiver_timeout),
            pull_timeout: or(goal.pull_timeout, self.cfg.pull_timeout),
            id: id.clone(),
            phase: Phase::WaitingForReceiver,
            accepted: self.now,
            start_q: q,
            posture: self.receiver.0,
            first_plan: None,
            arrived: None,
            handover_point: None,
            zone: None,
            ending: None,
            release_onset: None,
            gripper_commanded: None,
            unloaded_since: None,
            presenting_since: None,
            out_of_reach: None,
            notes: episode::Notes::default(),
            last_plan: None,
            blocked: None,
            retry_at: f64::NEG_INFINITY,
            base_stays: false,
        });
        self.log(
            Level::Info,
            format!(
                "hand-over {id} accepted (fragility {:.2}, counter {}): waiting for a receiver",
                goal.fragility, goal.counter_present
            ),
        );
        self.out.push(Command::Task {
            active: true,
            id,
            fragility: goal.fragility,
            counter_present: goal.counter_present,
        });
        self.feedback();
    }

    fn on_cancel(&mut self, id: &str, reason: &str) {
        let Some(a) = self.active.as_ref() else {
            self.log(Level::Info, "cancel received with no hand-over running");
            return;
        };
        if !id.is_empty() && id != a.id {
            let text = format!("cancel for {id} ignored: {} is running", a.id);
            self.log(Level::Warn, text);
            return;
        }
        let why = if reason.trim().is_empty() {
            "canceled".to_string()
        } else {
            format!("canceled ({})", reason.trim())
        };
        match a.phase {
            Phase::WaitingForReceiver => self.end(Outcome::CANCELED, why),
            Phase::Retracting => {
                // already on the way back: keep going, report the cancel at the end, unless
                // the object is with the receiver already: the result says what happened
                let handed_over = a
                    .ending
                    .as_ref()
                    .is_some_and(|e| e.0 == Outcome::HANDED_OVER);
                if handed_over {
                    self.log(
                        Level::Info,
                        format!("{why} after the hand-over: it ends HANDED_OVER"),
                    );
                } else if let Some(a) = self.active.as_mut() {
                    if a.ending.is_none() {
                        a.ending = Some((Outcome::CANCELED, why));
                    }
                }
            }
            Phase::Releasing => {
                // the receiver holds it already: finish the release, then report
                self.log(
                    Level::Warn,
                    format!("{why} while releasing: the release completes first"),
                );
            }
            _ => self.retreat(Outcome::CANCELED, why),
        }
    }

    /// An operator's rating: into the running goal's episode, or a follow-up record of an
    /// ended one.
    fn on_rating(&mut self, goal_id: &str, rating: u8) {
        if let Err(why) = episode::check_rating(rating) {
            return self.log(Level::Warn, format!("rating ignored: {why}"));
        }
        if let Some(a) = self.active.as_mut() {
            if goal_id.is_empty() || goal_id == a.id {
                a.notes.rating = Some(rating);
                let id = a.id.clone();
                return self.log(
                    Level::Info,
                    format!("rating {rating} for hand-over {id}: in its episode when it ends"),
                );
            }
        }
        match self.episodes.rate(goal_id, rating, self.now) {
            Ok(e) => {
                let text = format!(
                    "rating {rating} for hand-over {}: its episode again",
                    e.goal_id
                );
                self.log(Level::Info, text);
                self.out.push(Command::Episode(Box::new(e)));
            }
            Err(why) => self.log(Level::Warn, format!("rating ignored: {why}")),
        }
    }

    fn on_controller_failed(&mut self, reason: String) {
        self.log(Level::Error, reason.clone());
        if self.active.is_some() {
            self.hold(reason.clone());
            self.end(Outcome::ABORTED, reason);
        } else if self.motion.is_some() {
            self.hold(reason);
        }
    }

    fn start_auto(&mut self) {
        self.auto_count += 1;
        let id = format!("auto-{}", self.auto_count);
        self.on_goal(id, Goal::default());
    }

    fn tick(&mut self) {
        let now = self.now;
        if self.active.is_none() && self.cfg.auto_start && self.receiver.0 != Posture::Unknown {
            self.start_auto();
        }
        let Some(a) = self.active.as_ref() else {
            // no goal: a motion left (e.g. auto mode without goal) is only monitored
            return;
        };
        let phase = a.phase;
        // faults first
        if now - self.joints_at > self.cfg.joint_state_timeout {
            let reason = format!(
                "joint states stale ({:.0} ms > {:.0} ms): stopped where it is",
                (now - self.joints_at) * 1e3,
                self.cfg.joint_state_timeout * 1e3
            );
            self.hold(reason.clone());
            return self.end(Outcome::ABORTED, reason);
        }
        let holding_object = matches!(
            phase,
            Phase::WaitingForReceiver | Phase::Approaching | Phase::Presenting
        );
        if holding_object && now - self.wrench_at > self.cfg.wrench_timeout {
            let reason = format!(
                "wrist force stale ({:.0} ms > {:.0} ms): the release could not be detected",
                (now - self.wrench_at) * 1e3,
                self.cfg.wrench_timeout * 1e3
            );
            return self.fault_and_retreat(reason);
        }
        if let Some(m) = self.motion.as_ref() {
            if m.plan.uses_base && now - self.odom_at > self.cfg.joint_state_timeout {
                let reason = format!(
                    "odometry stale ({:.0} ms) while the base moves",
                    (now - self.odom_at) * 1e3
                );
                return self.fault_and_retreat(reason);
            }
            if m.plan.uses_base && !self.scan_fresh() {
                let reason = format!(
                    "laser scan stale ({:.0} ms > {:.0} ms) while the base moves",
                    (now - self.scan_at) * 1e3,
                    self.cfg.clearance.scan_timeout * 1e3
                );
                return self.fault_and_retreat(reason);
            }
            if self.holding.is_none() {
                if let Some((err, joint)) = self.tracking_error(now) {
                    if err > self.cfg.max_tracking_error {
                        let reason = format!(
                            "tracking error: {joint} is {err:.3} from its command (max {:.3})",
                            self.cfg.max_tracking_error
                        );
                        return self.fault_and_retreat(reason);
                    }
                }
            }
        }
        let lost = self.receiver.0 == Posture::Unknown
            || (self.cfg.context_timeout > 0.0
                && now - self.receiver_at > self.cfg.context_timeout);
        let a = self.active.as_ref().expect("checked");
        match phase {
            Phase::WaitingForReceiver => {
                if now - a.accepted > a.receiver_timeout {
                    let t = a.receiver_timeout;
                    let reason = match &a.out_of_reach {
                        Some(why) => format!("no receiver within reach within {t:.0} s ({why})"),
                        None => format!("no receiver to hand over to within {t:.0} s"),
                    };
                    return self.end(Outcome::NO_RECEIVER, reason);
                }
            }
            Phase::Approaching if a.blocked.is_some() => {
                if lost && self.cfg.context_timeout > 0.0 {
                    return self.retreat(
                        Outcome::RECEIVER_LOST,
                        "the receiver was lost while the robot waited for its way to clear".into(),
                    );
                }
                self.tick_blocked();
            }
            Phase::Approaching => {
                if lost && self.cfg.context_timeout > 0.0 {
                    let why = if self.receiver.0 == Posture::Unknown {
                        "the receiver was lost (posture unknown) during the approach"
                    } else {
                        "the receiver's context went stale during the approach"
                    };
                    return self.retreat(Outcome::RECEIVER_LOST, why.into());
                }
                self.send(now);
                if self.check_arrival() {
                    return self.feedback();
                }
                if let (Some(m), Some(hand)) = (self.motion.as_ref(), self.hand()) {
                    let err = (hand - m.plan.goal_odom).norm();
                    let elapsed = now - m.started;
                    if elapsed >= m.plan.duration() + self.cfg.goal_time_tolerance {
                        let reason = format!(
                            "goal tolerance violated: hand {:.1} mm from the hand-over point",
                            err * 1e3
                        );
                        return self.fault_and_retreat(reason);
                    } else {
                        let (stamp, goal, progress) = (
                            m.plan_stamp,
                            m.plan.goal_odom,
                            (elapsed / m.plan.duration().max(1e-6)).clamp(0.0, 1.0),
                        );
                        self.status(ExecutionStatus::MOVING, "", stamp, goal, progress);
                    }
                }
            }
            Phase::Presenting => {
                if lost && self.cfg.context_timeout > 0.0 {
                    return self.retreat(
                        Outcome::RECEIVER_LOST,
                        "the receiver left while the object was presented".into(),
                    );
                }
                let (since, pull_timeout) = (a.presenting_since.unwrap_or(now), a.pull_timeout);
                // presenting within the goal tolerance, the plan's last centimetres (and the
                // settling of the redundant joints) still run: stream them to the end
                self.send(now);
                if now - since > pull_timeout {
                    let t = pull_timeout;
                    return self.retreat(
                        Outcome::NOT_TAKEN,
                        format!("nobody pulled within {t:.0} s of presenting"),
                    );
                }
            }
            Phase::Releasing => {
                let since = a.gripper_commanded.unwrap_or(now);
                if now - since > self.cfg.release_timeout {
                    return self.fault_and_retreat(format!(
                        "the gripper did not open within {:.1} s of the command",
                        self.cfg.release_timeout
                    ));
                }
            }
            Phase::Retracting => {
                self.send(now);
                if let Some(m) = self.motion.as_ref() {
                    let elapsed = now - m.started;
                    if elapsed >= m.plan.duration() {
                        let error = self.tracking_error(now).map_or(0.0, |(e, _)| e);
                        if error > self.cfg.max_tracking_error * 0.5
                            && elapsed >= m.plan.duration() + self.cfg.goal_time_tolerance
                        {
                            self.motion = None;
                            return self.end(
                                Outcome::ABORTED,
                                format!(
                                    "the arm did not settle at the carry pose ({error:.3} from it)"
                                ),
                            );
                        }
                        if error <= self.cfg.max_tracking_error * 0.5 {
                            self.motion = None;
                            let (outcome, reason) = self
                                .active
                                .as_ref()
                                .and_then(|a| a.ending.clone())
                                .unwrap_or((Outcome::HANDED_OVER, String::new()));
                            return self.end(outcome, reason);
                        }
                    }
                }
            }
        }
        self.feedback();
    }

    /// Approaching and arrived (the plan within the goal tolerance, and so the measured
    /// hand): presenting from now on. Checked on every joint state, so the approach time is
    /// exact to a control period.
    fn check_arrival(&mut self) -> bool {
        let now = self.now;
        if self.phase() != Some(Phase::Approaching) {
            return false;
        }
        let (Some(m), Some(hand)) = (self.motion.as_ref(), self.hand()) else {
            return false;
        };
        let err = (hand - m.plan.goal_odom).norm();
        let planned = m.plan.time_to_reach(self.cfg.goal_tolerance);
        if now - m.started < planned || err > self.cfg.goal_tolerance {
            return false;
        }
        let (stamp, goal) = (m.plan_stamp, m.plan.goal_odom);
        let Some(a) = self.active.as_mut() else {
            return false;
        };
        a.phase = Phase::Presenting;
        a.arrived = Some(now);
        a.presenting_since = Some(now);
        a.notes.presented = Some(now);
        let took = now - a.first_plan.unwrap_or(a.accepted);
        let posture = a.posture;
        self.log(
            Level::Info,
            format!(
                "presenting to the {posture} receiver ({:.1} mm from the hand-over point, {took:.2} s after the first plan): waiting for the pull",
                err * 1e3
            ),
        );
        self.status(
            ExecutionStatus::DONE,
            format!(
                "hand-over position for the {posture} receiver reached ({:.1} mm)",
                err * 1e3
            ),
            stamp,
            goal,
            1.0,
        );
        true
    }

    /// The detector fired: stop the arm where it is going, open the gripper.
    fn release(&mut self, onset: f64) {
        if self.motion.is_some() {
            self.hold("releasing the object".into());
        }
        let now = self.now;
        self.out.push(Command::Trajectory {
            controller: Controller::Gripper,
            start: None,
            points: vec![(
                self.cfg.gripper_open_time,
                vec![self.cfg.gripper_open],
                vec![0.0],
            )],
            stop: false,
        });
        let direction = self.last_detection.direction;
        if let Some(a) = self.active.as_mut() {
            a.phase = Phase::Releasing;
            a.release_onset = Some(onset);
            a.gripper_commanded = Some(now);
            a.unloaded_since = None;
            a.notes.pull_onset = Some(onset);
            a.notes.pull_direction = direction;
        }
        self.feedback();
    }

    fn finish_release(&mut self) {
        self.log(Level::Info, "the receiver has the object: retreating");
        if let Some(a) = self.active.as_mut() {
            if a.ending.is_none() {
                a.ending = Some((Outcome::HANDED_OVER, "the receiver took the object".into()));
            }
        }
        // the arm is held (stopped) at the hand-over point; retreat from there
        self.start_retract();
    }

    /// Ends the goal with `outcome`.
    fn end(&mut self, outcome: u8, reason: String) {
        let Some(a) = self.active.take() else {
            return;
        };
        let now = self.now;
        let released = a.gripper_commanded.is_some();
        let result = Outcome {
            outcome,
            reason: if reason.is_empty() {
                "the receiver took the object".into()
            } else {
                reason
            },
            posture: a.posture.to_msg(),
            header: hsr_handover_msgs::std_msgs::Header::new(
                "odom",
                hsr_handover_msgs::builtin_interfaces::Time::default(),
            ),
            handover_point: a
                .handover_point
                .map(|p| hsr_handover_msgs::geometry_msgs::Point {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                })
                .unwrap_or_default(),
            approach_time: match (a.first_plan, a.arrived) {
                (Some(s), Some(e)) => e - s,
                _ => f64::NAN,
            },
            release_delay: match (a.release_onset, a.gripper_commanded) {
                (Some(o), Some(g)) if released => g - o,
                _ => f64::NAN,
            },
            total_time: now - a.accepted,
        };
        let level = if outcome == Outcome::HANDED_OVER {
            Level::Info
        } else {
            Level::Warn
        };
        self.log(
            level,
            format!(
                "hand-over {} ended {}: {}",
                a.id,
                Outcome::outcome_name(outcome),
                result.reason
            ),
        );
        if self.motion.as_ref().is_some_and(|_| self.holding.is_none())
            && outcome == Outcome::ABORTED
        {
            self.hold("aborted".into());
        }
        let ep = episode::episode(&a.id, &a.notes, &result, now);
        self.episodes.ended(ep.clone());
        self.out.push(Command::Episode(Box::new(ep)));
        self.out.push(Command::Result {
            id: a.id.clone(),
            result,
        });
        self.out.push(Command::Task {
            active: false,
            id: a.id,
            fragility: 0.0,
            counter_present: false,
        });
        if self.holding.is_none() {
            self.motion = None;
        }
    }

    fn feedback(&mut self) {
        let Some(a) = self.active.as_ref() else {
            return;
        };
        let hand = self.hand();
        let distance = match (hand, a.handover_point) {
            (Some(h), Some(p)) => (h - p).norm(),
            _ => f64::NAN,
        };
        self.out.push(Command::Feedback(Feedback {
            phase: a.phase.to_msg(),
            posture: a.posture.to_msg(),
            distance_to_handover_point: distance,
            force_change: self.last_detection.force_change,
            detector_statistic: self.last_detection.statistic,
        }));
    }

    /// `plan` becomes the running motion from `start_at` (any stop or hold is over).
    fn run_motion(
        &mut self,
        plan: JointPlan,
        start_at: f64,
        plan_stamp: hsr_handover_msgs::builtin_interfaces::Time,
    ) {
        self.stop = None;
        self.holding = None;
        self.motion = Some(Motion {
            plan,
            started: start_at,
            sent_all: false,
            plan_stamp,
        });
    }

    fn status(
        &mut self,
        state: u8,
        reason: impl Into<String>,
        plan_stamp: hsr_handover_msgs::builtin_interfaces::Time,
        target: Vector3<f64>,
        progress: f64,
    ) {
        let reason = reason.into();
        let hand = self.hand().unwrap_or(Vector3::repeat(f64::NAN));
        if (state, reason.clone()) != self.last_status {
            self.last_status = (state, reason.clone());
        }
        let p = |v: &Vector3<f64>| hsr_handover_msgs::geometry_msgs::Point {
            x: v.x,
            y: v.y,
            z: v.z,
        };
        self.out.push(Command::Status(ExecutionStatus {
            header: hsr_handover_msgs::std_msgs::Header::new(
                "odom",
                hsr_handover_msgs::builtin_interfaces::Time::default(),
            ),
            state,
            reason,
            plan_stamp,
            target: p(&target),
            hand: p(&hand),
            position_error: (hand - target).norm(),
            progress,
        }));
    }

    /// The command of the running motion at absolute time `t` (position, velocity); after a
    /// stop, the stop's command (decelerating, then at rest) for a while.
    fn commanded_at(&self, t: f64) -> Option<(WholeBody, WholeBody)> {
        if let Some(m) = self.motion.as_ref().filter(|_| self.holding.is_none()) {
            return Some(horizon::sample(&m.plan, t - m.started));
        }
        let (started, stop) = self.stop.as_ref()?;
        (t - started <= stop.duration() + STOP_MEMORY).then(|| horizon::sample(stop, t - started))
    }

    /// Stops the robot: one point at rest where the current command stops at constant
    /// deceleration within `stop_time` (the measured joints if nothing is commanded).
    fn hold(&mut self, reason: String) {
        let now = self.now;
        let Some(kin) = self.kin.as_ref() else {
            return;
        };
        if self.holding.is_some() || self.motion.is_none() {
            return;
        }
        let uses_base = self.motion.as_ref().is_some_and(|m| m.plan.uses_base);
        let goal = self
            .motion
            .as_ref()
            .map_or(Vector3::zeros(), |m| m.plan.goal_odom);
        let (q, qd) = match self.commanded_at(now) {
            Some(c) => c,
            None => match self.joints() {
                Some(q) => (q, WholeBody::zeros()),
                None => return,
            },
        };
        let stop = horizon::stop_point(kin, &q, &qd, self.cfg.stop_time);
        self.stop = Some((
            now,
            JointPlan {
                t: vec![0.0, self.cfg.stop_time],
                q: vec![q, stop],
                qd: vec![qd, WholeBody::zeros()],
                hand: vec![
                    kin.hand_pose(&q).translation.vector,
                    kin.hand_pose(&stop).translation.vector,
                ],
                goal_odom: goal,
                uses_base,
                time_scale: 1.0,
                limiting: "stop".into(),
                transition: None,
            },
        ));
        let point = |range: std::ops::Range<usize>| {
            vec![(
                self.cfg.stop_time,
                stop.as_slice()[range.clone()].to_vec(),
                vec![0.0; range.len()],
            )]
        };
        self.out.push(Command::Trajectory {
            controller: Controller::Arm,
            start: None,
            points: point(3..8),
            stop: true,
        });
        if uses_base {
            self.out.push(Command::Trajectory {
                controller: Controller::Base,
                start: None,
                points: point(0..3),
                stop: true,
            });
        }
        self.holding = Some(reason);
        self.motion = None;
    }

    /// Sends the running motion's points from `now` on: all of them (`Trajectory`) or the
    /// rolling-horizon window (`Stream`). Arm and base share the plan's start time.
    fn send(&mut self, now: f64) {
        let (mode, horizon_s) = (self.cfg.mode, self.cfg.horizon);
        let Some(m) = self.motion.as_mut() else {
            return;
        };
        if m.sent_all {
            return;
        }
        let plan = &m.plan;
        let n = plan.t.len();
        // Point 0 is the start state, where the controller's reference is at the start time.
        let range = match mode {
            CommandMode::Trajectory => 1.min(n)..n,
            CommandMode::Stream => {
                let w = horizon::window(plan, now - m.started, horizon_s);
                w.start.max(1).min(w.end)..w.end
            }
        };
        if range.is_empty() {
            return;
        }
        m.sent_all = range.end == n;
        let points = |r: std::ops::Range<usize>| -> Vec<Point> {
            range
                .clone()
                .map(|k| {
                    (
                        plan.t[k],
                        plan.q[k].as_slice()[r.clone()].to_vec(),
                        plan.qd[k].as_slice()[r.clone()].to_vec(),
                    )
                })
                .collect()
        };
        let (arm, base) = (points(3..8), points(0..3));
        let (start, uses_base) = (m.started, plan.uses_base);
        self.out.push(Command::Trajectory {
            controller: Controller::Arm,
            start: Some(start),
            points: arm,
            stop: false,
        });
        if uses_base {
            self.out.push(Command::Trajectory {
                controller: Controller::Base,
                start: Some(start),
                points: base,
                stop: false,
            });
        }
    }

    /// Largest |command − measurement| over the joints the motion commands.
    fn tracking_error(&self, now: f64) -> Option<(f64, &'static str)> {
        let m = self.motion.as_ref()?;
        let (q_cmd, _) = self.commanded_at(now)?;
        let arm = self.arm?;
        let mut worst = (0.0, "");
        for (i, v) in arm.iter().enumerate() {
            let e = (q_cmd[3 + i] - v).abs();
            if e > worst.0 {
                worst = (e, ARM_JOINTS[i]);
            }
        }
        if m.plan.uses_base {
            if let Some(b) = self.base {
                for (i, v) in b.iter().enumerate() {
                    let e = (q_cmd[i] - v).abs();
                    if e > worst.0 {
                        worst = (e, BASE_JOINTS[i]);
                    }
                }
            }
        }
        Some(worst)
    }
}
