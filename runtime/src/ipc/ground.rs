//! One grounding request against the latest scene: validation, one estimator step per relation,
//! the goal search, and the reply, as a plain function of its inputs (the daemon's loop only
//! moves messages). Every failure becomes an error reply; nothing here panics on input.

use std::time::{Duration, Instant};

use lingo_core::{Aabb, Grid, PlacementMask, Point, Vector};

use super::messages::{
    AlternativeEntry, ErrorCode, GoalReply, GroundRequest, MAX_ALTERNATIVES, SOURCE_ID_KNOWN, SOURCE_SIZE_KNOWN,
    SceneGraph,
};
use super::validate::{ModelSpec, Rejection, check_request, check_scene};
use crate::{Estimator, GroundOptions, Relation, RuntimeError, Session};

/// How requests are grounded (the daemon's configuration).
#[derive(Clone, Debug, PartialEq)]
pub struct GroundConfig {
    /// A scene older than this (capture time to request time) is refused as stale.
    pub staleness: Duration,
    /// Grid cells (nx, ny) over the scene's workspace.
    pub grid: (u16, u16),
    /// Minimum distance between ranked alternatives, metres.
    pub min_separation: f32,
}

impl Default for GroundConfig {
    /// 2 s staleness, lingo-core's default 640 x 320 grid, alternatives 5 cm apart.
    fn default() -> Self {
        GroundConfig {
            staleness: Duration::from_secs(2),
            grid: (lingo_core::DEFAULT_NX, lingo_core::DEFAULT_NY),
            min_separation: 0.05,
        }
    }
}

fn runtime(e: RuntimeError) -> Rejection {
    let code = match e {
        RuntimeError::NoObjects | RuntimeError::TooManyObjects { .. } | RuntimeError::EdgeIndex { .. } => {
            ErrorCode::InvalidScene
        }
        _ => ErrorCode::GroundingFailed,
    };
    Rejection::new(code, e.to_string())
}

fn grid_error(what: &str, e: impl core::fmt::Display) -> Rejection {
    Rejection::new(ErrorCode::GroundingFailed, format!("{what}: {e}"))
}

fn fill(
    est: &Estimator,
    scene: Option<&SceneGraph>,
    req: &GroundRequest,
    config: &GroundConfig,
    now_ns: u64,
    out: &mut GoalReply,
) -> Result<(), Rejection> {
    let meta = est.metadata();
    let model = ModelSpec { encoder_id: &meta.encoder_id, dim: meta.encoder_dim };
    check_request(req, Some(model))?;
    let Some(scene) = scene else {
        return Err(Rejection::new(ErrorCode::NoScene, "no scene has been published yet"));
    };
    out.scene_sequence = scene.sequence;
    check_scene(scene, Some(model))?;
    let age = Duration::from_nanos(now_ns.saturating_sub(scene.timestamp_ns));
    if age > config.staleness {
        return Err(Rejection::new(
            ErrorCode::StaleScene,
            format!(
                "the latest scene ({}) is {:.3} s old, over the {:.3} s limit",
                scene.sequence,
                age.as_secs_f64(),
                config.staleness.as_secs_f64()
            ),
        ));
    }
    if scene.sequence < req.min_scene_sequence {
        return Err(Rejection::new(
            ErrorCode::StaleScene,
            format!("the latest scene is {}, older than the requested {}", scene.sequence, req.min_scene_sequence),
        ));
    }
    let bad_scene = |e: lingo_core::ValueError| Rejection::new(ErrorCode::InvalidScene, e.to_string());
    let boxes: Vec<Aabb> = scene
        .objects()
        .iter()
        .map(|o| {
            Aabb::from_center_size(Point::new(o.center[0], o.center[1]), Vector::new(o.size[0], o.size[1]))
        })
        .collect::<Result<_, _>>()
        .map_err(bad_scene)?;
    let features: Vec<f32> = scene.objects().iter().flat_map(|o| scene.feature(o).iter().copied()).collect();
    let workspace = Aabb::new(
        Point::new(scene.workspace_min[0], scene.workspace_min[1]),
        Point::new(scene.workspace_max[0], scene.workspace_max[1]),
    )
    .map_err(bad_scene)?;
    let grid = Grid::new(workspace, config.grid.0, config.grid.1).map_err(|e| grid_error("grid", e))?;
    let source = if req.source_flags & SOURCE_ID_KNOWN != 0 {
        let Some(o) = scene.objects().iter().find(|o| o.id == req.source_id) else {
            return Err(Rejection::new(ErrorCode::UnknownSource, format!("the scene has no object {}", req.source_id)));
        };
        Some(o)
    } else {
        None
    };
    // The mask keeps the moved object's footprint inside the workspace. Obstacles are left to
    // the planner: the runtime sees only embeddings, so it cannot tell which object an "in"
    // relation means to enter.
    let footprint =
        if req.source_flags & SOURCE_SIZE_KNOWN != 0 { Some(req.source_size) } else { source.map(|o| o.size) };
    let mask = footprint
        .map(|s| PlacementMask::new(Vector::new(s[0], s[1]), true, &[]))
        .transpose()
        .map_err(|e| grid_error("placement mask", e))?;
    let dim = req.embedding_dim as usize;
    let mut session = Session::from_boxes(est, &boxes, &features).map_err(runtime)?;
    for r in req.relations() {
        session.step(Relation { ref_emb: &r.ref_emb[..dim], pred_emb: &r.pred_emb[..dim] }).map_err(runtime)?;
    }
    let options = GroundOptions {
        mask,
        top_k: (req.top_k as usize).min(MAX_ALTERNATIVES),
        min_separation: config.min_separation,
        ..GroundOptions::new(grid)
    };
    let g = session.ground(&options).map_err(runtime)?;
    out.step_count = session.steps().len() as u32;
    out.goal = [g.goal.point.x, g.goal.point.y];
    out.log_density = g.goal.log_density;
    out.cell = [u32::from(g.goal.cell.ix), u32::from(g.goal.cell.iy)];
    out.entropy = g.entropy;
    out.alternative_count = g.alternatives.len() as u32;
    for (slot, a) in out.alternatives.iter_mut().zip(&g.alternatives) {
        *slot = AlternativeEntry {
            xy: [a.goal.point.x, a.goal.point.y],
            log_density: a.goal.log_density,
            mass_share: a.mass_share,
        };
    }
    Ok(())
}

/// Grounds `req` in `scene` (the latest scene received, if any) and writes the reply into
/// `out`, which must be zeroed. `now_ns` is the request's arrival time (CLOCK_REALTIME ns),
/// compared with the scene's capture time for staleness.
pub fn ground_request(
    est: &Estimator,
    scene: Option<&SceneGraph>,
    req: &GroundRequest,
    config: &GroundConfig,
    now_ns: u64,
    out: &mut GoalReply,
) -> Result<(), Rejection> {
    let start = Instant::now();
    out.request_sequence = req.sequence;
    let result = fill(est, scene, req, config, now_ns, out);
    if let Err(r) = &result {
        out.set_error(r.code, &r.message);
        out.step_count = 0;
    }
    out.compute_us = u32::try_from(start.elapsed().as_micros()).unwrap_or(u32::MAX);
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EncoderSpec;
    use crate::ipc::messages::Zeroed;
    use lingo_export::onnx::{ModelInfo, model_bytes};
    use lingo_export::{DEFAULT_PREDICATES, EdgeTable, Estimator as Network, EstimatorConfig, Frame};

    const D: usize = 8;

    fn estimator() -> Estimator {
        let table = EdgeTable::placeholder(&DEFAULT_PREDICATES, D, 3);
        let net = Network::seeded(EstimatorConfig::new(D, 8), table, 2).unwrap();
        net.params().perturb(4, 0.05).unwrap();
        let info = ModelInfo {
            encoder_id: "enc".into(),
            frame: Frame::REFERENCE,
            training_data_digest: None,
            provenance: "ground.rs".into(),
        };
        Estimator::from_bytes(&model_bytes(&net, &info).unwrap(), EncoderSpec { id: "enc", dim: D }).unwrap()
    }

    fn feature(k: usize) -> Vec<f32> {
        (0..D).map(|i| ((i * 7 + k * 3) % 5) as f32 * 0.2 - 0.4).collect()
    }

    fn scene(now: u64) -> Box<SceneGraph> {
        let mut s = SceneGraph::boxed_zeroed();
        s.begin(5, now, ([0.0, 0.0], [1.0, 0.5]), "enc", D).unwrap();
        s.push_object(1, [0.2, 0.2], [0.05, 0.05], &feature(1)).unwrap();
        s.push_object(2, [0.7, 0.3], [0.05, 0.05], &feature(2)).unwrap();
        s
    }

    fn request() -> Box<GroundRequest> {
        let mut r = GroundRequest::boxed_zeroed();
        r.begin(9, "enc", D).unwrap();
        r.push_relation("cube", "left", &feature(3), &feature(4)).unwrap();
        r
    }

    fn config() -> GroundConfig {
        GroundConfig { grid: (32, 16), ..GroundConfig::default() }
    }

    fn run(scene: Option<&SceneGraph>, req: &GroundRequest, now: u64) -> (Result<(), Rejection>, Box<GoalReply>) {
        let mut out = GoalReply::boxed_zeroed();
        let r = ground_request(&estimator(), scene, req, &config(), now, &mut out);
        (r, out)
    }

    #[test]
    fn a_good_request_gives_the_sessions_goal() {
        let now = 1_000_000_000_000;
        let (r, out) = run(Some(&scene(now)), &request(), now);
        r.unwrap();
        let est = estimator();
        let boxes = [
            Aabb::from_center_size(Point::new(0.2, 0.2), Vector::new(0.05, 0.05)).unwrap(),
            Aabb::from_center_size(Point::new(0.7, 0.3), Vector::new(0.05, 0.05)).unwrap(),
        ];
        let mut s = Session::from_boxes(&est, &boxes, &[feature(1), feature(2)].concat()).unwrap();
        s.step(Relation { ref_emb: &feature(3), pred_emb: &feature(4) }).unwrap();
        let grid = Grid::new(lingo_core::default_workspace(), 32, 16).unwrap();
        let g = s.ground(&GroundOptions::new(grid)).unwrap();
        assert_eq!(out.goal, [g.goal.point.x, g.goal.point.y]);
        assert_eq!(out.entropy, g.entropy);
        assert_eq!(out.alternatives().len(), g.alternatives.len());
        assert_eq!((out.request_sequence, out.scene_sequence, out.step_count), (9, 5, 1));
        assert!(out.is_ok());
    }

    #[test]
    fn missing_stale_and_unknown_inputs_are_error_replies() {
        let now = 1_000_000_000_000;
        let (r, out) = run(None, &request(), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::NoScene);
        assert_eq!((out.code(), out.request_sequence), (Some(ErrorCode::NoScene), 9));
        // Three seconds old against a two-second limit.
        let (r, _) = run(Some(&scene(now - 3_000_000_000)), &request(), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::StaleScene);
        let mut q = request();
        q.source_flags = crate::ipc::SOURCE_ID_KNOWN;
        q.source_id = 3;
        let (r, out) = run(Some(&scene(now)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::UnknownSource);
        assert!(out.message.display().contains("no object 3"));
        // A footprint wider than the table leaves no allowed cell.
        let mut q = request();
        q.source_flags = crate::ipc::SOURCE_SIZE_KNOWN;
        q.source_size = [2.0, 0.1];
        let (r, out) = run(Some(&scene(now)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::GroundingFailed);
        assert_eq!(out.goal, [0.0, 0.0]);
        // The source's own footprint keeps the goal inside the workspace.
        let mut q = request();
        q.source_flags = crate::ipc::SOURCE_ID_KNOWN;
        q.source_id = 2;
        let (r, out) = run(Some(&scene(now)), &q, now);
        r.unwrap();
        assert!(out.goal[0] >= 0.025 && out.goal[0] <= 0.975, "{:?}", out.goal);
    }
}
