//! Stated distances ("10 cm left of the plate", "10 cm from the plate"): the one rule of what
//! such a distance measures, read by the grounding pipeline (which puts its goal there) and by
//! the checker ([`distance_error`]).
//!
//! A distance is the **gap between the two footprints**, not the distance between centres:
//! - on a side ("N left of X"): along each axis of the relation's direction, the free space
//!   between the reference's edge and the moved footprint's facing edge (a diagonal states the
//!   same gap on both of its axes);
//! - as a ring ("N from X", "N away from X"): the footprints taken as discs of their mean half
//!   size (half of (width + depth) / 2), the gap between the two discs, in any direction.

use crate::geometry::{Aabb, Vector};
use crate::mathf;
use crate::relation::Predicate;

/// A side of the table as seen from the viewer (scene frame: x to the right, y away from the
/// viewer): where "the leftmost", "the second from the front" count from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Side {
    /// Smaller x.
    Left,
    /// Larger x.
    Right,
    /// Smaller y, towards the viewer.
    Front,
    /// Larger y, away from the viewer.
    Back,
}

impl Side {
    /// The side's word ("left", "front").
    pub const fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Front => "front",
            Side::Back => "back",
        }
    }

    /// How far towards this side `p` lies: the coordinate that grows towards it.
    pub fn toward(self, p: crate::geometry::Point) -> f32 {
        match self {
            Side::Left => -p.x,
            Side::Right => p.x,
            Side::Front => -p.y,
            Side::Back => p.y,
        }
    }
}

/// How far from a stated distance a placement may be and still count as placed there
/// (metres): the checkers' default, about a gripper's slack.
pub const DISTANCE_TOLERANCE: f32 = 0.02;

/// Where a gap of `metres` on the side `predicate` names puts the moved footprint's centre,
/// relative to the reference's centre: per axis of the direction, `s (metres + (r + f) / 2)`
/// with `r` the reference's and `f` the footprint's size on that axis. `None` for a predicate
/// without a direction.
pub fn side_offset(
    predicate: Predicate,
    reference: Vector,
    footprint: Vector,
    metres: f32,
) -> Option<Vector> {
    let (sx, sy) = predicate.axes()?;
    let along = |s: i8, r: f32, f: f32| f32::from(s) * (metres + (r + f) * 0.5);
    Some(Vector::new(along(sx, reference.x, footprint.x), along(sy, reference.y, footprint.y)))
}

/// The centre distance a ring gap of `metres` puts between the two footprints (each a disc of
/// its mean half size).
pub fn ring_radius(reference: Vector, footprint: Vector, metres: f32) -> f32 {
    metres + (reference.x + reference.y) * 0.25 + (footprint.x + footprint.y) * 0.25
}

/// How far the footprint `placed` is from a stated gap of `metres` to `reference` (metres,
/// the worst axis of a side; 0 when it is exactly there). `None` for a side relation without a
/// direction.
pub fn distance_error(
    predicate: Predicate,
    placed: &Aabb,
    reference: &Aabb,
    metres: f32,
    ring: bool,
) -> Option<f32> {
    let d = placed.center() - reference.center();
    if ring {
        let r = ring_radius(reference.size(), placed.size(), metres);
        return Some(libm::fabsf(mathf::sqrt(d.x * d.x + d.y * d.y) - r));
    }
    let want = side_offset(predicate, reference.size(), placed.size(), metres)?;
    let (sx, sy) = predicate.axes()?;
    let axis = |s: i8, got: f32, want: f32| if s == 0 { 0.0 } else { libm::fabsf(got - want) };
    Some(axis(sx, d.x, want.x).max(axis(sy, d.y, want.y)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point;

    fn b(x: f32, y: f32, w: f32, h: f32) -> Aabb {
        Aabb::from_center_size(Point::new(x, y), Vector::new(w, h)).unwrap()
    }

    #[test]
    fn a_side_gap_runs_edge_to_edge() {
        let plate = b(0.5, 0.25, 0.1, 0.1);
        let o = side_offset(Predicate::Left, plate.size(), Vector::new(0.04, 0.04), 0.1).unwrap();
        assert!((o.x + 0.17).abs() < 1e-6 && o.y == 0.0);
        let cup = b(0.33, 0.25, 0.04, 0.04);
        assert!(distance_error(Predicate::Left, &cup, &plate, 0.1, false).unwrap() < 1e-6);
        // 2 cm short of the stated gap.
        let near = b(0.35, 0.25, 0.04, 0.04);
        assert!(
            (distance_error(Predicate::Left, &near, &plate, 0.1, false).unwrap() - 0.02).abs()
                < 1e-6
        );
        // A diagonal states the gap on both axes; the worse one counts.
        let d = b(0.33, 0.40, 0.04, 0.04);
        assert!(
            (distance_error(Predicate::AboveLeft, &d, &plate, 0.1, false).unwrap() - 0.02).abs()
                < 1e-6
        );
        assert_eq!(distance_error(Predicate::Close, &cup, &plate, 0.1, false), None);
    }

    #[test]
    fn a_ring_gap_is_between_discs() {
        let plate = b(0.5, 0.25, 0.1, 0.1);
        let r = ring_radius(plate.size(), Vector::new(0.04, 0.04), 0.1);
        assert!((r - 0.17).abs() < 1e-6);
        let cup = b(0.5 + 0.12, 0.25 + 0.12, 0.04, 0.04);
        let err = distance_error(Predicate::Close, &cup, &plate, 0.1, true).unwrap();
        assert!((err - (0.17 - 0.12 * core::f32::consts::SQRT_2)).abs() < 1e-5);
    }
}
