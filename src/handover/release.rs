//! Deciding that the receiver has taken hold and pulls: when to open the gripper.
//!
//! Two detectors over the wrist force/torque sensor's force (sensor frame), the same
//! interface, so the suite can compare them on the same streams:
//!
//! * [`CusumFz`], the original work's (spec §2): a CUSUM log-likelihood ratio on the force's
//!   z component relative to its value when armed, `N(0, 1)` against `N(−6, 1)` (the pull
//!   lowers `F_z` by about 6 N), threshold 1. One axis only, and it assumes the hand is at
//!   rest: a sideways pull or a lift is missed, an orientation change or a bump along z
//!   looks like a pull.
//! * [`PullDetector`], the suite's: the residual `r = F − F̂` of the whole force vector
//!   against the [payload model](super::payload) (object weight in the current orientation,
//!   its inertial force from the hand's acceleration, the sensor bias — learned while
//!   nobody touches the object, so a moving arm is compensated and an early grab is still
//!   seen), then a sequential test: a CUSUM of `min(|r|, clip) − drift` in N·s, firing at
//!   `threshold`. Clipping bounds what a short impulse can add (a bump of `clip` for less
//!   than `threshold / (clip − drift)` seconds does not fire), the drift keeps sensor noise
//!   from accumulating, and the statistic's last departure from zero estimates the pull's
//!   onset. When the receiver's direction is known, a residual pointing back at the robot
//!   (more than 120° from the hand → receiver direction, horizontally) adds no evidence
//!   and is learned into the model: people take by pulling toward themselves or lifting,
//!   and a hold that began before arming (in the baseline) shows as exactly such a change
//!   when it ends. Forces follow the payload model's convention: what the load applies to
//!   the sensor (its weight points down). Units are seconds and newtons, so the sensor's
//!   rate does not matter; a sample counts for at most the sensor's typical period (the
//!   median of the recent intervals), so a lost sample adds no evidence instead of
//!   stretching its neighbour's over the gap (a bump next to a lost sample would otherwise
//!   count twice).

use nalgebra::Vector3;

use super::payload::{PayloadModel, PayloadSettings, SensorMotion};

/// What a detector says after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Detection {
    /// It fired at this sample.
    pub fired: bool,
    /// Its estimate of when the change began (s), while the statistic is above zero.
    pub onset: Option<f64>,
    /// The test statistic over its threshold (fires at 1).
    pub statistic: f64,
    /// The force change it sees (N): `|r|` (or `|ΔF_z|`).
    pub force_change: f64,
    /// Its direction in the world (unit), where the detector knows it.
    pub direction: Option<Vector3<f64>>,
}

/// A release detector: armed at a time, fed force samples, fires once.
pub trait ReleaseDetector {
    /// Starts deciding at `t` (forgets the previous statistic; the first samples after it
    /// form the baseline).
    fn arm(&mut self, t: f64);
    /// One sample: time (s), force in the sensor frame (N), where the sensor is.
    fn update(&mut self, t: f64, force: &Vector3<f64>, motion: &SensorMotion) -> Detection;
    /// A short name.
    fn name(&self) -> &'static str;
}

/// Settings of [`PullDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PullSettings {
    /// Residual below `max(drift, noise_factor × σ)` counts as no change (N); σ is the
    /// sensor noise measured over the baseline window (per axis).
    pub drift: f64,
    pub noise_factor: f64,
    /// A sample adds at most this (N).
    pub clip: f64,
    /// Fires when the CUSUM reaches this (N·s).
    pub threshold: f64,
    /// After arming, this long the samples only teach the payload model (s).
    pub baseline_window: f64,
    /// The payload model keeps learning while the statistic is below this share of the
    /// threshold (and the sample below the clip).
    pub adapt_below: f64,
    pub payload: PayloadSettings,
}

impl Default for PullSettings {
    fn default() -> Self {
        PullSettings {
            drift: 0.75,
            noise_factor: 2.5,
            clip: 4.0,
            threshold: 0.18,
            baseline_window: 0.3,
            adapt_below: 0.5,
            payload: PayloadSettings::default(),
        }
    }
}

impl PullSettings {
    pub fn validate(&self) -> Result<(), String> {
        let p = &self.payload;
        let ok = self.drift > 0.0
            && self.noise_factor >= 0.0
            && self.noise_factor.is_finite()
            && self.clip > self.drift
            && self.threshold > 0.0
            && self.baseline_window >= 0.0
            && (0.0..=1.0).contains(&self.adapt_below)
            && self.clip.is_finite()
            && self.threshold.is_finite()
            && self.baseline_window.is_finite()
            && p.mass >= 0.0
            && p.mass.is_finite()
            && p.mass_std > 0.0
            && p.bias_std > 0.0
            && p.noise > 0.0
            && p.memory > 0.0;
        if ok {
            Ok(())
        } else {
            Err(format!("release detector: need drift > 0, clip > drift, threshold > 0, baseline_window >= 0, a mass >= 0 and positive uncertainties (got {self:?})"))
        }
    }

    /// The longest full-strength impulse (at `clip` or above) that does not fire (s), at
    /// the smallest drift.
    pub fn longest_ignored_impulse(&self) -> f64 {
        self.threshold / (self.clip - self.drift)
    }
}

/// The suite's release detector (see the module docs).
#[derive(Debug, Clone)]
pub struct PullDetector {
    settings: PullSettings,
    payload: PayloadModel,
    armed_at: Option<f64>,
    last_t: Option<f64>,
    sum: f64,
    onset: Option<f64>,
    fired: bool,
    /// Baseline samples: count, per-axis sums and sums of squares.
    noise: (usize, Vector3<f64>, Vector3<f64>),
    /// `max(drift, noise_factor σ)` once the baseline is over.
    reference: f64,
    /// The payload model's uncertainty where the baseline left it (N).
    known: f64,
    /// Since when the residual has pointed back at the robot (s).
    toward_robot_since: Option<f64>,
    /// The last intervals between samples (s), for the sensor's typical period.
    gaps: [f64; GAP_HISTORY],
    gaps_seen: usize,
}

/// How many standard deviations of the payload model's own uncertainty
/// ([`PayloadModel::uncertainty`]), beyond what it was at the end of the baseline, a residual
/// may have and count as no change. At the orientation the baseline was learned in nothing
/// changes; where the wrist has turned the object to an orientation the model has not seen
/// (a reconfiguration from hsrb_interface's `go` pose, a tilted start) a wrong mass shows as
/// a residual of up to `Δm g |ΔR|`, which this keeps from firing while the model learns it.
const MODEL_ERROR_FACTOR: f64 = 2.0;

/// How long a change toward the robot must last to be learned as the new normal (s): a
/// hold ending lasts, a bump (tens of milliseconds) does not.
const PERSISTENT: f64 = 0.2;

/// How many intervals the typical sample period is the median of.
const GAP_HISTORY: usize = 15;

impl PullDetector {
    pub fn new(settings: PullSettings) -> PullDetector {
        PullDetector {
            settings,
            payload: PayloadModel::new(settings.payload),
            armed_at: None,
            last_t: None,
            sum: 0.0,
            onset: None,
            fired: false,
            noise: (0, Vector3::zeros(), Vector3::zeros()),
            reference: settings.drift,
            known: 0.0,
            toward_robot_since: None,
            gaps: [0.0; GAP_HISTORY],
            gaps_seen: 0,
        }
    }

    /// How long a sample after a gap of `gap` seconds counts for: the gap, but at most
    /// 1.25 × the median of the recent intervals (and [`Self::MAX_GAP`]).
    fn sample_weight(&mut self, gap: f64) -> f64 {
        if gap > 0.0 {
            self.gaps[self.gaps_seen % GAP_HISTORY] = gap;
            self.gaps_seen += 1;
        }
        let n = self.gaps_seen.min(GAP_HISTORY);
        if n == 0 {
            return gap.min(Self::MAX_GAP);
        }
        let mut recent = self.gaps;
        let recent = &mut recent[..n];
        recent.sort_by(f64::total_cmp);
        gap.min(1.25 * recent[n / 2]).min(Self::MAX_GAP)
    }

    /// The residual level below which a sample counts as no change (N).
    pub fn reference(&self) -> f64 {
        self.reference
    }

    /// The payload model as learned so far.
    pub fn payload(&self) -> &PayloadModel {
        &self.payload
    }

    /// Longest gap between samples that still counts as continuous (s).
    const MAX_GAP: f64 = 0.05;
}

impl ReleaseDetector for PullDetector {
    fn name(&self) -> &'static str {
        "pull"
    }

    fn arm(&mut self, t: f64) {
        self.armed_at = Some(t);
        self.sum = 0.0;
        self.onset = None;
        self.fired = false;
        self.noise = (0, Vector3::zeros(), Vector3::zeros());
    }

    fn update(&mut self, t: f64, force: &Vector3<f64>, motion: &SensorMotion) -> Detection {
        if !(t.is_finite() && force.iter().all(|v| v.is_finite())) {
            return Detection {
                statistic: self.sum / self.settings.threshold,
                onset: self.onset,
                ..Detection::default()
            };
        }
        let gap = self.last_t.map_or(0.0, |t0| (t - t0).max(0.0));
        let dt = self.sample_weight(gap);
        self.last_t = Some(t);
        let residual = force - self.payload.predict(motion);
        let e = residual.norm();
        // more than 120° away from the receiver's direction: pointing back at the robot
        let toward_robot = motion
            .toward_receiver
            .is_some_and(|u| (motion.rotation * residual).dot(&u) < -0.5 * e);
        let Some(armed) = self.armed_at else {
            // not deciding: keep learning what "nobody touches it" looks like
            self.payload.update(t, motion, force);
            return Detection {
                force_change: e,
                ..Detection::default()
            };
        };
        if t < armed + self.settings.baseline_window {
            self.payload.update(t, motion, force);
            let (n, sum, sq) = &mut self.noise;
            *n += 1;
            *sum += force;
            *sq += force.component_mul(force);
            return Detection {
                force_change: e,
                ..Detection::default()
            };
        }
        if self.noise.0 > 0 {
            // the end of the baseline: the sensor noise sets the reference level
            let (n, sum, sq) = self.noise;
            let sigma = if n >= 5 {
                let mean = sum / n as f64;
                let var = sq / n as f64 - mean.component_mul(&mean);
                (var.map(|v| v.max(0.0)).sum() / 3.0).sqrt()
            } else {
                self.settings.payload.noise
            };
            self.reference = self.settings.drift.max(self.settings.noise_factor * sigma);
            self.known = self.payload.uncertainty(motion);
            self.noise.0 = 0;
        }
        let s = &self.settings;
        // What the payload model cannot know yet where the sensor now is (a wrist turned to
        // an orientation the model has not seen, with a mass that is not the one the goal
        // said) counts as no change, and is learned from.
        let unknown = MODEL_ERROR_FACTOR * (self.payload.uncertainty(motion) - self.known).max(0.0);
        let reference = self.reference + unknown;
        let before = self.sum;
        let evidence = if toward_robot { 0.0 } else { e.min(s.clip) };
        self.sum = (self.sum + (evidence - reference) * dt).max(0.0);
        if self.sum > 0.0 && before == 0.0 {
            self.onset = Some(t - dt);
        }
        if self.sum == 0.0 {
            self.onset = None;
        }
        // Keep learning while the evidence is weak: a model error that grows slowly (an
        // unknown mass showing as the wrist turns) is absorbed, a pull — above the clip
        // within tens of milliseconds — is not. A change toward the robot is no pull, and
        // once it has lasted `PERSISTENT` it is learned whatever its size: when a hold that
        // was in the baseline ends, the model returns to the bare object, so a later pull
        // is seen. A short push (a bump) is not learned: learned, it would leave the mass
        // estimate wrong, which shows as a force as soon as the wrist turns.
        let since = match (toward_robot, self.toward_robot_since) {
            (true, Some(since)) => Some(since),
            (true, None) => Some(t),
            (false, _) => None,
        };
        self.toward_robot_since = since;
        let persistent = since.is_some_and(|since| t - since >= PERSISTENT);
        let weak = e < s.clip + unknown && !toward_robot;
        if (weak || persistent) && self.sum < s.adapt_below * s.threshold {
            self.payload.update(t, motion, force);
        }
        let fired = !self.fired && self.sum >= s.threshold;
        self.fired |= fired;
        Detection {
            fired,
            onset: self.onset,
            statistic: self.sum / s.threshold,
            force_change: e,
            direction: (e > 1e-9).then(|| motion.rotation * (residual / e)),
        }
    }
}

/// The original work's detector (see the module docs): CUSUM of the LLR of `N(−6, 1)`
/// against `N(0, 1)` on `F_z − F_z(armed)`, threshold 1, one step per sample.
#[derive(Debug, Clone, Default)]
pub struct CusumFz {
    /// The baseline is the mean of the samples in this window after arming (s).
    pub baseline_window: f64,
    armed_at: Option<f64>,
    baseline: (f64, usize),
    sum: f64,
    onset: Option<f64>,
    fired: bool,
    last_t: f64,
}

impl CusumFz {
    /// Mean shift of the pull and the threshold (spec §2).
    pub const SHIFT: f64 = -6.0;
    pub const THRESHOLD: f64 = 1.0;

    pub fn new(baseline_window: f64) -> CusumFz {
        CusumFz {
            baseline_window,
            ..CusumFz::default()
        }
    }
}

impl ReleaseDetector for CusumFz {
    fn name(&self) -> &'static str {
        "cusum_fz"
    }

    fn arm(&mut self, t: f64) {
        *self = CusumFz {
            armed_at: Some(t),
            ..CusumFz::new(self.baseline_window)
        };
    }

    fn update(&mut self, t: f64, force: &Vector3<f64>, _motion: &SensorMotion) -> Detection {
        let Some(armed) = self.armed_at else {
            return Detection::default();
        };
        if !(force.z.is_finite() && t.is_finite()) {
            return Detection::default();
        }
        if t < armed + self.baseline_window || self.baseline.1 == 0 {
            let (m, n) = self.baseline;
            self.baseline = ((m * n as f64 + force.z) / (n + 1) as f64, n + 1);
            self.last_t = t;
            return Detection::default();
        }
        let x = force.z - self.baseline.0;
        // log N(x; μ, 1) / N(x; 0, 1) = μ x − μ² / 2
        let llr = Self::SHIFT * x - Self::SHIFT * Self::SHIFT / 2.0;
        let before = self.sum;
        self.sum = (self.sum + llr).max(0.0);
        if self.sum > 0.0 && before == 0.0 {
            self.onset = Some(self.last_t);
        }
        if self.sum == 0.0 {
            self.onset = None;
        }
        self.last_t = t;
        let fired = !self.fired && self.sum > Self::THRESHOLD;
        self.fired |= fired;
        Detection {
            fired,
            onset: self.onset,
            statistic: self.sum / Self::THRESHOLD,
            force_change: x.abs(),
            direction: None,
        }
    }
}

/// A recorded force stream through a detector.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Replay {
    pub detector: &'static str,
    /// When it was armed and when its baseline ended (s, the stream's time).
    pub armed_at: f64,
    /// The first sample it fired at (s), `None` if never.
    pub fired_at: Option<f64>,
    /// Its estimate of the change's onset when it fired (s).
    pub onset: Option<f64>,
    /// The largest statistic over the threshold before it fired (or overall).
    pub peak_statistic: f64,
    /// The force change when it fired (N).
    pub force_change_at_fire: Option<f64>,
    pub samples: usize,
}

/// Feeds `samples` (time in s, force in N) from `start` to `end` through `detector`, armed
/// at `start`; the sensor is taken as still (no kinematics in a recording).
pub fn replay(
    detector: &mut dyn ReleaseDetector,
    samples: &[(f64, Vector3<f64>)],
    start: f64,
    end: f64,
) -> Replay {
    let still = SensorMotion::still();
    let mut out = Replay {
        detector: detector.name(),
        armed_at: start,
        fired_at: None,
        onset: None,
        peak_statistic: 0.0,
        force_change_at_fire: None,
        samples: 0,
    };
    detector.arm(start);
    for (t, f) in samples.iter().filter(|(t, _)| *t >= start && *t <= end) {
        let d = detector.update(*t, f, &still);
        out.samples += 1;
        if out.fired_at.is_none() {
            out.peak_statistic = out.peak_statistic.max(d.statistic);
        }
        if d.fired && out.fired_at.is_none() {
            out.fired_at = Some(*t);
            out.onset = d.onset;
            out.force_change_at_fire = Some(d.force_change);
        }
    }
    out
}

/// The forces of a `geometry_msgs/msg/WrenchStamped` topic of a rosbag2 bag, timed in
/// seconds from the bag's first message.
pub fn bag_forces(
    bag: &std::path::Path,
    topic: &str,
) -> Result<Vec<(f64, Vector3<f64>)>, crate::io::bag::BagError> {
    forces_of(&crate::io::bag::BagReader::open(bag)?, topic)
}

/// [`bag_forces`] of an opened bag.
pub fn forces_of(
    reader: &crate::io::bag::BagReader,
    topic: &str,
) -> Result<Vec<(f64, Vector3<f64>)>, crate::io::bag::BagError> {
    use hsr_handover_msgs::geometry_msgs::WrenchStamped;
    let t0 = reader.start_time_ns();
    Ok(reader
        .read_topic::<WrenchStamped>(topic)?
        .into_iter()
        .map(|(t, w)| {
            let f = w.wrench.force;
            (
                (t.saturating_sub(t0)) as f64 * 1e-9,
                Vector3::new(f.x, f.y, f.z),
            )
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// 100 Hz samples of `f(t)` plus noise σ = 0.5 N per axis through `d`, armed at 0; the
    /// first time it fires.
    fn first_fire(
        d: &mut dyn ReleaseDetector,
        seconds: f64,
        f: impl Fn(f64) -> Vector3<f64>,
        seed: u64,
    ) -> Option<f64> {
        let mut rng = Rng::new(seed);
        let base = Vector3::new(0.3, -0.2, -2.9); // 0.3 kg and a bias
        let m = SensorMotion::still();
        d.arm(0.0);
        let mut out = None;
        for k in 0..(seconds * 100.0) as usize {
            let t = k as f64 * 0.01;
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
            if d.update(t, &(base + f(t) + noise), &m).fired && out.is_none() {
                out = Some(t);
            }
        }
        out
    }

    /// A pull of `n` newtons rising (raised cosine) over 0.1 s from `t0`, along `dir`.
    fn pull(t0: f64, n: f64, dir: Vector3<f64>) -> impl Fn(f64) -> Vector3<f64> {
        move |t| {
            let s = ((t - t0) / 0.1).clamp(0.0, 1.0);
            dir.normalize() * n * 0.5 * (1.0 - (std::f64::consts::PI * s).cos())
        }
    }

    /// A receiver who held the object before the detector was armed (their pull is in its
    /// baseline) lets go at 1 s, then grasps and pulls again at 5 s: with their direction
    /// known the letting go is no pull (it points back at the robot) and the new pull is
    /// found; without it the letting go looks like a pull (the gripper would open with
    /// nobody holding the object).
    #[test]
    fn letting_go_of_a_hold_from_before_arming_is_no_pull() {
        let hold = Vector3::new(5.0, 0.0, 0.5); // toward the receiver (+x), lifting a little
        let force = |t: f64| {
            let weight = Vector3::new(0.3, -0.2, -2.9);
            let held = if t < 1.0 { hold } else { Vector3::zeros() };
            weight + held + pull(5.0, 5.0, hold)(t)
        };
        let run = |toward: Option<Vector3<f64>>| {
            let mut d = PullDetector::new(PullSettings::default());
            let m = SensorMotion {
                toward_receiver: toward,
                ..SensorMotion::still()
            };
            let mut rng = Rng::new(3);
            d.arm(0.0);
            (0..700).map(|k| k as f64 * 0.01).find(|&t| {
                let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
                d.update(t, &(force(t) + noise), &m).fired
            })
        };
        let at = run(Some(Vector3::x())).expect("the new pull is found");
        assert!((5.0..=5.15).contains(&at), "{at}");
        let blind = run(None).expect("fires");
        assert!(
            blind < 1.2,
            "without a direction the letting go fires: {blind}"
        );
    }

    #[test]
    fn a_5_newton_pull_in_any_direction_is_found_within_150_ms() {
        for (i, dir) in [
            Vector3::z(),
            -Vector3::z(),
            Vector3::x(),
            Vector3::new(0.6, 0.0, 0.8),
        ]
        .into_iter()
        .enumerate()
        {
            let mut d = PullDetector::new(PullSettings::default());
            let at = first_fire(&mut d, 3.0, pull(1.5, 5.0, -dir), i as u64).expect("fires");
            assert!((1.5..=1.65).contains(&at), "{dir:?}: {at}");
        }
    }

    #[test]
    fn noise_and_a_bump_do_not_fire_but_the_original_fires_on_the_bump() {
        let bump = |t: f64| {
            // 8 N along -z for 50 ms (half sine)
            let s = (t - 1.0) / 0.05;
            if (0.0..1.0).contains(&s) {
                Vector3::new(0.0, 0.0, -8.0 * (std::f64::consts::PI * s).sin())
            } else {
                Vector3::zeros()
            }
        };
        for seed in 0..20 {
            let mut d = PullDetector::new(PullSettings::default());
            assert_eq!(first_fire(&mut d, 3.0, bump, seed), None, "seed {seed}");
            let mut d = PullDetector::new(PullSettings::default());
            assert_eq!(first_fire(&mut d, 3.0, |_| Vector3::zeros(), seed), None);
        }
        let mut c = CusumFz::new(0.3);
        assert!(first_fire(&mut c, 3.0, bump, 1).is_some());
    }

    /// [`first_fire`] with the samples where `lost(k)` never arriving.
    fn first_fire_lossy(
        d: &mut dyn ReleaseDetector,
        f: impl Fn(f64) -> Vector3<f64>,
        lost: impl Fn(usize) -> bool,
        seed: u64,
    ) -> Option<f64> {
        let mut rng = Rng::new(seed);
        let base = Vector3::new(0.3, -0.2, -2.9);
        let m = SensorMotion::still();
        d.arm(0.0);
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
            if !lost(k) && d.update(t, &(base + f(t) + noise), &m).fired {
                return Some(t);
            }
        }
        None
    }

    /// Found by the lossy-network property (tests/properties.rs, hand-over 467): a bump
    /// next to lost samples counted for the whole gap and fired. A lost sample now adds
    /// nothing, and a pull is still found with a fifth of the samples lost.
    #[test]
    fn lost_samples_neither_stretch_a_bump_into_a_pull_nor_hide_a_pull() {
        // a sharp 8 N knock for 40 ms (four samples)
        let bump = |t: f64| {
            if (0.995..1.035).contains(&t) {
                Vector3::new(0.0, 0.0, -8.0)
            } else {
                Vector3::zeros()
            }
        };
        // the four samples before it lost: its first sample follows a 50 ms gap
        let around_bump = |k: usize| (96..100).contains(&k);
        for seed in 0..20 {
            let mut d = PullDetector::new(PullSettings::default());
            assert_eq!(
                first_fire_lossy(&mut d, bump, around_bump, seed),
                None,
                "seed {seed}"
            );
            let mut d = PullDetector::new(PullSettings::default());
            let mut rng = Rng::new(100 + seed);
            let lost: Vec<bool> = (0..300).map(|_| rng.uniform() < 0.2).collect();
            let at = first_fire_lossy(&mut d, pull(1.5, 5.0, Vector3::z()), |k| lost[k], seed)
                .expect("a pull is found");
            assert!((1.5..=1.7).contains(&at), "seed {seed}: {at}");
        }
    }

    #[test]
    fn the_original_misses_a_sideways_pull() {
        let mut c = CusumFz::new(0.3);
        assert_eq!(
            first_fire(&mut c, 3.0, pull(1.5, 5.0, Vector3::x()), 2),
            None
        );
        let mut c = CusumFz::new(0.3);
        let at = first_fire(&mut c, 3.0, pull(1.5, 6.0, -Vector3::z()), 2).expect("fires");
        assert!((1.5..1.7).contains(&at), "{at}");
    }

    #[test]
    fn the_onset_estimate_is_near_the_true_onset() {
        let mut d = PullDetector::new(PullSettings::default());
        let mut rng = Rng::new(4);
        let m = SensorMotion::still();
        d.arm(0.0);
        let f = pull(1.0, 5.0, Vector3::z());
        for k in 0..200 {
            let t = k as f64 * 0.01;
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
            let det = d.update(t, &(f(t) + noise), &m);
            if det.fired {
                let onset = det.onset.unwrap();
                assert!((0.95..1.1).contains(&onset), "{onset}");
                return;
            }
        }
        panic!("did not fire");
    }

    /// The real human hand-over: armed at 2.3 s (the giver holds the baton), it must fire
    /// after the taker's grip first exceeds 1 N (3.12 s) and at most 100 ms after the
    /// giver's grip falls below half its holding level (3.28 s), never before.
    #[test]
    fn fires_when_the_human_taker_takes_the_baton() {
        let bag = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/bags/kth_handover_demo");
        let forces = bag_forces(&bag, "/wrench/interaction").expect("the KTH bag in ../shared");
        let r = replay(
            &mut PullDetector::new(PullSettings::default()),
            &forces,
            2.3,
            6.7,
        );
        let at = r.fired_at.expect("fires");
        assert!((3.12..=3.38).contains(&at), "{r:?}");
        // and the giver's own grip-release times are where the spec says
        let giver = bag_forces(&bag, "/wrench/giver").unwrap();
        let holding = giver
            .iter()
            .filter(|(t, _)| (2.3..2.9).contains(t))
            .map(|(_, f)| f.norm())
            .sum::<f64>()
            / giver.iter().filter(|(t, _)| (2.3..2.9).contains(t)).count() as f64;
        let half = giver
            .iter()
            .find(|(t, f)| *t > 2.9 && f.norm() < holding / 2.0)
            .map(|(t, _)| *t)
            .unwrap();
        assert!((3.2..3.35).contains(&half), "{half}");
        assert!(at <= half + 0.1, "{at} vs {half}");
    }

    #[test]
    fn bad_settings_and_samples_are_refused() {
        assert!(PullSettings {
            clip: 0.5,
            ..Default::default()
        }
        .validate()
        .is_err());
        let mut d = PullDetector::new(PullSettings::default());
        d.arm(0.0);
        let det = d.update(
            0.5,
            &Vector3::new(f64::NAN, 0.0, 0.0),
            &SensorMotion::still(),
        );
        assert!(!det.fired);
        assert!(PullSettings::default().longest_ignored_impulse() > 0.05);
    }
}
