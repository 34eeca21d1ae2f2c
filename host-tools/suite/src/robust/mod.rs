//! The robustness suite (docs/guides/benchmark.md, "Robustness suite"): the suite's test episodes as
//! perception delivers them. Every perturbation rule lives here.
//!
//! A perturbed episode is a pair: `seen`, what the grounder is given, and `truth`, what it is
//! scored against. Perception noise (centre and size jitter, synonym labels, detector labels)
//! changes `seen`
//! only; changes of the world itself (extra objects, a crowded table, another workspace size
//! or origin, a table edge next to the goal) change both. The gold parse, the checks and the
//! goal are never perturbed, so the `oracle` grounder (the goal) measures each variant's
//! ceiling.
//!
//! Draws come from the suite's [`Rng`] with a stream per variant and task, seeded by the
//! episode's own seed, and every level of a variant reads the same draws (the jitter at 2 cm
//! is the jitter at 1 cm doubled; the third distractor joins the first two), so the curves
//! over a variant's levels compare like with like.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::OnceLock;

use indicatif::ProgressBar;
use lingo_core::{Aabb, Point, Vector};
use rayon::prelude::*;
use serde::Serialize;

use crate::check::score_placement;
use crate::episode::Episode;
use crate::generate::SHAPE_SIZE;
use crate::grounder::Grounder;
use crate::rng::Rng;
use crate::scene_file::{SceneFileError, SceneObjectEntry, Workspace};
use crate::vocab::{SHAPES, all_colors, synonyms};

/// Free space kept around an added object (the generators' gap).
pub const GAP: f32 = 0.01;
/// Placement tries per added object before the object is given up.
const TRIES: usize = 400;
/// A jittered size never drops below this fraction of the true size.
const MIN_SIZE_FRACTION: f32 = 0.2;

/// One kind of perturbation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Every box centre seen with Gaussian noise of sigma `level` metres per axis.
    Jitter,
    /// Every box size seen scaled by 1 + N(0, `level`) per axis.
    Size,
    /// `level` extra objects on the table (distinct new labels), seen and real.
    Distractors,
    /// Each colour or shape word of the seen labels swapped for a synonym with chance `level`.
    Synonyms,
    /// Objects added until the table holds `level` (0: as generated).
    Crowd,
    /// The workspace `level` metres wide (half as deep) with its corner at the origin.
    Workspace,
    /// The whole episode drawn `level` times its size (workspace, objects, goal and stated
    /// distances, about the origin): a shelf at 0.25, a room at 5, yards at 20 and 50. Scored
    /// in the table's frame (the goal divided by `level`, against the episode as generated),
    /// so "close" means close in proportion to the scene.
    Scale,
    /// The whole table moved `level` metres in a random direction.
    Origin,
    /// The table edge cut `level` metres beyond the goal on each side a relation points to
    /// (1 m leaves the 1 m table uncut: a cut never grows the table).
    Edge,
    /// Absent references: at level 1 the first reference's shape word becomes another shape,
    /// seen and real, so that the instruction names an object the scene lacks; success is a
    /// refusal. Level 0 is the same episodes unchanged (refusals there are of present objects).
    Absent,
    /// Detector labels: at level 1 each object whose label ends in a class of a common
    /// detector (lingo-encoders' `detectors`: COCO, LVIS, Objects365, Open Images, by the class
    /// name or one of the dataset's synonyms for it) is seen labelled as one such detector
    /// prints that class ("frypan" as LVIS's "frying_pan", "red cup" as COCO's "cup"), when no
    /// other object of the scene ends in the same class; the instruction keeps its words.
    Detector,
}

impl Variant {
    /// Every variant, in the order of the table.
    pub const ALL: [Variant; 11] = [
        Variant::Jitter,
        Variant::Size,
        Variant::Distractors,
        Variant::Synonyms,
        Variant::Crowd,
        Variant::Workspace,
        Variant::Scale,
        Variant::Origin,
        Variant::Edge,
        Variant::Absent,
        Variant::Detector,
    ];

    /// The variant's name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Jitter => "jitter",
            Variant::Size => "size",
            Variant::Distractors => "distractors",
            Variant::Synonyms => "synonyms",
            Variant::Crowd => "crowd",
            Variant::Workspace => "workspace",
            Variant::Scale => "scale",
            Variant::Origin => "origin",
            Variant::Edge => "edge",
            Variant::Absent => "absent",
            Variant::Detector => "detector",
        }
    }

    /// The variant with this name.
    pub fn from_name(name: &str) -> Option<Variant> {
        Variant::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The error for an unknown variant name: it lists the known ones.
    pub fn unknown(name: &str) -> UnknownVariant {
        UnknownVariant { name: name.to_string() }
    }

    /// The levels the suite measures, from the clean (or mildest) setting up.
    pub fn levels(self) -> &'static [f32] {
        match self {
            Variant::Jitter => &[0.0, 0.005, 0.01, 0.02],
            Variant::Size => &[0.0, 0.1, 0.2, 0.3],
            Variant::Distractors => &[0.0, 1.0, 2.0, 3.0],
            Variant::Synonyms => &[0.0, 0.5, 1.0],
            Variant::Crowd => &[0.0, 12.0, 16.0, 20.0, 24.0],
            Variant::Workspace => &[0.5, 1.0, 2.0, 3.0],
            Variant::Scale => &[1.0, 0.25, 5.0, 20.0, 50.0],
            Variant::Origin => &[0.0, 0.25, 0.5, 1.0, 2.0],
            Variant::Edge => &[1.0, 0.2, 0.1, 0.05, 0.02, 0.01, 0.0],
            Variant::Absent | Variant::Detector => &[0.0, 1.0],
        }
    }

    /// What a level counts, for axis labels.
    pub fn unit(self) -> &'static str {
        match self {
            Variant::Jitter => "centre sigma (m)",
            Variant::Size => "relative size sigma",
            Variant::Distractors => "extra objects",
            Variant::Synonyms => "swap chance per word",
            Variant::Crowd => "objects on the table",
            Variant::Workspace => "workspace width (m)",
            Variant::Scale => "scene scale (times the table)",
            Variant::Origin => "origin shift (m)",
            Variant::Edge => "strip beyond the goal (m)",
            Variant::Absent => "reference absent (0 present, 1 absent)",
            Variant::Detector => "labels (0 as generated, 1 detector class names)",
        }
    }

    /// A level as the table prints it.
    pub fn show(self, level: f32) -> String {
        match self {
            Variant::Jitter => format!("{} cm", level * 100.0),
            Variant::Size => format!("{:.0}%", level * 100.0),
            Variant::Distractors | Variant::Crowd if level == 0.0 => "none".into(),
            Variant::Distractors | Variant::Crowd => format!("{level}"),
            Variant::Synonyms => format!("p={level}"),
            Variant::Workspace | Variant::Origin => format!("{level} m"),
            Variant::Scale => format!("x{level}"),
            Variant::Edge if level >= 1.0 => "uncut".into(),
            Variant::Edge => format!("{} cm", level * 100.0),
            Variant::Absent if level > 0.0 => "absent".into(),
            Variant::Absent => "present".into(),
            Variant::Detector if level > 0.0 => "detector".into(),
            Variant::Detector => "as generated".into(),
        }
    }
}

/// A variant name that is not one of [`Variant::ALL`] ([`Variant::unknown`]); its message
/// lists the known ones.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct UnknownVariant {
    /// The name given.
    pub name: String,
}

impl fmt::Display for UnknownVariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let known: Vec<&str> = Variant::ALL.iter().map(|v| v.name()).collect();
        write!(f, "unknown variant '{}'; known variants: {}", self.name, known.join(", "))
    }
}

impl std::error::Error for UnknownVariant {}

/// Why [`perturb`] gave no episode.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PerturbError {
    /// The level is NaN, infinite or negative.
    Level {
        /// The variant asked for.
        variant: Variant,
        /// The level given.
        level: f32,
    },
    /// The perturbed scene breaks a rule of the scene file (a bug of the variant's rule).
    Scene(SceneFileError),
}

impl fmt::Display for PerturbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PerturbError::Level { variant, level } => {
                write!(f, "level {level} of {} must be finite and non-negative", variant.name())
            }
            PerturbError::Scene(e) => write!(f, "the perturbed scene is invalid: {e}"),
        }
    }
}

impl std::error::Error for PerturbError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PerturbError::Level { .. } => None,
            PerturbError::Scene(e) => e.source(),
        }
    }
}

impl From<SceneFileError> for PerturbError {
    fn from(e: SceneFileError) -> Self {
        PerturbError::Scene(e)
    }
}

/// Whether `variant` can change `ep`: the edge variant needs a directional relation to point
/// at an edge; every other variant applies to every episode.
pub fn applies(variant: Variant, ep: &Episode) -> bool {
    match variant {
        Variant::Edge => ep.parse.iter().any(|p| p.predicate.is_directional()),
        Variant::Absent => absent_shape(ep).is_some(),
        Variant::Detector => detector_names(ep).iter().any(Option::is_some),
        _ => true,
    }
}

/// The independent check of the absent variant: the first reference's label is "colour
/// shape" with a shape of [`SHAPES`], it is not the moved object, and no other object has that
/// shape word, so that once its shape changes no object of the scene carries the shape the
/// instruction names. Returns the reference's index and its shape.
fn absent_shape(ep: &Episode) -> Option<(usize, &'static str)> {
    let id = ep.parse.first()?.reference_id;
    let i = ep.scene.objects.iter().position(|o| o.id == id)?;
    let shape = ep.scene.objects[i].label.rsplit(' ').next()?;
    let shape = SHAPES.iter().copied().find(|s| *s == shape)?;
    let lone =
        ep.scene.objects.iter().all(|o| o.id == id || o.label.rsplit(' ').next() != Some(shape));
    (id != ep.target && lone).then_some((i, shape))
}

/// The absent variant's change: the first reference's shape word swapped for another shape.
fn absent_reference(ep: &mut Episode, rng: &mut Rng) {
    let Some((i, shape)) = absent_shape(ep) else { return };
    let others: Vec<&str> = SHAPES.iter().copied().filter(|s| *s != shape).collect();
    let Some(new) = rng.choose(&others).copied() else { return };
    let label = &mut ep.scene.objects[i].label;
    *label = format!("{} {new}", &label[..label.len() - shape.len()].trim_end());
}

/// One episode under a perturbation: what the grounder sees and what it is scored against.
#[derive(Clone, Debug, PartialEq)]
pub struct Perturbed {
    /// The true episode (real changes only).
    pub truth: Episode,
    /// The episode the grounder is given (real changes and perception noise).
    pub seen: Episode,
    /// How many times `truth`'s size `seen` is drawn (1 but for [`Variant::Scale`]): a goal
    /// is scored against `truth` divided by it.
    pub scale: f32,
}

/// Applies `variant` at `level` to `ep`. Deterministic in the episode's seed and task.
pub fn perturb(ep: &Episode, variant: Variant, level: f32) -> Result<Perturbed, PerturbError> {
    if !level.is_finite() || level < 0.0 {
        return Err(PerturbError::Level { variant, level });
    }
    let mut rng = Rng::new(ep.seed, &format!("robust-{}-{}", variant.name(), ep.task));
    let mut truth = ep.clone();
    let mut seen_noise: Option<Episode> = None;
    let mut scale = 1.0;
    match variant {
        Variant::Jitter => seen_noise = Some(jitter_centres(ep, &mut rng, level)),
        Variant::Size => seen_noise = Some(jitter_sizes(ep, &mut rng, level)),
        Variant::Synonyms => seen_noise = Some(synonym_labels(ep, &mut rng, level)),
        Variant::Distractors => add_objects(&mut truth, &mut rng, level as usize),
        Variant::Crowd => {
            let extra = (level as usize).saturating_sub(ep.scene.objects.len());
            add_objects(&mut truth, &mut rng, extra);
        }
        Variant::Workspace => resize_workspace(&mut truth, &mut rng, level),
        Variant::Scale if level > 0.0 => {
            seen_noise = Some(scaled(ep, level));
            scale = level;
        }
        Variant::Scale => return Err(PerturbError::Level { variant, level }),
        Variant::Origin => {
            let angle = rng.unit() * std::f64::consts::TAU;
            let d = f64::from(level);
            translate(&mut truth, Vector::new((d * angle.cos()) as f32, (d * angle.sin()) as f32));
        }
        Variant::Edge => cut_edges(&mut truth, level),
        Variant::Absent if level > 0.0 => absent_reference(&mut truth, &mut rng),
        Variant::Absent => {}
        Variant::Detector if level > 0.0 => seen_noise = Some(detector_labels(ep, &mut rng)),
        Variant::Detector => {}
    }
    let seen = seen_noise.unwrap_or_else(|| truth.clone());
    truth.scene.validate()?;
    seen.scene.validate()?;
    Ok(Perturbed { truth, seen, scale })
}

/// `ep` drawn `k` times its size about the origin: workspace, objects, goal and the gold
/// parse's stated distances.
fn scaled(ep: &Episode, k: f32) -> Episode {
    let mut out = ep.clone();
    let ws = workspace(ep);
    let map = |p: [f32; 2]| [p[0] * k, p[1] * k];
    for o in &mut out.scene.objects {
        o.center = map(o.center);
        o.size = map(o.size);
    }
    out.goal = map(ep.goal);
    out.scene.workspace =
        Workspace { min: map([ws.min().x, ws.min().y]), max: map([ws.max().x, ws.max().y]) };
    for s in &mut out.parse {
        if let Some(d) = &mut s.distance {
            d.metres *= k;
        }
    }
    out
}

/// A standard normal draw (Box-Muller; two uniforms per draw, so the stream stays aligned).
pub fn normal(rng: &mut Rng) -> f32 {
    let u1 = 1.0 - rng.unit();
    let u2 = rng.unit();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// The workspace of an episode as a box.
fn workspace(ep: &Episode) -> Aabb {
    ep.scene.workspace_box().unwrap_or_else(|_| lingo_core::default_workspace())
}

/// Centres moved by N(0, sigma) per axis, kept inside the workspace.
fn jitter_centres(ep: &Episode, rng: &mut Rng, sigma: f32) -> Episode {
    let ws = workspace(ep);
    let mut seen = ep.clone();
    for o in &mut seen.scene.objects {
        let (zx, zy) = (normal(rng), normal(rng));
        o.center = [
            (o.center[0] + sigma * zx).clamp(ws.min().x, ws.max().x),
            (o.center[1] + sigma * zy).clamp(ws.min().y, ws.max().y),
        ];
    }
    seen
}

/// Sizes scaled by 1 + N(0, rel) per axis, at least [`MIN_SIZE_FRACTION`] of the truth.
fn jitter_sizes(ep: &Episode, rng: &mut Rng, rel: f32) -> Episode {
    let mut seen = ep.clone();
    for o in &mut seen.scene.objects {
        for s in &mut o.size {
            *s *= (1.0 + rel * normal(rng)).max(MIN_SIZE_FRACTION);
        }
    }
    seen
}

/// A detector and a class name as it prints it.
type Printed = (&'static str, &'static str);

/// The detectors' classes by key (lingo-encoders' `lexicon::label_words` of a class name or of
/// one of its dataset's other names for it), each with the (detector, class name as printed)
/// pairs that name it, in the list's order.
fn detector_classes() -> &'static BTreeMap<String, Vec<Printed>> {
    static CLASSES: OnceLock<BTreeMap<String, Vec<Printed>>> = OnceLock::new();
    CLASSES.get_or_init(|| {
        let mut out: BTreeMap<String, Vec<Printed>> = BTreeMap::new();
        let list = lingo_encoders::detectors::classes()
            .expect("models/detector-classes.tsv is well formed (lingo-encoders' tests read it)");
        for c in list {
            for name in std::iter::once(c.name).chain(c.others.iter().copied()) {
                let key = lingo_encoders::lexicon::label_words(name);
                let names = out.entry(key).or_default();
                if !names.contains(&(c.detector, c.name)) {
                    names.push((c.detector, c.name));
                }
            }
        }
        out
    })
}

/// Per object of `ep`: the detector class its label ends in (the longest run of its last
/// words that is a class key), unless another object's label ends in the same class, with the
/// names the detectors print for it.
fn detector_names(ep: &Episode) -> Vec<Option<&'static [Printed]>> {
    let classes = detector_classes();
    let keyed: Vec<Option<(&String, &Vec<Printed>)>> = ep
        .scene
        .objects
        .iter()
        .map(|o| {
            let words = lingo_encoders::lexicon::label_words(&o.label);
            let words: Vec<&str> = words.split(' ').collect();
            (0..words.len()).find_map(|start| classes.get_key_value(&words[start..].join(" ")))
        })
        .collect();
    keyed
        .iter()
        .map(|k| {
            let (key, names) = (*k)?;
            let alone =
                keyed.iter().filter(|o| o.map(|(other, _)| other) == Some(key)).count() == 1;
            alone.then_some(names.as_slice())
        })
        .collect()
}

/// Seen labels as a detector prints them (see [`Variant::Detector`]): for each object with a
/// detector class, one of the detectors that list it, drawn, and the class name it prints.
fn detector_labels(ep: &Episode, rng: &mut Rng) -> Episode {
    let mut seen = ep.clone();
    for (o, names) in seen.scene.objects.iter_mut().zip(detector_names(ep)) {
        // A draw for every object, so that the draws do not depend on which objects change.
        let pick = rng.unit();
        if let Some(names) = names {
            let i = ((pick * names.len() as f64) as usize).min(names.len() - 1);
            o.label = names[i].1.to_string();
        }
    }
    seen
}

/// Seen labels with each word that has synonyms (vocab::SYNONYMS) swapped with chance `p`; the
/// instruction and the parse keep their words.
fn synonym_labels(ep: &Episode, rng: &mut Rng, p: f32) -> Episode {
    let mut seen = ep.clone();
    for o in &mut seen.scene.objects {
        let words: Vec<String> = o
            .label
            .split(' ')
            .map(|w| {
                let options = synonyms(w);
                // Both draws are made for every such word whatever `p`, so levels nest.
                let u = rng.unit();
                let pick = rng.int(0, options.len().saturating_sub(1));
                match options.get(pick) {
                    Some(s) if u < f64::from(p) => (*s).to_string(),
                    _ => w.to_string(),
                }
            })
            .collect();
        o.label = words.join(" ");
    }
    seen
}

/// Adds up to `k` 4 cm shapes with labels new to the scene, each inside the workspace, `GAP`
/// clear of every object and of the goal's footprint (so the episode stays feasible), at a
/// random place in the file order. Fewer are added when the table has no room.
fn add_objects(ep: &mut Episode, rng: &mut Rng, k: usize) {
    let ws = workspace(ep);
    let goal_fp = ep.scene.object(ep.target).and_then(|t| {
        Aabb::from_center_size(
            Point::new(ep.goal[0], ep.goal[1]),
            Vector::new(t.size[0], t.size[1]),
        )
        .ok()
    });
    let size = Vector::new(SHAPE_SIZE, SHAPE_SIZE);
    let h = size * 0.5;
    let room = k.min(lingo_core::MAX_OBJECTS.saturating_sub(ep.scene.objects.len()));
    for _ in 0..room {
        let taken: Vec<&str> = ep.scene.objects.iter().map(|o| o.label.as_str()).collect();
        let labels: Vec<String> = all_colors()
            .iter()
            .flat_map(|c| SHAPES.iter().map(move |s| format!("{c} {s}")))
            .filter(|l| !taken.contains(&l.as_str()))
            .collect();
        let Some(label) = rng.choose(&labels).cloned() else {
            return;
        };
        let mut placed = None;
        for _ in 0..TRIES {
            let c = Point::new(
                rng.range(ws.min().x + h.x, ws.max().x - h.x),
                rng.range(ws.min().y + h.y, ws.max().y - h.y),
            );
            let Ok(b) = Aabb::from_center_size(c, size) else {
                continue;
            };
            let grown = b.inflate(Vector::new(GAP, GAP));
            let clear = ep
                .scene
                .objects
                .iter()
                .filter_map(|o| o.bbox().ok())
                .chain(goal_fp)
                .all(|o| !grown.overlaps(&o));
            if clear {
                placed = Some(c);
                break;
            }
        }
        let Some(c) = placed else { return };
        let id = ep.scene.objects.iter().map(|o| o.id + 1).max().unwrap_or(0);
        let at = rng.int(0, ep.scene.objects.len());
        ep.scene.objects.insert(
            at,
            SceneObjectEntry {
                id,
                label,
                center: [c.x, c.y],
                size: [size.x, size.y],
                feature: None,
                score: None,
            },
        );
    }
}

/// Moves every object, the goal and the workspace by `d`.
fn translate(ep: &mut Episode, d: Vector) {
    let ws = &mut ep.scene.workspace;
    *ws = Workspace {
        min: [ws.min[0] + d.x, ws.min[1] + d.y],
        max: [ws.max[0] + d.x, ws.max[1] + d.y],
    };
    for o in &mut ep.scene.objects {
        o.center = [o.center[0] + d.x, o.center[1] + d.y];
    }
    ep.goal = [ep.goal[0] + d.x, ep.goal[1] + d.y];
}

/// A `width` x `width / 2` workspace with its corner at the origin. A wider table holds the
/// generated one at a random place; a narrower one holds it scaled by width / 1 m, sizes and
/// goal included (distances shrink with it, so close, far and center checks may no longer
/// hold at the goal: the oracle shows how often).
fn resize_workspace(ep: &mut Episode, rng: &mut Rng, width: f32) {
    let ws = workspace(ep);
    let (w0, h0) = (ws.size().x, ws.size().y);
    let (w, h) = (width, width * 0.5);
    let s = (w / w0).min(h / h0).min(1.0);
    let free = Vector::new(w - w0 * s, h - h0 * s);
    let off = Vector::new(rng.range(0.0, free.x.max(0.0)), rng.range(0.0, free.y.max(0.0)));
    let map = |p: [f32; 2]| [(p[0] - ws.min().x) * s + off.x, (p[1] - ws.min().y) * s + off.y];
    for o in &mut ep.scene.objects {
        o.center = map(o.center);
        o.size = [o.size[0] * s, o.size[1] * s];
    }
    ep.goal = map(ep.goal);
    ep.scene.workspace = Workspace { min: [0.0, 0.0], max: [w, h] };
}

/// Moves the table edge on each side a directional relation points to, to `strip` metres
/// beyond the goal's footprint (or beyond the farthest reference or the moved object, when
/// one lies further out); objects no longer wholly on the table are removed, unless named.
fn cut_edges(ep: &mut Episode, strip: f32) {
    let ws = workspace(ep);
    let Some(target) = ep.scene.object(ep.target) else {
        return;
    };
    let Ok(goal) = Aabb::from_center_size(
        Point::new(ep.goal[0], ep.goal[1]),
        Vector::new(target.size[0], target.size[1]),
    ) else {
        return;
    };
    let named: Vec<u32> = std::iter::once(ep.target)
        .chain(ep.parse.iter().map(|p| p.reference_id))
        .chain(ep.checks.iter().flat_map(|c| c.references.iter().copied()))
        .collect();
    let kept: Vec<Aabb> = ep
        .scene
        .objects
        .iter()
        .filter(|o| named.contains(&o.id))
        .filter_map(|o| o.bbox().ok())
        .chain([goal])
        .collect();
    let lo = |f: fn(&Aabb) -> f32| kept.iter().map(f).fold(f32::INFINITY, f32::min);
    let hi = |f: fn(&Aabb) -> f32| kept.iter().map(f).fold(f32::NEG_INFINITY, f32::max);
    let (mut min, mut max) = (ws.min(), ws.max());
    for v in ep.parse.iter().filter_map(|p| p.predicate.direction()) {
        if v.x < 0.0 {
            min.x = min.x.max(lo(|b| b.min().x) - strip);
        } else if v.x > 0.0 {
            max.x = max.x.min(hi(|b| b.max().x) + strip);
        }
        if v.y < 0.0 {
            min.y = min.y.max(lo(|b| b.min().y) - strip);
        } else if v.y > 0.0 {
            max.y = max.y.min(hi(|b| b.max().y) + strip);
        }
    }
    let Ok(table) = Aabb::new(min, max) else {
        return;
    };
    ep.scene
        .objects
        .retain(|o| named.contains(&o.id) || o.bbox().is_ok_and(|b| table.contains_box(&b)));
    ep.scene.workspace = Workspace { min: [min.x, min.y], max: [max.x, max.y] };
}

/// The scores of one grounder on one variant at one level.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LevelResult {
    /// The variant.
    pub variant: Variant,
    /// The level (the variant's unit).
    pub level: f32,
    /// The grounder's name.
    pub grounder: String,
    /// Episodes.
    pub episodes: usize,
    /// Mean episode score against the truth, 0-100 (failures score 0).
    pub score: f64,
    /// Share of episodes with every check satisfied, 0-100.
    pub success: f64,
    /// Episodes the grounder refused (an error, scored 0).
    pub failures: usize,
}

/// Grounds every `seen` episode and scores the goal against its `truth` (in parallel),
/// ticking `progress` once per episode.
pub fn evaluate(
    variant: Variant,
    level: f32,
    pairs: &[Perturbed],
    grounder: &dyn Grounder,
    progress: &ProgressBar,
) -> LevelResult {
    // Absent references: a refusal is the right answer, any goal the wrong one.
    let refuse = variant == Variant::Absent && level > 0.0;
    let rows: Vec<(f64, bool, bool)> = pairs
        .par_iter()
        .map(|p| {
            let r = match grounder.ground(&p.seen) {
                Ok(_) if refuse => (0.0, false, false),
                Ok(goal) => {
                    let goal = Point::new(goal.x / p.scale, goal.y / p.scale);
                    let s = score_placement(&p.truth, goal);
                    (f64::from(s.score), s.success, false)
                }
                Err(_) if refuse => (1.0, true, true),
                Err(_) => (0.0, false, true),
            };
            progress.inc(1);
            r
        })
        .collect();
    let n = rows.len().max(1) as f64;
    LevelResult {
        variant,
        level,
        grounder: grounder.name().to_string(),
        episodes: rows.len(),
        score: rows.iter().map(|r| r.0).sum::<f64>() / n * 100.0,
        success: rows.iter().filter(|r| r.1).count() as f64 / n * 100.0,
        failures: rows.iter().filter(|r| r.2).count(),
    }
}

#[cfg(test)]
mod tests;
