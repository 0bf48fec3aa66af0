//! The ROS 2 plumbing every node shares: CLI (`--ros-args`), params files, the parameter
//! services, the clock (system or `/clock`), DDS session, QoS profiles and logging. Nothing
//! hand-over specific lives here.

pub mod args;
pub mod clock;
pub mod log;
pub mod param_services;
pub mod params;
pub mod qos;
pub mod realtime;
pub mod security;
pub mod session;
pub mod writers;

pub use args::RosArgs;
pub use clock::Clock;
pub use log::Logger;
pub use param_services::NodeParams;
pub use security::Security;
pub use session::{DdsOptions, RosNode, SessionError};
