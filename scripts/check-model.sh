#!/usr/bin/env bash
# CI check of the shipped estimator (models/lingo-default.onnx): its size limit, its encoder,
# and its scores on a quick subset of every task (the first 20 test episodes of each) against
# the scores recorded in models/lingo-default.quick.json by the model card's command. Fails
# when any task drops more than 3 points under its record.
#
#   scripts/check-model.sh                        # release build
#   LINGO=target/debug/lingo scripts/check-model.sh
set -euo pipefail
cd "$(dirname "$0")/.."

MODEL="${MODEL:-models/lingo-default.onnx}"
RECORD="${RECORD:-models/lingo-default.quick.json}"
if [ -z "${LINGO:-}" ]; then
    cargo build --quiet --release -p lingo-host-tools
    LINGO=target/release/lingo
fi
[ -x "$LINGO" ] || { echo "check-model: no lingo binary at $LINGO" >&2; exit 1; }
[ -f "$MODEL" ] || { echo "check-model: no model at $MODEL" >&2; exit 1; }
[ -f "$RECORD" ] || { echo "check-model: no recorded scores at $RECORD" >&2; exit 1; }
# The calibration the pipeline reads beside the model (docs/guides/runtime.md rule 7); a stale one
# (fitted for another model file) fails the evaluation below with a message naming it.
CALIBRATION="${MODEL%.onnx}.calibration.json"
[ -f "$CALIBRATION" ] || { echo "check-model: no calibration at $CALIBRATION (make it with lingo bench calibrate)" >&2; exit 1; }
# The success probability's model beside it (docs/guides/runtime.md, "Confidence"), checked on
# fresh episodes at the end.
CONFIDENCE="${MODEL%.onnx}.confidence.json"
[ -f "$CONFIDENCE" ] || { echo "check-model: no confidence model at $CONFIDENCE (make it with lingo bench confidence --fit)" >&2; exit 1; }

# The issue's limit: at most 16 MB.
size=$(stat -c %s "$MODEL")
if [ "$size" -gt 16000000 ]; then
    echo "check-model: $MODEL is $size bytes, over the 16 MB limit" >&2
    exit 1
fi
echo "check-model: $MODEL is $size bytes"

"$LINGO" bench eval --task all --grounder lingo --model "$MODEL" --n 20 --quiet \
    --against "$RECORD" --max-drop 3
# The language family (docs/guides/benchmark.md), from the gold parse and from the
# instruction's text: at least 95 on each task, and text at most one episode (5 points of 20)
# under the gold parse (docs/measurements/benchmark.md has the 200-episode figures).
"$LINGO" bench eval --task language --grounder lingo --model "$MODEL" --n 20 --quiet \
    --from-text --require-score 95 --max-text-gap 5
# Any scale (the runtime's rule 5): a shelf, a room and yards score what the table does.
"$LINGO" bench robust --variant scale --grounder lingo --model "$MODEL" --n 3 --quiet --json \
    --task left-seen-colors,behind-unseen-colors,close-seen-colors,far-unseen-colors > "${TMPDIR:-/tmp}/check-model-scale.json"
python3 - "${TMPDIR:-/tmp}/check-model-scale.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
table = next(x["score"] for x in r if x["level"] == 1.0)
low = [x for x in r if x["score"] < 95.0]
if low:
    sys.exit(f"check-model: scale variant below 95: {low}")
print("check-model: scale variant " + ", ".join(f"x{x['level']:g} {x['score']:.1f}" for x in r) + f" (the table: {table:.1f})")
PY
# Detector labels (the lexicon's detector classes, colourless labels): at least 95 on every task.
"$LINGO" bench robust --variant detector --grounder lingo --model "$MODEL" --n 5 --quiet --json \
    > "${TMPDIR:-/tmp}/check-model-detector.json"
python3 - "${TMPDIR:-/tmp}/check-model-detector.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
low = [x for x in r if x["score"] < 95.0]
if low or len(r) != 2:
    sys.exit(f"check-model: detector variant below 95: {low or r}")
print("check-model: detector variant " + ", ".join(f"{x['level']:g} {x['score']:.1f} ({x['episodes']} episodes)" for x in r))
PY
# The success probability: calibrated on fresh test episodes (the first 4 per task, as generated
# and perturbed; docs/measurements/benchmark.md has the 40-episode figures).
"$LINGO" bench confidence --model "$MODEL" --check 4 --max-ece 0.05 --quiet

