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

use super::sums::{axpy, dot, dot3};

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

/// One evaluated point of the solver: the residuals, the weights and the dual's value
/// and gradient there. Its `n`-sized buffers are reused from point to point, so the
/// Newton iterations and the line search allocate nothing per sample.
#[derive(Debug, Clone)]
struct Point {
    eta: f64,
    theta: DVector<f64>,
    /// `delta_i = R_i - theta^T phi_i`.
    delta: Vec<f64>,
    /// `delta_i - max_j delta_j` (what the exponentials and the moments use).
    shifted: Vec<f64>,
    /// `q_i` (sum to 1).
    q: Vec<f64>,
    /// `E_q[phi]`.
    phi_q: DVector<f64>,
    value: f64,
    /// `[dg/deta, dg/dtheta...]`.
    gradient: DVector<f64>,
    kl: f64,
}

impl Point {
    fn new(n: usize, m: usize) -> Self {
        Point {
            eta: 1.0,
            theta: DVector::zeros(m),
            delta: vec![0.0; n],
            shifted: vec![0.0; n],
            q: vec![0.0; n],
            phi_q: DVector::zeros(m),
            value: f64::INFINITY,
            gradient: DVector::zeros(m + 1),
            kl: 0.0,
        }
    }
}

impl Dual<'_> {
    /// Feature column `j` (the matrix is column-major).
    fn col(&self, j: usize) -> &[f64] {
        let n = self.phi.nrows();
        &self.phi.as_slice()[j * n..(j + 1) * n]
    }

    fn phi_bar(&self) -> DVector<f64> {
        self.phi.tr_mul(self.p)
    }

    /// Dual value, gradient and weights at `(eta, theta)`.
    pub fn eval(&self, eta: f64, theta: &DVector<f64>) -> DualEval {
        let pt = self.point_at(eta, theta);
        DualEval {
            value: pt.value,
            gradient: pt.gradient,
            weights: DVector::from_vec(pt.q),
            kl: pt.kl,
        }
    }

    /// A fresh point evaluated at `(eta, theta)`.
    fn point_at(&self, eta: f64, theta: &DVector<f64>) -> Point {
        let mut pt = Point::new(self.rewards.len(), self.phi.ncols());
        pt.theta.copy_from(theta);
        self.residuals(&mut pt);
        self.evaluate(eta, &self.phi_bar(), &mut pt);
        pt
    }

    /// `pt.delta` from `pt.theta`, one feature column at a time (columns are contiguous).
    fn residuals(&self, pt: &mut Point) {
        pt.delta.copy_from_slice(self.rewards.as_slice());
        for (j, &t) in pt.theta.iter().enumerate() {
            axpy(&mut pt.delta, -t, self.col(j));
        }
    }

    /// Value, gradient, weights and KL at `eta` for the residuals already in `pt`.
    fn evaluate(&self, eta: f64, phi_bar: &DVector<f64>, pt: &mut Point) {
        pt.eta = eta;
        let m = pt.delta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut s = 0.0;
        for (((q, r), &d), &p) in
            pt.q.iter_mut()
                .zip(pt.shifted.iter_mut())
                .zip(&pt.delta)
                .zip(self.p.as_slice())
        {
            *r = d - m;
            *q = if p > 0.0 { p * (*r / eta).exp() } else { 0.0 };
            s += *q;
        }
        for q in pt.q.iter_mut() {
            *q /= s;
        }
        let shift = dot(&pt.q, &pt.shifted);
        let log_s = s.ln();
        let mean_shift = shift / eta;
        pt.value = eta * self.epsilon + pt.theta.dot(phi_bar) + m + eta * log_s;
        // KL(q||p) = Σ q (log q - log p) = Σ q ((delta - m)/eta) - log S
        pt.kl = (mean_shift - log_s).max(0.0);
        pt.gradient[0] = self.epsilon + log_s - mean_shift;
        for j in 0..pt.phi_q.len() {
            let col = self.col(j);
            let e = dot(&pt.q, col);
            pt.phi_q[j] = e;
            pt.gradient[1 + j] = phi_bar[j] - e;
        }
    }

    /// Analytic Hessian at the point `pt`. `delta` enters relative to its maximum, so
    /// that the moments do not cancel for rewards with a large offset.
    fn hessian(&self, pt: &Point) -> DMatrix<f64> {
        let m = self.phi.ncols();
        let eta = pt.eta;
        let q = &pt.q;
        let d: &[f64] = &pt.shifted;
        let e_d = dot(q, d);
        let e_dd = dot3(q, d, d);
        let mut h = DMatrix::zeros(m + 1, m + 1);
        h[(0, 0)] = (e_dd - e_d * e_d).max(0.0) / (eta * eta * eta);
        for j in 0..m {
            let cj = self.col(j);
            // Cov_q(delta, phi_j) / eta²
            let e_dphi = dot3(q, d, cj);
            let c = (e_dphi - e_d * pt.phi_q[j]) / (eta * eta);
            h[(1 + j, 0)] = c;
            h[(0, 1 + j)] = c;
            // Cov_q(phi_j, phi_k) / eta
            for k in 0..=j {
                let v = (dot3(q, cj, self.col(k)) - pt.phi_q[j] * pt.phi_q[k]) / eta;
                h[(1 + j, 1 + k)] = v;
                h[(1 + k, 1 + j)] = v;
            }
        }
        h
    }

    /// The start of the search: theta = weighted least-squares baseline of R on phi, eta =
    /// spread of the residuals (both put the problem on its natural scale).
    fn cold_start(&self, min_eta: f64, pt: &mut Point) {
        let m = self.phi.ncols();
        let mut a = DMatrix::zeros(m, m);
        let mut b = DVector::zeros(m);
        let (p, r) = (self.p.as_slice(), self.rewards.as_slice());
        for j in 0..m {
            let cj = self.col(j);
            b[j] = dot3(p, cj, r);
            for k in 0..=j {
                let v = dot3(p, cj, self.col(k));
                a[(j, k)] = v;
                a[(k, j)] = v;
            }
        }
        let scale = a.diagonal().max().max(1e-12);
        for j in 0..m {
            a[(j, j)] += 1e-8 * scale;
        }
        let theta = a
            .cholesky()
            .map(|c| c.solve(&b))
            .unwrap_or_else(|| DVector::zeros(m));
        pt.theta.copy_from(&theta);
        self.residuals(pt);
        let mean = dot(p, &pt.delta);
        let spread = p
            .iter()
            .zip(&pt.delta)
            .map(|(p, d)| p * (d - mean).powi(2))
            .sum::<f64>()
            .sqrt();
        let eta = spread.max(min_eta).max(1e-300);
        pt.eta = if eta.is_finite() { eta } else { 1.0 };
    }

    /// Minimises the dual over `eta >= min_eta` and `theta`.
    pub fn solve(&self, min_eta: f64, max_iterations: usize) -> DualSolution {
        self.solve_from(min_eta, max_iterations, None)
    }

    /// [`Self::solve`], also trying `eta_hint` (e.g. the last update's temperature) as the
    /// starting temperature: the search starts from whichever start has the lower dual
    /// value, which is the same minimum, reached in fewer Newton steps.
    pub fn solve_from(
        &self,
        min_eta: f64,
        max_iterations: usize,
        eta_hint: Option<f64>,
    ) -> DualSolution {
        let phi_bar = self.phi_bar();
        let m = self.phi.ncols();
        let n = self.rewards.len();
        let mut cur = Point::new(n, m);
        self.cold_start(min_eta, &mut cur);
        self.evaluate(cur.eta, &phi_bar, &mut cur);
        let mut trial = cur.clone();
        if let Some(hint) = eta_hint.filter(|e| e.is_finite() && *e > 0.0) {
            self.evaluate(hint.max(min_eta), &phi_bar, &mut trial);
            if trial.value.is_finite() && trial.value < cur.value {
                std::mem::swap(&mut cur, &mut trial);
            }
        }
        let mut damping = 0.0_f64;
        let mut iterations = 0;
        for it in 0..max_iterations {
            iterations = it + 1;
            let eta = cur.eta;
            let g = &cur.gradient;
            let at_bound = eta <= min_eta * (1.0 + 1e-12) && g[0] > 0.0;
            // Converged: KL matches eps (or eta at its bound) and the baseline fits.
            let g_theta_norm = g.rows(1, m).amax();
            if (at_bound || g[0].abs() < 1e-6 * self.epsilon.max(1.0)) && g_theta_norm < 1e-7 {
                break;
            }
            let mut h = self.hessian(&cur);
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
            let slope = cur.gradient.dot(&step);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                let eta_new = (eta + t * step[0]).max(min_eta);
                trial.theta.copy_from(&cur.theta);
                trial.theta.axpy(t, &step.rows(1, m), 1.0);
                self.residuals(&mut trial);
                self.evaluate(eta_new, &phi_bar, &mut trial);
                if trial.value.is_finite() && trial.value <= cur.value + 1e-4 * t * slope {
                    let progress = cur.value - trial.value;
                    std::mem::swap(&mut cur, &mut trial);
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
            || (cur.eta <= min_eta * (1.0 + 1e-12) && cur.kl <= self.epsilon);
        if !converged {
            let (mut lo, mut hi) = (min_eta.ln(), cur.eta.max(min_eta).ln());
            let mut kl_at = |e: f64| {
                self.evaluate(e, &phi_bar, &mut cur);
                cur.kl
            };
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
            let eta = hi.exp().max(min_eta);
            self.evaluate(eta, &phi_bar, &mut cur);
        }
        DualSolution {
            eta: cur.eta,
            theta: cur.theta,
            kl: cur.kl,
            value: cur.value,
            weights: DVector::from_vec(cur.q),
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
            let hess = dual.hessian(&dual.point_at(eta, &theta));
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
    fn a_temperature_hint_reaches_the_same_minimum() {
        let (phi, r, p) = problem(120, 3, 4);
        let dual = Dual {
            phi: &phi,
            rewards: &r,
            p: &p,
            epsilon: 1.0,
        };
        let cold = dual.solve(1e-8, 100);
        for hint in [cold.eta, cold.eta * 0.8, cold.eta * 10.0, 1e-6, f64::NAN] {
            let warm = dual.solve_from(1e-8, 100, Some(hint));
            assert!((warm.kl - 1.0).abs() < 1e-6, "hint {hint}: KL {}", warm.kl);
            assert!((warm.eta - cold.eta).abs() < 1e-5 * cold.eta, "hint {hint}");
            assert!((warm.value - cold.value).abs() < 1e-9 * cold.value.abs().max(1.0));
        }
        // Started at its own solution, the search has nothing left to do.
        let again = dual.solve_from(1e-8, 100, Some(cold.eta));
        assert!(again.iterations <= cold.iterations);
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
