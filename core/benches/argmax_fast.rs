//! Dense versus fast exact argmax on the default 640 x 320 grid, N = 7 components per step and
//! M = 1 to 6 steps, on realistic problems from `lingo_core::testkit` (a fixed set of seeds,
//! so every run measures the same mixtures); then `top_k` and `entropy`, dense versus fast, at
//! M = 6. Run with `cargo bench -p lingo-core --bench
//! argmax_fast`.

use core::hint::black_box;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use lingo_core::testkit::Realistic;
use lingo_core::{Combination, Grid, argmax, argmax_dense, entropy, entropy_dense, top_k, top_k_dense};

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

/// `top_k` (k = 4, 5 cm apart) and `entropy`, dense versus fast, at M = 6: both need one full
/// pass for their normaliser, so their gain is smaller than the argmax's.
fn bench_passes(c: &mut Criterion) {
    let grid = Grid::default();
    let problems = &problems(6)[..2];
    let mut group = c.benchmark_group("passes_640x320_n7_m6");
    group.sample_size(10);
    group.bench_function("top_k_dense", |b| {
        b.iter(|| {
            for p in problems {
                black_box(top_k_dense(black_box(p), &grid, None, 4, 0.05)).ok();
            }
        })
    });
    group.bench_function("top_k_fast", |b| {
        b.iter(|| {
            for p in problems {
                black_box(top_k(black_box(p), &grid, None, 4, 0.05)).ok();
            }
        })
    });
    group.bench_function("entropy_dense", |b| {
        b.iter(|| {
            for p in problems {
                black_box(entropy_dense(black_box(p), &grid, None)).ok();
            }
        })
    });
    group.bench_function("entropy_fast", |b| {
        b.iter(|| {
            for p in problems {
                black_box(entropy(black_box(p), &grid, None)).ok();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_passes);
criterion_main!(benches);
