"""Benchmark pipeline.robot.ik: 10,000 UR5 poses, all 8 branches + 2 pi shifts inside the UR5 limits.

Run: ``python benchmarks/bench_ik.py [--poses N] [--repeats R]`` from the repository root.
Single core: BLAS/OpenMP threads are pinned to 1 before numpy is imported (pipeline.robot.ik uses no BLAS
anyway). Poses are FK of joint values drawn uniformly inside the limits (seeded). Each timing is the
median (and min) over R timed runs after one warm-up run; every run allocates its outputs afresh,
as a caller would. For context it also times the bare memory floor: allocating and filling an
(M, 6) float64 array, which expand_shifts cannot beat.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from pipeline.robot.ik import UrDH, expand_shifts, fk_dh, ik_branches, solve_ik  # noqa: E402

UR5 = UrDH(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823)
UPPER = np.array([2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi])
LOWER = -UPPER


def timeit(fn, repeats: int) -> tuple[float, float]:
    fn()  # warm-up
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e3, float(np.min(ts)) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=11)
    args = ap.parse_args()
    if args.repeats < 7:
        ap.error("--repeats must be >= 7")

    rng = np.random.default_rng(0)
    Ts = fk_dh(UR5, rng.uniform(LOWER, UPPER, size=(args.poses, 6)))
    q, valid = ik_branches(UR5, Ts)
    q_phys = q[valid]
    sol = solve_ik(UR5, Ts, LOWER, UPPER)
    M = sol.q.shape[0]

    res = {
        "ik_branches": timeit(lambda: ik_branches(UR5, Ts), args.repeats),
        "expand_shifts": timeit(lambda: expand_shifts(q_phys, LOWER, UPPER), args.repeats),
        "solve_ik": timeit(lambda: solve_ik(UR5, Ts, LOWER, UPPER), args.repeats),
        "memory floor (alloc+fill (M,6))": timeit(lambda: np.full((M, 6), 1.0), args.repeats),
    }
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"pipeline.robot.ik benchmark: UR5, {args.poses} poses, {args.repeats} runs, load avg {load:.2f}")
    print(f"  physical solutions P = {q_phys.shape[0]} ({q_phys.shape[0] / args.poses:.2f}/pose)")
    print(f"  configurations incl. 2pi shifts M = {M} ({M / args.poses:.1f}/pose, {M * 48 / 1e6:.0f} MB)")
    for name, (med, best) in res.items():
        print(
            f"  {name:34s} median {med:8.2f} ms   min {best:8.2f} ms   {med * 1e3 / args.poses:7.2f} us/pose"
        )
    target = 50.0
    med = res["solve_ik"][0]
    print(
        f"  target solve_ik <= {target:.0f} ms: {'met' if med <= target else 'NOT met'} (median {med:.1f} ms)"
    )


if __name__ == "__main__":
    main()
