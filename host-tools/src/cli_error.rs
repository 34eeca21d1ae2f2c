//! The one classification of every `lingo` subcommand's errors: bad input exits 2, a failure
//! of a service or the machine exits 1, a goal below the success probability asked for exits
//! 3, each with one `error: ...` line on stderr
//! (docs/guides/ground.md, "Exit status and errors").

use std::fmt;

use lingo_core::status::Class;

/// Why a `lingo` subcommand failed: the one classification of every subcommand's errors
/// (docs/guides/ground.md, "Exit status and errors"). Bad input is exit status 2; a failure of a
/// service or the machine (the estimator at run time, an LLM service, the daemon not answering
/// or failing, I/O on a file the user did not name) is 1.
///
/// `lingo ground` returns it directly; the subcommands that return `anyhow` errors tag their
/// failures with [`failure`] (or a `CliError` anywhere in the chain) and leave bad input
/// untagged: [`exit`] reads the first `CliError` in the chain, and an untagged error is bad
/// input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CliError {
    /// The scene, the instruction, a flag or a file given is unusable.
    BadInput(String),
    /// Something that is not the caller's input failed.
    Failure(String),
    /// A goal was found, but less likely to succeed than the caller asked (exit status 3).
    Unsure(String),
}

impl CliError {
    /// The status table's class of this error (`lingo_core::status`).
    pub fn class(&self) -> Class {
        match self {
            CliError::BadInput(_) => Class::BadInput,
            CliError::Failure(_) => Class::Failure,
            CliError::Unsure(_) => Class::Unsure,
        }
    }

    /// The process exit status for this error: its class's.
    pub fn exit_code(&self) -> u8 {
        self.class().exit_code()
    }

    /// Bad input, as one line.
    pub fn bad(e: impl fmt::Display) -> Self {
        CliError::BadInput(one_line(&e.to_string()))
    }

    /// A failure of a service or the machine, as one line.
    pub fn failure(e: impl fmt::Display) -> Self {
        CliError::Failure(one_line(&e.to_string()))
    }

    /// The class of an `anyhow` error: the first `CliError` in its chain decides; an error
    /// without one is bad input.
    pub fn class_of(e: &anyhow::Error) -> Class {
        e.chain()
            .find_map(|c| c.downcast_ref::<CliError>())
            .map_or(Class::BadInput, CliError::class)
    }

    /// The exit status of an `anyhow` error: its [`CliError::class_of`]'s (2 without a tag).
    pub fn status_of(e: &anyhow::Error) -> u8 {
        CliError::class_of(e).exit_code()
    }
}

/// Tags an error as a failure of a service or the machine (exit status 1), keeping its message
/// (with its causes): `.map_err(failure)?`.
pub fn failure(e: impl Into<anyhow::Error>) -> anyhow::Error {
    let e = e.into();
    anyhow::Error::new(CliError::failure(format!("{e:#}")))
}

/// A subcommand's result as its exit status: 0, or one `error: ...` line on stderr and
/// [`CliError::status_of`].
pub fn exit(result: anyhow::Result<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => lingo_runtime::cli::fail(CliError::class_of(&e), &format!("{e:#}")),
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::BadInput(m) | CliError::Failure(m) | CliError::Unsure(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CliError {}

/// Every message is printed as one line on stderr (the convention's, `lingo_runtime::cli`).
pub(crate) use lingo_runtime::cli::one_line;
