//! The one grounding pipeline: every front end (`lingo ground`, the benchmark's `lingo`
//! grounder, the `lingo-runtime serve` daemon) grounds through [`Pipeline::ground`], so the same
//! scene and relations give the same goal everywhere (docs/guides/runtime.md, "The grounding
//! pipeline").
//!
//! The placement rules, in the order [`Pipeline::ground`] runs them; each is one function of
//! [`rules`] and is stated once, in that function's doc comment:
//! 1. **Detector labels and features** (`Pipeline::features`, [`perception`]): labels
//!    normalised, low-scored objects and duplicate boxes obstacles only; each object's feature,
//!    or its label's encoding.
//! 2. **The moved object is never a reference** (`Pipeline::moved_object`); a pick chooses it
//!    among the objects of its name.
//! 3. **Absent means no; canonical references** (`Pipeline::canonical_references`): a
//!    reference that names no object is refused (unless [`PlacementOptions::nearest`]); a
//!    phrase the lexicon matches to one label text is embedded as that label.
//! 4. **Pinned references** (`rules::pinned_references`): such a step keeps only the objects
//!    with that label; a pick keeps the objects it chooses (`Pipeline::reference_picks`).
//! 5. **Resolution and frame** (`Pipeline::resolution`): the grid and the network's frame.
//! 6. **Geometry** (`Pipeline::geometry`): sizes and the moved flag for an estimator-v2 model.
//! 7. **Calibration** (`Pipeline::calibration_scale`): each step scaled by the model's factors.
//! 8. **Attention** (`rules::attention`): the object each step attends to.
//! 9. **Stated distances and "between"** (`Pipeline::language`): the steps' mixtures made from
//!    what the instruction says of them.
//! 10. **Obstacles** (`rules::obstacles`): the footprint and the boxes it must clear.
//! 11. **Containment** (`Pipeline::containment`): an "in" relation searched in its container
//!     first.

mod cache;
pub mod calibration;
pub mod confidence;
mod error;
pub mod language;
mod parsed;
pub mod perception;
pub mod resolution;
mod resolve;
mod rules;
mod status;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lingo_core::{Aabb, Grid, PlacementMask, Predicate, Vector};
use lingo_encoders::{EncodeError, TextEncoder, load_by_id};

pub use cache::EmbeddingCache;
pub use calibration::{Calibration, calibration_path};
pub use confidence::{ConfidenceModel, Features, confidence_path};
pub use error::{LoadError, PipelineError};
pub use language::{Pick, PickError, Side, StatedDistance};
pub use parsed::{ParseInputs, ParseMatch, moved_input, pick_input};
pub use perception::{DUPLICATE_IOU, MIN_DETECTION_SCORE, Merged, Perceived, normalise_label};
pub use resolution::{GridReport, Resolution};
pub use resolve::{
    Conflict, DEFAULT_MIN_SIMILARITY, Labels, Matching, Nearest, NoMatch, ObjectMatch, Role, Score,
    canonical, conflict,
};
pub use rules::PickRecord;

use crate::{
    EncoderSpec, Estimator, Grounding, RuntimeError, Session, StepOutputs, declared_encoder,
};

/// The environment variable that overrides the default model path.
pub const MODEL_ENV: &str = "LINGO_MODEL";

/// The shipped default model: `$LINGO_MODEL` when set, else `models/lingo-default.onnx` of the
/// checkout this binary was built from (so a fresh clone finds it from any directory).
pub fn default_model_path() -> PathBuf {
    match std::env::var_os(MODEL_ENV) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/lingo-default.onnx"),
    }
}

/// One object of the scene to ground in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectInput<'a> {
    /// Its id, unique within the scene.
    pub id: u32,
    /// Its footprint centre (x, y), scene frame, metres.
    pub center: [f32; 2],
    /// Its full footprint size (width, depth), metres; also the moved footprint when it moves.
    pub size: [f32; 2],
    /// Its label (needed when `feature` is `None`, and to name the moved object by label).
    pub label: Option<&'a str>,
    /// Its visual feature, the model's encoder dimension; `None`: the label's encoding.
    pub feature: Option<&'a [f32]>,
    /// The detector's score, 0 to 1; below [`MIN_DETECTION_SCORE`] the object is an obstacle
    /// only (rule 1). `None`: a sure object.
    pub score: Option<f32>,
}

/// The scene: the workspace and the objects in node order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneInput<'a> {
    /// The workspace the goal lies in.
    pub workspace: Aabb,
    /// The objects.
    pub objects: &'a [ObjectInput<'a>],
}

/// How the moved object is named.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObjectRef<'a> {
    /// By id.
    Id(u32),
    /// By a phrase matched to the labels ([`Labels::resolve`]); two equally good objects are an
    /// error ([`PipelineError::AmbiguousMoved`]).
    Label(&'a str),
}

/// What moves. With neither an object nor a footprint, the robot moves itself and the goal is
/// a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moved<'a> {
    /// The moved object of the scene (left out of the references and the obstacles; its box
    /// gives the footprint unless `footprint` is set).
    pub object: Option<ObjectRef<'a>>,
    /// The moved footprint (width, depth), metres, when known apart from the scene.
    pub footprint: Option<Vector>,
    /// How the object named by label is picked among the objects of that name ("the leftmost
    /// cup"; rule 2).
    pub pick: Option<Pick<'a>>,
}

/// One (reference, predicate) relation. "between A and B" is two in a row, both with
/// [`Predicate::Between`], A's and B's (rule 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelationInput<'a> {
    /// The canonical predicate (it decides the obstacle and containment rules).
    pub predicate: Predicate,
    /// The reference phrase (embedded by the pipeline unless `embeddings` is set).
    pub reference: &'a str,
    /// The reference's and the predicate's embeddings, when the caller embedded them.
    pub embeddings: Option<(&'a [f32], &'a [f32])>,
    /// A distance the instruction states (rule 9).
    pub distance: Option<StatedDistance>,
    /// How the reference is picked among the objects of its name (rule 4).
    pub pick: Option<Pick<'a>>,
}

impl<'a> RelationInput<'a> {
    /// A relation in text: the pipeline embeds the reference and [`Predicate::phrase`].
    pub fn text(predicate: Predicate, reference: &'a str) -> Self {
        RelationInput { predicate, reference, embeddings: None, distance: None, pick: None }
    }

    /// The predicate whose phrase the network sees: "between" reaches it as "close" (the
    /// network attends to each of the two objects; rule 9 makes the step's mixture).
    pub fn network_predicate(&self) -> Predicate {
        if self.predicate == Predicate::Between { Predicate::Close } else { self.predicate }
    }
}

/// How the goal is searched.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacementOptions {
    /// How the grid over the workspace is chosen (default: 1.5625 mm cells, [`resolution`]).
    pub grid: Resolution,
    /// Ranked candidates (at most lingo-core's `MAX_GOALS`; 0 for none).
    pub top_k: usize,
    /// Least distance between candidates, metres.
    pub min_separation: f32,
    /// Whether an "in" relation restricts the goal to its container first (rule 11).
    pub containment: bool,
    /// Whether the moved object is left out of the references (rule 2). Off, the network alone
    /// decides (an estimator-v2 model sees which object moves); for measuring that, not for
    /// use.
    pub exclusion: bool,
    /// Least label similarity for a phrase to name the moved object.
    pub min_similarity: f32,
    /// Whether a text reference that the lexicon matches to one label text is embedded as that
    /// label (rule 3). Off, the phrase itself is embedded; for measuring, not for use.
    pub canonical_references: bool,
    /// Whether a step whose reference the lexicon matched to one label text (rule 3) keeps only
    /// the objects with that label in its mixture (rule 4). Off, the network's attention alone
    /// weighs the objects; for measuring, not for use.
    pub pinned_references: bool,
    /// Threads for the goal search's mass pass, 0 for one per core
    /// ([`crate::GroundOptions::threads`]); the same bits for every count.
    pub threads: usize,
    /// Whether to compute the entropy ([`crate::GroundOptions::entropy`]): with `top_k` 0 and
    /// no entropy the search is the goal's alone.
    pub entropy: bool,
    /// Whether the model's calibration ([`Pipeline::calibration`]) scales each step's angle
    /// concentration, mean distance and distance spread (rule 7). Off, the mixtures are the network's own; for
    /// measuring, not for use.
    pub calibrated: bool,
    /// Whether a phrase may name the nearest object although a colour word or head noun
    /// contradicts its label, and a reference that names no object is grounded anyway (the
    /// behaviour before "absent means no", rule 3). On by default in the library, so the
    /// daemon and the benchmark keep their goals: the lexicon lacks some of the benchmark's
    /// colour and shape synonyms ("turquoise" for "cyan", "loop" for "ring"), and with the rule
    /// on the composite task drops from 93.1 to 52.0 (docs/guides/runtime.md, rule 3).
    /// `lingo ground` turns it off unless `--nearest` is given.
    pub nearest: bool,
}

impl Default for PlacementOptions {
    /// 1.5625 mm cells (640 x 320 on the default workspace), three candidates 5 cm apart,
    /// containment, exclusion and canonical references on, threshold 0.6, the entropy computed,
    /// `nearest` on (absent means no is opt-in for the library).
    fn default() -> Self {
        PlacementOptions {
            grid: Resolution::default(),
            top_k: 3,
            min_separation: 0.05,
            containment: true,
            exclusion: true,
            min_similarity: DEFAULT_MIN_SIMILARITY,
            canonical_references: true,
            pinned_references: true,
            threads: 0,
            entropy: true,
            calibrated: true,
            nearest: true,
        }
    }
}

impl PlacementOptions {
    /// How phrases are matched to labels under these options.
    pub fn matching(&self) -> Matching {
        Matching { threshold: self.min_similarity, nearest: self.nearest }
    }
}

/// One relation step as run.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedStep {
    /// The network's own outputs (all objects, the moved one included).
    pub outputs: StepOutputs,
    /// The node the step attends to (rule 8).
    pub attended: usize,
    /// The attended node's weight in the network's outputs, in [0, 1].
    pub attended_weight: f32,
    /// The tract run and the conversion.
    pub elapsed: Duration,
}

/// An instruction grounded: the goal and everything the front ends report about it.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Goal, ranked alternatives, entropy, per-step mixtures and the search's times.
    pub grounding: Grounding,
    /// The grid searched (the container's when the containment search succeeded).
    pub grid: Grid,
    /// The workspace grid chosen: cells, cell size, and whether it is coarse for the objects.
    pub resolution: GridReport,
    /// True when the goal was searched inside an "in" relation's container.
    pub contained: bool,
    /// The placement mask the goal respects.
    pub mask: PlacementMask,
    /// Ids of the objects in the mask's obstacle list.
    pub obstacles: Vec<u32>,
    /// The moved object's node, if it is in the scene.
    pub moved: Option<usize>,
    /// Per-step outputs and attention, in relation order.
    pub steps: Vec<PlacedStep>,
    /// The picks among same-named objects, as resolved (rules 2 and 4).
    pub picks: Vec<PickRecord>,
    /// Time spent embedding labels and phrases (cache lookups included).
    pub encode_time: Duration,
    /// Duplicate boxes merged before grounding (rule 1).
    pub merged: Vec<Merged>,
    /// The probability that the goal satisfies the instruction (pipeline/confidence.rs), when
    /// the model has a confidence file and the placement has ranked alternatives and entropy.
    pub confidence: Option<f32>,
}

/// A file fitted for the model that lies beside it (its calibration, its confidence model),
/// parsed by `parse`: `None` when there is none; an unreadable or refused file is a load error
/// naming it.
fn fitted_beside<T>(
    file: &Path,
    what: &str,
    parse: impl FnOnce(&str) -> Result<T, String>,
) -> Result<Option<T>, LoadError> {
    let fail =
        |m: String| LoadError { message: format!("{}: {m}", file.display()), not_found: false };
    match std::fs::read_to_string(file) {
        Ok(text) => parse(&text).map(Some).map_err(fail),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(fail(format!("cannot read the {what}: {e}"))),
    }
}

/// The estimator with the encoder its metadata names, and an embedding cache.
pub struct Pipeline {
    estimator: Estimator,
    encoder: Box<dyn TextEncoder>,
    cache: EmbeddingCache,
    load_time: Duration,
    calibration: Calibration,
    confidence: Option<ConfidenceModel>,
}

impl std::fmt::Debug for Pipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline").field("encoder", &self.encoder.id()).finish_non_exhaustive()
    }
}

impl Pipeline {
    /// Reads the model at `path`, loads the encoder its metadata names, and checks the file
    /// against it (the one way every front end loads a model).
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let start = Instant::now();
        let fail =
            |m: String| LoadError { message: format!("{}: {m}", path.display()), not_found: false };
        let bytes = std::fs::read(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                LoadError {
                    message: format!(
                        "no estimator model at {}: pass --model FILE or set {MODEL_ENV}",
                        path.display()
                    ),
                    not_found: true,
                }
            } else {
                LoadError {
                    message: format!("cannot read the model {}: {e}", path.display()),
                    not_found: false,
                }
            }
        })?;
        let (id, dim) = declared_encoder(&bytes).map_err(|e| fail(e.to_string()))?;
        let encoder = load_by_id(&id).map_err(|e| fail(e.to_string()))?;
        if encoder.dim() != dim {
            return Err(fail(format!(
                "declares encoder {id} with dimension {dim}, the encoder gives {}",
                encoder.dim()
            )));
        }
        let estimator = Estimator::from_bytes(&bytes, EncoderSpec { id: &id, dim })
            .map_err(|e| fail(e.to_string()))?;
        let mut p = Pipeline::new(estimator, encoder).map_err(|e| fail(e.to_string()))?;
        let sha = calibration::sha256_hex(&bytes);
        // Rule 7: the calibration beside the model, when there is one.
        if let Some(c) =
            fitted_beside(&calibration_path(path), "calibration", |t| Calibration::parse(t, &sha))?
        {
            p.calibration = c;
        }
        // The success probability's model beside the model, when there is one.
        p.confidence = fitted_beside(&confidence_path(path), "confidence model", |t| {
            ConfidenceModel::parse(t, &sha)
        })?;
        p.load_time = start.elapsed();
        Ok(p)
    }

    /// An estimator with an encoder already loaded; the encoder must be the one the model's
    /// metadata names.
    pub fn new(estimator: Estimator, encoder: Box<dyn TextEncoder>) -> Result<Self, RuntimeError> {
        let meta = estimator.metadata();
        if encoder.id() != meta.encoder_id {
            return Err(RuntimeError::EncoderId {
                expected: meta.encoder_id.clone(),
                found: encoder.id().to_string(),
            });
        }
        if encoder.dim() != meta.encoder_dim {
            return Err(RuntimeError::EncoderDim {
                expected: meta.encoder_dim,
                found: encoder.dim(),
            });
        }
        Ok(Pipeline {
            estimator,
            encoder,
            cache: EmbeddingCache::default(),
            load_time: Duration::ZERO,
            calibration: Calibration::IDENTITY,
            confidence: None,
        })
    }

    /// The model's calibration (rule 7): the file beside the model that [`Pipeline::load`]
    /// read, or [`Calibration::IDENTITY`] when there was none.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Replaces the calibration (`lingo bench calibrate` tries candidates this way).
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.calibration = calibration;
    }

    /// The estimator.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The text encoder.
    pub fn encoder(&self) -> &dyn TextEncoder {
        self.encoder.as_ref()
    }

    /// Time [`Pipeline::load`] took (zero for [`Pipeline::new`]).
    pub fn load_time(&self) -> Duration {
        self.load_time
    }

    /// The embedding cache (hits and misses, for the daemon's figures).
    pub fn cache(&self) -> &EmbeddingCache {
        &self.cache
    }

    /// `text` embedded with the model's encoder, through the cache; `what` names the text in
    /// the error for an empty one.
    pub fn embed(
        &self,
        text: &str,
        what: impl FnOnce() -> String,
    ) -> Result<std::sync::Arc<[f32]>, PipelineError> {
        self.cache.get_or_encode(self.encoder.as_ref(), text).map_err(|e| match e {
            EncodeError::Empty => PipelineError::EmptyText { what: what() },
            e => PipelineError::Encoder(e),
        })
    }

    /// The scene's labels as rule 1 normalises them, embedded (objects without a label, or
    /// that may not be named, get an empty label that matches nothing).
    pub fn labels(&self, scene: &SceneInput<'_>) -> Result<Labels, PipelineError> {
        perception::check_scores(scene.objects)?;
        let perceived = perception::perceive(scene, &rules::boxes(scene)?);
        let mut ids = Vec::with_capacity(scene.objects.len());
        let mut labels = Vec::with_capacity(scene.objects.len());
        let mut vectors = Vec::with_capacity(scene.objects.len());
        for (o, label) in scene.objects.iter().zip(&perceived.labels) {
            ids.push(o.id);
            match label.as_deref() {
                Some(l) => {
                    vectors
                        .push(self.embed(l, || format!("the label of object {}", o.id))?.to_vec());
                    labels.push(l.to_string());
                }
                None => {
                    vectors.push(vec![0.0; self.encoder.dim()]);
                    labels.push(String::new());
                }
            }
        }
        Ok(Labels::from_vectors(ids, labels, vectors))
    }

    /// Grounds `relations` in `scene` for `moved` under every placement rule, in the order
    /// they run (module docs; each rule is a function of [`rules`]).
    pub fn ground(
        &self,
        scene: &SceneInput<'_>,
        moved: &Moved<'_>,
        relations: &[RelationInput<'_>],
        options: &PlacementOptions,
    ) -> Result<Placement, PipelineError> {
        rules::check_inputs(scene, relations)?;
        let boxes = rules::boxes(scene)?;
        let mut picks = Vec::new();
        let encode_start = Instant::now();
        let features = self.features(scene)?;
        // Rule 1's detector labels: every later rule sees the labels that may be named.
        let perceived = perception::perceive(scene, &boxes);
        let named: Vec<ObjectInput<'_>> = scene
            .objects
            .iter()
            .zip(&perceived.labels)
            .map(|(o, l)| ObjectInput { label: l.as_deref(), ..*o })
            .collect();
        let hidden = perceived.hides_any(scene);
        let scene = &SceneInput { objects: &named, ..*scene };
        let node = self.moved_object(scene, &boxes, moved, options, &mut picks)?;
        let (canonical, texts): (Vec<_>, Vec<_>) =
            self.canonical_references(scene, relations, node, options)?.into_iter().unzip();
        let mut among = rules::pinned_references(scene, &canonical, node, options, hidden);
        self.reference_picks(scene, &boxes, relations, node, options, &mut among, &mut picks)?;
        let encode_time = encode_start.elapsed();

        let frame = self.resolution(scene, &boxes, options)?;
        let node_geom = self.geometry(scene, node, frame.view);
        let mut session = Session::with_view(
            &self.estimator,
            &boxes,
            &features,
            frame.view,
            node_geom.as_deref(),
        )?;
        if let Some(i) = node.excluded {
            session.exclude_reference(i)?;
        }
        let steps = self.run_steps(&mut session, relations, &texts, &among, node, options)?;
        let footprint = rules::footprint(scene, moved, node);
        self.language(&mut session, scene, &boxes, relations, &steps, footprint)?;
        let obstacles = rules::obstacles(scene, &boxes, relations, &steps, moved, node)?;
        let searched = self.containment(
            &session,
            relations,
            &steps,
            &boxes,
            &frame,
            &obstacles,
            scene.workspace,
            options,
        )?;
        let mut placement = Placement {
            grounding: searched.grounding,
            grid: searched.grid,
            resolution: frame.report,
            contained: searched.contained,
            mask: obstacles.mask,
            obstacles: obstacles.ids,
            moved: node.index,
            steps,
            picks,
            encode_time,
            merged: perceived.merged,
            confidence: None,
        };
        if let Some(model) = &self.confidence {
            placement.confidence = Features::of(&placement, confidence::stated(relations))
                .map(|f| model.predict(&f) as f32);
        }
        Ok(placement)
    }
}
