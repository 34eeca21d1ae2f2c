//! Rule 4 of the pipeline: a step whose reference the lexicon matched to one label text keeps
//! only the objects with that label (twins included) in its mixture, whether the caller embedded
//! the phrase or not; an unmatched phrase, or the rule switched off, leaves every object but
//! the moved one to the network's weights.

use lingo_core::{Point, Predicate, default_workspace};
use lingo_encoders::TextEncoder;
use lingo_runtime::{Moved, ObjectRef, Placement, PlacementOptions, RelationInput, SceneInput};

use crate::common;

const LABELS: [&str; 7] =
    ["brown box", "red cube", "blue ring", "red cube", "gray cube", "cyan ring", "yellow bowl"];

/// The centres each step's mixture kept, in step order.
fn kept(placed: &Placement) -> Vec<Vec<Point>> {
    placed
        .grounding
        .mixtures
        .iter()
        .map(|m| m.components().iter().map(|c| c.center()).collect())
        .collect()
}

#[test]
fn a_matched_reference_keeps_its_labels_objects_and_an_unmatched_one_keeps_all() {
    let (p, enc) = common::pipeline(&common::geom_network(&["in", "near"], 5));
    let objects = common::labelled_scene7(LABELS);
    let centres: Vec<Point> =
        objects.iter().map(|o| Point::new(o.center[0], o.center[1])).collect();
    let scene = SceneInput { workspace: default_workspace(), objects: &objects };
    // Object 5 (node 4, the gray cube) moves.
    let moved = Moved { object: Some(ObjectRef::Id(objects[4].id)), footprint: None, pick: None };
    let relations = [
        // WordNet: "scarlet" for "red", "block" for "cube": the two red cubes, nodes 1 and 3.
        RelationInput::text(Predicate::Left, "the scarlet block"),
        // No label is covered: every object but the moved one.
        RelationInput::text(Predicate::Above, "purple elephant"),
        // The moved object's own label matches nothing else: no restriction either.
        RelationInput::text(Predicate::Below, "gray cube"),
        // "ring" names two labels of different texts: the network decides.
        RelationInput::text(Predicate::Right, "ring"),
    ];
    let options = PlacementOptions { top_k: 0, entropy: false, ..PlacementOptions::default() };
    let placed = p.ground(&scene, &moved, &relations, &options).expect("ground");
    let all_but_moved: Vec<Point> = (0..7).filter(|&j| j != 4).map(|j| centres[j]).collect();
    assert_eq!(
        kept(&placed),
        vec![
            vec![centres[1], centres[3]],
            all_but_moved.clone(),
            all_but_moved.clone(),
            all_but_moved.clone()
        ]
    );
    // The attended object of the pinned step is one of the twins.
    assert!([1, 3].contains(&placed.steps[0].attended), "{}", placed.steps[0].attended);

    // The same steps: the network's outputs do not change, only the mixture does.
    let off = PlacementOptions { pinned_references: false, ..options.clone() };
    let free = p.ground(&scene, &moved, &relations, &off).expect("ground");
    assert_eq!(kept(&free), vec![all_but_moved; 4]);
    for (a, b) in placed.steps.iter().zip(&free.steps) {
        assert_eq!(a.outputs, b.outputs);
    }
    // A caller that embeds the phrase itself (the daemon's embedded mode) is pinned the same.
    let (r, q) = (
        enc.encode("the scarlet block").expect("encode"),
        enc.encode(Predicate::Left.phrase()).expect("encode"),
    );
    let embedded = [RelationInput { embeddings: Some((&r[..], &q[..])), ..relations[0] }];
    assert_eq!(
        kept(&p.ground(&scene, &moved, &embedded, &options).expect("ground"))[0],
        vec![centres[1], centres[3]]
    );
    // Without canonical references there is nothing to pin.
    let plain = PlacementOptions { canonical_references: false, ..options };
    assert_eq!(kept(&p.ground(&scene, &moved, &relations, &plain).expect("ground"))[0].len(), 6);
}
