//! The kinematic fake robot's joints: the measured state follows the controller's reference
//! within the joint velocity limits, with an optional first-order tracking lag, and never
//! leaves the position limits. Plus the realism a test needs to exercise an executor's
//! monitoring: command latency ([`Delayed`]) and joint-state noise, drops, delays, reordering
//! and duplicates ([`Sensor`]).

use std::collections::VecDeque;

use crate::{
    motion::limits::{clamp_into, JointLimit},
    rng::Rng,
};

/// Measured joints of a kinematic robot.
#[derive(Debug, Clone)]
pub struct KinematicJoints {
    limits: Vec<JointLimit>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    /// First-order lag time constant (s); 0 = the reference is tracked exactly (rate-limited).
    lag: f64,
}

impl KinematicJoints {
    pub fn new(limits: Vec<JointLimit>, initial: &[f64], lag: f64) -> KinematicJoints {
        let pos = clamp_into(&limits, initial);
        let n = limits.len();
        KinematicJoints {
            limits,
            pos,
            vel: vec![0.0; n],
            lag: lag.max(0.0),
        }
    }

    /// Moves toward `reference` for `dt` seconds.
    pub fn step(&mut self, reference: &[f64], dt: f64) {
        if dt <= 0.0 || !dt.is_finite() {
            return;
        }
        for (i, l) in self.limits.iter().enumerate() {
            let target = reference.get(i).copied().unwrap_or(self.pos[i]);
            let target = if target.is_finite() {
                target.clamp(l.lower, l.upper)
            } else {
                self.pos[i]
            };
            let gain = if self.lag > 0.0 {
                1.0 - (-dt / self.lag).exp()
            } else {
                1.0
            };
            let max_step = l.velocity * dt;
            let delta = ((target - self.pos[i]) * gain).clamp(-max_step, max_step);
            let new = (self.pos[i] + delta).clamp(l.lower, l.upper);
            self.vel[i] = (new - self.pos[i]) / dt;
            self.pos[i] = new;
        }
    }

    pub fn positions(&self) -> &[f64] {
        &self.pos
    }
    pub fn velocities(&self) -> &[f64] {
        &self.vel
    }
}

/// Items (commands) that take effect `latency` seconds after they arrive, in order.
#[derive(Debug, Clone)]
pub struct Delayed<T> {
    latency: f64,
    queue: VecDeque<(f64, T)>,
}

impl<T> Delayed<T> {
    /// A negative or non-finite latency counts as 0.
    pub fn new(latency: f64) -> Delayed<T> {
        Delayed {
            latency: if latency.is_finite() {
                latency.max(0.0)
            } else {
                0.0
            },
            queue: VecDeque::new(),
        }
    }
    /// `item` arrived at time `now`.
    pub fn push(&mut self, now: f64, item: T) {
        self.queue.push_back((now + self.latency, item));
    }
    /// The next item due at `now`, with the time it became due.
    pub fn pop_due(&mut self, now: f64) -> Option<(f64, T)> {
        if self.queue.front().is_some_and(|(due, _)| *due <= now) {
            self.queue.pop_front()
        } else {
            None
        }
    }
}

/// A joint-state sensor and its link: Gaussian noise on the positions, and messages that
/// are dropped, delayed (each by a uniform share of `max_delay`, so they also arrive out of
/// order) or sent twice, from a seeded generator (runs are reproducible).
#[derive(Debug, Clone)]
pub struct Sensor<T> {
    noise_std: f64,
    drop_rate: f64,
    max_delay: f64,
    duplicate_rate: f64,
    rng: Rng,
    /// (due, message), unordered.
    in_flight: Vec<(f64, T)>,
}

/// What makes a [`Sensor`] imperfect; out-of-range values are clamped.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFaults {
    /// Gaussian noise on the positions (m or rad), ≥ 0.
    pub noise_std: f64,
    /// Share of messages lost, in [0, 1].
    pub drop_rate: f64,
    /// Each message is late by a uniform share of this (s), ≥ 0.
    pub max_delay: f64,
    /// Share of messages sent twice, in [0, 1].
    pub duplicate_rate: f64,
}

impl<T: Clone> Sensor<T> {
    pub fn new(faults: SensorFaults, seed: u64) -> Sensor<T> {
        let clean = |v: f64, hi: f64| if v.is_finite() { v.clamp(0.0, hi) } else { 0.0 };
        Sensor {
            noise_std: clean(faults.noise_std, f64::MAX),
            drop_rate: clean(faults.drop_rate, 1.0),
            max_delay: clean(faults.max_delay, f64::MAX),
            duplicate_rate: clean(faults.duplicate_rate, 1.0),
            rng: Rng::from_state(seed),
            in_flight: Vec::new(),
        }
    }

    /// A message measured at `now` with its `positions`; `make` builds it from the
    /// (noisy) positions. It goes in flight unless it is dropped.
    pub fn observe(&mut self, now: f64, positions: &[f64], make: impl FnOnce(Vec<f64>) -> T) {
        if self.drop_rate > 0.0 && self.rng.uniform() < self.drop_rate {
            return;
        }
        let noisy = if self.noise_std == 0.0 {
            positions.to_vec()
        } else {
            positions
                .iter()
                .map(|p| p + self.noise_std * self.rng.normal())
                .collect()
        };
        let msg = make(noisy);
        let copies = if self.duplicate_rate > 0.0 && self.rng.uniform() < self.duplicate_rate {
            2
        } else {
            1
        };
        for _ in 0..copies {
            let delay = if self.max_delay > 0.0 {
                self.max_delay * self.rng.uniform()
            } else {
                0.0
            };
            self.in_flight.push((now + delay, msg.clone()));
        }
    }

    /// The messages due at `now`, in the order they became due.
    pub fn due(&mut self, now: f64) -> Vec<T> {
        let mut out: Vec<(f64, T)> = Vec::new();
        let mut i = 0;
        while i < self.in_flight.len() {
            if self.in_flight[i].0 <= now {
                out.push(self.in_flight.swap_remove(i));
            } else {
                i += 1;
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.into_iter().map(|(_, m)| m).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_wait_for_their_latency_in_order() {
        let mut d = Delayed::new(0.05);
        d.push(1.0, "a");
        d.push(1.01, "b");
        assert!(d.pop_due(1.04).is_none());
        assert_eq!(d.pop_due(1.05).map(|x| x.1), Some("a"));
        assert!(d.pop_due(1.055).is_none());
        assert_eq!(d.pop_due(2.0).map(|x| x.1), Some("b"));
        let mut now = Delayed::new(f64::NAN);
        now.push(3.0, 1);
        assert_eq!(now.pop_due(3.0), Some((3.0, 1)));
    }

    #[test]
    fn sensor_noise_and_drops_have_the_configured_statistics() {
        let faults = SensorFaults {
            noise_std: 0.01,
            drop_rate: 0.2,
            ..Default::default()
        };
        let mut s = Sensor::new(faults, 42);
        let n = 20000;
        let (mut sum, mut sum2, mut kept) = (0.0, 0.0, 0.0);
        for k in 0..n {
            s.observe(k as f64, &[1.0], |v| v);
            for v in s.due(k as f64) {
                let e = v[0] - 1.0;
                sum += e;
                sum2 += e * e;
                kept += 1.0;
            }
        }
        let rate = 1.0 - kept / n as f64;
        assert!((rate - 0.2).abs() < 0.015, "drop rate {rate}");
        let mean = sum / kept;
        let std = (sum2 / kept - mean * mean).sqrt();
        assert!(
            mean.abs() < 5e-4 && (std - 0.01).abs() < 5e-4,
            "{mean} {std}"
        );
        let mut ideal = Sensor::new(SensorFaults::default(), 1);
        ideal.observe(0.0, &[0.5, 0.25], |v| v);
        assert_eq!(ideal.due(0.0), vec![vec![0.5, 0.25]]);
    }

    #[test]
    fn sensor_delays_reorder_and_duplicates_have_the_configured_statistics() {
        let faults = SensorFaults {
            max_delay: 0.05,
            duplicate_rate: 0.2,
            ..Default::default()
        };
        let mut s = Sensor::new(faults, 7);
        let (n, dt) = (20000, 0.01);
        let mut got: Vec<(f64, f64)> = Vec::new(); // (measured, delivered)
        for k in 0..n {
            let t = k as f64 * dt;
            s.observe(t, &[t], |v| v[0]);
            got.extend(s.due(t).into_iter().map(|m| (m, t)));
        }
        got.extend(s.due(f64::INFINITY).into_iter().map(|m| (m, f64::INFINITY)));
        let dup = got.len() as f64 / n as f64 - 1.0;
        assert!((dup - 0.2).abs() < 0.015, "duplicates {dup}");
        assert!(got
            .iter()
            .filter(|(_, d)| d.is_finite())
            .all(|(m, d)| d - m >= -1e-12 && d - m <= 0.05 + dt));
        let reordered = got.windows(2).filter(|w| w[1].0 < w[0].0).count();
        assert!(reordered > n / 20, "{reordered} out of order");
    }

    #[test]
    fn respects_velocity_and_position_limits() {
        let l = vec![JointLimit::new("a", 0.0, 0.69, 0.2)];
        let mut j = KinematicJoints::new(l, &[0.0], 0.0);
        j.step(&[1.0], 0.01);
        assert!((j.positions()[0] - 0.002).abs() < 1e-12);
        for _ in 0..1000 {
            j.step(&[1.0], 0.01);
            assert!(j.velocities()[0] <= 0.2 + 1e-12);
        }
        assert_eq!(j.positions()[0], 0.69);
    }
}
