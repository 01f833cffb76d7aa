"""Render docs/rigged_sample.png: the sample mesh rigged by the add-on, front view.

    BLENDER_USER_RESOURCES=/tmp/slicerig-render-user SLICERIG_BIN=... \
        .venv/bin/python tools/render_rigged.py samples/mesh.obj docs/rigged_sample.png

Armatures are overlays and never appear in a render, so the bones are drawn by a
stand-in mesh built from the armature's rest bones (Blender-style octahedra and joint
balls), shown in front of the body.
"""

import importlib.util
import math
import os
import sys
import tempfile

import bpy
import addon_utils  # noqa: F401
import bmesh
from mathutils import Matrix, Vector

from render_look import skin_look, studio_look, white_world, world_vertices

MESH, OUT = sys.argv[1], sys.argv[2]
BIN = os.environ["SLICERIG_BIN"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

spec = importlib.util.spec_from_file_location("build_zip", f"{ROOT}/blender_addon/build_zip.py")
bz = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bz)

bpy.ops.wm.read_factory_settings(use_empty=True)
zip_path = str(bz.build(os.path.join(tempfile.mkdtemp(), "slicerig.zip")))
assert bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True) == {"FINISHED"}
bpy.context.preferences.addons["bl_ext.user_default.slicerig"].preferences.binary_path = BIN

bpy.ops.wm.obj_import(filepath=MESH)
body = [o for o in bpy.data.objects if o.type == "MESH"][0]
bpy.context.view_layer.objects.active = body
assert bpy.ops.object.slicerig_auto_rig(naming="blender") == {"FINISHED"}
arm = bpy.data.objects[f"{body.name}_rig"]

# ---- bone stand-in: octahedron per bone, ball per joint
COLORS = {
    "L": (0.15, 0.45, 0.95, 1.0),
    "R": (0.95, 0.25, 0.2, 1.0),
    "C": (1.0, 0.72, 0.1, 1.0),
}
mats = {}
for key, col in COLORS.items():
    m = bpy.data.materials.new(f"bone_{key}")
    m.diffuse_color = col
    mats[key] = m
joint_mat = bpy.data.materials.new("joint")
joint_mat.diffuse_color = (0.1, 0.1, 0.12, 1.0)

bm = bmesh.new()
mat_slots = ["L", "R", "C", "J"]
aw = arm.matrix_world
for bone in arm.data.bones:
    side = "L" if bone.name.endswith(".L") else "R" if bone.name.endswith(".R") else "C"
    m = aw @ bone.matrix_local
    x, z = m.col[0].xyz.normalized(), m.col[2].xyz.normalized()
    head, tail = aw @ bone.head_local, aw @ bone.tail_local
    length = (tail - head).length
    w = 0.1 * length
    mid = head + (tail - head) * 0.1
    ring = [bm.verts.new(mid + w * (math.cos(a) * x + math.sin(a) * z)) for a in (0, math.pi / 2, math.pi, 3 * math.pi / 2)]
    vh, vt = bm.verts.new(head), bm.verts.new(tail)
    for i in range(4):
        a, b = ring[i], ring[(i + 1) % 4]
        for tip, order in ((vh, (a, b, vh)), (vt, (b, a, vt))):
            f = bm.faces.new(order)
            f.material_index = mat_slots.index(side)
for bone in arm.data.bones:
    for p in {tuple(aw @ bone.head_local), tuple(aw @ bone.tail_local)}:
        before = set(bm.faces)
        bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=0.012, matrix=Matrix.Translation(p))
        for f in set(bm.faces) - before:
            f.material_index = 3
            f.smooth = True
bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
me = bpy.data.meshes.new("bones")
bm.to_mesh(me)
bm.free()
for key in ("L", "R", "C"):
    me.materials.append(mats[key])
me.materials.append(joint_mat)
bones_obj = bpy.data.objects.new("bones", me)
bpy.context.scene.collection.objects.link(bones_obj)
bones_obj.show_in_front = True

skin_look(body)

# ---- camera: orthographic, front (looking along +Y), framing the body
co = world_vertices(body)
lo, hi = co.min(axis=0), co.max(axis=0)
centre = (lo + hi) / 2
W, H = 800, 1000
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y = W, H
height, width = hi[2] - lo[2], hi[0] - lo[0]
cam_data = bpy.data.cameras.new("front")
cam_data.type = "ORTHO"
cam_data.ortho_scale = 1.12 * max(height, width * H / W)  # ortho_scale spans the longer (vertical) side
cam = bpy.data.objects.new("front", cam_data)
scene.collection.objects.link(cam)
cam.location = (centre[0], lo[1] - 5.0, centre[2])
cam.rotation_euler = (math.pi / 2, 0.0, 0.0)
cam_data.clip_end = 20.0
scene.camera = cam

studio_look(scene)
white_world(scene)
scene.render.film_transparent = False
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = OUT
bpy.ops.render.render(write_still=True)
print("wrote", OUT)
