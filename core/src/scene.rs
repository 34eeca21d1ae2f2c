//! Scene types with fixed capacities.

/// Most objects in one scene.
pub const MAX_OBJECTS: usize = 32;
