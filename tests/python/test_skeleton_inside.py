"""The skeleton keeps inside the body (issue #18): 5 mm samples along every edge of
`slicerig skeleton`'s JSON, judged by the generalised winding number of the case's own
mesh. The cases are the shared dev bodies whose joining lines left the body before the
clearance step (raised arms through the armpit's hollow, arms held forward, a crouch),
from the mesh and from the dense cloud."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

CASES = ["neutral_one_arm_up", "male_arms_forward", "heavy_one_arm_up", "neutral_walk"]


def reach_module(project_root):
    sys.path.insert(0, str(project_root / "tools"))
    import reach  # noqa: E402  (the measuring script of tools/, for its winding number)

    return reach


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("ext", [".obj", ".ply"])
def test_edges_lie_inside_the_body(name, ext, slicerig_bin, shared_dir, project_root, tmp_out):
    humans = shared_dir / "data" / "humans"
    source = humans / (name + ext)
    if not source.is_file():
        pytest.skip(f"{source} is absent")
    reach = reach_module(project_root)
    out = tmp_out / "sk.json"
    subprocess.run([str(slicerig_bin), "skeleton", str(source), "-o", str(out), "-q"], check=True)
    sk = json.loads(out.read_text())
    mesh = str(humans / (name + ".obj"))
    verts, tris = reach.read_obj(mesh), reach.read_tris(mesh)
    q = reach.edge_samples(sk)
    inside = reach.winding(verts, tris, q) > 0.5
    assert len(q) > 500
    assert inside.mean() >= 0.99, f"{100 * inside.mean():.2f} % of {len(q)} samples inside"
