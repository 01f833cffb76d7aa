"""Clothed and long-haired MakeHuman bodies, with ground truth: the scanner sees cloth.

    .venv/bin/python tools/mhclothes.py GIT_DIR ASSETS_DIR OUT [--only SUBSTR]

GIT_DIR is a bare git snapshot of makehumancommunity/makehuman, ASSETS_DIR one of
makehumancommunity/makehuman-assets (CC0 clothes and hair). The bodies and poses are
tools/mhsets.py's (4 bodies not in the dev set); each is dressed in one of OUTFITS, fitted
the way MakeHuman fits a proxy (.mhclo: each garment vertex a weighted sum of three body
or helper vertices plus an offset scaled by the body's size, the offset turned with the
triangle of those three vertices when the body is posed). Writes OUT/clothed/:

  NAME.obj          the body and its garments, one mesh (garments are pieces of their own)
  NAME_scan.ply     a 4-view scan of that (mhgen.scan): only the outside is seen, cloth
                    where there is cloth
  NAME.joints.json  the body's joints (the truth is the body under the cloth)
  cases.txt

Cases: every body x OUTFITS x CLOTHED_POSES. Seeded by a CRC of the case name, as
mhsets.py. Needs numpy and bpy (mathutils' BVH ray casts): the test venv.
"""
import argparse
import os
import subprocess
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mhsets  # noqa: E402
from mhsets import mhgen  # noqa: E402

# Garments by outfit: paths in makehuman-assets without the extension.
OUTFITS = {
    "suit": ["base/clothes/male_casualsuit01/male_casualsuit01"],
    "dress": ["base/clothes/female_elegantsuit01/female_elegantsuit01"],
    "long_hair": ["base/hair/long01/long01", "base/clothes/female_casualsuit01/female_casualsuit01"],
    # MakeHuman's skirt helper: the tube its skirts are fitted to, from the waist down
    # over both legs (a long skirt that joins the legs down to the calves).
    "long_skirt": ["debug/clothes/helpersdebug/skirthelper"],
}
CLOTHED_POSES = ["apose", "arms_down", "hands_on_thighs"]


def show(repo, path):
    return subprocess.run(["git", "--git-dir", repo, "show", "HEAD:" + path],
                          check=True, capture_output=True).stdout.decode("utf-8", "replace")


def read_mhclo(text):
    """(scales {axis: (v1, v2, d)}, refs [n, 3] int, weights [n, 3], offsets [n, 3])."""
    scales, refs, weights, offsets = {}, [], [], []
    in_verts = False
    for line in text.splitlines():
        w = line.split()
        if not w or w[0].startswith("#"):
            continue
        if w[0] in ("x_scale", "y_scale", "z_scale"):
            scales["xyz".index(w[0][0])] = (int(w[1]), int(w[2]), float(w[3]))
        elif w[0] == "verts":
            in_verts = True
        elif w[0] == "delete_verts":
            in_verts = False
        elif in_verts and len(w) == 9 and w[0].isdigit():
            refs.append([int(x) for x in w[:3]])
            weights.append([float(x) for x in w[3:6]])
            offsets.append([float(x) for x in w[6:9]])
        elif in_verts and len(w) == 1 and w[0].isdigit():
            refs.append([int(w[0])] * 3)
            weights.append([1.0, 0.0, 0.0])
            offsets.append([0.0, 0.0, 0.0])
        # Other lines inside the block (a material) are passed over.
    return scales, np.array(refs), np.array(weights), np.array(offsets)


def read_faces(text):
    """Triangles of an OBJ's faces (polygons fanned), 0-based."""
    tris = []
    for line in text.splitlines():
        if line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            tris += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(tris, int)


def frames(P, refs):
    """An orthonormal frame per reference triangle (edge, in-plane normal, normal)."""
    a, b, c = P[refs[:, 0]], P[refs[:, 1]], P[refs[:, 2]]
    e = b - a
    n = np.cross(b - a, c - a)
    # Degenerate triangles (a single reference) keep the identity frame.
    bad = (np.linalg.norm(e, axis=1) < 1e-9) | (np.linalg.norm(n, axis=1) < 1e-12)
    e[bad] = [1.0, 0.0, 0.0]
    n[bad] = [0.0, 0.0, 1.0]
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return np.stack([e, np.cross(n, e), n], axis=2)  # columns


def fit(rest, posed, garment):
    """A garment's vertices on the posed body (MakeHuman's units, as `posed`)."""
    scales, refs, weights, offsets = garment
    scale = np.ones(3)
    for axis, (v1, v2, d) in scales.items():
        scale[axis] = abs(rest[v1, axis] - rest[v2, axis]) / d
    base = np.einsum("nk,nkd->nd", weights, posed[refs])
    # The offset, set in the rest triangle's frame, turned with the posed triangle.
    turn = frames(posed, refs) @ np.transpose(frames(rest, refs), (0, 2, 1))
    return base + np.einsum("nij,nj->ni", turn, offsets * scale)


def posed_all(git, assets, body, pose):
    """Every vertex of the base mesh, helpers included, posed (MakeHuman's units)."""
    V, F, skel, weights = assets
    # mhgen.build keeps the vertices its faces use: one degenerate face per vertex
    # keeps them all, in order.
    every = np.repeat(np.arange(len(V))[:, None], 3, axis=1)
    mhgen.SHAPES["dev"].update(mhsets.BODIES)
    key = body + "/" + pose
    mhgen.POSES[key] = {**mhsets.POSES.get(pose, {}),
                        **mhsets.FITTED.get(pose, {}).get(body, {})}
    P, _, _, _ = mhgen.build(git, (V, np.vstack([F, every]), skel, weights), body, key)
    return P


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("git"); ap.add_argument("assets_git"); ap.add_argument("out")
    ap.add_argument("--only", default="", help="keep the cases whose names contain this")
    a = ap.parse_args()
    assets = mhgen.load_assets(a.git)
    garments = {}
    for outfit, paths in OUTFITS.items():
        garments[outfit] = [(read_mhclo(show(a.assets_git, p + ".mhclo")),
                             read_faces(show(a.assets_git, p + ".obj"))) for p in paths]
    out = os.path.join(a.out, "clothed")
    os.makedirs(out, exist_ok=True)
    index = []
    for body in mhsets.BODIES:
        rest = posed_all(a.git, assets, body, "apose")
        for pose in CLOTHED_POSES:
            # The body as tools/mhsets.py makes it (metres, on its floor), and the same
            # lift and scale for the garments.
            P, F, gt, _, height, _ = mhsets.make(a.git, assets, body, pose)
            full = posed_all(a.git, assets, body, pose)
            used = np.unique(assets[1])
            lift = P[0] - full[used[0]] * 0.1
            for outfit in OUTFITS:
                name = "%s_%s_%s" % (body, outfit, pose)
                if a.only not in name:
                    continue
                pts, faces = [P], [F]
                count = len(P)
                for garment, tris in garments[outfit]:
                    g = fit(rest, full, garment) * 0.1 + lift
                    pts.append(g); faces.append(tris + count); count += len(g)
                Pc, Fc = np.vstack(pts), np.vstack(faces)
                mhgen.write_obj(os.path.join(out, name + ".obj"), Pc, Fc)
                rng = np.random.default_rng(zlib.crc32((name + "/scan").encode()))
                mhgen.write_ply(os.path.join(out, name + "_scan.ply"),
                                mhgen.scan(Pc, Fc, mhsets.SAMPLES, rng, height))
                mhsets.write_truth(os.path.join(out, name + ".joints.json"),
                                   name, body, pose, height, gt)
                index.append(name)
                print("clothed", name, flush=True)
    with open(os.path.join(out, "cases.txt"), "w") as f:
        f.write("".join(n + "\n" for n in index))


if __name__ == "__main__":
    main()
