#!/usr/bin/env bash
# CI smoke test of the benchmark suite: generates a small test split of every task, the
# paper's 20 and the language family's 4 (twice, to check that the same seed gives
# byte-identical files), requires the oracle to score 100 on every task, and evaluates the
# rules baseline. Exits non-zero on any failure.
#
#   scripts/bench-smoke.sh            # 10 episodes per task, release build
#   N=30 PROFILE=dev scripts/bench-smoke.sh
set -euo pipefail
cd "$(dirname "$0")/.."

N="${N:-10}"
PROFILE="${PROFILE:-release}"
# LINGO=path uses an already-built binary (scripts/test.sh passes the one `cargo test
# --workspace` built, whose feature set a `cargo build -p` would not reuse).
if [ -z "${LINGO:-}" ]; then
    cargo build --quiet --profile "$PROFILE" -p lingo-host-tools
    case "$PROFILE" in
      dev) LINGO=target/debug/lingo ;;
      *) LINGO="target/$PROFILE/lingo" ;;
    esac
fi
[ -x "$LINGO" ] || { echo "bench-smoke: no lingo binary at $LINGO" >&2; exit 1; }

DIR="$(mktemp -d)"
trap 'rm -rf "$DIR"' EXIT

for t in all language; do
    "$LINGO" bench generate --task "$t" --split test --n "$N" --out "$DIR/a"
    "$LINGO" bench generate --task "$t" --split test --n "$N" --out "$DIR/b"
done
diff -r "$DIR/a" "$DIR/b" >/dev/null || { echo "bench-smoke: the same seed gave different files" >&2; exit 1; }
# Train and val splits generate too (they feed the estimator's training).
"$LINGO" bench generate --task all --split train --n 3 --out "$DIR/a"
"$LINGO" bench generate --task all --split val --n 3 --out "$DIR/a"
"$LINGO" bench generate --task language --split val --n 3 --out "$DIR/a"

echo "== oracle (must be 100 on every task)"
"$LINGO" bench eval --task all --grounder oracle --data "$DIR/a" --quiet --require-score 100
"$LINGO" bench eval --task language --grounder oracle --data "$DIR/a" --quiet --require-score 100
echo "== rules"
"$LINGO" bench eval --task all --grounder rules --data "$DIR/a" --quiet --plot "$DIR/rules.png"
"$LINGO" bench eval --task language --grounder rules --data "$DIR/a" --quiet
echo "== robustness, scale variant: the oracle's goal scaled back scores 100 at every scale"
"$LINGO" bench robust --variant scale --grounder oracle --n 2 --quiet --json > "$DIR/scale.json"
python3 - "$DIR/scale.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
bad = [x for x in r if x["score"] != 100.0 or x["failures"] != 0]
levels = sorted({x["level"] for x in r})
if bad or levels != [0.25, 1.0, 5.0, 20.0, 50.0]:
    sys.exit(f"bench-smoke: scale variant: {bad or levels}")
print(f"scale variant: oracle 100 at x{', x'.join(f'{l:g}' for l in levels)}")
PY
echo "== robustness, detector variant: the labels change, the oracle's goal still scores 100"
"$LINGO" bench robust --variant detector --grounder oracle --n 2 --quiet --json > "$DIR/detector.json"
python3 - "$DIR/detector.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
bad = [x for x in r if x["score"] != 100.0 or x["failures"] != 0 or x["episodes"] < 20]
if bad or len(r) != 2:
    sys.exit(f"bench-smoke: detector variant: {bad or r}")
print(f"detector variant: oracle 100 on {r[1]['episodes']} episodes")
PY
echo "bench-smoke: ok"
