//! Instruction parsers: an instruction in, {action, source, target: [(reference, predicate)]}
//! out (docs/reference/lingo-space.md §6), behind a [`Parser`] trait so that the offline rules parser and an LLM
//! parser are interchangeable. The rules parser and the parse types are lingo-parse's
//! (runtime/parse), which the ROS 2 node runs too; this module adds the LLM parser, `auto`, the
//! check of meaning and the parser's accuracy on the suite.

pub mod accuracy;
mod auto;
pub mod check;
pub mod llm;

use std::fmt;

pub use auto::AutoParser;
pub use lingo_parse::{Distance, Parse, Pick, ROBOT_SOURCE, Relation, RulesParser, Side};
pub use llm::{LlmConfig, LlmError, LlmParser, ResponseFormat};

/// The rules parser's refusals (lingo-parse's `ParseError`).
pub use lingo_parse::ParseError as RulesError;

/// Why an instruction could not be parsed, by any parser.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseError {
    /// The rules parser refused it (every word read, or the words it could not read named).
    Rules(RulesError),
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

impl From<RulesError> for ParseError {
    fn from(e: RulesError) -> Self {
        ParseError::Rules(e)
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::Rules(e) => e.fmt(f),
            ParseError::Llm(e) => e.fmt(f),
            ParseError::Both { rules, llm } => {
                write!(f, "{rules}; the llm parser, asked next, failed too: {llm}")
            }
        }
    }
}

impl ParseError {
    /// Whether the instruction was read and found wrong by the rules (lingo-parse's
    /// `ParseError::is_read_but_invalid`), rather than not read at all.
    pub fn is_read_but_invalid(&self) -> bool {
        matches!(self, ParseError::Rules(e) if e.is_read_but_invalid())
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

impl Parser for RulesParser {
    fn name(&self) -> &'static str {
        RulesParser::NAME
    }

    fn parse(&self, instruction: &str) -> Result<Parse, ParseError> {
        RulesParser::parse(self, instruction).map_err(ParseError::Rules)
    }
}
