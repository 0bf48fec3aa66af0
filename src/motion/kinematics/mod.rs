//! HSR-B kinematics: forward kinematics, geometric Jacobian and whole-body IK.
//!
//! Pure nalgebra + urdf-rs; no DDS.
//!
//! # Joint order and frames
//!
//! The *whole-body* vector [`WholeBody`] (`nalgebra::SVector<f64, 8>`) is, in this order
//! ([`WHOLE_BODY_JOINTS`]):
//!
//! | index | joint | unit | meaning |
//! |---|---|---|---|
//! | 0 | `odom_x` | m | base_footprint x in `odom` |
//! | 1 | `odom_y` | m | base_footprint y in `odom` |
//! | 2 | `odom_t` | rad | base_footprint yaw in `odom` (about odom z) |
//! | 3 | `arm_lift_joint` | m | prismatic |
//! | 4 | `arm_flex_joint` | rad | |
//! | 5 | `arm_roll_joint` | rad | |
//! | 6 | `wrist_flex_joint` | rad | |
//! | 7 | `wrist_roll_joint` | rad | |
//!
//! `odom_x/odom_y/odom_t` are the omni base controller's virtual joints (the planar pose
//! of `base_footprint` in `odom`); they are not in the URDF. The arm part is read from
//! the URDF. `base_link` coincides with `base_footprint` (fixed joint, identity).
//!
//! * [`HsrKinematics::hand_pose_in_base`]: `hand_palm_link` in `base_footprint`.
//! * [`HsrKinematics::hand_pose`]: `hand_palm_link` in `odom`
//!   = `Trans(x, y, 0) · Rz(t) · hand_pose_in_base`.
//! * [`HsrKinematics::jacobian`]: geometric Jacobian of `hand_palm_link`'s origin, rows
//!   `[v; ω]` (linear then angular velocity), both expressed in `odom`, columns in
//!   [`WHOLE_BODY_JOINTS`] order.
//!
//! `hand_palm_link` axes: +z is the approach direction (out of the palm between the
//! fingers), the fingers close along ±y (they rotate about x), so an object held in the
//! gripper has its long/"up" axis along **+x** ([`HAND_UP_AXIS`]). At the all-zero pose the
//! hand points at the ceiling (+z up) and its +x points backwards (base −x); at the HSR's
//! usual carrying pose (`arm_flex = 0`, `wrist_flex = −π/2`) +x points straight up.

mod chain;
mod ik;
mod start_table;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix6x5, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

pub use chain::SENSOR_FRAME;
pub(crate) use ik::wrist_flipped;
pub use ik::{IkError, IkOptions, IkSolution, IkTarget, OrientationGoal};

use crate::motion::limits::{JointLimit, CONTROLLER_VELOCITY_CAP};

/// Base virtual joints (not in the URDF), whole-body indices 0..3.
pub const BASE_JOINTS: [&str; 3] = ["odom_x", "odom_y", "odom_t"];
/// Arm joints in chain order, whole-body indices 3..8 (this is also the order of the
/// `arm_trajectory_controller`).
pub const ARM_JOINTS: [&str; 5] = [
    "arm_lift_joint",
    "arm_flex_joint",
    "arm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
];
/// All joints of [`WholeBody`], in order.
pub const WHOLE_BODY_JOINTS: [&str; 8] = [
    "odom_x",
    "odom_y",
    "odom_t",
    "arm_lift_joint",
    "arm_flex_joint",
    "arm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
];
/// Root frame of the URDF chain (the robot's base frame).
pub const BASE_FRAME: &str = "base_footprint";
/// The end effector frame.
pub const HAND_FRAME: &str = "hand_palm_link";
/// The axis of `hand_palm_link` (in hand coordinates) that is "up" for an object held in
/// the gripper (see the module docs): used by [`OrientationGoal::Upright`].
pub const HAND_UP_AXIS: Vector3<f64> = Vector3::new(1.0, 0.0, 0.0);
/// Index of the first arm joint in [`WholeBody`].
pub const ARM_OFFSET: usize = 3;

/// Whole-body joint vector, order [`WHOLE_BODY_JOINTS`].
pub type WholeBody = SVector<f64, 8>;
/// Whole-body geometric Jacobian (6 × 8), rows `[v; ω]` in `odom`.
pub type Matrix6x8 = SMatrix<f64, 6, 8>;

/// Default velocity limits of the base virtual joints: 0.2 m/s, 0.2 m/s, 0.5 rad/s.
pub const DEFAULT_BASE_VELOCITY: [f64; 3] = [0.2, 0.2, 0.5];

/// Builds a whole-body vector from base pose and arm joints.
pub fn whole_body(base: [f64; 3], arm: [f64; 5]) -> WholeBody {
    WholeBody::from_iterator(base.into_iter().chain(arm))
}

/// The arm part (`arm_lift_joint..wrist_roll_joint`) of a whole-body vector.
pub fn arm_of(q: &WholeBody) -> [f64; 5] {
    [q[3], q[4], q[5], q[6], q[7]]
}

/// The base part (`odom_x, odom_y, odom_t`) of a whole-body vector.
pub fn base_of(q: &WholeBody) -> [f64; 3] {
    [q[0], q[1], q[2]]
}

/// Pose of `base_footprint` in `odom` for base virtual joints `(x, y, yaw)`.
pub fn base_pose(base: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(base[0], base[1], 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), base[2]),
    )
}

/// A joint axis in some frame: (unit direction, a point on the axis).
type JointAxis = (Vector3<f64>, Vector3<f64>);

/// Errors while building the kinematic model.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot parse URDF: {0}")]
    Urdf(#[from] urdf_rs::UrdfError),
    #[error("URDF has no link {0:?}")]
    MissingLink(String),
    #[error("no usable chain base_footprint → hand_palm_link: {0}")]
    NoChain(String),
    #[error("URDF joint {joint:?}: {reason}")]
    BadJoint { joint: String, reason: String },
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
}

/// HSR-B kinematic model: the URDF arm chain plus the planar base.
///
/// Cheap to clone; FK and Jacobian do not allocate.
#[derive(Debug, Clone)]
pub struct HsrKinematics {
    chain: chain::Chain,
    base_velocity: [f64; 3],
    revolute_velocity_cap: f64,
    /// Derived from the three above (kept in step by the constructors and setters).
    limits: [JointLimit; 8],
    /// The IK's cold-start table, built from `chain` on first use (shared by clones).
    starts: std::sync::OnceLock<std::sync::Arc<start_table::StartTable>>,
}

impl HsrKinematics {
    /// Builds the model from URDF text (the project's `urdf/hsrb.urdf`, the official
    /// `hsrb4s.urdf`, or `/robot_description`). Mesh references are never resolved.
    ///
    /// # Errors
    /// [`KinematicsError`] if the text is not a URDF or has no usable
    /// `base_footprint → hand_palm_link` chain with the five [`ARM_JOINTS`].
    pub fn from_urdf_str(urdf: &str) -> Result<Self, KinematicsError> {
        let robot = urdf_rs::read_from_string(urdf)?;
        Self::from_robot(&robot)
    }

    /// Builds the model from a URDF file.
    ///
    /// # Errors
    /// [`KinematicsError::Io`] if the file cannot be read, else as [`Self::from_urdf_str`].
    pub fn from_urdf_file(path: &Path) -> Result<Self, KinematicsError> {
        let text = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text)
    }

    /// Builds the model from an already parsed URDF.
    ///
    /// # Errors
    /// As [`Self::from_urdf_str`].
    pub fn from_robot(robot: &urdf_rs::Robot) -> Result<Self, KinematicsError> {
        let chain = chain::extract(robot)?;
        let limits = Self::compute_limits(&chain, DEFAULT_BASE_VELOCITY, CONTROLLER_VELOCITY_CAP);
        Ok(Self {
            chain,
            base_velocity: DEFAULT_BASE_VELOCITY,
            revolute_velocity_cap: CONTROLLER_VELOCITY_CAP,
            limits,
            starts: std::sync::OnceLock::new(),
        })
    }

    /// The project's own model, `urdf/hsrb.urdf`, compiled in ([`DEFAULT_URDF`]).
    ///
    /// # Panics
    /// Only if the compiled-in `urdf/hsrb.urdf` were invalid — a build defect that the
    /// unit tests rule out; no run-time input can trigger it.
    pub fn default_model() -> Self {
        Self::from_urdf_str(DEFAULT_URDF)
            .unwrap_or_else(|e| panic!("the compiled-in urdf/hsrb.urdf is invalid: {e}"))
    }

    /// Sets the velocity limits of the base virtual joints (m/s, m/s, rad/s).
    ///
    /// # Errors
    /// [`KinematicsError::InvalidConfig`] unless all three are positive and finite.
    pub fn with_base_velocity_limits(mut self, v: [f64; 3]) -> Result<Self, KinematicsError> {
        if v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
            return Err(KinematicsError::InvalidConfig(format!(
                "base velocity limits must be positive and finite, got {v:?}"
            )));
        }
        self.base_velocity = v;
        self.limits = Self::compute_limits(&self.chain, v, self.revolute_velocity_cap);
        Ok(self)
    }

    /// Sets the velocity cap applied to revolute arm joints (rad/s; default 1.0).
    ///
    /// # Errors
    /// [`KinematicsError::InvalidConfig`] unless the cap is positive.
    pub fn with_revolute_velocity_cap(mut self, cap: f64) -> Result<Self, KinematicsError> {
        if cap.is_nan() || cap <= 0.0 {
            return Err(KinematicsError::InvalidConfig(format!(
                "velocity cap must be positive, got {cap}"
            )));
        }
        self.revolute_velocity_cap = cap;
        self.limits = Self::compute_limits(&self.chain, self.base_velocity, cap);
        Ok(self)
    }

    /// The IK's cold-start table (built on the first cold solve, ~0.1 ms).
    fn start_table(&self) -> &start_table::StartTable {
        self.starts
            .get_or_init(|| std::sync::Arc::new(start_table::StartTable::build(self)))
    }

    /// Limits of all eight whole-body joints, in [`WHOLE_BODY_JOINTS`] order.
    pub fn limits(&self) -> &[JointLimit; 8] {
        &self.limits
    }

    /// The whole-body limits from the chain, the base velocities and the revolute cap.
    fn compute_limits(
        chain: &chain::Chain,
        base_velocity: [f64; 3],
        revolute_velocity_cap: f64,
    ) -> [JointLimit; 8] {
        std::array::from_fn(|i| {
            if i < ARM_OFFSET {
                JointLimit::unbounded(BASE_JOINTS[i], base_velocity[i])
            } else {
                let j = &chain.joints[i - ARM_OFFSET];
                let velocity = match j.motion {
                    chain::Motion::Revolute => j.velocity.min(revolute_velocity_cap),
                    chain::Motion::Prismatic => j.velocity,
                };
                JointLimit {
                    name: ARM_JOINTS[i - ARM_OFFSET].to_string(),
                    lower: j.lower,
                    upper: j.upper,
                    velocity,
                    urdf_velocity: Some(j.velocity),
                    effort: Some(j.effort),
                }
            }
        })
    }

    /// A uniformly random whole-body configuration: arm joints within their position
    /// limits, base x and y in `[-base_xy, base_xy]` m, yaw in `[-π, π)` (tests, benchmarks).
    pub fn random_configuration(&self, rng: &mut crate::rng::Rng, base_xy: f64) -> WholeBody {
        let l = self.limits();
        WholeBody::from_fn(|i, _| match i {
            0 | 1 => rng.range(-base_xy, base_xy),
            2 => rng.range(-std::f64::consts::PI, std::f64::consts::PI),
            _ => rng.range(l[i].lower, l[i].upper),
        })
    }

    /// Position bounds `(lower, upper)` of the whole-body joints.
    pub fn position_bounds(&self) -> (WholeBody, WholeBody) {
        let l = self.limits();
        (
            WholeBody::from_fn(|i, _| l[i].lower),
            WholeBody::from_fn(|i, _| l[i].upper),
        )
    }

    /// `q` clamped into the position limits.
    pub fn clamp_to_limits(&self, q: &WholeBody) -> WholeBody {
        let (lo, hi) = self.position_bounds();
        WholeBody::from_fn(|i, _| q[i].clamp(lo[i], hi[i]))
    }

    /// `true` if every joint of `q` is finite and within its limits (`tol` of slack).
    pub fn within_limits(&self, q: &WholeBody, tol: f64) -> bool {
        let l = self.limits();
        q.iter()
            .zip(l.iter())
            .all(|(v, lim)| v.is_finite() && lim.contains(*v, tol))
    }

    /// `hand_palm_link` in `base_footprint` for arm joints in [`ARM_JOINTS`] order.
    pub fn hand_pose_in_base(&self, arm: &[f64; 5]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (j, &q) in self.chain.joints.iter().zip(arm) {
            t = t * j.pre * j.motion_transform(q);
        }
        t * self.chain.tip
    }

    /// The frames of the arm in `base_footprint`: each arm joint's frame after its motion
    /// ([`ARM_JOINTS`] order: `arm_lift_link`, `arm_flex_link`, `arm_roll_link`,
    /// `wrist_flex_link`, the wrist roll's frame) and `hand_palm_link` last. The collision
    /// model places its capsules on them.
    pub fn arm_link_frames(&self, arm: &[f64; 5]) -> [Isometry3<f64>; 6] {
        let mut out = [Isometry3::identity(); 6];
        let mut t = Isometry3::identity();
        for ((j, &q), o) in self.chain.joints.iter().zip(arm).zip(out.iter_mut()) {
            t = t * j.pre * j.motion_transform(q);
            *o = t;
        }
        out[5] = t * self.chain.tip;
        out
    }

    /// `hand_palm_link` in `odom` for a whole-body configuration.
    pub fn hand_pose(&self, q: &WholeBody) -> Isometry3<f64> {
        base_pose(&base_of(q)) * self.hand_pose_in_base(&arm_of(q))
    }

    /// The wrist force/torque sensor's frame (`wrist_ft_sensor_frame`) in `odom`, if the
    /// URDF has it between the wrist and the hand.
    pub fn sensor_pose(&self, q: &WholeBody) -> Option<Isometry3<f64>> {
        let s = self.chain.sensor_to_hand?;
        Some(self.hand_pose(q) * s.inverse())
    }

    /// Hand pose in `base_footprint` and, per arm joint, its axis (unit) and a point on it,
    /// both in `base_footprint`.
    fn arm_frames(&self, arm: &[f64; 5]) -> (Isometry3<f64>, [JointAxis; 5]) {
        let mut t = Isometry3::identity();
        let mut axes = [(Vector3::zeros(), Vector3::zeros()); 5];
        for ((j, &q), out) in self.chain.joints.iter().zip(arm).zip(axes.iter_mut()) {
            t *= j.pre;
            *out = (t.rotation * j.axis.into_inner(), t.translation.vector);
            t *= j.motion_transform(q);
        }
        (t * self.chain.tip, axes)
    }

    /// Geometric Jacobian (6 × 5) of `hand_palm_link` w.r.t. the arm joints, rows `[v; ω]`
    /// expressed in `base_footprint`.
    pub fn arm_jacobian(&self, arm: &[f64; 5]) -> Matrix6x5<f64> {
        let (hand, axes) = self.arm_frames(arm);
        let p = hand.translation.vector;
        let mut jac = Matrix6x5::zeros();
        for (i, (a, o)) in axes.iter().enumerate() {
            self.fill_column(&mut jac.column_mut(i), i, a, o, &p);
        }
        jac
    }

    fn fill_column<S>(
        &self,
        col: &mut nalgebra::Matrix<f64, nalgebra::U6, nalgebra::U1, S>,
        i: usize,
        a: &Vector3<f64>,
        o: &Vector3<f64>,
        p: &Vector3<f64>,
    ) where
        S: nalgebra::StorageMut<f64, nalgebra::U6, nalgebra::U1>,
    {
        match self.chain.joints[i].motion {
            chain::Motion::Prismatic => {
                col.fixed_rows_mut::<3>(0).copy_from(a);
                col.fixed_rows_mut::<3>(3).fill(0.0);
            }
            chain::Motion::Revolute => {
                col.fixed_rows_mut::<3>(0).copy_from(&a.cross(&(p - o)));
                col.fixed_rows_mut::<3>(3).copy_from(a);
            }
        }
    }

    /// A conservative reach test: `false` only if no arm configuration within the limits
    /// (base locked at `base` when `Some`, free planar base otherwise) can put the hand at
    /// `p` (in `odom`). Uses the chain read from the URDF: whatever the joints after
    /// `arm_lift_joint` do, the hand stays within the sum of their link offsets of the
    /// `arm_flex_joint` origin, which slides on a segment as the lift moves.
    pub fn may_reach(&self, p: &Vector3<f64>, base: Option<&[f64; 3]>) -> bool {
        let j = &self.chain.joints;
        let flex_origin = |lift: f64| {
            (j[0].pre * j[0].motion_transform(lift) * j[1].pre)
                .translation
                .vector
        };
        let (a, b) = (flex_origin(j[0].lower), flex_origin(j[0].upper));
        let radius: f64 = j[2..]
            .iter()
            .map(|jj| jj.pre.translation.vector.norm())
            .sum::<f64>()
            + self.chain.tip.translation.vector.norm();
        let margin = 1e-6 + 1e-9 * radius;
        match base {
            Some(base) => {
                let pb = base_pose(base).inverse_transform_point(&nalgebra::Point3::from(*p));
                let ab = b - a;
                let t = if ab.norm_squared() > 0.0 {
                    ((pb.coords - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (pb.coords - (a + ab * t)).norm() <= radius + margin
            }
            None => {
                // the planar base moves in x, y and yaw: only the height is bounded
                p.z >= a.z.min(b.z) - radius - margin && p.z <= a.z.max(b.z) + radius + margin
            }
        }
    }

    /// Singular values (descending) of the 6 × 5 arm Jacobian ([`Self::arm_jacobian`]):
    /// the smallest one measures how close the arm is to a singularity (the original
    /// executor hands motion to the base below 0.12). NaN for non-finite input.
    pub fn arm_singular_values(&self, arm: &[f64; 5]) -> nalgebra::Vector5<f64> {
        if !arm.iter().all(|v| v.is_finite()) {
            return nalgebra::Vector5::repeat(f64::NAN);
        }
        self.arm_jacobian(arm).svd(false, false).singular_values
    }

    /// Hand pose in `odom` and the whole-body geometric Jacobian at `q`.
    pub fn pose_and_jacobian(&self, q: &WholeBody) -> (Isometry3<f64>, Matrix6x8) {
        let base = base_pose(&base_of(q));
        let (hand_b, axes) = self.arm_frames(&arm_of(q));
        let hand = base * hand_b;
        let p = hand.translation.vector;
        let mut jac = Matrix6x8::zeros();
        jac[(0, 0)] = 1.0;
        jac[(1, 1)] = 1.0;
        // yaw about odom z through the base origin (x, y, 0)
        jac[(0, 2)] = -(p.y - q[1]);
        jac[(1, 2)] = p.x - q[0];
        jac[(5, 2)] = 1.0;
        for (i, (a, o)) in axes.iter().enumerate() {
            let a_w = base.rotation * a;
            let o_w = base * nalgebra::Point3::from(*o);
            self.fill_column(
                &mut jac.column_mut(ARM_OFFSET + i),
                i,
                &a_w,
                &o_w.coords,
                &p,
            );
        }
        (hand, jac)
    }

    /// Geometric Jacobian (6 × 8) of `hand_palm_link` in `odom` w.r.t. all whole-body joints.
    pub fn jacobian(&self, q: &WholeBody) -> Matrix6x8 {
        self.pose_and_jacobian(q).1
    }
}

/// The project's URDF, compiled in.
pub const DEFAULT_URDF: &str = include_str!("../../../urdf/hsrb.urdf");

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) const OFFICIAL_URDF: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/reference/hsrb_description/hsrb4s.urdf"
    );

    /// The official model; fails the test (does not skip) if the reference is missing.
    pub(crate) fn official() -> HsrKinematics {
        let path = Path::new(OFFICIAL_URDF);
        assert!(
            path.is_file(),
            "reference URDF missing: {} (the tests need ../shared/reference)",
            path.display()
        );
        match HsrKinematics::from_urdf_file(path) {
            Ok(k) => k,
            Err(e) => panic!("official URDF did not load: {e}"),
        }
    }

    fn rot_dist(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
        a.rotation.angle_to(&b.rotation)
    }

    #[test]
    fn zero_pose_matches_spec() {
        for k in [HsrKinematics::default_model(), official()] {
            let t = k.hand_pose_in_base(&[0.0; 5]);
            let p = t.translation.vector;
            assert!(
                (p - Vector3::new(0.158, 0.078, 0.8255)).norm() < 1e-6,
                "{p}"
            );
            let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
            assert!(t.rotation.angle_to(&rz) < 1e-6);
            // the whole-body pose at the odom origin is the same
            let q = WholeBody::zeros();
            assert!((k.hand_pose(&q).translation.vector - p).norm() < 1e-12);
        }
    }

    #[test]
    fn official_urdf_loads_and_limits_match_spec() {
        let text = std::fs::read_to_string(OFFICIAL_URDF)
            .unwrap_or_else(|e| panic!("reference URDF missing ({OFFICIAL_URDF}): {e}"));
        let robot = urdf_rs::read_from_string(&text).expect("official URDF parses");
        // 47 <joint> elements (62 `<joint` tags counting transmission/plugin references)
        assert_eq!(robot.joints.len(), 47);
        let ours = HsrKinematics::default_model();
        let theirs = official();
        assert_eq!(ours.limits(), theirs.limits());
        let l = ours.limits();
        let names: Vec<&str> = l.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, WHOLE_BODY_JOINTS);
        let expect = [
            (0.0, 0.69, 0.2, 0.2),
            (-2.62, 0.0, 1.2, 1.0),
            (-2.09, 3.84, 2.0, 1.0),
            (-1.92, 1.22, 1.5, 1.0),
            (-1.92, 3.67, 1.5, 1.0),
        ];
        for (lim, (lo, hi, urdf_v, v)) in l[ARM_OFFSET..].iter().zip(expect) {
            assert_eq!((lim.lower, lim.upper), (lo, hi), "{}", lim.name);
            assert_eq!(lim.urdf_velocity, Some(urdf_v), "{}", lim.name);
            assert_eq!(lim.velocity, v, "{}", lim.name);
        }
        assert_eq!(l[0].velocity, 0.2);
        assert_eq!(l[2].velocity, 0.5);
        assert!(l[0].lower.is_infinite() && l[2].upper.is_infinite());
        assert_eq!(l[ARM_OFFSET].effort, Some(300.0));
    }

    #[test]
    fn fk_matches_official_urdf() {
        let ours = HsrKinematics::default_model();
        let theirs = official();
        let mut rng = crate::rng::Rng::from_state(0x5EED_0001);
        for _ in 0..1000 {
            let q = ours.random_configuration(&mut rng, 2.0);
            let a = ours.hand_pose(&q);
            let b = theirs.hand_pose(&q);
            let dp = (a.translation.vector - b.translation.vector).norm();
            assert!(dp < 1e-9, "position differs by {dp} at {q}");
            assert!(rot_dist(&a, &b) < 1e-9, "rotation differs at {q}");
            let ab = ours.hand_pose_in_base(&arm_of(&q));
            let bb = theirs.hand_pose_in_base(&arm_of(&q));
            assert!((ab.translation.vector - bb.translation.vector).norm() < 1e-9);
            assert!(rot_dist(&ab, &bb) < 1e-9);
        }
    }

    #[test]
    fn the_wrist_sensor_frame_matches_the_official_urdf() {
        let ours = HsrKinematics::default_model();
        let theirs = official();
        let mut rng = crate::rng::Rng::from_state(11);
        for _ in 0..100 {
            let q = ours.random_configuration(&mut rng, 1.0);
            let (a, b) = (
                ours.sensor_pose(&q).unwrap(),
                theirs.sensor_pose(&q).unwrap(),
            );
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
            assert!(rot_dist(&a, &b) < 1e-9);
        }
        // the sensor's z points from the hand back to the wrist: flipped against the hand's
        let q = WholeBody::zeros();
        let (s, h) = (ours.sensor_pose(&q).unwrap(), ours.hand_pose(&q));
        assert!(((s.rotation * Vector3::z()).dot(&(h.rotation * Vector3::z())) + 1.0).abs() < 1e-9);
        // wrist_roll_link is 0.0735 along the sensor's z, the palm (0.012, 0, 0.1405) from it
        let d = (h.translation.vector - s.translation.vector).norm();
        assert!((d - 0.012f64.hypot(0.1405 - 0.0735)).abs() < 1e-9, "{d}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let k = HsrKinematics::default_model();
        let mut rng = crate::rng::Rng::from_state(7);
        let h = 1e-6;
        for _ in 0..200 {
            let q = k.random_configuration(&mut rng, 1.0);
            let (pose, jac) = k.pose_and_jacobian(&q);
            assert!((pose.translation.vector - k.hand_pose(&q).translation.vector).norm() < 1e-12);
            assert_eq!(jac, k.jacobian(&q));
            for c in 0..8 {
                let mut qp = q;
                let mut qm = q;
                qp[c] += h;
                qm[c] -= h;
                let (tp, tm) = (k.hand_pose(&qp), k.hand_pose(&qm));
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                let jv = jac.fixed_view::<3, 1>(0, c).into_owned();
                let jw = jac.fixed_view::<3, 1>(3, c).into_owned();
                assert!((v - jv).norm() < 1e-6, "linear column {c}: {v} vs {jv}");
                assert!((w - jw).norm() < 1e-6, "angular column {c}: {w} vs {jw}");
            }
            // the arm Jacobian is the same thing in base_footprint
            let ja = k.arm_jacobian(&arm_of(&q));
            let r = base_pose(&base_of(&q)).rotation.to_rotation_matrix();
            for c in 0..5 {
                let col = jac.column(ARM_OFFSET + c);
                let v = r * ja.fixed_view::<3, 1>(0, c).into_owned();
                let w = r * ja.fixed_view::<3, 1>(3, c).into_owned();
                assert!((v - col.fixed_rows::<3>(0)).norm() < 1e-12);
                assert!((w - col.fixed_rows::<3>(3)).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn hand_up_axis_is_up_in_carry_pose() {
        let k = HsrKinematics::default_model();
        let t = k.hand_pose_in_base(&[0.2, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0]);
        let up = t.rotation * HAND_UP_AXIS;
        assert!((up - Vector3::z()).norm() < 1e-9, "{up}");
        let approach = t.rotation * Vector3::z();
        assert!((approach - Vector3::x()).norm() < 1e-9, "{approach}");
    }

    #[test]
    fn arm_singular_values_behave() {
        let k = HsrKinematics::default_model();
        let sv = k.arm_singular_values(&[0.2, -0.5, 0.0, -1.0, 0.0]);
        assert!(sv[4] > 0.0 && sv[0] >= sv[4]);
        // wrist_flex = 0 lines up arm_roll and wrist_roll: singular
        let sv0 = k.arm_singular_values(&[0.2, -0.5, 0.0, 0.0, 0.0]);
        assert!(sv0[4] < 1e-9, "{sv0}");
        assert!(k.arm_singular_values(&[f64::NAN, 0.0, 0.0, 0.0, 0.0])[0].is_nan());
    }

    #[test]
    fn bad_urdf_is_an_error_not_a_panic() {
        assert!(HsrKinematics::from_urdf_str("not xml").is_err());
        assert!(matches!(
            HsrKinematics::from_urdf_str(
                r#"<robot name="x"><link name="base_footprint"/></robot>"#
            ),
            Err(KinematicsError::MissingLink(_))
        ));
        // chain without the arm joints
        let text = r#"<robot name="x"><link name="base_footprint"/><link name="hand_palm_link"/>
            <joint name="j" type="fixed"><parent link="base_footprint"/><child link="hand_palm_link"/></joint></robot>"#;
        assert!(matches!(
            HsrKinematics::from_urdf_str(text),
            Err(KinematicsError::NoChain(_))
        ));
        assert!(matches!(
            HsrKinematics::from_urdf_file(Path::new("/nonexistent/hsrb.urdf")),
            Err(KinematicsError::Io { .. })
        ));
        assert!(HsrKinematics::default_model()
            .with_base_velocity_limits([0.2, f64::NAN, 0.5])
            .is_err());
    }
}
