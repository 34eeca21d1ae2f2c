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
}

fn main() -> ExitCode {
    match Cli::try_parse() {
        Ok(cli) => match cli {
            Cli::Bench(args) => lingo_host_tools::bench::cli::run(args),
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
