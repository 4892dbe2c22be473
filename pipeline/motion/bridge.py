"""Reconfiguration motions: lift-off along -z_tcp, a collision-free joint path, landing (DESIGN §4).

A *bridge* joins the end of one tracking segment (configuration ``q_from`` at TCP pose ``T_from``) to
the start of the next (``q_to`` at ``T_to``), usually on a different IK branch:

1. **lift-off** (:func:`liftoff_path`): the TCP retracts along its own -z axis by a clearance
   (default 30 mm) with the orientation held, staying on the IK branch of ``q_from`` (no jumps, no
   2π wraps);
2. **transfer** (:func:`plan_joint_path`): a collision-free joint-space path from the lift-off end to
   the landing start, found with OMPL RRTConnect and shortened with OMPL's path simplifier;
3. **landing**: the reverse of a lift-off computed from ``q_to``.

:func:`bridge` composes the three; :func:`approach` (home → first seam point) and :func:`retreat`
(last seam point → home) are the one-sided variants. Everything is deterministic under ``seed``.

This module depends on no other stage's internals: validity is a callable ``is_valid(q) -> bool``
(True = collision-free; e.g. ``collision_world.is_free``), optionally with a batched
``are_valid(Q (M,6)) -> bool (M,)`` (e.g. ``lambda Q: ~collision_world.check(Q)``) that is used for the
dense re-validation, and IK is a callable ``ik(Ts_base_tool0 (N,4,4)) -> (q (N,8,6), valid (N,8))``
(or a DH object, for which ``pipeline.robot.ik.ik_branches`` is imported lazily). All poses here are in the
robot's IK base frame (``base``); the caller converts from world.

Units: [rad] for joints, [m] for lengths, [s] for times.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.transforms import inv_T

__all__ = [
    "DEFAULT_CLEARANCE",
    "DEFAULT_MAX_STEP",
    "DEFAULT_PLANNER_RANGE",
    "DEFAULT_RESOLUTION",
    "Bridge",
    "Lift",
    "approach",
    "bridge",
    "densify",
    "first_invalid_segment",
    "liftoff_path",
    "landing_path",
    "plan_joint_path",
    "retreat",
]

DEFAULT_RESOLUTION = 0.015
"""Default collision-checking step along straight joint-space segments [rad]."""

DEFAULT_CLEARANCE = 0.03
"""Default lift-off / landing distance along -z_tcp [m]."""

DEFAULT_PLANNER_RANGE = 0.5
"""Default RRTConnect range (longest tree edge, L2 in joint space) [rad]. OMPL's own default (0.2 x the
space's extent, about 5.8 rad for UR limits) gave 2-5x longer simplified paths on the walled UR5
benchmark at similar planning time."""

DEFAULT_MAX_STEP = 0.1
"""Default bound on max_j |Δq_j| between consecutive lift-off samples [rad] (like ε_cont)."""

_LIFT_STEP = 0.001  # default Cartesian spacing of lift-off samples [m]
_Q0_MATCH_TOL = 1e-5  # q0 must be an IK solution of its pose to this accuracy [rad]
_TWO_PI = 2.0 * math.pi

Validity = Callable[[np.ndarray], bool]
BatchValidity = Callable[[np.ndarray], np.ndarray]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)  # copy: the caller's array stays writable and unaliased
    a.setflags(write=False)
    return a


def _vec6(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"bridge.py: {name} must be 6 finite joint values [rad], got shape {a.shape}")
    return a


def _limits6(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (6,) or np.any(np.isnan(a)):
        raise PlanningError(
            f"bridge.py: {name} must be 6 joint limits [rad] (±inf allowed), got shape {a.shape}"
        )
    return a


def _pose(T: Any, name: str) -> np.ndarray:
    a = np.asarray(T, dtype=float)
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise PlanningError(f"bridge.py: {name} must be a finite (4, 4) transform, got shape {a.shape}")
    return a


def _batch_validity(is_valid: Validity, are_valid: BatchValidity | None) -> BatchValidity:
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


# ----------------------------------------------------------------------------------------------
# Joint-space planning with OMPL
# ----------------------------------------------------------------------------------------------


def _ompl_seed(seed: int) -> int:
    # OMPL rejects seed 0 (it substitutes 1); map every int to [1, 2**32 - 1] deterministically.
    return int(seed) % 0xFFFFFFFF + 1


@dataclass(frozen=True)
class _Opts:
    """Planner options shared by the public functions (see :func:`plan_joint_path`)."""

    seed: int
    time_budget: float = 5.0
    resolution: float = DEFAULT_RESOLUTION
    simplify: bool = True
    planner_range: float | None = DEFAULT_PLANNER_RANGE


def _ompl_plan(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    o: _Opts,
) -> tuple[np.ndarray, np.ndarray]:
    """Runs RRTConnect (+ simplifier); returns (raw path, simplified path), each (V, 6) [rad]."""
    from ompl import util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # OMPL logs to stderr (info, and a re-seeding error, below)
    try:
        return _ompl_plan_quiet(q_start, q_goal, is_valid, lower, upper, o)
    finally:
        ou.setLogLevel(level)


def _ompl_plan_quiet(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    o: _Opts,
) -> tuple[np.ndarray, np.ndarray]:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    # The global seed must be set before any OMPL object that owns an RNG (state sampler, planner,
    # simplifier) is created; every RNG made afterwards draws its seed from this sequence. OMPL logs
    # "Random number generation already started" when re-seeding, but it does re-seed the generator of
    # the per-instance seeds: same seed -> same sequence (tested in tests/test_bridge.py).
    ou.RNG.setSeed(_ompl_seed(o.seed))

    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for j in range(6):
        bounds.setLow(j, float(lower[j]))
        bounds.setHigh(j, float(upper[j]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    errors: list[BaseException] = []

    def checker(state) -> bool:
        if errors:
            return False
        try:
            q = np.array([state[0], state[1], state[2], state[3], state[4], state[5]])
            return bool(is_valid(q))  # OMPL 2.0.1's binding needs a real Python bool
        except BaseException as exc:  # propagate after solve(); raising through C++ is not safe
            errors.append(exc)
            return False

    ss.setStateValidityChecker(checker)
    si = ss.getSpaceInformation()
    # OMPL's resolution is a fraction of the space's maximum extent (L2 diameter); an L2 step of at
    # most `resolution` bounds every joint's step by `resolution` too.
    si.setStateValidityCheckingResolution(o.resolution / space.getMaximumExtent())
    planner = og.RRTConnect(si)
    if o.planner_range is not None:
        planner.setRange(float(o.planner_range))
    ss.setPlanner(planner)

    start = space.allocState()
    goal = space.allocState()
    for j in range(6):
        start[j] = float(q_start[j])
        goal[j] = float(q_goal[j])
    ss.setStartAndGoalStates(start, goal)

    deadline = time.perf_counter() + float(o.time_budget)
    # Stop at the deadline, or at once if the validity function raised (checked every iteration).
    ss.solve(ob.PlannerTerminationCondition(lambda: bool(errors) or time.perf_counter() > deadline))
    if errors:
        raise errors[0]
    if not ss.haveExactSolutionPath():
        raise PlanningError(
            f"bridge.py: no collision-free joint path found within time_budget={o.time_budget:g} s "
            f"(OMPL RRTConnect, seed={o.seed})"
        )
    path = ss.getSolutionPath()
    raw = _path_array(path)
    if o.simplify:
        ps = og.PathSimplifier(si)
        # A fixed sequence (no wall-clock limits) so the result depends only on the seed:
        # remove vertices, collapse neighbours, then partial shortcuts, then remove vertices again.
        ps.reduceVertices(path)
        ps.collapseCloseVertices(path)
        for _ in range(5):
            if not ps.reduceVertices(path):
                break
        for _ in range(5):
            if not ps.partialShortcutPath(path):
                break
        for _ in range(5):
            if not ps.reduceVertices(path):
                break
        if errors:
            raise errors[0]
    return raw, _path_array(path)


def _path_array(path) -> np.ndarray:
    n = path.getStateCount()
    Q = np.empty((n, 6))
    for i in range(n):
        s = path.getState(i)
        Q[i] = [s[0], s[1], s[2], s[3], s[4], s[5]]
    return Q


def plan_joint_path(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    seed: int,
    time_budget: float = 5.0,
    resolution: float = DEFAULT_RESOLUTION,
    simplify: bool = True,
    planner_range: float | None = DEFAULT_PLANNER_RANGE,
    are_valid: BatchValidity | None = None,
) -> np.ndarray:
    """Collision-free joint-space path as straight-segment via points (OMPL RRTConnect + simplifier).

    If the straight segment ``q_start → q_goal`` is valid it is returned directly (2 via points) without
    calling OMPL. Otherwise RRTConnect plans in the joint box [lower, upper] and OMPL's
    ``PathSimplifier`` (reduceVertices, collapseCloseVertices, partialShortcutPath — a fixed sequence, no
    wall-clock limit) shortens the result. The returned path is re-validated here, independently of
    OMPL, by sampling every segment with a joint step <= ``resolution``; if the simplified path fails
    that check the unsimplified one is tried, and if that fails too a :class:`PlanningError` is raised.
    Same inputs and same ``seed`` give an identical path (OMPL runs single-threaded; the wall-clock
    budget only decides *whether* a path is found, not which).

    Args:
        q_start: Start configuration (6,) [rad]; exactly the first returned via point.
        q_goal: Goal configuration (6,) [rad]; exactly the last returned via point.
        is_valid: ``is_valid(q (6,)) -> bool``, True if the configuration is collision-free.
        lower: Lower joint limits (6,) [rad].
        upper: Upper joint limits (6,) [rad].
        seed: Seed of OMPL's random number generator (any int).
        time_budget: Planner time limit [s].
        resolution: Collision-checking step along straight segments [rad], absolute: OMPL checks
            motions with an L2 joint step <= ``resolution`` (so every joint moves <= ``resolution``
            between checks), and the dense re-validation uses a per-joint step <= ``resolution``.
        simplify: Run OMPL's path simplifier (otherwise return RRTConnect's raw via points).
        planner_range: RRTConnect range [rad] (longest tree edge); None = OMPL's default.
        are_valid: Optional batched validity ``Q (M, 6) -> bool (M,)`` used for the straight-line and
            dense re-validation checks (faster than calling ``is_valid`` per sample).

    Returns:
        Via points (V, 6) [rad], V >= 2, read-only.

    Raises:
        PlanningError: Bad inputs, start or goal invalid or outside the limits, or no path found
            within ``time_budget`` (one line; the caller adds the seam positions).
    """
    o = _Opts(seed, time_budget, resolution, simplify, planner_range)
    return _plan(q_start, q_goal, is_valid, lower, upper, o, are_valid)[0]


def _plan(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    o: _Opts,
    are_valid: BatchValidity | None,
) -> tuple[np.ndarray, bool]:
    """:func:`plan_joint_path`, also returning whether the straight-line shortcut was taken."""
    q_start = _vec6(q_start, "q_start")
    q_goal = _vec6(q_goal, "q_goal")
    lower = _vec6(lower, "lower")
    upper = _vec6(upper, "upper")
    if not np.all(lower < upper):
        raise PlanningError("bridge.py: joint limits must satisfy lower < upper for every joint")
    if not (o.time_budget > 0 and o.resolution > 0):
        raise PlanningError("bridge.py: time_budget [s] and resolution [rad] must be > 0")
    if o.planner_range is not None and not o.planner_range > 0:
        raise PlanningError("bridge.py: planner_range [rad] must be > 0 or None (OMPL default)")
    for name, q in (("q_start", q_start), ("q_goal", q_goal)):
        out = np.flatnonzero((q < lower) | (q > upper))
        if out.size:
            raise PlanningError(f"bridge.py: {name} is outside the joint limits (joints {out.tolist()})")
    check = _batch_validity(is_valid, are_valid)
    ends = check(np.stack([q_start, q_goal]))
    if not ends[0]:
        raise PlanningError("bridge.py: q_start of the joint path is in collision (invalid)")
    if not ends[1]:
        raise PlanningError("bridge.py: q_goal of the joint path is in collision (invalid)")

    straight = np.stack([q_start, q_goal])
    if first_invalid_segment(straight, check, o.resolution) is None:
        return _frozen(straight), True

    raw, simplified = _ompl_plan(q_start, q_goal, is_valid, lower, upper, o)
    for Q in (simplified, raw):
        Q[0], Q[-1] = q_start, q_goal  # OMPL copies them; make the ends bit-exact regardless
        if np.all((Q >= lower) & (Q <= upper)) and first_invalid_segment(Q, check, o.resolution) is None:
            return _frozen(Q), False
    raise PlanningError(
        f"bridge.py: OMPL's joint path failed the dense re-validation at resolution={o.resolution:g} rad "
        f"(seed={o.seed}); try a smaller resolution"
    )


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
    q0 = _vec6(q0, "q0")
    T_base_tcp0 = _pose(T_base_tcp0, "T_base_tcp0")
    T_tool0_tcp = _pose(T_tool0_tcp, "T_tool0_tcp")
    if not (distance >= 0 and math.isfinite(distance)):
        raise PlanningError(f"bridge.py: lift distance must be a finite length >= 0 [m], got {distance}")
    if steps is None:
        steps = 1 if distance == 0 else max(2, math.ceil(distance / _LIFT_STEP) + 1)
    if steps < (1 if distance == 0 else 2):
        raise PlanningError(f"bridge.py: lift steps must be >= 2 (1 for distance 0), got {steps}")
    lo = np.full(6, -np.inf) if lower is None else _limits6(lower, "lower")
    hi = np.full(6, np.inf) if upper is None else _limits6(upper, "upper")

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
    return Lift(_frozen(Q), True, "")


def _lift_fail(Q_prefix: np.ndarray, q0: np.ndarray, reason: str) -> Lift:
    Q = Q_prefix if len(Q_prefix) else q0[None]
    return Lift(_frozen(Q), False, reason)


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
    return Lift(_frozen(lift.Q[::-1]), lift.ok, lift.reason)


def _check_lift(lift: Lift, check: BatchValidity, resolution: float, what: str) -> Lift:
    """Marks a lift as failed if any densely sampled configuration is invalid (collides)."""
    if not lift.ok:
        return lift
    bad = first_invalid_segment(lift.Q, check, resolution)
    if bad is None:
        return lift
    return Lift(lift.Q, False, f"{what} collides near sample {bad} of {len(lift.Q)}")


# ----------------------------------------------------------------------------------------------
# Bridges
# ----------------------------------------------------------------------------------------------

_EMPTY = np.empty((0, 6))


@dataclass(frozen=True, eq=False)  # eq on arrays is ambiguous; compare fields with np.array_equal
class Bridge:
    """A reconfiguration motion: lift-off, joint-space transfer, landing. Arrays are read-only.

    Consecutive parts share their junction configuration (``liftoff[-1] == transfer[0]``,
    ``transfer[-1] == landing[0]``); :meth:`path` joins them without duplicates. For :func:`approach`
    ``liftoff`` is empty, for :func:`retreat` ``landing`` is empty.
    """

    liftoff: np.ndarray
    """Lift-off configurations (S, 6) [rad], S >= 0."""
    transfer: np.ndarray
    """Transfer via points (V, 6) [rad], straight segments between them; (0, 6) if not planned."""
    landing: np.ndarray
    """Landing configurations (S', 6) [rad], S' >= 0."""
    liftoff_ok: bool
    """Lift-off stayed on the branch, inside the limits and collision-free."""
    landing_ok: bool
    """Landing stayed on the branch, inside the limits and collision-free."""
    transfer_ok: bool
    """The transfer was planned (False only when skipped because a lift failed)."""
    liftoff_reason: str = ""
    """Why the lift-off failed (one line), else empty."""
    landing_reason: str = ""
    """Why the landing failed (one line), else empty."""
    transfer_reason: str = ""
    """Why the transfer was not planned, else empty."""
    transfer_straight: bool = False
    """The transfer is the straight segment (no OMPL call was needed)."""
    planning_time: float = 0.0
    """Wall-clock time spent in this bridge (IK, checks and OMPL) [s]."""

    def __post_init__(self):
        for name in ("liftoff", "transfer", "landing"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim != 2 or a.shape[1] != 6:
                raise PlanningError(f"bridge.py: Bridge.{name} must have shape (K, 6), got {a.shape}")
            object.__setattr__(self, name, _frozen(a))

    @property
    def ok(self) -> bool:
        """True if every part succeeded."""
        return self.liftoff_ok and self.landing_ok and self.transfer_ok

    def path(self) -> np.ndarray:
        """Joint path (K, 6) [rad]: lift-off, transfer and landing joined, junction duplicates dropped."""
        parts = [p for p in (self.liftoff, self.transfer, self.landing) if len(p)]
        if not parts:
            return _frozen(_EMPTY)
        out = [parts[0]]
        for p in parts[1:]:
            out.append(p[1:] if np.array_equal(p[0], out[-1][-1]) else p)
        return _frozen(np.vstack(out))


def bridge(
    q_from: np.ndarray,
    T_base_tcp_from: np.ndarray,
    q_to: np.ndarray,
    T_base_tcp_to: np.ndarray,
    *,
    T_tool0_tcp: np.ndarray,
    ik: Any,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int,
    clearance: float = DEFAULT_CLEARANCE,
    steps: int | None = None,
    max_step: float = DEFAULT_MAX_STEP,
    time_budget: float = 5.0,
    resolution: float = DEFAULT_RESOLUTION,
    simplify: bool = True,
    planner_range: float | None = DEFAULT_PLANNER_RANGE,
    are_valid: BatchValidity | None = None,
) -> Bridge:
    """Lift-off from ``q_from``, collision-free transfer, landing on ``q_to``.

    Lift-off and landing are computed with :func:`liftoff_path` / :func:`landing_path` and densely
    collision-checked (joint step <= ``resolution``). If either fails (branch left, limits, no IK,
    collision) the failure is reported in the returned :class:`Bridge` (``*_ok`` False, ``*_reason``)
    and the transfer is not planned — the caller decides (e.g. retry with another clearance, or raise
    with the seam position). Otherwise the transfer is :func:`plan_joint_path` from the lift-off end to
    the landing start.

    Args:
        q_from: Configuration where the previous tracking segment ends (6,) [rad].
        T_base_tcp_from: TCP pose there, IK base frame (4, 4) [m].
        q_to: Configuration where the next tracking segment starts (6,) [rad].
        T_base_tcp_to: TCP pose there (4, 4) [m].
        T_tool0_tcp: Tool transform, TCP in the flange frame (4, 4) [m].
        ik: IK callable or DH object (see :func:`liftoff_path`).
        is_valid: ``is_valid(q (6,)) -> bool``, True = collision-free.
        lower: Lower joint limits (6,) [rad].
        upper: Upper joint limits (6,) [rad].
        seed: Seed for OMPL.
        clearance: Lift-off and landing distance along -z_tcp [m].
        steps: Lift samples including the seam pose (default: 1 mm spacing).
        max_step: Largest joint step between lift samples [rad].
        time_budget: OMPL time limit for the transfer [s].
        resolution: Collision-checking step along joint segments [rad] (see :func:`plan_joint_path`).
        simplify: Simplify the transfer path.
        planner_range: RRTConnect range [rad]; None = OMPL's default.
        are_valid: Optional batched validity ``Q (M, 6) -> bool (M,)``.

    Returns:
        The :class:`Bridge`.

    Raises:
        PlanningError: No transfer found within ``time_budget`` (or bad inputs).
    """
    t0 = time.perf_counter()
    o = _Opts(seed, time_budget, resolution, simplify, planner_range)
    check = _batch_validity(is_valid, are_valid)
    kw = {"max_step": max_step, "lower": lower, "upper": upper}
    up = liftoff_path(q_from, T_base_tcp_from, T_tool0_tcp, ik, clearance, steps, **kw)
    up = _check_lift(up, check, resolution, "lift-off")
    down = landing_path(q_to, T_base_tcp_to, T_tool0_tcp, ik, clearance, steps, **kw)
    down = _check_lift(down, check, resolution, "landing")
    transfer, straight, reason = _EMPTY, False, ""
    if up.ok and down.ok:
        transfer, straight = _plan(up.Q[-1], down.Q[0], is_valid, lower, upper, o, are_valid)
    else:
        reason = "not planned: " + ("lift-off" if not up.ok else "landing") + " failed"
    return Bridge(
        liftoff=up.Q,
        transfer=transfer,
        landing=down.Q,
        liftoff_ok=up.ok,
        landing_ok=down.ok,
        transfer_ok=not reason,
        liftoff_reason=up.reason,
        landing_reason=down.reason,
        transfer_reason=reason,
        transfer_straight=straight,
        planning_time=time.perf_counter() - t0,
    )


def approach(
    q_home: np.ndarray,
    q_first: np.ndarray,
    T_base_tcp_first: np.ndarray,
    **kwargs: Any,
) -> Bridge:
    """From a home configuration to the first seam configuration: transfer, then landing.

    Args:
        q_home: Home configuration (6,) [rad].
        q_first: First tracking configuration (6,) [rad].
        T_base_tcp_first: TCP pose there, IK base frame (4, 4) [m].
        **kwargs: Keyword arguments of :func:`bridge` (``T_tool0_tcp``, ``ik``, ``is_valid``, ``lower``,
            ``upper``, ``seed`` required; ``clearance``, ``time_budget``, ... optional).

    Returns:
        A :class:`Bridge` with an empty ``liftoff``; ``transfer[0]`` is exactly ``q_home``.
    """
    return _one_sided(q_home, q_first, T_base_tcp_first, to_seam=True, **kwargs)


def retreat(
    q_last: np.ndarray,
    T_base_tcp_last: np.ndarray,
    q_home: np.ndarray,
    **kwargs: Any,
) -> Bridge:
    """From the last seam configuration back to home: lift-off, then transfer.

    Args:
        q_last: Last tracking configuration (6,) [rad].
        T_base_tcp_last: TCP pose there, IK base frame (4, 4) [m].
        q_home: Home configuration (6,) [rad].
        **kwargs: Keyword arguments of :func:`bridge`.

    Returns:
        A :class:`Bridge` with an empty ``landing``; ``transfer[-1]`` is exactly ``q_home``.
    """
    return _one_sided(q_home, q_last, T_base_tcp_last, to_seam=False, **kwargs)


def _one_sided(
    q_home: np.ndarray,
    q_seam: np.ndarray,
    T_base_tcp_seam: np.ndarray,
    *,
    to_seam: bool,
    T_tool0_tcp: np.ndarray,
    ik: Any,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    seed: int,
    clearance: float = DEFAULT_CLEARANCE,
    steps: int | None = None,
    max_step: float = DEFAULT_MAX_STEP,
    time_budget: float = 5.0,
    resolution: float = DEFAULT_RESOLUTION,
    simplify: bool = True,
    planner_range: float | None = DEFAULT_PLANNER_RANGE,
    are_valid: BatchValidity | None = None,
) -> Bridge:
    t0 = time.perf_counter()
    o = _Opts(seed, time_budget, resolution, simplify, planner_range)
    q_home = _vec6(q_home, "q_home")
    check = _batch_validity(is_valid, are_valid)
    kw = {"max_step": max_step, "lower": lower, "upper": upper}
    what = "landing" if to_seam else "lift-off"
    fn = landing_path if to_seam else liftoff_path
    lift = _check_lift(
        fn(q_seam, T_base_tcp_seam, T_tool0_tcp, ik, clearance, steps, **kw), check, resolution, what
    )
    transfer, straight, reason = _EMPTY, False, ""
    if lift.ok:
        a, b = (q_home, lift.Q[0]) if to_seam else (lift.Q[-1], q_home)
        transfer, straight = _plan(a, b, is_valid, lower, upper, o, are_valid)
    else:
        reason = f"not planned: {what} failed"
    if to_seam:
        parts = {"liftoff": _EMPTY, "liftoff_ok": True, "landing": lift.Q, "landing_ok": lift.ok}
        parts["landing_reason"] = lift.reason
    else:
        parts = {"liftoff": lift.Q, "liftoff_ok": lift.ok, "landing": _EMPTY, "landing_ok": True}
        parts["liftoff_reason"] = lift.reason
    return Bridge(
        transfer=transfer,
        transfer_ok=not reason,
        transfer_reason=reason,
        transfer_straight=straight,
        planning_time=time.perf_counter() - t0,
        **parts,
    )
