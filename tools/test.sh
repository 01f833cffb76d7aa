#!/usr/bin/env bash
# The one command that runs every slicerig test, locally and in CI (.ci/run calls it).
#
#   tools/test.sh [PYTEST_ARGS...]     e.g. tools/test.sh -k env -x
#
# Steps, in order, stopping at the first failure:
#   setup     tools/setup-test-env.sh (.venv with bpy/trimesh/numpy/pytest, gltf-validator)
#   fmt       cargo fmt --all -- --check
#   clippy    cargo clippy --all-targets --release -- -D warnings
#   test      cargo nextest run --release (if cargo-nextest is on PATH) else cargo test --release
#   build     cargo build --release
#   pytest    .venv/bin/python -m pytest -v tests/python [PYTEST_ARGS...] (one line per test)
# Each step prints its wall time; a summary follows at the end.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

STEP_NAMES=()
STEP_TIMES=()

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

summary() {
    local i
    echo "---- timings ----"
    for i in "${!STEP_NAMES[@]}"; do
        printf '  %-8s %7ss\n' "${STEP_NAMES[$i]}" "${STEP_TIMES[$i]}"
    done
}

# step NAME CMD...: run CMD, time it, and stop everything with a clear message on failure.
step() {
    local name="$1"
    shift
    printf '\n==== [%s] %s\n' "$name" "$*"
    local t0 rc=0
    t0="$(now)"
    "$@" || rc=$?
    local dt
    dt="$(elapsed "$t0" "$(now)")"
    STEP_NAMES+=("$name")
    STEP_TIMES+=("$dt")
    if [[ $rc -ne 0 ]]; then
        printf '==== [%s] FAILED (exit %d) after %ss: %s\n' "$name" "$rc" "$dt" "$*" >&2
        summary >&2
        exit "$rc"
    fi
    printf '==== [%s] ok in %ss\n' "$name" "$dt"
}

rust_tests() {
    if command -v cargo-nextest >/dev/null 2>&1; then
        # A crate with no tests yet is not a failure; the summary line still shows the count.
        cargo nextest run --release --no-tests=warn
    else
        cargo test --release
    fi
}

python_tests() {
    local rc=0
    # -v: one line per test as it finishes (name and PASSED/FAILED), not a row of dots.
    "$ROOT/.venv/bin/python" -m pytest -v tests/python "$@" || rc=$?
    if [[ $rc -eq 5 ]]; then
        echo "pytest collected no tests (exit 5); treating as success" >&2
        return 0
    fi
    return "$rc"
}

command -v cargo >/dev/null || { echo "test.sh: cargo not found on PATH" >&2; exit 1; }

T_ALL="$(now)"
step setup bash "$ROOT/tools/setup-test-env.sh"
step fmt cargo fmt --all -- --check
step clippy cargo clippy --all-targets --release -- -D warnings
step test rust_tests
step build cargo build --release
export SLICERIG_BIN="${SLICERIG_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/slicerig}"
step pytest python_tests "$@"

summary
printf '  %-8s %7ss\n' total "$(elapsed "$T_ALL" "$(now)")"
echo "test.sh: all steps passed"
