//! `lingo ground`: a scene file and an instruction in, a goal out (docs/guides/ground.md).
//!
//! The pipeline: parse the instruction ([`crate::parse`]), map the action to a skill
//! ([`skills`]), match the source and every reference phrase to scene objects by label
//! similarity ([`resolve`]), run the estimator once per relation with the encoder its metadata
//! names ([`model`], lingo-runtime's `Session`), and search the goal on the workspace grid
//! under a placement mask sized by the moved object's footprint. [`explain`] checks each
//! candidate with lingo-core's relation checkers and [`plot`] draws the distribution.

pub mod cli;
pub mod explain;
pub mod model;
pub mod plot;
pub mod skills;

use std::time::Duration;

use lingo_core::{Grid, PlacementMask, Predicate};
use lingo_runtime::pipeline::{
    GridReport, Labels, Merged, NoMatch, ObjectMatch, ParseInputs, ParseMatch, PickRecord,
    moved_input,
};
use lingo_runtime::{
    Grounding, ObjectInput, Pipeline, PipelineError, PlacementOptions, SceneInput,
};
use serde::Serialize;

use crate::parse::{Distance, Parse, Relation};
use crate::scene_file::SceneFile;
use skills::{SkillMatch, SkillSet};

/// Phrases to objects: lingo-runtime's rule, re-exported for the CLI's messages.
pub mod resolve {
    pub use lingo_runtime::pipeline::{DEFAULT_MIN_SIMILARITY, NoMatch, ObjectMatch, Role};
}

pub use crate::cli_error::{CliError, exit, failure};

/// `lingo ground`'s name for [`CliError`].
pub type GroundError = CliError;

impl From<PipelineError> for GroundError {
    fn from(e: PipelineError) -> Self {
        if e.is_bad_input() { GroundError::bad(e) } else { GroundError::failure(e) }
    }
}

/// Why `lingo ground` gave no goal: a phrase that names no object (absent means no; kept whole
/// so that `--json` can list the nearest objects and their scores), or any other error.
#[derive(Debug)]
pub enum Refusal {
    /// The source or a reference names no object (bad input, exit 2).
    NoMatch(Box<NoMatch>),
    /// The goal's success probability is below `--min-confidence` (exit 3).
    LowConfidence {
        /// The goal's success probability.
        confidence: f32,
        /// The least asked for.
        min_confidence: f32,
    },
    /// Any other error.
    Error(GroundError),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::NoMatch(m) => m.fmt(f),
            Refusal::LowConfidence { confidence, min_confidence } => write!(
                f,
                "the goal's success probability is {confidence:.3}, below --min-confidence \
                 {min_confidence}: ask before acting"
            ),
            Refusal::Error(e) => e.fmt(f),
        }
    }
}

impl From<GroundError> for Refusal {
    fn from(e: GroundError) -> Self {
        Refusal::Error(e)
    }
}

impl From<PipelineError> for Refusal {
    fn from(e: PipelineError) -> Self {
        match e {
            PipelineError::MovedNoMatch(m)
            | PipelineError::ReferenceNoMatch(m)
            | PipelineError::PickNoMatch(m) => Refusal::NoMatch(Box::new(m)),
            e => Refusal::Error(e.into()),
        }
    }
}

impl From<Refusal> for GroundError {
    fn from(r: Refusal) -> Self {
        match r {
            Refusal::NoMatch(m) => GroundError::bad(m),
            r @ Refusal::LowConfidence { .. } => CliError::Unsure(r.to_string()),
            Refusal::Error(e) => e,
        }
    }
}

/// The object the estimator weights most in one step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Attended {
    /// Object id.
    pub id: u32,
    /// Its label.
    pub label: String,
    /// Its mixture weight, in [0, 1].
    pub weight: f32,
}

/// One relation step as run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepInfo {
    /// The reference phrase.
    pub reference: String,
    /// The canonical predicate.
    pub predicate: Predicate,
    /// The object the estimator's weights favour.
    pub attended: Attended,
    /// The tract run and conversion, milliseconds.
    pub elapsed_ms: f64,
}

/// Wall-clock times of the stages, milliseconds.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Parsing the instruction (set by the caller).
    pub parse: f64,
    /// Loading the model and its encoder (set by the caller).
    pub load: f64,
    /// Encoding labels, phrases and predicates, and matching them.
    pub encode: f64,
    /// All relation steps.
    pub steps: f64,
    /// The argmax.
    pub argmax: f64,
    /// Top-k and entropy.
    pub ranking: f64,
    /// Everything `lingo ground` did, plotting included (set by the caller).
    pub total: f64,
}

/// An instruction grounded in a scene.
#[derive(Clone, Debug)]
pub struct Grounded {
    /// The parse.
    pub parse: Parse,
    /// The skill the action maps to.
    pub skill: SkillMatch,
    /// The moved object (`None` when the robot moves itself).
    pub source: Option<ObjectMatch>,
    /// The relations as the pipeline ran them, one per step: "between A and B" as two (both
    /// `Between`, A's and B's), no `and` or pick left.
    pub relations: Vec<Relation>,
    /// The picks among same-named objects, as the pipeline resolved them.
    pub picks: Vec<PickRecord>,
    /// The object each of [`Grounded::relations`] names, in order.
    pub references: Vec<ObjectMatch>,
    /// The placement mask the goal respects.
    pub mask: PlacementMask,
    /// Ids of the objects in the mask's obstacle list.
    pub obstacles: Vec<u32>,
    /// The grid searched.
    pub grid: Grid,
    /// The workspace grid chosen (cells, cell size, coarse or not).
    pub resolution: GridReport,
    /// The runtime's result: goal, candidates, entropy, per-step mixtures and times.
    pub grounding: Grounding,
    /// Per-step summaries.
    pub steps: Vec<StepInfo>,
    /// Stage times.
    pub timings: Timings,
    /// Duplicate boxes merged before grounding (pipeline rule 1).
    pub merged: Vec<Merged>,
    /// The probability that the goal satisfies the instruction, when the model has a
    /// confidence file and candidates and the entropy were computed.
    pub confidence: Option<f32>,
}

/// `m` with the object at node `index` in its place (the one a pick or the attention chose
/// among those `m` tied with); `m` unchanged when `index` is `None` or is `m`'s own.
fn chosen(m: ObjectMatch, index: Option<usize>, scene: &SceneFile) -> ObjectMatch {
    match index {
        Some(i) if i != m.index => {
            let o = &scene.objects[i];
            ObjectMatch { id: o.id, index: i, label: o.label.clone(), ..m }
        }
        _ => m,
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// A scene file's objects as the pipeline's inputs: id, footprint, label, and the file's
/// feature where it has one (the one conversion `lingo ground` and the `lingo` grounder use).
pub fn object_inputs(scene: &SceneFile) -> Vec<ObjectInput<'_>> {
    scene
        .objects
        .iter()
        .map(|o| ObjectInput {
            id: o.id,
            center: o.center,
            size: o.size,
            label: Some(&o.label),
            feature: o.feature.as_deref(),
            score: o.score,
        })
        .collect()
}

/// Each step's summary: its relation and the object it attended.
fn step_infos(
    relations: &[Relation],
    steps: &[lingo_runtime::pipeline::PlacedStep],
    scene: &SceneFile,
) -> Vec<StepInfo> {
    relations
        .iter()
        .zip(steps)
        .map(|(r, s)| {
            let o = &scene.objects[s.attended];
            StepInfo {
                reference: r.reference.clone(),
                predicate: r.predicate,
                attended: Attended { id: o.id, label: o.label.clone(), weight: s.attended_weight },
                elapsed_ms: ms(s.elapsed),
            }
        })
        .collect()
}

/// Grounds a parsed instruction in `scene` with `model`: the source and every reference
/// phrase are matched to the scene's labels (a phrase that matches nothing is bad input), then
/// lingo-runtime's pipeline applies every placement rule.
pub fn ground(
    model: &Pipeline,
    scene: &SceneFile,
    parse: Parse,
    skills: &SkillSet,
    options: &PlacementOptions,
) -> Result<Grounded, Refusal> {
    let encoder = model.encoder();
    if scene.objects.is_empty() {
        return Err(PipelineError::NoObjects.into());
    }
    let skill = skills.best(encoder, &parse).map_err(GroundError::failure)?;
    let objects = object_inputs(scene);
    let input = SceneInput {
        workspace: scene.workspace_box().map_err(GroundError::bad)?,
        objects: &objects,
    };
    let labels: Labels = model.labels(&input)?;
    let t = options.matching();
    let relations = parse.relation_inputs();
    let ParseMatch { source, mut references } =
        model.match_parse(&labels, &parse, &relations, t)?;
    let moved = moved_input(&parse, source.as_ref());
    let placed = model.ground(&input, &moved, &relations, options)?;
    let source = source.map(|s| chosen(s, placed.moved, scene));
    // A picked reference names the object the pick kept and the step attended.
    for (k, r) in relations.iter().enumerate() {
        if r.pick.is_some() || r.predicate == Predicate::Between {
            let m = references[k].clone();
            references[k] = chosen(m, Some(placed.steps[k].attended), scene);
        }
    }
    let expanded: Vec<Relation> = relations
        .iter()
        .map(|r| Relation {
            reference: r.reference.to_string(),
            predicate: r.predicate,
            distance: r.distance.map(Distance::from),
            and: None,
            pick: None,
        })
        .collect();
    drop(relations);
    let steps = step_infos(&expanded, &placed.steps, scene);
    let grounding = placed.grounding;
    let timings = Timings {
        encode: ms(placed.encode_time),
        steps: grounding.step_times.iter().copied().map(ms).sum(),
        argmax: ms(grounding.argmax_time),
        ranking: ms(grounding.ranking_time),
        ..Timings::default()
    };
    Ok(Grounded {
        parse,
        relations: expanded,
        picks: placed.picks,
        skill,
        source,
        references,
        mask: placed.mask,
        obstacles: placed.obstacles,
        grid: placed.grid,
        resolution: placed.resolution,
        grounding,
        steps,
        timings,
        merged: placed.merged,
        confidence: placed.confidence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_one_line_with_their_exit_codes() {
        let e = GroundError::bad("a\nb   c");
        assert_eq!((e.to_string().as_str(), e.exit_code()), ("a b c", 2));
        assert_eq!(GroundError::failure("x").exit_code(), 1);
    }
}
