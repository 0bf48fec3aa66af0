//! The node's clock: the system clock, or with `use_sim_time` the simulated time of `/clock`
//! (`rosgraph_msgs/msg/Clock`, rclcpp's ClockQoS: best-effort, volatile, keep-last 1), as
//! rclcpp's ROS time. Until the first `/clock` message a simulated clock reads zero; a clock
//! that jumps back (a bag played in a loop) is followed.
//!
//! Every time a node reasons with (timeouts, staleness, stamps, trajectory start times) comes
//! from here. Loop periods (publishing rates, the executor's monitor) stay in wall time, as a
//! bag played at its recorded rate keeps them right.

use std::time::Instant;

use hsr_handover_msgs::builtin_interfaces::Time;
use tokio::sync::watch;

/// A node's time source; cheap to clone.
#[derive(Clone, Debug)]
pub struct Clock {
    sim: Option<watch::Receiver<Option<Time>>>,
    start: Instant,
}

impl Clock {
    /// The system clock.
    pub fn system() -> Clock {
        Clock {
            sim: None,
            start: Instant::now(),
        }
    }

    /// A simulated clock following `source` (the latest `/clock`, `None` until the first).
    pub fn simulated(source: watch::Receiver<Option<Time>>) -> Clock {
        Clock {
            sim: Some(source),
            start: Instant::now(),
        }
    }

    /// Whether this follows `/clock`.
    pub fn is_simulated(&self) -> bool {
        self.sim.is_some()
    }

    /// Now, as a ROS time.
    pub fn stamp(&self) -> Time {
        match &self.sim {
            Some(rx) => rx.borrow().unwrap_or_default(),
            None => Time::now(),
        }
    }

    /// Now in seconds (since the epoch, or the simulated time).
    pub fn now_secs(&self) -> f64 {
        self.stamp().to_secs_f64()
    }

    /// Seconds for measuring spans: monotonic on the system clock (immune to clock steps),
    /// the simulated time with `use_sim_time`.
    pub fn span_secs(&self) -> f64 {
        match &self.sim {
            Some(_) => self.now_secs(),
            None => self.start.elapsed().as_secs_f64(),
        }
    }

    /// Waits for the first `/clock` (returns at once on the system clock). `false` if the
    /// source has gone.
    pub async fn wait_for_time(&self) -> bool {
        match &self.sim {
            None => true,
            Some(rx) => {
                let mut rx = rx.clone();
                let ok = rx.wait_for(|t| t.is_some()).await.is_ok();
                ok
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_simulated_clock_reads_zero_until_the_first_clock_then_follows_it() {
        let (tx, rx) = watch::channel(None);
        let c = Clock::simulated(rx);
        assert!(c.is_simulated());
        assert_eq!(c.now_secs(), 0.0);
        tx.send(Some(Time::from_secs_f64(1000.25))).unwrap();
        assert_eq!(c.now_secs(), 1000.25);
        assert_eq!(c.span_secs(), 1000.25);
        // a bag played in a loop jumps back: followed
        tx.send(Some(Time::from_secs_f64(10.0))).unwrap();
        assert_eq!(c.stamp(), Time::from_secs_f64(10.0));
    }

    #[test]
    fn the_system_clock_is_the_epoch_time() {
        let c = Clock::system();
        let wall = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        assert!((c.now_secs() - wall).abs() < 1.0);
        assert!(!c.is_simulated());
        assert!(c.span_secs() >= 0.0 && c.span_secs() < 1.0);
    }
}
