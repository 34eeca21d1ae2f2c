//! The estimator `lingo ground` runs: where the file is (`--model`, else the benchmark's
//! default: `LINGO_MODEL`, else the repository's `models/lingo-default.onnx`), which text
//! encoder its metadata names (lingo-runtime's `declared_encoder`), and the runtime's checked
//! load with that encoder.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lingo_runtime::{EncoderSpec, Estimator, declared_encoder};

pub use crate::bench::lingo::MODEL_ENV;
use crate::encoders::{TextEncoder, load_by_id};

/// The model path: `explicit` (from `--model`), else the benchmark's default
/// (`$LINGO_MODEL`, else `models/lingo-default.onnx` of the checkout the binary was built
/// from, so that `cargo run` finds it from any working directory).
pub fn model_path(explicit: Option<&Path>) -> PathBuf {
    match explicit {
        Some(p) => p.to_path_buf(),
        None => crate::bench::lingo::default_model_path(),
    }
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
    let (id, _) =
        declared_encoder(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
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
    fn the_flag_is_used_as_given() {
        let flag = Path::new("/tmp/a.onnx");
        assert_eq!(model_path(Some(flag)), flag);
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
