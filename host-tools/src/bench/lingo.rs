//! The `lingo` grounder: the trained estimator file run through lingo-runtime (tract), one
//! step per relation of the episode's gold parse with the state carried forward, the steps
//! combined and maximised on the 640 x 320 grid with the same placement mask as `rules`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use lingo_core::{Aabb, Grid, PlacementMask, Point, Predicate, Vector};
use lingo_runtime::{EncoderSpec, Estimator, GroundOptions, Relation, Session, declared_encoder};

use super::episode::{Episode, enters_reference};
use super::grounder::Grounder;
use crate::encoders::{TextEncoder, load_by_id};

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

/// The phrase a canonical predicate is embedded as: its name with hyphens as spaces
/// ("above-left" -> "above left"). The training data (lingo-export's `predicate_phrase`) uses
/// the same rule, so the runtime sees the embeddings the model was trained on.
pub fn predicate_phrase(name: &str) -> String {
    name.replace('-', " ")
}

/// The grid restricted to `container`: the same cell pitch as `grid` over the part of the
/// container inside the workspace. With a placement mask that keeps the footprint inside the
/// grid's workspace, its argmax only takes centres where the whole footprint fits in the
/// container: what "put X in Y" asks for. `None` when the container lies outside the workspace.
pub fn containment_grid(grid: &Grid, container: Aabb) -> Option<Grid> {
    let ws = grid.workspace();
    let lo = Point::new(
        container.min().x.max(ws.min().x),
        container.min().y.max(ws.min().y),
    );
    let hi = Point::new(
        container.max().x.min(ws.max().x),
        container.max().y.min(ws.max().y),
    );
    let region = Aabb::new(lo, hi).ok()?;
    let size = region.size();
    if !(size.x > 0.0 && size.y > 0.0) {
        return None;
    }
    // A region a whole number of cells wide keeps that number despite rounding.
    let cells = |extent: f32, pitch: f32| -> u16 {
        (extent / pitch - 1e-3).ceil().clamp(1.0, f32::from(u16::MAX)) as u16
    };
    Grid::new(region, cells(size.x, grid.dx()), cells(size.y, grid.dy())).ok()
}

/// The trained estimator as a suite grounder. It embeds labels, references and predicates with
/// the encoder the model file declares.
pub struct Lingo {
    estimator: Estimator,
    encoder: Box<dyn TextEncoder>,
    nx: u16,
    ny: u16,
    contain: bool,
}

impl std::fmt::Debug for Lingo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lingo")
            .field("encoder", &self.encoder.id())
            .field("grid", &(self.nx, self.ny))
            .finish()
    }
}

impl Lingo {
    /// Loads the estimator file and the encoder its metadata names (full 640 x 320 grid).
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read model {}", path.display()))?;
        let (id, dim) = declared_encoder(&bytes)
            .with_context(|| format!("model {}", path.display()))?;
        let encoder = load_by_id(&id).with_context(|| format!("model {}", path.display()))?;
        if encoder.dim() != dim {
            bail!(
                "model {} declares encoder {id} with dimension {dim}, the encoder gives {}",
                path.display(),
                encoder.dim()
            );
        }
        let estimator = Estimator::from_bytes(&bytes, EncoderSpec { id: &id, dim })
            .with_context(|| format!("model {}", path.display()))?;
        Ok(Lingo {
            estimator,
            encoder,
            nx: lingo_core::DEFAULT_NX,
            ny: lingo_core::DEFAULT_NY,
            contain: true,
        })
    }

    /// Whether an "in" relation restricts the goal to centres where the footprint fits inside
    /// the container (default true; false searches the whole table, as the estimator alone).
    pub fn with_containment(mut self, contain: bool) -> Self {
        self.contain = contain;
        self
    }

    /// The same grounder on an `nx` x `ny` grid.
    pub fn with_grid(mut self, nx: u16, ny: u16) -> Self {
        self.nx = nx;
        self.ny = ny;
        self
    }
}

impl Grounder for Lingo {
    fn name(&self) -> &str {
        "lingo"
    }

    fn ground(&self, ep: &Episode) -> anyhow::Result<Point> {
        let objects = &ep.scene.objects;
        let dim = self.encoder.dim();
        let mut features = Vec::with_capacity(objects.len() * dim);
        for o in objects {
            match &o.feature {
                Some(f) => features.extend_from_slice(f),
                None => features.extend(self.encoder.encode(&o.label)?),
            }
        }
        let boxes: Vec<Aabb> = objects.iter().map(|o| o.bbox()).collect::<Result<_, _>>()?;
        let mut session = Session::from_boxes(&self.estimator, &boxes, &features)?;
        // The moved object is never its own reference (the rules grounder never offers it as
        // a candidate either).
        let moved = objects.iter().position(|o| o.id == ep.target);
        if let Some(m) = moved
            && objects.len() > 1
        {
            session.exclude_reference(m)?;
        }
        // A relation that puts the object in or on its reference lets it overlap the object
        // the estimator weights most for that step; for "in", that object is the container
        // the footprint must fit in.
        let mut entered: Vec<usize> = Vec::new();
        let mut container: Option<usize> = None;
        for step in &ep.parse {
            let r = self.encoder.encode(&step.reference)?;
            let p = self.encoder.encode(&predicate_phrase(step.predicate.name()))?;
            let rec = session.step(Relation {
                ref_emb: &r,
                pred_emb: &p,
            })?;
            if enters_reference(step.predicate) {
                let best = rec
                    .outputs
                    .log_w
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| Some(*i) != moved)
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(i, _)| i);
                entered.extend(best);
                if step.predicate == Predicate::In && container.is_none() {
                    container = best;
                }
            }
        }
        let target = ep
            .scene
            .object(ep.target)
            .context("target missing from scene")?;
        let size = Vector::new(target.size[0], target.size[1]);
        let obstacles: Vec<Aabb> = objects
            .iter()
            .enumerate()
            .filter(|(i, o)| o.id != ep.target && !entered.contains(i))
            .map(|(i, _)| boxes[i])
            .collect();
        let mask = PlacementMask::new(size, true, &obstacles)
            .map_err(|e| anyhow::anyhow!("mask: {e}"))?;
        let grid = Grid::new(ep.scene.workspace_box()?, self.nx, self.ny)
            .map_err(|e| anyhow::anyhow!("grid: {e}"))?;
        let mut options = GroundOptions::new(grid);
        options.mask = Some(mask);
        options.top_k = 0;
        if self.contain
            && let Some(inside) = container.and_then(|c| containment_grid(&grid, boxes[c]))
        {
            let mut inner = options.clone();
            inner.grid = inside;
            match session.ground(&inner) {
                Ok(g) => return Ok(g.goal.point),
                // The footprint fits nowhere in the container: the best place on the table.
                Err(lingo_runtime::RuntimeError::Argmax(lingo_core::ArgmaxError::NoFeasibleCell)) => {}
                Err(e) => return Err(e.into()),
            }
        }
        Ok(session.ground(&options)?.goal.point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicate_phrases_read_as_words() {
        assert_eq!(predicate_phrase("above-left"), "above left");
        assert_eq!(predicate_phrase("in"), "in");
    }

    #[test]
    fn the_containment_grid_keeps_the_pitch_and_clips_to_the_workspace() {
        let grid = Grid::new(lingo_core::default_workspace(), 640, 320).unwrap();
        let b = Aabb::from_center_size(Point::new(0.5, 0.25), Vector::new(0.125, 0.1)).unwrap();
        let g = containment_grid(&grid, b).unwrap();
        assert_eq!((g.nx(), g.ny()), (80, 64));
        assert!((g.dx() - grid.dx()).abs() < 1e-6 && (g.dy() - grid.dy()).abs() < 1e-6);
        // Half outside the table: only the inside half is searched.
        let edge = Aabb::from_center_size(Point::new(1.0, 0.25), Vector::new(0.1, 0.1)).unwrap();
        let g = containment_grid(&grid, edge).unwrap();
        assert!((g.workspace().max().x - 1.0).abs() < 1e-6 && g.nx() == 32);
        // Wholly outside: nothing to search.
        let out = Aabb::from_center_size(Point::new(1.5, 0.25), Vector::new(0.1, 0.1)).unwrap();
        assert!(containment_grid(&grid, out).is_none());
    }

    #[test]
    fn a_missing_model_is_a_clear_error() {
        let e = Lingo::load(Path::new("/nonexistent/model.onnx")).unwrap_err();
        assert!(format!("{e:#}").contains("cannot read model /nonexistent/model.onnx"));
    }
}
