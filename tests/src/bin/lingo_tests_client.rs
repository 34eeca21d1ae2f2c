//! `lingo perceive | send | watch` for the cross-process tests: the same subcommands and the
//! same `run` as the `lingo` binary, built in this package so that `cargo test` builds it and
//! the tests find it through `CARGO_BIN_EXE_lingo-tests-client`.

use clap::Parser;

/// The IPC subcommands of `lingo`.
#[derive(Parser, Debug)]
#[command(name = "lingo")]
struct Cli {
    #[command(subcommand)]
    command: lingo_host_tools::ipc::IpcCommand,
}

fn main() -> std::process::ExitCode {
    lingo_host_tools::ipc::run(Cli::parse().command)
}
