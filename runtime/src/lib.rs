//! lingo-runtime: runs the exported estimator one relation step at a time and serves goals.
//!
//! Not written yet beyond this crate root: the tract session and the iceoryx2 service are the
//! subject of the runtime issue. What exists is re-exported core so dependants build.

pub use lingo_core as core;
