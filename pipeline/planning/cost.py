"""The second cost: among the sequences with the fewest reconfigurations, the least estimated cycle time.

:func:`best_by_cost` picks, among the per-waypoint candidate sequences with the fewest reconfigurations,
the one with the smallest estimated cycle time (:class:`CycleTimeModel`), by Viterbi restricted to the
runs that lie on a minimal list (:mod:`pipeline.planning.tntp`). :func:`evaluate_path` scores any
candidate sequence with the same model; :func:`cycle_time_estimate` adds the moves from and to home and
between seams (the whole plan, home to home).

The estimate mirrors what the timing stage (``pipeline.motion.timing``) will do with the plan:

* every straight joint move (lift-off, transfer, landing, approach, return) is a jerk-limited
  rest-to-rest profile on its parameter u in [0, 1] with the limits ``min_j vmax_j/|dq_j|`` etc. — the
  closed form :func:`rest_to_rest_time` — rounded up to whole controller periods; as in the timing
  stage its limits are the joint velocity, acceleration and jerk limits times ``air_speed_scale``
  (``process.air_speed_scale``), while tracks use the full limits;
* a lift-off (landing) is a straight joint move by the Jacobian estimate of the clearance along
  -z_tcp (:func:`lift_displacement`);
* a track cruises at travel speed (slowed per step where a joint would exceed its speed) and starts
  and stops with the timing stage's ramps: one jerk-limited speed change each, with the lowest path
  bounds ``min(path_acc, amax_j / (2 |q'_j|))`` and ``min(path_jerk, jmax_j / (3 |q'_j|))`` over the
  steps it touches (:meth:`CycleTimeModel.ramp_overhead`); plus half a controller period of rounding
  per track;
* the seam step across a state switch is welded too (the torch lands where it lifted off), at its
  nominal travel time (``switch_tracked``).

What it leaves out: OMPL detours around obstacles (the transfer is estimated as the straight move),
lifts shortened when the full clearance fails, and decelerations inside a track where a joint's
acceleration or jerk (not only its speed) limits the path speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pipeline.errors import PlanningError
from pipeline.geometry.arrays import readonly
from pipeline.planning.runs import build_runs, concat_ranges
from pipeline.planning.tntp import solve_runs

WHERE = "pipeline.planning.cost"

# ----------------------------------------------------------------------------------------------------------
# Jerk-limited profiles (closed form)
# ----------------------------------------------------------------------------------------------------------


def rest_to_rest_time(distance, vmax, amax, jmax) -> np.ndarray:
    """Duration [s] of the time-optimal jerk-limited 1-D move over ``distance`` from rest to rest.

    Zero velocity and acceleration at both ends; |v| <= vmax, |a| <= amax, |j| <= jmax (what ruckig
    computes for one DoF). With ``t_v`` the time to reach vmax from rest (``vmax/amax + amax/jmax`` if
    ``vmax jmax >= amax^2``, else ``2 sqrt(vmax/jmax)``):

    * ``D >= vmax t_v`` (cruise reached): ``T = D/vmax + t_v``;
    * else ``D >= 2 amax^3/jmax^2`` (amax reached): peak speed ``v_p`` solves
      ``v_p^2/amax + v_p amax/jmax = D`` and ``T = 2 (v_p/amax + amax/jmax)``;
    * else (jerk phases only): ``T = 4 (D / (2 jmax))^(1/3)``.

    Args:
        distance: (K,) distances >= 0 (any unit; limits in the same unit per s, s^2, s^3).
        vmax: (K,) or scalar speed limits > 0, finite.
        amax: (K,) or scalar acceleration limits > 0, finite.
        jmax: (K,) or scalar jerk limits > 0, finite.

    Returns:
        (K,) durations [s] (0 where distance is 0).
    """
    D = np.asarray(distance, dtype=float)
    V, A, J = (np.broadcast_to(np.asarray(x, dtype=float), D.shape) for x in (vmax, amax, jmax))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_v = np.where(V * J >= A * A, V / A + A / J, 2.0 * np.sqrt(V / J))
        r = A / J
        v_p = 2.0 * D / (r + np.sqrt(r * r + 4.0 * D / A))  # root of v^2/A + v A/J - D = 0, stable form
        T = np.where(
            D >= V * t_v,
            D / V + t_v,
            np.where(D >= 2.0 * A * r * r, 2.0 * (v_p / A + r), 4.0 * np.cbrt(D / (2.0 * J))),
        )
    return np.where(D > 0.0, T, 0.0)


def _change_time(dv: np.ndarray, a: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Fastest jerk-limited speed change by dv >= 0 with zero acceleration at both ends [s]."""
    with np.errstate(invalid="ignore"):
        return np.where(dv >= a * a / j, dv / a + a / j, 2.0 * np.sqrt(dv / j))


LIFT_FALLBACK = (1.0, 0.5, 0.25, 0.0)
"""Fractions of the clearance the bridge planner tries in turn when a lift fails (as
``pipeline.app.planner``'s retries: full, 1/2, 1/4, none)."""

_LIFT_NONLINEAR = 0.15  # relative change of the midpoint estimate beyond which a lift is integrated finely


def lift_displacement(
    robot,
    tool,
    Q,
    clearance: float,
    *,
    lower=None,
    upper=None,
    max_step: float = 0.1,
    step: float = 1e-3,
    substep: float = 2.5e-3,
    zero_ok: bool = True,
    twins: bool = False,
) -> np.ndarray:
    """Joint displacement (K, D) [rad] of a lift-off by ``clearance`` [m] along -z_tcp from Q (K, D).

    The TCP translates along its own -z axis with the orientation held (``pipeline.motion.lift``):
    the twist is constant in the world, so the displacement is the integral of J(q)^-1 [v; 0]. It is
    estimated by the midpoint rule (J at q + dq_0 / 2, dq_0 from J at q), second-order accurate in the
    clearance. Where that estimate is strongly nonlinear (the midpoint changes it by more than
    ``_LIFT_NONLINEAR``: near a singularity or the edge of the workspace) or ends outside the joint
    limits, the lift is integrated in midpoint steps of about
    ``substep`` with the checks of the real lift — a joint rate that would make a step of ``step``
    reach ``max_step`` (the branch is left), a sign change of det J (the pose leaves the reachable
    space: no IK solution) or leaving the joint
    limits — and the lift the bridge planner would fall back to is returned: the first of
    :data:`LIFT_FALLBACK` x clearance that passes (zero if none). A landing onto q moves by the same
    amount in reverse. Collisions are not checked.

    Args:
        robot: :class:`~pipeline.robot.model.Robot` (``jacobian_batch``, ``fk_tcp_batch``).
        tool: :class:`~pipeline.robot.description.Tool`.
        Q: (K, D) configurations [rad].
        clearance: lift distance [m] >= 0.
        lower: optional (D,) lower joint limits [rad].
        upper: optional (D,) upper joint limits [rad].
        max_step: largest joint step between lift samples [rad] (``pipeline.motion.paths.DEFAULT_MAX_STEP``).
        step: spacing of the lift samples [m] (1 mm in ``pipeline.motion.lift``).
        substep: integration step of a nonlinear lift [m].
        zero_ok: the planner's last retry, no lift at all, can bridge (a tool without a ``tip``);
            False (a torch, whose tip must be lifted free before any transfer): a row where no
            nonzero level passes is NaN, a lift the bridge planner cannot make
            (:meth:`CycleTimeModel.lifts` times it as infinite, so the second cost switches elsewhere).
        twins: rows that are 2π twins of one another (equal modulo 2π per joint) share the Jacobian
            estimate (FK and J are 2π-periodic), computed once on their wrapped configuration;
            nonlinear lifts are integrated per row as without ``twins``, while a near-linear lift
            that leaves the limits takes the first :data:`LIFT_FALLBACK` level whose straight
            estimate stays inside (not integrated: an estimate for the second cost). Used where many
            twins are lifted at once (torch-angle windows).
    """
    Q = np.asarray(Q, dtype=float).reshape(-1, 6)
    if clearance == 0.0 or Q.shape[0] == 0:
        return np.zeros_like(Q)
    lo = np.full(6, -np.inf) if lower is None else np.asarray(lower, dtype=float)
    hi = np.full(6, np.inf) if upper is None else np.asarray(upper, dtype=float)
    if twins:
        theta = Q - (2 * np.pi) * np.rint(Q * (0.5 / np.pi))
        _u, first, inv = np.unique(np.rint(theta * 1e9), axis=0, return_index=True, return_inverse=True)
        inv = inv.ravel()
        if first.size < Q.shape[0]:
            _unit, d0u, _det, dq_u = _lift_estimate(robot, tool, theta[first], clearance, with_det=False)
            dq = dq_u[inv]
            rough = _nonlinear(dq_u, d0u, clearance)[inv]
            if rough.any():  # as the rows alone (their own integration and limits)
                dq[rough] = lift_displacement(
                    robot,
                    tool,
                    Q[rough],
                    clearance,
                    lower=lower,
                    upper=upper,
                    max_step=max_step,
                    step=step,
                    substep=substep,
                    zero_ok=zero_ok,
                )
            # a near-linear lift that leaves the limits: the first fallback level whose straight
            # estimate stays inside (2π twins near the ±2π limits are many; not integrated one by one)
            out = np.flatnonzero(~rough & np.any((Q + dq < lo) | (Q + dq > hi), axis=1))
            if out.size:
                res = np.zeros((out.size, 6)) if zero_ok else np.full((out.size, 6), np.nan)
                done = np.zeros(out.size, dtype=bool)
                for fr in (f for f in LIFT_FALLBACK if f > 0.0):
                    end = Q[out] + fr * dq[out]
                    take = ~done & np.all((end >= lo) & (end <= hi), axis=1)
                    res[take] = fr * dq[out][take]
                    done |= take
                dq[out] = res
            return dq
    unit, d0, det0, dq = _lift_estimate(robot, tool, Q, clearance)

    def rate(Qs: np.ndarray, rows, with_det: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        return _lift_rate(robot, tool, Qs, unit[rows], with_det)

    rough = _nonlinear(dq, d0, clearance)
    rough |= np.any((Q + dq < lo) | (Q + dq > hi), axis=1)  # leaves the limits: find where
    rough = np.flatnonzero(rough)
    if rough.size == 0:
        return dq
    n = 4 * max(1, math.ceil(clearance / (4.0 * substep)))  # the fallback levels fall on steps
    h = clearance / n
    levels = {round(f * n): f for f in LIFT_FALLBACK if f > 0.0}
    q = Q[rough].copy()
    ok = np.ones(rough.size, dtype=bool)  # no failure yet
    at = {f: np.zeros_like(q) for f in levels.values()}
    sign0 = np.sign(det0[rough])
    top = max_step / step  # joint rate [rad/m] at which a lift sample step reaches max_step
    for k in range(1, n + 1):
        r0, _ = rate(q, rough, False)
        r1, det = rate(q + 0.5 * h * r0, rough)
        q = q + h * r1
        ok &= (np.abs(r0).max(axis=1) < top) & (np.abs(r1).max(axis=1) < top) & (np.sign(det) == sign0)
        ok &= np.all((q >= lo) & (q <= hi), axis=1)
        if k in levels:
            at[levels[k]] = np.where(ok[:, None], q - Q[rough], np.nan)
    out = np.zeros((rough.size, 6)) if zero_ok else np.full((rough.size, 6), np.nan)  # no level passes
    done = np.zeros(rough.size, dtype=bool)
    for f in sorted(at, reverse=True):  # the first level that passes, as the planner's retries
        take = ~done & ~np.isnan(at[f][:, 0])
        out[take] = at[f][take]
        done |= take
    dq[rough] = out
    return dq


def _lift_rate(robot, tool, Qs: np.ndarray, unit: np.ndarray, with_det: bool = True):
    """Joint rate [rad/m] (K, D) of a lift at Qs (K, D) along ``unit`` (K, 6, 1), and det J (or None)."""
    Js = robot.jacobian_batch(Qs, tool)
    try:
        d = np.linalg.solve(Js, unit)[:, :, 0]
    except np.linalg.LinAlgError:  # an exactly singular row: least squares for all
        d = (np.linalg.pinv(Js) @ unit)[:, :, 0]
    return d, (np.linalg.det(Js) if with_det else None)


def _lift_estimate(robot, tool, Q: np.ndarray, clearance: float, with_det: bool = True):
    """The midpoint-rule lift from Q (K, D): (unit (K, 6, 1), d0 (K, D), det J (K,) or None, dq (K, D)).

    ``unit``: the TCP velocity per metre of lift (-z_tcp, no rotation); ``d0``: the joint rate at Q
    [rad/m]; ``dq``: ``clearance`` times the rate at the midpoint Q + d0·clearance/2 [rad].
    """
    unit = np.zeros((Q.shape[0], 6, 1))
    unit[:, :3, 0] = -robot.fk_tcp_batch(Q, tool)[:, :3, 2]  # TCP velocity per metre of lift
    d0, det0 = _lift_rate(robot, tool, Q, unit, with_det)
    dq = clearance * _lift_rate(robot, tool, Q + 0.5 * clearance * d0, unit, False)[0]
    return unit, d0, det0, dq


def _nonlinear(dq: np.ndarray, d0: np.ndarray, clearance: float) -> np.ndarray:
    """(K,) the midpoint changes the first-order lift by more than :data:`_LIFT_NONLINEAR`."""
    change = np.abs(dq - clearance * d0).max(axis=1)
    return change > _LIFT_NONLINEAR * np.abs(clearance * d0).max(axis=1)


# ----------------------------------------------------------------------------------------------------------
# Candidate level: cost model, evaluation, best by cost
# ----------------------------------------------------------------------------------------------------------


class LiftRows(NamedTuple):
    """Lift-offs of K configurations: joint displacement ``dq`` (K, D) [rad], duration ``time`` (K,) [s]."""

    dq: np.ndarray
    time: np.ndarray


_RAMP_STEPS = 64  # most seam steps a start/stop ramp looks at for its path bounds


@dataclass(frozen=True, eq=False)
class CycleTimeModel:
    """Estimated cycle time of a candidate sequence (the second cost).

    * Tracking step i -> i+1 inside one state: ``max(track_dt[i], max_j |dq_j| / vmax_j)`` if
      ``joint_limited_tracking`` (the travel speed, slowed where a joint would exceed its speed),
      else ``track_dt[i]``. With ``travel_speed`` set, every track (maximal same-state stretch) also
      pays its start and stop ramps (:meth:`ramp_overhead`) and half a controller period of rounding.
    * Reconfiguration (state switch at step i -> i+1, or across an unreachable gap from the last
      waypoint before it to the first after it): lift-off from q0, straight joint move between the
      lifted configurations, landing on q1 (:meth:`bridge_time`), plus ``bridge_overhead``. The
      tracking time of a switch step is not added (the bridge replaces it) unless ``switch_tracked``
      (then its nominal ``track_dt[i]``: the plan welds the step, landing where it lifted off); steps
      into, inside and out of an unreachable gap cost nothing.
    * Every straight joint move takes :meth:`move_time`: the jerk-limited rest-to-rest duration if
      ``amax`` and ``jmax`` are given, else ``max_j |dq_j| / vmax_j``; rounded up to whole periods if
      ``period`` > 0. Its limits are ``vmax``, ``amax`` and ``jmax`` times ``air_speed_scale`` (motions
      off the seam); tracking steps and ramps use the full limits.

    The defaults (no amax/jmax, lift, travel_speed or period) give the plain velocity model:
    bridge = ``max_j |dq_j| / vmax_j + bridge_overhead``. Subclasses may override :meth:`track_time`
    and :meth:`bridge_time` (both elementwise over rows).

    Attributes:
        track_dt: (N-1,) nominal time of each seam step at travel speed [s], >= 0.
        vmax: (D,) joint speed limits [rad/s], > 0 (D = 6 for a UR arm).
        bridge_overhead: time added to every reconfiguration [s], >= 0.
        joint_limited_tracking: see above.
        amax: (D,) joint acceleration limits [rad/s^2] or None (unlimited); given together with jmax.
        jmax: (D,) joint jerk limits [rad/s^3] or None.
        lift: ``lift(Q (K, D)) -> (K, D)`` joint displacement of a lift-off from each row [rad] (e.g.
            :func:`lift_displacement`), or None (no lift-off/landing moves).
        travel_speed: path speed of ``track_dt`` [m/s] (step length = track_dt * travel_speed), or
            None (no ramps).
        path_acc: path acceleration limit [m/s^2] of the ramps.
        path_jerk: path jerk limit [m/s^3] of the ramps.
        period: controller period [s] (moves are rounded up to whole periods), 0 = no rounding.
        switch_tracked: a state switch between consecutive waypoints also costs the step's
            ``track_dt`` (counted in ``track_time``).
        air_speed_scale: fraction (0, 1] of vmax, amax and jmax that straight joint moves (bridges,
            lifts, the moves from and to home) use, as ``pipeline.motion.timing.build_trajectory``.
    """

    track_dt: np.ndarray
    vmax: np.ndarray
    bridge_overhead: float = 0.0
    joint_limited_tracking: bool = True
    amax: np.ndarray | None = None
    jmax: np.ndarray | None = None
    lift: Callable[[np.ndarray], np.ndarray] | None = None
    travel_speed: float | None = None
    path_acc: float = math.inf
    path_jerk: float = math.inf
    period: float = 0.0
    switch_tracked: bool = False
    air_speed_scale: float = 1.0

    def __post_init__(self) -> None:
        w = f"{WHERE}.CycleTimeModel"
        dt = np.array(self.track_dt, dtype=float)  # copies: the caller keeps a writable array
        v = np.array(self.vmax, dtype=float)
        if dt.ndim != 1 or not np.all(np.isfinite(dt)) or np.any(dt < 0):
            raise PlanningError(
                f"{w}.track_dt must be a 1-D array of finite times >= 0 [s], got shape {dt.shape}"
            )
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise PlanningError(f"{w}.vmax must be a 1-D array of finite speeds > 0 [rad/s]")
        if not np.isfinite(self.bridge_overhead) or self.bridge_overhead < 0:
            raise PlanningError(
                f"{w}.bridge_overhead must be finite and >= 0 [s], got {self.bridge_overhead}"
            )
        if (self.amax is None) != (self.jmax is None):
            raise PlanningError(f"{w}: amax and jmax must be given together")
        for name in ("amax", "jmax"):
            lim = getattr(self, name)
            if lim is not None:
                a = np.array(lim, dtype=float)
                if a.shape != v.shape or not np.all(np.isfinite(a)) or np.any(a <= 0):
                    raise PlanningError(f"{w}.{name} must be {v.size} finite values > 0")
                object.__setattr__(self, name, readonly(a))
        if self.lift is not None and not callable(self.lift):
            raise PlanningError(f"{w}.lift must be callable (Q (K, D) -> (K, D)) or None")
        if self.travel_speed is not None:
            ok = math.isfinite(self.travel_speed) and self.travel_speed > 0
            ok = ok and all(math.isfinite(x) and x > 0 for x in (self.path_acc, self.path_jerk))
            if not ok:
                raise PlanningError(
                    f"{w}: travel_speed, path_acc and path_jerk must be finite and > 0 for the ramps"
                )
        if not 0.0 < float(self.air_speed_scale) <= 1.0:
            raise PlanningError(f"{w}.air_speed_scale must be in (0, 1], got {self.air_speed_scale}")
        if not (math.isfinite(self.period) and self.period >= 0):
            raise PlanningError(f"{w}.period must be finite and >= 0 [s], got {self.period}")
        object.__setattr__(self, "track_dt", readonly(dt))
        object.__setattr__(self, "vmax", readonly(v))
        object.__setattr__(self, "bridge_overhead", float(self.bridge_overhead))
        object.__setattr__(self, "air_speed_scale", float(self.air_speed_scale))

    @property
    def num_waypoints(self) -> int:
        """N = len(track_dt) + 1."""
        return int(self.track_dt.size) + 1

    @property
    def ramps(self) -> bool:
        """True if tracks pay start/stop ramps (``travel_speed`` given)."""
        return self.travel_speed is not None

    def joint_time(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(K,) time [s] to move from q0 (K, D) to q1 (K, D) [rad] at full joint speed: max_j |dq_j| / v_j."""
        out = np.abs(q1[:, 0] - q0[:, 0]) / self.vmax[0]
        for j in range(1, self.vmax.size):
            np.maximum(out, np.abs(q1[:, j] - q0[:, j]) / self.vmax[j], out=out)
        return out

    def _round(self, t: np.ndarray) -> np.ndarray:
        """Rounded up to whole controller periods (as the timing stage holds each segment's end)."""
        if self.period <= 0.0:
            return t
        return np.where(t > 0.0, np.ceil(t / self.period - 1e-9) * self.period, 0.0)

    def move_time(self, dq: np.ndarray) -> np.ndarray:
        """(K,) time [s] of straight rest-to-rest joint moves by dq (K, D) [rad] (see the class doc)."""
        ad = np.abs(np.asarray(dq, dtype=float))
        air = self.air_speed_scale
        if self.amax is None:
            return self._round(self.joint_time(np.zeros_like(ad), ad) / air)
        # per-joint limits on the move parameter u in [0, 1]: u-limit = min_j lim_j / |dq_j| = 1 / x
        xs = []
        for lim in (self.vmax * air, self.amax * air, self.jmax * air):
            x = ad[:, 0] / lim[0]
            for j in range(1, lim.size):
                np.maximum(x, ad[:, j] / lim[j], out=x)
            xs.append(x)
        moving = xs[0] > 0.0
        with np.errstate(divide="ignore"):
            vu, au, ju = (np.where(moving, 1.0 / np.where(moving, x, 1.0), 1.0) for x in xs)
        return self._round(rest_to_rest_time(moving.astype(float), vu, au, ju))

    def lifts(self, q: np.ndarray) -> LiftRows:
        """Lift-off of each row of q (K, D): displacement and time (zeros without a lift model)."""
        q = np.asarray(q, dtype=float)
        if self.lift is None or q.shape[0] == 0:
            return LiftRows(np.zeros_like(q), np.zeros(q.shape[0]))
        dq = np.asarray(self.lift(q), dtype=float).reshape(q.shape)
        none = np.isnan(dq).any(axis=1)  # no lift possible (``lift_displacement(zero_ok=False)``)
        if not none.any():
            return LiftRows(dq, self.move_time(dq))
        dq = np.where(none[:, None], 0.0, dq)
        return LiftRows(dq, np.where(none, np.inf, self.move_time(dq)))

    def track_time(self, step: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """(K,) tracking time [s] of steps ``step`` (K,) from q0 (K, D) to q1 (K, D) [rad]."""
        t = self.track_dt[step]
        if self.joint_limited_tracking:
            t = np.maximum(t, self.joint_time(q0, q1))
        return t

    @property
    def _plain(self) -> bool:
        return self.lift is None and self.amax is None and self.period <= 0.0

    def bridge_time(
        self, q0: np.ndarray, q1: np.ndarray, lift0: LiftRows | None = None, lift1: LiftRows | None = None
    ) -> np.ndarray:
        """(K,) reconfiguration time estimate [s] from q0 (K, D) to q1 (K, D) [rad] (pairwise rows).

        Lift-off from q0, straight move between the lifted configurations, landing on q1, plus
        ``bridge_overhead``. ``lift0``/``lift1``: precomputed :meth:`lifts` of q0/q1.
        """
        if self._plain:  # the plain model, fast path
            return self.joint_time(q0, q1) / self.air_speed_scale + self.bridge_overhead
        if lift0 is None and lift1 is None:  # one batch for both ends (rows are independent)
            both, k = self.lifts(np.concatenate([q0, q1])), q0.shape[0]
            lift0, lift1 = LiftRows(both.dq[:k], both.time[:k]), LiftRows(both.dq[k:], both.time[k:])
        l0 = self.lifts(q0) if lift0 is None else lift0
        l1 = self.lifts(q1) if lift1 is None else lift1
        return self.move_time(q1 + l1.dq - q0 - l0.dq) + l0.time + l1.time + self.bridge_overhead

    def home_time(self, q_home: np.ndarray, q: np.ndarray, lift: LiftRows | None = None) -> np.ndarray:
        """(K,) time [s] between home (D,) and seam configurations q (K, D): straight move + landing.

        The same for the approach (home -> above q -> q) and the return (q -> above q -> home).
        ``lift``: precomputed :meth:`lifts` of q.
        """
        q = np.asarray(q, dtype=float)
        h = np.broadcast_to(np.asarray(q_home, dtype=float), q.shape)
        if self._plain:
            return self.joint_time(h, q) / self.air_speed_scale
        lq = self.lifts(q) if lift is None else lift
        return self.move_time(q + lq.dq - h) + lq.time

    def step_limits(self, step: np.ndarray, q0: np.ndarray, q1: np.ndarray):
        """Per-step ramp data: length h (K,) [m], path acceleration A (K,) and jerk J (K,) bounds.

        As the timing stage: ``A = min(path_acc, min_j amax_j / (2 |q'_j|))``, ``J = min(path_jerk,
        min_j jmax_j / (3 |q'_j|))`` with q' estimated by the chord (q1 - q0) / h.
        """
        h = self.track_dt[step] * self.travel_speed
        A = np.full(h.shape, float(self.path_acc))
        J = np.full(h.shape, float(self.path_jerk))
        if self.amax is not None and h.size:
            with np.errstate(divide="ignore", invalid="ignore"):
                d1 = np.abs(q1 - q0) / h[:, None]
                A = np.minimum(A, np.min(np.where(d1 > 0, 0.5 * self.amax / d1, np.inf), axis=1))
                J = np.minimum(J, np.min(np.where(d1 > 0, self.jmax / (3.0 * d1), np.inf), axis=1))
        return h, A, J

    def ramp_overhead(self, start: np.ndarray, link: np.ndarray, h, A, J) -> np.ndarray:
        """(K,) extra time [s] of ramping from rest to travel speed along chains of seam steps.

        Chain k visits elements ``start[k], link[start[k]], ...`` (-1 ends it; start -1 = no step),
        element e standing for one step of length h[e] with path bounds A[e], J[e]. As in the timing
        stage, a ramp is one jerk-limited speed change 0 -> travel speed with the lowest bounds over the
        steps it touches (a fixed point: lower bounds lengthen the ramp, which may touch more steps); its
        overhead over cruising is half its duration. A chain that ends before the ramp does (a track too
        short to reach travel speed) gets half the rest-to-rest overhead over its whole length, so the
        start and stop ramps of such a track add up to it. A ramp that touches more than
        ``_RAMP_STEPS`` steps keeps the bounds it has seen by then. Read backwards, the same chain gives
        the stop ramp.
        """
        start = np.asarray(start, dtype=np.int64)
        out = np.zeros(start.size)
        if not self.ramps:
            return out
        vt = float(self.travel_speed)
        lanes = np.flatnonzero(start >= 0)
        cur = start[lanes]
        a = np.full(lanes.size, np.inf)
        j = np.full(lanes.size, np.inf)
        cum = np.zeros(lanes.size)
        for _ in range(_RAMP_STEPS):
            a, j = np.minimum(a, A[cur]), np.minimum(j, J[cur])
            cum = cum + h[cur]
            t = _change_time(np.full(lanes.size, vt), a, j)
            reached = cum >= 0.5 * vt * t  # the next step starts beyond the ramp: not touched
            nxt = link[cur]
            short = ~reached & (nxt < 0)
            out[lanes[reached]] = 0.5 * t[reached]
            out[lanes[short]] = 0.5 * (
                rest_to_rest_time(cum[short], vt, a[short], j[short]) - cum[short] / vt
            )
            keep = ~(reached | short)
            lanes, cur, a, j, cum = lanes[keep], nxt[keep], a[keep], j[keep], cum[keep]
            if not lanes.size:
                return out
        out[lanes] = 0.5 * _change_time(np.full(lanes.size, vt), a, j)
        return out

    def run_ramps(
        self, elem_step, q_prev, q_elem, inner, prev, nxt, lanes_in=None, lanes_out=None, needed=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Start ramp (+ half a period of rounding) and stop ramp [s] of a track at each element.

        Elements are candidates on runs (maximal same-state stretches of waypoints). The start ramp of
        a track that begins at an element follows its run forward from there, the stop ramp of one that
        ends there follows it backward: a per-candidate term (the run continues deterministically), so
        the DP minimises it exactly. A track shorter than its ramps inside a longer run is thereby
        overestimated.

        Args:
            elem_step: (E,) step index of each inner element (the waypoint of its predecessor).
            q_prev: (E, D) configuration of each inner element's predecessor [rad] (other rows ignored).
            q_elem: (E, D) configuration of each element [rad].
            inner: (E,) the element has a same-run predecessor.
            prev: (E,) same-run predecessor or -1.
            nxt: (E,) same-run successor or -1.
            lanes_in: elements (K,) whose start ramp is wanted (default all).
            lanes_out: elements (K',) whose stop ramp is wanted (default all).
            needed: optional (E,) bool, the elements the lanes' chains can reach (e.g. the runs of the
                lanes): step data is computed only for them (the same result, less work).

        Returns:
            (ramp_in (K,), ramp_out (K',)): the extra time of a track that starts at (ends at) the element.
        """
        E = inner.size
        lanes_in = np.arange(E) if lanes_in is None else np.asarray(lanes_in, dtype=np.int64)
        lanes_out = np.arange(E) if lanes_out is None else np.asarray(lanes_out, dtype=np.int64)
        if not self.ramps or E == 0:
            return np.zeros(lanes_in.size), np.zeros(lanes_out.size)
        h = np.zeros(E)
        A = np.full(E, float(self.path_acc))
        J = np.full(E, float(self.path_jerk))
        use = inner if needed is None else inner & needed
        hi, Ai, Ji = self.step_limits(elem_step[use], q_prev[use], q_elem[use])
        h[use], A[use], J[use] = hi, Ai, Ji
        first = nxt[lanes_in]
        ramp_in = self.ramp_overhead(first, nxt, h, A, J) + np.where(first >= 0, 0.5 * self.period, 0.0)
        back = np.where(inner, prev, -1)
        back = np.where(back >= 0, np.where(inner[np.maximum(back, 0)], back, -1), -1)
        ramp_out = self.ramp_overhead(np.where(inner[lanes_out], lanes_out, -1), back, h, A, J)
        return ramp_in, ramp_out


@dataclass(frozen=True, eq=False)
class CandidatePath:
    """One candidate per waypoint and what it costs.

    Attributes:
        candidate: (N,) chosen candidate index per waypoint, -1 where unreachable.
        reconfigurations: state switches + unreachable gaps.
        switches: state switches between consecutive reachable waypoints.
        gaps: unreachable gaps crossed.
        time: estimated cycle time [s] of the seam under the model (track_time + bridge_time; the
            moves from and to home are not included, see :func:`cycle_time_estimate`).
        track_time: sum of tracking steps plus the tracks' start/stop ramps [s].
        bridge_time: sum of reconfiguration estimates [s].
        joint_distance: sum of joint-space L2 distances between consecutive chosen candidates,
            including across switches and gaps [rad].
        reconfiguration_steps: (from_waypoint, to_waypoint) of each reconfiguration, in order
            (to = from + 1 for a switch; across a gap the two waypoints around it).
    """

    candidate: np.ndarray
    reconfigurations: int
    switches: int
    gaps: int
    time: float
    track_time: float
    bridge_time: float
    joint_distance: float
    reconfiguration_steps: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "candidate", readonly(np.asarray(self.candidate, dtype=np.int64)))


def check_candidates(waypoint, state, q, n: int, dof: int, where: str):
    """Validated (waypoint (K,), state (K,), q (K, D)) of a flat candidate set; ``where`` prefixes errors."""
    wp = np.asarray(waypoint)
    st = np.asarray(state)
    qq = np.asarray(q, dtype=float)
    if wp.ndim != 1 or st.shape != wp.shape:
        raise PlanningError(
            f"{where}: waypoint and state must be 1-D (M,) of equal length, got {wp.shape}, {st.shape}"
        )
    if wp.size and (wp.dtype.kind not in "iu" or st.dtype.kind not in "iu"):
        raise PlanningError(f"{where}: waypoint and state must be integer arrays, got {wp.dtype}, {st.dtype}")
    if qq.shape != (wp.size, dof):
        raise PlanningError(f"{where}: q must have shape (M, {dof}) = ({wp.size}, {dof}), got {qq.shape}")
    if not np.all(np.isfinite(qq)):
        raise PlanningError(f"{where}: q must be finite [rad]")
    wp = wp.astype(np.int64, copy=False)
    st = st.astype(np.int64, copy=False)
    if wp.size:
        if wp.min() < 0 or wp.max() >= n:
            raise PlanningError(f"{where}: waypoint values must lie in [0, {n}) (N from model.track_dt)")
        if np.any(wp[1:] < wp[:-1]):
            raise PlanningError(f"{where}: candidates must be sorted by waypoint")
    offsets = np.searchsorted(wp, np.arange(n + 1), side="left")  # candidates of i: offsets[i]:offsets[i+1]
    return wp, st, qq, offsets


def _run_links(wp: np.ndarray, runs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Same-run neighbours of every candidate: (inner (M,), prev (M,), nxt (M,)); -1 where none."""
    r = runs.elem_run
    pos = wp - runs.first[r]
    base = runs.run_start[r]
    inner = pos > 0
    prev = np.where(inner, runs.elem_order[np.where(inner, base + pos - 1, 0)], -1)
    more = wp < runs.last[r]
    nxt = np.where(more, runs.elem_order[np.where(more, base + pos + 1, 0)], -1)
    return inner, prev, nxt


def evaluate_path(waypoint, state, q, model: CycleTimeModel, candidate) -> CandidatePath:
    """Reconfigurations, cycle-time estimate and joint distance of a given candidate choice.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted.
        state: (M,) int continuity state of each candidate.
        q: (M, D) joint values [rad].
        model: the cost model; N = model.num_waypoints.
        candidate: (N,) chosen candidate per waypoint; -1 exactly where the waypoint has no candidate.

    Returns:
        The :class:`CandidatePath`.

    Raises:
        PlanningError: a choice is missing, out of range or at the wrong waypoint.
    """
    where = f"{WHERE}.evaluate_path"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
    c = np.asarray(candidate)
    if c.shape != (n,) or (c.size and c.dtype.kind not in "iu"):
        raise PlanningError(f"{where}: candidate must be an int array of shape ({n},), got {c.shape}")
    c = c.astype(np.int64)
    reach = offsets[1:] > offsets[:-1]
    if np.any((c >= 0) != reach):
        i = int(np.flatnonzero((c >= 0) != reach)[0])
        raise PlanningError(f"{where}: candidate[{i}] must be -1 iff waypoint {i} has no candidate")
    idx = np.flatnonzero(reach)
    ch = c[idx]
    if ch.size and (ch.max() >= wp.size or np.any(wp[ch] != idx)):
        raise PlanningError(f"{where}: candidate[i] must index a candidate of waypoint i")
    if ch.size < 2:
        return CandidatePath(c, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, ())
    m0, m1 = ch[:-1], ch[1:]
    i0, i1 = idx[:-1], idx[1:]
    consecutive = i1 == i0 + 1
    same = consecutive & (st[m0] == st[m1])
    recon = ~same
    tt = model.track_time(i0[same], qq[m0[same]], qq[m1[same]])
    bt = model.bridge_time(qq[m0[recon]], qq[m1[recon]])
    ramps = 0.0
    if model.ramps:  # start and stop ramps of every track, along its state's run (CycleTimeModel.run_ramps)
        runs = build_runs(wp, st, n, elements=True, dedupe=False, where=where)
        inner, prev, nxt = _run_links(wp, runs)
        starts = ch[~np.concatenate([[False], same])]  # first candidate of each track
        ends = ch[~np.concatenate([same, [False]])]  # last candidate of each track
        step = np.where(inner, wp - 1, 0)
        needed = np.isin(runs.elem_run, runs.elem_run[ch])  # ramps follow the chosen candidates' runs
        r_in, r_out = model.run_ramps(
            step, qq[np.maximum(prev, 0)], qq, inner, prev, nxt, starts, ends, needed=needed
        )
        ramps = float(r_in.sum() + r_out.sum())
    track = float(tt.sum()) + ramps
    if model.switch_tracked:
        track += float(model.track_dt[i0[recon & consecutive]].sum())
    dist = float(np.linalg.norm(qq[m1] - qq[m0], axis=1).sum())
    steps = tuple(zip(i0[recon].tolist(), i1[recon].tolist(), strict=True))
    return CandidatePath(
        candidate=c,
        reconfigurations=int(recon.sum()),
        switches=int((recon & consecutive).sum()),
        gaps=int((~consecutive).sum()),
        time=track + float(bt.sum()),
        track_time=track,
        bridge_time=float(bt.sum()),
        joint_distance=dist,
        reconfiguration_steps=steps,
    )


def backtrack(back: np.ndarray, last: int, n: int, wp: np.ndarray) -> np.ndarray:
    """(N,) candidate per waypoint (-1 unreachable) from Viterbi back-pointers ``back`` ending at ``last``."""
    cand = np.full(n, -1, dtype=np.int64)
    m = last
    while m >= 0:
        cand[wp[m]] = m
        m = int(back[m])
    return cand


_PAIR_CHUNK = 1 << 18  # bridge pairs evaluated per numpy batch (bounds the memory of best_by_cost)


def _switch_in(
    V: np.ndarray,
    q: np.ndarray,
    model: CycleTimeModel,
    rows: np.ndarray,
    rows_wp: np.ndarray,
    cols: np.ndarray,
    cols_src_wp: np.ndarray,
    lift: _LiftCache | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Best reconfiguration into each column: min over rows at waypoint cols_src_wp of V[row] + bridge.

    Args:
        V: (U,) value of every candidate [s].
        q: (U, D) joint values [rad].
        model: cost model.
        rows: (P,) candidate indices sorted by waypoint.
        rows_wp: (P,) their waypoints.
        cols: (C,) target candidates.
        cols_src_wp: (C,) waypoint the bridge into each column starts from.
        lift: optional lift-offs by candidate index (a :class:`_LiftCache` of q)

    Returns:
        (C,) best value (inf if no row), (C,) arg row (-1 if none; first row on ties).
    """
    out = np.full(cols.size, np.inf)
    arg = np.full(cols.size, -1, dtype=np.int64)
    ra = np.searchsorted(rows_wp, cols_src_wp, side="left")
    rb = np.searchsorted(rows_wp, cols_src_wp, side="right")
    cnt = rb - ra
    csum = np.cumsum(cnt)
    start = 0
    while start < cols.size:
        base = int(csum[start - 1]) if start else 0
        end = max(start + 1, int(np.searchsorted(csum, base + _PAIR_CHUNK, side="right")))
        c = cnt[start:end]
        nz = np.flatnonzero(c)
        if nz.size:
            cz = c[nz]
            pr = rows[concat_ranges(ra[start:end][nz], rb[start:end][nz])]
            pc = np.repeat(cols[start:end][nz], cz)
            if lift is not None:
                lift(np.concatenate([pr, pc]))  # both ends' missing lift-offs in one batch (rows independent)
            lifts = (None, None) if lift is None else (lift(pr), lift(pc))
            vals = V[pr] + model.bridge_time(q[pr], q[pc], *lifts)
            seg = np.cumsum(cz) - cz
            m = np.minimum.reduceat(vals, seg)
            hit = np.flatnonzero(vals == np.repeat(m, cz))
            segid = np.repeat(np.arange(nz.size), cz)[hit]
            first = hit[np.unique(segid, return_index=True)[1]]
            out[start + nz] = m
            arg[start + nz] = pr[first]
        start = end
    return out, arg


def _segmented_min_scan(x: np.ndarray, seg: np.ndarray, max_len: int) -> np.ndarray:
    """Index of the running minimum of x inside each contiguous segment (latest index on ties).

    Hillis-Steele doubling: ceil(log2(max_len)) vectorised rounds, exact (no offsets, no rounding).

    Args:
        x: (K,) values (inf allowed).
        seg: (K,) non-decreasing segment id of each element.
        max_len: longest segment.

    Returns:
        (K,) src with x[src[i]] = min(x[seg start .. i]); the largest such index.
    """
    src = np.arange(x.size)
    d = 1
    while d < max_len:
        j = src[:-d]  # candidate from the left window
        i_src = src[d:]
        take = (seg[: x.size - d] == seg[d:]) & (x[j] < x[i_src])
        new = src.copy()
        new[d:][take] = j[take]
        src = new
        d *= 2
    return src


class _LiftCache:
    """Lift-offs (:meth:`CycleTimeModel.lifts`) of candidates q (U, D), each computed on first use.

    Only bridge ends and the seam's first and last candidates need one (a small part of U).
    """

    def __init__(self, model: CycleTimeModel, q: np.ndarray) -> None:
        self.model, self.q = model, q
        self.dq = np.zeros_like(q)
        self.t = np.zeros(q.shape[0])
        self.have = np.zeros(q.shape[0], dtype=bool)

    def __call__(self, idx: np.ndarray) -> LiftRows:
        miss = np.unique(idx[~self.have[idx]])
        if miss.size:
            r = self.model.lifts(self.q[miss])
            self.dq[miss], self.t[miss], self.have[miss] = r.dq, r.time, True
        return LiftRows(self.dq[idx], self.t[idx])


def _rows(lift: _LiftCache | None, idx: np.ndarray) -> LiftRows | None:
    return None if lift is None else lift(idx)


def best_by_cost(waypoint, state, q, model: CycleTimeModel, q_home=None) -> CandidatePath:
    """Among the candidate sequences with the fewest reconfigurations, the one with the smallest cycle time.

    Lexicographic (reconfigurations, time) optimum: the DP of :func:`solve_tntp` first keeps only the
    runs that lie on some minimal list (``run_layer`` > 0); every path that stays in a run or switches
    from a layer-k run to a layer-(k+1) run is then minimal, and every minimal sequence is such a path.
    The time of :class:`CycleTimeModel` is then minimised layer by layer: the best bridge into every
    layer-(k+1) candidate from the layer-k candidates one waypoint earlier (batched over all waypoints),
    then along each run V(t) = min(S(t), V(t-1) + track(t)), a min-plus prefix scan. This chooses where
    inside each overlap to switch and which candidates to link across gaps. Ties: the latest switch.

    Args:
        waypoint: (M,) int waypoint of each candidate, sorted non-decreasing, in [0, N).
        state: (M,) int continuity state of each candidate; (waypoint, state) pairs unique.
        q: (M, D) joint values [rad].
        model: cost model; N = model.num_waypoints.
        q_home: optional (D,) home configuration [rad]: the move from home to the first candidate and
            from the last one back home (``model.home_time``) is added to the objective, so among
            otherwise equal sequences (e.g. 2π twins of one branch) the one nearest home wins. The
            returned ``time`` stays the seam-only estimate.

    Track ramps (``model.ramps``) depend on the first and last steps of a track, which are fixed by the
    candidate a track starts or ends at (its run continues deterministically), so they enter the DP
    exactly as per-candidate terms: the start ramp on the way into a run's candidate, the stop ramp on
    the way out of one.

    Returns:
        The :class:`CandidatePath`; its ``reconfigurations`` equals ``solve_tntp``'s.

    Complexity: O(M log M) + O(U log L) + O(bridge pairs) vectorised, with U the candidates on minimal
    lists, L the longest run and bridge pairs = sum over steps of (layer-k candidates at i) x
    (layer-(k+1) candidates at i+1); pairs are evaluated in batches of ``_PAIR_CHUNK`` (bounded memory).
    One Python iteration per layer.
    """
    where = f"{WHERE}.best_by_cost"
    n = model.num_waypoints
    wp, st, qq, offsets = check_candidates(waypoint, state, q, n, model.vmax.size, where)
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    if home is not None and (home.shape != (model.vmax.size,) or not np.all(np.isfinite(home))):
        raise PlanningError(f"{where}: q_home must be finite with shape ({model.vmax.size},) [rad]")
    m_all = wp.size
    runs = build_runs(wp, st, n, elements=True, dedupe=False, where=where)
    if runs.part_first.size == 0:
        return evaluate_path(wp, st, qq, model, np.full(n, -1, dtype=np.int64))
    sol = solve_runs(runs)
    lv = sol._levels
    layer_all = sol.run_layer[runs.elem_run]  # (M,) 1-based, 0 = not on any minimal list
    U = np.flatnonzero(layer_all > 0)  # useful candidates (local index u), sorted by waypoint
    loc = np.full(m_all, -1, dtype=np.int64)
    loc[U] = np.arange(U.size)
    uwp, uq, r_u = wp[U], qq[U], runs.elem_run[U]
    glayer = lv.part_offset[runs.part[r_u]] + layer_all[U] - 1  # global layer of each useful candidate
    inner = uwp > runs.first[r_u]
    prev_m = runs.elem_order[np.where(inner, runs.run_start[r_u] + uwp - runs.first[r_u] - 1, 0)]
    prev = np.where(inner, loc[prev_m], -1)  # same run: useful as well
    tcost = np.zeros(U.size)
    tcost[inner] = model.track_time(uwp[inner] - 1, uq[prev[inner]], uq[inner])
    ulift = _LiftCache(model, uq) if model.lift is not None else None  # per candidate, not per pair
    nxt = np.full(U.size, -1, dtype=np.int64)
    nxt[prev[inner]] = np.flatnonzero(inner)
    r_in, r_out = model.run_ramps(np.where(inner, uwp - 1, 0), uq[np.maximum(prev, 0)], uq, inner, prev, nxt)
    scan = np.lexsort((uwp, r_u, glayer))  # by (global layer, run, waypoint)
    g_sorted = glayer[scan]
    n_layers = int(lv.part_offset[-1] + lv.part_layers[-1])
    gb = np.searchsorted(g_sorted, np.arange(n_layers + 1), side="left")
    first_layer = set(lv.part_offset.tolist())
    part_of_layer = np.repeat(np.arange(lv.part_offset.size), lv.part_layers)
    if ulift is not None and home is not None:  # the approach's and the return's lift-offs in one batch
        ulift(np.flatnonzero((uwp == runs.part_first[0]) | (uwp == runs.part_last[-1])))
    V = np.full(U.size, np.inf)
    back = np.full(U.size, -1, dtype=np.int64)
    prev_rows = prev_rows_wp = None
    for g in range(n_layers):
        L = scan[gb[g] : gb[g + 1]]  # this layer, by (run, waypoint)
        lw = uwp[L]
        pp = int(part_of_layer[g])
        if g in first_layer:
            p = int(runs.part_first[pp])
            at_p = np.flatnonzero(lw == p)
            S = np.full(L.size, np.inf)
            arg = np.full(L.size, -1, dtype=np.int64)
            if g == 0:
                S[at_p] = 0.0 if home is None else model.home_time(home, uq[L[at_p]], _rows(ulift, L[at_p]))
            else:  # across the gap from the previous part's last waypoint
                q_prev = int(runs.part_last[pp - 1])
                ends = prev_rows[prev_rows_wp == q_prev]
                S[at_p], arg[at_p] = _switch_in(
                    V + r_out, uq, model, ends, uwp[ends], L[at_p], np.full(at_p.size, q_prev), ulift
                )
        else:
            S, arg = _switch_in(V + r_out, uq, model, prev_rows, prev_rows_wp, L, lw - 1, ulift)
            if model.switch_tracked:
                S = S + model.track_dt[lw - 1]
        S = S + r_in[L]  # the start ramp of the track a switch begins
        seg_start = np.ones(L.size, dtype=bool)
        seg_start[1:] = r_u[L[1:]] != r_u[L[:-1]]
        seg = np.cumsum(seg_start) - 1
        starts = np.flatnonzero(seg_start)
        lens = np.diff(np.append(starts, L.size))
        tr = tcost[L]
        tr[seg_start] = 0.0
        cum = np.cumsum(tr)
        cum = cum - np.repeat(cum[starts], lens)  # tracking time from the run's first candidate here
        x = S - cum
        src = _segmented_min_scan(x, seg, int(lens.max()))
        V[L] = cum + x[src]
        pos = np.arange(L.size)
        switched = src == pos
        back[L] = np.where(switched, arg, np.where(pos > 0, L[np.maximum(pos - 1, 0)], -1))
        order = np.argsort(lw, kind="stable")
        prev_rows, prev_rows_wp = L[order], lw[order]
    q_end = int(runs.part_last[-1])
    ends = prev_rows[prev_rows_wp == q_end]
    home_cost = 0.0 if home is None else model.home_time(home, uq[ends], _rows(ulift, ends))
    best = int(ends[np.argmin(V[ends] + r_out[ends] + home_cost)])
    cand = np.full(n, -1, dtype=np.int64)
    while best >= 0:
        cand[uwp[best]] = U[best]
        best = int(back[best])
    return evaluate_path(wp, st, qq, model, cand)


def cycle_time_estimate(
    model: CycleTimeModel, q_home, seams: Sequence[tuple[float, np.ndarray, np.ndarray]]
) -> float:
    """Home-to-home cycle-time estimate of a plan (the scope of the timed trajectory's duration).

    Approach from home to the first seam (straight move + landing), every seam's own estimate (its
    tracks, ramps and reconfigurations: :attr:`CandidatePath.time`), a bridge between consecutive seams
    (:meth:`CycleTimeModel.bridge_time`) and the return home (lift-off + straight move).

    Args:
        model: the cost model (only its joint-move, lift and rounding parts are used: they are the same
            for every seam of a cell).
        q_home: (D,) home configuration [rad].
        seams: ``(time [s], q_first (D,), q_last (D,))`` of each seam with something to weld, in plan
            order (first and last chosen configurations).

    Returns:
        The estimate [s]; 0 without seams.
    """
    if not seams:
        return 0.0
    home = np.asarray(q_home, dtype=float)
    first = np.array([np.asarray(f, dtype=float) for _t, f, _l in seams])
    last = np.array([np.asarray(lq, dtype=float) for _t, _f, lq in seams])
    t = float(sum(float(tt) for tt, _f, _l in seams))
    approach, ret = model.home_time(home, np.concatenate([first[:1], last[-1:]]))  # one batch
    t += float(approach + ret)
    if len(seams) > 1:
        t += float(model.bridge_time(last[:-1], first[1:]).sum())
    return t


__all__ = [
    "CandidatePath",
    "CycleTimeModel",
    "backtrack",
    "best_by_cost",
    "check_candidates",
    "cycle_time_estimate",
    "evaluate_path",
    "lift_displacement",
    "rest_to_rest_time",
]
