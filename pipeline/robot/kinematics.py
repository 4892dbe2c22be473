"""Kinematic families and the URDF chain of a 6R arm: the joints from ``base_link`` to ``tool0``.

A robot file chooses its family with ``kinematics: {type: ur | opw | numeric}``:

* ``ur``: the UR DH closed form (:mod:`pipeline.robot.ik`); frames of the official ``ur_description``
  (the DH / IK frame ``base`` is ``base_link`` turned by Rz(pi)). Its URDF is written by
  :func:`pipeline.robot.urdf.urdf_from_spec` from the DH (or the calibration).
* ``opw``: industrial arms with an ortho-parallel base and a spherical wrist, the OPW closed form
  (:mod:`pipeline.robot.opw`). The URDF joints are generated here (:func:`opw_chain`) in the
  ROS-Industrial style: at the zero pose every link frame is parallel to ``base_link``; ``link_1``
  sits at the base origin, ``link_2`` at the joint-2 centre, ``link_3`` at the joint-3 centre
  (elbow) and ``link_4`` ... ``link_6`` at the wrist centre (the axes 4, 5, 6 meet there); joint j
  turns about ``sign_corrections[j]`` times the OPW axis j as it lies at the zero pose;
  ``link_6 -> flange`` (x out of the flange, ROS-I) and ``flange -> tool0`` (z out of the flange,
  rpy (0, pi/2, 0), ROS-I) are fixed. So joint values mean what they mean on the robot's
  controller (the OPW convention ``t = q * sign - offset``), and FK of this URDF equals
  :func:`pipeline.robot.opw.opw_fk` (tested to rounding).
* ``numeric``: any 6R arm from its URDF (:func:`parse_urdf_joints`, :func:`base_to_tool0`), IK by
  multi-start + tracking (:mod:`pipeline.robot.numeric`).

For the vectorised FK/Jacobian of :mod:`pipeline.robot.chain` (every joint about its local z) a
chain of URDF joints becomes six z-axis joint origins and a fixed tail (:func:`z_chain`):
``T_base_link_tool0(q) = O_1 Rz(q_1) ... O_6 Rz(q_6) T_tail``. Units: m, rad.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.errors import RobotModelError
from pipeline.geometry.transforms import matrix_to_rpy, pose_xyz_rpy, rot_y, rot_z
from pipeline.robot.opw import OpwParameters

FAMILIES: tuple[str, ...] = ("ur", "opw", "numeric")
"""The kinematic families a robot file may choose (``kinematics.type``)."""

_HALF_PI = 0.5 * np.pi


@dataclass(frozen=True)
class ChainJoint:
    """One URDF ``<joint>`` as written: ``T_parent_child(q) = T(xyz, rpy) @ R(axis, q)``.

    Attributes:
        name: joint name.
        type: ``revolute``, ``continuous`` or ``fixed`` (others are not supported in a 6R chain).
        parent: parent link name.
        child: child link name.
        xyz: origin position (3,) in the parent link [m].
        rpy: origin orientation (3,), URDF roll-pitch-yaw [rad].
        axis: rotation axis (3,) in the joint frame, unit length (fixed joints: (1, 0, 0)).
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)

    @property
    def T_origin(self) -> np.ndarray:
        """The joint origin (4, 4) in the parent link [m]."""
        return pose_xyz_rpy(np.array(self.xyz), np.array(self.rpy))

    @property
    def moving(self) -> bool:
        """True for a revolute or continuous joint."""
        return self.type in ("revolute", "continuous")


def _floats(text: str | None, default: str, n: int, where: str) -> tuple[float, ...]:
    try:
        v = tuple(float(x) for x in (text or default).split())
    except ValueError:
        v = ()
    if len(v) != n or not all(np.isfinite(v)):
        raise RobotModelError(f"{where}: expected {n} finite numbers, got {text!r}")
    return v


def parse_urdf_joints(urdf: str, source: str = "robot description") -> tuple[ChainJoint, ...]:
    """The joints of a URDF text, in document order (``xml.etree``; no kinematics library).

    Raises:
        RobotModelError: the text is not XML, or a joint lacks its parent or child, or has a malformed
            origin or axis.
    """
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as err:
        raise RobotModelError(f"{source}: not a URDF ({err})") from None
    out = []
    for j in root.iter("joint"):
        name = j.get("name", "")
        parent, child, origin, axis = (j.find(t) for t in ("parent", "child", "origin", "axis"))
        if parent is None or child is None:
            raise RobotModelError(f"{source}: joint {name!r} lacks <parent> or <child>")
        where = f"{source}: joint {name!r}"
        xyz = _floats(None if origin is None else origin.get("xyz"), "0 0 0", 3, f"{where} origin xyz")
        rpy = _floats(None if origin is None else origin.get("rpy"), "0 0 0", 3, f"{where} origin rpy")
        a = np.array(_floats(None if axis is None else axis.get("xyz"), "1 0 0", 3, f"{where} axis"))
        if np.linalg.norm(a) < 1e-12:
            raise RobotModelError(f"{where}: axis must not be zero")
        a = a / np.linalg.norm(a)
        out.append(
            ChainJoint(
                name=name,
                type=j.get("type", ""),
                parent=parent.get("link", ""),
                child=child.get("link", ""),
                xyz=xyz,  # type: ignore[arg-type]
                rpy=rpy,  # type: ignore[arg-type]
                axis=(float(a[0]), float(a[1]), float(a[2])),
            )
        )
    return tuple(out)


def base_to_tool0(
    joints: Sequence[ChainJoint], source: str, root: str = "base_link", tip: str = "tool0"
) -> tuple[ChainJoint, ...]:
    """The joints on the path ``root -> tip`` of a URDF tree, root first (6 revolute + fixed ones).

    Raises:
        RobotModelError: no such path, a loop, or not exactly 6 revolute/continuous joints on it
            (prismatic or other joint types are not supported).
    """
    by_child = {j.child: j for j in joints}
    path: list[ChainJoint] = []
    link = tip
    while link != root:
        j = by_child.get(link)
        if j is None or len(path) > len(joints):
            raise RobotModelError(f"{source}: no joint chain from '{root}' to '{tip}' (stops at '{link}')")
        path.append(j)
        link = j.parent
    path.reverse()
    bad = [j.name for j in path if not j.moving and j.type != "fixed"]
    if bad:
        raise RobotModelError(
            f"{source}: joint(s) {', '.join(bad)} on '{root}' -> '{tip}' are not revolute, continuous or "
            "fixed (a 6R arm)"
        )
    n = sum(j.moving for j in path)
    if n != 6:
        raise RobotModelError(f"{source}: '{root}' -> '{tip}' has {n} revolute joints; a 6R arm has 6")
    return tuple(path)


def _z_to(a: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) taking e_z to the unit vector a (identity for +z, Rx(pi) for -z)."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(a @ z)
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(z, a)
    s = float(np.linalg.norm(k))
    k = k / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def z_chain(path: Sequence[ChainJoint]) -> tuple[np.ndarray, np.ndarray]:
    """Six z-axis joint origins (6, 4, 4) and the fixed tail (4, 4) of a ``base_link -> tool0`` path.

    With ``A_j`` a rotation taking z to joint j's axis and ``M_j`` the product of the fixed joints
    before joint j (since the previous moving joint) and joint j's own origin:
    ``O_1 = M_1 A_1``, ``O_j = A_{j-1}^T M_j A_j`` and ``T_tail = A_6^T M_tail`` (the fixed joints after
    joint 6), so that ``prod_j M_j R(axis_j, q_j) M_tail = prod_j O_j Rz(q_j) T_tail`` exactly up to
    rounding. The chain's base frame is ``base_link``.
    """
    origins: list[np.ndarray] = []
    M = np.eye(4)
    A_prev = np.eye(4)
    for j in path:
        M = M @ j.T_origin
        if j.moving:
            A = np.eye(4)
            A[:3, :3] = _z_to(np.array(j.axis))
            origins.append(A_prev.T @ M @ A)
            A_prev, M = A, np.eye(4)
    if len(origins) != 6:
        raise RobotModelError(f"a 6R chain needs 6 moving joints, got {len(origins)}")
    return np.stack(origins), A_prev.T @ M


def opw_chain(
    params: OpwParameters, links: Sequence[str], joint_names: Sequence[str]
) -> tuple[ChainJoint, ...]:
    """The generated URDF joints ``base_link -> ... -> flange -> tool0`` of an OPW arm (module docstring).

    Args:
        params: OPW geometry and joint convention.
        links: the seven link names, root (``base_link``) first.
        joint_names: the six joint names.

    Returns:
        6 revolute joints (limits are the URDF writer's) then ``<last link>-flange`` and ``flange-tool0``.
    """
    p = params
    o = np.asarray(p.offsets, dtype=float)
    s = np.asarray(p.sign_corrections, dtype=float)
    # zero-pose orientations F_j of the OPW frames after joint j (t_j = -o_j at q = 0)
    F = [np.eye(3)]
    for j, rot in enumerate((rot_z, rot_y, rot_y, rot_z, rot_y, rot_z)):
        F.append(F[-1] @ rot(-o[j]))
    unit = [np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])]
    u = [unit[0], unit[1], unit[1], unit[0], unit[1], unit[0]]
    P1 = np.zeros(3)
    P2 = np.array([0.0, 0.0, p.c1]) + F[1] @ np.array([p.a1, p.b, 0.0])
    P3 = P2 + F[2] @ np.array([0.0, 0.0, p.c2])
    Pw = P3 + F[3] @ np.array([p.a2, 0.0, p.c3])
    steps = [P1, P2 - P1, P3 - P2, Pw - P3, np.zeros(3), np.zeros(3)]
    out: list[ChainJoint] = []
    for j in range(6):
        axis = s[j] * (F[j] @ u[j])
        axis = np.where(np.abs(axis) < 1e-15, 0.0, axis)
        out.append(
            ChainJoint(
                name=joint_names[j],
                type="revolute",
                parent=links[j],
                child=links[j + 1],
                xyz=_clean(steps[j]),
                rpy=(0.0, 0.0, 0.0),
                axis=_clean(axis),
            )
        )
    R_flange = F[6] @ rot_y(-_HALF_PI)  # flange x out of the flange = tool0 z (ROS-I)
    out.append(
        ChainJoint(
            name=f"{links[6]}-flange",
            type="fixed",
            parent=links[6],
            child="flange",
            xyz=_clean(F[6] @ np.array([0.0, 0.0, p.c4])),
            rpy=_clean(matrix_to_rpy(_snap(R_flange))),
        )
    )
    out.append(
        ChainJoint(
            name="flange-tool0",
            type="fixed",
            parent="flange",
            child="tool0",
            xyz=(0.0, 0.0, 0.0),
            rpy=(0.0, _HALF_PI, 0.0),
        )
    )
    return tuple(out)


def _snap(R: np.ndarray) -> np.ndarray:
    """Entries within 1e-15 of 0 or +-1 set exactly (axis-aligned zero poses give exact rpy)."""
    R = R.copy()
    R[np.abs(R) < 1e-15] = 0.0
    R[np.abs(np.abs(R) - 1.0) < 1e-15] = np.sign(R[np.abs(np.abs(R) - 1.0) < 1e-15])
    return R


def _clean(v) -> tuple[float, float, float]:
    """A 3-vector rounded to 1e-12 (m or rad): no rounding noise of cos(pi/2) in the URDF text."""
    a = np.round(np.asarray(v, dtype=float), 12) + 0.0  # + 0.0: no -0.0
    return (float(a[0]), float(a[1]), float(a[2]))


__all__ = [
    "FAMILIES",
    "ChainJoint",
    "base_to_tool0",
    "opw_chain",
    "parse_urdf_joints",
    "z_chain",
]
