"""Seam extraction + arc-length resampling + torch frames for the tee at 1 mm spacing (target <= 50 ms).

Run from the repository root: ``python benchmarks/bench_seams.py``. Prints medians over repeats.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pipeline.cell.load as spec_mod  # noqa: E402
from pipeline.cell.load import load_spec
from pipeline.cell.workpiece import build_workpiece  # noqa: E402
from pipeline.resources import workpieces_dir  # noqa: E402
from pipeline.seams.extract import extract_seams  # noqa: E402


def median_ms(fn, repeats: int = 30) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main() -> None:
    # the bench measures geometry only: do not depend on the bundled robot files being present
    spec_mod.list_robots = lambda: ["ur5"]
    spec_mod.list_tools = lambda: ["flange", "torch22"]
    path = workpieces_dir() / "tee.yaml"
    cell = load_spec(path)
    assert abs(cell.process.spacing - 1e-3) < 1e-12, "the tee demo is meant to be at 1 mm spacing"
    wp = build_workpiece(cell)
    (seam,) = extract_seams(cell, wp)
    print(f"tee: {len(seam)} waypoints, length {seam.length * 1e3:.2f} mm, {len(wp.faces)} triangles")
    print(f"load_spec                          median {median_ms(lambda: load_spec(path)):7.2f} ms")
    print(f"build_workpiece (manifold3d union)  median {median_ms(lambda: build_workpiece(cell)):7.2f} ms")
    t_ex = median_ms(lambda: extract_seams(cell, wp))
    print(f"extract_seams (extract+fit+frames)  median {t_ex:7.2f} ms   (target <= 50 ms)")
    t_pa = median_ms(lambda: seam.poses_at(seam.s), 200)
    print(f"seam.poses_at({len(seam)} s values)       median {t_pa:7.2f} ms")


if __name__ == "__main__":
    main()
