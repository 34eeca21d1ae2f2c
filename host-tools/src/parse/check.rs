//! The check of meaning: an `llm` parse that is valid but disagrees with a successful rules
//! parse of the same instruction (another source, other references or predicates, another
//! number of relations) is reported as a warning, never a failure, so that a wrong but
//! well-formed reply is visible in `lingo ground` and `lingo parse`. The action is not
//! compared: the prompt's demonstrations map verbs to "move", and skills match either.

use super::{Parse, RulesParser};

/// A warning when `llm` (the `llm` parser's result for `instruction`) disagrees with the rules
/// parser; `None` when they agree or when the rules parser cannot read the instruction (then
/// there is nothing to compare with).
pub fn disagreement(instruction: &str, llm: &Parse) -> Option<String> {
    let rules = RulesParser.parse(instruction).ok()?;
    compare(&rules, llm)
}

/// The disagreement between a rules parse and an `llm` parse, as one line.
pub fn compare(rules: &Parse, llm: &Parse) -> Option<String> {
    let mut diffs = Vec::new();
    if rules.source != llm.source {
        diffs.push(format!("source {:?}, the rules parser {:?}", llm.source, rules.source));
    }
    let pairs = |p: &Parse| -> Vec<String> {
        p.target.iter().map(|r| format!("{} {}", r.reference, r.predicate)).collect()
    };
    let (want, got) = (pairs(rules), pairs(llm));
    if want != got {
        diffs.push(format!("target [{}], the rules parser [{}]", got.join("; "), want.join("; ")));
    }
    if diffs.is_empty() {
        None
    } else {
        Some(format!(
            "the llm parse disagrees with the rules parser: {} (the llm parse is used; check it)",
            diffs.join("; ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::Relation;
    use lingo_core::Predicate;

    fn parse(source: &str, target: &[(&str, Predicate)]) -> Parse {
        Parse {
            action: "move".into(),
            source: source.into(),
            source_pick: None,
            target: target.iter().map(|(r, p)| Relation::new(*r, *p)).collect(),
        }
    }

    #[test]
    fn agreement_is_silent_and_the_action_is_not_compared() {
        let i = "put the red cube left of the blue ring";
        assert_eq!(disagreement(i, &parse("red cube", &[("blue ring", Predicate::Left)])), None);
    }

    #[test]
    fn other_predicates_or_references_are_named() {
        let i = "put the red cube left of the blue ring and behind the bowl";
        let w = disagreement(
            i,
            &parse("red cube", &[("blue ring", Predicate::Right), ("bowl", Predicate::Above)]),
        )
        .expect("a warning");
        assert_eq!(
            w,
            "the llm parse disagrees with the rules parser: target [blue ring right; bowl above], the \
             rules parser [blue ring left; bowl above] (the llm parse is used; check it)"
        );
        let w =
            disagreement(i, &parse("cube", &[("blue ring", Predicate::Left)])).expect("a warning");
        assert!(w.contains("source \"cube\", the rules parser \"red cube\""), "{w}");
        assert!(w.contains("target [blue ring left]"), "{w}");
    }

    #[test]
    fn nothing_is_compared_when_the_rules_parser_fails() {
        let i = "kindly put the red cube left of the blue ring";
        assert_eq!(disagreement(i, &parse("red cube", &[("blue ring", Predicate::Right)])), None);
    }
}
