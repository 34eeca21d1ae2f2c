//! The fixed-capacity `#[repr(C)]` messages that cross shared memory: the scene graph, the
//! grounding request and the goal reply (docs/contracts/ipc.md, "Message layouts").
//!
//! Every field is an integer, a float or an array of them, so that the all-zero bit pattern is
//! a valid (empty) message: the ports loan a sample, zero it in place and let the caller fill
//! it, with no copy of the 50 KB scene through the stack. Counts and lengths come from another
//! process and are never trusted: the accessors clamp them to the capacity and
//! [`crate::ipc::validate`] rejects a message whose counts are out of range.

use core::fmt;

use iceoryx2::prelude::ZeroCopySend;
use lingo_core::status::Status;

pub use super::fixed_str::{FixedStr, TooLong};

/// The widest feature or embedding a message carries: the largest encoder lingo uses
/// (paraphrase-MiniLM-L3-v2, 384). Smaller encoders use the first `dim` entries.
pub const MAX_FEATURE_DIM: usize = 384;
/// The most objects in a scene graph (lingo-core's `MAX_OBJECTS`).
pub const MAX_OBJECTS: usize = lingo_core::MAX_OBJECTS;
/// The most relations in a request (lingo-core's `MAX_STEPS`).
pub const MAX_RELATIONS: usize = lingo_core::MAX_STEPS;
/// The most ranked alternatives in a reply (lingo-core's `MAX_GOALS`).
pub const MAX_ALTERNATIVES: usize = lingo_core::MAX_GOALS;
/// Bytes for an encoder id.
pub const ENCODER_ID_LEN: usize = 48;
/// Bytes for a reference phrase.
pub const PHRASE_LEN: usize = 64;
/// Bytes for an object label (and the moved object's label in a request).
pub const LABEL_LEN: usize = 64;
/// Bytes for an error message.
pub const MESSAGE_LEN: usize = 160;

/// A message whose all-zero bytes are a valid value, and whose every bit pattern of its size is
/// one: what lets the ports zero a loaned sample in place, and a bridge copy bytes in.
///
/// # Safety
///
/// An implementor must be a `#[repr(C)]` struct without padding whose fields are integers,
/// floats and arrays of them (recursively), so that (a) all-zero bytes are a valid value, (b)
/// every byte of a value is initialised, and (c) any `size_of::<Self>()` bytes are a valid value.
/// The provided methods rely on all three. Only this module's message types implement it; the
/// unit tests (messages/tests.rs) check their layouts against the descriptor and their zeroed
/// values byte for byte.
///
/// Implementing it without `unsafe` does not compile:
///
/// ```compile_fail,E0200
/// use lingo_runtime::ipc::Zeroed;
///
/// struct NotAMessage(Box<u8>);
/// impl Zeroed for NotAMessage {}
/// ```
pub unsafe trait Zeroed: Sized {
    /// Writes zeros over `slot` and returns it as initialised.
    fn zero_in_place(slot: &mut core::mem::MaybeUninit<Self>) -> &mut Self {
        // SAFETY: the trait's contract (a): all-zero bytes are a valid value of `Self`.
        unsafe {
            core::ptr::write_bytes(slot.as_mut_ptr(), 0, 1);
            slot.assume_init_mut()
        }
    }

    /// A zeroed value on the heap (for callers that keep a copy, e.g. the daemon's latest scene).
    fn boxed_zeroed() -> Box<Self> {
        let mut b = Box::<Self>::new_uninit();
        Self::zero_in_place(&mut b);
        // SAFETY: `zero_in_place` initialised it.
        unsafe { b.assume_init() }
    }

    /// The message's bytes, exactly its layout (docs/contracts/ipc.md): what a bridge sends.
    fn as_bytes(&self) -> &[u8] {
        // SAFETY: the trait's contract (b): no padding, so every byte of a value is initialised.
        unsafe {
            core::slice::from_raw_parts((self as *const Self).cast::<u8>(), size_of::<Self>())
        }
    }

    /// Writes `bytes` over `slot` and returns it as initialised, or `None` (leaving `slot`
    /// untouched) when `bytes` is not exactly the layout's size. Any bit pattern is a value
    /// (counts are clamped by every accessor); validation is still the receiver's job.
    fn copy_in_place<'a>(
        slot: &'a mut core::mem::MaybeUninit<Self>,
        bytes: &[u8],
    ) -> Option<&'a mut Self> {
        if bytes.len() != size_of::<Self>() {
            return None;
        }
        // SAFETY: `bytes` has exactly the size of `Self`, and by the trait's contract (c) every
        // bit pattern of that size is a valid value.
        unsafe {
            core::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                slot.as_mut_ptr().cast::<u8>(),
                bytes.len(),
            );
            Some(slot.assume_init_mut())
        }
    }
}

mod bits;
pub use bits::{
    confidence_flags, distance_flags, flags_distance, flags_score, reply_confidence, score_flags,
};

/// Object flag: `feature` holds the object's visual feature (`feature_dim` values).
pub const OBJECT_FEATURE: u32 = 1;
/// Object flag: `label` holds the object's label; without a feature the daemon embeds it with
/// its model's encoder (text mode).
pub const OBJECT_LABEL: u32 = 2;

/// Object flag: the detector's confidence is in bits 16..31 of `flags`
/// ([`OBJECT_SCORE_SHIFT`]), as `round(score * 65535)`; the pipeline makes an object below
/// `MIN_DETECTION_SCORE` (0.3) an obstacle only (docs/guides/runtime.md, rule 1). Added in
/// layout 1 without a layout change: the bits were zero, and refused when set, before.
pub const OBJECT_SCORE: u32 = 4;
/// Where a detection score starts in [`ObjectEntry::flags`].
pub const OBJECT_SCORE_SHIFT: u32 = 16;

/// One detected object: footprint in scene-frame metres, its visual feature and/or its label.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct ObjectEntry {
    /// The object's id (unique within the scene).
    pub id: u32,
    /// `OBJECT_FEATURE` | `OBJECT_LABEL`: at least one; `OBJECT_SCORE` with the score in bits
    /// 16..31 ([`score_flags`]).
    pub flags: u32,
    /// Footprint centre (x, y), metres.
    pub center: [f32; 2],
    /// Full footprint size (width, depth), metres.
    pub size: [f32; 2],
    /// The visual feature when `OBJECT_FEATURE`; entries from the scene's `feature_dim` on are
    /// ignored (zero).
    pub feature: [f32; MAX_FEATURE_DIM],
    /// The label when `OBJECT_LABEL` (UTF-8, at most 64 bytes, not only spaces or control
    /// characters).
    pub label: FixedStr<LABEL_LEN>,
}

/// What perception sees: published on the scene service, latest wins.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("lingo::SceneGraph/2-34915184")]
pub struct SceneGraph {
    /// The publisher's sequence number (a restarted publisher may start again from 1).
    pub sequence: u64,
    /// When the scene was captured: nanoseconds since the UNIX epoch (CLOCK_REALTIME).
    pub timestamp_ns: u64,
    /// Workspace lower-left corner, metres.
    pub workspace_min: [f32; 2],
    /// Workspace upper-right corner, metres.
    pub workspace_max: [f32; 2],
    /// Number of valid entries of `objects`.
    pub object_count: u32,
    /// Length of every object's feature (the encoder's dimension; 0 when no object has one).
    pub feature_dim: u32,
    /// Reserved, zero (keeps the layout free of padding).
    pub reserved: u32,
    /// The encoder that made the features (must be the model's `lingo.encoder.id` when any
    /// object has a feature).
    pub encoder_id: FixedStr<ENCODER_ID_LEN>,
    /// The objects; the first `object_count` are valid, in node order.
    pub objects: [ObjectEntry; MAX_OBJECTS],
}

// SAFETY: #[repr(C)] integers, floats and arrays of them, no padding (`layouts_have_the_documented_sizes_and_no_padding`
// and the descriptor tests, messages/tests.rs and layout.rs).
unsafe impl Zeroed for SceneGraph {}

/// A scene graph is full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Full {
    /// The capacity that was reached.
    pub capacity: usize,
}

impl fmt::Display for Full {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the message holds at most {} entries", self.capacity)
    }
}

impl std::error::Error for Full {}

/// A feature or embedding wider than [`MAX_FEATURE_DIM`] or of the wrong length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BadLength {
    /// The length required.
    pub expected: usize,
    /// The length given.
    pub found: usize,
}

impl fmt::Display for BadLength {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "expected {} values, found {}", self.expected, self.found)
    }
}

impl std::error::Error for BadLength {}

/// Why a value could not be written into a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FillError {
    /// No room for another entry.
    Full(Full),
    /// A vector of the wrong length, or wider than [`MAX_FEATURE_DIM`].
    Length(BadLength),
    /// A string over its field's capacity.
    TooLong(TooLong),
    /// A stated distance that is not positive and finite or that the relation's flag bits
    /// cannot hold ([`RELATION_DISTANCE_MAX`] tenths of a millimetre), or a relation index
    /// past the request's relations.
    Distance {
        /// The relation.
        relation: usize,
    },
    /// A detection score outside 0..=1 or NaN, or an object index past the scene's objects.
    Score {
        /// The object's index.
        object: usize,
    },
}

impl fmt::Display for FillError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FillError::Full(e) => e.fmt(f),
            FillError::Length(e) => e.fmt(f),
            FillError::TooLong(e) => e.fmt(f),
            FillError::Distance { relation } => write!(
                f,
                "relation {relation}: no such relation, or a distance that is not positive, \
                 finite and under {} m",
                f64::from(RELATION_DISTANCE_MAX) * 1e-4
            ),
            FillError::Score { object } => write!(
                f,
                "object {object}: no such object, or a detection score outside 0..=1 or NaN"
            ),
        }
    }
}

impl std::error::Error for FillError {}

impl From<TooLong> for FillError {
    fn from(e: TooLong) -> Self {
        FillError::TooLong(e)
    }
}

fn copy_vector(dst: &mut [f32; MAX_FEATURE_DIM], src: &[f32], dim: usize) -> Result<(), FillError> {
    if src.len() != dim || dim > MAX_FEATURE_DIM {
        return Err(FillError::Length(BadLength {
            expected: dim.min(MAX_FEATURE_DIM),
            found: src.len(),
        }));
    }
    dst[..dim].copy_from_slice(src);
    dst[dim..].fill(0.0);
    Ok(())
}

impl SceneGraph {
    /// Sets the header of an empty scene: sequence, capture time, workspace and encoder.
    pub fn begin(
        &mut self,
        sequence: u64,
        timestamp_ns: u64,
        workspace: ([f32; 2], [f32; 2]),
        encoder_id: &str,
        feature_dim: usize,
    ) -> Result<(), FillError> {
        if feature_dim > MAX_FEATURE_DIM {
            return Err(FillError::Length(BadLength {
                expected: MAX_FEATURE_DIM,
                found: feature_dim,
            }));
        }
        self.encoder_id.set(encoder_id)?;
        self.sequence = sequence;
        self.timestamp_ns = timestamp_ns;
        self.workspace_min = workspace.0;
        self.workspace_max = workspace.1;
        self.feature_dim = feature_dim as u32;
        self.object_count = 0;
        Ok(())
    }

    /// Appends an object; `feature` must have `feature_dim` values.
    pub fn push_object(
        &mut self,
        id: u32,
        center: [f32; 2],
        size: [f32; 2],
        feature: &[f32],
    ) -> Result<(), FillError> {
        let i = self.object_count as usize;
        if i >= MAX_OBJECTS {
            return Err(FillError::Full(Full { capacity: MAX_OBJECTS }));
        }
        let o = &mut self.objects[i];
        copy_vector(&mut o.feature, feature, self.feature_dim as usize)?;
        o.id = id;
        o.flags = OBJECT_FEATURE;
        o.center = center;
        o.size = size;
        o.label = FixedStr::EMPTY;
        self.object_count += 1;
        Ok(())
    }

    /// Appends an object with its label, and its feature when `feature` is given (else the
    /// daemon embeds the label). On error nothing is appended.
    pub fn push_labelled(
        &mut self,
        id: u32,
        center: [f32; 2],
        size: [f32; 2],
        label: &str,
        feature: Option<&[f32]>,
    ) -> Result<(), FillError> {
        let i = self.object_count as usize;
        if i >= MAX_OBJECTS {
            return Err(FillError::Full(Full { capacity: MAX_OBJECTS }));
        }
        let text = FixedStr::new(label)?;
        match feature {
            Some(f) => self.push_object(id, center, size, f)?,
            None => {
                let o = &mut self.objects[i];
                o.id = id;
                o.flags = 0;
                o.center = center;
                o.size = size;
                o.feature.fill(0.0);
                self.object_count += 1;
            }
        }
        let o = &mut self.objects[i];
        o.label = text;
        o.flags |= OBJECT_LABEL;
        Ok(())
    }

    /// Sets the detection score of the object appended last (`index` counts from 0), as
    /// [`score_flags`] encodes it; a score outside 0..=1 or NaN is an error and changes nothing.
    pub fn set_score(&mut self, index: usize, score: f32) -> Result<(), FillError> {
        let bad = FillError::Score { object: index };
        let bits = score_flags(score).ok_or(bad)?;
        if index >= self.object_count as usize {
            return Err(bad);
        }
        let o = &mut self.objects[index];
        o.flags = (o.flags & !(OBJECT_SCORE | (u32::MAX << OBJECT_SCORE_SHIFT))) | bits;
        Ok(())
    }

    /// The valid objects (clamped to the capacity, whatever `object_count` says).
    pub fn objects(&self) -> &[ObjectEntry] {
        &self.objects[..(self.object_count as usize).min(MAX_OBJECTS)]
    }

    /// The feature of an object, `feature_dim` values (clamped to the capacity).
    pub fn feature<'a>(&self, object: &'a ObjectEntry) -> &'a [f32] {
        &object.feature[..(self.feature_dim as usize).min(MAX_FEATURE_DIM)]
    }

    /// True when some valid object carries a feature (then the encoder id and dimension must
    /// be the model's).
    pub fn has_features(&self) -> bool {
        self.objects().iter().any(|o| o.flags & OBJECT_FEATURE != 0)
    }
}

/// Relation flag: `ref_emb` and `pred_emb` hold the embeddings (embedded mode); without it the
/// daemon embeds `reference` and the predicate's phrase (text mode).
pub const RELATION_EMBEDDED: u32 = 1;
/// Relation flag: the instruction states a distance for this relation ("10 cm left of"): the
/// gap in tenths of a millimetre is `flags >> RELATION_DISTANCE_SHIFT` (24 bits, up to about
/// 1.6 km; docs/guides/runtime.md, rule 9). Added in layout 1 without a layout change: the
/// bits were zero before.
pub const RELATION_DISTANCE: u32 = 2;
/// Relation flag, with [`RELATION_DISTANCE`]: the distance is a ring around the reference
/// ("10 cm from X") rather than a gap on the relation's side.
pub const RELATION_RING: u32 = 4;
/// Where a stated distance starts in [`RelationEntry::flags`].
pub const RELATION_DISTANCE_SHIFT: u32 = 8;
/// The largest stated distance a relation entry carries, tenths of a millimetre.
pub const RELATION_DISTANCE_MAX: u32 = (1 << (32 - RELATION_DISTANCE_SHIFT)) - 1;

/// One (reference, predicate) pair, embedded by the client or in text.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct RelationEntry {
    /// The reference phrase's embedding when `RELATION_EMBEDDED`; the request's
    /// `embedding_dim` values.
    pub ref_emb: [f32; MAX_FEATURE_DIM],
    /// The predicate's embedding when `RELATION_EMBEDDED`.
    pub pred_emb: [f32; MAX_FEATURE_DIM],
    /// The canonical predicate as lingo-core's code (`Predicate::code`: "left" 0 .. "far" 11,
    /// "between" 12: two entries in a row, A's and B's).
    pub predicate: u32,
    /// `RELATION_EMBEDDED`, or 0 for text mode; with [`RELATION_DISTANCE`] (and
    /// [`RELATION_RING`]) a stated distance in the bits from [`RELATION_DISTANCE_SHIFT`].
    pub flags: u32,
    /// The reference phrase (text mode: what the daemon embeds; embedded mode: for logs).
    pub reference: FixedStr<PHRASE_LEN>,
}

/// Request flag: `source_id` names an object of the scene (its footprint shapes the mask).
pub const SOURCE_ID_KNOWN: u32 = 1;
/// Request flag: `source_size` holds the moved object's footprint.
pub const SOURCE_SIZE_KNOWN: u32 = 2;
/// Request flag: `source_label` names the moved object by its label (matched to the scene's
/// labels; no match, or two equally good matches, is an error reply).
pub const SOURCE_LABEL_KNOWN: u32 = 4;

/// Request option: leave the entropy out (the reply's `entropy` is NaN and `REPLY_NO_ENTROPY`
/// is set). With `top_k` 0 the goal search is then the goal's alone, without the mass pass
/// over the grid that the entropy and the alternatives' shares need.
pub const REQUEST_NO_ENTROPY: u32 = 1;

/// An instruction parsed and embedded by the client: the grounding service's request.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("lingo::GroundRequest/2-ac3842bc")]
pub struct GroundRequest {
    /// The client's sequence number, echoed in the reply.
    pub sequence: u64,
    /// The oldest scene sequence the client accepts (0: any scene that is not stale).
    pub min_scene_sequence: u64,
    /// Number of valid entries of `relations`, 1 ..= 8, in instruction order.
    pub relation_count: u32,
    /// Length of every embedding (the encoder's dimension; 0 when no relation is embedded).
    pub embedding_dim: u32,
    /// `SOURCE_ID_KNOWN` or `SOURCE_LABEL_KNOWN` (not both), optionally | `SOURCE_SIZE_KNOWN`;
    /// or 0 (the robot moves itself: the goal is a point).
    pub source_flags: u32,
    /// The moved object's id in the scene, when `SOURCE_ID_KNOWN`.
    pub source_id: u32,
    /// The moved object's footprint (width, depth), metres, when `SOURCE_SIZE_KNOWN`.
    pub source_size: [f32; 2],
    /// How many ranked alternatives to return (at most 8).
    pub top_k: u32,
    /// The encoder that made the embeddings (must be the model's when any relation is
    /// embedded).
    pub encoder_id: FixedStr<ENCODER_ID_LEN>,
    /// The moved object's label, when `SOURCE_LABEL_KNOWN`.
    pub source_label: FixedStr<LABEL_LEN>,
    /// `REQUEST_NO_ENTROPY`, or 0 (the entropy is computed). Unknown bits are refused.
    pub options: u32,
    /// The relations; the first `relation_count` are valid.
    pub relations: [RelationEntry; MAX_RELATIONS],
}

// SAFETY: #[repr(C)] integers, floats and arrays of them, no padding (`layouts_have_the_documented_sizes_and_no_padding`
// and the descriptor tests, messages/tests.rs and layout.rs).
unsafe impl Zeroed for GroundRequest {}

impl GroundRequest {
    /// Sets the header of an empty request; a request in text mode only may pass `""` and 0.
    pub fn begin(
        &mut self,
        sequence: u64,
        encoder_id: &str,
        embedding_dim: usize,
    ) -> Result<(), FillError> {
        if embedding_dim > MAX_FEATURE_DIM {
            return Err(FillError::Length(BadLength {
                expected: MAX_FEATURE_DIM,
                found: embedding_dim,
            }));
        }
        self.encoder_id.set(encoder_id)?;
        self.sequence = sequence;
        self.embedding_dim = embedding_dim as u32;
        self.relation_count = 0;
        self.top_k = 3;
        Ok(())
    }

    /// Appends an embedded relation; both embeddings must have `embedding_dim` values.
    pub fn push_relation(
        &mut self,
        reference: &str,
        predicate: lingo_core::Predicate,
        ref_emb: &[f32],
        pred_emb: &[f32],
    ) -> Result<(), FillError> {
        let i = self.relation_count as usize;
        if i >= MAX_RELATIONS {
            return Err(FillError::Full(Full { capacity: MAX_RELATIONS }));
        }
        let dim = self.embedding_dim as usize;
        let r = &mut self.relations[i];
        copy_vector(&mut r.ref_emb, ref_emb, dim)?;
        copy_vector(&mut r.pred_emb, pred_emb, dim)?;
        // A phrase too long for the log field is shortened: the model only sees the embedding.
        r.reference.set_truncated(reference);
        r.predicate = predicate.code();
        r.flags = RELATION_EMBEDDED;
        self.relation_count += 1;
        Ok(())
    }

    /// Appends a relation in text: the daemon embeds `reference` and the predicate's phrase.
    /// A reference over [`PHRASE_LEN`] bytes is an error (it is what the model sees).
    pub fn push_text_relation(
        &mut self,
        reference: &str,
        predicate: lingo_core::Predicate,
    ) -> Result<(), FillError> {
        let i = self.relation_count as usize;
        if i >= MAX_RELATIONS {
            return Err(FillError::Full(Full { capacity: MAX_RELATIONS }));
        }
        let text = FixedStr::new(reference)?;
        let r = &mut self.relations[i];
        r.ref_emb.fill(0.0);
        r.pred_emb.fill(0.0);
        r.reference = text;
        r.predicate = predicate.code();
        r.flags = 0;
        self.relation_count += 1;
        Ok(())
    }

    /// States a distance for relation `relation` ("10 cm left of": a gap of `metres`; `ring`
    /// for "10 cm from"), kept in its flag bits ([`RELATION_DISTANCE`]).
    pub fn set_distance(
        &mut self,
        relation: usize,
        metres: f32,
        ring: bool,
    ) -> Result<(), FillError> {
        let bits = distance_flags(metres, ring).ok_or(FillError::Distance { relation })?;
        if relation >= self.relation_count as usize {
            return Err(FillError::Distance { relation });
        }
        let r = &mut self.relations[relation];
        r.flags = (r.flags & RELATION_EMBEDDED) | bits;
        Ok(())
    }

    /// Names the moved object by id.
    pub fn set_source_id(&mut self, id: u32) {
        self.source_flags = (self.source_flags & !SOURCE_LABEL_KNOWN) | SOURCE_ID_KNOWN;
        self.source_id = id;
        self.source_label = FixedStr::EMPTY;
    }

    /// Names the moved object by its label.
    pub fn set_source_label(&mut self, label: &str) -> Result<(), FillError> {
        self.source_label.set(label)?;
        self.source_flags = (self.source_flags & !SOURCE_ID_KNOWN) | SOURCE_LABEL_KNOWN;
        self.source_id = 0;
        Ok(())
    }

    /// True when some valid relation is embedded (then the encoder id and dimension must be
    /// the model's).
    pub fn has_embeddings(&self) -> bool {
        self.relations().iter().any(|r| r.flags & RELATION_EMBEDDED != 0)
    }

    /// The valid relations (clamped to the capacity).
    pub fn relations(&self) -> &[RelationEntry] {
        &self.relations[..(self.relation_count as usize).min(MAX_RELATIONS)]
    }
}

/// Why a request got no goal. `Ok` is zero so that a zeroed reply is a success shell. The
/// numbers come from lingo-core's one status table (`lingo_core::status`, docs/contracts/status-codes.md).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorCode {
    /// A goal was found.
    Ok = Status::Ok.ipc_discriminant(),
    /// No scene has been received yet.
    NoScene = Status::NoScene.ipc_discriminant(),
    /// The latest scene is older than the staleness limit or than `min_scene_sequence`.
    StaleScene = Status::StaleScene.ipc_discriminant(),
    /// The latest scene is malformed (counts over capacity, NaN or infinity, bad footprints,
    /// duplicate ids, no objects).
    InvalidScene = Status::InvalidScene.ipc_discriminant(),
    /// The scene's or the request's encoder id is not the model's.
    UnknownEncoder = Status::UnknownEncoder.ipc_discriminant(),
    /// The scene's or the request's dimension is not the model's.
    DimensionMismatch = Status::DimensionMismatch.ipc_discriminant(),
    /// The request is malformed (no relation or more than 8, NaN or infinity in an
    /// embedding, top_k over 8, unknown flag or option bits, bad strings, bad source footprint).
    InvalidRequest = Status::InvalidRequest.ipc_discriminant(),
    /// `SOURCE_ID_KNOWN` names an id the scene does not have.
    UnknownSource = Status::UnknownSource.ipc_discriminant(),
    /// The estimator or the goal search failed (e.g. non-finite model outputs, no free cell
    /// for the footprint).
    GroundingFailed = Status::GroundingFailed.ipc_discriminant(),
    /// A label or phrase the daemon is to embed is not UTF-8, over its capacity, empty, or
    /// only spaces and control characters.
    InvalidText = Status::InvalidText.ipc_discriminant(),
    /// A relation's predicate code is not one of lingo-core's.
    UnknownPredicate = Status::UnknownPredicate.ipc_discriminant(),
    /// `SOURCE_LABEL_KNOWN` names a label no object of the scene matches.
    UnknownSourceLabel = Status::UnknownSourceLabel.ipc_discriminant(),
    /// `SOURCE_LABEL_KNOWN` names a label that two or more objects match equally well.
    AmbiguousSourceLabel = Status::AmbiguousSourceLabel.ipc_discriminant(),
    /// A bridge (lingo-bridge, docs/guides/bridge.md) could not carry the request to the daemon's
    /// host and back: no bridge there, no answer in time, or its queue full. The daemon never
    /// sends it.
    BridgeFailed = Status::BridgeFailed.ipc_discriminant(),
}

impl ErrorCode {
    /// Every code, in numeric order.
    pub const ALL: [ErrorCode; 14] = [
        ErrorCode::Ok,
        ErrorCode::NoScene,
        ErrorCode::StaleScene,
        ErrorCode::InvalidScene,
        ErrorCode::UnknownEncoder,
        ErrorCode::DimensionMismatch,
        ErrorCode::InvalidRequest,
        ErrorCode::UnknownSource,
        ErrorCode::GroundingFailed,
        ErrorCode::InvalidText,
        ErrorCode::UnknownPredicate,
        ErrorCode::UnknownSourceLabel,
        ErrorCode::AmbiguousSourceLabel,
        ErrorCode::BridgeFailed,
    ];

    /// The code for a wire value (`None` for a value this version does not know).
    pub fn from_u32(v: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|c| *c as u32 == v)
    }

    /// A short stable name, e.g. `"stale-scene"` (the status table's).
    pub const fn name(self) -> &'static str {
        self.status().name()
    }

    /// The code's row in lingo-core's one status table: its name, class (and so a tool's exit
    /// status) and its numbers in the other interfaces.
    pub const fn status(self) -> Status {
        match Status::from_ipc(self as u32) {
            Some(s) => s,
            None => panic!("every IPC code has a row in the status table"),
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One ranked alternative goal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct AlternativeEntry {
    /// The goal, scene frame, metres.
    pub xy: [f32; 2],
    /// `sum_i log Z_i` at the goal.
    pub log_density: f32,
    /// The alternative's share of the grid mass, in [0, 1].
    pub mass_share: f32,
}

/// The grounding service's response, also published on the goal service.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("lingo::GroundReply/2-f970abb5")]
pub struct GroundReply {
    /// The request's sequence number.
    pub request_sequence: u64,
    /// The sequence number of the scene the goal was grounded in (0 when none was used).
    pub scene_sequence: u64,
    /// An [`ErrorCode`] as `u32`; the goal fields are meaningful only when it is 0.
    pub error: u32,
    /// Number of relation steps run.
    pub step_count: u32,
    /// The goal, scene frame, metres.
    pub goal: [f32; 2],
    /// `sum_i log Z_i` at the goal.
    pub log_density: f32,
    /// Entropy (nats) of the grid distribution; NaN when the request asked for none
    /// (`REPLY_NO_ENTROPY`).
    pub entropy: f32,
    /// The goal's grid cell (ix, iy).
    pub cell: [u32; 2],
    /// Number of valid entries of `alternatives`.
    pub alternative_count: u32,
    /// Microseconds the daemon spent on the request (validation, steps, goal search).
    pub compute_us: u32,
    /// Up to 8 distinct goals, best first.
    pub alternatives: [AlternativeEntry; MAX_ALTERNATIVES],
    /// What went wrong, in words (empty on success).
    pub message: FixedStr<MESSAGE_LEN>,
    /// The moved object's id, when `REPLY_SOURCE` (a label in the request resolved to it).
    pub source_id: u32,
    /// `REPLY_SOURCE` | `REPLY_CONTAINED` | `REPLY_NO_ENTROPY` | `REPLY_CONFIDENCE`, or 0;
    /// with `REPLY_CONFIDENCE`, the goal's success probability in bits 16..31
    /// ([`REPLY_CONFIDENCE_SHIFT`], [`reply_confidence`]).
    pub flags: u32,
    /// Reserved, zero (keeps the layout free of padding).
    pub reserved: u32,
}

/// Reply flag: `source_id` is the moved object of the scene.
pub const REPLY_SOURCE: u32 = 1;
/// Reply flag: the goal was searched inside the container of an "in" relation.
pub const REPLY_CONTAINED: u32 = 2;
/// Reply flag: the request asked for no entropy (`REQUEST_NO_ENTROPY`); `entropy` is NaN.
pub const REPLY_NO_ENTROPY: u32 = 4;
/// Reply flag: the goal's success probability (lingo-runtime's `Placement::confidence`) is in
/// bits 16..31 of `flags` ([`REPLY_CONFIDENCE_SHIFT`]), as `round(p * 65535)`; absent when
/// the daemon's model has no confidence file or the request asked for no entropy or no
/// alternatives. Added in layout 1 without a layout change: the bits were zero before.
pub const REPLY_CONFIDENCE: u32 = 8;
/// Where the success probability starts in [`GroundReply::flags`].
pub const REPLY_CONFIDENCE_SHIFT: u32 = 16;

// SAFETY: #[repr(C)] integers, floats and arrays of them, no padding (`layouts_have_the_documented_sizes_and_no_padding`
// and the descriptor tests, messages/tests.rs and layout.rs).
unsafe impl Zeroed for GroundReply {}

impl GroundReply {
    /// The error code (`None` for a value this version does not know).
    pub fn code(&self) -> Option<ErrorCode> {
        ErrorCode::from_u32(self.error)
    }

    /// True when the reply carries a goal.
    pub fn is_ok(&self) -> bool {
        self.error == ErrorCode::Ok as u32
    }

    /// The valid alternatives (clamped to the capacity).
    pub fn alternatives(&self) -> &[AlternativeEntry] {
        &self.alternatives[..(self.alternative_count as usize).min(MAX_ALTERNATIVES)]
    }

    /// Turns the reply into an error reply with `code` and `message`, clearing the goal.
    pub fn set_error(&mut self, code: ErrorCode, message: &str) {
        self.error = code as u32;
        self.goal = [0.0; 2];
        self.log_density = 0.0;
        self.entropy = 0.0;
        self.cell = [0; 2];
        self.alternative_count = 0;
        self.source_id = 0;
        self.flags = 0;
        self.message.set_truncated(message);
    }
}

/// Nanoseconds since the UNIX epoch now (CLOCK_REALTIME); 0 if the clock is before 1970.
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests;
