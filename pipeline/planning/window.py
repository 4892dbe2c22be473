"""Torch-angle windows: the fewest reconfigurations over every sampled torch orientation, then the cost.

The states of :mod:`pipeline.planning.states` keep one orientation sample each (a work/travel angle
pair and a tool spin, :mod:`pipeline.planning.orientations`). Inside a window the torch may also turn
*while welding*: a candidate at waypoint i continues into a candidate of a neighbouring sample at i+1
(one grid step in each angle at most) of the same closed-form branch when the joints are continuous
(``max_j |Δq_j| < ε_cont``, the states' own test) and the turn is no faster than
``process.max_angle_rate`` (rotation angle ≤ rate · Δt of the step). These *cross links* and the
states' own links form a layered graph of candidates; a path through it that uses no other step welds
continuously, every other step is a reconfiguration (lift-off, transfer, landing), and so is every
unreachable gap, exactly as in :func:`pipeline.planning.cost.evaluate_path`.

:func:`best_windowed` solves the lexicographic problem (reconfigurations, then cost) exactly on that
graph, by counting and then a Viterbi sweep:

1. ``f`` (fewest reconfigurations from the seam start to a candidate) and ``b`` (to the seam end) by
   one forward and one backward 0/1 sweep: the greedy rule of the paper in graph form — a candidate
   continues for free along a link, or anything at waypoint i+1 is one reconfiguration more than the
   best at i. ``R* = min f`` at the end; candidates with ``f + b = R*`` are *useful* (on some optimal
   path; on it, ``f`` counts the reconfigurations before the candidate).
2. Among optimal paths, the least cost: the cycle-time estimate of :class:`~pipeline.planning.cost.
   CycleTimeModel` (tracking steps, lift-off + move + landing per reconfiguration, the welded switch
   step, the moves from and to home) plus the angle penalty

       ``angle_weight · (Σ_steps Δt_i · θ_{i+1} + Σ_track steps |turn_i|)``   [s],

   θ the deviation of the torch from the nominal work and travel angles (``hypot(dw, dt)`` [rad]; the
   spin of a round torch is free) and ``turn`` the rotation between the samples of a step [rad]
   (spin included): welding a second at θ costs ``angle_weight · θ`` seconds, turning by one radian
   ``angle_weight`` seconds. Track start/stop ramps are not in the sweep; the chosen path is scored
   with them afterwards (:func:`~pipeline.planning.cost.evaluate_path`).

Because the nominal sample's states are part of the graph, a windowed plan never has more
reconfigurations than the nominal one on the same waypoints.

A window multiplies the candidates (25 samples x up to 8 branches x their 2π twins: ~2,000 per
waypoint on the tee), so reconfiguration moves are evaluated from the :data:`SOURCES` lift-off
candidates of step i with the least value + lift-off time (among the 2·SOURCES of least value)
into the :data:`TARGETS` landing candidates of step i+1 nearest to them (value + joint-speed time
of the straight move), all of them when there are fewer. Every useful landing at a step has the
same number of reconfigurations still to go, so the count stays exact; the cost of a
reconfiguration is the best of those pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.planning.candidates import Candidates
from pipeline.planning.cost import CycleTimeModel, LiftRows, _LiftCache
from pipeline.planning.orientations import Orientations
from pipeline.planning.states import (
    Links,
    _candidate_pairs,
    _physical,
    _theta_steps,
    link_candidates,
    renumber_states,
)

SOURCES = 24
"""Lift-off candidates per step from which :func:`best_windowed` evaluates the reconfiguration moves."""

TARGETS = 64
"""Landing candidates per step into which :func:`best_windowed` evaluates the reconfiguration moves."""


@dataclass(frozen=True)
class WindowPath:
    """The optimal path of :func:`best_windowed`.

    Attributes:
        candidate: (N,) chosen candidate per waypoint, -1 where unreachable.
        linked: (N-1,) True where step i -> i+1 welds continuously (a state link or a cross link).
        reconfigurations: R*, state switches + unreachable gaps.
        cost: the sweep's objective [s] (cycle-time estimate without ramps, moves from/to home and the
            angle penalty).
    """

    candidate: np.ndarray
    linked: np.ndarray
    reconfigurations: int
    cost: float


def cross_links(
    cands: Candidates, orientations: Orientations, eps_cont: float, max_turn: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cross links: candidate pairs (a, b) at consecutive waypoints of neighbouring orientation samples.

    Same branch, ``max_j |q_a - q_b| < eps_cont`` and turn ≤ ``max_turn[waypoint of a]`` [rad] (N-1,).

    Physical solutions (2π twins merged) are paired first, by wrapped joint distance; the twins then
    pair by their exact shift offset (:func:`pipeline.planning.states._candidate_pairs`).
    """
    e = np.zeros(0, dtype=np.int64)
    if cands.q.shape[0] == 0 or len(orientations) < 2:
        return e, e
    ph = _physical(cands)
    ns = len(orientations)
    f = ph.first
    key = (cands.waypoint[f] * ns + cands.spin[f]) * 8 + cands.branch[f]  # sorted, one per physical
    na, nb = orientations.neighbour_pairs()  # sorted by na
    cnt = np.bincount(na, minlength=ns)
    first_nb = np.concatenate([[0], np.cumsum(cnt)])
    sp = cands.spin[f]
    pa = np.repeat(np.arange(len(f)), cnt[sp])
    within = np.arange(pa.size) - np.repeat(np.cumsum(cnt[sp]) - cnt[sp], cnt[sp])
    o_b = nb[first_nb[sp[pa]] + within]
    target = ((cands.waypoint[f[pa]] + 1) * ns + o_b) * 8 + cands.branch[f[pa]]
    pos = np.minimum(np.searchsorted(key, target), len(key) - 1)
    hit = key[pos] == target
    pa, pb = pa[hit], pos[hit]
    turn = orientations.turn(sp[pa], sp[pb])
    ok = turn <= max_turn[cands.waypoint[f[pa]]] * (1 + 1e-9)
    pa, pb = pa[ok], pb[ok]
    a, b = _candidate_pairs(cands, ph, eps_cont, (pa, pb, *_theta_steps(ph.theta[f], pa, pb)))
    close = np.abs(cands.q[a] - cands.q[b]).max(axis=1) < eps_cont
    return a[close], b[close]


def _argmin_per(group: np.ndarray, val: np.ndarray, tie: np.ndarray) -> np.ndarray:
    """Index of the least ``val`` in each ``group`` (ties: least ``tie``), one per group present."""
    order = np.lexsort((tie, val, group))
    return order[np.concatenate([[True], group[order][1:] != group[order][:-1]])]


def _count_sweep(n: int, starts: np.ndarray, src: np.ndarray, dst: np.ndarray, wp_of_dst: np.ndarray):
    """Fewest reconfigurations to every candidate (forward), over edges src -> dst sorted by wp_of_dst."""
    m = starts[-1]
    f = np.full(m, np.iinfo(np.int64).max // 4, dtype=np.int64)
    e_at = np.searchsorted(wp_of_dst, np.arange(n + 1))
    best_prev = None
    for j in range(n):
        lo, hi = starts[j], starts[j + 1]
        if lo == hi:
            continue
        if best_prev is None:
            f[lo:hi] = 0
        else:
            f[lo:hi] = best_prev + 1
            es = slice(e_at[j], e_at[j + 1])
            if es.stop > es.start:
                np.minimum.at(f, dst[es], f[src[es]])
        best_prev = int(f[lo:hi].min())
    return f


def best_windowed(
    cands: Candidates,
    eps_cont: float,
    model: CycleTimeModel,
    *,
    orientations: Orientations,
    max_rate: float,
    angle_weight: float,
    q_home: np.ndarray | None = None,
    links: Links | None = None,
    banned: np.ndarray | None = None,
) -> WindowPath:
    """The fewest reconfigurations over the orientation window, then the least cost (module doc).

    Args:
        cands: candidates of N waypoints (sorted by waypoint), ``spin`` = orientation sample.
        eps_cont: continuity threshold [rad].
        model: the cycle-time model of these waypoints (N = ``model.num_waypoints``).
        orientations: the samples of ``cands.spin``.
        max_rate: largest angular speed of the torch while welding [rad/s].
        angle_weight: weight of the angle penalty [1/rad] (0: cycle time only).
        q_home: home configuration (6,) [rad] or None (no approach/return moves in the cost).
        links: the states' links of these candidates (:attr:`States.links`), else computed here.
        banned: (K, 2) cross links (a, b) the torch cannot weld through (checked by the caller).

    Raises:
        PlanningError: the waypoints disagree with the model.
    """
    n = cands.n_waypoints
    if model.num_waypoints != n:
        raise PlanningError(f"pipeline.planning.window: model has {model.num_waypoints} waypoints, not {n}")
    m = cands.q.shape[0]
    wp, q, spin = cands.waypoint, cands.q, cands.spin
    starts = np.searchsorted(wp, np.arange(n + 1))
    dt = model.track_dt
    links = link_candidates(cands, eps_cont) if links is None else links
    ca, cb = cross_links(cands, orientations, eps_cont, max_rate * dt if n > 1 else np.zeros(1))
    if banned is not None and len(banned):
        keep = ~np.isin(ca * m + cb, banned[:, 0] * m + banned[:, 1])
        ca, cb = ca[keep], cb[keep]
    src = np.concatenate([links.src, ca])
    dst = np.concatenate([links.dst, cb])
    o = np.argsort(dst, kind="stable")
    src, dst = src[o], dst[o]
    if m == 0:
        return WindowPath(np.full(n, -1, dtype=np.int64), np.zeros(max(n - 1, 0), bool), 0, 0.0)

    # 1. counts: forward f, backward b (the same sweep on the reversed graph)
    f = _count_sweep(n, starts, src, dst, wp[dst])
    rev = m - 1 - np.arange(m)  # candidate k of the reversed seam is candidate rev[k]
    rs, rd = rev[dst], rev[src]
    o = np.argsort(rd, kind="stable")
    rstarts = m - starts[::-1]
    b = _count_sweep(n, rstarts, rs[o], rd[o], (n - 1 - wp[rev])[rd[o]])[rev]
    reach = np.flatnonzero(starts[1:] > starts[:-1])
    last = int(reach[-1])
    r_star = int(f[starts[last] : starts[last + 1]].min())
    useful = f + b == r_star

    # 2. value sweep among optimal paths
    dev = orientations.deviation[spin]  # (M,) [rad]
    w = float(angle_weight)
    e_ok = useful[src] & useful[dst] & (f[src] == f[dst])
    src, dst = src[e_ok], dst[e_ok]
    step = wp[src]
    e_cost = model.track_time(step, q[src], q[dst]) + w * (
        dt[step] * dev[dst] + orientations.turn(spin[src], spin[dst])
    )
    e_at = np.searchsorted(wp[dst], np.arange(n + 1))
    lift = _LiftCache(model, q) if model.lift is not None else None
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    V = np.full(m, np.inf)
    back = np.full(m, -1, dtype=np.int64)
    free = np.zeros(m, dtype=bool)  # reached along a link
    prev_j = None
    for j in reach:
        ys = np.arange(starts[j], starts[j + 1])[useful[starts[j] : starts[j + 1]]]
        if prev_j is None:
            V[ys] = 0.0 if home is None else model.home_time(home, q[ys], None if lift is None else lift(ys))
            prev_j = int(j)
            continue
        i = prev_j
        xs = np.arange(starts[i], starts[i + 1])[
            useful[starts[i] : starts[i + 1]] & np.isfinite(V[starts[i] : starts[i + 1]])
        ]
        # reconfigurations into ys from the best SOURCES lift-offs at i
        if xs.size > 2 * SOURCES:  # lift-offs are costly: only of the best-valued ones
            xs = np.sort(xs[np.lexsort((xs, V[xs]))[: 2 * SOURCES]])
        lx = lift(xs) if lift is not None else LiftRows(np.zeros((xs.size, q.shape[1])), np.zeros(xs.size))
        if xs.size > SOURCES:
            keep = np.lexsort((xs, V[xs] + lx.time))[:SOURCES]
            xs, lx = xs[keep], LiftRows(lx.dq[keep], lx.time[keep])
        pair = f[ys][:, None] == f[xs][None, :] + 1  # (Y, X)
        if ys.size > TARGETS and xs.size:  # the landings nearest (joint time) to a lift-off
            jt = (np.abs(q[ys][:, None, :] - q[xs][None, :, :]) / model.vmax).max(axis=2) + V[xs][None, :]
            near = np.where(pair, jt, np.inf).min(axis=1)
            pick = np.zeros(ys.size, dtype=bool)
            pick[np.lexsort((ys, near))[:TARGETS]] = True
            pair &= pick[:, None]
        yy, xx = np.nonzero(pair)
        best_r = np.full(ys.size, np.inf)
        arg_r = np.full(ys.size, -1, dtype=np.int64)
        if yy.size:
            ly = lift(ys[yy]) if lift is not None else None
            lxx = LiftRows(lx.dq[xx], lx.time[xx])
            val = V[xs[xx]] + model.bridge_time(q[xs[xx]], q[ys[yy]], lxx, ly)
            if j == i + 1:  # a switch between consecutive waypoints welds its step
                val = val + (dt[i] if model.switch_tracked else 0.0) + w * dt[i] * dev[ys[yy]]
            first = _argmin_per(yy, val, xx)
            best_r[yy[first]] = val[first]
            arg_r[yy[first]] = xs[xx[first]]
        V[ys], back[ys] = best_r, arg_r
        if j == i + 1:  # continuous steps
            es = np.arange(e_at[j], e_at[j + 1])
            if es.size:
                val = V[src[es]] + e_cost[es]
                d = dst[es]
                first = _argmin_per(d, val, src[es])
                better = val[first] <= V[d[first]]  # ties: weld on rather than reconfigure
                tgt = d[first][better]
                V[tgt], back[tgt], free[tgt] = val[first][better], src[es][first][better], True
        prev_j = int(j)

    ends = np.arange(starts[last], starts[last + 1])
    ends = ends[useful[ends]]
    tot = V[ends] + (
        0.0 if home is None else model.home_time(home, q[ends], None if lift is None else lift(ends))
    )
    k = int(ends[np.lexsort((ends, tot))[0]])
    cost = float(tot[np.searchsorted(ends, k)])
    cand = np.full(n, -1, dtype=np.int64)
    linked = np.zeros(max(n - 1, 0), dtype=bool)
    while k >= 0:
        cand[wp[k]] = k
        if free[k]:
            linked[wp[k] - 1] = True
        k = int(back[k])
    return WindowPath(cand, linked, r_star, cost)


def relabel(state: np.ndarray, cand: np.ndarray, linked: np.ndarray) -> tuple[np.ndarray, int]:
    """States in which every track of the path (a maximal run of linked steps) is one state.

    Tracks that turn between orientation samples get a fresh label; the rest of the states they pass
    through keep theirs (a state whose stretch is interrupted becomes two runs, each continuous).
    Labels are then numbered again by first appearance (a state wholly taken by a track is gone).
    Returns the labels (M,) and their number.
    """
    out = np.array(state, dtype=np.int64)
    nxt = int(out.max(initial=-1)) + 1
    n = cand.size
    i = 0
    while i < n:
        if cand[i] < 0:
            i += 1
            continue
        j = i
        while j < n - 1 and linked[j]:
            j += 1
        members = cand[i : j + 1]
        if np.unique(out[members]).size > 1:
            out[members] = nxt
            nxt += 1
        i = j + 1
    return renumber_states(out)


__all__ = ["SOURCES", "TARGETS", "WindowPath", "best_windowed", "cross_links", "relabel"]
