//! Any scale (docs/guides/runtime.md, rule 5): the shipped model through the one pipeline on
//! one scene drawn at the table's size, as a shelf, a room and a yard. The network sees each
//! scaled onto the table, so the goal is the table's goal times the scale (to within a cell);
//! a workspace no scale makes sense of is refused.

use lingo_core::{Aabb, Point, Predicate, Vector};
use lingo_runtime::pipeline::{Resolution, default_model_path};
use lingo_runtime::{
    Moved, ObjectInput, ObjectRef, Pipeline, PipelineError, PlacementOptions, RelationInput,
    SceneInput,
};

/// (id, label, centre, size) on the 1.0 m x 0.5 m table.
const TABLE: [(u32, &str, [f32; 2], [f32; 2]); 4] = [
    (1, "red cube", [0.25, 0.30], [0.05, 0.05]),
    (2, "blue bowl", [0.70, 0.22], [0.10, 0.10]),
    (3, "green ring", [0.48, 0.10], [0.06, 0.06]),
    (4, "yellow cylinder", [0.85, 0.40], [0.05, 0.05]),
];

fn goal(p: &Pipeline, k: f32, relations: &[RelationInput<'_>]) -> Result<Point, PipelineError> {
    let objects: Vec<ObjectInput<'_>> = TABLE
        .iter()
        .map(|&(id, label, c, s)| ObjectInput {
            id,
            center: [k * c[0], k * c[1]],
            size: [k * s[0], k * s[1]],
            label: Some(label),
            feature: None,
            score: None,
        })
        .collect();
    let workspace = Aabb::new(Point::new(0.0, 0.0), Point::new(k, k * 0.5)).unwrap();
    let scene = SceneInput { workspace, objects: &objects };
    let moved = Moved { object: Some(ObjectRef::Id(3)), footprint: None, pick: None };
    let options = PlacementOptions { grid: Resolution::default(), ..PlacementOptions::default() };
    Ok(p.ground(&scene, &moved, relations, &options)?.grounding.goal.point)
}

#[test]
fn a_scene_grounds_alike_at_every_scale_and_absurd_workspaces_are_refused() {
    let p = Pipeline::load(&default_model_path()).unwrap();
    let relations = [
        RelationInput::text(Predicate::Left, "blue bowl"),
        RelationInput::text(Predicate::Close, "red cube"),
    ];
    let table = goal(&p, 1.0, &relations).unwrap();
    // 1 m: the table itself. 0.2 m: a shelf (scaled up 5 times); 6 m: a room (the objects
    // spread wider than the model's 2 x 1 m, so scaled); 20 m and 100 m: yards.
    for k in [0.2f32, 6.0, 20.0, 100.0] {
        let g = goal(&p, k, &relations).unwrap_or_else(|e| panic!("{k} m: {e}"));
        let back = Vector::new(g.x / k - table.x, g.y / k - table.y);
        // 640 x 320 cells at every scale: within two cells of the table's goal, scaled.
        assert!(back.norm() < 2.0 * 1.5625e-3 * 1.5, "{k} m: {g:?} vs {table:?} x {k}");
    }
    // 10 km, and 1 cm: refused, naming the workspace.
    for k in [10_000.0f32, 0.01] {
        let e = goal(&p, k, &relations).unwrap_err();
        assert!(matches!(e, PipelineError::WorkspaceScale { .. }), "{k}: {e:?}");
        assert!(e.to_string().contains("is it in metres?"), "{e}");
    }
}
