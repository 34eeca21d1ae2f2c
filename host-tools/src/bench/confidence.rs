//! `lingo bench confidence`: the success probability of lingo-runtime's pipeline
//! (pipeline/confidence.rs) fitted on generated episodes and checked on fresh ones.
//!
//! Every episode of the paper's 20 tasks and the language family, as generated and under the
//! robustness suite's harshest perception and world changes ([`VARIANTS`]: what a robot's
//! perception sends, where goals fail), is grounded on its gold parse as the `lingo` grounder
//! grounds it, with three ranked candidates and the entropy (what the features need), and
//! scored against the true scene by the suite's checkers (success: every relation satisfied).
//! `--fit` fits the model on `--n` episodes per task drawn with seeds from `--seed` on (default
//! 90001: clear of the test splits' 10001 to 20000 and of `lingo bench calibrate`'s 70001 on)
//! and writes it beside the model; then, with the file's model, the test splits' first
//! `--check` episodes per task give the expected calibration error (10 equal bins) and the
//! reliability diagram (`--plot`). `--max-ece` makes a check fail above that error.

use std::path::PathBuf;

use anyhow::{Context, bail};
use lingo_runtime::pipeline::confidence::{
    Bin, ConfidenceModel, Features, expected_calibration_error, fit, reliability,
};
use lingo_runtime::pipeline::{calibration, confidence_path};
use rayon::prelude::*;

use super::check::score_placement;
use super::common::progress;
use super::dataset;
use super::episode::Episode;
use super::lingo::{Lingo, default_model_path};
use super::task::{Split, Task};
use lingo_suite::robust::{Perturbed, Variant, applies, perturb};

/// Bins of the calibration error and of the reliability diagram.
pub const BINS: usize = 10;

/// The robustness variants and levels every episode is also grounded under (besides as
/// generated): the suite's harshest level of each that changes what the goal must satisfy or
/// what lingo sees, but not the absent references (whose right answer is a refusal) nor the
/// scale (scored in another frame).
pub const VARIANTS: [(Variant, f32); 7] = [
    (Variant::Jitter, 0.02),
    (Variant::Size, 0.3),
    (Variant::Synonyms, 1.0),
    (Variant::Distractors, 3.0),
    (Variant::Crowd, 24.0),
    (Variant::Edge, 0.0),
    (Variant::Detector, 1.0),
];

/// Each episode as generated, then under each of [`VARIANTS`] that applies to it.
fn perturbed(eps: &[Episode]) -> anyhow::Result<Vec<Perturbed>> {
    let mut out = Vec::new();
    for ep in eps {
        out.push(Perturbed { truth: ep.clone(), seen: ep.clone(), scale: 1.0 });
        for (v, level) in VARIANTS {
            if applies(v, ep) {
                out.push(perturb(ep, v, level)?);
            }
        }
    }
    Ok(out)
}

/// `lingo bench confidence`'s arguments.
#[derive(clap::Args, Debug)]
pub struct ConfidenceArgs {
    /// The estimator model (default: $LINGO_MODEL, else the checkout's models/lingo-default.onnx).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Fit the model and write it (default: beside the model, <stem>.confidence.json); without
    /// it, the file beside the model is checked.
    #[arg(long)]
    fit: bool,
    /// Where `--fit` writes the model.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fitting episodes per task.
    #[arg(long, default_value_t = 60)]
    n: u32,
    /// First seed of the fitting episodes (they may not overlap 10001 to 20000, the test
    /// splits' seeds).
    #[arg(long, default_value_t = 90001)]
    seed: u64,
    /// Fresh episodes per task to check on (the test splits' first ones).
    #[arg(long, default_value_t = 60)]
    check: u32,
    /// Fail when the check's expected calibration error is above this.
    #[arg(long)]
    max_ece: Option<f64>,
    /// Write the reliability diagram (fit and check) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the result as JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Each pair grounded on what it shows: the features and whether the goal satisfied the
/// instruction in the true scene (a refusal has no goal and is left out).
fn measure(
    lingo: &Lingo,
    pairs: &[Perturbed],
    bar: &indicatif::ProgressBar,
) -> Vec<(Features, bool)> {
    pairs
        .par_iter()
        .filter_map(|pair| {
            let out = lingo.placement(&pair.seen).ok().and_then(|(p, stated)| {
                let ok = score_placement(&pair.truth, p.grounding.goal.point).success;
                Some((Features::of(&p, stated)?, ok))
            });
            bar.inc(1);
            out
        })
        .collect()
}

/// What a set of predictions measured.
#[derive(serde::Serialize)]
struct Measured {
    episodes: usize,
    success: f64,
    mean_confidence: f64,
    ece: f64,
    bins: Vec<Bin>,
}

fn summary(model: &ConfidenceModel, samples: &[(Features, bool)]) -> Measured {
    let preds: Vec<(f64, bool)> = samples.iter().map(|(f, ok)| (model.predict(f), *ok)).collect();
    let n = preds.len().max(1) as f64;
    Measured {
        episodes: preds.len(),
        success: preds.iter().filter(|p| p.1).count() as f64 / n,
        mean_confidence: preds.iter().map(|p| p.0).sum::<f64>() / n,
        ece: expected_calibration_error(&preds, BINS),
        bins: reliability(&preds, BINS),
    }
}

/// Runs `lingo bench confidence`.
pub fn confidence(a: ConfidenceArgs) -> anyhow::Result<()> {
    // The fitting episodes take seeds seed .. seed + n - 1 (the test generator's step is 1).
    if a.fit && a.seed <= 20_000 && a.seed.saturating_add(u64::from(a.n)) > 10_001 {
        bail!(
            "--seed {}: the fitting episodes would overlap the test splits' seeds 10001 to 20000",
            a.seed
        );
    }
    let path = a.model.clone().unwrap_or_else(default_model_path);
    let lingo = Lingo::load(&path)?.with_alternatives();
    let tasks: Vec<Task> = Task::ALL.iter().chain(Task::LANGUAGE.iter()).copied().collect();
    let mut fitted = None;
    let mut fit_measured = None;
    if a.fit {
        let mut eps = Vec::new();
        for &t in &tasks {
            eps.extend(dataset::generate_split(t, Split::Test, a.n, Some(a.seed))?);
        }
        let pairs = perturbed(&eps)?;
        let bar = progress(pairs.len() as u64, a.quiet);
        bar.set_message("fitting episodes");
        let samples = measure(&lingo, &pairs, &bar);
        bar.finish_and_clear();
        let model = fit(&samples).context("no episode was grounded: nothing to fit")?;
        fit_measured = Some(summary(&model, &samples));
        fitted = Some(model);
    }
    let model = match fitted.clone() {
        Some(m) => m,
        None => {
            let bytes = std::fs::read(&path)
                .with_context(|| format!("cannot read the model {}", path.display()))?;
            let file = confidence_path(&path);
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("cannot read {} (fit one with --fit)", file.display()))?;
            ConfidenceModel::parse(&text, &calibration::sha256_hex(&bytes))
                .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?
        }
    };
    let mut eps = Vec::new();
    for &t in &tasks {
        eps.extend(dataset::generate_split(t, Split::Test, a.check, None)?);
    }
    let pairs = perturbed(&eps)?;
    let bar = progress(pairs.len() as u64, a.quiet);
    bar.set_message("fresh episodes");
    let check = summary(&model, &measure(&lingo, &pairs, &bar));
    bar.finish_and_clear();
    if let Some(model) = &fitted {
        let out = a.out.clone().unwrap_or_else(|| confidence_path(&path));
        let bytes = std::fs::read(&path)?;
        let made_by = format!(
            "lingo bench confidence --fit --n {} --seed {} --check {}",
            a.n, a.seed, a.check
        );
        let measured = serde_json::json!({
            "fit": fit_measured.as_ref().map(|m| serde_json::json!({"episodes": m.episodes, "success": m.success, "ece": m.ece})),
            "check": {"episodes": check.episodes, "success": check.success, "ece": check.ece},
        });
        std::fs::write(&out, model.to_file(&calibration::sha256_hex(&bytes), &made_by, measured))
            .with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(p) = &a.plot {
        let fit_bins = fit_measured.as_ref().map(|m| m.bins.as_slice());
        super::plot::plot_reliability(p, fit_bins, &check.bins, check.ece)?;
    }
    if a.json {
        let report = serde_json::json!({"fit": fit_measured, "check": check});
        println!("{report}");
    } else {
        print!("{}", table(fit_measured.as_ref(), &check));
    }
    if let Some(max) = a.max_ece
        && check.ece > max
    {
        bail!("the expected calibration error on fresh episodes is {:.4}, above {max}", check.ece);
    }
    Ok(())
}

fn table(fit: Option<&Measured>, check: &Measured) -> String {
    let mut out = String::from(
        "set         episodes  success  mean confidence    ECE\n----------------------------------------------------\n",
    );
    for (name, m) in [("fit", fit), ("fresh", Some(check))] {
        if let Some(m) = m {
            out.push_str(&format!(
                "{name:<10} {:>9} {:>8.1}% {:>15.1}% {:>7.4}\n",
                m.episodes,
                100.0 * m.success,
                100.0 * m.mean_confidence,
                m.ece
            ));
        }
    }
    out.push_str("\nfresh episodes by predicted probability:\n");
    for b in check.bins.iter().filter(|b| b.count > 0) {
        out.push_str(&format!(
            "  {:.1}-{:.1}  n={:<5} predicted {:>5.1}%  succeeded {:>5.1}%\n",
            b.lo,
            b.hi,
            b.count,
            100.0 * b.confidence,
            100.0 * b.accuracy
        ));
    }
    out
}
