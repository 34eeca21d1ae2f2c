//! The postcard wire format between a host and robot firmware: one [`GoalRequest`] in, one
//! [`GoalReply`] out.
//!
//! A message is the version byte [`WIRE_VERSION`] followed by the postcard encoding of the
//! message struct, fields in declaration order (docs/contracts/wire-format.md states every byte).
//! Decoding rejects a wrong version before reading further, then checks the syntax of the
//! whole message, then every value in field order, and reports the first failure as a typed
//! [`WireError`]; it never panics and never allocates.
//!
//! ```
//! use lingo_core::wire::{self, GoalRequest, MAX_REPLY_BYTES, MAX_REQUEST_BYTES};
//! use lingo_core::{Combination, Grid, Mixture, Point, PolarComponent};
//!
//! let right = PolarComponent::new(Point::new(0.3, 0.25), 0.0, 0.12, 0.03, 0.0, 8.0)?;
//! let request = GoalRequest {
//!     request_id: 7,
//!     grid: Grid::default(),
//!     mask: None,
//!     combination: Combination::from_steps(&[Mixture::from_components(&[right])?])?,
//!     top_k: 3,
//!     min_separation: 0.05,
//!     with_entropy: true,
//! };
//! let mut buf = [0u8; MAX_REQUEST_BYTES];
//! let bytes = wire::encode_request(&request, &mut buf)?;
//!
//! // On the firmware: bytes in, reply bytes out.
//! let mut out = [0u8; MAX_REPLY_BYTES];
//! let reply = wire::decode_reply(wire::serve(bytes, &mut out)?)?;
//! assert_eq!(reply.request_id, 7);
//! let answer = reply.result.map_err(|code| format!("firmware said {code:?}"))?;
//! assert!((answer.goal.point.x - 0.42).abs() < 0.01);
//! assert_eq!(answer.alternatives.len(), 3);
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```

mod code;
mod raw;
#[cfg(feature = "serial")]
pub mod serial;
mod stream;

use serde::{Deserialize, Serialize};

pub use self::code::ErrorCode;
pub use crate::error::WireError;

use crate::argmax::{
    Goal, GoalSearch, MAX_GOALS, PlacementMask, RankedGoal, SearchOptions, argmax_prepared,
    goal_search, goal_search_prepared,
};
use crate::error::MixtureError;
use crate::grid::{Grid, MAX_GRID_CELLS};
use crate::mixture::{Combination, MAX_COMPONENTS, MAX_STEPS, Prepared};
use crate::scene::MAX_OBJECTS;

/// The format version, the first byte of every message. A decoder accepts only its own.
pub const WIRE_VERSION: u8 = 1;

/// Bytes of one `f32` (little-endian IEEE 754).
const F32: usize = 4;
/// Bytes of an [`crate::Aabb`]: min then max, x then y.
const AABB: usize = 4 * F32;
/// Bytes of a [`crate::PolarComponent`]: centre (2), log-weight, mu_d, sigma_d, mu_phi, kappa.
const COMPONENT: usize = 7 * F32;
/// Bytes of the varint of a `u32` at most.
const U32_VARINT: usize = varint_len(u32::MAX as usize);
/// Bytes of a grid: its workspace and the varints of nx and ny. Either count may take three
/// bytes (>= 2^14), but not both: their product is at most `MAX_GRID_CELLS` = 2^24.
const GRID: usize = AABB + 3 + 2;
const _: () = assert!((1u64 << 14) * (1u64 << 14) > MAX_GRID_CELLS as u64);
/// Bytes of `Some(mask)`: tag, footprint, keep_inside, obstacle count and obstacles.
const MASK: usize = 1 + 2 * F32 + 1 + varint_len(MAX_OBJECTS) + MAX_OBJECTS * AABB;
/// Bytes of a full combination: step count, then per step its component count and components.
const COMBINATION: usize =
    varint_len(MAX_STEPS) + MAX_STEPS * (varint_len(MAX_COMPONENTS) + MAX_COMPONENTS * COMPONENT);
/// Bytes of a goal: cell (two u16 varints, unconstrained in a reply), point, log-density.
const GOAL: usize = 2 * 3 + 2 * F32 + F32;

/// The largest valid request: version, id, grid, mask, combination, top_k, separation, flag.
pub const MAX_REQUEST_BYTES: usize = 1 + U32_VARINT + GRID + MASK + COMBINATION + 1 + F32 + 1;

/// The largest valid reply: version, id, result tag, goal, alternatives, entropy.
pub const MAX_REPLY_BYTES: usize =
    1 + U32_VARINT + 1 + GOAL + varint_len(MAX_GOALS) + MAX_GOALS * (GOAL + F32) + 1 + F32;

/// Bytes of the postcard varint of `n`: seven bits per byte.
const fn varint_len(n: usize) -> usize {
    let mut len = 1;
    let mut rest = n >> 7;
    while rest > 0 {
        len += 1;
        rest >>= 7;
    }
    len
}

/// Ask for the goal of one combination on one grid.
///
/// The fields are public; [`GoalRequest::validate`] checks what the types themselves cannot
/// (a mask's footprint, empty steps, `top_k`, the separation), and [`encode_request`],
/// [`decode_request`] and [`respond`] all call it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GoalRequest {
    /// Chosen by the sender and echoed in the reply.
    pub request_id: u32,
    /// The grid to search.
    pub grid: Grid,
    /// Where the moved object may be put; `None` allows every cell.
    pub mask: Option<PlacementMask>,
    /// The per-step polar mixtures (1..=`MAX_STEPS` steps of 1..=`MAX_COMPONENTS`).
    pub combination: Combination,
    /// How many ranked alternatives to send back (0..=`MAX_GOALS`).
    pub top_k: u8,
    /// The alternatives' least distance from each other, metres (finite, >= 0).
    pub min_separation: f32,
    /// Whether to compute the entropy of the grid distribution.
    pub with_entropy: bool,
}

impl GoalRequest {
    /// Checks the values the field types do not check themselves, in field order.
    pub fn validate(&self) -> Result<(), WireError> {
        check_request(
            self.mask.as_ref(),
            || self.combination.validate(),
            self.top_k,
            self.min_separation,
        )
    }
}

/// The checks of [`GoalRequest::validate`], in field order, for the fields of a request
/// however it is held: `combination` checks the shape of its steps (`Combination::validate`,
/// or `Prepared::validate` for the kernels [`serve`] decodes the components into).
fn check_request(
    mask: Option<&PlacementMask>,
    combination: impl FnOnce() -> Result<(), MixtureError>,
    top_k: u8,
    min_separation: f32,
) -> Result<(), WireError> {
    if let Some(mask) = mask {
        raw::check_footprint(mask.footprint(), mask.keep_inside())?;
    }
    combination().map_err(WireError::Mixture)?;
    if usize::from(top_k) > MAX_GOALS {
        return Err(WireError::TooManyGoals);
    }
    raw::check_separation(min_separation)
}

/// The computed answer to a request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Answer {
    /// The goal, from [`crate::argmax`].
    pub goal: Goal,
    /// The `top_k` ranked alternatives, best first (fewer when no cell is left).
    pub alternatives: heapless::Vec<RankedGoal, MAX_GOALS>,
    /// The entropy in nats, when the request asked for it.
    pub entropy: Option<f32>,
}

/// The reply to one request: its id and either the answer or why there is none.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GoalReply {
    /// The request's id (0 when the request was too broken to read it).
    pub request_id: u32,
    /// The answer, or the error code.
    pub result: Result<Answer, ErrorCode>,
}

impl GoalReply {
    /// Checks that every number is one a computation can produce: finite goals, mass shares
    /// in [0, 1], a finite non-negative entropy.
    pub fn validate(&self) -> Result<(), WireError> {
        let Ok(answer) = &self.result else {
            return Ok(());
        };
        check_goal(&answer.goal)?;
        for alt in &answer.alternatives {
            check_goal(&alt.goal)?;
            if !(0.0..=1.0).contains(&alt.mass_share) {
                return Err(WireError::InvalidReply("mass share outside [0, 1]"));
            }
        }
        match answer.entropy {
            Some(h) if !(h.is_finite() && h >= 0.0) => {
                Err(WireError::InvalidReply("entropy negative or not finite"))
            }
            _ => Ok(()),
        }
    }
}

fn check_goal(g: &Goal) -> Result<(), WireError> {
    if !(g.point.x.is_finite() && g.point.y.is_finite()) {
        return Err(WireError::InvalidReply("goal point not finite"));
    }
    if !g.log_density.is_finite() {
        return Err(WireError::InvalidReply("goal log-density not finite"));
    }
    Ok(())
}

/// The version byte and the message struct after it.
#[derive(Serialize)]
struct Framed<'a, T> {
    version: u8,
    body: &'a T,
}

/// Encodes a validated request into `buf` (at most [`MAX_REQUEST_BYTES`]) and returns the
/// used part.
pub fn encode_request<'b>(req: &GoalRequest, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    req.validate()?;
    postcard::to_slice(&Framed { version: WIRE_VERSION, body: req }, buf).map_err(ser_error)
}

/// Encodes a validated reply into `buf` (at most [`MAX_REPLY_BYTES`]) and returns the used
/// part.
pub fn encode_reply<'b>(reply: &GoalReply, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    reply.validate()?;
    postcard::to_slice(&Framed { version: WIRE_VERSION, body: reply }, buf).map_err(ser_error)
}

/// Decodes and validates one request that fills `bytes` exactly.
// Out of line: serde moves the combination through temporaries of its own (17 KiB of frame on
// a Cortex-M4F), which must not stay on the stack of a caller that goes on to search.
#[inline(never)]
pub fn decode_request(bytes: &[u8]) -> Result<GoalRequest, WireError> {
    let body = strip_version(bytes)?;
    match postcard::take_from_bytes::<GoalRequest>(body) {
        Ok((req, rest)) => {
            no_trailing(rest)?;
            req.validate()?;
            Ok(req)
        }
        // A validated type rejected a value, and postcard dropped the reason: decode again
        // without validation to name the value. Only failing messages pay for this.
        Err(postcard::Error::SerdeDeCustom) => Err(diagnose_request(body)),
        Err(e) => Err(de_error(e)),
    }
}

/// The reason why a request body with a rejected value was rejected. Out of line: only
/// failing messages need its second decoding, and its frame must not add to the stack of the
/// decoding that succeeds.
#[inline(never)]
fn diagnose_request(body: &[u8]) -> WireError {
    let raw = match postcard::take_from_bytes::<raw::RawRequest>(body) {
        Ok((raw, rest)) => match no_trailing(rest) {
            Ok(()) => raw,
            Err(e) => return e,
        },
        Err(e) => return de_error(e),
    };
    match raw.check() {
        Err(e) => e,
        // The checks mirror every validating type; a gap between them is a bug, reported
        // rather than hidden (the fuzz target looks for this reason).
        Ok(()) => WireError::Malformed(UNDIAGNOSED),
    }
}

/// The reason given if a validated type rejects a value the raw checks accept (a bug).
const UNDIAGNOSED: &str = "undiagnosed: a value was rejected that the checks accept";

/// Decodes and validates one reply that fills `bytes` exactly.
pub fn decode_reply(bytes: &[u8]) -> Result<GoalReply, WireError> {
    let body = strip_version(bytes)?;
    let (raw, rest) = postcard::take_from_bytes::<raw::RawReply>(body).map_err(|e| match e {
        postcard::Error::SerdeDeCustom => {
            WireError::Malformed("result tag neither 0 (answer) nor 1 (error)")
        }
        e => de_error(e),
    })?;
    no_trailing(rest)?;
    raw.into_reply()
}

/// Computes the reply to a request with the one goal search ([`crate::goal_search`]): the
/// goal and the alternatives' cells bit for bit those of the dense references, the mass shares
/// within 1e-4 and the entropy within 1e-3 nats of theirs (docs/contracts/wire-format.md).
///
/// An invalid request or a failed computation gives a reply carrying its [`ErrorCode`].
pub fn respond(req: &GoalRequest) -> GoalReply {
    GoalReply { request_id: req.request_id, result: answer(req) }
}

fn answer(req: &GoalRequest) -> Result<Answer, ErrorCode> {
    req.validate()?;
    let options = search_options(req.top_k, req.min_separation, req.with_entropy);
    Ok(into_answer(goal_search(&req.combination, &req.grid, req.mask.as_ref(), &options)?))
}

/// What a request's `top_k`, `min_separation` and `with_entropy` ask the goal search for.
fn search_options(top_k: u8, min_separation: f32, with_entropy: bool) -> SearchOptions {
    SearchOptions { top_k: usize::from(top_k), min_separation, entropy: with_entropy }
}

fn into_answer(found: GoalSearch) -> Answer {
    Answer { goal: found.goal, alternatives: found.alternatives, entropy: found.entropy }
}

/// The firmware's whole job: decode the request in `request`, compute the reply and encode it
/// into `reply` (give it [`MAX_REPLY_BYTES`]). A request that fails to decode gets a reply with
/// its error code and, when the id itself could be read, its id; the only error returned is
/// [`WireError::BufferTooSmall`].
///
/// The reply is `respond(&decode_request(request)?)`'s, or the error of `decode_request`, but
/// the request is never held whole: its components are decoded one at a time straight into the
/// goal search's kernels (`stream.rs`), so that a firmware's stack holds the kernels and not
/// the combination beside them.
pub fn serve<'b>(request: &[u8], reply: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    let out = decode_and_respond(request).unwrap_or_else(|refused| refused_reply(request, refused));
    encode_reply(&out, reply)
}

/// [`serve`] for a firmware that answers the goal alone, with none of the alternatives', mass
/// pass's or entropy's code linked in: for a request that asks for no alternatives and no
/// entropy, and for one that fails to decode or to validate, the reply bytes are [`serve`]'s,
/// bit for bit (the goal is [`crate::argmax`]'s, which is `goal_search`'s); a valid request
/// that asks for more gives `None`. The components are decoded straight into the kernels, as
/// in [`serve`].
pub fn serve_goal<'b>(
    request: &[u8],
    reply: &'b mut [u8],
) -> Option<Result<&'b mut [u8], WireError>> {
    let out = match decode_and_find_goal(request) {
        Ok(Some(out)) => out,
        Ok(None) => return None,
        Err(refused) => refused_reply(request, refused),
    };
    Some(encode_reply(&out, reply))
}

/// The reply to a request that [`decode_then`] refused: its error and, when the id could be
/// read, its id.
fn refused_reply(request: &[u8], refused: Refused) -> GoalReply {
    let e = match refused {
        Refused::Wire(e) => e,
        // Out here, where the kernels' frame is gone: the diagnosis decodes again.
        Refused::Value => strip_version(request).map_or_else(|e| e, diagnose_request),
    };
    GoalReply { request_id: peek_request_id(request), result: Err(e.into()) }
}

/// Why [`decode_and_respond`] gave no reply: an error, or a value that a validating type
/// rejected, for [`diagnose_request`] to name.
enum Refused {
    Wire(WireError),
    Value,
}

impl From<WireError> for Refused {
    fn from(e: WireError) -> Self {
        Refused::Wire(e)
    }
}

/// [`decode_request`] then [`respond`], with the request's components decoded straight into
/// the kernels in this frame (`stream::decode`), which the goal search reads by reference.
#[inline(never)]
fn decode_and_respond(bytes: &[u8]) -> Result<GoalReply, Refused> {
    decode_and_respond_in(bytes, &mut Prepared::new())
}

/// [`decode_and_respond`] with the kernels decoded into `prepared`, which the caller owns (a
/// device's serial link keeps it out of the stack: `wire::serial::Link`). What `prepared`
/// held before is dropped; the reply is the same bit for bit.
#[inline(always)]
fn decode_and_respond_in(bytes: &[u8], prepared: &mut Prepared) -> Result<GoalReply, Refused> {
    decode_then_in(bytes, prepared, |prepared, head, options| {
        let result = match goal_search_prepared(prepared, &head.grid, head.mask.as_ref(), options) {
            Ok(found) => Ok(into_answer(found)),
            Err(e) => Err(ErrorCode::from(e)),
        };
        GoalReply { request_id: head.request_id, result }
    })
}

/// [`decode_and_respond`] for [`serve_goal`]: `None` for a valid request that asks for
/// alternatives or the entropy.
#[inline(never)]
fn decode_and_find_goal(bytes: &[u8]) -> Result<Option<GoalReply>, Refused> {
    decode_then(bytes, |prepared, head, options| {
        (options.top_k == 0 && !options.entropy).then(|| {
            let result = argmax_prepared(prepared, &head.grid, head.mask.as_ref())
                .map(|goal| Answer { goal, alternatives: heapless::Vec::new(), entropy: None })
                .map_err(ErrorCode::from);
            GoalReply { request_id: head.request_id, result }
        })
    })
}

/// Decodes a request's components into kernels in this frame, checks the request as
/// [`GoalRequest::validate`] does, and hands the kernels, the rest of the request and the
/// search options it asks for to `answer`.
#[inline(always)]
fn decode_then<R>(
    bytes: &[u8],
    answer: impl FnOnce(&Prepared, &stream::Head, &SearchOptions) -> R,
) -> Result<R, Refused> {
    decode_then_in(bytes, &mut Prepared::new(), answer)
}

/// [`decode_then`] into kernels the caller owns (emptied first).
#[inline(always)]
fn decode_then_in<R>(
    bytes: &[u8],
    prepared: &mut Prepared,
    answer: impl FnOnce(&Prepared, &stream::Head, &SearchOptions) -> R,
) -> Result<R, Refused> {
    let body = strip_version(bytes)?;
    prepared.clear();
    let head = match stream::decode(body, prepared) {
        Ok((head, rest)) => {
            no_trailing(rest)?;
            head
        }
        Err(postcard::Error::SerdeDeCustom) => return Err(Refused::Value),
        Err(e) => return Err(de_error(e).into()),
    };
    check_request(head.mask.as_ref(), || prepared.validate(), head.top_k, head.min_separation)?;
    let options = search_options(head.top_k, head.min_separation, head.with_entropy);
    Ok(answer(prepared, &head, &options))
}

/// The request id of a message of this version whose id field is intact, else 0.
fn peek_request_id(bytes: &[u8]) -> u32 {
    request_id_of(bytes).unwrap_or(0)
}

/// The request id of a message of this version whose version byte and id field are intact,
/// whatever follows: the id that [`serve`] puts into its reply (which has id 0 where this is
/// `None`).
pub fn request_id_of(bytes: &[u8]) -> Option<u32> {
    match strip_version(bytes).map(postcard::take_from_bytes::<u32>) {
        Ok(Ok((id, _))) => Some(id),
        _ => None,
    }
}

fn strip_version(bytes: &[u8]) -> Result<&[u8], WireError> {
    match bytes.split_first() {
        None => Err(WireError::Truncated),
        Some((&WIRE_VERSION, body)) => Ok(body),
        Some((&found, _)) => Err(WireError::Version { found }),
    }
}

fn no_trailing(rest: &[u8]) -> Result<(), WireError> {
    if rest.is_empty() { Ok(()) } else { Err(WireError::TrailingBytes { count: rest.len() }) }
}

fn ser_error(e: postcard::Error) -> WireError {
    match e {
        postcard::Error::SerializeBufferFull => WireError::BufferTooSmall,
        _ => WireError::Malformed("postcard could not serialise the message"),
    }
}

fn de_error(e: postcard::Error) -> WireError {
    use postcard::Error as P;
    let reason = match e {
        P::DeserializeUnexpectedEnd => return WireError::Truncated,
        P::DeserializeBadVarint => "varint too long for its type",
        P::DeserializeBadBool => "bool byte neither 0 nor 1",
        P::DeserializeBadOption => "Option tag neither 0 nor 1",
        P::DeserializeBadEnum => "enum tag not a u32 varint",
        P::SerdeDeCustom => "a value was rejected",
        _ => "not a postcard encoding of the message",
    };
    WireError::Malformed(reason)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::argmax::argmax_dense;
    use crate::error::{Field, ValueError};
    use crate::geometry::{Aabb, Point, Vector};
    use crate::grid::Cell;
    use crate::mixture::Mixture;
    use crate::polar::PolarComponent;

    fn comp(x: f32, log_weight: f32) -> PolarComponent {
        PolarComponent::new(Point::new(x, 0.25), log_weight, 0.1, 0.05, 0.0, 4.0).unwrap()
    }

    fn request(grid: Grid) -> GoalRequest {
        GoalRequest {
            request_id: 9,
            grid,
            mask: None,
            combination: Combination::from_steps(&[Mixture::from_components(&[
                comp(0.3, 0.0),
                comp(0.7, -1.0),
            ])
            .unwrap()])
            .unwrap(),
            top_k: 3,
            min_separation: 0.1,
            with_entropy: true,
        }
    }

    fn small_grid() -> Grid {
        Grid::new(crate::grid::default_workspace(), 40, 20).unwrap()
    }

    fn goal(ix: u16, iy: u16) -> Goal {
        Goal { cell: Cell { ix, iy }, point: Point::new(0.5, 0.25), log_density: -1.0 }
    }

    fn answer_reply(alternatives: &[RankedGoal], entropy: Option<f32>) -> GoalReply {
        let alternatives = heapless::Vec::from_slice(alternatives).unwrap();
        GoalReply { request_id: 1, result: Ok(Answer { goal: goal(1, 2), alternatives, entropy }) }
    }

    fn encode_unchecked<T: Serialize>(body: &T) -> Vec<u8> {
        postcard::to_allocvec(&Framed { version: WIRE_VERSION, body }).unwrap()
    }

    #[test]
    fn worst_case_request_fills_max_request_bytes_exactly() {
        let ws = Aabb::new(Point::new(-1.0, -1.0), Point::new(1.0, 1.0)).unwrap();
        let grid = Grid::new(ws, u16::MAX, 256).unwrap();
        let obstacles =
            [Aabb::new(Point::new(0.0, 0.0), Point::new(0.1, 0.1)).unwrap(); MAX_OBJECTS];
        let step = Mixture::from_components(&[comp(0.5, 0.0); MAX_COMPONENTS]).unwrap();
        let req = GoalRequest {
            request_id: u32::MAX,
            grid,
            mask: Some(PlacementMask::new(Vector::new(0.1, 0.1), true, &obstacles).unwrap()),
            combination: Combination::from_steps(&core::array::from_fn::<_, MAX_STEPS, _>(|_| {
                step.clone()
            }))
            .unwrap(),
            top_k: MAX_GOALS as u8,
            min_separation: 0.1,
            with_entropy: true,
        };
        let mut buf = [0u8; MAX_REQUEST_BYTES + 16];
        let bytes = encode_request(&req, &mut buf).unwrap();
        assert_eq!(bytes.len(), MAX_REQUEST_BYTES);
        assert_eq!(MAX_REQUEST_BYTES, 7733);
        assert_eq!(decode_request(bytes).as_ref(), Ok(&req));
        let mut short = [0u8; MAX_REQUEST_BYTES - 1];
        assert_eq!(encode_request(&req, &mut short), Err(WireError::BufferTooSmall));
    }

    #[test]
    fn worst_case_reply_fills_max_reply_bytes_exactly() {
        let g = Goal {
            cell: Cell { ix: u16::MAX, iy: u16::MAX },
            point: Point::new(0.5, 0.25),
            log_density: -1.0,
        };
        let alt = RankedGoal { goal: g, mass_share: 0.5 };
        let reply = GoalReply {
            request_id: u32::MAX,
            result: Ok(Answer {
                goal: g,
                alternatives: heapless::Vec::from_slice(&[alt; MAX_GOALS]).unwrap(),
                entropy: Some(2.0),
            }),
        };
        let mut buf = [0u8; MAX_REPLY_BYTES + 16];
        let bytes = encode_reply(&reply, &mut buf).unwrap();
        assert_eq!(bytes.len(), MAX_REPLY_BYTES);
        assert_eq!(MAX_REPLY_BYTES, 207);
        assert_eq!(decode_reply(bytes).as_ref(), Ok(&reply));
        let mut short = [0u8; MAX_REPLY_BYTES - 1];
        assert_eq!(encode_reply(&reply, &mut short), Err(WireError::BufferTooSmall));
    }

    #[test]
    fn respond_matches_the_direct_calls() {
        let obstacle = Aabb::new(Point::new(0.35, 0.2), Point::new(0.45, 0.3)).unwrap();
        let mut req = request(small_grid());
        req.mask = Some(PlacementMask::new(Vector::new(0.04, 0.04), true, &[obstacle]).unwrap());
        let reply = respond(&req);
        assert_eq!(reply.request_id, 9);
        let answer = reply.result.unwrap();
        let mask = req.mask.as_ref();
        assert_eq!(answer.goal, argmax_dense(&req.combination, &req.grid, mask).unwrap());
        let options = SearchOptions { top_k: 3, min_separation: 0.1, entropy: true };
        let found = goal_search(&req.combination, &req.grid, mask, &options).unwrap();
        assert_eq!(answer.alternatives, found.alternatives);
        assert_eq!(answer.entropy, found.entropy);
        // Within the documented tolerance of the dense references.
        let dense = crate::argmax::top_k_dense(&req.combination, &req.grid, mask, 3, 0.1).unwrap();
        for (a, d) in answer.alternatives.iter().zip(dense.iter()) {
            assert_eq!(a.goal, d.goal);
            assert!((a.mass_share - d.mass_share).abs() <= 1e-4);
        }
        let h = crate::argmax::entropy_dense(&req.combination, &req.grid, mask).unwrap();
        assert!((answer.entropy.unwrap() - h).abs() <= 1e-3);
        assert_eq!(answer.alternatives[0].goal, answer.goal);
        req.top_k = 0;
        req.with_entropy = false;
        let answer = respond(&req).result.unwrap();
        assert!(answer.alternatives.is_empty());
        assert_eq!(answer.entropy, None);
    }

    #[test]
    fn respond_reports_every_failure_as_a_code() {
        let mut req = request(small_grid());
        req.top_k = MAX_GOALS as u8 + 1;
        assert_eq!(respond(&req).result, Err(ErrorCode::TooManyGoals));
        let mut req = request(small_grid());
        req.min_separation = f32::NAN;
        assert_eq!(respond(&req).result, Err(ErrorCode::InvalidValue));
        let mut req = request(small_grid());
        req.combination = Combination::new();
        assert_eq!(respond(&req).result, Err(ErrorCode::NoSteps));
        req.combination = Combination::from_steps(&[Mixture::new()]).unwrap();
        assert_eq!(respond(&req).result, Err(ErrorCode::EmptyStep));
        let mut req = request(small_grid());
        req.mask = Some(PlacementMask::new(Vector::new(2.0, 2.0), true, &[]).unwrap());
        assert_eq!(respond(&req).result, Err(ErrorCode::NoFeasibleCell));
        let mut req = request(small_grid());
        let nothing = Mixture::from_components(&[comp(0.5, f32::NEG_INFINITY)]).unwrap();
        req.combination = Combination::from_steps(&[nothing]).unwrap();
        assert_eq!(respond(&req).result, Err(ErrorCode::ZeroDensity));
    }

    #[test]
    fn encode_refuses_invalid_messages() {
        let mut buf = [0u8; MAX_REQUEST_BYTES];
        let mut req = request(small_grid());
        req.min_separation = -1.0;
        assert_eq!(
            encode_request(&req, &mut buf),
            Err(WireError::Invalid(ValueError::OutOfRange(Field::Distance)))
        );
        let bad = answer_reply(&[RankedGoal { goal: goal(0, 0), mass_share: 2.0 }], None);
        assert_eq!(
            encode_reply(&bad, &mut buf),
            Err(WireError::InvalidReply("mass share outside [0, 1]"))
        );
    }

    #[test]
    fn every_invalid_reply_value_is_named() {
        let ok = answer_reply(&[RankedGoal { goal: goal(3, 4), mass_share: 1.0 }], Some(0.0));
        assert_eq!(decode_reply(&encode_unchecked(&ok)).as_ref(), Ok(&ok));
        let far = Goal { point: Point::new(f32::INFINITY, 0.0), ..goal(0, 0) };
        let flat = Goal { log_density: f32::NEG_INFINITY, ..goal(0, 0) };
        let cases = [
            (
                answer_reply(&[RankedGoal { goal: goal(0, 0), mass_share: f32::NAN }], None),
                "mass share outside [0, 1]",
            ),
            (
                answer_reply(&[RankedGoal { goal: goal(0, 0), mass_share: -0.5 }], None),
                "mass share outside [0, 1]",
            ),
            (
                answer_reply(&[RankedGoal { goal: far, mass_share: 0.5 }], None),
                "goal point not finite",
            ),
            (
                answer_reply(&[RankedGoal { goal: flat, mass_share: 0.5 }], None),
                "goal log-density not finite",
            ),
            (answer_reply(&[], Some(-1.0)), "entropy negative or not finite"),
            (answer_reply(&[], Some(f32::NAN)), "entropy negative or not finite"),
            (answer_reply(&[], Some(f32::INFINITY)), "entropy negative or not finite"),
        ];
        for (reply, reason) in cases {
            assert_eq!(
                decode_reply(&encode_unchecked(&reply)),
                Err(WireError::InvalidReply(reason)),
                "{reply:?}"
            );
        }
        // An unknown error code, a bad result tag, too many alternatives.
        assert_eq!(decode_reply(&[WIRE_VERSION, 5, 1, 9]), Err(WireError::UnknownErrorCode(9)));
        assert_eq!(
            decode_reply(&[WIRE_VERSION, 5, 1, 17]).unwrap().result,
            Err(ErrorCode::ZeroDensity)
        );
        assert!(matches!(decode_reply(&[WIRE_VERSION, 5, 2, 17]), Err(WireError::Malformed(_))));
        let many = (
            goal(0, 0),
            vec![RankedGoal { goal: goal(0, 0), mass_share: 0.1 }; MAX_GOALS + 1],
            None::<f32>,
        );
        let bytes = encode_unchecked(&(1u8, Ok::<_, u8>(many)));
        assert_eq!(decode_reply(&bytes), Err(WireError::TooManyGoals));
        assert_eq!(decode_reply(&[]), Err(WireError::Truncated));
        assert_eq!(decode_reply(&[2, 5, 1, 17]), Err(WireError::Version { found: 2 }));
        assert_eq!(
            decode_reply(&[WIRE_VERSION, 5, 1, 17, 0]),
            Err(WireError::TrailingBytes { count: 1 })
        );
    }

    #[test]
    fn serve_answers_good_and_broken_requests() {
        let req = request(small_grid());
        let mut buf = [0u8; MAX_REQUEST_BYTES];
        let bytes = encode_request(&req, &mut buf).unwrap().to_vec();
        let mut out = [0u8; MAX_REPLY_BYTES];
        assert_eq!(decode_reply(serve(&bytes, &mut out).unwrap()), Ok(respond(&req)));
        let replied = |input: &[u8]| {
            let mut out = [0u8; MAX_REPLY_BYTES];
            let r = decode_reply(serve(input, &mut out).unwrap()).unwrap();
            (r.request_id, r.result.unwrap_err())
        };
        // The id survives truncation after it; a wrong version hides it.
        assert_eq!(replied(&bytes[..bytes.len() - 1]), (9, ErrorCode::Truncated));
        assert_eq!(replied(&[]), (0, ErrorCode::Truncated));
        assert_eq!(replied(&[7, 9]), (0, ErrorCode::VersionMismatch));
        let mut trailing = bytes.clone();
        trailing.push(0);
        assert_eq!(replied(&trailing), (9, ErrorCode::TrailingBytes));
        let mut bad_top_k = bytes.clone();
        let n = bad_top_k.len();
        bad_top_k[n - 6] = 200;
        assert_eq!(replied(&bad_top_k), (9, ErrorCode::TooManyGoals));
        let mut tiny = [0u8; 4];
        assert_eq!(serve(&bytes, &mut tiny), Err(WireError::BufferTooSmall));
    }

    #[test]
    fn serve_decodes_the_kernels_that_prepare_makes() {
        let obstacle = Aabb::new(Point::new(0.35, 0.2), Point::new(0.45, 0.3)).unwrap();
        let mut mixed = request(small_grid());
        mixed.mask = Some(PlacementMask::new(Vector::new(0.04, 0.04), true, &[obstacle]).unwrap());
        let steps: [Mixture; MAX_STEPS] = core::array::from_fn(|i| {
            let cs: [PolarComponent; MAX_COMPONENTS] =
                core::array::from_fn(|j| comp(0.01 * (i + j) as f32, -0.1 * j as f32));
            Mixture::from_components(&cs).unwrap()
        });
        let mut full = request(small_grid());
        full.combination = Combination::from_steps(&steps).unwrap();
        full.top_k = 0;
        for req in [request(small_grid()), mixed, full] {
            let mut buf = [0u8; MAX_REQUEST_BYTES];
            let bytes = encode_request(&req, &mut buf).unwrap();
            let mut streamed = Prepared::new();
            let (head, rest) =
                stream::decode(strip_version(bytes).unwrap(), &mut streamed).unwrap();
            assert!(rest.is_empty());
            // Every kernel and shared centre bit for bit (Debug prints floats exactly).
            let loaded = req.combination.prepare().unwrap();
            assert_eq!(format!("{streamed:?}"), format!("{loaded:?}"));
            assert_eq!(streamed.validate(), Ok(()));
            assert_eq!(
                (head.request_id, head.grid, head.mask.as_ref()),
                (req.request_id, req.grid, req.mask.as_ref())
            );
            let options = (head.top_k, head.min_separation, head.with_entropy);
            assert_eq!(options, (req.top_k, req.min_separation, req.with_entropy));
            let mut out = [0u8; MAX_REPLY_BYTES];
            assert_eq!(decode_reply(serve(bytes, &mut out).unwrap()), Ok(respond(&req)));
        }
    }

    #[test]
    fn serve_answers_a_wild_request_with_the_dense_references() {
        // A spread this small is outside the fast path's magnitudes (`bound::tame`).
        let sharp = PolarComponent::new(Point::new(0.5, 0.25), 0.0, 0.1, 1e-12, 0.0, 4.0).unwrap();
        let mut req = request(small_grid());
        let step = Mixture::from_components(&[comp(0.3, 0.0), sharp]).unwrap();
        req.combination = Combination::from_steps(&[step]).unwrap();
        assert!(!crate::bound::tame(&req.combination.prepare().unwrap(), &req.grid.workspace()));
        let mut buf = [0u8; MAX_REQUEST_BYTES];
        let bytes = encode_request(&req, &mut buf).unwrap();
        let mut out = [0u8; MAX_REPLY_BYTES];
        let reply = decode_reply(serve(bytes, &mut out).unwrap()).unwrap();
        assert_eq!(reply, respond(&req));
        let options = SearchOptions { top_k: 3, min_separation: 0.1, entropy: true };
        let dense =
            crate::argmax::goal_search_dense(&req.combination, &req.grid, None, &options).unwrap();
        let answer = reply.result.unwrap();
        assert_eq!(
            (answer.goal, answer.alternatives, answer.entropy),
            (dense.goal, dense.alternatives, dense.entropy)
        );
    }

    #[test]
    fn varint_lengths() {
        assert_eq!(
            [0, 127, 128, 16383, 16384, u32::MAX as usize].map(varint_len),
            [1, 1, 2, 2, 3, 5]
        );
    }
}
