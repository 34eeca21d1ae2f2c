//! Rule 7 of the pipeline: the calibration file beside a model multiplies each step's kappa,
//! mu_d and sigma_d by its predicate's factors (the network's outputs unchanged), is refused with a message naming
//! it when it is broken or was fitted for another model, and is switched off by
//! `PlacementOptions::calibrated`.

use lingo_core::{Predicate, default_workspace};
use lingo_encoders::{HashEncoder, TextEncoder};
use lingo_export::onnx;
use lingo_runtime::pipeline::{Calibration, calibration, calibration_path};
use lingo_runtime::{
    Moved, ObjectRef, Pipeline, PlacementOptions, RelationInput, RuntimeError, SceneInput,
    StepScale,
};

use crate::common;

const LABELS: [&str; 7] =
    ["brown box", "red cube", "blue ring", "green cube", "gray cube", "cyan ring", "yellow bowl"];

/// A model file (hash encoder) in a fresh folder, and its bytes.
fn model_file(dir: &std::path::Path) -> (std::path::PathBuf, Vec<u8>) {
    let net = common::geom_network(&["in", "near"], 9);
    let mut info = common::info();
    info.encoder_id = HashEncoder::new(common::D_IN).expect("encoder").id().to_string();
    let bytes = onnx::model_bytes(&net, &info).expect("bytes");
    let path = dir.join("model.onnx");
    std::fs::write(&path, &bytes).expect("write model");
    (path, bytes)
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lingo-calibration-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn the_file_beside_the_model_scales_its_predicates_kappa_only() {
    let dir = temp_dir("scales");
    let (path, bytes) = model_file(&dir);
    let plain = Pipeline::load(&path).expect("load without a calibration");
    assert!(plain.calibration().is_identity());
    let cal = Calibration::IDENTITY.with_kappa_scale(Predicate::Above, 2.5).expect("scale");
    let cal = cal.with_mu_d_scale(Predicate::Far, 1.2).expect("scale");
    let cal = cal.with_sigma_d_scale(Predicate::Left, 1.5).expect("scale");
    let text = cal.to_file(&calibration::sha256_hex(&bytes), "test", serde_json::json!({}));
    std::fs::write(calibration_path(&path), text).expect("write calibration");
    let p = Pipeline::load(&path).expect("load with a calibration");
    assert_eq!(p.calibration(), &cal);

    let objects = common::labelled_scene7(LABELS);
    let scene = SceneInput { workspace: default_workspace(), objects: &objects };
    let moved = Moved { object: Some(ObjectRef::Id(objects[4].id)), footprint: None, pick: None };
    let relations = [
        RelationInput::text(Predicate::Above, "red cube"),
        RelationInput::text(Predicate::Left, "blue ring"),
        RelationInput::text(Predicate::Far, "green cube"),
    ];
    let options = PlacementOptions { top_k: 0, entropy: false, ..PlacementOptions::default() };
    let on = p.ground(&scene, &moved, &relations, &options).expect("ground");
    let off = p
        .ground(
            &scene,
            &moved,
            &relations,
            &PlacementOptions { calibrated: false, ..options.clone() },
        )
        .expect("ground");
    let uncal = plain.ground(&scene, &moved, &relations, &options).expect("ground");
    // Switched off, or with no file, the mixtures are the network's own.
    assert_eq!(off.grounding.mixtures, uncal.grounding.mixtures);
    for (a, b) in on.steps.iter().zip(&off.steps) {
        assert_eq!(a.outputs, b.outputs, "the network's outputs do not change");
    }
    let kappas = |pl: &lingo_runtime::Placement, step: usize| -> Vec<f32> {
        pl.grounding.mixtures[step].components().iter().map(|c| c.kappa()).collect()
    };
    let scaled: Vec<f32> = kappas(&off, 0).iter().map(|k| k * 2.5).collect();
    assert_eq!(kappas(&on, 0), scaled, "above: kappa x 2.5");
    assert_eq!(kappas(&on, 1), kappas(&off, 1), "left: kappa unchanged");
    let sigmas = |pl: &lingo_runtime::Placement, step: usize| -> Vec<f32> {
        pl.grounding.mixtures[step].components().iter().map(|c| c.sigma_d()).collect()
    };
    for (a, b) in sigmas(&on, 1).iter().zip(sigmas(&off, 1)) {
        assert!((a - b * 1.5).abs() <= 1e-6 * b.abs().max(1.0), "left: sigma_d x 1.5: {a} vs {b}");
    }
    assert_eq!(sigmas(&on, 0), sigmas(&off, 0), "above: sigma_d unchanged");
    let mus = |pl: &lingo_runtime::Placement, step: usize| -> Vec<f32> {
        pl.grounding.mixtures[step].components().iter().map(|c| c.mu_d()).collect()
    };
    assert_eq!(mus(&on, 0), mus(&off, 0), "above: mu_d unchanged");
    assert_eq!(kappas(&on, 2), kappas(&off, 2), "far: kappa unchanged");
    for (a, b) in mus(&on, 2).iter().zip(mus(&off, 2)) {
        // The factor applies in model units, before the conversion to metres.
        assert!((a - b * 1.2).abs() <= 1e-6 * b.abs().max(1.0), "far: mu_d x 1.2: {a} vs {b}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_or_foreign_calibration_is_a_load_error_naming_the_file() {
    let dir = temp_dir("broken");
    let (path, bytes) = model_file(&dir);
    let cal_path = calibration_path(&path);
    let sha = calibration::sha256_hex(&bytes);
    let cases = [
        (
            format!(
                r#"{{"format": "lingo-calibration/1", "model_sha256": "{}", "kappa_scale": {{}}}}"#,
                "0".repeat(64)
            ),
            "fitted for the model with sha256",
        ),
        (
            format!(
                r#"{{"format": "lingo-calibration/1", "model_sha256": "{sha}", "kappa_scale": {{"up": 2}}}}"#
            ),
            "unknown predicate 'up'",
        ),
        (
            format!(
                r#"{{"format": "lingo-calibration/1", "model_sha256": "{sha}", "kappa_scale": {{"left": -1}}}}"#
            ),
            "kappa_scale of 'left' is -1",
        ),
        ("not json".to_string(), "not a calibration file"),
    ];
    for (text, want) in cases {
        std::fs::write(&cal_path, &text).expect("write");
        let e = Pipeline::load(&path).expect_err("a bad calibration is refused").to_string();
        assert!(e.contains(&cal_path.display().to_string()) && e.contains(want), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_session_refuses_a_kappa_factor_that_is_not_finite_and_positive() {
    let (p, _) = common::pipeline(&common::network(&["in", "near"], 3));
    let est = p.estimator();
    let scene = common::scene7();
    let enc = HashEncoder::new(common::D_IN).expect("encoder");
    let features: Vec<f32> = LABELS.iter().flat_map(|l| enc.encode(l).expect("encode")).collect();
    let mut s = lingo_runtime::Session::new(est, &scene, &features).expect("session");
    let (r, q) = (enc.encode("red cube").expect("encode"), enc.encode("above").expect("encode"));
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let scale = StepScale { kappa: bad, mu_d: 1.0, sigma_d: 1.0 };
        let e = s
            .step_calibrated(
                lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q },
                None,
                scale,
            )
            .unwrap_err();
        assert!(matches!(e, RuntimeError::BadStepScale { field: "kappa", .. }), "{e}");
    }
    let e = s
        .step_calibrated(
            lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q },
            None,
            StepScale { kappa: 1.0, mu_d: 0.0, sigma_d: 1.0 },
        )
        .unwrap_err();
    assert!(matches!(e, RuntimeError::BadStepScale { field: "mu_d", .. }), "{e}");
    let e = s
        .step_calibrated(
            lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q },
            None,
            StepScale { kappa: 1.0, mu_d: 1.0, sigma_d: f32::NAN },
        )
        .unwrap_err();
    assert!(matches!(e, RuntimeError::BadStepScale { field: "sigma_d", .. }), "{e}");
    assert!(s.steps().is_empty(), "no step was run");
    let one = s
        .step_calibrated(
            lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q },
            None,
            StepScale::ONE,
        )
        .expect("step")
        .clone();
    let mut t = lingo_runtime::Session::new(est, &scene, &features).expect("session");
    let plain = t.step(lingo_runtime::StepEmbeddings { ref_emb: &r, pred_emb: &q }).expect("step");
    assert_eq!(
        (&one.outputs, &one.mixture),
        (&plain.outputs, &plain.mixture),
        "factor 1 is the plain step"
    );
}
