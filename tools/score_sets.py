"""Scores slicerig on the shared cases and on every check set, and counts silent failures.

    python3 tools/score_sets.py OUT [--sets DIR] [--only NAME,NAME]

Runs ../shared/eval/score.py (rig with `--frame input --naming vrm`, no --allow-doubtful)
on data/humans (scan, cloud, mesh), data/rigged, and, where they exist under --sets
(default /work/sets), the sets made by tools/variants.py (DIR/variants), tools/mhsets.py
(DIR/poses, DIR/scanner/EFFECT; DIR/heldout with --heldout), tools/mhclothes.py (DIR/clothed) and
tools/depthcam.py (DIR/depthcam) and tools/posed.py (DIR/tosca, DIR/scape, DIR/faust) — then prints
one row per set: cases, refused (exit 2),
written with a joint more than 15 % of the height off (a silent failure: the worst bug),
joint error median, PCK@5 and PCK@10 over the written rigs and over all cases (a refusal
counts as a miss there, as score.py counts it). Per-case rows go to OUT/NAME.json.
Plain Python 3; SLICERIG_BIN picks the binary (default target/release/slicerig).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared")
BIN = os.environ.get("SLICERIG_BIN", os.path.join(ROOT, "target", "release", "slicerig"))


def sets(base):
    yield "humans_scan", os.path.join(SHARED, "data", "humans"), "scan"
    yield "humans_cloud", os.path.join(SHARED, "data", "humans"), "cloud"
    yield "humans_mesh", os.path.join(SHARED, "data", "humans"), "mesh"
    yield "rigged_mesh", os.path.join(SHARED, "data", "rigged"), "mesh"
    v = os.path.join(base, "variants")
    for name in ("turned", "torn", "noisy", "sparse"):
        yield "variants_" + name, os.path.join(v, name), "scan"
    for name in ("arms_down", "sitting"):
        for inp in ("mesh", "cloud"):
            yield "variants_%s_%s" % (name, inp), os.path.join(v, name), inp
    for inp in ("scan", "mesh", "cloud"):
        yield "poses_" + inp, os.path.join(base, "poses"), inp
    for inp in ("scan", "mesh", "cloud"):
        yield "heldout_" + inp, os.path.join(base, "heldout"), inp
    for inp in ("scan", "mesh"):
        yield "clothed_" + inp, os.path.join(base, "clothed"), inp
    yield "depthcam", os.path.join(base, "depthcam"), "scan"
    yield "tosca", os.path.join(base, "tosca"), "mesh"
    yield "scape", os.path.join(base, "scape"), "mesh"
    yield "faust", os.path.join(base, "faust"), "mesh"
    for folder in ("scanner", "heldout_scanner"):
        scanner = os.path.join(base, folder)
        if os.path.isdir(scanner):
            for effect in sorted(os.listdir(scanner)):
                yield folder + "_" + effect, os.path.join(scanner, effect), "scan"


def summary(rows):
    written = [r for r in rows if "error" not in r]
    errs = [e for r in written for e in r["joints"].values()]
    n_joints = max((len(r["joints"]) for r in written), default=14)
    all_errs = errs + [100.0] * (n_joints * (len(rows) - len(written)))
    # PCK from the rows is approximate: score.py rounds each joint to 0.01 %.

    def stats(e):
        if not e:
            return float("nan"), float("nan"), float("nan")
        return (statistics.median(e), 100.0 * sum(x <= 5 for x in e) / len(e),
                100.0 * sum(x <= 10 for x in e) / len(e))
    silent = [r["case"] for r in written if r["max"] > 15]
    return len(rows), len(rows) - len(written), silent, stats(errs), stats(all_errs)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--sets", default="/work/sets")
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    cmd = BIN + " rig {input} -o {output} --frame input --naming vrm"
    print("%-28s %5s %7s %6s  %-24s %-24s" % ("set", "cases", "refused", "silent",
                                               "written: med PCK5 PCK10", "all: med PCK5 PCK10"))
    for name, cases, inp in sets(a.sets):
        if a.only and not any(s in name for s in a.only.split(",")):
            continue
        if not os.path.isdir(cases):
            continue
        rows_path = os.path.join(a.out, name + ".json")
        out = subprocess.run([sys.executable, os.path.join(SHARED, "eval", "score.py"), "--cases",
                              cases, "--input", inp, "--json", rows_path, "--cmd", cmd],
                             check=True, capture_output=True, text=True).stdout
        n, refused, silent, w, _ = summary(json.load(open(rows_path)))
        # score.py's own figures over all cases (the per-case rows are rounded).
        last = out.strip().splitlines()[-1].split()
        al = (last[last.index("median") + 1], last[last.index("PCK@5%") + 1],
              last[last.index("PCK@10%") + 1])
        print("%-28s %5d %7d %6d  %5.2f %5.1f %5.1f        %6s %5s %5s   %s" % (
            name, n, refused, len(silent), *w, *al, " ".join(silent)), flush=True)


if __name__ == "__main__":
    main()
