"""Candidate generation on the tee with the collision broadphase on and off (prints medians; no asserts).

Target (issue "torch-angle windows at interactive speed"): candidate generation (IK + limits +
manipulability + collision) <= 10 us per physical configuration, collision included.

Units: "per physical configuration" = per IK branch that reaches the collision check (in limits,
not singular; each classified once, before its 2 pi twins are expanded); "per branch" = per
closed-form branch of every waypoint (8 x N, bench_planner.py's unit, includes the no-IK ones).

Run: python benchmarks/bench_candidates.py
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from pipeline.app import planner
from pipeline.cell.load import load_spec
from pipeline.geometry.transforms import inv_T
from pipeline.resources import workpieces_dir
from pipeline.robot import broadphase as bpm
from pipeline.robot.collision import CollisionWorld
from pipeline.robot.ik import expand_shifts

REPEAT = 11


BEST: dict[int, float] = {}  # BEST[0]: best time of the last median_s call (less load-sensitive)


def median_s(fn, repeat=REPEAT) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    BEST[0] = min(times)
    return statistics.median(times)


def main() -> None:
    cell = load_spec(workpieces_dir() / "tee.yaml")
    ctx = planner.load_context(cell)
    robot, tool, w_on = ctx.robot, ctx.tool, ctx.world
    args = (robot, tool, w_on.shapes, w_on.margin)
    w_off = CollisionWorld(*args, self_margin=w_on.self_margin, broadphase=False)

    # construction: the mesh grids dominate (built once per mesh; cached by content)
    t_off = median_s(lambda: CollisionWorld(*args, self_margin=w_on.self_margin, broadphase=False), 5)

    def build_cold():  # the world and its mesh grids (built lazily, at the first query)
        bpm._GRID_CACHE.clear()
        CollisionWorld(*args, self_margin=w_on.self_margin).broadphase.grids  # noqa: B018

    t_cold = median_s(build_cold, 5)
    t_warm = median_s(lambda: CollisionWorld(*args, self_margin=w_on.self_margin).broadphase.grids, 5)
    print(
        f"CollisionWorld construction: {1e3 * t_off:.1f} ms without broadphase, {1e3 * t_cold:.1f} ms "
        f"with (mesh grids built), {1e3 * t_warm:.1f} ms with (grids cached by content)"
    )
    for k, (coarse, fine) in w_on.broadphase.grids.items():
        for nm, g in (("coarse", coarse), ("fine", fine)):
            n = int(np.prod(g.shape))
            print(
                f"  grid '{w_on.env_names[k]}' {nm}: h = {1e3 * g.h:.1f} mm, {g.shape} = {n / 1e6:.2f} M "
                f"nodes ({(g.lower.nbytes + g.upper.nbytes) / 2**20:.0f} MiB), reach {1e3 * g.reach:.0f} mm"
            )

    seam = ctx.seams[0]
    Ts = seam.T_world_tcp
    ctx_off = dataclasses.replace(ctx, world=w_off)
    cand_on, cand_off = planner._candidates_fn(ctx), planner._candidates_fn(ctx_off)
    c = cand_on(Ts)
    c_off = cand_off(Ts)
    assert np.array_equal(c.counts, c_off.counts) and np.array_equal(c.q, c_off.q)
    tot = c.reason_totals()
    branches = int(c.counts.sum())
    physical = branches - tot["no_ik"] - tot["limits"] - tot["singular"]

    # the classified physical configurations themselves (as compute_candidates builds them)
    q, ok = robot.ik_branches(inv_T(robot.T_world_base) @ Ts @ inv_T(tool.T_tool0_tcp))
    qv = q[ok]
    _, parent = expand_shifts(qv, robot.lower, robot.upper)
    Q = qv[np.unique(parent)]
    manip = robot.manipulability_batch(Q)
    Q = Q[manip >= cell.planner.eps_sing]
    assert len(Q) == physical
    decided = w_on.broadphase.classify(Q) != bpm.UNDECIDED

    print(
        f"tee: {Ts.shape[0]} waypoints, {branches} branches, {physical} physical configurations "
        f"classified, {c.q.shape[0]} candidates; broadphase decides {decided.mean():.1%} "
        f"({int(decided.sum())}/{physical})"
    )
    print(f"  (median of {REPEAT} runs; best in brackets: the machine may be shared)")
    for label, fn in (("on ", cand_on), ("off", cand_off)):
        s = median_s(lambda fn=fn: fn(Ts))
        print(
            f"  compute_candidates, broadphase {label}: {1e3 * s:.2f} ms = {1e6 * s / physical:.2f} us "
            f"[{1e6 * BEST[0] / physical:.2f}] per physical configuration ({1e6 * s / branches:.2f} us "
            "per branch)"
        )
    for label, w in (("on ", w_on), ("off", w_off)):
        s = median_s(lambda w=w: w.classify(Q))
        print(
            f"  classify alone, broadphase {label}: {1e6 * s / physical:.2f} us "
            f"[{1e6 * BEST[0] / physical:.2f}] per configuration"
        )
    s = median_s(lambda: w_on.broadphase.classify(Q))
    print(
        f"  broadphase bounds alone: {1e6 * s / physical:.2f} us [{1e6 * BEST[0] / physical:.2f}] "
        "per configuration"
    )

    rng = np.random.default_rng(0)
    U = rng.uniform(robot.lower, robot.upper, (5000, 6))
    dec = (w_on.broadphase.classify(U) != bpm.UNDECIDED).mean()
    on, off = median_s(lambda: w_on.classify(U), 5), median_s(lambda: w_off.classify(U), 5)
    print(
        f"uniform random configurations (5000): broadphase decides {dec:.1%}; classify "
        f"{1e6 * on / len(U):.2f} us on, {1e6 * off / len(U):.2f} us off per configuration"
    )


if __name__ == "__main__":
    main()
