//! The `lingo` command-line tool.

use std::process::ExitCode;

use clap::Parser;

/// lingo: language-conditioned grounding of space.
#[derive(Parser, Debug)]
#[command(name = "lingo", version, about)]
enum Cli {}

fn main() -> ExitCode {
    match Cli::try_parse() {
        Ok(cli) => match cli {},
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            ExitCode::from(code)
        }
    }
}
