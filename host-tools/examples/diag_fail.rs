//! Scratch diagnosis (not committed): why composite / comp-one-step episodes fail.
use lingo_host_tools::bench::check::score_placement;
use lingo_host_tools::bench::dataset;
use lingo_host_tools::bench::task::{Split, Task};
use lingo_runtime::{Moved, ObjectRef, Pipeline, PlacementOptions, RelationInput, SceneInput};
use std::collections::BTreeMap;

fn main() -> anyhow::Result<()> {
    let task = std::env::args().nth(1).unwrap_or("composite".into());
    let task = Task::from_name(&task).unwrap();
    let p = Pipeline::load(&lingo_host_tools::bench::lingo::default_model_path())?;
    let eps = dataset::generate_split(task, Split::Test, task.default_n(Split::Test), None)?;
    let options = PlacementOptions { top_k: 0, entropy: false, ..PlacementOptions::default() };
    let mut cats: BTreeMap<String, usize> = BTreeMap::new();
    let mut preds: BTreeMap<String, usize> = BTreeMap::new();
    let mut by_rel: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
    for ep in &eps {
        let objects = lingo_host_tools::ground::object_inputs(&ep.scene);
        let relations: Vec<RelationInput<'_>> = ep.parse.iter().map(|s| RelationInput::text(s.predicate, &s.reference)).collect();
        let scene = SceneInput { workspace: ep.scene.workspace_box()?, objects: &objects };
        let moved = Moved { object: Some(ObjectRef::Id(ep.target)), footprint: None };
        let placed = p.ground(&scene, &moved, &relations, &options)?;
        let s = score_placement(ep, placed.grounding.goal.point);
        let e = by_rel.entry(ep.checks.len()).or_default();
        e.0 += 1;
        if s.success { continue; }
        e.1 += 1;
        let mut line = format!("ep {} rel {}:", ep.index, ep.checks.len());
        for (k, (c, v)) in ep.checks.iter().zip(&s.per_check).enumerate() {
            if *v >= 1.0 - 1e-6 { continue; }
            let att = ep.scene.objects[placed.steps[k].attended].id;
            let ok_ref = c.references.contains(&att);
            let ref_label = ep.scene.object(c.references[0]).map(|o| o.label.clone()).unwrap_or_default();
            let twins = ep.scene.objects.iter().filter(|o| o.label == ref_label && o.id != ep.target).count();
            let pinned = placed.grounding.mixtures[k].components().len() < objects.len() - 1;
            let cat = if ok_ref { "right-object" } else if twins > 1 && pinned { "twin" } else if !pinned { "lexicon-miss" } else { "wrong-pinned" };
            *cats.entry(cat.into()).or_default() += 1;
            *preds.entry(format!("{:?}/{cat}", c.predicate)).or_default() += 1;
            line += &format!(" [{:?} '{}' ref '{}' {cat}]", c.predicate, ep.parse[k].reference, ref_label);
        }
        println!("{line}");
    }
    println!("{cats:?}");
    println!("{preds:?}");
    println!("by relations (episodes, failures): {by_rel:?}");
    Ok(())
}
