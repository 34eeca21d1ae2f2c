//! Instruction parsers: an instruction in, {action, source, target: [(reference, predicate)]}
//! out (docs/reference/lingo-space.md §6), behind a [`Parser`] trait so that the offline rules parser and an LLM
//! parser are interchangeable.

pub mod accuracy;
pub mod check;
mod lexicon;
pub mod llm;
mod rules;
mod quantity;
mod words;

use std::fmt;

use lingo_core::Predicate;
use serde::{Deserialize, Serialize};

pub use llm::{LlmConfig, LlmError, LlmParser, ResponseFormat};
pub use rules::RulesParser;

/// The source a parse names when the robot moves itself ("move to the front of the table").
pub const ROBOT_SOURCE: &str = lexicon::ROBOT;

/// One (reference, predicate) pair; serialised as a two-element array, as in `lingo ground
/// --json`'s "parse" field.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "(String, Predicate)", into = "(String, Predicate)")]
pub struct Relation {
    /// The reference phrase as written, lower-cased, without its article ("scarlet cube").
    pub reference: String,
    /// The canonical predicate.
    pub predicate: Predicate,
}

impl From<(String, Predicate)> for Relation {
    fn from((reference, predicate): (String, Predicate)) -> Self {
        Relation { reference, predicate }
    }
}

impl From<Relation> for (String, Predicate) {
    fn from(r: Relation) -> Self {
        (r.reference, r.predicate)
    }
}

/// A parsed instruction.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Parse {
    /// The verb, lower-cased ("put", "pack", "move").
    pub action: String,
    /// The object to move, as written without its article, or "robot" for "move to ...".
    pub source: String,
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
    /// "between", "under", "over").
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
    /// The `llm` parser failed: the service, its reply, or the reply's checks.
    Llm(LlmError),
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
                 all hold (no negation, alternatives, between, under or over)"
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
            ParseError::Llm(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ParseError {}

/// An instruction parser (the offline rules, or an LLM).
pub trait Parser {
    /// The parser's name as the command line spells it ("rules", "llm").
    fn name(&self) -> &'static str;

    /// Parses one instruction.
    fn parse(&self, instruction: &str) -> Result<Parse, ParseError>;
}
