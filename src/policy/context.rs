//! The receiver context: what the policy conditions the hand-over on.
//!
//! Context vector `c` (7 entries, this order; `ReceiverContext.context` carries it, with
//! `context_labels`):
//!
//! | index | label        | meaning                                                         |
//! |-------|--------------|-----------------------------------------------------------------|
//! | 0     | `standing`   | 1 if the receiver stands, else 0                                 |
//! | 1     | `sitting`    | 1 if the receiver sits, else 0                                   |
//! | 2     | `lying`      | 1 if the receiver lies (bed), else 0                             |
//! | 3     | `receiver_x` | receiver position in `base_footprint`, forward (m)              |
//! | 4     | `receiver_y` | receiver position in `base_footprint`, left (m)                 |
//! | 5     | `fragility`  | object/situation in [0, 1]: 1 = full cup, fragile, frail person |
//! | 6     | `counter`    | 1 if a counter/obstacle stands between robot and receiver       |
//!
//! An `Unknown` posture has no context vector: it is never planned for.

use nalgebra::Vector2;

use crate::perception::posture::Posture;

/// Labels of the context vector entries.
pub const CONTEXT_LABELS: [&str; 7] = [
    "standing",
    "sitting",
    "lying",
    "receiver_x",
    "receiver_y",
    "fragility",
    "counter",
];

/// Length of the context vector.
pub const CONTEXT_DIM: usize = CONTEXT_LABELS.len();

/// A perceived (or commanded) receiver context.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReceiverContext {
    pub posture: Posture,
    /// Receiver position in `base_footprint` (m).
    pub receiver: Vector2<f64>,
    /// Object/situation fragility in [0, 1].
    pub fragility: f64,
    /// A counter between robot and receiver.
    pub counter: bool,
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
    #[error("context vector has {0} entries, expected {CONTEXT_DIM}")]
    Length(usize),
    #[error("context vector one-hot posture entries {0:?} are not a single 1")]
    OneHot([f64; 3]),
}

impl ReceiverContext {
    /// The context vector `c` (see the module docs). Fails for an unknown posture or bad values.
    pub fn vector(&self) -> Result<[f64; CONTEXT_DIM], ContextError> {
        self.validate()?;
        let mut c = [0.0; CONTEXT_DIM];
        let i = self.posture.index().ok_or(ContextError::UnknownPosture)?;
        c[i] = 1.0;
        c[3] = self.receiver.x;
        c[4] = self.receiver.y;
        c[5] = self.fragility;
        c[6] = if self.counter { 1.0 } else { 0.0 };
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
        Ok(())
    }

    /// Inverse of [`ReceiverContext::vector`].
    pub fn from_vector(c: &[f64]) -> Result<ReceiverContext, ContextError> {
        if c.len() != CONTEXT_DIM {
            return Err(ContextError::Length(c.len()));
        }
        let hot = [c[0], c[1], c[2]];
        let ones: Vec<usize> = (0..3).filter(|i| hot[*i] == 1.0).collect();
        if ones.len() != 1 || hot.iter().any(|v| *v != 0.0 && *v != 1.0) {
            return Err(ContextError::OneHot(hot));
        }
        let ctx = ReceiverContext {
            posture: Posture::KNOWN[ones[0]],
            receiver: Vector2::new(c[3], c[4]),
            fragility: c[5],
            counter: c[6] > 0.5,
        };
        ctx.validate()?;
        Ok(ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_round_trip_and_unknown_is_refused() {
        let ctx = ReceiverContext {
            posture: Posture::Sitting,
            receiver: Vector2::new(1.2, -0.1),
            fragility: 0.5,
            counter: true,
        };
        let c = ctx.vector().unwrap();
        assert_eq!(c, [0.0, 1.0, 0.0, 1.2, -0.1, 0.5, 1.0]);
        assert_eq!(ReceiverContext::from_vector(&c).unwrap(), ctx);
        let unknown = ReceiverContext {
            posture: Posture::Unknown,
            ..ctx
        };
        assert_eq!(unknown.vector(), Err(ContextError::UnknownPosture));
        let nan = ReceiverContext {
            fragility: f64::NAN,
            ..ctx
        };
        assert_eq!(nan.vector(), Err(ContextError::NotFinite("fragility")));
        assert!(ReceiverContext::from_vector(&[1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_err());
    }
}
