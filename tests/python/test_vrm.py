"""The VRM 1.0 output (issue #14, item 3): `slicerig rig SCAN -o OUT.vrm` writes a binary glTF
with the VRMC_vrm extension that three-vrm (as a three.js application loads avatars) reads
as a VRM 1.0 humanoid with every bone of the rig, with the placeholder meta, and that the
Khronos validator finds nothing wrong with (it only says it cannot check VRMC_vrm)."""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

# What a VRM application needs to drive the body: the rig's bones that VRM 1.0 names.
BONES = ["hips", "spine", "chest", "neck", "head"] + [
    f"{side}{part}"
    for side in ("left", "right")
    for part in ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes")
]


def rig(binary: Path, src: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), "rig", str(src), "-o", str(out), *args], capture_output=True, text=True)


def glb_json(path: Path) -> dict:
    data = path.read_bytes()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2
    length, kind = struct.unpack_from("<II", data, 12)
    assert kind == 0x4E4F534A
    return json.loads(data[20:20 + length])


def three_vrm(project_root: Path, vrm: Path) -> dict:
    """What three-vrm found in the file (tools/vrm_check.mjs)."""
    node = shutil.which("node")
    assert node, "node is not on PATH; run tools/setup-test-env.sh"
    p = subprocess.run([node, str(project_root / "tools" / "vrm_check.mjs"), str(vrm)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    return json.loads(p.stdout)


@pytest.fixture(scope="module")
def vrms(slicerig_bin, project_root, tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("vrm")
    samples = project_root / "samples"
    runs = {
        "mesh": (samples / "mesh.obj", d / "mesh.vrm", ()),
        "textured": (samples / "textured.obj", d / "textured.VRM", ("--format", "vrm")),
        "cloud": (samples / "scan.ply", d / "cloud.vrm", ("--naming", "mixamo")),
    }
    for src, out, args in runs.values():
        p = rig(slicerig_bin, src, out, *args)
        assert p.returncode == 0, p.stderr
        assert "0 warnings" in p.stderr and "vertices" in p.stderr, p.stderr
    return {k: out for k, (_, out, _) in runs.items()}


# The meta names the model after the scan it was rigged from.
SOURCE_STEMS = {"mesh": "mesh", "textured": "textured", "cloud": "scan"}


def test_three_vrm_finds_every_bone_and_the_meta(vrms, project_root):
    for kind, vrm in vrms.items():
        found = three_vrm(project_root, vrm)
        assert found["warnings"] == [], (kind, found["warnings"])
        bones = found["bones"]
        missing = [b for b in BONES if b not in bones]
        assert not missing, (kind, missing)
        assert all(b["normalized"] for b in bones.values()), kind
        meta = found["meta"]
        assert meta["metaVersion"] == "1", meta
        assert meta["name"] == SOURCE_STEMS[kind] and meta["version"] == "1", meta
        assert meta["authors"] and "set the author" in meta["authors"][0], meta
        assert meta["licenseUrl"] == "https://vrm.dev/licenses/1.0/", meta
        assert meta["avatarPermission"] == "onlyAuthor" and meta["commercialUsage"] == "personalNonProfit"
        assert meta["creditNotation"] == "required" and meta["modification"] == "prohibited"
        assert meta["allowRedistribution"] is False
        # The humanoid's rest pose has no rotation: an application poses it in model axes.
        for name, b in bones.items():
            assert b["rotation"] == [0, 0, 0, 1], (kind, name, b)


def test_the_khronos_validator_finds_nothing_wrong(vrms, validator):
    for report in validator(*vrms.values()):
        assert report["errors"] == 0 and report["warnings"] == 0, report


def test_the_extension_names_each_node_by_its_bone(vrms):
    doc = glb_json(vrms["mesh"])
    assert doc["extensionsUsed"] == ["VRMC_vrm"]
    vrm = doc["extensions"]["VRMC_vrm"]
    assert vrm["specVersion"] == "1.0"
    bones = vrm["humanoid"]["humanBones"]
    assert sorted(bones) == sorted(BONES)
    for name, bone in bones.items():
        node = doc["nodes"][bone["node"]]
        assert node["name"] == name
        assert "rotation" not in node and "scale" not in node and "matrix" not in node
    # With --naming mixamo the nodes keep Mixamo's names; the map still finds them.
    doc = glb_json(vrms["cloud"])
    bones = doc["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]
    assert doc["nodes"][bones["leftUpperArm"]["node"]]["name"] == "LeftArm"


def test_a_vrm_in_the_scans_frame_is_refused(slicerig_bin, project_root, tmp_out):
    out = tmp_out / "input.vrm"
    p = rig(slicerig_bin, project_root / "samples" / "mesh.obj", out, "--frame", "input")
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "--frame input" in p.stderr, p.stderr
    assert not out.exists()
