"""onnxruntime side of the minilm parity test (host-tools/tests/encoders.rs).

Usage: python3 ort_parity.py MODEL.onnx CASES.json
CASES.json: {"ids": [[int, ...], ...], "tract": [[float x 384], ...]} where each "tract" row is
lingo's mean-pooled output for the same ids. For every case this runs onnxruntime on the same
file and ids, mean-pools the token output over the sequence, and also reads the model's own
pooled output; it prints one line "max_abs_diff <pooled> <model_pooled> cases <n>" and exits 1
when either difference exceeds 1e-4.
"""
import json
import sys

import numpy as np
import onnxruntime as ort

TOLERANCE = 1e-4


def main() -> int:
    model, cases_path = sys.argv[1], sys.argv[2]
    with open(cases_path) as f:
        cases = json.load(f)
    session = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
    names = [o.name for o in session.get_outputs()]
    token_out = names.index("onnx::Shape_422")
    pooled_out = names.index("461")
    worst_pooled = 0.0
    worst_model = 0.0
    for ids, tract in zip(cases["ids"], cases["tract"], strict=True):
        x = np.array([ids], dtype=np.int64)
        outs = session.run(None, {"input_ids": x, "attention_mask": np.ones_like(x)})
        pooled = outs[token_out][0].mean(axis=0)
        tract = np.array(tract, dtype=np.float32)
        worst_pooled = max(worst_pooled, float(np.abs(pooled - tract).max()))
        worst_model = max(worst_model, float(np.abs(outs[pooled_out][0] - tract).max()))
    print(f"max_abs_diff {worst_pooled:.3e} {worst_model:.3e} cases {len(cases['ids'])}")
    return 0 if max(worst_pooled, worst_model) <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
