//! Text mode's cost: the pipeline's embedding stage (labels, reference phrases, predicate
//! phrases) for a request in embedded mode, in text mode on a fresh pipeline (every text
//! encoded), and in text mode once the texts are cached, with the shipped model and its static
//! encoder. Prints one table; run `cargo run --release -p lingo-runtime --example bench_text`.

use std::path::Path;
use std::time::{Duration, Instant};

use lingo_core::Predicate;
use lingo_runtime::{
    Moved, ObjectInput, ObjectRef, Pipeline, PlacementOptions, RelationInput, SceneInput,
};

const LABELS: [&str; 7] = [
    "cyan bowl",
    "chocolate bar",
    "silver spoon",
    "red cube",
    "green ring",
    "yellow block",
    "blue plate",
];

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(1)
        }
    }
}

/// Measures the three request modes and prints the table.
fn run() -> anyhow::Result<()> {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/lingo-default.onnx");
    let reps = 50;
    let boxes: Vec<[f32; 2]> =
        (0..LABELS.len()).map(|i| [0.1 + 0.13 * i as f32, 0.1 + 0.05 * (i % 3) as f32]).collect();
    let relations = [
        RelationInput::text(Predicate::Above, "chocolate"),
        RelationInput::text(Predicate::Left, "silver spoon"),
    ];
    // A small grid: the embedding stage is what is measured here.
    let options = PlacementOptions {
        grid: lingo_runtime::Resolution::Cells(64, 32),
        top_k: 0,
        ..PlacementOptions::default()
    };
    let workspace = lingo_core::default_workspace();

    // Embedded mode: the client's features and embeddings.
    let pipeline = Pipeline::load(&model)?;
    let enc = pipeline.encoder();
    let features: Vec<Vec<f32>> = LABELS.iter().map(|l| enc.encode(l)).collect::<Result<_, _>>()?;
    let embedded: Vec<(Vec<f32>, Vec<f32>)> = relations
        .iter()
        .map(|r| Ok((enc.encode(r.reference)?, enc.encode(r.predicate.phrase())?)))
        .collect::<anyhow::Result<_>>()?;
    let objects_emb: Vec<ObjectInput<'_>> = LABELS
        .iter()
        .zip(&boxes)
        .zip(&features)
        .enumerate()
        .map(|(i, ((l, b), f))| ObjectInput {
            id: i as u32,
            center: *b,
            size: [0.05, 0.05],
            label: Some(l),
            feature: Some(f),
            score: None,
        })
        .collect();
    let rel_emb: Vec<RelationInput<'_>> = relations
        .iter()
        .zip(&embedded)
        .map(|(r, (a, b))| RelationInput { embeddings: Some((a, b)), ..*r })
        .collect();
    let objects_text: Vec<ObjectInput<'_>> =
        objects_emb.iter().map(|o| ObjectInput { feature: None, ..*o }).collect();
    let moved = Moved { object: Some(ObjectRef::Id(0)), footprint: None, pick: None };
    let moved_label =
        Moved { object: Some(ObjectRef::Label("cyan bowl")), footprint: None, pick: None };

    let mut rows = Vec::new();
    for (name, objs, rels, m) in [
        ("embedded", &objects_emb, &rel_emb, &moved),
        ("text, moved by id", &objects_text, &relations.to_vec(), &moved),
        ("text, moved by label", &objects_text, &relations.to_vec(), &moved_label),
    ] {
        let scene = SceneInput { workspace, objects: objs };
        rows.push(time_mode(name, &model, &scene, rels, m, &options, reps)?);
    }
    print_table(&rows, reps);
    let goals: Vec<_> = rows.iter().map(|r| r.goal).collect();
    anyhow::ensure!(goals.windows(2).all(|w| w[0] == w[1]), "modes disagree: {goals:?}");
    println!("the three modes give the same goal: {:?}", goals[0]);
    Ok(())
}

/// One request mode's medians: the embedding stage and the whole request, on a fresh
/// pipeline and again with its cache warm, and the goal.
struct Row {
    name: &'static str,
    first_enc: Duration,
    cached_enc: Duration,
    first_all: Duration,
    cached_all: Duration,
    goal: Option<lingo_core::Point>,
}

/// Times `reps` requests of one mode, each on a freshly loaded pipeline and then again on it.
fn time_mode(
    name: &'static str,
    model: &Path,
    scene: &SceneInput<'_>,
    rels: &[RelationInput<'_>],
    m: &Moved<'_>,
    options: &PlacementOptions,
    reps: usize,
) -> anyhow::Result<Row> {
    let ground = |p: &Pipeline| {
        let t = Instant::now();
        let placed = p.ground(scene, m, rels, options)?;
        anyhow::Ok((placed.encode_time, t.elapsed(), placed.grounding.goal.point))
    };
    let (mut first_enc, mut first_all, mut cached_enc, mut cached_all) =
        (vec![], vec![], vec![], vec![]);
    let mut goal = None;
    for _ in 0..reps {
        // A fresh pipeline: nothing cached (the load is not timed).
        let fresh = Pipeline::load(model)?;
        let (e, a, g) = ground(&fresh)?;
        first_enc.push(e);
        first_all.push(a);
        let (e, a, g2) = ground(&fresh)?;
        cached_enc.push(e);
        cached_all.push(a);
        assert_eq!(g, g2);
        goal = Some(g);
    }
    Ok(Row {
        name,
        first_enc: median(first_enc),
        cached_enc: median(cached_enc),
        first_all: median(first_all),
        cached_all: median(cached_all),
        goal,
    })
}

/// The table of every mode's medians on stdout.
fn print_table(rows: &[Row], reps: usize) {
    println!(
        "pipeline embedding stage, 7 objects, 2 relations, static encoder, median of {reps} (64 x 32 grid)"
    );
    println!(
        "| request | embed, first | embed, cached | cached / first | whole request, first | whole request, cached |"
    );
    println!("|---|---|---|---|---|---|");
    for r in rows {
        let (fe, ce, fa, ca) = (r.first_enc, r.cached_enc, r.first_all, r.cached_all);
        println!(
            "| {} | {:.1} us | {:.1} us | {:.3} | {:.2} ms | {:.2} ms |",
            r.name,
            fe.as_secs_f64() * 1e6,
            ce.as_secs_f64() * 1e6,
            ce.as_secs_f64() / fe.as_secs_f64().max(1e-12),
            fa.as_secs_f64() * 1e3,
            ca.as_secs_f64() * 1e3
        );
    }
}
