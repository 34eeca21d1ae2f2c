//! The goal on the grid: the dense reference argmax, the fast exact argmax, placement masks,
//! top-k distinct goals with their probability mass, and the entropy of the grid distribution.

use crate::error::{ArgmaxError, Field, ValueError, finite};
use crate::geometry::{Aabb, Point, Vector};
use crate::grid::{Cell, Grid};
use crate::mixture::Combination;
use crate::scene::MAX_OBJECTS;

/// Most goals `top_k` returns.
pub const MAX_GOALS: usize = 8;

/// Where the moved object may be put: cells whose footprint would leave the workspace or
/// overlap another object's box are masked out (the paper names missing volume reasoning as a
/// failure cause). The caller lists as obstacles every object the moved one must not touch: not
/// the moved object itself, and not a container it is to be put *in*.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlacementMask {
    footprint: Vector,
    keep_inside: bool,
    obstacles: heapless::Vec<Aabb, MAX_OBJECTS>,
}

#[cfg(feature = "defmt")]
impl defmt::Format for PlacementMask {
    fn format(&self, f: defmt::Formatter<'_>) {
        defmt::write!(
            f,
            "PlacementMask(footprint=[{}, {}], keep_inside={}, obstacles={=[?]})",
            self.footprint.x,
            self.footprint.y,
            self.keep_inside,
            self.obstacles.as_slice()
        )
    }
}

impl PlacementMask {
    /// A mask for an object of full size `footprint` (width, depth): when `keep_inside`, the
    /// whole footprint must lie inside the workspace; it must never overlap an obstacle.
    pub fn new(footprint: Vector, keep_inside: bool, obstacles: &[Aabb]) -> Result<Self, ArgmaxError> {
        finite(footprint.x, Field::Extent)?;
        finite(footprint.y, Field::Extent)?;
        if footprint.x < 0.0 || footprint.y < 0.0 {
            return Err(ValueError::OutOfRange(Field::Extent).into());
        }
        let obstacles = heapless::Vec::from_slice(obstacles)
            .map_err(|_| ArgmaxError::CapacityExceeded { capacity: MAX_OBJECTS })?;
        Ok(PlacementMask { footprint, keep_inside, obstacles })
    }

    /// The moved object's full size.
    pub fn footprint(&self) -> Vector {
        self.footprint
    }
    /// Whether the footprint must stay inside the workspace.
    pub fn keep_inside(&self) -> bool {
        self.keep_inside
    }
    /// The boxes the footprint must not overlap.
    pub fn obstacles(&self) -> &[Aabb] {
        &self.obstacles
    }

    /// True when the object centred at `p` is allowed in `workspace`.
    #[inline]
    pub fn allows(&self, workspace: &Aabb, p: Point) -> bool {
        let h = self.footprint * 0.5;
        let lo = p - h;
        let hi = p + h;
        if self.keep_inside {
            let (wmin, wmax) = (workspace.min(), workspace.max());
            if lo.x < wmin.x || lo.y < wmin.y || hi.x > wmax.x || hi.y > wmax.y {
                return false;
            }
        }
        // Open-interval overlap, the same rule as `Aabb::overlaps`.
        !self.obstacles.iter().any(|o| {
            lo.x < o.max().x && o.min().x < hi.x && lo.y < o.max().y && o.min().y < hi.y
        })
    }
}

/// A goal cell with its centre (scene frame) and the unnormalised log-density there.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Goal {
    /// The cell.
    pub cell: Cell,
    /// The cell centre, scene frame, metres.
    #[cfg_attr(feature = "defmt", defmt(Debug2Format))]
    pub point: Point,
    /// `sum_i log Z_i` at the cell centre.
    pub log_density: f32,
}

/// The dense reference: evaluates every allowed cell in index order; the first maximum wins.
pub fn argmax_dense(comb: &Combination, grid: &Grid, mask: Option<&PlacementMask>) -> Result<Goal, ArgmaxError> {
    let prepared = comb.prepare()?;
    let ws = grid.workspace();
    let mut best: Option<Goal> = None;
    let mut any_allowed = false;
    for iy in 0..grid.ny() {
        let y = grid.y_of(iy);
        for ix in 0..grid.nx() {
            let x = grid.x_of(ix);
            if let Some(m) = mask {
                if !m.allows(&ws, Point::new(x, y)) {
                    continue;
                }
            }
            any_allowed = true;
            let v = prepared.eval(x, y);
            // NaN cannot arise from validated components; -inf cells never become the goal.
            if v > f32::NEG_INFINITY && best.is_none_or(|b| v > b.log_density) {
                best = Some(Goal { cell: Cell { ix, iy }, point: Point::new(x, y), log_density: v });
            }
        }
    }
    match best {
        Some(g) => Ok(g),
        None if !any_allowed => Err(ArgmaxError::NoFeasibleCell),
        None => Err(ArgmaxError::ZeroDensity),
    }
}
