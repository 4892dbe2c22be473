"""The reconfiguration count is a property of the cell: the same for every ε_cont and waypoint spacing.

For every bundled workpiece the minimal number of reconfigurations (planned seam by seam, the
planner's own candidates → states → DP) is compared over ε_cont ∈ {0.03, 0.05, 0.1, 0.2} rad and the
spec's spacing (or sample count) × {0.25, 0.5, 1, 2, 4}; every combination must plan (no rule-3
error) and give the same count. The oracle is the cell itself: 20 samplings must agree.
"""

from __future__ import annotations

import math
import re
import shutil

import pytest

from pipeline.app.planner import load_context, plan_seam
from pipeline.cell.load import load_spec
from pipeline.resources import list_workpieces, workpieces_dir

EPS = (0.03, 0.05, 0.1, 0.2)  # [rad]
FACTORS = (0.25, 0.5, 1, 2, 4)


def _variant(text: str, eps: float, factor: float) -> str:
    deg = re.search(r"angle:\s*deg", text) is not None
    t, n_sp = re.subn(
        r"(\n\s*spacing:\s*)([0-9.]+)", lambda m: f"{m.group(1)}{float(m.group(2)) * factor:g}", text, count=1
    )
    t, n_sa = re.subn(
        r"(\n\s*samples:\s*)([0-9]+)",
        lambda m: f"{m.group(1)}{round((int(m.group(2)) - 1) / factor) + 1}",
        t,
        count=1,
    )
    assert n_sp + n_sa >= 1, "the spec must set process.spacing or waypoint samples"
    e = math.degrees(eps) if deg else eps
    assert "eps_cont" not in t
    if "\nplanner:\n" in t:
        return t.replace("\nplanner:\n", f"\nplanner:\n  eps_cont: {e!r}\n", 1)
    return t + f"\nplanner:\n  eps_cont: {e!r}\n"


@pytest.mark.parametrize("name", list_workpieces())
def test_reconfigurations_do_not_depend_on_eps_cont_or_spacing(name, tmp_path):
    shutil.copytree(workpieces_dir(), tmp_path, dirs_exist_ok=True)  # meshes referenced relatively
    text = (workpieces_dir() / f"{name}.yaml").read_text()
    counts = {}
    for eps in EPS:
        for f in FACTORS:
            spec = tmp_path / f"{name}_{eps}_{f}.yaml"
            spec.write_text(_variant(text, eps, f))
            ctx = load_context(load_spec(spec))
            assert math.isclose(ctx.cell.planner.eps_cont, eps, rel_tol=1e-12)
            counts[eps, f] = sum(plan_seam(ctx, seam).solution.reconfigurations for seam in ctx.seams)
    assert len(set(counts.values())) == 1, counts
