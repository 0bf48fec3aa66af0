//! Discrete DMP for a 3-D Cartesian position (three dimensions sharing one phase).
//!
//! Transformation system (Pastor et al. 2009, ICRA, eq. 1–2; `K = alpha_z beta_z`,
//! `D = alpha_z`):
//!
//! ```text
//! tau dz/dt = alpha_z (beta_z (g - y) - z) - K (g - y0) x + K f(x)
//! tau dy/dt = z
//! f(x)      = x sum_i psi_i(x) w_i / sum_i psi_i(x)
//! ```
//!
//! The forcing term is not multiplied by `(g - y0)`, so `f` and the weights are in metres
//! (an offset shape), and a goal on the other side of the start or a demonstration with
//! `g - y0 ~ 0` in one dimension neither mirrors nor blows up the shape. The
//! `-K (g - y0) x` term cancels the spring's initial pull, so the start is smooth even for
//! a new goal.
//!
//! With `tau` = movement duration in seconds, `z = tau dy/dt`; the system is autonomous in
//! `t / tau`, so changing `tau` changes only the speed, never the path.

use nalgebra::{DMatrix, Vector3};

use super::basis::BasisFunctions;
use super::canonical::CanonicalSystem;
use super::error::{check_len, check_tau, DmpError, Result};
use super::params::DmpParams;

/// Position DMP: hyper-parameters plus the meta-parameters a policy sets
/// (`y0`, `g`, `W`, `tau`).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionDmp {
    pub(crate) params: DmpParams,
    pub(crate) basis: BasisFunctions,
    pub(crate) cs: CanonicalSystem,
    pub(crate) tau: f64,
    pub(crate) y0: Vector3<f64>,
    pub(crate) g: Vector3<f64>,
    /// `3 x num_basis`, row = dimension (x, y, z), in metres.
    pub(crate) weights: DMatrix<f64>,
}

pub(crate) fn check_vec(what: &'static str, v: &Vector3<f64>) -> Result<()> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(DmpError::NonFinite { what, index: 0 })
    }
}

pub(crate) fn check_weights(what: &'static str, w: &DMatrix<f64>, n: usize) -> Result<()> {
    check_len(&format!("{what} rows (dimensions)"), 3, w.nrows())?;
    check_len(&format!("{what} columns (basis functions)"), n, w.ncols())?;
    match w.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DmpError::NonFinite { what, index }),
        None => Ok(()),
    }
}

impl PositionDmp {
    /// A position DMP from its parts. `weights` is `3 x params.num_basis`.
    pub fn new(
        params: DmpParams,
        tau: f64,
        y0: Vector3<f64>,
        g: Vector3<f64>,
        weights: DMatrix<f64>,
    ) -> Result<Self> {
        params.validate()?;
        check_tau(tau)?;
        check_vec("start y0", &y0)?;
        check_vec("goal g", &g)?;
        check_weights("position weights", &weights, params.num_basis)?;
        let basis = BasisFunctions::new(params.num_basis, params.alpha_x, params.overlap)?;
        Ok(Self {
            params,
            basis,
            cs: CanonicalSystem::new(params.alpha_x),
            tau,
            y0,
            g,
            weights,
        })
    }

    /// A DMP with zero weights: a smooth point-to-point motion from `y0` to `g`.
    pub fn straight(
        params: DmpParams,
        tau: f64,
        y0: Vector3<f64>,
        g: Vector3<f64>,
    ) -> Result<Self> {
        Self::new(params, tau, y0, g, DMatrix::zeros(3, params.num_basis))
    }

    /// Hyper-parameters.
    pub fn params(&self) -> &DmpParams {
        &self.params
    }
    /// Basis functions.
    pub fn basis(&self) -> &BasisFunctions {
        &self.basis
    }
    /// Time constant (= nominal duration, s).
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// Sets the time constant: changes the speed only.
    pub fn set_tau(&mut self, tau: f64) -> Result<()> {
        check_tau(tau)?;
        self.tau = tau;
        Ok(())
    }
    /// Start position `y0`.
    pub fn start(&self) -> Vector3<f64> {
        self.y0
    }
    /// Sets the start `y0` (e.g. to the measured hand position before execution).
    pub fn set_start(&mut self, y0: Vector3<f64>) -> Result<()> {
        check_vec("start y0", &y0)?;
        self.y0 = y0;
        Ok(())
    }
    /// Goal `g` (the target of the goal filter during online stepping).
    pub fn goal(&self) -> Vector3<f64> {
        self.g
    }
    /// Sets the goal; during online stepping the state's goal follows it through the
    /// goal filter (if `alpha_g` is set).
    pub fn set_goal(&mut self, g: Vector3<f64>) -> Result<()> {
        check_vec("goal g", &g)?;
        self.g = g;
        Ok(())
    }
    /// Shape weights `3 x num_basis` (metres).
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }
    /// Replaces the weights (shape and finiteness checked).
    pub fn set_weights(&mut self, w: DMatrix<f64>) -> Result<()> {
        check_weights("position weights", &w, self.params.num_basis)?;
        self.weights = w;
        Ok(())
    }
    /// Weights flattened dimension by dimension (`[w_x..., w_y..., w_z...]`), the layout a
    /// policy search works on.
    /// Adds `offset` (m) to the weights `range` of dimension `dim` (0 = x, 1 = y, 2 = z): a
    /// broad change of the shape, e.g. a lift over a range of basis functions.
    pub fn add_to_weights(
        &mut self,
        dim: usize,
        range: std::ops::RangeInclusive<usize>,
        offset: f64,
    ) -> Result<()> {
        let n = self.weights.ncols();
        if dim >= 3 || *range.end() >= n || range.is_empty() || !offset.is_finite() {
            return Err(DmpError::InvalidParameter {
                name: "weight offset",
                value: offset,
                reason: "needs a dimension < 3, a non-empty range of the DMP's basis functions and a finite offset",
            });
        }
        for i in range {
            self.weights[(dim, i)] += offset;
        }
        Ok(())
    }

    pub fn weights_flat(&self) -> Vec<f64> {
        self.weights.transpose().as_slice().to_vec()
    }
    /// Sets the weights from [`Self::weights_flat`]'s layout.
    pub fn set_weights_flat(&mut self, w: &[f64]) -> Result<()> {
        let n = self.params.num_basis;
        check_len("flat position weights", 3 * n, w.len())?;
        self.set_weights(DMatrix::from_row_slice(3, n, w))
    }

    /// Forcing term `f(x)` (metres).
    pub fn forcing(&self, x: f64) -> Vector3<f64> {
        self.basis.forcing(x, &self.weights)
    }

    /// `dz/dt` of the transformation system for goal `g` at phase `x` with forcing `f`.
    #[inline]
    pub(crate) fn dz(
        &self,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
        g: &Vector3<f64>,
        x: f64,
        f: &Vector3<f64>,
    ) -> Vector3<f64> {
        let p = &self.params;
        let k = p.stiffness();
        (p.alpha_z * (p.beta_z * (g - y) - z) - k * x * (g - self.y0) + k * f) / self.tau
    }

    /// One RK4 step of length `h` of `(y, z)` with the stage phases `x = [x(0), x(h/2), x(h)]`,
    /// their forcing terms `f`, and the goal at the stages `gs`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn integrate(
        &self,
        y: &mut Vector3<f64>,
        z: &mut Vector3<f64>,
        gs: &[Vector3<f64>; 3],
        x: &[f64; 3],
        f: &[Vector3<f64>; 3],
        h: f64,
    ) {
        let it = 1.0 / self.tau;
        let hh = 0.5 * h;
        let k1y = *z * it;
        let k1z = self.dz(y, z, &gs[0], x[0], &f[0]);
        let y2 = *y + k1y * hh;
        let z2 = *z + k1z * hh;
        let k2y = z2 * it;
        let k2z = self.dz(&y2, &z2, &gs[1], x[1], &f[1]);
        let y3 = *y + k2y * hh;
        let z3 = *z + k2z * hh;
        let k3y = z3 * it;
        let k3z = self.dz(&y3, &z3, &gs[1], x[1], &f[1]);
        let y4 = *y + k3y * h;
        let z4 = *z + k3z * h;
        let k4y = z4 * it;
        let k4z = self.dz(&y4, &z4, &gs[2], x[2], &f[2]);
        let h6 = h / 6.0;
        *y += (k1y + 2.0 * (k2y + k3y) + k4y) * h6;
        *z += (k1z + 2.0 * (k2z + k3z) + k4z) * h6;
    }
}
