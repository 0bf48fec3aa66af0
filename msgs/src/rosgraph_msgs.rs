//! `rosgraph_msgs`: Clock, the simulated time on `/clock`.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;

/// `rosgraph_msgs/msg/Clock`: the current time of a simulated clock (`ros2 bag play --clock`,
/// simulators), published on `/clock` for nodes with `use_sim_time`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Clock {
    /// The simulated time.
    pub clock: Time,
}

impl_ros_message!(
    Clock,
    "rosgraph_msgs",
    "msg",
    "Clock",
    "builtin_interfaces/Time clock\n",
    [Time]
);
