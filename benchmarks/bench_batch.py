"""Benchmark for pipeline/app/batch.py: 20 parts, ``--jobs 1`` vs ``--jobs 2`` vs a Dask local cluster.

Targets: jobs 2 at least 1.8x faster than jobs 1; the Dask local cluster (2 workers) within
15 % of the process pool (jobs 2).

Parts: copies of the bundled tee, offset_tee, rib_fillet and sphere_ring specs (with their meshes),
each with the workpiece shifted by a seeded random offset of up to +-15 mm in x and y, written to a
temp folder. Every run starts from an empty OUTDIR (so it includes starting the workers) and the runs
are interleaved (pool 1, pool 2, Dask, then again) so load from other processes hits them alike.
Prints each wall time, medians and the ratios; no asserts.

Run from the repository root: python benchmarks/bench_batch.py [--parts 20] [--repeat 1]
     [--spacing MM] (coarser spacing = faster parts; default: the bundled 1 mm).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from pipeline.app.batch import run_batch
from pipeline.resources import workpieces_dir

SOURCES = ("tee", "offset_tee", "rib_fillet", "sphere_ring")


def make_library(d: Path, n: int, seed: int = 0, spacing: float | None = None) -> list[Path]:
    """``n`` perturbed copies of the bundled workpieces in ``d`` (meshes copied alongside)."""
    rng = np.random.default_rng(seed)
    shutil.copytree(workpieces_dir() / "meshes", d / "meshes")
    out = []
    for i in range(n):
        name = SOURCES[i % len(SOURCES)]
        data = yaml.safe_load((workpieces_dir() / f"{name}.yaml").read_text())
        scale = {"m": 1000.0, "cm": 10.0, "mm": 1.0, "in": 25.4}[data.get("units", {}).get("length", "m")]
        pose = data["workpiece"].setdefault("pose", {})
        xyz = list(pose.get("xyz", [0.0, 0.0, 0.0]))
        dx, dy = rng.uniform(-15.0, 15.0, size=2) / scale  # [mm] -> spec units
        pose["xyz"] = [float(xyz[0] + dx), float(xyz[1] + dy), float(xyz[2])]
        data["name"] = f"{name}_{i:02d}"
        if spacing is not None:
            data.setdefault("process", {})["spacing"] = float(spacing) / scale
        p = d / f"{name}_{i:02d}.yaml"
        p.write_text(yaml.safe_dump(data, sort_keys=False))
        out.append(p)
    return out


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def timed(lib: Path, out: Path, **kw) -> tuple[float, dict]:
    """Wall time of one batch from an empty OUTDIR, plus per-part figures.

    ``efficiency`` = sum of the parts' own wall times / (workers x batch wall time): how busy the
    workers were (start-up, scheduling and the tail are the rest). ``cpu`` = CPU seconds of the worker
    processes (counted when they are reaped, i.e. after the batch).
    """
    if out.exists():
        shutil.rmtree(out)
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    res = run_batch(lib, out, force=True, **kw)
    wall = time.perf_counter() - t0
    time.sleep(0.5)  # let Dask's worker processes be reaped
    counts = {s: res.count(s) for s in ("ok", "failed")}
    per_part = [r.wall_time for r in res.rows if r.wall_time is not None]
    return wall, {
        "counts": counts,
        "part_median": statistics.median(per_part) if per_part else float("nan"),
        "efficiency": sum(per_part) / (kw["jobs"] * wall),
        "cpu": _children_cpu() - cpu0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--spacing", type=float, default=None, help="waypoint spacing [mm] (default: bundled)")
    args = ap.parse_args()
    print(f"cpu_count {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at start")
    configs = {
        "pool jobs=1": {"jobs": 1},
        "pool jobs=2": {"jobs": 2},
        "dask local-cluster jobs=2": {"jobs": 2, "scheduler": "local-cluster"},
    }
    walls: dict[str, list[float]] = {k: [] for k in configs}
    with tempfile.TemporaryDirectory(prefix="bench_batch_") as tmp:
        lib = Path(tmp) / "lib"
        lib.mkdir()
        make_library(lib, args.parts, spacing=args.spacing)
        for rep in range(args.repeat):
            for name, kw in configs.items():
                wall, info = timed(lib, Path(tmp) / "out", **kw)
                walls[name].append(wall)
                print(
                    f"[{rep + 1}/{args.repeat}] {name:28s} {wall:7.2f} s  "
                    f"ok {info['counts']['ok']} failed {info['counts']['failed']}  "
                    f"median part {info['part_median']:.2f} s  worker efficiency {info['efficiency']:.0%}  "
                    f"worker CPU {info['cpu']:.1f} s  load {os.getloadavg()[0]:.2f}",
                    flush=True,
                )
    med = {k: statistics.median(v) for k, v in walls.items()}
    print(f"\n{args.parts} parts, median wall time over {args.repeat} run(s):")
    for k, v in med.items():
        print(f"  {k:28s} {v:7.2f} s")
    speedup = med["pool jobs=1"] / med["pool jobs=2"]
    dask_ratio = med["dask local-cluster jobs=2"] / med["pool jobs=2"]
    print(f"speed-up jobs 2 vs jobs 1: {speedup:.2f}x (target >= 1.8x)")
    print(f"Dask local cluster / pool jobs=2: {dask_ratio:.3f} (target <= 1.15)")
    print(f"load average {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
