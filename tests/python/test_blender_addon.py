"""The Blender add-on (blender_addon/), driven headless through PyPI bpy.

The add-on zip is built here with blender_addon/build_zip.py and installed twice, once
as an extension and once as a classic add-on; every test that needs the add-on runs
under both. Each test starts from an empty scene and points the add-on's binary
preference at the release binary (the `slicerig_bin` fixture).

Samples: samples/scan.ply and samples/mesh.obj, or while those do not exist yet the
shared male_apose_scan.ply and male_apose.obj (copied into a temporary folder).
"""

from __future__ import annotations

import ast
import importlib.util
import math
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import bpy  # first: it puts addon_utils and mathutils on the path
import addon_utils  # noqa: E402
import mathutils  # noqa: E402
import numpy as np
import pytest
import trimesh

ADDON_SRC = Path(__file__).resolve().parents[2] / "blender_addon"
MODULES = {"extension": "bl_ext.user_default.slicerig", "legacy": "slicerig"}

# glTF (+Y up, +Z front) to Blender (+Z up, -Y front).
GLTF_TO_BLENDER = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])

BLENDER_CHAINS = [
    ["hips", "spine", "chest", "upper_chest", "neck", "head"],
    ["upper_chest", "shoulder.L", "upper_arm.L", "forearm.L", "hand.L"],
    ["upper_chest", "shoulder.R", "upper_arm.R", "forearm.R", "hand.R"],
    ["hips", "thigh.L", "shin.L", "foot.L", "toe.L"],
    ["hips", "thigh.R", "shin.R", "foot.R", "toe.R"],
]
# (root, upper arm, forearm, hand) of the left arm for the other presets.
LEFT_ARM = {
    "vrm": ("hips", "leftUpperArm", "leftLowerArm", "leftHand"),
    "mixamo": ("Hips", "LeftArm", "LeftForeArm", "LeftHand"),
    "mixamo-prefix": ("mixamorig:Hips", "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand"),
}


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def samples(project_root, tmp_path_factory) -> dict[str, Path]:
    own = project_root / "samples"
    if (own / "scan.ply").is_file() and (own / "mesh.obj").is_file():
        return {"scan": own / "scan.ply", "mesh": own / "mesh.obj"}
    shared = project_root.parent / "shared" / "data" / "humans"
    pairs = {"scan": shared / "male_apose_scan.ply", "mesh": shared / "male_apose.obj"}
    if not all(p.is_file() for p in pairs.values()):
        pytest.skip("neither samples/scan.ply + samples/mesh.obj nor the shared male_apose files exist")
    tmp = tmp_path_factory.mktemp("samples")
    out = {"scan": tmp / "scan.ply", "mesh": tmp / "mesh.obj"}
    for key in pairs:
        shutil.copyfile(pairs[key], out[key])
    return out


def _load_build_zip():
    spec = importlib.util.spec_from_file_location("slicerig_build_zip", ADDON_SRC / "build_zip.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def addon_zip(tmp_path_factory) -> Path:
    return _load_build_zip().build(tmp_path_factory.mktemp("zip") / "slicerig-addon.zip")


def _user_default_repo_index() -> int:
    repos = [r.module for r in bpy.context.preferences.extensions.repos]
    return repos.index("user_default")


def _install(kind: str, zip_path: Path) -> str:
    module = MODULES[kind]
    if kind == "extension":
        result = bpy.ops.extensions.package_install_files(
            filepath=str(zip_path), repo="user_default", enable_on_install=True
        )
        assert result == {"FINISHED"}
    else:
        assert bpy.ops.preferences.addon_install(filepath=str(zip_path), overwrite=True) == {"FINISHED"}
        addon_utils.enable(module, default_set=True, handle_error=None)
    assert module in bpy.context.preferences.addons, f"{module} is not enabled"
    return module


def _uninstall(kind: str, module: str) -> None:
    addon_utils.disable(module, default_set=True, handle_error=None)
    if kind == "extension":
        bpy.ops.extensions.package_uninstall(repo_index=_user_default_repo_index(), pkg_id="slicerig")
    else:
        # preferences.addon_remove needs a UI area headless; remove what addon_install made.
        shutil.rmtree(Path(bpy.utils.user_resource("SCRIPTS")) / "addons" / "slicerig", ignore_errors=True)


@pytest.fixture(scope="module", params=["extension", "legacy"])
def addon(request, addon_zip, slicerig_bin):
    """The add-on installed from the zip (as `param`) and enabled; yields its module name."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    for other_kind, other in MODULES.items():  # a leftover from an aborted run
        if other in bpy.context.preferences.addons:
            _uninstall(other_kind, other)
    module = _install(request.param, addon_zip)
    bpy.context.preferences.addons[module].preferences.binary_path = str(slicerig_bin)
    yield module
    _uninstall(request.param, module)
    assert module not in bpy.context.preferences.addons


@pytest.fixture
def scene(addon, slicerig_bin):
    """An empty scene with the add-on enabled and its binary preference set."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    bpy.context.preferences.addons[addon].preferences.binary_path = str(slicerig_bin)
    return bpy.context.scene


# ---------------------------------------------------------------- helpers


def world_positions(obj, evaluated: bool = True) -> np.ndarray:
    """World-space vertex positions of `obj` (deformed by its modifiers when evaluated)."""
    if evaluated:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        ev = obj.evaluated_get(depsgraph)
        mesh = ev.to_mesh()
        matrix = np.array(ev.matrix_world)
    else:
        mesh, matrix = obj.data, np.array(obj.matrix_world)
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    if evaluated:
        ev.to_mesh_clear()
    return co.reshape(-1, 3).astype(np.float64) @ matrix[:3, :3].T + matrix[:3, 3]


def bone_world(arm, name: str) -> tuple[np.ndarray, np.ndarray]:
    bone = arm.data.bones[name]
    m = np.array(arm.matrix_world)
    head = m[:3, :3] @ np.array(bone.head_local) + m[:3, 3]
    tail = m[:3, :3] @ np.array(bone.tail_local) + m[:3, 3]
    return head, tail


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip((points - a) @ ab / max(ab @ ab, 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def group_counts(obj) -> dict[str, int]:
    counts = np.zeros(len(obj.vertex_groups), np.int64)
    for v in obj.data.vertices:
        for g in v.groups:
            if g.weight > 0.0:
                counts[g.group] += 1
    return {vg.name: int(counts[vg.index]) for vg in obj.vertex_groups}


def armature_modifier(obj):
    mods = [m for m in obj.modifiers if m.type == "ARMATURE"]
    assert len(mods) == 1, [m.type for m in obj.modifiers]
    return mods[0]


def check_hierarchy(arm, chains) -> None:
    bones = arm.data.bones
    roots = [b.name for b in bones if b.parent is None]
    assert roots == [chains[0][0]], roots
    for chain in chains:
        for parent, child in zip(chain, chain[1:]):
            assert child in bones, (child, list(bones.keys()))
            assert bones[child].parent is not None and bones[child].parent.name == parent, child
    # Chains are connected below their branch point: head on the parent's tail.
    for chain in chains:
        for child in chain[2:]:
            bone = bones[child]
            assert bone.use_connect, child
            assert (bone.head_local - bone.parent.tail_local).length < 1e-5, child


def check_weights(arm, body) -> None:
    assert armature_modifier(body).object == arm
    counts = group_counts(body)
    deforming = [b.name for b in arm.data.bones if b.use_deform]
    assert len(deforming) == len(arm.data.bones) >= 15
    empty = [name for name in deforming if counts.get(name, 0) == 0]
    assert not empty, f"deforming bones without weighted vertices: {empty}"


def check_rig_sits_on(arm, body, up: np.ndarray) -> None:
    """Joints inside the body's bounds, hips 40-65 % up from the feet (along `up`)."""
    pts = world_positions(body)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = 0.02 * np.linalg.norm(hi - lo)
    for bone in arm.data.bones:
        for p in bone_world(arm, bone.name):
            assert np.all(p >= lo - margin) and np.all(p <= hi + margin), (bone.name, p, lo, hi)
    heights = pts @ up
    root = [b for b in arm.data.bones if b.parent is None][0]
    hips = bone_world(arm, root.name)[0] @ up
    frac = (hips - heights.min()) / (heights.max() - heights.min())
    assert 0.40 <= frac <= 0.65, f"hips at {frac:.1%} of the height"


def check_left_forearm_pose(arm, body, forearm: str, hand_l: str, hand_r: str) -> None:
    """Bending the left forearm moves the left hand's vertices and not the right hand's."""
    rest = world_positions(body)
    hl = segment_distance(rest, *bone_world(arm, hand_l))
    hr = segment_distance(rest, *bone_world(arm, hand_r))
    reach = 0.04 * np.ptp(rest, axis=0).max()  # ~7 cm on a 1.75 m body
    left = np.nonzero(hl < reach)[0]
    right = np.nonzero(hr < reach)[0]
    assert len(left) > 20 and len(right) > 20, (len(left), len(right))

    pb = arm.pose.bones[forearm]
    pb.rotation_mode = "QUATERNION"
    pb.rotation_quaternion = mathutils.Quaternion((1.0, 0.0, 0.0), math.radians(60.0))
    try:
        posed = world_positions(body)
    finally:
        pb.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    moved = np.linalg.norm(posed - rest, axis=1)
    assert np.median(moved[left]) > 0.03, f"left hand moved only {np.median(moved[left]):.4f}"
    assert moved[right].max() < 1e-5, f"right hand moved by {moved[right].max():.2e}"
    assert np.allclose(world_positions(body), rest, atol=1e-5), "rest pose not restored"


def run_cli(slicerig_bin: Path, scan: Path, out: Path, *args: str) -> Path:
    glb = out / f"{scan.stem}.glb"
    proc = subprocess.run(
        [str(slicerig_bin), "rig", str(scan), "-o", str(glb), "--force", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    return glb


# ---------------------------------------------------------------- tests without bpy state


def test_zip_installs_both_ways(addon_zip):
    """One folder with a valid manifest and a bl_info of the same version."""
    with zipfile.ZipFile(addon_zip) as zf:
        names = zf.namelist()
        manifest = tomllib.loads(zf.read("slicerig/blender_manifest.toml").decode())
        init = zf.read("slicerig/__init__.py").decode()
    assert all(n.startswith("slicerig/") for n in names), names
    assert "slicerig/build_zip.py" not in names
    assert manifest["id"] == "slicerig" and manifest["type"] == "add-on"
    assert tuple(int(x) for x in manifest["blender_version_min"].split(".")) >= (4, 2, 0)
    bl_info = next(
        ast.literal_eval(node.value)
        for node in ast.parse(init).body
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "bl_info"
    )
    assert ".".join(map(str, bl_info["version"])) == manifest["version"]
    assert bl_info["blender"] >= (4, 2, 0)

    # Blender's own extension validator (what `blender --command extension validate` runs).
    cli = Path(bpy.utils.system_resource("SCRIPTS")) / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    proc = subprocess.run([sys.executable, str(cli), "validate", str(addon_zip)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


# ---------------------------------------------------------------- tests of the installed add-on


def test_menus_and_preference(scene, addon):
    assert hasattr(bpy.ops.import_scene, "slicerig_scan")
    assert hasattr(bpy.ops.object, "slicerig_auto_rig")
    prefs = bpy.context.preferences.addons[addon].preferences
    assert hasattr(prefs, "binary_path")
    draw_funcs = [f.__name__ for f in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()]
    assert "menu_import" in draw_funcs
    assert "menu_object" in [f.__name__ for f in bpy.types.VIEW3D_MT_object._dyn_ui_initialize()]


def test_missing_binary_is_reported(scene, addon, samples, tmp_path):
    prefs = bpy.context.preferences.addons[addon].preferences
    prefs.binary_path = str(tmp_path / "no-such-slicerig")
    with pytest.raises(RuntimeError) as err:
        bpy.ops.import_scene.slicerig_scan(filepath=str(samples["mesh"]))
    assert "slicerig program not found" in str(err.value)
    assert "Traceback" not in str(err.value)
    assert len(bpy.data.objects) == 0


def test_binary_next_to_the_addon(scene, addon, samples, slicerig_bin, monkeypatch):
    """No preference, not on PATH: the copy beside the add-on is used (and made executable)."""
    here = Path(sys.modules[addon].__file__).parent
    copy = here / "slicerig"
    shutil.copyfile(slicerig_bin, copy)  # copyfile drops the executable bit, like unzipping
    try:
        bpy.context.preferences.addons[addon].preferences.binary_path = ""
        monkeypatch.setenv("PATH", str(here / "no-such-dir"))
        assert sys.modules[addon + ".binary"].find("") == str(copy)
        assert os.access(copy, os.X_OK)
        assert bpy.ops.import_scene.slicerig_scan(filepath=str(samples["mesh"])) == {"FINISHED"}
    finally:
        copy.unlink()
    with pytest.raises(RuntimeError) as err:
        bpy.ops.import_scene.slicerig_scan(filepath=str(samples["mesh"]))
    assert "slicerig program not found" in str(err.value) and "PATH" in str(err.value)


def test_bad_input_is_reported(scene, tmp_path):
    bad = tmp_path / "broken.ply"
    bad.write_text("this is not a scan\n")
    with pytest.raises(RuntimeError) as err:
        bpy.ops.import_scene.slicerig_scan(filepath=str(bad))
    message = str(err.value)
    assert "Traceback" not in message
    assert message.startswith("Error: slicerig: ") and "broken.ply" in message, message
    assert len(bpy.data.objects) == 0

    # An object the binary rejects: three vertices are not a body.
    mesh = bpy.data.meshes.new("Speck")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("Speck", mesh)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    with pytest.raises(RuntimeError) as err:
        bpy.ops.object.slicerig_auto_rig()
    message = str(err.value)
    assert "Traceback" not in message and "slicerig" in message, message
    assert "object 'Speck'" in message, message
    assert [o.name for o in bpy.data.objects] == ["Speck"] and len(obj.modifiers) == 0


def test_import_scan(scene, samples, slicerig_bin, tmp_path):
    """File > Import on the scan: blender names, exact bones, weights, posing, placement."""
    scan = samples["scan"]
    assert bpy.ops.import_scene.slicerig_scan(filepath=str(scan), naming="blender") == {"FINISHED"}
    arm = bpy.data.objects[f"{scan.stem}_rig"]
    body = bpy.data.objects[scan.stem]
    assert arm.type == "ARMATURE" and body.type == "MESH" and body.parent == arm

    check_hierarchy(arm, BLENDER_CHAINS)
    check_weights(arm, body)
    check_rig_sits_on(arm, body, up=np.array([0.0, 0.0, 1.0]))
    assert abs(world_positions(body)[:, 2].min()) < 0.02, "feet not on the ground"
    check_left_forearm_pose(arm, body, "forearm.L", "hand.L", "hand.R")

    # The bones are slicerig's joints, converted to Blender's axes: the same heads and
    # tails, and the same local frames (bone +Y towards the child, rolls alike).
    glb = run_cli(slicerig_bin, scan, tmp_path, "--naming", "blender")
    tm_scene = trimesh.load(str(glb), force="scene")
    (cloud,) = tm_scene.geometry.values()
    assert len(cloud.vertices) == len(body.data.vertices)
    for bone in arm.data.bones:
        joint, _ = tm_scene.graph.get(frame_to=bone.name)
        rest = np.array(arm.matrix_world) @ np.array(bone.matrix_local)
        assert np.allclose(rest[:3, 3], GLTF_TO_BLENDER @ joint[:3, 3], atol=1e-4), bone.name
        assert np.allclose(rest[:3, :3], GLTF_TO_BLENDER @ joint[:3, :3], atol=1e-3), bone.name
    # Left is the body's left: +X in Blender's front view.
    assert bone_world(arm, "hand.L")[0][0] > 0.1 and bone_world(arm, "hand.R")[0][0] < -0.1


def _import_obj(path: Path):
    assert bpy.ops.wm.obj_import(filepath=str(path)) == {"FINISHED"}
    (obj,) = [o for o in bpy.data.objects if o.type == "MESH"]
    return obj


def test_auto_rig_object_in_place(scene, samples):
    """Object > Auto-Rig on a moved, turned mesh: the rig lands on it, weights by index."""
    obj = _import_obj(samples["mesh"])
    n = len(obj.data.vertices)
    # The OBJ importer turns Y-up into Z-up with the object's rotation; move and turn on top.
    turn = mathutils.Matrix.Rotation(math.radians(90.0), 4, "Z")
    obj.matrix_world = mathutils.Matrix.Translation((1.5, -2.0, 0.3)) @ turn @ obj.matrix_world
    bpy.context.view_layer.update()
    before = world_positions(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)

    assert bpy.ops.object.slicerig_auto_rig(naming="blender") == {"FINISHED"}
    arm = bpy.data.objects[f"{obj.name}_rig"]
    assert len(obj.data.vertices) == n
    assert armature_modifier(obj) == obj.modifiers[0]
    # In place: the rest pose leaves every vertex where it was.
    assert np.allclose(world_positions(obj), before, atol=1e-5)

    check_hierarchy(arm, BLENDER_CHAINS)
    check_weights(arm, obj)
    check_rig_sits_on(arm, obj, up=np.array([0.0, 0.0, 1.0]))
    check_left_forearm_pose(arm, obj, "forearm.L", "hand.L", "hand.R")

    # Body's left is the object's local +X (the OBJ faces +Z, Blender's import faces -Y).
    to_local = np.linalg.inv(np.array(obj.matrix_world))
    for side, sign in (("L", 1.0), ("R", -1.0)):
        head = bone_world(arm, f"hand.{side}")[0]
        assert sign * (to_local[:3, :3] @ head + to_local[:3, 3])[0] > 0.1, side

    # Vertex groups by index: the vertices weighted most to hand.L are those near that bone.
    weights = np.zeros((n, len(obj.vertex_groups)))
    for v in obj.data.vertices:
        for g in v.groups:
            weights[v.index, g.group] = g.weight
    hand = obj.vertex_groups["hand.L"].index
    owned = np.nonzero(weights.argmax(axis=1) == hand)[0]
    near = segment_distance(before[owned], *bone_world(arm, "hand.L"))
    assert len(owned) > 50 and np.median(near) < 0.06, (len(owned), np.median(near))


def test_auto_rig_point_cloud_object_twice(scene, samples):
    """A vertices-only object (the scan) rigs too; rigging again replaces the first rig."""
    # The scan is +Y up like the OBJ; the PLY importer's defaults would leave it lying down.
    result = bpy.ops.wm.ply_import(filepath=str(samples["scan"]), forward_axis="NEGATIVE_Z", up_axis="Y")
    assert result == {"FINISHED"}
    (obj,) = [o for o in bpy.data.objects if o.type == "MESH"]
    assert len(obj.data.polygons) == 0 and len(obj.data.vertices) > 1000
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.slicerig_auto_rig(naming="blender") == {"FINISHED"}
    first = bpy.data.objects[f"{obj.name}_rig"]
    assert obj.parent == first
    before = world_positions(obj)
    assert bpy.ops.object.slicerig_auto_rig(naming="blender") == {"FINISHED"}
    (second,) = [o for o in bpy.data.objects if o.type == "ARMATURE" and o != first]
    assert obj.parent == second and armature_modifier(obj).object == second
    assert len(obj.vertex_groups) == len(second.data.bones)
    assert np.allclose(world_positions(obj), before, atol=1e-5)
    check_hierarchy(second, BLENDER_CHAINS)
    check_weights(second, obj)
    check_rig_sits_on(second, obj, up=np.array([0.0, 0.0, 1.0]))
    check_left_forearm_pose(second, obj, "forearm.L", "hand.L", "hand.R")


@pytest.mark.parametrize("naming", sorted(LEFT_ARM))
def test_naming_presets(scene, samples, naming):
    obj = _import_obj(samples["mesh"])
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.slicerig_auto_rig(naming=naming, layers=48) == {"FINISHED"}
    arm = bpy.data.objects[f"{obj.name}_rig"]
    root, upper, fore, hand = LEFT_ARM[naming]
    check_hierarchy(arm, [[root], [upper, fore, hand]])
    assert sorted(vg.name for vg in obj.vertex_groups) == sorted(b.name for b in arm.data.bones)
    check_left_forearm_pose(arm, obj, fore, hand, hand.replace("left", "right").replace("Left", "Right"))


def test_up_and_front_overrides(scene, samples):
    """Explicit axes reach the binary: the OBJ in Blender stands on +Z and faces -Y."""
    obj = _import_obj(samples["mesh"])
    bpy.context.view_layer.objects.active = obj
    result = bpy.ops.object.slicerig_auto_rig(naming="blender", up_axis="+z", front_axis="-y")
    assert result == {"FINISHED"}
    arm = bpy.data.objects[f"{obj.name}_rig"]
    check_rig_sits_on(arm, obj, up=np.array([0.0, 0.0, 1.0]))
    # Rolls follow the given front: every bone's local +Z leans towards -Y.
    for bone in arm.data.bones:
        z_axis = np.array(bone.matrix_local)[:3, 2]
        assert z_axis[1] < -0.2, (bone.name, z_axis)


def test_gltf_export_loads_in_trimesh(scene, samples, tmp_path, validator):
    obj = _import_obj(samples["mesh"])
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.slicerig_auto_rig(naming="blender") == {"FINISHED"}
    before = world_positions(obj)
    out = tmp_path / "rigged.glb"
    assert bpy.ops.export_scene.gltf(filepath=str(out), export_format="GLB") == {"FINISHED"}

    loaded = trimesh.load(str(out), force="scene")
    meshes = list(loaded.geometry.values())
    assert len(meshes) == 1
    bounds = loaded.bounds  # glTF axes: Blender (x, y, z) is glTF (x, z, -y)
    expected = before @ GLTF_TO_BLENDER  # C is orthogonal: C^-1 = C^T
    assert np.allclose(bounds, [expected.min(axis=0), expected.max(axis=0)], atol=1e-3)
    (report,) = validator(out)
    assert report["errors"] == 0, report["messages"]


def test_import_with_a_motion_clip_carries_the_action(scene, samples, slicerig_bin, project_root, tmp_path):
    """The import dialog's Motion option: the armature gets the clip as an action, and at a
    frame the hand is where three.js puts it when it plays the same glb."""
    import json

    clip = project_root.parent / "shared" / "motion" / "cmu_131_01_walk.bvh"
    if not clip.is_file():
        pytest.skip(f"{clip} is absent")
    mesh = samples["mesh"]
    result = bpy.ops.import_scene.slicerig_scan(filepath=str(mesh), naming="blender", motion_path=str(clip))
    assert result == {"FINISHED"}
    arm = bpy.data.objects[f"{mesh.stem}_rig"]
    assert arm.animation_data is not None and arm.animation_data.action is not None
    fps = scene.render.fps / scene.render.fps_base
    assert scene.frame_end == pytest.approx(1 + 994 / 120 * fps, abs=1.0)

    def hand(frame: int) -> np.ndarray:
        scene.frame_set(frame)
        return np.array(arm.matrix_world @ arm.pose.bones["hand.L"].head)

    assert np.linalg.norm(hand(30) - hand(1)) > 0.02, "the left hand does not move"
    # The same glb played by three.js at frame 30's time, in Blender's axes.
    glb = run_cli(slicerig_bin, mesh, tmp_path, "--naming", "blender", "--motion", str(clip))
    t = 29 / fps
    p = subprocess.run(["node", str(project_root / "tools" / "node" / "motion_check.mjs"), str(glb), str(t)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    three = np.array(json.loads(p.stdout)["samples"][0]["bones"]["handL"])
    assert np.allclose(hand(30), GLTF_TO_BLENDER @ three, atol=0.01), (hand(30), GLTF_TO_BLENDER @ three)
