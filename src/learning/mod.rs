//! Stage 7 — learning: model-based C-REPS. It rehearses stages 4–5 in simulation, so it
//! comes after them.
//!
//! | concept | module |
//! |---|---|
//! | C-REPS (upper-level policy search) | [`creps`] |
//! | simulated hand-over roll-outs ("mental rehearsal") | [`rehearsal`] |
//! | hand-over reward terms | [`rewards`] |
//! | the training loop, learning curve, final table | [`training`] |
//! | the robot's hand-overs as a learner sees them | [`episodes`] |
//! | a better policy from them: model-based C-REPS on real executions | [`improve`] |
//! | the loop: hand-overs with exploration, improve, again, in simulation | [`practice`] |
//! | synthetic C-REPS benchmark | [`synthetic`] |

pub mod creps;
pub mod episodes;
pub mod improve;
pub mod practice;
pub mod rehearsal;
pub mod rewards;
pub mod synthetic;
pub mod training;
