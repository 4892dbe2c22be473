"""The workpiece: the union of a cell's solids as one manifold3d mesh, with per-solid provenance.

Each solid is meshed (primitives with the cell's faceting tolerance), placed in the world frame and
marked ``as_original()`` before the union, so every triangle of the result knows which solid it
came from (``tri_solid``). Seams between two solids are then the edges whose two triangles come from
different solids (see :mod:`pipeline.seams.extract`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import manifold3d as m3d
import numpy as np

from pipeline.cell.model import Cell, Solid
from pipeline.errors import MeshError, SpecError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.shapes import Shape


@dataclass(frozen=True)
class Workpiece:
    """The united workpiece in the world frame.

    Attributes:
        vertices: mesh vertices (V, 3) [m], world frame.
        faces: triangles (F, 3) int, outward (counter-clockwise) orientation.
        tri_solid: for each triangle the index (F,) into ``solid_names`` of the solid it comes from.
        solid_names: names of the cell's solids, in spec order.
        original_ids: manifold3d original ID of each solid (same order).
        manifold: the manifold3d union (for ray casts, slicing, ...); not compared.
    """

    vertices: np.ndarray
    faces: np.ndarray
    tri_solid: np.ndarray
    solid_names: tuple[str, ...]
    original_ids: tuple[int, ...]
    manifold: m3d.Manifold | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        v = readonly(np.reshape(self.vertices, (-1, 3)), float)
        f = readonly(np.reshape(self.faces, (-1, 3)), np.int64)
        ts = readonly(np.reshape(self.tri_solid, -1), np.int64)
        if ts.shape[0] != f.shape[0]:
            raise ValueError("pipeline.cell.workpiece.Workpiece: tri_solid must have one entry per face")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "tri_solid", ts)

    @property
    def is_empty(self) -> bool:
        """True when the cell has no solids (e.g. a paper-style waypoint path)."""
        return self.faces.shape[0] == 0

    @property
    def shape(self) -> Shape | None:
        """The workpiece as a collision ``Shape`` (kind ``mesh``, name ``part``, world); None if empty."""
        if self.is_empty:
            return None
        return Shape(name="part", kind="mesh", vertices=self.vertices, faces=self.faces)

    @property
    def shapes(self) -> tuple[Shape, ...]:
        """``(shape,)`` or ``()`` when empty: convenient as ``cell.obstacles + workpiece.shapes``."""
        s = self.shape
        return () if s is None else (s,)

    def solid_index(self, name: str) -> int:
        """Index of the solid called ``name`` in ``solid_names``."""
        return self.solid_names.index(name)

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounds (2, 3) [m] (min, max); zeros if empty."""
        if self.is_empty:
            return np.zeros((2, 3))
        return np.stack([self.vertices.min(0), self.vertices.max(0)])


def _affine(T: np.ndarray) -> list[list[float]]:
    return [list(map(float, row)) for row in T[:3, :4]]


def solid_manifold(solid: Solid, source=None) -> m3d.Manifold:
    """A solid as a manifold3d ``Manifold`` in the world frame (not yet ``as_original``).

    Args:
        solid: the solid (SI, placed).
        source: the spec file, for error messages.

    Raises:
        MeshError: a mesh solid that manifold3d does not accept as a closed oriented 2-manifold.
    """
    if solid.kind == "cylinder":
        man = m3d.Manifold.cylinder(solid.length, solid.radius, solid.radius, solid.segments, True)
    elif solid.kind == "sphere":
        man = m3d.Manifold.sphere(solid.radius, solid.segments)
    elif solid.kind == "box":
        man = m3d.Manifold.cube(tuple(solid.size), True)
    else:
        mesh = m3d.Mesh64(
            vert_properties=np.array(solid.vertices, dtype=np.float64, order="C"),
            tri_verts=np.array(solid.faces, dtype=np.uint64, order="C"),
        )
        man = m3d.Manifold(mesh)
        if man.status() != m3d.Error.NoError or man.is_empty():
            raise MeshError(
                f"{source}: {solid.key}.mesh.file: mesh {solid.file} is not a closed oriented 2-manifold "
                f"(manifold3d: {man.status().name})"
            )
    return man.transform(_affine(solid.T_world_solid))


def build_workpiece(cell: Cell) -> Workpiece:
    """Unite the cell's solids (manifold3d) keeping per-solid provenance.

    Args:
        cell: the validated cell.

    Returns:
        The :class:`Workpiece` (world frame); empty when the cell has no solids.

    Raises:
        MeshError: a mesh solid is not a valid closed manifold.
        SpecError: the union is empty or fails.
    """
    names = tuple(s.name for s in cell.solids)
    if not cell.solids:
        return Workpiece(np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros(0, np.int64), (), ())
    mans = [solid_manifold(s, cell.source).as_original() for s in cell.solids]
    ids = tuple(int(mm.original_id()) for mm in mans)
    union = mans[0] if len(mans) == 1 else m3d.Manifold.batch_boolean(mans, m3d.OpType.Add)
    if union.status() != m3d.Error.NoError or union.is_empty():
        raise SpecError(
            f"{cell.source}: workpiece.solids: the union of the solids failed ({union.status().name})"
        )
    mesh = union.to_mesh64()
    V = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
    mf, mt = np.asarray(mesh.merge_from_vert), np.asarray(mesh.merge_to_vert)
    if mf.size:  # property seams: weld to a single vertex per position
        remap = np.arange(len(V))
        remap[mf] = mt
        F = remap[F]
    run_index = np.asarray(mesh.run_index, dtype=np.int64) // 3
    run_orig = np.asarray(mesh.run_original_id, dtype=np.int64)
    id_to_solid = {oid: i for i, oid in enumerate(ids)}
    tri_solid = np.full(len(F), -1, dtype=np.int64)
    for k, oid in enumerate(run_orig):
        tri_solid[run_index[k] : run_index[k + 1]] = id_to_solid.get(int(oid), -1)
    return Workpiece(V, F, tri_solid, names, ids, union)


def solid_meshes(cell: Cell) -> tuple[Shape, ...]:
    """Each solid of the cell as its own closed mesh (world frame, the union's faceting), named as it."""
    out = []
    for solid in cell.solids:
        mesh = solid_manifold(solid, cell.source).to_mesh64()
        V = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
        F = np.asarray(mesh.tri_verts, dtype=np.int64)
        out.append(Shape(name=solid.name, kind="mesh", vertices=V, faces=F))
    return tuple(out)


__all__ = ["Workpiece", "build_workpiece", "solid_manifold", "solid_meshes"]
