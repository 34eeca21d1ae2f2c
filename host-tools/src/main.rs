//! The `lingo` command-line tool.

use std::process::ExitCode;

use clap::Parser;

/// lingo: language-conditioned grounding of space.
#[derive(Parser, Debug)]
#[command(name = "lingo", version, about)]
enum Cli {
    /// Text encoders: quality report, static-table distillation, one-off encoding.
    #[command(subcommand)]
    Encoders(lingo_host_tools::encoders::EncodersCommand),
}

fn main() -> ExitCode {
    match Cli::try_parse() {
        Ok(cli) => {
            let result = match cli {
                Cli::Encoders(cmd) => lingo_host_tools::encoders::cli(cmd),
            };
            match result {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            ExitCode::from(code)
        }
    }
}
