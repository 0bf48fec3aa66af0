//! The robot's hand-overs as a learner sees them: episodes read from bags, checked, and
//! scored from what was measured.
//!
//! # The measured reward
//!
//! `R_measured = -(w_reach · reach_time + w_release · release_delay + w_not_taken · [NOT_TAKEN]
//! + w_rating · (5 - rating) / 4)`, with
//!
//! | term | measure | unit | default weight |
//! |---|---|---|---|
//! | reach | presenting → the receiver's pull (how long they took to reach for it) | s | 10 per s |
//! | release | the pull → the gripper command | s | 1 per s |
//! | not taken | the goal ended NOT_TAKEN (presented, nobody took it) | 1 | 10 |
//! | rating | an operator's rating (1 worst … 5 best), if one came | (5 − r) / 4 | 5 |
//!
//! The rehearsal terms of `params/training/train.yaml` that keep a motion smooth and within
//! the limits (jerk, counter clearance, slow-down by the limits, refusal — not the position,
//! shape and duration terms, whose targets are what the episodes replace) are added by
//! `improve.rs` for every sample it scores.
//!
//! # Which episodes are used
//!
//! Those of the policy being improved or of a version it was improved from (its
//! lineage: the reward model does not depend on the policy that drew a sample, so every
//! such episode teaches it; an episode of an unrelated policy — another DMP, another
//! training — is refused), of a known posture, with `omega` laid out as that policy's outputs, that
//! ended HANDED_OVER (with a reach time) or NOT_TAKEN. Other outcomes (no receiver, lost,
//! canceled, aborted, refused) say nothing about where the receiver wanted the object.
//! A goal recorded twice (a rating that came later) counts once, as its last record.

use std::path::Path;

use hsr_handover_msgs::hsr_handover_msgs::{ExecuteHandoverResult as R, HandoverEpisode};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::{
    io::bag::BagReader,
    perception::posture::Posture,
    policy::context::{body_from_labelled, HandoverContext},
};

/// The topic episodes are on.
pub const EPISODE_TOPIC: &str = "/handover/episodes";

/// Weights of the measured reward's terms (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutcomeWeights {
    pub reach: f64,
    pub release: f64,
    pub not_taken: f64,
    pub rating: f64,
}

impl Default for OutcomeWeights {
    fn default() -> Self {
        OutcomeWeights {
            reach: 10.0,
            release: 1.0,
            not_taken: 10.0,
            rating: 5.0,
        }
    }
}

/// An episode a learner can use.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    pub goal_id: String,
    pub context: HandoverContext,
    /// The executed meta-parameters (the policy's outputs order).
    pub omega: Vec<f64>,
    pub taken: bool,
    pub reach_time: f64,
    pub release_delay: f64,
    pub rating: Option<u8>,
}

impl Episode {
    /// `R_measured` (see the module docs).
    pub fn reward(&self, w: &OutcomeWeights) -> f64 {
        let mut cost = 0.0;
        if self.taken {
            cost += w.reach * self.reach_time;
            if self.release_delay.is_finite() {
                cost += w.release * self.release_delay;
            }
        } else {
            cost += w.not_taken;
        }
        if let Some(r) = self.rating {
            cost += w.rating * f64::from(HandoverEpisode::RATING_BEST.saturating_sub(r)) / 4.0;
        }
        -cost
    }
}

/// Why an episode is not used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refused {
    /// Where it came from (bag, and the goal or the message).
    pub what: String,
    pub why: String,
}

/// The episode as a learner sees it, for a policy of the versions `lineage` (its own, then
/// its ancestors') with outputs `labels`; or why it cannot be used.
pub fn usable(
    e: &HandoverEpisode,
    lineage: &[String],
    labels: &[String],
) -> Result<Episode, String> {
    if !lineage.contains(&e.policy_version) {
        return Err(if e.policy_version.is_empty() {
            "no plan was executed".into()
        } else {
            format!(
                "made by policy version {}, which is not {} or one it was improved from: no importance weight relates another policy's samples to this one's",
                e.policy_version,
                lineage.first().map_or("", String::as_str)
            )
        });
    }
    if e.omega_labels != labels || e.omega.len() != labels.len() {
        return Err(format!(
            "its omega is laid out as {:?}, the policy's outputs are {labels:?}",
            e.omega_labels
        ));
    }
    if e.omega.iter().any(|v| !v.is_finite()) {
        return Err("omega is not finite".into());
    }
    let posture = Posture::from_msg(e.context.posture).unwrap_or(Posture::Unknown);
    let c = &e.context;
    let context = HandoverContext {
        posture,
        receiver: Vector2::new(c.receiver_position.x, c.receiver_position.y),
        fragility: c.fragility,
        counter: c.counter_present,
        body: body_from_labelled(&c.context, &c.context_labels)
            .map_err(|e| format!("its context: {e}"))?,
    };
    context
        .validate()
        .map_err(|e| format!("its context: {e}"))?;
    if crate::policy::meet_hand::hand_from_labelled(&c.context, &c.context_labels)
        .map_err(|e| format!("its context: {e}"))?
        .is_some_and(|h| h.reaching_out)
    {
        return Err("the receiver held out their hand and was met there, not at the policy's point: it says nothing about where the policy should present".into());
    }
    let taken = match e.outcome {
        R::HANDED_OVER => true,
        R::NOT_TAKEN => false,
        o => {
            return Err(format!(
                "it ended {}, which says nothing about where the receiver wanted the object",
                R::outcome_name(o)
            ))
        }
    };
    if taken && !(e.reach_time.is_finite() && e.reach_time >= 0.0) {
        return Err("HANDED_OVER without a reach time (missing field)".into());
    }
    if e.rated
        && !(HandoverEpisode::RATING_WORST..=HandoverEpisode::RATING_BEST).contains(&e.rating)
    {
        return Err(format!("rating {} is not 1..5", e.rating));
    }
    Ok(Episode {
        goal_id: e.goal_id.clone(),
        context,
        omega: e.omega.clone(),
        taken,
        reach_time: e.reach_time,
        release_delay: e.release_delay,
        rating: e.rated.then_some(e.rating),
    })
}

/// The episodes of the bags at `paths` (the last record of each goal), and what could not
/// be read: a bag that cannot be opened, an episode topic of another type, a message that
/// does not decode are refused by name; every other message is kept.
pub fn read_bags(paths: &[&Path]) -> (Vec<HandoverEpisode>, Vec<Refused>) {
    let mut episodes: Vec<HandoverEpisode> = Vec::new();
    // where each goal's record is (a later record of a goal replaces it)
    let mut index: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut refused = Vec::new();
    for path in paths {
        let bag = path.display().to_string();
        let reader = match BagReader::open(path) {
            Ok(r) => r,
            Err(e) => {
                refused.push(Refused {
                    what: bag,
                    why: e.to_string(),
                });
                continue;
            }
        };
        let messages = match reader.topic(EPISODE_TOPIC) {
            Ok(t) if t.type_name != "hsr_handover_msgs/msg/HandoverEpisode" => {
                refused.push(Refused {
                    what: format!("{bag} {EPISODE_TOPIC}"),
                    why: format!(
                        "of type {}, not hsr_handover_msgs/msg/HandoverEpisode",
                        t.type_name
                    ),
                });
                continue;
            }
            Ok(_) => reader.topic_messages(EPISODE_TOPIC),
            Err(e) => Err(e),
        };
        let messages = match messages {
            Ok(m) => m,
            Err(e) => {
                refused.push(Refused {
                    what: bag,
                    why: e.to_string(),
                });
                continue;
            }
        };
        for m in messages {
            match m.and_then(|m| m.decode::<HandoverEpisode>().map(|e| (m.log_time_ns, e))) {
                Ok((_, e)) => match index.get(&e.goal_id).filter(|_| !e.goal_id.is_empty()) {
                    Some(&i) => episodes[i] = e,
                    None => {
                        index.insert(e.goal_id.clone(), episodes.len());
                        episodes.push(e);
                    }
                },
                Err(e) => refused.push(Refused {
                    what: format!("{bag} {EPISODE_TOPIC}"),
                    why: e.to_string(),
                }),
            }
        }
    }
    (episodes, refused)
}

/// The offered QoS of `/handover/episodes`: reliable, transient local, the last 100 (a
/// recorder that starts late still gets them).
pub const EPISODE_QOS: crate::io::bag::QosProfileDesc = crate::io::bag::QosProfileDesc {
    reliable: true,
    transient_local: true,
    depth: 100,
};

/// Writes `episodes` as a rosbag2 bag (MCAP) with one topic, `/handover/episodes`, each
/// logged at its header's stamp (or, unstamped, one second after the one before): what a
/// robot's recorder keeps, for `handover improve` and standard tools.
pub fn write_bag(
    episodes: &[HandoverEpisode],
    dir: &Path,
) -> Result<crate::io::bag::WrittenBag, crate::io::bag::BagError> {
    let mut w = crate::io::bag::BagWriter::create(dir)?;
    let topic = w.add_topic::<HandoverEpisode>(EPISODE_TOPIC, &EPISODE_QOS)?;
    let mut last = 0u64;
    for e in episodes {
        let stamp = u64::try_from(e.header.stamp.sec).unwrap_or(0) * 1_000_000_000
            + u64::from(e.header.stamp.nanosec);
        let t = if stamp > last {
            stamp
        } else {
            last + 1_000_000_000
        };
        w.write(topic, t, e)?;
        last = t;
    }
    w.finish()
}

/// Episodes of explored hand-overs without a robot, for tests and benchmarks of the
/// learner: `n` in all, over `contexts` in turn, each drawn with the full exploration of
/// `policy`. The receivers like the object at `offset` from where the policy puts it;
/// `outcome(d)` says what a receiver did with one presented `d` m from there: (result,
/// reach time, rating).
pub fn synthetic(
    policy: &crate::policy::upper_level::LinearPolicy,
    contexts: &[HandoverContext],
    n: usize,
    offset: nalgebra::Vector3<f64>,
    seed: u64,
    outcome: impl Fn(f64) -> (u8, f64, Option<u8>),
) -> Vec<HandoverEpisode> {
    use hsr_handover_msgs::{geometry_msgs::Point, hsr_handover_msgs::ReceiverContext};
    let explore = crate::policy::exploration::Exploration {
        scale: 1.0,
        ..Default::default()
    };
    let mut rng = crate::rng::Rng::new(seed);
    let ctxs = contexts;
    if ctxs.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let ctx = ctxs[k % ctxs.len()];
        let (Ok(mean), Ok(motion)) = (policy.mean_omega(&ctx), policy.motion(&ctx)) else {
            continue;
        };
        let preferred = motion.goal + offset;
        let draw = explore.draw(policy, &mean, &mut rng);
        let omega: Vec<f64> = mean.iter().zip(&draw).map(|(m, d)| m + d).collect();
        let Ok(executed) = policy.motion_of(&ctx, &omega) else {
            continue;
        };
        let goal = executed.goal;
        let (result, reach, rating) = outcome((goal - preferred).norm());
        out.push(HandoverEpisode {
            goal_id: format!("synthetic-{seed}-{k}"),
            policy_version: policy.version(),
            context: ReceiverContext {
                posture: ctx.posture.to_msg(),
                confidence: 1.0,
                receiver_position: Point::new(ctx.receiver.x, ctx.receiver.y, 0.9),
                ..Default::default()
            },
            omega_labels: policy.file.outputs.clone(),
            omega,
            exploration: draw,
            handover_point: Point::new(goal.x, goal.y, goal.z),
            outcome: result,
            reason: R::outcome_name(result).to_string(),
            reach_time: reach,
            release_delay: 0.1,
            rated: rating.is_some(),
            rating: rating.unwrap_or(0),
            ..Default::default()
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsr_handover_msgs::hsr_handover_msgs::ReceiverContext;

    pub(crate) fn record(version: &str, outcome: u8, reach: f64) -> HandoverEpisode {
        HandoverEpisode {
            goal_id: "g".into(),
            policy_version: version.into(),
            context: ReceiverContext {
                posture: ReceiverContext::POSTURE_STANDING,
                receiver_position: hsr_handover_msgs::geometry_msgs::Point::new(1.0, 0.0, 0.9),
                ..Default::default()
            },
            omega_labels: vec!["goal_x".into(), "goal_y".into()],
            omega: vec![0.4, 0.0],
            outcome,
            reach_time: reach,
            release_delay: 0.1,
            ..Default::default()
        }
    }

    #[test]
    fn what_is_used_and_what_is_refused_with_why() {
        let labels = vec!["goal_x".to_string(), "goal_y".to_string()];
        let lineage = vec!["v1".to_string(), "v0".to_string()];
        let e = usable(&record("v1", R::HANDED_OVER, 0.5), &lineage, &labels).unwrap();
        let w = OutcomeWeights::default();
        assert!((e.reward(&w) - -(5.0 + 0.1)).abs() < 1e-12);
        let not = usable(&record("v1", R::NOT_TAKEN, f64::NAN), &lineage, &labels).unwrap();
        assert!(usable(&record("v0", R::HANDED_OVER, 0.5), &lineage, &labels).is_ok());
        assert_eq!(not.reward(&w), -10.0);
        let why = |e: HandoverEpisode| usable(&e, &lineage, &labels).unwrap_err();
        assert!(why(record("x9", R::HANDED_OVER, 0.5)).contains("importance weight"));
        assert!(why(record("v1", R::CANCELED, 0.5)).contains("CANCELED"));
        assert!(why(record("v1", R::HANDED_OVER, f64::NAN)).contains("missing field"));
        let mut e = record("v1", R::HANDED_OVER, 0.5);
        e.omega_labels = vec!["tau".into()];
        assert!(why(e).contains("laid out"));
        let mut e = record("v1", R::HANDED_OVER, 0.5);
        e.context.posture = 0;
        assert!(why(e).contains("context"));
        // met at a hand held out: not the policy's point; a hand seen but not held out is
        let hand = |reaching: f64| {
            let mut e = record("v1", R::HANDED_OVER, 0.5);
            let labels = crate::policy::context::CONTEXT_LABELS
                .iter()
                .chain(&crate::policy::meet_hand::HAND_LABELS);
            e.context.context_labels = labels.map(|l| l.to_string()).collect();
            e.context.context = vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.7, f64::NAN];
            e.context.context.extend([0.6, 0.0, 1.0, reaching]);
            e
        };
        assert!(why(hand(1.0)).contains("held out their hand"));
        assert!(usable(&hand(0.0), &lineage, &labels).is_ok());
        // a rating counts: the best adds nothing, the worst its whole weight
        let mut e = record("v1", R::HANDED_OVER, 0.5);
        (e.rated, e.rating) = (true, 1);
        let r = usable(&e, &lineage, &labels).unwrap().reward(&w);
        assert!((r - -(5.0 + 0.1 + 5.0)).abs() < 1e-12);
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("hsr_episodes_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// An episode as the shipped policy's executor writes it (its 7 outputs), with the
    /// fields a real hand-over fills.
    fn realistic(k: usize) -> HandoverEpisode {
        let labels: Vec<String> = [
            "goal_x",
            "goal_y",
            "goal_z",
            "tau",
            "dw_z_0-9",
            "dw_z_10-25",
            "dw_z_26-40",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        HandoverEpisode {
            goal_id: format!("{k:032x}"),
            omega: (0..labels.len()).map(|i| (i * k) as f64 * 1e-3).collect(),
            exploration: (0..labels.len()).map(|i| i as f64 * 1e-4).collect(),
            omega_labels: labels,
            reason: "the receiver took the object".into(),
            approach_time: 3.1,
            retract_time: 2.0,
            total_time: 9.2,
            peak_pull_force: 5.2,
            ..record("f4be868bea99", R::HANDED_OVER, 0.8)
        }
    }

    #[test]
    fn ten_thousand_episodes_fit_in_fifty_megabytes_of_bag_and_read_back() {
        let dir = scratch("10k");
        let episodes: Vec<HandoverEpisode> = (0..10_000).map(realistic).collect();
        let written = write_bag(&episodes, &dir).unwrap();
        let bytes = std::fs::metadata(&written.mcap_path).unwrap().len();
        println!("10,000 episodes: {:.1} MB", bytes as f64 / 1e6);
        assert!(bytes <= 50_000_000, "{bytes} bytes");
        let (back, refused) = read_bags(&[dir.as_path()]);
        assert!(refused.is_empty(), "{refused:?}");
        assert_eq!(back, episodes);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_corrupt_or_foreign_episode_is_refused_by_name_and_nothing_else_is_lost() {
        use crate::io::bag::BagWriter;
        let dir = scratch("corrupt");
        let mut w = BagWriter::create(&dir).unwrap();
        let t = w
            .add_topic::<HandoverEpisode>(EPISODE_TOPIC, &EPISODE_QOS)
            .unwrap();
        for k in 0..5 {
            w.write(t, 1_000 + k, &realistic(k as usize)).unwrap();
        }
        // a message cut short in the middle of the bag
        let mut bytes = crate::io::bag::cdr_encode(&realistic(9)).unwrap();
        bytes.truncate(bytes.len() / 2);
        w.write_raw(t, 2_000, &bytes).unwrap();
        for k in 5..8 {
            w.write(t, 3_000 + k, &realistic(k as usize)).unwrap();
        }
        w.finish().unwrap();
        let (back, refused) = read_bags(&[dir.as_path()]);
        assert_eq!(back.len(), 8, "every good episode is kept");
        assert_eq!(refused.len(), 1, "{refused:?}");
        assert!(
            refused[0].what.contains(&dir.display().to_string())
                && refused[0].what.contains(EPISODE_TOPIC)
        );
        // a bag whose /handover/episodes is of another type, and one that is no bag
        let foreign = scratch("foreign");
        let mut w = BagWriter::create(&foreign).unwrap();
        let t = w
            .add_topic::<hsr_handover_msgs::std_msgs::String>(EPISODE_TOPIC, &EPISODE_QOS)
            .unwrap();
        w.write(
            t,
            1,
            &hsr_handover_msgs::std_msgs::String { data: "hi".into() },
        )
        .unwrap();
        w.finish().unwrap();
        let missing = scratch("missing");
        let (back, refused) = read_bags(&[dir.as_path(), foreign.as_path(), missing.as_path()]);
        assert_eq!(back.len(), 8);
        assert!(
            refused
                .iter()
                .any(|r| r.what.contains("foreign") && r.why.contains("std_msgs/msg/String")),
            "{refused:?}"
        );
        assert!(
            refused.iter().any(|r| r.what.contains("missing")),
            "{refused:?}"
        );
        for d in [dir, foreign] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}
