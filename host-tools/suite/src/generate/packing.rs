//! CLIPort packing: "pack the {obj} in the brown box", scored by the fraction of the placed
//! footprint inside the container.

use lingo_core::{Aabb, Vector};

use super::{Built, Draft, Step};
use crate::episode::Metric;
use crate::rng::Rng;
use crate::task::{Packing, Split};
use crate::vocab::{
    GOOGLE_SEEN, GOOGLE_UNSEEN_TEST, GOOGLE_UNSEEN_TRAIN, PACKING_CONTAINER, PACKING_SHAPES_TEST,
    PACKING_SHAPES_TRAIN,
};
use lingo_core::Predicate;

/// The object names a variant draws from on a split (the unseen variants use disjoint lists).
pub(crate) fn names(p: Packing, split: Split) -> &'static [&'static str] {
    match (p, split) {
        (Packing::SeenGoogle, _) => &GOOGLE_SEEN,
        (Packing::UnseenGoogle, Split::Train) => &GOOGLE_UNSEEN_TRAIN,
        (Packing::UnseenGoogle, _) => &GOOGLE_UNSEEN_TEST,
        (Packing::UnseenShapes, Split::Train) => &PACKING_SHAPES_TRAIN,
        (Packing::UnseenShapes, _) => &PACKING_SHAPES_TEST,
    }
}

/// Google objects: a 0.20-0.35 m container and 3-9 objects of 0.05-0.10 m (4-10 objects in
/// all, as the paper says); shapes: a 0.10-0.15 m container and five distinct 0.08 m shapes
/// (CLIPort's packing-shapes). Every object starts outside the container.
pub(super) fn build(rng: &mut Rng, p: Packing, split: Split) -> Option<Built> {
    let shapes = p == Packing::UnseenShapes;
    let mut d = Draft::default();
    let container_size = if shapes {
        Vector::new(rng.range(0.10, 0.15), rng.range(0.10, 0.15))
    } else {
        Vector::new(rng.range(0.20, 0.35), rng.range(0.20, 0.35))
    };
    let container = d.place(rng, PACKING_CONTAINER, container_size, &[])?;
    let count = if shapes { 5 } else { rng.int(3, 9) };
    let mut pool: Vec<&str> = names(p, split).to_vec();
    rng.shuffle(&mut pool);
    for name in pool.iter().take(count) {
        let size = if shapes {
            Vector::new(0.08, 0.08)
        } else {
            Vector::new(rng.range(0.05, 0.10), rng.range(0.05, 0.10))
        };
        d.place(rng, name, size, &[])?;
    }
    // The moved object is one of the objects, never the container (draft index 0).
    let moved = rng.int(1, count);
    let cbox = d.boxes[container];
    let region = Aabb::from_center_size(cbox.center(), cbox.size()).ok()?;
    let goal = d.sample_goal(rng, moved, region, &[container], |q| {
        d.holds(Metric::Packing, Predicate::In, moved, q, container, 0.0)
    })?;
    let moved_label = d.labels[moved].clone();
    let instruction = format!("pack the {moved_label} in the {PACKING_CONTAINER}");
    let step = Step {
        phrase: PACKING_CONTAINER.to_string(),
        reference: container,
        rel: Predicate::In,
        accepted: vec![container],
    };
    Some(Built {
        draft: d,
        moved,
        moved_phrase: moved_label,
        steps: vec![step],
        goal,
        instruction,
        metric: Metric::Packing,
    })
}
