"""Runs of continuity-state labels: the compressed input of the TNTP dynamic programme.

A *run* is a maximal stretch [first, last] of consecutive waypoints where a label is present; a label
that vanishes and comes back is a new run. Reachable *parts* are the maximal stretches of waypoints that
have at least one label. :func:`build_runs` turns flat (waypoint, state) pairs into runs in one sort.
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError

I64_SAFE = 2**62


def concat_ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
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
class Runs:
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


def build_runs(
    waypoint: np.ndarray,
    state: np.ndarray,
    n: int,
    *,
    elements: bool,
    dedupe: bool,
    where: str,
    counts: np.ndarray | None = None,
) -> Runs:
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
        return Runs(n, z, z, z, z, part_first, part_last, counts, z, z, z)
    smin, smax = int(state.min()), int(state.max())
    span = smax - smin + 1
    uniq = None
    if span * (n + 1) >= I64_SAFE:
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
    if elements and span * (n + 1) * k_all < I64_SAFE:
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
        elem_order = order[concat_ranges(old_start, old_start + run_len)]
    return Runs(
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


def flatten_state_sets(state_sets: Sequence, where: str) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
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


__all__ = ["I64_SAFE", "Runs", "build_runs", "concat_ranges", "flatten_state_sets"]
