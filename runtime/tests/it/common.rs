//! Shared helpers: small seeded estimators written as ONNX bytes, scenes and their features.

use lingo_core::{Aabb, Point, Scene, SceneObject, Vector, default_workspace};
use lingo_export::onnx::{self, ModelInfo};
use lingo_export::{Draws, EdgeTable, EstimatorConfig, Frame, Network, SplitMix64};
use lingo_runtime::EncoderSpec;
use tract_onnx::pb::ModelProto;

/// The encoder id written into every test model.
pub(crate) const ENCODER: &str = "test-encoder";
/// D_in of the test models.
pub(crate) const D_IN: usize = 16;
/// D_H of the test models.
pub(crate) const D_H: usize = 8;

pub(crate) fn spec() -> EncoderSpec<'static> {
    EncoderSpec { id: ENCODER, dim: D_IN }
}

/// A seeded network with every parameter perturbed (so no layer norm is an identity), with the
/// given edge-predicate names in id order.
pub(crate) fn network(predicates: &[&str], seed: u64) -> Network {
    let table = EdgeTable::placeholder(predicates, D_IN, seed + 1);
    let net = Network::seeded(EstimatorConfig::new(D_IN, D_H), table, seed).expect("network");
    net.params().perturb(seed + 2, 0.05).expect("perturb");
    net
}

/// [`network`] with the estimator-v2 `node_geom` input.
pub(crate) fn geom_network(predicates: &[&str], seed: u64) -> Network {
    let table = EdgeTable::placeholder(predicates, D_IN, seed + 1);
    let config = EstimatorConfig { node_geom: true, ..EstimatorConfig::new(D_IN, D_H) };
    let net = Network::seeded(config, table, seed).expect("network");
    net.params().perturb(seed + 2, 0.05).expect("perturb");
    net
}

pub(crate) fn info() -> ModelInfo {
    ModelInfo {
        encoder_id: ENCODER.into(),
        frame: Frame::REFERENCE,
        training_data_digest: None,
        provenance: "runtime/tests".into(),
    }
}

pub(crate) fn bytes(net: &Network) -> Vec<u8> {
    onnx::model_bytes(net, &info()).expect("model bytes")
}

pub(crate) fn proto(net: &Network) -> ModelProto {
    onnx::model_proto(net, &info()).expect("model proto")
}

pub(crate) fn encode(p: &ModelProto) -> Vec<u8> {
    prost::Message::encode_to_vec(p)
}

pub(crate) fn normals(rng: &mut SplitMix64, len: usize) -> Vec<f32> {
    (0..len).map(|_| rng.normal() as f32).collect()
}

fn object(id: u32, c: [f32; 2], s: [f32; 2]) -> SceneObject {
    SceneObject::new(
        id,
        Aabb::from_center_size(Point::new(c[0], c[1]), Vector::new(s[0], s[1])).expect("box"),
    )
}

/// Seven objects on the default table: a bowl with a small item inside it, one near pair and
/// three isolated objects, so that build_edges gives one "in" and two "near" edges.
pub(crate) fn scene7() -> Scene {
    let objects = [
        object(3, [0.30, 0.25], [0.16, 0.16]),
        object(5, [0.31, 0.24], [0.04, 0.04]),
        object(7, [0.70, 0.10], [0.05, 0.05]),
        object(8, [0.80, 0.15], [0.05, 0.05]),
        object(9, [0.95, 0.45], [0.04, 0.04]),
        object(11, [0.05, 0.05], [0.04, 0.04]),
        object(12, [0.60, 0.40], [0.06, 0.03]),
    ];
    Scene::from_objects(default_workspace(), &objects).expect("scene")
}

/// One object.
pub(crate) fn scene1() -> Scene {
    Scene::from_objects(default_workspace(), &[object(1, [0.4, 0.3], [0.05, 0.05])]).expect("scene")
}

/// A pipeline over `net`'s file, with a hash encoder of the model's dimension (and that encoder).
pub(crate) fn pipeline(net: &Network) -> (lingo_runtime::Pipeline, lingo_encoders::HashEncoder) {
    use lingo_encoders::{HashEncoder, TextEncoder};
    let enc = HashEncoder::new(D_IN).expect("encoder");
    let mut info = info();
    info.encoder_id = enc.id().to_string();
    let bytes = onnx::model_bytes(net, &info).expect("bytes");
    let est = lingo_runtime::Estimator::from_bytes(&bytes, EncoderSpec { id: enc.id(), dim: D_IN })
        .expect("load");
    (
        lingo_runtime::Pipeline::new(est, Box::new(HashEncoder::new(D_IN).expect("encoder")))
            .expect("pipeline"),
        enc,
    )
}

/// [`scene7`]'s objects as pipeline inputs with these labels (no features: the pipeline encodes
/// the labels).
pub(crate) fn labelled_scene7(
    labels: [&'static str; 7],
) -> Vec<lingo_runtime::ObjectInput<'static>> {
    scene7()
        .objects()
        .iter()
        .zip(labels)
        .map(|(o, l)| lingo_runtime::ObjectInput {
            id: o.id,
            center: [o.bbox.center().x, o.bbox.center().y],
            size: [o.bbox.size().x, o.bbox.size().y],
            label: Some(l),
            feature: None,
            score: None,
        })
        .collect()
}
