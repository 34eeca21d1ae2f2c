//! A grounding request: the JSON text of a std_msgs/String on the `request` topic
//! (docs/guides/ros2.md, "Requests"). It carries the request's id and either the instruction's
//! text (`instruction`, read by lingo-parse's rules parser, the parser `lingo ground` runs) or
//! the instruction as parsed (`source`, `target` and `source_pick`, the shape `lingo ground
//! --json` prints as `parse`, stated distances, "between" and picks included), and optionally
//! the scene stamp and frame it refers to and the number of candidates. Everything is checked
//! before anything is grounded; a request that fails a check is answered with a status that
//! carries its id whenever the id could be read.

use lingo_core::Predicate;
use lingo_core::status::Status;
use lingo_parse::{Parse, Pick, Relation, RulesParser};
use serde::Deserialize;

use crate::msgs::Time;
use crate::refusal::Refusal;

/// The largest request text, bytes; a longer one is refused before it is parsed.
pub const MAX_REQUEST_BYTES: usize = 16 * 1024;

/// The longest reference or source phrase, bytes (the daemon's phrase capacity).
pub const MAX_PHRASE_BYTES: usize = 64;

/// The longest instruction text, bytes.
pub const MAX_INSTRUCTION_BYTES: usize = 1024;

/// The source that means the robot moves itself (the goal is a point).
pub const ROBOT_SOURCE: &str = lingo_parse::ROBOT_SOURCE;

/// The request as sent.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    id: u64,
    #[serde(default)]
    instruction: Option<String>,
    #[serde(default)]
    source: Option<String>,
    #[serde(default)]
    source_pick: Option<serde_json::Value>,
    #[serde(default)]
    target: Option<Vec<serde_json::Value>>,
    #[serde(default)]
    scene_stamp: Option<Time>,
    #[serde(default)]
    frame_id: Option<String>,
    #[serde(default)]
    top_k: Option<usize>,
}

/// A checked request.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The caller's id, echoed in the status and the result.
    pub id: u64,
    /// The instruction as parsed (by the node's rules parser when the request sent text).
    pub parse: Parse,
    /// Which parser read it: "rules" for an instruction's text, "request" for a parse sent.
    pub parser: &'static str,
    /// The scene it refers to; `None`: the latest.
    pub scene_stamp: Option<Time>,
    /// The frame it expects the scene in; `None`: any.
    pub frame_id: Option<String>,
    /// Ranked candidates, 0 to lingo-core's `MAX_GOALS`; `None`: the node's default.
    pub top_k: Option<usize>,
}

impl Request {
    /// The object to move's phrase, `None` when the robot moves itself.
    pub fn source(&self) -> Option<&str> {
        (self.parse.source != ROBOT_SOURCE).then_some(self.parse.source.as_str())
    }
}

/// Reads only the id, so that a request refused for another field is still attributed.
#[derive(Deserialize)]
struct IdOnly {
    id: u64,
}

fn text(text: &str, what: &str, limit: usize) -> Result<(), Refusal> {
    if text.len() > limit {
        return Err(Refusal::new(
            Status::InvalidText,
            format!("{what} is {} bytes, over the {limit}-byte limit", text.len()),
        ));
    }
    if text.trim().is_empty() || text.chars().any(char::is_control) {
        return Err(Refusal::new(
            Status::InvalidText,
            format!("{what} {text:?} is empty or has control characters"),
        ));
    }
    Ok(())
}

fn phrase(p: &str, what: &str) -> Result<(), Refusal> {
    text(p, what, MAX_PHRASE_BYTES)
}

/// The id of a request text that starts `{"id": N` (whitespace allowed), without parsing the
/// rest: so that a request too long to parse is still attributed.
fn leading_id(text: &str) -> Option<u64> {
    let rest = text.trim_start().strip_prefix('{')?.trim_start().strip_prefix("\"id\"")?;
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let digits = &rest[..rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(rest.len())];
    digits.parse().ok()
}

/// Parses and checks a request's text. The error carries the id when it could be read.
pub fn parse(text: &str) -> Result<Request, (Option<u64>, Refusal)> {
    if text.len() > MAX_REQUEST_BYTES {
        return Err((
            leading_id(text),
            Refusal::request(format!(
                "the request is {} bytes, over the {MAX_REQUEST_BYTES}-byte limit",
                text.len()
            )),
        ));
    }
    let w: Wire = serde_json::from_str(text).map_err(|e| {
        let id = serde_json::from_str::<serde_json::Value>(text)
            .ok()
            .and_then(|v| serde_json::from_value::<IdOnly>(v).ok())
            .map(|i| i.id);
        (id, Refusal::request(format!("the request is not valid request JSON: {e}")))
    })?;
    check(w).map_err(|(id, r)| (Some(id), r))
}

/// One relation of `target` as sent: `[reference, predicate]` or `[reference, predicate,
/// extras]`; a predicate that is not canonical is named with its own status.
fn relation(k: usize, v: serde_json::Value) -> Result<Relation, Refusal> {
    if let Some(name) = v.get(1).and_then(serde_json::Value::as_str)
        && Predicate::from_name(name).is_none()
    {
        return Err(Refusal::new(
            Status::UnknownPredicate,
            format!(
                "relation {k}'s predicate {:?} is not a canonical predicate",
                name.chars().take(MAX_PHRASE_BYTES).collect::<String>()
            ),
        ));
    }
    serde_json::from_value(v).map_err(|e| {
        Refusal::request(format!(
            "relation {k} is not [reference, predicate] or [reference, predicate, {{extras}}]: {e}"
        ))
    })
}

/// The parse a request carries or the instruction it reads to.
fn parse_of(w: &mut Wire) -> Result<(Parse, &'static str), Refusal> {
    match (w.instruction.take(), w.source.take(), w.target.take()) {
        (Some(instruction), None, None) if w.source_pick.is_none() => {
            text(&instruction, "the instruction", MAX_INSTRUCTION_BYTES)?;
            let parse = RulesParser
                .parse(&instruction)
                .map_err(|e| Refusal::request(format!("could not parse the instruction: {e}")))?;
            Ok((parse, RulesParser::NAME))
        }
        (None, Some(source), Some(target)) => {
            let source_pick = match w.source_pick.take() {
                None => None,
                Some(v) => Some(
                    serde_json::from_value::<Pick>(v)
                        .map_err(|e| Refusal::request(format!("source_pick is not a pick: {e}")))?,
                ),
            };
            let target = target
                .into_iter()
                .enumerate()
                .map(|(k, v)| relation(k, v))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((Parse { action: "put".into(), source, source_pick, target }, "request"))
        }
        (Some(_), _, _) => Err(Refusal::request(
            "the request has both an instruction and a parse (source, target, source_pick); \
             send one",
        )),
        (None, None, _) | (None, _, None) => Err(Refusal::request(
            "the request has neither an instruction nor a parse (source and target)",
        )),
    }
}

fn check(mut w: Wire) -> Result<Request, (u64, Refusal)> {
    let id = w.id;
    let fail = |r: Refusal| (id, r);
    let (parse, parser) = parse_of(&mut w).map_err(fail)?;
    if parse.source != ROBOT_SOURCE {
        phrase(&parse.source, "the source").map_err(fail)?;
    }
    if parse.target.is_empty() {
        return Err(fail(Refusal::request("the request has no relation in target")));
    }
    // "between A and B" is two steps of the pipeline.
    let steps: usize = parse.target.iter().map(|r| 1 + usize::from(r.and.is_some())).sum();
    if steps > lingo_core::MAX_STEPS {
        return Err(fail(Refusal::request(format!(
            "the request has {steps} relation steps, over the {} the pipeline combines",
            lingo_core::MAX_STEPS
        ))));
    }
    for (k, r) in parse.target.iter().enumerate() {
        let what = format!("the reference of relation {k}");
        phrase(&r.reference, &what).map_err(fail)?;
        if let Some(b) = &r.and {
            phrase(b, &format!("the second reference of relation {k}")).map_err(fail)?;
        }
    }
    if let Some(t) = w.scene_stamp
        && t.nanosec >= 1_000_000_000
    {
        return Err(fail(Refusal::request(format!(
            "scene_stamp.nanosec is {}, not below 1e9",
            t.nanosec
        ))));
    }
    if let Some(f) = &w.frame_id
        && (f.is_empty() || f.len() > crate::scene::MAX_LABEL_BYTES)
    {
        return Err(fail(Refusal::request("frame_id is empty or over 64 bytes")));
    }
    if let Some(k) = w.top_k
        && k > lingo_core::MAX_GOALS
    {
        return Err(fail(Refusal::request(format!(
            "top_k is {k}, over lingo-core's {}",
            lingo_core::MAX_GOALS
        ))));
    }
    Ok(Request {
        id,
        parse,
        parser,
        scene_stamp: w.scene_stamp,
        frame_id: w.frame_id,
        top_k: w.top_k,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_parses_and_every_bad_field_is_named_with_the_id() {
        let r = parse(
            r#"{"id": 7, "source": "cyan bowl", "target": [["chocolate", "above"]],
                "scene_stamp": {"sec": 1, "nanosec": 2}, "frame_id": "table"}"#,
        )
        .unwrap();
        assert_eq!(r.id, 7);
        assert_eq!(r.parse.target, vec![Relation::new("chocolate", Predicate::Above)]);
        assert_eq!(r.parser, "request");
        assert_eq!(r.scene_stamp, Some(Time { sec: 1, nanosec: 2 }));
        let robot = parse(r#"{"id": 1, "source": "robot", "target": [["mug", "left"]]}"#).unwrap();
        assert_eq!(robot.source(), None);
        // The instruction's text, read by the rules parser; extras of a parse sent.
        let text =
            parse(r#"{"id": 2, "instruction": "put the cup 10 cm left of the plate"}"#).unwrap();
        assert_eq!((text.parser, text.source()), ("rules", Some("cup")));
        let d = text.parse.target[0].distance.unwrap();
        assert_eq!(
            (d.metres, d.ring, text.parse.target[0].predicate),
            (0.1, false, Predicate::Left)
        );
        let sent = parse(
            r#"{"id": 3, "source": "cup", "source_pick": {"by": "size", "larger": true},
                "target": [["plate", "left", {"distance": {"metres": 0.1}}], ["bowl", "between", {"and": "mug"}]]}"#,
        )
        .unwrap();
        assert_eq!(sent.parse.target[0].distance, Some(d));
        assert_eq!(sent.parse.target[1].and.as_deref(), Some("mug"));
        assert_eq!(sent.parse.source_pick, Some(Pick::Size { larger: true }));
        for (text, id, want) in [
            (r#"{"id": 3, "source": "a", "target": []}"#, Some(3), "no relation"),
            (r#"{"id": 3, "source": "a", "target": [["b", "sideways"]]}"#, Some(3), "sideways"),
            (r#"{"id": 4, "source": "a", "target": [["b", "left"]], "x": 1}"#, Some(4), "x"),
            (r#"{"id": 5, "source": "", "target": [["b", "left"]]}"#, Some(5), "empty"),
            (r#"{"id": 6, "instruction": "dance with the mug"}"#, Some(6), "could not parse"),
            (
                r#"{"id": 6, "instruction": "put the cup left of the plate", "source": "cup"}"#,
                Some(6),
                "both",
            ),
            (r#"{"id": 6}"#, Some(6), "neither"),
            (r#"{"id": 6, "instruction": ""}"#, Some(6), "empty"),
            (r#"{"id": 6, "source": "a", "target": [["b", "left", {"x": 1}]]}"#, Some(6), "extras"),
            (r#"{"source": "a"}"#, None, "id"),
            ("not json", None, "JSON"),
        ] {
            let (got, r) = parse(text).unwrap_err();
            assert_eq!(got, id, "{text}");
            assert!(r.reason.contains(want), "{text}: {}", r.reason);
        }
        let huge = format!(r#"{{"id": 9, "source": "{}", "target": []}}"#, "a".repeat(1 << 20));
        let (id, r) = parse(&huge).unwrap_err();
        assert_eq!(id, Some(9));
        assert_eq!(parse(&format!("[{huge}]")).unwrap_err().0, None);
        assert!(r.reason.contains("16384-byte limit"), "{}", r.reason);
    }
}
