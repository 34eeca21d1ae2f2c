//! The success probability of a goal (issue 36 item 5): how likely the goal satisfies the
//! instruction, from the shape of the final distribution, the network's attention and the
//! parse, calibrated on generated episodes by `lingo bench confidence` and kept beside the
//! model as `<stem>.confidence.json` (docs/guides/runtime.md, "Confidence").
//!
//! # The features ([`Features`])
//! Seven numbers of a placement, each in a fixed range:
//! 1. `top_share`: the goal's mass share (the first alternative's: the distribution's mass
//!    within the candidates' separation of the goal), 0-1;
//! 2. `entropy`: the grid distribution's entropy over the most a grid of its cells can have
//!    (ln of the cell count), 0-1;
//! 3. `attention`: the least, over the steps, of the weight the network gives the object the
//!    step attends to, 0-1;
//! 4. `margin`: the least, over the steps, of that weight less the next object's (the moved
//!    object left out), -1-1: a step that could as well attend another object;
//! 5. `steps`: the number of relation steps over [`lingo_core::MAX_STEPS`], 0-1;
//! 6. `stated`: 1 when a step's mixture is the instruction's own (a stated distance or
//!    "between", pipeline rule 9), else 0;
//! 7. `contained`: 1 when the goal was searched inside a container ("in"), else 0.
//!
//! # The model ([`ConfidenceModel`])
//! Logistic regression on the standardised features: `p = 1 / (1 + e^-(b + sum w_i z_i))`,
//! `z_i = (x_i - mean_i) / scale_i`, fitted by Newton's method with a small ridge ([`fit`]).
//! A placement without ranked alternatives or entropy (`top_k` 0, `entropy` off) has no
//! features, so no confidence.
//!
//! # The file
//! Untrusted text, parsed strictly: a format tag, the SHA-256 of the model file it was fitted
//! for (a confidence model never applies to another model), the feature names in order (they
//! must be [`FEATURES`]), and per feature a finite mean, a positive finite scale and a finite
//! weight, with a finite intercept. Unknown fields are errors. `made_by` and `measured` are for
//! people (the command and the calibration error it measured).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::Placement;

/// The format tag of a confidence file.
pub const CONFIDENCE_FORMAT: &str = "lingo-confidence/1";

/// The feature names, in order (module docs).
pub const FEATURES: [&str; 7] =
    ["top_share", "entropy", "attention", "margin", "steps", "stated", "contained"];

/// The confidence file beside a model: `<stem>.confidence.json`.
pub fn confidence_path(model: &Path) -> PathBuf {
    model.with_extension("confidence.json")
}

/// One placement's features (module docs), in [`FEATURES`] order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Features(pub [f64; 7]);

impl Features {
    /// The features of `placement`, whose steps had a mixture of the instruction's own when
    /// `stated`; `None` without ranked alternatives or entropy.
    pub fn of(placement: &Placement, stated: bool) -> Option<Features> {
        let g = &placement.grounding;
        let top_share = f64::from(g.alternatives.first()?.mass_share);
        let cells = f64::from(placement.grid.nx()) * f64::from(placement.grid.ny());
        let entropy = f64::from(g.entropy?) / cells.ln().max(1e-9);
        let (mut attention, mut margin) = (1.0f64, 1.0f64);
        for s in &placement.steps {
            let w = f64::from(s.attended_weight);
            let next = s
                .outputs
                .log_w
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != s.attended && Some(i) != placement.moved)
                .map(|(_, l)| f64::from(l.exp()))
                .fold(0.0, f64::max);
            attention = attention.min(w);
            margin = margin.min(w - next);
        }
        let steps = placement.steps.len() as f64 / lingo_core::MAX_STEPS as f64;
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let x = [
            top_share.clamp(0.0, 1.0),
            entropy.clamp(0.0, 1.0),
            attention.clamp(0.0, 1.0),
            margin.clamp(-1.0, 1.0),
            steps.clamp(0.0, 1.0),
            flag(stated),
            flag(placement.contained),
        ];
        x.iter().all(|v| v.is_finite()).then_some(Features(x))
    }
}

/// Whether a step's mixture is the instruction's own: a stated distance or "between"
/// (pipeline rule 9), the `stated` feature.
pub fn stated(relations: &[super::RelationInput<'_>]) -> bool {
    relations.iter().any(|r| r.distance.is_some() || r.predicate == lingo_core::Predicate::Between)
}

/// A fitted confidence model (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ConfidenceModel {
    /// Per feature: mean and scale of the standardisation, and weight.
    pub mean: [f64; 7],
    /// Per feature: the scale (positive).
    pub scale: [f64; 7],
    /// Per feature: the weight on the standardised feature.
    pub weight: [f64; 7],
    /// The intercept.
    pub intercept: f64,
}

impl ConfidenceModel {
    /// The probability that the placement with `features` satisfies its instruction, 0-1.
    pub fn predict(&self, features: &Features) -> f64 {
        let mut t = self.intercept;
        for i in 0..7 {
            t += self.weight[i] * (features.0[i] - self.mean[i]) / self.scale[i];
        }
        1.0 / (1.0 + (-t).exp())
    }

    /// Parses a confidence file for the model whose SHA-256 is `model_sha256`; every error
    /// names what is wrong.
    pub fn parse(text: &str, model_sha256: &str) -> Result<Self, String> {
        let file: File =
            serde_json::from_str(text).map_err(|e| format!("not a confidence file: {e}"))?;
        super::calibration::check_fitted(
            (&file.format, CONFIDENCE_FORMAT),
            (&file.model_sha256, model_sha256),
            "lingo bench confidence --fit",
        )?;
        if file.features != FEATURES {
            return Err(format!("its features are {:?}, expected {:?}", file.features, FEATURES));
        }
        let array = |name: &str, v: &[f64], positive: bool| -> Result<[f64; 7], String> {
            let a: [f64; 7] =
                v.try_into().map_err(|_| format!("{name} has {} values, expected 7", v.len()))?;
            if let Some(bad) = a.iter().find(|x| !x.is_finite() || (positive && **x <= 0.0)) {
                let want = if positive { "a positive finite number" } else { "a finite number" };
                return Err(format!("{name} holds {bad}, not {want}"));
            }
            Ok(a)
        };
        if !file.intercept.is_finite() {
            return Err(format!("intercept is {}, not a finite number", file.intercept));
        }
        Ok(ConfidenceModel {
            mean: array("mean", &file.mean, false)?,
            scale: array("scale", &file.scale, true)?,
            weight: array("weight", &file.weight, false)?,
            intercept: file.intercept,
        })
    }

    /// The file text of this model for the model file with SHA-256 `model_sha256`, with the
    /// command that made it and what it measured (both for people).
    pub fn to_file(
        &self,
        model_sha256: &str,
        made_by: &str,
        measured: serde_json::Value,
    ) -> String {
        let file = File {
            format: CONFIDENCE_FORMAT.to_string(),
            model_sha256: model_sha256.to_string(),
            features: FEATURES.iter().map(|s| s.to_string()).collect(),
            mean: self.mean.to_vec(),
            scale: self.scale.to_vec(),
            weight: self.weight.to_vec(),
            intercept: self.intercept,
            made_by: Some(made_by.to_string()),
            measured: Some(measured),
        };
        // Numbers, strings and a JSON value always serialise.
        serde_json::to_string_pretty(&file).unwrap_or_default() + "\n"
    }
}

/// The file's fields (module docs).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    model_sha256: String,
    features: Vec<String>,
    mean: Vec<f64>,
    scale: Vec<f64>,
    weight: Vec<f64>,
    intercept: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    made_by: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    measured: Option<serde_json::Value>,
}

/// The ridge on the weights (not the intercept) of [`fit`].
pub const RIDGE: f64 = 1e-2;

/// Fits the model to `samples` (features, whether the goal satisfied its instruction): the
/// features standardised (a constant feature keeps scale 1), then Newton's method on the
/// log-likelihood with [`RIDGE`] times the squared weights, at most 100 steps or until a step
/// moves no weight by more than 1e-10. `None` with no sample.
pub fn fit(samples: &[(Features, bool)]) -> Option<ConfidenceModel> {
    let n = samples.len();
    if n == 0 {
        return None;
    }
    let mut mean = [0.0; 7];
    let mut scale = [1.0; 7];
    for i in 0..7 {
        mean[i] = samples.iter().map(|s| s.0.0[i]).sum::<f64>() / n as f64;
        let var = samples.iter().map(|s| (s.0.0[i] - mean[i]).powi(2)).sum::<f64>() / n as f64;
        if var > 1e-12 {
            scale[i] = var.sqrt();
        }
    }
    let z: Vec<[f64; 8]> = samples
        .iter()
        .map(|(f, _)| {
            let mut r = [1.0; 8];
            for i in 0..7 {
                r[i + 1] = (f.0[i] - mean[i]) / scale[i];
            }
            r
        })
        .collect();
    let y: Vec<f64> = samples.iter().map(|s| if s.1 { 1.0 } else { 0.0 }).collect();
    let mut beta = [0.0f64; 8];
    for _ in 0..100 {
        let mut grad = [0.0f64; 8];
        let mut hess = [[0.0f64; 8]; 8];
        for (row, &yi) in z.iter().zip(&y) {
            let t: f64 = row.iter().zip(&beta).map(|(a, b)| a * b).sum();
            let p = 1.0 / (1.0 + (-t).exp());
            let w = (p * (1.0 - p)).max(1e-12);
            for a in 0..8 {
                grad[a] += (yi - p) * row[a];
                for b in 0..8 {
                    hess[a][b] += w * row[a] * row[b];
                }
            }
        }
        for a in 1..8 {
            grad[a] -= 2.0 * RIDGE * beta[a];
            hess[a][a] += 2.0 * RIDGE;
        }
        let step = solve(hess, grad)?;
        let mut moved = 0.0f64;
        for a in 0..8 {
            beta[a] += step[a];
            moved = moved.max(step[a].abs());
        }
        if moved < 1e-10 {
            break;
        }
    }
    let mut weight = [0.0; 7];
    weight.copy_from_slice(&beta[1..]);
    Some(ConfidenceModel { mean, scale, weight, intercept: beta[0] })
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` when singular.
fn solve(mut a: [[f64; 8]; 8], mut b: [f64; 8]) -> Option<[f64; 8]> {
    for c in 0..8 {
        let p = (c..8).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c];
        for r in c + 1..8 {
            let f = a[r][c] / pivot[c];
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 8];
    for c in (0..8).rev() {
        let s: f64 = (c + 1..8).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    Some(x)
}

/// One bin of a reliability diagram: the predictions in `[lo, hi)` (the last bin closed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bin {
    /// The bin's lower edge.
    pub lo: f64,
    /// The bin's upper edge.
    pub hi: f64,
    /// How many predictions fell in it.
    pub count: usize,
    /// Their mean predicted probability (0 when empty).
    pub confidence: f64,
    /// The share of them that succeeded (0 when empty).
    pub accuracy: f64,
}

/// The reliability diagram of `predictions` (probability, success) over `bins` equal bins.
pub fn reliability(predictions: &[(f64, bool)], bins: usize) -> Vec<Bin> {
    let bins = bins.max(1);
    let mut out: Vec<Bin> = (0..bins)
        .map(|b| Bin {
            lo: b as f64 / bins as f64,
            hi: (b + 1) as f64 / bins as f64,
            count: 0,
            confidence: 0.0,
            accuracy: 0.0,
        })
        .collect();
    for &(p, ok) in predictions {
        let b = ((p * bins as f64) as usize).min(bins - 1);
        out[b].count += 1;
        out[b].confidence += p;
        out[b].accuracy += if ok { 1.0 } else { 0.0 };
    }
    for b in &mut out {
        if b.count > 0 {
            b.confidence /= b.count as f64;
            b.accuracy /= b.count as f64;
        }
    }
    out
}

/// The expected calibration error of `predictions` over `bins` equal bins: the mean, weighted
/// by count, of each bin's |accuracy - confidence| (0 with no prediction).
pub fn expected_calibration_error(predictions: &[(f64, bool)], bins: usize) -> f64 {
    let n = predictions.len().max(1) as f64;
    reliability(predictions, bins)
        .iter()
        .map(|b| b.count as f64 / n * (b.accuracy - b.confidence).abs())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(x: f64, ok: bool) -> (Features, bool) {
        (Features([x, 1.0 - x, 0.5, 0.1, 0.25, 0.0, 0.0]), ok)
    }

    #[test]
    fn the_fit_recovers_a_logistic_law_and_is_calibrated_on_its_own_law() {
        // Success with probability sigma(8 (x - 0.5)): a seeded draw per sample.
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let law = |x: f64| 1.0 / (1.0 + (-8.0 * (x - 0.5)).exp());
        let samples: Vec<(Features, bool)> = (0..4000)
            .map(|i| {
                let x = (i % 100) as f64 / 100.0;
                sample(x, next() < law(x))
            })
            .collect();
        let m = fit(&samples).unwrap();
        for x in [0.1, 0.5, 0.9] {
            let p = m.predict(&sample(x, true).0);
            assert!((p - law(x)).abs() < 0.05, "at {x}: {p} against {}", law(x));
        }
        let preds: Vec<(f64, bool)> = samples.iter().map(|(f, ok)| (m.predict(f), *ok)).collect();
        assert!(expected_calibration_error(&preds, 10) < 0.03);
        // A constant prediction of the wrong rate is off by the difference.
        let all =
            vec![(0.9, true); 50].into_iter().chain(vec![(0.9, false); 50]).collect::<Vec<_>>();
        assert!((expected_calibration_error(&all, 10) - 0.4).abs() < 1e-12);
        assert_eq!(fit(&[]), None);
    }

    #[test]
    fn the_file_round_trips_and_bad_files_are_refused() {
        let m = fit(&[sample(0.2, false), sample(0.8, true), sample(0.9, true)]).unwrap();
        let text = m.to_file("ab", "test", serde_json::json!({"ece": 0.0}));
        let back = ConfidenceModel::parse(&text, "ab").unwrap();
        assert_eq!(back, m);
        assert!(ConfidenceModel::parse(&text, "cd").unwrap_err().contains("fitted for the model"));
        let bad = text.replace("\"intercept\"", "\"intercept2\"");
        assert!(ConfidenceModel::parse(&bad, "ab").is_err());
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["scale"][0] = serde_json::json!(0.0);
        let e = ConfidenceModel::parse(&v.to_string(), "ab").unwrap_err();
        assert!(e.contains("scale holds 0"), "{e}");
        v["scale"][0] = serde_json::json!(1.0);
        v["features"][0] = serde_json::json!("share");
        assert!(ConfidenceModel::parse(&v.to_string(), "ab").unwrap_err().contains("features"));
        v["features"][0] = serde_json::json!("top_share");
        v["weight"] = serde_json::json!([1.0]);
        assert!(ConfidenceModel::parse(&v.to_string(), "ab").unwrap_err().contains("1 values"));
    }
}
