"""Benchmarks for pipeline/planning/order.py (prints medians and gaps; no asserts).

Instances: seams whose variants have random start and end points in a unit cube, air time = distance
(home a random point), weld times uniform in [0, 2]. Exact DP for 8-14 seams; the local search beyond
``ORDER_EXACT_MAX`` against the exact DP (its limit raised) and alone on 20 and 40 seams.

Run from the repository root: python benchmarks/bench_order.py
"""

import statistics
import time

import numpy as np

from pipeline.planning.order import OrderProblem, solve_order


def instance(rng, n, variants):
    group = np.repeat(np.arange(n), variants)
    v = group.size
    a, b, h = rng.uniform(0, 1, (v, 3)), rng.uniform(0, 1, (v, 3)), rng.uniform(0, 1, 3)
    air = np.linalg.norm(b[:, None] - a[None], axis=2)
    return OrderProblem(
        group, rng.uniform(0, 2, v), air, np.linalg.norm(a - h, axis=1), np.linalg.norm(b - h, axis=1)
    )


def timed(fn, repeat=3):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def main():
    rng = np.random.default_rng(0)
    print("exact DP (median of 3)")
    for n, k in ((8, 8), (10, 2), (10, 8), (12, 2), (12, 8), (14, 2)):
        p = instance(rng, n, k)
        t, _ = timed(lambda p=p, n=n: solve_order(p, exact_max=n))
        print(f"  {n} seams x {k} variants: {t * 1e3:.0f} ms")
    print("local search vs exact (13 seams x 2 variants, 5 instances)")
    gaps, ts = [], []
    for _ in range(5):
        p = instance(rng, 13, 2)
        exact = solve_order(p, exact_max=13)
        t, local = timed(lambda p=p: solve_order(p), repeat=1)
        gaps.append(local.cost / exact.cost - 1)
        ts.append(t)
    print(
        f"  gap worst {max(gaps) * 100:.2f} %, mean {np.mean(gaps) * 100:.2f} %; {np.median(ts):.2f} s each"
    )
    for n in (20, 40):
        p = instance(rng, n, 2)
        t, _ = timed(lambda p=p: solve_order(p), repeat=1)
        print(f"  local search alone, {n} seams x 2 variants: {t:.1f} s")


if __name__ == "__main__":
    main()
