//! "Between": the stretch of free space between two footprints, the one rule both the grounding
//! pipeline (which puts its goal in the middle of it) and the checker ([`check_between`]) read.
//!
//! For footprints `a` and `b` with centres `ca` and `cb`, the line of centres has the unit
//! direction `u = (cb - ca) / |cb - ca|`. Each box reaches `e = |u.x| h.x + |u.y| h.y` along
//! `u` from its centre (`h` its half size), so the gap runs from `ca + ea u` to `cb - eb u`.
//! Across the line, the narrower box reaches `w = min(|n.x| ha.x + |n.y| ha.y, ...)` with `n`
//! the normal of `u`: a point is between `a` and `b` when it lies on the gap's length and at
//! most `w` off the line.

use crate::geometry::{Aabb, Point, Vector};
use crate::mathf;

/// The gap between two footprints along their line of centres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Where the gap starts, on the first box's edge.
    pub start: Point,
    /// Where it ends, on the second box's edge.
    pub end: Point,
    /// Unit direction from the first box to the second.
    pub direction: Vector,
    /// Half the width of the narrower box across the line: how far off the line "between"
    /// reaches.
    pub half_width: f32,
}

impl Gap {
    /// The gap between `a` and `b`, or `None` when their centres coincide or the boxes leave
    /// no free length between them along the line of centres.
    pub fn between(a: &Aabb, b: &Aabb) -> Option<Gap> {
        let (ca, cb) = (a.center(), b.center());
        let d = cb - ca;
        let length = mathf::sqrt(d.x * d.x + d.y * d.y);
        if length.is_nan() || length <= 0.0 || !length.is_finite() {
            return None;
        }
        let u = Vector::new(d.x / length, d.y / length);
        let n = Vector::new(-u.y, u.x);
        let reach = |b: &Aabb, v: Vector| {
            let h = b.size();
            libm::fabsf(v.x) * h.x * 0.5 + libm::fabsf(v.y) * h.y * 0.5
        };
        let (ea, eb) = (reach(a, u), reach(b, u));
        if ea + eb >= length {
            return None;
        }
        Some(Gap {
            start: Point::new(ca.x + u.x * ea, ca.y + u.y * ea),
            end: Point::new(cb.x - u.x * eb, cb.y - u.y * eb),
            direction: u,
            half_width: reach(a, n).min(reach(b, n)),
        })
    }

    /// The gap's free length along the line of centres.
    pub fn length(&self) -> f32 {
        let d = self.end - self.start;
        mathf::sqrt(d.x * d.x + d.y * d.y)
    }

    /// The middle of the gap.
    pub fn middle(&self) -> Point {
        Point::new((self.start.x + self.end.x) * 0.5, (self.start.y + self.end.y) * 0.5)
    }

    /// Whether `p` lies on the gap: along the line between its ends, and at most
    /// [`Gap::half_width`] off it. A NaN coordinate gives false.
    pub fn contains(&self, p: Point) -> bool {
        let d = p - self.start;
        let along = d.x * self.direction.x + d.y * self.direction.y;
        let across = -d.x * self.direction.y + d.y * self.direction.x;
        along >= 0.0 && along <= self.length() && libm::fabsf(across) <= self.half_width
    }
}

/// True when the point `p` (the placed object's centre) is between the footprints `a` and `b`
/// ([`Gap::contains`]); false when they leave no gap.
pub fn check_between(p: Point, a: &Aabb, b: &Aabb) -> bool {
    Gap::between(a, b).is_some_and(|g| g.contains(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sq(x: f32, y: f32, s: f32) -> Aabb {
        Aabb::from_center_size(Point::new(x, y), Vector::new(s, s)).unwrap()
    }

    #[test]
    fn the_gap_runs_between_the_near_edges() {
        let g = Gap::between(&sq(0.2, 0.25, 0.04), &sq(0.6, 0.25, 0.08)).unwrap();
        assert!((g.start.x - 0.22).abs() < 1e-6 && (g.end.x - 0.56).abs() < 1e-6);
        assert!((g.length() - 0.34).abs() < 1e-6);
        assert!((g.middle().x - 0.39).abs() < 1e-6 && (g.middle().y - 0.25).abs() < 1e-6);
        assert!((g.half_width - 0.02).abs() < 1e-6);
        assert!(g.contains(Point::new(0.39, 0.26)));
        assert!(!g.contains(Point::new(0.39, 0.28)), "more than the narrower half width off");
        assert!(!g.contains(Point::new(0.21, 0.25)), "inside the first box");
        assert!(!g.contains(Point::new(0.7, 0.25)), "beyond the second");
        assert!(!g.contains(Point::new(f32::NAN, 0.25)));
    }

    #[test]
    fn diagonal_and_degenerate_pairs() {
        let (a, b) = (sq(0.2, 0.1, 0.04), sq(0.5, 0.4, 0.04));
        let g = Gap::between(&a, &b).unwrap();
        // Each square reaches 0.02 (|u.x| + |u.y|) = 0.0283 along the diagonal.
        assert!((g.length() - (0.3 * 2f32.sqrt() - 2.0 * 0.02 * 2f32.sqrt())).abs() < 1e-5);
        assert!(check_between(g.middle(), &a, &b));
        assert!(check_between(g.middle(), &b, &a), "the order of the two does not matter");
        assert_eq!(Gap::between(&a, &a), None, "the same centre");
        assert_eq!(Gap::between(&sq(0.2, 0.1, 0.2), &sq(0.3, 0.1, 0.2)), None, "overlapping");
        assert!(!check_between(Point::new(0.25, 0.1), &sq(0.2, 0.1, 0.2), &sq(0.3, 0.1, 0.2)));
    }
}
