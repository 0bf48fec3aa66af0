//! Stage 4 — the policy: the receiver context ([`context`]) → DMP meta-parameters through
//! the upper-level policy ([`upper_level`]), within what it was trained on ([`domain`]);
//! a receiver who already holds out their hand is met there ([`meet_hand`]).

pub mod context;
pub mod domain;
pub mod exploration;
pub mod meet_hand;
pub mod upper_level;
