//! What a detector sends, made fit to match (rule 1's first half, docs/guides/runtime.md):
//! labels normalised ([`normalise_label`]: "Dining_Table" -> "dining table", "TrafficLight" ->
//! "traffic light", "cups" -> "cup"), and the objects that may be named: an object whose
//! detection score is below [`MIN_DETECTION_SCORE`], or a duplicate box of another object
//! ([`DUPLICATE_IOU`]), is an obstacle only, never a reference or the moved object.

use lingo_core::Aabb;
use lingo_encoders::Lexicon;

use super::{ObjectInput, PipelineError, SceneInput};

/// The least detection score ([`ObjectInput::score`]) of an object that may be named: below
/// it an object is an obstacle only.
pub const MIN_DETECTION_SCORE: f32 = 0.3;

/// The least intersection over union of two boxes with one normalised label for the two to be
/// one object seen twice (the lower score, or the later one, is merged into the other).
pub const DUPLICATE_IOU: f32 = 0.7;

/// A duplicate box merged into another object.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Merged {
    /// The object kept (the higher score; the first on a tie).
    pub kept: u32,
    /// The duplicate, kept only as an obstacle.
    pub dropped: u32,
    /// The two boxes' intersection over union.
    pub iou: f32,
}

/// The scene as the matching rules see it: each object's normalised label, `None` for an
/// object that may not be named (no label, a score below [`MIN_DETECTION_SCORE`], a merged
/// duplicate), and the merges.
#[derive(Clone, Debug, PartialEq)]
pub struct Perceived {
    /// Per node: the label to match, if the object may be named.
    pub labels: Vec<Option<String>>,
    /// The duplicates merged.
    pub merged: Vec<Merged>,
}

impl Perceived {
    /// Whether some labelled object may not be named (the attention then keeps to the others).
    pub fn hides_any(&self, scene: &SceneInput<'_>) -> bool {
        scene.objects.iter().zip(&self.labels).any(|(o, l)| o.label.is_some() && l.is_none())
    }
}

/// `label` as matching reads it: lingo-encoders' `lexicon::label_words` (lower case, a
/// parenthesised qualifier dropped, underscores, hyphens and other punctuation but the
/// apostrophe as spaces, a CamelCase word split at each lower-to-upper step); each word
/// that the lexicon does not know but whose singular ("-s", "-es", "-ies" -> "-y") it knows,
/// singular; single spaces. A label of punctuation alone becomes empty (an error where it is
/// embedded).
pub fn normalise_label(label: &str) -> String {
    let lexicon = Lexicon::embedded();
    let spaced = lingo_encoders::lexicon::label_words(label);
    let words: Vec<String> =
        spaced.split(' ').filter(|w| !w.is_empty()).map(|w| singular(lexicon, w)).collect();
    words.join(" ")
}

/// `word`'s singular when the lexicon knows it and not `word` itself.
fn singular(lexicon: &Lexicon, word: &str) -> String {
    if lexicon.knows(word) || word.len() < 4 {
        return word.to_string();
    }
    let candidates = [
        word.strip_suffix("ies").map(|s| format!("{s}y")),
        word.strip_suffix("es").map(str::to_string),
        word.strip_suffix('s').map(str::to_string),
    ];
    candidates.into_iter().flatten().find(|s| lexicon.knows(s)).unwrap_or_else(|| word.to_string())
}

/// Intersection over union of two boxes.
fn iou(a: &Aabb, b: &Aabb) -> f32 {
    let inter = a.intersection_area(b);
    let union = a.area() + b.area() - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// The checks on detection scores: each in 0 to 1 (NaN refused).
pub fn check_scores(objects: &[ObjectInput<'_>]) -> Result<(), PipelineError> {
    match objects.iter().find(|o| o.score.is_some_and(|s| !(0.0..=1.0).contains(&s))) {
        Some(o) => Err(PipelineError::BadScore { id: o.id, score: o.score.unwrap_or(f32::NAN) }),
        None => Ok(()),
    }
}

/// **Detector labels**, the one statement of the rule: each label normalised
/// ([`normalise_label`]); an object with a score below [`MIN_DETECTION_SCORE`] is not named; of
/// two objects with one normalised label whose boxes overlap by [`DUPLICATE_IOU`] or more, the
/// one with the lower score (no score counts as 1; the later on a tie) is merged into the
/// other and not named. `boxes` are the objects' footprints in node order.
pub fn perceive(scene: &SceneInput<'_>, boxes: &[Aabb]) -> Perceived {
    let objects = scene.objects;
    let mut labels: Vec<Option<String>> = objects
        .iter()
        .map(|o| {
            let seen = o.score.is_none_or(|s| s >= MIN_DETECTION_SCORE);
            o.label.filter(|_| seen).map(normalise_label)
        })
        .collect();
    let score = |i: usize| objects[i].score.unwrap_or(1.0);
    let mut merged = Vec::new();
    for i in 0..objects.len() {
        for j in i + 1..objects.len() {
            let same = matches!((&labels[i], &labels[j]), (Some(a), Some(b)) if a == b);
            let overlap = iou(&boxes[i], &boxes[j]);
            if !same || overlap < DUPLICATE_IOU {
                continue;
            }
            let (kept, dropped) = if score(j) > score(i) { (j, i) } else { (i, j) };
            merged.push(Merged {
                kept: objects[kept].id,
                dropped: objects[dropped].id,
                iou: overlap,
            });
            labels[dropped] = None;
        }
    }
    Perceived { labels, merged }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_core::{Point, Vector};

    #[test]
    fn detector_labels_are_normalised() {
        assert_eq!(normalise_label("Dining_Table"), "dining table");
        assert_eq!(normalise_label("TrafficLight"), "traffic light");
        assert_eq!(normalise_label("  baseball-glove "), "baseball glove");
        assert_eq!(normalise_label("red cups"), "red cup");
        assert_eq!(normalise_label("Boxes"), "box");
        assert_eq!(normalise_label("green ring"), "green ring");
        assert_eq!(normalise_label("glass"), "glass", "a known word ending in s stays");
        assert_eq!(normalise_label("_-!"), "", "punctuation alone is empty");
        assert_eq!(normalise_label("tape_(sticky_cloth_or_paper)"), "tape", "a qualifier dropped");
        assert_eq!(normalise_label("Drill (Tool)"), "drill");
        assert_eq!(normalise_label("Barrel/bucket"), "barrel bucket");
    }

    fn object(id: u32, x: f32, label: &'static str, score: Option<f32>) -> ObjectInput<'static> {
        ObjectInput {
            id,
            center: [x, 0.2],
            size: [0.1, 0.1],
            label: Some(label),
            feature: None,
            score,
        }
    }

    fn boxes(objects: &[ObjectInput<'_>]) -> Vec<Aabb> {
        objects
            .iter()
            .map(|o| {
                Aabb::from_center_size(Point::new(o.center[0], o.center[1]), Vector::new(0.1, 0.1))
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn low_scores_and_duplicates_are_not_named() {
        let objects = [
            object(1, 0.2, "Red_Cube", Some(0.6)),
            object(2, 0.21, "red cube", Some(0.9)),
            object(3, 0.6, "blue cube", Some(0.1)),
            object(4, 0.8, "blue cube", None),
        ];
        let scene = SceneInput { workspace: lingo_core::default_workspace(), objects: &objects };
        let p = perceive(&scene, &boxes(&objects));
        assert_eq!(p.labels, [None, Some("red cube".into()), None, Some("blue cube".into())]);
        assert_eq!(p.merged.len(), 1);
        assert_eq!((p.merged[0].kept, p.merged[0].dropped), (2, 1));
        assert!(p.merged[0].iou > 0.8);
        assert!(p.hides_any(&scene));
        for bad in [f32::NAN, -0.1, 1.5] {
            let objects = [object(9, 0.2, "cup", Some(bad))];
            let e = check_scores(&objects).unwrap_err();
            assert!(e.to_string().contains("object 9"), "{e}");
        }
        assert!(check_scores(&[object(9, 0.2, "cup", Some(1.0))]).is_ok());
    }
}
