"""Shapes that are not one standing human, to check that slicerig refuses them (exit 2).

    .venv/bin/python tools/nonhumans.py OUT [--points 60000] [--seed 7] [--trim] [--no-png]

writes, for every shape NAME, OUT/NAME.obj (the parts' closed meshes, concatenated; with
--trim only their faces outside every other part, as a scan's single skin would be) and
OUT/NAME.ply (binary little-endian float x y z: NPOINTS samples, uniform by area over the
outside of the union, i.e. samples that fall inside another part are dropped), and, if
matplotlib is present, OUT/png/NAME.png (front and side views of the cloud).

Shapes, in metres, +y up, +z the front, resting on y = 0: an airplane (lying flat, nose
up on its tail, rolled onto a wingtip, tilted at random), a teddy bear (0.5 m, and the
same bear 1.7 m tall), a dog, a horse, a dog rearing on its hind legs, a chair, a table,
a tree, a starfish lying flat, a 1.7 m five-armed star standing up, a cross of two
capsules, a stick figure with 2.5x long arms, a three-armed humanoid, and
capsule_human: a 1.75 m A-pose doll of capsules, the POSITIVE control, which should rig.
Seeded: the same files every run. Needs numpy and trimesh (the test venv).
"""
import argparse
import math
import os

import numpy as np
import trimesh

EPS = 2e-3  # a sample counts as inside another part only when this deep in it


# Each part is (closed trimesh, inside(points) -> bool array), in the shape's own frame.
def capsule(a, b, r):
    a, b = np.asarray(a, float), np.asarray(b, float)
    ab = b - a
    m = trimesh.creation.capsule(height=np.linalg.norm(ab), radius=r, count=[24, 24])
    m.apply_transform(trimesh.geometry.align_vectors([0, 0, 1], ab / np.linalg.norm(ab)))
    m.apply_translation((a + b) / 2)

    def inside(p):
        t = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
        return np.linalg.norm(p - (a + t[:, None] * ab), axis=1) < r - EPS

    return m, inside


def ellipsoid(c, radii, rot=None):
    c, radii = np.asarray(c, float), np.asarray(radii, float)
    rot = np.eye(3) if rot is None else np.asarray(rot, float)
    m = trimesh.creation.icosphere(subdivisions=3)
    m.vertices = (m.vertices * radii) @ rot.T + c

    def inside(p):
        return np.linalg.norm((p - c) @ rot / radii, axis=1) < 1 - EPS / radii.min()

    return m, inside


def hexahedron(corners):
    """A convex solid from 8 corners: bottom face 0-3, then the top face 4-7 above it."""
    f = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
         [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
    m = trimesh.Trimesh(np.asarray(corners, float), f)
    if m.volume < 0:
        m.invert()
    normals, origins = m.face_normals.copy(), m.triangles[:, 0].copy()

    def inside(p):
        return np.all(np.einsum("pfk,fk->pf", p[:, None, :] - origins[None], normals) < -EPS, 1)

    return m, inside


def box(c, ext):
    s = np.array([[-1, -1, -1], [1, -1, -1], [1, -1, 1], [-1, -1, 1],
                  [-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]])
    return hexahedron(s * np.asarray(ext, float) / 2 + np.asarray(c, float))


def wing(root, tip, root_chord, tip_chord, root_thick, tip_thick, normal=(0, 1, 0)):
    """A tapered flat panel from the leading edge at root to the leading edge at tip; the
    chord runs along -z (backwards), the thickness along normal."""
    root, tip, n = np.asarray(root, float), np.asarray(tip, float), np.asarray(normal, float)
    back = np.array([0, 0, -1.0])
    lo = [root - n * root_thick / 2, root - n * root_thick / 2 + back * root_chord,
          tip - n * tip_thick / 2 + back * tip_chord, tip - n * tip_thick / 2]
    hi = [q + n * t for q, t in zip(lo, [root_thick, root_thick, tip_thick, tip_thick])]
    return hexahedron(lo + hi)


def rot_x(deg, axis=(1, 0, 0)):  # a 4x4 turn about x (or axis)
    return trimesh.transformations.rotation_matrix(math.radians(deg), axis)


# ----------------------------------------------------------------------------- shapes
def airplane():
    p = [capsule([0, 0, -0.8], [0, 0, 0.8], 0.1)]  # 1.8 m nose (+z) to tail
    for s in (1, -1):  # swept wings with a little dihedral, then the tailplane
        p += [wing([0, -0.02, 0.3], [s * 0.95, 0.03, -0.1], 0.5, 0.18, 0.06, 0.025),
              wing([0, 0.0, -0.62], [s * 0.38, 0.02, -0.8], 0.24, 0.1, 0.035, 0.02)]
    return p + [wing([0, 0.05, -0.55], [0, 0.42, -0.78], 0.28, 0.12, 0.035, 0.02, (1, 0, 0))]


def teddy_bear(scale=1.0):
    k = 0.5 * scale  # modelled 1 unit tall
    e = lambda c, r: ellipsoid(np.array(c) * k, np.array(r) * k)  # noqa: E731
    c = lambda a, b, r: capsule(np.array(a) * k, np.array(b) * k, r * k)  # noqa: E731
    p = [e((0, 0.42, 0), (0.2, 0.24, 0.18)),  # round belly
         e((0, 0.78, 0.01), (0.17, 0.16, 0.16)),  # big head
         e((0, 0.74, 0.15), (0.07, 0.055, 0.06))]  # snout
    for s in (1, -1):
        p += [e((s * 0.13, 0.92, -0.01), (0.06, 0.06, 0.03)),  # ears
              c((s * 0.16, 0.55, 0.02), (s * 0.3, 0.38, 0.08), 0.055),  # fat short arm
              c((s * 0.1, 0.22, 0.02), (s * 0.12, 0.07, 0.06), 0.07),  # fat short leg
              e((s * 0.12, 0.05, 0.1), (0.065, 0.05, 0.09))]  # foot
    return p


def quadruped(k=1.0, leg=0.55, neck_up=0.35, pitch=0.0):
    """A dog (k 1) or, bigger, longer-legged and longer-necked, a horse; pitch (degrees)
    rears the body up about the hind hips, the hind legs staying straight down."""
    hip = np.array([0, leg, -0.36]) * k
    rot = rot_x(-pitch)[:3, :3]
    B = lambda v: hip + rot @ (np.asarray(v, float) * k - hip)  # noqa: E731 -- body frame
    p = [capsule(B([0, leg, -0.35]), B([0, leg, 0.35]), 0.17 * k)]
    for x in (0.1, -0.1):
        hind, fore = B([x, leg, -0.36]), B([x, leg, 0.36])
        fore_foot = B([x, 0.05, 0.36]) if pitch < 30 else fore + np.array([0, -0.3, 0.2]) * k
        for top, foot, r in [(hind, np.array([x, 0.05, -0.36]) * k, 0.055),
                             (fore, fore_foot, 0.05)]:
            p += [capsule(top, foot, r * k), ellipsoid(foot + np.array([0, -0.01, 0.04]) * k,
                                                       np.array([0.05, 0.04, 0.08]) * k)]
    nt = np.array([0, leg + neck_up, 0.62])  # top of the neck, in the body frame / k
    p += [capsule(B([0, leg + 0.05, 0.35]), B(nt), 0.08 * k),
          ellipsoid(B(nt + [0, 0.02, 0.06]), [0.09 * k, 0.09 * k, 0.12 * k], rot),  # head
          capsule(B(nt + [0, 0, 0.12]), B(nt + [0, -0.04, 0.28]), 0.05 * k),  # muzzle
          capsule(B([0, leg + 0.05, -0.45]), B([0, leg + 0.3, -0.75]), 0.03 * k)]  # tail
    return p + [ellipsoid(B(nt + [s * 0.06, 0.1, 0.02]), np.array([0.025, 0.06, 0.03]) * k, rot)
                for s in (1, -1)]  # ears


def furniture(top, ext, leg, inset, back=False):
    """A chair (back) or a table: a top board of extents ext at height top, four legs."""
    p = [box([0, top, 0], ext)] + [box([sx * (ext[0] / 2 - inset), (top - ext[1] / 2) / 2,
                                        sz * (ext[2] / 2 - inset)], [leg, top - ext[1] / 2, leg])
                                   for sx in (1, -1) for sz in (1, -1)]
    return p + ([box([0, top + 0.25, inset - ext[2] / 2], [ext[0], 0.5, 0.04])] if back else [])


def tree(rng):
    p = [capsule([0, 0, 0], [0, 1.3, 0], 0.11)]
    for i in range(5):
        az = i * 2 * math.pi / 5 + rng.uniform(-0.3, 0.3)
        d = np.array([math.cos(az), rng.uniform(0.55, 1.0), math.sin(az)])
        start = np.array([0, rng.uniform(0.9, 1.3), 0])
        end = start + d / np.linalg.norm(d) * rng.uniform(0.7, 1.0)
        p.append(capsule(start, end, 0.05))
        for _ in range(2):  # two twigs off each branch
            t = start + (end - start) * rng.uniform(0.5, 0.8)
            tw = d / np.linalg.norm(d) + rng.normal(0, 0.6, 3)
            p.append(capsule(t, t + tw / np.linalg.norm(tw) * 0.35, 0.025))
    return p


def star(radius, thick, standing):
    """Five tapered arms and a hub in the xz plane (lying); standing: in the xy plane."""
    hub = trimesh.creation.cylinder(radius=radius * 0.22, height=thick, sections=40)
    hub.apply_transform(rot_x(90))
    t = np.array([0, 1.0, 0])
    p = [(hub, lambda q: (np.hypot(q[:, 0], q[:, 2]) < radius * 0.22 - EPS)
          & (np.abs(q[:, 1]) < thick / 2 - EPS))]
    for i in range(5):
        a = math.pi / 2 + i * 2 * math.pi / 5
        d, side = np.array([math.cos(a), 0, math.sin(a)]), np.array([-math.sin(a), 0, math.cos(a)])
        w0, w1 = radius * 0.18, radius * 0.04
        lo = [-side * w0 - t * thick / 2, side * w0 - t * thick / 2,  # root, then the thinner tip
              d * radius + side * w1 - t * thick / 4, d * radius - side * w1 - t * thick / 4]
        hi = [lo[0] + t * thick, lo[1] + t * thick, lo[2] + t * thick / 2, lo[3] + t * thick / 2]
        p.append(hexahedron(lo + hi))
    return p, rot_x(-90) if standing else np.eye(4)  # standing: one arm up, two as legs


def cross():
    return [capsule([0, 0.06, 0], [0, 1.69, 0], 0.06), capsule([-0.6, 1.3, 0], [0.6, 1.3, 0], 0.06)]


def humanoid(arm_scale=1.0, thin=None, third_arm=False, arm_drop=45):
    """The capsule doll: 1.75 m, A-pose; thin: one radius for every limb (a stick figure)."""
    r = (lambda v: thin) if thin else (lambda v: v)  # noqa: E731
    p = [ellipsoid([0, 1.635, 0.01], [0.085, 0.11, 0.1]),  # head, top at 1.745
         capsule([0, 1.42, 0], [0, 1.54, 0.0], r(0.05))]  # neck
    if thin:  # spine, shoulder bar and pelvis bar
        p += [capsule([0, 0.92, 0], [0, 1.42, 0], thin),
              capsule([-0.16, 1.42, 0], [0.16, 1.42, 0], thin),
              capsule([-0.095, 0.92, 0], [0.095, 0.92, 0], thin)]
    else:  # chest, belly, hips
        p += [ellipsoid([0, 1.3, 0], [0.18, 0.19, 0.11]),
              ellipsoid([0, 1.06, 0], [0.16, 0.14, 0.1]),
              ellipsoid([0, 0.93, 0], [0.17, 0.11, 0.11])]
    arms = [(0.16, 1.42, arm_drop), (-0.16, 1.42, arm_drop)] + [(0.14, 1.2, 65)] * third_arm
    for x, y, drop in arms:
        s, dr = np.sign(x), math.radians(drop)
        sh, d = np.array([x, y, 0]), np.array([s * math.cos(dr), -math.sin(dr), 0])
        el = sh + d * 0.3 * arm_scale
        wr = el + d * 0.26 * arm_scale
        hand = np.column_stack([d, np.cross([0, 0, 1], d), [0, 0, 1]])  # long along d, flat in z
        p += [capsule(sh, el, r(0.045)), capsule(el, wr, r(0.037)),
              ellipsoid(wr + d * 0.08, [0.09, 0.045, 0.025], hand)]
    for s in (1, -1):
        hip, knee, ank = [s * 0.095, 0.92, 0], [s * 0.1, 0.5, 0.01], [s * 0.1, 0.09, 0]
        p += [capsule(hip, knee, r(0.075)), capsule(knee, ank, r(0.05)),
              box([s * 0.1, 0.04, 0.06], [0.09, 0.08, 0.25])]
    return p


def shapes(rng):
    """[(name, parts[, 4x4 transform put on the whole])]"""
    tilt = trimesh.transformations.random_rotation_matrix(rng.random(3))
    return [("airplane_flat", airplane()),
            ("airplane_nose_up", airplane(), rot_x(-90)),
            ("airplane_rolled", airplane(), rot_x(90, (0, 0, 1))),
            ("airplane_tilted", airplane(), tilt),
            ("teddy_bear", teddy_bear()),
            ("teddy_bear_big", teddy_bear(3.4)),
            ("dog", quadruped()),
            ("horse", quadruped(1.7, 0.6, 0.45)),
            ("dog_rearing", quadruped(pitch=70)),
            ("chair", furniture(0.45, [0.46, 0.04, 0.44], 0.04, 0.03, back=True)),
            ("table", furniture(0.73, [1.2, 0.04, 0.8], 0.06, 0.05)),
            ("tree", tree(rng)),
            ("starfish", *star(0.35, 0.08, False)),
            ("star_standing", *star(0.87, 0.22, True)),
            ("cross", cross()),
            ("stick_figure_long_arms", humanoid(2.5, thin=0.03, arm_drop=30)),
            ("three_armed_humanoid", humanoid(third_arm=True)),
            ("capsule_human", humanoid())]


# ----------------------------------------------------------------------------- output
def sample_union(parts, n, rng):
    """n points uniform by area over the part surfaces that lie inside no other part."""
    total, keep = sum(m.area for m, _ in parts), []
    for i, (m, _) in enumerate(parts):
        k, tri = int(3 * n * m.area / total) + 10, m.triangles
        f = rng.choice(len(tri), k, p=m.area_faces / m.area)
        u, v = rng.random(k), rng.random(k)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        a = tri[f, 0]
        pts = a + u[:, None] * (tri[f, 1] - a) + v[:, None] * (tri[f, 2] - a)
        keep.append(pts[~hidden(parts, i, pts)])
    pts = np.concatenate(keep)
    return pts[rng.choice(len(pts), n, replace=False)]  # fails if < n: parts buried in others


def write_ply(path, pts, name):
    with open(path, "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\n"
                + f"comment slicerig tools/nonhumans.py: {name}\n".encode()
                + f"element vertex {len(pts)}\n".encode()
                + b"property float x\nproperty float y\nproperty float z\nend_header\n")
        f.write(np.asarray(pts, dtype="<f4").tobytes())


def render(plt, path, pts, name):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(8, 4.4))
    q = pts[:: max(1, len(pts) // 15000)]
    for ax, i, depth, label in [(axes[0], 0, q[:, 2], "front: x, y"),
                                (axes[1], 2, -q[:, 0], "side: z, y")]:
        ax.scatter(q[:, i], q[:, 1], s=0.3, c=depth, cmap="viridis")  # colour: nearer is lighter
        ax.set(aspect="equal", title=label)
        ax.grid(alpha=0.3)
    fig.suptitle(name)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def hidden(parts, i, pts):
    """Which of pts (on part i) lie inside another part."""
    return np.any([inside(pts) for j, (_, inside) in enumerate(parts) if j != i], axis=0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--points", type=int, default=60000)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--trim", action="store_true", help="OBJ: drop the faces inside other "
                    "parts (the outside of the union, open along the seams)")
    ap.add_argument("--no-png", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None  # no pictures
    plt = None if args.no_png else plt
    for name, parts, *tf in shapes(rng):
        tf = tf[0] if tf else np.eye(4)
        assert all(m.is_watertight and m.volume > 0 for m, _ in parts), name
        pts = trimesh.transform_points(sample_union(parts, args.points, rng), tf)
        meshes = [m.copy() for m, _ in parts]
        for i, m in enumerate(meshes if args.trim else []):
            m.update_faces(~hidden(parts, i, m.triangles_center))
            m.remove_unreferenced_vertices()
        mesh = trimesh.util.concatenate(meshes).apply_transform(tf)
        pts[:, 1] -= mesh.bounds[0][1]  # rest every shape on y = 0
        mesh.apply_translation([0, -mesh.bounds[0][1], 0])
        with open(os.path.join(args.out, name + ".obj"), "w") as f:
            f.write(trimesh.exchange.obj.export_obj(mesh, include_normals=False,
                                                    header=f"slicerig tools/nonhumans.py: {name}"))
        write_ply(os.path.join(args.out, name + ".ply"), pts, name)
        if plt:
            render(plt, os.path.join(args.out, "png", name + ".png"), pts, name)
        ext = " x ".join(f"{e:.2f}" for e in mesh.bounds[1] - mesh.bounds[0])
        print(f"{name:24s} {len(mesh.faces):6d} faces  {ext} m")


if __name__ == "__main__":
    main()
