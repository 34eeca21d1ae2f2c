//! Evaluation: runs a grounder over a task's episodes, scores each with the task's metric and
//! aggregates the success score, the binary success and the score per number of relations.

use std::fmt::Write as _;

use indicatif::ProgressBar;
use lingo_core::Predicate;
use rayon::prelude::*;
use serde::Serialize;

use super::check::{check_met, score_placement};
use super::episode::Episode;
use super::grounder::Grounder;
use super::task::{PaperScores, Task};

/// Scores of the episodes with one number of relations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DepthRow {
    /// Number of relations.
    pub relations: usize,
    /// Episodes with that many relations.
    pub episodes: usize,
    /// Success score, 0-100.
    pub score: f64,
    /// Binary success, 0-100.
    pub success: f64,
}

/// The checks of one predicate over a task's episodes: how many were met.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PredicateRow {
    /// The canonical predicate, as `Predicate`'s `Display` writes it ("left", "above-left").
    pub predicate: String,
    /// Checks of that predicate (one per relation of an episode).
    pub checks: usize,
    /// Checks not met (scored below 1), those of episodes the grounder refused included.
    pub failed: usize,
}

/// The paper's scores, as printed beside ours.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperRow {
    /// CLIPort.
    pub cliport: f32,
    /// ParaGon.
    pub paragon: f32,
    /// SREM.
    pub srem: f32,
    /// LINGO-Space.
    pub lingo_space: f32,
}

impl From<PaperScores> for PaperRow {
    fn from(p: PaperScores) -> Self {
        PaperRow {
            cliport: p.cliport,
            paragon: p.paragon,
            srem: p.srem,
            lingo_space: p.lingo_space,
        }
    }
}

/// The result of one task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskResult {
    /// Task name.
    pub task: String,
    /// Success score: mean episode score, 0-100.
    pub score: f64,
    /// Binary success: share of episodes with every relation satisfied, 0-100.
    pub success: f64,
    /// Number of episodes.
    pub episodes: usize,
    /// Episodes where the grounder returned an error (scored 0).
    pub failures: usize,
    /// Per number of relations (composite and comp-one-step only; empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub by_relations: Vec<DepthRow>,
    /// Checks and failed checks per predicate, in `Predicate::ALL` order (predicates the task
    /// never checks are left out).
    pub by_predicate: Vec<PredicateRow>,
    /// The paper's numbers for the task (docs/reference/lingo-space.md §10).
    pub paper: PaperRow,
}

/// Per episode: (depth, score, success, refused).
type Scored = (usize, f64, bool, bool);
/// Per episode: each check's predicate and whether it was met.
type Checks = Vec<(Predicate, bool)>;

/// One episode grounded and scored.
fn score_one(ep: &Episode, grounder: &dyn Grounder) -> (Scored, Checks) {
    let failed = |refused| {
        (
            (ep.depth(), 0.0, false, refused),
            ep.checks.iter().map(|c| (c.predicate, false)).collect(),
        )
    };
    match grounder.ground_moved(ep) {
        // Another object moved: every check fails (an identical one, of the target's label,
        // may serve when the instruction does not pick among them).
        Ok((_, Some(id))) if !may_move(ep, id) => failed(false),
        Ok((p, _)) => {
            let s = score_placement(ep, p);
            let met = ep.checks.iter().zip(&s.per_check);
            (
                (ep.depth(), f64::from(s.score), s.success, false),
                met.map(|(c, v)| (c.predicate, check_met(*v))).collect(),
            )
        }
        Err(_) => failed(true),
    }
}

/// Whether moving object `id` carries out the episode: its target, or an object with the
/// target's label when the instruction does not pick among them (the paper's rule: identical
/// objects cannot be told apart, so either may serve).
fn may_move(ep: &Episode, id: u32) -> bool {
    let label = |i: u32| ep.scene.object(i).map(|o| o.label.as_str());
    id == ep.target
        || ep.target_pick.is_none() && label(id).is_some() && label(id) == label(ep.target)
}

/// Grounds and scores every episode (in parallel), ticking `progress` once per episode.
pub fn evaluate(
    task: Task,
    episodes: &[Episode],
    grounder: &dyn Grounder,
    progress: &ProgressBar,
) -> TaskResult {
    let (scored, checks): (Vec<Scored>, Vec<Checks>) = episodes
        .par_iter()
        .map(|ep| {
            let r = score_one(ep, grounder);
            progress.inc(1);
            r
        })
        .unzip();
    let by_predicate = Predicate::ALL
        .iter()
        .map(|&p| {
            let of_p = checks.iter().flatten().filter(|(q, _)| *q == p);
            PredicateRow {
                predicate: p.to_string(),
                checks: of_p.clone().count(),
                failed: of_p.filter(|(_, met)| !met).count(),
            }
        })
        .filter(|r| r.checks > 0)
        .collect();
    let mean = |rows: &[&(usize, f64, bool, bool)]| -> (f64, f64) {
        let n = rows.len().max(1) as f64;
        let score = rows.iter().map(|r| r.1).sum::<f64>() / n * 100.0;
        let success = rows.iter().filter(|r| r.2).count() as f64 / n * 100.0;
        (score, success)
    };
    let all: Vec<&(usize, f64, bool, bool)> = scored.iter().collect();
    let (score, success) = mean(&all);
    let mut by_relations = Vec::new();
    if task.has_depths() {
        let max = scored.iter().map(|r| r.0).max().unwrap_or(0);
        for d in 1..=max {
            let rows: Vec<&(usize, f64, bool, bool)> = scored.iter().filter(|r| r.0 == d).collect();
            if !rows.is_empty() {
                let (s, b) = mean(&rows);
                by_relations.push(DepthRow {
                    relations: d,
                    episodes: rows.len(),
                    score: s,
                    success: b,
                });
            }
        }
    }
    TaskResult {
        task: task.name().to_string(),
        score,
        success,
        episodes: scored.len(),
        failures: scored.iter().filter(|r| r.3).count(),
        by_relations,
        by_predicate,
        paper: task.paper().into(),
    }
}

/// A paper score as the tables print it: "-" for a task the paper does not have.
fn paper_cell(v: f32) -> String {
    if v.is_nan() { "-".to_string() } else { format!("{v:.1}") }
}

/// The main table: ours beside the paper's (success score, 0-100).
pub fn table(grounder: &str, results: &[TaskResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<28} {:>5} {:>7} {:>7}  | paper: {:>7} {:>7} {:>7} {:>7}",
        "task", "n", "score", "success", "CLIPort", "ParaGon", "SREM", "LINGO"
    );
    let _ = writeln!(s, "{}", "-".repeat(94));
    for r in results {
        let fail =
            if r.failures > 0 { format!("  ({} failed)", r.failures) } else { String::new() };
        let p = &r.paper;
        let _ = writeln!(
            s,
            "{:<28} {:>5} {:>7.1} {:>7.1}  |        {:>7} {:>7} {:>7} {:>7}{fail}",
            r.task,
            r.episodes,
            r.score,
            r.success,
            paper_cell(p.cliport),
            paper_cell(p.paragon),
            paper_cell(p.srem),
            paper_cell(p.lingo_space)
        );
    }
    let _ = writeln!(
        s,
        "(grounder: {grounder}; score = mean satisfied/relations, success = all satisfied)"
    );
    s
}

/// Several grounders' results on the same tasks side by side: score (success) of each, and
/// the paper's LINGO-Space column.
pub fn comparison_table(runs: &[(&str, Vec<TaskResult>)]) -> String {
    let mut s = String::new();
    let _ = write!(s, "{:<30} {:>4}", "task", "n");
    for (name, _) in runs {
        let _ = write!(s, "  {:>15}", format!("{name} (success)"));
    }
    let _ = writeln!(s, "  | paper LINGO");
    let _ = writeln!(s, "{}", "-".repeat(36 + 17 * runs.len() + 14));
    let Some((_, first)) = runs.first() else {
        return s;
    };
    for (i, r) in first.iter().enumerate() {
        let _ = write!(s, "{:<30} {:>4}", r.task, r.episodes);
        for (_, results) in runs {
            match results.get(i).filter(|x| x.task == r.task) {
                Some(x) => {
                    let _ = write!(s, "  {:>15}", format!("{:.1} ({:.1})", x.score, x.success));
                }
                None => {
                    let _ = write!(s, "  {:>15}", "-");
                }
            }
        }
        let _ = writeln!(s, "  | {:>6}", paper_cell(r.paper.lingo_space));
    }
    let _ = writeln!(s, "(score = mean satisfied/relations, success = all satisfied)");
    s
}

/// The per-relation-count table of the tasks that have one (the paper's Fig. 5).
pub fn depth_table(results: &[TaskResult]) -> String {
    let mut s = String::new();
    for r in results.iter().filter(|r| !r.by_relations.is_empty()) {
        let _ = writeln!(s, "{}: score (success) by number of relations", r.task);
        for d in &r.by_relations {
            let _ = writeln!(
                s,
                "  {:>2} relations  n={:<4} {:>6.1} ({:>5.1})",
                d.relations, d.episodes, d.score, d.success
            );
        }
    }
    s
}

/// The checks per predicate of each task (`eval --by-predicate`): how many failed, and the share
/// met.
pub fn predicate_table(results: &[TaskResult]) -> String {
    let mut s = String::new();
    for r in results.iter().filter(|r| !r.by_predicate.is_empty()) {
        let _ = writeln!(s, "{}: checks by predicate", r.task);
        for p in &r.by_predicate {
            let met = (p.checks - p.failed) as f64 / p.checks as f64 * 100.0;
            let _ = writeln!(
                s,
                "  {:<12} checks={:<5} failed={:<4} met {:>5.1}%",
                p.predicate, p.checks, p.failed, met
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::generate_split;
    use crate::grounder::{GroundError, Oracle};
    use crate::task::Split;
    use lingo_core::Point;

    /// A grounder that always answers the workspace corner, or fails.
    struct Corner(bool);
    impl Grounder for Corner {
        fn name(&self) -> &str {
            "corner"
        }
        fn ground(&self, _: &Episode) -> Result<Point, GroundError> {
            if self.0 { Ok(Point::new(0.0, 0.0)) } else { Err(GroundError::NoReference) }
        }
    }

    #[test]
    fn oracle_scores_100_and_depths_are_split_out() {
        let eps = generate_split(Task::Composite, Split::Test, 12, None).unwrap();
        let r = evaluate(Task::Composite, &eps, &Oracle, &ProgressBar::hidden());
        assert_eq!((r.score, r.success, r.episodes, r.failures), (100.0, 100.0, 12, 0));
        assert_eq!(
            r.by_relations.iter().map(|d| (d.relations, d.episodes)).collect::<Vec<_>>(),
            (1..=6).map(|d| (d, 2)).collect::<Vec<_>>()
        );
        assert!(table("oracle", std::slice::from_ref(&r)).contains("composite"));
        assert!(depth_table(std::slice::from_ref(&r)).contains(" 6 relations"));
        let checks: usize = eps.iter().map(|e| e.checks.len()).sum();
        assert_eq!(r.by_predicate.iter().map(|p| p.checks).sum::<usize>(), checks);
        assert!(r.by_predicate.iter().all(|p| p.failed == 0 && p.checks > 0));
        assert!(predicate_table(std::slice::from_ref(&r)).contains("failed=0"));
        let both = comparison_table(&[("oracle", vec![r.clone()]), ("again", vec![r])]);
        assert!(both.contains("oracle (success)") && both.contains("again (success)"));
        assert!(both.contains("100.0 (100.0)    100.0 (100.0)  |   79.1"), "{both}");
    }

    #[test]
    fn errors_score_zero_and_are_counted() {
        let eps = generate_split(Task::ParagonSimple, Split::Test, 5, None).unwrap();
        let r = evaluate(Task::ParagonSimple, &eps, &Corner(false), &ProgressBar::hidden());
        assert_eq!((r.score, r.failures), (0.0, 5));
        assert!(r.by_relations.is_empty());
        // A refusal fails every check of its episode.
        let checks: usize = eps.iter().map(|e| e.checks.len()).sum();
        assert_eq!(r.by_predicate.iter().map(|p| p.failed).sum::<usize>(), checks);
        let r = evaluate(Task::ParagonSimple, &eps, &Corner(true), &ProgressBar::hidden());
        assert_eq!(r.failures, 0);
        assert!(r.score < 100.0);
        // The corner fails some checks, exactly the ones its placement scores below 1.
        let failed: usize = r.by_predicate.iter().map(|p| p.failed).sum();
        let corner = Point::new(0.0, 0.0);
        let unmet: usize = eps
            .iter()
            .map(|e| {
                score_placement(e, corner).per_check.iter().filter(|v| !check_met(**v)).count()
            })
            .sum();
        assert!(failed > 0);
        assert_eq!(failed, unmet);
    }
}
