//! The rules parser's time per instruction on the benchmark suite's own instructions: the test
//! split of each of the 24 tasks (the paper's 20 and the language family), 100 episodes each,
//! every instruction parsed once per iteration. Criterion reports each task's time per
//! instruction (throughput in elements); the budget is 1 ms per instruction. Every instruction
//! must parse as its gold parse's relations before its time means anything. Run with
//! `cargo bench -p lingo-parse --bench parse` (release).

use core::hint::black_box;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lingo_parse::RulesParser;
use lingo_suite::dataset::generate_split;
use lingo_suite::task::{Split, Task};

/// Episodes per task.
const EPISODES: u32 = 100;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("rules_parse");
    group.sample_size(20);
    for task in Task::ALL.into_iter().chain(Task::LANGUAGE) {
        let episodes =
            generate_split(task, Split::Test, EPISODES, None).expect("the suite generates");
        let instructions: Vec<String> = episodes.into_iter().map(|e| e.instruction).collect();
        for i in &instructions {
            RulesParser.parse(i).unwrap_or_else(|e| panic!("{}: {i:?}: {e}", task.name()));
        }
        group.throughput(Throughput::Elements(instructions.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(task.name()), &instructions, |b, is| {
            b.iter(|| {
                for i in is {
                    black_box(RulesParser.parse(black_box(i))).ok();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
