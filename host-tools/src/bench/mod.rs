//! `lingo bench`: the benchmark suite's command line, the `lingo` grounder (the trained
//! estimator through lingo-runtime's pipeline) and the plots. The suite itself (tasks,
//! generators, scoring, baselines, evaluation) is the lingo-suite crate, re-exported here.

pub mod calibrate;
pub mod cli;
mod common;
pub mod confidence;
pub mod lingo;
pub mod plot;
pub mod robust;
pub use lingo_suite::{check, dataset, episode, eval, generate, grounder, rng, task, vocab};
