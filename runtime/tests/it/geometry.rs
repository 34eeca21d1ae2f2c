//! Estimator v2: files with the `node_geom` input load only when the metadata and the graph
//! agree, the geometry a caller gives is checked, and the pipeline feeds each object's size
//! in model units and the moved flag on the moved object's node.

use lingo_core::{Aabb, Predicate, Vector, default_workspace};
use lingo_encoders::TextEncoder;
use lingo_export::SplitMix64;
use lingo_runtime::{
    Estimator, Moved, NODE_GEOM_KEY, NodeGeom, ObjectInput, ObjectRef, PlacementOptions,
    RelationInput, RuntimeError, SceneInput, Session, StepOutputs,
};
use tract_onnx::pb::ModelProto;
use tract_onnx::pb::tensor_shape_proto::dimension::Value as DimValue;
use tract_onnx::pb::type_proto::Value as TypeValue;

use crate::common::{self, D_IN};

fn load(bytes: &[u8]) -> Result<Estimator, RuntimeError> {
    Estimator::from_bytes(bytes, common::spec())
}

fn edited(edit: impl FnOnce(&mut ModelProto)) -> Result<Estimator, RuntimeError> {
    let mut p = common::proto(&common::geom_network(&["in", "near"], 5));
    edit(&mut p);
    load(&common::encode(&p))
}

#[test]
fn a_node_geom_file_loads_and_declares_its_input() {
    let est = load(&common::bytes(&common::geom_network(&["in", "near"], 5))).expect("load");
    assert!(est.metadata().node_geom);
    assert_eq!(est.metadata().all[NODE_GEOM_KEY], "w,h,moved");
    // A format-1 file without the key is what it always was.
    let plain = load(&common::bytes(&common::network(&["in", "near"], 5))).expect("load");
    assert!(!plain.metadata().node_geom);
}

#[test]
fn metadata_and_graph_that_disagree_on_node_geom_are_rejected() {
    // The key without the input.
    let e = edited(|p| p.graph.as_mut().expect("graph").input.retain(|i| i.name != "node_geom"))
        .unwrap_err();
    assert!(matches!(e, RuntimeError::NodeGeomMismatch { declared: true }), "{e}");
    assert!(e.to_string().contains("declares `node_geom`"), "{e}");
    // The input without the key.
    let e = edited(|p| p.metadata_props.retain(|m| m.key != NODE_GEOM_KEY)).unwrap_err();
    assert!(matches!(e, RuntimeError::NodeGeomMismatch { declared: false }), "{e}");
    // A value other than the documented columns.
    let e = edited(|p| {
        let m = p.metadata_props.iter_mut().find(|m| m.key == NODE_GEOM_KEY).expect("key");
        m.value = "w,h".into();
    })
    .unwrap_err();
    assert!(matches!(e, RuntimeError::BadMetadata { key: NODE_GEOM_KEY, .. }), "{e}");
    // The declared input with the wrong shape or type.
    let geom_type = |p: &mut ModelProto| -> tract_onnx::pb::type_proto::Tensor {
        let g = p.graph.as_mut().expect("graph");
        let v = g.input.iter_mut().find(|v| v.name == "node_geom").expect("node_geom");
        match v.r#type.as_mut().and_then(|t| t.value.as_mut()) {
            Some(TypeValue::TensorType(t)) => t.clone(),
            _ => panic!("no tensor type"),
        }
    };
    let set = |p: &mut ModelProto, t: tract_onnx::pb::type_proto::Tensor| {
        let g = p.graph.as_mut().expect("graph");
        let v = g.input.iter_mut().find(|v| v.name == "node_geom").expect("node_geom");
        v.r#type.as_mut().expect("type").value = Some(TypeValue::TensorType(t));
    };
    let e = edited(|p| {
        let mut t = geom_type(p);
        t.shape.as_mut().expect("shape").dim[1].value = Some(DimValue::DimValue(4));
        set(p, t);
    })
    .unwrap_err();
    assert!(
        matches!(&e, RuntimeError::WrongDim { tensor: "node_geom", axis: 1, expected, .. } if expected == "3"),
        "{e}"
    );
    let e = edited(|p| {
        let mut t = geom_type(p);
        t.shape.as_mut().expect("shape").dim[0].value = Some(DimValue::DimValue(7));
        set(p, t);
    })
    .unwrap_err();
    assert!(matches!(e, RuntimeError::WrongDim { tensor: "node_geom", axis: 0, .. }), "{e}");
    let e = edited(|p| {
        let mut t = geom_type(p);
        t.elem_type = 7;
        set(p, t);
    })
    .unwrap_err();
    assert!(matches!(e, RuntimeError::WrongDtype { tensor: "node_geom", found: 7, .. }), "{e}");
    // Not last among the inputs.
    let e = edited(|p| p.graph.as_mut().expect("graph").input.swap(6, 7)).unwrap_err();
    assert!(matches!(e, RuntimeError::WrongOrder { tensor: "edge_pred", position: 6, .. }), "{e}");
}

fn boxes() -> Vec<Aabb> {
    common::scene7().boxes().to_vec()
}

fn features() -> Vec<f32> {
    common::normals(&mut SplitMix64::new(11), 7 * D_IN)
}

#[test]
fn geometry_is_required_by_node_geom_models_only_and_checked() {
    let geom = load(&common::bytes(&common::geom_network(&["in", "near"], 5))).expect("load");
    let plain = load(&common::bytes(&common::network(&["in", "near"], 5))).expect("load");
    let (b, f) = (boxes(), features());
    let zero = Vector::new(0.0, 0.0);
    let good: Vec<NodeGeom> = b.iter().map(|x| [2.0 * x.size().x, 2.0 * x.size().y, 0.0]).collect();
    let session = |est: &Estimator, g: Option<&[NodeGeom]>| {
        Session::with_geometry(est, &b, &f, zero, g).map(|_| ())
    };
    session(&geom, Some(&good)).expect("good geometry");
    assert!(matches!(session(&geom, None), Err(RuntimeError::NodeGeomRequired)));
    assert!(matches!(Session::from_boxes(&geom, &b, &f), Err(RuntimeError::NodeGeomRequired)));
    assert!(matches!(session(&plain, Some(&good)), Err(RuntimeError::NodeGeomNotAccepted)));
    session(&plain, None).expect("a plain model without geometry");
    let bad = |edit: &dyn Fn(&mut Vec<NodeGeom>)| {
        let mut g = good.clone();
        edit(&mut g);
        session(&geom, Some(&g)).unwrap_err()
    };
    assert!(matches!(
        bad(&|g| {
            g.pop();
        }),
        RuntimeError::NodeGeomLength { expected: 7, found: 6 }
    ));
    assert!(matches!(
        bad(&|g| g[2][1] = f32::NAN),
        RuntimeError::NonFiniteInput { what: "node_geom", step: None, index: 7 }
    ));
    assert!(matches!(bad(&|g| g[3][0] = -0.1), RuntimeError::NegativeSize { node: 3, .. }));
    assert!(matches!(bad(&|g| g[4][2] = 0.5), RuntimeError::MovedFlag { node: 4, value: 0.5 }));
    let e = bad(&|g| {
        g[1][2] = 1.0;
        g[5][2] = 1.0;
    });
    assert!(matches!(e, RuntimeError::SeveralMoved { first: 1, second: 5 }), "{e}");
    // Zero sizes and one moved node are fine.
    let mut g = good.clone();
    g[0] = [0.0, 0.0, 1.0];
    session(&geom, Some(&g)).expect("a zero size and one moved node");
}

/// The step "left of the gray cube" run by hand on `est` over [`boxes`] with `features` and
/// the geometry `geom`, node 1 left out of the references when `moved_is_node_1`.
fn left_of_gray_cube(
    est: &Estimator,
    enc: &impl TextEncoder,
    features: &[f32],
    geom: &[NodeGeom],
    moved_is_node_1: bool,
) -> StepOutputs {
    let b = boxes();
    let mut s = Session::with_geometry(est, &b, features, Vector::new(0.0, 0.0), Some(geom))
        .expect("session");
    if moved_is_node_1 {
        s.exclude_reference(1).expect("exclude");
    }
    let r = enc.encode("gray cube").expect("encode");
    let q = enc.encode(Predicate::Left.phrase()).expect("encode");
    s.step(lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q })
        .expect("step")
        .outputs
        .clone()
}

#[test]
fn the_pipeline_feeds_sizes_in_model_units_and_flags_the_moved_object() {
    let (p, enc) = common::pipeline(&common::geom_network(&["in", "near"], 5));
    let labels = [
        "brown box",
        "red cube",
        "blue ring",
        "green bowl",
        "gray cube",
        "cyan ring",
        "yellow bowl",
    ];
    let b = boxes();
    let objects = common::labelled_scene7(labels);
    let relations = [RelationInput::text(Predicate::Left, "gray cube")];
    let options = PlacementOptions { top_k: 0, ..PlacementOptions::default() };
    let ground = |objects: &[ObjectInput<'_>], moved: Option<u32>| {
        let scene = SceneInput { workspace: default_workspace(), objects };
        let moved = Moved { object: moved.map(ObjectRef::Id), footprint: None, pick: None };
        p.ground(&scene, &moved, &relations, &options).expect("ground")
    };
    // Object 5 (node 1) moves.
    let placed = ground(&objects, Some(5));
    assert_eq!(placed.moved, Some(1));

    // The same step run by hand on the estimator with the geometry written out: each size
    // doubled (0.5 m per model unit) and the flag on node 1 gives the pipeline's outputs bit
    // for bit. The default workspace is centred on the model's range, so no shift.
    let mut features = Vec::new();
    for l in labels {
        features.extend(enc.encode(l).expect("encode"));
    }
    let run = |geom: &[NodeGeom]| left_of_gray_cube(p.estimator(), &enc, &features, geom, true);
    let want: Vec<NodeGeom> = b
        .iter()
        .enumerate()
        .map(|(j, x)| [2.0 * x.size().x, 2.0 * x.size().y, if j == 1 { 1.0 } else { 0.0 }])
        .collect();
    assert_eq!(placed.steps[0].outputs, run(&want));
    // Sizes in metres, or the flag on another node, would be other inputs: other outputs.
    let metres: Vec<NodeGeom> = want.iter().map(|g| [g[0] / 2.0, g[1] / 2.0, g[2]]).collect();
    assert_ne!(run(&metres).log_w, placed.steps[0].outputs.log_w);
    let mut other = want.clone();
    other[1][2] = 0.0;
    other[2][2] = 1.0;
    assert_ne!(run(&other).log_w, placed.steps[0].outputs.log_w);

    // Through the pipeline: a size change moves the outputs, and so does the moved object.
    let mut wider = objects.clone();
    wider[6].size = [0.1, 0.05];
    assert_ne!(ground(&wider, Some(5)).steps[0].outputs.log_w, placed.steps[0].outputs.log_w);
    let none = ground(&objects, None);
    assert_eq!(none.moved, None);
    assert_ne!(none.steps[0].outputs.log_w, placed.steps[0].outputs.log_w);
    // No moved object in the scene: every flag is 0.
    let unflagged: Vec<NodeGeom> = want.iter().map(|g| [g[0], g[1], 0.0]).collect();
    let by_hand = left_of_gray_cube(p.estimator(), &enc, &features, &unflagged, false);
    assert_eq!(none.steps[0].outputs, by_hand);
    // A footprint given apart from the scene moves no node either.
    let scene = SceneInput { workspace: default_workspace(), objects: &objects };
    let moved = Moved { object: None, footprint: Some(Vector::new(0.04, 0.04)), pick: None };
    let apart = p.ground(&scene, &moved, &relations, &options).expect("ground");
    assert_eq!(apart.steps[0].outputs, by_hand);
}

#[test]
fn a_plain_model_through_the_pipeline_ignores_geometry() {
    // The same seed without the option: the pipeline feeds it the format-1 inputs, and its
    // outputs do not depend on the sizes beyond what the boxes' centres and edges say.
    let (p, _) = common::pipeline(&common::network(&["in", "near"], 5));
    assert!(!p.estimator().metadata().node_geom);
    let objects = [
        ObjectInput {
            id: 1,
            center: [0.2, 0.2],
            size: [0.05, 0.05],
            label: Some("red cube"),
            feature: None,
            score: None,
        },
        ObjectInput {
            id: 2,
            center: [0.7, 0.3],
            size: [0.05, 0.05],
            label: Some("blue bowl"),
            feature: None,
            score: None,
        },
    ];
    let mut resized = objects;
    resized[1].size = [0.06, 0.04];
    let relations = [RelationInput::text(Predicate::Right, "blue bowl")];
    let options = PlacementOptions { top_k: 0, ..PlacementOptions::default() };
    let moved = Moved { object: Some(ObjectRef::Id(1)), footprint: None, pick: None };
    let g = |o: &[ObjectInput<'_>]| {
        p.ground(
            &SceneInput { workspace: default_workspace(), objects: o },
            &moved,
            &relations,
            &options,
        )
        .expect("ground")
        .steps[0]
            .outputs
            .clone()
    };
    assert_eq!(g(&objects), g(&resized));
}
