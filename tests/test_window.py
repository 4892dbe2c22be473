"""Torch-angle windows: orientation samples, the window's graph DP against brute force, bundled parts.

Oracles: the samples against scipy's intrinsic X-Y-Z Euler rotations; the DP's (reconfigurations,
cost) optimum against an exhaustive enumeration of every candidate sequence, with the links written
from their definition here; on the bundled parts the nominal plan (never fewer reconfigurations) and
FK of the chosen configurations measured back into work/travel angles in the seam frames.
"""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.app.planner import load_context, plan_seam
from pipeline.cell.load import load_spec
from pipeline.geometry.transforms import rot_x, rot_y, rot_z
from pipeline.planning.candidates import Candidates
from pipeline.planning.cost import CycleTimeModel, evaluate_path
from pipeline.planning.orientations import sample_orientations, torch_angles
from pipeline.planning.tntp import solve_tntp_flat
from pipeline.planning.window import best_windowed, relabel

D2R = math.pi / 180


def test_samples_are_the_window_grid_and_compose_as_euler_xyz():
    w0, t0 = 0.1, 0.2
    ori = sample_orientations(
        (0.0, 0.3), work_angle=w0, travel_angle=t0, work_tolerance=0.1, travel_tolerance=0.07, step=0.05
    )
    assert len(ori) == 5 * 5 * 2  # ceil(0.1/0.05)=2 -> 5 values; ceil(0.07/0.05)=2 -> 5 values
    for dim, tol in ((0, 0.1), (1, 0.07)):
        vals = np.unique(ori.angles[:, dim])
        assert vals[0] == pytest.approx(-tol) and vals[-1] == pytest.approx(tol)
        assert 0.0 in vals and np.all(np.diff(vals) <= 0.05 + 1e-12)
    R0 = Rotation.from_euler("XYZ", [w0, t0, 0.0]).as_matrix()
    for (dw, dt, ph), D in zip(ori.angles, ori.D, strict=True):
        want = Rotation.from_euler("XYZ", [w0 + dw, t0 + dt, ph]).as_matrix()
        np.testing.assert_allclose(R0 @ D, want, atol=1e-12)
        np.testing.assert_allclose(torch_angles(R0 @ D)[0], [w0 + dw, t0 + dt, ph], atol=1e-12)
    a, b = ori.neighbour_pairs()
    assert np.all(np.abs(ori.grid[a] - ori.grid[b]).max(axis=1) == 1)
    # without windows the samples are the plain spins, exactly as before
    spins = sample_orientations((-0.5, 0.0, 0.5))
    for k, phi in enumerate((-0.5, 0.0, 0.5)):
        np.testing.assert_array_equal(spins.D[k], rot_z(phi))
    assert not spins.windowed and spins.spins == (-0.5, 0.0, 0.5)


def _synthetic(rng, n, ori, eps):
    """Candidates on n waypoints: 2 branches 1 rad apart, every sample, smooth with random breaks."""
    S = len(ori)
    q, wp, sp, br = [], [], [], []
    base = rng.uniform(-0.5, 0.5, size=(2, 6))
    drift = rng.uniform(-1, 1, size=(S, 2, 6))
    for i in range(n):
        for o in range(S):
            for b in range(2):
                if rng.random() < 0.2:
                    continue  # this configuration is invalid here
                x = base[b] + [1.0 * b] * 6 + 0.04 * ori.grid[o, 0] + 0.3 * eps * i * drift[o, b] / 6
                if rng.random() < 0.25:
                    x = x + rng.choice([-1, 1]) * 2 * eps  # a jump: this sample's state breaks here
                q.append(x)
                wp.append(i)
                sp.append(o)
                br.append(b)
    m = len(wp)
    return Candidates(
        q=np.array(q),
        waypoint=np.array(wp),
        branch=np.array(br),
        spin=np.array(sp),
        manipulability=np.ones(m),
        n_waypoints=n,
        spins=ori.spins,
        reasons=("valid",),
        counts=np.zeros((n, 1), dtype=np.int64),
        orientations=ori,
    )


def _brute_force(c, ori, eps, model, dt, max_rate, weight, home):
    """Lexicographic (reconfigurations, cost) minimum over every candidate sequence, from the definitions."""
    n = c.n_waypoints
    per = [np.flatnonzero(c.waypoint == i) for i in range(n)]

    def linked(a, b, i):
        if np.abs(c.q[a] - c.q[b]).max() >= eps:
            return False
        oa, ob = c.spin[a], c.spin[b]
        if oa == ob:
            return True
        near = np.abs(ori.grid[oa] - ori.grid[ob]).max() == 1
        return bool(near and c.branch[a] == c.branch[b] and ori.turn([oa], [ob])[0] <= max_rate * dt[i])

    best = None
    for seq in itertools.product(*per):
        r, cost = 0, 0.0
        if home is not None:
            cost += float(model.home_time(home, c.q[[seq[0], seq[-1]]]).sum())
        for i in range(n - 1):
            a, b = seq[i], seq[i + 1]
            dev = ori.deviation[c.spin[b]]
            if linked(a, b, i):
                cost += float(model.track_time(np.array([i]), c.q[[a]], c.q[[b]])[0])
                cost += weight * (dt[i] * dev + ori.turn([c.spin[a]], [c.spin[b]])[0])
            else:
                r += 1
                cost += float(model.bridge_time(c.q[[a]], c.q[[b]])[0]) + weight * dt[i] * dev
        if best is None or (r, cost) < (best[0], best[1] - 1e-12):
            best = (r, cost)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_window_dp_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    ori = sample_orientations(work_tolerance=5 * D2R, step=5 * D2R)  # 3 work-angle samples
    eps = 0.1
    c = _synthetic(rng, 5, ori, eps)
    dt = np.full(4, 0.125)
    model = CycleTimeModel(track_dt=dt, vmax=np.full(6, 1.0), bridge_overhead=0.7)
    home = rng.uniform(-0.5, 0.5, 6) if seed % 2 else None
    weight = [0.0, 1.0, 5.0][seed % 3]
    rate = 60 * D2R
    got = best_windowed(c, eps, model, orientations=ori, max_rate=rate, angle_weight=weight, q_home=home)
    want = _brute_force(c, ori, eps, model, dt, rate, weight, home)
    assert got.reconfigurations == want[0]
    assert got.cost == pytest.approx(want[1], abs=1e-9)
    # relabelled states carry the path: the paper's DP on them finds the same count, the path scores it
    state, _n = relabel(np.arange(c.q.shape[0]), got.candidate, got.linked)
    assert solve_tntp_flat(c.waypoint, state, c.n_waypoints).reconfigurations == want[0]
    assert evaluate_path(c.waypoint, state, c.q, model, got.candidate).reconfigurations == want[0]


def test_a_slow_rate_forbids_turning():
    rng = np.random.default_rng(11)
    ori = sample_orientations(work_tolerance=5 * D2R, step=5 * D2R)
    c = _synthetic(rng, 5, ori, 0.1)
    dt = np.full(4, 0.125)
    model = CycleTimeModel(track_dt=dt, vmax=np.full(6, 1.0))
    slow = best_windowed(c, 0.1, model, orientations=ori, max_rate=1 * D2R, angle_weight=0.0)
    ch = slow.candidate
    assert not np.any(slow.linked & (c.spin[ch[:-1]] != c.spin[ch[1:]]))  # 5° in 0.125 s > 1°/s
    want = _brute_force(c, ori, 0.1, model, dt, 1 * D2R, 0.0, None)
    assert slow.reconfigurations == want[0]


def _verify_against_spec(loaded, ctx, max_rate):
    """verify of a loaded plan against the spec's seams, tolerances and torch-angle window."""
    from pipeline.app.recorded import TorchWindow
    from pipeline.app.verify import verify_trajectory

    pr = ctx.cell.process
    window = TorchWindow(
        pr.work_angle, pr.travel_angle, pr.work_angle_tolerance, pr.travel_angle_tolerance, None, max_rate
    )
    return verify_trajectory(
        loaded.trajectory,
        ctx.robot,
        ctx.tool,
        ctx.world,
        {sm.name: sm.poses_at for sm in ctx.seams},
        pos_tol=pr.path_tolerance,
        ang_tol=pr.angle_tolerance,
        window=window,
    )


def _plan_all(cell):
    ctx = load_context(cell)
    return ctx, [plan_seam(ctx, sm, fast=True) for sm in ctx.seams]


@pytest.mark.parametrize(
    "name, tol, fewer",
    [
        ("tee", 10, True),
        ("offset_tee", 10, True),
        ("lateral", 10, True),
        ("paper_path", 10, True),
        ("kr6_fillet", 5, False),
    ],
)
def test_windowed_plans_never_need_more_reconfigurations(name, tol, fewer):
    nominal = load_spec(f"workpieces/{name}.yaml")
    windowed = replace(
        nominal,
        process=replace(nominal.process, work_angle_tolerance=tol * D2R, travel_angle_tolerance=tol * D2R),
    )
    _c, plans_n = _plan_all(nominal)
    ctx, plans_w = _plan_all(windowed)
    r_n = sum(sp.best.reconfigurations for sp in plans_n)
    r_w = sum(sp.best.reconfigurations for sp in plans_w)
    assert r_w <= r_n
    if fewer:  # the parts where the window saves a reconfiguration (measured: tee 1 -> 0 ...)
        assert r_w < r_n
    pr = windowed.process
    R0 = rot_x(pr.work_angle) @ rot_y(pr.travel_angle)
    for sp in plans_w:
        ok = sp.chosen >= 0
        q = sp.states.candidates.q[sp.chosen[ok]]
        T_fk = ctx.robot.fk_tcp_batch(q, ctx.tool)  # independent of the IK and of the samples
        T_nom = sp.states.Ts_world_tcp[ok]
        np.testing.assert_allclose(T_fk[:, :3, 3], T_nom[:, :3, 3], atol=1e-6)
        F = T_nom[:, :3, :3] @ R0.T  # the seam frames
        ang = torch_angles(np.swapaxes(F, 1, 2) @ T_fk[:, :3, :3])
        assert np.all(np.abs(ang[:, 0] - pr.work_angle) <= pr.work_angle_tolerance + 1e-6)
        assert np.all(np.abs(ang[:, 1] - pr.travel_angle) <= pr.travel_angle_tolerance + 1e-6)
        assert np.all(np.abs(ang[:, 2]) <= 1e-6)  # no tool spin in these specs
        # the recorded samples are what FK measures
        np.testing.assert_allclose(ang, sp.sampled_angles(windowed)[sp.chosen[ok]], atol=1e-6)


@pytest.mark.parametrize("half, samples, fewer", [(10, 5, False), (60, 25, True)])
def test_fine_tool_spin_steps_plan(half, samples, fewer):
    """Before the window's graph, 5° spin steps made states bisect forever or fail (README, session 5)."""
    cell = load_spec("workpieces/tee.yaml")
    spun = replace(cell, planner=replace(cell.planner, tool_spin=(-half * D2R, half * D2R, 5 * D2R)))
    _c, nominal = _plan_all(cell)
    _c, plans = _plan_all(spun)
    assert len(plans[0].states.candidates.spins) == samples
    r_n, r_s = nominal[0].best.reconfigurations, plans[0].best.reconfigurations
    assert r_s < r_n if fewer else r_s <= r_n  # ±60°: the free spin avoids the tee's reconfiguration


def test_windowed_tee_files(tmp_path):
    """plan.json ``torch_angles`` and the ``--candidates`` angles against FK of the chosen configurations."""
    import json

    from pipeline.app.job import run_plan
    from pipeline.resources import workpieces_dir
    from pipeline.robot.description import load_tool
    from pipeline.robot.model import load_robot

    spec = workpieces_dir() / "tee_window.yaml"  # the bundled tee with ±10° windows
    run_plan(spec, tmp_path / "tee.mcap", candidates=tmp_path / "tee.npz")
    doc = json.loads((tmp_path / "tee.plan.json").read_text())
    z = np.load(tmp_path / "tee.npz")
    assert doc["reconfigurations"] == 0  # the nominal tee needs 1 (tee.yaml)
    ch = z["chosen"][z["chosen"] >= 0]
    cell = load_spec(spec)
    robot, tool = load_robot(cell.robot), load_tool(cell.tool)
    T_fk = robot.fk_tcp_batch(z["q"][ch], tool)
    w, t, phi = z["work_angle"][ch], z["travel_angle"][ch], z["spin"][ch]
    R0 = rot_x(cell.process.work_angle) @ rot_y(cell.process.travel_angle)
    R_s = np.stack(
        [Rotation.from_euler("XYZ", [a, b, c]).as_matrix() for a, b, c in zip(w, t, phi, strict=True)]
    )
    T_nom = z["T_world_tcp"][z["waypoint"][ch]]  # the nominal frame per waypoint
    np.testing.assert_allclose(T_fk[:, :3, :3], T_nom[:, :3, :3] @ R0.T @ R_s, atol=1e-6)
    np.testing.assert_allclose(T_fk[:, :3, 3], T_nom[:, :3, 3], atol=1e-6)
    dev = np.hypot(w - cell.process.work_angle, t - cell.process.travel_angle)
    ta = doc["seams"][0]["torch_angles"]
    assert ta["deviated_waypoints"] == int(np.count_nonzero(dev > 1e-12)) > 0
    assert ta["max_deviation"] == pytest.approx(dev.max())
    assert ta["max_deviation"] <= math.hypot(10, 10) * D2R + 1e-9
    assert ta["max_sample_turn_rate"] <= cell.process.max_angle_rate * (1 + 1e-9)
    assert 0 < ta["max_turn_rate"] < ta["max_sample_turn_rate"]  # the tracks smooth the turns
    assert ta["samples"] == 25 and np.unique(z["orientation"]).size == 25
    # verify's turn-rate row (FK against the part's nominal frames): inside 60°/s, not inside 10°/s
    from pipeline.app.verify import RATE_ROW
    from pipeline.io.mcap_read import read_mcap

    loaded = read_mcap(tmp_path / "tee.mcap")
    ctx = load_context(cell)
    pr = cell.process

    def rate_row(max_rate):
        res = _verify_against_spec(loaded, ctx, max_rate)
        return next(c for c in res.checks if c.name == RATE_ROW)

    assert rate_row(pr.max_angle_rate).ok
    slow = rate_row(10 * D2R)
    assert not slow.ok and slow.worst * 10 == pytest.approx(math.degrees(ta["max_turn_rate"]), rel=0.15)


def test_windowed_order_plans_the_chosen_variants_with_the_windows(tmp_path, bundled_parts):
    """sphere_ring (two loops, 8 variants each): variants compared at nominal, chosen ones windowed."""
    import json

    from pipeline.app.job import run_plan
    from pipeline.resources import workpieces_dir

    text = (workpieces_dir() / "sphere_ring.yaml").read_text()
    text = text.replace("process:\n", "process:\n  work_angle_tolerance: 5\n  travel_angle_tolerance: 5\n", 1)
    spec = tmp_path / "sphere_ring_window.yaml"
    spec.write_text(text.replace("meshes/", f"{workpieces_dir()}/meshes/"))
    run_plan(spec, tmp_path / "ring.mcap")
    doc = json.loads((tmp_path / "ring.plan.json").read_text())
    nominal = json.loads(bundled_parts["sphere_ring"].mcap.with_suffix(".plan.json").read_text())
    assert [s["torch_angles"]["samples"] for s in doc["seams"]] == [9, 9]  # ±5° at 5°: 3 x 3
    assert doc["sequence"] == nominal["sequence"]  # the order chosen at the nominal angles
    for w, n in zip(doc["seams"], nominal["seams"], strict=True):
        assert w["reconfigurations"] <= n["reconfigurations"]


def test_windowed_paper_path_verifies(tmp_path):
    """The ball of paper_path: a turn whose inner configurations self-collide is banned, not welded."""
    from pipeline.app.job import run_plan
    from pipeline.io.mcap_read import read_mcap
    from pipeline.resources import workpieces_dir

    text = (workpieces_dir() / "paper_path.yaml").read_text()
    spec = tmp_path / "paper_window.yaml"
    spec.write_text(
        text.replace("process:\n", "process:\n  work_angle_tolerance: 10\n  travel_angle_tolerance: 10\n", 1)
    )
    run_plan(spec, tmp_path / "paper.mcap")
    loaded = read_mcap(tmp_path / "paper.mcap")
    assert loaded.summary["reconfigurations"] == 0  # paper_path.yaml: 2
    ctx = load_context(load_spec(spec))
    pr = ctx.cell.process
    res = _verify_against_spec(loaded, ctx, pr.max_angle_rate)
    assert res.ok, [c for c in res.checks if not c.ok]
