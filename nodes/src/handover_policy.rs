//! `handover_policy`: receiver context → hand-over plan.
//!
//! Subscribes to `/handover/receiver_context` (`hsr_handover_msgs/msg/ReceiverContext`) and
//! `/handover/task` (`hsr_handover_msgs/msg/HandoverTask`, transient-local) and publishes
//! `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`, reliable) for the active task
//! whenever the context calls for a new motion: a new task, the posture changed or the
//! receiver moved more than `replan_distance` (or the estimate of their stature or head
//! height did: the context's `stature` / `head_height` entries). The task gives the object's fragility and
//! the counter; the plan carries the task's id. The plan is the policy's mean
//! `a + A phi(c)` applied to the demonstrated DMP (`hsr_handover::policy::upper_level`).
//! Without an active task nothing is planned (`plan_without_task: true` plans for every
//! context with the context's own fragility and counter). Unknown postures, low confidence
//! and malformed contexts are never planned for (logged once per change).
//!
//! Every plan names the policy's version and carries its `omega`. With `exploration` > 0 a
//! goal's plans add one draw from the policy's Gaussian to the mean, kept within
//! `exploration_box` of the mean hand-over point (`hsr_handover::policy::exploration`); the
//! draw is in the plan, and so in the goal's episode. A set of `policy_file` takes the new
//! policy at once (checked as at start-up; a bad file is refused with the reason and the
//! old one stays): rolling back is setting it back.

use std::{path::PathBuf, pin::pin};

use futures::StreamExt;
use hsr_handover::{
    perception::posture::Posture,
    policy::context::{body_from_labelled, HandoverContext},
    policy::exploration::Exploration,
    policy::meet_hand::{self, Hand, MeetHand},
    policy::upper_level::LinearPolicy,
    rng::Rng,
    skill::dmp::PositionDmp,
};
use hsr_handover_msgs::{
    hsr_handover_msgs::{HandoverTask, ReceiverContext},
    std_msgs::Header,
};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::{
    ros::{qos, DdsOptions, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "handover_policy";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "handover_policy";

/// Parameters (`params/handover_policy.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Policy file (`policy.rs` format); empty = the shipped `params/models/handover_policy.yaml` (see `share`).
    pub policy_file: String,
    /// Re-plan when the receiver moved more than this (m).
    pub replan_distance: f64,
    /// Ignore contexts below this posture confidence.
    pub min_confidence: f64,
    /// Plan for every context, not only for an active hand-over task.
    pub plan_without_task: bool,
    /// 0 = the policy's mean; up to 1 = draws from its full (floored) Σ.
    pub exploration: f64,
    /// Half-width of the box around the mean hand-over point a draw stays in (m).
    pub exploration_box: f64,
    /// Seed of the draws (a run is reproducible).
    pub exploration_seed: i64,
    /// A receiver holding out their hand (the context's `reaching_out`) is met there
    /// (`hsr_handover::policy::meet_hand`).
    pub meet_hand: bool,
    /// ...at most this far from the policy's point (m).
    pub meet_hand_max_shift: f64,
    /// `SCHED_FIFO` priority of the node's process (1..=99; 0 = the normal scheduler), read at
    /// start-up; see the nodes' `ros::realtime`.
    pub thread_priority: i64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            thread_priority: 0,
            policy_file: String::new(),
            replan_distance: 0.15,
            min_confidence: 0.5,
            plan_without_task: false,
            exploration: 0.0,
            exploration_box: 0.05,
            exploration_seed: 1,
            meet_hand: true,
            meet_hand_max_shift: MeetHand::default().max_shift,
        }
    }
}

impl Params {
    /// The exploration settings, validated.
    pub fn exploration(&self) -> Result<Exploration, String> {
        let e = Exploration {
            scale: self.exploration,
            goal_box: self.exploration_box,
            ..Exploration::default()
        };
        e.validate().map(|_| e)
    }

    /// How far the point follows a hand held out, validated.
    pub fn meet_hand(&self) -> Result<MeetHand, String> {
        let m = MeetHand {
            max_shift: self.meet_hand_max_shift,
            ..MeetHand::default()
        };
        m.validate().map(|_| m)
    }

    /// The policy file to use.
    pub fn policy_path(&self) -> Result<PathBuf, NodeError> {
        if self.policy_file.is_empty() {
            default_policy_path().map_err(|e| NodeError::Config(e.to_string()))
        } else {
            Ok(PathBuf::from(&self.policy_file))
        }
    }
}

impl crate::ros::NodeParams for Params {
    fn thread_priority(&self) -> i64 {
        self.thread_priority
    }
    const FILE: &'static str = include_str!("../../params/handover_policy.yaml");
    const LIVE: &'static [&'static str] = &[
        "replan_distance",
        "min_confidence",
        "plan_without_task",
        "exploration",
        "exploration_box",
        "policy_file",
        "meet_hand",
        "meet_hand_max_shift",
    ];
    fn check(&self) -> Result<(), String> {
        self.exploration()?;
        self.meet_hand()?;
        // the policy as the node loads it: a set of a bad file is refused, the old one stays
        let path = self.policy_path().map_err(|e| e.to_string())?;
        load_policy(&path).map_err(|e| format!("policy_file {}: {e}", path.display()))?;
        if !(self.replan_distance >= 0.0 && self.replan_distance.is_finite()) {
            return Err(format!(
                "replan_distance must be >= 0 m, got {}",
                self.replan_distance
            ));
        }
        if !(0.0..=1.0).contains(&self.min_confidence) {
            return Err(format!(
                "min_confidence must be in [0, 1], got {}",
                self.min_confidence
            ));
        }
        Ok(())
    }
    fn range(name: &str) -> Option<(f64, f64)> {
        match name {
            "replan_distance" => Some((0.0, 5.0)),
            "min_confidence" => Some((0.0, 1.0)),
            "exploration" => Some((0.0, 1.0)),
            "exploration_box" => Some((0.0, 0.2)),
            "meet_hand_max_shift" => Some((0.0, 1.0)),
            _ => None,
        }
    }
}

/// The suite's shipped policy (looked up as [`crate::share`] says).
pub fn default_policy_path() -> Result<PathBuf, crate::share::NotFound> {
    crate::share::find("params/models/handover_policy.yaml")
}

/// Loads the policy and its DMP.
pub fn load_policy(path: &std::path::Path) -> Result<(LinearPolicy, PositionDmp), NodeError> {
    let policy = LinearPolicy::load(path).map_err(|e| NodeError::Config(e.to_string()))?;
    let dmp = hsr_handover::skill::dmp::CartesianDmp::load_yaml(&policy.dmp_path)
        .map(|(d, _)| d.position().clone())
        .map_err(|e| {
            NodeError::Config(format!(
                "policy {}: DMP {}: {e}",
                path.display(),
                policy.dmp_path.display()
            ))
        })?;
    Ok((policy, dmp))
}

/// The context to plan for and the receiver's hand, or why the message cannot be planned
/// for.
fn to_context(
    msg: &ReceiverContext,
    min_confidence: f64,
) -> Result<(HandoverContext, Option<Hand>), String> {
    let posture = Posture::from_msg(msg.posture)
        .ok_or_else(|| format!("posture value {} is not a known constant", msg.posture))?;
    if posture == Posture::Unknown {
        return Err("receiver posture unknown (lost or ambiguous): no hand-over is planned".into());
    }
    if !(msg.confidence as f64 >= min_confidence) {
        return Err(format!(
            "posture confidence {:.2} below min_confidence {:.2}",
            msg.confidence, min_confidence
        ));
    }
    let ctx = HandoverContext {
        posture,
        receiver: Vector2::new(msg.receiver_position.x, msg.receiver_position.y),
        fragility: msg.fragility,
        counter: msg.counter_present,
        body: Default::default(),
    };
    // the message's own fields first (their errors name them), then the body its context
    // vector carries
    ctx.validate().map_err(|e| e.to_string())?;
    let body = body_from_labelled(&msg.context, &msg.context_labels).map_err(|e| e.to_string())?;
    let hand = meet_hand::hand_from_labelled(&msg.context, &msg.context_labels)?;
    Ok((HandoverContext { body, ..ctx }, hand))
}

/// A hand held out that appeared, went, or moved more than `distance` since the last plan.
fn hand_moved(last: &Option<Hand>, new: &Option<Hand>, distance: f64) -> bool {
    let held = |h: &Option<Hand>| h.filter(|h| h.reaching_out).map(|h| h.position);
    match (held(last), held(new)) {
        (None, None) => false,
        (Some(a), Some(b)) => (a - b).norm() > distance,
        _ => true,
    }
}

fn needs_replan(last: &Option<HandoverContext>, new: &HandoverContext, distance: f64) -> bool {
    match last {
        None => true,
        Some(l) => {
            l.posture != new.posture
                || (l.receiver - new.receiver).norm() > distance
                || (l.fragility - new.fragility).abs() > 1e-6
                || l.counter != new.counter
                || {
                    // the body as planned for: a stature or head height estimate that moved
                    let (a, b) = (l.body.resolve(l.posture), new.body.resolve(new.posture));
                    (a.stature - b.stature).abs() > distance
                        || (a.head_height - b.head_height).abs() > distance
                }
        }
    }
}

/// The `handover_policy` binary's `main`: [`crate::node_main`] with [`run`].
pub fn main() -> std::process::ExitCode {
    crate::node_main(NAME, run)
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, mut p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let clock = node.clock();
    let mut live = node
        .live_params::<Params>()
        .ok_or_else(|| NodeError::Config("live parameters".into()))?;
    let mut path = p.policy_path()?;
    let (mut policy, mut dmp) = load_policy(&path)?;
    let mut exploration = p.exploration().map_err(NodeError::Config)?;
    let mut rng = Rng::new(p.exploration_seed as u64);
    // one draw per task: its replans keep it
    let mut drawn: Option<(String, Vec<f64>)> = None;
    let sub =
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let publisher = node.publisher::<hsr_handover_msgs::hsr_handover_msgs::HandoverPlan>(
        "/handover/plan",
        qos::reliable(10),
    )?;
    node.log.info(format!(
        "policy {} version {} ({:?} features, DMP with {} basis functions){}",
        path.display(),
        policy.version(),
        policy.file.features,
        dmp.params().num_basis,
        if exploration.scale > 0.0 {
            format!(
                "; exploring at {:.2} of its Sigma within {:.0} mm of the mean hand-over point",
                exploration.scale,
                exploration.goal_box * 1e3
            )
        } else {
            String::new()
        }
    ));

    let task_sub = node.subscription::<HandoverTask>("/handover/task", qos::latched())?;
    let mut last_planned: Option<HandoverContext> = None;
    let mut last_hand: Option<Hand> = None;
    let mut last_refusal = String::new();
    let mut task: Option<HandoverTask> = None;
    let mut last_context: Option<ReceiverContext> = None;
    let mut contexts = pin!(sub.async_stream());
    let mut tasks = pin!(task_sub.async_stream());
    loop {
        let msg = tokio::select! {
            Some(m) = tasks.next() => {
                match m {
                    Ok((t, _)) => {
                        let changed = task.as_ref().map(|x| (&x.task_id, x.active)) != Some((&t.task_id, t.active));
                        if changed {
                            if t.active {
                                node.log.info(format!("hand-over task {}: planning for its receiver (fragility {:.2}, counter {})", t.task_id, t.fragility, t.counter_present));
                            }
                            last_planned = None;
                        }
                        task = t.active.then_some(t);
                    }
                    Err(e) => node.log.warn(format!("undecodable HandoverTask ignored: {e}")),
                }
                // plan for the context already known
                match last_context.clone() {
                    Some(c) => c,
                    None => continue,
                }
            }
            Some(m) = contexts.next() => match m {
                Ok((msg, _)) => msg,
                Err(e) => {
                    node.log.warn(format!("undecodable ReceiverContext ignored: {e}"));
                    continue;
                }
            },
            Ok(()) = live.changed() => {
                let q = live.borrow_and_update().clone();
                (p.replan_distance, p.min_confidence, p.plan_without_task) = (q.replan_distance, q.min_confidence, q.plan_without_task);
                node.log.info(format!("replan_distance {} m, min_confidence {}, plan_without_task {}", p.replan_distance, p.min_confidence, p.plan_without_task));
                match q.exploration() {
                    Ok(e) if e != exploration => {
                        exploration = e;
                        drawn = None;
                        node.log.info(format!("exploration {:.2} of Sigma within {:.0} mm", e.scale, e.goal_box * 1e3));
                    }
                    _ => {}
                }
                // (the parameter services checked the file as at start-up)
                match q.policy_path().and_then(|new| load_policy(&new).map(|l| (new, l))) {
                    Ok((new, (np, nd))) if new != path || np.version() != policy.version() => {
                        node.log.info(format!("policy {} version {} (was {} version {}): planning with it from now on", new.display(), np.version(), path.display(), policy.version()));
                        (path, policy, dmp) = (new, np, nd);
                        drawn = None;
                    }
                    Ok(_) => {}
                    Err(e) => node.log.error(format!("policy_file not taken: {e}")),
                }
                last_planned = None;
                match last_context.clone() {
                    Some(c) => c,
                    None => continue,
                }
            }
            else => break,
        };
        last_context = Some(msg.clone());
        let mut msg = msg;
        match (&task, p.plan_without_task) {
            (Some(t), _) => {
                msg.fragility = t.fragility;
                msg.counter_present = t.counter_present;
            }
            (None, true) => {}
            (None, false) => {
                let reason = "no hand-over task is active: not planning".to_string();
                if reason != last_refusal {
                    node.log.info(&reason);
                    last_refusal = reason;
                }
                continue;
            }
        }
        let (ctx, hand) = match to_context(&msg, p.min_confidence) {
            Ok(c) => c,
            Err(reason) => {
                if reason != last_refusal {
                    node.log.warn(format!("not planning: {reason}"));
                    last_refusal = reason;
                }
                // A lost receiver must be planned for afresh when it comes back.
                last_planned = None;
                continue;
            }
        };
        last_refusal.clear();
        let hand = hand.filter(|_| p.meet_hand);
        if !needs_replan(&last_planned, &ctx, p.replan_distance)
            && !hand_moved(&last_hand, &hand, p.replan_distance)
        {
            continue;
        }
        // The same plan code as `handover plan`, plus the task's exploration draw.
        let task_id = task.as_ref().map(|t| t.task_id.clone()).unwrap_or_default();
        let draw = match (&drawn, exploration.scale > 0.0) {
            (_, false) => Vec::new(),
            (Some((id, d)), true) if *id == task_id => d.clone(),
            (_, true) => {
                let d = policy
                    .mean_omega(&ctx)
                    .map(|mean| exploration.draw(&policy, &mean, &mut rng))
                    .unwrap_or_default();
                drawn = Some((task_id.clone(), d.clone()));
                d
            }
        };
        let planned = policy.plan_explored(&dmp, &ctx, &draw).and_then(|planned| {
            let meet = p.meet_hand().unwrap_or_default();
            Ok(match meet_hand::meet(&planned, &dmp, hand.as_ref(), &meet)? {
                Some(met) => {
                    let g = met.plan.motion.goal;
                    node.log.info(format!(
                        "the receiver holds out their hand: meeting it at ({:.3}, {:.3}, {:.3}) m instead of the policy's ({:.3}, {:.3}, {:.3}){}",
                        g.x, g.y, g.z, met.policy_goal.x, met.policy_goal.y, met.policy_goal.z,
                        if met.limited { format!(" (as far toward it as meet_hand_max_shift {:.2} m and the heights allow)", meet.max_shift) } else { String::new() }
                    ));
                    met.plan
                }
                None => planned,
            })
        });
        match planned {
            Ok(planned) => {
                let mut plan = planned.to_msg(
                    &policy,
                    msg.clone(),
                    Header::new(policy.file.frame.clone(), clock.stamp()),
                );
                plan.task_id = task_id;
                node.log.info(format!(
                    "plan for a {} receiver at ({:.2}, {:.2}): hand-over at ({:.3}, {:.3}, {:.3}) m, tau {:.2} s",
                    ctx.posture, ctx.receiver.x, ctx.receiver.y, plan.goal.x, plan.goal.y, plan.goal.z, plan.tau
                ));
                if let Err(e) = publisher.publish(plan) {
                    node.log.error(format!("plan publish failed: {e}"));
                    continue;
                }
                last_planned = Some(ctx);
                last_hand = hand;
            }
            Err(e) => node.log.error(format!("no plan for this context: {e}")),
        }
    }
    Ok(())
}
