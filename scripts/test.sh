#!/usr/bin/env bash
# The whole test suite: the README's second command, and what CI runs after installing.
set -euo pipefail
cd "$(dirname "$0")/.."

# Each stage prints the seconds since the suite started, so a slow stage shows in the CI log.
stage() { echo "== [$(printf "%5d" "$SECONDS") s] $*"; }

stage "formatting (rustfmt.toml) and lints, every crate (the three outside the workspace too)"
cargo fmt --all --check
(cd core/ffi && cargo fmt --check)
(cd tests/firmware && cargo fmt --all --check)
(cd tests/firmware-serial && cargo fmt --check)
(cd fuzz && cargo fmt --check)
cargo clippy --workspace --all-targets -- -D warnings
(cd core/ffi && cargo clippy --all-targets -- -D warnings)

stage "lingo-core for the embedded target, no features and each feature alone"
bash scripts/check-embedded.sh

stage "lingo-core with every feature (the wire format needs serde)"
cargo test -p lingo-core --all-features

stage "lingo-runtime's IPC types build without tract (what a perception or planner process links)"
bash scripts/check-ipc-client.sh

stage "the generated C header of the IPC layouts compiles, and its asserts hold"
bash scripts/check-c-header.sh

stage "lingo-core's C ABI: the header current, the host C test (replies bit-identical, every bad input)"
bash scripts/check-ffi.sh
bash scripts/check-python-client.sh

stage "workspace tests"
cargo test --workspace --all-targets
cargo test --workspace --doc

stage "the zenoh bridge between two hosts (network namespaces, mutual TLS): goals bit-identical, faults, bad peers, 10k soak"
bash scripts/check-bridge.sh

stage "lingo-ros2 against real ROS 2 (rclpy on Fast DDS, cyclonedds; loopback-only namespace): goals bit-identical to lingo ground, CDR pinned, faults, 1,000 requests"
LINGO=target/debug/lingo bash scripts/check-ros2.sh

stage "benchmark suite smoke test: every task generated, oracle must score 100, rules evaluated"
# The binary the workspace tests above already built (same features, so nothing recompiles).
LINGO=target/debug/lingo bash scripts/bench-smoke.sh

stage "the llm parser against a real model server (llama-cpp-python 0.3.38 + SmolLM2-135M on 127.0.0.1)"
LINGO=target/debug/lingo bash scripts/check-llm-server.sh

stage "the static-v2 word table rebuilds byte for byte from WordNet"
LINGO=target/debug/lingo bash scripts/check-words.sh

stage "the shipped model: size, and quick-subset scores within 3 points of its card"
LINGO=target/debug/lingo bash scripts/check-model.sh

stage "the serial firmware under QEMU against lingo-runtime's driver (fault cases, 10,000 frames)"
bash tests/firmware-serial/run.sh

stage "firmware under QEMU (lingo-core on a Cortex-M4F, replies bit-identical to the host; issue 38's budgets)"
bash tests/firmware/run.sh

stage "the C firmware under QEMU (lingo-core-ffi from C, replies bit-identical to the host's and the Rust image's)"
bash tests/firmware-c/run.sh

stage "every fuzz target briefly from its seeds (wire, C ABI, scene files, IPC payloads)"
bash scripts/fuzz-smoke.sh

stage "all passed"
