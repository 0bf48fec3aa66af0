//! The receiver context: what the policy conditions the hand-over on.
//!
//! Context vector `c` (this order; `hsr_handover_msgs/ReceiverContext.context` carries it, with
//! `context_labels`): one entry per posture class of
//! [`POSTURES`](crate::perception::posture::POSTURES), then four more:
//!
//! | index | label        | meaning                                                         |
//! |-------|--------------|-----------------------------------------------------------------|
//! | 0     | `standing`   | 1 if the receiver stands, else 0                                 |
//! | 1     | `sitting`    | 1 if the receiver sits, else 0                                   |
//! | 2     | `lying`      | 1 if the receiver lies (bed), else 0                             |
//! | P     | `receiver_x` | receiver position in `base_footprint`, forward (m)              |
//! | P + 1 | `receiver_y` | receiver position in `base_footprint`, left (m)                 |
//! | P + 2 | `fragility`  | object/situation in [0, 1]: 1 = full cup, fragile, frail person |
//! | P + 3 | `counter`    | 1 if a counter/obstacle stands between robot and receiver       |
//! | P + 4 | `stature`    | the receiver's standing height (m); NaN = not perceived          |
//! | P + 5 | `head_height`| their head frame's height above the floor now (m); NaN = not perceived |
//!
//! (`P` = [`NUM_POSTURES`], 3.) The first [`THESIS_DIM`] entries are the thesis' context, the
//! last two the receiver's body (`crate::perception::anthropometry`): a context vector of
//! [`THESIS_DIM`] entries (a bag or an episode from before the body was perceived) reads as a
//! body not perceived. How a feature map completes an unknown body is
//! `anthropometry::Body::resolve`; the thesis' feature maps do not use it.
//!
//! A context message may carry more entries after these, read by their labels: the
//! receiver's hand (`policy::meet_hand`), which the policy does not condition
//! on.
//!
//! An `Unknown` posture has no context vector: it is never planned for.

use nalgebra::Vector2;

pub use crate::perception::anthropometry::Body;
pub use crate::perception::posture::NUM_POSTURES;
use crate::perception::posture::{Posture, POSTURES};

/// Index of `receiver_x` in the context vector (the entries before it are the postures).
pub const RECEIVER_X: usize = NUM_POSTURES;
/// Index of `receiver_y`.
pub const RECEIVER_Y: usize = NUM_POSTURES + 1;
/// Index of `fragility`.
pub const FRAGILITY: usize = NUM_POSTURES + 2;
/// Index of `counter`.
pub const COUNTER: usize = NUM_POSTURES + 3;
/// Index of `stature`.
pub const STATURE: usize = NUM_POSTURES + 4;
/// Index of `head_height`.
pub const HEAD_HEIGHT: usize = NUM_POSTURES + 5;
/// Length of the thesis' context (posture, position, fragility, counter).
pub const THESIS_DIM: usize = NUM_POSTURES + 4;
/// Length of the context vector.
pub const CONTEXT_DIM: usize = NUM_POSTURES + 6;

/// Labels of the context vector entries.
pub const CONTEXT_LABELS: [&str; CONTEXT_DIM] = {
    let mut out = [""; CONTEXT_DIM];
    let mut i = 0;
    while i < NUM_POSTURES {
        out[i] = POSTURES[i].name;
        i += 1;
    }
    out[RECEIVER_X] = "receiver_x";
    out[RECEIVER_Y] = "receiver_y";
    out[FRAGILITY] = "fragility";
    out[COUNTER] = "counter";
    out[STATURE] = "stature";
    out[HEAD_HEIGHT] = "head_height";
    out
};

/// A perceived (or commanded) receiver context.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandoverContext {
    pub posture: Posture,
    /// Receiver position in `base_footprint` (m).
    pub receiver: Vector2<f64>,
    /// Object/situation fragility in [0, 1].
    pub fragility: f64,
    /// A counter between robot and receiver.
    pub counter: bool,
    /// What is perceived of the receiver's body.
    pub body: Body,
}

/// Why a context cannot be planned for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContextError {
    #[error("posture is unknown: a hand-over is never planned for an unknown posture")]
    UnknownPosture,
    #[error("{0} is not finite")]
    NotFinite(&'static str),
    #[error("fragility {0} is outside [0, 1]")]
    Fragility(f64),
    #[error("context vector has {0} entries, expected {THESIS_DIM} or {CONTEXT_DIM}")]
    Length(usize),
    #[error("{0}")]
    Body(String),
    #[error("context has {values} values for {labels} context_labels")]
    Labels { values: usize, labels: usize },
    #[error("context vector one-hot posture entries {0:?} are not a single 1")]
    OneHot([f64; NUM_POSTURES]),
}

impl HandoverContext {
    /// The context vector `c` (see the module docs). Fails for an unknown posture or bad values.
    pub fn vector(&self) -> Result<[f64; CONTEXT_DIM], ContextError> {
        self.validate()?;
        let mut c = [0.0; CONTEXT_DIM];
        let i = self.posture.index().ok_or(ContextError::UnknownPosture)?;
        c[i] = 1.0;
        c[RECEIVER_X] = self.receiver.x;
        c[RECEIVER_Y] = self.receiver.y;
        c[FRAGILITY] = self.fragility;
        c[COUNTER] = if self.counter { 1.0 } else { 0.0 };
        c[STATURE] = self.body.stature.unwrap_or(f64::NAN);
        c[HEAD_HEIGHT] = self.body.head_height.unwrap_or(f64::NAN);
        Ok(c)
    }

    /// Checks that the context can be planned for.
    pub fn validate(&self) -> Result<(), ContextError> {
        if self.posture == Posture::Unknown {
            return Err(ContextError::UnknownPosture);
        }
        if !self.receiver.x.is_finite() || !self.receiver.y.is_finite() {
            return Err(ContextError::NotFinite("receiver position"));
        }
        if !self.fragility.is_finite() {
            return Err(ContextError::NotFinite("fragility"));
        }
        if !(0.0..=1.0).contains(&self.fragility) {
            return Err(ContextError::Fragility(self.fragility));
        }
        self.body.validate().map_err(ContextError::Body)
    }

    /// Inverse of [`HandoverContext::vector`]; a vector of the thesis' [`THESIS_DIM`]
    /// entries has the body unknown.
    pub fn from_vector(c: &[f64]) -> Result<HandoverContext, ContextError> {
        if c.len() != CONTEXT_DIM && c.len() != THESIS_DIM {
            return Err(ContextError::Length(c.len()));
        }
        let known = |i: usize| c.get(i).copied().filter(|v| !v.is_nan());
        let hot: [f64; NUM_POSTURES] = std::array::from_fn(|i| c[i]);
        let ones: Vec<usize> = (0..NUM_POSTURES).filter(|i| hot[*i] == 1.0).collect();
        if ones.len() != 1 || hot.iter().any(|v| *v != 0.0 && *v != 1.0) {
            return Err(ContextError::OneHot(hot));
        }
        let ctx = HandoverContext {
            posture: Posture::KNOWN[ones[0]],
            receiver: Vector2::new(c[RECEIVER_X], c[RECEIVER_Y]),
            fragility: c[FRAGILITY],
            counter: c[COUNTER] > 0.5,
            body: Body {
                stature: known(STATURE),
                head_height: known(HEAD_HEIGHT),
            },
        };
        ctx.validate()?;
        Ok(ctx)
    }
}

/// The body a labelled context vector carries (`hsr_handover_msgs/ReceiverContext`'s
/// `context` and `context_labels`): its `stature` and `head_height` entries where present
/// and not NaN. A context from before the body was perceived has neither: unknown.
pub fn body_from_labelled(values: &[f64], labels: &[String]) -> Result<Body, ContextError> {
    let entry = labelled(values, labels)?;
    let get = |name: &str| entry(name).filter(|v| !v.is_nan());
    let body = Body {
        stature: get(CONTEXT_LABELS[STATURE]),
        head_height: get(CONTEXT_LABELS[HEAD_HEIGHT]),
    };
    body.validate().map_err(ContextError::Body)?;
    Ok(body)
}

/// The entries of a labelled context vector by name (`None`: no entry of that label);
/// refused if the values and labels are not as many.
pub fn labelled<'a>(
    values: &'a [f64],
    labels: &'a [String],
) -> Result<impl Fn(&str) -> Option<f64> + 'a, ContextError> {
    if values.len() != labels.len() {
        return Err(ContextError::Labels {
            values: values.len(),
            labels: labels.len(),
        });
    }
    Ok(move |name: &str| labels.iter().position(|l| l == name).map(|i| values[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_round_trip_and_unknown_is_refused() {
        let ctx = HandoverContext {
            posture: Posture::Sitting,
            receiver: Vector2::new(1.2, -0.1),
            fragility: 0.5,
            counter: true,
            body: Body::UNKNOWN,
        };
        let c = ctx.vector().unwrap();
        assert_eq!(c[..THESIS_DIM], [0.0, 1.0, 0.0, 1.2, -0.1, 0.5, 1.0]);
        assert!(c[STATURE].is_nan() && c[HEAD_HEIGHT].is_nan());
        assert_eq!(HandoverContext::from_vector(&c).unwrap(), ctx);
        // a thesis vector (an old bag or episode): the body unknown
        assert_eq!(HandoverContext::from_vector(&c[..THESIS_DIM]).unwrap(), ctx);
        let seen = HandoverContext {
            body: Body {
                stature: Some(1.2),
                head_height: Some(1.0),
            },
            ..ctx
        };
        assert_eq!(
            HandoverContext::from_vector(&seen.vector().unwrap()).unwrap(),
            seen
        );
        let giant = HandoverContext {
            body: Body {
                stature: Some(4.0),
                head_height: None,
            },
            ..ctx
        };
        assert!(matches!(giant.vector(), Err(ContextError::Body(_))));
        let unknown = HandoverContext {
            posture: Posture::Unknown,
            ..ctx
        };
        assert_eq!(unknown.vector(), Err(ContextError::UnknownPosture));
        let nan = HandoverContext {
            fragility: f64::NAN,
            ..ctx
        };
        assert_eq!(nan.vector(), Err(ContextError::NotFinite("fragility")));
        assert!(HandoverContext::from_vector(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_err());
        // a labelled vector (a ReceiverContext message) gives its body by name
        let labels: Vec<String> = CONTEXT_LABELS.iter().map(|l| l.to_string()).collect();
        let v = seen.vector().unwrap();
        assert_eq!(body_from_labelled(&v, &labels).unwrap(), seen.body);
        assert_eq!(
            body_from_labelled(&v[..THESIS_DIM], &labels[..THESIS_DIM]).unwrap(),
            Body::UNKNOWN
        );
        assert!(matches!(
            body_from_labelled(&v[..4], &labels),
            Err(ContextError::Labels { values: 4, .. })
        ));
        let mut bad = v;
        bad[STATURE] = f64::INFINITY;
        assert!(matches!(
            body_from_labelled(&bad, &labels),
            Err(ContextError::Body(_))
        ));
        assert_eq!(
            HandoverContext::from_vector(&[0.0; 8]),
            Err(ContextError::Length(8))
        );
    }
}
