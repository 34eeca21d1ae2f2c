//! Dense versus fast exact argmax on the default 640 x 320 grid, N = 7 components per step and
//! M = 1 to 6 steps, on realistic problems from `lingo_core::testkit` (a fixed set of seeds,
//! so every run measures the same mixtures). Run with `cargo bench -p lingo-core --bench
//! argmax_fast`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lingo_core::testkit::Realistic;
use lingo_core::{Combination, Grid, argmax, argmax_dense};
use core::hint::black_box;

/// Problems per step count: the search's time depends on the mixture, so each iteration runs
/// over the same few seeds and the figure is the time for all of them.
const SEEDS: u64 = 8;

fn problems(steps: usize) -> Vec<Combination> {
    let spec = Realistic::new(steps, 7);
    (0..SEEDS).map(|seed| spec.combination(seed).expect("the default spec is within capacity")).collect()
}

fn bench(c: &mut Criterion) {
    let grid = Grid::default();
    let mut group = c.benchmark_group("argmax_640x320_n7");
    group.sample_size(10);
    for steps in 1..=6 {
        let problems = problems(steps);
        // The fast path must agree before its time means anything.
        for comb in &problems {
            assert_eq!(argmax(comb, &grid, None), argmax_dense(comb, &grid, None));
        }
        group.bench_with_input(BenchmarkId::new("dense", steps), &problems, |b, ps| {
            b.iter(|| {
                for comb in ps {
                    black_box(argmax_dense(black_box(comb), &grid, None)).ok();
                }
            })
        });
        group.bench_with_input(BenchmarkId::new("fast", steps), &problems, |b, ps| {
            b.iter(|| {
                for comb in ps {
                    black_box(argmax(black_box(comb), &grid, None)).ok();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
