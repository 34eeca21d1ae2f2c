//! Reading the `llm` parser's reply: the message content must be exactly one JSON object
//! (optionally inside one ```json fence), deserialised strictly, checked against the schema,
//! its predicates mapped through the rules parser's lexicon and its phrases checked against the
//! instruction (a reference that names the moved object is refused too). Text that is not JSON
//! is [`LlmError::Format`]; JSON of the wrong shape is [`LlmError::Schema`]. Nothing in the
//! reply is ever evaluated or executed.

use lingo_core::Predicate;
use serde::Deserialize;

use super::LlmError;
use crate::parse::{Parse, Relation};
use lingo_parse::lexicon::{ROBOT, canonical_predicate};
use lingo_parse::words::{occurs_in, same_phrase, tokenize, words};

/// The longest message content read, in bytes; a longer reply is not a parse.
pub const MAX_CONTENT_BYTES: usize = 8 * 1024;

/// The longest action, source or reference, in characters.
pub const MAX_PHRASE_CHARS: usize = 80;

/// The most relations in one reply (lingo-core's `MAX_STEPS`).
pub const MAX_RELATIONS: usize = lingo_core::MAX_STEPS;

/// The reply object exactly as the prompt asks for it; any other key is an error.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReply {
    action: String,
    source: String,
    /// `[reference, predicate]` pairs: serde reads a two-element array and nothing else.
    target: Vec<(String, String)>,
}

/// The JSON text inside the content: the content itself, or the body of one code fence
/// (` ``` ` or ` ```json `) that spans the whole content.
fn json_text(content: &str) -> Result<&str, LlmError> {
    let c = content.trim();
    match c.strip_prefix("```") {
        Some(rest) => {
            let (lang, body) = rest
                .split_once('\n')
                .ok_or_else(|| LlmError::format("a code fence with nothing inside"))?;
            if !(lang.trim().is_empty() || lang.trim().eq_ignore_ascii_case("json")) {
                return Err(LlmError::format(format!(
                    "a code fence of language {:?}, expected json",
                    lang.trim()
                )));
            }
            Ok(body
                .trim_end()
                .strip_suffix("```")
                .ok_or_else(|| LlmError::format("a code fence that is not closed at the end"))?
                .trim())
        }
        None => Ok(c),
    }
}

/// The reply object: the text must be valid JSON ([`LlmError::Format`] otherwise, with
/// serde's position), one object, and of exactly the reply's shape ([`LlmError::Schema`]).
fn raw_reply(text: &str) -> Result<RawReply, LlmError> {
    if text.is_empty() {
        return Err(LlmError::format("no JSON in the reply"));
    }
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| LlmError::format(e.to_string()))?;
    let kind = match &value {
        serde_json::Value::Object(_) => None,
        serde_json::Value::Array(_) => Some("an array"),
        serde_json::Value::String(_) => Some("a string"),
        serde_json::Value::Number(_) => Some("a number"),
        serde_json::Value::Bool(_) => Some("a boolean"),
        serde_json::Value::Null => Some("null"),
    };
    if let Some(kind) = kind {
        return Err(LlmError::schema(format!("the reply is {kind}, not one object")));
    }
    // From the text again, not from the value: a map would hide duplicate keys.
    serde_json::from_str(text).map_err(|e| LlmError::schema(e.to_string()))
}

/// Checks one string field: non-empty, bounded, no control characters; returns its words.
fn field(name: &str, value: &str) -> Result<Vec<String>, LlmError> {
    if value.chars().count() > MAX_PHRASE_CHARS {
        return Err(LlmError::schema(format!(
            "{name} is longer than {MAX_PHRASE_CHARS} characters"
        )));
    }
    if value.chars().any(char::is_control) {
        return Err(LlmError::schema(format!("{name} contains control characters")));
    }
    let w = words(value);
    if w.is_empty() {
        return Err(LlmError::schema(format!("{name} is empty")));
    }
    Ok(w)
}

/// Turns the message content into a parse of `instruction`, or says why it is not one; the
/// error carries the content as the reply it quotes.
pub(crate) fn interpret(content: &str, instruction: &str) -> Result<Parse, LlmError> {
    read(content, instruction).map_err(|e| e.with_reply(content))
}

fn read(content: &str, instruction: &str) -> Result<Parse, LlmError> {
    if content.len() > MAX_CONTENT_BYTES {
        return Err(LlmError::format(format!(
            "the reply has {} bytes, at most {MAX_CONTENT_BYTES} are read",
            content.len()
        )));
    }
    let raw = raw_reply(json_text(content)?)?;
    let said = tokenize(instruction);
    let action = field("action", &raw.action)?;
    if !action.iter().all(|w| w.chars().all(|c| c.is_alphabetic() || c == '-' || c == '\'')) {
        return Err(LlmError::schema(format!("action {:?} is not a verb phrase", raw.action)));
    }
    let source = field("source", &raw.source)?;
    let source = source.join(" ");
    if source != ROBOT && !occurs_in(&words(&source), &said) {
        return Err(LlmError::Hallucinated {
            field: "source",
            phrase: source,
            reply: String::new(),
        });
    }
    if raw.target.is_empty() {
        return Err(LlmError::schema("target is empty: no relation"));
    }
    if raw.target.len() > MAX_RELATIONS {
        return Err(LlmError::schema(format!(
            "target has {} relations, at most {MAX_RELATIONS} are allowed",
            raw.target.len()
        )));
    }
    let mut target = Vec::with_capacity(raw.target.len());
    for (reference, predicate) in &raw.target {
        let r = field("a reference", reference)?;
        if !occurs_in(&r, &said) {
            return Err(LlmError::Hallucinated {
                field: "reference",
                phrase: r.join(" "),
                reply: String::new(),
            });
        }
        if source != ROBOT && same_phrase(&r, &words(&source)) {
            return Err(LlmError::SelfReference { phrase: r.join(" "), reply: String::new() });
        }
        if predicate.chars().count() > MAX_PHRASE_CHARS {
            return Err(LlmError::schema(format!(
                "a predicate is longer than {MAX_PHRASE_CHARS} characters"
            )));
        }
        let p = canonical_predicate(predicate).filter(|p| *p != Predicate::Between).ok_or_else(
            || LlmError::UnknownPredicate { predicate: predicate.clone(), reply: String::new() },
        )?;
        target.push(Relation::new(r.join(" "), p));
    }
    Ok(Parse { action: action.join(" "), source, source_pick: None, target })
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_core::Predicate;

    const INSTRUCTION: &str = "put the red cube left of the blue rings and behind a gray bowl";

    fn ok(content: &str) -> Parse {
        interpret(content, INSTRUCTION).unwrap_or_else(|e| panic!("{content}: {e}"))
    }

    fn err(content: &str) -> LlmError {
        interpret(content, INSTRUCTION).expect_err(content)
    }

    const GOOD: &str = r#"{"action": "put", "source": "the red cube", "target": [["blue rings", "left"], ["gray bowl", "behind"]]}"#;

    #[test]
    fn a_plain_object_and_a_fenced_one_are_read() {
        let want = Parse {
            action: "put".into(),
            source: "red cube".into(),
            source_pick: None,
            target: vec![
                Relation::new("blue rings", Predicate::Left),
                Relation::new("gray bowl", Predicate::Above),
            ],
        };
        assert_eq!(ok(GOOD), want);
        assert_eq!(ok(&format!("```json\n{GOOD}\n```")), want);
        assert_eq!(ok(&format!("  ```\n{GOOD}\n```\n")), want);
        assert_eq!(ok(&format!("\n{GOOD}\n")), want);
    }

    #[test]
    fn anything_around_the_object_is_refused() {
        for c in [
            format!("Sure! {GOOD}"),
            format!("{GOOD} Hope this helps."),
            format!("```python\n{GOOD}\n```"),
            format!("```json\n{GOOD}\n"),
            format!("```json\n{GOOD}\n``` done"),
            "```".to_string(),
            String::new(),
            format!("[{GOOD}]"),
            format!("{GOOD}{GOOD}"),
        ] {
            assert!(matches!(err(&c), LlmError::Format { .. } | LlmError::Schema { .. }), "{c}");
        }
    }

    #[test]
    fn schema_violations_are_errors() {
        let cases = [
            r#"{"action": "put", "source": "red cube"}"#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "left"]], "note": "x"}"#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings"]]}"#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "left", "x"]]}"#,
            r#"{"action": "put", "source": "red cube", "target": [{"reference": "blue rings", "predicate": "left"}]}"#,
            r#"{"action": "put", "source": "red cube", "target": "blue rings"}"#,
            r#"{"action": 1, "source": "red cube", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "put", "action": "put", "source": "red cube", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "", "source": "red cube", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "put", "source": "the", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "put", "source": "red cube", "target": []}"#,
            r#"{"action": "put", "source": "red cube", "target": [["  ", "left"]]}"#,
            r#"{"action": "rm -rf /", "source": "red cube", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "put\u0000", "source": "red cube", "target": [["blue rings", "left"]]}"#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "left"]"#,
        ];
        for c in cases {
            assert!(
                matches!(err(c), LlmError::Schema { .. } | LlmError::Format { .. }),
                "{c}: {:?}",
                err(c)
            );
        }
        let nine = [r#"["blue rings", "left"]"#; 9].join(", ");
        let c = format!(r#"{{"action": "put", "source": "red cube", "target": [{nine}]}}"#);
        assert!(err(&c).to_string().contains("at most 8"), "{}", err(&c));
        let long = "a".repeat(MAX_PHRASE_CHARS + 1);
        let c = format!(
            r#"{{"action": "put", "source": "{long}", "target": [["blue rings", "left"]]}}"#
        );
        assert!(err(&c).to_string().contains("longer than"), "{}", err(&c));
        let huge = format!("{{\"action\": \"{}\"}}", "x".repeat(MAX_CONTENT_BYTES));
        assert!(matches!(err(&huge), LlmError::Format { .. }));
    }

    #[test]
    fn text_that_is_not_json_and_json_of_the_wrong_shape_are_told_apart() {
        for c in [
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "left"]"#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "left"]]} Hope this helps."#,
            "Sure! {\"action\": \"put\"}",
            r#"{'action': 'put'}"#,
            "```json\n{\"action\": \"put\"",
            "",
        ] {
            let e = err(c);
            assert!(matches!(e, LlmError::Format { .. }), "{c}: {e:?}");
            assert!(e.to_string().contains("is not valid JSON"), "{e}");
        }
        for c in [
            "[1, 2]",
            r#""put""#,
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", ["left"]]]}"#,
            r#"{"action": "put", "source": "red cube", "target": {"blue rings": "left"}}"#,
            r#"{"action": "put", "source": {"name": "red cube"}, "target": [["blue rings", "left"]]}"#,
        ] {
            let e = err(c);
            assert!(matches!(e, LlmError::Schema { .. }), "{c}: {e:?}");
            assert!(e.to_string().contains("does not match the schema"), "{e}");
        }
    }

    #[test]
    fn failing_replies_are_quoted_up_to_120_characters() {
        let c = format!(
            r#"{{"action": "put", "source": "red cube", "target": [["{}", "left"]]}}"#,
            "green ".repeat(30)
        );
        let e = err(&c).to_string();
        let quoted = e.split("; the reply was ").nth(1).expect("a quote");
        let want: String = c.chars().take(crate::parse::llm::QUOTED_REPLY_CHARS).collect();
        assert_eq!(quoted, format!("{want:?}..."));
        assert!(!e.contains('\n'));
    }

    #[test]
    fn a_reference_that_names_the_moved_object_is_refused() {
        let c = r#"{"action": "put", "source": "red cube", "target": [["red cubes", "left"]]}"#;
        let e = interpret(c, "put the red cube left of the red cube").expect_err(c);
        assert_eq!(e, LlmError::SelfReference { phrase: "red cubes".into(), reply: c.into() });
        assert!(e.to_string().contains("names the object being moved"), "{e}");
    }

    #[test]
    fn unknown_predicates_are_named() {
        let c =
            r#"{"action": "put", "source": "red cube", "target": [["blue rings", "underneath"]]}"#;
        assert_eq!(
            err(c),
            LlmError::UnknownPredicate { predicate: "underneath".into(), reply: c.into() }
        );
        let c = r#"{"action": "put", "source": "red cube", "target": [["blue rings", "to the left of"], ["gray bowl", "in front of"]]}"#;
        let p = ok(c);
        assert_eq!(p.target[0].predicate, Predicate::Left);
        assert_eq!(p.target[1].predicate, Predicate::Below);
    }

    #[test]
    fn phrases_not_in_the_instruction_are_hallucinations() {
        let c = r#"{"action": "put", "source": "red cube", "target": [["green bowl", "left"]]}"#;
        assert_eq!(
            err(c),
            LlmError::Hallucinated {
                field: "reference",
                phrase: "green bowl".into(),
                reply: c.into(),
            }
        );
        // Every word is in the instruction, but not as one phrase.
        let c = r#"{"action": "put", "source": "red cube", "target": [["red bowl", "left"]]}"#;
        assert!(matches!(err(c), LlmError::Hallucinated { .. }));
        let c = r#"{"action": "put", "source": "yellow cube", "target": [["gray bowl", "left"]]}"#;
        assert!(matches!(err(c), LlmError::Hallucinated { field: "source", .. }));
        // Plural endings and articles do not count as a different phrase; "robot" is allowed.
        let c = r#"{"action": "move", "source": "robot", "target": [["a blue ring", "left"], ["gray bowls", "far"]]}"#;
        let p = ok(c);
        assert_eq!(p.source, "robot");
        assert_eq!(p.target[0].reference, "blue ring");
    }
}
