//! lingo-export's integration tests, one binary: the ONNX parity checks against tract and the
//! `lingo-export` command line.

mod cli;
mod parity;
