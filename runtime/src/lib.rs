//! lingo-runtime: runs the exported estimator one relation step at a time, grounds
//! instructions, and serves them over iceoryx2.
//!
//! [`Estimator::load`] reads an estimator file (docs/contracts/onnx.md), checks its declared
//! inputs, outputs and `lingo.*` metadata against the contract and the caller's encoder, and
//! builds one optimised tract plan that serves every number of objects and edges. A
//! [`Session`] builds a scene's graph inputs once (model-frame centres from the file's frame
//! metadata, scene-graph edges from lingo-core's `build_edges` mapped to the file's
//! edge-predicate table by name), runs one step per relation with the state carried forward,
//! turns each step into a lingo-core `Mixture` in scene-frame metres, and combines the steps
//! into a goal, ranked alternatives and an entropy.
//!
//! [`ipc`] holds the shared-memory message types and ports (docs/contracts/ipc.md); with the default
//! features it also holds the grounding server that the `lingo-runtime serve` daemon runs.
//!
//! Features: `estimator` (tract: everything above [`ipc`]), `ipc` (iceoryx2 and lingo-core
//! only: a perception or planner process builds with `default-features = false, features =
//! ["ipc"]` and compiles no tract), `daemon` (the binary's command line and config file),
//! `serial` ([`serial`]: the driver of a goal-search device over a serial link, with neither
//! tract nor iceoryx2).

#[cfg(feature = "estimator")]
mod contract;
#[cfg(feature = "estimator")]
mod convert;
#[cfg(feature = "estimator")]
mod error;
#[cfg(feature = "estimator")]
mod estimator;
#[cfg(feature = "estimator")]
pub mod pipeline;
#[cfg(feature = "estimator")]
mod session;

#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "daemon")]
pub mod daemon;
#[cfg(feature = "ipc")]
pub mod ipc;
#[cfg(feature = "serial")]
pub mod serial;

#[cfg(feature = "estimator")]
pub use contract::{
    DEFAULT_FRAME_RANGE, EncoderSpec, FORMAT_VERSION, INPUTS, ModelMetadata, NODE_GEOM_COLUMNS,
    NODE_GEOM_INPUT, NODE_GEOM_KEY, OUTPUTS, declared_encoder,
};
#[cfg(feature = "estimator")]
pub use convert::to_mixture;
#[cfg(feature = "estimator")]
pub use error::RuntimeError;
#[cfg(feature = "estimator")]
pub use estimator::{Estimator, GraphInputs, NODE_COUNT_PLANS, NodeGeom, StepOutputs};
#[cfg(feature = "estimator")]
pub use pipeline::{
    GridReport, LoadError, Moved, ObjectInput, ObjectRef, Pipeline, PipelineError, Placement,
    PlacementOptions, RelationInput, Resolution, SceneInput,
};
#[cfg(feature = "estimator")]
pub use session::{
    FrameView, GroundOptions, Grounding, Session, StepEmbeddings, StepRecord, StepScale,
    goal_search_threaded,
};
