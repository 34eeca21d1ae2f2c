//! The estimator `lingo ground` runs: where the file is (`--model`, else the default:
//! `LINGO_MODEL`, else the repository's `models/lingo-default.onnx`), loaded with the encoder
//! its metadata names by lingo-runtime's [`Pipeline::load`], the one loader of every front end.

use std::path::{Path, PathBuf};

pub use lingo_runtime::pipeline::{MODEL_ENV, default_model_path};
use lingo_runtime::{LoadError, Pipeline};

/// The model path: `explicit` (from `--model`), else [`default_model_path`].
pub fn model_path(explicit: Option<&Path>) -> PathBuf {
    match explicit {
        Some(p) => p.to_path_buf(),
        None => default_model_path(),
    }
}

/// Reads the model at `path` with the encoder its metadata names; every failure names the file.
pub fn load(path: &Path) -> Result<Pipeline, LoadError> {
    Pipeline::load(path)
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
        let e = load(&missing).unwrap_err();
        assert!(e.not_found && e.to_string().starts_with("no estimator model at "), "{e}");
        let text = dir.join("text.onnx");
        std::fs::write(&text, "not a model at all").unwrap();
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("text.onnx"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
