//! A small estimator with fixed seeded weights, written once per test binary, for the static
//! encoder (its id and dimension), so that `lingo ground` can run before the default model
//! exists.

use std::path::PathBuf;
use std::sync::OnceLock;

use lingo_export::onnx::{self, ModelInfo};
use lingo_export::{DEFAULT_PREDICATES, EdgeTable, EstimatorConfig, Frame, Network};
use lingo_host_tools::encoders::{StaticEncoder, TextEncoder};

/// D_H of the test model: small, so the debug-build tests stay fast.
const D_H: usize = 8;
const SEED: u64 = 7;

/// The path of the seeded model (written on first use under the target's test directory).
pub(crate) fn model() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let encoder = StaticEncoder::embedded().expect("static encoder");
        let dim = encoder.dim();
        let table = EdgeTable::placeholder(&DEFAULT_PREDICATES, dim, SEED + 1);
        let net = Network::seeded(EstimatorConfig::new(dim, D_H), table, SEED).expect("network");
        let info = ModelInfo {
            encoder_id: encoder.id().to_string(),
            frame: Frame::REFERENCE,
            training_data_digest: None,
            provenance: format!("host-tools tests: seeded, D_H {D_H}, seed {SEED}"),
        };
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        std::fs::create_dir_all(&dir).expect("test dir");
        let path = dir.join(format!("ground-seeded-{}.onnx", std::process::id()));
        onnx::write_model(&net, &info, &path).expect("write model");
        path
    })
}
