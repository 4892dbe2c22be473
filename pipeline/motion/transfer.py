"""The transfer of a bridge: a collision-free joint path with OMPL RRTConnect and OMPL's path simplifier.

Deterministic: the same inputs and ``seed`` give the same path. OMPL's random numbers come from one
process-global seed generator, so the seed is set right before the planner objects of each call are
created (every bridge is reproducible from its own seed, whatever was planned before it in the
process, e.g. by a batch worker). OMPL's log output is switched off once per process. Units: [rad], [s].
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cache

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly
from pipeline.motion.paths import (
    DEFAULT_RESOLUTION,
    BatchValidity,
    Validity,
    batch_validity,
    first_invalid_segment,
    vec6,
)

_WHERE = "pipeline.motion.transfer"

DEFAULT_PLANNER_RANGE = 0.5
"""Default RRTConnect range (longest tree edge, L2 in joint space) [rad]. OMPL's own default (0.2 x the
space's extent, about 5.8 rad for UR limits) gave 2-5x longer simplified paths on the walled UR5
benchmark at similar planning time."""

# ----------------------------------------------------------------------------------------------
# Joint-space planning with OMPL
# ----------------------------------------------------------------------------------------------


def _ompl_seed(seed: int) -> int:
    # OMPL rejects seed 0 (it substitutes 1); map every int to [1, 2**32 - 1] deterministically.
    return int(seed) % 0xFFFFFFFF + 1


@dataclass(frozen=True)
class PlannerOptions:
    """Planner options shared by the public functions (see :func:`plan_joint_path`)."""

    seed: int
    time_budget: float = 5.0
    resolution: float = DEFAULT_RESOLUTION
    simplify: bool = True
    planner_range: float | None = DEFAULT_PLANNER_RANGE


@cache
def _quiet_ompl() -> None:
    """Switch OMPL's stderr logging off, once per process (its info lines and the re-seeding notice)."""
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)


def _ompl_plan(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    o: PlannerOptions,
) -> tuple[np.ndarray, np.ndarray]:
    """Runs RRTConnect (+ simplifier); returns (raw path, simplified path), each (V, 6) [rad]."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    _quiet_ompl()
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
            f"{_WHERE}: no collision-free joint path found within time_budget={o.time_budget:g} s "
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
    o = PlannerOptions(seed, time_budget, resolution, simplify, planner_range)
    return plan_path(q_start, q_goal, is_valid, lower, upper, o, are_valid)[0]


def plan_path(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    is_valid: Validity,
    lower: np.ndarray,
    upper: np.ndarray,
    o: PlannerOptions,
    are_valid: BatchValidity | None,
) -> tuple[np.ndarray, bool]:
    """:func:`plan_joint_path`, also returning whether the straight-line shortcut was taken."""
    q_start = vec6(q_start, "q_start")
    q_goal = vec6(q_goal, "q_goal")
    lower = vec6(lower, "lower")
    upper = vec6(upper, "upper")
    if not np.all(lower < upper):
        raise PlanningError(f"{_WHERE}: joint limits must satisfy lower < upper for every joint")
    if not (o.time_budget > 0 and o.resolution > 0):
        raise PlanningError(f"{_WHERE}: time_budget [s] and resolution [rad] must be > 0")
    if o.planner_range is not None and not o.planner_range > 0:
        raise PlanningError(f"{_WHERE}: planner_range [rad] must be > 0 or None (OMPL default)")
    for name, q in (("q_start", q_start), ("q_goal", q_goal)):
        out = np.flatnonzero((q < lower) | (q > upper))
        if out.size:
            raise PlanningError(f"{_WHERE}: {name} is outside the joint limits (joints {out.tolist()})")
    check = batch_validity(is_valid, are_valid)
    ends = check(np.stack([q_start, q_goal]))
    if not ends[0]:
        raise PlanningError(f"{_WHERE}: q_start of the joint path is in collision (invalid)")
    if not ends[1]:
        raise PlanningError(f"{_WHERE}: q_goal of the joint path is in collision (invalid)")

    straight = np.stack([q_start, q_goal])
    if first_invalid_segment(straight, check, o.resolution) is None:
        return readonly(straight), True

    raw, simplified = _ompl_plan(q_start, q_goal, is_valid, lower, upper, o)
    for Q in (simplified, raw):
        Q[0], Q[-1] = q_start, q_goal  # OMPL copies them; make the ends bit-exact regardless
        if np.all((Q >= lower) & (Q <= upper)) and first_invalid_segment(Q, check, o.resolution) is None:
            return readonly(Q), False
    raise PlanningError(
        f"{_WHERE}: OMPL's joint path failed the dense re-validation at resolution={o.resolution:g} rad "
        f"(seed={o.seed}); try a smaller resolution"
    )


__all__ = ["DEFAULT_PLANNER_RANGE", "PlannerOptions", "plan_joint_path", "plan_path"]
