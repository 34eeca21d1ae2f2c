#!/usr/bin/env bash
# The argmax comparison of issue 2, in one run: numpy dense vs Rust dense vs Rust fast on the
# same seeded problems (640 x 320, N = 7, M = 1..6), as a table with ratios; then the one goal
# search (goal_search: top-3 + entropy in one call) beside the separate calls on the same
# problems, with ratios and its errors against the dense reference. Installs numpy
# into the project-local .pydeps/bench first. For criterion's statistics of the Rust paths:
# `cargo bench -p lingo-core --bench argmax_fast`.
set -euo pipefail
cd "$(dirname "$0")/.."
dest=.pydeps/bench
if ! PYTHONPATH="$dest" python3 -c 'import numpy' >/dev/null 2>&1; then
    python3 -m pip install --quiet --disable-pip-version-check --target "$dest" numpy==2.4.6
fi
cargo build --quiet --release -p lingo-tests --bin bench-argmax
PYTHONPATH="$dest" target/release/bench-argmax "$@"
