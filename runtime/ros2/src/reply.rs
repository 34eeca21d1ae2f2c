//! What the node publishes for a scene or a request: the status (JSON in a std_msgs/String,
//! every request gets exactly one, carrying its id; docs/guides/ros2.md, "Status"), and for a
//! goal the PoseStamped and the rviz MarkerArray. A refusal is a status and never a goal.

use lingo_core::status::Status;
use serde_json::{Value, json};

use crate::ground::Goal;
use crate::msgs::{
    ColorRGBA, Header, Marker, MarkerArray, Point, Pose, PoseStamped, Time, Vector3,
};
use crate::refusal::Refusal;
use crate::scene::Scene;

/// The marker namespace of the goal and its candidates.
pub const MARKER_NS: &str = "lingo_goal";

fn stamp(t: Time) -> Value {
    json!({"sec": t.sec, "nanosec": t.nanosec})
}

/// The bits of an f32, `0x` and eight hex digits (what the check compares).
pub fn bits(v: f32) -> String {
    format!("0x{:08x}", v.to_bits())
}

/// The status of a refused request or scene; `id` is `None` for a scene or a request whose id
/// could not be read.
pub fn refused(kind: &str, id: Option<u64>, r: &Refusal) -> String {
    json!({
        "kind": kind,
        "id": id,
        "code": r.code(),
        "status": r.status.name(),
        "reason": r.reason,
    })
    .to_string()
}

/// The status of an accepted scene (so a publisher can tell it arrived).
pub fn scene_accepted(scene: &Scene, source: &str) -> String {
    json!({
        "kind": "scene",
        "id": null,
        "code": Status::Ok.ipc_code(),
        "status": Status::Ok.name(),
        "source": source,
        "frame_id": scene.frame_id,
        "scene_stamp": stamp(scene.stamp),
        "objects": scene.objects.len(),
    })
    .to_string()
}

/// The status of a request answered with a goal.
pub fn goal_status(id: u64, scene: &Scene, goal: &Goal, compute_ms: f64) -> String {
    let candidates: Vec<Value> = goal
        .candidates
        .iter()
        .map(|(p, ld, share)| json!({"point": p, "log_density": ld, "mass_share": share}))
        .collect();
    json!({
        "kind": "request",
        "id": id,
        "code": Status::Ok.ipc_code(),
        "status": Status::Ok.name(),
        "frame_id": scene.frame_id,
        "scene_stamp": stamp(scene.stamp),
        "goal": goal.point,
        "goal_bits": [bits(goal.point[0]), bits(goal.point[1])],
        "log_density": goal.log_density,
        "entropy": goal.entropy,
        "confidence": goal.confidence,
        "top_k": candidates,
        "source_id": goal.source_id,
        "reference_ids": goal.reference_ids,
        "compute_ms": compute_ms,
    })
    .to_string()
}

/// The goal pose: in the scene's frame, stamped with the scene's stamp, identity orientation.
pub fn goal_pose(scene: &Scene, goal: &Goal, z: f64) -> PoseStamped {
    PoseStamped {
        header: Header { stamp: scene.stamp, frame_id: scene.frame_id.clone() },
        pose: Pose {
            position: Point { x: f64::from(goal.point[0]), y: f64::from(goal.point[1]), z },
            ..Pose::default()
        },
    }
}

/// The rviz markers: one DELETEALL (the previous goal's markers go), the goal as a green
/// sphere, each candidate as a yellow cylinder whose height is its mass share.
pub fn goal_markers(scene: &Scene, goal: &Goal, z: f64) -> MarkerArray {
    let header = Header { stamp: scene.stamp, frame_id: scene.frame_id.clone() };
    let marker = |id: i32, kind: i32, p: [f32; 2], scale: Vector3, color: ColorRGBA| Marker {
        header: header.clone(),
        ns: MARKER_NS.into(),
        id,
        kind,
        action: Marker::ADD,
        pose: Pose {
            position: Point { x: f64::from(p[0]), y: f64::from(p[1]), z },
            ..Pose::default()
        },
        scale,
        color,
        ..Marker::default()
    };
    let mut markers = vec![Marker {
        header: header.clone(),
        ns: MARKER_NS.into(),
        action: Marker::DELETEALL,
        ..Marker::default()
    }];
    markers.push(marker(
        0,
        Marker::SPHERE,
        goal.point,
        Vector3 { x: 0.03, y: 0.03, z: 0.03 },
        ColorRGBA { r: 0.1, g: 0.8, b: 0.2, a: 1.0 },
    ));
    for (k, (p, _, share)) in goal.candidates.iter().enumerate() {
        let h = f64::from(share.clamp(0.0, 1.0)).max(0.002) * 0.1;
        markers.push(marker(
            k as i32 + 1,
            Marker::CYLINDER,
            *p,
            Vector3 { x: 0.02, y: 0.02, z: h },
            ColorRGBA { r: 1.0, g: 0.8, b: 0.1, a: 0.7 },
        ));
    }
    MarkerArray { markers }
}
