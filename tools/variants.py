"""Variations of the shared dev cases, to measure slicerig on what it was not tuned on.

    .venv/bin/python tools/variants.py OUT [--cases ../shared/data/humans]

writes, each with its NAME.joints.json moved along:

  OUT/turned/     the scans turned by a random rotation, moved up to 5 m, every second
                  one in millimetres
  OUT/torn/       the scans with four 7 cm holes and a 5 cm band missing across the
                  front of the belly (which also cuts hanging forearms off)
  OUT/noisy/      the scans with 6 mm of Gaussian noise on every coordinate
  OUT/sparse/     the scans cut down to 15,000 points
  OUT/arms_down/  the four A-pose meshes (NAME.obj) and dense clouds (NAME.ply) with both
                  arms turned down against the sides, rigidly by their segments
  OUT/sitting/    the same bodies sitting on nothing: thighs forward, shins down

Score a set with ../shared/eval/score.py --cases OUT/SET --input scan (mesh or cloud for
arms_down). Seeded: the same files every run. Needs numpy and trimesh (the test venv).
"""
import argparse
import json
import math
import os

import numpy as np
import trimesh


def read_ply_xyz(path):
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            header += f.readline()
        n = int(header.split(b"element vertex ")[1].split(b"\n")[0])
        if b"binary_little_endian" not in header:
            raise SystemExit(f"{path}: expected a binary little-endian PLY")
        return np.frombuffer(f.read(12 * n), dtype="<f4").reshape(n, 3).astype(np.float64)


def write_ply_xyz(path, pts):
    pts = np.asarray(pts, dtype="<f4")
    with open(path, "wb") as f:
        f.write(
            b"ply\nformat binary_little_endian 1.0\n"
            b"comment a variation of a CC0 MakeHuman dev case\n"
            + f"element vertex {len(pts)}\n".encode()
            + b"property float x\nproperty float y\nproperty float z\nend_header\n"
        )
        f.write(pts.tobytes())


def write_case(out, case, pts, gt, joints=None, scale=None):
    os.makedirs(out, exist_ok=True)
    write_ply_xyz(os.path.join(out, f"{case}_scan.ply"), pts)
    gt = dict(gt)
    if joints is not None:
        gt["joints"] = {k: [float(x) for x in v] for k, v in joints.items()}
    if scale is not None:
        gt["height"] = gt["height"] * scale
        gt["unit"] = "mm" if scale == 1000.0 else gt["unit"]
    with open(os.path.join(out, f"{case}.joints.json"), "w") as f:
        json.dump(gt, f)


def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def load_body(cases_dir, case):
    """A dev mesh: its OBJ lines, vertices, per-vertex segments, joints and the rest."""
    lines = open(os.path.join(cases_dir, f"{case}.obj")).read().splitlines()
    segs = np.array(open(os.path.join(cases_dir, f"{case}.segments.txt")).read().split())
    gt = json.load(open(os.path.join(cases_dir, f"{case}.joints.json")))
    joints = {k: np.array(v) for k, v in gt["joints"].items()}
    verts = np.array([[float(x) for x in l.split()[1:4]] for l in lines if l.startswith("v ")])
    return lines, verts, segs, gt, joints


def save_body(out, name, lines, verts, gt, joints):
    """NAME.obj with the moved vertices, a 200,000-point dense cloud NAME.ply of it, and
    NAME.joints.json."""
    vi = iter(verts)
    with open(os.path.join(out, f"{name}.obj"), "w") as f:
        for l in lines:
            f.write("v %.6f %.6f %.6f\n" % tuple(next(vi)) if l.startswith("v ") else l + "\n")
    mesh = trimesh.load(os.path.join(out, f"{name}.obj"), force="mesh", process=False)
    pts, _ = trimesh.sample.sample_surface(mesh, 200000, seed=1)
    write_ply_xyz(os.path.join(out, f"{name}.ply"), pts)
    gt = dict(gt, case=name, joints={k: [float(x) for x in v] for k, v in joints.items()})
    with open(os.path.join(out, f"{name}.joints.json"), "w") as f:
        json.dump(gt, f)


def arms_down(cases_dir, out, angle_deg=6.0):
    os.makedirs(out, exist_ok=True)
    for body in ["female", "male", "heavy", "neutral"]:
        lines, verts, segs, gt, joints = load_body(cases_dir, f"{body}_apose")
        for side, sign in [("left", 1.0), ("right", -1.0)]:
            shoulder = joints[f"{side}UpperArm"]
            d = joints[f"{side}LowerArm"] - shoulder
            # Turn about the front axis (+Z) until the upper arm hangs angle_deg out.
            a = sign * math.radians(angle_deg) - math.atan2(d[0], -d[1])
            c, s = math.cos(a), math.sin(a)
            rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            arm = np.isin(segs, [f"{side}UpperArm", f"{side}LowerArm", f"{side}Hand"])
            verts[arm] = (verts[arm] - shoulder) @ rot.T + shoulder
            for k in [f"{side}LowerArm", f"{side}Hand"]:
                joints[k] = (joints[k] - shoulder) @ rot.T + shoulder
        save_body(out, f"{body}_arms_down", lines, verts, gt, joints)


def rotation(axis, angle):
    """Rotation matrix about a unit axis (Rodrigues)."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def sitting(cases_dir, out, hip_deg=85.0, knee_deg=85.0):
    """The four A-pose bodies sitting (on nothing): thighs turned forward about the hips,
    shins back down about the knees, rigidly by their segments."""
    os.makedirs(out, exist_ok=True)
    for body in ["female", "male", "heavy", "neutral"]:
        lines, verts, segs, gt, joints = load_body(cases_dir, f"{body}_apose")
        for side in ["left", "right"]:
            hip, knee = joints[f"{side}UpperLeg"], joints[f"{side}LowerLeg"]
            # +X is the body's left, +Z its front: a positive turn about -X lifts the
            # thigh forward.
            lift = rotation([-1.0, 0.0, 0.0], math.radians(hip_deg))
            leg = np.isin(segs, [f"{side}UpperLeg", f"{side}LowerLeg", f"{side}Foot"])
            verts[leg] = (verts[leg] - hip) @ lift.T + hip
            for k in [f"{side}LowerLeg", f"{side}Foot"]:
                joints[k] = (joints[k] - hip) @ lift.T + hip
            knee = joints[f"{side}LowerLeg"]
            bend = rotation([1.0, 0.0, 0.0], math.radians(knee_deg))
            shin = np.isin(segs, [f"{side}LowerLeg", f"{side}Foot"])
            verts[shin] = (verts[shin] - knee) @ bend.T + knee
            joints[f"{side}Foot"] = (joints[f"{side}Foot"] - knee) @ bend.T + knee
        save_body(out, f"{body}_sitting", lines, verts, gt, joints)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--cases", default=os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "humans"))
    args = ap.parse_args()
    names = open(os.path.join(args.cases, "cases.txt")).read().split()
    rng = np.random.default_rng(2026)
    for i, case in enumerate(names):
        pts = read_ply_xyz(os.path.join(args.cases, f"{case}_scan.ply"))
        gt = json.load(open(os.path.join(args.cases, f"{case}.joints.json")))
        joints = {k: np.array(v) for k, v in gt["joints"].items()}
        h = gt["height"]

        rot = random_rotation(rng)
        move = rng.uniform(-5.0, 5.0, size=3)
        scale = 1000.0 if i % 2 else 1.0
        turn = lambda p: (p @ rot.T + move) * scale
        # Directions turn with the body (they do not move or scale).
        dirs = {k: (np.array(gt[k]) @ rot.T).tolist() for k in ("up", "front")}
        write_case(os.path.join(args.out, "turned"), case, turn(pts), dict(gt, **dirs),
                   {k: turn(v) for k, v in joints.items()}, scale)

        keep = np.ones(len(pts), dtype=bool)
        for c in pts[rng.choice(len(pts), 4, replace=False)]:
            keep &= np.linalg.norm(pts - c, axis=1) > 0.035
        # The band misses the front half (the back still holds the body together).
        belly = joints["hips"][1] + 0.1 * h
        keep &= (np.abs(pts[:, 1] - belly) > 0.025) | (pts[:, 2] < joints["hips"][2])
        write_case(os.path.join(args.out, "torn"), case, pts[keep], gt)

        write_case(os.path.join(args.out, "noisy"), case, pts + rng.normal(scale=0.006, size=pts.shape), gt)
        write_case(os.path.join(args.out, "sparse"), case, pts[rng.choice(len(pts), 15000, replace=False)], gt)
        print(case)
    arms_down(args.cases, os.path.join(args.out, "arms_down"))
    print("arms_down")
    sitting(args.cases, os.path.join(args.out, "sitting"))
    print("sitting")


if __name__ == "__main__":
    main()
