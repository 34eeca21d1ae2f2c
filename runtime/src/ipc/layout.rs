//! The IPC layout descriptor: every message's iceoryx2 type name, size, alignment and fields
//! (offset, type, count), the service settings and the error codes, read off the Rust types
//! (docs/contracts/ipc.md, "Layout descriptor"). `runtime/clients/ipc-layout.json` is this descriptor as
//! JSON and `runtime/clients/c/lingo_ipc.h` the C header made from it; tests check both against
//! the types, so a client in another language is generated from facts, not from prose.
//!
//! Each message's type name ends in a layout hash, `lingo::SceneGraph/2-1a2b3c4d`: FNV-1a
//! (32 bits) over the canonical text of its layout ([`canonical`]: every field's name, offset,
//! type and count, nested layouts spelled out), so that a mirror with the right size but fields
//! in another order gets another name and fails to open the service instead of misreading it.

use core::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

use super::fixed_str::FixedStr;
use super::messages::{
    AlternativeEntry, ENCODER_ID_LEN, ErrorCode, GroundReply, GroundRequest, LABEL_LEN,
    MAX_ALTERNATIVES, MAX_FEATURE_DIM, MAX_OBJECTS, MAX_RELATIONS, MESSAGE_LEN, OBJECT_FEATURE,
    OBJECT_LABEL, OBJECT_SCORE, OBJECT_SCORE_SHIFT, ObjectEntry, PHRASE_LEN, RELATION_DISTANCE,
    RELATION_DISTANCE_SHIFT, RELATION_EMBEDDED, RELATION_RING, REPLY_CONFIDENCE,
    REPLY_CONFIDENCE_SHIFT, REPLY_CONTAINED, REPLY_NO_ENTROPY, REPLY_SOURCE, REQUEST_NO_ENTROPY,
    RelationEntry, SOURCE_ID_KNOWN, SOURCE_LABEL_KNOWN, SOURCE_SIZE_KNOWN, SceneGraph,
};
use super::service::{EVENT_SETTINGS, GOAL_SETTINGS, GROUND_SETTINGS, SCENE_SETTINGS};

/// The layout version every message name carries (`/2`).
pub const LAYOUT_VERSION: u32 = 2;

/// One field of a layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Field {
    /// The field's name in the Rust type.
    pub name: &'static str,
    /// Byte offset from the start of the struct.
    pub offset: usize,
    /// `u8`, `u32`, `u64`, `f32`, or the name of another layout.
    pub ty: String,
    /// Elements: 1 for a scalar, N for an array.
    pub count: usize,
}

/// The layout of one `#[repr(C)]` type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The layout's name: the Rust type's (`FixedStr<N>` as `FixedStr64`).
    pub name: String,
    /// `size_of`.
    pub size: usize,
    /// `align_of`.
    pub align: usize,
    /// The fields in offset order.
    pub fields: Vec<Field>,
}

fn field(name: &'static str, offset: usize, ty: &str, count: usize) -> Field {
    Field { name, offset, ty: ty.to_string(), count }
}

fn fixed_str<const N: usize>() -> Layout {
    let (len, bytes) = FixedStr::<N>::field_offsets();
    Layout {
        name: format!("FixedStr{N}"),
        size: size_of::<FixedStr<N>>(),
        align: align_of::<FixedStr<N>>(),
        fields: vec![field("len", len, "u32", 1), field("bytes", bytes, "u8", N)],
    }
}

macro_rules! layout {
    ($t:ty, $name:expr, [$(($f:ident, $ty:expr, $n:expr)),* $(,)?]) => {
        Layout {
            name: $name.to_string(),
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            fields: vec![$(field(stringify!($f), offset_of!($t, $f), &$ty, $n)),*],
        }
    };
}

/// Every layout, nested ones before the messages that use them.
pub fn layouts() -> Vec<Layout> {
    let s48 = format!("FixedStr{ENCODER_ID_LEN}");
    let s64 = format!("FixedStr{LABEL_LEN}");
    let s160 = format!("FixedStr{MESSAGE_LEN}");
    assert_eq!(PHRASE_LEN, LABEL_LEN, "one 64-byte string layout serves labels and phrases");
    let mut all =
        vec![fixed_str::<ENCODER_ID_LEN>(), fixed_str::<LABEL_LEN>(), fixed_str::<MESSAGE_LEN>()];
    all.extend(scene_layouts(&s48, &s64));
    all.extend(ground_layouts(&s48, &s64, &s160));
    all
}

/// The scene message's layouts: the object entry, then the scene graph; `s48` and `s64` name
/// the encoder-id and label string layouts.
fn scene_layouts(s48: &str, s64: &str) -> [Layout; 2] {
    [
        layout!(
            ObjectEntry,
            "ObjectEntry",
            [
                (id, "u32", 1),
                (flags, "u32", 1),
                (center, "f32", 2),
                (size, "f32", 2),
                (feature, "f32", MAX_FEATURE_DIM),
                (label, s64, 1),
            ]
        ),
        layout!(
            SceneGraph,
            "SceneGraph",
            [
                (sequence, "u64", 1),
                (timestamp_ns, "u64", 1),
                (workspace_min, "f32", 2),
                (workspace_max, "f32", 2),
                (object_count, "u32", 1),
                (feature_dim, "u32", 1),
                (reserved, "u32", 1),
                (encoder_id, s48, 1),
                (objects, "ObjectEntry", MAX_OBJECTS),
            ]
        ),
    ]
}

/// The ground request's and reply's layouts, each after the entries it holds; `s48`, `s64`
/// and `s160` name the encoder-id, label and message string layouts.
fn ground_layouts(s48: &str, s64: &str, s160: &str) -> [Layout; 4] {
    [
        layout!(
            RelationEntry,
            "RelationEntry",
            [
                (ref_emb, "f32", MAX_FEATURE_DIM),
                (pred_emb, "f32", MAX_FEATURE_DIM),
                (predicate, "u32", 1),
                (flags, "u32", 1),
                (reference, s64, 1),
            ]
        ),
        layout!(
            GroundRequest,
            "GroundRequest",
            [
                (sequence, "u64", 1),
                (min_scene_sequence, "u64", 1),
                (relation_count, "u32", 1),
                (embedding_dim, "u32", 1),
                (source_flags, "u32", 1),
                (source_id, "u32", 1),
                (source_size, "f32", 2),
                (top_k, "u32", 1),
                (encoder_id, s48, 1),
                (source_label, s64, 1),
                (options, "u32", 1),
                (relations, "RelationEntry", MAX_RELATIONS),
            ]
        ),
        layout!(
            AlternativeEntry,
            "AlternativeEntry",
            [(xy, "f32", 2), (log_density, "f32", 1), (mass_share, "f32", 1),]
        ),
        layout!(
            GroundReply,
            "GroundReply",
            [
                (request_sequence, "u64", 1),
                (scene_sequence, "u64", 1),
                (error, "u32", 1),
                (step_count, "u32", 1),
                (goal, "f32", 2),
                (log_density, "f32", 1),
                (entropy, "f32", 1),
                (cell, "u32", 2),
                (alternative_count, "u32", 1),
                (compute_us, "u32", 1),
                (alternatives, "AlternativeEntry", MAX_ALTERNATIVES),
                (message, s160, 1),
                (source_id, "u32", 1),
                (flags, "u32", 1),
                (reserved, "u32", 1),
            ]
        ),
    ]
}

/// The canonical text of layout `name` (nested layouts spelled out in braces), the input of
/// [`layout_hash`]: `Name{size,align:field@offset:type*count;...}`.
pub fn canonical(all: &[Layout], name: &str) -> String {
    let Some(l) = all.iter().find(|l| l.name == name) else {
        return name.to_string();
    };
    let mut s = format!("{}{{{},{}:", l.name, l.size, l.align);
    for f in &l.fields {
        s.push_str(&format!("{}@{}:{}*{};", f.name, f.offset, canonical(all, &f.ty), f.count));
    }
    s.push('}');
    s
}

/// FNV-1a, 32 bits.
pub fn fnv1a32(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0x811c_9dc5u32, |h, &b| (h ^ u32::from(b)).wrapping_mul(0x0100_0193))
}

/// The hash of layout `name`, as 8 lowercase hex digits.
pub fn layout_hash(all: &[Layout], name: &str) -> String {
    format!("{:08x}", fnv1a32(canonical(all, name).as_bytes()))
}

/// The type name a message must carry: `lingo::NAME/VERSION-HASH`.
pub fn expected_type_name(all: &[Layout], name: &str) -> String {
    format!("lingo::{name}/{LAYOUT_VERSION}-{}", layout_hash(all, name))
}

/// The iceoryx2 type names the Rust messages carry, (layout name, type name).
pub fn type_names() -> [(&'static str, &'static str); 3] {
    // SAFETY: `type_name` only returns the `#[type_name]` literal of each message.
    unsafe {
        [
            ("SceneGraph", <SceneGraph as ZeroCopySend>::type_name()),
            ("GroundRequest", <GroundRequest as ZeroCopySend>::type_name()),
            ("GroundReply", <GroundReply as ZeroCopySend>::type_name()),
        ]
    }
}

/// The descriptor as JSON (what `runtime/clients/ipc-layout.json` holds).
pub fn descriptor() -> serde_json::Value {
    use serde_json::json;
    let all = layouts();
    let names = type_names();
    let layouts: Vec<serde_json::Value> = all
        .iter()
        .map(|l| {
            let type_name = names.iter().find(|(n, _)| *n == l.name).map(|(_, t)| *t);
            json!({
                "name": l.name,
                "type_name": type_name,
                "size": l.size,
                "align": l.align,
                "hash": type_name.map(|_| layout_hash(&all, &l.name)),
                "fields": l.fields.iter().map(|f| json!({
                    "name": f.name, "offset": f.offset, "type": f.ty, "count": f.count,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let pubsub = |c: super::service::PubSubSettings| {
        json!({
            "history_size": c.history_size,
            "subscriber_max_buffer_size": c.subscriber_max_buffer_size,
            "subscriber_max_borrowed_samples": c.subscriber_max_borrowed_samples,
            "enable_safe_overflow": c.enable_safe_overflow,
            "max_publishers": c.max_publishers,
            "max_subscribers": c.max_subscribers,
            "max_nodes": c.max_nodes,
        })
    };
    let g = GROUND_SETTINGS;
    let e = EVENT_SETTINGS;
    json!({
        "layout_version": LAYOUT_VERSION,
        "hash": "FNV-1a 32-bit over the canonical layout text Name{size,align:field@offset:type*count;...}, nested layouts spelled out",
        "layouts": layouts,
        "services": {
            "scene": {"name": "PREFIX/scene", "pattern": "publish_subscribe", "payload": "SceneGraph", "settings": pubsub(SCENE_SETTINGS), "event": "PREFIX/scene/event"},
            "ground": {"name": "PREFIX/ground", "pattern": "request_response", "request": "GroundRequest", "response": "GroundReply",
                "settings": {"max_servers": g.max_servers, "max_clients": g.max_clients,
                    "max_active_requests_per_client": g.max_active_requests_per_client,
                    "max_response_buffer_size": g.max_response_buffer_size, "max_nodes": g.max_nodes},
                "request_event": "PREFIX/ground/request-event", "response_event": "PREFIX/ground/response-event"},
            "goal": {"name": "PREFIX/goal", "pattern": "publish_subscribe", "payload": "GroundReply", "settings": pubsub(GOAL_SETTINGS), "event": "PREFIX/goal/event"},
            "event_settings": {"max_notifiers": e.max_notifiers, "max_listeners": e.max_listeners, "max_nodes": e.max_nodes},
            "default_prefix": super::service::DEFAULT_PREFIX,
        },
        "constants": {
            "MAX_OBJECTS": MAX_OBJECTS, "MAX_RELATIONS": MAX_RELATIONS, "MAX_ALTERNATIVES": MAX_ALTERNATIVES,
            "MAX_FEATURE_DIM": MAX_FEATURE_DIM, "ENCODER_ID_LEN": ENCODER_ID_LEN, "LABEL_LEN": LABEL_LEN,
            "PHRASE_LEN": PHRASE_LEN, "MESSAGE_LEN": MESSAGE_LEN,
            "OBJECT_FEATURE": OBJECT_FEATURE, "OBJECT_LABEL": OBJECT_LABEL, "OBJECT_SCORE": OBJECT_SCORE, "OBJECT_SCORE_SHIFT": OBJECT_SCORE_SHIFT,
            "RELATION_EMBEDDED": RELATION_EMBEDDED,
            "RELATION_DISTANCE": RELATION_DISTANCE, "RELATION_RING": RELATION_RING, "RELATION_DISTANCE_SHIFT": RELATION_DISTANCE_SHIFT,
            "SOURCE_ID_KNOWN": SOURCE_ID_KNOWN, "SOURCE_SIZE_KNOWN": SOURCE_SIZE_KNOWN, "SOURCE_LABEL_KNOWN": SOURCE_LABEL_KNOWN,
            "REPLY_SOURCE": REPLY_SOURCE, "REPLY_CONTAINED": REPLY_CONTAINED, "REPLY_NO_ENTROPY": REPLY_NO_ENTROPY,
            "REPLY_CONFIDENCE": REPLY_CONFIDENCE, "REPLY_CONFIDENCE_SHIFT": REPLY_CONFIDENCE_SHIFT,
            "REQUEST_NO_ENTROPY": REQUEST_NO_ENTROPY,
        },
        "predicates": lingo_core::Predicate::ALL.iter().map(|p| json!({"code": p.code(), "name": p.name(), "phrase": p.phrase()})).collect::<Vec<_>>(),
        "error_codes": ErrorCode::ALL.iter().map(|c| json!({"code": *c as u32, "name": c.name()})).collect::<Vec<_>>(),
    })
}

fn c_ident(name: &str) -> String {
    // "SceneGraph" -> "SCENE_GRAPH"
    let mut out = String::new();
    for (i, ch) in name.chars().enumerate() {
        if ch.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(ch.to_ascii_uppercase());
    }
    out
}

fn c_type(ty: &str) -> String {
    match ty {
        "u8" => "uint8_t".into(),
        "u32" => "uint32_t".into(),
        "u64" => "uint64_t".into(),
        "f32" => "float".into(),
        other => format!("lingo_{other}"),
    }
}

/// The C header of the layouts (what `runtime/clients/c/lingo_ipc.h` holds): one struct per
/// layout with `_Static_assert`s on every size, alignment and offset, the type names, capacities,
/// flags, service settings, predicate codes and error codes as macros.
pub fn c_header() -> String {
    use core::fmt::Write as _;
    let mut h = String::new();
    let w = &mut h;
    let _ = writeln!(
        w,
        "/* lingo IPC layouts, version {LAYOUT_VERSION} (docs/contracts/ipc.md). Generated from the Rust types by"
    );
    let _ =
        writeln!(w, " * lingo-runtime (runtime/src/ipc/layout.rs): do not edit; regenerate with");
    let _ = writeln!(w, " * LINGO_BLESS=1 cargo test -p lingo-runtime --test it layout. */");
    let _ = writeln!(
        w,
        "#ifndef LINGO_IPC_H\n#define LINGO_IPC_H\n\n#include <stddef.h>\n#include <stdint.h>\n"
    );
    c_macros(w);
    for l in &layouts() {
        c_struct(w, l);
    }
    let _ = writeln!(w, "\n#endif /* LINGO_IPC_H */");
    h
}

/// The header's macros: the layout version, the type names, capacities and flags, the
/// service settings, the predicate codes and the error codes.
fn c_macros(w: &mut String) {
    use core::fmt::Write as _;
    let _ = writeln!(w, "#define LINGO_IPC_LAYOUT_VERSION {LAYOUT_VERSION}");
    for (name, type_name) in type_names() {
        let _ = writeln!(w, "#define LINGO_{}_TYPE_NAME \"{type_name}\"", c_ident(name));
    }
    let d = descriptor();
    let _ = writeln!(w);
    if let Some(c) = d["constants"].as_object() {
        for (k, v) in c {
            let _ = writeln!(w, "#define LINGO_{k} {v}u");
        }
    }
    let _ = writeln!(w, "\n/* Service settings: every process opens each service with these. */");
    let _ = writeln!(w, "#define LINGO_DEFAULT_PREFIX \"{}\"", super::service::DEFAULT_PREFIX);
    for (svc, key) in [("scene", "SCENE"), ("ground", "GROUND"), ("goal", "GOAL")] {
        if let Some(settings) = d["services"][svc]["settings"].as_object() {
            for (k, v) in settings {
                let v = match v.as_bool() {
                    Some(b) => u8::from(b).to_string(),
                    None => format!("{v}u"),
                };
                let _ = writeln!(w, "#define LINGO_{key}_{} {v}", k.to_ascii_uppercase());
            }
        }
    }
    if let Some(settings) = d["services"]["event_settings"].as_object() {
        for (k, v) in settings {
            let _ = writeln!(w, "#define LINGO_EVENT_{} {v}u", k.to_ascii_uppercase());
        }
    }
    let _ = writeln!(w, "\n/* Predicate codes (RelationEntry.predicate). */");
    for p in lingo_core::Predicate::ALL {
        let _ = writeln!(
            w,
            "#define LINGO_PREDICATE_{} {}u",
            p.name().replace('-', "_").to_ascii_uppercase(),
            p.code()
        );
    }
    let _ = writeln!(w, "\n/* Error codes (GroundReply.error). */");
    for c in ErrorCode::ALL {
        let _ = writeln!(
            w,
            "#define LINGO_ERROR_{} {}u",
            c.name().replace('-', "_").to_ascii_uppercase(),
            c as u32
        );
    }
}

/// The struct of layout `l` with `_Static_assert`s on its size, alignment and every offset.
fn c_struct(w: &mut String, l: &Layout) {
    use core::fmt::Write as _;
    let _ = writeln!(w, "\ntypedef struct lingo_{} {{", l.name);
    for f in &l.fields {
        let dims = if f.count > 1 { format!("[{}]", f.count) } else { String::new() };
        let _ = writeln!(w, "    {} {}{dims};", c_type(&f.ty), f.name);
    }
    let _ = writeln!(w, "}} lingo_{};", l.name);
    let _ = writeln!(
        w,
        "_Static_assert(sizeof(lingo_{0}) == {1}, \"lingo_{0}: size {1}\");",
        l.name, l.size
    );
    let _ = writeln!(
        w,
        "_Static_assert(_Alignof(lingo_{0}) == {1}, \"lingo_{0}: alignment {1}\");",
        l.name, l.align
    );
    for f in &l.fields {
        let _ = writeln!(
            w,
            "_Static_assert(offsetof(lingo_{0}, {1}) == {2}, \"lingo_{0}.{1}: offset {2}\");",
            l.name, f.name, f.offset
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_name_carries_its_layout_hash() {
        let all = layouts();
        for (name, type_name) in type_names() {
            assert_eq!(
                type_name,
                expected_type_name(&all, name),
                "{name}: the layout changed; put the new name in its #[type_name] and regenerate \
                 runtime/clients (LINGO_BLESS=1 cargo test -p lingo-runtime --test it layout)"
            );
        }
    }

    #[test]
    fn fields_tile_each_layout_without_padding() {
        let all = layouts();
        for l in &all {
            let mut end = 0;
            for f in &l.fields {
                assert_eq!(f.offset, end, "{}.{} leaves a gap", l.name, f.name);
                let elem = match f.ty.as_str() {
                    "u8" => 1,
                    "u32" | "f32" => 4,
                    "u64" => 8,
                    other => all.iter().find(|x| x.name == other).expect("nested layout").size,
                };
                end += elem * f.count;
            }
            assert_eq!(end, l.size, "{} has trailing padding", l.name);
        }
    }

    #[test]
    fn swapping_two_fields_changes_the_hash() {
        let mut all = layouts();
        let before = layout_hash(&all, "GroundReply");
        let reply = all.iter_mut().find(|l| l.name == "GroundReply").unwrap();
        // `error` and `step_count`: same size, same type, swapped names.
        let (a, b) = (2, 3);
        let (na, nb) = (reply.fields[a].name, reply.fields[b].name);
        reply.fields[a].name = nb;
        reply.fields[b].name = na;
        assert_ne!(layout_hash(&all, "GroundReply"), before);
        assert_eq!(fnv1a32(b""), 0x811c_9dc5);
        assert_eq!(fnv1a32(b"a"), 0xe40c_292c);
    }
}
