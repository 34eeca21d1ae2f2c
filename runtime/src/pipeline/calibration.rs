//! A model's calibration: per predicate, a factor on the angular concentration (kappa), one on
//! the mean distance (mu_d) and one on the distance's spread (sigma_d) of the mixtures its steps
//! give, fitted on held-out validation
//! episodes by `lingo bench calibrate` and kept beside the model file as
//! `<stem>.calibration.json` (docs/guides/runtime.md, rule 7).
//!
//! The estimator fits each predicate's training goals; for the four directions and the
//! diagonals those goals fill a half-plane or a quadrant, so the fitted von Mises is broad (kappa
//! about 4 for above/below), and for "far" the fitted distance sits near the threshold; a
//! product of several steps can then settle where one relation no longer holds. A kappa factor
//! above 1 sharpens that predicate's angle, a mu_d factor above 1 moves its ring out. The
//! network's outputs and state are unchanged; only the mixture a step adds to the product is.
//!
//! The file is untrusted text, parsed strictly: a format tag, the SHA-256 of the model file it
//! was fitted for (a calibration never applies to another model), and factors for predicates
//! by name (`kappa_scale`, and `mu_d_scale` and `sigma_d_scale` when present; the others keep
//! 1), each finite and
//! within [`MIN_SCALE`, `MAX_SCALE`]. Unknown fields are errors; so is a predicate named twice.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use lingo_core::Predicate;

use crate::StepScale;
pub use lingo_encoders::sha256_hex;
use serde::{Deserialize, Serialize};

/// The header every file fitted for one model carries (a calibration, a confidence model): its
/// format tag must be `format.1` and the model file's SHA-256 `sha.1`; otherwise the error says
/// which, and for another model how to refit (`refit`, the command).
pub(crate) fn check_fitted(
    format: (&str, &str),
    sha: (&str, &str),
    refit: &str,
) -> Result<(), String> {
    if format.0 != format.1 {
        return Err(format!("format is '{}', expected '{}'", format.0, format.1));
    }
    if sha.0 != sha.1 {
        return Err(format!(
            "it was fitted for the model with sha256 {}, not this one ({}); refit it with `{refit}` \
             or remove it",
            sha.0, sha.1
        ));
    }
    Ok(())
}

/// The format tag of a calibration file.
pub const CALIBRATION_FORMAT: &str = "lingo-calibration/1";

/// The smallest factor a file may give.
pub const MIN_SCALE: f32 = 0.01;
/// The largest factor a file may give.
pub const MAX_SCALE: f32 = 100.0;

/// Per-predicate factors on kappa, mu_d and sigma_d; 1 for every predicate by default
/// ([`Calibration::IDENTITY`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    scale: [StepScale; Predicate::ALL.len()],
}

impl Default for Calibration {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// The file's fields, as written.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    model_sha256: String,
    #[serde(deserialize_with = "unique_keys")]
    kappa_scale: BTreeMap<String, f32>,
    #[serde(default, deserialize_with = "unique_keys")]
    mu_d_scale: BTreeMap<String, f32>,
    #[serde(default, deserialize_with = "unique_keys")]
    sigma_d_scale: BTreeMap<String, f32>,
    /// How the file was made (the command), for people; not read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    made_by: Option<String>,
    /// What the fit measured, for people; not read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    validation: Option<serde_json::Value>,
}

impl Calibration {
    /// Every factor 1: the model's own mixtures.
    pub const IDENTITY: Calibration = Calibration { scale: [StepScale::ONE; Predicate::ALL.len()] };

    /// The factors of `predicate`'s steps.
    pub fn scale(&self, predicate: Predicate) -> StepScale {
        self.scale[index(predicate)]
    }

    /// This calibration with `predicate`'s kappa factor set to `scale`, which must be finite and
    /// within [`MIN_SCALE`, `MAX_SCALE`].
    pub fn with_kappa_scale(mut self, predicate: Predicate, scale: f32) -> Result<Self, String> {
        check_scale("kappa_scale", predicate.name(), scale)?;
        self.scale[index(predicate)].kappa = scale;
        Ok(self)
    }

    /// This calibration with `predicate`'s mu_d factor set to `scale` (the same range).
    pub fn with_mu_d_scale(mut self, predicate: Predicate, scale: f32) -> Result<Self, String> {
        check_scale("mu_d_scale", predicate.name(), scale)?;
        self.scale[index(predicate)].mu_d = scale;
        Ok(self)
    }

    /// This calibration with `predicate`'s sigma_d factor set to `scale` (the same range).
    pub fn with_sigma_d_scale(mut self, predicate: Predicate, scale: f32) -> Result<Self, String> {
        check_scale("sigma_d_scale", predicate.name(), scale)?;
        self.scale[index(predicate)].sigma_d = scale;
        Ok(self)
    }

    /// Whether every factor is 1.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// The factors other than 1, for logs: `kappa above x2.5, below x2.5; mu_d far x1.2; sigma_d
    /// above x1.5`, or
    /// `none` for the identity.
    pub fn summary(&self) -> String {
        let part = |what: &str, f: fn(StepScale) -> f32| {
            let items: Vec<String> = Predicate::ALL
                .iter()
                .filter(|&&p| f(self.scale(p)) != 1.0)
                .map(|&p| format!("{} x{}", p.name(), f(self.scale(p))))
                .collect();
            (!items.is_empty()).then(|| format!("{what} {}", items.join(", ")))
        };
        let parts: Vec<String> =
            [part("kappa", |s| s.kappa), part("mu_d", |s| s.mu_d), part("sigma_d", |s| s.sigma_d)]
                .into_iter()
                .flatten()
                .collect();
        if parts.is_empty() { "none".to_string() } else { parts.join("; ") }
    }

    /// Parses a calibration file's text for the model whose SHA-256 is `model_sha256` (lowercase
    /// hex, [`sha256_hex`]); every error names what is wrong.
    pub fn parse(text: &str, model_sha256: &str) -> Result<Self, String> {
        let file: File =
            serde_json::from_str(text).map_err(|e| format!("not a calibration file: {e}"))?;
        check_fitted(
            (&file.format, CALIBRATION_FORMAT),
            (&file.model_sha256, model_sha256),
            "lingo bench calibrate",
        )?;
        let mut out = Self::IDENTITY;
        let predicate = |map: &str, name: &str| {
            Predicate::from_name(name).ok_or_else(|| {
                let known: Vec<&str> = Predicate::ALL.iter().map(|p| p.name()).collect();
                format!("unknown predicate '{name}' in {map}; known: {}", known.join(", "))
            })
        };
        for (name, &scale) in &file.kappa_scale {
            out = out.with_kappa_scale(predicate("kappa_scale", name)?, scale)?;
        }
        for (name, &scale) in &file.mu_d_scale {
            out = out.with_mu_d_scale(predicate("mu_d_scale", name)?, scale)?;
        }
        for (name, &scale) in &file.sigma_d_scale {
            out = out.with_sigma_d_scale(predicate("sigma_d_scale", name)?, scale)?;
        }
        Ok(out)
    }

    /// The file text of this calibration for the model with SHA-256 `model_sha256`, with the
    /// command that made it and what the fit measured (both for people).
    pub fn to_file(
        &self,
        model_sha256: &str,
        made_by: &str,
        validation: serde_json::Value,
    ) -> String {
        let map = |f: fn(StepScale) -> f32| {
            Predicate::ALL.iter().map(|&p| (p.name().to_string(), f(self.scale(p)))).collect()
        };
        let file = File {
            format: CALIBRATION_FORMAT.to_string(),
            model_sha256: model_sha256.to_string(),
            kappa_scale: map(|s| s.kappa),
            mu_d_scale: map(|s| s.mu_d),
            sigma_d_scale: map(|s| s.sigma_d),
            made_by: Some(made_by.to_string()),
            validation: Some(validation),
        };
        // A map of strings and numbers always serialises.
        let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
        text.push('\n');
        text
    }
}

/// A map of factors that refuses a key given twice (serde_json would keep the last).
fn unique_keys<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BTreeMap<String, f32>, D::Error> {
    struct Unique;
    impl<'de> serde::de::Visitor<'de> for Unique {
        type Value = BTreeMap<String, f32>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a map from predicate names to numbers")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some((k, v)) = map.next_entry::<String, f32>()? {
                if out.contains_key(&k) {
                    return Err(serde::de::Error::custom(format!(
                        "predicate '{k}' is given twice"
                    )));
                }
                out.insert(k, v);
            }
            Ok(out)
        }
    }
    d.deserialize_map(Unique)
}

/// `p`'s slot: its code, which is its position in `Predicate::ALL`.
fn index(p: Predicate) -> usize {
    p.code() as usize
}

fn check_scale(map: &str, name: &str, scale: f32) -> Result<(), String> {
    if scale.is_finite() && (MIN_SCALE..=MAX_SCALE).contains(&scale) {
        Ok(())
    } else {
        Err(format!(
            "{map} of '{name}' is {scale}, expected a number from {MIN_SCALE} to {MAX_SCALE}"
        ))
    }
}

/// Where the calibration of the model at `model` lives: beside it, `<stem>.calibration.json`.
pub fn calibration_path(model: &Path) -> PathBuf {
    let stem = model.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    model.with_file_name(format!("{stem}.calibration.json"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHA: &str = "ab";

    fn file(body: &str) -> String {
        format!(r#"{{"format": "lingo-calibration/1", "model_sha256": "ab", {body}}}"#)
    }

    #[test]
    fn a_file_round_trips_and_unnamed_predicates_keep_one() {
        let c = Calibration::IDENTITY.with_kappa_scale(Predicate::Above, 2.5).unwrap();
        let c = c.with_kappa_scale(Predicate::BelowLeft, 3.0).unwrap();
        let text = c.to_file(SHA, "lingo bench calibrate", serde_json::json!({"score": 99.0}));
        assert_eq!(Calibration::parse(&text, SHA).unwrap(), c);
        let c = c.with_mu_d_scale(Predicate::Far, 1.2).unwrap();
        let text = c.to_file(SHA, "lingo bench calibrate", serde_json::json!({}));
        assert_eq!(Calibration::parse(&text, SHA).unwrap(), c);
        let partial = Calibration::parse(&file(r#""kappa_scale": {"above": 2.0}"#), SHA).unwrap();
        assert_eq!(
            partial.scale(Predicate::Above),
            StepScale { kappa: 2.0, mu_d: 1.0, sigma_d: 1.0 }
        );
        assert_eq!(partial.scale(Predicate::Left), StepScale::ONE);
        let far =
            Calibration::parse(&file(r#""kappa_scale": {}, "mu_d_scale": {"far": 1.25}"#), SHA)
                .unwrap();
        assert_eq!(far.scale(Predicate::Far), StepScale { kappa: 1.0, mu_d: 1.25, sigma_d: 1.0 });
        assert!(Calibration::parse(&file(r#""kappa_scale": {}"#), SHA).unwrap().is_identity());
        assert_eq!(Calibration::IDENTITY.summary(), "none");
        assert_eq!(c.summary(), "kappa above x2.5, below-left x3; mu_d far x1.2");
        let c = c.with_sigma_d_scale(Predicate::Below, 1.5).unwrap();
        let text = c.to_file(SHA, "lingo bench calibrate", serde_json::json!({}));
        assert_eq!(Calibration::parse(&text, SHA).unwrap(), c);
        assert_eq!(
            c.summary(),
            "kappa above x2.5, below-left x3; mu_d far x1.2; sigma_d below x1.5"
        );
        let s =
            Calibration::parse(&file(r#""kappa_scale": {}, "sigma_d_scale": {"left": 2}"#), SHA)
                .unwrap();
        assert_eq!(s.scale(Predicate::Left), StepScale { kappa: 1.0, mu_d: 1.0, sigma_d: 2.0 });
    }

    #[test]
    fn bad_files_are_specific_errors() {
        let err = |text: &str| Calibration::parse(text, SHA).unwrap_err();
        assert!(err("{").contains("not a calibration file"));
        assert!(
            err(&file(r#""kappa_scale": {"upward": 2.0}"#)).contains("unknown predicate 'upward'")
        );
        assert!(
            err(&file(r#""kappa_scale": {"above": 0.0}"#)).contains("kappa_scale of 'above' is 0")
        );
        assert!(
            err(&file(r#""kappa_scale": {}, "mu_d_scale": {"far": 200}"#))
                .contains("mu_d_scale of 'far' is 200")
        );
        assert!(
            err(&file(r#""kappa_scale": {}, "mu_d_scale": {"near": 2}"#))
                .contains("unknown predicate 'near' in mu_d_scale")
        );
        assert!(
            err(&file(r#""kappa_scale": {"above": 1e9}"#))
                .contains("expected a number from 0.01 to 100")
        );
        assert!(
            err(&file(r#""kappa_scale": {}, "sigma_d_scale": {"far": -2}"#))
                .contains("sigma_d_scale of 'far' is -2")
        );
        assert!(err(&file(r#""kappa_scale": {"above": "2"}"#)).contains("not a calibration file"));
        assert!(err(&file(r#""kappa_scale": {}, "extra": 1"#)).contains("unknown field `extra`"));
        assert!(
            err(&file(r#""kappa_scale": {"above": 2.0, "above": 3.0}"#))
                .contains("predicate 'above' is given twice")
        );
        let other = r#"{"format": "lingo-calibration/1", "model_sha256": "cd", "kappa_scale": {}}"#;
        assert!(err(other).contains("fitted for the model with sha256 cd, not this one (ab)"));
        let format =
            r#"{"format": "lingo-calibration/2", "model_sha256": "ab", "kappa_scale": {}}"#;
        assert!(err(format).contains("format is 'lingo-calibration/2'"));
        assert!(Calibration::IDENTITY.with_kappa_scale(Predicate::Far, f32::NAN).is_err());
    }

    #[test]
    fn the_file_sits_beside_the_model() {
        assert_eq!(
            calibration_path(Path::new("models/lingo-default.onnx")),
            PathBuf::from("models/lingo-default.calibration.json")
        );
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
