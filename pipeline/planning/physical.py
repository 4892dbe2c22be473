"""Physical branches: continuity states with their 2π twins merged, and an honest count of optimal lists.

Why. Every UR joint with ±2π limits gives each closed-form IK solution shifted copies q + 2πk inside the
limits (up to 32 per UR5 branch). The planner keeps them apart — they are different configurations for
the cables and the limits, and :mod:`pipeline.planning.states` never wraps angles — so
``Solution.num_optimal`` counts shifted copies of one physical branch list as different optimal lists:
the tee's 1024 are 32 × 32 twins of a single list. ``num_optimal`` stays what it is (the exact number
of optimal lists of continuity states, twins distinct); this module adds the number a user means by
"how many different ways": ``num_optimal_physical``.

Definitions (N waypoints, M candidates, eps_cont the planner's continuity threshold, < π).

* **Physical solution**: the candidates of one waypoint with the same tool spin and closed-form branch
  (``Candidates.waypoint``, ``spin``, ``branch``). They are 2π twins: equal modulo 2π joint by joint
  (checked to :data:`TWIN_TOL`; one arm pose, one IK solution).
* **Wrapped continuity**: physical solutions g at waypoint i and h at i+1 are connectable when
  ``max_j |wrap(θ_h,j − θ_g,j)| < eps_cont`` with ``wrap(x)`` in [−π, π) — the planner's continuity
  test on the torus, where configurations equal modulo 2π are one.
* **Physical label** of a continuity state: its connected component in the graph whose nodes are the
  physical solutions and whose edges are wrapped continuity plus the states themselves (a state's
  candidates are one chain). It is paper §III-A's state labelling redone with twins identified; every
  real (twins-distinct) state lies in exactly one component, and a component covers one interval of
  waypoints (edges join the same or consecutive waypoints), so a label is one run for the DP.
  Labels are numbered 0.. by the first state that carries them (states are numbered by first
  appearance, so labels are too).
* **Physical state sets**: per waypoint, the distinct physical labels present.
* **Physical branch list** of a per-waypoint sequence: per reachable part, its waypoints' physical
  labels with consecutive repeats merged (moving between twins is no change of physical branch).
* **num_optimal_physical** = the number of distinct physical branch lists among the *real* optimal
  sequences — minimal reconfigurations with twins distinct, exactly the sequences the planner chooses
  from — i.e. the distinct projections of the optimal lists of ``solve_tntp(states.state_sets())``;
  the product over reachable parts. Always 1 <= num_optimal_physical <= num_optimal (0 if nothing is
  reachable). A real optimal list does not change its projection when its switch points move inside
  an overlap, so sequences and lists of runs give the same count.

Why not ``solve_tntp(physical_state_sets).num_optimal``: on physical labels a switch between twins is
free, but it is a real reconfiguration (a joint must unwind 2π when its twin leaves a ±2π limit; twin A
on waypoints 0..5 and twin B on 3..9 are one physical run 0..9). So that DP's minimum can be lower than
the real one: the definition merges exactly such hand-overs, and a UR seam produces them whenever no
single twin covers a physical branch's stretch (a joint sweeping through more than its limits span);
tests/test_physical.py shows it on random instances, while on the bundled seams the two minima agree.
Even with equal minima that DP counts physical lists that are optimal only if twin switches cost
nothing (a branch realised by twins A then B counts as 0 switches beside a single real state that
covers the part, although only the latter is optimal). When the minima agree, every projection is one
of its optimal lists, so num_optimal_physical is never larger than that count.
:attr:`PhysicalBranches.state_sets` is still the right input for the paper-style random-greedy
statistics (paper Table II): the paper's configurations are the (up to 8) closed-form IK solutions of a
pose, i.e. modulo 2π, so its greedy keeps a branch while it continues modulo 2π; its optimum
(``random_greedy_stats(...).optimum``) is the physical one and may be lower than the planner's.

Algorithm. Physical solutions come from one sort of (waypoint, spin, branch); wrapped pairs from a
sorted window on the last joint (then the exact test), components by vectorised hooking and pointer
jumping — O(M log M). The count walks the layers of the real minimal-list DAG (``Solution.run_layer``:
on-list runs in consecutive layers joined by ``first(r') <= last(r) + 1 <= last(r')`` are exactly the
steps of optimal lists) and determinises it on physical labels: an automaton state is the set of runs
of one physical label that some word (distinct merged label list) can end on, closed under twin steps;
the number of words reaching it is summed along the DAG (exact Python ints). A set holds twins of
one branch that end in one layer window, so there are few of them (a few milliseconds on the bundled
seams, whose optimal lists number up to ~2·10⁵).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import freeze
from pipeline.planning.runs import concat_ranges

WHERE = "pipeline.planning.physical"

TWIN_TOL = 1e-6
"""Largest |q_a − q_b − 2πk| [rad] between candidates that share waypoint, spin and branch."""

_TWO_PI = 2.0 * np.pi


def wrap(x: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π) [rad]."""
    return np.mod(np.asarray(x, dtype=float) + np.pi, _TWO_PI) - np.pi


@dataclass(frozen=True, eq=False)
class PhysicalBranches:
    """Continuity states with 2π twins merged (definitions in the module docstring).

    Attributes:
        label: (n_states,) physical label of each continuity state, 0..n_physical-1.
        n_physical: number of physical labels.
        state_sets: per waypoint (N), the distinct physical labels present (int64 arrays; empty where
            unreachable): the input of ``solve_tntp`` / ``random_greedy_stats`` on physical labels.
        num_optimal: distinct physical branch lists among the real optimal lists (product of
            ``part_num_optimal``; 0 when nothing is reachable).
        part_num_optimal: the same per reachable part.
    """

    label: np.ndarray
    n_physical: int
    state_sets: tuple[np.ndarray, ...]
    num_optimal: int
    part_num_optimal: tuple[int, ...]


# ----------------------------------------------------------------------------------------------------------
# Physical labels
# ----------------------------------------------------------------------------------------------------------


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Connected components of n nodes with edges (u, v): the smallest node of each component, (n,)."""
    lab = np.arange(n, dtype=np.int64)
    while True:
        lu, lv = lab[u], lab[v]
        if np.array_equal(lu, lv):
            return lab
        m = np.minimum(lu, lv)
        np.minimum.at(lab, lu, m)  # hook roots onto smaller roots (lab[x] <= x keeps it a forest)
        np.minimum.at(lab, lv, m)
        while True:  # pointer jumping: every node points at its root
            nxt = lab[lab]
            if np.array_equal(nxt, lab):
                break
            lab = nxt


def _wrapped_pairs(gwp: np.ndarray, th: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (g, h) of physical solutions with gwp[h] == gwp[g] + 1 and wrapped max-norm < eps."""
    if gwp.size == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    x = th[:, -1]
    width = 8.0 * np.pi  # > 6π + 2 eps: the copies of one waypoint never reach the window of another
    copies = np.array([-_TWO_PI, 0.0, _TWO_PI])
    keys = (gwp[:, None] * width + x[:, None] + copies[None, :]).ravel()
    owner = np.repeat(np.arange(gwp.size), 3)
    order = np.argsort(keys, kind="stable")
    keys, owner = keys[order], owner[order]
    centre = (gwp + 1) * width + x
    lo = np.searchsorted(keys, centre - eps, side="left")
    hi = np.searchsorted(keys, centre + eps, side="right")
    g = np.repeat(np.arange(gwp.size), hi - lo)
    h = owner[concat_ranges(lo, hi)]
    close = np.abs(wrap(th[h] - th[g])).max(axis=1) < eps if g.size else np.zeros(0, dtype=bool)
    return g[close], h[close]


def physical_labels(candidates, state: np.ndarray, n_states: int, eps_cont: float) -> np.ndarray:
    """Physical label of every continuity state (module docstring), (n_states,) int64.

    Args:
        candidates: the states' candidates; only ``q`` (M, D) [rad], ``waypoint`` (M,) non-decreasing,
            ``branch`` (M,) and ``spin`` (M,) are read (any object with these arrays).
        state: (M,) continuity state of each candidate, in 0..n_states-1, every state present.
        n_states: number of continuity states.
        eps_cont: continuity threshold [rad], 0 < eps_cont < π.

    Raises:
        PlanningError: bad shapes or threshold, a state without candidates, or two candidates with the
            same waypoint, spin and branch that are not 2π twins.
    """
    where = f"{WHERE}.physical_labels"
    q = np.asarray(candidates.q, dtype=float)
    wp = np.asarray(candidates.waypoint, dtype=np.int64)
    br = np.asarray(candidates.branch, dtype=np.int64)
    sp = np.asarray(candidates.spin, dtype=np.int64)
    st = np.asarray(state, dtype=np.int64)
    m = q.shape[0]
    if q.ndim != 2 or any(a.shape != (m,) for a in (wp, br, sp, st)):
        raise PlanningError(f"{where}: q must be (M, D) and waypoint, branch, spin, state (M,)")
    if not 0 < eps_cont < np.pi:
        raise PlanningError(f"{where}: eps_cont must lie in (0, π) [rad], got {eps_cont}")
    if m == 0:
        if n_states:
            raise PlanningError(f"{where}: {n_states} states but no candidates")
        return np.zeros(0, dtype=np.int64)
    if np.any(np.diff(wp) < 0) or st.min() < 0 or st.max() >= n_states:
        raise PlanningError(f"{where}: waypoint must be non-decreasing and state in [0, {n_states})")
    n_sp, n_br = int(sp.max()) + 1, int(br.max()) + 1
    if sp.min() < 0 or br.min() < 0:
        raise PlanningError(f"{where}: spin and branch must be >= 0")
    _, first, grp = np.unique((wp * n_sp + sp) * n_br + br, return_index=True, return_inverse=True)
    grp = grp.ravel()
    off = np.abs(wrap(q - q[first[grp]])).max(axis=1)
    if off.max() > TWIN_TOL:
        a = int(np.argmax(off))
        raise PlanningError(
            f"{where}: candidates {int(first[grp[a]])} and {a} of waypoint {int(wp[a])} share spin "
            f"{int(sp[a])} and branch {int(br[a])} but differ by {off[a]:.3g} rad modulo 2π (not twins)"
        )
    present, head = np.unique(st, return_index=True)  # head: first candidate of each state
    if present.size != n_states:
        raise PlanningError(f"{where}: {n_states - present.size} of the {n_states} states have no candidate")
    g, h = _wrapped_pairs(wp[first], wrap(q[first]), float(eps_cont))
    u = np.concatenate((g, grp))
    v = np.concatenate((h, grp[head[st]]))  # each candidate joined to its state's first candidate
    comp = _components(first.size, u, v)[grp[head]]  # (n_states,) component of each state
    uniq, pos, inv = np.unique(comp, return_index=True, return_inverse=True)
    rank = np.empty(uniq.size, dtype=np.int64)
    rank[np.argsort(pos, kind="stable")] = np.arange(uniq.size)
    return rank[inv.ravel()]


def physical_state_sets(
    waypoint: np.ndarray, state: np.ndarray, label: np.ndarray, n: int
) -> list[np.ndarray]:
    """Per waypoint (n), the distinct physical labels ``label[state]`` present (sorted int64 arrays)."""
    wp = np.asarray(waypoint, dtype=np.int64)
    pl = np.asarray(label, dtype=np.int64)[np.asarray(state, dtype=np.int64)]
    if wp.size == 0:
        return [np.zeros(0, dtype=np.int64) for _ in range(n)]
    span = int(pl.max()) + 1
    key = np.unique(wp * span + pl)
    sets = np.split(key % span, np.searchsorted(key // span, np.arange(1, n)))
    freeze(*sets)
    return sets


# ----------------------------------------------------------------------------------------------------------
# Counting distinct physical lists among the optimal ones
# ----------------------------------------------------------------------------------------------------------


def _part_count(first, last, layer, phys, m: int) -> int:
    """Distinct merged physical-label lists over the layered DAG of one part's on-list runs.

    first, last, layer (1..m), phys: per run of the part with ``run_layer > 0``.
    """
    by_layer = [np.zeros(0, dtype=np.int64)] + [np.flatnonzero(layer == k) for k in range(1, m + 1)]
    fl = [first[ix] for ix in by_layer]
    ll = [last[ix] for ix in by_layer]
    pl = [phys[ix] for ix in by_layer]

    def expand(seed: dict[int, np.ndarray], p: int):
        """ε-closure (twin steps) of a seed {layer: positions in that layer} of label p, and its exits.

        Returns (key, min layer, accepting, exits {label: seed}).
        """
        closed: dict[int, np.ndarray] = {}
        exits: dict[int, dict[int, list]] = {}
        k = min(seed)
        carry = np.zeros(0, dtype=np.int64)
        while k <= m:
            cur = np.union1d(seed.get(k, np.zeros(0, dtype=np.int64)), carry)
            carry = np.zeros(0, dtype=np.int64)
            if cur.size:
                closed[k] = cur
                if k < m:
                    lam = np.sort(ll[k][cur])
                    f1, l1 = fl[k + 1], ll[k + 1]
                    j = np.searchsorted(lam, f1 - 1, side="left")
                    ok = j < lam.size
                    # some r of cur has first(r2) - 1 <= last(r) < last(r2)
                    ok[ok] = lam[j[ok]] <= l1[ok] - 1
                    nxt = np.flatnonzero(ok)
                    same = pl[k + 1][nxt] == p
                    carry = nxt[same]
                    for q_, pos in zip(pl[k + 1][nxt[~same]].tolist(), nxt[~same].tolist(), strict=True):
                        exits.setdefault(q_, {}).setdefault(k + 1, []).append(pos)
            elif k > max(seed):
                break
            k += 1
        key = (p, tuple((kk, tuple(v.tolist())) for kk, v in sorted(closed.items())))
        seeds = {q_: {kk: np.array(v, dtype=np.int64) for kk, v in d.items()} for q_, d in exits.items()}
        return key, min(closed), m in closed, seeds

    words: dict[tuple, int] = {}
    info: dict[tuple, tuple] = {}
    bucket: list[set] = [set() for _ in range(m + 2)]

    def add(seed: dict[int, np.ndarray], p: int, count: int) -> None:
        key, kmin, acc, seeds = expand(seed, p)
        if key not in info:
            info[key] = (acc, seeds)
            bucket[kmin].add(key)
        words[key] = words.get(key, 0) + count

    for p in np.unique(pl[1]).tolist():
        add({1: np.flatnonzero(pl[1] == p)}, p, 1)
    total = 0
    for k in range(1, m + 1):  # an automaton state's successors start in later layers
        for key in sorted(bucket[k]):
            acc, seeds = info[key]
            c = words[key]
            if acc:
                total += c
            for q_, seed in seeds.items():
                add(seed, q_, c)
    return total


def count_physical_optimal(solution, label: np.ndarray) -> tuple[int, ...]:
    """Distinct physical branch lists among ``solution``'s optimal lists, per reachable part.

    Args:
        solution: ``solve_tntp`` result on the continuity states (:class:`~pipeline.planning.tntp.Solution`).
        label: physical label of each state label used by ``solution`` (indexable by ``run_label``).

    Returns:
        One count per part of ``solution.parts`` (their product is ``num_optimal_physical``).
    """
    lab = np.asarray(label, dtype=np.int64)
    rl = np.asarray(solution.run_label, dtype=np.int64)
    phys = lab[rl] if rl.size else rl
    first = np.asarray(solution.run_first, dtype=np.int64)
    last = np.asarray(solution.run_last, dtype=np.int64)
    layer = np.asarray(solution.run_layer, dtype=np.int64)
    out = []
    for part, sw in zip(solution.parts, solution.part_switches, strict=True):
        sel = (layer > 0) & (first >= part.start) & (first < part.stop)
        out.append(_part_count(first[sel], last[sel], layer[sel], phys[sel], int(sw) + 1))
    return tuple(out)


def physical_branches(states, solution, eps_cont: float) -> PhysicalBranches:
    """Physical labels, state sets and ``num_optimal_physical`` of one seam.

    Args:
        states: the seam's :class:`~pipeline.planning.states.States` (``candidates``, ``state``,
            ``n_states`` are read).
        solution: ``solve_tntp(states.state_sets())``.
        eps_cont: the planner's continuity threshold [rad] (``planner.eps_cont``).

    Returns:
        The :class:`PhysicalBranches`.
    """
    c = states.candidates
    label = physical_labels(c, states.state, int(states.n_states), eps_cont)
    freeze(label)
    parts = count_physical_optimal(solution, label)
    num = 1
    for x in parts:
        num *= x
    return PhysicalBranches(
        label=label,
        n_physical=int(label.max()) + 1 if label.size else 0,
        state_sets=tuple(physical_state_sets(c.waypoint, states.state, label, int(c.n_waypoints))),
        num_optimal=num if parts else 0,
        part_num_optimal=parts,
    )


__all__ = [
    "TWIN_TOL",
    "PhysicalBranches",
    "count_physical_optimal",
    "physical_branches",
    "physical_labels",
    "physical_state_sets",
    "wrap",
]
