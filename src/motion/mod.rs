//! Stage 5 — motion: DMP parameters → a limited whole-body joint trajectory.
//!
//! | concept | module |
//! |---|---|
//! | HSR-B forward/inverse kinematics | [`kinematics`] |
//! | the base kept clear of the laser's returns | [`base_clearance`] |
//! | the HSR's collision model; the arm kept clear of itself, the scene and the receiver | [`collision`] |
//! | joint limits from the URDF | [`limits`] |
//! | plan → limited joint trajectory, rolling horizon, reconfiguration from any start | [`executor`] |
//! | what is around the robot: boxes and cylinders in `odom` (scene and world files) | [`scene`] |
//! | the HSR's named poses (carry, hsrb_interface's go and neutral) | [`poses`] |

pub mod base_clearance;
pub mod collision;
pub mod executor;
pub mod kinematics;
pub mod limiters;
pub mod limits;
pub mod plan_error;
pub mod poses;
pub mod scene;
