"""Cell spec files (YAML): validation with pydantic, then one conversion to SI frozen dataclasses.

``load_spec(path) -> Cell`` is the only entry point. The YAML is validated by pydantic v2 models
(``extra='forbid'``: unknown keys are errors with a "did you mean"), then every length and angle is
converted ONCE to SI (m, rad) into frozen dataclasses whose arrays are read-only. Every problem is
raised as a one-line :class:`~pipeline.errors.SpecError`::

    <file>: <key.path>: <problem> (valid: ...) [line N]

Mesh files are loaded here (fail fast): a missing file is a ``SpecError``; an unreadable, empty or
(for workpiece solids) non-watertight mesh is a :class:`~pipeline.errors.MeshError` naming the spec
file, the key path and the mesh file. Every key, unit and default is documented in ``docs/spec.md``.
"""

from __future__ import annotations

import difflib
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from pipeline.errors import MeshError, SpecError
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import make_T, pose_xyz_rpy
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir

LENGTH_UNITS: dict[str, float] = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "in": 0.0254}
ANGLE_UNITS: dict[str, float] = {"rad": 1.0, "deg": math.pi / 180.0}

#: Largest / smallest plausible workpiece extent [m]; outside this the units are probably wrong.
MAX_PART_SIZE = 10.0
MIN_PART_SIZE = 1e-3

#: SI defaults of the optional ``process`` / ``planner`` / ``workpiece`` keys (documented in docs/spec.md).
DEFAULTS: dict[str, float | int | None] = {
    "process.travel_speed": 0.01,  # [m/s]
    "process.work_angle": 0.0,  # [rad]
    "process.travel_angle": 0.0,  # [rad]
    "process.standoff": 0.0,  # [m]
    "process.spacing": 0.001,  # [m]
    "process.path_acc": 0.5,  # [m/s^2] TCP acceleration along the seam (start/stop ramps)
    "process.path_jerk": 5.0,  # [m/s^3] TCP jerk along the seam
    "process.path_tolerance": 5e-4,  # [m] allowed TCP position deviation from the seam while welding
    "process.angle_tolerance": 0.5 * math.pi / 180,  # [rad] allowed torch-axis/orientation deviation
    "planner.eps_cont": 0.1,  # [rad]
    "planner.eps_sing": 0.005,  # manipulability sqrt(det(J J^T)), SI Jacobian
    "planner.seed": 0,
    "planner.clearance": 0.03,  # [m] lift-off along -z_tcp before a bridge
    "planner.margin": 0.0,  # [m] collision margin
    "planner.bridge_time": 5.0,  # [s] planning budget per bridge
    "workpiece.tolerance": 5e-5,  # [m] faceting bound of primitive meshes (sagitta)
    "waypoints.samples": None,  # None: resample by arc length at process.spacing
}

TOOL_FLANGE = "flange"

# ----------------------------------------------------------------------------------------------
# pydantic models (spec units, as written by the user)
# ----------------------------------------------------------------------------------------------

Fin = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Pos = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0)]
NonNeg = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0)]
Vec3 = Annotated[list[Fin], Field(min_length=3, max_length=3)]
PosVec3 = Annotated[list[Pos], Field(min_length=3, max_length=3)]
Name = Annotated[str, Field(strict=True, min_length=1, pattern=r"^[^#\s]+$")]
Segments = Annotated[int, Field(strict=True, ge=8, le=4096)]


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _exactly_one(model: BaseModel, kinds: tuple[str, ...], what: str) -> None:
    given = [k for k in kinds if getattr(model, k) is not None]
    if len(given) != 1:
        got = "none" if not given else ", ".join(given)
        raise ValueError(f"{what} needs exactly one of {', '.join(kinds)} (got {got})")


class UnitsM(_M):
    length: Literal["m", "cm", "mm", "in"] = "m"
    angle: Literal["rad", "deg"] = "rad"


class PoseM(_M):
    xyz: Vec3 = [0.0, 0.0, 0.0]
    rpy: Vec3 = [0.0, 0.0, 0.0]


class CylinderM(_M):
    radius: Pos
    length: Pos
    center: Vec3 = [0.0, 0.0, 0.0]
    axis: Vec3 = [0.0, 0.0, 1.0]
    segments: Segments | None = None


class BoxM(_M):
    size: PosVec3
    center: Vec3 = [0.0, 0.0, 0.0]
    rpy: Vec3 = [0.0, 0.0, 0.0]


class SphereM(_M):
    radius: Pos
    center: Vec3 = [0.0, 0.0, 0.0]
    segments: Segments | None = None


class MeshM(_M):
    file: Annotated[str, Field(strict=True, min_length=1)]
    pose: PoseM = PoseM()
    scale: Pos = 1.0


_SOLID_KINDS = ("cylinder", "box", "sphere", "mesh")


class SolidM(_M):
    name: Name
    cylinder: CylinderM | None = None
    box: BoxM | None = None
    sphere: SphereM | None = None
    mesh: MeshM | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> SolidM:
        _exactly_one(self, _SOLID_KINDS, "a solid")
        return self


class WorkpieceM(_M):
    pose: PoseM = PoseM()
    solids: Annotated[list[SolidM], Field(min_length=1)]
    tolerance: Pos | None = None


class PlaneM(_M):
    point: Vec3
    normal: Vec3


class WaypointM(_M):
    xyz: Vec3
    rpy: Vec3 = [0.0, 0.0, 0.0]


_SEAM_KINDS = ("intersection", "on_surface", "waypoints")


class SeamM(_M):
    name: Name
    intersection: Annotated[list[Name], Field(min_length=2, max_length=2)] | None = None
    on_surface: Name | None = None
    plane: PlaneM | None = None
    waypoints: Annotated[list[WaypointM], Field(min_length=2)] | None = None
    interpolate: Literal["cubic", "linear"] | None = None
    samples: Annotated[int, Field(strict=True, ge=2, le=1_000_000)] | None = None
    frame: Literal["world", "part"] | None = None
    start: Vec3 | None = None
    direction: Vec3 | None = None
    clip: list[PlaneM] | None = None

    @field_validator("clip", mode="before")
    @classmethod
    def _clip_list(cls, v: Any) -> Any:
        return [v] if isinstance(v, dict) else v

    @model_validator(mode="after")
    def _consistent(self) -> SeamM:
        _exactly_one(self, _SEAM_KINDS, "a seam")
        if self.on_surface is not None and self.plane is None:
            raise ValueError("an on_surface seam needs a plane: {point, normal}")
        if self.on_surface is None and self.plane is not None:
            raise ValueError("plane is only used with on_surface")
        if self.waypoints is None:
            for k in ("interpolate", "samples", "frame"):
                if getattr(self, k) is not None:
                    raise ValueError(f"{k} is only used with waypoints")
        else:
            for k in ("start", "direction", "clip"):
                if getattr(self, k) is not None:
                    raise ValueError(f"{k} is only used with intersection/on_surface seams")
        return self


class ProcessM(_M):
    travel_speed: Pos | None = None
    work_angle: Fin | None = None
    travel_angle: Fin | None = None
    standoff: NonNeg | None = None
    spacing: Pos | None = None
    path_acc: Pos | None = None
    path_jerk: Pos | None = None
    path_tolerance: Pos | None = None
    angle_tolerance: Pos | None = None


class ToolSpinM(_M):
    min: Fin
    max: Fin
    step: Pos

    @model_validator(mode="after")
    def _order(self) -> ToolSpinM:
        if self.max < self.min:
            raise ValueError("tool_spin needs min <= max")
        return self


class PlannerM(_M):
    eps_cont: Pos | None = None
    eps_sing: NonNeg | None = None
    tool_spin: ToolSpinM | None = None
    seed: Annotated[int, Field(strict=True, ge=0)] | None = None
    clearance: NonNeg | None = None
    margin: NonNeg | None = None
    bridge_time: Pos | None = None
    home: Annotated[list[Fin], Field(min_length=6, max_length=6)] | None = None

    @field_validator("tool_spin", mode="before")
    @classmethod
    def _spin_list(cls, v: Any) -> Any:
        if isinstance(v, list | tuple) and len(v) == 3:
            return {"min": v[0], "max": v[1], "step": v[2]}
        return v


class OutputM(_M):
    rate: Pos | None = None


class FloorM(_M):
    z: Fin = 0.0


_OBSTACLE_KINDS = ("floor", "box", "sphere", "cylinder", "mesh")


class ObstacleM(_M):
    name: Name | None = None
    floor: FloorM | None = None
    box: BoxM | None = None
    sphere: SphereM | None = None
    cylinder: CylinderM | None = None
    mesh: MeshM | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> ObstacleM:
        _exactly_one(self, _OBSTACLE_KINDS, "an obstacle")
        return self


class SpecM(_M):
    name: Annotated[str, Field(strict=True, min_length=1)] | None = None
    units: UnitsM = UnitsM()
    robot: Annotated[str, Field(strict=True, min_length=1)]
    tool: Annotated[str, Field(strict=True, min_length=1)]
    workpiece: WorkpieceM | None = None
    seams: Annotated[list[SeamM], Field(min_length=1)]
    process: ProcessM = ProcessM()
    obstacles: list[ObstacleM] = []
    planner: PlannerM = PlannerM()
    output: OutputM = OutputM()


# ----------------------------------------------------------------------------------------------
# frozen SI dataclasses (what the other stages see)
# ----------------------------------------------------------------------------------------------


def _ro(a, dtype=float) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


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
        T = _ro(self.T_world_solid)
        if T.shape != (4, 4):
            raise ValueError(f"Solid {self.name}: T_world_solid must be (4, 4)")
        object.__setattr__(self, "T_world_solid", T)
        if self.vertices is not None:
            object.__setattr__(self, "vertices", _ro(self.vertices))
            object.__setattr__(self, "faces", _ro(self.faces, np.int64))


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
    """

    name: str
    kind: Literal["intersection", "surface", "waypoints"]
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

    def __post_init__(self) -> None:
        for k in ("plane_point", "plane_normal", "Ts_world_waypoint", "start", "direction"):
            v = getattr(self, k)
            if v is not None:
                object.__setattr__(self, k, _ro(v))
        object.__setattr__(self, "clip", tuple((_ro(p), _ro(n)) for p, n in self.clip))


@dataclass(frozen=True)
class Process:
    """Welding process parameters, SI.

    Attributes:
        travel_speed: TCP speed along the seam while welding [m/s].
        work_angle: rotation of the torch about x_tcp from the normal bisector [rad].
        travel_angle: rotation about y_tcp, push positive [rad].
        standoff: TCP backed off along -z_tcp from the seam [m].
        spacing: arc-length spacing of seam waypoints (upper bound) [m].
        path_acc: TCP acceleration limit along the seam [m/s^2] (start/stop ramps).
        path_jerk: TCP jerk limit along the seam [m/s^3].
        path_tolerance: allowed TCP position deviation from the seam while welding [m] (verify).
        angle_tolerance: allowed TCP orientation deviation while welding [rad] (verify).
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
    """

    eps_cont: float = 0.1
    eps_sing: float = 0.005
    tool_spin: tuple[float, float, float] | None = None
    seed: int = 0
    clearance: float = 0.03
    margin: float = 0.0
    bridge_time: float = 5.0
    home: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.home is not None:
            object.__setattr__(self, "home", _ro(self.home))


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
        T = _ro(self.T_world_part)
        if T.shape != (4, 4):
            raise ValueError("Cell: T_world_part must be (4, 4)")
        object.__setattr__(self, "T_world_part", T)

    def solid(self, name: str) -> Solid:
        """The solid called ``name`` (KeyError if none)."""
        for s in self.solids:
            if s.name == name:
                return s
        raise KeyError(name)


# ----------------------------------------------------------------------------------------------
# error formatting
# ----------------------------------------------------------------------------------------------


def _keypath(loc: tuple) -> str:
    out = ""
    for p in loc:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "<root>"


def _node_at(node: yaml.Node | None, loc: tuple) -> yaml.Node | None:
    """The YAML node at a key path (for line numbers); the deepest one found."""
    best = node
    for p in loc:
        if isinstance(node, yaml.MappingNode) and isinstance(p, str):
            nxt = None
            for k, v in node.value:
                if getattr(k, "value", None) == p:
                    nxt = v if loc[-1] != p else k
                    break
            if nxt is None:
                return best
            node = nxt
        elif isinstance(node, yaml.SequenceNode) and isinstance(p, int) and p < len(node.value):
            node = node.value[p]
        else:
            return best
        best = node
    return best


class _Reporter:
    """Builds one-line SpecErrors: ``<file>: <key.path>: <problem> (valid: ...) [line N]``."""

    def __init__(self, source: Path, root: yaml.Node | None) -> None:
        self.source = source
        self.root = root

    def error(self, loc: tuple | str, problem: str, valid: str | None = None, cls=SpecError) -> Exception:
        if isinstance(loc, str):
            key, line = loc, None
        else:
            key = _keypath(loc)
            node = _node_at(self.root, loc) if loc else None
            line = node.start_mark.line + 1 if node is not None else None
        msg = f"{self.source}: {key}: {problem}"
        if valid:
            msg += f" (valid: {valid})"
        if line is not None:
            msg += f" [line {line}]"
        return cls(" ".join(msg.split()))


def _unwrap_model(tp: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation (Optional, list, Annotated), if any."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return tp
    for a in typing.get_args(tp):
        m = _unwrap_model(a)
        if m is not None:
            return m
    return None


def _model_at(loc: tuple) -> type[BaseModel] | None:
    model: type[BaseModel] | None = SpecM
    for p in loc:
        if isinstance(p, int):
            continue
        if model is None or p not in model.model_fields:
            return None
        model = _unwrap_model(model.model_fields[p].annotation)
    return model


def _pydantic_problem(err: dict) -> tuple[tuple, str, str | None]:
    loc = tuple(err["loc"])
    typ = err["type"]
    if typ == "extra_forbidden":
        key = str(loc[-1])
        parent = _model_at(loc[:-1])
        valid_keys = list(parent.model_fields) if parent else []
        close = difflib.get_close_matches(key, valid_keys, n=1, cutoff=0.6)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return loc, f"unknown key '{key}'{hint}", ", ".join(valid_keys) or None
    if typ == "missing":
        return loc, f"missing required key '{loc[-1]}'", None
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if typ not in ("value_error", "assertion_error"):
        inp = err.get("input")
        if not isinstance(inp, dict | list):
            msg += f", got {inp!r}"
    return loc, msg, None


# ----------------------------------------------------------------------------------------------
# conversion
# ----------------------------------------------------------------------------------------------


def _frame_from_axis(axis: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose z column is ``axis`` (unit); x is chosen deterministically."""
    z = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - z * (ref @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _segments_for(radius: float, tol: float) -> int:
    """Circular segments (multiple of 4, 16..1024) so that the sagitta r(1-cos(pi/n)) <= tol."""
    c = 1.0 - tol / radius
    n = 16 if c <= -1 else math.ceil(math.pi / math.acos(max(min(c, 1.0), -1.0)))
    return int(min(max(4 * math.ceil(n / 4), 16), 1024))


def _load_mesh(path: Path, rep: _Reporter, key: str, watertight: bool) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) (file units) and faces (F, 3) of an STL/OBJ/PLY file via trimesh."""
    import trimesh

    try:
        m = trimesh.load(str(path), force="mesh")
    except Exception as e:  # noqa: BLE001 - trimesh raises many types for corrupt files
        raise rep.error(key, f"cannot read mesh {path}: {type(e).__name__}: {e}", cls=MeshError) from None
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0 or len(m.vertices) == 0:
        raise rep.error(key, f"mesh {path} is empty (no triangles)", cls=MeshError)
    v = np.asarray(m.vertices, dtype=float)
    if not np.all(np.isfinite(v)):
        raise rep.error(key, f"mesh {path} has NaN/inf vertices", cls=MeshError)
    if watertight and not m.is_watertight:
        raise rep.error(
            key,
            f"mesh {path} is not watertight (a workpiece solid must be a closed 2-manifold)",
            cls=MeshError,
        )
    if watertight and m.volume < 0:
        m.invert()
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def _resolve_file(value: str, base: Path, rep: _Reporter, loc: tuple) -> Path:
    p = Path(value).expanduser()
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        raise rep.error(loc, f"file not found: {p}", "an existing STL/OBJ/PLY path, relative to the spec")
    return p.resolve()


def _resolve_resource(value: str, kind: str, base: Path, rep: _Reporter, loc: tuple) -> str | Path:
    names = list_robots() if kind == "robot" else list_tools()
    if kind == "tool" and TOOL_FLANGE not in names:
        names = sorted([*names, TOOL_FLANGE])
    if value in names:
        return value
    p = Path(value).expanduser()
    p = p if p.is_absolute() else base / p
    if kind == "robot" and p.is_dir() and (p / "robot.yaml").is_file():
        return p.resolve()
    if p.is_file():
        return p.resolve()
    close = difflib.get_close_matches(value, names, n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    where = robots_dir() if kind == "robot" else tools_dir()
    what = "a path to a robot.yaml (or its folder)" if kind == "robot" else "a path to a tool yaml"
    raise rep.error(
        loc,
        f"unknown {kind} '{value}' (not under {where} and no such file){hint}",
        f"{', '.join(names) or '(none bundled)'}, or {what}",
    )


def _unit_vec(v, rep: _Reporter, loc: tuple) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise rep.error(loc, "must be a non-zero vector", "any vector with length > 0")
    return a / n


def _convert(m: SpecM, source: Path, rep: _Reporter) -> Cell:
    L = LENGTH_UNITS[m.units.length]
    A = ANGLE_UNITS[m.units.angle]
    base = source.parent

    def pose(p: PoseM) -> np.ndarray:
        return pose_xyz_rpy(np.asarray(p.xyz) * L, np.asarray(p.rpy) * A)

    def d(section: str, key: str, value, scale: float = 1.0):
        return DEFAULTS[f"{section}.{key}"] if value is None else value * scale

    robot = _resolve_resource(m.robot, "robot", base, rep, ("robot",))
    tool = _resolve_resource(m.tool, "tool", base, rep, ("tool",))

    # --- workpiece ------------------------------------------------------------------------------
    wp = m.workpiece
    T_world_part = pose(wp.pose) if wp else np.eye(4)
    tol = d("workpiece", "tolerance", wp.tolerance if wp else None, L)
    if wp is not None:
        dist = float(np.linalg.norm(T_world_part[:3, 3]))
        if dist > MAX_PART_SIZE:
            raise rep.error(
                ("workpiece", "pose", "xyz"),
                f"the part is {dist:.4g} m from the robot: wrong length unit?",
                f"units: {{length: mm}} if the numbers are millimetres; within {MAX_PART_SIZE:g} m",
            )
    solids: list[Solid] = []
    names: list[str] = []
    extents: list[np.ndarray] = []  # corner points [m] in the part frame
    for i, s in enumerate(wp.solids if wp else []):
        loc = ("workpiece", "solids", i)
        key = _keypath(loc)
        if s.name in names:
            raise rep.error((*loc, "name"), f"duplicate solid name '{s.name}'", "unique names")
        names.append(s.name)
        if s.cylinder is not None:
            c = s.cylinder
            axis = _unit_vec(c.axis, rep, (*loc, "cylinder", "axis"))
            T_ps = make_T(_frame_from_axis(axis), np.asarray(c.center) * L)
            r, length = c.radius * L, c.length * L
            seg = c.segments or _segments_for(r, tol)
            solid = Solid(
                s.name, "cylinder", T_world_part @ T_ps, radius=r, length=length, segments=seg, key=key
            )
            ends = T_ps[:3, 3] + np.outer([-0.5, 0.5], axis * length)
            extents += [ends - r, ends + r]
        elif s.box is not None:
            b = s.box
            T_ps = pose_xyz_rpy(np.asarray(b.center) * L, np.asarray(b.rpy) * A)
            size = tuple(float(x) * L for x in b.size)
            solid = Solid(s.name, "box", T_world_part @ T_ps, size=size, key=key)
            corners = np.array(np.meshgrid([-0.5, 0.5], [-0.5, 0.5], [-0.5, 0.5])).reshape(3, -1).T * size
            extents.append(corners @ T_ps[:3, :3].T + T_ps[:3, 3])
        elif s.sphere is not None:
            sp = s.sphere
            r = sp.radius * L
            seg = sp.segments or _segments_for(r, tol)
            T_ps = make_T(None, np.asarray(sp.center) * L)
            solid = Solid(s.name, "sphere", T_world_part @ T_ps, radius=r, segments=seg, key=key)
            extents += [T_ps[:3, 3][None] - r, T_ps[:3, 3][None] + r]
        else:
            me = s.mesh
            path = _resolve_file(me.file, base, rep, (*loc, "mesh", "file"))
            v, f = _load_mesh(path, rep, _keypath((*loc, "mesh", "file")), watertight=True)
            v = v * (me.scale * L)
            T_ps = pose(me.pose)
            solid = Solid(s.name, "mesh", T_world_part @ T_ps, vertices=v, faces=f, file=path, key=key)
            extents.append(v @ T_ps[:3, :3].T + T_ps[:3, 3])
        ext = np.vstack(extents[-2:] if solid.kind in ("cylinder", "sphere") else extents[-1:])
        size = float(np.max(ext.max(0) - ext.min(0)))
        if size < MIN_PART_SIZE:
            raise rep.error(
                loc,
                f"solid '{s.name}' is only {size * 1e3:.3g} mm across: wrong length unit?",
                f"units: {{length: m}} if the numbers are metres; at least {MIN_PART_SIZE * 1e3:g} mm",
            )
        solids.append(solid)
    if extents:
        pts = np.vstack(extents)
        size = float(np.max(pts.max(0) - pts.min(0)))
        if size > MAX_PART_SIZE:
            raise rep.error(
                ("workpiece", "solids"),
                f"the part is {size:.4g} m across: wrong length unit?",
                f"units: {{length: mm}} if the numbers are millimetres; at most {MAX_PART_SIZE:g} m",
            )

    # --- seams ----------------------------------------------------------------------------------
    seams: list[SeamSpec] = []
    seam_names: list[str] = []
    R_wp, p_wp = T_world_part[:3, :3], T_world_part[:3, 3]

    def part_point(v) -> np.ndarray:
        return R_wp @ (np.asarray(v) * L) + p_wp

    for i, sm in enumerate(m.seams):
        loc = ("seams", i)
        if sm.name in seam_names:
            raise rep.error((*loc, "name"), f"duplicate seam name '{sm.name}'", "unique names")
        seam_names.append(sm.name)
        common: dict[str, Any] = {"key": _keypath(loc)}
        if sm.start is not None:
            common["start"] = part_point(sm.start)
        if sm.direction is not None:
            common["direction"] = R_wp @ _unit_vec(sm.direction, rep, (*loc, "direction"))
        if sm.clip:
            common["clip"] = tuple(
                (part_point(c.point), R_wp @ _unit_vec(c.normal, rep, (*loc, "clip", j, "normal")))
                for j, c in enumerate(sm.clip)
            )
        if sm.intersection is not None or sm.on_surface is not None:
            if wp is None:
                raise rep.error(loc, "this seam needs a workpiece with solids", "add workpiece.solids")
            refs = sm.intersection if sm.intersection is not None else [sm.on_surface]
            field_name = "intersection" if sm.intersection is not None else "on_surface"
            for j, ref in enumerate(refs):
                if ref not in names:
                    close = difflib.get_close_matches(ref, names, n=1, cutoff=0.5)
                    hint = f"; did you mean '{close[0]}'?" if close else ""
                    sub = (*loc, field_name, j) if sm.intersection is not None else (*loc, field_name)
                    raise rep.error(sub, f"unknown solid '{ref}'{hint}", ", ".join(names))
            if sm.intersection is not None:
                if refs[0] == refs[1]:
                    raise rep.error(
                        (*loc, "intersection"),
                        f"a solid cannot intersect itself ('{refs[0]}')",
                        "two different solid names",
                    )
                seams.append(SeamSpec(sm.name, "intersection", tuple(refs), **common))
            else:
                n = R_wp @ _unit_vec(sm.plane.normal, rep, (*loc, "plane", "normal"))
                seams.append(
                    SeamSpec(
                        sm.name,
                        "surface",
                        tuple(refs),
                        plane_point=part_point(sm.plane.point),
                        plane_normal=n,
                        **common,
                    )
                )
        else:
            frame = sm.frame or "world"
            Tf = T_world_part if frame == "part" else np.eye(4)
            Ts = np.array(
                [Tf @ pose_xyz_rpy(np.asarray(w.xyz) * L, np.asarray(w.rpy) * A) for w in sm.waypoints]
            )
            P = Ts[:, :3, 3]
            if np.any(np.linalg.norm(np.diff(P, axis=0), axis=1) < 1e-9):
                raise rep.error(
                    (*loc, "waypoints"),
                    "two consecutive waypoints coincide",
                    "distinct consecutive positions",
                )
            size = float(np.max(P.max(0) - P.min(0)))
            far = float(np.max(np.linalg.norm(P, axis=1)))
            if size > MAX_PART_SIZE or far > MAX_PART_SIZE:
                raise rep.error(
                    (*loc, "waypoints"),
                    f"the path spans {max(size, far):.4g} m: wrong length unit?",
                    f"units: {{length: mm}} if the numbers are millimetres; within {MAX_PART_SIZE:g} m",
                )
            if size < MIN_PART_SIZE:
                raise rep.error(
                    (*loc, "waypoints"),
                    f"the path is only {size * 1e3:.3g} mm long: wrong length unit?",
                    f"units: {{length: m}} if the numbers are metres; at least {MIN_PART_SIZE * 1e3:g} mm",
                )
            seams.append(
                SeamSpec(
                    sm.name,
                    "waypoints",
                    (),
                    Ts_world_waypoint=Ts,
                    interpolate=sm.interpolate or "cubic",
                    samples=sm.samples,
                    **common,
                )
            )

    # --- process / planner / output -----------------------------------------------------------
    pr = m.process
    process = Process(
        travel_speed=d("process", "travel_speed", pr.travel_speed, L),
        work_angle=d("process", "work_angle", pr.work_angle, A),
        travel_angle=d("process", "travel_angle", pr.travel_angle, A),
        standoff=d("process", "standoff", pr.standoff, L),
        spacing=d("process", "spacing", pr.spacing, L),
        path_acc=d("process", "path_acc", pr.path_acc, L),
        path_jerk=d("process", "path_jerk", pr.path_jerk, L),
        path_tolerance=d("process", "path_tolerance", pr.path_tolerance, L),
        angle_tolerance=d("process", "angle_tolerance", pr.angle_tolerance, A),
    )
    if abs(process.work_angle) >= math.pi / 2 or abs(process.travel_angle) >= math.pi / 2:
        which = "work_angle" if abs(process.work_angle) >= math.pi / 2 else "travel_angle"
        raise rep.error(("process", which), "must be strictly between -90 and 90 deg", "|angle| < 90 deg")
    pl = m.planner
    spin = None
    if pl.tool_spin is not None:
        spin = (pl.tool_spin.min * A, pl.tool_spin.max * A, pl.tool_spin.step * A)
    planner = Planner(
        eps_cont=d("planner", "eps_cont", pl.eps_cont, A),
        eps_sing=d("planner", "eps_sing", pl.eps_sing),
        tool_spin=spin,
        seed=d("planner", "seed", pl.seed),
        clearance=d("planner", "clearance", pl.clearance, L),
        margin=d("planner", "margin", pl.margin, L),
        bridge_time=d("planner", "bridge_time", pl.bridge_time),
        home=None if pl.home is None else np.asarray(pl.home) * A,
    )
    output = Output(rate=m.output.rate)

    # --- obstacles (world frame) ----------------------------------------------------------------
    obstacles: list[Shape] = []
    onames: set[str] = set()
    for i, o in enumerate(m.obstacles):
        loc = ("obstacles", i)
        kind = next(k for k in _OBSTACLE_KINDS if getattr(o, k) is not None)
        name = o.name or (kind if kind == "floor" and "floor" not in onames else f"{kind}{i}")
        if name in onames:
            raise rep.error((*loc, "name"), f"duplicate obstacle name '{name}'", "unique names")
        onames.add(name)
        if o.floor is not None:
            shape = Shape(name, "halfspace", make_T(None, [0.0, 0.0, o.floor.z * L]))
        elif o.box is not None:
            T = pose_xyz_rpy(np.asarray(o.box.center) * L, np.asarray(o.box.rpy) * A)
            shape = Shape(name, "box", T, size=tuple(float(x) * L for x in o.box.size))
        elif o.sphere is not None:
            shape = Shape(
                name, "sphere", make_T(None, np.asarray(o.sphere.center) * L), radius=o.sphere.radius * L
            )
        elif o.cylinder is not None:
            c = o.cylinder
            axis = _unit_vec(c.axis, rep, (*loc, "cylinder", "axis"))
            T = make_T(_frame_from_axis(axis), np.asarray(c.center) * L)
            shape = Shape(name, "cylinder", T, radius=c.radius * L, length=c.length * L)
        else:
            me = o.mesh
            path = _resolve_file(me.file, base, rep, (*loc, "mesh", "file"))
            v, f = _load_mesh(path, rep, _keypath((*loc, "mesh", "file")), watertight=False)
            shape = Shape(name, "mesh", pose(me.pose), vertices=v * (me.scale * L), faces=f)
        obstacles.append(shape)

    return Cell(
        name=m.name or source.stem,
        source=source,
        robot=robot,
        tool=tool,
        T_world_part=T_world_part,
        solids=tuple(solids),
        seams=tuple(seams),
        process=process,
        obstacles=tuple(obstacles),
        planner=planner,
        output=output,
        tolerance=tol,
        units={"length": m.units.length, "angle": m.units.angle},
    )


def _check_duplicate_keys(node: yaml.Node | None, source: Path, path: str = "") -> None:
    """Refuse duplicate mapping keys (YAML keeps the last silently: a second `obstacles:` drops the first)."""
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for k, v in node.value:
            key = str(k.value)
            here = f"{path}.{key}" if path else key
            if key in seen:
                raise SpecError(
                    f"{source}: {here}: duplicate key (first at line {seen[key]}, again at line "
                    f"{k.start_mark.line + 1}); merge them into one"
                )
            seen[key] = k.start_mark.line + 1
            _check_duplicate_keys(v, source, here)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _check_duplicate_keys(v, source, f"{path}[{i}]")


def load_spec(path: str | Path) -> Cell:
    """Load, validate and convert a cell spec file.

    Args:
        path: the spec YAML file; relative paths inside it resolve against its folder.

    Returns:
        The validated :class:`Cell`, SI units, world frame.

    Raises:
        SpecError: unreadable file, YAML syntax error (with line), unknown key, wrong type, impossible
            value, unknown name, missing file, implausible size (wrong units). One line each.
        MeshError: a mesh file that cannot be read, is empty or (workpiece solids) not watertight.
    """
    try:
        source = Path(path).expanduser().resolve()
    except (RuntimeError, OSError) as e:  # e.g. a symlink loop
        raise SpecError(f"{path}: cannot resolve the spec path ({e})") from None
    rep = _Reporter(source, None)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"{source}: file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SpecError(f"{source}: cannot read: {e}") from None
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        problem = " ".join(str(e.problem or e.context or "syntax error").split())
        raise SpecError(f"{source}: <yaml>: YAML syntax error at {where}: {problem}") from None
    except yaml.YAMLError as e:
        raise SpecError(f"{source}: <yaml>: YAML error: {' '.join(str(e).split())}") from None
    rep.root = root
    _check_duplicate_keys(root, source)
    if not isinstance(data, dict):
        raise rep.error(
            "<root>",
            f"the spec must be a mapping of keys, got {type(data).__name__}",
            ", ".join(SpecM.model_fields),
        )
    try:
        model = SpecM.model_validate(data)
    except ValidationError as e:
        errs = sorted(e.errors(), key=lambda x: x["type"] != "extra_forbidden")  # typos first
        loc, problem, valid = _pydantic_problem(errs[0])
        rest = [x for x in errs[1:] if not (errs[0]["type"] == "extra_forbidden" and x["type"] == "missing")]
        if rest:
            problem += f" (+{len(rest)} more)"
        raise rep.error(loc, problem, valid) from None
    return _convert(model, source, rep)


__all__ = [
    "ANGLE_UNITS",
    "DEFAULTS",
    "LENGTH_UNITS",
    "Cell",
    "Output",
    "Planner",
    "Process",
    "SeamSpec",
    "Solid",
    "load_spec",
]
