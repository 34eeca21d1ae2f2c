//! Phrases to scene objects, the one rule every front end uses (`lingo ground`'s source and
//! references, the daemon's moved object named by label): the source phrase and each reference phrase are matched to the
//! object whose label is most similar under the text encoder (cosine similarity); a phrase
//! whose best similarity is below the threshold matches nothing and is a bad-input error.

use std::fmt;

use lingo_encoders::{TextEncoder, cosine};

/// The default least cosine similarity between a phrase and an object's label (docs/ground.md
/// gives the measurements behind it, for the default static encoder).
pub const DEFAULT_MIN_SIMILARITY: f32 = 0.6;

/// Objects within this similarity of the best are equally good matches (identical labels).
const TIE: f32 = 1e-4;

/// What a phrase names in the scene.
#[derive(Clone, Debug, PartialEq)]
#[derive(serde::Serialize)]
pub struct ObjectMatch {
    /// The phrase as parsed.
    pub phrase: String,
    /// The best object's id.
    pub id: u32,
    /// Its index in the scene (the node index).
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
    /// The label of the moved object when the phrase names it (it is excluded as a reference)
    /// at least as well as any other object and above the threshold: "put the red apple left
    /// of the apple" with one apple.
    pub moved: Option<String>,
}

impl fmt::Display for NoMatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.role {
            Role::Source => "the object to move",
            Role::Reference => "the reference",
        };
        if let Some(label) = &self.moved {
            return write!(
                f,
                "{what} {:?} names the object being moved ({label:?}); a reference must be \
                 another object in the scene",
                self.phrase
            );
        }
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

/// A scene's labels with their ids, encoded once.
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    ids: Vec<u32>,
    labels: Vec<String>,
    vectors: Vec<Vec<f32>>,
}

impl Labels {
    /// Encodes every label (`objects` as (id, label) in node order).
    pub fn new<'a>(
        encoder: &dyn TextEncoder,
        objects: impl IntoIterator<Item = (u32, &'a str)>,
    ) -> anyhow::Result<Self> {
        let (ids, labels): (Vec<u32>, Vec<String>) =
            objects.into_iter().map(|(id, l)| (id, l.to_string())).unzip();
        let texts: Vec<&str> = labels.iter().map(String::as_str).collect();
        let vectors = encoder.encode_batch(&texts)?;
        Ok(Labels { ids, labels, vectors })
    }

    /// Labels already encoded (the pipeline's cache gives the vectors).
    pub fn from_vectors(ids: Vec<u32>, labels: Vec<String>, vectors: Vec<Vec<f32>>) -> Self {
        Labels { ids, labels, vectors }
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
        Ok(self.resolve_vector(&q, phrase, role, exclude, threshold))
    }

    /// [`Labels::resolve`] for a phrase already encoded as `q`.
    pub fn resolve_vector(
        &self,
        q: &[f32],
        phrase: &str,
        role: Role,
        exclude: Option<usize>,
        threshold: f32,
    ) -> Result<ObjectMatch, NoMatch> {
        let sims: Vec<(usize, f32)> = self
            .vectors
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != exclude)
            .map(|(i, v)| (i, cosine(q, v)))
            .collect();
        // The first of equal maxima wins, so file order breaks exact ties.
        let best = sims
            .iter()
            .copied()
            .fold(None::<(usize, f32)>, |b, (i, s)| match b {
                Some((_, bs)) if bs >= s => b,
                _ => Some((i, s)),
            });
        // When nothing else matches, say so if the phrase names the excluded (moved) object.
        let moved = exclude.filter(|&i| i < self.vectors.len()).and_then(|i| {
            let s = cosine(q, &self.vectors[i]);
            let beaten = best.is_some_and(|(_, b)| b > s);
            (s >= threshold && !beaten).then(|| self.labels[i].clone())
        });
        let Some((index, similarity)) = best else {
            return Err(NoMatch { role, phrase: phrase.to_string(), closest: None, threshold, moved });
        };
        let label = &self.labels[index];
        if similarity < threshold {
            return Err(NoMatch { role, phrase: phrase.to_string(), closest: Some((label.clone(), similarity)), threshold, moved });
        }
        let ties = sims
            .iter()
            .filter(|(_, s)| *s >= similarity - TIE)
            .map(|(i, _)| self.ids[*i])
            .collect();
        Ok(ObjectMatch {
            phrase: phrase.to_string(),
            id: self.ids[index],
            index,
            label: label.clone(),
            similarity,
            ties,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_encoders::StaticEncoder;

    fn scene() -> Vec<(u32, &'static str)> {
        vec![(1, "cyan bowl"), (2, "chocolate bar"), (3, "silver spoon"), (4, "red cube"), (5, "red cube")]
    }

    #[test]
    fn phrases_find_their_objects_and_ties_are_listed() {
        let enc = StaticEncoder::embedded().unwrap();
        let s = scene();
        let labels = Labels::new(&enc, s).unwrap();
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
        let labels = Labels::new(&enc, s).unwrap();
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
        let labels = Labels::new(&enc, [(1, "cup")]).unwrap();
        let e = labels
            .resolve(&enc, "cup", Role::Reference, Some(0), 0.5)
            .unwrap()
            .unwrap_err();
        assert_eq!(e.closest, None);
        assert_eq!(e.to_string(), "the reference \"cup\" names the object being moved (\"cup\"); a reference must be another object in the scene");
    }

    #[test]
    fn a_reference_to_the_moved_object_says_so() {
        let enc = StaticEncoder::embedded().unwrap();
        let labels = Labels::new(&enc, [(3, "red apple"), (7, "green mug")]).unwrap();
        let t = DEFAULT_MIN_SIMILARITY;
        let e = labels.resolve(&enc, "red apple", Role::Reference, Some(0), t).unwrap().unwrap_err();
        assert_eq!(e.moved.as_deref(), Some("red apple"));
        assert!(e.to_string().contains("names the object being moved"), "{e}");
        // A phrase that names neither is still "matches no object".
        let e = labels.resolve(&enc, "purple elephant", Role::Reference, Some(0), t).unwrap().unwrap_err();
        assert_eq!(e.moved, None);
        assert!(e.to_string().contains("matches no object"), "{e}");
    }
}
