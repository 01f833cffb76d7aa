"""`--format bvh`: a rest skeleton that Blender's own BVH importer reads, bone for bone."""

from __future__ import annotations

import subprocess

import pytest


def test_blender_imports_the_bvh_rest_skeleton(slicerig_bin, project_root, tmp_out):
    bpy = pytest.importorskip("bpy")
    out = tmp_out / "scan.bvh"
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "scan.ply"), "-o", str(out),
                        "--format", "bvh", "--naming", "blender"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    text = out.read_text()
    assert text.startswith("HIERARCHY\nROOT hips")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(out))
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    bones = arm.data.bones
    assert len(bones) == 22
    assert bones["forearm.L"].parent.name == "upper_arm.L"
    assert bones["hand.L"].parent.name == "forearm.L"
    assert bones["hips"].parent is None
    # Metres, standing: the head is far above the feet (BVH +Y up becomes Blender +Z).
    head = arm.matrix_world @ bones["head"].head_local
    foot = arm.matrix_world @ bones["foot.L"].head_local
    assert 1.2 < head.z - foot.z < 1.9
