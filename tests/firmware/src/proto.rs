//! The request/reply encoding shared, as this one source file, by the firmware and the host
//! generator (host/ includes it with `#[path]`), so both answer a request with the same code.
//!
//! Interim: a local postcard encoding of lingo-core's types, until `lingo_core::wire` lands.

use lingo_core::{ArgmaxError, Combination, Goal, Grid, MAX_GOALS, PlacementMask, RankedGoal, argmax, entropy, top_k};
use serde::{Deserialize, Serialize};

/// Largest encoded reply the firmware makes room for.
pub(crate) const MAX_REPLY: usize = 512;

/// One goal request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Request {
    /// The relation steps.
    pub(crate) combination: Combination,
    /// The grid.
    pub(crate) grid: Grid,
    /// The placement mask, if any.
    pub(crate) mask: Option<PlacementMask>,
    /// How many ranked goals (0: none).
    pub(crate) top_k: u8,
    /// Their minimum separation, metres.
    pub(crate) min_separation: f32,
    /// Whether to compute the entropy.
    pub(crate) entropy: bool,
}

/// The reply: the goal or an error code, the ranked goals, the entropy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Reply {
    /// The goal, or a small error code.
    pub(crate) goal: Result<Goal, u8>,
    /// The ranked goals.
    pub(crate) ranked: heapless::Vec<RankedGoal, MAX_GOALS>,
    /// The entropy, when asked for.
    pub(crate) entropy: Option<f32>,
}

fn code(e: ArgmaxError) -> u8 {
    match e {
        ArgmaxError::NoFeasibleCell => 1,
        ArgmaxError::ZeroDensity => 2,
        ArgmaxError::Mixture(_) => 3,
        ArgmaxError::Value(_) => 4,
        ArgmaxError::CapacityExceeded { .. } => 5,
        _ => 255,
    }
}

/// Decodes a request.
pub(crate) fn decode(request: &[u8]) -> Result<Request, postcard::Error> {
    postcard::from_bytes(request)
}

/// Answers a request into `out`; returns the encoded reply.
pub(crate) fn answer<'a>(request: &[u8], out: &'a mut [u8]) -> Result<&'a [u8], postcard::Error> {
    let r = decode(request)?;
    let goal = argmax(&r.combination, &r.grid, r.mask.as_ref()).map_err(code);
    let mut reply = Reply { goal, ranked: heapless::Vec::new(), entropy: None };
    if goal.is_ok() {
        if r.top_k > 0 {
            reply.ranked = top_k(&r.combination, &r.grid, r.mask.as_ref(), r.top_k as usize, r.min_separation).unwrap_or_default();
        }
        if r.entropy {
            reply.entropy = entropy(&r.combination, &r.grid, r.mask.as_ref()).ok();
        }
    }
    let used = postcard::to_slice(&reply, out)?;
    Ok(used)
}
