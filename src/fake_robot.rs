//! The kinematic fake robot's joints: the measured state follows the controller's reference
//! within the joint velocity limits, with an optional first-order tracking lag, and never
//! leaves the position limits.

use crate::trajectory::{clamp_into, JointLimit};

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn respects_velocity_and_position_limits() {
        let l = vec![JointLimit {
            name: "a".into(),
            lower: 0.0,
            upper: 0.69,
            velocity: 0.2,
        }];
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
