#!/usr/bin/env bash
# The generated C header of the IPC layouts (runtime/clients/c/lingo_ipc.h) compiles cleanly
# with gcc and its _Static_asserts on every size, alignment and offset hold (C11 and C17).
# The header itself is checked against the Rust types by `cargo test -p lingo-runtime --test it layout`.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v gcc >/dev/null || { echo "check-c-header: gcc is missing (apt-get install gcc)" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for std in c11 c17; do
    gcc -std="$std" -Wall -Wextra -Werror -pedantic -c runtime/clients/c/check.c -o "$out/check-$std.o"
done
echo "check-c-header: runtime/clients/c/lingo_ipc.h compiles with -Wall -Wextra -Werror -pedantic (c11, c17)"
