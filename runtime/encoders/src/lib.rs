//! lingo-encoders: the text encoders, one interface for every way lingo turns a phrase into a
//! vector, and the lexicon label matching reads. This is what lingo-runtime embeds text with at
//! serve time; the tools that make its committed files (the WordNet reader, the retrofit of the
//! word table, the distillation of the static table, the lexicon's builder) are lingo-wordtools,
//! a host tool above it. The `static` and `hash` encoders need no tract; `minilm` is behind the
//! `minilm` feature.
//!
//! The estimator sees the reference phrase, the predicate and every object's visual feature as
//! vectors of the encoder's dimension. A model stores the encoder's `id` and `dim` in its
//! metadata so that it is never run with the wrong encoder ([`load_by_id`] refuses a mismatch).
//!
//! Four encoders implement [`TextEncoder`]:
//! - `minilm` ([`MiniLm`]): paraphrase-MiniLM-L3-v2 run through tract, BERT WordPiece
//!   tokenisation from the `tokenizers` crate, mean pooling over the tokens (including [CLS] and
//!   [SEP], as sentence-transformers does), L2-normalised. 384 dimensions. It needs the files
//!   that `scripts/fetch-encoders.sh` installs.
//! - `static` ([`StaticEncoder`], the default): a token-embedding table distilled from `minilm`
//!   (Model2Vec's technique) and compiled into the binary from `models/`; tokenise, look up,
//!   mean-pool, normalise. No setup step, no tract at run time.
//! - `static-v2` ([`StaticEncoder::embedded_v2`]): the same table with a word table over it,
//!   whole-word vectors retrofitted to WordNet (`lingo encoders retrofit`,
//!   models/static-encoder.md); one unit vector per word, summed and normalised.
//! - `hash` ([`HashEncoder`]): hashed word unigrams, bigrams and character 3-5-grams; no files
//!   at all, and no notion of meaning (a last resort and a test baseline).
//!
//! # Inputs with no obvious vector (the same rules for all three encoders)
//! - Text that leaves no content token once normalised (the empty string, only whitespace,
//!   only control characters, only `[PAD]`) is an error, [`EncodeError::Empty`]: a caller never
//!   gets a vector that means nothing.
//! - Long text is truncated, never rejected: `minilm` and `static` keep the first
//!   [`MAX_CONTENT_TOKENS`] WordPiece tokens (the model limit used here is [`MAX_TOKENS`]
//!   tokens including [CLS] and [SEP], the sequence length the tokenizer files were made for);
//!   `hash` keeps the first [`MAX_HASH_CHARS`] characters.
//! - Non-ASCII text is lower-cased and stripped of accents as BERT-uncased does ("Café" and
//!   "cafe" encode alike); characters outside the vocabulary become `[UNK]`, which has a vector
//!   of its own, so "🙂" gives a defined vector. `hash` keeps every alphanumeric Unicode
//!   character.
//! - Control characters (and NUL, and U+FFFD) are removed before tokenising.
//!
//! Every vector returned has length `dim()` and unit L2 norm.
//!
//! # Errors
//! Every fallible function returns a typed error of its own operation ([`EncodeError`],
//! [`LoadError`], [`StaticEncoderError`], [`MiniLmError`], [`HashEncoderError`],
//! [`TokenizerError`], [`FileCheckError`], [`TableError`], [`WordTableError`],
//! [`LexiconError`]). Each message is complete on its own: an error that wraps another
//! includes that error's message, and its `source()` is the wrapped error's own source, so a
//! printed chain never says a thing twice.

pub mod detectors;
mod files;
mod hash;
pub mod lexicon;
#[cfg(feature = "minilm")]
mod minilm;
mod static_enc;
mod table;
mod wordpiece;
mod words;

use std::fmt;
use std::str::FromStr;

pub use files::{
    DIR_ENV, EncoderFiles, FileCheckError, MINILM_ONNX_SHA256, sha256_bytes as sha256_hex,
};
pub use hash::{HashEncoder, HashEncoderError};
pub use lexicon::{Cover, Lexicon, LexiconError, Link};
#[cfg(feature = "minilm")]
pub use minilm::MiniLm;
pub use static_enc::{StaticEncoder, StaticEncoderError, VOCAB_TXT};
pub use table::{StaticTable, TableError, Weighting};
pub use wordpiece::{CLS_ID, SEP_ID, TokenizerError};
pub use words::{MAX_KEY_WORDS, WordTable, WordTableError};

/// The width of `minilm`'s hidden states and so of its every vector (the distillation of the
/// static table reads its token vectors at this width).
pub const MINILM_DIM: usize = 384;

/// The longest token sequence `minilm` sees, [CLS] and [SEP] included; longer text is truncated.
pub const MAX_TOKENS: usize = 128;

/// The most WordPiece tokens of a text that `minilm` and `static` use (`MAX_TOKENS` less the two
/// special tokens).
pub const MAX_CONTENT_TOKENS: usize = MAX_TOKENS - 2;

/// The most characters of a text that `hash` uses.
pub const MAX_HASH_CHARS: usize = 4096;

/// A text encoder.
pub trait TextEncoder: Send + Sync {
    /// A stable identifier, e.g. `"minilm"`, `"static"` or `"hash"`, plus any version suffix.
    fn id(&self) -> &str;

    /// The length of every vector `encode` returns.
    fn dim(&self) -> usize;

    /// Encodes one phrase into a vector of length `dim()`.
    fn encode(&self, text: &str) -> Result<Vec<f32>, EncodeError>;

    /// Encodes several phrases; the default encodes them one at a time.
    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, EncodeError> {
        texts.iter().map(|t| self.encode(t)).collect()
    }
}

/// Why a phrase could not be encoded.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The text has no content token once normalised (empty, whitespace or control
    /// characters only).
    Empty,
    /// The tokenizer itself failed (it reports its own message).
    Tokenizer(String),
    /// The model failed to run (tract reports its own message).
    Model(String),
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => f.write_str(
                "cannot encode text with no words (empty, whitespace or control characters only)",
            ),
            Self::Tokenizer(m) => write!(f, "tokenizer failed: {m}"),
            Self::Model(m) => write!(f, "text encoder model failed: {m}"),
        }
    }
}

impl std::error::Error for EncodeError {}

/// The three kinds of encoder, as named on the command line and at the start of an id.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncoderKind {
    /// paraphrase-MiniLM-L3-v2 through tract.
    MiniLm,
    /// The committed static table distilled from `minilm`.
    Static,
    /// The static table with the committed WordNet word table over it.
    StaticV2,
    /// Hashed n-grams.
    Hash,
}

impl EncoderKind {
    /// All kinds, in the order reports list them.
    pub const ALL: [EncoderKind; 4] =
        [EncoderKind::MiniLm, EncoderKind::Static, EncoderKind::StaticV2, EncoderKind::Hash];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::MiniLm => "minilm",
            Self::Static => "static",
            Self::StaticV2 => "static-v2",
            Self::Hash => "hash",
        }
    }

    /// The kind whose ids start with `id`'s first dash-separated word (`static-v2-...` ids
    /// are [`EncoderKind::StaticV2`]).
    pub fn of_id(id: &str) -> Option<Self> {
        if id.starts_with("static-v2-") {
            return Some(Self::StaticV2);
        }
        id.split('-').next().and_then(|k| k.parse().ok())
    }
}

impl fmt::Display for EncoderKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the four encoders' (see [`EncoderKind`]'s `FromStr`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownEncoderKind {
    /// The name given.
    pub name: String,
}

impl fmt::Display for UnknownEncoderKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown text encoder `{}` (expected minilm, static, static-v2 or hash)",
            self.name
        )
    }
}

impl std::error::Error for UnknownEncoderKind {}

impl FromStr for EncoderKind {
    type Err = UnknownEncoderKind;

    fn from_str(s: &str) -> Result<Self, UnknownEncoderKind> {
        match s {
            "minilm" => Ok(Self::MiniLm),
            "static" => Ok(Self::Static),
            "static-v2" => Ok(Self::StaticV2),
            "hash" => Ok(Self::Hash),
            _ => Err(UnknownEncoderKind { name: s.to_owned() }),
        }
    }
}

/// Why `minilm` could not be loaded ([`MiniLm::load`]).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum MiniLmError {
    /// An installed file is missing, unreadable or not the pinned one.
    Files(FileCheckError),
    /// The installed tokenizer could not be read.
    Tokenizer(TokenizerError),
    /// tract could not load or optimise the ONNX model.
    Model {
        /// The ONNX file.
        path: std::path::PathBuf,
        /// tract's message, with its causes.
        message: String,
    },
}

impl fmt::Display for MiniLmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Files(e) => e.fmt(f),
            Self::Tokenizer(e) => e.fmt(f),
            Self::Model { path, message } => {
                write!(f, "cannot load the minilm model {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for MiniLmError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Files(e) => e.source(),
            Self::Tokenizer(e) => e.source(),
            Self::Model { .. } => None,
        }
    }
}

impl From<FileCheckError> for MiniLmError {
    fn from(e: FileCheckError) -> Self {
        Self::Files(e)
    }
}

impl From<TokenizerError> for MiniLmError {
    fn from(e: TokenizerError) -> Self {
        Self::Tokenizer(e)
    }
}

/// Why [`load`] or [`load_by_id`] gave no encoder.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum LoadError {
    /// `minilm` was asked for, but this build has no `minilm` feature.
    MiniLmNotBuilt,
    /// The id's first word names no encoder.
    UnknownId {
        /// The id asked for.
        id: String,
    },
    /// The encoder this build has is not the one the id names (another table, version or
    /// dimension).
    Mismatch {
        /// The id asked for (a model's metadata).
        wanted: String,
        /// The id of this build's encoder of that kind.
        found: String,
    },
    /// `minilm` failed to load.
    MiniLm(MiniLmError),
    /// The compiled-in static table or word table failed its checks.
    Static(StaticEncoderError),
    /// A hash encoder id or dimension is invalid.
    Hash(HashEncoderError),
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MiniLmNotBuilt => f.write_str(
                "the minilm encoder is not in this build (lingo-encoders without its `minilm` feature)",
            ),
            Self::UnknownId { id } => write!(f, "the encoder id `{id}` names no known encoder"),
            Self::Mismatch { wanted, found } => write!(
                f,
                "the model wants text encoder `{wanted}` but this build has `{found}`; re-export the model or use the matching table"
            ),
            Self::MiniLm(e) => e.fmt(f),
            Self::Static(e) => e.fmt(f),
            Self::Hash(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::MiniLm(e) => e.source(),
            Self::Static(e) => e.source(),
            Self::Hash(e) => e.source(),
            _ => None,
        }
    }
}

impl From<MiniLmError> for LoadError {
    fn from(e: MiniLmError) -> Self {
        Self::MiniLm(e)
    }
}

impl From<StaticEncoderError> for LoadError {
    fn from(e: StaticEncoderError) -> Self {
        Self::Static(e)
    }
}

impl From<HashEncoderError> for LoadError {
    fn from(e: HashEncoderError) -> Self {
        Self::Hash(e)
    }
}

/// Loads an encoder of the given kind with its default files: `minilm` from
/// [`EncoderFiles::locate`], `static` from the table compiled into the binary, `static-v2`
/// from that table and the word table compiled in, `hash` with
/// [`HashEncoder::DEFAULT_DIM`] dimensions.
pub fn load(kind: EncoderKind) -> Result<Box<dyn TextEncoder>, LoadError> {
    Ok(match kind {
        #[cfg(feature = "minilm")]
        EncoderKind::MiniLm => Box::new(MiniLm::load(&EncoderFiles::locate())?),
        #[cfg(not(feature = "minilm"))]
        EncoderKind::MiniLm => return Err(LoadError::MiniLmNotBuilt),
        EncoderKind::Static => Box::new(StaticEncoder::embedded()?),
        EncoderKind::StaticV2 => Box::new(StaticEncoder::embedded_v2()?),
        EncoderKind::Hash => Box::new(HashEncoder::new(HashEncoder::DEFAULT_DIM)?),
    })
}

/// Loads the encoder a model's metadata names and checks that it is exactly that encoder (same
/// id, hence same files, version and dimension); a `hash-v1-d<D>` id builds that dimension.
pub fn load_by_id(id: &str) -> Result<Box<dyn TextEncoder>, LoadError> {
    let kind = EncoderKind::of_id(id).ok_or_else(|| LoadError::UnknownId { id: id.to_owned() })?;
    let encoder: Box<dyn TextEncoder> = match kind {
        EncoderKind::Hash => Box::new(HashEncoder::from_id(id)?),
        other => load(other)?,
    };
    if encoder.id() != id {
        return Err(LoadError::Mismatch { wanted: id.to_owned(), found: encoder.id().to_owned() });
    }
    Ok(encoder)
}

/// Cosine similarity of two vectors of equal length (0 when either is the zero vector).
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    let (mut ab, mut aa, mut bb) = (0.0f32, 0.0f32, 0.0f32);
    for (x, y) in a.iter().zip(b) {
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    if aa == 0.0 || bb == 0.0 { 0.0 } else { ab / (aa.sqrt() * bb.sqrt()) }
}

/// Scales `v` to unit L2 norm; returns false (and leaves `v` alone) when it is the zero vector
/// or not finite.
pub fn normalize(v: &mut [f32]) -> bool {
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if norm == 0.0 || !norm.is_finite() {
        return false;
    }
    v.iter_mut().for_each(|x| *x /= norm);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_of_known_vectors() {
        assert_eq!(cosine(&[1.0, 0.0], &[0.0, 1.0]), 0.0);
        assert!((cosine(&[1.0, 1.0], &[2.0, 2.0]) - 1.0).abs() < 1e-6);
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 0.0]), 0.0);
    }

    #[test]
    fn kinds_parse_and_come_from_ids() {
        for kind in EncoderKind::ALL {
            assert_eq!(kind.name().parse::<EncoderKind>().unwrap(), kind);
        }
        assert_eq!(EncoderKind::of_id("hash-v1-d256"), Some(EncoderKind::Hash));
        assert_eq!(EncoderKind::of_id("static-v1-d192-0123abcd"), Some(EncoderKind::Static));
        assert_eq!(EncoderKind::of_id("static-v2-d192-0123abcd"), Some(EncoderKind::StaticV2));
        assert_eq!(EncoderKind::of_id("minilm-l3-v2"), Some(EncoderKind::MiniLm));
        assert_eq!(EncoderKind::of_id("clip-vit"), None);
        let e = "CLIP".parse::<EncoderKind>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown text encoder `CLIP` (expected minilm, static, static-v2 or hash)"
        );
    }

    #[test]
    fn load_by_id_refuses_unknown_and_mismatched_ids() {
        let unknown = load_by_id("clip-vit-b32").err().expect("an unknown id");
        assert_eq!(unknown, LoadError::UnknownId { id: "clip-vit-b32".into() });
        assert_eq!(unknown.to_string(), "the encoder id `clip-vit-b32` names no known encoder");
        // A static id with another table hash must not silently load this build's table.
        let other = load_by_id("static-v1-d192-00000000").err().expect("another table");
        assert!(
            matches!(&other, LoadError::Mismatch { wanted, .. } if wanted == "static-v1-d192-00000000"),
            "{other}"
        );
        assert!(other.to_string().contains("but this build has `static-v1-d192-"), "{other}");
        let v2 = load(EncoderKind::StaticV2).unwrap();
        assert!(v2.id().starts_with("static-v2-d192-"));
        assert_eq!(load_by_id(v2.id()).unwrap().id(), v2.id());
        assert!(load_by_id("static-v2-d192-00000000").is_err());
        let h = load_by_id("hash-v1-d64").unwrap();
        assert_eq!(h.dim(), 64);
        assert!(matches!(load_by_id("hash-v1-d4"), Err(LoadError::Hash(_))));
    }

    #[test]
    fn normalize_leaves_zero_vectors_alone() {
        let mut z = [0.0f32; 3];
        assert!(!normalize(&mut z));
        let mut v = [3.0f32, 4.0];
        assert!(normalize(&mut v));
        assert!((v[0] - 0.6).abs() < 1e-6 && (v[1] - 0.8).abs() < 1e-6);
    }
}
