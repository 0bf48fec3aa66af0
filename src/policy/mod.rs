//! Stage 4 — the policy: the receiver context ([`context`]) → DMP meta-parameters through
//! the upper-level policy ([`upper_level`]), within what it was trained on ([`domain`]).

pub mod context;
pub mod domain;
pub mod exploration;
pub mod upper_level;
