"""Weld sequencing: the order of the seams, and which variant of each, for the least cycle time.

A seam can be welded in several *variants* (forward or reversed; a loop also from another start);
each variant has a weld time (its own plan's estimate) and a first and a last arm configuration, so
moving through the air between two variants, or from and to home, has a time too. Choosing the order
of the seams and one variant of each so that the total (home → first start, every weld, every move
between seams, last end → home) is least is a *generalised* asymmetric travelling-salesman problem
(one node per variant, one cluster per seam, a depot at home). :class:`OrderProblem` holds it as
plain arrays; nothing here knows robots or seams.

* :func:`solve_order` with a fixed seam order (``order=``): the best variant of each seam by dynamic
  programming along the order (exact, O(n V²)).
* Free order, n <= :data:`ORDER_EXACT_MAX` seams: exact dynamic programming over (set of welded seams,
  last variant) (Held–Karp over clusters, O(2^n V²)).
* Beyond: a deterministic local search (no time limit, no randomness): nearest-neighbour and the
  index order as starts, then 2-opt segment reversals, or-opt block moves (1 to 3 seams) and exact
  re-ordering of sliding windows of :data:`WINDOW` seams, every candidate order scored with its best
  variants (the exact fixed-order DP), until no move improves. It is never worse than the index order
  with its best variants (one of its starts).

Ties are broken by the lowest index: the same problem always gives the same answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly

WHERE = "pipeline.planning.order"

ORDER_EXACT_MAX = 12
"""Most seams ordered exactly (dynamic programming over subsets); more use the local search. Measured on
this machine kind (2 cores, ``benchmarks/bench_order.py``): 10 seams x 8 variants 35 ms, 12 x 8 143 ms,
14 x 2 0.4 s (the memory and time double with every seam)."""

WINDOW = 9
"""Seams re-ordered exactly at a time by the local search beyond :data:`ORDER_EXACT_MAX`."""

_EPS = 1e-12  # relative improvement a local-search move must make (no cycling on rounding)


@dataclass(frozen=True, eq=False)
class OrderProblem:
    """A weld-sequencing instance: n seams, V variants in all.

    Attributes:
        group: (V,) seam index of each variant, in [0, n); every seam has at least one variant.
        weld: (V,) weld time of each variant [s] (its plan's estimate: tracks, ramps, reconfigurations).
        air: (V, V) time from the end of variant u to the start of variant v [s] (row u, column v).
        home_in: (V,) time from home to the start of each variant [s].
        home_out: (V,) time from the end of each variant back home [s].
    """

    group: np.ndarray
    weld: np.ndarray
    air: np.ndarray
    home_in: np.ndarray
    home_out: np.ndarray

    def __post_init__(self) -> None:
        g = np.asarray(self.group)
        if g.ndim != 1 or g.size == 0 or not np.issubdtype(g.dtype, np.integer) or g.min() < 0:
            raise PlanningError(f"{WHERE}.OrderProblem: group must be a non-empty 1-D array of seam indices")
        n, v = int(g.max()) + 1, g.size
        if np.unique(g).size != n:
            raise PlanningError(f"{WHERE}.OrderProblem: every seam 0..{n - 1} needs a variant")
        object.__setattr__(self, "group", readonly(g.astype(np.int64)))
        for name, shape in (("weld", (v,)), ("air", (v, v)), ("home_in", (v,)), ("home_out", (v,))):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != shape or np.any(np.isnan(a)) or np.any(a < 0):
                raise PlanningError(f"{WHERE}.OrderProblem.{name} must be {shape} times >= 0 [s]")
            object.__setattr__(self, name, readonly(a))

    @property
    def n_seams(self) -> int:
        """n, the number of seams."""
        return int(self.group.max()) + 1

    def variants_of(self, seam: int) -> np.ndarray:
        """Variant indices of ``seam`` (ascending)."""
        return np.flatnonzero(self.group == seam)


@dataclass(frozen=True)
class OrderSolution:
    """A weld sequence.

    Attributes:
        variants: chosen variant per position (index into the problem's variants).
        seams: seam per position (``group`` of ``variants``).
        cost: total time home to home [s].
        air: the part of ``cost`` in the air (from home, between seams, back home) [s].
        method: ``fixed`` (given order, best variants), ``exact`` (DP over subsets) or ``local`` (search).
    """

    variants: tuple[int, ...]
    seams: tuple[int, ...]
    cost: float
    air: float
    method: str


def tour_cost(problem: OrderProblem, variants: Sequence[int]) -> tuple[float, float]:
    """(total, air) time [s] of welding ``variants`` in this order, home to home."""
    v = np.asarray(variants, dtype=np.int64)
    air = float(problem.home_in[v[0]] + problem.air[v[:-1], v[1:]].sum() + problem.home_out[v[-1]])
    return air + float(problem.weld[v].sum()), air


def _solution(problem: OrderProblem, variants, method: str) -> OrderSolution:
    v = tuple(int(x) for x in variants)
    cost, air = tour_cost(problem, v)
    return OrderSolution(v, tuple(int(problem.group[x]) for x in v), cost, air, method)


class _Chain:
    """Best variants along fixed seam orders (exact DP), with the per-seam arrays cached."""

    def __init__(self, problem: OrderProblem, first: np.ndarray, last: np.ndarray) -> None:
        self.p = problem
        self.groups = [problem.variants_of(s) for s in range(problem.n_seams)]
        self.weld = [problem.weld[g] for g in self.groups]
        self.first = [first[g] for g in self.groups]
        self.last = [last[g] for g in self.groups]
        self._blocks: dict[tuple[int, int], np.ndarray] = {}

    def block(self, s: int, t: int) -> np.ndarray:
        """Air times (|variants of s|, |variants of t|) from the ends of s to the starts of t."""
        key = (s, t)
        b = self._blocks.get(key)
        if b is None:
            b = self._blocks[key] = self.p.air[np.ix_(self.groups[s], self.groups[t])]
        return b

    def cost(self, order: Sequence[int]) -> float:
        """Least total time of ``order`` over its variants."""
        f = self.first[order[0]] + self.weld[order[0]]
        for s, t in zip(order[:-1], order[1:], strict=True):
            f = (f[:, None] + self.block(s, t)).min(axis=0) + self.weld[t]
        return float((f + self.last[order[-1]]).min())

    def variants(self, order: Sequence[int]) -> list[int]:
        """The best variant of each seam of ``order`` (ties: the lowest index)."""
        f = self.first[order[0]] + self.weld[order[0]]
        back = []
        for s, t in zip(order[:-1], order[1:], strict=True):
            tot = f[:, None] + self.block(s, t)  # (|s|, |t|)
            arg = np.argmin(tot, axis=0)
            back.append(arg)
            f = tot[arg, np.arange(arg.size)] + self.weld[t]
        k = int(np.argmin(f + self.last[order[-1]]))
        picks = [k]
        for arg in reversed(back):
            k = int(arg[k])
            picks.append(k)
        picks.reverse()
        return [int(self.groups[s][k]) for s, k in zip(order, picks, strict=True)]


def best_variants(problem: OrderProblem, order: Sequence[int]) -> OrderSolution:
    """The seams in ``order`` (each seam index once), each in its best variant (exact)."""
    order = [int(s) for s in order]
    if sorted(order) != list(range(problem.n_seams)):
        raise PlanningError(
            f"{WHERE}.best_variants: order must list every seam 0..{problem.n_seams - 1} once"
        )
    return _solution(problem, _Chain(problem, problem.home_in, problem.home_out).variants(order), "fixed")


def _exact(problem: OrderProblem, first: np.ndarray, last: np.ndarray) -> list[int]:
    """Exact least-cost variant sequence over all orders: DP over (seams welded, last variant)."""
    g, n, V = problem.group, problem.n_seams, problem.group.size
    bit = (1 << g).astype(np.int64)
    F = np.full((1 << n, V), np.inf)
    P = np.full((1 << n, V), -1, dtype=np.int64)
    F[bit, np.arange(V)] = first + problem.weld
    for mask in range(1, 1 << n):
        row = F[mask]
        live = np.flatnonzero(np.isfinite(row))
        if live.size == 0:
            continue
        out = np.flatnonzero((bit & mask) == 0)
        if out.size == 0:
            continue
        tot = row[live, None] + problem.air[np.ix_(live, out)]
        arg = np.argmin(tot, axis=0)  # ties: the lowest predecessor index
        val = tot[arg, np.arange(out.size)] + problem.weld[out]
        nm = mask | bit[out]
        better = val < F[nm, out]  # strict: the first (lowest) mask to reach a value keeps it
        F[nm[better], out[better]] = val[better]
        P[nm[better], out[better]] = live[arg[better]]
    full = (1 << n) - 1
    if not np.isfinite(F[full] + last).any():  # no tour of finite cost: the index order's best variants
        return _Chain(problem, first, last).variants(list(range(n)))
    v = int(np.argmin(F[full] + last))
    seq = [v]
    mask = full
    while P[mask, v] >= 0:
        mask, v = mask ^ int(bit[v]), int(P[mask, v])
        seq.append(v)
    seq.reverse()
    return seq


def _local(problem: OrderProblem, first: np.ndarray, last: np.ndarray, starts: list[list[int]]) -> list[int]:
    """Local search over seam orders (see the module doc); returns the best variant sequence found."""
    n = problem.n_seams
    chain = _Chain(problem, first, last)
    score = chain.cost

    best_order, best_cost = None, np.inf
    for start in starts:
        order, cost = list(start), score(start)
        improved = True
        while improved:
            improved = False
            moves: list[list[int]] = []
            for i in range(n - 1):  # 2-opt: reverse order[i..j]
                for j in range(i + 1, n):
                    moves.append(order[:i] + order[i : j + 1][::-1] + order[j + 1 :])
            for length in (1, 2, 3):  # or-opt: move a block of 1-3 seams elsewhere
                for i in range(n - length + 1):
                    block, rest = order[i : i + length], order[:i] + order[i + length :]
                    for j in range(len(rest) + 1):
                        if j != i:
                            moves.append(rest[:j] + block + rest[j:])
            for cand in moves:
                c = score(cand)
                if c < cost * (1 - _EPS):
                    order, cost, improved = cand, c, True
            w = min(WINDOW, n)
            for i in range(n - w + 1):  # exact re-ordering of a window, the variants around it fixed
                v_all = chain.variants(order)
                inside = order[i : i + w]
                sub_v = np.concatenate([problem.variants_of(s) for s in inside])
                remap = {s: k for k, s in enumerate(inside)}
                sub = OrderProblem(
                    np.array([remap[int(problem.group[x])] for x in sub_v]),
                    problem.weld[sub_v],
                    problem.air[np.ix_(sub_v, sub_v)],
                    (first if i == 0 else problem.air[v_all[i - 1]])[sub_v],
                    (last if i + w == n else problem.air[:, v_all[i + w]])[sub_v],
                )
                seq = _exact(sub, sub.home_in, sub.home_out)
                cand = order[:i] + [inside[int(sub.group[x])] for x in seq] + order[i + w :]
                c = score(cand)
                if c < cost * (1 - _EPS):
                    order, cost, improved = cand, c, True
        if cost < best_cost * (1 - _EPS) or best_order is None:
            best_order, best_cost = order, cost
    return chain.variants(best_order)


def _nearest_neighbour(problem: OrderProblem) -> list[int]:
    """Seam order of the greedy tour from home: always the cheapest next variant (air + weld)."""
    left = set(range(problem.n_seams))
    order: list[int] = []
    cost = problem.home_in + problem.weld
    while left:
        open_v = np.flatnonzero(np.isin(problem.group, list(left)))
        v = int(open_v[np.argmin(cost[open_v])])
        s = int(problem.group[v])
        order.append(s)
        left.discard(s)
        cost = problem.air[v] + problem.weld
    return order


def solve_order(
    problem: OrderProblem, order: Sequence[int] | None = None, *, exact_max: int = ORDER_EXACT_MAX
) -> OrderSolution:
    """The least-cost weld sequence of ``problem``.

    Args:
        problem: the instance.
        order: a fixed seam order (every seam once): only the variants are chosen; None: free order.
        exact_max: most seams solved exactly when the order is free (more: the local search).

    Returns:
        The sequence, its total and air time and the method that found it.
    """
    if order is not None:
        return best_variants(problem, order)
    if problem.n_seams <= exact_max:
        return _solution(problem, _exact(problem, problem.home_in, problem.home_out), "exact")
    starts = [_nearest_neighbour(problem), list(range(problem.n_seams))]
    return _solution(problem, _local(problem, problem.home_in, problem.home_out, starts), "local")


__all__ = [
    "ORDER_EXACT_MAX",
    "WINDOW",
    "OrderProblem",
    "OrderSolution",
    "best_variants",
    "solve_order",
    "tour_cost",
]
