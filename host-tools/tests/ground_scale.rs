//! `lingo ground` at other scales, through the real binary (issue 36, "Any scale"): a yard
//! with a car and the robot itself, a shelf, and workspaces no scale makes sense of.

#[path = "support/cli.rs"]
#[allow(dead_code)]
mod cli;
#[path = "support/model.rs"]
#[allow(dead_code)]
mod model;

use lingo_core::{Aabb, Point, Vector};
use serde_json::Value;

use cli::{assert_bad, lingo, write_scene};

/// The shipped model: what grounds a yard is the trained network (the seeded test model of
/// the other `lingo ground` tests has learnt nothing).
const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lingo-default.onnx");

/// A 24 m x 12 m yard: a red car, a blue van, an oak tree and the robot (id 9).
const YARD: &str = r#"{"workspace": {"min": [0, 0], "max": [24, 12]}, "objects": [
    {"id": 1, "label": "red car", "center": [12.0, 6.0], "size": [4.5, 1.8]},
    {"id": 2, "label": "blue van", "center": [17.0, 3.0], "size": [5.0, 2.0]},
    {"id": 3, "label": "oak tree", "center": [5.0, 9.5], "size": [1.5, 1.5]},
    {"id": 9, "label": "Robot", "center": [20.0, 9.0], "size": [0.6, 0.6]}
]}"#;

fn ground(name: &str, scene: &str, instruction: &str) -> (std::process::Output, Option<Value>) {
    let scene = write_scene(name, scene);
    let out = lingo(&[
        "ground",
        "--scene",
        scene.to_str().unwrap(),
        "--model",
        MODEL,
        "--json",
        instruction,
    ]);
    let v = serde_json::from_slice(&out.stdout).ok();
    (out, v)
}

fn goal(v: &Value) -> Point {
    Point::new(v["goal"][0].as_f64().unwrap() as f32, v["goal"][1].as_f64().unwrap() as f32)
}

#[test]
fn the_robot_drives_left_of_the_car_in_a_yard() {
    let car = Aabb::from_center_size(Point::new(12.0, 6.0), Vector::new(4.5, 1.8)).unwrap();
    for text in ["drive to the left of the red car", "go left of the red car"] {
        let (out, v) = ground("yard.json", YARD, text);
        assert_eq!(out.status.code(), Some(0), "{text}: {}", String::from_utf8_lossy(&out.stderr));
        let v = v.unwrap();
        // The object labelled robot is the one that moves: its footprint clears the car.
        assert_eq!(v["source"]["id"], 9, "{text}: {}", v["source"]);
        let g = goal(&v);
        assert!(g.x + 0.3 <= car.min().x, "{text}: goal {g:?} not left of the car");
        assert!((g.y - 6.0).abs() < 0.9 + 1e-3, "{text}: goal {g:?} beside the car");
        // Scaled onto the table: 640 x 320 cells over the yard, as over the table.
        assert_eq!(v["grid"]["cells"], serde_json::json!([640, 320]), "{}", v["grid"]);
    }
    // Stated distances stay in metres: 2 m to the right of the van (its cells are 3.75 cm).
    let van = Aabb::from_center_size(Point::new(17.0, 3.0), Vector::new(5.0, 2.0)).unwrap();
    let (out, v) = ground("yard.json", YARD, "drive 2 m right of the blue van");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let g = goal(&v.unwrap());
    let gap = g.x - 0.3 - van.max().x;
    assert!((gap - 2.0).abs() <= 0.0375, "gap {gap} m, goal {g:?}");
    // 4 m would put the robot's footprint past the yard's edge: refused, not moved short.
    let (out, _) = ground("yard.json", YARD, "drive 4 m right of the blue van");
    assert_bad(&out, "4 m right \"blue van\" is off the workspace");
}

#[test]
fn a_shelf_grounds_and_absurd_workspaces_are_refused() {
    // A shelf 0.3 m x 0.15 m with spice jars of 2 cm.
    let shelf = r#"{"workspace": {"min": [0, 0], "max": [0.3, 0.15]}, "objects": [
        {"id": 1, "label": "red jar", "center": [0.1, 0.07], "size": [0.02, 0.02]},
        {"id": 2, "label": "green jar", "center": [0.22, 0.08], "size": [0.02, 0.02]}
    ]}"#;
    let (out, v) = ground("shelf.json", shelf, "put the red jar right of the green jar");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let g = goal(&v.unwrap());
    assert!(g.x >= 0.23 + 0.01 - 1e-3 && (g.y - 0.08).abs() < 0.03, "goal {g:?}");
    // 10 km with 1 mm objects, and a workspace of 5 mm: refused, naming the workspace.
    let huge = r#"{"workspace": {"min": [0, 0], "max": [10000, 5000]}, "objects": [
        {"id": 1, "label": "red cube", "center": [10, 10], "size": [0.001, 0.001]},
        {"id": 2, "label": "blue bowl", "center": [20, 10], "size": [0.001, 0.001]}
    ]}"#;
    let (out, _) = ground("huge.json", huge, "put the red cube left of the blue bowl");
    assert_bad(&out, "is it in metres?");
    let tiny = r#"{"workspace": {"min": [0, 0], "max": [0.005, 0.0025]}, "objects": [
        {"id": 1, "label": "red cube", "center": [0.001, 0.001], "size": [0.0005, 0.0005]},
        {"id": 2, "label": "blue bowl", "center": [0.004, 0.001], "size": [0.0005, 0.0005]}
    ]}"#;
    let (out, _) = ground("tiny.json", tiny, "put the red cube left of the blue bowl");
    assert_bad(&out, "0.1 m to 200 m across");
    // A robot outside the yard is a bad scene file.
    let outside = YARD.replace("[20.0, 9.0]", "[30.0, 9.0]");
    let (out, _) = ground("outside.json", &outside, "drive to the left of the red car");
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}
