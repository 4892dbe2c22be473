"""Generate the CAD weldment library (STEP with named bodies + fused STL) with gmsh's OpenCASCADE kernel.

Dev-only: needs ``pip install gmsh`` (the gmsh wheel bundles OpenCASCADE); the runtime only reads the files.
Run ``python workpieces/cad/make_library.py`` from the repository root; it rewrites, next to this file,

* ``<part>.step``: one solid per body (AP214, millimetres), each STEP product named after its body;
* ``<part>_fused.stl``: the bodies fused into one solid (OpenCASCADE boolean union), tessellated by
  OpenCASCADE (through ``cascadio``, also needed here), binary STL in millimetres (no units in the
  file: load it with ``units="mm"``).

All dimensions below are in mm. gmsh does not write body names into STEP, so the products
(``Open CASCADE STEP translator <v> 1.<k>``) are renamed afterwards, in body order, and the time stamp is
fixed so that the files are byte-identical from run to run.

Parts (the analytic seams the tests expect are written next to each part in ``PARTS``'s docstrings):

* ``tjoint``: base 300 x 150 x 10, stem 300 x 10 x 100 standing on its centre line (flush ends).
* ``lap``: cross lap: lower bar x 0..300, y 0..100, t 10; upper bar x 100..200, y -100..200 on top.
* ``cube_plate``: 60 mm cube centred on a 200 x 200 x 10 plate.
* ``tube_plate``: tube r 30 (wall 4, height 100) standing on a 200 x 200 x 10 plate.
* ``tee``: main pipe r 60, length 500 along x, axis at z 70; branch r 30, z 70..220 (as workpieces/tee.yaml).
* ``bracket``: base 200 x 150 x 10; upright 10 thick at x 20..30, 150 tall, flush with the base's sides;
  two right-triangle gussets (legs 80, thickness 8) centred at y = -40 and y = +40.
* ``girder``: box girder: flanges 400 x 200 x 10 at z 0..10 and 160..170, webs 400 x 10 x 150 at
  y -70..-60 and 60..70.
* ``frame_corner``: square tube 80 x 80 (wall 5) along x 0..300; square tube 60 x 60 (wall 4) standing on
  its top face at x = 40, 200 tall.
"""

from __future__ import annotations

import re
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _box(occ, x0, y0, z0, x1, y1, z1):
    return occ.addBox(x0, y0, z0, x1 - x0, y1 - y0, z1 - z0)


def _tube(occ, x, y, z0, r_out, wall, height):
    outer = occ.addCylinder(x, y, z0, 0, 0, height, r_out)
    inner = occ.addCylinder(x, y, z0 - 1, 0, 0, height + 2, r_out - wall)
    out, _ = occ.cut([(3, outer)], [(3, inner)])
    return out[0][1]


def _square_tube(occ, c0, c1, half, wall, axis):
    """A square tube of outer half-width ``half`` along ``axis`` ('x' or 'z') between coordinates c0, c1."""
    if axis == "x":
        outer = _box(occ, c0, -half, -half, c1, half, half)
        h = half - wall
        inner = _box(occ, c0 - 1, -h, -h, c1 + 1, h, h)
    else:
        x, y = c0[0], c0[1]
        outer = _box(occ, x - half, y - half, c0[2], x + half, y + half, c1)
        h = half - wall
        inner = _box(occ, x - h, y - h, c0[2] - 1, x + h, y + h, c1 + 1)
    out, _ = occ.cut([(3, outer)], [(3, inner)])
    return out[0][1]


def _gusset(occ, x0, z0, leg, yc, t):
    """Right-triangle gusset in the xz plane (legs ``leg`` along +x and +z from (x0, z0)), thickness t."""
    p = [
        occ.addPoint(x0, yc - t / 2, z0),
        occ.addPoint(x0 + leg, yc - t / 2, z0),
        occ.addPoint(x0, yc - t / 2, z0 + leg),
    ]
    lines = [occ.addLine(p[0], p[1]), occ.addLine(p[1], p[2]), occ.addLine(p[2], p[0])]
    s = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    ext = occ.extrude([(2, s)], 0, t, 0)
    return [tag for dim, tag in ext if dim == 3][0]


def build(occ, part: str) -> list[tuple[str, int]]:
    """Create the bodies of ``part`` in the current gmsh model; (name, volume tag) in body order."""
    if part == "tjoint":
        return [("base", _box(occ, 0, -75, 0, 300, 75, 10)), ("stem", _box(occ, 0, -5, 10, 300, 5, 110))]
    if part == "lap":
        return [
            ("lower", _box(occ, 0, 0, 0, 300, 100, 10)),
            ("upper", _box(occ, 100, -100, 10, 200, 200, 20)),
        ]
    if part == "cube_plate":
        return [
            ("plate", _box(occ, -100, -100, 0, 100, 100, 10)),
            ("cube", _box(occ, -30, -30, 10, 30, 30, 70)),
        ]
    if part == "tube_plate":
        return [("plate", _box(occ, -100, -100, 0, 100, 100, 10)), ("tube", _tube(occ, 0, 0, 10, 30, 4, 100))]
    if part == "tee":
        main = occ.addCylinder(-250, 0, 70, 500, 0, 0, 60)
        branch = occ.addCylinder(0, 0, 70, 0, 0, 150, 30)
        return [("main", main), ("branch", branch)]
    if part == "bracket":
        return [
            ("base", _box(occ, 0, -75, 0, 200, 75, 10)),
            ("upright", _box(occ, 20, -75, 10, 30, 75, 160)),
            ("gusset_left", _gusset(occ, 30, 10, 80, -40, 8)),
            ("gusset_right", _gusset(occ, 30, 10, 80, 40, 8)),
        ]
    if part == "girder":
        return [
            ("bottom_flange", _box(occ, 0, -100, 0, 400, 100, 10)),
            ("top_flange", _box(occ, 0, -100, 160, 400, 100, 170)),
            ("web_left", _box(occ, 0, -70, 10, 400, -60, 160)),
            ("web_right", _box(occ, 0, 60, 10, 400, 70, 160)),
        ]
    if part == "frame_corner":
        return [
            ("rail", _square_tube(occ, 0, 300, 40, 5, "x")),
            ("post", _square_tube(occ, (40, 0, 40), 240, 30, 4, "z")),
        ]
    raise KeyError(part)


PARTS = ("tjoint", "lap", "cube_plate", "tube_plate", "tee", "bracket", "girder", "frame_corner")


def _rename_products(text: str, names: list[str]) -> str:
    """Give the STEP products of the bodies (``... 1.<k>``) their body names; fix the time stamp."""

    def sub(m: re.Match) -> str:
        k = int(m.group(1))
        return f"'{names[k - 1]}'" if 1 <= k <= len(names) else m.group(0)

    text = re.sub(r"'Open CASCADE STEP translator [0-9.]+ \d+\.(\d+)'", sub, text)
    return re.sub(r"'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d'", "'2026-01-01T00:00:00'", text, count=1)


def write_step(gmsh, part: str, path: Path) -> None:
    """The bodies of ``part`` as separate solids in one STEP file with named products."""
    gmsh.model.add(part)
    bodies = build(gmsh.model.occ, part)
    gmsh.model.occ.synchronize()
    vols = [tag for _, tag in gmsh.model.getEntities(3)]
    order = {tag: i for i, (_, tag) in enumerate(bodies)}
    names = [bodies[order[t]][0] for t in vols]  # gmsh writes the solids in tag order
    gmsh.write(str(path))
    path.write_text(_rename_products(path.read_text(), names))
    gmsh.model.remove()


def write_fused_stl(gmsh, part: str, path: Path, tol_linear: float = 0.05) -> None:
    """The bodies of ``part`` fused into one solid (OpenCASCADE boolean) and tessellated by OpenCASCADE.

    The fused B-rep goes through a temporary STEP file to ``cascadio`` (OpenCASCADE's BRepMesh, chord
    deflection ``tol_linear`` [mm]), so planar faces get few triangles and cylinders long strips; the
    result is written as binary STL in millimetres.
    """
    import tempfile

    import cascadio
    import trimesh

    gmsh.model.add(part + "_fused")
    occ = gmsh.model.occ
    tags = [(3, t) for _, t in build(occ, part)]
    if len(tags) > 1:
        occ.fuse(tags[:1], tags[1:])
    occ.synchronize()
    with tempfile.TemporaryDirectory() as tmp:
        step, glb = Path(tmp) / "fused.step", Path(tmp) / "fused.glb"
        gmsh.write(str(step))
        cascadio.step_to_glb(str(step), str(glb), tol_linear=tol_linear, tol_angular=0.5)
        scene = trimesh.load(str(glb), force="scene")
    gmsh.model.remove()
    mesh = trimesh.util.concatenate(scene.dump())
    mesh.merge_vertices()
    mesh.apply_scale(1000.0)  # GLB is in metres; the STL is written in millimetres
    path.write_bytes(trimesh.exchange.stl.export_stl(mesh))


def main(parts=PARTS, out: Path = HERE) -> None:
    """Write ``<part>.step`` and ``<part>_fused.stl`` for every part into ``out``."""
    import gmsh  # dev-only dependency

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.Verbosity", 1)
    try:
        for part in parts:
            write_step(gmsh, part, out / f"{part}.step")
            write_fused_stl(gmsh, part, out / f"{part}_fused.stl")
    finally:
        gmsh.finalize()


if __name__ == "__main__":
    main()
