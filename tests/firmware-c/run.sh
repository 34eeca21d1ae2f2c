#!/usr/bin/env bash
# The C firmware check (issue 12): a C image for the Cortex-M4F (QEMU mps2-an386), built with
# Debian's gcc-arm-none-eabi and newlib, links lingo-core's C ABI (core/ffi built for
# thumbv7em-none-eabihf) and answers the firmware vectors of tests/firmware/vectors with
# lingo_serve. Passes only when every reply is bit-identical to the host's
# (tests/firmware/vectors/expected.txt, lingo-core's wire::serve) and to the Rust image's
# (tests/firmware, built from the same lingo-core and run here too), and when lingo_goal, the
# plain-struct entry point, finds the same goal. Prints flash, static RAM, stack high-water and
# instructions per goal of both images side by side.
# Needs: arm-none-eabi-gcc and newlib (gcc-arm-none-eabi, libnewlib-arm-none-eabi),
# qemu-system-arm, binutils-arm-none-eabi, the thumbv7em-none-eabihf target and python3;
# .ci/run installs them.
set -euo pipefail
cd "$(dirname "$0")"
start=$SECONDS
target=thumbv7em-none-eabihf
root=../..
vectors=$root/tests/firmware/vectors
# Absolute, since each cargo build runs in its own crate's folder.
ffi_tdir=$(realpath -m "${LINGO_FFI_TARGET_DIR:-$root/core/ffi/target}")
rust_tdir=$(realpath -m "${LINGO_FW_TARGET_DIR:-$root/tests/firmware/target}")
build=build
qemu_timeout=${LINGO_FW_QEMU_TIMEOUT:-600}

fail() {
    echo "C firmware check FAILED: $*" >&2
    exit 1
}

missing=()
command -v arm-none-eabi-gcc >/dev/null || missing+=("arm-none-eabi-gcc: apt-get install -y --no-install-recommends gcc-arm-none-eabi libnewlib-arm-none-eabi")
if command -v arm-none-eabi-gcc >/dev/null; then
    nano=$(arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -print-file-name=libc_nano.a)
    [ -f "$nano" ] || missing+=("newlib for arm-none-eabi: apt-get install -y --no-install-recommends libnewlib-arm-none-eabi")
fi
command -v qemu-system-arm >/dev/null || missing+=("qemu-system-arm: apt-get install -y --no-install-recommends qemu-system-arm")
command -v arm-none-eabi-size >/dev/null && command -v arm-none-eabi-nm >/dev/null \
    || missing+=("arm-none-eabi-size/nm: apt-get install -y --no-install-recommends binutils-arm-none-eabi")
rustup target list --installed 2>/dev/null | grep -qx "$target" || missing+=("the $target target: rustup target add $target")
command -v python3 >/dev/null || missing+=("python3: apt-get install -y python3")
command -v timeout >/dev/null || missing+=("timeout: apt-get install -y coreutils")
if [ ${#missing[@]} -gt 0 ]; then
    echo "C firmware check cannot run; missing (CI's .ci/run installs these):" >&2
    printf '  %s\n' "${missing[@]}" >&2
    exit 1
fi
nvec=$(grep -c '^VEC ' "$vectors/expected.txt")

echo "-- lingo-core-ffi static library (release, panic = abort, $target)"
(cd "$root/core/ffi" && CARGO_TARGET_DIR="$ffi_tdir" cargo build -q --release --target "$target")
lib=$ffi_tdir/$target/release/liblingo_core_ffi.a

echo "-- C image: arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion), newlib-nano's libc, -O2"
rm -rf "$build"
mkdir -p "$build"
elf=$build/lingo-firmware-c.elf
cpu=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
arm-none-eabi-gcc "${cpu[@]}" -std=c11 -O2 -g -ffunction-sections -fdata-sections -Wall -Wextra -Werror \
    -I "$root/core/ffi/include" -Wa,-I"$vectors" src/main.c src/board.c src/startup.c src/vectors.S \
    -nostartfiles --specs=nano.specs -T link.ld -Wl,--gc-sections -Wl,-z,noexecstack -Wl,-Map="$build/map.txt" \
    "$lib" -o "$elf"

echo "-- Rust image (tests/firmware, the same lingo-core), for its replies and figures"
(cd "$root/tests/firmware" && CARGO_TARGET_DIR="$rust_tdir" cargo build -q --release --target "$target" -p lingo-firmware)
rust_elf=$rust_tdir/$target/release/lingo-firmware

run_qemu() {
    local status=0
    timeout "$qemu_timeout" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0 -kernel "$1" >"$2" 2>&1 || status=$?
    if [ "$status" -ne 0 ] || ! grep -q '^DONE ' "$2"; then
        tail -n 20 "$2" >&2
        [ "$status" -eq 124 ] && fail "QEMU ran past ${qemu_timeout}s on $1 (a hang or a fault loop)"
        fail "$1 exited with status $status (see its last lines above: HARDFAULT/BADVECTORS/ABI-CHECK-FAILED)"
    fi
}
echo "-- QEMU mps2-an386, -cpu cortex-m4, -icount shift=0: both images"
run_qemu "$elf" "$build/c.log"
run_qemu "$rust_elf" "$build/rust.log"

sizes() {
    arm-none-eabi-size -A "$1" | awk '$1 ~ /^\.(vector_table|text|rodata|ARM\.exidx|data|bss|uninit)$/ { print $1, $2 }'
}
sizes "$elf" >"$build/c.sizes"
sizes "$rust_elf" >"$build/rust.sizes"
bench_bss=$((16#$(arm-none-eabi-nm -S "$elf" | awk '$4 == "bench_query" { print $2 }')))
panics=$(arm-none-eabi-nm -C "$elf" | grep -c 'core::panicking::' || true)

python3 - "$vectors/expected.txt" "$build" "$nvec" "${bench_bss:-0}" "$panics" <<'PY' \
    || fail "a C reply is not bit-identical to the host's and the Rust image's, or a check failed (listed above)"
"""Compares the C image's replies with the host's and the Rust image's, and prints the figures."""
import struct
import sys

expected_path, build, nvec, bench_bss, panics = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])

def lines(path):
    with open(path) as f:
        return [l.split() for l in f]

def vecs(log):
    return {int(w[1]): (int(w[2]), int(w[3]), w[4]) for w in log if w and w[0] == "VEC"}

def one(log, key):
    return next(w for w in log if w and w[0] == key)

host = {int(w[1]): w[2] for w in lines(expected_path) if w and w[0] == "VEC"}
c_log, rust_log = lines(f"{build}/c.log"), lines(f"{build}/rust.log")
c, rust = vecs(c_log), vecs(rust_log)
bad = 0
for i in range(nvec):
    got = c.get(i, (0, 0, "missing"))[2]
    for who, want in (("host", host.get(i)), ("Rust image", rust.get(i, (0, 0, None))[2])):
        if got != want:
            print(f"vector {i}: the C image's reply differs from the {who}'s\n  {who}: {want}\n  C:    {got}")
            bad += 1
if len(host) != nvec or len(c) != nvec:
    print(f"{len(host)} expected replies, {len(c)} C replies, {nvec} vectors")
    bad += 1

# The calibration: a loop of known length within two ticks (80 instructions), as tests/firmware.
for log, who in ((c_log, "C"), (rust_log, "Rust")):
    want, got = map(int, one(log, "CAL")[1:3])
    if abs(got - want) > 80:
        print(f"{who} image: instruction counting is off: {want} instructions measured {got}")
        bad += 1

# lingo_goal on vector 0 must find vector 0's goal: cell, point and log-density bits.
goal = one(c_log, "GOAL")
reply = bytes.fromhex(host[0])
def varint(b, i):
    v = s = 0
    while True:
        v |= (b[i] & 0x7F) << s
        s += 7
        i += 1
        if not b[i - 1] & 0x80:
            return v, i
_, i = varint(reply, 1)
if reply[i] != 0:
    print("vector 0 has no answer; the benchmark needs one")
    bad += 1
else:
    ix, i = varint(reply, i + 1)
    iy, i = varint(reply, i)
    x, y, ld = struct.unpack_from("<III", reply, i)
    want = ["0", str(ix), str(iy), f"{x:08x}", f"{y:08x}", f"{ld:08x}"]
    if goal[3:9] != want:
        print(f"lingo_goal on vector 0: status, cell and bits {goal[3:9]}, the wire's {want}")
        bad += 1
if bad:
    sys.exit(1)

def size_map(path):
    with open(path) as f:
        return {k: int(v) for k, v in (l.split() for l in f)}
cs, rs = size_map(f"{build}/c.sizes"), size_map(f"{build}/rust.sizes")
flash = lambda s: sum(s.get(k, 0) for k in (".vector_table", ".text", ".rodata", ".ARM.exidx", ".data"))
ram = lambda s: sum(s.get(k, 0) for k in (".data", ".bss", ".uninit"))
c_stack, rust_stack = one(c_log, "STACK"), one(rust_log, "STACK")
c_main, rust_main = int(c_stack[3]), int(rust_stack[3])
c_serve = max(v[1] for v in c.values())
r_serve = max(v[1] for v in rust.values())
rows = [
    ("flash: vectors + .text + .rodata (+ .ARM.exidx) + .data", f"{flash(cs)} B", f"{flash(rs)} B"),
    ("  of which .text / .rodata", f"{cs['.text']} / {cs['.rodata']} B", f"{rs['.text']} / {rs['.rodata']} B"),
    ("static RAM: .data + .bss (+ .uninit)", f"{ram(cs)} B", f"{ram(rs)} B"),
    ("  of it the decoded benchmark query (test data)", f"{bench_bss} B", "-"),
    ("stack high-water over the vectors, from RAM top", f"{c_serve} B", f"{r_serve} B"),
    ("  less main's own frame", f"{c_serve - c_main} B", f"{r_serve - rust_main} B"),
    ("instructions, vector 0 (160x80, 3x7, one goal)", f"{c[0][0]}", f"{rust[0][0]}"),
    ("instructions, all vectors", f"{sum(v[0] for v in c.values())}", f"{sum(v[0] for v in rust.values())}"),
    ("instructions, lingo_goal (structs) on vector 0", f"{goal[1]}", "-"),
    ("  its stack high-water, from RAM top", f"{goal[2]} B", "-"),
]
print(f"   all {nvec} replies bit-identical to the host's and the Rust image's; lingo_goal finds vector 0's goal")
print("-- figures (Cortex-M4F, QEMU mps2-an386; instructions = SysTick ticks x 40 under -icount shift=0)")
print(f"  {'':52} {'C image':>16} {'Rust image':>16}")
for name, a, b in rows:
    print(f"  {name:52} {a:>16} {b:>16}")
print(f"  per vector (lingo_serve / wire::serve): index, instructions C / Rust")
for i in range(nvec):
    print(f"    {i:3} {c[i][0]:>12} {rust[i][0]:>12}")
print(f"  core::panicking symbols linked into the C image: {panics} (lingo-core's bounds checks; the handler traps to HardFault)")
PY
echo "C firmware check passed: $nvec vectors bit-identical under QEMU ($((SECONDS - start)) s)"
