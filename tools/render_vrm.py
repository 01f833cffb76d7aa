"""Render a front picture of a .vrm (or .glb) as Blender imports it: the skinned body in its
rest pose, with a ball at every joint (blue the person's left, red their right).

    BLENDER_USER_RESOURCES=/tmp/slicerig-render-user \
        .venv/bin/python tools/render_vrm.py OUT.vrm OUT.png [front|top]

Blender's glTF importer reads a .vrm as the binary glTF it is (copied to a .glb name first);
glTF's +Z front becomes Blender's -Y, so the front camera looks along +Y ("top" looks down).
"""

import math
import os
import shutil
import sys
import tempfile

import bpy
import bmesh

from render_look import white_world, world_vertices
from mathutils import Matrix

SRC, OUT = sys.argv[1], sys.argv[2]
VIEW = sys.argv[3] if len(sys.argv) > 3 else "front"

bpy.ops.wm.read_factory_settings(use_empty=True)
glb = os.path.join(tempfile.mkdtemp(), "model.glb")
shutil.copyfile(SRC, glb)
assert bpy.ops.import_scene.gltf(filepath=glb) == {"FINISHED"}
# The skinned mesh (the importer may add other meshes, e.g. bone shapes).
body = max((o for o in bpy.data.objects if o.type == "MESH"), key=lambda o: len(o.data.vertices))
arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")

skin = bpy.data.materials.new("skin_view")
skin.diffuse_color = (0.82, 0.74, 0.68, 1.0)
body.data.materials.clear()
body.data.materials.append(skin)

# Joint balls, in front of the body.
bm = bmesh.new()
side_of = []
for bone in arm.data.bones:
    before = set(bm.faces)
    p = arm.matrix_world @ bone.head_local
    bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=6, radius=0.015, matrix=Matrix.Translation(p))
    name = bone.name.lower()
    side = 0 if name.startswith("left") or name.endswith(".l") else 1 if name.startswith("right") or name.endswith(".r") else 2
    for f in set(bm.faces) - before:
        f.material_index = side
me = bpy.data.meshes.new("joints")
bm.to_mesh(me)
bm.free()
for col in ((0.15, 0.45, 0.95, 1), (0.95, 0.25, 0.2, 1), (0.2, 0.2, 0.2, 1)):
    m = bpy.data.materials.new("j")
    m.diffuse_color = col
    me.materials.append(m)
balls = bpy.data.objects.new("joints", me)
bpy.context.scene.collection.objects.link(balls)
balls.show_in_front = True

co = world_vertices(body)
lo, hi = co.min(axis=0), co.max(axis=0)
centre = (lo + hi) / 2
scene = bpy.context.scene
W, H = 1000, 1000
scene.render.resolution_x, scene.render.resolution_y = W, H
cam_data = bpy.data.cameras.new("view")
cam_data.type = "ORTHO"
cam_data.clip_end = 50.0
cam = bpy.data.objects.new("view", cam_data)
scene.collection.objects.link(cam)
if VIEW == "top":
    cam_data.ortho_scale = 1.1 * max(hi[0] - lo[0], hi[1] - lo[1])
    cam.location = (centre[0], centre[1], hi[2] + 5.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)
else:
    cam_data.ortho_scale = 1.1 * max(hi[2] - lo[2], hi[0] - lo[0])
    cam.location = (centre[0], lo[1] - 5.0, centre[2])
    cam.rotation_euler = (math.pi / 2, 0.0, 0.0)
scene.camera = cam

scene.render.engine = "BLENDER_WORKBENCH"
sh = scene.display.shading
sh.light = "STUDIO"
sh.color_type = "MATERIAL"
sh.show_cavity = True
sh.show_object_outline = True
scene.display.render_aa = "8"
white_world(scene)
scene.view_settings.view_transform = "Standard"
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = OUT
bpy.ops.render.render(write_still=True)
print("wrote", OUT)
