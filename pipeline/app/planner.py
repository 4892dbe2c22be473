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
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from pipeline.cell.model import Cell
from pipeline.cell.workpiece import Workpiece, build_workpiece, solid_meshes
from pipeline.errors import PlanningError, SpecError
from pipeline.geometry.arrays import inner_hits
from pipeline.geometry.spline import Slerp
from pipeline.geometry.transforms import inv_T, rotation_angle
from pipeline.motion.bridge import Bridge, approach, bridge, retreat
from pipeline.motion.lift import check_lift, landing_path, liftoff_path
from pipeline.motion.paths import DEFAULT_MAX_STEP, DEFAULT_RESOLUTION, first_invalid_segment
from pipeline.motion.plan import BridgeSegment, Plan, TrackSegment
from pipeline.planning.baselines import min_distance_ladder, nearest_ik_greedy, random_greedy_stats
from pipeline.planning.candidates import Candidates, compute_candidates, tool_spins
from pipeline.planning.cost import (
    CandidatePath,
    CycleTimeModel,
    best_by_cost,
    cycle_time_estimate,
    evaluate_path,
    lift_displacement,
)
from pipeline.planning.order import OrderProblem, best_variants, solve_order, tour_cost
from pipeline.planning.orientations import (
    Orientations,
    relative_turns,
    rotations_from_nominal,
    sample_orientations,
)
from pipeline.planning.physical import PhysicalBranches, physical_branches
from pipeline.planning.states import States, assign_states, renumber_states
from pipeline.planning.tntp import Solution, solve_tntp
from pipeline.planning.window import best_windowed, relabel
from pipeline.robot.collision import CollisionWorld
from pipeline.robot.description import Tool, load_tool
from pipeline.robot.model import Robot, load_robot
from pipeline.seams.extract import Seam, extract_seams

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
    bodies: CollisionWorld | None = None  # the part's bodies, one mesh each: names collision reasons

    @property
    def home(self) -> np.ndarray:
        """Home configuration (6,) [rad]: the spec's ``planner.home`` or the robot file's."""
        h = self.cell.planner.home
        return np.asarray(self.robot.home if h is None else h, dtype=float)

    def are_free(self, Q: np.ndarray) -> np.ndarray:
        """Batched validity (M,) bool for configurations Q (M, 6): True where collision-free."""
        return ~self.world.check(Q)

    def are_free_air(self, Q: np.ndarray) -> np.ndarray:
        """Batched validity in the air (M,) bool (the tool's tip included): transfers, lift ends."""
        return ~self.world.check(Q, air=True)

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
    bodies = None
    if wp.shapes and cell.solids:  # to report which body a torch or link hits (not for validity)
        bodies = CollisionWorld(robot, tool, solid_meshes(cell), margin=cell.planner.margin, broadphase=False)
    timings["collision_world"] = time.perf_counter() - t0
    # The home is input: check it here (bad input, exit 2) rather than deep in the bridge planner.
    if cell.planner.home is not None:
        where, home = f"{cell.source}: planner.home", np.asarray(cell.planner.home, dtype=float)
        fix = "valid"
    else:
        where, home = f"{robot.path}: home (the home of {cell.source})", np.asarray(robot.home, dtype=float)
        fix = "set planner.home in the spec; valid"
    shown = "[" + ", ".join(f"{math.degrees(x):.4g}" for x in home) + "] deg"
    for j in range(6):
        if not robot.lower[j] <= home[j] <= robot.upper[j]:
            raise SpecError(
                f"{where}: joint {j + 1} is {math.degrees(home[j]):.4g} deg, outside the joint limits of "
                f"{robot.name} ({fix}: within the joint limits [{math.degrees(robot.lower[j]):.4g}, "
                f"{math.degrees(robot.upper[j]):.4g}] deg of joint {j + 1}, collision-free)"
            )
    if not world.is_free(home, air=True):  # the tool's tip included: the arm starts in the air
        pairs = ", ".join(f"{a}-{b}" for a, b in world.colliding_pairs(home, air=True)[:3])
        raise SpecError(
            f"{where}: {shown} is in collision ({pairs or 'robot, tool, part or obstacles'}"
            f", margin {cell.planner.margin * 1e3:g} mm) ({fix}: collision-free, within the joint limits)"
        )
    listed_order(cell, seams)  # planner.order names every seam (piece) once: bad input, before planning
    return Context(cell, robot, tool, wp, world, seams, timings, bodies)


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
        physical: the states with their 2π twins merged and ``num_optimal_physical``, the number of
            distinct physical branch lists among the optimal ones (:mod:`pipeline.planning.physical`);
            set by :func:`plan_seam` unless ``fast``.
        baseline_states: the states the baselines were computed on (their candidate indices refer
            to it): with torch-angle windows the nominal-angle subset (:func:`nominal_states`), else
            None (= ``states``).
    """

    seam: Seam
    states: States
    solution: Solution
    best: CandidatePath
    baselines: dict
    timings: dict[str, float]
    physical: PhysicalBranches | None = None
    baseline_states: States | None = None

    @property
    def chosen(self) -> np.ndarray:
        """Chosen candidate index per waypoint (N,), -1 where unreachable."""
        return self.best.candidate

    def tcp_poses(self, i0: int, i1: int) -> np.ndarray:
        """TCP poses (K, 4, 4) of the chosen candidates at waypoints i0..i1, tool spin applied."""
        c = self.states.candidates
        Ts = self.states.Ts_world_tcp[i0 : i1 + 1].copy()
        idx = self.chosen[i0 : i1 + 1]
        if c.orientations is not None or np.any(np.asarray(c.spins)[c.spin[idx]] != 0.0):
            Ts[:, :3, :3] = Ts[:, :3, :3] @ c.rotations(idx)  # the rotations compute_candidates applied
        return Ts

    def sampled_angles(self, cell: Cell, idx: np.ndarray | None = None) -> np.ndarray:
        """(K, 3) work angle, travel angle and spin [rad] of the orientation samples of candidates idx.

        All M candidates if ``idx`` is None.
        """
        c = self.states.candidates
        k = c.spin if idx is None else c.spin[np.asarray(idx, dtype=np.int64)]
        dev = (
            c.orientations.angles[k]
            if c.orientations is not None
            else np.stack([np.zeros(k.size), np.zeros(k.size), np.asarray(c.spins)[k]], axis=1)
        )
        return dev + np.array([cell.process.work_angle, cell.process.travel_angle, 0.0])

    def torch_angles(self, cell: Cell) -> dict:
        """Per seam plan.json ``torch_angles``: the windows and how far the chosen torch deviates [rad].

        ``deviated_waypoints``: reachable waypoints whose chosen orientation is not at the nominal
        work and travel angles; ``max_deviation``: the largest ``hypot(dw, dt)``; ``max_work_deviation``
        and ``max_travel_deviation``: the largest |dw|, |dt|; ``max_sample_turn_rate``: the fastest
        change of the chosen orientation sample between consecutive welded waypoints [rad/s]
        (≤ ``process.max_angle_rate``; the tracks smooth it, see :func:`_smoothed`).
        """
        pr = cell.process
        ch = self.chosen
        ok = ch >= 0
        ang = self.sampled_angles(cell, ch[ok]) - np.array([pr.work_angle, pr.travel_angle, 0.0])
        dev = np.hypot(ang[:, 0], ang[:, 1])
        c = self.states.candidates
        rate = 0.0
        if c.orientations is not None and ok.sum() > 1:
            i = np.flatnonzero(ok[:-1] & ok[1:])
            turn = c.orientations.turn(c.spin[ch[i]], c.spin[ch[i + 1]])
            dt = np.diff(self.states.s)[i] / pr.travel_speed
            moving = turn > 0
            rate = float(np.max(turn[moving] / dt[moving])) if moving.any() else 0.0
        return {
            "work_window": [pr.work_angle - pr.work_angle_tolerance, pr.work_angle + pr.work_angle_tolerance],
            "travel_window": [
                pr.travel_angle - pr.travel_angle_tolerance,
                pr.travel_angle + pr.travel_angle_tolerance,
            ],
            "samples": 1 if c.orientations is None else len(c.orientations),
            "deviated_waypoints": int(np.count_nonzero(dev > 0)),
            "max_deviation": float(dev.max(initial=0.0)),
            "max_work_deviation": float(np.abs(ang[:, 0]).max(initial=0.0)),
            "max_travel_deviation": float(np.abs(ang[:, 1]).max(initial=0.0)),
            "max_sample_turn_rate": rate,
        }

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
    orientations = orientation_samples(ctx.cell)

    def compute(Ts: np.ndarray) -> Candidates:
        return compute_candidates(
            ctx.robot,
            ctx.tool,
            ctx.world,
            Ts,
            eps_sing=ctx.cell.planner.eps_sing,
            spins=spins,
            bodies=ctx.bodies,
            orientations=orientations,
        )

    return compute


def cycle_time_model(
    ctx: Context, states: States, *, strict_lifts: bool = False, twins: bool = False
) -> CycleTimeModel:
    """The cycle-time model of a seam's (refined) waypoints, with the limits the timing stage uses.

    Travel speed and the process's path acceleration/jerk (track ramps), the robot's joint speed,
    acceleration and jerk limits (rest-to-rest joint moves), lift-offs and landings of
    ``planner.clearance`` along -z_tcp (Jacobian estimate, with the retries at 1/2 and 1/4 of it where
    the lift would leave the branch, the reachable space or the limits), the controller period of the
    output rate (rounding), welded switch steps and ``process.air_speed_scale`` (the fraction of the
    joint limits every move off the seam uses): see :class:`~pipeline.planning.cost.CycleTimeModel`.

    ``strict_lifts`` (for a tool with a ``tip``): a lift that no retry can make (only the planner's
    last resort, no lift at all, would pass) is timed as infinite instead of zero — a transfer cannot
    start with the tip on the joint — and so is one whose lifted configuration collides in the air or
    whose midpoint collides (:func:`_checked_lift`), so the second cost picks a switch point where the
    torch lifts.

    ``twins``: lifts of 2π twins share their Jacobian estimate and collision checks (the window's many
    candidates; ``lift_displacement(twins=True)``).
    """
    pr, robot = ctx.cell.process, ctx.robot
    rate = ctx.cell.output.rate or robot.controller_rate
    lift = partial(
        lift_displacement,
        robot,
        ctx.tool,
        clearance=ctx.cell.planner.clearance,
        lower=robot.lower,
        upper=robot.upper,
        max_step=DEFAULT_MAX_STEP,
        zero_ok=not (strict_lifts and ctx.tool.tip),
        twins=twins,
    )
    return CycleTimeModel(
        track_dt=np.diff(states.s) / pr.travel_speed,
        vmax=robot.vel,
        amax=robot.acc,
        jmax=robot.jerk,
        lift=_checked_lift(ctx, lift, twins) if strict_lifts and ctx.tool.tip else lift,
        travel_speed=pr.travel_speed,
        path_acc=pr.path_acc,
        path_jerk=pr.path_jerk,
        period=1.0 / rate,
        switch_tracked=True,
        air_speed_scale=pr.air_speed_scale,
    )


LiftFn = Callable[[np.ndarray], np.ndarray]


def _lifts_free_the_tip(ctx: Context, seam: Seam) -> bool:
    """Whether the second cost needs lifts that free the tool's tip (``strict_lifts``).

    True for a tool with a ``tip`` on a seam of a part; a waypoint path has no part (its tip is in the air).
    """
    return bool(ctx.tool.tip) and seam.kind != "waypoints"


def _top_or_mid_hits(ctx: Context, top: np.ndarray, mid: np.ndarray) -> np.ndarray:
    """(K,) True where the lifted configuration collides in the air or the lift's midpoint collides."""
    hit = ctx.world.check(top, air=True)
    free = np.flatnonzero(~hit)
    if free.size:  # the midpoint only where the top is free
        hit[free] = ctx.world.check(mid[free])
    return hit


def _checked_lift(ctx: Context, lift: LiftFn, twins: bool = False) -> LiftFn:
    """``lift`` (Q (K, 6) -> dq (K, 6), NaN rows: no lift), NaN also where the lift visibly collides.

    The lifted configuration Q + dq (where the transfer starts, or a landing begins) must be free in
    the air (the tool's tip included) and the lift's midpoint free with the welding model; two
    collision checks per candidate that can switch, so the second cost does not pick a switch point
    whose bridge is bound to fail (e.g. the elbow against a wall above the seam). ``twins``: rows equal
    modulo 2π are checked once (collisions are 2π-periodic).
    """

    def checked(Q: np.ndarray) -> np.ndarray:
        dq = np.array(lift(Q), dtype=float)
        rows = np.flatnonzero(~np.isnan(dq).any(axis=1) & np.any(dq != 0.0, axis=1))
        if rows.size:
            top, mid = Q[rows] + dq[rows], Q[rows] + 0.5 * dq[rows]
            if twins:
                wt = np.rint((top - (2 * np.pi) * np.rint(top * (0.5 / np.pi))) * 1e9)
                _u, first, inv = np.unique(
                    np.hstack([wt, np.rint(dq[rows] * 1e9)]), axis=0, return_index=True, return_inverse=True
                )
                inv = inv.ravel()
                hit = _top_or_mid_hits(ctx, top[first], mid[first])[inv]
            else:
                hit = _top_or_mid_hits(ctx, top, mid)
            dq[rows[hit]] = np.nan
        return dq

    return checked


def _with_overlap(ctx: Context, seam: Seam) -> tuple[np.ndarray, np.ndarray]:
    """The seam's waypoints (s (N,) [m], TCP poses (N, 4, 4)); a loop's extended by ``process.overlap``.

    A loop continues past s = length by the overlap, uniformly at no more than the seam's own spacing,
    as real waypoints (poses wrap around: s mod length) that the states, the DP and the plan treat like
    any other; open seams ignore the overlap. Raises SpecError if the overlap is not shorter than the loop.
    """
    overlap = ctx.cell.process.overlap
    if not seam.closed or overlap <= 0.0 or len(seam.s) < 2:
        return seam.s, seam.T_world_tcp
    length = seam.length
    if overlap >= length:
        raise SpecError(
            f"{ctx.cell.source}: process.overlap: {overlap * 1000:.4g} mm is not shorter than the closed "
            f"seam '{seam.name}' ({length * 1000:.1f} mm) (valid: 0 <= overlap < seam length)"
        )
    h = float(np.max(np.diff(seam.s)))
    n = max(1, math.ceil(overlap / h - 1e-9))
    s_ext = length + np.linspace(0.0, overlap, n + 1)[1:]
    return np.concatenate([seam.s, s_ext]), np.concatenate([seam.T_world_tcp, seam.poses_at(s_ext)])


def plan_seam(ctx: Context, seam: Seam, *, fast: bool = False) -> SeamPlan:
    """Candidates → states (with resampling) → min reconfigurations → min estimated time → baselines.

    ``fast`` leaves out what only the reports need, the physical count (``physical`` is None) and the
    baselines (empty): what ``seamplan place`` scores every placement with. With several torch
    orientation samples (angle windows, tool spin) the window's graph chooses the path over all of
    them (:func:`_windowed`) and the states are relabelled to it before ``solve_tntp``.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    s_plan, T_plan = _with_overlap(ctx, seam)
    states = assign_states(
        s_plan,
        T_plan,
        _candidates_fn(ctx),
        seam.poses_at,
        eps_cont=ctx.cell.planner.eps_cont,
        seam_name=seam.name,
    )
    timings["candidates+states"] = time.perf_counter() - t0
    windowed, sampled = None, states
    if states.candidates.orientations is not None and states.candidates.q.shape[0]:
        t0 = time.perf_counter()
        states, windowed = _windowed(ctx, seam, states)  # each chosen track one state (relabelled)
        timings["window"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    solution = solve_tntp(states.state_sets())
    timings["tntp"] = time.perf_counter() - t0
    physical = None
    if not fast:
        t0 = time.perf_counter()
        physical = physical_branches(states, solution, ctx.cell.planner.eps_cont)
        timings["physical"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    c = states.candidates
    model = cycle_time_model(ctx, states)
    if not solution.parts:  # nothing reachable: reported (unreachable ranges), nothing to weld
        n = c.n_waypoints
        best = CandidatePath(np.full(n, -1), 0, 0, 0, 0.0, 0.0, 0.0, 0.0, ())
        return SeamPlan(seam, states, solution, best, {}, timings, physical)
    best = windowed
    if best is not None:
        if best.reconfigurations != solution.reconfigurations:
            raise PlanningError(
                f"{seam.name}: internal inconsistency: the window's graph gives {best.reconfigurations} "
                f"reconfigurations, the DP on its states {solution.reconfigurations}"
            )
    elif _lifts_free_the_tip(ctx, seam):  # the tip on a joint must be lifted free: switch where
        # the lift reaches a nonzero clearance (a waypoint path has no part: its tip is in the air)
        strict = cycle_time_model(ctx, states, strict_lifts=True)
        try:
            best = best_by_cost(c.waypoint, states.state, c.q, strict, q_home=ctx.home)
        except PlanningError:  # every minimal sequence needs a lift no retry makes (all infinite)
            best = None
        if best is not None and not math.isfinite(best.time):
            best = None
        if best is None and fast:  # a placement score: bridges are not planned, so say it here
            raise PlanningError(
                f"{seam.name}: every sequence with the fewest reconfigurations lifts off or lands where "
                "the torch cannot be lifted free of the joint (the lift leaves the IK branch, the reach "
                "or the limits, or collides)"
            )
        # no switch point lifts (estimated): the plain choice; its bridge retries, or reports why not
    if best is None:
        best = best_by_cost(c.waypoint, states.state, c.q, model, q_home=ctx.home)
    timings["second_cost"] = time.perf_counter() - t0
    if best.reconfigurations != solution.reconfigurations:
        raise PlanningError(
            f"{seam.name}: internal inconsistency: second cost gives {best.reconfigurations} "
            f"reconfigurations, DP gives {solution.reconfigurations}"
        )
    if fast:
        return SeamPlan(seam, states, solution, best, {}, timings, None)
    t0 = time.perf_counter()
    nominal = nominal_states(sampled)  # a window's baselines: at the nominal angles (if they reach)
    baselines = compute_baselines(ctx, nominal, model) if nominal.candidates.q.shape[0] else {}
    timings["baselines"] = time.perf_counter() - t0
    return SeamPlan(
        seam, states, solution, best, baselines, timings, physical, None if nominal is sampled else nominal
    )


def orientation_samples(cell: Cell) -> Orientations | None:
    """The torch orientations the planner samples (angle windows x tool spins), None for one only."""
    pr, pl = cell.process, cell.planner
    ori = sample_orientations(
        tool_spins(pl.tool_spin),
        work_angle=pr.work_angle,
        travel_angle=pr.travel_angle,
        work_tolerance=pr.work_angle_tolerance,
        travel_tolerance=pr.travel_angle_tolerance,
        step=pl.angle_step,
    )
    return ori if len(ori) > 1 else None


def nominal_states(states: States) -> States:
    """The states restricted to the candidates at the nominal orientation (angles, spin nearest 0).

    The nominal work and travel angles and the tool-spin sample nearest 0.

    What the paper's baselines are run on: windows and spins multiply the candidates by their samples
    (the Descartes-like ladder compares every pair of consecutive waypoints' candidates: 79 s on the
    tee with ``tool_spin: [-60, 60, 5]``), and the baselines compare branch choices, not torch angles.
    ``counts`` stay those of the whole set; the states are numbered again (0.., by first appearance).
    States of one orientation are returned as they are.
    """
    c = states.candidates
    if c.orientations is None:
        return states
    a = c.orientations.angles
    spin0 = a[np.argmin(np.abs(a[:, 2])), 2]
    keep = ((c.orientations.deviation == 0.0) & (a[:, 2] == spin0))[c.spin]
    sub = c.take(keep)
    state, n_states = renumber_states(states.state[keep])
    return replace(states, candidates=sub, state=state, n_states=n_states, links=None)


CROSS_CHECKS = 8
"""Rounds of :func:`_windowed`'s lazy check of the chosen turns (each round bans the ones that fail)."""


def _unweldable_turns(ctx: Context, seam: Seam, states: States, path) -> np.ndarray:
    """(K, 2) the path's cross links (a, b) on which the torch cannot turn while welding.

    Checked as the tracks will weld them (:func:`_turn_points`): the inner points of the step, the
    seam pose with the turn slerped, on the branch, within the limits and free of collisions.
    """
    c = states.candidates
    ch = path.candidate
    k = np.flatnonzero(path.linked & (c.spin[np.maximum(ch[:-1], 0)] != c.spin[np.maximum(ch[1:], 0)]))
    out = []
    for i in k.tolist():
        a, b = int(ch[i]), int(ch[i + 1])
        rel = c.rotations([a, b])
        if _turn_points(ctx, seam, states.s[i : i + 2], c.q[[a, b]], rel, int(c.branch[a])) is None:
            out.append((a, b))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def _windowed(ctx: Context, seam: Seam, states: States) -> tuple[States, CandidatePath]:
    """The window's optimum (:func:`~pipeline.planning.window.best_windowed`), states relabelled to fit.

    Each of its tracks becomes one state: the DP on them then finds its count, the plan builds on them.

    As the plain second cost: with a tool tip on a part, the lifts must free the tip
    (``strict_lifts``); if no optimal path can be timed so, the plain model decides.
    """
    c, pl = states.candidates, ctx.cell.planner
    ori = c.orientations
    kw = {
        "orientations": ori,
        "max_rate": ctx.cell.process.max_angle_rate,
        "angle_weight": pl.angle_weight,
        "q_home": ctx.home,
        "links": states.links,
    }
    model = cycle_time_model(ctx, states, twins=True)
    path = None
    if _lifts_free_the_tip(ctx, seam):
        strict = cycle_time_model(ctx, states, strict_lifts=True, twins=True)
        path = best_windowed(c, pl.eps_cont, strict, **kw)
        if not math.isfinite(path.cost):
            path = None
        else:
            model = strict
    if path is None:
        path = best_windowed(c, pl.eps_cont, model, **kw)
    for _ in range(CROSS_CHECKS):  # lazily: the chosen turns must be weldable, else banned and again
        bad = _unweldable_turns(ctx, seam, states, path)
        if bad.size == 0:
            break
        kw["banned"] = bad if kw.get("banned") is None else np.concatenate([kw["banned"], bad])
        path = best_windowed(c, pl.eps_cont, model, **kw)
    state, n_states = relabel(states.state, path.candidate, path.linked)
    states = replace(states, state=state, n_states=n_states)
    return states, evaluate_path(c.waypoint, state, c.q, model, path.candidate)


def estimated_cycle_time(ctx: Context, seam_plans: list[SeamPlan]) -> float:
    """The second cost's home-to-home estimate [s] of seam plans welded in this order.

    ``plan.json``'s ``estimated_cycle_time`` (and ``seamplan compare``'s); 0 with nothing to weld.
    """
    welds = [sp for sp in seam_plans if np.any(sp.chosen >= 0)]
    if not welds:
        return 0.0
    ends = [sp.states.candidates.q[sp.chosen[sp.chosen >= 0][[0, -1]]] for sp in welds]
    return cycle_time_estimate(
        cycle_time_model(ctx, welds[0].states),
        ctx.home,
        [(sp.best.time, e[0], e[1]) for sp, e in zip(welds, ends, strict=True)],
    )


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
# weld order: which seam first, which way, from where (planner.order)

LOOP_STARTS = (0.0, 0.25, 0.5, 0.75)
"""Start points tried on a loop, as fractions of its length from its rule start along its rule direction."""


def listed_order(cell: Cell, seams: tuple[Seam, ...] | list[Seam]) -> list[int] | None:
    """Seam indices in the order ``planner.order`` lists them, or None (``optimize`` / ``given``).

    A listed spec seam stands for all its pieces (``name#1``, ``name#2``, ... in their order); a piece
    by itself is named ``name#k``. Raises SpecError (one line: the spec, ``planner.order``, the
    unknown, repeated or missing names and the valid ones) unless every seam is named exactly once.
    """
    order = cell.planner.order
    if isinstance(order, str):
        return None
    names = [sm.name for sm in seams]
    valid = ", ".join(names)
    where = f"{cell.source}: planner.order"
    out: list[int] = []
    for name in order:
        hit = [
            i for i, sm in enumerate(seams) if sm.name == name or (sm.spec_name == name and "#" in sm.name)
        ]
        if not hit:
            raise SpecError(f"{where}: unknown seam '{name}' (valid: every seam once, of {valid})")
        again = [names[i] for i in hit if i in out]
        if again:
            raise SpecError(
                f"{where}: '{name}' names {', '.join(again)} again (valid: every seam once, of {valid})"
            )
        out += hit
    missing = [names[i] for i in range(len(seams)) if i not in out]
    if missing:
        raise SpecError(f"{where}: seam(s) {', '.join(missing)} missing (valid: every seam once, of {valid})")
    return out


def seam_variants(ctx: Context, seam: Seam) -> list[tuple[bool, float]]:
    """``(reverse, start fraction)`` of every way ``optimize`` may weld ``seam``; the first is its own.

    An open seam: forward and reversed. A loop: both directions from each of :data:`LOOP_STARTS`. A seam
    whose spec gives ``start`` or ``direction`` (the user's choice) and a waypoint path: only its own.
    """
    spec = next((s for s in ctx.cell.seams if s.name == seam.spec_name), None)
    if seam.kind == "waypoints" or spec is None or spec.start is not None or spec.direction is not None:
        return [(False, 0.0)]
    if seam.closed:
        return [(r, f) for r in (False, True) for f in LOOP_STARTS]
    return [(False, 0.0), (True, 0.0)]


@dataclass(frozen=True)
class Weld:
    """One seam of the weld sequence.

    Attributes:
        plan: its plan (``plan.seam`` reoriented as welded).
        reverse: welded against the seam's own orientation (the rules of docs/spec.md or its spec's
            ``start``/``direction``).
        start: where the weld begins [m], as arc length from the seam's own start along its own
            direction (open seams: 0, or the length when reversed).
        key: (seam index in ``Context.seams``, variant index in :func:`seam_variants`).
    """

    plan: SeamPlan
    reverse: bool
    start: float
    key: tuple[int, int] = (-1, -1)


@dataclass(frozen=True)
class WeldOrder:
    """The chosen weld sequence (:func:`order_seams`).

    Attributes:
        mode: ``planner.order`` (``optimize``, ``given`` or the tuple of names).
        welds: every seam once, in weld order (seams with nothing reachable after the others, except
            in a listed or given order, where they keep their place).
        estimate: estimated cycle time of the sequence, home to home [s]
            (:func:`~pipeline.planning.cost.cycle_time_estimate` of the chosen plans).
        air: its time in the air: from home, between seams and back home [s].
        estimate_given: the same estimate for the spec's order and orientations [s].
        air_given: its air time [s].
        method: ``given``, ``fixed`` (a listed order), ``exact`` or ``local`` (:func:`solve_order`).
        plans: number of seam plans made (every variant tried is a full plan).
        given_welds: the spec's order and orientations (what ``given`` welds).
        fallback: why the chosen sequence was given up for ``given_welds`` (:meth:`as_given`), or None.
        table: every variant's plan, per seam (``table[i][k]``, ``Weld.key``).
        banned: moves timed as impossible (:func:`plan_in_order`).
        lifts: (landing, lift-off) clearance masks per variant key (:func:`_end_lifts`).
        feasible: the sequence avoids every banned move.
        windowed: with torch-angle windows, the variants planned again with them, per variant key
            (``table`` holds the nominal-angle plans the sequence is chosen on; :func:`_windowed_weld`).
    """

    mode: str | tuple[str, ...]
    welds: tuple[Weld, ...]
    estimate: float
    air: float
    estimate_given: float
    air_given: float
    method: str
    plans: int
    given_welds: tuple[Weld, ...] = ()
    fallback: str | None = None
    table: list[list[SeamPlan]] = field(default_factory=list, repr=False, compare=False)
    banned: frozenset = frozenset()
    lifts: dict = field(default_factory=dict, repr=False, compare=False)
    feasible: bool = True
    windowed: dict = field(default_factory=dict, repr=False, compare=False)

    def as_given(self, reason: str) -> WeldOrder:
        """The spec's sequence instead (``method`` ``given``): e.g. a bridge of the chosen one failed."""
        return replace(
            self,
            welds=self.given_welds,
            estimate=self.estimate_given,
            air=self.air_given,
            method="given",
            fallback=reason,
        )

    @property
    def seam_plans(self) -> list[SeamPlan]:
        """The plans in weld order."""
        return [w.plan for w in self.welds]

    def sequence(self) -> list[dict]:
        """``plan.json`` ``sequence``: ``{seam, direction, start}`` per seam, in weld order."""
        return [
            {"seam": w.plan.seam.name, "direction": "reverse" if w.reverse else "forward", "start": w.start}
            for w in self.welds
        ]


def _unreached(sp: SeamPlan) -> int:
    """Waypoints of the seam (within its length) that no configuration reaches."""
    st = sp.states
    return int(np.count_nonzero((sp.chosen < 0) & (st.s < sp.seam.length - 1e-12)))


def _eligible(plans: list[SeamPlan], lifts: list[tuple[int, int]]) -> list[int]:
    """Indices of the variants ``optimize`` may choose among a seam's plans (the time decides among them).

    Those the torch can land on and lift off at some clearance (``lifts``: :func:`_end_lifts`; all, if
    none can), then the fewest unreachable waypoints (within one: a shifted loop start samples other
    points), then the fewest reconfigurations; none if no variant reaches anything.
    """
    ok = [k for k, sp in enumerate(plans) if np.any(sp.chosen >= 0)]
    ok = [k for k in ok if lifts[k][0] and lifts[k][1]] or ok
    if not ok:
        return []
    un = {k: _unreached(plans[k]) for k in ok}
    ok = [k for k in ok if un[k] <= min(un.values()) + 1]
    least = min(plans[k].solution.reconfigurations for k in ok)
    return [k for k in ok if plans[k].solution.reconfigurations == least]


def _ends(sp: SeamPlan) -> tuple[np.ndarray, np.ndarray]:
    """First and last chosen configurations (6,), (6,) [rad] of a seam plan with something to weld."""
    q = sp.states.candidates.q[sp.chosen[sp.chosen >= 0]]
    return q[0], q[-1]


def order_problem(ctx: Context, plans: list[SeamPlan], group: list[int]) -> OrderProblem:
    """The sequencing instance of seam plans (one per variant; ``group``: the seam of each).

    Weld time: each plan's estimate (``best.time``); moves: :meth:`CycleTimeModel.home_time` from home to
    the first chosen configuration and from the last back, :meth:`CycleTimeModel.bridge_time` (lift-off,
    straight joint move, landing) from the last configuration of one to the first of the next: the
    terms of :func:`~pipeline.planning.cost.cycle_time_estimate`.
    """
    model = cycle_time_model(ctx, plans[0].states)
    first, last = (np.array(a) for a in zip(*(_ends(sp) for sp in plans), strict=True))
    v = len(plans)
    lifts = model.lifts(np.concatenate([first, last]))
    lf = type(lifts)(lifts.dq[:v], lifts.time[:v])
    ll = type(lifts)(lifts.dq[v:], lifts.time[v:])
    u, w = np.repeat(np.arange(v), v), np.tile(np.arange(v), v)  # pair (u, w): end of u -> start of w
    air = model.bridge_time(
        last[u], first[w], type(lifts)(ll.dq[u], ll.time[u]), type(lifts)(lf.dq[w], lf.time[w])
    ).reshape(v, v)
    return OrderProblem(
        np.asarray(group),
        np.array([sp.best.time for sp in plans]),
        air,
        model.home_time(ctx.home, first, lf),
        model.home_time(ctx.home, last, ll),
    )


Move = tuple[tuple[int, int] | None, tuple[int, int] | None]
"""A move between two seam variants ``(seam index, variant index)``; None: home."""


def order_seams(
    ctx: Context,
    progress: Progress | None = None,
    *,
    plans: list[list[SeamPlan]] | None = None,
    banned: frozenset[Move] = frozenset(),
    lifts: dict[tuple[int, int], tuple[int, int]] | None = None,
    windowed: dict[tuple[int, int], SeamPlan] | None = None,
) -> WeldOrder:
    """Plan every seam, in each of its variants if the order is optimised, and choose the sequence.

    ``planner.order``: ``given`` plans each seam once as the spec orients it and keeps the spec's order;
    a list of names keeps that order and chooses each seam's variant (:func:`seam_variants`); ``optimize``
    chooses order and variants. With one seam there is nothing to order: only its own variant is planned
    (the spec's ``direction``/``start`` choose it), whatever the mode. Among a seam's variants only
    the ones :func:`_eligible` keeps may be chosen (the torch can land on and lift off them, then the
    fewest unreachable waypoints, then the fewest reconfigurations); the estimated cycle time
    (:func:`order_problem`) decides among them (:func:`~pipeline.planning.order.solve_order`: exact up
    to ``ORDER_EXACT_MAX`` seams).

    ``plans``: the variant plans of an earlier call (``WeldOrder.table``; nothing is planned again);
    ``banned``: moves that failed to plan (:class:`TransferFailed`), timed as impossible; moves onto
    (off) a variant whose first (last) configuration no lift frees are avoided too where possible
    (``lifts``: the clearance masks of :func:`_end_lifts`, computed once). With torch-angle windows
    the variants are planned and compared at the nominal angles and the chosen ones planned again
    with the windows (``windowed``: those of an earlier call, reused).
    """
    say = progress or (lambda _m: None)
    seams, mode = ctx.seams, ctx.cell.planner.order
    listed = listed_order(ctx.cell, seams)
    fixed = mode == "given" or len(seams) == 1  # one seam: nothing to order, its own variant only
    variants = [[(False, 0.0)] if fixed else seam_variants(ctx, sm) for sm in seams]
    windows = not fixed and is_windowed(ctx.cell)
    # with torch-angle windows the variants are compared at the nominal angles (each a plan of one
    # orientation sample, ~25x cheaper); the chosen ones are planned with the windows below
    vctx = replace(ctx, cell=nominal_cell(ctx.cell)) if windows else ctx
    if plans is None:
        plans = []
        for sm, vs in zip(seams, variants, strict=True):
            row = []
            for rev, f in vs:
                own = not rev and f == 0.0
                say(
                    f"plan seam {sm.name}"
                    + ("" if own else f" ({'reverse' if rev else 'forward'}, from {f:g})")
                )
                row.append(plan_seam(vctx, sm if own else sm.reoriented(rev, f)))
            plans.append(row)
    t0 = time.perf_counter()
    welding = [i for i in range(len(seams)) if np.any(plans[i][0].chosen >= 0)]
    own_plans = [plans[i][0] for i in welding]
    given_problem = order_problem(ctx, own_plans, list(range(len(welding)))) if welding else None
    given = best_variants(given_problem, range(len(welding))) if given_problem else None
    picks = {i: 0 for i in range(len(seams))}
    method = "given"
    feasible = True
    order = list(range(len(seams)))
    if fixed or not welding:
        chosen = given
    else:
        if lifts is None:  # (landing, lift-off) clearance masks of every variant, once
            lifts = {
                (i, k): _end_lifts(ctx, sp)
                for i, row in enumerate(plans)
                for k, sp in enumerate(row)
                if np.any(sp.chosen >= 0)
            }
        cand = {
            i: _eligible(plans[i], [lifts.get((i, k), (0, 0)) for k in range(len(plans[i]))])
            for i in range(len(seams))
        }
        live = [i for i in range(len(seams)) if cand[i]]  # seams with something to weld
        flat = [(i, k) for i in live for k in cand[i]]
        plain = order_problem(ctx, [plans[i][k] for i, k in flat], [live.index(i) for i, _ in flat])
        seq = None if listed is None else [live.index(i) for i in listed if i in live]
        unliftable = _unliftable([lifts[key] for key in flat], flat)
        chosen = solve_order(_banned(plain, flat, banned | unliftable), seq)
        feasible = math.isfinite(chosen.cost)
        if not feasible:  # no sequence avoids the ends the torch cannot lift from (estimated): the best
            chosen = solve_order(_banned(plain, flat, banned), seq)
            feasible = math.isfinite(chosen.cost)
        cost, air = tour_cost(plain, chosen.variants)
        chosen = replace(chosen, cost=cost, air=air)
        method = chosen.method
        for v in chosen.variants:
            i, k = flat[v]
            picks[i] = k
        rest = [i for i in range(len(seams)) if i not in live]
        if listed is None:
            order = [live[s] for s in chosen.seams] + rest
        else:
            order = listed
    cache = {} if windowed is None else windowed
    welds = tuple(
        _windowed_weld(
            ctx,
            plans,
            cache,
            Weld(
                plans[i][picks[i]],
                variants[i][picks[i]][0],
                _start(seams[i], *variants[i][picks[i]]),
                (i, picks[i]),
            ),
            say,
        )
        for i in order
    )
    dt = time.perf_counter() - t0
    ctx.timings["order"] = dt
    return WeldOrder(
        mode=mode,
        welds=welds,
        estimate=0.0 if chosen is None else chosen.cost,
        air=0.0 if chosen is None else chosen.air,
        estimate_given=0.0 if given is None else given.cost,
        air_given=0.0 if given is None else given.air,
        method=method,
        plans=sum(len(r) for r in plans),
        given_welds=tuple(Weld(plans[i][0], False, 0.0, (i, 0)) for i in range(len(seams))),
        table=plans,
        banned=banned,
        lifts=lifts or {},
        feasible=feasible,
        windowed=cache,
    )


def _windowed_weld(ctx: Context, table, cache: dict, weld: Weld, say: Progress | None = None) -> Weld:
    """``weld`` with its variant planned with the torch-angle windows, if the table's plan is not.

    A windowed plan is never worse than the nominal one of the same variant (:mod:`pipeline.planning.
    window`); planned once per variant key (``cache``).
    """
    c = weld.plan.states.candidates
    if not is_windowed(ctx.cell) or (c.orientations is not None and c.orientations.windowed):
        return weld
    if weld.key not in cache:
        if say is not None:
            say(f"plan seam {weld.plan.seam.name} with the torch-angle windows")
        cache[weld.key] = plan_seam(ctx, table[weld.key[0]][weld.key[1]].seam)
    return replace(weld, plan=cache[weld.key])


def is_windowed(cell: Cell) -> bool:
    """True if the spec has a torch-angle window (either tolerance > 0)."""
    return cell.process.work_angle_tolerance > 0.0 or cell.process.travel_angle_tolerance > 0.0


def nominal_cell(cell: Cell) -> Cell:
    """The same cell with the windows removed (both tolerances 0; every other key unchanged)."""
    return replace(cell, process=replace(cell.process, work_angle_tolerance=0.0, travel_angle_tolerance=0.0))


def _end_lifts(ctx: Context, sp: SeamPlan) -> tuple[int, int]:
    """At which clearances the torch can land on a seam plan's first configuration and lift off its last.

    The bridge planner's own lifts (:func:`~pipeline.motion.lift.landing_path`, ``liftoff_path``,
    densely collision-checked, the lifted end free in the air) at ``planner.clearance`` and the retries
    at 1/2, 1/4 and none of it (as :func:`_robust`, which uses one clearance for both ends of a move).

    Returns:
        (landing, lift-off) bit masks: bit j set if the j-th clearance of the retries works.
    """
    kw = _bridge_kwargs(ctx, 0)
    c = sp.states.candidates
    idx = np.flatnonzero(sp.chosen >= 0)
    masks = []
    for i, fn, what, end in ((idx[0], landing_path, "landing", 0), (idx[-1], liftoff_path, "lift-off", -1)):
        q, T = c.q[sp.chosen[i]], ctx.T_base_world @ sp.tcp_poses(i, i)[0]
        mask = 0
        for j, f in enumerate((1.0, 0.5, 0.25, 0.0)):
            lim = {"max_step": DEFAULT_MAX_STEP, "lower": kw["lower"], "upper": kw["upper"]}
            lift = fn(q, T, kw["T_tool0_tcp"], kw["ik"], f * kw["clearance"], **lim)
            lift = check_lift(lift, ctx.are_free, DEFAULT_RESOLUTION, what)
            if lift.ok and ctx.world.is_free(lift.Q[end], air=True):
                mask |= 1 << j
        masks.append(mask)
    return masks[0], masks[1]


def _unliftable(ends: list[tuple[int, int]], flat: list[tuple[int, int]]) -> frozenset[Move]:
    """The moves whose lift-off and landing work at no common clearance (``ends``: :func:`_end_lifts`)."""
    out: set[Move] = set()
    for (land, lift), key in zip(ends, flat, strict=True):
        if not land:
            out.add((None, key))
        if not lift:
            out.add((key, None))
        out |= {(key, o) for (o_land, _), o in zip(ends, flat, strict=True) if not lift & o_land}
    return frozenset(out)


def _banned(problem: OrderProblem, flat: list[tuple[int, int]], banned: frozenset[Move]) -> OrderProblem:
    """``problem`` (variants ``flat``: (seam, variant) each) with the ``banned`` moves impossible."""
    if not banned:
        return problem
    at = {key: v for v, key in enumerate(flat)}
    air, h_in, h_out = (np.array(a) for a in (problem.air, problem.home_in, problem.home_out))
    for a, b in banned:
        if a is None and b in at:
            h_in[at[b]] = np.inf
        elif b is None and a in at:
            h_out[at[a]] = np.inf
        elif a in at and b in at:
            air[at[a], at[b]] = np.inf
    return OrderProblem(problem.group, problem.weld, air, h_in, h_out)


MAX_ORDER_RETRIES = 4
"""How many failed moves between seams :func:`plan_in_order` bans and re-orders around before it falls
back to the spec's sequence."""


def plan_in_order(ctx: Context, order: WeldOrder, progress: Progress | None = None) -> tuple[WeldOrder, Plan]:
    """:func:`build_plan` of the weld sequence; a move between seams that cannot be planned is banned.

    The estimate cannot foresee every failed transfer (a landing whose lifted torch collides, OMPL
    finding no path in time): the failed move is timed as impossible and the sequence chosen again
    (:func:`order_seams` on the same plans), up to :data:`MAX_ORDER_RETRIES` times; then, or when no
    sequence avoids the banned moves, the spec's own sequence is planned (``WeldOrder.fallback`` says
    why). Returns the sequence actually planned and its plan.

    Raises:
        PlanningError: the spec's own sequence fails too (as without ``planner.order``).
    """
    for attempt in range(MAX_ORDER_RETRIES + 1):
        try:
            return order, build_plan(ctx, order.seam_plans, progress)
        except TransferFailed as fail:
            if order.method == "given":
                raise fail.error from None
            keys = [w.key for w in order.welds]
            move = tuple(None if at is None else keys[at] for at in (fail.frm, fail.to))
            new = None
            if attempt < MAX_ORDER_RETRIES:
                new = order_seams(
                    ctx,
                    progress,
                    plans=order.table,
                    banned=order.banned | {move},
                    lifts=order.lifts,
                    windowed=order.windowed,
                )
            if new is None or not new.feasible:
                order = order.as_given(str(fail.error))
                welds = tuple(
                    _windowed_weld(ctx, order.table, order.windowed, w, progress) for w in order.welds
                )
                order = replace(order, welds=welds)
                try:
                    return order, build_plan(ctx, order.seam_plans, progress)
                except TransferFailed as again:
                    raise again.error from None
            order = replace(new, fallback=None)
    raise AssertionError("unreachable")  # pragma: no cover


def _start(seam: Seam, reverse: bool, fraction: float) -> float:
    """Where the weld of a variant begins [m] along the seam's own orientation."""
    if seam.closed:
        return fraction * seam.length
    return seam.length if reverse else 0.0


# ----------------------------------------------------------------------------------------------
# plan: tracks and bridges


def _bridge_kwargs(ctx: Context, k: int) -> dict:
    p = ctx.cell.planner
    return {
        "T_tool0_tcp": ctx.tool.T_tool0_tcp,
        "ik": ctx.robot.ik_branches,  # calibrated IK (the closed form alone without a calibration)
        "is_valid": ctx.world.is_free,
        "are_valid": ctx.are_free,
        "is_valid_air": ctx.world.is_free_air,
        "are_valid_air": ctx.are_free_air,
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


FINE_RESOLUTION = 0.003
"""Joint step [rad] of the second, finer check of every transfer in the air (tool tip included).

Transfers are planned and checked at :data:`~pipeline.motion.paths.DEFAULT_RESOLUTION` (0.015 rad);
near their ends, 30 mm above the joint, the timed trajectory moves slowly and is sampled far more
densely than that, so a sliver of the tip can dip into the part between two coarse checks (measured:
0.085 mm on a cube's corner). A transfer that fails the fine check is planned again at this step."""


def _fine_ok(b: Bridge, ctx: Context) -> bool:
    """Whether the bridge's transfer is free in the air at :data:`FINE_RESOLUTION`."""
    return len(b.transfer) < 2 or first_invalid_segment(b.transfer, ctx.are_free_air, FINE_RESOLUTION) is None


def _robust(fn, *args, ctx: Context, k: int, where: str) -> tuple[Bridge, str]:
    """Run a bridge function; if lift-off/landing fail, retry with 1/2, 1/4 and no clearance.

    A lift that leaves the branch or the reachable space (typically at the edge of the workspace)
    is retried shorter. A transfer that is free at the planning resolution but not at
    :data:`FINE_RESOLUTION` is planned again at the fine step. Returns the bridge and a note (empty,
    or which clearance was used and why) for the segment's reason text. Raises PlanningError naming
    ``where`` when every attempt fails.
    """
    kw = _bridge_kwargs(ctx, k)
    c0 = kw["clearance"]
    why = ""
    tried: list[str] = []
    for c in (c0, c0 / 2, c0 / 4, 0.0):
        kw["clearance"] = c
        try:
            b = fn(*args, **kw)
            if b.ok and not _fine_ok(b, ctx):
                b = fn(*args, **kw, resolution=FINE_RESOLUTION)
        except PlanningError as err:  # no transfer path within the budget: say where
            raise PlanningError(f"{where}: {err}") from None
        if b.ok:
            note = "" if c == c0 else f" (lift clearance reduced to {c * 1000:.1f} mm: {why})"
            return b, note
        why = b.liftoff_reason or b.landing_reason or b.transfer_reason
        if not tried or why != tried[-1].split(": ", 1)[1]:
            tried.append(f"{c * 1000:.1f} mm: {why}")
    raise _EndsFailed(
        f"{where}: no lift-off/landing works ({'; '.join(tried)})", not b.liftoff_ok, not b.landing_ok
    )


class _EndsFailed(PlanningError):
    """No clearance made a bridge's lift-off (``liftoff``) or landing (``landing``) work (internal)."""

    def __init__(self, message: str, liftoff: bool, landing: bool):
        super().__init__(message)
        self.liftoff, self.landing = liftoff, landing


class _TrackEndFailed(PlanningError):
    """The torch cannot leave or reach a track's end from the air (internal; see :func:`build_plan`).

    ``ends``: (seam plan, waypoint, +1 to move the start forward | -1 to move the end back).
    """

    def __init__(
        self, error: PlanningError, ends: list[tuple[SeamPlan, int, int]], transfer: PlanningError | None
    ):
        super().__init__(str(error))
        self.error, self.ends, self.transfer = error, ends, transfer


MAX_END_TRIMS = 16
"""How many times :func:`build_plan` moves a track end the torch cannot land on or lift off from."""


def trim_track_end(ctx: Context, sp: SeamPlan, i: int, step: int) -> SeamPlan | None:
    """The seam plan with the track end at waypoint ``i`` moved to the next waypoint the torch can lift from.

    ``step`` +1: a track starting at ``i`` starts later, -1: one ending at ``i`` ends earlier. The
    waypoints passed over are left unwelded (plan.json ``holes``). "Can lift" is the second cost's
    strict estimate (a lift of ``planner.clearance`` or a retry frees the tool's tip, collision-free;
    :func:`cycle_time_model`); the real bridge then decides. None if no waypoint of the track is left.
    """
    chosen = np.array(sp.chosen)
    k = i
    while (
        0 <= k + step < len(chosen)
        and chosen[k + step] >= 0
        and sp.states.state[chosen[k + step]] == sp.states.state[chosen[i]]
    ):
        k += step
    lo, hi = (i + 1, k) if step > 0 else (k, i - 1)
    if hi < lo:
        return None
    idx = np.arange(lo, hi + 1)
    model = cycle_time_model(ctx, sp.states, strict_lifts=_lifts_free_the_tip(ctx, sp.seam))
    Q = sp.states.candidates.q[chosen[idx]]
    dq = np.zeros_like(Q) if model.lift is None else np.asarray(model.lift(Q), dtype=float)
    ok = ~np.isnan(dq).any(axis=1)
    if not ok.any():
        return None
    j = int(idx[np.flatnonzero(ok)[0 if step > 0 else -1]])
    gone = np.arange(i, j) if step > 0 else np.arange(j + 1, i + 1)
    chosen[gone] = -1
    return replace(sp, best=replace(sp.best, candidate=chosen))


WELD_RESOLUTION = 1e-5
"""Arc-length resolution [m] (0.01 mm) of the search for a point that both configurations of a
reconfiguration reach when their states do not share a waypoint: the torch lands where it lifted off
if such a point exists; otherwise the stretch left between them (at most this long if they meet,
longer if one branch ends well before the other begins) is an unwelded hole."""


@dataclass(frozen=True, eq=False)
class _Point:
    """A torch point added to a track end.

    Attributes:
        s: arc length [m].
        q: configuration (6,) [rad].
        T: TCP pose (4, 4) in the world, the candidate's tool spin applied.
    """

    s: float
    q: np.ndarray
    T: np.ndarray


def _spun(T: np.ndarray, c: Candidates, j: int) -> np.ndarray:
    """TCP pose ``T`` (4, 4) of candidate j: rotated by its orientation sample (as compute_candidates)."""
    out = np.array(T, dtype=float)
    if c.orientations is not None or c.spins[int(c.spin[j])] != 0.0:
        out[:3, :3] = out[:3, :3] @ c.rotations([j])[0]
    return out


def _continuing(cands: Candidates, q_ref: np.ndarray, eps: float) -> int:
    """Index of the candidate nearest ``q_ref`` (max-norm) if it continues it (max_j |Δq_j| < eps), or -1."""
    if cands.q.shape[0] == 0:
        return -1
    d = np.abs(cands.q - q_ref).max(axis=1)
    j = int(np.argmin(d))
    return j if d[j] < eps else -1


def _common_point(
    lo: tuple[float, np.ndarray],
    hi: tuple[float, np.ndarray],
    poses_at: Callable[[np.ndarray], np.ndarray],
    compute: Callable[[np.ndarray], Candidates],
    eps: float,
    resolution: float = WELD_RESOLUTION,
) -> tuple[_Point | None, _Point | None]:
    """Where to lift off and land between two waypoints whose states do not overlap, by bisection.

    Args:
        lo: (s [m], q (6,) [rad]) of the old state at the earlier waypoint (it has no candidate at hi).
        hi: (s, q) of the new state at the later waypoint (it has no candidate at lo).
        poses_at: seam TCP poses (K, 4, 4) at arc lengths (K,) [m].
        compute: candidates of TCP poses (the planner's own candidate function).
        eps: continuity threshold [rad]: a candidate continues a configuration when max_j |Δq_j| < eps.
        resolution: the search stops when the bracket is at most this long [m].

    Returns:
        ``(tail, head)``: the point where the old configuration lifts off (None: at ``lo`` itself) and
        where the new one lands (None: at ``hi``). A common point gives both at the same arc length;
        otherwise ``[tail or lo, head or hi]`` is a hole no configuration of the two reaches.
    """
    (s_a, q_a), (s_b, q_b) = lo, hi
    tail = head = None

    def probe(s: float) -> tuple[np.ndarray, Candidates]:
        T = poses_at(np.array([s]))
        return T[0], compute(T)

    def point(s: float, T: np.ndarray, c: Candidates, j: int) -> _Point:
        return _Point(float(s), np.array(c.q[j]), _spun(T, c, j))

    def reach(s0: float, q0: np.ndarray, s1: float, best: _Point | None) -> _Point | None:
        """The farthest point from s0 towards s1 that continues q0 (q0 reaches s0, not s1)."""
        while abs(s1 - s0) > resolution:
            m = 0.5 * (s0 + s1)
            T, c = probe(m)
            j = _continuing(c, q0, eps)
            if j >= 0:
                best = point(m, T, c, j)
                s0, q0 = m, best.q
            else:
                s1 = m
        return best

    while s_b - s_a > resolution:
        m = 0.5 * (s_a + s_b)
        T, c = probe(m)
        ja, jb = _continuing(c, q_a, eps), _continuing(c, q_b, eps)
        if ja >= 0 and jb >= 0:  # both reach m: lift off and land there
            return point(m, T, c, ja), point(m, T, c, jb)
        if ja >= 0:
            tail = point(m, T, c, ja)
            s_a, q_a = m, tail.q
        elif jb >= 0:
            head = point(m, T, c, jb)
            s_b, q_b = m, head.q
        else:  # the old state ends before m, the new one begins after it: a hole around m
            return reach(s_a, q_a, m, tail), reach(s_b, q_b, m, head)
    return tail, head


def _junction(
    sp: SeamPlan, i: int, compute: Callable[[np.ndarray], Candidates], eps: float
) -> tuple[_Point | None, _Point | None]:
    """Lift-off and landing points of a reconfiguration between waypoints i and i+1 of one seam.

    The new state has a candidate at i: land at i with it. Else the old state has one at i+1: lift off
    at i+1. Else (the states do not overlap) :func:`_common_point` bisects between them.

    Returns:
        ``(tail, head)``: a point appended to the old track (None: it ends at waypoint i) and one
        prepended to the new track (None: it starts at waypoint i+1).
    """
    st, c = sp.states, sp.states.candidates
    a, b = int(sp.chosen[i]), int(sp.chosen[i + 1])
    for k, want in ((i, st.state[b]), (i + 1, st.state[a])):
        sl = c.slice_of(k)
        hit = np.flatnonzero(st.state[sl] == want)
        if hit.size:  # a state has at most one candidate per waypoint
            j = sl.start + int(hit[0])
            p = _Point(float(st.s[k]), np.array(c.q[j]), _spun(st.Ts_world_tcp[k], c, j))
            return (None, p) if k == i else (p, None)
    return _common_point(
        (float(st.s[i]), c.q[a]), (float(st.s[i + 1]), c.q[b]), sp.seam.poses_at, compute, eps
    )


def _track(
    sp: SeamPlan, i0: int, i1: int, head: _Point | None, tail: _Point | None, ctx: Context | None = None
) -> TrackSegment:
    """The track of run i0..i1 with the optional extra points before and after it.

    With ``ctx``, steps on which the torch turns from one orientation sample to the next get inner
    points (:func:`_with_turns`).

    ``i0``/``i1`` of the segment are the waypoints bracketing it: an extra point at or after waypoint
    i0 - 1 (before i0) makes the segment start at i0 - 1, one after i1 makes it end at i1 + 1.
    """
    st = sp.states
    s = list(st.s[i0 : i1 + 1])
    q = list(st.candidates.q[sp.chosen[i0 : i1 + 1]])
    T = list(sp.tcp_poses(i0, i1))
    if ctx is not None and st.candidates.orientations is not None:  # the torch turns between samples
        s, q, T = _with_turns(ctx, sp, i0, s, q, T)
    if head is not None:
        s, q, T = [head.s, *s], [head.q, *q], [head.T, *T]
    if tail is not None:
        s, q, T = [*s, tail.s], [*q, tail.q], [*T, tail.T]
    return TrackSegment(
        seam=sp.seam.name,
        i0=i0 - (head is not None),
        i1=i1 + (tail is not None),
        s=np.array(s),
        q=np.array(q),
        T_world_tcp=np.array(T),
        state=int(st.state[sp.chosen[i0]]),
    )


TURN_STEP = math.radians(1.25)
"""Largest rotation [rad] between consecutive track points while the torch turns between orientation
samples: a turn of θ on one seam step gets ceil(θ / TURN_STEP) - 1 inner points."""


TURN_TIME = 0.5
"""Width [s] of the box filter (applied twice) that smooths the torch angles of a track: a step
between two orientation samples becomes an S-shaped turn over 2·TURN_TIME (5° at no more than 10°/s)."""


def _branch_ik(ctx: Context, branch: int, T_world_tcp: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """Configurations (K, 6) of TCP poses (K, 4, 4) on one branch, at the 2π shift nearest q_ref (K, 6).

    None unless every one exists, stays within ``eps_cont`` of its reference, lies within the limits
    and is free of collisions.
    """
    rb = ctx.robot
    qs, ok = rb.ik_branches(ctx.T_base_world @ T_world_tcp @ inv_T(ctx.tool.T_tool0_tcp))
    sol = qs[:, branch]
    sol = sol + (2 * np.pi) * np.rint((q_ref - sol) / (2 * np.pi))
    good = ok[:, branch] & (np.abs(sol - q_ref).max(axis=1) < ctx.cell.planner.eps_cont)
    good &= np.all((sol >= rb.lower) & (sol <= rb.upper), axis=1)
    if not good.all() or not ctx.are_free(sol).all():
        return None
    return sol


def _track_ik(ctx: Context, branch: int, T_world_tcp: np.ndarray, q_ref: np.ndarray) -> np.ndarray | None:
    """:func:`_branch_ik` of a track's points: also None where one is singular or jumps.

    Every configuration must be above ``eps_sing`` and within ``eps_cont`` of its neighbour.
    """
    sol = _branch_ik(ctx, branch, T_world_tcp, q_ref)
    if sol is None or (len(sol) > 1 and np.abs(np.diff(sol, axis=0)).max() >= ctx.cell.planner.eps_cont):
        return None
    if np.any(ctx.robot.manipulability_batch(sol) < ctx.cell.planner.eps_sing):
        return None
    return sol


def _box2(ang: np.ndarray, k: int) -> np.ndarray:
    """(N, 3) angles through a box filter of 2k+1 samples, twice (ends padded), first and last kept."""
    sm = ang
    for _ in range(2):
        pad = np.concatenate([np.repeat(sm[:1], k, axis=0), sm, np.repeat(sm[-1:], k, axis=0)])
        cs = np.concatenate([np.zeros((1, 3)), np.cumsum(pad, axis=0)])
        sm = (cs[2 * k + 1 :] - cs[: -2 * k - 1]) / (2 * k + 1)
    sm[0], sm[-1] = ang[0], ang[-1]
    return sm


def _smoothed(
    ctx: Context, sp: SeamPlan, i0: int, s: list, q: list, T: list
) -> tuple[list, list, list] | None:
    """The track's torch angles smoothed (box filter of :data:`TURN_TIME`, twice) and solved again.

    The chosen orientation samples step from one to the next; welding through such a step turns the
    torch at up to ``process.max_angle_rate`` and jerks the wrist (the timing stage then slows the
    weld down). Smoothed in the angles (work, travel, spin: the window is a box, an average of angles
    inside it stays inside), each waypoint near a turn is solved again on its branch; the first and
    last points keep their configurations (bridges and track ends meet them). Turns farther apart than
    the filter reaches are smoothed independently, each at TURN_TIME, else 1/2 or 1/4 of it, else left
    as a step (then it gets inner points). None if nothing could be smoothed.
    """
    c = sp.states.candidates
    ch = sp.chosen[i0 : i0 + len(s)]
    ang = sp.sampled_angles(ctx.cell, ch)
    n = len(s)
    if n < 3 or np.all(ang == ang[0]):
        return None
    pr = ctx.cell.process
    T_nom = sp.states.Ts_world_tcp[i0 : i0 + n]
    dt = float(np.median(np.diff(s))) / pr.travel_speed
    branch = c.branch[ch]
    ks = [
        k
        for k in dict.fromkeys(int(round(0.5 * w / dt)) for w in (TURN_TIME, TURN_TIME / 2, TURN_TIME / 4))
        if k >= 1
    ]
    if not ks:
        return None
    steps = np.flatnonzero(np.any(ang[1:] != ang[:-1], axis=1))
    reach = 2 * ks[0] + 1  # how far the widest filter spreads a step (each side)
    groups = np.split(steps, np.flatnonzero(np.diff(steps) > 2 * reach) + 1)
    sol, Ts = np.array(q, dtype=float), np.array(T, dtype=float)  # the samples' own poses off the turns
    done = False
    eps = ctx.cell.planner.eps_cont
    for g in groups:
        for k in ks:
            lo, hi = max(1, int(g[0]) - 2 * k), min(n - 2, int(g[-1]) + 2 * k + 1)
            if hi < lo:
                break
            rows = np.arange(lo, hi + 1)
            sm = _box2(ang, k)[rows]
            T_try = T_nom[rows].copy()
            T_try[:, :3, :3] = T_nom[rows, :3, :3] @ rotations_from_nominal(
                sm, pr.work_angle, pr.travel_angle
            )
            got = np.array(sol[rows])
            ok = True
            for b in np.unique(branch[rows]):  # a track may change branch only at a singular touch
                sel = np.flatnonzero(branch[rows] == b)
                res = _track_ik(ctx, int(b), T_try[sel], got[sel])
                if res is None:
                    ok = False
                    break
                got[sel] = res
            span = np.concatenate([sol[lo - 1 : lo], got, sol[hi + 1 : hi + 2]])
            if ok and np.abs(np.diff(span, axis=0)).max() < eps:
                sol[rows], Ts[rows] = got, T_try
                done = True
                break
    if not done:
        return None
    return list(s), list(sol), list(Ts)


TURN_JOINT_STEP = 0.02
"""Largest joint step [rad] between consecutive track points while the torch turns against its nominal
frame: a turning step of max |Δq| gets at least ceil(max |Δq| / TURN_JOINT_STEP) - 1 inner points."""


def _turn_points(ctx: Context, seam: Seam, s2, q2, rel2, branch: int):
    """Inner points (s (K,), q (K, 6), T (K, 4, 4)) of one seam step on which the torch turns, or None.

    The step goes from s2[0] to s2[1] [m], configurations q2 (2, 6), torch rotations against the
    nominal frame rel2 (2, 3, 3), on closed-form ``branch``. Points every :data:`TURN_STEP` of turn and
    :data:`TURN_JOINT_STEP` of joint motion: the seam pose with the relative rotation slerped, solved
    on the branch at the 2π shift nearest the joint interpolation. None unless every point exists,
    stays within ``eps_cont`` of the interpolation, within the limits and free of collisions: the
    torch cannot turn there while welding.
    """
    turn = float(rotation_angle(rel2[:1], rel2[1:])[0])
    jump = float(np.abs(q2[1] - q2[0]).max())
    m = max(2, math.ceil(max(turn / TURN_STEP, jump / TURN_JOINT_STEP) - 1e-9))
    f = np.arange(1, m) / m
    sf = s2[0] + f * (s2[1] - s2[0])
    Tf = seam.poses_at(sf)
    Tf[:, :3, :3] = Tf[:, :3, :3] @ Slerp([0.0, 1.0], rel2)(f)
    qi = q2[0][None] + f[:, None] * (q2[1] - q2[0])[None]
    sol = _branch_ik(ctx, branch, Tf, qi)
    return None if sol is None else (sf, sol, Tf)


def _with_turns(ctx: Context, sp: SeamPlan, i0: int, s: list, q: list, T: list) -> tuple[list, list, list]:
    """Track points (s, q, T lists of waypoints i0..) where the torch turns between orientation samples.

    First the turns are smoothed (:func:`_smoothed`). Then every step on which the torch still turns
    against its nominal frame by more than 2·:data:`TURN_STEP` (one the smoothing left) gets inner
    points: welding through a turn, the joint spline through the step's
    two ends alone would leave the seam and cut corners (up to 0.8 mm off the seam for a 5° step on
    the tee; on paper_path the forearm touched the ball between waypoints 3.5 mm apart). Inner points at
    equal fractions f of the step (every :data:`TURN_STEP` of turn and :data:`TURN_JOINT_STEP` of
    joint motion): the seam pose at ``s + f·Δs`` with the turn relative to the nominal frame slerped,
    solved on the step's closed-form branch at the 2π shift nearest the joint interpolation. A step
    whose inner points are not all valid (IK, within ``eps_cont`` of the interpolation, limits,
    collisions) keeps its plain spline.
    """
    c = sp.states.candidates
    ch = sp.chosen[i0 : i0 + len(s)]
    if not np.any(c.spin[ch[:-1]] != c.spin[ch[1:]]):
        return s, q, T
    smooth = _smoothed(ctx, sp, i0, s, q, T)
    if smooth is not None:
        s, q, T = smooth
    S, Q, TT = np.asarray(s, dtype=float), np.asarray(q, dtype=float), np.asarray(T, dtype=float)
    rel, turn = relative_turns(sp.seam.poses_at(S)[:, :3, :3], TT[:, :3, :3])
    out_s, out_q, out_T = [s[0]], [q[0]], [T[0]]
    for k in range(len(s) - 1):
        if turn[k] > 2 * TURN_STEP:  # a step the smoothing left (smoothed steps turn < 1.5°)
            pts = _turn_points(ctx, sp.seam, S[k : k + 2], Q[k : k + 2], rel[k : k + 2], int(c.branch[ch[k]]))
            if pts is not None:
                out_s += list(pts[0])
                out_q += list(pts[1])
                out_T += list(pts[2])
        out_s.append(s[k + 1])
        out_q.append(q[k + 1])
        out_T.append(T[k + 1])
    return out_s, out_q, out_T


def _tracks(
    sp: SeamPlan, i0: int, i1: int, head: _Point | None, tail: _Point | None, ctx: Context | None = None
) -> list[TrackSegment]:
    """The track of run i0..i1 (:func:`_track`), cut at the ends of the seam's corner pivots.

    A pivot (TCP on the corner, the frame turning) meets the sections on either side with a kink in
    joint space (the joints' rate per unit of ``s`` jumps), which one C2 joint spline could only
    smooth by leaving the seam; as separate tracks, each starts and ends at rest, so the torch stops
    on the corner (a fine point), pivots, stops and goes on: exact at every waypoint, no spline
    overshoot. The pieces share their end waypoints; no bridge between them.
    """
    cuts = [i0 + k for k in inner_hits(sp.states.s[i0 : i1 + 1], sp.seam.breaks)]
    bounds = [i0, *cuts, i1]
    out = []
    for j, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        first, last = j == 0, j == len(bounds) - 2
        out.append(_track(sp, a, b, head if first else None, tail if last else None, ctx))
    return out


def _hole_reason(at_a: tuple, at_b: tuple, why: str) -> str:
    """Bridge reason of a reconfiguration that leaves [s_a, s_b] unwelded."""
    (seam, s_a), (_seam, s_b) = at_a, at_b
    return (
        f"reconfiguration on {seam} leaving a hole s={s_a:.6f}..{s_b:.6f} m "
        f"({(s_b - s_a) * 1000:.3f} mm unwelded: {why})"
    )


MAX_SWITCH_RETRIES = 8
"""How many times :func:`build_plan` moves a reconfiguration whose bridge cannot be built (see there)."""


class TransferFailed(PlanningError):
    """A move between seams (or from / back to home) could not be planned.

    ``frm``, ``to``: positions in ``build_plan``'s ``seam_plans`` of the seams it joins (None: home).
    ``error``: the bridge planner's error.
    """

    def __init__(self, error: PlanningError, frm: int | None, to: int | None):
        super().__init__(str(error))
        self.error, self.frm, self.to = error, frm, to


def _position(seam_plans: list[SeamPlan], sp: SeamPlan) -> int:
    return next(i for i, x in enumerate(seam_plans) if x is sp)


class _SwitchFailed(PlanningError):
    """A reconfiguration's bridge failed at the switch point the second cost chose (internal)."""

    def __init__(self, error: PlanningError, seam_plan: SeamPlan, qs: list[np.ndarray]):
        super().__init__(str(error))
        self.error, self.seam_plan, self.qs = error, seam_plan, qs


def reselect_switches(ctx: Context, sp: SeamPlan, banned: np.ndarray) -> SeamPlan | None:
    """The seam plan with its switch points chosen again, never lifting off or landing at ``banned``.

    ``banned`` (B, 6) [rad]: candidate configurations whose bridge failed (the cycle-time model's lift
    estimate cannot foresee every collision of a real lift, e.g. an elbow that meets a wall a few mm up).
    Their lifts are timed as impossible and the second cost runs again; the reconfiguration count stays
    the DP's. None if no minimal sequence avoids them.
    """
    st, c = sp.states, sp.states.candidates
    model = cycle_time_model(ctx, st, strict_lifts=_lifts_free_the_tip(ctx, sp.seam))
    B = np.asarray(banned, dtype=float).reshape(-1, 6)

    def lift(Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        dq = np.zeros_like(Q) if model.lift is None else np.array(model.lift(Q), dtype=float)
        hit = (np.abs(Q[:, None, :] - B[None]) <= 1e-12).all(axis=2).any(axis=1)
        dq[hit] = np.nan
        return dq

    try:
        best = best_by_cost(c.waypoint, st.state, c.q, replace(model, lift=lift), q_home=ctx.home)
    except PlanningError:  # every minimal sequence needs a banned lift
        return None
    if not math.isfinite(best.time) or best.reconfigurations != sp.solution.reconfigurations:
        return None
    return replace(sp, best=best)


def build_plan(ctx: Context, seam_plans: list[SeamPlan], progress: Progress | None = None) -> Plan:
    """Tracks of every seam in order, with bridges between them and to/from home.

    See :func:`_build_plan`. When a reconfiguration's bridge cannot be built at all where the second
    cost switches (no lift-off or landing works there, not even at the waypoints, which would leave a
    hole), that switch point's configurations are banned and the seam's switch points are chosen again
    (:func:`reselect_switches`; same reconfiguration count, the next best cycle time), up to
    :data:`MAX_SWITCH_RETRIES` times. ``seam_plans`` is updated in place with the plans actually used.

    Raises:
        PlanningError: nothing is reachable, or a bridge fails and no other switch point helps.
    """
    banned: dict[int, list[np.ndarray]] = {}
    trims = switches = 0
    while True:
        try:
            return _build_plan(ctx, seam_plans, progress)
        except _SwitchFailed as fail:
            k = _position(seam_plans, fail.seam_plan)
            banned.setdefault(k, []).extend(fail.qs)
            new = reselect_switches(ctx, seam_plans[k], np.array(banned[k]))
            switches += 1
            if new is None or switches > MAX_SWITCH_RETRIES:
                raise fail.error from None
            seam_plans[k] = new
        except _TrackEndFailed as fail:  # the torch cannot land on / lift off a track's end: move it
            trims += 1
            for sp, i, step in fail.ends:
                k = _position(seam_plans, sp)
                new = trim_track_end(ctx, seam_plans[k], i, step)
                if new is None or trims > MAX_END_TRIMS:  # a move between seams: another order may do
                    raise (fail.transfer or fail.error) from None
                seam_plans[k] = new


def _air_ends(fn, *args, frm=None, to=None, moved=None, **kw):
    """``_robust(fn, *args, **kw)`` for a bridge from the track ``frm`` and/or to the track ``to``.

    ``frm``/``to``: (seam plan, i0, i1), or None for home. ``moved``: for a move between seams (or
    from / to home), the positions of the seams it joins (:class:`TransferFailed`), else None.
    Raises :class:`_TrackEndFailed` with the track ends to move when no clearance lifts off
    ``frm``'s end or lands on ``to``'s start (and the TransferFailed to raise if no end can move);
    TransferFailed for any other failure of a move between seams.
    """
    try:
        return _robust(fn, *args, **kw)
    except _EndsFailed as err:
        ends = []
        if err.liftoff and frm is not None:
            ends.append((frm[0], frm[2], -1))
        if err.landing and to is not None:
            ends.append((to[0], to[1], +1))
        transfer = None if moved is None else TransferFailed(err, *moved)
        if ends:
            raise _TrackEndFailed(err, ends, transfer) from None
        if transfer is not None:
            raise transfer from None
        raise
    except PlanningError as err:
        if moved is None:
            raise
        raise TransferFailed(err, *moved) from None


def _build_plan(ctx: Context, seam_plans: list[SeamPlan], progress: Progress | None = None) -> Plan:
    """Tracks of every seam in order, with bridges between them and to/from home (one attempt).

    At a reconfiguration the torch lands where it lifted off (:func:`_junction`): the two tracks
    share their end / start arc length, so the seam is welded through. A track's ``i0``/``i1`` are the
    waypoints bracketing what it welds: a landing at waypoint i1 of the previous run, or at a point
    bisected inside [i1, i1 + 1], makes the next track start at i1; a lift-off at or before waypoint
    i1 + 1 makes the previous one end there. If the bridge at the shared point fails, the old
    waypoints are used and the bridge's reason names the unwelded hole.

    Returns:
        The plan: approach, tracks with lift-off / transfer / landing between them, return.
    """
    say = progress or (lambda _m: None)
    T_bw = ctx.T_base_world
    tracks: list[tuple[SeamPlan, int, int]] = [(sp, i0, i1) for sp in seam_plans for i0, i1 in sp.runs()]
    if not tracks:
        raise PlanningError(f"{ctx.cell.source}: no seam waypoint is reachable; nothing to plan")

    def end(sp: SeamPlan, i: int, extra: _Point | None = None):
        if extra is not None:  # a lift-off / landing point between waypoints
            return extra.q, T_bw @ extra.T, (sp.seam.name, extra.s)
        return (
            sp.states.candidates.q[sp.chosen[i]],
            T_bw @ sp.tcp_poses(i, i)[0],
            (sp.seam.name, sp.states.s[i]),
        )

    compute, eps = _candidates_fn(ctx), ctx.cell.planner.eps_cont
    segments: list = []
    q0, T0, at0 = end(tracks[0][0], tracks[0][1])
    say("bridges: approach")
    where = f"approach from home to {at0[0]} s={at0[1]:.4f} m"
    b, note = _air_ends(
        approach,
        ctx.home,
        q0,
        T0,
        ctx=ctx,
        k=0,
        where=where,
        to=tracks[0],
        moved=(None, _position(seam_plans, tracks[0][0])),
    )
    segments += _bridge_segments(b, where + note, (None, math.nan), at0, ctx)
    head: _Point | None = None  # where the current track lands (None: at its first waypoint)
    for k, (sp, i0, i1) in enumerate(tracks):
        tail = next_head = None
        bridge_segs: list = []
        q_a, T_a, at_a = end(sp, i1)
        if k + 1 < len(tracks):
            nsp, n0, _ = tracks[k + 1]
            say(f"bridges: {k + 1}/{len(tracks) - 1}")
            if nsp is sp and n0 == i1 + 1:  # a reconfiguration: land where the torch lifts off
                tail, next_head = _junction(sp, i1, compute, eps)
                q_a, T_a, at_a = end(sp, i1, tail)
                q_b, T_b, at_b = end(nsp, n0, next_head)
                reason = f"reconfiguration at s={at_a[1]:.4f} m on {at_a[0]}"
                if at_b[1] > at_a[1]:
                    reason = _hole_reason(at_a, at_b, "no point both configurations reach")
                # what to ban if nothing works here: the switch's configurations (and shared points)
                qs = [sp.states.candidates.q[sp.chosen[i]] for i in (i1, n0)] + [q_a, q_b]
                try:
                    b, note = _robust(bridge, q_a, T_a, q_b, T_b, ctx=ctx, k=k + 1, where=reason)
                except PlanningError as err:
                    if tail is None and next_head is None:
                        raise _SwitchFailed(err, sp, qs) from None
                    # the bridge at the shared point failed: fall back to the waypoints (a hole between)
                    tail = next_head = None
                    q_a, T_a, at_a = end(sp, i1)
                    q_b, T_b, at_b = end(nsp, n0)
                    reason = _hole_reason(at_a, at_b, f"the bridge at the shared point failed: {err}")
                    try:
                        b, note = _robust(bridge, q_a, T_a, q_b, T_b, ctx=ctx, k=k + 1, where=reason)
                    except PlanningError:
                        raise _SwitchFailed(err, sp, qs) from None
            else:
                q_b, T_b, at_b = end(nsp, n0)
                moved = None  # an unreachable gap inside a seam is no move between seams
                if nsp is sp:
                    reason = f"unreachable gap s={at_a[1]:.4f}..{at_b[1]:.4f} m on {at_a[0]}"
                else:
                    reason = f"transfer from {at_a[0]} to {at_b[0]}"
                    moved = (_position(seam_plans, sp), _position(seam_plans, nsp))
                b, note = _air_ends(
                    bridge, q_a, T_a, q_b, T_b, ctx=ctx, k=k + 1, where=reason,
                    frm=(sp, i0, i1), to=tracks[k + 1], moved=moved,
                )  # fmt: skip
            bridge_segs = _bridge_segments(b, reason + note, at_a, at_b, ctx)
        segments += _tracks(sp, i0, i1, head, tail, ctx)
        segments += bridge_segs
        head = next_head
    where = f"return to home from {at_a[0]} s={at_a[1]:.4f} m"
    b, note = _air_ends(
        retreat,
        q_a,
        T_a,
        ctx.home,
        ctx=ctx,
        k=len(tracks),
        where=where,
        frm=tracks[-1],
        moved=(_position(seam_plans, tracks[-1][0]), None),
    )
    segments += _bridge_segments(b, where + note, at_a, (None, math.nan), ctx)
    return Plan(tuple(segments), ctx.robot.joint_names, robot=ctx.robot.name)


__all__ = [
    "LOOP_STARTS",
    "MAX_ORDER_RETRIES",
    "TransferFailed",
    "cycle_time_model",
    "Context",
    "SeamPlan",
    "Weld",
    "WeldOrder",
    "build_plan",
    "compute_baselines",
    "listed_order",
    "load_context",
    "order_problem",
    "order_seams",
    "plan_in_order",
    "plan_seam",
    "reselect_switches",
    "seam_variants",
]
