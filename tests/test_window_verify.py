"""Torch-angle windows in verify and report: the angles measured along a windowed plan against its window.

The oracle for the angles is independent of what verify reads: the seams re-extracted from the spec
with the nominal angles set to 0 (their torch frames ARE the seam frames F), chain FK (not pinocchio)
of the trajectory's joints, and scipy's intrinsic "XYZ" Euler angles (``Rx(w) · Ry(t) · Rz(φ)``).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest
from conftest import TEE, copy_mcap, seamplan, write
from matplotlib.colors import to_hex
from matplotlib.image import imread
from scipy.spatial.transform import Rotation

from pipeline.app.figures import WINDOW_SHADE, torch_angles_figure
from pipeline.app.job import run_plan
from pipeline.app.planner import load_context
from pipeline.app.recorded import TorchWindow, cell_from_record
from pipeline.app.report import make_report
from pipeline.app.verify import (
    ORIENTATION_ROW,
    SPIN_ROW,
    TRAVEL_ROW,
    WORK_ROW,
    tracked_torch_angles,
    verify_trajectory,
    window_excess,
)
from pipeline.cell.load import load_spec
from pipeline.geometry.transforms import rot_x, rot_y, rot_z
from pipeline.io.mcap_read import read_mcap
from pipeline.io.record import RECORD_JSON, decode_record, encode_record
from pipeline.planning.orientations import torch_angles

TOL_DEG = 10.0  # the window's half-widths [deg]
W0, T0 = 0.0, 10.0  # the tee's nominal work and travel angles [deg]
WINDOW_ROWS = (WORK_ROW, TRAVEL_ROW, SPIN_ROW)


def tee_window(tol_deg: float = TOL_DEG, travel_deg: float = T0) -> str:
    """The bundled tee at 2 mm spacing with a ±tol_deg work and travel angle window."""
    text = TEE.read_text()
    assert "  spacing: 1\n" in text and f"  travel_angle: {T0:g}\n" in text
    text = text.replace("  spacing: 1\n", "  spacing: 2\n")
    text = text.replace(f"  travel_angle: {T0:g}\n", f"  travel_angle: {travel_deg:g}\n")
    if tol_deg > 0:
        text = text.replace(
            "  spacing: 2\n",
            f"  spacing: 2\n  work_angle_tolerance: {tol_deg:g}\n  travel_angle_tolerance: {tol_deg:g}\n",
        )
    return text


@pytest.fixture(scope="module")
def windowed(tmp_path_factory):
    """(spec path, JobResult) of the tee planned with ±10 deg windows."""
    d = tmp_path_factory.mktemp("window")
    spec = write(d, tee_window(), "tee_window.yaml")
    return spec, run_plan(spec, d / "tee_window.mcap")


def _checks(res) -> dict:
    return {c.name: c for c in res.checks}


def _verify_json(*args):
    v = seamplan("verify", *args, "--json")
    return v.returncode, {c["name"]: c for c in json.loads(v.stdout)["checks"]}


@pytest.fixture(scope="module")
def oracle(windowed, tmp_path_factory):
    """Per tracked sample of the windowed plan: index k, arc length s, (w, t, φ) [rad] by the oracle."""
    _spec, job = windowed
    loaded = read_mcap(job.mcap)
    tr = loaded.trajectory
    # the seam frames: the same seams extracted with work and travel angle 0
    zero = write(tmp_path_factory.mktemp("zero"), tee_window(0.0, travel_deg=0.0), "zero.yaml")
    ctx = load_context(load_spec(zero))
    welded = {e["seam"]: e for e in loaded.summary["sequence"]}
    frames = {}
    for seam in ctx.seams:
        e = welded[seam.name]
        frames[seam.name] = seam.reoriented(
            e["direction"] == "reverse", e["start"] / seam.length if seam.closed else 0.0
        ).poses_at
    k = np.flatnonzero(tr.on_seam & np.isfinite(tr.s))
    T_chain = job.context.robot.fk_tcp_batch(tr.q[k], job.context.tool)  # chain FK, not pinocchio
    T_pin = job.context.robot.fk_tcp_batch(tr.q[k], job.context.tool, method="pinocchio")
    np.testing.assert_allclose(T_chain, T_pin, atol=1e-9)
    seams = np.array([tr.segments[tr.segment[i]].seam for i in k])
    angles = np.zeros((len(k), 3))
    for name in np.unique(seams):
        sel = seams == name
        F = frames[str(name)](tr.s[k[sel]])[:, :3, :3]
        R = np.einsum("kji,kjl->kil", F, T_chain[sel, :3, :3])  # F^T R_fk
        angles[sel] = Rotation.from_matrix(R).as_euler("XYZ")  # intrinsic: Rx(w) Ry(t) Rz(phi)
    return k, tr.s[k], angles


# ----------------------------------------------------------------------------------------------
# (a) torch_angles against scipy


def test_torch_angles_inverts_intrinsic_xyz_euler_angles_as_scipy():
    rng = np.random.default_rng(14)
    n = 2000
    w = rng.uniform(-np.pi, np.pi, n)
    t = rng.uniform(-0.49 * np.pi, 0.49 * np.pi, n)  # |t| < 90 deg: the parametrisation's chart
    phi = rng.uniform(-np.pi, np.pi, n)
    R = Rotation.from_euler("XYZ", np.stack([w, t, phi], axis=1)).as_matrix()
    np.testing.assert_allclose(R[7], rot_x(w[7]) @ rot_y(t[7]) @ rot_z(phi[7]), atol=1e-12)
    got = torch_angles(R)
    np.testing.assert_allclose(got, np.stack([w, t, phi], axis=1), atol=1e-9)
    # and scipy reads torch_angles' angles back to the same rotations
    back = Rotation.from_euler("XYZ", got).as_matrix()
    np.testing.assert_allclose(back, R, atol=1e-12)
    # random rotations (scipy's own sampling): the same angles as scipy's inverse
    Rr = Rotation.random(500, random_state=3)
    ref = Rr.as_euler("XYZ")
    ok = np.abs(ref[:, 1]) < np.radians(85)
    np.testing.assert_allclose(torch_angles(Rr.as_matrix())[ok], ref[ok], atol=1e-9)


# ----------------------------------------------------------------------------------------------
# (b) a windowed plan verifies, its angles inside the window by an independent measurement


def test_windowed_plan_verifies_with_the_window_rows(windowed):
    _spec, job = windowed
    code, checks = _verify_json(job.mcap)
    assert code == 0, [c for c in checks.values() if not c["ok"]]
    assert set(WINDOW_ROWS) <= set(checks) and ORIENTATION_ROW not in checks
    tol = math.radians(0.5)  # process.angle_tolerance (the default)
    for name in WINDOW_ROWS:
        assert checks[name]["limit"] == pytest.approx(tol) and checks[name]["unit"] == "rad"


def test_windowed_plan_uses_the_window_and_stays_inside_it_by_an_independent_measurement(windowed, oracle):
    _spec, job = windowed
    _k, _s, angles = oracle
    ang_tol = job.cell.process.angle_tolerance
    dw = np.abs(angles[:, 0] - math.radians(W0))
    dt = np.abs(angles[:, 1] - math.radians(T0))
    window = math.radians(TOL_DEG)
    assert dw.max() <= window + ang_tol and dt.max() <= window + ang_tol
    assert np.abs(angles[:, 2]).max() <= ang_tol  # no tool_spin: the torch does not spin
    # the plan does use the window (else this test would show nothing)
    assert dw.max() > math.radians(4.0) or dt.max() > math.radians(4.0)


def test_verify_measures_the_same_angles_as_the_oracle(windowed, oracle):
    """verify's measurement (the record's nominal frames, pinocchio FK) = the oracle's within 1e-4 rad."""
    _spec, job = windowed
    k, s, angles = oracle
    loaded = read_mcap(job.mcap)
    cell = cell_from_record(loaded.record, "tee_window.mcap")
    assert cell.window == TorchWindow(
        math.radians(W0),
        math.radians(T0),
        math.radians(TOL_DEG),
        math.radians(TOL_DEG),
        None,
        math.radians(60),
    )  # max_angle_rate: the default 60°/s
    got = tracked_torch_angles(loaded.trajectory, cell.robot, cell.tool, cell.seam_poses(), cell.window)
    (sa,) = got
    np.testing.assert_array_equal(sa.k, k)
    np.testing.assert_array_equal(sa.s, s)
    assert np.abs(sa.angles - angles).max() < 1e-4  # [rad]: the record's spline vs the extractor
    # the rows' worst values are the oracle's excess over the window
    res = verify_trajectory(
        loaded.trajectory,
        cell.robot,
        cell.tool,
        cell.world,
        cell.seam_poses(),
        pos_tol=cell.path_tolerance,
        ang_tol=cell.angle_tolerance,
        window=cell.window,
    )
    rows = _checks(res)
    win = math.radians(TOL_DEG)
    assert rows[WORK_ROW].worst == pytest.approx(
        np.abs(angles[:, 0] - math.radians(W0)).max() - win, abs=1e-4
    )
    assert rows[TRAVEL_ROW].worst == pytest.approx(
        np.abs(angles[:, 1] - math.radians(T0)).max() - win, abs=1e-4
    )
    assert rows[SPIN_ROW].worst == pytest.approx(np.abs(angles[:, 2]).max(), abs=1e-4)


# ----------------------------------------------------------------------------------------------
# (c) torches outside the window fail


def test_narrower_window_fails_the_work_and_travel_rows(windowed, oracle):
    _spec, job = windowed
    _k, _s, angles = oracle
    loaded = read_mcap(job.mcap)
    cell = cell_from_record(loaded.record, "tee_window.mcap")
    narrow = replace(cell.window, work_tolerance=math.radians(2.0), travel_tolerance=math.radians(2.0))
    kw = {"pos_tol": cell.path_tolerance, "ang_tol": cell.angle_tolerance}
    res = verify_trajectory(
        loaded.trajectory, cell.robot, cell.tool, cell.world, cell.seam_poses(), window=narrow, **kw
    )
    rows = _checks(res)
    for name, j, nominal in ((WORK_ROW, 0, W0), (TRAVEL_ROW, 1, T0)):
        dev = np.abs(angles[:, j] - math.radians(nominal))
        assert not rows[name].ok
        assert rows[name].violations == pytest.approx(int(np.sum(dev > math.radians(2.5))), abs=2)
        assert rows[name].worst == pytest.approx(dev.max() - math.radians(2.0), abs=1e-4)
    assert rows[SPIN_ROW].ok


def test_a_spun_torch_fails_the_spin_row_unless_tool_spin_allows_it(windowed):
    """A TCP turned by 2 deg about its axis (the tool file's TCP rotated): only the spin row sees it."""
    _spec, job = windowed
    loaded = read_mcap(job.mcap)
    cell = cell_from_record(loaded.record, "tee_window.mcap")
    T = np.array(cell.tool.T_tool0_tcp)
    T[:3, :3] = T[:3, :3] @ rot_z(math.radians(2.0))
    spun = replace(cell.tool, T_tool0_tcp=T)
    kw = {"pos_tol": cell.path_tolerance, "ang_tol": cell.angle_tolerance}
    base = _checks(
        verify_trajectory(
            loaded.trajectory, cell.robot, cell.tool, cell.world, cell.seam_poses(), window=cell.window, **kw
        )
    )
    rows = _checks(
        verify_trajectory(
            loaded.trajectory, cell.robot, spun, cell.world, cell.seam_poses(), window=cell.window, **kw
        )
    )
    assert not rows[SPIN_ROW].ok and rows[SPIN_ROW].worst > math.radians(2.0) - math.radians(0.2)
    for name in (WORK_ROW, TRAVEL_ROW):  # Rz(phi) on the right: work and travel angle unchanged
        assert rows[name].worst == pytest.approx(base[name].worst, abs=1e-9)
    free = replace(cell.window, spin=(math.radians(-5.0), math.radians(5.0)))
    rows = _checks(
        verify_trajectory(
            loaded.trajectory, cell.robot, spun, cell.world, cell.seam_poses(), window=free, **kw
        )
    )
    assert rows[SPIN_ROW].ok and rows[SPIN_ROW].worst < -math.radians(2.5)
    # the spin range is a range on the circle: [170, 190] deg holds 180 = -180
    ex = window_excess(TorchWindow(spin=(math.radians(170), math.radians(190))), np.array([[0, 0, -np.pi]]))
    assert ex[0, 2] == pytest.approx(-math.radians(10.0))


def test_verify_against_a_spec_with_a_narrower_window_fails(windowed, tmp_path):
    _spec, job = windowed
    narrow = write(tmp_path, tee_window(2.0), "narrow.yaml")
    code, checks = _verify_json(job.mcap, "--spec", narrow)
    assert code == 5
    assert not checks[WORK_ROW]["ok"] and not checks[TRAVEL_ROW]["ok"]
    assert checks[WORK_ROW]["worst"] > math.radians(5.0)  # the plan welds at up to 10 deg off


def test_a_record_without_the_window_keys_checks_the_nominal_frame(windowed, tmp_path):
    """An older record (no window keys): it loads, no window, and the windowed torch fails the old row."""
    _spec, job = windowed

    def drop(name, data):
        if name != RECORD_JSON:
            return data
        doc = json.loads(data)
        for key in (
            "work_angle",
            "travel_angle",
            "work_angle_tolerance",
            "travel_angle_tolerance",
            "tool_spin",
        ):
            del doc[key]
        return json.dumps(doc, allow_nan=False, sort_keys=True).encode()

    old = copy_mcap(job.mcap, tmp_path / "old.mcap", attachment=drop)
    rec = read_mcap(old).record
    assert (rec.work_angle, rec.work_angle_tolerance, rec.travel_angle_tolerance, rec.tool_spin) == (
        0,
        0,
        0,
        None,
    )
    code, checks = _verify_json(old)
    assert code == 5 and not checks[ORIENTATION_ROW]["ok"] and WORK_ROW not in checks
    fresh = read_mcap(job.mcap).record
    assert fresh.work_angle_tolerance == pytest.approx(math.radians(TOL_DEG))
    assert fresh.travel_angle == pytest.approx(math.radians(T0))


def test_record_round_trips_the_window_and_the_tool_spin(windowed):
    _spec, job = windowed
    rec = replace(read_mcap(job.mcap).record, tool_spin=(-math.pi, math.pi, math.radians(30.0)))
    back = decode_record({name: data for name, _media, data in encode_record(rec)}, "mem")
    for key in ("work_angle", "travel_angle", "work_angle_tolerance", "travel_angle_tolerance", "tool_spin"):
        assert getattr(back, key) == getattr(rec, key)
    cell = cell_from_record(back, "mem")
    assert cell.window.spin == (-math.pi, math.pi) and cell.window.windowed


# ----------------------------------------------------------------------------------------------
# (d) the report


def test_report_of_a_windowed_plan_shows_the_torch_angles(windowed, tmp_path):
    _spec, job = windowed
    res = make_report(job.mcap, tmp_path / "rep")
    names = [p.name for p in res.images]
    assert "torch_angles.png" in names
    assert 'src="torch_angles.png"' in res.index.read_text()
    img = imread(tmp_path / "rep" / "torch_angles.png")
    assert img.shape[0] > 200 and img.shape[1] > 600 and img[..., :3].std() > 0.02


def test_torch_angles_figure_draws_the_oracle_angles_and_the_window(windowed, oracle):
    _spec, job = windowed
    k, s, angles = oracle
    loaded = read_mcap(job.mcap)
    cell = cell_from_record(loaded.record, "tee_window.mcap")
    seams = tracked_torch_angles(loaded.trajectory, cell.robot, cell.tool, cell.seam_poses(), cell.window)
    fig = torch_angles_figure(seams, cell.window, cell.angle_tolerance)
    axes = np.array(fig.axes).reshape(-1, 2)
    assert axes.shape == (1, 2)
    for j, (ax, nominal) in enumerate(zip(axes[0], (W0, T0), strict=True)):
        measured = next(ln for ln in ax.get_lines() if ln.get_label() == "measured (FK)")
        x, y = (np.asarray(a, dtype=float) for a in measured.get_data())
        keep = np.isfinite(x)
        np.testing.assert_allclose(x[keep], s * 1000.0)
        assert np.abs(y[keep] - np.degrees(angles[:, j])).max() < 0.01  # [deg]
        (band,) = [p for p in ax.patches if p.get_label().startswith("window")]
        assert to_hex(band.get_facecolor()) == WINDOW_SHADE
        ext = band.get_extents()  # display coordinates (axhspan: x in axes, y in data coordinates)
        y_lo, y_hi = ax.transData.inverted().transform([[0, ext.y0], [0, ext.y1]])[:, 1]
        assert y_lo == pytest.approx(nominal - TOL_DEG, abs=0.05) and y_hi == pytest.approx(
            nominal + TOL_DEG, abs=0.05
        )


def test_report_without_a_window_has_no_torch_angles_figure(tmp_path):
    spec = write(tmp_path, re.sub(r"spacing: [0-9.]+", "spacing: 4", TEE.read_text()), "tee.yaml")
    job = run_plan(spec, tmp_path / "tee.mcap")
    res = make_report(job.mcap, tmp_path / "rep")
    assert "torch_angles.png" not in [p.name for p in res.images]
