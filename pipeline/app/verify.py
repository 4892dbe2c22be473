"""Independent re-check of a trajectory against a cell: trust nothing the planner computed.

Every sample is checked for: joint position limits, velocity and acceleration limits (the robot
file's values), collision with the full world (robot + tool + workpiece + obstacles, clearance
margin of the spec), and — during tracking segments — the TCP deviation from the seam: position
[m] and orientation [rad] between FK (pinocchio on the URDF, not the DH formulas the IK used) of
the sampled joints and the seam's own pose at the sample's arc length. Velocities and
accelerations are also re-derived by finite differences of the sampled positions, so a file whose
``qd``/``qdd`` columns lie is caught too. Motions off the seam (every bridge segment) are also checked
against the plan's ``process.air_speed_scale`` times the velocity and acceleration limits.

The seam pose is the planner's own smoothed curve, so a second row checks the TCP against the PART:
the point that should lie on the joint (the FK TCP moved forward by ``process.standoff`` along z_tcp;
a torch's TCP is its wire tip, standoff 0) must be within ``process.path_tolerance`` of the surface of
every solid the seam joins (intersection: both solids) or lies on (plane section: its solid). The
distances are coal point-to-mesh distances to each solid's own closed mesh as stored in the plan
record (the faceting of primitives, ``workpiece.tolerance``, counts against the tolerance), not the
seam extraction. Waypoint paths have no part and are left out of that row.

A tool with a ``tip`` (the part that touches the work while welding: a torch's nozzle end and wire
stick-out, not in its collision model) gets a third part row, :data:`TIP_ROW`: on every bridge sample
OFF the straight lift-off and landing along the tool axis — the samples of the segments labelled
``transfer``, ``approach`` and ``return`` (the trajectory's segment records, both ends included: the
configuration where a lift-off ends and where a landing begins) — the deepest penetration of the tip
shapes into the part mesh and every obstacle, within ``-margin`` (the plan's clearance; negative values
are the least clearance). Convex shapes: coal's signed capsule-primitive distance; the part mesh: coal's
capsule-mesh distance where the tip is clear, else (touching, or the tip's midpoint inside the mesh,
trimesh's ray test) the tip's axis sampled every 0.5 mm, each point's signed distance to the mesh minus
the radius.

A plan with a torch-angle window (``process.work_angle_tolerance`` or ``travel_angle_tolerance`` > 0)
may weld at any torch frame ``R_F_tcp = Rx(w) · Ry(t) · Rz(φ)`` in the seam frame F (see
:mod:`pipeline.planning.orientations`), so its orientation row compares the MEASURED angles with the
window instead of the nominal frame: F is recovered from the nominal torch frame at the sample's arc
length (``F = R_nominal · (Rx(w0) Ry(t0))ᵀ``), (w, t, φ) = ``torch_angles(Fᵀ R_fk)`` of the FK
orientation, and three rows (:data:`WORK_ROW`, :data:`TRAVEL_ROW`, :data:`SPIN_ROW`) hold how far each
angle is outside its window [rad] (negative: inside by that much), within ``process.angle_tolerance``:
``|w - w0| <= work tolerance + angle_tolerance``, the same for t, and φ within ``planner.tool_spin``'s
[min, max] (or 0 without it) ± angle_tolerance. A fourth, :data:`RATE_ROW`, is how fast the torch
turns against its nominal frame (the rotation of ``R_nominalᵀ R_fk`` between consecutive samples over
the period) as a fraction of ``process.max_angle_rate`` (records that store it). Plans without a
window are checked as before.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import trimesh

from pipeline.app.recorded import PlannedCell, TorchWindow, planned_cell
from pipeline.errors import SeamplanError
from pipeline.geometry.quaternions import matrix_from_quat
from pipeline.geometry.shapes import Shape
from pipeline.geometry.transforms import rotation_angle
from pipeline.io.mcap_read import Published, read_mcap
from pipeline.io.plan_json import plan_json_path, without_timings
from pipeline.planning.orientations import relative_turns, torch_angles
from pipeline.robot.collision import environment_geometry, tip_geometry
from pipeline.robot.ik import wrap_to_pi
from pipeline.robot.urdf import TCP_LINK, urdf_joints

# tolerances
LIMIT_TOL = 1e-6  # [rad], [rad/s], [rad/s^2]
FD_TOL = 0.05  # relative slack on finite-difference velocity/acceleration (sampling at the control rate)
# what viewers are shown (/joint_states, /tf) against the trajectory: the writer copies the same float64
# values (JointState) and FK of the same URDF (TF; quaternion round trip ~1e-15), so these only leave room
# for rounding, far below the weld's path tolerance (0.5 mm, 0.5 deg by default)
JS_TOL = 1e-9  # [rad], [rad/s] /joint_states position and velocity vs the trajectory sample
TF_POS_TOL = 1e-6  # [m] /tf link position vs pinocchio FK of the trajectory's q
TF_ANG_TOL = 1e-6  # [rad] /tf link orientation vs FK


@dataclass(frozen=True)
class Check:
    """One row of the verification table.

    Attributes:
        name: what was checked.
        worst: worst observed value (same unit as ``limit``).
        limit: the allowed bound.
        unit: unit of worst/limit.
        violations: number of samples over the bound.
        t_worst: time [s] of the worst sample.
    """

    name: str
    worst: float
    limit: float
    unit: str
    violations: int
    t_worst: float

    @property
    def ok(self) -> bool:
        """No sample exceeded the bound."""
        return self.violations == 0


@dataclass(frozen=True)
class Verification:
    """All checks of one trajectory; ``ok`` when every check passed."""

    checks: tuple[Check, ...]
    samples: int
    duration: float

    @property
    def ok(self) -> bool:
        """True when no check found a violation."""
        return all(c.ok for c in self.checks)

    @property
    def violations(self) -> int:
        """Total number of (sample, check) violations."""
        return sum(c.violations for c in self.checks)


def _row(name: str, value: np.ndarray, limit: float, unit: str, t: np.ndarray, tol: float = 0.0) -> Check:
    if value.size == 0:
        return Check(name, 0.0, limit, unit, 0, 0.0)
    k = int(np.argmax(value))
    return Check(name, float(value[k]), limit, unit, int(np.sum(value > limit + tol)), float(t[k]))


def _ratio_row(
    name: str, value: np.ndarray, limits: np.ndarray, t: np.ndarray, tol: float, scale: float = 1.0
) -> Check:
    """Worst |value|/limit over all joints (K, 6) -> a row with limit ``scale`` (a fraction of the limits)."""
    r = np.abs(value) / limits[None, :]
    per = r.max(axis=1) if r.size else np.zeros(0)
    over = (np.abs(value) > scale * limits[None, :] * (1.0 + tol) + LIMIT_TOL).any(axis=1)
    k = int(np.argmax(per)) if per.size else 0
    return Check(
        name,
        float(per[k]) if per.size else 0.0,
        scale,
        "× limit",
        int(over.sum()),
        float(t[k]) if per.size else 0.0,
    )


JOINT_ROW = "TCP on the joint: distance to the part's surfaces"
ORIENTATION_ROW = "TCP orientation off the seam"
WORK_ROW = "torch work angle outside the window"
TRAVEL_ROW = "torch travel angle outside the window"
SPIN_ROW = "TCP spin about the torch axis"


def seam_torch_angles(
    window: TorchWindow, Rs_world_nominal: np.ndarray, Rs_world_tcp: np.ndarray
) -> np.ndarray:
    """(K, 3) work angle, travel angle and spin [rad] of TCP frames in their seam frames.

    Args:
        window: the plan's nominal angles (w0, t0) recover the seam frame from the nominal torch frame.
        Rs_world_nominal: (K, 3, 3) nominal torch frames ``F · Rx(w0) · Ry(t0)`` at the samples.
        Rs_world_tcp: (K, 3, 3) the TCP frames measured (FK).
    """
    F = window.seam_frames(Rs_world_nominal)
    return torch_angles(np.swapaxes(F, -1, -2) @ np.asarray(Rs_world_tcp, dtype=float))


def window_excess(window: TorchWindow, angles: np.ndarray) -> np.ndarray:
    """(K, 3) how far [rad] work, travel and spin angles (K, 3) are outside the window (< 0: inside).

    Work and travel: ``|w - w0| - work_tolerance`` (wrapped to (-π, π]); spin: its distance outside
    the tool spin range on the circle (``|φ|`` without one).
    """
    a = np.asarray(angles, dtype=float).reshape(-1, 3)
    out = np.empty_like(a)
    out[:, 0] = np.abs(wrap_to_pi(a[:, 0] - window.work_angle)) - window.work_tolerance
    out[:, 1] = np.abs(wrap_to_pi(a[:, 1] - window.travel_angle)) - window.travel_tolerance
    lo, hi = window.spin if window.spin is not None else (0.0, 0.0)
    out[:, 2] = np.abs(wrap_to_pi(a[:, 2] - 0.5 * (lo + hi))) - 0.5 * (hi - lo)
    return out


def surface_distance(mesh: Shape, points: np.ndarray) -> np.ndarray:
    """Unsigned distance (K,) [m] of points (K, 3) to the triangles of a mesh shape (coal, BVH)."""
    return _point_distances(environment_geometry(mesh), _transform(mesh.T_world_shape), points)


def _transform(T) -> coal.Transform3s:
    T = np.asarray(T, dtype=float)
    return coal.Transform3s(T[:3, :3], T[:3, 3])


def _point_distances(bvh, T_world_mesh: coal.Transform3s, points: np.ndarray) -> np.ndarray:
    """Unsigned distance (K,) [m] of points (K, 3) to the triangles of a coal mesh placed at T_world_mesh."""
    probe = coal.Sphere(0.0)  # a point: a sphere of radius 0
    T_world_probe, req, res = coal.Transform3s(), coal.DistanceRequest(), coal.DistanceResult()
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    d = np.empty(len(P))
    for k, p in enumerate(P):
        T_world_probe.setTranslation(p)
        res.clear()
        d[k] = coal.distance(bvh, T_world_mesh, probe, T_world_probe, req, res)
    return np.maximum(d, 0.0).reshape(-1)


TIP_ROW = "tool tip in the air (bridges, off the lift/landing)"
AIR_LABELS = ("transfer", "approach", "return")
"""Labels of the bridge segments whose samples are in the air with the tool's tip checked: every bridge
segment but the straight ``liftoff`` and ``landing`` along the tool axis (``pipeline.motion.plan``)."""
_TIP_STEP = 5e-4  # [m] axis sampling of a tip shape that touches or enters a mesh


def air_samples(traj) -> np.ndarray:
    """Sample indices (K,) of the bridges off the lift-off/landing stretches.

    Every sample of a segment labelled ``transfer``, ``approach`` or ``return`` (its ``k0..k1 - 1``)
    plus its end sample ``k1`` (owned by the next segment: the start of the landing), read from the
    trajectory's segment records (``SegmentInfo.label``, ``k0``, ``k1``, as stored in the MCAP).
    """
    n = len(traj.t)
    parts = [
        np.arange(info.k0, min(info.k1 + 1, n))
        for info in traj.segments
        if info.kind == "bridge" and info.label in AIR_LABELS
    ]
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)


def tip_penetration(robot, tool, Q: np.ndarray, shapes: Sequence[Shape]) -> np.ndarray:
    """Deepest penetration (K,) [m] of the tool's tip shapes into any of ``shapes`` at Q (K, 6) [rad].

    Positive: how deep the tip is inside a shape; negative: the least clearance; -inf when the tool
    has no tip or there are no shapes. See the module docstring for the method.

    Args:
        robot: :class:`~pipeline.robot.model.Robot` (pinocchio FK of ``tool0``).
        tool: :class:`~pipeline.robot.description.Tool` (its ``tip`` shapes, in ``tool0``).
        Q: configurations (K, 6) [rad].
        shapes: environment shapes in the world frame (the part mesh, obstacles).
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 6)
    out = np.full(len(Q), -np.inf)
    if not tool.tip or not len(shapes) or not len(Q):
        return out
    T_w0 = robot.fk_tool0_batch(Q, method="pinocchio")  # (K, 4, 4)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    for ts in tool.tip:
        g_tip = tip_geometry(ts)
        T_ws = T_w0 @ ts.T_link_shape  # (K, 4, 4) the tip shape's own frame
        a0 = T_w0[:, :3, :3] @ ts.p0 + T_w0[:, :3, 3]  # (K, 3) axis ends [m]
        a1 = T_w0[:, :3, :3] @ ts.p1 + T_w0[:, :3, 3]
        n_ax = max(2, int(np.ceil(ts.length / _TIP_STEP)) + 1)
        u = np.linspace(0.0, 1.0, n_ax)
        for sh in shapes:
            g_env, T_env = environment_geometry(sh), _transform(sh.T_world_shape)
            d = np.empty(len(Q))
            for k in range(len(Q)):
                res.clear()
                d[k] = coal.distance(g_tip, _transform(T_ws[k]), g_env, T_env, req, res)
            pen = -d  # convex primitives: coal's signed distance (EPA inside)
            if sh.kind == "mesh":  # a mesh is its triangles: inside it, sample the axis
                T = np.asarray(sh.T_world_shape, dtype=float)
                local = trimesh.Trimesh(sh.vertices, sh.faces, process=False)
                mid = ((0.5 * (a0 + a1)) - T[:3, 3]) @ T[:3, :3]
                near = np.flatnonzero((d <= 0.0) | local.contains(mid))
                for k in near:
                    P = a0[k] + u[:, None] * (a1[k] - a0[k])  # (n_ax, 3)
                    inside = local.contains((P - T[:3, 3]) @ T[:3, :3])
                    sd = _point_distances(g_env, T_env, P) * np.where(inside, -1.0, 1.0)
                    pen[k] = float(np.max(ts.radius - sd))
            np.maximum(out, pen, out=out)
    return out


@dataclass(frozen=True, eq=False)
class SeamAngles:
    """The torch angles measured (FK) along one seam's tracked samples.

    Attributes:
        seam: seam name.
        k: (K,) trajectory sample indices, in time order.
        s: (K,) arc length of each sample [m].
        track: (K,) index of each sample's track segment (``traj.segment``): a new value starts a track.
        angles: (K, 3) work angle, travel angle and spin [rad] (:func:`seam_torch_angles`).
    """

    seam: str
    k: np.ndarray
    s: np.ndarray
    track: np.ndarray
    angles: np.ndarray


RATE_ROW = "torch turn rate against its nominal frame (max_angle_rate)"


def turn_rates(traj, idx: np.ndarray, R_ref: np.ndarray, R_fk: np.ndarray) -> np.ndarray:
    """(K,) how fast [rad/s] the torch turns against its nominal frame at tracked samples idx (K,).

    The rotation of ``R_nominal(s)ᵀ · R_tcp`` (R_ref, R_fk (K, 3, 3)) from each sample to the next
    one of the same segment, over the sample period (the seam's own curvature left out); 0 at a
    segment's last sample.
    """
    out = np.zeros(idx.size)
    if idx.size < 2:
        return out
    _rel, ang = relative_turns(R_ref, R_fk)
    seg = np.asarray(traj.segment)[idx]
    same = (seg[1:] == seg[:-1]) & (np.diff(idx) == 1)
    dt = np.diff(np.asarray(traj.t)[idx])
    out[:-1] = np.where(same & (dt > 0), ang / np.where(dt > 0, dt, 1.0), 0.0)
    return out


def tracked_torch_angles(
    traj, robot, tool, seam_poses: Mapping[str, Callable[[np.ndarray], np.ndarray]], window: TorchWindow
) -> tuple[SeamAngles, ...]:
    """Torch angles of every tracked sample, per seam (in order of first track), as verify measures them.

    Args:
        traj: the trajectory (t, q, segment, s, segments).
        robot: :class:`~pipeline.robot.model.Robot` (pinocchio FK).
        tool: :class:`~pipeline.robot.description.Tool` (``T_tool0_tcp``).
        seam_poses: per seam name, arc length (K,) [m] -> nominal torch frames (K, 4, 4).
        window: the plan's nominal angles (recover the seam frames).
    """
    on_track = np.array([traj.segments[i].kind == "track" for i in traj.segment], dtype=bool)
    idx = np.flatnonzero(on_track & np.isfinite(traj.s))
    if not idx.size:
        return ()
    T_fk = robot.fk_tcp_batch(traj.q[idx], tool, method="pinocchio")
    seams = np.array([traj.segments[traj.segment[k]].seam for k in idx])
    _, first = np.unique(seams, return_index=True)
    out = []
    for name in seams[np.sort(first)]:
        sel = seams == name
        T_ref = seam_poses[str(name)](traj.s[idx[sel]])
        angles = seam_torch_angles(window, T_ref[:, :3, :3], T_fk[sel, :3, :3])
        out.append(
            SeamAngles(str(name), idx[sel], traj.s[idx[sel]], np.asarray(traj.segment)[idx[sel]], angles)
        )
    return tuple(out)


def verify_trajectory(
    traj,
    robot,
    tool,
    world,
    seam_poses: Mapping[str, Callable[[np.ndarray], np.ndarray]] | None = None,
    *,
    free_spin: bool = False,
    pos_tol: float,
    ang_tol: float,
    air_speed_scale: float | None = None,
    joint_surfaces: Mapping[str, Sequence[Shape]] | None = None,
    standoff: float = 0.0,
    window: TorchWindow | None = None,
) -> Verification:
    """Check a :class:`~pipeline.motion.trajectory.Trajectory` sample by sample.

    Args:
        traj: the trajectory (t (K,), q/qd/qdd (K, 6), segment, s, segments).
        robot: :class:`~pipeline.robot.model.Robot` (limits and pinocchio FK).
        tool: :class:`~pipeline.robot.description.Tool` (``T_tool0_tcp``).
        world: :class:`~pipeline.robot.collision.CollisionWorld` of the cell.
        seam_poses: per seam name, a function arc length (K,) [m] -> TCP poses (K, 4, 4); without it
            the seam-deviation checks are skipped.
        free_spin: the torch may spin about z_tcp (``planner.tool_spin``): compare only the torch axis.
        pos_tol: allowed TCP position deviation while tracking [m] (the spec's ``process.path_tolerance``).
        ang_tol: allowed TCP orientation deviation while tracking [rad] (``process.angle_tolerance``).
        air_speed_scale: the fraction of the velocity and acceleration limits bridge samples may use
            (``process.air_speed_scale``); None skips these rows.
        joint_surfaces: per seam name, the meshes (world frame) of the solids it joins or lies on;
            tracked samples of these seams get the part row (:data:`JOINT_ROW`): distance of
            TCP + ``standoff`` * z_tcp to every one of them, within ``pos_tol``. None or no tracked
            sample of such a seam: no row.
        standoff: ``process.standoff`` [m]: how far the TCP is meant to be behind the joint along -z_tcp.
        window: the plan's torch-angle window; when it is windowed (a tolerance > 0) the rows
            :data:`WORK_ROW`, :data:`TRAVEL_ROW` and :data:`SPIN_ROW` replace :data:`ORIENTATION_ROW`
            (``seam_poses`` are then the nominal torch frames; ``free_spin`` is ``window.spin``'s).

    Returns:
        The table of checks.
    """
    t, q, qd, qdd = traj.t, traj.q, traj.qd, traj.qdd
    dt = 1.0 / traj.rate
    below = np.max(robot.lower[None] - q, axis=1)
    above = np.max(q - robot.upper[None], axis=1)
    checks = [
        _row("joint position: lower limit - q", below, 0.0, "rad", t, LIMIT_TOL),
        _row("joint position: q - upper limit", above, 0.0, "rad", t, LIMIT_TOL),
        _ratio_row("joint velocity", qd, robot.vel, t, 0.0),
        _ratio_row("joint acceleration", qdd, robot.acc, t, 0.0),
    ]
    if len(t) > 2:
        v_fd = np.diff(q, axis=0) / dt
        a_fd = np.diff(q, 2, axis=0) / dt**2
        checks.append(_ratio_row("velocity by finite differences", v_fd, robot.vel, t[1:], FD_TOL))
        checks.append(_ratio_row("acceleration by finite differences", a_fd, robot.acc, t[1:-1], FD_TOL))
    if air_speed_scale is not None:
        air = np.array([traj.segments[i].kind != "track" for i in traj.segment], dtype=bool)
        for what, value, lim in (("velocity", qd, robot.vel), ("acceleration", qdd, robot.acc)):
            name = f"bridge joint {what} (air_speed_scale)"
            checks.append(_ratio_row(name, value[air], lim, t[air], 0.0, air_speed_scale))
    collides = world.check(q)
    n_hit = int(collides.sum())
    t_hit = float(t[np.argmax(collides)]) if n_hit else 0.0
    checks.append(
        Check("collision (robot, tool, part, obstacles)", float(n_hit), 0.0, "samples", n_hit, t_hit)
    )

    if tool.tip and world.shapes:  # the part that touches the work while welding, off the seam
        idx = air_samples(traj)
        pen = tip_penetration(robot, tool, q[idx], world.shapes)
        checks.append(_row(TIP_ROW, pen, 0.0 - world.margin, "m", t[idx]))

    on_track = np.array([traj.segments[i].kind == "track" for i in traj.segment]) & np.isfinite(traj.s)
    if seam_poses is not None and on_track.any():
        idx = np.flatnonzero(on_track)
        T_fk = robot.fk_tcp_batch(q[idx], tool, method="pinocchio")
        windowed = window is not None and window.windowed
        dpos = np.zeros(len(idx))
        dang = np.zeros(len(idx))
        excess = np.zeros((len(idx), 3))
        R_ref = np.zeros((len(idx), 3, 3))  # the nominal frames (the turn-rate row)
        seams = np.array([traj.segments[traj.segment[k]].seam for k in idx])
        for name in np.unique(seams):
            sel = seams == name
            T_ref = seam_poses[str(name)](traj.s[idx[sel]])
            R_ref[sel] = T_ref[:, :3, :3]
            dpos[sel] = np.linalg.norm(T_fk[sel, :3, 3] - T_ref[:, :3, 3], axis=1)
            if windowed:
                angles = seam_torch_angles(window, T_ref[:, :3, :3], T_fk[sel, :3, :3])
                excess[sel] = window_excess(window, angles)
            elif free_spin:
                cos = np.einsum("ij,ij->i", T_fk[sel, :3, 2], T_ref[:, :3, 2])
                dang[sel] = np.arccos(np.clip(cos, -1.0, 1.0))
            else:
                dang[sel] = rotation_angle(T_fk[sel, :3, :3], T_ref[:, :3, :3])
        checks.append(_row("TCP position off the seam", dpos, pos_tol, "m", t[idx]))
        if windowed:
            for k, name in enumerate((WORK_ROW, TRAVEL_ROW, SPIN_ROW)):
                checks.append(_row(name, excess[:, k], ang_tol, "rad", t[idx]))
            if window.max_rate is not None:
                rate = turn_rates(traj, idx, R_ref, T_fk[:, :3, :3])
                checks.append(_ratio_row(RATE_ROW, rate[:, None], np.array([window.max_rate]), t[idx], 0.0))
        else:
            checks.append(_row(ORIENTATION_ROW, dang, ang_tol, "rad", t[idx]))
        on_part = np.isin(seams, list(joint_surfaces or {}))
        if on_part.any():
            # the point meant to lie on the joint, from FK alone (not the seam curve)
            P_joint = T_fk[:, :3, 3] + standoff * T_fk[:, :3, 2]
            dist = np.zeros(len(idx))
            for name in np.unique(seams[on_part]):
                sel = seams == name
                for mesh in joint_surfaces[str(name)]:
                    dist[sel] = np.maximum(dist[sel], surface_distance(mesh, P_joint[sel]))
            checks.append(_row(JOINT_ROW, dist[on_part], pos_tol, "m", t[idx[on_part]]))
    return Verification(tuple(checks), len(t), float(t[-1]))


def _at_samples(stamps: np.ndarray, sample_ns: np.ndarray) -> np.ndarray:
    """Index of the trajectory sample with exactly each stamp [ns], -1 where there is none."""
    k = np.clip(np.searchsorted(sample_ns, stamps), 0, max(len(sample_ns) - 1, 0))
    return np.where((len(sample_ns) > 0) & (sample_ns[k] == stamps), k, -1)


def _diff_row(name: str, d: np.ndarray, limit: float, unit: str, t: np.ndarray) -> Check:
    """Row over per-message deviations ``d`` (NaN: not comparable, counted by the message row)."""
    return _row(name, np.nan_to_num(d, nan=0.0), limit, unit, t)


def verify_published(traj, robot, pub: Published, tool=None, urdf: str = "") -> list[Check]:
    """Check what a viewer is shown against the trajectory: /joint_states, /tf and /tf_static.

    /joint_states: one message per sample at the sample's stamp (header stamp = log time), the
    trajectory's joints; position and velocity equal to the sample's (``JS_TOL``) and within the joint
    limits. /tf and /tf_static: see :func:`_verify_tf` (``urdf`` is the file's /robot_description,
    ``tool`` the cell's tool, for the ``tcp`` frame). The /tf rows are left out when the file has no
    /tf or /tf_static.
    """
    t, sample_ns = traj.t, pub.sample_ns
    checks = []

    # ---- /joint_states
    k = _at_samples(pub.js_ns, sample_ns)
    ok_k = k >= 0
    kk = np.where(ok_k, k, 0)
    t_js = t[kk] if len(t) else np.zeros(len(k))
    q, qd = pub.js_position, pub.js_velocity
    bad = ~ok_k | (pub.js_log_ns != pub.js_ns) | ~np.isfinite(q).all(axis=1) | ~np.isfinite(qd).all(axis=1)
    covered = np.zeros(len(t), dtype=bool)
    covered[k[ok_k]] = True
    n_bad = int(bad.sum()) + int((~covered).sum())
    t_bad = float(t_js[np.argmax(bad)]) if bad.any() else float(t[np.argmax(~covered)]) if n_bad else 0.0
    name = "/joint_states: one per sample, its stamp and joints"
    checks.append(Check(name, float(n_bad), 0.0, "messages", n_bad, t_bad))
    dq = np.where(ok_k[:, None], np.abs(q - traj.q[kk]), np.nan).max(axis=1, initial=0.0)
    dqd = np.where(ok_k[:, None], np.abs(qd - traj.qd[kk]), np.nan).max(axis=1, initial=0.0)
    checks.append(_diff_row("/joint_states position - trajectory", dq, JS_TOL, "rad", t_js))
    checks.append(_diff_row("/joint_states velocity - trajectory", dqd, JS_TOL, "rad/s", t_js))
    out = np.maximum(robot.lower[None] - q, q - robot.upper[None]).max(axis=1, initial=-np.inf)
    out = np.nan_to_num(out, nan=-np.inf)
    checks.append(_row("/joint_states position outside limits", out, 0.0, "rad", t_js, LIMIT_TOL))
    checks.append(_ratio_row("/joint_states velocity", np.nan_to_num(qd, nan=0.0), robot.vel, t_js, 0.0))

    # ---- /tf and /tf_static
    if pub.has_tf:
        checks += _verify_tf(traj, robot, tool, pub, urdf)
    return checks


def _tf_tree(urdf: str) -> tuple[list, list, str] | None:
    """(moving (parent, child) edges, fixed edges, root link) of the URDF's joints, or None if unusable."""
    try:
        joints = urdf_joints(urdf) if urdf else ()
    except SeamplanError:
        return None
    moving = [(j.parent, j.child) for j in joints if j.type != "fixed"]
    fixed = [(j.parent, j.child) for j in joints if j.type == "fixed"]
    roots = {p for p, _ in moving + fixed} - {c for _, c in moving + fixed}
    return (moving, fixed, roots.pop()) if len(roots) == 1 else None


def _verify_tf(traj, robot, tool, pub: Published, urdf: str) -> list[Check]:
    """The /tf rows: the tree is the URDF's, and composing it gives pinocchio FK of every link and the TCP.

    Tree: /tf_static holds each fixed joint of ``/robot_description`` once (parent -> child), every /tf
    message (at a sample's stamp, header = log time) each moving joint once, and nothing else.
    Poses: per /tf message, the transforms composed from the root give each link's pose in the root
    frame (``world`` = ``base_link``), compared with ``robot.link_poses`` (pinocchio on the robot file's
    own URDF, not the file's description) of that sample's q, and ``tcp`` with the tool's TCP (FK).
    """
    t, sample_ns = traj.t, pub.sample_ns
    n_msg = len(pub.tf_log_ns)
    k_msg = _at_samples(pub.tf_log_ns, sample_ns)  # the sample each message is shown at
    t_msg = t[np.where(k_msg >= 0, k_msg, 0)] if len(t) else np.zeros(n_msg)
    tree = _tf_tree(urdf)
    name = "/tf: stamps and frames (one transform per URDF joint)"
    if tree is None or not len(t):
        return [Check(f"{name}: no usable /robot_description", 1.0, 0.0, "messages", 1, 0.0)]
    moving, fixed, root = tree
    static = list(zip(pub.static_parent.tolist(), pub.static_child.tolist(), strict=True))
    s_norm = np.linalg.norm(pub.static_quat, axis=1)
    static_ok = sorted(static) == sorted(fixed) and bool(
        np.isfinite(pub.static_xyz).all() and (np.abs(s_norm - 1.0) < 1e-6).all()
    )
    edge = {e: i for i, e in enumerate(moving)}
    ei = np.array([edge.get(e, -1) for e in zip(pub.tf_parent.tolist(), pub.tf_child.tolist(), strict=True)])
    ei = ei.astype(np.int64).reshape(-1)
    k_tf = _at_samples(pub.tf_ns, sample_ns)
    norm = np.linalg.norm(pub.tf_quat, axis=1)
    good_tr = (ei >= 0) & (k_tf >= 0) & (k_tf == k_msg[pub.tf_msg]) & np.isfinite(pub.tf_xyz).all(axis=1)
    good_tr &= np.abs(norm - 1.0) < 1e-6
    n_m = len(moving)
    per_msg = np.bincount(pub.tf_msg, minlength=n_msg)
    distinct = np.bincount(np.unique(pub.tf_msg[good_tr] * n_m + ei[good_tr]) // max(n_m, 1), minlength=n_msg)
    bad_msg = (k_msg < 0) | (per_msg != n_m) | (distinct != n_m)
    n_bad = int(bad_msg.sum()) + (0 if static_ok else 1)
    t_bad = float(t_msg[np.argmax(bad_msg)]) if bad_msg.any() else 0.0
    checks = [Check(name, float(n_bad), 0.0, "messages", n_bad, t_bad)]
    # compose the tree for every complete message (and the static part), compare with FK
    ok = np.flatnonzero(~bad_msg) if static_ok else np.zeros(0, dtype=np.int64)
    T_edge: dict[tuple, np.ndarray] = {}
    for (p, c), xyz, quat in zip(static, pub.static_xyz, pub.static_quat, strict=True):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = matrix_from_quat(quat), xyz
        T_edge[(p, c)] = np.broadcast_to(T, (len(ok), 4, 4))
    row = np.full(n_msg, -1)
    row[ok] = np.arange(len(ok))
    sel = good_tr & (row[pub.tf_msg] >= 0)
    for e, i in edge.items():
        m = sel & (ei == i)
        T = np.repeat(np.eye(4)[None], len(ok), axis=0)
        T[row[pub.tf_msg[m]], :3, :3] = matrix_from_quat(pub.tf_quat[m])
        T[row[pub.tf_msg[m]], :3, 3] = pub.tf_xyz[m]
        T_edge[e] = T
    T_root = {root: np.repeat(np.eye(4)[None], len(ok), axis=0)}
    pending = list(T_edge)
    while pending:  # parents before children (a tree: every pass places at least one edge)
        placed = [e for e in pending if e[0] in T_root]
        if not placed:
            break
        for p, c in placed:
            T_root[c] = T_root[p] @ T_edge[(p, c)]
        pending = [e for e in pending if e not in placed]
    q = traj.q[k_msg[ok]]
    ref = [robot.link_poses(qk) for qk in q]
    links = sorted(set(ref[0]) & set(T_root)) if ref else []
    dpos = np.zeros((len(ok), 0))
    dang = np.zeros((len(ok), 0))
    if ref:
        T_fk = np.array([[r[nm] for nm in links] for r in ref])  # (M, L, 4, 4)
        T_tf = np.stack([T_root[nm] for nm in links], axis=1)
        if tool is not None and TCP_LINK in T_root:
            T_fk = np.concatenate([T_fk, robot.fk_tcp_batch(q, tool, method="pinocchio")[:, None]], axis=1)
            T_tf = np.concatenate([T_tf, T_root[TCP_LINK][:, None]], axis=1)
        dpos = np.linalg.norm(T_tf[..., :3, 3] - T_fk[..., :3, 3], axis=-1)
        dang = rotation_angle(T_tf[..., :3, :3], T_fk[..., :3, :3])
    missing = not ref or len(links) != len(ref[0]) or (tool is not None and TCP_LINK not in T_root)
    t_ok = t_msg[ok]
    worst_p = np.max(dpos, axis=1, initial=0.0) + (np.inf if missing else 0.0)
    worst_a = np.max(dang, axis=1, initial=0.0)
    checks.append(_row("/tf link position - FK", worst_p, TF_POS_TOL, "m", t_ok))
    checks.append(_row("/tf link orientation - FK", worst_a, TF_ANG_TOL, "rad", t_ok))
    return checks


def plan_json_warning(mcap: str | Path, embedded: Mapping) -> str | None:
    """One line if ``<OUT>.plan.json`` beside ``mcap`` is missing or not this file's summary, else None.

    ``embedded`` is the summary the MCAP stores (metadata ``seamplan.summary``: plan.json without its
    timings); a file without one (written by an old seamplan) gives None.
    """
    if not embedded:
        return None
    pj = plan_json_path(mcap)
    try:
        data = json.loads(pj.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return f"{pj}: missing (the plan summary of {mcap} should be beside it)"
    except (OSError, ValueError) as err:
        return f"{pj}: unreadable ({type(err).__name__}); it does not describe {mcap}"
    if not isinstance(data, dict) or without_timings(data) != dict(embedded):
        return f"{pj}: differs from the summary embedded in {mcap} (written by another plan run)"
    return None


def _fraction(value) -> float | None:
    """``value`` if it is a number in (0, 1] (a summary's ``air_speed_scale``), else None."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and 0.0 < value <= 1.0
    return float(value) if ok else None


def verify_file(
    mcap: str | Path, spec: str | Path | None = None, *, warn: Callable[[str], None] | None = None
) -> tuple[Verification, PlannedCell]:
    """Verify a trajectory file against the cell it was planned for (its plan record), or ``spec``.

    The tolerances are the cell's (``process.path_tolerance`` / ``angle_tolerance`` of the spec the file
    was planned from, or of ``spec``); the bridges' ``air_speed_scale`` is the one the file's embedded
    summary reports (or ``spec``'s; a file without it skips those rows). If the ``plan.json`` beside
    the file is missing or belongs to another plan, ``warn`` gets one line (default: ``seamplan:
    warning: ...`` on stderr); the checks and the exit code do not change.

    Raises:
        ExportError: the file cannot be read. SpecError: ``spec`` is invalid (or needed and missing).
    """
    loaded = read_mcap(mcap, published=True)
    cell = planned_cell(loaded, mcap, spec)
    say = warn or (lambda m: print(f"seamplan: warning: {m}", file=sys.stderr))
    w = plan_json_warning(mcap, loaded.summary)
    if w is not None:
        say(w)
    if not cell.has_joints:
        say(
            f"{mcap}: its plan record is format {cell.record.format_version} (an older seamplan): it "
            f"holds no solid meshes, so the TCP is not checked against the part's joint (re-plan, or "
            f"pass --spec SPEC)"
        )
    res = verify_trajectory(
        loaded.trajectory,
        cell.robot,
        cell.tool,
        cell.world,
        cell.seam_poses(),
        free_spin=cell.free_spin,
        pos_tol=cell.path_tolerance,
        ang_tol=cell.angle_tolerance,
        air_speed_scale=(
            cell.air_speed_scale  # the record (the file's, or --spec's)
            if cell.air_speed_scale is not None
            else _fraction(loaded.summary.get("air_speed_scale"))  # records written before it was stored
        ),
        joint_surfaces=cell.joint_surfaces(),
        standoff=cell.standoff,
        window=cell.window,
    )
    shown = verify_published(loaded.trajectory, cell.robot, loaded.published, cell.tool, loaded.urdf)
    res = Verification(res.checks + tuple(shown), res.samples, res.duration)
    return res, cell


__all__ = [
    "AIR_LABELS",
    "JOINT_ROW",
    "ORIENTATION_ROW",
    "SPIN_ROW",
    "TIP_ROW",
    "TRAVEL_ROW",
    "RATE_ROW",
    "WORK_ROW",
    "air_samples",
    "tip_penetration",
    "Check",
    "SeamAngles",
    "Verification",
    "plan_json_warning",
    "seam_torch_angles",
    "surface_distance",
    "tracked_torch_angles",
    "verify_file",
    "verify_published",
    "verify_trajectory",
    "window_excess",
]
