//! Hyper-parameters shared by the position and orientation DMPs.

use serde::{Deserialize, Serialize};

use super::error::{DmpError, Result};

/// `x(T) = FINAL_PHASE` at the end of the nominal movement (`t = tau`).
pub const FINAL_PHASE: f64 = 0.01;

/// Hyper-parameters of a discrete DMP (fixed once learned; stored in the DMP file).
///
/// The meta-parameters a policy changes (`g`, `y0`, `W`, `tau`) live in the DMP types,
/// not here.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DmpParams {
    /// Number of Gaussian basis functions per dimension (>= 2).
    pub num_basis: usize,
    /// Canonical-system decay. Default `-ln(0.01) = 4.605`, so that `x(tau) = 0.01`
    /// (with `tau` = movement duration the phase has decayed to 1 % at the end).
    pub alpha_x: f64,
    /// Transformation-system damping (default 25).
    pub alpha_z: f64,
    /// Transformation-system stiffness factor (default `alpha_z / 4`: critically damped).
    pub beta_z: f64,
    /// Activation of a basis function at its neighbour's centre, in (0, 1) (default 0.5):
    /// `h_i = -ln(overlap) / (c_{i+1} - c_i)^2`.
    pub overlap: f64,
    /// Goal filter gain `alpha_g` of `tau dg/dt = alpha_g (g_target - g)`; `None` makes a
    /// goal change act immediately (acceleration jump). Default `Some(alpha_z / 2)`.
    pub alpha_g: Option<f64>,
    /// Phase-stopping gain `alpha_e` of `tau dx/dt = -alpha_x x / (1 + alpha_e e)`
    /// with the tracking error `e` in metres (default 0 = off; e.g. 100 halves the phase
    /// speed at 1 cm error).
    pub alpha_e: f64,
}

impl Default for DmpParams {
    fn default() -> Self {
        let alpha_z = 25.0;
        Self {
            num_basis: 50,
            alpha_x: -FINAL_PHASE.ln(),
            alpha_z,
            beta_z: alpha_z / 4.0,
            overlap: 0.5,
            alpha_g: Some(alpha_z / 2.0),
            alpha_e: 0.0,
        }
    }
}

impl DmpParams {
    /// Defaults with another number of basis functions.
    pub fn with_num_basis(num_basis: usize) -> Self {
        Self {
            num_basis,
            ..Self::default()
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.num_basis < 2 {
            return Err(DmpError::InvalidParameter {
                name: "num_basis",
                value: self.num_basis as f64,
                reason: "at least 2 basis functions are needed",
            });
        }
        positive("alpha_x", self.alpha_x)?;
        positive("alpha_z", self.alpha_z)?;
        positive("beta_z", self.beta_z)?;
        if !(self.overlap.is_finite() && self.overlap > 0.0 && self.overlap < 1.0) {
            return Err(DmpError::InvalidParameter {
                name: "overlap",
                value: self.overlap,
                reason: "must be in (0, 1)",
            });
        }
        if let Some(a) = self.alpha_g {
            positive("alpha_g", a)?;
        }
        if !(self.alpha_e.is_finite() && self.alpha_e >= 0.0) {
            return Err(DmpError::InvalidParameter {
                name: "alpha_e",
                value: self.alpha_e,
                reason: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    /// Spring constant `K = alpha_z * beta_z`.
    pub fn stiffness(&self) -> f64 {
        self.alpha_z * self.beta_z
    }
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DmpError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}
