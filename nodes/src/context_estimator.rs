//! `context_estimator`: person detections → the receiver context.
//!
//! Subscribes (best-effort, sensor QoS) to `detections_2d_topic` (default
//! `/person_detections`, `vision_msgs/msg/Detection2DArray`) and/or `detections_3d_topic`
//! (`/person_detections_3d`, `vision_msgs/msg/Detection3DArray` in `robot_frame`); publishes
//! `context_topic` (`/handover/receiver_context`, `hsr_handover_msgs/msg/ReceiverContext`,
//! reliable) on every posture change and at `publish_rate_hz`, stamped with the detection it
//! came from. The estimation itself is `hsr_handover::perception::estimation` (receiver choice
//! and id tracking, censored/occluded box evidence, hysteresis in kappa and time, unknown when
//! stale or when the sources disagree); this node only moves messages and time into it.
//!
//! With `input: ros4hri` or `both` it also reads ROS4HRI (REP 155): `bodies_tracked_topic`
//! (`/humans/bodies/tracked`, `hri_msgs/msg/IdsList`), and for each tracked body, subscribed
//! as it appears and dropped as it goes, `/humans/bodies/<id>/posture`
//! (`hri_msgs/msg/BodyPosture`); the body frames (`body_<id>`, `head_<id>`) come from `/tf`
//! and `/tf_static` (`hsr_handover::perception::ros4hri`). Both best-effort except the TF
//! topics, which are subscribed as tf2's listener does (reliable, depth 100; latched).

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::{
    perception::estimation::{
        CameraParams, ContextEstimator, Estimate, EstimatorParams, EvidenceParams, FilterParams,
        Status,
    },
    perception::posture::{Posture, PostureThresholds},
    perception::ros4hri::{Bodies, Ros4HriParams},
    perception::tracker::TrackingParams,
    policy::context::{HandoverContext, CONTEXT_LABELS},
    policy::meet_hand::{hand_entries, Hand, HAND_LABELS},
};
use hsr_handover_msgs::{
    geometry_msgs::Point,
    hri_msgs::{BodyPosture, IdsList},
    hsr_handover_msgs::ReceiverContext,
    std_msgs::Header,
    tf2_msgs::TFMessage,
    vision_msgs::{Detection2DArray, Detection3DArray},
};
use serde::{Deserialize, Serialize};

use crate::{
    ros::{qos, DdsOptions, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "context_estimator";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "context_estimator";

/// Parameters (`params/context_estimator.yaml`); the estimator's are documented in
/// `hsr_handover::perception::estimation`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Image detections (`vision_msgs/msg/Detection2DArray`).
    pub detections_2d_topic: String,
    /// Robot-frame detections (`vision_msgs/msg/Detection3DArray`).
    pub detections_3d_topic: String,
    /// Output (`hsr_handover_msgs/msg/ReceiverContext`).
    pub context_topic: String,
    /// Only detections with a hypothesis of this class count.
    pub class_id: String,
    /// Minimum hypothesis score.
    pub min_score: f64,
    /// Use the 2-D and/or 3-D detection topics.
    pub use_2d: bool,
    pub use_3d: bool,
    /// `detections` (the vision_msgs topics, as `use_2d` / `use_3d` say), `ros4hri` (REP 155
    /// bodies only) or `both`.
    pub input: String,
    /// REP 155's list of tracked bodies; each body's topics are `<its namespace>/<id>/…`.
    pub bodies_tracked_topic: String,
    /// How ROS4HRI input counts (`hsr_handover::perception::ros4hri`).
    pub ros4hri: Ros4HriParams,
    /// Frame of the 3-D detections and of the published receiver position.
    pub robot_frame: String,
    /// Posture thresholds on kappa = height / width (spec §2).
    pub thresholds: PostureThresholds,
    pub filter: FilterParams,
    pub evidence: EvidenceParams,
    pub camera: CameraParams,
    pub tracking: TrackingParams,
    /// Periodic publication rate (Hz).
    pub publish_rate_hz: f64,
    /// Object/situation fragility in [0, 1] (set by the operator for the object at hand).
    pub fragility: f64,
    /// A counter between robot and receiver.
    pub counter_present: bool,
    /// `SCHED_FIFO` priority of the node's process (1..=99; 0 = the normal scheduler), read at
    /// start-up; see the nodes' `ros::realtime`.
    pub thread_priority: i64,
}

impl Default for Params {
    fn default() -> Self {
        let e = EstimatorParams::default();
        Params {
            thread_priority: 0,
            detections_2d_topic: "/person_detections".into(),
            detections_3d_topic: "/person_detections_3d".into(),
            context_topic: "/handover/receiver_context".into(),
            class_id: e.class_id,
            min_score: e.min_score,
            use_2d: e.use_2d,
            use_3d: e.use_3d,
            input: "detections".into(),
            bodies_tracked_topic: "/humans/bodies/tracked".into(),
            ros4hri: e.ros4hri,
            robot_frame: e.robot_frame,
            thresholds: e.thresholds,
            filter: e.filter,
            evidence: e.evidence,
            camera: e.camera,
            tracking: e.tracking,
            publish_rate_hz: 5.0,
            fragility: 0.0,
            counter_present: false,
        }
    }
}

impl Params {
    /// The estimator's share of the parameters.
    pub fn estimator(&self) -> EstimatorParams {
        EstimatorParams {
            class_id: self.class_id.clone(),
            min_score: self.min_score,
            use_2d: self.use_2d && self.input != "ros4hri",
            use_3d: self.use_3d && self.input != "ros4hri",
            use_ros4hri: self.input != "detections",
            ros4hri: self.ros4hri,
            robot_frame: self.robot_frame.clone(),
            thresholds: self.thresholds,
            filter: self.filter,
            evidence: self.evidence,
            camera: self.camera.clone(),
            tracking: self.tracking,
        }
    }
}

impl crate::ros::NodeParams for Params {
    fn thread_priority(&self) -> i64 {
        self.thread_priority
    }
    const FILE: &'static str = include_str!("../../params/context_estimator.yaml");
    const LIVE: &'static [&'static str] = &["publish_rate_hz", "fragility", "counter_present"];
    fn check(&self) -> Result<(), String> {
        if !(self.publish_rate_hz.is_finite() && self.publish_rate_hz > 0.0) {
            return Err(format!(
                "publish_rate_hz must be > 0, got {}",
                self.publish_rate_hz
            ));
        }
        if !["detections", "ros4hri", "both"].contains(&self.input.as_str()) {
            return Err(format!(
                "input must be detections, ros4hri or both, got {:?}",
                self.input
            ));
        }
        if self.input != "detections" && !self.bodies_tracked_topic.ends_with("/tracked") {
            return Err(format!(
                "bodies_tracked_topic must end in /tracked (REP 155: the bodies' topics are its siblings), got {:?}",
                self.bodies_tracked_topic
            ));
        }
        if !(0.0..=1.0).contains(&self.fragility) {
            return Err(format!(
                "fragility must be in [0, 1], got {}",
                self.fragility
            ));
        }
        ContextEstimator::new(self.estimator())
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn range(name: &str) -> Option<(f64, f64)> {
        match name {
            "publish_rate_hz" => Some((0.1, 100.0)),
            "fragility" => Some((0.0, 1.0)),
            _ => None,
        }
    }
}

/// The `context_estimator` binary's `main`: [`crate::node_main`] with [`run`].
pub fn main() -> std::process::ExitCode {
    crate::node_main(NAME, run)
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, mut p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    let mut live = node
        .live_params::<Params>()
        .ok_or_else(|| NodeError::Config("live parameters".into()))?;
    let ep = p.estimator();
    let mut est =
        ContextEstimator::new(ep.clone()).map_err(|e| NodeError::Config(e.to_string()))?;
    let sub2 = node.subscription::<Detection2DArray>(&p.detections_2d_topic, qos::sensor())?;
    let sub3 = node.subscription::<Detection3DArray>(&p.detections_3d_topic, qos::sensor())?;
    let publisher = node.publisher::<ReceiverContext>(&p.context_topic, qos::reliable(10))?;
    // ROS4HRI: the tracked list and the TF tree here; each body's posture topic in a task of
    // its own, started as the body appears and ended as it goes, forwarding into `posture_rx`
    let bodies_ns = node
        .resolve(&p.bodies_tracked_topic)
        .trim_end_matches("/tracked")
        .to_string();
    let (tracked, tf, tf_static) = if ep.use_ros4hri {
        (
            Some(node.subscription::<IdsList>(&p.bodies_tracked_topic, qos::sensor())?),
            Some(node.subscription::<TFMessage>("/tf", qos::reliable(100))?),
            Some(node.subscription::<TFMessage>("/tf_static", qos::latched())?),
        )
    } else {
        (None, None, None)
    };
    let (posture_tx, mut posture_rx) = tokio::sync::mpsc::channel::<(String, BodyPosture)>(64);
    let mut posture_tasks: std::collections::HashMap<String, tokio::task::JoinHandle<()>> =
        Default::default();
    let mut bodies = Bodies::default();
    let mut sources: Vec<String> = [
        (ep.use_2d, &p.detections_2d_topic),
        (ep.use_3d, &p.detections_3d_topic),
        (ep.use_ros4hri, &p.bodies_tracked_topic),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .map(|(_, t)| node.resolve(t))
    .collect();
    if ep.use_ros4hri {
        sources.push(format!("{bodies_ns}/<id>/posture, /tf"));
    }
    let class = if ep.use_2d || ep.use_3d {
        format!(" (detections of class {:?})", p.class_id)
    } else {
        String::new()
    };
    node.log.info(format!(
        "estimating the receiver context from {}{class}",
        sources.join(" and "),
    ));

    let clock = node.clock();
    let mut s2 = pin!(sub2.async_stream());
    let mut s3 = pin!(sub3.async_stream());
    let mut s_tracked =
        pin!(futures::stream::iter(tracked.as_ref()).flat_map(|s| s.async_stream()));
    let mut s_tf = pin!(futures::stream::iter(tf.as_ref()).flat_map(|s| s.async_stream()));
    let mut s_tf_static =
        pin!(futures::stream::iter(tf_static.as_ref()).flat_map(|s| s.async_stream()));
    let mut last_tf_refusal = String::new();
    let mut tick = clock.ticker(std::time::Duration::from_secs_f64(1.0 / p.publish_rate_hz));
    let mut last_input_error = String::new();
    let mut last: Option<Estimate> = None;
    loop {
        let mut periodic = false;
        let update = tokio::select! {
            Some(m) = s2.next(), if ep.use_2d => match m {
                Ok((msg, _)) => est.update_2d(clock.span_secs(), &msg),
                Err(e) => { node.log.warn(format!("undecodable Detection2DArray ignored: {e}")); continue; }
            },
            Some(m) = s3.next(), if ep.use_3d => match m {
                Ok((msg, _)) => est.update_3d(clock.span_secs(), &msg),
                Err(e) => { node.log.warn(format!("undecodable Detection3DArray ignored: {e}")); continue; }
            },
            Some(m) = s_tracked.next() => match m {
                Ok((msg, _)) => {
                    let (appeared, gone, bad) = bodies.set_tracked(&msg);
                    if !bad.is_empty() {
                        node.log.warn(format!("tracked body ids that cannot name a topic ignored: {bad:?}"));
                    }
                    for id in gone {
                        if let Some(task) = posture_tasks.remove(&id) {
                            task.abort();
                        }
                        node.log.info(format!("body {id} no longer tracked"));
                    }
                    for id in appeared {
                        let topic = format!("{bodies_ns}/{id}/posture");
                        match node.subscription::<BodyPosture>(&topic, qos::sensor()) {
                            Ok(sub) => {
                                let tx = posture_tx.clone();
                                let body = id.clone();
                                posture_tasks.insert(id.clone(), tokio::spawn(async move {
                                    let mut stream = pin!(sub.async_stream());
                                    while let Some(m) = stream.next().await {
                                        if let Ok((msg, _)) = m {
                                            if tx.send((body.clone(), msg)).await.is_err() {
                                                break;
                                            }
                                        }
                                    }
                                }));
                                node.log.info(format!("body {id} tracked: following {topic}"));
                            }
                            Err(e) => node.log.warn(format!("body {id}: cannot subscribe to {topic}: {e}")),
                        }
                    }
                    est.update_bodies(clock.span_secs(), &bodies.bodies(clock.now_secs(), &p.robot_frame, &p.ros4hri))
                }
                Err(e) => { node.log.warn(format!("undecodable IdsList ignored: {e}")); continue; }
            },
            Some((id, msg)) = posture_rx.recv() => {
                bodies.set_posture(&id, &msg);
                est.update_bodies(clock.span_secs(), &bodies.bodies(clock.now_secs(), &p.robot_frame, &p.ros4hri))
            },
            Some(m) = s_tf.next() => match m {
                Ok((msg, _)) => {
                    let refused = bodies.add_tf(&msg, false);
                    if let Some(r) = refused.first().filter(|r| **r != last_tf_refusal) {
                        node.log.warn(format!("/tf transform refused: {r}"));
                        last_tf_refusal = r.clone();
                    }
                    est.update_bodies(clock.span_secs(), &bodies.bodies(clock.now_secs(), &p.robot_frame, &p.ros4hri))
                }
                Err(e) => { node.log.warn(format!("undecodable TFMessage ignored: {e}")); continue; }
            },
            Some(m) = s_tf_static.next() => match m {
                Ok((msg, _)) => {
                    for r in bodies.add_tf(&msg, true) {
                        node.log.warn(format!("/tf_static transform refused: {r}"));
                    }
                    continue;
                }
                Err(e) => { node.log.warn(format!("undecodable TFMessage ignored: {e}")); continue; }
            },
            _ = tick.tick() => { periodic = true; est.tick(clock.span_secs()) },
            Ok(()) = live.changed() => {
                let q = live.borrow_and_update().clone();
                if q.publish_rate_hz != p.publish_rate_hz {
                    tick = clock.ticker(std::time::Duration::from_secs_f64(1.0 / q.publish_rate_hz));
                }
                (p.publish_rate_hz, p.fragility, p.counter_present) = (q.publish_rate_hz, q.fragility, q.counter_present);
                node.log.info(format!("publishing at {} Hz, fragility {}, counter {}", p.publish_rate_hz, p.fragility, p.counter_present));
                continue;
            }
        };
        // a wrong set-up the estimator noticed (and worked around), said once each
        for w in est.take_warnings() {
            node.log.warn(w);
        }
        let u = match update {
            Ok(u) => {
                last_input_error.clear();
                u
            }
            Err(e) => {
                let e = e.to_string();
                if e != last_input_error {
                    node.log.warn(format!("detections ignored: {e}"));
                    last_input_error = e;
                }
                continue;
            }
        };
        if u.changed {
            log_change(&node, last.as_ref(), &u.estimate, &p);
        }
        if u.changed || periodic {
            let msg = context_msg(&p, &u.estimate);
            if let Err(e) = publisher.publish(msg) {
                node.log
                    .warn(format!("receiver context publish failed: {e}"));
            }
        }
        last = Some(u.estimate);
    }
}

fn log_change(node: &RosNode, before: Option<&Estimate>, now: &Estimate, p: &Params) {
    match now.status {
        Status::NoReceiver if before.is_some_and(|b| b.status != Status::NoReceiver) => {
            node.log.warn(format!(
                "receiver not seen for {:.1} s: lost, posture unknown",
                p.filter.stale_timeout
            ))
        }
        Status::Disagreement => node.log.warn(format!(
            "2-D and 3-D detections disagree for {:.1} s: posture unknown",
            p.filter.disagreement_timeout
        )),
        Status::Acquiring if now.posture == Posture::Unknown => node.log.info(format!(
            "receiver {} in view: estimating the posture",
            now.receiver_id.as_deref().unwrap_or("?")
        )),
        _ => node.log.info(format!(
            "receiver {}: {} (confidence {:.2})",
            now.receiver_id.as_deref().unwrap_or("?"),
            now.posture,
            now.confidence
        )),
    }
}

/// The published message for an estimate.
pub fn context_msg(p: &Params, e: &Estimate) -> ReceiverContext {
    let pos = e.position.unwrap_or([f64::NAN; 3]);
    // the policy's context vector (empty when it cannot be planned for: unknown posture,
    // no receiver position)
    let context = HandoverContext {
        posture: e.posture,
        receiver: nalgebra::Vector2::new(pos[0], pos[1]),
        fragility: p.fragility,
        counter: p.counter_present,
        body: hsr_handover::policy::context::Body {
            stature: e.stature,
            head_height: e.head_height,
        },
    }
    .vector()
    .map(|c| c.to_vec())
    .unwrap_or_default();
    // the receiver's hand after the policy's entries (hsr_handover::policy::meet_hand)
    let hand = e.hand.map(|(w, reaching_out)| Hand {
        position: nalgebra::Vector3::new(w[0], w[1], w[2]),
        reaching_out,
    });
    let (mut context, mut context_labels) = (context, Vec::new());
    if !context.is_empty() {
        context.extend(hand_entries(hand.as_ref()));
        context_labels = CONTEXT_LABELS
            .iter()
            .chain(&HAND_LABELS)
            .map(|s| s.to_string())
            .collect();
    }
    let confidence = if e.posture == Posture::Unknown {
        0.0
    } else {
        e.confidence as f32
    };
    ReceiverContext {
        header: Header::new(p.robot_frame.clone(), e.stamp),
        posture: e.posture.to_msg(),
        confidence,
        receiver_position: Point {
            x: pos[0],
            y: pos[1],
            z: pos[2],
        },
        fragility: p.fragility,
        counter_present: p.counter_present,
        context,
        context_labels,
    }
}
