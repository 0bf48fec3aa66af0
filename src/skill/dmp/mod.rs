//! Dynamic Movement Primitives.
//!
//! One human demonstration of the hand-over motion (the object's 3-D position and,
//! optionally, orientation) is encoded as a discrete Cartesian DMP whose meta-parameters —
//! goal `g`, start `y0`, shape weights `W` and time constant `tau` — the contextual policy
//! changes to produce variants.
//!
//! # Formulation
//!
//! * **Canonical system** ([`canonical`]): `tau dx/dt = -alpha_x x / (1 + alpha_e e)`,
//!   `x(0) = 1`, solved exactly. `tau` is the duration of the demonstration in seconds and
//!   `alpha_x = -ln(0.01) = 4.605`, so `x(tau) = 0.01`: the forcing term has faded to 1 %
//!   at the nominal end. `e` is the tracking error (phase stopping, off by default).
//! * **Basis** ([`basis`]): Gaussians over the phase with centres evenly spaced in time,
//!   `c_i = exp(-alpha_x i / (n - 1))`, widths from the neighbour distance
//!   (`psi_i(c_{i+1}) = overlap = 0.5`), normalised, gated by `x`.
//! * **Transformation system** ([`position`]): Pastor, Hoffmann, Asfour, Schaal, ICRA 2009
//!   (`K = alpha_z beta_z`):
//!   `tau dz/dt = alpha_z (beta_z (g - y) - z) - K (g - y0) x + K f(x)`, `tau dy/dt = z`,
//!   `alpha_z = 25`, `beta_z = alpha_z / 4` (critically damped).
//!   *Why Pastor and not Ijspeert's `f * (g - y0)` scaling:* the forcing term is an
//!   additive shape in metres that does not depend on `g - y0`, so a goal on the other side
//!   of the start does not mirror the shape, and a dimension with `g - y0 ~ 0` in the
//!   demonstration (typical for the lateral axis of a hand-over) does not blow up when the
//!   goal moves. The `- K (g - y0) x` term cancels the spring's pull at the start, so a
//!   new goal does not cause an initial acceleration jump. (Hoffmann et al. ICRA 2009 is the
//!   same system written with `(g - y0) x` inside the spring term.) The weights are in
//!   metres, which also makes them meaningful for the policy search.
//! * **Orientation** ([`quaternion`]): Ude et al., ICRA 2014 quaternion DMP with error
//!   `2 log(g * q̄)` and the same Pastor-style start term, integrated on the unit
//!   quaternions (RKMK4, exponential map).
//! * **Goal switching**: the state carries its own goal, which follows the DMP's goal
//!   through `tau dg/dt = alpha_g (g_new - g)` (`alpha_g = alpha_z / 2` by default), so a
//!   goal change mid-motion converges smoothly without an acceleration jump.
//! * **Integration** ([`rollout`], [`step`]): classical RK4 per control period for the
//!   position, RKMK4 for the orientation, exact phase and goal filter. Roll-out is the
//!   online step repeated.
//! * **Learning** ([`learn`]): ridge regression (default `lambda = 1e-8`) or LWR of the
//!   target forcing term; derivatives by finite differences if not given.
//!
//! # Modules
//!
//! [`preprocess`] prepares mocap data (duplicates, segment, filtfilt, resampling,
//! automatic "rest → transfer" segment); [`derivatives`] differentiates samples; [`metrics`] has RMSE, max error,
//! PWTD, DLJ and SAL; [`file`] the YAML format.

pub mod basis;
pub mod canonical;
pub mod cartesian;
pub mod derivatives;
pub mod error;
pub mod file;
pub mod learn;
pub mod message;
pub mod metrics;
pub mod params;
pub mod position;
pub mod preprocess;
pub mod quaternion;
pub mod rollout;
pub mod step;

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests;

pub use basis::BasisFunctions;
pub use canonical::CanonicalSystem;
pub use cartesian::CartesianDmp;
pub use error::{DmpError, Result};
pub use file::{DmpFile, DmpInfo, Provenance};
pub use learn::{learn_from_demo, Demonstration, LearnOptions, Regression};
pub use params::DmpParams;
pub use position::PositionDmp;
pub use quaternion::QuaternionDmp;
pub use rollout::{AffineRollout, OrientationTrajectory, Trajectory};
pub use step::{DmpState, QuatState, RotState, TrackingMode};
