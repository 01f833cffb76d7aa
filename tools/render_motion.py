"""Render docs/motion_walk.png: a rigged scan in three frames of a retargeted walk clip, side view.

    target/release/slicerig rig samples/mesh.obj -o /tmp/walk.glb \
        --motion /work/shared/motion/cmu_131_01_walk.bvh
    BLENDER_USER_RESOURCES=/tmp/slicerig-render-user \
        .venv/bin/python tools/render_motion.py /tmp/walk.glb docs/motion_walk.png [T1,T2,T3]

One fixed orthographic camera looks at the body's side (glTF +Z, the walking direction, runs
left to right), so the three poses keep their true scale and place: the gap between them is
the distance walked. Each frame is rendered on a transparent film and pillow stacks the three
onto one white picture with a floor line and a time label under each pose.
"""

import math
import os
import sys
import tempfile

import bpy
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from render_look import skin_look, studio_look, world_vertices

GLB, OUT = sys.argv[1], sys.argv[2]
# Default times (s): left foot forward, right foot forward, right leg swinging through
TIMES = [float(t) for t in sys.argv[3].split(",")] if len(sys.argv) > 3 else [4.5, 5.25, 6.0]
W, H, LABEL_H = 1800, 900, 70  # picture size; strip under the floor line for the labels

bpy.ops.wm.read_factory_settings(use_empty=True)
assert bpy.ops.import_scene.gltf(filepath=GLB) == {"FINISHED"}
scene = bpy.context.scene
fps = scene.render.fps / scene.render.fps_base
arm = next(o for o in scene.objects if o.type == "ARMATURE")
body = next(o for o in scene.objects if o.type == "MESH" and o.find_armature() == arm)
for o in scene.objects:  # only the skinned body renders (the importer adds a bone-shape sphere)
    o.hide_render = o is not body

# The importer keys glTF time t at frame t * fps: the first key sits on frame 0, not 1.
action = arm.animation_data.action
assert abs(action.frame_range[0]) < 1e-6, action.frame_range


def set_time(t):
    f = t * fps
    scene.frame_set(int(f), subframe=f - int(f))


# Blender's -Y is glTF +Z (the walking direction): call it "along", the picture's x
boxes = []
for t in TIMES:
    set_time(t)
    co = world_vertices(body)
    boxes.append((co.min(axis=0), co.max(axis=0)))
lo = np.min([b[0] for b in boxes], axis=0)
hi = np.max([b[1] for b in boxes], axis=0)
along_lo, along_hi = -hi[1], -lo[1]
floor, top = 0.0, hi[2]

# ---- camera: orthographic, on the body's right (-X) looking along +X, so -Y runs left→right.
# ortho_scale spans the picture's width; the floor sits LABEL_H px above the bottom edge.
scale = max(1.10 * (along_hi - along_lo), 1.08 * (top - floor) * W / (H - LABEL_H))
mpp = scale / W  # metres per pixel
cam_along = (along_lo + along_hi) / 2
cam_z = floor + (H / 2 - LABEL_H) * mpp
cam_data = bpy.data.cameras.new("side")
cam_data.type = "ORTHO"
cam_data.ortho_scale = scale
cam_data.clip_end = 50.0
cam = bpy.data.objects.new("side", cam_data)
scene.collection.objects.link(cam)
cam.location = (lo[0] - 10.0, -cam_along, cam_z)
cam.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)
scene.camera = cam


def to_px(along, z):
    return W / 2 + (along - cam_along) / mpp, H / 2 - (z - cam_z) / mpp


# ---- look: the same workbench setup as tools/render_rigged.py
skin_look(body)
scene.render.resolution_x, scene.render.resolution_y = W, H
scene.render.resolution_percentage = 100
studio_look(scene)
scene.render.film_transparent = True  # each frame on transparency, stacked onto white below
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"

# ---- render each frame, then compose with pillow
canvas = Image.new("RGBA", (W, H), (255, 255, 255, 255))
tmp = tempfile.mkdtemp()
for i, t in enumerate(TIMES):
    set_time(t)
    scene.render.filepath = os.path.join(tmp, f"frame{i}.png")
    bpy.ops.render.render(write_still=True)
    canvas.alpha_composite(Image.open(scene.render.filepath).convert("RGBA"))

draw = ImageDraw.Draw(canvas)
_, floor_y = to_px(0.0, floor)
draw.line([(0, floor_y), (W, floor_y)], fill=(150, 150, 150, 255), width=2)
try:
    font = ImageFont.truetype("DejaVuSans.ttf", 26)
except OSError:
    font = ImageFont.load_default()
for t, (blo, bhi) in zip(TIMES, boxes):
    x, _ = to_px((-bhi[1] - blo[1]) / 2, floor)  # centred under the pose
    draw.text((x, floor_y + LABEL_H / 2), f"t = {t:.2f} s", fill=(60, 60, 60, 255), font=font, anchor="mm")
draw.text((20, floor_y + LABEL_H / 2), "walking (glTF +Z) →", fill=(140, 140, 140, 255), font=font, anchor="lm")

os.makedirs(os.path.dirname(os.path.abspath(OUT)), exist_ok=True)
canvas.convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(OUT, optimize=True)
print("wrote", OUT, "| lowest point per frame (m):", [round(float(b[0][2]), 3) for b in boxes],
      f"| the front-most point moves {boxes[0][0][1] - boxes[-1][0][1]:.2f} m")
