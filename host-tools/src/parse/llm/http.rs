//! The chat-completions request with a per-attempt timeout and bounded retries: HTTP 429, 5xx
//! and timeouts are retried after an exponential backoff (or the server's `Retry-After`, capped);
//! every other failure ends the call at once.

use std::io::Read;
use std::time::Duration;

use serde::Deserialize;

use super::{LlmConfig, LlmError};

/// The largest HTTP body read; a chat completion for one instruction is a few kilobytes.
const MAX_BODY_BYTES: u64 = 256 * 1024;

/// The longest part of an error body quoted in a message.
const MAX_QUOTED_CHARS: usize = 200;

/// The response envelope: only the fields used are read, and unknown ones (usage, ids,
/// fingerprints, logprobs) are ignored, because every compatible server adds its own.
#[derive(Debug, Deserialize)]
struct Completion {
    choices: Vec<Choice>,
}

#[derive(Debug, Deserialize)]
struct Choice {
    message: Option<Message>,
    #[serde(default)]
    finish_reason: Option<String>,
}

#[derive(Debug, Deserialize)]
struct Message {
    #[serde(default)]
    content: Option<String>,
}

/// An OpenAI-style error body, `{"error": {"message": ...}}`.
#[derive(Debug, Deserialize)]
struct ErrorBody {
    error: ErrorDetail,
}

#[derive(Debug, Deserialize)]
struct ErrorDetail {
    message: String,
}

/// One failed attempt.
enum Failure {
    /// Worth another attempt: 429, 5xx or a timeout; `retry_after` from the server.
    Transient {
        error: LlmError,
        retry_after: Option<Duration>,
    },
    /// Final.
    Fatal(LlmError),
}

/// The text of the first choice's message for `user_message`, after retries.
pub(crate) fn complete(config: &LlmConfig, user_message: &str) -> Result<String, LlmError> {
    let body = serde_json::json!({
        "model": config.model,
        "temperature": config.temperature,
        "messages": [{"role": "user", "content": user_message}],
    })
    .to_string();
    let agent = ureq::AgentBuilder::new().timeout(config.timeout).build();
    let url = config.endpoint();
    let attempts = config.max_attempts.max(1);
    let mut delay = config.backoff;
    let mut attempt = 1;
    loop {
        match attempt_once(&agent, config, &url, &body, attempt) {
            Ok(text) => return read_completion(&text),
            Err(Failure::Fatal(e)) => return Err(e),
            Err(Failure::Transient { error, retry_after }) => {
                if attempt >= attempts {
                    return Err(error);
                }
                let wait = retry_after.map_or(delay, |r| r.max(delay));
                std::thread::sleep(wait.min(config.max_backoff));
                delay = (delay * 2).min(config.max_backoff);
                attempt += 1;
            }
        }
    }
}

/// One request; `attempt` counts from 1 and goes into the error.
fn attempt_once(
    agent: &ureq::Agent,
    config: &LlmConfig,
    url: &str,
    body: &str,
    attempt: u32,
) -> Result<String, Failure> {
    let mut req = agent
        .post(url)
        .set("Content-Type", "application/json")
        .set("Accept", "application/json");
    if let Some(key) = &config.api_key {
        req = req.set("Authorization", &format!("Bearer {key}"));
    }
    let timeout = || LlmError::Timeout {
        attempts: attempt,
        timeout_ms: config.timeout.as_millis() as u64,
    };
    match req.send_string(body) {
        Ok(resp) => {
            let mut buf = Vec::new();
            match resp
                .into_reader()
                .take(MAX_BODY_BYTES + 1)
                .read_to_end(&mut buf)
            {
                Ok(_) if buf.len() as u64 > MAX_BODY_BYTES => Err(Failure::Fatal(LlmError::Body {
                    message: format!("the body is larger than {MAX_BODY_BYTES} bytes"),
                })),
                Ok(_) => String::from_utf8(buf).map_err(|_| {
                    Failure::Fatal(LlmError::Body {
                        message: "the body is not UTF-8".into(),
                    })
                }),
                Err(e) if is_timeout(&e) => Err(Failure::Transient {
                    error: timeout(),
                    retry_after: None,
                }),
                Err(e) => Err(Failure::Fatal(LlmError::Body {
                    message: format!("the body could not be read ({e}); truncated?"),
                })),
            }
        }
        Err(ureq::Error::Status(status, resp)) => {
            let retry_after = resp
                .header("retry-after")
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|s| s.is_finite() && *s >= 0.0)
                .map(|s| Duration::from_secs_f64(s.min(3600.0)));
            let mut text = String::new();
            // The error body is only quoted; an unreadable one leaves the status alone.
            let _ = resp
                .into_reader()
                .take(MAX_BODY_BYTES)
                .read_to_string(&mut text);
            let error = LlmError::Status {
                status,
                attempts: attempt,
                message: quote(&text),
            };
            if status == 429 || (500..600).contains(&status) {
                Err(Failure::Transient { error, retry_after })
            } else {
                Err(Failure::Fatal(error))
            }
        }
        Err(ureq::Error::Transport(t)) => {
            let timed_out = std::error::Error::source(&t)
                .and_then(|s| s.downcast_ref::<std::io::Error>())
                .is_some_and(is_timeout);
            if timed_out {
                Err(Failure::Transient {
                    error: timeout(),
                    retry_after: None,
                })
            } else {
                Err(Failure::Fatal(LlmError::Transport {
                    attempts: attempt,
                    message: one_line(&t.to_string()),
                }))
            }
        }
    }
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
    )
}

/// The service's error message: the `error.message` of an OpenAI-style body, else the body
/// itself, on one line and shortened.
fn quote(body: &str) -> String {
    let text = serde_json::from_str::<ErrorBody>(body)
        .map(|b| b.error.message)
        .unwrap_or_else(|_| body.to_string());
    let line = one_line(&text);
    if line.chars().count() > MAX_QUOTED_CHARS {
        let cut: String = line.chars().take(MAX_QUOTED_CHARS).collect();
        format!("{cut}...")
    } else {
        line
    }
}

/// Collapses whitespace (newlines included) so that every message is one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The first choice's message content from a 2xx body.
fn read_completion(body: &str) -> Result<String, LlmError> {
    let c: Completion = serde_json::from_str(body).map_err(|e| LlmError::Body {
        message: one_line(&e.to_string()),
    })?;
    let choice = c
        .choices
        .into_iter()
        .next()
        .ok_or_else(|| LlmError::NoReply {
            message: "the response has no choices".into(),
        })?;
    if choice.finish_reason.as_deref() == Some("length") {
        return Err(LlmError::NoReply {
            message: "the reply was cut off by the length limit".into(),
        });
    }
    choice
        .message
        .and_then(|m| m.content)
        .filter(|c| !c.trim().is_empty())
        .ok_or_else(|| LlmError::NoReply {
            message: "the first choice has no message content".into(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn completions_are_read_leniently_around_the_content() {
        let body = r#"{"id": "x", "object": "chat.completion", "created": 1, "model": "m",
            "system_fingerprint": "fp", "choices": [{"index": 0, "message": {"role": "assistant",
            "content": "{}", "refusal": null}, "logprobs": null, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 1}}"#;
        assert_eq!(read_completion(body).unwrap(), "{}");
    }

    #[test]
    fn empty_and_cut_replies_are_no_reply() {
        for body in [
            r#"{"choices": []}"#,
            r#"{"choices": [{"message": {"role": "assistant", "content": null}}]}"#,
            r#"{"choices": [{"message": {"role": "assistant", "content": "  "}}]}"#,
            r#"{"choices": [{"finish_reason": "stop"}]}"#,
            r#"{"choices": [{"message": {"content": "{\"a\""}, "finish_reason": "length"}]}"#,
        ] {
            assert!(
                matches!(read_completion(body), Err(LlmError::NoReply { .. })),
                "{body}"
            );
        }
        for body in [
            "",
            "{",
            r#"{"object": "chat.completion"}"#,
            "<html>502</html>",
        ] {
            assert!(
                matches!(read_completion(body), Err(LlmError::Body { .. })),
                "{body}"
            );
        }
    }

    #[test]
    fn error_bodies_are_quoted_on_one_line() {
        assert_eq!(
            quote(r#"{"error": {"message": "Incorrect API key\nprovided", "type": "x"}}"#),
            "Incorrect API key provided"
        );
        assert_eq!(quote("upstream\n  overloaded"), "upstream overloaded");
        let long = "x".repeat(500);
        assert_eq!(quote(&long).len(), MAX_QUOTED_CHARS + 3);
    }
}
