"""CAD part files in: STEP/STP, GLB/glTF, 3MF, OBJ, STL, PLY as named, watertight bodies in metres.

:func:`load_cad` reads a file with trimesh (STEP through ``cascadio``, OpenCASCADE's tessellator) and
returns a :class:`CadPart`: one :class:`CadBody` per scene node (STEP product, glTF node, 3MF object) or,
for a file holding one mesh (STL, single-mesh OBJ/PLY), one body per connected component.

Units. STEP, GLB/glTF and 3MF carry their units and come out in metres (cascadio converts STEP to metres:
a 100 mm cube is 0.1 m); ``scale`` may multiply them further. STL, OBJ and PLY have no units:
``units`` (``m`` or ``mm``) or ``scale`` (file number -> metres) is required.

Vertices are merged (``merge_vertices``: STEP tessellations come one face at a time) so a body is
watertight where the CAD solid was closed; ``watertight`` says whether it is. Every problem with the
file is one line (:class:`~pipeline.errors.SpecError`) naming the file, the problem and the valid
choices.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.cell.model import Solid
from pipeline.errors import SpecError
from pipeline.geometry.arrays import readonly

#: Suffixes :func:`load_cad` reads (lower case, without the dot) and whether the format has units.
CAD_SUFFIXES: dict[str, bool] = {
    "step": True,
    "stp": True,
    "glb": True,
    "gltf": True,
    "3mf": True,
    "obj": False,
    "stl": False,
    "ply": False,
}
#: Length units accepted for unit-less files, as metres per file unit.
UNITS: dict[str, float] = {"m": 1.0, "mm": 1e-3}

_VALID_FILES = "valid: a STEP/STP, GLB/glTF, 3MF, OBJ, STL or PLY file"


@dataclass(frozen=True)
class CadBody:
    """One body of a CAD part.

    Attributes:
        name: unique name made of ``[A-Za-z0-9_]`` (the node/product name, else ``body_<k>``).
        vertices: (V, 3) float64 [m], in the file's frame (scene transforms applied).
        faces: (F, 3) int64 triangles into ``vertices`` (counter-clockwise seen from outside for a
            watertight body: inverted solids are flipped).
        watertight: True when every edge has exactly two triangles with consistent winding.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    watertight: bool

    def __post_init__(self) -> None:
        v = readonly(np.reshape(self.vertices, (-1, 3)), float)
        f = readonly(np.reshape(self.faces, (-1, 3)), np.int64)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounds (2, 3) [m] (min, max)."""
        return np.stack([self.vertices.min(0), self.vertices.max(0)])


@dataclass(frozen=True)
class CadPart:
    """A CAD file's bodies in metres.

    Attributes:
        bodies: the bodies, in file order (STEP: product order; single-mesh files: component order).
        source: the file read.
        units: the file's length unit as used: ``mm``/``m``/``inch``/... (from a STEP header), ``m``
            (glTF, and STEP files without a unit declaration), the 3MF's declared unit, or
            the ``units`` argument for STL/OBJ/PLY (``scale`` when only a scale was given).
        scale: the ``scale`` argument (1.0 when not given): the factor applied on top of the units.
    """

    bodies: tuple[CadBody, ...]
    source: Path
    units: str
    scale: float = 1.0
    _by_name: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_name", {b.name: b for b in self.bodies})

    @property
    def names(self) -> tuple[str, ...]:
        """Body names, in body order."""
        return tuple(b.name for b in self.bodies)

    def body(self, name: str) -> CadBody:
        """The body called ``name``; SpecError naming the valid names otherwise."""
        try:
            return self._by_name[name]
        except KeyError:
            raise SpecError(f"{self.source}: no body '{name}' (valid: {', '.join(self.names)})") from None

    def moved(self, T) -> CadPart:
        """The part moved rigidly by T (4, 4) [m] (e.g. the spec's ``workpiece.pose``): new vertices."""
        T = np.asarray(T, dtype=float)
        bodies = tuple(
            CadBody(b.name, b.vertices @ T[:3, :3].T + T[:3, 3], b.faces, b.watertight) for b in self.bodies
        )
        return CadPart(bodies, self.source, self.units, self.scale)

    def to_solids(self, T_world_part=None, key: str = "workpiece.file") -> tuple[Solid, ...]:
        """The bodies as ``mesh`` :class:`~pipeline.cell.model.Solid` s placed at T_world_part (4, 4) [m].

        This is how ``workpiece: {file: PART.step, pose}`` becomes the cell's solids: ``build_workpiece``
        unites them and ``intersection: [a, b]`` seams name the bodies.
        """
        T = np.eye(4) if T_world_part is None else np.asarray(T_world_part, dtype=float)
        return tuple(
            Solid(
                b.name, "mesh", T, vertices=b.vertices, faces=b.faces, file=self.source, key=f"{key}:{b.name}"
            )
            for b in self.bodies
        )

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounds (2, 3) [m] of all bodies (min, max)."""
        b = np.stack([x.bounds for x in self.bodies])
        return np.stack([b[:, 0].min(0), b[:, 1].max(0)])


def sanitize_name(raw: str | None) -> str:
    """A node/product name as ``[A-Za-z0-9_]`` (runs of other characters -> ``_``); '' if nothing is left."""
    s = re.sub(r"[^A-Za-z0-9_]+", "_", str(raw or "")).strip("_")
    return re.sub(r"_+", "_", s)


def _unique(names: list[str]) -> list[str]:
    out, seen = [], set()
    for k, n in enumerate(names, 1):
        base = n or f"body_{k}"
        cand, j = base, 2
        while cand in seen:
            cand, j = f"{base}_{j}", j + 1
        seen.add(cand)
        out.append(cand)
    return out


_STEP_UNIT = re.compile(
    r"LENGTH_UNIT\s*\(\s*\)\s*NAMED_UNIT\s*\(\s*\*\s*\)\s*SI_UNIT\s*\(\s*([.A-Z$]+)\s*,\s*\.METRE\."
)
_STEP_PREFIX = {"$": "m", ".MILLI.": "mm", ".CENTI.": "cm", ".MICRO.": "um", ".KILO.": "km", ".DECI.": "dm"}


def _step_units(path: Path) -> str:
    """The length unit a STEP file declares (``mm``, ``m``, ``inch``, ...); ``m`` if none is found."""
    try:
        head = path.read_text(errors="replace")[:2_000_000]
    except OSError:
        return "m"
    m = _STEP_UNIT.search(head)
    if m:
        return _STEP_PREFIX.get(m.group(1), m.group(1).strip("."))
    if re.search(r"CONVERSION_BASED_UNIT\s*\(\s*'INCH'", head, re.I):
        return "inch"
    return "m"


def _natural(s: str) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(s))]


def _fail(path: Path, what: str, valid: str = _VALID_FILES) -> SpecError:
    return SpecError(f"{path}: {what} ({valid})")


def _mesh_body(name: str, mesh, factor: float) -> CadBody:
    """A trimesh mesh (already in the world frame of the file) as a body in metres."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.remove_unreferenced_vertices()
    watertight = bool(mesh.is_watertight and mesh.is_winding_consistent)
    F = np.asarray(mesh.faces, dtype=np.int64)
    if watertight and mesh.volume < 0:
        F = F[:, ::-1]
    return CadBody(name, np.asarray(mesh.vertices, dtype=float) * factor, F, watertight)


def load_cad(path, *, units: str | None = None, scale: float | None = None) -> CadPart:
    """Read a CAD part file as named bodies in metres.

    Args:
        path: a ``.step``/``.stp``, ``.glb``/``.gltf``, ``.3mf``, ``.obj``, ``.stl`` or ``.ply`` file.
        units: ``m`` or ``mm``: the length unit of a unit-less file (STL/OBJ/PLY). Refused for formats
            that carry their units (use ``scale`` there).
        scale: a factor > 0: STL/OBJ/PLY without ``units``: file number -> metres; otherwise applied
            on top of the units (e.g. a mirrored-size variant).

    Returns:
        The :class:`CadPart` (bodies in file order, unique sanitized names).

    Raises:
        SpecError: missing/unreadable/empty file, unknown suffix, missing or invalid units/scale.
    """
    import trimesh

    p = Path(path)
    suffix = p.suffix.lower().lstrip(".")
    if suffix not in CAD_SUFFIXES:
        raise _fail(p, f"unknown CAD file type '.{suffix}'" if suffix else "no file suffix")
    if not p.is_file():
        raise _fail(p, "file not found" if not p.exists() else "not a file")
    has_units = CAD_SUFFIXES[suffix]
    if scale is not None and (not np.isfinite(scale) or scale <= 0):
        raise _fail(p, f"scale {scale} is not a positive number", "valid: a factor > 0")
    if units is not None and units not in UNITS:
        raise _fail(p, f"unknown units '{units}'", f"valid: {', '.join(UNITS)}")
    if has_units and units is not None:
        raise _fail(
            p,
            f".{suffix} files carry their own units, units '{units}' refused",
            "valid: no units; scale for an extra factor",
        )
    if not has_units and units is None and scale is None:
        raise _fail(p, f".{suffix} files have no units", "valid: units m or mm, or a scale to metres")
    if has_units:
        used = _step_units(p) if suffix in ("step", "stp") else "m"
    else:
        used = units if units is not None else "scale"
    factor = (UNITS[units] if units is not None else 1.0) * (1.0 if scale is None else float(scale))
    if p.stat().st_size == 0:
        raise _fail(p, "empty file")
    try:
        loaded = trimesh.load(str(p), force="scene" if has_units else None)
    except Exception as e:  # noqa: BLE001 - any reader failure is a bad input file
        if suffix in ("step", "stp"):
            msg = "OpenCASCADE (cascadio) could not translate it"
        else:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise _fail(p, f"cannot be read as .{suffix} ({msg})") from None

    bodies: list[tuple[str, object]] = []
    if isinstance(loaded, trimesh.Scene):
        if suffix == "3mf":  # 3MF declares its unit (default millimetre); trimesh keeps the numbers
            u = str(loaded.units or "millimeter").lower()
            used = {"millimeter": "mm", "meter": "m", "centimeter": "cm", "inch": "inch"}.get(u, u)
            if u not in ("m", "meter", "meters"):
                loaded = loaded.convert_units("m", guess=False)
        nodes = sorted(loaded.graph.nodes_geometry, key=_natural)
        for n in nodes:
            T, g = loaded.graph[n]
            geom = loaded.geometry.get(g)
            if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
                continue
            mesh = geom.copy()
            mesh.apply_transform(T)
            label = n if not re.fullmatch(r"[0-9]*", str(n)) else g
            if re.fullmatch(r"Open CASCADE STEP translator.*|geometry_\d+|mesh\d*", str(label)):
                label = ""
            bodies.append((sanitize_name(label), mesh))
        if not has_units and len(bodies) == 1:
            loaded = bodies[0][1]
            bodies = []
    if isinstance(loaded, trimesh.Trimesh):
        if len(loaded.faces) == 0:
            raise _fail(p, "no triangles in the file (empty mesh)", "valid: a mesh with triangles")
        m = loaded.copy()
        m.merge_vertices()
        parts = _components(m)
        parts = sorted(parts, key=lambda c: tuple(np.round(c.vertices.min(0), 9)))
        bodies = [("", c) for c in parts]
    if not bodies:
        raise _fail(p, "no triangles in the file (empty mesh)", "valid: a mesh with triangles")
    names = _unique([b[0] for b in bodies])
    out = tuple(_mesh_body(nm, mesh, factor) for nm, (_, mesh) in zip(names, bodies, strict=True))
    return CadPart(out, p, used, 1.0 if scale is None else float(scale))


def _components(m):
    """The connected components of the ``trimesh.Trimesh`` ``m`` (faces sharing an edge), as meshes.

    trimesh's ``split`` needs a graph engine (networkx or scipy), neither a runtime dependency here:
    labels are propagated over shared edges (minimum label, then pointer jumping) until stable.
    """
    F = np.asarray(m.faces, dtype=np.int64)
    if not len(F):
        return []
    e = np.sort(F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    face = np.repeat(np.arange(len(F)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, face = e[order], face[order]
    same = np.all(e[1:] == e[:-1], axis=1)
    a, b = face[:-1][same], face[1:][same]  # face pairs sharing an edge
    label = np.arange(len(F))
    while True:
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, low)
        np.minimum.at(new, b, low)
        new = new[new]  # pointer jumping
        if np.array_equal(new, label):
            break
        label = new
    _, comp = np.unique(label, return_inverse=True)
    return [m.submesh([np.flatnonzero(comp == k)], append=True) for k in range(comp.max() + 1)]


__all__ = ["CAD_SUFFIXES", "UNITS", "CadBody", "CadPart", "load_cad", "sanitize_name"]
