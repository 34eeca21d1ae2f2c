//! The benchmark suite: the paper's 20 tasks, their episode generators, grounders and scoring.

pub mod vocab;
