"""Sharp corners: a seam keeps them, and the torch pivots about each one with the TCP on the corner.

Oracles: the analytic square footprint of a cube on a plate (primitive solids: exact box surfaces),
the bisector of the two faces' normals for the torch axis, the rotation between the two sides'
frames for each pivot, the plan record checked by ``seamplan verify`` against the part's meshes, and
the trajectory itself (the TCP by FK stands still on every pivot while the frame turns).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import assert_one_line_error, run_main, write

from pipeline.app.job import run_plan
from pipeline.cell.load import load_spec
from pipeline.cell.workpiece import build_workpiece
from pipeline.geometry.transforms import rotation_angle
from pipeline.resources import workpieces_dir
from pipeline.robot.description import load_tool
from pipeline.robot.model import load_robot
from pipeline.seams.extract import extract_seams

CUBE = """
name: cube
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [450, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: plate, box: {size: [200, 200, 10], center: [0, 0, 5]}}
    - {name: cube,  box: {size: [60, 60, 64], center: [0, 0, 38]}}
seams:
  - {name: sq, intersection: [plate, cube]}
process: {travel_speed: 8, spacing: 1, work_angle: 0, travel_angle: 0, pivot_speed: PIVOT}
planner:
  home: [0, -100, 60, -50, -90, 0]
obstacles:
  - {name: table, floor: {z: 0}}
"""
CENTRE = np.array([0.45, 0.0, 0.010])  # the cube's axis at the plate's top face [m]


def _cube(tmp_path, pivot: float = 60.0):
    return write(tmp_path, CUBE.replace("PIVOT", f"{pivot:g}"), "cube.yaml")


def _seam(spec):
    cell = load_spec(spec)
    (seam,) = extract_seams(cell, build_workpiece(cell))
    return cell, seam


def _on_pivot(seam, s):
    return np.array([any(a - 1e-12 <= x <= b + 1e-12 for a, b, _ in seam.pivots) for x in s])


def test_intersection_of_boxes_is_the_square_with_four_pivots(tmp_path):
    cell, seam = _seam(_cube(tmp_path))
    assert seam.closed and seam.source == "intersection"
    assert seam.weld_length == pytest.approx(0.24, abs=1e-9)  # 4 x 60 mm, not a rounded 262.9 mm loop
    assert [th for _, _, th in seam.pivots] == pytest.approx([math.pi / 2] * 4, abs=1e-9)
    # each pivot adds angle * travel_speed / pivot_speed to the path parameter
    rate = cell.process.travel_speed / cell.process.pivot_speed
    assert seam.length - seam.weld_length == pytest.approx(4 * math.pi / 2 * rate, abs=1e-9)
    assert [b - a for a, b, _ in seam.pivots] == pytest.approx([math.pi / 2 * rate] * 4, abs=1e-12)
    # every point (waypoints and a dense sampling) on the square: max(|x|, |y|) = 30 mm, z on the plate
    s = np.linspace(0.0, seam.length, 4001)
    for P in (seam.points, seam.sample(s)[1]):
        d = P - CENTRE
        assert np.abs(np.max(np.abs(d[:, :2]), axis=1) - 0.03).max() < 1e-9
        assert np.abs(d[:, 2]).max() < 1e-9
    # a loop closes on itself, starting in the middle of a side (a weld start away from the corners)
    assert np.allclose(
        seam.poses_at(np.array([0.0]))[0], seam.poses_at(np.array([seam.length]))[0], atol=1e-12
    )
    assert np.min(np.abs(seam.points[0, :2] - CENTRE[:2])) < 1e-9


def test_torch_bisects_the_faces_on_the_sides_and_turns_uniformly_on_the_pivots(tmp_path):
    _cell, seam = _seam(_cube(tmp_path))
    s = np.linspace(0.0, seam.length, 6001)
    T, P, _N = seam.sample(s)
    piv = _on_pivot(seam, s)
    d = P - CENTRE
    side = ~piv & (np.abs(np.abs(d[:, 0]) - np.abs(d[:, 1])) > 1e-4)  # on a side, off the corners
    n_side = np.where(
        (np.abs(d[:, 0]) > np.abs(d[:, 1]))[:, None],
        np.c_[np.sign(d[:, 0]), 0 * d[:, 0], 0 * d[:, 0]],
        np.c_[0 * d[:, 1], np.sign(d[:, 1]), 0 * d[:, 1]],
    )
    bisector = -(n_side + np.array([0.0, 0.0, 1.0])) / math.sqrt(2.0)
    assert np.abs(np.einsum("ij,ij->i", T[side, :3, 2], bisector[side]) - 1.0).max() < 1e-9
    for a, b, th in seam.pivots:  # the frame turns at a constant rate, the joint point stays put
        u = np.linspace(a, b, 31)
        Tu, Pu, _ = seam.sample(u)
        assert np.ptp(Pu, axis=0).max() < 1e-12
        turned = rotation_angle(np.repeat(Tu[:1, :3, :3], len(u), axis=0), Tu[:, :3, :3])
        assert turned == pytest.approx(th * (u - a) / (b - a), abs=1e-9)
        # both ends meet the sides' frames: continuous poses
        for x in (a, b):
            e = np.array([x - 1e-9, x + 1e-9])
            Te = seam.poses_at(e)
            assert rotation_angle(Te[:1, :3, :3], Te[1:, :3, :3])[0] < 1e-6


def test_pivot_speed_scales_the_pivots_and_is_validated(tmp_path, capsys):
    _c1, fast = _seam(_cube(tmp_path, 120.0))
    _c2, slow = _seam(_cube(tmp_path, 30.0))
    assert len(fast.pivots) == len(slow.pivots) == 4
    assert fast.weld_length == pytest.approx(slow.weld_length, abs=1e-12)
    assert (slow.length - slow.weld_length) == pytest.approx(4 * (fast.length - fast.weld_length), rel=1e-9)
    spec = _cube(tmp_path, -5.0)
    res = run_main(["plan", spec, "-o", tmp_path / "o" / "x.mcap", "--quiet"], capsys)
    assert_one_line_error(res, 2, "process.pivot_speed")
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_cube_plan_welds_the_square_through_its_corners_and_verifies(tmp_path, capsys):
    spec = _cube(tmp_path)
    job = run_plan(spec, tmp_path / "cube.mcap")
    (sp,) = job.seam_plans
    summary = json.loads((tmp_path / "cube.plan.json").read_text())
    (row,) = summary["seams"]
    assert row["source"] == "intersection"
    assert row["length"] == pytest.approx(0.24, abs=1e-9)
    assert row["path_length"] == pytest.approx(sp.seam.length, abs=1e-12)
    assert [p["angle"] for p in row["pivots"]] == pytest.approx([math.pi / 2] * 4)
    assert summary["welded_length"] == pytest.approx(0.24, abs=1e-9)
    assert summary["seam_length"] == pytest.approx(0.24, abs=1e-9)
    assert summary["hole_length"] == 0.0
    # the trajectory: on every pivot the TCP (FK, not the planner's curve) stands on the corner
    traj = job.trajectory
    cell = load_spec(spec)
    robot, tool = load_robot(cell.robot), load_tool(cell.tool)
    on = np.flatnonzero(np.array([traj.segments[i].kind == "track" for i in traj.segment]))
    T = robot.fk_tcp_batch(traj.q[on], tool, method="pinocchio")
    for a, b, _ in sp.seam.pivots:
        for shift in (0.0, sp.seam.length):  # a pivot welded again by the overlap (none here)
            sel = (traj.s[on] >= a + shift) & (traj.s[on] <= b + shift)
            if sel.any():
                P = T[sel, :3, 3]
                assert np.abs(np.max(np.abs(P[:, :2] - CENTRE[:2]), axis=1) - 0.03).max() < 2e-6
                assert np.ptp(P, axis=0).max() < 4e-6
    # tracks stop at every pivot end (fine points): zero joint speed where two tracks meet
    ends = [k for k in range(1, len(traj.segment)) if traj.segment[k] != traj.segment[k - 1]]
    joins = [
        k
        for k in ends
        if traj.segments[traj.segment[k]].kind == traj.segments[traj.segment[k - 1]].kind == "track"
    ]
    assert len(joins) >= 7  # 4 pivots = 8 ends, the loop's start mid-side
    assert np.abs(traj.qd[joins]).max() < 1e-9
    code, out, err = run_main(["verify", tmp_path / "cube.mcap"], capsys)
    assert code == 0, out + err
    # the report sees one run per state, the tracks cut at the pivots joined again (no warning)
    code, out, err = run_main(["report", tmp_path / "cube.mcap", "-o", tmp_path / "rep"], capsys)
    assert code == 0 and "warning" not in out + err, out + err


def test_bracket_gusset_seams_keep_their_corners_open():
    spec = workpieces_dir() / "cad" / "bracket.step"
    from pipeline.cell.cad import load_cad
    from pipeline.seams.detect import MeshBody, detect_joints

    part = load_cad(spec)
    found = detect_joints([MeshBody(b.name, b.vertices, b.faces) for b in part.bodies])
    u = [d for d in found if len(d.corner_angles) == 2]
    assert len(u) == 4 and all(not d.closed for d in u)  # each gusset: 80 + 8 + 80 mm around its edge
    assert [d.length for d in u] == pytest.approx([0.168] * 4, abs=1e-9)
    for d in u:  # segment normals: each segment's own faces, unit, perpendicular to the segment
        D = np.diff(d.points, axis=0)
        for N in (d.segment_normals_a, d.segment_normals_b):
            assert N.shape == (len(d.points) - 1, 3)
            assert np.abs(np.linalg.norm(N, axis=1) - 1.0).max() < 1e-12
            assert np.abs(np.einsum("ij,ij->i", D, N)).max() < 1e-12
