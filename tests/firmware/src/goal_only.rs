//! The goal-only image's whole job: decode a request, search the goal, encode the reply, with
//! none of the ranking, mass pass or entropy code linked in.
//!
//! For a request that asks for no alternatives and no entropy the reply is the one
//! `lingo_core::wire::serve` gives, bit for bit: `wire::respond` answers it with
//! `goal_search`'s goal, which is `argmax`'s, and the same errors in the same order. Requests
//! that ask for more are not this image's to answer (`None`); run.sh skips them.

use lingo_core::wire::{self, Answer, GoalReply};

/// The reply bytes for `request` in `reply`, or `None` for a request that asks for
/// alternatives or the entropy; `Some(Err(_))` only when `reply` is too small.
#[inline(never)]
pub(crate) fn serve(request: &[u8], reply: &mut [u8]) -> Option<Result<usize, wire::WireError>> {
    // Bound by reference: the request stays where `decode_request` put it.
    let decoded = wire::decode_request(request);
    let out = match &decoded {
        Ok(req) if req.top_k > 0 || req.with_entropy => return None,
        Ok(req) => answer(req),
        Err(e) => GoalReply { request_id: peek_id(request), result: Err((*e).into()) },
    };
    Some(wire::encode_reply(&out, reply).map(|r| r.len()))
}

/// The goal of a decoded request, out of line: the search's kernels (8.8 KiB) and its fixed
/// stack are not on the stack while `decode_request` runs, nor its frame while they are.
#[inline(never)]
fn answer(req: &wire::GoalRequest) -> GoalReply {
    let result = lingo_core::argmax(&req.combination, &req.grid, req.mask.as_ref())
        .map(|goal| Answer { goal, alternatives: heapless::Vec::new(), entropy: None })
        .map_err(Into::into);
    GoalReply { request_id: req.request_id, result }
}

/// The request id as `wire::serve` reports it for a request that fails to decode: the varint
/// after a correct version byte, else 0.
fn peek_id(bytes: &[u8]) -> u32 {
    match bytes.split_first() {
        Some((&wire::WIRE_VERSION, body)) => match postcard::take_from_bytes::<u32>(body) {
            Ok((id, _)) => id,
            Err(_) => 0,
        },
        _ => 0,
    }
}
