"""The whole pipeline for one cell: seams → candidates → states → optimal branch sequence → plan.

``load_context(cell)`` builds what every stage needs once (robot, tool, workpiece, collision world,
seams). ``plan_seam`` runs candidates → states → ``solve_tntp`` → second cost → baselines for one
seam; ``build_plan`` turns the chosen candidates of all seams into track and bridge segments
(approach from home, lift-off / OMPL transfer / landing at every reconfiguration and between seams,
return to home). :func:`pipeline.app.job.run_plan` chains them with timing and export.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pipeline.cell.model import Cell
from pipeline.cell.workpiece import Workpiece, build_workpiece
from pipeline.errors import PlanningError
from pipeline.geometry.transforms import inv_T, rot_z
from pipeline.motion.bridge import Bridge, approach, bridge, retreat
from pipeline.motion.paths import DEFAULT_RESOLUTION, first_invalid_segment
from pipeline.motion.plan import BridgeSegment, Plan, TrackSegment
from pipeline.planning.baselines import min_distance_ladder, nearest_ik_greedy, random_greedy_stats
from pipeline.planning.candidates import Candidates, compute_candidates, tool_spins
from pipeline.planning.cost import CandidatePath, CycleTimeModel, best_by_cost
from pipeline.planning.states import States, assign_states
from pipeline.planning.tntp import Solution, solve_tntp
from pipeline.robot.collision import CollisionWorld
from pipeline.robot.description import Tool, load_tool
from pipeline.robot.model import Robot, load_robot
from pipeline.seams.extract import Seam, extract_seams

LIFT_TIME = 1.0
"""Estimated time of one lift-off plus one landing [s], used by the cycle-time estimate."""

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Context:
    """Everything loaded once per cell."""

    cell: Cell
    robot: Robot
    tool: Tool
    workpiece: Workpiece
    world: CollisionWorld
    seams: tuple[Seam, ...]
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def home(self) -> np.ndarray:
        """Home configuration (6,) [rad]: the spec's ``planner.home`` or the robot file's."""
        h = self.cell.planner.home
        return np.asarray(self.robot.home if h is None else h, dtype=float)

    def are_free(self, Q: np.ndarray) -> np.ndarray:
        """Batched validity (M,) bool for configurations Q (M, 6): True where collision-free."""
        return ~self.world.check(Q)

    @property
    def T_base_world(self) -> np.ndarray:
        """Pose of the world (= ``base_link``) in the IK ``base`` frame (4, 4)."""
        return inv_T(self.robot.T_world_base)


def load_context(cell: Cell, progress: Progress | None = None) -> Context:
    """Load robot and tool, unite the workpiece, build the collision world and extract seams."""
    say = progress or (lambda _m: None)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    robot = load_robot(cell.robot)
    tool = load_tool(cell.tool)
    timings["robot"] = time.perf_counter() - t0
    say("workpiece")
    t0 = time.perf_counter()
    wp = build_workpiece(cell)
    seams = tuple(extract_seams(cell, wp))
    timings["seams"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    world = CollisionWorld(robot, tool, (*wp.shapes, *cell.obstacles), margin=cell.planner.margin)
    timings["collision_world"] = time.perf_counter() - t0
    return Context(cell, robot, tool, wp, world, seams, timings)


@dataclass(frozen=True)
class SeamPlan:
    """Planner result for one seam.

    Attributes:
        seam: the seam (its own sampling; ``states.s`` may hold inserted points too).
        states: waypoints, candidates and continuity states.
        solution: ``solve_tntp`` on the state sets (min reconfigurations, exact count, greedy sequence).
        best: the chosen candidate path (fewest reconfigurations, then least estimated cycle time);
            ``best.candidate`` (N,) is -1 where unreachable.
        baselines: baseline results for the comparison table (see :func:`compute_baselines`).
        timings: wall time per stage [s].
    """

    seam: Seam
    states: States
    solution: Solution
    best: CandidatePath
    baselines: dict
    timings: dict[str, float]

    @property
    def chosen(self) -> np.ndarray:
        """Chosen candidate index per waypoint (N,), -1 where unreachable."""
        return self.best.candidate

    def tcp_poses(self, i0: int, i1: int) -> np.ndarray:
        """TCP poses (K, 4, 4) of the chosen candidates at waypoints i0..i1, tool spin applied."""
        c = self.states.candidates
        Ts = self.states.Ts_world_tcp[i0 : i1 + 1].copy()
        spin = c.spin[self.chosen[i0 : i1 + 1]]
        if np.any(np.asarray(c.spins)[spin] != 0.0):
            Rz = np.stack([rot_z(phi) for phi in c.spins])  # the same rotations compute_candidates applied
            Ts[:, :3, :3] = Ts[:, :3, :3] @ Rz[spin]
        return Ts

    def runs(self) -> list[tuple[int, int]]:
        """Tracking runs (i0, i1) inclusive: consecutive waypoints on the same chosen state."""
        st = self.states.state
        out: list[tuple[int, int]] = []
        start = None
        for i, c in enumerate(self.chosen):
            if c < 0:
                if start is not None:
                    out.append((start, i - 1))
                start = None
                continue
            if start is None:
                start = i
            elif st[self.chosen[i - 1]] != st[c]:
                out.append((start, i - 1))
                start = i
        if start is not None:
            out.append((start, len(self.chosen) - 1))
        return out


def _candidates_fn(ctx: Context) -> Callable[[np.ndarray], Candidates]:
    spins = tool_spins(ctx.cell.planner.tool_spin)

    def compute(Ts: np.ndarray) -> Candidates:
        return compute_candidates(
            ctx.robot, ctx.tool, ctx.world, Ts, eps_sing=ctx.cell.planner.eps_sing, spins=spins
        )

    return compute


def cycle_time_model(ctx: Context, states: States) -> CycleTimeModel:
    """The cycle-time model of a seam's (refined) waypoints: travel speed, joint speeds, lift time."""
    return CycleTimeModel(
        track_dt=np.diff(states.s) / ctx.cell.process.travel_speed,
        vmax=ctx.robot.vel,
        bridge_overhead=LIFT_TIME,
    )


def plan_seam(ctx: Context, seam: Seam) -> SeamPlan:
    """Candidates → states (with resampling) → min reconfigurations → min estimated time → baselines."""
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    states = assign_states(
        seam.s,
        seam.T_world_tcp,
        _candidates_fn(ctx),
        seam.poses_at,
        eps_cont=ctx.cell.planner.eps_cont,
        seam_name=seam.name,
    )
    timings["candidates+states"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    solution = solve_tntp(states.state_sets())
    timings["tntp"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    c = states.candidates
    model = cycle_time_model(ctx, states)
    if not solution.parts:  # nothing reachable: reported (unreachable ranges), nothing to weld
        n = c.n_waypoints
        best = CandidatePath(np.full(n, -1), 0, 0, 0, 0.0, 0.0, 0.0, 0.0, ())
        return SeamPlan(seam, states, solution, best, {}, timings)
    best = best_by_cost(c.waypoint, states.state, c.q, model, q_home=ctx.home)
    timings["second_cost"] = time.perf_counter() - t0
    if best.reconfigurations != solution.reconfigurations:
        raise PlanningError(
            f"{seam.name}: internal inconsistency: second cost gives {best.reconfigurations} "
            f"reconfigurations, DP gives {solution.reconfigurations}"
        )
    t0 = time.perf_counter()
    baselines = compute_baselines(ctx, states, model)
    timings["baselines"] = time.perf_counter() - t0
    return SeamPlan(seam, states, solution, best, baselines, timings)


def compute_baselines(ctx: Context, states: States, model: CycleTimeModel) -> dict:
    """The paper's Table II baselines on this seam's candidates (same cycle-time model as ours).

    Returns:
        ``random_greedy`` (:class:`~pipeline.planning.baselines.RandomGreedyStats`), ``nearest_ik``
        and ``ladder`` (:class:`~pipeline.planning.cost.CandidatePath`).
    """
    c = states.candidates
    return {
        "random_greedy": random_greedy_stats(states.state_sets()),
        "nearest_ik": nearest_ik_greedy(c.waypoint, states.state, c.q, ctx.home, model),
        "ladder": min_distance_ladder(c.waypoint, states.state, c.q, model),
    }


# ----------------------------------------------------------------------------------------------
# plan: tracks and bridges


def _bridge_kwargs(ctx: Context, k: int) -> dict:
    p = ctx.cell.planner
    return {
        "T_tool0_tcp": ctx.tool.T_tool0_tcp,
        "ik": ctx.robot.dh,
        "is_valid": ctx.world.is_free,
        "are_valid": ctx.are_free,
        "lower": ctx.robot.lower,
        "upper": ctx.robot.upper,
        "seed": p.seed + k,
        "clearance": p.clearance,
        "time_budget": p.bridge_time,
    }


def _lift_vias(Q: np.ndarray, ctx: Context) -> np.ndarray:
    """Via points for a lift-off/landing: the straight joint move if it is collision-free, else all samples.

    A 30 mm lift on one branch is nearly straight in joint space; timing a single straight move avoids
    stopping at every 1 mm sample. The straight move is re-checked densely here.
    """
    ends = Q[[0, -1]]
    if first_invalid_segment(ends, ctx.are_free, DEFAULT_RESOLUTION) is None:
        return ends
    return Q


def _bridge_segments(b: Bridge, reason: str, frm, to, ctx: Context) -> list[BridgeSegment]:
    """BridgeSegments of a Bridge: lift-off, transfer (approach/return at the ends), landing."""
    out = []
    common = {"reason": reason, "seam_from": frm[0], "s_from": frm[1], "seam_to": to[0], "s_to": to[1]}
    if len(b.liftoff) >= 2:
        out.append(BridgeSegment("liftoff", _lift_vias(b.liftoff, ctx), **common))
    kind = "approach" if not len(b.liftoff) else "return" if not len(b.landing) else "transfer"
    if len(b.transfer) >= 2:
        out.append(BridgeSegment(kind, b.transfer, **common))
    if len(b.landing) >= 2:
        out.append(BridgeSegment("landing", _lift_vias(b.landing, ctx), **common))
    return out


def _robust(fn, *args, ctx: Context, k: int, where: str) -> tuple[Bridge, str]:
    """Run a bridge function; if lift-off/landing fail, retry with 1/2, 1/4 and no clearance.

    A lift that leaves the branch or the reachable space (typically at the edge of the workspace)
    is retried shorter. Returns the bridge and a note (empty, or which clearance was used and why)
    for the segment's reason text. Raises PlanningError naming ``where`` when every attempt fails.
    """
    kw = _bridge_kwargs(ctx, k)
    c0 = kw["clearance"]
    why = ""
    for c in (c0, c0 / 2, c0 / 4, 0.0):
        kw["clearance"] = c
        try:
            b = fn(*args, **kw)
        except PlanningError as err:  # no transfer path within the budget: say where
            raise PlanningError(f"{where}: {err}") from None
        if b.ok:
            note = "" if c == c0 else f" (lift clearance reduced to {c * 1000:.1f} mm: {why})"
            return b, note
        why = b.liftoff_reason or b.landing_reason or b.transfer_reason
    raise PlanningError(f"{where}: {why}")


def build_plan(ctx: Context, seam_plans: list[SeamPlan], progress: Progress | None = None) -> Plan:
    """Tracks of every seam in order, with bridges between them and to/from home.

    Returns:
        The plan: approach, tracks with lift-off / transfer / landing between them, return.
    """
    say = progress or (lambda _m: None)
    T_bw = ctx.T_base_world
    tracks: list[tuple[SeamPlan, int, int]] = [(sp, i0, i1) for sp in seam_plans for i0, i1 in sp.runs()]
    if not tracks:
        raise PlanningError(f"{ctx.cell.source}: no seam waypoint is reachable; nothing to plan")

    def end(sp: SeamPlan, i: int):
        return (
            sp.states.candidates.q[sp.chosen[i]],
            T_bw @ sp.tcp_poses(i, i)[0],
            (sp.seam.name, sp.states.s[i]),
        )

    segments: list = []
    q0, T0, at0 = end(tracks[0][0], tracks[0][1])
    say("bridges: approach")
    where = f"approach from home to {at0[0]} s={at0[1]:.4f} m"
    b, note = _robust(approach, ctx.home, q0, T0, ctx=ctx, k=0, where=where)
    segments += _bridge_segments(b, where + note, (None, math.nan), at0, ctx)
    for k, (sp, i0, i1) in enumerate(tracks):
        st = sp.states
        segments.append(
            TrackSegment(
                seam=sp.seam.name,
                i0=i0,
                i1=i1,
                s=st.s[i0 : i1 + 1],
                q=st.candidates.q[sp.chosen[i0 : i1 + 1]],
                T_world_tcp=sp.tcp_poses(i0, i1),
                state=int(st.state[sp.chosen[i0]]),
            )
        )
        q_a, T_a, at_a = end(sp, i1)
        if k + 1 < len(tracks):
            nsp, n0, _ = tracks[k + 1]
            q_b, T_b, at_b = end(nsp, n0)
            if nsp is sp:
                reason = f"reconfiguration at s={at_a[1]:.4f} m on {at_a[0]}"
                if i1 + 1 < n0:
                    reason = f"unreachable gap s={at_a[1]:.4f}..{at_b[1]:.4f} m on {at_a[0]}"
            else:
                reason = f"transfer from {at_a[0]} to {at_b[0]}"
            say(f"bridges: {k + 1}/{len(tracks) - 1}")
            b, note = _robust(bridge, q_a, T_a, q_b, T_b, ctx=ctx, k=k + 1, where=reason)
            segments += _bridge_segments(b, reason + note, at_a, at_b, ctx)
    where = f"return to home from {at_a[0]} s={at_a[1]:.4f} m"
    b, note = _robust(retreat, q_a, T_a, ctx.home, ctx=ctx, k=len(tracks), where=where)
    segments += _bridge_segments(b, where + note, at_a, (None, math.nan), ctx)
    return Plan(tuple(segments), ctx.robot.joint_names, robot=ctx.robot.name)


__all__ = [
    "cycle_time_model",
    "Context",
    "SeamPlan",
    "build_plan",
    "compute_baselines",
    "load_context",
    "plan_seam",
]
