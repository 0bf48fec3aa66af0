//! Stage 7 — learning: model-based C-REPS. It rehearses stages 4–5 in simulation, so it
//! comes after them.
//!
//! | concept | module |
//! |---|---|
//! | C-REPS (upper-level policy search) | [`creps`] |
//! | simulated hand-over roll-outs ("mental rehearsal") | [`rehearsal`] |
//! | hand-over reward terms | [`rewards`] |
//! | the training loop, learning curve, final table | [`training`] |
//! | synthetic C-REPS benchmark | [`synthetic`] |

pub mod creps;
pub mod rehearsal;
pub mod rewards;
pub mod synthetic;
pub mod training;
