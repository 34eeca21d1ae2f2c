//! Episode generators: one per task family, sharing the scene drafting, goal sampling and
//! wording helpers of this file.

mod composite;
mod language;
mod packing;
mod paragon;
mod srem;

use std::fmt;

use lingo_core::{Aabb, Point, Vector};

use super::check::relation_value;
use super::episode::{Check, Episode, Metric, ParseStep};
use super::rng::Rng;
use super::task::{Colors, Split, Task};
use super::vocab::{EVAL_COLORS, SHAPES, TRAIN_COLORS};
use crate::scene_file::{SceneFile, SceneObjectEntry, Workspace};
use lingo_core::Predicate;

/// Footprint of the primitive shapes (docs/reference/lingo-space.md §9).
pub(crate) const SHAPE_SIZE: f32 = 0.04;
/// Free space kept between objects when a scene is drafted.
const GAP: f32 = 0.01;
/// How often a draft is started again before generation gives up (never reached in tests).
const ATTEMPTS: usize = 2000;

/// Why [`generate`] gave no episode.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum GenerateError {
    /// Every draft of the scene failed the task's constraints (never seen for the suite's
    /// seeds; a changed generator could reach it).
    Infeasible {
        /// The task.
        task: Task,
        /// The episode's seed.
        seed: u64,
        /// How many drafts were tried.
        attempts: usize,
    },
}

impl fmt::Display for GenerateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GenerateError::Infeasible { task, seed, attempts } => {
                write!(f, "{task}: no feasible episode for seed {seed} after {attempts} drafts")
            }
        }
    }
}

impl std::error::Error for GenerateError {}

/// Generates episode `index` of `split` for `task` from `seed` (the episode's own seed).
pub fn generate(task: Task, split: Split, index: u32, seed: u64) -> Result<Episode, GenerateError> {
    let mut rng = Rng::new(seed, task.name());
    for _ in 0..ATTEMPTS {
        let plain = |b: Option<Built>| b.map(|b| (b, None));
        let built = match task {
            Task::Language(l) => language::build(&mut rng, l, split).map(|(b, e)| (b, Some(e))),
            Task::Packing(p) => plain(packing::build(&mut rng, p, split)),
            Task::Srem(rel, c) => {
                plain(srem::build_single(&mut rng, rel, colors(c, split), srem::SREM_BUFFER))
            }
            Task::Distance(rel, c) => {
                plain(srem::build_single(&mut rng, rel, colors(c, split), srem::DISTANCE_BUFFER))
            }
            Task::CompOneStep(c) => plain(srem::build_comp_one_step(&mut rng, colors(c, split))),
            Task::ParagonSimple => plain(paragon::build_simple(&mut rng)),
            Task::ParagonCompositional => plain(paragon::build_compositional(&mut rng)),
            Task::Composite => plain(composite::build(&mut rng, split, index)),
        };
        if let Some((b, extras)) = built {
            return Ok(b.finish(&mut rng, task, split, index, seed, extras.as_ref()));
        }
    }
    Err(GenerateError::Infeasible { task, seed, attempts: ATTEMPTS })
}

/// The colour list of a task on a split.
fn colors(c: Colors, split: Split) -> &'static [&'static str] {
    match (c, split) {
        (Colors::Unseen, Split::Val | Split::Test) => &EVAL_COLORS,
        _ => &TRAIN_COLORS,
    }
}

/// A random "{colour} {shape}" label not in `taken` and whose shape is not in `avoid_shapes`.
fn shape_label(
    rng: &mut Rng,
    colors: &[&str],
    taken: &[String],
    avoid_shapes: &[&str],
) -> Option<String> {
    let mut options: Vec<String> = Vec::new();
    for c in colors {
        for s in SHAPES.iter().filter(|s| !avoid_shapes.contains(s)) {
            let l = format!("{c} {s}");
            if !taken.contains(&l) {
                options.push(l);
            }
        }
    }
    rng.choose(&options).cloned()
}

/// The shape word of a "{colour} {shape}" label.
fn shape_of(label: &str) -> &str {
    label.rsplit(' ').next().unwrap_or(label)
}

/// A scene under construction; objects keep draft indices until [`Built::finish`] gives ids.
#[derive(Clone, Debug, Default)]
struct Draft {
    labels: Vec<String>,
    boxes: Vec<Aabb>,
    /// Centres and sizes as drawn, so the file holds them exactly (a box's corners would
    /// round them).
    placed: Vec<(Point, Vector)>,
}

impl Draft {
    fn workspace() -> Aabb {
        lingo_core::default_workspace()
    }

    /// Places an object of `size` at a random free spot inside the workspace, keeping `GAP`
    /// from every object and from `keep_clear`; `None` when no spot is found.
    fn place(
        &mut self,
        rng: &mut Rng,
        label: &str,
        size: Vector,
        keep_clear: &[Aabb],
    ) -> Option<usize> {
        let ws = Draft::workspace();
        let h = size * 0.5;
        for _ in 0..200 {
            let c = Point::new(
                rng.range(ws.min().x + h.x, ws.max().x - h.x),
                rng.range(ws.min().y + h.y, ws.max().y - h.y),
            );
            let b = Aabb::from_center_size(c, size).ok()?;
            let grown = b.inflate(Vector::new(GAP, GAP));
            if self.boxes.iter().chain(keep_clear).all(|o| !grown.overlaps(o)) {
                self.labels.push(label.to_string());
                self.boxes.push(b);
                self.placed.push((c, size));
                return Some(self.boxes.len() - 1);
            }
        }
        None
    }

    /// Samples a goal for object `moved` inside `region`: the whole footprint inside the
    /// workspace, overlapping no object except `moved` itself and those in `may_overlap`, and
    /// `accept`ed.
    fn sample_goal(
        &self,
        rng: &mut Rng,
        moved: usize,
        region: Aabb,
        may_overlap: &[usize],
        accept: impl Fn(Point) -> bool,
    ) -> Option<Point> {
        let ws = Draft::workspace();
        let h = self.placed[moved].1 * 0.5;
        let (lo_x, hi_x) =
            (region.min().x.max(ws.min().x + h.x), region.max().x.min(ws.max().x - h.x));
        let (lo_y, hi_y) =
            (region.min().y.max(ws.min().y + h.y), region.max().y.min(ws.max().y - h.y));
        if lo_x >= hi_x || lo_y >= hi_y {
            return None;
        }
        for _ in 0..300 {
            let p = Point::new(rng.range(lo_x, hi_x), rng.range(lo_y, hi_y));
            if self.goal_is_free(moved, p, may_overlap) && accept(p) {
                return Some(p);
            }
        }
        None
    }

    /// True when the moved object's footprint at `p` is inside the workspace and overlaps no
    /// other object outside `may_overlap`.
    fn goal_is_free(&self, moved: usize, p: Point, may_overlap: &[usize]) -> bool {
        let Ok(b) = Aabb::from_center_size(p, self.placed[moved].1) else {
            return false;
        };
        Draft::workspace().contains_box(&b)
            && self
                .boxes
                .iter()
                .enumerate()
                .all(|(i, o)| i == moved || may_overlap.contains(&i) || !b.overlaps(o))
    }

    /// How much `rel` holds at `p` for the moved object against object `reference`.
    fn holds(
        &self,
        metric: Metric,
        rel: Predicate,
        moved: usize,
        p: Point,
        reference: usize,
        margin: f32,
    ) -> bool {
        let fp = self.placed[moved].1;
        relation_value(metric, rel, p, fp, &self.boxes[reference], margin) >= 1.0
    }
}

/// One parse step in draft indices.
#[derive(Clone, Debug)]
struct Step {
    phrase: String,
    reference: usize,
    rel: Predicate,
    /// Draft indices the check accepts (the reference, or every identical object).
    accepted: Vec<usize>,
}

/// A generated episode in draft indices.
#[derive(Clone, Debug)]
struct Built {
    draft: Draft,
    moved: usize,
    moved_phrase: String,
    steps: Vec<Step>,
    goal: Point,
    instruction: String,
    metric: Metric,
}

impl Built {
    /// Gives the objects ids in a random order (so that the file order says nothing about
    /// the roles) and assembles the episode.
    fn finish(
        self,
        rng: &mut Rng,
        task: Task,
        split: Split,
        index: u32,
        seed: u64,
        extras: Option<&language::Extras>,
    ) -> Episode {
        let n = self.draft.boxes.len();
        let mut order: Vec<usize> = (0..n).collect();
        rng.shuffle(&mut order);
        // `order[k]` is the draft index of the object written k-th, with id k.
        let mut id_of = vec![0u32; n];
        for (k, &d) in order.iter().enumerate() {
            id_of[d] = k as u32;
        }
        let objects = order
            .iter()
            .enumerate()
            .map(|(k, &d)| {
                let (c, size) = self.draft.placed[d];
                SceneObjectEntry {
                    id: k as u32,
                    label: self.draft.labels[d].clone(),
                    center: [c.x, c.y],
                    size: [size.x, size.y],
                    feature: None,
                    score: None,
                }
            })
            .collect();
        let parse = self
            .steps
            .iter()
            .map(|s| ParseStep::new(s.phrase.clone(), id_of[s.reference], s.rel))
            .collect();
        let checks = self
            .steps
            .iter()
            .map(|s| Check::new(s.rel, s.accepted.iter().map(|d| id_of[*d]).collect()))
            .collect();
        let mut episode = Episode {
            task: task.name().to_string(),
            split: split.name().to_string(),
            index,
            seed,
            scene: SceneFile { workspace: Workspace::default(), objects },
            instruction: self.instruction,
            target: id_of[self.moved],
            target_phrase: self.moved_phrase,
            parse,
            goal: [self.goal.x, self.goal.y],
            metric: self.metric,
            checks,
            target_pick: None,
            action: None,
        };
        if let Some(extras) = extras {
            extras.apply(&mut episode, &id_of);
        }
        episode
    }
}

/// How an instruction words a relation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wording {
    /// SREM: "behind" and "in front of" for above and below.
    Srem,
    /// ParaGon and composite: "above" and "below".
    Plain,
}

/// The words between the moved object and the reference, e.g. "to the left of".
fn relation_words(w: Wording, rel: Predicate) -> &'static str {
    match (w, rel) {
        (_, Predicate::Left) => "to the left of",
        (_, Predicate::Right) => "to the right of",
        (Wording::Srem, Predicate::Above) => "behind",
        (Wording::Srem, Predicate::Below) => "in front of",
        (Wording::Plain, Predicate::Above) => "above",
        (Wording::Plain, Predicate::Below) => "below",
        (_, Predicate::AboveLeft) => "above and to the left of",
        (_, Predicate::AboveRight) => "above and to the right of",
        (_, Predicate::BelowLeft) => "below and to the left of",
        (_, Predicate::BelowRight) => "below and to the right of",
        (_, Predicate::In) => "in",
        (_, Predicate::Center) => "at the center of",
        (_, Predicate::Close) => "close to",
        (_, Predicate::Far) => "far away from",
        // Two references: the language family words it with both ("between the X and the Y").
        (_, Predicate::Between) => "between",
    }
}

/// "{relation words} the {reference}".
fn clause(w: Wording, s: &Step) -> String {
    format!("{} the {}", relation_words(w, s.rel), s.phrase)
}

#[cfg(test)]
mod tests;
