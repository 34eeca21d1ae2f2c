//! The flag bits that carry a number in a layout's `flags` field (a detection score, a stated
//! distance, a success probability): how a value becomes bits and back, each beside the other.

use super::{
    OBJECT_SCORE, OBJECT_SCORE_SHIFT, RELATION_DISTANCE, RELATION_DISTANCE_MAX,
    RELATION_DISTANCE_SHIFT, RELATION_RING, REPLY_CONFIDENCE, REPLY_CONFIDENCE_SHIFT,
};

/// The flag bits a detection `score` (0 to 1) sets, `None` for a score outside 0..=1 or NaN.
pub fn score_flags(score: f32) -> Option<u32> {
    (0.0..=1.0).contains(&score).then(|| {
        let q = (f64::from(score) * 65535.0).round() as u32;
        OBJECT_SCORE | (q << OBJECT_SCORE_SHIFT)
    })
}

/// The detection score an object's flags carry, `None` without one.
pub fn flags_score(flags: u32) -> Option<f32> {
    (flags & OBJECT_SCORE != 0).then(|| ((f64::from(flags >> OBJECT_SCORE_SHIFT)) / 65535.0) as f32)
}

/// The flag bits a stated distance of `metres` sets (`ring` for "from"), rounded to a tenth
/// of a millimetre; `None` when it is not a positive, finite distance the bits can hold.
pub fn distance_flags(metres: f32, ring: bool) -> Option<u32> {
    let tenths = (f64::from(metres) * 1e4).round();
    if !(tenths >= 1.0 && tenths <= f64::from(RELATION_DISTANCE_MAX)) {
        return None;
    }
    let ring = if ring { RELATION_RING } else { 0 };
    Some(RELATION_DISTANCE | ring | ((tenths as u32) << RELATION_DISTANCE_SHIFT))
}

/// The stated distance a relation's flags carry: (metres, ring), or `None` without one.
pub fn flags_distance(flags: u32) -> Option<(f32, bool)> {
    (flags & RELATION_DISTANCE != 0).then(|| {
        let tenths = flags >> RELATION_DISTANCE_SHIFT;
        ((f64::from(tenths) * 1e-4) as f32, flags & RELATION_RING != 0)
    })
}

/// The flag bits a success probability `p` (0 to 1) sets, `None` outside 0..=1 or NaN.
pub fn confidence_flags(p: f32) -> Option<u32> {
    (0.0..=1.0).contains(&p).then(|| {
        let q = (f64::from(p) * 65535.0).round() as u32;
        REPLY_CONFIDENCE | (q << REPLY_CONFIDENCE_SHIFT)
    })
}

/// The success probability a reply's flags carry, `None` without one.
pub fn reply_confidence(flags: u32) -> Option<f32> {
    (flags & REPLY_CONFIDENCE != 0)
        .then(|| (f64::from(flags >> REPLY_CONFIDENCE_SHIFT) / 65535.0) as f32)
}
