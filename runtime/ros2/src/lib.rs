//! lingo-ros2: a ROS 2 node in front of lingo-runtime's one grounding pipeline
//! (docs/guides/ros2.md). Scenes come in as vision_msgs `Detection3DArray` or
//! visualization_msgs `MarkerArray`, requests as JSON in std_msgs `String`; goals go out as
//! geometry_msgs `PoseStamped` with rviz markers, and every request gets a status with the
//! daemon's codes. It speaks DDS through ros2-client (RustDDS), so it needs no ROS install.

pub mod args;
pub mod ground;
pub mod msgs;
pub mod node;
pub mod params;
pub mod refusal;
pub mod reply;
pub mod request;
pub mod scene;

pub use refusal::Refusal;
