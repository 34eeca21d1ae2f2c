//! A grounding request: the JSON text of a std_msgs/String on the `request` topic
//! (docs/guides/ros2.md, "Requests"). It carries the request's id, the instruction as parsed
//! (`source` and `target`, the shape `lingo ground --json` prints as `parse`), and optionally
//! the scene stamp and frame it refers to and the number of candidates. Everything is checked
//! before anything is grounded; a request that fails a check is answered with a status that
//! carries its id whenever the id could be read.

use lingo_core::Predicate;
use lingo_core::status::Status;
use serde::Deserialize;

use crate::msgs::Time;
use crate::refusal::Refusal;

/// The largest request text, bytes; a longer one is refused before it is parsed.
pub const MAX_REQUEST_BYTES: usize = 16 * 1024;

/// The longest reference or source phrase, bytes (the daemon's phrase capacity).
pub const MAX_PHRASE_BYTES: usize = 64;

/// The source that means the robot moves itself (the goal is a point).
pub const ROBOT_SOURCE: &str = "robot";

/// One relation: the reference phrase and the canonical predicate's name.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
pub struct Relation(pub String, pub String);

/// The request as sent.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    id: u64,
    source: String,
    target: Vec<Relation>,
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
    /// The phrase naming the object to move, or `None` when the robot moves itself.
    pub source: Option<String>,
    /// (reference phrase, predicate), in order.
    pub relations: Vec<(String, Predicate)>,
    /// The scene it refers to; `None`: the latest.
    pub scene_stamp: Option<Time>,
    /// The frame it expects the scene in; `None`: any.
    pub frame_id: Option<String>,
    /// Ranked candidates, 0 to lingo-core's `MAX_GOALS`; `None`: the node's default.
    pub top_k: Option<usize>,
}

/// Reads only the id, so that a request refused for another field is still attributed.
#[derive(Deserialize)]
struct IdOnly {
    id: u64,
}

fn phrase(text: &str, what: &str) -> Result<String, Refusal> {
    if text.len() > MAX_PHRASE_BYTES {
        return Err(Refusal::new(
            Status::InvalidText,
            format!("{what} is {} bytes, over the {MAX_PHRASE_BYTES}-byte limit", text.len()),
        ));
    }
    if text.trim().is_empty() || text.chars().any(char::is_control) {
        return Err(Refusal::new(
            Status::InvalidText,
            format!("{what} {text:?} is empty or has control characters"),
        ));
    }
    Ok(text.to_string())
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

fn check(w: Wire) -> Result<Request, (u64, Refusal)> {
    let id = w.id;
    let fail = |r: Refusal| (id, r);
    let source = if w.source == ROBOT_SOURCE {
        None
    } else {
        Some(phrase(&w.source, "the source").map_err(fail)?)
    };
    if w.target.is_empty() {
        return Err(fail(Refusal::request("the request has no relation in target")));
    }
    if w.target.len() > lingo_core::MAX_STEPS {
        return Err(fail(Refusal::request(format!(
            "the request has {} relations, over the {} the pipeline combines",
            w.target.len(),
            lingo_core::MAX_STEPS
        ))));
    }
    let mut relations = Vec::with_capacity(w.target.len());
    for (k, Relation(reference, predicate)) in w.target.iter().enumerate() {
        let reference =
            phrase(reference, &format!("the reference of relation {k}")).map_err(fail)?;
        let p = Predicate::from_name(predicate).ok_or_else(|| {
            fail(Refusal::new(
                Status::UnknownPredicate,
                format!(
                    "relation {k}'s predicate {:?} is not a canonical predicate",
                    predicate.chars().take(MAX_PHRASE_BYTES).collect::<String>()
                ),
            ))
        })?;
        relations.push((reference, p));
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
        source,
        relations,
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
        assert_eq!(r.relations, vec![("chocolate".to_string(), Predicate::Above)]);
        assert_eq!(r.scene_stamp, Some(Time { sec: 1, nanosec: 2 }));
        let robot = parse(r#"{"id": 1, "source": "robot", "target": [["mug", "left"]]}"#).unwrap();
        assert_eq!(robot.source, None);
        for (text, id, want) in [
            (r#"{"id": 3, "source": "a", "target": []}"#, Some(3), "no relation"),
            (r#"{"id": 3, "source": "a", "target": [["b", "sideways"]]}"#, Some(3), "sideways"),
            (r#"{"id": 4, "source": "a", "target": [["b", "left"]], "x": 1}"#, Some(4), "x"),
            (r#"{"id": 5, "source": "", "target": [["b", "left"]]}"#, Some(5), "empty"),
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
