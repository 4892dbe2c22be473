"""The cell spec as the user writes it: pydantic models in the spec's own units (see docs/spec.md).

Validation only; :mod:`pipeline.cell.load` converts a validated :class:`SpecM` once to SI
(:mod:`pipeline.cell.model`).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from pipeline.validation import StrictModel as _M

Fin = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Pos = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0)]
NonNeg = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0)]
Vec3 = Annotated[list[Fin], Field(min_length=3, max_length=3)]
PosVec3 = Annotated[list[Pos], Field(min_length=3, max_length=3)]
Name = Annotated[str, Field(strict=True, min_length=1, pattern=r"^[^#\s]+$")]
Segments = Annotated[int, Field(strict=True, ge=8, le=4096)]


def _exactly_one(model: BaseModel, kinds: tuple[str, ...], what: str) -> None:
    given = [k for k in kinds if getattr(model, k) is not None]
    if len(given) != 1:
        got = "none" if not given else ", ".join(given)
        raise ValueError(f"{what} needs exactly one of {', '.join(kinds)} (got {got})")


class UnitsM(_M):
    length: Literal["m", "cm", "mm", "in"] = "m"
    angle: Literal["rad", "deg"] = "rad"


class PoseM(_M):
    """A pose as written: ``xyz`` (spec length units) and extrinsic ``rpy`` (spec angle units)."""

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
    file: Annotated[str, Field(strict=True, min_length=1)] | None = None
    units: Literal["m", "mm"] | None = None
    scale: Pos | None = None
    solids: list[SolidM] = []
    tolerance: Pos | None = None

    @model_validator(mode="after")
    def _some_part(self) -> WorkpieceM:
        if self.file is None and not self.solids:
            raise ValueError("a workpiece needs a CAD 'file' or at least one of 'solids' (or both)")
        if self.file is None and (self.units is not None or self.scale is not None):
            raise ValueError("units and scale are for the CAD file: give 'file' too, or drop them")
        return self


class PlaneM(_M):
    point: Vec3
    normal: Vec3


class WaypointM(_M):
    xyz: Vec3
    rpy: Vec3 = [0.0, 0.0, 0.0]


_SEAM_KINDS = ("intersection", "on_surface", "waypoints", "auto")


class AutoM(_M):
    """``auto:`` seams: the weld joints found automatically (pipeline/seams/detect.py)."""

    between: Annotated[list[Name], Field(min_length=2, max_length=2)] | None = None
    kinds: list[Literal["fillet", "saddle", "butt", "groove"]] | None = None
    sources: list[Literal["contact", "intersection", "crease"]] | None = None
    min_length: Pos | None = None
    corner_angle: Pos | None = None


class SeamM(_M):
    name: Name
    intersection: Annotated[list[Name], Field(min_length=2, max_length=2)] | None = None
    on_surface: Name | None = None
    plane: PlaneM | None = None
    waypoints: Annotated[list[WaypointM], Field(min_length=2)] | None = None
    auto: AutoM | None = None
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
                    raise ValueError(f"{k} is only used with intersection/on_surface/auto seams")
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
    overlap: NonNeg | None = None
    air_speed_scale: float | None = None
    pivot_speed: Pos | None = None
    work_angle_tolerance: NonNeg | None = None
    travel_angle_tolerance: NonNeg | None = None
    max_angle_rate: Pos | None = None

    @field_validator("air_speed_scale", mode="before")
    @classmethod
    def _fraction(cls, v: Any) -> Any:
        if v is None:
            return v
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0.0 < v <= 1.0:
            raise ValueError(
                f"must be a fraction of the joint limits, got {v!r} (valid: 0 < air_speed_scale <= 1)"
            )
        return float(v)


class ToolSpinM(_M):
    min: Fin
    max: Fin
    step: Pos

    @model_validator(mode="after")
    def _order(self) -> ToolSpinM:
        if self.max < self.min:
            raise ValueError("tool_spin needs min <= max")
        return self


ORDER_MODES = ("optimize", "given")
"""``planner.order`` as a word (else a list of seam names): optimise the weld sequence, or keep the spec's."""


class PlannerM(_M):
    eps_cont: Pos | None = None
    eps_sing: NonNeg | None = None
    tool_spin: ToolSpinM | None = None
    seed: Annotated[int, Field(strict=True, ge=0)] | None = None
    clearance: NonNeg | None = None
    margin: NonNeg | None = None
    bridge_time: Pos | None = None
    home: Annotated[list[Fin], Field(min_length=6, max_length=6)] | None = None
    order: str | list[str] | None = None
    angle_step: Pos | None = None
    angle_weight: NonNeg | None = None

    @field_validator("order", mode="before")
    @classmethod
    def _order(cls, v: Any) -> Any:
        ok = v is None or v in ORDER_MODES
        ok = ok or (isinstance(v, list) and bool(v) and all(isinstance(x, str) and x for x in v))
        if not ok:
            raise ValueError(
                f"must be {' or '.join(ORDER_MODES)} or a list of seam names, got {v!r} (valid: "
                f"{', '.join(ORDER_MODES)}, or [name, ...] naming every seam once)"
            )
        return v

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


OBSTACLE_KINDS = ("floor", "box", "sphere", "cylinder", "mesh")


class ObstacleM(_M):
    name: Name | None = None
    floor: FloorM | None = None
    box: BoxM | None = None
    sphere: SphereM | None = None
    cylinder: CylinderM | None = None
    mesh: MeshM | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> ObstacleM:
        _exactly_one(self, OBSTACLE_KINDS, "an obstacle")
        return self


class SpecM(_M):
    """The whole spec file (top-level keys), in the spec's own units."""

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

    @field_validator("seams", mode="before")
    @classmethod
    def _auto_seams(cls, v: Any) -> Any:
        """``seams: auto`` = ``[{name: joint, auto: {}}]`` (every weld joint found automatically)."""
        if v == "auto":
            return [{"name": "joint", "auto": {}}]
        if isinstance(v, str):
            raise ValueError(f"must be a list of seams or 'auto', got {v!r}")
        return v


__all__ = ["OBSTACLE_KINDS", "ORDER_MODES", "PoseM", "SpecM"]
