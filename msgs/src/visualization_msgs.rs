//! `visualization_msgs` (Humble layout, with textures and embedded meshes): Marker, MarkerArray.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::geometry_msgs::{Point, Pose, Vector3};
use crate::sensor_msgs::CompressedImage;
use crate::std_msgs::{ColorRGBA, Header};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Default)]
pub struct UVCoordinate {
    /// u, `[0, 1]`.
    pub u: f32,
    /// v, `[0, 1]`.
    pub v: f32,
}

impl_ros_message!(
    UVCoordinate,
    "visualization_msgs",
    "msg",
    "UVCoordinate",
    "float32 u\nfloat32 v\n",
    []
);

/// `visualization_msgs/msg/MeshFile`: an embedded mesh file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct MeshFile {
    /// File name (its extension tells the format).
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}

impl_ros_message!(
    MeshFile,
    "visualization_msgs",
    "msg",
    "MeshFile",
    "string filename\nuint8[] data\n",
    []
);

/// `visualization_msgs/msg/Marker`: a shape for RViz.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct Marker {
    /// Frame and stamp of the pose and points.
    pub header: Header,
    /// Namespace; (`ns`, `id`) identifies the marker.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape ([`Self::ARROW`] … [`Self::TRIANGLE_LIST`]).
    pub r#type: i32,
    /// [`Self::ADD`] (= MODIFY), [`Self::DELETE`] or [`Self::DELETEALL`].
    pub action: i32,
    /// Pose of the shape (m).
    pub pose: Pose,
    /// Size (m); for LINE_STRIP / LINE_LIST only `scale.x` (line width) is used.
    pub scale: Vector3,
    /// Colour (`a` must be > 0 to be visible).
    pub color: ColorRGBA,
    /// How long the marker lives; zero = forever.
    pub lifetime: Duration,
    /// Whether to re-transform into the frame every update.
    pub frame_locked: bool,
    /// Points of line, list and point shapes (m, in the marker's frame).
    pub points: Vec<Point>,
    /// Per-point colours (empty or one per point).
    pub colors: Vec<ColorRGBA>,
    /// Texture resource URI (for TRIANGLE_LIST).
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates (one per point).
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text of TEXT_VIEW_FACING markers.
    pub text: String,
    /// Mesh resource URI of MESH_RESOURCE markers.
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Whether to use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_STRIP: i32 = 4;
    pub const LINE_LIST: i32 = 5;
    pub const CUBE_LIST: i32 = 6;
    pub const SPHERE_LIST: i32 = 7;
    pub const POINTS: i32 = 8;
    pub const TEXT_VIEW_FACING: i32 = 9;
    pub const MESH_RESOURCE: i32 = 10;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ADD: i32 = 0;
    pub const MODIFY: i32 = 0;
    pub const DELETE: i32 = 2;
    pub const DELETEALL: i32 = 3;
}

impl_ros_message!(
    Marker,
    "visualization_msgs",
    "msg",
    "Marker",
    "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
    [Header, Pose, Vector3, ColorRGBA, Duration, Point, CompressedImage, UVCoordinate, MeshFile]
);

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

impl_ros_message!(
    MarkerArray,
    "visualization_msgs",
    "msg",
    "MarkerArray",
    "visualization_msgs/Marker[] markers\n",
    [Marker]
);
