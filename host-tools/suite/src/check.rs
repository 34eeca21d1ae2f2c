//! Scoring a placement against an episode's checks with the task's own metric (docs/reference/lingo-space.md §8).
//!
//! The point, box (SREM) and ParaGon tests are lingo-core's relation checkers; the packing
//! footprint fraction, the goal-region margins and the per-episode aggregation live here.

use lingo_core::{
    Aabb, DISTANCE_TOLERANCE, Point, Predicate, Thresholds, Vector, check_between, check_box,
    check_paragon, check_point, distance_error,
};

use super::episode::{Distance, Episode, Metric};
use crate::scene_file::SceneFile;

/// The score of one placement.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeScore {
    /// Per check, in [0, 1] (a fraction for packing, 0 or 1 otherwise).
    pub per_check: Vec<f32>,
    /// The episode's score in [0, 1].
    pub score: f32,
    /// Whether every check holds fully.
    pub success: bool,
}

/// How much predicate `pred` holds for an object of size `footprint` centred at `p`, against
/// `reference` under `metric`, in [0, 1]. `margin` >= 0 tightens every test by that many
/// metres (the generators' goal-region buffer); scoring uses 0, i.e. lingo-core's checkers
/// with their default thresholds.
pub fn relation_value(
    metric: Metric,
    pred: Predicate,
    p: Point,
    footprint: Vector,
    reference: &Aabb,
    margin: f32,
) -> f32 {
    let Ok(placed) = Aabb::from_center_size(p, footprint) else {
        return 0.0;
    };
    let t = tightened(margin);
    let grown = reference.inflate(Vector::new(margin, margin));
    match metric {
        Metric::Packing => {
            let inner = reference.inflate(Vector::new(-margin, -margin));
            let area = placed.area();
            if area > 0.0 { (placed.intersection_area(&inner) / area).clamp(0.0, 1.0) } else { 0.0 }
        }
        Metric::Paragon => {
            // ParaGon measures from the reference centre per axis, so the margin moves the
            // point back towards the centre on each axis its direction uses.
            let q = match pred.direction() {
                Some(v) => {
                    p - Vector::new(
                        v.x.signum() * margin * f32::from(v.x != 0.0),
                        v.y.signum() * margin * f32::from(v.y != 0.0),
                    )
                }
                None => p,
            };
            hit(check_paragon(pred, q, reference, &t))
        }
        Metric::Box => hit(check_box(
            pred,
            &placed,
            if pred.is_directional() { &grown } else { reference },
            &t,
        )),
        Metric::Point => {
            hit(check_point(pred, p, if pred.is_directional() { &grown } else { reference }, &t))
        }
    }
}

/// lingo-core's default thresholds, each tightened by `margin` (close and center shrink, far
/// grows).
fn tightened(margin: f32) -> Thresholds {
    let d = Thresholds::default();
    Thresholds::new(
        (d.close() - margin).max(0.0),
        d.far() + margin,
        (d.center_radius() - margin).max(0.0),
    )
    .unwrap_or(d)
}

/// Whether a check's value (1 where the relation holds, less where it does not) counts as met.
pub fn check_met(value: f32) -> bool {
    value >= 1.0 - 1e-6
}

/// Scores the placement of the episode's target object at `p`.
pub fn score_placement(ep: &Episode, p: Point) -> EpisodeScore {
    let footprint = footprint_of(&ep.scene, ep.target);
    let boxes = |ids: &[u32]| -> Vec<Aabb> {
        ids.iter().filter_map(|id| ep.scene.object(*id).and_then(|o| o.bbox().ok())).collect()
    };
    let per_check: Vec<f32> = ep
        .checks
        .iter()
        .map(|c| {
            let (firsts, seconds) = (boxes(&c.references), boxes(&c.and));
            firsts
                .iter()
                .map(|b| match (c.predicate, c.distance) {
                    (Predicate::Between, _) => {
                        hit(seconds.iter().any(|second| check_between(p, b, second)))
                    }
                    (_, Some(d)) => hit(at_distance(c.predicate, d, p, footprint, b)),
                    (_, None) => relation_value(ep.metric, c.predicate, p, footprint, b, 0.0),
                })
                .fold(0.0f32, f32::max)
        })
        .collect();
    let n = per_check.len().max(1) as f32;
    let all = per_check.iter().all(|v| check_met(*v));
    let score = match ep.metric {
        Metric::Paragon => {
            if all {
                1.0
            } else {
                0.0
            }
        }
        Metric::Box | Metric::Point | Metric::Packing => per_check.iter().sum::<f32>() / n,
    };
    EpisodeScore { per_check, score, success: all }
}

fn hit(b: bool) -> f32 {
    if b { 1.0 } else { 0.0 }
}

/// Whether the footprint placed at `p` keeps the stated distance `d` to `reference`: within
/// lingo-core's [`DISTANCE_TOLERANCE`] of the gap ([`distance_error`]), and for a side on that
/// side (lingo-core's point checker).
pub fn at_distance(
    predicate: Predicate,
    d: Distance,
    p: Point,
    footprint: Vector,
    reference: &Aabb,
) -> bool {
    let Ok(placed) = Aabb::from_center_size(p, footprint) else { return false };
    let side = d.ring || check_point(predicate, p, reference, &Thresholds::default());
    side && distance_error(predicate, &placed, reference, d.metres, d.ring)
        .is_some_and(|e| e <= DISTANCE_TOLERANCE)
}

/// The footprint of object `id` (zero when it is missing, which validation rules out).
pub fn footprint_of(scene: &SceneFile, id: u32) -> Vector {
    scene.object(id).map_or(Vector::zeros(), |o| Vector::new(o.size[0], o.size[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(x: f32, y: f32, w: f32) -> Aabb {
        Aabb::from_center_size(Point::new(x, y), Vector::new(w, w)).unwrap()
    }

    const S: Vector = Vector::new(0.04, 0.04);

    #[test]
    fn box_test_needs_the_whole_footprint_beyond_the_edge() {
        let r = bx(0.5, 0.25, 0.04);
        // Centre left of the edge but footprint overlapping it: the point test holds, the box
        // test does not.
        let p = Point::new(0.47, 0.25);
        assert_eq!(relation_value(Metric::Point, Predicate::Left, p, S, &r, 0.0), 1.0);
        assert_eq!(relation_value(Metric::Box, Predicate::Left, p, S, &r, 0.0), 0.0);
        assert_eq!(
            relation_value(Metric::Box, Predicate::Left, Point::new(0.45, 0.25), S, &r, 0.0),
            1.0
        );
        // A margin pushes the boundary out.
        assert_eq!(
            relation_value(Metric::Box, Predicate::Left, Point::new(0.45, 0.25), S, &r, 0.05),
            0.0
        );
    }

    #[test]
    fn packing_is_the_footprint_fraction() {
        let c = bx(0.5, 0.25, 0.2);
        assert_eq!(
            relation_value(Metric::Packing, Predicate::In, Point::new(0.5, 0.25), S, &c, 0.0),
            1.0
        );
        // Half the footprint sticks out over the right edge at x = 0.6.
        let v = relation_value(Metric::Packing, Predicate::In, Point::new(0.6, 0.25), S, &c, 0.0);
        assert!((v - 0.5).abs() < 1e-4, "{v}");
        assert_eq!(
            relation_value(Metric::Packing, Predicate::In, Point::new(0.9, 0.25), S, &c, 0.0),
            0.0
        );
    }

    #[test]
    fn paragon_directions_are_per_axis_from_the_centre() {
        let r = bx(0.5, 0.25, 0.04);
        let v = |rel, x, y| relation_value(Metric::Paragon, rel, Point::new(x, y), S, &r, 0.0);
        assert_eq!(v(Predicate::Left, 0.49, 0.4), 1.0);
        assert_eq!(v(Predicate::Left, 0.51, 0.25), 0.0);
        assert_eq!(v(Predicate::AboveLeft, 0.4, 0.3), 1.0);
        assert_eq!(v(Predicate::AboveLeft, 0.4, 0.2), 0.0);
        assert_eq!(v(Predicate::Center, 0.55, 0.25), 1.0);
        assert_eq!(v(Predicate::Center, 0.6, 0.25), 0.0);
    }

    #[test]
    fn close_and_far_use_centre_distance() {
        let r = bx(0.2, 0.25, 0.04);
        let v = |rel, x| relation_value(Metric::Point, rel, Point::new(x, 0.25), S, &r, 0.0);
        assert_eq!(v(Predicate::Close, 0.4), 1.0);
        assert_eq!(v(Predicate::Close, 0.5), 0.0);
        assert_eq!(v(Predicate::Far, 0.7), 1.0);
        assert_eq!(v(Predicate::Far, 0.6), 0.0);
    }
}
