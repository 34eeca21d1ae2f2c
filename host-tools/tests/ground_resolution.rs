//! The resolution contract of `lingo ground` (docs/guides/ground.md, "Grid and resolution") on the
//! shipped model: the grid is chosen from a cell size and reported, a coarse grid is a warning,
//! and workspaces the model or the grid cannot serve exit 2 naming the workspace and the limit.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const LINGO: &str = env!("CARGO_BIN_EXE_lingo");
const INSTRUCTION: &str = "put the red apple left of the green mug";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model() -> String {
    repo().join("models/lingo-default.onnx").display().to_string()
}

/// examples/scene.json's objects in the workspace `[min, max]`, written to a fresh file.
fn scene_in(name: &str, min: [f64; 2], max: [f64; 2]) -> String {
    let text = std::fs::read_to_string(repo().join("examples/scene.json")).expect("example scene");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("example scene JSON");
    v["workspace"] = serde_json::json!({"min": min, "max": max});
    let d = std::env::temp_dir().join(format!("lingo-resolution-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    let p = d.join(format!("{name}.json"));
    std::fs::write(&p, v.to_string()).expect("write scene");
    p.display().to_string()
}

fn ground(scene: &str, extra: &[&str]) -> Output {
    let model = model();
    let mut args = vec!["ground", "--model", &model, "--scene", scene];
    args.extend_from_slice(extra);
    args.push(INSTRUCTION);
    Command::new(LINGO).args(&args).env_remove("LINGO_MODEL").output().expect("run lingo")
}

fn json(out: &Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(0), "stderr {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[track_caller]
fn refused(out: &Output, want: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr {stderr:?}");
    assert!(out.stdout.is_empty());
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    for w in want {
        assert!(stderr.contains(w), "{stderr:?} lacks {w:?}");
    }
}

fn close(a: &serde_json::Value, b: f64) -> bool {
    (a.as_f64().unwrap() - b).abs() < 1e-6
}

#[test]
fn the_default_grid_is_chosen_from_the_cell_size_and_reported() {
    let table = scene_in("table", [0.0, 0.0], [1.0, 0.5]);
    let r = json(&ground(&table, &["--json", "--top-k", "0"]));
    assert_eq!(r["grid"]["cells"], serde_json::json!([640, 320]));
    assert!(
        close(&r["grid"]["cell_size"][0], 0.0015625)
            && close(&r["grid"]["cell_size"][1], 0.0015625)
    );
    assert_eq!(
        (r["grid"]["coarse"].as_bool(), r["warnings"].as_array().map(Vec::len)),
        (Some(false), Some(0))
    );
    // A 1.5 m x 0.75 m workspace around the same objects keeps the cell: more cells, not
    // coarser ones. The goal may now lie beyond the old table's edge, but still left of the mug
    // (#8 at x 0.30, 8 cm wide).
    let wide = scene_in("wide", [-0.25, -0.1], [1.25, 0.65]);
    let w = json(&ground(&wide, &["--json", "--top-k", "0"]));
    assert_eq!(w["grid"]["cells"], serde_json::json!([960, 480]));
    assert!(
        close(&w["grid"]["cell_size"][0], 0.0015625)
            && close(&w["grid"]["cell_size"][1], 0.0015625)
    );
    let x = w["goal"][0].as_f64().unwrap();
    assert!((-0.25..0.26).contains(&x), "goal x {x}");
    // --cell-size sets another size.
    let c = json(&ground(&table, &["--json", "--top-k", "0", "--cell-size", "0.005"]));
    assert_eq!(c["grid"]["cells"], serde_json::json!([200, 100]));
}

/// examples/scene.json with every coordinate moved by `t`.
fn translated(name: &str, t: [f64; 2]) -> String {
    let text = std::fs::read_to_string(repo().join("examples/scene.json")).expect("example scene");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("example scene JSON");
    let shift = |p: &mut serde_json::Value| {
        for (k, d) in t.iter().enumerate() {
            p[k] = serde_json::json!(p[k].as_f64().unwrap() + d);
        }
    };
    shift(&mut v["workspace"]["min"]);
    shift(&mut v["workspace"]["max"]);
    for o in v["objects"].as_array_mut().unwrap() {
        shift(&mut o["center"]);
    }
    let d = std::env::temp_dir().join(format!("lingo-resolution-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    let p = d.join(format!("{name}.json"));
    std::fs::write(&p, v.to_string()).expect("write scene");
    p.display().to_string()
}

#[test]
fn the_goal_does_not_depend_on_the_frames_origin() {
    // The README's table with its corner at (10, -4) m (a robot-base frame, say): the network
    // sees the scene centred, so the goal moves with the scene, to within float rounding.
    let home = json(&ground(&translated("home", [0.0, 0.0]), &["--json"]));
    let away = json(&ground(&translated("away", [10.0, -4.0]), &["--json"]));
    for (k, t) in [10.0, -4.0].iter().enumerate() {
        let (a, b) = (home["goal"][k].as_f64().unwrap(), away["goal"][k].as_f64().unwrap());
        assert!((b - t - a).abs() < 1e-4, "axis {k}: {a} at home, {b} away");
    }
    assert_eq!(home["grid"]["cells"], away["grid"]["cells"]);
    assert_eq!(home["references"][0]["id"], away["references"][0]["id"]);
}

#[test]
fn a_coarse_grid_is_a_warning_in_text_and_json() {
    let table = scene_in("coarse", [0.0, 0.0], [1.0, 0.5]);
    // 1.5625 cm cells: more than a quarter of the 2 cm marker, less than the marker.
    let j = json(&ground(&table, &["--json", "--grid", "64x32"]));
    assert_eq!(j["grid"]["coarse"].as_bool(), Some(true));
    let w = j["warnings"][0].as_str().unwrap();
    assert!(w.contains("0.0156 x 0.0156 m") && w.contains("#21"), "{w}");
    let text = ground(&table, &["--grid", "64x32"]);
    assert_eq!(text.status.code(), Some(0));
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(
        out.lines().nth(1).is_some_and(|l| l.starts_with("warning: grid cells are 0.0156")),
        "{out}"
    );
}

#[test]
fn a_workspace_wider_than_the_models_range_is_grounded_around_its_objects() {
    // A 3 m x 1.5 m table around the README's objects: wider than the 2 x 1 m range on both
    // axes, so the network sees the objects centred, and the grid covers the whole table.
    let big = scene_in("big", [-1.0, -0.5], [2.0, 1.0]);
    let r = json(&ground(&big, &["--json", "--top-k", "0"]));
    let cells = r["grid"]["cells"].as_array().unwrap();
    let (nx, ny) = (cells[0].as_f64().unwrap(), cells[1].as_f64().unwrap());
    let dx = r["grid"]["cell_size"][0].as_f64().unwrap();
    assert!(
        (nx * dx - 3.0).abs() < 1e-4 && nx * ny <= f64::from(1u32 << 20),
        "{nx} x {ny} cells of {dx}"
    );
    // Left of the green mug (#8 at x 0.30, 8 cm wide), as on the default table.
    let x = r["goal"][0].as_f64().unwrap();
    assert!((-1.0..0.26).contains(&x), "goal x {x}");
    // Another wide table around the same objects: the same shift, so the same goal to within
    // the cells of the two grids.
    let other =
        json(&ground(&scene_in("other", [-1.4, -0.7], [1.7, 0.9]), &["--json", "--top-k", "0"]));
    for k in 0..2 {
        let (a, b) = (r["goal"][k].as_f64().unwrap(), other["goal"][k].as_f64().unwrap());
        assert!((a - b).abs() < 0.005, "axis {k}: {a} against {b}");
    }
    // Objects spread wider than the range there: the scene is scaled onto the table (the
    // runtime's rule 5), with the cells the table would have.
    let text = std::fs::read_to_string(&big).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["objects"][0]["center"] = serde_json::json!([-0.9, 0.2]);
    v["objects"][1]["center"] = serde_json::json!([1.9, 0.2]);
    let spread = Path::new(&big).with_file_name("spread.json");
    std::fs::write(&spread, v.to_string()).unwrap();
    let r = json(&ground(&spread.display().to_string(), &["--json", "--top-k", "0"]));
    assert_eq!(r["grid"]["cells"][0], 640, "{}", r["grid"]);
}

#[test]
fn workspaces_that_cannot_be_right_exit_2_naming_the_workspace_and_the_limit() {
    let range = "lingo grounds workspaces from 0.1 to 200 times the 1.0 m x 0.5 m table (0.1 m to 200 m across)";
    // The cases: kilometre-wide and 1e30 m workspaces around the README's objects.
    let km = scene_in("km", [-1e6, -1e6], [1e6, 1e6]);
    refused(
        &ground(&km, &[]),
        &["[-1000000, -1000000] .. [1000000, 1000000] m", range, "is it in metres?"],
    );
    let huge = scene_in("huge", [-1e30, -1e30], [1e30, 1e30]);
    refused(&ground(&huge, &["--json"]), &[range]);
    // A 100 m field around objects of a few centimetres: scaled onto the table, its cells
    // (15.6 cm) are wider than the objects.
    let field = scene_in("field", [0.0, 0.0], [100.0, 50.0]);
    refused(&ground(&field, &[]), &["[0, 0] .. [100, 50] m", "wider than the smallest object"]);
    let far = scene_in("far", [0.0, 0.0], [300.0, 150.0]);
    refused(&ground(&far, &[]), &["[0, 0] .. [300, 150] m is 300 x 150 m", range]);
    // Cells wider than the smallest object (the 2 cm marker, #21).
    let table = scene_in("cells", [0.0, 0.0], [1.0, 0.5]);
    refused(
        &ground(&table, &["--grid", "16x8"]),
        &["cells of 0.0625 x 0.0625 m (16 x 8)", "#21", "0.0200 m"],
    );
    refused(&ground(&table, &["--cell-size", "0.03"]), &["wider than the smallest object"]);
    refused(&ground(&table, &["--cell-size=-1"]), &["cell size -1"]);
    refused(&ground(&table, &["--cell-size", "0.01", "--grid", "64x32"]), &["--grid"]);
}
