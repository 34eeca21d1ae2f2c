//! The goal-only image's whole job: decode a request, search the goal, encode the reply, with
//! none of the ranking, mass pass or entropy code linked in.
//!
//! `lingo_core::wire::serve_goal` does it: the components are decoded one at a time straight
//! into the search's kernels, as `wire::serve` does, and for a request that asks for no
//! alternatives and no entropy (or fails to decode or validate) the reply is `wire::serve`'s,
//! bit for bit. Requests that ask for more are not this image's to answer (`None`); run.sh
//! skips them.

use lingo_core::wire;

/// The reply bytes for `request` in `reply`, or `None` for a valid request that asks for
/// alternatives or the entropy; `Some(Err(_))` only when `reply` is too small.
#[inline(never)]
pub(crate) fn serve(request: &[u8], reply: &mut [u8]) -> Option<Result<usize, wire::WireError>> {
    wire::serve_goal(request, reply).map(|r| r.map(|r| r.len()))
}
