"""Independent re-check of a trajectory against a cell: trust nothing the planner computed.

Every sample is checked for: joint position limits, velocity and acceleration limits (the robot
file's values), collision with the full world (robot + tool + workpiece + obstacles, clearance
margin of the spec), and — during tracking segments — the TCP deviation from the seam: position
[m] and orientation [rad] between FK (pinocchio on the URDF, not the DH formulas the IK used) of
the sampled joints and the seam's own pose at the sample's arc length. Velocities and
accelerations are also re-derived by finite differences of the sampled positions, so a file whose
``qd``/``qdd`` columns lie is caught too.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.app.recorded import PlannedCell, planned_cell
from pipeline.geometry.transforms import rotation_angle
from pipeline.io.mcap_read import read_mcap
from pipeline.io.plan_json import plan_json_path, without_timings

# tolerances
LIMIT_TOL = 1e-6  # [rad], [rad/s], [rad/s^2]
FD_TOL = 0.05  # relative slack on finite-difference velocity/acceleration (sampling at the control rate)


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


def _ratio_row(name: str, value: np.ndarray, limits: np.ndarray, t: np.ndarray, tol: float) -> Check:
    """Worst |value|/limit over all joints (K, 6) -> a row with limit 1.0."""
    r = np.abs(value) / limits[None, :]
    per = r.max(axis=1) if r.size else np.zeros(0)
    over = (np.abs(value) > limits[None, :] * (1.0 + tol) + LIMIT_TOL).any(axis=1)
    k = int(np.argmax(per)) if per.size else 0
    return Check(
        name,
        float(per[k]) if per.size else 0.0,
        1.0,
        "× limit",
        int(over.sum()),
        float(t[k]) if per.size else 0.0,
    )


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
    collides = world.check(q)
    n_hit = int(collides.sum())
    t_hit = float(t[np.argmax(collides)]) if n_hit else 0.0
    checks.append(
        Check("collision (robot, tool, part, obstacles)", float(n_hit), 0.0, "samples", n_hit, t_hit)
    )

    on_track = np.array([traj.segments[i].kind == "track" for i in traj.segment]) & np.isfinite(traj.s)
    if seam_poses is not None and on_track.any():
        idx = np.flatnonzero(on_track)
        T_fk = robot.fk_tcp_batch(q[idx], tool, method="pinocchio")
        dpos = np.zeros(len(idx))
        dang = np.zeros(len(idx))
        seams = np.array([traj.segments[traj.segment[k]].seam for k in idx])
        for name in np.unique(seams):
            sel = seams == name
            T_ref = seam_poses[str(name)](traj.s[idx[sel]])
            dpos[sel] = np.linalg.norm(T_fk[sel, :3, 3] - T_ref[:, :3, 3], axis=1)
            if free_spin:
                cos = np.einsum("ij,ij->i", T_fk[sel, :3, 2], T_ref[:, :3, 2])
                dang[sel] = np.arccos(np.clip(cos, -1.0, 1.0))
            else:
                dang[sel] = rotation_angle(T_fk[sel, :3, :3], T_ref[:, :3, :3])
        checks.append(_row("TCP position off the seam", dpos, pos_tol, "m", t[idx]))
        checks.append(_row("TCP orientation off the seam", dang, ang_tol, "rad", t[idx]))
    return Verification(tuple(checks), len(t), float(t[-1]))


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


def verify_file(
    mcap: str | Path, spec: str | Path | None = None, *, warn: Callable[[str], None] | None = None
) -> tuple[Verification, PlannedCell]:
    """Verify a trajectory file against the cell it was planned for (its plan record), or ``spec``.

    The tolerances are the cell's (``process.path_tolerance`` / ``angle_tolerance`` of the spec the file
    was planned from, or of ``spec``). If the ``plan.json`` beside the file is missing or belongs to
    another plan, ``warn`` gets one line (default: ``seamplan: warning: ...`` on stderr); the checks
    and the exit code do not change.

    Raises:
        ExportError: the file cannot be read. SpecError: ``spec`` is invalid (or needed and missing).
    """
    loaded = read_mcap(mcap)
    cell = planned_cell(loaded, mcap, spec)
    w = plan_json_warning(mcap, loaded.summary)
    if w is not None:
        (warn or (lambda m: print(f"seamplan: warning: {m}", file=sys.stderr)))(w)
    res = verify_trajectory(
        loaded.trajectory,
        cell.robot,
        cell.tool,
        cell.world,
        cell.seam_poses(),
        free_spin=cell.free_spin,
        pos_tol=cell.path_tolerance,
        ang_tol=cell.angle_tolerance,
    )
    return res, cell


__all__ = ["Check", "Verification", "plan_json_warning", "verify_file", "verify_trajectory"]
