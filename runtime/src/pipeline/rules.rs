//! The placement rules, one function each, in the order [`Pipeline::ground`] runs them
//! (docs/guides/runtime.md, "The grounding pipeline", uses the same numbers). Each rule's doc
//! comment here is its one statement in the code.

use std::sync::Arc;

use lingo_core::{Aabb, ArgmaxError, Grid, PlacementMask, Point, Predicate, Vector};

use super::language::{self, Pick};
use super::resolution;
use super::resolve::{self, Role};
use super::{
    GridReport, Moved, ObjectRef, PipelineError, PlacedStep, PlacementOptions, RelationInput,
    SceneInput,
};
use crate::{
    FrameView, GroundOptions, Grounding, NodeGeom, RuntimeError, Session, StepEmbeddings, StepScale,
};

use super::Pipeline;

/// Rule 2's outcome: which node moves, and which node every step leaves out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct MovedNode {
    /// The moved object's node, if it is in the scene.
    pub(super) index: Option<usize>,
    /// The node every step's mixture leaves out: the moved one, when exclusion is on and the
    /// scene has another object.
    pub(super) excluded: Option<usize>,
}

/// Rule 5's outcome: the grid, its report, and the network's view of the scene (the scale
/// onto the table, the shift that centres it in the model's range).
pub(super) struct Resolved {
    pub(super) grid: Grid,
    pub(super) report: GridReport,
    pub(super) view: FrameView,
}

/// Rule 9's outcome: the mask the goal respects and the ids of its obstacles.
pub(super) struct Obstacles {
    pub(super) mask: PlacementMask,
    pub(super) ids: Vec<u32>,
    pub(super) footprint: Vector,
}

/// Rule 10's outcome: the grounding, the grid searched, and whether it was the container's.
pub(super) struct Searched {
    pub(super) grounding: Grounding,
    pub(super) grid: Grid,
    pub(super) contained: bool,
}

/// The checks before any rule: objects, unique ids, one to `MAX_STEPS` relations.
pub(super) fn check_inputs(
    scene: &SceneInput<'_>,
    relations: &[RelationInput<'_>],
) -> Result<(), PipelineError> {
    let objects = scene.objects;
    if objects.is_empty() {
        return Err(PipelineError::NoObjects);
    }
    for (i, o) in objects.iter().enumerate() {
        if objects[..i].iter().any(|p| p.id == o.id) {
            return Err(PipelineError::DuplicateId(o.id));
        }
    }
    if relations.is_empty() {
        return Err(PipelineError::NoRelations);
    }
    if relations.len() > lingo_core::MAX_STEPS {
        return Err(PipelineError::TooManyRelations {
            found: relations.len(),
            max: lingo_core::MAX_STEPS,
        });
    }
    // A stated distance is a gap on a side or a ring (rule 9).
    for (k, r) in relations.iter().enumerate() {
        if let Some(d) = r.distance {
            if !(d.metres.is_finite() && d.metres > 0.0) {
                return Err(PipelineError::BadDistance {
                    relation: k,
                    metres: d.metres,
                    ring: d.ring,
                });
            }
            if !d.ring && !r.predicate.is_directional() {
                return Err(PipelineError::DistanceNoSide { relation: k, predicate: r.predicate });
            }
        }
    }
    // "between" is two relations in a row, A's and B's (rule 9).
    let mut k = 0;
    while k < relations.len() {
        if relations[k].predicate == Predicate::Between {
            if relations.get(k + 1).is_none_or(|r| r.predicate != Predicate::Between) {
                return Err(PipelineError::BetweenPairs { relation: k });
            }
            k += 2;
        } else {
            k += 1;
        }
    }
    Ok(())
}

/// The pairs of "between" relations: the first index of each.
pub(super) fn between_pairs(relations: &[RelationInput<'_>]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < relations.len() {
        if relations[k].predicate == Predicate::Between {
            out.push(k);
            k += 2;
        } else {
            k += 1;
        }
    }
    out
}

/// Each object's footprint as a box, scene frame.
pub(super) fn boxes(scene: &SceneInput<'_>) -> Result<Vec<Aabb>, PipelineError> {
    scene
        .objects
        .iter()
        .map(|o| {
            Aabb::from_center_size(
                lingo_core::Point::new(o.center[0], o.center[1]),
                Vector::new(o.size[0], o.size[1]),
            )
            .map_err(|e| PipelineError::Geometry(format!("object {}: {e}", o.id)))
        })
        .collect()
}

impl Pipeline {
    /// **Rule 1, detector labels and features.** Every label is normalised and the objects
    /// that may be named are chosen ([`super::perception::perceive`]: a detection score below
    /// [`super::MIN_DETECTION_SCORE`] or a merged duplicate box is an obstacle only; a score
    /// outside 0 to 1 is an error); every later rule sees only those labels. An object's visual
    /// feature is the one given, else the text encoding of its normalised label (an oracle
    /// detector), with the encoder the model declares, through the cache. Returns the features
    /// in node order, `dim` values each.
    pub(super) fn features(&self, scene: &SceneInput<'_>) -> Result<Vec<f32>, PipelineError> {
        super::perception::check_scores(scene.objects)?;
        let dim = self.estimator.metadata().encoder_dim;
        let mut features = Vec::with_capacity(scene.objects.len() * dim);
        for o in scene.objects {
            let label = o.label.map(super::normalise_label);
            match (o.feature, label.as_deref()) {
                (Some(f), _) if f.len() != dim => {
                    return Err(PipelineError::FeatureLength {
                        id: o.id,
                        expected: dim,
                        found: f.len(),
                    });
                }
                (Some(f), _) => features.extend_from_slice(f),
                (None, Some(l)) => features
                    .extend_from_slice(&self.embed(l, || format!("the label of object {}", o.id))?),
                (None, None) => return Err(PipelineError::NoFeature { id: o.id }),
            }
        }
        Ok(features)
    }

    /// **Rule 2, the moved object is never a reference.** The moved object is found by id, or
    /// by its label matched to the scene's labels by cosine similarity ([`super::Labels`],
    /// `min_similarity`); no match and two equally good objects are errors, unless the
    /// instruction picks one of them ([`Moved::pick`]: "the leftmost cup", [`language::choose`];
    /// when nothing separates them either, the first in node order moves). When the scene has
    /// another object, its component leaves every step's mixture
    /// ([`Session::exclude_reference`], applied when the session starts).
    pub(super) fn moved_object(
        &self,
        scene: &SceneInput<'_>,
        boxes: &[Aabb],
        moved: &Moved<'_>,
        options: &PlacementOptions,
        picks: &mut Vec<PickRecord>,
    ) -> Result<MovedNode, PipelineError> {
        let objects = scene.objects;
        let index = match moved.object {
            None => None,
            Some(ObjectRef::Id(id)) => Some(
                objects.iter().position(|o| o.id == id).ok_or(PipelineError::UnknownMoved(id))?,
            ),
            Some(ObjectRef::Label(_)) if objects.iter().all(|o| o.label.is_none()) => {
                return Err(PipelineError::NoLabels);
            }
            Some(ObjectRef::Label(phrase)) if moved.pick.is_some() => {
                let pick = moved.pick.expect("checked");
                let candidates = self.named(scene, phrase, None, Role::Source, options)?;
                let chosen = self.pick(scene, boxes, phrase, &pick, &candidates, None, options)?;
                picks.push(PickRecord::new(None, phrase, &pick, scene, &candidates, &chosen));
                Some(chosen[0])
            }
            Some(ObjectRef::Label(phrase)) => {
                let labels = self.labels(scene)?;
                let q = self.embed(phrase, || "the moved object's label".into())?;
                let m = labels
                    .resolve_vector(&q, phrase, Role::Source, None, options.matching())
                    .map_err(PipelineError::MovedNoMatch)?;
                if m.ties.len() > 1 {
                    return Err(PipelineError::AmbiguousMoved {
                        phrase: phrase.to_string(),
                        ids: m.ties,
                    });
                }
                Some(m.index)
            }
        };
        let excluded = index.filter(|_| options.exclusion && objects.len() > 1);
        Ok(MovedNode { index, excluded })
    }

    /// The objects `phrase` names, `exclude` left out: those whose label the lexicon covers
    /// with it ("cup" for "red cup" and "blue cup"), else the best match by similarity and every
    /// object as good (twins).
    pub(super) fn named(
        &self,
        scene: &SceneInput<'_>,
        phrase: &str,
        exclude: Option<usize>,
        role: Role,
        options: &PlacementOptions,
    ) -> Result<Vec<usize>, PipelineError> {
        let lexicon = lingo_encoders::Lexicon::embedded();
        let covered: Vec<usize> = (0..scene.objects.len())
            .filter(|&i| Some(i) != exclude)
            .filter(|&i| scene.objects[i].label.is_some_and(|l| lexicon.cover(phrase, l).is_some()))
            .collect();
        if !covered.is_empty() {
            return Ok(covered);
        }
        let labels = self.labels(scene)?;
        let q = self.embed(phrase, || format!("the phrase {phrase:?}"))?;
        let m = labels
            .resolve_vector(&q, phrase, role, exclude, options.matching())
            .map_err(PipelineError::PickNoMatch)?;
        Ok(m.ties.iter().filter_map(|id| scene.objects.iter().position(|o| o.id == *id)).collect())
    }

    /// The objects `pick` chooses among `candidates` ([`language::choose`]), the phrase its
    /// relation or nearness names resolved with [`Pipeline::named`].
    #[allow(clippy::too_many_arguments)]
    pub(super) fn pick(
        &self,
        scene: &SceneInput<'_>,
        boxes: &[Aabb],
        phrase: &str,
        pick: &Pick<'_>,
        candidates: &[usize],
        exclude: Option<usize>,
        options: &PlacementOptions,
    ) -> Result<Vec<usize>, PipelineError> {
        let others = match *pick {
            Pick::Relation { reference, .. } | Pick::Nearness { reference, .. } => {
                self.named(scene, reference, exclude, Role::Reference, options)?
            }
            Pick::Order { .. } | Pick::Size { .. } => Vec::new(),
        };
        language::choose(pick, candidates, boxes, &others).map_err(|error| PipelineError::Pick {
            phrase: phrase.to_string(),
            pick: pick.to_string(),
            candidates: candidates.len(),
            error,
        })
    }

    /// **Rule 4's picks.** A reference the instruction picks among the objects of its name
    /// ("left of the rightmost cup", "behind the plate nearest the bowl") keeps the objects the
    /// pick chooses ([`language::choose`]) in place of rule 4's label set; the moved object is
    /// never among them.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn reference_picks(
        &self,
        scene: &SceneInput<'_>,
        boxes: &[Aabb],
        relations: &[RelationInput<'_>],
        node: MovedNode,
        options: &PlacementOptions,
        among: &mut [Option<Vec<usize>>],
        picks: &mut Vec<PickRecord>,
    ) -> Result<(), PipelineError> {
        for (k, r) in relations.iter().enumerate() {
            let Some(pick) = r.pick else { continue };
            let candidates =
                self.named(scene, r.reference, node.excluded, Role::Reference, options)?;
            let chosen =
                self.pick(scene, boxes, r.reference, &pick, &candidates, node.excluded, options)?;
            picks.push(PickRecord::new(Some(k), r.reference, &pick, scene, &candidates, &chosen));
            among[k] = Some(chosen);
        }
        Ok(())
    }

    /// **Rule 3, absent means no; canonical references.** A reference phrase (embedded by the
    /// caller or not, so both modes agree; a pick's phrase is matched by rule 4, an empty
    /// phrase is the caller's embedding alone) must name an object other
    /// than the moved one ([`super::Labels::resolve_vector`]: a lexicon cover, or a cosine at
    /// least [`PlacementOptions::min_similarity`] with no colour word or head noun that
    /// contradicts the label, [`resolve::conflict`]); one that names none is refused
    /// ([`PipelineError::ReferenceNoMatch`], naming the nearest objects and why they were not
    /// taken), unless [`PlacementOptions::nearest`] keeps the old behaviour or no object has a
    /// label. Then a text reference that the lexicon matches to labels of
    /// one text ([`resolve::canonical`]: every word names a word of the label, "scarlet
    /// hexahedron" for "red cube"; the moved object left out as rule 2 leaves it out) is
    /// embedded as that label, so the network sees the words it was trained on; a phrase the
    /// lexicon matches to no label, or to labels of different texts, is embedded as it is and
    /// the network's attention decides ([`PlacementOptions::canonical_references`]). A relation
    /// that carries its own embeddings keeps them; its phrase is still matched when rule 4
    /// needs it. Returns each relation's canonical label (if matched) and its reference and
    /// predicate embeddings ([`Predicate::phrase`] for the predicate).
    pub(super) fn canonical_references<'s>(
        &self,
        scene: &SceneInput<'s>,
        relations: &[RelationInput<'_>],
        moved: MovedNode,
        options: &PlacementOptions,
    ) -> Result<Vec<(Option<&'s str>, StepTexts)>, PipelineError> {
        let dim = self.estimator.metadata().encoder_dim;
        let labels: Vec<Option<&'s str>> = scene.objects.iter().map(|o| o.label).collect();
        let present = !options.nearest && labels.iter().any(Option::is_some);
        let text = relations.iter().filter(|r| r.pick.is_none() && !r.reference.trim().is_empty());
        if present && text.clone().next().is_some() {
            let scene_labels = self.labels(scene)?;
            for r in text {
                let q = self.embed(r.reference, || format!("the reference {:?}", r.reference))?;
                scene_labels
                    .resolve_vector(
                        &q,
                        r.reference,
                        Role::Reference,
                        moved.excluded,
                        options.matching(),
                    )
                    .map_err(PipelineError::ReferenceNoMatch)?;
            }
        }
        let mut out = Vec::with_capacity(relations.len());
        for (k, r) in relations.iter().enumerate() {
            // Matched only where this rule embeds the result or rule 4 pins it.
            let used = options.canonical_references
                && (r.embeddings.is_none() || options.pinned_references);
            let canon =
                used.then(|| resolve::canonical(&labels, r.reference, moved.excluded)).flatten();
            let texts = match r.embeddings {
                Some((re, pe)) => {
                    for v in [re, pe] {
                        if v.len() != dim {
                            return Err(PipelineError::EmbeddingLength {
                                relation: k,
                                expected: dim,
                                found: v.len(),
                            });
                        }
                    }
                    (re.into(), pe.into())
                }
                None => (
                    self.embed(canon.unwrap_or(r.reference), || {
                        format!("the reference of relation {k}")
                    })?,
                    self.embed(r.network_predicate().phrase(), || {
                        format!("the predicate of relation {k}")
                    })?,
                ),
            };
            out.push((canon, texts));
        }
        Ok(out)
    }

    /// **Rule 5, resolution and frame.** Before any step runs, the grid is chosen from a cell
    /// size, the workspace is checked against the size of the model's frame range and the cells
    /// against the objects, and the network sees the scene centred on that range: the
    /// workspace, or on an axis where the workspace is wider than the range, the objects
    /// ([`resolution`]).
    pub(super) fn resolution(
        &self,
        scene: &SceneInput<'_>,
        boxes: &[Aabb],
        options: &PlacementOptions,
    ) -> Result<Resolved, PipelineError> {
        let ids: Vec<(u32, Aabb)> =
            scene.objects.iter().zip(boxes).map(|(o, b)| (o.id, *b)).collect();
        let (grid, report, view) =
            resolution::choose(scene.workspace, options.grid, self.estimator.metadata(), &ids)?;
        Ok(Resolved { grid, report, view })
    }

    /// **Rule 6, geometry (estimator v2).** A model with `node_geom`
    /// ([`crate::ModelMetadata::node_geom`]) gets each object's [`super::ObjectInput::size`] in
    /// model units ([`crate::ModelMetadata::size_to_model`]) and a flag on the moved object
    /// (rule 2's object, flagged even when it is the scene's only object; none when it is not in
    /// the scene); any other model is fed exactly as before (`None`).
    pub(super) fn geometry(
        &self,
        scene: &SceneInput<'_>,
        moved: MovedNode,
        view: FrameView,
    ) -> Option<Vec<NodeGeom>> {
        let meta = self.estimator.metadata();
        meta.node_geom.then(|| {
            scene
                .objects
                .iter()
                .enumerate()
                .map(|(i, o)| {
                    let [w, h] =
                        meta.size_to_model([view.scale * o.size[0], view.scale * o.size[1]]);
                    [w, h, if Some(i) == moved.index { 1.0 } else { 0.0 }]
                })
                .collect()
        })
    }

    /// Runs every relation step in order: rule 7 scales its mixture, rule 8 reads its
    /// attention; `among` is rule 4's objects for each step.
    pub(super) fn run_steps(
        &self,
        session: &mut Session<'_>,
        relations: &[RelationInput<'_>],
        texts: &[StepTexts],
        among: &[Option<Vec<usize>>],
        moved: MovedNode,
        options: &PlacementOptions,
    ) -> Result<Vec<PlacedStep>, PipelineError> {
        let mut steps = Vec::with_capacity(relations.len());
        for (((ref_emb, pred_emb), among), r) in texts.iter().zip(among).zip(relations) {
            let among = among.as_deref();
            let embeddings = StepEmbeddings { ref_emb: &ref_emb[..], pred_emb: &pred_emb[..] };
            let scale = self.calibration_scale(r.predicate, options);
            let rec = session.step_calibrated(embeddings, among, scale)?;
            let (attended, log_w) = attention(&rec.outputs.log_w, moved, among);
            steps.push(PlacedStep {
                outputs: rec.outputs.clone(),
                attended,
                attended_weight: log_w.exp(),
                elapsed: rec.elapsed,
            });
        }
        Ok(steps)
    }

    /// **Rule 7, calibration.** Each step's kappa, mu_d and sigma_d are multiplied by the
    /// model's calibration factors for the step's predicate ([`Pipeline::calibration`], read
    /// from `<stem>.calibration.json` beside the model by [`Pipeline::load`];
    /// [`Session::step_calibrated`]); no file, every factor 1
    /// ([`PlacementOptions::calibrated`]). The network's outputs and its state are unchanged.
    pub(super) fn calibration_scale(
        &self,
        predicate: Predicate,
        options: &PlacementOptions,
    ) -> StepScale {
        if options.calibrated { self.calibration.scale(predicate) } else { StepScale::ONE }
    }

    /// **Rule 11, containment**, and the goal search. With
    /// [`PlacementOptions::containment`], the goal of an instruction with an "in" relation is
    /// searched first on the grid restricted to the first "in" step's attended object
    /// ([`Grid::within`], same cell pitch); when the footprint fits nowhere there, on the whole
    /// workspace.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn containment(
        &self,
        session: &Session<'_>,
        relations: &[RelationInput<'_>],
        steps: &[PlacedStep],
        boxes: &[Aabb],
        frame: &Resolved,
        obstacles: &Obstacles,
        workspace: Aabb,
        options: &PlacementOptions,
    ) -> Result<Searched, PipelineError> {
        let search = GroundOptions {
            grid: frame.grid,
            mask: Some(obstacles.mask.clone()),
            top_k: options.top_k,
            // In metres on the table; a scaled scene's candidates keep their relative spacing.
            min_separation: options.min_separation / frame.view.scale,
            threads: options.threads,
            entropy: options.entropy,
        };
        let (footprint, report) = (obstacles.footprint, frame.report);
        let no_cell = |e: RuntimeError| match e {
            RuntimeError::Argmax(ArgmaxError::NoFeasibleCell) => {
                PipelineError::NoFreeCell { footprint }
            }
            RuntimeError::Argmax(ArgmaxError::ZeroDensity) => {
                PipelineError::ZeroDensity { workspace, report }
            }
            other => PipelineError::Runtime(other),
        };
        let container = relations
            .iter()
            .zip(steps)
            .find(|(r, _)| r.predicate == Predicate::In)
            .map(|(_, s)| boxes[s.attended]);
        if options.containment
            && let Some(inside) = container.and_then(|b| frame.grid.within(b))
        {
            let inner = GroundOptions { grid: inside, ..search.clone() };
            match session.ground(&inner) {
                Ok(grounding) => return Ok(Searched { grounding, grid: inside, contained: true }),
                // The footprint fits nowhere in the container: the best place on the table.
                Err(RuntimeError::Argmax(ArgmaxError::NoFeasibleCell)) => {}
                Err(e) => return Err(no_cell(e)),
            }
        }
        let grounding = session.ground(&search).map_err(no_cell)?;
        Ok(Searched { grounding, grid: search.grid, contained: false })
    }
}

impl Pipeline {
    /// **Rule 9, stated distances and "between".** A step whose relation states a distance
    /// ([`RelationInput::distance`]) has its mixture moved to that gap ([`language::stated`]);
    /// the point it names beside the attended object must lie in the workspace. A "between"
    /// pair's two steps become one component on each attended object, facing the other, at the
    /// middle of the gap between their footprints ([`language::between`]); the two must be
    /// different objects with room for the footprint between them.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn language(
        &self,
        session: &mut Session<'_>,
        scene: &SceneInput<'_>,
        boxes: &[Aabb],
        relations: &[RelationInput<'_>],
        steps: &[PlacedStep],
        footprint: Vector,
    ) -> Result<(), PipelineError> {
        let size_of = |c: Point| boxes.iter().find(|b| b.center() == c).map(Aabb::size);
        for (k, r) in relations.iter().enumerate() {
            let Some(d) = r.distance else { continue };
            let a = steps[k].attended;
            if !language::within(
                &scene.workspace,
                boxes[a].center(),
                boxes[a].size(),
                r.predicate,
                d,
                footprint,
            ) {
                return Err(PipelineError::DistanceOffTable {
                    reference: r.reference.to_string(),
                    predicate: r.predicate,
                    metres: d.metres,
                    ring: d.ring,
                });
            }
            let step = &session.steps()[k].mixture;
            let m = language::stated(step, r.predicate, d, footprint, &size_of)
                .map_err(|e| PipelineError::Geometry(e.to_string()))?;
            session.set_mixture(k, m)?;
        }
        for k in between_pairs(relations) {
            let (a, b) = (steps[k].attended, steps[k + 1].attended);
            let (first, second) = (relations[k].reference, relations[k + 1].reference);
            let no_room = || PipelineError::NoGap {
                first: first.to_string(),
                second: second.to_string(),
                same: a == b,
            };
            if a == b {
                return Err(no_room());
            }
            let (ma, mb) =
                language::between(&boxes[a], &boxes[b], footprint).ok_or_else(no_room)?;
            session.set_mixture(k, ma)?;
            session.set_mixture(k + 1, mb)?;
        }
        Ok(())
    }
}

/// One pick as the pipeline resolved it, for `--json` (which objects were considered).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PickRecord {
    /// The relation whose reference was picked, or `None` for the moved object.
    pub relation: Option<usize>,
    /// The phrase.
    pub phrase: String,
    /// The pick, in words.
    pub pick: String,
    /// The ids of the objects the phrase names.
    pub candidates: Vec<u32>,
    /// The ids the pick kept (one, unless nothing separates them).
    pub chosen: Vec<u32>,
}

impl PickRecord {
    fn new(
        relation: Option<usize>,
        phrase: &str,
        pick: &Pick<'_>,
        scene: &SceneInput<'_>,
        candidates: &[usize],
        chosen: &[usize],
    ) -> Self {
        let ids = |v: &[usize]| v.iter().map(|&i| scene.objects[i].id).collect();
        PickRecord {
            relation,
            phrase: phrase.to_string(),
            pick: pick.to_string(),
            candidates: ids(candidates),
            chosen: ids(chosen),
        }
    }
}

/// The moved footprint: the one given, else the moved object's box, else a point (the robot
/// moving itself is not on the table).
pub(super) fn footprint(scene: &SceneInput<'_>, moved: &Moved<'_>, node: MovedNode) -> Vector {
    match (moved.footprint, node.index) {
        (Some(f), _) => f,
        (None, Some(i)) => Vector::new(scene.objects[i].size[0], scene.objects[i].size[1]),
        (None, None) => Vector::new(0.0, 0.0),
    }
}

/// The reference and predicate embeddings of one relation step.
pub(super) type StepTexts = (Arc<[f32]>, Arc<[f32]>);

/// **Rule 4, pinned references.** A step whose reference phrase rule 3 matched to one label
/// text keeps only the objects with that label in its mixture ([`Session::step_among`];
/// twins included, the moved object out), whether or not the caller embedded the phrase; the
/// network runs on every node and its state is its own
/// ([`PlacementOptions::pinned_references`]). When rule 1 hid some labelled object (`hidden`),
/// every other step keeps the objects that may be named. Returns each step's kept nodes,
/// `None` for all.
pub(super) fn pinned_references(
    scene: &SceneInput<'_>,
    canonical: &[Option<&str>],
    moved: MovedNode,
    options: &PlacementOptions,
    hidden: bool,
) -> Vec<Option<Vec<usize>>> {
    let keep = |i: usize, c: Option<&str>| {
        Some(i) != moved.excluded
            && match c {
                Some(c) => scene.objects[i].label == Some(c),
                None => scene.objects[i].label.is_some(),
            }
    };
    canonical
        .iter()
        .map(|canon| match canon.filter(|_| options.pinned_references) {
            Some(c) => Some((0..scene.objects.len()).filter(|&i| keep(i, Some(c))).collect()),
            // Objects rule 1 hides are never attended.
            None if hidden => Some((0..scene.objects.len()).filter(|&i| keep(i, None)).collect()),
            None => None,
        })
        .collect()
}

/// **Rule 8, attention.** A step attends to the object with the largest weight among rule 4's
/// objects, the moved object left out; the first of equal maxima wins. Returns the node and
/// its log-weight.
pub(super) fn attention(log_w: &[f32], moved: MovedNode, among: Option<&[usize]>) -> (usize, f32) {
    log_w
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| Some(*i) != moved.excluded && among.is_none_or(|a| a.contains(i)))
        .fold((0, f32::NEG_INFINITY), |b, (i, w)| if w > b.1 { (i, w) } else { b })
}

/// **Rule 10, obstacles.** The goal keeps the moved footprint (the given one, else the moved
/// object's box, else a point for a robot moving itself) inside the workspace and clear of
/// every other object's box, except the objects attended by a relation that enters its
/// reference ([`Predicate::enters_reference`]: "in", "center").
pub(super) fn obstacles(
    scene: &SceneInput<'_>,
    boxes: &[Aabb],
    relations: &[RelationInput<'_>],
    steps: &[PlacedStep],
    moved: &Moved<'_>,
    node: MovedNode,
) -> Result<Obstacles, PipelineError> {
    let entered: Vec<usize> = relations
        .iter()
        .zip(steps)
        .filter(|(r, _)| r.predicate.enters_reference())
        .map(|(_, s)| s.attended)
        .collect();
    let mut obstacles = Vec::new();
    let mut ids = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        if Some(i) == node.index || entered.contains(&i) {
            continue;
        }
        obstacles.push(boxes[i]);
        ids.push(o.id);
    }
    let footprint = footprint(scene, moved, node);
    let mask = PlacementMask::new(footprint, true, &obstacles)
        .map_err(|e| PipelineError::Geometry(e.to_string()))?;
    Ok(Obstacles { mask, ids, footprint })
}
