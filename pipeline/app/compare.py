"""The paper's Table II for one part: our plan against random-greedy, nearest-IK and the ladder.

Every method is judged on the same seam candidates (``pipeline.app.planner.plan_seam``) with the same
metrics, computed here from its candidate sequence (one configuration per reachable waypoint):

* **reconfigurations**: state switches + unreachable gaps crossed (``CandidatePath``).
* **estimated time** [s]: home to home, the planner's :class:`~pipeline.planning.cost.CycleTimeModel`
  (``planner.cycle_time_model``: tracking at travel speed, slowed where a joint would exceed its
  speed, with start/stop ramps; each reconfiguration = lift-off, straight jerk-limited joint move,
  landing) plus the approach from home to the first configuration and the return from the last
  (``CycleTimeModel.home_time``), for every method alike: ``estimated_time = track_time + bridge_time
  + home_time``. Ours minimises exactly that among the sequences with the fewest reconfigurations,
  so no method with as few reconfigurations shows a smaller time. The real ruckig cycle time of our
  plan is what ``seamplan plan`` reports; baselines are never timed with ruckig (they have no bridges),
  so the comparison uses the estimate.
* **motion model** of a sequence: consecutive chosen configurations are joined by straight lines in
  joint space. A *tracking step* joins two consecutive waypoints on the same state; every other step
  (a switch, or across an unreachable gap) is a *reconfiguration move*. Approach from and return to
  home count in the estimated time only (not in the path lengths and boxes below).
* **TCP path** [m]: tracking steps contribute the chord between the TCP positions (FK) of their two
  configurations (waypoints are ~1 mm apart; the chord sum is the seam polyline). Reconfiguration moves
  are sampled densely (max joint step ``max_step`` rad) and FK'd (``robot.fk_tcp_batch``); their
  polyline length is added. **Efficiency T** = tracking TCP length / total TCP length, in (0, 1]
  (this is an estimate of the real bridges: those also lift off along -z_tcp and avoid obstacles).
* **joint path** [rad]: sum of the joint-space L2 lengths of the steps (straight moves: exact).
  **Efficiency J** = tracking joint length / total joint length. ``joint_length_5`` is the same total
  over the first five joints (the paper's middle number; the last wrist joint spins freely for a
  round torch).
* **bounding boxes**: axis-aligned box (min, max) [m] in the world frame of (a) every TCP sample and
  (b) every URDF link origin plus the TCP over the same joint samples (the paper's "workcell
  admitting this motion"; link geometry not included).

Random-greedy (paper §V-B) has no single path: its exact distribution of reconfiguration counts, mean
and chance of optimal come from :func:`pipeline.planning.baselines.random_greedy_stats` (exact
fractions), both weighted by probability and unweighted over the leaves of the choice tree (the
paper's statistics);
one seeded sample of the policy (:func:`random_greedy_path`) is also measured like the other methods.

**Physical labels** (:mod:`pipeline.planning.physical`): configurations equal modulo 2π (the up to 32
twins a UR joint's ±2π limits give each IK solution) are one, continuity is judged with wrapped
differences. ``num_optimal`` counts optimal lists with twins distinct; ``num_optimal_physical`` counts
the distinct physical branch lists among them. ``random_greedy`` picks among the planner's states
(twins distinct); ``random_greedy_physical`` is the same policy on physical labels — the paper's model
of IK solutions, so its unweighted statistics over the leaves of the choice tree are the ones to set
against the paper's Table II ("Mean", "chance of optimal"). Its ``optimum`` is the minimum on physical
labels, where a switch between twins is free: it can be lower than ``optimum``.

**Torch-angle windows** (``process.work_angle_tolerance`` / ``travel_angle_tolerance`` > 0, docs/spec.md
"Torch-angle windows"): :func:`compare_spec` also plans the same cell with the windows removed (both
tolerances 0, every other key as in the spec) and puts the two side by side (:class:`WindowComparison`):
each column is the whole cell as ``seamplan plan`` plans it before its bridges (``planner.order``'s
sequence, :func:`~pipeline.app.planner.order_seams`), with ``plan.json``'s own definitions:
``reconfigurations`` and ``gaps`` summed over the seams, ``estimated_cycle_time`` home to home
(:func:`~pipeline.planning.cost.cycle_time_estimate` of the sequence), ``seam_length`` and
``unreachable_length`` (joint lengths), and ``welded_length``: what the tracks cover if every bridge
lands where it lifted off (no holes; the seam without its unreachable ranges widened to the reachable
waypoints next to them), so it equals ``plan.json``'s ``welded_length`` unless a bridge of the real
plan leaves a hole. Per column also the torch's deviation from the nominal angles on the reachable
waypoints of the chosen candidates (``Orientations.angles`` of their samples): ``max_deviation``
(``hypot(dw, dt)``), ``max_work_deviation``, ``max_travel_deviation`` [rad], ``deviating_waypoints``
(any deviation: plan.json's per-seam ``torch_angles``, summed) of ``reachable_waypoints``, and
``samples`` (orientation samples per waypoint). The nominal column's deviations are 0 by
construction, and the windowed column never has more reconfigurations (the nominal samples are part
of its graph).

JSON (:meth:`Comparison.to_dict`): ``{name, spec, robot, tool, max_step, seams: [{seam, length,
waypoints, candidates, states, optimum, num_optimal, num_optimal_physical, unreachable, methods: {ours,
nearest_ik, ladder,
random_greedy_sample: {reconfigurations, switches, gaps, estimated_time, track_time, bridge_time,
home_time, seam_tracked_length, tcp_tracking_length, tcp_length, efficiency_t, joint_tracking_length,
joint_length, joint_length_5, efficiency_j, tcp_bbox, robot_bbox, reconfiguration_s[, seed]}},
random_greedy: {optimum,
distribution, distribution_exact, mean, mean_exact, p_optimal, p_optimal_exact, leaves,
leaf_distribution, leaves_optimal, unweighted_mean, unweighted_p_optimal, unweighted_p_optimal_exact},
random_greedy_physical: {the same keys}}]}`` (the random-greedy entries are null when nothing is reachable);
a box is ``{min: [x,y,z], max: [x,y,z], size: [dx,dy,dz], volume}`` [m, m^3]; huge integers (leaf
counts) and exact fractions are strings. Only for a windowed spec, a top-level ``window``:
``{work_angle_tolerance, travel_angle_tolerance, angle_step, max_angle_rate, angle_weight, nominal,
windowed}`` (tolerances and step [rad], rate [rad/s], weight [1/rad]); ``nominal`` and ``windowed``
each ``{reconfigurations, gaps, seam_length, welded_length, unreachable_length, estimated_cycle_time,
reachable_waypoints, deviating_waypoints, max_deviation, max_work_deviation, max_travel_deviation,
samples}`` [m, s, rad]. A spec without windows has no ``window`` key (its output is as before).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

import numpy as np

from pipeline.app.planner import (
    Context,
    SeamPlan,
    cycle_time_model,
    estimated_cycle_time,
    is_windowed,
    load_context,
    nominal_cell,
    order_seams,
    plan_seam,
)
from pipeline.cell.load import load_spec
from pipeline.errors import PlanningError
from pipeline.geometry.arrays import merge_intervals, readonly
from pipeline.planning.baselines import RandomGreedyStats, random_greedy_stats
from pipeline.planning.cost import CandidatePath, CycleTimeModel, evaluate_path
from pipeline.planning.physical import physical_labels, physical_state_sets

METHODS = ("ours", "nearest_ik", "ladder", "random_greedy_sample")
"""Method keys, in table order."""

METHOD_TITLES = {
    "ours": "ours (min reconfigurations, then time)",
    "nearest_ik": "nearest-IK greedy (MoveIt-like)",
    "ladder": "min joint distance (Descartes-like)",
    "random_greedy_sample": "random-greedy, one sample",
}

DEFAULT_MAX_STEP = 0.02
"""Largest joint step [rad] between samples of a reconfiguration move."""

Progress = Callable[[str], None]


@dataclass(frozen=True)
class PathMetrics:
    """Table II metrics of one candidate sequence (see the module docstring for definitions).

    Attributes:
        method: method key (one of :data:`METHODS`).
        reconfigurations: switches + gaps.
        switches: state switches between consecutive waypoints.
        gaps: unreachable gaps crossed.
        estimated_time: home-to-home cycle-time estimate [s]: track_time + bridge_time + home_time.
        track_time: tracking part of the estimate (with the tracks' ramps) [s].
        bridge_time: reconfiguration part of the estimate [s].
        home_time: approach from home to the first configuration plus return from the last [s].
        seam_tracked_length: seam arc length covered by tracking steps [m].
        tcp_tracking_length: TCP path length while tracking [m] (equals the seam length when the TCP
            is on the joint; a ``process.standoff`` makes it differ on curved seams).
        tcp_length: total TCP path length (tracking + reconfiguration moves) [m].
        efficiency_t: tcp_tracking_length / tcp_length in (0, 1], None if the TCP does not move.
        joint_tracking_length: joint-space L2 length while tracking [rad].
        joint_length: total joint-space L2 length [rad].
        joint_length_5: total joint-space L2 length of the first five joints [rad].
        efficiency_j: joint_tracking_length / joint_length in (0, 1], None if nothing moves.
        tcp_bbox: (2, 3) min and max of the TCP samples, world frame [m].
        robot_bbox: (2, 3) min and max of all link origins and the TCP, world frame [m].
        reconfiguration_s: arc length [m] of each reconfiguration (mid-point of its step).
        seed: seed of a sampled path (random-greedy), else None.
    """

    method: str
    reconfigurations: int
    switches: int
    gaps: int
    estimated_time: float
    track_time: float
    bridge_time: float
    home_time: float
    seam_tracked_length: float
    tcp_tracking_length: float
    tcp_length: float
    efficiency_t: float | None
    joint_tracking_length: float
    joint_length: float
    joint_length_5: float
    efficiency_j: float | None
    tcp_bbox: np.ndarray
    robot_bbox: np.ndarray
    reconfiguration_s: tuple[float, ...]
    seed: int | None = None

    def __post_init__(self) -> None:
        for k in ("tcp_bbox", "robot_bbox"):
            a = readonly(getattr(self, k), float)
            if a.shape != (2, 3):
                raise ValueError(f"PathMetrics.{k} must be (2, 3), got {a.shape}")
            object.__setattr__(self, k, a)

    def to_dict(self) -> dict:
        """JSON-ready dict (keys as in the module docstring)."""
        d = {
            "reconfigurations": self.reconfigurations,
            "switches": self.switches,
            "gaps": self.gaps,
            "estimated_time": self.estimated_time,
            "track_time": self.track_time,
            "bridge_time": self.bridge_time,
            "home_time": self.home_time,
            "seam_tracked_length": self.seam_tracked_length,
            "tcp_tracking_length": self.tcp_tracking_length,
            "tcp_length": self.tcp_length,
            "efficiency_t": self.efficiency_t,
            "joint_tracking_length": self.joint_tracking_length,
            "joint_length": self.joint_length,
            "joint_length_5": self.joint_length_5,
            "efficiency_j": self.efficiency_j,
            "tcp_bbox": box_dict(self.tcp_bbox),
            "robot_bbox": box_dict(self.robot_bbox),
            "reconfiguration_s": list(self.reconfiguration_s),
        }
        if self.seed is not None:
            d["seed"] = self.seed
        return d


@dataclass(frozen=True)
class RandomGreedySummary:
    """Exact random-greedy statistics (paper Table II "Mean" and "Distribution of Reconf.").

    Attributes:
        optimum: minimum reconfigurations (solve_tntp).
        distribution: reconfigurations -> probability (exact Fractions, summing to 1).
        mean: expected reconfigurations (exact).
        p_optimal: probability of the optimum (exact).
        leaves: number of distinct greedy runs (leaves of the choice tree).
        leaf_distribution: reconfigurations -> number of leaves.
        leaves_optimal: leaves with the optimal count.
        unweighted_mean: mean over leaves, each counted once (the paper's "Mean").
        unweighted_p_optimal: leaves_optimal / leaves (the paper's "chance of optimal").
    """

    optimum: int
    distribution: dict[int, Fraction]
    mean: Fraction
    p_optimal: Fraction
    leaves: int
    leaf_distribution: dict[int, int]
    leaves_optimal: int
    unweighted_mean: Fraction
    unweighted_p_optimal: Fraction

    @classmethod
    def from_stats(cls, st: RandomGreedyStats) -> RandomGreedySummary:
        """Convert exact :class:`~pipeline.planning.baselines.RandomGreedyStats` (``exact=True``)."""
        return cls(
            optimum=int(st.optimum),
            distribution={int(k): Fraction(v) for k, v in sorted(st.distribution.items())},
            mean=Fraction(st.mean),
            p_optimal=Fraction(st.p_optimal),
            leaves=int(st.leaves),
            leaf_distribution={int(k): int(v) for k, v in sorted(st.leaf_distribution.items())},
            leaves_optimal=int(st.leaves_optimal),
            unweighted_mean=Fraction(st.unweighted_mean),
            unweighted_p_optimal=Fraction(st.unweighted_p_optimal),
        )

    def to_dict(self) -> dict:
        """JSON-ready dict: floats plus exact fractions and big integers as strings."""
        return {
            "optimum": self.optimum,
            "distribution": {str(k): float(v) for k, v in self.distribution.items()},
            "distribution_exact": {str(k): str(v) for k, v in self.distribution.items()},
            "mean": float(self.mean),
            "mean_exact": str(self.mean),
            "p_optimal": float(self.p_optimal),
            "p_optimal_exact": str(self.p_optimal),
            "leaves": str(self.leaves),
            "leaf_distribution": {str(k): str(v) for k, v in self.leaf_distribution.items()},
            "leaves_optimal": str(self.leaves_optimal),
            "unweighted_mean": float(self.unweighted_mean),
            "unweighted_p_optimal": float(self.unweighted_p_optimal),
            "unweighted_p_optimal_exact": str(self.unweighted_p_optimal),
        }


@dataclass(frozen=True)
class SeamComparison:
    """Table II of one seam.

    Attributes:
        seam: seam name.
        length: seam arc length [m].
        waypoints: waypoints N (after resampling).
        candidates: candidate configurations M.
        states: continuity states.
        optimum: minimum reconfigurations (solve_tntp).
        num_optimal: exact number of optimal run lists (2π twins counted as different lists).
        unreachable: (s0, s1) [m] of each unreachable waypoint range.
        methods: method key -> metrics, in :data:`METHODS` order (empty if nothing is reachable).
        random_greedy: exact random-greedy statistics (None if nothing is reachable).
        num_optimal_physical: distinct physical branch lists among the optimal run lists (2π twins
            merged, :mod:`pipeline.planning.physical`).
        random_greedy_physical: the same statistics on physical labels (the paper's Table II model);
            its ``optimum`` is the physical one, which may be lower (None if nothing is reachable).
    """

    seam: str
    length: float
    waypoints: int
    candidates: int
    states: int
    optimum: int
    num_optimal: int
    unreachable: tuple[tuple[float, float], ...]
    methods: dict[str, PathMetrics]
    random_greedy: RandomGreedySummary | None
    num_optimal_physical: int
    random_greedy_physical: RandomGreedySummary | None

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "seam": self.seam,
            "length": self.length,
            "waypoints": self.waypoints,
            "candidates": self.candidates,
            "states": self.states,
            "optimum": self.optimum,
            "num_optimal": str(self.num_optimal),
            "num_optimal_physical": str(self.num_optimal_physical),
            "unreachable": [list(r) for r in self.unreachable],
            "methods": {k: m.to_dict() for k, m in self.methods.items()},
            "random_greedy": None if self.random_greedy is None else self.random_greedy.to_dict(),
            "random_greedy_physical": (
                None if self.random_greedy_physical is None else self.random_greedy_physical.to_dict()
            ),
        }


@dataclass(frozen=True)
class WindowRow:
    """One column of the window comparison: the whole cell as ``seamplan plan`` plans it, before bridges.

    Attributes:
        reconfigurations: state switches + unreachable gaps, summed over the seams.
        gaps: unreachable gaps crossed, summed over the seams.
        seam_length: joint length of every seam [m].
        welded_length: joint length the tracks cover if no bridge leaves a hole [m].
        unreachable_length: joint length of the unreachable ranges [m].
        estimated_cycle_time: home-to-home estimate of the weld sequence [s] (``plan.json``'s
            ``estimated_cycle_time``).
        reachable_waypoints: waypoints with a chosen candidate, over every seam.
        deviating_waypoints: those whose chosen orientation is off the nominal work/travel angles.
        max_deviation: largest ``hypot(dw, dt)`` of a chosen candidate [rad] (0 with nothing reachable).
        max_work_deviation: largest ``|dw|`` [rad].
        max_travel_deviation: largest ``|dt|`` [rad].
        samples: torch orientation samples per waypoint (windows × tool spins).
    """

    reconfigurations: int
    gaps: int
    seam_length: float
    welded_length: float
    unreachable_length: float
    estimated_cycle_time: float
    reachable_waypoints: int
    deviating_waypoints: int
    max_deviation: float
    max_work_deviation: float
    max_travel_deviation: float
    samples: int

    def to_dict(self) -> dict:
        """JSON-ready dict (keys = attribute names; m, s, rad)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class WindowComparison:
    """Nominal-only vs windowed plans of one cell (module docstring, *Torch-angle windows*).

    Attributes:
        work_angle_tolerance: the spec's work-angle half-width [rad].
        travel_angle_tolerance: the spec's travel-angle half-width [rad].
        angle_step: window sampling step [rad].
        max_angle_rate: largest turn rate of the torch while welding [rad/s].
        angle_weight: weight of the angle penalty in the second cost [1/rad].
        nominal: the cell with both tolerances 0.
        windowed: the cell as the spec gives it.
    """

    work_angle_tolerance: float
    travel_angle_tolerance: float
    angle_step: float
    max_angle_rate: float
    angle_weight: float
    nominal: WindowRow
    windowed: WindowRow

    def to_dict(self) -> dict:
        """JSON-ready dict (schema in the module docstring)."""
        return {
            "work_angle_tolerance": self.work_angle_tolerance,
            "travel_angle_tolerance": self.travel_angle_tolerance,
            "angle_step": self.angle_step,
            "max_angle_rate": self.max_angle_rate,
            "angle_weight": self.angle_weight,
            "nominal": self.nominal.to_dict(),
            "windowed": self.windowed.to_dict(),
        }


@dataclass(frozen=True)
class Comparison:
    """Table II of every seam of a cell.

    Attributes:
        name: cell name.
        spec: spec file.
        robot: robot name.
        tool: tool name.
        max_step: joint sampling step of reconfiguration moves [rad].
        seams: one comparison per seam, in spec order.
        window: nominal-only vs windowed plans (None unless the spec has a torch-angle window).
    """

    name: str
    spec: str
    robot: str
    tool: str
    max_step: float
    seams: tuple[SeamComparison, ...]
    window: WindowComparison | None = None

    def to_dict(self) -> dict:
        """JSON-ready dict (schema in the module docstring)."""
        d = {
            "name": self.name,
            "spec": self.spec,
            "robot": self.robot,
            "tool": self.tool,
            "max_step": self.max_step,
            "seams": [s.to_dict() for s in self.seams],
        }
        if self.window is not None:
            d["window"] = self.window.to_dict()
        return d


def box_dict(box: np.ndarray) -> dict:
    """``{min, max, size, volume}`` of a (2, 3) box [m] (volume [m^3])."""
    b = np.asarray(box, dtype=float)
    size = b[1] - b[0]
    return {
        "min": b[0].tolist(),
        "max": b[1].tolist(),
        "size": size.tolist(),
        "volume": float(np.prod(size)),
    }


# ----------------------------------------------------------------------------------------------
# metrics


def straight_moves(q0: np.ndarray, q1: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Dense samples of straight joint-space moves q0[k] -> q1[k], both ends included.

    Args:
        q0: (K, D) start configurations [rad].
        q1: (K, D) end configurations [rad].
        max_step: largest joint step between samples [rad], > 0.

    Returns:
        Q (S, D) all samples [rad] concatenated move after move, and move (S,) the move of each sample.
    """
    q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    q1 = np.atleast_2d(np.asarray(q1, dtype=float))
    if q1.shape != q0.shape:
        raise PlanningError(
            f"pipeline.app.compare.straight_moves: q0 {q0.shape} and q1 {q1.shape} must have equal shapes"
        )
    if not max_step > 0:
        raise PlanningError(
            f"pipeline.app.compare.straight_moves: max_step must be > 0 [rad], got {max_step}"
        )
    if q0.shape[0] == 0:
        return np.zeros((0, q0.shape[1])), np.zeros(0, dtype=np.int64)
    n = np.maximum(np.ceil(np.abs(q1 - q0).max(axis=1) / max_step).astype(np.int64), 1) + 1  # (K,)
    move = np.repeat(np.arange(q0.shape[0]), n)
    starts = np.cumsum(n) - n
    u = (np.arange(move.size) - starts[move]) / (n[move] - 1)  # 0..1 within each move
    Q = q0[move] + u[:, None] * (q1[move] - q0[move])
    return Q, move


def _bbox(P: np.ndarray) -> np.ndarray:
    if P.shape[0] == 0:
        return np.full((2, 3), np.nan)
    return np.stack([P.min(axis=0), P.max(axis=0)])


def path_metrics(
    method: str,
    states,
    path: CandidatePath,
    robot,
    tool,
    *,
    max_step: float = DEFAULT_MAX_STEP,
    seed: int | None = None,
    model: CycleTimeModel | None = None,
    q_home=None,
) -> PathMetrics:
    """Measure one candidate sequence (definitions in the module docstring).

    Args:
        method: method key.
        states: the seam's :class:`~pipeline.planning.states.States` (candidates, states, arc length).
        path: the method's :class:`~pipeline.planning.cost.CandidatePath` on these candidates.
        robot: :class:`~pipeline.robot.model.Robot` (FK).
        tool: :class:`~pipeline.robot.description.Tool` (TCP).
        max_step: joint sampling step of reconfiguration moves [rad].
        seed: recorded for sampled paths.
        model: the cycle-time model; with ``q_home`` the moves from and to home are timed
            (:func:`home_moves_time`), else ``home_time`` is 0.
        q_home: (D,) home configuration [rad].

    Returns:
        The :class:`PathMetrics`.
    """
    home_time = 0.0 if model is None or q_home is None else home_moves_time(model, q_home, states, path)
    c, s = states.candidates, states.s
    ch = np.asarray(path.candidate)
    idx = np.flatnonzero(ch >= 0)  # reachable waypoints
    m = ch[idx]
    Qw = c.q[m]  # (R, 6) chosen configuration per reachable waypoint
    i0, i1 = idx[:-1], idx[1:]
    track = (i1 == i0 + 1) & (states.state[m[:-1]] == states.state[m[1:]])  # (R-1,)
    recon = ~track
    P = robot.fk_tcp_batch(Qw, tool)[:, :3, 3] if Qw.shape[0] else np.zeros((0, 3))
    dP = np.linalg.norm(np.diff(P, axis=0), axis=1)
    dQ = np.diff(Qw, axis=0)
    dq = np.linalg.norm(dQ, axis=1)
    dq5 = np.linalg.norm(dQ[:, :5], axis=1)
    Qr, move = straight_moves(Qw[:-1][recon], Qw[1:][recon], max_step)
    if Qr.shape[0]:
        Pr = robot.fk_tcp_batch(Qr, tool)[:, :3, 3]
        seg = np.linalg.norm(np.diff(Pr, axis=0), axis=1)
        recon_tcp = float(seg[move[1:] == move[:-1]].sum())
    else:
        Pr = np.zeros((0, 3))
        recon_tcp = 0.0
    tcp_track = float(dP[track].sum())
    tcp_total = tcp_track + recon_tcp
    j_track = float(dq[track].sum())
    j_total = float(dq.sum())
    Qall = np.concatenate([Qw, Qr]) if Qr.shape[0] else Qw
    origins = [P, Pr]
    for q in Qall:  # pinocchio FK of every link: one call per configuration (~40 us)
        origins.append(np.array([T[:3, 3] for T in robot.link_poses(q).values()]))
    recon_s = tuple(float(0.5 * (s[a] + s[b])) for a, b in path.reconfiguration_steps)
    return PathMetrics(
        method=method,
        reconfigurations=int(path.reconfigurations),
        switches=int(path.switches),
        gaps=int(path.gaps),
        estimated_time=float(path.time) + home_time,
        track_time=float(path.track_time),
        bridge_time=float(path.bridge_time),
        home_time=home_time,
        seam_tracked_length=float((s[i1] - s[i0])[track].sum()),
        tcp_tracking_length=tcp_track,
        tcp_length=tcp_total,
        efficiency_t=tcp_track / tcp_total if tcp_total > 0 else None,
        joint_tracking_length=j_track,
        joint_length=j_total,
        joint_length_5=float(dq5.sum()),
        efficiency_j=j_track / j_total if j_total > 0 else None,
        tcp_bbox=_bbox(np.concatenate([P, Pr])),
        robot_bbox=_bbox(np.concatenate(origins)),
        reconfiguration_s=recon_s,
        seed=seed,
    )


def home_moves_time(model: CycleTimeModel, q_home, states, path: CandidatePath) -> float:
    """Estimated approach from home to the path's first configuration plus return from its last [s].

    The terms :func:`~pipeline.planning.cost.best_by_cost` adds to its objective
    (:meth:`~pipeline.planning.cost.CycleTimeModel.home_time`); 0 for a path with nothing reachable.
    """
    ch = np.asarray(path.candidate)
    idx = np.flatnonzero(ch >= 0)
    if idx.size == 0:
        return 0.0
    ends = states.candidates.q[ch[idx[[0, -1]]]]
    return float(model.home_time(np.asarray(q_home, dtype=float), ends).sum())


def random_greedy_path(states, model: CycleTimeModel, seed: int) -> CandidatePath:
    """One seeded run of the random-greedy policy (paper §V-B) on a seam's candidates.

    Policy (as :func:`pipeline.planning.baselines.random_greedy_stats`): at the first waypoint of each
    reachable part pick a state uniformly at random among those present; keep it while it continues;
    when it is absent at the next waypoint pick uniformly at random among the states there.

    Args:
        states: the seam's :class:`~pipeline.planning.states.States`.
        model: cycle-time model (for the reported time).
        seed: seed of ``numpy.random.default_rng``.

    Returns:
        The :class:`~pipeline.planning.cost.CandidatePath` (via :func:`pipeline.planning.cost.evaluate_path`).
    """
    c = states.candidates
    rng = np.random.default_rng(seed)
    n = c.n_waypoints
    starts = np.searchsorted(c.waypoint, np.arange(n + 1))
    st = states.state
    cand = np.full(n, -1, dtype=np.int64)
    cur = None
    for i in range(n):  # one step per waypoint; jumps pick among that waypoint's states
        a, b = int(starts[i]), int(starts[i + 1])
        if a == b:
            cur = None
            continue
        hit = np.flatnonzero(st[a:b] == cur) if cur is not None else np.zeros(0, dtype=np.int64)
        k = a + int(hit[0]) if hit.size else a + int(rng.integers(b - a))
        cand[i] = k
        cur = int(st[k])
    return evaluate_path(c.waypoint, st, c.q, model, cand)


def compare_seam(
    ctx, seam_plan, *, seed: int | None = None, max_step: float = DEFAULT_MAX_STEP
) -> SeamComparison:
    """Table II of one planned seam.

    Args:
        ctx: :class:`~pipeline.app.planner.Context`.
        seam_plan: :class:`~pipeline.app.planner.SeamPlan` (``plan_seam`` result).
        seed: seed of the random-greedy sample; default the spec's ``planner.seed``.
        max_step: joint sampling step of reconfiguration moves [rad].

    Returns:
        The :class:`SeamComparison`.
    """
    sp = seam_plan
    st, c = sp.states, sp.states.candidates
    seed = ctx.cell.planner.seed if seed is None else int(seed)
    unreachable = tuple((float(st.s[a]), float(st.s[b])) for a, b in st.unreachable)
    common = {
        "seam": sp.seam.name,
        "length": float(sp.seam.weld_length),
        "waypoints": int(c.n_waypoints),
        "candidates": int(c.q.shape[0]),
        "states": int(st.n_states),
        "optimum": int(sp.solution.reconfigurations),
        "num_optimal": int(sp.solution.num_optimal),
        "unreachable": unreachable,
        "num_optimal_physical": int(sp.physical.num_optimal),
    }
    if not sp.solution.parts or not sp.baselines:  # (windows: nothing reachable at the nominal angles)
        return SeamComparison(**common, methods={}, random_greedy=None, random_greedy_physical=None)
    model = cycle_time_model(ctx, st)
    bst = st if sp.baseline_states is None else sp.baseline_states  # windows: the nominal angles
    paths = {
        "ours": sp.best,
        "nearest_ik": sp.baselines["nearest_ik"],
        "ladder": sp.baselines["ladder"],
        "random_greedy_sample": random_greedy_path(bst, model, seed),
    }
    methods = {
        k: path_metrics(
            k,
            st if k == "ours" else bst,
            p,
            ctx.robot,
            ctx.tool,
            max_step=max_step,
            seed=seed if k == "random_greedy_sample" else None,
            model=model,
            q_home=ctx.home,
        )
        for k, p in paths.items()
    }
    rg = RandomGreedySummary.from_stats(random_greedy_stats(bst.state_sets(), exact=True))
    if sp.baseline_states is None:
        phys_sets = list(sp.physical.state_sets)
    else:  # the nominal-angle states' own physical labels
        bc = bst.candidates
        label = physical_labels(bc, bst.state, int(bst.n_states), ctx.cell.planner.eps_cont)
        phys_sets = list(physical_state_sets(bc.waypoint, bst.state, label, int(bc.n_waypoints)))
    rg_phys = RandomGreedySummary.from_stats(random_greedy_stats(phys_sets, exact=True))
    return SeamComparison(**common, methods=methods, random_greedy=rg, random_greedy_physical=rg_phys)


# ----------------------------------------------------------------------------------------------
# torch-angle windows: nominal-only vs windowed


def _union_measure(seam, spans: list[tuple[float, float]]) -> float:
    """Joint length [m] of the union of the path-parameter intervals ``spans`` (pivots weld none)."""
    return sum(seam.weld_measure(a, b) for a, b in merge_intervals(spans))


def window_row(ctx: Context, seam_plans) -> WindowRow:
    """The :class:`WindowRow` of a cell's seam plans in weld order (``plan.json``'s definitions).

    Args:
        ctx: the cell's :class:`~pipeline.app.planner.Context`.
        seam_plans: its :class:`~pipeline.app.planner.SeamPlan` s in weld order.
    """
    seam_length = welded = unreachable = 0.0
    reach = deviating = 0
    dev = dw = dt = 0.0
    samples = 1
    for sp in seam_plans:
        seam, s = sp.seam, sp.states.s
        length = float(seam.length)
        ranges = [(i0, i1) for i0, i1 in sp.states.unreachable if s[i0] < length]  # not past a loop's end
        seam_length += float(seam.weld_length)
        unreachable += sum(seam.weld_measure(float(s[i0]), min(float(s[i1]), length)) for i0, i1 in ranges)
        widened = [  # the unreachable ranges and the intervals up to the reachable waypoints next to them
            (float(s[max(i0 - 1, 0)]), min(float(s[min(i1 + 1, len(s) - 1)]), length)) for i0, i1 in ranges
        ]
        welded += float(seam.weld_length) - _union_measure(seam, widened)
        reach += int(np.count_nonzero(sp.chosen >= 0))
        ta = sp.torch_angles(ctx.cell)  # plan.json's per-seam torch_angles
        samples = max(samples, ta["samples"])
        deviating += ta["deviated_waypoints"]
        dev = max(dev, ta["max_deviation"])
        dw = max(dw, ta["max_work_deviation"])
        dt = max(dt, ta["max_travel_deviation"])
    estimated = estimated_cycle_time(ctx, seam_plans)  # as plan.json: the sequence, home to home
    return WindowRow(
        reconfigurations=sum(int(sp.solution.reconfigurations) for sp in seam_plans),
        gaps=sum(int(sp.solution.gaps) for sp in seam_plans),
        seam_length=seam_length,
        welded_length=welded,
        unreachable_length=unreachable,
        estimated_cycle_time=float(estimated),
        reachable_waypoints=reach,
        deviating_waypoints=deviating,
        max_deviation=dev,
        max_work_deviation=dw,
        max_travel_deviation=dt,
        samples=samples,
    )


def compare_windows(
    ctx: Context, own_plans: list[SeamPlan] | None = None, *, progress: Progress | None = None
) -> WindowComparison:
    """Plan a windowed cell as ``seamplan plan`` does, and again without its windows; both columns.

    Args:
        ctx: the windowed cell's :class:`~pipeline.app.planner.Context`.
        own_plans: ``plan_seam(ctx, seam)`` of every seam in spec order, if already made (reused when
            the order is fixed: one seam, or ``planner.order: given``).
        progress: called with a short stage name.

    Raises:
        SeamplanError: a planning failure (one-line message).
    """
    say = progress or (lambda _m: None)
    cell = ctx.cell
    fixed = cell.planner.order == "given" or len(ctx.seams) == 1
    reuse = [[sp] for sp in own_plans] if fixed and own_plans is not None else None
    say("window: windowed weld order")
    windowed = order_seams(ctx, lambda m: say(f"window: {m}"), plans=reuse)
    nom = replace(ctx, cell=nominal_cell(cell), timings={})  # same robot, part, world, seams
    nominal = order_seams(nom, lambda m: say(f"window: nominal, {m}"))
    pr, pl = cell.process, cell.planner
    return WindowComparison(
        work_angle_tolerance=float(pr.work_angle_tolerance),
        travel_angle_tolerance=float(pr.travel_angle_tolerance),
        angle_step=float(pl.angle_step),
        max_angle_rate=float(pr.max_angle_rate),
        angle_weight=float(pl.angle_weight),
        nominal=window_row(nom, nominal.seam_plans),
        windowed=window_row(ctx, windowed.seam_plans),
    )


def compare_spec(
    spec: str | Path,
    *,
    seed: int | None = None,
    max_step: float = DEFAULT_MAX_STEP,
    progress: Progress | None = None,
) -> Comparison:
    """Load a spec, plan every seam (no bridges, no timing) and compare the methods on each.

    With a torch-angle window also the nominal-only vs windowed columns (:func:`compare_windows`).

    Args:
        spec: spec file [path].
        seed: seed of the random-greedy sample; default the spec's ``planner.seed``.
        max_step: joint sampling step of reconfiguration moves [rad].
        progress: called with a short stage name.

    Raises:
        SeamplanError: bad spec, robot or planning failure (one-line message).
    """
    say = progress or (lambda _m: None)
    say("spec")
    cell = load_spec(spec)
    ctx = load_context(cell, progress=say)
    seams, plans = [], []
    for seam in ctx.seams:
        say(f"plan seam {seam.name}")
        sp = plan_seam(ctx, seam)
        plans.append(sp)
        say(f"compare seam {seam.name}")
        seams.append(compare_seam(ctx, sp, seed=seed, max_step=max_step))
    window = compare_windows(ctx, plans, progress=say) if is_windowed(cell) else None
    return Comparison(
        name=cell.name,
        spec=str(cell.source),
        robot=ctx.robot.name,
        tool=ctx.tool.name,
        max_step=float(max_step),
        seams=tuple(seams),
        window=window,
    )


__all__ = [
    "DEFAULT_MAX_STEP",
    "METHODS",
    "METHOD_TITLES",
    "Comparison",
    "PathMetrics",
    "RandomGreedySummary",
    "SeamComparison",
    "WindowComparison",
    "WindowRow",
    "box_dict",
    "compare_seam",
    "compare_spec",
    "compare_windows",
    "home_moves_time",
    "path_metrics",
    "random_greedy_path",
    "straight_moves",
    "window_row",
]
