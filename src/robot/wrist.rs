//! The fake robot's wrist force/torque sensor: what the held object and the receiver do to
//! the hand, in the sensor's frame, with a bias and Gaussian noise.
//!
//! `F = Rᵀ (m (g − a) + F_receiver) + b + n`: `R` the sensor frame in the world (forward
//! kinematics), `m` the carried mass, `a` the hand's acceleration, `b` the bias, `n` noise.

use nalgebra::{UnitQuaternion, Vector3};

use crate::{handover::payload::GRAVITY, rng::Rng};

/// Sensor properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristSettings {
    /// Bias in the sensor frame (N).
    pub bias: Vector3<f64>,
    /// Noise per axis (N).
    pub noise: f64,
}

impl Default for WristSettings {
    fn default() -> Self {
        WristSettings {
            bias: Vector3::new(0.8, -0.5, 2.0),
            noise: 0.5,
        }
    }
}

/// The sensor with its noise generator.
#[derive(Debug, Clone)]
pub struct WristSensor {
    pub settings: WristSettings,
    rng: Rng,
}

impl WristSensor {
    pub fn new(settings: WristSettings, seed: u64) -> WristSensor {
        WristSensor {
            settings,
            rng: Rng::new(seed),
        }
    }

    /// The noise-free reading.
    pub fn ideal(
        &self,
        rotation: &UnitQuaternion<f64>,
        acceleration: &Vector3<f64>,
        mass: f64,
        external: &Vector3<f64>,
    ) -> Vector3<f64> {
        rotation.inverse() * ((GRAVITY - acceleration) * mass + external) + self.settings.bias
    }

    /// One noisy reading.
    pub fn measure(
        &mut self,
        rotation: &UnitQuaternion<f64>,
        acceleration: &Vector3<f64>,
        mass: f64,
        external: &Vector3<f64>,
    ) -> Vector3<f64> {
        let n = self.settings.noise;
        let noise = Vector3::new(self.rng.normal(), self.rng.normal(), self.rng.normal()) * n;
        self.ideal(rotation, acceleration, mass, external) + noise
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_appears_in_the_sensor_frame() {
        let s = WristSensor::new(
            WristSettings {
                bias: Vector3::zeros(),
                noise: 0.0,
            },
            1,
        );
        let flipped = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let f = s.ideal(&flipped, &Vector3::zeros(), 1.0, &Vector3::zeros());
        assert!((f - Vector3::new(0.0, 0.0, 9.80665)).norm() < 1e-9);
        // a receiver lifting the object's weight off cancels it
        let lift = -GRAVITY;
        assert!(s.ideal(&flipped, &Vector3::zeros(), 1.0, &lift).norm() < 1e-9);
    }
}
