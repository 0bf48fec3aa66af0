//! The synthetic contextual benchmark used to compare C-REPS implementations.
//!
//! `R(w, s) = -|w - M s - b|²`, context `s ~ U[-1, 1]²`, parameters `w` in `d` dimensions,
//! `M` (`d x 2`) with entries `N(0, 1)`, `b` with entries `N(0, 0.25)` (standard
//! deviation 0.5). The optimum `w*(s) = M s + b` is affine, so affine features
//! `[1, s1, s2]` can represent it exactly. The policy starts at `N(0, I)`.
//!
//! Score: the mean policy's average reward over 100 fixed test contexts; a run reaches the
//! mark when that is within 1 % of its initial value (e.g. -2.7 → -0.027), checked after
//! every update; the count is the number of roll-outs used until then.
//!
//! Everything derives from the seed through [`Rng`] (splitmix64 + Box–Muller, spelled out
//! in `rng.rs` so that `benches/peers/creps_bolero.py` rebuilds the same `M`, `b` and
//! test contexts bit for bit): one generator `Rng::new(seed)` draws `M` row by row, then
//! `b`, then the test contexts (`s1, s2` each `2u - 1`); the training stream is
//! `Rng::new(seed ^ 0x5EED_0F_C0DE)`.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use crate::{
    learning::creps::{Creps, CrepsConfig, CrepsError, GaussianPolicy, Sample},
    rng::Rng,
};

/// Number of test contexts.
pub const TEST_CONTEXTS: usize = 100;
/// The mark: this fraction of the initial test reward.
pub const MARK: f64 = 0.01;

/// One instance of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticProblem {
    pub m: DMatrix<f64>,
    pub b: DVector<f64>,
    pub test: Vec<[f64; 2]>,
}

impl SyntheticProblem {
    pub fn new(dim: usize, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let mut m = DMatrix::zeros(dim, 2);
        for i in 0..dim {
            for j in 0..2 {
                m[(i, j)] = rng.normal();
            }
        }
        let b = DVector::from_fn(dim, |_, _| 0.5 * rng.normal());
        let test = (0..TEST_CONTEXTS)
            .map(|_| [2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0])
            .collect();
        SyntheticProblem { m, b, test }
    }

    pub fn dim(&self) -> usize {
        self.b.len()
    }

    /// Affine features `[1, s1, s2]`.
    pub fn features(s: &[f64; 2]) -> DVector<f64> {
        DVector::from_vec(vec![1.0, s[0], s[1]])
    }

    pub fn reward(&self, w: &DVector<f64>, s: &[f64; 2]) -> f64 {
        let target = &self.m * nalgebra::Vector2::new(s[0], s[1]) + &self.b;
        -(w - target).norm_squared()
    }

    /// Average reward of the policy mean over the test contexts.
    pub fn test_reward(&self, p: &GaussianPolicy) -> f64 {
        self.test
            .iter()
            .map(|s| self.reward(&p.mean(&Self::features(s)), s))
            .sum::<f64>()
            / self.test.len() as f64
    }
}

/// Settings of a benchmark run.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticOptions {
    pub creps: CrepsConfig,
    /// New roll-outs per update.
    pub samples_per_update: usize,
    /// Give up after this many roll-outs.
    pub max_rollouts: usize,
}

impl Default for SyntheticOptions {
    /// The learner's defaults (no tuning for this problem).
    fn default() -> Self {
        SyntheticOptions {
            creps: CrepsConfig::default(),
            samples_per_update: crate::learning::creps::DEFAULT_SAMPLES_PER_UPDATE,
            max_rollouts: 10_000,
        }
    }
}

/// Outcome of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticRun {
    pub initial_reward: f64,
    /// `(roll-outs so far, test reward)` after every update.
    pub curve: Vec<(usize, f64)>,
    /// Roll-outs until the 1 % mark, `None` if not reached within `max_rollouts`.
    pub rollouts_to_mark: Option<usize>,
    /// Wall time of each update (s).
    pub update_seconds: Vec<f64>,
    /// Newton iterations of the dual per update.
    pub dual_iterations: Vec<usize>,
}

impl SyntheticRun {
    pub fn median_update_seconds(&self) -> f64 {
        let mut v = self.update_seconds.clone();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    }
}

/// Runs C-REPS on the problem of `dim` dimensions from `seed` until the mark or the budget.
pub fn run(dim: usize, seed: u64, opts: &SyntheticOptions) -> Result<SyntheticRun, CrepsError> {
    if dim == 0 || opts.samples_per_update == 0 {
        return Err(CrepsError::Config(
            "dimension and samples per update must be >= 1".into(),
        ));
    }
    let problem = SyntheticProblem::new(dim, seed);
    let initial = GaussianPolicy::new(DMatrix::zeros(dim, 3), DMatrix::identity(dim, dim))?;
    let initial_reward = problem.test_reward(&initial);
    let mut learner = Creps::new(opts.creps.clone(), initial)?;
    let mut rng = Rng::new(seed ^ 0x5EED_0FC0DE);
    let mut out = SyntheticRun {
        initial_reward,
        curve: vec![(0, initial_reward)],
        rollouts_to_mark: None,
        update_seconds: Vec::new(),
        dual_iterations: Vec::new(),
    };
    let mut used = 0;
    while used + opts.samples_per_update <= opts.max_rollouts {
        let samples: Vec<Sample> = (0..opts.samples_per_update)
            .map(|_| {
                let s = [2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0];
                let phi = SyntheticProblem::features(&s);
                let omega = learner.policy().sample(&phi, &mut rng);
                let reward = problem.reward(&omega, &s);
                Sample { phi, omega, reward }
            })
            .collect();
        used += samples.len();
        let t0 = Instant::now();
        let info = learner.update(samples)?;
        out.update_seconds.push(t0.elapsed().as_secs_f64());
        out.dual_iterations.push(info.dual_iterations);
        let r = problem.test_reward(learner.policy());
        out.curve.push((used, r));
        if r >= MARK * initial_reward {
            out.rollouts_to_mark = Some(used);
            break;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn problem_is_deterministic_and_has_the_stated_scale() {
        let a = SyntheticProblem::new(3, 1);
        assert_eq!(a, SyntheticProblem::new(3, 1));
        assert_ne!(a, SyntheticProblem::new(3, 2));
        // E|M s + b|² = d (2/3 + 1/4) on average over problems.
        let mean: f64 = (0..200)
            .map(|seed| {
                let p = SyntheticProblem::new(3, seed);
                let zero =
                    GaussianPolicy::new(DMatrix::zeros(3, 3), DMatrix::identity(3, 3)).unwrap();
                p.test_reward(&zero)
            })
            .sum::<f64>()
            / 200.0;
        assert!((mean + 2.75).abs() < 0.25, "{mean}");
    }

    #[test]
    fn default_learner_reaches_the_mark_in_3_and_10_dimensions() {
        for dim in [3, 10] {
            for seed in 0..3 {
                let r = run(dim, seed, &SyntheticOptions::default()).unwrap();
                let n = r.rollouts_to_mark;
                assert!(n.is_some(), "d={dim} seed={seed}: {:?}", r.curve.last());
                println!("d={dim} seed={seed}: {n:?}");
            }
        }
    }
}
