//! What a policy was trained on, and what it does outside it.
//!
//! A linear policy extrapolates silently: the shipped one, trained on receivers 0.9–1.2 m
//! ahead, put the hand-over point for a receiver at the robot's centre 0.6 m behind the robot,
//! and gave a receiver 3 m away a faster motion than one 1 m away (tau 0.92 s instead of
//! 3.18 s). The training file says where its receivers were (`domain`: per context entry the
//! interval sampled), and a context outside it is served like this:
//!
//! * the context is moved to the nearest point of the domain, and the policy evaluated
//!   there: speed, shape and height are those of the nearest trained receiver;
//! * the hand-over point then moves with the receiver (the training targets are defined
//!   relative to the receiver's position: `receiver − reach`), by the receiver's offset from
//!   that nearest point;
//! * a hand-over point that ends up behind the robot's front ([`MIN_GOAL_X`]) is refused,
//!   naming the receiver and the domain. A receiver far away gets a point far away, which the
//!   executor's workspace box refuses as out of reach (the task waits for them to come
//!   closer).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::context::{HandoverContext, CONTEXT_LABELS, RECEIVER_X, RECEIVER_Y, STATURE};

/// A hand-over point must lie at least this far ahead of `base_footprint` (m): in front of
/// the robot's chest, where the arm presents.
pub const MIN_GOAL_X: f64 = 0.1;

/// The intervals of the continuous context entries the policy was trained on
/// (`receiver_x: [0.9, 1.2]`, …); entries not named are not bounded.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Domain(pub BTreeMap<String, [f64; 2]>);

/// A context brought into the domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inside {
    /// The nearest context the policy was trained on.
    pub context: HandoverContext,
    /// How far the receiver is from it, in x and y (m): the hand-over point moves by this.
    pub shift: nalgebra::Vector2<f64>,
}

impl Domain {
    /// Checks the intervals: known labels, finite, lower ≤ upper.
    pub fn validate(&self) -> Result<(), String> {
        for (label, [lo, hi]) in &self.0 {
            if !CONTEXT_LABELS.contains(&label.as_str()) {
                return Err(format!(
                    "domain: unknown context entry {label:?} (known: {})",
                    CONTEXT_LABELS.join(", ")
                ));
            }
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(format!(
                    "domain: {label} needs finite [lower, upper], got [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }

    fn interval(&self, index: usize) -> Option<[f64; 2]> {
        self.0.get(CONTEXT_LABELS[index]).copied()
    }

    /// `ctx` moved to the nearest point of the domain, and the receiver's offset from it.
    pub fn inside(&self, ctx: &HandoverContext) -> Inside {
        let mut context = *ctx;
        let clamp = |v: f64, i: usize| self.interval(i).map_or(v, |[lo, hi]| v.clamp(lo, hi));
        context.receiver.x = clamp(ctx.receiver.x, RECEIVER_X);
        context.receiver.y = clamp(ctx.receiver.y, RECEIVER_Y);
        // a perceived stature outside the trained ones is served as the nearest trained one
        // (the feature map keeps the head to the bodies trained for)
        context.body.stature = ctx.body.stature.map(|s| clamp(s, STATURE));
        Inside {
            context,
            shift: ctx.receiver - context.receiver,
        }
    }

    /// The domain in words, for a refusal.
    pub fn describe(&self) -> String {
        if self.0.is_empty() {
            return "no domain recorded".into();
        }
        self.0
            .iter()
            .map(|(l, [lo, hi])| format!("{l} {lo:.2}..{hi:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::posture::Posture;
    use nalgebra::Vector2;

    fn domain() -> Domain {
        Domain(
            [
                ("receiver_x".to_string(), [0.9, 1.2]),
                ("receiver_y".to_string(), [-0.1, 0.25]),
            ]
            .into_iter()
            .collect(),
        )
    }

    #[test]
    fn a_context_outside_moves_to_the_nearest_trained_one() {
        let ctx = HandoverContext {
            posture: Posture::Standing,
            receiver: Vector2::new(3.0, -0.5),
            fragility: 0.2,
            counter: false,
            body: Default::default(),
        };
        let i = domain().inside(&ctx);
        assert_eq!(i.context.receiver, Vector2::new(1.2, -0.1));
        assert!((i.shift - Vector2::new(1.8, -0.4)).norm() < 1e-12);
        assert_eq!(i.context.fragility, 0.2);
        // inside: unchanged
        let ctx = HandoverContext {
            receiver: Vector2::new(1.0, 0.0),
            ..ctx
        };
        assert_eq!(domain().inside(&ctx).context, ctx);
        assert_eq!(domain().inside(&ctx).shift, Vector2::zeros());
    }

    #[test]
    fn bad_domains_are_refused() {
        let mut d = domain();
        d.0.insert("height".into(), [0.0, 1.0]);
        assert!(d.validate().unwrap_err().contains("unknown context entry"));
        let d = Domain(
            [("receiver_x".to_string(), [1.0, 0.5])]
                .into_iter()
                .collect(),
        );
        assert!(d.validate().is_err());
        assert!(domain().validate().is_ok());
        assert_eq!(
            domain().describe(),
            "receiver_x 0.90..1.20, receiver_y -0.10..0.25"
        );
    }
}
