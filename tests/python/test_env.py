"""Smoke test of the test environment itself: bpy, its glTF exporter, trimesh and the validator.

If this fails, the other Python tests cannot be trusted: run tools/setup-test-env.sh.
"""

from __future__ import annotations

import os

import bpy
import numpy as np
import trimesh


def test_bpy_cube_roundtrip(tmp_out, validator):
    assert bpy.app.version[:2] == (5, 0), bpy.app.version_string
    assert bpy.app.background, "bpy as a module always runs headless"

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=2.0, location=(0.0, 0.0, 0.0))
    cube = bpy.context.active_object
    assert cube is not None and cube.type == "MESH"
    assert len(cube.data.vertices) == 8

    glb = tmp_out / "cube.glb"
    result = bpy.ops.export_scene.gltf(filepath=str(glb), export_format="GLB")
    assert result == {"FINISHED"}
    assert glb.is_file() and glb.read_bytes()[:4] == b"glTF"

    scene = trimesh.load(str(glb), force="scene")
    meshes = list(scene.geometry.values())
    assert len(meshes) == 1
    mesh = meshes[0]
    # The exporter splits vertices per face normal: 6 faces x 4 corners, 12 triangles.
    assert len(mesh.faces) == 12
    assert np.allclose(mesh.bounds, [[-1, -1, -1], [1, 1, 1]], atol=1e-6)

    (report,) = validator(glb)
    assert report["errors"] == 0, report["messages"]
    assert report["warnings"] == 0, report["messages"]


def test_validator_flags_a_broken_file(tmp_out, validator):
    bad = tmp_out / "broken.glb"
    bad.write_bytes(b"glTF\x02\x00\x00\x00\x0c\x00\x00\x00")  # a header and no chunks
    (report,) = validator(bad)
    assert report["errors"] > 0


def test_bpy_user_folder_is_private():
    """conftest points bpy at a folder under target/, so tests never touch ~/.config/blender."""
    assert bpy.utils.resource_path("USER") == os.environ["BLENDER_USER_RESOURCES"]
