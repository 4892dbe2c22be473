"""Continuity states: rules 1-3, bisection, no angle wrapping, resampling invariance.

Synthetic seams: the arc length s is carried in the pose's x translation, and a toy "IK" returns
analytic joint curves q_k(s) (so the oracle is the curve itself, not the code under test).
"""

import numpy as np
import pytest

from pipeline.planning.candidates import Candidates
from pipeline.planning.states import assign_states, label_states, link_candidates

EPS = 0.1


def poses_at(s):
    T = np.repeat(np.eye(4)[None], len(s), axis=0)
    T[:, 0, 3] = s
    return T


def make_compute(curves, alive=None):
    """curves: list of callables s -> (K, 6); alive: optional callables s -> bool mask (K,)."""

    def compute(Ts):
        s = Ts[:, 0, 3]
        qs, wps, brs = [], [], []
        for b, f in enumerate(curves):
            q = f(s)
            keep = np.ones(len(s), bool) if alive is None else alive[b](s)
            qs.append(q[keep])
            wps.append(np.flatnonzero(keep))
            brs.append(np.full(keep.sum(), b))
        q, wp, br = np.concatenate(qs), np.concatenate(wps), np.concatenate(brs)
        order = np.argsort(wp, kind="stable")
        n = len(s)
        counts = np.zeros((n, 3), dtype=np.int64)
        counts[:, 2] = np.bincount(wp, minlength=n)
        counts[:, 0] = len(curves) - counts[:, 2]
        return Candidates(
            q=q[order],
            waypoint=wp[order],
            branch=br[order],
            spin=np.zeros(len(wp), dtype=np.int64),
            manipulability=np.ones(len(wp)),
            n_waypoints=n,
            spins=(0.0,),
            reasons=("no_ik", "singular", "valid"),
            counts=counts,
        )

    return compute


def random_candidates(rng, counts, spread, shifts=False):
    """Unstructured candidates: counts[i] random configurations at waypoint i (optionally 2π-shifted)."""
    n = len(counts)
    wp = np.repeat(np.arange(n), counts)
    m = len(wp)
    q = rng.uniform(-spread, spread, size=(m, 6))
    if shifts:
        q += rng.integers(-1, 2, size=(m, 6)) * 2 * np.pi
    return Candidates(
        q,
        wp,
        rng.integers(0, 8, m),
        np.zeros(m, int),
        np.ones(m),
        n,
        (0.0,),
        ("valid",),
        np.asarray(counts, dtype=np.int64)[:, None],
    )


def line(offset, slope, joint=0):
    def f(s):
        q = np.zeros((len(s), 6))
        q[:, joint] = offset + slope * s
        q[:, 4 if joint == 5 else 5] = 0.3 * np.sin(3 * s)  # some motion on another joint too
        return q

    return f


def run(curves, n, alive=None, **kw):
    s = np.linspace(0.0, 1.0, n)
    return assign_states(s, poses_at(s), make_compute(curves, alive), poses_at, eps_cont=EPS, **kw)


def runs_of_states(st):
    """Per waypoint, the frozenset of (branch, state) pairs, compressed into runs over s."""
    c = st.candidates
    out = []
    for i in range(c.n_waypoints):
        sl = c.slice_of(i)
        key = frozenset(zip(c.branch[sl].tolist(), st.state[sl].tolist(), strict=True))
        if not out or out[-1][1] != key:
            out.append((st.s[i], key))
    return [k for _, k in out]


def test_link_candidates_matches_dense_bruteforce():
    rng = np.random.default_rng(0)
    for _ in range(30):
        n = 6
        counts = rng.integers(0, 6, size=n)
        c = random_candidates(rng, counts, spread=0.3)
        q, wp = c.q, c.waypoint
        links = link_candidates(c, 0.25)
        got = set(zip(links.src.tolist(), links.dst.tolist(), strict=True))
        want = {
            (a, b)
            for a in range(len(wp))
            for b in range(len(wp))
            if wp[b] == wp[a] + 1 and np.abs(q[a] - q[b]).max() < 0.25
        }
        assert got == want


def test_two_separate_branches_two_states():
    st = run([line(0.0, 0.5), line(1.0, 0.5)], 101)
    assert st.n_states == 2 and st.inserted == 0
    assert st.unreachable == ()


def test_rule3_ambiguity_triggers_bisection_and_resolves():
    # gap 1.5 eps between parallel branches, per-step motion 0.8 eps at the initial spacing:
    # |q_a(i+1) - q_b(i)| = 0.7 eps < eps -> ambiguous; halving the step resolves it.
    n = 11
    slope = 0.8 * EPS * (n - 1)
    st = run([line(0.0, slope), line(-1.5 * EPS, slope)], n)
    assert st.inserted > 0
    assert st.n_states == 2
    # every waypoint's two candidates carry different states
    for i in range(st.candidates.n_waypoints):
        assert len(set(st.state[st.candidates.slice_of(i)].tolist())) == 2


def test_branches_that_touch_are_singular_there_never_an_error():
    # two branches 0.5 eps apart on s < 0.5, then apart: no spacing separates them where they touch
    def apart(s):
        q = line(0.5 * EPS, 0.2)(s)
        q[:, 0] += np.where(s > 0.5, 1.0, 0.0)
        return q

    st = run([line(0.0, 0.2), apart], 21, resolution=1e-3)
    c = st.candidates
    singular = c.counts[:, c.reasons.index("singular")]
    touching = st.s <= 0.5
    assert np.all(singular[touching] == 2) and np.all(c.per_waypoint[touching] == 0)
    assert np.all(c.counts.sum(axis=1) == 2)  # every branch still counted once per waypoint
    assert st.unreachable[0] == (0, int(np.flatnonzero(touching)[-1]))
    # beyond the resolution after the parting point both branches are valid again (right at it, the
    # continuing branch is still within eps of the other's last touching configuration)
    after = st.s > 0.5 + 1e-3
    assert np.all(c.per_waypoint[after] == 2) and np.all(singular[after] == 0)


def test_2pi_shift_is_never_connected():
    # a joint crossing +pi: the unwrapped continuation is connected, its -2pi twin is not
    def up(s):
        q = np.zeros((len(s), 6))
        q[:, 0] = np.pi - 0.05 + 0.1 * s
        return q

    def twin(s):
        q = up(s)
        q[:, 0] -= 2 * np.pi
        return q

    st = run([up, twin], 21)
    assert st.n_states == 2
    links = link_candidates(st.candidates, EPS)
    br = st.candidates.branch
    assert np.all(br[links.src] == br[links.dst])


@pytest.mark.parametrize("joint", range(6))
@pytest.mark.parametrize("factor", [1.6, 3.1, 10.0, 30.0])
def test_fast_joint_break_is_bisected_into_one_state(joint, factor):
    """Any joint, however fast (below π per step): the step shrinks with the arc step, so one state."""
    n = 11
    slope = factor * EPS * (n - 1)  # factor x eps per step at the initial spacing
    st = run([line(0.0, slope, joint=joint)], n)
    assert st.n_states == 1 and st.inserted > 0


def test_a_real_jump_stays_a_break_at_the_resolution():
    def jump(s):
        q = line(0.0, 0.3)(s)
        q[:, 3] += np.where(s > 0.437, 2.0, 0.0)  # 2 rad at s = 0.437: does not shrink
        return q

    st = run([jump], 11, resolution=1e-4)
    assert st.n_states == 2
    gaps = np.diff(st.s)
    k = int(np.flatnonzero(st.s > 0.437)[0])
    assert gaps[k - 1] <= 1e-4 and st.s[k - 1] <= 0.437 < st.s[k]  # located to the resolution


def test_branch_dying_and_new_one_born_counts_states_and_unreachable():
    alive = [lambda s: s < 0.45, lambda s: s > 0.3, lambda s: (s < 0.6) | (s > 0.8)]
    st = run([line(0.0, 0.3), line(1.0, 0.3), line(-1.0, 0.3)], 101, alive=alive)
    # branch 2 disappears and reappears: a new state after the hole
    assert st.n_states == 4
    assert st.unreachable == ()
    st2 = run([line(0.0, 0.3)], 101, alive=[lambda s: (s < 0.2) | (s > 0.7)])
    ((i0, i1),) = st2.unreachable
    assert st2.s[i0] > 0.2 - 0.011 and st2.s[i1] < 0.7 + 0.011 and st2.n_states == 2


@pytest.mark.parametrize("seed", range(5))
def test_resampling_invariance_random_branches(seed):
    rng = np.random.default_rng(seed)
    k = 4
    offs = np.sort(rng.uniform(-2, 2, k))
    offs += np.arange(k) * 0.5  # keep branches apart (> eps)
    slopes = rng.uniform(-1.5, 1.5, k)
    # window ends on a 0.1 grid (off the sample points): every window is wider than the coarse spacing,
    # so both samplings see the same sequence of branch sets
    lo = rng.integers(0, 5, k) * 0.1 + 0.005
    hi = rng.integers(6, 11, k) * 0.1 - 0.005

    # joint 0 keeps the branches >= 0.5 rad apart (they never cross); joint 1 moves at random speeds,
    # some fast enough to exceed eps per step at the coarse spacing
    def curve(o, sl):
        def f(s):
            q = line(o, 0.7)(s)
            q[:, 1] = sl * s
            return q

        return f

    curves = [curve(o, sl) for o, sl in zip(offs, slopes * 4, strict=True)]
    alive = [lambda s, a=a, b=b: (s >= a) & (s <= b) for a, b in zip(lo, hi, strict=True)]
    coarse = run(curves, 41, alive=alive)
    fine = run(curves, 81, alive=alive)
    assert coarse.n_states == fine.n_states
    assert runs_of_states(coarse) == runs_of_states(fine)


def test_label_states_chains_are_states():
    c = make_compute([line(0.0, 0.1), line(1.0, 0.1)])(poses_at(np.linspace(0, 1, 51)))
    links = link_candidates(c, EPS)
    state, n = label_states(c, links)
    assert n == 2
    assert np.all(state[c.branch == 0] == state[c.branch == 0][0])
    assert state[0] == 0  # numbered by first appearance


def test_link_candidates_is_independent_of_the_pair_block_size(monkeypatch):
    import pipeline.planning.states as states_mod

    rng = np.random.default_rng(4)
    n = 12
    counts = rng.integers(0, 7, size=n)
    c = random_candidates(rng, counts, spread=0.4, shifts=True)
    q, wp, m = c.q, c.waypoint, len(c.waypoint)
    ref = link_candidates(c, 0.25)
    monkeypatch.setattr(states_mod, "PAIR_CHUNK", 5)
    small = link_candidates(c, 0.25)
    assert set(zip(ref.src.tolist(), ref.dst.tolist(), strict=True)) == set(
        zip(small.src.tolist(), small.dst.tolist(), strict=True)
    )
    want = {
        (a, b) for a in range(m) for b in range(m) if wp[b] == wp[a] + 1 and np.abs(q[a] - q[b]).max() < 0.25
    }
    assert set(zip(small.src.tolist(), small.dst.tolist(), strict=True)) == want


def test_state_sets_are_the_distinct_labels_per_waypoint():
    st = run([line(0.0, 0.5), line(1.0, 0.5), line(-1.0, 0.2)], 31)
    sets = st.state_sets()
    assert len(sets) == st.candidates.n_waypoints
    for i, labels in enumerate(sets):
        sl = st.candidates.slice_of(i)
        assert sorted(labels.tolist()) == sorted(set(st.state[sl].tolist()))
        assert len(set(labels.tolist())) == len(labels)
