//! The `lingo ground` command line: flags, the order of the checks, and the text and JSON
//! output (docs/guides/ground.md).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use serde::Serialize;

use super::explain::{self, Candidate};
use super::model;
use super::resolve::NoMatch;
use super::resolve::{DEFAULT_MIN_SIMILARITY, ObjectMatch};
use super::skills::{SkillMatch, SkillSet};
use super::{GroundError, Grounded, Refusal, StepInfo, Timings, ground, plot};
use crate::parse::{LlmParser, Parse, ParseError, Parser, ResponseFormat, RulesParser, check};
use crate::scene_file::SceneFile;
use lingo_runtime::pipeline::PickRecord;

/// Which parser reads the instruction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ParserKind {
    /// The rules parser first, the llm parser only when the rules refuse and
    /// LINGO_LLM_BASE_URL is set (default; without it, the rules parser alone).
    Auto,
    /// The offline rules parser.
    Rules,
    /// An OpenAI-compatible chat-completions service (LINGO_LLM_* variables).
    Llm,
}

/// The parser `kind` names, the llm one with `format` over `LINGO_LLM_RESPONSE_FORMAT`.
pub fn parser(
    kind: ParserKind,
    format: Option<ResponseFormat>,
) -> Result<Box<dyn Parser + Sync>, crate::parse::LlmError> {
    Ok(match kind {
        ParserKind::Rules => Box::new(RulesParser),
        ParserKind::Llm => Box::new(llm_parser(format)?),
        ParserKind::Auto => {
            let configured =
                std::env::var(crate::parse::llm::ENV_BASE_URL).is_ok_and(|v| !v.trim().is_empty());
            let llm = if configured { Some(llm_parser(format)?) } else { None };
            Box::new(crate::parse::AutoParser::new(llm))
        }
    })
}

/// `lingo ground --scene FILE [--model ONNX] [--parser auto|rules|llm] [--json] [--plot PNG]
/// [--explain] "INSTRUCTION"`.
#[derive(clap::Args, Debug)]
pub struct GroundArgs {
    /// The scene file (docs/contracts/scene-file.md).
    #[arg(long)]
    pub scene: PathBuf,
    /// The estimator (default: $LINGO_MODEL, else models/lingo-default.onnx).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The instruction parser (auto: rules, then llm when the rules refuse and a service is
    /// configured).
    #[arg(long, value_enum, default_value = "auto")]
    pub parser: ParserKind,
    /// With --parser llm: how the reply is constrained, none|json_object|json_schema (default:
    /// $LINGO_LLM_RESPONSE_FORMAT, else none; docs/guides/parsing.md).
    #[arg(long, value_name = "FORMAT")]
    pub llm_response_format: Option<ResponseFormat>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write a PNG of the distribution, the objects and the candidates.
    #[arg(long, value_name = "PNG")]
    pub plot: Option<PathBuf>,
    /// Check every relation at the goal and each candidate with lingo-core's checkers.
    #[arg(long)]
    pub explain: bool,
    /// Refuse a goal whose success probability (the model's `<stem>.confidence.json`) is
    /// below P, 0 to 1, with exit status 3: ask before acting.
    #[arg(long, value_name = "P", value_parser = parse_probability)]
    pub min_confidence: Option<f32>,
    /// A skill-set file (default: the built-in set of docs/guides/ground.md).
    #[arg(long, value_name = "FILE")]
    pub skills: Option<PathBuf>,
    /// Least cosine similarity between a phrase and an object label.
    #[arg(long, default_value_t = DEFAULT_MIN_SIMILARITY)]
    pub min_similarity: f32,
    /// Take the nearest object even when a colour word or head noun of the phrase contradicts
    /// its label, and ground a reference that names no object (the behaviour before "absent
    /// means no"; docs/guides/ground.md).
    #[arg(long)]
    pub nearest: bool,
    /// Ranked candidates to report (0 ..= 8).
    #[arg(long, default_value_t = 3)]
    pub top_k: usize,
    /// Grid columns and rows over the workspace, "NXxNY" (default: chosen from --cell-size).
    #[arg(long, value_name = "NXxNY", value_parser = parse_grid, conflicts_with = "cell_size")]
    pub grid: Option<(u16, u16)>,
    /// Largest cell side, metres (default 0.0015625: 640x320 on the default workspace; at most
    /// 2^20 cells, beyond which the cells grow).
    #[arg(long, value_name = "METRES")]
    pub cell_size: Option<f32>,
    /// The instruction.
    pub instruction: String,
}

/// `--grid NXxNY`: two positive cell counts.
/// `--min-confidence`: a goal below it is refused (exit 3); without a success probability
/// (no confidence file beside the model, or `--top-k 0`) the flag is bad input.
fn min_confidence(args: &GroundArgs, g: &Grounded, path: &std::path::Path) -> Result<(), Refusal> {
    let Some(min_confidence) = args.min_confidence else { return Ok(()) };
    match g.confidence {
        None => Err(GroundError::bad(format!(
            "--min-confidence needs the goal's success probability: {} has no {} beside it \
             (fit one with `lingo bench confidence --fit`), or --top-k is 0",
            path.display(),
            lingo_runtime::pipeline::confidence_path(path)
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        ))
        .into()),
        Some(confidence) if confidence < min_confidence => {
            Err(Refusal::LowConfidence { confidence, min_confidence })
        }
        Some(_) => Ok(()),
    }
}

/// A probability of the command line: a finite number from 0 to 1.
fn parse_probability(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(format!("{s:?} is not a probability from 0 to 1")),
    }
}

fn parse_grid(s: &str) -> Result<(u16, u16), String> {
    let (x, y) =
        s.split_once(['x', 'X']).ok_or_else(|| format!("{s:?} is not NXxNY, e.g. 640x320"))?;
    let n = |v: &str| v.trim().parse::<u16>().ok().filter(|&n| n > 0);
    match (n(x), n(y)) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(format!("{s:?}: both cell counts must be whole numbers from 1 to 65535")),
    }
}

/// A ranked candidate in the JSON output.
#[derive(Serialize)]
struct RankedOut {
    point: [f32; 2],
    log_density: f32,
    mass_share: f32,
}

/// A relation and the object its reference names.
#[derive(Serialize)]
struct ReferenceOut<'a> {
    predicate: lingo_core::Predicate,
    #[serde(skip_serializing_if = "Option::is_none")]
    distance: Option<crate::parse::Distance>,
    #[serde(flatten)]
    object: &'a ObjectMatch,
}

#[derive(Serialize)]
struct MaskOut<'a> {
    footprint: [f32; 2],
    keep_inside: bool,
    obstacles: &'a [u32],
}

/// The grid searched (docs/guides/ground.md, "Grid and resolution").
#[derive(Serialize)]
struct GridOut {
    cells: [u16; 2],
    cell_size: [f32; 2],
    coarse: bool,
}

#[derive(Serialize)]
struct ModelOut<'a> {
    path: String,
    encoder: &'a str,
    /// The calibration's factors other than 1 (pipeline rule 7), or `none`.
    calibration: String,
}

/// The JSON object `--json` prints.
#[derive(Serialize)]
struct Report<'a> {
    goal: [f32; 2],
    parse: &'a Parse,
    parser: &'static str,
    /// The check of meaning: an llm parse that disagrees with the rules parser.
    #[serde(skip_serializing_if = "Option::is_none")]
    parse_warning: Option<String>,
    skill: &'a SkillMatch,
    source: Option<&'a ObjectMatch>,
    references: Vec<ReferenceOut<'a>>,
    /// The picks among same-named objects: the objects each phrase named and those kept.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    picks: &'a [PickRecord],
    /// Duplicate boxes merged before grounding (pipeline rule 1).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    merged: &'a [lingo_runtime::pipeline::Merged],
    log_density: f32,
    entropy: Option<f32>,
    /// The probability that the goal satisfies the instruction (no confidence file: absent).
    #[serde(skip_serializing_if = "Option::is_none")]
    confidence: Option<f32>,
    top_k: Vec<RankedOut>,
    mask: MaskOut<'a>,
    grid: GridOut,
    warnings: Vec<String>,
    steps: &'a [StepInfo],
    model: ModelOut<'a>,
    timings_ms: &'a Timings,
    #[serde(skip_serializing_if = "Option::is_none")]
    explain: Option<&'a [Candidate]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    plot: Option<String>,
}

/// The JSON object `--json` prints when a phrase names no object (exit 2): the refusal and
/// the nearest objects with their similarities and why each was not taken.
#[derive(Serialize)]
struct RefusalOut<'a> {
    refused: &'a NoMatch,
    message: String,
}

/// Runs `lingo ground` and returns its exit status; errors are one line on stderr (with
/// `--json`, a phrase that names no object is also a JSON object on stdout).
pub fn run(args: GroundArgs) -> ExitCode {
    match execute(&args) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(r) => {
            if let (Refusal::NoMatch(m), true) = (&r, args.json) {
                let out = RefusalOut { refused: m, message: m.to_string() };
                if let Ok(text) = serde_json::to_string(&out) {
                    println!("{text}");
                }
            }
            if let (Refusal::LowConfidence { confidence, min_confidence }, true) = (&r, args.json) {
                let out = serde_json::json!({
                    "low_confidence": {"confidence": confidence, "min_confidence": min_confidence},
                    "message": r.to_string(),
                });
                println!("{out}");
            }
            let e = GroundError::from(r);
            lingo_runtime::cli::fail(e.class(), &e)
        }
    }
}

/// Parser errors: the service failing is not bad input, anything else about the instruction
/// or the reply is.
fn parse_error(e: ParseError) -> GroundError {
    match &e {
        ParseError::Llm(l) if l.is_service_failure() => GroundError::failure(e),
        ParseError::Both { llm, .. } if matches!(&**llm, ParseError::Llm(l) if l.is_service_failure()) => {
            GroundError::failure(e)
        }
        _ => GroundError::bad(e),
    }
}

/// The `llm` parser from the environment, with `--llm-response-format` over
/// `LINGO_LLM_RESPONSE_FORMAT`.
pub fn llm_parser(format: Option<ResponseFormat>) -> Result<LlmParser, crate::parse::LlmError> {
    let mut config = crate::parse::LlmConfig::from_env()?;
    if let Some(f) = format {
        config.response_format = f;
    }
    Ok(LlmParser::new(config))
}

/// Everything `lingo ground` prints on success.
fn execute(args: &GroundArgs) -> Result<String, Refusal> {
    let start = Instant::now();
    let scene = SceneFile::read(&args.scene).map_err(|e| GroundError::bad(format!("{e:#}")))?;
    let skills = match &args.skills {
        Some(p) => SkillSet::read(p).map_err(|e| GroundError::bad(format!("{e:#}")))?,
        None => SkillSet::default(),
    };
    if !(args.min_similarity.is_finite() && (-1.0..=1.0).contains(&args.min_similarity)) {
        return Err(GroundError::bad(format!(
            "--min-similarity {} is not a cosine similarity in [-1, 1]",
            args.min_similarity
        ))
        .into());
    }
    if args.top_k > lingo_core::MAX_GOALS {
        return Err(GroundError::bad(format!(
            "--top-k {} is more than {}",
            args.top_k,
            lingo_core::MAX_GOALS
        ))
        .into());
    }
    let parse_start = Instant::now();
    let parser = parser(args.parser, args.llm_response_format).map_err(GroundError::bad)?;
    let (parse, parsed_by) = parser.parse_named(&args.instruction).map_err(parse_error)?;
    // The check of meaning: an llm parse that disagrees with the rules parser is shown.
    let parse_warning = match parsed_by {
        "llm" => check::disagreement(&args.instruction, &parse),
        _ => None,
    };
    let parse_ms = parse_start.elapsed().as_secs_f64() * 1e3;

    let path = model::model_path(args.model.as_deref());
    let loaded = model::load(&path).map_err(|e| GroundError::bad(format!("{e:#}")))?;
    let config = lingo_runtime::PlacementOptions {
        min_similarity: args.min_similarity,
        nearest: args.nearest,
        top_k: args.top_k,
        grid: match (args.grid, args.cell_size) {
            (Some((x, y)), _) => lingo_runtime::Resolution::Cells(x, y),
            (None, Some(c)) => lingo_runtime::Resolution::CellSize(c),
            (None, None) => lingo_runtime::Resolution::default(),
        },
        ..lingo_runtime::PlacementOptions::default()
    };
    let mut g = ground(&loaded, &scene, parse, &skills, &config)?;
    min_confidence(args, &g, &path)?;
    g.timings.parse = parse_ms;
    g.timings.load = loaded.load_time().as_secs_f64() * 1e3;
    let candidates = if args.explain {
        Some(explain::explain(&scene, &g).map_err(GroundError::failure)?)
    } else {
        None
    };
    if let Some(p) = &args.plot {
        plot::write(p, &scene, &args.instruction, &g)
            .map_err(|e| GroundError::bad(format!("{e:#}")))?;
    }
    g.timings.total = start.elapsed().as_secs_f64() * 1e3;
    if args.json {
        let mut report = report(&g, parsed_by, &loaded, &path, candidates.as_deref(), args);
        report.parse_warning = parse_warning;
        let text = serde_json::to_string(&report).map_err(GroundError::failure)?;
        Ok(format!("{text}\n"))
    } else {
        let out = text(&g, parsed_by, candidates.as_deref(), args);
        Ok(match parse_warning {
            Some(w) => format!("warning: {w}\n{out}"),
            None => out,
        })
    }
}

fn report<'a>(
    g: &'a Grounded,
    parser: &'static str,
    loaded: &'a lingo_runtime::Pipeline,
    path: &std::path::Path,
    candidates: Option<&'a [Candidate]>,
    args: &GroundArgs,
) -> Report<'a> {
    let goal = g.grounding.goal;
    Report {
        goal: [goal.point.x, goal.point.y],
        parse: &g.parse,
        parser,
        parse_warning: None,
        skill: &g.skill,
        source: g.source.as_ref(),
        references: g
            .relations
            .iter()
            .zip(&g.references)
            .map(|(r, object)| ReferenceOut {
                predicate: r.predicate,
                distance: r.distance,
                object,
            })
            .collect(),
        picks: &g.picks,
        log_density: goal.log_density,
        entropy: g.grounding.entropy,
        confidence: g.confidence,
        top_k: g
            .grounding
            .alternatives
            .iter()
            .map(|r| RankedOut {
                point: [r.goal.point.x, r.goal.point.y],
                log_density: r.goal.log_density,
                mass_share: r.mass_share,
            })
            .collect(),
        mask: MaskOut {
            footprint: [g.mask.footprint().x, g.mask.footprint().y],
            keep_inside: g.mask.keep_inside(),
            obstacles: &g.obstacles,
        },
        grid: GridOut {
            cells: [g.resolution.cells.0, g.resolution.cells.1],
            cell_size: g.resolution.cell_size,
            coarse: g.resolution.coarse,
        },
        warnings: lingo_runtime::pipeline::resolution::warning(&g.resolution).into_iter().collect(),
        steps: &g.steps,
        model: ModelOut {
            path: path.display().to_string(),
            encoder: loaded.encoder().id(),
            calibration: loaded.calibration().summary(),
        },
        timings_ms: &g.timings,
        merged: &g.merged,
        explain: candidates,
        plot: args.plot.as_ref().map(|p| p.display().to_string()),
    }
}

/// How a phrase that is not its label's own text matched: " (the lexicon's links; similarity)".
fn how(m: &ObjectMatch) -> String {
    if m.phrase.trim().eq_ignore_ascii_case(&m.label) {
        String::new()
    } else {
        format!(" ({})", m.how())
    }
}

fn text(g: &Grounded, parser: &str, candidates: Option<&[Candidate]>, args: &GroundArgs) -> String {
    let goal = g.grounding.goal.point;
    let mut out = format!("goal: ({:.4}, {:.4}) m\n", goal.x, goal.y);
    if let Some(w) = lingo_runtime::pipeline::resolution::warning(&g.resolution) {
        out.push_str(&format!("warning: {w}\n"));
    }
    let relations: Vec<String> = g
        .relations
        .iter()
        .zip(&g.references)
        .map(|(r, m)| {
            let d = match r.distance {
                Some(d) if d.ring => format!(" {} m from", d.metres),
                Some(d) => format!(" {} m", d.metres),
                None => String::new(),
            };
            format!("{}{d} {:?} -> #{} {:?}{}", r.predicate, r.reference, m.id, m.label, how(m))
        })
        .collect();
    let source = match &g.source {
        Some(s) => format!("{:?} -> #{} {:?}{}", s.phrase, s.id, s.label, how(s)),
        None => "robot".to_string(),
    };
    out.push_str(&format!(
        "parse ({parser}): {} {source}; {}\n",
        g.parse.action,
        relations.join("; ")
    ));
    out.push_str(&format!(
        "skill: {} (via {:?}, similarity {:.2})\n",
        g.skill.name, g.skill.phrase, g.skill.similarity
    ));
    let ranked: Vec<String> = g
        .grounding
        .alternatives
        .iter()
        .map(|r| format!("({:.4}, {:.4}) {:.3}", r.goal.point.x, r.goal.point.y, r.mass_share))
        .collect();
    if !ranked.is_empty() {
        out.push_str(&format!("top-{}: {}\n", ranked.len(), ranked.join(", ")));
    }
    if let Some(h) = g.grounding.entropy {
        out.push_str(&format!("entropy: {h:.3} nats\n"));
    }
    if let Some(c) = g.confidence {
        out.push_str(&format!(
            "confidence: {c:.3} (the probability that the goal satisfies the instruction)\n"
        ));
    }
    if let Some(c) = candidates {
        out.push_str(&explain::table(c));
    }
    if let Some(p) = &args.plot {
        out.push_str(&format!("plot: {}\n", p.display()));
    }
    out
}
