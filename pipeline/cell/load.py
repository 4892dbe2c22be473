"""``load_spec(path) -> Cell``: read, validate (pydantic) and convert a cell spec once to SI.

The YAML is validated by :mod:`pipeline.cell.schema` (unknown keys are errors with a "did you mean"),
then every length and angle is converted ONCE to SI (m, rad) into the frozen dataclasses of
:mod:`pipeline.cell.model`. Every problem is raised as a one-line :class:`~pipeline.errors.SpecError`
(format: :mod:`pipeline.validation`)::

    <file>: <key.path>: <problem> (valid: ...) [line N]

Mesh files are loaded here (fail fast): a missing file is a ``SpecError``; an unreadable, empty or
(for workpiece solids) non-watertight mesh is a :class:`~pipeline.errors.MeshError` naming the spec
file, the key path and the mesh file.
"""

from __future__ import annotations

import difflib
import math
import re
import stat
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.cell.cad import load_cad
from pipeline.cell.model import (
    ANGLE_UNITS,
    DEFAULTS,
    LENGTH_UNITS,
    MAX_PART_SIZE,
    MIN_PART_SIZE,
    PLAUSIBLE,
    TOOL_FLANGE,
    AutoJoints,
    Cell,
    Output,
    Planner,
    Process,
    SeamSpec,
    Solid,
)
from pipeline.cell.schema import OBSTACLE_KINDS, PoseM, SpecM
from pipeline.errors import MeshError, SpecError
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import make_T, pose_xyz_rpy
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir
from pipeline.validation import Reporter, keypath, read_yaml, validate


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


def _load_mesh(path: Path, rep: Reporter, key: str, watertight: bool) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) (file units) and faces (F, 3) of an STL/OBJ/PLY file via trimesh."""
    import trimesh

    _check_stl(path, rep, key)
    try:
        m = trimesh.load(str(path), force="mesh", process=False)  # unprocessed: NaN vertices still there
    except Exception as e:  # noqa: BLE001 - trimesh raises many types for corrupt files
        raise rep.error(key, f"cannot read mesh {path}: {type(e).__name__}: {e}", cls=MeshError) from None
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0 or len(m.vertices) == 0:
        raise rep.error(key, f"mesh {path} is empty (no triangles)", cls=MeshError)
    v = np.asarray(m.vertices, dtype=float)
    if not np.all(np.isfinite(v)):
        bad = int(np.count_nonzero(~np.isfinite(v).all(axis=1)))
        raise rep.error(
            key, f"mesh {path} has {bad} NaN/inf vertices", "finite vertex coordinates", cls=MeshError
        )
    m = trimesh.Trimesh(vertices=v, faces=np.asarray(m.faces), process=True)  # merged, as trimesh.load does
    if watertight and not m.is_watertight:
        raise rep.error(
            key,
            f"mesh {path} is not watertight (a workpiece solid must be a closed 2-manifold)",
            cls=MeshError,
        )
    if watertight and m.volume < 0:
        m.invert()
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def _check_stl(path: Path, rep: Reporter, key: str) -> None:
    """Refuse a binary STL whose size disagrees with its triangle count (trimesh's message misleads).

    A binary STL is an 80-byte header, a uint32 triangle count N and N 50-byte records: 84 + 50 N
    bytes. A file whose size matches is binary (its NaN/inf coordinates are counted here); one that does
    not and does not read as ASCII STL (``solid`` ... ``facet``) is truncated or invalid.
    """
    if path.suffix.lower() != ".stl":
        return
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(84)
        if len(head) >= 84:
            n = int(np.frombuffer(head[80:84], dtype="<u4")[0])
            if 84 + 50 * n == size:
                return
        else:
            n = None
        f.seek(0)
        start = f.read(4096)
    if start.lstrip().lower().startswith(b"solid") and b"facet" in start.lower():
        return  # ASCII STL: trimesh reads it
    found = f"found {size} bytes"
    if n is None:
        expected = "at least 84 bytes (80-byte header, uint32 triangle count)"
    else:
        expected = f"expected 84 + 50 x {n} = {84 + 50 * n} bytes for its {n} triangles"
    raise rep.error(
        key,
        f"mesh {path} is a truncated or invalid binary STL: {expected}, {found}",
        "a binary STL of 84 + 50 N bytes, or an ASCII STL",
        cls=MeshError,
    )


#: How docs/spec.md shows each plausible range: (scale from SI, unit shown).
_SHOWN = {
    "process.travel_speed": (1e3, "mm/s"),
    "process.spacing": (1e3, "mm"),
    "process.path_acc": (1.0, "m/s^2"),
    "process.path_jerk": (1.0, "m/s^3"),
    "planner.eps_cont": (1.0, "rad"),
    "output.rate": (1.0, "Hz"),
}


def _check_plausible(key: str, raw: float | None, si: float, units: dict[str, str], rep: Reporter) -> None:
    """Refuse a legal but absurd number (:data:`PLAUSIBLE`), with a units hint; ``raw`` as written."""
    lo, hi, si_unit = PLAUSIBLE[key]
    if raw is None or lo <= si <= hi:
        return
    scale, shown = _SHOWN[key]
    big = si > hi
    valid = f"{lo * scale:g} to {hi * scale:g} {shown}"
    if si_unit == "Hz":
        problem = f"{raw:g} Hz is implausible for a robot trajectory"
        valid += "; UR controllers run 125 Hz (CB3) and 500 Hz (e-series); omit it for the robot's rate"
    elif si_unit == "rad":
        written = f"{raw:g} {units['angle']}"
        problem = f"{written} = {si:.4g} rad is implausibly {'large' if big else 'small'}"
        alt = "deg" if big else "rad"
        if units["angle"] != alt:
            problem += f": did you mean {raw:g} {alt}? units: {{angle: {alt}}}"
        valid += f" ({math.degrees(lo):.3g} to {math.degrees(hi):.3g} deg)"
    else:
        suffix = si_unit[1:]  # "/s", "", "/s^2", "/s^3"
        written = f"{raw:g} {units['length']}{suffix}"
        if units["length"] != "m":
            written += f" = {si:.4g} {si_unit}"
        problem = f"{written} is implausibly {'large' if big else 'small'}"
        if key == "process.spacing" and not big:  # ~60 kB per waypoint to plan (pipeline.seams.extract)
            problem += f" ({1 / si:,.0f} waypoints and {60e3 / si / 1e9:,.0f} GB per metre of seam to plan)"
        alt = "mm" if big else "m"
        if units["length"] != alt:
            problem += f": did you mean {raw:g} {alt}{suffix}? units: {{length: {alt}}}"
        else:
            problem += ": wrong value?"
    raise rep.error(tuple(key.split(".")), problem, valid)


MESH_VALID = "an existing STL/OBJ/PLY file, relative to the spec"
CAD_VALID = "an existing STEP/STP, GLB/glTF, 3MF, OBJ, STL or PLY file, relative to the spec"


def _resolve_file(value: str, base: Path, rep: Reporter, loc: tuple, valid: str = MESH_VALID) -> Path:
    p = Path(value).expanduser()
    p = p if p.is_absolute() else base / p
    if p.exists() and not stat.S_ISREG(p.stat().st_mode):  # stat only: opening a FIFO would block
        raise rep.error(loc, f"not a regular file: {p} (a device, FIFO or folder)", valid)
    if not p.is_file():
        raise rep.error(loc, f"file not found: {p}", valid)
    return p.resolve()


def _resolve_resource(value: str, kind: str, base: Path, rep: Reporter, loc: tuple) -> str | Path:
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


def _unit_vec(v, rep: Reporter, loc: tuple) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise rep.error(loc, "must be a non-zero vector", "any vector with length > 0")
    return a / n


#: A cell name that is safe as a file name: ``outputs/<name>.mcap`` cannot leave ``outputs/``.
_SAFE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")


def _safe_name(name: str) -> str:
    """``name`` with every character outside letters, digits and ``-_.`` (and a leading dot) as ``_``."""
    out = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    return "_" + out[1:] if out.startswith(".") else out or "_"


def _order(value: str | list[str] | None, seams: list[str], rep: Reporter) -> str | tuple[str, ...]:
    """``planner.order`` checked against the spec's seam names (pieces ``name#k`` are checked later)."""
    if value is None:
        return DEFAULTS["planner.order"]
    if isinstance(value, str):
        return value
    seen: set[str] = set()
    for j, name in enumerate(value):
        if name.split("#", 1)[0] not in seams:
            close = difflib.get_close_matches(name, seams, n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise rep.error(
                ("planner", "order", j),
                f"unknown seam '{name}'{hint}",
                f"every seam once, as spec names or pieces name#k: {', '.join(seams)}",
            )
        if name in seen:
            raise rep.error(("planner", "order", j), f"seam '{name}' is listed twice", "every seam once")
        seen.add(name)
    return tuple(value)


def _convert(m: SpecM, source: Path, rep: Reporter) -> Cell:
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
    if wp is not None and wp.file is not None:  # a CAD part: one mesh solid per body
        path = _resolve_file(wp.file, base, rep, ("workpiece", "file"), CAD_VALID)
        try:
            part = load_cad(path, units=wp.units, scale=wp.scale)
        except SpecError as err:
            raise rep.error(("workpiece", "file"), str(err).replace(f"{path}: ", "", 1)) from None
        for solid in part.to_solids(T_world_part):
            names.append(solid.name)
            solids.append(solid)
            extents.append(np.asarray(solid.vertices))
    for i, s in enumerate(wp.solids if wp else []):
        loc = ("workpiece", "solids", i)
        key = keypath(loc)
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
            v, f = _load_mesh(path, rep, keypath((*loc, "mesh", "file")), watertight=True)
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
        common: dict[str, Any] = {"key": keypath(loc)}
        if sm.start is not None:
            common["start"] = part_point(sm.start)
        if sm.direction is not None:
            common["direction"] = R_wp @ _unit_vec(sm.direction, rep, (*loc, "direction"))
        if sm.clip:
            common["clip"] = tuple(
                (part_point(c.point), R_wp @ _unit_vec(c.normal, rep, (*loc, "clip", j, "normal")))
                for j, c in enumerate(sm.clip)
            )
        if sm.auto is not None:
            au = sm.auto
            if wp is None:
                raise rep.error(
                    loc, "an auto seam needs a workpiece", "add workpiece.file or workpiece.solids"
                )
            for j, ref in enumerate(au.between or []):
                if ref not in names:
                    close = difflib.get_close_matches(ref, names, n=1, cutoff=0.5)
                    hint = f"; did you mean '{close[0]}'?" if close else ""
                    raise rep.error(
                        (*loc, "auto", "between", j), f"unknown solid '{ref}'{hint}", ", ".join(names)
                    )
            opts = AutoJoints(
                kinds=None if au.kinds is None else tuple(au.kinds),
                sources=None if au.sources is None else tuple(au.sources),
                min_length=au.min_length * L if au.min_length is not None else AutoJoints().min_length,
                corner_angle=au.corner_angle * A
                if au.corner_angle is not None
                else AutoJoints().corner_angle,
            )
            seams.append(SeamSpec(sm.name, "auto", tuple(au.between or ()), auto=opts, **common))
        elif sm.intersection is not None or sm.on_surface is not None:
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
        overlap=d("process", "overlap", pr.overlap, L),
        air_speed_scale=d("process", "air_speed_scale", pr.air_speed_scale),
        pivot_speed=d("process", "pivot_speed", pr.pivot_speed, A),
        work_angle_tolerance=d("process", "work_angle_tolerance", pr.work_angle_tolerance, A),
        travel_angle_tolerance=d("process", "travel_angle_tolerance", pr.travel_angle_tolerance, A),
        max_angle_rate=d("process", "max_angle_rate", pr.max_angle_rate, A),
    )
    units = {"length": m.units.length, "angle": m.units.angle}
    for k in ("travel_speed", "spacing", "path_acc", "path_jerk"):
        _check_plausible(f"process.{k}", getattr(pr, k), getattr(process, k), units, rep)
    if abs(process.work_angle) >= math.pi / 2 or abs(process.travel_angle) >= math.pi / 2:
        which = "work_angle" if abs(process.work_angle) >= math.pi / 2 else "travel_angle"
        raise rep.error(("process", which), "must be strictly between -90 and 90 deg", "|angle| < 90 deg")
    for which in ("work_angle", "travel_angle"):
        tol = getattr(process, f"{which}_tolerance")
        if abs(getattr(process, which)) + tol >= math.pi / 2:
            raise rep.error(
                ("process", f"{which}_tolerance"),
                f"the window {which} ± {which}_tolerance must stay strictly between -90 and 90 deg",
                f"|{which}| + {which}_tolerance < 90 deg",
            )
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
        order=_order(pl.order, seam_names, rep),
        angle_step=d("planner", "angle_step", pl.angle_step, A),
        angle_weight=d("planner", "angle_weight", pl.angle_weight),
    )
    _check_plausible("planner.eps_cont", pl.eps_cont, planner.eps_cont, units, rep)
    output = Output(rate=m.output.rate)
    if output.rate is not None:
        _check_plausible("output.rate", m.output.rate, output.rate, units, rep)

    # --- obstacles (world frame) ----------------------------------------------------------------
    obstacles: list[Shape] = []
    onames: set[str] = set()
    for i, o in enumerate(m.obstacles):
        loc = ("obstacles", i)
        kind = next(k for k in OBSTACLE_KINDS if getattr(o, k) is not None)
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
            v, f = _load_mesh(path, rep, keypath((*loc, "mesh", "file")), watertight=False)
            shape = Shape(name, "mesh", pose(me.pose), vertices=v * (me.scale * L), faces=f)
        obstacles.append(shape)

    if m.name is not None and not _SAFE_NAME.fullmatch(m.name):
        raise rep.error(
            ("name",),
            f"{m.name!r} cannot name output files (outputs/<name>.mcap must stay in outputs/)",
            f"letters, digits, '-', '_' and '.', not starting with '.'; e.g. {_safe_name(m.name)!r}",
        )

    return Cell(
        name=m.name or _safe_name(source.stem),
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
    data, rep = read_yaml(path, SpecError, "spec")
    return _convert(validate(SpecM, data, rep, "spec"), rep.source, rep)


__all__ = ["load_spec"]
