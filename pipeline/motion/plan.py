"""Plan data types: the ordered track and bridge segments that the timing stage turns into a trajectory.

A :class:`Plan` is what the planner hands to :mod:`pipeline.motion.timing`: an ordered tuple of
:class:`TrackSegment` (the TCP follows a seam on one IK branch) and :class:`BridgeSegment` (a
joint-space motion through via points: lift-off, transfer, landing, approach from / return to home).
Consecutive segments share their end configurations (``build_trajectory`` checks this).

All arrays are copied to float64 and made read-only; shapes are validated at construction and a
violation raises :class:`~pipeline.errors.PlanningError` with a one-line message naming the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly

BRIDGE_KINDS = ("liftoff", "transfer", "landing", "approach", "return")


def _frozen(name: str, value, shape: tuple, *, what: str) -> np.ndarray:
    """Copy ``value`` to a read-only float64 array and check its shape (None = any length)."""
    try:
        arr = readonly(value, float)
    except (TypeError, ValueError) as err:
        raise PlanningError(f"{what}.{name}: not a numeric array ({err})") from None
    if arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape, strict=True)):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise PlanningError(f"{what}.{name}: shape {arr.shape}, expected {want}")
    if not np.all(np.isfinite(arr)):
        raise PlanningError(f"{what}.{name}: contains NaN or inf")
    return arr


@dataclass(frozen=True)
class TrackSegment:
    """The TCP follows seam waypoints ``i0..i1`` (inclusive) on one IK branch (continuity state).

    Attributes:
        seam: Seam id the waypoints belong to.
        i0: First waypoint index (into that seam's waypoints).
        i1: Last waypoint index, inclusive; ``K >= i1 - i0 + 1`` points (more where the torch turns
            between orientation samples: inner points of a seam step, see ``pipeline.app.planner``).
        s: Arc length [m] of each waypoint from the seam start, strictly increasing. Shape: (K,).
        q: Joint configuration [rad] of the branch at each waypoint. Shape: (K, n_dof).
        T_world_tcp: Target TCP pose of each waypoint [m]. Shape: (K, 4, 4).
        state: Continuity-state label of the branch (from the states stage).
    """

    seam: str
    i0: int
    i1: int
    s: np.ndarray
    q: np.ndarray
    T_world_tcp: np.ndarray
    state: int = -1

    def __post_init__(self):
        what = f"pipeline.motion.plan.TrackSegment(seam={self.seam!r})"
        i0, i1 = int(self.i0), int(self.i1)
        if i0 < 0 or i1 < i0:
            raise PlanningError(f"{what}.i0/i1: need 0 <= i0 <= i1, got i0={i0}, i1={i1}")
        k = len(np.atleast_1d(self.s))
        if k < i1 - i0 + 1:
            raise PlanningError(f"{what}.s: {k} points for waypoints {i0}..{i1} (need at least one each)")
        object.__setattr__(self, "i0", i0)
        object.__setattr__(self, "i1", i1)
        object.__setattr__(self, "state", int(self.state))
        s = _frozen("s", self.s, (k,), what=what)
        if k > 1 and not np.all(np.diff(s) > 0.0):
            raise PlanningError(f"{what}.s: arc length must be strictly increasing")
        q = np.array(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] != k:
            raise PlanningError(f"{what}.q: shape {q.shape}, expected ({k}, n_dof)")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "q", _frozen("q", q, (k, q.shape[1]), what=what))
        T = _frozen("T_world_tcp", self.T_world_tcp, (k, 4, 4), what=what)
        object.__setattr__(self, "T_world_tcp", T)

    @property
    def length(self) -> float:
        """Arc length [m] covered by the segment."""
        return float(self.s[-1] - self.s[0])


@dataclass(frozen=True)
class BridgeSegment:
    """A joint-space motion through via points (the collision-checked path is the polyline between them).

    Attributes:
        kind: One of ``liftoff``, ``transfer``, ``landing``, ``approach``, ``return``.
        q: Via points [rad]; the first is the start, the last the end configuration.
            Shape: (V, n_dof), V >= 2.
        reason: Why the bridge exists, e.g. ``'reconfiguration at s=0.123 m on saddle'``.
        seam_from: Seam the bridge leaves (None for an approach from home).
        s_from: Arc length [m] on ``seam_from`` where it leaves (NaN if none).
        seam_to: Seam the bridge lands on (None for a return to home).
        s_to: Arc length [m] on ``seam_to`` where it lands (NaN if none).
    """

    kind: str
    q: np.ndarray
    reason: str = ""
    seam_from: str | None = None
    s_from: float = math.nan
    seam_to: str | None = None
    s_to: float = math.nan

    def __post_init__(self):
        what = f"pipeline.motion.plan.BridgeSegment(kind={self.kind!r})"
        if self.kind not in BRIDGE_KINDS:
            raise PlanningError(f"{what}.kind: {self.kind!r} is not one of {', '.join(BRIDGE_KINDS)}")
        q = np.array(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] < 2:
            raise PlanningError(f"{what}.q: shape {q.shape}, expected (V, n_dof) with V >= 2")
        object.__setattr__(self, "q", _frozen("q", q, (q.shape[0], q.shape[1]), what=what))
        object.__setattr__(self, "s_from", float(self.s_from))
        object.__setattr__(self, "s_to", float(self.s_to))


Segment = TrackSegment | BridgeSegment


@dataclass(frozen=True)
class Plan:
    """Ordered segments of one executable motion.

    Attributes:
        segments: Track and bridge segments in execution order.
        joint_names: Joint names in the column order of every ``q`` array. Length: n_dof.
        robot: Robot name (informational).
        info: Free-form string facts carried to the output (e.g. solver statistics).
    """

    segments: tuple[Segment, ...]
    joint_names: tuple[str, ...]
    robot: str = ""
    info: dict[str, str] = field(default_factory=dict)

    def __post_init__(self):
        segs = tuple(self.segments)
        names = tuple(str(n) for n in self.joint_names)
        if not segs:
            raise PlanningError(
                "pipeline.motion.plan.Plan.segments: empty, need at least one track or bridge segment"
            )
        if len(set(names)) != len(names) or not names:
            raise PlanningError(
                f"pipeline.motion.plan.Plan.joint_names: must be non-empty and unique, got {names}"
            )
        for k, seg in enumerate(segs):
            if not isinstance(seg, TrackSegment | BridgeSegment):
                raise PlanningError(
                    f"pipeline.motion.plan.Plan.segments[{k}]: {type(seg).__name__} is not a "
                    "TrackSegment or BridgeSegment"
                )
            if seg.q.shape[1] != len(names):
                raise PlanningError(
                    f"pipeline.motion.plan.Plan.segments[{k}].q: {seg.q.shape[1]} columns but "
                    f"{len(names)} joint_names"
                )
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "info", dict(self.info))

    @property
    def n_dof(self) -> int:
        """Number of joints."""
        return len(self.joint_names)


__all__ = ["BRIDGE_KINDS", "BridgeSegment", "Plan", "Segment", "TrackSegment"]
