//! Receiver posture from a person's bounding box, with temporal filtering.
//!
//! The classifier is the original work's: `kappa = height / width` of the person's box,
//! standing `[1.65, 5.0]`, sitting `[0.6, 1.65)`, lying `[0, 0.6)` (spec §2). Boxes outside
//! `[0, max_ratio]` (e.g. a box truncated to a sliver) are `Unknown`. For 3-D boxes the
//! same ratio uses the vertical size over the larger horizontal extent.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// The receiver's posture. `Unknown` is never planned for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Posture {
    #[default]
    Unknown,
    Standing,
    Sitting,
    Lying,
}

impl Posture {
    /// The three postures a hand-over is planned for, in context-vector order.
    pub const KNOWN: [Posture; 3] = [Posture::Standing, Posture::Sitting, Posture::Lying];

    /// `hsr_handover_msgs/ReceiverContext` constant.
    pub fn to_msg(self) -> u8 {
        match self {
            Posture::Unknown => 0,
            Posture::Standing => 1,
            Posture::Sitting => 2,
            Posture::Lying => 3,
        }
    }

    /// From the message constant; unknown values are `None`.
    pub fn from_msg(v: u8) -> Option<Posture> {
        match v {
            0 => Some(Posture::Unknown),
            1 => Some(Posture::Standing),
            2 => Some(Posture::Sitting),
            3 => Some(Posture::Lying),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Posture::Unknown => "unknown",
            Posture::Standing => "standing",
            Posture::Sitting => "sitting",
            Posture::Lying => "lying",
        }
    }

    /// Index in [`Posture::KNOWN`], `None` for `Unknown`.
    pub fn index(self) -> Option<usize> {
        Posture::KNOWN.iter().position(|p| *p == self)
    }
}

impl std::str::FromStr for Posture {
    type Err = String;
    fn from_str(s: &str) -> Result<Posture, String> {
        match s.to_ascii_lowercase().as_str() {
            "standing" | "stand" => Ok(Posture::Standing),
            "sitting" | "seated" | "sit" => Ok(Posture::Sitting),
            "lying" | "lie" => Ok(Posture::Lying),
            "unknown" => Ok(Posture::Unknown),
            _ => Err(format!("unknown posture {s:?} (standing, sitting, lying)")),
        }
    }
}

impl std::fmt::Display for Posture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Ratio thresholds (defaults: spec §2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PostureThresholds {
    /// Below this ratio: lying.
    pub lying_below: f64,
    /// From this ratio up to `max_ratio`: standing. In between: sitting.
    pub standing_from: f64,
    /// Above this ratio the box is implausible for a whole person: unknown.
    pub max_ratio: f64,
}

impl Default for PostureThresholds {
    fn default() -> Self {
        PostureThresholds {
            lying_below: 0.6,
            standing_from: 1.65,
            max_ratio: 5.0,
        }
    }
}

/// Posture from `kappa = height / width`.
pub fn classify_ratio(kappa: f64, th: &PostureThresholds) -> Posture {
    if !kappa.is_finite() || kappa < 0.0 || kappa > th.max_ratio {
        Posture::Unknown
    } else if kappa < th.lying_below {
        Posture::Lying
    } else if kappa < th.standing_from {
        Posture::Sitting
    } else {
        Posture::Standing
    }
}

/// Posture of a box with the given height and width (any units); degenerate boxes are unknown.
pub fn classify_box(height: f64, width: f64, th: &PostureThresholds) -> Posture {
    if !(height.is_finite() && width.is_finite()) || height <= 0.0 || width <= 0.0 {
        return Posture::Unknown;
    }
    classify_ratio(height / width, th)
}

/// Temporal filter: a sliding window majority vote with hysteresis. The reported posture
/// changes only when a new posture holds a `switch_fraction` majority of the window, so a
/// single-frame glitch never flips it.
#[derive(Debug, Clone)]
pub struct PostureFilter {
    window: VecDeque<Posture>,
    size: usize,
    switch_fraction: f64,
    current: Posture,
}

impl PostureFilter {
    /// `size` frames (≥ 1); `switch_fraction` in (0.5, 1].
    pub fn new(size: usize, switch_fraction: f64) -> PostureFilter {
        PostureFilter {
            window: VecDeque::with_capacity(size.max(1)),
            size: size.max(1),
            switch_fraction: switch_fraction.clamp(0.5, 1.0),
            current: Posture::Unknown,
        }
    }

    /// Adds one frame's classification; returns the filtered posture and its confidence
    /// (fraction of the window that agrees with it).
    pub fn push(&mut self, p: Posture) -> (Posture, f64) {
        if self.window.len() == self.size {
            self.window.pop_front();
        }
        self.window.push_back(p);
        let count = |q: Posture| self.window.iter().filter(|x| **x == q).count();
        let n = self.window.len() as f64;
        let (best, best_n) = [
            Posture::Standing,
            Posture::Sitting,
            Posture::Lying,
            Posture::Unknown,
        ]
        .into_iter()
        .map(|q| (q, count(q)))
        .max_by_key(|(_, c)| *c)
        .unwrap_or((Posture::Unknown, 0));
        let needed = (self.switch_fraction * self.size as f64).ceil() as usize;
        if best != self.current && best_n >= needed.min(self.size) {
            self.current = best;
        }
        (self.current, count(self.current) as f64 / n)
    }

    /// Forgets everything (e.g. detections went stale).
    pub fn reset(&mut self) {
        self.window.clear();
        self.current = Posture::Unknown;
    }

    pub fn current(&self) -> Posture {
        self.current
    }

    /// Fraction of the window that agrees with the current posture.
    pub fn confidence(&self) -> f64 {
        if self.window.is_empty() {
            return 0.0;
        }
        self.window.iter().filter(|x| **x == self.current).count() as f64 / self.window.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_thresholds() {
        let th = PostureThresholds::default();
        assert_eq!(classify_ratio(3.0, &th), Posture::Standing);
        assert_eq!(classify_ratio(1.65, &th), Posture::Standing);
        assert_eq!(classify_ratio(1.649, &th), Posture::Sitting);
        assert_eq!(classify_ratio(0.6, &th), Posture::Sitting);
        assert_eq!(classify_ratio(0.59, &th), Posture::Lying);
        assert_eq!(classify_ratio(5.01, &th), Posture::Unknown);
        assert_eq!(classify_ratio(f64::NAN, &th), Posture::Unknown);
        assert_eq!(classify_box(1.0, 0.0, &th), Posture::Unknown);
        assert_eq!(classify_box(0.5, 1.9, &th), Posture::Lying);
    }

    #[test]
    fn filter_ignores_single_glitches_and_follows_real_changes() {
        let mut f = PostureFilter::new(5, 0.6);
        for _ in 0..5 {
            f.push(Posture::Standing);
        }
        assert_eq!(f.push(Posture::Lying).0, Posture::Standing);
        assert_eq!(f.push(Posture::Standing).0, Posture::Standing);
        let mut changed_after = None;
        for i in 0..5 {
            if f.push(Posture::Sitting).0 == Posture::Sitting {
                changed_after = Some(i + 1);
                break;
            }
        }
        assert_eq!(changed_after, Some(3));
    }

    #[test]
    fn message_constants_round_trip() {
        for p in [
            Posture::Unknown,
            Posture::Standing,
            Posture::Sitting,
            Posture::Lying,
        ] {
            assert_eq!(Posture::from_msg(p.to_msg()), Some(p));
        }
        assert_eq!(Posture::from_msg(9), None);
    }
}
