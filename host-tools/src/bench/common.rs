//! What the `lingo bench` subcommands share: reading `--task`, `--encoder` and `--grounder`
//! values, and the progress bar. Its own module so that `generate|eval` (cli.rs), `robust` and
//! `calibrate` all import it and none imports another.

use std::io::IsTerminal;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use lingo_runtime::PlacementOptions;

use super::grounder::{BagOfWords, Grounder, Oracle, Rules};
use super::lingo::{Lingo, default_model_path};
use super::task::Task;
use crate::encoders::TextEncoder;

/// The tasks a `--task` value names: `all` (the paper's 20), `language` (the language
/// family's four), one name, or several comma-separated.
pub(super) fn tasks(name: &str) -> anyhow::Result<Vec<Task>> {
    match name {
        "all" => return Ok(Task::ALL.to_vec()),
        "language" => return Ok(Task::LANGUAGE.to_vec()),
        _ => {}
    }
    name.split(',')
        .map(|n| Task::from_name(n.trim()).ok_or_else(|| Task::unknown(n.trim()).into()))
        .collect()
}

/// The text encoder named on the command line.
pub(super) fn encoder(name: &str) -> anyhow::Result<Box<dyn TextEncoder>> {
    match name {
        "bow" => Ok(Box::new(BagOfWords::new(1024))),
        other => match other.parse::<crate::encoders::EncoderKind>() {
            Ok(kind) => Ok(crate::encoders::load(kind)?),
            Err(_) => {
                bail!("unknown text encoder '{other}'; known: static, static-v2, minilm, hash, bow")
            }
        },
    }
}

/// The grounder names of a `--grounder` value (comma-separated, none twice).
pub(super) fn grounder_names(list: &str) -> anyhow::Result<Vec<&str>> {
    let names: Vec<&str> = list.split(',').map(str::trim).collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            bail!("grounder '{n}' is named twice");
        }
    }
    Ok(names)
}

/// The grounders `names` names: `enc` is the rules grounder's encoder (needed when it is
/// named), `model` the lingo grounder's file (default [`default_model_path`]), `rules` its
/// placement rules ([`Lingo::with_rules`]).
pub(super) fn grounders<'a>(
    names: &[&str],
    enc: Option<&'a dyn TextEncoder>,
    model: Option<&std::path::Path>,
    rules: &PlacementOptions,
) -> anyhow::Result<Vec<Box<dyn Grounder + 'a>>> {
    let mut out: Vec<Box<dyn Grounder + 'a>> = Vec::new();
    for name in names {
        out.push(match *name {
            "oracle" => Box::new(Oracle),
            "rules" => Box::new(Rules::new(enc.context("the rules grounder's encoder")?)),
            "lingo" => {
                let path = model.map_or_else(default_model_path, std::path::Path::to_path_buf);
                Box::new(Lingo::load(&path)?.with_rules(rules))
            }
            other => bail!("unknown grounder '{other}'; known grounders: oracle, rules, lingo"),
        });
    }
    if model.is_some() && !names.contains(&"lingo") {
        bail!("--model is only used by --grounder lingo");
    }
    Ok(out)
}

/// The progress bar of a run of `total` groundings on stderr (hidden when `quiet` or when
/// stderr is not a terminal).
pub(super) fn progress(total: u64, quiet: bool) -> ProgressBar {
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:34} [{bar:40}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}
