"""Motion capture onto the rig, checked as a game engine and Blender would play it.

`slicerig rig --motion CLIP.bvh` and `slicerig animate RIG.glb CLIP.bvh` write a glb with a
glTF animation. three.js (GLTFLoader + AnimationMixer, in node) plays it; at half the clip
every limb bone points where the source clip's bone points (the clip's own forward
kinematics, computed here from the BVH text with numpy), and no skinned vertex sinks below
the floor. Blender imports it with the action and, at frame 30, the left hand has moved.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

# rig bone → its child (VRM names), and the CMU joints that span the same bone.
CMU_BONES = {
    ("leftUpperArm", "leftLowerArm"): ("LeftShoulder", "LeftElbow"),
    ("leftLowerArm", "leftHand"): ("LeftElbow", "LeftWrist"),
    ("rightUpperArm", "rightLowerArm"): ("RightShoulder", "RightElbow"),
    ("rightLowerArm", "rightHand"): ("RightElbow", "RightWrist"),
    ("leftUpperLeg", "leftLowerLeg"): ("LeftHip", "LeftKnee"),
    ("leftLowerLeg", "leftFoot"): ("LeftKnee", "LeftAnkle"),
    ("rightUpperLeg", "rightLowerLeg"): ("RightHip", "RightKnee"),
    ("rightLowerLeg", "rightFoot"): ("RightKnee", "RightAnkle"),
    ("leftFoot", "leftToes"): ("LeftAnkle", "LeftToe"),
    ("rightFoot", "rightToes"): ("RightAnkle", "RightToe"),
    ("neck", "head"): ("Neck", "Head"),
}


def _rot(axis: str, deg: float) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    if axis == "X":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "Y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def read_bvh(path: Path):
    """Joints (name, parent, offset, channels), frame time and the frames' numbers."""
    words = path.read_text().split()
    i, joints, stack = 0, [], []
    while words[i] != "MOTION":
        w = words[i]
        if w in ("ROOT", "JOINT", "End"):
            name = words[i + 1] if w != "End" else joints[stack[-1]]["name"] + "_end"
            joints.append({"name": name, "parent": stack[-1] if stack else None, "channels": []})
            i += 2
        elif w == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif w == "}":
            stack.pop()
            i += 1
        elif w == "OFFSET":
            joints[-1]["offset"] = np.array([float(x) for x in words[i + 1:i + 4]])
            i += 4
        elif w == "CHANNELS":
            n = int(words[i + 1])
            joints[-1]["channels"] = words[i + 2:i + 2 + n]
            i += 2 + n
        else:
            i += 1
    frames, frame_time = int(words[i + 2]), float(words[i + 5])
    values = np.array([float(x) for x in words[i + 6:]])
    return joints, frame_time, values.reshape(frames, -1)


def joint_positions(joints, row) -> dict[str, np.ndarray]:
    rot, pos, k = [], [], 0
    for j in joints:
        local, move = np.eye(3), np.zeros(3)
        for c in j["channels"]:
            if c.lower().endswith("position"):
                move["XYZ".index(c[0].upper())] += row[k]
            else:
                local = local @ _rot(c[0].upper(), row[k])
            k += 1
        p = j["parent"]
        if p is None:
            pos.append(j["offset"] + move)
            rot.append(local)
        else:
            pos.append(pos[p] + rot[p] @ j["offset"])
            rot.append(rot[p] @ local)
    return {j["name"]: pos[i] for i, j in enumerate(joints)}


def play(glb: Path, times: list[float], project_root: Path) -> dict:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not on PATH")
    script = project_root / "tools" / "node" / "motion_check.mjs"
    p = subprocess.run([node, str(script), str(glb), *map(str, times)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


@pytest.fixture(scope="module")
def walk(shared_dir) -> Path:
    clip = shared_dir / "motion" / "cmu_131_01_walk.bvh"
    if not clip.is_file():
        pytest.skip(f"{clip} is absent")
    return clip


@pytest.fixture(scope="module")
def walking(slicerig_bin, project_root, walk, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("motion") / "walking.glb"
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "mesh.obj"), "-o", str(out),
                        "--motion", str(walk)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return out


def test_the_animated_glb_passes_the_khronos_validator(walking, validator):
    report = validator(walking)[0]
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]


def test_three_js_plays_the_walk_with_every_bone_where_the_clip_points_it(walking, walk, project_root):
    joints, frame_time, frames = read_bvh(walk)
    middle = (len(frames) - 1) // 2
    played = play(walking, [middle * frame_time], project_root)
    assert played["duration"] == pytest.approx((len(frames) - 1) * frame_time, rel=1e-4)
    bones = played["samples"][0]["bones"]
    source = joint_positions(joints, frames[middle])
    errors = []
    for (a, b), (sa, sb) in CMU_BONES.items():
        mine = np.array(bones[b]) - np.array(bones[a])
        theirs = source[sb] - source[sa]
        cos = mine @ theirs / np.linalg.norm(mine) / np.linalg.norm(theirs)
        errors.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    assert np.median(errors) <= 5.0, dict(zip(CMU_BONES, np.round(errors, 1)))
    assert max(errors) <= 10.0, dict(zip(CMU_BONES, np.round(errors, 1)))


def test_the_feet_stay_on_the_floor_and_the_body_travels(walking, walk, project_root):
    joints, frame_time, frames = read_bvh(walk)
    times = [k * (len(frames) - 1) * frame_time / 8 for k in range(9)]
    played = play(walking, times, project_root)
    samples = played["samples"]
    heights = [max(p[1] for p in s["bones"].values()) - min(p[1] for p in s["bones"].values()) for s in samples]
    height = max(heights)
    # The rest floor is y = 0 (slicerig's glTF frame); 1 % of the height is the allowance.
    lowest = min(s["lowest_vertex"] for s in samples)
    assert lowest >= -0.01 * height, lowest
    # A planted foot touches the floor: the feet do not float (the clip steps high at times).
    assert np.median([s["lowest_vertex"] for s in samples]) <= 0.02 * height, [s["lowest_vertex"] for s in samples]
    # The clip walks about 2.4 m (CMU subject 131, scaled by leg length): the hips travel.
    start, end = np.array(samples[0]["bones"]["hips"]), np.array(samples[-1]["bones"]["hips"])
    assert np.linalg.norm((end - start)[[0, 2]]) > 1.0


def test_animate_adds_the_clip_to_a_rig_already_written(slicerig_bin, project_root, walk, tmp_out, validator):
    rig = tmp_out / "rig.glb"
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "mesh.obj"), "-o", str(rig),
                        "--naming", "mixamo"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    before = rig.read_bytes()
    out = tmp_out / "animated.glb"
    p = subprocess.run([str(slicerig_bin), "animate", str(rig), str(walk), "-o", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "995 frames" in p.stderr
    assert rig.read_bytes() == before, "the rig's own file changed"
    report = validator(out)[0]
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]
    played = play(out, [1.0], project_root)
    assert "LeftHand" in played["samples"][0]["bones"]
    # Again onto the same output: refused without --force, and the file is kept.
    again = subprocess.run([str(slicerig_bin), "animate", str(rig), str(walk), "-o", str(out)],
                           capture_output=True, text=True)
    assert again.returncode != 0 and "--force" in again.stderr


def test_a_clip_that_is_not_a_bvh_is_refused_in_one_line_and_nothing_is_written(slicerig_bin, project_root,
                                                                                tmp_out):
    bad = tmp_out / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n")
    out = tmp_out / "out.glb"
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "mesh.obj"), "-o", str(out),
                        "--motion", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.bvh" in lines[0] and "BVH" in lines[0], p.stderr
    assert not out.exists()
    # A skeleton with no human shape: a chain of joints.
    chain = tmp_out / "chain.bvh"
    chain.write_text("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
                     " JOINT b\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n"
                     "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n"
                     "0 0 0 0 0 0\n")
    p = subprocess.run([str(slicerig_bin), "rig", str(project_root / "samples" / "mesh.obj"), "-o", str(out),
                        "--motion", str(chain)], capture_output=True, text=True)
    assert p.returncode == 2 and "chain.bvh" in p.stderr and "human" in p.stderr, p.stderr
    assert not out.exists()


def test_blender_imports_the_action_and_the_left_hand_moves(walking):
    bpy = pytest.importorskip("bpy")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(walking)) == {"FINISHED"}
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    assert arm.animation_data is not None and arm.animation_data.action is not None
    scene = bpy.context.scene

    def left_hand(frame: int):
        scene.frame_set(frame)
        bone = arm.pose.bones["leftHand"]
        return np.array(arm.matrix_world @ bone.head)

    start, at_30 = left_hand(1), left_hand(30)
    # 30 frames at Blender's 24 fps is 1.2 s into the clip: the hand has moved.
    assert np.linalg.norm(at_30 - start) > 0.02, (start, at_30)


def test_a_rigs_own_animation_is_a_source_too(slicerig_bin, shared_dir, project_root, walking, tmp_out,
                                             validator):
    """`animate RIG.glb SOURCE.glb`: the clip is read from a skinned glb's animation (its bind
    pose as the rest) — here the walk on the sample mesh, played again on another body."""
    body = shared_dir / "data" / "humans" / "female_apose.obj"
    if not body.is_file():
        pytest.skip(f"{body} is absent")
    scan_rig = tmp_out / "female.glb"
    p = subprocess.run([str(slicerig_bin), "rig", str(body), "-o", str(scan_rig)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    out = tmp_out / "again.glb"
    p = subprocess.run([str(slicerig_bin), "animate", str(scan_rig), str(walking), "-o", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    report = validator(out)[0]
    assert report["errors"] == 0 and report["warnings"] == 0, report["messages"]
    times = [1.0, 4.0, 6.0]
    source = play(walking, times, project_root)["samples"]
    again = play(out, times, project_root)["samples"]
    errors = []
    for s, a in zip(source, again):
        for (bone, child) in CMU_BONES:
            mine = np.array(a["bones"][child]) - np.array(a["bones"][bone])
            theirs = np.array(s["bones"][child]) - np.array(s["bones"][bone])
            cos = mine @ theirs / np.linalg.norm(mine) / np.linalg.norm(theirs)
            errors.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    assert np.median(errors) <= 2.0 and max(errors) <= 10.0, np.round(errors, 1)
    # An animation that is not there: the error lists the ones that are.
    p = subprocess.run([str(slicerig_bin), "animate", str(scan_rig), str(walking), "-o", str(tmp_out / "x.glb"),
                        "--clip", "dance"], capture_output=True, text=True)
    assert p.returncode == 2 and "cmu_131_01_walk" in p.stderr and "dance" in p.stderr, p.stderr
