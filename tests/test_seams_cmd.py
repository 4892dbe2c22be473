"""``seamplan seams`` and ``workpiece: {file: PART.step}``: CAD parts in, weld joints out.

Oracles: the generating dimensions of the bundled CAD library (workpieces/cad/make_library.py: a
60 mm cube on a plate, the 300 mm T-joint, the tee's pipes r 60/30 mm, whose saddle length is
integrated here from the analytic curve), PNG signature bytes, and the primitive tee's plan.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import TEE, assert_one_line_error, run_main, write

from pipeline.app.job import run_plan
from pipeline.resources import workpieces_dir

CAD = workpieces_dir() / "cad"


def _saddle_length(R: float, r: float, n: int = 200_000) -> float:
    """Length of the intersection of x^2 + z^2 = R^2... here: main along x (radius R), branch along z (r)."""
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    P = np.stack([r * np.cos(t), r * np.sin(t), np.sqrt(R * R - (r * np.sin(t)) ** 2)], -1)
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


def _seams(capsys, *args):
    code, out, err = run_main(["seams", *map(str, args), "--json"], capsys)
    assert code == 0, err
    return json.loads(out)["seams"]


def test_cube_on_a_plate_is_one_closed_square(capsys):
    (s,) = _seams(capsys, CAD / "cube_plate.step")
    assert s["closed"] and s["kind"] == "fillet" and set(s["bodies"]) == {"plate", "cube"}
    assert s["length"] == pytest.approx(4 * 0.060, abs=1e-6)
    assert s["corner_angles"] == pytest.approx([90.0] * 4, abs=0.01)


def test_t_joint_has_two_fillets_of_its_length(capsys):
    seams = _seams(capsys, CAD / "tjoint.step")
    assert [s["kind"] for s in seams] == ["fillet", "fillet"]
    assert [s["length"] for s in seams] == pytest.approx([0.3, 0.3], abs=1e-6)


def test_a_specs_workpiece_gives_the_tee_saddle(capsys):
    (s,) = _seams(capsys, TEE)
    assert s["kind"] == "saddle" and s["closed"] and s["source"] == "intersection"
    # the spec's pipes are meshed polygons: within 0.5 % of the true saddle
    assert s["length"] == pytest.approx(_saddle_length(0.060, 0.030), rel=5e-3)


def test_fused_stl_needs_units_and_finds_the_creases(capsys):
    res = run_main(["seams", CAD / "tjoint_fused.stl"], capsys)
    assert_one_line_error(res, 2, "tjoint_fused.stl", "no units", "m or mm")
    seams = _seams(capsys, CAD / "tjoint_fused.stl", "--units", "mm")
    assert [s["source"] for s in seams] == ["crease", "crease"]
    assert [s["length"] for s in seams] == pytest.approx([0.3, 0.3], abs=1e-4)


def test_png_and_bad_options(tmp_path, capsys):
    png = tmp_path / "cube.png"
    code, out, err = run_main(["seams", CAD / "cube_plate.step", "--png", png], capsys)
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "fillet" in out and "closed" in out
    res = run_main(["seams", CAD / "cube_plate.step", "--between", "plate,nope"], capsys)
    assert_one_line_error(res, 2, "--between", "valid: plate, cube")
    res = run_main(["seams", tmp_path / "missing.step"], capsys)
    assert_one_line_error(res, 2, "missing.step", "no such file")
    res = run_main(["seams", TEE, "--units", "mm"], capsys)
    assert_one_line_error(res, 2, "--units/--scale are for CAD files")


def test_spec_with_a_step_workpiece_plans_like_the_primitive_tee(tmp_path, tee_job):
    (tmp_path / "tee.step").write_bytes((CAD / "tee.step").read_bytes())
    text = TEE.read_text()
    a, b = text.index("workpiece:"), text.index("seams:")
    text = text[:a] + "workpiece:\n  file: tee.step\n  pose: {xyz: [460, 0, 0], rpy: [0, 0, 0]}\n" + text[b:]
    job = run_plan(write(tmp_path, text, "tee_step.yaml"), tmp_path / "t.mcap")
    assert [s.name for s in job.cell.solids] == ["main", "branch"]
    for key in ("reconfigurations", "gaps", "num_optimal"):
        assert job.summary[key] == tee_job.summary[key], key
    assert job.summary["welded_length"] == pytest.approx(_saddle_length(0.060, 0.030), rel=5e-3)


@pytest.mark.parametrize(
    "workpiece, needles",
    [
        ("workpiece:\n  file: nope.step\n", ["workpiece.file: file not found", "STEP/STP, GLB/glTF"]),
        ("workpiece:\n  file: part.stl\n", ["workpiece.file", "no units", "m or mm"]),
        ("workpiece:\n  file: part.stl\n  units: inch\n", ["workpiece.units", "'m' or 'mm'"]),
        (
            "workpiece:\n  units: mm\n  solids: []\n",
            ["workpiece", "a CAD 'file' or at least one of 'solids'"],
        ),
    ],
)
def test_bad_workpiece_file_is_one_line(tmp_path, capsys, workpiece, needles):
    (tmp_path / "part.stl").write_bytes((CAD / "tjoint_fused.stl").read_bytes())
    text = TEE.read_text()
    a, b = text.index("workpiece:"), text.index("seams:")
    spec = write(tmp_path, text[:a] + workpiece + text[b:], "spec.yaml")
    res = run_main(["plan", spec, "-o", tmp_path / "out" / "x.mcap", "--quiet"], capsys)
    assert_one_line_error(res, 2, "spec.yaml", *needles)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# ---- seams: [{name, auto: {...}}]: the detected joints planned -------------------------------------


def _auto_spec(tmp_path, part: str, auto: str, name: str = "auto_part"):
    (tmp_path / part).write_bytes((CAD / part).read_bytes())
    text = TEE.read_text().replace("name: tee", f"name: {name}")
    a, c = text.index("workpiece:"), text.index("process:")
    text = (
        text[:a]
        + f"workpiece:\n  file: {part}\n  pose: {{xyz: [460, 0, 20], rpy: [0, 0, 0]}}\n"
        + f"seams:\n  - {{name: fillet, auto: {auto}}}\n"
        + text[c:]
    )
    return write(tmp_path, text, f"{name}.yaml")


def test_auto_seams_of_a_tube_on_a_plate_weld_the_outside_and_report_the_bore(tmp_path, capsys):
    job = run_plan(_auto_spec(tmp_path, "tube_plate.step", "{sources: [contact]}"), tmp_path / "t.mcap")
    lengths = sorted(sp.seam.length for sp in job.seam_plans)
    # the library's tube: outer radius 30 mm, bore 26 mm (2 pi r, the tessellation within 0.02 %)
    assert lengths == pytest.approx([2 * np.pi * 0.026, 2 * np.pi * 0.030], rel=2e-4)
    assert all(sp.seam.solids == ("plate", "tube") for sp in job.seam_plans)
    outer = max(job.seam_plans, key=lambda sp: sp.seam.length)
    assert job.summary["welded_length"] == pytest.approx(
        outer.seam.length, abs=1e-9
    )  # the torch cannot enter the bore
    # ... and says which body stops it: the tube (its bore's wall), not the anonymous united part
    (bore,) = job.summary["unreachable"]
    assert "collision:tube" in bore["reasons"] and "collision:part" not in bore["reasons"]
    code, out, err = run_main(["verify", tmp_path / "t.mcap"], capsys)
    assert code == 0, out + err


def test_auto_seam_keeps_its_sharp_corners_and_pivots_about_them(tmp_path, capsys):
    # the cube's square footprint as ONE seam: four straight 60 mm sides (analytic: 4 x 60 = 240 mm)
    # and four 90 deg pivots, the TCP staying on each corner while the torch turns
    spec = _auto_spec(tmp_path, "cube_plate.step", "{sources: [contact]}")
    job = run_plan(spec, tmp_path / "sq.mcap")
    (sp,) = job.seam_plans
    assert sp.seam.closed and sp.seam.source == "contact"
    assert sp.seam.weld_length == pytest.approx(0.24, abs=1e-9)
    assert [round(math.degrees(th), 6) for _, _, th in sp.seam.pivots] == [90.0] * 4
    corners = []
    for a, b, _ in sp.seam.pivots:  # on a pivot the joint point stays on a corner of the cube
        P = sp.seam.sample(np.linspace(a, b, 7))[1]
        assert np.ptp(P, axis=0).max() < 1e-12
        corners.append(P[0])
    d = sorted(np.linalg.norm(p - q) for i, p in enumerate(corners) for q in corners[i + 1 :])
    assert d == pytest.approx([0.06] * 4 + [0.06 * math.sqrt(2)] * 2, abs=1e-9)  # a 60 mm square
    assert job.summary["welded_length"] == pytest.approx(0.24, abs=1e-9)
    assert job.summary["seam_length"] == pytest.approx(0.24, abs=1e-9)
    code, out, err = run_main(["verify", tmp_path / "sq.mcap"], capsys)
    assert code == 0, out + err
    # corner_angle above 90 deg splits the joint at its corners instead: four straight 60 mm fillets
    spec = _auto_spec(tmp_path, "cube_plate.step", "{sources: [contact], corner_angle: 135}", "cube135")
    job = run_plan(spec, tmp_path / "c.mcap")
    assert [round(sp.seam.length, 6) for sp in job.seam_plans] == [0.06] * 4
    assert [sp.seam.name for sp in job.seam_plans] == [f"fillet#{k}" for k in (1, 2, 3, 4)]
    assert all(not sp.seam.pivots for sp in job.seam_plans)
    assert job.summary["welded_length"] == pytest.approx(0.24, abs=1e-9)
    code, out, err = run_main(["verify", tmp_path / "c.mcap"], capsys)
    assert code == 0, out + err


def test_auto_seam_bad_input_is_one_line(tmp_path, capsys):
    for auto, needles in (
        ("{between: [plate, cub]}", ["seams[0].auto.between[1]: unknown solid 'cub'; did you mean 'cube'?"]),
        ("{kinds: [weld]}", ["seams[0].auto.kinds[0]", "'fillet', 'saddle', 'butt' or 'groove'"]),
        ("{sources: [crease]}", ["seams[0].auto: no weld joint found", "seamplan seams"]),
    ):
        spec = _auto_spec(tmp_path, "cube_plate.step", auto)
        res = run_main(["plan", spec, "-o", tmp_path / "out" / "x.mcap", "--quiet"], capsys)
        assert_one_line_error(res, 2, *needles)


def test_place_writes_a_best_spec_that_finds_its_cad_file(tmp_path, capsys):
    spec = _auto_spec(tmp_path, "tube_plate.step", "{sources: [contact], between: [plate, tube]}")
    out = tmp_path / "place"
    code, _, err = run_main(["place", spec, "--x", "-10:10:2", "--y", "0:0:1", "-o", out, "--quiet"], capsys)
    assert code == 0, err
    best = out / "auto_part.best.yaml"
    assert str((tmp_path / "tube_plate.step").resolve()) in best.read_text()
    (tmp_path / "elsewhere").mkdir()
    moved = best.rename(tmp_path / "elsewhere" / best.name)  # the CAD file is named absolutely
    job = run_plan(moved, tmp_path / "b.mcap")
    assert job.summary["welded_length"] > 0.18


# ---- seamplan plan PART.step: a CAD part in the default cell, --at, --cell -------------------------


def test_plan_a_cad_part_in_the_default_cell(tmp_path, capsys):
    out = tmp_path / "o" / "tube.mcap"
    (tmp_path / "o").mkdir()
    code, _, err = run_main(["plan", CAD / "tube_plate.step", "-o", out, "--quiet"], capsys)
    assert code == 0, err
    plan = json.loads(out.with_suffix(".plan.json").read_text())
    # documented placement: footprint centre 450 mm in front of the robot, lowest point on the table
    T = np.array(plan["T_world_part"])
    lo = np.array([-0.1, -0.1, 0.0])  # the library's plate: 200 x 200 mm, bottom at z = 0 in the file
    assert np.allclose(T[:3, :3], np.eye(3)) and np.allclose(T[:3, 3] + lo, [0.45 - 0.1, -0.1, 0.0])
    assert plan["welded_length"] == pytest.approx(2 * np.pi * 0.030, rel=2e-4)  # the outer fillet
    spec = out.with_suffix(".spec.yaml")
    assert "auto: {}" in spec.read_text() and str(CAD / "tube_plate.step") in spec.read_text()
    code, o, e = run_main(["verify", out], capsys)
    assert code == 0, o + e


def test_plan_a_cad_part_at_a_pose_and_in_a_cell(tmp_path, capsys):
    cell = write(
        tmp_path,
        "units: {length: mm, angle: deg}\nrobot: ur5\ntool: torch22\n"
        "process: {travel_speed: 6, spacing: 2}\nobstacles:\n  - {name: table, floor: {z: 0}}\n",
        "cell.yaml",
    )
    out = tmp_path / "t.mcap"
    args = ["plan", CAD / "tube_plate.step", "--cell", cell, "--at", "420,50,0,90", "-o", out, "--quiet"]
    code, _, err = run_main(args, capsys)
    assert code == 0, err
    plan = json.loads(out.with_suffix(".plan.json").read_text())
    T = np.array(plan["T_world_part"])
    assert np.allclose(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    assert np.allclose(T[:3, 3], [0.42, 0.05, 0.0], atol=1e-9)  # the footprint centre is the part origin
    assert plan["waypoints"] < 0.75 * plan["seam_length"] / 0.001  # spacing 2 mm from the cell (+ inserted)


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--at", "1,2"], ["--at '1,2'", "x,y,z[,yaw]"]),
        (["--cell", "WP"], ["cell.yaml: workpiece", "the part is the CAD file"]),
    ],
)
def test_plan_a_cad_part_bad_options(tmp_path, capsys, args, needles):
    cell = write(tmp_path, "robot: ur5\nworkpiece: {file: x.step}\n", "cell.yaml")
    args = [str(cell) if a == "WP" else a for a in args]
    res = run_main(["plan", CAD / "tube_plate.step", *args, "-o", tmp_path / "o" / "x.mcap"], capsys)
    assert_one_line_error(res, 2, *needles)
    assert not (tmp_path / "o").exists()
    res = run_main(["plan", TEE, "--at", "1,2,3", "-o", tmp_path / "o" / "x.mcap"], capsys)
    assert_one_line_error(res, 2, "--cell and --at are for a CAD part")


def test_plan_a_cad_part_that_fails_leaves_nothing(tmp_path, capsys):
    cell = write(tmp_path, "robot: ur6\n", "cell.yaml")
    (tmp_path / "o").mkdir()
    res = run_main(["plan", CAD / "tube_plate.step", "--cell", cell, "-o", tmp_path / "o" / "x.mcap"], capsys)
    assert_one_line_error(res, 2, "x.spec.yaml", "robot", "ur5")
    assert list((tmp_path / "o").iterdir()) == []


def test_seams_auto_as_a_bare_word(tmp_path, capsys):
    spec = _auto_spec(tmp_path, "tube_plate.step", "{}")
    text = spec.read_text().replace("seams:\n  - {name: fillet, auto: {}}\n", "seams: auto\n")
    assert "seams: auto\n" in text
    job = run_plan(write(tmp_path, text, "bare.yaml"), tmp_path / "b.mcap")
    assert [sp.seam.name for sp in job.seam_plans] == ["joint#1", "joint#2"]
    bad = write(tmp_path, text.replace("seams: auto", "seams: everything"), "bad.yaml")
    res = run_main(["plan", bad, "-o", tmp_path / "o" / "x.mcap", "--quiet"], capsys)
    assert_one_line_error(res, 2, "bad.yaml: seams: must be a list of seams or 'auto'", "[line ")
