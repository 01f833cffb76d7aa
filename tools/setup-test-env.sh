#!/usr/bin/env bash
# Set up everything slicerig's tests need beyond the Rust toolchain:
#   .venv/        Python venv with bpy, trimesh, numpy, pillow, pytest (tools/requirements-test.txt)
#   tools/node/   gltf-validator, three, @pixiv/three-vrm from npm (tools/node/package.json + package-lock.json)
#
# Idempotent: each part writes a stamp holding the hash of its inputs, and is skipped
# while the stamp still matches, so a warm run takes well under a second.
#
# Environment:
#   SLICERIG_PYTHON   interpreter used to create the venv (default: python3; must be 3.11,
#                     the only CPython that bpy 5.0.1 has wheels for)
#   SLICERIG_FORCE=1  reinstall both parts even if their stamps match
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PY="${SLICERIG_PYTHON:-python3}"
VENV="$ROOT/.venv"
REQ="$ROOT/tools/requirements-test.txt"
NODE_DIR="$ROOT/tools/node"
PY_STAMP="$VENV/.slicerig-test-env.stamp"
NODE_STAMP="$NODE_DIR/node_modules/.slicerig-test-env.stamp"
# Bump when this script's install logic changes, to invalidate old stamps.
SCRIPT_REV=1

log() { printf 'setup-test-env: %s\n' "$*"; }
die() { printf 'setup-test-env: ERROR: %s\n' "$*" >&2; exit 1; }


stamp_ok() { # stamp_file expected_hash
    [[ "${SLICERIG_FORCE:-0}" != 1 && -f "$1" && "$(cat "$1")" == "$2" ]]
}

# ---------------------------------------------------------------- Python
setup_python() {
    command -v "$PY" >/dev/null || die "'$PY' not found (set SLICERIG_PYTHON)"
    local pyver
    pyver="$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
    [[ "$pyver" == 3.11 ]] || die "$PY is Python $pyver; bpy 5.0.1 needs Python 3.11 (set SLICERIG_PYTHON)"

    local want
    want="$(printf 'rev=%s py=%s\n' "$SCRIPT_REV" "$("$PY" -VV)" | cat - "$REQ" | sha256sum | cut -d' ' -f1)"
    if [[ -x "$VENV/bin/python" ]] && stamp_ok "$PY_STAMP" "$want"; then
        log "python venv up to date ($VENV)"
        return
    fi

    # A venv whose interpreter no longer runs (python moved or upgraded) is rebuilt.
    if [[ -d "$VENV" ]] && ! "$VENV/bin/python" -c 'pass' 2>/dev/null; then
        log "removing broken venv $VENV"
        rm -rf "$VENV"
    fi
    if [[ ! -x "$VENV/bin/python" ]]; then
        log "creating venv $VENV"
        "$PY" -m venv "$VENV" || die "python3 -m venv failed"
    fi
    rm -f "$PY_STAMP"
    log "installing Python packages from tools/requirements-test.txt (bpy is ~400 MB on a cold cache)"
    "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input --progress-bar off \
        -r "$REQ" || die "pip install -r tools/requirements-test.txt failed"
    log "checking that bpy imports"
    "$VENV/bin/python" - <<'PYEOF' || die "installed packages do not import (see above)"
import bpy, numpy, trimesh, pytest
print("setup-test-env: bpy", bpy.app.version_string, "numpy", numpy.__version__,
      "trimesh", trimesh.__version__, "pytest", pytest.__version__)
PYEOF
    printf '%s' "$want" > "$PY_STAMP"
}

# ---------------------------------------------------------------- Node
setup_node() {
    command -v node >/dev/null || die "node not found on PATH (needed for gltf-validator)"
    command -v npm >/dev/null || die "npm not found on PATH"
    [[ -f "$NODE_DIR/package.json" ]] || die "missing $NODE_DIR/package.json"

    local inputs=("$NODE_DIR/package.json")
    [[ -f "$NODE_DIR/package-lock.json" ]] && inputs+=("$NODE_DIR/package-lock.json")
    local want
    want="$(printf 'rev=%s node=%s\n' "$SCRIPT_REV" "$(node --version)" | cat - "${inputs[@]}" | sha256sum | cut -d' ' -f1)"
    if [[ -f "$NODE_DIR/node_modules/gltf-validator/package.json" ]] && stamp_ok "$NODE_STAMP" "$want"; then
        log "node tools up to date ($NODE_DIR/node_modules)"
        return
    fi

    log "installing gltf-validator, three and three-vrm into tools/node"
    if [[ -f "$NODE_DIR/package-lock.json" ]]; then
        (cd "$NODE_DIR" && npm ci --no-audit --no-fund --loglevel=error) || die "npm ci in tools/node failed"
    else
        (cd "$NODE_DIR" && npm install --no-audit --no-fund --loglevel=error) || die "npm install in tools/node failed"
        # package-lock.json is new: hash it in, so the next run is warm.
        want="$(printf 'rev=%s node=%s\n' "$SCRIPT_REV" "$(node --version)" \
            | cat - "$NODE_DIR/package.json" "$NODE_DIR/package-lock.json" | sha256sum | cut -d' ' -f1)"
    fi
    (cd "$NODE_DIR" && node -e 'const v = require("gltf-validator"); if (typeof v.validateBytes !== "function") process.exit(1); console.log("setup-test-env: gltf-validator", v.version())') \
        || die "gltf-validator does not load from tools/node"
    (cd "$NODE_DIR" && node --input-type=module -e 'import * as T from "three"; import { VRMLoaderPlugin } from "@pixiv/three-vrm"; console.log("setup-test-env: three", T.REVISION, typeof VRMLoaderPlugin)') \
        || die "three / three-vrm do not load from tools/node"
    printf '%s' "$want" > "$NODE_STAMP"
}

setup_python
setup_node
