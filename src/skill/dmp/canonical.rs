//! Canonical system: the phase `x` that replaces explicit time.
//!
//! `tau dx/dt = -alpha_x x`, `x(0) = 1`, with the exact solution `x(t) = exp(-alpha_x t / tau)`.
//!
//! **Phase stopping** (Ijspeert et al. 2013, §3.4): with a tracking error `e >= 0`,
//! `tau dx/dt = -alpha_x x / (1 + alpha_e e)`, so the phase — and with it the whole
//! movement — slows down while the robot lags behind the DMP. Within one control period the
//! error is held constant, so the phase update stays exact:
//! `x(t + h) = x(t) exp(-alpha_x h / (tau (1 + alpha_e e)))`.

/// The canonical system `tau dx/dt = -alpha_x x / (1 + alpha_e e)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanonicalSystem {
    /// Decay rate.
    pub alpha_x: f64,
}

impl CanonicalSystem {
    /// A canonical system with decay `alpha_x`.
    pub fn new(alpha_x: f64) -> Self {
        Self { alpha_x }
    }

    /// `alpha_x` such that `x(tau) = final_phase` (`-ln(final_phase)`; 4.605 for 0.01).
    pub fn alpha_for_final_phase(final_phase: f64) -> f64 {
        -final_phase.ln()
    }

    /// Exact phase at time `t` of a movement with time constant `tau` (no phase stopping).
    pub fn phase(&self, t: f64, tau: f64) -> f64 {
        (-self.alpha_x * t / tau).exp()
    }

    /// Time at which the phase reaches `x` (inverse of [`Self::phase`]).
    pub fn time_of_phase(&self, x: f64, tau: f64) -> f64 {
        -x.ln() * tau / self.alpha_x
    }

    /// Decay rate `k` (1/s) of `dx/dt = -k x` with phase stopping:
    /// `k = alpha_x / (tau (1 + alpha_e e))`. Negative or non-finite errors count as 0.
    pub fn rate(&self, tau: f64, alpha_e: f64, error: f64) -> f64 {
        let e = if error.is_finite() && error > 0.0 {
            error
        } else {
            0.0
        };
        self.alpha_x / (tau * (1.0 + alpha_e * e))
    }

    /// Exact phase after `h` seconds at constant decay rate `k` (see [`Self::rate`]).
    pub fn advance(x: f64, rate: f64, h: f64) -> f64 {
        x * (-rate * h).exp()
    }

    /// `dx/dt` at phase `x`.
    pub fn derivative(&self, x: f64, tau: f64, alpha_e: f64, error: f64) -> f64 {
        -self.rate(tau, alpha_e, error) * x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn final_phase_and_inverse() {
        let cs = CanonicalSystem::new(CanonicalSystem::alpha_for_final_phase(0.01));
        assert!((cs.phase(1.5, 1.5) - 0.01).abs() < 1e-12);
        assert!((cs.phase(0.0, 1.5) - 1.0).abs() < 1e-15);
        assert!((cs.time_of_phase(cs.phase(0.7, 1.5), 1.5) - 0.7).abs() < 1e-12);
        // stepping equals the exact solution
        let mut x = 1.0;
        let k = cs.rate(1.5, 0.0, 0.0);
        for _ in 0..150 {
            x = CanonicalSystem::advance(x, k, 0.01);
        }
        assert!((x - 0.01).abs() < 1e-12);
    }

    #[test]
    fn phase_stopping_slows_the_phase() {
        let cs = CanonicalSystem::new(4.6);
        let free = cs.rate(1.5, 100.0, 0.0);
        let stopped = cs.rate(1.5, 100.0, 0.05);
        assert!((stopped - free / 6.0).abs() < 1e-12);
        assert!(
            cs.derivative(0.5, 1.5, 100.0, 0.05).abs() < cs.derivative(0.5, 1.5, 100.0, 0.0).abs()
        );
        // negative / NaN errors are ignored
        assert_eq!(cs.rate(1.5, 100.0, f64::NAN), free);
        assert_eq!(cs.rate(1.5, 100.0, -1.0), free);
    }
}
