"""Rigid transforms as 4x4 homogeneous matrices (numpy), batched where it matters.

Conventions: ``T_a_b`` is the pose of frame b in frame a (it maps b-coordinates to a-coordinates);
batches are ``Ts_a_b`` with shape (N, 4, 4). Rotations from roll/pitch/yaw follow URDF:
``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``. Lengths [m], angles [rad].
"""

from __future__ import annotations

import numpy as np


def rot_x(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about x by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about y by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation matrix (3, 3) about z by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF roll/pitch/yaw [rad] (3,) to a rotation matrix (3, 3): Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix` (3,) [rad]; pitch in [-pi/2, pi/2]."""
    pitch = np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) < 1e-9:
        roll = 0.0
        yaw = np.arctan2(-R[0, 1], R[1, 1])
    else:
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def make_T(R: np.ndarray | None = None, p=None) -> np.ndarray:
    """Homogeneous transform (4, 4) from rotation (3, 3) and translation (3,) [m]."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def pose_xyz_rpy(xyz, rpy) -> np.ndarray:
    """Transform (4, 4) from a position [m] and URDF rpy [rad]."""
    return make_T(rpy_to_matrix(rpy), np.asarray(xyz, dtype=float))


def inv_T(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform; works on (4, 4) and batches (..., 4, 4)."""
    R = T[..., :3, :3]
    p = T[..., :3, 3]
    Ti = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    Ti[..., :3, :3] = Rt
    Ti[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    Ti[..., 3, 3] = 1.0
    return Ti


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angle [rad] of the relative rotation Ra^T Rb; works on (3, 3) and batches (..., 3, 3)."""
    R = np.swapaxes(Ra, -1, -2) @ Rb
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    # arccos is ill-conditioned near 0: use the skew part for small angles
    w = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = np.linalg.norm(w, axis=-1) / 2.0
    return np.arctan2(s, np.clip(c, -1.0, 1.0))


def orthonormalize(R: np.ndarray) -> np.ndarray:
    """Closest rotation matrix (SVD projection) to (..., 3, 3)."""
    U, _, Vt = np.linalg.svd(R)
    D = np.ones(R.shape[:-1])
    D[..., -1] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[..., None, :]) @ Vt


__all__ = [
    "inv_T",
    "make_T",
    "matrix_to_rpy",
    "orthonormalize",
    "pose_xyz_rpy",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_angle",
    "rpy_to_matrix",
]
