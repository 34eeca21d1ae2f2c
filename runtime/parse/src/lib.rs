//! lingo's instruction parser, offline and deterministic: an instruction in, {action, source,
//! target: [(reference, predicate, extras)]} out (docs/guides/parsing.md). The types of a parse
//! are the one schema of every parser (the host's LLM parser returns them too) and of the
//! benchmark's gold parses; [`RulesParser`] is the table-driven parser that every front end
//! runs: `lingo ground`, the benchmark's text mode and the ROS 2 node (whose requests may carry
//! the instruction's text).
//!
//! The crate needs lingo-core and serde alone, so a process beside the robot (the ROS 2 node,
//! a planner) parses instructions without tract, iceoryx2 or the host tools.

pub mod lexicon;
mod phrase;
mod quantity;
mod rules;
pub mod words;

use std::fmt;

use lingo_core::Predicate;
use serde::{Deserialize, Serialize};

pub use lingo_core::Side;
pub use rules::RulesParser;

/// The source a parse names when the robot moves itself ("move to the front of the table").
pub const ROBOT_SOURCE: &str = lexicon::ROBOT;

/// One relation: a reference and a predicate, with what some instructions add: a stated
/// distance ("10 cm left of the plate"), a second reference ("between the bowl and the
/// plate") and a way to pick the reference among same-named objects ("the rightmost cup").
///
/// Serialised as `[reference, predicate]`, as in `lingo ground --json`'s "parse" field, with a
/// third element, an object of the extras present, only when there are any:
/// `["plate", "left", {"distance": {"metres": 0.1}}]` (docs/guides/parsing.md, "Interface").
#[derive(Clone, Debug, PartialEq)]
pub struct Relation {
    /// The reference phrase as written, lower-cased, without its article ("scarlet cube").
    pub reference: String,
    /// The canonical predicate.
    pub predicate: Predicate,
    /// The distance the instruction states, if it does.
    pub distance: Option<Distance>,
    /// The second reference of "between A and B" (`predicate` is then `Between`).
    pub and: Option<String>,
    /// How the reference is picked among objects of its name, if the instruction says.
    pub pick: Option<Pick>,
}

impl Relation {
    /// A plain relation: a reference and a predicate, no extras.
    pub fn new(reference: impl Into<String>, predicate: Predicate) -> Self {
        Relation { reference: reference.into(), predicate, distance: None, and: None, pick: None }
    }

    fn extras(&self) -> Option<Extras> {
        let e = Extras { distance: self.distance, and: self.and.clone(), pick: self.pick.clone() };
        (e.distance.is_some() || e.and.is_some() || e.pick.is_some()).then_some(e)
    }
}

/// The third element of a serialised [`Relation`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Extras {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    distance: Option<Distance>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    and: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pick: Option<Pick>,
}

impl Serialize for Relation {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let extras = self.extras();
        let mut t = s.serialize_tuple(if extras.is_some() { 3 } else { 2 })?;
        t.serialize_element(&self.reference)?;
        t.serialize_element(&self.predicate)?;
        if let Some(e) = &extras {
            t.serialize_element(e)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Relation {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            Plain((String, Predicate)),
            Extended((String, Predicate, Extras)),
        }
        Ok(match Form::deserialize(d)? {
            Form::Plain((reference, predicate)) => Relation::new(reference, predicate),
            Form::Extended((reference, predicate, e)) => {
                Relation { reference, predicate, distance: e.distance, and: e.and, pick: e.pick }
            }
        })
    }
}

/// A distance an instruction states, in metres (docs/guides/parsing.md, "Distances"); the gold
/// parse's and the parser's alike.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distance {
    /// The gap between the two footprints: along the relation's direction for a directional
    /// relation ("10 cm left of"), the shortest gap for a ring ("10 cm from").
    pub metres: f32,
    /// "10 cm from X", "10 cm away from X": a ring around the reference rather than a side.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ring: bool,
}

/// How a phrase picks one of several objects that its name matches (docs/guides/parsing.md,
/// "Referring expressions").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "by", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Pick {
    /// The one in a relation to another object: "the ring behind the cube", "the cup that is
    /// left of the plate".
    Relation {
        /// The relation's predicate.
        predicate: Predicate,
        /// The other object's phrase.
        reference: String,
    },
    /// The `n`-th counted from a side, 1 the first: "the rightmost cup" (right, 1), "the second
    /// bowl from the front" (front, 2), "the cup on the left" (left, 1).
    Order {
        /// The side counted from.
        from: Side,
        /// The position, from 1.
        n: u8,
    },
    /// The one nearest to another object ("the cup nearest the plate"), or farthest from it.
    Nearness {
        /// The other object's phrase.
        reference: String,
        /// "farthest from" rather than "nearest".
        farthest: bool,
    },
    /// By footprint area: "the larger ring", "the smallest bowl".
    Size {
        /// The larger (largest) rather than the smaller (smallest).
        larger: bool,
    },
}

/// A parsed instruction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parse {
    /// The verb, lower-cased ("put", "pack", "move"; "belongs" in "the cup belongs ...").
    pub action: String,
    /// The object to move, as written without its article, or "robot" for "move to ...".
    pub source: String,
    /// How the object to move is picked among objects of its name ("the leftmost cup").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_pick: Option<Pick>,
    /// The relations in instruction order, repeats kept.
    pub target: Vec<Relation>,
}

/// Why an instruction could not be parsed.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseError {
    /// The instruction has no words.
    Empty,
    /// The first word is not a verb the parser knows.
    NoAction {
        /// The word found instead.
        word: String,
    },
    /// The instruction names no object to move and its verb needs one ("put to the left of").
    NoSource {
        /// The instruction.
        instruction: String,
    },
    /// The instruction holds no relation phrase at all.
    NoRelation {
        /// The instruction.
        instruction: String,
    },
    /// A part that should hold a relation ("the blorp of the cube") could not be read.
    UnreadRelation {
        /// The part, as normalised words.
        part: String,
    },
    /// A relation phrase is not followed by a reference ("to the left of" at the end).
    NoReference {
        /// The relation phrase.
        relation: String,
    },
    /// The instruction uses a word the parser refuses rather than misreads ("or", "not",
    /// "under", "over").
    Unsupported {
        /// The word.
        word: String,
    },
    /// A repeated clause moves a different object ("put the X ... and put the Y ...").
    TwoSources {
        /// The first object.
        first: String,
        /// The other object.
        second: String,
    },
    /// A reference names the object being moved ("put the red apple left of the red apple").
    SelfReference {
        /// The reference phrase.
        phrase: String,
    },
    /// Words inside a name that the parser does not read as part of it: a number or a
    /// length ("cyan bowl 10 cm"), which belongs before the relation or after "by".
    NumberInName {
        /// The words that could not be read.
        words: String,
        /// The name they were found in.
        name: String,
    },
    /// A stated distance that cannot be meant: zero or negative ("-5 cm left of").
    BadDistance {
        /// The distance as written.
        text: String,
    },
    /// A distance with a relation that has no distance ("10 cm in the box").
    DistanceWithout {
        /// The distance as written.
        text: String,
        /// The relation's predicate.
        predicate: Predicate,
    },
    /// "between" without two references ("between the bowl"), or with the same one twice.
    Between {
        /// What was read after "between".
        part: String,
        /// Why it is not two references.
        problem: &'static str,
    },
    /// A pronoun ("it", "its") with nothing before it to name.
    DanglingPronoun {
        /// The pronoun.
        word: String,
    },
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::Empty => f.write_str("empty instruction"),
            ParseError::NoAction { word } => write!(
                f,
                "could not read an action in \"{word}\": expected a verb such as put, place, \
                 move or pack"
            ),
            ParseError::NoSource { instruction } => {
                write!(f, "could not read the object to move in \"{instruction}\"")
            }
            ParseError::NoRelation { instruction } => write!(
                f,
                "no relation in \"{instruction}\": expected a phrase such as \"left of\", \
                 \"behind\", \"in\" or \"close to\""
            ),
            ParseError::UnreadRelation { part } => {
                write!(f, "could not read a relation in \"{part}\"")
            }
            ParseError::NoReference { relation } => {
                write!(f, "\"{relation}\" is not followed by a reference object")
            }
            ParseError::Unsupported { word } => write!(
                f,
                "\"{word}\" is not supported: instructions are one object and relations that \
                 all hold (no negation, alternatives, under or over)"
            ),
            ParseError::TwoSources { first, second } => write!(
                f,
                "the instruction moves two objects, \"{first}\" and \"{second}\"; one per \
                 instruction"
            ),
            ParseError::SelfReference { phrase } => write!(
                f,
                "the reference \"{phrase}\" names the object being moved; a reference must be \
                 another object"
            ),
            ParseError::NumberInName { words, name } => write!(
                f,
                "could not read \"{words}\" in \"{name}\": a distance goes right before its \
                 relation (\"10 cm left of the plate\") or after its reference (\"left of the \
                 plate by 10 cm\"), and a number needs a unit"
            ),
            ParseError::BadDistance { text } => {
                write!(f, "the distance \"{text}\" is not more than zero")
            }
            ParseError::DistanceWithout { text, predicate } => write!(
                f,
                "the distance \"{text}\" goes with a direction (\"10 cm left of\") or a ring \
                 (\"10 cm from\"), not with \"{predicate}\""
            ),
            ParseError::Between { part, problem } => {
                write!(f, "could not read \"between {part}\": {problem}")
            }
            ParseError::DanglingPronoun { word } => {
                write!(f, "\"{word}\" names no object said before it")
            }
        }
    }
}

impl ParseError {
    /// Whether the instruction was read and found wrong (a self-reference, two objects to move,
    /// a distance that is not a length or has no side, "between" without two references, a
    /// number inside a name, a pronoun with nothing to name), rather than not read at all.
    pub fn is_read_but_invalid(&self) -> bool {
        matches!(
            self,
            ParseError::SelfReference { .. }
                | ParseError::TwoSources { .. }
                | ParseError::BadDistance { .. }
                | ParseError::DistanceWithout { .. }
                | ParseError::Between { .. }
                | ParseError::NumberInName { .. }
                | ParseError::DanglingPronoun { .. }
        )
    }
}

impl std::error::Error for ParseError {}
