//! One request against the latest scene, through lingo-runtime's one grounding pipeline, as a
//! plain function of its inputs (the node's loop only moves messages). The parse's relations
//! and its phrases' objects come from the calls `lingo ground` makes
//! ([`ParseInputs::relation_inputs`], [`Pipeline::match_parse`], [`moved_input`]), and
//! [`Pipeline::ground`] does the rest: the same calls in the same order, so the goal is `lingo
//! ground`'s bit for bit for the same scene and parse.

use lingo_core::status::Status;
use lingo_core::{Aabb, Point};
use lingo_runtime::pipeline::{
    Matching, ObjectInput, ParseInputs, ParseMatch, Pipeline, PipelineError, PlacementOptions,
    SceneInput, moved_input,
};

use crate::refusal::Refusal;
use crate::request::Request;
use crate::scene::Scene;

/// A goal found, with what the result message reports about it.
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    /// The goal (x, y), scene frame, metres.
    pub point: [f32; 2],
    /// `sum_i log Z_i` at the goal.
    pub log_density: f32,
    /// The grid distribution's entropy.
    pub entropy: Option<f32>,
    /// Ranked candidates (the goal first): (x, y), log density, mass share.
    pub candidates: Vec<([f32; 2], f32, f32)>,
    /// The moved object's id, when an object moves.
    pub source_id: Option<u32>,
    /// The object each relation's reference was matched to, in order.
    pub reference_ids: Vec<u32>,
    /// The probability that the goal satisfies the instruction (the model's confidence file;
    /// lingo-runtime's `Placement::confidence`).
    pub confidence: Option<f32>,
}

fn pipeline_refusal(e: PipelineError) -> Refusal {
    Refusal::new(e.status(), e.to_string())
}

/// A scene's objects as the pipeline takes them: id, footprint, label, detection score.
fn object_inputs(scene: &Scene) -> Vec<ObjectInput<'_>> {
    scene
        .objects
        .iter()
        .map(|o| ObjectInput {
            id: o.id,
            center: o.center,
            size: o.size,
            label: Some(&o.label),
            feature: None,
            score: o.score,
        })
        .collect()
}

/// The request's scene checks: its stamp and frame against the latest scene's.
fn check_scene(req: &Request, scene: &Scene) -> Result<(), Refusal> {
    if let Some(f) = &req.frame_id
        && *f != scene.frame_id
    {
        return Err(Refusal::request(format!(
            "the request is in frame {f:?}, the latest scene in {:?}",
            scene.frame_id
        )));
    }
    if let Some(t) = req.scene_stamp
        && t != scene.stamp
    {
        let (want, have) = ((t.sec, t.nanosec), (scene.stamp.sec, scene.stamp.nanosec));
        let why = if want > have { "not received yet" } else { "superseded" };
        return Err(Refusal::new(
            Status::StaleScene,
            format!(
                "the request refers to the scene stamped {}.{:09}, {why}: the latest is {}.{:09}",
                t.sec, t.nanosec, scene.stamp.sec, scene.stamp.nanosec
            ),
        ));
    }
    Ok(())
}

/// Grounds `req` in the latest scene (or its refusal), with `options` (its `top_k` replaced by
/// the request's when set).
pub fn ground(
    pipeline: &Pipeline,
    workspace: Aabb,
    scene: Option<&Result<Scene, Refusal>>,
    req: &Request,
    options: &PlacementOptions,
) -> Result<Goal, Refusal> {
    let scene = match scene {
        None => return Err(Refusal::new(Status::NoScene, "no scene has been received yet")),
        Some(Err(r)) => {
            return Err(Refusal::new(r.status, format!("the latest scene: {}", r.reason)));
        }
        Some(Ok(s)) => s,
    };
    check_scene(req, scene)?;
    let objects = object_inputs(scene);
    let input = SceneInput { workspace, objects: &objects };
    let labels = pipeline.labels(&input).map_err(pipeline_refusal)?;
    // The node's options decide, as the daemon's do (`PlacementOptions::nearest`).
    let t = Matching { threshold: options.min_similarity, nearest: options.nearest };
    let relations = req.parse.relation_inputs();
    let ParseMatch { source, references } =
        pipeline.match_parse(&labels, &req.parse, &relations, t).map_err(pipeline_refusal)?;
    let moved = moved_input(&req.parse, source.as_ref());
    let options = PlacementOptions { top_k: req.top_k.unwrap_or(options.top_k), ..options.clone() };
    let placed = pipeline.ground(&input, &moved, &relations, &options).map_err(pipeline_refusal)?;
    let g = &placed.grounding;
    // A picked object is the one the pipeline chose (rules 2 and 4), not the first match.
    let id = |i: usize| scene.objects[i].id;
    let source_id = source.map(|s| placed.moved.map_or(s.id, id));
    let reference_ids = references
        .iter()
        .zip(&relations)
        .zip(&placed.steps)
        .map(|((m, r), step)| {
            if r.pick.is_some() || r.predicate == lingo_core::Predicate::Between {
                id(step.attended)
            } else {
                m.id
            }
        })
        .collect();
    let point = |p: Point| [p.x, p.y];
    Ok(Goal {
        point: point(g.goal.point),
        log_density: g.goal.log_density,
        entropy: g.entropy,
        candidates: g
            .alternatives
            .iter()
            .map(|a| (point(a.goal.point), a.goal.log_density, a.mass_share))
            .collect(),
        source_id,
        reference_ids,
        confidence: placed.confidence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::Time;
    use crate::scene::Object;
    use lingo_core::Predicate;
    use lingo_runtime::pipeline::{Resolution, default_model_path};

    fn scene() -> Scene {
        let o = |id, label: &str, center, size| Object {
            id,
            label: label.into(),
            center,
            size,
            score: None,
        };
        Scene {
            stamp: Time { sec: 5, nanosec: 6 },
            frame_id: "table".into(),
            objects: vec![
                o(1, "cyan bowl", [0.16, 0.12], [0.12, 0.12]),
                o(2, "chocolate bar", [0.44, 0.15], [0.10, 0.05]),
                o(3, "silver spoon", [0.76, 0.30], [0.14, 0.03]),
            ],
        }
    }

    fn request() -> Request {
        Request {
            id: 4,
            parse: lingo_parse::Parse {
                action: "put".into(),
                source: "cyan bowl".into(),
                source_pick: None,
                target: vec![lingo_parse::Relation::new("chocolate", Predicate::Above)],
            },
            parser: "request",
            scene_stamp: Some(Time { sec: 5, nanosec: 6 }),
            frame_id: Some("table".into()),
            top_k: None,
        }
    }

    #[test]
    fn a_request_gives_the_pipelines_goal_and_scene_mismatches_are_refused() {
        let p = Pipeline::load(&default_model_path()).unwrap();
        let options =
            PlacementOptions { grid: Resolution::Cells(64, 32), ..PlacementOptions::default() };
        let ws = lingo_core::default_workspace();
        let s = Ok(scene());
        let goal = ground(&p, ws, Some(&s), &request(), &options).unwrap();
        assert_eq!((goal.source_id, goal.reference_ids.as_slice()), (Some(1), &[2][..]));
        // The pipeline called directly, the moved object by id: the same bits.
        let same = scene();
        let objects = object_inputs(&same);
        let placed = p
            .ground(
                &SceneInput { workspace: ws, objects: &objects },
                &lingo_runtime::pipeline::Moved {
                    object: Some(lingo_runtime::pipeline::ObjectRef::Id(1)),
                    footprint: None,
                    pick: None,
                },
                &[lingo_runtime::pipeline::RelationInput::text(Predicate::Above, "chocolate")],
                &options,
            )
            .unwrap();
        let g = placed.grounding.goal.point;
        assert_eq!(goal.point.map(f32::to_bits), [g.x.to_bits(), g.y.to_bits()]);
        let refused = |r: &Request, scene: Option<&Result<Scene, Refusal>>| {
            ground(&p, ws, scene, r, &options).unwrap_err().status
        };
        assert_eq!(refused(&request(), None), Status::NoScene);
        let bad = Err(Refusal::scene("x"));
        assert_eq!(refused(&request(), Some(&bad)), Status::InvalidScene);
        let mut r = request();
        r.frame_id = Some("camera".into());
        assert_eq!(refused(&r, Some(&s)), Status::InvalidRequest);
        let mut r = request();
        r.scene_stamp = Some(Time { sec: 9, nanosec: 0 });
        assert_eq!(refused(&r, Some(&s)), Status::StaleScene);
        let mut r = request();
        r.parse.source = "purple elephant".into();
        assert_eq!(refused(&r, Some(&s)), Status::UnknownSourceLabel);
    }
}
