//! Scoring a placement against an episode's checks with the task's own metric (REFERENCE.md 8).
//!
//! The point and box tests are lingo-core's relation checkers; the task-specific metrics (the
//! packing footprint fraction and ParaGon's direction vectors) live here with the tasks.

use lingo_core::{Aabb, Point, Vector};

use super::episode::{Episode, Metric, Relation};
use crate::scene_file::SceneFile;

/// "close": centre distance below 150 px of the reference image (0.234 m).
pub const CLOSE: f32 = 0.234_375;
/// "far": centre distance above 300 px (0.469 m).
pub const FAR: f32 = 0.468_75;
/// ParaGon "center": distance to the reference centre at most 40 px (0.0625 m).
pub const PARAGON_CENTER: f32 = 0.0625;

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

/// How much relation `rel` holds for an object of size `footprint` centred at `p`, against
/// `reference` under `metric`, in [0, 1]. `margin` >= 0 tightens every test by that many
/// metres (the generators' goal-region buffer); scoring uses 0.
pub fn relation_value(
    metric: Metric,
    rel: Relation,
    p: Point,
    footprint: Vector,
    reference: &Aabb,
    margin: f32,
) -> f32 {
    let placed = match Aabb::from_center_size(p, footprint) {
        Ok(b) => b,
        Err(_) => return 0.0,
    };
    let grown = reference.inflate(Vector::new(margin, margin));
    let hit = |b: bool| if b { 1.0 } else { 0.0 };
    match (metric, rel) {
        (_, Relation::Close) => hit((p - reference.center()).norm() < CLOSE - margin),
        (_, Relation::Far) => hit((p - reference.center()).norm() > FAR + margin),
        (Metric::Packing, _) => {
            let inner = reference.inflate(Vector::new(-margin, -margin));
            let area = placed.area();
            if area > 0.0 {
                (placed.intersection_area(&inner) / area).clamp(0.0, 1.0)
            } else {
                0.0
            }
        }
        (Metric::Paragon, Relation::Center) => {
            hit((p - reference.center()).norm() <= PARAGON_CENTER - margin)
        }
        (Metric::Paragon, r) => match r.direction() {
            // Each non-zero axis of the direction vector must point away from the centre.
            Some((vx, vy)) => {
                let d = p - reference.center();
                hit((vx == 0.0 || d.x * vx >= margin) && (vy == 0.0 || d.y * vy >= margin))
            }
            None => hit(reference
                .inflate(Vector::new(-margin, -margin))
                .contains_strict(p)),
        },
        (Metric::Box, r) => hit(core_checks::box_holds(r, &placed, &grown)),
        (Metric::Point, r) => hit(core_checks::point_holds(r, p, &grown)),
    }
}

/// Scores the placement of the episode's target object at `p`.
pub fn score_placement(ep: &Episode, p: Point) -> EpisodeScore {
    let footprint = footprint_of(&ep.scene, ep.target);
    let per_check: Vec<f32> = ep
        .checks
        .iter()
        .map(|c| {
            c.references
                .iter()
                .filter_map(|id| ep.scene.object(*id).and_then(|o| o.bbox().ok()))
                .map(|b| relation_value(ep.metric, c.predicate, p, footprint, &b, 0.0))
                .fold(0.0f32, f32::max)
        })
        .collect();
    let n = per_check.len().max(1) as f32;
    let all = per_check.iter().all(|v| *v >= 1.0 - 1e-6);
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
    EpisodeScore {
        per_check,
        score,
        success: all,
    }
}

/// The footprint of object `id` (zero when it is missing, which validation rules out).
pub fn footprint_of(scene: &SceneFile, id: u32) -> Vector {
    scene
        .object(id)
        .map_or(Vector::zeros(), |o| Vector::new(o.size[0], o.size[1]))
}

/// The adapter onto lingo-core's checkers: the only place the suite calls them.
mod core_checks {
    use super::*;

    /// lingo-core's point checker.
    pub(super) fn point_holds(rel: Relation, p: Point, reference: &Aabb) -> bool {
        interim::point(rel, p, reference)
    }

    /// lingo-core's box checker (SREM).
    pub(super) fn box_holds(rel: Relation, placed: &Aabb, reference: &Aabb) -> bool {
        interim::boxed(rel, placed, reference)
    }

    /// INTERIM until lingo-core's checkers land on main (branch `relations`); replaced by
    /// calls into lingo-core, not kept.
    mod interim {
        use super::*;
        pub(super) fn point(rel: Relation, p: Point, r: &Aabb) -> bool {
            let (lo, hi) = (r.min(), r.max());
            match rel {
                Relation::Left => p.x < lo.x,
                Relation::Right => p.x > hi.x,
                Relation::Above => p.y > hi.y,
                Relation::Below => p.y < lo.y,
                Relation::AboveLeft => p.y > hi.y && p.x < lo.x,
                Relation::AboveRight => p.y > hi.y && p.x > hi.x,
                Relation::BelowLeft => p.y < lo.y && p.x < lo.x,
                Relation::BelowRight => p.y < lo.y && p.x > hi.x,
                Relation::In | Relation::Center => r.contains_strict(p),
                Relation::Close => (p - r.center()).norm() < CLOSE,
                Relation::Far => (p - r.center()).norm() > FAR,
            }
        }
        pub(super) fn boxed(rel: Relation, b: &Aabb, r: &Aabb) -> bool {
            let (lo, hi) = (r.min(), r.max());
            match rel {
                Relation::Left => b.max().x < lo.x,
                Relation::Right => b.min().x > hi.x,
                Relation::Above => b.min().y > hi.y,
                Relation::Below => b.max().y < lo.y,
                Relation::AboveLeft => b.min().y > hi.y && b.max().x < lo.x,
                Relation::AboveRight => b.min().y > hi.y && b.min().x > hi.x,
                Relation::BelowLeft => b.max().y < lo.y && b.max().x < lo.x,
                Relation::BelowRight => b.max().y < lo.y && b.min().x > hi.x,
                Relation::In | Relation::Center => r.contains_box_strict(b),
                Relation::Close => (b.center() - r.center()).norm() < CLOSE,
                Relation::Far => (b.center() - r.center()).norm() > FAR,
            }
        }
    }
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
        assert_eq!(
            relation_value(Metric::Point, Relation::Left, p, S, &r, 0.0),
            1.0
        );
        assert_eq!(
            relation_value(Metric::Box, Relation::Left, p, S, &r, 0.0),
            0.0
        );
        assert_eq!(
            relation_value(
                Metric::Box,
                Relation::Left,
                Point::new(0.45, 0.25),
                S,
                &r,
                0.0
            ),
            1.0
        );
        // A margin pushes the boundary out.
        assert_eq!(
            relation_value(
                Metric::Box,
                Relation::Left,
                Point::new(0.45, 0.25),
                S,
                &r,
                0.05
            ),
            0.0
        );
    }

    #[test]
    fn packing_is_the_footprint_fraction() {
        let c = bx(0.5, 0.25, 0.2);
        assert_eq!(
            relation_value(
                Metric::Packing,
                Relation::In,
                Point::new(0.5, 0.25),
                S,
                &c,
                0.0
            ),
            1.0
        );
        // Half the footprint sticks out over the right edge at x = 0.6.
        let v = relation_value(
            Metric::Packing,
            Relation::In,
            Point::new(0.6, 0.25),
            S,
            &c,
            0.0,
        );
        assert!((v - 0.5).abs() < 1e-4, "{v}");
        assert_eq!(
            relation_value(
                Metric::Packing,
                Relation::In,
                Point::new(0.9, 0.25),
                S,
                &c,
                0.0
            ),
            0.0
        );
    }

    #[test]
    fn paragon_directions_are_per_axis_from_the_centre() {
        let r = bx(0.5, 0.25, 0.04);
        let v = |rel, x, y| relation_value(Metric::Paragon, rel, Point::new(x, y), S, &r, 0.0);
        assert_eq!(v(Relation::Left, 0.49, 0.4), 1.0);
        assert_eq!(v(Relation::Left, 0.51, 0.25), 0.0);
        assert_eq!(v(Relation::AboveLeft, 0.4, 0.3), 1.0);
        assert_eq!(v(Relation::AboveLeft, 0.4, 0.2), 0.0);
        assert_eq!(v(Relation::Center, 0.55, 0.25), 1.0);
        assert_eq!(v(Relation::Center, 0.6, 0.25), 0.0);
    }

    #[test]
    fn close_and_far_use_centre_distance() {
        let r = bx(0.2, 0.25, 0.04);
        let v = |rel, x| relation_value(Metric::Point, rel, Point::new(x, 0.25), S, &r, 0.0);
        assert_eq!(v(Relation::Close, 0.4), 1.0);
        assert_eq!(v(Relation::Close, 0.5), 0.0);
        assert_eq!(v(Relation::Far, 0.7), 1.0);
        assert_eq!(v(Relation::Far, 0.6), 0.0);
    }
}
