//! Stage 6 — the hand-over task: the wrist force model and release detector, and the
//! state machine that runs a hand-over goal from waiting for a receiver to the retreat.
//!
//! | concept | module |
//! |---|---|
//! | expected wrist force of the held object (weight, inertia, bias) | [`payload`] |
//! | the receiver's pull: release detectors | [`release`] |
//! | the hand-over goal as a state machine (phases, supervision, outcomes) | [`task`] |
//! | its watch over the base's surroundings (scans, the base's trail, stops for obstacles) | `task/base_watch.rs` |
//! | what the state machine is told and does | [`events`] |
//! | its settings | [`config`] |
//! | one hand-over as the robot did it, for learning | [`episode`] |
//! | the executor node's parameters, validated | [`params`] |
//! | a bag's hand-overs as a page to look at | [`report`] |

pub mod config;
pub mod episode;
pub mod events;
pub mod params;
pub mod payload;
pub mod release;
pub mod report;
pub mod task;
