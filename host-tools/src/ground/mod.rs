//! `lingo ground`: a scene file and an instruction in, a goal out (DESIGN.md, docs/ground.md).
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
pub mod resolve;
pub mod skills;

use std::fmt;
use std::time::{Duration, Instant};

use lingo_core::{ArgmaxError, DEFAULT_NX, DEFAULT_NY, Grid, PlacementMask, Predicate, Vector};
use lingo_runtime::{GroundOptions, Grounding, Relation as StepRelation, RuntimeError, Session};
use serde::Serialize;

use crate::parse::{Parse, ROBOT_SOURCE};
use crate::scene_file::SceneFile;
use model::LoadedModel;
use resolve::{Labels, ObjectMatch, Role};
use skills::{SkillMatch, SkillSet};

/// Why `lingo ground` failed: bad input (exit status 2) or a failure of the machinery
/// (exit status 1: the estimator, the LLM service).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum GroundError {
    /// The scene, the instruction, a flag or a file given is unusable.
    BadInput(String),
    /// Something that is not the caller's input failed.
    Failure(String),
}

impl GroundError {
    /// The process exit status for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            GroundError::BadInput(_) => 2,
            GroundError::Failure(_) => 1,
        }
    }

    fn bad(e: impl fmt::Display) -> Self {
        GroundError::BadInput(one_line(&e.to_string()))
    }

    fn failure(e: impl fmt::Display) -> Self {
        GroundError::Failure(one_line(&e.to_string()))
    }
}

impl fmt::Display for GroundError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GroundError::BadInput(m) | GroundError::Failure(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for GroundError {}

/// Every message is printed as one line on stderr.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The predicate as the estimator's text encoder sees it: the canonical name with hyphens as
/// spaces ("above-left" -> "above left"), the convention lingo-export trains with (one
/// definition, the benchmark grounder's).
pub fn predicate_phrase(p: Predicate) -> String {
    crate::bench::lingo::predicate_phrase(p.name())
}

/// How the goal is searched.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundConfig {
    /// Least label similarity for a phrase to name an object ([`resolve::DEFAULT_MIN_SIMILARITY`]).
    pub min_similarity: f32,
    /// Ranked candidates (at most lingo-core's `MAX_GOALS`).
    pub top_k: usize,
    /// Least distance between candidates, metres.
    pub min_separation: f32,
    /// Grid columns and rows over the workspace.
    pub nx: u16,
    /// Grid rows.
    pub ny: u16,
}

impl Default for GroundConfig {
    /// Threshold 0.6, three candidates 5 cm apart, the 640 x 320 grid.
    fn default() -> Self {
        GroundConfig {
            min_similarity: resolve::DEFAULT_MIN_SIMILARITY,
            top_k: 3,
            min_separation: 0.05,
            nx: DEFAULT_NX,
            ny: DEFAULT_NY,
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
    /// The object each relation's reference names, in relation order.
    pub references: Vec<ObjectMatch>,
    /// The placement mask the goal respects.
    pub mask: PlacementMask,
    /// Ids of the objects in the mask's obstacle list.
    pub obstacles: Vec<u32>,
    /// The grid searched.
    pub grid: Grid,
    /// The runtime's result: goal, candidates, entropy, per-step mixtures and times.
    pub grounding: Grounding,
    /// Per-step summaries.
    pub steps: Vec<StepInfo>,
    /// Stage times.
    pub timings: Timings,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Grounds a parsed instruction in `scene` with `model`.
pub fn ground(
    model: &LoadedModel,
    scene: &SceneFile,
    parse: Parse,
    skills: &SkillSet,
    config: &GroundConfig,
) -> Result<Grounded, GroundError> {
    let encoder = model.encoder.as_ref();
    let encode_start = Instant::now();
    if scene.objects.is_empty() {
        return Err(GroundError::BadInput(
            "the scene has no objects to refer to".into(),
        ));
    }
    let skill = skills.best(encoder, &parse).map_err(GroundError::failure)?;
    let labels = Labels::new(encoder, scene).map_err(GroundError::failure)?;
    let t = config.min_similarity;
    let source = if parse.source == ROBOT_SOURCE {
        None
    } else {
        Some(
            labels
                .resolve(encoder, &parse.source, Role::Source, None, t)
                .map_err(GroundError::failure)?
                .map_err(GroundError::bad)?,
        )
    };
    let exclude = source.as_ref().map(|s| s.index);
    let mut references = Vec::with_capacity(parse.target.len());
    for r in &parse.target {
        references.push(
            labels
                .resolve(encoder, &r.reference, Role::Reference, exclude, t)
                .map_err(GroundError::failure)?
                .map_err(GroundError::bad)?,
        );
    }
    let d_in = model.estimator.metadata().encoder_dim;
    let mut features = Vec::with_capacity(scene.objects.len() * d_in);
    for (o, label) in scene.objects.iter().zip(labels.vectors()) {
        match &o.feature {
            Some(f) if f.len() != d_in => {
                return Err(GroundError::BadInput(format!(
                    "object {}: feature has {} values but the model's encoder gives {d_in}",
                    o.id,
                    f.len()
                )));
            }
            Some(f) => features.extend_from_slice(f),
            None => features.extend_from_slice(label),
        }
    }
    let mut embedded = Vec::with_capacity(parse.target.len());
    for r in &parse.target {
        let reference = encoder.encode(&r.reference).map_err(GroundError::failure)?;
        let predicate = encoder
            .encode(&predicate_phrase(r.predicate))
            .map_err(GroundError::failure)?;
        embedded.push((reference, predicate));
    }
    let encode_time = encode_start.elapsed();

    let core_scene = scene.to_scene().map_err(GroundError::bad)?;
    let mut session =
        Session::new(&model.estimator, &core_scene, &features).map_err(GroundError::failure)?;
    // The moved object is never its own reference: its component leaves the steps' mixtures.
    let excluded = exclude.filter(|_| scene.objects.len() > 1);
    if let Some(i) = excluded {
        session.exclude_reference(i).map_err(GroundError::failure)?;
    }
    let mut steps = Vec::with_capacity(embedded.len());
    for (r, (ref_emb, pred_emb)) in parse.target.iter().zip(&embedded) {
        let rec = session
            .step(StepRelation { ref_emb, pred_emb })
            .map_err(GroundError::failure)?;
        let (best, log_w) = rec
            .outputs
            .log_w
            .iter()
            .copied()
            .enumerate()
            .filter(|(i, _)| Some(*i) != excluded)
            .fold(
                (0, f32::NEG_INFINITY),
                |b, (i, w)| if w > b.1 { (i, w) } else { b },
            );
        let o = &scene.objects[best];
        steps.push(StepInfo {
            reference: r.reference.clone(),
            predicate: r.predicate,
            attended: Attended {
                id: o.id,
                label: o.label.clone(),
                weight: log_w.exp(),
            },
            elapsed_ms: ms(rec.elapsed),
        });
    }

    // The moved object is no obstacle, and neither is a container it is put in or centred on.
    let entered: Vec<u32> = parse
        .target
        .iter()
        .zip(&references)
        .filter(|(r, _)| matches!(r.predicate, Predicate::In | Predicate::Center))
        .flat_map(|(_, m)| m.ties.iter().copied())
        .collect();
    let mut obstacles = Vec::new();
    let mut obstacle_ids = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        if Some(i) == exclude || entered.contains(&o.id) {
            continue;
        }
        obstacles.push(o.bbox().map_err(GroundError::bad)?);
        obstacle_ids.push(o.id);
    }
    let footprint = match &source {
        Some(s) => {
            let size = scene.objects[s.index].size;
            Vector::new(size[0], size[1])
        }
        // The robot is not on the table: its goal is a point.
        None => Vector::new(0.0, 0.0),
    };
    let mask = PlacementMask::new(footprint, true, &obstacles).map_err(GroundError::bad)?;
    let grid = Grid::new(
        scene.workspace_box().map_err(GroundError::bad)?,
        config.nx,
        config.ny,
    )
    .map_err(GroundError::bad)?;
    let mut options = GroundOptions {
        grid,
        mask: Some(mask.clone()),
        top_k: config.top_k,
        min_separation: config.min_separation,
    };
    let mut contained: Option<Grounding> = None;
    // "in": the goal is searched only where the whole footprint fits inside the container the
    // estimator attends to (the benchmark's `lingo` grounder does the same); when it fits
    // nowhere there, the whole table is searched.
    let container = parse
        .target
        .iter()
        .zip(&steps)
        .find(|(r, _)| r.predicate == Predicate::In)
        .and_then(|(_, s)| scene.objects.iter().find(|o| o.id == s.attended.id))
        .and_then(|o| o.bbox().ok());
    if let Some(inside) = container.and_then(|b| crate::bench::lingo::containment_grid(&grid, b)) {
        let inner = GroundOptions {
            grid: inside,
            ..options.clone()
        };
        if let Ok(g) = session.ground(&inner) {
            options = inner;
            contained = Some(g);
        }
    }
    let grid = options.grid;
    let grounding = match contained {
        Some(g) => Ok(g),
        None => session.ground(&options),
    }
    .map_err(|e| match e {
        RuntimeError::Argmax(ArgmaxError::NoFeasibleCell) => GroundError::BadInput(format!(
            "there is no free place on the table for the {:?} footprint ({:.3} x {:.3} m): \
             every grid cell overlaps another object or the workspace edge",
            parse.source, footprint.x, footprint.y
        )),
        other => GroundError::failure(other),
    })?;
    let timings = Timings {
        encode: ms(encode_time),
        steps: grounding.step_times.iter().copied().map(ms).sum(),
        argmax: ms(grounding.argmax_time),
        ranking: ms(grounding.ranking_time),
        ..Timings::default()
    };
    Ok(Grounded {
        parse,
        skill,
        source,
        references,
        mask,
        obstacles: obstacle_ids,
        grid,
        grounding,
        steps,
        timings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicate_phrases_read_as_words() {
        assert_eq!(predicate_phrase(Predicate::AboveLeft), "above left");
        assert_eq!(predicate_phrase(Predicate::Close), "close");
    }

    #[test]
    fn errors_are_one_line_with_their_exit_codes() {
        let e = GroundError::bad("a\nb   c");
        assert_eq!((e.to_string().as_str(), e.exit_code()), ("a b c", 2));
        assert_eq!(GroundError::failure("x").exit_code(), 1);
    }
}
