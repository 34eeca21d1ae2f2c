#!/usr/bin/env bash
# A short run of every cargo-fuzz target (fuzz/README.md): each starts from its committed seeds
# and runs for LINGO_FUZZ_SECONDS (default 20) under AddressSanitizer; any crash fails the
# script. The long runs (10 minutes and more) are done by hand and reported in the issues.
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`; .ci/run installs it). The machine has
# stable Rust only: RUSTC_BOOTSTRAP=1 lets cargo-fuzz use the nightly flags it needs.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds=${LINGO_FUZZ_SECONDS:-20}

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz smoke test cannot run: cargo-fuzz is missing (cargo install cargo-fuzz --locked)" >&2
    exit 1
fi
export RUSTC_BOOTSTRAP=1

targets=$(cargo fuzz list)
[ -n "$targets" ] || { echo "no fuzz targets found" >&2; exit 1; }
echo "-- building: $(echo $targets)"
cargo fuzz build -O >/dev/null 2>&1 || cargo fuzz build -O

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
for t in $targets; do
    [ -d "seeds/$t" ] || { echo "fuzz target $t has no seeds/$t folder" >&2; exit 1; }
    mkdir -p "$scratch/$t"
    log=$scratch/$t.log
    # A scratch corpus, so CI never writes into the checkout; crashes land in artifacts/$t.
    if ! cargo fuzz run -O "$t" "$scratch/$t" "seeds/$t" -- -max_total_time="$seconds" -max_len=120000 \
        -print_final_stats=1 >"$log" 2>&1; then
        tail -n 40 "$log" >&2
        echo "fuzz target $t FAILED (the crashing input is under fuzz/artifacts/$t/)" >&2
        exit 1
    fi
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    echo "   $t: $runs executions in ${seconds} s, no crash"
done
