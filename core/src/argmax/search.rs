//! The branch-and-bound search over blocks of cells behind the fast `argmax` and `top_k`, and
//! the block walk that lets the normaliser passes skip blocks whose mass is exactly zero.
//!
//! Blocks are rectangles of cells. A block is split in two along its longer side until it has
//! at most [`LEAF_CELLS`] cells, then scanned cell by cell with `Prepared::eval`, the function
//! of the dense path, so every value that can become the goal is bit-identical to the dense
//! one. The search is depth first with a fixed stack; of two children the one with the higher
//! bound is explored first, so a good incumbent is found early and most blocks are pruned.
//!
//! Exactness of the tie rule: a block is pruned only when its bound is below the best value,
//! or equal to it with the block's smallest row-major index above the best cell's index; a
//! scanned cell replaces the incumbent when it is larger, or equal with a smaller index. So the
//! result is the largest value with the smallest index among its equals, as in the dense scan.

use super::{Goal, PlacementMask};
use crate::active::{self, Active};
use crate::bound::{Rect, Tails, block_bound, block_bound_with, eval_group, eval_unless_below_in};
use crate::geometry::{Aabb, Point};
use crate::grid::{Cell, Grid};
use crate::lanes::{LANES, Lanes};
use crate::mixture::Prepared;
use crate::mixture::{MAX_COMPONENTS, MAX_STEPS};

/// Blocks of at most this many cells are scanned cell by cell: a block bound costs about as
/// much as a few cell evaluations, so smaller leaves would spend more on bounds than they save.
const LEAF_CELLS: u32 = 32;

/// Blocks of at most this many cells are walked cell by cell by [`for_each_live_cell`] when
/// it is not told otherwise.
pub(crate) const WALK_LEAF_CELLS: u32 = LEAF_CELLS * 4;

/// Capacity of the depth-first stack. Each split halves the longer side of a block, so at most
/// 16 + 16 splits lead from the whole grid (sides below 2^16) to one cell, and each level
/// leaves at most one sibling on the stack.
const STACK: usize = 40;

/// Columns `ix0..ix1` and rows `iy0..iy1` (half-open, never empty).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Block {
    ix0: u16,
    ix1: u16,
    iy0: u16,
    iy1: u16,
}

impl Block {
    pub(crate) fn whole(grid: &Grid) -> Self {
        Block { ix0: 0, ix1: grid.nx(), iy0: 0, iy1: grid.ny() }
    }

    pub(crate) fn cells(&self) -> u32 {
        (self.ix1 - self.ix0) as u32 * (self.iy1 - self.iy0) as u32
    }

    /// The row-major index of the block's first cell, the smallest of its cells.
    fn min_index(&self, nx: u32) -> u32 {
        self.iy0 as u32 * nx + self.ix0 as u32
    }

    /// The rectangle of the block's cell centres. `Grid::x_of` is monotone in the column (a
    /// sum and a product of non-negative terms, each rounded monotonically), so every centre
    /// of the block lies in it.
    fn rect(&self, grid: &Grid) -> Rect {
        Rect {
            x0: grid.x_of(self.ix0),
            x1: grid.x_of(self.ix1 - 1),
            y0: grid.y_of(self.iy0),
            y1: grid.y_of(self.iy1 - 1),
        }
    }

    /// The two halves of the longer side (in cells); the first holds the smaller indices.
    pub(crate) fn split(&self) -> (Block, Block) {
        if self.ix1 - self.ix0 >= self.iy1 - self.iy0 {
            let mid = self.ix0 + (self.ix1 - self.ix0) / 2;
            (Block { ix1: mid, ..*self }, Block { ix0: mid, ..*self })
        } else {
            let mid = self.iy0 + (self.iy1 - self.iy0) / 2;
            (Block { iy1: mid, ..*self }, Block { iy0: mid, ..*self })
        }
    }
}

/// Which cells of a block pass a test: none, some (check each cell), or all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cover {
    None,
    Some,
    All,
}

/// How `mask` treats the cells whose centres lie in `r`. Exact, not just conservative, for
/// `None` and `All`: `PlacementMask::allows` compares `p -/+ footprint / 2` with the
/// workspace and the obstacles, and f32 subtraction and addition are monotone, so each of its
/// comparisons is decided for the whole rectangle by one of the rectangle's extreme
/// coordinates. `Some` may be returned for a block that is in fact fully masked by a union of
/// obstacles; its cells are then checked one by one.
fn mask_cover(mask: Option<&PlacementMask>, ws: &Aabb, r: &Rect) -> Cover {
    let Some(m) = mask else { return Cover::All };
    let h = m.footprint() * 0.5;
    let (wmin, wmax) = (ws.min(), ws.max());
    if m.keep_inside()
        && (r.x1 - h.x < wmin.x
            || r.y1 - h.y < wmin.y
            || r.x0 + h.x > wmax.x
            || r.y0 + h.y > wmax.y)
    {
        return Cover::None;
    }
    let mut all = !m.keep_inside()
        || (r.x0 - h.x >= wmin.x
            && r.y0 - h.y >= wmin.y
            && r.x1 + h.x <= wmax.x
            && r.y1 + h.y <= wmax.y);
    for o in m.obstacles() {
        let (omin, omax) = (o.min(), o.max());
        // Every footprint of the block overlaps this obstacle.
        if r.x1 - h.x < omax.x && omin.x < r.x0 + h.x && r.y1 - h.y < omax.y && omin.y < r.y0 + h.y
        {
            return Cover::None;
        }
        // Some footprint of the block may overlap it.
        if r.x0 - h.x < omax.x && omin.x < r.x1 + h.x && r.y0 - h.y < omax.y && omin.y < r.y1 + h.y
        {
            all = false;
        }
    }
    if all { Cover::All } else { Cover::Some }
}

/// Which cells with centres in `r` are outside every exclusion disc (`top_k`'s rule: a cell
/// is excluded when `(g.point - p).norm_squared() < sep2` for some earlier goal g). The
/// computed squared distance is monotone in |dx| and |dy|, which are monotone in the cell's
/// coordinates, so its maximum over the rectangle is at a corner (then `None`, every cell
/// excluded, is exact) and the clamped nearest point bounds it from below.
fn disc_cover(goals: &[Goal], sep2: f32, r: &Rect) -> Cover {
    let mut cover = Cover::All;
    for g in goals {
        let c = g.point;
        let far_x = if (c.x - r.x0).abs() >= (c.x - r.x1).abs() { r.x0 } else { r.x1 };
        let far_y = if (c.y - r.y0).abs() >= (c.y - r.y1).abs() { r.y0 } else { r.y1 };
        if (c - Point::new(far_x, far_y)).norm_squared() < sep2 {
            return Cover::None;
        }
        // Clamped by comparisons: `f32::clamp` may panic (min > max or NaN), and its message
        // formats floats, which would bring all of core's float formatting into a firmware.
        let clamp = |v: f32, lo: f32, hi: f32| {
            if v < lo {
                lo
            } else if v > hi {
                hi
            } else {
                v
            }
        };
        let near = Point::new(clamp(c.x, r.x0, r.x1), clamp(c.y, r.y0, r.y1));
        if (c - near).norm_squared() < sep2 {
            cover = Cover::Some;
        }
    }
    cover
}

/// A block waiting on the stack, with what is known of its cells.
#[derive(Clone, Copy, Debug)]
struct Node {
    block: Block,
    bound: f32,
    /// The bounds of the steps still to come, for stopping a cell's evaluation early.
    tails: Tails,
    mask: Cover,
    discs: Cover,
}

/// The incumbent: the best cell so far and its row-major index.
struct Best {
    value: f32,
    index: u32,
    goal: Option<Goal>,
}

impl Best {
    /// Takes cell `(ix, iy)` at `p` with value `v` when it beats the incumbent: larger, or equal
    /// with a smaller row-major index.
    #[inline(always)]
    fn offer(&mut self, v: f32, ix: u16, iy: u16, p: Point, nx: u32) {
        let index = iy as u32 * nx + ix as u32;
        if v > f32::NEG_INFINITY && (v > self.value || (v == self.value && index < self.index)) {
            self.value = v;
            self.index = index;
            self.goal = Some(Goal { cell: Cell { ix, iy }, point: p, log_density: v });
        }
    }

    /// True when no cell of a block with this bound and first index can beat the incumbent.
    fn prunes(&self, bound: f32, min_index: u32) -> bool {
        // A block whose bound is -inf has only -inf cells, which never become the goal.
        bound == f32::NEG_INFINITY
            || bound < self.value
            || (bound == self.value && min_index > self.index)
    }
}

/// One branch-and-bound search: the best allowed cell outside the exclusion discs of
/// `exclude` (radius^2 `sep2`). The problem must be tame (`bound::tame`).
pub(crate) struct Search<'a> {
    pub(crate) prepared: &'a Prepared,
    pub(crate) grid: &'a Grid,
    pub(crate) mask: Option<&'a PlacementMask>,
    pub(crate) exclude: &'a [Goal],
    pub(crate) sep2: f32,
    /// Evaluate cells [`LANES`] at a time (`crate::lanes`; same values, same goal).
    pub(crate) lanes: bool,
}

/// Cells waiting to be evaluated together (`crate::lanes`), in the order they were met.
struct Batch {
    xs: Lanes,
    ys: Lanes,
    cells: [(u16, u16); LANES],
    len: usize,
}

impl Batch {
    fn new() -> Self {
        Batch { xs: [0.0; LANES], ys: [0.0; LANES], cells: [(0, 0); LANES], len: 0 }
    }

    /// Adds a cell; true when the batch is full.
    #[inline(always)]
    fn push(&mut self, ix: u16, iy: u16, p: Point) -> bool {
        if let (Some(x), Some(y), Some(c)) =
            (self.xs.get_mut(self.len), self.ys.get_mut(self.len), self.cells.get_mut(self.len))
        {
            (*x, *y, *c) = (p.x, p.y, (ix, iy));
            self.len += 1;
        }
        self.len == LANES
    }

    /// Evaluates the batch against `limit(state)` (read once for the batch, then once per
    /// lane, as the scalar loop reads it once per cell) and hands each lane that passes to
    /// `take`, in order, which may raise the limit; then empties the batch.
    #[inline(always)]
    fn flush<S>(
        &mut self,
        prepared: &Prepared,
        tails: &Tails,
        state: &mut S,
        limit: impl Fn(&S) -> f32,
        mut take: impl FnMut(&mut S, u16, u16, Point, f32),
    ) {
        if self.len == 0 {
            return;
        }
        if let Some(g) = eval_group(prepared, &self.xs, &self.ys, self.len, tails, limit(state)) {
            for l in 0..self.len {
                if let Some(v) = g.value(l, limit(state)) {
                    let (ix, iy) = self.cells[l];
                    take(state, ix, iy, Point::new(self.xs[l], self.ys[l]), v);
                }
            }
        }
        self.len = 0;
    }

    /// [`Batch::flush`] for [`for_each_live_cell`]: each lane that passes goes to `take` with
    /// its value v and `exp(v - shift)`, the exponentials worked out in lanes
    /// (`lanes::exp`, which is `mathf::exp` bit for bit).
    #[inline(always)]
    fn flush_shifted(
        &mut self,
        prepared: &Prepared,
        tails: &Tails,
        threshold: &core::cell::Cell<f32>,
        shift: f32,
        take: &mut impl FnMut(Point, f32, f32),
    ) {
        if self.len == 0 {
            return;
        }
        if let Some(g) = eval_group(prepared, &self.xs, &self.ys, self.len, tails, threshold.get())
        {
            let mut d = [0.0f32; LANES];
            for (d, v) in d.iter_mut().zip(g.values.iter()) {
                *d = v - shift;
            }
            let w = crate::lanes::exp(&d);
            for (l, &w) in w.iter().enumerate().take(self.len) {
                if let Some(v) = g.value(l, threshold.get()) {
                    take(Point::new(self.xs[l], self.ys[l]), v, w);
                }
            }
        }
        self.len = 0;
    }
}

impl Search<'_> {
    /// The goal the dense scan with the same mask and exclusions would return, or `None` when
    /// no allowed cell outside the discs has a density above zero.
    pub(crate) fn run(&self) -> Option<Goal> {
        let nx = self.grid.nx() as u32;
        let mut best = Best { value: f32::NEG_INFINITY, index: u32::MAX, goal: None };
        self.seed(&mut best);
        let mut stack: heapless::Vec<Node, STACK> = heapless::Vec::new();
        let top = Node {
            block: Block::whole(self.grid),
            bound: f32::INFINITY,
            tails: [f32::INFINITY; MAX_STEPS + 1],
            mask: Cover::Some,
            discs: Cover::Some,
        };
        if let Some(root) = self.node(Block::whole(self.grid), &top) {
            self.push_or_scan(&mut stack, root, &mut best);
        }
        while let Some(n) = stack.pop() {
            if best.prunes(n.bound, n.block.min_index(nx)) {
                continue;
            }
            if n.block.cells() <= LEAF_CELLS {
                self.scan(&n, &mut best);
                continue;
            }
            let (a, b) = n.block.split();
            let live = |c: Option<Node>| c.filter(|c| !best.prunes(c.bound, c.block.min_index(nx)));
            let (a, b) = (live(self.node(a, &n)), live(self.node(b, &n)));
            // Push the worse child first so that the better one is explored next; on equal
            // bounds explore the smaller indices first, which settles ties sooner.
            let (first, second) = match (a, b) {
                (Some(a), Some(b)) if b.bound > a.bound => (Some(a), Some(b)),
                (a, b) => (b, a),
            };
            for c in [first, second].into_iter().flatten() {
                self.push_or_scan(&mut stack, c, &mut best);
            }
        }
        best.goal
    }

    /// Offers the incumbent, before any block is bounded, the cell at the peak of each step's
    /// kernel with the largest constant (its weight, spread and concentration folded), where
    /// the goal usually lies. Each is an allowed cell outside the exclusion discs, with `eval`'s
    /// value, which is the value the scan would give it, so the search stays exact: it only
    /// starts with a better incumbent and prunes more. Out of line, once for every search.
    #[inline(never)]
    fn seed(&self, best: &mut Best) {
        let nx = self.grid.nx() as u32;
        let ws = self.grid.workspace();
        for ks in self.prepared.steps.iter() {
            let Some(k) = ks.iter().reduce(|a, b| if b.c0 > a.c0 { b } else { a }) else {
                continue;
            };
            let cell = self.grid.cell_at(Point::new(k.cx + k.mu_d * k.mx, k.cy + k.mu_d * k.my));
            let p = self.grid.center(cell);
            if self.mask.is_some_and(|m| !m.allows(&ws, p))
                || self.exclude.iter().any(|g| (g.point - p).norm_squared() < self.sep2)
            {
                continue;
            }
            best.offer(self.prepared.eval(p.x, p.y), cell.ix, cell.iy, p, nx);
        }
    }

    /// The node for `block` inside `parent`, or `None` when none of its cells can be the goal:
    /// all masked, all inside an exclusion disc, or all of density zero.
    fn node(&self, block: Block, parent: &Node) -> Option<Node> {
        let r = block.rect(self.grid);
        let mask = if parent.mask == Cover::All {
            Cover::All
        } else {
            mask_cover(self.mask, &self.grid.workspace(), &r)
        };
        let discs = if parent.discs == Cover::All {
            Cover::All
        } else {
            disc_cover(self.exclude, self.sep2, &r)
        };
        if mask == Cover::None || discs == Cover::None {
            return None;
        }
        let mut tails = [0.0; MAX_STEPS + 1];
        let bound = block_bound(self.prepared, &r, &mut tails);
        (bound > f32::NEG_INFINITY || bound.is_nan()).then_some(Node {
            block,
            bound,
            tails,
            mask,
            discs,
        })
    }

    /// The stack cannot overflow (see [`STACK`]); should it ever, the block is scanned
    /// whole, which is slower but still exact.
    fn push_or_scan(&self, stack: &mut heapless::Vec<Node, STACK>, n: Node, best: &mut Best) {
        if let Err(n) = stack.push(n) {
            self.scan(&n, best);
        }
    }

    /// Evaluates every candidate cell of a block, in row-major order, each only as far as
    /// needed to tell whether it can beat the incumbent.
    fn scan(&self, n: &Node, best: &mut Best) {
        let ws = self.grid.workspace();
        let nx = self.grid.nx() as u32;
        let mut batch = Batch::new();
        let mut values = [0.0f32; MAX_COMPONENTS];
        // The batch reads the incumbent before the batch and before each of its lanes, and
        // updates it lane by lane, as the scalar loop does cell by cell.
        let flush = |batch: &mut Batch, best: &mut Best| {
            batch.flush(
                self.prepared,
                &n.tails,
                best,
                |b| b.value,
                |b, ix, iy, p, v| b.offer(v, ix, iy, p, nx),
            );
        };
        for iy in n.block.iy0..n.block.iy1 {
            let y = self.grid.y_of(iy);
            for ix in n.block.ix0..n.block.ix1 {
                let x = self.grid.x_of(ix);
                let p = Point::new(x, y);
                if let (Cover::Some, Some(m)) = (n.mask, self.mask)
                    && !m.allows(&ws, p)
                {
                    continue;
                }
                if n.discs == Cover::Some
                    && self.exclude.iter().any(|g| (g.point - p).norm_squared() < self.sep2)
                {
                    continue;
                }
                // `ENABLED` first: a constant, so firmware builds drop the lane code entirely.
                if crate::lanes::ENABLED && self.lanes {
                    if batch.push(ix, iy, p) {
                        flush(&mut batch, best);
                    }
                    continue;
                }
                // Cells that provably stay below the incumbent are dropped part way; the
                // others get `eval`'s exact value.
                let Some(v) =
                    eval_unless_below_in(self.prepared, x, y, &n.tails, best.value, &mut values)
                else {
                    continue;
                };
                best.offer(v, ix, iy, p, nx);
            }
        }
        if crate::lanes::ENABLED {
            flush(&mut batch, best);
        }
    }
}

/// Whether `mask` allows at least one cell of `grid` (the difference between the errors
/// `NoFeasibleCell` and `ZeroDensity`).
pub(crate) fn any_allowed(grid: &Grid, mask: Option<&PlacementMask>) -> bool {
    let Some(m) = mask else { return true };
    let ws = grid.workspace();
    match mask_cover(mask, &ws, &Block::whole(grid).rect(grid)) {
        Cover::All => true,
        Cover::None => false,
        Cover::Some => (0..grid.ny()).any(|iy| {
            let y = grid.y_of(iy);
            (0..grid.nx()).any(|ix| m.allows(&ws, Point::new(grid.x_of(ix), y)))
        }),
    }
}

/// Calls `f(point, value, exp(value - shift))` for every allowed cell of `root` (a block of `grid`, usually
/// `Block::whole`) whose value may be at least `threshold`, splitting blocks down to at most
/// `leaf_cells` cells (blocks that are not split further any more are walked whole),
/// skipping whole blocks whose bound is below it, and cells whose evaluation proves part way
/// (`eval_unless_below` with the block's step bounds) that they are below it. Every value
/// passed is `eval`'s, bit for bit, worked out from the kernels that can matter in the leaf
/// (`crate::active`). `threshold` is read before every block and every cell, so
/// `f` may raise it as it goes (the goal search does, as its normaliser grows). Of a block's
/// two halves the one with the higher bound comes first, so that the cells that carry the mass
/// are met early; the order is fixed by the problem alone, and each cell comes at most once.
/// The problem must be tame.
// The walk's inputs are each read in the loop; they are passed one by one rather than as a
// struct the callers would have to build.
#[allow(clippy::too_many_arguments)]
pub(crate) fn for_each_live_cell(
    prepared: &Prepared,
    grid: &Grid,
    mask: Option<&PlacementMask>,
    root: Block,
    threshold: &core::cell::Cell<f32>,
    lanes: bool,
    leaf_cells: u32,
    shift: f32,
    mut f: impl FnMut(Point, f32, f32),
) {
    let walk = Walk { prepared, grid, mask, ws: grid.workspace(), threshold, lanes, shift };
    let mut stack: heapless::Vec<(Block, Cover, f32, Tails), STACK> = heapless::Vec::new();
    if let Some(root) = walk.live(root, Cover::Some) {
        let _ = stack.push(root);
    }
    while let Some((block, cover, bound, tails)) = stack.pop() {
        if bound < threshold.get() {
            continue;
        }
        if block.cells() > leaf_cells && stack.len() + 2 <= STACK {
            let (a, b) = block.split();
            let (a, b) = (walk.live(a, cover), walk.live(b, cover));
            // The higher bound is pushed last, so it comes out next.
            let (first, second) = match (&a, &b) {
                (Some(x), Some(y)) if x.2 > y.2 => (b, a),
                _ => (a, b),
            };
            for n in [first, second].into_iter().flatten() {
                let _ = stack.push(n);
            }
            continue;
        }
        walk.leaf(block, cover, &tails, &mut f);
    }
}

/// What one walk of [`for_each_live_cell`] reads: the problem, the threshold `f` may raise,
/// and how cells are evaluated.
struct Walk<'a> {
    prepared: &'a Prepared,
    grid: &'a Grid,
    mask: Option<&'a PlacementMask>,
    ws: Aabb,
    threshold: &'a core::cell::Cell<f32>,
    lanes: bool,
    shift: f32,
}

impl Walk<'_> {
    /// A block with its mask cover, bound and step bounds, or `None` when it has no live cell.
    fn live(&self, block: Block, parent: Cover) -> Option<(Block, Cover, f32, Tails)> {
        let r = block.rect(self.grid);
        let cover =
            if parent == Cover::All { Cover::All } else { mask_cover(self.mask, &self.ws, &r) };
        if cover == Cover::None {
            return None;
        }
        let mut tails = [0.0; MAX_STEPS + 1];
        let bound = block_bound(self.prepared, &r, &mut tails);
        (bound >= self.threshold.get()).then_some((block, cover, bound, tails))
    }

    /// Calls `f` for each allowed cell of the leaf `block` whose value may reach the
    /// threshold, in row order: 16 at a time in the lanes, or one at a time with the kernels
    /// that matter in the leaf (`crate::active`), from the same bounds `tails`.
    fn leaf(&self, block: Block, cover: Cover, tails: &Tails, f: &mut impl FnMut(Point, f32, f32)) {
        let (prepared, grid, threshold, shift) =
            (self.prepared, self.grid, self.threshold, self.shift);
        let lanes = crate::lanes::ENABLED && self.lanes;
        // The lanes evaluate every kernel (same values).
        let mut active = Active::ALL;
        if !lanes {
            let mut same_tails = [0.0; MAX_STEPS + 1];
            block_bound_with(prepared, &block.rect(grid), &mut same_tails, &mut active);
        }
        let mut batch = Batch::new();
        let mut values = [0.0f32; MAX_COMPONENTS];
        for iy in block.iy0..block.iy1 {
            let y = grid.y_of(iy);
            for ix in block.ix0..block.ix1 {
                let p = Point::new(grid.x_of(ix), y);
                if cover == Cover::Some && self.mask.is_some_and(|m| !m.allows(&self.ws, p)) {
                    continue;
                }
                if lanes {
                    if batch.push(ix, iy, p) {
                        batch.flush_shifted(prepared, tails, threshold, shift, f);
                    }
                    continue;
                }
                if let Some(v) = active::eval_unless_below_in(
                    prepared,
                    &active,
                    p.x,
                    p.y,
                    tails,
                    threshold.get(),
                    &mut values,
                ) {
                    f(p, v, crate::mathf::exp(v - shift));
                }
            }
        }
        if crate::lanes::ENABLED {
            batch.flush_shifted(prepared, tails, threshold, shift, f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vector;
    use crate::grid::default_workspace;

    fn rects(grid: &Grid, b: Block) -> impl Iterator<Item = Point> + '_ {
        (b.iy0..b.iy1).flat_map(move |iy| {
            (b.ix0..b.ix1).map(move |ix| Point::new(grid.x_of(ix), grid.y_of(iy)))
        })
    }

    #[test]
    fn split_halves_the_longer_side_and_keeps_every_cell() {
        let b = Block { ix0: 3, ix1: 10, iy0: 0, iy1: 2 };
        let (l, r) = b.split();
        assert_eq!((l.ix0, l.ix1, r.ix0, r.ix1), (3, 6, 6, 10));
        assert_eq!(l.cells() + r.cells(), b.cells());
        let tall = Block { ix0: 0, ix1: 1, iy0: 0, iy1: 5 };
        let (t, u) = tall.split();
        assert_eq!((t.iy1, u.iy0), (2, 2));
        assert!(t.min_index(10) < u.min_index(10));
    }

    #[test]
    fn mask_cover_agrees_with_allows() {
        let grid = Grid::new(default_workspace(), 40, 20).unwrap();
        let ws = grid.workspace();
        let obstacle = Aabb::new(Point::new(0.3, 0.1), Point::new(0.6, 0.3)).unwrap();
        let mask = PlacementMask::new(Vector::new(0.1, 0.05), true, &[obstacle]).unwrap();
        let mut seen = [false; 3];
        for ix0 in (0..40).step_by(3) {
            for iy0 in (0..20).step_by(3) {
                for (w, h) in [(1, 1), (2, 3), (5, 4), (9, 2)] {
                    let b = Block { ix0, ix1: (ix0 + w).min(40), iy0, iy1: (iy0 + h).min(20) };
                    let c = mask_cover(Some(&mask), &ws, &b.rect(&grid));
                    let allowed = rects(&grid, b).filter(|&p| mask.allows(&ws, p)).count() as u32;
                    match c {
                        Cover::All => assert_eq!(allowed, b.cells()),
                        Cover::None => assert_eq!(allowed, 0),
                        Cover::Some => {}
                    }
                    seen[c as usize] = true;
                }
            }
        }
        assert_eq!(seen, [true; 3], "every cover kind occurs");
    }

    #[test]
    fn disc_cover_agrees_with_the_disc_rule() {
        let grid = Grid::new(default_workspace(), 64, 32).unwrap();
        let g = Goal {
            cell: Cell { ix: 20, iy: 10 },
            point: grid.center(Cell { ix: 20, iy: 10 }),
            log_density: 0.0,
        };
        let sep2 = 0.1f32 * 0.1;
        let mut seen = [false; 3];
        for ix0 in (0..64).step_by(5) {
            for iy0 in (0..32).step_by(4) {
                let b = Block { ix0, ix1: (ix0 + 6).min(64), iy0, iy1: (iy0 + 5).min(32) };
                let c = disc_cover(&[g], sep2, &b.rect(&grid));
                let inside =
                    rects(&grid, b).filter(|&p| (g.point - p).norm_squared() < sep2).count() as u32;
                match c {
                    Cover::None => assert_eq!(inside, b.cells()),
                    Cover::All => assert_eq!(inside, 0),
                    Cover::Some => {}
                }
                seen[c as usize] = true;
            }
        }
        assert_eq!(seen, [true; 3], "every cover kind occurs");
    }
}
