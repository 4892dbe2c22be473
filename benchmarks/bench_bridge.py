"""Bridge planning time on a walled UR5 problem (DH arm swept against a box wall), 10 seeds.

The torch points down at two seam points on either side of a thin wall (x 0.2..0.7 m, y ±0.02 m,
z up to 0.25 m); the straight joint-space line sweeps the torch through the wall, so OMPL must plan.
Validity: points along the segments joining the UR5 DH frame origins and the TCP, inflated by 4 cm,
against the box (a stand-in for ``CollisionWorld.is_free``; its per-call cost is printed so the
planner's own overhead can be read off). Prints medians over seeds.

Usage: ``python benchmarks/bench_bridge.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.geometry.transforms import make_T, rot_x, rot_y  # noqa: E402
from pipeline.motion.bridge import bridge
from pipeline.motion.transfer import plan_joint_path
from pipeline.robot.ik import UrDH, ik_branches  # noqa: E402

D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])
DH = UrDH(d1=D[0], a2=A[1], a3=A[2], d4=D[3], d5=D[4], d6=D[5])
LOWER = np.array([-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
UPPER = -LOWER
T_TOOL0_TCP = make_T(rot_x(0.3) @ rot_y(-0.2), [0.01, -0.02, 0.18])
WALL_LO = np.array([0.20, -0.02, -0.20])
WALL_HI = np.array([0.70, 0.02, 0.25])
RADIUS = 0.04
T_LIN = np.linspace(0.0, 1.0, 8)[None, None, :, None]


def arm_points(Q):
    Q = np.atleast_2d(Q)
    ct, st = np.cos(Q), np.sin(Q)
    ca, sa = np.cos(ALPHA), np.sin(ALPHA)
    Ai = np.zeros((len(Q), 6, 4, 4))
    Ai[..., 0, 0], Ai[..., 0, 1], Ai[..., 0, 2], Ai[..., 0, 3] = ct, -st * ca, st * sa, A * ct
    Ai[..., 1, 0], Ai[..., 1, 1], Ai[..., 1, 2], Ai[..., 1, 3] = st, ct * ca, -ct * sa, A * st
    Ai[..., 2, 1], Ai[..., 2, 2], Ai[..., 2, 3] = sa, ca, D
    Ai[..., 3, 3] = 1.0
    F = [Ai[:, 0]]
    for i in range(1, 6):
        F.append(F[-1] @ Ai[:, i])
    F.append(F[-1] @ T_TOOL0_TCP)
    origins = np.stack([f[:, :3, 3] for f in F], axis=1)  # (M, 7, 3)
    seg = origins[:, :-1, None] + T_LIN * (origins[:, 1:, None] - origins[:, :-1, None])
    return seg.reshape(len(Q), -1, 3)


def are_valid(Q):
    P = arm_points(Q)
    return ~np.all((P > WALL_LO - RADIUS) & (P < WALL_HI + RADIUS), axis=2).any(axis=1)


CALLS = [0, 0.0]


def is_valid(q) -> bool:
    t = time.perf_counter()
    ok = bool(are_valid(q)[0])
    CALLS[0] += 1
    CALLS[1] += time.perf_counter() - t
    return ok


def ik(Ts):
    return ik_branches(DH, Ts)


def seam_config(x, y, ref):
    T = make_T(rot_x(np.pi), [x, y, 0.10])
    q, valid = ik((T @ np.linalg.inv(T_TOOL0_TCP))[None])
    sols = q[0][valid[0]]
    sols = sols + 2 * np.pi * np.round((ref - sols) / (2 * np.pi))
    return sols[np.argmin(np.abs(sols - ref).max(axis=1))], T


def main() -> int:
    q_from, T_from = seam_config(0.45, 0.25, np.array([-2.7, -1.5, 1.9, -2.0, -1.9, -1.1]))
    q_to, T_to = seam_config(0.45, -0.25, q_from)
    assert is_valid(q_from) and is_valid(q_to)
    common = {
        "T_tool0_tcp": T_TOOL0_TCP,
        "ik": ik,
        "is_valid": is_valid,
        "are_valid": are_valid,
        "lower": LOWER,
        "upper": UPPER,
        "time_budget": 5.0,
    }
    bridge(q_from, T_from, q_to, T_to, seed=99, **common)  # warm-up (imports OMPL)

    rows = []
    for seed in range(10):
        CALLS[:] = [0, 0.0]
        b = bridge(q_from, T_from, q_to, T_to, seed=seed, **common)
        length = np.linalg.norm(np.diff(b.transfer, axis=0), axis=1).sum()
        rows.append((b.planning_time, CALLS[0], CALLS[1], len(b.transfer), length, b.ok))
    t, calls, tv, nv, length, ok = (np.array(c) for c in zip(*rows, strict=True))
    print(
        f"bridge() walled UR5, 10 seeds: median {np.median(t) * 1e3:.1f} ms "
        f"(min {t.min() * 1e3:.1f}, max {t.max() * 1e3:.1f}), all ok: {bool(ok.all())}"
    )
    print(
        f"  validity calls from OMPL: median {np.median(calls):.0f}, "
        f"{np.median(tv / np.maximum(calls, 1)) * 1e6:.1f} us/call, "
        f"median time in validity {np.median(tv) * 1e3:.1f} ms "
        f"-> bridge time outside per-state validity {np.median(t - tv) * 1e3:.1f} ms"
    )
    print(
        f"  transfer via points: median {np.median(nv):.0f} (max {nv.max()}), "
        f"L2 length median {np.median(length):.2f} rad "
        f"(straight line {np.linalg.norm(q_to - q_from):.2f} rad)"
    )

    # The planner alone, with a trivially cheap validity: OMPL + Python-callback overhead.
    a = np.array([-1.0, 0, 0, 0, 0, 0])
    g = np.array([1.0, 0, 0, 0, 0, 0])

    def slab(q) -> bool:
        return not (abs(q[0]) < 0.3 and q[1] < 1.0)

    ts = []
    for seed in range(10):
        t0 = time.perf_counter()
        plan_joint_path(a, g, slab, LOWER, UPPER, seed=seed)
        ts.append(time.perf_counter() - t0)
    print(
        f"plan_joint_path() joint-space slab (cheap validity), 10 seeds: median {np.median(ts) * 1e3:.1f} ms"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
