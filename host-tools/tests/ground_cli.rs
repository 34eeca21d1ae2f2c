//! `lingo ground` through the real binary: the JSON fields, the text output, the plot's PNG,
//! `--explain` against lingo-core's checkers, the llm parser end to end, and every bad input
//! exiting with status 2 and exactly one line on stderr.

#[path = "support/cli.rs"]
mod cli;
#[path = "support/model.rs"]
mod model;
// The server module is shared with tests/llm.rs, which uses the parts this file does not.
#[allow(dead_code)]
#[path = "support/server.rs"]
mod server;

use std::path::{Path, PathBuf};

use lingo_core::{Aabb, Point, Predicate, Thresholds, Vector, check_point};
use lingo_host_tools::scene_file::SceneFile;
use serde_json::Value;

use cli::{assert_bad, lingo, lingo_env, model, scratch, write_scene};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scene.json");
const INSTRUCTION: &str = "put the cyan bowl above the chocolate and left of the silver spoon";

fn ground_bad_scene(name: &str, text: &str, want: &str) -> String {
    let p = write_scene(name, text);
    let out = lingo(&["ground", "--scene", p.to_str().unwrap(), "--model", model(), INSTRUCTION]);
    assert_bad(&out, want)
}

fn object(id: u32, label: &str, x: f32, size: &str) -> String {
    format!(r#"{{"id": {id}, "label": "{label}", "center": [{x}, 0.25], "size": {size}}}"#)
}

fn f(v: &Value) -> f32 {
    v.as_f64().expect("number") as f32
}

fn pair(v: &Value) -> [f32; 2] {
    [f(&v[0]), f(&v[1])]
}

/// Width and height from a PNG's IHDR, after checking the signature, the IHDR chunk and IEND.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    assert_eq!(&bytes[bytes.len() - 12..], b"\0\0\0\0IEND\xae\x42\x60\x82");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// The mask of the JSON output `v`: the bowl's footprint, the bowl itself no obstacle, and the
/// goal respects it.
fn check_mask(v: &Value, scene: &SceneFile, goal: [f32; 2]) {
    assert_eq!(pair(&v["mask"]["footprint"]), [0.12, 0.12]);
    let obstacles: Vec<u64> =
        v["mask"]["obstacles"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    assert_eq!(obstacles, [2, 3, 5, 8, 13, 21]);
    let placed =
        Aabb::from_center_size(Point::new(goal[0], goal[1]), Vector::new(0.12, 0.12)).unwrap();
    assert!(lingo_core::default_workspace().contains_box(&placed));
    for id in &obstacles {
        let b = scene.object(*id as u32).unwrap().bbox().unwrap();
        assert!(!placed.overlaps(&b), "goal footprint overlaps object {id}");
    }
}

/// `--explain` in the JSON output `v` agrees with lingo-core's point checker at every
/// candidate.
fn check_explain(v: &Value, scene: &SceneFile, goal: [f32; 2]) {
    let explained = v["explain"].as_array().unwrap();
    assert_eq!(explained.len(), 3);
    assert_eq!(pair(&explained[0]["point"]), goal);
    for c in explained {
        let p = pair(&c["point"]);
        let mut held = 0;
        for r in c["relations"].as_array().unwrap() {
            let pred = Predicate::from_name(r["predicate"].as_str().unwrap()).unwrap();
            let b = scene.object(r["object"].as_u64().unwrap() as u32).unwrap().bbox().unwrap();
            let want = check_point(pred, Point::new(p[0], p[1]), &b, &Thresholds::default());
            assert_eq!(r["point"].as_bool(), Some(want), "{r}");
            assert!(r["box"].is_boolean());
            held += usize::from(want);
        }
        assert_eq!(c["satisfied_point"].as_u64(), Some(held as u64));
    }
}

#[test]
fn json_output_has_the_goal_the_parse_and_the_details() {
    let png = scratch("goal.png");
    let _ = std::fs::remove_file(&png);
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "--json",
        "--explain",
        "--plot",
        png.to_str().unwrap(),
        INSTRUCTION,
    ]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty());
    assert_eq!(stdout.lines().count(), 1, "one JSON object: {stdout}");
    let v: Value = serde_json::from_str(&stdout).unwrap();

    let scene = SceneFile::read(Path::new(EXAMPLE)).unwrap();
    let goal = pair(&v["goal"]);
    assert!((0.0..=1.0).contains(&goal[0]) && (0.0..=0.5).contains(&goal[1]), "{goal:?}");
    assert_eq!(
        v["parse"],
        serde_json::json!({"action": "put", "source": "cyan bowl",
            "target": [["chocolate", "above"], ["silver spoon", "left"]]})
    );
    assert_eq!(v["parser"], "rules");
    assert_eq!(v["skill"]["name"], "pick-and-place");
    assert_eq!(v["source"]["id"], 1);
    assert_eq!(v["source"]["label"], "cyan bowl");
    let refs = v["references"].as_array().unwrap();
    assert_eq!((refs[0]["id"].as_u64(), refs[1]["id"].as_u64()), (Some(2), Some(3)));
    assert_eq!(
        (refs[0]["predicate"].as_str(), refs[1]["predicate"].as_str()),
        (Some("above"), Some("left"))
    );
    assert!(f(&refs[0]["similarity"]) >= 0.6);
    assert!(f(&v["entropy"]).is_finite() && f(&v["entropy"]) > 0.0);
    assert!(f(&v["log_density"]).is_finite());
    assert_eq!(v["model"]["encoder"], "static-v1-d192-93a0be2f");
    assert_eq!(v["model"]["calibration"], "none");
    assert!(f(&v["timings_ms"]["total"]) > 0.0);

    let top = v["top_k"].as_array().unwrap();
    assert_eq!(top.len(), 3);
    assert_eq!(pair(&top[0]["point"]), goal);
    for t in top {
        assert!((0.0..=1.0).contains(&f(&t["mass_share"])));
    }
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 2);
    for s in steps {
        let w = f(&s["attended"]["weight"]);
        assert!(w > 0.0 && w <= 1.0, "{s}");
        assert!(scene.object(s["attended"]["id"].as_u64().unwrap() as u32).is_some());
    }

    check_mask(&v, &scene, goal);
    check_explain(&v, &scene, goal);

    let bytes = std::fs::read(&png).expect("the plot was written");
    assert_eq!(png_size(&bytes), (960, 536 + 141), "two relations: one row of step panels");
    assert_eq!(v["plot"], png.to_str().unwrap());
}

#[test]
fn text_output_starts_with_the_goal_and_explains() {
    let out = lingo(&["ground", "--scene", EXAMPLE, "--model", model(), "--explain", INSTRUCTION]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let first = stdout.lines().next().unwrap();
    assert!(first.starts_with("goal: (") && first.ends_with(") m"), "{first}");
    assert!(stdout.contains("skill: pick-and-place"), "{stdout}");
    assert!(stdout.contains("explain (point check / box check per relation):"), "{stdout}");
    assert!(stdout.contains("above \"chocolate\" #2"), "{stdout}");
}

#[test]
fn a_synonym_match_says_which_label_and_how_in_text_and_json() {
    // "crimson apple" names the scene's "red apple" through the WordNet lexicon.
    let instruction = "put the cyan bowl left of the crimson apple";
    let out = lingo(&["ground", "--scene", EXAMPLE, "--model", model(), instruction]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("left \"crimson apple\" -> #5 \"red apple\" (lexicon: \"crimson\" for \"red\": a synonym; similarity 0."),
        "{stdout}"
    );
    let out = lingo(&["ground", "--scene", EXAMPLE, "--model", model(), "--json", instruction]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &v["references"][0];
    assert_eq!((r["id"].as_u64(), r["label"].as_str()), (Some(5), Some("red apple")));
    assert!(f(&r["similarity"]) > 0.0 && f(&r["similarity"]) <= 1.0, "{r}");
    let links = r["lexicon"]["links"].as_array().unwrap();
    assert_eq!(links[0]["phrase"], "crimson");
    assert_eq!(links[0]["label"], "red");
    assert_eq!(links[0]["relation"], "synonym");
    assert_eq!(links[1]["relation"], "same");
    // An exact label has the same-word cover; a phrase no label covers has no `lexicon` field.
    assert_eq!(v["source"]["lexicon"]["cost"], 0);
    let out = lingo(&["ground", "--scene", EXAMPLE, "--model", model(), "--json", INSTRUCTION]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v["references"][0].get("lexicon").is_none(),
        "\"chocolate\" for \"chocolate bar\" is the cosine's: {v}"
    );
}

#[test]
fn the_model_can_come_from_the_environment_and_the_robot_has_no_footprint() {
    let out = lingo_env(
        &[
            "ground",
            "--scene",
            EXAMPLE,
            "--json",
            "--top-k",
            "0",
            "move to the front of the chocolate bar",
        ],
        &[("LINGO_MODEL", model())],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parse"]["source"], "robot");
    assert!(v["source"].is_null());
    assert_eq!(v["skill"]["name"], "navigate");
    assert_eq!(pair(&v["mask"]["footprint"]), [0.0, 0.0]);
    assert_eq!(v["top_k"].as_array().unwrap().len(), 0);
}

#[test]
fn the_llm_parser_runs_end_to_end() {
    let content = r#"{"action": "move", "source": "cyan bowl", "target": [["chocolate", "behind"], ["silver spoon", "left of"]]}"#;
    let s = server::serve(vec![server::Reply::completion(content)]);
    let out = lingo_env(
        &[
            "ground",
            "--scene",
            EXAMPLE,
            "--model",
            model(),
            "--parser",
            "llm",
            "--json",
            INSTRUCTION,
        ],
        &[("LINGO_LLM_BASE_URL", &s.base_url), ("LINGO_LLM_MODEL", "test-model")],
    );
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["parser"], "llm");
    assert_eq!(
        v["parse"]["target"],
        serde_json::json!([["chocolate", "above"], ["silver spoon", "left"]])
    );
    assert_eq!(v["skill"]["name"], "pick-and-place");
    assert_eq!(s.requests().len(), 1);
}

#[test]
fn a_failing_llm_service_exits_1_with_one_line() {
    let s = server::serve(vec![server::Reply::new(500, "boom"), server::Reply::new(500, "boom")]);
    let out = lingo_env(
        &["ground", "--scene", EXAMPLE, "--model", model(), "--parser", "llm", INSTRUCTION],
        &[
            ("LINGO_LLM_BASE_URL", &s.base_url),
            ("LINGO_LLM_MODEL", "m"),
            ("LINGO_LLM_MAX_ATTEMPTS", "2"),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("HTTP 500 after 2 attempts"), "{stderr}");
}

#[test]
fn missing_and_unreadable_scene_files() {
    let missing = scratch("does-not-exist.json");
    let out =
        lingo(&["ground", "--scene", missing.to_str().unwrap(), "--model", model(), INSTRUCTION]);
    assert_bad(&out, "No such file");
    let dir = scratch("a-directory.json");
    std::fs::create_dir_all(&dir).unwrap();
    let out = lingo(&["ground", "--scene", dir.to_str().unwrap(), "--model", model(), INSTRUCTION]);
    assert_bad(&out, "a-directory.json");
}

#[test]
fn invalid_json_names_line_and_column() {
    ground_bad_scene(
        "invalid.json",
        "{\n  \"objects\": [\n    {\"id\": 1,, }\n  ]\n}",
        "invalid scene JSON at line 3, column 14: ",
    );
}

#[test]
fn duplicate_ids_are_rejected() {
    let text = format!(
        r#"{{"objects": [{}, {}]}}"#,
        object(4, "red cube", 0.2, "[0.04, 0.04]"),
        object(4, "blue ring", 0.6, "[0.04, 0.04]")
    );
    ground_bad_scene("dup.json", &text, "object 4: id appears more than once");
}

#[test]
fn nan_and_negative_sizes_are_rejected() {
    // JSON has no NaN: the literal is a syntax error with its position; an overflowing number
    // is the way to write a non-finite size, and a negative one is out of range.
    let nan = format!(r#"{{"objects": [{}]}}"#, object(1, "red cube", 0.2, "[NaN, 0.04]"));
    ground_bad_scene("nan.json", &nan, "invalid scene JSON at line 1, column");
    let inf = format!(r#"{{"objects": [{}]}}"#, object(1, "red cube", 0.2, "[1e39, 0.04]"));
    ground_bad_scene("inf.json", &inf, "object 1: size [inf, 0.04] must be finite and positive");
    let neg = format!(r#"{{"objects": [{}]}}"#, object(1, "red cube", 0.2, "[-0.04, 0.04]"));
    ground_bad_scene("neg.json", &neg, "object 1: size [-0.04, 0.04] must be finite and positive");
}

#[test]
fn more_objects_than_capacity_are_rejected() {
    let objects: Vec<String> =
        (0..33).map(|i| object(i, "red cube", 0.01 + 0.03 * i as f32, "[0.01, 0.01]")).collect();
    let text = format!(r#"{{"objects": [{}]}}"#, objects.join(", "));
    ground_bad_scene("too-many.json", &text, "33 objects, at most 32 allowed");
}

#[test]
fn empty_instructions_are_rejected() {
    for instruction in ["", "   "] {
        let out = lingo(&["ground", "--scene", EXAMPLE, "--model", model(), instruction]);
        assert_bad(&out, "empty instruction");
    }
}

#[test]
fn an_instruction_without_a_relation_is_rejected() {
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "put the cyan bowl somewhere nice",
    ]);
    assert_bad(&out, "no relation in \"put the cyan bowl somewhere nice\"");
}

#[test]
fn references_and_sources_that_match_nothing_are_named() {
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "put the cyan bowl left of the purple elephant",
    ]);
    assert_bad(
        &out,
        "the reference \"purple elephant\" matches no object in the scene (no purple elephant; \
         nearest: ",
    );
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "put the giraffe left of the silver spoon",
    ]);
    assert_bad(&out, "the object to move \"giraffe\" matches no object in the scene");
}

#[test]
fn bad_flags_and_files_are_bad_input() {
    let out =
        lingo(&["ground", "--scene", EXAMPLE, "--model", "/nonexistent/model.onnx", INSTRUCTION]);
    assert_bad(&out, "no estimator model at /nonexistent/model.onnx");
    let skills = write_scene("skills.json", r#"{"skills": []}"#);
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "--skills",
        skills.to_str().unwrap(),
        INSTRUCTION,
    ]);
    assert_bad(&out, "the skill set has no skills");
    let out =
        lingo(&["ground", "--scene", EXAMPLE, "--model", model(), "--parser", "llm", INSTRUCTION]);
    assert_bad(&out, "LINGO_LLM_BASE_URL is not set");
    let out =
        lingo(&["ground", "--scene", EXAMPLE, "--model", model(), "--top-k", "9", INSTRUCTION]);
    assert_bad(&out, "--top-k 9 is more than 8");
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "--min-similarity",
        "2",
        INSTRUCTION,
    ]);
    assert_bad(&out, "--min-similarity 2");
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "--plot",
        "/nonexistent/dir/goal.png",
        INSTRUCTION,
    ]);
    assert_bad(&out, "cannot write the plot /nonexistent/dir/goal.png");
}

#[test]
fn a_container_is_no_obstacle_and_custom_skills_are_used() {
    let skills = write_scene(
        "custom-skills.json",
        r#"{"skills": [{"name": "tidy", "phrases": ["drop"]}, {"name": "insert-into", "phrases": ["put"]}]}"#,
    );
    let out = lingo(&[
        "ground",
        "--scene",
        EXAMPLE,
        "--model",
        model(),
        "--json",
        "--skills",
        skills.to_str().unwrap(),
        "put the chocolate bar in the cyan bowl",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["skill"]["name"], "insert-into");
    assert_eq!(v["source"]["id"], 2);
    assert_eq!(v["references"][0]["id"], 1);
    // Neither the moved chocolate bar nor the object the "in" step attends to (the container
    // it goes into: the pipeline's rule, the same in the daemon) is an obstacle.
    let obstacles: Vec<u64> =
        v["mask"]["obstacles"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    let entered = v["steps"][0]["attended"]["id"].as_u64().unwrap();
    let expected: Vec<u64> = [1, 3, 5, 8, 13, 21].into_iter().filter(|&id| id != entered).collect();
    assert_eq!(obstacles, expected);
    assert_eq!(pair(&v["mask"]["footprint"]), [0.10, 0.05]);
}

#[test]
fn a_calibration_beside_the_model_is_applied_and_a_foreign_one_is_refused() {
    use lingo_runtime::pipeline::{Calibration, calibration, calibration_path};
    let path = scratch("calibrated.onnx");
    std::fs::copy(model(), &path).expect("copy the model");
    let bytes = std::fs::read(&path).expect("read the model");
    let cal_path = calibration_path(&path);
    let c = Calibration::IDENTITY.with_kappa_scale(Predicate::Above, 2.0).expect("factor");
    let args = |p: &PathBuf| -> Vec<String> {
        ["ground", "--scene", EXAMPLE, "--model", p.to_str().expect("utf-8"), "--json", INSTRUCTION]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    // Fitted for another model file: refused, naming the calibration file (exit 2).
    std::fs::write(&cal_path, c.to_file(&"0".repeat(64), "test", serde_json::json!({})))
        .expect("write");
    let a = args(&path);
    let out = lingo(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let line = assert_bad(&out, "fitted for the model with sha256");
    assert!(line.contains(&cal_path.display().to_string()), "{line}");
    // Fitted for this file: applied, and `model.calibration` says so.
    std::fs::write(
        &cal_path,
        c.to_file(&calibration::sha256_hex(&bytes), "test", serde_json::json!({})),
    )
    .expect("write");
    let out = lingo(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["model"]["calibration"], "kappa above x2");
}

/// A near-miss scene: a yellow bowl and a red cube, no yellow cube.
const NEAR_MISS: &str = r#"{"objects": [
  {"id": 1, "label": "green ring", "center": [0.2, 0.25], "size": [0.04, 0.04]},
  {"id": 4, "label": "yellow bowl", "center": [0.5, 0.25], "size": [0.06, 0.06]},
  {"id": 2, "label": "red cube", "center": [0.8, 0.25], "size": [0.04, 0.04]}
]}"#;

#[test]
fn absent_means_no_a_near_miss_is_refused_and_named() {
    let p = write_scene("near-miss.json", NEAR_MISS);
    let scene = p.to_str().unwrap();
    let ground = |extra: &[&str], instruction: &str| {
        let mut args = vec!["ground", "--scene", scene, "--model", model()];
        args.extend_from_slice(extra);
        args.push(instruction);
        lingo(&args)
    };
    let out = ground(&[], "put the green ring left of the yellow cube");
    let err = assert_bad(&out, "no yellow cube; nearest: ");
    assert!(err.contains("yellow bowl #4 (other shape"), "{err}");
    assert!(err.contains("red cube #2 (other colour"), "{err}");
    // The source too.
    let out = ground(&[], "put the yellow cube left of the green ring");
    assert_bad(&out, "the object to move \"yellow cube\" matches no object");
    // --json: the candidates and their scores on stdout, still exit 2.
    let out = ground(&["--json"], "put the green ring left of the yellow cube");
    assert_eq!(out.status.code(), Some(2));
    let v: Value = serde_json::from_slice(&out.stdout).expect("a JSON refusal");
    let nearest = v["refused"]["nearest"].as_array().unwrap();
    assert!(nearest.iter().any(|n| n["id"] == 2 && n["conflict"]["colour"].is_object()), "{v}");
    assert!(nearest.iter().all(|n| n["similarity"].is_number()), "{v}");
    // Synonyms and hypernyms still match; --nearest keeps the old behaviour.
    let out = ground(&[], "put the green ring left of the scarlet block");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let out = ground(&["--nearest"], "put the green ring left of the yellow cube");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn detector_labels_scores_and_duplicates() {
    let text = r#"{"objects": [
      {"id": 1, "label": "green ring", "center": [0.2, 0.25], "size": [0.04, 0.04]},
      {"id": 2, "label": "Dining_Table", "center": [0.6, 0.25], "size": [0.2, 0.1], "score": 0.9},
      {"id": 3, "label": "dining-table", "center": [0.61, 0.25], "size": [0.2, 0.1], "score": 0.5},
      {"id": 4, "label": "TrafficLight", "center": [0.9, 0.25], "size": [0.04, 0.04], "score": 0.2}
    ]}"#;
    let p = write_scene("detector.json", text);
    let scene = p.to_str().unwrap();
    let out = lingo(&[
        "ground",
        "--scene",
        scene,
        "--model",
        model(),
        "--json",
        "put the green ring left of the table",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["references"][0]["id"], 2, "{v}");
    assert_eq!(v["merged"][0]["kept"], 2, "{v}");
    assert_eq!(v["merged"][0]["dropped"], 3, "{v}");
    // A low-scored object is an obstacle only: never a reference.
    let out = lingo(&[
        "ground",
        "--scene",
        scene,
        "--model",
        model(),
        "put the green ring left of the traffic light",
    ]);
    assert_bad(&out, "the reference \"traffic light\" matches no object");
    // A score outside 0 to 1 is a clear error.
    let bad = text.replace("0.2}", "1.2}");
    ground_bad_scene("bad-score.json", &bad, "object 4: score 1.2 must be a number from 0 to 1");
}
