"""The validated cell in SI (m, rad, s), world frame: frozen dataclasses the other stages see.

Defaults live here once, as the dataclass defaults; :data:`DEFAULTS` is derived from them (spec keys
to SI values, documented in docs/spec.md).
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np

from pipeline.geometry.arrays import readonly
from pipeline.geometry.shapes import Shape

LENGTH_UNITS: dict[str, float] = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "in": 0.0254}
ANGLE_UNITS: dict[str, float] = {"rad": 1.0, "deg": math.pi / 180.0}

#: Largest / smallest plausible workpiece extent [m]; outside this the units are probably wrong.
MAX_PART_SIZE = 10.0
MIN_PART_SIZE = 1e-3

#: Plausible ranges [SI] of process/planner/output numbers: legal outside them, but almost surely a unit
#: mistake (``travel_speed: 8`` with ``units: {length: m}`` is 8 m/s). Spec key -> (low, high, SI unit).
#: Documented in docs/spec.md ("Plausibility bounds").
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "process.travel_speed": (0.5e-3, 0.1, "m/s"),  # 0.5 to 100 mm/s
    "process.spacing": (1e-6, 0.05, "m"),  # 0.001 to 50 mm
    "process.path_acc": (1e-3, 50.0, "m/s^2"),  # 1 mm/s^2 to ~5 g
    "process.path_jerk": (1e-3, 1e4, "m/s^3"),
    "planner.eps_cont": (0.005, 0.5, "rad"),  # 0.29 to 28.6 deg
    "output.rate": (10.0, 1000.0, "Hz"),  # UR: 125 Hz (CB3), 500 Hz (e-series)
}

TOOL_FLANGE = "flange"


@dataclass(frozen=True)
class Solid:
    """One workpiece solid, SI, placed in the world.

    Attributes:
        name: unique name within the workpiece (used by seams).
        kind: ``cylinder`` (axis = local z, centred), ``box`` (centred), ``sphere`` or ``mesh``.
        T_world_solid: pose of the solid frame in the world [m], (4, 4) (= T_world_part @ T_part_solid).
        size: box full extents (3,) [m]; zeros otherwise.
        radius: cylinder/sphere radius [m].
        length: cylinder length along local z [m].
        segments: circular segments used to mesh a cylinder/sphere (0 for box/mesh).
        vertices: mesh vertices (V, 3) [m] in the solid frame (scaled); None unless kind == mesh.
        faces: mesh triangles (F, 3) int; None unless kind == mesh.
        file: the mesh file (resolved) or None.
        key: key path in the spec, e.g. ``workpiece.solids[1]`` (for error messages).
    """

    name: str
    kind: Literal["cylinder", "box", "sphere", "mesh"]
    T_world_solid: np.ndarray
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    segments: int = 0
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    file: Path | None = None
    key: str = ""

    def __post_init__(self) -> None:
        T = readonly(self.T_world_solid, float)
        if T.shape != (4, 4):
            raise ValueError(f"pipeline.cell.model.Solid {self.name}: T_world_solid must be (4, 4)")
        object.__setattr__(self, "T_world_solid", T)
        if self.vertices is not None:
            object.__setattr__(self, "vertices", readonly(self.vertices, float))
            object.__setattr__(self, "faces", readonly(self.faces, np.int64))


@dataclass(frozen=True)
class AutoJoints:
    """Options of an ``auto`` seam (pipeline.seams.detect.detect_joints), SI.

    Attributes:
        kinds: joint kinds to keep (None: all), e.g. ``("fillet", "saddle")``.
        sources: ``contact``, ``intersection``, ``crease`` (None: all).
        min_length: shorter seams are dropped [m].
        corner_angle: a seam is split where its interior angle is below this [rad].
    """

    kinds: tuple[str, ...] | None = None
    sources: tuple[str, ...] | None = None
    min_length: float = 0.010
    corner_angle: float = math.radians(45.0)


@dataclass(frozen=True)
class SeamSpec:
    """One seam as declared in the spec (geometry still to be extracted), SI, world frame.

    Attributes:
        name: seam name; pieces of one spec seam get ``name#1``, ``name#2``, ... .
        kind: ``intersection`` (two solids meet), ``surface`` (plane section of one solid's surface)
            or ``waypoints`` (paper-style TCP poses, taken as given).
        solids: the solid names involved (2 for intersection, 1 for surface, 0 for waypoints).
        plane_point: a point of the section plane [m] (3,) world; surface seams only.
        plane_normal: unit normal of the section plane (3,) world; surface seams only.
        Ts_world_waypoint: waypoint TCP poses (K, 4, 4) [m] world; waypoint seams only.
        interpolate: ``cubic`` or ``linear`` position interpolation of waypoints.
        samples: number of samples uniform in the curve parameter (paper); None: by arc length.
        start: user start point [m] (3,) world, or None (default rule, see docs/spec.md).
        direction: user travel direction (3,) world unit vector, or None.
        clip: half-spaces ((point (3,) [m], unit normal (3,)), ...) world; the seam keeps the part with
            (p - point) . normal >= 0 in all of them.
        key: key path in the spec, e.g. ``seams[0]``.
        auto: the detection options of an ``auto`` seam (kind ``auto``: the joints found automatically;
            ``solids`` then holds the ``between`` pair or is empty).
    """

    name: str
    kind: Literal["intersection", "surface", "waypoints", "auto"]
    solids: tuple[str, ...] = ()
    plane_point: np.ndarray | None = None
    plane_normal: np.ndarray | None = None
    Ts_world_waypoint: np.ndarray | None = None
    interpolate: Literal["cubic", "linear"] = "cubic"
    samples: int | None = None
    start: np.ndarray | None = None
    direction: np.ndarray | None = None
    clip: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    key: str = ""
    auto: AutoJoints | None = None

    def __post_init__(self) -> None:
        for k in ("plane_point", "plane_normal", "Ts_world_waypoint", "start", "direction"):
            v = getattr(self, k)
            if v is not None:
                object.__setattr__(self, k, readonly(v, float))
        object.__setattr__(
            self, "clip", tuple((readonly(p, float), readonly(n, float)) for p, n in self.clip)
        )


@dataclass(frozen=True)
class Process:
    """Welding process parameters, SI.

    Attributes:
        travel_speed: TCP speed along the seam while welding [m/s].
        work_angle: rotation of the torch about x_tcp from the normal bisector [rad].
        travel_angle: rotation about y_tcp, push positive [rad].
        standoff: extra distance [m] of the TCP back along -z_tcp from the joint, for non-contact
            tools (scanner, camera); 0 for a welding torch, whose TCP (wire tip) is on the joint.
        spacing: arc-length spacing of seam waypoints (upper bound) [m].
        path_acc: TCP acceleration limit along the seam [m/s^2] (start/stop ramps).
        path_jerk: TCP jerk limit along the seam [m/s^3].
        path_tolerance: allowed TCP position deviation from the seam while welding [m] (verify).
        angle_tolerance: allowed TCP orientation deviation while welding [rad] (verify).
        overlap: closed seams only: the last track continues past s = length by this arc length [m],
            re-welding the start (planned as real waypoints, s beyond length wrapping around); open
            seams ignore it.
        air_speed_scale: fraction (0, 1] of the robot's joint velocity, acceleration and jerk limits
            that every motion off the seam uses (lift-off, transfer, landing, the approach from home
            and the return); tracks (welding) use the full limits.
        pivot_speed: angular speed [rad/s] of the torch frame while it turns about a sharp corner of a
            seam, the TCP staying on the corner (spec: angle units per second).
        work_angle_tolerance: half-width [rad] of the work-angle window: the planner may weld at any
            work angle in ``work_angle ± work_angle_tolerance`` (sampled at ``planner.angle_step``).
        travel_angle_tolerance: half-width [rad] of the travel-angle window around ``travel_angle``.
        max_angle_rate: largest angular speed [rad/s] of the torch's orientation change while welding
            inside the windows (and of a tool-spin change); spec: angle units per second.
    """

    travel_speed: float = 0.01
    work_angle: float = 0.0
    travel_angle: float = 0.0
    standoff: float = 0.0
    spacing: float = 0.001
    path_acc: float = 0.5
    path_jerk: float = 5.0
    path_tolerance: float = 5e-4
    angle_tolerance: float = 0.5 * math.pi / 180
    overlap: float = 0.0
    air_speed_scale: float = 0.5
    pivot_speed: float = math.radians(60.0)
    work_angle_tolerance: float = 0.0
    travel_angle_tolerance: float = 0.0
    max_angle_rate: float = math.radians(60.0)


@dataclass(frozen=True)
class Planner:
    """Planner parameters, SI.

    Attributes:
        eps_cont: continuity threshold on max_j |dq_j| between consecutive waypoints [rad].
        eps_sing: minimum manipulability sqrt(det(J J^T)) (SI Jacobian).
        tool_spin: free spin about z_tcp as (min, max, step) [rad], or None (no spin).
        seed: seed of every random choice (OMPL, baselines).
        clearance: lift-off distance along -z_tcp before/after a bridge [m].
        margin: collision margin [m].
        bridge_time: planning time budget per bridge [s].
        home: optional home configuration (6,) [rad].
        order: the weld sequence: ``optimize`` (order, directions and loop starts for the least
            estimated cycle time), ``given`` (the spec's seam order and orientations) or a tuple of
            seam / piece names (that order; directions and loop starts optimised).
        angle_step: sampling step [rad] of the work/travel angle windows
            (``process.work_angle_tolerance``, ``process.travel_angle_tolerance``).
        angle_weight: weight [1/rad] of the torch-angle penalty in the second cost: every second welded
            at a deviation θ [rad] from the nominal work/travel angles costs ``angle_weight·θ`` seconds,
            every radian the orientation turns along a track ``angle_weight`` seconds.
    """

    eps_cont: float = 0.1
    eps_sing: float = 0.005
    tool_spin: tuple[float, float, float] | None = None
    seed: int = 0
    clearance: float = 0.03
    margin: float = 0.0
    bridge_time: float = 5.0
    home: np.ndarray | None = None
    order: str | tuple[str, ...] = "optimize"
    angle_step: float = math.radians(5.0)
    angle_weight: float = 1.0

    def __post_init__(self) -> None:
        if self.home is not None:
            object.__setattr__(self, "home", readonly(self.home, float))


@dataclass(frozen=True)
class Output:
    """Output parameters.

    Attributes:
        rate: trajectory sample rate [Hz]; None = the robot's controller rate.
    """

    rate: float | None = None


@dataclass(frozen=True)
class Cell:
    """A validated work cell, everything SI and in the world frame (= robot ``base_link``).

    Attributes:
        name: cell name (spec ``name`` or the file stem).
        source: the spec file (resolved).
        robot: a bundled robot name (str) or a resolved path to a robot.yaml / robot folder.
        tool: a bundled tool name (str, ``flange`` = bare tool0) or a resolved path to a tool yaml.
        T_world_part: workpiece pose (4, 4) [m].
        solids: workpiece solids (may be empty for a paper-style path).
        seams: seam declarations, in spec order.
        process: welding process parameters.
        obstacles: obstacle shapes in the world frame (floor = ``halfspace``), SI.
        planner: planner parameters.
        output: output parameters.
        tolerance: faceting bound used to mesh primitives [m].
        units: the units the spec was written in, e.g. ``{"length": "mm", "angle": "deg"}``.
    """

    name: str
    source: Path
    robot: str | Path
    tool: str | Path
    T_world_part: np.ndarray
    solids: tuple[Solid, ...]
    seams: tuple[SeamSpec, ...]
    process: Process
    obstacles: tuple[Shape, ...]
    planner: Planner
    output: Output
    tolerance: float = 5e-5
    units: dict[str, str] = field(default_factory=lambda: {"length": "m", "angle": "rad"})

    def __post_init__(self) -> None:
        T = readonly(self.T_world_part, float)
        if T.shape != (4, 4):
            raise ValueError("pipeline.cell.model.Cell: T_world_part must be (4, 4)")
        object.__setattr__(self, "T_world_part", T)

    def solid(self, name: str) -> Solid:
        """The solid called ``name`` (KeyError if none)."""
        for s in self.solids:
            if s.name == name:
                return s
        raise KeyError(name)


def _defaults(section: str, cls: type) -> dict[str, Any]:
    return {f"{section}.{f.name}": f.default for f in fields(cls) if f.default is not MISSING}


#: SI defaults of the optional spec keys, derived from the dataclass defaults above (their one home):
#: ``process.*`` (:class:`Process`), ``planner.*`` (:class:`Planner`), ``workpiece.tolerance`` and
#: ``waypoints.samples`` (:class:`Cell`, :class:`SeamSpec`). Documented in docs/spec.md.
DEFAULTS: dict[str, Any] = {
    **_defaults("process", Process),
    **{
        k: v
        for k, v in _defaults("planner", Planner).items()
        if k not in ("planner.tool_spin", "planner.home")
    },
    "workpiece.tolerance": next(f.default for f in fields(Cell) if f.name == "tolerance"),
    "waypoints.samples": next(f.default for f in fields(SeamSpec) if f.name == "samples"),
}


__all__ = [
    "ANGLE_UNITS",
    "DEFAULTS",
    "LENGTH_UNITS",
    "MAX_PART_SIZE",
    "PLAUSIBLE",
    "MIN_PART_SIZE",
    "TOOL_FLANGE",
    "Cell",
    "Output",
    "Planner",
    "Process",
    "SeamSpec",
    "Solid",
]
