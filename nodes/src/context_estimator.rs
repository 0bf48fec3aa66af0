//! `context_estimator`: person detections → the receiver context.
//!
//! Subscribes (best-effort, sensor QoS) to `/person_detections`
//! (`vision_msgs/msg/Detection2DArray`) and `/person_detections_3d`
//! (`vision_msgs/msg/Detection3DArray`); publishes `/handover/receiver_context`
//! (`hsr_handover_msgs/msg/ReceiverContext`, reliable) on every posture change and at
//! `publish_rate_hz`. Posture comes from the box ratio (`hsr_handover::posture`), filtered over
//! a window; the receiver position from the nearest 3-D person box. With no detection for
//! `stale_timeout` seconds the posture becomes unknown.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::{
    context::CONTEXT_LABELS,
    posture::{classify_box, Posture, PostureFilter, PostureThresholds},
};
use hsr_handover_msgs::{
    geometry_msgs::Point,
    hsr_handover_msgs::ReceiverContext,
    std_msgs::Header,
    vision_msgs::{Detection2DArray, Detection3DArray},
};
use serde::{Deserialize, Serialize};

use crate::{
    convert::{now_secs, stamp_now},
    ros::{qos, DdsOptions, RosArgs, RosNode},
    NodeError,
};

pub const NAME: &str = "context_estimator";
/// The node's params file in `params/`.
pub const PARAMS_FILE: &str = "context_estimator";

/// Parameters (`params/context_estimator.yaml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Only detections with a hypothesis of this class count.
    pub class_id: String,
    /// Minimum hypothesis score.
    pub min_score: f64,
    /// Posture thresholds on kappa = height / width (spec §2).
    pub thresholds: PostureThresholds,
    /// Frames in the majority-vote window.
    pub filter_window: usize,
    /// Fraction of the window a new posture needs before it is reported.
    pub switch_fraction: f64,
    /// Seconds without detections before the receiver counts as lost (posture unknown).
    pub stale_timeout: f64,
    /// Periodic publication rate (Hz).
    pub publish_rate_hz: f64,
    /// Frame of the 3-D detections / receiver position (the policy's frame).
    pub robot_frame: String,
    /// Object/situation fragility in [0, 1] (set by the operator for the object at hand).
    pub fragility: f64,
    /// A counter between robot and receiver.
    pub counter_present: bool,
    /// Use the 2-D and/or 3-D detection topics.
    pub use_2d: bool,
    pub use_3d: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            class_id: "person".into(),
            min_score: 0.3,
            thresholds: PostureThresholds::default(),
            filter_window: 7,
            switch_fraction: 0.7,
            stale_timeout: 1.0,
            publish_rate_hz: 5.0,
            robot_frame: "base_footprint".into(),
            fragility: 0.0,
            counter_present: false,
            use_2d: true,
            use_3d: true,
        }
    }
}

/// One frame's view of the receiver.
#[derive(Debug, Clone, Copy)]
struct Observation {
    posture: Posture,
    position: Option<[f64; 3]>,
}

fn has_class(
    results: &[hsr_handover_msgs::vision_msgs::ObjectHypothesisWithPose],
    class: &str,
    min_score: f64,
) -> bool {
    results.iter().any(|h| {
        h.hypothesis.class_id == class
            && h.hypothesis.score.is_finite()
            && h.hypothesis.score >= min_score
    })
}

/// The nearest person in a 3-D array (ignoring malformed boxes).
fn observe_3d(msg: &Detection3DArray, p: &Params) -> Option<Observation> {
    msg.detections
        .iter()
        .filter(|d| has_class(&d.results, &p.class_id, p.min_score))
        .filter(|d| {
            let c = &d.bbox.center.position;
            let s = &d.bbox.size;
            [c.x, c.y, c.z, s.x, s.y, s.z].iter().all(|v| v.is_finite())
                && s.x > 0.0
                && s.y > 0.0
                && s.z > 0.0
        })
        .min_by(|a, b| {
            let da = a.bbox.center.position.x.hypot(a.bbox.center.position.y);
            let db = b.bbox.center.position.x.hypot(b.bbox.center.position.y);
            da.total_cmp(&db)
        })
        .map(|d| {
            let s = &d.bbox.size;
            let c = &d.bbox.center.position;
            Observation {
                posture: classify_box(s.z, s.x.max(s.y), &p.thresholds),
                position: Some([c.x, c.y, c.z]),
            }
        })
}

/// The largest person box in a 2-D array.
fn observe_2d(msg: &Detection2DArray, p: &Params) -> Option<Observation> {
    msg.detections
        .iter()
        .filter(|d| has_class(&d.results, &p.class_id, p.min_score))
        .filter(|d| {
            d.bbox.size_x.is_finite()
                && d.bbox.size_y.is_finite()
                && d.bbox.size_x > 0.0
                && d.bbox.size_y > 0.0
        })
        .max_by(|a, b| (a.bbox.size_x * a.bbox.size_y).total_cmp(&(b.bbox.size_x * b.bbox.size_y)))
        .map(|d| Observation {
            posture: classify_box(d.bbox.size_y, d.bbox.size_x, &p.thresholds),
            position: None,
        })
}

pub async fn run(args: RosArgs, dds: DdsOptions) -> Result<(), NodeError> {
    let (mut node, p): (RosNode, Params) = RosNode::start(NAME, &args, &dds)?;
    if p.filter_window == 0
        || !(p.stale_timeout > 0.0)
        || !(p.publish_rate_hz > 0.0)
        || !(0.0..=1.0).contains(&p.fragility)
        || !(p.use_2d || p.use_3d)
    {
        return Err(NodeError::Config("filter_window ≥ 1, stale_timeout > 0, publish_rate_hz > 0, fragility in [0, 1], and use_2d or use_3d".into()));
    }
    let sub2 = node.subscription::<Detection2DArray>("/person_detections", qos::sensor())?;
    let sub3 = node.subscription::<Detection3DArray>("/person_detections_3d", qos::sensor())?;
    let publisher =
        node.publisher::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))?;
    node.log.info(format!(
        "estimating the receiver context from {} and {}",
        node.resolve("/person_detections"),
        node.resolve("/person_detections_3d")
    ));

    // One filter per source; the fused posture changes only when the fresh sources agree
    // (a disagreement keeps the last posture), and becomes unknown when all go stale.
    let mut f2 = PostureFilter::new(p.filter_window, p.switch_fraction);
    let mut f3 = PostureFilter::new(p.filter_window, p.switch_fraction);
    let (mut seen2, mut seen3) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut position: Option<[f64; 3]> = None;
    let mut last_stamp = stamp_now();
    let mut fused = Posture::Unknown;
    let mut published: Option<Posture> = None;
    let mut s2 = pin!(sub2.async_stream());
    let mut s3 = pin!(sub3.async_stream());
    let mut tick =
        tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / p.publish_rate_hz));
    loop {
        let mut frame = false;
        tokio::select! {
            Some(m) = s2.next(), if p.use_2d => match m {
                Ok((msg, _)) => {
                    frame = true;
                    last_stamp = msg.header.stamp;
                    // A frame without a person counts against every posture.
                    let o = observe_2d(&msg, &p);
                    f2.push(o.map(|o| o.posture).unwrap_or(Posture::Unknown));
                    if o.is_some() { seen2 = now_secs(); }
                }
                Err(e) => node.log.warn(format!("undecodable Detection2DArray ignored: {e}")),
            },
            Some(m) = s3.next(), if p.use_3d => match m {
                Ok((msg, _)) => {
                    frame = true;
                    last_stamp = msg.header.stamp;
                    let o = observe_3d(&msg, &p);
                    f3.push(o.map(|o| o.posture).unwrap_or(Posture::Unknown));
                    if let Some(o) = o {
                        seen3 = now_secs();
                        position = o.position;
                    }
                }
                Err(e) => node.log.warn(format!("undecodable Detection3DArray ignored: {e}")),
            },
            _ = tick.tick() => {},
        }
        let now = now_secs();
        let fresh2 = p.use_2d && now - seen2 <= p.stale_timeout;
        let fresh3 = p.use_3d && now - seen3 <= p.stale_timeout;
        if !fresh2 {
            f2.reset();
        }
        if !fresh3 {
            f3.reset();
            position = None;
        }
        let before = fused;
        fused = match (fresh2, fresh3) {
            (true, true) if f2.current() == f3.current() => f2.current(),
            (true, true) => fused,
            (true, false) => f2.current(),
            (false, true) => f3.current(),
            (false, false) => Posture::Unknown,
        };
        if before != Posture::Unknown && fused == Posture::Unknown && !fresh2 && !fresh3 {
            node.log.warn(format!(
                "no person detected for {:.1} s: receiver lost, posture unknown",
                p.stale_timeout
            ));
        }
        let changed = published != Some(fused);
        if changed || !frame {
            if changed {
                node.log.info(format!("receiver posture: {fused}"));
            }
            published = Some(fused);
            let confidence = match (fresh2, fresh3) {
                (true, true) => 0.5 * (f2.confidence() + f3.confidence()),
                (true, false) => f2.confidence(),
                (false, true) => f3.confidence(),
                _ => 0.0,
            };
            let confidence = if fused == Posture::Unknown {
                0.0
            } else {
                confidence as f32
            };
            let msg = context_msg(&p, fused, confidence, position, last_stamp);
            if let Err(e) = publisher.publish(msg) {
                node.log
                    .warn(format!("receiver context publish failed: {e}"));
            }
        }
    }
}

fn context_msg(
    p: &Params,
    posture: Posture,
    confidence: f32,
    position: Option<[f64; 3]>,
    stamp: hsr_handover_msgs::builtin_interfaces::Time,
) -> ReceiverContext {
    let pos = position.unwrap_or([f64::NAN; 3]);
    let mut context = Vec::new();
    if let Some(i) = posture.index() {
        let mut c = vec![0.0; CONTEXT_LABELS.len()];
        c[i] = 1.0;
        c[3] = pos[0];
        c[4] = pos[1];
        c[5] = p.fragility;
        c[6] = if p.counter_present { 1.0 } else { 0.0 };
        context = c;
    }
    ReceiverContext {
        header: Header::new(p.robot_frame.clone(), stamp),
        posture: posture.to_msg(),
        confidence,
        receiver_position: Point {
            x: pos[0],
            y: pos[1],
            z: pos[2],
        },
        fragility: p.fragility,
        counter_present: p.counter_present,
        context,
        context_labels: CONTEXT_LABELS.iter().map(|s| s.to_string()).collect(),
    }
}
