"""Physical branches (2π twins merged) and num_optimal_physical, against independent oracles.

Oracles: physical labels from the dense candidate-level graph (every pair of twins, every wrapped-close
pair at consecutive waypoints; scipy components); counts by brute force over every per-waypoint
sequence on small random instances, and by enumerating every real optimal list on the bundled seams.
"""

import itertools
import json
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import TEE
from rich.console import Console
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from typer.testing import CliRunner

from pipeline.app.planner import load_context, plan_seam
from pipeline.cell.load import load_spec
from pipeline.cli import app
from pipeline.cli.cmd_plan import print_summary
from pipeline.errors import PlanningError
from pipeline.planning.physical import (
    physical_branches,
    physical_labels,
    physical_state_sets,
)
from pipeline.planning.tntp import solve_tntp
from pipeline.resources import workpieces_dir

TWO_PI = 2 * np.pi


def _wrap(x):
    return (np.asarray(x) + np.pi) % TWO_PI - np.pi


# ----------------------------------------------------------------------------------------------------------
# oracles
# ----------------------------------------------------------------------------------------------------------


def oracle_labels(q, wp, spin, branch, state, eps):
    """Physical label per state from the dense candidate graph, numbered by first state (definition)."""
    m = len(q)
    u, v = [np.arange(m)], [np.arange(m)]
    starts = np.searchsorted(wp, np.arange(wp.max() + 2))
    for i in range(len(starts) - 1):
        a = np.arange(starts[i], starts[i + 1])
        # twins: same spin and branch (they must be equal modulo 2π)
        same = (spin[a][:, None] == spin[a][None]) & (branch[a][:, None] == branch[a][None])
        x, y = np.nonzero(same)
        assert np.abs(_wrap(q[a[x]] - q[a[y]])).max(initial=0) < 1e-9
        u.append(a[x])
        v.append(a[y])
        if i + 2 < len(starts):
            b = np.arange(starts[i + 1], starts[i + 2])
            close = np.abs(_wrap(q[b][None] - q[a][:, None])).max(axis=2) < eps
            x, y = np.nonzero(close)
            u.append(a[x])
            v.append(b[y])
    for s in np.unique(state):  # each state is one chain of candidates
        c = np.flatnonzero(state == s)
        u.append(c)
        v.append(np.full(len(c), c[0]))
    u, v = np.concatenate(u), np.concatenate(v)
    _, comp = connected_components(coo_matrix((np.ones(len(u)), (u, v)), shape=(m, m)), directed=False)
    n_states = int(state.max()) + 1
    of_state = {}
    for c in range(m):
        assert of_state.setdefault(int(state[c]), comp[c]) == comp[c]
    names: dict = {}
    return np.array([names.setdefault(of_state[s], len(names)) for s in range(n_states)])


def per_waypoint(wp, labels_of_candidates, n):
    return [sorted(set(labels_of_candidates[wp == i].tolist())) for i in range(n)]


def merged(seq):
    return tuple(x for j, x in enumerate(seq) if j == 0 or seq[j - 1] != x)


def brute_force(sets, phys):
    """Per part: (real optimal lists, distinct physical lists) over every per-waypoint sequence."""
    n = len(sets)
    parts, i = [], 0
    while i < n:
        if sets[i]:
            j = i
            while j + 1 < n and sets[j + 1]:
                j += 1
            parts.append((i, j))
            i = j + 1
        else:
            i += 1
    out = []
    for a, b in parts:
        seqs = list(itertools.product(*sets[a : b + 1]))
        cost = [sum(x != y for x, y in itertools.pairwise(s)) for s in seqs]
        best = min(cost)
        opt = [s for s, c in zip(seqs, cost, strict=True) if c == best]
        out.append(({merged(s) for s in opt}, {merged([phys[x] for x in s]) for s in opt}, best))
    return out


def greedy_leaves(sets):
    """Leaves of the random-greedy choice tree by walking it: {reconfigurations: leaves}."""
    n = len(sets)
    reach = [i for i in range(n) if sets[i]]
    out: dict[int, int] = {}
    stack = [(reach[0], None, 0)]  # (waypoint, current label, reconfigurations so far)
    while stack:
        i, cur, cnt = stack.pop()
        while i < n and cur is not None and cur in sets[i]:  # keep the label while it continues
            i += 1
        if i < n and not sets[i]:  # a gap: the next pick, if any, counts one
            i = next((j for j in reach if j > i), n)
            cur, cnt = None, cnt + (i < n)
        if i == n:
            out[cnt] = out.get(cnt, 0) + 1
            continue
        for lab in sets[i]:  # a pick: free at the start and after a gap, else one reconfiguration
            stack.append((i + 1, lab, cnt + (cur is not None)))
    return out


# ----------------------------------------------------------------------------------------------------------
# small random instances
# ----------------------------------------------------------------------------------------------------------

EPS = 0.5
SHIFTS = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [1, -1]])


def random_instance(rng, limit=4000):
    """Chains of physical solutions with 2π twins that come and go; None if rejected (ambiguous, large)."""
    n = int(rng.integers(3, 8))
    rows = []  # (waypoint, spin, branch, q)
    prev = None
    for c in range(int(rng.integers(1, 4))):
        if prev is not None and prev[1] < n - 1 and rng.random() < 0.3:
            f = prev[1] + 1  # hand-off: another branch id continues where the last chain ended
            u0 = prev[2] + prev[3] * (prev[1] - prev[0] + 1) + rng.uniform(-0.1, 0.1, 6)
        else:
            f = int(rng.integers(0, n))
            u0 = rng.uniform(-np.pi, np.pi, 6)
        last = int(rng.integers(f, n))
        vel = rng.uniform(-0.2, 0.2, 6)
        spin = int(rng.integers(0, 2))
        prev = (f, last, u0, vel)
        for k in rng.choice(len(SHIFTS), size=int(rng.integers(1, 4)), replace=False):
            shift = np.zeros(6)
            shift[:2] = TWO_PI * SHIFTS[k]
            style = rng.integers(3)
            if style == 0:
                alive = np.arange(f, last + 1)
            elif style == 1:
                a = int(rng.integers(f, last + 1))
                alive = np.arange(a, int(rng.integers(a, last + 1)) + 1)
            else:
                alive = np.flatnonzero(rng.random(n) < 0.7)
                alive = alive[(alive >= f) & (alive <= last)]
            for i in alive:
                rows.append((int(i), spin, c, u0 + vel * (i - f) + shift))
    if not rows:
        return None
    rows.sort(key=lambda r: r[0])
    wp = np.array([r[0] for r in rows])
    spin = np.array([r[1] for r in rows])
    branch = np.array([r[2] for r in rows])
    q = np.array([r[3] for r in rows])
    # the planner's continuity (unwrapped), labelled here independently: chains of links, rule 3 enforced
    succ = {}
    pred = {}
    for a in range(len(q)):
        for b in np.flatnonzero(wp == wp[a] + 1):
            if np.abs(q[a] - q[b]).max() < EPS:
                if a in succ or b in pred:
                    return None  # ambiguous: not a valid labelling
                succ[a], pred[b] = b, a
    state = np.full(len(q), -1)
    k = 0
    for a in range(len(q)):
        if a not in pred:
            b = a
            while True:
                state[b] = k
                if b not in succ:
                    break
                b = succ[b]
            k += 1
    sets = per_waypoint(wp, state, n)
    if np.prod([max(len(s), 1) for s in sets], dtype=float) > limit:
        return None
    cands = SimpleNamespace(q=q, waypoint=wp, spin=spin, branch=branch, n_waypoints=n)
    return SimpleNamespace(candidates=cands, state=state, n_states=k, sets=sets)


def test_random_instances_match_brute_force():
    rng = np.random.default_rng(20251)
    checked = lower_min = twin_switch = 0
    while checked < 250:
        inst = random_instance(rng)
        if inst is None:
            continue
        c = inst.candidates
        sol = solve_tntp([np.array(s, dtype=np.int64) for s in inst.sets])
        pb = physical_branches(inst, sol, EPS)
        lab = oracle_labels(c.q, c.waypoint, c.spin, c.branch, inst.state, EPS)
        np.testing.assert_array_equal(pb.label, lab)
        assert pb.n_physical == lab.max() + 1
        assert [s.tolist() for s in pb.state_sets] == per_waypoint(c.waypoint, lab[inst.state], c.n_waypoints)
        bf = brute_force(inst.sets, lab)
        assert sol.part_num_optimal == tuple(len(real) for real, _, _ in bf)  # the oracle is sound
        assert pb.part_num_optimal == tuple(len(phys) for _, phys, _ in bf)
        assert pb.num_optimal == int(np.prod([len(p) for _, p, _ in bf])) <= sol.num_optimal
        # the alternative definition, solve_tntp on physical labels, is not this count
        alt = solve_tntp(list(pb.state_sets))
        assert alt.switches <= sol.switches
        lower_min += alt.switches < sol.switches
        if alt.switches == sol.switches:  # then every projection is optimal there (module docstring)
            assert pb.num_optimal <= alt.num_optimal
        # optimal lists with a switch between twins (their projection is shorter)
        twin_switch += any(len(merged([lab[x] for x in r])) < len(r) for real, _, _ in bf for r in real)
        checked += 1
    # the random instances do reach the cases the definition is about (the case of equal minima with
    # more lists on physical labels is test_physical_dp_would_count_a_list_that_is_not_optimal)
    assert lower_min > 0 and twin_switch > 0, (lower_min, twin_switch)


def _two_twins(with_single_state: bool):
    """Twins A (0..5) and B (3..9) of one branch, optionally a second branch Q on 0..9."""
    rows = []
    for i in range(10):
        if i <= 5:
            rows.append((i, 0, 0, 0.05 * i))
        if i >= 3:
            rows.append((i, 0, 0, 0.05 * i + TWO_PI))
        if with_single_state:
            rows.append((i, 0, 1, 2.0 - 0.05 * i))
    rows.sort(key=lambda r: r[0])
    q = np.zeros((len(rows), 6))
    q[:, 0] = [r[3] for r in rows]
    wp = np.array([r[0] for r in rows])
    branch = np.array([r[2] for r in rows])
    kind = [(r[2], r[3] >= np.pi) for r in rows]  # (branch, twin B)
    names: dict = {}
    state = np.array([names.setdefault(k, len(names)) for k in kind])
    cands = SimpleNamespace(q=q, waypoint=wp, spin=np.zeros(len(q), int), branch=branch, n_waypoints=10)
    sets = per_waypoint(wp, state, 10)
    return SimpleNamespace(candidates=cands, state=state, n_states=len(names), sets=sets)


def test_twin_switch_is_a_real_reconfiguration_but_one_physical_list():
    inst = _two_twins(with_single_state=False)
    sol = solve_tntp([np.array(s) for s in inst.sets])
    pb = physical_branches(inst, sol, 0.1)
    assert pb.n_physical == 1 and sol.reconfigurations == 1  # A then B: unwinding 2π is a reconfiguration
    assert sol.num_optimal == 1 and pb.num_optimal == 1
    assert solve_tntp(list(pb.state_sets)).reconfigurations == 0  # free on physical labels: not the count


def test_physical_dp_would_count_a_list_that_is_not_optimal():
    inst = _two_twins(with_single_state=True)
    sol = solve_tntp([np.array(s) for s in inst.sets])
    pb = physical_branches(inst, sol, 0.1)
    assert pb.n_physical == 2 and sol.reconfigurations == 0 and sol.num_optimal == 1  # only Q covers all
    assert pb.num_optimal == 1
    alt = solve_tntp(list(pb.state_sets))
    assert (alt.reconfigurations, alt.num_optimal) == (0, 2)  # A+B would count as a second optimum


def test_not_twins_is_an_error():
    cands = SimpleNamespace(
        q=np.array([[0.0] * 6, [TWO_PI + 0.1] + [0.0] * 5]),
        waypoint=np.array([0, 0]),
        spin=np.array([0, 0]),
        branch=np.array([3, 3]),
    )
    with pytest.raises(PlanningError, match="not twins"):
        physical_labels(cands, np.array([0, 1]), 2, 0.1)
    with pytest.raises(PlanningError, match="eps_cont"):
        physical_labels(cands, np.array([0, 1]), 2, 4.0)


def test_physical_state_sets_of_nothing():
    sets = physical_state_sets(np.zeros(0, int), np.zeros(0, int), np.zeros(0, int), 3)
    assert [s.size for s in sets] == [0, 0, 0]


# ----------------------------------------------------------------------------------------------------------
# bundled seams
# ----------------------------------------------------------------------------------------------------------


def _check_seam(sp, eps):
    """num_optimal_physical of a planned seam = distinct projections of every real optimal list."""
    st, c = sp.states, sp.states.candidates
    lab = oracle_labels(
        np.asarray(c.q), np.asarray(c.waypoint), np.asarray(c.spin), np.asarray(c.branch), st.state, eps
    )
    np.testing.assert_array_equal(sp.physical.label, lab)
    lists = {tuple(merged([lab[s] for s in part]) for part in item) for item in sp.solution.iter_optimal()}
    assert sp.physical.num_optimal == len(lists) <= sp.solution.num_optimal
    return lab


def test_tee_1024_optimal_sequences_are_one_physical_list(tee_job):
    ctx, sp = tee_job.context, tee_job.seam_plans[0]
    lab = _check_seam(sp, ctx.cell.planner.eps_cont)
    assert sp.solution.num_optimal == 1024
    assert sp.physical.num_optimal == 1
    assert sp.physical.num_optimal < sp.solution.num_optimal
    # the one physical list: its two branches, each realised by 32 twin states of the optimal lists
    used = {s for item in sp.solution.iter_optimal() for part in item for s in part}
    assert len({lab[s] for s in used}) == 2 and len(used) == 64


@pytest.mark.parametrize("name", ["lateral", "paper_path"])
def test_bundled_seams_against_enumeration(name):
    ctx = load_context(load_spec(workpieces_dir() / f"{name}.yaml"))
    for seam in ctx.seams:
        sp = plan_seam(ctx, seam)
        _check_seam(sp, ctx.cell.planner.eps_cont)
        assert sp.physical.num_optimal < sp.solution.num_optimal  # their twins: far fewer physical lists


def test_plan_json_has_both_counts(tee_job):
    on_disk = json.loads(tee_job.plan_json.read_text())
    for s in (tee_job.summary, on_disk):
        assert isinstance(s["num_optimal"], str) and isinstance(s["num_optimal_physical"], str)
        for seam, sp in zip(s["seams"], tee_job.seam_plans, strict=True):
            assert seam["num_optimal"] == str(sp.solution.num_optimal)
            assert seam["num_optimal_physical"] == str(sp.physical.num_optimal)
        prod = 1
        for seam in s["seams"]:
            prod *= int(seam["num_optimal_physical"])
        assert s["num_optimal_physical"] == str(prod)
    console = Console(record=True, width=200)
    print_summary(tee_job.summary, console)
    text = console.export_text()
    assert "optimal branch sequences 1024 (1 physical" in text


def test_compare_shows_both_counts_and_physical_paper_statistics(tee_job):
    ctx, sp = tee_job.context, tee_job.seam_plans[0]
    r = CliRunner().invoke(app, ["compare", str(TEE), "--json"])
    assert r.exit_code == 0, r.output
    s = json.loads(r.stdout)["seams"][0]
    assert s["num_optimal"] == str(sp.solution.num_optimal)
    assert s["num_optimal_physical"] == str(sp.physical.num_optimal)
    # the paper-style statistics on physical labels, against a walk of the greedy choice tree
    c = sp.states.candidates
    lab = _check_seam(sp, ctx.cell.planner.eps_cont)
    sets = per_waypoint(np.asarray(c.waypoint), lab[sp.states.state], c.n_waypoints)
    leaves = greedy_leaves(sets)
    rp = s["random_greedy_physical"]
    assert rp["leaves"] == str(sum(leaves.values()))
    assert {int(k): int(v) for k, v in rp["leaf_distribution"].items()} == leaves
    opt = rp["optimum"]
    assert Fraction(rp["unweighted_p_optimal_exact"]) == Fraction(leaves.get(opt, 0), sum(leaves.values()))
    assert opt == solve_tntp([np.array(x, dtype=np.int64) for x in sets]).reconfigurations
    assert int(s["random_greedy"]["leaves"]) > int(rp["leaves"])  # twins multiply the leaves
    r = CliRunner().invoke(app, ["compare", str(TEE)], env={"COLUMNS": "220"})
    assert r.exit_code == 0, r.output
    assert f"{sp.solution.num_optimal} optimal sequences ({sp.physical.num_optimal} physical" in r.output
    assert "physical labels (2π twins merged)" in r.output
    assert f"over the {sum(leaves.values())} leaves" in r.output
