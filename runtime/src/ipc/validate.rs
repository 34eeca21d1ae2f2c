//! Checks on every payload that arrives from another process, before any of it is used: counts
//! over capacity, NaN and infinity, footprints, duplicate ids, strings, and (when the model is
//! known) the encoder id and dimension. Each failure is an [`ErrorCode`] and one line of text
//! for the error reply; nothing here panics on any bit pattern.

use core::fmt;
use std::collections::BTreeSet;

use super::messages::{
    ErrorCode, FixedStr, GroundRequest, MAX_ALTERNATIVES, MAX_FEATURE_DIM, MAX_OBJECTS,
    MAX_RELATIONS, OBJECT_FEATURE, OBJECT_LABEL, OBJECT_SCORE, OBJECT_SCORE_SHIFT,
    RELATION_DISTANCE, RELATION_DISTANCE_SHIFT, RELATION_EMBEDDED, RELATION_RING,
    REQUEST_NO_ENTROPY, SOURCE_ID_KNOWN, SOURCE_LABEL_KNOWN, SOURCE_SIZE_KNOWN, SceneGraph,
};

/// Why a payload was refused: the reply's error code and message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rejection {
    /// The error code sent back.
    pub code: ErrorCode,
    /// One line saying what is wrong.
    pub message: String,
}

impl Rejection {
    /// A rejection with `code` and `message`.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Rejection { code, message: message.into() }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.code, self.message)
    }
}

impl std::error::Error for Rejection {}

/// The encoder a model was built for (its `lingo.encoder.id` and `lingo.encoder.dim`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelSpec<'a> {
    /// The encoder id.
    pub encoder_id: &'a str,
    /// The encoder dimension, D_in.
    pub dim: usize,
}

fn encoder(
    what: &str,
    id: Option<&str>,
    dim: u32,
    model: Option<ModelSpec<'_>>,
    invalid: ErrorCode,
) -> Result<(), Rejection> {
    let Some(id) = id else {
        return Err(Rejection::new(
            invalid,
            format!("the {what}'s encoder id is not valid UTF-8 or overlong"),
        ));
    };
    let dim = dim as usize;
    if dim == 0 || dim > MAX_FEATURE_DIM {
        return Err(Rejection::new(
            invalid,
            format!("the {what}'s dimension {dim} is not in 1..={MAX_FEATURE_DIM}"),
        ));
    }
    if let Some(m) = model {
        if id != m.encoder_id {
            return Err(Rejection::new(
                ErrorCode::UnknownEncoder,
                format!("the {what} was encoded by `{id}` but the model wants `{}`", m.encoder_id),
            ));
        }
        if dim != m.dim {
            return Err(Rejection::new(
                ErrorCode::DimensionMismatch,
                format!("the {what} has dimension {dim} but the model wants {}", m.dim),
            ));
        }
    }
    Ok(())
}

/// A label or phrase the daemon is to embed: UTF-8 within its capacity, with a word in it.
fn text<const N: usize>(what: impl FnOnce() -> String, f: &FixedStr<N>) -> Result<(), Rejection> {
    let bad = |why: &str| Err(Rejection::new(ErrorCode::InvalidText, format!("{} {why}", what())));
    match f.as_str() {
        None => bad(&format!("is not valid UTF-8 or over its {N}-byte capacity")),
        Some(s) if s.chars().all(|c| c.is_whitespace() || c.is_control()) => {
            bad("is empty or only spaces and control characters")
        }
        Some(_) => Ok(()),
    }
}

fn first_non_finite(v: &[f32]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Checks a scene graph; with `model`, also its encoder id and dimension.
pub fn check_scene(s: &SceneGraph, model: Option<ModelSpec<'_>>) -> Result<(), Rejection> {
    let bad = |m: String| Err(Rejection::new(ErrorCode::InvalidScene, m));
    let n = s.object_count as usize;
    if n > MAX_OBJECTS {
        return bad(format!("object_count {n} is over the capacity {MAX_OBJECTS}"));
    }
    if n == 0 {
        return bad("the scene has no objects".into());
    }
    if s.has_features() {
        encoder("scene", s.encoder_id.as_str(), s.feature_dim, model, ErrorCode::InvalidScene)?;
    }
    let (lo, hi) = (s.workspace_min, s.workspace_max);
    if first_non_finite(&lo).is_some()
        || first_non_finite(&hi).is_some()
        || !(lo[0] < hi[0] && lo[1] < hi[1])
    {
        return bad(format!("the workspace {lo:?}..{hi:?} is not finite or empty"));
    }
    let mut ids = BTreeSet::new();
    for (i, o) in s.objects().iter().enumerate() {
        let id = o.id;
        if !ids.insert(id) {
            return bad(format!("object {i} repeats the id {id}"));
        }
        if first_non_finite(&o.center).is_some() || first_non_finite(&o.size).is_some() {
            return bad(format!("object {id}: its centre or size is not finite"));
        }
        if !(o.size[0] > 0.0 && o.size[1] > 0.0) {
            return bad(format!("object {id}: its size {:?} is not positive", o.size));
        }
        let [x, y] = o.center;
        if !(lo[0] <= x && x <= hi[0] && lo[1] <= y && y <= hi[1]) {
            return bad(format!("object {id}: its centre ({x}, {y}) lies outside the workspace"));
        }
        let low = o.flags & ((1 << OBJECT_SCORE_SHIFT) - 1);
        if low & !(OBJECT_FEATURE | OBJECT_LABEL | OBJECT_SCORE) != 0 {
            return bad(format!("object {id}: unknown flag bits {:#x}", o.flags));
        }
        if o.flags & OBJECT_SCORE == 0 && o.flags >> OBJECT_SCORE_SHIFT != 0 {
            return bad(format!(
                "object {id}: score bits {:#x} without the OBJECT_SCORE flag",
                o.flags
            ));
        }
        if low & (OBJECT_FEATURE | OBJECT_LABEL) == 0 {
            return bad(format!("object {id} has neither a feature nor a label"));
        }
        if o.flags & OBJECT_LABEL != 0 {
            text(|| format!("object {id}: its label"), &o.label)?;
        }
        if o.flags & OBJECT_FEATURE != 0
            && let Some(k) = first_non_finite(s.feature(o))
        {
            return bad(format!("object {id}: feature value {k} is NaN or infinite"));
        }
    }
    Ok(())
}

/// Checks a grounding request; with `model`, also its encoder id and dimension.
pub fn check_request(r: &GroundRequest, model: Option<ModelSpec<'_>>) -> Result<(), Rejection> {
    let bad = |m: String| Err(Rejection::new(ErrorCode::InvalidRequest, m));
    let m = r.relation_count as usize;
    if m == 0 || m > MAX_RELATIONS {
        return bad(format!("relation_count {m} is not in 1..={MAX_RELATIONS}"));
    }
    if r.has_embeddings() {
        encoder(
            "request",
            r.encoder_id.as_str(),
            r.embedding_dim,
            model,
            ErrorCode::InvalidRequest,
        )?;
    }
    if r.top_k as usize > MAX_ALTERNATIVES {
        return bad(format!("top_k {} is over {MAX_ALTERNATIVES}", r.top_k));
    }
    if r.options & !REQUEST_NO_ENTROPY != 0 {
        return bad(format!("unknown options bits {:#x}", r.options));
    }
    if r.source_flags & !(SOURCE_ID_KNOWN | SOURCE_SIZE_KNOWN | SOURCE_LABEL_KNOWN) != 0 {
        return bad(format!("unknown source_flags bits {:#x}", r.source_flags));
    }
    if r.source_flags & SOURCE_ID_KNOWN != 0 && r.source_flags & SOURCE_LABEL_KNOWN != 0 {
        return bad("source_flags name the moved object both by id and by label".into());
    }
    if r.source_flags & SOURCE_LABEL_KNOWN != 0 {
        text(|| "the moved object's label".into(), &r.source_label)?;
    }
    if r.source_flags & SOURCE_SIZE_KNOWN != 0 {
        let s = r.source_size;
        if !(s[0].is_finite() && s[1].is_finite() && s[0] > 0.0 && s[1] > 0.0) {
            return bad(format!("the source size {s:?} is not finite and positive"));
        }
    }
    let dim = r.embedding_dim as usize;
    for (i, rel) in r.relations().iter().enumerate() {
        check_relation_flags(i, rel.flags)?;
        if lingo_core::Predicate::from_code(rel.predicate).is_none() {
            return Err(Rejection::new(
                ErrorCode::UnknownPredicate,
                format!(
                    "relation {i}: predicate code {} is not one of lingo-core's (0..=12)",
                    rel.predicate
                ),
            ));
        }
        if rel.flags & RELATION_EMBEDDED == 0 {
            text(|| format!("relation {i}: its reference"), &rel.reference)?;
            continue;
        }
        if rel.reference.as_str().is_none() {
            return bad(format!("relation {i}: its reference is not valid UTF-8"));
        }
        for (which, v) in [("reference", &rel.ref_emb[..dim]), ("predicate", &rel.pred_emb[..dim])]
        {
            if let Some(k) = first_non_finite(v) {
                return bad(format!(
                    "relation {i}: {which} embedding value {k} is NaN or infinite"
                ));
            }
        }
    }
    Ok(())
}

/// A relation's flag bits: only the known ones, a ring only with a distance, and a distance of
/// at least a tenth of a millimetre exactly when [`RELATION_DISTANCE`] is set.
fn check_relation_flags(i: usize, flags: u32) -> Result<(), Rejection> {
    let bad = |m: String| Err(Rejection::new(ErrorCode::InvalidRequest, m));
    let known = RELATION_EMBEDDED | RELATION_DISTANCE | RELATION_RING;
    let low = flags & ((1 << RELATION_DISTANCE_SHIFT) - 1);
    let tenths = flags >> RELATION_DISTANCE_SHIFT;
    if low & !known != 0 {
        return bad(format!("relation {i}: unknown flag bits {:#x}", low & !known));
    }
    if flags & RELATION_DISTANCE == 0 && (tenths != 0 || flags & RELATION_RING != 0) {
        return bad(format!(
            "relation {i}: distance bits {flags:#x} without the RELATION_DISTANCE flag"
        ));
    }
    if flags & RELATION_DISTANCE != 0 && tenths == 0 {
        return bad(format!("relation {i}: RELATION_DISTANCE with a distance of zero"));
    }
    Ok(())
}

#[cfg(test)]
#[cfg(test)]
mod tests {
    use super::super::messages::{FillError, Zeroed};
    use super::*;

    const MODEL: ModelSpec<'static> = ModelSpec { encoder_id: "enc", dim: 3 };

    fn scene() -> Box<SceneGraph> {
        let mut s = SceneGraph::boxed_zeroed();
        s.begin(1, 1, ([0.0, 0.0], [1.0, 0.5]), "enc", 3).unwrap();
        s.push_object(4, [0.2, 0.2], [0.05, 0.05], &[0.1, 0.2, 0.3]).unwrap();
        s.push_object(5, [0.6, 0.2], [0.05, 0.05], &[0.1, 0.2, 0.3]).unwrap();
        s
    }

    fn request() -> Box<GroundRequest> {
        let mut r = GroundRequest::boxed_zeroed();
        r.begin(7, "enc", 3).unwrap();
        r.push_relation(
            "red cube",
            lingo_core::Predicate::Left,
            &[1.0, 0.0, 0.0],
            &[0.0, 1.0, 0.0],
        )
        .unwrap();
        r
    }

    fn code_of(r: Result<(), Rejection>) -> ErrorCode {
        r.expect_err("rejected").code
    }

    #[test]
    fn good_payloads_pass_with_and_without_the_model() {
        check_scene(&scene(), Some(MODEL)).unwrap();
        check_scene(&scene(), None).unwrap();
        check_request(&request(), Some(MODEL)).unwrap();
    }

    #[test]
    fn each_bad_scene_gets_its_code() {
        let mut s = scene();
        s.objects[1].feature[2] = f32::NAN;
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.object_count = 33;
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.object_count = 0;
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.objects[1].id = 4;
        assert!(check_scene(&s, None).unwrap_err().message.contains("repeats"));
        let mut s = scene();
        s.objects[0].center = [2.0, 0.2];
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.objects[0].size = [0.0, 0.1];
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.workspace_max = [f32::INFINITY, 0.5];
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.feature_dim = 4;
        assert_eq!(code_of(check_scene(&s, Some(MODEL))), ErrorCode::DimensionMismatch);
        s.feature_dim = 385;
        assert_eq!(code_of(check_scene(&s, None)), ErrorCode::InvalidScene);
        let mut s = scene();
        s.encoder_id.set("other").unwrap();
        assert_eq!(code_of(check_scene(&s, Some(MODEL))), ErrorCode::UnknownEncoder);
    }

    #[test]
    fn each_bad_request_gets_its_code() {
        let mut r = request();
        r.relations[0].pred_emb[1] = f32::NEG_INFINITY;
        assert!(
            check_request(&r, None).unwrap_err().message.contains("predicate embedding value 1")
        );
        let mut r = request();
        r.relation_count = 9;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        r.relation_count = 0;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        let mut r = request();
        r.top_k = 9;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        let mut r = request();
        r.source_flags = SOURCE_SIZE_KNOWN;
        r.source_size = [f32::NAN, 0.1];
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        r.source_flags = 8;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        r.source_flags = SOURCE_ID_KNOWN | SOURCE_LABEL_KNOWN;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
        let mut r = request();
        r.embedding_dim = 16;
        assert_eq!(code_of(check_request(&r, Some(MODEL))), ErrorCode::DimensionMismatch);
        let mut r = request();
        r.encoder_id.set("static-v1").unwrap();
        assert_eq!(code_of(check_request(&r, Some(MODEL))), ErrorCode::UnknownEncoder);
        // A hostile embedding_dim cannot index past the arrays.
        let mut r = request();
        r.embedding_dim = u32::MAX;
        assert_eq!(code_of(check_request(&r, None)), ErrorCode::InvalidRequest);
    }

    #[test]
    fn text_mode_payloads_pass_and_bad_text_gets_its_code() {
        use lingo_core::Predicate;
        let mut s = SceneGraph::boxed_zeroed();
        s.begin(1, 1, ([0.0, 0.0], [1.0, 0.5]), "", 0).unwrap();
        s.push_labelled(1, [0.2, 0.2], [0.05, 0.05], "red cube", None).unwrap();
        s.push_labelled(2, [0.6, 0.2], [0.05, 0.05], "blue bowl", None).unwrap();
        // No feature: the encoder id and dimension are not looked at.
        check_scene(&s, Some(MODEL)).unwrap();
        let mut t = s.clone();
        t.objects[1].label.set("  \t").unwrap();
        assert_eq!(code_of(check_scene(&t, None)), ErrorCode::InvalidText);
        let mut t = s.clone();
        // Not UTF-8.
        let mut bytes = [0u8; 64];
        bytes[..2].copy_from_slice(&[0xff, 0xfe]);
        t.objects[0].label = FixedStr::from_raw(2, bytes);
        assert_eq!(code_of(check_scene(&t, None)), ErrorCode::InvalidText);
        let mut t = s.clone();
        t.objects[0].flags = 0;
        assert_eq!(code_of(check_scene(&t, None)), ErrorCode::InvalidScene);
        // A detection score rides in the high flag bits; stray bits and bad scores are refused.
        let mut t = s.clone();
        t.set_score(1, 0.25).unwrap();
        check_scene(&t, Some(MODEL)).unwrap();
        let got = super::super::messages::flags_score(t.objects[1].flags).unwrap();
        assert!((got - 0.25).abs() < 1e-4, "{got}");
        assert_eq!(super::super::messages::flags_score(t.objects[0].flags), None);
        for bad in [f32::NAN, -0.1, 1.5] {
            assert_eq!(t.clone().set_score(0, bad), Err(FillError::Score { object: 0 }));
        }
        assert_eq!(t.clone().set_score(2, 0.5), Err(FillError::Score { object: 2 }));
        t.objects[0].flags |= 1 << 20;
        assert_eq!(code_of(check_scene(&t, None)), ErrorCode::InvalidScene);
        let mut t = s.clone();
        t.objects[0].flags |= 8;
        assert_eq!(code_of(check_scene(&t, None)), ErrorCode::InvalidScene);

        let mut r = GroundRequest::boxed_zeroed();
        r.begin(3, "", 0).unwrap();
        r.push_text_relation("blue bowl", Predicate::Left).unwrap();
        r.set_source_label("red cube").unwrap();
        check_request(&r, Some(MODEL)).unwrap();
        let mut q = r.clone();
        q.relations[0].predicate = 13;
        assert_eq!(code_of(check_request(&q, None)), ErrorCode::UnknownPredicate);
        // A stated distance rides in the flag bits; stray bits are refused.
        let mut q = r.clone();
        q.set_distance(0, 0.1, false).unwrap();
        check_request(&q, Some(MODEL)).unwrap();
        assert_eq!(
            super::super::messages::flags_distance(q.relations[0].flags),
            Some((0.1, false))
        );
        q.set_distance(0, 0.25, true).unwrap();
        assert_eq!(
            super::super::messages::flags_distance(q.relations[0].flags),
            Some((0.25, true))
        );
        assert!(q.set_distance(0, -1.0, false).is_err() && q.set_distance(1, 0.1, false).is_err());
        for bad in [RELATION_RING, 5 << RELATION_DISTANCE_SHIFT, RELATION_DISTANCE, 0x10] {
            let mut q = r.clone();
            q.relations[0].flags = bad;
            assert_eq!(code_of(check_request(&q, None)), ErrorCode::InvalidRequest, "{bad:#x}");
        }
        let mut q = r.clone();
        q.relations[0].reference.set("").unwrap();
        assert_eq!(code_of(check_request(&q, None)), ErrorCode::InvalidText);
        let mut q = r.clone();
        q.source_label.set("\u{7}").unwrap();
        assert_eq!(code_of(check_request(&q, None)), ErrorCode::InvalidText);
        // A hostile length is over the capacity.
        let mut q = r.clone();
        q.relations[0].reference = FixedStr::from_raw(65, [b'a'; 64]);
        assert_eq!(code_of(check_request(&q, None)), ErrorCode::InvalidText);
        assert!(r.push_text_relation(&"x".repeat(65), Predicate::Left).is_err());
    }
}
