//! Parser accuracy: exact match against the benchmark episodes' ground-truth parses and
//! against a hand-written paraphrase set, with the table `lingo parse --accuracy` prints.
//!
//! An episode stores the phrase naming the moved object (`target_phrase`) and, per relation,
//! the reference phrase as the instruction wrote it and the canonical predicate. A parse
//! matches when its source equals `target_phrase`, its relations equal the steps in order
//! (phrases compared lower-cased, as the parser lower-cases, so CLIPort's "letter R shape"
//! is "letter r shape"), and its action is the template's verb ("pack" for the packing tasks,
//! "put" otherwise).

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::{Parse, Parser, Relation};
use crate::bench::dataset::generate_split;
use crate::bench::episode::Episode;
use crate::bench::task::{Split, Task};

/// The parse an episode's ground truth says its instruction has.
pub fn expected(task: Task, ep: &Episode) -> Parse {
    let action = match task {
        Task::Packing(_) => "pack",
        _ => "put",
    };
    Parse {
        action: action.to_string(),
        source: ep.target_phrase.to_lowercase(),
        target: ep
            .parse
            .iter()
            .map(|s| Relation {
                reference: s.reference.to_lowercase(),
                predicate: s.predicate,
            })
            .collect(),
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
}

impl Score {
    /// Exact-match accuracy in percent (100 for an empty set, which has no misses).
    pub fn percent(&self) -> f64 {
        if self.total == 0 {
            100.0
        } else {
            100.0 * self.exact as f64 / self.total as f64
        }
    }

    fn record(&mut self, parser: &dyn Parser, instruction: &str, want: &Parse) {
        self.total += 1;
        let got = parser.parse(instruction);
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
    let mut score = Score {
        name: task.name().to_string(),
        total: 0,
        exact: 0,
        first_miss: None,
    };
    for ep in &episodes {
        score.record(parser, &ep.instruction, &expected(task, ep));
    }
    Ok(score)
}

/// Scores `parser` on every task's test split; `n` overrides the default split sizes.
pub fn score_suite(parser: &dyn Parser, n: Option<u32>) -> anyhow::Result<Vec<Score>> {
    Task::ALL
        .iter()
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
    let mut score = Score {
        name: name.to_string(),
        total: 0,
        exact: 0,
        first_miss: None,
    };
    for p in set {
        score.record(parser, &p.instruction, &p.parse);
    }
    score
}

/// The table: one row per score, then the first miss of every row that has one.
pub fn table(scores: &[Score]) -> String {
    let width = scores
        .iter()
        .map(|s| s.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    let mut out = format!(
        "{:width$}  {:>6}  {:>6}  {:>8}\n",
        "task", "n", "exact", "accuracy"
    );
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
            out.push_str(&format!(
                "\n{}: first miss\n  {instruction}\n  {got}\n",
                s.name
            ));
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
}
