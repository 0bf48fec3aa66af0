//! What the wrist force/torque sensor should read while nobody touches the object: the
//! held object's weight and inertia in the sensor's current orientation, plus the sensor's
//! bias.
//!
//! `F = Rᵀ m (g − a) + b`: `R` the sensor's orientation in the world, `g` gravity, `a` the
//! hand's acceleration, `m` the object's mass, `b` the sensor bias (force in the sensor
//! frame). `m` and `b` are estimated by recursive least squares over the regressor
//! `[Rᵀ (g − a) | I₃]`: at a fixed orientation only `m Rᵀ g + b` is observable (which is
//! all a prediction at that orientation needs), and as the wrist turns during an approach
//! the mass separates from the bias. The estimate forgets with a time constant, and its
//! covariance is bounded by the prior's (no wind-up while the orientation stays put).

use nalgebra::{Matrix3x4, Matrix4, UnitQuaternion, Vector3, Vector4};

/// Standard gravity in the world frame (m/s²).
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.80665);

/// Settings of the payload estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadSettings {
    /// Prior mass of the held object (kg).
    pub mass: f64,
    /// Standard deviation of the prior mass (kg).
    pub mass_std: f64,
    /// Standard deviation of the prior bias, per axis (N).
    pub bias_std: f64,
    /// Force sensor noise, per axis (N).
    pub noise: f64,
    /// Forgetting time constant (s): older samples count `exp(-age / this)`.
    pub memory: f64,
}

impl Default for PayloadSettings {
    fn default() -> Self {
        PayloadSettings {
            mass: 0.3,
            mass_std: 0.5,
            bias_std: 10.0,
            noise: 0.5,
            memory: 3.0,
        }
    }
}

/// The expected sensor reading and its recursive estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadModel {
    settings: PayloadSettings,
    /// `[m, bx, by, bz]`
    theta: Vector4<f64>,
    p: Matrix4<f64>,
    p_max: Matrix4<f64>,
    last_t: Option<f64>,
}

/// Where the sensor is: its orientation in the world and the hand's acceleration (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorMotion {
    pub rotation: UnitQuaternion<f64>,
    pub acceleration: Vector3<f64>,
    /// Horizontal unit vector in the world from the hand toward the receiver, when known.
    /// A receiver takes the object by pulling it toward themselves or lifting it, so the
    /// pull detector (`release.rs`) does not count a force change that
    /// points back toward the robot (a hold that began before it was armed ending, a push).
    pub toward_receiver: Option<Vector3<f64>>,
}

impl SensorMotion {
    /// The sensor at rest, aligned with the world (a bag replay without kinematics).
    pub fn still() -> SensorMotion {
        SensorMotion {
            rotation: UnitQuaternion::identity(),
            acceleration: Vector3::zeros(),
            toward_receiver: None,
        }
    }
}

fn regressor(m: &SensorMotion) -> Matrix3x4<f64> {
    let w = m.rotation.inverse() * (GRAVITY - m.acceleration);
    let mut a = Matrix3x4::zeros();
    a.set_column(0, &w);
    a[(0, 1)] = 1.0;
    a[(1, 2)] = 1.0;
    a[(2, 3)] = 1.0;
    a
}

impl PayloadModel {
    pub fn new(settings: PayloadSettings) -> PayloadModel {
        let p0 = Matrix4::from_diagonal(&Vector4::new(
            settings.mass_std.powi(2),
            settings.bias_std.powi(2),
            settings.bias_std.powi(2),
            settings.bias_std.powi(2),
        ));
        PayloadModel {
            settings,
            theta: Vector4::new(settings.mass, 0.0, 0.0, 0.0),
            p: p0,
            p_max: p0,
            last_t: None,
        }
    }

    /// The estimated mass (kg) and bias (N).
    pub fn mass(&self) -> f64 {
        self.theta[0]
    }
    pub fn bias(&self) -> Vector3<f64> {
        Vector3::new(self.theta[1], self.theta[2], self.theta[3])
    }

    /// The expected force in the sensor frame.
    pub fn predict(&self, m: &SensorMotion) -> Vector3<f64> {
        regressor(m) * self.theta
    }

    /// How uncertain that expectation is (N, the RMS length of its error, `sqrt(tr(A P Aᵀ))`,
    /// comparable with the length of a residual): small where the model has seen the
    /// sensor, large in an orientation it has not (a wrist turned far from the baseline,
    /// where a wrong mass shows as a force the model cannot yet tell from the bias).
    pub fn uncertainty(&self, m: &SensorMotion) -> f64 {
        let a = regressor(m);
        (a * self.p * a.transpose()).trace().max(0.0).sqrt()
    }

    /// Learns from a reading `force` at time `t` taken while nobody touched the object.
    pub fn update(&mut self, t: f64, m: &SensorMotion, force: &Vector3<f64>) {
        if !(force.iter().all(|v| v.is_finite()) && t.is_finite()) {
            return;
        }
        let dt = self.last_t.map_or(0.0, |t0| (t - t0).max(0.0));
        self.last_t = Some(t);
        // forgetting: inflate the covariance by exp(dt / memory), bounded by the prior
        let grow = (dt / self.settings.memory).exp();
        self.p *= grow;
        for i in 0..4 {
            if self.p[(i, i)] > self.p_max[(i, i)] {
                let k = (self.p_max[(i, i)] / self.p[(i, i)]).sqrt();
                for j in 0..4 {
                    self.p[(i, j)] *= k;
                    self.p[(j, i)] *= k;
                }
            }
        }
        let r = regressor(m);
        let s = r * self.p * r.transpose()
            + nalgebra::Matrix3::identity() * self.settings.noise.powi(2);
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let gain = self.p * r.transpose() * s_inv;
        let innovation = force - r * self.theta;
        self.theta += gain * innovation;
        self.p = (Matrix4::identity() - gain * r) * self.p;
        // keep it symmetric
        self.p = (self.p + self.p.transpose()) * 0.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn mass_and_bias_separate_once_the_wrist_turns() {
        let (m, b) = (1.1, Vector3::new(2.0, -1.0, 4.0));
        let mut model = PayloadModel::new(PayloadSettings::default()); // prior 0.3 kg
        let mut rng = Rng::new(1);
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let motion = SensorMotion {
                rotation: UnitQuaternion::from_euler_angles(0.6 * (t * 2.0).sin(), 0.4 * t, 0.0),
                acceleration: Vector3::new(0.3 * (3.0 * t).cos(), 0.0, 0.1),
                toward_receiver: None,
            };
            let truth = motion.rotation.inverse() * (GRAVITY - motion.acceleration) * m + b;
            let noisy = truth + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
            model.update(t, &motion, &noisy);
        }
        assert!((model.mass() - m).abs() < 0.05, "{}", model.mass());
        assert!((model.bias() - b).norm() < 0.5, "{}", model.bias());
    }

    #[test]
    fn at_one_orientation_the_prediction_is_right_even_with_a_wrong_mass() {
        let mut model = PayloadModel::new(PayloadSettings::default());
        let motion = SensorMotion {
            rotation: UnitQuaternion::from_euler_angles(0.3, -1.2, 0.0),
            acceleration: Vector3::zeros(),
            toward_receiver: None,
        };
        let truth = motion.rotation.inverse() * GRAVITY * 1.0 + Vector3::new(0.5, 0.5, -3.0);
        for k in 0..50 {
            model.update(k as f64 * 0.01, &motion, &truth);
        }
        assert!((model.predict(&motion) - truth).norm() < 0.05);
        model.update(1.0, &motion, &Vector3::new(f64::NAN, 0.0, 0.0));
        assert!(model.mass().is_finite());
    }
}
