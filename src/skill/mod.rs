//! Stage 3 — the hand-over skill: a Dynamic Movement Primitive ([`dmp`]) learned from a
//! recorded human demonstration ([`demonstration`]).

pub mod demonstration;
pub mod dmp;
