//! Prints the CDR body of one sample of every message type lingo-ros2 reads or writes, one
//! JSON object a line (`{"type": ..., "hex": ...}`). scripts/check-ros2.sh builds the same
//! samples with rclpy (cyclonedds for vision_msgs) and compares the bytes.

use lingo_ros2::msgs::*;

fn header() -> Header {
    Header { stamp: Time { sec: 1_700_000_000, nanosec: 123_456_789 }, frame_id: "table".into() }
}

fn pose(x: f64, y: f64) -> Pose {
    Pose {
        position: Point { x, y, z: 0.025 },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.382_683_432_365_089_8,
            w: 0.923_879_532_511_286_7,
        },
    }
}

fn main() {
    let mut covariance = [0.0; 36];
    for (i, c) in covariance.iter_mut().enumerate() {
        *c = i as f64 * 0.5;
    }
    let detections = Detection3DArray {
        header: header(),
        detections: vec![Detection3D {
            header: header(),
            results: vec![ObjectHypothesisWithPose {
                hypothesis: ObjectHypothesis { class_id: "red cube".into(), score: 0.875 },
                pose: PoseWithCovariance { pose: pose(0.2, 0.1), covariance },
            }],
            bbox: BoundingBox3D {
                center: pose(0.2, 0.1),
                size: Vector3 { x: 0.05, y: 0.04, z: 0.03 },
            },
            id: "track-7".into(),
        }],
    };
    let marker = Marker {
        header: header(),
        ns: "objects".into(),
        id: 3,
        kind: Marker::CUBE,
        action: Marker::ADD,
        pose: pose(0.7, 0.3),
        scale: Vector3 { x: 0.12, y: 0.12, z: 0.06 },
        color: ColorRGBA { r: 0.0, g: 0.5, b: 1.0, a: 1.0 },
        lifetime: Duration { sec: 2, nanosec: 500 },
        frame_locked: true,
        points: vec![Point { x: 1.0, y: 2.0, z: 3.0 }],
        colors: vec![ColorRGBA { r: 1.0, g: 0.0, b: 0.0, a: 0.5 }],
        texture_resource: "tex".into(),
        texture: CompressedImage { header: header(), format: "png".into(), data: vec![1, 2, 3] },
        uv_coordinates: vec![UvCoordinate { u: 0.25, v: 0.75 }],
        text: "blue bowl".into(),
        mesh_resource: "mesh".into(),
        mesh_file: MeshFile { filename: "m.stl".into(), data: vec![9, 8] },
        mesh_use_embedded_materials: true,
    };
    let samples: [(&str, Vec<u8>); 4] = [
        ("vision_msgs/msg/Detection3DArray", cdr_le(&detections)),
        ("visualization_msgs/msg/MarkerArray", cdr_le(&MarkerArray { markers: vec![marker] })),
        (
            "geometry_msgs/msg/PoseStamped",
            cdr_le(&PoseStamped { header: header(), pose: pose(0.3671875, 0.2890625) }),
        ),
        ("std_msgs/msg/String", cdr_le(&StringMsg { data: "{\"id\": 1}".into() })),
    ];
    for (ty, bytes) in samples {
        let hex: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
        println!("{{\"type\": \"{ty}\", \"hex\": \"{hex}\"}}");
    }
}
