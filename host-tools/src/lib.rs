//! lingo-host-tools: what runs on the host around the runtime (parsers, encoders, scene files,
//! the benchmark suite, plots, IPC clients) and the `lingo` binary.

pub mod bench;
pub mod encoders;
pub mod ground;
pub mod ipc;
pub mod parse;
pub mod scene_file;
