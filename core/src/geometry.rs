//! Planar geometry in the scene frame: points, vectors and axis-aligned boxes (metres).

use crate::error::{Field, ValueError, finite};

/// A point on the table plane, scene frame, metres.
pub type Point = nalgebra::Point2<f32>;
/// A displacement on the table plane, metres.
pub type Vector = nalgebra::Vector2<f32>;

/// An axis-aligned box, `min <= max` on both axes, all coordinates finite.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "RawAabb", into = "RawAabb"))]
pub struct Aabb {
    min: Point,
    max: Point,
}

/// The unchecked wire shape of [`Aabb`]; deserialisation validates it.
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
struct RawAabb {
    min: [f32; 2],
    max: [f32; 2],
}

#[cfg(feature = "serde")]
impl TryFrom<RawAabb> for Aabb {
    type Error = ValueError;
    fn try_from(r: RawAabb) -> Result<Self, ValueError> {
        Aabb::new(Point::new(r.min[0], r.min[1]), Point::new(r.max[0], r.max[1]))
    }
}

#[cfg(feature = "serde")]
impl From<Aabb> for RawAabb {
    fn from(b: Aabb) -> Self {
        RawAabb { min: [b.min.x, b.min.y], max: [b.max.x, b.max.y] }
    }
}

#[cfg(feature = "defmt")]
impl defmt::Format for Aabb {
    fn format(&self, f: defmt::Formatter<'_>) {
        defmt::write!(f, "Aabb([{}, {}]..[{}, {}])", self.min.x, self.min.y, self.max.x, self.max.y)
    }
}

impl Aabb {
    /// A box from its corners; rejects NaN, infinities and `min > max` on either axis.
    pub fn new(min: Point, max: Point) -> Result<Self, ValueError> {
        for v in [min.x, min.y, max.x, max.y] {
            finite(v, Field::Extent)?;
        }
        if min.x > max.x || min.y > max.y {
            return Err(ValueError::OutOfRange(Field::Extent));
        }
        Ok(Aabb { min, max })
    }

    /// A box from its centre and full size (width, depth); rejects negative sizes.
    pub fn from_center_size(center: Point, size: Vector) -> Result<Self, ValueError> {
        finite(center.x, Field::Center)?;
        finite(center.y, Field::Center)?;
        finite(size.x, Field::Extent)?;
        finite(size.y, Field::Extent)?;
        if size.x < 0.0 || size.y < 0.0 {
            return Err(ValueError::OutOfRange(Field::Extent));
        }
        let h = size * 0.5;
        Aabb::new(center - h, center + h)
    }

    /// The lower-left corner.
    pub fn min(&self) -> Point {
        self.min
    }

    /// The upper-right corner.
    pub fn max(&self) -> Point {
        self.max
    }

    /// The centre.
    pub fn center(&self) -> Point {
        Point::new(0.5 * (self.min.x + self.max.x), 0.5 * (self.min.y + self.max.y))
    }

    /// The full size (width, depth).
    pub fn size(&self) -> Vector {
        self.max - self.min
    }

    /// Width times depth.
    pub fn area(&self) -> f32 {
        let s = self.size();
        s.x * s.y
    }

    /// True when `p` lies strictly inside (not on the boundary).
    pub fn contains_strict(&self, p: Point) -> bool {
        p.x > self.min.x && p.x < self.max.x && p.y > self.min.y && p.y < self.max.y
    }

    /// True when `p` lies inside or on the boundary.
    pub fn contains(&self, p: Point) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// True when `other` lies strictly inside this box.
    pub fn contains_box_strict(&self, other: &Aabb) -> bool {
        other.min.x > self.min.x
            && other.max.x < self.max.x
            && other.min.y > self.min.y
            && other.max.y < self.max.y
    }

    /// True when `other` lies inside this box, boundaries allowed.
    pub fn contains_box(&self, other: &Aabb) -> bool {
        other.min.x >= self.min.x
            && other.max.x <= self.max.x
            && other.min.y >= self.min.y
            && other.max.y <= self.max.y
    }

    /// True when the interiors of the two boxes intersect (touching edges do not overlap).
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.x < other.max.x
            && other.min.x < self.max.x
            && self.min.y < other.max.y
            && other.min.y < self.max.y
    }

    /// Area of the intersection of the two boxes (0 when disjoint).
    pub fn intersection_area(&self, other: &Aabb) -> f32 {
        let w = (self.max.x.min(other.max.x) - self.min.x.max(other.min.x)).max(0.0);
        let h = (self.max.y.min(other.max.y) - self.min.y.max(other.min.y)).max(0.0);
        w * h
    }

    /// The box grown by `margin` on every side (shrunk for a negative margin, never inverted).
    pub fn inflate(&self, margin: Vector) -> Aabb {
        let mut min = self.min - margin;
        let mut max = self.max + margin;
        if min.x > max.x {
            let c = 0.5 * (min.x + max.x);
            min.x = c;
            max.x = c;
        }
        if min.y > max.y {
            let c = 0.5 * (min.y + max.y);
            min.y = c;
            max.y = c;
        }
        Aabb { min, max }
    }

    /// The smallest and largest Euclidean distance from `p` to a point of this box.
    pub fn distance_range(&self, p: Point) -> (f32, f32) {
        let dx_near = (self.min.x - p.x).max(0.0).max(p.x - self.max.x);
        let dy_near = (self.min.y - p.y).max(0.0).max(p.y - self.max.y);
        let dx_far = (p.x - self.min.x).abs().max((self.max.x - p.x).abs());
        let dy_far = (p.y - self.min.y).abs().max((self.max.y - p.y).abs());
        (
            crate::mathf::sqrt(dx_near * dx_near + dy_near * dy_near),
            crate::mathf::sqrt(dx_far * dx_far + dy_far * dy_far),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_boxes() {
        assert_eq!(
            Aabb::new(Point::new(1.0, 0.0), Point::new(0.0, 1.0)),
            Err(ValueError::OutOfRange(Field::Extent))
        );
        assert_eq!(
            Aabb::from_center_size(Point::new(f32::NAN, 0.0), Vector::new(1.0, 1.0)),
            Err(ValueError::NaN(Field::Center))
        );
        assert_eq!(
            Aabb::from_center_size(Point::new(0.0, 0.0), Vector::new(-1.0, 1.0)),
            Err(ValueError::OutOfRange(Field::Extent))
        );
    }

    #[test]
    fn distance_range_of_box() {
        let b = Aabb::new(Point::new(0.0, 0.0), Point::new(1.0, 1.0)).unwrap();
        assert_eq!(b.distance_range(Point::new(0.5, 0.5)).0, 0.0);
        let (near, far) = b.distance_range(Point::new(2.0, 0.0));
        assert_eq!(near, 1.0);
        assert!((far - 5.0f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn overlap_excludes_touching() {
        let a = Aabb::new(Point::new(0.0, 0.0), Point::new(1.0, 1.0)).unwrap();
        let b = Aabb::new(Point::new(1.0, 0.0), Point::new(2.0, 1.0)).unwrap();
        assert!(!a.overlaps(&b));
        assert!(a.overlaps(&b.inflate(Vector::new(0.01, 0.0))));
        assert_eq!(a.intersection_area(&b), 0.0);
    }
}
