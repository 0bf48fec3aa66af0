//! hsr_handover — the pure algorithms of the context-aware hand-over suite.
//!
//! Nothing in this crate talks DDS: the ROS 2 nodes in `nodes/` are thin adapters over it.
//! The folders follow the data, from what the robot perceives to what it commands; a
//! module only uses modules of its own or an earlier stage:
//!
//! | stage | folder | what |
//! |---|---|---|
//! | 1 | [`io`] | rosbag2 MCAP bags, SVG plots |
//! | 2 | [`perception`] | person detections → receiver posture and position |
//! | 3 | [`skill`] | the demonstrated hand-over as a DMP |
//! | 4 | [`policy`] | receiver context → DMP parameters |
//! | 5 | [`motion`] | DMP parameters → limited whole-body joint trajectory (kinematics, limits) |
//! | 6 | [`handover`] | the hand-over goal: release detection, the task's state machine |
//! | 7 | [`robot`] | the fake robot: controller semantics, joints, gripper, object, wrist sensor, receiver |
//! | 8 | [`learning`] | model-based C-REPS: rehearsal of stages 4–5, rewards, training |
//!
//! Shared by all: [`rng`], the one seeded generator.

// `!(x > 0.0)` is deliberate: it also rejects NaN parameters and inputs.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::nonminimal_bool)]

#[cfg(test)]
mod architecture;
#[cfg(test)]
mod docs_links;
pub mod handover;
pub mod io;
pub mod learning;
pub mod motion;
pub mod perception;
pub mod policy;
pub mod rng;
pub mod robot;
pub mod skill;
