//! The reply schema built for each request, and the `response_format` dialects that carry it:
//! none, llama.cpp's `{"type": "json_object", "schema": ...}`, and OpenAI's (and vLLM's)
//! `{"type": "json_schema", "json_schema": {"name": ..., "strict": true, "schema": ...}}`.
//!
//! The schema narrows what a constrained server can generate to what the reader accepts: the
//! action is one of the instruction's words, the source and every reference one of its spans
//! (consecutive words inside one comma-separated part, not starting with an article and holding
//! none), or "robot" for the source, and each predicate one of lingo's twelve canonical names.
//! The reader still checks every reply in full (`reply.rs`): a schema is a hint to the server,
//! never a reason to trust what comes back.

use std::fmt;
use std::str::FromStr;

use serde_json::{Value, json};

use lingo_parse::lexicon::{ARTICLES, ROBOT};
use lingo_parse::words::tokenize;

/// The most words in one candidate span: longer names do not occur in the suite or in everyday
/// instructions, and the enum stays small (at most this many spans per word).
pub const MAX_SPAN_WORDS: usize = 6;

/// lingo's canonical predicate names (lingo-core's `Predicate::ALL`), the enum of the schema,
/// less "between": a reply's relation is one (reference, predicate) pair, and "between" needs
/// two references (the rules parser reads it; docs/guides/parsing.md).
pub fn predicates() -> Vec<&'static str> {
    lingo_core::Predicate::ALL
        .iter()
        .filter(|p| **p != lingo_core::Predicate::Between)
        .map(|p| p.name())
        .collect()
}

/// How the reply is constrained (`LINGO_LLM_RESPONSE_FORMAT`, `--llm-response-format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ResponseFormat {
    /// No `response_format`: every compatible server accepts the request; the reply is free text.
    #[default]
    None,
    /// `{"type": "json_object", "schema": ...}`: llama.cpp's server and llama-cpp-python.
    JsonObject,
    /// `{"type": "json_schema", "json_schema": {...}}`: OpenAI and vLLM.
    JsonSchema,
}

impl ResponseFormat {
    /// Every value, as the setting spells it.
    pub const ALL: [ResponseFormat; 3] =
        [ResponseFormat::None, ResponseFormat::JsonObject, ResponseFormat::JsonSchema];

    /// The setting's spelling.
    pub fn name(self) -> &'static str {
        match self {
            ResponseFormat::None => "none",
            ResponseFormat::JsonObject => "json_object",
            ResponseFormat::JsonSchema => "json_schema",
        }
    }

    /// The request's `response_format` for `instruction`, or `None` when nothing is sent.
    pub fn request_field(self, instruction: &str) -> Option<Value> {
        match self {
            ResponseFormat::None => None,
            ResponseFormat::JsonObject => {
                Some(json!({"type": "json_object", "schema": reply_schema(instruction)}))
            }
            ResponseFormat::JsonSchema => Some(json!({
                "type": "json_schema",
                "json_schema": {
                    "name": "lingo_parse",
                    "strict": true,
                    "schema": reply_schema(instruction),
                },
            })),
        }
    }
}

impl fmt::Display for ResponseFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ResponseFormat {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        ResponseFormat::ALL
            .into_iter()
            .find(|f| f.name() == s.trim())
            .ok_or_else(|| format!("{s:?} is not one of none, json_object, json_schema"))
    }
}

/// The instruction's words that can be the action: alphabetic words (hyphens and apostrophes
/// allowed) other than articles, each once, in order.
pub fn action_words(instruction: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for w in tokenize(instruction) {
        let verbish = w.chars().all(|c| c.is_alphabetic() || c == '-' || c == '\'');
        if verbish && !ARTICLES.contains(&w.as_str()) && !out.contains(&w) {
            out.push(w);
        }
    }
    out
}

/// The spans a source or reference may be: up to [`MAX_SPAN_WORDS`] consecutive words inside
/// one comma-separated part, holding no article, each once, in order of first occurrence.
pub fn candidate_spans(instruction: &str) -> Vec<String> {
    let tokens = tokenize(instruction);
    let mut out: Vec<String> = Vec::new();
    for part in tokens.split(|t| t == ",") {
        for start in 0..part.len() {
            for end in start + 1..=(start + MAX_SPAN_WORDS).min(part.len()) {
                let words = &part[start..end];
                if words.iter().any(|w| ARTICLES.contains(&w.as_str())) {
                    break;
                }
                let span = words.join(" ");
                if !out.contains(&span) {
                    out.push(span);
                }
            }
        }
    }
    out
}

/// The JSON schema of the reply to `instruction` (what the prompt asks for, narrowed to the
/// instruction's own words).
pub fn reply_schema(instruction: &str) -> Value {
    let spans = candidate_spans(instruction);
    let mut sources = spans.clone();
    if !sources.iter().any(|s| s == ROBOT) {
        sources.push(ROBOT.to_string());
    }
    json!({
        "type": "object",
        "properties": {
            "action": {"type": "string", "enum": action_words(instruction)},
            "source": {"type": "string", "enum": sources},
            "target": {
                "type": "array",
                "minItems": 1,
                "maxItems": lingo_core::MAX_STEPS,
                "items": {
                    "type": "array",
                    "prefixItems": [
                        {"type": "string", "enum": spans},
                        {"type": "string", "enum": predicates()},
                    ],
                    "minItems": 2,
                    "maxItems": 2,
                },
            },
        },
        "required": ["action", "source", "target"],
        "additionalProperties": false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_parse::lexicon::canonical_predicate;

    #[test]
    fn spans_stay_inside_parts_and_skip_articles() {
        let s = candidate_spans("Put the red cube left of the blue ring, behind a bowl");
        for want in ["put", "red cube", "red cube left of", "blue ring", "behind", "bowl"] {
            assert!(s.iter().any(|x| x == want), "{want}: {s:?}");
        }
        for never in ["the red cube", "cube left of the", "ring behind", "ring , behind"] {
            assert!(!s.iter().any(|x| x == never), "{never}: {s:?}");
        }
        assert!(s.iter().all(|x| x.split(' ').count() <= MAX_SPAN_WORDS));
        let mut sorted = s.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), s.len(), "each span once");
    }

    #[test]
    fn the_schema_names_the_predicates_and_the_spans() {
        let v = reply_schema("put the red cube left of the blue ring");
        let p = &v["properties"];
        assert_eq!(
            p["action"]["enum"],
            json!(["put", "red", "cube", "left", "of", "blue", "ring"])
        );
        let sources = p["source"]["enum"].as_array().unwrap();
        assert!(sources.contains(&json!("robot")) && sources.contains(&json!("red cube")));
        let pair = &p["target"]["items"]["prefixItems"];
        assert!(pair[0]["enum"].as_array().unwrap().contains(&json!("blue ring")));
        assert_eq!(pair[1]["enum"].as_array().unwrap().len(), 12);
        assert_eq!(v["additionalProperties"], json!(false));
        // Every enum predicate is one the reader maps to itself.
        for name in predicates() {
            assert_eq!(canonical_predicate(name).map(|p| p.to_string()), Some(name.to_string()));
        }
    }

    #[test]
    fn each_dialect_wraps_the_schema_its_own_way() {
        let i = "put the cube in the bowl";
        assert_eq!(ResponseFormat::None.request_field(i), None);
        let o = ResponseFormat::JsonObject.request_field(i).unwrap();
        assert_eq!(
            (o["type"].as_str(), o["schema"]["type"].as_str()),
            (Some("json_object"), Some("object"))
        );
        let s = ResponseFormat::JsonSchema.request_field(i).unwrap();
        assert_eq!(s["type"], "json_schema");
        assert_eq!(s["json_schema"]["strict"], true);
        assert_eq!(s["json_schema"]["schema"], reply_schema(i));
        for f in ResponseFormat::ALL {
            assert_eq!(f.name().parse::<ResponseFormat>(), Ok(f));
        }
        assert!("json".parse::<ResponseFormat>().is_err());
    }
}
