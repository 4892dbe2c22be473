"""Closed-form inverse kinematics of UR-style arms, all 8 branches, vectorised over N poses.

Frames follow the official ``ur_description``: the IK maps the pose of ``tool0`` in ``base``
(``Ts_base_tool0``) to joint angles ordered shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2,
wrist_3. The kinematic chain is the standard DH chain ``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with
``alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]``, ``a = [0, a2, a3, 0, 0, 0]``, ``d = [d1, 0, 0, d4, d5, d6]``.
Any DH set of this shape works (UR3/5/10/16/20/30, CB3 and e-series).

Derivation used here (frame ``i`` has axes ``x_i, y_i, z_i`` and origin ``o_i``, all in ``base``):

* wrist centre ``p5 = p6 - d6 z6``; joints 2-4 are parallel to ``z1 = (sin q1, -cos q1, 0)`` and
  ``p5 . z1 = d4``, so ``q1 = phi + asin(d4/r)`` or ``phi + pi - asin(d4/r)`` with
  ``phi = atan2(p5y, p5x)``, ``r = hypot(p5x, p5y)`` (shoulder bit);
* ``cos q5 = z6 . z1``, ``|sin q5| = |(x6 . z1, y6 . z1)|``, ``q5 = atan2(+-|sin q5|, cos q5)`` (wrist bit);
* ``z1 = sin q5 (cos q6 x6 - sin q6 y6) + cos q5 z6`` gives
  ``q6 = atan2(-(y6 . z1)/sin q5, (x6 . z1)/sin q5)``;
* with ``x5 = cos q6 x6 - sin q6 y6``, ``y5 = sin q6 x6 + cos q6 y6``: ``x4 = cos q5 x5 - sin q5 z6``,
  ``o4 = p5 + d5 y5``; ``q2 + q3 + q4 = atan2(x4 . y1, x4 . x1)``; the planar 2R problem
  ``(o4 . x1, o4z - d1) = a2 (c2, s2) + a3 (c23, s23)`` gives ``q3 = +-acos(.)`` (elbow bit) and ``q2``.

Branch index ``b = 4 * shoulder + 2 * wrist + elbow`` (see :data:`BRANCH_NAMES`):

* shoulder bit 0 ``shoulder-left``: the wrist centre lies on the ``-x1`` side of the shoulder,
  ``p5 . x1 <= 0`` with ``x1 = (cos q1, sin q1, 0)`` (the side a UR reaches to from its zero pose,
  ``q1 = phi + pi - asin(d4/r)``); bit 1 ``shoulder-right``: ``p5 . x1 >= 0`` (``q1 = phi + asin(d4/r)``);
* wrist bit 0 ``wrist-up``: ``sin q5 >= 0``; bit 1 ``wrist-down``: ``sin q5 <= 0``;
* elbow bit 0 ``elbow-up``: ``sin q3 >= 0`` (``q3`` in ``[0, pi]``); bit 1 ``elbow-down``: ``sin q3 <= 0``.

Singularities (never NaN/inf, always deterministic):

* wrist (``|sin q5| < wrist_tol``): joints 2, 3, 4 and 6 are parallel and ``q6`` is undetermined (a
  1-D family). ``q6 = q6_ref`` (default 0) when the elbow reaches the resulting wrist-1 centre,
  otherwise the q6 nearest to ``q6_ref`` (modulo 2 pi) for which it does (closed form, see
  ``_singular_q6``); ``q2..q4`` absorb the rest. Both wrist branches then carry the same q6 and differ
  only in the sign of the (tiny) q5. FK of such a solution matches the target to about ``wrist_tol``.
* shoulder (wrist centre on the cylinder ``r = |d4|`` around the base z axis) and elbow straight or
  folded (``|cos q3| = 1``): the ``asin``/``acos`` arguments are clipped to [-1, 1] when they exceed 1 by
  at most ``reach_tol``; beyond that the affected branches are unreachable (``valid`` False, q = 0).
  With ``d4 = 0`` and the wrist centre on the z axis, ``phi = atan2(0, 0) = 0`` is used.
* At a singular pose two distinct branch ids may carry (numerically) the same configuration; both are
  reported valid. The caller's manipulability filter removes them; nothing here deduplicates.

``expand_shifts`` adds every ``q_j + 2 pi k_j`` inside the joint limits (a 2 pi shift is a different
configuration for cable winding, the physical pose is identical). Membership is the exact float test
``lower <= q + k * 2pi <= upper`` (no tolerance), the stored value is that same float.

Performance (``benchmarks/bench_ik.py``, 10k UR5 poses, +-2 pi limits, elbow +-pi): about 7 physical
solutions and 227 configurations per pose (2.3 M rows, 109 MB). The IK runs with the pose axis last.
The expansion works in cache-sized blocks of solutions: the exact shift range per joint, then (when
all solutions have the same number of shifts per joint, the usual case) a small joint-pair table per
block gathered as 16-byte items straight into the output, so that apart from the outputs no fresh
memory is touched (page faults cost as much as the arithmetic here). Writing the 109 MB output is
most of the time, within about 1.4x of merely allocating and filling it. Mixed shift counts (OPW
arms, joints spanning more than 2 pi) copy each row from its parent's digit-0 row and recompute only
the entries with a nonzero shift digit. Index arrays are int32.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from pipeline.errors import RobotModelError
from pipeline.geometry.arrays import freeze

TWO_PI = 2.0 * np.pi
#: Solutions per block of the work buffers in :func:`_shift_range` (they stay in cache).
_BLOCK = 4096

BRANCH_NAMES: tuple[str, ...] = tuple(
    f"shoulder-{s}/wrist-{w}/elbow-{e}"
    for s in ("left", "right")
    for w in ("up", "down")
    for e in ("up", "down")
)
"""Name of branch ``b`` (index into the tuple), ``b = 4 * shoulder + 2 * wrist + elbow``."""

_DH_KEYS = ("d1", "a2", "a3", "d4", "d5", "d6")


@dataclass(frozen=True)
class UrDH:
    """DH lengths of a UR-style arm (standard DH, ``base`` to ``tool0``)."""

    d1: float
    """Shoulder height [m]."""
    a2: float
    """Upper arm length [m] (negative on UR arms)."""
    a3: float
    """Forearm length [m] (negative on UR arms)."""
    d4: float
    """Shoulder-to-wrist lateral offset [m]."""
    d5: float
    """Wrist 1 to wrist 2 offset [m]."""
    d6: float
    """Wrist 2 to flange (tool0) offset [m]."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise RobotModelError(
                    f"pipeline.robot.ik.UrDH: field '{f.name}' must be a number [m], got {v!r}"
                ) from None
            if not np.isfinite(fv):
                raise RobotModelError(
                    f"pipeline.robot.ik.UrDH: field '{f.name}' must be finite [m], got {v!r}"
                )
            object.__setattr__(self, f.name, fv)
        if self.a2 == 0.0 or self.a3 == 0.0:
            raise RobotModelError(
                f"pipeline.robot.ik.UrDH: fields 'a2' and 'a3' must be non-zero [m], got {self.a2}, {self.a3}"
            )

    @classmethod
    def from_mapping(cls, m: Mapping, *, source: str = "robot DH") -> UrDH:
        """Build from a mapping with keys d1, a2, a3, d4, d5, d6 [m].

        Args:
            m: Mapping with exactly the DH keys (lengths in [m]).
            source: Name of the file/section used in error messages.

        Raises:
            RobotModelError: A key is missing, unknown or not a finite number.
        """
        if not isinstance(m, Mapping):
            raise RobotModelError(f"{source}: DH must be a mapping with keys {', '.join(_DH_KEYS)}")
        missing = [k for k in _DH_KEYS if k not in m]
        unknown = sorted(str(k) for k in m if k not in _DH_KEYS)
        if missing:
            raise RobotModelError(
                f"{source}: missing DH key(s) {', '.join(missing)}; needs {', '.join(_DH_KEYS)}"
            )
        if unknown:
            raise RobotModelError(
                f"{source}: unknown DH key(s) {', '.join(unknown)}; valid: {', '.join(_DH_KEYS)}"
            )
        try:
            return cls(**{k: m[k] for k in _DH_KEYS})
        except RobotModelError as err:
            raise RobotModelError(f"{source}: {err}") from None


def wrap_to_pi(x: np.ndarray) -> np.ndarray:
    """Wrap angles [rad] to (-pi, pi] (any shape)."""
    x = np.asarray(x, dtype=float)
    w = x - TWO_PI * np.rint(x * (1.0 / TWO_PI))
    w = np.where(w > np.pi, w - TWO_PI, w)
    return np.where(w <= -np.pi, w + TWO_PI, w)


def _check_Ts(Ts: np.ndarray, name: str) -> tuple[np.ndarray, bool]:
    T = np.asarray(Ts, dtype=float)
    if T.shape == (4, 4):
        return T[None], True
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise ValueError(f"pipeline.robot.ik: '{name}' must have shape (N, 4, 4) or (4, 4), got {T.shape}")
    return T, False


def fk_dh(dh: UrDH, Q: np.ndarray) -> np.ndarray:
    """Forward kinematics ``Ts_base_tool0`` of the DH chain, vectorised.

    Args:
        dh: DH lengths [m].
        Q: Joint angles (M, 6) or (6,) [rad].

    Returns:
        Poses of ``tool0`` in ``base`` (M, 4, 4) (or (4, 4) for a single (6,) input) [m].
    """
    Qa = np.asarray(Q, dtype=float)
    single = Qa.ndim == 1
    if single:
        Qa = Qa[None]
    if Qa.ndim != 2 or Qa.shape[1] != 6:
        raise ValueError(f"pipeline.robot.ik: 'Q' must have shape (M, 6) or (6,), got {np.shape(Q)}")
    q1, q2, q3, q4, q5, q6 = Qa.T
    c1, s1 = np.cos(q1), np.sin(q1)
    q23 = q2 + q3
    q234 = q23 + q4
    c5, s5 = np.cos(q5), np.sin(q5)
    c6, s6 = np.cos(q6), np.sin(q6)
    c234, s234 = np.cos(q234), np.sin(q234)
    # frame 1 axes in base: x1 = (c1, s1, 0), y1 = (0, 0, 1), z1 = (s1, -c1, 0)
    x1 = np.stack([c1, s1, np.zeros_like(c1)], -1)
    z1 = np.stack([s1, -c1, np.zeros_like(c1)], -1)
    y1 = np.zeros_like(x1)
    y1[:, 2] = 1.0
    # frame 4: x4 = c234 x1 + s234 y1, y4 = z1, z4 = s234 x1 - c234 y1
    x4 = c234[:, None] * x1 + s234[:, None] * y1
    z4 = s234[:, None] * x1 - c234[:, None] * y1
    reach_x = dh.a2 * np.cos(q2) + dh.a3 * np.cos(q23)
    reach_y = dh.a2 * np.sin(q2) + dh.a3 * np.sin(q23)
    o4 = reach_x[:, None] * x1 + reach_y[:, None] * y1 + dh.d4 * z1
    o4[:, 2] += dh.d1
    # frame 5 (R45 = Rz(q5) Rx(-pi/2)): x5 = c5 x4 + s5 y4, y5 = -z4, z5 = -s5 x4 + c5 y4
    x5 = c5[:, None] * x4 + s5[:, None] * z1
    y5 = -z4
    z5 = -s5[:, None] * x4 + c5[:, None] * z1
    o5 = o4 + dh.d5 * z4
    # frame 6 (Rz(q6)): x6 = c6 x5 + s6 y5, y6 = -s6 x5 + c6 y5, z6 = z5
    T = np.zeros((Qa.shape[0], 4, 4))
    T[:, :3, 0] = c6[:, None] * x5 + s6[:, None] * y5
    T[:, :3, 1] = -s6[:, None] * x5 + c6[:, None] * y5
    T[:, :3, 2] = z5
    T[:, :3, 3] = o5 + dh.d6 * z5
    T[:, 3, 3] = 1.0
    return T[0] if single else T


def _singular_q6(ref: np.ndarray, u5: np.ndarray, v5: np.ndarray, a: tuple, b: tuple, dh: UrDH) -> np.ndarray:
    """q6 [rad] (K,) at a wrist singularity: ``ref`` if the arm reaches with it, else the nearest q6 that can.

    With ``z6 = +-z1`` joints 2, 3, 4 and 6 are parallel; for a chosen q6 the wrist-1 centre is
    ``o4 = P + d5 (sin q6 a + cos q6 b)`` in the arm plane (``P = (u5, v5)``, ``a``/``b`` the in-plane
    coordinates of ``x6``/``y6``), and the 2R elbow reaches it iff ``rmin <= |o4| <= rmax``.
    ``|o4|^2 = |P|^2 + d5^2 + 2 d5 rho cos(q6 - t0)`` gives the admissible q6 interval in closed form.

    Args:
        ref: Preferred q6 (K,) [rad].
        u5: Wrist centre along x1 (K,) [m].
        v5: Wrist centre height above the shoulder (K,) [m].
        a: In-plane coordinates (x6 . x1, x6 . y1), two (K,) arrays [-].
        b: In-plane coordinates (y6 . x1, y6 . y1), two (K,) arrays [-].
        dh: DH lengths [m].
    """
    A = a[0] * u5 + a[1] * v5
    B = b[0] * u5 + b[1] * v5
    rho = np.hypot(A, B)
    d5 = dh.d5
    rmin = abs(abs(dh.a2) - abs(dh.a3))
    rmax = abs(dh.a2) + abs(dh.a3)
    r2 = u5 * u5 + v5 * v5 + d5 * d5
    den = 2.0 * d5 * rho
    ok = den > 1e-12
    dens = np.where(ok, den, 1.0)
    cl = (rmin * rmin - r2) / dens  # cos(q6 - t0) >= cl
    ch = (rmax * rmax - r2) / dens  # cos(q6 - t0) <= ch
    feasible = ok & (cl <= 1.0) & (ch >= -1.0) & (cl <= ch)
    t0 = np.arctan2(A, B)
    dlo = np.arccos(np.clip(ch, -1.0, 1.0))  # admissible |q6 - t0| in [dlo, dhi]
    dhi = np.arccos(np.clip(cl, -1.0, 1.0))
    dref = wrap_to_pi(ref - t0)
    dabs = np.clip(np.abs(dref), dlo, dhi)
    q6 = t0 + np.where(dref < 0.0, -dabs, dabs)
    return np.where(feasible, q6, ref)


def ik_branches(
    dh: UrDH,
    Ts_base_tool0: np.ndarray,
    *,
    wrist_tol: float = 1e-9,
    reach_tol: float = 1e-9,
    q6_ref: float | np.ndarray = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """All 8 closed-form IK branches for N poses.

    Branch ``b = 4 * shoulder + 2 * wrist + elbow`` (names in :data:`BRANCH_NAMES`, sign definitions in
    the module docstring: shoulder bit from the sign of ``p5 . x1``, wrist bit from the sign of
    ``sin q5``, elbow bit from the sign of ``sin q3``). Rotations are assumed orthonormal.

    Args:
        dh: DH lengths [m].
        Ts_base_tool0: Target poses of ``tool0`` in ``base`` (N, 4, 4) or (4, 4) [m].
        wrist_tol: Below this ``|sin q5|`` [-] the wrist is singular and q6 is chosen from ``q6_ref``
            (``q6_ref`` itself when reachable, else the nearest reachable q6).
        reach_tol: ``asin``/``acos`` arguments up to ``1 + reach_tol`` [-] are clipped to 1 (still valid);
            larger ones make the branch unreachable.
        q6_ref: Preferred ``q6`` [rad] at a wrist singularity, scalar or (N,) (e.g. the previous waypoint's).

    Returns:
        ``q`` (N, 8, 6) [rad], each joint wrapped to (-pi, pi], 0 where invalid; ``valid`` (N, 8) bool.
        For a (4, 4) input: (8, 6) and (8,). Non-finite poses are invalid. Coinciding branches at
        singular poses are all reported valid.
    """
    T, single = _check_Ts(Ts_base_tool0, "Ts_base_tool0")
    QT, validT = _ik_planes(dh, T, wrist_tol, reach_tol, q6_ref)  # (6, 8, N), (8, N)
    Qb = np.ascontiguousarray(QT.transpose(2, 1, 0))  # (N, 8, 6)
    valid = np.ascontiguousarray(validT.T)  # (N, 8)
    if single:
        return Qb[0], valid[0]
    return Qb, valid


def _ik_planes(
    dh: UrDH, T: np.ndarray, wrist_tol: float, reach_tol: float, q6_ref: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Core of :func:`ik_branches` with the pose axis last: q (6, 8, N) [rad] and valid (8, N).

    Branch axes lead and the N poses are the contiguous last axis so every numpy operation runs
    long inner loops (about 2x faster than pose-major (N, 2, 2) layouts).
    """
    N = T.shape[0]
    finite = np.isfinite(T.reshape(N, 16)).all(axis=1)
    if not finite.all():
        T = np.where(finite[:, None, None], T, np.eye(4))
    d1, a2, a3, d4, d5, d6 = dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6
    R = np.ascontiguousarray(T.reshape(N, 16)[:, :12].T)  # (12, N): row 4*i + j is T[:, i, j]
    x6x, x6y, x6z = R[0], R[4], R[8]
    y6x, y6y, y6z = R[1], R[5], R[9]
    z6x, z6y, z6z = R[2], R[6], R[10]

    # ---- shoulder (2, N): index 0 = left (p5.x1 <= 0), 1 = right (p5.x1 >= 0)
    p5x = R[3] - d6 * z6x
    p5y = R[7] - d6 * z6y
    p5z = R[11] - d6 * z6z
    r = np.hypot(p5x, p5y)
    pos = r > 0.0
    rs = np.where(pos, r, 1.0)
    cphi = np.where(pos, p5x / rs, 1.0)  # phi = atan2(0, 0) = 0 on the axis
    sphi = np.where(pos, p5y / rs, 0.0)
    s_arg = np.where(pos, d4 / rs, np.inf) if d4 != 0.0 else np.zeros_like(r)
    ok_sh = (np.abs(s_arg) <= 1.0 + reach_tol) & finite  # (N,)
    sa = np.clip(s_arg, -1.0, 1.0)
    ca = np.sqrt((1.0 - sa) * (1.0 + sa))
    asn = np.arcsin(sa)
    phi = np.arctan2(p5y, p5x)
    # left: q1 = phi + pi - asin, right: q1 = phi + asin
    q1 = np.stack([phi + np.pi - asn, phi + asn])  # (2, N)
    c1 = np.stack([-(cphi * ca + sphi * sa), cphi * ca - sphi * sa])
    s1 = np.stack([-(sphi * ca - cphi * sa), sphi * ca + cphi * sa])

    # ---- wrist (2, 2, N): [shoulder, wrist], wrist 0 = up (sin q5 >= 0), 1 = down; z1 = (s1, -c1, 0)
    zx = s1 * x6x - c1 * x6y  # z1 . x6
    zy = s1 * y6x - c1 * y6y  # z1 . y6
    zz = s1 * z6x - c1 * z6y  # z1 . z6 = cos q5
    s5a = np.hypot(zx, zy)
    q5u = np.arctan2(s5a, zz)
    q5 = np.stack([q5u, -q5u], axis=1)  # atan2 is odd in its first argument
    s5 = np.stack([s5a, -s5a], axis=1)
    c5 = zz[:, None, :]
    sing = s5a < wrist_tol  # (2, N)
    s5s = np.where(sing, 1.0, s5a)
    c6u = zx / s5s
    s6u = -zy / s5s
    c6 = np.stack([c6u, -c6u], axis=1)
    s6 = np.stack([s6u, -s6u], axis=1)
    q6u = np.arctan2(-zy, zx)
    q6 = np.stack([q6u, q6u + np.pi], axis=1)
    if sing.any():
        ref = np.asarray(q6_ref, dtype=float)
        if ref.ndim > 1 or ref.size not in (1, N):
            raise ValueError(f"pipeline.robot.ik: 'q6_ref' must be a scalar or shape ({N},), got {ref.shape}")
        ref = np.broadcast_to(ref.reshape(-1), (N,))
        s_i, r_i = np.nonzero(sing)
        c1s, s1s = c1[s_i, r_i], s1[s_i, r_i]
        q6s = _singular_q6(
            ref[r_i],
            c1s * p5x[r_i] + s1s * p5y[r_i],
            p5z[r_i] - d1,
            (c1s * x6x[r_i] + s1s * x6y[r_i], x6z[r_i]),
            (c1s * y6x[r_i] + s1s * y6y[r_i], y6z[r_i]),
            dh,
        )
        q6[s_i, :, r_i] = q6s[:, None]
        c6[s_i, :, r_i] = np.cos(q6s)[:, None]
        s6[s_i, :, r_i] = np.sin(q6s)[:, None]
    # x5 = c6 x6 - s6 y6, y5 = s6 x6 + c6 y6, x4 = c5 x5 - s5 z6, o4 = p5 + d5 y5
    x4x = c5 * (c6 * x6x - s6 * y6x) - s5 * z6x
    x4y = c5 * (c6 * x6y - s6 * y6y) - s5 * z6y
    x4z = c5 * (c6 * x6z - s6 * y6z) - s5 * z6z
    o4x = p5x + d5 * (s6 * x6x + c6 * y6x)
    o4y = p5y + d5 * (s6 * x6y + c6 * y6y)
    o4z = p5z + d5 * (s6 * x6z + c6 * y6z)
    c1w, s1w = c1[:, None, :], s1[:, None, :]
    q234 = np.arctan2(x4z, c1w * x4x + s1w * x4y)
    u = c1w * o4x + s1w * o4y  # o4 . x1 (o1 = (0, 0, d1) has no x1 part)
    v = o4z - d1  # o4 . y1 - d1

    # ---- elbow (2, 2, 2, N): [shoulder, wrist, elbow], elbow 0 = up (q3 in [0, pi]), 1 = down
    c3 = (u * u + v * v - (a2 * a2 + a3 * a3)) / (2.0 * a2 * a3)
    ok_el = np.abs(c3) <= 1.0 + reach_tol  # (2, 2, N)
    cc = np.clip(c3, -1.0, 1.0)
    q3u = np.arccos(cc)
    s3u = np.sqrt((1.0 - cc) * (1.0 + cc))
    beta = np.arctan2(a3 * s3u, a2 + a3 * cc)
    gam = np.arctan2(v, u)

    QT = np.empty((6, 2, 2, 2, N))
    QT[0] = wrap_to_pi(q1)[:, None, None, :]
    QT[1, :, :, 0] = wrap_to_pi(gam - beta)
    QT[1, :, :, 1] = wrap_to_pi(gam + beta)
    QT[2, :, :, 0] = q3u
    QT[2, :, :, 1] = np.where(q3u >= np.pi, np.pi, -q3u)
    QT[3, :, :, 0] = wrap_to_pi(q234 - QT[1, :, :, 0] - q3u)
    QT[3, :, :, 1] = wrap_to_pi(q234 - QT[1, :, :, 1] + q3u)
    QT[4] = np.where(q5 <= -np.pi, np.pi, q5)[:, :, None, :]
    QT[5] = wrap_to_pi(q6)[:, :, None, :]
    valid = np.empty((2, 2, 2, N), dtype=bool)
    valid[:] = (ok_sh & ok_el)[:, :, None, :]
    QT = QT.reshape(6, 8, N)
    valid = valid.reshape(8, N)
    QT *= valid
    return QT, valid


def _check_limits(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != (6,) or hi.shape != (6,):
        raise RobotModelError(
            f"pipeline.robot.ik: joint limits 'lower'/'upper' must have shape (6,), got {lo.shape}/{hi.shape}"
        )
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise RobotModelError("pipeline.robot.ik: joint limits 'lower'/'upper' must be finite [rad]")
    if (lo > hi).any():
        raise RobotModelError(
            f"pipeline.robot.ik: joint limits need lower <= upper, got lower {lo} upper {hi}"
        )
    return lo, hi


def _shift_range(QT: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First admissible shift ``k_lo`` and number of shifts ``n`` [-] per (joint, solution), exactly.

    ``k_lo`` is the smallest integer with ``Q + k_lo*2pi >= lo`` and ``k_hi`` the largest with
    ``Q + k_hi*2pi <= hi`` (the float test itself defines both); ``n = max(k_hi - k_lo + 1, 0)``.

    Args:
        QT: Angles (6, P) [rad].
        lo: Lower limits (6,) [rad].
        hi: Upper limits (6,) [rad].

    Returns:
        ``k_lo`` (6, P) and ``n`` (6, P), float arrays with integral values.

    Raises:
        ValueError: ``QT`` has a non-finite value.
    """
    P = QT.shape[1]
    k_lo = np.empty((6, P))
    n = np.empty((6, P))
    # blocks of _BLOCK solutions: the work buffers stay in cache and fresh memory (page faults, which
    # cost as much as the arithmetic here) is touched only for the two outputs
    X = np.empty((2, 6, min(P, _BLOCK)))
    K = np.empty_like(X)
    for c0 in range(0, P, _BLOCK):
        c1 = min(P, c0 + _BLOCK)
        q = QT[:, c0:c1]
        x, k = X[:, :, : c1 - c0], K[:, :, : c1 - c0]
        # x[0] = (lo - Q) / 2pi, x[1] = (Q - hi) / 2pi = -((hi - Q) / 2pi) bit for bit, so one ceil
        # gives k_lo = ceil(x[0]) and k_hi = floor((hi - Q) / 2pi) = -ceil(x[1]); the float estimate is
        # corrected near integers, where rounding may put it off by one
        np.subtract(lo[:, None], q, out=x[0])
        np.subtract(q, hi[:, None], out=x[1])
        x *= 1.0 / TWO_PI
        np.ceil(x, out=k)
        # gate: D = k - x in [0, 1] is the distance up to the next integer; only when some x comes
        # within 2e-9 of an integer (a superset of the 1e-9 test below) is the near mask built. NaN in
        # D means a non-finite Q.
        D = np.subtract(k, x, out=x)
        d_lo, d_hi = D.min(), D.max()
        if not (d_lo >= 0.0 and d_hi <= 1.0):
            raise ValueError("pipeline.robot.ik: 'Q' must be finite [rad]")
        if d_lo < 2e-9 or d_hi > 1.0 - 2e-9:
            np.subtract(lo[:, None], q, out=x[0])  # x again, as above
            np.subtract(q, hi[:, None], out=x[1])
            x *= 1.0 / TWO_PI
            r = np.rint(x)
            r -= x
            near = np.abs(r, out=r) < 1e-9
            if near.any():
                s, j, c = np.nonzero(near)
                qn, kk = q[j, c], k[s, j, c]
                low = s == 0
                b = np.where(low, lo[j], hi[j])
                kk = np.where(low, kk, -kk)  # k_lo resp. k_hi
                for _ in range(2):  # the estimate is off by at most one near an integer
                    kk = np.where(low & (qn + kk * TWO_PI < b), kk + 1.0, kk)
                    kk = np.where(low & (qn + (kk - 1.0) * TWO_PI >= b), kk - 1.0, kk)
                    kk = np.where(~low & (qn + kk * TWO_PI > b), kk - 1.0, kk)
                    kk = np.where(~low & (qn + (kk + 1.0) * TWO_PI <= b), kk + 1.0, kk)
                k[s, j, c] = np.where(low, kk, -kk)
        k_lo[:, c0:c1] = k[0]
        nb = np.subtract(1.0, k[0], out=n[:, c0:c1])
        nb -= k[1]
    np.maximum(n, 0.0, out=n)
    return k_lo, n


def expand_shifts(Q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every ``2 pi`` shift combination of each solution that lies inside the joint limits.

    A shifted value is ``Q[p, j] + k * 2pi`` (``k`` integer, as many as the limits allow), kept when
    ``lower[j] <= value <= upper[j]`` (inclusive, no tolerance).

    Args:
        Q: Physical solutions (P, 6) [rad] (any values, usually wrapped to (-pi, pi]).
        lower: Lower joint limits (6,) [rad].
        upper: Upper joint limits (6,) [rad].

    Returns:
        ``Qx`` (M, 6) [rad] and ``parent`` (M,) int32, the row of ``Q`` each came from. Rows are
        parent-major; inside one parent the shifts are in lexicographic order of ``(k_1, ..., k_6)``
        (ascending values per joint, joint 6 fastest). A solution with a joint that no shift brings
        inside the limits contributes no row.
    """
    lo, hi = _check_limits(lower, upper)
    Qx, parent, _ = _expand(Q, lo, hi)
    return Qx, parent


def _expand(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`expand_shifts` that also returns the number of rows per solution (P,)."""
    Qa = np.asarray(Q, dtype=float)
    if Qa.ndim != 2 or Qa.shape[1] != 6:
        raise ValueError(f"pipeline.robot.ik: 'Q' must have shape (P, 6), got {Qa.shape}")
    return _expand_t(np.ascontiguousarray(Qa.T), lo, hi)


def _expand_t(QT: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_expand` of the joint-major solutions ``QT`` (6, P), C-contiguous."""
    P = QT.shape[1]
    if P == 0:
        return np.zeros((0, 6)), np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int64)
    # first admissible k and number of shifts per (joint, solution), joint-major so numpy runs long
    # inner loops; the exact test lo <= Q + k*2pi <= hi defines them (and rejects a non-finite Q)
    k_lo, nf = _shift_range(QT, lo, hi)  # (6, P) float, integral values
    n_lo, n_hi = nf.min(axis=1), nf.max(axis=1)
    if (n_lo == n_hi).all():  # every solution has the same number of shifts per joint (the usual case)
        nj = tuple(int(x) for x in n_hi)
        c = nj[0] * nj[1] * nj[2] * nj[3] * nj[4] * nj[5]
        count = np.full(P, c, dtype=np.int64)
        parent = np.repeat(np.arange(P, dtype=np.int32), c)
        if c == 0:
            return np.zeros((0, 6)), parent, count
        return _expand_uniform(QT, k_lo, nj), parent, count
    n = nf.astype(np.int64)  # (6, P) options per joint
    count = n[0] * n[1] * n[2] * n[3] * n[4] * n[5]  # (P,) int64
    parent = np.repeat(np.arange(P, dtype=np.int32), count)
    M = parent.shape[0]
    if M == 0:
        return np.zeros((0, 6)), parent, count
    if M <= 8 * P:  # few rows per solution: decode the shift digits row by row
        return _expand_rows(QT, k_lo, n, n_hi, parent, count), parent, count
    return _expand_groups(QT, k_lo, n, n_hi, count), parent, count


def _expand_rows(
    QT: np.ndarray, k_lo: np.ndarray, n: np.ndarray, n_hi: np.ndarray, parent: np.ndarray, count: np.ndarray
) -> np.ndarray:
    """Rows (M, 6) of :func:`_expand` from per-row mixed-radix digits (cheap when M is a few times P).

    Row ``r`` of parent ``p`` has the local index ``l = r - offset_p``; its digit for joint ``j`` (joint 6
    fastest) is ``a_j``, and its value ``Q[p, j] + (k_lo[j, p] + a_j) 2pi``, the same float operations as
    the joint-pair table of the other paths. Every row starts as its parent's digit-0 row; only the
    entries with a digit > 0 are then computed.
    """
    M = parent.shape[0]
    V0 = k_lo + 0  # as k_lo + 0 in the table: -0.0 becomes +0.0
    V0 *= TWO_PI
    V0 += QT
    Qx = np.ascontiguousarray(V0.T).take(parent, axis=0)  # (M, 6)
    vary = [j for j in range(5, -1, -1) if n_hi[j] > 1.0]  # joint 6 fastest
    if vary:
        offsets = np.cumsum(count) - count
        local = np.arange(M, dtype=np.int64) - np.repeat(offsets, count)
        for j in vary:
            nj = n[j].take(parent)
            digit = local % nj
            local //= nj
            rows = np.flatnonzero(digit)
            pr = parent[rows]
            kk = k_lo[j].take(pr) + digit[rows]
            kk *= TWO_PI
            Qx[rows, j] = QT[j].take(pr) + kk
    return Qx


def _expand_groups(
    QT: np.ndarray, k_lo: np.ndarray, n: np.ndarray, n_hi: np.ndarray, count: np.ndarray
) -> np.ndarray:
    """Rows (M, 6) of :func:`_expand`, one gather per group of solutions with the same shift counts."""
    M = int(count.sum())
    nmax = int(n_hi.max())
    pairs = _pair_table(QT, k_lo, (nmax,) * 6)  # (P, 3 nmax^2) complex128
    n = n.T  # (P, 6)
    has = count > 0
    base = nmax + 1
    code = n[:, 0] + base * (
        n[:, 1] + base * (n[:, 2] + base * (n[:, 3] + base * (n[:, 4] + base * n[:, 5])))
    )
    groups = [np.flatnonzero(code == u) for u in np.unique(code[has])]
    Qx = np.empty((M, 6))
    offsets = np.cumsum(count) - count
    for idx in groups:
        nj = tuple(int(x) for x in n[idx[0]])
        take_cols = _pair_columns(nj, (nmax,) * 6)
        block = np.take(pairs[idx], take_cols, axis=1).view(np.float64).reshape(-1, 6)  # (G * c, 6)
        dest = (offsets[idx][:, None] + np.arange(len(take_cols) // 3)).ravel()
        Qx[dest] = block
    return Qx


def _pair_table(QT: np.ndarray, k_lo: np.ndarray, size: tuple[int, ...]) -> np.ndarray:
    """Joint-pair table (P, L) complex128 of shifted values, L = sum over pairs m of size[2m] size[2m+1].

    Pair ``m`` (joints ``2m``, ``2m+1``) occupies the columns from ``sum_{m' < m} size[2m'] size[2m'+1]``
    on; its entry ``(a, b)`` (column offset ``a * size[2m+1] + b``) holds the two floats
    ``(Q_2m + (k_lo + a) 2pi, Q_2m+1 + (k_lo + b) 2pi)``. Read as complex128 the gather in the caller
    moves 16-byte items (1.4x faster than 8-byte ones).
    """
    P = QT.shape[1]
    vals = [QT + (k_lo + i) * TWO_PI for i in range(max(size))]  # (6, P) each, ascending in k
    L = sum(size[2 * m] * size[2 * m + 1] for m in range(3))
    table = np.empty((L, P, 2))  # built joint-major (long inner loops), transposed once
    col = 0
    for m in range(3):
        for a in range(size[2 * m]):
            for b in range(size[2 * m + 1]):
                table[col, :, 0] = vals[a][2 * m]
                table[col, :, 1] = vals[b][2 * m + 1]
                col += 1
    return np.ascontiguousarray(table.view(np.complex128)[..., 0].T)


def _pair_columns(nj: tuple[int, ...], size: tuple[int, ...]) -> np.ndarray:
    """Columns of a :func:`_pair_table` (laid out for ``size``) giving the shifts ``nj`` per joint.

    Returns ``(c * 3,)`` intp, ``c = prod(nj)``: for each shift combination in lexicographic order
    (joint 6 fastest) the columns of pairs 0, 1, 2.
    """
    digits = np.indices(nj).reshape(6, -1).T  # (c, 6)
    width = np.array([size[2 * m] * size[2 * m + 1] for m in range(3)])
    start = np.cumsum(width) - width
    cols = start + digits[:, 0::2] * np.array(size[1::2]) + digits[:, 1::2]
    return cols.ravel()


def _expand_uniform(QT: np.ndarray, k_lo: np.ndarray, nj: tuple[int, ...]) -> np.ndarray:
    """Rows (P * c, 6) of :func:`_expand` when every solution has ``nj`` shifts per joint (c > 0).

    Blocks of ``_BLOCK`` solutions: each block's joint-pair table stays in cache and is gathered
    straight into its (contiguous) slice of the output, so only the output itself is fresh memory.
    """
    P = QT.shape[1]
    cols = _pair_columns(nj, nj)
    out = np.empty((P, len(cols)), dtype=np.complex128)  # (P, 3c): row p holds the c rows of parent p
    for b0 in range(0, P, _BLOCK):
        b1 = min(P, b0 + _BLOCK)
        pairs = _pair_table(QT[:, b0:b1], k_lo[:, b0:b1], nj)
        # mode="clip" (the columns are in range) lets take write into out without a buffer
        np.take(pairs, cols, axis=1, out=out[b0:b1], mode="clip")
    return out.view(np.float64).reshape(-1, 6)


@dataclass(frozen=True)
class IkSolutions:
    """IK result for N poses: physical branch solutions and their 2 pi shifts inside the limits."""

    q: np.ndarray
    """Every configuration incl. 2 pi shifts inside the limits (M, 6) [rad]."""
    pose: np.ndarray
    """Index of the target pose of each configuration (M,) int32, 0..N-1."""
    branch: np.ndarray
    """Branch id of each configuration (M,) int32, 0..7 (see :data:`BRANCH_NAMES`)."""
    parent: np.ndarray
    """Row of ``q_phys`` each configuration is a shift of (M,) int32."""
    q_phys: np.ndarray
    """Valid unshifted branch solutions, wrapped to (-pi, pi] (P, 6) [rad], pose-major then branch."""
    pose_phys: np.ndarray
    """Index of the target pose of each physical solution (P,) int32."""
    branch_phys: np.ndarray
    """Branch id of each physical solution (P,) int32, 0..7."""
    n_poses: int = -1
    """Number of target poses N (-1: unknown)."""

    def __post_init__(self) -> None:
        q, qp = self.q, self.q_phys
        M = q.shape[0] if q.ndim == 2 else -1
        P = qp.shape[0] if qp.ndim == 2 else -1
        if q.ndim != 2 or q.shape[1] != 6 or qp.ndim != 2 or qp.shape[1] != 6:
            raise ValueError(
                f"pipeline.robot.ik.IkSolutions: 'q'/'q_phys' must be (M, 6)/(P, 6), got {q.shape}/{qp.shape}"
            )
        for name, arr, ln in (
            ("pose", self.pose, M),
            ("branch", self.branch, M),
            ("parent", self.parent, M),
            ("pose_phys", self.pose_phys, P),
            ("branch_phys", self.branch_phys, P),
        ):
            if arr.shape != (ln,):
                raise ValueError(
                    f"pipeline.robot.ik.IkSolutions: '{name}' must have shape ({ln},), got {arr.shape}"
                )
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                freeze(v)

    @property
    def n_phys(self) -> int:
        """Number P of physical (unshifted) solutions."""
        return int(self.q_phys.shape[0])


def solve_ik(
    dh: UrDH,
    Ts_base_tool0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    wrist_tol: float = 1e-9,
    reach_tol: float = 1e-9,
    q6_ref: float | np.ndarray = 0.0,
) -> IkSolutions:
    """:func:`ik_branches` + :func:`expand_shifts` with bookkeeping.

    Args:
        dh: DH lengths [m].
        Ts_base_tool0: Target poses of ``tool0`` in ``base`` (N, 4, 4) or (4, 4) [m].
        lower: Lower joint limits (6,) [rad].
        upper: Upper joint limits (6,) [rad].
        wrist_tol: See :func:`ik_branches` [-].
        reach_tol: See :func:`ik_branches` [-].
        q6_ref: See :func:`ik_branches` [rad].

    Returns:
        The solutions; ``q`` is parent-major, ``q_phys`` is pose-major then branch id.
    """
    lo, hi = _check_limits(lower, upper)
    T, _ = _check_Ts(Ts_base_tool0, "Ts_base_tool0")
    QT, validT = _ik_planes(dh, T, wrist_tol, reach_tol, q6_ref)  # (6, 8, N), (8, N)
    pose_phys, branch_phys = np.nonzero(validT.T)  # pose-major, then branch
    q_t = QT[:, branch_phys, pose_phys]  # (6, P), joint-major as the expansion wants it
    q_phys = np.ascontiguousarray(q_t.T)  # (P, 6)
    pose_phys = pose_phys.astype(np.int32)
    branch_phys = branch_phys.astype(np.int32)
    Qx, parent, count = _expand_t(q_t, lo, hi)
    return IkSolutions(
        q=Qx,
        pose=np.repeat(pose_phys, count),
        branch=np.repeat(branch_phys, count),
        parent=parent,
        q_phys=q_phys,
        pose_phys=pose_phys,
        branch_phys=branch_phys,
        n_poses=int(T.shape[0]),
    )


__all__ = [
    "BRANCH_NAMES",
    "IkSolutions",
    "UrDH",
    "expand_shifts",
    "fk_dh",
    "ik_branches",
    "solve_ik",
    "wrap_to_pi",
]
