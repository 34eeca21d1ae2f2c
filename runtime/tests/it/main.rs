//! lingo-runtime's integration tests: estimator files written at test time by lingo-export's
//! library, run through the real tract runtime.

mod calibration;
mod common;
mod contract;
mod geometry;
mod layout;
mod parity;
mod pinning;
mod scale;
mod session;
