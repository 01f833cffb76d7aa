#!/usr/bin/env python3
"""The textured test sample: MakeHuman's CC0 base mesh with its own UV layout, and a
painted colour texture that shows where each UV lands.

usage: make_textured_sample.py GIT_DIR OUT_DIR

GIT_DIR: a bare git snapshot of makehumancommunity/makehuman (its assets are CC0).
Writes OUT_DIR/textured.obj (the body group only, vertices compacted in file order, in
metres, with its `vt` and `f v/vt` corners), textured.mtl (one material, map_Kd) and
textured.png: each body region (head, torso, each arm, each leg) in its own colour, under a
checker, painted through the faces' UVs. A vertex that took a wrong UV shows the wrong
region's colour on the body. Needs numpy and PIL.
"""
import json, os, subprocess, sys
import numpy as np
from PIL import Image, ImageDraw

SIZE = 1024
CELLS = 32          # checker cells per side
COLOURS = {         # sRGB
    "head": (235, 200, 60), "torso": (120, 140, 200),
    "arm.L": (220, 60, 50), "arm.R": (60, 180, 80),
    "leg.L": (50, 90, 220), "leg.R": (200, 70, 200),
}

def show(git, path):
    return subprocess.check_output(
        ["git", "--git-dir", git, "show", "HEAD:makehuman/data/" + path]).decode()

def region_of(bone):
    side = bone[-2:] if bone[-2:] in (".L", ".R") else ""
    if any(k in bone for k in ("arm", "wrist", "finger", "metacarpal", "shoulder", "clavicle")):
        return "arm" + side if side else "torso"
    if any(k in bone for k in ("leg", "foot", "toe")):
        return "leg" + side if side else "torso"
    if any(k in bone for k in ("head", "neck", "jaw", "eye", "tongue", "oris", "oculi",
                               "orbicularis", "levator", "risorius", "special")):
        return "head"
    return "torso"

def read_body(git):
    V, T, faces, group = [], [], [], None
    for line in show(git, "3dobjs/base.obj").splitlines():
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("vt "):
            T.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f ") and group == "body":
            faces.append([tuple(int(i) - 1 for i in c.split("/")[:2]) for c in line.split()[1:]])
    return np.array(V), np.array(T), faces

def vertex_regions(git, n):
    weights = json.loads(show(git, "rigs/default_weights.mhw"))["weights"]
    best = np.zeros(n); region = np.array(["torso"] * n, dtype=object)
    for bone, pairs in weights.items():
        for i, w in pairs:
            if i < n and w > best[i]:
                best[i], region[i] = w, region_of(bone)
    return region

def paint(T, faces, region):
    img = Image.new("RGB", (SIZE, SIZE), (128, 128, 128))
    draw = ImageDraw.Draw(img)
    for f in faces:
        names = [region[v] for v, _ in f]
        r = max(set(names), key=names.count)
        poly = [(T[t][0] * SIZE, (1.0 - T[t][1]) * SIZE) for _, t in f]
        draw.polygon(poly, fill=COLOURS[r])
    # The checker: every other cell darker, so stretching and flips show too.
    a = np.asarray(img).astype(np.float32)
    yy, xx = np.mgrid[0:SIZE, 0:SIZE] * CELLS // SIZE
    a[(xx + yy) % 2 == 1] *= 0.6
    return Image.fromarray(a.astype(np.uint8))

def main():
    git, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    V, T, faces = read_body(git)
    region = vertex_regions(git, len(V))
    used_v = sorted({v for f in faces for v, _ in f})
    used_t = sorted({t for f in faces for _, t in f})
    vmap = {v: k + 1 for k, v in enumerate(used_v)}
    tmap = {t: k + 1 for k, t in enumerate(used_t)}
    with open(os.path.join(out, "textured.obj"), "w") as f:
        f.write("# derived from the CC0 MakeHuman base mesh (body group, UV layout)\n")
        f.write("mtllib textured.mtl\n")
        f.write("".join("v %.4f %.4f %.4f\n" % tuple(0.1 * V[v]) for v in used_v))
        f.write("".join("vt %.5f %.5f\n" % tuple(T[t]) for t in used_t))
        f.write("usemtl skin\n")
        f.write("".join("f " + " ".join("%d/%d" % (vmap[v], tmap[t]) for v, t in face) + "\n"
                        for face in faces))
    with open(os.path.join(out, "textured.mtl"), "w") as f:
        f.write("# the painted region checker of make_textured_sample.py\n"
                "newmtl skin\nKd 0.8 0.8 0.8\nmap_Kd textured.png\n")
    paint(T, faces, region).save(os.path.join(out, "textured.png"), optimize=True)
    print("vertices", len(used_v), "uvs", len(used_t), "faces", len(faces))

if __name__ == "__main__":
    main()
