//! lingo-runtime: runs the exported estimator one relation step at a time and grounds
//! instructions.
//!
//! [`Estimator::load`] reads an estimator file (docs/onnx-contract.md), checks its declared
//! inputs, outputs and `lingo.*` metadata against the contract and the caller's encoder, and
//! builds one optimised tract plan that serves every number of objects and edges. A
//! [`Session`] builds a scene's graph inputs once (model-frame centres from the file's frame
//! metadata, scene-graph edges from lingo-core's `build_edges` mapped to the file's
//! edge-predicate table by name), runs one step per relation with the state carried forward,
//! turns each step into a lingo-core `Mixture` in scene-frame metres, and combines the steps
//! into a goal, ranked alternatives and an entropy. The iceoryx2 service comes later.

mod contract;
mod convert;
mod error;
mod estimator;
mod session;

pub use contract::{EncoderSpec, declared_encoder, FORMAT_VERSION, INPUTS, ModelMetadata, OUTPUTS};
pub use convert::to_mixture;
pub use error::RuntimeError;
pub use estimator::{Estimator, GraphInputs, StepOutputs};
pub use session::{GroundOptions, Grounding, Relation, Session, StepRecord};

pub use lingo_core as core;
