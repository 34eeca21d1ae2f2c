//! The grounding session: a scene's graph inputs built once, one tract step per relation with
//! the state carried forward, each step's mixture in scene-frame metres, and the combined
//! goal, alternatives and entropy from lingo-core.

use std::time::{Duration, Instant};

use lingo_core::{
    Aabb, Combination, Goal, GoalSearch, Grid, MAX_GOALS, MAX_STEPS, Mixture, PlacementMask, Point,
    RankedGoal, Scene, SearchOptions, Staged, TileSums, Vector, build_edges, goal_search_staged,
};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::convert::to_mixture;
use crate::error::RuntimeError;
use crate::estimator::{Estimator, GraphInputs, NodeGeom, StepOutputs};

/// One (reference, predicate) pair, already embedded by the caller's encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEmbeddings<'a> {
    /// The reference phrase's embedding, D_in values.
    pub ref_emb: &'a [f32],
    /// The predicate's embedding, D_in values.
    pub pred_emb: &'a [f32],
}

/// How the goal is searched.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundOptions {
    /// The grid the goal lies on (usually the scene's workspace).
    pub grid: Grid,
    /// Where a placement is allowed; `None` allows every cell.
    pub mask: Option<PlacementMask>,
    /// How many alternatives to rank (at most `lingo_core::MAX_GOALS`; 0 for none).
    pub top_k: usize,
    /// Minimum distance between ranked alternatives, metres.
    pub min_separation: f32,
    /// Threads for the goal search's mass pass (its tiles, `lingo_core::Staged`): 0 for one
    /// per core the process may use. The result is the same bits for every count.
    pub threads: usize,
    /// Whether to compute the entropy. Without it and with `top_k` 0 the search is the goal's
    /// alone, with no mass pass over the grid.
    pub entropy: bool,
}

impl GroundOptions {
    /// Three alternatives at least 5 cm apart and the entropy, no mask, one thread per core.
    pub fn new(grid: Grid) -> Self {
        GroundOptions {
            grid,
            mask: None,
            top_k: 3,
            min_separation: 0.05,
            threads: 0,
            entropy: true,
        }
    }
}

/// `lingo_core::goal_search` with the mass pass's tiles spread over `threads` threads (0: one
/// per available core, at most one per tile); the same result as the one-thread call, bit
/// for bit, since each tile's sums depend on the tile alone and are combined in tile order.
pub fn goal_search_threaded(
    comb: &Combination,
    grid: &Grid,
    mask: Option<&PlacementMask>,
    options: &SearchOptions,
    threads: usize,
) -> Result<GoalSearch, lingo_core::ArgmaxError> {
    let pass = match goal_search_staged(comb, grid, mask, options)? {
        Staged::Done(found) => return Ok(found),
        Staged::Mass(pass) => pass,
    };
    let tiles = pass.tiles();
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
        n => n,
    }
    .min(tiles);
    if threads <= 1 {
        return Ok(pass.finish(&[]));
    }
    // Tiles are handed out one at a time (the mass is rarely spread evenly), and each result
    // goes to its tile's slot; this thread works too.
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<TileSums>> = vec![None; tiles];
    std::thread::scope(|scope| {
        let run = || {
            let mut out = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                match pass.tile(i) {
                    Some(t) => out.push((i, t)),
                    None => break out,
                }
            }
        };
        // A thread the system refuses to start is simply not there: the others take its
        // tiles. A helper cannot panic on a checked problem; should one, its tiles are left
        // to `finish`, which computes every tile it is not given.
        let helpers: Vec<_> = (1..threads)
            .filter_map(|_| {
                std::thread::Builder::new()
                    .name("lingo-search".into())
                    .spawn_scoped(scope, run)
                    .ok()
            })
            .collect();
        let mine = run();
        for (i, t) in
            mine.into_iter().chain(helpers.into_iter().flat_map(|h| h.join().unwrap_or_default()))
        {
            slots[i] = Some(t);
        }
    });
    // `finish` takes the tiles in order and computes those after the first gap itself.
    let sums: Vec<TileSums> = slots.into_iter().map_while(|s| s).collect();
    Ok(pass.finish(&sums))
}

/// One relation step as run: its raw outputs, its mixture and how long it took.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    /// The model's outputs, model units.
    pub outputs: StepOutputs,
    /// The step's mixture, scene-frame metres.
    pub mixture: Mixture,
    /// The tract run plus the conversion.
    pub elapsed: Duration,
}

/// Factors on the mixture one step adds to the product ([`Session::step_calibrated`]): each
/// component's kappa and mean distance are multiplied by them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepScale {
    /// The factor on kappa (the angle's concentration).
    pub kappa: f32,
    /// The factor on mu_d (the mean distance from the reference).
    pub mu_d: f32,
    /// The factor on sigma_d (the spread of the distance).
    pub sigma_d: f32,
}

impl StepScale {
    /// Every factor 1: the network's own mixture.
    pub const ONE: StepScale = StepScale { kappa: 1.0, mu_d: 1.0, sigma_d: 1.0 };
}

/// The result of grounding an instruction.
#[derive(Clone, Debug, PartialEq)]
pub struct Grounding {
    /// The best allowed cell of the combined density.
    pub goal: Goal,
    /// Up to `top_k` distinct goals, best first, with their mass shares.
    pub alternatives: heapless::Vec<RankedGoal, MAX_GOALS>,
    /// Entropy (nats) of the grid distribution, when asked for ([`GroundOptions::entropy`]).
    pub entropy: Option<f32>,
    /// The per-step mixtures, in step order (for plots).
    pub mixtures: Vec<Mixture>,
    /// Time of each step (tract run and conversion).
    pub step_times: Vec<Duration>,
    /// Time of the goal search: goal, alternatives and entropy together, in one call
    /// (`lingo_core::goal_search`).
    pub argmax_time: Duration,
    /// Zero: kept so that callers still build; the one goal search has no separate ranking
    /// phase, all of its time is in `argmax_time`.
    pub ranking_time: Duration,
}

/// How the network sees a scene: a position `p` of the caller's frame enters the model frame
/// at `scale * p + shift` (metres), and the network's lengths come back divided by `scale`.
/// The pipeline's rule 5 chooses it (docs/guides/runtime.md): a shift that centres the scene
/// in the model's range, and a scale other than 1 only for a workspace the network would not
/// see as a table (a yard, a room, a shelf).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameView {
    /// Lengths times this (1: the scene as it is).
    pub scale: f32,
    /// Then shifted by this, metres.
    pub shift: Vector,
}

/// `b` with every coordinate times `scale`.
fn scaled(b: &Aabb, scale: f32) -> Result<Aabb, RuntimeError> {
    let (lo, hi) = (b.min(), b.max());
    Aabb::new(Point::new(scale * lo.x, scale * lo.y), Point::new(scale * hi.x, scale * hi.y))
        .map_err(|_| RuntimeError::BadScale { scale })
}

/// An incremental grounding session over one scene.
#[derive(Debug)]
pub struct Session<'e> {
    estimator: &'e Estimator,
    centres: Vec<Point>,
    /// The view's scale: the network saw lengths times this, so its lengths are divided by it.
    scale: f32,
    graph: GraphInputs,
    state: Vec<f32>,
    steps: Vec<StepRecord>,
    exclude: Option<usize>,
}

impl<'e> Session<'e> {
    /// A session over a scene; `features` holds one D_in row per object, in object order.
    pub fn new(
        estimator: &'e Estimator,
        scene: &Scene,
        features: &[f32],
    ) -> Result<Self, RuntimeError> {
        Self::from_boxes(estimator, &scene.boxes(), features)
    }

    /// A session over object footprints (scene frame, metres), for callers without a [`Scene`].
    pub fn from_boxes(
        estimator: &'e Estimator,
        boxes: &[Aabb],
        features: &[f32],
    ) -> Result<Self, RuntimeError> {
        Self::from_boxes_shifted(estimator, boxes, features, Vector::new(0.0, 0.0))
    }

    /// [`Session::from_boxes`] with the network's positions shifted by `shift` (metres): node
    /// `j` enters the model frame at `centre_j + shift`, while the mixtures, the edges and the
    /// goal stay in the scene frame. The pipeline uses it to put the workspace's centre where
    /// the model's frame range is centred, so that the goal does not depend on the scene
    /// frame's origin. A zero shift is exactly [`Session::from_boxes`].
    pub fn from_boxes_shifted(
        estimator: &'e Estimator,
        boxes: &[Aabb],
        features: &[f32],
        shift: Vector,
    ) -> Result<Self, RuntimeError> {
        Self::with_geometry(estimator, boxes, features, shift, None)
    }

    /// [`Session::from_boxes_shifted`] with each node's geometry (width, depth in model units,
    /// moved flag), which a model with `node_geom` requires and any other refuses
    /// ([`Estimator::graph_inputs_with_geom`]): [`Session::with_view`] at scale 1.
    pub fn with_geometry(
        estimator: &'e Estimator,
        boxes: &[Aabb],
        features: &[f32],
        shift: Vector,
        node_geom: Option<&[NodeGeom]>,
    ) -> Result<Self, RuntimeError> {
        Self::with_view(estimator, boxes, features, FrameView { scale: 1.0, shift }, node_geom)
    }

    /// A session through a [`FrameView`] (node `j` enters the model frame at `scale *
    /// centre_j + shift`, the edges are built on the boxes scaled by `scale`, and the network's
    /// lengths are divided by `scale` on the way back, so the mixtures stay in the caller's
    /// frame), with each node's geometry as [`Session::with_geometry`] takes it (in the view's
    /// units). The pipeline builds both (rules 5 and 6). A scale of 1 is exactly
    /// [`Session::with_geometry`].
    pub fn with_view(
        estimator: &'e Estimator,
        boxes: &[Aabb],
        features: &[f32],
        view: FrameView,
        node_geom: Option<&[NodeGeom]>,
    ) -> Result<Self, RuntimeError> {
        let FrameView { scale, shift } = view;
        if !(scale.is_finite() && scale > 0.0) {
            return Err(RuntimeError::BadScale { scale });
        }
        if boxes.is_empty() {
            return Err(RuntimeError::NoObjects);
        }
        if boxes.len() > lingo_core::MAX_COMPONENTS {
            return Err(RuntimeError::TooManyObjects {
                found: boxes.len(),
                max: lingo_core::MAX_COMPONENTS,
            });
        }
        let meta = estimator.metadata();
        let centres: Vec<Point> = boxes.iter().map(Aabb::center).collect();
        let node_xy: Vec<[f32; 2]> = centres
            .iter()
            .map(|c| meta.to_model([scale * c.x + shift.x, scale * c.y + shift.y]))
            .collect();
        // The edges' "near" is the network's: on the boxes as it sees them.
        let seen: Vec<Aabb> = if scale == 1.0 {
            boxes.to_vec()
        } else {
            boxes.iter().map(|b| scaled(b, scale)).collect::<Result<_, _>>()?
        };
        let scene_edges = build_edges(&seen).map_err(|_| RuntimeError::TooManyObjects {
            found: boxes.len(),
            max: lingo_core::MAX_OBJECTS,
        })?;
        let mut edges = Vec::with_capacity(scene_edges.len());
        for e in &scene_edges {
            let name = e.predicate.name();
            let id = meta.predicate_id(name).ok_or(RuntimeError::UnknownEdgePredicate { name })?;
            edges.push((usize::from(e.src), usize::from(e.dst), id));
        }
        let graph = estimator.graph_inputs_with_geom(&node_xy, features, node_geom, &edges)?;
        Ok(Session {
            estimator,
            centres,
            scale,
            graph,
            state: estimator.zero_state(),
            steps: Vec::new(),
            exclude: None,
        })
    }

    /// Keeps object `node` (the one being moved) out of the reference mixtures of the steps run
    /// from now on: its component is dropped and the other weights are renormalised, since an
    /// object is never placed relative to itself. A format-1 network has no input that says
    /// which object moves (an estimator-v2 one has the moved flag of `node_geom`, and the rule
    /// holds for it all the same), so without this it can put weight on the moved object when
    /// the reference and the moved object look alike (unseen colours, same shape). The graph still contains
    /// the node, and each [`StepRecord`]'s `outputs` stay the network's own. A scene with a
    /// single object has nothing else to refer to, so there the call is an error.
    pub fn exclude_reference(&mut self, node: usize) -> Result<(), RuntimeError> {
        let n = self.centres.len();
        if node >= n {
            return Err(RuntimeError::BadExclusion { node, nodes: n });
        }
        if n == 1 {
            return Err(RuntimeError::BadExclusion { node, nodes: n });
        }
        self.exclude = Some(node);
        Ok(())
    }

    /// The object kept out of the reference mixtures, if any.
    pub fn excluded(&self) -> Option<usize> {
        self.exclude
    }

    /// Runs the next relation step, conditioned on the steps before it.
    pub fn step(&mut self, relation: StepEmbeddings<'_>) -> Result<&StepRecord, RuntimeError> {
        self.step_among(relation, None)
    }

    /// [`Session::step`] with the step's reference mixture restricted to the objects `among`
    /// (object indices), when given: the other components are dropped and the kept weights
    /// renormalised, as [`Session::exclude_reference`] does for the moved object (which stays
    /// out either way). The network runs on every node and its state carries forward unchanged;
    /// only the mixture this step adds to the product changes. The pipeline passes the objects
    /// whose label the lexicon matched to the reference (docs/guides/runtime.md, rule 4). An empty
    /// restriction, or one naming only the excluded object or a node out of range, is an error
    /// ([`RuntimeError::BadRestriction`]), and no step is run.
    pub fn step_among(
        &mut self,
        relation: StepEmbeddings<'_>,
        among: Option<&[usize]>,
    ) -> Result<&StepRecord, RuntimeError> {
        self.step_calibrated(relation, among, StepScale::ONE)
    }

    /// [`Session::step_among`] with the step's mixture scaled by `scale` (a model's calibration
    /// for the step's predicate, docs/guides/runtime.md rule 7; [`StepScale::ONE`] leaves the mixture
    /// as the network gives it). The record's outputs and the state stay the network's own. A
    /// factor that is not finite and positive is an error ([`RuntimeError::BadStepScale`]), and
    /// no step is run.
    pub fn step_calibrated(
        &mut self,
        relation: StepEmbeddings<'_>,
        among: Option<&[usize]>,
        scale: StepScale,
    ) -> Result<&StepRecord, RuntimeError> {
        for (field, value) in
            [("kappa", scale.kappa), ("mu_d", scale.mu_d), ("sigma_d", scale.sigma_d)]
        {
            if !(value.is_finite() && value > 0.0) {
                return Err(RuntimeError::BadStepScale { field, value });
            }
        }
        let step = self.steps.len();
        if step >= MAX_STEPS {
            return Err(RuntimeError::TooManySteps { max: MAX_STEPS });
        }
        let n = self.centres.len();
        if let Some(&node) = among.and_then(|a| a.iter().find(|&&j| j >= n)) {
            return Err(RuntimeError::BadRestriction { node: Some(node), nodes: n });
        }
        let idx: Vec<usize> = (0..n)
            .filter(|j| Some(*j) != self.exclude && among.is_none_or(|a| a.contains(j)))
            .collect();
        if idx.is_empty() {
            return Err(RuntimeError::BadRestriction { node: None, nodes: n });
        }
        let start = Instant::now();
        let outputs = self.estimator.run_step(
            &self.graph,
            relation.ref_emb,
            relation.pred_emb,
            &self.state,
            step,
        )?;
        let mpu = self.estimator.metadata().metres_per_unit / self.scale;
        let scaled;
        let converted = if scale == StepScale::ONE {
            &outputs
        } else {
            let mut o = outputs.clone();
            for k in o.kappa.iter_mut() {
                *k *= scale.kappa;
            }
            for d in o.mu_d.iter_mut() {
                *d *= scale.mu_d;
            }
            for s in o.sigma_d.iter_mut() {
                *s *= scale.sigma_d;
            }
            scaled = o;
            &scaled
        };
        let mixture = if idx.len() == n {
            to_mixture(converted, &self.centres, mpu, step)?
        } else {
            // Renormalise the kept log-weights (log-sum-exp, shifted by the largest).
            let top = idx.iter().map(|&j| converted.log_w[j]).fold(f32::NEG_INFINITY, f32::max);
            let lse = top + idx.iter().map(|&j| (converted.log_w[j] - top).exp()).sum::<f32>().ln();
            let kept = StepOutputs {
                log_w: idx.iter().map(|&j| converted.log_w[j] - lse).collect(),
                mu_d: idx.iter().map(|&j| converted.mu_d[j]).collect(),
                sigma_d: idx.iter().map(|&j| converted.sigma_d[j]).collect(),
                direction: idx.iter().map(|&j| converted.direction[j]).collect(),
                kappa: idx.iter().map(|&j| converted.kappa[j]).collect(),
                state: Vec::new(),
            };
            let centres: Vec<Point> = idx.iter().map(|&j| self.centres[j]).collect();
            to_mixture(&kept, &centres, mpu, step)?
        };
        let elapsed = start.elapsed();
        self.state.clone_from(&outputs.state);
        self.steps.push(StepRecord { outputs, mixture, elapsed });
        Ok(&self.steps[step])
    }

    /// The steps run so far.
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    /// Replaces the mixture step `step` adds to the product; its record's outputs and the
    /// state carried forward stay the network's. The pipeline's language rules use it
    /// (a stated distance, "between"; docs/guides/runtime.md rule 9).
    pub fn set_mixture(&mut self, step: usize, mixture: Mixture) -> Result<(), RuntimeError> {
        if mixture.is_empty() {
            return Err(RuntimeError::BadRestriction { node: None, nodes: self.centres.len() });
        }
        match self.steps.get_mut(step) {
            Some(s) => {
                s.mixture = mixture;
                Ok(())
            }
            None => Err(RuntimeError::NoSteps),
        }
    }

    /// Number of objects (mixture components per step).
    pub fn nodes(&self) -> usize {
        self.graph.nodes()
    }

    /// Combines the steps run so far and searches the goal.
    pub fn ground(&self, options: &GroundOptions) -> Result<Grounding, RuntimeError> {
        if self.steps.is_empty() {
            return Err(RuntimeError::NoSteps);
        }
        let mixtures: Vec<Mixture> = self.steps.iter().map(|s| s.mixture.clone()).collect();
        let comb = Combination::from_steps(&mixtures)?;
        let mask = options.mask.as_ref();
        // One search for the goal, the alternatives and the entropy: it prepares the
        // combination once and shares the maximum (lingo_core::goal_search).
        let search = SearchOptions {
            top_k: options.top_k,
            min_separation: options.min_separation,
            entropy: options.entropy,
        };
        let start = Instant::now();
        let found = goal_search_threaded(&comb, &options.grid, mask, &search, options.threads)?;
        let argmax_time = start.elapsed();
        Ok(Grounding {
            goal: found.goal,
            alternatives: found.alternatives,
            entropy: found.entropy,
            mixtures,
            step_times: self.steps.iter().map(|s| s.elapsed).collect(),
            argmax_time,
            ranking_time: Duration::ZERO,
        })
    }
}

impl Estimator {
    /// Grounds a whole instruction: a session over `scene`, one step per relation, then the goal.
    /// The number of relations is checked before any step runs.
    pub fn ground(
        &self,
        scene: &Scene,
        features: &[f32],
        relations: &[StepEmbeddings<'_>],
        options: &GroundOptions,
    ) -> Result<Grounding, RuntimeError> {
        if relations.is_empty() {
            return Err(RuntimeError::NoSteps);
        }
        if relations.len() > MAX_STEPS {
            return Err(RuntimeError::TooManySteps { max: MAX_STEPS });
        }
        let mut session = Session::new(self, scene, features)?;
        for r in relations {
            session.step(*r)?;
        }
        session.ground(options)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lingo_core::testing::Realistic;
    use lingo_core::{Vector, goal_search};

    #[test]
    fn threaded_search_is_the_same_bits_for_every_thread_count() {
        let grid = Grid::new(lingo_core::default_workspace(), 160, 80).unwrap();
        let mask = PlacementMask::new(Vector::new(0.06, 0.04), true, &[]).unwrap();
        let all = SearchOptions { top_k: 3, min_separation: 0.05, entropy: true };
        let only = SearchOptions::GOAL_ONLY;
        for (seed, steps) in [(1u64, 1usize), (2, 3), (3, 6)] {
            let comb = Realistic::new(steps, 7).combination(seed).unwrap();
            for (mask, options) in [(None, &all), (Some(&mask), &all), (None, &only)] {
                let one = goal_search(&comb, &grid, mask, options).unwrap();
                for threads in [0, 1, 2, 3, 5, 64] {
                    let t = goal_search_threaded(&comb, &grid, mask, options, threads).unwrap();
                    // Debug formatting shows every f32 exactly (shortest round-trip form).
                    assert_eq!(
                        format!("{t:?}"),
                        format!("{one:?}"),
                        "seed {seed}, {threads} threads"
                    );
                    assert_eq!(t.entropy.map(f32::to_bits), one.entropy.map(f32::to_bits));
                }
            }
        }
        // Errors are the one-thread call's.
        let blocked = PlacementMask::new(Vector::new(2.0, 2.0), true, &[]).unwrap();
        let comb = Realistic::new(2, 7).combination(9).unwrap();
        assert_eq!(
            goal_search_threaded(&comb, &grid, Some(&blocked), &all, 2),
            goal_search(&comb, &grid, Some(&blocked), &all)
        );
    }
}
