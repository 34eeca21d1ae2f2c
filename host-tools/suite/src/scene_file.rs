//! The scene file (docs/contracts/scene-file.md): parsing, validation and
//! conversion to lingo-core types.
//!
//! Reading is strict about the fields it knows and lenient about the rest: unknown fields are
//! ignored so that additive extensions of the format stay readable by older tools.

use std::fmt;
use std::path::{Path, PathBuf};

use lingo_core::{Aabb, MAX_OBJECTS, Point, Scene, SceneObject, Vector};
use serde::{Deserialize, Serialize};

/// The workspace rectangle, scene frame, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    /// Lower-left corner `[x, y]`.
    pub min: [f32; 2],
    /// Upper-right corner `[x, y]`.
    pub max: [f32; 2],
}

impl Default for Workspace {
    /// The default 1.0 m x 0.5 m table of docs/contracts/scene-file.md.
    fn default() -> Self {
        Workspace { min: [0.0, 0.0], max: [1.0, 0.5] }
    }
}

/// One object of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneObjectEntry {
    /// Unique non-negative id.
    pub id: u32,
    /// What the object is, e.g. "green ring"; the text the oracle detector encodes.
    pub label: String,
    /// Footprint centre `[x, y]`, metres.
    pub center: [f32; 2],
    /// Footprint size `[width, depth]`, metres, both positive.
    pub size: [f32; 2],
    /// Optional visual feature; when absent the feature is the text encoding of `label`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feature: Option<Vec<f32>>,
    /// Optional detection score, 0 to 1; an object below the pipeline's least score (0.3,
    /// docs/contracts/scene-file.md) is an obstacle only, never a reference or the moved object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub score: Option<f32>,
}

impl SceneObjectEntry {
    /// The object's footprint as a lingo-core box (valid once the file has been validated).
    pub fn bbox(&self) -> Result<Aabb, SceneFileError> {
        Aabb::from_center_size(
            Point::new(self.center[0], self.center[1]),
            Vector::new(self.size[0], self.size[1]),
        )
        .map_err(|e| SceneFileError::invalid(Some(self.id), format!("invalid footprint: {e}")))
    }
}

/// A scene file: an optional workspace and up to [`MAX_OBJECTS`] objects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneFile {
    /// The workspace; absent means [`Workspace::default`]. Always written by this crate.
    #[serde(default)]
    pub workspace: Workspace,
    /// The objects, in file order (that order gives the scene-graph indices).
    pub objects: Vec<SceneObjectEntry>,
}

/// Why a scene file was rejected.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SceneFileError {
    /// Not JSON, or JSON of the wrong shape; `line` and `column` are 1-based.
    Json {
        /// Line of the error.
        line: usize,
        /// Column of the error.
        column: usize,
        /// serde_json's description.
        message: String,
    },
    /// Well-formed JSON with a value the format does not allow.
    Invalid {
        /// The id of the offending object, or `None` for a scene-level problem.
        object: Option<u32>,
        /// What is wrong.
        message: String,
    },
}

impl SceneFileError {
    fn invalid(object: Option<u32>, message: String) -> Self {
        SceneFileError::Invalid { object, message }
    }
}

impl fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneFileError::Json { line, column, message } => {
                write!(f, "invalid scene JSON at line {line}, column {column}: {message}")
            }
            SceneFileError::Invalid { object: Some(id), message } => {
                write!(f, "object {id}: {message}")
            }
            SceneFileError::Invalid { object: None, message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for SceneFileError {}

impl From<serde_json::Error> for SceneFileError {
    fn from(e: serde_json::Error) -> Self {
        // serde_json appends " at line L column C" to its message; the fields carry them instead.
        let full = e.to_string();
        let message = match full.rfind(" at line ") {
            Some(i) => full[..i].to_string(),
            None => full,
        };
        SceneFileError::Json { line: e.line(), column: e.column(), message }
    }
}

/// Why [`SceneFile::read`] gave no scene: the file could not be read, or its text is not a
/// valid scene file. The message starts with the file's path.
#[derive(Debug)]
#[non_exhaustive]
pub enum SceneReadError {
    /// The file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The file's text was rejected.
    Invalid {
        /// The file.
        path: PathBuf,
        /// Why.
        error: SceneFileError,
    },
}

impl SceneReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            SceneReadError::Read { path, .. } | SceneReadError::Invalid { path, .. } => path,
        }
    }
}

impl fmt::Display for SceneReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneReadError::Read { path, error } => write!(f, "{}: {error}", path.display()),
            SceneReadError::Invalid { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

/// The wrapped error's message is part of this one's, so its own source is reported instead
/// (an error reporter that walks the chain prints each message once).
impl std::error::Error for SceneReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneReadError::Read { error, .. } => error.source(),
            SceneReadError::Invalid { error, .. } => error.source(),
        }
    }
}

impl SceneFile {
    /// Parses and validates a scene file's text.
    pub fn parse(text: &str) -> Result<Self, SceneFileError> {
        let scene: SceneFile = serde_json::from_str(text)?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file; errors name the file.
    pub fn read(path: &Path) -> Result<Self, SceneReadError> {
        let text = std::fs::read_to_string(path)
            .map_err(|error| SceneReadError::Read { path: path.to_path_buf(), error })?;
        SceneFile::parse(&text)
            .map_err(|error| SceneReadError::Invalid { path: path.to_path_buf(), error })
    }

    /// Checks every rule of docs/contracts/scene-file.md that the JSON shape alone does not enforce.
    pub fn validate(&self) -> Result<(), SceneFileError> {
        let ws = &self.workspace;
        if !ws.min.iter().chain(ws.max.iter()).all(|v| v.is_finite()) {
            return Err(SceneFileError::invalid(None, "workspace corners must be finite".into()));
        }
        if !(ws.min[0] < ws.max[0] && ws.min[1] < ws.max[1]) {
            return Err(SceneFileError::invalid(
                None,
                format!("workspace min {:?} must be below max {:?} on both axes", ws.min, ws.max),
            ));
        }
        if self.objects.len() > MAX_OBJECTS {
            return Err(SceneFileError::invalid(
                None,
                format!("{} objects, at most {MAX_OBJECTS} allowed", self.objects.len()),
            ));
        }
        let mut feature_len: Option<(u32, usize)> = None;
        for (i, o) in self.objects.iter().enumerate() {
            let id = Some(o.id);
            if self.objects[..i].iter().any(|p| p.id == o.id) {
                return Err(SceneFileError::invalid(id, "id appears more than once".into()));
            }
            if o.label.trim().is_empty() {
                return Err(SceneFileError::invalid(id, "label is empty".into()));
            }
            if !o.center.iter().all(|v| v.is_finite()) {
                return Err(SceneFileError::invalid(id, "center must be finite".into()));
            }
            if !o.size.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(SceneFileError::invalid(
                    id,
                    format!("size {:?} must be finite and positive", o.size),
                ));
            }
            let [x, y] = o.center;
            if x < ws.min[0] || x > ws.max[0] || y < ws.min[1] || y > ws.max[1] {
                return Err(SceneFileError::invalid(
                    id,
                    format!("center {:?} lies outside the workspace", o.center),
                ));
            }
            if let Some(s) = o.score
                && !(0.0..=1.0).contains(&s)
            {
                return Err(SceneFileError::invalid(
                    id,
                    format!("score {s} must be a number from 0 to 1"),
                ));
            }
            if let Some(f) = &o.feature {
                if f.is_empty() || !f.iter().all(|v| v.is_finite()) {
                    return Err(SceneFileError::invalid(
                        id,
                        "feature must be non-empty and finite".into(),
                    ));
                }
                match feature_len {
                    Some((first, n)) if n != f.len() => {
                        return Err(SceneFileError::invalid(
                            id,
                            format!("feature has {} values but object {first}'s has {n}", f.len()),
                        ));
                    }
                    Some(_) => {}
                    None => feature_len = Some((o.id, f.len())),
                }
            }
        }
        Ok(())
    }

    /// The workspace as a lingo-core box.
    pub fn workspace_box(&self) -> Result<Aabb, SceneFileError> {
        let ws = &self.workspace;
        Aabb::new(Point::new(ws.min[0], ws.min[1]), Point::new(ws.max[0], ws.max[1]))
            .map_err(|e| SceneFileError::invalid(None, format!("invalid workspace: {e}")))
    }

    /// The scene as lingo-core's [`Scene`] (ids and boxes, in file order).
    pub fn to_scene(&self) -> Result<Scene, SceneFileError> {
        let mut scene = Scene::new(self.workspace_box()?)
            .map_err(|e| SceneFileError::invalid(None, format!("invalid workspace: {e}")))?;
        for o in &self.objects {
            scene
                .push(SceneObject::new(o.id, o.bbox()?))
                .map_err(|e| SceneFileError::invalid(Some(o.id), e.to_string()))?;
        }
        Ok(scene)
    }

    /// The object with this id.
    pub fn object(&self, id: u32) -> Option<&SceneObjectEntry> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// Writes the scene as compact JSON with a stable field order.
    pub fn to_json(&self) -> String {
        // Serialising plain structs with finite floats cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
  "workspace": {"min": [0.0, 0.0], "max": [1.0, 0.5]},
  "objects": [
    {"id": 3, "label": "green ring", "center": [0.42, 0.31], "size": [0.04, 0.04]},
    {"id": 7, "label": "gray cube", "center": [0.61, 0.12], "size": [0.04, 0.04],
     "feature": [0.01, -0.2]}
  ]
}"#;

    fn invalid(text: &str) -> (Option<u32>, String) {
        match SceneFile::parse(text) {
            Err(SceneFileError::Invalid { object, message }) => (object, message),
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    fn one(obj: &str) -> String {
        format!(r#"{{"objects": [{obj}]}}"#)
    }

    #[test]
    fn detection_scores_are_optional_and_from_0_to_1() {
        let obj = |score: &str| {
            one(&format!(
                r#"{{"id": 1, "label": "Dining_Table", "center": [0.5, 0.2], "size": [0.1, 0.1]{score}}}"#
            ))
        };
        assert_eq!(SceneFile::parse(&obj("")).unwrap().objects[0].score, None);
        let s = SceneFile::parse(&obj(r#", "score": 0.25"#)).unwrap();
        assert_eq!(s.objects[0].score, Some(0.25));
        assert!(s.to_json().contains(r#""score":0.25"#), "{}", s.to_json());
        assert!(!SceneFile::parse(&obj("")).unwrap().to_json().contains("score"));
        for bad in ["1.5", "-0.1", "1e39"] {
            let (id, msg) = invalid(&obj(&format!(r#", "score": {bad}"#)));
            assert_eq!(id, Some(1), "{bad}");
            assert!(msg.contains("score"), "{bad}: {msg}");
        }
    }

    #[test]
    fn design_example_parses_and_converts() {
        let s = SceneFile::parse(GOOD).unwrap();
        assert_eq!(s.objects.len(), 2);
        assert_eq!(s.object(7).unwrap().feature.as_deref(), Some(&[0.01f32, -0.2][..]));
        let b = s.object(3).unwrap().bbox().unwrap();
        assert!((b.min().x - 0.40).abs() < 1e-6 && (b.max().y - 0.33).abs() < 1e-6);
        assert_eq!(s.workspace_box().unwrap(), lingo_core::default_workspace());
        let scene = s.to_scene().unwrap();
        assert_eq!(scene.len(), 2);
        assert_eq!(scene.index_of(7), Some(1));
        assert_eq!(scene.get(3).unwrap().bbox, b);
    }

    #[test]
    fn workspace_defaults_and_unknown_fields_are_ignored() {
        let s = SceneFile::parse(
            r#"{"version": 2, "objects": [{"id": 0, "label": "red cube", "center": [0.5, 0.2],
                "size": [0.04, 0.04], "colour": "red"}]}"#,
        )
        .unwrap();
        assert_eq!(s.workspace, Workspace::default());
    }

    #[test]
    fn round_trip_is_byte_stable() {
        let s = SceneFile::parse(GOOD).unwrap();
        let once = s.to_json();
        let twice = SceneFile::parse(&once).unwrap().to_json();
        assert_eq!(once, twice);
        assert!(
            once.starts_with(
                r#"{"workspace":{"min":[0.0,0.0],"max":[1.0,0.5]},"objects":[{"id":3,"#
            )
        );
    }

    #[test]
    fn malformed_json_gives_line_and_column() {
        let err = SceneFile::parse("{\n  \"objects\": [\n    {\"id\": 1,, }\n  ]\n}").unwrap_err();
        match &err {
            SceneFileError::Json { line, column, .. } => assert_eq!((*line, *column), (3, 14)),
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().starts_with("invalid scene JSON at line 3, column 14: "), "{err}");
    }

    #[test]
    fn wrong_shapes_are_json_errors() {
        // A negative id, a missing field and a centre with three values all fail to deserialise.
        for text in [
            one(r#"{"id": -1, "label": "a", "center": [0.1, 0.1], "size": [0.04, 0.04]}"#),
            one(r#"{"id": 1, "center": [0.1, 0.1], "size": [0.04, 0.04]}"#),
            one(r#"{"id": 1, "label": "a", "center": [0.1, 0.1, 0.0], "size": [0.04, 0.04]}"#),
            r#"{"workspace": {"min": [0, 0]}, "objects": []}"#.to_string(),
        ] {
            assert!(matches!(SceneFile::parse(&text), Err(SceneFileError::Json { .. })), "{text}");
        }
    }

    #[test]
    fn duplicate_id_names_the_object() {
        let text = r#"{"objects": [
            {"id": 4, "label": "a", "center": [0.1, 0.1], "size": [0.04, 0.04]},
            {"id": 4, "label": "b", "center": [0.3, 0.1], "size": [0.04, 0.04]}]}"#;
        assert_eq!(invalid(text), (Some(4), "id appears more than once".into()));
        assert_eq!(
            SceneFile::parse(text).unwrap_err().to_string(),
            "object 4: id appears more than once"
        );
    }

    #[test]
    fn bad_values_name_the_object() {
        let cases = [
            (
                r#"{"id": 1, "label": " ", "center": [0.1, 0.1], "size": [0.04, 0.04]}"#,
                "label is empty",
            ),
            (
                r#"{"id": 2, "label": "a", "center": [1e39, 0.1], "size": [0.04, 0.04]}"#,
                "center must be finite",
            ),
            (
                r#"{"id": 3, "label": "a", "center": [0.1, 0.1], "size": [0.0, 0.04]}"#,
                "must be finite and positive",
            ),
            (
                r#"{"id": 4, "label": "a", "center": [0.1, 0.1], "size": [-0.1, 0.04]}"#,
                "must be finite and positive",
            ),
            (
                r#"{"id": 5, "label": "a", "center": [1.2, 0.1], "size": [0.04, 0.04]}"#,
                "outside the workspace",
            ),
            (
                r#"{"id": 6, "label": "a", "center": [0.1, 0.1], "size": [0.04, 0.04], "feature": []}"#,
                "non-empty",
            ),
        ];
        for (obj, want) in cases {
            let (id, message) = invalid(&one(obj));
            assert!(id.is_some() && message.contains(want), "{obj}: {message}");
        }
    }

    #[test]
    fn feature_lengths_must_agree() {
        let text = r#"{"objects": [
            {"id": 1, "label": "a", "center": [0.1, 0.1], "size": [0.04, 0.04], "feature": [1, 2]},
            {"id": 2, "label": "b", "center": [0.3, 0.1], "size": [0.04, 0.04]},
            {"id": 9, "label": "c", "center": [0.5, 0.1], "size": [0.04, 0.04], "feature": [1, 2, 3]}]}"#;
        assert_eq!(invalid(text), (Some(9), "feature has 3 values but object 1's has 2".into()));
    }

    #[test]
    fn bad_workspace_and_too_many_objects_are_scene_level() {
        let (id, m) = invalid(r#"{"workspace": {"min": [0, 0], "max": [0, 1]}, "objects": []}"#);
        assert!(id.is_none() && m.contains("must be below max"), "{m}");
        let objects: Vec<String> = (0..=MAX_OBJECTS)
            .map(|i| {
                format!(
                    r#"{{"id": {i}, "label": "a", "center": [0.5, 0.2], "size": [0.01, 0.01]}}"#
                )
            })
            .collect();
        let (id, m) = invalid(&format!(r#"{{"objects": [{}]}}"#, objects.join(",")));
        assert_eq!(
            (id, m),
            (None, format!("{} objects, at most {MAX_OBJECTS} allowed", MAX_OBJECTS + 1))
        );
    }
}
