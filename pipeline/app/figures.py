"""The report's pictures, drawn with matplotlib's object API (Agg canvas, no pyplot, no display).

* :func:`state_chart_figure` (paper Fig. 4) from a seam's :class:`~pipeline.planning.chart.StateChart`;
* :func:`joints_figure`: joint positions and velocities against their limits;
* :func:`tcp_speed_figure`: TCP speed from FK and the seam speed ds/dt against the travel speed;
* :func:`scene_figure`: part, obstacles, seams, TCP path and the robot at every segment start;
* :func:`torch_angles_figure`: work and travel angle along each seam against its window (windowed plans).

What each picture shows is described in :mod:`pipeline.app.report`.
"""

from __future__ import annotations

import io
import math

import numpy as np

from pipeline.planning.chart import StateChart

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
WINDOW_SHADE = "#d8ecd8"
"""Colour of a torch-angle window band (nominal ± tolerance)."""
LIMIT_COLOR = "#c53030"
"""Colour of the limit lines (joint limits, the torch-angle windows ± ``process.angle_tolerance``)."""


def _figure(w: float, h: float, **margins):
    """A Figure with fixed margins (fractions; a layout engine would cost ~0.5 s per figure)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=DPI)
    fig.subplots_adjust(**({"left": 0.07, "right": 0.98, "bottom": 0.08, "top": 0.94} | margins))
    return fig


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes (at :data:`DPI`)."""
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


def state_chart_figure(chart: StateChart, *, title: str = ""):
    """Paper Fig. 4 for one seam (see the module docstring).

    Args:
        chart: the seam's :class:`~pipeline.planning.chart.StateChart` (stored in the plan file).
        title: figure title.

    Returns:
        A matplotlib ``Figure``.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from pipeline.robot.ik import BRANCH_NAMES

    s_mm = np.asarray(chart.s) * 1000.0
    n, ns = chart.n_waypoints, chart.n_states
    bars = chart.bars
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
    (path_line,) = ax.plot(s_mm, chart.path_lane, color="black", lw=1.8, zorder=5)
    for a, b in chart.unreachable:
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
    for k, (a, b) in enumerate(chart.reconfiguration_steps, start=1):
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
    ax.set_title(
        title
        or (
            f"{chart.seam}: {ns} continuity states ({bars.copies.size} bars; ×k = k copies shifted by 2π), "
            f"{chart.n_candidates} candidates at {n} waypoints; {chart.reconfigurations} reconfiguration(s), "
            f"{chart.num_optimal} optimal sequences"
        ),
        fontsize=10,
    )
    counts = np.asarray(chart.counts, dtype=float)
    order = [r for r in chart.reasons if r == "valid"] + [r for r in chart.reasons if r != "valid"]
    cols = [chart.reasons.index(r) for r in order]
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


def _clipped_mesh(vertices: np.ndarray, faces: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Triangles (F, 3, 3) [m] of the part mesh inside the box [lo, hi] (manifold3d intersection)."""
    if faces.shape[0] == 0:
        return np.zeros((0, 3, 3))
    import manifold3d as m3d

    mesh_in = m3d.Mesh(vert_properties=np.asarray(vertices, np.float32), tri_verts=faces.astype(np.uint32))
    part = m3d.Manifold(mesh_in)
    if part.status() != m3d.Error.NoError:  # not a closed manifold (float32 rounding): draw it unclipped
        inside = np.all((vertices[faces] >= lo) & (vertices[faces] <= hi), axis=(1, 2))
        return vertices[faces[inside]]
    box = m3d.Manifold.cube(tuple(map(float, hi - lo))).translate(tuple(map(float, lo)))
    mesh = (part ^ box).to_mesh()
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


def _draw_scene(ax, cell, traj, P: np.ndarray, sticks: list[np.ndarray], tri: np.ndarray, clip: bool) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if tri.shape[0]:
        ax.add_collection3d(
            Poly3DCollection(tri, facecolor="#a0aec0", edgecolor="none", alpha=0.35, linewidths=0)
        )
    for sh in cell.obstacles:
        for line in _obstacle_lines(sh):
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color="#718096", lw=0.6, alpha=0.7, axlim_clip=clip)
    for seam in cell.seams:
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


def scene_figure(cell, traj):
    """3D view: part, obstacles, seams, TCP path by segment kind, robot stick figure at each segment start.

    Args:
        cell: :class:`~pipeline.app.recorded.PlannedCell` (robot, tool, part mesh, obstacles, seams).
        traj: :class:`~pipeline.motion.trajectory.Trajectory`.

    Returns:
        A matplotlib ``Figure`` with a whole-cell and a part close-up panel.
    """
    from matplotlib.lines import Line2D

    robot, tool = cell.robot, cell.tool
    V, F = cell.part_vertices, cell.part_faces
    P = robot.fk_tcp_batch(traj.q, tool)[:, :3, 3]
    starts = sorted({min(info.k0, len(traj) - 1) for info in traj.segments})
    sticks = [_stick(robot, tool, traj.q[k]) for k in starts]
    on = np.asarray(traj.on_seam)
    near = np.concatenate([s.points for s in cell.seams] + [P[on]])
    pad = max(0.25 * float((near.max(0) - near.min(0)).max()), 0.02)
    lo, hi = near.min(0) - pad, near.max(0) + pad
    fig = _figure(14.0, 7.0, left=0.0, right=0.97, bottom=0.02, top=0.95, wspace=0.05)
    a = fig.add_subplot(1, 2, 1, projection="3d")
    b = fig.add_subplot(1, 2, 2, projection="3d")
    full = _decimate(V[F])
    for ax, clip, tri in ((a, False, full), (b, True, _decimate(_clipped_mesh(V, F, lo, hi)))):
        _draw_scene(ax, cell, traj, P, sticks, tri, clip)
        ax.view_init(elev=25, azim=-60)
    pts = [P, *sticks]
    if F.shape[0]:
        pts.append(V)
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
# torch angles


def _broken(x: np.ndarray, y: np.ndarray, track: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y with a NaN inserted wherever ``track`` changes (one line per track, no line across a gap)."""
    cut = np.flatnonzero(np.diff(track) != 0) + 1
    return np.insert(x, cut, np.nan), np.insert(y, cut, np.nan)


def torch_angles_figure(seams, window, angle_tolerance: float):
    """Work and travel angle [deg] vs arc length [mm] along every seam, against the window.

    One row per seam, work angle left, travel angle right: the measured angles (FK of the tracked
    samples, one black line per track), the window (nominal ± tolerance, shaded green), the nominal
    angle (dashed) and the bounds verify allows (window ± ``angle_tolerance``, red dotted).

    Args:
        seams: per seam, its :class:`~pipeline.app.verify.SeamAngles`
            (:func:`~pipeline.app.verify.tracked_torch_angles`).
        window: :class:`~pipeline.app.recorded.TorchWindow` of the plan.
        angle_tolerance: ``process.angle_tolerance`` [rad].

    Returns:
        A matplotlib ``Figure`` with (len(seams), 2) axes [mm, deg].
    """
    n = max(1, len(seams))
    h = 2.4 * n + 0.9
    fig = _figure(13.0, h, left=0.07, bottom=0.55 / h, top=1 - 0.45 / h, wspace=0.18, hspace=0.45)
    axes = fig.subplots(n, 2, squeeze=False)
    dims = (
        ("work angle", window.work_angle, window.work_tolerance),
        ("travel angle", window.travel_angle, window.travel_tolerance),
    )
    tol = math.degrees(angle_tolerance)
    for row, sa in zip(axes, seams, strict=False):
        for j, (ax, (what, nominal, half)) in enumerate(zip(row, dims, strict=True)):
            c, w = math.degrees(nominal), math.degrees(half)
            if w > 0.0:
                ax.axhspan(c - w, c + w, color=WINDOW_SHADE, lw=0, zorder=0, label=f"window ±{w:g}°")
            ax.axhline(c, color="black", ls="--", lw=0.8, label=f"nominal {c:g}°")
            for sign in (-1.0, 1.0):
                ax.axhline(c + sign * (w + tol), color=LIMIT_COLOR, ls=":", lw=0.8)
            x, y = _broken(sa.s * 1000.0, np.degrees(sa.angles[:, j]), sa.track)
            ax.plot(x, y, color="black", lw=1.0, label="measured (FK)")
            ax.set_title(f"{sa.seam}: {what}", fontsize=10)
            ax.set_ylabel("[deg]")
            span = 1.3 * (w + tol)
            lo, hi = float(np.nanmin(y, initial=c)), float(np.nanmax(y, initial=c))
            pad = 0.1 * max(hi - lo, span)  # a measurement outside the window stays in view
            ax.set_ylim(min(c - span, lo - pad), max(c + span, hi + pad))
    for ax in axes[-1]:
        ax.set_xlabel("arc length s [mm]")
    axes[0, 1].legend(loc="upper right", fontsize=8)
    return fig


__all__ = [
    "MAX_FACES",
    "joints_figure",
    "png_bytes",
    "scene_figure",
    "seam_speed",
    "state_chart_figure",
    "tcp_speed",
    "tcp_speed_figure",
    "torch_angles_figure",
]
