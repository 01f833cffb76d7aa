"""What the scan has is kept (issue #14, item 1): vertex colours and the textured sample's
UVs and image reach the glb, the Khronos validator finds nothing to say, and Blender's own
glTF importer builds an image-textured material (and a colour attribute) from them."""

from __future__ import annotations

import struct
import subprocess
from pathlib import Path

import bpy  # first: it puts mathutils on the path
import numpy as np
import pytest
import trimesh


def rig(binary: Path, src: Path, out: Path) -> Path:
    p = subprocess.run([str(binary), "rig", str(src), "-o", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "warning" not in p.stderr.replace("0 warnings", ""), p.stderr
    return out


def sample_mesh(root: Path) -> tuple[np.ndarray, list[list[int]]]:
    verts, faces = [], []
    for line in (root / "samples" / "mesh.obj").read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    return np.array(verts, dtype=np.float32), faces


def colours(n: int) -> np.ndarray:
    """8-bit sRGB colours that change over the body."""
    i = np.arange(n)
    return np.stack([i * 7 % 256, i * 13 % 256, 255 - i % 256], axis=1).astype(np.uint8)


@pytest.fixture(scope="module")
def looks(slicerig_bin, project_root, tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("look")
    verts, faces = sample_mesh(project_root)
    col = colours(len(verts))
    # A binary PLY with uchar colours.
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (len(verts), len(faces)))
    body = bytearray()
    for p, c in zip(verts, col):
        body += struct.pack("<3f3B", *p, *c)
    for f in faces:
        body += struct.pack("<B%di" % len(f), len(f), *f)
    (d / "coloured.ply").write_bytes(head.encode() + bytes(body))
    # An OBJ with 0-1 colours.
    lines = ["v %f %f %f %f %f %f" % (*p, *(c / 255.0)) for p, c in zip(verts, col)]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    (d / "coloured.obj").write_text("\n".join(lines) + "\n")
    # The sample scan as a coloured point cloud (float colours with alpha).
    scan = (project_root / "samples" / "scan.ply").read_bytes()
    body = scan.index(b"end_header\n") + len(b"end_header\n")
    pts = np.frombuffer(scan[body:], dtype="<f4").reshape(-1, 3)
    rgba = np.c_[colours(len(pts)) / 255.0, np.full(len(pts), 0.5)].astype("<f4")
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nproperty float red\nproperty float green\nproperty float blue\n"
            "property float alpha\nend_header\n" % len(pts))
    (d / "cloud.ply").write_bytes(head.encode() + np.hstack([pts, rgba]).astype("<f4").tobytes())
    out = {
        "cloud": rig(slicerig_bin, d / "cloud.ply", d / "cloud.glb"),
        "ply": rig(slicerig_bin, d / "coloured.ply", d / "coloured_ply.glb"),
        "obj": rig(slicerig_bin, d / "coloured.obj", d / "coloured_obj.glb"),
        "textured": rig(slicerig_bin, project_root / "samples" / "textured.obj", d / "textured.glb"),
    }
    out["glb"] = rig(slicerig_bin, out["textured"], d / "textured_again.glb")
    return out


def test_coloured_and_textured_outputs_pass_the_khronos_validator(looks, validator):
    for report in validator(*looks.values()):
        assert report["errors"] == 0 and report["warnings"] == 0, report


def test_trimesh_reads_the_uvs_and_the_image(looks):
    scene = trimesh.load(looks["textured"], force="scene")
    mesh = next(iter(scene.geometry.values()))
    assert isinstance(mesh.visual, trimesh.visual.TextureVisuals)
    assert mesh.visual.uv is not None and len(mesh.visual.uv) == len(mesh.vertices)
    image = mesh.visual.material.baseColorTexture
    assert image is not None and image.size == (1024, 1024)
    # The painted regions land where they belong: the top of the head samples the head's
    # yellow, the soles a leg's blue or magenta (the checker darkens every other cell).
    pixels = np.asarray(image.convert("RGB"), dtype=float)
    uv = mesh.visual.uv  # trimesh's convention: v up, as in OBJ
    col = pixels[np.clip(((1 - uv[:, 1]) * 1024).astype(int), 0, 1023),
                 np.clip((uv[:, 0] * 1024).astype(int), 0, 1023)]
    hue = col / np.maximum(col.max(axis=1, keepdims=True), 1)
    y = mesh.vertices[:, 1]
    top, bottom = y > y.max() - 0.02, y < y.min() + 0.01
    yellow = np.array([235, 200, 60]) / 235
    assert np.abs(hue[top] - yellow).max(axis=1).mean() < 0.1
    assert (hue[bottom][:, 2] > 0.9).mean() > 0.9  # blue or magenta: blue is the largest


def imported_mesh(path: Path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(path)) == {"FINISHED"}
    meshes = [o for o in bpy.data.objects if o.type == "MESH" and o.data.materials]
    assert len(meshes) == 1, [o.name for o in bpy.data.objects]
    return meshes[0]


def test_blender_imports_the_textured_sample_with_an_image_texture(looks):
    obj = imported_mesh(looks["textured"])
    assert obj.parent is not None and obj.parent.type == "ARMATURE"
    assert obj.data.uv_layers, "no UV map"
    material = obj.data.materials[0]
    images = [n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage"]
    assert len(images) == 1 and images[0].image is not None
    assert tuple(images[0].image.size) == (1024, 1024)
    # The image feeds the base colour.
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    assert bsdf.inputs["Base Color"].is_linked


def test_blender_imports_the_vertex_colours(looks):
    obj = imported_mesh(looks["ply"])
    assert len(obj.data.color_attributes) == 1
    attr = obj.data.color_attributes[0]
    got = np.array([d.color[:3] for d in attr.data])
    # The file's 8-bit sRGB colours, made linear as glTF's COLOR_0 wants.
    c = colours(len(obj.data.vertices)) / 255.0
    want = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    if attr.domain == "POINT":
        assert np.allclose(np.sort(got, axis=0), np.sort(want, axis=0), atol=1e-3)
    assert np.allclose(got.mean(axis=0), want.mean(axis=0), atol=2e-2)
