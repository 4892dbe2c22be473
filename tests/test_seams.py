"""Seam geometry against analytic oracles: cylinders, spheres, planes, numerical curve integrals."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

import pipeline.cell.load as spec_mod
from pipeline.cell.load import load_spec
from pipeline.cell.workpiece import build_workpiece
from pipeline.errors import SpecError
from pipeline.geometry.transforms import rot_x, rot_y, rotation_angle
from pipeline.resources import workpieces_dir
from pipeline.seams.extract import extract_seams

R_MAIN, R_BRANCH = 0.06, 0.03
X0, Z_AXIS = 0.5, 0.12  # tee: part at x = 0.5 m, main axis at z = 0.12 m (world)
DEG = math.pi / 180


@pytest.fixture(autouse=True)
def _resources(monkeypatch):
    monkeypatch.setattr(spec_mod, "list_robots", lambda: ["ur10e", "ur5", "ur5e"])
    monkeypatch.setattr(spec_mod, "list_tools", lambda: ["flange", "torch22"])


def seams_of(path):
    cell = load_spec(path)
    return cell, extract_seams(cell, build_workpiece(cell))


def tee_spec(
    tmp_path,
    branch="length: 150, center: [0, 0, 195]",
    seam="{name: saddle, intersection: [main, branch]}",
    extra="",
):
    text = (
        textwrap.dedent(f"""\
        units: {{length: mm, angle: deg}}
        robot: ur5
        tool: torch22
        workpiece:
          pose: {{xyz: [500, 0, 0]}}
          solids:
            - {{name: main,   cylinder: {{radius: 60, length: 500, center: [0, 0, 120], axis: [1, 0, 0]}}}}
            - {{name: branch, cylinder: {{radius: 30, {branch}, axis: [0, 0, 1]}}}}
        seams:
          - {seam}
        process: {{travel_speed: 8, work_angle: 5, travel_angle: 10, standoff: 15, spacing: 1}}
        """)
        + extra
    )
    p = tmp_path / "tee.yaml"
    p.write_text(text)
    return p


def main_dist(P, z_axis=Z_AXIS):  # distance to the analytic main cylinder surface (axis along x) [m]
    return np.abs(np.hypot(P[:, 1], P[:, 2] - z_axis) - R_MAIN)


def branch_dist(P, y0=0.0, x0=X0):  # distance to the analytic vertical branch surface [m]
    return np.abs(np.hypot(P[:, 0] - x0, P[:, 1] - y0) - R_BRANCH)


def analytic_saddle_length(R, r, y0=0.0):
    def speed(t):  # curve (r cos t, y0 + r sin t, sqrt(R^2 - (y0 + r sin t)^2))
        y = y0 + r * math.sin(t)
        dz = -y * r * math.cos(t) / math.sqrt(R * R - y * y)
        return math.sqrt(r * r + dz * dz)

    return quad(speed, 0, 2 * math.pi, epsabs=1e-13, limit=200)[0]


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def fd_tangent(seam):
    P = seam.points
    if seam.closed:  # last sample repeats the first
        Q = P[:-1]
        t = np.roll(Q, -1, 0) - np.roll(Q, 1, 0)
        return unit(np.vstack([t, t[:1]]))
    t = np.gradient(P, seam.s, axis=0)
    return unit(t)


# --- the tee -------------------------------------------------------------------------------------


def test_tee_points_on_both_cylinders(tmp_path):
    cell, (seam,) = seams_of(tee_spec(tmp_path))
    # mesh faceting bound of both cylinders at the chosen segment counts
    bound = max(s.radius * (1 - math.cos(math.pi / s.segments)) for s in cell.solids)
    assert bound <= 2e-4
    # residual stated: snapping to the analytic surfaces leaves < 1 um, far below the faceting bound
    assert main_dist(seam.points).max() < 1e-6
    assert branch_dist(seam.points).max() < 1e-6
    # also between the samples (the spline, not just its nodes)
    mid = (seam.s[1:] + seam.s[:-1]) / 2
    _, P, _ = seam.sample(mid)
    assert max(main_dist(P).max(), branch_dist(P).max()) < 1e-6


def test_tee_length_matches_analytic_saddle(tmp_path):
    _, (seam,) = seams_of(tee_spec(tmp_path))
    L = analytic_saddle_length(R_MAIN, R_BRANCH)
    assert abs(seam.length - L) / L < 5e-3  # the bound
    assert abs(seam.length - L) / L < 1e-5  # what the spline actually achieves
    assert seam.closed
    np.testing.assert_allclose(np.diff(seam.s), seam.length / (len(seam) - 1), rtol=1e-9)
    assert np.diff(seam.s).max() <= 1e-3 + 1e-12
    assert 150 <= len(seam) <= 400


def test_tee_frames(tmp_path):
    cell, (seam,) = seams_of(tee_spec(tmp_path))
    T = seam.T_world_tcp
    R = T[:, :3, :3]
    np.testing.assert_allclose(np.swapaxes(R, 1, 2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    work, travel, standoff = 5 * DEG, 10 * DEG, 0.015
    R0 = R @ (rot_x(work) @ rot_y(travel)).T  # undo the process angles
    P = seam.points
    # z0: negated bisector of the analytic normals (independent of the code under test)
    n_main = unit(np.stack([np.zeros(len(P)), P[:, 1], P[:, 2] - Z_AXIS], 1))
    n_branch = unit(np.stack([P[:, 0] - X0, P[:, 1], np.zeros(len(P))], 1))
    z0 = -unit(n_main + n_branch)
    ang = np.arccos(np.clip(np.sum(R0[:, :, 2] * z0, 1), -1, 1))
    assert ang.max() < 0.01 * DEG
    np.testing.assert_allclose(seam.normals[:, 0], n_main, atol=1e-6)
    np.testing.assert_allclose(seam.normals[:, 1], n_branch, atol=1e-6)
    # x along the travel tangent (finite differences of the points) within 1 deg
    t = fd_tangent(seam)
    ang = np.arccos(np.clip(np.sum(R0[:, :, 0] * t, 1), -1, 1))
    assert ang.max() < 1 * DEG
    # push: the torch axis leans forward along travel by the travel angle (Rx(w) Ry(t) e_z . e_x = sin t),
    # and sideways by the work angle (. e_y = -sin w cos t)
    np.testing.assert_allclose(np.sum(R[:, :, 2] * R0[:, :, 0], 1), math.sin(travel), atol=1e-9)
    np.testing.assert_allclose(
        np.sum(R[:, :, 2] * R0[:, :, 1], 1), -math.sin(work) * math.cos(travel), atol=1e-9
    )
    # stand-off along -z_tcp
    np.testing.assert_allclose(T[:, :3, 3], P - standoff * R[:, :, 2], atol=1e-12)
    # continuity: consecutive frames differ by at most 2 x spacing / smallest radius (no flips)
    step = rotation_angle(R[:-1], R[1:])
    assert step.max() < 2 * cell.process.spacing / R_BRANCH


def test_poses_at_reproduces_samples_and_interpolates(tmp_path):
    _, (seam,) = seams_of(tee_spec(tmp_path))
    np.testing.assert_allclose(seam.poses_at(seam.s), seam.T_world_tcp, atol=1e-12)
    mid = (seam.s[1:] + seam.s[:-1]) / 2
    Tm = seam.poses_at(mid)
    R = seam.T_world_tcp[:, :3, :3]
    step = rotation_angle(R[:-1], R[1:])
    assert np.all(rotation_angle(R[:-1], Tm[:, :3, :3]) <= step + 1e-9)
    assert np.all(rotation_angle(Tm[:, :3, :3], R[1:]) <= step + 1e-9)
    # closed: s wraps around
    np.testing.assert_allclose(seam.poses_at([seam.length + 0.01]), seam.poses_at([0.01]), atol=1e-12)
    assert seam.T_world_tcp.flags.writeable is False


def test_default_start_and_direction_rule(tmp_path):
    _, (seam,) = seams_of(tee_spec(tmp_path))
    # start at the largest x: (x0 + r, 0, axis + R) on the saddle
    np.testing.assert_allclose(seam.points[0], [X0 + R_BRANCH, 0, Z_AXIS + R_MAIN], atol=2e-4)
    np.testing.assert_allclose(seam.points[-1], seam.points[0], atol=1e-12)
    # counter-clockwise seen from +z: positive signed area of the xy projection
    Q = seam.points[:-1, :2] - seam.points[:-1, :2].mean(0)
    area = 0.5 * np.sum(Q[:, 0] * np.roll(Q[:, 1], -1) - Q[:, 1] * np.roll(Q[:, 0], -1))
    assert area > 0


def test_user_start_and_direction(tmp_path):
    seam_text = "{name: saddle, intersection: [main, branch], start: [0, -40, 150], direction: [1, 0, 0]}"
    _, (seam,) = seams_of(tee_spec(tmp_path, seam=seam_text))
    # nearest saddle point to (0, -40, 150) mm is the side point (0, -30, 120 + sqrt(60^2 - 30^2)) mm
    np.testing.assert_allclose(
        seam.points[0], [X0, -0.03, Z_AXIS + math.sqrt(R_MAIN**2 - R_BRANCH**2)], atol=3e-4
    )
    assert (seam.points[1] - seam.points[0])[0] > 0


def test_through_branch_gives_two_seams(tmp_path):
    cell, seams = seams_of(tee_spec(tmp_path, branch="length: 300, center: [0, 0, 120]"))
    assert [s.name for s in seams] == ["saddle#1", "saddle#2"]
    assert all(s.closed and s.spec_name == "saddle" for s in seams)
    L = analytic_saddle_length(R_MAIN, R_BRANCH)
    for s in seams:
        assert max(main_dist(s.points).max(), branch_dist(s.points).max()) < 1e-6
        assert abs(s.length - L) / L < 1e-5
    assert seams[0].points[:, 2].min() > Z_AXIS > seams[1].points[:, 2].max()  # top first


def test_non_intersecting_solids(tmp_path):
    p = tee_spec(tmp_path, branch="length: 150, center: [0, 500, 195]")
    cell = load_spec(p)
    with pytest.raises(SpecError) as ei:
        extract_seams(cell, build_workpiece(cell))
    msg = str(ei.value)
    assert "\n" not in msg and str(p.resolve()) in msg
    assert (
        "seams[0].intersection" in msg and "'main'" in msg and "'branch'" in msg and "do not intersect" in msg
    )


def test_offset_and_lateral(tmp_path):
    # bundled files: main pipes along world x at y = 0, axis z = 0.07 m; offset tee branch axis at
    # (x, y) = (0.465, -0.02) m
    z_axis = 0.07
    _, (seam,) = seams_of(workpieces_dir() / "offset_tee.yaml")
    P = seam.points
    assert max(main_dist(P, z_axis).max(), branch_dist(P, -0.02, 0.465).max()) < 1e-6
    L = analytic_saddle_length(R_MAIN, R_BRANCH, -0.02)
    assert abs(seam.length - L) / L < 1e-5
    cell, (seam,) = seams_of(workpieces_dir() / "lateral.yaml")
    b = cell.solid("branch").T_world_solid
    q = (seam.points - b[:3, 3]) @ b[:3, :3]
    assert np.abs(np.hypot(q[:, 0], q[:, 1]) - R_BRANCH).max() < 1e-6
    assert main_dist(seam.points, z_axis).max() < 1e-6


# --- curves on surfaces --------------------------------------------------------------------------


def test_sphere_ring(tmp_path):
    cell, seams = seams_of(workpieces_dir() / "sphere_ring.yaml")
    ring = next(s for s in seams if s.name == "ring")
    ball = cell.solid("ball")
    c, r = ball.T_world_solid[:3, 3], ball.radius
    d = ring.points - c
    assert np.abs(np.linalg.norm(d, axis=1) - r).max() < 1e-6
    (spec,) = [s for s in cell.seams if s.name == "ring"]
    assert np.abs((ring.points - spec.plane_point) @ spec.plane_normal).max() < 1e-9
    ang = np.arccos(np.clip(np.sum(ring.normals * unit(d), 1), -1, 1))
    assert ang.max() < 0.5 * DEG
    # circle: length 2 pi rho with rho from the plane's distance to the centre
    h = (c - spec.plane_point) @ spec.plane_normal
    assert ring.length == pytest.approx(2 * math.pi * math.sqrt(r * r - h * h), rel=1e-6)
    assert ring.closed and ring.normals.shape == (len(ring), 3)
    # single surface: z_tcp (with the angles undone) is the negated normal
    R0 = ring.T_world_tcp[:, :3, :3] @ (rot_x(cell.process.work_angle) @ rot_y(cell.process.travel_angle)).T
    np.testing.assert_allclose(R0[:, :, 2], -unit(d), atol=1e-6)
    # the ball/plate fillet: a circle on the plate top at the sphere radius
    (base,) = [s for s in seams if s.name == "base"]
    top = cell.solid("plate").T_world_solid[2, 3] + cell.solid("plate").size[2] / 2
    assert np.abs(base.points[:, 2] - top).max() < 1e-9
    assert np.abs(np.linalg.norm(base.points - c, axis=1) - r).max() < 1e-6


def test_ring_on_pipe_and_hidden_parts(tmp_path):
    ring = "{name: ring, on_surface: main, plane: {point: [-150, 0, 0], normal: [1, 0, 0]}}"
    cut = "\n          - {name: cut, on_surface: main, plane: {point: [0, 0, 0], normal: [1, 0, 0]}}"
    _, seams = seams_of(tee_spec(tmp_path, seam=ring + cut))
    ring, cut = seams
    assert ring.closed and ring.length == pytest.approx(2 * math.pi * R_MAIN, rel=1e-6)
    assert main_dist(ring.points).max() < 1e-6
    np.testing.assert_allclose(ring.points[:, 0], X0 - 0.15, atol=1e-12)
    # at x = 0 the branch covers the top of the main pipe: the section stops where the branch begins
    assert not cut.closed
    ends = cut.points[[0, -1]]
    assert branch_dist(ends).max() < 1e-6 and main_dist(cut.points).max() < 1e-6
    open_angle = 2 * math.asin(R_BRANCH / R_MAIN)
    assert cut.length == pytest.approx((2 * math.pi - open_angle) * R_MAIN, rel=1e-6)


# --- mesh solid: plate-and-rib fillet ------------------------------------------------------------


def test_rib_fillet_from_mesh():
    cell, seams = seams_of(workpieces_dir() / "rib_fillet.yaml")
    assert [s.name for s in seams] == ["fillet#1", "fillet#2"]
    plate = cell.solid("plate")
    top = plate.T_world_solid[2, 3] + plate.size[2] / 2
    centre = cell.solid("rib").T_world_solid[:3, 3]
    for seam, rho in zip(seams, (0.305, 0.295), strict=True):
        assert not seam.closed
        P = seam.points
        assert np.abs(P[:, 2] - top).max() < 1e-9  # on the analytic plate top
        radial = P[:, :2] - centre[:2]
        # rib wall vertices lie on the true arcs; chords sag by r (1 - cos(0.25 deg)) = 3 um
        assert np.abs(np.linalg.norm(radial, axis=1) - rho).max() < 1e-5
        ends = np.degrees(np.arctan2(radial[[0, -1], 1], radial[[0, -1], 0]))
        np.testing.assert_allclose(sorted(ends), [-27, 27], atol=0.01)  # the two clip planes
        n_rib = np.zeros_like(P)
        n_rib[:, :2] = unit(radial) * (1 if rho > 0.3 else -1)
        ang = np.arccos(np.clip(np.sum(seam.normals[:, 1] * n_rib, 1), -1, 1))
        assert ang.max() < 0.5 * DEG  # smoothed mesh normals
        np.testing.assert_allclose(seam.normals[:, 0], np.broadcast_to([0, 0, 1], P.shape), atol=1e-12)
        # no torch wobble from the faceting: the frame turns at the steady rate spacing / rho
        step = rotation_angle(seam.T_world_tcp[:-1, :3, :3], seam.T_world_tcp[1:, :3, :3])
        ds = np.diff(seam.s)
        assert np.abs(step - ds / rho).max() < 2e-4


# --- paper-style waypoint path -------------------------------------------------------------------


def test_paper_path():
    cell, (seam,) = seams_of(workpieces_dir() / "paper_path.yaml")
    (spec,) = cell.seams
    W = spec.Ts_world_waypoint
    assert len(seam) == 301 and seam.kind == "waypoints" and not seam.closed
    np.testing.assert_allclose(seam.T_world_tcp[[0, -1]], W[[0, -1]], atol=1e-12)
    # the curve passes through every waypoint, with the waypoint's orientation (slerp knots)
    for Tw in W[1:-1]:
        res = minimize_scalar(
            lambda s, Tw=Tw: np.linalg.norm(seam.poses_at([s])[0, :3, 3] - Tw[:3, 3]),
            bounds=(0, seam.length),
            method="bounded",
            options={"xatol": 1e-10},
        )
        assert res.fun < 1e-6
        assert rotation_angle(seam.poses_at([res.x])[0, :3, :3], Tw[:3, :3]) < 1e-4
    # arc length is the length of the sampled curve
    dense = seam.poses_at(np.linspace(0, seam.length, 20001))[:, :3, 3]
    assert np.linalg.norm(np.diff(dense, axis=0), axis=1).sum() == pytest.approx(seam.length, rel=1e-6)
    np.testing.assert_allclose(seam.poses_at(seam.s), seam.T_world_tcp, atol=1e-12)
    R = seam.T_world_tcp[:, :3, :3]
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
