//! Parser accuracy: exact match against the benchmark episodes' ground-truth parses and
//! against a hand-written paraphrase set, with the table `lingo parse --accuracy` prints.
//!
//! An episode stores the phrase naming the moved object (`target_phrase`) and, per relation,
//! the reference phrase as the instruction wrote it and the canonical predicate. A parse
//! matches when its source equals `target_phrase`, its relations equal the steps in order
//! (phrases compared lower-cased, as the parser lower-cases, so CLIPort's "letter R shape"
//! is "letter r shape"), and its action is the template's verb ("pack" for the packing tasks,
//! "put" otherwise).
//!
//! Every score also counts the parses whose source and relations match with any action (the
//! `llm` parser's demonstrations say "move" for "put"), the parser's errors by kind, and the
//! time each parse took, for [`timed_table`] (`lingo parse --accuracy --parser llm`).

use std::collections::BTreeMap;
use std::time::Instant;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::{Parse, ParseError, Parser, Relation, RulesError};
use crate::bench::dataset::generate_split;
use crate::bench::episode::Episode;
use crate::bench::task::{Split, Task};

/// The parse an episode's ground truth says its instruction has.
pub fn expected(task: Task, ep: &Episode) -> Parse {
    let action = match (&ep.action, task) {
        (Some(a), _) => a.as_str(),
        (None, Task::Packing(_)) => "pack",
        (None, _) => "put",
    };
    // "between A and B": the gold parse's two steps are one relation of the parse.
    let mut target: Vec<Relation> = Vec::with_capacity(ep.parse.len());
    let mut steps = ep.parse.iter();
    while let Some(s) = steps.next() {
        let mut r = Relation::new(s.reference.to_lowercase(), s.predicate);
        r.distance = s.distance;
        r.pick = s.pick.clone();
        if s.predicate == lingo_core::Predicate::Between {
            r.and = steps.next().map(|b| b.reference.to_lowercase());
        }
        target.push(r);
    }
    Parse {
        action: action.to_string(),
        source: ep.target_phrase.to_lowercase(),
        source_pick: ep.target_pick.clone(),
        target,
    }
}

/// One row of the accuracy table.
#[derive(Clone, Debug, PartialEq)]
pub struct Score {
    /// The task name, or the paraphrase file's name.
    pub name: String,
    /// Instructions parsed.
    pub total: usize,
    /// Instructions whose parse matched exactly.
    pub exact: usize,
    /// The first mismatch: the instruction and what the parser returned (or its error).
    pub first_miss: Option<(String, String)>,
    /// Parses whose source and relations match, whatever the action.
    pub relations: usize,
    /// The parser's errors by kind ("format", "schema", "hallucinated", ...).
    pub errors: BTreeMap<&'static str, usize>,
    /// Milliseconds each parse took, in order.
    pub elapsed_ms: Vec<f64>,
}

/// A parse error's kind, the key of [`Score::errors`].
pub fn error_kind(e: &ParseError) -> &'static str {
    use super::LlmError as L;
    match e {
        ParseError::Llm(l) => match l {
            L::Config { .. } => "config",
            L::Timeout { .. } => "timeout",
            L::Transport { .. } => "transport",
            L::Dropped { .. } => "dropped",
            L::Status { .. } => "status",
            L::Body { .. } => "body",
            L::NoReply { .. } => "no-reply",
            L::CutOff { .. } => "cut-off",
            L::Format { .. } => "not-json",
            L::Schema { .. } => "schema",
            L::UnknownPredicate { .. } => "predicate",
            L::Hallucinated { .. } => "hallucinated",
            L::SelfReference { .. } => "self-reference",
        },
        ParseError::Rules(RulesError::SelfReference { .. }) => "self-reference",
        _ => "rules",
    }
}

impl Score {
    /// Exact-match accuracy in percent (100 for an empty set, which has no misses).
    pub fn percent(&self) -> f64 {
        if self.total == 0 { 100.0 } else { 100.0 * self.exact as f64 / self.total as f64 }
    }

    fn new(name: &str) -> Self {
        Score {
            name: name.to_string(),
            total: 0,
            exact: 0,
            first_miss: None,
            relations: 0,
            errors: BTreeMap::new(),
            elapsed_ms: Vec::new(),
        }
    }

    /// The `q`-quantile of the parse times (nearest rank), milliseconds; 0 for no parses.
    pub fn quantile_ms(&self, q: f64) -> f64 {
        let mut t = self.elapsed_ms.clone();
        if t.is_empty() {
            return 0.0;
        }
        t.sort_by(f64::total_cmp);
        let rank = ((q * t.len() as f64).ceil() as usize).clamp(1, t.len());
        t[rank - 1]
    }

    /// Adds `other`'s counts to this score (the "all" row).
    fn add(&mut self, other: &Score) {
        self.total += other.total;
        self.exact += other.exact;
        self.relations += other.relations;
        for (k, n) in &other.errors {
            *self.errors.entry(k).or_default() += n;
        }
        self.elapsed_ms.extend(&other.elapsed_ms);
    }

    fn record(&mut self, parser: &dyn Parser, instruction: &str, want: &Parse) {
        self.total += 1;
        let start = Instant::now();
        let got = parser.parse(instruction);
        self.elapsed_ms.push(start.elapsed().as_secs_f64() * 1e3);
        match &got {
            Ok(p) if p.source == want.source && p.target == want.target => self.relations += 1,
            Ok(_) => {}
            Err(e) => *self.errors.entry(error_kind(e)).or_default() += 1,
        }
        if got.as_ref() == Ok(want) {
            self.exact += 1;
        } else if self.first_miss.is_none() {
            let shown = match got {
                Ok(p) => serde_json::to_string(&p).unwrap_or_else(|e| e.to_string()),
                Err(e) => format!("error: {e}"),
            };
            self.first_miss = Some((instruction.to_string(), shown));
        }
    }
}

/// Scores `parser` on the first `n` test episodes of `task` (the suite's default seeds).
pub fn score_task(parser: &dyn Parser, task: Task, n: u32) -> anyhow::Result<Score> {
    let episodes = generate_split(task, Split::Test, n, None)?;
    let mut score = Score::new(task.name());
    for ep in &episodes {
        score.record(parser, &ep.instruction, &expected(task, ep));
    }
    Ok(score)
}

/// Scores `parser` on every task's test split, the paper's 20 and the language family's
/// four; `n` overrides the default split sizes.
pub fn score_suite(parser: &dyn Parser, n: Option<u32>) -> anyhow::Result<Vec<Score>> {
    Task::ALL
        .iter()
        .chain(&Task::LANGUAGE)
        .map(|&t| score_task(parser, t, n.unwrap_or_else(|| t.default_n(Split::Test))))
        .collect()
}

/// One line of a paraphrase file: an instruction and the parse it should get.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paraphrase {
    /// The instruction.
    pub instruction: String,
    /// The expected parse.
    pub parse: Parse,
}

/// Reads a paraphrase set (JSON Lines; blank lines skipped), naming the bad line on error.
pub fn read_paraphrases(text: &str) -> anyhow::Result<Vec<Paraphrase>> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("line {}", i + 1)))
        .collect()
}

/// Scores `parser` on a paraphrase set.
pub fn score_paraphrases(parser: &dyn Parser, name: &str, set: &[Paraphrase]) -> Score {
    let mut score = Score::new(name);
    for p in set {
        score.record(parser, &p.instruction, &p.parse);
    }
    score
}

/// The table: one row per score, then the first miss of every row that has one.
pub fn table(scores: &[Score]) -> String {
    let width = scores.iter().map(|s| s.name.len()).max().unwrap_or(4).max(4);
    let mut out = format!("{:width$}  {:>6}  {:>6}  {:>8}\n", "task", "n", "exact", "accuracy");
    for s in scores {
        out.push_str(&format!(
            "{:width$}  {:>6}  {:>6}  {:>7.2}%\n",
            s.name,
            s.total,
            s.exact,
            s.percent()
        ));
    }
    for s in scores {
        if let Some((instruction, got)) = &s.first_miss {
            out.push_str(&format!("\n{}: first miss\n  {instruction}\n  {got}\n", s.name));
        }
    }
    out
}

/// The table with the relation matches, the errors by kind and the parse times: one row per
/// score and an "all" row over the suite's tasks (every row but a paraphrase set's), then the
/// first misses.
pub fn timed_table(scores: &[Score], suite_rows: usize) -> String {
    let mut all = Score::new("all tasks");
    for s in &scores[..suite_rows.min(scores.len())] {
        all.add(s);
    }
    let mut rows: Vec<&Score> = scores.iter().collect();
    if suite_rows > 1 {
        rows.insert(suite_rows.min(scores.len()), &all);
    }
    let width = rows.iter().map(|s| s.name.len()).max().unwrap_or(4).max(4);
    let mut out = format!(
        "{:width$}  {:>5}  {:>6}  {:>9}  {:>8}  {:>8}  {:>8}  errors\n",
        "task", "n", "exact", "relations", "p50 ms", "p90 ms", "max ms"
    );
    for s in rows {
        let errors: Vec<String> = s.errors.iter().map(|(k, n)| format!("{k} {n}")).collect();
        out.push_str(&format!(
            "{:width$}  {:>5}  {:>6}  {:>9}  {:>8.3}  {:>8.3}  {:>8.3}  {}\n",
            s.name,
            s.total,
            s.exact,
            s.relations,
            s.quantile_ms(0.5),
            s.quantile_ms(0.9),
            s.quantile_ms(1.0),
            if errors.is_empty() { "-".to_string() } else { errors.join(", ") }
        ));
    }
    for s in scores {
        if let Some((instruction, got)) = &s.first_miss {
            out.push_str(&format!("\n{}: first miss\n  {instruction}\n  {got}\n", s.name));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::RulesParser;

    #[test]
    fn ground_truth_matches_the_rules_parser_on_a_few_episodes() {
        for task in Task::ALL {
            let s = score_task(&RulesParser, task, 5).unwrap();
            assert_eq!(s.exact, 5, "{task}: {:?}", s.first_miss);
        }
    }

    #[test]
    fn a_wrong_expectation_is_counted_as_a_miss() {
        let set = read_paraphrases(
            r#"{"instruction": "put the cube left of the ring", "parse": {"action": "put", "source": "cube", "target": [["ring", "right"]]}}"#,
        )
        .unwrap();
        let s = score_paraphrases(&RulesParser, "x", &set);
        assert_eq!((s.total, s.exact), (1, 0));
        assert!(table(&[s]).contains("first miss"));
        assert!(read_paraphrases("{").is_err());
    }

    #[test]
    fn the_timed_table_counts_relations_errors_and_times() {
        let set = read_paraphrases(concat!(
            r#"{"instruction": "put the cube left of the ring", "parse": {"action": "move", "source": "cube", "target": [["ring", "left"]]}}"#,
            "\n",
            r#"{"instruction": "kindly put the cube left of the ring", "parse": {"action": "put", "source": "cube", "target": [["ring", "left"]]}}"#,
        ))
        .unwrap();
        let s = score_paraphrases(&RulesParser, "x", &set);
        assert_eq!((s.total, s.exact, s.relations), (2, 0, 1));
        assert_eq!(s.errors.get("rules"), Some(&1));
        assert_eq!(s.elapsed_ms.len(), 2);
        assert!(s.quantile_ms(1.0) >= s.quantile_ms(0.5));
        let t = timed_table(&[s.clone(), s], 2);
        assert!(t.contains("all tasks      4       0          2"), "{t}");
        assert!(t.contains("rules 2"), "{t}");
    }
}
