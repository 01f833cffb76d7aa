"""#16: a point cloud comes out as a closed skinned mesh that engines and Blender load.

The sample scan (115,138 points, no faces) is rigged with the default `--surface auto`
(a mesh for a .glb): three.js must find a SkinnedMesh with every bone, trimesh a watertight
volume close to the body the scan was taken of, and Blender a mesh with vertex groups that
follows a posed bone.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import bpy  # first: it puts mathutils on the path
import numpy as np
import pytest
import trimesh

from glb_file import glb_json


@pytest.fixture(scope="module")
def surface_glb(slicerig_bin, project_root, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("surface") / "scan.glb"
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "scan.ply"), "-o", str(out),
                        "--frame", "input"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "a closed surface over 115,138 points" in p.stderr, p.stderr
    return out


def test_three_js_finds_a_skinned_mesh_with_every_bone(surface_glb, project_root):
    p = subprocess.run(["node", str(project_root / "tools" / "node" / "skinned_check.mjs"), str(surface_glb)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    found = json.loads(p.stdout)
    assert found["points"] == 0
    assert len(found["skinned"]) == 1, found
    skinned = found["skinned"][0]
    joints = glb_json(surface_glb)["skins"][0]["joints"]
    assert len(skinned["bones"]) == len(joints) == 22
    assert skinned["triangles"] > 10_000


def test_the_surface_is_a_closed_volume_on_the_body(surface_glb, project_root):
    scene = trimesh.load(surface_glb, force="scene")
    (mesh,) = scene.geometry.values()
    mesh.merge_vertices()
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    # Every point of the scan near the surface: the body it was made from is the sample
    # mesh's body (samples/README.md); its scan's noise is about 3.5 mm.
    points = np.asarray(trimesh.load(project_root / "samples" / "scan.ply").vertices)
    height = np.ptp(points[:, 1])
    sample, _ = trimesh.sample.sample_surface(mesh, 4_000, seed=3)
    reference, _ = trimesh.sample.sample_surface(trimesh.load(project_root / "samples" / "mesh.obj"), 40_000, seed=3)
    # Distances from the surface to the true body (nearest of 40k samples, by blocks).
    d = np.concatenate([np.sqrt(((reference[None, :, :] - s[:, None, :]) ** 2).sum(-1)).min(1)
                        for s in np.array_split(sample, 40)])
    assert np.median(d) < 0.005 * height, np.median(d) / height
    assert np.percentile(d, 95) < 0.03 * height, np.percentile(d, 95) / height


def test_blender_imports_a_mesh_whose_vertices_follow_a_posed_bone(surface_glb):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(surface_glb)) == {"FINISHED"}
    # The importer adds a bone-shape sphere; the body is the mesh with vertex groups.
    meshes = [o for o in bpy.data.objects if o.type == "MESH" and o.vertex_groups]
    assert len(meshes) == 1, [o.name for o in bpy.data.objects]
    obj = meshes[0]
    assert len(obj.data.polygons) > 10_000
    arm = obj.parent
    assert arm is not None and arm.type == "ARMATURE"
    assert len(obj.vertex_groups) == 22
    forearm = next(b for b in arm.pose.bones if b.name.lower() == "leftlowerarm")
    group = obj.vertex_groups[forearm.name].index
    moved = [v.index for v in obj.data.vertices
             if any(g.group == group and g.weight > 0.9 for g in v.groups)]
    assert len(moved) > 100
    depsgraph = bpy.context.evaluated_depsgraph_get()
    before = np.array([obj.evaluated_get(depsgraph).data.vertices[i].co[:] for i in moved])
    forearm.rotation_mode = "XYZ"
    forearm.rotation_euler[0] = 1.2
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    after = np.array([obj.evaluated_get(depsgraph).data.vertices[i].co[:] for i in moved])
    assert np.linalg.norm(after - before, axis=1).mean() > 0.02
