//! lingo-core: polar mixtures, the exact grid argmax, scene geometry, relation checkers and the
//! postcard wire format, `no_std` and heap-free (the rest of this page is the crate's README).
//!
#![doc = include_str!("../README.md")]
#![cfg_attr(not(test), no_std)]

// The logging shim must come first so its macros are visible to every other module.
mod fmt;

mod active;
mod argmax;
mod bessel;
mod between;
mod bound;
pub mod contract;
mod distance;
mod edges;
mod error;
mod geometry;
mod grid;
mod lanes;
pub mod mathf;
mod mixture;
mod polar;
mod relation;
pub mod resolution;
pub mod rng;
mod scene;
pub mod status;
#[cfg(feature = "serde")]
pub mod wire;

pub use argmax::{
    Goal, GoalSearch, MASS_EPS, MASS_TILES, MAX_GOALS, MassPass, PlacementMask, RankedGoal,
    SEARCH_LANES, SearchOptions, Staged, TileSums, argmax, argmax_dense, entropy, goal_search,
    goal_search_staged, top_k,
};

/// Test apparatus, outside semver: the seeded problem generator ([`testing::Realistic`]) and the
/// plain references that the fast paths are checked against (every cell in index order, one
/// cell at a time). Hidden because no robot needs them; public because the checks live in other
/// crates too (the C ABI's tests, the firmware image, lingo-runtime's session tests, the
/// argmax bench command), which must measure and compare the very same code.
#[doc(hidden)]
pub mod testing {
    pub use crate::argmax::testkit::*;
    pub use crate::argmax::{entropy_dense, goal_search_dense, goal_search_scalar, top_k_dense};
}
pub use bessel::{kappa_minus_log_i0, log_i0};
pub use between::{Gap, check_between};
pub use distance::{DISTANCE_TOLERANCE, Side, distance_error, ring_radius, side_offset};
pub use edges::{Edge, EdgeList, EdgePredicate, MAX_EDGES, NEAR_DISTANCE, build_edges};
#[cfg(feature = "serde")]
pub use error::WireError;
pub use error::{ArgmaxError, CapacityError, Field, GridError, MixtureError, ValueError};
pub use error::{EdgeError, SceneError};
pub use geometry::{Aabb, Point, Vector};
pub use grid::{Cell, DEFAULT_NX, DEFAULT_NY, Grid, MAX_GRID_CELLS, default_workspace};
pub use mixture::{Combination, MAX_COMPONENTS, MAX_STEPS, Mixture};
pub use polar::PolarComponent;
pub use relation::{Predicate, Thresholds, check_box, check_paragon, check_point};
pub use resolution::{GridReport, Resolution, ResolutionError, choose_grid};
pub use scene::{MAX_OBJECTS, Scene, SceneObject};
