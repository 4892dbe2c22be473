"""The timed, sampled joint trajectory: output of :mod:`pipeline.motion.timing`, input of export and verify.

Sampling: ``t[k] = k / rate`` exactly (uniform at the controller rate, ``t[0] = 0``). Every segment
starts and ends at rest and its duration is rounded *up* to a whole number of controller periods by
holding still (< 1 period per segment), so each segment boundary falls on a sample. Sample ``k``
belongs to segment ``segment[k]``; a boundary sample belongs to the segment that starts there
(the final sample to the last segment). Zero-duration segments (a one-waypoint track) own no sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly


@dataclass(frozen=True)
class SegmentInfo:
    """Where a plan segment sits in time and on the seam.

    Attributes:
        kind: ``'track'`` or ``'bridge'``.
        t0: Start time [s] (a sample time).
        t1: End time [s] (a sample time; includes the hold that rounds to whole periods).
        seam: Seam id for tracks; ``''`` for bridges.
        s0: Arc length [m] at the start of a track (NaN for bridges).
        s1: Arc length [m] at the end of a track (NaN for bridges).
        i0: First waypoint index of a track (-1 for bridges).
        i1: Last waypoint index of a track, inclusive (-1 for bridges).
        label: Human-readable label: ``'track saddle[0..999]'`` or the bridge kind.
        reason: Bridge reason (e.g. ``'reconfiguration at s=0.123 m on saddle'``); ``''`` for tracks.
        k0: First sample index owned by the segment.
        k1: One past the last sample index owned by the segment (``k0 == k1``: owns none).
    """

    kind: str
    t0: float
    t1: float
    seam: str = ""
    s0: float = math.nan
    s1: float = math.nan
    i0: int = -1
    i1: int = -1
    label: str = ""
    reason: str = ""
    k0: int = 0
    k1: int = 0

    def __post_init__(self):
        if self.kind not in ("track", "bridge"):
            raise PlanningError(
                f"pipeline.motion.trajectory.SegmentInfo.kind: {self.kind!r} is not one of track, bridge"
            )
        if not self.t1 >= self.t0:
            raise PlanningError(f"pipeline.motion.trajectory.SegmentInfo.t1: {self.t1} < t0 {self.t0}")


@dataclass(frozen=True)
class Slowdown:
    """A stretch of a track where a joint limit forces the TCP below the travel speed.

    Attributes:
        seam: Seam id.
        s0: Start arc length [m] of the stretch where the path speed is below travel speed
            (includes the deceleration into and acceleration out of the limited region).
        s1: End arc length [m] of that stretch.
        v_min: Lowest speed cap [m/s] in the stretch.
        joint: Index of the joint whose limit sets ``v_min``.
        limit: Which limit sets it: ``'velocity'``, ``'acceleration'`` or ``'jerk'``.
    """

    seam: str
    s0: float
    s1: float
    v_min: float
    joint: int
    limit: str


def _ro(name: str, value, shape: tuple, dtype=float) -> np.ndarray:
    arr = readonly(value, dtype)
    if arr.shape != shape:
        raise PlanningError(
            f"pipeline.motion.trajectory.Trajectory.{name}: shape {arr.shape}, expected {shape}"
        )
    return arr


@dataclass(frozen=True)
class Trajectory:
    """A joint trajectory sampled at the controller rate.

    Attributes:
        t: Sample times [s], ``t[k] = k / rate``. Shape: (K,).
        q: Joint positions [rad]. Shape: (K, n_dof).
        qd: Joint velocities [rad/s]. Shape: (K, n_dof).
        qdd: Joint accelerations [rad/s^2]. Shape: (K, n_dof).
        segment: Index into ``segments`` of the segment each sample belongs to. Shape: (K,).
        on_seam: True while the TCP is on the seam, i.e. for every sample of a track segment (its
            cruise and its start/stop ramps). Shape: (K,).
        s: Arc length [m] on the track's seam during tracks, NaN during bridges. Shape: (K,).
        segments: One :class:`SegmentInfo` per plan segment, in order.
        joint_names: Joint names, column order of q/qd/qdd. Length: n_dof.
        rate: Controller rate [Hz].
        slowdowns: Stretches where joint limits slowed the cruise below travel speed.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    segment: np.ndarray
    on_seam: np.ndarray
    s: np.ndarray
    segments: tuple[SegmentInfo, ...]
    joint_names: tuple[str, ...]
    rate: float
    slowdowns: tuple[Slowdown, ...] = ()

    def __post_init__(self):
        k = int(np.shape(self.t)[0]) if np.ndim(self.t) == 1 else -1
        if k < 1:
            raise PlanningError(
                f"pipeline.motion.trajectory.Trajectory.t: shape {np.shape(self.t)}, expected (K,) "
                "with K >= 1"
            )
        names = tuple(str(n) for n in self.joint_names)
        n = len(names)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "rate", float(self.rate))
        if not self.rate > 0.0:
            raise PlanningError(f"pipeline.motion.trajectory.Trajectory.rate: {self.rate} Hz, must be > 0")
        object.__setattr__(self, "t", _ro("t", self.t, (k,)))
        for name in ("q", "qd", "qdd"):
            object.__setattr__(self, name, _ro(name, getattr(self, name), (k, n)))
        object.__setattr__(self, "segment", _ro("segment", self.segment, (k,), np.int64))
        object.__setattr__(self, "on_seam", _ro("on_seam", self.on_seam, (k,), bool))
        object.__setattr__(self, "s", _ro("s", self.s, (k,)))
        segs = tuple(self.segments)
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "slowdowns", tuple(self.slowdowns))
        if k and (self.segment.min() < 0 or self.segment.max() >= len(segs)):
            raise PlanningError(
                f"pipeline.motion.trajectory.Trajectory.segment: indices outside 0..{len(segs) - 1}"
            )

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.t[-1])

    @property
    def n_dof(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    def __len__(self) -> int:
        return int(self.t.shape[0])


__all__ = ["SegmentInfo", "Slowdown", "Trajectory"]
