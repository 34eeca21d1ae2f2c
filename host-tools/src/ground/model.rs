//! The estimator `lingo ground` runs: where the file is (`--model`, `LINGO_MODEL`, the
//! repository's `models/lingo-default.onnx`), which text encoder its metadata names, and the
//! runtime's checked load with that encoder.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lingo_runtime::{EncoderSpec, Estimator};

use crate::encoders::{TextEncoder, load_by_id};

/// The environment variable that overrides the default model path.
pub const MODEL_ENV: &str = "LINGO_MODEL";

/// The default model, relative to the repository root.
pub const DEFAULT_MODEL: &str = "models/lingo-default.onnx";

/// The default model in the checkout this binary was built from, so that `cargo run` finds it
/// from any working directory.
const BUILT_DEFAULT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lingo-default.onnx");

/// The model path: `explicit` (from `--model`), else `$LINGO_MODEL`, else
/// `models/lingo-default.onnx` under the working directory when it exists there, else the one
/// in the checkout the binary was built from.
pub fn model_path(explicit: Option<&Path>, env: Option<String>) -> PathBuf {
    if let Some(p) = explicit {
        return p.to_path_buf();
    }
    if let Some(p) = env.filter(|v| !v.trim().is_empty()) {
        return PathBuf::from(p);
    }
    let local = Path::new(DEFAULT_MODEL);
    if local.is_file() {
        return local.to_path_buf();
    }
    PathBuf::from(BUILT_DEFAULT)
}

/// The `lingo.encoder.id` of an ONNX file, read from its metadata before the full load (the
/// runtime's load wants the encoder up front).
pub fn encoder_id(bytes: &[u8]) -> anyhow::Result<String> {
    use tract_onnx::prelude::Framework as _;
    let proto = tract_onnx::onnx()
        .proto_model_for_read(&mut &bytes[..])
        .map_err(|e| anyhow::anyhow!("not an ONNX model: {e}"))?;
    proto
        .metadata_props
        .iter()
        .find(|p| p.key == "lingo.encoder.id")
        .map(|p| p.value.clone())
        .ok_or_else(|| anyhow::anyhow!("the model has no lingo.encoder.id metadata"))
}

/// A loaded estimator with the encoder it was built for.
pub struct LoadedModel {
    /// The file it came from.
    pub path: PathBuf,
    /// The checked, optimised estimator.
    pub estimator: Estimator,
    /// The text encoder its metadata names.
    pub encoder: Box<dyn TextEncoder>,
    /// Time to read, check and optimise the file and load the encoder.
    pub load_time: Duration,
}

impl std::fmt::Debug for LoadedModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedModel")
            .field("path", &self.path)
            .field("encoder", &self.encoder.id())
            .finish()
    }
}

/// Reads the model at `path`, loads the encoder its metadata names and checks the file against
/// it. Every failure is a message naming the file.
pub fn load(path: &Path) -> anyhow::Result<LoadedModel> {
    let start = Instant::now();
    let bytes = std::fs::read(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            anyhow::anyhow!(
                "no estimator model at {}: pass --model FILE or set {MODEL_ENV}",
                path.display()
            )
        } else {
            anyhow::anyhow!("cannot read the model {}: {e}", path.display())
        }
    })?;
    let id = encoder_id(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let encoder = load_by_id(&id).map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))?;
    let estimator = Estimator::from_bytes(
        &bytes,
        EncoderSpec {
            id: encoder.id(),
            dim: encoder.dim(),
        },
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(LoadedModel {
        path: path.to_path_buf(),
        estimator,
        encoder,
        load_time: start.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flag_beats_the_variable_which_beats_the_default() {
        let flag = Path::new("/tmp/a.onnx");
        assert_eq!(model_path(Some(flag), Some("/tmp/b.onnx".into())), flag);
        assert_eq!(
            model_path(None, Some("/tmp/b.onnx".into())),
            Path::new("/tmp/b.onnx")
        );
        let d = model_path(None, Some("  ".into()));
        assert!(d.ends_with("models/lingo-default.onnx"), "{}", d.display());
    }

    #[test]
    fn files_that_are_not_models_are_named() {
        let dir = std::env::temp_dir().join(format!("lingo-model-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.onnx");
        let e = load(&missing).unwrap_err().to_string();
        assert!(e.starts_with("no estimator model at "), "{e}");
        let text = dir.join("text.onnx");
        std::fs::write(&text, "not a model at all").unwrap();
        let e = format!("{:#}", load(&text).unwrap_err());
        assert!(e.contains("text.onnx"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
