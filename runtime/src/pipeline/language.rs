//! What instructions say beyond the paper's (reference, predicate) pairs, as the pipeline reads
//! it: a stated distance ("10 cm left of the plate"), "between A and B", and a pick among
//! same-named objects ("the rightmost cup", "the cup nearest the plate"). The parser writes
//! them (lingo's rules parser, the daemon's text requests); this module is the one place that
//! says what they mean in the scene (docs/guides/runtime.md, rules 2, 4 and 9).

pub use lingo_core::Side;
use lingo_core::{
    Aabb, Gap, Mixture, Point, PolarComponent, Predicate, Thresholds, Vector, ring_radius,
    side_offset,
};

/// A distance the instruction states (metres): the gap between the moved footprint and the
/// reference's, along the relation's direction (each of a diagonal's two axes), or for a ring
/// ("10 cm from X") all around.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatedDistance {
    /// The gap, metres (more than zero).
    pub metres: f32,
    /// A ring around the reference rather than one side.
    pub ring: bool,
}

/// How one object is picked among those a phrase names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pick<'a> {
    /// The one in this relation to the object `reference` names ("the ring behind the cube").
    Relation {
        /// The relation.
        predicate: Predicate,
        /// The other object's phrase.
        reference: &'a str,
    },
    /// The `n`-th counted from `from` (1 the first).
    Order {
        /// The side counted from.
        from: Side,
        /// The position, from 1.
        n: u8,
    },
    /// The one nearest to (or farthest from) the object `reference` names.
    Nearness {
        /// The other object's phrase.
        reference: &'a str,
        /// Farthest rather than nearest.
        farthest: bool,
    },
    /// The largest (or smallest) footprint.
    Size {
        /// Larger rather than smaller.
        larger: bool,
    },
}

impl std::fmt::Display for Pick<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pick::Relation { predicate, reference } => write!(f, "{predicate} {reference:?}"),
            Pick::Order { from, n } => write!(f, "number {n} from the {}", from.name()),
            Pick::Nearness { reference, farthest: false } => write!(f, "nearest {reference:?}"),
            Pick::Nearness { reference, farthest: true } => {
                write!(f, "farthest from {reference:?}")
            }
            Pick::Size { larger: true } => f.write_str("the larger"),
            Pick::Size { larger: false } => f.write_str("the smaller"),
        }
    }
}

/// Why a pick chose nothing.
#[derive(Clone, Debug, PartialEq)]
pub enum PickError {
    /// Fewer candidates than the position asks for ("the third cup" with two cups).
    TooFew {
        /// The position asked for.
        n: u8,
        /// The candidates there are.
        count: usize,
    },
    /// No candidate is in the relation ("no ring is behind the cube").
    NoneInRelation,
    /// A comparison needs at least two candidates ("the larger ring" with one ring).
    NothingToCompare,
}

/// Keys closer than this are equal (metres, or a share of the area for sizes): what nothing
/// separates is kept together.
const TIE: f32 = 1e-3;

/// The objects `pick` chooses among `candidates` (node indices), with `boxes` the objects'
/// footprints and `others` the nodes the pick's own reference phrase names ("the plate" in
/// "nearest the plate"). One object, unless nothing separates several (equal positions,
/// distances or areas within [`TIE`], or a relation several satisfy): then all of them, and the
/// network's attention chooses among them as the paper does among identical objects.
pub fn choose(
    pick: &Pick<'_>,
    candidates: &[usize],
    boxes: &[Aabb],
    others: &[usize],
) -> Result<Vec<usize>, PickError> {
    let centre = |i: usize| boxes[i].center();
    // The candidates whose key is within TIE (relative to `scale`) of the best one's.
    let best_by = |pool: &[usize], key: &dyn Fn(usize) -> f32, scale: f32| -> Vec<usize> {
        let best = pool.iter().map(|&i| key(i)).fold(f32::INFINITY, f32::min);
        pool.iter().copied().filter(|&i| key(i) - best <= TIE * scale).collect()
    };
    match *pick {
        Pick::Order { from, n } => {
            // Counted from the side: the one farthest towards it first.
            let key = |i: usize| -from.toward(centre(i));
            let mut sorted = candidates.to_vec();
            sorted.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
            let Some(&nth) = sorted.get(usize::from(n).wrapping_sub(1)) else {
                return Err(PickError::TooFew { n, count: candidates.len() });
            };
            Ok(sorted.into_iter().filter(|&i| (key(i) - key(nth)).abs() <= TIE).collect())
        }
        Pick::Size { larger } => {
            if candidates.len() < 2 {
                return Err(PickError::NothingToCompare);
            }
            let area = |i: usize| boxes[i].size().x * boxes[i].size().y;
            let top = candidates.iter().map(|&i| area(i)).fold(0.0, f32::max);
            let key = |i: usize| if larger { -area(i) } else { area(i) };
            Ok(best_by(candidates, &key, top))
        }
        Pick::Nearness { farthest, .. } => {
            let distance = |i: usize| {
                others
                    .iter()
                    .map(|&o| {
                        let d = centre(i) - centre(o);
                        (d.x * d.x + d.y * d.y).sqrt()
                    })
                    .fold(f32::INFINITY, f32::min)
            };
            let pool: Vec<usize> =
                candidates.iter().copied().filter(|i| !others.contains(i)).collect();
            if pool.is_empty() || others.is_empty() {
                return Err(PickError::NothingToCompare);
            }
            let key = |i: usize| if farthest { -distance(i) } else { distance(i) };
            Ok(best_by(&pool, &key, 1.0))
        }
        Pick::Relation { predicate, .. } => {
            let t = Thresholds::default();
            let holds = |i: usize| {
                others.iter().any(|&o| {
                    o != i && lingo_core::check_point(predicate, centre(i), &boxes[o], &t)
                })
            };
            let kept: Vec<usize> = candidates.iter().copied().filter(|&i| holds(i)).collect();
            if kept.is_empty() { Err(PickError::NoneInRelation) } else { Ok(kept) }
        }
    }
}

/// How far `b` reaches from its centre along the unit direction `u`.
fn reach(b: Vector, u: Vector) -> f32 {
    u.x.abs() * b.x * 0.5 + u.y.abs() * b.y * 0.5
}

/// The mixture a stated distance makes of one step's: each component keeps its weight and
/// centre (its object), and is moved to the stated gap (lingo-core's [`side_offset`] and
/// [`ring_radius`], the one rule of what a distance measures), `footprint` being the moved
/// footprint: on a side, a tight angle at that offset's direction; as a ring, any angle; a
/// distance spread of 3 mm + 2 % of the distance. `size_of` gives each component's object
/// size from its centre; the components of objects it does not know are dropped.
pub fn stated(
    step: &Mixture,
    predicate: Predicate,
    distance: StatedDistance,
    footprint: Vector,
    size_of: &dyn Fn(Point) -> Option<Vector>,
) -> Result<Mixture, lingo_core::ValueError> {
    let d = distance.metres;
    let sigma = 0.003 + 0.02 * d;
    let mut out = Mixture::new();
    for c in step.components() {
        let Some(size) = size_of(c.center()) else { continue };
        let (mu_d, mu_phi, kappa) = if distance.ring {
            (ring_radius(size, footprint, d), 0.0, 0.0)
        } else {
            let Some(o) = side_offset(predicate, size, footprint, d) else { continue };
            ((o.x * o.x + o.y * o.y).sqrt(), o.y.atan2(o.x), TIGHT_KAPPA)
        };
        let moved = PolarComponent::new(c.center(), c.log_weight(), mu_d, sigma, mu_phi, kappa)?;
        // Capacity: at most the step's own number of components.
        let _ = out.push(moved);
    }
    Ok(out)
}

/// The angle concentration of a stated side or of "between": about 2 degrees of spread.
const TIGHT_KAPPA: f32 = 800.0;

/// The two mixtures "between the footprints `a` and `b`" makes of its two steps: one component
/// on each object, facing the other, both at the middle of the gap ([`Gap::middle`]), with a
/// distance spread of a sixth of the gap and a tight angle. `None` when the objects leave no gap
/// or the moved footprint (its reach along the line) does not fit in it.
pub fn between(a: &Aabb, b: &Aabb, footprint: Vector) -> Option<(Mixture, Mixture)> {
    let gap = Gap::between(a, b)?;
    if 2.0 * reach(footprint, gap.direction) > gap.length() {
        return None;
    }
    let m = gap.middle();
    let sigma = (gap.length() / 6.0).max(0.002);
    let one = |from: Point| -> Option<Mixture> {
        let d = m - from;
        let c = PolarComponent::new(
            from,
            0.0,
            (d.x * d.x + d.y * d.y).sqrt(),
            sigma,
            d.y.atan2(d.x),
            TIGHT_KAPPA,
        )
        .ok()?;
        Mixture::from_components(&[c]).ok()
    };
    Some((one(a.center())?, one(b.center())?))
}

/// Whether the place a stated distance names beside the object with `centre` and `size` lies
/// in `workspace` (a distance that leaves the table is refused): on a side, the whole footprint
/// there (to within lingo-core's `DISTANCE_TOLERANCE`: the goal could not be placed at the
/// stated gap otherwise); as a ring, some point of the ring.
pub fn within(
    workspace: &Aabb,
    centre: Point,
    size: Vector,
    predicate: Predicate,
    distance: StatedDistance,
    footprint: Vector,
) -> bool {
    if distance.ring {
        let r = ring_radius(size, footprint, distance.metres);
        let (lo, hi) = (workspace.min(), workspace.max());
        let dx = (lo.x - centre.x).max(0.0).max(centre.x - hi.x);
        let dy = (lo.y - centre.y).max(0.0).max(centre.y - hi.y);
        let far_x = (centre.x - lo.x).abs().max((hi.x - centre.x).abs());
        let far_y = (centre.y - lo.y).abs().max((hi.y - centre.y).abs());
        return (dx * dx + dy * dy).sqrt() <= r && r <= (far_x * far_x + far_y * far_y).sqrt();
    }
    match side_offset(predicate, size, footprint, distance.metres) {
        Some(o) => {
            let (lo, hi) = (workspace.min(), workspace.max());
            let (p, half) = (Point::new(centre.x + o.x, centre.y + o.y), footprint / 2.0);
            let slack = lingo_core::DISTANCE_TOLERANCE;
            p.x - half.x >= lo.x - slack
                && p.x + half.x <= hi.x + slack
                && p.y - half.y >= lo.y - slack
                && p.y + half.y <= hi.y + slack
        }
        None => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sq(x: f32, y: f32, s: f32) -> Aabb {
        Aabb::from_center_size(Point::new(x, y), Vector::new(s, s)).unwrap()
    }

    #[test]
    fn picks_choose_by_order_size_nearness_and_relation() {
        let boxes =
            [sq(0.2, 0.1, 0.04), sq(0.5, 0.3, 0.06), sq(0.8, 0.2, 0.04), sq(0.45, 0.35, 0.04)];
        let cups = [0, 1, 2];
        let o = |from, n| Pick::Order { from, n };
        assert_eq!(choose(&o(Side::Left, 1), &cups, &boxes, &[]), Ok(vec![0]));
        assert_eq!(choose(&o(Side::Right, 1), &cups, &boxes, &[]), Ok(vec![2]));
        assert_eq!(choose(&o(Side::Front, 2), &cups, &boxes, &[]), Ok(vec![2]));
        assert_eq!(choose(&o(Side::Back, 1), &cups, &boxes, &[]), Ok(vec![1]));
        assert_eq!(
            choose(&o(Side::Left, 3), &cups[..2], &boxes, &[]),
            Err(PickError::TooFew { n: 3, count: 2 })
        );
        assert_eq!(choose(&Pick::Size { larger: true }, &cups, &boxes, &[]), Ok(vec![1]));
        // Two cups of one size: nothing separates them, both are kept.
        assert_eq!(choose(&Pick::Size { larger: false }, &cups, &boxes, &[]), Ok(vec![0, 2]));
        assert_eq!(
            choose(&Pick::Size { larger: true }, &[0], &boxes, &[]),
            Err(PickError::NothingToCompare)
        );
        let near = Pick::Nearness { reference: "plate", farthest: false };
        assert_eq!(choose(&near, &cups, &boxes, &[3]), Ok(vec![1]));
        let far = Pick::Nearness { reference: "plate", farthest: true };
        assert_eq!(choose(&far, &cups, &boxes, &[3]), Ok(vec![2]));
        let left_of = Pick::Relation { predicate: Predicate::Left, reference: "plate" };
        assert_eq!(choose(&left_of, &cups, &boxes, &[3]), Ok(vec![0]));
        let behind = Pick::Relation { predicate: Predicate::Above, reference: "plate" };
        assert_eq!(choose(&behind, &cups, &boxes, &[3]), Err(PickError::NoneInRelation));
    }

    #[test]
    fn a_stated_side_puts_the_mode_at_the_gap() {
        let plate = sq(0.5, 0.25, 0.1);
        let net = PolarComponent::new(plate.center(), 0.0, 0.3, 0.1, 1.0, 2.0).unwrap();
        let step = Mixture::from_components(&[net]).unwrap();
        let dist = StatedDistance { metres: 0.1, ring: false };
        let fp = Vector::new(0.04, 0.04);
        let size = |_: Point| Some(Vector::new(0.1, 0.1));
        let m = stated(&step, Predicate::Left, dist, fp, &size).unwrap();
        let c = m.components()[0];
        // 0.1 m gap + 0.05 m half plate + 0.02 m half footprint, straight left.
        assert!((c.mu_d() - 0.17).abs() < 1e-6 && (c.mu_phi() - std::f32::consts::PI).abs() < 1e-6);
        let at = |x: f32| m.log_density(Point::new(x, 0.25));
        assert!(at(0.33) > at(0.34) && at(0.33) > at(0.32));
        let ring =
            stated(&step, Predicate::Close, StatedDistance { metres: 0.1, ring: true }, fp, &size)
                .unwrap();
        assert!(
            (ring.components()[0].mu_d() - 0.17).abs() < 1e-6
                && ring.components()[0].kappa() == 0.0
        );
        let ws = sq(0.5, 0.25, 1.0);
        assert!(within(&ws, plate.center(), Vector::new(0.1, 0.1), Predicate::Left, dist, fp));
        let far = StatedDistance { metres: 10_000.0, ring: false };
        assert!(!within(&ws, plate.center(), Vector::new(0.1, 0.1), Predicate::Left, far, fp));
    }

    #[test]
    fn between_meets_in_the_middle_of_the_gap() {
        let (a, b) = (sq(0.2, 0.25, 0.04), sq(0.6, 0.25, 0.08));
        let (ma, mb) = between(&a, &b, Vector::new(0.04, 0.04)).unwrap();
        let density = |p: Point| ma.log_density(p) + mb.log_density(p);
        let mid = Gap::between(&a, &b).unwrap().middle();
        for d in [Vector::new(0.01, 0.0), Vector::new(-0.01, 0.0), Vector::new(0.0, 0.01)] {
            assert!(density(mid) > density(mid + d));
        }
        assert_eq!(between(&a, &b, Vector::new(0.5, 0.04)), None, "the footprint does not fit");
    }
}
