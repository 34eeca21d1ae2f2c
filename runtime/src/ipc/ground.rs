//! One grounding request against the latest scene: validation, then lingo-runtime's one
//! grounding pipeline (the same placement rules as `lingo ground` and the benchmark), and the
//! reply, as a plain function of its inputs (the daemon's loop only moves messages). Objects
//! and relations may come embedded or in text (the pipeline embeds them with the model's
//! encoder, through its cache). Every failure becomes an error reply; nothing here panics on
//! input.

use std::time::{Duration, Instant};

use lingo_core::{Aabb, Point, Predicate, Vector};

use super::messages::{
    AlternativeEntry, ErrorCode, GroundReply, GroundRequest, MAX_ALTERNATIVES, OBJECT_FEATURE,
    OBJECT_LABEL, RELATION_EMBEDDED, REPLY_CONTAINED, REPLY_NO_ENTROPY, REPLY_SOURCE,
    REQUEST_NO_ENTROPY, SOURCE_ID_KNOWN, SOURCE_LABEL_KNOWN, SOURCE_SIZE_KNOWN, SceneGraph,
    confidence_flags, flags_distance,
};
use super::validate::{ModelSpec, Rejection, check_request, check_scene};
use crate::pipeline::{
    Moved, ObjectInput, ObjectRef, Pipeline, PipelineError, Placement, PlacementOptions,
    RelationInput, Resolution, SceneInput, StatedDistance,
};

/// How the daemon serves requests.
#[derive(Clone, Debug, PartialEq)]
pub struct ServiceConfig {
    /// A scene older than this (capture time to request time) is refused as stale.
    pub staleness: Duration,
    /// How the grid over the scene's workspace is chosen.
    pub grid: Resolution,
    /// Minimum distance between ranked alternatives, metres.
    pub min_separation: f32,
    /// Threads for the goal search's mass pass, 0 for one per core (the replies' bits do not
    /// depend on it).
    pub search_threads: usize,
    /// Absent means no (pipeline rule 3, `PlacementOptions::nearest` off): a reference or a
    /// moved object's label that names no object is refused, not matched to the nearest.
    pub absent_means_no: bool,
}

impl Default for ServiceConfig {
    /// 2 s staleness, 1.5625 mm cells (640 x 320 on the default workspace), alternatives 5 cm
    /// apart, one search thread per core.
    fn default() -> Self {
        let p = PlacementOptions::default();
        ServiceConfig {
            staleness: Duration::from_secs(2),
            grid: p.grid,
            min_separation: p.min_separation,
            search_threads: p.threads,
            absent_means_no: !p.nearest,
        }
    }
}

/// The error reply for a pipeline failure: its status in lingo-core's table
/// ([`PipelineError::status`], the same the ROS 2 node reports) and its message.
fn rejection(e: PipelineError) -> Rejection {
    let code = ErrorCode::from_u32(e.status().ipc_code().unwrap_or(u32::MAX))
        .unwrap_or(ErrorCode::GroundingFailed);
    Rejection::new(code, e.to_string())
}

/// Grounds `req` in `scene` and fills `out`, or says why not.
fn fill(
    pipeline: &Pipeline,
    scene: Option<&SceneGraph>,
    req: &GroundRequest,
    config: &ServiceConfig,
    now_ns: u64,
    out: &mut GroundReply,
) -> Result<(), Rejection> {
    let meta = pipeline.estimator().metadata();
    let model = ModelSpec { encoder_id: &meta.encoder_id, dim: meta.encoder_dim };
    check_request(req, Some(model))?;
    let Some(scene) = scene else {
        return Err(Rejection::new(ErrorCode::NoScene, "no scene has been published yet"));
    };
    out.scene_sequence = scene.sequence;
    check_scene(scene, Some(model))?;
    check_fresh(scene, req, config, now_ns)?;
    // Validated above: strings are UTF-8 within capacity, predicate codes known.
    let objects: Vec<ObjectInput<'_>> = scene
        .objects()
        .iter()
        .map(|o| ObjectInput {
            id: o.id,
            center: o.center,
            size: o.size,
            label: (o.flags & OBJECT_LABEL != 0).then(|| o.label.display()),
            feature: (o.flags & OBJECT_FEATURE != 0).then(|| scene.feature(o)),
            score: super::flags_score(o.flags),
        })
        .collect();
    let workspace = Aabb::new(
        Point::new(scene.workspace_min[0], scene.workspace_min[1]),
        Point::new(scene.workspace_max[0], scene.workspace_max[1]),
    )
    .map_err(|e| Rejection::new(ErrorCode::InvalidScene, e.to_string()))?;
    let relations = relations(req)?;
    let options = PlacementOptions {
        grid: config.grid,
        top_k: (req.top_k as usize).min(MAX_ALTERNATIVES),
        min_separation: config.min_separation,
        threads: config.search_threads,
        entropy: req.options & REQUEST_NO_ENTROPY == 0,
        nearest: !config.absent_means_no,
        ..PlacementOptions::default()
    };
    let scene_input = SceneInput { workspace, objects: &objects };
    let placed =
        pipeline.ground(&scene_input, &moved(req), &relations, &options).map_err(rejection)?;
    write_reply(&placed, &objects, out);
    Ok(())
}

/// Refuses a scene older than the staleness limit or than the request's minimum sequence.
fn check_fresh(
    scene: &SceneGraph,
    req: &GroundRequest,
    config: &ServiceConfig,
    now_ns: u64,
) -> Result<(), Rejection> {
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
            format!(
                "the latest scene is {}, older than the requested {}",
                scene.sequence, req.min_scene_sequence
            ),
        ));
    }
    Ok(())
}

/// The request's relations: each predicate, its reference phrase, and the embeddings when
/// the request carries them.
fn relations(req: &GroundRequest) -> Result<Vec<RelationInput<'_>>, Rejection> {
    let dim = req.embedding_dim as usize;
    let mut relations = Vec::with_capacity(req.relations().len());
    for r in req.relations() {
        let predicate = Predicate::from_code(r.predicate).ok_or_else(|| {
            Rejection::new(ErrorCode::UnknownPredicate, format!("predicate code {}", r.predicate))
        })?;
        let embeddings =
            (r.flags & RELATION_EMBEDDED != 0).then(|| (&r.ref_emb[..dim], &r.pred_emb[..dim]));
        let distance =
            flags_distance(r.flags).map(|(metres, ring)| StatedDistance { metres, ring });
        relations.push(RelationInput {
            predicate,
            reference: r.reference.display(),
            embeddings,
            distance,
            pick: None,
        });
    }
    Ok(relations)
}

/// The object the request moves: by id, by label or none, and its footprint if given.
fn moved(req: &GroundRequest) -> Moved<'_> {
    let object = if req.source_flags & SOURCE_ID_KNOWN != 0 {
        Some(ObjectRef::Id(req.source_id))
    } else if req.source_flags & SOURCE_LABEL_KNOWN != 0 {
        Some(ObjectRef::Label(req.source_label.display()))
    } else {
        None
    };
    let footprint = (req.source_flags & SOURCE_SIZE_KNOWN != 0)
        .then(|| Vector::new(req.source_size[0], req.source_size[1]));
    Moved { object, footprint, pick: None }
}

/// Writes the placement into the reply: the goal, the alternatives, the entropy and the flags.
fn write_reply(placed: &Placement, objects: &[ObjectInput<'_>], out: &mut GroundReply) {
    let g = &placed.grounding;
    out.step_count = placed.steps.len() as u32;
    out.goal = [g.goal.point.x, g.goal.point.y];
    out.log_density = g.goal.log_density;
    out.cell = [u32::from(g.goal.cell.ix), u32::from(g.goal.cell.iy)];
    out.entropy = g.entropy.unwrap_or(f32::NAN);
    out.alternative_count = g.alternatives.len() as u32;
    for (slot, a) in out.alternatives.iter_mut().zip(&g.alternatives) {
        *slot = AlternativeEntry {
            xy: [a.goal.point.x, a.goal.point.y],
            log_density: a.goal.log_density,
            mass_share: a.mass_share,
        };
    }
    out.flags = 0;
    if let Some(i) = placed.moved {
        out.source_id = objects[i].id;
        out.flags |= REPLY_SOURCE;
    }
    if placed.contained {
        out.flags |= REPLY_CONTAINED;
    }
    if g.entropy.is_none() {
        out.flags |= REPLY_NO_ENTROPY;
    }
    if let Some(bits) = placed.confidence.and_then(confidence_flags) {
        out.flags |= bits;
    }
}

/// Grounds `req` in `scene` (the latest scene received, if any) and writes the reply into
/// `out`, which must be zeroed. `now_ns` is the request's arrival time (CLOCK_REALTIME ns),
/// compared with the scene's capture time for staleness.
pub fn ground_request(
    pipeline: &Pipeline,
    scene: Option<&SceneGraph>,
    req: &GroundRequest,
    config: &ServiceConfig,
    now_ns: u64,
    out: &mut GroundReply,
) -> Result<(), Rejection> {
    let start = Instant::now();
    out.request_sequence = req.sequence;
    let result = fill(pipeline, scene, req, config, now_ns, out);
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
    use crate::ipc::messages::Zeroed;
    use crate::{EncoderSpec, Estimator};
    use lingo_encoders::{HashEncoder, TextEncoder};
    use lingo_export::onnx::{ModelInfo, model_bytes};
    use lingo_export::{DEFAULT_PREDICATES, EdgeTable, EstimatorConfig, Frame, Network};

    const D: usize = 8;
    const ENC: &str = "hash-v1-d8";

    fn pipeline() -> Pipeline {
        let table = EdgeTable::placeholder(&DEFAULT_PREDICATES, D, 3);
        let net = Network::seeded(EstimatorConfig::new(D, 8), table, 2).unwrap();
        net.params().perturb(4, 0.05).unwrap();
        let info = ModelInfo {
            encoder_id: ENC.into(),
            frame: Frame::REFERENCE,
            training_data_digest: None,
            provenance: "ground.rs".into(),
        };
        let est = Estimator::from_bytes(
            &model_bytes(&net, &info).unwrap(),
            EncoderSpec { id: ENC, dim: D },
        )
        .unwrap();
        Pipeline::new(est, Box::new(HashEncoder::new(D).unwrap())).unwrap()
    }

    fn enc(text: &str) -> Vec<f32> {
        HashEncoder::new(D).unwrap().encode(text).unwrap()
    }

    const OBJECTS: [(u32, [f32; 2], [f32; 2], &str); 3] = [
        (1, [0.2, 0.2], [0.05, 0.05], "red cube"),
        (2, [0.7, 0.3], [0.05, 0.05], "blue bowl"),
        (3, [0.5, 0.1], [0.06, 0.04], "green ring"),
    ];

    /// The scene with features (embedded mode) or labels only (text mode).
    fn scene(now: u64, text: bool) -> Box<SceneGraph> {
        let mut s = SceneGraph::boxed_zeroed();
        if text {
            s.begin(5, now, ([0.0, 0.0], [1.0, 0.5]), "", 0).unwrap();
        } else {
            s.begin(5, now, ([0.0, 0.0], [1.0, 0.5]), ENC, D).unwrap();
        }
        for (id, c, size, label) in OBJECTS {
            if text {
                s.push_labelled(id, c, size, label, None).unwrap();
            } else {
                s.push_labelled(id, c, size, label, Some(&enc(label))).unwrap();
            }
        }
        s
    }

    fn request(text: bool) -> Box<GroundRequest> {
        let mut r = GroundRequest::boxed_zeroed();
        if text {
            r.begin(9, "", 0).unwrap();
            r.push_text_relation("blue bowl", Predicate::Left).unwrap();
            r.push_text_relation("green ring", Predicate::Above).unwrap();
            r.set_source_label("red cube").unwrap();
        } else {
            r.begin(9, ENC, D).unwrap();
            for (phrase, p) in [("blue bowl", Predicate::Left), ("green ring", Predicate::Above)] {
                r.push_relation(phrase, p, &enc(phrase), &enc(p.phrase())).unwrap();
            }
            r.set_source_id(1);
        }
        r
    }

    fn config() -> ServiceConfig {
        ServiceConfig { grid: Resolution::Cells(64, 32), ..ServiceConfig::default() }
    }

    fn run(
        p: &Pipeline,
        scene: Option<&SceneGraph>,
        req: &GroundRequest,
        now: u64,
    ) -> (Result<(), Rejection>, Box<GroundReply>) {
        run_with(p, scene, req, now, &config())
    }

    fn run_with(
        p: &Pipeline,
        scene: Option<&SceneGraph>,
        req: &GroundRequest,
        now: u64,
        config: &ServiceConfig,
    ) -> (Result<(), Rejection>, Box<GroundReply>) {
        let mut out = GroundReply::boxed_zeroed();
        let r = ground_request(p, scene, req, config, now, &mut out);
        (r, out)
    }

    #[test]
    fn absent_means_no_refuses_a_reference_that_names_no_object_when_asked() {
        let now = 1_000_000_000_000;
        let p = pipeline();
        let mut q = GroundRequest::boxed_zeroed();
        q.begin(9, "", 0).unwrap();
        q.push_text_relation("yellow cube", Predicate::Left).unwrap();
        q.set_source_label("red cube").unwrap();
        let s = scene(now, true);
        // The default takes the nearest object, as the library does.
        let (r, _) = run(&p, Some(&s), &q, now);
        r.unwrap();
        let strict = ServiceConfig { absent_means_no: true, ..config() };
        let (r, out) = run_with(&p, Some(&s), &q, now, &strict);
        assert_eq!(r.unwrap_err().code, ErrorCode::InvalidRequest);
        let m = out.message.display().to_string();
        assert!(m.contains("no yellow cube; nearest: "), "{m}");
        // A present one still grounds.
        let (r, _) = run_with(&p, Some(&s), &request(true), now, &strict);
        r.unwrap();
    }

    #[test]
    fn embedded_and_text_requests_give_the_pipelines_goal_bit_for_bit() {
        let now = 1_000_000_000_000;
        let p = pipeline();
        let (r, embedded) = run(&p, Some(&scene(now, false)), &request(false), now);
        r.unwrap();
        for (scene_text, req_text) in [(true, true), (true, false), (false, true)] {
            let (r, out) = run(&p, Some(&scene(now, scene_text)), &request(req_text), now);
            r.unwrap();
            assert_eq!(
                out.goal.map(f32::to_bits),
                embedded.goal.map(f32::to_bits),
                "{scene_text} {req_text}"
            );
            assert_eq!(out.entropy.to_bits(), embedded.entropy.to_bits());
            assert_eq!(out.alternatives(), embedded.alternatives());
        }
        // The pipeline called directly gives the same goal.
        let objects: Vec<ObjectInput<'_>> = OBJECTS
            .iter()
            .map(|(id, c, size, label)| ObjectInput {
                id: *id,
                center: *c,
                size: *size,
                label: Some(label),
                feature: None,
                score: None,
            })
            .collect();
        let relations = [
            RelationInput::text(Predicate::Left, "blue bowl"),
            RelationInput::text(Predicate::Above, "green ring"),
        ];
        let placed = p
            .ground(
                &SceneInput { workspace: lingo_core::default_workspace(), objects: &objects },
                &Moved { object: Some(ObjectRef::Id(1)), footprint: None, pick: None },
                &relations,
                &PlacementOptions {
                    grid: Resolution::Cells(64, 32),
                    ..PlacementOptions::default()
                },
            )
            .unwrap();
        assert_eq!(embedded.goal, [placed.grounding.goal.point.x, placed.grounding.goal.point.y]);
        assert_eq!(
            (embedded.request_sequence, embedded.scene_sequence, embedded.step_count),
            (9, 5, 2)
        );
        assert_eq!((embedded.source_id, embedded.flags & REPLY_SOURCE), (1, REPLY_SOURCE));
        assert!(embedded.is_ok());
        // The moved object's footprint stays clear of the other boxes.
        let g = embedded.goal;
        for (id, c, size, _) in &OBJECTS[1..] {
            let apart = (g[0] - c[0]).abs() >= (size[0] + 0.05) / 2.0 - 1e-6
                || (g[1] - c[1]).abs() >= (size[1] + 0.05) / 2.0 - 1e-6;
            assert!(apart, "goal {g:?} overlaps object {id}");
        }
    }

    #[test]
    fn missing_stale_and_unknown_inputs_are_error_replies() {
        let now = 1_000_000_000_000;
        let p = pipeline();
        let (r, out) = run(&p, None, &request(false), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::NoScene);
        assert_eq!((out.code(), out.request_sequence), (Some(ErrorCode::NoScene), 9));
        // Three seconds old against a two-second limit.
        let (r, _) = run(&p, Some(&scene(now - 3_000_000_000, false)), &request(false), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::StaleScene);
        let mut q = request(false);
        q.set_source_id(7);
        let (r, out) = run(&p, Some(&scene(now, false)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::UnknownSource);
        assert!(out.message.display().contains("no object 7"), "{}", out.message.display());
        // A footprint wider than the table leaves no allowed cell.
        let mut q = request(false);
        q.source_flags |= SOURCE_SIZE_KNOWN;
        q.source_size = [2.0, 0.1];
        let (r, out) = run(&p, Some(&scene(now, false)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::GroundingFailed);
        assert_eq!(out.goal, [0.0, 0.0]);
        // A moved label that matches nothing, or two objects equally well.
        let mut q = request(true);
        q.set_source_label("purple elephant").unwrap();
        let (r, _) = run(&p, Some(&scene(now, true)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::UnknownSourceLabel);
        let mut twins = scene(now, true);
        twins.objects[2].label.set("red cube").unwrap();
        let (r, out) = run(&p, Some(&twins), &request(true), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::AmbiguousSourceLabel);
        assert!(out.message.display().contains("ids [1, 3]"), "{}", out.message.display());
        // A label needs labels in the scene.
        let mut bare = scene(now, false);
        for o in bare.objects.iter_mut() {
            o.flags = crate::ipc::OBJECT_FEATURE;
        }
        let (r, out) = run(&p, Some(&bare), &request(true), now);
        assert_eq!(r.unwrap_err().code, ErrorCode::UnknownSourceLabel);
        assert!(out.message.display().contains("no labels"), "{}", out.message.display());
        // An unknown predicate code.
        let mut q = request(true);
        q.relations[1].predicate = 99;
        let (r, _) = run(&p, Some(&scene(now, true)), &q, now);
        assert_eq!(r.unwrap_err().code, ErrorCode::UnknownPredicate);
    }
}
