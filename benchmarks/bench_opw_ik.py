"""Benchmark pipeline.robot.opw.opw_ik: 10,000 KUKA KR6 R700 sixx poses, all 8 branches + 2 pi shifts.

Run: ``python benchmarks/bench_opw_ik.py [--poses N] [--repeats R]`` from the repository root.
Single core: BLAS/OpenMP threads are pinned to 1 before numpy is imported. Poses are FK of joint
values drawn uniformly inside the KR6 limits (seeded; limits and OPW parameters read from
``robots/kuka_kr6_r700/robot.yaml``), so every pose is reachable. The timed step is what a planner
needs per pose: ``opw_ik`` (all 8 closed-form solutions) then ``expand_shifts`` of the valid ones
(every 2 pi shift inside the limits; the KR6's joints 4 and 6 span more than 2 pi). Each figure is
the median (and min) over R timed runs after one warm-up run. For comparison it times
``py_opw_kinematics`` (Rust rs-opw-kinematics, a test extra): its ``batch_inverse`` (one solution per
pose, no shifts) and its per-pose ``inverse`` (all solutions), when it is installed. Target: <= 50 ms
per 10k poses for opw_ik + expand_shifts (all branches + shifts). Next to each median it prints the
median measured the same way before the ikperf speed-up (commit 2255125, same machine), for a
before/after comparison; on a loaded machine compare medians of the same run conditions only.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from pipeline.robot.ik import expand_shifts  # noqa: E402
from pipeline.robot.opw import OpwParameters, opw_fk, opw_ik  # noqa: E402

TARGET_MS = 50.0
#: Medians (ms, 10k poses, 11 runs) before the ikperf speed-up, commit 2255125.
BEFORE_MS = {"opw_ik (8 branches)": 177.97, "expand_shifts": 22.62, "opw_ik + expand_shifts": 256.87}


def load_kr6() -> tuple[OpwParameters, np.ndarray, np.ndarray]:
    data = yaml.safe_load((ROOT / "robots" / "kuka_kr6_r700" / "robot.yaml").read_text())
    k = data["kinematics"]
    params = OpwParameters(
        **{key: k[key] for key in ("a1", "a2", "b", "c1", "c2", "c3", "c4", "offsets", "sign_corrections")}
    )
    return params, np.asarray(data["joints"]["lower"], float), np.asarray(data["joints"]["upper"], float)


def timeit(fn, repeats: int) -> tuple[float, float]:
    fn()  # warm-up
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e3, float(np.min(ts)) * 1e3


def all_solutions(params: OpwParameters, Ts: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    q, valid = opw_ik(params, Ts)
    return expand_shifts(q[valid], lower, upper)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=11)
    args = ap.parse_args()
    if args.repeats < 7:
        ap.error("--repeats must be >= 7")
    n = args.poses

    params, lower, upper = load_kr6()
    Q = np.random.default_rng(0).uniform(lower, upper, size=(n, 6))
    Ts = opw_fk(params, Q)
    q, valid = opw_ik(params, Ts)
    Qx, _ = all_solutions(params, Ts, lower, upper)
    q_valid = q[valid]

    res = {
        "opw_ik (8 branches)": timeit(lambda: opw_ik(params, Ts), args.repeats),
        "expand_shifts": timeit(lambda: expand_shifts(q_valid, lower, upper), args.repeats),
        "opw_ik + expand_shifts": timeit(lambda: all_solutions(params, Ts, lower, upper), args.repeats),
    }
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"KR6 R700 sixx, {n} reachable poses, median (min) of {args.repeats} runs, single thread", end="")
    print(f", load avg {load:.2f}")
    print(f"  valid branches per pose: {valid.sum() / n:.2f}; in limits incl. 2 pi shifts: {len(Qx) / n:.2f}")
    for label, (med, mn) in res.items():
        per10k, per_pose = med * 1e4 / n, med * 1e3 / n
        before = BEFORE_MS.get(label) if n == 10_000 else None
        was = f"  (before: {before:6.2f} ms)" if before is not None else ""
        print(f"  {label:24s} {med:8.2f} ms ({mn:.2f}) = {per10k:7.2f} ms / 10k, ", end="")
        print(f"{per_pose:6.2f} us / pose{was}")
    total = res["opw_ik + expand_shifts"][0] * 1e4 / n
    verdict = "met" if total <= TARGET_MS else "MISSED"
    print(f"  target <= {TARGET_MS:.0f} ms / 10k poses (all branches + shifts): {verdict}")

    try:
        import py_opw_kinematics
        from scipy.spatial.transform import RigidTransform
    except ImportError as exc:
        print(f"py_opw_kinematics comparison skipped ({exc})")
        return
    model = py_opw_kinematics.KinematicModel(
        a1=params.a1,
        a2=params.a2,
        b=params.b,
        c1=params.c1,
        c2=params.c2,
        c3=params.c3,
        c4=params.c4,
        offsets=tuple(params.offsets),
        flip_axes=tuple(s < 0 for s in params.sign_corrections),
    )
    robot = py_opw_kinematics.Robot(model, degrees=False)
    poses = RigidTransform.from_matrix(Ts)
    n_single = min(n, 1000)
    singles = [RigidTransform.from_matrix(T) for T in Ts[:n_single]]
    ext = {
        "batch_inverse (1 sol/pose)": timeit(lambda: robot.batch_inverse(poses), args.repeats),
        "inverse per pose (all sols)": timeit(lambda: [robot.inverse(p) for p in singles], args.repeats),
    }
    print("py_opw_kinematics (Rust rs-opw-kinematics), for comparison:")
    for label, (med, mn) in ext.items():
        k = n if label.startswith("batch") else n_single
        print(f"  {label:28s} {med:8.2f} ms ({mn:.2f}), {k} poses = {med * 1e4 / k:.1f} ms / 10k, ", end="")
        print(f"{med * 1e3 / k:6.2f} us / pose")


if __name__ == "__main__":
    main()
