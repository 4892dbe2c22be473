"""The data of a state chart (paper Fig. 4): continuity states as bars per IK branch, the chosen path.

:func:`state_chart` reduces a seam's candidates and states (hundreds of thousands of rows) to what the
chart draws (O(waypoints + bars)); ``seamplan plan`` stores it in the MCAP so that ``seamplan report``
draws the chart from the file alone, exactly as planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.geometry.arrays import readonly
from pipeline.robot.ik import wrap_to_pi


def state_lanes(first: np.ndarray, last: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Pack intervals into lanes per group: two intervals share a lane only if a waypoint separates them.

    Args:
        first: (S,) first waypoint of each interval.
        last: (S,) last waypoint of each interval (inclusive).
        group: (S,) group id (IK branch) of each interval; groups get consecutive lane blocks in id order.

    Returns:
        (S,) global lane index of each interval (group blocks bottom-up in group order).
    """
    lane = np.zeros(first.size, dtype=np.int64)
    base = 0
    for g in np.unique(group).tolist():
        members = np.flatnonzero(group == g)
        members = members[np.lexsort((last[members], first[members]))]
        ends: list[int] = []  # last waypoint of each lane of this group
        for k in members.tolist():  # greedy interval partitioning (by start): fewest lanes
            f = int(first[k])
            j = next((j for j, e in enumerate(ends) if e + 1 < f), None)
            if j is None:
                ends.append(int(last[k]))
                j = len(ends) - 1
            else:
                ends[j] = int(last[k])
            lane[k] = base + j
        base += len(ends)
    return lane


@dataclass(frozen=True)
class StateBars:
    """The bars of a state chart: continuity states merged with their 2*pi-shifted copies.

    Each joint value may also appear shifted by +-2*pi (a different configuration for the planner, the
    same arm pose); states that are such copies of one another over exactly the same waypoints are
    drawn as one bar ("family") with their multiplicity. F families, S states.

    Attributes:
        family: (S,) family of each state (-1 if the state has no candidate).
        first: (F,) first waypoint of each family.
        last: (F,) last waypoint (inclusive).
        branch: (F,) closed-form IK branch of each family (at its first waypoint).
        copies: (F,) number of states in each family.
        lane: (F,) lane (row) of each family in the chart.
    """

    family: np.ndarray
    first: np.ndarray
    last: np.ndarray
    branch: np.ndarray
    copies: np.ndarray
    lane: np.ndarray


def state_bars(states) -> StateBars:
    """Group the states of a seam into bars (see :class:`StateBars`) and pack them into lanes."""
    c = states.candidates
    n, ns, m = c.n_waypoints, int(states.n_states), c.q.shape[0]
    first = np.full(ns, n, dtype=np.int64)
    last = np.full(ns, -1, dtype=np.int64)
    np.minimum.at(first, states.state, c.waypoint)
    np.maximum.at(last, states.state, c.waypoint)
    first_cand = np.full(ns, m, dtype=np.int64)
    np.minimum.at(first_cand, states.state, np.arange(m))
    present = np.flatnonzero(last >= 0)
    fc = first_cand[present]
    key = np.column_stack(
        [c.branch[fc], first[present], last[present], np.rint(wrap_to_pi(c.q[fc]) * 1e6).astype(np.int64)]
    )
    _, fam_of, copies = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    fam_of = fam_of.reshape(-1)
    nf = copies.size
    rep = np.zeros(nf, dtype=np.int64)
    rep[fam_of] = present  # any member: all share branch/first/last
    family = np.full(ns, -1, dtype=np.int64)
    family[present] = fam_of
    f_first, f_last = first[rep], last[rep]
    f_branch = c.branch[first_cand[rep]].astype(np.int64)
    lane = state_lanes(f_first, f_last, f_branch)
    return StateBars(family, f_first, f_last, f_branch, copies.astype(np.int64), lane)


@dataclass(frozen=True, eq=False)
class StateChart:
    """Everything the state chart of one seam shows. N waypoints, F bars, R rejection reasons.

    Attributes:
        seam: seam name.
        s: (N,) arc length of each waypoint [m] (inserted waypoints included).
        bars: the continuity-state bars (:class:`StateBars`; ``bars.family`` is per state).
        path_lane: (N,) lane of the chosen candidate's bar at each waypoint, NaN where unreachable.
        reasons: (R,) rejection buckets (``valid`` included).
        counts: (N, R) physical IK branches per waypoint and bucket.
        unreachable: waypoint ranges (i0, i1) inclusive with no candidate.
        reconfiguration_steps: (from, to) waypoints of each reconfiguration of the chosen path.
        n_states: number of continuity states.
        n_candidates: number of candidates (configurations) on the seam.
        reconfigurations: minimal number of reconfigurations (incl. gaps).
        num_optimal: exact number of optimal branch sequences (decimal string: it can be huge).
    """

    seam: str
    s: np.ndarray
    bars: StateBars
    path_lane: np.ndarray
    reasons: tuple[str, ...]
    counts: np.ndarray
    unreachable: tuple[tuple[int, int], ...]
    reconfiguration_steps: tuple[tuple[int, int], ...]
    n_states: int
    n_candidates: int
    reconfigurations: int
    num_optimal: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "s", readonly(self.s, float))
        object.__setattr__(self, "path_lane", readonly(self.path_lane, float))
        object.__setattr__(self, "counts", readonly(self.counts, np.int64))
        n = self.s.shape[0]
        if self.path_lane.shape != (n,) or self.counts.shape != (n, len(self.reasons)):
            raise ValueError(
                f"pipeline.planning.chart.StateChart {self.seam}: path_lane (N,) and counts (N, R) "
                "must match s (N,)"
            )

    @property
    def n_waypoints(self) -> int:
        """N."""
        return int(self.s.shape[0])

    def runs(self) -> list[tuple[int, int]]:
        """Tracking runs (i0, i1) inclusive: the chosen path's reachable stretches cut at reconfigurations."""
        cut = {a for a, _b in self.reconfiguration_steps}
        out: list[tuple[int, int]] = []
        start = None
        for i, ok in enumerate(np.isfinite(self.path_lane).tolist()):
            if ok and start is None:
                start = i
            if start is not None and (not ok or i in cut):
                out.append((start, i if ok else i - 1))
                start = None
        if start is not None:
            out.append((start, self.n_waypoints - 1))
        return out


def state_chart(seam: str, states, chosen: np.ndarray, path, solution) -> StateChart:
    """The chart data of one planned seam.

    Args:
        seam: seam name.
        states: the seam's :class:`~pipeline.planning.states.States`.
        chosen: (N,) chosen candidate per waypoint, -1 where unreachable.
        path: the chosen :class:`~pipeline.planning.cost.CandidatePath` (reconfiguration steps).
        solution: the :class:`~pipeline.planning.tntp.Solution` (minimum and exact count).
    """
    c = states.candidates
    bars = state_bars(states)
    ch = np.asarray(chosen)
    lane = np.full(c.n_waypoints, np.nan)
    ok = ch >= 0
    lane[ok] = bars.lane[bars.family[states.state[ch[ok]]]]
    return StateChart(
        seam=seam,
        s=states.s,
        bars=bars,
        path_lane=lane,
        reasons=tuple(c.reasons),
        counts=c.counts,
        unreachable=tuple((int(a), int(b)) for a, b in states.unreachable),
        reconfiguration_steps=tuple((int(a), int(b)) for a, b in path.reconfiguration_steps),
        n_states=int(states.n_states),
        n_candidates=int(c.q.shape[0]),
        reconfigurations=int(solution.reconfigurations),
        num_optimal=str(solution.num_optimal),
    )


__all__ = ["StateBars", "StateChart", "state_bars", "state_chart", "state_lanes"]
