//! Why grounding or loading failed: [`PipelineError`] (bad input told from a failure of the
//! machinery, [`PipelineError::is_bad_input`]) and [`LoadError`], each with one specific message.

use lingo_core::{Aabb, Predicate, Vector};
use lingo_encoders::EncodeError;

use super::language::PickError;
use super::resolution::{self, GridReport};
use super::resolve::NoMatch;
use crate::RuntimeError;

/// Why an instruction could not be grounded. [`PipelineError::is_bad_input`] tells the
/// caller's input from a failure of the machinery.
#[derive(Debug)]
#[non_exhaustive]
pub enum PipelineError {
    /// The scene has no objects.
    NoObjects,
    /// Two objects share an id.
    DuplicateId(u32),
    /// An object has neither a feature nor a label.
    NoFeature {
        /// The object's id.
        id: u32,
    },
    /// An object's feature has the wrong length.
    FeatureLength {
        /// The object's id.
        id: u32,
        /// The model's encoder dimension.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A relation's embedding has the wrong length.
    EmbeddingLength {
        /// The relation's index.
        relation: usize,
        /// The model's encoder dimension.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// No relation to ground.
    NoRelations,
    /// More relations than lingo-core combines.
    TooManyRelations {
        /// How many were given.
        found: usize,
        /// `lingo_core::MAX_STEPS`.
        max: usize,
    },
    /// A text (label or phrase) that encodes to nothing (empty, whitespace or control
    /// characters only).
    EmptyText {
        /// Which text: "the label of object 3", "the reference of relation 1", ...
        what: String,
    },
    /// The moved object's id is not in the scene.
    UnknownMoved(u32),
    /// The moved object's label matches no object.
    MovedNoMatch(NoMatch),
    /// The moved object is named by label but no object of the scene has a label.
    NoLabels,
    /// The moved object's label matches several objects equally well.
    AmbiguousMoved {
        /// The phrase.
        phrase: String,
        /// The ids of the equally good objects.
        ids: Vec<u32>,
    },
    /// The workspace or a footprint is unusable (lingo-core's message).
    Geometry(String),
    /// The workspace is more than [`resolution::MAX_WORKSPACE_RANGES`] times the range the
    /// model's frame supports on an axis (a likely unit mistake).
    WorkspaceOutOfRange {
        /// The workspace given.
        workspace: Aabb,
        /// The supported range's width and depth, metres.
        range: [f32; 2],
    },
    /// A workspace outside the sizes lingo grounds at any scale ([`resolution::MIN_TABLES`] to
    /// [`resolution::MAX_TABLES`] of the 1.0 m x 0.5 m table): zero, a few millimetres, or
    /// kilometres (a likely unit mistake).
    WorkspaceScale {
        /// The workspace given.
        workspace: Aabb,
    },
    /// The objects spread wider than the model's range on an axis where the workspace does too.
    ObjectsOutOfRange {
        /// The objects' extent (the union of their boxes), scene frame.
        extent: Aabb,
        /// The supported range's width and depth, metres.
        range: [f32; 2],
    },
    /// A cell size that is not a positive finite number of metres.
    BadCellSize(f32),
    /// The grid's cells would be wider than the smallest object.
    CellsTooCoarse {
        /// The workspace given.
        workspace: Aabb,
        /// The grid that was chosen, with the smallest object.
        report: GridReport,
    },
    /// The combined density is zero on every allowed cell of the workspace.
    ZeroDensity {
        /// The workspace given.
        workspace: Aabb,
        /// The grid searched.
        report: GridReport,
    },
    /// The footprint fits nowhere: every cell overlaps an obstacle or the workspace edge.
    NoFreeCell {
        /// The footprint, metres.
        footprint: Vector,
    },
    /// "between" without its second relation right after it (two in a row, A's and B's).
    BetweenPairs {
        /// The relation that has no partner.
        relation: usize,
    },
    /// A stated distance that is not a positive, finite number of metres.
    BadDistance {
        /// The relation.
        relation: usize,
        /// The distance given.
        metres: f32,
        /// A ring rather than a side.
        ring: bool,
    },
    /// A stated distance on a relation with no side (only the eight directions and rings take
    /// one: "10 cm left of", "10 cm from").
    DistanceNoSide {
        /// The relation.
        relation: usize,
        /// Its predicate.
        predicate: Predicate,
    },
    /// A phrase a pick needs matches no object.
    PickNoMatch(NoMatch),
    /// A detection score outside 0 to 1, or NaN (rule 1).
    BadScore {
        /// The object.
        id: u32,
        /// Its score.
        score: f32,
    },
    /// A text reference names no object of the scene but the moved one (rule 3, absent means
    /// no).
    ReferenceNoMatch(NoMatch),
    /// A pick chose nothing among the objects its phrase names.
    Pick {
        /// The phrase.
        phrase: String,
        /// The pick, in words.
        pick: String,
        /// How many objects the phrase names.
        candidates: usize,
        /// Why nothing was chosen.
        error: PickError,
    },
    /// A stated distance names a point beside its reference that is off the workspace.
    DistanceOffTable {
        /// The reference phrase.
        reference: String,
        /// The relation.
        predicate: Predicate,
        /// The distance, metres.
        metres: f32,
        /// A ring ("from") rather than a side.
        ring: bool,
    },
    /// "between A and B" with no room for the footprint between the two, or one object twice.
    NoGap {
        /// A's phrase.
        first: String,
        /// B's phrase.
        second: String,
        /// Both phrases named the same object.
        same: bool,
    },
    /// The text encoder failed.
    Encoder(EncodeError),
    /// The estimator or the goal search failed.
    Runtime(RuntimeError),
}

impl PipelineError {
    /// True when the caller's input is at fault (exit status 2, an error reply naming the
    /// input); false for a failure of the encoder, the estimator or the search.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, PipelineError::Encoder(_) | PipelineError::Runtime(_))
    }
}

impl std::fmt::Display for PipelineError {
    /// Long because it is one match with an arm per variant, each the variant's own message;
    /// split, the messages would be read in two places for no gain.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PipelineError::NoObjects => f.write_str("the scene has no objects to refer to"),
            PipelineError::DuplicateId(id) => write!(f, "two objects have the id {id}"),
            PipelineError::NoFeature { id } => {
                write!(f, "object {id} has neither a feature nor a label")
            }
            PipelineError::FeatureLength { id, expected, found } => {
                write!(
                    f,
                    "object {id}: feature has {found} values but the model's encoder gives {expected}"
                )
            }
            PipelineError::EmbeddingLength { relation, expected, found } => write!(
                f,
                "relation {relation}: embedding has {found} values but the model's encoder gives {expected}"
            ),
            PipelineError::NoRelations => f.write_str("the instruction has no relation to ground"),
            PipelineError::TooManyRelations { found, max } => {
                write!(f, "the instruction has {found} relations; at most {max} are combined")
            }
            PipelineError::EmptyText { what } => {
                write!(f, "{what} has no words (empty, whitespace or control characters only)")
            }
            PipelineError::UnknownMoved(id) => write!(f, "the scene has no object {id} to move"),
            PipelineError::MovedNoMatch(e) => e.fmt(f),
            PipelineError::NoLabels => f.write_str(
                "the object to move is named by label, but the scene's objects have no labels",
            ),
            PipelineError::AmbiguousMoved { phrase, ids } => {
                write!(
                    f,
                    "the object to move {phrase:?} matches {} objects equally well (ids {ids:?})",
                    ids.len()
                )
            }
            PipelineError::Geometry(m) => f.write_str(m),
            PipelineError::WorkspaceOutOfRange { workspace, range: [rx, ry] } => {
                let (size, k, b) = (
                    workspace.size(),
                    resolution::MAX_WORKSPACE_RANGES,
                    resolution::show_box(workspace),
                );
                write!(
                    f,
                    "the workspace {b} is {} x {} m, larger than the {} x {} m allowed ({k} times the {rx} x {ry} m \
                     the model supports, its lingo.frame.range): is it in metres?",
                    size.x,
                    size.y,
                    k * rx,
                    k * ry
                )
            }
            PipelineError::WorkspaceScale { workspace } => {
                let (size, b) = (workspace.size(), resolution::show_box(workspace));
                write!(
                    f,
                    "the workspace {b} is {} x {} m: lingo grounds workspaces from {} to {} times the \
                     1.0 m x 0.5 m table ({} m to {} m across), scaled onto it; is it in metres?",
                    size.x,
                    size.y,
                    resolution::MIN_TABLES,
                    resolution::MAX_TABLES,
                    resolution::MIN_TABLES,
                    resolution::MAX_TABLES
                )
            }
            PipelineError::ObjectsOutOfRange { extent, range: [rx, ry] } => {
                let (size, b) = (extent.size(), resolution::show_box(extent));
                write!(
                    f,
                    "the objects span {b}, {} x {} m, more than the {rx} x {ry} m the model supports (its \
                     lingo.frame.range) on an axis where the workspace is wider than that: the network cannot \
                     see them all at once; ground on a part of the table",
                    size.x, size.y
                )
            }
            PipelineError::BadCellSize(c) => {
                write!(f, "cell size {c} is not a positive, finite number of metres")
            }
            PipelineError::CellsTooCoarse { workspace, report: r } => write!(
                f,
                "the grid over the workspace {} has cells of {:.4} x {:.4} m ({} x {}), wider than the \
                 smallest object (#{}, {:.4} m): ask for more cells or a smaller cell size",
                resolution::show_box(workspace),
                r.cell_size[0],
                r.cell_size[1],
                r.cells.0,
                r.cells.1,
                r.smallest_id,
                r.smallest_object
            ),
            PipelineError::ZeroDensity { workspace, report: r } => write!(
                f,
                "the relations give zero density on every allowed cell of the workspace {} ({} x {} cells \
                 of {:.4} x {:.4} m): the objects' distributions do not reach any cell centre",
                resolution::show_box(workspace),
                r.cells.0,
                r.cells.1,
                r.cell_size[0],
                r.cell_size[1]
            ),
            PipelineError::NoFreeCell { footprint } => write!(
                f,
                "there is no free place on the table for a {:.3} x {:.3} m footprint: every grid cell \
                 overlaps another object or the workspace edge",
                footprint.x, footprint.y
            ),
            PipelineError::BetweenPairs { relation } => write!(
                f,
                "relation {relation} is \"between\" without its second reference right after it"
            ),
            PipelineError::BadDistance { relation, metres, ring } => write!(
                f,
                "relation {relation}: the {} distance {metres} m is not a positive, finite length",
                if *ring { "ring" } else { "side" }
            ),
            PipelineError::DistanceNoSide { relation, predicate } => write!(
                f,
                "relation {relation}: a distance needs a side (left, behind, ...) or \"from\", \
                 not {predicate:?}"
            ),
            PipelineError::PickNoMatch(e) | PipelineError::ReferenceNoMatch(e) => e.fmt(f),
            PipelineError::BadScore { id, score } => {
                write!(f, "object {id}: detection score {score} is not in 0 to 1")
            }
            PipelineError::Pick { phrase, pick, candidates, error } => match error {
                PickError::TooFew { n, count } => write!(
                    f,
                    "the {phrase:?} {pick}: the scene has {count} object(s) named {phrase:?}, \
                     not {n}"
                ),
                PickError::NoneInRelation => {
                    write!(f, "no {phrase:?} is {pick} ({candidates} object(s) named {phrase:?})")
                }
                PickError::NothingToCompare => write!(
                    f,
                    "the {phrase:?} {pick}: {candidates} object(s) named {phrase:?}, nothing to \
                     compare"
                ),
            },
            PipelineError::DistanceOffTable { reference, predicate, metres, ring } => {
                let relation = if *ring { "from".to_string() } else { predicate.to_string() };
                write!(
                    f,
                    "{metres} m {relation} {reference:?} is off the workspace: the distance \
                     leaves the table"
                )
            }
            PipelineError::NoGap { first, second, same: true } => write!(
                f,
                "\"between {first} and {second}\" names one object twice: between needs two \
                 objects"
            ),
            PipelineError::NoGap { first, second, same: false } => write!(
                f,
                "there is no room between {first:?} and {second:?} for the moved footprint"
            ),
            PipelineError::Encoder(e) => write!(f, "text encoder: {e}"),
            PipelineError::Runtime(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for PipelineError {}

impl From<RuntimeError> for PipelineError {
    fn from(e: RuntimeError) -> Self {
        PipelineError::Runtime(e)
    }
}

/// Why a model could not be loaded: the message names the file.
#[derive(Debug)]
pub struct LoadError {
    /// What went wrong, with the path.
    pub message: String,
    /// True when the file does not exist.
    pub not_found: bool,
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LoadError {}
