//! Stage 4 — the policy: the receiver context ([`context`]) → DMP meta-parameters through
//! the upper-level policy ([`upper_level`]).

pub mod context;
pub mod upper_level;
