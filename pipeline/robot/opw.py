"""OPW closed-form kinematics: industrial 6R arms with an ortho-parallel base and a spherical wrist.

Not yet used by the planner (issue 15). Follows Brandstötter, Angerer, Hofbaur (2014), "An
analytical solution of the inverse kinematics problem of industrial serial manipulators with an
ortho-parallel basis and a spherical wrist", and its reference implementation ``opw_kinematics``
(Jmeyer1292/opw_kinematics, ``include/opw_kinematics/opw_kinematics_impl.h``), whose parameter
names, joint convention and solution order are kept here.

Geometry (the paper's figure, lengths in m): with ``t_i`` the OPW joint angles,

``T = Tz(c1) Rz(t1) Tx(a1) Ty(b) Ry(t2) Tz(c2) Ry(t3) Tx(a2) Tz(c3) Rz(t4) Ry(t5) Rz(t6) Tz(c4)``

is the pose of the flange (``tool0``) in the robot base frame.

Joint convention (as in opw_kinematics): the robot's joint value ``q`` (teach pendant / URDF)
and the OPW angle are related by ``t = q * sign_corrections - offsets``, i.e.
``q = (t + offsets) * sign_corrections``.

Solution order (index ``s`` in ``0..7``, as in opw_kinematics): ``s = 0, 1`` use the first
``t1`` with the two elbow branches, ``s = 2, 3`` the second ``t1`` (``t1 + pi`` side, reaching
backwards over the base); ``s + 4`` is the wrist flip of ``s`` (``t4 + pi, -t5, t6 - pi``).

The IK returns joint values as computed (not wrapped); every ``2 pi`` shift inside the joint
limits can be added with :func:`pipeline.robot.ik.expand_shifts`, which applies unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ABB_IRB2400",
    "KUKA_KR6_R700",
    "OpwParameters",
    "opw_fk",
    "opw_ik",
]

#: ``|sin t5|`` below this is treated as the wrist singularity (joint 4 and 6 axes aligned).
WRIST_TOL = 1e-10
#: ``acos`` arguments beyond ``[-1, 1]`` by at most this are clipped (reach boundary).
REACH_TOL = 1e-10
#: FK residual (m, and rotation-matrix entries) above which a computed solution is rejected.
CHECK_TOL = 1e-6


@dataclass(frozen=True)
class OpwParameters:
    """OPW geometry (m) and joint convention (rad); see the module docstring.

    ``offsets`` and ``sign_corrections`` are 6-tuples: ``t = q * sign_corrections - offsets``.
    """

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    offsets: tuple[float, ...] = field(default=(0.0,) * 6)
    sign_corrections: tuple[float, ...] = field(default=(1.0,) * 6)

    def __post_init__(self) -> None:
        """Store offsets/signs as float tuples and check their length and the signs' values."""
        offsets = tuple(float(v) for v in self.offsets)
        signs = tuple(float(v) for v in self.sign_corrections)
        if len(offsets) != 6 or len(signs) != 6:
            raise ValueError("offsets and sign_corrections need 6 values each")
        if any(s not in (-1.0, 1.0) for s in signs):
            raise ValueError("sign_corrections must be +1 or -1")
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "sign_corrections", signs)


#: KUKA KR 6 R700 sixx, from opw_kinematics' ``makeKukaKR6_R700_sixx`` (opw_parameters_examples.h).
KUKA_KR6_R700 = OpwParameters(
    a1=0.025,
    a2=-0.035,
    b=0.0,
    c1=0.400,
    c2=0.315,
    c3=0.365,
    c4=0.080,
    offsets=(0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0),
    sign_corrections=(-1, 1, 1, -1, 1, -1),
)

#: ABB IRB 2400/10, from opw_kinematics' ``makeIrb2400_10`` (opw_parameters_examples.h).
ABB_IRB2400 = OpwParameters(
    a1=0.100,
    a2=-0.135,
    b=0.0,
    c1=0.615,
    c2=0.705,
    c3=0.755,
    c4=0.085,
    offsets=(0.0, 0.0, -np.pi / 2, 0.0, 0.0, 0.0),
    sign_corrections=(1, 1, 1, 1, 1, 1),
)


def _rz(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _ry(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _to_opw(params: OpwParameters, Q: np.ndarray) -> np.ndarray:
    return Q * np.asarray(params.sign_corrections) - np.asarray(params.offsets)


def _from_opw(params: OpwParameters, t: np.ndarray) -> np.ndarray:
    return (t + np.asarray(params.offsets)) * np.asarray(params.sign_corrections)


def opw_fk(params: OpwParameters, Q: np.ndarray) -> np.ndarray:
    """Pose of the flange (``tool0``) in the robot base frame.

    ``Q``: joint values (rad) in the robot's convention, shape ``(K, 6)`` (or ``(6,)``).
    Returns ``(K, 4, 4)`` homogeneous transforms in m (``(4, 4)`` for a single ``(6,)`` input).
    """
    Q = np.asarray(Q, dtype=float)
    single = Q.ndim == 1
    t = _to_opw(params, np.atleast_2d(Q))
    p = params
    k = np.hypot(p.a2, p.c3)
    psi3 = np.arctan2(p.a2, p.c3)
    t23 = t[:, 1] + t[:, 2]
    # wrist centre in the frame rotated by t1 (x forward, z up), then rotated about z by t1
    cx1 = p.c2 * np.sin(t[:, 1]) + k * np.sin(t23 + psi3) + p.a1
    cz1 = p.c2 * np.cos(t[:, 1]) + k * np.cos(t23 + psi3)
    c1, s1 = np.cos(t[:, 0]), np.sin(t[:, 0])
    centre = np.stack([cx1 * c1 - p.b * s1, cx1 * s1 + p.b * c1, cz1 + p.c1], -1)
    R = _rz(t[:, 0]) @ _ry(t23) @ _rz(t[:, 3]) @ _ry(t[:, 4]) @ _rz(t[:, 5])
    T = np.zeros((len(t), 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = centre + p.c4 * R[:, :, 2]
    T[:, 3, 3] = 1.0
    return T[0] if single else T


def _acos_checked(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ok = np.isfinite(x) & (np.abs(x) <= 1.0 + REACH_TOL)
    return np.arccos(np.clip(np.where(ok, x, 0.0), -1.0, 1.0)), ok


#: Solution pairs ``(i, j)``, ``i < j``, of the repeat check.
_PAIR_I, _PAIR_J = np.triu_indices(8, 1)


def _wrapped_abs(d: np.ndarray) -> np.ndarray:
    """``|d|`` modulo ``2 pi`` (distance to the nearest multiple of ``2 pi``), in place."""
    d -= (2.0 * np.pi) * np.rint(d * (1.0 / (2.0 * np.pi)))
    return np.abs(d, out=d)


def opw_ik(params: OpwParameters, Ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All 8 closed-form solutions for each flange pose.

    ``Ts``: ``(N, 4, 4)`` (or ``(4, 4)``) poses of ``tool0`` in the robot base frame, m.
    Returns ``q`` ``(N, 8, 6)`` joint values (rad, robot convention, see the module docstring for
    the order) and ``valid`` ``(N, 8)`` bool. Never NaN: invalid solutions have ``q = 0``.

    A solution is valid when its arm branch is reachable (``acos`` arguments within ``[-1, 1]``
    up to ``REACH_TOL``), its FK matches the pose to ``CHECK_TOL``, and it is not a repeat
    (modulo ``2 pi``, to 1e-9 rad) of a lower-index valid solution. At the reach boundary (elbow
    straight or folded) ``acos`` near 1 limits the accuracy to about 1e-8 (m, rad), and the two
    elbow branches may come out as two nearly equal solutions.

    Wrist singularity (``|sin t5| < WRIST_TOL``, i.e. OPW ``t5`` = 0 or pi, joints 4 and 6
    aligned): as in opw_kinematics, ``t4 = 0``, ``t5`` is exactly 0 or pi and ``t6`` takes the whole
    wrist rotation about the aligned axis; the flipped copy ``s + 4`` (which would only trade ``t4``
    against ``t6``) is then a repeat of ``s`` and marked invalid. Other arm branches of the same
    pose are usually not singular and keep both wrist solutions. (The robot's ``q4`` is
    ``offsets[3] * sign``, 0 for the bundled arms.) Near the singularity ``t4`` is ill-conditioned
    but ``t5`` and ``t6`` are solved for the ``t4`` chosen, so the FK residual stays at rounding level.

    Implementation: component formulas with the branch axis first and the N poses as the contiguous
    last axis (no per-pose 3x3 products). The FK confirmation evaluates the chain of :func:`opw_fk`
    (every entry of the flange rotation and position) component by component for the four arm
    solutions; a wrist flip ``s + 4`` has the same flange pose as ``s`` (``Rz(t4 + pi) Ry(-t5)
    Rz(t6 - pi) = Rz(t4) Ry(t5) Rz(t6)``), so it shares the residual of ``s`` (to rounding). The repeat
    check compares the 28 pairs ``i < j`` on the candidates whose joint 4 already agrees.
    """
    Ts = np.asarray(Ts, dtype=float)
    single = Ts.ndim == 2
    Ts = Ts.reshape(-1, 4, 4)
    N = len(Ts)
    p = params
    A = np.ascontiguousarray(Ts.reshape(N, 16)[:, :12].T)  # (12, N): row 4 i + j is T[:, i, j]
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = A
    cx = px - p.c4 * r02
    cy = py - p.c4 * r12
    cz = pz - p.c4 * r22

    r2 = cx * cx + cy * cy - p.b * p.b
    ok_shoulder = r2 >= 0.0
    nx1 = np.sqrt(np.maximum(r2, 0.0)) - p.a1
    tmp1 = np.arctan2(cy, cx)
    tmp2 = np.arctan2(p.b, nx1 + p.a1)
    t1_i = tmp1 - tmp2
    t1_ii = tmp1 + tmp2 - np.pi

    tmp3 = cz - p.c1
    s1_2 = nx1 * nx1 + tmp3 * tmp3
    tmp4 = nx1 + 2.0 * p.a1
    s2_2 = tmp4 * tmp4 + tmp3 * tmp3
    kappa_2 = p.a2 * p.a2 + p.c3 * p.c3
    c2_2 = p.c2 * p.c2
    s1 = np.sqrt(s1_2)
    s2 = np.sqrt(s2_2)
    with np.errstate(divide="ignore", invalid="ignore"):
        acos_2a, ok_2a = _acos_checked((s1_2 + c2_2 - kappa_2) / (2.0 * s1 * p.c2))
        acos_2b, ok_2b = _acos_checked((s2_2 + c2_2 - kappa_2) / (2.0 * s2 * p.c2))
        tmp9 = 2.0 * p.c2 * np.sqrt(kappa_2)
        acos_3a, ok_3a = _acos_checked((s1_2 - c2_2 - kappa_2) / tmp9)
        acos_3b, ok_3b = _acos_checked((s2_2 - c2_2 - kappa_2) / tmp9)
    phi_a = np.arctan2(nx1, tmp3)
    phi_b = np.arctan2(tmp4, tmp3)
    psi3 = np.arctan2(p.a2, p.c3)

    # the 8 solutions as OPW angles, (6, 8, N): four arm solutions s = 0..3 (t1, t2, t3), wrist s and
    # its flip s + 4 share them
    t = np.empty((6, 8, N))
    t[0, 0] = t[0, 1] = t1_i
    t[0, 2] = t[0, 3] = t1_ii
    np.subtract(phi_a, acos_2a, out=t[1, 0])
    np.add(acos_2a, phi_a, out=t[1, 1])
    np.subtract(-acos_2b, phi_b, out=t[1, 2])
    np.subtract(acos_2b, phi_b, out=t[1, 3])
    np.subtract(acos_3a, psi3, out=t[2, 0])
    np.subtract(-acos_3a, psi3, out=t[2, 1])
    np.subtract(acos_3b, psi3, out=t[2, 2])
    np.subtract(-acos_3b, psi3, out=t[2, 3])
    t[:3, 4:] = t[:3, :4]
    ok_a = ok_2a & ok_3a & ok_shoulder
    ok_b = ok_2b & ok_3b & ok_shoulder

    # wrist: R_ce = (Rz(t1) Ry(t23))^T R = Rz(t4) Ry(t5) Rz(t6) (ZYZ Euler angles), row by row with
    # the arm axis as (2, 2): [t1_i / t1_ii, elbow]: row 1 = -s1 R_0. + c1 R_1. and u = c1 R_0. + s1 R_1.
    # depend on t1 only, row 0 = c23 u - s23 R_2., row 2 = s23 u + c23 R_2.; the same as
    # opw_kinematics' explicit formulas
    t1 = t[0, 0:4:2, None]  # (2, 1, N)
    c1, s1 = np.cos(t1), np.sin(t1)
    t23 = (t[1, :4] + t[2, :4]).reshape(2, 2, N)
    c23, s23 = np.cos(t23), np.sin(t23)
    cols = ((r00, r10, r20), (r01, r11, r21), (r02, r12, r22))  # columns k of R: (R_0k, R_1k, R_2k)
    Rce0, Rce1 = [], []  # R_ce[0, k] (2, 2, N) and R_ce[1, k] (2, 1, N), k = 0, 1, 2
    for a0, a1, a2 in cols:
        uk = c1 * a0 + s1 * a1
        Rce1.append(c1 * a1 - s1 * a0)
        Rce0.append(c23 * uk - s23 * a2)
    Rce22 = s23 * uk + c23 * r22
    sin5 = np.hypot(Rce0[2], Rce1[2])
    singular = sin5 < WRIST_TOL
    t4 = np.where(singular, 0.0, np.arctan2(Rce1[2], Rce0[2]))
    # M = Rz(-t4) Rce = Ry(t5) Rz(t6): t5 and t6 from M are exact for the t4 actually chosen, so
    # near the singularity (t4 ill-conditioned) the residual stays at rounding level; at the
    # singularity t4 = 0 and t6 takes the whole rotation about the aligned axes 4 and 6.
    c4, s4 = np.cos(t4), np.sin(t4)
    m02 = c4 * Rce0[2] + s4 * Rce1[2]
    m10 = -s4 * Rce0[0] + c4 * Rce1[0]
    m11 = -s4 * Rce0[1] + c4 * Rce1[1]
    t5 = np.arctan2(m02, Rce22)
    t6 = np.arctan2(m10, m11)
    t5 = np.where(singular, np.where(Rce22 >= 0.0, 0.0, np.pi), t5)
    t[3, :4] = t4.reshape(4, N)
    t[4, :4] = t5.reshape(4, N)
    t[5, :4] = t6.reshape(4, N)
    np.add(t[3, :4], np.pi, out=t[3, 4:])
    np.negative(t[4, :4], out=t[4, 4:])
    np.subtract(t[5, :4], np.pi, out=t[5, 4:])

    # FK confirmation of the four arm solutions (see opw_fk): R_fk = Rz(t1) Ry(t23) W with
    # W = Rz(t4) Ry(t5) Rz(t6), flange = wrist centre + c4 R_fk[:, 2]
    c5, s5 = np.cos(t5), np.sin(t5)
    c6, s6 = np.cos(t6), np.sin(t6)
    c5c6, c5s6 = c5 * c6, c5 * s6
    W = (
        (c4 * c5c6 - s4 * s6, -c4 * c5s6 - s4 * c6, c4 * s5),
        (s4 * c5c6 + c4 * s6, c4 * c6 - s4 * c5s6, s4 * s5),
        (-s5 * c6, s5 * s6, c5),
    )
    t2 = t[1, :4].reshape(2, 2, N)
    k_len = np.hypot(p.a2, p.c3)
    # sin / cos(t23 + psi3) by the addition theorem (psi3 is a constant)
    cx1 = p.c2 * np.sin(t2) + k_len * (s23 * np.cos(psi3) + c23 * np.sin(psi3)) + p.a1
    cz1 = p.c2 * np.cos(t2) + k_len * (c23 * np.cos(psi3) - s23 * np.sin(psi3))
    err = np.zeros((2, 2, N))
    for k, col in enumerate(cols):
        w0, w1, w2 = W[0][k], W[1][k], W[2][k]
        uk = c23 * w0 + s23 * w2  # row 0 of Ry(t23) W
        fk = (c1 * uk - s1 * w1, s1 * uk + c1 * w1, c23 * w2 - s23 * w0)  # column k of R_fk
        if k == 2:  # flange position: wrist centre + c4 R_fk[:, 2]
            centre = (cx1 * c1 - p.b * s1, cx1 * s1 + p.b * c1, cz1 + p.c1)
            for ci, fi, target in zip(centre, fk, (px, py, pz), strict=True):
                d = ci + p.c4 * fi
                d -= target
                np.maximum(err, np.abs(d, out=d), out=err)
        for fi, target in zip(fk, col, strict=True):
            fi -= target
            np.maximum(err, np.abs(fi, out=fi), out=err)
    err = err.reshape(4, N)
    singular = singular.reshape(4, N)
    ok = err < CHECK_TOL  # False for NaN
    ok[:2] &= ok_a
    ok[2:] &= ok_b
    valid = np.concatenate([ok, ok & ~singular])  # (8, N)

    q = t  # robot convention, in place: q = (t + offsets) * sign_corrections
    q += np.asarray(p.offsets)[:, None, None]
    q *= np.asarray(p.sign_corrections)[:, None, None]

    # reject repeats (modulo 2 pi, to 1e-9 rad) of lower-index valid solutions, over the 28 pairs
    # i < j: joint 4 preselects the candidate pairs (a repeat needs every joint within 1e-9; joint 4
    # tells the wrist flips and, through R_ce, the arm branches apart), the full comparison then runs
    # on the candidates only
    d4 = _wrapped_abs(q[3, _PAIR_I] - q[3, _PAIR_J])  # (28, N)
    cand = (d4 < 1e-9) & valid[_PAIR_I] & valid[_PAIR_J]
    if cand.any():
        pc, nc = np.nonzero(cand)
        ic, jc = _PAIR_I[pc], _PAIR_J[pc]
        same = _wrapped_abs(q[:, ic, nc] - q[:, jc, nc]).max(axis=0) < 1e-9
        valid[jc[same], nc[same]] = False
    q = np.where(valid, q, 0.0)  # also clears non-finite values of invalid solutions
    Q = np.ascontiguousarray(q.transpose(2, 1, 0))  # (N, 8, 6)
    valid = np.ascontiguousarray(valid.T)  # (N, 8)
    if single:
        return Q[0], valid[0]
    return Q, valid
