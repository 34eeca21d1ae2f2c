//! `lingo encoders`: the quality report, the static-table distillation and one-off encoding.
//! The encoders themselves are the lingo-encoders crate, re-exported here; the distillation,
//! the retrofit and the lexicon's builder are lingo-wordtools.

mod cli_impl;
pub mod detector_pairs;
pub mod eval;
pub mod matching;
pub mod vocab;

pub use cli_impl::{EncodersCommand, run as cli};
pub use lingo_encoders::*;
