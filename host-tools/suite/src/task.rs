//! The paper's 20 tasks and lingo's language family: names, families, default split sizes and
//! the paper's scores.

use std::fmt;

use lingo_core::Predicate;

use super::episode::Metric;

/// Which colour list a task draws from on a split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colors {
    /// The train colours on every split.
    Seen,
    /// Train colours on the train split, eval colours on val and test.
    Unseen,
}

/// The packing variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packing {
    /// packing-seen-google.
    SeenGoogle,
    /// packing-unseen-google.
    UnseenGoogle,
    /// packing-unseen-shapes.
    UnseenShapes,
}

/// A task of the language family (beyond the paper: what people say to robots; docs/guides/
/// benchmark.md, "The language family").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Language {
    /// "10 cm left of", "0.1 m behind", "ten centimetres from": a stated gap, on the stated
    /// side or as a ring.
    Distances,
    /// "between the A and the B", "halfway between", "in the middle of", alone or with another
    /// relation.
    Between,
    /// Word orders outside the verb-first template: relation first, the object as subject,
    /// purpose clauses, "pick up X and put it", pronouns, possessive sides.
    WordOrders,
    /// A source or reference picked among same-named objects by order, side, nearness, size or
    /// a relation.
    Referring,
}

/// A task of the suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// CLIPort packing.
    Packing(Packing),
    /// SREM single direction: left, right, behind (above) or front (below).
    Srem(Predicate, Colors),
    /// LINGO close or far.
    Distance(Predicate, Colors),
    /// ParaGon simple (one of nine relations).
    ParagonSimple,
    /// ParaGon compositional (two relations).
    ParagonCompositional,
    /// SREM comp-one-step (2-4 directions, different references).
    CompOneStep(Colors),
    /// LINGO composite (1-6 of ten relations, synonyms at test).
    Composite,
    /// lingo's language family (not in the paper).
    Language(Language),
}

/// A dataset split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    /// Training episodes (seeds 0, 2, 4, ...).
    Train,
    /// Validation episodes (seeds 1, 3, 5, ...).
    Val,
    /// Test episodes (seeds 10001, 10002, ...).
    Test,
}

impl Split {
    /// The split's name.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }

    /// The split with this name.
    pub fn from_name(s: &str) -> Option<Split> {
        [Split::Train, Split::Val, Split::Test].into_iter().find(|x| x.name() == s)
    }

    /// The seed of episode `index` when the split starts at `base` (docs/reference/lingo-space.md §9: train even
    /// from 0, val odd from 1, test from 10001). Each episode has its own seed, so `--n` only
    /// changes how many there are.
    pub fn seed(self, base: Option<u64>, index: u32) -> u64 {
        let (default, step) = match self {
            Split::Train => (0, 2),
            Split::Val => (1, 2),
            Split::Test => (10001, 1),
        };
        base.unwrap_or(default).wrapping_add(step * u64::from(index))
    }
}

/// The paper's success scores (docs/reference/lingo-space.md §10) for one task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperScores {
    /// CLIPort.
    pub cliport: f32,
    /// ParaGon.
    pub paragon: f32,
    /// SREM.
    pub srem: f32,
    /// LINGO-Space.
    pub lingo_space: f32,
}

const fn paper(cliport: f32, paragon: f32, srem: f32, lingo_space: f32) -> PaperScores {
    PaperScores { cliport, paragon, srem, lingo_space }
}

impl Task {
    /// All 20 tasks, in the order of the paper's tables.
    pub const ALL: [Task; 20] = [
        Task::Packing(Packing::SeenGoogle),
        Task::Packing(Packing::UnseenGoogle),
        Task::Packing(Packing::UnseenShapes),
        Task::Srem(Predicate::Left, Colors::Seen),
        Task::Srem(Predicate::Left, Colors::Unseen),
        Task::Srem(Predicate::Right, Colors::Seen),
        Task::Srem(Predicate::Right, Colors::Unseen),
        Task::Srem(Predicate::Above, Colors::Seen),
        Task::Srem(Predicate::Above, Colors::Unseen),
        Task::Srem(Predicate::Below, Colors::Seen),
        Task::Srem(Predicate::Below, Colors::Unseen),
        Task::ParagonSimple,
        Task::Distance(Predicate::Close, Colors::Seen),
        Task::Distance(Predicate::Close, Colors::Unseen),
        Task::Distance(Predicate::Far, Colors::Seen),
        Task::Distance(Predicate::Far, Colors::Unseen),
        Task::ParagonCompositional,
        Task::CompOneStep(Colors::Seen),
        Task::CompOneStep(Colors::Unseen),
        Task::Composite,
    ];

    /// The four tasks of the language family.
    pub const LANGUAGE: [Task; 4] = [
        Task::Language(Language::Distances),
        Task::Language(Language::Between),
        Task::Language(Language::WordOrders),
        Task::Language(Language::Referring),
    ];

    /// Whether the paper has the task (the 20 of [`Task::ALL`]).
    pub fn in_paper(self) -> bool {
        !matches!(self, Task::Language(_))
    }

    /// The task's name as used on the command line and in dataset files.
    pub fn name(self) -> &'static str {
        use Colors::{Seen, Unseen};
        match self {
            Task::Packing(Packing::SeenGoogle) => "packing-seen-google",
            Task::Packing(Packing::UnseenGoogle) => "packing-unseen-google",
            Task::Packing(Packing::UnseenShapes) => "packing-unseen-shapes",
            Task::Srem(Predicate::Left, Seen) => "left-seen-colors",
            Task::Srem(Predicate::Left, Unseen) => "left-unseen-colors",
            Task::Srem(Predicate::Right, Seen) => "right-seen-colors",
            Task::Srem(Predicate::Right, Unseen) => "right-unseen-colors",
            Task::Srem(Predicate::Above, Seen) => "behind-seen-colors",
            Task::Srem(Predicate::Above, Unseen) => "behind-unseen-colors",
            Task::Srem(_, Seen) => "front-seen-colors",
            Task::Srem(_, Unseen) => "front-unseen-colors",
            Task::Distance(Predicate::Close, Seen) => "close-seen-colors",
            Task::Distance(Predicate::Close, Unseen) => "close-unseen-colors",
            Task::Distance(_, Seen) => "far-seen-colors",
            Task::Distance(_, Unseen) => "far-unseen-colors",
            Task::ParagonSimple => "paragon-simple",
            Task::ParagonCompositional => "paragon-compositional",
            Task::CompOneStep(Seen) => "comp-one-step-seen-colors",
            Task::CompOneStep(Unseen) => "comp-one-step-unseen-colors",
            Task::Composite => "composite",
            Task::Language(Language::Distances) => "language-distances",
            Task::Language(Language::Between) => "language-between",
            Task::Language(Language::WordOrders) => "language-word-orders",
            Task::Language(Language::Referring) => "language-referring",
        }
    }

    /// The task with this name.
    pub fn from_name(name: &str) -> Option<Task> {
        Task::ALL.into_iter().chain(Task::LANGUAGE).find(|t| t.name() == name)
    }

    /// The error for an unknown task name: it lists the known ones.
    pub fn unknown(name: &str) -> UnknownTask {
        UnknownTask { name: name.to_string() }
    }

    /// The metric the task is scored with.
    pub fn metric(self) -> Metric {
        match self {
            Task::Packing(_) => Metric::Packing,
            Task::Srem(..) | Task::CompOneStep(_) => Metric::Box,
            Task::Distance(..) | Task::Composite | Task::Language(_) => Metric::Point,
            Task::ParagonSimple | Task::ParagonCompositional => Metric::Paragon,
        }
    }

    /// The default number of episodes of a split (docs/reference/lingo-space.md §9; validation sizes are ours).
    pub fn default_n(self, split: Split) -> u32 {
        let (train, val, test) = match self {
            Task::Packing(_) | Task::Srem(..) | Task::Distance(..) => (100, 50, 200),
            Task::ParagonSimple | Task::ParagonCompositional => (400, 100, 200),
            Task::CompOneStep(_) | Task::Composite => (200, 60, 300),
            Task::Language(_) => (0, 50, 200),
        };
        match split {
            Split::Train => train,
            Split::Val => val,
            Split::Test => test,
        }
    }

    /// Whether the paper reports the score per number of relations (Fig. 5) for this task.
    pub fn has_depths(self) -> bool {
        matches!(self, Task::CompOneStep(_) | Task::Composite)
    }

    /// The paper's success scores (docs/reference/lingo-space.md §10); NaN for the language
    /// family, which the paper does not have.
    pub fn paper(self) -> PaperScores {
        use Colors::{Seen, Unseen};
        match self {
            Task::Packing(Packing::SeenGoogle) => paper(98.0, 98.1, 98.7, 99.2),
            Task::Packing(Packing::UnseenGoogle) => paper(97.7, 98.0, 97.3, 98.0),
            Task::Packing(Packing::UnseenShapes) => paper(95.5, 99.5, 100.0, 100.0),
            Task::Srem(Predicate::Left, Seen) => paper(88.0, 75.5, 93.0, 99.5),
            Task::Srem(Predicate::Left, Unseen) => paper(86.5, 61.5, 94.5, 97.5),
            Task::Srem(Predicate::Right, Seen) => paper(90.5, 87.5, 82.0, 99.5),
            Task::Srem(Predicate::Right, Unseen) => paper(98.5, 86.0, 81.5, 100.0),
            Task::Srem(Predicate::Above, Seen) => paper(99.5, 99.0, 99.0, 98.5),
            Task::Srem(Predicate::Above, Unseen) => paper(96.0, 97.5, 98.0, 98.5),
            Task::Srem(_, Seen) => paper(98.5, 99.0, 99.0, 100.0),
            Task::Srem(_, Unseen) => paper(99.0, 96.5, 100.0, 100.0),
            Task::ParagonSimple => paper(38.5, 41.5, 42.5, 80.0),
            Task::Distance(Predicate::Close, Seen) => paper(38.5, 38.5, 91.0, 86.0),
            Task::Distance(Predicate::Close, Unseen) => paper(18.5, 41.5, 90.5, 81.0),
            Task::Distance(_, Seen) => paper(59.5, 31.5, 45.0, 95.5),
            Task::Distance(_, Unseen) => paper(60.0, 42.0, 44.5, 95.0),
            Task::ParagonCompositional => paper(26.0, 28.5, 1.5, 90.5),
            Task::CompOneStep(Seen) => paper(87.5, 76.4, 93.4, 97.5),
            Task::CompOneStep(Unseen) => paper(84.8, 77.3, 92.1, 96.5),
            Task::Composite => paper(54.4, 56.0, 42.2, 79.1),
            Task::Language(_) => paper(f32::NAN, f32::NAN, f32::NAN, f32::NAN),
        }
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A task name that is not one of the 20 ([`Task::unknown`]); its message lists the known ones.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct UnknownTask {
    /// The name given.
    pub name: String,
}

impl fmt::Display for UnknownTask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let known: Vec<&str> = Task::ALL.iter().chain(&Task::LANGUAGE).map(|t| t.name()).collect();
        write!(f, "unknown task '{}'; known tasks: {}", self.name, known.join(", "))
    }
}

impl std::error::Error for UnknownTask {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_distinct_names_that_round_trip() {
        let mut names: Vec<&str> = Task::ALL.iter().map(|t| t.name()).collect();
        for t in Task::ALL {
            assert_eq!(Task::from_name(t.name()), Some(t));
        }
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 20);
        for t in Task::LANGUAGE {
            assert_eq!(Task::from_name(t.name()), Some(t));
            assert!(!t.in_paper() && !names.contains(&t.name()));
        }
    }

    #[test]
    fn unknown_task_lists_the_known_ones() {
        let e = Task::unknown("lefty").to_string();
        assert!(e.starts_with("unknown task 'lefty'; known tasks: packing-seen-google, "), "{e}");
        assert!(e.ends_with("composite, language-distances, language-between, language-word-orders, language-referring"), "{e}");
    }

    #[test]
    fn seeds_follow_the_split_rules() {
        assert_eq!((0..3).map(|i| Split::Train.seed(None, i)).collect::<Vec<_>>(), [0, 2, 4]);
        assert_eq!((0..3).map(|i| Split::Val.seed(None, i)).collect::<Vec<_>>(), [1, 3, 5]);
        assert_eq!(
            (0..3).map(|i| Split::Test.seed(None, i)).collect::<Vec<_>>(),
            [10001, 10002, 10003]
        );
        assert_eq!(Split::Train.seed(Some(100), 1), 102);
    }
}
