//! Contextual Relative Entropy Policy Search (C-REPS), spec §1.
//!
//! Upper-level policy `omega ~ N(A phi(c), Sigma)` ([`GaussianPolicy`]; a constant term,
//! when wanted, is a feature that is always 1, e.g. [`crate::policy::upper_level::FeatureMap::Affine`]).
//! One [`Creps::update`] takes the roll-outs `(phi(c_i), omega_i, R_i)` of an iteration and
//!
//! 1. optionally adds the samples of the last `reuse_iterations` iterations, weighted by
//!    self-normalised importance weights `p_i ∝ pi_now(omega_i|c_i) / mix(omega_i|c_i)`,
//!    with `mix` the average of the policies that drew the re-used samples (multiple
//!    importance sampling, balance heuristic), truncated at `sqrt(N)` times their mean;
//!    without re-use `p_i = 1/N` — the reference formulation;
//! 2. minimises the dual ([`dual`]) over `eta >= min_eta` and `theta`, giving the weights
//!    `d_i ∝ p_i exp((R_i - theta^T phi_i) / eta)` with `KL(d || p) <= eps`;
//! 3. fits `A` by weighted ridge regression ([`regression`]), the ridge pulling toward the
//!    previous `A` (not toward zero, which would bias the mean), and `Sigma` as the
//!    weighted covariance of the residuals with the unbiased normalisation
//!    `Z = ((Σd)² - Σd²) / Σd`;
//! 4. with `covariance_prior = n0 > 0`, blends `Sigma` with the previous one as a
//!    conjugate prior of `n0` pseudo-samples against the weights' effective sample size
//!    `ESS = (Σd)² / Σd²`: `Sigma = (ESS Sigma_w + n0 Sigma_old) / (ESS + n0)`. The
//!    reference update (`n0 = 0`) fits a `d x d` covariance from a dozen effective samples
//!    when `d` is large, collapses the exploration before the mean has arrived and stalls;
//!    the prior bounds how fast the search distribution can shrink per update.
//!
//! NaN or infinite rewards, features or parameters are refused with
//! [`CrepsError::NonFinite`] before anything changes. Everything is deterministic: no
//! randomness inside the update; sampling takes the caller's generator.

pub mod dual;
pub mod regression;
pub mod sums;

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::rng::Rng;

pub use dual::{Dual, DualSolution};
use sums::axpy;

/// New roll-outs per update the suite uses by default.
pub const DEFAULT_SAMPLES_PER_UPDATE: usize = 40;

/// Settings of the learner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrepsConfig {
    /// KL bound `eps` between the new sample weights and the sampling distribution.
    pub epsilon: f64,
    /// Lower bound of the temperature `eta`.
    pub min_eta: f64,
    /// Ridge `lambda` of the weighted regression (relative to the normalised weights).
    pub ridge: f64,
    /// Re-use the samples of this many previous iterations (0 = only the current one).
    pub reuse_iterations: usize,
    /// Pseudo-samples `n0` of the previous covariance (0 = reference update).
    pub covariance_prior: f64,
    /// Newton iterations of the dual solver.
    pub max_dual_iterations: usize,
}

impl Default for CrepsConfig {
    fn default() -> Self {
        CrepsConfig {
            epsilon: 1.0,
            min_eta: 1e-8,
            ridge: 1e-4,
            reuse_iterations: 3,
            covariance_prior: 30.0,
            max_dual_iterations: 100,
        }
    }
}

impl CrepsConfig {
    /// The reference formulation (spec §1, rock-learning/bolero `CREPSOptimizer` defaults):
    /// eps 2, min_eta 1e-8, ridge 1e-4, no re-use, plain covariance.
    pub fn reference() -> Self {
        CrepsConfig {
            epsilon: 2.0,
            min_eta: 1e-8,
            ridge: 1e-4,
            reuse_iterations: 0,
            covariance_prior: 0.0,
            max_dual_iterations: 100,
        }
    }

    pub fn validate(&self) -> Result<(), CrepsError> {
        let bad = |m: String| Err(CrepsError::Config(m));
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return bad(format!("epsilon must be > 0, got {}", self.epsilon));
        }
        if !(self.min_eta.is_finite() && self.min_eta > 0.0) {
            return bad(format!("min_eta must be > 0, got {}", self.min_eta));
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return bad(format!("ridge must be >= 0, got {}", self.ridge));
        }
        if !(self.covariance_prior.is_finite() && self.covariance_prior >= 0.0) {
            return bad(format!(
                "covariance_prior must be >= 0, got {}",
                self.covariance_prior
            ));
        }
        if self.max_dual_iterations == 0 {
            return bad("max_dual_iterations must be >= 1".into());
        }
        Ok(())
    }
}

/// What C-REPS refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CrepsError {
    #[error("invalid C-REPS settings: {0}")]
    Config(String),
    #[error("{what} of sample {index} is NaN or infinite ({value}): refusing to learn from it")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("sample {index}: {what} has {got} entries, expected {expected}")]
    Shape {
        what: &'static str,
        index: usize,
        got: usize,
        expected: usize,
    },
    #[error("no samples to learn from")]
    Empty,
    #[error("invalid policy: {0}")]
    Policy(String),
    #[error("the update produced a non-finite or non-positive-definite policy ({0}); the policy is unchanged")]
    Degenerate(String),
}

/// `N(A phi, Sigma)`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianPolicy {
    /// `outputs x features`.
    pub gain: DMatrix<f64>,
    /// `outputs x outputs`, symmetric positive definite.
    pub sigma: DMatrix<f64>,
    chol: DMatrix<f64>,
    /// `L^-1` (for batched densities: one matrix product instead of a triangular solve).
    chol_inv: DMatrix<f64>,
    log_det: f64,
}

impl GaussianPolicy {
    pub fn new(gain: DMatrix<f64>, sigma: DMatrix<f64>) -> Result<Self, CrepsError> {
        let n = gain.nrows();
        if sigma.nrows() != n || sigma.ncols() != n {
            return Err(CrepsError::Policy(format!(
                "Sigma is {}x{}, expected {n}x{n}",
                sigma.nrows(),
                sigma.ncols()
            )));
        }
        if gain.iter().chain(sigma.iter()).any(|v| !v.is_finite()) {
            return Err(CrepsError::Policy("A or Sigma is not finite".into()));
        }
        let sym = (&sigma + sigma.transpose()) * 0.5;
        let chol = sym
            .clone()
            .cholesky()
            .ok_or_else(|| CrepsError::Policy("Sigma is not positive definite".into()))?
            .l();
        let log_det = 2.0 * chol.diagonal().iter().map(|v| v.ln()).sum::<f64>();
        let mut chol_inv = DMatrix::identity(n, n);
        if !chol.solve_lower_triangular_mut(&mut chol_inv) {
            return Err(CrepsError::Policy("Sigma is singular".into()));
        }
        Ok(GaussianPolicy {
            gain,
            sigma: sym,
            chol,
            chol_inv,
            log_det,
        })
    }

    pub fn outputs(&self) -> usize {
        self.gain.nrows()
    }
    pub fn features(&self) -> usize {
        self.gain.ncols()
    }

    /// The mean `A phi`.
    pub fn mean(&self, phi: &DVector<f64>) -> DVector<f64> {
        &self.gain * phi
    }

    /// A sample `A phi + L z`, `z ~ N(0, I)`.
    pub fn sample(&self, phi: &DVector<f64>, rng: &mut Rng) -> DVector<f64> {
        let z = DVector::from_fn(self.outputs(), |_, _| rng.normal());
        self.mean(phi) + &self.chol * z
    }

    /// `log N(omega | A phi, Sigma)`.
    pub fn log_density(&self, phi: &DVector<f64>, omega: &DVector<f64>) -> f64 {
        let mut buf = vec![0.0; self.outputs()];
        self.log_density_with(phi, omega, &mut buf)
    }

    /// `log N(omega_i | A phi_i, Sigma)` for the rows of `phi` (`N x m`) and `omega`
    /// (`N x n`), in one triangular solve.
    pub fn log_densities(
        &self,
        phi: nalgebra::DMatrixView<f64>,
        omega: nalgebra::DMatrixView<f64>,
    ) -> Vec<f64> {
        // y_i = L^-1 (omega_i - A phi_i) = L^-1 omega_i - (L^-1 A) phi_i, one output at a
        // time over all samples: output k is a sum of columns (contiguous, vectorised),
        // only the lower triangle of L^-1 is used, and y is never stored whole.
        let rows = omega.nrows();
        let b = &self.chol_inv * &self.gain;
        let mut sq = vec![0.0; rows];
        let mut yk = vec![0.0; rows];
        for k in 0..self.outputs() {
            yk.fill(0.0);
            for l in 0..=k {
                axpy(&mut yk, self.chol_inv[(k, l)], omega.column(l).as_slice());
            }
            for f in 0..self.features() {
                axpy(&mut yk, -b[(k, f)], phi.column(f).as_slice());
            }
            for (s, y) in sq.iter_mut().zip(&yk) {
                *s += y * y;
            }
        }
        let c = self.log_det + self.outputs() as f64 * (2.0 * std::f64::consts::PI).ln();
        sq.into_iter().map(|s| -0.5 * (s + c)).collect()
    }

    /// [`Self::log_density`] with a caller's buffer of `outputs` entries (no allocation).
    fn log_density_with(&self, phi: &DVector<f64>, omega: &DVector<f64>, y: &mut [f64]) -> f64 {
        let n = self.outputs();
        // y = L^-1 (omega - A phi) by forward substitution
        for i in 0..n {
            let mut r = omega[i];
            for f in 0..self.features() {
                r -= self.gain[(i, f)] * phi[f];
            }
            for (k, yk) in y.iter().enumerate().take(i) {
                r -= self.chol[(i, k)] * yk;
            }
            y[i] = r / self.chol[(i, i)];
        }
        let sq: f64 = y.iter().map(|v| v * v).sum();
        -0.5 * (sq + self.log_det + n as f64 * (2.0 * std::f64::consts::PI).ln())
    }

    /// Standard deviations (square roots of the diagonal of Sigma).
    pub fn std_devs(&self) -> DVector<f64> {
        self.sigma.diagonal().map(f64::sqrt)
    }
}

/// One roll-out: features of its context, the parameters it ran, the reward it got.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub phi: DVector<f64>,
    pub omega: DVector<f64>,
    pub reward: f64,
}

/// What one update did.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateInfo {
    pub eta: f64,
    /// `KL(d || p)` of the new weights.
    pub kl: f64,
    /// Effective sample size of the weights `(Σd)² / Σd²`.
    pub ess: f64,
    /// Samples used (new + re-used).
    pub samples: usize,
    /// Mean reward of the new samples.
    pub mean_reward: f64,
    pub dual_iterations: usize,
}

/// The learner: the current policy and the recent samples for re-use.
#[derive(Debug, Clone)]
pub struct Creps {
    pub config: CrepsConfig,
    policy: GaussianPolicy,
    /// Optional structure of `A`: output `j` uses feature `f` only if `mask[j][f]`.
    mask: Option<Vec<Vec<bool>>>,
    history: VecDeque<Batch>,
    /// The behaviour policies of the re-used batches, by id.
    old_policies: VecDeque<(u64, GaussianPolicy)>,
    /// Id of the current policy (the number of updates so far).
    policy_id: u64,
    /// The temperature of the last update (where the next dual search starts, if better).
    last_eta: Option<f64>,
}

/// One iteration's samples kept for re-use, with their log densities under every policy
/// from the oldest one they may be mixed with up to the current one (computed once).
#[derive(Debug, Clone)]
struct Batch {
    policy_id: u64,
    samples: Vec<Sample>,
    /// Per policy: `(policy id, log density of each sample)`.
    logp: LogDensities,
}

/// `(policy id, log density of each sample of a batch)`, one entry per policy.
type LogDensities = Vec<(u64, Vec<f64>)>;

impl Creps {
    pub fn new(config: CrepsConfig, initial: GaussianPolicy) -> Result<Self, CrepsError> {
        config.validate()?;
        Ok(Creps {
            config,
            policy: initial,
            mask: None,
            history: VecDeque::new(),
            old_policies: VecDeque::new(),
            policy_id: 0,
            last_eta: None,
        })
    }

    /// Restricts which features each output may depend on (`outputs x features`); the
    /// initial policy must already be zero outside the mask.
    pub fn with_mask(mut self, mask: Vec<Vec<bool>>) -> Result<Self, CrepsError> {
        let (n, m) = (self.policy.outputs(), self.policy.features());
        if mask.len() != n || mask.iter().any(|r| r.len() != m) {
            return Err(CrepsError::Config(format!("mask must be {n} x {m}")));
        }
        for (j, row) in mask.iter().enumerate() {
            for (f, ok) in row.iter().enumerate() {
                if !ok && self.policy.gain[(j, f)] != 0.0 {
                    return Err(CrepsError::Config(format!(
                        "initial A[{j}][{f}] is not 0 but masked out"
                    )));
                }
            }
        }
        self.mask = Some(mask);
        Ok(self)
    }

    pub fn policy(&self) -> &GaussianPolicy {
        &self.policy
    }

    fn check(&self, samples: &[Sample]) -> Result<(), CrepsError> {
        if samples.is_empty() {
            return Err(CrepsError::Empty);
        }
        let (m, n) = (self.policy.features(), self.policy.outputs());
        for (index, s) in samples.iter().enumerate() {
            if !s.reward.is_finite() {
                return Err(CrepsError::NonFinite {
                    what: "reward",
                    index,
                    value: s.reward,
                });
            }
            for (what, v, len) in [("context features", &s.phi, m), ("parameters", &s.omega, n)] {
                if v.len() != len {
                    return Err(CrepsError::Shape {
                        what,
                        index,
                        got: v.len(),
                        expected: len,
                    });
                }
                if let Some(value) = v.iter().find(|x| !x.is_finite()) {
                    return Err(CrepsError::NonFinite {
                        what,
                        index,
                        value: *value,
                    });
                }
            }
        }
        Ok(())
    }

    /// One C-REPS update from the roll-outs of one iteration, all drawn from
    /// [`Creps::policy`]. Bad samples are refused and leave the learner unchanged.
    pub fn update(&mut self, samples: Vec<Sample>) -> Result<UpdateInfo, CrepsError> {
        self.check(&samples)?;
        let mean_reward = samples.iter().map(|s| s.reward).sum::<f64>() / samples.len() as f64;
        // The pool: re-used iterations (oldest first) and the new one.
        let reuse = self.config.reuse_iterations;
        let skip = self.history.len().saturating_sub(reuse);
        let cur = self.policy_id;
        let window_start = self.history.get(skip).map(|b| b.policy_id).unwrap_or(cur);
        let behaviours = (cur - window_start + 1) as usize;
        // Pool matrices: re-used rows (oldest first), then the new samples.
        let mut pool: Vec<&Sample> = Vec::new();
        for b in self.history.iter().skip(skip) {
            pool.extend(b.samples.iter());
        }
        let n_old = pool.len();
        pool.extend(samples.iter());
        let n = pool.len();
        let m = self.policy.features();
        let phi = DMatrix::from_fn(n, m, |i, j| pool[i].phi[j]);
        let omega = DMatrix::from_fn(n, self.policy.outputs(), |i, j| pool[i].omega[j]);
        let rewards = DVector::from_fn(n, |i, _| pool[i].reward);
        // Densities under the current policy for every row (kept for later windows), and
        // for the new rows under the older behaviour policies of the window.
        let mut new_logp: LogDensities = Vec::with_capacity(behaviours);
        let p = if behaviours == 1 {
            DVector::from_element(n, 1.0 / n as f64)
        } else {
            let now = self.policy.log_densities(phi.rows(0, n), omega.rows(0, n));
            let k_new = n - n_old;
            for (id, pol) in self
                .old_policies
                .iter()
                .filter(|(id, _)| *id >= window_start)
            {
                new_logp.push((
                    *id,
                    pol.log_densities(phi.rows(n_old, k_new), omega.rows(n_old, k_new)),
                ));
            }
            let mut k = 0;
            for b in self.history.iter_mut().skip(skip) {
                let len = b.samples.len();
                // (a failed update may have left an entry for this policy; entries older
                // than the window are not needed any more)
                b.logp.retain(|(id, _)| *id != cur && *id >= window_start);
                b.logp.push((cur, now[k..k + len].to_vec()));
                k += len;
            }
            new_logp.push((cur, now[n_old..].to_vec()));
            let mut pool_logp: Vec<(usize, &LogDensities)> = Vec::with_capacity(behaviours);
            for b in self.history.iter().skip(skip) {
                pool_logp.push((b.samples.len(), &b.logp));
            }
            pool_logp.push((samples.len(), &new_logp));
            importance_weights(&pool_logp, n, window_start, cur, behaviours)
        };
        if reuse > 0 && behaviours == 1 {
            let now = self.policy.log_densities(phi.rows(0, n), omega.rows(0, n));
            new_logp.push((cur, now));
        }
        let sol = Dual {
            phi: &phi,
            rewards: &rewards,
            p: &p,
            epsilon: self.config.epsilon,
        }
        .solve_from(
            self.config.min_eta,
            self.config.max_dual_iterations,
            self.last_eta,
        );
        let d = &sol.weights;
        let prior = self.policy.gain.transpose();
        let fit = match &self.mask {
            Some(mask) => {
                regression::weighted_ridge_masked(&phi, &omega, d, self.config.ridge, &prior, mask)
            }
            None => regression::weighted_ridge(&phi, &omega, d, self.config.ridge, &prior),
        }
        .ok_or_else(|| CrepsError::Degenerate("weighted regression is singular".into()))?;
        let gain = fit.transpose();
        let sigma_w = regression::weighted_covariance(&phi, &omega, d, &fit);
        let sum_d2: f64 = d.iter().map(|v| v * v).sum();
        let ess = 1.0 / sum_d2;
        let n0 = self.config.covariance_prior;
        let sigma = if n0 > 0.0 {
            (sigma_w * ess + &self.policy.sigma * n0) / (ess + n0)
        } else {
            sigma_w
        };
        let new = with_jitter(gain, sigma)?;
        let old = std::mem::replace(&mut self.policy, new);
        if reuse > 0 {
            self.history.push_back(Batch {
                policy_id: cur,
                samples,
                logp: new_logp,
            });
            self.old_policies.push_back((cur, old));
        }
        while self.history.len() > reuse {
            self.history.pop_front();
        }
        // Policies the next window can still mix with.
        while self.old_policies.len() > reuse {
            self.old_policies.pop_front();
        }
        self.policy_id += 1;
        self.last_eta = Some(sol.eta);
        Ok(UpdateInfo {
            eta: sol.eta,
            kl: sol.kl,
            ess,
            samples: n,
            mean_reward,
            dual_iterations: sol.iterations,
        })
    }
}

/// The policy, with the smallest diagonal jitter (relative 1e-12 .. 1e-4 of the mean
/// variance) that makes a rounding-singular covariance positive definite.
fn with_jitter(gain: DMatrix<f64>, sigma: DMatrix<f64>) -> Result<GaussianPolicy, CrepsError> {
    let n = sigma.nrows();
    let scale = sigma.trace() / n.max(1) as f64;
    let mut last = String::new();
    for k in 0..=8 {
        let jitter = if k == 0 {
            0.0
        } else {
            scale * 10f64.powi(-13 + k)
        };
        let s = &sigma + DMatrix::identity(n, n) * jitter;
        match GaussianPolicy::new(gain.clone(), s) {
            Ok(p) => return Ok(p),
            Err(e) => last = e.to_string(),
        }
    }
    Err(CrepsError::Degenerate(last))
}

/// Self-normalised, truncated importance weights of the pool (batches of `len` samples
/// with their cached log densities, `n` samples in all) for the current policy `cur`
/// against the mixture of the behaviour policies `window_start..=cur`.
fn importance_weights(
    pool: &[(usize, &LogDensities)],
    n: usize,
    window_start: u64,
    cur: u64,
    behaviours: usize,
) -> DVector<f64> {
    let ln_k = (behaviours as f64).ln();
    let mut logw = DVector::zeros(n);
    let mut row = 0;
    let mut window: Vec<&[f64]> = Vec::with_capacity(behaviours);
    for (len, logp) in pool {
        window.clear();
        let mut now: &[f64] = &[];
        for (id, v) in logp.iter() {
            if *id >= window_start {
                window.push(v);
            }
            if *id == cur {
                now = v;
            }
        }
        for s in 0..*len {
            let mx = window
                .iter()
                .map(|v| v[s])
                .fold(f64::NEG_INFINITY, f64::max);
            let sum: f64 = window.iter().map(|v| (v[s] - mx).exp()).sum();
            logw[row] = now[s] - (mx + sum.ln() - ln_k);
            row += 1;
        }
    }
    let mx = logw.max();
    let mut w = logw.map(|v| (v - mx).exp());
    let cap = w.mean() * (n as f64).sqrt();
    w.apply(|v| *v = v.min(cap));
    let s = w.sum();
    w / s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy(n_out: usize, n_feat: usize, var: f64) -> GaussianPolicy {
        GaussianPolicy::new(
            DMatrix::zeros(n_out, n_feat),
            DMatrix::identity(n_out, n_out) * var,
        )
        .unwrap()
    }

    /// Known optimum: omega*(c) = [2 + c, -1 - 0.5 c], R = -|omega - omega*|².
    fn run(cfg: CrepsConfig, seed: u64, iterations: usize) -> Creps {
        let mut learner = Creps::new(cfg, policy(2, 2, 1.0)).unwrap();
        let mut rng = Rng::new(seed);
        for _ in 0..iterations {
            let samples: Vec<Sample> = (0..40)
                .map(|_| {
                    let c = rng.uniform() * 2.0 - 1.0;
                    let phi = DVector::from_vec(vec![1.0, c]);
                    let omega = learner.policy().sample(&phi, &mut rng);
                    let target = DVector::from_vec(vec![2.0 + c, -1.0 - 0.5 * c]);
                    let reward = -(&omega - target).norm_squared();
                    Sample { phi, omega, reward }
                })
                .collect();
            learner.update(samples).unwrap();
        }
        learner
    }

    #[test]
    fn reaches_a_known_optimum() {
        for cfg in [CrepsConfig::default(), CrepsConfig::reference()] {
            let l = run(cfg.clone(), 7, 40);
            let want = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, -1.0, -0.5]);
            let err = (&l.policy().gain - &want).amax();
            assert!(err < 0.05, "{cfg:?}: gain {} (err {err})", l.policy().gain);
            assert!(l.policy().std_devs().max() < 0.2);
        }
    }

    #[test]
    fn same_seed_gives_the_same_policy() {
        let a = run(CrepsConfig::default(), 3, 5);
        let b = run(CrepsConfig::default(), 3, 5);
        let c = run(CrepsConfig::default(), 4, 5);
        assert_eq!(a.policy(), b.policy());
        assert_ne!(a.policy(), c.policy());
    }

    #[test]
    fn non_finite_rewards_are_refused_and_change_nothing() {
        let mut l = Creps::new(CrepsConfig::default(), policy(1, 1, 1.0)).unwrap();
        let before = l.policy().clone();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let s = vec![
                Sample {
                    phi: DVector::from_vec(vec![1.0]),
                    omega: DVector::from_vec(vec![0.3]),
                    reward: -1.0,
                },
                Sample {
                    phi: DVector::from_vec(vec![1.0]),
                    omega: DVector::from_vec(vec![0.1]),
                    reward: bad,
                },
            ];
            let e = l.update(s).unwrap_err();
            assert!(
                matches!(
                    e,
                    CrepsError::NonFinite {
                        what: "reward",
                        index: 1,
                        ..
                    }
                ),
                "{e}"
            );
            assert!(e.to_string().contains("refusing"));
        }
        let nan_phi = vec![Sample {
            phi: DVector::from_vec(vec![f64::NAN]),
            omega: DVector::from_vec(vec![0.3]),
            reward: -1.0,
        }];
        assert!(matches!(
            l.update(nan_phi),
            Err(CrepsError::NonFinite {
                what: "context features",
                ..
            })
        ));
        assert!(matches!(l.update(vec![]), Err(CrepsError::Empty)));
        assert_eq!(l.policy(), &before);
    }

    #[test]
    fn batch_log_densities_match_single_ones() {
        let mut rng = Rng::new(9);
        let gain = DMatrix::from_fn(3, 2, |_, _| rng.normal());
        let a = DMatrix::from_fn(3, 3, |_, _| rng.normal());
        let p = GaussianPolicy::new(gain, &a * a.transpose() + DMatrix::identity(3, 3)).unwrap();
        let phi = DMatrix::from_fn(5, 2, |_, _| rng.normal());
        let omega = DMatrix::from_fn(5, 3, |_, _| rng.normal());
        let batch = p.log_densities(phi.rows(0, 5), omega.rows(0, 5));
        for (i, b) in batch.iter().enumerate() {
            let one = p.log_density(&phi.row(i).transpose(), &omega.row(i).transpose());
            assert!((one - b).abs() < 1e-10);
        }
        assert_eq!(batch.len(), 5);
    }

    #[test]
    fn log_density_is_the_gaussian_one() {
        let p = GaussianPolicy::new(
            DMatrix::from_row_slice(1, 1, &[1.0]),
            DMatrix::from_row_slice(1, 1, &[4.0]),
        )
        .unwrap();
        let phi = DVector::from_vec(vec![1.0]);
        let v = p.log_density(&phi, &DVector::from_vec(vec![3.0]));
        let want = -0.5 * (1.0 + 4.0_f64.ln() + (2.0 * std::f64::consts::PI).ln());
        assert!((v - want).abs() < 1e-12);
    }
}
