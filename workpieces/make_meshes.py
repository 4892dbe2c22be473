"""Generate the meshes used by the bundled workpieces (run from anywhere; writes next to this file).

``meshes/rib.stl``: a curved rib (an annular sector wall, in mm) for ``rib_fillet.yaml``: centre-line
radius 300, thickness 10, sweep 60 deg (centred on +x), from z = -3 (sunk into the plate) to z = 80,
arc faceted into 120 segments (chord sagitta about 0.05 mm). Deterministic: same bytes every run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent


def annular_sector_wall(radius: float, thickness: float, sweep_deg: float, z0: float, z1: float, n: int):
    """Watertight wall (vertices (V, 3), faces (F, 3)) between two concentric arcs, extruded z0..z1."""
    a = np.radians(np.linspace(-sweep_deg / 2, sweep_deg / 2, n + 1))
    ri, ro = radius - thickness / 2, radius + thickness / 2
    ring = []  # per angle: inner-bottom, outer-bottom, outer-top, inner-top
    for ang in a:
        c, s = np.cos(ang), np.sin(ang)
        ring += [[ri * c, ri * s, z0], [ro * c, ro * s, z0], [ro * c, ro * s, z1], [ri * c, ri * s, z1]]
    V = np.array(ring)
    F = []
    for k in range(n):
        i, j = 4 * k, 4 * (k + 1)
        for q in range(4):  # the four long faces between angle k and k+1
            a0, a1 = i + q, i + (q + 1) % 4
            b0, b1 = j + q, j + (q + 1) % 4
            F += [[a0, a1, b1], [a0, b1, b0]]
    F += [[0, 2, 1], [0, 3, 2]]  # end cap at the first angle
    e = 4 * n
    F += [[e, e + 1, e + 2], [e, e + 2, e + 3]]  # end cap at the last angle
    mesh = trimesh.Trimesh(V, np.array(F), process=True)
    trimesh.repair.fix_normals(mesh)
    if not mesh.is_watertight or mesh.volume <= 0:
        raise RuntimeError("rib mesh is not a closed, outward-oriented solid")
    return mesh


def main() -> None:
    """Write every mesh the bundled workpieces use."""
    out = HERE / "meshes"
    out.mkdir(exist_ok=True)
    rib = annular_sector_wall(300.0, 10.0, 60.0, -3.0, 80.0, 120)
    rib.export(out / "rib.stl")
    print(f"wrote {out / 'rib.stl'}: {len(rib.faces)} triangles, volume {rib.volume:.0f} mm^3")


if __name__ == "__main__":
    main()
