#!/usr/bin/env bash
# The serial firmware check (issue 38): builds the serving image (tests/firmware's
# lingo-firmware-serial: goal requests in the serial link's frames over USART1, no heap), runs
# it under QEMU (netduinoplus2, an STM32F405 Cortex-M4F) with its UART on a socket, and drives
# it with lingo-runtime's serial driver through a fault proxy (lingo-serial-check, this
# folder). Passes only when: every committed vector (tests/firmware/vectors) and 1,000
# generated requests get replies bit-identical to the host's wire::serve; every fault case
# (corrupted, dropped, cut, glued and 64 KB frames both ways, the host restarted mid-frame and
# before the reply, the device reset mid-reply, every sending lost) ends with the local reply
# or the driver's clear error, never a wrong goal, the next request served and the device's
# counters right; 10,000 frames in a row come back with 0 lost and 0 wrong; and the serving
# stack stays within 16 KB. Also checks the framing written a second time from the contract
# (frames.py) against the pinned frame of docs/contracts/wire-format.md.
# Needs: qemu-system-arm, the thumbv7em-none-eabihf target and python3; .ci/run installs them.
set -euo pipefail
cd "$(dirname "$0")"
start=$SECONDS
target=thumbv7em-none-eabihf
fw_tdir=$(realpath -m "${LINGO_FW_TARGET_DIR:-../firmware/target}")
tdir=${CARGO_TARGET_DIR:-target}
elf=$fw_tdir/$target/serial/lingo-firmware-serial
generated=${LINGO_SERIAL_GENERATED:-1000}
frames=${LINGO_SERIAL_FRAMES:-10000}
check_timeout=${LINGO_SERIAL_TIMEOUT:-900}

fail() {
    echo "serial firmware check FAILED: $*" >&2
    exit 1
}

missing=()
command -v qemu-system-arm >/dev/null || missing+=("qemu-system-arm: apt-get install -y --no-install-recommends qemu-system-arm")
rustup target list --installed 2>/dev/null | grep -qx "$target" || missing+=("the $target target: rustup target add $target")
command -v python3 >/dev/null || missing+=("python3: apt-get install -y python3")
command -v timeout >/dev/null || missing+=("timeout: apt-get install -y coreutils")
if [ ${#missing[@]} -gt 0 ]; then
    echo "serial firmware check cannot run; missing (CI's .ci/run installs these):" >&2
    printf '  %s\n' "${missing[@]}" >&2
    exit 1
fi

echo "-- the check's own gates: formatting, lints, unit tests"
cargo fmt --check
cargo clippy -q --release --all-targets -- -D warnings
cargo test -q --release

echo "-- the framing written a second time (frames.py) against the contract's pinned frame"
pinned=$(awk '/^pinned-request-frame:/ { print $2 }' ../../docs/contracts/wire-format.md)
[ -n "$pinned" ] || fail "docs/contracts/wire-format.md has no pinned-request-frame line"
[ "$(python3 frames.py --self-test)" = "$pinned" ] \
    || fail "frames.py frames the worked example differently from the contract's pinned frame"
echo "   the worked example's frame: $pinned"

echo "-- serving image build (profile serial: release for size, $target) and the check"
(cd ../firmware && CARGO_TARGET_DIR="$fw_tdir" cargo build -q --profile serial --target "$target" -p lingo-firmware --bin lingo-firmware-serial)
cargo build -q --release

echo "-- QEMU netduinoplus2, USART1 on a socket, through the fault proxy"
status=0
timeout "$check_timeout" "$tdir/release/lingo-serial-check" "$elf" ../firmware/vectors \
    --generated "$generated" --frames "$frames" || status=$?
[ "$status" -eq 124 ] && fail "the check ran past ${check_timeout}s"
[ "$status" -eq 0 ] || fail "a check above failed (status $status)"
echo "serial firmware check passed ($((SECONDS - start)) s)"
