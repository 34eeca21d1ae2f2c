//! The runtime's error type: every way loading an estimator file or grounding an instruction
//! can fail, with tract's and lingo-core's errors wrapped at the boundary.

use std::fmt;

use lingo_core::{ArgmaxError, MixtureError, ValueError};

/// Errors from loading an estimator file, checking it against the ONNX contract
/// (docs/contracts/onnx.md), and running a grounding session.
#[derive(Debug)]
#[non_exhaustive]
pub enum RuntimeError {
    /// The file could not be read.
    Io {
        /// The path that was read.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The bytes are not an ONNX model (no protobuf `ModelProto` with a graph).
    NotOnnx {
        /// What the decoder said.
        reason: String,
    },
    /// A contract input is not declared by the graph.
    MissingInput {
        /// The input's contract name.
        name: &'static str,
    },
    /// The graph declares an input the contract does not have.
    UnexpectedInput {
        /// The input's name in the file.
        name: String,
    },
    /// A contract output is not declared by the graph.
    MissingOutput {
        /// The output's contract name.
        name: &'static str,
    },
    /// The graph declares an output the contract does not have.
    UnexpectedOutput {
        /// The output's name in the file.
        name: String,
    },
    /// An input or output has the wrong element type.
    WrongDtype {
        /// The tensor's contract name.
        tensor: &'static str,
        /// The contract's type.
        expected: &'static str,
        /// The ONNX `TensorProto.DataType` code found.
        found: i32,
    },
    /// An input or output has the wrong number of dimensions.
    WrongRank {
        /// The tensor's contract name.
        tensor: &'static str,
        /// The contract's rank.
        expected: usize,
        /// The rank found (`None`: no shape declared).
        found: Option<usize>,
    },
    /// One dimension of an input or output differs from the contract.
    WrongDim {
        /// The tensor's contract name.
        tensor: &'static str,
        /// The axis.
        axis: usize,
        /// What the contract requires (a size or a symbol).
        expected: String,
        /// What the file declares.
        found: String,
    },
    /// The contract's inputs or outputs are all declared, but not in the contract's order
    /// (the plan takes and returns them by position).
    WrongOrder {
        /// The contract tensor expected at `position`.
        tensor: &'static str,
        /// Its position in the contract.
        position: usize,
        /// The name declared there.
        found: String,
    },
    /// A required metadata key is absent.
    MissingMetadata {
        /// The key.
        key: &'static str,
    },
    /// A metadata value does not parse or is out of range.
    BadMetadata {
        /// The key.
        key: &'static str,
        /// The value found.
        value: String,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// `lingo.format_version` is not the one this runtime implements.
    FormatVersion {
        /// The version this runtime reads.
        supported: u32,
        /// The value found.
        found: String,
    },
    /// The file was built for another text encoder.
    EncoderId {
        /// The caller's encoder.
        expected: String,
        /// `lingo.encoder.id` in the file.
        found: String,
    },
    /// The file's encoder dimension differs from the caller's encoder.
    EncoderDim {
        /// The caller's encoder dimension.
        expected: usize,
        /// `lingo.encoder.dim` in the file.
        found: usize,
    },
    /// The graph's node-feature width (or an embedding width) differs from `lingo.encoder.dim`.
    NodeFeatureDim {
        /// The tensor whose width differs.
        tensor: &'static str,
        /// `lingo.encoder.dim`.
        metadata: usize,
        /// The width declared by the graph.
        graph: usize,
    },
    /// The metadata and the graph disagree on the estimator-v2 input: `lingo.inputs.node_geom`
    /// is declared and the graph has no `node_geom` input (`declared`), or the reverse.
    NodeGeomMismatch {
        /// Whether the metadata declares the input.
        declared: bool,
    },
    /// tract failed to analyse, optimise or run the graph.
    Tract {
        /// What the runtime was doing.
        stage: &'static str,
        /// tract's error chain.
        source: tract_onnx::prelude::TractError,
    },
    /// The scene has no object.
    NoObjects,
    /// The scene has more objects than a mixture can hold.
    TooManyObjects {
        /// Objects given.
        found: usize,
        /// The limit (`lingo_core::MAX_COMPONENTS`).
        max: usize,
    },
    /// The feature matrix does not have N x D_in values.
    FeatureLength {
        /// N x D_in.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A relation's embedding does not have D_in values.
    EmbeddingLength {
        /// The relation step (0-based).
        step: usize,
        /// `ref_emb` or `pred_emb`.
        which: &'static str,
        /// D_in.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// NaN or infinity in a caller-supplied value.
    NonFiniteInput {
        /// `node_feat`, `ref_emb` or `pred_emb`.
        what: &'static str,
        /// The relation step for embeddings, `None` for node features.
        step: Option<usize>,
        /// The position of the first bad value.
        index: usize,
    },
    /// The model takes `node_geom` (estimator v2) and no geometry was given.
    NodeGeomRequired,
    /// Geometry was given to a model without the `node_geom` input.
    NodeGeomNotAccepted,
    /// The geometry does not have one row per node.
    NodeGeomLength {
        /// N.
        expected: usize,
        /// Rows given.
        found: usize,
    },
    /// A node's box width or depth is negative.
    NegativeSize {
        /// The node.
        node: usize,
        /// The size given (model units).
        size: f32,
    },
    /// A node's moved flag is neither 0 nor 1.
    MovedFlag {
        /// The node.
        node: usize,
        /// The flag given.
        value: f32,
    },
    /// More than one node is flagged as moved.
    SeveralMoved {
        /// The first flagged node.
        first: usize,
        /// The second.
        second: usize,
    },
    /// No relation step was given.
    NoSteps,
    /// A [`crate::FrameView`] whose scale is not a finite positive number, or that takes a box
    /// beyond f32.
    BadScale {
        /// The scale given.
        scale: f32,
    },
    /// [`crate::Session::exclude_reference`] named a node the scene lacks, or the scene's only
    /// object.
    BadExclusion {
        /// The node asked for.
        node: usize,
        /// Nodes in the scene.
        nodes: usize,
    },
    /// [`crate::Session::step_among`] named a node the scene lacks (`node`), or kept no object
    /// once the excluded one was left out (`node` is `None`).
    BadRestriction {
        /// The node out of range, if that was the fault.
        node: Option<usize>,
        /// Nodes in the scene.
        nodes: usize,
    },
    /// [`crate::Session::step_calibrated`] got a factor that is not finite and positive.
    BadStepScale {
        /// Which factor (`kappa` or `mu_d`).
        field: &'static str,
        /// The factor given.
        value: f32,
    },
    /// More relation steps than a combination can hold.
    TooManySteps {
        /// The limit (`lingo_core::MAX_STEPS`).
        max: usize,
    },
    /// The scene graph has an edge whose predicate the file's edge table lacks.
    UnknownEdgePredicate {
        /// The predicate's name.
        name: &'static str,
    },
    /// An edge names a node or predicate id outside the graph.
    EdgeIndex {
        /// The edge's position.
        edge: usize,
        /// N.
        nodes: usize,
        /// Predicates in the file's table.
        predicates: usize,
    },
    /// A model output has an unexpected shape at run time.
    OutputShape {
        /// The output.
        output: &'static str,
        /// The shape required.
        expected: Vec<usize>,
        /// The shape tract returned.
        found: Vec<usize>,
    },
    /// NaN or infinity in a model output.
    NonFiniteOutput {
        /// The relation step (0-based).
        step: usize,
        /// The output.
        output: &'static str,
        /// The flat position of the first bad value.
        index: usize,
    },
    /// A converted component was rejected by lingo-core.
    Component {
        /// The relation step (0-based).
        step: usize,
        /// The node (component) index.
        node: usize,
        /// lingo-core's reason.
        source: ValueError,
    },
    /// The per-step mixtures could not be combined.
    Mixture(MixtureError),
    /// The goal search failed (no feasible cell, zero density, bad top-k arguments).
    Argmax(ArgmaxError),
}

impl fmt::Display for RuntimeError {
    /// Long because it is one match with an arm per variant, each the variant's own message;
    /// split, the messages would be read in two places for no gain.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use RuntimeError as E;
        match self {
            E::Io { path, source } => write!(f, "cannot read {path}: {source}"),
            E::NotOnnx { reason } => write!(f, "not an ONNX model: {reason}"),
            E::MissingInput { name } => write!(f, "the model has no input `{name}`"),
            E::UnexpectedInput { name } => {
                write!(f, "the model has an input `{name}` that the contract does not define")
            }
            E::MissingOutput { name } => write!(f, "the model has no output `{name}`"),
            E::UnexpectedOutput { name } => {
                write!(f, "the model has an output `{name}` that the contract does not define")
            }
            E::WrongDtype { tensor, expected, found } => {
                write!(f, "`{tensor}` must be {expected}, the model declares ONNX type {found}")
            }
            E::WrongRank { tensor, expected, found: Some(r) } => {
                write!(f, "`{tensor}` must have rank {expected}, the model declares rank {r}")
            }
            E::WrongRank { tensor, expected, found: None } => {
                write!(f, "`{tensor}` must have rank {expected}, the model declares no shape")
            }
            E::WrongDim { tensor, axis, expected, found } => {
                write!(f, "`{tensor}` axis {axis} must be {expected}, the model declares {found}")
            }
            E::WrongOrder { tensor, position, found } => write!(
                f,
                "position {position} must hold `{tensor}`, the model declares `{found}` there"
            ),
            E::MissingMetadata { key } => write!(f, "the model has no metadata key `{key}`"),
            E::BadMetadata { key, value, problem } => {
                write!(f, "metadata `{key}` = {value:?}: {problem}")
            }
            E::FormatVersion { supported, found } => write!(
                f,
                "the model has format version {found:?}; this runtime reads version {supported}"
            ),
            E::EncoderId { expected, found } => write!(
                f,
                "the model was built for encoder {found:?}, but the encoder in use is {expected:?}"
            ),
            E::EncoderDim { expected, found } => write!(
                f,
                "the model expects {found}-dimensional embeddings, the encoder gives {expected}"
            ),
            E::NodeFeatureDim { tensor, metadata, graph } => write!(
                f,
                "`{tensor}` is {graph} wide in the graph but lingo.encoder.dim is {metadata}"
            ),
            E::NodeGeomMismatch { declared: true } => f.write_str(
                "the metadata declares `node_geom` (lingo.inputs.node_geom) but the graph has no such input",
            ),
            E::NodeGeomMismatch { declared: false } => f.write_str(
                "the graph has a `node_geom` input that the metadata does not declare (lingo.inputs.node_geom)",
            ),
            E::Tract { stage, source } => write!(f, "tract failed while {stage}: {source:#}"),
            E::NoObjects => f.write_str("the scene has no object"),
            E::TooManyObjects { found, max } => {
                write!(f, "the scene has {found} objects, at most {max} are supported")
            }
            E::FeatureLength { expected, found } => {
                write!(f, "expected {expected} node-feature values (N x D_in), got {found}")
            }
            E::EmbeddingLength { step, which, expected, found } => {
                write!(f, "step {step}: `{which}` has {found} values, expected {expected}")
            }
            E::NonFiniteInput { what, step: Some(s), index } => {
                write!(f, "step {s}: `{what}` value {index} is NaN or infinite")
            }
            E::NonFiniteInput { what, step: None, index } => {
                write!(f, "`{what}` value {index} is NaN or infinite")
            }
            E::NodeGeomRequired => {
                f.write_str("the model takes node geometry (`node_geom`: sizes and moved flag) and none was given")
            }
            E::NodeGeomNotAccepted => f.write_str("node geometry was given to a model without a `node_geom` input"),
            E::NodeGeomLength { expected, found } => {
                write!(f, "`node_geom` has {found} rows, expected one per node ({expected})")
            }
            E::NegativeSize { node, size } => write!(f, "node {node}: box size {size} is negative"),
            E::MovedFlag { node, value } => write!(f, "node {node}: moved flag {value} is neither 0 nor 1"),
            E::SeveralMoved { first, second } => {
                write!(f, "nodes {first} and {second} are both flagged as moved; at most one object moves")
            }
            E::NoSteps => f.write_str("no relation step was given"),
            E::BadScale { scale } => {
                write!(f, "the network's view scale {scale} is not a finite positive number, or takes a box beyond f32")
            }
            E::BadExclusion { node, nodes } if *nodes == 1 => write!(
                f,
                "object {node} is the scene's only object: excluding it leaves nothing to refer to"
            ),
            E::BadExclusion { node, nodes } => {
                write!(f, "object {node} cannot be excluded: the scene has {nodes} objects")
            }
            E::BadRestriction { node: Some(node), nodes } => {
                write!(f, "a step cannot be restricted to object {node}: the scene has {nodes} objects")
            }
            E::BadRestriction { node: None, .. } => {
                f.write_str("a step restricted to no object besides the moved one has nothing to refer to")
            }
            E::BadStepScale { field, value } => {
                write!(f, "a step's {field} factor must be finite and positive, not {value}")
            }
            E::TooManySteps { max } => write!(f, "at most {max} relation steps are supported"),
            E::UnknownEdgePredicate { name } => {
                write!(f, "the scene graph uses edge predicate {name:?}, which the model lacks")
            }
            E::EdgeIndex { edge, nodes, predicates } => write!(
                f,
                "edge {edge} is outside {nodes} nodes or {predicates} predicate ids"
            ),
            E::OutputShape { output, expected, found } => {
                write!(f, "output `{output}` has shape {found:?}, expected {expected:?}")
            }
            E::NonFiniteOutput { step, output, index } => {
                write!(f, "step {step}: model output `{output}` value {index} is NaN or infinite")
            }
            E::Component { step, node, source } => {
                write!(f, "step {step}, node {node}: invalid component: {source}")
            }
            E::Mixture(e) => write!(f, "cannot combine the steps: {e}"),
            E::Argmax(e) => write!(f, "goal search failed: {e}"),
        }
    }
}

impl std::error::Error for RuntimeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RuntimeError::Io { source, .. } => Some(source),
            RuntimeError::Tract { source, .. } => Some(source.as_ref()),
            RuntimeError::Component { source, .. } => Some(source),
            RuntimeError::Mixture(e) => Some(e),
            RuntimeError::Argmax(e) => Some(e),
            _ => None,
        }
    }
}

impl From<MixtureError> for RuntimeError {
    fn from(e: MixtureError) -> Self {
        RuntimeError::Mixture(e)
    }
}

impl From<ArgmaxError> for RuntimeError {
    fn from(e: ArgmaxError) -> Self {
        RuntimeError::Argmax(e)
    }
}

/// Wraps a tract error with the stage it happened in.
pub(crate) fn tract(
    stage: &'static str,
) -> impl FnOnce(tract_onnx::prelude::TractError) -> RuntimeError {
    move |source| RuntimeError::Tract { stage, source }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_the_offending_value() {
        let e = RuntimeError::EncoderId { expected: "a".into(), found: "b".into() };
        assert_eq!(
            e.to_string(),
            "the model was built for encoder \"b\", but the encoder in use is \"a\""
        );
        let e = RuntimeError::WrongRank { tensor: "node_xy", expected: 2, found: None };
        assert!(e.to_string().contains("no shape"));
    }

    #[test]
    fn tract_errors_keep_their_chain_as_source() {
        let inner = tract_onnx::prelude::TractError::msg("boom");
        let e = tract("running")(inner);
        assert!(std::error::Error::source(&e).is_some());
        assert!(e.to_string().contains("boom"));
    }
}
