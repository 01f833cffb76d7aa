"""Measures issue #18's reach on the shared dev cases: how far the skeleton's chains stop
short of the body's extremities, and whether an arm's chain ends in the other hand.

    .venv/bin/python tools/reach.py [--input mesh,cloud] [--bin target/release/slicerig]

For each case of ../shared/data/humans and each input, runs `slicerig skeleton` and reads
its JSON (nodes, each chain's points beyond its nodes and its surface tip). For the hand,
foot and head segments of NAME.segments.txt, the tip is the segment's vertex of NAME.obj
farthest from the segment's joint (NAME.joints.json); its distance to the nearest
skeleton node, beyond point or tip point is printed in % of the height, against the
issue's 3 %. An arm chain whose end lies nearest the other side's hand is named. With
--inside, the share of 5 mm samples along the skeleton's edges that lie inside NAME.obj
(generalised winding number over 0.5) is printed too, against the issue's 99 %.
Needs numpy (the test venv has it).
"""
import argparse
import json
import os
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "..", "shared", "data", "humans")
ENDS = {"head": "head", "leftHand": "leftHand", "rightHand": "rightHand",
        "leftFoot": "leftFoot", "rightFoot": "rightFoot"}


def read_obj(path):
    return np.array([[float(x) for x in line.split()[1:4]]
                     for line in open(path) if line.startswith("v ")])


def read_tris(path):
    faces = []
    for line in open(path):
        if line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(faces)


def winding(verts, tris, q):
    """Generalised winding number of the mesh around each point of q (n x 3)."""
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    out = np.zeros(len(q))
    for k in range(0, len(q), 64):
        p = q[k:k + 64, None, :]
        x, y, z = a[None] - p, b[None] - p, c[None] - p
        lx, ly, lz = (np.linalg.norm(v, axis=2) for v in (x, y, z))
        det = np.einsum("ijk,ijk->ij", x, np.cross(y, z))
        den = (lx * ly * lz + np.einsum("ijk,ijk->ij", x, y) * lz
               + np.einsum("ijk,ijk->ij", y, z) * lx + np.einsum("ijk,ijk->ij", z, x) * ly)
        out[k:k + 64] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


def edge_samples(sk, step=0.005):
    ids = {n["id"]: np.array(n["position"]) for n in sk["nodes"]}
    pts = []
    for e in sk["edges"]:
        a, b = ids[e[0]], ids[e[1]]
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pts += [a + (b - a) * t for t in np.arange(n + 1) / n]
    return np.array(pts)


def skeleton(binary, source, out):
    subprocess.run([binary, "skeleton", source, "-o", out, "--force", "-q"], check=True)
    sk = json.load(open(out))
    skeleton.last = sk
    pts = [n["position"] for n in sk["nodes"]]
    ends = []
    for c in sk["chains"]:
        pts += c["beyond"]
        if c["tip"] is not None:
            pts.append(c["tip"])
        if c["part"] == "arm":
            last = c["beyond"][-1] if c["beyond"] else None
            if last is None:
                ids = {n["id"]: n["position"] for n in sk["nodes"]}
                last = ids.get(c["nodes"][-1])
            ends.append(last)
    return np.array(pts), ends


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", default="mesh,cloud")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "slicerig"))
    ap.add_argument("--inside", action="store_true", help="also the share of edge samples inside")
    a = ap.parse_args()
    names = sorted(f[:-12] for f in os.listdir(CASES) if f.endswith(".joints.json"))
    tmp = tempfile.mkdtemp()
    far_all, over, crossed, shares = [], 0, [], []
    for inp in a.input.split(","):
        for name in names:
            truth = json.load(open(os.path.join(CASES, name + ".joints.json")))
            h, joints = truth["height"], truth["joints"]
            verts = read_obj(os.path.join(CASES, name + ".obj"))
            labels = np.array(open(os.path.join(CASES, name + ".segments.txt")).read().split())
            source = os.path.join(CASES, name + (".obj" if inp == "mesh" else ".ply"))
            pts, arm_ends = skeleton(a.bin, source, os.path.join(tmp, "sk.json"))
            row = []
            for seg, joint in ENDS.items():
                v = verts[labels == seg]
                tip = v[np.argmax(np.linalg.norm(v - np.array(joints[joint]), axis=1))]
                d = 100.0 * np.min(np.linalg.norm(pts - tip, axis=1)) / h
                far_all.append(d)
                over += d > 3.0
                row.append("%s %.1f" % (seg, d))
            hands = {s: verts[labels == s] for s in ("leftHand", "rightHand")}
            for end in arm_ends:
                if end is None:
                    continue
                near = {s: np.min(np.linalg.norm(v - np.array(end), axis=1)) for s, v in hands.items()}
                side = min(near, key=near.get)
                crossed.append((name, inp, side))
            if a.inside:
                q = edge_samples(skeleton.last)
                share = float(np.mean(winding(verts, read_tris(os.path.join(CASES, name + ".obj")), q) > 0.5))
                shares.append((share, name, inp))
                row.append("inside %.1f %%" % (100 * share))
            print("%-22s %-5s %s" % (name, inp, "  ".join(row)))
    # Both arms' ends nearest the same hand: one arm runs on into the other hand.
    by_case = {}
    for name, inp, side in crossed:
        by_case.setdefault((name, inp), []).append(side)
    runs_on = [k for k, s in by_case.items() if len(set(s)) < len(s)]
    print("tips: %d, more than 3 %% away: %d, median %.2f %%, worst %.2f %%"
          % (len(far_all), over, float(np.median(far_all)), max(far_all)))
    if shares:
        low = sorted(shares)[:5]
        print("edge samples inside: median %.1f %%, %d of %d inputs under 99 %%; lowest: %s"
              % (100 * float(np.median([x[0] for x in shares])), sum(x[0] < 0.99 for x in shares),
                 len(shares), ", ".join("%s %s %.1f %%" % (n, i, 100 * s) for s, n, i in low)))
    print("arm chains ending in the other side's hand:",
          ", ".join("%s (%s)" % k for k in runs_on) or "none")


if __name__ == "__main__":
    main()
