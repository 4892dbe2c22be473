"""Straight joint-space segments: input checks shared by the motion modules, dense validity checking.

Validity is a callable ``is_valid(q (6,)) -> bool`` (True = collision-free), optionally with a batched
``are_valid(Q (M, 6)) -> bool (M,)``. Units: [rad] for joints.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pipeline.errors import PlanningError

_WHERE = "pipeline.motion.paths"

DEFAULT_RESOLUTION = 0.015
"""Default collision-checking step along straight joint-space segments [rad]."""

DEFAULT_MAX_STEP = 0.1
"""Default bound on max_j |Δq_j| between consecutive lift-off samples [rad] (like ε_cont)."""

Validity = Callable[[np.ndarray], bool]
BatchValidity = Callable[[np.ndarray], np.ndarray]


def vec6(x: Any, name: str) -> np.ndarray:
    """``x`` as 6 finite joint values (6,) [rad]; PlanningError naming ``name`` otherwise."""
    a = np.asarray(x, dtype=float)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{_WHERE}: {name} must be 6 finite joint values [rad], got shape {a.shape}")
    return a


def limits6(x: Any, name: str) -> np.ndarray:
    """``x`` as 6 joint limits (6,) [rad] (+-inf allowed, NaN not)."""
    a = np.asarray(x, dtype=float)
    if a.shape != (6,) or np.any(np.isnan(a)):
        raise PlanningError(
            f"{_WHERE}: {name} must be 6 joint limits [rad] (±inf allowed), got shape {a.shape}"
        )
    return a


def pose4(T: Any, name: str) -> np.ndarray:
    """``T`` as a finite (4, 4) transform."""
    a = np.asarray(T, dtype=float)
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{_WHERE}: {name} must be a finite (4, 4) transform, got shape {a.shape}")
    return a


def batch_validity(is_valid: Validity, are_valid: BatchValidity | None) -> BatchValidity:
    """A batched validity ``Q (M, 6) -> bool (M,)``: ``are_valid`` if given, else ``is_valid`` per row."""
    if are_valid is not None:
        return lambda Q: np.asarray(are_valid(Q), dtype=bool).reshape(len(Q))
    return lambda Q: np.fromiter((bool(is_valid(q)) for q in Q), dtype=bool, count=len(Q))


# ----------------------------------------------------------------------------------------------
# Dense straight-segment checking (independent of OMPL)
# ----------------------------------------------------------------------------------------------


def densify(Q: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples every straight joint-space segment of a via-point path densely.

    Segment i (Q[i] → Q[i+1]) is split into ``n_i = max(1, ceil(max_j |ΔQ_j| / max_step))`` equal
    steps, so consecutive samples differ by at most ``max_step`` in every joint.

    Args:
        Q: Via points (V, 6) [rad], V >= 1.
        max_step: Largest joint step between samples [rad], > 0.

    Returns:
        ``(samples (K, 6) [rad], segment (K,) int)``: the samples (every via point included, in
        order) and, for each sample, the index of the segment it starts or lies on (the last via point
        belongs to segment V-2; for V == 1 it is 0).
    """
    Q = np.asarray(Q, dtype=float)
    if len(Q) == 1:
        return Q.copy(), np.zeros(1, dtype=int)
    dQ = np.diff(Q, axis=0)  # (V-1, 6)
    n = np.maximum(1, np.ceil(np.abs(dQ).max(axis=1) / max_step).astype(int))  # (V-1,)
    seg = np.repeat(np.arange(len(dQ)), n)
    start = np.repeat(np.cumsum(n) - n, n)
    t = (np.arange(n.sum()) - start) / n[seg]  # in [0, 1)
    samples = Q[seg] + t[:, None] * dQ[seg]
    samples = np.vstack([samples, Q[-1:]])
    return samples, np.append(seg, len(dQ) - 1)


def first_invalid_segment(Q: np.ndarray, are_valid: BatchValidity, max_step: float) -> int | None:
    """Index of the first straight segment of ``Q`` with an invalid sample, or None if all are valid.

    Args:
        Q: Via points (V, 6) [rad].
        are_valid: Batched validity ``Q (M, 6) -> bool (M,)``, True = collision-free.
        max_step: Sampling step [rad] (see :func:`densify`).
    """
    samples, seg = densify(Q, max_step)
    ok = np.asarray(are_valid(samples), dtype=bool)
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        return None
    i = int(bad[0])
    # An invalid interior via point is the first sample of its segment but also ends the previous one.
    return int(seg[i]) - 1 if i > 0 and seg[i] != seg[i - 1] else int(seg[i])


__all__ = [
    "DEFAULT_MAX_STEP",
    "DEFAULT_RESOLUTION",
    "BatchValidity",
    "Validity",
    "batch_validity",
    "densify",
    "first_invalid_segment",
    "limits6",
    "pose4",
    "vec6",
]
