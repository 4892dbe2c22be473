"""Benchmark pipeline.robot.ik: 10,000 UR5 poses, all 8 branches + 2 pi shifts inside the UR5 limits.

Run: ``python benchmarks/bench_ik.py [--poses N] [--repeats R]`` from the repository root.
Single core: BLAS/OpenMP threads are pinned to 1 before numpy is imported (pipeline.robot.ik uses no BLAS
anyway). Poses are FK of joint values drawn uniformly inside the limits (seeded). Each timing is the
median (and min) over R timed runs after one warm-up run; every run allocates its outputs afresh,
as a caller would. For context it also times the bare memory floor: allocating and filling an
(M, 6) float64 array, which expand_shifts cannot beat. Target: solve_ik (all 8 branches + 2 pi
shifts) <= 50 ms per 10k poses. Next to each median it prints the median measured the same way
before the ikperf speed-up (commit 2255125, same machine, load avg 0.5), for a before/after
comparison; on a loaded machine compare medians of the same run conditions only.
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
TARGET_MS = 50.0
#: Medians (ms, 10k poses, 11 runs) before the ikperf speed-up, commit 2255125.
BEFORE_MS = {
    "ik_branches": 5.28,
    "expand_shifts": 45.73,
    "solve_ik": 62.57,
    "memory floor (alloc+fill (M,6))": 19.14,
}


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
        before = BEFORE_MS.get(name) if args.poses == 10_000 else None
        was = f"   (before: {before:6.2f} ms)" if before is not None else ""
        per_pose = med * 1e3 / args.poses
        print(f"  {name:34s} median {med:8.2f} ms   min {best:8.2f} ms   {per_pose:7.2f} us/pose{was}")
    per10k = res["solve_ik"][0] * 1e4 / args.poses
    verdict = "met" if per10k <= TARGET_MS else "NOT met"
    print(
        f"  target <= {TARGET_MS:.0f} ms / 10k poses (solve_ik: all branches + shifts): {verdict} "
        f"(median {per10k:.1f} ms / 10k)"
    )


if __name__ == "__main__":
    main()
