//! The stable one-byte error codes a reply carries, and the mapping of every core error to one.
//!
//! The numbers are part of the wire contract (docs/contracts/wire-format.md) and come from the one
//! status table ([`crate::status`]): a code is never renumbered or reused; a new one needs a new
//! wire version.

use crate::error::{ArgmaxError, MixtureError, WireError};
use crate::mixture::{MAX_COMPONENTS, MAX_STEPS};
use crate::status::Status;

// The mapping of a capacity error tells steps from components by the capacity alone.
const _: () = assert!(MAX_COMPONENTS != MAX_STEPS);

/// Why a request got no answer, as one stable byte on the wire.
///
/// Codes 1..=15 name a rejected request value, 16..=31 a computation with no goal, 32..=47 a
/// request whose bytes could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(into = "u8", try_from = "u8")]
#[repr(u8)]
#[non_exhaustive]
pub enum ErrorCode {
    /// The combination has no relation step.
    NoSteps = Status::NoSteps.wire_discriminant(),
    /// A relation step has no component.
    EmptyStep = Status::EmptyStep.wire_discriminant(),
    /// More than `MAX_STEPS` relation steps.
    TooManySteps = Status::TooManySteps.wire_discriminant(),
    /// More than `MAX_COMPONENTS` components in one step.
    TooManyComponents = Status::TooManyComponents.wire_discriminant(),
    /// More than `MAX_OBJECTS` obstacles in the placement mask.
    TooManyObstacles = Status::TooManyObstacles.wire_discriminant(),
    /// `top_k` is larger than `MAX_GOALS`.
    TooManyGoals = Status::TooManyGoals.wire_discriminant(),
    /// A number is NaN, infinite or out of its domain (a spread <= 0, a negative kappa,
    /// separation or footprint, an inverted box).
    InvalidValue = Status::InvalidValue.wire_discriminant(),
    /// The grid has zero cells, too many cells, or a workspace without area.
    InvalidGrid = Status::InvalidGrid.wire_discriminant(),
    /// Every grid cell is masked out: the object fits nowhere.
    NoFeasibleCell = Status::NoFeasibleCell.wire_discriminant(),
    /// The density is zero (log-density -inf) on every allowed cell.
    ZeroDensity = Status::ZeroDensity.wire_discriminant(),
    /// The request bytes ended early.
    Truncated = Status::Truncated.wire_discriminant(),
    /// The request bytes are not a postcard encoding of a request.
    Malformed = Status::Malformed.wire_discriminant(),
    /// The request's version byte is not this firmware's `WIRE_VERSION`.
    VersionMismatch = Status::VersionMismatch.wire_discriminant(),
    /// Bytes were left after the request.
    TrailingBytes = Status::TrailingBytes.wire_discriminant(),
    /// The reply did not fit the responder's buffer (never happens with `MAX_REPLY_BYTES`).
    BufferTooSmall = Status::BufferTooSmall.wire_discriminant(),
}

impl ErrorCode {
    /// Every code, in numeric order.
    pub const ALL: [ErrorCode; 15] = [
        ErrorCode::NoSteps,
        ErrorCode::EmptyStep,
        ErrorCode::TooManySteps,
        ErrorCode::TooManyComponents,
        ErrorCode::TooManyObstacles,
        ErrorCode::TooManyGoals,
        ErrorCode::InvalidValue,
        ErrorCode::InvalidGrid,
        ErrorCode::NoFeasibleCell,
        ErrorCode::ZeroDensity,
        ErrorCode::Truncated,
        ErrorCode::Malformed,
        ErrorCode::VersionMismatch,
        ErrorCode::TrailingBytes,
        ErrorCode::BufferTooSmall,
    ];

    /// The byte on the wire.
    pub const fn as_u8(self) -> u8 {
        self as u8
    }

    /// The code for `byte`, if this version defines one.
    pub fn from_u8(byte: u8) -> Option<ErrorCode> {
        ErrorCode::ALL.iter().copied().find(|c| c.as_u8() == byte)
    }

    /// The code's row in the one status table (its name, class and other interfaces' numbers).
    pub const fn status(self) -> Status {
        match Status::from_wire(self as u8) {
            Some(s) => s,
            None => panic!("every wire code has a row in the status table"),
        }
    }
}

impl From<ErrorCode> for u8 {
    fn from(c: ErrorCode) -> u8 {
        c.as_u8()
    }
}

impl TryFrom<u8> for ErrorCode {
    type Error = WireError;
    fn try_from(byte: u8) -> Result<Self, WireError> {
        ErrorCode::from_u8(byte).ok_or(WireError::UnknownErrorCode(byte))
    }
}

impl From<MixtureError> for ErrorCode {
    fn from(e: MixtureError) -> Self {
        match e {
            MixtureError::CapacityExceeded { capacity } if capacity == MAX_COMPONENTS => {
                ErrorCode::TooManyComponents
            }
            MixtureError::CapacityExceeded { .. } => ErrorCode::TooManySteps,
            MixtureError::EmptyMixture { .. } => ErrorCode::EmptyStep,
            MixtureError::NoSteps => ErrorCode::NoSteps,
            MixtureError::Value(_) => ErrorCode::InvalidValue,
        }
    }
}

impl From<ArgmaxError> for ErrorCode {
    fn from(e: ArgmaxError) -> Self {
        match e {
            ArgmaxError::Mixture(m) => m.into(),
            ArgmaxError::NoFeasibleCell => ErrorCode::NoFeasibleCell,
            ArgmaxError::ZeroDensity => ErrorCode::ZeroDensity,
            ArgmaxError::Value(_) => ErrorCode::InvalidValue,
            // `top_k` is the only computation with a capacity of its own: its number of goals.
            ArgmaxError::CapacityExceeded { .. } => ErrorCode::TooManyGoals,
        }
    }
}

impl From<WireError> for ErrorCode {
    fn from(e: WireError) -> Self {
        match e {
            WireError::BufferTooSmall => ErrorCode::BufferTooSmall,
            WireError::Truncated => ErrorCode::Truncated,
            // A reply's own defects cannot arise while decoding a request; they count as
            // malformed bytes should a reply ever be sent where a request is expected.
            WireError::Malformed(_)
            | WireError::UnknownErrorCode(_)
            | WireError::InvalidReply(_) => ErrorCode::Malformed,
            WireError::Version { .. } => ErrorCode::VersionMismatch,
            WireError::TrailingBytes { .. } => ErrorCode::TrailingBytes,
            WireError::Invalid(_) => ErrorCode::InvalidValue,
            WireError::Grid(_) => ErrorCode::InvalidGrid,
            WireError::Mixture(m) => m.into(),
            WireError::TooManyObstacles => ErrorCode::TooManyObstacles,
            WireError::TooManyGoals => ErrorCode::TooManyGoals,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{Field, GridError, ValueError};

    #[test]
    fn all_is_every_wire_row_of_the_status_table() {
        // The serial link's bytes (48..=63) are its reports', not a reply's.
        let serial = crate::status::SERIAL_WIRE_BYTES.0;
        let rows: heapless::Vec<u8, 64> =
            crate::status::TABLE.iter().filter_map(|r| r.wire).filter(|&b| b < serial).collect();
        let all: heapless::Vec<u8, 64> = ErrorCode::ALL.iter().map(|c| c.as_u8()).collect();
        assert_eq!(rows, all);
        for c in ErrorCode::ALL {
            assert_eq!(c.status().wire_code(), Some(c.as_u8()));
        }
    }

    #[test]
    fn codes_are_stable_and_round_trip() {
        let numbers: [u8; 15] = [1, 2, 3, 4, 5, 6, 7, 8, 16, 17, 32, 33, 34, 35, 36];
        for (code, n) in ErrorCode::ALL.iter().zip(numbers) {
            assert_eq!(code.as_u8(), n, "{code:?}");
            assert_eq!(ErrorCode::try_from(n), Ok(*code));
        }
        for byte in 0..=u8::MAX {
            if !numbers.contains(&byte) {
                assert_eq!(ErrorCode::try_from(byte), Err(WireError::UnknownErrorCode(byte)));
            }
        }
    }

    #[test]
    fn every_core_error_has_its_code() {
        use ErrorCode as C;
        let cases: [(ArgmaxError, ErrorCode); 8] = [
            (MixtureError::NoSteps.into(), C::NoSteps),
            (MixtureError::EmptyMixture { step: 3 }.into(), C::EmptyStep),
            (MixtureError::CapacityExceeded { capacity: MAX_STEPS }.into(), C::TooManySteps),
            (
                MixtureError::CapacityExceeded { capacity: MAX_COMPONENTS }.into(),
                C::TooManyComponents,
            ),
            (ArgmaxError::CapacityExceeded { capacity: crate::MAX_GOALS }, C::TooManyGoals),
            (ValueError::NaN(Field::Distance).into(), C::InvalidValue),
            (ArgmaxError::NoFeasibleCell, C::NoFeasibleCell),
            (ArgmaxError::ZeroDensity, C::ZeroDensity),
        ];
        for (e, want) in cases {
            assert_eq!(ErrorCode::from(e), want, "{e:?}");
        }
        let wire: [(WireError, ErrorCode); 9] = [
            (WireError::Truncated, C::Truncated),
            (WireError::Malformed("bad varint"), C::Malformed),
            (WireError::Version { found: 9 }, C::VersionMismatch),
            (WireError::TrailingBytes { count: 1 }, C::TrailingBytes),
            (WireError::BufferTooSmall, C::BufferTooSmall),
            (WireError::Grid(GridError::ZeroSized), C::InvalidGrid),
            (WireError::Invalid(ValueError::OutOfRange(Field::SigmaD)), C::InvalidValue),
            (WireError::TooManyObstacles, C::TooManyObstacles),
            (WireError::TooManyGoals, C::TooManyGoals),
        ];
        for (e, want) in wire {
            assert_eq!(ErrorCode::from(e), want, "{e:?}");
        }
    }
}
