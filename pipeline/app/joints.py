"""``seamplan seams``: the weld joints found automatically in a CAD part or a spec's workpiece.

A CAD file (STEP/STP, GLB/glTF, 3MF, OBJ, STL, PLY: :func:`pipeline.cell.cad.load_cad`) or a spec
(its workpiece solids, primitives and meshes, placed in the world) goes through
:func:`pipeline.seams.detect.detect_joints`; the result is one row per seam (name, kind, bodies,
length, closed, corners) for the console, a JSON document, and optionally a picture of the part with
the seams labelled. Nothing here plans: the seams are not yet usable as ``seams: auto`` in a spec.

Units: lengths in the JSON are metres, angles degrees (``corner_angles``: interior angles, 180 =
straight), as in the console table (mm there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.cell.cad import load_cad
from pipeline.cell.load import load_spec
from pipeline.errors import SpecError
from pipeline.io.atomic import write_atomic
from pipeline.seams.detect import DetectedSeam, MeshBody, detect_joints, solid_bodies

SPEC_SUFFIXES = (".yaml", ".yml")


@dataclass(frozen=True)
class PartJoints:
    """The detected joints of one part.

    Attributes:
        source: the CAD file or spec it came from.
        bodies: the body names, in order.
        seams: the detected seams (:class:`~pipeline.seams.detect.DetectedSeam`), in detection order.
        meshes: the bodies' meshes ``(name, vertices (V, 3) [m], faces (F, 3))`` (for the picture).
    """

    source: Path
    bodies: tuple[str, ...]
    seams: tuple[DetectedSeam, ...]
    meshes: tuple[MeshBody, ...]

    def to_dict(self) -> dict:
        """The ``--json`` document: ``{"file", "bodies", "seams": [{name, kind, bodies, ...}]}``."""
        return {
            "file": str(self.source),
            "bodies": list(self.bodies),
            "seams": [
                {
                    "name": s.name,
                    "kind": s.kind,
                    "bodies": list(s.bodies),
                    "source": s.source,
                    "length": float(s.length),
                    "closed": bool(s.closed),
                    "points": int(len(s.points)),
                    "corner_angles": [round(math.degrees(a), 3) for a in s.corner_angles],
                    "start": [float(x) for x in s.points[0]],
                }
                for s in self.seams
            ],
        }


def _spec_bodies(path: Path) -> tuple[MeshBody, ...]:
    """The spec's workpiece solids as meshes in the world frame (primitives meshed as the planner does)."""
    bodies = solid_bodies(load_spec(path).solids, path)
    if not bodies:
        raise SpecError(f"{path}: workpiece: the spec has no workpiece solids to find joints in")
    return bodies


def find_joints(
    path: str | Path,
    *,
    units: str | None = None,
    scale: float | None = None,
    min_length: float = 0.010,
    corner_angle: float = math.radians(45.0),
    between: Sequence[str] | None = None,
) -> PartJoints:
    """Detect the weld joints of a CAD file or of a spec's workpiece.

    Args:
        path: a CAD file (STEP/STP, GLB/glTF, 3MF, OBJ, STL, PLY) or a spec (``.yaml``).
        units: the file's length unit for STL/OBJ/PLY (``m`` or ``mm``); not for STEP/GLB/3MF.
        scale: file numbers to metres (instead of ``units``).
        min_length: shorter seams are dropped [m].
        corner_angle: a seam is split where its interior angle is below this [rad].
        between: only seams between these two bodies.

    Raises:
        SpecError: unreadable file, missing units, bad spec (one line).
    """
    path = Path(path)
    if path.suffix.lower() in SPEC_SUFFIXES:
        if units is not None or scale is not None:
            raise SpecError(f"{path}: --units/--scale are for CAD files; a spec says its own units")
        bodies = _spec_bodies(path)
    else:
        part = load_cad(path, units=units, scale=scale)
        bodies = tuple(MeshBody(b.name, b.vertices, b.faces) for b in part.bodies)
    names = tuple(b.name for b in bodies)
    pair = None
    if between is not None:
        if len(between) != 2 or any(n not in names for n in between):
            raise SpecError(f"{path}: --between needs two body names (valid: {', '.join(names)})")
        pair = (between[0], between[1])
    seams = detect_joints(bodies, min_length=min_length, corner_angle=corner_angle, between=pair)
    return PartJoints(path, names, seams, bodies)


def write_joints_png(joints: PartJoints, out: str | Path) -> Path:
    """A 3D picture of the part (bodies translucent) with every detected seam drawn and labelled."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6), dpi=110)
    ax = fig.add_subplot(projection="3d")
    for b in joints.meshes:
        v, f = b.vertices, b.faces
        ax.plot_trisurf(v[:, 0], v[:, 1], v[:, 2], triangles=f, color=(0.6, 0.6, 0.65, 0.18), linewidth=0)
    for k, s in enumerate(joints.seams):
        P = np.vstack([s.points, s.points[:1]]) if s.closed else s.points
        line = ax.plot(P[:, 0], P[:, 1], P[:, 2], linewidth=2.5)[0]
        mid = s.points[len(s.points) // 2]
        ax.text(*mid, f" {k}: {s.name}", color=line.get_color(), fontsize=7)
    allp = np.vstack([b.vertices for b in joints.meshes])
    lo, hi = allp.min(0), allp.max(0)
    c, r = 0.5 * (lo + hi), 0.5 * float((hi - lo).max())
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    n = len(joints.seams)
    ax.set_title(f"{joints.source.name}: {n} seam{'' if n == 1 else 's'}", fontsize=9)
    return write_atomic(out, lambda fh: fig.savefig(fh, format="png"))


__all__ = ["PartJoints", "find_joints", "write_joints_png"]
