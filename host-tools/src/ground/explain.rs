//! `lingo ground --explain`: for the goal and each ranked candidate, which relations hold by
//! lingo-core's checkers: `check_point` (the placed centre against the reference box) and
//! `check_box` (the moved object's whole footprint against it, SREM's rule).

use lingo_core::{
    Aabb, DISTANCE_TOLERANCE, Point, Predicate, Thresholds, Vector, check_between, check_box,
    check_point, distance_error,
};
use serde::Serialize;

use super::Grounded;
use crate::parse::Relation;
use crate::scene_file::SceneFile;

/// One relation checked at one candidate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RelationCheck {
    /// The reference phrase.
    pub reference: String,
    /// The canonical predicate.
    pub predicate: Predicate,
    /// The reference object's id.
    pub object: u32,
    /// `check_point` at the candidate.
    pub point: bool,
    /// `check_box` with the moved object's footprint there (`None` for the robot, which has
    /// no footprint).
    #[serde(rename = "box")]
    pub footprint: Option<bool>,
}

/// One candidate and its checks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// 1 for the goal, then the next candidates in order.
    pub rank: usize,
    /// The candidate, scene-frame metres.
    pub point: [f32; 2],
    /// Its share of the grid distribution's mass (`None` when no ranking was asked for).
    pub mass_share: Option<f32>,
    /// The checks, in relation order.
    pub relations: Vec<RelationCheck>,
    /// Relations that hold by `check_point`.
    pub satisfied_point: usize,
}

/// The candidates of a grounding, the goal first, each with every relation checked.
pub fn explain(scene: &SceneFile, g: &Grounded) -> anyhow::Result<Vec<Candidate>> {
    let t = Thresholds::default();
    let footprint =
        g.source.as_ref().map(|s| scene.objects[s.index].size).map(|s| Vector::new(s[0], s[1]));
    let mut points: Vec<(Point, Option<f32>)> =
        g.grounding.alternatives.iter().map(|r| (r.goal.point, Some(r.mass_share))).collect();
    if points.first().map(|p| p.0) != Some(g.grounding.goal.point) {
        points.insert(0, (g.grounding.goal.point, None));
    }
    let mut out = Vec::with_capacity(points.len());
    for (rank, (p, share)) in points.into_iter().enumerate() {
        let placed = match footprint {
            Some(f) => Some(Aabb::from_center_size(p, f)?),
            None => None,
        };
        let boxes = g
            .references
            .iter()
            .map(|m| scene.objects[m.index].bbox())
            .collect::<Result<Vec<Aabb>, _>>()?;
        let mut relations = Vec::with_capacity(g.references.len());
        for (k, (r, m)) in g.relations.iter().zip(&g.references).enumerate() {
            let (point, footprint) = check(&g.relations, &boxes, k, p, placed.as_ref(), &t);
            relations.push(RelationCheck {
                reference: r.reference.clone(),
                predicate: r.predicate,
                object: m.id,
                point,
                footprint,
            });
        }
        out.push(Candidate {
            rank: rank + 1,
            point: [p.x, p.y],
            mass_share: share,
            satisfied_point: relations.iter().filter(|c| c.point).count(),
            relations,
        });
    }
    Ok(out)
}

/// Relation `k` of `relations` (a step each, "between" as two in a row) checked at `p`, with
/// `boxes` the references' footprints and `placed` the moved footprint there: (the point
/// check, the box check). "between" holds when `p` is between its two references
/// ([`check_between`], both entries alike); a stated distance holds when the footprint (a
/// point for the robot) is within [`DISTANCE_TOLERANCE`] of it ([`distance_error`]), on its
/// side for a side.
pub fn check(
    relations: &[Relation],
    boxes: &[Aabb],
    k: usize,
    p: Point,
    placed: Option<&Aabb>,
    t: &Thresholds,
) -> (bool, Option<bool>) {
    let r = &relations[k];
    if r.predicate == Predicate::Between {
        let first = k - between_position(relations, k);
        let held = boxes.get(first + 1).is_some_and(|b| check_between(p, &boxes[first], b));
        return (held, placed.map(|_| held));
    }
    let reference = &boxes[k];
    let Some(d) = r.distance else {
        return (
            check_point(r.predicate, p, reference, t),
            placed.map(|b| check_box(r.predicate, b, reference, t)),
        );
    };
    let at = |b: &Aabb| {
        distance_error(r.predicate, b, reference, d.metres, d.ring)
            .is_some_and(|e| e <= DISTANCE_TOLERANCE)
    };
    let side = d.ring || check_point(r.predicate, p, reference, t);
    // The gap is the footprint's; the robot's footprint is its point.
    let point = Aabb::from_center_size(p, Vector::new(0.0, 0.0)).ok();
    let held = side && placed.or(point.as_ref()).is_some_and(at);
    (held, placed.map(|_| held))
}

/// 0 when "between" relation `k` is its pair's first, 1 when its second.
fn between_position(relations: &[Relation], k: usize) -> usize {
    let run = relations[..=k].iter().rev().take_while(|r| r.predicate == Predicate::Between);
    (run.count() + 1) % 2
}

/// The checks as text: one line per candidate, one `predicate "reference" #id point/box` item
/// per relation ("yes", "no", or "-" for a box check that does not apply).
pub fn table(candidates: &[Candidate]) -> String {
    let yn = |b: bool| if b { "yes" } else { "no" };
    let mut out = String::from("explain (point check / box check per relation):\n");
    for c in candidates {
        let share = c.mass_share.map_or(String::new(), |s| format!(" mass {s:.3}"));
        out.push_str(&format!(
            "  #{} ({:.4}, {:.4}){share}, {}/{} hold:",
            c.rank,
            c.point[0],
            c.point[1],
            c.satisfied_point,
            c.relations.len()
        ));
        for r in &c.relations {
            out.push_str(&format!(
                " {} {:?} #{} {}/{};",
                r.predicate,
                r.reference,
                r.object,
                yn(r.point),
                r.footprint.map_or("-", yn)
            ));
        }
        out.pop();
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lists_every_check() {
        let c = Candidate {
            rank: 1,
            point: [0.25, 0.125],
            mass_share: Some(0.5),
            satisfied_point: 1,
            relations: vec![
                RelationCheck {
                    reference: "ring".into(),
                    predicate: Predicate::Left,
                    object: 3,
                    point: true,
                    footprint: Some(false),
                },
                RelationCheck {
                    reference: "bowl".into(),
                    predicate: Predicate::Far,
                    object: 4,
                    point: false,
                    footprint: None,
                },
            ],
        };
        assert_eq!(
            table(&[c]),
            "explain (point check / box check per relation):\n  #1 (0.2500, 0.1250) mass 0.500, 1/2 hold: left \"ring\" #3 yes/no; far \"bowl\" #4 no/-\n"
        );
    }
}
