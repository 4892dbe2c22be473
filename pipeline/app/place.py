"""Where to put the part: score a grid of part offsets with the planner's fast path (``seamplan place``).

``run_place(spec, out_dir, grid)`` adds every offset ``(dx, dy, dz, dyaw)`` of the grid to the spec's
``workpiece.pose`` (in the spec's own length and angle units: ``xyz += (dx, dy, dz)``, ``rpy[2] +=
dyaw``) and scores the cell planned there, lexicographically by unreachable length, reconfigurations,
gaps and estimated cycle time (the planner's fast path: candidates, states, DP and second cost of every
seam; no bridges, timing, physical count, baselines or export).

**Only the part moves.** Robot, tool, obstacles and the seam curves are built once per process
(:func:`base_context`); a placement is the rigid move ``T = [Rz(dyaw), p0 + d - Rz(dyaw) p0]`` of the
part about its own origin ``p0`` (``T @ T_world_part`` is the pose written in ``<name>.best.yaml``):
the seam curves, their surfaces and torch frames move with it and are re-oriented by the extraction's
world-axis rules (:func:`pipeline.seams.extract.move_seams`: a loop starts at its point of largest x,
so a yawed part starts its weld elsewhere, exactly as ``seamplan plan`` of the moved spec would), and
the part's collision mesh is placed at ``T`` (the in-memory triangles of the united part: no mesh is
re-read or re-united; the collision world is rebuilt around it from the in-memory shapes, ~4 ms on the
tee, because it culls robot-part pairs by the part's position). What moves: the workpiece solids,
their seams and ``frame: part`` waypoint paths; waypoint paths in the world frame stay, except in a
spec without a workpiece (``paper_path``), whose paths are the part (moved about the world origin;
``<name>.best.yaml`` then has the moved waypoints).

Outputs in OUTDIR (one set, written atomically): ``placement.json`` (``grid``: one row per point,
``best``, ``spec_pose``: the spec's own pose, always scored; ``dx``, ``dy``, ``dz`` in the spec's length
unit and ``dyaw`` in its angle unit, as on the command line, named in ``units``; ``unreachable_length``
[m], ``reconfigurations``, ``gaps``, ``estimated_cycle_time`` [s]; ``error``: the one-line error of a
point that cannot be planned, e.g. the home pose in collision with the moved part, else null), the same
rows in ``placement.csv``, heat maps (:mod:`pipeline.app.placement_figures`) and ``<name>.best.yaml``.
No wall-clock time is stored: identical inputs give identical files.

The best point is the lexicographic minimum over the grid and the spec pose (so it is never worse than
the spec pose), ties going to the offset nearest the spec pose, then to grid order. With ``refine`` =
k > 0, k rounds of local refinement follow (:func:`refine_offsets`): round j scores the neighbours of
the best point so far at ± 2^-j grid steps along every axis with several values (``refined`` in
``placement.json``; the best is then the minimum over grid, spec pose and refined points; heat maps
and ``placement.csv`` show the grid).

Resume and Ctrl-C: the done points are saved to ``placement.json`` (``complete: false``) at least every
:data:`SAVE_EVERY` seconds and when interrupted; a re-run whose spec content hash (spec, meshes,
robot, tool, seamplan version) is unchanged reuses every saved point that lies on the new grid.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from pipeline.app.batch import (
    LOCAL_CLUSTER,
    check_backend,
    dask_client,
    die_with,
    init_worker,
    lock_out_dir,
    prepare_out_dir,
    terminate_workers,
)
from pipeline.app.parts import content_hash
from pipeline.app.planner import Context, cycle_time_model, load_context, plan_seam
from pipeline.cell.load import load_spec
from pipeline.cell.model import ANGLE_UNITS, LENGTH_UNITS, Cell, SeamSpec
from pipeline.cell.workpiece import Workpiece
from pipeline.errors import ExitCode, PlanningError, SeamplanError, SpecError
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import make_T, rot_z
from pipeline.io.atomic import output_set, write_atomic
from pipeline.planning.cost import cycle_time_estimate
from pipeline.robot.collision import CollisionWorld
from pipeline.seams.extract import move_seams
from pipeline.testhooks import checkpoint

AXES = ("x", "y", "z", "yaw")
"""Grid axes (command-line flags ``--x`` ...); a placement row names them ``dx``, ``dy``, ``dz``, ``dyaw``."""
KEYS = ("dx", "dy", "dz", "dyaw")
SCORE = ("unreachable_length", "reconfigurations", "gaps", "estimated_cycle_time")
"""The score of a placement, compared lexicographically (smaller is better)."""
COLUMNS = (*KEYS, *SCORE, "error")
"""Columns of ``placement.csv`` (and keys of every row of ``placement.json``)."""
MAX_POINTS = 100_000
"""Largest grid (points) accepted."""
SAVE_EVERY = 2.0
"""Seconds between saves of the done points while a grid runs."""
MAX_REFINE = 10
"""Most rounds of local refinement (round k looks 2^-k grid steps around the best)."""
CHUNK = 16
"""Most placements per worker task (a task reuses the worker's loaded cell)."""
JSON_NAME = "placement.json"
CSV_NAME = "placement.csv"


class PlaceError(SeamplanError):
    """Bad ``seamplan place`` input (a grid flag, the output folder holding the spec)."""

    exit_code = ExitCode.BAD_INPUT


_RANGE = re.compile(r"^\s*([^:]+):([^:]+):([^:]+)\s*$")


def parse_range(flag: str, text: str) -> tuple[float, ...]:
    """The values of a grid flag ``a:b:n``: n evenly spaced values from a to b (n = 1: just a).

    Raises:
        PlaceError: not three fields, a or b not a finite number, n not an integer >= 1.
    """
    valid = (
        f"valid: {flag} a:b:n, n evenly spaced values from a to b, n an integer >= 1 (e.g. {flag} -50:50:5)"
    )
    m = _RANGE.match(text)
    if not m:
        raise PlaceError(f"{flag} {text!r}: not of the form a:b:n ({valid})")
    try:
        a, b = float(m.group(1)), float(m.group(2))
    except ValueError:
        raise PlaceError(f"{flag} {text!r}: a and b must be numbers ({valid})") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise PlaceError(f"{flag} {text!r}: a and b must be finite numbers ({valid})")
    try:
        n = int(m.group(3).strip())
    except ValueError:
        raise PlaceError(f"{flag} {text!r}: n must be an integer ({valid})") from None
    if n < 1:
        raise PlaceError(f"{flag} {text!r}: n must be at least 1 ({valid})")
    if n > MAX_POINTS:
        raise PlaceError(f"{flag} {text!r}: n is more than {MAX_POINTS:,} ({valid})")
    if n == 1:
        return (a,)
    return tuple(float(v) for v in np.linspace(a, b, n))


@dataclass(frozen=True)
class Grid:
    """Offsets per axis, in the spec's length unit (x, y, z) and angle unit (yaw); (0.0,) if not given."""

    x: tuple[float, ...] = (0.0,)
    y: tuple[float, ...] = (0.0,)
    z: tuple[float, ...] = (0.0,)
    yaw: tuple[float, ...] = (0.0,)

    @classmethod
    def parse(cls, **flags: str | None) -> Grid:
        """From the flag texts (``x="-50:50:5"``, ...; None: the axis stays at 0)."""
        vals = {ax: (0.0,) if flags.get(ax) is None else parse_range(f"--{ax}", flags[ax]) for ax in AXES}
        g = cls(**vals)
        if g.size > MAX_POINTS:
            raise PlaceError(
                f"--x/--y/--z/--yaw: the grid has {g.size:,} points, more than {MAX_POINTS:,} (valid: fewer "
                "values per axis)"
            )
        return g

    @property
    def size(self) -> int:
        """Number of points."""
        return len(self.x) * len(self.y) * len(self.z) * len(self.yaw)

    def points(self) -> list[tuple[float, float, float, float]]:
        """Every (dx, dy, dz, dyaw), yaw slowest, then z, y, x fastest."""
        return [(x, y, z, w) for w, z, y, x in itertools.product(self.yaw, self.z, self.y, self.x)]


ZERO = (0.0, 0.0, 0.0, 0.0)


# ----------------------------------------------------------------------------------------------
# moving the part
# ----------------------------------------------------------------------------------------------


def offset_transform(cell: Cell, offset: tuple[float, float, float, float]) -> np.ndarray:
    """The rigid move T (4, 4) [m] of the part for an offset in the spec's units (see the module doc)."""
    L, A = LENGTH_UNITS[cell.units["length"]], ANGLE_UNITS[cell.units["angle"]]
    dx, dy, dz, dyaw = offset
    R = rot_z(dyaw * A)
    p0 = np.asarray(cell.T_world_part[:3, 3], dtype=float) if cell.solids else np.zeros(3)
    return make_T(R, p0 + np.array([dx, dy, dz]) * L - R @ p0)


def fixed_seams(cell: Cell, raw: dict) -> frozenset[str]:
    """Spec names of the seams that stay in place: world-frame waypoint paths of a spec with a workpiece."""
    if not cell.solids:
        return frozenset()
    out = set()
    for sm in raw.get("seams") or []:
        if (
            isinstance(sm, dict)
            and sm.get("waypoints") is not None
            and (sm.get("frame") or "world") == "world"
        ):
            out.add(sm.get("name"))
    return frozenset(out)


def _moved_spec(sp: SeamSpec, T: np.ndarray) -> SeamSpec:
    R, t = T[:3, :3], T[:3, 3]
    kw: dict = {}
    if sp.start is not None:
        kw["start"] = R @ sp.start + t
    if sp.direction is not None:
        kw["direction"] = R @ sp.direction
    if sp.clip:
        kw["clip"] = tuple((R @ p + t, R @ n) for p, n in sp.clip)
    if sp.plane_point is not None:
        kw["plane_point"] = R @ sp.plane_point + t
        kw["plane_normal"] = R @ sp.plane_normal
    if sp.Ts_world_waypoint is not None:
        kw["Ts_world_waypoint"] = T @ sp.Ts_world_waypoint
    return replace(sp, **kw)


def moved_cell(cell: Cell, T: np.ndarray, fixed: frozenset[str] = frozenset()) -> Cell:
    """The cell with its part (solids, seam declarations except ``fixed``) moved by T (4, 4) [m]."""
    return replace(
        cell,
        T_world_part=T @ cell.T_world_part,
        solids=tuple(replace(s, T_world_solid=T @ s.T_world_solid) for s in cell.solids),
        seams=tuple(sp if sp.name in fixed else _moved_spec(sp, T) for sp in cell.seams),
    )


def moved_context(base: Context, T: np.ndarray, fixed: frozenset[str] = frozenset()) -> Context:
    """The planner context with the part moved by T (4, 4) [m]; robot, tool and obstacles are shared.

    Raises:
        SpecError: the home configuration collides with the moved part (``seamplan plan`` of the moved
            spec refuses it in the same way).
    """
    cell = moved_cell(base.cell, T, fixed)
    wp = base.workpiece
    R, t = T[:3, :3], T[:3, 3]
    moved_wp = Workpiece(wp.vertices @ R.T + t, wp.faces, wp.tri_solid, wp.solid_names, wp.original_ids)
    part = tuple(
        Shape(s.name, s.kind, T @ s.T_world_shape, vertices=s.vertices, faces=s.faces) for s in wp.shapes
    )
    world = CollisionWorld(base.robot, base.tool, (*part, *cell.obstacles), margin=cell.planner.margin)
    seams = tuple(move_seams(list(base.seams), cell, T, fixed=fixed))
    ctx = Context(cell, base.robot, base.tool, moved_wp, world, seams, {})
    if not world.is_free(ctx.home):
        pairs = ", ".join(f"{a}-{b}" for a, b in world.colliding_pairs(ctx.home)[:3])
        raise SpecError(
            f"{cell.source}: planner.home is in collision with the moved part ({pairs}) (valid: a home "
            "clear of the part at every placement, or a grid that keeps the part away from it)"
        )
    return ctx


# ----------------------------------------------------------------------------------------------
# scoring
# ----------------------------------------------------------------------------------------------


def score_context(ctx: Context) -> dict:
    """The score of a cell: ``unreachable_length`` [m], ``reconfigurations``, ``gaps``,
    ``estimated_cycle_time`` [s], each as ``seamplan plan`` reports it in ``plan.json``.
    """  # noqa: D205
    sps = [plan_seam(ctx, seam, fast=True) for seam in ctx.seams]
    unreachable = 0.0
    for sp in sps:
        s, length = sp.states.s, float(sp.seam.length)
        for i0, i1 in sp.states.unreachable:
            if s[i0] < length:  # past the end of a closed seam (process.overlap): the start again
                unreachable += sp.seam.weld_measure(float(s[i0]), min(float(s[i1]), length))
    welds = [sp for sp in sps if np.any(sp.chosen >= 0)]
    estimated = 0.0
    if welds:
        ends = [sp.states.candidates.q[sp.chosen[sp.chosen >= 0][[0, -1]]] for sp in welds]
        estimated = cycle_time_estimate(
            cycle_time_model(ctx, welds[0].states),
            ctx.home,
            [(sp.best.time, e[0], e[1]) for sp, e in zip(welds, ends, strict=True)],
        )
    return {
        "unreachable_length": float(unreachable),
        "reconfigurations": sum(int(sp.solution.reconfigurations) for sp in sps),
        "gaps": sum(int(sp.solution.gaps) for sp in sps),
        "estimated_cycle_time": float(estimated),
    }


@dataclass(frozen=True)
class Base:
    """What a process loads once per spec: the cell at its own pose, its context and the fixed seams."""

    cell: Cell
    context: Context
    fixed: frozenset[str]


_BASES: dict[tuple[str, str], Base] = {}


def base_context(spec: str | os.PathLike, chash: str = "") -> Base:
    """The spec's cell and context, loaded once per process (cached by path and content hash)."""
    key = (os.fspath(spec), chash)
    if key not in _BASES:
        from pipeline.validation import read_yaml

        cell = load_spec(spec)
        raw, _ = read_yaml(cell.source)
        _BASES.clear()  # one spec at a time per process
        _BASES[key] = Base(cell, load_context(cell), fixed_seams(cell, raw if isinstance(raw, dict) else {}))
    return _BASES[key]


def score_point(base: Base, offset: tuple[float, float, float, float]) -> dict:
    """One row of ``placement.json``: the offset and its score (or its one-line error)."""
    row: dict = dict(zip(KEYS, (float(v) for v in offset), strict=True))
    try:
        ctx = moved_context(base.context, offset_transform(base.cell, offset), base.fixed)
        row.update(score_context(ctx), error=None)
    except SeamplanError as err:
        row.update(dict.fromkeys(SCORE), error=" ".join(str(err).split()))
    return row


def score_points(spec: str, chash: str, offsets: list, parent_pid: int | None = None) -> list[dict]:
    """Worker task: the rows of some offsets of one spec (the process pool's and Dask's task)."""
    die_with(parent_pid)
    base = base_context(spec, chash)
    return [score_point(base, tuple(o)) for o in offsets]


# ----------------------------------------------------------------------------------------------
# choosing the best
# ----------------------------------------------------------------------------------------------


def _rank(row: dict, cell_units: dict, index: int) -> tuple:
    L, A = LENGTH_UNITS[cell_units["length"]], ANGLE_UNITS[cell_units["angle"]]
    if row.get("error"):
        return (1, index)
    dist = math.hypot(row["dx"] * L, row["dy"] * L, row["dz"] * L)
    return (0, *(row[k] for k in SCORE), dist, abs(row["dyaw"] * A), index)


def best_row(rows: list[dict], units: dict) -> dict | None:
    """The lexicographically best row (see the module doc); None if every row failed."""
    ok = [(i, r) for i, r in enumerate(rows) if not r.get("error")]
    if not ok:
        return None
    return min(ok, key=lambda ir: _rank(ir[1], units, ir[0]))[1]


# ----------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------


def best_spec_text(cell: Cell, raw: dict, offset, fixed: frozenset[str], spec_name: str) -> str:
    """``<name>.best.yaml``: the spec with the offset added to its pose (files named absolutely)."""
    import yaml

    data = json.loads(json.dumps(raw))  # a deep copy with plain containers
    dx, dy, dz, dyaw = (float(v) for v in offset)
    data["name"] = cell.name
    for role, value in (("robot", cell.robot), ("tool", cell.tool)):
        if isinstance(value, Path):
            data[role] = str(value)
    if cell.solids:
        wp = data["workpiece"]
        pose = wp.setdefault("pose", {})
        xyz = [float(v) for v in pose.get("xyz", [0.0, 0.0, 0.0])]
        rpy = [float(v) for v in pose.get("rpy", [0.0, 0.0, 0.0])]
        pose["xyz"] = [xyz[0] + dx, xyz[1] + dy, xyz[2] + dz]
        pose["rpy"] = [rpy[0], rpy[1], rpy[2] + dyaw]
        listed = wp.get("solids") or []
        if isinstance(wp.get("file"), str):  # a CAD part: its bodies come first in cell.solids
            f = Path(wp["file"]).expanduser()
            wp["file"] = str((f if f.is_absolute() else cell.source.parent / f).resolve())
        for s, solid in zip(listed, cell.solids[len(cell.solids) - len(listed) :], strict=True):
            if isinstance(s, dict) and s.get("mesh") and solid.file is not None:
                s["mesh"]["file"] = str(solid.file)
    A = ANGLE_UNITS[cell.units["angle"]]
    c, s_ = math.cos(dyaw * A), math.sin(dyaw * A)
    for sm in data.get("seams") or []:
        if not isinstance(sm, dict) or sm.get("waypoints") is None or sm.get("name") in fixed:
            continue
        if cell.solids and (sm.get("frame") or "world") == "part":
            continue  # moves with workpiece.pose
        for w in sm["waypoints"]:  # a path that is the part: about the world origin
            x, y, z = (float(v) for v in w["xyz"])
            w["xyz"] = [c * x - s_ * y + dx, s_ * x + c * y + dy, z + dz]
            rpy = [float(v) for v in w.get("rpy", [0.0, 0.0, 0.0])]
            w["rpy"] = [rpy[0], rpy[1], rpy[2] + dyaw]
    base = cell.source.parent
    for ob in data.get("obstacles") or []:
        for v in ob.values() if isinstance(ob, dict) else ():
            if isinstance(v, dict) and isinstance(v.get("file"), str):
                f = Path(v["file"]).expanduser()
                v["file"] = str((f if f.is_absolute() else base / f).resolve())
    head = (
        f"# {cell.name} placed by `seamplan place {spec_name}`: offset dx {dx:g}, dy {dy:g}, dz {dz:g} "
        f"[{cell.units['length']}], dyaw {dyaw:g} [{cell.units['angle']}] from {cell.source}\n"
    )
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)


def _csv_bytes(rows: list[dict]) -> bytes:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k in COLUMNS})
    return buf.getvalue().encode()


def best_name(cell: Cell) -> str:
    """``<name>.best.yaml`` with the cell name made safe as a file name."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", str(cell.name)).lstrip(".") or "spec"
    return f"{name}.best.yaml"


@dataclass(frozen=True)
class PlaceResult:
    """What a ``seamplan place`` run did.

    Attributes:
        summary: the ``placement.json`` content.
        rows: the grid rows, in grid order.
        best: the best row (None if no point could be planned).
        spec_pose: the row of the spec's own pose.
        computed: placements scored in this run (the rest were reused from an earlier run).
        reused: placements taken from an earlier run's ``placement.json``.
        files: every file written (``placement.json`` first).
    """

    summary: dict
    rows: tuple[dict, ...]
    best: dict | None
    spec_pose: dict
    computed: int
    reused: int
    files: tuple[Path, ...]


def _previous(path: Path, chash: str, units: dict) -> dict[tuple, dict]:
    """Rows of an earlier run's placement.json for the same content hash and units, by offset."""
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(old, dict) or old.get("content_hash") != chash or old.get("units") != units:
        return {}
    out = {}
    for r in [*(old.get("grid") or []), *(old.get("refined") or []), old.get("spec_pose") or {}]:
        try:
            if all(k in r for k in COLUMNS):
                out[tuple(float(r[k]) for k in KEYS)] = {k: r[k] for k in COLUMNS}
        except (TypeError, ValueError):
            continue
    return out


def _chunks(todo: list, jobs: int) -> list[list]:
    size = max(1, min(CHUNK, math.ceil(len(todo) / (4 * jobs))))
    return [todo[i : i + size] for i in range(0, len(todo), size)]


class _Backend:
    """Scores offsets on the chosen backend, started on first use and kept up until :meth:`close`.

    ``jobs == 1`` without a scheduler scores in this process; else a spawn process pool (``jobs``
    workers) or Dask (``scheduler``), with chunks of up to :data:`CHUNK` offsets per task.
    """

    def __init__(self, spec: str, chash: str, jobs: int, scheduler: str | None) -> None:
        self.spec, self.chash, self.jobs, self.scheduler = spec, chash, jobs, scheduler
        self.ex = self.client = self.cluster = None
        self.tasks = 0

    def run(self, todo: list, record: Callable[[list[dict]], None]) -> None:
        """Score every offset of ``todo``; ``record`` gets the rows as they come (any order)."""
        if not todo:
            return
        if self.scheduler is not None:
            self._run_dask(todo, record)
        elif self.jobs == 1:
            base = base_context(self.spec, self.chash)
            for o in todo:
                record([score_point(base, o)])
        else:
            self._run_pool(todo, record)

    def _run_pool(self, todo: list, record) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        me = os.getpid()
        chunks = _chunks(todo, self.jobs)
        if self.ex is None:
            self.ex = ProcessPoolExecutor(
                max_workers=max(1, min(self.jobs, len(chunks))),
                mp_context=mp.get_context("spawn"),
                initializer=init_worker,
                initargs=(me,),
            )
        futs = [self.ex.submit(score_points, self.spec, self.chash, c, me) for c in chunks]
        try:
            for f in as_completed(futs):
                try:
                    record(f.result())
                except BrokenProcessPool as err:
                    raise PlanningError(
                        f"{self.spec}: a worker process died while scoring placements ({err}); the done "
                        "points are saved, re-run to resume"
                    ) from None
        except BaseException:
            terminate_workers(self.ex)
            self.ex.shutdown(wait=True, cancel_futures=True)
            self.ex = None
            raise

    def _run_dask(self, todo: list, record) -> None:
        from distributed import as_completed

        if self.client is None:
            self.client, self.cluster = dask_client(self.scheduler, self.jobs)
        client = self.client
        me = os.getpid() if self.cluster is not None else None
        n = self.jobs if self.cluster is not None else max(1, len(client.scheduler_info().get("workers", {})))
        token = f"{os.getpid()}-{time.time_ns()}"
        futs = []
        for c in _chunks(todo, n):
            key = f"seamplan-place-{self.tasks}-{token}"
            futs.append(client.submit(score_points, self.spec, self.chash, c, me, key=key, pure=False))
            self.tasks += 1
        try:
            for f in as_completed(futs):
                record(f.result())
        except BaseException:
            client.cancel(futs)
            raise

    def close(self) -> None:
        """Stop the pool or the Dask client (and the local cluster it started)."""
        if self.ex is not None:
            self.ex.shutdown(wait=True, cancel_futures=True)
            self.ex = None
        if self.client is not None:
            self.client.close()
            if self.cluster is not None:
                self.cluster.close()
            self.client = self.cluster = None


def refine_offsets(grid: Grid, centre: dict, k: int) -> list[tuple[float, float, float, float]]:
    """Round ``k`` (1, 2, ...) of the local refinement: the neighbours of ``centre`` (a row) at ± half
    (k = 1), a quarter (k = 2), ... of the grid step along every axis with more than one grid value
    (3^a - 1 offsets for a such axes; none if every axis has a single value).
    """  # noqa: D205
    deltas = []
    for ax in AXES:
        v = getattr(grid, ax)
        h = (max(v) - min(v)) / (len(v) - 1) if len(v) > 1 else 0.0
        deltas.append((-h / 2**k, 0.0, h / 2**k) if h > 0 else (0.0,))
    c = [float(centre[key]) for key in KEYS]
    out = []
    for d in itertools.product(*deltas):
        if any(d):
            out.append(tuple(ci + di for ci, di in zip(c, d, strict=True)))
    return out


def run_place(
    spec: str | os.PathLike,
    out_dir: str | os.PathLike,
    grid: Grid,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    refine: int = 0,
    on_start: Callable[[int, int], None] | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> PlaceResult:
    """Score every grid point (and the spec pose) and write the outputs (see the module docstring).

    Args:
        spec: the spec file.
        out_dir: output folder (created if missing).
        grid: the offsets, in the spec's units.
        jobs: worker processes; 1 scores in this process; default: the CPU count.
        scheduler: None (process pool), ``local-cluster`` or ``tcp://HOST:PORT`` (Dask).
        refine: rounds of local refinement around the best point (:func:`refine_offsets`); 0: none.
        on_start: called with (points to score in all, points reused from an earlier run): once
            for the grid, again whenever a refinement round adds points.
        on_progress: called with the number of placements just finished.

    Raises:
        SeamplanError: bad spec, grid, backend or output folder (one line); KeyboardInterrupt after
            saving the done points.
    """
    from pipeline import __version__
    from pipeline.app.placement_figures import heat_maps
    from pipeline.validation import read_yaml

    jobs = check_backend(jobs, scheduler)
    if not isinstance(refine, int) or isinstance(refine, bool) or not 0 <= refine <= MAX_REFINE:
        raise PlaceError(
            f"--refine {refine}: must be an integer 0..{MAX_REFINE} (rounds of local refinement)"
        )
    cell = load_spec(spec)
    spec_path = str(cell.source)
    raw, _ = read_yaml(cell.source)
    raw = raw if isinstance(raw, dict) else {}
    chash = content_hash(cell.source)
    out = prepare_out_dir(out_dir)
    best_yaml = out / best_name(cell)
    for p in (out / JSON_NAME, out / CSV_NAME, best_yaml):
        if p.exists() and p.samefile(cell.source):
            raise PlaceError(f"{p}: output would overwrite the spec; choose another -o")
    fixed = fixed_seams(cell, raw)
    units = {"length": cell.units["length"], "angle": cell.units["angle"]}
    points = grid.points()
    wanted = list(dict.fromkeys([*points, ZERO]))
    lock = lock_out_dir(out, "place")
    try:
        prev = _previous(out / JSON_NAME, chash, units)
        done = {o: prev[o] for o in wanted if o in prev}
        todo = [o for o in wanted if o not in done]
        reused = len(done)
        if on_start is not None:
            on_start(len(wanted), reused)
        meta = {
            "name": cell.name,
            "spec": spec_path,
            "content_hash": chash,
            "seamplan_version": __version__,
            "units": units,
            "axes": {k: list(getattr(grid, k)) for k in AXES},
        }

        refined: list[tuple] = []  # refinement offsets, in the order they were chosen

        def summary(complete: bool) -> dict:
            rows = [done[o] for o in points if o in done]
            extra = [done[o] for o in refined if o in done]
            best = best_row([*rows, *([done[ZERO]] if ZERO in done else []), *extra], units)
            return {
                **meta,
                "complete": complete,
                "points": len(points),
                "done": len(rows),
                "best": best,
                "spec_pose": done.get(ZERO),
                "grid": rows,
                "refine": refine,
                "refined": extra,
            }

        def save_partial() -> None:
            s = summary(False)
            with output_set():
                write_atomic(out / JSON_NAME, lambda f: f.write(_json_bytes(s)))
                write_atomic(out / CSV_NAME, lambda f: f.write(_csv_bytes(s["grid"])))

        last = [time.monotonic()]
        computed = [0]

        def record(rows: list[dict]) -> None:
            for r in rows:
                done[tuple(r[k] for k in KEYS)] = r
            computed[0] += len(rows)
            if on_progress is not None:
                on_progress(len(rows))
            checkpoint(f"place:{len(done)}/{len(wanted)}")
            if time.monotonic() - last[0] > SAVE_EVERY:
                save_partial()
                last[0] = time.monotonic()

        backend = _Backend(spec_path, chash, jobs, scheduler)
        try:
            backend.run(todo, record)
            total = len(wanted)
            for k in range(1, refine + 1):  # local refinement around the best so far
                centre = summary(False)["best"]
                if centre is None:
                    break
                new = [o for o in refine_offsets(grid, centre, k) if o not in refined and o not in wanted]
                refined.extend(new)
                done.update({o: prev[o] for o in new if o in prev and o not in done})
                more = [o for o in new if o not in done]
                total += len(new)
                if on_start is not None:
                    on_start(total, reused + len(new) - len(more))
                backend.run(more, record)
        except BaseException:
            if computed[0]:
                try:
                    save_partial()
                except SeamplanError:
                    pass
            raise
        finally:
            backend.close()
        s = summary(True)
        files = [out / JSON_NAME, out / CSV_NAME]
        with output_set():
            write_atomic(out / JSON_NAME, lambda f: f.write(_json_bytes(s)))
            write_atomic(out / CSV_NAME, lambda f: f.write(_csv_bytes(s["grid"])))
            for name, data in heat_maps(s, cell.name):
                files.append(write_atomic(out / name, lambda f, d=data: f.write(d)))
            if s["best"] is not None:
                text = best_spec_text(cell, raw, [s["best"][k] for k in KEYS], fixed, Path(spec).name)
                files.append(write_atomic(best_yaml, lambda f: f.write(text.encode())))
        for stale in set(out.glob("heatmap_dz*_dyaw*.png")) - set(files):  # planes of an earlier grid
            stale.unlink(missing_ok=True)
        return PlaceResult(
            s, tuple(s["grid"]), s["best"], s["spec_pose"], computed[0], len(done) - computed[0], tuple(files)
        )
    finally:
        os.close(lock)


def _json_bytes(obj) -> bytes:
    return (json.dumps(obj, indent=2) + "\n").encode()


__all__ = [
    "AXES",
    "COLUMNS",
    "KEYS",
    "LOCAL_CLUSTER",
    "SCORE",
    "Base",
    "Grid",
    "PlaceError",
    "PlaceResult",
    "base_context",
    "best_row",
    "best_spec_text",
    "refine_offsets",
    "fixed_seams",
    "moved_cell",
    "moved_context",
    "offset_transform",
    "parse_range",
    "run_place",
    "score_context",
    "score_point",
    "score_points",
]
