//! Phrases to scene objects: the source phrase and each reference phrase are matched to the
//! object whose label is most similar under the text encoder (cosine similarity); a phrase
//! whose best similarity is below the threshold matches nothing and is a bad-input error.

use std::fmt;

use crate::encoders::{TextEncoder, cosine};
use crate::scene_file::SceneFile;

/// The default least cosine similarity between a phrase and an object's label (docs/ground.md
/// gives the measurements behind it, for the default static encoder).
pub const DEFAULT_MIN_SIMILARITY: f32 = 0.6;

/// Objects within this similarity of the best are equally good matches (identical labels).
const TIE: f32 = 1e-4;

/// What a phrase names in the scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ObjectMatch {
    /// The phrase as parsed.
    pub phrase: String,
    /// The best object's id.
    pub id: u32,
    /// Its index in the scene file (the node index).
    #[serde(skip)]
    pub index: usize,
    /// Its label.
    pub label: String,
    /// The cosine similarity of phrase and label.
    pub similarity: f32,
    /// Every object as good as the best (ids; more than one when labels repeat).
    pub ties: Vec<u32>,
}

/// Which phrase of the parse failed to match.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The object to move.
    Source,
    /// A reference object.
    Reference,
}

/// A phrase that matches no object.
#[derive(Clone, Debug, PartialEq)]
pub struct NoMatch {
    /// Source or reference.
    pub role: Role,
    /// The phrase.
    pub phrase: String,
    /// The closest label and its similarity (`None` when no object could be considered).
    pub closest: Option<(String, f32)>,
    /// The threshold in force.
    pub threshold: f32,
}

impl fmt::Display for NoMatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.role {
            Role::Source => "the object to move",
            Role::Reference => "the reference",
        };
        write!(f, "{what} {:?} matches no object in the scene", self.phrase)?;
        match &self.closest {
            Some((label, s)) => write!(
                f,
                " (closest label {label:?}, similarity {s:.2} < {:.2})",
                self.threshold
            ),
            None => write!(f, " (no other object to refer to)"),
        }
    }
}

impl std::error::Error for NoMatch {}

/// The scene's labels, encoded once.
pub struct Labels<'a> {
    scene: &'a SceneFile,
    vectors: Vec<Vec<f32>>,
}

impl<'a> Labels<'a> {
    /// Encodes every label of `scene`.
    pub fn new(encoder: &dyn TextEncoder, scene: &'a SceneFile) -> anyhow::Result<Self> {
        let texts: Vec<&str> = scene.objects.iter().map(|o| o.label.as_str()).collect();
        Ok(Labels {
            scene,
            vectors: encoder.encode_batch(&texts)?,
        })
    }

    /// The label vectors in object order.
    pub fn vectors(&self) -> &[Vec<f32>] {
        &self.vectors
    }

    /// The object `phrase` names, never the object at index `exclude`.
    pub fn resolve(
        &self,
        encoder: &dyn TextEncoder,
        phrase: &str,
        role: Role,
        exclude: Option<usize>,
        threshold: f32,
    ) -> anyhow::Result<Result<ObjectMatch, NoMatch>> {
        let q = encoder.encode(phrase)?;
        let sims: Vec<(usize, f32)> = self
            .vectors
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != exclude)
            .map(|(i, v)| (i, cosine(&q, v)))
            .collect();
        // The first of equal maxima wins, so file order breaks exact ties.
        let best = sims
            .iter()
            .copied()
            .fold(None::<(usize, f32)>, |b, (i, s)| match b {
                Some((_, bs)) if bs >= s => b,
                _ => Some((i, s)),
            });
        let Some((index, similarity)) = best else {
            return Ok(Err(NoMatch {
                role,
                phrase: phrase.to_string(),
                closest: None,
                threshold,
            }));
        };
        let object = &self.scene.objects[index];
        if similarity < threshold {
            return Ok(Err(NoMatch {
                role,
                phrase: phrase.to_string(),
                closest: Some((object.label.clone(), similarity)),
                threshold,
            }));
        }
        let ties = sims
            .iter()
            .filter(|(_, s)| *s >= similarity - TIE)
            .map(|(i, _)| self.scene.objects[*i].id)
            .collect();
        Ok(Ok(ObjectMatch {
            phrase: phrase.to_string(),
            id: object.id,
            index,
            label: object.label.clone(),
            similarity,
            ties,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoders::StaticEncoder;

    fn scene() -> SceneFile {
        SceneFile::parse(
            r#"{"objects": [
            {"id": 1, "label": "cyan bowl", "center": [0.2, 0.2], "size": [0.1, 0.1]},
            {"id": 2, "label": "chocolate bar", "center": [0.5, 0.2], "size": [0.1, 0.04]},
            {"id": 3, "label": "silver spoon", "center": [0.8, 0.2], "size": [0.12, 0.03]},
            {"id": 4, "label": "red cube", "center": [0.8, 0.4], "size": [0.04, 0.04]},
            {"id": 5, "label": "red cube", "center": [0.1, 0.4], "size": [0.04, 0.04]}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn phrases_find_their_objects_and_ties_are_listed() {
        let enc = StaticEncoder::embedded().unwrap();
        let s = scene();
        let labels = Labels::new(&enc, &s).unwrap();
        let t = DEFAULT_MIN_SIMILARITY;
        let m = labels
            .resolve(&enc, "chocolate", Role::Reference, None, t)
            .unwrap()
            .unwrap();
        assert_eq!(m.id, 2);
        let m = labels
            .resolve(&enc, "spoon", Role::Reference, None, t)
            .unwrap()
            .unwrap();
        assert_eq!(m.id, 3);
        let m = labels
            .resolve(&enc, "red cube", Role::Reference, None, t)
            .unwrap()
            .unwrap();
        assert_eq!((m.id, m.ties.clone()), (4, vec![4, 5]));
        assert!((m.similarity - 1.0).abs() < 1e-5);
        // The moved object is never its own reference.
        let m = labels
            .resolve(&enc, "cyan bowl", Role::Reference, Some(0), t)
            .unwrap();
        assert!(m.as_ref().map_or(true, |m| m.id != 1), "{m:?}");
    }

    #[test]
    fn unrelated_phrases_match_nothing() {
        let enc = StaticEncoder::embedded().unwrap();
        let s = scene();
        let labels = Labels::new(&enc, &s).unwrap();
        let e = labels
            .resolve(
                &enc,
                "purple elephant",
                Role::Reference,
                None,
                DEFAULT_MIN_SIMILARITY,
            )
            .unwrap()
            .unwrap_err();
        assert!(
            e.to_string().starts_with(
                "the reference \"purple elephant\" matches no object in the scene (closest label"
            ),
            "{e}"
        );
        let one = SceneFile::parse(
            r#"{"objects": [{"id": 1, "label": "cup", "center": [0.2, 0.2], "size": [0.1, 0.1]}]}"#,
        )
        .unwrap();
        let labels = Labels::new(&enc, &one).unwrap();
        let e = labels
            .resolve(&enc, "cup", Role::Reference, Some(0), 0.5)
            .unwrap()
            .unwrap_err();
        assert_eq!(e.closest, None);
    }
}
