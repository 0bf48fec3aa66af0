//! `geometry_msgs`: points, vectors, poses, wrenches, twists, transforms.

use serde::{Deserialize, Serialize};

use crate::std_msgs::Header;

/// `geometry_msgs/msg/Point`: a position (m).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Point {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// z (m).
    pub z: f64,
}

impl Point {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// `[x, y, z]`.
    pub const fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl From<[f64; 3]> for Point {
    fn from([x, y, z]: [f64; 3]) -> Self {
        Self { x, y, z }
    }
}

impl_ros_message!(
    Point,
    "geometry_msgs",
    "msg",
    "Point",
    "float64 x\nfloat64 y\nfloat64 z\n",
    []
);

/// `geometry_msgs/msg/Point32`: a position in single precision (m).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Point32 {
    /// x (m).
    pub x: f32,
    /// y (m).
    pub y: f32,
    /// z (m).
    pub z: f32,
}

impl_ros_message!(
    Point32,
    "geometry_msgs",
    "msg",
    "Point32",
    "float32 x\nfloat32 y\nfloat32 z\n",
    []
);

/// `geometry_msgs/msg/Quaternion`: an orientation (x, y, z, w).
///
/// Like the ROS 2 message (whose `.msg` has the default `w 1`), `Default` is the identity.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A quaternion from its components.
    pub const fn new(x: f64, y: f64, z: f64, w: f64) -> Self {
        Self { x, y, z, w }
    }

    /// Euclidean norm (1 for a valid rotation).
    pub fn norm(&self) -> f64 {
        (self.x * self.x + self.y * self.y + self.z * self.z + self.w * self.w).sqrt()
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl_ros_message!(
    Quaternion,
    "geometry_msgs",
    "msg",
    "Quaternion",
    "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    []
);

/// `geometry_msgs/msg/Pose`: position and orientation.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Pose {
    /// Position (m).
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

impl_ros_message!(
    Pose,
    "geometry_msgs",
    "msg",
    "Pose",
    "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    [Point, Quaternion]
);

/// `geometry_msgs/msg/PoseStamped`: a pose in `header.frame_id` at `header.stamp`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct PoseStamped {
    /// Stamp and frame of the pose.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl_ros_message!(
    PoseStamped,
    "geometry_msgs",
    "msg",
    "PoseStamped",
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
    [Header, Pose]
);

/// `geometry_msgs/msg/Vector3`: a free vector (units depend on use: m, N, N·m, m/s, rad/s).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    /// A vector from its components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// Euclidean norm.
    pub fn norm(&self) -> f64 {
        (self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }
}

impl_ros_message!(
    Vector3,
    "geometry_msgs",
    "msg",
    "Vector3",
    "float64 x\nfloat64 y\nfloat64 z\n",
    []
);

/// `geometry_msgs/msg/Wrench`: force (N) and torque (N·m).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3,
    /// Torque (N·m).
    pub torque: Vector3,
}

impl_ros_message!(
    Wrench,
    "geometry_msgs",
    "msg",
    "Wrench",
    "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
    [Vector3]
);

/// `geometry_msgs/msg/WrenchStamped` (e.g. the HSR's `wrist_wrench/raw`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct WrenchStamped {
    /// Stamp and sensor frame.
    pub header: Header,
    /// The wrench.
    pub wrench: Wrench,
}

impl_ros_message!(
    WrenchStamped,
    "geometry_msgs",
    "msg",
    "WrenchStamped",
    "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
    [Header, Wrench]
);

/// `geometry_msgs/msg/Twist`: linear (m/s) and angular (rad/s) velocity (e.g. `cmd_vel`).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear: Vector3,
    /// Angular velocity (rad/s).
    pub angular: Vector3,
}

impl_ros_message!(
    Twist,
    "geometry_msgs",
    "msg",
    "Twist",
    "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    [Vector3]
);

/// `geometry_msgs/msg/Transform`: translation (m) and rotation.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Transform {
    /// Translation (m).
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

impl_ros_message!(
    Transform,
    "geometry_msgs",
    "msg",
    "Transform",
    "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    [Vector3, Quaternion]
);

/// `geometry_msgs/msg/TransformStamped`: the transform from `header.frame_id` (the parent)
/// to `child_frame_id` at `header.stamp`, as tf2 broadcasts it.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct TransformStamped {
    /// Stamp, and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child frame's pose in the parent frame.
    pub transform: Transform,
}

impl_ros_message!(
    TransformStamped,
    "geometry_msgs",
    "msg",
    "TransformStamped",
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    [Header, Transform]
);

/// `geometry_msgs/msg/PoseWithCovariance`: a pose with its 6x6 covariance.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance of (x, y, z, rot x, rot y, rot z) (m², rad²).
    #[serde(with = "crate::fixed_array")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

impl_ros_message!(
    PoseWithCovariance,
    "geometry_msgs",
    "msg",
    "PoseWithCovariance",
    "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    [Pose]
);

/// `geometry_msgs/msg/TwistWithCovariance`: a twist with its 6x6 covariance.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6x6 covariance of (x, y, z, rot x, rot y, rot z) velocities.
    #[serde(with = "crate::fixed_array")]
    pub covariance: [f64; 36],
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

impl_ros_message!(
    TwistWithCovariance,
    "geometry_msgs",
    "msg",
    "TwistWithCovariance",
    "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    [Twist]
);
