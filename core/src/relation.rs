//! The canonical spatial predicates, their directions in the scene frame, and the relation
//! checkers of docs/reference/lingo-space.md §8 that decide whether a placement satisfies a predicate.
//!
//! Frame (docs/contracts/scene-file.md, "Frame"): scene-frame metres, x to the right, y away from the viewer.
//! "left" is smaller x, "right" larger x, "above" (behind) larger y, "below" (front) smaller y.
//!
//! Three checkers, one per benchmark family:
//! - [`check_point`]: the placed object's centre against the reference box (LINGO-Space);
//! - [`check_box`]: the placed object's whole footprint against the reference box (SREM);
//! - [`check_paragon`]: the offset from the reference centre, per axis (ParaGon).
//!
//! Every comparison that the tables call strict is strict: a point exactly on an edge, or at
//! exactly the threshold distance, does not satisfy it. A NaN point satisfies nothing.

use core::f32::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4, PI};
use core::fmt;

use crate::edges::centre_distance;
use crate::error::{Field, ValueError, finite};
use crate::geometry::{Aabb, Point, Vector};

/// A canonical spatial predicate. Parsers map synonyms onto these ("behind" -> `Above`,
/// "front" -> `Below`, "upper left" -> `AboveLeft`, "inside" -> `In`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Predicate {
    /// Smaller x than the reference.
    Left,
    /// Larger x than the reference.
    Right,
    /// Larger y than the reference (behind it, away from the viewer).
    Above,
    /// Smaller y than the reference (in front of it, towards the viewer).
    Below,
    /// Both [`Predicate::Above`] and [`Predicate::Left`].
    AboveLeft,
    /// Both [`Predicate::Above`] and [`Predicate::Right`].
    AboveRight,
    /// Both [`Predicate::Below`] and [`Predicate::Left`].
    BelowLeft,
    /// Both [`Predicate::Below`] and [`Predicate::Right`].
    BelowRight,
    /// Inside the reference box.
    In,
    /// At the centre of the reference.
    Center,
    /// Centre distance below the close threshold.
    Close,
    /// Centre distance above the far threshold.
    Far,
    /// Between two references: the placed centre on the stretch between their footprints
    /// ([`check_between`]). A relation with two references; the single-reference checkers
    /// never hold for it.
    Between,
}

impl Predicate {
    /// Every predicate, in declaration order.
    pub const ALL: [Predicate; 13] = [
        Predicate::Left,
        Predicate::Right,
        Predicate::Above,
        Predicate::Below,
        Predicate::AboveLeft,
        Predicate::AboveRight,
        Predicate::BelowLeft,
        Predicate::BelowRight,
        Predicate::In,
        Predicate::Center,
        Predicate::Close,
        Predicate::Far,
        Predicate::Between,
    ];

    /// The canonical lowercase name: "left", "above-left", "in", "center", "close", ...
    pub const fn name(self) -> &'static str {
        match self {
            Predicate::Left => "left",
            Predicate::Right => "right",
            Predicate::Above => "above",
            Predicate::Below => "below",
            Predicate::AboveLeft => "above-left",
            Predicate::AboveRight => "above-right",
            Predicate::BelowLeft => "below-left",
            Predicate::BelowRight => "below-right",
            Predicate::In => "in",
            Predicate::Center => "center",
            Predicate::Close => "close",
            Predicate::Far => "far",
            Predicate::Between => "between",
        }
    }

    /// The predicate with this canonical name, matched exactly; synonyms are the parser's job.
    pub fn from_name(name: &str) -> Option<Self> {
        Predicate::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The phrase the estimator's text encoder sees for this predicate: the canonical name
    /// with hyphens as spaces ("above-left" -> "above left"). lingo-export trains with it and
    /// every front end embeds it, so the runtime sees the embeddings the model was trained on.
    pub const fn phrase(self) -> &'static str {
        match self {
            Predicate::AboveLeft => "above left",
            Predicate::AboveRight => "above right",
            Predicate::BelowLeft => "below left",
            Predicate::BelowRight => "below right",
            other => other.name(),
        }
    }

    /// The stable numeric code of the predicate (IPC messages, the C ABI): its position in
    /// [`Predicate::ALL`], "left" 0 to "far" 11, "between" 12. New predicates get new codes at
    /// the end.
    pub const fn code(self) -> u32 {
        match self {
            Predicate::Left => 0,
            Predicate::Right => 1,
            Predicate::Above => 2,
            Predicate::Below => 3,
            Predicate::AboveLeft => 4,
            Predicate::AboveRight => 5,
            Predicate::BelowLeft => 6,
            Predicate::BelowRight => 7,
            Predicate::In => 8,
            Predicate::Center => 9,
            Predicate::Close => 10,
            Predicate::Far => 11,
            Predicate::Between => 12,
        }
    }

    /// The predicate with this code (`None` for a code this version does not know).
    pub fn from_code(code: u32) -> Option<Self> {
        Predicate::ALL.into_iter().find(|p| p.code() == code)
    }

    /// True when the placed object goes in or on its reference, so that it may overlap the
    /// reference's box ("in", "center"); every other relation keeps it clear of the reference.
    pub const fn enters_reference(self) -> bool {
        matches!(self, Predicate::In | Predicate::Center)
    }

    /// The signs `(sx, sy)` in {-1, 0, 1} of a directional predicate; `None` for the others.
    pub(crate) const fn axes(self) -> Option<(i8, i8)> {
        match self {
            Predicate::Left => Some((-1, 0)),
            Predicate::Right => Some((1, 0)),
            Predicate::Above => Some((0, 1)),
            Predicate::Below => Some((0, -1)),
            Predicate::AboveLeft => Some((-1, 1)),
            Predicate::AboveRight => Some((1, 1)),
            Predicate::BelowLeft => Some((-1, -1)),
            Predicate::BelowRight => Some((1, -1)),
            Predicate::In
            | Predicate::Center
            | Predicate::Close
            | Predicate::Far
            | Predicate::Between => None,
        }
    }

    /// True for the eight directional predicates (left ... below-right).
    pub const fn is_directional(self) -> bool {
        self.axes().is_some()
    }

    /// The unit direction in the scene frame: left = (-1, 0), above = (0, 1),
    /// above-left = (-1, 1) / sqrt 2, ...; `None` for in, center, close and far.
    pub fn direction(self) -> Option<Vector> {
        let (sx, sy) = self.axes()?;
        let scale = if sx != 0 && sy != 0 { FRAC_1_SQRT_2 } else { 1.0 };
        Some(Vector::new(f32::from(sx) * scale, f32::from(sy) * scale))
    }

    /// The angle of [`Predicate::direction`] from the +x axis, radians in (-pi, pi]:
    /// right = 0, above = pi/2, left = pi, below = -pi/2, above-left = 3 pi/4, ...
    pub fn angle(self) -> Option<f32> {
        let a = match self.axes()? {
            (1, 0) => 0.0,
            (1, 1) => FRAC_PI_4,
            (0, 1) => FRAC_PI_2,
            (-1, 1) => 3.0 * FRAC_PI_4,
            (-1, 0) => PI,
            (-1, -1) => -3.0 * FRAC_PI_4,
            (0, -1) => -FRAC_PI_2,
            // (1, -1), below-right: the only pair `axes` can still return.
            _ => -FRAC_PI_4,
        };
        Some(a)
    }
}

impl fmt::Display for Predicate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The distance thresholds of the checkers (metres), each finite and non-negative.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "RawThresholds", into = "RawThresholds"))]
pub struct Thresholds {
    close: f32,
    far: f32,
    center_radius: f32,
}

/// The unchecked wire shape of [`Thresholds`]; deserialisation validates it.
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
struct RawThresholds {
    close: f32,
    far: f32,
    center_radius: f32,
}

#[cfg(feature = "serde")]
impl TryFrom<RawThresholds> for Thresholds {
    type Error = ValueError;
    fn try_from(r: RawThresholds) -> Result<Self, ValueError> {
        Thresholds::new(r.close, r.far, r.center_radius)
    }
}

#[cfg(feature = "serde")]
impl From<Thresholds> for RawThresholds {
    fn from(t: Thresholds) -> Self {
        RawThresholds { close: t.close, far: t.far, center_radius: t.center_radius }
    }
}

impl Default for Thresholds {
    /// The reference values: close 0.234375 m (150 px), far 0.46875 m (300 px), ParaGon's
    /// center radius 0.0625 m (40 px), at 1.5625 mm per pixel.
    fn default() -> Self {
        Thresholds { close: 0.234375, far: 0.46875, center_radius: 0.0625 }
    }
}

impl Thresholds {
    /// Thresholds from their values; each must be finite and non-negative.
    pub fn new(close: f32, far: f32, center_radius: f32) -> Result<Self, ValueError> {
        for v in [close, far, center_radius] {
            if finite(v, Field::Distance)? < 0.0 {
                return Err(ValueError::OutOfRange(Field::Distance));
            }
        }
        Ok(Thresholds { close, far, center_radius })
    }

    /// "close" holds when the centre distance is below this.
    pub fn close(&self) -> f32 {
        self.close
    }

    /// "far" holds when the centre distance is above this.
    pub fn far(&self) -> f32 {
        self.far
    }

    /// ParaGon's "center" holds when the offset from the reference centre is at most this.
    pub fn center_radius(&self) -> f32 {
        self.center_radius
    }
}

/// True when the point `p` (the placed object's centre) satisfies `pred` relative to the
/// `reference` box: left/right when `p.x < x_min` / `p.x > x_max`, above/below when
/// `p.y > y_max` / `p.y < y_min`, a diagonal when both of its parts hold, in and center when
/// `p` is strictly inside the box, close when the distance from `p` to the box centre is below
/// `t.close()`, far when it is above `t.far()`. A NaN coordinate gives false.
pub fn check_point(pred: Predicate, p: Point, reference: &Aabb, t: &Thresholds) -> bool {
    if p.x.is_nan() || p.y.is_nan() {
        return false;
    }
    match pred.axes() {
        Some((sx, sy)) => {
            let (lo, hi) = (reference.min(), reference.max());
            let x_ok = match sx {
                -1 => p.x < lo.x,
                1 => p.x > hi.x,
                _ => true,
            };
            let y_ok = match sy {
                -1 => p.y < lo.y,
                1 => p.y > hi.y,
                _ => true,
            };
            x_ok && y_ok
        }
        None => check_non_directional(pred, p, reference, t),
    }
}

/// The rules shared by every checker for in, center (except ParaGon's), close and far.
fn check_non_directional(pred: Predicate, p: Point, reference: &Aabb, t: &Thresholds) -> bool {
    let distance = || {
        let c = reference.center();
        let d = p - c;
        crate::mathf::sqrt(d.x * d.x + d.y * d.y)
    };
    match pred {
        Predicate::Close => distance() < t.close,
        Predicate::Far => distance() > t.far,
        // Two references: `check_between`.
        Predicate::Between => false,
        // In, Center, and (never reached) the directional predicates.
        _ => reference.contains_strict(p),
    }
}

/// True when the `placed` footprint satisfies `pred` relative to the `reference` box, SREM's
/// rule: the whole placed box must lie beyond the reference edge, so `left` needs
/// `placed.x_max < ref.x_min`, `right` needs `placed.x_min > ref.x_max`, `above` needs
/// `placed.y_min > ref.y_max`, `below` needs `placed.y_max < ref.y_min`, and a diagonal both of
/// its parts (all strict, so touching boxes fail).
///
/// `in` holds when the placed box lies inside the reference box with shared boundaries allowed:
/// an object resting flush against a container wall is in it. Any point strictly inside such a
/// placed box is then strictly inside the reference, so this implies [`check_point`]'s `in` for
/// the placed centre of a box with positive area. `center` holds when the placed centre is
/// strictly inside the reference box; close and far compare the centre distance.
pub fn check_box(pred: Predicate, placed: &Aabb, reference: &Aabb, t: &Thresholds) -> bool {
    match pred.axes() {
        Some((sx, sy)) => {
            let (lo, hi) = (reference.min(), reference.max());
            let x_ok = match sx {
                -1 => placed.max().x < lo.x,
                1 => placed.min().x > hi.x,
                _ => true,
            };
            let y_ok = match sy {
                -1 => placed.max().y < lo.y,
                1 => placed.min().y > hi.y,
                _ => true,
            };
            x_ok && y_ok
        }
        None => match pred {
            Predicate::In => reference.contains_box(placed),
            Predicate::Close => centre_distance(placed, reference) < t.close,
            Predicate::Far => centre_distance(placed, reference) > t.far,
            Predicate::Between => false,
            _ => reference.contains_strict(placed.center()),
        },
    }
}

/// True when the point `p` satisfies `pred` relative to the `reference` box by ParaGon's rule:
/// with `d = p - centre(reference)`, a direction holds when, on each axis where its direction
/// vector is non-zero, `d` points the same way or is zero on that axis (`d_x <= 0` for left,
/// `d_y >= 0` and `d_x <= 0` for above-left, ...); `center` holds when `|d| <= t.center_radius()`.
/// ParaGon has no in, close or far; those follow [`check_point`]. A NaN coordinate gives false.
pub fn check_paragon(pred: Predicate, p: Point, reference: &Aabb, t: &Thresholds) -> bool {
    if p.x.is_nan() || p.y.is_nan() {
        return false;
    }
    let d = p - reference.center();
    match pred.axes() {
        Some((sx, sy)) => {
            let on_side = |sign: i8, v: f32| match sign {
                -1 => v <= 0.0,
                1 => v >= 0.0,
                _ => true,
            };
            on_side(sx, d.x) && on_side(sy, d.y)
        }
        None if pred == Predicate::Center => {
            crate::mathf::sqrt(d.x * d.x + d.y * d.y) <= t.center_radius
        }
        None => check_non_directional(pred, p, reference, t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Predicate::*;
    use proptest::prelude::*;

    #[test]
    fn phrases_codes_and_entering() {
        assert_eq!(Predicate::AboveLeft.phrase(), "above left");
        assert_eq!(Predicate::Close.phrase(), "close");
        for (i, p) in Predicate::ALL.into_iter().enumerate() {
            assert_eq!(p.code() as usize, i);
            assert_eq!(Predicate::from_code(p.code()), Some(p));
            // The phrase is the name with hyphens as spaces.
            assert!(p.phrase().bytes().eq(p.name().bytes().map(|b| if b == b'-' {
                b' '
            } else {
                b
            })));
        }
        assert_eq!(Predicate::from_code(12), Some(Predicate::Between));
        assert_eq!(Predicate::from_code(13), None);
        let entering: heapless::Vec<Predicate, 13> =
            Predicate::ALL.into_iter().filter(|p| p.enters_reference()).collect();
        assert_eq!(entering.as_slice(), &[Predicate::In, Predicate::Center]);
    }

    /// The reference box of most tests: x in [0.4, 0.6], y in [0.2, 0.3], centre (0.5, 0.25).
    fn reference() -> Aabb {
        Aabb::new(Point::new(0.4, 0.2), Point::new(0.6, 0.3)).unwrap()
    }

    fn pt(x: f32, y: f32) -> Point {
        Point::new(x, y)
    }

    fn bx(x0: f32, y0: f32, x1: f32, y1: f32) -> Aabb {
        Aabb::new(Point::new(x0, y0), Point::new(x1, y1)).unwrap()
    }

    /// The predicates `check_point` accepts for `p` against [`reference`], in `ALL` order.
    fn point_holds(p: Point) -> heapless::Vec<Predicate, 13> {
        let t = Thresholds::default();
        Predicate::ALL.into_iter().filter(|&q| check_point(q, p, &reference(), &t)).collect()
    }

    #[test]
    fn names_are_canonical_and_round_trip() {
        let names: heapless::Vec<&str, 13> = Predicate::ALL.iter().map(|p| p.name()).collect();
        assert_eq!(
            names.as_slice(),
            &[
                "left",
                "right",
                "above",
                "below",
                "above-left",
                "above-right",
                "below-left",
                "below-right",
                "in",
                "center",
                "close",
                "far",
                "between"
            ]
        );
        for p in Predicate::ALL {
            assert_eq!(Predicate::from_name(p.name()), Some(p));
        }
        for synonym in ["behind", "front", "upper left", "inside", "Left", " left", "near", ""] {
            assert_eq!(Predicate::from_name(synonym), None, "{synonym}");
        }
    }

    #[test]
    fn directions_are_unit_vectors_at_their_angles() {
        let s = FRAC_1_SQRT_2;
        let expected = [
            (Left, -1.0, 0.0, PI),
            (Right, 1.0, 0.0, 0.0),
            (Above, 0.0, 1.0, FRAC_PI_2),
            (Below, 0.0, -1.0, -FRAC_PI_2),
            (AboveLeft, -s, s, 3.0 * FRAC_PI_4),
            (AboveRight, s, s, FRAC_PI_4),
            (BelowLeft, -s, -s, -3.0 * FRAC_PI_4),
            (BelowRight, s, -s, -FRAC_PI_4),
        ];
        for (p, x, y, a) in expected {
            assert!(p.is_directional());
            assert_eq!(p.direction(), Some(Vector::new(x, y)), "{p}");
            assert_eq!(p.angle(), Some(a), "{p}");
            let v = p.direction().unwrap();
            assert!((v.norm() - 1.0).abs() < 1e-6);
            assert!((libm::atan2f(v.y, v.x) - a).abs() < 1e-6, "{p}");
        }
        for p in [In, Center, Close, Far] {
            assert!(!p.is_directional());
            assert_eq!(p.direction(), None);
            assert_eq!(p.angle(), None);
        }
    }

    #[test]
    fn thresholds_validate() {
        let t = Thresholds::default();
        assert_eq!((t.close(), t.far(), t.center_radius()), (0.234375, 0.46875, 0.0625));
        assert_eq!(Thresholds::new(0.1, 0.2, 0.0).unwrap().far(), 0.2);
        assert_eq!(Thresholds::new(f32::NAN, 0.2, 0.1), Err(ValueError::NaN(Field::Distance)));
        assert_eq!(
            Thresholds::new(0.1, f32::INFINITY, 0.1),
            Err(ValueError::Infinite(Field::Distance))
        );
        assert_eq!(Thresholds::new(0.1, 0.2, -0.01), Err(ValueError::OutOfRange(Field::Distance)));
    }

    #[test]
    fn point_checker_directions_and_diagonals() {
        assert_eq!(point_holds(pt(0.3, 0.25)).as_slice(), &[Left, Close]);
        assert_eq!(point_holds(pt(0.7, 0.25)).as_slice(), &[Right, Close]);
        assert_eq!(point_holds(pt(0.5, 0.35)).as_slice(), &[Above, Close]);
        assert_eq!(point_holds(pt(0.5, 0.15)).as_slice(), &[Below, Close]);
        assert_eq!(point_holds(pt(0.35, 0.35)).as_slice(), &[Left, Above, AboveLeft, Close]);
        assert_eq!(point_holds(pt(0.65, 0.35)).as_slice(), &[Right, Above, AboveRight, Close]);
        assert_eq!(point_holds(pt(0.35, 0.15)).as_slice(), &[Left, Below, BelowLeft, Close]);
        assert_eq!(point_holds(pt(0.65, 0.15)).as_slice(), &[Right, Below, BelowRight, Close]);
        // 0.25 m from the centre: between the close and far thresholds.
        assert_eq!(point_holds(pt(0.3, 0.4)).as_slice(), &[Left, Above, AboveLeft]);
        assert_eq!(point_holds(pt(0.5, 0.25)).as_slice(), &[In, Center, Close]);
        assert_eq!(point_holds(pt(0.0, 0.25)).as_slice(), &[Left, Far]);
        assert_eq!(point_holds(pt(0.99, 0.0)).as_slice(), &[Right, Below, BelowRight, Far]);
    }

    #[test]
    fn point_exactly_on_an_edge_satisfies_no_strict_predicate() {
        let t = Thresholds::default();
        let r = reference();
        for (p, pred) in [
            (pt(0.4, 0.25), Left),
            (pt(0.6, 0.25), Right),
            (pt(0.5, 0.3), Above),
            (pt(0.5, 0.2), Below),
            (pt(0.4, 0.3), AboveLeft),
            (pt(0.3, 0.3), AboveLeft),
            (pt(0.4, 0.4), AboveLeft),
            (pt(0.6, 0.2), BelowRight),
        ] {
            assert!(!check_point(pred, p, &r, &t), "{pred} at {p:?}");
        }
        for p in [pt(0.4, 0.25), pt(0.6, 0.25), pt(0.5, 0.2), pt(0.5, 0.3), pt(0.4, 0.2)] {
            assert!(!check_point(In, p, &r, &t), "{p:?}");
            assert!(!check_point(Center, p, &r, &t), "{p:?}");
        }
        // The next float beyond the edge does satisfy it.
        let past = f32::from_bits(0.4f32.to_bits() - 1);
        assert!(check_point(Left, pt(past, 0.25), &r, &t));
    }

    #[test]
    fn close_and_far_are_strict_at_their_thresholds() {
        // A reference with a dyadic centre (0, 0) so the distances below are exact.
        let r = bx(-0.015625, -0.015625, 0.015625, 0.015625);
        let t = Thresholds::default();
        assert!(!check_point(Close, pt(0.234375, 0.0), &r, &t));
        assert!(check_point(Close, pt(0.234, 0.0), &r, &t));
        assert!(!check_point(Far, pt(0.0, -0.46875), &r, &t));
        assert!(check_point(Far, pt(0.0, -0.47), &r, &t));
        // Between the two thresholds neither holds.
        assert!(
            !check_point(Close, pt(0.3, 0.0), &r, &t) && !check_point(Far, pt(0.3, 0.0), &r, &t)
        );
        // A zero close threshold accepts nothing, a zero far threshold everything but the centre.
        let z = Thresholds::new(0.0, 0.0, 0.0).unwrap();
        assert!(!check_point(Close, pt(0.0, 0.0), &r, &z));
        assert!(!check_point(Far, pt(0.0, 0.0), &r, &z));
        assert!(check_point(Far, pt(1e-6, 0.0), &r, &z));
    }

    #[test]
    fn nan_points_satisfy_nothing() {
        let t = Thresholds::default();
        for p in [pt(f32::NAN, 0.25), pt(0.5, f32::NAN), pt(f32::NAN, f32::NAN), pt(f32::NAN, 0.9)]
        {
            for pred in Predicate::ALL {
                assert!(!check_point(pred, p, &reference(), &t), "{pred} at {p:?}");
                assert!(!check_paragon(pred, p, &reference(), &t), "{pred} at {p:?}");
            }
        }
    }

    #[test]
    fn box_checker_needs_the_whole_footprint_beyond_the_edge() {
        let t = Thresholds::default();
        let r = reference();
        // Centre left of the reference but the footprint overlaps its left edge.
        let straddling = bx(0.35, 0.24, 0.41, 0.26);
        assert!(check_point(Left, straddling.center(), &r, &t));
        assert!(!check_box(Left, &straddling, &r, &t));
        // Touching the edge is not enough; a gap is.
        assert!(!check_box(Left, &bx(0.3, 0.24, 0.4, 0.26), &r, &t));
        assert!(check_box(Left, &bx(0.3, 0.24, 0.39, 0.26), &r, &t));
        assert!(!check_box(Right, &bx(0.6, 0.24, 0.7, 0.26), &r, &t));
        assert!(check_box(Right, &bx(0.61, 0.24, 0.7, 0.26), &r, &t));
        assert!(!check_box(Above, &bx(0.45, 0.3, 0.55, 0.4), &r, &t));
        assert!(check_box(Above, &bx(0.45, 0.31, 0.55, 0.4), &r, &t));
        assert!(!check_box(Below, &bx(0.45, 0.1, 0.55, 0.2), &r, &t));
        assert!(check_box(Below, &bx(0.45, 0.1, 0.55, 0.19), &r, &t));
        // Diagonals need both parts.
        let up_left = bx(0.3, 0.31, 0.39, 0.35);
        assert!(check_box(AboveLeft, &up_left, &r, &t));
        assert!(
            !check_box(AboveRight, &up_left, &r, &t) && !check_box(BelowLeft, &up_left, &r, &t)
        );
        assert!(!check_box(AboveLeft, &bx(0.3, 0.25, 0.39, 0.35), &r, &t));
        assert!(check_box(BelowRight, &bx(0.61, 0.1, 0.7, 0.19), &r, &t));
        assert!(!check_box(BelowRight, &bx(0.61, 0.1, 0.7, 0.2), &r, &t));
    }

    #[test]
    fn box_checker_in_center_close_far() {
        let t = Thresholds::default();
        let r = reference();
        assert!(check_box(In, &bx(0.45, 0.22, 0.55, 0.28), &r, &t));
        // Flush against the wall, or the whole reference box itself, still counts as in.
        assert!(check_box(In, &bx(0.4, 0.2, 0.45, 0.25), &r, &t));
        assert!(check_box(In, &r, &r, &t));
        assert!(!check_box(In, &bx(0.39, 0.22, 0.45, 0.28), &r, &t));
        // Center only looks at the placed centre, which must be strictly inside.
        let wide = bx(0.3, 0.2, 0.7, 0.3);
        assert!(check_box(Center, &wide, &r, &t) && !check_box(In, &wide, &r, &t));
        // A zero-width box on the left edge has its centre on the edge, so it is not at the centre.
        assert!(!check_box(Center, &bx(0.4, 0.2, 0.4, 0.3), &r, &t));
        // Close and far compare centres.
        assert!(check_box(Close, &bx(0.6, 0.2, 0.8, 0.3), &r, &t));
        assert!(!check_box(Far, &bx(0.6, 0.2, 0.8, 0.3), &r, &t));
        assert!(check_box(Far, &bx(0.95, 0.0, 1.0, 0.05), &r, &t));
    }

    #[test]
    fn paragon_checker_is_per_axis_around_the_centre() {
        let t = Thresholds::default();
        let r = reference();
        // Left of the centre but inside the box: ParaGon's left holds, the box-edge rule's does not.
        assert!(check_paragon(Left, pt(0.45, 0.25), &r, &t));
        assert!(!check_point(Left, pt(0.45, 0.25), &r, &t));
        assert!(!check_paragon(Right, pt(0.45, 0.25), &r, &t));
        // Off-axis offsets do not matter for a pure direction.
        assert!(check_paragon(Left, pt(0.45, 0.9), &r, &t));
        assert!(check_paragon(AboveLeft, pt(0.45, 0.26), &r, &t));
        assert!(!check_paragon(AboveLeft, pt(0.45, 0.24), &r, &t));
        assert!(check_paragon(BelowRight, pt(0.55, 0.24), &r, &t));
        // Zero offset on an axis counts (>= 0), so the centre itself satisfies every direction.
        for pred in Predicate::ALL.into_iter().filter(|p| p.is_directional()) {
            assert!(check_paragon(pred, pt(0.5, 0.25), &r, &t), "{pred}");
        }
        // Center: within 0.0625 m of the centre, boundary included.
        assert!(check_paragon(Center, pt(0.5625, 0.25), &r, &t));
        assert!(!check_paragon(Center, pt(0.5625, 0.26), &r, &t));
        // In, close and far follow the point checker.
        for p in [pt(0.5, 0.25), pt(0.59, 0.29), pt(0.9, 0.1), pt(0.1, 0.45)] {
            for pred in [In, Close, Far] {
                assert_eq!(
                    check_paragon(pred, p, &r, &t),
                    check_point(pred, p, &r, &t),
                    "{pred} {p:?}"
                );
            }
        }
    }

    /// A uniform f32 in [lo, hi] drawn through an integer: proptest 1.12's own f32 range sampler
    /// trips a debug assertion of its own on some seeds (float_samplers.rs).
    fn fr(lo: f32, hi: f32) -> impl Strategy<Value = f32> + Clone {
        (0u32..(1 << 24)).prop_map(move |i| lo + (hi - lo) * (i as f32 / 16_777_216.0))
    }

    /// A box from a centre in the workspace and a size up to 0.3 m (zero allowed).
    fn arb_box() -> impl Strategy<Value = Aabb> {
        (fr(0.0, 1.0), fr(0.0, 0.5), fr(0.0, 0.3), fr(0.0, 0.3)).prop_map(|(x, y, w, h)| {
            Aabb::from_center_size(Point::new(x, y), Vector::new(w, h)).unwrap()
        })
    }

    proptest! {
        #[test]
        fn box_checker_implies_point_checker_inside_the_placed_box(
            placed in arb_box(),
            reference in arb_box(),
            fx in fr(0.0, 1.0),
            fy in fr(0.0, 1.0),
        ) {
            let t = Thresholds::default();
            let (lo, hi) = (placed.min(), placed.max());
            let p = Point::new(
                (lo.x + fx * (hi.x - lo.x)).clamp(lo.x, hi.x),
                (lo.y + fy * (hi.y - lo.y)).clamp(lo.y, hi.y),
            );
            prop_assert!(placed.contains(p));
            for pred in Predicate::ALL.into_iter().filter(|q| q.is_directional()) {
                if check_box(pred, &placed, &reference, &t) {
                    prop_assert!(check_point(pred, p, &reference, &t), "{} {:?}", pred, p);
                }
            }
            if placed.contains_strict(p) && check_box(In, &placed, &reference, &t) {
                prop_assert!(check_point(In, p, &reference, &t));
            }
        }

        #[test]
        fn a_zero_size_box_checks_like_its_point(
            x in fr(-0.2, 1.2),
            y in fr(-0.2, 0.7),
            reference in arb_box(),
        ) {
            let t = Thresholds::default();
            let p = Point::new(x, y);
            let placed = Aabb::new(p, p).unwrap();
            // Every predicate but in, whose box form allows shared boundaries.
            for pred in Predicate::ALL.into_iter().filter(|&q| q != In) {
                prop_assert_eq!(
                    check_box(pred, &placed, &reference, &t),
                    check_point(pred, p, &reference, &t),
                    "{}", pred
                );
            }
        }
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_round_trip_and_validation() {
        for p in Predicate::ALL {
            let bytes = postcard::to_allocvec(&p).unwrap();
            assert_eq!(postcard::from_bytes::<Predicate>(&bytes).unwrap(), p);
        }
        let t = Thresholds::new(0.1, 0.3, 0.05).unwrap();
        let bytes = postcard::to_allocvec(&t).unwrap();
        assert_eq!(postcard::from_bytes::<Thresholds>(&bytes).unwrap(), t);
        let bad =
            postcard::to_allocvec(&RawThresholds { close: -1.0, far: 0.3, center_radius: 0.05 })
                .unwrap();
        assert!(postcard::from_bytes::<Thresholds>(&bad).is_err());
    }
}
