//! Receiver posture from a person's bounding box, with temporal filtering.
//!
//! The classifier is the original work's: `kappa = height / width` of the person's box,
//! standing `[1.65, 5.0]`, sitting `[0.6, 1.65)`, lying `[0, 0.6)` (spec §2). Boxes outside
//! `[0, max_ratio]` (e.g. a box truncated to a sliver) are `Unknown`. For 3-D boxes the
//! same ratio uses the vertical size over the larger horizontal extent.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Declares [`Posture`] and [`POSTURES`] from one list of rows, so that a posture class is
/// one row: everything else (context vector, policy features, training draws, reward
/// targets, message codes, κ intervals, synthetic bodies) derives from the table.
macro_rules! postures {
    ($($variant:ident { name: $name:literal, aliases: [$($alias:literal),*], msg: $msg:literal,
        kappa_from: $from:literal, body: $body:expr $(,)? }),+ $(,)?) => {
        /// The receiver's posture. `Unknown` is never planned for.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
        #[serde(rename_all = "lowercase")]
        pub enum Posture {
            #[default]
            Unknown,
            $($variant),+
        }

        /// The posture classes a hand-over is planned for, in context-vector order.
        pub const POSTURES: &[PostureClass] = &[
            $(PostureClass {
                posture: Posture::$variant,
                name: $name,
                aliases: &[$($alias),*],
                msg: $msg,
                kappa_from: $from,
                body: $body,
            }),+
        ];
    };
}

postures! {
    Standing { name: "standing", aliases: ["stand"], msg: 1, kappa_from: 1.65, body: [0.35, 0.55, 1.70, 0.85] },
    Sitting { name: "sitting", aliases: ["seated", "sit"], msg: 2, kappa_from: 0.6, body: [0.35, 0.85, 1.20, 0.62] },
    Lying { name: "lying", aliases: ["lie"], msg: 3, kappa_from: 0.0, body: [1.80, 0.60, 0.55, 0.55] },
}

/// One posture class: a row of [`POSTURES`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureClass {
    pub posture: Posture,
    /// Lower-case name: context label, reward-target key, scenario label, CLI value.
    pub name: &'static str,
    /// Other spellings accepted on input.
    pub aliases: &'static [&'static str],
    /// The `hsr_handover_msgs/msg/ReceiverContext` `POSTURE_*` constant.
    pub msg: u8,
    /// Default lower end of the class's κ = height / width interval (spec §2); the interval
    /// reaches up to the next class's lower end (the highest one up to `max_ratio`).
    pub kappa_from: f64,
    /// A typical body box: depth x, width y, height z and centre height (m), for
    /// synthetic receivers.
    pub body: [f64; 4],
}

/// Number of posture classes a hand-over is planned for.
pub const NUM_POSTURES: usize = POSTURES.len();

/// The `POSTURE_UNKNOWN` message constant.
pub const UNKNOWN_MSG: u8 = 0;

impl Posture {
    /// The postures a hand-over is planned for, in context-vector order.
    pub const KNOWN: [Posture; NUM_POSTURES] = {
        let mut out = [Posture::Unknown; NUM_POSTURES];
        let mut i = 0;
        while i < NUM_POSTURES {
            out[i] = POSTURES[i].posture;
            i += 1;
        }
        out
    };

    /// Its row of [`POSTURES`]; `None` for `Unknown`.
    pub fn class(self) -> Option<&'static PostureClass> {
        POSTURES.iter().find(|c| c.posture == self)
    }

    /// `hsr_handover_msgs/ReceiverContext` constant.
    pub fn to_msg(self) -> u8 {
        self.class().map_or(UNKNOWN_MSG, |c| c.msg)
    }

    /// From the message constant; unknown values are `None`.
    pub fn from_msg(v: u8) -> Option<Posture> {
        if v == UNKNOWN_MSG {
            return Some(Posture::Unknown);
        }
        POSTURES.iter().find(|c| c.msg == v).map(|c| c.posture)
    }

    pub fn name(self) -> &'static str {
        self.class().map_or("unknown", |c| c.name)
    }

    /// Index in [`Posture::KNOWN`] (and the context vector), `None` for `Unknown`.
    pub fn index(self) -> Option<usize> {
        POSTURES.iter().position(|c| c.posture == self)
    }
}

impl std::str::FromStr for Posture {
    type Err = String;
    fn from_str(s: &str) -> Result<Posture, String> {
        let s = s.to_ascii_lowercase();
        if s == "unknown" {
            return Ok(Posture::Unknown);
        }
        POSTURES
            .iter()
            .find(|c| c.name == s || c.aliases.contains(&s.as_str()))
            .map(|c| c.posture)
            .ok_or_else(|| {
                let names: Vec<&str> = POSTURES.iter().map(|c| c.name).collect();
                format!("unknown posture {s:?} ({})", names.join(", "))
            })
    }
}

impl std::fmt::Display for Posture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The κ thresholds: each posture's lower end (defaults: [`PostureClass::kappa_from`],
/// spec §2) and the ratio above which a box is implausible for a whole person.
///
/// In a params file: `{standing: 1.65, sitting: 0.6, lying: 0.0, max_ratio: 5.0}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureThresholds {
    /// Lower end of each class's interval, in [`Posture::KNOWN`] order.
    pub from: [f64; NUM_POSTURES],
    /// Above this ratio the box is implausible: unknown.
    pub max_ratio: f64,
}

impl Default for PostureThresholds {
    fn default() -> Self {
        PostureThresholds {
            from: std::array::from_fn(|i| POSTURES[i].kappa_from),
            max_ratio: 5.0,
        }
    }
}

impl PostureThresholds {
    /// Checks that the lower ends are distinct, finite, ≥ 0, one of them 0 and all below
    /// `max_ratio`.
    pub fn validate(&self) -> Result<(), String> {
        let mut sorted = self.from;
        sorted.sort_by(f64::total_cmp);
        let ok = sorted.iter().all(|v| v.is_finite() && *v >= 0.0)
            && sorted[0] == 0.0
            && sorted.windows(2).all(|w| w[0] < w[1])
            && self.max_ratio.is_finite()
            && sorted[NUM_POSTURES - 1] < self.max_ratio;
        if ok {
            Ok(())
        } else {
            Err(format!(
                "posture thresholds {self:?}: need distinct finite lower ends, the lowest 0, all below max_ratio"
            ))
        }
    }

    /// The κ interval `[lo, hi)` of each class (in [`Posture::KNOWN`] order), then the
    /// implausible one `[max_ratio, ∞)`. The class `widened` (the reported one) has its
    /// ends moved outwards by the factor `1 + h` (hysteresis), its neighbours' shrink.
    pub fn intervals(&self, widened: Posture, h: f64) -> [(f64, f64); NUM_POSTURES + 1] {
        // class indices in increasing κ
        let mut order: [usize; NUM_POSTURES] = std::array::from_fn(|i| i);
        order.sort_by(|a, b| self.from[*a].total_cmp(&self.from[*b]));
        // boundaries b[0] < b[1] < … < b[N] = max_ratio; class order[k] is [b[k], b[k+1])
        let mut b = [0.0; NUM_POSTURES + 1];
        for (k, i) in order.iter().enumerate() {
            b[k] = self.from[*i];
        }
        b[NUM_POSTURES] = self.max_ratio;
        if let Some(w) = widened.index() {
            let k = order.iter().position(|i| *i == w).unwrap_or(0);
            let g = 1.0 + h;
            b[k] /= g;
            b[k + 1] *= g;
        }
        let mut out = [(0.0, 0.0); NUM_POSTURES + 1];
        for (k, i) in order.iter().enumerate() {
            out[*i] = (b[k], b[k + 1]);
        }
        out[NUM_POSTURES] = (b[NUM_POSTURES], f64::INFINITY);
        out
    }
}

impl Serialize for PostureThresholds {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(NUM_POSTURES + 1))?;
        for (c, v) in POSTURES.iter().zip(self.from) {
            m.serialize_entry(c.name, &v)?;
        }
        m.serialize_entry("max_ratio", &self.max_ratio)?;
        m.end()
    }
}

impl<'de> Deserialize<'de> for PostureThresholds {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let raw = std::collections::BTreeMap::<String, f64>::deserialize(d)?;
        let mut t = PostureThresholds::default();
        for (k, v) in raw {
            if k == "max_ratio" {
                t.max_ratio = v;
            } else if let Some(i) = POSTURES.iter().position(|c| c.name == k) {
                t.from[i] = v;
            } else {
                let names: Vec<&str> = POSTURES.iter().map(|c| c.name).collect();
                return Err(serde::de::Error::custom(format!(
                    "unknown posture threshold {k:?} (expected one of {}, max_ratio)",
                    names.join(", ")
                )));
            }
        }
        Ok(t)
    }
}

/// Posture from `kappa = height / width`.
pub fn classify_ratio(kappa: f64, th: &PostureThresholds) -> Posture {
    if !kappa.is_finite() || kappa < 0.0 || kappa > th.max_ratio {
        return Posture::Unknown;
    }
    let iv = th.intervals(Posture::Unknown, 0.0);
    (0..NUM_POSTURES)
        .find(|i| kappa >= iv[*i].0 && (kappa < iv[*i].1 || iv[*i].1 == th.max_ratio))
        .map_or(Posture::Unknown, |i| Posture::KNOWN[i])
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
        let (best, best_n) = Posture::KNOWN
            .into_iter()
            .chain([Posture::Unknown])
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
    fn message_constants_round_trip_and_match_the_msg_file() {
        use hsr_handover_msgs::hsr_handover_msgs::ReceiverContext as Msg;
        for p in Posture::KNOWN.into_iter().chain([Posture::Unknown]) {
            assert_eq!(Posture::from_msg(p.to_msg()), Some(p));
            assert_eq!(Msg::posture_name(p.to_msg()), p.name());
        }
        assert_eq!(Posture::from_msg(9), None);
        assert_eq!(UNKNOWN_MSG, Msg::POSTURE_UNKNOWN);
        // every POSTURE_* constant of ReceiverContext.msg is a row of the table
        let spec = hsr_handover_msgs::msgdef::parse_msg(
            hsr_handover_msgs::hsr_handover_msgs::RECEIVER_CONTEXT_MSG,
        )
        .expect("the .msg parses");
        for c in spec
            .constants
            .iter()
            .filter(|c| c.name.starts_with("POSTURE_"))
        {
            let name = c.name.trim_start_matches("POSTURE_").to_ascii_lowercase();
            let v: u8 = c.value.parse().expect("uint8");
            assert_eq!(
                Posture::from_msg(v).map(Posture::name),
                Some(name.as_str()),
                "{}",
                c.name
            );
        }
    }

    #[test]
    fn thresholds_in_a_params_file_name_the_postures() {
        let t: PostureThresholds =
            serde_yaml::from_str("{standing: 1.7, sitting: 0.6, lying: 0.0, max_ratio: 4.0}")
                .unwrap();
        assert_eq!(classify_ratio(1.68, &t), Posture::Sitting);
        assert_eq!(classify_ratio(4.5, &t), Posture::Unknown);
        let yaml = serde_yaml::to_string(&PostureThresholds::default()).unwrap();
        assert_eq!(
            serde_yaml::from_str::<PostureThresholds>(&yaml).unwrap(),
            PostureThresholds::default()
        );
        let e = serde_yaml::from_str::<PostureThresholds>("{crouching: 1.0}").unwrap_err();
        assert!(e.to_string().contains("crouching"), "{e}");
        assert!(PostureThresholds {
            max_ratio: 1.0,
            ..Default::default()
        }
        .validate()
        .is_err());
    }

    #[test]
    fn widening_moves_the_reported_class_ends_outwards() {
        let th = PostureThresholds::default();
        let iv = th.intervals(Posture::Sitting, 0.1);
        let (s, st, l) = (
            Posture::Sitting.index().unwrap(),
            Posture::Standing.index().unwrap(),
            Posture::Lying.index().unwrap(),
        );
        assert!((iv[s].0 - 0.6 / 1.1).abs() < 1e-12 && (iv[s].1 - 1.65 * 1.1).abs() < 1e-12);
        assert_eq!(iv[st].0, iv[s].1);
        assert_eq!(iv[l].1, iv[s].0);
        assert_eq!(iv[NUM_POSTURES], (5.0, f64::INFINITY));
    }
}
