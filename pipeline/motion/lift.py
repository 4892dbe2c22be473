"""Lift-off and landing: the TCP moves along its own -z axis with the orientation held, on one IK branch.

IK is a callable ``ik(Ts_base_tool0 (N,4,4)) -> (q (N,8,6), valid (N,8))`` or a DH object (then
:func:`pipeline.robot.ik.ik_branches` is used). Poses are in the robot's IK base frame (``base``).
Units: [rad] for joints, [m] for lengths.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.transforms import inv_T
from pipeline.motion.paths import DEFAULT_MAX_STEP, BatchValidity, first_invalid_segment, limits6, pose4, vec6

_WHERE = "pipeline.motion.lift"

DEFAULT_CLEARANCE = 0.03
"""Default lift-off / landing distance along -z_tcp [m]."""

_LIFT_STEP = 0.001  # default Cartesian spacing of lift-off samples [m]
_Q0_MATCH_TOL = 1e-5  # q0 must be an IK solution of its pose to this accuracy [rad]
_TWO_PI = 2.0 * math.pi

# ----------------------------------------------------------------------------------------------
# Cartesian lift-off / landing on one IK branch
# ----------------------------------------------------------------------------------------------


class Lift(NamedTuple):
    """A lift-off (or landing) path; unpacks as ``Q, ok, reason``."""

    Q: np.ndarray
    """Configurations (S, 6) [rad], read-only. On failure: the valid prefix (at least ``q0``)."""
    ok: bool
    """True if the whole lift stayed on the branch, inside the limits (and collision-free if checked)."""
    reason: str
    """Why ``ok`` is False (one line); empty when ok."""


def _ik_callable(ik: Any) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    if callable(ik):
        return ik
    from pipeline.robot.ik import ik_branches  # lazy: only when a DH object is passed

    return lambda Ts: ik_branches(ik, Ts)


def liftoff_path(
    q0: np.ndarray,
    T_base_tcp0: np.ndarray,
    T_tool0_tcp: np.ndarray,
    ik: Any,
    distance: float = DEFAULT_CLEARANCE,
    steps: int | None = None,
    *,
    max_step: float = DEFAULT_MAX_STEP,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
) -> Lift:
    """Retracts the TCP along its own -z axis, orientation fixed, staying on the IK branch of ``q0``.

    The poses are ``T_base_tcp(d) = T_base_tcp0 @ Tz(-d)`` for ``d`` in ``linspace(0, distance, steps)``;
    all are solved at once. At each step the solution nearest to the previous configuration is taken,
    after shifting every joint by the multiple of 2π closest to the previous value (so a configuration
    with e.g. wrist_3 = 2π + 0.3 stays there). A step with ``max_j |Δq_j| >= max_step`` means the
    branch was left (singularity, or the pose is not on a smooth branch): the lift stops there.

    Args:
        q0: Configuration at the seam (6,) [rad]; must solve ``T_base_tcp0`` (checked, 1e-5 rad).
        T_base_tcp0: TCP pose at the seam in the IK base frame (4, 4) [m].
        T_tool0_tcp: Tool transform, TCP in the flange frame (4, 4) [m].
        ik: ``ik(Ts_base_tool0 (N,4,4)) -> (q (N,8,6) [rad], valid (N,8) bool)``, or a DH object for
            ``pipeline.robot.ik.ik_branches``.
        distance: Lift distance along -z_tcp [m], >= 0.
        steps: Number of poses including d = 0 (default: 1 mm spacing, at least 2; 1 for distance 0,
            which returns just ``q0`` after checking it solves ``T_base_tcp0``).
        max_step: Largest allowed joint step between consecutive poses [rad].
        lower: Optional lower joint limits (6,) [rad]; leaving them fails the lift.
        upper: Optional upper joint limits (6,) [rad].

    Returns:
        :class:`Lift` ``(Q (S, 6), ok, reason)``; ``Q[0]`` is exactly ``q0``.
    """
    q0 = vec6(q0, "q0")
    T_base_tcp0 = pose4(T_base_tcp0, "T_base_tcp0")
    T_tool0_tcp = pose4(T_tool0_tcp, "T_tool0_tcp")
    if not (distance >= 0 and math.isfinite(distance)):
        raise PlanningError(f"{_WHERE}: lift distance must be a finite length >= 0 [m], got {distance}")
    if steps is None:
        steps = 1 if distance == 0 else max(2, math.ceil(distance / _LIFT_STEP) + 1)
    if steps < (1 if distance == 0 else 2):
        raise PlanningError(f"{_WHERE}: lift steps must be >= 2 (1 for distance 0), got {steps}")
    lo = np.full(6, -np.inf) if lower is None else limits6(lower, "lower")
    hi = np.full(6, np.inf) if upper is None else limits6(upper, "upper")

    d = np.linspace(0.0, float(distance), steps)  # (S,)
    Ts_base_tcp = np.broadcast_to(T_base_tcp0, (steps, 4, 4)).copy()
    Ts_base_tcp[:, :3, 3] -= d[:, None] * T_base_tcp0[:3, 2]  # T0 @ Tz(-d): move along -z_tcp
    Ts_base_tool0 = Ts_base_tcp @ inv_T(T_tool0_tcp)
    q_all, valid = _ik_callable(ik)(Ts_base_tool0)
    q_all = np.asarray(q_all, dtype=float).reshape(steps, -1, 6)  # (S, B, 6)
    valid = np.asarray(valid, dtype=bool).reshape(steps, -1) & np.all(np.isfinite(q_all), axis=2)

    Q = np.empty((steps, 6))
    prev = q0
    for k in range(steps):  # a sequential choice (each step depends on the previous one)
        cand = q_all[k] + _TWO_PI * np.round((prev - q_all[k]) / _TWO_PI)  # (B, 6) unwrapped near prev
        jump = np.where(valid[k], np.abs(cand - prev).max(axis=1), np.inf)  # (B,)
        b = int(np.argmin(jump)) if jump.size else -1
        if b < 0 or not np.isfinite(jump[b]):
            return _lift_fail(Q[:k], q0, f"no IK solution at d={d[k]:.4f} m along -z_tcp")
        if k == 0:
            if jump[b] > _Q0_MATCH_TOL:
                return _lift_fail(
                    Q[:0], q0, f"q0 is not an IK solution of T_base_tcp0 (nearest {jump[b]:.2e} rad away)"
                )
            Q[0] = q0
            continue
        if jump[b] >= max_step:
            return _lift_fail(
                Q[:k],
                q0,
                f"left the IK branch at d={d[k]:.4f} m "
                f"(joint step {jump[b]:.3f} rad >= max_step {max_step:g})",
            )
        out = np.flatnonzero((cand[b] < lo) | (cand[b] > hi))
        if out.size:
            return _lift_fail(Q[:k], q0, f"joints {out.tolist()} leave the limits at d={d[k]:.4f} m")
        Q[k] = prev = cand[b]
    return Lift(readonly(Q), True, "")


def _lift_fail(Q_prefix: np.ndarray, q0: np.ndarray, reason: str) -> Lift:
    Q = Q_prefix if len(Q_prefix) else q0[None]
    return Lift(readonly(Q), False, reason)


def landing_path(
    q1: np.ndarray,
    T_base_tcp1: np.ndarray,
    T_tool0_tcp: np.ndarray,
    ik: Any,
    distance: float = DEFAULT_CLEARANCE,
    steps: int | None = None,
    **kwargs: Any,
) -> Lift:
    """Approach along +z_tcp ending exactly at ``q1``: the reverse of :func:`liftoff_path` from ``q1``.

    Args:
        q1: Configuration at the seam where the landing ends (6,) [rad].
        T_base_tcp1: TCP pose there (4, 4) [m].
        T_tool0_tcp: Tool transform (4, 4) [m].
        ik: As for :func:`liftoff_path`.
        distance: Landing distance [m].
        steps: As for :func:`liftoff_path`.
        **kwargs: ``max_step``, ``lower``, ``upper`` as for :func:`liftoff_path`.

    Returns:
        :class:`Lift` whose ``Q`` ends with ``q1`` (on failure: the reversed valid prefix).
    """
    lift = liftoff_path(q1, T_base_tcp1, T_tool0_tcp, ik, distance, steps, **kwargs)
    return Lift(readonly(lift.Q[::-1]), lift.ok, lift.reason)


def check_lift(lift: Lift, check: BatchValidity, resolution: float, what: str) -> Lift:
    """Marks a lift as failed if any densely sampled configuration is invalid (collides)."""
    if not lift.ok:
        return lift
    bad = first_invalid_segment(lift.Q, check, resolution)
    if bad is None:
        return lift
    return Lift(lift.Q, False, f"{what} collides near sample {bad} of {len(lift.Q)}")


__all__ = ["DEFAULT_CLEARANCE", "Lift", "check_lift", "landing_path", "liftoff_path"]
