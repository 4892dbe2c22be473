"""Tests for pipeline.robot.ik against independent oracles.

Oracles: ``ur_analytic_ik`` (C++ FK and IK, test-only), brute-force enumeration of 2 pi shifts,
the joint values the poses were generated from, and the sign definitions of the branch bits.
Joint limits are literal arrays (UR ur_description: +-2 pi, elbow +-pi), not read from pipeline.robot.model.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import ur_analytic_ik

from pipeline.errors import RobotModelError
from pipeline.geometry.transforms import rotation_angle
from pipeline.robot.ik import (
    BRANCH_NAMES,
    IkSolutions,
    UrDH,
    expand_shifts,
    fk_dh,
    ik_branches,
    solve_ik,
    wrap_to_pi,
)

TWO_PI = 2.0 * np.pi

# public DH values (m), literal
DH = {
    "ur5": UrDH(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823),  # CB3
    "ur5e": UrDH(d1=0.1625, a2=-0.425, a3=-0.3922, d4=0.1333, d5=0.0997, d6=0.0996),
    "ur10e": UrDH(d1=0.1807, a2=-0.6127, a3=-0.57155, d4=0.17415, d5=0.11985, d6=0.11655),
}
ORACLE = {"ur5": ur_analytic_ik.ur5, "ur5e": ur_analytic_ik.ur5e, "ur10e": ur_analytic_ik.ur10e}
# ur_description limits (the same for the three arms): +-2 pi, elbow +-pi
UPPER = np.array([TWO_PI, TWO_PI, np.pi, TWO_PI, TWO_PI, TWO_PI])
LOWER = -UPPER

ROBOTS = list(DH)
TOL = 1e-9  # [m] and [rad], regular poses
TOL_SING = 1e-7  # [m] and [rad], poses within 1e-7 rad of a singularity


def oracle_fk(robot: str, Q: np.ndarray) -> np.ndarray:
    fk = ORACLE[robot].forward_kinematics
    return np.array([fk(*map(float, q)) for q in Q])


def pose_errors(dh: UrDH, Q: np.ndarray, Ts_target: np.ndarray, chunk: int = 100_000) -> tuple[float, float]:
    """Max position error [m] and rotation error [rad] of fk_dh(Q) vs targets, chunked for memory."""
    ep, er = 0.0, 0.0
    for s in range(0, Q.shape[0], chunk):
        T = fk_dh(dh, Q[s : s + chunk])
        Tt = Ts_target[s : s + chunk]
        assert np.isfinite(T).all()
        ep = max(ep, float(np.abs(T[:, :3, 3] - Tt[:, :3, 3]).max(initial=0.0)))
        er = max(er, float(rotation_angle(T[:, :3, :3], Tt[:, :3, :3]).max(initial=0.0)))
    return ep, er


def random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(LOWER, UPPER, size=(n, 6))


def ang_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| modulo 2 pi [rad], elementwise."""
    return np.abs(wrap_to_pi(a - b))


# --- FK


def test_oracle_dh_identity() -> None:
    """ur_analytic_ik.ur5 is the CB3 UR5 (not the e-series) -- checked by FK, not by reading its source."""
    rng = np.random.default_rng(1)
    Q = random_q(rng, 200)
    To = oracle_fk("ur5", Q)
    assert np.abs(fk_dh(DH["ur5"], Q) - To).max() < 1e-12
    assert np.abs(fk_dh(DH["ur5e"], Q) - To).max() > 1e-2


@pytest.mark.parametrize("robot", ROBOTS)
def test_fk_matches_oracle(robot: str) -> None:
    rng = np.random.default_rng(2)
    Q = random_q(rng, 2000)
    To = oracle_fk(robot, Q)
    T = fk_dh(DH[robot], Q)
    assert T.shape == (2000, 4, 4)
    assert np.abs(T - To).max() < 1e-12
    # single-configuration form
    assert fk_dh(DH[robot], Q[0]).shape == (4, 4)
    assert np.abs(fk_dh(DH[robot], Q[0]) - To[0]).max() < 1e-12


def test_fk_zero_pose_by_hand() -> None:
    """At q = 0 the UR arm is stretched along -x of base: hand-derived from the DH table."""
    dh = DH["ur5"]
    T = fk_dh(dh, np.zeros(6))
    p = np.array([dh.a2 + dh.a3, -(dh.d4 + dh.d6), dh.d1 - dh.d5])
    assert np.abs(T[:3, 3] - p).max() < 1e-12
    # tool0 z points along -y of base (out of the flange), x along -x
    assert np.abs(T[:3, 2] - [0.0, -1.0, 0.0]).max() < 1e-12
    assert np.abs(T[:3, 0] - [1.0, 0.0, 0.0]).max() < 1e-12


# --- IK: FK(IK(T)) = T


@pytest.mark.parametrize("robot", ROBOTS)
def test_fk_of_every_solution_matches(robot: str) -> None:
    dh = DH[robot]
    rng = np.random.default_rng(3)
    Q0 = random_q(rng, 5000)
    Ts = fk_dh(dh, Q0)
    sol = solve_ik(dh, Ts, LOWER, UPPER)
    assert sol.q.shape[0] > 5000 * 8  # many shifted configurations
    assert np.isfinite(sol.q).all()
    ep, er = pose_errors(dh, sol.q, Ts[sol.pose])
    assert ep < TOL and er < TOL
    ep, er = pose_errors(dh, sol.q_phys, Ts[sol.pose_phys])
    assert ep < TOL and er < TOL
    # every shifted configuration lies inside the limits and is its parent + 2 pi k
    assert ((sol.q >= LOWER) & (sol.q <= UPPER)).all()
    k = (sol.q - sol.q_phys[sol.parent]) / TWO_PI
    assert np.abs(k - np.rint(k)).max() < 1e-12
    assert (sol.pose == sol.pose_phys[sol.parent]).all() and (sol.branch == sol.branch_phys[sol.parent]).all()


@pytest.mark.parametrize("robot", ROBOTS)
def test_branch_output_contract(robot: str) -> None:
    dh = DH[robot]
    rng = np.random.default_rng(4)
    Ts = fk_dh(dh, random_q(rng, 500))
    q, valid = ik_branches(dh, Ts)
    assert q.shape == (500, 8, 6) and valid.shape == (500, 8) and valid.dtype == bool
    assert ((q > -np.pi) & (q <= np.pi)).all()
    assert (q[~valid] == 0.0).all()
    # the shoulder and wrist branches of a pose generated by FK always exist
    assert valid.any(axis=1).all()
    q1, v1 = ik_branches(dh, Ts[7])
    assert q1.shape == (8, 6) and np.array_equal(q1, q[7]) and np.array_equal(v1, valid[7])


# --- IK vs ur_analytic_ik


def _dedupe(Q: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    out: list[np.ndarray] = []
    for q in wrap_to_pi(Q):
        if not any(ang_diff(q, o).max() < tol for o in out):
            out.append(q)
    return np.array(out).reshape(-1, 6)


@pytest.mark.parametrize("robot", ROBOTS)
def test_solution_sets_match_ur_analytic_ik(robot: str) -> None:
    """Same distinct physical solutions as the oracle, each within 1e-8 rad modulo 2 pi.

    Poses come from joint values at least 0.05 rad (in sine) away from the wrist and elbow
    singularities; both libraries are exact up to rounding there, 1e-8 leaves room for atan2 of
    nearly-cancelling terms. Poses where one of OUR branches sits near a singularity (where the
    oracle's own 1e-12 snapping thresholds decide the count differently) are skipped, counted below.
    """
    dh = DH[robot]
    rng = np.random.default_rng(5)
    Q0 = random_q(rng, 1500)
    keep = (np.abs(np.sin(Q0[:, 4])) > 0.05) & (np.abs(np.sin(Q0[:, 2])) > 0.05)
    Q0 = Q0[keep]
    Ts = fk_dh(dh, Q0)
    q, valid = ik_branches(dh, Ts)
    ik = ORACLE[robot].inverse_kinematics
    compared = 0
    for i in range(len(Q0)):
        mine = q[i][valid[i]]
        if (np.abs(np.sin(mine[:, [2, 4]])) < 1e-3).any():
            continue
        theirs = np.array(ik(np.ascontiguousarray(Ts[i]))).reshape(-1, 6)
        a, b = _dedupe(mine), _dedupe(theirs)
        assert len(a) == len(b), (i, a, b)
        d = ang_diff(a[:, None, :], b[None, :, :]).max(axis=2)  # (na, nb)
        assert d.min(axis=1).max() < 1e-8
        assert d.min(axis=0).max() < 1e-8
        compared += 1
    assert compared > 0.9 * len(Q0)


# --- originals recovered


def _branch_bits_of(robot: str, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Configuration sign values by their definition, using the oracle FK for the wrist centre."""
    dh = DH[robot]
    T = oracle_fk(robot, Q)
    p5 = T[:, :3, 3] - dh.d6 * T[:, :3, 2]
    sh = p5[:, 0] * np.cos(Q[:, 0]) + p5[:, 1] * np.sin(Q[:, 0])  # p5 . x1
    return sh, np.sin(Q[:, 4]), np.sin(Q[:, 2])


@pytest.mark.parametrize("robot", ROBOTS)
def test_original_configuration_is_found(robot: str) -> None:
    dh = DH[robot]
    rng = np.random.default_rng(6)
    Q0 = random_q(rng, 2000)
    Ts = fk_dh(dh, Q0)
    q, valid = ik_branches(dh, Ts)
    d = ang_diff(q, Q0[:, None, :]).max(axis=2)
    d[~valid] = np.inf
    assert d.min(axis=1).max() < 1e-8
    # the branch holding the original has the original's sign bits
    b = np.argmin(d, axis=1)
    sh, s5, s3 = _branch_bits_of(robot, Q0)
    sure = (np.abs(sh) > 1e-6) & (np.abs(s5) > 1e-6) & (np.abs(s3) > 1e-6)
    expect = 4 * (sh > 0) + 2 * (s5 < 0) + (s3 < 0)
    assert (b[sure] == expect[sure]).all()
    # with the shifts, the original (unwrapped, inside the limits) is reproduced itself
    sol = solve_ik(dh, Ts, LOWER, UPPER)
    order = np.argsort(sol.pose, kind="stable")
    starts = np.searchsorted(sol.pose[order], np.arange(len(Q0)))
    ends = np.searchsorted(sol.pose[order], np.arange(len(Q0)), side="right")
    for i in range(0, len(Q0), 10):
        cand = sol.q[order[starts[i] : ends[i]]]
        assert np.abs(cand - Q0[i]).max(axis=1).min() < 1e-8


@pytest.mark.parametrize("robot", ROBOTS)
def test_branch_ids_match_sign_definitions(robot: str) -> None:
    dh = DH[robot]
    rng = np.random.default_rng(7)
    Ts = fk_dh(dh, random_q(rng, 1000))
    q, valid = ik_branches(dh, Ts)
    b = np.broadcast_to(np.arange(8), valid.shape)[valid]
    Q = q[valid]
    sh, s5, s3 = _branch_bits_of(robot, Q)
    for bits, val, name in (
        ((b >> 2) & 1, sh, "shoulder"),
        ((b >> 1) & 1, -s5, "wrist"),
        (b & 1, -s3, "elbow"),
    ):
        sure = np.abs(val) > 1e-9
        assert ((val[sure] > 0) == (bits[sure] == 1)).all(), name
    assert len(BRANCH_NAMES) == 8 and len(set(BRANCH_NAMES)) == 8
    for k, nm in enumerate(BRANCH_NAMES):
        assert nm == "shoulder-{}/wrist-{}/elbow-{}".format(
            "right" if k & 4 else "left", "down" if k & 2 else "up", "down" if k & 1 else "up"
        )
    # all eight ids occur on random poses
    assert set(np.unique(b)) == set(range(8))


# --- singular poses


def _singular_qs(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    base = random_q(rng, n)
    out = {}
    for name, j, val in (
        ("wrist 1e-7", 4, 1e-7),
        ("wrist 1e-12", 4, 1e-12),
        ("wrist 0", 4, 0.0),
        ("wrist pi", 4, np.pi),
        ("elbow 1e-7", 2, 1e-7),
        ("elbow 0", 2, 0.0),
    ):
        q = base.copy()
        q[:, j] = val * rng.choice([-1.0, 1.0], size=n)
        out[name] = q
    q = base.copy()
    q[:, 1], q[:, 2], q[:, 3] = -np.pi / 2, 0.0, -np.pi / 2  # arm upright: shoulder and elbow singular
    out["upright"] = q
    q = base.copy()
    q[:, 1], q[:, 2], q[:, 3], q[:, 4] = -np.pi / 2, 1e-7, -np.pi / 2, 1e-7  # everything at once
    out["all"] = q
    return out


@pytest.mark.parametrize("robot", ROBOTS)
def test_singular_poses_no_nan_and_fk_holds(robot: str) -> None:
    """At/near singularities: finite output, FK of valid solutions within TOL_SING, original found.

    Where the wrist is exactly singular q6 (hence q2-q4) is a free choice: only q1 and q5 are compared.
    """
    dh = DH[robot]
    rng = np.random.default_rng(8)
    for name, Q0 in _singular_qs(rng, 300).items():
        Ts = fk_dh(dh, Q0)
        q, valid = ik_branches(dh, Ts)
        assert np.isfinite(q).all(), name
        assert valid.any(axis=1).all(), name
        ep, er = pose_errors(dh, q[valid], np.repeat(Ts, 8, axis=0)[valid.ravel()])
        assert ep < TOL_SING and er < TOL_SING, (name, ep, er)
        sol = solve_ik(dh, Ts, LOWER, UPPER)
        assert np.isfinite(sol.q).all()
        exact_wrist = name in ("wrist 1e-12", "wrist 0", "wrist pi")
        d = ang_diff(q, Q0[:, None, :])
        d = d[..., [0, 4]].max(axis=2) if exact_wrist else d.max(axis=2)
        d[~valid] = np.inf
        assert d.min(axis=1).max() < 1e-6, name


def test_wrist_singular_q6_reference() -> None:
    """Exact wrist singularity: q6 = q6_ref where the arm reaches with it, else geometry says it cannot."""
    dh = DH["ur5"]
    rng = np.random.default_rng(9)
    Q0 = random_q(rng, 200)
    Q0[:, 4] = 0.0
    Ts = fk_dh(dh, Q0)
    rmin, rmax = abs(abs(dh.a2) - abs(dh.a3)), abs(dh.a2) + abs(dh.a3)
    for ref in (0.3, rng.uniform(-3.0, 3.0, 200)):
        q, valid = ik_branches(dh, Ts, q6_ref=ref)
        refs = np.broadcast_to(np.asarray(ref, dtype=float).reshape(-1, 1), (200, 8))
        sing = valid & (np.abs(np.sin(q[..., 4])) < 1e-9)
        assert sing[:, :].sum(axis=1).min() >= 2  # the original's shoulder branch is singular
        ep, er = pose_errors(dh, q[valid], np.repeat(Ts, 8, axis=0)[valid.ravel()])
        assert ep < TOL and er < TOL
        # where q6 != ref: with q6 = ref the wrist-1 centre is outside the elbow's annulus (oracle: geometry)
        pi, bi = np.nonzero(sing)
        use_ref = ang_diff(q[pi, bi, 5], refs[pi, bi]) < 1e-12
        T = Ts[pi]
        p5 = T[:, :3, 3] - dh.d6 * T[:, :3, 2]
        r6 = refs[pi, bi]
        o4 = p5 + dh.d5 * (np.sin(r6)[:, None] * T[:, :3, 0] + np.cos(r6)[:, None] * T[:, :3, 1])
        q1 = q[pi, bi, 0]
        z1 = np.stack([np.sin(q1), -np.cos(q1), np.zeros_like(q1)], axis=1)
        rel = o4 - np.array([0.0, 0.0, dh.d1])
        dist = np.linalg.norm(rel - np.sum(rel * z1, axis=1, keepdims=True) * z1, axis=1)
        outside = (dist > rmax + 1e-9) | (dist < rmin - 1e-9)
        assert use_ref.mean() > 0.5
        assert outside[~use_ref].all()
        assert not outside[use_ref].any()


# --- unreachable


@pytest.mark.parametrize("robot", ROBOTS)
def test_unreachable_poses(robot: str) -> None:
    dh = DH[robot]
    rng = np.random.default_rng(10)
    Ts = fk_dh(dh, random_q(rng, 200))
    far = Ts.copy()
    direction = rng.normal(size=(200, 3))
    far[:, :3, 3] = 2.0 * direction / np.linalg.norm(direction, axis=1, keepdims=True)  # 2 m from base
    far[:, 2, 3] += dh.d1
    q, valid = ik_branches(dh, far)
    assert not valid.any()
    assert (q == 0.0).all()
    sol = solve_ik(dh, far, LOWER, UPPER)
    assert sol.q.shape == (0, 6) and sol.q_phys.shape == (0, 6) and sol.pose.shape == (0,)
    # wrist centre inside the |d4| cylinder around the base axis: shoulder unreachable
    near_axis = Ts[:5].copy()
    near_axis[:, :3, :3] = np.eye(3)
    near_axis[:, :3, 3] = [0.0, 0.0, 0.3 + dh.d6]  # wrist centre on the base z axis
    q, valid = ik_branches(dh, near_axis)
    assert not valid.any() and (q == 0.0).all()
    # non-finite input: invalid, never NaN out
    bad = Ts[:3].copy()
    bad[0, 0, 3] = np.nan
    bad[1, 1, 1] = np.inf
    q, valid = ik_branches(dh, bad)
    assert not valid[:2].any() and valid[2].any() and np.isfinite(q).all()


def test_reach_boundary_elbow_straight() -> None:
    """A pose at full stretch is reachable (acos argument clipped), 1 mm further out is not."""
    dh = DH["ur5"]
    q0 = np.array([0.3, -1.0, 0.0, 0.4, 0.8, 0.2])
    T = fk_dh(dh, q0)
    q, valid = ik_branches(dh, T)
    d = ang_diff(q, q0).max(axis=1)
    d[~valid] = np.inf
    b0 = int(np.argmin(d))
    assert d[b0] < 1e-6
    assert valid[b0 ^ 1]  # the other elbow branch coincides (reported valid as well)
    # move the target 1 mm further away from the shoulder along the straight arm
    shoulder = np.array([0.0, 0.0, dh.d1])
    p5 = T[:3, 3] - dh.d6 * T[:3, 2]
    T2 = T.copy()
    T2[:3, 3] += 1e-3 * (p5 - shoulder) / np.linalg.norm(p5 - shoulder)
    q2, valid2 = ik_branches(dh, T2)
    assert np.isfinite(q2).all()
    assert not valid2[b0] and not valid2[b0 ^ 1]
    assert (q2[~valid2] == 0.0).all()
    # whatever is still reported reaches the moved target
    ok = fk_dh(dh, q2[valid2])
    assert np.abs(ok[:, :3, 3] - T2[:3, 3]).max(initial=0.0) < TOL


# --- expand_shifts


def brute_force_shifts(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ks = np.array(
        list(itertools.product(range(-2, 3), repeat=6)), dtype=float
    )  # lexicographic, joint 6 fastest
    rows, parents = [], []
    for p, q in enumerate(Q):
        V = q + ks * TWO_PI
        inside = ((V >= lo) & (V <= hi)).all(axis=1)
        rows.append(V[inside])
        parents.append(np.full(int(inside.sum()), p))
    return np.concatenate(rows).reshape(-1, 6), np.concatenate(parents)


@pytest.mark.parametrize(
    "lo,hi",
    [
        (LOWER, UPPER),
        (np.full(6, -np.pi), np.full(6, np.pi)),
        (
            np.array([-3.0 * np.pi, -TWO_PI, -1.0, -0.5, 0.0, -7.0]),
            np.array([3.0 * np.pi, 1.0, 1.0, 7.0, 9.0, 2.0]),
        ),
        (np.array([-4.0, -2.0, 3.0, -1.0, -np.pi, 0.0]), np.array([4.0, 2.0, 3.5, 1.0, np.pi, 0.0])),
    ],
)
def test_expand_shifts_equals_brute_force(lo: np.ndarray, hi: np.ndarray) -> None:
    rng = np.random.default_rng(11)
    Q = rng.uniform(-np.pi, np.pi, size=(60, 6))
    Q[:6] = np.array([0.0, np.pi, -np.pi, np.pi / 2, 1e-17, -1e-17])[:, None]  # boundary values
    Q[6:12] = rng.choice([0.0, np.pi, -np.pi, 1.0, -1.0, 0.5], size=(6, 6))
    Qx, parent = expand_shifts(Q, lo, hi)
    Bx, bp = brute_force_shifts(Q, lo, hi)
    assert np.array_equal(parent, bp)
    assert np.array_equal(Qx, Bx)  # same values, same order (parent-major, k lexicographic)


def test_expand_shifts_wide_limits_and_empty() -> None:
    Q = np.array([[0.1, -0.2, 0.3, -0.4, 0.5, -0.6]])
    lo, hi = np.full(6, -5.0 * np.pi), np.full(6, 5.0 * np.pi)  # 5 shifts per joint
    Qx, parent = expand_shifts(Q, lo, hi)
    assert Qx.shape == (5**6, 6) and (parent == 0).all()
    assert ((Qx >= lo) & (Qx <= hi)).all()
    assert len({tuple(np.rint((r - Q[0]) / TWO_PI).astype(int)) for r in Qx}) == 5**6
    Qx, parent = expand_shifts(np.zeros((0, 6)), LOWER, UPPER)
    assert Qx.shape == (0, 6) and parent.shape == (0,)
    Qx, parent = expand_shifts(Q, np.full(6, 1.0), np.full(6, 1.5))  # no value fits
    assert Qx.shape == (0, 6)


def test_expand_shifts_mixed_patterns_keep_parent_order() -> None:
    rng = np.random.default_rng(12)
    lo = np.array([-TWO_PI, -4.0, -np.pi, -TWO_PI, -2.0, -TWO_PI])
    hi = np.array([TWO_PI, 4.0, np.pi, 3.0, 2.0, TWO_PI])
    Q = wrap_to_pi(rng.uniform(-4.0, 4.0, size=(300, 6)))
    Qx, parent = expand_shifts(Q, lo, hi)
    Bx, bp = brute_force_shifts(Q, lo, hi)
    assert np.array_equal(parent, bp) and np.array_equal(Qx, Bx)
    assert len(np.unique(np.bincount(parent, minlength=300))) > 3  # really mixed counts


# --- API details


def test_urdh_from_mapping() -> None:
    m = {"d1": 0.089159, "a2": -0.425, "a3": -0.39225, "d4": 0.10915, "d5": 0.09465, "d6": 0.0823}
    assert UrDH.from_mapping(m) == DH["ur5"]
    with pytest.raises(RobotModelError, match="d4"):
        UrDH.from_mapping({k: v for k, v in m.items() if k != "d4"})
    with pytest.raises(RobotModelError, match="d7"):
        UrDH.from_mapping({**m, "d7": 1.0})
    with pytest.raises(RobotModelError, match="a2"):
        UrDH.from_mapping({**m, "a2": "long"})
    with pytest.raises(RobotModelError):
        UrDH.from_mapping([1, 2, 3])


def test_bad_limits_and_shapes() -> None:
    Q = np.zeros((2, 6))
    with pytest.raises(RobotModelError):
        expand_shifts(Q, UPPER, LOWER)
    with pytest.raises(RobotModelError):
        expand_shifts(Q, np.full(6, -np.inf), UPPER)
    with pytest.raises(RobotModelError):
        expand_shifts(Q, LOWER[:5], UPPER[:5])
    with pytest.raises(ValueError):
        ik_branches(DH["ur5"], np.zeros((3, 3)))


def test_ik_solutions_read_only_and_validated() -> None:
    dh = DH["ur5e"]
    rng = np.random.default_rng(13)
    Ts = fk_dh(dh, random_q(rng, 20))
    sol = solve_ik(dh, Ts, LOWER, UPPER)
    for arr in (sol.q, sol.pose, sol.branch, sol.parent, sol.q_phys, sol.pose_phys, sol.branch_phys):
        assert not arr.flags.writeable
    with pytest.raises(ValueError):
        sol.q[0, 0] = 1.0
    assert sol.n_poses == 20 and sol.n_phys == sol.q_phys.shape[0]
    with pytest.raises(ValueError):
        IkSolutions(
            q=np.zeros((3, 6)),
            pose=np.zeros(2, dtype=int),
            branch=np.zeros(3, dtype=int),
            parent=np.zeros(3, dtype=int),
            q_phys=np.zeros((1, 6)),
            pose_phys=np.zeros(1, dtype=int),
            branch_phys=np.zeros(1, dtype=int),
        )
    # physical solutions are the valid ik_branches entries, pose-major then branch
    q, valid = ik_branches(dh, Ts)
    assert np.array_equal(sol.q_phys, q[valid])
    pv, bv = np.nonzero(valid)
    assert np.array_equal(sol.pose_phys, pv) and np.array_equal(sol.branch_phys, bv)


def test_wrap_to_pi() -> None:
    x = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.0, 1e-300, TWO_PI, -TWO_PI, 7.0, -7.0])
    w = wrap_to_pi(x)
    assert ((w > -np.pi) & (w <= np.pi)).all()
    assert np.abs(np.sin(w) - np.sin(x)).max() < 1e-12 and np.abs(np.cos(w) - np.cos(x)).max() < 1e-12
    assert w[0] == np.pi and w[1] == np.pi


def test_expand_shifts_ulp_neighbourhood_of_limits() -> None:
    """Values a few ulp either side of every shifted limit: kept iff lo <= q + 2 pi k <= hi exactly."""
    lo = np.array([-TWO_PI, -np.pi, -3.0, -1.0, -5.0, -TWO_PI])
    hi = np.array([TWO_PI, np.pi, 3.0, 4.0, 0.5, 7.0])
    cols = []
    for j in range(6):
        vals = []
        for bnd in (lo[j], hi[j]):
            for k in range(-2, 3):
                b = bnd + k * TWO_PI
                if -4.0 < b < 4.0:
                    x = b
                    for _ in range(12):
                        x = np.nextafter(x, -np.inf)
                    for _ in range(25):
                        vals.append(x)
                        x = np.nextafter(x, np.inf)
        cols.append(np.array(vals))
    P = max(len(c) for c in cols)
    Q = np.stack([np.resize(c, P) for c in cols], axis=1)
    rng = np.random.default_rng(14)
    Q = np.concatenate([Q, rng.permuted(Q, axis=0)])
    Qx, parent = expand_shifts(Q, lo, hi)
    Bx, bp = brute_force_shifts(Q, lo, hi)
    assert np.array_equal(parent, bp) and np.array_equal(Qx, Bx)
