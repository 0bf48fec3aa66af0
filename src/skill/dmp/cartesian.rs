//! Cartesian DMP: a position DMP plus an optional quaternion DMP sharing one phase,
//! one time constant and one basis.

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::error::{DmpError, Result};
use super::params::DmpParams;
use super::position::PositionDmp;
use super::quaternion::QuaternionDmp;

/// Position (+ optional orientation) DMP of the object / hand.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianDmp {
    pub(crate) pos: PositionDmp,
    pub(crate) rot: Option<QuaternionDmp>,
}

impl CartesianDmp {
    /// Combines a position and an optional orientation DMP; both must have the same
    /// hyper-parameters and `tau`.
    pub fn new(pos: PositionDmp, rot: Option<QuaternionDmp>) -> Result<Self> {
        if let Some(r) = &rot {
            if r.params != pos.params {
                return Err(DmpError::InvalidParameter {
                    name: "orientation params",
                    value: r.params.num_basis as f64,
                    reason: "position and orientation DMPs must share the same DmpParams",
                });
            }
            if r.tau != pos.tau {
                return Err(DmpError::InvalidParameter {
                    name: "orientation tau",
                    value: r.tau,
                    reason: "position and orientation DMPs must share the same tau",
                });
            }
        }
        Ok(Self { pos, rot })
    }

    /// Position-only Cartesian DMP.
    pub fn from_position(pos: PositionDmp) -> Self {
        Self { pos, rot: None }
    }

    /// The position part.
    pub fn position(&self) -> &PositionDmp {
        &self.pos
    }
    /// The orientation part, if any.
    pub fn orientation(&self) -> Option<&QuaternionDmp> {
        self.rot.as_ref()
    }
    /// Splits into its parts.
    pub fn into_parts(self) -> (PositionDmp, Option<QuaternionDmp>) {
        (self.pos, self.rot)
    }
    /// Hyper-parameters.
    pub fn params(&self) -> &DmpParams {
        &self.pos.params
    }
    /// Time constant (s).
    pub fn tau(&self) -> f64 {
        self.pos.tau
    }
    /// Sets `tau` of both parts (speed only).
    pub fn set_tau(&mut self, tau: f64) -> Result<()> {
        self.pos.set_tau(tau)?;
        if let Some(r) = &mut self.rot {
            r.set_tau(tau)?;
        }
        Ok(())
    }
    /// Start position.
    pub fn start(&self) -> Vector3<f64> {
        self.pos.y0
    }
    /// Sets the start position.
    pub fn set_start(&mut self, y0: Vector3<f64>) -> Result<()> {
        self.pos.set_start(y0)
    }
    /// Goal position.
    pub fn goal(&self) -> Vector3<f64> {
        self.pos.g
    }
    /// Sets the goal position (goal switching when called during stepping).
    pub fn set_goal(&mut self, g: Vector3<f64>) -> Result<()> {
        self.pos.set_goal(g)
    }
    /// Sets the start orientation (error if there is no orientation part).
    pub fn set_start_orientation(&mut self, q0: UnitQuaternion<f64>) -> Result<()> {
        self.rot_mut()?.set_start(q0)
    }
    /// Sets the goal orientation (error if there is no orientation part).
    pub fn set_goal_orientation(&mut self, qg: UnitQuaternion<f64>) -> Result<()> {
        self.rot_mut()?.set_goal(qg)
    }
    /// Position weights.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.pos.weights
    }
    /// Sets the position weights.
    pub fn set_weights(&mut self, w: DMatrix<f64>) -> Result<()> {
        self.pos.set_weights(w)
    }
    /// Sets the orientation weights (error if there is no orientation part).
    pub fn set_orientation_weights(&mut self, w: DMatrix<f64>) -> Result<()> {
        self.rot_mut()?.set_weights(w)
    }

    fn rot_mut(&mut self) -> Result<&mut QuaternionDmp> {
        self.rot.as_mut().ok_or(DmpError::DimensionMismatch {
            what: "orientation part of the Cartesian DMP".into(),
            expected: 1,
            got: 0,
        })
    }
}
