//! `lingo bench robust`: the robustness suite's command line (docs/guides/benchmark.md, "Robustness
//! suite"). The perturbation rules and the scoring against the true scene are lingo-suite's
//! `robust` module; this file picks the episodes, runs the grounders, and prints the table,
//! the JSON and the plot.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::bail;
use lingo_suite::robust::{LevelResult, Perturbed, Variant, applies, evaluate, perturb};

use super::common::{encoder, grounder_names, grounders, progress, tasks};
use super::dataset;
use super::plot::plot_robustness;
use super::task::Split;

/// The robustness suite's arguments.
#[derive(clap::Args, Debug)]
pub struct RobustArgs {
    /// Grounders, comma-separated: lingo, rules, oracle (the oracle's goal is each variant's
    /// ceiling).
    #[arg(long, default_value = "lingo,rules")]
    grounder: String,
    /// A task name, several comma-separated, or `all`.
    #[arg(long, default_value = "all")]
    task: String,
    /// Variants, comma-separated, or `all`: jitter, size, distractors, synonyms, crowd, scale,
    /// workspace, origin, edge, absent, detector.
    #[arg(long, default_value = "all")]
    variant: String,
    /// Test episodes per task (the first N of each test split).
    #[arg(long, default_value_t = 10)]
    n: u32,
    /// The estimator model (lingo grounder only; default: $LINGO_MODEL, else the checkout's
    /// models/lingo-default.onnx).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Text encoder of the rules grounder: static, static-v2, minilm, hash or bow.
    #[arg(long, default_value = "static")]
    encoder: String,
    /// Print {"episodes_per_task", "tasks", "results": [...]} on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the plot of score against level, one panel per variant, to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// lingo grounder: refuse a source or reference that names no object (pipeline rule 3,
    /// absent means no; what the `absent` variant measures).
    #[arg(long)]
    absent_means_no: bool,
}

/// The variants a `--variant` value names.
fn variants(list: &str) -> anyhow::Result<Vec<Variant>> {
    if list == "all" {
        return Ok(Variant::ALL.to_vec());
    }
    list.split(',')
        .map(|n| Variant::from_name(n.trim()).ok_or_else(|| Variant::unknown(n.trim()).into()))
        .collect()
}

/// Runs `lingo bench robust`.
pub fn robust(a: RobustArgs) -> anyhow::Result<()> {
    let tasks = tasks(&a.task)?;
    let variants = variants(&a.variant)?;
    let names = grounder_names(&a.grounder)?;
    if a.n == 0 {
        bail!("--n must be at least 1");
    }
    let enc = if names.contains(&"rules") { Some(encoder(&a.encoder)?) } else { None };
    let grounders = grounders(
        &names,
        enc.as_deref(),
        a.model.as_deref(),
        &lingo_runtime::PlacementOptions {
            nearest: !a.absent_means_no,
            ..lingo_runtime::PlacementOptions::default()
        },
    )?;
    let mut episodes = Vec::new();
    for &task in &tasks {
        episodes.extend(dataset::generate_split(task, Split::Test, a.n, None)?);
    }
    let mut sets: Vec<(Variant, f32, Vec<Perturbed>)> = Vec::new();
    for &v in &variants {
        for &level in v.levels() {
            let pairs = episodes
                .iter()
                .filter(|e| applies(v, e))
                .map(|e| perturb(e, v, level))
                .collect::<Result<Vec<_>, _>>()?;
            sets.push((v, level, pairs));
        }
    }
    let total = sets.iter().map(|s| s.2.len() as u64).sum::<u64>() * grounders.len() as u64;
    let bar = progress(total, a.quiet);
    let mut results: Vec<LevelResult> = Vec::new();
    for g in &grounders {
        for (v, level, pairs) in &sets {
            bar.set_message(format!("{} {} {}", g.name(), v.name(), v.show(*level)));
            results.push(evaluate(*v, *level, pairs, g.as_ref(), &bar));
        }
    }
    bar.finish_and_clear();
    if let Some(path) = &a.plot {
        plot_robustness(path, &results)?;
    }
    if a.json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            episodes_per_task: u32,
            tasks: Vec<&'a str>,
            results: &'a [LevelResult],
        }
        let report = Report {
            episodes_per_task: a.n,
            tasks: tasks.iter().map(|t| t.name()).collect(),
            results: &results,
        };
        println!("{}", serde_json::to_string(&report).map_err(crate::ground::failure)?);
    } else {
        print!("{}", table(&names, &results));
    }
    Ok(())
}

/// One row per variant and level, a `score (success) failed` column per grounder.
pub fn table(grounders: &[&str], results: &[LevelResult]) -> String {
    let mut s = String::new();
    let _ = write!(s, "{:<12} {:>8} {:>5}", "variant", "level", "n");
    for g in grounders {
        let _ = write!(s, "  {:>24}", format!("{g} score (succ) fail"));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{}", "-".repeat(27 + 26 * grounders.len()));
    let first = grounders.first().copied().unwrap_or_default();
    for r in results.iter().filter(|r| r.grounder == first) {
        let _ =
            write!(s, "{:<12} {:>8} {:>5}", r.variant.name(), r.variant.show(r.level), r.episodes);
        for g in grounders {
            match results
                .iter()
                .find(|x| x.grounder == *g && x.variant == r.variant && x.level == r.level)
            {
                Some(x) => {
                    let _ = write!(
                        s,
                        "  {:>24}",
                        format!("{:.1} ({:.1}) {:>4}", x.score, x.success, x.failures)
                    );
                }
                None => {
                    let _ = write!(s, "  {:>24}", "-");
                }
            }
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "(score = mean satisfied/relations against the true scene, success = all satisfied, \
         fail = episodes the grounder refused, scored 0)"
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(
        grounder: &str,
        variant: Variant,
        level: f32,
        score: f64,
        failures: usize,
    ) -> LevelResult {
        LevelResult {
            variant,
            level,
            grounder: grounder.into(),
            episodes: 20,
            score,
            success: score,
            failures,
        }
    }

    #[test]
    fn the_table_puts_the_grounders_side_by_side_with_their_failures() {
        let rs = [
            row("lingo", Variant::Jitter, 0.01, 93.25, 0),
            row("lingo", Variant::Workspace, 3.0, 0.0, 20),
            row("rules", Variant::Jitter, 0.01, 81.0, 0),
            row("rules", Variant::Workspace, 3.0, 88.0, 0),
        ];
        let t = table(&["lingo", "rules"], &rs);
        assert!(
            t.contains("lingo score (succ) fail") && t.contains("rules score (succ) fail"),
            "{t}"
        );
        let jitter = t.lines().find(|l| l.starts_with("jitter")).unwrap();
        assert!(
            jitter.contains("1 cm")
                && jitter.contains("93.2 (93.2)    0")
                && jitter.contains("81.0 (81.0)    0"),
            "{jitter}"
        );
        let ws = t.lines().find(|l| l.starts_with("workspace")).unwrap();
        assert!(
            ws.contains("3 m") && ws.contains("0.0 (0.0)   20") && ws.contains("88.0 (88.0)    0"),
            "{ws}"
        );
        assert_eq!(variants("jitter, edge").unwrap(), [Variant::Jitter, Variant::Edge]);
        assert!(variants("fog").unwrap_err().to_string().contains("unknown variant 'fog'"));
    }
}
