"""Every bundled weldment (``workpieces/cad``) planned by ``seamplan plan PART`` and checked by ``verify``.

Each part is planned as a user plans it: ``seamplan plan PART.step`` in the default cell, the fused
STLs with the bundled example cell ``workpieces/cad/cell.yaml`` (``--cell``), which gives the
unit-less files their unit (mm). Square corners are welded through with corner pivots. Every plan
must pass ``seamplan verify`` (exit 0).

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
#: Parts with 90 deg corners inside a joint: welded through, pivoting (per part: pivots >= this).
CORNERED = {"cube_plate": 4, "bracket": 8, "frame_corner": 4}

#: Total seam length [mm] from the generating dimensions (docs/cad.md). bracket: 150 + 72 + 31 + 31
#: and 4 gusset edges of 80 + 8 + 80, each one seam round its two corners: 956.
SEAM_MM = {
    "tjoint": 600.0,
    "lap": 400.0,
    "cube_plate": 240.0,
    "tube_plate": 2 * math.pi * 30 + 2 * math.pi * 26,
    "tee": 191.83,
    "bracket": 956.0,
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


def check_reported(name: str, plan: dict, seam_mm: float, fused: bool = False) -> None:
    """Every mm of seam is welded, reported unreachable with its reasons, or reported as a hole."""
    rel = REL.get(name, 1e-6)
    assert plan["seam_length"] * 1e3 == pytest.approx(seam_mm, rel=rel)
    assert plan["welded_length"] > 0.0
    # the waypoint interval between the last reachable and the first unreachable waypoint (1 mm
    # spacing) is counted neither welded nor unreachable: at most 1 mm per end of an unreachable range
    missing = plan["seam_length"] - plan["welded_length"] - plan["unreachable_length"] - plan["hole_length"]
    assert -1e-6 <= missing <= 2 * SPACING * len(plan["unreachable"]) + 1e-6
    if name == "bracket":  # seams ending in a three-plate corner: the torch welds there but cannot
        # land on or lift off the last few mm (its tip would stay against the third plate): holes
        assert 0 < plan["hole_length"] < 0.03
    else:
        assert plan["holes"] == []
    for r in plan["unreachable"]:
        assert r["s1"] > r["s0"] and sum(r["reasons"].values()) > 0, r
        for why in r["reasons"]:
            assert re.fullmatch(r"no_ik|singular|self_collision|collision:\w+|limits?", why), why
            assert why != "collision:part", why  # a body of the part is named
    lengths = sorted(round((r["s1"] - r["s0"]) * 1e3, 1) for r in plan["unreachable"])
    by = {r["seam"]: r for r in plan["unreachable"]}
    if name == "lap":  # a cross lap: the 2 fillets under the upper bar face the table
        assert lengths == [100.0, 100.0]
        assert all(set(r["reasons"]) == {"collision:table"} for r in plan["unreachable"])
    elif name == "tube_plate":  # the bore (r 26) inside the tube: the torch cannot enter it
        assert lengths == [pytest.approx(2 * math.pi * 26, rel=1e-3)]
        assert f"collision:{'body_1' if fused else 'tube'}" in next(iter(by.values()))["reasons"]
    elif name == "girder":  # box girder: 4 fillets inside the box, 2 under it on the table side
        assert lengths == [400.0] * 6
        hits = [
            set(r["reasons"]) - {"collision:table", "self_collision", "no_ik", "limits", "singular"}
            for r in plan["unreachable"]
        ]
        assert sum(bool(h) for h in hits) >= 2  # the torch hits the girder's own plates inside the box
    elif name in ("tjoint", "tee", "cube_plate"):
        assert plan["unreachable"] == []


@pytest.mark.parametrize("name", sorted(SEAM_MM))
def test_step_part_plans_and_verifies(name, tmp_path, capsys):
    plan = plan_and_verify(CAD / f"{name}.step", tmp_path / f"{name}.mcap", capsys)
    check_reported(name, plan, SEAM_MM[name])
    pivots = [p["angle"] for s in plan["seams"] for p in s["pivots"]]
    assert len(pivots) >= CORNERED.get(name, 0)
    # square corners: the torch frame turns by about 90 deg (exactly where the two sides' torch frames
    # are symmetric about the corner, as round the cube; the gusset's end turns them by 92 deg)
    assert all(math.radians(85) < a < math.radians(95) for a in pivots), pivots


@pytest.mark.parametrize("name", sorted(SEAM_MM))
def test_fused_stl_plans_and_verifies(name, tmp_path, capsys):
    # one body: the seams are the creases; the cell gives the STL its unit (mm)
    plan = plan_and_verify(CAD / f"{name}_fused.stl", tmp_path / f"{name}.mcap", capsys, "--cell", CELL)
    check_reported(name, plan, FUSED_SEAM_MM[name], fused=True)


def test_library_folder_as_a_batch_uses_the_example_cell():
    """The bundled cell is no part of the folder it sits in; every file of the folder is (16 parts)."""
    from pipeline.app.parts import discover_specs, name_parts

    parts = name_parts(discover_specs(CAD, cell=CELL), REPO / "outputs" / "cad", cell=CELL)
    assert sorted(p.name for p in parts) == sorted([*SEAM_MM, *(f"{n}_fused" for n in SEAM_MM)])
    assert all(p.is_cad and p.cell == CELL for p in parts)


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
    assert [c.name for c in res.checks if not c.ok] == []
    # a transfer grazed the branch's top rim by 0.07 mm between the coarse bridge checks (0.015 rad)
    # until transfers were checked again at 0.003 rad (planner.FINE_RESOLUTION)
    (tip,) = [c for c in res.checks if c.name == TIP_ROW]
    assert tip.worst < 0.0
