"""Held-out sets of posed human meshes with joints carried over from a rest pose.

    .venv/bin/python tools/posed.py MESHES OUT [--bin slicerig] [--prefix P] [--per-person N]
    .venv/bin/python tools/posed.py --check-transfer

MESHES is a folder of OFF or PLY meshes NAME<number>.off|.ply of the same people in many
poses, each person's meshes (one NAME, or with --per-person N each run of N numbers)
sharing one triangulation: the TOSCA humans (david*, michael*, victoria*: cm, z up), the
SCAPE scans of one real person (mesh*: metres, x up) or the FAUST registrations of ten
real people in ten poses each (tr_reg_000..099.ply, --per-person 10: metres, y up). All
are in public snapshots brought with the library's `fetch` and taken out with `git show`
(TOSCA: NafieAmrani/becos-code, data/tosca-off; SCAPE and FAUST:
Batucan2601/Intrinsic-Symmetry-Curve-Generation-, Trilateral/Mesh/SCB/Data/SCAPE/Meshes
and Trilateral/Mesh/faust); never commit them. Writes OUT/P<name>.obj for every mesh and, for every pose but each
person's rest pose (the lowest number: a T-pose or a standing pose), OUT/P<name>.
joints.json in the layout of ../shared/data/humans, so tools/score_sets.py and
../shared/eval/score.py score the set.

The joints have no hand-placed truth: they are slicerig's rig of the rest pose (looked at
in its --debug-dir picture before trusting it), carried to each pose by the rigid motion
that best fits the rest-pose vertices around the joint (all within the joint's depth plus
3 % of the height) onto the same vertices in that pose. The set so measures whether the
posed rigs agree with the rest rig: a joint far off (over 10 %, a silent failure over
15 %) is wrong on either count. --check-transfer measures the carrying itself on
../shared/data/humans, whose poses share a triangulation and have truth: the A-pose's true
joints carried to the other poses, against their own truth.

Units and up are kept: the sets also check that slicerig reads an unusual unit and up.
Needs numpy (the test venv).
"""
import argparse
import json
import os
import re
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HUMANS = os.path.join(ROOT, "..", "shared", "data", "humans")
JOINTS = ["leftUpperLeg", "rightUpperLeg", "leftLowerLeg", "rightLowerLeg", "leftFoot",
          "rightFoot", "leftUpperArm", "rightUpperArm", "leftLowerArm", "rightLowerArm",
          "leftHand", "rightHand", "neck", "head", "hips"]
# Around each joint, the vertices within its depth plus this share of the height.
RING = 0.03


def read_off(path):
    tok = open(path).read().split()
    if tok[0] != "OFF":
        raise ValueError("%s: not an OFF file" % path)
    nv, nf = int(tok[1]), int(tok[2])
    v = np.array(tok[4:4 + 3 * nv], float).reshape(nv, 3)
    faces, k = [], 4 + 3 * nv
    for _ in range(nf):
        m = int(tok[k])
        faces.append([int(x) for x in tok[k + 1:k + 1 + m]])
        k += 1 + m
    return v, faces


def read_ply(path):
    """A PLY mesh's vertices and faces in file order (trimesh, without merging)."""
    import trimesh
    m = trimesh.load(path, process=False, maintain_order=True)
    if not hasattr(m, "faces"):
        raise ValueError("%s: not a mesh" % path)
    return np.asarray(m.vertices, float), m.faces.tolist()


def read_mesh(path):
    return read_ply(path) if path.endswith(".ply") else read_off(path)


def write_obj(path, v, faces):
    with open(path, "w") as f:
        f.writelines("v %.6f %.6f %.6f\n" % tuple(p) for p in v)
        f.writelines("f " + " ".join(str(i + 1) for i in face) + "\n" for face in faces)


def read_obj_vertices(path):
    return np.array([[float(x) for x in line.split()[1:4]]
                     for line in open(path) if line.startswith("v ")])


def rigid_fit(a, b):
    """The rotation R and translation t with R a + t nearest b (least squares)."""
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, cb - r @ ca


def carry(rest_v, pose_v, joints, h):
    """Each joint of the rest pose moved by its ring's rigid motion into the pose."""
    out = {}
    for name, p in joints.items():
        p = np.asarray(p, float)
        d = np.linalg.norm(rest_v - p, axis=1)
        ring = d <= d.min() + RING * h
        r, t = rigid_fit(rest_v[ring], pose_v[ring])
        out[name] = (r @ p + t).tolist()
    return out


def rest_rig(binary, obj):
    """slicerig's joints of the rest mesh, its standing height, up and front."""
    with tempfile.TemporaryDirectory() as tmp:
        sk = os.path.join(tmp, "rest.json")
        subprocess.run([binary, "rig", obj, "-o", os.path.join(tmp, "rest.glb"), "--force", "-q",
                        "--frame", "input", "--naming", "vrm", "--skeleton-json", sk], check=True)
        doc = json.load(open(sk))
    joints = {j["name"]: j["head"] for j in doc["joints"] if j["name"] in JOINTS}
    return joints, doc["standing_height"], doc["up"], doc["front"]


def check_transfer():
    """The carrying measured on the dev bodies: each A-pose's truth into its other poses."""
    errs = []
    for name in sorted(f[:-len("_apose.obj")] for f in os.listdir(HUMANS) if f.endswith("_apose.obj")):
        rest = json.load(open(os.path.join(HUMANS, name + "_apose.joints.json")))
        rest_v = read_obj_vertices(os.path.join(HUMANS, name + "_apose.obj"))
        for f in sorted(os.listdir(HUMANS)):
            if not f.startswith(name + "_") or not f.endswith(".joints.json") or "_apose" in f:
                continue
            truth = json.load(open(os.path.join(HUMANS, f)))
            pose_v = read_obj_vertices(os.path.join(HUMANS, f[:-len(".joints.json")] + ".obj"))
            got = carry(rest_v, pose_v, rest["joints"], rest["height"])
            e = {k: 100 * np.linalg.norm(np.subtract(got[k], truth["joints"][k])) / truth["height"]
                 for k in got}
            errs += list(e.values())
            worst = max(e, key=e.get)
            print("%-22s median %.2f %%, worst %s %.2f %%" % (f[:-12], np.median(list(e.values())), worst, e[worst]))
    print("carried joints: median %.2f %%, 95th percentile %.2f %%, worst %.2f %%, over 5 %%: %d of %d"
          % (np.median(errs), np.percentile(errs, 95), max(errs), sum(x > 5 for x in errs), len(errs)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("meshes", nargs="?")
    ap.add_argument("out", nargs="?")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "slicerig"))
    ap.add_argument("--prefix", default="", help="put before every case name")
    ap.add_argument("--check-transfer", action="store_true")
    ap.add_argument("--per-person", type=int, default=0, metavar="N",
                    help="one person per N consecutive numbers of one NAME (FAUST: 10)")
    a = ap.parse_args()
    if a.check_transfer:
        check_transfer()
        return
    if not a.meshes or not a.out:
        ap.error("MESHES and OUT are needed")
    os.makedirs(a.out, exist_ok=True)
    people = {}
    for f in sorted(os.listdir(a.meshes)):
        m = re.fullmatch(r"([A-Za-z_]+)(\d+)\.(off|ply)", f)
        if m:
            person = m.group(1)
            if a.per_person:
                person += "p%d_" % (int(m.group(2)) // a.per_person)
            people.setdefault(person, []).append((m.group(2), f))
    for person, poses in sorted(people.items()):
        poses.sort(key=lambda kf: int(kf[0]))
        verts = {}
        for k, f in poses:
            path = os.path.join(a.meshes, f)
            try:
                v, faces = read_mesh(path)
            except ValueError as e:
                print("skipped:", e)
                continue
            # Only meshes of the rest pose's triangulation can carry its joints.
            if verts and len(v) != len(next(iter(verts.values()))):
                print("skipped: %s: %d vertices, not the rest pose's" % (path, len(v)))
                continue
            write_obj(os.path.join(a.out, "%s%s%s.obj" % (a.prefix, person, k)), v, faces)
            verts[k] = v
        poses = list(verts)
        if len(poses) < 2:
            continue
        rest = poses[0]
        joints, h, up, front = rest_rig(a.bin, os.path.join(a.out, "%s%s%s.obj" % (a.prefix, person, rest)))
        for k in poses[1:]:
            case = "%s%s%s" % (a.prefix, person, k)
            doc = {"case": case, "shape": person, "pose": k, "height": h,
                   "up": up, "front": front, "joints": carry(verts[rest], verts[k], joints, h),
                   "truth": "slicerig's rest-pose rig of %s%s, carried" % (person, rest)}
            with open(os.path.join(a.out, case + ".joints.json"), "w") as f:
                json.dump(doc, f, indent=1)
        print("%s: %d poses, rest %s%s, height %.3f" % (person, len(poses) - 1, person, rest, h))

if __name__ == "__main__":
    main()
