"""Collision shapes exchanged between the spec, the workpiece and the collision world.

A :class:`Shape` is a plain, frozen description (no coal objects): the collision world turns it
into coal geometry. All lengths [m]; poses ``T_world_shape`` (4, 4) in the world frame, which is
the robot's ``base_link``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pipeline.geometry.arrays import readonly

ShapeKind = Literal["box", "sphere", "cylinder", "capsule", "halfspace", "mesh"]


@dataclass(frozen=True)
class Shape:
    """One obstacle or workpiece body.

    Attributes:
        name: unique, human-readable name used in collision diagnostics (e.g. ``"floor"``, ``"part"``).
        kind: ``box`` (size = full extents (3,)), ``sphere`` (radius), ``cylinder``/``capsule``
            (radius, length along local z, centred), ``halfspace`` (solid below the local xy plane,
            normal = local +z), ``mesh`` (vertices (V, 3) in the shape frame, faces (F, 3)).
        T_world_shape: pose of the shape frame in the world [m], (4, 4).
        size: box extents (3,) [m]; unused otherwise.
        radius: sphere/cylinder/capsule radius [m].
        length: cylinder/capsule length along local z [m].
        vertices: mesh vertices (V, 3) [m] in the shape frame.
        faces: mesh triangles (F, 3) int.
    """

    name: str
    kind: ShapeKind
    T_world_shape: np.ndarray = field(default_factory=lambda: np.eye(4))
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        T = readonly(self.T_world_shape, float)
        if T.shape != (4, 4):
            raise ValueError(
                f"pipeline.geometry.shapes.Shape {self.name}: T_world_shape must be (4, 4), got {T.shape}"
            )
        object.__setattr__(self, "T_world_shape", T)
        if self.kind == "mesh":
            if self.vertices is None or self.faces is None:
                raise ValueError(
                    f"pipeline.geometry.shapes.Shape {self.name}: a mesh needs vertices and faces"
                )
            v = readonly(self.vertices, float)
            f = readonly(self.faces, np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
                raise ValueError(
                    f"pipeline.geometry.shapes.Shape {self.name}: vertices (V, 3) and faces (F, 3) expected"
                )
            object.__setattr__(self, "vertices", v)
            object.__setattr__(self, "faces", f)


__all__ = ["Shape", "ShapeKind"]
