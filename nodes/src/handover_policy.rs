//! `handover_policy`: receiver context → hand-over plan.
//!
//! Subscribes to `/handover/receiver_context` (`hsr_handover_msgs/msg/ReceiverContext`) and
//! `/handover/task` (`hsr_handover_msgs/msg/HandoverTask`, transient-local) and publishes
//! `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`, reliable) for the active task
//! whenever the context calls for a new motion: a new task, the posture changed or the
//! receiver moved more than `replan_distance`. The task gives the object's fragility and
//! the counter; the plan carries the task's id. The plan is the policy's mean
//! `a + A phi(c)` applied to the demonstrated DMP (`hsr_handover::policy::upper_level`).
//! Without an active task nothing is planned (`plan_without_task: true` plans for every
//! context with the context's own fragility and counter). Unknown postures, low confidence
//! and malformed contexts are never planned for (logged once per change).

use std::{path::PathBuf, pin::pin};

use futures::StreamExt;
use hsr_handover::{
    perception::posture::Posture, policy::context::HandoverContext,
    policy::upper_level::LinearPolicy, skill::dmp::PositionDmp,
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
        }
    }
}

impl crate::ros::NodeParams for Params {
    fn thread_priority(&self) -> i64 {
        self.thread_priority
    }
    const FILE: &'static str = include_str!("../../params/handover_policy.yaml");
    const LIVE: &'static [&'static str] =
        &["replan_distance", "min_confidence", "plan_without_task"];
    fn check(&self) -> Result<(), String> {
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

/// Why a context message cannot be planned for.
fn to_context(msg: &ReceiverContext, min_confidence: f64) -> Result<HandoverContext, String> {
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
    };
    ctx.validate().map_err(|e| e.to_string())?;
    Ok(ctx)
}

fn needs_replan(last: &Option<HandoverContext>, new: &HandoverContext, distance: f64) -> bool {
    match last {
        None => true,
        Some(l) => {
            l.posture != new.posture
                || (l.receiver - new.receiver).norm() > distance
                || (l.fragility - new.fragility).abs() > 1e-6
                || l.counter != new.counter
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
    let path = if p.policy_file.is_empty() {
        default_policy_path().map_err(|e| NodeError::Config(e.to_string()))?
    } else {
        PathBuf::from(&p.policy_file)
    };
    let (policy, dmp) = load_policy(&path)?;
    let sub =
        node.subscription::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    let publisher = node.publisher::<hsr_handover_msgs::hsr_handover_msgs::HandoverPlan>(
        "/handover/plan",
        qos::reliable(10),
    )?;
    node.log.info(format!(
        "policy {} ({:?} features, DMP with {} basis functions)",
        path.display(),
        policy.file.features,
        dmp.params().num_basis
    ));

    let task_sub = node.subscription::<HandoverTask>("/handover/task", qos::latched())?;
    let mut last_planned: Option<HandoverContext> = None;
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
        let ctx = match to_context(&msg, p.min_confidence) {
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
        if !needs_replan(&last_planned, &ctx, p.replan_distance) {
            continue;
        }
        // The same plan code as `handover plan`.
        match policy.plan(&dmp, &ctx) {
            Ok(planned) => {
                let d = planned.dmp;
                let mut plan = d.to_plan_msg(
                    msg.clone(),
                    Header::new(policy.file.frame.clone(), clock.stamp()),
                );
                plan.task_id = task.as_ref().map(|t| t.task_id.clone()).unwrap_or_default();
                node.log.info(format!(
                    "plan for a {} receiver at ({:.2}, {:.2}): hand-over at ({:.3}, {:.3}, {:.3}) m, tau {:.2} s",
                    ctx.posture, ctx.receiver.x, ctx.receiver.y, plan.goal.x, plan.goal.y, plan.goal.z, plan.tau
                ));
                if let Err(e) = publisher.publish(plan) {
                    node.log.error(format!("plan publish failed: {e}"));
                    continue;
                }
                last_planned = Some(ctx);
            }
            Err(e) => node.log.error(format!("no plan for this context: {e}")),
        }
    }
    Ok(())
}
