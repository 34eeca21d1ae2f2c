//! The `lingo-runtime` daemon for the cross-process tests: the same `main` as
//! runtime/src/bin/lingo-runtime.rs, built in this package so that `cargo test` builds it and
//! the tests find it through `CARGO_BIN_EXE_lingo-tests-daemon`.

fn main() -> std::process::ExitCode {
    lingo_runtime::daemon::main_from(std::env::args_os())
}
