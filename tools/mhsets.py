"""Hard-pose and scanner-effect test sets of MakeHuman bodies, with ground truth.

    .venv/bin/python tools/mhsets.py GIT_DIR OUT [--only SUBSTR] [--png] [--heldout]

GIT_DIR is a bare git snapshot of makehumancommunity/makehuman (CC0 assets). This reuses
../shared/tools/mhgen.py (the generator of ../shared/data/humans: assets, shape targets,
linear blend skinning, surface sampling, the simulated scan) by importing it, registering
the bodies and poses below in its SHAPES["dev"] and POSES tables. Writes:

  OUT/poses/    4 bodies that are not in the dev set x 11 hard poses = 44 cases, in the
                format of data/humans: NAME.obj, NAME.ply (30k points with normals),
                NAME_scan.ply (4-view scan), NAME.joints.json, NAME.segments.txt, cases.txt.
                Bodies (standing height): tall_thin (young African man, min weight, 1.96 m),
                short_heavy (young Asian woman, heavy, 1.46 m), old (old Caucasian man, a
                belly, 1.72 m), muscular (young Asian man, max muscle, 1.63 m). Poses: arms_down,
                hands_on_thighs, hands_on_hips, arms_crossed, hands_on_head, tree_pose,
                knee_up, bow, kneel, seated, hug_knees (see POSES and FITTED: the limbs
                that rest on the body were fitted to each body). Each posed body is moved
                up or down so that its lowest point is on the floor of its A-pose.
  OUT/scanner/EFFECT/   NAME_scan.ply + NAME.joints.json (the same truth) + cases.txt for
                the A-pose of each body and 8 of the posed cases (SCANNED), per effect:
                  front_only       mhgen.scan with 1 view (its camera is 23 deg left of front)
                  three_view       mhgen.scan with 3 views
                  depth_noise_1cm  4 views, Gaussian noise of 1 cm along the ray of the
                                   camera that saw each point (no isotropic noise)
                  floor_crop       the 4-view scan without the points less than 1.5 % of
                                   height above the floor (the lowest mesh point): flat soles
                  no_head_top      the 4-view scan without the points above 96 % of the way
                                   from the floor to the top of the head
                  sparse_5k, sparse_15k   random subsets of the 4-view scan
                The 4-view scan of a posed case is the same as its OUT/poses scan.

Seeded: each file's random numbers come from numpy's default_rng seeded by a CRC of
the case name (and effect), so runs give the same files. --only keeps the cases whose
names contain SUBSTR (cases.txt then lists only those). --png also writes
OUT/png/NAME.png: front, left-side and high three-quarter views of each posed mesh,
coloured by segment (left limbs bright, right limbs dark), ground-truth joints in black.
Needs numpy and bpy (mathutils' BVH ray casts), as mhgen does: the test venv.
"""
import argparse
import json
import math
import os
import struct
import sys
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "shared", "tools"))
import mhgen  # noqa: E402

X, Y, Z = mhgen.X, mhgen.Y, mhgen.Z
ARM = (0.638, -0.770, -0.006)    # the left upper arm's axis in the rest pose (for twists)
ELBOW = (-0.761, -0.632, 0.149)  # the left elbow's hinge in the rest pose: + flexes
THIGH = (0.113, -0.992, 0.047)   # the left thigh's axis in the rest pose (for twists)

M = "macrodetails/"
BODIES = {
    "tall_thin": {M + "african-male-young.target": 1.0,
                  M + "universal-male-young-averagemuscle-minweight.target": 1.0,
                  M + "height/male-young-averagemuscle-minweight-maxheight.target": 0.2},
    "short_heavy": {M + "asian-female-young.target": 1.0,
                    M + "universal-female-young-averagemuscle-maxweight.target": 0.8,
                    M + "height/female-young-averagemuscle-maxweight-minheight.target": 0.1},
    "old": {M + "caucasian-male-old.target": 1.0,
            M + "universal-male-old-minmuscle-maxweight.target": 0.5},
    "muscular": {M + "asian-male-young.target": 1.0,
                 M + "universal-male-young-maxmuscle-averageweight.target": 1.0,
                 M + "proportions/male-young-maxmuscle-averageweight-idealproportions.target": 0.8},
}


# Held out (--heldout): four more bodies, in poses that need no fitting to the body, for
# checking rules on bodies they were not tuned on (OUT/heldout, and four of the poses
# through every scanner effect in OUT/heldout_scanner/EFFECT). Bodies: tall_woman (young Caucasian
# woman, thin, tall), old_woman (old African woman, heavy), small_man (young Caucasian
# man, thin, short), big_man (young African man, muscular and heavy).
HELDOUT_BODIES = {
    "tall_woman": {M + "caucasian-female-young.target": 1.0,
                   M + "universal-female-young-averagemuscle-minweight.target": 0.7,
                   M + "height/female-young-averagemuscle-minweight-maxheight.target": 0.5},
    "old_woman": {M + "african-female-old.target": 1.0,
                  M + "universal-female-old-averagemuscle-maxweight.target": 0.6},
    "small_man": {M + "caucasian-male-young.target": 1.0,
                  M + "universal-male-young-minmuscle-minweight.target": 0.6,
                  M + "height/male-young-minmuscle-minweight-minheight.target": 0.4},
    "big_man": {M + "african-male-young.target": 1.0,
                M + "universal-male-young-maxmuscle-maxweight.target": 0.7},
}
HELDOUT_POSES = ["apose", "walk", "arms_forward", "one_arm_up", "knee_up", "bow", "kneel",
                 "seated"]
HELDOUT_SCANNED = ["apose", "bow", "kneel", "seated"]   # also through every scanner effect


def sym(left, centre=None):
    """A pose from the rotations of the left bones (.L), mirrored onto the right (.R)."""
    pose = dict(centre or {})
    for bone, rots in left.items():
        pose[bone] = rots
        pose[bone[:-2] + ".R"] = [((a[0], -a[1], -a[2]), d) for a, d in rots]
    return pose


def mirror(pose):
    """The pose with left and right swapped."""
    out = {}
    for bone, rots in pose.items():
        side = {".L": ".R", ".R": ".L"}.get(bone[-2:])
        out[bone[:-2] + side if side else bone] = [((a[0], -a[1], -a[2]), d) for a, d in rots]
    return out


def arm(twist, z, x, elbow, wrist_axis, wrist_deg):
    """Left-arm rotations: the upper arm turned about its own axis, then about Z (raised to the
    side) and X (swung back); the elbow bent; the hand turned about wrist_axis."""
    return {"upperarm01.L": [(ARM, twist), (Z, z), (X, x)], "lowerarm01.L": [(ELBOW, elbow)],
            "wrist.L": [(wrist_axis, wrist_deg)]}


def leg(twist, z, x, knee, foot_axis, foot_deg):
    """Left-leg rotations: the thigh turned about its own axis, then about Z and X; the knee bent
    about X; the foot turned about foot_axis."""
    return {"upperleg01.L": [(THIGH, twist), (Z, z), (X, x)], "lowerleg01.L": [(X, knee)],
            "foot.L": [(foot_axis, foot_deg)]}


# Rotations shared by all bodies; FITTED adds the limbs that must touch the body, per body.
POSES = {
    "arms_down": {},
    "hands_on_thighs": {},
    "hands_on_hips": {},
    "arms_crossed": {},
    "hands_on_head": {},
    "tree_pose": {},
    "knee_up": {"upperleg01.L": [(X, -90)], "lowerleg01.L": [(X, 90)]},
    "bow": {"spine05": [(X, 30)], "spine04": [(X, 15)], "spine03": [(X, 15)]},
    "kneel": sym({"lowerleg01.L": [(X, 90)], "foot.L": [(X, 80)]}),
    "seated": sym({"upperleg01.L": [(X, -90)], "lowerleg01.L": [(X, 90)]}),
    "hug_knees": sym({"upperleg01.L": [(Z, -8), (X, -100)], "lowerleg01.L": [(X, 130)],
                      "foot.L": [(X, -30), (Y, -8)]}, {"spine05": [(X, 35)], "spine03": [(X, 10)]}),
}
# Fitted to each body (offline, by a grid search on the joint angles, then checked by eye):
# the palm (or the sole) flat on the named spot, just clear of the skin. arms_down: upper arms
# turned down until just clear of the hips, elbows straight; hands_on_thighs: front of the
# thighs, as low as a straight arm reaches; seated: top of the thighs, mid-way, fingers
# forward; hands_on_hips: side of the pelvis, fingers forward; hands_on_head: top of the head;
# arms_crossed: each palm on the other upper arm, left forearm over the right; hug_knees: each
# palm on the front of the other shin, left arm over the right; tree_pose: right sole on the
# inside of the left knee, toes down. Forearms that cross may sink 2-3 cm into each other.
FITTED = {
    "arms_down": {
        "tall_thin": sym({"upperarm01.L": [(Z, -36)], "lowerarm01.L": [(ELBOW, -40)]}),
        "short_heavy": sym({"upperarm01.L": [(Z, -30)], "lowerarm01.L": [(ELBOW, -40)]}),
        "old": sym({"upperarm01.L": [(Z, -32)], "lowerarm01.L": [(ELBOW, -40)]}),
        "muscular": sym({"upperarm01.L": [(Z, -36)], "lowerarm01.L": [(ELBOW, -40)]}),
    },
    "hands_on_thighs": {
        "tall_thin": sym(arm(50, -29, 2, -4, (0.93, 0.05, 0.36), 45)),
        "short_heavy": sym(arm(72, -33, -14, -10, (0.98, 0.19, 0.02), 36)),
        "old": sym(arm(62, -37, -18, -24, (0.98, -0.11, 0.14), 42)),
        "muscular": sym(arm(85, -34, -12, -13, (0.93, 0.36, -0.04), 34)),
    },
    "seated": {
        "tall_thin": sym(arm(82, 3, -10, 53, (0.26, 0.55, 0.80), 89)),
        "short_heavy": sym(arm(74, -4, -8, 50, (0.22, 0.47, 0.85), 82)),
        "old": sym(arm(58, -12, 3, 32, (0.08, 0.33, 0.94), 76)),
        "muscular": sym(arm(44, -19, 15, 55, (0.32, 0.12, 0.94), 83)),
    },
    "hands_on_hips": {
        "tall_thin": sym(arm(31, -10, 50, 53, (-0.91, 0.40, 0.08), 34)),
        "short_heavy": sym(arm(66, 6, 24, 46, (-0.81, 0.57, 0.11), 73)),
        "old": sym(arm(101, 7, 6, 25, (-0.85, 0.52, 0.02), 106)),
        "muscular": sym(arm(30, -16, 53, 51, (-0.93, 0.34, 0.17), 38)),
    },
    "hands_on_head": {
        "tall_thin": sym(arm(-89, 106, 7, 42, (-0.52, 0.31, -0.80), 70)),
        "short_heavy": sym(arm(-94, 116, 8, 32, (-0.53, 0.30, -0.80), 66)),
        "old": sym(arm(-86, 111, 3, 33, (-0.58, 0.26, -0.78), 65)),
        "muscular": sym(arm(-68, 118, -5, 26, (-0.68, 0.29, -0.67), 82)),
    },
    "arms_crossed": {
        "tall_thin": dict(**arm(80, -58, -48, 35, (-0.32, -0.42, -0.85), 44),
                          **mirror(arm(70, -48, -39, 48, (-0.08, -0.54, -0.84), 53))),
        "short_heavy": dict(**arm(70, -66, -40, 33, (0.11, -0.29, -0.95), 62),
                            **mirror(arm(61, -59, -38, 43, (0.21, -0.14, -0.97), 87))),
        "old": dict(**arm(78, -63, -62, 27, (-0.52, -0.61, -0.59), 48),
                    **mirror(arm(75, -49, -54, 41, (-0.26, -0.39, -0.88), 58))),
        "muscular": dict(**arm(74, -61, -53, 36, (-0.49, -0.74, -0.46), 42),
                         **mirror(arm(78, -63, -54, 24, (-0.21, -0.42, -0.88), 58))),
    },
    "hug_knees": {
        "tall_thin": dict(**arm(122, -53, -91, 16, (-0.59, -0.06, -0.81), 74),
                          **mirror(arm(132, -48, -78, 14, (-0.73, 0.40, -0.56), 84))),
        "short_heavy": dict(**arm(115, -69, -74, -12, (-0.41, -0.43, -0.80), 68),
                            **mirror(arm(69, -56, -51, -5, (-0.09, -0.41, -0.91), 41))),
        "old": dict(**arm(116, -69, -79, -22, (-0.45, -0.46, -0.76), 81),
                    **mirror(arm(-51, -84, -75, -49, (0.92, -0.36, 0.17), 131))),
        "muscular": dict(**arm(120, -56, -87, 8, (-0.61, 0.03, -0.79), 77),
                         **mirror(arm(128, -57, -76, 0, (-0.72, 0.16, -0.68), 77))),
    },
    "tree_pose": {
        "tall_thin": mirror(leg(-67, 41, -42, 134, (-0.40, 0.64, -0.66), 32)),
        "short_heavy": mirror(leg(-81, 40, -43, 128, (0.01, 0.66, 0.75), 32)),
        "old": mirror(leg(-58, 53, -59, 139, (0.10, 0.91, -0.39), 26)),
        "muscular": mirror(leg(-73, 39, -40, 131, (-0.39, 0.92, 0.01), 21)),
    },
}
POSED = list(POSES)
# the posed cases whose scans also get the scanner effects (with each body's A-pose)
SCANNED = [("tall_thin", "arms_crossed"), ("tall_thin", "bow"), ("short_heavy", "seated"),
           ("short_heavy", "hands_on_hips"), ("old", "kneel"), ("old", "hands_on_thighs"),
           ("muscular", "tree_pose"), ("muscular", "hug_knees")]
EFFECTS = ["front_only", "three_view", "depth_noise_1cm", "floor_crop", "no_head_top",
           "sparse_5k", "sparse_15k"]
SAMPLES = 120000    # surface samples per simulated scan, as in mhgen


def rng_for(*key):
    return np.random.default_rng(zlib.crc32("/".join(key).encode()))


def make(git, assets, body, pose, cache={}):
    """The posed body in metres, its lowest point on the floor of its A-pose."""
    mhgen.SHAPES["dev"].update(BODIES)         # build() reads these two tables
    mhgen.SHAPES["dev"].update(HELDOUT_BODIES)
    key = body + "/" + pose
    shared = POSES[pose] if pose in POSES else mhgen.POSES[pose]
    mhgen.POSES[key] = {**shared, **FITTED.get(pose, {}).get(body, {})}
    if body not in cache:
        A = mhgen.build(git, assets, body, "apose")[0] * 0.1    # mhgen's own A-pose: {}
        cache[body] = (float(A[:, 1].min()), float(A[:, 1].max() - A[:, 1].min()))
    floor, height = cache[body]
    P, F, gt, labels = mhgen.build(git, assets, body, key)
    P = P * 0.1
    lift = np.array([0.0, floor - P[:, 1].min(), 0.0])
    P = P + lift
    gt = {k: v * 0.1 + lift for k, v in gt.items()}
    return P, F, gt, labels, height, floor


def write_truth(path, name, body, pose, height, gt):
    meta = {"case": name, "shape": body, "pose": pose, "unit": "m", "height": height,
            "up": list(map(float, Y)), "front": list(map(float, Z)),
            "joints": {k: [round(float(c), 6) for c in v] for k, v in gt.items()}}
    with open(path, "w") as f:
        json.dump(meta, f, indent=1)


def cameras(P, height, views):
    """mhgen.scan's camera positions."""
    c = P.mean(0); r = 1.6 * height
    return [c + np.array([r * math.sin(2 * math.pi * k / views + 0.4), 0.1 * height,
                          r * math.cos(2 * math.pi * k / views + 0.4)]) for k in range(views)]


def depth_scan(P, F, n, rng, height, sigma, views=4):
    """Like mhgen.scan, but the noise is along the ray of the first camera that sees the point."""
    import bpy  # noqa: F401  (brings mathutils)
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree
    tree = BVHTree.FromPolygons([tuple(p) for p in P], [tuple(f) for f in F])
    pts, nrm = mhgen.sample_surface(P, F, n, rng)
    ray = np.zeros_like(pts); seen = np.zeros(len(pts), bool)
    for cam in cameras(P, height, views):
        d = pts - cam
        dist = np.linalg.norm(d, axis=1)
        facing = np.einsum("ij,ij->i", nrm, -d) > 0
        for i in np.nonzero(facing & ~seen)[0]:
            hit = tree.ray_cast(Vector(cam), Vector(d[i] / dist[i]), dist[i] + 1e-3)
            if hit[0] is not None and abs(hit[3] - dist[i]) < 1e-3 * height:
                seen[i] = True; ray[i] = d[i] / dist[i]
    out = pts[seen] + ray[seen] * rng.normal(0, sigma, (seen.sum(), 1))
    outliers = rng.uniform(P.min(0), P.max(0), (len(out) // 200, 3))
    return np.vstack([out, outliers])


def effect(name, case, P, F, labels, height, floor, base):
    """The scan of one case under one scanner effect; base is its 4-view scan."""
    rng = rng_for(case, name)
    if name == "front_only":
        return mhgen.scan(P, F, SAMPLES, rng, height, views=1)
    if name == "three_view":
        return mhgen.scan(P, F, SAMPLES, rng, height, views=3)
    if name == "depth_noise_1cm":
        return depth_scan(P, F, SAMPLES, rng, height, sigma=0.01)
    if name == "floor_crop":
        return base[base[:, 1] >= floor + 0.015 * height]
    if name == "no_head_top":
        top = P[labels == "head", 1].max()
        return base[base[:, 1] <= floor + 0.96 * (top - floor)]
    if name.startswith("sparse_"):
        k = int(name[len("sparse_"):-1]) * 1000
        return base[np.sort(rng.choice(len(base), k, replace=False))]
    raise ValueError(name)


# --- pictures, to check the poses by eye --------------------------------------------

SEG_RGB = {"spine": (200, 200, 200), "head": (235, 205, 170), "neck": (235, 205, 170),
           "Shoulder": (200, 130, 210), "UpperArm": (230, 70, 70), "LowerArm": (245, 160, 50),
           "Hand": (245, 235, 60), "UpperLeg": (70, 90, 230), "LowerLeg": (60, 180, 235),
           "Foot": (60, 220, 150)}


def seg_rgb(label):
    rgb = SEG_RGB[label.replace("left", "").replace("right", "")]
    return np.array(rgb) * (0.55 if label.startswith("right") else 1.0)


def render(path, P, F, labels, gt, size=300):
    """Front, left-side and high three-quarter views; z-buffered dense barycentric splats."""
    k = 8
    i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1))
    keep = i + j <= k
    b1, b2 = i[keep] / k, j[keep] / k
    T = P[F]
    pts = (T[:, None, 0] + b1[None, :, None] * (T[:, None, 1] - T[:, None, 0])
           + b2[None, :, None] * (T[:, None, 2] - T[:, None, 0])).reshape(-1, 3)
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
    face = np.repeat(np.arange(len(F)), keep.sum())
    rgb = np.array([seg_rgb(l) for l in labels])[F[:, 0]]
    J = np.array(list(gt.values())).reshape(-1, 3)
    lo, hi = P[F].min((0, 1)), P[F].max((0, 1))
    centre, scale = (lo + hi) / 2, 0.85 * size / (hi - lo).max()
    panels = []
    for fwd in ((0, 0, 1), (1, 0, 0), (-0.55, 0.45, 0.7)):
        fwd = np.array(fwd, float); fwd /= np.linalg.norm(fwd)
        right = np.cross((0, 1, 0), fwd); right /= np.linalg.norm(right)
        up = np.cross(fwd, right)
        img = np.full((size, size, 3), 255, np.uint8)
        q = pts - centre
        u = np.clip((q @ right * scale + size / 2).astype(int), 0, size - 1)
        v = np.clip((size / 2 - q @ up * scale).astype(int), 0, size - 1)
        order = np.argsort(-(q @ fwd), kind="stable")
        pix, first = np.unique((v * size + u)[order], return_index=True)
        f = face[order][first]
        shade = 0.35 + 0.65 * np.abs(n[f] @ fwd)
        img.reshape(-1, 3)[pix] = (rgb[f] * shade[:, None]).astype(np.uint8)
        for p in J - centre:
            x, y = int(p @ right * scale + size / 2), int(size / 2 - p @ up * scale)
            img[max(y - 2, 0):y + 3, max(x - 2, 0):x + 3] = 0
        panels.append(img)
    write_png(path, np.concatenate(panels, axis=1))


def write_png(path, img):
    h, w, _ = img.shape
    raw = b"".join(b"\0" + img[r].tobytes() for r in range(h))
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


# --- the sets -------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("git"); ap.add_argument("out")
    ap.add_argument("--only", default="", help="keep the cases whose names contain this")
    ap.add_argument("--png", action="store_true", help="also write OUT/png/NAME.png")
    ap.add_argument("--heldout", action="store_true",
                    help="write only OUT/heldout: HELDOUT_BODIES x HELDOUT_POSES")
    a = ap.parse_args()
    assets = mhgen.load_assets(a.git)
    if a.heldout:
        write_poses(a, assets, "heldout", HELDOUT_BODIES, HELDOUT_POSES)
        cases = [(b, p) for b in HELDOUT_BODIES for p in HELDOUT_SCANNED]
        write_scanner(a, assets, "heldout_scanner", cases)
        return
    write_poses(a, assets, "poses", BODIES, POSED)
    write_scanner(a, assets, "scanner", [(b, "apose") for b in BODIES] + SCANNED)


def write_poses(a, assets, folder, bodies, poses):
    """OUT/FOLDER: each body in each pose, as mesh, cloud and scan, with its truth."""
    poses_dir = os.path.join(a.out, folder)
    os.makedirs(poses_dir, exist_ok=True)
    if a.png:
        os.makedirs(os.path.join(a.out, "png"), exist_ok=True)
    index = []
    for body in bodies:
        for pose in poses:
            name = "%s_%s" % (body, pose)
            if a.only not in name:
                continue
            P, F, gt, labels, height, floor = make(a.git, assets, body, pose)
            mhgen.write_obj(os.path.join(poses_dir, name + ".obj"), P, F)
            with open(os.path.join(poses_dir, name + ".segments.txt"), "w") as f:
                f.write("".join(l + "\n" for l in labels))
            pts, nrm = mhgen.sample_surface(P, F, 30000, rng_for(name, "cloud"))
            mhgen.write_ply(os.path.join(poses_dir, name + ".ply"), pts, nrm)
            mhgen.write_ply(os.path.join(poses_dir, name + "_scan.ply"),
                            mhgen.scan(P, F, SAMPLES, rng_for(name, "scan"), height))
            write_truth(os.path.join(poses_dir, name + ".joints.json"),
                        name, body, pose, height, gt)
            if a.png:
                render(os.path.join(a.out, "png", name + ".png"), P, F, labels, gt)
            index.append(name)
            print(folder, name, "height %.3f" % height, flush=True)
    with open(os.path.join(poses_dir, "cases.txt"), "w") as f:
        f.write("".join(n + "\n" for n in index))


def write_scanner(a, assets, folder, cases):
    """OUT/FOLDER/EFFECT: the (body, pose) cases under each scanner effect."""
    done = {e: [] for e in EFFECTS}
    for body, pose in cases:
        name = "%s_%s" % (body, pose)
        if a.only not in name:
            continue
        P, F, gt, labels, height, floor = make(a.git, assets, body, pose)
        base = mhgen.scan(P, F, SAMPLES, rng_for(name, "scan"), height)
        for e in EFFECTS:
            d = os.path.join(a.out, folder, e)
            os.makedirs(d, exist_ok=True)
            mhgen.write_ply(os.path.join(d, name + "_scan.ply"),
                            effect(e, name, P, F, labels, height, floor, base))
            write_truth(os.path.join(d, name + ".joints.json"), name, body, pose, height, gt)
            done[e].append(name)
        print(folder, name, flush=True)
    for e, names in done.items():
        if names:
            with open(os.path.join(a.out, folder, e, "cases.txt"), "w") as f:
                f.write("".join(n + "\n" for n in names))


if __name__ == "__main__":
    main()
