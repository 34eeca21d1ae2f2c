//! The `llm` parser: any OpenAI-compatible chat-completions service, asked with the prompt of
//! REFERENCE.md 6 for one JSON object, whose reply is read strictly (see [`reply`]).
//!
//! Configuration comes from the environment ([`LlmConfig::from_env`], docs/parsing.md):
//! `LINGO_LLM_BASE_URL` (e.g. `https://api.openai.com/v1` or `http://127.0.0.1:8080/v1`; the
//! request goes to `<base>/chat/completions`), `LINGO_LLM_MODEL`, `LINGO_LLM_API_KEY`
//! (optional: sent as a bearer token when set), `LINGO_LLM_TIMEOUT_S` (per attempt, default
//! 30) and `LINGO_LLM_MAX_ATTEMPTS` (default 3). Only HTTP 429, 5xx and timeouts are retried,
//! with exponential backoff; every other failure is reported at once.

mod http;
mod prompt;
pub mod reply;

use std::fmt;
use std::time::Duration;

use super::{Parse, ParseError, Parser};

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
            .finish()
    }
}

impl LlmConfig {
    /// A configuration with the defaults: 30 s per attempt, 3 attempts, 0.5 s first backoff
    /// (at most 8 s), temperature 0.2, no key.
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
                .ok_or(LlmError::Config {
                    variable: name,
                    problem: "is not set".into(),
                })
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
        Ok(c)
    }

    /// The chat-completions endpoint.
    pub fn endpoint(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }
}

/// Why the `llm` parser gave no parse.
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
    /// Every attempt ran past the timeout.
    Timeout {
        /// Attempts made.
        attempts: u32,
        /// The per-attempt timeout, milliseconds.
        timeout_ms: u64,
    },
    /// The service could not be reached (connection refused, DNS, TLS, reset).
    Transport {
        /// Attempts made.
        attempts: u32,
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
    /// The response holds no usable message (no choice, no content, cut off by a length limit).
    NoReply {
        /// What is missing.
        message: String,
    },
    /// The message content is not one JSON object.
    Format {
        /// What is wrong.
        message: String,
    },
    /// The object does not follow the schema (keys, types, lengths, counts).
    Schema {
        /// What is wrong.
        message: String,
    },
    /// A predicate that no canonical predicate stands for.
    UnknownPredicate {
        /// The predicate as the reply wrote it.
        predicate: String,
    },
    /// A source or reference that does not occur in the instruction.
    Hallucinated {
        /// "source" or "reference".
        field: &'static str,
        /// The phrase.
        phrase: String,
    },
}

impl LlmError {
    pub(crate) fn format(message: impl Into<String>) -> Self {
        LlmError::Format {
            message: message.into(),
        }
    }

    pub(crate) fn schema(message: impl Into<String>) -> Self {
        LlmError::Schema {
            message: message.into(),
        }
    }
}

impl fmt::Display for LlmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LlmError::Config { variable, problem } => {
                write!(f, "llm parser: {variable} {problem}")
            }
            LlmError::Timeout {
                attempts,
                timeout_ms,
            } => write!(
                f,
                "llm parser: no reply within {timeout_ms} ms ({attempts} attempt{})",
                if *attempts == 1 { "" } else { "s" }
            ),
            LlmError::Transport { attempts, message } => write!(
                f,
                "llm parser: cannot reach the service ({attempts} attempt{}): {message}",
                if *attempts == 1 { "" } else { "s" }
            ),
            LlmError::Status {
                status,
                attempts,
                message,
            } => {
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
            LlmError::Format { message } => write!(f, "llm parser: {message}"),
            LlmError::Schema { message } => write!(f, "llm parser: {message}"),
            LlmError::UnknownPredicate { predicate } => write!(
                f,
                "llm parser: the reply's predicate {predicate:?} is none of lingo's predicates"
            ),
            LlmError::Hallucinated { field, phrase } => write!(
                f,
                "llm parser: the reply's {field} {phrase:?} does not occur in the instruction"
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
        let content = http::complete(&self.config, &message)?;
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
            return Err(ParseError::Empty);
        }
        self.ask(instruction).map_err(ParseError::Llm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn lookup(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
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
        assert_eq!(
            (c.max_attempts, c.api_key.as_deref()),
            (5, Some("sk-secret"))
        );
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
            Err(LlmError::Config {
                variable: ENV_MODEL,
                ..
            })
        ));
    }

    #[test]
    fn an_empty_instruction_sends_nothing() {
        // Port 9 (discard) on localhost is never contacted: the check comes first.
        let p = LlmParser::new(LlmConfig::new("http://127.0.0.1:9/v1", "m"));
        assert_eq!(p.parse(" \n "), Err(ParseError::Empty));
        assert_eq!(p.name(), "llm");
    }

    #[test]
    fn status_messages_point_at_the_key() {
        let e = LlmError::Status {
            status: 401,
            attempts: 1,
            message: "invalid key".into(),
        };
        assert_eq!(
            e.to_string(),
            "llm parser: the service answered HTTP 401 (check LINGO_LLM_API_KEY): invalid key"
        );
    }
}
