//! The `lingo-runtime` daemon binary (`lingo-runtime serve`); the logic is in
//! `lingo_runtime::daemon` so that the integration tests run the same code.

fn main() -> std::process::ExitCode {
    lingo_runtime::daemon::main_from(std::env::args_os())
}
