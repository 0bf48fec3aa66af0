//! `handover_policy`: receiver context → hand-over plan.
//!
//! Subscribes to `/handover/receiver_context` (`hsr_handover_msgs/msg/ReceiverContext`) and
//! publishes `/handover/plan` (`hsr_handover_msgs/msg/HandoverPlan`, reliable) whenever the
//! context calls for a new motion: the posture changed, the receiver moved more than
//! `replan_distance`, or fragility/counter changed. The plan is the policy's mean
//! `a + A phi(c)` applied to the demonstrated DMP (`hsr_handover::policy::upper_level`). Unknown postures,
//! low confidence and malformed contexts are never planned for (logged once per change).

use std::{path::PathBuf, pin::pin};

use futures::StreamExt;
use hsr_handover::{
    perception::posture::Posture, policy::context::HandoverContext,
    policy::upper_level::LinearPolicy, skill::dmp::PositionDmp,
};
use hsr_handover_msgs::{hsr_handover_msgs::ReceiverContext, std_msgs::Header};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::{
    convert::stamp_now,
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
    /// Policy file (`policy.rs` format); empty = the suite's default `params/models/handover_policy.yaml`.
    pub policy_file: String,
    /// Re-plan when the receiver moved more than this (m).
    pub replan_distance: f64,
    /// Ignore contexts below this posture confidence.
    pub min_confidence: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            policy_file: String::new(),
            replan_distance: 0.15,
            min_confidence: 0.5,
        }
    }
}

/// The suite's default policy file (in the source tree).
pub fn default_policy_path() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../params/models/handover_policy.yaml"
    ))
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

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let path = if p.policy_file.is_empty() {
        default_policy_path()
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

    let mut last_planned: Option<HandoverContext> = None;
    let mut last_refusal = String::new();
    let mut stream = pin!(sub.async_stream());
    while let Some(m) = stream.next().await {
        let msg = match m {
            Ok((msg, _)) => msg,
            Err(e) => {
                node.log
                    .warn(format!("undecodable ReceiverContext ignored: {e}"));
                continue;
            }
        };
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
                let plan = d.to_plan_msg(
                    msg.clone(),
                    Header::new(policy.file.frame.clone(), stamp_now()),
                );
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
