"""The VRM 1.0 output (issue #14, item 3): `slicerig rig SCAN -o OUT.vrm` writes a binary glTF
with the VRMC_vrm extension that three-vrm (as a three.js application loads avatars) reads
as a VRM 1.0 humanoid with every bone of the rig, with the placeholder meta, and that the
Khronos validator finds nothing wrong with (it only says it cannot check VRMC_vrm). Its rest
pose is VRM's T-pose: the arms straight out along ±X, the rest of the body as scanned; a scan
whose arms touch the body keeps its own pose, with a warning."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from glb_file import glb_json

# What a VRM application needs to drive the body: the rig's bones that VRM 1.0 names.
BONES = ["hips", "spine", "chest", "upperChest", "neck", "head"] + [
    f"{side}{part}"
    for side in ("left", "right")
    for part in ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes")
]


def rig(binary: Path, src: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), "rig", str(src), "-o", str(out), *args], capture_output=True, text=True)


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
        "mesh": (samples / "mesh.obj", d / "mesh.vrm", ("--skeleton-json", str(d / "mesh.json"))),
        "textured": (samples / "textured.obj", d / "textured.VRM", ("--format", "vrm")),
        "cloud": (samples / "scan.ply", d / "cloud.vrm", ("--naming", "mixamo")),
    }
    for src, out, args in runs.values():
        p = rig(slicerig_bin, src, out, *args)
        assert p.returncode == 0, p.stderr
        assert "0 warnings" in p.stderr and "vertices" in p.stderr, p.stderr
    out = {k: out for k, (_, out, _) in runs.items()}
    out["json"] = d / "mesh.json"
    return out


# The meta names the model after the scan it was rigged from.
SOURCE_STEMS = {"mesh": "mesh", "textured": "textured", "cloud": "scan"}


def avatars(vrms: dict[str, Path]) -> dict[str, Path]:
    return {k: v for k, v in vrms.items() if v.suffix.lower() == ".vrm"}


def test_three_vrm_finds_every_bone_and_the_meta(vrms, project_root):
    for kind, vrm in avatars(vrms).items():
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
    for report in validator(*avatars(vrms).values()):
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


def test_the_rest_pose_is_the_t_pose(vrms, project_root):
    """The arms straight out to the sides, level; everything else where the scan has it."""
    scan = {j["name"]: j["head"] for j in json.loads(vrms["json"].read_text())["joints"]}
    for kind, vrm in avatars(vrms).items():
        rest = glb_json(vrm)["scenes"][0]["extras"]["slicerig"]["rest_pose"]
        assert rest["pose"] == "t-pose", (kind, rest)
        bones = {k: v["position"] for k, v in three_vrm(project_root, vrm)["bones"].items()}
        for side, sign in (("left", 1), ("right", -1)):
            chain = [bones[side + b] for b in ("UpperArm", "LowerArm", "Hand")]
            for a, b in zip(chain, chain[1:]):
                assert sign * (b[0] - a[0]) > 0.1, (kind, side, chain)  # out along +X / -X
                assert abs(b[1] - chain[0][1]) < 1e-3 and abs(b[2] - chain[0][2]) < 1e-3, (kind, side, chain)
        if kind == "mesh":
            for name, head in scan.items():
                if not name.endswith(("LowerArm", "Hand")):  # the upper arms turn about their heads
                    assert max(abs(a - b) for a, b in zip(bones[name], head)) < 1e-4, (name, bones[name], head)


def test_a_scan_whose_arm_touches_the_head_keeps_its_pose(slicerig_bin, shared_dir, project_root, tmp_out):
    """Raised above the head, the arm's weights reach into the head: turning it down to the
    side would tear the surface, so the rest pose stays the scan's and a warning says so."""
    out = tmp_out / "arm_up.vrm"
    p = rig(slicerig_bin, shared_dir / "data" / "humans" / "female_one_arm_up.obj", out)
    assert p.returncode == 0, p.stderr
    assert "keeps the scan's pose" in p.stderr and "1 warning" in p.stderr, p.stderr
    rest = glb_json(out)["scenes"][0]["extras"]["slicerig"]["rest_pose"]
    assert rest["pose"] == "scan" and rest["t_pose_distortion"]["worst_edge"] > 5, rest
    found = three_vrm(project_root, out)
    assert found["warnings"] == [] and all(b in found["bones"] for b in BONES)


def test_blender_imports_the_vrm_as_a_glb(vrms, tmp_out):
    """Blender's own glTF importer reads the .vrm (as the .glb it is): one armature with every
    bone, the mesh skinned to it, the arms level at rest."""
    import bpy  # here: only this test needs Blender

    glb = tmp_out / "mesh.glb"
    shutil.copyfile(vrms["mesh"], glb)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(glb)) == {"FINISHED"}
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    assert len(arms) == 1
    bones = arms[0].data.bones
    assert sorted(b.name for b in bones) == sorted(BONES)
    body = max((o for o in bpy.data.objects if o.type == "MESH"), key=lambda o: len(o.data.vertices))
    assert any(m.type == "ARMATURE" and m.object == arms[0] for m in body.modifiers)
    # glTF's +X is Blender's +X, its +Y Blender's +Z: the left arm runs along +X, level. (The
    # bones themselves point up: unrotated nodes give Blender's importer no direction.)
    chain = [bones[n].head_local for n in ("leftUpperArm", "leftLowerArm", "leftHand")]
    for a, b in zip(chain, chain[1:]):
        assert b.x - a.x > 0.1 and abs(b.z - a.z) < 1e-3 and abs(b.y - a.y) < 1e-3, chain
