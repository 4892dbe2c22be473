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
