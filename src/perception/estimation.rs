//! The receiver-context estimator as a pure state machine: person detections and time in,
//! posture, confidence and receiver position out. The `context_estimator` node is a thin
//! adapter over it, and tests feed it recorded bags at their recorded times.
//!
//! Per frame and source (image boxes, 3-D boxes in the robot frame):
//! 1. **Receiver**: the configured class above `min_score`, valid boxes only; the receiver is
//!    chosen and followed by [`crate::perception::tracker`] (nearest in 3-D, largest/most central
//!    in 2-D, followed by id). With both sources the 3-D track defines the receiver (it gives
//!    the position a hand-over needs); an image box with the 3-D receiver's id is taken as
//!    the same person.
//! 2. **Evidence**: `kappa = height / width` (3-D: height over the larger horizontal extent)
//!    gives a soft vote over standing / sitting / lying / implausible: the probability that
//!    the true ratio lies in each class interval (spec §2 thresholds) under log-normal noise
//!    `kappa_noise`. The interval of the posture currently reported is widened by
//!    `kappa_hysteresis` (hysteresis in kappa). An image box touching the image border is
//!    *censored*: cut at the top or bottom its true ratio is at least the observed one, cut
//!    at a side at most — it votes only among the postures consistent with that, with weight
//!    `truncated_weight`. A box that suddenly shrinks by more than `occlusion_drop` against
//!    the receiver's median size over the last `size_window` s is taken as occluded and
//!    votes with `occluded_weight`. Votes are weighted by the detection score.
//! 3. **Filtering** (hysteresis in time): votes are averaged with exponential forgetting
//!    (`time_constant`, weighted by the time each frame covers, so the result does not
//!    depend on the frame rate). The reported posture changes to another when that one has
//!    at least `switch_support` of the recent evidence and `switch_margin` more than the
//!    current one, continuously for `switch_dwell` s — unless the body is *passing through*
//!    it: a posture between the reported one and another in kappa (sitting, between
//!    standing and lying) is not reported while a source's `ln kappa`, fitted over
//!    `trend_window` s, still moves toward the other faster than `pass_through_slope`.
//!    Confidence = the share of recent evidence that supports the reported posture.
//! 4. **Unknown** when the receiver has not been seen for `stale_timeout` s (lost), or when
//!    the 2-D and 3-D sources each confidently report different postures for
//!    `disagreement_timeout` s.

use std::collections::VecDeque;

use hsr_handover_msgs::{
    builtin_interfaces::Time,
    vision_msgs::{Detection2DArray, Detection3DArray, ObjectHypothesisWithPose},
};
use serde::{Deserialize, Serialize};

use crate::{
    perception::posture::{Posture, PostureThresholds, NUM_POSTURES},
    perception::ros4hri::{Body, Ros4HriParams},
    perception::tracker::{Choice, Person2d, Person3d, ReceiverTracker, TrackingParams},
};

/// Temporal filter and decision parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// Forgetting time constant of the evidence average (s).
    pub time_constant: f64,
    /// Share of the recent evidence a new posture needs.
    pub switch_support: f64,
    /// ...and its lead over the reported posture.
    pub switch_margin: f64,
    /// ...held for this long (s) before it is reported.
    pub switch_dwell: f64,
    /// Relative widening of the reported posture's kappa interval (hysteresis in kappa).
    pub kappa_hysteresis: f64,
    /// Relative (log-normal) noise of a measured kappa, for the soft class votes.
    pub kappa_noise: f64,
    /// Seconds without seeing the receiver before it counts as lost (posture unknown).
    pub stale_timeout: f64,
    /// Seconds of confident 2-D/3-D disagreement before the posture becomes unknown.
    pub disagreement_timeout: f64,
    /// Window (s) over which the trend of `ln kappa` is fitted, for the pass-through gate; 0
    /// turns the gate off.
    pub trend_window: f64,
    /// A posture between the reported one and another is not reported while `ln kappa`
    /// still moves toward that other one faster than this (1/s): the body is passing
    /// through it (a stand-to-lie passes through sitting's ratios).
    pub pass_through_slope: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            time_constant: 0.3,
            switch_support: 0.6,
            switch_margin: 0.2,
            switch_dwell: 0.1,
            kappa_hysteresis: 0.04,
            kappa_noise: 0.05,
            stale_timeout: 1.0,
            disagreement_timeout: 1.0,
            trend_window: 0.8,
            pass_through_slope: 0.8,
        }
    }
}

/// How much a frame's box counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvidenceParams {
    /// Weight of an image box cut by the image border.
    pub truncated_weight: f64,
    /// A box side this close to the image border (px) counts as cut by it.
    pub border_margin: f64,
    /// Relative sudden shrink (of height or width) that marks a box as occluded.
    pub occlusion_drop: f64,
    /// Weight of an occluded box.
    pub occluded_weight: f64,
    /// Window of the receiver's reference (median) box size (s).
    pub size_window: f64,
}

impl Default for EvidenceParams {
    fn default() -> Self {
        EvidenceParams {
            truncated_weight: 0.5,
            border_margin: 2.0,
            occlusion_drop: 0.25,
            occluded_weight: 0.2,
            size_window: 0.5,
        }
    }
}

/// The camera of the image boxes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraParams {
    /// Image size (px), for border truncation and centrality; 0 = unknown (no truncation check).
    pub image_width: f64,
    pub image_height: f64,
    /// Expected `header.frame_id` of the image detections; empty = any.
    pub frame: String,
}

impl Default for CameraParams {
    fn default() -> Self {
        // The HSR's head RGB-D camera (Xtion) at its default resolution.
        CameraParams {
            image_width: 640.0,
            image_height: 480.0,
            frame: String::new(),
        }
    }
}

/// All estimator parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorParams {
    /// Only detections with a hypothesis of this class count.
    pub class_id: String,
    /// Minimum hypothesis score.
    pub min_score: f64,
    pub use_2d: bool,
    pub use_3d: bool,
    /// ROS4HRI (REP 155) bodies: their stated posture fused with the boxes' evidence, their
    /// frames for position (without 3-D boxes) and stature.
    pub use_ros4hri: bool,
    pub ros4hri: Ros4HriParams,
    /// Frame the 3-D detections must be in (the receiver position's frame); empty = any.
    pub robot_frame: String,
    pub thresholds: PostureThresholds,
    pub filter: FilterParams,
    pub evidence: EvidenceParams,
    pub camera: CameraParams,
    pub tracking: TrackingParams,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        EstimatorParams {
            class_id: "person".into(),
            min_score: 0.3,
            use_2d: true,
            use_3d: true,
            use_ros4hri: false,
            ros4hri: Ros4HriParams::default(),
            robot_frame: "base_footprint".into(),
            thresholds: PostureThresholds::default(),
            filter: FilterParams::default(),
            evidence: EvidenceParams::default(),
            camera: CameraParams::default(),
            tracking: TrackingParams::default(),
        }
    }
}

/// A parameter set that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid estimator parameter {name}: {reason}")]
pub struct ParamError {
    pub name: &'static str,
    pub reason: String,
}

impl EstimatorParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = |name: &'static str, reason: &str| {
            Err(ParamError {
                name,
                reason: reason.into(),
            })
        };
        let th = &self.thresholds;
        let f = &self.filter;
        let e = &self.evidence;
        let c = &self.camera;
        let tr = &self.tracking;
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let unit = |v: f64| v.is_finite() && (0.0..=1.0).contains(&v);
        if !(self.use_2d || self.use_3d || self.use_ros4hri) {
            return bad("use_2d/use_3d", "at least one source must be used");
        }
        if let Err(e) = self.ros4hri.validate() {
            return bad("ros4hri", &e);
        }
        if !(self.min_score.is_finite()) {
            return bad("min_score", "must be finite");
        }
        if let Err(e) = th.validate() {
            return bad("thresholds", &e);
        }
        if !pos(f.time_constant) {
            return bad("filter.time_constant", "must be > 0");
        }
        if !(f.switch_support > 0.5 && f.switch_support <= 1.0) {
            return bad("filter.switch_support", "must be in (0.5, 1]");
        }
        if !(unit(f.switch_margin)) {
            return bad("filter.switch_margin", "must be in [0, 1]");
        }
        if !(f.switch_dwell.is_finite() && f.switch_dwell >= 0.0) {
            return bad("filter.switch_dwell", "must be ≥ 0");
        }
        if !(f.trend_window.is_finite() && f.trend_window >= 0.0) {
            return bad(
                "filter.trend_window",
                "must be ≥ 0 (0 = no pass-through gate)",
            );
        }
        if !pos(f.pass_through_slope) {
            return bad("filter.pass_through_slope", "must be > 0");
        }
        if !(f.kappa_hysteresis.is_finite() && (0.0..0.5).contains(&f.kappa_hysteresis)) {
            return bad("filter.kappa_hysteresis", "must be in [0, 0.5)");
        }
        if !pos(f.kappa_noise) {
            return bad("filter.kappa_noise", "must be > 0");
        }
        if !pos(f.stale_timeout) {
            return bad("filter.stale_timeout", "must be > 0");
        }
        if !pos(f.disagreement_timeout) {
            return bad("filter.disagreement_timeout", "must be > 0");
        }
        if !(unit(e.truncated_weight) && unit(e.occluded_weight)) {
            return bad("evidence.*_weight", "must be in [0, 1]");
        }
        if !(e.border_margin.is_finite() && e.border_margin >= 0.0) {
            return bad("evidence.border_margin", "must be ≥ 0");
        }
        if !(e.occlusion_drop > 0.0 && e.occlusion_drop < 1.0) {
            return bad("evidence.occlusion_drop", "must be in (0, 1)");
        }
        if !pos(e.size_window) {
            return bad("evidence.size_window", "must be > 0");
        }
        if !(c.image_width.is_finite()
            && c.image_width >= 0.0
            && c.image_height.is_finite()
            && c.image_height >= 0.0)
        {
            return bad("camera.image_width/height", "must be ≥ 0 (0 = unknown)");
        }
        if !(tr.reacquire_after.is_finite() && tr.reacquire_after >= 0.0) {
            return bad("tracking.reacquire_after", "must be ≥ 0");
        }
        if !(pos(tr.association_gate) && pos(tr.max_receiver_distance) && unit(tr.min_iou)) {
            return bad(
                "tracking",
                "association_gate > 0, max_receiver_distance > 0, min_iou in [0, 1]",
            );
        }
        Ok(())
    }
}

/// Why a message was ignored (the estimator is unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("time {0} is not finite")]
    Time(f64),
    #[error("{kind} detections in frame {got:?}, expected {expected:?}: set the frame parameter (camera.frame for 2-D, robot_frame for 3-D) to the detector's frame, or '' to accept any")]
    Frame {
        kind: &'static str,
        got: String,
        expected: String,
    },
    #[error("{0} detections are not used (use_{0} is false)")]
    Disabled(&'static str),
}

/// What the estimator currently knows about the receiver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Nobody seen yet, or the receiver was lost (not seen for `stale_timeout`).
    NoReceiver,
    /// A receiver is tracked but the evidence does not yet support a posture.
    Acquiring,
    /// A receiver is tracked and its posture known.
    Tracking,
    /// The 2-D and 3-D sources disagree: posture unknown.
    Disagreement,
}

/// The estimate after an update.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub posture: Posture,
    /// Share of the recent evidence supporting `posture` (0 when unknown).
    pub confidence: f64,
    /// Receiver box centre (or REP 155 body frame) in the robot frame (3-D source or
    /// ROS4HRI only).
    pub position: Option<[f64; 3]>,
    /// The receiver's head frame height above the floor now (m): the median of the last
    /// second of its REP 155 `head_<id>` frame; `None` without one (a box's top is not the
    /// head of a seated or lying person).
    pub head_height: Option<f64>,
    /// The receiver's stature (m), from a REP 155 head frame or a 3-D box's top seen while
    /// standing; `None`
    /// when not perceived.
    pub stature: Option<f64>,
    /// The receiver's foremost REP 155 wrist frame in the robot frame (m), and whether it
    /// has been held out toward the robot for `ros4hri.reach_out_dwell`; `None` without a
    /// fresh wrist frame.
    pub hand: Option<([f64; 3], bool)>,
    /// Stamp of the detection message the estimate came from.
    pub stamp: Time,
    pub receiver_id: Option<String>,
    pub status: Status,
}

/// Result of one update.
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    pub estimate: Estimate,
    /// The posture (or status) changed with this update.
    pub changed: bool,
}

/// Where a box was cut by the image border.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Censor {
    /// Full box: kappa as measured.
    None,
    /// Cut at the top/bottom: true kappa ≥ measured.
    AtLeast,
    /// Cut at a side: true kappa ≤ measured.
    AtMost,
    /// Cut both ways: no posture information.
    Both,
}

/// Vote order: the postures of [`Posture::KNOWN`], then implausible.
type Vote = [f64; NUM_POSTURES + 1];
const IMPLAUSIBLE: usize = NUM_POSTURES;

fn phi(x: f64) -> f64 {
    0.5 * (1.0 + erf(x / std::f64::consts::SQRT_2))
}

/// Abramowitz–Stegun 7.1.26 (|error| < 1.5e-7), enough for soft votes.
fn erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    s * y
}

/// Soft vote of one kappa measurement; `None` if it carries no posture information.
fn vote(
    kappa: f64,
    censor: Censor,
    iv: &[(f64, f64); NUM_POSTURES + 1],
    sigma: f64,
) -> Option<Vote> {
    if !(kappa.is_finite() && kappa > 0.0) || censor == Censor::Both {
        return None;
    }
    let z = |bound: f64| {
        if bound <= 0.0 {
            f64::NEG_INFINITY
        } else if bound.is_infinite() {
            f64::INFINITY
        } else {
            (bound.ln() - kappa.ln()) / sigma
        }
    };
    let mut v = [0.0; NUM_POSTURES + 1];
    match censor {
        Censor::None => {
            for (i, (lo, hi)) in iv.iter().enumerate() {
                v[i] = (phi(z(*hi)) - phi(z(*lo))).max(0.0);
            }
        }
        // Consistent classes: those whose interval reaches above (below) the measurement.
        // A cut box says nothing about being implausible.
        Censor::AtLeast => {
            for i in 0..NUM_POSTURES {
                v[i] = phi(z(iv[i].1));
            }
        }
        Censor::AtMost => {
            for i in 0..NUM_POSTURES {
                v[i] = 1.0 - phi(z(iv[i].0));
            }
        }
        Censor::Both => unreachable!("handled above"),
    }
    let sum: f64 = v.iter().sum();
    if sum.is_nan() || sum <= 1e-9 {
        return None;
    }
    Some(v.map(|x| x / sum))
}

/// Exponentially forgetting weighted average of votes.
#[derive(Debug, Clone, Default)]
struct Evidence {
    num: Vote,
    den: f64,
    t: f64,
}

impl Evidence {
    fn decay_to(&mut self, t: f64, tau: f64) {
        if self.den > 0.0 && t > self.t {
            let k = (-(t - self.t) / tau).exp();
            self.num.iter_mut().for_each(|x| *x *= k);
            self.den *= k;
        }
        self.t = self.t.max(t);
    }
    fn add(&mut self, t: f64, tau: f64, v: &Vote, w: f64) {
        self.decay_to(t, tau);
        for (n, x) in self.num.iter_mut().zip(v) {
            *n += w * x;
        }
        self.den += w;
    }
    fn share(&self, i: usize) -> f64 {
        if self.den > 1e-12 {
            self.num[i] / self.den
        } else {
            0.0
        }
    }
    /// The known posture with the largest share, and that share.
    fn leader(&self) -> (Posture, f64) {
        let mut best = (Posture::Unknown, 0.0);
        for (i, p) in Posture::KNOWN.iter().enumerate() {
            if self.share(i) > best.1 {
                best = (*p, self.share(i));
            }
        }
        best
    }
    fn clear(&mut self) {
        *self = Evidence::default();
    }
}

fn index_of(p: Posture) -> usize {
    p.index().unwrap_or(IMPLAUSIBLE)
}

/// Longest time one frame's evidence stands for (a frame after a gap counts as at most this).
const MAX_FRAME_SPAN: f64 = 0.2;
/// Time the first frame of a source stands for.
const FIRST_FRAME_SPAN: f64 = 0.05;

/// A detection stamped this far (s) before the last one is a replay starting over, not a
/// reordered message.
const REPLAY_GAP: f64 = 1.0;

/// Per-source state: frame timing, the receiver's recent sizes, the source's own evidence.
#[derive(Debug, Clone)]
struct Source {
    last_frame: f64,
    /// Header stamp (s) of the last message used; `NEG_INFINITY` before one.
    last_stamp: f64,
    /// Said once: repeated or reordered messages are skipped.
    told_order: bool,
    sizes: VecDeque<(f64, [f64; 2])>,
    evidence: Evidence,
    /// When this source last added a vote: a box cut on every side, or one that says
    /// nothing, keeps no source's evidence fresh (its old lead would look current).
    last_vote: f64,
    /// `(t, ln kappa)` of the receiver's full, unoccluded boxes over the trend window.
    trend: VecDeque<(f64, f64)>,
}

impl Source {
    fn new() -> Source {
        Source {
            last_frame: f64::NEG_INFINITY,
            last_stamp: f64::NEG_INFINITY,
            told_order: false,
            sizes: VecDeque::new(),
            evidence: Evidence::default(),
            last_vote: f64::NEG_INFINITY,
            trend: VecDeque::new(),
        }
    }

    /// Whether a `kind` message stamped `stamp` is used: a repeated or reordered one
    /// (stamped at or before the last used, by less than [`REPLAY_GAP`]) would add old
    /// evidence as if current, and is skipped (said once in `warnings`). Unstamped messages
    /// (zero) and a stamp far behind (a replay restarting) are used.
    fn admit(&mut self, stamp: &Time, kind: &str, warnings: &mut Vec<String>) -> bool {
        if stamp.sec == 0 && stamp.nanosec == 0 {
            return true;
        }
        let t = stamp.to_secs_f64();
        if t <= self.last_stamp && self.last_stamp - t < REPLAY_GAP {
            if !std::mem::replace(&mut self.told_order, true) {
                warnings.push(format!(
                    "{kind} detections arrive repeated or out of order (a stamp not newer than the last): those are skipped"
                ));
            }
            return false;
        }
        self.last_stamp = t;
        true
    }

    fn span(&mut self, t: f64) -> f64 {
        let s = if self.last_frame.is_finite() {
            (t - self.last_frame).clamp(0.0, MAX_FRAME_SPAN)
        } else {
            FIRST_FRAME_SPAN
        };
        self.last_frame = self.last_frame.max(t);
        s
    }

    /// Whether `[width, height]` is a sudden shrink against the median of the window; then
    /// records it.
    fn occluded(
        &mut self,
        t: f64,
        size: [f64; 2],
        e: &EvidenceParams,
        truncated: [bool; 2],
    ) -> bool {
        while self
            .sizes
            .front()
            .is_some_and(|(ts, _)| t - ts > e.size_window)
        {
            self.sizes.pop_front();
        }
        let mut occluded = false;
        if self.sizes.len() >= 3 {
            for k in 0..2 {
                if truncated[k] {
                    continue;
                }
                let mut v: Vec<f64> = self.sizes.iter().map(|(_, s)| s[k]).collect();
                v.sort_by(f64::total_cmp);
                let median = v[v.len() / 2];
                if size[k] < (1.0 - e.occlusion_drop) * median {
                    occluded = true;
                }
            }
        }
        self.sizes.push_back((t, size));
        occluded
    }

    fn reset_receiver(&mut self) {
        self.sizes.clear();
        self.evidence.clear();
        self.trend.clear();
    }

    /// Records a full, unoccluded box's `ln kappa` at `t` and forgets what is older than
    /// `window`.
    fn record_trend(&mut self, t: f64, kappa: f64, window: f64) {
        self.trend.push_back((t, kappa.ln()));
        while self.trend.front().is_some_and(|(ts, _)| t - ts > window) {
            self.trend.pop_front();
        }
    }

    /// The least-squares line of `ln kappa` over the window: its slope (1/s) and its value
    /// at `now`, once at least three boxes spanning half of it are in it and the newest is
    /// no older than `window`.
    fn trend(&self, now: f64, window: f64) -> Option<(f64, f64)> {
        let (t_first, t_last) = (self.trend.front()?.0, self.trend.back()?.0);
        if self.trend.len() < 3 || t_last - t_first < window / 2.0 || now - t_last > window {
            return None;
        }
        let n = self.trend.len() as f64;
        let (mt, my) = self
            .trend
            .iter()
            .fold((0.0, 0.0), |(a, b), (t, y)| (a + t / n, b + y / n));
        let (sxy, sxx) = self.trend.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
            (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
        });
        (sxx > 0.0).then(|| (sxy / sxx, my + sxy / sxx * (now - mt)))
    }
}

/// One source's measurement of the receiver.
struct Observation {
    kappa: f64,
    censor: Censor,
    weight: f64,
    /// Taken as occluded (a sudden shrink): its kappa says little about the trend.
    occluded: bool,
}

/// The estimator.
#[derive(Debug, Clone)]
pub struct ContextEstimator {
    p: EstimatorParams,
    tracker2: ReceiverTracker<Person2d>,
    tracker3: ReceiverTracker<Person3d>,
    s2: Source,
    s3: Source,
    fused: Evidence,
    reported: Posture,
    status: Status,
    pending: Option<(Posture, f64)>,
    /// Image boxes have carried the 3-D receiver's id: the two detectors share ids, so an
    /// image box without it is somebody else.
    ids_shared: bool,
    /// ROS4HRI's stated postures, as a source.
    sh: Source,
    /// `(t, stature)` measured over the last [`STATURE_WINDOW`] s; the estimate is their
    /// median, kept while the receiver does not stand.
    stature_samples: VecDeque<(f64, f64)>,
    stature: Option<f64>,
    /// `(t, head height)` over the last [`HEAD_WINDOW`] s.
    head_samples: VecDeque<(f64, f64)>,
    head: Option<f64>,
    /// The foremost wrist, when it was seen, and since when it has been held out.
    hand: Option<([f64; 3], f64)>,
    reaching_since: Option<f64>,
    disagree_since: Option<f64>,
    position: Option<[f64; 3]>,
    stamp: Time,
    now: f64,
    /// Set-up problems noticed in the input, for the node to log once each.
    warnings: Vec<String>,
}

/// Window (s) of the head-frame (or box top) measurements whose median is the stature:
/// long, so that the sinking top of a sit-down or lie-down, still reported standing for a
/// second or so, stays a minority of it (with 2 s, the sample bag's receiver who sits was
/// measured 1.47 m instead of 1.75 m).
const STATURE_WINDOW: f64 = 10.0;
/// A 3-D box measures the stature only this slender (height over its larger horizontal
/// extent; a standing adult's is about 3, the standing class starts at 1.65): a box already
/// widening into a sit-down is not a standing body's.
const STATURE_BOX_KAPPA: f64 = 2.2;
/// Window (s) of the head-frame heights whose median is the head height.
const HEAD_WINDOW: f64 = 1.0;

/// Adds `(t, v)` to a window of `span` s and returns the window's median.
fn windowed_median(samples: &mut VecDeque<(f64, f64)>, t: f64, v: f64, span: f64) -> f64 {
    samples.push_back((t, v));
    while samples.front().is_some_and(|(ts, _)| t - ts > span) {
        samples.pop_front();
    }
    let mut v: Vec<f64> = samples.iter().map(|(_, s)| *s).collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Common camera resolutions (px), which a too-small configured image size is raised to.
const RESOLUTIONS: [(f64, f64); 11] = [
    (640.0, 480.0),
    (800.0, 600.0),
    (848.0, 480.0),
    (960.0, 540.0),
    (1024.0, 768.0),
    (1280.0, 720.0),
    (1280.0, 960.0),
    (1280.0, 1024.0),
    (1920.0, 1080.0),
    (2560.0, 1440.0),
    (3840.0, 2160.0),
];

/// How far a box may reach past an image border (detectors round outwards) before it counts
/// as a wrong set-up: 3 % of that side (the sample bag's detector reaches 1.4 % past the
/// bottom), at least 2 px.
fn image_slack(side: f64) -> f64 {
    (0.03 * side).max(2.0)
}

fn has_class(results: &[ObjectHypothesisWithPose], class: &str, min_score: f64) -> Option<f64> {
    results
        .iter()
        .filter(|h| {
            h.hypothesis.class_id == class
                && h.hypothesis.score.is_finite()
                && h.hypothesis.score >= min_score
        })
        .map(|h| h.hypothesis.score)
        .max_by(f64::total_cmp)
}

impl ContextEstimator {
    pub fn new(p: EstimatorParams) -> Result<ContextEstimator, ParamError> {
        p.validate()?;
        Ok(ContextEstimator {
            tracker2: ReceiverTracker::new(p.tracking.reacquire_after),
            tracker3: ReceiverTracker::new(p.tracking.reacquire_after),
            p,
            s2: Source::new(),
            s3: Source::new(),
            fused: Evidence::default(),
            reported: Posture::Unknown,
            status: Status::NoReceiver,
            pending: None,
            ids_shared: false,
            sh: Source::new(),
            stature_samples: VecDeque::new(),
            stature: None,
            head_samples: VecDeque::new(),
            head: None,
            hand: None,
            reaching_since: None,
            disagree_since: None,
            position: None,
            stamp: Time::default(),
            now: f64::NEG_INFINITY,
            warnings: Vec::new(),
        })
    }

    /// Set-up problems noticed since the last call (each once), e.g. image boxes beyond the
    /// configured image size.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Image boxes beyond the configured image mean the camera is bigger than configured:
    /// every box near the configured border would count as cut by it, and the posture
    /// evidence would silently lose weight. Raise the image size to the smallest common
    /// resolution that holds the boxes (or to the boxes) and say so once.
    fn check_image_size(&mut self, msg: &Detection2DArray) {
        let c = &self.p.camera;
        let (w, h) = (c.image_width, c.image_height);
        if !(w > 0.0 && h > 0.0) {
            return;
        }
        let (mut u1, mut v1) = (0.0_f64, 0.0_f64);
        for d in &msg.detections {
            let b = &d.bbox;
            let (u, v) = (
                b.center.position.x + b.size_x / 2.0,
                b.center.position.y + b.size_y / 2.0,
            );
            if u.is_finite() && v.is_finite() {
                u1 = u1.max(u);
                v1 = v1.max(v);
            }
        }
        if u1 <= w + image_slack(w) && v1 <= h + image_slack(h) {
            return;
        }
        let (nw, nh) = RESOLUTIONS
            .iter()
            .copied()
            .find(|&(rw, rh)| {
                rw >= w && rh >= h && rw + image_slack(rw) >= u1 && rh + image_slack(rh) >= v1
            })
            .unwrap_or((w.max(u1).ceil(), h.max(v1).ceil()));
        self.p.camera.image_width = nw;
        self.p.camera.image_height = nh;
        self.warnings.push(format!(
            "image detections reach ({u1:.0}, {v1:.0}) px, outside the configured {w:.0}x{h:.0} image: treating it as {nw:.0}x{nh:.0}; set camera.image_width and camera.image_height to the camera's resolution"
        ));
    }

    pub fn params(&self) -> &EstimatorParams {
        &self.p
    }

    /// The 2-D person candidates of a message.
    pub fn candidates_2d(&self, msg: &Detection2DArray) -> Vec<Person2d> {
        let c = &self.p.camera;
        msg.detections
            .iter()
            .filter_map(|d| {
                let score = has_class(&d.results, &self.p.class_id, self.p.min_score)?;
                let b = &d.bbox;
                let vals = [b.center.position.x, b.center.position.y, b.size_x, b.size_y];
                if !(vals.iter().all(|v| v.is_finite()) && b.size_x > 0.0 && b.size_y > 0.0) {
                    return None;
                }
                Some(Person2d {
                    id: d.id.clone(),
                    score,
                    center: [b.center.position.x, b.center.position.y],
                    size: [b.size_x, b.size_y],
                    image: [c.image_width, c.image_height],
                    min_iou: self.p.tracking.min_iou,
                })
            })
            .collect()
    }

    /// The 3-D person candidates of a message (within `max_receiver_distance`).
    pub fn candidates_3d(&self, msg: &Detection3DArray) -> Vec<Person3d> {
        msg.detections
            .iter()
            .filter_map(|d| {
                let score = has_class(&d.results, &self.p.class_id, self.p.min_score)?;
                let c = &d.bbox.center.position;
                let s = &d.bbox.size;
                let vals = [c.x, c.y, c.z, s.x, s.y, s.z];
                if !(vals.iter().all(|v| v.is_finite()) && s.x > 0.0 && s.y > 0.0 && s.z > 0.0) {
                    return None;
                }
                if c.x.hypot(c.y) > self.p.tracking.max_receiver_distance {
                    return None;
                }
                Some(Person3d {
                    id: d.id.clone(),
                    score,
                    center: [c.x, c.y, c.z],
                    size: [s.x, s.y, s.z],
                    gate: self.p.tracking.association_gate,
                })
            })
            .collect()
    }

    fn check_time(&self, t: f64) -> Result<f64, InputError> {
        if !t.is_finite() {
            return Err(InputError::Time(t));
        }
        // Time never runs backwards inside the estimator.
        Ok(t.max(self.now))
    }

    /// The receiver is present: seen by the source that defines it within `stale_timeout`.
    /// Whether the receiver is located in 3-D (by 3-D boxes, or by ROS4HRI's body frames):
    /// then that track defines the receiver.
    fn located(&self) -> bool {
        self.p.use_3d || self.p.use_ros4hri
    }

    fn present(&self, t: f64) -> bool {
        let seen = if self.located() {
            self.tracker3.last_seen()
        } else {
            self.tracker2.last_seen()
        };
        t - seen <= self.p.filter.stale_timeout
    }

    /// A 2-D detection array received at time `t` (s, any monotonic clock).
    pub fn update_2d(&mut self, t: f64, msg: &Detection2DArray) -> Result<Update, InputError> {
        if !self.p.use_2d {
            return Err(InputError::Disabled("2d"));
        }
        let t = self.check_time(t)?;
        if !self.s2.admit(&msg.header.stamp, "2-D", &mut self.warnings) {
            return self.tick(t);
        }
        if !self.p.camera.frame.is_empty() && msg.header.frame_id != self.p.camera.frame {
            return Err(InputError::Frame {
                kind: "2-D",
                got: msg.header.frame_id.clone(),
                expected: self.p.camera.frame.clone(),
            });
        }
        self.check_image_size(msg);
        let cands = self.candidates_2d(msg);
        let span = self.s2.span(t);
        // With 3-D in use, the receiver is the 3-D track's person: an image box with its id.
        let shared = self
            .located()
            .then(|| self.tracker3.current().map(|c| c.id.clone()))
            .flatten()
            .filter(|id| !id.is_empty())
            .and_then(|id| cands.iter().position(|c| c.id == id));
        let choice = match shared {
            Some(i) => {
                let was = self.tracker2.current().map(|c| c.id.clone());
                self.tracker2.reset();
                let _ = self.tracker2.update(t, &cands[i..=i]);
                if was.as_deref() == Some(cands[i].id.as_str()) {
                    Choice::Tracked(i)
                } else {
                    Choice::Acquired(i)
                }
            }
            None => self.tracker2.update(t, &cands),
        };
        if let Choice::Acquired(_) = choice {
            self.s2.reset_receiver();
        }
        self.ids_shared |= shared.is_some();
        // Where the detectors share ids and this image holds no box with the 3-D receiver's
        // (it has left the view, or is hidden), the box the image tracker picked is somebody
        // else's: a bystander's posture is not the receiver's.
        let someone_else = self.ids_shared
            && shared.is_none()
            && self.tracker3.current().is_some_and(|c| !c.id.is_empty());
        let obs = choice.index().and_then(|i| {
            // With 3-D in use, 2-D evidence counts only while the 3-D receiver is present.
            if self.located() && (!self.present(t) || someone_else) {
                return None;
            }
            Some(self.observe_2d(t, &cands[i]))
        });
        self.stamp = msg.header.stamp;
        Ok(self.step(t, obs.map(|o| (o, span, false))))
    }

    /// A 3-D detection array received at time `t` (s).
    pub fn update_3d(&mut self, t: f64, msg: &Detection3DArray) -> Result<Update, InputError> {
        if !self.p.use_3d {
            return Err(InputError::Disabled("3d"));
        }
        let t = self.check_time(t)?;
        if !self.s3.admit(&msg.header.stamp, "3-D", &mut self.warnings) {
            return self.tick(t);
        }
        if !self.p.robot_frame.is_empty() && msg.header.frame_id != self.p.robot_frame {
            return Err(InputError::Frame {
                kind: "3-D",
                got: msg.header.frame_id.clone(),
                expected: self.p.robot_frame.clone(),
            });
        }
        let cands = self.candidates_3d(msg);
        let span = self.s3.span(t);
        let choice = self.tracker3.update(t, &cands);
        if let Choice::Acquired(_) = choice {
            self.forget_receiver();
        }
        let obs = choice.index().map(|i| {
            let c = &cands[i];
            self.position = Some(c.center);
            let size = [c.size[0].max(c.size[1]), c.size[2]];
            let occluded = self.s3.occluded(t, size, &self.p.evidence, [false, false]);
            if self.reported == Posture::Standing
                && !occluded
                && size[1] >= STATURE_BOX_KAPPA * size[0]
            {
                // a standing person's box ends at the top of their head
                self.add_stature(t, c.center[2] + c.size[2] / 2.0);
            }
            let w = c.score.clamp(0.0, 1.0)
                * if occluded {
                    self.p.evidence.occluded_weight
                } else {
                    1.0
                };
            Observation {
                kappa: size[1] / size[0],
                censor: Censor::None,
                weight: w,
                occluded,
            }
        });
        self.stamp = msg.header.stamp;
        Ok(self.step(t, obs.map(|o| (o, span, true))))
    }

    /// One measurement of the standing receiver's stature (m); implausible ones are dropped.
    fn add_stature(&mut self, t: f64, s: f64) {
        let [lo, hi] = crate::perception::anthropometry::PLAUSIBLE_STATURE;
        if s.is_finite() && (lo..hi).contains(&s) {
            self.stature = Some(windowed_median(
                &mut self.stature_samples,
                t,
                s,
                STATURE_WINDOW,
            ));
        }
    }

    /// A different receiver (or none): nothing of the previous one's evidence applies, its
    /// posture is unknown until its own evidence says, its stature unknown.
    fn forget_receiver(&mut self) {
        self.s2.reset_receiver();
        self.s3.reset_receiver();
        self.sh.reset_receiver();
        self.fused.clear();
        self.pending = None;
        self.stature = None;
        self.stature_samples.clear();
        self.head_samples.clear();
        self.head = None;
        self.hand = None;
        self.reaching_since = None;
        self.reported = Posture::Unknown;
    }

    /// The REP 155 bodies at time `t` (s; [`crate::perception::ros4hri::Bodies::bodies`]).
    /// Without 3-D boxes the bodies with a fresh frame are the receiver's candidates
    /// (nearest first, followed by id); with them, the body of the 3-D receiver's id, or
    /// else the one nearest to its box within the association gate, is the receiver's. The
    /// receiver's stated posture is one more source of votes, fused with the boxes'; its
    /// head frame, while it stands, gives its stature.
    pub fn update_bodies(&mut self, t: f64, bodies: &[Body]) -> Result<Update, InputError> {
        if !self.p.use_ros4hri {
            return Err(InputError::Disabled("ros4hri"));
        }
        let t = self.check_time(t)?;
        let gate = self.p.tracking.association_gate;
        let receiver = if self.p.use_3d {
            let current = self.tracker3.current().cloned();
            current.and_then(|c| {
                bodies
                    .iter()
                    .find(|b| !c.id.is_empty() && b.id == c.id)
                    .or_else(|| {
                        bodies
                            .iter()
                            .filter_map(|b| {
                                let p = b.position?;
                                let d = (p[0] - c.center[0]).hypot(p[1] - c.center[1]);
                                (d <= gate).then_some((b, d))
                            })
                            .min_by(|a, b| a.1.total_cmp(&b.1))
                            .map(|(b, _)| b)
                    })
            })
        } else {
            let cands: Vec<Person3d> = bodies
                .iter()
                .filter_map(|b| {
                    let p = b.position?;
                    (p.iter().all(|v| v.is_finite())
                        && p[0].hypot(p[1]) <= self.p.tracking.max_receiver_distance)
                        .then(|| Person3d {
                            id: b.id.clone(),
                            score: 1.0,
                            center: p,
                            size: [f64::NAN; 3],
                            gate,
                        })
                })
                .collect();
            // REP 155 says when a body is gone (it leaves the tracked list): the receiver is
            // lost then, without waiting for the stale timeout
            let gone = self
                .tracker3
                .current()
                .is_some_and(|c| !bodies.iter().any(|b| b.id == c.id));
            if gone {
                self.tracker3.reset();
            }
            let choice = self.tracker3.update(t, &cands);
            if let Choice::Acquired(_) = choice {
                self.forget_receiver();
            }
            choice.index().and_then(|i| {
                self.position = Some(cands[i].center);
                bodies.iter().find(|b| b.id == cands[i].id)
            })
        };
        let span = self.sh.span(t);
        let h = self.p.ros4hri;
        if let Some(b) = receiver {
            if let Some(i) = b.posture.and_then(Posture::index) {
                let mut v =
                    [(1.0 - h.posture_confidence) / (NUM_POSTURES - 1) as f64; NUM_POSTURES + 1];
                v[i] = h.posture_confidence;
                v[IMPLAUSIBLE] = 0.0;
                let w = h.posture_weight * span;
                if w > 0.0 {
                    let tau = self.p.filter.time_constant;
                    self.fused.add(t, tau, &v, w);
                    self.sh.evidence.add(t, tau, &v, w);
                    self.sh.last_vote = t;
                }
            }
            // standing as the detector says and as reported (one mislabelled frame of a
            // lying body must not count)
            let standing = self.reported == Posture::Standing
                && b.posture.is_none_or(|p| p == Posture::Standing);
            if let Some(head) = b.head_height.filter(|h| h.is_finite()) {
                self.head = Some(windowed_median(
                    &mut self.head_samples,
                    t,
                    head,
                    HEAD_WINDOW,
                ));
                if standing {
                    self.add_stature(t, head / h.eye_height_fraction);
                }
            }
            self.observe_wrists(t, b, &h);
        }
        Ok(self.step(t, None))
    }

    /// The receiver's foremost wrist: how far ahead of their body toward the robot (the
    /// robot frame's origin) it is, and whether it has been held out long enough.
    fn observe_wrists(&mut self, t: f64, b: &Body, h: &Ros4HriParams) {
        let Some(p) = b.position.filter(|p| p.iter().all(|v| v.is_finite())) else {
            return;
        };
        let toward = nalgebra::Vector2::new(-p[0], -p[1]);
        if toward.norm() < 1e-6 {
            return;
        }
        let toward = toward.normalize();
        let ahead = |w: &[f64; 3]| (w[0] - p[0]) * toward.x + (w[1] - p[1]) * toward.y;
        let Some(w) = b
            .wrists
            .iter()
            .filter(|w| w.iter().all(|v| v.is_finite()))
            .max_by(|a, c| ahead(a).total_cmp(&ahead(c)))
        else {
            return;
        };
        if self.hand.is_some_and(|(_, ts)| t - ts > h.max_frame_age) {
            // seen again after a gap: a reach starts now, not when it was last seen
            self.reaching_since = None;
        }
        self.hand = Some((*w, t));
        if ahead(w) >= h.reach_out {
            self.reaching_since.get_or_insert(t);
        } else {
            self.reaching_since = None;
        }
    }

    fn observe_2d(&mut self, t: f64, c: &Person2d) -> Observation {
        let e = self.p.evidence;
        let [u0, v0, u1, v1] = c.corners();
        let (w, h) = (self.p.camera.image_width, self.p.camera.image_height);
        let cut_side = w > 0.0 && (u0 <= e.border_margin || u1 >= w - e.border_margin);
        let cut_vert = h > 0.0 && (v0 <= e.border_margin || v1 >= h - e.border_margin);
        let censor = match (cut_side, cut_vert) {
            (false, false) => Censor::None,
            (false, true) => Censor::AtLeast,
            (true, false) => Censor::AtMost,
            (true, true) => Censor::Both,
        };
        let occluded = self.s2.occluded(t, c.size, &e, [cut_side, cut_vert]);
        let mut weight = c.score.clamp(0.0, 1.0);
        if censor != Censor::None {
            weight *= e.truncated_weight;
        }
        if occluded {
            weight *= e.occluded_weight;
        }
        Observation {
            kappa: c.size[1] / c.size[0],
            censor,
            weight,
            occluded,
        }
    }

    /// Time passes without a message (for staleness and periodic publication).
    pub fn tick(&mut self, t: f64) -> Result<Update, InputError> {
        let t = self.check_time(t)?;
        Ok(self.step(t, None))
    }

    fn step(&mut self, t: f64, obs: Option<(Observation, f64, bool)>) -> Update {
        self.now = t;
        let before = (self.reported, self.status);
        let f = self.p.filter;
        if let Some((o, span, is_3d)) = obs {
            let iv = self
                .p
                .thresholds
                .intervals(self.reported, f.kappa_hysteresis);
            if let Some(v) = vote(o.kappa, o.censor, &iv, f.kappa_noise) {
                let w = o.weight * span;
                if w > 0.0 {
                    self.fused.add(t, f.time_constant, &v, w);
                    let src = if is_3d { &mut self.s3 } else { &mut self.s2 };
                    src.evidence.add(t, f.time_constant, &v, w);
                    src.last_vote = t;
                    if o.censor == Censor::None && !o.occluded && f.trend_window > 0.0 {
                        src.record_trend(t, o.kappa, f.trend_window);
                    }
                }
            }
        }
        self.fused.decay_to(t, f.time_constant);
        self.s2.evidence.decay_to(t, f.time_constant);
        self.s3.evidence.decay_to(t, f.time_constant);
        self.sh.evidence.decay_to(t, f.time_constant);

        if !self.present(t) {
            if self.status != Status::NoReceiver {
                self.forget_receiver();
                self.tracker2.reset();
                self.tracker3.reset();
                self.position = None;
            }
            self.reported = Posture::Unknown;
            self.status = Status::NoReceiver;
            self.disagree_since = None;
        } else {
            // Disagreement between fresh, confident sources.
            let fresh = |s: &Source| t - s.last_vote <= f.stale_timeout;
            let (l2, c2) = self.s2.evidence.leader();
            let (l3, c3) = self.s3.evidence.leader();
            let disagree = self.p.use_2d
                && self.p.use_3d
                && fresh(&self.s2)
                && fresh(&self.s3)
                && c2 >= f.switch_support
                && c3 >= f.switch_support
                && l2 != l3;
            if disagree {
                let since = *self.disagree_since.get_or_insert(t);
                if t - since >= f.disagreement_timeout {
                    self.reported = Posture::Unknown;
                    self.status = Status::Disagreement;
                    self.pending = None;
                }
            } else {
                self.disagree_since = None;
                if self.status == Status::Disagreement || self.status == Status::NoReceiver {
                    self.status = Status::Acquiring;
                }
            }
            if self.status != Status::Disagreement {
                self.decide(t);
            }
        }
        let changed = before != (self.reported, self.status);
        Update {
            estimate: self.estimate(),
            changed,
        }
    }

    /// The switching rule (hysteresis in time).
    fn decide(&mut self, t: f64) {
        let f = self.p.filter;
        let cur = self.fused.share(index_of(self.reported));
        let mut best: Option<(Posture, f64)> = None;
        for (i, p) in Posture::KNOWN
            .iter()
            .copied()
            .chain([Posture::Unknown])
            .enumerate()
        {
            if p == self.reported {
                continue;
            }
            let s = self.fused.share(i);
            if s >= f.switch_support && s - cur >= f.switch_margin && best.is_none_or(|b| s > b.1) {
                best = Some((p, s));
            }
        }
        match best {
            Some((p, _)) => {
                let since = match self.pending {
                    Some((q, since)) if q == p => since,
                    _ => t,
                };
                self.pending = Some((p, since));
                if t - since >= f.switch_dwell && !self.passing_through(t, p) {
                    self.reported = p;
                    self.pending = None;
                }
            }
            None => self.pending = None,
        }
        self.status = if self.reported == Posture::Unknown {
            Status::Acquiring
        } else {
            Status::Tracking
        };
    }

    /// Whether the body is passing through `to` on its way from the reported posture to
    /// one beyond it: `to` lies strictly between the two in kappa and a fresh source's
    /// `ln kappa` still moves that way faster than `pass_through_slope`, or its latest
    /// boxes are already past `to`'s interval (the averaged evidence lags behind them).
    fn passing_through(&self, t: f64, to: Posture) -> bool {
        let f = self.p.filter;
        let (Some(a), Some(b)) = (self.reported.index(), to.index()) else {
            return false;
        };
        if f.trend_window <= 0.0 {
            return false;
        }
        let from = &self.p.thresholds.from;
        let up = from[b] > from[a];
        let beyond = (0..NUM_POSTURES).any(|k| {
            if up {
                from[k] > from[b]
            } else {
                from[k] < from[b]
            }
        });
        if !beyond {
            return false;
        }
        let (lo, hi) = self
            .p
            .thresholds
            .intervals(self.reported, f.kappa_hysteresis)[b];
        let sources = [(self.p.use_2d, &self.s2), (self.p.use_3d, &self.s3)];
        sources.iter().any(|(used, s)| {
            *used
                && s.trend(t, f.trend_window).is_some_and(|(k, now)| {
                    let toward = if up { k } else { -k };
                    let past = if up { now > hi.ln() } else { now < lo.ln() };
                    toward > f.pass_through_slope || past
                })
        })
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        let confidence = if self.reported == Posture::Unknown {
            0.0
        } else {
            self.fused.share(index_of(self.reported))
        };
        let receiver_id = if self.located() {
            self.tracker3.current().map(|c| c.id.clone())
        } else {
            self.tracker2.current().map(|c| c.id.clone())
        };
        Estimate {
            posture: self.reported,
            confidence,
            position: if self.located() { self.position } else { None },
            stature: self.stature,
            // a head not seen for a while is not where it was
            head_height: self
                .head_samples
                .back()
                .filter(|(ts, _)| self.now - ts <= 2.0 * HEAD_WINDOW)
                .and(self.head),
            // a wrist frame as old as a body frame may be is not used
            hand: self
                .hand
                .filter(|(_, ts)| self.now - ts <= self.p.ros4hri.max_frame_age)
                .map(|(w, _)| {
                    let held = self
                        .reaching_since
                        .is_some_and(|t0| self.now - t0 >= self.p.ros4hri.reach_out_dwell);
                    (w, held)
                }),
            stamp: self.stamp,
            receiver_id,
            status: self.status,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsr_handover_msgs::{
        geometry_msgs::{Point, Pose, PoseWithCovariance, Quaternion, Vector3},
        std_msgs::Header,
        vision_msgs::{
            BoundingBox2D, BoundingBox3D, Detection2D, Detection3D, ObjectHypothesis, Point2D,
            Pose2D,
        },
    };

    fn hyp(class: &str, score: f64) -> Vec<ObjectHypothesisWithPose> {
        vec![ObjectHypothesisWithPose {
            hypothesis: ObjectHypothesis {
                class_id: class.into(),
                score,
            },
            pose: PoseWithCovariance::default(),
        }]
    }

    fn d3(id: &str, x: f64, y: f64, size: [f64; 3]) -> Detection3D {
        Detection3D {
            header: Header::default(),
            results: hyp("person", 0.9),
            bbox: BoundingBox3D {
                center: Pose {
                    position: Point {
                        x,
                        y,
                        z: size[2] / 2.0,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    },
                },
                size: Vector3 {
                    x: size[0],
                    y: size[1],
                    z: size[2],
                },
            },
            id: id.into(),
        }
    }

    fn arr3(t: f64, dets: Vec<Detection3D>) -> Detection3DArray {
        Detection3DArray {
            header: Header::new("base_footprint", Time::from_secs_f64(t)),
            detections: dets,
        }
    }

    fn d2(id: &str, u: f64, v: f64, w: f64, h: f64) -> Detection2D {
        Detection2D {
            header: Header::default(),
            results: hyp("person", 0.9),
            bbox: BoundingBox2D {
                center: Pose2D {
                    position: Point2D { x: u, y: v },
                    theta: 0.0,
                },
                size_x: w,
                size_y: h,
            },
            id: id.into(),
        }
    }

    fn arr2(t: f64, dets: Vec<Detection2D>) -> Detection2DArray {
        Detection2DArray {
            header: Header::new("camera", Time::from_secs_f64(t)),
            detections: dets,
        }
    }

    const STAND: [f64; 3] = [0.35, 0.55, 1.7];
    const SIT: [f64; 3] = [0.35, 0.85, 1.2];
    const LIE: [f64; 3] = [1.8, 0.6, 0.55];

    fn only_3d() -> ContextEstimator {
        ContextEstimator::new(EstimatorParams {
            use_2d: false,
            ..EstimatorParams::default()
        })
        .unwrap()
    }

    #[test]
    fn votes_are_soft_censored_and_hysteretic() {
        let th = PostureThresholds::default();
        let iv = th.intervals(Posture::Unknown, 0.0);
        let v = vote(3.0, Censor::None, &iv, 0.06).unwrap();
        assert!(v[0] > 0.99);
        // At the boundary: half and half.
        let v = vote(1.65, Censor::None, &iv, 0.06).unwrap();
        assert!((v[0] - 0.5).abs() < 1e-6 && (v[1] - 0.5).abs() < 1e-6);
        // Cut at the top at kappa 2.4: only standing is consistent.
        let v = vote(2.4, Censor::AtLeast, &iv, 0.06).unwrap();
        assert!(v[0] > 0.99);
        // Cut at the top at kappa 1.4: sitting or standing, never lying.
        let v = vote(1.4, Censor::AtLeast, &iv, 0.06).unwrap();
        assert!(v[2] < 1e-6 && v[0] > 0.4 && v[1] > 0.4);
        // Cut at a side at kappa 0.3: only lying.
        let v = vote(0.3, Censor::AtMost, &iv, 0.06).unwrap();
        assert!(v[2] > 0.99);
        assert_eq!(vote(1.0, Censor::Both, &iv, 0.06), None);
        assert_eq!(vote(f64::NAN, Censor::None, &iv, 0.06), None);
        // A sliver is implausible.
        assert!(vote(9.0, Censor::None, &iv, 0.06).unwrap()[IMPLAUSIBLE] > 0.99);
        // Hysteresis: sitting keeps kappa 1.75 as sitting, standing keeps 1.55 as standing.
        let sit = th.intervals(Posture::Sitting, 0.1);
        assert!(vote(1.75, Censor::None, &sit, 0.06).unwrap()[1] > 0.6);
        let stand = th.intervals(Posture::Standing, 0.1);
        assert!(vote(1.55, Censor::None, &stand, 0.06).unwrap()[0] > 0.6);
    }

    /// Detections that arrive again or late (a stamp not newer than the last one used) are
    /// skipped, said once; a stamp far behind the last (a replay starting over) counts.
    #[test]
    fn repeated_and_reordered_detections_are_skipped() {
        let mut e = only_3d();
        let dt = 1.0 / 15.0;
        for k in 0..30 {
            let t = k as f64 * dt;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.2, 0.0, STAND)]))
                .unwrap();
        }
        assert_eq!(e.tick(2.0).unwrap().estimate.posture, Posture::Standing);
        assert!(e.take_warnings().is_empty());
        // 12 sitting boxes (0.8 s, less than the stale timeout), all stamped at or before
        // the last standing one (late copies of old frames): nothing changes
        for k in 0..12 {
            let late = 29.0 * dt - 0.5 * (k % 8) as f64 / 8.0;
            let u = e
                .update_3d(
                    2.0 + k as f64 * dt,
                    &arr3(late, vec![d3("1", 1.2, 0.0, SIT)]),
                )
                .unwrap();
            assert_eq!(u.estimate.posture, Posture::Standing, "frame {k}");
        }
        let w = e.take_warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("out of order"), "{}", w[0]);
        // the same boxes, stamped newer: sitting
        let mut now = 4.0;
        let mut posture = Posture::Standing;
        for _ in 0..30 {
            now += dt;
            posture = e
                .update_3d(now, &arr3(now, vec![d3("1", 1.2, 0.0, SIT)]))
                .unwrap()
                .estimate
                .posture;
        }
        assert_eq!(posture, Posture::Sitting);
        // a replay starting over (stamps 4 s back) is new again
        let u = e
            .update_3d(now + dt, &arr3(0.5, vec![d3("1", 1.2, 0.0, SIT)]))
            .unwrap();
        assert_eq!(u.estimate.posture, Posture::Sitting);
        assert!(e.take_warnings().is_empty());
    }

    #[test]
    fn posture_follows_a_real_change_but_not_single_glitches() {
        let mut e = only_3d();
        let dt = 1.0 / 15.0;
        let mut t = 0.0;
        let run = |e: &mut ContextEstimator, n: usize, size: [f64; 3], t: &mut f64| {
            let mut out = vec![];
            for _ in 0..n {
                out.push(
                    e.update_3d(*t, &arr3(*t, vec![d3("1", 1.2, 0.0, size)]))
                        .unwrap(),
                );
                *t += dt;
            }
            out
        };
        let first = run(&mut e, 15, STAND, &mut t);
        let at = first
            .iter()
            .position(|u| u.estimate.posture == Posture::Standing)
            .unwrap();
        assert!(at <= 3, "standing after {at} frames");
        assert!(first.last().unwrap().estimate.confidence > 0.95);
        // One glitch frame (an occluded, squat box), a dropped frame, then standing again.
        let g = run(&mut e, 1, [0.35, 0.55, 0.8], &mut t);
        assert_eq!(g[0].estimate.posture, Posture::Standing);
        t += dt;
        let after = run(&mut e, 5, STAND, &mut t);
        assert!(after
            .iter()
            .all(|u| u.estimate.posture == Posture::Standing && !u.changed));
        // Sits down over 1 s: sitting within half a second of the end, and a single change.
        let mut changes = vec![];
        for k in 0..=15 {
            let a = k as f64 / 15.0;
            let size = [0, 1, 2].map(|i| STAND[i] + a * (SIT[i] - STAND[i]));
            changes.extend(
                run(&mut e, 1, size, &mut t)
                    .into_iter()
                    .filter(|u| u.changed),
            );
        }
        let sit = run(&mut e, 15, SIT, &mut t);
        let at = sit.iter().position(|u| u.changed);
        changes.extend(sit.iter().filter(|u| u.changed).cloned());
        assert_eq!(changes.len(), 1, "{changes:?}");
        assert!(
            at.is_none_or(|n| n as f64 * dt <= 0.5),
            "after {at:?} frames"
        );
        assert_eq!(sit.last().unwrap().estimate.posture, Posture::Sitting);
        // An instantaneous jump in box size looks like an occlusion at first, but a size
        // that stays is accepted within a second.
        let lie = run(&mut e, 15, LIE, &mut t);
        assert_eq!(lie.iter().filter(|u| u.changed).count(), 1);
        assert_eq!(lie.last().unwrap().estimate.posture, Posture::Lying);
        assert_eq!(lie.last().unwrap().estimate.position.unwrap()[0], 1.2);
    }

    #[test]
    fn a_standing_receivers_box_top_is_their_stature_kept_while_they_sit() {
        let mut e = only_3d();
        let child = [0.25, 0.4, 1.2];
        // sitting first: a seated box's top is no stature
        for k in 0..20 {
            let t = k as f64 * 0.1;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, SIT)]))
                .unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Sitting);
        assert_eq!(e.estimate().stature, None);
        for k in 20..60 {
            let t = k as f64 * 0.1;
            // 2 cm of box noise, and one wild box the median ignores
            let noise = if k == 45 {
                0.6
            } else {
                0.02 * ((k % 3) as f64 - 1.0)
            };
            let size = [child[0], child[1], child[2] + noise];
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, size)]))
                .unwrap();
        }
        let est = e.estimate();
        assert_eq!(est.posture, Posture::Standing);
        let s = est.stature.expect("measured while standing");
        assert!((s - 1.2).abs() <= 0.02, "{s}");
        // boxes say nothing of the head
        assert_eq!(est.head_height, None);
        // they sit down again: the stature stays theirs
        for k in 60..90 {
            let t = k as f64 * 0.1;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, SIT)]))
                .unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Sitting);
        assert_eq!(e.estimate().stature, Some(s));
        // someone else: unknown again
        for k in 90..100 {
            let t = k as f64 * 0.1;
            e.update_3d(t, &arr3(t, vec![d3("2", 1.0, 0.0, SIT)]))
                .unwrap();
        }
        assert_eq!(e.estimate().stature, None);
    }

    /// Found by the demo from `go`: with a 2 s window the top of a box sinking into a
    /// sit-down, still reported standing, made a 1.75 m receiver 1.47 m (and the seated
    /// plan 3.4 cm low).
    #[test]
    fn a_sit_down_does_not_shrink_the_stature() {
        let mut e = only_3d();
        let (stand, sit) = ([0.35, 0.55, 1.75], SIT);
        let mut t = 0.0;
        let step = |e: &mut ContextEstimator, t: f64, size: [f64; 3]| {
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, size)]))
                .unwrap();
        };
        while t < 5.0 {
            step(&mut e, t, stand);
            t += 1.0 / 15.0;
        }
        // a 2 s sit-down: the box shrinks and widens
        let t0 = t;
        while t < t0 + 2.0 {
            let f = (t - t0) / 2.0;
            let size = [0, 1, 2].map(|i| stand[i] + f * (sit[i] - stand[i]));
            step(&mut e, t, size);
            t += 1.0 / 15.0;
        }
        while t < t0 + 5.0 {
            step(&mut e, t, sit);
            t += 1.0 / 15.0;
        }
        let est = e.estimate();
        assert_eq!(est.posture, Posture::Sitting);
        let s = est.stature.unwrap();
        assert!((s - 1.75).abs() <= 0.02, "{s}");
    }

    #[test]
    fn stale_detections_make_the_receiver_lost_and_nan_changes_nothing() {
        let mut e = only_3d();
        for k in 0..10 {
            let t = k as f64 * 0.1;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, STAND)]))
                .unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Standing);
        // Bad input: refused, nothing changes.
        let before = e.estimate();
        assert!(e.update_3d(f64::NAN, &arr3(1.0, vec![])).is_err());
        let wrong_frame = Detection3DArray {
            header: Header::new("map", Time::from_secs_f64(1.0)),
            detections: vec![d3("1", 1.0, 0.0, LIE)],
        };
        assert!(matches!(
            e.update_3d(1.0, &wrong_frame),
            Err(InputError::Frame { .. })
        ));
        let nan_box = arr3(1.0, vec![d3("1", f64::NAN, 0.0, LIE)]);
        e.update_3d(1.0, &nan_box).unwrap();
        assert_eq!(e.estimate().posture, before.posture);
        // Empty frames for longer than stale_timeout: lost.
        let u = e.tick(1.5).unwrap();
        assert_eq!(u.estimate.posture, Posture::Standing);
        let u = e.update_3d(2.1, &arr3(2.1, vec![])).unwrap();
        assert!(u.changed);
        assert_eq!(u.estimate.posture, Posture::Unknown);
        assert_eq!(u.estimate.status, Status::NoReceiver);
        assert_eq!(u.estimate.position, None);
    }

    #[test]
    fn a_bystander_is_not_the_receiver_and_a_far_one_never() {
        let mut e = only_3d();
        let dt = 1.0 / 15.0;
        for k in 0..15 {
            let t = k as f64 * dt;
            e.update_3d(
                t,
                &arr3(t, vec![d3("1", 1.2, 0.0, SIT), d3("2", 1.6, 0.8, STAND)]),
            )
            .unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Sitting);
        assert_eq!(e.estimate().receiver_id.as_deref(), Some("1"));
        // The receiver is missing for two frames while the bystander stays: still sitting.
        for k in 15..17 {
            let t = k as f64 * dt;
            let u = e
                .update_3d(t, &arr3(t, vec![d3("2", 1.0, 0.5, STAND)]))
                .unwrap();
            assert_eq!(u.estimate.posture, Posture::Sitting);
        }
        // A person 4 m away is never a receiver.
        let mut e = only_3d();
        for k in 0..30 {
            let t = k as f64 * dt;
            e.update_3d(t, &arr3(t, vec![d3("9", 4.0, 0.0, STAND)]))
                .unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Unknown);
    }

    #[test]
    fn sources_that_disagree_give_unknown() {
        let mut e = ContextEstimator::new(EstimatorParams::default()).unwrap();
        let dt = 1.0 / 15.0;
        let mut seen_unknown_after_known = false;
        let mut known = false;
        for k in 0..60 {
            let t = k as f64 * dt;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.2, 0.0, STAND)]))
                .unwrap();
            // The image says lying (a wide, low, full box) for the same id.
            let u = e
                .update_2d(t, &arr2(t, vec![d2("1", 320.0, 300.0, 300.0, 100.0)]))
                .unwrap();
            known |= u.estimate.posture != Posture::Unknown;
            if k > 30 && u.estimate.posture == Posture::Unknown {
                assert_eq!(u.estimate.status, Status::Disagreement);
                seen_unknown_after_known = true;
            }
        }
        assert!(seen_unknown_after_known, "known at some point: {known}");
    }

    #[test]
    fn truncated_image_boxes_still_give_the_posture() {
        // A standing person close to the camera, feet out of view: the box is cut at the
        // bottom, its measured kappa 2.0 is a lower bound.
        let mut e = ContextEstimator::new(EstimatorParams {
            use_3d: false,
            ..EstimatorParams::default()
        })
        .unwrap();
        for k in 0..15 {
            let t = k as f64 / 15.0;
            e.update_2d(t, &arr2(t, vec![d2("", 320.0, 300.0, 180.0, 360.0)]))
                .unwrap();
        }
        let est = e.estimate();
        assert_eq!(est.posture, Posture::Standing);
        assert_eq!(est.position, None);
        // Bad parameters are refused with their name.
        let err = ContextEstimator::new(EstimatorParams {
            use_2d: false,
            use_3d: false,
            ..EstimatorParams::default()
        })
        .unwrap_err();
        assert_eq!(err.name, "use_2d/use_3d");
    }

    /// A stand-to-lie passes through sitting's ratios: the pass-through gate reports one
    /// change, standing to lying; without it (`trend_window` 0) sitting is reported on the way.
    #[test]
    fn a_stand_to_lie_is_not_reported_as_sitting_on_the_way() {
        let changes = |trend_window: f64| {
            let mut p = EstimatorParams {
                use_2d: false,
                ..EstimatorParams::default()
            };
            p.filter.trend_window = trend_window;
            let mut e = ContextEstimator::new(p).unwrap();
            let dt = 1.0 / 15.0;
            let mut reported = vec![];
            for k in 0..120 {
                let t = k as f64 * dt;
                // 1 s standing, 2 s going down at an even pace, then lying
                let a = ((t - 1.0) / 2.0).clamp(0.0, 1.0);
                let size = [0, 1, 2].map(|i| STAND[i] + a * (LIE[i] - STAND[i]));
                let u = e
                    .update_3d(t, &arr3(t, vec![d3("1", 1.5, 0.0, size)]))
                    .unwrap();
                if reported.last() != Some(&u.estimate.posture) {
                    reported.push(u.estimate.posture);
                }
            }
            reported
        };
        use Posture::*;
        assert_eq!(changes(0.8), [Unknown, Standing, Lying]);
        assert_eq!(changes(0.0), [Unknown, Standing, Sitting, Lying]);
    }

    /// An image box cut on every side carries no vote; it must not keep the image source's
    /// old lead current, or the sources "disagree" and the posture goes unknown.
    #[test]
    fn a_box_that_says_nothing_keeps_no_source_fresh() {
        let mut e = ContextEstimator::new(EstimatorParams::default()).unwrap();
        let dt = 1.0 / 15.0;
        let mut last = None;
        for k in 0..75 {
            let t = k as f64 * dt;
            e.update_3d(t, &arr3(t, vec![d3("1", 1.0, 0.0, SIT)]))
                .unwrap();
            // 0.4 s of a wide, low image box (lying), then one filling the whole image
            let b = if t < 0.4 {
                d2("1", 320.0, 300.0, 300.0, 100.0)
            } else {
                d2("1", 320.0, 240.0, 640.0, 480.0)
            };
            let u = e.update_2d(t, &arr2(t, vec![b])).unwrap();
            if t > 2.0 {
                assert_ne!(u.estimate.status, Status::Disagreement, "at {t:.2} s");
            }
            last = Some(u.estimate);
        }
        assert_eq!(last.unwrap().posture, Posture::Sitting);
    }

    /// When the 3-D receiver leaves the view, a bystander's image box (another id) adds no
    /// evidence: the receiver is lost, never reported with the bystander's posture.
    #[test]
    fn a_bystanders_image_box_is_not_the_receiver_who_left() {
        let mut e = ContextEstimator::new(EstimatorParams::default()).unwrap();
        let dt = 1.0 / 15.0;
        let mut seen = vec![];
        for k in 0..60 {
            let t = k as f64 * dt;
            let lying = d2("1", 320.0, 300.0, 300.0, 100.0);
            let bystander = d2("2", 500.0, 200.0, 60.0, 180.0);
            let (d3s, d2s) = if t < 2.0 {
                (vec![d3("1", 1.2, 0.0, LIE)], vec![lying, bystander])
            } else {
                (vec![], vec![bystander])
            };
            e.update_3d(t, &arr3(t, d3s)).unwrap();
            let u = e.update_2d(t, &arr2(t, d2s)).unwrap();
            if seen.last() != Some(&u.estimate.posture) {
                seen.push(u.estimate.posture);
            }
        }
        assert_eq!(seen, [Posture::Unknown, Posture::Lying, Posture::Unknown]);
    }

    fn body(id: &str, x: f64, posture: Option<Posture>, head: Option<f64>) -> Body {
        Body {
            id: id.into(),
            position: Some([x, 0.0, 0.9]),
            posture,
            head_height: head,
            wrists: vec![],
        }
    }

    /// An estimator on REP 155 bodies alone (`input: ros4hri`).
    fn ros4hri_only() -> ContextEstimator {
        ContextEstimator::new(EstimatorParams {
            use_2d: false,
            use_3d: false,
            use_ros4hri: true,
            ..EstimatorParams::default()
        })
        .unwrap()
    }

    /// A wrist held out toward the robot is a reach once held for the dwell; a hand by the
    /// side, a swing shorter than the dwell, or a wrist frame gone stale is not.
    #[test]
    fn a_wrist_held_out_toward_the_robot_is_a_reach() {
        let mut e = ros4hri_only();
        let dt = 1.0 / 15.0;
        let mut t = 0.0;
        let run = |e: &mut ContextEstimator, t: &mut f64, secs: f64, wrists: Vec<[f64; 3]>| {
            let end = *t + secs;
            while *t < end {
                let b = Body {
                    wrists: wrists.clone(),
                    ..body("r", 1.2, Some(Posture::Standing), Some(1.6))
                };
                e.update_bodies(*t, &[b]).unwrap();
                *t += dt;
            }
            e.estimate().hand
        };
        // hands by the side (0.05 m ahead): seen, not reaching
        let side = vec![[1.15, 0.2, 0.85], [1.15, -0.2, 0.85]];
        let (w, reaching) = run(&mut e, &mut t, 1.0, side.clone()).unwrap();
        assert!(!reaching);
        assert_eq!(w[0], 1.15);
        // the right arm held out 0.4 m: a reach after 0.3 s, the foremost wrist
        let out = vec![[1.15, 0.2, 0.85], [0.8, -0.1, 1.0]];
        assert!(!run(&mut e, &mut t, 0.15, out.clone()).unwrap().1);
        let (w, reaching) = run(&mut e, &mut t, 0.5, out.clone()).unwrap();
        assert!(reaching);
        assert_eq!(w, [0.8, -0.1, 1.0]);
        // a swing: out for 0.2 s between hanging hands is no reach
        run(&mut e, &mut t, 0.5, side.clone());
        assert!(!run(&mut e, &mut t, 0.2, out.clone()).unwrap().1);
        assert!(!run(&mut e, &mut t, 0.5, side.clone()).unwrap().1);
        // no wrist frames any more: no hand once they are older than max_frame_age
        assert_eq!(run(&mut e, &mut t, 1.0, vec![]), None);
        // non-finite frames say nothing
        assert_eq!(run(&mut e, &mut t, 0.2, vec![[f64::NAN, 0.0, 1.0]]), None);
    }

    /// REP 155 bodies alone: the nearest is the receiver, its stated posture is reported
    /// once it has the evidence, its head frame gives its stature, and it is lost when gone.
    #[test]
    fn ros4hri_bodies_alone_give_receiver_posture_and_stature() {
        let mut e = ros4hri_only();
        let dt = 1.0 / 30.0;
        let mut t = 0.0;
        for _ in 0..30 {
            let bodies = [
                body("far", 2.5, Some(Posture::Lying), Some(0.4)),
                body("near", 1.3, Some(Posture::Standing), Some(1.62)),
            ];
            e.update_bodies(t, &bodies).unwrap();
            t += dt;
        }
        let est = e.estimate();
        assert_eq!(est.posture, Posture::Standing);
        assert_eq!(est.receiver_id.as_deref(), Some("near"));
        assert_eq!(est.position.unwrap()[0], 1.3);
        assert!(
            (est.stature.unwrap() - 1.62 / 0.936).abs() < 1e-9,
            "{:?}",
            est.stature
        );
        // sits down (the detector says so): sitting; the stature stays what standing gave
        for _ in 0..30 {
            e.update_bodies(t, &[body("near", 1.3, Some(Posture::Sitting), Some(1.15))])
                .unwrap();
            t += dt;
        }
        let est = e.estimate();
        assert_eq!(est.posture, Posture::Sitting);
        assert!((est.stature.unwrap() - 1.62 / 0.936).abs() < 1e-9);
        // gone: lost after the stale timeout, and nothing of it remains
        for _ in 0..40 {
            e.update_bodies(t, &[]).unwrap();
            t += dt;
        }
        let est = e.estimate();
        assert_eq!(
            (est.posture, est.status),
            (Posture::Unknown, Status::NoReceiver)
        );
        assert_eq!((est.position, est.stature), (None, None));
        // not enabled: refused by name
        let mut boxes = ContextEstimator::new(EstimatorParams::default()).unwrap();
        assert!(boxes
            .update_bodies(0.0, &[])
            .unwrap_err()
            .to_string()
            .contains("ros4hri"));
    }

    /// With 3-D boxes, the stated posture is fused, not copied: a detector that says
    /// "standing" for a body whose box is clearly lying does not make it standing.
    #[test]
    fn ros4hri_posture_is_fused_with_the_boxes() {
        let mut e = ContextEstimator::new(EstimatorParams {
            use_2d: false,
            use_ros4hri: true,
            ..EstimatorParams::default()
        })
        .unwrap();
        let dt = 1.0 / 15.0;
        for k in 0..45 {
            let t = k as f64 * dt;
            e.update_3d(t, &arr3(t, vec![d3("7", 1.2, 0.0, LIE)]))
                .unwrap();
            let mut b = body("7", 1.2, Some(Posture::Standing), None);
            b.position = Some([1.2, 0.0, 0.3]);
            e.update_bodies(t, &[b]).unwrap();
        }
        assert_eq!(e.estimate().posture, Posture::Lying);
        // and agreeing, they report it
        let mut f = ContextEstimator::new(EstimatorParams {
            use_2d: false,
            use_ros4hri: true,
            ..EstimatorParams::default()
        })
        .unwrap();
        for k in 0..15 {
            let t = k as f64 * dt;
            f.update_3d(t, &arr3(t, vec![d3("7", 1.2, 0.0, SIT)]))
                .unwrap();
            f.update_bodies(t, &[body("7", 1.2, Some(Posture::Sitting), None)])
                .unwrap();
        }
        assert_eq!(f.estimate().posture, Posture::Sitting);
    }
}
