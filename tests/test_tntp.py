"""TNTP solver (paper §IV), second cost and baselines, against independent oracles.

Oracles: enumeration of every per-waypoint choice (brute force), hand-derived closed-form counts,
enumeration of the random-greedy choice tree with exact fractions, Monte-Carlo simulation of the same
policy, and straightforward loop implementations of the cost model and of the nearest-IK policy.
"""

import dataclasses
import itertools
import math
import random
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.errors import PlanningError
from pipeline.planning.baselines import min_distance_ladder, nearest_ik_greedy, random_greedy_stats
from pipeline.planning.cost import CycleTimeModel, best_by_cost, evaluate_path
from pipeline.planning.tntp import solve_tntp, solve_tntp_flat

# ------------------------------------------------------------------------------------------------------
# brute force (abstract level)
# ------------------------------------------------------------------------------------------------------


def run_id(sets, i, label):
    """Identity of the maximal run containing (i, label): (label, first waypoint of that run)."""
    while i > 0 and label in sets[i - 1]:
        i -= 1
    return (label, i)


def parts_of(sets):
    parts, cur = [], []
    for i, s in enumerate(sets):
        if s:
            cur.append(i)
        elif cur:
            parts.append(cur)
            cur = []
    if cur:
        parts.append(cur)
    return parts


def seq_cost(sets, seq):
    """Switches + gaps of a per-waypoint label sequence (None where unreachable)."""
    reach = [i for i in range(len(sets)) if sets[i]]
    cost = 0
    for i, j in itertools.pairwise(reach):
        if j != i + 1 or seq[i] != seq[j]:
            cost += 1
    return cost


def compress(sets, parts, combo):
    """Per-waypoint choice over the reachable waypoints -> tuple per part of run identities."""
    out, k = [], 0
    for part in parts:
        runs = []
        for i in part:
            rid = run_id(sets, i, combo[k])
            if not runs or runs[-1] != rid:
                runs.append(rid)
            k += 1
        out.append(tuple(runs))
    return tuple(out)


def brute(sets):
    parts = parts_of(sets)
    reach = [i for p in parts for i in p]
    if not reach:
        return 0, set()
    best, lists = None, set()
    for combo in itertools.product(*[sorted(sets[i]) for i in reach]):
        seq = [None] * len(sets)
        for i, lab in zip(reach, combo, strict=True):
            seq[i] = lab
        c = seq_cost(sets, seq)
        if best is None or c < best:
            best, lists = c, set()
        if c == best:
            lists.add(compress(sets, parts, combo))
    return best, lists


@st.composite
def instances(draw):
    n = draw(st.integers(1, 8))
    k = draw(st.integers(1, 4))
    small = draw(st.booleans())
    lab_st = st.integers(0, 9) if small else st.integers(-(2**60), 2**60)
    labels = draw(st.lists(lab_st, min_size=k, max_size=k, unique=True))
    reappear = draw(st.integers(0, 4)) == 0  # mostly one interval per state (as the states module makes)
    sets = [set() for _ in range(n)]
    for lab in labels:
        for _ in range(draw(st.integers(1, 2)) if reappear else 1):
            a = draw(st.integers(0, n - 1))
            b = draw(st.integers(a, n - 1))
            for i in range(a, b + 1):
                sets[i].add(lab)
    if draw(st.booleans()):
        for h in draw(st.sets(st.integers(0, n - 1), max_size=n // 2 + 1)):
            sets[h].clear()
    kind = draw(st.sampled_from(["set", "list", "array"]))
    if kind == "list":
        given_sets = [sorted(s) for s in sets]
    elif kind == "array":
        given_sets = [np.array(sorted(s), dtype=np.int64) for s in sets]
    else:
        given_sets = [set(s) for s in sets]
    return sets, given_sets, reappear


@settings(max_examples=2000, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances())
def test_solve_equals_brute_force(inst):
    sets, given_sets, reappear = inst
    sol = solve_tntp(given_sets)
    best, lists = brute(sets)
    parts = parts_of(sets)
    assert sol.reconfigurations == best
    assert sol.num_optimal == (len(lists) if parts else 0)
    assert sol.gaps == max(len(parts) - 1, 0)
    assert [list(r) for r in sol.parts] == parts
    assert [i for r in sol.unreachable for i in r] == [i for i, s in enumerate(sets) if not s]
    # the chosen sequence: valid, optimal, greedy (switches only when the state does not continue)
    seq = sol.sequence
    assert len(seq) == len(sets)
    for i, s in enumerate(sets):
        assert (seq[i] is None) == (not s)
        assert seq[i] is None or seq[i] in s
    assert seq_cost(sets, seq) == best
    for i in range(len(sets) - 1):
        if seq[i] is not None and seq[i + 1] is not None and seq[i] != seq[i + 1]:
            assert seq[i] not in sets[i + 1]
    # lazy enumeration: exactly the brute-force set, no duplicates
    got = [
        tuple(tuple((int(sol.run_label[r]), int(sol.run_first[r])) for r in part) for part in item)
        for item in sol.iter_optimal_runs()
    ]
    assert len(got) == len(set(got)) == sol.num_optimal
    assert set(got) == (lists if parts else set())
    if not reappear:
        labels_only = {tuple(tuple(lab for lab, _ in part) for part in item) for item in lists}
        assert set(sol.iter_optimal()) == (labels_only if parts else set())
    # every run marked as used by an optimal list really is in one, and vice versa
    used = {rid for item in lists for part in item for rid in part}
    marked = {
        (int(sol.run_label[r]), int(sol.run_first[r])) for r in np.flatnonzero(sol.run_layer > 0).tolist()
    }
    assert marked == used


def test_flat_and_container_inputs_agree():
    rng = np.random.default_rng(3)
    n = 300
    sets = [set() for _ in range(n)]
    for lab in range(40):
        a = int(rng.integers(0, n))
        b = min(n - 1, a + int(rng.integers(0, 60)))
        for i in range(a, b + 1):
            sets[i].add(lab * 7 - 100)
    sols = [
        solve_tntp(sets),
        solve_tntp([np.array(sorted(s), dtype=np.int32) for s in sets]),
        solve_tntp_flat(
            np.concatenate([np.full(len(s), i) for i, s in enumerate(sets)]).astype(np.int64),
            np.array([x for s in sets for x in sorted(s)], dtype=np.int64),
            n,
        ),
    ]
    for s in sols[1:]:
        assert (s.reconfigurations, s.num_optimal, s.sequence) == (
            sols[0].reconfigurations,
            sols[0].num_optimal,
            sols[0].sequence,
        )


# ------------------------------------------------------------------------------------------------------
# astronomically many optima: closed forms
# ------------------------------------------------------------------------------------------------------


def test_block_chain_count_exceeds_2_64():
    """k blocks of L waypoints; block j offers c_j states on [jL, (j+1)L + o - 1] (overlap o < L with the
    next block), plus short distractor states inside each block that no minimal list can use.

    A minimal list takes exactly one state per block (no state reaches past the next block), any state of
    block j can hand over to any state of block j+1 anywhere inside their overlap, so the number of
    distinct lists is prod_j c_j (switch points inside an overlap do not create new lists) and the
    reconfigurations are k - 1.
    """
    L, o = 6, 3
    cs = [2, 3, 5, 4, 7] * 9  # k = 45
    k = len(cs)
    n = k * L + o
    sets = [set() for _ in range(n)]
    lab = 0
    for j, c in enumerate(cs):
        hi = min((j + 1) * L + o - 1, n - 1) if j < k - 1 else n - 1
        for _ in range(c):
            for i in range(j * L, hi + 1):
                sets[i].add(lab)
            lab += 1
        for i in (j * L + 1, j * L + 2):  # distractor inside the block
            sets[i].add(lab)
        lab += 1
    expected = math.prod(cs)
    assert expected > 2**64
    sol = solve_tntp(sets)
    assert sol.reconfigurations == k - 1
    assert sol.num_optimal == expected
    assert type(sol.num_optimal) is int
    # lazily enumerable: the first few lists are valid and distinct, without materialising all
    first = list(itertools.islice(sol.iter_optimal(), 50))
    assert len(set(first)) == 50
    for (labels,) in first:
        assert len(labels) == k
        for j, lab_j in enumerate(labels):
            assert lab_j in sets[j * L]  # state of block j is present at the block's first waypoint


def test_two_waypoint_runs_closed_form():
    """Runs [i, i+1] for i = 0..N-2, each offered by c parallel labels. A minimal list steps through run
    indices by +1 or +2 from 0 to N-2; for N - 2 = 2t + 1 it needs t + 1 steps, exactly one of them +1:
    t + 1 index patterns, each with t + 2 runs and c choices per run -> (t + 1) * c**(t + 2) lists,
    t + 1 reconfigurations."""
    t, c = 30, 4
    n = 2 * t + 3
    sets = [set() for _ in range(n)]
    for i in range(n - 1):
        for m in range(c):
            sets[i].add(i * c + m)
            sets[i + 1].add(i * c + m)
    sol = solve_tntp(sets)
    assert sol.reconfigurations == t + 1
    assert sol.num_optimal == (t + 1) * c ** (t + 2)
    assert sol.num_optimal > 2**64


def test_parts_multiply_and_gaps_count():
    # part A: {1,2} then {3} with 1,2 both ending at waypoint 1 -> 2 lists, 1 switch
    # gap, part B: single waypoint with 3 states -> 3 lists
    sets = [set(), {1, 2}, {1, 2}, {3}, set(), set(), {4, 5, 6}, set()]
    sol = solve_tntp(sets)
    assert sol.parts == (range(1, 4), range(6, 7))
    assert sol.unreachable == (range(0, 1), range(4, 6), range(7, 8))
    assert (sol.switches, sol.gaps, sol.reconfigurations) == (1, 1, 2)
    assert sol.part_num_optimal == (2, 3)
    assert sol.num_optimal == 6
    assert len(set(sol.iter_optimal())) == 6


def test_nothing_reachable():
    sol = solve_tntp([set(), set()])
    assert (sol.reconfigurations, sol.num_optimal, sol.sequence, sol.parts) == (0, 0, (None, None), ())
    assert list(sol.iter_optimal()) == []
    empty = solve_tntp([])
    assert (empty.num_optimal, empty.sequence) == (0, ())


def test_solution_is_frozen_and_read_only():
    sol = solve_tntp([{1}, {1, 2}, {2}])
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.reconfigurations = 5
    with pytest.raises(ValueError):
        sol.run_first[0] = 3


@pytest.mark.parametrize(
    "bad",
    [[{1.5}], [{"a"}], [{True}], [np.array([1.0])], [3], [np.array([[1, 2]])]],
)
def test_bad_labels_raise(bad):
    with pytest.raises(PlanningError, match=r"pipeline\.planning\.tntp"):
        solve_tntp(bad)


# ------------------------------------------------------------------------------------------------------
# candidate level: instances, cost oracle
# ------------------------------------------------------------------------------------------------------


def candidate_instance(rng, n, k, gaps, step=0.08, overhead=0.7, spread=3.0):
    """States as random intervals; each state follows a random walk in joint space."""
    rows = []
    for s in range(k):
        a = int(rng.integers(0, n))
        b = int(rng.integers(a, n))
        q = rng.uniform(-spread, spread, 6)
        s_step = step * rng.uniform(0.1, 3.0)  # states track at different joint speeds
        for i in range(a, b + 1):
            rows.append((i, 10 * s + 3, q.copy()))
            q = q + rng.normal(0.0, s_step, 6)
    if gaps:
        holes = set(rng.choice(n, size=int(rng.integers(0, max(1, n // 3))), replace=False).tolist())
        rows = [r for r in rows if r[0] not in holes]
    rows.sort(key=lambda r: r[0])
    wp = np.array([r[0] for r in rows], dtype=np.int64)
    state = np.array([r[1] for r in rows], dtype=np.int64)
    q = np.array([r[2] for r in rows]).reshape(-1, 6)
    vmax = rng.uniform(1.0, 3.0, 6)
    model = CycleTimeModel(track_dt=rng.uniform(0.01, 0.1, n - 1), vmax=vmax, bridge_overhead=overhead)
    return wp, state, q, model


def oracle_cost(wp, state, q, model, choice):
    """(reconfigurations, time, joint distance) of a choice dict waypoint -> candidate, by plain loops."""
    idx = sorted(choice)
    rec, time, dist = 0, 0.0, 0.0
    for i, j in itertools.pairwise(idx):
        m0, m1 = choice[i], choice[j]
        dq = np.abs(q[m1] - q[m0])
        dist += math.sqrt(float(np.sum(dq**2)))
        if j == i + 1 and state[m0] == state[m1]:
            time += max(model.track_dt[i], max(dq[d] / model.vmax[d] for d in range(6)))
        else:
            rec += 1
            time += max(dq[d] / model.vmax[d] for d in range(6)) + model.bridge_overhead
    return rec, time, dist


def all_choices(wp, n):
    per = {i: np.flatnonzero(wp == i).tolist() for i in range(n)}
    reach = [i for i in range(n) if per[i]]
    for combo in itertools.product(*[per[i] for i in reach]):
        yield dict(zip(reach, combo, strict=True))


def to_choice(cand):
    return {i: int(m) for i, m in enumerate(cand.tolist()) if m >= 0}


def test_best_by_cost_vs_brute_force():
    rng = np.random.default_rng(11)
    checked = 0
    for trial in range(240):
        n = int(rng.integers(2, 8 if trial % 4 == 0 else 7))
        # slow joint-limited tracking and free bridges make extra switches tempting for the time cost
        step, overhead, spread = [(0.08, 0.7, 3.0), (0.6, 0.0, 0.2), (0.3, 0.1, 1.0)][trial % 3]
        wp, state, q, model = candidate_instance(
            rng, n, int(rng.integers(1, 6)), gaps=trial % 2 == 1, step=step, overhead=overhead, spread=spread
        )
        if wp.size == 0 or np.prod([max(1, int(np.sum(wp == i))) for i in range(n)]) > 20_000:
            continue
        sets = [set(state[wp == i].tolist()) for i in range(n)]
        sol = solve_tntp(sets)
        costs = [(oracle_cost(wp, state, q, model, ch), ch) for ch in all_choices(wp, n)]
        rmin = min(c[0][0] for c in costs)
        tmin = min(c[0][1] for c in costs if c[0][0] == rmin)
        best = best_by_cost(wp, state, q, model)
        assert best.reconfigurations == sol.reconfigurations == rmin
        r, t, d = oracle_cost(wp, state, q, model, to_choice(best.candidate))
        assert r == rmin
        assert best.time == pytest.approx(t, abs=1e-12)
        assert best.time <= tmin + 1e-12  # <= every min-reconfiguration candidate sequence
        assert best.joint_distance == pytest.approx(d, abs=1e-12)
        # its state list is one of the enumerated optimal lists
        seq = [int(state[m]) if m >= 0 else None for m in best.candidate.tolist()]
        lists = set(sol.iter_optimal())
        comp = []
        for part in sol.parts:
            labs = []
            for i in part:
                if not labs or labs[-1] != seq[i]:
                    labs.append(seq[i])
            comp.append(tuple(labs))
        assert tuple(comp) in lists
        checked += 1
    assert checked > 180


def test_best_by_cost_with_home_vs_brute_force():
    """With q_home, the objective adds home -> first and last -> home at full joint speed."""
    rng = np.random.default_rng(21)
    checked = 0
    for trial in range(160):
        n = int(rng.integers(2, 7))
        wp, state, q, model = candidate_instance(rng, n, int(rng.integers(1, 6)), gaps=trial % 2 == 1)
        if wp.size == 0 or np.prod([max(1, int(np.sum(wp == i))) for i in range(n)]) > 20_000:
            continue
        home = rng.uniform(-3, 3, 6)

        def objective(ch, wp=wp, state=state, q=q, model=model, home=home):
            r, t, _ = oracle_cost(wp, state, q, model, ch)
            first, last = ch[min(ch)], ch[max(ch)]
            return r, t + max(abs(q[first] - home) / model.vmax) + max(abs(q[last] - home) / model.vmax)

        costs = [objective(ch) for ch in all_choices(wp, n)]
        rmin = min(c[0] for c in costs)
        omin = min(c[1] for c in costs if c[0] == rmin)
        best = best_by_cost(wp, state, q, model, q_home=home)
        r, o = objective(to_choice(best.candidate))
        assert r == rmin and o == pytest.approx(omin, abs=1e-9)
        plain = best_by_cost(wp, state, q, model)
        assert objective(to_choice(plain.candidate))[1] >= o - 1e-9
        checked += 1
    assert checked > 100


def test_evaluate_path_matches_oracle_and_validates():
    rng = np.random.default_rng(5)
    wp, state, q, model = candidate_instance(rng, 12, 4, gaps=True)
    n = model.num_waypoints
    for _ in range(20):
        cand = np.full(n, -1)
        for i in range(n):
            ms = np.flatnonzero(wp == i)
            if ms.size:
                cand[i] = rng.choice(ms)
        res = evaluate_path(wp, state, q, model, cand)
        r, t, d = oracle_cost(wp, state, q, model, to_choice(cand))
        assert (res.reconfigurations, res.time, res.joint_distance) == (r, pytest.approx(t), pytest.approx(d))
        assert res.time == pytest.approx(res.track_time + res.bridge_time)
        assert len(res.reconfiguration_steps) == res.reconfigurations == res.switches + res.gaps
    bad = cand.copy()
    reach = np.flatnonzero(bad >= 0)
    bad[reach[0]] = -1
    with pytest.raises(PlanningError, match="candidate"):
        evaluate_path(wp, state, q, model, bad)


def test_candidate_input_validation():
    model = CycleTimeModel(track_dt=np.full(2, 0.1), vmax=np.ones(6))
    q = np.zeros((3, 6))
    with pytest.raises(PlanningError, match="sorted"):
        best_by_cost(np.array([1, 0, 2]), np.array([0, 0, 0]), q, model)
    with pytest.raises(PlanningError, match="unique"):
        best_by_cost(np.array([0, 0, 1]), np.array([4, 4, 4]), q, model)
    with pytest.raises(PlanningError, match="shape"):
        best_by_cost(np.array([0, 1, 2]), np.array([0, 0, 0]), np.zeros((3, 5)), model)
    with pytest.raises(PlanningError, match="vmax"):
        CycleTimeModel(track_dt=np.full(2, 0.1), vmax=np.zeros(6))
    with pytest.raises(PlanningError, match="track_dt"):
        CycleTimeModel(track_dt=np.array([-1.0]), vmax=np.ones(6))


def test_second_cost_picks_the_cheap_switch_point():
    """Two states overlapping on waypoints 2..5; bridge cost from A to B is small only at step 4->5."""
    n = 8
    wp, st_, q = [], [], []
    for i in range(0, 6):  # state A on 0..5
        wp.append(i)
        st_.append(0)
        q.append(np.full(6, 0.01 * i) + (0.0 if i == 4 else 0.0))
    for i in range(2, 8):  # state B on 2..7: far from A except at waypoint 5
        wp.append(i)
        st_.append(1)
        q.append(np.full(6, 0.01 * i) + (0.0 if i == 5 else 2.0))
    order = np.argsort(wp, kind="stable")
    wp, st_, q = np.array(wp)[order], np.array(st_)[order], np.array(q)[order]
    model = CycleTimeModel(track_dt=np.full(n - 1, 0.05), vmax=np.full(6, 10.0), bridge_overhead=1.0)
    best = best_by_cost(wp, st_, q, model)
    assert best.reconfigurations == 1
    assert best.reconfiguration_steps == ((4, 5),)
    # the paper's greedy rule would switch at 5 -> 6 (keep A until its end): costlier here
    greedy = solve_tntp([set(st_[wp == i].tolist()) for i in range(n)])
    assert greedy.sequence[5] == 0 and greedy.sequence[6] == 1


# ------------------------------------------------------------------------------------------------------
# second cost with the full model: jerk-limited moves, lifts, track ramps, rounding, welded switch steps
# ------------------------------------------------------------------------------------------------------

VT, PA, PJ = 0.01, 0.5, 5.0  # travel speed [m/s], path acceleration and jerk


def synthetic_lift(Q):
    """A smooth, configuration-dependent lift-off displacement (K, 6) [rad]."""
    return 0.04 * np.sin(Q + np.arange(6)) + 0.02


def full_model(rng, n, period=0.008):
    vmax = rng.uniform(1.0, 3.0, 6)
    return CycleTimeModel(
        track_dt=rng.uniform(0.01, 0.1, n - 1),
        vmax=vmax,
        amax=rng.uniform(4.0, 12.0, 6),
        jmax=rng.uniform(50.0, 300.0, 6),
        bridge_overhead=0.05,
        lift=synthetic_lift,
        travel_speed=VT,
        path_acc=PA,
        path_jerk=PJ,
        period=period,
        switch_tracked=True,
    )


def oracle_full_time(wp, state, q, model, choice, home=None):
    """Reconfigurations and time under the full model by plain loops (closed form only per move).

    Each track pays a start ramp along its state's run forward from its first candidate and a stop
    ramp along the run backward from its last one (the model's per-candidate definition).
    """
    from pipeline.planning.cost import rest_to_rest_time

    lut = {(int(w), int(s)): m for m, (w, s) in enumerate(zip(wp.tolist(), state.tolist(), strict=True))}

    def move(dq):  # straight rest-to-rest joint move on u in [0, 1], rounded up to whole periods
        ad = np.abs(dq)
        if ad.max() == 0:
            return 0.0
        lim = [min(m[d] / ad[d] for d in range(6) if ad[d] > 0) for m in (model.vmax, model.amax, model.jmax)]
        t = float(rest_to_rest_time(np.ones(1), *lim)[0])
        return math.ceil(t / model.period - 1e-9) * model.period

    def limits(i, q0, q1):  # step i -> i+1: length and path bounds
        h = model.track_dt[i] * VT
        d1 = np.abs(q1 - q0) / h
        A = min([PA] + [model.amax[d] / (2 * d1[d]) for d in range(6) if d1[d] > 0])
        J = min([PJ] + [model.jmax[d] / (3 * d1[d]) for d in range(6) if d1[d] > 0])
        return h, A, J

    def run_steps(m, direction):  # steps along m's run, away from m
        out, cur = [], m
        while (int(wp[cur]) + direction, int(state[cur])) in lut:
            nx = lut[(int(wp[cur]) + direction, int(state[cur]))]
            a, b = (cur, nx) if direction > 0 else (nx, cur)
            out.append(limits(int(wp[a]), q[a], q[b]))
            cur = nx
        return out

    def ramp(steps):
        a = j = math.inf
        cum = 0.0
        for h, A, J in steps:
            a, j, cum = min(a, A), min(j, J), cum + h
            t = VT / a + a / j if VT >= a * a / j else 2 * math.sqrt(VT / j)
            if cum >= 0.5 * VT * t:
                return 0.5 * t
        if not steps:
            return 0.0
        return 0.5 * (float(rest_to_rest_time(np.array([cum]), VT, a, j)[0]) - cum / VT)

    def start_ramp(m):
        steps = run_steps(m, +1)
        return ramp(steps) + (0.5 * model.period if steps else 0.0)

    idx = sorted(choice)
    rec, time = 0, start_ramp(choice[idx[0]])
    for i, k in itertools.pairwise(idx):
        m0, m1 = choice[i], choice[k]
        if k == i + 1 and state[m0] == state[m1]:
            dq = np.abs(q[m1] - q[m0])
            time += max(model.track_dt[i], max(dq[d] / model.vmax[d] for d in range(6)))
            continue
        rec += 1
        l0, l1 = synthetic_lift(q[m0][None])[0], synthetic_lift(q[m1][None])[0]
        time += move(l0) + move(q[m1] + l1 - q[m0] - l0) + move(l1) + model.bridge_overhead
        time += model.track_dt[i] if k == i + 1 else 0.0  # the switch step is welded
        time += ramp(run_steps(m0, -1)) + start_ramp(m1)
    time += ramp(run_steps(choice[idx[-1]], -1))
    if home is not None:
        for m in (choice[idx[0]], choice[idx[-1]]):
            lm = synthetic_lift(q[m][None])[0]
            time += move(q[m] + lm - home) + move(lm)
    return rec, time


def test_full_model_evaluate_and_best_by_cost_vs_brute_force():
    """The DP minimises the full model exactly (ramps, lifts and rounding enter as per-candidate terms)."""
    rng = np.random.default_rng(31)
    checked = 0
    for trial in range(120):
        n = int(rng.integers(2, 7))
        wp, state, q, _ = candidate_instance(
            rng, n, int(rng.integers(1, 6)), gaps=trial % 2 == 1, step=[0.01, 0.08, 0.3][trial % 3]
        )
        if wp.size == 0 or np.prod([max(1, int(np.sum(wp == i))) for i in range(n)]) > 5_000:
            continue
        model = full_model(rng, n)
        home = rng.uniform(-3, 3, 6)
        costs = [(oracle_full_time(wp, state, q, model, ch, home), ch) for ch in all_choices(wp, n)]
        rmin = min(c[0][0] for c in costs)
        tmin = min(c[0][1] for c in costs if c[0][0] == rmin)
        best = best_by_cost(wp, state, q, model, q_home=home)
        r, t = oracle_full_time(wp, state, q, model, to_choice(best.candidate), home)
        assert best.reconfigurations == r == rmin
        assert t == pytest.approx(tmin, abs=1e-9)  # the least time among the minimal sequences
        r_seam, t_seam = oracle_full_time(wp, state, q, model, to_choice(best.candidate))
        assert best.time == pytest.approx(t_seam, abs=1e-9)  # the returned time is the seam's alone
        assert best.time == pytest.approx(best.track_time + best.bridge_time)
        checked += 1
    assert checked > 60


def test_full_model_reduces_to_the_velocity_model():
    """Without acceleration, jerk, lift, ramps or rounding every move is max_j |dq_j| / v_j."""
    rng = np.random.default_rng(2)
    q0, q1 = rng.uniform(-3, 3, (50, 6)), rng.uniform(-3, 3, (50, 6))
    model = CycleTimeModel(track_dt=np.full(3, 0.1), vmax=rng.uniform(1, 3, 6), bridge_overhead=0.5)
    want = np.max(np.abs(q1 - q0) / model.vmax, axis=1)
    np.testing.assert_allclose(model.move_time(q1 - q0), want, rtol=1e-15)
    np.testing.assert_allclose(model.bridge_time(q0, q1), want + 0.5, rtol=1e-15)
    np.testing.assert_allclose(model.home_time(q0[0], q1), np.max(np.abs(q1 - q0[0]) / model.vmax, axis=1))


def test_full_model_validation():
    ok = {"track_dt": np.full(2, 0.1), "vmax": np.ones(6)}
    with pytest.raises(PlanningError, match="together"):
        CycleTimeModel(**ok, amax=np.ones(6))
    with pytest.raises(PlanningError, match="jmax"):
        CycleTimeModel(**ok, amax=np.ones(6), jmax=-np.ones(6))
    with pytest.raises(PlanningError, match="travel_speed"):
        CycleTimeModel(**ok, travel_speed=0.01, path_acc=math.inf)
    with pytest.raises(PlanningError, match="period"):
        CycleTimeModel(**ok, period=-1.0)
    with pytest.raises(PlanningError, match="lift"):
        CycleTimeModel(**ok, lift=3.0)


# ------------------------------------------------------------------------------------------------------
# random-greedy baseline
# ------------------------------------------------------------------------------------------------------


def policy_tree(sets):
    """Exact distribution and leaf counts by enumerating every random choice (independent oracle)."""
    dist, leaves = {}, {}
    n = len(sets)

    def go(i, cur, prob, count, started):
        if i == n:
            dist[count] = dist.get(count, 0) + prob
            leaves[count] = leaves.get(count, 0) + 1
            return
        s = sorted(sets[i])
        if not s:
            go(i + 1, None, prob, count, started)
        elif cur is not None and cur in s:
            go(i + 1, cur, prob, count, started)
        else:
            extra = 1 if (cur is not None or started) else 0
            for lab in s:
                go(i + 1, lab, prob * Fraction(1, len(s)), count + extra, True)

    go(0, None, Fraction(1), 0, False)
    return dist, leaves


@settings(max_examples=300, derandomize=True, deadline=None)
@given(instances())
def test_random_greedy_exact_equals_choice_tree(inst):
    sets, given_sets, _ = inst
    if not any(sets):
        with pytest.raises(PlanningError, match="reachable"):
            random_greedy_stats(given_sets)
        return
    stats = random_greedy_stats(given_sets, exact=True)
    dist, leaves = policy_tree(sets)
    assert dict(stats.distribution) == dist
    assert dict(stats.leaf_distribution) == leaves
    assert stats.leaves == sum(leaves.values())
    assert stats.mean == sum(c * p for c, p in dist.items())
    assert stats.unweighted_mean == Fraction(sum(c * v for c, v in leaves.items()), sum(leaves.values()))
    opt, _ = brute(sets)
    assert stats.optimum == opt
    assert min(dist) >= opt  # the greedy never beats the optimum
    assert stats.p_optimal == dist.get(opt, 0)
    assert stats.unweighted_p_optimal == Fraction(leaves.get(opt, 0), sum(leaves.values()))
    flt = random_greedy_stats(given_sets)
    assert set(flt.distribution) == set(dist)  # no round-off counts, none missing
    for c, p in dist.items():
        assert flt.distribution[c] == pytest.approx(float(p), abs=1e-12)


def twin_instance(seed):
    """Random intervals, each repeated as up to 32 identical runs (like 2π twins): float round-off food."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(30, 200))
    sets = [set() for _ in range(n)]
    lab = 0
    for _ in range(int(rng.integers(3, 12))):
        a = int(rng.integers(0, n))
        b = min(n - 1, a + int(rng.integers(0, n)))
        for _ in range(int(rng.integers(1, 33))):
            for i in range(a, b + 1):
                sets[i].add(lab)
            lab += 1
    return sets


def test_random_greedy_float_probabilities_nonnegative_and_normalised():
    """Float distribution: every probability >= 0, they sum to 1, on the exact support, close to exact."""
    from pipeline.planning.baselines import _greedy_dp
    from pipeline.planning.runs import build_runs, flatten_state_sets

    raw_negative = 0
    for seed in range(270, 300):
        sets = twin_instance(seed)
        flt = random_greedy_stats(sets)
        assert all(p >= 0.0 for p in flt.distribution.values()), seed
        assert math.fsum(flt.distribution.values()) == pytest.approx(1.0, abs=1e-14), seed
        assert set(flt.distribution) == set(flt.leaf_distribution), seed
        exact = random_greedy_stats(sets, exact=True)
        assert set(exact.distribution) == set(flt.distribution), seed
        for k, p in exact.distribution.items():
            assert flt.distribution[k] == pytest.approx(float(p), abs=1e-12), (seed, k)
        assert flt.mean == pytest.approx(float(exact.mean), abs=1e-12)
        wp, st_, n, _ = flatten_state_sets(sets, "test")
        raw, _ = _greedy_dp(build_runs(wp, st_, n, elements=False, dedupe=True, where="test"), "float")
        raw_negative += int(np.any(raw < 0))
    assert raw_negative >= 3  # the plain float DP does go negative on these instances


def simulate_random_greedy(sets, n_samples, seed):
    rnd = random.Random(seed)
    lists = [sorted(s) for s in sets]
    hist = {}
    for _ in range(n_samples):
        count, cur, started = 0, None, False
        for s in lists:
            if not s:
                cur = None
                continue
            if cur is None or cur not in s:
                if cur is not None or started:
                    count += 1
                cur = s[rnd.randrange(len(s))]
                started = True
        hist[count] = hist.get(count, 0) + 1
    return hist


@pytest.mark.parametrize("seed", [1, 2])
def test_random_greedy_matches_monte_carlo(seed):
    rng = np.random.default_rng(seed)
    n = 40
    sets = [set() for _ in range(n)]
    for lab in range(14):
        a = int(rng.integers(0, n))
        b = min(n - 1, a + int(rng.integers(0, 12)))
        for i in range(a, b + 1):
            sets[i].add(lab)
    sets[25] = set()  # one gap
    stats = random_greedy_stats(sets)
    samples = 20_000
    hist = simulate_random_greedy(sets, samples, seed)
    assert set(hist) <= set(stats.distribution)
    assert sum(stats.distribution.values()) == pytest.approx(1.0)
    for c, p in stats.distribution.items():
        sigma = math.sqrt(max(p * (1 - p), 1e-12) / samples)
        assert abs(hist.get(c, 0) / samples - p) <= 5 * sigma + 1e-9
    assert min(stats.distribution) >= stats.optimum
    mc_mean = sum(c * v for c, v in hist.items()) / samples
    assert abs(mc_mean - stats.mean) < 0.1


# ------------------------------------------------------------------------------------------------------
# nearest-IK and ladder baselines
# ------------------------------------------------------------------------------------------------------


def nearest_ik_oracle(wp, state, q, q_home, n):
    cand, cur = {}, None
    for i in range(n):
        ms = np.flatnonzero(wp == i).tolist()
        if not ms:
            continue
        if cur is not None and wp[cur] == i - 1:
            same = [m for m in ms if state[m] == state[cur]]
            if same:
                cur = same[0]
                cand[i] = cur
                continue
        ref = q_home if cur is None else q[cur]
        d = [float(np.linalg.norm(q[m] - ref)) for m in ms]
        cur = ms[int(np.argmin(d))]
        cand[i] = cur
    return cand


def test_baselines_on_random_instances():
    rng = np.random.default_rng(21)
    for trial in range(60):
        n = int(rng.integers(3, 25))
        wp, state, q, model = candidate_instance(rng, n, int(rng.integers(2, 7)), gaps=trial % 3 == 0)
        if wp.size == 0:
            continue
        opt = solve_tntp([set(state[wp == i].tolist()) for i in range(n)]).reconfigurations
        q_home = rng.uniform(-3, 3, 6)
        nik = nearest_ik_greedy(wp, state, q, q_home, model)
        assert to_choice(nik.candidate) == nearest_ik_oracle(wp, state, q, q_home, n)
        assert nik.reconfigurations >= opt
        lad = min_distance_ladder(wp, state, q, model)
        assert lad.reconfigurations >= opt
        best = best_by_cost(wp, state, q, model)
        for other in (best, nik):
            assert lad.joint_distance <= other.joint_distance + 1e-9
        assert oracle_cost(wp, state, q, model, to_choice(lad.candidate))[2] == pytest.approx(
            lad.joint_distance
        )
        if n <= 6:
            dmin = min(oracle_cost(wp, state, q, model, ch)[2] for ch in all_choices(wp, n))
            assert lad.joint_distance == pytest.approx(dmin, abs=1e-12)


def test_best_by_cost_scales_without_pairs_blowup():
    """Large instance: the result is still minimal in reconfigurations and never slower than the paper's
    greedy sequence evaluated under the same model (the greedy sequence is one of the candidates)."""
    rng = np.random.default_rng(8)
    wp, state, q, model = candidate_instance(rng, 400, 60, gaps=False, step=0.02)
    sets = [set(state[wp == i].tolist()) for i in range(400)]
    sol = solve_tntp(sets)
    best = best_by_cost(wp, state, q, model)
    assert best.reconfigurations == sol.reconfigurations
    lut = {(int(w), int(s)): m for m, (w, s) in enumerate(zip(wp.tolist(), state.tolist(), strict=True))}
    greedy = np.array([lut[(i, lab)] if lab is not None else -1 for i, lab in enumerate(sol.sequence)])
    g = evaluate_path(wp, state, q, model, greedy)
    assert g.reconfigurations == sol.reconfigurations
    assert best.time <= g.time + 1e-9


def test_random_greedy_leaves_beyond_int64_closed_form():
    """Touching blocks, block j offering c_j states that all end with the block: every greedy run picks
    one state per block, so leaves = prod c_j, each with exactly k - 1 reconfigurations (the optimum)."""
    cs = [3, 5, 7, 4, 6, 2] * 7
    sets, lab = [], 0
    for c in cs:
        block = set(range(lab, lab + c))
        lab += c
        sets += [block, set(block)]
    k = len(cs)
    stats = random_greedy_stats(sets)
    assert math.prod(cs) > 2**64
    assert stats.leaves == math.prod(cs)
    assert dict(stats.leaf_distribution) == {k - 1: math.prod(cs)}
    assert stats.optimum == k - 1
    assert stats.p_optimal == pytest.approx(1.0)
    assert stats.unweighted_p_optimal == 1


def test_duplicate_labels_in_lists_count_once():
    sets = [[1, 1, 2], [2, 2], [3]]
    clean = [{1, 2}, {2}, {3}]
    a, b = solve_tntp(sets), solve_tntp(clean)
    assert (a.reconfigurations, a.num_optimal, a.sequence) == (b.reconfigurations, b.num_optimal, b.sequence)
    ra, rb = random_greedy_stats(sets, exact=True), random_greedy_stats(clean, exact=True)
    assert dict(ra.distribution) == dict(rb.distribution) == {1: Fraction(1, 2), 2: Fraction(1, 2)}


def test_public_names_resolve():
    import pipeline.planning.tntp as mod

    for name in mod.__all__:
        assert getattr(mod, name) is not None
