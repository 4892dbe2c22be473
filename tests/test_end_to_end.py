"""Every bundled workpiece: plan, then verify independently; plan.json agrees with the exported states.

Also: determinism, the default `seamplan plan` from an empty folder, and interrupted runs leave nothing.
"""

import json
import signal

import numpy as np
import pytest
from conftest import TEE, seamplan, start_held

from pipeline.app.job import run_plan
from pipeline.app.planner import load_context
from pipeline.app.recorded import TorchWindow
from pipeline.app.verify import verify_trajectory
from pipeline.cell.load import load_spec
from pipeline.io.mcap_read import read_mcap
from pipeline.planning.tntp import solve_tntp
from pipeline.resources import list_workpieces, workpieces_dir

WORKPIECES = list_workpieces()


def test_there_are_bundled_workpieces():
    assert {"tee", "lateral", "offset_tee", "sphere_ring", "rib_fillet", "paper_path"} <= set(WORKPIECES)


@pytest.fixture(scope="module", params=WORKPIECES)
def planned(request, tmp_path_factory):
    if request.param == "tee":  # planned once per session, with the same --candidates dump
        job = request.getfixturevalue("tee_job")
        return "tee", job, job.mcap, job.mcap.with_suffix(".npz")
    out = tmp_path_factory.mktemp(request.param) / f"{request.param}.mcap"
    npz = out.with_suffix(".npz")
    result = run_plan(workpieces_dir() / f"{request.param}.yaml", out, candidates=npz)
    return request.param, result, out, npz


def test_plan_then_verify_has_zero_violations(planned):
    name, result, out, _ = planned
    loaded = read_mcap(out)
    ctx = load_context(load_spec(workpieces_dir() / f"{name}.yaml"))
    pr = ctx.cell.process
    # against the seam extractor's own curves (not the file's record): an independent reference,
    # each seam oriented as the plan's weld sequence says it was welded (planner.order)
    welded = {e["seam"]: e for e in loaded.summary["sequence"]}
    seams = [
        s.reoriented(
            welded[s.name]["direction"] == "reverse", welded[s.name]["start"] / s.length if s.closed else 0
        )
        if s.kind != "waypoints"
        else s
        for s in ctx.seams
    ]
    res = verify_trajectory(
        loaded.trajectory,
        ctx.robot,
        ctx.tool,
        ctx.world,
        {s.name: s.poses_at for s in seams},
        free_spin=ctx.cell.planner.tool_spin is not None,
        pos_tol=pr.path_tolerance,
        ang_tol=pr.angle_tolerance,
        window=TorchWindow(  # from the spec: the torch's angles inside its windows (tee_window.yaml)
            pr.work_angle, pr.travel_angle, pr.work_angle_tolerance, pr.travel_angle_tolerance, None
        ),
    )
    bad = [c for c in res.checks if not c.ok]
    assert res.ok, f"{name}: {bad}"
    assert any(c.name.startswith("TCP position") for c in res.checks)


def test_plan_json_matches_solve_tntp_on_exported_states(planned):
    name, result, out, npz = planned
    summary = json.loads(out.with_name(out.stem + ".plan.json").read_text())
    d = np.load(npz)
    total = 0
    for k, seam in enumerate(d["seam_names"]):
        wp_idx = np.flatnonzero(d["seam"] == k)  # global waypoint indices of this seam
        sel = np.isin(d["waypoint"], wp_idx)
        sets = [[] for _ in wp_idx]
        for w, st in zip(d["waypoint"][sel] - wp_idx[0], d["state"][sel], strict=True):
            sets[w].append(int(st))
        sol = solve_tntp(sets)
        per_seam = next(s for s in summary["seams"] if s["name"] == seam)
        assert per_seam["reconfigurations"] == sol.reconfigurations
        assert per_seam["num_optimal"] == str(sol.num_optimal)
        # the chosen candidates realise that minimum: count state changes + gaps along the choice
        ch = d["chosen"][wp_idx]
        reach = ch >= 0
        st = d["state"][ch[reach]]
        idx = np.flatnonzero(reach)
        switches = int(np.sum((st[1:] != st[:-1]) & (np.diff(idx) == 1)))
        gaps = int(np.sum(np.diff(idx) > 1))
        assert switches + gaps == sol.reconfigurations
        total += sol.reconfigurations
    assert summary["reconfigurations"] == total
    # rejection counts: every waypoint's 8 physical branches (x spins) land in exactly one bucket
    rows = d["counts"].sum(axis=1)
    assert np.all(rows == rows[0]) and rows[0] % 8 == 0
    assert summary["waypoints"] == len(d["chosen"])
    # exported shapes
    n, m = len(d["chosen"]), len(d["waypoint"])
    assert d["T_world_tcp"].shape == (n, 4, 4) and d["q"].shape == (m, 6) and d["state"].shape == (m,)
    assert d["T_tool0_tcp"].shape == (4, 4) and d["T_world_base"].shape == (4, 4)


def test_tracks_weld_at_travel_speed_and_segments_are_ordered(planned):
    name, result, out, _ = planned
    s = result.summary
    t_prev = 0.0
    for seg in s["segments"]:
        assert seg["t0"] == pytest.approx(t_prev) and seg["t1"] >= seg["t0"]
        t_prev = seg["t1"]
        assert seg["kind"] in ("track", "bridge")
        if seg["kind"] == "track":
            assert {"s0", "s1", "i0", "i1", "seam"} <= set(seg)
    assert s["cycle_time"] == pytest.approx(t_prev)
    assert s["welded_length"] + s["unreachable_length"] <= s["seam_length"] + 1e-9


def test_same_spec_and_seed_give_identical_trajectory(tee_job, tmp_path):
    a = tee_job  # planned earlier in this session
    b = run_plan(TEE, tmp_path / "b.mcap")
    ta, tb = read_mcap(a.mcap).trajectory, read_mcap(tmp_path / "b.mcap").trajectory
    for k in ("t", "q", "qd", "qdd"):
        assert np.array_equal(getattr(ta, k), getattr(tb, k))
    assert a.summary["num_optimal"] == b.summary["num_optimal"]


def test_default_plan_from_an_empty_folder(tmp_path):
    out = seamplan("plan", "--quiet", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "outputs" / "tee.mcap").is_file()
    summary = json.loads((tmp_path / "outputs" / "tee.plan.json").read_text())
    assert {
        "reconfigurations",
        "gaps",
        "num_optimal",
        "waypoints",
        "unreachable",
        "segments",
        "cycle_time",
        "baselines",
        "timings",
    } <= set(summary)
    assert isinstance(summary["num_optimal"], str) and int(summary["num_optimal"]) >= 1
    v = seamplan("verify", "outputs/tee.mcap", cwd=tmp_path)
    assert v.returncode == 0, v.stdout + v.stderr


@pytest.mark.parametrize(
    ("sig", "stage"),
    [
        (signal.SIGINT, "plan:tee:plan seam saddle"),  # mid-planning
        (signal.SIGINT, "plan:tee:bridges"),
        (signal.SIGKILL, "write:tee.mcap"),  # the MCAP complete in its temp file, not yet in place
        (signal.SIGINT, "write:tee.mcap"),
    ],
)
def test_interrupted_plan_leaves_no_output_and_no_temp_file(tmp_path, sig, stage):
    """Interrupt the plan at a known stage (the process holds there until signalled: no timing guess)."""
    out = tmp_path / "o" / "tee.mcap"
    out.parent.mkdir()
    proc = start_held(["plan", TEE, "-o", out, "--quiet"], stage, cwd=tmp_path)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == (130 if sig == signal.SIGINT else -signal.SIGKILL), err
    assert list(out.parent.iterdir()) == []
    if sig == signal.SIGINT:
        assert b"Traceback" not in err and err.strip().splitlines()[-1] == b"seamplan: interrupted"


def test_verify_catches_a_tampered_trajectory(tee_job, tmp_path):
    """Shift one joint by 50 mrad mid-track (positions only, qd left as planned): verify must exit 5."""
    from dataclasses import replace

    from pipeline.io.mcap_write import write_mcap

    out = tee_job.mcap  # only read; the tampered copy goes to tmp_path
    loaded = read_mcap(out)
    tr = loaded.trajectory
    track = next(seg for seg in tr.segments if seg.kind == "track")
    q = tr.q.copy()
    k = (track.k0 + track.k1) // 2
    q[k:, 1] += 0.05  # a step: TCP off the seam and a huge finite-difference velocity at k
    bad = tmp_path / "bad.mcap"
    write_mcap(bad, replace(tr, q=q), urdf=loaded.urdf, metadata=loaded.metadata, summary=loaded.summary)
    v = seamplan("verify", bad, "--json")
    assert v.returncode == 5, v.stdout + v.stderr
    checks = {c["name"]: c for c in json.loads(v.stdout)["checks"]}
    assert not checks["TCP position off the seam"]["ok"]
    assert not checks["velocity by finite differences"]["ok"]
    assert checks["joint velocity"]["ok"]  # the file's own qd column was left as planned
    good = seamplan("verify", out)
    assert good.returncode == 0


def test_verify_flags_collisions_with_an_intruding_obstacle(tee_job):
    from pipeline.geometry.shapes import Shape
    from pipeline.geometry.transforms import make_T
    from pipeline.robot.collision import CollisionWorld

    tr = read_mcap(tee_job.mcap).trajectory
    ctx = tee_job.context
    k = int(np.flatnonzero(tr.on_seam)[len(np.flatnonzero(tr.on_seam)) // 2])
    p_wrist = ctx.robot.fk(tr.q[k], "wrist_3_link")[:3, 3]  # put a ball on the wrist mid-weld
    ball = Shape("intruder", "sphere", make_T(p=p_wrist), radius=0.03)
    world = CollisionWorld(ctx.robot, ctx.tool, (*ctx.workpiece.shapes, *ctx.cell.obstacles, ball))
    res = verify_trajectory(tr, ctx.robot, ctx.tool, world, pos_tol=5e-4, ang_tol=0.01)
    coll = next(c for c in res.checks if c.name.startswith("collision"))
    assert not res.ok and coll.violations > 0


def test_tool_spin_plans_and_verifies(tmp_path):
    """A free torch spin about z_tcp multiplies the candidates; bridges and verify must use the spun poses."""
    text = (workpieces_dir() / "lateral.yaml").read_text()
    assert "\nplanner:\n" in text
    spec = tmp_path / "lateral_spin.yaml"
    spec.write_text(text.replace("\nplanner:\n", "\nplanner:\n  tool_spin: {min: -90, max: 90, step: 90}\n"))
    plain = run_plan(workpieces_dir() / "lateral.yaml", tmp_path / "plain.mcap")
    spun = run_plan(spec, tmp_path / "spin.mcap")
    assert spun.seam_plans[0].states.candidates.spins == pytest.approx((-np.pi / 2, 0.0, np.pi / 2))
    # more freedom can only remove reconfigurations (the spin-0 candidates are still there)
    assert spun.summary["reconfigurations"] <= plain.summary["reconfigurations"]
    v = seamplan("verify", tmp_path / "spin.mcap")
    assert v.returncode == 0, v.stdout + v.stderr
