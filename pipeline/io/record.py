"""The plan record: what ``verify`` and ``report`` need, stored inside the MCAP so the file stands alone.

A :class:`PlanRecord` holds the cell as it was planned (the robot and tool files' text, the part mesh,
each solid's own mesh, the obstacles, the collision margin, the process tolerances and stand-off), every
seam's waypoints with their torch frames, its kind and the solids it joins (or lies on), and every
seam's state-chart data (:class:`~pipeline.planning.chart.StateChart`). With it,
``seamplan verify FILE.mcap`` and ``seamplan report FILE.mcap`` work after the spec was moved or
deleted, and can never disagree with the plan because the spec or the code changed since.

Storage (MCAP attachments, all with log time = the trajectory's t = 0, so files stay byte-identical):

* ``seamplan/record.json``: format version, names, texts and scalars, and the list of arrays;
* ``seamplan/record/<key>.npy.zst``: one array each, ``numpy.save`` format (little-endian, no pickle),
  zstd-compressed (level 3; MCAP does not compress attachments itself).

SI units throughout (m, rad); poses are ``T_world_*`` (4, 4) in the world frame (= ``base_link``).

Format versions: ``2`` added the solids' meshes, the stand-off and each seam's kind and solids (what
``verify`` needs to check the TCP against the part's joint). A format ``1`` record (seamplan before
that) still decodes, with no solids (``PlanRecord.format_version == "1"``): ``verify`` then leaves out
the joint row and says so. Fields added later within a format are optional keys of ``record.json``,
read with their defaults from a record written before them (an older seamplan ignores them):
``air_speed_scale``, each seam's ``breaks``, and the torch-angle window (``work_angle``,
``travel_angle``, ``work_angle_tolerance``, ``travel_angle_tolerance``, ``tool_spin``; absent: 0 and
None, i.e. no window, and verify checks the nominal frames as before) with ``max_angle_rate``
(absent: None, the turn rate is not checked).
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from pipeline.errors import ExportError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.shapes import Shape
from pipeline.planning.chart import StateBars, StateChart

RECORD_VERSION = "2"
READABLE_VERSIONS = ("1", RECORD_VERSION)
RECORD_JSON = "seamplan/record.json"
ARRAY_PREFIX = "seamplan/record/"
ARRAY_SUFFIX = ".npy.zst"
NPY_ZSTD = "application/x-npy+zstd"


@dataclass(frozen=True, eq=False)
class SeamRecord:
    """One seam as planned.

    Attributes:
        name: seam name.
        s: (N,) arc length of each waypoint [m], strictly increasing (inserted waypoints included).
        Ts_world_tcp: (N, 4, 4) nominal torch frame at each waypoint (tool spin not applied).
        points: (P, 3) the seam polyline [m] (for pictures).
        kind: ``intersection``, ``surface`` or ``waypoints`` (``""``: unknown, a format 1 record).
        solids: names of the solids the seam joins (intersection: both, spec order), or lies on
            (surface: one); ``()`` for a waypoint path (no part) or a format 1 record.
        breaks: arc lengths [m] where the seam's poses are only continuous, not smooth: the ends of
            its corner pivots (the reference poses are interpolated piecewise between them);
            ``()`` for a smooth seam or a record written before pivots existed.
    """

    name: str
    s: np.ndarray
    Ts_world_tcp: np.ndarray
    points: np.ndarray
    kind: str = ""
    solids: tuple[str, ...] = ()
    breaks: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "solids", tuple(map(str, self.solids)))
        object.__setattr__(self, "breaks", tuple(map(float, self.breaks)))
        object.__setattr__(self, "s", readonly(self.s, float))
        object.__setattr__(self, "Ts_world_tcp", readonly(self.Ts_world_tcp, float))
        object.__setattr__(self, "points", readonly(self.points, float))
        n = self.s.shape[0]
        if self.s.ndim != 1 or self.Ts_world_tcp.shape != (n, 4, 4) or self.points.ndim != 2:
            raise ValueError(
                f"pipeline.io.record.SeamRecord {self.name}: s (N,), Ts_world_tcp (N, 4, 4), points (P, 3)"
            )


@dataclass(frozen=True, eq=False)
class PlanRecord:
    """The cell and seams a trajectory file was planned for (see the module docstring).

    Attributes:
        cell: cell name (the spec's ``name``).
        robot: robot name; ``robot_yaml`` is its ``robot.yaml`` text.
        robot_yaml: the robot file's text (limits, kinematics, collision primitives).
        tool: tool name; ``tool_yaml`` is its file's text.
        tool_yaml: the tool file's text (TCP, collision primitives).
        part_vertices: (V, 3) part mesh vertices in the world [m] (V = 0: no part).
        part_faces: (F, 3) part mesh triangles.
        obstacles: obstacle shapes in the world frame.
        margin: collision margin of the plan [m].
        travel_speed: weld travel speed along the seam [m/s].
        path_tolerance: allowed TCP position deviation while welding [m].
        angle_tolerance: allowed TCP orientation deviation while welding [rad].
        free_spin: the torch may spin about its axis (``planner.tool_spin``): orientation about z_tcp
            is not checked.
        seams: every seam, in plan order.
        charts: state-chart data of every seam with at least one reachable waypoint.
        solids: each solid of the workpiece as its own closed mesh (kind ``mesh``, named as in the
            spec, world frame, faceted as for the union) — the part's surfaces a seam joins.
        standoff: ``process.standoff`` [m]: the TCP is this far back along -z_tcp from the point that
            should lie on the joint (0 for a torch, whose TCP is the wire tip on the joint).
        air_speed_scale: ``process.air_speed_scale``, the fraction of the joint limits every move off
            the seam uses; None in records written before it was stored.
        work_angle: ``process.work_angle`` w0 [rad]: the nominal torch frame on a seam is
            ``F · Rx(w0) · Ry(t0)`` (F the seam frame, :mod:`pipeline.planning.orientations`).
        travel_angle: ``process.travel_angle`` t0 [rad].
        work_angle_tolerance: half-width [rad] of the work-angle window (0: none).
        travel_angle_tolerance: half-width [rad] of the travel-angle window (0: none).
        tool_spin: ``planner.tool_spin`` (min, max, step) [rad], or None (no spin, or a record written
            before it was stored: see ``free_spin``).
        max_angle_rate: ``process.max_angle_rate`` [rad/s], or None (a record written before it).
        format_version: the record format the file was written with (``"1"``: no solids, no stand-off).
    """

    cell: str
    robot: str
    robot_yaml: str
    tool: str
    tool_yaml: str
    part_vertices: np.ndarray
    part_faces: np.ndarray
    obstacles: tuple[Shape, ...]
    margin: float
    travel_speed: float
    path_tolerance: float
    angle_tolerance: float
    free_spin: bool
    seams: tuple[SeamRecord, ...]
    charts: tuple[StateChart, ...]
    solids: tuple[Shape, ...] = ()
    standoff: float = 0.0
    air_speed_scale: float | None = None
    work_angle: float = 0.0
    travel_angle: float = 0.0
    work_angle_tolerance: float = 0.0
    travel_angle_tolerance: float = 0.0
    tool_spin: tuple[float, float, float] | None = None
    max_angle_rate: float | None = None
    format_version: str = RECORD_VERSION

    def __post_init__(self) -> None:
        object.__setattr__(self, "solids", tuple(self.solids))
        object.__setattr__(self, "part_vertices", readonly(np.reshape(self.part_vertices, (-1, 3)), float))
        object.__setattr__(self, "part_faces", readonly(np.reshape(self.part_faces, (-1, 3)), np.int64))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "seams", tuple(self.seams))
        object.__setattr__(self, "charts", tuple(self.charts))
        if self.tool_spin is not None:
            spin = tuple(map(float, self.tool_spin))
            if len(spin) != 3:
                raise ValueError(f"pipeline.io.record.PlanRecord: tool_spin is (min, max, step), got {spin}")
            object.__setattr__(self, "tool_spin", spin)


# ----------------------------------------------------------------------------------------------
# encoding


def _npy_zst(a: np.ndarray) -> bytes:
    import zstandard

    buf = io.BytesIO()
    arr = np.asarray(a)
    np.save(buf, arr.astype(arr.dtype.newbyteorder("<")), allow_pickle=False)
    return zstandard.ZstdCompressor(level=3).compress(buf.getvalue())


def _from_npy_zst(data: bytes) -> np.ndarray:
    import zstandard

    return np.load(io.BytesIO(zstandard.ZstdDecompressor().decompress(data)), allow_pickle=False)


def _shape_json(sh: Shape, arrays: dict[str, np.ndarray], key: str) -> dict:
    arrays[f"{key}/T_world_shape"] = sh.T_world_shape
    d = {"name": sh.name, "kind": sh.kind, "size": list(map(float, sh.size)), "radius": float(sh.radius)}
    d["length"] = float(sh.length)
    if sh.kind == "mesh":
        arrays[f"{key}/vertices"] = sh.vertices
        arrays[f"{key}/faces"] = sh.faces
    return d


def _chart_json(c: StateChart, arrays: dict[str, np.ndarray], key: str) -> dict:
    for name in ("s", "path_lane", "counts"):
        arrays[f"{key}/{name}"] = getattr(c, name)
    for name in ("family", "first", "last", "branch", "copies", "lane"):
        arrays[f"{key}/bars/{name}"] = getattr(c.bars, name)
    return {
        "seam": c.seam,
        "reasons": list(c.reasons),
        "unreachable": [list(r) for r in c.unreachable],
        "reconfiguration_steps": [list(r) for r in c.reconfiguration_steps],
        "n_states": c.n_states,
        "n_candidates": c.n_candidates,
        "reconfigurations": c.reconfigurations,
        "num_optimal": c.num_optimal,
    }


def encode_record(rec: PlanRecord) -> Iterator[tuple[str, str, bytes]]:
    """The attachments of a record: (name, media type, data), JSON first, arrays in a fixed order."""
    arrays: dict[str, np.ndarray] = {"part/vertices": rec.part_vertices, "part/faces": rec.part_faces}
    obstacles = [_shape_json(sh, arrays, f"obstacles/{k}") for k, sh in enumerate(rec.obstacles)]
    seams = []
    for k, sr in enumerate(rec.seams):
        for name in ("s", "Ts_world_tcp", "points"):
            arrays[f"seams/{k}/{name}"] = getattr(sr, name)
        seams.append({"name": sr.name, "kind": sr.kind, "solids": list(sr.solids), "breaks": list(sr.breaks)})
    solids = [_shape_json(sh, arrays, f"solids/{k}") for k, sh in enumerate(rec.solids)]
    charts = [_chart_json(c, arrays, f"charts/{k}") for k, c in enumerate(rec.charts)]
    doc = {
        "format_version": RECORD_VERSION,
        "cell": rec.cell,
        "robot": rec.robot,
        "robot_yaml": rec.robot_yaml,
        "tool": rec.tool,
        "tool_yaml": rec.tool_yaml,
        "margin": float(rec.margin),
        "travel_speed": float(rec.travel_speed),
        "path_tolerance": float(rec.path_tolerance),
        "angle_tolerance": float(rec.angle_tolerance),
        "free_spin": bool(rec.free_spin),
        "standoff": float(rec.standoff),
        "air_speed_scale": None if rec.air_speed_scale is None else float(rec.air_speed_scale),
        "work_angle": float(rec.work_angle),
        "travel_angle": float(rec.travel_angle),
        "work_angle_tolerance": float(rec.work_angle_tolerance),
        "travel_angle_tolerance": float(rec.travel_angle_tolerance),
        "tool_spin": None if rec.tool_spin is None else list(rec.tool_spin),
        "max_angle_rate": None if rec.max_angle_rate is None else float(rec.max_angle_rate),
        "obstacles": obstacles,
        "solids": solids,
        "seams": seams,
        "charts": charts,
        "arrays": list(arrays),
    }
    yield RECORD_JSON, "application/json", json.dumps(doc, allow_nan=False, sort_keys=True).encode()
    for key, a in arrays.items():
        yield f"{ARRAY_PREFIX}{key}{ARRAY_SUFFIX}", NPY_ZSTD, _npy_zst(a)


def decode_record(attachments: Mapping[str, bytes], source: str) -> PlanRecord | None:
    """The record from a file's attachments (name -> data); None if the file has none (older files).

    Raises:
        ExportError: a record is present but incomplete or inconsistent (names ``source``).
    """
    if RECORD_JSON not in attachments:
        return None
    try:
        doc = json.loads(attachments[RECORD_JSON])
        version = doc.get("format_version")
        if version not in READABLE_VERSIONS:
            raise ValueError(f"record format {version!r}, this seamplan reads {', '.join(READABLE_VERSIONS)}")
        new = version != "1"
        arr = {k: _from_npy_zst(attachments[f"{ARRAY_PREFIX}{k}{ARRAY_SUFFIX}"]) for k in doc["arrays"]}

        def shape(d: dict, key: str) -> Shape:
            mesh = d["kind"] == "mesh"
            return Shape(
                name=d["name"],
                kind=d["kind"],
                T_world_shape=arr[f"{key}/T_world_shape"],
                size=tuple(d["size"]),
                radius=d["radius"],
                length=d["length"],
                vertices=arr[f"{key}/vertices"] if mesh else None,
                faces=arr[f"{key}/faces"] if mesh else None,
            )

        def chart(d: dict, key: str) -> StateChart:
            bars = StateBars(
                *(arr[f"{key}/bars/{n}"] for n in ("family", "first", "last", "branch", "copies", "lane"))
            )
            return StateChart(
                seam=d["seam"],
                s=arr[f"{key}/s"],
                bars=bars,
                path_lane=arr[f"{key}/path_lane"],
                reasons=tuple(d["reasons"]),
                counts=arr[f"{key}/counts"],
                unreachable=tuple((int(a), int(b)) for a, b in d["unreachable"]),
                reconfiguration_steps=tuple((int(a), int(b)) for a, b in d["reconfiguration_steps"]),
                n_states=int(d["n_states"]),
                n_candidates=int(d["n_candidates"]),
                reconfigurations=int(d["reconfigurations"]),
                num_optimal=str(d["num_optimal"]),
            )

        return PlanRecord(
            cell=doc["cell"],
            robot=doc["robot"],
            robot_yaml=doc["robot_yaml"],
            tool=doc["tool"],
            tool_yaml=doc["tool_yaml"],
            part_vertices=arr["part/vertices"],
            part_faces=arr["part/faces"],
            obstacles=tuple(shape(d, f"obstacles/{k}") for k, d in enumerate(doc["obstacles"])),
            margin=float(doc["margin"]),
            travel_speed=float(doc["travel_speed"]),
            path_tolerance=float(doc["path_tolerance"]),
            angle_tolerance=float(doc["angle_tolerance"]),
            free_spin=bool(doc["free_spin"]),
            seams=tuple(
                SeamRecord(
                    d["name"],
                    arr[f"seams/{k}/s"],
                    arr[f"seams/{k}/Ts_world_tcp"],
                    arr[f"seams/{k}/points"],
                    kind=str(d["kind"]) if new else "",
                    solids=tuple(map(str, d["solids"])) if new else (),
                    breaks=tuple(map(float, d.get("breaks", ()))),
                )
                for k, d in enumerate(doc["seams"])
            ),
            charts=tuple(chart(d, f"charts/{k}") for k, d in enumerate(doc["charts"])),
            solids=tuple(shape(d, f"solids/{k}") for k, d in enumerate(doc["solids"])) if new else (),
            standoff=float(doc["standoff"]) if new else 0.0,
            air_speed_scale=None if doc.get("air_speed_scale") is None else float(doc["air_speed_scale"]),
            work_angle=float(doc.get("work_angle", 0.0)),
            travel_angle=float(doc.get("travel_angle", 0.0)),
            work_angle_tolerance=float(doc.get("work_angle_tolerance", 0.0)),
            travel_angle_tolerance=float(doc.get("travel_angle_tolerance", 0.0)),
            tool_spin=None if doc.get("tool_spin") is None else tuple(map(float, doc["tool_spin"])),
            max_angle_rate=None if doc.get("max_angle_rate") is None else float(doc["max_angle_rate"]),
            format_version=str(version),
        )
    except Exception as err:  # noqa: BLE001 - any damage (missing key, bad npy, zstd) is one error
        raise ExportError(
            f"{source}: the plan record ({RECORD_JSON}) is damaged: {type(err).__name__}: {err}"
        ) from None


__all__ = ["RECORD_JSON", "RECORD_VERSION", "PlanRecord", "SeamRecord", "decode_record", "encode_record"]
