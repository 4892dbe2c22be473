"""Valid IK configurations per seam waypoint, with the reason every rejected branch failed.

For each waypoint pose ``T_world_tcp`` (and each tool spin angle, if the torch may spin about its
axis) the closed-form IK gives up to 8 *physical branches*. Each branch ends in exactly one bucket:

``no_ik``            the pose is out of reach for that branch (no real solution),
``limits``           no 2π shift of the branch lies inside the joint limits,
``singular``         manipulability √det(JJᵀ) < ε_sing (= |det J| for the square 6×6 Jacobian, so it
                     does not depend on the reference point or frame),
``self_collision``   robot/tool links touch each other,
``collision:<name>`` robot or tool touches environment object ``<name>`` (first one found); a hit
                     on the united part names the part's body it touches when ``bodies`` is given
                     (``collision:tube``), else ``collision:part``,
``valid``            kept; then expanded to every 2π shift inside the limits.

Collision and manipulability are the same for all 2π shifts of a branch, so they are evaluated
once per physical branch. Counts are kept per waypoint: ``sum over reasons == 8 × spins`` for
every waypoint (users see *why* a stretch cannot be welded).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from pipeline.geometry.arrays import freeze
from pipeline.geometry.transforms import inv_T, rot_z
from pipeline.robot.ik import expand_shifts

if TYPE_CHECKING:  # only types: keeps Candidates importable without the collision stack
    from pipeline.planning.orientations import Orientations
    from pipeline.robot.collision import CollisionWorld
    from pipeline.robot.description import Tool
    from pipeline.robot.model import Robot

REASONS_FIXED = ("no_ik", "limits", "singular", "self_collision")


@dataclass(frozen=True)
class Candidates:
    """All valid configurations of one seam (or a set of seam points).

    Attributes:
        q: every valid configuration (M, 6) [rad], grouped by waypoint (ascending).
        waypoint: waypoint index of each configuration (M,), non-decreasing.
        branch: closed-form branch id 0..7 of each configuration (M,).
        spin: orientation-sample index of each configuration (M,) (0 when the tool neither spins nor
            has angle windows; the tool-spin index when it only spins).
        manipulability: √det(JJᵀ) of each configuration (M,) (Yoshikawa; mixed units, m³).
        n_waypoints: number of waypoints N.
        spins: tool spin angle about z_tcp of each orientation sample [rad] (S,); ``(0.0,)`` without.
        reasons: names of the rejection buckets (R,), ``valid`` last.
        counts: physical branches per waypoint and bucket (N, R); rows sum to 8·S.
        orientations: the orientation samples (:mod:`pipeline.planning.orientations`) when the torch
            angles have windows; None: the samples are the spins ``Rz(spins[k])``.
    """

    q: np.ndarray
    waypoint: np.ndarray
    branch: np.ndarray
    spin: np.ndarray
    manipulability: np.ndarray
    n_waypoints: int
    spins: tuple[float, ...]
    reasons: tuple[str, ...]
    counts: np.ndarray
    orientations: Orientations | None = None
    _starts: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    # data derived from this (immutable) set, e.g. its physical grouping; not copied by replace()
    _memo: dict = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self) -> None:
        m = self.q.shape[0]
        if self.q.shape != (m, 6):
            raise ValueError(f"Candidates.q must be (M, 6), got {self.q.shape}")
        for name in ("waypoint", "branch", "spin", "manipulability"):
            if getattr(self, name).shape != (m,):
                raise ValueError(f"Candidates.{name} must be ({m},)")
        if self.counts.shape != (self.n_waypoints, len(self.reasons)):
            raise ValueError("Candidates.counts must be (N, R)")
        starts = np.searchsorted(self.waypoint, np.arange(self.n_waypoints + 1))
        object.__setattr__(self, "_starts", starts)
        freeze(self.q, self.waypoint, self.branch, self.spin, self.manipulability, self.counts, starts)

    def rotations(self, idx) -> np.ndarray:
        """(K, 3, 3) rotation ``D`` of candidates idx (K,)'s orientation samples in the nominal TCP frame."""
        k = self.spin[np.asarray(idx, dtype=np.int64)]
        if self.orientations is not None:
            return self.orientations.D[k]
        return np.stack([rot_z(phi) for phi in self.spins])[k] if len(k) else np.zeros((0, 3, 3))

    def take(self, keep: np.ndarray, counts: np.ndarray | None = None) -> Candidates:
        """The candidates where ``keep`` (M,) bool is True (same waypoints, samples and reasons).

        ``counts``: the rejection counts of the result (default: these, unchanged).
        """
        return Candidates(
            q=self.q[keep],
            waypoint=self.waypoint[keep],
            branch=self.branch[keep],
            spin=self.spin[keep],
            manipulability=self.manipulability[keep],
            n_waypoints=self.n_waypoints,
            spins=self.spins,
            reasons=self.reasons,
            counts=self.counts if counts is None else counts,
            orientations=self.orientations,
        )

    def slice_of(self, i: int) -> slice:
        """Index range of waypoint ``i``'s candidates in the flat arrays."""
        return slice(int(self._starts[i]), int(self._starts[i + 1]))

    @property
    def per_waypoint(self) -> np.ndarray:
        """Number of valid configurations at each waypoint (N,)."""
        return np.diff(self._starts)

    def reason_totals(self) -> dict[str, int]:
        """Total physical branches per bucket over the whole seam."""
        return {r: int(c) for r, c in zip(self.reasons, self.counts.sum(axis=0), strict=True)}


def tool_spins(tool_spin: tuple[float, float, float] | None) -> tuple[float, ...]:
    """Spin angles [rad] from ``planner.tool_spin`` = (min, max, step) [rad], or ``(0.0,)``."""
    if tool_spin is None:
        return (0.0,)
    lo, hi, step = tool_spin
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    return tuple(float(lo + k * step) for k in range(n))


def compute_candidates(
    robot: Robot,
    tool: Tool,
    world: CollisionWorld,
    Ts_world_tcp: np.ndarray,
    *,
    eps_sing: float,
    spins: tuple[float, ...] = (0.0,),
    bodies: CollisionWorld | None = None,
    orientations: Orientations | None = None,
) -> Candidates:
    """Valid configurations for waypoint poses Ts_world_tcp (N, 4, 4) [m].

    Args:
        robot: the arm (DH, limits, ``T_world_base``).
        tool: the tool (``T_tool0_tcp``).
        world: collision world (robot + tool + environment) that classifies configurations.
        Ts_world_tcp: TCP target poses (N, 4, 4) in the world (= ``base_link``) frame [m].
        eps_sing: manipulability threshold on |det J| (same units as the Jacobian determinant).
        spins: tool spin angles about z_tcp [rad]; every angle multiplies the candidates.
        orientations: orientation samples (angle windows and spins); replaces ``spins`` when given.
        bodies: a collision world whose environment is the part's bodies, one mesh each (same robot,
            tool and margin): a configuration that hits the united part (``world``'s shape
            ``part``) is checked against them to name the body (reporting only; nothing else
            changes). Bodies named like another environment shape keep ``collision:part``.

    Returns:
        The valid candidates and per-waypoint rejection counts.
    """
    Ts = np.asarray(Ts_world_tcp, dtype=float)
    n = Ts.shape[0]
    if orientations is not None:
        spins = orientations.spins
    n_spin = len(spins)
    Rz = np.stack([np.eye(4) for _ in spins])
    for k, phi in enumerate(spins):
        Rz[k, :3, :3] = rot_z(phi) if orientations is None else orientations.D[k]
    # (N, S, 4, 4) TCP targets -> tool0 targets in the IK's `base` frame
    T_base_world = inv_T(robot.T_world_base)
    T_tcp_tool0 = inv_T(tool.T_tool0_tcp)
    Ts_base_tool0 = T_base_world @ (Ts[:, None] @ Rz[None]) @ T_tcp_tool0
    # the robot's IK (closed form, calibrated, or numeric), spin-major: each spin sample's poses in
    # path order, so that a numeric IK tracks its branches along the seam; then back to (N*S, ...)
    q_sn, ok_sn = robot.ik_branches(Ts_base_tool0.transpose(1, 0, 2, 3).reshape(-1, 4, 4))
    q_all = q_sn.reshape(n_spin, n, 8, 6).transpose(1, 0, 2, 3).reshape(-1, 8, 6)  # (N*S, 8, 6)
    ok = ok_sn.reshape(n_spin, n, 8).transpose(1, 0, 2).reshape(-1, 8)  # (N*S, 8)

    env_names = list(world.env_names)
    body_names = [] if bodies is None or "part" not in env_names else list(bodies.env_names)
    if set(body_names) & set(env_names):
        body_names = []
    reasons = (
        *REASONS_FIXED,
        *(f"collision:{nm}" for nm in env_names),
        *(f"collision:{nm}" for nm in body_names),
        "valid",
    )
    bucket = np.zeros(ok.shape, dtype=np.int64)  # 0 = no_ik by default
    flat_q = q_all.reshape(-1, 6)
    flat_idx = np.flatnonzero(ok.ravel())
    qv = flat_q[flat_idx]

    # limits: does any 2π shift of the branch lie inside the limits?
    qx, parent = expand_shifts(qv, robot.lower, robot.upper)
    has_shift = np.zeros(len(qv), dtype=bool)
    has_shift[parent] = True
    stage = np.full(len(qv), 1)  # 1 = limits
    alive = has_shift
    manip = np.zeros(len(qv))
    if alive.any():
        manip[alive] = robot.manipulability_batch(qv[alive])
    sing = alive & (manip < eps_sing)
    stage[sing] = 2
    alive = alive & ~sing
    if alive.any():
        cls = world.classify(qv[alive])  # 0 free, 1 self, 2+k env k
        st = np.where(cls == 0, len(reasons) - 1, np.where(cls == 1, 3, 4 + (cls - 2)))
        if body_names:  # which body of the part: the first one the configuration touches
            on_part = np.flatnonzero(cls == 2 + env_names.index("part"))
            if on_part.size:
                bc = bodies.classify(qv[np.flatnonzero(alive)[on_part]])  # 2 + j: body j (none: part)
                st[on_part] = np.where(bc >= 2, 4 + len(env_names) + (bc - 2), st[on_part])
        stage[np.flatnonzero(alive)] = st
    bucket.ravel()[flat_idx] = stage

    counts = np.zeros((n, len(reasons)), dtype=np.int64)
    wp_of = np.repeat(np.arange(n), n_spin * 8)
    np.add.at(counts, (wp_of, bucket.ravel()), 1)

    valid_phys = stage == len(reasons) - 1
    keep = valid_phys[parent]
    qx, parent = qx[keep], parent[keep]
    src = flat_idx[parent]  # index into (N*S*8)
    waypoint = src // (8 * n_spin)
    spin = (src // 8) % n_spin
    branch = src % 8
    order = np.lexsort((branch, spin, waypoint))  # stable and deterministic grouping by waypoint
    return Candidates(
        q=np.ascontiguousarray(qx[order]),
        waypoint=waypoint[order].astype(np.int64),
        branch=branch[order].astype(np.int64),
        spin=spin[order].astype(np.int64),
        manipulability=manip[parent][order],
        n_waypoints=n,
        spins=tuple(spins),
        reasons=reasons,
        counts=counts,
        orientations=orientations,
    )


def reject(cands: Candidates, mask: np.ndarray, reason: str = "singular") -> Candidates:
    """Remove the physical branches of the candidates in ``mask`` (all their 2π shifts) as ``reason``.

    Each removed physical branch (waypoint, spin, closed-form branch) moves from the ``valid`` bucket
    to ``reason`` in ``counts``, so the rejection counts stay complete.

    Args:
        cands: the candidate set.
        mask: (M,) bool, True for candidates whose physical branch is rejected.
        reason: a bucket of ``cands.reasons``.
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return cands
    ns = len(cands.spins)
    key = (cands.waypoint * ns + cands.spin) * 8 + cands.branch
    gone = np.isin(key, np.unique(key[mask]))
    keep = ~gone
    removed = np.unique(key[gone]) // (8 * ns)  # waypoint of every removed physical branch
    counts = cands.counts.copy()
    per = np.bincount(removed, minlength=cands.n_waypoints)
    counts[:, cands.reasons.index("valid")] -= per
    counts[:, cands.reasons.index(reason)] += per
    return cands.take(keep, counts)


def merge_candidates(parts: list[Candidates], order: np.ndarray) -> Candidates:
    """Concatenate candidate sets of disjoint waypoint batches and reorder their waypoints.

    Args:
        parts: candidate sets; their waypoints are numbered consecutively in list order.
        order: permutation (N_total,) such that new waypoint k is old (concatenated) waypoint order[k].
    """
    reasons = parts[0].reasons
    if any(p.reasons != reasons or p.spins != parts[0].spins for p in parts):
        raise ValueError("pipeline.planning.candidates.merge_candidates: parts disagree on reasons or spins")
    offsets = np.cumsum([0] + [p.n_waypoints for p in parts])
    new_of_old = np.empty(offsets[-1], dtype=np.int64)
    new_of_old[order] = np.arange(offsets[-1])
    wp = np.concatenate([new_of_old[p.waypoint + off] for p, off in zip(parts, offsets, strict=False)])
    perm = np.argsort(wp, kind="stable")
    fields = ("q", "branch", "spin", "manipulability")
    cat = {k: np.concatenate([getattr(p, k) for p in parts])[perm] for k in fields}
    counts = np.concatenate([p.counts for p in parts])[order]
    return Candidates(
        waypoint=wp[perm],
        n_waypoints=int(offsets[-1]),
        spins=parts[0].spins,
        reasons=reasons,
        counts=counts,
        orientations=parts[0].orientations,
        **cat,
    )


__all__ = [
    "REASONS_FIXED",
    "Candidates",
    "compute_candidates",
    "merge_candidates",
    "reject",
    "tool_spins",
]
