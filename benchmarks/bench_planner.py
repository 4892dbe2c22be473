"""Benchmarks for the planner stages and the `seamplan plan` command (prints medians; no asserts).

Targets:
- candidate generation for the tee demo <= 30 us per physical branch checked (IK + limits +
  manipulability + collision); states + DP + second cost for 1,000 waypoints x 256 candidates <= 100 ms.
- `seamplan plan` on the tee demo, wall clock including interpreter start and imports <= 1.5 s;
  a 1,000-waypoint seam <= 2 s; peak RSS <= 600 MB for 5,000 waypoints. Per-stage breakdown printed.

Also `seamplan plan PART.step` on CAD parts of the library (default cell).
Run: python benchmarks/bench_planner.py
"""

from __future__ import annotations

import json
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline import tntp
from pipeline.app import planner
from pipeline.cell.load import load_spec
from pipeline.planning.candidates import Candidates
from pipeline.planning.states import assign_states
from pipeline.resources import workpieces_dir

REPEAT = 7


def median_ms(fn, repeat=REPEAT) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_candidates() -> None:
    cell = load_spec(workpieces_dir() / "tee.yaml")
    ctx = planner.load_context(cell)
    seam = ctx.seams[0]
    compute = planner._candidates_fn(ctx)
    c = compute(seam.T_world_tcp)
    branches = int(c.counts.sum())
    ms = median_ms(lambda: compute(seam.T_world_tcp))
    print(
        f"candidates (tee, {seam.T_world_tcp.shape[0]} waypoints, {branches} physical branches, "
        f"{c.q.shape[0]} configurations): {ms:.1f} ms = {1e3 * ms / branches:.1f} us per branch"
    )
    ms = median_ms(lambda: planner.plan_seam(ctx, seam), 5)
    print(f"plan_seam (tee: candidates, states, DP, second cost, baselines): {ms:.1f} ms")


def synthetic(n: int, seed: int = 0):
    """n waypoints with UR-like candidate sets: 8 physical branches, each with its 32 2π shifts.

    Branch k moves smoothly (random slopes) and stays >= 0.5 rad from the others on joint 1; joints 1-5
    have ±2π limits and the elbow-like joint 3 is kept inside ±π, so every branch has 2^5 = 32 shifted
    twins: 256 candidates per waypoint, like the UR5's ~227.
    """
    from pipeline.robot.ik import expand_shifts

    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    offs = -2.0 + 0.5 * np.arange(8)
    slopes = rng.uniform(-0.5, 0.5, size=(8, 6))
    slopes[:, 0] = 0.3
    lower = np.array([-2, -2, -1, -2, -2, -2]) * np.pi
    upper = -lower

    def compute(Ts):
        sv = Ts[:, 0, 3]
        k = len(sv)
        phys = np.zeros((k, 8, 6))
        phys[:, :, 0] = offs[None, :]
        phys += slopes[None] * sv[:, None, None]
        phys[:, :, 1:] += 0.2  # keep away from the ±π wrap of the physical values
        qx, parent = expand_shifts(phys.reshape(-1, 6), lower, upper)
        wp = parent // 8
        return Candidates(
            q=qx,
            waypoint=wp,
            branch=parent % 8,
            spin=np.zeros(len(qx), dtype=np.int64),
            manipulability=np.ones(len(qx)),
            n_waypoints=k,
            spins=(0.0,),
            reasons=("valid",),
            counts=np.full((k, 1), 8),
        )

    def poses_at(sv):
        T = np.repeat(np.eye(4)[None], len(sv), axis=0)
        T[:, 0, 3] = sv
        return T

    return s, poses_at(s), compute, poses_at


def bench_states_dp() -> None:
    s, Ts, compute, poses_at = synthetic(1000)
    cands = compute(Ts)
    per = cands.q.shape[0] / 1000
    model = tntp.CycleTimeModel(track_dt=np.full(999, 0.1), vmax=np.full(6, np.pi), bridge_overhead=1.0)

    def run():
        st = assign_states(s, Ts, lambda T: cands if T is Ts else compute(T), poses_at, eps_cont=0.1)
        tntp.solve_tntp(st.state_sets())
        tntp.best_by_cost(st.candidates.waypoint, st.state, st.candidates.q, model)

    print(f"states + DP + second cost, 1,000 waypoints x {per:.0f} candidates: {median_ms(run):.1f} ms")


def cli_wall(spec: Path, repeat: int = 5) -> tuple[float, dict, float]:
    """Median wall time [s] of `seamplan plan SPEC` in a fresh interpreter, its timings, peak RSS [MB]."""
    walls, rss = [], 0.0
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "x.mcap"
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "pipeline", "plan", str(spec), "-o", str(out), "-q"], check=True
            )
            walls.append(time.perf_counter() - t0)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        timings = json.loads(out.with_name("x.plan.json").read_text())
    return statistics.median(walls), timings, rss


def bench_cli() -> None:
    tee = workpieces_dir() / "tee.yaml"
    wall, summary, _ = cli_wall(tee)
    print(f"seamplan plan tee ({summary['waypoints']} waypoints): {wall:.2f} s wall incl. interpreter start")
    print("  stages [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in summary["timings"].items()))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import pipeline.cli, pipeline.app.job"], check=True)
    print(f"  interpreter + imports alone: {time.perf_counter() - t0:.2f} s")
    text = tee.read_text()
    with tempfile.TemporaryDirectory() as d:
        for n_target in (1000, 5000):
            spec = Path(d) / f"tee_{n_target}.yaml"
            spacing = 192.0 / n_target  # the tee's saddle is ~192 mm long
            spec.write_text(re.sub(r"spacing: [0-9.]+", f"spacing: {spacing:.4f}", text))
            wall, summary, rss = cli_wall(spec, repeat=3 if n_target == 1000 else 1)
            print(
                f"seamplan plan tee at {spacing:.3f} mm ({summary['waypoints']} waypoints): "
                f"{wall:.2f} s wall, "
                f"peak RSS of the runs so far {rss:.0f} MB"
            )


def bench_cad_cli() -> None:
    """`seamplan plan PART.step` (default cell: load + union + joint detection + plan), fresh interpreter."""
    for part in ("tjoint", "cube_plate", "tee"):
        step = workpieces_dir() / "cad" / f"{part}.step"
        wall, summary, _ = cli_wall(step, repeat=3)
        t = summary["timings"]
        print(
            f"seamplan plan cad/{part}.step ({len(summary['seams'])} seam(s), "
            f"{summary['waypoints']} waypoints, "
            f"{summary['reconfigurations']} reconfigurations): {wall:.2f} s wall incl. interpreter start; "
            f"spec+seams {t.get('spec', 0) + t.get('seams', 0):.3f} s, total {t['total']:.3f} s"
        )


def _states_run(ctx):
    seam, fn, eps = ctx.seams[0], planner._candidates_fn(ctx), ctx.cell.planner.eps_cont
    return lambda: assign_states(seam.s, seam.T_world_tcp, fn, seam.poses_at, eps_cont=eps)


def bench_bisection() -> None:
    """Cost of proving breaks: candidates + states, default vs eps_cont 0.03 rad at 4x spacing."""
    for name in ("tee", "lateral"):
        text = (workpieces_dir() / f"{name}.yaml").read_text()
        for eps_deg, factor in ((None, 1), (1.7188733853924696, 4)):  # 1.72 deg = 0.03 rad
            t = re.sub(r"(\n\s*spacing:\s*)([0-9.]+)", rf"\g<1>{factor}*\g<2>", text)
            t = re.sub(r"spacing: (\d+)\*([0-9.]+)", lambda m: f"spacing: {int(m[1]) * float(m[2]):g}", t)
            if eps_deg is not None:
                t = t.replace("\nplanner:\n", f"\nplanner:\n  eps_cont: {eps_deg}\n", 1)
            with tempfile.TemporaryDirectory() as d:
                spec = Path(d) / f"{name}.yaml"
                spec.write_text(t)
                ctx = planner.load_context(load_spec(spec))
            run = _states_run(ctx)
            ms = median_ms(run, 5)
            st = run()
            eps = ctx.cell.planner.eps_cont
            print(
                f"candidates + states with proven breaks, {name}, eps_cont {eps:.3f} rad, spacing x{factor}: "
                f"{ms:.1f} ms ({len(ctx.seams[0].s)} waypoints + {st.inserted} inserted)"
            )


if __name__ == "__main__":
    bench_bisection()
    bench_candidates()
    bench_states_dp()
    bench_cli()
    bench_cad_cli()
