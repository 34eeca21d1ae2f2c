//! IPC over iceoryx2 shared memory (docs/contracts/ipc.md): the message types, the service names and
//! client ports (feature `ipc`, no tract), and the grounding server the daemon runs (feature
//! `estimator` as well).

mod error;
mod fixed_str;
pub mod layout;
mod messages;
mod service;
mod validate;

#[cfg(feature = "estimator")]
mod ground;
#[cfg(feature = "estimator")]
mod log;
#[cfg(feature = "estimator")]
mod server;

pub use error::IpcError;
pub use messages::{
    AlternativeEntry, BadLength, ENCODER_ID_LEN, ErrorCode, FillError, FixedStr, Full, GroundReply,
    GroundRequest, LABEL_LEN, MAX_ALTERNATIVES, MAX_FEATURE_DIM, MAX_OBJECTS, MAX_RELATIONS,
    MESSAGE_LEN, OBJECT_FEATURE, OBJECT_LABEL, OBJECT_SCORE, OBJECT_SCORE_SHIFT, ObjectEntry,
    PHRASE_LEN, RELATION_DISTANCE, RELATION_DISTANCE_MAX, RELATION_DISTANCE_SHIFT,
    RELATION_EMBEDDED, RELATION_RING, REPLY_CONFIDENCE, REPLY_CONFIDENCE_SHIFT, REPLY_CONTAINED,
    REPLY_NO_ENTROPY, REPLY_SOURCE, REQUEST_NO_ENTROPY, RelationEntry, SOURCE_ID_KNOWN,
    SOURCE_LABEL_KNOWN, SOURCE_SIZE_KNOWN, SceneGraph, TooLong, Zeroed, confidence_flags,
    distance_flags, flags_distance, flags_score, now_ns, reply_confidence, score_flags,
};
pub use service::{
    DEFAULT_PREFIX, EVENT_SETTINGS, Endpoint, EventSettings, GOAL_SETTINGS, GROUND_SETTINGS,
    GoalSubscriber, GroundClient, Ipc, MAX_NODES, PubSubSettings, RequestResponseSettings,
    SCENE_SETTINGS, ScenePublisher, ServiceNames, drain,
};
pub use validate::{ModelSpec, Rejection, check_request, check_scene};

#[cfg(feature = "estimator")]
pub use ground::{ServiceConfig, ground_request};
#[cfg(feature = "estimator")]
pub use log::{Log, LogLevel};
#[cfg(feature = "estimator")]
pub use server::{Server, ServerConfig, Stats};

/// iceoryx2's log levels, for [`set_iceoryx2_log_level`].
pub use iceoryx2::prelude::LogLevel as IceoryxLogLevel;

/// Sets iceoryx2's own log level (it warns on stderr when no config file exists; the daemon and
/// the clients keep it at `Error` unless asked for more).
pub fn set_iceoryx2_log_level(level: IceoryxLogLevel) {
    iceoryx2::prelude::set_log_level(level);
}
