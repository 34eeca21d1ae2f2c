#!/usr/bin/env bash
# The embedded proof: builds the firmware (lingo-core on a Cortex-M4F), runs it under QEMU
# (mps2-an386) on the committed goal requests, and passes only when every reply equals the
# host's bit for bit. Also checks that the committed vectors are current, that the argmax's
# per-cell path has no soft-float double routine, and prints flash, RAM, stack and
# instruction figures; then builds the goal-only image (--features goal-only: wire::serve_goal,
# decode, argmax, encode), checks its replies to the goal-only vectors against the host's the
# same way and prints its flash and stack; then builds the serving image (lingo-firmware-serial,
# --profile serial), sends it the vectors over its UART under QEMU netduinoplus2
# (../firmware-serial/frames.py) and prints its flash and stack; checks the mass pass's accuracy
# contract on every vector (lingo-firmware-host --contract); and prints the budgets of issue 38
# item 5, failing when one is missed. Needs: qemu-system-arm, the thumbv7em-none-eabihf target,
# arm-none-eabi-size/objdump (binutils-arm-none-eabi) and python3; .ci/run installs them.
set -euo pipefail
cd "$(dirname "$0")"
start=$SECONDS
target=thumbv7em-none-eabihf
tdir=${CARGO_TARGET_DIR:-target}
elf=$tdir/$target/release/lingo-firmware
qemu_timeout=${LINGO_FW_QEMU_TIMEOUT:-600}

fail() {
    echo "firmware check FAILED: $*" >&2
    exit 1
}

missing=()
command -v qemu-system-arm >/dev/null || missing+=("qemu-system-arm: apt-get install -y --no-install-recommends qemu-system-arm")
rustup target list --installed 2>/dev/null | grep -qx "$target" || missing+=("the $target target: rustup target add $target")
command -v arm-none-eabi-size >/dev/null && command -v arm-none-eabi-objdump >/dev/null \
    || missing+=("arm-none-eabi-size/objdump: apt-get install -y --no-install-recommends binutils-arm-none-eabi")
command -v python3 >/dev/null || missing+=("python3: apt-get install -y python3")
command -v timeout >/dev/null || missing+=("timeout: apt-get install -y coreutils")
if [ ${#missing[@]} -gt 0 ]; then
    echo "firmware check cannot run; missing (CI's .ci/run installs these):" >&2
    printf '  %s\n' "${missing[@]}" >&2
    exit 1
fi

echo "-- host vector generator: unit tests, then regenerate and compare with vectors/"
cargo test -q -p lingo-firmware-host
cargo build -q --release -p lingo-firmware-host
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$tdir/release/lingo-firmware-host" "$scratch/vectors"
for f in requests.bin expected.txt; do
    cmp -s "$scratch/vectors/$f" "vectors/$f" || fail "vectors/$f is stale: regenerate it with
    (cd tests/firmware && cargo run --release -p lingo-firmware-host -- vectors) and commit it"
done
nvec=$(grep -c '^VEC ' vectors/expected.txt)
echo "   $nvec vectors, current"

echo "-- firmware build (release, $target)"
cargo build -q --release --target "$target" -p lingo-firmware

echo "-- QEMU mps2-an386, -cpu cortex-m4, -icount shift=0"
log=$scratch/qemu.log
status=0
timeout "$qemu_timeout" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" >"$log" 2>&1 || status=$?
if [ "$status" -ne 0 ] || ! grep -q '^DONE ' "$log"; then
    tail -n 20 "$log" >&2
    [ "$status" -eq 124 ] && fail "QEMU ran past ${qemu_timeout}s (a hang or a fault loop)"
    fail "the firmware exited with status $status (see its last lines above: PANIC/HARDFAULT/BADVECTORS)"
fi

# Every vector's reply must equal the host's, and every vector must have been answered.
if ! awk -v n="$nvec" '
    NR == FNR { if ($1 == "VEC") { got[$2] = $5 } next }
    $1 == "VEC" {
        name = $0; sub(/.*# /, "", name)
        if (!($2 in got)) { printf "vector %s (%s): no reply from the firmware\n", $2, name; bad++ }
        else if (got[$2] != $3) { printf "vector %s (%s): reply differs\n  host:     %s\n  firmware: %s\n", $2, name, $3, got[$2]; bad++ }
        seen++
    }
    END { if (seen != n) { print "expected.txt has " seen " vectors, not " n; bad++ } exit bad > 0 }
' "$log" vectors/expected.txt >&2; then
    fail "a firmware reply is not bit-identical to the host's (listed above)"
fi
echo "   all $nvec replies bit-identical to the host's"

# The instruction-count method must hold on this QEMU: the calibration loop's count must come
# out within two ticks (80 instructions: the tick resolution and the reads' own instructions).
read -r cal_want cal_got < <(awk '$1 == "CAL" { print $2, $3 }' "$log")
cal_err=$((cal_got - cal_want))
[ "${cal_err#-}" -le 80 ] || fail "instruction counting is off: a loop of $cal_want instructions measured $cal_got (SysTick x 40 under -icount shift=0)"

echo "-- disassembly: soft-float double routines on the per-cell path"
arm-none-eabi-objdump -d -C --no-show-raw-insn "$elf" >"$scratch/fw.dis"
python3 hotpath.py --self-test
python3 hotpath.py "$scratch/fw.dis" \
    'lingo_firmware::bench::argmax|lingo_firmware::bench::argmax_dense' lingo_firmware::bench::argmax_dense \
    --info lingo_firmware::bench::top_k lingo_firmware::bench::entropy \
    || fail "the argmax's per-cell path calls a soft-float double routine (listed above)"

echo "-- figures (Cortex-M4F, QEMU mps2-an386)"
sec_of() { arm-none-eabi-size -A "$1" | awk -v s="$2" '$1 == s { print $2; found = 1 } END { if (!found) print 0 }'; }
sec() { sec_of "$elf" "$1"; }
vt=$(sec .vector_table); text=$(sec .text); ro=$(sec .rodata); data=$(sec .data); bss=$(sec .bss); un=$(sec .uninit)
read -r deepest region main_depth < <(awk '$1 == "STACK" { print $2, $3, $4 }' "$log")
bench() { awk -v n="$1" '$1 == "BENCH" && $2 == n { print $3, $4, $5, $6 }' "$log"; }
read -r a_n a_s a_ix a_iy < <(bench argmax)
read -r d_n d_s d_ix d_iy < <(bench argmax_dense)
read -r k_n k_s _ _ < <(bench top_k3)
read -r e_n e_s _ _ < <(bench entropy)
read -r sg_n sg_s sg_ix sg_iy < <(bench search_goal)
read -r st_n st_s st_ix st_iy < <(bench search_top3_entropy)
[ "$sg_ix $sg_iy" = "$d_ix $d_iy" ] && [ "$st_ix $st_iy" = "$d_ix $d_iy" ] \
    || fail "goal_search and argmax_dense disagree on the benchmark"
# The stack of serving alone: the deepest VEC line (the benchmarks' harness adds its own frames).
serve_stack=$(awk '$1 == "VEC" && $4 > m { m = $4 } END { print m + 0 }' "$log")
[ "$a_ix $a_iy" = "$d_ix $d_iy" ] || fail "argmax and argmax_dense disagree on the benchmark: ($a_ix, $a_iy) vs ($d_ix, $d_iy)"
cells=$((160 * 80))
printf '  %-44s %12s\n' "flash: vector table + .text + .rodata + .data" "$((vt + text + ro + data)) B"
printf '  %-44s %12s\n' "  of which .text / .rodata" "$text / $ro B"
printf '  %-44s %12s\n' "static RAM: .data + .bss + .uninit" "$((data + bss + un)) B"
printf '  %-44s %12s\n' "stack high-water, serving (deepest VEC)" "$serve_stack B"
printf '  %-44s %12s\n' "stack high-water (deepest of all runs)" "$deepest B"
printf '  %-44s %12s\n' "  of it, main's own frame" "$main_depth B"
echo "  one goal, 160 x 80 grid, 3 steps x 7 components (instructions = SysTick ticks x 40):"
printf '  %-44s %12s %8s\n' "  call" "instructions" "per cell"
printf '  %-44s %12s %8s\n' "  goal_search, goal only" "$sg_n" "$((sg_n / cells))"
printf '  %-44s %12s %8s\n' "  goal_search, top-3 + entropy (one call)" "$st_n" "$((st_n / cells))"
printf '  %-44s %12s %8s\n' "  argmax (fast exact)" "$a_n" "$((a_n / cells))"
printf '  %-44s %12s %8s\n' "  argmax_dense" "$d_n" "$((d_n / cells))"
printf '  %-44s %12s %8s\n' "  top_k, k = 3 (for comparison)" "$k_n" "$((k_n / cells))"
printf '  %-44s %12s %8s\n' "  entropy (for comparison)" "$e_n" "$((e_n / cells))"
flash=$((vt + text + ro + data))

echo "-- goal-only image (--features goal-only: decode, argmax, encode)"
cargo build -q --release --target "$target" -p lingo-firmware --features goal-only
glog=$scratch/qemu-goal-only.log
status=0
timeout "$qemu_timeout" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" >"$glog" 2>&1 || status=$?
if [ "$status" -ne 0 ] || ! grep -q '^DONE ' "$glog"; then
    tail -n 20 "$glog" >&2
    fail "the goal-only image exited with status $status"
fi
# Every vector it answers (those asking for the goal alone, and those that fail to decode)
# must equal the host's reply; it must answer at least the benchmark and the broken ones.
if ! awk '
    NR == FNR { if ($1 == "VEC") { got[$2] = $5; n++ } next }
    $1 == "VEC" && ($2 in got) && got[$2] != $3 { printf "goal-only vector %s differs\n", $2; bad++ }
    END { if (n < 5) { print "goal-only image answered only " n " vectors"; bad++ } exit bad > 0 }
' "$glog" vectors/expected.txt >&2; then
    fail "a goal-only reply is not bit-identical to the host's"
fi
g_answered=$(grep -c '^VEC ' "$glog")
g_stack=$(awk '$1 == "VEC" && $4 > m { m = $4 } END { print m + 0 }' "$glog")
g_flash=$(( $(sec .vector_table) + $(sec .text) + $(sec .rodata) + $(sec .data) ))
printf '  %-44s %12s\n' "flash (of which the vectors: $(stat -c %s vectors/requests.bin) B)" "$g_flash B"
printf '  %-44s %12s\n' "stack high-water, serving" "$g_stack B"
printf '  %-44s %12s\n' "vectors answered, bit-identical" "$g_answered"
# Rebuild the full image so that the ELF left behind is the one checked first.
cargo build -q --release --target "$target" -p lingo-firmware

echo "-- serving image (tests/firmware-serial's, --profile serial): the vectors over its UART"
cargo build -q --profile serial --target "$target" -p lingo-firmware --bin lingo-firmware-serial
selt=$tdir/$target/serial/lingo-firmware-serial
s_flash=$(( $(sec_of "$selt" .vector_table) + $(sec_of "$selt" .text) + $(sec_of "$selt" .rodata) + $(sec_of "$selt" .data) ))
s_ram=$(( $(sec_of "$selt" .data) + $(sec_of "$selt" .bss) + $(sec_of "$selt" .uninit) ))
slog=$scratch/qemu-serial.log
sock=$scratch/uart.sock
timeout "$qemu_timeout" qemu-system-arm -cpu cortex-m4 -machine netduinoplus2 -display none \
    -chardev "socket,id=uart,path=$sock,server=on,wait=off" -serial chardev:uart -monitor none \
    -semihosting-config enable=on,target=native -kernel "$selt" >"$slog" 2>&1 &
qemu_pid=$!
status=0
timeout 120 python3 ../firmware-serial/frames.py --drive "$sock" vectors >"$scratch/drive.out" 2>&1 || status=$?
kill "$qemu_pid" 2>/dev/null || true
wait "$qemu_pid" 2>/dev/null || true
if [ "$status" -ne 0 ]; then
    cat "$scratch/drive.out" >&2
    tail -n 5 "$slog" >&2
    fail "the serving image's replies over its UART are not expected.txt's (status $status)"
fi
s_stack=$(awk '$1 == "REPORT" { v = $7 } END { print v + 0 }' "$slog")
printf '  %-44s %12s\n' "flash: vector table + .text + .rodata + .data" "$s_flash B"
printf '  %-44s %12s\n' "static RAM: .data + .bss + .uninit" "$s_ram B"
printf '  %-44s %12s\n' "stack high-water, serving the vectors" "$s_stack B"
printf '  %-44s %12s\n' "vectors answered over the UART, bit-identical" "$(awk '{ print $2 }' "$scratch/drive.out")"

echo "-- the mass pass's accuracy contract on every vector (against the dense reference)"
read -r _ c_n c_share c_entropy < <("$tdir/release/lingo-firmware-host" --contract vectors || true)
contract_ok=$(python3 -c "print('ok' if $c_share <= 1e-3 and $c_entropy <= 1e-2 else 'OVER')")
printf '  %-44s %12s\n' "vectors with alternatives or the entropy" "$c_n"
printf '  %-44s %12s %12s %5s\n' "largest mass-share error" "$c_share" 1e-3 "$contract_ok"
printf '  %-44s %12s %12s %5s\n' "largest entropy error (nats)" "$c_entropy" 1e-2 "$contract_ok"

echo "-- budgets (issue 38 item 5; a miss fails the check, but for the one marked open)"
missed=()
budget() {
    local v=ok
    if [ "$2" -gt "$3" ]; then v=OVER; missed+=("$1: $2 > $3"); fi
    printf '  %-44s %12s %12s %5s\n' "$1" "$2" "$3" "$v"
}
printf '  %-44s %12s %12s %5s\n' "figure" "measured" "budget" ""
budget "serving image flash (B)" "$s_flash" 32768
budget "serving image stack high-water (B)" "$s_stack" 16384
budget "goal search, goal only (instructions)" "$sg_n" 1000000
# Not met yet (docs/measurements/firmware.md, "Why top-3 + entropy stays above 8 M"): printed against the
# budget, and gated at today's figure so that it cannot grow while the work goes on.
tracked() {
    local v="OVER, open"
    if [ "$2" -le "$3" ]; then v=ok; fi
    if [ "$2" -gt "$4" ]; then v=WORSE; missed+=("$1: $2 > $4, worse than the recorded figure"); fi
    printf '  %-44s %12s %12s %5s\n' "$1" "$2" "$3" "$v"
}
tracked "goal search, top-3 + entropy (instructions)" "$st_n" 8000000 30000000
[ "$contract_ok" = ok ] || missed+=("the accuracy contract: shares $c_share, entropy $c_entropy")
echo "  (thumbv6m-none-eabi and riscv32imc-unknown-none-elf builds: scripts/check-embedded.sh)"
if [ ${#missed[@]} -gt 0 ]; then
    printf '  missed: %s\n' "${missed[@]}" >&2
    fail "${#missed[@]} budget(s) of issue 38 item 5 missed (listed above)"
fi
echo "firmware check passed: $nvec vectors bit-identical under QEMU ($((SECONDS - start)) s)"
