//! `lingo bench generate|eval|robust|calibrate`: the command-line face of the suite.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use lingo_runtime::PlacementOptions;

use super::common::{encoder, grounder_names, grounders, progress, tasks};
use super::dataset;
use super::episode::Episode;
use super::eval::{TaskResult, comparison_table, depth_table, evaluate, predicate_table, table};
use super::plot::plot_depths;
use super::task::{Split, Task};

/// The benchmark suite: the paper's 20 tasks (docs/guides/benchmark.md).
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: BenchCommand,
}

#[derive(clap::Subcommand, Debug)]
enum BenchCommand {
    /// Writes a split of a task as JSON Lines: DIR/{task}-{split}.jsonl.
    Generate(GenerateArgs),
    /// Runs a grounder on test splits and scores it with each task's metric.
    Eval(EvalArgs),
    /// The robustness suite: test episodes with perception noise, clutter, other workspaces
    /// and table edges, scored against the true scene.
    Robust(super::robust::RobustArgs),
    /// Fits the model's calibration (factors per predicate on its angle, distance and spread) on
    /// held-out validation episodes and writes it beside the model.
    Calibrate(super::calibrate::CalibrateArgs),
    /// Fits the success probability of every goal (features of the placement, logistic) on
    /// generated episodes, or checks the file beside the model, on fresh test episodes.
    Confidence(super::confidence::ConfidenceArgs),
}

#[derive(clap::Args, Debug)]
struct GenerateArgs {
    /// A task name, several comma-separated, or `all`.
    #[arg(long)]
    task: String,
    /// train, val or test.
    #[arg(long)]
    split: String,
    /// Number of episodes (default: the task's split size).
    #[arg(long)]
    n: Option<u32>,
    /// First seed of the split (default: train 0, val 1, test 10001).
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
struct EvalArgs {
    /// A task name, several comma-separated, or `all`.
    #[arg(long)]
    task: String,
    /// oracle, rules or lingo; several, comma-separated (`lingo,rules`), give one table with
    /// a column each.
    #[arg(long)]
    grounder: String,
    /// The estimator model (lingo grounder only; default: $LINGO_MODEL, else the checkout's
    /// models/lingo-default.onnx).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Text encoder of the rules grounder: static (the embedded default), static-v2, minilm (needs
    /// scripts/fetch-encoders.sh), hash, or bow (the suite's plain bag of words).
    #[arg(long, default_value = "static")]
    encoder: String,
    /// Read DATA/{task}-test.jsonl instead of generating the default test split.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Evaluate only the first N episodes of each split.
    #[arg(long)]
    n: Option<u32>,
    /// Print {"tasks": [...]} on stdout instead of the tables.
    #[arg(long)]
    json: bool,
    /// Write the score-per-number-of-relations plot (composite, comp-one-step) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Also print, per task, the checks of each predicate and how many failed (the `--json`
    /// output always has them, as `by_predicate`).
    #[arg(long)]
    by_predicate: bool,
    /// Fail (exit status 2) when any task's success score is below this (for CI).
    #[arg(long)]
    require_score: Option<f64>,
    /// lingo grounder: search the whole table for "in" relations too, instead of only the
    /// centres where the footprint fits inside the container the estimator picked.
    #[arg(long)]
    no_containment: bool,
    /// lingo grounder: let the network alone keep the moved object out of the references
    /// (rule 2 of the pipeline off), to measure whether an estimator-v2 model learned it.
    #[arg(long)]
    no_exclusion: bool,
    /// lingo grounder: embed every reference phrase as it is, even where the lexicon matches
    /// it to one label text (rule 3 of the pipeline off), to measure what that rule is worth.
    #[arg(long)]
    no_canonical_references: bool,
    /// lingo grounder: let the network's attention weigh every object in a step whose reference
    /// the lexicon matched to one label text (rule 4 of the pipeline off), to measure what
    /// keeping only that label's objects is worth.
    #[arg(long)]
    no_pinned_references: bool,
    /// lingo grounder: use the network's mixtures as they are, without the calibration beside
    /// the model (rule 7 of the pipeline off), to measure what it is worth.
    #[arg(long)]
    no_calibration: bool,
    /// lingo grounder: refuse a source or reference that names no object (pipeline rule 3,
    /// absent means no; off by default, as in the library).
    #[arg(long)]
    absent_means_no: bool,
    /// Compare with a recorded `eval --json` output (e.g. a model card's quick-subset scores):
    /// fail (exit status 2) when a task scores more than --max-drop points under its record.
    #[arg(long)]
    against: Option<PathBuf>,
    /// With --against: the largest allowed drop, in score points.
    #[arg(long, default_value_t = 3.0, requires = "against")]
    max_drop: f64,
    /// Also ground each episode from its instruction's text, parsed by PARSER (rules, llm or
    /// auto; default rules), instead of from the gold parse: a `lingo-text` column beside
    /// `lingo`'s (needs --grounder lingo).
    #[arg(long, value_name = "PARSER", num_args = 0..=1, default_missing_value = "rules")]
    from_text: Option<String>,
    /// With --from-text: fail (exit status 2) when a task's score from text is more than this
    /// many points under its score from the gold parse (for CI).
    #[arg(long, requires = "from_text")]
    max_text_gap: Option<f64>,
}

/// Runs `lingo bench ...`: a failure is one `error: ...` line on stderr and exit status 2 for
/// bad input (every error of this subcommand but the ones tagged with
/// [`crate::ground::failure`]), 1 for a failure of the machine ([`crate::ground::CliError`]).
pub fn run(args: BenchArgs) -> ExitCode {
    crate::ground::exit(match args.command {
        BenchCommand::Generate(a) => generate(a),
        BenchCommand::Eval(a) => eval(a),
        BenchCommand::Robust(a) => super::robust::robust(a),
        BenchCommand::Calibrate(a) => super::calibrate::calibrate(a),
        BenchCommand::Confidence(a) => super::confidence::confidence(a),
    })
}

fn generate(a: GenerateArgs) -> anyhow::Result<()> {
    let tasks = tasks(&a.task)?;
    let split = Split::from_name(&a.split)
        .with_context(|| format!("unknown split '{}'; use train, val or test", a.split))?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let (mut files, mut total) = (0, 0);
    for task in tasks {
        let n = a.n.unwrap_or_else(|| task.default_n(split));
        let episodes = dataset::generate_split(task, split, n, a.seed)?;
        dataset::write(&dataset::file_name(&a.out, task, split), &episodes)?;
        files += 1;
        total += n;
    }
    eprintln!("wrote {files} file(s), {total} {} episodes, to {}", split.name(), a.out.display());
    Ok(())
}

fn eval(a: EvalArgs) -> anyhow::Result<()> {
    let tasks = tasks(&a.task)?;
    let names = grounder_names(&a.grounder)?;
    let enc = if names.contains(&"rules") { Some(encoder(&a.encoder)?) } else { None };
    let grounders = grounders(&names, enc.as_deref(), a.model.as_deref(), &rules_of(&a))?;
    let mut grounders = grounders;
    if let Some(parser) = &a.from_text {
        if !names.contains(&"lingo") {
            bail!("--from-text grounds with the lingo grounder from text; add --grounder lingo");
        }
        let path = a.model.clone().unwrap_or_else(super::lingo::default_model_path);
        let lingo = super::lingo::Lingo::load(&path)?.with_rules(&rules_of(&a));
        grounders.push(Box::new(super::lingo::LingoText::new(lingo, text_parser(parser)?)));
    }
    if a.against.is_some() && grounders.len() != 1 {
        bail!("--against compares one grounder with its record; name one grounder");
    }
    let splits = test_splits(&a, &tasks)?;
    let total: u64 =
        splits.iter().map(|(_, e)| e.len() as u64).sum::<u64>() * grounders.len() as u64;
    let bar = progress(total, a.quiet);
    let mut runs: Vec<(&str, Vec<TaskResult>)> = Vec::new();
    for g in &grounders {
        let mut results: Vec<TaskResult> = Vec::new();
        for (task, episodes) in &splits {
            bar.set_message(format!("{} {}", g.name(), task.name()));
            results.push(evaluate(*task, episodes, g.as_ref(), &bar));
        }
        runs.push((g.name(), results));
    }
    bar.finish_and_clear();
    if let Some(path) = &a.plot {
        // The first grounder's per-relation scores (the paper's Fig. 5).
        plot_depths(path, runs[0].0, &runs[0].1)?;
    }
    print_runs(&runs, a.json, a.by_predicate)?;
    if let (Some(path), [(name, results)]) = (&a.against, runs.as_slice()) {
        check_against(path, name, results, a.max_drop)?;
    }
    if let Some(min) = a.require_score {
        check_required(&runs, min)?;
    }
    if let Some(gap) = a.max_text_gap {
        check_text_gap(&runs, gap)?;
    }
    Ok(())
}

/// Fails when `lingo-text` scores more than `gap` points under `lingo` on a task.
fn check_text_gap(runs: &[(&str, Vec<TaskResult>)], gap: f64) -> anyhow::Result<()> {
    let find = |name: &str| runs.iter().find(|(n, _)| *n == name).map(|(_, r)| r);
    let (Some(gold), Some(text)) = (find("lingo"), find("lingo-text")) else {
        bail!(
            "--max-text-gap compares lingo with lingo-text; run with --grounder lingo --from-text"
        );
    };
    let wide: Vec<String> = gold
        .iter()
        .zip(text)
        .filter(|(g, t)| g.score - t.score > gap)
        .map(|(g, t)| {
            format!("{} {:.1} from text, {:.1} from the gold parse", g.task, t.score, g.score)
        })
        .collect();
    if !wide.is_empty() {
        bail!("from text more than {gap} points under the gold parse: {}", wide.join("; "));
    }
    Ok(())
}

/// The lingo grounder's placement rules as `eval`'s flags switch them.
fn rules_of(a: &EvalArgs) -> PlacementOptions {
    PlacementOptions {
        containment: !a.no_containment,
        exclusion: !a.no_exclusion,
        canonical_references: !a.no_canonical_references,
        pinned_references: !a.no_pinned_references,
        calibrated: !a.no_calibration,
        nearest: !a.absent_means_no,
        ..PlacementOptions::default()
    }
}

/// The parser `--from-text` names.
fn text_parser(name: &str) -> anyhow::Result<Box<dyn crate::parse::Parser + Sync>> {
    Ok(match name {
        "rules" => Box::new(crate::parse::RulesParser),
        "llm" => Box::new(crate::parse::LlmParser::from_env()?),
        "auto" => crate::ground::cli::parser(crate::ground::cli::ParserKind::Auto, None)?,
        other => bail!("unknown parser '{other}' for --from-text; known: rules, llm, auto"),
    })
}

/// The test split of each task: read from `--data` or generated, cut to `--n`.
fn test_splits(a: &EvalArgs, tasks: &[Task]) -> anyhow::Result<Vec<(Task, Vec<Episode>)>> {
    let mut splits = Vec::new();
    for &task in tasks {
        let mut episodes = match &a.data {
            Some(dir) => dataset::read(&dataset::file_name(dir, task, Split::Test))?,
            None => dataset::generate_split(
                task,
                Split::Test,
                a.n.unwrap_or_else(|| task.default_n(Split::Test)),
                None,
            )?,
        };
        if let Some(n) = a.n {
            episodes.truncate(n as usize);
        }
        if let Some(bad) = episodes.iter().find(|e| e.task != task.name()) {
            bail!("the {task} test file holds an episode of task '{}'", bad.task);
        }
        splits.push((task, episodes));
    }
    Ok(splits)
}

/// Each grounder's results on stdout: one JSON object (`--json`), or the score table (one
/// grounder's, or the comparison of several) with the per-relation and per-predicate tables.
fn print_runs(
    runs: &[(&str, Vec<TaskResult>)],
    json: bool,
    by_predicate: bool,
) -> anyhow::Result<()> {
    #[derive(serde::Serialize)]
    struct Run<'a> {
        grounder: &'a str,
        tasks: &'a [TaskResult],
    }
    if json {
        if let [(name, results)] = runs {
            println!(
                "{}",
                serde_json::to_string(&Run { grounder: name, tasks: results })
                    .map_err(crate::ground::failure)?
            );
        } else {
            #[derive(serde::Serialize)]
            struct Runs<'a> {
                runs: Vec<Run<'a>>,
            }
            let runs =
                Runs { runs: runs.iter().map(|(g, t)| Run { grounder: g, tasks: t }).collect() };
            println!("{}", serde_json::to_string(&runs).map_err(crate::ground::failure)?);
        }
    } else if let [(name, results)] = runs {
        print!("{}", table(name, results));
        let depths = depth_table(results);
        if !depths.is_empty() {
            print!("\n{depths}");
        }
        if by_predicate {
            print!("\n{}", predicate_table(results));
        }
    } else {
        print!("{}", comparison_table(runs));
        for (name, results) in runs {
            let depths = depth_table(results);
            if !depths.is_empty() {
                print!("\n{name}: {depths}");
            }
            if by_predicate {
                print!("\n{name}: {}", predicate_table(results));
            }
        }
    }
    Ok(())
}

/// `--against`: an error when a task of `results` scores more than `max_drop` points under
/// the record at `path`, else a line on stderr.
fn check_against(
    path: &Path,
    name: &str,
    results: &[TaskResult],
    max_drop: f64,
) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let record: Recorded = serde_json::from_str(&text)
        .with_context(|| format!("{} is not an `eval --json` output", path.display()))?;
    let drops = score_drops(&record, results, max_drop)?;
    if !drops.is_empty() {
        bail!(
            "{name} dropped more than {} points under {} on: {}",
            max_drop,
            path.display(),
            drops.join(", ")
        );
    }
    eprintln!(
        "every task within {} points of {} ({} tasks)",
        max_drop,
        path.display(),
        results.len()
    );
    Ok(())
}

/// `--require-score`: an error naming every grounder and task that scores below `min`.
fn check_required(runs: &[(&str, Vec<TaskResult>)], min: f64) -> anyhow::Result<()> {
    let low: Vec<String> = runs
        .iter()
        .flat_map(|(name, results)| {
            results
                .iter()
                .filter(|r| r.score < min)
                .map(move |r| format!("{name} {} {:.1}", r.task, r.score))
        })
        .collect();
    if !low.is_empty() {
        bail!("scores below {min}: {}", low.join(", "));
    }
    Ok(())
}

/// The part of a recorded `eval --json` output that `--against` reads.
#[derive(serde::Deserialize, Debug)]
struct Recorded {
    tasks: Vec<RecordedTask>,
}

/// One task of a recorded evaluation.
#[derive(serde::Deserialize, Debug)]
struct RecordedTask {
    task: String,
    score: f64,
    episodes: usize,
}

/// The tasks of `now` that scored more than `max_drop` points under `record`, as
/// "task now < recorded" lines. A task evaluated now but absent from the record, or recorded on
/// a different number of episodes, is an error: the comparison would mean nothing.
fn score_drops(
    record: &Recorded,
    now: &[TaskResult],
    max_drop: f64,
) -> anyhow::Result<Vec<String>> {
    let mut drops = Vec::new();
    for r in now {
        let Some(old) = record.tasks.iter().find(|t| t.task == r.task) else {
            bail!("task {} has no recorded score", r.task);
        };
        if old.episodes != r.episodes {
            bail!(
                "task {} was recorded on {} episodes, evaluated now on {}",
                r.task,
                old.episodes,
                r.episodes
            );
        }
        if r.score < old.score - max_drop {
            drops.push(format!("{} {:.1} < {:.1}", r.task, r.score, old.score));
        }
    }
    Ok(drops)
}

#[cfg(test)]
mod against_tests {
    use super::*;
    use crate::bench::eval::PaperRow;

    fn result(task: &str, score: f64, episodes: usize) -> TaskResult {
        TaskResult {
            task: task.into(),
            score,
            success: score,
            episodes,
            failures: 0,
            by_relations: Vec::new(),
            by_predicate: Vec::new(),
            paper: PaperRow { cliport: 0.0, paragon: 0.0, srem: 0.0, lingo_space: 0.0 },
        }
    }

    #[test]
    fn drops_over_the_limit_are_reported_and_mismatches_are_errors() -> anyhow::Result<()> {
        let record: Recorded = serde_json::from_str(
            r#"{"grounder": "lingo", "tasks": [{"task": "a", "score": 90.0, "episodes": 20, "success": 1},
                                                {"task": "b", "score": 80.0, "episodes": 20}]}"#,
        )?;
        // 87.5 is within 3 points of 90; 76.9 is 3.1 under 80.
        let now = [result("a", 87.5, 20), result("b", 76.9, 20)];
        assert_eq!(score_drops(&record, &now, 3.0)?, vec!["b 76.9 < 80.0".to_string()]);
        assert!(score_drops(&record, &now[..1], 3.0)?.is_empty());
        assert!(score_drops(&record, &[result("c", 1.0, 20)], 3.0).is_err());
        assert!(score_drops(&record, &[result("a", 90.0, 10)], 3.0).is_err());
        Ok(())
    }
}
