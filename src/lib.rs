//! hsr_handover — the pure algorithms of the context-aware hand-over suite.
//!
//! Nothing in this crate talks DDS: the ROS 2 nodes in `nodes/` are thin adapters over it.
//!
//! | concept | module |
//! |---|---|
//! | rosbag2 MCAP read/write | [`bag`] |
//! | receiver context vector | [`context`] |
//! | Dynamic Movement Primitives | [`dmp`] |
//! | HSR-B forward/inverse kinematics | [`kinematics`] |
//! | posture from bounding boxes | [`posture`] |
//! | receiver choice and id tracking | [`receiver_tracker`] |
//! | the context estimator (detections → posture, position) | [`context_estimation`] |
//! | posture estimate vs ground truth | [`posture_score`] |
//! | context → DMP parameters | [`policy`] |
//! | C-REPS (upper-level policy search) | [`creps`] |
//! | simulated hand-over roll-outs ("mental rehearsal") | [`rehearsal`] |
//! | hand-over reward terms | [`rewards`] |
//! | the training loop, learning curve, final table | [`training`] |
//! | synthetic C-REPS benchmark | [`synthetic`] |
//! | joint_trajectory_controller semantics | [`trajectory`] |
//! | the fake robot's joints | [`fake_robot`] |

pub mod bag;
pub mod context;
pub mod context_estimation;
pub mod creps;
pub mod demonstration;
pub mod dmp;
pub mod executor;
pub mod fake_robot;
pub mod joint_limits;
pub mod kinematics;
pub mod plot;
pub mod policy;
pub mod posture;
pub mod posture_score;
pub mod receiver_tracker;
pub mod rehearsal;
pub mod rewards;
pub mod scenario;
pub mod synthetic;
pub mod training;
pub mod trajectory;
