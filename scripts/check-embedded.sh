#!/usr/bin/env bash
# Builds lingo-core for the embedded targets (Cortex-M4F, Cortex-M0+ with no atomic
# compare-and-swap and no FPU, RISC-V RV32IMC) with no features and with each feature alone, and
# shows with `cargo tree` that no std crate is pulled in for any of them; then the same for the
# C ABI's static library (core/ffi). .ci/run installs the targets (rustup target add).
set -euo pipefail
cd "$(dirname "$0")/.."
for target in thumbv7em-none-eabihf thumbv6m-none-eabi riscv32imc-unknown-none-elf; do
for features in "" serde serial defmt; do
    flags=(--no-default-features)
    [ -n "$features" ] && flags+=(--features "$features")
    echo "-- lingo-core for $target ${flags[*]}"
    cargo build -p lingo-core --target "$target" "${flags[@]}"
    tree=$(cargo tree -p lingo-core --target "$target" -e normal,no-proc-macro "${flags[@]}" --prefix none)
    echo "$tree" | sort -u | sed 's/^/   /'
    # No crate of the target's tree may have its "std" (or "alloc") feature switched on, and
    # none may be a std-only crate. (The target has no std at all, so the build above already
    # fails if one slips in; this makes the reason visible.)
    feats=$(cargo tree -p lingo-core --target "$target" -e normal,no-proc-macro,features "${flags[@]}" --prefix none)
    if echo "$feats" | grep -E 'feature "(std|alloc)"'; then
        echo "error: a std/alloc feature is on in lingo-core's tree for $target" >&2
        exit 1
    fi
    if echo "$tree" | grep -Eq '^(std|libc|getrandom|rand) '; then
        echo "error: a std crate is in lingo-core's tree for $target" >&2
        exit 1
    fi
done
echo "lingo-core's tree for $target has no std crate and no std feature"
done

# aarch64 bare metal (Cortex-A, no std): the target where lingo-core's grid searches run their
# NEON lanes (core/src/lanes.rs) rather than the scalar path, so that path is compiled here too.
echo "-- lingo-core for aarch64-unknown-none (the NEON lanes)"
cargo build -p lingo-core --target aarch64-unknown-none
cargo build -p lingo-core --target aarch64-unknown-none --features serde

# The C ABI (core/ffi, its own workspace): the static library a C build links, for the same
# three targets, release (panic = "abort", the profile a C team uses), with no std in its tree.
for target in thumbv7em-none-eabihf thumbv6m-none-eabi riscv32imc-unknown-none-elf; do
    echo "-- lingo-core-ffi (staticlib) for $target"
    cargo build --release --manifest-path core/ffi/Cargo.toml --target "$target"
    lib=core/ffi/target/$target/release/liblingo_core_ffi.a
    [ -f "$lib" ] || { echo "error: $lib was not built" >&2; exit 1; }
    tree=$(cargo tree --manifest-path core/ffi/Cargo.toml --target "$target" -e normal,no-proc-macro --prefix none)
    feats=$(cargo tree --manifest-path core/ffi/Cargo.toml --target "$target" -e normal,no-proc-macro,features --prefix none)
    if echo "$feats" | grep -E 'feature "(std|alloc)"' || echo "$tree" | grep -Eq '^(std|libc|getrandom|rand) '; then
        echo "error: a std crate or a std/alloc feature is in lingo-core-ffi's tree for $target" >&2
        exit 1
    fi
    echo "   $lib: $(du -k "$lib" | cut -f1) KiB archive; no std crate, no std feature"
done
