"""Continuity states (paper §III-A) with automatic local resampling.

Two candidates at consecutive waypoints are *connectable* when they belong to the same orientation
sample (tool spin / torch-angle sample, :mod:`pipeline.planning.orientations`) and ``max_j |Δq_j| <
ε_cont`` — no angle wrapping: a 2π shift of a joint is a different configuration (cables, limits). A
state therefore keeps its torch orientation; continuous changes between neighbouring samples are the
window's free transitions (:mod:`pipeline.planning.window`), never a reason to bisect: two samples a
few degrees apart stay a few degrees apart at any spacing.

Rules (paper §III-A):

1. a candidate connectable to exactly one previous candidate (which connects to no other)
   inherits its state;
2. a candidate connectable to none gets a new state;
3. a candidate connectable to several previous candidates, or several candidates connectable to
   the same previous one, means the spacing or ε_cont is too coarse (near a singularity): the
   interval is bisected (a seam point is inserted at the mid arc length, its candidates computed)
   and re-examined. Nothing is ever silently picked: an ambiguity that persists down to the
   resolution (:data:`RESOLUTION`, 0.01 mm) means two branches touch there, and their physical
   branches are rejected as ``singular`` at those waypoints (counted with the other rejections).

Breaks are proven, not assumed (beyond the paper): wherever a state ends at waypoint i while a
state of the same closed-form branch and tool spin begins at i+1 with every joint within π (any
joint, however fast), the interval is bisected too, until the two link (a continuous motion's joint
step shrinks with the arc-length step) or the interval is shorter than the resolution (a genuine
jump), or the configuration leaves the valid set in between (the pattern disappears). So the
number of states, and the reconfiguration count, do not depend on the initial spacing or on
ε_cont (tested over ε_cont 0.03–0.2 rad and 0.25–4× spacing on every bundled part).

Waypoints with no candidate split the seam; their arc-length ranges are recorded.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import freeze
from pipeline.planning.candidates import Candidates, merge_candidates, reject


@dataclass(frozen=True)
class States:
    """Waypoints (possibly refined), their candidates and a continuity state per candidate.

    Attributes:
        s: arc length of each waypoint [m] (N,), strictly increasing.
        Ts_world_tcp: TCP target pose of each waypoint (N, 4, 4) [m].
        candidates: valid configurations of these N waypoints.
        state: state label of each candidate (M,), 0..n_states-1, numbered by first appearance.
        n_states: number of distinct states.
        inserted: number of waypoints inserted by resampling.
        unreachable: waypoint index ranges (i0, i1) inclusive with no candidate.
        links: the connectable pairs of these candidates (:func:`link_candidates`), or None; they
            index ``candidates`` (a States with other candidates must drop them).
    """

    s: np.ndarray
    Ts_world_tcp: np.ndarray
    candidates: Candidates
    state: np.ndarray
    n_states: int
    inserted: int
    unreachable: tuple[tuple[int, int], ...]
    links: Links | None = None

    def __post_init__(self) -> None:
        n = self.s.shape[0]
        if self.Ts_world_tcp.shape != (n, 4, 4) or self.candidates.n_waypoints != n:
            raise ValueError("pipeline.planning.states.States: s, Ts_world_tcp and candidates disagree on N")
        if self.state.shape != (self.candidates.q.shape[0],):
            raise ValueError("States.state must be (M,)")
        freeze(self.s, self.Ts_world_tcp, self.state)

    def state_sets(self) -> list[np.ndarray]:
        """Per waypoint, the state labels present (list of N int arrays): the input of solve_tntp.

        A state is a chain with at most one candidate per waypoint, so the labels of one waypoint are
        already distinct; they come in candidate order.
        """
        c = self.candidates
        return np.split(self.state, [c.slice_of(i).start for i in range(1, c.n_waypoints)])


@dataclass(frozen=True)
class Links:
    """Connectivity between consecutive waypoints' candidates.

    Attributes:
        src: candidate index at waypoint i (E,).
        dst: candidate index at waypoint i+1 (E,).
        ambiguous: transitions i (waypoint index of the left end) that violate rule 3.
        suspicious: transitions i with a suspicious break (see module docstring).
    """

    src: np.ndarray
    dst: np.ndarray
    ambiguous: np.ndarray
    suspicious: np.ndarray


def _consecutive_pairs(group_wp: np.ndarray, n: int, lo: int = 0, hi: int | None = None, step: int = 1):
    """All (g, h) with group_wp[h] == group_wp[g] + step, for g in lo..hi-1; group_wp (G,) sorted, < n."""
    cnt = np.bincount(group_wp, minlength=n + step)
    start = np.concatenate([[0], np.cumsum(cnt)])
    gs = np.arange(lo, len(group_wp) if hi is None else hi)
    nxt = cnt[group_wp[gs] + step]
    g = np.repeat(gs, nxt)
    within = np.arange(len(g)) - np.repeat(np.cumsum(nxt) - nxt, nxt)
    h = start[group_wp[g] + step] + within
    return g, h


def _sample_key(cands: Candidates, idx: np.ndarray) -> np.ndarray:
    """(K,) key waypoint · S + orientation sample of candidates idx.

    Consecutive waypoints of one sample differ by S (states link only configurations of one sample).
    """
    return cands.waypoint[idx] * len(cands.spins) + cands.spin[idx]


PAIR_CHUNK = 1 << 19
"""Physical pairs examined per vectorised block (bounds memory when many solutions share a waypoint)."""


@dataclass(frozen=True)
class _Physical:
    """Candidates grouped into physical solutions: q = θ + 2πk with θ wrapped to [−π, π].

    Attributes:
        phys: physical-solution id of each candidate (M,), ids sorted by waypoint.
        first: one candidate index per physical solution (P,).
        theta: wrapped joint values (M, 6) [rad].
        k: 2π multiples (M, 6).
        group: (waypoint, spin, branch) key of each candidate (M,).
    """

    phys: np.ndarray
    first: np.ndarray
    theta: np.ndarray
    k: np.ndarray
    group: np.ndarray


def _physical(cands: Candidates) -> _Physical:
    """Group candidates by (waypoint, spin, branch, θ to 1e-9 rad): the 2π shifts of one solution.

    θ = q − 2πk with k = round(q / 2π), so θ ∈ [−π, π]. Computed once per candidate set (the set is
    immutable; the states' links and the window's cross links both need it).
    """
    memo = cands._memo.get("physical")
    if memo is None:
        memo = cands._memo["physical"] = _physical_of(cands)
    return memo


def _physical_of(cands: Candidates) -> _Physical:
    q, wp = cands.q, cands.waypoint
    kf = np.rint(q * (0.5 / np.pi))
    theta = q - (2 * np.pi) * kf  # in [-π, π]
    k = kf.astype(np.int64)
    ti = np.rint(theta * 1e9).astype(np.int64)
    grp = (wp * len(cands.spins) + cands.spin) * 8 + cands.branch
    # fast path (what compute_candidates produces): one physical solution per (waypoint, spin, branch),
    # its shifts contiguous, groups in order -> the runs of equal grp are the physical solutions
    if len(grp) and np.all(grp[1:] >= grp[:-1]):
        new_group = np.ones(len(grp), dtype=bool)
        new_group[1:] = grp[1:] != grp[:-1]
        phys = np.cumsum(new_group) - 1
        first = np.flatnonzero(new_group)
        if np.array_equal(ti, ti[first[phys]]):
            return _Physical(phys, first, theta, k, grp)
    # general case: sort by (group, hash of θ); the grouping is then verified exactly (fallback: lexsort)
    with np.errstate(over="ignore"):
        h = ti @ np.array(
            [
                0x9E3779B97F4A7C15,
                0xBF58476D1CE4E5B9,
                0x94D049BB133111EB,
                0x2545F4914F6CDD1D,
                0x27D4EB2F165667C5,
                0x165667B19E3779F9,
            ],
            dtype=np.uint64,
        ).view(np.int64)
    srt = np.lexsort((h, grp))
    new_group = np.ones(len(srt), dtype=bool)
    new_group[1:] = (grp[srt][1:] != grp[srt][:-1]) | (h[srt][1:] != h[srt][:-1])
    head = np.cumsum(new_group) - 1
    if np.any(ti[srt] != ti[srt][np.flatnonzero(new_group)[head]]):  # a hash collision: exact sort
        srt = np.lexsort((*ti.T[::-1], grp))
        new_group[1:] = (grp[srt][1:] != grp[srt][:-1]) | (ti[srt][1:] != ti[srt][:-1]).any(axis=1)
    phys = np.empty(len(srt), dtype=np.int64)
    phys[srt] = np.cumsum(new_group) - 1
    return _Physical(phys, srt[new_group], theta, k, grp)


def _theta_steps(th_p: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw and wrapped (to [−π, π)) joint differences (L, 6) between physical solutions pb and pa."""
    raw = th_p[pb] - th_p[pa]
    return raw, np.mod(raw + np.pi, 2 * np.pi) - np.pi


def _wrapped_phys_pairs(
    cands: Candidates, ph: _Physical, r: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Physical pairs (pa, pb) at consecutive waypoints whose joints are all within r (wrapped).

    Returns the pairs, their raw θ differences and the wrapped ones (L, 6). The pairs are generated
    in blocks of about ``PAIR_CHUNK`` so memory stays bounded even with many tool-spin angles.
    """
    th_p = ph.theta[ph.first]
    ns = len(cands.spins)
    key_p = _sample_key(cands, ph.first)  # pairs only within one orientation sample
    per = np.bincount(key_p, minlength=(cands.n_waypoints + 1) * ns)
    out_pairs = per[key_p + ns]  # pairs each physical solution starts
    bounds = np.searchsorted(
        np.cumsum(out_pairs), np.arange(PAIR_CHUNK, out_pairs.sum() + PAIR_CHUNK, PAIR_CHUNK)
    )
    parts = []
    lo = 0
    for hi in np.unique(np.minimum(bounds + 1, len(key_p))):
        pa, pb = _consecutive_pairs(key_p, cands.n_waypoints * ns, lo, int(hi), step=ns)
        raw, delta = _theta_steps(th_p, pa, pb)
        keep = np.abs(delta).max(axis=1) < r
        parts.append((pa[keep], pb[keep], raw[keep], delta[keep]))
        lo = int(hi)
    if not parts:
        e = np.zeros(0, dtype=np.int64)
        return e, e, np.zeros((0, 6)), np.zeros((0, 6))
    return tuple(np.concatenate(x) for x in zip(*parts, strict=True))  # type: ignore[return-value]


def _candidate_pairs(
    cands: Candidates, ph: _Physical, r: float, phys_pairs=None
) -> tuple[np.ndarray, np.ndarray]:
    """Every candidate pair (a, b) at consecutive waypoints with max_j |q_a - q_b| < r (r < π).

    Physical solutions at consecutive waypoints are compared by wrapped distance (a few dozen pairs
    per step); for a pair closer than r the unwrapped difference must equal the wrapped one (r < π),
    which fixes the shift offset c = k_b − k_a per joint, so each candidate of a has at most one
    partner of b — found by an exact key lookup. Equivalent to the dense all-pairs test, in
    O(M log M).
    """
    pa, pb, raw, delta = _wrapped_phys_pairs(cands, ph, r) if phys_pairs is None else phys_pairs
    keep = np.abs(delta).max(axis=1) < r
    pa, pb = pa[keep], pb[keep]
    c = np.rint((delta[keep] - raw[keep]) / (2 * np.pi)).astype(np.int64)  # (L, 6) shift offsets
    # candidate lookup table keyed by (physical id, shift vector)
    k, phys = ph.k, ph.phys
    k0 = int(np.abs(k).max(initial=0) + np.abs(c).max(initial=0)) + 1
    base = 2 * k0 + 1
    weights = base ** np.arange(5, -1, -1, dtype=np.int64)  # joint 1 most significant, like expand_shifts
    ckey = phys * base**6 + (k + k0) @ weights
    if np.all(ckey[1:] > ckey[:-1]):  # candidates straight from compute_candidates are already in key order
        order = np.arange(len(ckey))
        sorted_keys = ckey
    else:
        order = np.argsort(ckey, kind="stable")
        sorted_keys = ckey[order]
    # expand each kept physical pair over the candidates of its left member
    by_phys = np.argsort(phys, kind="stable")
    pstart = np.concatenate([[0], np.cumsum(np.bincount(phys, minlength=len(ph.first)))])
    n_a = pstart[pa + 1] - pstart[pa]
    pair_of = np.repeat(np.arange(len(pa)), n_a)
    within = np.arange(len(pair_of)) - np.repeat(np.cumsum(n_a) - n_a, n_a)
    a = by_phys[pstart[pa][pair_of] + within]
    # key of the partner = own key + (physical id step) + (shift offset), all linear in the key
    step = (pb - pa) * base**6 + c @ weights  # (L,) per physical pair
    target = ckey[a] + step[pair_of]
    pos = np.searchsorted(sorted_keys, target)
    pos = np.minimum(pos, len(sorted_keys) - 1)
    hit = sorted_keys[pos] == target
    return a[hit], order[pos[hit]]


def link_candidates(cands: Candidates, eps_cont: float) -> Links:
    """Find all connectable pairs (max-norm < eps_cont [rad]) between consecutive waypoints.

    Also flags *unproven breaks*: a candidate at i with no successor and a candidate at i+1 with no
    predecessor of the same closed-form branch and tool spin whose joints differ by less than π
    (unwrapped, every joint) — it may be the same motion, only faster than ``eps_cont`` per step.
    :func:`assign_states` bisects such intervals until they link or the interval is shorter than
    the resolution. A 2π twin that enters the limits as another leaves them differs by almost 4π in
    that joint: the leaving one really ends there, nothing is flagged.
    """
    q, wp = cands.q, cands.waypoint
    m = q.shape[0]
    empty = np.zeros(0, dtype=np.int64)
    if m == 0:
        return Links(empty, empty, empty, empty)
    if not 0 < eps_cont < np.pi:
        raise PlanningError(f"planner.eps_cont={eps_cont} rad must lie in (0, π)")
    ph = _physical(cands)
    a, b = _candidate_pairs(cands, ph, eps_cont)
    close = np.abs(q[a] - q[b]).max(axis=1) < eps_cont if len(a) else np.zeros(0, dtype=bool)
    src, dst = a[close], b[close]
    out_deg = np.bincount(src, minlength=m)
    in_deg = np.bincount(dst, minlength=m)
    multi = (out_deg[src] > 1) | (in_deg[dst] > 1)
    ambiguous = np.unique(wp[src[multi]])
    # unproven breaks: physical solutions with a dead end at i and a birth of the same branch at i+1
    n_phys = len(ph.first)
    dead = np.zeros(n_phys, dtype=bool)
    dead[ph.phys[(out_deg == 0) & (wp < cands.n_waypoints - 1)]] = True
    born = np.zeros(n_phys, dtype=bool)
    born[ph.phys[(in_deg == 0) & (wp > 0)]] = True
    ns = len(cands.spins)
    pa, pb = _consecutive_pairs(_sample_key(cands, ph.first), cands.n_waypoints * ns, step=ns)
    same = cands.branch[ph.first[pa]] == cands.branch[ph.first[pb]]  # the sample is the same already
    sel = same & dead[pa] & born[pb]
    suspicious = empty
    if sel.any():
        pa, pb = pa[sel], pb[sel]
        ca, cb = _candidate_pairs(cands, ph, np.pi, (pa, pb, *_theta_steps(ph.theta[ph.first], pa, pb)))
        hit = (out_deg[ca] == 0) & (in_deg[cb] == 0)
        suspicious = np.unique(wp[ca[hit]])
    return Links(src, dst, ambiguous, suspicious)


def label_states(cands: Candidates, links: Links) -> tuple[np.ndarray, int]:
    """State label per candidate (M,) from unambiguous links: every chain of links is one state.

    Requires a matching (each candidate has at most one predecessor and one successor), which
    holds once rule 3 is satisfied. Chains are labelled by pointer jumping on the predecessor
    array (O(M log L) for chains of length L) and numbered by first appearance.
    """
    m = cands.q.shape[0]
    if m == 0:
        return np.zeros(0, dtype=np.int64), 0
    if (
        np.bincount(links.src, minlength=m).max(initial=0) > 1
        or np.bincount(links.dst, minlength=m).max(initial=0) > 1
    ):
        raise ValueError(
            "pipeline.planning.states.label_states: links are not a matching (unresolved rule-3 ambiguity)"
        )
    root = np.arange(m)
    root[links.dst] = links.src
    while True:
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    # candidates are ordered by waypoint, so chain heads appear in order of first appearance
    heads = root == np.arange(m)
    number = np.cumsum(heads) - 1
    return number[root].astype(np.int64), int(heads.sum())


def renumber_states(state: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels (M,) numbered 0.. again by first appearance (candidate order), and their number."""
    _u, first, label = np.unique(np.asarray(state), return_index=True, return_inverse=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size)
    return rank[label.ravel()], int(first.size)


def _runs(mask: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Inclusive index ranges where ``mask`` is True."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return tuple((int(a), int(b)) for a, b in zip(starts, ends, strict=True))


def _multi_linked(links: Links, m: int) -> np.ndarray:
    """(M,) True for candidates on a link that breaks rule 3 (a fork or a join)."""
    out_deg = np.bincount(links.src, minlength=m)
    in_deg = np.bincount(links.dst, minlength=m)
    multi = (out_deg[links.src] > 1) | (in_deg[links.dst] > 1)
    mask = np.zeros(m, dtype=bool)
    mask[links.src[multi]] = True
    mask[links.dst[multi]] = True
    return mask


def _touching(cands: Candidates, involved: np.ndarray, eps_cont: float) -> np.ndarray:
    """(M,) True for involved candidates within eps_cont of another involved one at the same waypoint.

    Two configurations of one waypoint closer than eps_cont stay indistinguishable at any spacing: the
    branches touch (a singularity), bisection cannot separate them.
    """
    out = np.zeros(cands.q.shape[0], dtype=bool)
    idx = np.flatnonzero(involved)
    wp = cands.waypoint[idx]
    for w in np.unique(wp):
        sel = idx[wp == w]
        d = np.abs(cands.q[sel][:, None, :] - cands.q[sel][None, :, :]).max(axis=2)
        sp = cands.spin[sel]
        d[sp[:, None] != sp[None, :]] = np.inf  # other orientation samples are not linked by states
        np.fill_diagonal(d, np.inf)
        out[sel[(d < eps_cont).any(axis=1)]] = True
    return out


RESOLUTION = 1e-5
"""Arc-length resolution of the local bisection [m] (0.01 mm): a jump that does not shrink below it is a
genuine break; a rule-3 ambiguity that persists at it means two branches touch (singular)."""


def assign_states(
    s: np.ndarray,
    Ts_world_tcp: np.ndarray,
    compute: Callable[[np.ndarray], Candidates],
    poses_at: Callable[[np.ndarray], np.ndarray],
    *,
    eps_cont: float,
    resolution: float = RESOLUTION,
    seam_name: str = "seam",
) -> States:
    """Candidates and continuity states along a seam, proving every break by local bisection.

    Every interval with a rule-3 ambiguity or an unproven break (:func:`link_candidates`) is bisected
    (a seam point at the mid arc length, its candidates computed) until it resolves or is shorter than
    ``resolution``. A continuous branch then links (its joint step shrinks with the arc-length step);
    a jump that does not shrink, or a configuration that leaves the valid set in between, stays a
    break. Ambiguous candidates within ``eps_cont`` of another configuration of the same waypoint, and
    any still ambiguous at the resolution, belong to branches that touch (a singularity): their
    physical branches are rejected as ``singular`` there (counted in the rejection buckets), never
    an error.

    Args:
        s: initial waypoint arc lengths [m] (N,).
        Ts_world_tcp: their TCP poses (N, 4, 4) [m].
        compute: candidates for a batch of poses (K, 4, 4) -> Candidates with K waypoints.
        poses_at: TCP poses (K, 4, 4) at arc lengths (K,) [m] on the same smooth seam curve.
        eps_cont: continuity threshold on max_j |Δq_j| [rad], in (0, π).
        resolution: smallest bisected interval [m].
        seam_name: used in messages.
    """
    s = np.asarray(s, dtype=float)
    Ts = np.asarray(Ts_world_tcp, dtype=float)
    if not resolution > 0:
        raise PlanningError(f"{seam_name}: bisection resolution must be > 0 [m], got {resolution}")
    cands = compute(Ts)
    inserted = 0
    while True:
        links = link_candidates(cands, eps_cont)
        if links.ambiguous.size:
            touch = _touching(cands, _multi_linked(links, cands.q.shape[0]), eps_cont)
            if touch.any():  # no spacing separates them: singular here, then look again
                cands = reject(cands, touch, "singular")
                continue
        refine = np.union1d(links.ambiguous, links.suspicious)
        refine = refine[s[refine + 1] - s[refine] > resolution]
        if refine.size == 0:
            break
        s_new = 0.5 * (s[refine] + s[refine + 1])
        T_new = poses_at(s_new)
        c_new = compute(T_new)
        s_all = np.concatenate([s, s_new])
        order = np.argsort(s_all, kind="stable")
        cands = merge_candidates([cands, c_new], order)
        s = s_all[order]
        Ts = np.concatenate([Ts, T_new])[order]
        inserted += len(s_new)
    while links.ambiguous.size:  # still ambiguous at the resolution: the branches touch there
        cands = reject(cands, _multi_linked(links, cands.q.shape[0]), "singular")
        links = link_candidates(cands, eps_cont)
    state, n_states = label_states(cands, links)
    unreachable = _runs(cands.per_waypoint == 0)
    return States(s, Ts, cands, state, n_states, inserted, unreachable, links)
