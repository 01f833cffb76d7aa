"""Measures issue #18's reach on the shared dev cases: how far the skeleton's chains stop
short of the body's extremities, and whether an arm's chain ends in the other hand.

    .venv/bin/python tools/reach.py [--input mesh,cloud] [--bin target/release/slicerig]

For each case of ../shared/data/humans and each input, runs `slicerig skeleton` and reads
its JSON (nodes, each chain's points beyond its nodes and its surface tip). For the hand,
foot and head segments of NAME.segments.txt, the tip is the segment's vertex of NAME.obj
farthest from the segment's joint (NAME.joints.json); its distance to the nearest
skeleton node, beyond point or tip point is printed in % of the height, against the
issue's 3 %. An arm chain whose end lies nearest the other side's hand is named.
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


def skeleton(binary, source, out):
    subprocess.run([binary, "skeleton", source, "-o", out, "--force", "-q"], check=True)
    sk = json.load(open(out))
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
    a = ap.parse_args()
    names = sorted(f[:-12] for f in os.listdir(CASES) if f.endswith(".joints.json"))
    tmp = tempfile.mkdtemp()
    far_all, over, crossed = [], 0, []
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
            print("%-22s %-5s %s" % (name, inp, "  ".join(row)))
    # Both arms' ends nearest the same hand: one arm runs on into the other hand.
    by_case = {}
    for name, inp, side in crossed:
        by_case.setdefault((name, inp), []).append(side)
    runs_on = [k for k, s in by_case.items() if len(set(s)) < len(s)]
    print("tips: %d, more than 3 %% away: %d, median %.2f %%, worst %.2f %%"
          % (len(far_all), over, float(np.median(far_all)), max(far_all)))
    print("arm chains ending in the other side's hand:",
          ", ".join("%s (%s)" % k for k in runs_on) or "none")


if __name__ == "__main__":
    main()
