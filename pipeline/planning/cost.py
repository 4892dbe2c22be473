"""The second cost: among the sequences with the fewest reconfigurations, the least estimated cycle time.

:func:`best_by_cost` picks, among the per-waypoint candidate sequences with the fewest reconfigurations,
the one with the smallest estimated cycle time (:class:`CycleTimeModel`), by Viterbi restricted to the
runs that lie on a minimal list (:mod:`pipeline.planning.tntp`). :func:`evaluate_path` scores any
candidate sequence with the same model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly
from pipeline.planning.runs import build_runs, concat_ranges
from pipeline.planning.tntp import solve_runs

WHERE = "pipeline.planning.cost"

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
        w = f"{WHERE}.CycleTimeModel"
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
        object.__setattr__(self, "track_dt", readonly(dt))
        object.__setattr__(self, "vmax", readonly(v))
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
        object.__setattr__(self, "candidate", readonly(np.asarray(self.candidate, dtype=np.int64)))


def check_candidates(waypoint, state, q, n: int, dof: int, where: str):
    """Validated (waypoint (K,), state (K,), q (K, D)) of a flat candidate set; ``where`` prefixes errors."""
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
    where = f"{WHERE}.evaluate_path"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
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


def backtrack(back: np.ndarray, last: int, n: int, wp: np.ndarray) -> np.ndarray:
    """(N,) candidate per waypoint (-1 unreachable) from Viterbi back-pointers ``back`` ending at ``last``."""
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
            pr = rows[concat_ranges(ra[start:end][nz], rb[start:end][nz])]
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
    where = f"{WHERE}.best_by_cost"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    if home is not None and (home.shape != (model.vmax.size,) or not np.all(np.isfinite(home))):
        raise PlanningError(f"{where}: q_home must be finite with shape ({model.vmax.size},) [rad]")
    m_all = wp.size
    runs = build_runs(wp, st, n, elements=True, dedupe=False, where=where)
    if runs.part_first.size == 0:
        return evaluate_path(wp, st, qq, model, np.full(n, -1, dtype=np.int64))
    sol = solve_runs(runs)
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


__all__ = [
    "CandidatePath",
    "CycleTimeModel",
    "backtrack",
    "best_by_cost",
    "check_candidates",
    "evaluate_path",
]
