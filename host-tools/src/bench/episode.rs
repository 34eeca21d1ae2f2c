//! One benchmark episode as stored in a dataset file (one JSON object per line), and the
//! relation vocabulary the episodes use.

use serde::{Deserialize, Serialize};

use crate::scene_file::SceneFile;

/// A canonical relation predicate (the names of lingo-core's checkers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Relation {
    /// Smaller x.
    Left,
    /// Larger x.
    Right,
    /// Larger y ("behind").
    Above,
    /// Smaller y ("in front of").
    Below,
    /// Above and left.
    AboveLeft,
    /// Above and right.
    AboveRight,
    /// Below and left.
    BelowLeft,
    /// Below and right.
    BelowRight,
    /// Inside a container.
    In,
    /// At the centre of the reference.
    Center,
    /// Near the reference.
    Close,
    /// Far from the reference.
    Far,
}

impl Relation {
    /// Every relation, in the order of the canonical list.
    pub const ALL: [Relation; 12] = [
        Relation::Left,
        Relation::Right,
        Relation::Above,
        Relation::Below,
        Relation::AboveLeft,
        Relation::AboveRight,
        Relation::BelowLeft,
        Relation::BelowRight,
        Relation::In,
        Relation::Center,
        Relation::Close,
        Relation::Far,
    ];

    /// The four directions of the SREM tasks.
    pub const FOUR: [Relation; 4] = [
        Relation::Left,
        Relation::Right,
        Relation::Above,
        Relation::Below,
    ];

    /// The eight directions (four sides and four diagonals).
    pub const EIGHT: [Relation; 8] = [
        Relation::Left,
        Relation::Right,
        Relation::Above,
        Relation::Below,
        Relation::AboveLeft,
        Relation::AboveRight,
        Relation::BelowLeft,
        Relation::BelowRight,
    ];

    /// The canonical name, e.g. `"above-left"`.
    pub fn name(self) -> &'static str {
        match self {
            Relation::Left => "left",
            Relation::Right => "right",
            Relation::Above => "above",
            Relation::Below => "below",
            Relation::AboveLeft => "above-left",
            Relation::AboveRight => "above-right",
            Relation::BelowLeft => "below-left",
            Relation::BelowRight => "below-right",
            Relation::In => "in",
            Relation::Center => "center",
            Relation::Close => "close",
            Relation::Far => "far",
        }
    }

    /// The relation with this canonical name.
    pub fn from_name(name: &str) -> Option<Relation> {
        Relation::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The unit direction `(dx, dy)` per axis of a directional relation (scene frame: above =
    /// +y), or `None` for in, center, close and far.
    pub fn direction(self) -> Option<(f32, f32)> {
        Some(match self {
            Relation::Left => (-1.0, 0.0),
            Relation::Right => (1.0, 0.0),
            Relation::Above => (0.0, 1.0),
            Relation::Below => (0.0, -1.0),
            Relation::AboveLeft => (-1.0, 1.0),
            Relation::AboveRight => (1.0, 1.0),
            Relation::BelowLeft => (-1.0, -1.0),
            Relation::BelowRight => (1.0, -1.0),
            Relation::In | Relation::Center | Relation::Close | Relation::Far => return None,
        })
    }

    /// True when the placed object may overlap the reference (it goes in or on it).
    pub fn enters_reference(self) -> bool {
        matches!(self, Relation::In | Relation::Center)
    }
}

/// Which test decides whether a relation holds (REFERENCE.md 8).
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

/// One step of the ground-truth parse, in instruction order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParseStep {
    /// The reference phrase as it appears in the instruction (synonyms included).
    pub reference: String,
    /// The id of the object the phrase refers to (the one the goal was built from).
    pub reference_id: u32,
    /// The canonical predicate.
    pub predicate: Relation,
}

/// One checked relation: it holds when it holds for any of `references` (more than one only
/// where the task counts every semantically identical object, see docs/benchmark.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The canonical predicate.
    pub predicate: Relation,
    /// The reference ids.
    pub references: Vec<u32>,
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
}

impl Episode {
    /// Number of relations in the instruction (the x axis of the paper's Fig. 5).
    pub fn depth(&self) -> usize {
        self.checks.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_serialise_canonically() {
        for r in Relation::ALL {
            assert_eq!(Relation::from_name(r.name()), Some(r));
            assert_eq!(
                serde_json::to_string(&r).unwrap(),
                format!("\"{}\"", r.name())
            );
        }
        assert_eq!(Relation::from_name("behind"), None);
        assert_eq!(
            serde_json::to_string(&Metric::Packing).unwrap(),
            "\"packing\""
        );
    }

    #[test]
    fn directions_cover_exactly_the_eight() {
        let with: Vec<Relation> = Relation::ALL
            .into_iter()
            .filter(|r| r.direction().is_some())
            .collect();
        assert_eq!(with, Relation::EIGHT.to_vec());
    }
}
