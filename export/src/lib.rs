//! lingo-export: trains the LINGO-Space estimator and writes it as ONNX.
//!
//! Not written yet beyond this crate root: the network, training loop and ONNX writer are the
//! subject of the estimator issue.

pub use lingo_core as core;
