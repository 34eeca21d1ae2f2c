//! Which status of lingo-core's one table (docs/contracts/status-codes.md) each pipeline
//! failure is, for the front ends that reply with a status: the daemon's error replies and the
//! ROS 2 node's status messages give the same code for the same failure.

use lingo_core::status::Status;

use super::PipelineError;
use crate::RuntimeError;

impl PipelineError {
    /// The status this failure is reported as.
    pub fn status(&self) -> Status {
        match self {
            PipelineError::NoObjects
            | PipelineError::DuplicateId(_)
            | PipelineError::NoFeature { .. }
            | PipelineError::FeatureLength { .. }
            | PipelineError::Geometry(_)
            | PipelineError::BadScore { .. }
            | PipelineError::WorkspaceOutOfRange { .. }
            | PipelineError::WorkspaceScale { .. }
            | PipelineError::ObjectsOutOfRange { .. }
            | PipelineError::CellsTooCoarse { .. }
            | PipelineError::ZeroDensity { .. } => Status::InvalidScene,
            PipelineError::EmbeddingLength { .. }
            | PipelineError::NoRelations
            | PipelineError::TooManyRelations { .. }
            | PipelineError::BetweenPairs { .. }
            | PipelineError::BadDistance { .. }
            | PipelineError::DistanceNoSide { .. }
            | PipelineError::DistanceOffTable { .. }
            | PipelineError::NoGap { .. }
            | PipelineError::PickNoMatch(_)
            | PipelineError::ReferenceNoMatch(_)
            | PipelineError::Pick { .. } => Status::InvalidRequest,
            PipelineError::EmptyText { .. } => Status::InvalidText,
            PipelineError::UnknownMoved(_) => Status::UnknownSource,
            PipelineError::MovedNoMatch(_) | PipelineError::NoLabels => Status::UnknownSourceLabel,
            PipelineError::AmbiguousMoved { .. } => Status::AmbiguousSourceLabel,
            PipelineError::Runtime(r) => r.status(),
            _ => Status::GroundingFailed,
        }
    }
}

impl RuntimeError {
    /// The status this failure is reported as: a scene the session cannot take is an invalid
    /// scene, anything else a failure of the grounding.
    pub fn status(&self) -> Status {
        match self {
            RuntimeError::NoObjects
            | RuntimeError::TooManyObjects { .. }
            | RuntimeError::EdgeIndex { .. }
            | RuntimeError::BadScale { .. } => Status::InvalidScene,
            _ => Status::GroundingFailed,
        }
    }
}
