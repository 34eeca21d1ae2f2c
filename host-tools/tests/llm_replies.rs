//! The `llm` parser's constrained requests and every bad reply of issue 16, against the scripted
//! local server: the `response_format` each dialect sends (with the per-request schema) and
//! `max_tokens`; which failures are retried and how often; replies that are empty, cut off, not
//! JSON, nested wrongly, name objects not in the instruction, name the moved object as their
//! own reference or use a predicate outside the enum, each a specific error quoting the reply;
//! the same cases through `lingo parse` and `lingo ground` (exit 2, one line), the service
//! failures (exit 1), and the check of meaning (a warning, exit 0).

// The server module is shared with the other llm and ground tests, each using only a part.
#[allow(dead_code)]
#[path = "support/server.rs"]
mod server;

use std::process::{Command, Output, Stdio};
use std::time::Duration;

use lingo_host_tools::parse::{
    LlmConfig, LlmError, LlmParser, Parse, ParseError, Parser, ResponseFormat,
};
use serde_json::Value;
use server::{Reply, completion_body, serve};

const INSTRUCTION: &str = "put the red cube to the left of the blue ring and behind the green bowl";

const GOOD: &str = r#"{"action": "put", "source": "red cube", "target": [["blue ring", "left"], ["green bowl", "above"]]}"#;

fn config(base_url: &str, attempts: u32) -> LlmConfig {
    let mut c = LlmConfig::new(base_url, "test-model");
    c.timeout = Duration::from_secs(5);
    c.max_attempts = attempts;
    c.backoff = Duration::from_millis(10);
    c.max_backoff = Duration::from_millis(50);
    c
}

fn ask(base_url: &str, attempts: u32) -> Result<Parse, ParseError> {
    LlmParser::new(config(base_url, attempts)).parse(INSTRUCTION)
}

fn llm_err(r: Result<Parse, ParseError>) -> LlmError {
    match r {
        Err(ParseError::Llm(e)) => e,
        other => panic!("expected an llm error, got {other:?}"),
    }
}

fn body_of(s: &server::Server, k: usize) -> Value {
    serde_json::from_str(&s.requests()[k].body).expect("a JSON request body")
}

fn strings(v: &Value) -> Vec<&str> {
    v.as_array().expect("an array").iter().map(|x| x.as_str().expect("a string")).collect()
}

#[test]
fn json_object_sends_the_schema_of_this_instruction_and_max_tokens() {
    let s = serve(vec![Reply::completion(GOOD)]);
    let mut c = config(&s.base_url, 1);
    c.response_format = ResponseFormat::JsonObject;
    c.max_tokens = 64;
    let p = LlmParser::new(c).parse(INSTRUCTION).expect("a parse");
    assert_eq!(p.source, "red cube");
    let b = body_of(&s, 0);
    assert_eq!(b["max_tokens"], 64);
    let f = &b["response_format"];
    assert_eq!(f["type"], "json_object");
    let props = &f["schema"]["properties"];
    let sources = strings(&props["source"]["enum"]);
    assert!(sources.contains(&"red cube") && sources.contains(&"robot"), "{sources:?}");
    assert!(!sources.contains(&"the red cube"), "no span starts with an article");
    let pair = &props["target"]["items"]["prefixItems"];
    let refs = strings(&pair[0]["enum"]);
    assert!(refs.contains(&"blue ring") && refs.contains(&"green bowl"), "{refs:?}");
    assert!(!refs.contains(&"yellow cylinder"));
    assert_eq!(
        strings(&pair[1]["enum"]),
        [
            "left",
            "right",
            "above",
            "below",
            "above-left",
            "above-right",
            "below-left",
            "below-right",
            "in",
            "center",
            "close",
            "far"
        ]
    );
    assert!(strings(&props["action"]["enum"]).contains(&"put"));
    assert_eq!(f["schema"]["required"], serde_json::json!(["action", "source", "target"]));
}

#[test]
fn json_schema_wraps_the_same_schema_in_openais_dialect() {
    let s = serve(vec![Reply::completion(GOOD)]);
    let mut c = config(&s.base_url, 1);
    c.response_format = ResponseFormat::JsonSchema;
    LlmParser::new(c).parse(INSTRUCTION).expect("a parse");
    let f = &body_of(&s, 0)["response_format"];
    assert_eq!(f["type"], "json_schema");
    assert_eq!(f["json_schema"]["name"], "lingo_parse");
    assert_eq!(f["json_schema"]["strict"], true);
    assert_eq!(f["json_schema"]["schema"]["additionalProperties"], false);
    assert!(f.get("schema").is_none(), "the schema sits under json_schema");
}

#[test]
fn a_refused_format_or_schema_is_not_retried() {
    // llama-cpp-python answers a response_format it does not take with HTTP 500 naming the
    // validation error; 400 and 422 are the usual statuses elsewhere. None is retried.
    for reply in [
        Reply::new(
            500,
            r#"{"error": {"message": "1 validation error for CreateChatCompletionRequest\nresponse_format"}}"#,
        ),
        Reply::new(422, r#"{"detail": [{"msg": "Input should be 'text' or 'json_object'"}]}"#),
        Reply::new(
            400,
            r#"{"error": {"message": "Invalid schema for response_format 'lingo_parse'"}}"#,
        ),
        Reply::new(404, "not found"),
    ] {
        let status = reply.status;
        let s = serve(vec![reply, Reply::completion(GOOD), Reply::completion(GOOD)]);
        let e = llm_err(ask(&s.base_url, 3));
        assert!(matches!(e, LlmError::Status { attempts: 1, .. }), "{status}: {e:?}");
        assert!(e.is_service_failure());
        assert_eq!(s.requests().len(), 1, "{status} is not retried");
    }
}

#[test]
fn retries_are_for_429_and_plain_5xx_only_and_never_more_than_the_attempts() {
    let s = serve(vec![
        Reply::new(429, "slow down").header("Retry-After", "0"),
        Reply::new(503, "overloaded"),
        Reply::new(500, "internal error"),
        Reply::new(502, "bad gateway"),
        Reply::completion(GOOD),
    ]);
    let e = llm_err(ask(&s.base_url, 4));
    assert!(matches!(e, LlmError::Status { status: 502, attempts: 4, .. }), "{e:?}");
    assert_eq!(s.requests().len(), 4, "four attempts, not five");
    let s = serve(vec![Reply::new(503, "x"), Reply::completion(GOOD)]);
    assert!(ask(&s.base_url, 1).is_err());
    assert_eq!(s.requests().len(), 1, "one attempt configured, one request");
}

#[test]
fn a_connection_that_dies_after_the_request_is_reported_as_such_and_not_retried() {
    let s = serve(vec![Reply::hang_up(), Reply::completion(GOOD)]);
    let e = llm_err(ask(&s.base_url, 3));
    assert!(matches!(e, LlmError::Dropped { .. }), "{e:?}");
    assert!(e.to_string().contains("the connection failed after the request was sent"), "{e}");
    assert!(!e.to_string().contains("cannot reach"), "{e}");
    assert_eq!(s.requests().len(), 1);
}

/// A reply with this content, the error the parser gives, and its message.
fn bad_reply(content_body: String) -> (LlmError, String) {
    let s = serve(vec![Reply::new(200, content_body)]);
    let e = llm_err(ask(&s.base_url, 3));
    assert_eq!(s.requests().len(), 1, "a bad reply is not retried: {e:?}");
    assert!(!e.is_service_failure(), "{e:?}");
    let m = e.to_string();
    assert!(!m.contains('\n'), "{m}");
    (e, m)
}

#[test]
fn every_bad_reply_is_its_own_error_quoting_the_reply() {
    let c = |content: &str| completion_body(content, "stop");
    let (e, m) = bad_reply(c(" \n "));
    assert!(matches!(e, LlmError::NoReply { .. }) && m.contains("the reply is empty"), "{m}");

    let partial = r#"{"action": "put", "source": "red cube", "target": [["blue ri"#;
    let (e, m) = bad_reply(completion_body(partial, "length"));
    assert!(matches!(e, LlmError::CutOff { max_tokens: 256, .. }), "{e:?}");
    assert!(m.contains("cut off at the limit of 256 tokens"), "{m}");
    assert!(m.contains(r#"the reply was "{\"action\": \"put\", \"source\": \"red cube\""#), "{m}");

    // The same text with finish_reason "stop": not valid JSON (it ends early).
    let (e, m) = bad_reply(c(partial));
    assert!(matches!(e, LlmError::Format { .. }), "{e:?}");
    assert!(m.contains("is not valid JSON: EOF while parsing"), "{m}");

    let (e, m) = bad_reply(c("```json\n{\"action\": \"put\", \"source\": \"red cube\",}\n```"));
    assert!(matches!(e, LlmError::Format { .. }) && m.contains("is not valid JSON"), "{m}");

    let nested = r#"{"action": "put", "source": "red cube", "target": [[["blue ring", "left"]], ["green bowl", "above"]]}"#;
    let (e, m) = bad_reply(c(nested));
    assert!(matches!(e, LlmError::Schema { .. }), "{e:?}");
    assert!(m.contains("does not match the schema") && m.contains("the reply was"), "{m}");
    let flat = r#"{"action": "put", "source": "red cube", "target": ["blue ring", "left"]}"#;
    assert!(matches!(bad_reply(c(flat)).0, LlmError::Schema { .. }));

    let invented =
        r#"{"action": "put", "source": "red cube", "target": [["yellow cylinder", "left"]]}"#;
    let (e, m) = bad_reply(c(invented));
    assert!(matches!(e, LlmError::Hallucinated { field: "reference", .. }), "{e:?}");
    assert!(m.contains(r#""yellow cylinder" does not occur in the instruction"#), "{m}");
    let invented_source =
        r#"{"action": "put", "source": "purple cube", "target": [["blue ring", "left"]]}"#;
    assert!(matches!(
        bad_reply(c(invented_source)).0,
        LlmError::Hallucinated { field: "source", .. }
    ));

    let itself = r#"{"action": "put", "source": "red cube", "target": [["red cube", "left"]]}"#;
    let (e, m) = bad_reply(c(itself));
    assert!(matches!(e, LlmError::SelfReference { .. }), "{e:?}");
    assert!(m.contains(r#"reference "red cube" names the object being moved"#), "{m}");

    let outside =
        r#"{"action": "put", "source": "red cube", "target": [["blue ring", "underneath"]]}"#;
    let (e, m) = bad_reply(c(outside));
    assert!(matches!(e, LlmError::UnknownPredicate { .. }), "{e:?}");
    assert!(m.contains(r#"predicate "underneath" is none of lingo's predicates"#), "{m}");
    assert!(m.contains(&format!("the reply was {outside:?}")), "{m}");
}

// The command line: exit status 2 for a bad reply, 1 for a service failure, one error line.

const LINGO: &str = env!("CARGO_BIN_EXE_lingo");

fn lingo(args: &[&str], base_url: &str) -> Output {
    let mut c = Command::new(LINGO);
    c.args(args).stdin(Stdio::null());
    for v in [
        "LINGO_MODEL",
        "LINGO_LLM_API_KEY",
        "LINGO_LLM_TIMEOUT_S",
        "LINGO_LLM_MAX_TOKENS",
        "LINGO_LLM_RESPONSE_FORMAT",
    ] {
        c.env_remove(v);
    }
    c.env("LINGO_LLM_BASE_URL", base_url)
        .env("LINGO_LLM_MODEL", "m")
        .env("LINGO_LLM_MAX_ATTEMPTS", "3");
    c.output().expect("run lingo")
}

fn model() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lingo-default.onnx").to_string()
}

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scene.json");

#[track_caller]
fn one_error(out: &Output, status: i32, want: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(status), "{stderr}");
    assert!(out.stdout.is_empty(), "{:?}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: llm parser: ") && stderr.contains(want),
        "{stderr:?} lacks {want:?}"
    );
}

#[test]
fn lingo_parse_with_the_llm_exits_2_on_a_bad_reply_and_1_on_a_dead_service() {
    let itself = r#"{"action": "put", "source": "red cube", "target": [["red cube", "left"]]}"#;
    let s = serve(vec![Reply::completion(itself)]);
    let out = lingo(&["parse", "--parser", "llm", INSTRUCTION], &s.base_url);
    one_error(
        &out,
        2,
        "names the object being moved; a reference must be another object; the reply was",
    );
    let s = serve(vec![Reply::completion("Sure! Here it is")]);
    one_error(
        &lingo(&["parse", "--parser", "llm", INSTRUCTION], &s.base_url),
        2,
        "is not valid JSON",
    );
    let s = serve(vec![Reply::hang_up()]);
    one_error(
        &lingo(&["parse", "--parser", "llm", INSTRUCTION], &s.base_url),
        1,
        "after the request was sent",
    );
    assert_eq!(s.requests().len(), 1);
    // The flag overrides the variable and reaches the request.
    let s = serve(vec![Reply::completion(GOOD)]);
    let out = lingo(
        &["parse", "--parser", "llm", "--llm-response-format", "json_schema", INSTRUCTION],
        &s.base_url,
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(body_of(&s, 0)["response_format"]["type"], "json_schema");
}

#[test]
fn a_valid_reply_that_disagrees_with_the_rules_parser_is_a_warning() {
    let wrong = r#"{"action": "put", "source": "red cube", "target": [["blue ring", "right"], ["green bowl", "above"]]}"#;
    let s = serve(vec![Reply::completion(wrong), Reply::completion(wrong)]);
    let out = lingo(&["parse", "--parser", "llm", INSTRUCTION], &s.base_url);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.starts_with(
            "warning: the llm parse disagrees with the rules parser: target [blue ring right; green \
             bowl above], the rules parser [blue ring left; green bowl above]"
        ),
        "{stdout}"
    );
    assert!(stdout.contains("target: blue ring (right)"), "{stdout}");
    let out = lingo(&["parse", "--parser", "llm", "--json", INSTRUCTION], &s.base_url);
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert!(v["warning"].as_str().unwrap().contains("disagrees"), "{v}");
    assert_eq!(v["target"][0], serde_json::json!(["blue ring", "right"]));
    // An agreeing reply has no warning.
    let s = serve(vec![Reply::completion(GOOD)]);
    let out = lingo(&["parse", "--parser", "llm", "--json", INSTRUCTION], &s.base_url);
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert!(v.get("warning").is_none(), "{v}");
}

#[test]
fn lingo_ground_shows_the_warning_and_refuses_a_self_reference() {
    let instruction = "put the cyan bowl above the chocolate and left of the silver spoon";
    let wrong = r#"{"action": "put", "source": "cyan bowl", "target": [["chocolate", "above"], ["silver spoon", "right"]]}"#;
    let s = serve(vec![Reply::completion(wrong), Reply::completion(wrong)]);
    let m = model();
    let args = ["ground", "--scene", SCENE, "--model", &m, "--parser", "llm"];
    let out = lingo(&[&args[..], &["--json", instruction]].concat(), &s.base_url);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let w = v["parse_warning"].as_str().expect("a parse_warning");
    assert!(w.contains("silver spoon right") && w.contains("silver spoon left"), "{w}");
    let out = lingo(&[&args[..], &[instruction]].concat(), &s.base_url);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().any(|l| l.starts_with("warning: the llm parse disagrees")), "{text}");
    // The rules parser and the scene both say what is wrong with a self-reference.
    let rules = ["ground", "--scene", SCENE, "--model", &m];
    let out =
        lingo(&[&rules[..], &["put the red apple left of the red apple"]].concat(), &s.base_url);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(r#"the reference "red apple" names the object being moved"#),
        "{stderr}"
    );
    let out = lingo(&[&rules[..], &["put the red apple left of the apple"]].concat(), &s.base_url);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(r#"the reference "apple" names the object being moved ("red apple")"#),
        "{stderr}"
    );
}

#[test]
fn auto_reads_with_the_rules_and_asks_the_llm_only_for_what_they_cannot_read() {
    // The rules read this one: the scripted server is never asked.
    let s = serve(vec![]);
    let m = model();
    let args = ["ground", "--scene", SCENE, "--model", &m, "--json"];
    let readable = "put the cyan bowl above the chocolate and left of the silver spoon";
    let out = lingo(&[&args[..], &[readable]].concat(), &s.base_url);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parser"], "rules");
    assert!(s.requests().is_empty(), "the llm was asked for an instruction the rules read");
    // "hey robot, ..." is not an opening the rules know: the llm parses it.
    let reply = r#"{"action": "put", "source": "cyan bowl", "target": [["chocolate", "above"]]}"#;
    let s = serve(vec![Reply::completion(reply)]);
    let out = lingo(
        &[&args[..], &["hey robot, put the cyan bowl above the chocolate"]].concat(),
        &s.base_url,
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parser"], "llm");
    assert_eq!(s.requests().len(), 1);
}
