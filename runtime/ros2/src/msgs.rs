//! The ROS 2 messages the node reads and writes, as plain structs whose serde order is the
//! order of the fields in the `.msg` files of ROS 2 Kilted (std_msgs, builtin_interfaces,
//! geometry_msgs, visualization_msgs, sensor_msgs 5.5) and vision_msgs 4.x. CDR, which DDS
//! carries, has no field names: the bytes are the fields in declaration order, aligned, so the
//! order here is the contract. scripts/check-ros2.sh pins each type's bytes against rclpy's
//! `serialize_message` (and Detection3DArray against cyclonedds, there being no vision_msgs
//! wheel for rclpy).

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

/// builtin_interfaces/msg/Time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

/// builtin_interfaces/msg/Duration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

/// std_msgs/msg/Header.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was captured.
    pub stamp: Time,
    /// The coordinate frame the data is in.
    pub frame_id: String,
}

/// std_msgs/msg/ColorRGBA.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red, 0 to 1.
    pub r: f32,
    /// Green, 0 to 1.
    pub g: f32,
    /// Blue, 0 to 1.
    pub b: f32,
    /// Opacity, 0 to 1.
    pub a: f32,
}

/// geometry_msgs/msg/Point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// z, metres.
    pub z: f64,
}

/// geometry_msgs/msg/Vector3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// geometry_msgs/msg/Quaternion (ROS's default is the identity, w = 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// geometry_msgs/msg/Pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// geometry_msgs/msg/PoseStamped.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Frame and stamp.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// geometry_msgs/msg/PoseWithCovariance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance (x, y, z, rotations about x, y, z).
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance { pose: Pose::default(), covariance: [0.0; 36] }
    }
}

/// vision_msgs/msg/ObjectHypothesis.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectHypothesis {
    /// The class: a label, or an id that the node's `class_labels` map names.
    pub class_id: String,
    /// The detector's confidence, 0 to 1.
    pub score: f64,
}

/// vision_msgs/msg/ObjectHypothesisWithPose.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectHypothesisWithPose {
    /// Class and score.
    pub hypothesis: ObjectHypothesis,
    /// The pose of this hypothesis (not read: the box gives the geometry).
    pub pose: PoseWithCovariance,
}

/// vision_msgs/msg/BoundingBox3D.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundingBox3D {
    /// The box's centre and orientation.
    pub center: Pose,
    /// Full extents along the box's own axes, metres.
    pub size: Vector3,
}

/// vision_msgs/msg/Detection3D.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detection3D {
    /// Frame and stamp of this detection.
    pub header: Header,
    /// Class hypotheses, best first (the node reads the first).
    pub results: Vec<ObjectHypothesisWithPose>,
    /// The box.
    pub bbox: BoundingBox3D,
    /// A tracking id (not read).
    pub id: String,
}

/// vision_msgs/msg/Detection3DArray: the scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detection3DArray {
    /// Frame and capture stamp of the scene.
    pub header: Header,
    /// The detections.
    pub detections: Vec<Detection3D>,
}

/// sensor_msgs/msg/CompressedImage (inside Marker; never filled by the node).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Frame and stamp.
    pub header: Header,
    /// "jpeg" or "png".
    pub format: String,
    /// The image bytes.
    pub data: Vec<u8>,
}

/// visualization_msgs/msg/UVCoordinate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// visualization_msgs/msg/MeshFile.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// The file name.
    pub filename: String,
    /// The file's bytes.
    pub data: Vec<u8>,
}

/// visualization_msgs/msg/Marker.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Frame and stamp.
    pub header: Header,
    /// Namespace of the id.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape ([`Marker::CUBE`], [`Marker::SPHERE`], [`Marker::TEXT_VIEW_FACING`], ...).
    #[serde(rename = "type")]
    pub kind: i32,
    /// [`Marker::ADD`] or [`Marker::DELETEALL`], ...
    pub action: i32,
    /// Centre and orientation.
    pub pose: Pose,
    /// Full extents, metres.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// How long rviz keeps it; zero is forever.
    pub lifetime: Duration,
    /// Whether rviz re-transforms it every frame.
    pub frame_locked: bool,
    /// Points of line and list shapes.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRGBA>,
    /// Texture resource name.
    pub texture_resource: String,
    /// Texture image.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text (the label, in a scene given as markers).
    pub text: String,
    /// Mesh resource name.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Whether the mesh's own materials are used.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// A box.
    pub const CUBE: i32 = 1;
    /// A sphere.
    pub const SPHERE: i32 = 2;
    /// A cylinder.
    pub const CYLINDER: i32 = 3;
    /// Text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Add or modify.
    pub const ADD: i32 = 0;
    /// Delete every marker of the publisher.
    pub const DELETEALL: i32 = 3;
}

/// visualization_msgs/msg/MarkerArray.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// std_msgs/msg/String (one string field: its CDR is a bare string's).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl Message for Detection3DArray {}
impl Message for MarkerArray {}
impl Message for PoseStamped {}
impl Message for StringMsg {}

/// ROS 2 type names of the messages above.
pub mod types {
    use super::MessageTypeName;

    /// vision_msgs/msg/Detection3DArray.
    pub fn detection_3d_array() -> MessageTypeName {
        MessageTypeName::new("vision_msgs", "Detection3DArray")
    }
    /// visualization_msgs/msg/MarkerArray.
    pub fn marker_array() -> MessageTypeName {
        MessageTypeName::new("visualization_msgs", "MarkerArray")
    }
    /// geometry_msgs/msg/PoseStamped.
    pub fn pose_stamped() -> MessageTypeName {
        MessageTypeName::new("geometry_msgs", "PoseStamped")
    }
    /// std_msgs/msg/String.
    pub fn string() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "String")
    }
}

/// A message's CDR body, little endian, as DDS carries it after the 4-byte encapsulation
/// header (what rclpy's `serialize_message` returns after its first four bytes).
pub fn cdr_le<T: Serialize>(msg: &T) -> Vec<u8> {
    use ros2_client::dds::rustdds::serialization::{
        RepresentationIdentifier, to_writer_with_rep_id,
    };
    let mut out = Vec::new();
    // Writing into a Vec fails only on a type serde cannot express in CDR, which none here is.
    to_writer_with_rep_id(&mut out, msg, RepresentationIdentifier::CDR_LE)
        .expect("every message type here serialises to CDR");
    out
}
