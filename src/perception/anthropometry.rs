//! The receiver's body in numbers: heights as fractions of stature `S`, the thesis' 1.7 m
//! adult as the anchor, and how a body that is only partly perceived is completed.
//!
//! | height (m above the floor, or above the seat when seated) | fraction of S | source |
//! |---|---|---|
//! | standing eye height (REP 155's head frame) | 0.936 | Drillis and Contini (1966), as tabulated in Winter, *Biomechanics and Motor Control of Human Movement* |
//! | standing shoulder height | 0.818 | same |
//! | standing elbow height | 0.630 | same |
//! | standing wrist height | 0.485 | same |
//! | sitting eye height, above the seat | 0.454 | Pheasant and Haslegrave, *Bodyspace* (2006), British adults: 790 mm for a stature of 1740 mm |
//! | sitting shoulder height, above the seat | 0.342 | same: 595 mm |
//! | sitting elbow rest height, above the seat | 0.141 | same: 245 mm |
//!
//! The hand-over height follows the receiver's body and is anchored to the thesis' points for
//! a 1.7 m adult (spec §2: 1.0 m standing, 0.7 m seated, 0.7 m in bed):
//!
//! - **standing:** `0.588 S` (1.0 m at 1.7 m): just under the elbow (0.630 S), well under the
//!   shoulder (0.818 S), so a child is never handed above the shoulder;
//! - **sitting:** the seat plus `0.147 S` (0.7 m on a 0.45 m chair): at the seated elbow
//!   (0.141 S). The seat is not perceived, the head is: the seat is the seated eye height
//!   less 0.454 S, so the point is `head − 0.307 S`;
//! - **lying:** the head frame of someone lying on their back, the bed plus 0.1 m (0.7 m on a
//!   0.6 m bed): it does not scale with stature.
//!
//! A context says what was perceived and marks the rest unknown; [`Body::resolve`] completes
//! it for planning: a stature from the head (standing: eye height over 0.936; seated: over
//! a 0.45 m chair), else the anchor's 1.7 m; a head height from the stature and posture;
//! both kept to the bodies trained for ([`STATURE_RANGE`], [`head_range`]).

use serde::{Deserialize, Serialize};

use crate::perception::posture::Posture;

/// The anchor: the thesis' receiver (m).
pub const ANCHOR_STATURE: f64 = 1.7;
/// Standing eye height / S.
pub const STANDING_EYE: f64 = 0.936;
/// Standing shoulder height / S.
pub const STANDING_SHOULDER: f64 = 0.818;
/// Sitting eye height above the seat / S.
pub const SITTING_EYE: f64 = 0.454;
/// Sitting shoulder height above the seat / S.
pub const SITTING_SHOULDER: f64 = 0.342;
/// The chair a seated receiver is assumed on when their stature is unknown (m).
pub const NOMINAL_SEAT: f64 = 0.45;
/// The bed a lying receiver is assumed on (m).
pub const NOMINAL_BED: f64 = 0.6;
/// A lying receiver's head frame above the bed (m).
pub const LYING_HEAD_ABOVE_BED: f64 = 0.1;
/// Statures a resolved body is kept within (m): the range the policy was trained on.
pub const STATURE_RANGE: [f64; 2] = [1.0, 2.0];
/// Seats the policy was trained for (m): a low chair to a wheelchair.
pub const SEAT_RANGE: [f64; 2] = [0.38, 0.50];
/// Beds the policy was trained for (m).
pub const BED_RANGE: [f64; 2] = [0.45, 0.70];
/// Perceived statures outside this are refused as not a person (m).
pub const PLAUSIBLE_STATURE: [f64; 2] = [0.5, 2.6];
/// Perceived head heights outside this are refused (m).
pub const PLAUSIBLE_HEAD: [f64; 2] = [0.0, 2.6];

/// What is perceived of the receiver's body; `None` = not perceived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Standing height (m).
    pub stature: Option<f64>,
    /// Height of the head frame (between the eyes, REP 155) above the floor now (m).
    pub head_height: Option<f64>,
}

/// A body completed for planning (every value known).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    pub stature: f64,
    pub head_height: f64,
}

impl Body {
    pub const UNKNOWN: Body = Body {
        stature: None,
        head_height: None,
    };

    /// A body seen whole: stature `s` and the head where `posture` puts it on a `support`
    /// (seat or bed height, m; ignored standing).
    pub fn of(posture: Posture, s: f64, support: f64) -> Body {
        Body {
            stature: Some(s),
            head_height: Some(head_on(posture, s, support)),
        }
    }

    /// Checks what is known: finite and a person's size.
    pub fn validate(&self) -> Result<(), String> {
        let check = |what: &str, v: Option<f64>, r: [f64; 2]| match v {
            Some(x) if !(x.is_finite() && x >= r[0] && x <= r[1]) => Err(format!(
                "{what} {x} m is not a person's (expected {}..{} m)",
                r[0], r[1]
            )),
            _ => Ok(()),
        };
        check("stature", self.stature, PLAUSIBLE_STATURE)?;
        check("head height", self.head_height, PLAUSIBLE_HEAD)
    }

    /// Completes the body for `posture` (see the module docs).
    pub fn resolve(&self, posture: Posture) -> Resolved {
        let stature = match (self.stature, self.head_height, posture) {
            (Some(s), _, _) => s,
            (None, Some(h), Posture::Standing) => h / STANDING_EYE,
            (None, Some(h), Posture::Sitting) => (h - NOMINAL_SEAT) / SITTING_EYE,
            _ => ANCHOR_STATURE,
        }
        .clamp(STATURE_RANGE[0], STATURE_RANGE[1]);
        let [lo, hi] = head_range(posture);
        let head_height = self
            .head_height
            .unwrap_or_else(|| anchor_head(posture, stature))
            .clamp(lo, hi);
        Resolved {
            stature,
            head_height,
        }
    }
}

/// The head heights (m) of the bodies the policy was trained for in `posture`: statures in
/// [`STATURE_RANGE`] on seats in [`SEAT_RANGE`] or beds in [`BED_RANGE`]. A resolved head
/// is kept within them, so that a head misplaced by perception cannot take the hand-over
/// point beyond what was trained.
pub fn head_range(posture: Posture) -> [f64; 2] {
    let ([s0, s1], [u0, u1]) = (STATURE_RANGE, support_range(posture));
    [head_on(posture, s0, u0), head_on(posture, s1, u1)]
}

/// The head height of a receiver of stature `s` in `posture` on the nominal chair or bed.
pub fn anchor_head(posture: Posture, s: f64) -> f64 {
    head_on(posture, s, nominal_support(posture))
}

/// The head frame's height (m) of a receiver of stature `s` in `posture` on a seat or bed
/// `support` high (ignored standing).
fn head_on(posture: Posture, s: f64, support: f64) -> f64 {
    match posture {
        Posture::Sitting => support + SITTING_EYE * s,
        Posture::Lying => support + LYING_HEAD_ABOVE_BED,
        Posture::Standing | Posture::Unknown => STANDING_EYE * s,
    }
}

/// The seat or bed a receiver in `posture` is assumed on when it is not perceived (m; 0
/// standing).
pub fn nominal_support(posture: Posture) -> f64 {
    match posture {
        Posture::Sitting => NOMINAL_SEAT,
        Posture::Lying => NOMINAL_BED,
        Posture::Standing | Posture::Unknown => 0.0,
    }
}

/// The seats or beds the policy was trained for in `posture` (m; 0 standing).
fn support_range(posture: Posture) -> [f64; 2] {
    match posture {
        Posture::Sitting => SEAT_RANGE,
        Posture::Lying => BED_RANGE,
        Posture::Standing | Posture::Unknown => [0.0, 0.0],
    }
}

/// How far the hand-over point rises (m) above the anchor adult's `anchor_height` for this
/// body (see the module docs): standing `anchor_height (S / 1.7 − 1)`; seated
/// `(head − head_anchor) − 0.307 (S − 1.7)`; lying `head − head_anchor`.
pub fn height_shift(posture: Posture, anchor_height: f64, b: Resolved) -> f64 {
    let ds = b.stature - ANCHOR_STATURE;
    let dh = b.head_height - anchor_head(posture, ANCHOR_STATURE);
    match posture {
        Posture::Standing | Posture::Unknown => anchor_height * ds / ANCHOR_STATURE,
        Posture::Sitting => {
            dh - (SITTING_EYE - (anchor_height - NOMINAL_SEAT) / ANCHOR_STATURE) * ds
        }
        Posture::Lying => dh,
    }
}

/// The receiver's shoulder height (m above the floor): no hand-over point above it; `None`
/// lying (the point is beside them, not below their shoulder).
pub fn shoulder_height(posture: Posture, b: Resolved) -> Option<f64> {
    match posture {
        Posture::Sitting => Some(b.head_height - (SITTING_EYE - SITTING_SHOULDER) * b.stature),
        Posture::Lying => None,
        Posture::Standing | Posture::Unknown => Some(STANDING_SHOULDER * b.stature),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_anchor_adult_keeps_the_thesis_points() {
        for (p, support, h) in [
            (Posture::Standing, 0.0, 1.0),
            (Posture::Sitting, NOMINAL_SEAT, 0.7),
            (Posture::Lying, NOMINAL_BED, 0.7),
        ] {
            let b = Body::of(p, ANCHOR_STATURE, support).resolve(p);
            assert!(height_shift(p, h, b).abs() < 1e-12, "{p}");
            // unknown is the anchor too
            assert!(height_shift(p, h, Body::UNKNOWN.resolve(p)).abs() < 1e-12);
        }
    }

    #[test]
    fn points_follow_the_body() {
        // a 1.2 m child standing: 0.588 S, under their shoulder
        let child = Body::of(Posture::Standing, 1.2, 0.0).resolve(Posture::Standing);
        let z = 1.0 + height_shift(Posture::Standing, 1.0, child);
        assert!((z - 1.2 / 1.7).abs() < 1e-12, "{z}");
        assert!(z < shoulder_height(Posture::Standing, child).unwrap());
        // a wheelchair user (seat 0.5, 1.65 m): seat + 0.147 S
        let p = Posture::Sitting;
        let wheel = Body::of(p, 1.65, 0.5).resolve(p);
        let z = 0.7 + height_shift(p, 0.7, wheel);
        assert!((z - (0.5 + 0.25 / 1.7 * 1.65)).abs() < 1e-12, "{z}");
        // a lower bed: lower point, whatever the stature
        let p = Posture::Lying;
        let z = 0.7 + height_shift(p, 0.7, Body::of(p, 1.9, 0.45).resolve(p));
        assert!((z - 0.55).abs() < 1e-12, "{z}");
    }

    #[test]
    fn a_partly_perceived_body_is_completed_and_nonsense_refused() {
        // standing, only the head: stature from the eye height
        let b = Body {
            stature: None,
            head_height: Some(0.936 * 1.9),
        }
        .resolve(Posture::Standing);
        assert!((b.stature - 1.9).abs() < 1e-12);
        // seated, only the stature: on the nominal chair
        let b = Body {
            stature: Some(1.2),
            head_height: None,
        }
        .resolve(Posture::Sitting);
        assert!((b.head_height - (0.45 + 0.454 * 1.2)).abs() < 1e-12);
        // a 3 m "stature" is kept to the trained range when resolved, refused when checked
        let tall = Body {
            stature: Some(3.0),
            head_height: None,
        };
        assert_eq!(tall.resolve(Posture::Standing).stature, 2.0);
        assert!(tall.validate().unwrap_err().contains("stature 3"));
        let nan = Body {
            stature: None,
            head_height: Some(f64::NAN),
        };
        assert!(nan.validate().unwrap_err().contains("head height"));
        assert!(Body::UNKNOWN.validate().is_ok());
        // a lying head at 1.5 m (a misplaced frame) is kept to the beds trained for
        let high = Body {
            stature: None,
            head_height: Some(1.5),
        };
        assert!((high.resolve(Posture::Lying).head_height - 0.8).abs() < 1e-12);
    }
}
