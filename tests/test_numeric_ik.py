"""Tests for pipeline.robot.numeric (NumericIk) against independent oracles.

Oracles: the UR closed form ``ik_branches`` (all 8 branches) on the UR5 chain of ``dh_joint_origins``;
the OPW closed form ``opw_ik`` on a KUKA KR6 R700 whose z-axis joint-origin chain is built here from
the OPW product of elementary transforms (``pipeline/robot/opw.py`` docstring), not from the module
under test; FK of every returned solution; the joint values the poses were generated from.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.robot.chain import chain_fk, dh_joint_origins, pose_error
from pipeline.robot.ik import UrDH, ik_branches, wrap_to_pi
from pipeline.robot.numeric import NumericIk
from pipeline.robot.opw import KUKA_KR6_R700, opw_fk, opw_ik

UR5 = UrDH(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823)
UR_ORIGINS = dh_joint_origins(UR5)
UR_UPPER = np.array([2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi])
UR_LOWER = -UR_UPPER


def _ur_ik(**kw) -> NumericIk:
    return NumericIk(UR_ORIGINS, UR_LOWER, UR_UPPER, **kw)


def _distinct(q: np.ndarray, valid: np.ndarray) -> list[np.ndarray]:
    """The distinct (modulo 2 pi, 1e-6 rad) valid rows of q (K, 6)."""
    out: list[np.ndarray] = []
    for row in q[valid]:
        if not any(np.abs(wrap_to_pi(row - r)).max() < 1e-6 for r in out):
            out.append(row)
    return out


def _coverage(q, valid, q_ref, valid_ref) -> tuple[float, int]:
    """Fraction of the oracle's distinct solutions found, and the number of found ones not in the oracle."""
    total = hit = extra = 0
    for i in range(len(q)):
        ref = _distinct(q_ref[i], valid_ref[i])
        got = q[i][valid[i]]
        for r in ref:
            total += 1
            hit += bool(len(got)) and np.abs(wrap_to_pi(got - r)).max(axis=1).min() < 1e-6
        for g in got:
            extra += not ref or np.abs(wrap_to_pi(np.array(ref) - g)).max(axis=1).min() >= 1e-6
    return hit / total, extra


def _fk_ok(origins, q, valid, Ts, tol=1e-9) -> None:
    N, K = valid.shape
    Tq = chain_fk(origins, q.reshape(-1, 6)).reshape(N, K, 4, 4)
    dp, ang = pose_error(Tq.reshape(-1, 4, 4), np.repeat(Ts, K, axis=0))
    v = valid.reshape(-1)
    assert (dp[v] <= tol).all() and (ang[v] <= tol).all()
    assert np.isfinite(q).all() and (q[~valid] == 0.0).all()
    assert (q > -np.pi).all() and (q <= np.pi).all()


def _seam_path(n: int, rng_seed: int, base, amp: float = 0.8) -> np.ndarray:
    """A smooth joint-space path q(s) (n, 6) [rad]: a sum of sines around ``base``."""
    rng = np.random.default_rng(rng_seed)
    s = np.linspace(0.0, 1.0, n)[:, None]
    f1, f2 = rng.uniform(0.3, 1.2, (2, 6))
    p1, p2 = rng.uniform(0, 2 * np.pi, (2, 6))
    return np.asarray(base) + amp * (
        0.7 * np.sin(2 * np.pi * f1 * s + p1) + 0.3 * np.sin(4 * np.pi * f2 * s + p2)
    )


def _source_found(q, valid, Q_src) -> np.ndarray:
    """(N,) bool: the configuration each pose was generated from is among its valid solutions."""
    d = np.abs(wrap_to_pi(q - Q_src[:, None, :])).max(axis=2)
    return (np.where(valid, d, np.inf) < 1e-6).any(axis=1)


# ---------------------------------------------------------------- UR5 against the closed form


def test_ur5_random_poses_fk_and_coverage_of_closed_form():
    rng = np.random.default_rng(11)
    Q = rng.uniform(-np.pi, np.pi, (200, 6))
    Ts = chain_fk(UR_ORIGINS, Q)
    q, valid = _ur_ik().solve(Ts)
    assert q.shape == (200, 8, 6) and valid.shape == (200, 8)
    _fk_ok(UR_ORIGINS, q, valid, Ts)
    q_ref, valid_ref = ik_branches(UR5, Ts)
    cov, extra = _coverage(q, valid, q_ref, valid_ref)
    assert cov >= 0.95, cov
    assert extra == 0  # a UR has at most the 8 closed-form solutions
    assert _source_found(q, valid, Q).mean() >= 0.95


def test_ur5_seam_path_tracking_coverage():
    Q = _seam_path(160, 3, base=[0.3, -1.2, 1.5, -1.5, 1.4, 0.2])
    Ts = chain_fk(UR_ORIGINS, Q)
    q_ref, valid_ref = ik_branches(UR5, Ts)
    q0, v0 = _ur_ik(track_passes=0).solve(Ts)
    q1, v1 = _ur_ik().solve(Ts)
    _fk_ok(UR_ORIGINS, q1, v1, Ts)
    cov0, _ = _coverage(q0, v0, q_ref, valid_ref)
    cov1, extra = _coverage(q1, v1, q_ref, valid_ref)
    print(f"UR5 seam path coverage: multi-start only {cov0:.4f}, with tracking {cov1:.4f}")
    assert cov1 >= cov0 and cov1 >= 0.95
    assert extra == 0
    assert _source_found(q1, v1, Q).all()


def test_ur5_slots_continue_along_the_path():
    # the slot holding the generating configuration does not change along a smooth path
    Q = _seam_path(160, 5, base=[-0.4, -1.0, 1.2, -1.8, -1.3, 0.5], amp=0.5)
    q, valid = _ur_ik().solve(chain_fk(UR_ORIGINS, Q))
    d = np.where(valid, np.abs(wrap_to_pi(q - Q[:, None, :])).max(axis=2), np.inf)
    slot = d.argmin(axis=1)
    assert (d.min(axis=1) < 1e-6).all()
    assert (slot == slot[0]).all()


# ------------------------------------------------------ KUKA KR6 R700 (OPW, non-UR geometry)


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rot(axis: str, t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    T = np.eye(4)
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def _tr(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _opw_chain(P) -> tuple[np.ndarray, np.ndarray]:
    """Joint origins (6, 4, 4) of the OPW arm with z joint axes, and the fixed tail (4, 4) to the flange.

    OPW: ``Tz(c1) R1 Tx(a1) Ty(b) R2 Tz(c2) R3 Tx(a2) Tz(c3) R4 R5 R6 Tz(c4)`` with joint axes z, y, y, z,
    y, z and angles ``t = s q - o``. ``Rot(a, s q - o) = Rot(a, -o) B Rz(q) B^T`` with ``B z = s a``, so
    ``O_1 = P_0 Rot(a_1, -o_1) B_1``, ``O_j = B_{j-1}^T P_{j-1} Rot(a_j, -o_j) B_j``, tail ``B_6^T P_6``.
    """
    axes = ("z", "y", "y", "z", "y", "z")
    links = [
        _tr(z=P.c1),
        _tr(x=P.a1, y=P.b),
        _tr(z=P.c2),
        _tr(x=P.a2, z=P.c3),
        np.eye(4),
        np.eye(4),
        _tr(z=P.c4),
    ]
    B = {
        ("z", 1.0): np.eye(4),
        ("z", -1.0): _rx(np.pi),
        ("y", 1.0): _rx(-np.pi / 2),
        ("y", -1.0): _rx(np.pi / 2),
    }
    origins = []
    prev_B = np.eye(4)
    for j, a in enumerate(axes):
        Bj = B[(a, P.sign_corrections[j])]
        origins.append(prev_B.T @ links[j] @ _rot(a, -P.offsets[j]) @ Bj)
        prev_B = Bj
    return np.stack(origins), prev_B.T @ links[6]


KR6_ORIGINS, KR6_TAIL = _opw_chain(KUKA_KR6_R700)


def _kr6_ik(**kw) -> NumericIk:
    return NumericIk(KR6_ORIGINS, np.full(6, -np.pi), np.full(6, np.pi), **kw)


def _kr6_regular(Q: np.ndarray, margin: float = 1e-2) -> np.ndarray:
    """Joint sets away from the wrist singularity and a straight/folded elbow (both unique to OPW)."""
    P = KUKA_KR6_R700
    t = Q * np.asarray(P.sign_corrections) - np.asarray(P.offsets)
    psi3 = np.arctan2(P.a2, P.c3)
    return (np.abs(np.sin(t[:, 4])) > margin) & (np.abs(np.sin(t[:, 2] + psi3)) > margin)


def test_kr6_chain_matches_opw_fk():
    Q = np.random.default_rng(2).uniform(-np.pi, np.pi, (50, 6))
    np.testing.assert_allclose(chain_fk(KR6_ORIGINS, Q) @ KR6_TAIL, opw_fk(KUKA_KR6_R700, Q), atol=1e-12)


def test_kr6_random_poses_match_opw_solution_sets():
    Q = np.random.default_rng(21).uniform(-np.pi, np.pi, (400, 6))
    Q = Q[_kr6_regular(Q)][:200]
    T_flange = opw_fk(KUKA_KR6_R700, Q)
    Ts = T_flange @ np.linalg.inv(KR6_TAIL)  # chain-end targets
    q, valid = _kr6_ik().solve(Ts)
    _fk_ok(KR6_ORIGINS, q, valid, Ts)
    q_ref, valid_ref = opw_ik(KUKA_KR6_R700, T_flange)
    cov, extra = _coverage(q, valid, q_ref, valid_ref)
    assert cov >= 0.95, cov
    assert extra == 0


def test_kr6_seam_path_tracking():
    Q = _seam_path(160, 7, base=[0.2, -1.0, 1.0, 0.3, 1.0, -0.4], amp=0.6)
    assert _kr6_regular(Q).all()
    T_flange = opw_fk(KUKA_KR6_R700, Q)
    Ts = T_flange @ np.linalg.inv(KR6_TAIL)
    q_ref, valid_ref = opw_ik(KUKA_KR6_R700, T_flange)
    q0, v0 = _kr6_ik(track_passes=0).solve(Ts)
    q1, v1 = _kr6_ik().solve(Ts)
    _fk_ok(KR6_ORIGINS, q1, v1, Ts)
    cov0, _ = _coverage(q0, v0, q_ref, valid_ref)
    cov1, extra = _coverage(q1, v1, q_ref, valid_ref)
    print(f"KR6 seam path coverage: multi-start only {cov0:.4f}, with tracking {cov1:.4f}")
    assert cov1 >= cov0 and cov1 >= 0.95
    assert extra == 0
    assert _source_found(q1, v1, Q).all()


# ---------------------------------------------------------------- contract


def test_deterministic_bits():
    Ts = chain_fk(UR_ORIGINS, _seam_path(40, 1, base=[0.3, -1.2, 1.5, -1.5, 1.4, 0.2]))
    qa, va = _ur_ik(seed=4).solve(Ts)
    qb, vb = _ur_ik(seed=4).solve(Ts.copy())
    assert qa.tobytes() == qb.tobytes() and (va == vb).all()


def test_unreachable_and_non_finite_poses_are_all_invalid():
    Ts = chain_fk(UR_ORIGINS, _seam_path(6, 2, base=[0.3, -1.2, 1.5, -1.5, 1.4, 0.2]))
    Ts[2, :3, 3] = (3.0, 0.0, 0.5)  # beyond the ~0.95 m reach
    Ts[3, 0, 0] = np.nan
    Ts[4, 1, 3] = np.inf
    q, valid = _ur_ik().solve(Ts)
    assert not valid[2:5].any() and valid[[0, 1, 5]].any(axis=1).all()
    assert np.isfinite(q).all() and (q[2:5] == 0.0).all()
    q, valid = _ur_ik().solve(np.full((4, 4), np.nan))
    assert q.shape == (8, 6) and not valid.any() and (q == 0.0).all()


def test_single_pose_shape_and_empty_batch():
    Q = np.array([[0.3, -1.2, 1.5, -1.5, 1.4, 0.2]])
    T = chain_fk(UR_ORIGINS, Q)
    q, valid = _ur_ik(max_solutions=6).solve(T[0])
    assert q.shape == (6, 6) and valid.shape == (6,)
    qn, vn = _ur_ik(max_solutions=6).solve(T)
    assert q.tobytes() == qn[0].tobytes() and (valid == vn[0]).all()
    q, valid = _ur_ik().solve(np.zeros((0, 4, 4)))
    assert q.shape == (0, 8, 6) and valid.shape == (0, 8)


def test_bad_arguments_raise():
    with pytest.raises(ValueError):
        NumericIk(np.eye(4), UR_LOWER, UR_UPPER)
    with pytest.raises(ValueError):
        NumericIk(UR_ORIGINS, UR_UPPER, UR_LOWER)
    with pytest.raises(ValueError):
        _ur_ik().solve(np.eye(3))


def test_absurd_poses_are_invalid_without_warnings():
    Ts = np.tile(np.eye(4), (4, 1, 1))
    Ts[0, :3, 3] = 1e300
    Ts[1, :3, :3] = 1e300
    Ts[2, :3, :3] *= 0.5  # not a rotation
    Ts[3, :3, 3] = (0.3, 0.2, 0.3)
    with np.errstate(all="raise"):
        q, valid = _ur_ik(n_seeds=8).solve(Ts)
    assert not valid[:3].any() and valid[3].any() and np.isfinite(q).all()


def test_narrow_limits_keep_only_solutions_with_a_shift_inside():
    lower = np.array([0.0, -3.0, -3.0, -3.0, -3.0, -3.0])
    upper = np.array([1.0, 3.0, 3.0, 3.0, 3.0, 3.0])
    Q = _seam_path(30, 4, base=[0.5, -1.2, 1.5, -1.5, 1.4, 0.2], amp=0.3)
    assert ((Q >= lower) & (Q <= upper)).all()
    Ts = chain_fk(UR_ORIGINS, Q)
    q, valid = NumericIk(UR_ORIGINS, lower, upper).solve(Ts)
    _fk_ok(UR_ORIGINS, q, valid, Ts)
    k = np.ceil((lower - q) / (2 * np.pi))
    inside = (q + 2 * np.pi * k <= upper).all(axis=2)
    assert inside[valid].all()
    assert _source_found(q, valid, Q).all()
    # the closed-form solutions with a shift inside the limits are found
    q_ref, v_ref = ik_branches(UR5, Ts)
    k = np.ceil((lower - q_ref) / (2 * np.pi))
    v_ref &= (q_ref + 2 * np.pi * k <= upper).all(axis=2)
    cov, extra = _coverage(q, valid, q_ref, v_ref)
    assert cov >= 0.95 and extra == 0


def test_chunking_does_not_change_the_result(monkeypatch):
    import pipeline.robot.numeric as numeric

    Ts = chain_fk(UR_ORIGINS, _seam_path(20, 6, base=[0.3, -1.2, 1.5, -1.5, 1.4, 0.2]))
    qa, va = _ur_ik().solve(Ts)
    monkeypatch.setattr(numeric, "CHUNK_ROWS", 100)
    qb, vb = _ur_ik().solve(Ts)
    assert (va == vb).all()
    np.testing.assert_allclose(qa, qb, atol=1e-12)
