//! Stage 2 — perception: person detections → the receiver's posture and position.
//!
//! | concept | module |
//! |---|---|
//! | posture from bounding boxes | [`posture`] |
//! | receiver choice and id tracking | [`tracker`] |
//! | the context estimator (detections → posture, position) | [`estimation`] |
//! | posture estimate vs ground truth | [`scoring`] |
//! | synthetic receivers and their detections (scenario bags) | [`scenario`] |
//! | a family of varied cameras and timelines, tuned on part, reported on the rest | [`family`] |

pub mod estimation;
pub mod family;
pub mod posture;
pub mod scenario;
pub mod scoring;
pub mod tracker;
