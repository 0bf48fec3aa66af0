//! Stage 5 — motion: DMP parameters → a limited whole-body joint trajectory.
//!
//! | concept | module |
//! |---|---|
//! | HSR-B forward/inverse kinematics | [`kinematics`] |
//! | joint limits from the URDF | [`limits`] |
//! | plan → limited joint trajectory, rolling horizon | [`executor`] |

pub mod executor;
pub mod kinematics;
pub mod limiters;
pub mod limits;
pub mod plan_error;
