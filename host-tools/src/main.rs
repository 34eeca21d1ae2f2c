//! The `lingo` command-line tool.

use std::process::ExitCode;

use clap::Parser;

/// lingo: language-conditioned grounding of space.
#[derive(Parser, Debug)]
#[command(name = "lingo", version, about)]
enum Cli {
    /// The benchmark suite: generate the paper's tasks, evaluate grounders.
    Bench(lingo_host_tools::bench::cli::BenchArgs),
    /// Text encoders: quality report, static-table distillation, one-off encoding.
    #[command(subcommand)]
    Encoders(lingo_host_tools::encoders::EncodersCommand),
    /// Parse an instruction (rules or llm parser), or report a parser's accuracy.
    Parse(ParseArgs),
    /// Ground an instruction in a scene file: the goal, and optionally JSON, a plot, checks.
    Ground(lingo_host_tools::ground::cli::GroundArgs),
    /// IPC clients of `lingo-runtime serve`: perceive, send, watch.
    #[command(flatten)]
    Ipc(lingo_host_tools::ipc::IpcCommand),
}

/// `lingo parse [--parser rules|llm] "INSTRUCTION" [--json]` or `lingo parse --accuracy [--n N]
/// [--paraphrases FILE [--paraphrases-n N]]`.
#[derive(clap::Args, Debug)]
struct ParseArgs {
    /// The instruction to parse.
    #[arg(required_unless_present = "accuracy")]
    instruction: Option<String>,
    /// The instruction parser (llm: the LINGO_LLM_* variables, docs/guides/parsing.md).
    #[arg(long, value_enum, default_value = "rules")]
    parser: lingo_host_tools::ground::cli::ParserKind,
    /// With --parser llm: how the reply is constrained, none|json_object|json_schema (default:
    /// $LINGO_LLM_RESPONSE_FORMAT, else none).
    #[arg(long, value_name = "FORMAT")]
    llm_response_format: Option<lingo_host_tools::parse::ResponseFormat>,
    /// Print the parse as JSON (the "parse" field of `lingo ground --json`).
    #[arg(long)]
    json: bool,
    /// Print the exact-match accuracy on every task's test split instead.
    #[arg(long, conflicts_with = "instruction")]
    accuracy: bool,
    /// With --accuracy: print each row's parse times (p50, p90, max) too (always with
    /// --parser llm).
    #[arg(long, requires = "accuracy")]
    timed: bool,
    /// With --accuracy: episodes per task (default: the suite's test-split sizes).
    #[arg(long, requires = "accuracy")]
    n: Option<u32>,
    /// With --accuracy: also score this paraphrase set (JSON Lines).
    #[arg(long, requires = "accuracy")]
    paraphrases: Option<std::path::PathBuf>,
    /// With --paraphrases: score only the set's first N instructions.
    #[arg(long, requires = "paraphrases")]
    paraphrases_n: Option<usize>,
}

/// Runs `lingo parse`.
fn parse_cmd(args: ParseArgs) -> anyhow::Result<()> {
    use lingo_host_tools::ground::cli::{ParserKind, parser};
    use lingo_host_tools::parse::{accuracy, check};
    let parser = parser(args.parser, args.llm_response_format)?;
    if args.accuracy {
        let mut scores = accuracy::score_suite(parser.as_ref(), args.n)?;
        let suite_rows = scores.len();
        if let Some(path) = &args.paraphrases {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
            let mut set = accuracy::read_paraphrases(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
            set.truncate(args.paraphrases_n.unwrap_or(usize::MAX));
            scores.push(accuracy::score_paraphrases(parser.as_ref(), "paraphrases", &set));
        }
        match args.parser {
            ParserKind::Rules | ParserKind::Auto if !args.timed => {
                print!("{}", accuracy::table(&scores))
            }
            _ => print!("{}", accuracy::timed_table(&scores, suite_rows)),
        }
        return Ok(());
    }
    let instruction = args.instruction.unwrap_or_default();
    let (p, parsed_by) = parser.parse_named(&instruction).map_err(|e| match &e {
        lingo_host_tools::parse::ParseError::Llm(l) if l.is_service_failure() => {
            lingo_host_tools::ground::failure(e)
        }
        _ => anyhow::Error::new(e),
    })?;
    // The check of meaning: an llm parse that disagrees with the rules parser is shown.
    let warning = match parsed_by {
        "llm" => check::disagreement(&instruction, &p),
        _ => None,
    };
    if args.json {
        let mut v = serde_json::to_value(&p).map_err(lingo_host_tools::ground::failure)?;
        if let Some(w) = &warning {
            // The parse stays the object `lingo ground --json` prints as "parse"; the warning
            // is one more key beside its three.
            v["warning"] = serde_json::Value::String(w.clone());
        }
        println!("{v}");
    } else {
        if let Some(w) = &warning {
            println!("warning: {w}");
        }
        println!("action: {}\nsource: {}", p.action, p.source);
        for r in &p.target {
            println!("target: {} ({})", r.reference, r.predicate);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    use lingo_host_tools::ground::exit;
    let cli = match lingo_runtime::cli::parse::<Cli>() {
        Ok(cli) => cli,
        Err(status) => return status,
    };
    match cli {
        Cli::Bench(args) => lingo_host_tools::bench::cli::run(args),
        Cli::Parse(args) => exit(parse_cmd(args)),
        Cli::Ground(args) => lingo_host_tools::ground::cli::run(args),
        Cli::Ipc(cmd) => lingo_host_tools::ipc::run(cmd),
        Cli::Encoders(cmd) => exit(lingo_host_tools::encoders::cli(cmd)),
    }
}
