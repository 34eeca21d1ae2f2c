//! The `llm` parser: any OpenAI-compatible chat-completions service, asked with the prompt of
//! docs/reference/lingo-space.md §6 for one JSON object, whose reply is read strictly (see [`reply`]).
//!
//! Configuration comes from the environment ([`LlmConfig::from_env`], docs/guides/parsing.md):
//! `LINGO_LLM_BASE_URL` (e.g. `https://api.openai.com/v1` or `http://127.0.0.1:8080/v1`; the
//! request goes to `<base>/chat/completions`), `LINGO_LLM_MODEL`, `LINGO_LLM_API_KEY`
//! (optional: sent as a bearer token when set), `LINGO_LLM_TIMEOUT_S` (per attempt, default
//! 30), `LINGO_LLM_MAX_ATTEMPTS` (default 3), `LINGO_LLM_MAX_TOKENS` (default 256) and
//! `LINGO_LLM_RESPONSE_FORMAT` (`none`, `json_object` or `json_schema`, see [`schema`]). Only
//! HTTP 429, a 5xx whose body names no validation error, and a connection refused before the
//! request was sent are retried, with exponential backoff; every other failure, a timeout
//! included, is reported at once.

mod http;
mod prompt;
pub mod reply;
pub mod schema;

use std::fmt;
use std::time::Duration;

use super::{Parse, ParseError, Parser, RulesError};
pub use schema::ResponseFormat;

/// The environment variable with the service's base URL.
pub const ENV_BASE_URL: &str = "LINGO_LLM_BASE_URL";
/// The environment variable with the model name.
pub const ENV_MODEL: &str = "LINGO_LLM_MODEL";
/// The environment variable with the API key (optional).
pub const ENV_API_KEY: &str = "LINGO_LLM_API_KEY";
/// The environment variable with the per-attempt timeout in seconds (optional).
pub const ENV_TIMEOUT: &str = "LINGO_LLM_TIMEOUT_S";
/// The environment variable with the number of attempts (optional).
pub const ENV_MAX_ATTEMPTS: &str = "LINGO_LLM_MAX_ATTEMPTS";
/// The environment variable with the reply's token limit (optional).
pub const ENV_MAX_TOKENS: &str = "LINGO_LLM_MAX_TOKENS";
/// The environment variable with the response format (optional): none, json_object, json_schema.
pub const ENV_RESPONSE_FORMAT: &str = "LINGO_LLM_RESPONSE_FORMAT";

/// The largest `max_tokens` a configuration may ask for: a parse is well under a hundred tokens.
pub const MAX_TOKENS_LIMIT: u32 = 4096;

/// The longest part of a failing reply quoted in an error message, in characters.
pub const QUOTED_REPLY_CHARS: usize = 120;

/// Most attempts a configuration may ask for: retries are for transient overload, not for
/// waiting out an outage.
pub const MAX_ATTEMPTS_LIMIT: u32 = 10;

/// How to reach the service.
#[derive(Clone, PartialEq)]
pub struct LlmConfig {
    /// The base URL, without the `/chat/completions` suffix.
    pub base_url: String,
    /// The model name sent in each request.
    pub model: String,
    /// The bearer token, if the service needs one.
    pub api_key: Option<String>,
    /// Time allowed for one attempt (connect, send, and read the whole reply).
    pub timeout: Duration,
    /// Attempts in all, the first included (1 ..= [`MAX_ATTEMPTS_LIMIT`]).
    pub max_attempts: u32,
    /// Wait before the first retry; doubled before each later one.
    pub backoff: Duration,
    /// The longest wait between attempts, `Retry-After` included.
    pub max_backoff: Duration,
    /// Sampling temperature (the reference uses 0.2).
    pub temperature: f32,
    /// The reply's token limit, sent as `max_tokens`; a reply cut there is [`LlmError::CutOff`].
    pub max_tokens: u32,
    /// How the reply is constrained.
    pub response_format: ResponseFormat,
}

impl fmt::Debug for LlmConfig {
    // The key stays out of logs and error reports.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LlmConfig")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<set>"))
            .field("timeout", &self.timeout)
            .field("max_attempts", &self.max_attempts)
            .field("backoff", &self.backoff)
            .field("max_backoff", &self.max_backoff)
            .field("temperature", &self.temperature)
            .field("max_tokens", &self.max_tokens)
            .field("response_format", &self.response_format)
            .finish()
    }
}

impl LlmConfig {
    /// A configuration with the defaults: 30 s per attempt, 3 attempts, 0.5 s first backoff
    /// (at most 8 s), temperature 0.2, 256 tokens, no response format, no key.
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> Self {
        LlmConfig {
            base_url: base_url.into(),
            model: model.into(),
            api_key: None,
            timeout: Duration::from_secs(30),
            max_attempts: 3,
            backoff: Duration::from_millis(500),
            max_backoff: Duration::from_secs(8),
            temperature: 0.2,
            max_tokens: 256,
            response_format: ResponseFormat::None,
        }
    }

    /// Reads the configuration from the process environment (the variables above).
    pub fn from_env() -> Result<Self, LlmError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// Reads the configuration through `get` (the environment, or a map in tests).
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<Self, LlmError> {
        let required = |name: &'static str| {
            get(name)
                .map(|v| v.trim().to_string())
                .filter(|v| !v.is_empty())
                .ok_or(LlmError::Config { variable: name, problem: "is not set".into() })
        };
        let base_url = required(ENV_BASE_URL)?;
        if !(base_url.starts_with("http://") || base_url.starts_with("https://")) {
            return Err(LlmError::Config {
                variable: ENV_BASE_URL,
                problem: format!("{base_url:?} is not an http:// or https:// URL"),
            });
        }
        let mut c = LlmConfig::new(base_url, required(ENV_MODEL)?);
        c.api_key = get(ENV_API_KEY).filter(|k| !k.trim().is_empty());
        if let Some(v) = get(ENV_TIMEOUT) {
            match v.trim().parse::<f64>() {
                Ok(s) if s.is_finite() && s > 0.0 && s <= 600.0 => {
                    c.timeout = Duration::from_secs_f64(s);
                }
                _ => {
                    return Err(LlmError::Config {
                        variable: ENV_TIMEOUT,
                        problem: format!("{v:?} is not a number of seconds in (0, 600]"),
                    });
                }
            }
        }
        if let Some(v) = get(ENV_MAX_ATTEMPTS) {
            match v.trim().parse::<u32>() {
                Ok(n) if (1..=MAX_ATTEMPTS_LIMIT).contains(&n) => c.max_attempts = n,
                _ => {
                    return Err(LlmError::Config {
                        variable: ENV_MAX_ATTEMPTS,
                        problem: format!("{v:?} is not an integer in 1..={MAX_ATTEMPTS_LIMIT}"),
                    });
                }
            }
        }
        if let Some(v) = get(ENV_MAX_TOKENS) {
            match v.trim().parse::<u32>() {
                Ok(n) if (1..=MAX_TOKENS_LIMIT).contains(&n) => c.max_tokens = n,
                _ => {
                    return Err(LlmError::Config {
                        variable: ENV_MAX_TOKENS,
                        problem: format!("{v:?} is not an integer in 1..={MAX_TOKENS_LIMIT}"),
                    });
                }
            }
        }
        if let Some(v) = get(ENV_RESPONSE_FORMAT).filter(|v| !v.trim().is_empty()) {
            c.response_format = v
                .parse()
                .map_err(|problem| LlmError::Config { variable: ENV_RESPONSE_FORMAT, problem })?;
        }
        Ok(c)
    }

    /// The chat-completions endpoint.
    pub fn endpoint(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }
}

/// Why the `llm` parser gave no parse.
///
/// The variants that read the reply (from [`LlmError::NoReply`] on) carry the reply's text and
/// quote its first [`QUOTED_REPLY_CHARS`] characters in their message.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LlmError {
    /// A configuration variable is missing or invalid.
    Config {
        /// The environment variable.
        variable: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The attempt ran past the timeout (not retried: a server that serves one request at a
    /// time would still be working on the abandoned one).
    Timeout {
        /// Attempts made.
        attempts: u32,
        /// The per-attempt timeout, milliseconds.
        timeout_ms: u64,
    },
    /// The service could not be reached before the request was sent (connection refused, DNS,
    /// TLS); a refused connection is retried.
    Transport {
        /// Attempts made.
        attempts: u32,
        /// The client's description.
        message: String,
    },
    /// The connection failed after the request was sent, before a whole answer came back (the
    /// server died or dropped the request); not retried, since the request may have run.
    Dropped {
        /// The client's description.
        message: String,
    },
    /// The service answered with an error status (after retries for 429 and 5xx).
    Status {
        /// The HTTP status.
        status: u16,
        /// Attempts made.
        attempts: u32,
        /// The service's error message, shortened.
        message: String,
    },
    /// The HTTP body is not a chat-completions response (malformed, truncated, too large).
    Body {
        /// What is wrong.
        message: String,
    },
    /// The response holds no usable message (no choice, no content, blank content).
    NoReply {
        /// What is missing.
        message: String,
    },
    /// The reply stopped at the token limit (`finish_reason: "length"`).
    CutOff {
        /// The limit sent.
        max_tokens: u32,
        /// The reply as far as it got.
        reply: String,
    },
    /// The message content is not valid JSON, or not exactly one JSON object.
    Format {
        /// What is wrong.
        message: String,
        /// The reply.
        reply: String,
    },
    /// The object does not follow the schema (keys, types, nesting, lengths, counts).
    Schema {
        /// What is wrong.
        message: String,
        /// The reply.
        reply: String,
    },
    /// A predicate that no canonical predicate stands for.
    UnknownPredicate {
        /// The predicate as the reply wrote it.
        predicate: String,
        /// The reply.
        reply: String,
    },
    /// A source or reference that does not occur in the instruction.
    Hallucinated {
        /// "source" or "reference".
        field: &'static str,
        /// The phrase.
        phrase: String,
        /// The reply.
        reply: String,
    },
    /// A reference that names the object being moved ("put the red apple left of the red
    /// apple").
    SelfReference {
        /// The phrase.
        phrase: String,
        /// The reply.
        reply: String,
    },
}

impl LlmError {
    pub(crate) fn format(message: impl Into<String>) -> Self {
        LlmError::Format { message: message.into(), reply: String::new() }
    }

    pub(crate) fn schema(message: impl Into<String>) -> Self {
        LlmError::Schema { message: message.into(), reply: String::new() }
    }

    /// The same error carrying `content` as the reply it quotes.
    pub(crate) fn with_reply(mut self, content: &str) -> Self {
        match &mut self {
            LlmError::CutOff { reply, .. }
            | LlmError::Format { reply, .. }
            | LlmError::Schema { reply, .. }
            | LlmError::UnknownPredicate { reply, .. }
            | LlmError::Hallucinated { reply, .. }
            | LlmError::SelfReference { reply, .. } => *reply = content.to_string(),
            _ => {}
        }
        self
    }

    /// The reply this error quotes, if it read one.
    pub fn reply(&self) -> Option<&str> {
        match self {
            LlmError::CutOff { reply, .. }
            | LlmError::Format { reply, .. }
            | LlmError::Schema { reply, .. }
            | LlmError::UnknownPredicate { reply, .. }
            | LlmError::Hallucinated { reply, .. }
            | LlmError::SelfReference { reply, .. } => Some(reply),
            _ => None,
        }
    }

    /// Whether the service failed (exit status 1: timeout, transport, dropped connection, an
    /// error status, a body that is not a chat completion), rather than the configuration or
    /// the reply's content being unusable (exit status 2).
    pub fn is_service_failure(&self) -> bool {
        matches!(
            self,
            LlmError::Timeout { .. }
                | LlmError::Transport { .. }
                | LlmError::Dropped { .. }
                | LlmError::Status { .. }
                | LlmError::Body { .. }
        )
    }
}

/// `reply`'s first [`QUOTED_REPLY_CHARS`] characters on one line, quoted, "..." when cut.
fn quoted(reply: &str) -> String {
    let line = reply.split_whitespace().collect::<Vec<_>>().join(" ");
    if line.chars().count() > QUOTED_REPLY_CHARS {
        let cut: String = line.chars().take(QUOTED_REPLY_CHARS).collect();
        format!("{cut:?}...")
    } else {
        format!("{line:?}")
    }
}

impl fmt::Display for LlmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LlmError::Config { variable, problem } => {
                write!(f, "llm parser: {variable} {problem}")
            }
            LlmError::Timeout { attempts, timeout_ms } => write!(
                f,
                "llm parser: no reply within {timeout_ms} ms ({attempts} attempt{}; a timeout is \
                 not retried, raise {ENV_TIMEOUT})",
                if *attempts == 1 { "" } else { "s" }
            ),
            LlmError::Transport { attempts, message } => write!(
                f,
                "llm parser: cannot reach the service ({attempts} attempt{}): {message}",
                if *attempts == 1 { "" } else { "s" }
            ),
            LlmError::Dropped { message } => write!(
                f,
                "llm parser: the connection failed after the request was sent, before a whole \
                 answer came (the service died or dropped the request; not retried): {message}"
            ),
            LlmError::Status { status, attempts, message } => {
                write!(f, "llm parser: the service answered HTTP {status}")?;
                if *attempts > 1 {
                    write!(f, " after {attempts} attempts")?;
                }
                if *status == 401 || *status == 403 {
                    write!(f, " (check {ENV_API_KEY})")?;
                }
                if !message.is_empty() {
                    write!(f, ": {message}")?;
                }
                Ok(())
            }
            LlmError::Body { message } => {
                write!(f, "llm parser: not a chat-completions response: {message}")
            }
            LlmError::NoReply { message } => write!(f, "llm parser: no usable reply: {message}"),
            LlmError::CutOff { max_tokens, reply } => write!(
                f,
                "llm parser: the reply was cut off at the limit of {max_tokens} tokens (raise \
                 {ENV_MAX_TOKENS}, or constrain it with {ENV_RESPONSE_FORMAT}); the reply was {}",
                quoted(reply)
            ),
            LlmError::Format { message, reply } => write!(
                f,
                "llm parser: the reply is not valid JSON: {message}; the reply was {}",
                quoted(reply)
            ),
            LlmError::Schema { message, reply } => write!(
                f,
                "llm parser: the reply does not match the schema: {message}; the reply was {}",
                quoted(reply)
            ),
            LlmError::UnknownPredicate { predicate, reply } => write!(
                f,
                "llm parser: the reply's predicate {predicate:?} is none of lingo's predicates; \
                 the reply was {}",
                quoted(reply)
            ),
            LlmError::Hallucinated { field, phrase, reply } => write!(
                f,
                "llm parser: the reply's {field} {phrase:?} does not occur in the instruction; \
                 the reply was {}",
                quoted(reply)
            ),
            LlmError::SelfReference { phrase, reply } => write!(
                f,
                "llm parser: the reply's reference {phrase:?} names the object being moved; a \
                 reference must be another object; the reply was {}",
                quoted(reply)
            ),
        }
    }
}

impl std::error::Error for LlmError {}

/// The `llm` parser over one service configuration.
#[derive(Clone, Debug)]
pub struct LlmParser {
    config: LlmConfig,
}

impl LlmParser {
    /// A parser for `config`.
    pub fn new(config: LlmConfig) -> Self {
        LlmParser { config }
    }

    /// A parser configured from the environment.
    pub fn from_env() -> Result<Self, LlmError> {
        Ok(LlmParser::new(LlmConfig::from_env()?))
    }

    /// The configuration.
    pub fn config(&self) -> &LlmConfig {
        &self.config
    }

    /// Asks the service and reads its reply, with the LLM's own error type.
    pub fn ask(&self, instruction: &str) -> Result<Parse, LlmError> {
        let message = prompt::user_message(instruction);
        let format = self.config.response_format.request_field(instruction);
        let content = http::complete(&self.config, &message, format)?;
        reply::interpret(&content, instruction)
    }
}

impl Parser for LlmParser {
    fn name(&self) -> &'static str {
        "llm"
    }

    fn parse(&self, instruction: &str) -> Result<Parse, ParseError> {
        // An instruction with no words is refused here, without a request.
        if instruction.split_whitespace().next().is_none() {
            return Err(ParseError::Rules(RulesError::Empty));
        }
        self.ask(instruction).map_err(ParseError::Llm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn lookup(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> =
            pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn configuration_comes_from_the_variables() {
        let c = LlmConfig::from_lookup(lookup(&[
            (ENV_BASE_URL, "http://127.0.0.1:9/v1/"),
            (ENV_MODEL, "m"),
            (ENV_API_KEY, "sk-secret"),
            (ENV_TIMEOUT, "2.5"),
            (ENV_MAX_ATTEMPTS, "5"),
        ]))
        .unwrap();
        assert_eq!(c.endpoint(), "http://127.0.0.1:9/v1/chat/completions");
        assert_eq!(c.timeout, Duration::from_millis(2500));
        assert_eq!((c.max_attempts, c.api_key.as_deref()), (5, Some("sk-secret")));
        assert!(!format!("{c:?}").contains("sk-secret"));
        let d = LlmConfig::from_lookup(lookup(&[(ENV_BASE_URL, "https://x/v1"), (ENV_MODEL, "m")]))
            .unwrap();
        assert_eq!((d.max_attempts, d.api_key), (3, None));
    }

    #[test]
    fn bad_configuration_names_the_variable() {
        let e = LlmConfig::from_lookup(lookup(&[(ENV_MODEL, "m")])).unwrap_err();
        assert_eq!(e.to_string(), "llm parser: LINGO_LLM_BASE_URL is not set");
        for (var, value) in [
            (ENV_BASE_URL, "ftp://x"),
            (ENV_TIMEOUT, "0"),
            (ENV_TIMEOUT, "NaN"),
            (ENV_MAX_ATTEMPTS, "0"),
            (ENV_MAX_ATTEMPTS, "11"),
        ] {
            let mut pairs = vec![(ENV_BASE_URL, "http://h/v1"), (ENV_MODEL, "m")];
            pairs.retain(|(k, _)| *k != var);
            pairs.push((var, value));
            match LlmConfig::from_lookup(lookup(&pairs)) {
                Err(LlmError::Config { variable, .. }) => assert_eq!(variable, var),
                other => panic!("{var}={value}: {other:?}"),
            }
        }
        assert!(matches!(
            LlmConfig::from_lookup(lookup(&[(ENV_BASE_URL, "http://h")])),
            Err(LlmError::Config { variable: ENV_MODEL, .. })
        ));
    }

    #[test]
    fn an_empty_instruction_sends_nothing() {
        // Port 9 (discard) on localhost is never contacted: the check comes first.
        let p = LlmParser::new(LlmConfig::new("http://127.0.0.1:9/v1", "m"));
        assert_eq!(p.parse(" \n "), Err(ParseError::Rules(RulesError::Empty)));
        assert_eq!(p.name(), "llm");
    }

    #[test]
    fn the_reply_settings_come_from_the_variables() {
        let base = [(ENV_BASE_URL, "http://h/v1"), (ENV_MODEL, "m")];
        let c = LlmConfig::from_lookup(lookup(&base)).unwrap();
        assert_eq!((c.max_tokens, c.response_format), (256, ResponseFormat::None));
        let mut pairs = base.to_vec();
        pairs.extend([(ENV_MAX_TOKENS, "64"), (ENV_RESPONSE_FORMAT, "json_object")]);
        let c = LlmConfig::from_lookup(lookup(&pairs)).unwrap();
        assert_eq!((c.max_tokens, c.response_format), (64, ResponseFormat::JsonObject));
        for (var, value) in
            [(ENV_MAX_TOKENS, "0"), (ENV_MAX_TOKENS, "5000"), (ENV_RESPONSE_FORMAT, "json")]
        {
            let mut pairs = base.to_vec();
            pairs.push((var, value));
            match LlmConfig::from_lookup(lookup(&pairs)) {
                Err(e @ LlmError::Config { .. }) => assert!(e.to_string().contains(var), "{e}"),
                other => panic!("{var}={value}: {other:?}"),
            }
        }
    }

    #[test]
    fn service_failures_and_bad_replies_are_told_apart() {
        let dropped = LlmError::Dropped { message: "connection reset".into() };
        assert!(dropped.is_service_failure());
        assert!(dropped.to_string().contains("after the request was sent"), "{dropped}");
        let cut = LlmError::CutOff { max_tokens: 8, reply: "{\"action\": \"pu".into() };
        assert!(!cut.is_service_failure());
        assert_eq!(
            cut.to_string(),
            "llm parser: the reply was cut off at the limit of 8 tokens (raise LINGO_LLM_MAX_TOKENS, \
             or constrain it with LINGO_LLM_RESPONSE_FORMAT); the reply was \"{\\\"action\\\": \\\"pu\""
        );
        assert_eq!(cut.reply(), Some("{\"action\": \"pu"));
        assert!(LlmError::Timeout { attempts: 1, timeout_ms: 5 }.is_service_failure());
    }

    #[test]
    fn status_messages_point_at_the_key() {
        let e = LlmError::Status { status: 401, attempts: 1, message: "invalid key".into() };
        assert_eq!(
            e.to_string(),
            "llm parser: the service answered HTTP 401 (check LINGO_LLM_API_KEY): invalid key"
        );
    }
}
