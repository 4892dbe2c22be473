"""Pictures of a planned trajectory file: state chart (paper Fig. 4), joints, TCP speed, 3D view, index.html.

``make_report(mcap, out_dir)`` reads the MCAP (trajectory, metadata), re-plans the seams from the
spec recorded in its metadata (``spec_file``; ``spec=`` overrides; planning is deterministic, so the
candidates and states are those the file was planned from; a mismatch with the file's track segments
is reported as a warning) and writes, into ``out_dir`` (created if missing):

* ``state_chart_<seam>.png`` (one per reachable seam): x = arc length along the seam [mm]; every
  continuity state is one horizontal bar over the waypoints where it exists, coloured by its
  closed-form IK branch (8 colours, legend) and packed into lanes (states of one branch that never
  coexist share a lane, so the chart stays readable with hundreds of states); the chosen path is the
  black line, each reconfiguration a red dashed vertical line labelled R1, R2, ...; unreachable
  stretches are hatched. Below it a stacked strip shows, per waypoint, how many of the 8 physical IK
  branches (x tool spins) are valid or rejected and why (no_ik, limits, singular, self_collision,
  collision:<object>).
* ``joints.png``: per joint, position (left column, with the joint limits) and velocity (right column,
  with +-the speed limit) vs time; track segments shaded green, bridges orange.
* ``tcp_speed.png``: TCP speed from FK of every trajectory sample (``robot.fk_tcp_batch``, central
  differences) and the seam speed ds/dt (speed of the torch's aim point along the seam), with the
  travel speed; the lower panel zooms into the tracks. The TCP sits at the stand-off from the seam,
  so on a curved seam its speed differs from ds/dt (faster on the outside of a bend).
* ``scene.png``: 3D view of the part mesh (decimated to at most ``MAX_FACES`` triangles), box /
  sphere / cylinder obstacles as wireframes (floors and mesh obstacles are not drawn), the seams,
  the TCP path coloured by segment kind and the robot as a stick figure (origins of the URDF links in
  model order, then the TCP) at the start of every segment; the right panel zooms onto the seams
  (the part clipped to that box with manifold3d).
* ``index.html``: facts of the plan and every picture (relative links).

Figures are drawn with matplotlib's object API (``matplotlib.figure.Figure``, Agg canvas, no pyplot,
no display needed) and every file is written atomically.
"""

from __future__ import annotations

import html
import io
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import ExportError
from pipeline.io.atomic import one_line, write_atomic

MAX_FACES = 3000
"""Largest number of part triangles drawn in the 3D view."""

DPI = 100
TRACK_COLOR = "#2b6cb0"
BRIDGE_COLOR = "#dd6b20"
TRACK_SHADE = "#e3f1e3"
BRIDGE_SHADE = "#fbe9d7"
REASON_COLORS = {
    "valid": "#48a148",
    "no_ik": "#b8b8b8",
    "limits": "#8e6cc4",
    "singular": "#e8c547",
    "self_collision": "#d9534f",
}
COLLISION_COLORS = ("#8c564b", "#c98b5a", "#6b3e26", "#e0a96d", "#a0522d")

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`make_report` wrote.

    Attributes:
        out_dir: the output folder.
        index: the ``index.html`` path.
        images: every PNG written, in page order.
        warnings: problems found (e.g. the re-planned path differs from the file's tracks).
    """

    out_dir: Path
    index: Path
    images: tuple[Path, ...]
    warnings: tuple[str, ...]


def _figure(w: float, h: float, **margins):
    """A Figure with fixed margins (fractions; a layout engine would cost ~0.5 s per figure)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=DPI)
    fig.subplots_adjust(**({"left": 0.07, "right": 0.98, "bottom": 0.08, "top": 0.94} | margins))
    return fig


def _png_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def _branch_colors():
    from matplotlib import colormaps

    cm = colormaps["tab10"]
    return [cm(i) for i in (0, 1, 2, 3, 4, 6, 8, 9)]


def _reason_color(reason: str, k: int):
    if reason in REASON_COLORS:
        return REASON_COLORS[reason]
    return COLLISION_COLORS[k % len(COLLISION_COLORS)]


# ----------------------------------------------------------------------------------------------
# state chart


def state_lanes(first: np.ndarray, last: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Pack intervals into lanes per group: two intervals share a lane only if a waypoint separates them.

    Args:
        first: (S,) first waypoint of each interval.
        last: (S,) last waypoint of each interval (inclusive).
        group: (S,) group id (IK branch) of each interval; groups get consecutive lane blocks in id order.

    Returns:
        (S,) global lane index of each interval (group blocks bottom-up in group order).
    """
    lane = np.zeros(first.size, dtype=np.int64)
    base = 0
    for g in np.unique(group).tolist():
        members = np.flatnonzero(group == g)
        members = members[np.lexsort((last[members], first[members]))]
        ends: list[int] = []  # last waypoint of each lane of this group
        for k in members.tolist():  # greedy interval partitioning (by start): fewest lanes
            f = int(first[k])
            j = next((j for j, e in enumerate(ends) if e + 1 < f), None)
            if j is None:
                ends.append(int(last[k]))
                j = len(ends) - 1
            else:
                ends[j] = int(last[k])
            lane[k] = base + j
        base += len(ends)
    return lane


@dataclass(frozen=True)
class StateBars:
    """The bars of a state chart: continuity states merged with their 2*pi-shifted copies.

    Each joint value may also appear shifted by +-2*pi (a different configuration for the planner, the
    same arm pose); states that are such copies of one another over exactly the same waypoints are
    drawn as one bar ("family") with their multiplicity. F families, S states.

    Attributes:
        family: (S,) family of each state (-1 if the state has no candidate).
        first: (F,) first waypoint of each family.
        last: (F,) last waypoint (inclusive).
        branch: (F,) closed-form IK branch of each family (at its first waypoint).
        copies: (F,) number of states in each family.
        lane: (F,) lane (row) of each family in the chart.
    """

    family: np.ndarray
    first: np.ndarray
    last: np.ndarray
    branch: np.ndarray
    copies: np.ndarray
    lane: np.ndarray


def state_bars(states) -> StateBars:
    """Group the states of a seam into bars (see :class:`StateBars`) and pack them into lanes."""
    from pipeline.robot.ik import wrap_to_pi

    c = states.candidates
    n, ns, m = c.n_waypoints, int(states.n_states), c.q.shape[0]
    first = np.full(ns, n, dtype=np.int64)
    last = np.full(ns, -1, dtype=np.int64)
    np.minimum.at(first, states.state, c.waypoint)
    np.maximum.at(last, states.state, c.waypoint)
    first_cand = np.full(ns, m, dtype=np.int64)
    np.minimum.at(first_cand, states.state, np.arange(m))
    present = np.flatnonzero(last >= 0)
    fc = first_cand[present]
    key = np.column_stack(
        [c.branch[fc], first[present], last[present], np.rint(wrap_to_pi(c.q[fc]) * 1e6).astype(np.int64)]
    )
    _, fam_of, copies = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    fam_of = fam_of.reshape(-1)
    nf = copies.size
    rep = np.zeros(nf, dtype=np.int64)
    rep[fam_of] = present  # any member: all share branch/first/last
    family = np.full(ns, -1, dtype=np.int64)
    family[present] = fam_of
    f_first, f_last = first[rep], last[rep]
    f_branch = c.branch[first_cand[rep]].astype(np.int64)
    lane = state_lanes(f_first, f_last, f_branch)
    return StateBars(family, f_first, f_last, f_branch, copies.astype(np.int64), lane)


def state_chart_figure(seam_plan, *, title: str = ""):
    """Paper Fig. 4 for one seam (see the module docstring).

    Args:
        seam_plan: :class:`~pipeline.app.planner.SeamPlan` with at least one reachable waypoint.
        title: figure title.

    Returns:
        A matplotlib ``Figure``.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from pipeline.robot.ik import BRANCH_NAMES

    sp = seam_plan
    st, c = sp.states, sp.states.candidates
    s_mm = np.asarray(st.s) * 1000.0
    n, ns = c.n_waypoints, int(st.n_states)
    bars = state_bars(st)
    n_lanes = int(bars.lane.max()) + 1 if bars.lane.size else 1
    ds = np.diff(s_mm)
    half = 0.5 * np.concatenate(([ds[0] if ds.size else 1.0], ds))  # (N,) half step before each waypoint
    half_after = 0.5 * np.concatenate((ds, [ds[-1] if ds.size else 1.0]))
    colors = _branch_colors()

    h_main = float(np.clip(0.22 * n_lanes + 1.2, 3.0, 9.0))
    h = h_main + 2.4
    fig = _figure(13.0, h, left=0.06, right=0.77, bottom=0.55 / h, top=1 - 0.35 / h)
    gs = fig.add_gridspec(2, 1, height_ratios=[h_main, 2.0], hspace=0.55 / h_main + 0.05)
    ax = fig.add_subplot(gs[0])
    ax2 = fig.add_subplot(gs[1], sharex=ax)
    left = s_mm[bars.first] - half[bars.first]
    width = s_mm[bars.last] + half_after[bars.last] - left
    ax.barh(
        bars.lane,
        width,
        left=left,
        height=0.7,
        color=[colors[b] for b in bars.branch.tolist()],
        edgecolor="white",
        linewidth=0.5,
    )
    for f in np.flatnonzero(bars.copies > 1).tolist():
        ax.text(
            left[f] + 0.5 * width[f],
            bars.lane[f],
            f"×{bars.copies[f]}",
            ha="center",
            va="center",
            fontsize=6,
            color="white",
            clip_on=True,
        )
    used = sorted(set(bars.branch.tolist()))
    centers, labels = [], []
    for b in used:
        ls = bars.lane[bars.branch == b]
        lo, hi = int(ls.min()), int(ls.max())
        centers.append(0.5 * (lo + hi))
        labels.append(f"b{b}")
        ax.axhline(hi + 0.5, color="#999999", lw=0.5)
    ax.set_yticks(centers, labels)
    # chosen path
    ch = np.asarray(sp.chosen)
    y = np.full(n, np.nan)
    ok = ch >= 0
    y[ok] = bars.lane[bars.family[st.state[ch[ok]]]]
    (path_line,) = ax.plot(s_mm, y, color="black", lw=1.8, zorder=5)
    for a, b in st.unreachable:
        for axx in (ax, ax2):
            axx.axvspan(
                s_mm[a] - half[a],
                s_mm[b] + half_after[b],
                facecolor="none",
                edgecolor="#777777",
                hatch="//",
                lw=0,
                zorder=0,
            )
    for k, (a, b) in enumerate(sp.best.reconfiguration_steps, start=1):
        x = 0.5 * (s_mm[a] + s_mm[b])
        for axx in (ax, ax2):
            axx.axvline(x, color="#c53030", ls="--", lw=1.2, zorder=6)
        ax.text(
            x,
            n_lanes - 0.4,
            f"R{k} s={x:.1f}",
            color="#c53030",
            va="top",
            ha="center",
            fontsize=8,
            zorder=7,
            bbox={"facecolor": "white", "edgecolor": "#c53030", "pad": 1.5},
        )
    ax.set_ylim(-0.8, n_lanes + 0.2)
    ax.set_ylabel("continuity states, grouped by IK branch")
    handles = [Patch(color=colors[b], label=f"b{b} {BRANCH_NAMES[b]}") for b in used]
    handles.append(Line2D([], [], color="black", lw=1.8, label="chosen path"))
    handles.append(Line2D([], [], color="#c53030", ls="--", label="reconfiguration"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    so = sp.solution
    ax.set_title(
        title
        or (
            f"{sp.seam.name}: {ns} continuity states ({bars.copies.size} bars; ×k = k copies shifted by 2π), "
            f"{c.q.shape[0]} candidates at {n} waypoints; {so.reconfigurations} reconfiguration(s), "
            f"{so.num_optimal} optimal sequences"
        ),
        fontsize=10,
    )
    counts = np.asarray(c.counts, dtype=float)
    order = [r for r in c.reasons if r == "valid"] + [r for r in c.reasons if r != "valid"]
    cols = [c.reasons.index(r) for r in order]
    ax2.stackplot(
        s_mm,
        counts[:, cols].T,
        labels=order,
        colors=[_reason_color(r, k) for k, r in enumerate(order)],
        step="mid",
        linewidth=0,
    )
    ax2.set_ylim(0, max(float(counts.sum(axis=1).max()), 1.0))
    ax2.set_ylabel("IK branches")
    ax2.set_xlabel("arc length s [mm]")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax2.set_xlim(s_mm[0] - half[0], s_mm[-1] + half_after[-1])
    return fig


# ----------------------------------------------------------------------------------------------
# time plots


def _shade_segments(ax, traj) -> None:
    for info in traj.segments:
        if info.t1 > info.t0:
            ax.axvspan(
                info.t0, info.t1, color=TRACK_SHADE if info.kind == "track" else BRIDGE_SHADE, lw=0, zorder=0
            )


def joints_figure(traj, robot):
    """Joint positions (with limits) and velocities (with +-speed limits) vs time, segments shaded.

    Args:
        traj: :class:`~pipeline.motion.trajectory.Trajectory`.
        robot: :class:`~pipeline.robot.model.Robot` (limits).

    Returns:
        A matplotlib ``Figure`` with 6 x 2 axes [deg, deg/s].
    """
    from matplotlib.patches import Patch

    d = traj.n_dof
    h = 1.7 * d + 0.8
    fig = _figure(13.0, h, left=0.08, right=0.98, bottom=0.5 / h, top=1 - 0.35 / h, wspace=0.25, hspace=0.15)
    axes = fig.subplots(d, 2, sharex=True, squeeze=False)
    t = traj.t
    q, qd = np.degrees(traj.q), np.degrees(traj.qd)
    lo, hi, v = np.degrees(robot.lower), np.degrees(robot.upper), np.degrees(robot.vel)
    for j in range(d):
        a, b = axes[j]
        for ax in (a, b):
            _shade_segments(ax, traj)
        a.plot(t, q[:, j], color="black", lw=1.0)
        a.axhline(lo[j], color="#c53030", ls="--", lw=0.8)
        a.axhline(hi[j], color="#c53030", ls="--", lw=0.8)
        a.set_ylabel(f"{traj.joint_names[j]}\n[deg]", fontsize=8)
        b.plot(t, qd[:, j], color="black", lw=1.0)
        b.axhline(v[j], color="#c53030", ls="--", lw=0.8)
        b.axhline(-v[j], color="#c53030", ls="--", lw=0.8)
        b.set_ylabel("[deg/s]", fontsize=8)
    axes[0, 0].set_title("joint position (dashed: limits)", fontsize=10)
    axes[0, 1].set_title("joint velocity (dashed: speed limits)", fontsize=10)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[0, 1].legend(
        handles=[Patch(color=TRACK_SHADE, label="track"), Patch(color=BRIDGE_SHADE, label="bridge")],
        loc="upper right",
        fontsize=8,
    )
    return fig


def tcp_speed(traj, robot, tool) -> np.ndarray:
    """TCP speed (K,) [m/s] of every sample: FK positions, central differences in time."""
    P = robot.fk_tcp_batch(traj.q, tool)[:, :3, 3]
    if len(traj) < 2:
        return np.zeros(len(traj))
    return np.linalg.norm(np.gradient(P, traj.t, axis=0), axis=1)


def seam_speed(traj) -> np.ndarray:
    """Speed ds/dt (K,) [m/s] along the seam during tracks (NaN during bridges)."""
    out = np.full(len(traj), np.nan)
    for info in traj.segments:
        k0, k1 = info.k0, info.k1
        if info.kind == "track" and k1 - k0 >= 2:
            out[k0:k1] = np.abs(np.gradient(traj.s[k0:k1], traj.t[k0:k1]))
    return out


def tcp_speed_figure(traj, robot, tool, travel_speed: float):
    """TCP speed and seam speed vs time with the travel speed (upper: all, lower: tracks zoomed).

    Args:
        traj: :class:`~pipeline.motion.trajectory.Trajectory`.
        robot: :class:`~pipeline.robot.model.Robot`.
        tool: :class:`~pipeline.robot.description.Tool`.
        travel_speed: process travel speed [m/s].

    Returns:
        A matplotlib ``Figure`` [mm/s].
    """
    v = tcp_speed(traj, robot, tool) * 1000.0
    vs = seam_speed(traj) * 1000.0
    vt = travel_speed * 1000.0
    fig = _figure(13.0, 6.0, left=0.06, bottom=0.09, top=0.94, hspace=0.25)
    a, b = fig.subplots(2, 1, sharex=True)
    for ax in (a, b):
        _shade_segments(ax, traj)
        ax.plot(traj.t, v, color="black", lw=1.0, label="TCP speed (FK)")
        ax.plot(traj.t, vs, color=TRACK_COLOR, lw=1.0, label="seam speed ds/dt")
        ax.axhline(vt, color="#c53030", ls="--", lw=1.0, label=f"travel speed {vt:.1f} mm/s")
        ax.set_ylabel("[mm/s]")
    a.set_title("TCP speed (shaded: green track, orange bridge)", fontsize=10)
    a.legend(loc="upper right", fontsize=8)
    on = np.asarray(traj.on_seam)
    top = max(1.5 * vt, float(np.nanmax(np.where(on, v, np.nan), initial=0.0)) * 1.1 if on.any() else 0.0)
    b.set_ylim(0.0, top)
    b.set_title("zoom on the tracks", fontsize=10)
    b.set_xlabel("t [s]")
    return fig


# ----------------------------------------------------------------------------------------------
# 3D


def _stick(robot, tool, q: np.ndarray) -> np.ndarray:
    """Stick-figure points (L+1, 3) [m]: URDF link origins in model order, then the TCP."""
    poses = robot.link_poses(q)
    pts = [T[:3, 3] for T in poses.values()]
    pts.append(robot.fk_tcp(q, tool)[:3, 3])
    return np.array(pts)


def _clipped_mesh(wp, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Triangles (F, 3, 3) [m] of the workpiece inside the box [lo, hi] (manifold3d intersection)."""
    if wp.manifold is None or wp.is_empty:
        return np.zeros((0, 3, 3))
    import manifold3d as m3d

    box = m3d.Manifold.cube(tuple(map(float, hi - lo))).translate(tuple(map(float, lo)))
    mesh = (wp.manifold ^ box).to_mesh()
    v = np.asarray(mesh.vert_properties)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    return v[f]


def _decimate(tri: np.ndarray) -> np.ndarray:
    return tri[:: math.ceil(tri.shape[0] / MAX_FACES)] if tri.shape[0] > MAX_FACES else tri


def _obstacle_lines(sh) -> list[np.ndarray]:
    """Wireframe polylines (K, 3) [m] of a box, sphere, cylinder or capsule obstacle (else none)."""
    T = np.asarray(sh.T_world_shape)
    local: list[np.ndarray] = []
    u = np.linspace(0.0, 2.0 * np.pi, 33)
    if sh.kind == "box":
        h = 0.5 * np.asarray(sh.size)
        c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        for a, b in (
            (0, 1),
            (2, 3),
            (4, 5),
            (6, 7),
            (0, 2),
            (1, 3),
            (4, 6),
            (5, 7),
            (0, 4),
            (1, 5),
            (2, 6),
            (3, 7),
        ):
            local.append(c[[a, b]])
    elif sh.kind == "sphere":
        r = sh.radius
        for lat in np.linspace(-0.75, 0.75, 5) * (np.pi / 2):
            local.append(
                np.column_stack(
                    [
                        r * np.cos(lat) * np.cos(u),
                        r * np.cos(lat) * np.sin(u),
                        np.full_like(u, r * np.sin(lat)),
                    ]
                )
            )
        v = np.linspace(-np.pi / 2, np.pi / 2, 17)
        for lon in np.linspace(0.0, np.pi, 4, endpoint=False):
            local.append(
                np.column_stack([r * np.cos(v) * np.cos(lon), r * np.cos(v) * np.sin(lon), r * np.sin(v)])
            )
    elif sh.kind in ("cylinder", "capsule"):
        r, hl = sh.radius, 0.5 * sh.length
        for z in (-hl, hl):
            local.append(np.column_stack([r * np.cos(u), r * np.sin(u), np.full_like(u, z)]))
        for a in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False):
            local.append(np.array([[r * np.cos(a), r * np.sin(a), -hl], [r * np.cos(a), r * np.sin(a), hl]]))
    return [line @ T[:3, :3].T + T[:3, 3] for line in local]


def _draw_scene(ax, ctx, traj, P: np.ndarray, sticks: list[np.ndarray], tri: np.ndarray, clip: bool) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if tri.shape[0]:
        ax.add_collection3d(
            Poly3DCollection(tri, facecolor="#a0aec0", edgecolor="none", alpha=0.35, linewidths=0)
        )
    for sh in ctx.cell.obstacles:
        for line in _obstacle_lines(sh):
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color="#718096", lw=0.6, alpha=0.7, axlim_clip=clip)
    for seam in ctx.seams:
        p = seam.points
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="#c53030", lw=2.0, axlim_clip=clip)
    for info in traj.segments:
        k0, k1 = info.k0, min(info.k1 + 1, len(traj))
        if k1 - k0 >= 2:
            col = TRACK_COLOR if info.kind == "track" else BRIDGE_COLOR
            ax.plot(P[k0:k1, 0], P[k0:k1, 1], P[k0:k1, 2], color=col, lw=1.2, axlim_clip=clip)
    for pts in sticks:
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            pts[:, 2],
            color="#4a5568",
            lw=1.5,
            marker="o",
            ms=2.5,
            alpha=0.6,
            axlim_clip=clip,
        )


def _set_box(ax, lo: np.ndarray, hi: np.ndarray) -> None:
    c, r = 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 1e-3)
    ax.set_xlim(c[0] - r[0], c[0] + r[0])
    ax.set_ylim(c[1] - r[1], c[1] + r[1])
    ax.set_zlim(c[2] - r[2], c[2] + r[2])
    ax.set_box_aspect(tuple(r))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def scene_figure(ctx, traj):
    """3D view: part, obstacles, seams, TCP path by segment kind, robot stick figure at each segment start.

    Args:
        ctx: :class:`~pipeline.app.planner.Context` (robot, tool, workpiece, seams).
        traj: :class:`~pipeline.motion.trajectory.Trajectory`.

    Returns:
        A matplotlib ``Figure`` with a whole-cell and a part close-up panel.
    """
    from matplotlib.lines import Line2D

    robot, tool, wp = ctx.robot, ctx.tool, ctx.workpiece
    P = robot.fk_tcp_batch(traj.q, tool)[:, :3, 3]
    starts = sorted({min(info.k0, len(traj) - 1) for info in traj.segments})
    sticks = [_stick(robot, tool, traj.q[k]) for k in starts]
    on = np.asarray(traj.on_seam)
    near = np.concatenate([s.points for s in ctx.seams] + [P[on]])
    pad = max(0.25 * float((near.max(0) - near.min(0)).max()), 0.02)
    lo, hi = near.min(0) - pad, near.max(0) + pad
    fig = _figure(14.0, 7.0, left=0.0, right=0.97, bottom=0.02, top=0.95, wspace=0.05)
    a = fig.add_subplot(1, 2, 1, projection="3d")
    b = fig.add_subplot(1, 2, 2, projection="3d")
    full = _decimate(wp.vertices[wp.faces]) if not wp.is_empty else np.zeros((0, 3, 3))
    for ax, clip, tri in ((a, False, full), (b, True, _decimate(_clipped_mesh(wp, lo, hi)))):
        _draw_scene(ax, ctx, traj, P, sticks, tri, clip)
        ax.view_init(elev=25, azim=-60)
    pts = [P, *sticks]
    if not wp.is_empty:
        pts.append(wp.vertices)
    allp = np.concatenate(pts)
    margin = 0.03 * float((allp.max(0) - allp.min(0)).max())
    _set_box(a, allp.min(0) - margin, allp.max(0) + margin)
    _set_box(b, lo, hi)
    a.set_title("cell: robot at each segment start", fontsize=10)
    b.set_title("seam close-up", fontsize=10)
    a.legend(
        handles=[
            Line2D([], [], color="#c53030", lw=2, label="seam"),
            Line2D([], [], color=TRACK_COLOR, lw=1.5, label="TCP, track"),
            Line2D([], [], color=BRIDGE_COLOR, lw=1.5, label="TCP, bridge"),
            Line2D([], [], color="#4a5568", marker="o", label="robot (link origins)"),
        ],
        loc="upper left",
        fontsize=8,
    )
    return fig


# ----------------------------------------------------------------------------------------------
# the report


def check_output_dir(out_dir: str | Path) -> Path:
    """Fail fast if ``out_dir`` cannot be (or become) a writable folder; nothing is created.

    Raises:
        ExportError: it is an existing non-directory, an ancestor is not a directory, or not writable.
    """
    import os

    p = Path(out_dir)
    if p.exists() and not p.is_dir():
        raise ExportError(f"{p}: exists and is not a directory; -o needs an output folder")
    anc = p
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ExportError(f"{p}: {anc} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ExportError(f"{p}: {anc} is not writable")
    return p


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def _consistency(traj, seam_plans) -> list[str]:
    planned = sorted((sp.seam.name, i0, i1) for sp in seam_plans for i0, i1 in sp.runs())
    in_file = sorted((i.seam, i.i0, i.i1) for i in traj.segments if i.kind == "track")
    if planned != in_file:
        return [
            "the re-planned tracks differ from the file's track segments (spec or planner changed since the "
            f"file was written): planned {planned}, file {in_file}"
        ]
    return []


def _html(title: str, facts: list[tuple[str, str]], sections: list[tuple[str, str, str]], warnings) -> str:
    e = html.escape
    rows = "\n".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in facts)
    warn = "".join(f'<p class="warn">warning: {e(w)}</p>\n' for w in warnings)
    secs = "\n".join(
        f"<section><h2>{e(h)}</h2><p>{e(cap)}</p>"
        f'<a href="{e(f)}"><img src="{e(f)}" alt="{e(h)}"></a></section>'
        for h, f, cap in sections
    )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
        f"<title>{e(title)}</title>\n<style>body{{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}}"
        "img{max-width:100%;border:1px solid #ddd}th{text-align:left;padding-right:1em}"
        ".warn{color:#b00}</style>\n</head><body>\n"
        f"<h1>{e(title)}</h1>\n{warn}<table>\n{rows}\n</table>\n{secs}\n</body></html>\n"
    )


def make_report(
    mcap: str | Path,
    out_dir: str | Path,
    *,
    spec: str | Path | None = None,
    progress: Progress | None = None,
) -> ReportResult:
    """Write the pictures and ``index.html`` of a trajectory file (see the module docstring).

    Args:
        mcap: trajectory file written by ``seamplan plan`` [path].
        out_dir: output folder [path]; created if missing.
        spec: spec to re-plan from (default: ``spec_file`` in the MCAP metadata).
        progress: called with a short stage name.

    Returns:
        The :class:`ReportResult`.

    Raises:
        ExportError: unreadable MCAP or unwritable output folder.
        SpecError: the spec is not found or invalid.
        SeamplanError: planning failed.
    """
    from pipeline.app import planner
    from pipeline.app.job import recorded_spec
    from pipeline.cell.load import load_spec
    from pipeline.io.mcap_read import read_mcap

    say = progress or (lambda _m: None)
    out = check_output_dir(out_dir)
    mcap = Path(mcap)
    say("read")
    loaded = read_mcap(mcap)
    traj = loaded.trajectory
    cell = load_spec(recorded_spec(loaded, mcap, spec))
    say("plan")
    ctx = planner.load_context(cell)
    seam_plans = [planner.plan_seam(ctx, seam) for seam in ctx.seams]
    warnings = _consistency(traj, seam_plans)
    if tuple(traj.joint_names) != tuple(ctx.robot.joint_names):
        warnings.append(f"joint names differ: file {traj.joint_names}, spec robot {ctx.robot.joint_names}")
    figures: list[tuple[str, str, str, object]] = []  # (heading, file, caption, figure)
    say("state charts")
    for sp in seam_plans:
        if not sp.solution.parts:
            warnings.append(f"seam {sp.seam.name}: no waypoint is reachable; no state chart")
            continue
        figures.append(
            (
                f"State chart: {sp.seam.name}",
                f"state_chart_{_safe(sp.seam.name)}.png",
                "Continuity states along the seam (bars, coloured by IK branch, packed into lanes), the "
                "chosen path (black), reconfigurations (red dashed), unreachable stretches (hatched); "
                "below: valid and rejected IK branches per waypoint by reason.",
                state_chart_figure(sp),
            )
        )
    say("joints")
    figures.append(
        (
            "Joints",
            "joints.png",
            "Joint positions with limits (left) and velocities with speed limits (right); "
            "green: tracks, orange: bridges.",
            joints_figure(traj, ctx.robot),
        )
    )
    figures.append(
        (
            "TCP speed",
            "tcp_speed.png",
            "TCP speed from forward kinematics of every sample and the seam speed ds/dt, against the "
            "travel speed.",
            tcp_speed_figure(traj, ctx.robot, ctx.tool, cell.process.travel_speed),
        )
    )
    say("3D view")
    figures.append(
        (
            "3D view",
            "scene.png",
            "Part, seams (red), TCP path (blue: track, orange: bridge) and the robot at each segment start.",
            scene_figure(ctx, traj),
        )
    )
    say("render")
    rendered = [(h, f, cap, _png_bytes(fig)) for h, f, cap, fig in figures]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExportError(f"{out}: cannot create the output folder ({one_line(err)})") from None
    images = []
    for _h, f, _cap, data in rendered:
        images.append(write_atomic(out / f, lambda fh, d=data: fh.write(d)))
    s = loaded.summary
    facts = [
        ("file", str(mcap)),
        ("spec", str(cell.source)),
        (
            "robot",
            f"{loaded.metadata.get('robot', ctx.robot.name)} + {loaded.metadata.get('tool', ctx.tool.name)}",
        ),
        ("duration", f"{traj.duration:.2f} s ({len(traj)} samples at {traj.rate:g} Hz)"),
        ("reconfigurations", str(s.get("reconfigurations", loaded.metadata.get("reconfigurations", "?")))),
        ("optimal branch sequences", str(s.get("num_optimal", loaded.metadata.get("num_optimal", "?")))),
        ("segments", ", ".join(i.label or i.kind for i in traj.segments)),
    ]
    if "welded_length" in s and "seam_length" in s:
        facts.append(("welded", f"{s['welded_length'] * 1000:.1f} of {s['seam_length'] * 1000:.1f} mm"))
    page = _html(
        f"seamplan report: {s.get('name', mcap.stem)}",
        facts,
        [(h, f, c) for h, f, c, _ in rendered],
        warnings,
    )
    index = write_atomic(out / "index.html", lambda fh: fh.write(page.encode()))
    return ReportResult(out_dir=out, index=index, images=tuple(images), warnings=tuple(warnings))


__all__ = [
    "MAX_FACES",
    "ReportResult",
    "check_output_dir",
    "joints_figure",
    "make_report",
    "scene_figure",
    "seam_speed",
    "StateBars",
    "state_bars",
    "state_chart_figure",
    "state_lanes",
    "tcp_speed",
    "tcp_speed_figure",
]
