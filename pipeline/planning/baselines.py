"""Baselines for the paper's Table II, on the same states and cost model as the planner.

:func:`random_greedy_stats` (the exact distribution of the random-greedy policy, by DP over
probabilities), :func:`nearest_ik_greedy` (MoveIt-like) and :func:`min_distance_ladder`
(Descartes-like).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

import numpy as np

from pipeline.errors import PlanningError
from pipeline.planning.cost import CandidatePath, CycleTimeModel, backtrack, check_candidates, evaluate_path
from pipeline.planning.runs import Runs, build_runs, flatten_state_sets
from pipeline.planning.tntp import solve_runs

WHERE = "pipeline.planning.baselines"

# ----------------------------------------------------------------------------------------------------------
# Baselines
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RandomGreedyStats:
    """Random-greedy baseline (paper §V-B, Table II), exact.

    Policy: at the first waypoint of each part pick a state uniformly at random (after a gap this
    counts one reconfiguration); keep the current state while it continues; when it is absent at the
    next waypoint pick uniformly at random among the states there (+1).

    Attributes:
        optimum: ``solve_tntp(...).reconfigurations``.
        distribution: read-only mapping reconfigurations -> probability (float, or Fraction if exact).
        mean: expected reconfigurations.
        p_optimal: probability of hitting the optimum.
        leaves: number of distinct greedy runs (leaves of the policy's choice tree), as in the paper.
        leaf_distribution: read-only mapping reconfigurations -> number of leaves.
        leaves_optimal: leaves with the optimal count.
        unweighted_mean: mean over leaves, every leaf counted once (the paper's "Mean").
        unweighted_p_optimal: leaves_optimal / leaves (the paper's "chance of optimal").
    """

    optimum: int
    distribution: MappingProxyType
    mean: float | Fraction
    p_optimal: float | Fraction
    leaves: int
    leaf_distribution: MappingProxyType
    leaves_optimal: int
    unweighted_mean: Fraction
    unweighted_p_optimal: Fraction


def _greedy_dp(runs: Runs, mode: str) -> tuple[np.ndarray, int]:
    """Distribution (over reconfiguration counts) of the random-greedy policy at the seam's end.

    mode: "float" (probabilities), "exact" (integers over the returned common denominator D, the
    product of n_t over the pick waypoints; no Fraction arithmetic inside) or "leaves" (number of
    leaves; D = 1).

    Let J_t be the per-state mass that jumps into waypoint t (by a random pick) as a vector over counts,
    C_t = sum_{t' <= t} J_t'. The mass in run r when it ends is D_r = C_last(r) - C_first(r)-1; at
    t = last(r) + 1 it is stuck and S_t = sum of D_r over runs ending at t - 1 is spread: J_t = shift(S_t)
    / n_t. C only changes at such t, so one snapshot of C per alive run suffices.
    Complexity: O(R) Python steps + O(E * Cmax) vector work (E = pick waypoints, Cmax = max count).

    Returns:
        (E (Cmax+1,), D): E[c] / D = probability (or number of leaves) of c reconfigurations.
    """
    pf, pl = runs.part_first, runs.part_last
    a, b, part = runs.first, runs.last, runs.part
    dt: type = float if mode == "float" else object
    if mode == "leaves":
        # leaves <= B = product of n_t over the waypoints where a pick happens; intermediate values are
        # <= n_max * (number of picks) * B: int64 when that fits, Python ints otherwise
        picks = np.unique(np.concatenate((b[b < pl[part]] + 1, pf)))
        n_pick = runs.states_per_waypoint[picks]
        bound = float(np.log2(n_pick).sum()) + np.log2(picks.size) + np.log2(n_pick.max())
        if bound < 62:
            dt = np.int64
    scaled = mode == "exact"  # all masses are integers over the running denominator D

    def zeros(k: int) -> np.ndarray:
        return np.zeros(k, dtype=dt)

    def add(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        if x.size < y.size:
            x, y = y, x
        z = x.copy()
        z[: y.size] += y
        return z

    def shift(x: np.ndarray) -> np.ndarray:
        return np.concatenate((zeros(1), x))

    nt = runs.states_per_waypoint.tolist()
    D = 1
    E = zeros(1)
    E[0] = 1
    run_bounds = np.searchsorted(part, np.arange(pf.size + 1), side="left")
    for pp in range(pf.size):
        p, ql = int(pf[pp]), int(pl[pp])
        r0, r1 = int(run_bounds[pp]), int(run_bounds[pp + 1])
        starts: dict[int, list[int]] = {}
        ends: dict[int, list[int]] = {}
        for r, ar, br in zip(range(r0, r1), a[r0:r1].tolist(), b[r0:r1].tolist(), strict=True):
            starts.setdefault(ar, []).append(r)
            ends.setdefault(br + 1, []).append(r)
        inflow = E if pp == 0 else shift(E)
        times = sorted(set(starts) | {t for t in ends if t <= ql} | {p})
        C = zeros(1)
        snap: dict[int, tuple[np.ndarray, int]] = {}

        def mass(snap: dict, r: int, D: int) -> np.ndarray:
            sn, d_sn = snap.pop(r)  # C when run r started, over its denominator then
            return sn if d_sn == D else sn * (D // d_sn)

        for t in times:
            if t == p:
                S = inflow
            else:
                enders = ends.get(t, ())
                S = None
                if enders:
                    S = C * len(enders)
                    for r in enders:
                        sn = mass(snap, r, D)
                        S[: sn.size] -= sn
                    S = shift(S)
            for r in starts.get(t, ()):
                snap[r] = (C, D)
            if S is not None:
                if mode == "float":
                    C = add(C, S / nt[t])
                elif scaled:  # J = S / n_t: over D * n_t it is S itself, and C gets multiplied by n_t
                    C = add(C * nt[t], S)
                    D *= nt[t]
                else:
                    C = add(C, S)
        E = zeros(C.size)
        for r in ends.get(ql + 1, ()):
            E += C
            sn = mass(snap, r, D)
            E[: sn.size] -= sn
    return E, D


def random_greedy_stats(state_sets: Sequence, *, exact: bool = False) -> RandomGreedyStats:
    """Exact statistics of the random-greedy baseline by DP over probabilities (no enumeration).

    Args:
        state_sets: as for :func:`solve_tntp`.
        exact: probabilities as :class:`fractions.Fraction` instead of float. Computed with integers over
            a common denominator (product of n_t over pick waypoints), which grows with the seam: about
            15x slower than float (1,000 waypoints x 256 candidates: ~9 s vs ~0.6 s). Float
            probabilities are given on the exact support (the counts some greedy run reaches), clipped
            at 0 and renormalised to sum 1 (round-off in the DP's subtractions is otherwise visible).

    Returns:
        The :class:`RandomGreedyStats`.

    Raises:
        PlanningError: bad input, or no waypoint is reachable.
    """
    where = f"{WHERE}.random_greedy_stats"
    wp, st, n, _ = flatten_state_sets(state_sets, where)
    runs = build_runs(wp, st, n, elements=False, dedupe=True, where=where)
    if runs.part_first.size == 0:
        raise PlanningError(f"{where}: no waypoint is reachable; nothing to compare")
    opt = solve_runs(runs).reconfigurations
    probs, denom = _greedy_dp(runs, "exact" if exact else "float")
    leaves, _ = _greedy_dp(runs, "leaves")
    ldist = {c: int(v) for c, v in enumerate(leaves.tolist()) if v != 0}
    if exact:
        dist = {c: Fraction(int(p), denom) for c, p in enumerate(probs.tolist()) if p != 0}
    else:
        # Floats cancel in the DP's subtractions (e.g. -2.8e-16 where the exact value is 0). A count has
        # a positive probability iff some leaf has it (every greedy run has probability > 0), so keep
        # exactly those counts, clip at 0 and renormalise to sum 1.
        p = np.zeros(max(ldist) + 1)
        n = min(p.size, probs.size)
        p[:n] = np.maximum(np.asarray(probs[:n], dtype=float), 0.0)
        support = np.array(sorted(ldist))
        total = math.fsum(p[support].tolist())
        dist = {int(c): float(p[c]) / total for c in support}
    n_leaves = sum(ldist.values())
    mean = sum(c * p for c, p in dist.items())
    umean = Fraction(sum(c * v for c, v in ldist.items()), n_leaves)
    return RandomGreedyStats(
        optimum=opt,
        distribution=MappingProxyType(dist),
        mean=mean,
        p_optimal=dist.get(opt, Fraction(0) if exact else 0.0),
        leaves=n_leaves,
        leaf_distribution=MappingProxyType(ldist),
        leaves_optimal=ldist.get(opt, 0),
        unweighted_mean=umean,
        unweighted_p_optimal=Fraction(ldist.get(opt, 0), n_leaves),
    )


def nearest_ik_greedy(waypoint, state, q, q_home, model: CycleTimeModel) -> CandidatePath:
    """MoveIt-like baseline: nearest start, keep the state while it continues, else jump to the nearest.

    Start at the candidate of the first reachable waypoint nearest to ``q_home`` (joint-space L2). At
    each step, if the current state is present at the next waypoint move to that candidate; otherwise
    (or at the first waypoint after an unreachable gap) jump to the candidate nearest (L2) to the
    current q, counting one reconfiguration. Ties go to the lowest candidate index.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted.
        state: (M,) int continuity state of each candidate.
        q: (M, D) joint values [rad].
        q_home: (D,) home configuration [rad].
        model: cost model (for N and the reported time).

    Returns:
        The :class:`CandidatePath`.

    Complexity: O(M log M) + O(M_t) per jump (jumps only happen at run ends).
    """
    where = f"{WHERE}.nearest_ik_greedy"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
    qh = np.asarray(q_home, dtype=float)
    if qh.shape != (model.vmax.size,) or not np.all(np.isfinite(qh)):
        raise PlanningError(f"{where}: q_home must be finite with shape ({model.vmax.size},) [rad]")
    cand = np.full(n, -1, dtype=np.int64)
    runs = build_runs(wp, st, n, elements=True, dedupe=False, where=where)
    ref = qh
    for pp in range(runs.part_first.size):
        t, ql = int(runs.part_first[pp]), int(runs.part_last[pp])
        while t <= ql:
            cs = np.arange(offsets[t], offsets[t + 1])
            m = int(cs[np.argmin(np.linalg.norm(qq[cs] - ref, axis=1))])
            r = int(runs.elem_run[m])
            end = int(runs.last[r])
            base = int(runs.run_start[r]) - int(runs.first[r])
            cand[t : end + 1] = runs.elem_order[base + t : base + end + 1]
            ref = qq[cand[end]]
            t = end + 1
    return evaluate_path(wp, st, qq, model, cand)


def min_distance_ladder(waypoint, state, q, model: CycleTimeModel) -> CandidatePath:
    """Descartes-like baseline: the candidate path of least total joint-space L2 distance, state-blind.

    Shortest path over the ladder graph (all pairs between consecutive reachable waypoints, also across
    unreachable gaps) with edge cost ||q' - q||_2. The reconfigurations reported are those its answer
    implies (state changes + gaps). Ties go to the lowest candidate index.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted.
        state: (M,) int continuity state of each candidate.
        q: (M, D) joint values [rad].
        model: cost model (for N and the reported time).

    Returns:
        The :class:`CandidatePath` (``joint_distance`` is the minimum).

    Complexity: O(sum_i M_i * M_{i+1} * D), memory O(max M_i * M_{i+1} * D) per transition.
    """
    where = f"{WHERE}.min_distance_ladder"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
    reach = np.flatnonzero(offsets[1:] > offsets[:-1])
    cand = np.full(n, -1, dtype=np.int64)
    if reach.size == 0:
        return evaluate_path(wp, st, qq, model, cand)
    V = np.full(wp.size, np.inf)
    back = np.full(wp.size, -1, dtype=np.int64)
    qT = np.ascontiguousarray(qq.T)  # (D, M): contiguous per-joint slices
    c0, c1 = int(offsets[reach[0]]), int(offsets[reach[0] + 1])
    V[c0:c1] = 0.0
    for i in reach[1:].tolist():
        n0, n1 = int(offsets[i]), int(offsets[i + 1])
        d2 = np.zeros((c1 - c0, n1 - n0))
        for j in range(qT.shape[0]):
            diff = qT[j, None, n0:n1] - qT[j, c0:c1, None]
            d2 += diff * diff
        tot = V[c0:c1, None] + np.sqrt(d2)
        k = np.argmin(tot, axis=0)
        V[n0:n1] = tot[k, np.arange(n1 - n0)]
        back[n0:n1] = c0 + k
        c0, c1 = n0, n1
    best = c0 + int(np.argmin(V[c0:c1]))
    return evaluate_path(wp, st, qq, model, backtrack(back, best, n, wp))


__all__ = ["RandomGreedyStats", "min_distance_ladder", "nearest_ik_greedy", "random_greedy_stats"]
