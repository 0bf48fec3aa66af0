//! Stage 6 — the fake robot: joint_trajectory_controller semantics ([`controller`]) and the
//! kinematic joints with their sensor realism ([`joints`]).

pub mod controller;
pub mod joints;
