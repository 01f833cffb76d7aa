"""The self-check's margins: how far each check's limit lies from what right rigs measure.

    python3 tools/check_margins.py OUT SET:INPUT [SET:INPUT ...]

e.g. tools/check_margins.py /tmp/margins ../shared/data/humans:scan ../shared/data/rigged:mesh

Rigs every case of each set with `--allow-doubtful` (so that failing rigs are written too),
scores it with ../shared/eval/score.py, reads the self-check out of each glb's extras and
prints, per check, the range its value takes on right rigs (worst joint within 10 % of
height) and on wrong ones (a joint more than 15 % off), then every case a check fails
with its worst joint error. A limit is good when right rigs stay clear of it and wrong
rigs cross it. Plain Python 3.
"""
import json
import math
import os
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCORE = os.path.join(ROOT, "..", "shared", "eval", "score.py")
BIN = os.environ.get("SLICERIG_BIN", os.path.join(ROOT, "target", "release", "slicerig"))


def glb_extras(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    scene = doc["scenes"][doc.get("scene", 0)]
    return scene.get("extras", {}).get("slicerig", {})


def run_set(out, cases, inp):
    tag = os.path.basename(os.path.normpath(cases)) + "_" + inp
    keep = os.path.join(out, tag)
    rows_path = os.path.join(out, tag + ".json")
    cmd = f"{BIN} rig {{input}} -o {{output}} --frame input --naming vrm --allow-doubtful --force"
    subprocess.run([sys.executable, SCORE, "--cases", cases, "--input", inp, "--keep", keep,
                    "--json", rows_path, "--cmd", cmd], check=True, stdout=subprocess.DEVNULL)
    rows = json.load(open(rows_path))
    for r in rows:
        glb = os.path.join(keep, r["case"] + ".glb")
        r["set"] = tag
        r["check"] = r["front_error"] = None
        if "error" not in r:
            extras = glb_extras(glb)
            r["check"] = extras.get("self_check")
            truth = json.load(open(os.path.join(cases, r["case"] + ".joints.json")))["front"]
            dot = sum(a * b for a, b in zip(extras["front"], truth))
            dot /= math.sqrt(sum(a * a for a in truth)) or 1.0
            r["front_error"] = math.degrees(math.acos(max(-1.0, min(1.0, dot))))
    return rows


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rows = []
    for spec in sys.argv[2:]:
        cases, inp = spec.rsplit(":", 1)
        rows += run_set(out, cases, inp)
    ranges = {}
    for r in rows:
        if not r.get("check"):
            continue
        kind = "right" if r["max"] <= 10 else "wrong" if r["max"] > 15 else "between"
        for c in r["check"]["checks"]:
            ranges.setdefault(c["name"], {}).setdefault(kind, []).append((c["value"], r["set"] + "/" + r["case"]))
            ranges[c["name"]]["limit"] = c["limit"]
    print("%-26s %8s  %-38s %-38s" % ("check", "limit", "right rigs (min .. max)", "wrong rigs (min .. max)"))
    for name, d in ranges.items():
        def span(k):
            v = d.get(k, [])
            if not v:
                return "-"
            lo, hi = min(v), max(v)
            return "%.3f .. %.3f (%d)" % (lo[0], hi[0], len(v))
        print("%-26s %8.3f  %-38s %-38s" % (name, d["limit"], span("right"), span("wrong")))
    print("\nfailed checks (case: worst joint error, confidence, failures):")
    for r in rows:
        if r.get("error"):
            print("  %s/%s: error %s" % (r["set"], r["case"], r["error"]))
            continue
        c = r["check"]
        bad = [x["name"] for x in c["checks"] if not x["passed"]]
        if bad or r["max"] > 10:
            print("  %s/%s: max %.1f %%, confidence %.2f, %s" % (r["set"], r["case"], r["max"],
                                                          c["confidence"], ", ".join(bad) or "passes"))
    fronts = sorted((r["front_error"], r["set"] + "/" + r["case"]) for r in rows if r.get("front_error") is not None)
    if fronts:
        print("front error: median %.1f°, worst %s" % (fronts[len(fronts) // 2][0],
              ", ".join("%s %.0f°" % (n, e) for e, n in fronts[::-1][:5])))
    for key in ("confidence", "sureness"):
        conf = [(r["check"].get(key, float("nan")), r["max"]) for r in rows
                if r.get("check") and all(x["passed"] for x in r["check"]["checks"])]
        for lo, hi in ((0, 5), (5, 10), (10, 15), (15, 1000)):
            v = sorted(c for c, m in conf if lo < m <= hi)
            if v:
                print("passing rigs, worst joint %3d-%3d %%: %3d, %s min %.4f, 5th %.4f, median %.2f, max %.2f"
                      % (lo, hi, len(v), key, v[0], v[len(v) // 20], v[len(v) // 2], v[-1]))


if __name__ == "__main__":
    main()
