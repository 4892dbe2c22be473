"""STEP load + union + joint detection for a generated 20-body assembly (median of repeats).

Run from the repository root: ``python benchmarks/bench_detect.py [repeats]`` (default 7). Needs the
dev-only ``gmsh`` (to write the assembly's STEP once, into a temporary folder) and ``cascadio``.

The assembly (mm): a 700 x 300 x 10 base plate, 7 ribs 10 x 300 x 100 standing on it, 11 blocks
40 x 40 x 30 between the ribs, and a tube r 20 (wall 3) along x through all ribs at z 60 (it
intersects every rib): 20 bodies.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.cell.cad import load_cad  # noqa: E402
from pipeline.seams.detect import detect_joints, unite_bodies  # noqa: E402

REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 7


def write_assembly(path: Path) -> int:
    """Write the 20-body STEP; returns the number of bodies."""
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    gmsh.model.add("bench20")
    occ.addBox(0, 0, 0, 700, 300, 10)
    for k in range(7):
        occ.addBox(45 + 100 * k, 0, 10, 10, 300, 100)
    n = 0
    for k in range(6):
        for y in (40, 220):
            if n < 11:
                occ.addBox(80 + 100 * k, y, 10, 40, 40, 30)
                n += 1
    outer = occ.addCylinder(-20, 150, 60, 740, 0, 0, 20)
    inner = occ.addCylinder(-21, 150, 60, 742, 0, 0, 17)
    occ.cut([(3, outer)], [(3, inner)])
    occ.synchronize()
    count = len(gmsh.model.getEntities(3))
    gmsh.write(str(path))
    gmsh.finalize()
    return count


def median_ms(fn, repeats: int) -> tuple[float, object]:
    out = fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times), out


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        step = Path(tmp) / "bench20.step"
        nbodies = write_assembly(step)
        t_load, part = median_ms(lambda: load_cad(step), REPEATS)
        t_union, um = median_ms(lambda: unite_bodies(part.bodies), REPEATS)
        t_detect, seams = median_ms(lambda: detect_joints(part), REPEATS)
        t_all, _ = median_ms(lambda: detect_joints(load_cad(step)), REPEATS)
    ntri = sum(len(b.faces) for b in part.bodies)
    kinds: dict[str, int] = {}
    for s in seams:
        kinds[f"{s.kind}/{s.source}"] = kinds.get(f"{s.kind}/{s.source}", 0) + 1
    print(f"bodies {nbodies} (loaded {len(part.bodies)}), triangles {ntri} in, {len(um.faces)} in the union")
    # expected: 7 ribs x 2 fillets + 11 block loops (contact) + 7 ribs x 4 tube circles (intersection)
    print(f"seams {len(seams)} (expected 53): {kinds}, total length {sum(s.length for s in seams):.3f} m")
    print(f"median of {REPEATS}: load_cad {t_load:.1f} ms, unite_bodies {t_union:.1f} ms, ", end="")
    print(f"detect_joints (union + detection) {t_detect:.1f} ms, load + detect {t_all:.1f} ms")


if __name__ == "__main__":
    main()
