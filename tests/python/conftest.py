"""Shared fixtures for slicerig's Python tests (run by tools/test.sh with .venv's pytest).

Fixtures:
    project_root  the repository root (a pathlib.Path)
    slicerig_bin  path to the release binary (target/release/slicerig, or $SLICERIG_BIN)
    shared_dir    ../shared beside the project (or $SLICERIG_SHARED); skips when absent
    validator     validator(*files) -> list of dicts, one per file, in order:
                  {"file", "errors", "warnings", "infos", "messages"}
    tmp_out       a fresh, empty output folder for one test
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[2]
# $SLICERIG_SHARED overrides where the shared case data and evaluator are looked for.
SHARED_DIR = Path(os.environ.get("SLICERIG_SHARED", PROJECT_ROOT.parent / "shared")).resolve()
NODE_DIR = PROJECT_ROOT / "tools" / "node"
OWN_VALIDATOR = PROJECT_ROOT / "tools" / "validate_gltf.js"

# Keep bpy's user folder (preferences, extensions, caches) out of ~/.config: bpy reads this
# when it is first imported, which happens after conftest is loaded.
os.environ.setdefault("BLENDER_USER_RESOURCES", str(PROJECT_ROOT / "target" / "blender-user"))


def _validator_script() -> Path:
    """The shared evaluator's validator when ../shared has it, else tools/validate_gltf.js."""
    shared = SHARED_DIR / "eval" / "validate_gltf.js"
    return shared if shared.is_file() else OWN_VALIDATOR


def run_validator(*files: os.PathLike | str, timeout: float = 300) -> list[dict]:
    """Validate glTF/GLB files; returns one report dict per file.

    Each dict has integer "errors", "warnings", "infos" and a list of "messages"
    (errors and warnings only). Raises RuntimeError when the validator itself fails
    (cannot start, crashes, or prints something that is not one JSON line per file).
    """
    if not files:
        raise ValueError("run_validator needs at least one file")
    node = shutil.which("node")
    if node is None:
        raise RuntimeError("node is not on PATH; run tools/setup-test-env.sh")
    if not (NODE_DIR / "node_modules" / "gltf-validator").is_dir():
        raise RuntimeError("gltf-validator is not installed in tools/node; run tools/setup-test-env.sh")
    paths = [str(Path(f).resolve()) for f in files]
    script = _validator_script()
    proc = subprocess.run(
        [node, str(script), *paths],
        cwd=NODE_DIR,  # the shared script resolves gltf-validator from the current folder
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    # Exit 1 only means "some file has errors or warnings": the reports tell which.
    if proc.returncode not in (0, 1):
        raise RuntimeError(
            f"{script.name} exited {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
        )
    reports = []
    for line in proc.stdout.splitlines():
        line = line.strip()
        if line.startswith("{"):
            reports.append(json.loads(line))
    if len(reports) != len(paths):
        raise RuntimeError(
            f"{script.name} printed {len(reports)} reports for {len(paths)} files\n"
            f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}"
        )
    return reports


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT_ROOT


@pytest.fixture(scope="session")
def slicerig_bin() -> Path:
    """The release binary; tools/test.sh builds it before pytest runs."""
    env = os.environ.get("SLICERIG_BIN")
    if env:
        path = Path(env)
    else:
        target = Path(os.environ.get("CARGO_TARGET_DIR", PROJECT_ROOT / "target"))
        if not target.is_absolute():
            target = PROJECT_ROOT / target
        path = target / "release" / "slicerig"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: run `cargo build --release` first (tools/test.sh does)")
    return path


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED_DIR.is_dir():
        pytest.skip(f"{SHARED_DIR} is absent")
    return SHARED_DIR


@pytest.fixture(scope="session")
def validator():
    """A function: validator(*files) -> [{"file", "errors", "warnings", "infos", "messages"}, ...]."""
    return run_validator


@pytest.fixture
def tmp_out(tmp_path: Path) -> Path:
    out = tmp_path / "out"
    out.mkdir()
    return out
