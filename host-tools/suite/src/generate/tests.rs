//! Tests of every generator: feasibility, determinism and split disjointness.

use std::collections::BTreeSet;

use lingo_core::{Aabb, Point, Vector};

use super::generate;
use crate::check::score_placement;
use crate::episode::Episode;
use crate::task::{Packing, Split, Task};
use crate::vocab::{EVAL_COLORS, TRAIN_COLORS, all_instruction_words};
use lingo_core::Predicate;

fn episodes(task: Task, split: Split, n: u32) -> Vec<Episode> {
    (0..n).map(|i| generate(task, split, i, split.seed(None, i)).unwrap()).collect()
}

fn colour_of(label: &str) -> &str {
    label.split(' ').next().unwrap_or("")
}

#[test]
fn every_goal_satisfies_every_check_and_overlaps_nothing() {
    for task in Task::ALL {
        for split in [Split::Train, Split::Val, Split::Test] {
            for ep in episodes(task, split, 24) {
                ep.scene.validate().unwrap();
                let goal = Point::new(ep.goal[0], ep.goal[1]);
                let s = score_placement(&ep, goal);
                assert!(s.success && s.score == 1.0, "{task} {split:?} {}: {s:?}", ep.index);
                assert_eq!(ep.parse.len(), ep.checks.len());
                // The goal footprint stays inside the workspace and clear of every object but
                // the moved one and a reference it is put in or on.
                let target = ep.scene.object(ep.target).unwrap();
                let fp = Aabb::from_center_size(goal, Vector::new(target.size[0], target.size[1]))
                    .unwrap();
                assert!(ep.scene.workspace_box().unwrap().contains_box(&fp), "{task} {}", ep.index);
                let allowed: Vec<u32> = ep
                    .checks
                    .iter()
                    .filter(|c| c.predicate.enters_reference())
                    .flat_map(|c| c.references.iter().copied())
                    .chain([ep.target])
                    .collect();
                for o in ep.scene.objects.iter().filter(|o| !allowed.contains(&o.id)) {
                    assert!(
                        !fp.overlaps(&o.bbox().unwrap()),
                        "{task} {}: goal overlaps object {}",
                        ep.index,
                        o.id
                    );
                }
                // Every gold reference is among the checked ones, and never the moved object.
                for (p, c) in ep.parse.iter().zip(&ep.checks) {
                    assert_eq!(p.predicate, c.predicate);
                    assert!(c.references.contains(&p.reference_id));
                    assert_ne!(p.reference_id, ep.target);
                }
                assert!(ep.instruction.contains(&ep.target_phrase), "{}", ep.instruction);
            }
        }
    }
}

#[test]
fn same_seed_gives_identical_episodes_and_n_only_changes_the_count() {
    for task in Task::ALL {
        let a = generate(task, Split::Test, 3, 10004).unwrap();
        let b = generate(task, Split::Test, 3, 10004).unwrap();
        assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
        assert_ne!(a, generate(task, Split::Test, 4, 10005).unwrap(), "{task}");
    }
}

#[test]
fn unseen_colour_splits_use_their_own_colour_lists() {
    for task in Task::ALL.into_iter().filter(|t| t.name().contains("unseen-colors")) {
        for (split, list) in [(Split::Train, &TRAIN_COLORS), (Split::Test, &EVAL_COLORS)] {
            let mut new_colour = false;
            for ep in episodes(task, split, 40) {
                for o in &ep.scene.objects {
                    assert!(list.contains(&colour_of(&o.label)), "{task} {split:?}: {}", o.label);
                    new_colour |= !TRAIN_COLORS.contains(&colour_of(&o.label));
                }
            }
            assert_eq!(new_colour, split == Split::Test, "{task} {split:?}");
        }
    }
}

#[test]
fn unseen_packing_splits_are_disjoint() {
    for p in [Packing::UnseenGoogle, Packing::UnseenShapes] {
        let labels = |split| -> BTreeSet<String> {
            episodes(Task::Packing(p), split, 60)
                .iter()
                .map(|e| e.scene.object(e.target).unwrap().label.clone())
                .collect()
        };
        let (train, test, val) = (labels(Split::Train), labels(Split::Test), labels(Split::Val));
        assert!(
            train.is_disjoint(&test),
            "{p:?}: {:?}",
            train.intersection(&test).collect::<Vec<_>>()
        );
        assert!(train.is_disjoint(&val));
        assert!(train.len() > 5 && test.len() > 5);
    }
    // The seen variant really shares its objects between train and test.
    let t = Task::Packing(Packing::SeenGoogle);
    let train: BTreeSet<String> = episodes(t, Split::Train, 60)
        .iter()
        .map(|e| e.scene.object(e.target).unwrap().label.clone())
        .collect();
    let test: BTreeSet<String> = episodes(t, Split::Test, 60)
        .iter()
        .map(|e| e.scene.object(e.target).unwrap().label.clone())
        .collect();
    assert!(!train.is_disjoint(&test));
}

#[test]
fn composite_depths_identical_objects_and_synonyms_follow_the_split() {
    let test = episodes(Task::Composite, Split::Test, 300);
    for d in 1..=6 {
        assert_eq!(test.iter().filter(|e| e.depth() == d).count(), 50, "depth {d}");
    }
    let twins = test.iter().filter(|e| {
        let labels: BTreeSet<&str> = e.scene.objects.iter().map(|o| o.label.as_str()).collect();
        labels.len() < e.scene.objects.len()
    });
    assert!(twins.count() > 30);
    let words = all_instruction_words();
    let synonym_used = test
        .iter()
        .any(|e| e.parse.iter().any(|p| p.reference.split(' ').any(|w| words.contains(&w))));
    assert!(synonym_used, "no synonym in 300 test instructions");
    for e in episodes(Task::Composite, Split::Train, 100) {
        assert!((1..=3).contains(&e.depth()));
        let labels: BTreeSet<&str> = e.scene.objects.iter().map(|o| o.label.as_str()).collect();
        assert_eq!(
            labels.len(),
            e.scene.objects.len(),
            "identical objects in train episode {}",
            e.index
        );
        let preds: BTreeSet<Predicate> = e.checks.iter().map(|c| c.predicate).collect();
        assert_eq!(preds.len(), e.depth(), "repeated predicate in train episode {}", e.index);
        assert!(
            !e.instruction.split(' ').any(|w| words.contains(&w)),
            "synonym in train: {}",
            e.instruction
        );
        // Train phrases are the canonical labels.
        for p in &e.parse {
            assert_eq!(p.reference, e.scene.object(p.reference_id).unwrap().label);
        }
    }
}

#[test]
fn task_shapes_match_the_reference() {
    for ep in episodes(Task::ParagonSimple, Split::Test, 50) {
        assert_eq!(ep.depth(), 1);
        let labels: BTreeSet<&str> = ep.scene.objects.iter().map(|o| o.label.as_str()).collect();
        assert!(
            labels.len() < ep.scene.objects.len(),
            "no identical objects in episode {}",
            ep.index
        );
    }
    for ep in episodes(Task::ParagonCompositional, Split::Test, 50) {
        assert_eq!(ep.depth(), 2);
    }
    for ep in episodes(Task::CompOneStep(crate::task::Colors::Seen), Split::Test, 50) {
        assert!((2..=4).contains(&ep.depth()));
        let refs: BTreeSet<u32> = ep.parse.iter().map(|p| p.reference_id).collect();
        assert_eq!(refs.len(), ep.depth(), "repeated reference");
        assert!((4..=7).contains(&ep.scene.objects.len()));
    }
    for t in Task::ALL.into_iter().filter(|t| matches!(t, Task::Srem(..) | Task::Distance(..))) {
        for ep in episodes(t, Split::Test, 30) {
            assert!((4..=6).contains(&ep.scene.objects.len()), "{t}");
            assert!(ep.instruction.starts_with("put the "));
        }
    }
    let ep = &episodes(Task::Srem(Predicate::Above, crate::task::Colors::Seen), Split::Test, 1)[0];
    assert!(ep.instruction.contains(" behind the "), "{}", ep.instruction);
    let ep = &episodes(Task::Packing(Packing::SeenGoogle), Split::Test, 1)[0];
    assert!(
        ep.instruction.starts_with("pack the ") && ep.instruction.ends_with(" in the brown box")
    );
}

#[test]
fn language_goals_meet_their_checks_on_free_ground() {
    for task in Task::LANGUAGE {
        for split in [Split::Val, Split::Test] {
            for ep in episodes(task, split, 60) {
                ep.scene.validate().unwrap();
                let goal = Point::new(ep.goal[0], ep.goal[1]);
                let s = score_placement(&ep, goal);
                assert!(s.success && s.score == 1.0, "{task} {split:?} {}: {s:?}", ep.index);
                let target = ep.scene.object(ep.target).unwrap();
                let fp = Aabb::from_center_size(goal, Vector::new(target.size[0], target.size[1]))
                    .unwrap();
                assert!(ep.scene.workspace_box().unwrap().contains_box(&fp), "{task} {}", ep.index);
                for o in ep.scene.objects.iter().filter(|o| o.id != ep.target) {
                    assert!(
                        !fp.overlaps(&o.bbox().unwrap()),
                        "{task} {}: overlaps {}",
                        ep.index,
                        o.id
                    );
                }
                for p in &ep.parse {
                    assert_ne!(p.reference_id, ep.target, "{task} {}", ep.index);
                }
                assert!(ep.action.is_some(), "{task} {}", ep.index);
                // 5 cm off the stated place breaks a distance check (towards the reference)
                // and a between check (across the line of centres): the checks measure what
                // the instruction states, not just a side.
                for c in &ep.checks {
                    let at = |id: u32| {
                        let o = ep.scene.object(id).unwrap();
                        Point::new(o.center[0], o.center[1])
                    };
                    let r = at(c.references[0]);
                    let (dx, dy) = (r.x - goal.x, r.y - goal.y);
                    let n = (dx * dx + dy * dy).sqrt();
                    let shift = match (&c.distance, c.and.first()) {
                        (Some(_), _) => Vector::new(dx / n * 0.05, dy / n * 0.05),
                        (None, Some(&b)) => {
                            let (ux, uy) = (at(b).x - r.x, at(b).y - r.y);
                            let m = (ux * ux + uy * uy).sqrt();
                            Vector::new(-uy / m * 0.05, ux / m * 0.05)
                        }
                        (None, None) => continue,
                    };
                    let off = score_placement(&ep, Point::new(goal.x + shift.x, goal.y + shift.y));
                    assert!(!off.success, "{task} {}: 5 cm off still passes", ep.index);
                }
            }
        }
    }
}

#[test]
fn language_episodes_cover_their_forms() {
    let count = |task: Task, f: &dyn Fn(&crate::episode::Episode) -> bool| {
        episodes(task, Split::Test, 200).iter().filter(|e| f(e)).count()
    };
    let [distances, between, words, referring] = Task::LANGUAGE;
    let ring = |e: &crate::episode::Episode| e.checks[0].distance.is_some_and(|d| d.ring);
    assert!(count(distances, &ring) > 20);
    assert!(count(between, &|e| e.checks.len() == 2) > 30, "between with another relation");
    assert!(count(words, &|e| e.instruction.contains(" it ")) > 20);
    let (moved, refs) = (
        count(referring, &|e| e.target_pick.is_some()),
        count(referring, &|e| e.parse[0].pick.is_some()),
    );
    assert!(moved > 40 && refs > 40, "picked objects to move {moved}, picked references {refs}");
}
