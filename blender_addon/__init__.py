"""slicerig for Blender: import a human scan auto-rigged, or auto-rig a mesh in the scene.

The rigging itself is done by the slicerig command-line program; this add-on exports the
geometry, runs it, and builds the armature (from the skeleton JSON it writes) and the
vertex groups (from the skin weights of the glb it writes).

Works as a Blender 4.2+ extension (blender_manifest.toml) and as a classic add-on
(bl_info below).
"""

from __future__ import annotations

bl_info = {
    "name": "slicerig Auto-Rig",
    "author": "slicerig developers",
    "version": (0, 1, 0),
    "blender": (4, 2, 0),
    "location": "File > Import > Scanned Human; Object > Auto-Rig Scanned Human",
    "description": "Rig scanned humans with the slicerig command-line tool",
    "category": "Import-Export",
}

import os
import tempfile
import traceback

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import binary, build
from .binary import SlicerigError
from .glb import Glb, GlbError, SkinnedMesh, first_animation

ADDON_ID = __package__

SCAN_EXTENSIONS = (".ply", ".obj", ".glb", ".gltf", ".xyz", ".pts", ".csv", ".txt")

NAMING_ITEMS = [
    ("blender", "Blender", "Blender style: hips, spine, upper_arm.L, forearm.L, hand.L (mirrors with X-Axis Mirror)"),
    ("vrm", "VRM", "VRM 1.0 humanoid bone names: hips, leftUpperArm, leftLowerArm, leftHand"),
    ("mixamo", "Mixamo", "Mixamo names without prefix: Hips, LeftArm, LeftForeArm, LeftHand"),
    ("mixamo-prefix", "Mixamo (mixamorig:)", "Mixamo names with prefix: mixamorig:Hips, mixamorig:LeftArm"),
]

_AXES = [("+x", "+X"), ("-x", "-X"), ("+y", "+Y"), ("-y", "-Y"), ("+z", "+Z"), ("-z", "-Z")]
UP_ITEMS = [("auto", "Auto", "Let slicerig find the body's up direction")] + [
    (key, label, f"The body's head points along {label}") for key, label in _AXES
]
FRONT_ITEMS = [("auto", "Auto", "Let slicerig find the direction the body faces")] + [
    (key, label, f"The body faces {label}") for key, label in _AXES
]


def addon_prefs(context):
    addon = context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon is not None else None


def find_program(context) -> str:
    prefs = addon_prefs(context)
    return binary.find(prefs.binary_path if prefs is not None else "")


class SLICERIG_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    binary_path: StringProperty(
        name="slicerig Program",
        description="Path to the slicerig executable. Empty: look on PATH, then next to the add-on",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "binary_path")
        try:
            found = binary.find(self.binary_path)
            layout.label(text=f"Using {found}", icon="CHECKMARK")
        except SlicerigError as exc:
            layout.label(text=str(exc), icon="ERROR")


class RigOptions:
    """The options both actions share (slicerig rig flags)."""

    naming: EnumProperty(name="Bone Names", items=NAMING_ITEMS, default="blender")
    up_axis: EnumProperty(
        name="Up",
        items=UP_ITEMS,
        default="auto",
        description="Override the guessed up direction of the body, in the scan's coordinates",
    )
    front_axis: EnumProperty(
        name="Front",
        items=FRONT_ITEMS,
        default="auto",
        description="Override the guessed facing direction of the body, in the scan's coordinates",
    )
    layers: IntProperty(
        name="Slices",
        description="Slices across the body's extent; more follow thin limbs better but take longer",
        default=64,
        min=8,
        max=1024,
        soft_min=16,
        soft_max=256,
    )

    motion_path: StringProperty(
        name="Motion",
        description="A motion capture clip (.bvh) to retarget onto the rig: the armature gets it as an action",
        subtype="FILE_PATH",
        default="",
    )

    def rig_args(self) -> list[str]:
        args = ["--naming", self.naming, "--layers", str(self.layers), "--force"]
        if self.motion_path:
            args += ["--motion", bpy.path.abspath(self.motion_path)]
        if self.up_axis != "auto":
            args += ["--up", self.up_axis]
        if self.front_axis != "auto":
            args += ["--front", self.front_axis]
        return args

    def draw_options(self, layout):
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(self, "naming")
        layout.prop(self, "up_axis")
        layout.prop(self, "front_axis")
        layout.prop(self, "layers")
        layout.prop(self, "motion_path")


class _Progress:
    """window_manager progress in [0, 1], safe to use headless."""

    def __init__(self, context):
        self.wm = context.window_manager

    def __enter__(self):
        self.wm.progress_begin(0.0, 1.0)
        return self

    def __call__(self, value: float):
        self.wm.progress_update(min(max(value, 0.0), 1.0))

    def __exit__(self, *exc):
        self.wm.progress_end()
        return False


def _run_rig(context, input_path, out_dir, stem, args, progress, frame):
    program = find_program(context)
    glb_path = os.path.join(out_dir, f"{stem}.glb")
    json_path = os.path.join(out_dir, f"{stem}.json")
    cmd = ["rig", input_path, "-o", glb_path, "--frame", frame, "--skeleton-json", json_path, *args]
    binary.run(program, cmd, progress=progress, span=(0.1, 0.7))
    try:
        glb = Glb(glb_path)
        skinned = SkinnedMesh(glb)
        skinned.animation = first_animation(glb)
    except (GlbError, KeyError, IndexError) as exc:
        raise SlicerigError(f"slicerig: cannot read its output {glb_path}: {exc}") from None
    joints = build.load_skeleton(json_path)
    return skinned, joints


def _safe_stem(name: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip("._")
    return keep or "scan"


def _remove(objects) -> None:
    """Delete objects made by a failed run, with their data."""
    for obj in objects:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            if isinstance(data, bpy.types.Mesh):
                bpy.data.meshes.remove(data)
            elif isinstance(data, bpy.types.Armature):
                bpy.data.armatures.remove(data)


def _guarded(op, context, body):
    """Run body(); turn every failure into one operator error report."""
    try:
        return body()
    except SlicerigError as exc:
        op.report({"ERROR"}, str(exc))
    except Exception as exc:  # noqa: BLE001 - an add-on bug must not surface as a traceback
        print("slicerig add-on: unexpected error\n" + traceback.format_exc())
        op.report({"ERROR"}, f"slicerig add-on: unexpected {type(exc).__name__}: {exc} (details in the console)")
    return {"CANCELLED"}


class SLICERIG_OT_import_scan(bpy.types.Operator, ImportHelper, RigOptions):
    """Import a scanned human (mesh or point cloud) and rig it with slicerig"""

    bl_idname = "import_scene.slicerig_scan"
    bl_label = "Import Scanned Human"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".ply"
    filter_glob: StringProperty(default=";".join("*" + e for e in SCAN_EXTENSIONS), options={"HIDDEN"})

    def draw(self, context):
        self.draw_options(self.layout)

    def execute(self, context):
        return _guarded(self, context, lambda: self._execute(context))

    def _execute(self, context):
        path = bpy.path.abspath(self.filepath)
        if not os.path.isfile(path):
            raise SlicerigError(f"slicerig: {path}: no such file")
        stem = os.path.splitext(os.path.basename(path))[0] or "scan"
        if context.mode != "OBJECT" and context.active_object is not None:
            bpy.ops.object.mode_set(mode="OBJECT")
        collection = context.collection
        with _Progress(context) as progress:
            progress(0.05)
            with tempfile.TemporaryDirectory(prefix="slicerig-") as tmp:
                skinned, joints = _run_rig(context, path, tmp, _safe_stem(stem), self.rig_args(), progress, "gltf")
            progress(0.75)
            made = []
            try:
                arm = build.create_armature(context, collection, f"{stem}_rig", joints, build.GLTF_TO_BLENDER)
                made.append(arm)
                build.check_bones(arm, skinned)
                progress(0.85)
                body = build.create_mesh_object(collection, stem, skinned, build.GLTF_TO_BLENDER)
                made.append(body)
                build.assign_weights(body, skinned)
                build.attach(body, arm)
                if skinned.animation is not None:
                    build.apply_animation(arm, skinned.animation, context.scene.render.fps / context.scene.render.fps_base)
            except BaseException:
                _remove(made)
                raise
            progress(1.0)
        for obj in context.view_layer.objects:
            obj.select_set(False)
        body.select_set(True)
        arm.select_set(True)
        context.view_layer.objects.active = arm
        kind = "points" if len(skinned.triangles) == 0 else "vertices"
        self.report({"INFO"}, f"slicerig: rigged {stem}: {len(arm.data.bones)} bones, {len(skinned.positions)} {kind}")
        return {"FINISHED"}


class SLICERIG_OT_auto_rig(bpy.types.Operator, RigOptions):
    """Rig the selected mesh with slicerig: adds an armature, vertex groups and an Armature modifier"""

    bl_idname = "object.slicerig_auto_rig"
    bl_label = "Auto-Rig Scanned Human"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH" or context.mode != "OBJECT":
            cls.poll_message_set("Select a mesh object in Object Mode")
            return False
        return True

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self, title="Auto-Rig Scanned Human")

    def draw(self, context):
        self.draw_options(self.layout)

    def execute(self, context):
        return _guarded(self, context, lambda: self._execute(context))

    def _execute(self, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            raise SlicerigError("slicerig: select a mesh object first")
        if len(obj.data.vertices) == 0:
            raise SlicerigError(f"slicerig: object '{obj.name}' has no vertices")
        stem = _safe_stem(obj.name)
        with _Progress(context) as progress, tempfile.TemporaryDirectory(prefix="slicerig-") as tmp:
            progress(0.02)
            positions, triangles, evaluated = build.object_world_geometry(context, obj)
            ply_path = os.path.join(tmp, f"{stem}.ply")
            build.write_ply(ply_path, positions, triangles)
            try:
                # The object's own vertices get the vertex groups, matched by index: a
                # point cloud object stays points (no surface is built over it).
                args = [*self.rig_args(), "--surface", "points"]
                skinned, joints = _run_rig(context, ply_path, tmp, stem, args, progress, "input")
            except SlicerigError as exc:
                raise SlicerigError(str(exc).replace(ply_path, f"object '{obj.name}'")) from None
            if len(skinned.positions) != len(positions):
                raise SlicerigError(
                    f"slicerig: returned {len(skinned.positions)} vertices for the {len(positions)} of '{obj.name}'"
                )
            progress(0.75)
            collection = obj.users_collection[0] if obj.users_collection else context.collection
            arm = build.create_armature(
                context, collection, f"{obj.name}_rig", joints, build.IDENTITY, origin=obj.matrix_world.translation
            )
            try:
                build.check_bones(arm, skinned)
            except BaseException:
                _remove([arm])
                raise
            progress(0.85)
            build.assign_weights(obj, skinned)
            build.attach(obj, arm)
            if skinned.animation is not None:
                build.apply_animation(arm, skinned.animation, context.scene.render.fps / context.scene.render.fps_base)
            progress(1.0)
        context.view_layer.objects.active = obj
        obj.select_set(True)
        if not evaluated:
            self.report(
                {"WARNING"},
                "slicerig: modifiers change the vertex count, so the base mesh (without modifiers) was rigged",
            )
        self.report({"INFO"}, f"slicerig: rigged '{obj.name}' with {len(arm.data.bones)} bones ({arm.name})")
        return {"FINISHED"}


def menu_import(self, context):
    self.layout.operator(
        SLICERIG_OT_import_scan.bl_idname, text="Scanned Human, auto-rigged (.ply .obj .glb .xyz)"
    )


def menu_object(self, context):
    self.layout.separator()
    self.layout.operator(SLICERIG_OT_auto_rig.bl_idname, text="Auto-Rig Scanned Human", icon="ARMATURE_DATA")


CLASSES = (SLICERIG_AP_preferences, SLICERIG_OT_import_scan, SLICERIG_OT_auto_rig)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)
    bpy.types.VIEW3D_MT_object.append(menu_object)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(menu_object)
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
