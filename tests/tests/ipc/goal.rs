//! The goal over IPC equals the in-process goal; `lingo watch` sees the same goal; every bad
//! payload gets its error reply and the daemon keeps serving; SIGTERM shuts it down cleanly.

use std::time::Duration;

use lingo_host_tools::encoders::load_by_id;
use lingo_host_tools::ground::object_inputs;
use lingo_host_tools::ipc::embed::{
    DEFAULT_ENCODER, EmbeddedScene, embed_relations, embed_scene, fill_request,
};
use lingo_host_tools::parse::RulesParser;
use lingo_host_tools::scene_file::SceneFile;
use lingo_runtime::ipc::{
    ErrorCode, GroundClient, GroundReply, GroundRequest, ScenePublisher, now_ns,
};
use lingo_runtime::{Moved, ObjectRef, Pipeline, PlacementOptions, RelationInput, SceneInput};

use crate::common::{self, CLIENT, GRID, Proc};

const INSTRUCTION: &str = "put the cyan bowl above the chocolate and left of the silver spoon";

fn f32s(v: &serde_json::Value) -> Vec<f32> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number") as f32).collect()
}

#[test]
fn the_goal_over_ipc_equals_the_in_process_goal_and_watch_sees_it() {
    let prefix = common::prefix("equal");
    let scene_path = common::scene_file("scene7", common::SCENE7);
    let mut daemon = common::daemon(&prefix, 10_000);
    let _perception = common::perceive(&prefix, &scene_path);
    let mut watch = Proc::spawn(CLIENT, &["watch", "--json", "--count", "1", "--prefix", &prefix]);
    watch.wait_for("watching", Duration::from_secs(30));

    let reply = common::send(&prefix, INSTRUCTION, 20.0, 41).json();

    // The same grounding in this process: same model file, the pipeline, the same parse with
    // the source named by label, as `lingo send` sends it.
    let pipeline = Pipeline::load(common::model()).unwrap();
    let file = SceneFile::parse(common::SCENE7).unwrap();
    // SCENE7 has no features: every object's feature is its label's encoding.
    let objects = object_inputs(&file);
    let parse = RulesParser.parse(INSTRUCTION).unwrap();
    assert_eq!(parse.target.len(), 2);
    let relations: Vec<RelationInput<'_>> =
        parse.target.iter().map(|r| RelationInput::text(r.predicate, &r.reference)).collect();
    let placed = pipeline
        .ground(
            &SceneInput { workspace: file.workspace_box().unwrap(), objects: &objects },
            &Moved { object: Some(ObjectRef::Label(&parse.source)), footprint: None, pick: None },
            &relations,
            &PlacementOptions {
                grid: lingo_runtime::Resolution::Cells(GRID.0, GRID.1),
                ..PlacementOptions::default()
            },
        )
        .unwrap();
    let g = placed.grounding;

    // Same code, same floats: equal to the bit (JSON prints f32 exactly).
    assert_eq!(f32s(&reply["goal"]), vec![g.goal.point.x, g.goal.point.y], "{reply}");
    assert_eq!(reply["log_density"].as_f64().unwrap() as f32, g.goal.log_density);
    assert_eq!(Some(reply["entropy"].as_f64().unwrap() as f32), g.entropy);
    assert_eq!(reply["cell"], serde_json::json!([g.goal.cell.ix, g.goal.cell.iy]));
    let alts = reply["alternatives"].as_array().unwrap();
    assert_eq!(alts.len(), g.alternatives.len());
    for (a, b) in alts.iter().zip(&g.alternatives) {
        assert_eq!(f32s(&a["goal"]), vec![b.goal.point.x, b.goal.point.y]);
        assert_eq!(a["mass_share"].as_f64().unwrap() as f32, b.mass_share);
    }
    assert_eq!(reply["request_sequence"], 41);
    assert_eq!(reply["steps"], 2);
    assert_eq!(reply["parse"]["source"], "cyan bowl");
    assert_eq!(reply["source_id"], 3, "the label resolved to the bowl");

    // The planner's view: the published goal is the reply's.
    assert!(watch.wait_exit(Duration::from_secs(20)).success());
    let watched = watch.stdout_json();
    assert_eq!(watched["goal"], reply["goal"]);
    assert_eq!(watched["request_sequence"], 41);

    daemon.signal("TERM");
    let status = daemon.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "daemon exit {status:?}: {:#?}", daemon.log());
    assert!(
        daemon.log().iter().any(|l| l.contains("stopping on a termination signal: 1 requests")),
        "{:#?}",
        daemon.log()
    );
    assert!(
        daemon.log().iter().any(|l| l.contains("INFO  request 41 (2 relations")),
        "{:#?}",
        daemon.log()
    );
}

/// Sends one request through the library client; `edit` breaks it after a valid fill.
fn ask(client: &GroundClient, seq: u64, edit: impl FnOnce(&mut GroundRequest)) -> GroundReply {
    let enc = load_by_id(DEFAULT_ENCODER).unwrap();
    let parse = RulesParser.parse("put the red cube left of the green ring").unwrap();
    let rels = embed_relations(&parse, enc.as_ref()).unwrap();
    let reply = client
        .request(
            |r| {
                fill_request(&rels, enc.as_ref(), seq, 3, r)?;
                edit(r);
                Ok(())
            },
            Duration::from_secs(20),
        )
        .expect("a reply");
    assert_eq!(reply.request_sequence, seq);
    reply
}

/// Breaks a valid scene graph in one way.
type SceneEdit = fn(&mut lingo_runtime::ipc::SceneGraph);

/// Publishes `scene` as sequence `seq`, broken by `edit` after a valid fill.
fn publish_edited(publisher: &ScenePublisher, scene: &EmbeddedScene, seq: u64, edit: SceneEdit) {
    publisher
        .publish(|s| {
            scene.fill(seq, now_ns(), s)?;
            edit(s);
            Ok(())
        })
        .unwrap();
}

fn code(r: &GroundReply) -> ErrorCode {
    r.code().expect("a known code")
}

/// Requests broken one way each, against the daemon serving scene 1: each gets its code.
fn bad_requests(client: &GroundClient) {
    let r = ask(client, 3, |r| r.relations[0].ref_emb[5] = f32::NAN);
    assert_eq!(code(&r), ErrorCode::InvalidRequest);
    assert!(r.message.display().contains("NaN"), "{:?}", r.message);
    assert_eq!(code(&ask(client, 4, |r| r.relation_count = 9)), ErrorCode::InvalidRequest);
    assert_eq!(code(&ask(client, 5, |r| r.relation_count = u32::MAX)), ErrorCode::InvalidRequest);
    assert_eq!(code(&ask(client, 6, |r| r.embedding_dim = 384)), ErrorCode::DimensionMismatch);
    assert_eq!(
        code(&ask(client, 7, |r| r.encoder_id.set("minilm-l3-v2").unwrap())),
        ErrorCode::UnknownEncoder
    );
    let r = ask(client, 8, |r| {
        r.source_flags = lingo_runtime::ipc::SOURCE_ID_KNOWN;
        r.source_id = 99;
    });
    assert_eq!(code(&r), ErrorCode::UnknownSource);
    assert_eq!(code(&ask(client, 9, |r| r.min_scene_sequence = 5)), ErrorCode::StaleScene);
    let r = ask(client, 10, |r| r.options = 2);
    assert_eq!(code(&r), ErrorCode::InvalidRequest);
    assert!(r.message.display().contains("unknown options bits 0x2"), "{:?}", r.message);
}

/// No entropy: the same goal and alternatives as `ok`, the entropy NaN and flagged; with top_k
/// 0 the goal alone (no pass over the grid), still the same goal. The same scene again with a
/// fresh timestamp, so that the later requests never lean on scene 1's age.
fn entropy_options(
    client: &GroundClient,
    publisher: &ScenePublisher,
    scene: &EmbeddedScene,
    ok: &GroundReply,
) {
    use lingo_runtime::ipc::{REPLY_NO_ENTROPY, REQUEST_NO_ENTROPY};
    publisher.publish(|s| scene.fill(2, now_ns(), s)).unwrap();
    let no_h = ask(client, 11, |r| r.options = REQUEST_NO_ENTROPY);
    assert!(no_h.is_ok(), "{:?}", no_h.message);
    assert_eq!((no_h.goal, no_h.cell, no_h.alternatives()), (ok.goal, ok.cell, ok.alternatives()));
    assert!(no_h.entropy.is_nan() && no_h.flags & REPLY_NO_ENTROPY != 0);
    assert!(ok.entropy.is_finite() && ok.flags & REPLY_NO_ENTROPY == 0);
    let goal_only = ask(client, 12, |r| {
        r.options = REQUEST_NO_ENTROPY;
        r.top_k = 0;
    });
    assert!(goal_only.is_ok(), "{:?}", goal_only.message);
    assert_eq!((goal_only.goal, goal_only.alternative_count), (ok.goal, 0));
    assert!(goal_only.entropy.is_nan() && goal_only.flags & REPLY_NO_ENTROPY != 0);
}

/// Scenes broken one way each: the latest wins, so each bad scene spoils the next request,
/// which gets the scene's code and message.
fn bad_scenes(client: &GroundClient, publisher: &ScenePublisher, scene: &EmbeddedScene) {
    let cases: [(SceneEdit, ErrorCode, &str); 8] = [
        (|s| s.objects[2].feature[7] = f32::INFINITY, ErrorCode::InvalidScene, ""),
        (|s| s.object_count = 40, ErrorCode::InvalidScene, ""),
        (|s| s.objects[1].center = [f32::NAN, 0.1], ErrorCode::InvalidScene, ""),
        (|s| s.feature_dim = 100, ErrorCode::DimensionMismatch, ""),
        (|s| s.encoder_id.set("hash-v1-d192").unwrap(), ErrorCode::UnknownEncoder, ""),
        (
            |s| s.timestamp_ns -= 3_600_000_000_000,
            ErrorCode::StaleScene,
            "over the 120.000 s limit",
        ),
        // The resolution contract (docs/guides/ground.md, "Grid and resolution"): a workspace
        // beyond 200 m (a shelf, room or yard within it is scaled onto the table), and cells
        // (the test grid's 1.56 cm) wider than an object.
        (
            |s| (s.workspace_min, s.workspace_max) = ([-1e6, -1e6], [1e6, 1e6]),
            ErrorCode::InvalidScene,
            "lingo grounds workspaces from 0.1 to 200 times",
        ),
        (
            |s| s.objects[0].size = [0.01, 0.01],
            ErrorCode::InvalidScene,
            "wider than the smallest object",
        ),
    ];
    for (i, (edit, want, says)) in cases.into_iter().enumerate() {
        let seq = 100 + i as u64;
        publish_edited(publisher, scene, seq, edit);
        let r = ask(client, seq, |_| {});
        assert_eq!(code(&r), want, "case {i}: {:?}", r.message);
        assert!(r.message.display().contains(says), "case {i}: {:?}", r.message);
        assert_eq!(r.scene_sequence, seq);
    }
}

#[test]
fn every_bad_payload_gets_an_error_reply_and_the_daemon_keeps_serving() {
    let prefix = common::prefix("bad");
    // A staleness limit far above what a loaded debug build takes between two requests (CI once
    // saw scene 1 outlive an 8 s limit by request 8), and a stale case far above the limit.
    let mut daemon = common::daemon(&prefix, 120_000);
    let ep = common::endpoint(&prefix, "test-bad-payloads");
    let client = GroundClient::new(&ep).unwrap();
    let publisher = ScenePublisher::new(&ep).unwrap();
    let enc = load_by_id(DEFAULT_ENCODER).unwrap();
    let scene = embed_scene(&SceneFile::parse(common::SCENE7).unwrap(), enc.as_ref()).unwrap();

    assert_eq!(code(&ask(&client, 1, |_| {})), ErrorCode::NoScene);
    publisher.publish(|s| scene.fill(1, now_ns(), s)).unwrap();
    let ok = ask(&client, 2, |_| {});
    assert!(ok.is_ok(), "{:?}", ok.message);
    assert_eq!(ok.scene_sequence, 1);

    bad_requests(&client);
    entropy_options(&client, &publisher, &scene, &ok);
    bad_scenes(&client, &publisher, &scene);

    // Still serving.
    publisher.publish(|s| scene.fill(200, now_ns(), s)).unwrap();
    let r = ask(&client, 201, |_| {});
    assert!(r.is_ok(), "{:?}", r.message);
    assert_eq!(r.goal, ok.goal, "the same scene and instruction give the same goal");
    daemon.signal("INT");
    assert!(daemon.wait_exit(Duration::from_secs(10)).success(), "{:#?}", daemon.log());
    assert!(!daemon.log().iter().any(|l| l.contains("panicked")), "{:#?}", daemon.log());
}

#[test]
fn a_missing_model_is_one_clear_error() {
    let out = std::process::Command::new(common::DAEMON)
        .args([
            "serve",
            "--model",
            "/nonexistent/model.onnx",
            "--prefix",
            &common::prefix("nomodel"),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim(), "error: the model file /nonexistent/model.onnx does not exist", "{err}");
}

#[test]
fn bad_grid_settings_exit_2_before_anything_is_served() {
    let model = common::model().display().to_string();
    let cases: [(&[&str], &str); 4] = [
        (
            &["--cell-size=-1"],
            "error: cell size -1: the cell size must be a positive, finite number of metres",
        ),
        (&["--cell-size", "inf"], "error: cell size inf:"),
        (
            &["--grid", "8192x8192"],
            "error: the grid 8192x8192: a grid must have from 1 to 16777216 cells",
        ),
        (&["--grid", "64x32", "--cell-size", "0.01"], "cannot be used with"),
    ];
    for (flags, want) in cases {
        let out = std::process::Command::new(common::DAEMON)
            .args(["serve", "--model", &model, "--prefix", &common::prefix("badgrid")])
            .args(flags)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.lines().count() == 1 && err.contains(want), "{flags:?}: {err}");
    }
}

/// Sends one text-mode request; `edit` breaks it after a valid fill. A request that sets
/// `min_scene_sequence` is sent again while the daemon has not taken that scene yet.
fn ask_text(client: &GroundClient, seq: u64, edit: impl Fn(&mut GroundRequest)) -> GroundReply {
    let parse = RulesParser.parse("put the red cube left of the green ring").unwrap();
    for _ in 0..50 {
        let reply = client
            .request(
                |r| {
                    lingo_host_tools::ipc::embed::fill_text_request(&parse, seq, 3, r)?;
                    r.set_source_label(&parse.source)?;
                    edit(r);
                    Ok(())
                },
                Duration::from_secs(20),
            )
            .expect("a reply");
        assert_eq!(reply.request_sequence, seq);
        if reply.code() != Some(ErrorCode::StaleScene) {
            return reply;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the daemon never took the scene of request {seq}");
}

#[test]
fn every_bad_text_payload_gets_its_code_and_the_daemon_keeps_serving() {
    use lingo_runtime::ipc::FixedStr;
    let prefix = common::prefix("badtext");
    let mut daemon = common::daemon(&prefix, 120_000);
    let ep = common::endpoint(&prefix, "test-bad-text");
    let client = GroundClient::new(&ep).unwrap();
    let publisher = ScenePublisher::new(&ep).unwrap();
    let file = SceneFile::parse(common::SCENE7).unwrap();
    let scene = lingo_host_tools::ipc::embed::text_scene(&file, None).unwrap();
    publisher.publish(|s| scene.fill(1, now_ns(), s)).unwrap();
    let ok = ask_text(&client, 1, |_| {});
    assert!(ok.is_ok(), "{:?}", ok.message);
    assert_eq!(ok.source_id, 7, "\"red cube\" is object 7");

    let not_utf8 = {
        let mut b = [0u8; 64];
        b[..3].copy_from_slice(&[0x72, 0xff, 0x64]);
        FixedStr::from_raw(3, b)
    };
    /// An edit that breaks one field of a valid request.
    type Edit = fn(&mut GroundRequest);
    let requests: [(Edit, ErrorCode); 8] = [
        (|r| r.relations[0].reference.set("").unwrap(), ErrorCode::InvalidText),
        (|r| r.relations[0].reference.set(" \t\u{1}").unwrap(), ErrorCode::InvalidText),
        (|r| r.relations[0].reference = FixedStr::from_raw(65, [b'a'; 64]), ErrorCode::InvalidText),
        (|r| r.relations[0].predicate = 13, ErrorCode::UnknownPredicate),
        // 12 is "between": known, but its second reference must follow it.
        (|r| r.relations[0].predicate = 12, ErrorCode::InvalidRequest),
        (|r| r.source_label.set("purple elephant").unwrap(), ErrorCode::UnknownSourceLabel),
        (|r| r.source_label.set("").unwrap(), ErrorCode::InvalidText),
        (|r| r.relations[0].flags = 6, ErrorCode::InvalidRequest),
    ];
    for (i, (edit, want)) in requests.into_iter().enumerate() {
        let r = ask_text(&client, 10 + i as u64, edit);
        assert_eq!(code(&r), want, "request case {i}: {:?}", r.message);
    }
    let r = ask_text(&client, 20, |r| r.source_label = not_utf8);
    assert_eq!(code(&r), ErrorCode::InvalidText, "{:?}", r.message);

    // Scenes: a bad label, no flag at all, and two objects the moved label matches equally.
    let cases: [(SceneEdit, ErrorCode); 4] = [
        (|s| s.objects[2].label.set("").unwrap(), ErrorCode::InvalidText),
        (|s| s.objects[2].label = FixedStr::from_raw(200, [b'x'; 64]), ErrorCode::InvalidText),
        (|s| s.objects[2].flags = 0, ErrorCode::InvalidScene),
        (|s| s.objects[5].label.set("red cube").unwrap(), ErrorCode::AmbiguousSourceLabel),
    ];
    for (i, (edit, want)) in cases.into_iter().enumerate() {
        let seq = 100 + i as u64;
        publish_edited(&publisher, &scene, seq, edit);
        let r = ask_text(&client, seq, |r| r.min_scene_sequence = seq);
        assert_eq!(code(&r), want, "scene case {i}: {:?}", r.message);
        assert_eq!(r.scene_sequence, seq);
    }
    // A label-only object is embedded by the daemon: the flags say so.
    publisher.publish(|s| scene.fill(200, now_ns(), s)).unwrap();
    let r = ask_text(&client, 201, |r| r.min_scene_sequence = 200);
    assert!(r.is_ok(), "{:?}", r.message);
    assert_eq!(r.goal, ok.goal, "the same scene and instruction give the same goal");
    daemon.signal("INT");
    assert!(daemon.wait_exit(Duration::from_secs(10)).success(), "{:#?}", daemon.log());
    assert!(!daemon.log().iter().any(|l| l.contains("panicked")), "{:#?}", daemon.log());
}
