//! A parse against a scene: lingo-parse's types (the rules parser's, the LLM parser's, the
//! benchmark's gold parses) turned into the pipeline's inputs, and the objects its phrases
//! name. The one conversion and the one matching that `lingo ground`, the text benchmark,
//! `lingo send` and the ROS 2 node share, so that each gives the same goal for the same scene
//! and parse.

use lingo_parse::Parse;

use super::language::{Pick, StatedDistance};
use super::resolve::{Labels, Matching, ObjectMatch, Role};
use super::{Moved, ObjectRef, Pipeline, PipelineError, RelationInput};

/// The source the parser writes when the robot moves itself.
const ROBOT: &str = lingo_parse::ROBOT_SOURCE;

/// A parse's relations and picks as the pipeline takes them: the one conversion from
/// lingo-parse's types (the rules parser's, the LLM parser's, the benchmark's gold parses), for
/// `lingo ground`, the text benchmark, `lingo send` and the ROS 2 node alike.
pub trait ParseInputs {
    /// The relations in order: "between A and B" as two in a row (A's and B's, both
    /// `Between`), a stated distance and a pick carried on their relation.
    fn relation_inputs(&self) -> Vec<RelationInput<'_>>;

    /// The pick of the object to move ("the leftmost cup"), if the parse has one.
    fn source_pick_input(&self) -> Option<Pick<'_>>;
}

impl ParseInputs for lingo_parse::Parse {
    fn relation_inputs(&self) -> Vec<RelationInput<'_>> {
        let mut out = Vec::with_capacity(self.target.len() + 1);
        for r in &self.target {
            let mut input = RelationInput::text(r.predicate, &r.reference);
            input.distance = r.distance.map(StatedDistance::from);
            input.pick = r.pick.as_ref().map(pick_input);
            out.push(input);
            if let Some(b) = &r.and {
                out.push(RelationInput::text(r.predicate, b));
            }
        }
        out
    }

    fn source_pick_input(&self) -> Option<Pick<'_>> {
        self.source_pick.as_ref().map(pick_input)
    }
}

impl From<lingo_parse::Distance> for StatedDistance {
    fn from(d: lingo_parse::Distance) -> Self {
        StatedDistance { metres: d.metres, ring: d.ring }
    }
}

impl From<StatedDistance> for lingo_parse::Distance {
    fn from(d: StatedDistance) -> Self {
        lingo_parse::Distance { metres: d.metres, ring: d.ring }
    }
}

/// A parse's pick as the pipeline takes it (its phrases borrowed).
pub fn pick_input(pick: &lingo_parse::Pick) -> Pick<'_> {
    match pick {
        lingo_parse::Pick::Relation { predicate, reference } => {
            Pick::Relation { predicate: *predicate, reference }
        }
        lingo_parse::Pick::Order { from, n } => Pick::Order { from: *from, n: *n },
        lingo_parse::Pick::Nearness { reference, farthest } => {
            Pick::Nearness { reference, farthest: *farthest }
        }
        lingo_parse::Pick::Size { larger } => Pick::Size { larger: *larger },
    }
}

/// The objects a parse's phrases name in a scene, before the placement rules run.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseMatch {
    /// The object to move, `None` when the robot moves itself.
    pub source: Option<ObjectMatch>,
    /// The object each of the parse's [`ParseInputs::relation_inputs`] names, in order.
    pub references: Vec<ObjectMatch>,
}

impl Pipeline {
    /// Matches `parse`'s source and each of `relations`' references (the parse's
    /// [`ParseInputs::relation_inputs`]) to the scene's `labels`: the best match under
    /// `matching`, the first of equally good ones (identical objects: either may serve; a pick
    /// chooses among them later, rules 2 and 4), the moved object left out of the references.
    /// A phrase that names no object is [`PipelineError::MovedNoMatch`] or
    /// [`PipelineError::ReferenceNoMatch`], naming the nearest objects.
    pub fn match_parse(
        &self,
        labels: &Labels,
        parse: &Parse,
        relations: &[RelationInput<'_>],
        matching: Matching,
    ) -> Result<ParseMatch, PipelineError> {
        let source = self.match_source(labels, parse, matching)?;
        let exclude = source.as_ref().map(|s| s.index);
        let mut references = Vec::with_capacity(relations.len());
        for (k, r) in relations.iter().enumerate() {
            let q = self.embed(r.reference, || format!("the reference of relation {k}"))?;
            references.push(
                labels
                    .resolve_vector(&q, r.reference, Role::Reference, exclude, matching)
                    .map_err(PipelineError::ReferenceNoMatch)?,
            );
        }
        Ok(ParseMatch { source, references })
    }

    /// The object `parse` moves, matched to the scene's `labels` as [`Pipeline::match_parse`]
    /// matches it. When the robot moves itself ("move to the left of the car"), it is the
    /// object labelled "robot" if the scene has one (its footprint is placed, it is no
    /// reference), else `None` (the goal is a point); two objects labelled "robot" are
    /// [`PipelineError::AmbiguousMoved`].
    pub fn match_source(
        &self,
        labels: &Labels,
        parse: &Parse,
        matching: Matching,
    ) -> Result<Option<ObjectMatch>, PipelineError> {
        if parse.source == ROBOT {
            let mut robots = labels.labelled(ROBOT);
            return match robots.len() {
                0 | 1 => Ok(robots.pop()),
                _ => Err(PipelineError::AmbiguousMoved {
                    phrase: ROBOT.to_string(),
                    ids: robots.iter().map(|r| r.id).collect(),
                }),
            };
        }
        let q = self.embed(&parse.source, || "the object to move".into())?;
        labels
            .resolve_vector(&q, &parse.source, Role::Source, None, matching)
            .map(Some)
            .map_err(PipelineError::MovedNoMatch)
    }
}

/// The moved object as the pipeline takes it: by the id `source` matched, or by its phrase
/// when the parse picks it among same-named objects (rule 2 chooses then); `None` for the robot.
pub fn moved_input<'a>(parse: &'a Parse, source: Option<&ObjectMatch>) -> Moved<'a> {
    let object = match (source, parse.source_pick.is_some()) {
        (Some(_), true) => Some(ObjectRef::Label(&parse.source)),
        (Some(s), false) => Some(ObjectRef::Id(s.id)),
        (None, _) => None,
    };
    Moved { object, footprint: None, pick: parse.source_pick_input() }
}
