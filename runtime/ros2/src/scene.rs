//! The scene from ROS messages: a vision_msgs `Detection3DArray` (label from
//! `results[0].hypothesis.class_id`, confidence from its `score`, centre and size from `bbox`,
//! frame from `header.frame_id`) or, for stacks without vision_msgs, a visualization_msgs
//! `MarkerArray` (`pose`, `scale`, `text` as the label). Every value is checked before it
//! reaches the pipeline; a scene that fails a check is kept as the latest scene in its refused
//! form, so requests against it get the reason (latest wins, never an older scene).

use std::collections::BTreeMap;

use lingo_core::Aabb;

use crate::msgs::{Detection3DArray, Marker, MarkerArray, Pose, Time, Vector3};
use crate::refusal::Refusal;

/// The longest label, bytes (the daemon's scene label capacity).
pub const MAX_LABEL_BYTES: usize = 64;

/// The largest coordinate or size, metres, that a scene may carry: beyond it a value is a unit
/// or sensor mistake, and it would not survive the cast to f32 intact.
pub const MAX_COORDINATE: f64 = 1.0e4;

/// How scenes are read: the node's parameters that concern them.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneRules {
    /// The workspace the goal lies in (the table), scene frame metres.
    pub workspace: Aabb,
    /// The most objects a scene may have (lingo-core's `MAX_OBJECTS`, as the daemon).
    pub max_objects: usize,
    /// Detections whose score is below this are left out.
    pub min_score: f64,
    /// Class ids to labels; when set, a class id that it does not name is refused. When empty,
    /// the class id is the label.
    pub class_labels: BTreeMap<String, String>,
}

/// One object of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its id: its 1-based position in the message (left-out detections keep their number).
    pub id: u32,
    /// Its label.
    pub label: String,
    /// Footprint centre (x, y), metres.
    pub center: [f32; 2],
    /// Footprint width and depth (the axis-aligned extent of the box on the table), metres.
    pub size: [f32; 2],
    /// The detector's confidence (a Detection3DArray's hypothesis score; none for a marker):
    /// the pipeline makes an object below `MIN_DETECTION_SCORE` an obstacle only.
    pub score: Option<f32>,
}

/// A scene read from a message.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The capture stamp.
    pub stamp: Time,
    /// The frame every position is in.
    pub frame_id: String,
    /// The objects in message order.
    pub objects: Vec<Object>,
}

/// `v` as f32 metres, or why not.
fn metres(v: f64, what: &dyn Fn() -> String) -> Result<f32, Refusal> {
    if !v.is_finite() {
        return Err(Refusal::scene(format!("{} is {v:?}, not a finite number", what())));
    }
    if v.abs() > MAX_COORDINATE {
        return Err(Refusal::scene(format!(
            "{} is {v:?} m, beyond the {MAX_COORDINATE:?} m a scene may hold",
            what()
        )));
    }
    Ok(v as f32)
}

/// The footprint (centre, width and depth) of a box with `pose` and full extents `size`: the
/// axis-aligned extent of the rotated box, projected onto the table. With the identity
/// orientation it is exactly `size`'s x and y.
fn footprint(
    pose: &Pose,
    size: &Vector3,
    what: &dyn Fn() -> String,
) -> Result<([f32; 2], [f32; 2]), Refusal> {
    let p = &pose.position;
    let q = &pose.orientation;
    for (name, v) in [("x", p.x), ("y", p.y), ("z", p.z)] {
        metres(v, &|| format!("{} position.{name}", what()))?;
    }
    for (name, v) in [("x", size.x), ("y", size.y), ("z", size.z)] {
        let s = metres(v, &|| format!("{} size.{name}", what()))?;
        if s < 0.0 {
            return Err(Refusal::scene(format!("{} size.{name} is {v:?}, negative", what())));
        }
    }
    let n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
    if !n2.is_finite() || (n2 - 1.0).abs() > 1e-3 {
        return Err(Refusal::scene(format!(
            "{} orientation ({}, {}, {}, {}) is not a unit quaternion",
            what(),
            q.x,
            q.y,
            q.z,
            q.w
        )));
    }
    let (w, h) = if (q.x, q.y, q.z) == (0.0, 0.0, 0.0) {
        (size.x, size.y)
    } else {
        let n = n2.sqrt();
        let (x, y, z, w) = (q.x / n, q.y / n, q.z / n, q.w / n);
        // The first two rows of the rotation matrix.
        let r0 = [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)];
        let r1 = [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)];
        let s = [size.x, size.y, size.z];
        let extent = |r: [f64; 3]| (0..3).map(|i| r[i].abs() * s[i]).sum::<f64>();
        (extent(r0), extent(r1))
    };
    Ok(([p.x as f32, p.y as f32], [w as f32, h as f32]))
}

/// `text` checked as a label.
fn label(text: &str, what: &dyn Fn() -> String) -> Result<String, Refusal> {
    if text.len() > MAX_LABEL_BYTES {
        return Err(Refusal::new(
            lingo_core::status::Status::InvalidText,
            format!("{} is {} bytes, over the {MAX_LABEL_BYTES}-byte limit", what(), text.len()),
        ));
    }
    if text.trim().is_empty() || text.chars().any(char::is_control) {
        return Err(Refusal::new(
            lingo_core::status::Status::InvalidText,
            format!("{} {text:?} is empty or has control characters", what()),
        ));
    }
    Ok(text.to_string())
}

/// The scene's frame: `frame_id` when every part agrees with it, or why not.
fn common_frame<'a>(
    frame_id: &'a str,
    parts: impl Iterator<Item = (usize, &'a str)>,
    kind: &str,
) -> Result<String, Refusal> {
    if frame_id.is_empty() {
        return Err(Refusal::scene("the scene's header.frame_id is empty"));
    }
    for (i, f) in parts {
        if !f.is_empty() && f != frame_id {
            return Err(Refusal::scene(format!(
                "{kind} {i} is in frame {f:?}, the scene in {frame_id:?}"
            )));
        }
    }
    Ok(frame_id.to_string())
}

impl SceneRules {
    fn check_count(&self, n: usize, kind: &str) -> Result<(), Refusal> {
        if n == 0 {
            return Err(Refusal::scene(format!("the scene has no {kind}s")));
        }
        if n > self.max_objects {
            return Err(Refusal::scene(format!(
                "the scene has {n} {kind}s, over the {} objects the pipeline takes",
                self.max_objects
            )));
        }
        Ok(())
    }

    /// The label of a class id under the `class_labels` map.
    fn class_label(&self, class_id: &str, what: &dyn Fn() -> String) -> Result<String, Refusal> {
        if self.class_labels.is_empty() {
            if !class_id.chars().any(char::is_alphabetic) {
                return Err(Refusal::scene(format!(
                    "{} class id {class_id:?} names no label: set the class_labels parameter",
                    what()
                )));
            }
            return label(class_id, &|| format!("{} class id", what()));
        }
        match self.class_labels.get(class_id) {
            Some(l) => label(l, what),
            None => Err(Refusal::scene(format!(
                "{} class id {:?} is not in class_labels",
                what(),
                class_id.chars().take(MAX_LABEL_BYTES).collect::<String>()
            ))),
        }
    }

    /// A Detection3DArray as a scene, or why it is refused.
    pub fn detections(&self, msg: &Detection3DArray) -> Result<Scene, Refusal> {
        self.check_count(msg.detections.len(), "detection")?;
        let frame_id = common_frame(
            &msg.header.frame_id,
            msg.detections.iter().map(|d| d.header.frame_id.as_str()).enumerate(),
            "detection",
        )?;
        let mut objects = Vec::with_capacity(msg.detections.len());
        for (i, d) in msg.detections.iter().enumerate() {
            let what = || format!("detection {i}");
            let Some(best) = d.results.first() else {
                return Err(Refusal::scene(format!("detection {i} has no results: no class")));
            };
            let score = best.hypothesis.score;
            if !(0.0..=1.0).contains(&score) {
                return Err(Refusal::scene(format!(
                    "detection {i} score is {score}, not within [0, 1]"
                )));
            }
            let label = self.class_label(&best.hypothesis.class_id, &what)?;
            let (center, size) = footprint(&d.bbox.center, &d.bbox.size, &what)?;
            if score >= self.min_score {
                objects.push(Object {
                    id: i as u32 + 1,
                    label,
                    center,
                    size,
                    score: Some(score as f32),
                });
            }
        }
        if objects.is_empty() {
            return Err(Refusal::scene(format!(
                "no detection scores at least min_score {}",
                self.min_score
            )));
        }
        Ok(Scene { stamp: msg.header.stamp, frame_id, objects })
    }

    /// A MarkerArray as a scene (the markers with action ADD, `text` as the label), or why
    /// it is refused.
    pub fn markers(&self, msg: &MarkerArray) -> Result<Scene, Refusal> {
        let added: Vec<(usize, &Marker)> =
            msg.markers.iter().enumerate().filter(|(_, m)| m.action == Marker::ADD).collect();
        self.check_count(added.len(), "marker")?;
        let first = &added[0].1.header;
        let frame_id = common_frame(
            &first.frame_id,
            added.iter().map(|(i, m)| (*i, m.header.frame_id.as_str())),
            "marker",
        )?;
        let mut objects = Vec::with_capacity(added.len());
        for (i, m) in added {
            let what = || format!("marker {i}");
            let label = label(&m.text, &|| format!("marker {i} text"))?;
            let (center, size) = footprint(&m.pose, &m.scale, &what)?;
            objects.push(Object { id: i as u32 + 1, label, center, size, score: None });
        }
        Ok(Scene { stamp: first.stamp, frame_id, objects })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{BoundingBox3D, Detection3D, Header, ObjectHypothesisWithPose, Quaternion};

    fn rules() -> SceneRules {
        SceneRules {
            workspace: lingo_core::default_workspace(),
            max_objects: 32,
            min_score: 0.0,
            class_labels: BTreeMap::new(),
        }
    }

    fn detection(class: &str, x: f64, y: f64, sx: f64, sy: f64) -> Detection3D {
        let mut h = ObjectHypothesisWithPose::default();
        h.hypothesis.class_id = class.into();
        h.hypothesis.score = 0.9;
        let mut bbox = BoundingBox3D::default();
        bbox.center.position.x = x;
        bbox.center.position.y = y;
        bbox.size = Vector3 { x: sx, y: sy, z: 0.05 };
        Detection3D { results: vec![h], bbox, ..Detection3D::default() }
    }

    fn array(detections: Vec<Detection3D>) -> Detection3DArray {
        Detection3DArray {
            header: Header { stamp: Time { sec: 3, nanosec: 4 }, frame_id: "table".into() },
            detections,
        }
    }

    #[test]
    fn detections_become_objects_and_bad_values_are_refused() {
        let s = rules()
            .detections(&array(vec![
                detection("red cube", 0.2, 0.1, 0.05, 0.04),
                detection("blue bowl", 0.7, 0.3, 0.12, 0.12),
            ]))
            .unwrap();
        assert_eq!(s.frame_id, "table");
        assert_eq!(s.objects[1].id, 2);
        assert_eq!(s.objects[0].size, [0.05f64 as f32, 0.04f64 as f32]);
        for bad in [f64::NAN, f64::INFINITY, 1e300] {
            let e = rules().detections(&array(vec![detection("cube", bad, 0.1, 0.1, 0.1)]));
            assert_eq!(e.unwrap_err().status, lingo_core::status::Status::InvalidScene);
        }
        let e = rules().detections(&array(vec![])).unwrap_err();
        assert!(e.reason.contains("no detections"), "{e}");
        let many = vec![detection("cube", 0.1, 0.1, 0.1, 0.1); 10_000];
        assert!(rules().detections(&array(many)).unwrap_err().reason.contains("10000"));
        let long = "a".repeat(10_000);
        let e = rules().detections(&array(vec![detection(&long, 0.1, 0.1, 0.1, 0.1)]));
        assert!(e.unwrap_err().reason.contains("10000 bytes"));
        let e = rules().detections(&array(vec![detection("17", 0.1, 0.1, 0.1, 0.1)]));
        assert!(e.unwrap_err().reason.contains("class_labels"));
        let mut mapped = rules();
        mapped.class_labels.insert("17".into(), "red cube".into());
        let s = mapped.detections(&array(vec![detection("17", 0.1, 0.1, 0.1, 0.1)])).unwrap();
        assert_eq!(s.objects[0].label, "red cube");
        assert!(mapped.detections(&array(vec![detection("18", 0.1, 0.1, 0.1, 0.1)])).is_err());
        let mut other = array(vec![detection("cube", 0.1, 0.1, 0.1, 0.1)]);
        other.detections[0].header.frame_id = "camera".into();
        assert!(rules().detections(&other).unwrap_err().reason.contains("camera"));
    }

    #[test]
    fn a_rotated_box_gives_its_extent_on_the_table() {
        let mut d = detection("cube", 0.5, 0.2, 0.2, 0.1);
        let half = std::f64::consts::FRAC_PI_4; // 90 degrees about z
        d.bbox.center.orientation = Quaternion { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() };
        let s = rules().detections(&array(vec![d])).unwrap();
        let [w, h] = s.objects[0].size;
        assert!((w - 0.1).abs() < 1e-6 && (h - 0.2).abs() < 1e-6, "{w} {h}");
    }
}
