"""Numeric inverse kinematics of any 6R chain: multi-start Levenberg-Marquardt plus path tracking, vectorised.

The arm is the joint-origin chain of :mod:`pipeline.robot.chain`,
``T_base_end(q) = O_1 Rz(q_1) O_2 Rz(q_2) ... O_6 Rz(q_6)``, so any serial 6R arm (any URDF whose six
joints are revolute, after rotating each joint frame so its axis is z) is covered. :class:`NumericIk`
returns, per target pose, all distinct solutions it finds (up to ``max_solutions`` slots).

Method:

1. **Multi-start.** Every pose gets ``n_seeds`` seeds drawn by ``np.random.default_rng(seed)``
   uniformly inside the joint limits (in (-pi, pi] for joints wider than 2 pi). All poses x seeds are
   one batch of damped least squares (Levenberg-Marquardt) on the 6D pose error ``e`` = (position
   error [m], ``angle * axis`` of ``R_target R^T`` [rad]) with the geometric Jacobian of
   :func:`pipeline.robot.chain.chain_fk_jacobian`: ``dq = (J^T J + lambda I)^-1 J^T e``, the step scaled
   down to at most :data:`MAX_STEP` per joint, ``lambda`` per row divided by 3 after a step that lowers
   ``|e|`` and multiplied by 4 (step rejected) otherwise; a row stops at rounding level, when
   ``lambda`` exceeds :data:`LAMBDA_MAX` (stuck in a local minimum) or after :data:`MAX_ITER` steps.
   :data:`NEWTON_STEPS` undamped Newton steps then bring converged rows to rounding level. A solution
   counts when position <= :data:`TOL` [m] and angle <= :data:`TOL` [rad] and every joint has a
   ``2 pi`` shift inside its limits.
2. **Tracking.** The batch is in path order (poses ``i`` and ``i + 1`` are neighbours along a seam).
   Each propagation pass seeds every pose with the solutions *newly found* (in the previous pass, or
   the multi-start for the first pass) at its neighbours ``i - 1`` and ``i + 1``, all poses at once as
   one batch; what converges and is new joins the pose's set and is the next pass's frontier. Passes
   repeat until nothing new is found or ``track_passes`` passes ran. A branch found at any pose is so
   followed along the path as far as it exists (one pose per pass), so continuity along a seam comes
   from tracking, not from the luck of the random seeds; the multi-start only has to hit every branch
   somewhere.
3. **Dedupe and slots.** Solutions equal modulo 2 pi to :data:`DEDUPE_TOL` [rad] on every joint are one
   (the first found is kept). A general 6R has up to 16 solutions and the planner has
   ``max_solutions`` (8) slots: at the first pose the kept ones are the lexicographically smallest
   (``q_1``, then ``q_2``, ...); at pose ``i`` a solution continuing the one in slot ``k`` at ``i - 1``
   (nearest in wrapped joint space, within :data:`CONTINUE_RADIUS`, greedy smallest distance first)
   takes slot ``k``, the others fill the free slots in lexicographic order, and whatever does not fit
   is dropped (the lexicographically largest non-continuing ones).

Costs (``benchmarks/bench_numeric_ik.py``, UR5, 200-pose seam path, 32 seeds, one core): about
1.2 ms per pose (multi-start ~1.0 ms, ~30 us per pose x seed; tracking ~0.2 ms), against ~1.2 us per
pose for the closed form :func:`pipeline.robot.ik.ik_branches`, i.e. ~1000x. Per converged solve the
vectorised batch (~30 us) is far cheaper than a per-pose solver called from Python (placo's
``KinematicsSolver``: ~0.8-1.6 ms per converged single-seed solve on the same arm). Memory is bounded
by solving at most :data:`CHUNK_ROWS` rows at once.

When to use which: for UR arms (:func:`pipeline.robot.ik.ik_branches`) and OPW arms
(:func:`pipeline.robot.opw.opw_ik`) the closed forms are exact, return every solution for certain and
cost microseconds; prefer them. Use the numeric solver for any other 6R geometry (a URDF without a
closed form, or a calibrated chain far from nominal); its completeness is probabilistic (a branch whose
basin no seed hits anywhere along the path is missed; more seeds lower that chance: on random UR5
poses 32 seeds find ~98 % of the solutions, tracking along a seam path ~100 %) and it costs about
1000x more.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.robot.chain import chain_fk, chain_fk_jacobian, pose_error
from pipeline.robot.ik import TWO_PI, wrap_to_pi

#: Convergence: position [m] and rotation angle [rad] of a solution's FK from the target at most this.
TOL = 1e-9
#: Levenberg-Marquardt steps at most per row (multi-start pass).
MAX_ITER = 60
#: Levenberg-Marquardt steps at most per row in a tracking pass (seeds are close to a solution).
TRACK_MAX_ITER = 30
#: Undamped Newton steps applied at the end to rows within :data:`NEWTON_START` of their target.
NEWTON_STEPS = 2
#: Rows whose residual (max of ``|e|``) is below this [m, rad] get the final Newton steps.
NEWTON_START = 1e-6
#: Levenberg-Marquardt rows stop once every residual component is below this [m, rad] (Newton finishes).
LM_DONE = 1e-8
#: From this iteration on, rows still further than :data:`ABANDON_RESIDUAL` are given up (local minima).
ABANDON_ITER = 25
#: Residual [m, rad] (largest component) above which a row is given up from :data:`ABANDON_ITER` on.
ABANDON_RESIDUAL = 1e-2
#: Largest joint step [rad] per iteration (the whole step is scaled down to it).
MAX_STEP = 1.0
#: Initial damping ``lambda`` [-] (m and rad mixed; arms of ~1 m scale).
LAMBDA_INIT = 1e-1
#: Smallest damping [-] (Gauss-Newton with a regularised normal matrix).
LAMBDA_MIN = 1e-12
#: A row whose damping exceeds this [-] is stuck (local minimum) and stops.
LAMBDA_MAX = 1e6
#: Two solutions are the same when every joint agrees modulo 2 pi to this [rad].
DEDUPE_TOL = 1e-6
#: Distinct solutions kept per pose internally (a general 6R has at most 16).
CAPACITY = 16
#: Rows (pose x seed) per Levenberg-Marquardt batch: bounds the memory (~2 kB per row) for long paths.
CHUNK_ROWS = 16384
#: A solution continues the previous pose's slot ``k`` if within this wrapped joint distance [rad].
CONTINUE_RADIUS = 0.5


@dataclass(frozen=True, eq=False)
class NumericIk:
    """Numeric IK of a 6R chain (joint origins, z axes), all distinct solutions per pose.

    Attributes:
        T_origins: joint origins (6, 4, 4) [m], as :mod:`pipeline.robot.chain`.
        lower: joint lower limits (6,) [rad]; seeds are drawn inside the limits (joints wider than 2 pi:
            seeds in (-pi, pi]); a solution is kept when every joint has a 2 pi shift inside them.
        upper: joint upper limits (6,) [rad].
        n_seeds: multi-start seeds per pose.
        seed: RNG seed; identical input and seed give identical output bits.
        max_solutions: output slots per pose.
        track_passes: tracking passes at most (0: multi-start only).
    """

    T_origins: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    n_seeds: int = 32
    seed: int = 0
    max_solutions: int = 8
    track_passes: int = 64

    def __post_init__(self) -> None:
        Org = np.array(self.T_origins, dtype=float)
        lo = np.array(self.lower, dtype=float).reshape(-1)
        hi = np.array(self.upper, dtype=float).reshape(-1)
        if Org.shape != (6, 4, 4) or not np.isfinite(Org).all():
            raise ValueError(f"pipeline.robot.numeric: T_origins must be finite (6, 4, 4), got {Org.shape}")
        if lo.shape != (6,) or hi.shape != (6,) or not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise ValueError("pipeline.robot.numeric: lower and upper must be finite (6,) [rad]")
        if (lo > hi).any():
            raise ValueError("pipeline.robot.numeric: lower must be <= upper on every joint")
        if int(self.n_seeds) < 1 or int(self.max_solutions) < 1 or int(self.track_passes) < 0:
            raise ValueError("pipeline.robot.numeric: n_seeds, max_solutions >= 1 and track_passes >= 0")
        for name, v in (("T_origins", Org), ("lower", lo), ("upper", hi)):
            v.setflags(write=False)
            object.__setattr__(self, name, v)
        for name in ("n_seeds", "seed", "max_solutions", "track_passes"):
            object.__setattr__(self, name, int(getattr(self, name)))

    def solve(self, Ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All distinct IK solutions found per pose.

        Args:
            Ts: chain-end targets in the chain's base frame (N, 4, 4) [m], in path order (neighbours
                seed each other, see the module docstring), or one pose (4, 4).

        Returns:
            ``q`` (N, max_solutions, 6) [rad] wrapped to (-pi, pi], 0 where invalid, and ``valid``
            (N, max_solutions) bool; for a (4, 4) input (max_solutions, 6) and (max_solutions,).
            Non-finite or unreachable poses give all-invalid rows (no exception).
        """
        T = np.asarray(Ts, dtype=float)
        single = T.shape == (4, 4)
        if single:
            T = T[None]
        if T.ndim != 3 or T.shape[1:] != (4, 4):
            raise ValueError(f"pipeline.robot.numeric: Ts must have shape (N, 4, 4) or (4, 4), got {T.shape}")
        with np.errstate(all="ignore"):  # absurd (huge) targets overflow harmlessly: never converged
            S, Sv = self.solution_sets(T)
        q, valid = _assign_slots(S, Sv, self.max_solutions)
        if single:
            return q[0], valid[0]
        return q, valid

    def solution_sets(self, Ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All distinct solutions found per pose (up to CAPACITY), before the slot assignment.

        Args:
            Ts: targets (N, 4, 4) [m] in path order.

        Returns:
            ``S`` (N, CAPACITY, 6) [rad] wrapped, lexicographically sorted per pose (invalid last, 0),
            and ``valid`` (N, CAPACITY) bool.
        """
        T = np.asarray(Ts, dtype=float)
        N = T.shape[0]
        finite = np.isfinite(T).all(axis=(1, 2))
        T = np.where(finite[:, None, None], T, np.eye(4))
        S = np.zeros((N, CAPACITY, 6))
        Sv = np.zeros((N, CAPACITY), dtype=bool)
        if N == 0:
            return S, Sv
        rng = np.random.default_rng(self.seed)
        wide = (self.upper - self.lower) >= TWO_PI
        lo = np.where(wide, -np.pi, self.lower)
        hi = np.where(wide, np.pi, self.upper)
        Q0 = lo + (hi - lo) * rng.random((N, self.n_seeds, 6))
        use = np.broadcast_to(finite[:, None], (N, self.n_seeds))
        C, Cv = self._solve_seeds(T, Q0, use, MAX_ITER)
        S, Sv, new = _merge(S, Sv, C, Cv)
        for _ in range(self.track_passes):
            if not new.any():
                break
            Q0 = np.zeros((N, 2 * CAPACITY, 6))
            use = np.zeros((N, 2 * CAPACITY), dtype=bool)
            Q0[1:, :CAPACITY] = S[:-1]
            use[1:, :CAPACITY] = new[:-1]
            Q0[:-1, CAPACITY:] = S[1:]
            use[:-1, CAPACITY:] = new[1:]
            use &= finite[:, None]
            C, Cv = self._solve_seeds(T, Q0, use, TRACK_MAX_ITER)
            S, Sv, new = _merge(S, Sv, C, Cv)
        return _sort_sets(S, Sv)

    def _solve_seeds(
        self, T: np.ndarray, Q0: np.ndarray, use: np.ndarray, max_iter: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve the seeds ``Q0`` (N, K, 6) where ``use`` (N, K) -> wrapped q (N, K, 6), converged (N, K)."""
        N, K = use.shape
        rows = np.flatnonzero(use.reshape(-1))
        Q = np.zeros((N * K, 6))
        ok = np.zeros(N * K, dtype=bool)
        for start in range(0, rows.size, CHUNK_ROWS):
            r = rows[start : start + CHUNK_ROWS]
            Qr, okr = _lm(self.T_origins, Q0.reshape(-1, 6)[r], T[r // K], max_iter)
            Q[r] = Qr
            ok[r] = okr & _inside_limits(Qr, self.lower, self.upper)
        return Q.reshape(N, K, 6), ok.reshape(N, K)


def _residual(T: np.ndarray, Tt: np.ndarray) -> np.ndarray:
    """Pose error (M, 6): position [m], ``angle * axis`` of ``R_target R^T`` [rad], in the base frame."""
    A = Tt[:, :3, :3] @ np.swapaxes(T[:, :3, :3], 1, 2)
    e = np.empty((T.shape[0], 6))
    e[:, :3] = Tt[:, :3, 3] - T[:, :3, 3]
    w = 0.5 * np.stack([A[:, 2, 1] - A[:, 1, 2], A[:, 0, 2] - A[:, 2, 0], A[:, 1, 0] - A[:, 0, 1]], -1)
    s = np.linalg.norm(w, axis=1)
    ang = np.arctan2(s, 0.5 * (A[:, 0, 0] + A[:, 1, 1] + A[:, 2, 2] - 1.0))
    e[:, 3:] = w * np.where(s > 1e-300, ang / np.maximum(s, 1e-300), 1.0)[:, None]
    return e


def _dls(J: np.ndarray, e: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Damped least-squares steps (M, 6): ``(J^T J + lam I)^-1 J^T e``, finite."""
    Jt = np.swapaxes(J, 1, 2)
    A = Jt @ J
    A[:, np.arange(6), np.arange(6)] += lam[:, None]
    dq = np.linalg.solve(A, (Jt @ e[:, :, None]))[:, :, 0]
    return np.nan_to_num(dq, nan=0.0, posinf=0.0, neginf=0.0)


def _lm(Org: np.ndarray, Q0: np.ndarray, Tt: np.ndarray, max_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """Levenberg-Marquardt from seeds (M, 6) to targets (M, 4, 4) -> wrapped q (M, 6), converged (M,)."""
    Q = Q0.copy()
    M = Q.shape[0]
    T, J = chain_fk_jacobian(Org, Q)
    e = _residual(T, Tt)
    f = (e * e).sum(axis=1)
    lam = np.full(M, LAMBDA_INIT)
    idx = np.flatnonzero(np.abs(e).max(axis=1) > LM_DONE)
    for it in range(max_iter):
        if idx.size == 0:
            break
        dq = _dls(J[idx], e[idx], lam[idx])
        big = np.abs(dq).max(axis=1)
        dq *= np.minimum(1.0, MAX_STEP / np.maximum(big, 1e-300))[:, None]
        Qc = Q[idx] + dq
        Tc, Jc = chain_fk_jacobian(Org, Qc)
        ec = _residual(Tc, Tt[idx])
        fc = (ec * ec).sum(axis=1)
        acc = fc < f[idx]
        ia = idx[acc]
        Q[ia], J[ia], e[ia], f[ia] = Qc[acc], Jc[acc], ec[acc], fc[acc]
        lam[idx] = np.where(acc, np.maximum(lam[idx] / 3.0, LAMBDA_MIN), lam[idx] * 4.0)
        r = np.abs(e[idx]).max(axis=1)
        keep = (r > LM_DONE) & (lam[idx] <= LAMBDA_MAX)
        if it >= ABANDON_ITER:
            keep &= r <= ABANDON_RESIDUAL
        idx = idx[keep]
    # undamped Newton steps to rounding level on the rows near a solution
    idx = np.flatnonzero(np.abs(e).max(axis=1) < NEWTON_START)
    for _ in range(NEWTON_STEPS):
        if idx.size == 0:
            break
        Q[idx] += _dls(J[idx], e[idx], np.full(idx.size, 1e-15))
        T, Jn = chain_fk_jacobian(Org, Q[idx])
        J[idx], e[idx] = Jn, _residual(T, Tt[idx])
    Q = wrap_to_pi(Q)
    ok = np.isfinite(Q).all(axis=1)
    Q = np.where(ok[:, None], Q, 0.0)
    if M:
        dp, ang = pose_error(chain_fk(Org, Q), Tt)
        ok &= (dp <= TOL) & (ang <= TOL)
    return Q, ok


def _inside_limits(Q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(M,) bool: every joint of Q (M, 6) [rad] has a 2 pi shift inside [lower, upper]."""
    k = np.ceil((lower - Q) / TWO_PI)
    return (Q + TWO_PI * k <= upper).all(axis=1)


def _wdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest wrapped joint difference [rad] (broadcast over leading axes, joints last)."""
    return np.abs(wrap_to_pi(a - b)).max(axis=-1)


def _merge(
    S: np.ndarray, Sv: np.ndarray, C: np.ndarray, Cv: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Add candidates C (N, K, 6), Cv (N, K) to the sets S (N, CAPACITY, 6), Sv; returns S, Sv, new.

    A candidate joins if valid, not within :data:`DEDUPE_TOL` (every joint, modulo 2 pi) of a member,
    and there is room; ``new`` (N, CAPACITY) marks the members added here.
    """
    S, Sv = S.copy(), Sv.copy()
    new = np.zeros_like(Sv)
    n = Sv.sum(axis=1)
    rows = np.arange(S.shape[0])
    for k in range(C.shape[1]):
        c = C[:, k]
        dup = ((_wdist(S, c[:, None, :]) < DEDUPE_TOL) & Sv).any(axis=1)
        add = np.flatnonzero(Cv[:, k] & ~dup & (n < CAPACITY))
        if add.size:
            S[rows[add], n[add]] = c[add]
            Sv[rows[add], n[add]] = True
            new[rows[add], n[add]] = True
            n[add] += 1
    return S, Sv, new


def _sort_sets(S: np.ndarray, Sv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort each pose's members lexicographically (q_1 first), invalid members last and zeroed."""
    N, K = Sv.shape
    Sz = np.where(Sv[..., None], S, 0.0).reshape(N * K, 6)
    keys = [Sz[:, j] for j in range(5, -1, -1)] + [~Sv.reshape(-1), np.repeat(np.arange(N), K)]
    order = np.lexsort(keys)
    return Sz[order].reshape(N, K, 6), Sv.reshape(-1)[order].reshape(N, K)


def _assign_slots(S: np.ndarray, Sv: np.ndarray, n_slots: int) -> tuple[np.ndarray, np.ndarray]:
    """Slots (N, n_slots, 6), (N, n_slots) from sorted sets: continuations keep their slot (see module)."""
    N = S.shape[0]
    q = np.zeros((N, n_slots, 6))
    valid = np.zeros((N, n_slots), dtype=bool)
    for i in range(N):
        cand = np.flatnonzero(Sv[i])
        taken = np.zeros(n_slots, dtype=bool)
        used = np.zeros(cand.size, dtype=bool)
        if i and valid[i - 1].any() and cand.size:
            D = _wdist(q[i - 1][:, None, :], S[i][cand][None, :, :])  # (n_slots, n_cand)
            D[~valid[i - 1]] = np.inf
            while True:
                k, c = np.unravel_index(np.argmin(D), D.shape)
                if not D[k, c] <= CONTINUE_RADIUS:
                    break
                q[i, k], taken[k], used[c] = S[i, cand[c]], True, True
                D[k, :] = np.inf
                D[:, c] = np.inf
        free = np.flatnonzero(~taken)
        rest = cand[~used][: free.size]
        q[i, free[: rest.size]] = S[i, rest]
        valid[i] = taken
        valid[i, free[: rest.size]] = True
    return q, valid


__all__ = ["CAPACITY", "DEDUPE_TOL", "MAX_ITER", "TOL", "NumericIk"]
