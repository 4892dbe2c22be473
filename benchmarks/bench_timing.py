"""Benchmark: ruckig timing + MCAP export of a 1,000-waypoint track with 3 bridges.

Run from the repository root: ``python benchmarks/bench_timing.py [--repeat 5] [--no-tee]``.
Prints median wall-clock times [ms] per stage, sample counts and the file size; then the bundled tee
planned at waypoint spacings 0.01-4 mm (``--no-tee`` skips it): track time, mean seam speed along
the tracks (travel speed 8 mm/s), slowdowns and the median wall time of ``build_trajectory``.
"""

from __future__ import annotations

import argparse
import re
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.io.mcap_read import read_mcap
from pipeline.io.mcap_write import TfFrames, write_mcap
from pipeline.io.scene import scene_line, scene_mesh
from pipeline.motion.plan import BridgeSegment, Plan, TrackSegment
from pipeline.motion.timing import build_trajectory, time_track

NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
VMAX = np.full(6, np.pi)
AMAX = np.full(6, 8.0)
JMAX = np.full(6, 80.0)
# UR5 DH (d, a, alpha) for a realistic 6-frame /tf
DH = np.array(
    [
        [0.089159, 0, np.pi / 2],
        [0, -0.425, 0],
        [0, -0.39225, 0],
        [0.10915, 0, np.pi / 2],
        [0.09465, 0, -np.pi / 2],
        [0.0823, 0, 0],
    ]
)
FRAMES = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)


def fk_frames(Q: np.ndarray) -> TfFrames:
    """Vectorised DH transforms parent->child for every sample (K, 6, 4, 4)."""
    k = Q.shape[0]
    d, a, al = DH[:, 0], DH[:, 1], DH[:, 2]
    ct, st = np.cos(Q), np.sin(Q)
    ca, sa = np.cos(al), np.sin(al)
    T = np.zeros((k, 6, 4, 4))
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2], T[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    T[..., 1, 0], T[..., 1, 1], T[..., 1, 2], T[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    T[..., 2, 1], T[..., 2, 2], T[..., 2, 3] = sa, ca, d
    T[..., 3, 3] = 1.0
    return TfFrames(FRAMES[:-1], FRAMES[1:], T, ("world",), ("base_link",), np.eye(4)[None])


def make_plan(n=1000, spacing=1e-3, seed=0):
    rng = np.random.default_rng(seed)
    s = np.arange(n) * spacing
    q = np.stack([0.5 * np.sin(2 * np.pi * s / (0.3 + 0.1 * j) + j) for j in range(6)], axis=1)
    q[:, 5] += 2.5 * np.exp(-(((s - 0.6) / 0.01) ** 2))  # one fast wrist flip (2.2 rad/s at 10 mm/s)
    cut = n // 2
    t1 = TrackSegment("seam", 0, cut - 1, s[:cut], q[:cut], np.tile(np.eye(4), (cut, 1, 1)))
    t2 = TrackSegment("seam", cut, n - 1, s[cut:], q[cut:] + 0.3, np.tile(np.eye(4), (n - cut, 1, 1)))
    home = np.zeros(6)
    segs = (
        BridgeSegment("approach", np.vstack([home, rng.uniform(-1, 1, 6), t1.q[0]]), "from home"),
        t1,
        BridgeSegment("transfer", np.vstack([t1.q[-1], rng.uniform(-1, 1, (2, 6)), t2.q[0]]), "reconfig"),
        t2,
        BridgeSegment("return", np.vstack([t2.q[-1], home]), "to home"),
    )
    return Plan(segs, NAMES)


def median_ms(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), out


def tee_rows(repeat):
    """The bundled tee at several waypoint spacings: its tracks' timing (plans once per spacing)."""
    from pipeline.app.job import run_plan
    from pipeline.resources import workpieces_dir

    text = (workpieces_dir() / "tee.yaml").read_text()
    print("tee (travel speed 8 mm/s) at waypoint spacing:")
    for spacing in ("0.01", "0.1", "1", "4"):
        with tempfile.TemporaryDirectory() as d:
            spec = Path(d) / "tee.yaml"
            spec.write_text(re.sub(r"(?m)^(\s*spacing:\s*)\S+", rf"\g<1>{spacing}", text, count=1))
            job = run_plan(spec, Path(d) / "tee.mcap")
        pr, robot = job.cell.process, job.context.robot
        rate = job.cell.output.rate or robot.controller_rate
        ms, traj = median_ms(
            lambda job=job, pr=pr, robot=robot, rate=rate: build_trajectory(
                job.plan,
                robot.vel,
                robot.acc,
                robot.jerk,
                travel_speed=pr.travel_speed,
                path_acc=pr.path_acc,
                path_jerk=pr.path_jerk,
                rate=rate,
            ),
            repeat,
        )
        tracks = [i for i in traj.segments if i.kind == "track"]
        t_track = sum(i.t1 - i.t0 for i in tracks)
        length = sum(i.s1 - i.s0 for i in tracks)
        print(
            f"  {float(spacing):5.2f} mm: track time {t_track:6.2f} s "
            f"(at travel speed {length / pr.travel_speed:6.2f} s), "
            f"mean seam speed {length / t_track * 1e3:5.2f} mm/s, slowdowns {len(traj.slowdowns)}, "
            f"build_trajectory {ms:6.1f} ms"
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-tee", action="store_true", help="skip planning the tee at several spacings")
    args = ap.parse_args()
    plan = make_plan()
    speed = 0.01
    mesh_v = np.random.default_rng(1).uniform(-0.2, 0.2, (5000, 3))
    mesh_f = np.random.default_rng(2).integers(0, 5000, (10000, 3))
    scene = [scene_mesh("workpiece", mesh_v, mesh_f), scene_line("seam", mesh_v[:1000])]
    for rate in (125.0, 500.0):
        ms_track, (_, slow) = median_ms(
            lambda rate=rate: time_track(plan.segments[1], speed, 0.5, 5.0, VMAX, AMAX, JMAX, rate),
            args.repeat,
        )
        ms_timing, traj = median_ms(
            lambda rate=rate: build_trajectory(
                plan, VMAX, AMAX, JMAX, travel_speed=speed, path_acc=0.5, path_jerk=5.0, rate=rate
            ),
            args.repeat,
        )
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "bench.mcap"
            ms_export, _ = median_ms(
                lambda out=out, traj=traj: write_mcap(
                    out,
                    traj,
                    urdf="<robot/>" * 2000,
                    tf_frames=fk_frames,
                    scene=scene,
                    metadata={"bench": "1"},
                ),
                args.repeat,
            )
            ms_read, _ = median_ms(lambda out=out: read_mcap(out), args.repeat)
            size = out.stat().st_size
        print(
            f"rate {rate:5.0f} Hz: samples {len(traj):6d}, duration {traj.duration:7.2f} s, "
            f"slowdowns {len(traj.slowdowns)}\n"
            f"  time_track (500-waypoint track)      {ms_track:8.1f} ms (median of {args.repeat})\n"
            f"  build_trajectory (1000 wp + 3 bridges) {ms_timing:6.1f} ms\n"
            f"  write_mcap (with 6-frame /tf, scene)  {ms_export:7.1f} ms, file {size / 1e6:.2f} MB\n"
            f"  read_mcap                             {ms_read:7.1f} ms"
        )
        del slow
    if not args.no_tee:
        tee_rows(args.repeat)


if __name__ == "__main__":
    main()
