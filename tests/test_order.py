"""Weld sequencing (issue 13): ``planner.order``, seam variants, the order DP and its local search.

Oracles: brute force over every permutation x variant (random instances and the real estimates of a
multi-seam part), the exact DP with its limit raised (the local search), and the curve itself (a
reversed seam's points are the forward points in reverse order).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pipeline.planning.order import OrderProblem, best_variants, solve_order, tour_cost

# ------------------------------------------------------------------------------ the pure solver


def random_problem(rng, n: int, geometric: bool, max_variants: int = 4) -> OrderProblem:
    """n seams with 1..max_variants variants; ``geometric``: air times are distances between end points."""
    group = np.repeat(np.arange(n), rng.integers(1, max_variants + 1, size=n))
    v = group.size
    if geometric:
        a, b, h = rng.uniform(0, 1, (v, 3)), rng.uniform(0, 1, (v, 3)), rng.uniform(0, 1, 3)
        air = np.linalg.norm(b[:, None] - a[None], axis=2)
        home_in, home_out = np.linalg.norm(a - h, axis=1), np.linalg.norm(b - h, axis=1)
    else:
        air, home_in, home_out = rng.uniform(0, 1, (v, v)), rng.uniform(0, 1, v), rng.uniform(0, 1, v)
    return OrderProblem(group, rng.uniform(0, 2, v), air, home_in, home_out)


def brute_force(p: OrderProblem, orders=None) -> float:
    best = math.inf
    for perm in orders or itertools.permutations(range(p.n_seams)):
        for vs in itertools.product(*[p.variants_of(s) for s in perm]):
            best = min(best, tour_cost(p, vs)[0])
    return best


@pytest.mark.parametrize("n", range(1, 8))
def test_exact_dp_equals_brute_force(n):
    rng = np.random.default_rng(100 + n)
    for geometric in (True, False):
        p = random_problem(rng, n, geometric, max_variants=2 if n == 7 else 4)  # n = 7: 5040 orders
        sol = solve_order(p)
        assert sol.method == "exact"
        assert sol.cost == pytest.approx(brute_force(p), rel=1e-12)
        assert sol.cost == pytest.approx(tour_cost(p, sol.variants)[0], rel=1e-12)
        assert sorted(sol.seams) == list(range(n))
        assert solve_order(p) == sol  # deterministic


def test_fixed_order_picks_the_best_variants():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = random_problem(rng, 5, False)
        order = list(rng.permutation(5))
        sol = best_variants(p, order)
        assert list(sol.seams) == order
        assert sol.cost == pytest.approx(brute_force(p, [order]), rel=1e-12)
        assert solve_order(p).cost <= sol.cost + 1e-12  # a free order is never worse


def test_air_is_the_part_off_the_seams():
    rng = np.random.default_rng(4)
    p = random_problem(rng, 4, True)
    sol = solve_order(p)
    assert sol.air == pytest.approx(sol.cost - p.weld[list(sol.variants)].sum(), rel=1e-12)


@pytest.mark.parametrize("n", [13, 14])
def test_local_search_beyond_the_exact_limit_is_near_the_exact_optimum(n):
    """Against the exact DP with its limit raised: measured worst gap 1.5 % (13-14 seams, 8 instances)."""
    rng = np.random.default_rng(7 + n)
    gaps = []
    for geometric in (True, False, True):
        p = random_problem(rng, n, geometric)
        exact = solve_order(p, exact_max=n)
        local = solve_order(p)
        assert local.method == "local" and exact.method == "exact"
        assert local.cost >= exact.cost - 1e-9
        assert local.cost <= best_variants(p, range(n)).cost + 1e-12  # never worse than the index order
        gaps.append(local.cost / exact.cost - 1)
    assert max(gaps) < 0.03, gaps
    assert np.mean(gaps) < 0.01, gaps


def test_bad_problems_are_refused():
    from pipeline.errors import PlanningError

    with pytest.raises(PlanningError, match="every seam"):
        OrderProblem(np.array([0, 2]), np.zeros(2), np.zeros((2, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(PlanningError, match="air"):
        OrderProblem(np.array([0, 1]), np.zeros(2), np.zeros((2, 3)), np.zeros(2), np.zeros(2))
    p = OrderProblem(np.array([0, 1]), np.zeros(2), np.zeros((2, 2)), np.zeros(2), np.zeros(2))
    with pytest.raises(PlanningError, match="once"):
        best_variants(p, [0, 0])


# ------------------------------------------------------------------------------ seam variants


def _seams(spec_name: str, **process):
    import yaml

    from pipeline.cell.load import load_spec
    from pipeline.cell.workpiece import build_workpiece
    from pipeline.resources import workpieces_dir
    from pipeline.seams.extract import extract_seams

    return _seams_of(load_spec, build_workpiece, extract_seams, workpieces_dir() / spec_name, yaml, process)


def _seams_of(load_spec, build_workpiece, extract_seams, path, yaml, process):
    import tempfile
    from pathlib import Path

    data = yaml.safe_load(path.read_text())
    data.setdefault("process", {}).update(process)
    for s in data["workpiece"].get("solids", []):
        if "mesh" in s:
            s["mesh"]["file"] = str(path.parent / s["mesh"]["file"])
    with tempfile.TemporaryDirectory() as d:
        spec = Path(d) / path.name
        spec.write_text(yaml.safe_dump(data))
        cell = load_spec(spec)
        return extract_seams(cell, build_workpiece(cell))


@pytest.mark.parametrize("part", ["tee.yaml", "rib_fillet.yaml"])  # a loop; two open seams
def test_a_reversed_seam_is_the_forward_seam_backwards(part):
    for sm in _seams(part, work_angle=0, travel_angle=0):
        assert np.array_equal(sm.reoriented(False).T_world_tcp, sm.T_world_tcp)
        r = sm.reoriented(True)
        assert r.name == sm.name and np.array_equal(r.s, sm.s)  # the same spacing
        np.testing.assert_allclose(r.points, sm.points[::-1], atol=1e-12)
        Tf, Tr = sm.T_world_tcp[::-1], r.T_world_tcp
        np.testing.assert_allclose(Tr[:, :3, 2], Tf[:, :3, 2], atol=1e-12)  # the torch axis: the same
        np.testing.assert_allclose(Tr[:, :3, 0], -Tf[:, :3, 0], atol=1e-12)  # travel: the other way
        np.testing.assert_allclose(r.reoriented(True).T_world_tcp, sm.T_world_tcp, atol=1e-12)


def test_a_travel_angle_pushes_both_ways():
    (fwd,) = _seams("tee.yaml", travel_angle=10, work_angle=0)
    rev = fwd.reoriented(True)
    for sm in (fwd, rev):  # push: z_tcp leans forward, along the travel direction (towards the next point)
        z, step = sm.T_world_tcp[:-1, :3, 2], np.diff(sm.points, axis=0)
        lean = np.einsum("ij,ij->i", z, step / np.linalg.norm(step, axis=1, keepdims=True))
        assert np.all(lean > 0.1), lean.min()  # push (sin 10 deg = 0.17 off a bisector); drag is < 0


def test_a_loop_started_a_quarter_on():
    (sm,) = _seams("tee.yaml")
    q = sm.reoriented(False, 0.25)
    np.testing.assert_allclose(q.T_world_tcp, sm.poses_at(sm.s + 0.25 * sm.length), atol=1e-12)
    back = sm.reoriented(True, 0.25)  # from the same point, the other way
    np.testing.assert_allclose(back.points, q.points[::-1], atol=1e-12)
    (open_seam, _) = _seams("rib_fillet.yaml")
    with pytest.raises(ValueError, match="open seam"):
        open_seam.reoriented(False, 0.5)


# ------------------------------------------------------------------------------ a real part


CUBE = """\
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  file: cube_plate.step
  pose: {xyz: [460, 0, 20], rpy: [0, 0, 0]}
seams:
  - {name: fillet, auto: {sources: [contact], corner_angle: 135}}
process: {travel_speed: 8, work_angle: 0, travel_angle: 10, spacing: 2}
planner:
  home: [0, -100, 60, -50, -90, 0]
obstacles:
  - {name: table, floor: {z: 0}}
"""
"""The library's cube on a plate, split at its corners: four straight 60 mm fillets (fillet#1..#4)."""


def cube_spec(tmp_path, order: str | None = None, name: str = "cube.yaml"):
    from conftest import REPO, write

    (tmp_path / "cube_plate.step").write_bytes((REPO / "workpieces" / "cad" / "cube_plate.step").read_bytes())
    text = CUBE if order is None else CUBE.replace("planner:\n", f"planner:\n  order: {order}\n")
    return write(tmp_path, text, name)


@pytest.fixture(scope="module")
def cube_jobs(tmp_path_factory):
    from pipeline.app.job import run_plan

    d = tmp_path_factory.mktemp("cube")
    return {
        mode: run_plan(cube_spec(d, mode, f"{mode}.yaml"), d / f"{mode}.mcap")
        for mode in ("given", "optimize", "[fillet#3, fillet#1, fillet#4, fillet#2]")
    }


def test_optimize_is_never_worse_than_any_order_of_the_real_estimates(cube_jobs):
    """Brute force over every order x variant, scored by cost.cycle_time_estimate (plan.json's estimate)."""
    from pipeline.app.planner import cycle_time_model, order_seams, plan_seam, seam_variants
    from pipeline.planning.cost import cycle_time_estimate

    job = cube_jobs["optimize"]
    ctx = job.context
    assert len(ctx.seams) == 4
    variants = [
        [plan_seam(ctx, sm.reoriented(r, f) if r else sm) for r, f in seam_variants(ctx, sm)]
        for sm in ctx.seams
    ]
    assert [len(v) for v in variants] == [2, 2, 2, 2]  # open seams: forward and reversed
    model = cycle_time_model(ctx, variants[0][0].states)

    def estimate(plans):
        ends = [sp.states.candidates.q[sp.chosen[sp.chosen >= 0][[0, -1]]] for sp in plans]
        return cycle_time_estimate(
            model, ctx.home, [(sp.best.time, e[0], e[1]) for sp, e in zip(plans, ends, strict=True)]
        )

    every = {
        (perm, ks): estimate([variants[i][k] for i, k in zip(perm, ks, strict=True)])
        for perm in itertools.permutations(range(4))
        for ks in itertools.product(range(2), repeat=4)
    }
    best = min(every.values())
    s = job.summary
    assert s["estimated_cycle_time"] == pytest.approx(best, rel=1e-9)
    assert job.order.estimate == pytest.approx(best, rel=1e-9)
    given = every[((0, 1, 2, 3), (0, 0, 0, 0))]
    assert s["estimated_cycle_time_given"] == pytest.approx(given, rel=1e-9)
    assert s["air_time"] == pytest.approx(s["air_time_given"] - (given - best), rel=1e-9)
    listed = cube_jobs["[fillet#3, fillet#1, fillet#4, fillet#2]"].summary
    assert listed["estimated_cycle_time"] == pytest.approx(
        min(v for (perm, _ks), v in every.items() if perm == (2, 0, 3, 1)), rel=1e-9
    )
    assert best <= listed["estimated_cycle_time"] <= given + 1e-9  # in this instance the list helps too
    assert order_seams(ctx).sequence() == s["sequence"]  # deterministic


def test_the_real_plans_follow_the_estimate(cube_jobs):
    """Measured: the cube's cycle 41.68 s in the given order, 39.72 s optimised (estimated 41.26 / 39.71)."""
    g, o = cube_jobs["given"].summary, cube_jobs["optimize"].summary
    assert g["sequence"] == [
        {"seam": f"fillet#{k}", "direction": "forward", "start": 0.0} for k in (1, 2, 3, 4)
    ]
    assert g["order"] == "given" and g["order_method"] == "given"
    assert g["air_time"] == g["air_time_given"]
    assert g["estimated_cycle_time"] == pytest.approx(g["estimated_cycle_time_given"], rel=1e-12)
    assert o["order"] == "optimize" and o["order_method"] == "exact"
    assert o["estimated_cycle_time"] < g["estimated_cycle_time"] - 1.0
    assert o["cycle_time"] < g["cycle_time"] - 1.0  # the timed trajectory gains as estimated
    assert o["air_time_trajectory"] < g["air_time_trajectory"]
    assert "order" in o["timings"]
    # what the plan tracks is what the sequence says, in that order
    tracked = [seg["seam"] for seg in o["segments"] if seg["kind"] == "track"]
    assert [k for k, _ in itertools.groupby(tracked)] == [e["seam"] for e in o["sequence"]]
    for e, sd in zip(o["sequence"], o["seams"], strict=True):
        assert e["seam"] == sd["name"]
        assert e["start"] == (sd["length"] if e["direction"] == "reverse" else 0.0)
    for mode in ("given", "optimize"):
        assert cube_jobs[mode].summary["welded_length"] == pytest.approx(0.24, abs=1e-9)


def test_an_optimised_plan_verifies_from_its_record_and_from_its_spec(cube_jobs, capsys):
    from conftest import run_main

    job = cube_jobs["optimize"]
    assert any(e["direction"] == "reverse" for e in job.summary["sequence"])
    for args in ([job.mcap], [job.mcap, "--spec", job.cell.source]):
        code, out, err = run_main(["verify", *args], capsys)
        assert code == 0, out + err


def test_plan_prints_the_weld_order(tmp_path, capsys):
    from conftest import run_main

    code, out, err = run_main(["plan", cube_spec(tmp_path), "-o", tmp_path / "c.mcap"], capsys)
    assert code == 0, err
    line = " ".join(out.split())  # rich wraps long lines
    assert "weld order (optimize): fillet#1 reversed, fillet#2, fillet#3, fillet#4; air 9.38 s" in line
    assert "(spec order 10.92 s)" in line


def test_one_seam_plans_only_its_own_variant(tmp_path):
    from conftest import MINIMAL, write

    from pipeline.app.job import run_plan

    job = run_plan(write(tmp_path, MINIMAL), tmp_path / "t.mcap")  # planner.order defaults to optimize
    assert job.order.plans == 1
    assert job.summary["order"] == "optimize" and job.summary["order_method"] == "given"
    assert job.summary["sequence"] == [{"seam": "saddle", "direction": "forward", "start": 0.0}]


def test_loops_choose_a_start_and_a_direction():
    """sphere_ring: two loops, 8 variants each; the starts are the documented quarter points."""
    from pipeline.app.planner import LOOP_STARTS, load_context, order_seams
    from pipeline.cell.load import load_spec
    from pipeline.resources import workpieces_dir

    ctx = load_context(load_spec(workpieces_dir() / "sphere_ring.yaml"))
    order = order_seams(ctx)
    assert order.plans == 16 and order.method == "exact"
    assert order.estimate <= order.estimate_given + 1e-9
    for w in order.welds:
        length = w.plan.seam.length
        assert any(w.start == pytest.approx(f * length, abs=1e-12) for f in LOOP_STARTS)
        np.testing.assert_allclose(w.plan.seam.points[0], w.plan.seam.points[-1], atol=1e-12)  # a loop
        assert w.plan.solution.reconfigurations == 0 and not w.plan.states.unreachable


# ------------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    ("order", "needles"),
    [
        ("[fillet#1, fillet#2, fillet#3]", ["planner.order", "fillet#4 missing", "fillet#1, fillet#2"]),
        ("[fillet#1, fillet#2, fillet#3, fillet#4, fillet#5]", ["unknown seam 'fillet#5'", "of fillet#1"]),
        ("[fillet, fillet#2]", ["planner.order", "'fillet#2' names fillet#2 again", "every seam once"]),
        ("[fillet#1, fillet#1]", ["planner.order[1]", "listed twice"]),
        ("[filet]", ["planner.order[0]", "unknown seam 'filet'; did you mean 'fillet'?"]),
        ("fastest", ["planner.order", "optimize or given or a list of seam names", "'fastest'"]),
        ("{a: 1}", ["planner.order", "a list of seam names"]),
        ("[1, 2]", ["planner.order", "a list of seam names"]),
    ],
)
def test_bad_orders_are_one_line_and_leave_nothing(tmp_path, capsys, order, needles):
    from conftest import assert_one_line_error, run_main

    spec = cube_spec(tmp_path, order)
    out = tmp_path / "out"
    out.mkdir()
    res = run_main(["plan", spec, "-o", out / "x.mcap", "--quiet"], capsys)
    assert_one_line_error(res, 2, str(spec), *needles)
    assert list(out.iterdir()) == []


# ------------------------------------------------------------------------------ failed moves


def test_a_failed_move_is_banned_and_the_sequence_chosen_again(cube_jobs, monkeypatch):
    from pipeline.app import planner
    from pipeline.errors import PlanningError

    job = cube_jobs["optimize"]
    ctx, order = job.context, job.order
    first = order.welds[0].key, order.welds[1].key
    real = planner.build_plan
    calls = []

    def failing(ctx_, seam_plans, progress=None):
        calls.append([sp.seam.name for sp in seam_plans])
        if len(calls) == 1:  # the chosen sequence's first transfer "fails"
            raise planner.TransferFailed(PlanningError("transfer failed (test)"), 0, 1)
        return real(ctx_, seam_plans, progress)

    monkeypatch.setattr(planner, "build_plan", failing)
    new, plan = planner.plan_in_order(ctx, order)
    assert len(calls) == 2 and plan is not None
    assert new.banned == frozenset({first}) and new.fallback is None
    keys = [w.key for w in new.welds]
    assert all((a, b) != first for a, b in zip(keys, keys[1:], strict=False))
    assert new.estimate >= order.estimate - 1e-9  # the best sequence without that move


def test_when_every_sequence_fails_the_spec_order_is_planned(cube_jobs, monkeypatch):
    from pipeline.app import planner
    from pipeline.errors import PlanningError

    job = cube_jobs["optimize"]
    real = planner.build_plan

    def failing(ctx_, seam_plans, progress=None):
        if [sp.seam.name for sp in seam_plans] != [sm.name for sm in ctx_.seams] or any(
            sp is not row[0] for sp, row in zip(seam_plans, job.order.table, strict=True)
        ):
            raise planner.TransferFailed(PlanningError("no path (test)"), None, 0)
        return real(ctx_, seam_plans, progress)

    monkeypatch.setattr(planner, "build_plan", failing)
    new, _plan = planner.plan_in_order(job.context, job.order)
    assert new.method == "given" and new.fallback == "no path (test)"
    assert all(w.plan is row[0] for w, row in zip(new.welds, job.order.table, strict=True))
    assert new.estimate == job.order.estimate_given


def test_the_bracket_welds_more_in_less_time(tmp_path, capsys):
    """CAD library bracket, default cell, split at its corners: 12 seams. Measured: 94.73 s -> 90.47 s.

    Some reversed variants cannot be landed on (the lift check up front), so they are never chosen.
    """
    from conftest import REPO, run_main, write

    from pipeline.app.job import run_plan

    spec = (
        "units: {length: mm, angle: deg}\nrobot: ur5\ntool: torch22\n"
        f"workpiece:\n  file: {REPO / 'workpieces' / 'cad' / 'bracket.step'}\n"
        "  pose: {xyz: [350, 0, 0], rpy: [0, 0, 0]}\n"
        "seams:\n  - {name: joint, auto: {corner_angle: 100}}\n"
        "process: {travel_speed: 8, work_angle: 0, travel_angle: 10, spacing: 1}\n"
        "obstacles:\n  - {name: table, floor: {z: 0}}\n"
    )
    jobs = {
        m: run_plan(write(tmp_path, spec + f"planner: {{order: {m}}}\n", f"{m}.yaml"), tmp_path / f"{m}.mcap")
        for m in ("given", "optimize")
    }
    g, o = jobs["given"].summary, jobs["optimize"].summary
    assert len(o["sequence"]) == 12 and o["order_method"] == "exact" and o["order_fallback"] is None
    assert o["welded_length"] >= g["welded_length"] - 1e-9
    assert o["estimated_cycle_time"] < g["estimated_cycle_time"]
    assert o["cycle_time"] < g["cycle_time"]
    code, out, err = run_main(["verify", jobs["optimize"].mcap], capsys)
    assert code == 0, out + err
