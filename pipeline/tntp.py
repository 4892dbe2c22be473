"""Paper §IV: fewest reconfigurations along a seam (TNTP), exact count of optima, second cost, baselines.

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

Candidate level (beyond the paper): :func:`best_by_cost` picks, among the per-waypoint candidate
sequences with the fewest reconfigurations, the one with the smallest estimated cycle time
(:class:`CycleTimeModel`), by Viterbi restricted to the runs that lie on a minimal list. Baselines for
the paper's Table II: :func:`random_greedy_stats` (exact distribution by DP over probabilities),
:func:`nearest_ik_greedy` (MoveIt-like) and :func:`min_distance_ladder` (Descartes-like).
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType

import numpy as np

from pipeline.errors import PlanningError

_WHERE = "pipeline/tntp.py"
_I64_SAFE = 2**62


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Concatenation of ``range(lo[j], hi[j])`` for all j (int64), vectorised."""
    n = hi - lo
    tot = int(n.sum())
    if tot == 0:
        return np.zeros(0, dtype=np.int64)
    starts = np.cumsum(n) - n
    return np.repeat(lo - starts, n) + np.arange(tot, dtype=np.int64)


# ----------------------------------------------------------------------------------------------------------
# Runs
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Runs:
    """Maximal runs of labels, sorted by first waypoint (ties by label). R runs, P parts, K elements."""

    num_waypoints: int
    label: np.ndarray  # (R,) int64
    first: np.ndarray  # (R,) int64, non-decreasing
    last: np.ndarray  # (R,) int64
    part: np.ndarray  # (R,) int64 part index of each run
    part_first: np.ndarray  # (P,) first waypoint of each reachable part
    part_last: np.ndarray  # (P,) last waypoint (inclusive)
    states_per_waypoint: np.ndarray  # (N,) int64
    elem_run: np.ndarray | None = None  # (K,) run of each input element
    elem_order: np.ndarray | None = None  # (K,) element indices sorted by (run, waypoint)
    run_start: np.ndarray | None = None  # (R,) position of each run's first element in elem_order


def _build_runs(
    waypoint: np.ndarray,
    state: np.ndarray,
    n: int,
    *,
    elements: bool,
    dedupe: bool,
    where: str,
    counts: np.ndarray | None = None,
) -> _Runs:
    """Runs from flat (waypoint, state) pairs. O(K log K) (one sort of K integer keys).

    ``counts`` (N,), elements per waypoint, may be passed when known; recomputed if duplicates are dropped.
    """
    if counts is None:
        counts = np.bincount(waypoint, minlength=n) if waypoint.size else np.zeros(n, np.int64)
    counts = counts.astype(np.int64, copy=False)
    reach = np.concatenate(([0], (counts > 0).astype(np.int8), [0]))
    d = np.diff(reach)
    part_first = np.flatnonzero(d == 1).astype(np.int64)
    part_last = np.flatnonzero(d == -1).astype(np.int64) - 1
    if waypoint.size == 0:
        z = np.zeros(0, dtype=np.int64)
        return _Runs(n, z, z, z, z, part_first, part_last, counts, z, z, z)
    smin, smax = int(state.min()), int(state.max())
    span = smax - smin + 1
    uniq = None
    if span * (n + 1) >= _I64_SAFE:
        uniq, dense = np.unique(state, return_inverse=True)
        span = uniq.size
    else:
        dense = state - smin
    # stride n + 1 so that (label l, waypoint n-1) and (label l+1, waypoint 0) are not "consecutive";
    # int32 keys when they fit (numpy sorts them about twice as fast)
    kt = np.int32 if span * (n + 1) < 2**31 else np.int64
    key = dense.astype(kt) * kt(n + 1) + waypoint.astype(kt)
    order = None
    k_all = key.size
    if elements and span * (n + 1) * k_all < _I64_SAFE:
        packed = np.sort(key.astype(np.int64) * k_all + np.arange(k_all))  # sort faster than argsort
        order = packed % k_all
        ks = packed // k_all
    elif elements:
        order = np.argsort(key, kind="stable")
        ks = key[order]
    else:
        ks = np.sort(key)
    dup = ks[1:] == ks[:-1]
    if dup.any():
        if not dedupe:
            j = int(np.flatnonzero(dup)[0])
            w = int(ks[j] % (n + 1))
            lab = int(state[order[j]]) if order is not None else int(ks[j] // (n + 1))
            raise PlanningError(
                f"{where}: two candidates at waypoint {w} share state {lab}; "
                "each (waypoint, state) pair must be unique (one candidate per state per waypoint)"
            )
        ks = ks[np.concatenate(([True], ~dup))]
        counts = np.bincount((ks % (n + 1)).astype(np.int64), minlength=n).astype(np.int64)
    brk = np.flatnonzero(np.diff(ks) != 1) + 1
    starts = np.concatenate(([0], brk))
    ends = np.concatenate((brk, [ks.size])) - 1
    k_first, k_last = ks[starts].astype(np.int64), ks[ends].astype(np.int64)
    first = k_first % (n + 1)
    last = k_last % (n + 1)
    dl = k_first // (n + 1)
    label = (uniq[dl].astype(np.int64) if uniq is not None else dl + smin).astype(np.int64)
    ro = np.argsort(first, kind="stable")  # runs by first waypoint; ties keep label order
    first, last, label = first[ro], last[ro], label[ro]
    part = np.searchsorted(part_first, first, side="right") - 1
    elem_run = elem_order = run_start = None
    if elements:
        inv = np.empty_like(ro)
        inv[ro] = np.arange(ro.size)
        run_sorted = np.zeros(ks.size, dtype=np.int64)
        run_sorted[brk] = 1
        run_sorted = inv[np.cumsum(run_sorted)]  # run id (new numbering) of each sorted element
        elem_run = np.empty(ks.size, dtype=np.int64)
        elem_run[order] = run_sorted
        # re-sort elements by (new run id, waypoint): runs are contiguous blocks, reorder the blocks
        run_len = (ends - starts + 1)[ro]
        run_start = np.cumsum(run_len) - run_len
        old_start = starts[ro]
        elem_order = order[_ranges(old_start, old_start + run_len)]
    return _Runs(
        num_waypoints=n,
        label=label,
        first=first.astype(np.int64),
        last=last.astype(np.int64),
        part=part.astype(np.int64),
        part_first=part_first,
        part_last=part_last,
        states_per_waypoint=counts,
        elem_run=elem_run,
        elem_order=elem_order,
        run_start=run_start,
    )


def _flatten_state_sets(state_sets: Sequence, where: str) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """(waypoint (K,), state (K,), N, sizes (N,)) from per-waypoint collections of int labels."""
    try:
        n = len(state_sets)
    except TypeError:
        raise PlanningError(f"{where}: state_sets must be a sequence of collections of int labels") from None
    sets = list(state_sets)
    try:
        sizes = np.fromiter(map(len, sets), dtype=np.int64, count=n)
    except TypeError:
        raise PlanningError(
            f"{where}: state_sets[i] must be a collection (set, list or int array) of state labels"
        ) from None
    if all(isinstance(s, np.ndarray) for s in sets):
        if {s.ndim for s in sets} - {1} or {s.dtype.kind for s in sets if s.size} - {"i", "u"}:
            i = next(i for i, s in enumerate(sets) if s.ndim != 1 or (s.size and s.dtype.kind not in "iu"))
            raise PlanningError(
                f"{where}: state_sets[{i}] must be a 1-D integer array, "
                f"got shape {sets[i].shape} dtype {sets[i].dtype}"
            )
        vals = np.concatenate(sets).astype(np.int64, copy=False) if n else np.zeros(0, np.int64)
    else:
        flat = list(itertools.chain.from_iterable(sets))
        for t in set(map(type, flat)):
            if not issubclass(t, numbers.Integral) or issubclass(t, (bool, np.bool_)):
                i = next(i for i, s in enumerate(sets) if any(type(x) is t for x in s))
                raise PlanningError(
                    f"{where}: state_sets[{i}] holds a {t.__name__}; state labels must be int"
                )
        try:
            vals = np.array(flat, dtype=np.int64)
        except OverflowError:
            raise PlanningError(f"{where}: state labels must fit in int64") from None
    wp = np.repeat(np.arange(n, dtype=np.int64), sizes)
    return wp, vals, n, sizes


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
        if counts.dtype != object and (b1 - b0) * total[g - 1] >= _I64_SAFE:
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
    ``pipeline.states`` produces) a list of runs reads as a list of state labels.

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
            object.__setattr__(self, name, _ro(getattr(self, name)))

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
        vanishing (never the case with ``pipeline.states``), two different run lists can read the same
        here; use :meth:`iter_optimal_runs` to tell them apart.
        """
        lab = self.run_label.tolist()
        for item in self.iter_optimal_runs():
            yield tuple(tuple(lab[r] for r in part) for part in item)


def _ranges_of(mask: np.ndarray) -> tuple[range, ...]:
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()
    return tuple(range(s, e) for s, e in zip(starts, stops, strict=True))


def _on_minimal_lists(runs: _Runs, fwd: _Levels) -> np.ndarray:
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


def _solve_runs(runs: _Runs) -> Solution:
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
    where = f"{_WHERE}: solve_tntp"
    wp, st, n, sizes = _flatten_state_sets(state_sets, where)
    dedupe = not all(isinstance(s, (set, frozenset)) for s in state_sets)
    runs = _build_runs(wp, st, n, elements=False, dedupe=dedupe, where=where, counts=sizes)
    return _solve_runs(runs)


def solve_tntp_flat(waypoint, state, num_waypoints: int) -> Solution:
    """Same as :func:`solve_tntp` from flat arrays: element k is label ``state[k]`` at ``waypoint[k]``.

    Args:
        waypoint: (K,) int waypoint index of each element, in [0, num_waypoints); any order.
        state: (K,) int state label of each element; repeated (waypoint, label) pairs count once.
        num_waypoints: N.

    Returns:
        The :class:`Solution`.
    """
    where = f"{_WHERE}: solve_tntp_flat"
    wp, st = _check_flat(waypoint, state, num_waypoints, where)
    runs = _build_runs(wp, st, int(num_waypoints), elements=False, dedupe=True, where=where)
    return _solve_runs(runs)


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


# ----------------------------------------------------------------------------------------------------------
# Candidate level: cost model, evaluation, best by cost
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CycleTimeModel:
    """Estimated cycle time of a candidate sequence (the second cost).

    * Tracking step i -> i+1 inside one state: ``max(track_dt[i], max_j |dq_j| / vmax_j)`` if
      ``joint_limited_tracking`` (the travel speed, slowed where a joint would exceed its speed),
      else ``track_dt[i]``.
    * Reconfiguration (state switch at step i -> i+1, or across an unreachable gap from the last
      waypoint before it to the first after it): ``max_j |dq_j| / vmax_j + bridge_overhead`` (joint
      motion at full speed between lift-off and landing configurations, plus lift-off/landing time).
      The tracking time of a switch step is not added (the bridge replaces it); steps into, inside and
      out of an unreachable gap cost nothing.

    Subclasses may override :meth:`track_time` and :meth:`bridge_time` (both elementwise over rows).

    Attributes:
        track_dt: (N-1,) nominal time of each seam step at travel speed [s], >= 0.
        vmax: (D,) joint speed limits [rad/s], > 0 (D = 6 for a UR arm).
        bridge_overhead: time added to every reconfiguration (lift-off + landing) [s], >= 0.
        joint_limited_tracking: see above.
    """

    track_dt: np.ndarray
    vmax: np.ndarray
    bridge_overhead: float = 0.0
    joint_limited_tracking: bool = True

    def __post_init__(self) -> None:
        w = f"{_WHERE}: CycleTimeModel"
        dt = np.array(self.track_dt, dtype=float)  # copies: the caller keeps a writable array
        v = np.array(self.vmax, dtype=float)
        if dt.ndim != 1 or not np.all(np.isfinite(dt)) or np.any(dt < 0):
            raise PlanningError(
                f"{w}.track_dt must be a 1-D array of finite times >= 0 [s], got shape {dt.shape}"
            )
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise PlanningError(f"{w}.vmax must be a 1-D array of finite speeds > 0 [rad/s]")
        if not np.isfinite(self.bridge_overhead) or self.bridge_overhead < 0:
            raise PlanningError(
                f"{w}.bridge_overhead must be finite and >= 0 [s], got {self.bridge_overhead}"
            )
        object.__setattr__(self, "track_dt", _ro(dt))
        object.__setattr__(self, "vmax", _ro(v))
        object.__setattr__(self, "bridge_overhead", float(self.bridge_overhead))

    @property
    def num_waypoints(self) -> int:
        """N = len(track_dt) + 1."""
        return int(self.track_dt.size) + 1

    def joint_time(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(K,) time [s] to move from q0 (K, D) to q1 (K, D) [rad] at full joint speed: max_j |dq_j| / v_j."""
        out = np.abs(q1[:, 0] - q0[:, 0]) / self.vmax[0]
        for j in range(1, self.vmax.size):
            np.maximum(out, np.abs(q1[:, j] - q0[:, j]) / self.vmax[j], out=out)
        return out

    def track_time(self, step: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(K,) tracking time [s] of steps ``step`` (K,) from q0 (K, D) to q1 (K, D) [rad]."""
        t = self.track_dt[step]
        if self.joint_limited_tracking:
            t = np.maximum(t, self.joint_time(q0, q1))
        return t

    def bridge_time(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(K,) reconfiguration time estimate [s] from q0 (K, D) to q1 (K, D) [rad] (pairwise rows)."""
        return self.joint_time(q0, q1) + self.bridge_overhead


@dataclass(frozen=True, eq=False)
class CandidatePath:
    """One candidate per waypoint and what it costs.

    Attributes:
        candidate: (N,) chosen candidate index per waypoint, -1 where unreachable.
        reconfigurations: state switches + unreachable gaps.
        switches: state switches between consecutive reachable waypoints.
        gaps: unreachable gaps crossed.
        time: estimated cycle time [s] under the model (track_time + bridge_time).
        track_time: sum of tracking steps [s].
        bridge_time: sum of reconfiguration estimates [s].
        joint_distance: sum of joint-space L2 distances between consecutive chosen candidates,
            including across switches and gaps [rad].
        reconfiguration_steps: (from_waypoint, to_waypoint) of each reconfiguration, in order
            (to = from + 1 for a switch; across a gap the two waypoints around it).
    """

    candidate: np.ndarray
    reconfigurations: int
    switches: int
    gaps: int
    time: float
    track_time: float
    bridge_time: float
    joint_distance: float
    reconfiguration_steps: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "candidate", _ro(np.asarray(self.candidate, dtype=np.int64)))


def _check_candidates(waypoint, state, q, n: int, dof: int, where: str):
    wp = np.asarray(waypoint)
    st = np.asarray(state)
    qq = np.asarray(q, dtype=float)
    if wp.ndim != 1 or st.shape != wp.shape:
        raise PlanningError(
            f"{where}: waypoint and state must be 1-D (M,) of equal length, got {wp.shape}, {st.shape}"
        )
    if wp.size and (wp.dtype.kind not in "iu" or st.dtype.kind not in "iu"):
        raise PlanningError(f"{where}: waypoint and state must be integer arrays, got {wp.dtype}, {st.dtype}")
    if qq.shape != (wp.size, dof):
        raise PlanningError(f"{where}: q must have shape (M, {dof}) = ({wp.size}, {dof}), got {qq.shape}")
    if not np.all(np.isfinite(qq)):
        raise PlanningError(f"{where}: q must be finite [rad]")
    wp = wp.astype(np.int64, copy=False)
    st = st.astype(np.int64, copy=False)
    if wp.size:
        if wp.min() < 0 or wp.max() >= n:
            raise PlanningError(f"{where}: waypoint values must lie in [0, {n}) (N from model.track_dt)")
        if np.any(wp[1:] < wp[:-1]):
            raise PlanningError(f"{where}: candidates must be sorted by waypoint")
    offsets = np.searchsorted(wp, np.arange(n + 1), side="left")  # candidates of i: offsets[i]:offsets[i+1]
    return wp, st, qq, offsets


def evaluate_path(waypoint, state, q, model: CycleTimeModel, candidate) -> CandidatePath:
    """Reconfigurations, cycle-time estimate and joint distance of a given candidate choice.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted.
        state: (M,) int continuity state of each candidate.
        q: (M, D) joint values [rad].
        model: the cost model; N = model.num_waypoints.
        candidate: (N,) chosen candidate per waypoint; -1 exactly where the waypoint has no candidate.

    Returns:
        The :class:`CandidatePath`.

    Raises:
        PlanningError: a choice is missing, out of range or at the wrong waypoint.
    """
    where = f"{_WHERE}: evaluate_path"
    n = model.num_waypoints
    wp, st, qq, offsets = _check_candidates(waypoint, state, q, n, model.vmax.size, where)
    c = np.asarray(candidate)
    if c.shape != (n,) or (c.size and c.dtype.kind not in "iu"):
        raise PlanningError(f"{where}: candidate must be an int array of shape ({n},), got {c.shape}")
    c = c.astype(np.int64)
    reach = offsets[1:] > offsets[:-1]
    if np.any((c >= 0) != reach):
        i = int(np.flatnonzero((c >= 0) != reach)[0])
        raise PlanningError(f"{where}: candidate[{i}] must be -1 iff waypoint {i} has no candidate")
    idx = np.flatnonzero(reach)
    ch = c[idx]
    if ch.size and (ch.max() >= wp.size or np.any(wp[ch] != idx)):
        raise PlanningError(f"{where}: candidate[i] must index a candidate of waypoint i")
    if ch.size < 2:
        return CandidatePath(c, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, ())
    m0, m1 = ch[:-1], ch[1:]
    i0, i1 = idx[:-1], idx[1:]
    consecutive = i1 == i0 + 1
    same = consecutive & (st[m0] == st[m1])
    recon = ~same
    tt = model.track_time(i0[same], qq[m0[same]], qq[m1[same]])
    bt = model.bridge_time(qq[m0[recon]], qq[m1[recon]])
    dist = float(np.linalg.norm(qq[m1] - qq[m0], axis=1).sum())
    steps = tuple(zip(i0[recon].tolist(), i1[recon].tolist(), strict=True))
    return CandidatePath(
        candidate=c,
        reconfigurations=int(recon.sum()),
        switches=int((recon & consecutive).sum()),
        gaps=int((~consecutive).sum()),
        time=float(tt.sum() + bt.sum()),
        track_time=float(tt.sum()),
        bridge_time=float(bt.sum()),
        joint_distance=dist,
        reconfiguration_steps=steps,
    )


def _backtrack(back: np.ndarray, last: int, n: int, wp: np.ndarray) -> np.ndarray:
    cand = np.full(n, -1, dtype=np.int64)
    m = last
    while m >= 0:
        cand[wp[m]] = m
        m = int(back[m])
    return cand


_PAIR_CHUNK = 1 << 18  # bridge pairs evaluated per numpy batch (bounds the memory of best_by_cost)


def _switch_in(
    V: np.ndarray,
    q: np.ndarray,
    model: CycleTimeModel,
    rows: np.ndarray,
    rows_wp: np.ndarray,
    cols: np.ndarray,
    cols_src_wp: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Best reconfiguration into each column: min over rows at waypoint cols_src_wp of V[row] + bridge.

    Args:
        V: (U,) value of every candidate [s].
        q: (U, D) joint values [rad].
        model: cost model.
        rows: (P,) candidate indices sorted by waypoint.
        rows_wp: (P,) their waypoints.
        cols: (C,) target candidates.
        cols_src_wp: (C,) waypoint the bridge into each column starts from.

    Returns:
        (C,) best value (inf if no row), (C,) arg row (-1 if none; first row on ties).
    """
    out = np.full(cols.size, np.inf)
    arg = np.full(cols.size, -1, dtype=np.int64)
    ra = np.searchsorted(rows_wp, cols_src_wp, side="left")
    rb = np.searchsorted(rows_wp, cols_src_wp, side="right")
    cnt = rb - ra
    csum = np.cumsum(cnt)
    start = 0
    while start < cols.size:
        base = int(csum[start - 1]) if start else 0
        end = max(start + 1, int(np.searchsorted(csum, base + _PAIR_CHUNK, side="right")))
        c = cnt[start:end]
        nz = np.flatnonzero(c)
        if nz.size:
            cz = c[nz]
            pr = rows[_ranges(ra[start:end][nz], rb[start:end][nz])]
            pc = np.repeat(cols[start:end][nz], cz)
            vals = V[pr] + model.bridge_time(q[pr], q[pc])
            seg = np.cumsum(cz) - cz
            m = np.minimum.reduceat(vals, seg)
            hit = np.flatnonzero(vals == np.repeat(m, cz))
            segid = np.repeat(np.arange(nz.size), cz)[hit]
            first = hit[np.unique(segid, return_index=True)[1]]
            out[start + nz] = m
            arg[start + nz] = pr[first]
        start = end
    return out, arg


def _segmented_min_scan(x: np.ndarray, seg: np.ndarray, max_len: int) -> np.ndarray:
    """Index of the running minimum of x inside each contiguous segment (latest index on ties).

    Hillis-Steele doubling: ceil(log2(max_len)) vectorised rounds, exact (no offsets, no rounding).

    Args:
        x: (K,) values (inf allowed).
        seg: (K,) non-decreasing segment id of each element.
        max_len: longest segment.

    Returns:
        (K,) src with x[src[i]] = min(x[seg start .. i]); the largest such index.
    """
    src = np.arange(x.size)
    d = 1
    while d < max_len:
        j = src[:-d]  # candidate from the left window
        i_src = src[d:]
        take = (seg[: x.size - d] == seg[d:]) & (x[j] < x[i_src])
        new = src.copy()
        new[d:][take] = j[take]
        src = new
        d *= 2
    return src


def best_by_cost(waypoint, state, q, model: CycleTimeModel, q_home=None) -> CandidatePath:
    """Among the candidate sequences with the fewest reconfigurations, the one with the smallest cycle time.

    Lexicographic (reconfigurations, time) optimum: the DP of :func:`solve_tntp` first keeps only the
    runs that lie on some minimal list (``run_layer`` > 0); every path that stays in a run or switches
    from a layer-k run to a layer-(k+1) run is then minimal, and every minimal sequence is such a path.
    The time of :class:`CycleTimeModel` is then minimised layer by layer: the best bridge into every
    layer-(k+1) candidate from the layer-k candidates one waypoint earlier (batched over all waypoints),
    then along each run V(t) = min(S(t), V(t-1) + track(t)), a min-plus prefix scan. This chooses where
    inside each overlap to switch and which candidates to link across gaps. Ties: the latest switch.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted non-decreasing, in [0, N).
        state: (M,) int continuity state of each candidate; (waypoint, state) pairs unique.
        q: (M, D) joint values [rad].
        model: cost model; N = model.num_waypoints.
        q_home: optional (D,) home configuration [rad]: the move from home to the first candidate and
            from the last one back home (``model.joint_time``) is added to the objective, so among
            otherwise equal sequences (e.g. 2π twins of one branch) the one nearest home wins. The
            returned ``time`` stays the seam-only estimate.

    Returns:
        The :class:`CandidatePath`; its ``reconfigurations`` equals ``solve_tntp``'s.

    Complexity: O(M log M) + O(U log L) + O(bridge pairs) vectorised, with U the candidates on minimal
    lists, L the longest run and bridge pairs = sum over steps of (layer-k candidates at i) x
    (layer-(k+1) candidates at i+1); pairs are evaluated in batches of ``_PAIR_CHUNK`` (bounded memory).
    One Python iteration per layer.
    """
    where = f"{_WHERE}: best_by_cost"
    n = model.num_waypoints
    wp, st, qq, offsets = _check_candidates(waypoint, state, q, n, model.vmax.size, where)
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    if home is not None and (home.shape != (model.vmax.size,) or not np.all(np.isfinite(home))):
        raise PlanningError(f"{where}: q_home must be finite with shape ({model.vmax.size},) [rad]")
    m_all = wp.size
    runs = _build_runs(wp, st, n, elements=True, dedupe=False, where=where)
    if runs.part_first.size == 0:
        return evaluate_path(wp, st, qq, model, np.full(n, -1, dtype=np.int64))
    sol = _solve_runs(runs)
    lv = sol._levels
    layer_all = sol.run_layer[runs.elem_run]  # (M,) 1-based, 0 = not on any minimal list
    U = np.flatnonzero(layer_all > 0)  # useful candidates (local index u), sorted by waypoint
    loc = np.full(m_all, -1, dtype=np.int64)
    loc[U] = np.arange(U.size)
    uwp, uq, r_u = wp[U], qq[U], runs.elem_run[U]
    glayer = lv.part_offset[runs.part[r_u]] + layer_all[U] - 1  # global layer of each useful candidate
    inner = uwp > runs.first[r_u]
    prev_m = runs.elem_order[np.where(inner, runs.run_start[r_u] + uwp - runs.first[r_u] - 1, 0)]
    prev = np.where(inner, loc[prev_m], -1)  # same run: useful as well
    tcost = np.zeros(U.size)
    tcost[inner] = model.track_time(uwp[inner] - 1, uq[prev[inner]], uq[inner])
    scan = np.lexsort((uwp, r_u, glayer))  # by (global layer, run, waypoint)
    g_sorted = glayer[scan]
    n_layers = int(lv.part_offset[-1] + lv.part_layers[-1])
    gb = np.searchsorted(g_sorted, np.arange(n_layers + 1), side="left")
    first_layer = set(lv.part_offset.tolist())
    part_of_layer = np.repeat(np.arange(lv.part_offset.size), lv.part_layers)
    V = np.full(U.size, np.inf)
    back = np.full(U.size, -1, dtype=np.int64)
    prev_rows = prev_rows_wp = None
    for g in range(n_layers):
        L = scan[gb[g] : gb[g + 1]]  # this layer, by (run, waypoint)
        lw = uwp[L]
        pp = int(part_of_layer[g])
        if g in first_layer:
            p = int(runs.part_first[pp])
            at_p = np.flatnonzero(lw == p)
            S = np.full(L.size, np.inf)
            arg = np.full(L.size, -1, dtype=np.int64)
            if g == 0:
                S[at_p] = (
                    0.0
                    if home is None
                    else model.joint_time(np.broadcast_to(home, (at_p.size, home.size)), uq[L[at_p]])
                )
            else:  # across the gap from the previous part's last waypoint
                q_prev = int(runs.part_last[pp - 1])
                ends = prev_rows[prev_rows_wp == q_prev]
                S[at_p], arg[at_p] = _switch_in(
                    V, uq, model, ends, uwp[ends], L[at_p], np.full(at_p.size, q_prev)
                )
        else:
            S, arg = _switch_in(V, uq, model, prev_rows, prev_rows_wp, L, lw - 1)
        seg_start = np.ones(L.size, dtype=bool)
        seg_start[1:] = r_u[L[1:]] != r_u[L[:-1]]
        seg = np.cumsum(seg_start) - 1
        starts = np.flatnonzero(seg_start)
        lens = np.diff(np.append(starts, L.size))
        tr = tcost[L]
        tr[seg_start] = 0.0
        cum = np.cumsum(tr)
        cum = cum - np.repeat(cum[starts], lens)  # tracking time from the run's first candidate here
        x = S - cum
        src = _segmented_min_scan(x, seg, int(lens.max()))
        V[L] = cum + x[src]
        pos = np.arange(L.size)
        switched = src == pos
        back[L] = np.where(switched, arg, np.where(pos > 0, L[np.maximum(pos - 1, 0)], -1))
        order = np.argsort(lw, kind="stable")
        prev_rows, prev_rows_wp = L[order], lw[order]
    q_end = int(runs.part_last[-1])
    ends = prev_rows[prev_rows_wp == q_end]
    home_cost = (
        0.0 if home is None else model.joint_time(uq[ends], np.broadcast_to(home, (ends.size, home.size)))
    )
    best = int(ends[np.argmin(V[ends] + home_cost)])
    cand = np.full(n, -1, dtype=np.int64)
    while best >= 0:
        cand[uwp[best]] = U[best]
        best = int(back[best])
    return evaluate_path(wp, st, qq, model, cand)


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


def _greedy_dp(runs: _Runs, mode: str) -> tuple[np.ndarray, int]:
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
            15x slower than float (1,000 waypoints x 256 candidates: ~9 s vs ~0.6 s).

    Returns:
        The :class:`RandomGreedyStats`.

    Raises:
        PlanningError: bad input, or no waypoint is reachable.
    """
    where = f"{_WHERE}: random_greedy_stats"
    wp, st, n, _ = _flatten_state_sets(state_sets, where)
    runs = _build_runs(wp, st, n, elements=False, dedupe=True, where=where)
    if runs.part_first.size == 0:
        raise PlanningError(f"{where}: no waypoint is reachable; nothing to compare")
    opt = _solve_runs(runs).reconfigurations
    probs, denom = _greedy_dp(runs, "exact" if exact else "float")
    leaves, _ = _greedy_dp(runs, "leaves")
    if exact:
        dist = {c: Fraction(int(p), denom) for c, p in enumerate(probs.tolist()) if p != 0}
    else:
        dist = {c: float(p) for c, p in enumerate(probs.tolist()) if p != 0}
    ldist = {c: int(v) for c, v in enumerate(leaves.tolist()) if v != 0}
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
    where = f"{_WHERE}: nearest_ik_greedy"
    n = model.num_waypoints
    wp, st, qq, offsets = _check_candidates(waypoint, state, q, n, model.vmax.size, where)
    qh = np.asarray(q_home, dtype=float)
    if qh.shape != (model.vmax.size,) or not np.all(np.isfinite(qh)):
        raise PlanningError(f"{where}: q_home must be finite with shape ({model.vmax.size},) [rad]")
    cand = np.full(n, -1, dtype=np.int64)
    runs = _build_runs(wp, st, n, elements=True, dedupe=False, where=where)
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
    where = f"{_WHERE}: min_distance_ladder"
    n = model.num_waypoints
    wp, st, qq, offsets = _check_candidates(waypoint, state, q, n, model.vmax.size, where)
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
    return evaluate_path(wp, st, qq, model, _backtrack(back, best, n, wp))


__all__ = [
    "CandidatePath",
    "CycleTimeModel",
    "RandomGreedyStats",
    "Solution",
    "best_by_cost",
    "evaluate_path",
    "min_distance_ladder",
    "nearest_ik_greedy",
    "random_greedy_stats",
    "solve_tntp",
    "solve_tntp_flat",
]
