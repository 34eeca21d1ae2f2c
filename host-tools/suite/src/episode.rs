//! One benchmark episode as stored in a dataset file (one JSON object per line), and the
//! predicate groups the tasks draw from (the predicates are lingo-core's).

use lingo_core::Predicate;
pub use lingo_core::Side;
use serde::{Deserialize, Serialize};

use crate::scene_file::SceneFile;

/// The four directions of the SREM tasks.
pub const FOUR: [Predicate; 4] =
    [Predicate::Left, Predicate::Right, Predicate::Above, Predicate::Below];

/// The eight directions (four sides and four diagonals).
pub const EIGHT: [Predicate; 8] = [
    Predicate::Left,
    Predicate::Right,
    Predicate::Above,
    Predicate::Below,
    Predicate::AboveLeft,
    Predicate::AboveRight,
    Predicate::BelowLeft,
    Predicate::BelowRight,
];

/// Which test decides whether a relation holds (docs/reference/lingo-space.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// SREM's box test: the placed object's whole footprint against the reference box; score
    /// = satisfied / relations.
    Box,
    /// lingo's point checkers: the placed centre against the reference box (close and far by
    /// centre distance); score = satisfied / relations.
    Point,
    /// CLIPort packing: score = fraction of the placed footprint inside the container.
    Packing,
    /// ParaGon: direction vectors from the reference centre; an episode scores 1 only when
    /// every relation holds.
    Paragon,
}

/// A stated distance and a pick: the parser's types (lingo-parse), the one schema of parses
/// and of gold parses.
pub use lingo_parse::{Distance, Pick};

/// One step of the ground-truth parse, in instruction order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParseStep {
    /// The reference phrase as it appears in the instruction (synonyms included).
    pub reference: String,
    /// The id of the object the phrase refers to (the one the goal was built from).
    pub reference_id: u32,
    /// The canonical predicate (`Between`: two steps in a row, A's and B's).
    pub predicate: Predicate,
    /// The distance the instruction states, if it does (the language family).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance: Option<Distance>,
    /// How the instruction picks the reference among objects of its name, if it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pick: Option<Pick>,
}

impl ParseStep {
    /// A step with no distance and no pick.
    pub fn new(reference: String, reference_id: u32, predicate: Predicate) -> Self {
        ParseStep { reference, reference_id, predicate, distance: None, pick: None }
    }
}

/// One checked relation: it holds when it holds for any of `references` (more than one only
/// where the task counts every semantically identical object, see docs/guides/benchmark.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The canonical predicate.
    pub predicate: Predicate,
    /// The reference ids.
    pub references: Vec<u32>,
    /// For `Between`: the second reference's ids (the check holds between a reference and
    /// one of these).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub and: Vec<u32>,
    /// A stated distance the placement must keep (within lingo-core's `DISTANCE_TOLERANCE`,
    /// on the relation's side).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance: Option<Distance>,
}

impl Check {
    /// A check of one predicate against `references`, nothing more.
    pub fn new(predicate: Predicate, references: Vec<u32>) -> Self {
        Check { predicate, references, and: Vec::new(), distance: None }
    }
}

/// One episode: the scene, the instruction, what is moved, the gold parse, the goal used to
/// build the episode and what is checked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Task name, e.g. `"left-seen-colors"`.
    pub task: String,
    /// `"train"`, `"val"` or `"test"`.
    pub split: String,
    /// Position in the split.
    pub index: u32,
    /// The episode's own seed.
    pub seed: u64,
    /// The scene, in the scene-file format.
    pub scene: SceneFile,
    /// The instruction.
    pub instruction: String,
    /// The id of the object to move.
    pub target: u32,
    /// The phrase naming the object to move, as in the instruction.
    pub target_phrase: String,
    /// The ground-truth parse.
    pub parse: Vec<ParseStep>,
    /// The goal the episode was built from (scene frame, metres).
    pub goal: [f32; 2],
    /// How the checks are scored.
    pub metric: Metric,
    /// The checked relations.
    pub checks: Vec<Check>,
    /// How the instruction picks the moved object among objects of its name, if it does (the
    /// language family): a grounder that moves another object fails the episode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_pick: Option<Pick>,
    /// The instruction's action as a parser should read it, when it is not the task's usual
    /// "put" (the language family's verbs: "place", "should go", ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action: Option<String>,
}

impl Episode {
    /// Number of relations in the instruction (the x axis of the paper's Fig. 5).
    pub fn depth(&self) -> usize {
        self.checks.len()
    }

    /// The checks the gold parse needs: one per relation, "between A and B" (two parse steps
    /// in a row, both `Between`) one; `None` when a "between" step has no partner.
    pub fn relations_of_parse(&self) -> Option<usize> {
        let between = self.parse.iter().filter(|s| s.predicate == Predicate::Between).count();
        (between % 2 == 0).then(|| self.parse.len() - between / 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicates_serialise_canonically() {
        for p in Predicate::ALL {
            assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{}\"", p.name()));
        }
        assert_eq!(serde_json::to_string(&Metric::Packing).unwrap(), "\"packing\"");
    }

    #[test]
    fn groups_are_the_directional_predicates() {
        let dirs: Vec<Predicate> =
            Predicate::ALL.into_iter().filter(|p| p.is_directional()).collect();
        assert_eq!(dirs, EIGHT.to_vec());
        assert!(FOUR.iter().all(|p| EIGHT.contains(p)));
    }
}
