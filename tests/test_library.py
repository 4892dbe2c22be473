"""Every bundled weldment (``workpieces/cad``) planned by ``seamplan plan PART`` and checked by ``verify``.

Each part is planned as a user plans it: ``seamplan plan PART.step`` in the default cell where that
works, else with the bundled example cell ``workpieces/cad/cell.yaml`` (``--cell``), which splits
square corners (``auto.corner_angle: 100``; the planner cannot pivot the torch about a corner yet) and
gives the unit-less fused STLs their unit (mm). Every plan must pass ``seamplan verify`` (exit 0).

Oracles: the seam lengths are the generating dimensions of ``workpieces/cad/make_library.py`` (the
table in docs/cad.md), never planner output. Unreachable seam stretches must be reported with their
reasons, never hidden: welded + unreachable = seam length for every part (up to one waypoint
interval at each end of an unreachable stretch), and the parts whose
geometry makes a seam unreachable (a fillet under a lap facing the table, a tube's bore, a box
girder's inside corners) are checked for it. Plan + verify take 3-6 s per part here (16 parts).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from conftest import REPO, run_main

CAD = REPO / "workpieces" / "cad"
CELL = CAD / "cell.yaml"
#: Parts with 90 deg corners: the default cell refuses them (one line naming auto.corner_angle).
CORNERED = ("cube_plate", "bracket", "frame_corner")

#: Total seam length [mm] from the generating dimensions (docs/cad.md). bracket: 150 + 72 + 31 + 31
#: and 4 gusset edges of 80 + 8 + 80, split at their corners; the 8 mm pieces (the gusset thickness)
#: are shorter than auto.min_length (10 mm) and are no seams: 956 - 4 x 8.
SEAM_MM = {
    "tjoint": 600.0,
    "lap": 400.0,
    "cube_plate": 240.0,
    "tube_plate": 2 * math.pi * 30 + 2 * math.pi * 26,
    "tee": 191.83,
    "bracket": 924.0,
    "girder": 3200.0,
    "frame_corner": 448.0,
}
#: The fused STLs have no bodies: their seams are the creases, which also finds the tubes' own bore
#: corners of the frame corner (4 x 300 + 4 x 200, docs/cad.md): 448 + 2000.
FUSED_SEAM_MM = {**SEAM_MM, "frame_corner": 2448.0}
SPACING = 1e-3  # [m] waypoint spacing of the default and the example cell
#: Relative tolerance of the seam lengths: tessellated circles (0.05 mm STL deflection) and the saddle.
REL = {"tube_plate": 5e-4, "tee": 5e-4}


def plan_and_verify(part: Path, out: Path, capsys, *extra) -> dict:
    """``seamplan plan PART -o OUT [extra]`` then ``seamplan verify OUT``: both exit 0; returns plan.json."""
    code, _, err = run_main(["plan", part, "-o", out, "--quiet", *extra], capsys)
    assert code == 0, err
    code, stdout, err = run_main(["verify", out], capsys)
    assert code == 0, stdout + err
    assert "FAIL" not in stdout
    return json.loads(out.with_suffix(".plan.json").read_text())


def check_reported(name: str, plan: dict, seam_mm: float) -> None:
    """Every mm of seam is welded or reported unreachable with its reasons."""
    rel = REL.get(name, 1e-6)
    assert plan["seam_length"] * 1e3 == pytest.approx(seam_mm, rel=rel)
    assert plan["welded_length"] > 0.0
    # the waypoint interval between the last reachable and the first unreachable waypoint (1 mm
    # spacing) is counted neither welded nor unreachable: at most 1 mm per end of an unreachable range
    missing = plan["seam_length"] - plan["welded_length"] - plan["unreachable_length"]
    assert -1e-6 <= missing <= 2 * SPACING * len(plan["unreachable"]) + 1e-6
    assert plan["holes"] == []
    for r in plan["unreachable"]:
        assert r["s1"] > r["s0"] and sum(r["reasons"].values()) > 0, r
        for why in r["reasons"]:
            assert re.fullmatch(r"no_ik|singular|self_collision|collision:(part|table)|limits?", why), why
    lengths = sorted(round((r["s1"] - r["s0"]) * 1e3, 1) for r in plan["unreachable"])
    by = {r["seam"]: r for r in plan["unreachable"]}
    if name == "lap":  # a cross lap: the 2 fillets under the upper bar face the table
        assert lengths == [100.0, 100.0]
        assert all(set(r["reasons"]) == {"collision:table"} for r in plan["unreachable"])
    elif name == "tube_plate":  # the bore (r 26) inside the tube: the torch cannot enter it
        assert lengths == [pytest.approx(2 * math.pi * 26, rel=1e-3)]
        assert "collision:part" in next(iter(by.values()))["reasons"]
    elif name == "girder":  # box girder: 4 fillets inside the box, 2 under it on the table side
        assert lengths == [400.0] * 6
        assert sum("collision:part" in r["reasons"] for r in plan["unreachable"]) >= 2
    elif name in ("tjoint", "tee", "cube_plate"):
        assert plan["unreachable"] == []


@pytest.mark.parametrize("name", sorted(SEAM_MM))
def test_step_part_plans_and_verifies(name, tmp_path, capsys):
    part = CAD / f"{name}.step"
    if name in CORNERED:
        # the default cell refuses a joint with a sharp corner, with a one-line error that says what to do
        code, _, err = run_main(["plan", part, "-o", tmp_path / "refused.mcap", "--quiet"], capsys)
        assert code == 2 and "sharp corner" in err and "auto.corner_angle" in err, err
        assert len(err.strip().splitlines()) == 1
        assert not (tmp_path / "refused.spec.yaml").exists()
        extra = ("--cell", CELL)  # corner_angle 100: the square corners split the joints into pieces
    else:
        extra = ()
    plan = plan_and_verify(part, tmp_path / f"{name}.mcap", capsys, *extra)
    check_reported(name, plan, SEAM_MM[name])


@pytest.mark.parametrize("name", sorted(SEAM_MM))
def test_fused_stl_plans_and_verifies(name, tmp_path, capsys):
    # one body: the seams are the creases; the cell gives the STL its unit (mm) and splits corners
    plan = plan_and_verify(CAD / f"{name}_fused.stl", tmp_path / f"{name}.mcap", capsys, "--cell", CELL)
    check_reported(name, plan, FUSED_SEAM_MM[name])


def test_library_folder_as_a_batch_uses_the_example_cell():
    """The bundled cell is no part of the folder it sits in; every file of the folder is (16 parts)."""
    from pipeline.app.parts import discover_specs, name_parts

    parts = name_parts(discover_specs(CAD, cell=CELL), REPO / "outputs" / "cad", cell=CELL)
    assert sorted(p.name for p in parts) == sorted([*SEAM_MM, *(f"{n}_fused" for n in SEAM_MM)])
    assert all(p.is_cad and p.cell == CELL for p in parts)


class TipGraze(AssertionError):
    """verify's tip-in-the-air row is the one that fails (the known bridge-checking gap)."""


@pytest.mark.xfail(
    strict=True,
    raises=TipGraze,
    reason="a transfer grazes the branch's top rim by 0.07 mm between the bridge planner's collision "
    "checks (dense re-validation every 0.015 rad, pipeline/motion/transfer.py); not the tessellation: the "
    "rim vertices lie on the true circle and the true rim is hit deeper (0.076 mm)",
)
def test_step_tee_in_the_primitive_tees_cell_verifies(tmp_path, capsys):
    """tee.step in tee.yaml's cell (its home and wall): the plan must pass verify's tip-in-the-air row."""
    from pipeline.app.verify import TIP_ROW, verify_file

    text = (REPO / "workpieces" / "tee.yaml").read_text()
    a, b = text.index("workpiece:"), text.index("seams:")
    spec = tmp_path / "tee_step.yaml"
    spec.write_text(
        text[:a] + f"workpiece:\n  file: {CAD / 'tee.step'}\n  pose: {{xyz: [460, 0, 0]}}\n" + text[b:]
    )
    code, _, err = run_main(["plan", spec, "-o", tmp_path / "t.mcap", "--quiet"], capsys)
    assert code == 0, err
    res, _ = verify_file(tmp_path / "t.mcap")
    bad = [c for c in res.checks if not c.ok]
    assert all(c.name == TIP_ROW for c in bad), [c.name for c in bad]  # nothing else fails
    if bad:
        raise TipGraze(f"{TIP_ROW}: {bad[0].worst * 1e3:.3f} mm into the part at t = {bad[0].t_worst:.3f} s")
