//! The benchmark suite: the paper's 20 tasks, their episode generators, grounders and scoring.

pub mod check;
pub mod cli;
pub mod dataset;
pub mod episode;
pub mod eval;
pub mod generate;
pub mod grounder;
pub mod lingo;
pub mod plot;
pub mod rng;
pub mod task;
pub mod vocab;
