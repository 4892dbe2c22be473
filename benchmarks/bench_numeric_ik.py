"""Numeric IK (pipeline.robot.numeric) against the UR closed form and placo's per-pose solver.

Run: ``python benchmarks/bench_numeric_ik.py``. Prints medians over REPEATS runs:

* UR5, a 200-pose seam-like path (smooth joint path -> FK): microseconds per pose for NumericIk
  (multi-start + tracking, and multi-start only) and for ``ik_branches``, and the coverage of the
  closed form's distinct solutions;
* microseconds per (pose x seed) of the vectorised multi-start, against placo (``KinematicsSolver``
  with one frame task, ``solve(True)`` iterated from one seed until converged): microseconds per
  converged solve and its success rate.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from pipeline.robot import numeric  # noqa: E402
from pipeline.robot.chain import chain_fk, dh_joint_origins, pose_error  # noqa: E402
from pipeline.robot.ik import UrDH, ik_branches, wrap_to_pi  # noqa: E402
from pipeline.robot.numeric import NumericIk  # noqa: E402

REPEATS = 5
N_POSES = 200
UR5 = UrDH(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823)
UPPER = np.array([2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi])


def seam_path(n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)[:, None]
    base = np.array([0.3, -1.2, 1.5, -1.5, 1.4, 0.2])
    f = np.array([1.0, 0.7, 1.3, 0.5, 0.9, 1.1])
    return base + 0.8 * np.sin(2 * np.pi * f * s + np.arange(6))


def median_time(fn, repeats: int = REPEATS, inner: int = 1) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return float(np.median(times))


def coverage(q, valid, q_ref, valid_ref) -> float:
    total = hit = 0
    for i in range(len(q)):
        got = q[i][valid[i]]
        seen: list[np.ndarray] = []
        for r in q_ref[i][valid_ref[i]]:
            if any(np.abs(wrap_to_pi(r - s)).max() < 1e-6 for s in seen):
                continue
            seen.append(r)
            total += 1
            hit += bool(len(got)) and np.abs(wrap_to_pi(got - r)).max(axis=1).min() < 1e-6
    return hit / total


def bench_placo(n_solves: int = 50, max_iter: int = 200) -> None:
    try:
        import placo
    except ImportError:
        print("placo: not installed")
        return
    from pipeline.robot.model import load_robot

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(load_robot("ur5").urdf)
        path = f.name
    try:
        robot = placo.RobotWrapper(path, placo.Flags.ignore_collisions)
    finally:
        os.unlink(path)
    names = list(robot.joint_names())
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(False)
    task = solver.add_frame_task("tool0", np.eye(4))
    task.configure("tool0", "soft", 1.0, 1.0)
    rng = np.random.default_rng(0)
    targets, seeds = [], rng.uniform(-np.pi, np.pi, (n_solves, 6))
    for q in rng.uniform(-np.pi, np.pi, (n_solves, 6)):
        for n, v in zip(names, q, strict=True):
            robot.set_joint(n, v)
        robot.update_kinematics()
        targets.append(np.array(robot.get_T_world_frame("tool0")))

    def run() -> tuple[int, int]:
        converged = iters = 0
        for T, q0 in zip(targets, seeds, strict=True):
            for n, v in zip(names, q0, strict=True):
                robot.set_joint(n, v)
            robot.update_kinematics()
            task.T_world_frame = T
            for _ in range(max_iter):
                solver.solve(True)
                robot.update_kinematics()
                iters += 1
                dp, ang = pose_error(np.array(robot.get_T_world_frame("tool0"))[None], T[None])
                if dp[0] <= 1e-9 and ang[0] <= 1e-9:
                    converged += 1
                    break
        return converged, iters

    res = []
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res.append(run())
        times.append(time.perf_counter() - t0)
    t = float(np.median(times))
    converged, iters = res[0]
    per = t / max(converged, 1) * 1e6
    print(
        f"placo: {converged}/{n_solves} single-seed solves converged to 1e-9 "
        f"within {max_iter} solve(True) calls "
        f"({iters / n_solves:.1f} calls per solve, {t / iters * 1e6:.1f} us per call); "
        f"{per:.0f} us per converged solve"
    )


def main() -> None:
    origins = dh_joint_origins(UR5)
    Q = seam_path(N_POSES)
    Ts = chain_fk(origins, Q)
    tracked = NumericIk(origins, -UPPER, UPPER)
    untracked = NumericIk(origins, -UPPER, UPPER, track_passes=0)
    t_num = median_time(lambda: tracked.solve(Ts))
    t_ms = median_time(lambda: untracked.solve(Ts))
    t_cf = median_time(lambda: ik_branches(UR5, Ts), inner=20)
    q_ref, v_ref = ik_branches(UR5, Ts)
    cov_t = coverage(*tracked.solve(Ts), q_ref, v_ref)
    cov_m = coverage(*untracked.solve(Ts), q_ref, v_ref)
    n_seeds = tracked.n_seeds
    # one LM batch of every pose x seed (the multi-start core, without dedupe and tracking)
    Q0 = np.random.default_rng(0).uniform(-np.pi, np.pi, (N_POSES * n_seeds, 6))
    T_rows = np.repeat(Ts, n_seeds, axis=0)
    t_lm = median_time(lambda: numeric._lm(origins, Q0, T_rows, numeric.MAX_ITER))
    ok = numeric._lm(origins, Q0, T_rows, numeric.MAX_ITER)[1]
    print(f"UR5 seam path, {N_POSES} poses, {n_seeds} seeds per pose, median of {REPEATS}:")
    print(f"  NumericIk multi-start + tracking: {t_num / N_POSES * 1e6:8.1f} us/pose, coverage {cov_t:.2%}")
    print(f"  NumericIk multi-start only:       {t_ms / N_POSES * 1e6:8.1f} us/pose, coverage {cov_m:.2%}")
    print(f"  ik_branches (closed form):        {t_cf / N_POSES * 1e6:8.1f} us/pose (exact)")
    rows = N_POSES * n_seeds
    print(
        f"  vectorised LM batch ({rows} pose x seed rows): {t_lm / rows * 1e6:.2f} us per (pose x seed), "
        f"{ok.mean():.0%} converge, {t_lm / max(ok.sum(), 1) * 1e6:.2f} us per converged solve"
    )
    bench_placo()


if __name__ == "__main__":
    main()
