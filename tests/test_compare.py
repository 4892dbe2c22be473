"""``seamplan compare`` (paper Table II) on the bundled tee, checked against independent computations."""

import json
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import TEE, assert_one_line_error, seamplan
from typer.testing import CliRunner

from pipeline import tntp
from pipeline.app.compare import METHODS, compare_seam, path_metrics, random_greedy_path, straight_moves
from pipeline.app.planner import cycle_time_model
from pipeline.cli import app

BASELINES = ("nearest_ik", "ladder", "random_greedy_sample")


@pytest.fixture(scope="module")
def planned(tee_job):
    """The session's planned tee: its context, its (only) seam plan and that seam's comparison."""
    ctx, sp = tee_job.context, tee_job.seam_plans[0]
    return ctx, sp, compare_seam(ctx, sp)


def test_ours_is_optimal_and_never_worse_than_a_baseline(planned):
    ctx, sp, sc = planned
    optimum = tntp.solve_tntp(sp.states.state_sets()).reconfigurations  # independent DP call
    assert sc.methods["ours"].reconfigurations == optimum == sc.optimum
    for k in BASELINES:
        assert sc.methods["ours"].reconfigurations <= sc.methods[k].reconfigurations, k
    assert min(sc.random_greedy.distribution) == optimum
    assert list(sc.methods) == list(METHODS)


def test_estimated_times_are_home_to_home_and_ours_is_least(planned):
    """Every method's time = its seam estimate + home moves re-derived from its end configurations;
    ours minimises exactly that among the sequences with its (minimal) reconfiguration count."""
    ctx, sp, sc = planned
    model = cycle_time_model(ctx, sp.states)
    c = sp.states.candidates
    paths = {"ours": sp.best, "nearest_ik": sp.baselines["nearest_ik"], "ladder": sp.baselines["ladder"]}
    for k, p in paths.items():
        seam = tntp.evaluate_path(c.waypoint, sp.states.state, c.q, model, p.candidate)
        q = c.q[p.candidate[p.candidate >= 0]]
        home = model.home_time(ctx.home, q[[0, -1]]).sum()
        assert sc.methods[k].estimated_time == pytest.approx(seam.time + home, rel=1e-12), k
    ours = sc.methods["ours"]
    for k in BASELINES:
        if sc.methods[k].reconfigurations == ours.reconfigurations:
            assert ours.estimated_time <= sc.methods[k].estimated_time + 1e-9, k


def test_random_greedy_distribution_is_exact_and_consistent(planned):
    _ctx, sp, sc = planned
    rg = sc.random_greedy
    assert sum(rg.distribution.values()) == 1  # exact Fractions
    assert all(p > 0 for p in rg.distribution.values())
    assert rg.mean == sum(k * p for k, p in rg.distribution.items())
    assert rg.mean >= sc.methods["ours"].reconfigurations
    assert rg.p_optimal == rg.distribution[rg.optimum]
    assert sum(rg.leaf_distribution.values()) == rg.leaves
    assert rg.unweighted_p_optimal == Fraction(rg.leaves_optimal, rg.leaves)
    # the planner's float statistics agree with the exact ones
    fl = sp.baselines["random_greedy"]
    assert float(rg.mean) == pytest.approx(fl.mean, rel=1e-9)
    assert float(rg.p_optimal) == pytest.approx(fl.p_optimal, rel=1e-9)


def test_sampled_random_greedy_matches_the_exact_distribution(planned):
    """Monte Carlo of the per-waypoint sampler vs the DP over probabilities (two independent codes)."""
    ctx, sp, sc = planned
    model = cycle_time_model(ctx, sp.states)
    n = 300
    counts = np.array([random_greedy_path(sp.states, model, seed).reconfigurations for seed in range(n)])
    rg = sc.random_greedy
    assert set(counts.tolist()) <= set(rg.distribution)
    mean, p = float(rg.mean), float(rg.p_optimal)
    var = sum(float(q) * (k - mean) ** 2 for k, q in rg.distribution.items())
    assert abs(counts.mean() - mean) < 4.5 * np.sqrt(var / n)
    assert abs((counts == rg.optimum).mean() - p) < 4.5 * np.sqrt(p * (1 - p) / n)


def test_cycle_time_model_is_the_planners(planned):
    ctx, sp, _sc = planned
    c = sp.states.candidates
    again = tntp.evaluate_path(c.waypoint, sp.states.state, c.q, cycle_time_model(ctx, sp.states), sp.chosen)
    assert again.time == pytest.approx(sp.best.time, rel=1e-12)


def test_efficiencies_in_unit_interval_and_lengths_consistent(planned):
    _ctx, sp, sc = planned
    for k, m in sc.methods.items():
        assert 0 < m.efficiency_t <= 1, k
        assert 0 < m.efficiency_j <= 1, k
        assert m.tcp_tracking_length <= m.tcp_length
        assert m.joint_tracking_length <= m.joint_length
        assert m.joint_length_5 <= m.joint_length + 1e-12
        assert len(m.reconfiguration_s) == m.reconfigurations
        assert m.estimated_time == pytest.approx(m.track_time + m.bridge_time + m.home_time)
        assert m.home_time > 0  # every method pays the approach from and the return to home
    # joint length = tntp's own sum of L2 steps
    assert sc.methods["ours"].joint_length == pytest.approx(sp.best.joint_distance, rel=1e-12)
    assert sc.methods["ladder"].joint_length == pytest.approx(
        sp.baselines["ladder"].joint_distance, rel=1e-12
    )
    # the ladder minimises total joint distance over all candidate paths
    assert sc.methods["ladder"].joint_length <= min(m.joint_length for m in sc.methods.values()) + 1e-9


def test_tcp_lengths_against_targets_and_pinocchio_fk(planned):
    """Tracking length = chords between the IK targets; moves re-sampled 10x finer with pinocchio FK."""
    ctx, sp, sc = planned
    st = sp.states
    ch = sp.chosen
    idx = np.flatnonzero(ch >= 0)
    same = (np.diff(idx) == 1) & (st.state[ch[idx[:-1]]] == st.state[ch[idx[1:]]])
    P = st.Ts_world_tcp[idx, :3, 3]
    chords = np.linalg.norm(np.diff(P, axis=0), axis=1)
    m = sc.methods["ours"]
    assert m.tcp_tracking_length == pytest.approx(chords[same].sum(), rel=1e-9)
    assert m.seam_tracked_length == pytest.approx(np.diff(st.s[idx])[same].sum(), rel=1e-12)
    q = st.candidates.q
    total = chords[same].sum()
    for a, b in zip(idx[:-1][~same], idx[1:][~same], strict=True):
        u = np.linspace(0.0, 1.0, 2001)[:, None]
        Q = q[ch[a]] + u * (q[ch[b]] - q[ch[a]])
        Pm = np.array([ctx.robot.fk_tcp(x, ctx.tool)[:3, 3] for x in Q])
        total += np.linalg.norm(np.diff(Pm, axis=0), axis=1).sum()
    assert m.tcp_length == pytest.approx(total, rel=2e-3)


def test_bounding_boxes_contain_what_they_claim(planned):
    _ctx, sp, sc = planned
    st = sp.states
    reach = st.Ts_world_tcp[sp.chosen >= 0, :3, 3]
    for k, m in sc.methods.items():
        tb, rb = m.tcp_bbox, m.robot_bbox
        assert np.all(reach >= tb[0] - 1e-9) and np.all(reach <= tb[1] + 1e-9), k
        assert np.all(rb[0] <= tb[0] + 1e-12) and np.all(rb[1] >= tb[1] - 1e-12), k
        assert np.all(rb[0] <= 1e-9) and np.all(rb[1] >= -1e-9), k  # base_link origin = world origin


def test_straight_moves_endpoints_and_step():
    rng = np.random.default_rng(4)
    q0, q1 = rng.uniform(-3, 3, (5, 6)), rng.uniform(-3, 3, (5, 6))
    Q, move = straight_moves(q0, q1, 0.05)
    for k in range(5):
        Qk = Q[move == k]
        np.testing.assert_allclose(Qk[0], q0[k])
        np.testing.assert_allclose(Qk[-1], q1[k])
        assert np.abs(np.diff(Qk, axis=0)).max() <= 0.05 + 1e-12
        t = (Qk - q0[k]) @ (q1[k] - q0[k]) / np.dot(q1[k] - q0[k], q1[k] - q0[k])
        np.testing.assert_allclose(q0[k] + t[:, None] * (q1[k] - q0[k]), Qk, atol=1e-12)


def test_single_run_has_efficiency_one(planned):
    """A path without reconfiguration: every metric is tracking (tiny synthetic seam on the real robot)."""
    ctx, sp, _sc = planned
    c = sp.states.candidates
    i0, i1 = max(sp.runs(), key=lambda r: r[1] - r[0])
    n = min(5, i1 - i0 + 1)
    assert n >= 2
    m_idx = sp.chosen[i0 : i0 + n]
    fake = SimpleNamespace(
        candidates=SimpleNamespace(q=c.q[m_idx]),
        state=np.zeros(n, dtype=np.int64),
        s=np.asarray(sp.states.s[i0 : i0 + n]),
    )
    model = tntp.CycleTimeModel(track_dt=np.full(n - 1, 0.1), vmax=ctx.robot.vel)
    path = tntp.evaluate_path(np.arange(n), fake.state, fake.candidates.q, model, np.arange(n))
    m = path_metrics("ours", fake, path, ctx.robot, ctx.tool)
    assert m.reconfigurations == 0
    assert m.efficiency_t == 1.0 and m.efficiency_j == 1.0
    assert m.tcp_tracking_length == m.tcp_length > 0


def test_cli_json_has_documented_keys(planned):
    _ctx, _sp, sc = planned
    r = seamplan("compare", TEE, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"name", "spec", "robot", "tool", "max_step", "seams"} <= set(d)
    s = d["seams"][0]
    assert {"seam", "length", "waypoints", "optimum", "num_optimal", "methods", "random_greedy"} <= set(s)
    assert set(s["methods"]) == set(METHODS)
    keys = {
        "reconfigurations",
        "estimated_time",
        "home_time",
        "tcp_tracking_length",
        "tcp_length",
        "efficiency_t",
        "joint_tracking_length",
        "joint_length",
        "joint_length_5",
        "efficiency_j",
        "tcp_bbox",
        "robot_bbox",
    }
    for m in s["methods"].values():
        assert keys <= set(m)
        assert {"min", "max", "size", "volume"} <= set(m["tcp_bbox"])
    assert s["methods"]["ours"]["reconfigurations"] == sc.optimum
    rg = s["random_greedy"]
    assert sum(Fraction(v) for v in rg["distribution_exact"].values()) == 1
    assert rg["mean"] == pytest.approx(float(sc.random_greedy.mean))


def test_cli_text_table():
    r = CliRunner().invoke(app, ["compare", str(TEE)], env={"COLUMNS": "220"})
    assert r.exit_code == 0, r.output
    for word in ("ours", "nearest-IK", "Descartes", "random-greedy", "eff. T", "optimum"):
        assert word in r.output


def test_cli_missing_spec_is_one_line_exit_2(tmp_path):
    missing = tmp_path / "nope.yaml"
    assert_one_line_error(seamplan("compare", missing), 2, missing)
