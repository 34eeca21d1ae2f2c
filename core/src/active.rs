//! The kernels that matter in a block, for the mass passes.
//!
//! The mass passes (the shares and the entropy of `goal_search`, `top_k` and `entropy`) give
//! thousands of cells their value, and `Prepared::eval` works out every kernel of every step
//! at each of them. In a small block most kernels of a step lie many nats below the step's
//! largest one there: rings around other objects, directions away from the block. [`Active`]
//! keeps, per step, the kernels whose block bound (`crate::bound::block_bound_with`) is
//! within [`KEEP_NATS`] of the step's largest bound, and an upper bound of the logsumexp of the
//! others over the block. A cell of the block then works out the kept kernels only; where the
//! others' bound lies more than [`NEGLIGIBLE_NATS`] below the kept kernels' logsumexp at that
//! cell, that logsumexp is the step's value, and otherwise the cell works the step out in full,
//! exactly as `eval` does.
//!
//! # Error
//!
//! Where a step leaves kernels out, their sum is below `e^-NEGLIGIBLE_NATS` of the kept ones'
//! sum, so the step's value is below the full logsumexp by at most `ln(1 + e^-16) < 1.2e-7`
//! nats, beside the f32 rounding of either sum (a few units of 6e-8). A cell's value (at most
//! [`crate::MAX_STEPS`] steps) is therefore below `eval`'s by at most 1e-6 nats, so its mass
//! `e^(v - m)` by at most 1e-6 relative, and the value is never above `eval`'s beyond that
//! rounding. A mass share moves by less than 2e-6 and the entropy by less than 4e-5 nats (a
//! relative change e of every mass moves `ln S - T / S` by at most about `e (1 + |v - m|)` with
//! `|v - m| < 30` where it matters): inside the contract's 1e-4 and 1e-3 beside the bounded
//! pass's own error (`crate::argmax` goals module docs). The goal, the alternatives and every
//! other search still evaluate every kernel: their values stay `eval`'s, bit for bit.
//!
//! Everything is deterministic and the same on every target: the kept set is fixed by the
//! block, and each lane of `crate::lanes` makes the scalar cell's choice with the scalar
//! cell's numbers, so the host's lanes give the firmware's bits.

use crate::bound::{Tails, step_rows};
use crate::lanes::{self, LANES, Lanes};
use crate::mixture::{CellGeometry, MAX_COMPONENTS, MAX_STEPS, Prepared};
use crate::polar::{log_sum_exp, log_sum_exp_short};

/// Kernels whose block bound is within this many nats of the step's largest bound are kept.
/// The bounds of a block exceed the values by a few nats, so a generous margin keeps the
/// kernels that can matter somewhere in the block; the per-cell test decides.
pub(crate) const KEEP_NATS: f32 = 20.0;

/// A step keeps its kept kernels' logsumexp at a cell when the left-out kernels' bound lies
/// this many nats below it (`e^-16` is about 1.1e-7, f32's unit roundoff).
pub(crate) const NEGLIGIBLE_NATS: f32 = 16.0;

/// Per step of a block: which kernels its cells work out first, and a bound of the others.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Active {
    /// Bit j set: kernel j is kept (`MAX_COMPONENTS` is 32).
    pub(crate) keep: [u32; MAX_STEPS],
    /// An upper bound, over the block, of the logsumexp of the kernels left out (`-inf` when
    /// none is).
    pub(crate) rest: [f32; MAX_STEPS],
}

const _: () = assert!(
    MAX_COMPONENTS <= 32,
    "Active::keep holds one bit per kernel"
);

/// The absolute slack added to the left-out kernels' logsumexp (as `bound`'s `STEP_ABS`).
const REST_ABS: f32 = 5e-5;

impl Active {
    /// Every kernel kept, nothing left out.
    pub(crate) const ALL: Active = Active {
        keep: [u32::MAX; MAX_STEPS],
        rest: [f32::NEG_INFINITY; MAX_STEPS],
    };

    /// Step `step`'s choice from its kernels' bounds over the block (`bounds[j]` at least
    /// kernel j's value at every point of the block).
    #[inline]
    pub(crate) fn set_step(&mut self, step: usize, bounds: &[f32]) {
        let mut top = f32::NEG_INFINITY;
        for &b in bounds {
            if b > top {
                top = b;
            }
        }
        let (mut keep, mut out) = (0u32, [0.0f32; MAX_COMPONENTS]);
        let mut n = 0;
        for (j, &b) in bounds.iter().enumerate() {
            // A NaN bound (never on a tame problem) is kept.
            if b < top - KEEP_NATS {
                out[n] = b;
                n += 1;
            } else {
                keep |= 1 << j;
            }
        }
        let rest = log_sum_exp(&out[..n]);
        self.keep[step] = keep;
        self.rest[step] = if rest == f32::NEG_INFINITY {
            rest
        } else {
            rest + REST_ABS + 1e-6 * rest.abs()
        };
    }

    /// Whether step `step` may take `kept`, its kept kernels' logsumexp at a cell, as its value
    /// (false for a NaN or `-inf` `kept`, where the step is worked out in full).
    #[inline(always)]
    pub(crate) fn negligible(&self, step: usize, kept: f32) -> bool {
        self.rest[step] < kept - NEGLIGIBLE_NATS
    }

    /// Whether step `step` keeps every one of its `n` kernels.
    #[inline(always)]
    pub(crate) fn keeps_all(&self, step: usize, n: usize) -> bool {
        let all = if n >= 32 { u32::MAX } else { (1u32 << n) - 1 };
        self.keep[step] & all == all
    }
}

/// Step `step`'s value at (x, y) under `active` (module docs): `eval`'s logsumexp of the step
/// when it keeps every kernel or when the left-out ones are not negligible here.
#[inline(always)]
pub(crate) fn step_value(
    prepared: &Prepared,
    active: &Active,
    step: usize,
    x: f32,
    y: f32,
    geo: &CellGeometry,
    v: &mut [f32; MAX_COMPONENTS],
) -> f32 {
    let n = prepared.steps[step].len();
    if !active.keeps_all(step, n) {
        let mut kept = 0;
        let mut bits = active.keep[step];
        while bits != 0 {
            let j = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if j < n {
                v[kept] = prepared.kernel_value(step, j, x, y, geo);
                kept += 1;
            }
        }
        let l = log_sum_exp_short(&v[..kept]);
        if active.negligible(step, l) {
            return l;
        }
    }
    prepared.step_values(step, x, y, geo, v);
    log_sum_exp(&v[..n])
}

/// `bound::eval_unless_below` with each step's value from [`step_value`]: `None` as soon as
/// the partial sum and the bounds `tails` of the other steps prove the value below `best`.
#[cfg(test)]
pub(crate) fn eval_unless_below(
    prepared: &Prepared,
    active: &Active,
    x: f32,
    y: f32,
    tails: &Tails,
    best: f32,
) -> Option<f32> {
    eval_unless_below_in(prepared, active, x, y, tails, best, &mut [0.0; MAX_COMPONENTS])
}

/// [`eval_unless_below`] with the kernel values in `v`, kept by the caller's loop over cells
/// (as `bound::eval_unless_below_in`).
#[inline]
pub(crate) fn eval_unless_below_in(
    prepared: &Prepared,
    active: &Active,
    x: f32,
    y: f32,
    tails: &Tails,
    best: f32,
    v: &mut [f32; MAX_COMPONENTS],
) -> Option<f32> {
    let mut total = 0.0f32;
    let mut geo = CellGeometry::default();
    prepared.geometry(x, y, &mut geo);
    for i in 0..prepared.steps.len() {
        total += step_value(prepared, active, i, x, y, &geo, v);
        if crate::bound::step_margin(total, tails[i + 1]) < best {
            return None;
        }
    }
    Some(total)
}

/// `crate::active::step_value` in every lane: the kept kernels' logsumexp where each of the
/// first `count` lanes finds the left-out ones negligible, otherwise the full logsumexp for
/// the lanes that do not (each lane the scalar cell's choice on the scalar cell's numbers).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_lanes(
    prepared: &Prepared,
    active: &Active,
    geo: &StepGeometry,
    step: usize,
    xs: &Lanes,
    ys: &Lanes,
    count: usize,
    v: &mut lanes::StepValues,
    n: usize,
) -> Lanes {
    if active.keeps_all(step, n) {
        step_rows(prepared, geo, step, xs, ys, v);
        return lanes::log_sum_exp(&v[..n]);
    }
    let mut kept = 0;
    let mut bits = active.keep[step];
    while bits != 0 {
        let j = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        if j < n {
            v[kept] = kernel_row(prepared, geo, step, j, xs, ys);
            kept += 1;
        }
    }
    let part = lanes::log_sum_exp(&v[..kept]);
    let mut use_part = [false; LANES];
    let mut all = true;
    for l in 0..LANES {
        use_part[l] = active.negligible(step, part[l]);
        all &= l >= count || use_part[l];
    }
    if all {
        return part;
    }
    step_rows(prepared, geo, step, xs, ys, v);
    let mut full = lanes::log_sum_exp(&v[..n]);
    for l in 0..LANES {
        if use_part[l] {
            full[l] = part[l];
        }
    }
    full
}

/// What [`step_rows`] and [`kernel_row`] read the shared centres' geometry from.
#[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
pub(crate) type StepGeometry = lanes::GroupGeometry;
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
pub(crate) type StepGeometry = ();

/// Kernel `j` of step `step` in every lane: row `j` of [`step_rows`], bit for bit.
#[inline(always)]
fn kernel_row(
    prepared: &Prepared,
    geo: &StepGeometry,
    step: usize,
    j: usize,
    xs: &Lanes,
    ys: &Lanes,
) -> Lanes {
    let k = &prepared.steps[step][j];
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    if prepared.shared.all
        && let Some(g) = geo.get(usize::from(prepared.shared.centre_of[step][j]))
    {
        return lanes::kernel_at(core::hint::black_box(k), g);
    }
    let _ = geo;
    lanes::kernel(core::hint::black_box(k), xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::argmax::testkit::Realistic;
    use crate::bound::{Rect, block_bound, block_bound_with};
    use crate::grid::{Grid, default_workspace};
    use crate::lanes::LANES;
    use crate::rng::SplitMix64;

    /// Random blocks of realistic problems (as the suite's and the firmware's): every cell's
    /// value under the block's `Active` is `eval`'s, or below it by at most the documented
    /// error and never above it beyond rounding; steps that keep every kernel give `eval`'s
    /// bits; the early exit keeps its meaning; and the lanes give the scalar bits.
    #[test]
    fn left_out_kernels_change_a_value_by_at_most_the_bound() {
        let grid = Grid::new(default_workspace(), 160, 80).unwrap();
        let mut rng = SplitMix64::new(17);
        let (mut cells, mut partial, mut changed) = (0usize, 0usize, 0usize);
        for seed in 0..60u64 {
            let (steps, comps) = (1 + (seed % 4) as usize, 1 + (seed % 9) as usize);
            let prepared = Realistic::new(steps, comps)
                .combination(seed)
                .unwrap()
                .prepare()
                .unwrap();
            for _ in 0..12 {
                let (w, h) = (
                    1 + (rng.next_u64() % 24) as u16,
                    1 + (rng.next_u64() % 24) as u16,
                );
                let ix0 = (rng.next_u64() % u64::from(grid.nx() - w)) as u16;
                let iy0 = (rng.next_u64() % u64::from(grid.ny() - h)) as u16;
                let r = Rect {
                    x0: grid.x_of(ix0),
                    x1: grid.x_of(ix0 + w - 1),
                    y0: grid.y_of(iy0),
                    y1: grid.y_of(iy0 + h - 1),
                };
                let (mut tails, mut same) = ([0.0; MAX_STEPS + 1], [0.0; MAX_STEPS + 1]);
                let mut active = Active::ALL;
                let b = block_bound_with(&prepared, &r, &mut tails, &mut active);
                assert_eq!(
                    b.to_bits(),
                    block_bound(&prepared, &r, &mut same).to_bits(),
                    "the same bound either way"
                );
                assert_eq!(tails, same);
                partial += (0..steps)
                    .filter(|&i| !active.keeps_all(i, prepared.steps[i].len()))
                    .count();
                let pts: heapless::Vec<(f32, f32), 576> = (iy0..iy0 + h)
                    .flat_map(|j| (ix0..ix0 + w).map(move |i| (grid.x_of(i), grid.y_of(j))))
                    .collect();
                for &(x, y) in &pts {
                    let v = prepared.eval(x, y);
                    let got =
                        eval_unless_below(&prepared, &active, x, y, &tails, f32::NEG_INFINITY)
                            .unwrap();
                    let tol = 1e-6 + 2e-7 * v.abs();
                    assert!(
                        got <= v + tol && got >= v - tol,
                        "{got} vs eval {v} (seed {seed})"
                    );
                    if (0..steps).all(|i| active.keeps_all(i, prepared.steps[i].len())) {
                        assert_eq!(got.to_bits(), v.to_bits());
                    }
                    changed += usize::from(got.to_bits() != v.to_bits());
                    cells += 1;
                    // The early exit: a value below the limit is dropped.
                    assert_eq!(
                        eval_unless_below(&prepared, &active, x, y, &tails, got + 1.0),
                        None
                    );
                }
                // The lanes: each lane the scalar cell's answer, bit for bit, for full and
                // partial groups and for limits that drop some lanes.
                for chunk in pts.chunks(LANES) {
                    let (mut xs, mut ys) = ([0.0f32; LANES], [0.0f32; LANES]);
                    for (l, &(x, y)) in chunk.iter().enumerate() {
                        (xs[l], ys[l]) = (x, y);
                    }
                    let mid = eval_unless_below(
                        &prepared,
                        &active,
                        chunk[0].0,
                        chunk[0].1,
                        &tails,
                        f32::NEG_INFINITY,
                    )
                    .unwrap();
                    for limit in [f32::NEG_INFINITY, mid] {
                        for isa in isas() {
                            let g = group_on(
                                isa,
                                &prepared,
                                &active,
                                &xs,
                                &ys,
                                chunk.len(),
                                &tails,
                                limit,
                            );
                            for (l, &(x, y)) in chunk.iter().enumerate() {
                                let want =
                                    eval_unless_below(&prepared, &active, x, y, &tails, limit)
                                        .map(f32::to_bits);
                                let got =
                                    g.as_ref().and_then(|g| g.value(l, limit)).map(f32::to_bits);
                                assert_eq!(got, want, "{isa:?} lane {l} limit {limit} seed {seed}");
                            }
                        }
                    }
                }
            }
        }
        // The test means something: many steps leave kernels out, and the values stay so
        // close that almost every one keeps eval's bits.
        assert!(partial > 500, "{partial} steps left kernels out");
        assert!(
            changed * 20 < cells,
            "{changed} of {cells} values changed bits"
        );
    }

    #[test]
    fn choice_of_a_step() {
        let mut a = Active::ALL;
        a.set_step(1, &[-3.0, -40.0, 0.0, f32::NEG_INFINITY, -19.0]);
        assert_eq!(a.keep[1], 0b10101);
        assert!(a.rest[1] > -40.0 && a.rest[1] < -39.99);
        assert!(!a.keeps_all(1, 5) && a.keeps_all(0, 5) && a.keeps_all(0, 32));
        assert!(a.negligible(1, -23.9) && !a.negligible(1, -24.1));
        assert!(!a.negligible(1, f32::NAN) && !a.negligible(1, f32::NEG_INFINITY));
        a.set_step(2, &[1.0, 2.0]);
        assert!(a.keeps_all(2, 2) && a.rest[2] == f32::NEG_INFINITY);
    }

    #[cfg(target_arch = "x86_64")]
    fn isas() -> heapless::Vec<crate::lanes::Isa, 3> {
        use crate::lanes::Isa;
        [Isa::Base, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|&i| i as u8 <= crate::lanes::isa() as u8)
            .collect()
    }

    #[cfg(not(target_arch = "x86_64"))]
    fn isas() -> [(); 1] {
        [()]
    }

    #[cfg(target_arch = "x86_64")]
    #[allow(clippy::too_many_arguments)]
    fn group_on(
        isa: crate::lanes::Isa,
        p: &Prepared,
        a: &Active,
        xs: &crate::lanes::Lanes,
        ys: &crate::lanes::Lanes,
        n: usize,
        t: &Tails,
        l: f32,
    ) -> Option<crate::bound::Group> {
        crate::bound::eval_group_on(isa, p, a, xs, ys, n, t, l)
    }

    #[cfg(not(target_arch = "x86_64"))]
    #[allow(clippy::too_many_arguments)]
    fn group_on(
        _: (),
        p: &Prepared,
        a: &Active,
        xs: &crate::lanes::Lanes,
        ys: &crate::lanes::Lanes,
        n: usize,
        t: &Tails,
        l: f32,
    ) -> Option<crate::bound::Group> {
        crate::bound::eval_group_active(p, a, xs, ys, n, t, l)
    }
}
