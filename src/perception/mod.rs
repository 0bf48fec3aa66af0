//! Stage 2 — perception: person detections → the receiver's posture and position.
//!
//! | concept | module |
//! |---|---|
//! | posture from bounding boxes | [`posture`] |
//! | the receiver's body: heights as fractions of stature, the anchor adult | [`anthropometry`] |
//! | receiver choice and id tracking | [`tracker`] |
//! | the newest transform of each TF edge, and lookups through the tree | [`tf_buffer`] |
//! | the base laser's scans read as REP 117 says | [`laser`] |
//! | ROS4HRI (REP 155) bodies: tracked ids, stated postures, body frames | [`ros4hri`] |
//! | synthetic REP 155 streams: a child, a tall adult, a wheelchair user, … | [`body_scenarios`] |
//! | the context estimator (detections → posture, position) | [`estimation`] |
//! | posture estimate vs ground truth | [`scoring`] |
//! | synthetic receivers and their detections (scenario bags) | [`scenario`] |
//! | a family of varied cameras and timelines, tuned on part, reported on the rest | [`family`] |

pub mod anthropometry;
pub mod body_scenarios;
pub mod estimation;
pub mod family;
pub mod laser;
pub mod posture;
pub mod ros4hri;
pub mod scenario;
pub mod scoring;
pub mod tf_buffer;
pub mod tracker;
