//! Learning the shape weights from one demonstration.
//!
//! With `tau = t_end - t_0`, phase `x_k = exp(-alpha_x (t_k - t_0) / tau)`, `y0 = y(t_0)`,
//! `g = y(t_end)`, the forcing term that reproduces the demonstration exactly is
//! (solve the transformation system of [`super::position`] for `f`):
//!
//! ```text
//! f_target(t_k) = (tau² ÿ_k - alpha_z (beta_z (g - y_k) - tau ẏ_k)) / K + (g - y0) x_k
//! ```
//!
//! and for orientation `(tau² ω̇_k - alpha_z (beta_z r(g q̄_k) - tau ω_k)) / K + r(g q̄0) x_k`.
//! The weights are then fitted to `f(x) = x Σ psi_i w_i / Σ psi_i`:
//!
//! * [`Regression::Ridge`] (default): ridge regression over all basis functions at once,
//!   `W^T = (Φ^T Φ + λ I)^{-1} Φ^T F` with `Φ_ki = x_k psi_i(x_k) / Σ_j psi_j(x_k)`
//!   (Cholesky; SVD fallback when `λ = 0` leaves the system singular);
//! * [`Regression::Lwr`]: locally weighted regression, one weight per basis function
//!   (Schaal / Ijspeert 2013, eq. 2.14 with `s = x`): `w_i = Σ_k psi_ik x_k f_k / Σ_k psi_ik x_k²`.
//!
//! Missing velocities / accelerations are estimated with 3-point finite differences
//! ([`super::derivatives::central_differences`]).

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::basis::BasisFunctions;
use super::canonical::CanonicalSystem;
use super::cartesian::CartesianDmp;
use super::derivatives::{angular_differences, central_differences, Derivatives};
use super::error::{
    check_finite_quats, check_finite_vectors, check_len, check_times, DmpError, Result,
};
use super::params::DmpParams;
use super::position::PositionDmp;
use super::quaternion::{rot_diff, QuaternionDmp};

/// How the weights are fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regression {
    /// Ridge regression with regulariser `lambda >= 0` added to the diagonal of `Φ^T Φ`.
    Ridge {
        /// Regulariser.
        lambda: f64,
    },
    /// Locally weighted regression (independent per basis function).
    Lwr,
}

/// Options of the learning step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnOptions {
    /// Regression method (default ridge, `lambda = 1e-8`).
    pub regression: Regression,
}

impl Default for LearnOptions {
    fn default() -> Self {
        Self {
            regression: Regression::Ridge { lambda: 1e-8 },
        }
    }
}

/// A demonstration: times, positions, optional derivatives and optional orientation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstration {
    /// Times (s), strictly increasing.
    pub t: Vec<f64>,
    /// Positions (m).
    pub pos: Vec<Vector3<f64>>,
    /// Velocities (m/s); finite differences if `None`.
    pub vel: Option<Vec<Vector3<f64>>>,
    /// Accelerations (m/s²); finite differences of `vel` if `None`.
    pub acc: Option<Vec<Vector3<f64>>>,
    /// Orientations (learns the orientation part when given).
    pub rot: Option<Vec<UnitQuaternion<f64>>>,
    /// Angular velocities (rad/s, fixed frame); finite differences if `None`.
    pub ang_vel: Option<Vec<Vector3<f64>>>,
    /// Angular accelerations (rad/s²); finite differences if `None`.
    pub ang_acc: Option<Vec<Vector3<f64>>>,
}

impl Demonstration {
    /// A position-only demonstration without derivatives.
    pub fn from_positions(t: Vec<f64>, pos: Vec<Vector3<f64>>) -> Self {
        Self {
            t,
            pos,
            ..Default::default()
        }
    }
}

/// Learns a Cartesian DMP (orientation part when `demo.rot` is given).
pub fn learn_from_demo(
    params: &DmpParams,
    opts: &LearnOptions,
    demo: &Demonstration,
) -> Result<CartesianDmp> {
    CartesianDmp::learn(params, opts, demo)
}

fn derivatives(
    t: &[f64],
    what: &'static str,
    given_vel: Option<&[Vector3<f64>]>,
    given_acc: Option<&[Vector3<f64>]>,
    fd: impl FnOnce() -> Result<Derivatives>,
) -> Result<Derivatives> {
    let n = t.len();
    if let Some(v) = given_vel {
        check_len(&format!("{what} velocities vs times"), n, v.len())?;
        check_finite_vectors("velocities", v)?;
    }
    if let Some(a) = given_acc {
        check_len(&format!("{what} accelerations vs times"), n, a.len())?;
        check_finite_vectors("accelerations", a)?;
    }
    match (given_vel, given_acc) {
        (Some(v), Some(a)) => Ok((v.to_vec(), a.to_vec())),
        (Some(v), None) => {
            let (a, _) = central_differences(t, v)?;
            Ok((v.to_vec(), a))
        }
        (None, acc) => {
            let (v, a) = fd()?;
            Ok((v, acc.map(|a| a.to_vec()).unwrap_or(a)))
        }
    }
}

fn check_demo_times(params: &DmpParams, t: &[f64]) -> Result<f64> {
    params.validate()?;
    check_times(t)?;
    if t.len() < params.num_basis {
        return Err(DmpError::TooFewSamples {
            samples: t.len(),
            num_basis: params.num_basis,
        });
    }
    let tau = t[t.len() - 1] - t[0];
    super::error::check_tau(tau)?;
    Ok(tau)
}

/// Fits `3 x n` weights to targets `f[k]` at phases `x[k]`.
pub(crate) fn regress(
    basis: &BasisFunctions,
    x: &[f64],
    f: &[Vector3<f64>],
    opts: &LearnOptions,
) -> Result<DMatrix<f64>> {
    let n = basis.len();
    let mut feat = vec![0.0; n];
    match opts.regression {
        Regression::Ridge { lambda } => {
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(DmpError::InvalidParameter {
                    name: "ridge lambda",
                    value: lambda,
                    reason: "must be finite and >= 0",
                });
            }
            let mut a = DMatrix::<f64>::zeros(n, n);
            let mut b = DMatrix::<f64>::zeros(n, 3);
            for (xk, fk) in x.iter().zip(f) {
                basis.features_into(*xk, &mut feat)?;
                for i in 0..n {
                    let fi = feat[i];
                    if fi == 0.0 {
                        continue;
                    }
                    for j in i..n {
                        a[(i, j)] += fi * feat[j];
                    }
                    for d in 0..3 {
                        b[(i, d)] += fi * fk[d];
                    }
                }
            }
            for i in 0..n {
                for j in 0..i {
                    a[(i, j)] = a[(j, i)];
                }
                a[(i, i)] += lambda;
            }
            let sol = match a.clone().cholesky() {
                Some(ch) => ch.solve(&b),
                None => a
                    .svd(true, true)
                    .solve(&b, 1e-12)
                    .map_err(|e| DmpError::Numerical(format!("ridge regression: {e}")))?,
            };
            if sol.iter().any(|v| !v.is_finite()) {
                return Err(DmpError::Numerical(
                    "ridge regression produced non-finite weights; increase lambda".into(),
                ));
            }
            Ok(sol.transpose())
        }
        Regression::Lwr => {
            let mut num = DMatrix::<f64>::zeros(3, n);
            let mut den = vec![0.0; n];
            let (c, h) = (basis.centres(), basis.widths());
            for (xk, fk) in x.iter().zip(f) {
                for i in 0..n {
                    let d = xk - c[i];
                    let psi = (-h[i] * d * d).exp();
                    den[i] += psi * xk * xk;
                    for dd in 0..3 {
                        num[(dd, i)] += psi * xk * fk[dd];
                    }
                }
            }
            for i in 0..n {
                for dd in 0..3 {
                    num[(dd, i)] = if den[i] > 1e-300 {
                        num[(dd, i)] / den[i]
                    } else {
                        0.0
                    };
                }
            }
            Ok(num)
        }
    }
}

impl PositionDmp {
    /// Learns a position DMP from a demonstration (`vel` / `acc` estimated when `None`).
    pub fn learn(
        params: &DmpParams,
        opts: &LearnOptions,
        t: &[f64],
        pos: &[Vector3<f64>],
        vel: Option<&[Vector3<f64>]>,
        acc: Option<&[Vector3<f64>]>,
    ) -> Result<Self> {
        let tau = check_demo_times(params, t)?;
        check_len("positions vs times", t.len(), pos.len())?;
        check_finite_vectors("positions", pos)?;
        let (v, a) = derivatives(t, "position", vel, acc, || central_differences(t, pos))?;
        let y0 = pos[0];
        let g = pos[pos.len() - 1];
        let cs = CanonicalSystem::new(params.alpha_x);
        let k = params.stiffness();
        let xs: Vec<f64> = t.iter().map(|tk| cs.phase(tk - t[0], tau)).collect();
        let f: Vec<Vector3<f64>> = (0..t.len())
            .map(|i| {
                (tau * tau * a[i] - params.alpha_z * (params.beta_z * (g - pos[i]) - tau * v[i]))
                    / k
                    + (g - y0) * xs[i]
            })
            .collect();
        let basis = BasisFunctions::new(params.num_basis, params.alpha_x, params.overlap)?;
        let w = regress(&basis, &xs, &f, opts)?;
        PositionDmp::new(*params, tau, y0, g, w)
    }
}

impl QuaternionDmp {
    /// Learns a quaternion DMP from an orientation demonstration.
    pub fn learn(
        params: &DmpParams,
        opts: &LearnOptions,
        t: &[f64],
        rot: &[UnitQuaternion<f64>],
        ang_vel: Option<&[Vector3<f64>]>,
        ang_acc: Option<&[Vector3<f64>]>,
    ) -> Result<Self> {
        let tau = check_demo_times(params, t)?;
        check_len("orientations vs times", t.len(), rot.len())?;
        check_finite_quats("orientations", rot)?;
        let (w, dw) = derivatives(t, "orientation", ang_vel, ang_acc, || {
            angular_differences(t, rot)
        })?;
        let q0 = rot[0];
        let qg = rot[rot.len() - 1];
        let cs = CanonicalSystem::new(params.alpha_x);
        let k = params.stiffness();
        let e0 = rot_diff(&qg, &q0);
        let xs: Vec<f64> = t.iter().map(|tk| cs.phase(tk - t[0], tau)).collect();
        let f: Vec<Vector3<f64>> = (0..t.len())
            .map(|i| {
                let e = rot_diff(&qg, &rot[i]);
                (tau * tau * dw[i] - params.alpha_z * (params.beta_z * e - tau * w[i])) / k
                    + e0 * xs[i]
            })
            .collect();
        let basis = BasisFunctions::new(params.num_basis, params.alpha_x, params.overlap)?;
        let wts = regress(&basis, &xs, &f, opts)?;
        QuaternionDmp::new(*params, tau, q0, qg, wts)
    }
}

impl CartesianDmp {
    /// Learns position (and orientation, when `demo.rot` is given) from a demonstration.
    pub fn learn(params: &DmpParams, opts: &LearnOptions, demo: &Demonstration) -> Result<Self> {
        let pos = PositionDmp::learn(
            params,
            opts,
            &demo.t,
            &demo.pos,
            demo.vel.as_deref(),
            demo.acc.as_deref(),
        )?;
        let rot = match &demo.rot {
            None => None,
            Some(q) => Some(QuaternionDmp::learn(
                params,
                opts,
                &demo.t,
                q,
                demo.ang_vel.as_deref(),
                demo.ang_acc.as_deref(),
            )?),
        };
        CartesianDmp::new(pos, rot)
    }
}
