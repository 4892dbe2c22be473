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

* wrist (``|sin q5| < wrist_tol``): ``q6`` is undetermined; it is set to ``q6_ref`` (default 0) and
  ``q2..q4`` absorb the rest. FK of such a solution matches the target to about ``wrist_tol`` [m, rad].
* shoulder (wrist centre on the cylinder ``r = |d4|`` around the base z axis) and elbow straight or
  folded (``|cos q3| = 1``): the ``asin``/``acos`` arguments are clipped to [-1, 1] when they exceed 1 by
  at most ``reach_tol``; beyond that the affected branches are unreachable (``valid`` False, q = 0).
  With ``d4 = 0`` and the wrist centre on the z axis, ``phi = atan2(0, 0) = 0`` is used.
* At a singular pose two distinct branch ids may carry (numerically) the same configuration; both are
  reported valid. The caller's manipulability filter removes them; nothing here deduplicates.

``expand_shifts`` adds every ``q_j + 2 pi k_j`` inside the joint limits (a 2 pi shift is a different
configuration for cable winding, the physical pose is identical).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from pipeline.errors import RobotModelError

TWO_PI = 2.0 * np.pi

BRANCH_NAMES: tuple[str, ...] = tuple(
    f"shoulder-{s}/wrist-{w}/elbow-{e}" for s in ("left", "right") for w in ("up", "down") for e in ("up", "down")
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
                raise RobotModelError(f"UrDH: field '{f.name}' must be a number [m], got {v!r}") from None
            if not np.isfinite(fv):
                raise RobotModelError(f"UrDH: field '{f.name}' must be finite [m], got {v!r}")
            object.__setattr__(self, f.name, fv)
        if self.a2 == 0.0 or self.a3 == 0.0:
            raise RobotModelError(f"UrDH: fields 'a2' and 'a3' must be non-zero [m], got {self.a2}, {self.a3}")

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
            raise RobotModelError(f"{source}: missing DH key(s) {', '.join(missing)}; needs {', '.join(_DH_KEYS)}")
        if unknown:
            raise RobotModelError(f"{source}: unknown DH key(s) {', '.join(unknown)}; valid: {', '.join(_DH_KEYS)}")
        try:
            return cls(**{k: m[k] for k in _DH_KEYS})
        except RobotModelError as err:
            raise RobotModelError(f"{source}: {err}") from None


def wrap_to_pi(x: np.ndarray) -> np.ndarray:
    """Wrap angles [rad] to (-pi, pi] (any shape)."""
    w = np.pi - np.remainder(np.pi - np.asarray(x, dtype=float), TWO_PI)
    return np.where(w <= -np.pi, w + TWO_PI, w)


def _check_Ts(Ts: np.ndarray, name: str) -> tuple[np.ndarray, bool]:
    T = np.asarray(Ts, dtype=float)
    if T.shape == (4, 4):
        return T[None], True
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise ValueError(f"pipeline.ik: '{name}' must have shape (N, 4, 4) or (4, 4), got {T.shape}")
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
        raise ValueError(f"pipeline.ik: 'Q' must have shape (M, 6) or (6,), got {np.shape(Q)}")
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
        wrist_tol: Below this ``|sin q5|`` [-] the wrist is singular and ``q6 = q6_ref``.
        reach_tol: ``asin``/``acos`` arguments up to ``1 + reach_tol`` [-] are clipped to 1 (still valid);
            larger ones make the branch unreachable.
        q6_ref: Value [rad] of ``q6`` at a wrist singularity, scalar or (N,).

    Returns:
        ``q`` (N, 8, 6) [rad], each joint wrapped to (-pi, pi], 0 where invalid; ``valid`` (N, 8) bool.
        For a (4, 4) input: (8, 6) and (8,). Non-finite poses are invalid. Coinciding branches at
        singular poses are all reported valid.
    """
    T, single = _check_Ts(Ts_base_tool0, "Ts_base_tool0")
    N = T.shape[0]
    finite = np.isfinite(T.reshape(N, 16)).all(axis=1)
    if not finite.all():
        T = np.where(finite[:, None, None], T, np.eye(4))
    x6, y6, z6, p6 = T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3]
    d1, a2, a3, d4, d5, d6 = dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6

    # ---- shoulder: (N, 2), index 0 = left (p5.x1 <= 0), 1 = right
    p5 = p6 - d6 * z6  # (N, 3)
    phi = np.arctan2(p5[:, 1], p5[:, 0])
    r = np.hypot(p5[:, 0], p5[:, 1])
    s_arg = np.divide(d4, r, out=np.zeros_like(r), where=r > 0.0) if d4 != 0.0 else np.zeros_like(r)
    if d4 != 0.0:
        s_arg[r == 0.0] = np.inf
    ok_sh = np.abs(s_arg) <= 1.0 + reach_tol  # (N,)
    asn = np.arcsin(np.clip(s_arg, -1.0, 1.0))
    q1 = np.stack([phi + np.pi - asn, phi + asn], axis=1)  # (N, 2)
    c1, s1 = np.cos(q1), np.sin(q1)

    # ---- wrist: (N, 2, 2)
    # z1 = (s1, -c1, 0); dot products with tool axes, (N, 2)
    zx = s1 * x6[:, 0, None] - c1 * x6[:, 1, None]
    zy = s1 * y6[:, 0, None] - c1 * y6[:, 1, None]
    zz = s1 * z6[:, 0, None] - c1 * z6[:, 1, None]
    s5abs = np.hypot(zx, zy)
    sgn = np.array([1.0, -1.0])  # wrist up, down
    s5 = s5abs[:, :, None] * sgn  # (N, 2, 2)
    c5 = np.broadcast_to(zz[:, :, None], s5.shape)
    q5 = np.arctan2(s5, c5)
    sing = s5abs < wrist_tol  # (N, 2)
    q6 = np.arctan2(-zy[:, :, None] * sgn, zx[:, :, None] * sgn)
    if sing.any():
        ref = np.broadcast_to(np.asarray(q6_ref, dtype=float), (N,))
        q6 = np.where(sing[:, :, None], ref[:, None, None], q6)
    c6, s6 = np.cos(q6), np.sin(q6)

    # x5 = c6 x6 - s6 y6, y5 = s6 x6 + c6 y6 (N, 2, 2, 3)
    x6b, y6b, z6b = x6[:, None, None, :], y6[:, None, None, :], z6[:, None, None, :]
    c6e, s6e = c6[..., None], s6[..., None]
    x5 = c6e * x6b - s6e * y6b
    y5 = s6e * x6b + c6e * y6b
    x4 = c5[..., None] * x5 - s5[..., None] * z6b
    o4 = p5[:, None, None, :] + d5 * y5
    c1e, s1e = c1[:, :, None], s1[:, :, None]
    q234 = np.arctan2(x4[..., 2], c1e * x4[..., 0] + s1e * x4[..., 1])  # (N, 2, 2)
    u = c1e * o4[..., 0] + s1e * o4[..., 1]
    v = o4[..., 2] - d1

    # ---- elbow: (N, 2, 2, 2), index 0 = up (q3 >= 0)
    c3 = (u * u + v * v - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    ok_el = np.abs(c3) <= 1.0 + reach_tol  # (N, 2, 2)
    q3p = np.arccos(np.clip(c3, -1.0, 1.0))
    q3 = np.stack([q3p, -q3p], axis=-1)
    s3, c3c = np.sin(q3), np.cos(q3)
    q2 = np.arctan2(v, u)[..., None] - np.arctan2(a3 * s3, a2 + a3 * c3c)
    q4 = q234[..., None] - q2 - q3

    Qb = np.empty((N, 2, 2, 2, 6))
    Qb[..., 0] = q1[:, :, None, None]
    Qb[..., 1] = q2
    Qb[..., 2] = q3
    Qb[..., 3] = q4
    Qb[..., 4] = q5[..., None]
    Qb[..., 5] = q6[..., None]
    Qb = wrap_to_pi(Qb).reshape(N, 8, 6)
    valid = np.broadcast_to((ok_sh & finite)[:, None, None, None], (N, 2, 2, 2)) & ok_el[..., None]
    valid = valid.reshape(N, 8)
    Qb[~valid] = 0.0
    if single:
        return Qb[0], valid[0]
    return Qb, valid


def _check_limits(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != (6,) or hi.shape != (6,):
        raise RobotModelError(f"pipeline.ik: joint limits 'lower'/'upper' must have shape (6,), got {lo.shape}/{hi.shape}")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise RobotModelError("pipeline.ik: joint limits 'lower'/'upper' must be finite [rad]")
    if (lo > hi).any():
        raise RobotModelError(f"pipeline.ik: joint limits need lower <= upper, got lower {lo} upper {hi}")
    return lo, hi


def expand_shifts(Q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every ``2 pi`` shift combination of each solution that lies inside the joint limits.

    A shifted value is ``Q[p, j] + k * 2pi`` (``k`` integer, as many as the limits allow), kept when
    ``lower[j] <= value <= upper[j]`` (inclusive, no tolerance).

    Args:
        Q: Physical solutions (P, 6) [rad] (any values, usually wrapped to (-pi, pi]).
        lower: Lower joint limits (6,) [rad].
        upper: Upper joint limits (6,) [rad].

    Returns:
        ``Qx`` (M, 6) [rad] and ``parent`` (M,) int64, the row of ``Q`` each came from. Rows are
        parent-major; inside one parent the shifts are in lexicographic order of ``(k_1, ..., k_6)``
        (ascending values per joint, joint 6 fastest). A solution with a joint that no shift brings
        inside the limits contributes no row.
    """
    lo, hi = _check_limits(lower, upper)
    Qa = np.asarray(Q, dtype=float)
    if Qa.ndim != 2 or Qa.shape[1] != 6:
        raise ValueError(f"pipeline.ik: 'Q' must have shape (P, 6), got {Qa.shape}")
    P = Qa.shape[0]
    if P == 0 or not np.isfinite(Qa).all():
        if P and not np.isfinite(Qa).all():
            raise ValueError("pipeline.ik: 'Q' must be finite [rad]")
        return np.zeros((0, 6)), np.zeros(0, dtype=np.int64)
    kmin = int(np.floor(((lo - Qa.max(axis=0)) / TWO_PI).min()))
    kmax = int(np.ceil(((hi - Qa.min(axis=0)) / TWO_PI).max()))
    ks = np.arange(kmin, kmax + 1, dtype=float) * TWO_PI  # (K,)
    V = Qa[:, :, None] + ks  # (P, 6, K)
    ok = (V >= lo[:, None]) & (V <= hi[:, None])
    n = ok.sum(axis=2)  # (P, 6), valid shifts form a contiguous run of k
    first = np.argmax(ok, axis=2)  # (P, 6)
    count = np.prod(n, axis=1)  # (P,)
    parent = np.repeat(np.arange(P, dtype=np.int64), count)
    M = parent.shape[0]
    Qx = np.empty((M, 6))
    if M == 0:
        return Qx, parent

    # group solutions by their per-joint option counts (few distinct patterns), then broadcast
    base = int(n.max()) + 1
    code = n @ (base ** np.arange(6, dtype=np.int64))
    has = count > 0
    if (code[has] == code[has][0]).all():
        groups = [(n[has][0], np.nonzero(has)[0])]
    else:
        uniq, inv = np.unique(code[has], return_inverse=True)
        hidx = np.nonzero(has)[0]
        order = np.argsort(inv, kind="stable")
        splits = np.cumsum(np.bincount(inv, minlength=uniq.size))[:-1]
        groups = [(n[g[0]], g) for g in np.split(hidx[order], splits)]
    single_group = len(groups) == 1
    offsets = np.cumsum(count) - count
    for nj, idx in groups:
        nj = tuple(int(x) for x in nj)
        G = idx.shape[0]
        c = int(np.prod(nj))
        block = np.empty((G, *nj, 6))
        for j in range(6):
            cols = first[idx, j][:, None] + np.arange(nj[j])  # (G, n_j)
            vals = np.take_along_axis(V[idx, j, :], cols, axis=1)
            shape = [G] + [1] * 6
            shape[1 + j] = nj[j]
            block[..., j] = vals.reshape(shape)
        if single_group:
            Qx[:] = block.reshape(G * c, 6)
        else:
            dest = (offsets[idx][:, None] + np.arange(c)).ravel()
            Qx[dest] = block.reshape(G * c, 6)
    return Qx, parent


@dataclass(frozen=True)
class IkSolutions:
    """IK result for N poses: physical branch solutions and their 2 pi shifts inside the limits."""

    q: np.ndarray
    """Every configuration incl. 2 pi shifts inside the limits (M, 6) [rad]."""
    pose: np.ndarray
    """Index of the target pose of each configuration (M,) int, 0..N-1."""
    branch: np.ndarray
    """Branch id of each configuration (M,) int, 0..7 (see :data:`BRANCH_NAMES`)."""
    parent: np.ndarray
    """Row of ``q_phys`` each configuration is a shift of (M,) int."""
    q_phys: np.ndarray
    """Valid unshifted branch solutions, wrapped to (-pi, pi] (P, 6) [rad], pose-major then branch."""
    pose_phys: np.ndarray
    """Index of the target pose of each physical solution (P,) int."""
    branch_phys: np.ndarray
    """Branch id of each physical solution (P,) int, 0..7."""
    n_poses: int = -1
    """Number of target poses N (-1: unknown)."""

    def __post_init__(self) -> None:
        q, qp = self.q, self.q_phys
        M = q.shape[0] if q.ndim == 2 else -1
        P = qp.shape[0] if qp.ndim == 2 else -1
        if q.ndim != 2 or q.shape[1] != 6 or qp.ndim != 2 or qp.shape[1] != 6:
            raise ValueError(f"IkSolutions: 'q'/'q_phys' must be (M, 6)/(P, 6), got {q.shape}/{qp.shape}")
        for name, arr, ln in (
            ("pose", self.pose, M),
            ("branch", self.branch, M),
            ("parent", self.parent, M),
            ("pose_phys", self.pose_phys, P),
            ("branch_phys", self.branch_phys, P),
        ):
            if arr.shape != (ln,):
                raise ValueError(f"IkSolutions: '{name}' must have shape ({ln},), got {arr.shape}")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v.setflags(write=False)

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
    Qb, valid = ik_branches(dh, T, wrist_tol=wrist_tol, reach_tol=reach_tol, q6_ref=q6_ref)
    flat = np.flatnonzero(valid)
    q_phys = Qb.reshape(-1, 6)[flat]
    pose_phys = flat // 8
    branch_phys = flat % 8
    Qx, parent = expand_shifts(q_phys, lo, hi)
    return IkSolutions(
        q=Qx,
        pose=pose_phys[parent],
        branch=branch_phys[parent],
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
