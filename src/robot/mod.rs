//! Stage 7 — the fake robot and its surroundings, as a world model without DDS.
//!
//! | concept | module |
//! |---|---|
//! | joint_trajectory_controller semantics | [`controller`] |
//! | joints following their controllers, command latency, joint-state noise | [`joints`] |
//! | the held object (in the gripper, taken, fallen) | [`object`] |
//! | the wrist force/torque sensor | [`wrist`] |
//! | a simulated receiver (reaction, grasp, pull, bump) | [`receiver`] |
//! | receivers with preferences (where they like to take the object) | [`population`] |
//! | robot_state_publisher: the URDF's joints as `/tf` transforms | [`state_publisher`] |
//! | the world: boxes and cylinders, and the base laser's scan of them | [`world`] |
//! | the fake HSR: controllers, joints, object, sensor, receiver | [`fake_hsr`] |
//! | whole hand-overs in simulation (task + fake HSR + policy) | [`simulation`] |
//! | hand-overs among furniture: the worlds the base's clearance is tested in | [`furniture`] |

pub mod controller;
pub mod fake_hsr;
pub mod furniture;
pub mod joints;
pub mod object;
pub mod population;
pub mod receiver;
pub mod simulation;
pub mod state_publisher;
pub mod world;
pub mod wrist;
