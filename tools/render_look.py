"""The look slicerig's pictures share (tools/render_rigged.py, render_motion.py, render_vrm.py):
Blender's workbench engine with studio light, cavity and outline, a skin-coloured body, and
the body's world-space vertices for framing the camera. Imported by those scripts, which run
with the project's venv Python (bpy)."""

import bpy
import numpy as np

SKIN = (0.82, 0.74, 0.68, 1.0)


def skin_look(body):
    """A smooth, skin-coloured body (its first material recoloured, or a new one)."""
    mat = body.data.materials[0] if body.data.materials else bpy.data.materials.new("skin")
    if not body.data.materials:
        body.data.materials.append(mat)
    mat.diffuse_color = SKIN
    body.data.shade_smooth()


def studio_look(scene):
    """Workbench, studio light, material colours, cavity, a dark outline, 16× anti-aliasing."""
    scene.render.engine = "BLENDER_WORKBENCH"
    sh = scene.display.shading
    sh.light = "STUDIO"
    sh.color_type = "MATERIAL"
    sh.show_cavity = True
    sh.cavity_type = "WORLD"
    sh.show_object_outline = True
    sh.object_outline_color = (0.15, 0.15, 0.15)
    sh.show_specular_highlight = True
    scene.display.render_aa = "16"
    scene.view_settings.view_transform = "Standard"


def white_world(scene):
    world = bpy.data.worlds.new("bg")
    world.color = (1.0, 1.0, 1.0)
    scene.world = world


def world_vertices(obj):
    """World-space vertices of `obj` as evaluated now (deformed by its armature)."""
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = ev.to_mesh()
    co = np.empty(3 * len(me.vertices))
    me.vertices.foreach_get("co", co)
    ev.to_mesh_clear()
    m = np.array(ev.matrix_world)
    return co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
