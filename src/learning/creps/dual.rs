//! The C-REPS dual and its bounded solver.
//!
//! For samples `(phi_i, R_i)` with sample weights `p_i` (`Σ p_i = 1`; uniform `1/N`
//! without re-use, self-normalised importance weights with re-use) the dual is
//!
//! ```text
//! g(eta, theta) = eta eps + theta^T phi_bar + eta log Σ_i p_i exp((R_i - theta^T phi_i) / eta)
//! phi_bar = Σ_i p_i phi_i
//! ```
//!
//! (spec §1; with `p_i = 1/N` it is exactly the reference formulation). The log-sum-exp is
//! evaluated with the maximum `m = max_i delta_i`, `delta_i = R_i - theta^T phi_i`,
//! subtracted: `eta log Σ p_i exp(delta_i / eta) = m + eta log Σ p_i exp((delta_i - m) / eta)`.
//!
//! With `q_i ∝ p_i exp(delta_i / eta)` (the new sample weights):
//!
//! * `dg/dtheta = phi_bar - E_q[phi]`
//! * `dg/deta = eps - KL(q || p)`, `KL(q || p) = Σ q_i log(q_i / p_i)`
//! * `d²g/dtheta² = Cov_q(phi) / eta`, `d²g/deta dtheta = Cov_q(delta, phi) / eta²`,
//!   `d²g/deta² = Var_q(delta) / eta³`.
//!
//! `g` is convex. The solver is a projected Newton method on `(eta, theta)` with the
//! analytic Hessian, Levenberg damping when it is not positive definite (the dual is flat
//! along feature combinations that are constant over the batch, e.g. the one-hot postures
//! summing to 1), an Armijo backtracking line search, and the bound `eta >= min_eta`
//! handled as an active set (at the bound with the gradient pushing down, `eta` is fixed
//! and `theta` alone is optimised).

use nalgebra::{DMatrix, DVector};

/// Value, gradient and the softmax weights of the dual at one point.
#[derive(Debug, Clone)]
pub struct DualEval {
    pub value: f64,
    /// `[dg/deta, dg/dtheta...]`.
    pub gradient: DVector<f64>,
    /// `q_i` (sum to 1).
    pub weights: DVector<f64>,
    /// `KL(q || p)`.
    pub kl: f64,
}

/// The dual problem of one update.
#[derive(Debug, Clone)]
pub struct Dual<'a> {
    /// `N x m` features, one row per sample.
    pub phi: &'a DMatrix<f64>,
    pub rewards: &'a DVector<f64>,
    /// Sample weights `p_i`, summing to 1.
    pub p: &'a DVector<f64>,
    pub epsilon: f64,
}

/// Solution of the dual.
#[derive(Debug, Clone)]
pub struct DualSolution {
    pub eta: f64,
    pub theta: DVector<f64>,
    /// New sample weights `q_i` (sum to 1).
    pub weights: DVector<f64>,
    /// `KL(q || p)` (≤ eps up to the tolerance; < eps when `eta` sits at `min_eta`).
    pub kl: f64,
    pub value: f64,
    pub iterations: usize,
}

impl Dual<'_> {
    fn deltas(&self, theta: &DVector<f64>) -> DVector<f64> {
        self.rewards - self.phi * theta
    }

    fn phi_bar(&self) -> DVector<f64> {
        self.phi.tr_mul(self.p)
    }

    /// Dual value, gradient and weights at `(eta, theta)`.
    pub fn eval(&self, eta: f64, theta: &DVector<f64>) -> DualEval {
        let delta = self.deltas(theta);
        self.eval_with(eta, theta, &delta)
    }

    fn eval_with(&self, eta: f64, theta: &DVector<f64>, delta: &DVector<f64>) -> DualEval {
        self.eval_full(eta, theta, delta, &self.phi_bar())
    }

    fn eval_full(
        &self,
        eta: f64,
        theta: &DVector<f64>,
        delta: &DVector<f64>,
        phi_bar: &DVector<f64>,
    ) -> DualEval {
        let m = delta.max();
        let mut z = DVector::zeros(delta.len());
        for i in 0..delta.len() {
            z[i] = if self.p[i] > 0.0 {
                self.p[i] * ((delta[i] - m) / eta).exp()
            } else {
                0.0
            };
        }
        let s: f64 = z.sum();
        let q = z / s;
        let log_s = s.ln();
        let value = eta * self.epsilon + theta.dot(phi_bar) + m + eta * log_s;
        let mean_shift: f64 = q.dot(&delta.add_scalar(-m)) / eta;
        // KL(q||p) = Σ q (log q - log p) = Σ q ((delta - m)/eta) - log S
        let kl = (mean_shift - log_s).max(0.0);
        let g_eta = self.epsilon + log_s - mean_shift;
        let g_theta = phi_bar - self.phi.tr_mul(&q);
        let mut gradient = DVector::zeros(1 + theta.len());
        gradient[0] = g_eta;
        gradient.rows_mut(1, theta.len()).copy_from(&g_theta);
        DualEval {
            value,
            gradient,
            weights: q,
            kl,
        }
    }

    /// Analytic Hessian at `(eta, theta)` with weights `q` and residuals `delta`.
    fn hessian(&self, eta: f64, q: &DVector<f64>, delta: &DVector<f64>) -> DMatrix<f64> {
        let (n, m) = (self.phi.nrows(), self.phi.ncols());
        let phi_q = self.phi.tr_mul(q);
        let delta_q = q.dot(delta);
        // E_q[phi phi^T] - phi_q phi_q^T etc., with the rows of phi scaled by q once.
        let mut qphi = self.phi.clone();
        for i in 0..n {
            qphi.row_mut(i).scale_mut(q[i]);
        }
        let mut cov_phi = self.phi.tr_mul(&qphi);
        cov_phi.ger(-1.0, &phi_q, &phi_q, 1.0);
        let mut cov_dphi = qphi.tr_mul(delta);
        cov_dphi.axpy(-delta_q, &phi_q, 1.0);
        let var_d = q
            .iter()
            .zip(delta.iter())
            .map(|(w, d)| w * (d - delta_q) * (d - delta_q))
            .sum::<f64>();
        let mut h = DMatrix::zeros(m + 1, m + 1);
        h[(0, 0)] = var_d / (eta * eta * eta);
        let c = cov_dphi / (eta * eta);
        h.view_mut((1, 0), (m, 1)).copy_from(&c);
        h.view_mut((0, 1), (1, m)).copy_from(&c.transpose());
        h.view_mut((1, 1), (m, m)).copy_from(&(cov_phi / eta));
        h
    }

    /// Minimises the dual over `eta >= min_eta` and `theta`.
    pub fn solve(&self, min_eta: f64, max_iterations: usize) -> DualSolution {
        let phi_bar = self.phi_bar();
        let m = self.phi.ncols();
        let n = self.rewards.len();
        // Start: theta = weighted least-squares baseline of R on phi, eta = spread of the
        // residuals (both put the problem on its natural scale).
        let mut theta = {
            let mut pphi = self.phi.clone();
            for i in 0..n {
                pphi.row_mut(i).scale_mut(self.p[i]);
            }
            let mut a = self.phi.tr_mul(&pphi);
            let b = pphi.tr_mul(self.rewards);
            let scale = a.diagonal().max().max(1e-12);
            for j in 0..m {
                a[(j, j)] += 1e-8 * scale;
            }
            a.cholesky()
                .map(|c| c.solve(&b))
                .unwrap_or_else(|| DVector::zeros(m))
        };
        let delta0 = self.deltas(&theta);
        let mean = self.p.dot(&delta0);
        let spread = self
            .p
            .iter()
            .zip(delta0.iter())
            .map(|(p, d)| p * (d - mean).powi(2))
            .sum::<f64>()
            .sqrt();
        let mut eta = spread.max(min_eta).max(1e-300);
        if !eta.is_finite() {
            eta = 1.0;
        }
        let mut delta = delta0;
        let mut cur = self.eval_full(eta, &theta, &delta, &phi_bar);
        let mut damping = 0.0_f64;
        let mut iterations = 0;
        for it in 0..max_iterations {
            iterations = it + 1;
            let g = &cur.gradient;
            let at_bound = eta <= min_eta * (1.0 + 1e-12) && g[0] > 0.0;
            // Converged: KL matches eps (or eta at its bound) and the baseline fits.
            let g_theta_norm = g.rows(1, m).amax();
            if (at_bound || g[0].abs() < 1e-6 * self.epsilon.max(1.0)) && g_theta_norm < 1e-7 {
                break;
            }
            let mut h = self.hessian(eta, &cur.weights, &delta);
            if at_bound {
                for j in 0..=m {
                    h[(0, j)] = 0.0;
                    h[(j, 0)] = 0.0;
                }
                h[(0, 0)] = 1.0;
            }
            let mut rhs = -g.clone();
            if at_bound {
                rhs[0] = 0.0;
            }
            // Levenberg damping relative to the Hessian's scale (flat directions).
            let scale = h.diagonal().amax().max(1e-300);
            let mut step = None;
            let mut mu = damping.max(1e-12);
            for _ in 0..40 {
                let mut hd = h.clone();
                for j in 0..=m {
                    hd[(j, j)] += mu * scale;
                }
                if let Some(c) = hd.cholesky() {
                    let s = c.solve(&rhs);
                    if s.iter().all(|v| v.is_finite()) {
                        step = Some(s);
                        break;
                    }
                }
                mu *= 10.0;
            }
            damping = (mu * 0.1).max(1e-12);
            let Some(mut step) = step else { break };
            // Keep eta positive in the step: at most a factor 10 decrease per iteration,
            // and never below the bound.
            if step[0] < -0.9 * eta {
                step *= 0.9 * eta / -step[0];
            }
            let slope = g.dot(&step);
            if slope >= 0.0 {
                // Not a descent direction (numerically): gradient step instead.
                step = rhs.clone() / scale;
            }
            let slope = g.dot(&step);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                let eta_new = (eta + t * step[0]).max(min_eta);
                let theta_new = &theta + step.rows(1, m) * t;
                let d_new = self.deltas(&theta_new);
                let e = self.eval_full(eta_new, &theta_new, &d_new, &phi_bar);
                if e.value.is_finite() && e.value <= cur.value + 1e-4 * t * slope {
                    let progress = cur.value - e.value;
                    eta = eta_new;
                    theta = theta_new;
                    delta = d_new;
                    cur = e;
                    accepted = true;
                    if progress <= 1e-15 * cur.value.abs().max(1e-300) && t < 1e-6 {
                        accepted = false;
                    }
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        // Safeguard: if Newton stopped short (KL off the bound while eta is free), fix
        // theta and bisect log(eta) for KL = eps (KL decreases monotonically in eta), so the
        // weights always respect the bound.
        let converged = (cur.kl - self.epsilon).abs() <= 1e-6 * self.epsilon.max(1.0)
            || (eta <= min_eta * (1.0 + 1e-12) && cur.kl <= self.epsilon);
        if !converged {
            let kl_at = |e: f64| self.eval_full(e, &theta, &delta, &phi_bar).kl;
            let (mut lo, mut hi) = (min_eta.ln(), eta.max(min_eta).ln());
            while kl_at(hi.exp()) > self.epsilon && hi < 700.0 {
                lo = hi;
                hi += 5.0;
            }
            if kl_at(lo.exp()) <= self.epsilon {
                hi = lo;
            }
            for _ in 0..200 {
                if hi - lo < 1e-12 {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if kl_at(mid.exp()) > self.epsilon {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            eta = hi.exp().max(min_eta);
            cur = self.eval_full(eta, &theta, &delta, &phi_bar);
        }
        DualSolution {
            eta,
            theta,
            kl: cur.kl,
            value: cur.value,
            weights: cur.weights,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn problem(n: usize, m: usize, seed: u64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let mut rng = Rng::new(seed);
        let phi = DMatrix::from_fn(n, m, |_, j| if j == 0 { 1.0 } else { rng.normal() });
        let r = DVector::from_fn(n, |i, _| -(phi[(i, 1)] - 0.5).powi(2) - rng.uniform() * 3.0);
        let p = DVector::from_element(n, 1.0 / n as f64);
        (phi, r, p)
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (phi, r, p) = problem(50, 3, 1);
        let dual = Dual {
            phi: &phi,
            rewards: &r,
            p: &p,
            epsilon: 0.7,
        };
        for (eta, theta) in [
            (0.5, DVector::from_vec(vec![0.1, -0.3, 0.2])),
            (2.0, DVector::from_vec(vec![-1.0, 0.5, 0.0])),
            (0.05, DVector::from_vec(vec![0.0, 0.0, 0.0])),
        ] {
            let e = dual.eval(eta, &theta);
            let h = 1e-6;
            let fd_eta =
                (dual.eval(eta + h, &theta).value - dual.eval(eta - h, &theta).value) / (2.0 * h);
            assert!(
                (fd_eta - e.gradient[0]).abs() < 1e-5 * (1.0 + fd_eta.abs()),
                "eta: {fd_eta} vs {}",
                e.gradient[0]
            );
            for j in 0..3 {
                let mut tp = theta.clone();
                tp[j] += h;
                let mut tm = theta.clone();
                tm[j] -= h;
                let fd = (dual.eval(eta, &tp).value - dual.eval(eta, &tm).value) / (2.0 * h);
                assert!(
                    (fd - e.gradient[1 + j]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "theta[{j}]: {fd} vs {}",
                    e.gradient[1 + j]
                );
            }
            // The analytic Hessian against differences of the analytic gradient.
            let delta = dual.deltas(&theta);
            let hess = dual.hessian(eta, &e.weights, &delta);
            let ge = (dual.eval(eta + h, &theta).gradient - dual.eval(eta - h, &theta).gradient)
                / (2.0 * h);
            for j in 0..4 {
                assert!(
                    (ge[j] - hess[(j, 0)]).abs() < 1e-4 * (1.0 + ge[j].abs()),
                    "H[{j},0] {} vs {}",
                    ge[j],
                    hess[(j, 0)]
                );
            }
        }
    }

    #[test]
    fn solution_meets_the_kl_bound_and_is_a_minimum() {
        let (phi, r, p) = problem(100, 3, 2);
        for eps in [0.1, 0.5, 1.0, 2.0] {
            let dual = Dual {
                phi: &phi,
                rewards: &r,
                p: &p,
                epsilon: eps,
            };
            let s = dual.solve(1e-8, 200);
            assert!((s.kl - eps).abs() < 1e-6, "eps {eps}: KL {}", s.kl);
            assert!((s.weights.sum() - 1.0).abs() < 1e-12);
            let e = dual.eval(s.eta, &s.theta);
            assert!(e.gradient.amax() < 1e-6, "{:?}", e.gradient);
            for d in [-1e-3, 1e-3] {
                assert!(dual.eval(s.eta * (1.0 + d), &s.theta).value >= s.value - 1e-12);
            }
        }
    }

    #[test]
    fn huge_reward_offsets_and_scales_do_not_overflow() {
        let (phi, r, p) = problem(60, 2, 3);
        for (scale, offset) in [(1e6, -1e9), (1e-6, 0.0), (1.0, 1e12)] {
            let rs = r.map(|v| v * scale + offset);
            let dual = Dual {
                phi: &phi,
                rewards: &rs,
                p: &p,
                epsilon: 1.0,
            };
            let s = dual.solve(1e-8, 200);
            assert!(s.weights.iter().all(|w| w.is_finite()));
            assert!((s.kl - 1.0).abs() < 1e-5, "scale {scale}: KL {}", s.kl);
        }
    }

    #[test]
    fn eta_stops_at_its_bound_when_the_kl_cannot_be_reached() {
        // Two samples, equal weights: KL(q||p) is at most ln 2 < eps.
        let phi = DMatrix::from_element(2, 1, 1.0);
        let r = DVector::from_vec(vec![0.0, 1.0]);
        let p = DVector::from_vec(vec![0.5, 0.5]);
        let dual = Dual {
            phi: &phi,
            rewards: &r,
            p: &p,
            epsilon: 2.0,
        };
        let s = dual.solve(1e-3, 200);
        assert!((s.eta - 1e-3).abs() < 1e-12, "eta {}", s.eta);
        assert!(s.weights[1] > 0.999);
    }
}
