//! `lingo ground` on what people say beyond the paper's templates, through the real binary:
//! stated distances land at the stated gap, "between" in the middle of the free space, picks
//! choose the object and `--json` lists what was considered, and every bad input of the
//! language issue exits 2 with one error line and no goal.

#[path = "support/cli.rs"]
mod cli;
#[path = "support/model.rs"]
mod model;

use lingo_core::{
    Aabb, DISTANCE_TOLERANCE, Point, Predicate, Vector, check_between, distance_error,
};
use serde_json::Value;

use cli::{assert_bad, lingo, model, write_scene};

/// Two cups of one label (ids 1 and 2, left and right), a plate, a bowl and the moved mug.
const TWINS: &str = r#"{"workspace": {"min": [0, 0], "max": [1, 0.5]}, "objects": [
    {"id": 1, "label": "red cup", "center": [0.2, 0.3], "size": [0.06, 0.06]},
    {"id": 2, "label": "red cup", "center": [0.75, 0.3], "size": [0.06, 0.06]},
    {"id": 3, "label": "white plate", "center": [0.5, 0.12], "size": [0.1, 0.1]},
    {"id": 4, "label": "blue bowl", "center": [0.45, 0.4], "size": [0.08, 0.08]},
    {"id": 5, "label": "green mug", "center": [0.08, 0.08], "size": [0.05, 0.05]}
]}"#;

fn ground(instruction: &str) -> (std::process::Output, Option<Value>) {
    let scene = write_scene("twins.json", TWINS);
    let out = lingo(&[
        "ground",
        "--scene",
        scene.to_str().unwrap(),
        "--model",
        model(),
        "--json",
        instruction,
    ]);
    let v = serde_json::from_slice(&out.stdout).ok();
    (out, v)
}

fn bbox(x: f32, y: f32, s: f32) -> Aabb {
    Aabb::from_center_size(Point::new(x, y), Vector::new(s, s)).unwrap()
}

fn goal(v: &Value) -> Point {
    Point::new(v["goal"][0].as_f64().unwrap() as f32, v["goal"][1].as_f64().unwrap() as f32)
}

#[test]
fn a_stated_distance_is_the_gap_between_footprints() {
    let plate = Aabb::from_center_size(Point::new(0.5, 0.12), Vector::new(0.1, 0.1)).unwrap();
    for (text, pred, metres, ring) in [
        ("put the green mug 10 cm left of the white plate", Predicate::Left, 0.1, false),
        ("put the green mug right of the white plate by 0.08 m", Predicate::Right, 0.08, false),
        ("put the green mug ten centimetres behind the white plate", Predicate::Above, 0.1, false),
        ("put the green mug 12 cm away from the white plate", Predicate::Close, 0.12, true),
    ] {
        let (out, v) = ground(text);
        assert_eq!(out.status.code(), Some(0), "{text}: {}", String::from_utf8_lossy(&out.stderr));
        let v = v.unwrap();
        let placed = bbox(goal(&v).x, goal(&v).y, 0.05);
        let e = distance_error(pred, &placed, &plate, metres, ring).unwrap();
        assert!(e <= DISTANCE_TOLERANCE / 2.0, "{text}: {e} m off the stated gap");
        assert_eq!(v["references"][0]["distance"]["metres"].as_f64().unwrap() as f32, metres);
    }
}

#[test]
fn between_lands_in_the_middle_of_the_free_space() {
    let (out, v) = ground("put the green mug halfway between the white plate and the blue bowl");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let p = goal(&v.unwrap());
    let (plate, bowl) = (bbox(0.5, 0.12, 0.1), bbox(0.45, 0.4, 0.08));
    assert!(check_between(p, &plate, &bowl), "{p:?}");
    let mid = lingo_core::Gap::between(&plate, &bowl).unwrap().middle();
    assert!((p.x - mid.x).abs() < 0.01 && (p.y - mid.y).abs() < 0.01, "{p:?} vs {mid:?}");
}

#[test]
fn picks_choose_among_twins_and_json_says_which() {
    let (out, v) = ground("put the green mug left of the rightmost red cup");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = v.unwrap();
    assert_eq!(v["picks"][0]["candidates"], serde_json::json!([1, 2]));
    assert_eq!(v["picks"][0]["chosen"], serde_json::json!([2]));
    assert_eq!(v["references"][0]["id"], 2);
    let p = goal(&v);
    assert!(p.x < 0.72 && p.x > 0.3, "left of cup 2, not of cup 1: {p:?}");
    // The object to move picked among twins.
    let (out, v) = ground("put the red cup nearest the white plate behind the blue bowl");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = v.unwrap();
    assert_eq!(v["source"]["id"], 2, "cup 2 is nearer the plate");
    assert_eq!(v["picks"][0]["relation"], Value::Null);
}

#[test]
fn every_bad_instruction_is_refused_with_exit_2() {
    for (text, want) in [
        ("put the green mug -5 cm left of the white plate", "is not more than zero"),
        ("put the green mug 10 km left of the white plate", "off the workspace"),
        ("put the green mug 1 m behind the white plate", "off the workspace"),
        ("put the green mug between the blue bowl and the blue bowl", "same object twice"),
        ("put the green mug between the blue bowl", "two references"),
        ("put the green mug left of the third red cup from the left", "not 3"),
        ("put the green mug 10 cm in the blue bowl", "goes with a direction"),
        (
            "put the green mug left of the red cup that is behind the blue bowl",
            "no \"red cup\" is above",
        ),
        ("put the green mug behind it", "names no object"),
    ] {
        let (out, _) = ground(text);
        assert_bad(&out, want);
    }
}
