//! Instruction parsers: an instruction in, {action, source, target: [(reference, predicate)]}
//! out (docs/reference/lingo-space.md §6), behind a [`Parser`] trait so that the offline rules parser and an LLM
//! parser are interchangeable.

pub mod accuracy;
mod auto;
pub mod check;
mod lexicon;
pub mod llm;
mod phrase;
mod quantity;
mod rules;
mod words;

use std::fmt;

use lingo_core::Predicate;
use lingo_runtime::pipeline::{Pick as PickInput, RelationInput, StatedDistance};
use serde::{Deserialize, Serialize};

pub use auto::AutoParser;
pub use llm::{LlmConfig, LlmError, LlmParser, ResponseFormat};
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

/// A stated distance, a side and a pick: the one schema of parses and of the benchmark's
/// gold parses (lingo-suite's episode format).
pub use lingo_suite::episode::{Distance, Pick, Side};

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

impl Parse {
    /// The relations as the pipeline takes them, in order: "between A and B" as two in a row
    /// (A's and B's, both `Between`), a stated distance and a pick carried on their relation.
    /// The one conversion `lingo ground`, the text benchmark and `lingo send` use.
    pub fn relation_inputs(&self) -> Vec<RelationInput<'_>> {
        let mut out = Vec::with_capacity(self.target.len() + 1);
        for r in &self.target {
            let mut input = RelationInput::text(r.predicate, &r.reference);
            input.distance = r.distance.map(|d| StatedDistance { metres: d.metres, ring: d.ring });
            input.pick = r.pick.as_ref().map(pick_input);
            out.push(input);
            if let Some(b) = &r.and {
                out.push(RelationInput::text(r.predicate, b));
            }
        }
        out
    }

    /// The parse's pick of the object to move, as the pipeline takes it.
    pub fn source_pick_input(&self) -> Option<PickInput<'_>> {
        self.source_pick.as_ref().map(pick_input)
    }
}

/// A pick as the pipeline takes it (its phrases borrowed).
pub fn pick_input(pick: &Pick) -> PickInput<'_> {
    match pick {
        Pick::Relation { predicate, reference } => {
            PickInput::Relation { predicate: *predicate, reference }
        }
        Pick::Order { from, n } => PickInput::Order { from: *from, n: *n },
        Pick::Nearness { reference, farthest } => {
            PickInput::Nearness { reference, farthest: *farthest }
        }
        Pick::Size { larger } => PickInput::Size { larger: *larger },
    }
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
    /// The `llm` parser failed: the service, its reply, or the reply's checks.
    Llm(LlmError),
    /// `--parser auto`: the rules refused and the LLM parser failed too.
    Both {
        /// The rules parser's refusal.
        rules: Box<ParseError>,
        /// The LLM parser's failure.
        llm: Box<ParseError>,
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
            ParseError::Llm(e) => e.fmt(f),
            ParseError::Both { rules, llm } => {
                write!(f, "{rules}; the llm parser, asked next, failed too: {llm}")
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

/// An instruction parser (the offline rules, or an LLM).
pub trait Parser {
    /// The parser's name as the command line spells it ("rules", "llm").
    fn name(&self) -> &'static str;

    /// Parses one instruction.
    fn parse(&self, instruction: &str) -> Result<Parse, ParseError>;

    /// Parses one instruction and names the parser that made the parse (this one, or for
    /// `auto` the one it asked).
    fn parse_named(&self, instruction: &str) -> Result<(Parse, &'static str), ParseError> {
        self.parse(instruction).map(|p| (p, self.name()))
    }
}
