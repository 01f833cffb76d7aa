#!/usr/bin/env python3
"""Compares slicerig's geodesic slicing with the paper's method as written
(`--slicing horizontal`) on the shared dev cases, and writes the README's table.

For each mode (the geodesic default; the horizontal mode at its default and at each
row of the paper's Table 3) and each set (data/humans as scan, dense cloud and mesh;
data/rigged as mesh):

- five-ended trees: `slicerig skeleton` succeeds and its skeleton is a tree with five
  ends (the horizontal mode: the paper's own skeleton, before naming);
- inside: the share of the skeleton's nodes inside the body's mesh (NAME.obj), by the
  generalised winding number, over the skeletons made;
- joint error (median over the joints of the rigs written, % of height) and PCK@5
  (every case's 15 joints; a refused scan counts as 15 misses), by the shared scorer;
- time: the median wall time of a rig, from the scorer.

    .venv/bin/python tools/compare_slicing.py [--bin target/release/slicerig]
        [--out /tmp/compare] [--readme README.md] [--only apose]

Slow (about ten minutes on two cores): it is not part of CI.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile, time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("SLICERIG_SHARED", ROOT.parent / "shared"))
HUMANS, RIGGED = SHARED / "data" / "humans", SHARED / "data" / "rigged"
SCORE = SHARED / "eval" / "score.py"

# (label, extra flags). Table 3 of the paper: (m_layerTotal, mesh size μ in m,
# interpolation points) for its five models.
TABLE_3 = [(45, 0.015, 9), (23, 0.03, 7), (35, 0.023, 5), (22, 0.015, 5), (25, 0.03, 9)]
MODES = [("geodesic (default)", [])] + [
    ("horizontal, default: 30 layers, μ 0.02 m, 7 points", ["--slicing", "horizontal"])
] + [
    (f"horizontal, Table 3: {m} layers, μ {mu} m, {k} points",
     ["--slicing", "horizontal", "--layers", str(m), "--grid-size", str(mu),
      "--interpolation-points", str(k)])
    for m, mu, k in TABLE_3
]
SETS = [("humans, scan", HUMANS, "scan", "_scan.ply"), ("humans, dense cloud", HUMANS, "cloud", ".ply"),
        ("humans, mesh", HUMANS, "mesh", ".obj"), ("rigged, mesh", RIGGED, "mesh", ".obj")]
MARK_BEGIN, MARK_END = "<!-- compare_slicing: begin -->", "<!-- compare_slicing: end -->"


def cases(folder, only):
    names = sorted(p.name[: -len(".joints.json")] for p in folder.glob("*.joints.json"))
    return [n for n in names if not only or any(o in n for o in only)]


def read_obj(path):
    v, f = [], []
    for line in open(path, encoding="utf-8", errors="replace"):
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) for t in line.split()[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            f.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.array(v), np.array(f)


def winding(verts, faces, pts):
    """Generalised winding number of the mesh around each point."""
    tri = verts[faces]
    out = np.zeros(len(pts))
    for k, p in enumerate(pts):
        a, b, c = (tri[:, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la \
            + np.einsum("ij,ij->i", c, a) * lb
        out[k] = np.arctan2(num, den).sum() / (2 * np.pi)
    return out


def skeleton_stats(binary, flags, folder, names, suffix, tmp):
    """Five-ended trees and the inside share, from `slicerig skeleton`."""
    five, inside, made = 0, [], 0
    for n in names:
        out = tmp / f"{n}.json"
        r = subprocess.run([binary, "skeleton", str(folder / f"{n}{suffix}"), "-o", str(out),
                            "--force", "-q"] + flags, capture_output=True)
        if r.returncode != 0:
            continue
        made += 1
        sk = json.load(open(out))
        if "paper" in sk:
            ok = sk["paper"]["tree"] and sk["paper"]["ends"] == 5
        else:
            deg = [nd["degree"] for nd in sk["nodes"]]
            ok = len(sk["edges"]) + 1 == len(deg) and sum(d == 1 for d in deg) == 5
        five += ok
        v, f = read_obj(folder / f"{n}.obj")
        pts = np.array([nd["position"] for nd in sk["nodes"]])
        inside.append(float(np.mean(winding(v, f, pts) > 0.5)) if len(pts) else 0.0)
    return five, made, inside


def joint_stats(binary, flags, folder, kind, only, tmp):
    rows_file = tmp / "rows.json"
    cmd = f"{binary} rig {{input}} -o {{output}} --frame input --naming vrm " + " ".join(flags)
    args = [sys.executable, str(SCORE), "--cases", str(folder), "--input", kind, "--cmd", cmd,
            "--json", str(rows_file)]
    if only:
        args += ["--only", ",".join(only)]
    subprocess.run(args, capture_output=True, check=False)
    rows = json.load(open(rows_file))
    errs, hits, total, times, written = [], 0, 0, [], 0
    for r in rows:
        times.append(r["seconds"])
        total += 15
        if r["exit"] != 0:
            continue
        written += 1
        e = [x for x in r["joints"].values() if x is not None]
        errs.extend(e)
        hits += sum(x <= 5.0 for x in e)
    return {"written": written, "cases": len(rows),
            "median": statistics.median(errs) if errs else None,
            "pck5": 100.0 * hits / max(total, 1), "time": statistics.median(times) if times else None,
            "rows": rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "slicerig"))
    ap.add_argument("--out", default=None, help="keep the skeletons and per-case rows here")
    ap.add_argument("--readme", default=None, help="replace the table between the markers in this file")
    ap.add_argument("--only", default="", help="comma-separated substrings of case names")
    a = ap.parse_args()
    only = [o for o in a.only.split(",") if o]
    base = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="compare_slicing_"))
    lines = ["| mode | set | five-ended trees | nodes inside | rigs written | joint error median | PCK@5 | time |",
             "|---|---|---|---|---|---|---|---|"]
    per_pose = {}
    t0 = time.time()
    for mi, (mode, flags) in enumerate(MODES):
        for label, folder, kind, suffix in SETS:
            names = cases(folder, only)
            if not names:
                continue
            tmp = base / f"m{mi}" / kind / folder.name
            tmp.mkdir(parents=True, exist_ok=True)
            five, made, inside = skeleton_stats(a.bin, flags, folder, names, suffix, tmp)
            j = joint_stats(a.bin, flags, folder, kind, only, tmp)
            ins = f"{100 * statistics.median(inside):.1f} %" if inside else "—"
            med = f"{j['median']:.2f} %" if j["median"] is not None else "—"
            tm = f"{j['time']:.2f} s" if j["time"] is not None else "—"
            lines.append(f"| {mode} | {label} | {five} / {len(names)} | {ins} | {j['written']} / {j['cases']} "
                         f"| {med} | {j['pck5']:.1f} | {tm} |")
            for r in j["rows"]:
                pose = r["case"].split("_", 1)[-1] if folder == HUMANS else "rigged"
                per_pose.setdefault((mi, pose), []).append(r["exit"] == 0)
            print(lines[-1], flush=True)
    poses = sorted({p for _, p in per_pose})
    lines += ["", "Rigs written per pose (all inputs of that pose), geodesic / horizontal default:", "",
              "| pose | " + " | ".join(poses) + " |", "|---" * (len(poses) + 1) + "|",
              "| written | " + " | ".join(
                  f"{sum(per_pose.get((0, p), []))} / {sum(per_pose.get((1, p), []))} of {len(per_pose.get((0, p), []))}"
                  for p in poses) + " |"]
    table = "\n".join(lines)
    print(table)
    print(f"({time.time() - t0:.0f} s)")
    if a.readme:
        text = open(a.readme, encoding="utf-8").read()
        i, k = text.find(MARK_BEGIN), text.find(MARK_END)
        if i < 0 or k < 0:
            sys.exit(f"{a.readme}: no {MARK_BEGIN} … {MARK_END} markers")
        text = text[: i + len(MARK_BEGIN)] + "\n" + table + "\n" + text[k:]
        open(a.readme, "w", encoding="utf-8").write(text)


if __name__ == "__main__":
    main()
