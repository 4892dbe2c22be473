"""Torch orientation samples: the work/travel angle windows and the tool spin, as rotations of the TCP.

A seam frame ``F`` (x along the travel direction, z into the joint, see :mod:`pipeline.seams.extract`)
carries the nominal torch frame ``T_nominal = F · Rx(w0) · Ry(t0)`` (work angle w0, travel angle t0).
A welding procedure allows a window around them, and a round torch may spin about its axis, so the
planner samples orientations

    ``R_F_tcp(o) = Rx(w0 + dw_o) · Ry(t0 + dt_o) · Rz(φ_o)``

(work deviation dw, travel deviation dt, spin φ: intrinsic X-Y-Z angles in the seam frame, the same
parametrisation :func:`torch_angles` measures back). Each sample is applied as the constant right factor
``D_o = (Rx(w0) Ry(t0))ᵀ · R_F_tcp(o)`` of the nominal pose: ``T_sample = T_nominal · D_o``.

Grid: per window dimension ``linspace(-tol, tol, 2n + 1)`` with ``n = ceil(tol / step)`` (both ends,
steps ≤ ``planner.angle_step``, and always 0: the nominal angles are a sample); the spin values are
``planner.tool_spin``'s (or 0). Sample index ``o = (i_w · n_t + i_t) · n_spin + i_spin``; without
windows it is the spin index, as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geometry.arrays import freeze
from pipeline.geometry.transforms import rot_x, rot_y, rot_z, rotation_angle


@dataclass(frozen=True)
class Orientations:
    """Sampled torch orientations relative to the nominal TCP frame.

    Attributes:
        angles: (S, 3) deviations (dw, dt, φ) [rad]: work and travel angle from the nominal ones, spin.
        D: (S, 3, 3) rotation of each sample in the nominal TCP frame (``T_sample = T_nominal · D``).
        grid: (S, 3) integer grid index of each sample per dimension (work, travel, spin).
        work_angle: nominal work angle w0 [rad].
        travel_angle: nominal travel angle t0 [rad].
    """

    angles: np.ndarray
    D: np.ndarray
    grid: np.ndarray
    work_angle: float = 0.0
    travel_angle: float = 0.0

    def __post_init__(self) -> None:
        freeze(self.angles, self.D, self.grid)

    def __len__(self) -> int:
        return int(self.angles.shape[0])

    @property
    def spins(self) -> tuple[float, ...]:
        """Spin angle φ of each sample [rad]."""
        return tuple(float(x) for x in self.angles[:, 2])

    @property
    def windowed(self) -> bool:
        """True if the work or travel angle may deviate (a window wider than one sample)."""
        return bool(np.any(self.angles[:, :2] != 0.0))

    @property
    def deviation(self) -> np.ndarray:
        """(S,) deviation [rad] of each sample from the nominal work and travel angles.

        ``hypot(dw, dt)``: the spin of a round torch is free, not a deviation.
        """
        return np.hypot(self.angles[:, 0], self.angles[:, 1])

    def turn(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(K,) rotation angle [rad] between samples a (K,) and b (K,): |log(D_aᵀ D_b)|."""
        Ra, Rb = self.D[np.asarray(a)], self.D[np.asarray(b)]
        tr = np.einsum("kij,kij->k", Ra, Rb)  # trace(Ra^T Rb)
        return np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))

    def neighbour_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Ordered pairs (a, b), a ≠ b, of samples one grid step apart in every dimension (king moves)."""
        g = self.grid
        d = np.abs(g[:, None, :] - g[None, :, :]).max(axis=2)
        a, b = np.nonzero(d == 1)
        return a.astype(np.int64), b.astype(np.int64)


def _axis(tol: float, step: float) -> np.ndarray:
    if tol <= 0.0:
        return np.zeros(1)
    n = max(1, math.ceil(tol / step - 1e-9))
    out = np.linspace(-tol, tol, 2 * n + 1)
    out[n] = 0.0  # exactly: the nominal angle is a sample
    return out


def sample_orientations(
    spins: tuple[float, ...] = (0.0,),
    *,
    work_angle: float = 0.0,
    travel_angle: float = 0.0,
    work_tolerance: float = 0.0,
    travel_tolerance: float = 0.0,
    step: float = math.radians(5.0),
) -> Orientations:
    """The orientation samples of a process window (see the module doc).

    Args:
        spins: tool spin angles [rad] (``planner.tool_spin``'s samples, or ``(0.0,)``).
        work_angle: nominal work angle w0 [rad].
        travel_angle: nominal travel angle t0 [rad].
        work_tolerance: half-width of the work-angle window [rad], ≥ 0.
        travel_tolerance: half-width of the travel-angle window [rad], ≥ 0.
        step: largest sampling step of the windows [rad], > 0.
    """
    if not step > 0:
        raise ValueError(f"angle step must be > 0 [rad], got {step}")
    dw, dt, ph = _axis(work_tolerance, step), _axis(travel_tolerance, step), np.asarray(spins, dtype=float)
    iw, it, isp = np.meshgrid(np.arange(dw.size), np.arange(dt.size), np.arange(ph.size), indexing="ij")
    grid = np.stack([iw.ravel(), it.ravel(), isp.ravel()], axis=1).astype(np.int64)
    angles = np.stack([dw[grid[:, 0]], dt[grid[:, 1]], ph[grid[:, 2]]], axis=1)
    D = rotations_from_nominal(angles + np.array([work_angle, travel_angle, 0.0]), work_angle, travel_angle)
    if dw.size == 1 and dt.size == 1:  # spin only: exactly the rotations the planner always applied
        D = np.stack([rot_z(c) for c in angles[:, 2]])
    return Orientations(angles, D, grid, float(work_angle), float(travel_angle))


def rotations_from_nominal(angles: np.ndarray, work_angle: float, travel_angle: float) -> np.ndarray:
    """(K, 3, 3) ``D = (Rx(w0) Ry(t0))ᵀ · Rx(w) · Ry(t) · Rz(φ)`` of torch angles (K, 3) (w, t, φ) [rad].

    The torch at those angles as a rotation of the nominal TCP frame: ``T = T_nominal · D``.
    """
    R0 = rot_x(work_angle) @ rot_y(travel_angle)
    return np.stack([R0.T @ rot_x(a) @ rot_y(b) @ rot_z(c) for a, b, c in np.asarray(angles, dtype=float)])


def relative_turns(R_nominal: np.ndarray, R_tcp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The torch against its nominal frame and how far it turns from point to point.

    Returns ``R_nominalᵀ · R_tcp`` (K, 3, 3) of K consecutive points and the rotation angle [rad]
    (K-1,) from each to the next (the seam's own curvature left out).
    """
    rel = np.swapaxes(np.asarray(R_nominal, dtype=float), 1, 2) @ np.asarray(R_tcp, dtype=float)
    return rel, rotation_angle(rel[:-1], rel[1:])


def torch_angles(R_seam_tcp: np.ndarray) -> np.ndarray:
    """(K, 3) work angle, travel angle and spin [rad] of TCP rotations R_seam_tcp (K, 3, 3) in seam frames.

    The inverse of ``Rx(w) · Ry(t) · Rz(φ)`` (|t| < 90°): ``t = asin(R[0, 2])``,
    ``w = atan2(-R[1, 2], R[2, 2])``, ``φ = atan2(-R[0, 1], R[0, 0])``.
    """
    R = np.asarray(R_seam_tcp, dtype=float).reshape(-1, 3, 3)
    t = np.arcsin(np.clip(R[:, 0, 2], -1.0, 1.0))
    w = np.arctan2(-R[:, 1, 2], R[:, 2, 2])
    phi = np.arctan2(-R[:, 0, 1], R[:, 0, 0])
    return np.stack([w, t, phi], axis=1)


__all__ = ["Orientations", "relative_turns", "rotations_from_nominal", "sample_orientations", "torch_angles"]
