"""The glb a user gets: valid for the Khronos validator, readable by trimesh, named per
preset, rooted at the hips, each joint's +Y along its bone."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

from glb_file import glb_json

PRESETS = {
    "vrm": {"hips": "hips", "l_upper_arm": "leftUpperArm", "l_forearm": "leftLowerArm", "l_hand": "leftHand",
            "r_thigh": "rightUpperLeg", "head": "head"},
    "mixamo": {"hips": "Hips", "l_upper_arm": "LeftArm", "l_forearm": "LeftForeArm", "l_hand": "LeftHand",
               "r_thigh": "RightUpLeg", "head": "Head"},
    "mixamo-prefix": {"hips": "mixamorig:Hips", "l_upper_arm": "mixamorig:LeftArm",
                      "l_forearm": "mixamorig:LeftForeArm", "l_hand": "mixamorig:LeftHand",
                      "r_thigh": "mixamorig:RightUpLeg", "head": "mixamorig:Head"},
    "blender": {"hips": "hips", "l_upper_arm": "upper_arm.L", "l_forearm": "forearm.L", "l_hand": "hand.L",
                "r_thigh": "thigh.R", "head": "head"},
}


def rig(binary: Path, src: Path, out: Path, *args: str) -> Path:
    p = subprocess.run([str(binary), "rig", str(src), "-o", str(out), *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "panicked" not in p.stderr
    return out


def local_matrix(node: dict) -> np.ndarray:
    m = np.eye(4)
    if "matrix" in node:
        return np.array(node["matrix"], dtype=float).reshape(4, 4).T
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m[:3, :3] = r * np.array(node.get("scale", [1, 1, 1]))
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m


def world_matrices(doc: dict) -> dict[int, np.ndarray]:
    nodes = doc["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    out: dict[int, np.ndarray] = {}

    def world(i: int) -> np.ndarray:
        if i not in out:
            out[i] = world(parent[i]) @ local_matrix(nodes[i]) if i in parent else local_matrix(nodes[i])
        return out[i]

    for i in range(len(nodes)):
        world(i)
    return out


@pytest.fixture(scope="module")
def sample_rigs(slicerig_bin, project_root, tmp_path_factory):
    """Every sample × preset × frame, rigged once."""
    out = tmp_path_factory.mktemp("rigs")
    made = {}
    for sample in ("scan.ply", "mesh.obj"):
        for preset in PRESETS:
            for frame in ("gltf", "input"):
                dest = out / f"{Path(sample).stem}-{preset}-{frame}.glb"
                rig(slicerig_bin, project_root / "samples" / sample, dest, "--naming", preset, "--frame", frame)
                made[(sample, preset, frame)] = dest
    return made


def test_every_sample_output_passes_the_khronos_validator(sample_rigs, validator):
    reports = validator(*sample_rigs.values())
    bad = [r for r in reports if r["errors"] or r["warnings"]]
    assert not bad, bad


def test_trimesh_loads_the_skinned_mesh(sample_rigs):
    for (sample, _, frame), path in sample_rigs.items():
        scene = trimesh.load(path, force="scene")
        geoms = list(scene.geometry.values())
        assert len(geoms) == 1
        g = geoms[0]
        if sample == "mesh.obj":
            assert isinstance(g, trimesh.Trimesh)
            assert len(g.vertices) == 13380
            assert len(g.faces) == 26756
        else:
            # A cloud comes out as a closed surface over its points (#16).
            assert isinstance(g, trimesh.Trimesh)
            assert 0 < len(g.vertices) < 115138
            g.merge_vertices()
            assert g.is_watertight and g.is_winding_consistent and g.is_volume
        if frame == "gltf":
            lo, hi = scene.bounds
            height = hi[1] - lo[1]
            assert 1.6 < height < 1.9, height  # metres, +Y up
            assert abs(lo[1]) < 0.02  # feet on y = 0


@pytest.mark.parametrize("preset", list(PRESETS))
def test_names_and_hierarchy_per_preset(sample_rigs, preset):
    doc = glb_json(sample_rigs[("scan.ply", preset, "input")])
    names = [n.get("name", "") for n in doc["nodes"]]
    want = PRESETS[preset]
    idx = {k: names.index(v) for k, v in want.items()}
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    skin = doc["skins"][0]
    assert skin["skeleton"] == idx["hips"]
    assert parent[idx["l_hand"]] == idx["l_forearm"]
    assert parent[idx["l_forearm"]] == idx["l_upper_arm"]
    # The hips are the root of the joints: every joint descends from them.
    for j in skin["joints"]:
        k = j
        while k != idx["hips"]:
            assert k in parent, names[j]
            k = parent[k]
    assert len(skin["joints"]) == 22


def test_each_joint_points_its_local_y_at_its_child(sample_rigs):
    doc = glb_json(sample_rigs[("mesh.obj", "blender", "gltf")])
    world = world_matrices(doc)
    nodes = doc["nodes"]
    joints = set(doc["skins"][0]["joints"])
    checked = 0
    for j in joints:
        kids = nodes[j].get("children", [])
        if not kids:
            continue
        # The first child is the bone's tail (the chain's next joint, or the _end node).
        c = kids[0]
        bone = world[c][:3, 3] - world[j][:3, 3]
        y = world[j][:3, 1] / np.linalg.norm(world[j][:3, 1])
        assert np.dot(bone / np.linalg.norm(bone), y) > 0.9999, nodes[j]["name"]
        checked += 1
    assert checked == 22


def test_input_frame_rig_lands_on_the_scan(sample_rigs, project_root):
    doc = glb_json(sample_rigs[("mesh.obj", "vrm", "input")])
    world = world_matrices(doc)
    names = {n.get("name"): i for i, n in enumerate(doc["nodes"])}
    truth = json.loads((project_root / "samples" / "mesh.joints.json").read_text())
    h = truth["height"]
    for name, want in truth["joints"].items():
        got = world[names[name]][:3, 3]
        assert np.linalg.norm(got - np.array(want)) < 0.08 * h, name


def test_every_dev_case_output_validates(slicerig_bin, shared_dir, validator, tmp_out):
    cases = (shared_dir / "data" / "humans" / "cases.txt").read_text().split()
    outs = []
    failed = []
    for case in cases:
        for preset in PRESETS:
            for frame in ("gltf", "input"):
                src = shared_dir / "data" / "humans" / f"{case}_scan.ply"
                dest = tmp_out / f"{case}-{preset}-{frame}.glb"
                p = subprocess.run([str(slicerig_bin), "rig", str(src), "-o", str(dest), "--naming", preset,
                                    "--frame", frame], capture_output=True, text=True)
                assert "panicked" not in p.stderr
                if p.returncode == 0:
                    outs.append(dest)
                else:
                    failed.append(f"{case}: {p.stderr.strip()}")
    reports = validator(*outs)
    bad = [r for r in reports if r["errors"] or r["warnings"]]
    assert not bad, bad[:3]
    # A case that cannot be rigged at all is reported by the scorer; here every written file must be valid.
    print(f"{len(outs)} files valid; {len(failed)} runs refused: {failed[:3]}")
