//! `vision_msgs` in the ROS 2 Humble layout (vision_msgs 4.x): detections with hypotheses.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{Pose, PoseWithCovariance, Vector3};
use crate::std_msgs::Header;

/// `vision_msgs/msg/Point2D`: a point in an image (pixels) or plane.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Point2D {
    /// x (pixels, right).
    pub x: f64,
    /// y (pixels, down).
    pub y: f64,
}

impl_ros_message!(
    Point2D,
    "vision_msgs",
    "msg",
    "Point2D",
    "float64 x\nfloat64 y\n",
    []
);

/// `vision_msgs/msg/Pose2D`: a 2-D position and rotation.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct Pose2D {
    /// Position (pixels).
    pub position: Point2D,
    /// Rotation (rad).
    pub theta: f64,
}

impl_ros_message!(
    Pose2D,
    "vision_msgs",
    "msg",
    "Pose2D",
    "vision_msgs/Point2D position\nfloat64 theta\n",
    [Point2D]
);

/// `vision_msgs/msg/BoundingBox2D`: a (rotated) box in an image.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct BoundingBox2D {
    /// Centre and rotation of the box (pixels, rad).
    pub center: Pose2D,
    /// Width (pixels).
    pub size_x: f64,
    /// Height (pixels).
    pub size_y: f64,
}

impl_ros_message!(
    BoundingBox2D,
    "vision_msgs",
    "msg",
    "BoundingBox2D",
    "vision_msgs/Pose2D center\nfloat64 size_x\nfloat64 size_y\n",
    [Pose2D]
);

/// `vision_msgs/msg/BoundingBox3D`: an oriented box in space.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct BoundingBox3D {
    /// Pose of the box centre (m).
    pub center: Pose,
    /// Edge lengths along the box axes (m).
    pub size: Vector3,
}

impl_ros_message!(
    BoundingBox3D,
    "vision_msgs",
    "msg",
    "BoundingBox3D",
    "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size\n",
    [Pose, Vector3]
);

/// `vision_msgs/msg/ObjectHypothesis`: a class and its score.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ObjectHypothesis {
    /// Class identifier (e.g. `"person"`).
    pub class_id: String,
    /// Score / probability, usually `[0, 1]`.
    pub score: f64,
}

impl_ros_message!(
    ObjectHypothesis,
    "vision_msgs",
    "msg",
    "ObjectHypothesis",
    "string class_id\nfloat64 score\n",
    []
);

/// `vision_msgs/msg/ObjectHypothesisWithPose`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct ObjectHypothesisWithPose {
    /// Class and score.
    pub hypothesis: ObjectHypothesis,
    /// Pose of the object, with covariance.
    pub pose: PoseWithCovariance,
}

impl_ros_message!(
    ObjectHypothesisWithPose,
    "vision_msgs",
    "msg",
    "ObjectHypothesisWithPose",
    "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n",
    [ObjectHypothesis, PoseWithCovariance]
);

/// `vision_msgs/msg/Detection2D`: one detected object in an image.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Detection2D {
    /// Stamp and camera frame of the image.
    pub header: Header,
    /// Class hypotheses.
    pub results: Vec<ObjectHypothesisWithPose>,
    /// Bounding box (pixels).
    pub bbox: BoundingBox2D,
    /// Tracking id (may be empty).
    pub id: String,
}

impl_ros_message!(
    Detection2D,
    "vision_msgs",
    "msg",
    "Detection2D",
    "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\nvision_msgs/BoundingBox2D bbox\nstring id\n",
    [Header, ObjectHypothesisWithPose, BoundingBox2D]
);

/// `vision_msgs/msg/Detection2DArray`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Detection2DArray {
    /// Stamp and frame of the image.
    pub header: Header,
    /// The detections.
    pub detections: Vec<Detection2D>,
}

impl_ros_message!(
    Detection2DArray,
    "vision_msgs",
    "msg",
    "Detection2DArray",
    "std_msgs/Header header\nvision_msgs/Detection2D[] detections\n",
    [Header, Detection2D]
);

/// `vision_msgs/msg/Detection3D`: one detected object in space.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Detection3D {
    /// Stamp and frame of the box.
    pub header: Header,
    /// Class hypotheses.
    pub results: Vec<ObjectHypothesisWithPose>,
    /// Bounding box (m, in `header.frame_id`).
    pub bbox: BoundingBox3D,
    /// Tracking id (may be empty).
    pub id: String,
}

impl_ros_message!(
    Detection3D,
    "vision_msgs",
    "msg",
    "Detection3D",
    "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\nvision_msgs/BoundingBox3D bbox\nstring id\n",
    [Header, ObjectHypothesisWithPose, BoundingBox3D]
);

/// `vision_msgs/msg/Detection3DArray`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Detection3DArray {
    /// Stamp and frame.
    pub header: Header,
    /// The detections.
    pub detections: Vec<Detection3D>,
}

impl_ros_message!(
    Detection3DArray,
    "vision_msgs",
    "msg",
    "Detection3DArray",
    "std_msgs/Header header\nvision_msgs/Detection3D[] detections\n",
    [Header, Detection3D]
);
