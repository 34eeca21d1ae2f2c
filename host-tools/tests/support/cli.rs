//! Running the real `lingo` binary in tests: a clean environment, scratch files, and the
//! check that bad input exits 2 with exactly one error line.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `lingo` with no model or LLM configuration from the environment, plus `env`.
pub(crate) fn lingo_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lingo"));
    c.args(args);
    for v in [
        "LINGO_MODEL",
        "LINGO_LLM_BASE_URL",
        "LINGO_LLM_MODEL",
        "LINGO_LLM_API_KEY",
        "LINGO_LLM_TIMEOUT_S",
        "LINGO_LLM_MAX_ATTEMPTS",
    ] {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run lingo")
}

pub(crate) fn lingo(args: &[&str]) -> Output {
    lingo_env(args, &[])
}

pub(crate) fn model() -> &'static str {
    super::model::model().to_str().expect("utf-8 path")
}

/// A file under this test binary's scratch folder.
pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("ground-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}

pub(crate) fn write_scene(name: &str, text: &str) -> PathBuf {
    let p = scratch(name);
    // Tests of one binary run on threads and may write the same scene at once: write aside
    // and rename, so that a reader never sees a file half written.
    let aside =
        p.with_extension(format!("{:?}.tmp", std::thread::current().id()).replace(['(', ')'], ""));
    std::fs::write(&aside, text).expect("write scene");
    std::fs::rename(&aside, &p).expect("rename scene");
    p
}

/// Asserts exit status 2, nothing on stdout and exactly one `error: ` line on stderr that
/// contains `want`; returns that line.
pub(crate) fn assert_bad(out: &Output, want: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(out.stdout.is_empty(), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "stderr: {stderr:?}");
    assert!(
        lines[0].starts_with("error: ") && lines[0].contains(want),
        "{:?} lacks {want:?}",
        lines[0]
    );
    lines[0].to_string()
}
