//! Exploring on the robot: a draw from the policy's Gaussian instead of its mean, kept close
//! to the mean.
//!
//! C-REPS learns from roll-outs that differ: with `scale` > 0 the policy node adds to the mean
//! `omega` a draw `scale · L z` (`L Lᵀ = Σ`, the learned exploration covariance with a floor,
//! below; `z` standard normal; `scale` 1 = the full Σ), then clips it: the hand-over point stays inside a box of
//! `± goal_box` around the mean's (5 cm by default), every other output within `± 2 scale σ`
//! of its mean, and tau above [`MIN_TAU`](super::upper_level::MIN_TAU) with room. The executor
//! then checks the explored plan like any other (limits, speed, reach). One draw serves a
//! goal: its replans keep it, so the point does not jump between plans.
//!
//! The floor: a trained policy's Σ shrinks as C-REPS converges (the shipped policy's
//! hand-over point has σ ≈ 0.5 mm), and draws that small teach nothing about where a person
//! prefers the object. Each goal coordinate's standard deviation is at least `min_goal_std`
//! (2 cm), tau's at least `min_tau_std` (0.2 s).

use nalgebra::{DMatrix, DVector};

use super::upper_level::{LinearPolicy, MIN_TAU};
use crate::rng::Rng;

/// How much to explore.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exploration {
    /// 0 = the mean (no exploration) … 1 = the full learned Σ.
    pub scale: f64,
    /// Half-width of the box around the mean hand-over point a draw stays in (m).
    pub goal_box: f64,
    /// The smallest standard deviation of a goal coordinate (m) and of tau (s) the draws
    /// have at `scale` 1.
    pub min_goal_std: f64,
    pub min_tau_std: f64,
}

impl Default for Exploration {
    fn default() -> Self {
        Exploration {
            scale: 0.0,
            goal_box: 0.05,
            min_goal_std: 0.02,
            min_tau_std: 0.2,
        }
    }
}

impl Exploration {
    /// Checks the settings: `scale` in [0, 1], `goal_box` ≥ 0, both finite.
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v >= 0.0 && v.is_finite();
        if !((0.0..=1.0).contains(&self.scale)
            && ok(self.goal_box)
            && ok(self.min_goal_std)
            && ok(self.min_tau_std))
        {
            return Err(format!(
                "exploration needs a scale in [0, 1] and a goal box and floors >= 0, got {self:?}"
            ));
        }
        Ok(())
    }

    /// A draw for `policy` (added to its mean `omega`, outputs order), or empty when not
    /// exploring (`scale` 0, or a policy without Σ). The mean's tau plus the draw stays at
    /// least twice [`MIN_TAU`].
    pub fn draw(&self, policy: &LinearPolicy, mean: &DVector<f64>, rng: &mut Rng) -> Vec<f64> {
        let Some(mut sigma) = policy.sigma().filter(|_| self.scale > 0.0) else {
            return Vec::new();
        };
        let n = sigma.nrows();
        if mean.len() != n {
            return Vec::new();
        }
        let goal = policy.goal_outputs();
        for i in 0..n {
            let floor = if goal.contains(&i) {
                self.min_goal_std
            } else if policy.is_tau(i) {
                self.min_tau_std
            } else {
                0.0
            };
            sigma[(i, i)] = sigma[(i, i)].max(floor * floor);
        }
        let Some(l) = cholesky_lower(&sigma) else {
            return Vec::new();
        };
        let z = DVector::from_fn(n, |_, _| rng.normal());
        let mut d = (l * z) * self.scale;
        for i in 0..n {
            let bound = if goal.contains(&i) {
                self.goal_box
            } else {
                2.0 * self.scale * sigma[(i, i)].max(0.0).sqrt()
            };
            d[i] = d[i].clamp(-bound, bound);
            if policy.is_tau(i) {
                // never faster than twice the shortest tau a plan may have
                d[i] = d[i].max(2.0 * MIN_TAU - mean[i]);
            }
        }
        d.as_slice().to_vec()
    }
}

/// `L` with `L Lᵀ = Σ` (Σ symmetrised, a tiny ridge for a singular one); `None` if it is not
/// positive semi-definite.
fn cholesky_lower(sigma: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let s = (sigma + sigma.transpose()) * 0.5;
    let scale = s.diagonal().amax().max(1e-12);
    let ridged = &s + DMatrix::identity(s.nrows(), s.ncols()) * (1e-12 * scale);
    ridged.cholesky().map(|c| c.l())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::posture::Posture;
    use crate::policy::context::HandoverContext;
    use nalgebra::Vector2;

    fn shipped() -> LinearPolicy {
        LinearPolicy::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("params/models/handover_policy.yaml"),
        )
        .unwrap()
    }

    #[test]
    fn draws_stay_in_the_box_and_nothing_is_drawn_without_exploration() {
        let p = shipped();
        let ctx = HandoverContext {
            posture: Posture::Sitting,
            receiver: Vector2::new(1.0, 0.078),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        let mean = p.mean_omega(&ctx).unwrap();
        let mut rng = Rng::new(7);
        let off = Exploration::default();
        assert!(off.draw(&p, &mean, &mut rng).is_empty());
        let full = Exploration {
            scale: 1.0,
            ..Exploration::default()
        };
        let goal = p.goal_outputs();
        let mut sigma = p.sigma().unwrap();
        for i in 0..sigma.nrows() {
            let floor = if goal.contains(&i) {
                0.02
            } else if p.is_tau(i) {
                0.2
            } else {
                0.0
            };
            sigma[(i, i)] = sigma[(i, i)].max(floor * floor);
        }
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(&p.dmp_path)
            .unwrap()
            .0
            .position()
            .clone();
        let mut moved = 0.0f64;
        for _ in 0..2000 {
            let d = full.draw(&p, &mean, &mut rng);
            assert_eq!(d.len(), mean.len());
            for (i, v) in d.iter().enumerate() {
                if goal.contains(&i) {
                    assert!(v.abs() <= 0.05 + 1e-12, "goal {i}: {v}");
                    moved = moved.max(v.abs());
                } else {
                    assert!(v.abs() <= 2.0 * sigma[(i, i)].sqrt() + 1e-12);
                }
                if p.is_tau(i) {
                    assert!(mean[i] + v >= 2.0 * MIN_TAU);
                }
            }
            // the policy plans with it
            p.plan_explored(&dmp, &ctx, &d).unwrap();
        }
        assert!(moved > 0.01, "it explores: {moved}");
        let bad = |e: Exploration| e.validate().is_err();
        assert!(bad(Exploration { scale: 1.5, ..full }));
        assert!(bad(Exploration {
            goal_box: f64::NAN,
            ..full
        }));
    }
}
