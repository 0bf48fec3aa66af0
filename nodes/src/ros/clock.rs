//! The node's clock: the system clock, or with `use_sim_time` the simulated time of `/clock`
//! (`rosgraph_msgs/msg/Clock`, rclcpp's ClockQoS: best-effort, volatile, keep-last 1), as
//! rclcpp's ROS time. Until the first `/clock` message a simulated clock reads zero; a clock
//! that jumps back (a bag played in a loop) is followed.
//!
//! Every time a node reasons with (timeouts, staleness, stamps, trajectory start times) comes
//! from here. So do the periods peers see — the estimator's context rate, the fake HSR's
//! controller and joint-state rate: [`Clock::ticker`] follows the node's clock like rclcpp's
//! `create_timer`, so a bag played faster than real time on simulated time keeps every rate
//! right in simulated time. Internal polling (the executor's monitor) stays in wall time.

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

impl Clock {
    /// A periodic timer on this clock, as rclcpp's `create_timer`: on the system clock a
    /// tokio interval (missed ticks skipped); on simulated time it fires when `/clock` has
    /// advanced by `period` since the last tick, however fast the clock runs. The first
    /// tick is immediate (once a simulated clock has a time). A simulated clock that jumps
    /// back fires at once and starts over; one that jumps ahead by more than a period
    /// fires once, not once per missed period.
    pub fn ticker(&self, period: std::time::Duration) -> Ticker {
        let kind = match &self.sim {
            None => {
                let mut i = tokio::time::interval(period);
                i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
                TickerKind::Wall(i)
            }
            Some(rx) => TickerKind::Sim {
                rx: rx.clone(),
                next: None,
            },
        };
        Ticker {
            period: period.as_secs_f64(),
            kind,
        }
    }
}

/// See [`Clock::ticker`].
#[derive(Debug)]
pub struct Ticker {
    period: f64,
    kind: TickerKind,
}

#[derive(Debug)]
enum TickerKind {
    Wall(tokio::time::Interval),
    Sim {
        rx: watch::Receiver<Option<Time>>,
        /// Simulated time of the next tick (`None` before the first).
        next: Option<f64>,
    },
}

impl Ticker {
    /// Waits for the next tick. Cancel-safe (for `tokio::select!`): the state changes only
    /// when a tick is returned. Never returns if the clock's source has gone.
    pub async fn tick(&mut self) {
        let period = self.period;
        match &mut self.kind {
            TickerKind::Wall(i) => {
                i.tick().await;
            }
            TickerKind::Sim { rx, next } => loop {
                let now = rx.borrow_and_update().map(|t| t.to_secs_f64());
                if let Some(now) = now {
                    let due = match *next {
                        None => Some(now + period),
                        // a step back (a bag played in a loop): start over from here
                        Some(n) if now < n - period => Some(now + period),
                        Some(n) if now >= n => Some(if now - n >= period {
                            now + period
                        } else {
                            n + period
                        }),
                        Some(_) => None,
                    };
                    if let Some(d) = due {
                        *next = Some(d);
                        return;
                    }
                }
                if rx.changed().await.is_err() {
                    std::future::pending::<()>().await;
                }
            },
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

    #[tokio::test]
    async fn a_ticker_on_simulated_time_fires_per_simulated_period() {
        use std::time::Duration;
        let (tx, rx) = watch::channel(None);
        let mut t = Clock::simulated(rx).ticker(Duration::from_millis(100));
        let fired = |t: &mut Ticker| {
            let f = t.tick();
            futures::FutureExt::now_or_never(Box::pin(f)).is_some()
        };
        assert!(!fired(&mut t), "no time yet: no tick");
        tx.send(Some(Time::from_secs_f64(10.0))).unwrap();
        assert!(fired(&mut t), "the first tick is immediate");
        tx.send(Some(Time::from_secs_f64(10.05))).unwrap();
        assert!(!fired(&mut t), "half a period");
        tx.send(Some(Time::from_secs_f64(10.1))).unwrap();
        assert!(fired(&mut t), "one period");
        // ahead by 5 s: one tick, then the next a period later
        tx.send(Some(Time::from_secs_f64(15.1))).unwrap();
        assert!(fired(&mut t));
        assert!(!fired(&mut t));
        tx.send(Some(Time::from_secs_f64(15.2))).unwrap();
        assert!(fired(&mut t));
        // back by 10 s: at once, then per period from there
        tx.send(Some(Time::from_secs_f64(5.2))).unwrap();
        assert!(fired(&mut t));
        tx.send(Some(Time::from_secs_f64(5.25))).unwrap();
        assert!(!fired(&mut t));
        tx.send(Some(Time::from_secs_f64(5.3))).unwrap();
        assert!(fired(&mut t));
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
