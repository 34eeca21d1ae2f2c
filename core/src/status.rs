//! The one status table: every outcome that any front end of lingo reports (the firmware wire
//! format, the C ABI, the daemon's IPC replies, the bridge, the command-line tools), each named
//! once with its class and its number in every interface that carries it
//! (docs/contracts/status-codes.md).
//!
//! The interfaces keep their own typed views, because each is a contract with its own width and
//! history: the wire format's one-byte [`crate::wire::ErrorCode`], lingo-runtime's `u32`
//! `ipc::ErrorCode`, lingo-core-ffi's `LingoStatus`, and the process exit status. Their numbers
//! are not written there: the wire and IPC enums take each discriminant from this table (a
//! status the table gives no number in that interface fails to compile), the C enum (whose
//! literal values cbindgen copies into the header) is checked against it at compile time, and
//! the command-line tools derive their exit status from the [`Class`]. Numbers are never
//! renumbered or reused: a new status is a new row.
//!
//! ```
//! use lingo_core::status::{Class, Status};
//!
//! assert_eq!(Status::NoFeasibleCell.wire_code(), Some(16));
//! assert_eq!(Status::NoFeasibleCell.c_status(), Some(16));
//! assert_eq!(Status::StaleScene.ipc_code(), Some(2));
//! assert_eq!(Status::from_ipc(2), Some(Status::StaleScene));
//! assert_eq!(Status::StaleScene.class(), Class::Failure);
//! assert_eq!(Status::StaleScene.exit_code(), 1);
//! assert_eq!(Status::InvalidRequest.exit_code(), 2);
//! assert_eq!(Status::InvalidRequest.name(), "invalid-request");
//! ```

use core::fmt;

/// What a status means for the caller, which decides a command-line tool's exit status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Class {
    /// The call succeeded (exit status 0).
    Success,
    /// The caller's input (a request, a scene, an instruction, a flag, a file) is unusable, or
    /// asks for something that cannot hold (exit status 2): the same input fails again.
    BadInput,
    /// A service, the machine, or a peer's state failed (exit status 1): the same input may
    /// succeed later (no scene yet, a stale scene, a bridge without an answer).
    Failure,
    /// The C interface was called wrongly (a pointer or a length); only the C ABI reports it
    /// (exit status 2 where a tool reports it at all).
    Misuse,
    /// A failure the code cannot name; never returned by a correct build (exit status 1).
    Internal,
    /// A goal was found, but its success probability is below what the caller asked for: ask
    /// before acting (exit status 3).
    Unsure,
}

impl Class {
    /// The process exit status of a command-line tool that ends with this class.
    pub const fn exit_code(self) -> u8 {
        match self {
            Class::Success => 0,
            Class::BadInput | Class::Misuse => 2,
            Class::Failure | Class::Internal => 1,
            Class::Unsure => 3,
        }
    }
}

/// Every status lingo reports, in any interface. The variant order is the table's row order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Status {
    /// Success.
    Ok,
    /// The combination has no relation step.
    NoSteps,
    /// A relation step has no component.
    EmptyStep,
    /// More than `MAX_STEPS` relation steps.
    TooManySteps,
    /// More than `MAX_COMPONENTS` components in one step.
    TooManyComponents,
    /// More than `MAX_OBJECTS` obstacles in the placement mask.
    TooManyObstacles,
    /// `top_k` is larger than `MAX_GOALS`.
    TooManyGoals,
    /// A number is NaN, infinite or out of its domain.
    InvalidValue,
    /// The grid has zero cells, too many cells, or a workspace without area.
    InvalidGrid,
    /// Every grid cell is masked out: the object fits nowhere.
    NoFeasibleCell,
    /// The density is zero on every allowed cell.
    ZeroDensity,
    /// The request bytes ended early.
    Truncated,
    /// The request bytes are not an encoding of a request.
    Malformed,
    /// The request's version byte is not the receiver's.
    VersionMismatch,
    /// Bytes were left after the request.
    TrailingBytes,
    /// The reply did not fit the caller's buffer.
    BufferTooSmall,
    /// The daemon has received no scene yet.
    NoScene,
    /// The latest scene is older than the staleness limit or the request's minimum sequence.
    StaleScene,
    /// The latest scene is malformed.
    InvalidScene,
    /// The scene's or the request's encoder id is not the model's.
    UnknownEncoder,
    /// The scene's or the request's dimension is not the model's.
    DimensionMismatch,
    /// The request is malformed.
    InvalidRequest,
    /// The request names a source id the scene does not have.
    UnknownSource,
    /// The estimator or the goal search failed.
    GroundingFailed,
    /// A label or phrase to embed is not usable text.
    InvalidText,
    /// A relation's predicate code is not one of lingo-core's.
    UnknownPredicate,
    /// The request names a source label no object of the scene matches.
    UnknownSourceLabel,
    /// The request names a source label that two or more objects match equally well.
    AmbiguousSourceLabel,
    /// A bridge could not carry the request to the daemon's host and back.
    BridgeFailed,
    /// A pointer that must not be NULL is NULL (C ABI).
    NullPointer,
    /// A pointer is not aligned for its type (C ABI).
    Misaligned,
    /// A length is larger than any object can be (C ABI).
    BadLength,
    /// A failure the code cannot name.
    Internal,
    // Appended (issue 38): the serial link's reports, then its host driver's errors.
    /// A serial frame's CRC does not match its bytes: bytes were changed, lost or glued on the
    /// way (serial link reports only).
    FrameCrc,
    /// A serial frame is not a COBS encoding, or too short to hold its CRC (serial link reports
    /// only).
    FrameEncoding,
    /// A serial frame ran past the largest frame before its delimiter (serial link reports
    /// only).
    FrameTooLong,
    /// The serial device (re)started; a request in flight was lost (its boot report).
    DeviceReset,
    /// The serial device's link could not be opened, or it broke (lingo-runtime's driver).
    DeviceUnreachable,
    /// The serial device gave no valid reply to a request within its timeout, every retry
    /// included (lingo-runtime's driver).
    DeviceTimeout,
    // Appended (issue 36): a goal the caller would not act on.
    /// The goal's success probability is below the least the caller asked for (`lingo ground
    /// --min-confidence`).
    LowConfidence,
}

/// One row of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Row {
    /// The status.
    pub status: Status,
    /// Its stable name in kebab case (what logs, JSON and the IPC descriptor show).
    pub name: &'static str,
    /// What it means for the caller.
    pub class: Class,
    /// The byte of the firmware wire format (docs/contracts/wire-format.md), if it has one.
    pub wire: Option<u8>,
    /// The `u32` of the daemon's replies (docs/contracts/ipc.md), if it has one.
    pub ipc: Option<u32>,
    /// The `int32_t` of the C ABI (docs/contracts/c-abi.md), if it has one.
    pub c: Option<i32>,
}

const fn row(
    status: Status,
    name: &'static str,
    class: Class,
    wire: Option<u8>,
    ipc: Option<u32>,
    c: Option<i32>,
) -> Row {
    Row { status, name, class, wire, ipc, c }
}

use Class::{BadInput, Failure, Misuse};

/// The wire bytes of the serial link's reports, `48..64` (half-open): a reply's error codes are
/// below them.
pub const SERIAL_WIRE_BYTES: (u8, u8) = (48, 64);

/// The table, one row per [`Status`] in variant order. Wire bytes 1..=47 are a `GoalReply`'s
/// error codes, 48..=63 the serial link's reports (`wire::serial`). The C ABI's codes 1..=47 are
/// the wire format's bytes (a C caller reads one table); 64 and up are misuse of the C call
/// itself.
pub const TABLE: [Row; 40] = [
    row(Status::Ok, "ok", Class::Success, None, Some(0), Some(0)),
    row(Status::NoSteps, "no-steps", BadInput, Some(1), None, Some(1)),
    row(Status::EmptyStep, "empty-step", BadInput, Some(2), None, Some(2)),
    row(Status::TooManySteps, "too-many-steps", BadInput, Some(3), None, Some(3)),
    row(Status::TooManyComponents, "too-many-components", BadInput, Some(4), None, Some(4)),
    row(Status::TooManyObstacles, "too-many-obstacles", BadInput, Some(5), None, Some(5)),
    row(Status::TooManyGoals, "too-many-goals", BadInput, Some(6), None, Some(6)),
    row(Status::InvalidValue, "invalid-value", BadInput, Some(7), None, Some(7)),
    row(Status::InvalidGrid, "invalid-grid", BadInput, Some(8), None, Some(8)),
    row(Status::NoFeasibleCell, "no-feasible-cell", BadInput, Some(16), None, Some(16)),
    row(Status::ZeroDensity, "zero-density", BadInput, Some(17), None, Some(17)),
    row(Status::Truncated, "truncated", BadInput, Some(32), None, Some(32)),
    row(Status::Malformed, "malformed", BadInput, Some(33), None, Some(33)),
    row(Status::VersionMismatch, "version-mismatch", BadInput, Some(34), None, Some(34)),
    row(Status::TrailingBytes, "trailing-bytes", BadInput, Some(35), None, Some(35)),
    row(Status::BufferTooSmall, "buffer-too-small", BadInput, Some(36), None, Some(36)),
    row(Status::NoScene, "no-scene", Failure, None, Some(1), None),
    row(Status::StaleScene, "stale-scene", Failure, None, Some(2), None),
    row(Status::InvalidScene, "invalid-scene", BadInput, None, Some(3), None),
    row(Status::UnknownEncoder, "unknown-encoder", BadInput, None, Some(4), None),
    row(Status::DimensionMismatch, "dimension-mismatch", BadInput, None, Some(5), None),
    row(Status::InvalidRequest, "invalid-request", BadInput, None, Some(6), None),
    row(Status::UnknownSource, "unknown-source", BadInput, None, Some(7), None),
    row(Status::GroundingFailed, "grounding-failed", Failure, None, Some(8), None),
    row(Status::InvalidText, "invalid-text", BadInput, None, Some(9), None),
    row(Status::UnknownPredicate, "unknown-predicate", BadInput, None, Some(10), None),
    row(Status::UnknownSourceLabel, "unknown-source-label", BadInput, None, Some(11), None),
    row(Status::AmbiguousSourceLabel, "ambiguous-source-label", BadInput, None, Some(12), None),
    row(Status::BridgeFailed, "bridge-failed", Failure, None, Some(13), None),
    row(Status::NullPointer, "null-pointer", Misuse, None, None, Some(64)),
    row(Status::Misaligned, "misaligned", Misuse, None, None, Some(65)),
    row(Status::BadLength, "bad-length", Misuse, None, None, Some(66)),
    row(Status::Internal, "internal", Class::Internal, None, None, Some(127)),
    row(Status::FrameCrc, "frame-crc", Failure, Some(48), None, None),
    row(Status::FrameEncoding, "frame-encoding", Failure, Some(49), None, None),
    row(Status::FrameTooLong, "frame-too-long", BadInput, Some(50), None, None),
    row(Status::DeviceReset, "device-reset", Failure, Some(51), None, None),
    row(Status::DeviceUnreachable, "device-unreachable", Failure, None, None, None),
    row(Status::DeviceTimeout, "device-timeout", Failure, None, None, None),
    row(Status::LowConfidence, "low-confidence", Class::Unsure, None, None, None),
];

// The table's invariants, checked when lingo-core compiles: rows in variant order, and no
// number used twice within one interface.
const _: () = {
    let mut i = 0;
    while i < TABLE.len() {
        assert!(TABLE[i].status as usize == i, "TABLE rows must follow the variant order");
        let mut j = i + 1;
        while j < TABLE.len() {
            let (a, b) = (TABLE[i], TABLE[j]);
            if let (Some(x), Some(y)) = (a.wire, b.wire) {
                assert!(x != y, "a wire byte is used twice");
            }
            if let (Some(x), Some(y)) = (a.ipc, b.ipc) {
                assert!(x != y, "an IPC code is used twice");
            }
            if let (Some(x), Some(y)) = (a.c, b.c) {
                assert!(x != y, "a C status is used twice");
            }
            j += 1;
        }
        i += 1;
    }
};

impl Status {
    /// This status's row of [`TABLE`].
    pub const fn row(self) -> &'static Row {
        &TABLE[self as usize]
    }

    /// The stable kebab-case name, e.g. `"stale-scene"`.
    pub const fn name(self) -> &'static str {
        self.row().name
    }

    /// What the status means for the caller.
    pub const fn class(self) -> Class {
        self.row().class
    }

    /// The exit status of a command-line tool that ends with this status.
    pub const fn exit_code(self) -> u8 {
        self.class().exit_code()
    }

    /// The wire format's byte, if the wire carries this status.
    pub const fn wire_code(self) -> Option<u8> {
        self.row().wire
    }

    /// The daemon's IPC code, if the IPC replies carry this status.
    pub const fn ipc_code(self) -> Option<u32> {
        self.row().ipc
    }

    /// The C ABI's status, if the C ABI returns this status.
    pub const fn c_status(self) -> Option<i32> {
        self.row().c
    }

    /// The wire byte of a status the wire carries; a compile error (in a constant) or a panic
    /// otherwise. The wire enum's discriminants are written with it.
    pub const fn wire_discriminant(self) -> u8 {
        match self.wire_code() {
            Some(b) => b,
            None => panic!("this status has no wire byte"),
        }
    }

    /// The IPC code of a status the IPC replies carry; a compile error (in a constant) or a
    /// panic otherwise. lingo-runtime's `ipc::ErrorCode` discriminants are written with it.
    pub const fn ipc_discriminant(self) -> u32 {
        match self.ipc_code() {
            Some(c) => c,
            None => panic!("this status has no IPC code"),
        }
    }

    /// The status whose wire byte is `byte`.
    pub const fn from_wire(byte: u8) -> Option<Status> {
        let mut i = 0;
        while i < TABLE.len() {
            if let Some(b) = TABLE[i].wire
                && b == byte
            {
                return Some(TABLE[i].status);
            }
            i += 1;
        }
        None
    }

    /// The status whose IPC code is `code`.
    pub const fn from_ipc(code: u32) -> Option<Status> {
        let mut i = 0;
        while i < TABLE.len() {
            if let Some(c) = TABLE[i].ipc
                && c == code
            {
                return Some(TABLE[i].status);
            }
            i += 1;
        }
        None
    }

    /// The status whose C ABI value is `status`.
    pub const fn from_c(status: i32) -> Option<Status> {
        let mut i = 0;
        while i < TABLE.len() {
            if let Some(c) = TABLE[i].c
                && c == status
            {
                return Some(TABLE[i].status);
            }
            i += 1;
        }
        None
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_kebab_case() {
        for (i, a) in TABLE.iter().enumerate() {
            assert!(
                a.name.bytes().all(|b| b.is_ascii_lowercase() || b == b'-'),
                "{:?}: {}",
                a.status,
                a.name
            );
            for b in &TABLE[i + 1..] {
                assert_ne!(a.name, b.name);
            }
        }
    }

    #[test]
    fn lookups_invert_the_table() {
        for r in &TABLE {
            if let Some(b) = r.wire {
                assert_eq!(Status::from_wire(b), Some(r.status));
            }
            if let Some(c) = r.ipc {
                assert_eq!(Status::from_ipc(c), Some(r.status));
            }
            if let Some(c) = r.c {
                assert_eq!(Status::from_c(c), Some(r.status));
            }
        }
        assert_eq!(Status::from_wire(0), None);
        assert_eq!(Status::from_ipc(14), None);
        assert_eq!(Status::from_c(-1), None);
    }

    #[test]
    fn the_c_abi_reads_the_wire_table() {
        // Codes 1..=47 of the C ABI are the wire bytes with the same meaning; the serial link's
        // bytes (48..=63) are not the C ABI's, which reads no frames.
        for r in &TABLE {
            if let Some(b) = r.wire {
                let want = (b < SERIAL_WIRE_BYTES.0).then_some(i32::from(b));
                assert_eq!(r.c, want, "{:?}", r.status);
                assert!(b < SERIAL_WIRE_BYTES.1, "{:?}: wire bytes stop at 63", r.status);
            }
            if let Some(c) = r.c
                && (1..=47).contains(&c)
            {
                assert_eq!(r.wire, Some(c as u8), "{:?}", r.status);
            }
        }
    }

    #[test]
    fn exit_codes_follow_the_class() {
        assert_eq!(Status::Ok.exit_code(), 0);
        assert_eq!(Status::NoScene.exit_code(), 1);
        assert_eq!(Status::GroundingFailed.exit_code(), 1);
        assert_eq!(Status::BridgeFailed.exit_code(), 1);
        assert_eq!(Status::AmbiguousSourceLabel.exit_code(), 2);
        assert_eq!(Status::NoFeasibleCell.exit_code(), 2);
        assert_eq!(Status::NullPointer.exit_code(), 2);
        assert_eq!(Status::Internal.exit_code(), 1);
    }
}
