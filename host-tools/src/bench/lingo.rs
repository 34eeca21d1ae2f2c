//! The `lingo` grounder: the trained estimator file through lingo-runtime's grounding pipeline
//! (the same placement rules as `lingo ground` and the daemon), on the episode's gold parse with
//! the moved object named by id, on the 640 x 320 grid.

use std::path::Path;

use lingo_core::Point;
use lingo_runtime::pipeline::{Calibration, ParseInputs, StatedDistance, moved_input, pick_input};
use lingo_runtime::{
    Moved, ObjectRef, Pipeline, PipelineError, PlacementOptions, RelationInput, Resolution,
    SceneInput,
};

pub use lingo_runtime::pipeline::{MODEL_ENV, default_model_path};

use super::episode::Episode;
use super::grounder::{GroundError, Grounder};
use crate::parse::Parser;

/// The trained estimator as a suite grounder.
#[derive(Debug)]
pub struct Lingo {
    pipeline: Pipeline,
    options: PlacementOptions,
}

impl Lingo {
    /// Loads the estimator file and the encoder its metadata names (the default 1.5625 mm
    /// cells: 640 x 320 on the suite's table).
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let pipeline = Pipeline::load(path)?;
        // The suite scores the goal alone: no ranked alternatives and no entropy, so the
        // search is the goal's branch and bound without a pass over the grid.
        let options = PlacementOptions { top_k: 0, entropy: false, ..PlacementOptions::default() };
        Ok(Lingo { pipeline, options })
    }

    /// The grounder with the pipeline's placement rules (containment, exclusion, canonical and
    /// pinned references, calibration; docs/guides/runtime.md) switched as in `rules`, every one on by default and
    /// off only to measure what a rule is worth. The grounder's grid and search stay its own.
    pub fn with_rules(mut self, rules: &PlacementOptions) -> Self {
        self.options.containment = rules.containment;
        self.options.exclusion = rules.exclusion;
        self.options.canonical_references = rules.canonical_references;
        self.options.pinned_references = rules.pinned_references;
        self.options.calibrated = rules.calibrated;
        self.options.nearest = rules.nearest;
        self
    }

    /// Replaces the model's calibration (rule 7; `lingo bench calibrate` tries candidates).
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.pipeline.set_calibration(calibration);
    }

    /// The same grounder on an `nx` x `ny` grid.
    pub fn with_grid(mut self, nx: u16, ny: u16) -> Self {
        self.options.grid = Resolution::Cells(nx, ny);
        self
    }
}

impl Lingo {
    /// The same grounder with what a front end asks for besides the goal: three ranked
    /// candidates 5 cm apart and the entropy (the library's default), which the success
    /// probability's features need (`lingo bench confidence`).
    pub fn with_alternatives(mut self) -> Self {
        let d = PlacementOptions::default();
        self.options.top_k = d.top_k;
        self.options.min_separation = d.min_separation;
        self.options.entropy = d.entropy;
        self
    }

    /// `ep` grounded on its gold parse, the whole placement, and whether a step's mixture is
    /// the instruction's own (a stated distance or "between").
    pub fn placement(&self, ep: &Episode) -> Result<(lingo_runtime::Placement, bool), GroundError> {
        let objects = crate::ground::object_inputs(&ep.scene);
        let relations: Vec<RelationInput<'_>> = ep
            .parse
            .iter()
            .map(|s| RelationInput {
                distance: s.distance.map(StatedDistance::from),
                pick: s.pick.as_ref().map(pick_input),
                ..RelationInput::text(s.predicate, &s.reference)
            })
            .collect();
        let scene = SceneInput { workspace: ep.scene.workspace_box()?, objects: &objects };
        ep.scene.object(ep.target).ok_or(GroundError::MissingTarget { id: ep.target })?;
        let moved = Moved { object: Some(ObjectRef::Id(ep.target)), footprint: None, pick: None };
        let placed = self
            .pipeline
            .ground(&scene, &moved, &relations, &self.options)
            .map_err(|e| GroundError::Pipeline(Box::new(e)))?;
        Ok((placed, lingo_runtime::pipeline::confidence::stated(&relations)))
    }
}

impl Grounder for Lingo {
    fn name(&self) -> &str {
        "lingo"
    }

    fn ground(&self, ep: &Episode) -> Result<Point, GroundError> {
        Ok(self.placement(ep)?.0.grounding.goal.point)
    }
}

/// The `lingo` grounder from text: each episode's instruction parsed by a parser of the
/// command line in place of the gold parse, then grounded as the daemon grounds a text request
/// (lingo-runtime's pipeline with the relations, distances and picks of the parse) with the
/// object to move found from the parse's words as `lingo ground` finds it
/// (`Pipeline::match_source`: the first of identical objects; a pick chooses among them). Unlike `lingo ground`, a reference phrase is not refused below the label similarity
/// threshold: the pipeline's own rules take it, as the gold-parse grounder's do, so the two
/// differ by the parse alone. What `lingo bench eval --from-text` runs.
pub struct LingoText {
    lingo: Lingo,
    parser: Box<dyn Parser + Sync>,
}

impl LingoText {
    /// The grounder `lingo` (its model, grid and rules) reading text with `parser`.
    pub fn new(lingo: Lingo, parser: Box<dyn Parser + Sync>) -> Self {
        LingoText { lingo, parser }
    }
}

impl std::fmt::Debug for LingoText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LingoText").field("parser", &self.parser.name()).finish_non_exhaustive()
    }
}

impl Grounder for LingoText {
    fn name(&self) -> &str {
        "lingo-text"
    }

    fn ground(&self, ep: &Episode) -> Result<Point, GroundError> {
        self.ground_moved(ep).map(|(p, _)| p)
    }

    fn ground_moved(&self, ep: &Episode) -> Result<(Point, Option<u32>), GroundError> {
        let parse =
            self.parser.parse(&ep.instruction).map_err(|e| GroundError::Pipeline(Box::new(e)))?;
        let objects = crate::ground::object_inputs(&ep.scene);
        let scene = SceneInput { workspace: ep.scene.workspace_box()?, objects: &objects };
        let pipe = |e: PipelineError| GroundError::Pipeline(Box::new(e));
        let labels = self.lingo.pipeline.labels(&scene).map_err(pipe)?;
        let min = self.lingo.options.matching();
        let source = self.lingo.pipeline.match_source(&labels, &parse, min).map_err(pipe)?;
        let moved = moved_input(&parse, source.as_ref());
        let placed = self
            .lingo
            .pipeline
            .ground(&scene, &moved, &parse.relation_inputs(), &self.lingo.options)
            .map_err(|e| GroundError::Pipeline(Box::new(e)))?;
        let id = placed.moved.map(|i| ep.scene.objects[i].id);
        Ok((placed.grounding.goal.point, id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_model_is_a_clear_error() {
        let e = Lingo::load(Path::new("/nonexistent/model.onnx")).unwrap_err();
        assert!(
            format!("{e:#}").contains("no estimator model at /nonexistent/model.onnx"),
            "{e:#}"
        );
    }
}
