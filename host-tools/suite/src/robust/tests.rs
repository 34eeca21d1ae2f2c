//! Tests of the robustness suite's perturbation rules and its evaluation loop.

use super::*;
use crate::dataset::generate_split;
use crate::grounder::Oracle;
use crate::task::{Split, Task};

/// A few test episodes of every task.
fn episodes(per_task: u32) -> Vec<Episode> {
    Task::ALL
        .iter()
        .flat_map(|t| generate_split(*t, Split::Test, per_task, None).unwrap())
        .collect()
}

fn boxes(ep: &Episode) -> Vec<(u32, Aabb)> {
    ep.scene.objects.iter().map(|o| (o.id, o.bbox().unwrap())).collect()
}

#[test]
fn perturbations_are_deterministic_and_levels_share_their_draws() {
    let eps = episodes(2);
    for v in Variant::ALL {
        for &l in v.levels() {
            for ep in &eps {
                assert_eq!(
                    perturb(ep, v, l).unwrap(),
                    perturb(ep, v, l).unwrap(),
                    "{} {l}",
                    v.name()
                );
            }
        }
    }
    // The 2 cm jitter is the 1 cm jitter doubled (away from the clamped table edge).
    let ep = &eps[eps.len() - 1];
    let (a, b) = (
        perturb(ep, Variant::Jitter, 0.01).unwrap().seen,
        perturb(ep, Variant::Jitter, 0.02).unwrap().seen,
    );
    for ((o, x), y) in ep.scene.objects.iter().zip(&a.scene.objects).zip(&b.scene.objects) {
        let (dx, dy) = (x.center[0] - o.center[0], y.center[0] - o.center[0]);
        if (0.06..0.94).contains(&o.center[0]) {
            assert!((dy - 2.0 * dx).abs() < 1e-5, "{dx} {dy}");
        }
    }
    // Another seed gives another jitter.
    let mut other = ep.clone();
    other.seed += 1;
    assert_ne!(
        perturb(ep, Variant::Jitter, 0.01).unwrap().seen,
        perturb(&other, Variant::Jitter, 0.01).unwrap().seen
    );
    assert!(perturb(ep, Variant::Jitter, -1.0).is_err());
    assert_eq!(Variant::from_name("edge"), Some(Variant::Edge));
    assert!(Variant::unknown("fog").to_string().contains("known variants: jitter, size"));
}

#[test]
fn perception_noise_leaves_the_truth_alone_and_level_zero_is_clean() {
    for ep in episodes(2) {
        for v in [Variant::Jitter, Variant::Size, Variant::Synonyms] {
            let p = perturb(&ep, v, v.levels()[v.levels().len() - 1]).unwrap();
            assert_eq!(p.truth, ep, "{}", v.name());
            let swappable = ep
                .scene
                .objects
                .iter()
                .any(|o| o.label.split(' ').any(|w| !synonyms(w).is_empty()));
            if v != Variant::Synonyms || swappable {
                assert_ne!(p.seen.scene, ep.scene, "{} changed nothing in {}", v.name(), ep.task);
            }
            assert_eq!(
                (&p.seen.parse, &p.seen.checks, p.seen.goal),
                (&ep.parse, &ep.checks, ep.goal)
            );
            let clean = perturb(&ep, v, 0.0).unwrap();
            assert_eq!((clean.truth, clean.seen), (ep.clone(), ep.clone()), "{}", v.name());
        }
        for v in [Variant::Distractors, Variant::Crowd, Variant::Origin] {
            let clean = perturb(&ep, v, 0.0).unwrap();
            assert_eq!((clean.truth, clean.seen), (ep.clone(), ep.clone()), "{}", v.name());
        }
    }
}

#[test]
fn jitter_sigma_statistics_are_roughly_right() {
    let eps = episodes(10);
    for sigma in [0.005f32, 0.02] {
        let mut d: Vec<f32> = Vec::new();
        let mut rel: Vec<f32> = Vec::new();
        for ep in &eps {
            let c = perturb(ep, Variant::Jitter, sigma).unwrap().seen;
            let s = perturb(ep, Variant::Size, sigma * 10.0).unwrap().seen;
            for ((o, x), y) in ep.scene.objects.iter().zip(&c.scene.objects).zip(&s.scene.objects) {
                d.extend([x.center[0] - o.center[0], x.center[1] - o.center[1]]);
                rel.extend([y.size[0] / o.size[0] - 1.0, y.size[1] / o.size[1] - 1.0]);
            }
        }
        let stats = |v: &[f32]| {
            let n = v.len() as f32;
            let mean = v.iter().sum::<f32>() / n;
            (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / n).sqrt())
        };
        let (m, sd) = stats(&d);
        assert!(
            d.len() > 2000 && m.abs() < 0.1 * sigma && (sd / sigma - 1.0).abs() < 0.1,
            "centre {sigma}: {m} {sd}"
        );
        let (m, sd) = stats(&rel);
        let want = sigma * 10.0;
        assert!(m.abs() < 0.1 * want && (sd / want - 1.0).abs() < 0.1, "size {want}: {m} {sd}");
    }
}

#[test]
fn added_objects_are_real_new_and_clear_of_everything() {
    for ep in episodes(3) {
        for (v, level) in [(Variant::Distractors, 3.0), (Variant::Crowd, 24.0)] {
            let p = perturb(&ep, v, level).unwrap();
            assert_eq!(p.truth, p.seen);
            let (old, new) = (boxes(&ep), boxes(&p.truth));
            let added: Vec<&(u32, Aabb)> =
                new.iter().filter(|(id, _)| ep.scene.object(*id).is_none()).collect();
            let want =
                if v == Variant::Distractors { 3 } else { 24usize.saturating_sub(old.len()) };
            assert_eq!(added.len(), want, "{} {}", ep.task, v.name());
            assert_eq!(new.len(), old.len() + added.len());
            let ws = p.truth.scene.workspace_box().unwrap();
            let t = ep.scene.object(ep.target).unwrap();
            let goal = Aabb::from_center_size(
                Point::new(ep.goal[0], ep.goal[1]),
                Vector::new(t.size[0], t.size[1]),
            )
            .unwrap();
            for (id, b) in &added {
                assert!(ws.contains_box(b));
                assert!(!b.overlaps(&goal), "{} covers the goal", id);
                assert!(
                    new.iter().filter(|(o, _)| o != id).all(|(_, o)| !b.overlaps(o)),
                    "{} overlaps",
                    id
                );
                let label = &p.truth.scene.object(*id).unwrap().label;
                assert_eq!(
                    p.truth.scene.objects.iter().filter(|o| &o.label == label).count(),
                    1,
                    "{label}"
                );
            }
            assert_eq!(score_placement(&p.truth, Point::new(ep.goal[0], ep.goal[1])).score, 1.0);
        }
    }
}

#[test]
fn synonym_labels_swap_every_word_that_has_synonyms() {
    for ep in episodes(1) {
        let all = perturb(&ep, Variant::Synonyms, 1.0).unwrap().seen;
        let half = perturb(&ep, Variant::Synonyms, 0.5).unwrap().seen;
        for ((o, a), h) in ep.scene.objects.iter().zip(&all.scene.objects).zip(&half.scene.objects)
        {
            for ((w, x), y) in o.label.split(' ').zip(a.label.split(' ')).zip(h.label.split(' ')) {
                if synonyms(w).is_empty() {
                    assert_eq!((w, w), (x, y));
                } else {
                    assert!(synonyms(w).contains(&x), "{w} -> {x}");
                    assert!(y == w || y == x, "{w}: {y} is neither {w} nor {x}");
                }
            }
        }
    }
}

#[test]
fn workspace_origin_and_edge_variants_keep_every_object_on_the_table() {
    let eps = episodes(3);
    for v in [Variant::Workspace, Variant::Origin, Variant::Edge] {
        for &level in v.levels() {
            let mut cut = 0;
            for ep in &eps {
                let p = perturb(ep, v, level).unwrap();
                assert_eq!(p.truth, p.seen);
                let ws = p.truth.scene.workspace_box().unwrap();
                for (id, b) in boxes(&p.truth) {
                    let was_inside = ep
                        .scene
                        .workspace_box()
                        .unwrap()
                        .contains_box(&ep.scene.object(id).unwrap().bbox().unwrap());
                    assert!(
                        !was_inside || ws.contains_box(&b),
                        "{} {} {level}: #{id} off the table",
                        ep.task,
                        v.name()
                    );
                }
                let t = p.truth.scene.object(p.truth.target).unwrap();
                let goal = Aabb::from_center_size(
                    Point::new(p.truth.goal[0], p.truth.goal[1]),
                    Vector::new(t.size[0], t.size[1]),
                )
                .unwrap();
                assert!(ws.contains_box(&goal), "{} {} {level}", ep.task, v.name());
                match v {
                    Variant::Workspace => {
                        assert!(
                            (ws.size().x - level).abs() < 1e-5 && ws.min() == Point::new(0.0, 0.0)
                        );
                    }
                    Variant::Origin => assert!(
                        ((ws.min().x.powi(2) + ws.min().y.powi(2)).sqrt() - level).abs() < 1e-4
                    ),
                    _ => cut += usize::from(ws.area() < workspace(ep).area() - 1e-6),
                }
                if v == Variant::Edge && level >= 1.0 {
                    assert_eq!(&p.truth, ep, "a 1 m strip leaves the table uncut");
                }
                // Translations and cuts keep the goal right; shrinking may break distances.
                if !(v == Variant::Workspace && level < 1.0) {
                    let s = score_placement(&p.truth, Point::new(p.truth.goal[0], p.truth.goal[1]));
                    assert_eq!(s.score, 1.0, "{} {} {level}", ep.task, v.name());
                }
            }
            let directional = eps.iter().filter(|e| applies(Variant::Edge, e)).count();
            assert!(eps.iter().all(|e| applies(Variant::Jitter, e)) && directional < eps.len());
            if v == Variant::Edge && level <= 0.05 {
                assert!(cut * 2 > directional, "edge {level}: only {cut} of {directional} cut");
            }
        }
    }
}

#[test]
fn evaluation_scores_the_seen_goal_against_the_truth() {
    let eps = generate_split(Task::Composite, Split::Test, 12, None).unwrap();
    let pairs: Vec<Perturbed> =
        eps.iter().map(|e| perturb(e, Variant::Jitter, 0.02).unwrap()).collect();
    let r = evaluate(Variant::Jitter, 0.02, &pairs, &Oracle, &ProgressBar::hidden());
    assert_eq!((r.episodes, r.score, r.success, r.failures), (12, 100.0, 100.0, 0));
    // The seen goal is right, but in the truth the reference lies right of it: "left of"
    // fails, so the score is the truth's.
    let ep = &generate_split(
        Task::Srem(lingo_core::Predicate::Left, crate::task::Colors::Seen),
        Split::Test,
        1,
        None,
    )
    .unwrap()[0];
    let mut wrong = perturb(ep, Variant::Jitter, 0.0).unwrap();
    let r =
        wrong.truth.scene.objects.iter_mut().find(|o| o.id == ep.parse[0].reference_id).unwrap();
    r.center[0] = ep.goal[0] - 0.2;
    let r = evaluate(Variant::Jitter, 0.0, &[wrong], &Oracle, &ProgressBar::hidden());
    assert_eq!((r.score, r.success, r.failures), (0.0, 0.0, 0));
}

#[test]
fn the_absent_variant_leaves_the_instructions_shape_on_no_object() {
    let eps = episodes(3);
    let mut changed = 0;
    for ep in eps.iter().filter(|e| applies(Variant::Absent, e)) {
        let (i, shape) = absent_shape(ep).unwrap();
        let clean = perturb(ep, Variant::Absent, 0.0).unwrap();
        assert_eq!(clean.seen, *ep, "level 0 is the episode unchanged");
        let p = perturb(ep, Variant::Absent, 1.0).unwrap();
        assert_eq!(p.seen, p.truth, "a real change");
        let label = &p.seen.scene.objects[i].label;
        assert_ne!(label, &ep.scene.objects[i].label);
        assert!(
            p.seen.scene.objects.iter().all(|o| o.label.rsplit(' ').next() != Some(shape)),
            "{label}: no object keeps the shape {shape}"
        );
        changed += 1;
    }
    assert!(changed >= 10, "the variant applies to enough episodes: {changed}");
    // The oracle always answers, so it scores 0 where the reference is absent.
    let pairs: Vec<Perturbed> = eps
        .iter()
        .filter(|e| applies(Variant::Absent, e))
        .map(|e| perturb(e, Variant::Absent, 1.0).unwrap())
        .collect();
    let r = evaluate(Variant::Absent, 1.0, &pairs, &Oracle, &ProgressBar::hidden());
    assert_eq!((r.success, r.failures), (0.0, 0));
}

#[test]
fn the_detector_variant_prints_the_detectors_class_names_for_lone_classes() {
    let eps = episodes(3);
    let printed: std::collections::HashSet<&str> =
        lingo_encoders::detectors::classes().unwrap().into_iter().map(|c| c.name).collect();
    let (mut changed, mut renamed) = (0, 0);
    for ep in eps.iter().filter(|e| applies(Variant::Detector, e)) {
        let clean = perturb(ep, Variant::Detector, 0.0).unwrap();
        assert_eq!(clean.seen, *ep, "level 0 is the episode unchanged");
        let p = perturb(ep, Variant::Detector, 1.0).unwrap();
        assert_eq!(p.truth, *ep, "perception noise: the truth is the episode");
        assert_eq!(boxes(&p.seen), boxes(ep), "only labels change");
        assert_eq!((&p.seen.instruction, &p.seen.parse), (&ep.instruction, &ep.parse));
        for ((seen, was), names) in
            p.seen.scene.objects.iter().zip(&ep.scene.objects).zip(detector_names(ep))
        {
            match names {
                Some(_) => {
                    assert!(
                        printed.contains(seen.label.as_str()),
                        "{} as {}",
                        was.label,
                        seen.label
                    );
                    changed += 1;
                    renamed +=
                        usize::from(lingo_encoders::lexicon::label_words(&seen.label) != was.label);
                }
                None => assert_eq!(seen.label, was.label),
            }
        }
    }
    assert!(changed >= 100 && renamed >= 50, "{changed} labels changed, {renamed} renamed");
    // A class two objects end in is left alone: neither could be told from the other.
    let mut two = eps.iter().find(|e| applies(Variant::Detector, e)).unwrap().clone();
    let first = detector_names(&two).iter().position(Option::is_some).unwrap();
    let copy = two.scene.objects[first].label.clone();
    let other = (0..two.scene.objects.len()).find(|&i| i != first).unwrap();
    two.scene.objects[other].label = copy;
    assert!(detector_names(&two)[first].is_none() && detector_names(&two)[other].is_none());
    // Labels of the packing tasks become the detectors' names for them.
    let frypan = Episode {
        scene: crate::scene_file::SceneFile {
            objects: vec![SceneObjectEntry { label: "frypan".into(), ..ep_object(&eps[0]) }],
            ..eps[0].scene.clone()
        },
        ..eps[0].clone()
    };
    assert_eq!(detector_names(&frypan)[0], Some(&[("lvis", "frying_pan")][..]));
}

fn ep_object(ep: &Episode) -> SceneObjectEntry {
    ep.scene.objects[0].clone()
}
