//! One pipeline behind every front end: the daemon's goal, asked over iceoryx2 in embedded mode
//! (the client embeds labels and phrases) and in text mode (the daemon embeds them), equals
//! `lingo ground --json`'s bit for bit, with the shipped model, on the README example and on
//! benchmark test episodes of every task family.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use lingo_encoders::load_by_id;
use lingo_host_tools::ipc::embed::{
    embed_relations_in, embed_scene, fill_request, fill_text_request, text_scene,
};
use lingo_host_tools::parse::{Parse, RulesParser};
use lingo_host_tools::scene_file::SceneFile;
use lingo_runtime::ipc::{ErrorCode, GroundClient, GroundReply, ScenePublisher, now_ns};
use lingo_suite::dataset::generate_split;
use lingo_suite::task::{Split, Task};

use crate::common::{self, CLIENT};

/// A grid small enough for debug builds, the same on both sides.
const GRID: (u16, u16) = (128, 64);
/// Episodes per task (20 tasks); some are refused by `lingo ground` (a synonym below the
/// similarity threshold), and at least [`MIN_COMPARED`] must be compared. Each case is a
/// `lingo ground` process and two daemon requests, about 4 s in a debug build: 12 per task
/// took 20 minutes of CI's 2-core run.
const PER_TASK: u32 = 6;
const MIN_COMPARED: usize = 100;
/// `lingo ground` processes run at once (the daemon is asked afterwards, one case at a time).
const GROUND_JOBS: usize = 2;

fn shipped_model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/lingo-default.onnx")
}

/// `lingo ground --json` on a scene file: the JSON report, or `None` when it refuses the input
/// (exit 2).
fn lingo_ground(scene: &Path, instruction: &str) -> Option<serde_json::Value> {
    let grid = format!("{}x{}", GRID.0, GRID.1);
    let model = shipped_model();
    let out = Command::new(CLIENT)
        .args([
            "ground",
            "--json",
            "--top-k",
            "3",
            "--grid",
            &grid,
            "--model",
            model.to_str().unwrap(),
        ])
        .args(["--scene", scene.to_str().unwrap(), instruction])
        .output()
        .expect("run lingo ground");
    match out.status.code() {
        Some(0) => Some(serde_json::from_slice(&out.stdout).expect("one JSON object")),
        Some(2) => None,
        other => panic!("lingo ground exited {other:?}: {}", String::from_utf8_lossy(&out.stderr)),
    }
}

fn f32_of(v: &serde_json::Value) -> f32 {
    v.as_f64().expect("number") as f32
}

/// How the moved object is named in a request.
#[derive(Clone, Copy)]
enum Source<'a> {
    Robot,
    Id(u32),
    Label(&'a str),
}

struct Asker<'a> {
    client: &'a GroundClient,
    publisher: &'a ScenePublisher,
    sequence: u64,
}

impl Asker<'_> {
    /// Publishes `scene` (text mode: labels only) and asks for `parse`'s goal.
    fn ask(
        &mut self,
        file: &SceneFile,
        parse: &Parse,
        source: Source<'_>,
        text: bool,
    ) -> GroundReply {
        let enc = load_by_id(lingo_host_tools::ipc::embed::DEFAULT_ENCODER).unwrap();
        let scene = if text {
            text_scene(file, None).unwrap()
        } else {
            embed_scene(file, enc.as_ref()).unwrap()
        };
        let moved = match source {
            Source::Id(id) => Some(id),
            Source::Robot | Source::Label(_) => None,
        };
        let relations = embed_relations_in(parse, enc.as_ref(), file, moved).unwrap();
        self.sequence += 1;
        let seq = self.sequence;
        self.publisher.publish(|s| scene.fill(seq, now_ns(), s)).unwrap();
        for _ in 0..50 {
            let reply = self
                .client
                .request(
                    |r| {
                        if text {
                            fill_text_request(parse, seq, 3, r)?;
                        } else {
                            fill_request(&relations, enc.as_ref(), seq, 3, r)?;
                        }
                        r.min_scene_sequence = seq;
                        match source {
                            Source::Robot => {}
                            Source::Id(id) => r.set_source_id(id),
                            Source::Label(l) => r.set_source_label(l)?,
                        }
                        Ok(())
                    },
                    Duration::from_secs(60),
                )
                .expect("a reply");
            // The daemon has not taken the new scene yet: ask again.
            if reply.code() == Some(ErrorCode::StaleScene) {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            assert!(reply.is_ok(), "{:?}: {}", reply.code(), reply.message.display());
            return reply;
        }
        panic!("the daemon never took scene {seq}");
    }
}

/// The reply equals the report to the bit: goal, log-density, entropy, candidates; and the
/// success probability to the reply's 16 bits.
fn assert_same(what: &str, report: &serde_json::Value, reply: &GroundReply) {
    let goal = &report["goal"];
    assert_eq!(
        [f32_of(&goal[0]).to_bits(), f32_of(&goal[1]).to_bits()],
        reply.goal.map(f32::to_bits),
        "{what}: lingo ground {goal} vs daemon {:?}",
        reply.goal
    );
    assert_eq!(f32_of(&report["log_density"]).to_bits(), reply.log_density.to_bits(), "{what}");
    assert_eq!(f32_of(&report["entropy"]).to_bits(), reply.entropy.to_bits(), "{what}");
    let top = report["top_k"].as_array().expect("top_k");
    assert_eq!(top.len(), reply.alternatives().len(), "{what}");
    for (t, a) in top.iter().zip(reply.alternatives()) {
        assert_eq!([f32_of(&t["point"][0]), f32_of(&t["point"][1])], a.xy, "{what}");
        assert_eq!(f32_of(&t["mass_share"]).to_bits(), a.mass_share.to_bits(), "{what}");
    }
    // The success probability: the same placement's, quantised to 16 bits in the reply.
    let confidence = f32_of(&report["confidence"]);
    let carried = lingo_runtime::ipc::reply_confidence(reply.flags).expect("a reply confidence");
    assert!(
        (confidence - carried).abs() <= 0.5 / 65535.0 + 1e-7,
        "{what}: {confidence} vs {carried}"
    );
}

/// The cases compared: the README example, then PER_TASK test episodes of every task, each
/// as (name, scene file, instruction).
fn cases() -> Vec<(String, PathBuf, String)> {
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scene.json");
    let mut cases: Vec<(String, PathBuf, String)> = vec![(
        "README example".into(),
        readme,
        "put the cyan bowl above the chocolate and left of the silver spoon".into(),
    )];
    // The language family too: distances and "between" ride in the request; picks do not
    // (the layout has no field for them, `lingo send` refuses them), so those are left out.
    for task in Task::ALL.into_iter().chain(Task::LANGUAGE) {
        for ep in generate_split(task, Split::Test, PER_TASK, None).unwrap() {
            if ep.target_pick.is_some() || ep.parse.iter().any(|s| s.pick.is_some()) {
                continue;
            }
            let path = common::tmp().join(format!("eq-{}-{}.json", task.name(), ep.index));
            std::fs::write(&path, serde_json::to_string(&ep.scene).unwrap()).unwrap();
            cases.push((format!("{} #{}", task.name(), ep.index), path, ep.instruction.clone()));
        }
    }
    cases
}

/// `lingo ground --json`'s report of every case (`None` where it refused), GROUND_JOBS
/// processes at a time, in case order.
fn reports(cases: &[(String, PathBuf, String)]) -> Vec<Option<serde_json::Value>> {
    let chunk = cases.len().div_ceil(GROUND_JOBS);
    std::thread::scope(|scope| {
        let jobs: Vec<_> = cases
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter().map(|(_, path, i)| lingo_ground(path, i)).collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().expect("a lingo ground job panicked")).collect()
    })
}

#[test]
fn the_daemon_in_embedded_and_text_mode_equals_lingo_ground_bit_for_bit() {
    let prefix = common::prefix("equality");
    let mut daemon = common::daemon_with(&shipped_model(), &prefix, 600_000, GRID);
    let ep = common::endpoint(&prefix, "test-equality");
    let client = GroundClient::new(&ep).unwrap();
    let publisher = ScenePublisher::new(&ep).unwrap();
    let mut asker = Asker { client: &client, publisher: &publisher, sequence: 0 };

    let cases = cases();
    let reports = reports(&cases);
    let (mut compared, mut by_label, mut refused) = (0usize, 0usize, Vec::new());
    let mut families = std::collections::BTreeSet::new();
    for (i, ((name, path, instruction), report)) in cases.iter().zip(reports).enumerate() {
        let Some(report) = report else {
            assert!(i > 0, "lingo ground refused the README example");
            refused.push(name.clone());
            continue;
        };
        let file = SceneFile::read(path).unwrap();
        let parse = RulesParser.parse(instruction).unwrap();
        let source = &report["source"];
        let id_source = match source["id"].as_u64() {
            Some(id) => Source::Id(id as u32),
            None => Source::Robot,
        };
        // Text mode names the moved object by its phrase when that names one object.
        let text_source = match source["ties"].as_array() {
            Some(t) if t.len() == 1 => {
                by_label += 1;
                Source::Label(&parse.source)
            }
            _ => id_source,
        };
        let embedded = asker.ask(&file, &parse, id_source, false);
        assert_same(&format!("{name} (embedded)"), &report, &embedded);
        let text = asker.ask(&file, &parse, text_source, true);
        assert_same(&format!("{name} (text)"), &report, &text);
        if let Some(id) = source["id"].as_u64() {
            assert_eq!(
                text.source_id as u64, id,
                "{name}: the label resolved to lingo ground's source"
            );
        }
        compared += 1;
        families.insert(name.split(['-', ' ']).next().unwrap_or("").to_string());
    }
    eprintln!(
        "compared {compared} of {} cases ({by_label} with the source named by label); refused by lingo ground: {refused:?}",
        cases.len()
    );
    assert!(compared >= MIN_COMPARED, "only {compared} cases compared; refused: {refused:?}");
    for family in ["README", "packing", "left", "paragon", "close", "comp", "composite", "language"]
    {
        assert!(families.contains(family), "no {family} case compared: {families:?}");
    }
    daemon.signal("TERM");
    assert!(daemon.wait_exit(Duration::from_secs(20)).success(), "{:#?}", daemon.log());
}
