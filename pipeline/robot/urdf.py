"""Generate a robot's URDF from its ``robot.yaml`` (the YAML is the source of truth).

Usage::

    python -m pipeline.robot.urdf robots/ur5/robot.yaml > robots/ur5/ur5.urdf
    python -m pipeline.robot.urdf --write robots/ur5/robot.yaml robots/ur5e/robot.yaml

Kinematic chain (identical to the official ROS 2 ``ur_description``, joint zeros included)::

    base_link --fixed Rz(pi)--> base                          (DH / IK frame)
    base_link --shoulder_pan  xyz (0 0 d1)  rpy (0 0 pi)  --> shoulder_link
              --shoulder_lift xyz (0 0 0)   rpy (pi/2 0 0) --> upper_arm_link
              --elbow         xyz (a2 0 0)                 --> forearm_link
              --wrist_1       xyz (a3 0 d4)                --> wrist_1_link
              --wrist_2       xyz (0 -d5 0) rpy (pi/2 0 0) --> wrist_2_link
              --wrist_3       xyz (0 d6 0)  rpy (pi/2 pi pi) --> wrist_3_link
              --fixed rpy (0 -pi/2 -pi/2) --> flange --fixed rpy (pi/2 0 pi/2) --> tool0

All joints rotate about their local z. ``base -> tool0`` equals the standard DH FK
(``alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]``) exactly (``wrist_3_link`` and ``tool0`` coincide).
ur_description's extra ``base_link_inertia`` link is folded into the shoulder_pan origin.

Collision (and visual) elements: URDF has no capsule element, so each capsule of ``robot.yaml`` is
written as a ``<cylinder>`` (segment between the two end points) plus two ``<sphere>`` caps; the union
is exactly the capsule, so pinocchio's URDF parser, Foxglove and :mod:`pipeline.robot.collision` (which builds
real coal capsules from the YAML) all see the same point set. Element names are
``<link>/<shape>[/cyl|/cap0|/cap1]``.

Inertials are approximate: the YAML mass of each link, centred at the midpoint of its first
primitive, with the inertia of a solid cylinder of that primitive's radius and length.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import RobotModelError
from pipeline.geometry.transforms import matrix_to_rpy
from pipeline.robot.description import LinkShape, RobotSpec, Tool, read_robot_spec
from pipeline.robot.kinematics import parse_urdf_joints

#: Name of the TCP frame that :func:`urdf_with_tool` adds (the point that sits on the joint).
TCP_LINK = "tcp"
#: Name of the cell frame that :func:`urdf_with_tool` adds above ``base_link``.
WORLD_LINK = "world"

_PI = "3.141592653589793"
_HALF_PI = "1.5707963267948966"


def _f(x: float) -> str:
    """Shortest round-trip float text (``repr``), with ``-0.0`` normalised to ``0.0``."""
    x = float(x)
    return repr(0.0 if x == 0.0 else x)


def _xyz(v) -> str:
    return " ".join(_f(x) for x in v)


def _origin(xyz, rpy) -> str:
    return f'<origin xyz="{_xyz(xyz)}" rpy="{_xyz(rpy)}"/>'


def _shape_elements(s: LinkShape, tag: str) -> list[str]:
    """URDF ``<visual>``/``<collision>`` elements for one primitive (capsule -> cylinder + 2 spheres)."""
    out: list[str] = []
    mat = '<material name="ur_grey"/>' if tag == "visual" else ""

    def el(name: str, T: np.ndarray, geom: str) -> str:
        rpy = matrix_to_rpy(T[:3, :3])
        return f'    <{tag} name="{name}">{_origin(T[:3, 3], rpy)}<geometry>{geom}</geometry>{mat}</{tag}>'

    if s.kind in ("capsule", "cylinder"):
        T = s.T_link_shape
        out.append(
            el(f"{s.full_name}/cyl", T, f'<cylinder radius="{_f(s.radius)}" length="{_f(s.length)}"/>')
        )
    if s.kind in ("capsule", "sphere"):
        ends = (s.p0, s.p1) if s.kind == "capsule" else (s.p0,)
        for k, p in enumerate(ends):
            T = np.eye(4)
            T[:3, 3] = p
            out.append(el(f"{s.full_name}/cap{k}", T, f'<sphere radius="{_f(s.radius)}"/>'))
    return out


def _inertial(mass: float, shapes: list[LinkShape]) -> str:
    if shapes:
        s = shapes[0]
        T = s.T_link_shape
        r, L = s.radius, s.length
    else:
        T, r, L = np.eye(4), 0.05, 0.0
    ixx = mass * (3.0 * r * r + L * L) / 12.0
    izz = mass * r * r / 2.0
    rpy = matrix_to_rpy(T[:3, :3])
    return (
        f'    <inertial>{_origin(T[:3, 3], rpy)}<mass value="{_f(mass)}"/>'
        f'<inertia ixx="{_f(ixx)}" ixy="0.0" ixz="0.0" iyy="{_f(ixx)}" iyz="0.0" izz="{_f(izz)}"/></inertial>'
    )


def _link_elements(spec: RobotSpec) -> list[str]:
    """``<link>`` elements of the robot's links: inertial, visual and collision (capsules as 3 elements)."""
    L: list[str] = []
    for link in spec.link_names:
        shapes = [s for s in spec.shapes if s.link == link]
        L.append(f'  <link name="{link}">')
        L.append(_inertial(spec.masses[link], shapes))
        for s in shapes:
            L += _shape_elements(s, "visual")
        for s in shapes:
            L += _shape_elements(s, "collision")
        L.append("  </link>")
    return L


def urdf_from_spec(spec: RobotSpec) -> str:
    """URDF text for a validated robot spec (deterministic: same spec, same bytes).

    Args:
        spec: the parsed ``robot.yaml`` (see :func:`pipeline.robot.description.read_robot_spec`).
    """
    if spec.family != "ur":
        return _urdf_from_chain(spec)
    dh = spec.dh
    joint_origins = [
        ("base_link", "shoulder_link", (0.0, 0.0, dh.d1), f"0.0 0.0 {_PI}"),
        ("shoulder_link", "upper_arm_link", (0.0, 0.0, 0.0), f"{_HALF_PI} 0.0 0.0"),
        ("upper_arm_link", "forearm_link", (dh.a2, 0.0, 0.0), "0.0 0.0 0.0"),
        ("forearm_link", "wrist_1_link", (dh.a3, 0.0, dh.d4), "0.0 0.0 0.0"),
        ("wrist_1_link", "wrist_2_link", (0.0, -dh.d5, 0.0), f"{_HALF_PI} 0.0 0.0"),
        ("wrist_2_link", "wrist_3_link", (0.0, dh.d6, 0.0), f"{_HALF_PI} {_PI} {_PI}"),
    ]
    cal = spec.calibration
    if cal is not None:
        # a robot file with a calibration (pipeline.robot.description.Calibration, the six joint
        # origins ur_calibration writes) gets those origins, as ur_description's ur_macro.xacro writes
        # them (xyz, URDF rpy verbatim), with its base_link -> base_link_inertia Rz(pi) folded into
        # the shoulder: Rz(pi) T(x, y, z, r, p, y) = T(-x, -y, z, r, p, y + pi) exactly. The DH then
        # only seeds the closed-form IK.
        P = [[float(v) for v in row] for row in cal.poses]
        P[0] = [-P[0][0], -P[0][1], P[0][2], P[0][3], P[0][4], P[0][5] + np.pi]
        joint_origins = [
            (parent, child, row[:3], _xyz(row[3:]))
            for (parent, child, _, _), row in zip(joint_origins, P, strict=True)
        ]
    L: list[str] = [
        '<?xml version="1.0"?>',
        f"<!-- GENERATED by pipeline/robot/urdf.py from the robot.yaml of '{spec.name}': do not edit. -->",
        "<!-- Units: m, rad, kg, s. Capsules are written as cylinder + two end spheres (same point set). -->",
        f'<robot name="{spec.name}">',
        '  <material name="ur_grey"><color rgba="0.7 0.7 0.7 1.0"/></material>',
    ]
    L += _link_elements(spec)
    for extra in ("base", "flange", "tool0"):
        L.append(f'  <link name="{extra}"/>')
    L.append(
        '  <joint name="base_link-base_fixed_joint" type="fixed">'
        '<parent link="base_link"/><child link="base"/>'
        f'<origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 {_PI}"/></joint>'
    )
    for j, (parent, child, xyz, rpy) in enumerate(joint_origins):
        L.append(
            f'  <joint name="{spec.joint_names[j]}" type="revolute">'
            f'<parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_xyz(xyz)}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{_f(spec.lower[j])}" upper="{_f(spec.upper[j])}" effort="{_f(spec.effort[j])}" '
            f'velocity="{_f(spec.vel[j])}"/></joint>'
        )
    L.append(
        '  <joint name="wrist_3-flange" type="fixed"><parent link="wrist_3_link"/><child link="flange"/>'
        f'<origin xyz="0.0 0.0 0.0" rpy="0.0 -{_HALF_PI} -{_HALF_PI}"/></joint>'
    )
    L.append(
        '  <joint name="flange-tool0" type="fixed"><parent link="flange"/><child link="tool0"/>'
        f'<origin xyz="0.0 0.0 0.0" rpy="{_HALF_PI} 0.0 {_HALF_PI}"/></joint>'
    )
    L.append("</robot>")
    return "\n".join(L) + "\n"


def _urdf_from_chain(spec: RobotSpec) -> str:
    """URDF text of an ``opw`` or ``numeric`` arm.

    Its chain (:attr:`RobotSpec.chain`) with the links' collision primitives, masses and the joint
    limits of the robot file.
    """
    moving = [j for j in spec.chain if j.moving]
    fixed_links = [j.child for j in spec.chain if not j.moving]
    kind = {"opw": "OPW parameters", "numeric": "URDF chain"}[spec.family]
    L: list[str] = [
        '<?xml version="1.0"?>',
        f"<!-- GENERATED by pipeline/robot/urdf.py from the robot.yaml of '{spec.name}' ({kind}): "
        "do not edit. -->",
        "<!-- Units: m, rad, kg, s. Capsules are written as cylinder + two end spheres (same point set). -->",
        f'<robot name="{spec.name}">',
        '  <material name="ur_grey"><color rgba="0.7 0.7 0.7 1.0"/></material>',
    ]
    L += _link_elements(spec)
    for extra in fixed_links:
        L.append(f'  <link name="{extra}"/>')
    for j in spec.chain:
        origin = _origin(j.xyz, j.rpy)
        head = (
            f'  <joint name="{j.name}" type="{j.type}"><parent link="{j.parent}"/><child link="{j.child}"/>'
        )
        if not j.moving:
            L.append(f"{head}{origin}</joint>")
            continue
        k = moving.index(j)
        L.append(
            f'{head}{origin}<axis xyz="{_xyz(j.axis)}"/>'
            f'<limit lower="{_f(spec.lower[k])}" upper="{_f(spec.upper[k])}" effort="{_f(spec.effort[k])}" '
            f'velocity="{_f(spec.vel[k])}"/></joint>'
        )
    L.append("</robot>")
    return "\n".join(L) + "\n"


def generate_urdf(robot_yaml_path: str | Path) -> str:
    """URDF text generated from a ``robot.yaml`` file.

    Raises:
        RobotModelError: the YAML is malformed (see :func:`pipeline.robot.description.read_robot_spec`).
    """
    return urdf_from_spec(read_robot_spec(robot_yaml_path))


def main(argv: list[str] | None = None) -> int:
    """CLI: print the URDF of one robot.yaml, or ``--write`` ``<name>.urdf`` next to each given YAML."""
    args = list(sys.argv[1:] if argv is None else argv)
    write = "--write" in args
    paths = [a for a in args if a != "--write"]
    if not paths or (not write and len(paths) != 1):
        usage = "usage: python -m pipeline.robot.urdf [--write] robots/<name>/robot.yaml [...]"
        print(usage, file=sys.stderr)
        return 2
    try:
        for p in paths:
            spec = read_robot_spec(p)
            text = urdf_from_spec(spec)
            if write:
                out = spec.path.parent / f"{spec.name}.urdf"
                out.write_text(text)
                print(f"wrote {out}", file=sys.stderr)
            else:
                sys.stdout.write(text)
    except RobotModelError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


# --------------------------------------------------------------------------------------------------
# the tool in the description, and the joint tree of any URDF text


def tool_link_name(tool: Tool, urdf: str) -> str:
    """The tool's link name: the tool's name if it is a plain identifier new to ``urdf``, else ``tool``."""
    name = tool.name
    taken = {n for j in urdf_joints(urdf) for n in (j.parent, j.child)}
    ok = name.replace("_", "a").isalnum() and name.isascii() and not name[:1].isdigit()
    return name if ok and name not in taken | {TCP_LINK, WORLD_LINK} else "tool"


def urdf_with_tool(urdf: str, tool: Tool) -> str:
    """The cell's description: the robot's URDF text with the world frame and the tool added (deterministic).

    Adds the link ``world`` (fixed joint ``world-base_link``, identity: the cell frame is
    ``base_link``), the link :func:`tool_link_name` on ``tool0`` (fixed, identity; its visual and
    collision elements are the tool file's shapes, capsules written as in the robot links) and the link
    ``tcp`` (fixed joint ``<tool>-tcp`` at ``T_tool0_tcp``; z out of the nozzle). The robot part is
    unchanged, so FK of every robot link is the same as with the robot's own URDF. This is what
    ``/robot_description`` carries, and /tf + /tf_static publish exactly its joints.

    Raises:
        RobotModelError: the URDF text has no ``</robot>`` end tag or no ``tool0`` link, or has a
            ``world`` link already.
    """
    end = urdf.rfind("</robot>")
    links = {j.child for j in urdf_joints(urdf)}
    if end < 0 or "tool0" not in links or WORLD_LINK in links:
        raise RobotModelError("robot description: no </robot> end tag or no tool0 link to mount the tool on")
    name = tool_link_name(tool, urdf)
    T = tool.T_tool0_tcp
    L = [
        f'  <link name="{WORLD_LINK}"/>',
        f'  <joint name="{WORLD_LINK}-base_link" type="fixed"><parent link="{WORLD_LINK}"/>'
        '<child link="base_link"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>',
        f"  <!-- tool '{tool.name}' ({tool.path.name}): {tool.description} -->",
        f'  <link name="{name}">',
    ]
    for tag in ("visual", "collision"):
        for sh in tool.shapes + tool.tip:  # the tip (nozzle end, wire) too: it is part of the torch
            L += _shape_elements(sh, tag)
    L += [
        "  </link>",
        f'  <link name="{TCP_LINK}"/>',
        f'  <joint name="tool0-{name}" type="fixed"><parent link="tool0"/><child link="{name}"/>'
        '<origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/></joint>',
        f'  <joint name="{name}-{TCP_LINK}" type="fixed"><parent link="{name}"/><child link="{TCP_LINK}"/>'
        f"{_origin(T[:3, 3], matrix_to_rpy(T[:3, :3]))}</joint>",
    ]
    return urdf[:end] + "\n".join(L) + "\n" + urdf[end:]


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF: ``T_parent_child = T_origin @ R(axis, q)`` (q = 0 for fixed joints).

    Attributes:
        name: joint name.
        type: ``revolute``, ``continuous``, ``prismatic`` or ``fixed`` (URDF types).
        parent: parent link.
        child: child link.
        T_origin: (4, 4) the joint origin in the parent link [m].
        axis: (3,) unit rotation axis in the joint frame.
    """

    name: str
    type: str
    parent: str
    child: str
    T_origin: np.ndarray
    axis: np.ndarray

    def T_parent_child(self, q: np.ndarray) -> np.ndarray:
        """(K, 4, 4) parent -> child poses for joint values q (K,) [rad] (revolute/continuous/fixed)."""
        q = np.atleast_1d(np.asarray(q, dtype=float))
        if self.type == "fixed":
            q = np.zeros_like(q)
        elif self.type not in ("revolute", "continuous"):
            raise RobotModelError(f"URDF joint {self.name}: type {self.type!r} is not supported for /tf")
        k = self.axis
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
        R = np.eye(3) + s * K + (1.0 - c) * (K @ K)  # Rodrigues
        out = np.repeat(np.eye(4)[None], q.shape[0], axis=0)
        out[:, :3, :3] = self.T_origin[:3, :3] @ R
        out[:, :3, 3] = self.T_origin[:3, 3]
        return out


def urdf_joints(urdf: str) -> tuple[UrdfJoint, ...]:
    """The joints of a URDF text, in document order (parsed with ``xml.etree``; no pinocchio).

    Raises:
        RobotModelError: the text is not XML or a joint lacks its parent or child.
    """
    return tuple(
        UrdfJoint(
            name=j.name,
            type=j.type,
            parent=j.parent,
            child=j.child,
            T_origin=j.T_origin,
            axis=np.array(j.axis),
        )
        for j in parse_urdf_joints(urdf)
    )


__all__ = [
    "TCP_LINK",
    "WORLD_LINK",
    "UrdfJoint",
    "generate_urdf",
    "main",
    "tool_link_name",
    "urdf_from_spec",
    "urdf_joints",
    "urdf_with_tool",
]


if __name__ == "__main__":
    raise SystemExit(main())
