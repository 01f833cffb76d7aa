"""Raw 360° depth-camera clouds of clothed people, from the clothed set: issue #11's class 8.

    .venv/bin/python tools/depthcam.py CLOTHED_DIR OUT [--only SUBSTR]

CLOTHED_DIR is what tools/mhclothes.py wrote (OUT/clothed: NAME.obj, the body with its
garments, and NAME.joints.json). For each case this writes OUT/NAME_scan.ply as a
consumer depth camera turned around the person would see it, every effect at once:
4 views (only the outside, cloth where there is cloth), 1 cm noise along each camera's
ray, stray points, the top of the head missing (the cloud cut 4 % of the height below
the top, hair included), and 65,000-82,000 points. The joints are copied beside it, so
`score.py --cases OUT --input scan` and tools/score_sets.py (set `depthcam`) score it.
Seeded by a CRC of the case name. Needs numpy and bpy (the test venv).
"""
import argparse
import json
import os
import shutil
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mhsets  # noqa: E402
from mhsets import mhgen  # noqa: E402


def read_obj(path):
    verts, faces = [], []
    for line in open(path):
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(verts), np.array(faces)


def depth_camera(P, F, height, rng):
    cloud = mhsets.depth_scan(P, F, mhsets.SAMPLES, rng, height, sigma=0.01)
    top = P[:, 1].max()
    cloud = cloud[cloud[:, 1] <= top - 0.04 * height]
    keep = int(rng.integers(65000, 82001))
    if len(cloud) > keep:
        cloud = cloud[np.sort(rng.choice(len(cloud), keep, replace=False))]
    return cloud


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("clothed"); ap.add_argument("out")
    ap.add_argument("--only", default="", help="keep the cases whose names contain this")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    names = sorted(f[:-12] for f in os.listdir(a.clothed) if f.endswith(".joints.json"))
    index = []
    for name in names:
        if a.only not in name:
            continue
        P, F = read_obj(os.path.join(a.clothed, name + ".obj"))
        truth = os.path.join(a.clothed, name + ".joints.json")
        height = json.load(open(truth))["height"]
        rng = np.random.default_rng(zlib.crc32((name + "/depthcam").encode()))
        mhgen.write_ply(os.path.join(a.out, name + "_scan.ply"), depth_camera(P, F, height, rng))
        shutil.copy(truth, os.path.join(a.out, name + ".joints.json"))
        index.append(name)
        print("depthcam", name, flush=True)
    with open(os.path.join(a.out, "cases.txt"), "w") as f:
        f.write("".join(n + "\n" for n in index))


if __name__ == "__main__":
    main()
