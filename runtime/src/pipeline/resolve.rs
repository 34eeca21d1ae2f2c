//! Phrases to scene objects, the one rule every front end uses (`lingo ground`'s source and
//! references, the daemon's moved object named by label, the pipeline's canonical references):
//! a phrase is matched first by the lexicon ([`lingo_encoders::Lexicon::cover`]: every word of
//! the phrase names a word of the label, "scarlet crate" for "red box"), then by the text
//! encoder's cosine similarity ([`Score`]). A phrase that covers some label matches the
//! cheapest cover, whatever its cosine; one that covers none matches the most similar label,
//! and matches nothing (a bad-input error) when that similarity is below the threshold.
//!
//! A label that names no colour (a detector's class: "cup", "Bowl/Basin") is covered by the
//! phrase's other words ([`colourless_cover`]: "red cup" names the "cup", at a cost that puts
//! any label stating the colour first); it does not contradict the colour, it leaves it
//! unstated.
//!
//! **Absent means no** ([`conflict`]): a phrase that covers no label never matches a label its
//! colour word or its head noun contradicts ("yellow cube" is not the yellow bowl, other
//! shape, nor the red cube, other colour), however close the cosine; a synonym, a hypernym or
//! a detector's class name for the word is no contradiction (the lexicon links them). The
//! refusal names the nearest objects and why each was not taken ([`NoMatch::nearest`]).
//! [`Matching::nearest`] keeps the old behaviour: the cosine alone decides.

use std::cmp::Ordering;
use std::fmt;

use lingo_encoders::lexicon::plain_words;
use lingo_encoders::{Cover, EncodeError, Lexicon, TextEncoder, cosine};

/// The default least cosine similarity between a phrase and an object's label (docs/guides/ground.md
/// gives the measurements behind it, for the default static encoder).
pub const DEFAULT_MIN_SIMILARITY: f32 = 0.6;

/// Objects within this similarity of the best are equally good matches (identical labels).
const TIE: f32 = 1e-4;

/// How many of the nearest objects a refusal names.
const NEAREST: usize = 3;

/// The words whose kinds are colours: a unit that is one of them, or names one of them in the
/// lexicon, is a colour word ("scarlet" names "chromatic color").
const COLOURS: [&str; 6] = [
    "color",
    "colour",
    "chromatic color",
    "chromatic colour",
    "achromatic color",
    "achromatic colour",
];

/// How phrases are matched to labels: the least similarity, and whether the cosine alone
/// decides (`nearest`, the behaviour before "absent means no").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matching {
    /// The least cosine similarity for a match without a lexicon cover.
    pub threshold: f32,
    /// Whether a contradicting colour word or head noun is matched anyway (the old behaviour,
    /// `lingo ground --nearest`); the pipeline then refuses no text reference either.
    pub nearest: bool,
}

impl Matching {
    /// Contradictions refused at `threshold` (the default).
    pub fn strict(threshold: f32) -> Self {
        Matching { threshold, nearest: false }
    }
}

/// Why a label is not the one a phrase names although it is close.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Conflict {
    /// The phrase's colour word names none of the label's colour words.
    Colour {
        /// The phrase's colour word.
        phrase: String,
        /// The label's colour word.
        label: String,
    },
    /// The phrase's head noun (its last word) is linked to no word of the label, and both it
    /// and the label's head noun are words the lexicon knows.
    Shape {
        /// The phrase's head noun.
        phrase: String,
        /// The label's head noun.
        label: String,
    },
    /// The heads agree but each names another kind of it: a modifier of the phrase and one of
    /// the label, both words the lexicon knows and neither a colour, linked to no word of the
    /// other ("rice cooker" for "induction cooker", "coffee table" for "side table").
    Kind {
        /// The phrase's modifier.
        phrase: String,
        /// The label's modifier.
        label: String,
    },
}

impl fmt::Display for Conflict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Conflict::Colour { .. } => f.write_str("other colour"),
            Conflict::Shape { .. } => f.write_str("other shape"),
            Conflict::Kind { .. } => f.write_str("other kind"),
        }
    }
}

/// What a cover costs more for each phrase colour word a colourless label leaves unstated
/// ([`colourless_cover`]): more than any one link (a synonym costs 1, a kind of the label word
/// at most 3, a more general word at most 5), so a label that states the colour ranks first.
pub(crate) const UNSTATED_COLOUR_COST: u32 = 6;

/// A cover of a label that names no colour ("cup", "Bowl/Basin": a detector's class, which
/// says nothing of colour) by the phrase without its colour words ("red cup" as "cup"), each
/// left-out colour word costing [`UNSTATED_COLOUR_COST`] and listed in `unstated`. `None` when
/// the label has a colour word, the phrase has none or nothing else, or the rest does not
/// cover the label.
pub(crate) fn colourless_cover(phrase: &str, label: &str) -> Option<Cover> {
    let lexicon = Lexicon::embedded();
    let l = lexicon.units(label);
    if l.is_empty() || l.iter().any(|w| is_colour(lexicon, w)) {
        return None;
    }
    let (colours, rest): (Vec<String>, Vec<String>) =
        lexicon.units(phrase).into_iter().partition(|w| is_colour(lexicon, w));
    if colours.is_empty() || rest.is_empty() {
        return None;
    }
    let mut cover = lexicon.cover(&rest.join(" "), label)?;
    cover.cost += UNSTATED_COLOUR_COST * colours.len() as u32;
    cover.unstated = colours;
    Some(cover)
}

/// Whether `unit` is a colour word ([`COLOURS`]).
fn is_colour(lexicon: &Lexicon, unit: &str) -> bool {
    COLOURS.iter().any(|c| unit == *c || lexicon.names(unit, c).is_some())
}

/// **Absent means no**, the one statement of the rule: the colour word or head noun of
/// `phrase` that contradicts `label`, if any. A phrase colour word contradicts when the label
/// has a colour word and the phrase word is linked ([`Lexicon::link`]) to no word of the label;
/// the phrase's head noun (its last unit, not a colour) contradicts when it is linked to no
/// word of the label and both it and the label's head are words the lexicon knows (a word the
/// lexicon does not know is left to the cosine); and when the heads agree, a modifier of the
/// phrase and one of the label, neither a colour and each linked to no word of the other,
/// make them two kinds of one thing ("rice cooker" is not the induction cooker, "ping pong
/// ball" not the bowling ball; units first, then word by word, so that a compound shows its
/// modifier). A more general phrase ("ball" for "bowling ball") or a more specific one
/// ("wedding ring" for "ring") has a modifier on one side only and is no contradiction. A
/// lexicon cover never conflicts.
pub fn conflict(phrase: &str, label: &str) -> Option<Conflict> {
    let lexicon = Lexicon::embedded();
    let p = lexicon.units(phrase);
    let l = lexicon.units(label);
    let linked = |w: &str| l.iter().any(|x| lexicon.link(w, x).is_some());
    let label_colour = l.iter().find(|w| is_colour(lexicon, w));
    if let Some(c) = label_colour
        && let Some(w) = p.iter().find(|w| is_colour(lexicon, w) && !linked(w))
    {
        return Some(Conflict::Colour { phrase: w.clone(), label: c.clone() });
    }
    let (head, label_head) = (p.last()?, l.last()?);
    let contradicts = !is_colour(lexicon, head)
        && !linked(head)
        && lexicon.knows(head)
        && lexicon.knows(label_head);
    if contradicts {
        return Some(Conflict::Shape { phrase: head.clone(), label: label_head.clone() });
    }
    // Siblings: the same head, and a modifier of each that is no colour and is linked to no
    // word of the other.
    let either = |a: &str, b: &str| lexicon.link(a, b).is_some();
    let modifier = |units: &[String], other: &[String]| -> Option<String> {
        let linked_to_other = |w: &str| other.iter().any(|x| either(w, x));
        units[..units.len() - 1]
            .iter()
            .find(|w| !is_colour(lexicon, w) && !linked_to_other(w))
            .cloned()
    };
    // Word by word, so that a compound ("bowling ball", one unit) shows its modifier too.
    let (pw, lw) = (plain_words(phrase), plain_words(label));
    let same_head = |a: &[String], b: &[String]| {
        let (x, y) = (a.last(), b.last());
        x.zip(y).is_some_and(|(x, y)| x == y || either(x, y))
    };
    for (a, b) in [(&p, &l), (&pw, &lw)] {
        if a.len() >= 2
            && b.len() >= 2
            && same_head(a, b)
            && let (Some(pm), Some(lm)) = (modifier(a, b), modifier(b, a))
        {
            return Some(Conflict::Kind { phrase: pm, label: lm });
        }
    }
    None
}

/// What a phrase names in the scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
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
    /// The lexicon's word-by-word cover that decided the match, when one did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lexicon: Option<Cover>,
}

impl ObjectMatch {
    /// How the phrase was matched, for people: the cover's links, or the similarity.
    pub fn how(&self) -> String {
        match &self.lexicon {
            Some(c) => format!("{c}; similarity {:.2}", self.similarity),
            None => format!("similarity {:.2}", self.similarity),
        }
    }
}

/// How well a phrase names one label: the lexicon's cover, if any, and the cosine of their
/// encodings. The one ranking every match uses (the pipeline and `lingo encoders eval`).
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// The lexicon's cheapest cover of the label by the phrase.
    pub cover: Option<Cover>,
    /// Cosine similarity of the two encodings.
    pub cosine: f32,
    /// The phrase's word that contradicts the label, when no cover links them ([`conflict`]).
    pub conflict: Option<Conflict>,
}

impl Score {
    /// Scores `phrase` (encoded as `q`) against `label` (encoded as `v`).
    pub fn of(q: &[f32], phrase: &str, v: &[f32], label: &str) -> Score {
        let cover =
            Lexicon::embedded().cover(phrase, label).or_else(|| colourless_cover(phrase, label));
        let conflict = if cover.is_some() { None } else { conflict(phrase, label) };
        Score { cover, conflict, cosine: cosine(q, v) }
    }

    /// Whether the phrase is accepted for the label at `threshold`: a cover always is,
    /// otherwise the cosine must reach it and no word may contradict the label.
    pub fn accepted(&self, threshold: f32) -> bool {
        self.accepted_by(Matching::strict(threshold))
    }

    /// [`Score::accepted`] under `matching`: with [`Matching::nearest`] a contradiction is
    /// no bar.
    pub fn accepted_by(&self, matching: Matching) -> bool {
        self.cover.is_some()
            || (self.cosine >= matching.threshold && (matching.nearest || self.conflict.is_none()))
    }

    /// Ranking: a cover before none, the cheaper cover first, then the higher cosine.
    pub fn rank(&self, other: &Score) -> Ordering {
        match (&self.cover, &other.cover) {
            (Some(a), Some(b)) => b.cost.cmp(&a.cost).then(self.cosine.total_cmp(&other.cosine)),
            (Some(_), None) => Ordering::Greater,
            (None, Some(_)) => Ordering::Less,
            (None, None) => self.cosine.total_cmp(&other.cosine),
        }
    }

    /// Whether `other` ranks as well as this score, cosines within `TIE`.
    fn ties_with(&self, other: &Score) -> bool {
        self.cover.as_ref().map(|c| c.cost) == other.cover.as_ref().map(|c| c.cost)
            && other.cosine >= self.cosine - TIE
    }
}

/// Which phrase of the parse failed to match.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// The object to move.
    Source,
    /// A reference object.
    Reference,
}

/// One of the objects nearest a phrase that matched none, and why it was not taken.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Nearest {
    /// The object's id.
    pub id: u32,
    /// Its label.
    pub label: String,
    /// The cosine similarity of phrase and label.
    pub similarity: f32,
    /// The contradicting word, when one barred it; `None`: the similarity was too low.
    pub conflict: Option<Conflict>,
}

impl fmt::Display for Nearest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} #{} (", self.label, self.id)?;
        match &self.conflict {
            Some(c) => write!(f, "{c}, ")?,
            None => f.write_str("too different, ")?,
        }
        write!(f, "similarity {:.2})", self.similarity)
    }
}

/// A phrase that matches no object.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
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
    /// The objects nearest the phrase, best first (at most three), each with why it was not
    /// taken.
    pub nearest: Vec<Nearest>,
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
        if self.closest.is_none() {
            return write!(f, " (no other object to refer to)");
        }
        write!(f, " (no {}; nearest: ", self.phrase)?;
        for (k, n) in self.nearest.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{n}")?;
        }
        write!(f, "; least similarity {:.2})", self.threshold)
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
    ) -> Result<Self, EncodeError> {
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

    /// The objects labelled exactly `label` (rule 1's normalised labels), as matches of the
    /// phrase `label` with similarity 1, in object order.
    pub fn labelled(&self, label: &str) -> Vec<ObjectMatch> {
        let all: Vec<usize> = (0..self.labels.len()).filter(|&i| self.labels[i] == label).collect();
        let ties: Vec<u32> = all.iter().map(|&i| self.ids[i]).collect();
        all.iter()
            .map(|&index| ObjectMatch {
                phrase: label.to_string(),
                id: self.ids[index],
                index,
                label: self.labels[index].clone(),
                similarity: 1.0,
                ties: ties.clone(),
                lexicon: None,
            })
            .collect()
    }

    /// The object `phrase` names, never the object at index `exclude`.
    pub fn resolve(
        &self,
        encoder: &dyn TextEncoder,
        phrase: &str,
        role: Role,
        exclude: Option<usize>,
        matching: Matching,
    ) -> Result<Result<ObjectMatch, NoMatch>, EncodeError> {
        let q = encoder.encode(phrase)?;
        Ok(self.resolve_vector(&q, phrase, role, exclude, matching))
    }

    /// [`Labels::resolve`] for a phrase already encoded as `q`.
    pub fn resolve_vector(
        &self,
        q: &[f32],
        phrase: &str,
        role: Role,
        exclude: Option<usize>,
        matching: Matching,
    ) -> Result<ObjectMatch, NoMatch> {
        let threshold = matching.threshold;
        let score = |i: usize| Score::of(q, phrase, &self.vectors[i], &self.labels[i]);
        let scores: Vec<(usize, Score)> = (0..self.vectors.len())
            .filter(|i| Some(*i) != exclude)
            .map(|i| (i, score(i)))
            .collect();
        // The first of equal maxima wins, so file order breaks exact ties.
        let best = scores.iter().fold(None::<&(usize, Score)>, |b, x| match b {
            Some(b) if b.1.rank(&x.1) != Ordering::Less => Some(b),
            _ => Some(x),
        });
        // When nothing else matches, say so if the phrase names the excluded (moved) object.
        let moved = exclude.filter(|&i| i < self.vectors.len()).and_then(|i| {
            let s = score(i);
            let beaten = best.is_some_and(|(_, b)| b.rank(&s) == Ordering::Greater);
            (s.accepted_by(matching) && !beaten).then(|| self.labels[i].clone())
        });
        let no_match = |closest| NoMatch {
            role,
            phrase: phrase.to_string(),
            closest,
            threshold,
            moved: moved.clone(),
            nearest: self.nearest(&scores),
        };
        // A contradicted label is no match: the best is the best of the others.
        let admitted: Vec<&(usize, Score)> =
            scores.iter().filter(|(_, s)| s.accepted_by(matching)).collect();
        let best = match admitted.iter().copied().fold(None::<&(usize, Score)>, |b, x| match b {
            Some(b) if b.1.rank(&x.1) != Ordering::Less => Some(b),
            _ => Some(x),
        }) {
            Some(b) => b.clone(),
            None => {
                let closest = best.map(|(i, s)| (self.labels[*i].clone(), s.cosine));
                return Err(no_match(closest));
            }
        };
        let (index, best) = best;
        let label = &self.labels[index];
        let ties =
            admitted.iter().filter(|(_, s)| best.ties_with(s)).map(|(i, _)| self.ids[*i]).collect();
        Ok(ObjectMatch {
            phrase: phrase.to_string(),
            id: self.ids[index],
            index,
            label: label.clone(),
            similarity: best.cosine,
            ties,
            lexicon: best.cover,
        })
    }
}

impl Labels {
    /// The objects nearest a phrase, by similarity, best first, at most [`NEAREST`].
    fn nearest(&self, scores: &[(usize, Score)]) -> Vec<Nearest> {
        let mut by: Vec<&(usize, Score)> = scores.iter().collect();
        by.sort_by(|a, b| b.1.cosine.total_cmp(&a.1.cosine));
        by.iter()
            .take(NEAREST)
            .map(|(i, s)| Nearest {
                id: self.ids[*i],
                label: self.labels[*i].clone(),
                similarity: s.cosine,
                conflict: s.conflict.clone(),
            })
            .collect()
    }
}

/// The label text the network should see for reference `phrase`, among `labels` (object
/// order; `None` for an object without one): the label the phrase covers when its cheapest
/// covers (the object at `exclude` left out) all carry one label text ("scarlet hexahedron" ->
/// "red cube", twins included); `None` when no label is covered or the cheapest covers
/// disagree ("the cube" with a red and a blue cube), and the phrase itself is embedded. Only
/// the texts are read: nothing is encoded.
pub fn canonical<'a>(
    labels: &[Option<&'a str>],
    phrase: &str,
    exclude: Option<usize>,
) -> Option<&'a str> {
    let lexicon = Lexicon::embedded();
    let covers: Vec<(&'a str, u32)> = labels
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != exclude)
        .filter_map(|(_, l)| l.and_then(|l| lexicon.cover(phrase, l).map(|c| (l, c.cost))))
        .collect();
    let least = covers.iter().map(|c| c.1).min()?;
    let mut best = covers.iter().filter(|c| c.1 == least).map(|c| c.0);
    let first = best.next()?;
    best.all(|l| l == first).then_some(first)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_encoders::StaticEncoder;

    fn scene() -> Vec<(u32, &'static str)> {
        vec![
            (1, "cyan bowl"),
            (2, "chocolate bar"),
            (3, "silver spoon"),
            (4, "red cube"),
            (5, "red cube"),
        ]
    }

    #[test]
    fn phrases_find_their_objects_and_ties_are_listed() {
        let enc = StaticEncoder::embedded().unwrap();
        let s = scene();
        let labels = Labels::new(&enc, s).unwrap();
        let t = Matching::strict(DEFAULT_MIN_SIMILARITY);
        let m = labels.resolve(&enc, "chocolate", Role::Reference, None, t).unwrap().unwrap();
        assert_eq!(m.id, 2);
        let m = labels.resolve(&enc, "spoon", Role::Reference, None, t).unwrap().unwrap();
        assert_eq!(m.id, 3);
        let m = labels.resolve(&enc, "red cube", Role::Reference, None, t).unwrap().unwrap();
        assert_eq!((m.id, m.ties.clone()), (4, vec![4, 5]));
        assert!((m.similarity - 1.0).abs() < 1e-5);
        // The moved object is never its own reference.
        let m = labels.resolve(&enc, "cyan bowl", Role::Reference, Some(0), t).unwrap();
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
                Matching::strict(DEFAULT_MIN_SIMILARITY),
            )
            .unwrap()
            .unwrap_err();
        assert!(
            e.to_string().starts_with(
                "the reference \"purple elephant\" matches no object in the scene (no purple \
                 elephant; nearest: "
            ),
            "{e}"
        );
        let labels = Labels::new(&enc, [(1, "cup")]).unwrap();
        let e = labels
            .resolve(&enc, "cup", Role::Reference, Some(0), Matching::strict(0.5))
            .unwrap()
            .unwrap_err();
        assert_eq!(e.closest, None);
        assert_eq!(
            e.to_string(),
            "the reference \"cup\" names the object being moved (\"cup\"); a reference must be another object in the scene"
        );
    }

    #[test]
    fn the_lexicon_matches_synonyms_the_cosine_misses_and_says_how() {
        let enc = StaticEncoder::embedded_v2().unwrap();
        let labels = Labels::new(
            &enc,
            [(1, "red box"), (2, "blue box"), (3, "green ball"), (4, "red cube")],
        )
        .unwrap();
        let t = Matching::strict(DEFAULT_MIN_SIMILARITY);
        let m = labels.resolve(&enc, "scarlet crate", Role::Reference, None, t).unwrap().unwrap();
        assert_eq!((m.id, m.ties.clone()), (1, vec![1]));
        let cover = m.lexicon.clone().expect("a lexicon cover");
        assert_eq!(cover.links[1].relation, lingo_encoders::lexicon::Naming::KindOf);
        assert!(m.how().starts_with("lexicon: \"scarlet\" for \"red\""), "{}", m.how());
        assert!(m.similarity < 0.9, "the cosine alone would not have been sure: {}", m.similarity);
        // The same words: no lexicon note beyond "the same words"; a cover beats a higher cosine.
        let m = labels.resolve(&enc, "red box", Role::Reference, None, t).unwrap().unwrap();
        assert_eq!((m.id, m.lexicon.map(|c| c.cost)), (1, Some(0)));
        // Canonical text for the network: one label text, or none when covers disagree.
        let texts = [Some("red box"), Some("blue box"), Some("green ball"), None];
        assert_eq!(canonical(&texts, "the scarlet crate", None), Some("red box"));
        assert_eq!(
            canonical(&texts, "scarlet crate", Some(0)),
            None,
            "the moved object is left out"
        );
        assert_eq!(canonical(&texts, "purple elephant", None), None);
        let twins = [Some("red cube"), Some("red cube"), Some("blue cube")];
        assert_eq!(canonical(&twins, "scarlet block", None), Some("red cube"));
        assert_eq!(canonical(&twins, "cube", None), None, "covers of two label texts");
    }

    #[test]
    fn absent_means_no_a_contradicting_colour_or_shape_never_matches() {
        let enc = StaticEncoder::embedded_v2().unwrap();
        let labels =
            Labels::new(&enc, [(4, "yellow bowl"), (2, "red cube"), (7, "green mug")]).unwrap();
        let t = Matching::strict(DEFAULT_MIN_SIMILARITY);
        let e = labels.resolve(&enc, "yellow cube", Role::Reference, None, t).unwrap().unwrap_err();
        let why: Vec<(u32, Option<Conflict>)> =
            e.nearest.iter().map(|n| (n.id, n.conflict.clone())).collect();
        let colour = Conflict::Colour { phrase: "yellow".into(), label: "red".into() };
        let shape = Conflict::Shape { phrase: "cube".into(), label: "bowl".into() };
        assert!(why.contains(&(2, Some(colour))), "{why:?}");
        assert!(why.contains(&(4, Some(shape))), "{why:?}");
        let text = e.to_string();
        assert!(text.contains("no yellow cube; nearest: "), "{text}");
        assert!(text.contains("red cube #2 (other colour"), "{text}");
        assert!(text.contains("yellow bowl #4 (other shape"), "{text}");
        // The old behaviour on request: the nearest object, whatever its words.
        let nearest = Matching { nearest: true, ..t };
        let m = labels.resolve(&enc, "yellow cube", Role::Reference, None, nearest).unwrap();
        assert!(m.is_ok(), "{m:?}");
        // Synonyms and hypernyms are no contradiction.
        for (phrase, id) in [("scarlet hexahedron", 2), ("the red block", 2), ("yellow dish", 4)] {
            let m = labels.resolve(&enc, phrase, Role::Reference, None, t).unwrap().unwrap();
            assert_eq!(m.id, id, "{phrase}");
        }
        // A word the lexicon does not know is left to the cosine.
        assert_eq!(conflict("yellow bowlx", "yellow bowl"), None);
        assert_eq!(conflict("chocolate", "chocolate bar"), None);
        assert_eq!(conflict("spoon", "silver spoon"), None);
        assert!(matches!(conflict("blue bowl", "yellow bowl"), Some(Conflict::Colour { .. })));
    }

    #[test]
    fn two_kinds_of_one_thing_contradict_and_a_more_general_or_specific_name_does_not() {
        let kind = |p: &str, l: &str| matches!(conflict(p, l), Some(Conflict::Kind { .. }));
        assert!(kind("rice cooker", "induction cooker"));
        assert!(kind("ping pong ball", "bowling ball"), "a compound shows its modifier");
        assert!(kind("lion figure", "rhino figure"));
        for (p, l) in
            [("ball", "bowling ball"), ("wedding ring", "ring"), ("red cup", "porcelain cup")]
        {
            assert_eq!(conflict(p, l), None, "{p} for {l}");
        }
        let Some(Conflict::Kind { phrase, label }) = conflict("rice cooker", "induction cooker")
        else {
            unreachable!()
        };
        assert_eq!((phrase.as_str(), label.as_str()), ("rice", "induction"));
        assert_eq!(Conflict::Kind { phrase, label }.to_string(), "other kind");
        // Head with head: "tote bag" does not cover "duffel bag" by pairing across.
        assert_eq!(Lexicon::embedded().cover("tote bag", "duffel bag"), None);
        assert!(Lexicon::embedded().cover("crimson hexahedron", "red cube").is_some());
    }

    #[test]
    fn a_colourless_detector_label_leaves_the_colour_unstated() {
        let enc = StaticEncoder::embedded_v2().unwrap();
        // A detector's classes, as rule 1 normalises them: no colour in the labels.
        let norm = super::super::perception::normalise_label;
        let (bowl, pan) = (norm("Bowl/Basin"), norm("frying_pan"));
        let labels =
            Labels::new(&enc, [(1, "cup"), (2, bowl.as_str()), (3, pan.as_str()), (4, "red cube")])
                .unwrap();
        let t = Matching::strict(DEFAULT_MIN_SIMILARITY);
        for (phrase, id) in [("the red cup", 1), ("the orange bowl", 2), ("the black skillet", 3)] {
            let m = labels.resolve(&enc, phrase, Role::Reference, None, t).unwrap().unwrap();
            assert_eq!(m.id, id, "{phrase}");
            let cover = m.lexicon.as_ref().expect("a cover");
            assert_eq!(cover.unstated.len(), 1, "{phrase}: {cover:?}");
            assert!(m.how().contains("not stated by the label"), "{}", m.how());
        }
        // A label that states a colour still contradicts another one, and wins over a
        // colourless one when it states the phrase's.
        let c = colourless_cover("red cup", "blue cup");
        assert_eq!(c, None);
        assert!(matches!(conflict("blue cube", "red cube"), Some(Conflict::Colour { .. })));
        let both = Labels::new(&enc, [(1, "cube"), (2, "red cube")]).unwrap();
        assert_eq!(
            both.resolve(&enc, "red cube", Role::Reference, None, t).unwrap().unwrap().id,
            2
        );
        assert_eq!(
            both.resolve(&enc, "blue cube", Role::Reference, None, t).unwrap().unwrap().id,
            1
        );
        // Nor does the colour alone cover anything, or another head noun.
        assert_eq!(colourless_cover("red", "cup"), None);
        assert_eq!(colourless_cover("red bowl", "cup"), None);
    }

    #[test]
    fn a_reference_to_the_moved_object_says_so() {
        let enc = StaticEncoder::embedded().unwrap();
        let labels = Labels::new(&enc, [(3, "red apple"), (7, "green mug")]).unwrap();
        let t = Matching::strict(DEFAULT_MIN_SIMILARITY);
        let e =
            labels.resolve(&enc, "red apple", Role::Reference, Some(0), t).unwrap().unwrap_err();
        assert_eq!(e.moved.as_deref(), Some("red apple"));
        assert!(e.to_string().contains("names the object being moved"), "{e}");
        // A phrase that names neither is still "matches no object".
        let e = labels
            .resolve(&enc, "purple elephant", Role::Reference, Some(0), t)
            .unwrap()
            .unwrap_err();
        assert_eq!(e.moved, None);
        assert!(e.to_string().contains("matches no object"), "{e}");
    }
}
