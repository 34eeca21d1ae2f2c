//! The benchmark suite: the paper's 20 tasks, their episode generators, grounders and scoring.

pub mod check;
pub mod episode;
pub mod generate;
pub mod rng;
pub mod task;
pub mod vocab;
