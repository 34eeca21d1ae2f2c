//! `bench-argmax`: dense vs fast argmax in Rust vs dense numpy, same inputs, one run, one table.
//!
//! For M = 1..6 steps of N = 7 components on the default 640 x 320 grid it takes the same
//! seeded problems as the criterion bench (`lingo_core::testkit::Realistic`, seeds 0..S), times
//! `argmax_dense` and `argmax` (median of R runs per problem, release build), writes the
//! problems as JSON, runs scripts/argmax_numpy.py on them (the vectorised numpy evaluation a
//! Python user would write), and prints the medians, the ratios and whether every path found
//! the same cell. Run it through scripts/bench-argmax.sh, which installs numpy first.
//!
//! Usage: bench-argmax [--seeds S] [--repeats R] [--python PYTHON]. Exit status 0, 2 for bad
//! arguments, 1 when a run fails (or the fast argmax disagrees with the dense one), with one
//! `error: ...` line on stderr.

use std::io::Write;
use std::process::{Command, ExitCode};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use lingo_core::testkit::Realistic;
use lingo_core::{Combination, Grid, argmax, argmax_dense};
use serde_json::json;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Median seconds of `repeats` runs of `f`.
fn time<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let times = (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            out = Some(std::hint::black_box(f()));
            t0.elapsed().as_secs_f64()
        })
        .collect();
    (median(times), out.expect("repeats >= 1"))
}

fn problem_json(name: &str, comb: &Combination) -> serde_json::Value {
    let steps: Vec<_> = comb
        .steps()
        .iter()
        .map(|m| {
            m.components()
                .iter()
                .map(|c| {
                    json!({"center": [c.center().x, c.center().y], "log_weight": c.log_weight(),
                           "mu_d": c.mu_d(), "sigma_d": c.sigma_d(), "mu_phi": c.mu_phi(), "kappa": c.kappa()})
                })
                .collect::<Vec<_>>()
        })
        .collect();
    json!({"name": name, "steps": steps})
}

fn arg(args: &[String], flag: &str, default: &str) -> String {
    args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned().unwrap_or_else(|| default.to_string())
}

/// The command line: problems per M, runs per problem, the Python interpreter.
struct Options {
    seeds: u64,
    repeats: usize,
    python: String,
}

fn options(args: &[String]) -> Result<Options> {
    let seeds: u64 = arg(args, "--seeds", "8").parse().context("--seeds")?;
    let repeats: usize = arg(args, "--repeats", "5").parse().context("--repeats")?;
    let python = arg(args, "--python", "python3");
    if seeds == 0 || repeats == 0 {
        bail!("--seeds and --repeats must be at least 1");
    }
    Ok(Options { seeds, repeats, python })
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let opts = match options(&args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    match run(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(Options { seeds, repeats, python }: Options) -> Result<()> {
    let grid = Grid::default();
    let ws = grid.workspace();
    struct Row {
        steps: usize,
        dense: f64,
        fast: f64,
        numpy: f64,
        agree_fast: bool,
        agree_numpy: usize,
    }
    let mut problems = Vec::new();
    let mut rust = Vec::new();
    eprintln!("bench-argmax: {seeds} problems per M, {repeats} runs each, 640 x 320, N = 7");
    for steps in 1..=6 {
        let spec = Realistic::new(steps, 7);
        for seed in 0..seeds {
            let comb = spec.combination(seed)?;
            let (td, gd) = time(repeats, || argmax_dense(&comb, &grid, None));
            let (tf, gf) = time(repeats, || argmax(&comb, &grid, None));
            let (gd, gf) = (gd?, gf?);
            rust.push((steps, td, tf, gd == gf, gd.cell));
            problems.push(problem_json(&format!("m{steps}-s{seed}"), &comb));
            eprint!(".");
            std::io::stderr().flush().ok();
        }
    }
    eprintln!();
    let dir = std::env::temp_dir().join(format!("lingo-bench-argmax-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("problems.json");
    let doc = json!({"grid": {"min": [ws.min().x, ws.min().y], "max": [ws.max().x, ws.max().y],
                              "nx": grid.nx(), "ny": grid.ny()}, "problems": problems});
    std::fs::write(&path, serde_json::to_vec(&doc)?)?;
    eprintln!("bench-argmax: numpy on the same {} problems ...", problems.len());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../scripts/argmax_numpy.py");
    let out = Command::new(&python)
        .arg(script)
        .arg(&path)
        .arg(repeats.to_string())
        .output()
        .with_context(|| format!("running {python} {script}"))?;
    std::fs::remove_dir_all(&dir).ok();
    if !out.status.success() {
        bail!("the numpy baseline failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim());
    }
    let numpy: Vec<serde_json::Value> =
        String::from_utf8(out.stdout)?.lines().map(serde_json::from_str).collect::<Result<_, _>>()?;
    if numpy.len() != rust.len() {
        bail!("numpy answered {} problems, expected {}", numpy.len(), rust.len());
    }
    let mut rows: Vec<Row> = Vec::new();
    for steps in 1..=6 {
        let idx: Vec<usize> = (0..rust.len()).filter(|&i| rust[i].0 == steps).collect();
        let sum = |f: &dyn Fn(usize) -> f64| idx.iter().map(|&i| f(i)).sum::<f64>();
        rows.push(Row {
            steps,
            dense: sum(&|i| rust[i].1),
            fast: sum(&|i| rust[i].2),
            numpy: sum(&|i| numpy[i]["median_s"].as_f64().unwrap_or(f64::NAN)),
            agree_fast: idx.iter().all(|&i| rust[i].3),
            agree_numpy: idx
                .iter()
                .filter(|&&i| {
                    let c = &numpy[i]["cell"];
                    c[0].as_u64() == Some(rust[i].4.ix as u64) && c[1].as_u64() == Some(rust[i].4.iy as u64)
                })
                .count(),
        });
    }
    println!("argmax on 640 x 320, N = 7, time for {seeds} problems (median of {repeats} runs each)");
    println!(
        "{:>2}  {:>12}  {:>12}  {:>12}  {:>11}  {:>11}  {:>10}  {:>11}",
        "M", "numpy dense", "Rust dense", "Rust fast", "dense/fast", "numpy/fast", "same cell", "numpy cell"
    );
    for r in &rows {
        println!(
            "{:>2}  {:>10.1}ms  {:>10.1}ms  {:>10.2}ms  {:>10.1}x  {:>10.1}x  {:>10}  {:>7}/{}",
            r.steps,
            r.numpy * 1e3,
            r.dense * 1e3,
            r.fast * 1e3,
            r.dense / r.fast,
            r.numpy / r.fast,
            if r.agree_fast { "yes" } else { "NO" },
            r.agree_numpy,
            seeds
        );
    }
    println!("numpy evaluates in float64 with atan2/cos; Rust in f32 (same cell expected up to near-ties)");
    if rows.iter().any(|r| !r.agree_fast) {
        bail!("the fast argmax disagreed with the dense one");
    }
    Ok(())
}
