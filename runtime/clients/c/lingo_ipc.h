/* lingo IPC layouts, version 2 (docs/contracts/ipc.md). Generated from the Rust types by
 * lingo-runtime (runtime/src/ipc/layout.rs): do not edit; regenerate with
 * LINGO_BLESS=1 cargo test -p lingo-runtime --test it layout. */
#ifndef LINGO_IPC_H
#define LINGO_IPC_H

#include <stddef.h>
#include <stdint.h>

#define LINGO_IPC_LAYOUT_VERSION 2
#define LINGO_SCENE_GRAPH_TYPE_NAME "lingo::SceneGraph/2-34915184"
#define LINGO_GROUND_REQUEST_TYPE_NAME "lingo::GroundRequest/2-ac3842bc"
#define LINGO_GROUND_REPLY_TYPE_NAME "lingo::GroundReply/2-f970abb5"

#define LINGO_ENCODER_ID_LEN 48u
#define LINGO_LABEL_LEN 64u
#define LINGO_MAX_ALTERNATIVES 8u
#define LINGO_MAX_FEATURE_DIM 384u
#define LINGO_MAX_OBJECTS 32u
#define LINGO_MAX_RELATIONS 8u
#define LINGO_MESSAGE_LEN 160u
#define LINGO_OBJECT_FEATURE 1u
#define LINGO_OBJECT_LABEL 2u
#define LINGO_OBJECT_SCORE 4u
#define LINGO_OBJECT_SCORE_SHIFT 16u
#define LINGO_PHRASE_LEN 64u
#define LINGO_RELATION_DISTANCE 2u
#define LINGO_RELATION_DISTANCE_SHIFT 8u
#define LINGO_RELATION_EMBEDDED 1u
#define LINGO_RELATION_RING 4u
#define LINGO_REPLY_CONFIDENCE 8u
#define LINGO_REPLY_CONFIDENCE_SHIFT 16u
#define LINGO_REPLY_CONTAINED 2u
#define LINGO_REPLY_NO_ENTROPY 4u
#define LINGO_REPLY_SOURCE 1u
#define LINGO_REQUEST_NO_ENTROPY 1u
#define LINGO_SOURCE_ID_KNOWN 1u
#define LINGO_SOURCE_LABEL_KNOWN 4u
#define LINGO_SOURCE_SIZE_KNOWN 2u

/* Service settings: every process opens each service with these. */
#define LINGO_DEFAULT_PREFIX "lingo"
#define LINGO_SCENE_ENABLE_SAFE_OVERFLOW 1
#define LINGO_SCENE_HISTORY_SIZE 1u
#define LINGO_SCENE_MAX_NODES 64u
#define LINGO_SCENE_MAX_PUBLISHERS 4u
#define LINGO_SCENE_MAX_SUBSCRIBERS 8u
#define LINGO_SCENE_SUBSCRIBER_MAX_BORROWED_SAMPLES 1u
#define LINGO_SCENE_SUBSCRIBER_MAX_BUFFER_SIZE 1u
#define LINGO_GROUND_MAX_ACTIVE_REQUESTS_PER_CLIENT 4u
#define LINGO_GROUND_MAX_CLIENTS 32u
#define LINGO_GROUND_MAX_NODES 64u
#define LINGO_GROUND_MAX_RESPONSE_BUFFER_SIZE 2u
#define LINGO_GROUND_MAX_SERVERS 1u
#define LINGO_GOAL_ENABLE_SAFE_OVERFLOW 1
#define LINGO_GOAL_HISTORY_SIZE 0u
#define LINGO_GOAL_MAX_NODES 64u
#define LINGO_GOAL_MAX_PUBLISHERS 2u
#define LINGO_GOAL_MAX_SUBSCRIBERS 16u
#define LINGO_GOAL_SUBSCRIBER_MAX_BORROWED_SAMPLES 2u
#define LINGO_GOAL_SUBSCRIBER_MAX_BUFFER_SIZE 64u
#define LINGO_EVENT_MAX_LISTENERS 32u
#define LINGO_EVENT_MAX_NODES 64u
#define LINGO_EVENT_MAX_NOTIFIERS 32u

/* Predicate codes (RelationEntry.predicate). */
#define LINGO_PREDICATE_LEFT 0u
#define LINGO_PREDICATE_RIGHT 1u
#define LINGO_PREDICATE_ABOVE 2u
#define LINGO_PREDICATE_BELOW 3u
#define LINGO_PREDICATE_ABOVE_LEFT 4u
#define LINGO_PREDICATE_ABOVE_RIGHT 5u
#define LINGO_PREDICATE_BELOW_LEFT 6u
#define LINGO_PREDICATE_BELOW_RIGHT 7u
#define LINGO_PREDICATE_IN 8u
#define LINGO_PREDICATE_CENTER 9u
#define LINGO_PREDICATE_CLOSE 10u
#define LINGO_PREDICATE_FAR 11u
#define LINGO_PREDICATE_BETWEEN 12u

/* Error codes (GroundReply.error). */
#define LINGO_ERROR_OK 0u
#define LINGO_ERROR_NO_SCENE 1u
#define LINGO_ERROR_STALE_SCENE 2u
#define LINGO_ERROR_INVALID_SCENE 3u
#define LINGO_ERROR_UNKNOWN_ENCODER 4u
#define LINGO_ERROR_DIMENSION_MISMATCH 5u
#define LINGO_ERROR_INVALID_REQUEST 6u
#define LINGO_ERROR_UNKNOWN_SOURCE 7u
#define LINGO_ERROR_GROUNDING_FAILED 8u
#define LINGO_ERROR_INVALID_TEXT 9u
#define LINGO_ERROR_UNKNOWN_PREDICATE 10u
#define LINGO_ERROR_UNKNOWN_SOURCE_LABEL 11u
#define LINGO_ERROR_AMBIGUOUS_SOURCE_LABEL 12u
#define LINGO_ERROR_BRIDGE_FAILED 13u

typedef struct lingo_FixedStr48 {
    uint32_t len;
    uint8_t bytes[48];
} lingo_FixedStr48;
_Static_assert(sizeof(lingo_FixedStr48) == 52, "lingo_FixedStr48: size 52");
_Static_assert(_Alignof(lingo_FixedStr48) == 4, "lingo_FixedStr48: alignment 4");
_Static_assert(offsetof(lingo_FixedStr48, len) == 0, "lingo_FixedStr48.len: offset 0");
_Static_assert(offsetof(lingo_FixedStr48, bytes) == 4, "lingo_FixedStr48.bytes: offset 4");

typedef struct lingo_FixedStr64 {
    uint32_t len;
    uint8_t bytes[64];
} lingo_FixedStr64;
_Static_assert(sizeof(lingo_FixedStr64) == 68, "lingo_FixedStr64: size 68");
_Static_assert(_Alignof(lingo_FixedStr64) == 4, "lingo_FixedStr64: alignment 4");
_Static_assert(offsetof(lingo_FixedStr64, len) == 0, "lingo_FixedStr64.len: offset 0");
_Static_assert(offsetof(lingo_FixedStr64, bytes) == 4, "lingo_FixedStr64.bytes: offset 4");

typedef struct lingo_FixedStr160 {
    uint32_t len;
    uint8_t bytes[160];
} lingo_FixedStr160;
_Static_assert(sizeof(lingo_FixedStr160) == 164, "lingo_FixedStr160: size 164");
_Static_assert(_Alignof(lingo_FixedStr160) == 4, "lingo_FixedStr160: alignment 4");
_Static_assert(offsetof(lingo_FixedStr160, len) == 0, "lingo_FixedStr160.len: offset 0");
_Static_assert(offsetof(lingo_FixedStr160, bytes) == 4, "lingo_FixedStr160.bytes: offset 4");

typedef struct lingo_ObjectEntry {
    uint32_t id;
    uint32_t flags;
    float center[2];
    float size[2];
    float feature[384];
    lingo_FixedStr64 label;
} lingo_ObjectEntry;
_Static_assert(sizeof(lingo_ObjectEntry) == 1628, "lingo_ObjectEntry: size 1628");
_Static_assert(_Alignof(lingo_ObjectEntry) == 4, "lingo_ObjectEntry: alignment 4");
_Static_assert(offsetof(lingo_ObjectEntry, id) == 0, "lingo_ObjectEntry.id: offset 0");
_Static_assert(offsetof(lingo_ObjectEntry, flags) == 4, "lingo_ObjectEntry.flags: offset 4");
_Static_assert(offsetof(lingo_ObjectEntry, center) == 8, "lingo_ObjectEntry.center: offset 8");
_Static_assert(offsetof(lingo_ObjectEntry, size) == 16, "lingo_ObjectEntry.size: offset 16");
_Static_assert(offsetof(lingo_ObjectEntry, feature) == 24, "lingo_ObjectEntry.feature: offset 24");
_Static_assert(offsetof(lingo_ObjectEntry, label) == 1560, "lingo_ObjectEntry.label: offset 1560");

typedef struct lingo_SceneGraph {
    uint64_t sequence;
    uint64_t timestamp_ns;
    float workspace_min[2];
    float workspace_max[2];
    uint32_t object_count;
    uint32_t feature_dim;
    uint32_t reserved;
    lingo_FixedStr48 encoder_id;
    lingo_ObjectEntry objects[32];
} lingo_SceneGraph;
_Static_assert(sizeof(lingo_SceneGraph) == 52192, "lingo_SceneGraph: size 52192");
_Static_assert(_Alignof(lingo_SceneGraph) == 8, "lingo_SceneGraph: alignment 8");
_Static_assert(offsetof(lingo_SceneGraph, sequence) == 0, "lingo_SceneGraph.sequence: offset 0");
_Static_assert(offsetof(lingo_SceneGraph, timestamp_ns) == 8, "lingo_SceneGraph.timestamp_ns: offset 8");
_Static_assert(offsetof(lingo_SceneGraph, workspace_min) == 16, "lingo_SceneGraph.workspace_min: offset 16");
_Static_assert(offsetof(lingo_SceneGraph, workspace_max) == 24, "lingo_SceneGraph.workspace_max: offset 24");
_Static_assert(offsetof(lingo_SceneGraph, object_count) == 32, "lingo_SceneGraph.object_count: offset 32");
_Static_assert(offsetof(lingo_SceneGraph, feature_dim) == 36, "lingo_SceneGraph.feature_dim: offset 36");
_Static_assert(offsetof(lingo_SceneGraph, reserved) == 40, "lingo_SceneGraph.reserved: offset 40");
_Static_assert(offsetof(lingo_SceneGraph, encoder_id) == 44, "lingo_SceneGraph.encoder_id: offset 44");
_Static_assert(offsetof(lingo_SceneGraph, objects) == 96, "lingo_SceneGraph.objects: offset 96");

typedef struct lingo_RelationEntry {
    float ref_emb[384];
    float pred_emb[384];
    uint32_t predicate;
    uint32_t flags;
    lingo_FixedStr64 reference;
} lingo_RelationEntry;
_Static_assert(sizeof(lingo_RelationEntry) == 3148, "lingo_RelationEntry: size 3148");
_Static_assert(_Alignof(lingo_RelationEntry) == 4, "lingo_RelationEntry: alignment 4");
_Static_assert(offsetof(lingo_RelationEntry, ref_emb) == 0, "lingo_RelationEntry.ref_emb: offset 0");
_Static_assert(offsetof(lingo_RelationEntry, pred_emb) == 1536, "lingo_RelationEntry.pred_emb: offset 1536");
_Static_assert(offsetof(lingo_RelationEntry, predicate) == 3072, "lingo_RelationEntry.predicate: offset 3072");
_Static_assert(offsetof(lingo_RelationEntry, flags) == 3076, "lingo_RelationEntry.flags: offset 3076");
_Static_assert(offsetof(lingo_RelationEntry, reference) == 3080, "lingo_RelationEntry.reference: offset 3080");

typedef struct lingo_GroundRequest {
    uint64_t sequence;
    uint64_t min_scene_sequence;
    uint32_t relation_count;
    uint32_t embedding_dim;
    uint32_t source_flags;
    uint32_t source_id;
    float source_size[2];
    uint32_t top_k;
    lingo_FixedStr48 encoder_id;
    lingo_FixedStr64 source_label;
    uint32_t options;
    lingo_RelationEntry relations[8];
} lingo_GroundRequest;
_Static_assert(sizeof(lingo_GroundRequest) == 25352, "lingo_GroundRequest: size 25352");
_Static_assert(_Alignof(lingo_GroundRequest) == 8, "lingo_GroundRequest: alignment 8");
_Static_assert(offsetof(lingo_GroundRequest, sequence) == 0, "lingo_GroundRequest.sequence: offset 0");
_Static_assert(offsetof(lingo_GroundRequest, min_scene_sequence) == 8, "lingo_GroundRequest.min_scene_sequence: offset 8");
_Static_assert(offsetof(lingo_GroundRequest, relation_count) == 16, "lingo_GroundRequest.relation_count: offset 16");
_Static_assert(offsetof(lingo_GroundRequest, embedding_dim) == 20, "lingo_GroundRequest.embedding_dim: offset 20");
_Static_assert(offsetof(lingo_GroundRequest, source_flags) == 24, "lingo_GroundRequest.source_flags: offset 24");
_Static_assert(offsetof(lingo_GroundRequest, source_id) == 28, "lingo_GroundRequest.source_id: offset 28");
_Static_assert(offsetof(lingo_GroundRequest, source_size) == 32, "lingo_GroundRequest.source_size: offset 32");
_Static_assert(offsetof(lingo_GroundRequest, top_k) == 40, "lingo_GroundRequest.top_k: offset 40");
_Static_assert(offsetof(lingo_GroundRequest, encoder_id) == 44, "lingo_GroundRequest.encoder_id: offset 44");
_Static_assert(offsetof(lingo_GroundRequest, source_label) == 96, "lingo_GroundRequest.source_label: offset 96");
_Static_assert(offsetof(lingo_GroundRequest, options) == 164, "lingo_GroundRequest.options: offset 164");
_Static_assert(offsetof(lingo_GroundRequest, relations) == 168, "lingo_GroundRequest.relations: offset 168");

typedef struct lingo_AlternativeEntry {
    float xy[2];
    float log_density;
    float mass_share;
} lingo_AlternativeEntry;
_Static_assert(sizeof(lingo_AlternativeEntry) == 16, "lingo_AlternativeEntry: size 16");
_Static_assert(_Alignof(lingo_AlternativeEntry) == 4, "lingo_AlternativeEntry: alignment 4");
_Static_assert(offsetof(lingo_AlternativeEntry, xy) == 0, "lingo_AlternativeEntry.xy: offset 0");
_Static_assert(offsetof(lingo_AlternativeEntry, log_density) == 8, "lingo_AlternativeEntry.log_density: offset 8");
_Static_assert(offsetof(lingo_AlternativeEntry, mass_share) == 12, "lingo_AlternativeEntry.mass_share: offset 12");

typedef struct lingo_GroundReply {
    uint64_t request_sequence;
    uint64_t scene_sequence;
    uint32_t error;
    uint32_t step_count;
    float goal[2];
    float log_density;
    float entropy;
    uint32_t cell[2];
    uint32_t alternative_count;
    uint32_t compute_us;
    lingo_AlternativeEntry alternatives[8];
    lingo_FixedStr160 message;
    uint32_t source_id;
    uint32_t flags;
    uint32_t reserved;
} lingo_GroundReply;
_Static_assert(sizeof(lingo_GroundReply) == 360, "lingo_GroundReply: size 360");
_Static_assert(_Alignof(lingo_GroundReply) == 8, "lingo_GroundReply: alignment 8");
_Static_assert(offsetof(lingo_GroundReply, request_sequence) == 0, "lingo_GroundReply.request_sequence: offset 0");
_Static_assert(offsetof(lingo_GroundReply, scene_sequence) == 8, "lingo_GroundReply.scene_sequence: offset 8");
_Static_assert(offsetof(lingo_GroundReply, error) == 16, "lingo_GroundReply.error: offset 16");
_Static_assert(offsetof(lingo_GroundReply, step_count) == 20, "lingo_GroundReply.step_count: offset 20");
_Static_assert(offsetof(lingo_GroundReply, goal) == 24, "lingo_GroundReply.goal: offset 24");
_Static_assert(offsetof(lingo_GroundReply, log_density) == 32, "lingo_GroundReply.log_density: offset 32");
_Static_assert(offsetof(lingo_GroundReply, entropy) == 36, "lingo_GroundReply.entropy: offset 36");
_Static_assert(offsetof(lingo_GroundReply, cell) == 40, "lingo_GroundReply.cell: offset 40");
_Static_assert(offsetof(lingo_GroundReply, alternative_count) == 48, "lingo_GroundReply.alternative_count: offset 48");
_Static_assert(offsetof(lingo_GroundReply, compute_us) == 52, "lingo_GroundReply.compute_us: offset 52");
_Static_assert(offsetof(lingo_GroundReply, alternatives) == 56, "lingo_GroundReply.alternatives: offset 56");
_Static_assert(offsetof(lingo_GroundReply, message) == 184, "lingo_GroundReply.message: offset 184");
_Static_assert(offsetof(lingo_GroundReply, source_id) == 348, "lingo_GroundReply.source_id: offset 348");
_Static_assert(offsetof(lingo_GroundReply, flags) == 352, "lingo_GroundReply.flags: offset 352");
_Static_assert(offsetof(lingo_GroundReply, reserved) == 356, "lingo_GroundReply.reserved: offset 356");

#endif /* LINGO_IPC_H */
