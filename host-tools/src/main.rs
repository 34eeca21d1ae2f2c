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
    /// Parse an instruction with the rules parser, or report its accuracy.
    Parse(ParseArgs),
    /// Ground an instruction in a scene file: the goal, and optionally JSON, a plot, checks.
    Ground(lingo_host_tools::ground::cli::GroundArgs),
    /// IPC clients of `lingo-runtime serve`: perceive, send, watch.
    #[command(flatten)]
    Ipc(lingo_host_tools::ipc::IpcCommand),
}

/// `lingo parse "INSTRUCTION" [--json]` or `lingo parse --accuracy [--n N] [--paraphrases FILE]`.
#[derive(clap::Args, Debug)]
struct ParseArgs {
    /// The instruction to parse.
    #[arg(required_unless_present = "accuracy")]
    instruction: Option<String>,
    /// Print the parse as JSON (the "parse" field of `lingo ground --json`).
    #[arg(long)]
    json: bool,
    /// Print the exact-match accuracy on every task's test split instead.
    #[arg(long, conflicts_with = "instruction")]
    accuracy: bool,
    /// With --accuracy: episodes per task (default: the suite's test-split sizes).
    #[arg(long, requires = "accuracy")]
    n: Option<u32>,
    /// With --accuracy: also score this paraphrase set (JSON Lines).
    #[arg(long, requires = "accuracy")]
    paraphrases: Option<std::path::PathBuf>,
}

/// Runs `lingo parse`.
fn parse_cmd(args: ParseArgs) -> anyhow::Result<()> {
    use lingo_host_tools::parse::{Parser as _, RulesParser, accuracy};
    let parser = RulesParser;
    if args.accuracy {
        let mut scores = accuracy::score_suite(&parser, args.n)?;
        if let Some(path) = &args.paraphrases {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
            let set = accuracy::read_paraphrases(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
            scores.push(accuracy::score_paraphrases(&parser, "paraphrases", &set));
        }
        print!("{}", accuracy::table(&scores));
        return Ok(());
    }
    let instruction = args.instruction.unwrap_or_default();
    let p = parser.parse(&instruction)?;
    if args.json {
        println!("{}", serde_json::to_string(&p)?);
    } else {
        println!("action: {}\nsource: {}", p.action, p.source);
        for r in &p.target {
            println!("target: {} ({})", r.reference, r.predicate);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match Cli::try_parse() {
        Ok(cli) => match cli {
            Cli::Bench(args) => lingo_host_tools::bench::cli::run(args),
            Cli::Parse(args) => match parse_cmd(args) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(2)
                }
            },
            Cli::Ground(args) => lingo_host_tools::ground::cli::run(args),
            Cli::Ipc(cmd) => lingo_host_tools::ipc::run(cmd),
            Cli::Encoders(cmd) => match lingo_host_tools::encoders::cli(cmd) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(2)
                }
            },
        },
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            ExitCode::from(code)
        }
    }
}
