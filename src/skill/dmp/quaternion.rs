//! Quaternion DMP for orientation (Ude, Nemec, Petrič, Morimoto, ICRA 2014), with the
//! same Pastor-style goal-change term as the position DMP.
//!
//! ```text
//! tau d(eta)/dt = alpha_z (beta_z r(g * q̄) - eta) - K r(g * q̄0) x + K f(x)
//! tau dq/dt     = 1/2 eta * q            (eta = tau omega, omega in the fixed frame)
//! ```
//!
//! `r(q) = 2 log(q)` is the rotation vector (axis × angle, shortest rotation, radians) —
//! Ude's orientation error `2 log(g * q̄)`. As for position, the forcing term is in
//! radians and not scaled by the start–goal rotation, so a new goal orientation does not
//! mirror or inflate the shape.
//!
//! **Integration** on the unit quaternions: 4th-order Runge–Kutta–Munthe-Kaas. Within a
//! step the orientation is written `q = exp(v) * q_k` and `(v, eta)` is integrated with
//! classical RK4 using `dv/dt = dexp⁻¹_v(omega) = omega - 1/2 v × omega + 1/12 v × (v × omega)`
//! (the truncation RKMK4 needs); then `q_{k+1} = exp(v) * q_k`, renormalised.

use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};

use super::basis::BasisFunctions;
use super::canonical::CanonicalSystem;
use super::error::{check_len, check_tau, DmpError, Result};
use super::params::DmpParams;
use super::position::check_weights;

/// Rotation vector (axis × angle, rad) of the shortest rotation represented by `q`
/// (`2 log q`; `q` and `-q` give the same result, angle in [0, π]).
#[inline]
pub fn log_rv(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let c = &q.as_ref().coords; // [i, j, k, w]
    let (mut w, mut v) = (c[3], Vector3::new(c[0], c[1], c[2]));
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-12 {
        // angle ~ 2 s / w
        return v * (2.0 / w.max(1e-300));
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Unit quaternion of the rotation vector `r` (inverse of [`log_rv`]).
#[inline]
pub fn exp_rv(r: &Vector3<f64>) -> UnitQuaternion<f64> {
    let th = r.norm();
    let half = 0.5 * th;
    let k = if th < 1e-8 {
        0.5 - th * th / 48.0
    } else {
        half.sin() / th
    };
    let v = r * k;
    UnitQuaternion::new_normalize(Quaternion::new(half.cos(), v[0], v[1], v[2]))
}

/// Rotation vector `r(a * b̄)`: the rotation taking `b` to `a` (fixed frame).
#[inline]
pub fn rot_diff(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    log_rv(&(a * b.inverse()))
}

/// Angle (rad, in [0, π]) between two orientations.
pub fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    rot_diff(a, b).norm()
}

/// Shortest-path spherical interpolation `a → b` at `s` in [0, 1] (never panics;
/// antipodal sign handled, near-identical inputs interpolated linearly).
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, s: f64) -> UnitQuaternion<f64> {
    let r = rot_diff(b, a);
    exp_rv(&(r * s)) * a
}

#[inline]
fn dexp_inv(v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let vw = v.cross(w);
    w - 0.5 * vw + v.cross(&vw) / 12.0
}

/// Quaternion DMP: hyper-parameters plus meta-parameters (`q0`, `qg`, `W`, `tau`).
#[derive(Debug, Clone, PartialEq)]
pub struct QuaternionDmp {
    pub(crate) params: DmpParams,
    pub(crate) basis: BasisFunctions,
    pub(crate) cs: CanonicalSystem,
    pub(crate) tau: f64,
    pub(crate) q0: UnitQuaternion<f64>,
    pub(crate) qg: UnitQuaternion<f64>,
    /// `3 x num_basis`, radians.
    pub(crate) weights: DMatrix<f64>,
}

pub(crate) fn check_quat(what: &'static str, q: &UnitQuaternion<f64>) -> Result<()> {
    if q.coords.iter().all(|c| c.is_finite()) && (q.coords.norm() - 1.0).abs() < 1e-6 {
        Ok(())
    } else {
        Err(DmpError::NonFinite { what, index: 0 })
    }
}

impl QuaternionDmp {
    /// A quaternion DMP from its parts. `weights` is `3 x params.num_basis`.
    pub fn new(
        params: DmpParams,
        tau: f64,
        q0: UnitQuaternion<f64>,
        qg: UnitQuaternion<f64>,
        weights: DMatrix<f64>,
    ) -> Result<Self> {
        params.validate()?;
        check_tau(tau)?;
        check_quat("start orientation q0", &q0)?;
        check_quat("goal orientation qg", &qg)?;
        check_weights("orientation weights", &weights, params.num_basis)?;
        let basis = BasisFunctions::new(params.num_basis, params.alpha_x, params.overlap)?;
        Ok(Self {
            params,
            basis,
            cs: CanonicalSystem::new(params.alpha_x),
            tau,
            q0,
            qg,
            weights,
        })
    }

    /// Hyper-parameters.
    pub fn params(&self) -> &DmpParams {
        &self.params
    }
    /// Basis functions.
    pub fn basis(&self) -> &BasisFunctions {
        &self.basis
    }
    /// Time constant (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// Sets the time constant (speed only).
    pub fn set_tau(&mut self, tau: f64) -> Result<()> {
        check_tau(tau)?;
        self.tau = tau;
        Ok(())
    }
    /// Start orientation.
    pub fn start(&self) -> UnitQuaternion<f64> {
        self.q0
    }
    /// Sets the start orientation.
    pub fn set_start(&mut self, q0: UnitQuaternion<f64>) -> Result<()> {
        check_quat("start orientation q0", &q0)?;
        self.q0 = q0;
        Ok(())
    }
    /// Goal orientation.
    pub fn goal(&self) -> UnitQuaternion<f64> {
        self.qg
    }
    /// Sets the goal orientation (followed through the goal filter when stepping).
    pub fn set_goal(&mut self, qg: UnitQuaternion<f64>) -> Result<()> {
        check_quat("goal orientation qg", &qg)?;
        self.qg = qg;
        Ok(())
    }
    /// Shape weights `3 x num_basis` (radians).
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }
    /// Replaces the weights.
    pub fn set_weights(&mut self, w: DMatrix<f64>) -> Result<()> {
        check_weights("orientation weights", &w, self.params.num_basis)?;
        self.weights = w;
        Ok(())
    }
    /// Weights flattened dimension by dimension.
    pub fn weights_flat(&self) -> Vec<f64> {
        self.weights.transpose().as_slice().to_vec()
    }
    /// Sets the weights from [`Self::weights_flat`]'s layout.
    pub fn set_weights_flat(&mut self, w: &[f64]) -> Result<()> {
        let n = self.params.num_basis;
        check_len("flat orientation weights", 3 * n, w.len())?;
        self.set_weights(DMatrix::from_row_slice(3, n, w))
    }

    /// `d(eta)/dt` at orientation `q`, goal `g` (with `e0 = r(g q̄0)`), phase `x`, forcing `f`.
    #[inline]
    pub(crate) fn deta(
        &self,
        q: &UnitQuaternion<f64>,
        eta: &Vector3<f64>,
        g: &UnitQuaternion<f64>,
        e0: &Vector3<f64>,
        x: f64,
        f: &Vector3<f64>,
    ) -> Vector3<f64> {
        let p = &self.params;
        let k = p.stiffness();
        let e = rot_diff(g, q);
        (p.alpha_z * (p.beta_z * e - eta) - k * x * e0 + k * f) / self.tau
    }

    /// One RKMK4 step of length `h` (see the module docs).
    #[inline]
    pub(crate) fn integrate(
        &self,
        q: &mut UnitQuaternion<f64>,
        eta: &mut Vector3<f64>,
        gs: &[UnitQuaternion<f64>; 3],
        x: &[f64; 3],
        f: &[Vector3<f64>; 3],
        h: f64,
    ) {
        let it = 1.0 / self.tau;
        let hh = 0.5 * h;
        let e0 = if gs[0] == gs[1] && gs[1] == gs[2] {
            [rot_diff(&gs[0], &self.q0); 3]
        } else {
            [
                rot_diff(&gs[0], &self.q0),
                rot_diff(&gs[1], &self.q0),
                rot_diff(&gs[2], &self.q0),
            ]
        };
        let qk = *q;
        // stage 1: v = 0
        let k1v = *eta * it;
        let k1e = self.deta(&qk, eta, &gs[0], &e0[0], x[0], &f[0]);
        // stage 2
        let v2 = k1v * hh;
        let eta2 = *eta + k1e * hh;
        let q2 = exp_rv(&v2) * qk;
        let k2v = dexp_inv(&v2, &(eta2 * it));
        let k2e = self.deta(&q2, &eta2, &gs[1], &e0[1], x[1], &f[1]);
        // stage 3
        let v3 = k2v * hh;
        let eta3 = *eta + k2e * hh;
        let q3 = exp_rv(&v3) * qk;
        let k3v = dexp_inv(&v3, &(eta3 * it));
        let k3e = self.deta(&q3, &eta3, &gs[1], &e0[1], x[1], &f[1]);
        // stage 4
        let v4 = k3v * h;
        let eta4 = *eta + k3e * h;
        let q4 = exp_rv(&v4) * qk;
        let k4v = dexp_inv(&v4, &(eta4 * it));
        let k4e = self.deta(&q4, &eta4, &gs[2], &e0[2], x[2], &f[2]);
        let h6 = h / 6.0;
        let v = (k1v + 2.0 * (k2v + k3v) + k4v) * h6;
        *eta += (k1e + 2.0 * (k2e + k3e) + k4e) * h6;
        *q = UnitQuaternion::new_normalize((exp_rv(&v) * qk).into_inner());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_exp_round_trip() {
        for r in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-10, 0.0, -1e-10),
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(0.0, 3.0, 0.0),
        ] {
            let q = exp_rv(&r);
            let r2 = log_rv(&q);
            assert!((r - r2).norm() < 1e-12, "{r} vs {r2}");
            // -q is the same rotation
            let mq = UnitQuaternion::new_unchecked(-q.into_inner());
            assert!((log_rv(&mq) - r).norm() < 1e-12);
            let nq = UnitQuaternion::from_scaled_axis(r);
            assert!(q.angle_to(&nq) < 1e-12);
        }
    }

    #[test]
    fn slerp_is_geodesic() {
        let a = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let b = UnitQuaternion::from_euler_angles(-0.5, 0.4, 1.3);
        let m = slerp(&a, &b, 0.5);
        assert!((angle_between(&a, &m) - angle_between(&m, &b)).abs() < 1e-12);
        assert!(angle_between(&slerp(&a, &b, 1.0), &b) < 1e-12);
        assert!(angle_between(&slerp(&a, &a, 0.3), &a) < 1e-12);
        let nb = UnitQuaternion::new_unchecked(-b.into_inner());
        assert!(angle_between(&slerp(&a, &nb, 0.5), &m) < 1e-12);
    }
}
