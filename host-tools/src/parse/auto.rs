//! `--parser auto`: the rules parser first; the LLM parser only when the rules refuse and a
//! service is configured (LINGO_LLM_BASE_URL set). Which of the two parsed is part of the
//! answer ([`AutoParser::parse_with`]), so `--json` can say it.

#[cfg(test)]
use super::RulesError;
use super::llm::{ENV_BASE_URL, LlmError, LlmParser};
use super::{Parse, ParseError, Parser, RulesParser};

/// Rules first, then the LLM parser when one is configured.
#[derive(Clone, Debug)]
pub struct AutoParser {
    llm: Option<LlmParser>,
}

impl AutoParser {
    /// The rules parser alone when LINGO_LLM_BASE_URL is unset or empty; with the LLM parser
    /// behind it otherwise (a configuration that is set but wrong is an error here, not at
    /// the first refusal).
    pub fn from_env() -> Result<Self, LlmError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// [`AutoParser::from_env`] reading the variables through `get`.
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<Self, LlmError> {
        let configured = get(ENV_BASE_URL).is_some_and(|v| !v.trim().is_empty());
        let llm = if configured {
            Some(LlmParser::new(super::LlmConfig::from_lookup(get)?))
        } else {
            None
        };
        Ok(AutoParser { llm })
    }

    /// Rules first, then `llm` when there is one.
    pub fn new(llm: Option<LlmParser>) -> Self {
        AutoParser { llm }
    }

    /// Whether an LLM parser stands behind the rules.
    pub fn has_llm(&self) -> bool {
        self.llm.is_some()
    }

    /// The parse and the name of the parser that made it ("rules" or "llm"). The LLM is asked
    /// only when the rules could not read the instruction, not when they read it and found it
    /// wrong ([`ParseError::is_read_but_invalid`]: a self-reference, a bad distance, ...). When
    /// both fail, the error carries both reasons.
    pub fn parse_with(&self, instruction: &str) -> Result<(Parse, &'static str), ParseError> {
        let refused = match RulesParser.parse(instruction) {
            Ok(p) => return Ok((p, "rules")),
            // Read, and wrong: no other parser would make it right.
            Err(e) if e.is_read_but_invalid() => return Err(e.into()),
            Err(e) => ParseError::from(e),
        };
        let Some(llm) = &self.llm else { return Err(refused) };
        match llm.parse(instruction) {
            Ok(p) => Ok((p, "llm")),
            Err(e) => Err(ParseError::Both { rules: Box::new(refused), llm: Box::new(e) }),
        }
    }
}

impl Parser for AutoParser {
    fn name(&self) -> &'static str {
        "auto"
    }

    fn parse(&self, instruction: &str) -> Result<Parse, ParseError> {
        self.parse_with(instruction).map(|(p, _)| p)
    }

    fn parse_named(&self, instruction: &str) -> Result<(Parse, &'static str), ParseError> {
        self.parse_with(instruction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_service_auto_is_the_rules_parser() {
        let auto = AutoParser::from_lookup(|_| None).unwrap();
        assert!(!auto.has_llm());
        let (p, by) = auto.parse_with("put the cup left of the plate").unwrap();
        assert_eq!((p, by), (RulesParser.parse("put the cup left of the plate").unwrap(), "rules"));
        assert_eq!(
            auto.parse_with("put the cup under the plate").unwrap_err(),
            ParseError::Rules(RulesParser.parse("put the cup under the plate").unwrap_err())
        );
    }

    #[test]
    fn an_instruction_read_and_found_wrong_is_not_asked_again() {
        // The URL is never contacted: a self-reference is the rules parser's last word.
        let get = |k: &str| match k {
            ENV_BASE_URL => Some("http://127.0.0.1:9".to_string()),
            super::super::llm::ENV_MODEL => Some("m".to_string()),
            _ => None,
        };
        let auto = AutoParser::from_lookup(get).unwrap();
        assert!(auto.has_llm());
        let e = auto.parse_with("put the red apple left of the red apple").unwrap_err();
        assert!(matches!(e, ParseError::Rules(RulesError::SelfReference { .. })), "{e}");
        let e = auto.parse_with("put the lid -5 cm left of the pot").unwrap_err();
        assert!(matches!(e, ParseError::Rules(RulesError::BadDistance { .. })), "{e}");
    }

    #[test]
    fn a_wrong_configuration_is_an_error_up_front() {
        let get = |k: &str| (k == ENV_BASE_URL).then(|| "ftp://x".to_string());
        assert!(AutoParser::from_lookup(get).is_err());
    }
}
