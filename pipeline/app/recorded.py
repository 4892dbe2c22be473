"""The cell a trajectory file was planned for, rebuilt from the file's plan record (or from a spec).

``seamplan verify`` and ``seamplan report`` work from the MCAP alone: :func:`record_of_plan` is what
``seamplan plan`` stores (:class:`~pipeline.io.record.PlanRecord`), :func:`cell_from_record` turns it
back into a robot (its stored ``robot.yaml``; FK by pinocchio on the URDF generated from it), a tool, the
full collision world, the seams' reference poses and the state charts. :func:`cell_from_spec` builds the
same thing from a spec instead (``--spec``), so both paths are checked by the same code.

A seam's reference pose between waypoints is a not-a-knot cubic spline over arc length of the waypoint
positions and of their unit quaternions (normalised): O(h^4) for a smooth seam with spacing h. Measured
on the tee at 1 mm against the seam extractor's own curve: below 1e-7 m and 2e-5 rad (the extractor's
frames are themselves smoothed, 0.2 % of the default 0.5 deg tolerance). :mod:`pipeline.seams` is not
needed, so a changed seam extractor cannot change what a stored plan is checked against.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.app.planner import Context, SeamPlan, load_context, plan_seam
from pipeline.cell.load import load_spec
from pipeline.cell.model import Cell
from pipeline.cell.workpiece import solid_meshes
from pipeline.errors import SpecError
from pipeline.geometry.arrays import inner_hits
from pipeline.geometry.quaternions import matrix_from_quat, quat_from_matrix
from pipeline.geometry.shapes import Shape
from pipeline.geometry.spline import CubicSpline, linear_spline
from pipeline.geometry.transforms import rot_x, rot_y
from pipeline.io.mcap_read import LoadedPlan
from pipeline.io.record import PlanRecord, SeamRecord
from pipeline.planning.chart import StateChart, state_chart
from pipeline.robot.collision import CollisionWorld
from pipeline.robot.description import Tool, load_tool, read_robot_spec
from pipeline.robot.model import Robot, robot_from_spec

if TYPE_CHECKING:
    from pipeline.seams.extract import Seam


@dataclass(frozen=True, eq=False)
class SeamView:
    """A seam's waypoints and torch frames, with smooth reference poses between them.

    Attributes:
        record: the stored waypoints (``s`` (N,) [m], ``Ts_world_tcp`` (N, 4, 4), ``points`` (P, 3)).
    """

    record: SeamRecord

    @property
    def name(self) -> str:
        """Seam name."""
        return self.record.name

    @property
    def points(self) -> np.ndarray:
        """(P, 3) seam polyline [m]."""
        return self.record.points

    def poses_at(self, s_query) -> np.ndarray:
        """Reference torch frames (K, 4, 4) at arc lengths ``s_query`` (K,) [m] inside the waypoint span."""
        r = self.record
        s = np.atleast_1d(np.asarray(s_query, dtype=float))
        if r.s.shape[0] < 2:
            return np.repeat(r.Ts_world_tcp[:1], s.shape[0], axis=0)
        sq = np.clip(s, r.s[0], r.s[-1])
        q = quat_from_matrix(r.Ts_world_tcp[:, :3, :3])
        sign = np.cumprod(np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0))
        q[1:] *= sign[:, None]  # one hemisphere along the seam: a smooth curve of unit quaternions
        Y = np.concatenate([r.Ts_world_tcp[:, :3, 3], q], axis=1)  # (N, 7)
        # piecewise between the breaks (corner pivots: continuous, not smooth), each piece its own spline
        bounds = [0, *inner_hits(r.s, r.breaks), r.s.shape[0] - 1]
        y = np.zeros((s.shape[0], 7))
        piece = np.clip(np.searchsorted(r.s[bounds], sq, side="right") - 1, 0, len(bounds) - 2)
        for j in np.unique(piece):
            a, b = bounds[j], bounds[j + 1] + 1
            f = CubicSpline(r.s[a:b], Y[a:b]) if b - a >= 4 else linear_spline(r.s[a:b], Y[a:b])
            y[piece == j] = f(sq[piece == j])
        out = np.repeat(np.eye(4)[None], s.shape[0], axis=0)
        out[:, :3, :3] = matrix_from_quat(y[:, 3:])  # normalises
        out[:, :3, 3] = y[:, :3]
        return out


@dataclass(frozen=True)
class TorchWindow:
    """The torch angles a plan may weld at, in the seam frame F (x along travel, z into the joint).

    The torch frame is ``R_F_tcp = Rx(w) · Ry(t) · Rz(φ)`` (:mod:`pipeline.planning.orientations`) with
    ``|w - work_angle| <= work_tolerance``, ``|t - travel_angle| <= travel_tolerance`` and φ in
    ``spin`` (or 0 without one).

    Attributes:
        work_angle: nominal work angle w0 [rad].
        travel_angle: nominal travel angle t0 [rad].
        work_tolerance: half-width of the work-angle window [rad], >= 0.
        travel_tolerance: half-width of the travel-angle window [rad], >= 0.
        spin: (min, max) tool spin φ [rad] (``planner.tool_spin``), or None: the torch does not spin.
        max_rate: ``process.max_angle_rate`` [rad/s]: how fast the torch may turn against its nominal
            frame while welding, or None (not checked).
    """

    work_angle: float = 0.0
    travel_angle: float = 0.0
    work_tolerance: float = 0.0
    travel_tolerance: float = 0.0
    spin: tuple[float, float] | None = None
    max_rate: float | None = None

    @property
    def windowed(self) -> bool:
        """True if the work or the travel angle may deviate from the nominal one."""
        return self.work_tolerance > 0.0 or self.travel_tolerance > 0.0

    def seam_frames(self, Rs_world_nominal: np.ndarray) -> np.ndarray:
        """Seam frames F (K, 3, 3) of nominal torch frames (K, 3, 3): ``F = R_nominal · (Rx(w0) Ry(t0))ᵀ``."""
        R0 = rot_x(self.work_angle) @ rot_y(self.travel_angle)
        return np.asarray(Rs_world_nominal, dtype=float) @ R0.T


@dataclass(frozen=True, eq=False)
class PlannedCell:
    """Everything verify and report need about the cell of a plan: its record, made usable.

    Attributes:
        source: where it came from (``"<file.mcap> (plan record)"`` or the spec path).
        record: the plan record (:class:`~pipeline.io.record.PlanRecord`: part mesh, the solids'
            meshes, obstacles, tolerances, stand-off, seams, state charts; the properties below read it).
        robot: robot model (limits, pinocchio FK) from the record's ``robot.yaml``.
        tool: tool (TCP, collision primitives) from the record's tool file.
        world: the full collision world (robot, tool, part, obstacles; the plan's margin).
        seams: the seams' reference poses.
    """

    source: str
    record: PlanRecord
    robot: Robot
    tool: Tool
    world: CollisionWorld
    seams: tuple[SeamView, ...]

    @property
    def name(self) -> str:
        """Cell name."""
        return self.record.cell

    @property
    def part_vertices(self) -> np.ndarray:
        """(V, 3) part mesh vertices [m] (V = 0: no part)."""
        return self.record.part_vertices

    @property
    def part_faces(self) -> np.ndarray:
        """(F, 3) part triangles."""
        return self.record.part_faces

    @property
    def obstacles(self) -> tuple[Shape, ...]:
        """Obstacle shapes (world frame)."""
        return self.record.obstacles

    @property
    def travel_speed(self) -> float:
        """Weld travel speed [m/s]."""
        return self.record.travel_speed

    @property
    def path_tolerance(self) -> float:
        """Allowed TCP position deviation while welding [m]."""
        return self.record.path_tolerance

    @property
    def angle_tolerance(self) -> float:
        """Allowed TCP orientation deviation while welding [rad]."""
        return self.record.angle_tolerance

    @property
    def free_spin(self) -> bool:
        """The torch may spin about z_tcp (orientation about it is not checked)."""
        return self.record.free_spin

    @property
    def standoff(self) -> float:
        """``process.standoff`` [m]: the point meant to lie on the joint is TCP + standoff * z_tcp."""
        return self.record.standoff

    @property
    def air_speed_scale(self) -> float | None:
        """``process.air_speed_scale`` of the plan (None: a record written before it was stored)."""
        return self.record.air_speed_scale

    @property
    def window(self) -> TorchWindow:
        """The plan's torch-angle window (nominal angles, tolerances, tool spin range)."""
        r = self.record
        return TorchWindow(
            r.work_angle,
            r.travel_angle,
            r.work_angle_tolerance,
            r.travel_angle_tolerance,
            None if r.tool_spin is None else (r.tool_spin[0], r.tool_spin[1]),
            r.max_angle_rate,
        )

    @property
    def has_joints(self) -> bool:
        """The record says which solids each seam joins and holds their meshes (format >= 2)."""
        return self.record.format_version != "1"

    def joint_surfaces(self) -> dict[str, tuple[Shape, ...]]:
        """Seam name -> the meshes of the solids it joins (intersection: two) or lies on (surface: one).

        Waypoint paths (no part) and seams of a format 1 record are left out.
        """
        by_name = {sh.name: sh for sh in self.record.solids}
        return {
            sr.name: tuple(by_name[n] for n in sr.solids)
            for sr in self.record.seams
            if sr.solids and all(n in by_name for n in sr.solids)
        }

    @property
    def charts(self) -> tuple[StateChart, ...]:
        """State charts of the seams with a reachable waypoint."""
        return self.record.charts

    def check_seams(self, trajectory, mcap: str | Path) -> None:
        """Refuse a cell that lacks a seam the trajectory ``mcap`` tracks (e.g. ``--spec`` of another part).

        Raises:
            SpecError: one line naming the file's seams and the cell's.
        """
        tracked = sorted({seg.seam for seg in trajectory.segments if seg.kind == "track"})
        have = [s.name for s in self.seams]
        missing = [n for n in tracked if n not in have]
        if missing:
            raise SpecError(
                f"{self.source}: seams: the spec has no seam {', '.join(map(repr, missing))} that "
                f"{mcap} tracks (seams of the file: {', '.join(tracked)}; of the spec: "
                f"{', '.join(have) or 'none'}) (valid: the spec the file was planned from, or omit --spec)"
            )

    def seam_poses(self) -> dict:
        """Seam name -> ``poses_at(s)`` (what :func:`~pipeline.app.verify.verify_trajectory` takes)."""
        return {s.name: s.poses_at for s in self.seams}


def _part_shapes(vertices: np.ndarray, faces: np.ndarray) -> tuple[Shape, ...]:
    if faces.shape[0] == 0:
        return ()
    return (Shape(name="part", kind="mesh", vertices=vertices, faces=faces),)  # as Workpiece.shape


def _seam_solids(cell: Cell, sp: SeamPlan) -> tuple[str, ...]:
    """The solids seam ``sp`` joins (intersection) or lies on (surface); () for a waypoint path."""
    if sp.seam.solids:  # an auto seam's piece: the bodies it joins
        return tuple(sp.seam.solids)
    for spec in cell.seams:
        if spec.name == sp.seam.spec_name:
            return tuple(spec.solids)
    return ()


def record_of_plan(ctx: Context, seam_plans: list[SeamPlan] | tuple[SeamPlan, ...]) -> PlanRecord:
    """The plan record ``seamplan plan`` stores in the MCAP."""
    cell, wp = ctx.cell, ctx.workpiece
    charts = tuple(
        state_chart(sp.seam.name, sp.states, sp.chosen, sp.best, sp.solution)
        for sp in seam_plans
        if sp.solution.parts
    )
    return PlanRecord(
        cell=cell.name,
        robot=ctx.robot.name,
        robot_yaml=ctx.robot.text,  # the robot file, a calibration file inlined
        tool=ctx.tool.name,
        tool_yaml=Path(ctx.tool.path).read_text(encoding="utf-8"),
        part_vertices=wp.vertices,
        part_faces=wp.faces,
        obstacles=cell.obstacles,
        margin=cell.planner.margin,
        travel_speed=cell.process.travel_speed,
        path_tolerance=cell.process.path_tolerance,
        angle_tolerance=cell.process.angle_tolerance,
        free_spin=cell.planner.tool_spin is not None,
        seams=tuple(
            SeamRecord(
                sp.seam.name,
                sp.states.s,
                sp.states.Ts_world_tcp,
                sp.seam.points,
                kind=sp.seam.kind,
                solids=() if sp.seam.kind == "waypoints" else _seam_solids(cell, sp),
                breaks=sp.seam.breaks,
            )
            for sp in seam_plans
        ),
        charts=charts,
        # the planner's body meshes (load_context made them for the collision reasons), else made here
        solids=ctx.bodies.shapes if ctx.bodies is not None else solid_meshes(cell),
        standoff=cell.process.standoff,
        air_speed_scale=cell.process.air_speed_scale,
        work_angle=cell.process.work_angle,
        travel_angle=cell.process.travel_angle,
        work_angle_tolerance=cell.process.work_angle_tolerance,
        travel_angle_tolerance=cell.process.travel_angle_tolerance,
        tool_spin=cell.planner.tool_spin,
        max_angle_rate=cell.process.max_angle_rate,
    )


def cell_from_record(rec: PlanRecord, source: str) -> PlannedCell:
    """Rebuild the planned cell from a stored record (no file other than the MCAP is read)."""
    robot = robot_from_spec(read_robot_spec(f"{source}: stored robot.yaml", text=rec.robot_yaml))
    tool = load_tool(f"{source}: stored tool file", text=rec.tool_yaml)
    shapes = (*_part_shapes(rec.part_vertices, rec.part_faces), *rec.obstacles)
    return PlannedCell(
        source=f"{source} (plan record)",
        record=rec,
        robot=robot,
        tool=tool,
        world=CollisionWorld(robot, tool, shapes, margin=rec.margin),
        seams=tuple(SeamView(s) for s in rec.seams),
    )


def _as_welded(seam: Seam, sequence: list | None) -> Seam:
    """``seam`` oriented as a plan's ``sequence`` (plan.json) says it was welded; as it is without one."""
    entry = next((e for e in sequence or () if isinstance(e, dict) and e.get("seam") == seam.name), None)
    if entry is None or seam.kind == "waypoints":
        return seam
    reverse = entry.get("direction") == "reverse"
    start = entry.get("start")
    fraction = float(start) / seam.length if seam.closed and isinstance(start, int | float) else 0.0
    fraction = fraction if 0.0 <= fraction < 1.0 else 0.0
    return seam if not reverse and fraction == 0.0 else seam.reoriented(reverse, fraction)


def cell_from_spec(spec: str | Path, sequence: list | None = None) -> PlannedCell:
    """Plan the seams of ``spec`` (no bridges, no timing) and build the same view from it.

    ``sequence``: a plan's weld sequence (``plan.json`` ``sequence``): each seam is planned in the
    direction and from the start it was welded (``planner.order``), so its arc lengths match the file's.
    """
    ctx = load_context(load_spec(spec))
    rec = record_of_plan(ctx, [plan_seam(ctx, _as_welded(seam, sequence)) for seam in ctx.seams])
    return replace(cell_from_record(rec, str(ctx.cell.source)), source=str(ctx.cell.source))


def planned_cell(loaded: LoadedPlan, mcap: str | Path, spec: str | Path | None = None) -> PlannedCell:
    """The cell of a loaded file: ``spec`` if given, else the file's own plan record.

    A file without a record (written by seamplan 0.1) falls back to the spec named in its metadata.

    Raises:
        SpecError: no ``spec``, no record, and the recorded spec file is gone: pass --spec; or
            ``spec`` lacks a seam the file tracks (:meth:`PlannedCell.check_seams`).
    """
    sequence = loaded.summary.get("sequence") if isinstance(loaded.summary, dict) else None
    if spec is not None:
        cell = cell_from_spec(spec, sequence)
        cell.check_seams(loaded.trajectory, mcap)
        return cell
    if loaded.record is not None:
        return cell_from_record(loaded.record, str(mcap))
    path = loaded.metadata.get("spec_file", "")
    if path and Path(path).is_file():
        return cell_from_spec(path, sequence)
    raise SpecError(
        f"{mcap}: the file holds no plan record (an older seamplan wrote it) and its spec "
        f"({path or 'unknown'}) is not found; pass --spec SPEC"
    )


__all__ = [
    "PlannedCell",
    "SeamView",
    "TorchWindow",
    "cell_from_record",
    "cell_from_spec",
    "planned_cell",
    "record_of_plan",
]
