//! Why the node answers a scene or a request with a status instead of a goal: one status of
//! lingo-core's table (docs/contracts/status-codes.md), the same codes the daemon replies with,
//! and a reason in words.

use lingo_core::status::Status;

/// A status other than ok, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}: {reason}", status.name())]
pub struct Refusal {
    /// The status (its IPC code is what the status message carries).
    pub status: Status,
    /// What was wrong, in words, naming the field.
    pub reason: String,
}

impl Refusal {
    /// A refusal with `status` for `reason`.
    pub fn new(status: Status, reason: impl Into<String>) -> Self {
        Refusal { status, reason: reason.into() }
    }

    /// An invalid scene.
    pub fn scene(reason: impl Into<String>) -> Self {
        Refusal::new(Status::InvalidScene, reason)
    }

    /// An invalid request.
    pub fn request(reason: impl Into<String>) -> Self {
        Refusal::new(Status::InvalidRequest, reason)
    }

    /// The daemon's code for the status (every status the node reports has one).
    pub fn code(&self) -> u32 {
        self.status.ipc_code().unwrap_or(u32::MAX)
    }
}
