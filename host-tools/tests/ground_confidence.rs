//! `lingo ground`'s success probability (issue 36 item 5) through the real binary and the
//! shipped model with its confidence file: reported with every goal, `--min-confidence`
//! refusing below it with exit status 3, and a model without (or with a bad) confidence file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const LINGO: &str = env!("CARGO_BIN_EXE_lingo");
const INSTRUCTION: &str = "put the red apple right of the green mug";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model() -> PathBuf {
    repo().join("models/lingo-default.onnx")
}

fn run(model: &Path, extra: &[&str]) -> Output {
    let scene = repo().join("examples/scene.json");
    let mut args =
        vec!["ground", "--scene", scene.to_str().unwrap(), "--model", model.to_str().unwrap()];
    args.extend_from_slice(extra);
    args.push(INSTRUCTION);
    Command::new(LINGO).args(&args).output().expect("run lingo")
}

/// A copy of the shipped model and its calibration in a fresh folder, with `confidence` as
/// its confidence file when given.
fn copy(name: &str, confidence: Option<&str>) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lingo-confidence-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let m = d.join("lingo-default.onnx");
    std::fs::copy(model(), &m).unwrap();
    std::fs::copy(
        repo().join("models/lingo-default.calibration.json"),
        d.join("lingo-default.calibration.json"),
    )
    .unwrap();
    if let Some(text) = confidence {
        std::fs::write(d.join("lingo-default.confidence.json"), text).unwrap();
    }
    m
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_goal_carries_its_success_probability() {
    let out = run(&model(), &["--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = v["confidence"].as_f64().expect("a confidence");
    assert!(c > 0.0 && c < 1.0, "{c}");
    let text = run(&model(), &[]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains(&format!("confidence: {c:.3}")), "{text}");
}

#[test]
fn below_min_confidence_the_goal_is_refused_with_exit_3() {
    let out = run(&model(), &["--json", "--min-confidence", "1"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("goal").is_none(), "a refusal gives no goal: {v}");
    assert_eq!(v["low_confidence"]["min_confidence"], 1.0);
    assert!(v["low_confidence"]["confidence"].as_f64().unwrap() < 1.0);
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: the goal's success probability is ")
            && err.contains("ask before acting"),
        "{err}"
    );
    // At or under the goal's probability it is given.
    assert_eq!(run(&model(), &["--min-confidence", "0"]).status.code(), Some(0));
    // Not a probability: bad input.
    for bad in ["1.5", "-0.1", "NaN", "high"] {
        let out = run(&model(), &["--min-confidence", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", stderr(&out));
    }
}

#[test]
fn without_a_confidence_file_there_is_none_and_min_confidence_is_refused() {
    let m = copy("none", None);
    let out = run(&m, &["--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("confidence").is_none(), "{v}");
    let out = run(&m, &["--min-confidence", "0.5"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("lingo-default.confidence.json"), "{}", stderr(&out));
    // Nor with --top-k 0: no candidates, no features.
    let out = run(&model(), &["--top-k", "0", "--min-confidence", "0.5"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[test]
fn a_bad_confidence_file_is_refused_when_the_model_loads() {
    for (name, text, why) in [
        ("garbage", "{", "not a confidence file"),
        (
            "other-model",
            &std::fs::read_to_string(repo().join("models/lingo-default.confidence.json"))
                .unwrap()
                .replace("\"model_sha256\": \"", "\"model_sha256\": \"00"),
            "fitted for the model",
        ),
    ] {
        let m = copy(name, Some(text));
        let out = run(&m, &[]);
        assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
        assert!(stderr(&out).contains(why), "{name}: {}", stderr(&out));
    }
}
