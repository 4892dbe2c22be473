"""Torch-angle windows on the tee: nominal vs ±10° work/travel windows at 5° (prints medians; no asserts).

Targets (issue "torch-angle windows at interactive speed"):
- the tee with ±10° work and travel windows at 5° (25 orientations) plans end to end in <= 10x the
  pipeline time of the nominal plan (plan.json ``timings.total``); the default (no windows) not
  slower than before;
- candidate generation <= 10 us per physical configuration, collision included (the windowed run's
  configurations, counted as in bench_candidates.py: each IK branch that reaches the collision check).

Also printed: per-stage medians of both plans and the window's graph (candidates, cross links).
Run: python benchmarks/bench_window.py
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.app import planner
from pipeline.app.job import run_plan
from pipeline.cell.load import load_spec
from pipeline.planning.window import cross_links
from pipeline.resources import workpieces_dir

REPEAT = 5
WINDOW = "  spacing: 1\n  work_angle_tolerance: 10\n  travel_angle_tolerance: 10\n"


def plan_timings(spec: Path, out: Path) -> list[dict]:
    runs = []
    for k in range(REPEAT):
        run_plan(spec, out / f"run{k}.mcap")
        doc = json.loads((out / f"run{k}.plan.json").read_text())
        t = dict(doc["timings"])
        for sm in doc["seams"]:
            for key, v in sm["timings"].items():
                t[f"seam:{key}"] = t.get(f"seam:{key}", 0.0) + v
        t["reconfigurations"] = doc["reconfigurations"]
        t["candidates"] = sum(sm["candidates"] for sm in doc["seams"])
        runs.append(t)
    return runs


def med(runs: list[dict], key: str) -> float:
    return statistics.median(r.get(key, 0.0) for r in runs)


def main() -> None:
    tee = workpieces_dir() / "tee.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        win = d / "tee_window.yaml"
        win.write_text(tee.read_text().replace("  spacing: 1\n", WINDOW))
        nominal = plan_timings(tee, d)
        windowed = plan_timings(win, d)
        cell = load_spec(win)
    n_tot, w_tot = med(nominal, "total"), med(windowed, "total")
    print(
        f"tee nominal : total {n_tot:.3f} s (median of {REPEAT}), reconfigurations "
        f"{nominal[0]['reconfigurations']}, candidates {nominal[0]['candidates']}"
    )
    print(
        f"tee ±10°/5° : total {w_tot:.3f} s, reconfigurations {windowed[0]['reconfigurations']}, "
        f"candidates {windowed[0]['candidates']}"
    )
    print(f"ratio windowed / nominal pipeline time: {w_tot / n_tot:.1f}x (target <= 10x)")
    keys = sorted({k for r in nominal + windowed for k in r if k.startswith("seam:")})
    for k in keys:
        print(
            f"  {k[5:]:<20} nominal {med(nominal, k) * 1e3:8.1f} ms, windowed {med(windowed, k) * 1e3:.1f} ms"
        )

    # candidate generation per physical configuration (IK + limits + manipulability + collision)
    ctx = planner.load_context(cell)
    seam = ctx.seams[0]
    compute = planner._candidates_fn(ctx)
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        c = compute(seam.T_world_tcp)
        times.append(time.perf_counter() - t0)
    checked = int(c.counts[:, 3:].sum())  # self_collision, collision:*, valid: reached the collision check
    t = statistics.median(times)
    print(
        f"candidates (windowed tee, {seam.T_world_tcp.shape[0]} waypoints x 25 orientations): "
        f"{t * 1e3:.0f} ms, {checked} physical configurations checked -> {t / checked * 1e6:.1f} us each "
        f"(target <= 10 us); {c.q.shape[0]} candidates with 2π twins"
    )
    dt = np.diff(seam.s) / cell.process.travel_speed
    t0 = time.perf_counter()
    a, _b = cross_links(c, c.orientations, cell.planner.eps_cont, cell.process.max_angle_rate * dt)
    print(f"cross links: {a.size} in {(time.perf_counter() - t0) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
