"""One cell end to end: spec file → plan → timed trajectory → MCAP + ``plan.json`` (+ candidates .npz).

This is what ``seamplan plan`` and every ``seamplan batch`` worker run. Inputs and the output paths
are validated before any expensive stage; every file is written atomically (a temp file renamed
into place), so an interrupted run leaves nothing partial behind.
"""

from __future__ import annotations

import math
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.app import planner
from pipeline.app.planner import Context, Progress, SeamPlan, WeldOrder
from pipeline.app.recorded import record_of_plan
from pipeline.cell.load import load_spec
from pipeline.cell.model import Cell
from pipeline.errors import ExitCode, ExportError, SeamplanError, SpecError
from pipeline.geometry.arrays import merge_intervals
from pipeline.io.atomic import check_writable, output_set
from pipeline.io.mcap_write import urdf_tf_frames, write_mcap
from pipeline.io.npz import write_npz
from pipeline.io.plan_json import plan_json_path, without_timings, write_json
from pipeline.io.scene import scene_box, scene_cylinder, scene_line, scene_mesh, scene_sphere
from pipeline.motion.plan import Plan, TrackSegment
from pipeline.motion.timing import build_trajectory
from pipeline.motion.trajectory import SegmentInfo, Trajectory
from pipeline.planning.orientations import relative_turns
from pipeline.robot.description import resolve_model_file
from pipeline.robot.urdf import urdf_with_tool
from pipeline.testhooks import checkpoint

TF_RATE = 50.0  # [Hz] /tf publishing rate (joint states go at the controller rate)


@dataclass(frozen=True)
class JobResult:
    """Everything one ``seamplan plan`` run produced.

    Attributes:
        cell: the validated spec.
        context: robot, tool, workpiece, collision world, seams.
        seam_plans: per-seam planner results, in weld order (``planner.order``; ``given``: spec order).
        plan: track and bridge segments (None when nothing is reachable).
        trajectory: the timed trajectory.
        summary: the ``plan.json`` content.
        mcap: path of the MCAP file written.
        plan_json: path of the ``plan.json`` written.
        order: the weld sequence and its estimates (:func:`pipeline.app.planner.order_seams`).
    """

    cell: Cell
    context: Context
    seam_plans: tuple[SeamPlan, ...]
    plan: Plan | None
    trajectory: Trajectory
    summary: dict
    mcap: Path
    plan_json: Path
    order: WeldOrder | None = None


def default_output(cell: Cell) -> Path:
    """``outputs/<name>.mcap`` in the current folder; never outside ``outputs/``.

    The spec loader already refuses unsafe names; here, as a second line of defence, every path
    separator and control character of the name becomes ``_`` and leading dots are dropped
    (``../../x`` → ``_.._x``, ``/abs/x`` → ``_abs_x``), so the result is always a direct child of
    ``outputs``.
    """
    name = "".join("_" if ch in "/\\" or not ch.isprintable() else ch for ch in str(cell.name))
    name = name.lstrip(".") or "plan"
    return Path("outputs") / f"{name}.mcap"


MAX_SAMPLES = 2_000_000
"""Refuse a plan whose trajectory would have more samples than this (``BYTES_PER_SAMPLE`` each in the
MCAP: ~0.8 GB, and several times that in memory while timing and writing): almost always a unit
mistake in ``process.travel_speed`` or ``output.rate``."""

BYTES_PER_SAMPLE = 400
"""MCAP bytes per trajectory sample (joint state, its share of /tf at 50 Hz, indexes): the bundled
tee writes 1.4 MiB for 3860 samples."""


class OutputPathError(SeamplanError):
    """An output path is unusable as given (wrong suffix, equal to an input or another output)."""

    exit_code = ExitCode.BAD_INPUT


def check_mcap_suffix(mcap: Path) -> None:
    """``-o`` must name an ``.mcap`` file (OutputPathError otherwise)."""
    if mcap.suffix.lower() != ".mcap":
        raise OutputPathError(f"{mcap}: -o must end in .mcap (the plan.json goes beside it)")


def _same(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return a.samefile(b)
    except OSError:
        pass
    return os.path.abspath(a) == os.path.abspath(b)


def input_files(cell: Cell) -> list[tuple[str, Path]]:
    """(role, path) of every file the plan reads: spec, mesh files, robot and tool files."""
    out: list[tuple[str, Path]] = [("the spec", Path(cell.source))]
    out += [(f"mesh of {s.key or s.name}", Path(s.file)) for s in cell.solids if s.file is not None]
    try:  # obstacle meshes are not kept in the Cell: read their file keys from the spec itself
        import yaml

        data = yaml.safe_load(Path(cell.source).read_text()) or {}
        for i, ob in enumerate(data.get("obstacles") or []):
            for v in ob.values() if isinstance(ob, dict) else ():
                if isinstance(v, dict) and isinstance(v.get("file"), str):
                    f = Path(v["file"])
                    out.append((f"mesh of obstacles[{i}]", f if f.is_absolute() else cell.source.parent / f))
    except Exception:  # noqa: BLE001 - the spec loaded already; this is only an extra safety net
        pass
    for role, name in (("robot", cell.robot), ("tool", cell.tool)):
        try:
            out.append((f"the {role} file", resolve_model_file(name, role)))
        except SeamplanError:
            pass
    return out


def check_outputs_distinct(cell: Cell, outputs: list[Path]) -> None:
    """No output may be an input file or another output (OutputPathError naming both)."""
    for i, o in enumerate(outputs):
        for role, f in input_files(cell):
            if _same(o, f):
                raise OutputPathError(f"{o}: output would overwrite an input ({role} {f}); choose another -o")
        for o2 in outputs[:i]:
            if _same(o, o2):
                raise OutputPathError(f"{o}: the same file as another output ({o2}); choose another path")


def check_size(cell: Cell, seam_plans: list[SeamPlan], rate: float) -> None:
    """Refuse before timing/export when the trajectory would be huge (SpecError naming the cause).

    A lower bound of the sample count: the tracked arc length at ``process.travel_speed`` (bridges,
    approach and return only add to it) times the output rate.
    """
    tracked = 0.0
    for sp in seam_plans:
        s = sp.states.s
        tracked += sum(float(s[i1] - s[i0]) for i0, i1 in sp.runs())
    v = cell.process.travel_speed
    n = tracked / v * rate if v > 0 else math.inf
    if n > MAX_SAMPLES:
        mb = n * BYTES_PER_SAMPLE / 1e6
        raise SpecError(
            f"{cell.source}: the trajectory would have at least {n:,.0f} samples ({tracked * 1000:.1f} mm "
            f"of seam at process.travel_speed {v * 1000:g} mm/s, {rate:g} Hz; an MCAP of ~{mb:,.0f} MB) "
            f"> the limit of {MAX_SAMPLES:,}: check the units of process.travel_speed (mm/s in a mm "
            "spec) and output.rate"
        )


def ensure_dir(folder: Path) -> None:
    """Create an output folder (and parents) if missing; ExportError if that is impossible."""
    if folder.is_dir():
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExportError(f"{folder}: cannot create the output folder ({err.strerror or err})") from None


def _ranges(sp: SeamPlan) -> list[dict]:
    st, c = sp.states, sp.states.candidates
    out = []
    length = float(sp.seam.length)
    for i0, i1 in st.unreachable:
        if st.s[i0] >= length:  # past the end of a closed seam (process.overlap): the start again
            continue
        counts = c.counts[i0 : i1 + 1].sum(axis=0)
        reasons = {r: int(n) for r, n in zip(c.reasons, counts, strict=True) if n and r != "valid"}
        out.append(
            {
                "seam": sp.seam.name,
                "s0": float(st.s[i0]),
                "s1": min(float(st.s[i1]), length),
                "i0": i0,
                "i1": i1,
                "reasons": reasons,
            }
        )
    return out


def _path_stats(p) -> dict:
    return {
        "reconfigurations": int(p.reconfigurations),
        "estimated_time": float(p.time),
        "joint_distance": float(p.joint_distance),
    }


def _baselines(sp: SeamPlan) -> dict:
    if not sp.baselines:
        return {}
    rg = sp.baselines["random_greedy"]
    return {
        "random_greedy": {
            "distribution": {str(k): float(v) for k, v in sorted(rg.distribution.items())},
            "mean": float(rg.mean),
            "p_optimal": float(rg.p_optimal),
            "leaves": str(rg.leaves),
            "unweighted_mean": float(rg.unweighted_mean),
            "unweighted_p_optimal": float(rg.unweighted_p_optimal),
        },
        "nearest_ik": _path_stats(sp.baselines["nearest_ik"]),
        "ladder": _path_stats(sp.baselines["ladder"]),
    }


def _unreachable_spans(sp: SeamPlan, ranges: list[dict]) -> list[tuple[float, float]]:
    """The unreachable ranges [s0, s1] widened to the reachable waypoints next to them [m].

    Between the last reachable and the first unreachable waypoint nothing says where reach ends: that
    interval counts with the unreachable range, not as a hole.
    """
    s = sp.states.s
    out = []
    for r in ranges:
        i0, i1 = r["i0"], r["i1"]
        out.append((float(s[max(i0 - 1, 0)]), float(s[min(i1 + 1, len(s) - 1)])))
    return out


def _minus(h0: float, h1: float, spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """[h0, h1] without the union of ``spans``: the pieces longer than 1e-12 m."""
    pieces = [(h0, h1)]
    for u0, u1 in spans:
        pieces = [p for a, b in pieces for p in ((a, min(b, u0)), (max(a, u1), b))]
    return [(a, b) for a, b in pieces if b - a > 1e-12]


def _weld_coverage(seam_plans: list[SeamPlan], traj: Trajectory, ranges: dict) -> tuple[float, float, list]:
    """(welded [m], overlap [m], holes) of the tracks, per seam within [0, length] of its curve.

    ``welded`` is the joint length of the union of the track intervals inside [0, length] (corner
    pivots weld no length: :meth:`~pipeline.seams.extract.Seam.weld_measure`); ``overlap`` what the
    tracks weld past ``length`` on a closed seam (``process.overlap``, re-welding the start); a
    *hole* is a stretch of [0, length] no track welds that is not an unreachable range.
    """
    welded = overlap = 0.0
    holes = []
    for sp in seam_plans:
        length = float(sp.seam.length)
        tracks = [seg for seg in traj.segments if seg.kind == "track" and seg.seam == sp.seam.name]
        spans = sorted((max(0.0, seg.s0), seg.s1) for seg in tracks)
        overlap += sum(max(0.0, s1 - max(s0, length)) for s0, s1 in spans)
        covered = merge_intervals((s0, min(s1, length)) for s0, s1 in spans)
        welded += sum(sp.seam.weld_measure(s0, s1) for s0, s1 in covered)
        bounds = [0.0] + [x for c in covered for x in c] + [length]
        for h0, h1 in zip(bounds[::2], bounds[1::2], strict=True):
            for a, b in _minus(h0, h1, _unreachable_spans(sp, ranges[sp.seam.name])):
                holes.append({"seam": sp.seam.name, "s0": a, "s1": b})
    return welded, overlap, holes


def _fin(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _air_between_seams(plan: Plan | None, traj: Trajectory) -> float:
    """Duration [s] of the timed moves that are not on one seam: approach, transfers between seams, return."""
    if plan is None:
        return 0.0
    return float(
        sum(
            info.t1 - info.t0
            for seg, info in zip(plan.segments, traj.segments, strict=True)
            if info.kind == "bridge" and (seg.seam_from is None or seg.seam_from != seg.seam_to)
        )
    )


def _turn_rate(ctx: Context, plan: Plan | None, sp: SeamPlan) -> dict:
    """``max_turn_rate``: the fastest turn of the torch against its nominal frame along a seam [rad/s].

    The rotation between consecutive track points of ``R_nominal(s)ᵀ · R_tcp`` (the seam's own
    curvature left out) at travel speed: what the tracks weld (smoothed samples, inner points); {}
    without the plan.
    """
    if plan is None:
        return {}
    rate = 0.0
    for seg in plan.segments:
        if isinstance(seg, TrackSegment) and seg.seam == sp.seam.name and len(seg.s) > 1:
            _rel, ang = relative_turns(sp.seam.poses_at(seg.s)[:, :3, :3], seg.T_world_tcp[:, :3, :3])
            dt = np.diff(seg.s) / ctx.cell.process.travel_speed
            rate = max(rate, float(np.max(ang / dt)))
    return {"max_turn_rate": rate}


def build_summary(
    ctx: Context,
    seam_plans: list[SeamPlan],
    traj: Trajectory,
    timings: dict,
    *,
    order: WeldOrder | None = None,
    plan: Plan | None = None,
) -> dict:
    """The ``plan.json`` content (JSON-ready; ``num_optimal``, ``num_optimal_physical`` decimal strings).

    ``num_optimal`` counts the optimal lists of continuity states with 2π twins distinct;
    ``num_optimal_physical`` the distinct physical branch lists among them (twins merged, see
    :mod:`pipeline.planning.physical`). Both multiply over the reachable seams. With ``order`` (the
    weld sequence) the summary also has ``order``, ``order_method``, ``order_fallback``, ``sequence``,
    ``air_time``, ``air_time_given``, ``estimated_cycle_time_given`` and, with ``plan``,
    ``air_time_trajectory``
    (docs/spec.md, ``planner.order``).
    """
    seams = []
    ranges = {sp.seam.name: _ranges(sp) for sp in seam_plans}
    for sp in seam_plans:
        so, st = sp.solution, sp.states
        seams.append(
            {
                "name": sp.seam.name,
                "source": sp.seam.source,
                "length": float(sp.seam.weld_length),
                "path_length": float(sp.seam.length),
                "pivots": [{"s0": a, "s1": b, "angle": th} for a, b, th in sp.seam.pivots],
                "waypoints": int(st.candidates.n_waypoints),
                "inserted_waypoints": int(st.inserted),
                "candidates": int(st.candidates.q.shape[0]),
                "states": int(st.n_states),
                "reconfigurations": int(so.reconfigurations),
                "gaps": int(so.gaps),
                "num_optimal": str(so.num_optimal),
                "num_optimal_physical": str(sp.physical.num_optimal),
                "estimated_time": float(sp.best.time),
                "unreachable": ranges[sp.seam.name],
                "torch_angles": {**sp.torch_angles(ctx.cell), **_turn_rate(ctx, plan, sp)},
                "rejections": st.candidates.reason_totals(),
                "baselines": _baselines(sp),
                "timings": {k: round(v, 6) for k, v in sp.timings.items()},
            }
        )
    reachable = [sp.solution.num_optimal for sp in seam_plans if sp.solution.parts]
    num_optimal = math.prod(reachable) if reachable else 0  # seams are independent: counts multiply
    physical = [sp.physical.num_optimal for sp in seam_plans if sp.solution.parts]
    num_optimal_physical = math.prod(physical) if physical else 0
    segments = []
    for info in traj.segments:
        d = {"kind": info.kind, "t0": info.t0, "t1": info.t1, "label": info.label}
        if info.kind == "track":
            d.update(seam=info.seam, s0=_fin(info.s0), s1=_fin(info.s1), i0=info.i0, i1=info.i1)
        else:
            d["reason"] = info.reason
        segments.append(d)
    welded, overlap, holes = _weld_coverage(seam_plans, traj, ranges)
    by_name = {sp.seam.name: sp.seam for sp in seam_plans}
    estimated = planner.estimated_cycle_time(ctx, seam_plans)  # same scope as cycle_time
    return {
        "name": ctx.cell.name,
        "spec": str(ctx.cell.source),
        "T_world_part": np.asarray(ctx.cell.T_world_part).tolist(),
        "robot": ctx.robot.name,
        "kinematics": ctx.robot.family,
        "tool": ctx.tool.name,
        "calibration": None if ctx.robot.calibration is None else ctx.robot.calibration.hash,
        "reconfigurations": sum(int(sp.solution.reconfigurations) for sp in seam_plans),
        "gaps": sum(int(sp.solution.gaps) for sp in seam_plans),
        "num_optimal": str(num_optimal),
        "num_optimal_physical": str(num_optimal_physical),
        "waypoints": sum(int(sp.states.candidates.n_waypoints) for sp in seam_plans),
        "seam_length": sum(float(sp.seam.weld_length) for sp in seam_plans),
        "welded_length": float(welded),
        "overlap_length": float(overlap),
        "holes": holes,
        "hole_length": sum(by_name[h["seam"]].weld_measure(h["s0"], h["s1"]) for h in holes),
        "unreachable": [r for rs in ranges.values() for r in rs],
        "unreachable_length": sum(
            by_name[r["seam"]].weld_measure(r["s0"], r["s1"]) for rs in ranges.values() for r in rs
        ),
        "cycle_time": float(traj.duration),
        "estimated_cycle_time": float(estimated),
        "air_speed_scale": float(ctx.cell.process.air_speed_scale),
        **(
            {}
            if order is None
            else {
                "order": order.mode if isinstance(order.mode, str) else list(order.mode),
                "order_method": order.method,
                "order_fallback": order.fallback,
                "sequence": order.sequence(),
                "air_time": float(order.air),
                "air_time_given": float(order.air_given),
                "estimated_cycle_time_given": float(order.estimate_given),
                "air_time_trajectory": _air_between_seams(plan, traj),
            }
        ),
        "segments": segments,
        "slowdowns": [
            {
                "seam": sd.seam,
                "s0": sd.s0,
                "s1": sd.s1,
                "v_min": sd.v_min,
                "joint": sd.joint,
                "limit": sd.limit,
            }
            for sd in traj.slowdowns
        ],
        "baselines": {sp.seam.name: _baselines(sp) for sp in seam_plans},
        "seams": seams,
        "timings": {k: round(v, 6) for k, v in timings.items()},
        "rate": traj.rate,
        "samples": len(traj),
    }


def _scene(ctx: Context, seam_plans: list[SeamPlan], traj: Trajectory | None = None) -> list[dict]:
    """Scene entities: the part, obstacles, seam polylines and the TCP path (tracks green, bridges blue)."""
    out = []
    wp = ctx.workpiece
    if not wp.is_empty:
        out.append(scene_mesh("workpiece", wp.vertices, wp.faces))
    for sh in ctx.cell.obstacles:
        if sh.kind == "box":
            out.append(scene_box(f"obstacle/{sh.name}", sh.size, sh.T_world_shape))
        elif sh.kind == "sphere":
            out.append(scene_sphere(f"obstacle/{sh.name}", sh.radius, sh.T_world_shape))
        elif sh.kind in ("cylinder", "capsule"):
            out.append(scene_cylinder(f"obstacle/{sh.name}", sh.radius, sh.length, sh.T_world_shape))
        elif sh.kind == "halfspace":
            T = np.array(sh.T_world_shape)
            T[:3, 3] -= 0.0005 * T[:3, 2]
            out.append(scene_box(f"obstacle/{sh.name}", (2.0, 2.0, 0.001), T, color=(0.4, 0.4, 0.4, 0.3)))
        elif sh.kind == "mesh":
            out.append(scene_mesh(f"obstacle/{sh.name}", sh.vertices, sh.faces, T_world=sh.T_world_shape))
    for sp in seam_plans:
        out.append(scene_line(f"seam/{sp.seam.name}", sp.seam.points))
    if traj is not None and len(traj):  # where the TCP really goes: FK of the samples, per segment
        p = ctx.robot.fk_tcp_batch(traj.q, ctx.tool)[:, :3, 3]
        for i, info in enumerate(traj.segments):
            k0, k1 = info.k0, min(info.k1 + 1, len(traj))  # + 1: the strips join up
            if k1 - k0 < 2:
                continue
            if info.kind == "track":
                out.append(scene_line(f"tcp/{i} track {info.seam}", p[k0:k1], (0.1, 0.8, 0.2, 1.0), 0.003))
            else:
                out.append(scene_line(f"tcp/{i} bridge", p[k0:k1], (0.2, 0.5, 1.0, 0.8), 0.001))
    return out


def write_candidates(path: Path, ctx: Context, seam_plans: list[SeamPlan]) -> Path:
    """The ``--candidates`` .npz: every waypoint's configurations, states and the chosen one.

    Keys: ``T_world_tcp`` (N,4,4), ``T_tool0_tcp`` (4,4), ``T_world_base`` (4,4), ``waypoint`` (M,),
    ``q`` (M,6) [rad], ``state`` (M,), ``chosen`` (N,) candidate index or -1; plus ``s`` (N,) [m],
    ``seam`` (N,) seam index, ``seam_names``, ``branch`` (M,), ``reasons`` and ``counts`` (N, R).
    ``T_world_tcp`` is the **nominal** frame of each waypoint; each candidate's torch orientation is
    its sample's: ``orientation`` (M,) sample index, ``work_angle``, ``travel_angle``, ``spin`` (M,)
    [rad] (the sampled angles, nominal + deviation), so the candidate's TCP pose is
    ``T_world_tcp[waypoint] · (Rx(w0) Ry(t0))ᵀ · Rx(work_angle) Ry(travel_angle) Rz(spin)``.
    Waypoints of all seams are concatenated in order; states are offset so labels are unique.
    """
    Ts, wps, qs, sts, chosen, s, seam_idx, branch, counts = [], [], [], [], [], [], [], [], []
    orient, angles = [], []
    n_off = m_off = st_off = 0
    for k, sp in enumerate(seam_plans):
        st, c = sp.states, sp.states.candidates
        Ts.append(st.Ts_world_tcp)
        wps.append(c.waypoint + n_off)
        qs.append(c.q)
        sts.append(st.state + st_off)
        chosen.append(np.where(sp.chosen >= 0, sp.chosen + m_off, -1))
        s.append(st.s)
        seam_idx.append(np.full(c.n_waypoints, k))
        branch.append(c.branch)
        counts.append(c.counts)
        orient.append(c.spin)
        angles.append(sp.sampled_angles(ctx.cell))
        n_off += c.n_waypoints
        m_off += c.q.shape[0]
        st_off += st.n_states
    reasons = sorted({r for sp in seam_plans for r in sp.states.candidates.reasons})
    full = []
    for sp, cnt in zip(seam_plans, counts, strict=True):
        col = [reasons.index(r) for r in sp.states.candidates.reasons]
        a = np.zeros((cnt.shape[0], len(reasons)), dtype=np.int64)
        a[:, col] = cnt
        full.append(a)
    arrays = {
        "T_world_tcp": np.concatenate(Ts),
        "T_tool0_tcp": np.asarray(ctx.tool.T_tool0_tcp),
        "T_world_base": np.asarray(ctx.robot.T_world_base),
        "waypoint": np.concatenate(wps),
        "q": np.concatenate(qs),
        "state": np.concatenate(sts),
        "chosen": np.concatenate(chosen),
        "s": np.concatenate(s),
        "seam": np.concatenate(seam_idx),
        "seam_names": np.array([sp.seam.name for sp in seam_plans]),
        "branch": np.concatenate(branch),
        "reasons": np.array(reasons),
        "counts": np.concatenate(full),
        "orientation": np.concatenate(orient),
        "work_angle": np.concatenate(angles)[:, 0],
        "travel_angle": np.concatenate(angles)[:, 1],
        "spin": np.concatenate(angles)[:, 2],
    }

    return write_npz(path, arrays)


NOTHING_REACHABLE_EXIT = ExitCode.NOTHING_REACHABLE
"""Exit code of ``seamplan plan`` when every seam waypoint is unreachable (files are still written)."""


def hold_trajectory(q: np.ndarray, joint_names, rate: float) -> Trajectory:
    """A one-sample trajectory that holds ``q`` (6,) [rad]: the plan when nothing can be welded."""
    info = SegmentInfo(
        kind="bridge", t0=0.0, t1=0.0, label="hold at home", reason="nothing reachable", k0=0, k1=1
    )
    q = np.asarray(q, dtype=float)[None]
    z = np.zeros_like(q)
    return Trajectory(
        t=np.zeros(1),
        q=q,
        qd=z,
        qdd=z,
        segment=np.zeros(1, dtype=np.int64),
        on_seam=np.zeros(1, dtype=bool),
        s=np.full(1, np.nan),
        segments=(info,),
        joint_names=joint_names,
        rate=rate,
    )


def run_plan(
    spec: str | Path,
    out: str | Path | None = None,
    *,
    candidates: str | Path | None = None,
    progress: Progress | None = None,
) -> JobResult:
    """Plan one spec end to end and write its files.

    Args:
        spec: the spec file.
        out: MCAP path; default ``outputs/<name>.mcap`` (the folder is created).
        candidates: optional ``.npz`` path for the candidate dump.
        progress: called with a short stage name as the run advances.

    Raises:
        SeamplanError: any bad input, planning failure or unwritable output (one-line message).
    """
    report = progress or (lambda _m: None)
    t_all = time.perf_counter()
    timings: dict[str, float] = {}
    if out is not None:
        check_mcap_suffix(Path(out))
    report("spec")
    t0 = time.perf_counter()
    cell = load_spec(spec)
    timings["spec"] = time.perf_counter() - t0
    mcap = Path(out) if out is not None else default_output(cell)
    check_outputs_distinct(
        cell, [mcap, plan_json_path(mcap), *([Path(candidates)] if candidates is not None else [])]
    )

    def say(stage: str) -> None:
        report(stage)
        checkpoint(f"plan:{mcap.stem}:{stage}")

    ensure_dir(mcap.parent)
    check_writable(mcap)
    check_writable(plan_json_path(mcap))
    if candidates is not None:
        check_writable(Path(candidates))
    ctx = planner.load_context(cell, progress=say)
    timings.update(ctx.timings)
    order = planner.order_seams(ctx, progress=say)  # every seam planned (each variant tried), in weld order
    seam_plans = order.seam_plans
    timings["order"] = ctx.timings.get("order", 0.0)
    for sp in seam_plans:
        for k, v in sp.timings.items():
            timings[k] = timings.get(k, 0.0) + v
    pr, robot = cell.process, ctx.robot
    rate = cell.output.rate or robot.controller_rate
    if any(sp.runs() for sp in seam_plans):
        check_size(cell, seam_plans, rate)
        say("bridges")
        t0 = time.perf_counter()
        order, plan = planner.plan_in_order(ctx, order, progress=say)  # a failed move: re-ordered
        seam_plans = order.seam_plans
        timings["bridges"] = time.perf_counter() - t0
        say("timing")
        t0 = time.perf_counter()
        traj = build_trajectory(
            plan,
            robot.vel,
            robot.acc,
            robot.jerk,
            travel_speed=pr.travel_speed,
            path_acc=pr.path_acc,
            path_jerk=pr.path_jerk,
            rate=rate,
            air_speed_scale=pr.air_speed_scale,
        )
    else:  # nothing reachable: the files still say why (plan.json "unreachable"); the robot stays home
        t0 = time.perf_counter()
        plan = None
        traj = hold_trajectory(ctx.home, robot.joint_names, rate)
    timings["timing"] = time.perf_counter() - t0
    say("export")
    t0 = time.perf_counter()
    summary = build_summary(ctx, seam_plans, traj, timings, order=order, plan=plan)
    from pipeline import __version__

    metadata = {
        "spec_file": str(cell.source),
        "spec": Path(cell.source).read_text(),
        "robot": robot.name,
        "robot_file": str(robot.path),
        "tool": ctx.tool.name,
        "tool_file": str(ctx.tool.path),
        "seamplan_version": __version__,
        "python": platform.python_version(),
        "reconfigurations": str(summary["reconfigurations"]),
        "num_optimal": summary["num_optimal"],
    }
    # one set: MCAP, --candidates and plan.json appear together (renamed in this order) or not at all
    with output_set():
        description = urdf_with_tool(robot.urdf, ctx.tool)
        write_mcap(
            mcap,
            traj,
            urdf=description,
            tf_frames=urdf_tf_frames(description, robot.joint_names),
            scene=_scene(ctx, seam_plans, traj),
            metadata=metadata,
            # plan.json minus wall-clock times: the MCAP stays deterministic
            summary=without_timings(summary),
            record=record_of_plan(ctx, seam_plans),
            tf_max_rate=TF_RATE,
        )
        if candidates is not None:
            write_candidates(Path(candidates), ctx, seam_plans)
        timings["export"] = time.perf_counter() - t0
        timings["total"] = time.perf_counter() - t_all
        summary["timings"] = {k: round(v, 6) for k, v in timings.items()}
        pj = write_json(plan_json_path(mcap), summary)
    return JobResult(cell, ctx, tuple(seam_plans), plan, traj, summary, mcap, pj, order)


__all__ = [
    "MAX_SAMPLES",
    "NOTHING_REACHABLE_EXIT",
    "JobResult",
    "OutputPathError",
    "build_summary",
    "default_output",
    "run_plan",
    "write_candidates",
]
