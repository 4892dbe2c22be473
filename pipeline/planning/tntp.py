"""Paper §IV: fewest reconfigurations along a seam (TNTP) and the exact count of optimal sequences.

Abstract problem (no robot here): ``state_sets[i]`` holds the integer continuity-state labels present at
waypoint i (empty = unreachable). The same label at consecutive waypoints means continuing without a
reconfiguration; a sequence costs one switch for every i where label(i) != label(i+1), and one more for
every unreachable gap between reachable parts (the torch must leave the seam there).

Structure used (and proved in the docstring of :func:`_levels`). A *run* is a maximal stretch
[first, last] of consecutive waypoints where a label is present; a label that vanishes and comes back is
a new run. A per-waypoint sequence compresses to a list of runs r_1..r_k. Inside one reachable part
[p, q] the lists with the fewest runs are exactly the shortest paths from a run with first == p to a run
with last == q in the DAG with edges r -> r' iff first(r') <= last(r) + 1 and last(r') > last(r). They
are found layer by layer: layer k holds the runs that can be the k-th run of a minimal list, and
reach(k) (the furthest waypoint covered by k runs) is the classic greedy interval cover. Counting the
shortest paths layer by layer gives the exact number of optimal lists (Python ints when int64 could
overflow); they are enumerated lazily by walking the layers backwards.

Switch points that differ only inside the overlap of two runs give the same list (paper Fig. 3): the
count is over lists of runs, not over per-waypoint sequences. In every minimal list each run can be
kept until its last waypoint (lasts strictly increase), which is the paper's greedy rule.

The candidate level (beyond the paper) lives beside this module: the second cost in
:mod:`pipeline.planning.cost`, the baselines in :mod:`pipeline.planning.baselines`. The stable public
import for outside tools is ``from pipeline.tntp import solve_tntp`` (:mod:`pipeline.tntp`).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly
from pipeline.planning.runs import I64_SAFE, Runs, build_runs, flatten_state_sets

WHERE = "pipeline.planning.tntp"

# ----------------------------------------------------------------------------------------------------------
# Layered DP over runs
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Levels:
    """Layer structure of the minimal-list DAG (see :func:`_levels`). R runs, G = sum of layers over parts.

    Positions sort the runs by (global layer, last); runs beyond the last layer of their part go last.
    """

    layer: np.ndarray  # (R,) by run: 0-based layer inside its part, -1 if it can never be in a minimal list
    member: np.ndarray  # (R,) by run: the run really can be the (layer+1)-th run of a minimal prefix
    part_layers: np.ndarray  # (P,) m_P: runs in a minimal list of the part (= switches + 1)
    part_offset: np.ndarray  # (P,) global index of the part's first layer
    pos_run: np.ndarray  # (R,) run at each position
    pos_key: np.ndarray  # (R,) sorted keys global_layer * (N + 1) + last
    lo: np.ndarray  # (R,) by position: predecessors are positions lo:hi (previous layer of the part)
    hi: np.ndarray  # (R,)
    block: np.ndarray  # (G + 1,) positions of global layer g are block[g]:block[g+1]


def _levels(first, last, part, part_first, part_last, n: int) -> _Levels:
    """Layers of the minimal-run-list DAG of every part, fully vectorised.

    Per part [p, q]: reach(0) = p - 1 and reach(k) = max{last(r) : first(r) <= reach(k-1) + 1}, the
    furthest waypoint k runs can cover (greedy interval cover; it grows strictly because the run covering
    reach(k-1) + 1 qualifies), m = min{k : reach(k) = q}. lev(r) = min{k : first(r) <= reach(k-1) + 1}.

    Facts (edges r -> r' iff first(r') <= last(r) + 1 < last(r') + 1, see the module docstring):
    (a) dist(r) >= lev(r) (k - 1 runs cover at most reach(k-1)). (b) If dist(r) > lev(r) = k then the run
    s* attaining reach(k-1) has last(s*) >= last(r) (else s* -> r is an edge and dist(r) <= k); such an
    r is on no minimal list (from s* one can jump to the first later run of the list that ends after s*,
    saving a run) and last(r) <= reach(k-1). (c) So a run r with lev(r) = k >= 2 has dist(r) = k
    ("member") iff some run s with lev(s) = k - 1 ends in [first(r) - 1, last(r) - 1]: a non-member s
    of layer k - 1 ends at or before reach(k-2) < first(r) - 1 and never falls in that window. The
    shortest-path counts of layer k are therefore window sums over layer k - 1 (non-members count 0).

    Complexity: O(R log R) vectorised, plus a scalar loop of sum_P m_P <= N steps for the reach chain.
    """
    n_runs = first.size
    G = np.full(n, -1, dtype=np.int64)
    if n_runs:
        np.maximum.at(G, first, last)
    G = np.maximum.accumulate(G).tolist() if n else []
    thr: list[int] = []  # reach(k-1) + 1 for every layer of every part, increasing
    offs, ms = [], []
    for p, q in zip(part_first.tolist(), part_last.tolist(), strict=True):
        offs.append(len(thr))
        x = p - 1
        while x < q:
            thr.append(x + 1)
            x = G[x + 1]
        ms.append(len(thr) - offs[-1])
    thr_a = np.array(thr, dtype=np.int64)
    offs_a = np.array(offs, dtype=np.int64)
    ms_a = np.array(ms, dtype=np.int64)
    n_layers = thr_a.size
    g = np.searchsorted(thr_a, first, side="left")  # global layer of each run
    k = g - offs_a[part] if n_runs else g
    valid = k < ms_a[part] if n_runs else np.zeros(0, dtype=bool)
    g = np.where(valid, g, n_layers)
    stride = n + 1
    key = g * stride + last
    pos_run = np.argsort(key, kind="stable")
    pos_key = key[pos_run]
    pa, pb, pk, pv = first[pos_run], last[pos_run], k[pos_run], valid[pos_run]
    prev = (g[pos_run] - 1) * stride
    lo = np.searchsorted(pos_key, prev + pa - 1, side="left")
    hi = np.searchsorted(pos_key, prev + pb - 1, side="right")
    inner = pv & (pk > 0)
    member_pos = (pv & (pk == 0)) | (inner & (hi > lo))
    lo = np.where(inner & member_pos, lo, 0)
    hi = np.where(inner & member_pos, hi, 0)
    member = np.empty(n_runs, dtype=bool)
    member[pos_run] = member_pos
    block = np.searchsorted(pos_key, np.arange(n_layers + 1, dtype=np.int64) * stride, side="left")
    return _Levels(
        layer=np.where(valid, k, -1),
        member=member,
        part_layers=ms_a,
        part_offset=offs_a,
        pos_run=pos_run,
        pos_key=pos_key,
        lo=lo,
        hi=hi,
        block=block,
    )


def _count_paths(lv: _Levels, n: int, part_last: np.ndarray) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Shortest-path counts per position (exact: int64 while safe, then Python ints) and each part's ends.

    Returns:
        counts (R,) by position, and per part (e0, e1): its minimal lists end at positions e0:e1.
    """
    n_parts = part_last.size
    counts = np.zeros(lv.pos_run.size, dtype=np.int64)
    first_layer = set(lv.part_offset.tolist())
    for g in first_layer:
        b0, b1 = int(lv.block[g]), int(lv.block[g + 1])
        counts[b0:b1] = 1
    blk = lv.block.tolist()
    total = {g: blk[g + 1] - blk[g] for g in first_layer}
    for g in range(len(blk) - 1):
        if g in first_layer:
            continue
        b0, b1, c0 = blk[g], blk[g + 1], blk[g - 1]
        if counts.dtype != object and (b1 - b0) * total[g - 1] >= I64_SAFE:
            counts = counts.astype(object)
        cum = np.concatenate((np.zeros(1, dtype=counts.dtype), np.cumsum(counts[c0:b0])))
        total[g - 1] = cum[-1]
        # non-members have lo = hi = 0 -> both clip to 0 -> count 0
        counts[b0:b1] = cum[np.maximum(lv.hi[b0:b1] - c0, 0)] - cum[np.maximum(lv.lo[b0:b1] - c0, 0)]
        total[g] = int(counts[b0:b1].sum()) if b1 > b0 else 0
    ends = []
    stride = n + 1
    last = lv.pos_key % stride
    for pp in range(n_parts):
        g = int(lv.part_offset[pp] + lv.part_layers[pp] - 1)
        b0, b1 = blk[g], blk[g + 1]
        q = int(part_last[pp])
        e0 = b0 + int(np.searchsorted(last[b0:b1], q, side="left"))
        ends.append((e0, b1))
    return counts, ends


def _iter_part_runs(lv: _Levels, cache: dict, end: tuple[int, int], m: int) -> Iterator[tuple[int, ...]]:
    """Lazily yield the minimal run lists (first to last) of one part by walking the layers backwards."""
    if "lists" not in cache:
        cache["lists"] = (lv.pos_run.tolist(), lv.lo.tolist(), lv.hi.tolist())
    run, lo, hi = cache["lists"]
    stack = [(m, iter(range(*end)))]
    path: list[int] = []  # runs from the last one backwards
    while stack:
        k, it = stack[-1]
        j = next(it, None)
        if j is None:
            stack.pop()
            if stack:
                path.pop()
            continue
        path.append(run[j])
        if k == 1:
            yield tuple(reversed(path))
            path.pop()
        else:
            stack.append((k - 1, iter(range(lo[j], hi[j]))))


def _lazy_product(factories: list[Callable[[], Iterator]]) -> Iterator[tuple]:
    """Like itertools.product but never materialises its factors (each factor is re-created per use)."""
    n = len(factories)
    if n == 0:
        yield ()
        return
    iters = [factories[0]()]
    cur: list = []
    sentinel = object()
    while iters:
        lvl = len(iters) - 1
        v = next(iters[lvl], sentinel)
        if v is sentinel:
            iters.pop()
            if cur:
                cur.pop()
            continue
        if lvl == n - 1:
            yield (*cur, v)
        else:
            cur.append(v)
            iters.append(factories[lvl + 1]())


# ----------------------------------------------------------------------------------------------------------
# Solution
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Solution:
    """Fewest reconfigurations for one seam (abstract TNTP), with the exact number of optimal lists.

    An *optimal list* is one list of runs per reachable part (a run = a maximal stretch of consecutive
    waypoints carrying one label, see the module docstring). When every label is one run (as
    ``pipeline.planning.states`` produces) a list of runs reads as a list of state labels.

    Attributes:
        num_waypoints: N.
        reconfigurations: minimal number of state switches plus one per unreachable gap between
            reachable parts (leading/trailing unreachable waypoints are not gaps).
        switches: minimal number of state switches alone (sum of ``part_switches``).
        gaps: number of unreachable gaps between reachable parts (= number of parts - 1, or 0).
        num_optimal: exact number of optimal lists (product of ``part_num_optimal``); 0 when no waypoint
            is reachable.
        sequence: (N,) one optimal state label per waypoint, ``None`` where unreachable. It follows the
            first list yielded by :meth:`iter_optimal` with the paper's greedy rule: each state is kept
            until its last waypoint, then the next one is taken.
        parts: reachable parts as ``range(first, stop)`` of waypoint indices, in order.
        unreachable: unreachable stretches as ``range(first, stop)``, in order (including leading and
            trailing ones).
        part_switches: minimal switches per part.
        part_num_optimal: number of optimal lists per part.
        chosen_runs: per part, the run ids (into ``run_*``) of ``sequence``.
        run_label: (R,) label of each run.
        run_first: (R,) first waypoint of each run (non-decreasing).
        run_last: (R,) last waypoint of each run (inclusive).
        run_layer: (R,) 1-based position of the run in the optimal lists that contain it; 0 if no optimal
            list uses it (a state that is never worth visiting).
    """

    num_waypoints: int
    reconfigurations: int
    switches: int
    gaps: int
    num_optimal: int
    sequence: tuple[int | None, ...]
    parts: tuple[range, ...]
    unreachable: tuple[range, ...]
    part_switches: tuple[int, ...]
    part_num_optimal: tuple[int, ...]
    chosen_runs: tuple[tuple[int, ...], ...]
    run_label: np.ndarray
    run_first: np.ndarray
    run_last: np.ndarray
    run_layer: np.ndarray
    _levels: _Levels | None = field(default=None, repr=False)
    _ends: tuple = field(default=(), repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        for name in ("run_label", "run_first", "run_last", "run_layer"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    def iter_optimal_runs(self) -> Iterator[tuple[tuple[int, ...], ...]]:
        """Lazily yield every optimal list as a tuple (one entry per part) of tuples of run ids.

        Exactly ``num_optimal`` items, all distinct, in a fixed order (the first one is ``chosen_runs``).
        Memory O(R) once (the layer tables as lists) plus O(list length); time O(list length) per item
        amortised. Nothing is yielded when no waypoint is reachable.
        """
        if not self.parts:
            return
        lv, cache = self._levels, self._cache
        ms = [s + 1 for s in self.part_switches]
        factories = [
            lambda e=e, m=m: _iter_part_runs(lv, cache, e, m) for e, m in zip(self._ends, ms, strict=True)
        ]
        yield from _lazy_product(factories)

    def iter_optimal(self) -> Iterator[tuple[tuple[int, ...], ...]]:
        """Lazily yield every optimal list as a tuple (one entry per part) of tuples of state labels.

        Same order and count as :meth:`iter_optimal_runs`. If a label comes back within a part after
        vanishing (never the case with ``pipeline.planning.states``), two different run lists can
        read the same here; use :meth:`iter_optimal_runs` to tell them apart.
        """
        lab = self.run_label.tolist()
        for item in self.iter_optimal_runs():
            yield tuple(tuple(lab[r] for r in part) for part in item)


def _ranges_of(mask: np.ndarray) -> tuple[range, ...]:
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()
    return tuple(range(s, e) for s, e in zip(starts, stops, strict=True))


def _on_minimal_lists(runs: Runs, fwd: _Levels) -> np.ndarray:
    """(R,) 1-based position of each run in the minimal lists that contain it, 0 if none.

    A run is on a minimal list iff it is a member forwards and backwards (time reversed) and its two
    layer numbers add up to the part's list length (shortest-path criterion d_s + d_t - 1 = m).
    """
    n = runs.num_waypoints
    P = runs.part_first.size
    bwd = _levels(
        n - 1 - runs.last,
        n - 1 - runs.first,
        P - 1 - runs.part,
        n - 1 - runs.part_last[::-1],
        n - 1 - runs.part_first[::-1],
        n,
    )
    m = fwd.part_layers[runs.part]
    on = fwd.member & bwd.member & (fwd.layer + bwd.layer + 1 == m)
    return np.where(on, fwd.layer + 1, 0)


def solve_runs(runs: Runs) -> Solution:
    """The DP on already-built runs (:func:`~pipeline.planning.runs.build_runs`)."""
    n = runs.num_waypoints
    n_parts = runs.part_first.size
    lv = _levels(runs.first, runs.last, runs.part, runs.part_first, runs.part_last, n)
    counts, ends = _count_paths(lv, n, runs.part_last)
    run_layer = _on_minimal_lists(runs, lv)
    seq = np.zeros(n, dtype=np.int64)
    chosen, part_count = [], []
    for pp in range(n_parts):
        e0, e1 = ends[pp]
        part_count.append(sum(int(c) for c in counts[e0:e1].tolist()))
        j = e0
        path = [int(lv.pos_run[j])]
        for _ in range(int(lv.part_layers[pp]) - 1):
            j = int(lv.lo[j])
            path.append(int(lv.pos_run[j]))
        path.reverse()
        chosen.append(tuple(path))
        lasts = runs.last[path]
        lens = np.diff(np.concatenate(([runs.part_first[pp] - 1], lasts)))
        seq[runs.part_first[pp] : lasts[-1] + 1] = np.repeat(runs.label[path], lens)
    reach = runs.states_per_waypoint > 0
    sequence = seq.tolist()
    for i in np.flatnonzero(~reach).tolist():
        sequence[i] = None
    part_switches = tuple(int(m) - 1 for m in lv.part_layers.tolist())
    gaps = max(n_parts - 1, 0)
    num = 1
    for c in part_count:
        num *= c
    return Solution(
        num_waypoints=n,
        reconfigurations=sum(part_switches) + gaps,
        switches=sum(part_switches),
        gaps=gaps,
        num_optimal=num if n_parts else 0,
        sequence=tuple(sequence),
        parts=_ranges_of(reach),
        unreachable=_ranges_of(~reach),
        part_switches=part_switches,
        part_num_optimal=tuple(part_count),
        chosen_runs=tuple(chosen),
        run_label=runs.label,
        run_first=runs.first,
        run_last=runs.last,
        run_layer=run_layer,
        _levels=lv,
        _ends=tuple(ends),
    )


def solve_tntp(state_sets: Sequence) -> Solution:
    """Minimal reconfigurations over per-waypoint state sets (paper §IV), with the exact optimal count.

    Args:
        state_sets: N collections (set, list, tuple or 1-D int array) of integer state labels present
            at each waypoint; empty = unreachable. Per-waypoint numpy arrays (``States.state_sets()``)
            take the fast path; Python containers cost an extra element-by-element type check.

    Returns:
        The :class:`Solution`.

    Raises:
        PlanningError: a label is not an integer or a set is not a collection.

    Complexity: O(K log K) for K = total labels (one sort), plus O(R log R) and a few numpy calls per
    layer (layers = longest minimal list, <= N). The optimal lists are never materialised.
    """
    where = f"{WHERE}.solve_tntp"
    wp, st, n, sizes = flatten_state_sets(state_sets, where)
    dedupe = not all(isinstance(s, (set, frozenset)) for s in state_sets)
    runs = build_runs(wp, st, n, elements=False, dedupe=dedupe, where=where, counts=sizes)
    return solve_runs(runs)


def solve_tntp_flat(waypoint, state, num_waypoints: int) -> Solution:
    """Same as :func:`solve_tntp` from flat arrays: element k is label ``state[k]`` at ``waypoint[k]``.

    Args:
        waypoint: (K,) int waypoint index of each element, in [0, num_waypoints); any order.
        state: (K,) int state label of each element; repeated (waypoint, label) pairs count once.
        num_waypoints: N.

    Returns:
        The :class:`Solution`.
    """
    where = f"{WHERE}.solve_tntp_flat"
    wp, st = _check_flat(waypoint, state, num_waypoints, where)
    runs = build_runs(wp, st, int(num_waypoints), elements=False, dedupe=True, where=where)
    return solve_runs(runs)


def _check_flat(waypoint, state, n, where: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(n, numbers.Integral) or isinstance(n, bool) or n < 0:
        raise PlanningError(f"{where}: num_waypoints must be an int >= 0, got {n!r}")
    wp = np.asarray(waypoint)
    st = np.asarray(state)
    if wp.ndim != 1 or st.shape != wp.shape:
        raise PlanningError(
            f"{where}: waypoint and state must be 1-D of equal length, got {wp.shape}, {st.shape}"
        )
    if wp.size and (wp.dtype.kind not in "iu" or st.dtype.kind not in "iu"):
        raise PlanningError(f"{where}: waypoint and state must be integer arrays, got {wp.dtype}, {st.dtype}")
    wp = wp.astype(np.int64, copy=False)
    st = st.astype(np.int64, copy=False)
    if wp.size and (wp.min() < 0 or wp.max() >= n):
        raise PlanningError(f"{where}: waypoint values must lie in [0, {n}), got [{wp.min()}, {wp.max()}]")
    return wp, st


__all__ = ["Solution", "solve_runs", "solve_tntp", "solve_tntp_flat"]
