"""Turning slicerig's output (a skinned glb and the skeleton JSON) into Blender data."""

from __future__ import annotations

import json

import bpy
import numpy as np
from mathutils import Vector

from .binary import SlicerigError
from .glb import MODE_POINTS, SkinnedMesh

# glTF is +Y up, +Z front; Blender is +Z up, -Y front: (x, y, z) -> (x, -z, y).
GLTF_TO_BLENDER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
IDENTITY = np.eye(3)

MODIFIER_NAME = "slicerig"


# ---------------------------------------------------------------- exporting an object


def object_world_geometry(context, obj):
    """World-space vertex positions and triangles of `obj`, in its own vertex order.

    Uses the evaluated mesh (modifiers, shape keys) when it keeps the vertex count,
    else the base mesh, so that indices always match `obj.data.vertices`.
    Returns (positions (n, 3) float64, triangles (m, 3) int32, used_evaluated).
    """
    n = len(obj.data.vertices)
    depsgraph = context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    used_evaluated = True
    try:
        if len(mesh.vertices) != n:
            used_evaluated = False
            evaluated.to_mesh_clear()
            mesh = obj.data
        co = np.empty(n * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
        mesh.calc_loop_triangles()
        tris = np.empty(len(mesh.loop_triangles) * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", tris)
    finally:
        if used_evaluated:
            evaluated.to_mesh_clear()
    world = np.array(obj.matrix_world)
    pos = co.reshape(-1, 3).astype(np.float64) @ world[:3, :3].T + world[:3, 3]
    return pos, tris.reshape(-1, 3), used_evaluated


def write_ply(path: str, positions: np.ndarray, triangles: np.ndarray) -> None:
    """A binary little-endian PLY with float vertices and (optional) triangle faces."""
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by the slicerig Blender add-on",
        f"element vertex {len(positions)}",
        "property float x",
        "property float y",
        "property float z",
    ]
    if len(triangles):
        header += [f"element face {len(triangles)}", "property list uchar int vertex_indices"]
    header.append("end_header")
    with open(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(np.ascontiguousarray(positions, dtype="<f4").tobytes())
        if len(triangles):
            faces = np.zeros(len(triangles), dtype=[("n", "u1"), ("v", "<i4", (3,))])
            faces["n"] = 3
            faces["v"] = triangles
            fh.write(faces.tobytes())


# ---------------------------------------------------------------- skeleton


def load_skeleton(path: str) -> list[dict]:
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    joints = doc.get("joints") or []
    if not joints:
        raise SlicerigError("slicerig: the skeleton JSON has no joints")
    return joints


def _vec(values, transform) -> Vector:
    return Vector((transform @ np.asarray(values, dtype=np.float64)).tolist())


def create_armature(context, collection, name: str, joints: list[dict], transform, origin=None):
    """An armature object whose bones go from each joint's head to its tail.

    `transform` maps the JSON's coordinates to Blender world space; `origin` (world) is
    where the armature object is placed (bones keep their world positions). Bones whose
    head is their parent's tail are connected; every bone's roll puts its local +Z
    towards the joint's roll_reference (the body's front), as in slicerig's glb.
    """
    origin = Vector(origin) if origin is not None else Vector((0.0, 0.0, 0.0))
    data = bpy.data.armatures.new(name)
    data.display_type = "OCTAHEDRAL"
    arm = bpy.data.objects.new(name, data)
    arm.location = origin
    arm.show_in_front = True
    collection.objects.link(arm)

    view_layer = context.view_layer
    previous_active = view_layer.objects.active
    if context.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    view_layer.objects.active = arm
    arm.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        edit = {}
        for j in joints:
            head = _vec(j["head"], transform) - origin
            tail = _vec(j["tail"], transform) - origin
            if (tail - head).length < 1e-6:
                tail = head + Vector((0.0, 0.0, 1e-3))  # Blender deletes zero-length bones
            bone = data.edit_bones.new(j["name"])
            bone.head, bone.tail = head, tail
            edit[j["name"]] = bone
        for j in joints:
            parent = j.get("parent")
            if parent is None:
                continue
            if parent not in edit:
                raise SlicerigError(f"slicerig: joint '{j['name']}' has an unknown parent '{parent}'")
            bone, up = edit[j["name"]], edit[parent]
            bone.parent = up
            if (bone.head - up.tail).length <= 1e-6 * max(1.0, up.length):
                bone.use_connect = True
        for j in joints:
            ref = j.get("roll_reference")
            if ref is not None:
                edit[j["name"]].align_roll(_vec(ref, transform))
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
        arm.select_set(False)
        view_layer.objects.active = previous_active
    return arm


# ---------------------------------------------------------------- weights and mesh


def check_bones(arm, skinned: SkinnedMesh) -> None:
    missing = [n for n in skinned.joint_names if n not in arm.data.bones]
    if missing:
        raise SlicerigError(f"slicerig: skin joints missing from the skeleton JSON: {', '.join(missing)}")


def assign_weights(obj, skinned: SkinnedMesh) -> int:
    """One vertex group per skin joint, filled from the glb's JOINTS/WEIGHTS by index.

    Replaces groups of the same names. Returns the number of groups with weights.
    """
    filled = 0
    for name, rows, weights in skinned.groups():
        old = obj.vertex_groups.get(name)
        if old is not None:
            obj.vertex_groups.remove(old)
        group = obj.vertex_groups.new(name=name)
        if len(rows) == 0:
            continue
        filled += 1
        # One add() call per distinct weight value (many vertices share 1.0).
        values, inverse = np.unique(weights, return_inverse=True)
        order = np.argsort(inverse, kind="stable")
        bounds = np.searchsorted(inverse[order], np.arange(len(values) + 1))
        for k, value in enumerate(values):
            idx = rows[order[bounds[k] : bounds[k + 1]]]
            group.add(idx.tolist(), float(value), "REPLACE")
    return filled


def attach(obj, arm) -> None:
    """Armature modifier first in the stack, and `obj` parented to `arm` in place.

    A previous slicerig rig of `obj` (our modifier, and its armature as parent) is
    replaced; the old armature object itself is left in the scene.
    """
    old_rigs = set()
    for mod in list(obj.modifiers):
        if mod.type == "ARMATURE" and mod.name.startswith(MODIFIER_NAME):
            if mod.object is not None:
                old_rigs.add(mod.object.name)
            obj.modifiers.remove(mod)
    if obj.parent is not None and obj.parent.name in old_rigs:
        world = obj.matrix_world.copy()
        obj.parent = None
        obj.matrix_world = world
    mod = obj.modifiers.new(MODIFIER_NAME, "ARMATURE")
    mod.object = arm
    mod.use_vertex_groups = True
    mod.use_deform_preserve_volume = False
    if len(obj.modifiers) > 1:
        obj.modifiers.move(len(obj.modifiers) - 1, 0)
    if obj.parent is None:
        world = obj.matrix_world.copy()
        obj.parent = arm
        obj.matrix_parent_inverse = arm.matrix_world.inverted()
        obj.matrix_world = world


def create_mesh_object(collection, name: str, skinned: SkinnedMesh, transform):
    """A mesh object from the glb's positions and triangles (or bare points)."""
    mesh = bpy.data.meshes.new(name)
    pos = skinned.positions @ transform.T
    mesh.vertices.add(len(pos))
    mesh.vertices.foreach_set("co", pos.astype(np.float32).ravel())
    if skinned.mode != MODE_POINTS and len(skinned.triangles):
        tris = skinned.triangles.astype(np.int32)
        mesh.loops.add(tris.size)
        mesh.loops.foreach_set("vertex_index", tris.ravel())
        mesh.polygons.add(len(tris))
        mesh.polygons.foreach_set("loop_start", np.arange(0, tris.size, 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    if len(mesh.polygons):
        mesh.shade_smooth()
    material = bpy.data.materials.new(f"{name}_skin")
    material.diffuse_color = skinned.base_color
    tree = material.node_tree
    if tree is not None:
        bsdf = tree.nodes.get("Principled BSDF")
        if bsdf is not None:
            bsdf.inputs["Base Color"].default_value = skinned.base_color
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (n, 4) wxyz quaternions."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=1,
    )


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates the (n, 3) vectors v by the unit wxyz quaternion q."""
    w, u = q[0], q[1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def apply_animation(arm, anim: dict, fps: float) -> None:
    """The glb's animation as an action on the armature: each bone's pose is its node's
    animated local rotation relative to the node's rest (slicerig's bones keep the nodes'
    local frames), the hips' location its travel in its own rest frame."""
    action = bpy.data.actions.new(f"{arm.name}|{anim['name']}")
    arm.animation_data_create()
    arm.animation_data.action = action
    frames = 1.0 + np.asarray(anim["times"], dtype=np.float64) * fps
    for name, track in anim["tracks"].items():
        pose_bone = arm.pose.bones.get(name)
        if pose_bone is None:
            continue
        rest_xyzw, rest_t = anim["rest"][name]
        rest_inv = np.array([rest_xyzw[3], -rest_xyzw[0], -rest_xyzw[1], -rest_xyzw[2]])
        values = {}
        if "rotation" in track:
            r = track["rotation"].astype(np.float64)
            wxyz = np.column_stack([r[:, 3], r[:, 0], r[:, 1], r[:, 2]])
            pose_bone.rotation_mode = "QUATERNION"
            values["rotation_quaternion"] = _quat_mul(np.repeat(rest_inv[None], len(r), 0), wxyz)
        if "translation" in track:
            delta = track["translation"].astype(np.float64) - rest_t
            values["location"] = _rotate(rest_inv, delta)
        for prop, data in values.items():
            path = f'pose.bones["{name}"].{prop}'
            for axis in range(data.shape[1]):
                curve = action.fcurve_ensure_for_datablock(arm, path, index=axis)
                curve.keyframe_points.add(len(frames))
                curve.keyframe_points.foreach_set("co", np.column_stack([frames, data[:, axis]]).ravel())
                for key in curve.keyframe_points:
                    key.interpolation = "LINEAR"
                curve.update()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, int(np.ceil(frames[-1]))
