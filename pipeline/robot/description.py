"""Robot and tool files: ``robot.yaml`` and tool YAML, validated into plain descriptions.

A robot lives in ``robots/<name>/robot.yaml`` (DH, joint limits, velocity/acceleration/jerk limits,
controller rate, home pose, collision primitives per link, disabled collision pairs); a tool in
``robots/tools/<name>.yaml`` (TCP pose in ``tool0``, collision primitives). This module reads and
validates them: pydantic models with unknown keys forbidden, then the semantic checks; every problem
is one :class:`~pipeline.errors.RobotModelError` line ``<file>: <key.path>: <problem> (valid: ...)
[line N]`` (the format of :mod:`pipeline.validation`, as for cell specs). It holds no kinematics
library objects (:mod:`pipeline.robot.model` adds pinocchio, :mod:`pipeline.robot.urdf` writes the
URDF).

The kinematic family (``kinematics: {type: ur | opw | numeric}``, default ``ur``) says where the chain
comes from: the ``dh`` (and ``calibration``) for ``ur``, OPW parameters for ``opw``, a URDF for
``numeric`` (:mod:`pipeline.robot.kinematics`). ``links`` names the seven links that carry masses and
collision primitives (UR arms: the ur_description names, the default; ``opw``: required, e.g. the
ROS-Industrial ``base_link, link_1 ... link_6``; ``numeric``: the URDF's).

Frames of a UR arm follow the official ``ur_description`` (ROS 2): ``base_link`` is the world-facing
mounting frame (= the seamplan world frame); ``base`` = ``base_link`` rotated by Rz(pi) is the frame of
the DH chain and of the closed-form IK; ``tool0`` sits at the flange with z out of the flange. For the
other families ``base`` is ``base_link`` itself and ``tool0`` is z out of the flange (ROS-Industrial).

Units: SI everywhere (m, rad, s, kg); YAML files declare ``units: {length: m, angle: rad, time: s}``.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import Field, ValidationInfo, field_validator

from pipeline.errors import RobotModelError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.transforms import make_T, pose_xyz_rpy, rot_z
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir
from pipeline.robot.chain import ORIGIN_NAMES, dh_joint_origins, origins_from_poses
from pipeline.robot.ik import UrDH
from pipeline.robot.kinematics import ChainJoint, base_to_tool0, opw_chain, parse_urdf_joints, z_chain
from pipeline.robot.opw import OpwParameters
from pipeline.validation import Reporter, StrictModel, keypath, read_yaml, validate

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
"""Joint order used everywhere (ur_description names)."""

LINK_NAMES: tuple[str, ...] = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
"""Bodies that may carry collision primitives, root first (``base_link`` is fixed to the world)."""

SI_UNITS = {"length": "m", "angle": "rad", "time": "s"}
"""The only units robot/tool YAML files may declare (no conversion happens here)."""

_DH_KEYS = ("d1", "a2", "a3", "d4", "d5", "d6")
_SHAPE_KINDS = ("capsule", "cylinder", "sphere")

ORIGIN_KEYS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")
"""Keys of one joint origin in a calibration (ur_description ``default_kinematics.yaml``) [m, rad]."""

CALIBRATION_MAX_OFFSET = 0.05
"""A calibrated joint origin may lie at most this far [m] from the one the DH gives."""
CALIBRATION_MAX_ANGLE = 0.1
"""A calibrated joint origin may be turned at most this far [rad] from the one the DH gives."""

T_BASE_LINK_BASE = readonly(make_T(rot_z(np.pi)))
"""``base`` in ``base_link``: Rz(pi) (ur_description ``base_link-base_fixed_joint``)."""

_IDENTITY = readonly(np.eye(4))


# --------------------------------------------------------------------------------------------------
# primitives


@dataclass(frozen=True, eq=False)
class LinkShape:
    """One collision primitive rigidly attached to a link (or to ``tool0`` for tools).

    A capsule/cylinder is the set of points within ``radius`` of the segment ``p0``-``p1`` (capsule)
    or the solid cylinder around that segment with flat ends (cylinder); a sphere has ``p0 == p1``.
    In a URDF a capsule is written as a cylinder plus two end spheres: that union is exactly the
    same point set, so every consumer (pinocchio's URDF parser, Foxglove, this module) sees the same
    geometry.

    Attributes:
        name: short name unique within its link (e.g. ``"tube"``).
        link: frame the primitive is expressed in (``"upper_arm_link"``, ``"tool0"``, ...).
        kind: ``capsule``, ``cylinder`` or ``sphere``.
        radius: radius [m].
        p0: first segment end (3,) [m] in the link frame.
        p1: second segment end (3,) [m] in the link frame.
    """

    name: str
    link: str
    kind: Literal["capsule", "cylinder", "sphere"]
    radius: float
    p0: np.ndarray
    p1: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", readonly(self.p0))
        object.__setattr__(self, "p1", readonly(self.p1))

    @property
    def full_name(self) -> str:
        """``"<link>/<name>"``: the name used in collision diagnostics."""
        return f"{self.link}/{self.name}"

    @property
    def length(self) -> float:
        """Segment length |p1 - p0| [m] (0 for a sphere)."""
        return float(np.linalg.norm(self.p1 - self.p0))

    @property
    def T_link_shape(self) -> np.ndarray:
        """Pose (4, 4) of the primitive's own frame in the link frame.

        Origin at the segment midpoint, z along p1 - p0 (identity rotation for a sphere).
        """
        c = 0.5 * (self.p0 + self.p1)
        d = self.p1 - self.p0
        n = np.linalg.norm(d)
        if n < 1e-12:
            return make_T(np.eye(3), c)
        z = d / n
        # smallest rotation taking e_z to z (Rodrigues); antiparallel: rotate pi about x
        v = np.cross([0.0, 0.0, 1.0], z)
        s, cth = np.linalg.norm(v), float(z[2])
        if s < 1e-12:
            R = np.eye(3) if cth > 0 else np.diag([1.0, -1.0, -1.0])
        else:
            K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
            R = np.eye(3) + K + K @ K * ((1.0 - cth) / s**2)
        return make_T(R, c)


# --------------------------------------------------------------------------------------------------
# file schema (pydantic, unknown keys are errors); semantic checks in the readers below


Fin = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Pos = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0)]
Vec3 = Annotated[list[Fin], Field(min_length=3, max_length=3)]
Vec6 = Annotated[list[Fin], Field(min_length=6, max_length=6)]
PosVec6 = Annotated[list[Pos], Field(min_length=6, max_length=6)]
Name = Annotated[str, Field(strict=True, min_length=1)]


class _UnitsM(StrictModel):
    """``units:`` must say SI; a key left out means its SI unit (nothing is ever converted)."""

    length: Literal["m"] = "m"
    angle: Literal["rad"] = "rad"
    time: Literal["s"] = "s"

    @field_validator("length", "angle", "time", mode="before")
    @classmethod
    def _si_only(cls, v: Any, info: ValidationInfo) -> Any:
        want = SI_UNITS[info.field_name]
        if v != want:
            raise ValueError(f"must be '{want}' (robot and tool files are SI only), got {v!r}")
        return v


class _ShapeM(StrictModel):
    """One collision primitive as written (``p1`` is not needed for a sphere)."""

    name: Name
    type: Literal[_SHAPE_KINDS]  # type: ignore[valid-type]
    radius: Pos
    p0: Vec3
    p1: Vec3 | None = None

    @field_validator("name")
    @classmethod
    def _no_slash(cls, v: str) -> str:
        if "/" in v:
            raise ValueError(f"must be a name without '/' (it becomes '<link>/<name>'), got {v!r}")
        return v


class _DhM(StrictModel):
    d1: Fin
    a2: Fin
    a3: Fin
    d4: Fin
    d5: Fin
    d6: Fin


class _JointsM(StrictModel):
    names: list[str]
    lower: Vec6
    upper: Vec6
    velocity: PosVec6
    acceleration: PosVec6
    jerk: PosVec6
    effort: Annotated[
        list[Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0)]],
        Field(min_length=6, max_length=6),
    ]


assert tuple(_DhM.model_fields) == _DH_KEYS


class _OriginM(StrictModel):
    """One joint origin of ur_description's ``default_kinematics.yaml``: position [m], URDF rpy [rad]."""

    x: Fin
    y: Fin
    z: Fin
    roll: Fin
    pitch: Fin
    yaw: Fin


class _KinematicsM(StrictModel):
    """The ``kinematics:`` block that ``ur_calibration`` writes (ur_description format)."""

    shoulder: _OriginM
    upper_arm: _OriginM
    forearm: _OriginM
    wrist_1: _OriginM
    wrist_2: _OriginM
    wrist_3: _OriginM
    hash: Name


class _CalibrationM(StrictModel):
    """``calibration:`` in a robot file: ``{file: <ur_calibration YAML>}`` or ``{kinematics: {...}}``."""

    file: Name | None = None
    kinematics: _KinematicsM | None = None


class _CalibrationFileM(StrictModel):
    """A calibration file as ``ur_calibration`` writes it (``target_filename``)."""

    kinematics: _KinematicsM


assert tuple(_KinematicsM.model_fields)[:6] == ORIGIN_NAMES
assert tuple(_OriginM.model_fields) == ORIGIN_KEYS


class _UrKinM(StrictModel):
    """``kinematics: {type: ur}``: the UR closed form from the top-level ``dh`` (the default)."""

    type: Literal["ur"]


class _OpwKinM(StrictModel):
    """``kinematics: {type: opw, ...}``: OPW geometry [m], joint convention ``t = q*sign - offset`` [rad]."""

    type: Literal["opw"]
    a1: Fin
    a2: Fin
    b: Fin
    c1: Fin
    c2: Fin
    c3: Fin
    c4: Fin
    offsets: Vec6 = [0.0] * 6
    sign_corrections: Annotated[list[Literal[1, -1]], Field(min_length=6, max_length=6)] = [1] * 6


class _UrdfJointM(StrictModel):
    """One joint of a numeric arm's chain, inline (what a plan record stores instead of the URDF file)."""

    name: Name
    type: Literal["revolute", "continuous", "fixed"]
    parent: Name
    child: Name
    xyz: Vec3
    rpy: Vec3
    axis: Vec3 = [1.0, 0.0, 0.0]


class _NumericKinM(StrictModel):
    """``kinematics: {type: numeric, urdf: FILE}`` (or the chain inline as ``joints``): any 6R arm."""

    type: Literal["numeric"]
    urdf: Name | None = None
    joints: list[_UrdfJointM] | None = None
    seeds: Annotated[int, Field(strict=True, ge=1, le=4096)] = 32


KinematicsM = Annotated[_UrKinM | _OpwKinM | _NumericKinM, Field(discriminator="type")]


class _RobotM(StrictModel):
    """A ``robot.yaml`` as written."""

    units: _UnitsM
    name: Name
    description: Annotated[str, Field(strict=True)] = ""
    kinematics: KinematicsM | None = None
    dh: _DhM | None = None
    links: Annotated[list[Name], Field(min_length=7, max_length=7)] | None = None
    joints: _JointsM
    controller_rate: Pos
    home: Vec6
    masses: dict[str, Pos]
    collision: dict[str, list[_ShapeM]] = {}
    disabled_collision_pairs: list[Annotated[list[Name], Field(min_length=2, max_length=2)]] = []
    calibration: _CalibrationM | None = None


class _TcpM(StrictModel):
    xyz: Vec3
    rpy: Vec3


class _ToolM(StrictModel):
    """A tool YAML as written."""

    units: _UnitsM
    name: Name
    description: Annotated[str, Field(strict=True)] = ""
    tcp: _TcpM
    collision: list[_ShapeM] | None = None
    tip: list[_ShapeM] | None = None


def _vec(v: Sequence[float]) -> np.ndarray:
    return readonly(np.array(v, dtype=float))


def _shapes(items: Sequence[_ShapeM], link: str, loc: tuple, rep: Reporter) -> list[LinkShape]:
    """Validated shapes -> :class:`LinkShape` (unique names, p0 != p1 for capsule/cylinder)."""
    out: list[LinkShape] = []
    names: set[str] = set()
    for i, s in enumerate(items):
        here = (*loc, i)
        if s.name in names:
            raise rep.error(
                (*here, "name"), f"duplicate shape name '{s.name}' in {keypath(loc)}", "unique names"
            )
        names.add(s.name)
        p0 = _vec(s.p0)
        if s.type == "sphere":
            if s.p1 is not None and np.linalg.norm(_vec(s.p1) - p0) > 1e-9:
                raise rep.error(
                    (*here, "p1"), "a sphere is centred at p0 and has no p1", "omit p1, or use type: capsule"
                )
            p1 = p0
        else:
            if s.p1 is None:
                raise rep.error((*here, "p1"), f"missing required key 'p1' (a {s.type} is the segment p0-p1)")
            p1 = _vec(s.p1)
            if np.linalg.norm(p1 - p0) < 1e-9:
                raise rep.error((*here, "p1"), f"a {s.type} needs p0 != p1 (use type: sphere for a ball)")
        out.append(LinkShape(name=s.name, link=link, kind=s.type, radius=s.radius, p0=p0, p1=p1))
    return out


# --------------------------------------------------------------------------------------------------
# calibration (ur_calibration / ur_description default_kinematics.yaml)


@dataclass(frozen=True, eq=False)
class Calibration:
    """A robot's kinematic calibration: the six joint origins as ``ur_calibration`` writes them.

    Format (ur_description ``config/<model>/default_kinematics.yaml``, read by ``urdf/ur_macro.xacro``
    as the ``origin`` of ``shoulder_pan_joint`` ... ``wrist_3_joint``; ``ur_calibration``'s
    ``calibration_correction`` writes the same block for a real arm)::

        kinematics:
          shoulder:  {x: 0, y: 0, z: 0.089159, roll: 0, pitch: 0, yaw: 0}
          upper_arm: {x: 0, y: 0, z: 0, roll: 1.570796327, pitch: 0, yaw: 0}
          ...
          wrist_3:   {x: 0, y: 0.0823, z: 0, roll: 1.570796327, pitch: 3.14159, yaw: 3.14159}
          hash: calib_209549117540498681

    ``shoulder`` is relative to ur_description's ``base_link_inertia`` (= seamplan's ``base``,
    ``base_link`` rotated by Rz(pi)); every other entry is relative to the previous link.

    Attributes:
        hash: the calibration's ``hash`` (ur_robot_driver compares it with the robot's own).
        poses: ``(x, y, z, roll, pitch, yaw)`` per joint origin (6, 6) [m, rad], in
            :data:`~pipeline.robot.chain.ORIGIN_NAMES` order, exactly as written.
        T_origins: the same origins as transforms (6, 4, 4) [m] (URDF rpy).
        source: the calibration file, or None when the robot file holds it inline.
    """

    hash: str
    poses: np.ndarray
    T_origins: np.ndarray
    source: Path | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", readonly(self.poses, float))
        object.__setattr__(self, "T_origins", readonly(self.T_origins, float))
        if self.poses.shape != (6, 6) or self.T_origins.shape != (6, 4, 4):
            raise RobotModelError(
                f"pipeline.robot.description.Calibration: poses (6, 6) and T_origins (6, 4, 4) expected, "
                f"got {self.poses.shape} and {self.T_origins.shape}"
            )

    def flow_yaml(self) -> str:
        """The calibration as one YAML flow mapping ``{kinematics: {...}}`` (floats round-trip exactly)."""
        rows = ", ".join(
            f"{name}: {{{', '.join(f'{k}: {float(v)!r}' for k, v in zip(ORIGIN_KEYS, row, strict=True))}}}"
            for name, row in zip(ORIGIN_NAMES, self.poses, strict=True)
        )
        return f"{{kinematics: {{{rows}, hash: {json.dumps(self.hash)}}}}}"


def _last_end(node: yaml.Node) -> int:
    """Character index just past the last content of a YAML node (its deepest last child)."""
    while isinstance(node, yaml.MappingNode | yaml.SequenceNode) and node.value and not node.flow_style:
        last = node.value[-1]
        node = last[1] if isinstance(node, yaml.MappingNode) else last
    return node.end_mark.index


def _beside(rep: Reporter, name: str, loc: tuple, what: str, valid: str) -> Path:
    """A file a robot file names (absolute, or relative to the robot file), which must exist."""
    path = Path(name).expanduser()
    path = path if path.is_absolute() else rep.source.parent / path
    if not path.is_file():
        raise rep.error(loc, f"{what} not found: {path}", valid)
    return path


def _calibration(m: _RobotM, dh: UrDH, rep: Reporter) -> Calibration | None:
    """The robot file's ``calibration:`` (inline, or the file it names), validated against the DH."""
    c = m.calibration
    if c is None:
        return None
    if (c.file is None) == (c.kinematics is None):
        raise rep.error(
            ("calibration",),
            "give exactly one of 'file' (a ur_calibration YAML, relative to the robot file) or "
            "'kinematics' (the same block inline)",
            "file, kinematics",
        )
    where, crep, source = ("calibration", "kinematics"), rep, None
    kin = c.kinematics
    if c.file is not None:
        path = _beside(
            rep, c.file, ("calibration", "file"), "calibration file",
            "a ur_calibration YAML (its target_filename), relative to the robot file",
        )  # fmt: skip
        data, crep = read_yaml(path, RobotModelError, "calibration file")
        kin = validate(_CalibrationFileM, data, crep, "calibration file").kinematics
        where, source = ("kinematics",), crep.source
    assert kin is not None
    poses = np.array([[getattr(getattr(kin, n), k) for k in ORIGIN_KEYS] for n in ORIGIN_NAMES], dtype=float)
    T = origins_from_poses(poses)
    T_nom = dh_joint_origins(dh)
    for j, name in enumerate(ORIGIN_NAMES):
        dist = float(np.linalg.norm(T[j, :3, 3] - T_nom[j, :3, 3]))
        R = T_nom[j, :3, :3].T @ T[j, :3, :3]
        ang = float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))
        if dist > CALIBRATION_MAX_OFFSET or ang > CALIBRATION_MAX_ANGLE:
            raise crep.error(
                (*where, name),
                f"{dist * 1e3:.1f} mm and {ang:.3f} rad from the origin the robot file's dh gives "
                f"(a calibration of another robot model?)",
                f"within {CALIBRATION_MAX_OFFSET * 1e3:.0f} mm and {CALIBRATION_MAX_ANGLE} rad of it",
            )
    return Calibration(hash=kin.hash, poses=poses, T_origins=T, source=source)


def _replace_top_value(text: str, rep: Reporter, key: str, flow: str) -> str:
    """The robot file's text with the value of top-level ``key`` replaced by the flow YAML ``flow``."""
    root = rep.root
    assert isinstance(root, yaml.MappingNode)
    node = next(v for k, v in root.value if getattr(k, "value", None) == key)
    return text[: node.start_mark.index] + flow + text[_last_end(node) :]


def _standalone_text(text: str, rep: Reporter, cal: Calibration | None) -> str:
    """The robot file's text with a calibration ``file:`` replaced by the calibration itself, inline."""
    if cal is None or cal.source is None:
        return text
    return _replace_top_value(text, rep, "calibration", cal.flow_yaml())


def _inline_chain(text: str, rep: Reporter, chain: Sequence[ChainJoint], seeds: int) -> str:
    """The robot file's text with a numeric arm's ``urdf:`` replaced by its chain inline (``joints``)."""
    rows = [
        json.dumps(
            {
                "name": j.name,
                "type": j.type,
                "parent": j.parent,
                "child": j.child,
                "xyz": list(j.xyz),
                "rpy": list(j.rpy),
                "axis": list(j.axis),
            }
        )
        for j in chain
    ]
    flow = f'{{"type": "numeric", "seeds": {seeds}, "joints": [{", ".join(rows)}]}}'
    return _replace_top_value(text, rep, "kinematics", flow)


# --------------------------------------------------------------------------------------------------
# robot


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """Everything a ``robot.yaml`` says, validated (no kinematics library objects).

    Attributes:
        name: robot name (folder name under ``robots/``).
        path: the ``robot.yaml`` file it was read from.
        description: one-line human description.
        dh: DH lengths [m] (standard DH, ``base`` to ``tool0``); None unless the family is ``ur``.
        joint_names: the 6 joint names, in order.
        lower: lower position limits (6,) [rad].
        upper: upper position limits (6,) [rad].
        vel: velocity limits (6,) [rad/s].
        acc: acceleration limits (6,) [rad/s^2].
        jerk: jerk limits (6,) [rad/s^3].
        effort: torque limits (6,) [N m] (URDF only; 0 = not published, as ROS-Industrial URDFs write it).
        controller_rate: controller sampling rate [Hz].
        home: home configuration (6,) [rad].
        masses: link masses [kg] by link name (URDF inertials).
        shapes: collision primitives of the links (link frames of the URDF).
        disabled_pairs: link pairs never checked for self-collision (adjacent or provably apart).
        calibration: the robot's kinematic calibration (``calibration:`` key), or None.
        joint_origins: the joint origins ``O_j`` (6, 4, 4) [m] of the kinematic chain in ``base`` /
            the parent links: the calibration's when there is one, else the DH's
            (:func:`pipeline.robot.chain.dh_joint_origins`). FK, Jacobians, the URDF and the IK
            refinement use these.
        text: the robot file's text, self-contained (a calibration ``file:`` or a numeric arm's
            ``urdf:`` inlined): what a plan record stores.
        family: the kinematic family, ``"ur"``, ``"opw"`` or ``"numeric"``
            (:mod:`pipeline.robot.kinematics`).
        opw: the OPW parameters (family ``opw``), else None.
        chain: the URDF joints ``base_link -> tool0`` (families ``opw`` and ``numeric``; () for ``ur``,
            whose URDF follows from the DH).
        link_names: the 7 links that carry collision primitives and masses, root (``base_link``) first.
        T_chain_tool0: fixed pose (4, 4) of ``tool0`` in the frame of the last joint origin
            (:func:`pipeline.robot.kinematics.z_chain`); identity for ``ur``.
        numeric_seeds: multi-start seeds per pose of the numeric IK (family ``numeric``).
    """

    name: str
    path: Path
    description: str
    dh: UrDH | None
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    effort: np.ndarray
    controller_rate: float
    home: np.ndarray
    masses: Mapping[str, float]
    shapes: tuple[LinkShape, ...]
    disabled_pairs: tuple[tuple[str, str], ...]
    calibration: Calibration | None = None
    joint_origins: np.ndarray | None = None
    text: str = ""
    family: str = "ur"
    opw: OpwParameters | None = None
    chain: tuple[ChainJoint, ...] = ()
    link_names: tuple[str, ...] = LINK_NAMES
    T_chain_tool0: np.ndarray | None = None
    numeric_seeds: int = 32

    def __post_init__(self) -> None:
        Org = self.joint_origins
        if Org is None:
            cal = self.calibration
            if cal is None and self.dh is None:
                raise RobotModelError(f"{self.path}: joint_origins are needed without a DH")
            Org = cal.T_origins if cal is not None else dh_joint_origins(self.dh)
        Org = readonly(Org, float)
        if Org.shape != (6, 4, 4):
            raise RobotModelError(f"{self.path}: joint_origins must be (6, 4, 4), got {Org.shape}")
        object.__setattr__(self, "joint_origins", Org)
        tail = np.eye(4) if self.T_chain_tool0 is None else self.T_chain_tool0
        object.__setattr__(self, "T_chain_tool0", readonly(tail, float))
        object.__setattr__(self, "chain", tuple(self.chain))
        object.__setattr__(self, "link_names", tuple(self.link_names))

    @property
    def T_base_link_base(self) -> np.ndarray:
        """Pose (4, 4) of ``base``, the IK frame, in ``base_link`` (read-only).

        Rz(pi) for ``ur`` (ur_description), the identity for the other families.
        """
        return T_BASE_LINK_BASE if self.family == "ur" else _IDENTITY

    @property
    def T_world_base(self) -> np.ndarray:
        """Same as :attr:`T_base_link_base` (the world frame is ``base_link``)."""
        return self.T_base_link_base

    @property
    def flange_link(self) -> str:
        """The last link (the tool is bolted to it): ``wrist_3_link`` for a UR arm."""
        return self.link_names[-1]

    @property
    def reach(self) -> float:
        """Distance [m] from the joint-2 centre to ``tool0`` with the arm stretched (an upper bound)."""
        links = [self.joint_origins[j, :3, 3] for j in range(2, 6)] + [self.T_chain_tool0[:3, 3]]
        return float(sum(np.linalg.norm(v) for v in links))


def _family(
    m: _RobotM, rep: Reporter
) -> tuple[str, UrDH | None, OpwParameters | None, tuple[ChainJoint, ...]]:
    """The kinematic family: ``(type, dh, opw, chain)``; no chain for ``ur`` (its URDF is the DH's)."""
    kin = m.kinematics if m.kinematics is not None else _UrKinM(type="ur")
    if kin.type != "ur":
        for key in ("dh", "calibration"):
            if getattr(m, key) is not None:
                raise rep.error(
                    (key,),
                    f"only for kinematics type 'ur' (this robot file says '{kin.type}')",
                    f"remove '{key}', or kinematics: {{type: ur}}",
                )
    if kin.type == "ur":
        if m.dh is None:
            raise rep.error(
                ("dh",), "missing required key 'dh' (kinematics type 'ur' is the UR DH closed form)"
            )
        for k in ("a2", "a3"):
            if getattr(m.dh, k) == 0.0:
                raise rep.error(("dh", k), "must be non-zero [m] (the closed-form IK divides by it)")
        try:
            return "ur", UrDH(**m.dh.model_dump()), None, ()
        except RobotModelError as err:
            raise rep.error(("dh",), str(err)) from None
    links = tuple(m.links) if m.links is not None else None
    if kin.type == "opw":
        if links is None:
            raise rep.error(("links",), "missing required key 'links' (the 7 link names, base_link first)")
        try:
            opw = OpwParameters(**kin.model_dump(exclude={"type"}))  # lists become float tuples
        except ValueError as err:
            raise rep.error(("kinematics",), str(err)) from None
        for k in ("c2", "c3"):
            if getattr(opw, k) <= 0.0:
                raise rep.error(("kinematics", k), "must be > 0 [m] (upper arm / forearm length)")
        return "opw", None, opw, opw_chain(opw, links, tuple(m.joints.names))
    # numeric: the chain of a URDF file, or inline
    assert isinstance(kin, _NumericKinM)
    if (kin.urdf is None) == (kin.joints is None):
        raise rep.error(
            ("kinematics",),
            "give exactly one of 'urdf' (a URDF file, relative to the robot file) or 'joints' (the chain "
            "inline)",
            "urdf, joints",
        )
    if kin.urdf is not None:
        path = _beside(
            rep, kin.urdf, ("kinematics", "urdf"), "URDF file", "a URDF file, relative to the robot file"
        )
        try:
            joints = parse_urdf_joints(path.read_text(encoding="utf-8"), str(path))
            chain = base_to_tool0(joints, str(path))
        except (RobotModelError, OSError, UnicodeDecodeError) as err:
            raise rep.error(("kinematics", "urdf"), str(err)) from None
    else:
        joints = tuple(
            ChainJoint(j.name, j.type, j.parent, j.child, tuple(j.xyz), tuple(j.rpy), tuple(j.axis))  # type: ignore[arg-type]
            for j in kin.joints or ()
        )
        try:
            chain = base_to_tool0(joints, f"{rep.source}: kinematics.joints")
        except RobotModelError as err:
            raise rep.error(("kinematics", "joints"), str(err)) from None
    moving = [j for j in chain if j.moving]
    chain_links = (moving[0].parent, *(j.child for j in moving))
    if links is not None and links != chain_links:
        raise rep.error(
            ("links",), f"must be the URDF's links of the 6 joints, got {list(links)}", ", ".join(chain_links)
        )
    names = tuple(j.name for j in moving)
    if tuple(m.joints.names) != names:
        raise rep.error(
            ("joints", "names"),
            f"must be the URDF's 6 joint names in chain order, got {m.joints.names}",
            ", ".join(names),
        )
    return "numeric", None, None, chain


def _link_keys(
    keys: Sequence[str], links: Sequence[str], loc: tuple, rep: Reporter, *, required: bool
) -> None:
    """Every key a link name (``did you mean``), and with ``required`` every link present."""
    for k in keys:
        if k not in links:
            close = difflib.get_close_matches(k, list(links), n=1, cutoff=0.6)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise rep.error((*loc, k), f"unknown key '{k}'{hint}", ", ".join(links))
    if required:
        for k in links:
            if k not in keys:
                raise rep.error((*loc, k), f"missing required key '{k}'", ", ".join(links))


def read_robot_spec(path: str | Path, *, text: str | None = None) -> RobotSpec:
    """Read and validate a ``robot.yaml``.

    Args:
        path: path of the ``robot.yaml`` file.
        text: the file's content, if it comes from elsewhere (a plan file); ``path`` then only names it.

    Raises:
        RobotModelError: the file is unreadable, a key is unknown, missing, malformed or inconsistent.
            One line: ``<file>: <key.path>: <problem> (valid: ...) [line N]``.
    """
    data, rep = read_yaml(path, RobotModelError, "robot file", text=text)
    m: _RobotM = validate(_RobotM, data, rep, "robot file")
    family, dh, opw, chain = _family(m, rep)

    if family == "ur":
        if tuple(m.joints.names) != JOINT_NAMES:
            raise rep.error(
                ("joints", "names"),
                f"must be the {len(JOINT_NAMES)} joint names in this order, got {m.joints.names}",
                ", ".join(JOINT_NAMES),
            )
        if m.links is not None and tuple(m.links) != LINK_NAMES:
            raise rep.error(
                ("links",), f"a UR arm has the ur_description links, got {m.links}", ", ".join(LINK_NAMES)
            )
        links = LINK_NAMES
    else:
        moving = [j for j in chain if j.moving]
        links = (moving[0].parent, *(j.child for j in moving))
    names = tuple(m.joints.names)
    if len(names) != 6 or len(set(names)) != 6:
        raise rep.error(("joints", "names"), f"must be 6 distinct joint names, got {m.joints.names}")
    if len(set(links)) != 7 or links[0] != "base_link" or {"tool0", "flange"} & set(links):
        raise rep.error(
            ("links",),
            f"must be 7 distinct link names starting with base_link (tool0 and flange are generated), got "
            f"{list(links)}",
        )

    lower, upper = _vec(m.joints.lower), _vec(m.joints.upper)
    for j in np.flatnonzero(lower > upper):
        raise rep.error(
            ("joints", "lower", int(j)),
            f"{lower[j]} > joints.upper[{j}] ({upper[j]}) for {names[j]}",
        )
    home = _vec(m.home)
    for j in np.flatnonzero((home < lower) | (home > upper)):
        raise rep.error(
            ("home", int(j)),
            f"{home[j]} is outside joints.lower/upper [{lower[j]}, {upper[j]}] for {names[j]}",
        )

    _link_keys(list(m.masses), links, ("masses",), rep, required=True)
    _link_keys(list(m.collision), links, ("collision",), rep, required=False)
    shapes: list[LinkShape] = []
    for link in links:
        shapes += _shapes(m.collision.get(link, []), link, ("collision", link), rep)

    pairs: list[tuple[str, str]] = []
    for i, (a, b) in enumerate(m.disabled_collision_pairs):
        for k, ln in enumerate((a, b)):
            if ln not in links:
                raise rep.error(("disabled_collision_pairs", i, k), f"unknown link '{ln}'", ", ".join(links))
        if a == b:
            raise rep.error(
                ("disabled_collision_pairs", i),
                f"a pair needs two different links, got [{a}, {b}]",
                ", ".join(links),
            )
        pairs.append((a, b))

    cal = _calibration(m, dh, rep) if dh is not None else None
    if text is None:  # read_yaml read it: a regular UTF-8 file (kept for the plan record)
        text = rep.source.read_text(encoding="utf-8")
    text = _standalone_text(text, rep, cal)
    seeds = 32
    if family == "numeric":
        assert isinstance(m.kinematics, _NumericKinM)
        seeds = m.kinematics.seeds
        if m.kinematics.urdf is not None:
            text = _inline_chain(text, rep, chain, seeds)
    joint_origins, tail = (None, None) if family == "ur" else z_chain(chain)
    return RobotSpec(
        name=m.name,
        path=rep.source,
        description=m.description,
        dh=dh,
        joint_names=names,
        lower=lower,
        upper=upper,
        vel=_vec(m.joints.velocity),
        acc=_vec(m.joints.acceleration),
        jerk=_vec(m.joints.jerk),
        effort=_vec(m.joints.effort),
        controller_rate=m.controller_rate,
        home=home,
        masses={link: m.masses[link] for link in links},
        shapes=tuple(shapes),
        disabled_pairs=tuple(pairs),
        calibration=cal,
        joint_origins=joint_origins,
        text=text,
        family=family,
        opw=opw,
        chain=chain,
        link_names=links,
        T_chain_tool0=tail,
        numeric_seeds=seeds,
    )


def resolve_model_file(name_or_path: str | Path, kind: str) -> Path:
    """The YAML file behind a robot or tool name/path, exactly as the loaders find it.

    Args:
        name_or_path: a bundled name (``"ur5"``, ``"torch22"``), a YAML path or (robots) a folder.
        kind: ``"robot"`` or ``"tool"``.

    Raises:
        RobotModelError: unknown name (lists the bundled ones) or missing file.
    """
    s = str(name_or_path)
    p = Path(s)
    if kind == "robot":
        if p.suffix in (".yaml", ".yml") or p.is_file():
            if not p.is_file():
                raise RobotModelError(
                    f"{p}: robot file not found; bundled robots: {', '.join(list_robots())}"
                )
            return p
        if p.is_dir() and (p / "robot.yaml").is_file():
            return p / "robot.yaml"
        cand = robots_dir() / s / "robot.yaml"
        if "/" not in s and cand.is_file():
            return cand
        raise RobotModelError(
            f"robot '{s}': unknown robot; valid: {', '.join(list_robots())} (or a robot.yaml path)"
        )
    if p.suffix in (".yaml", ".yml") or p.is_file():
        if not p.is_file():
            raise RobotModelError(f"{p}: tool file not found; bundled tools: {', '.join(list_tools())}")
        return p
    cand = tools_dir() / f"{s}.yaml"
    if "/" not in s and cand.is_file():
        return cand
    raise RobotModelError(
        f"tool '{s}': unknown tool; valid: {', '.join(list_tools())} (or a tool .yaml path)"
    )


# --------------------------------------------------------------------------------------------------
# tools


@dataclass(frozen=True, eq=False)
class Tool:
    """An end effector rigidly mounted on ``tool0``.

    Attributes:
        name: tool name (file stem under ``robots/tools/``).
        path: the YAML file it was read from.
        description: one-line human description.
        T_tool0_tcp: pose of the TCP in ``tool0`` (4, 4) [m], read-only.
        shapes: collision primitives in the ``tool0`` frame (``link == "tool0"``), checked on every
            motion (welding included).
        tip: primitives in the ``tool0`` frame of the part that may touch the work while welding (a
            torch's nozzle end and wire stick-out), checked on every motion off the seam except the
            straight lift-off and landing along the tool axis; () if the tool file has no ``tip:``.
    """

    name: str
    path: Path
    description: str
    T_tool0_tcp: np.ndarray
    shapes: tuple[LinkShape, ...] = ()
    tip: tuple[LinkShape, ...] = ()

    def __post_init__(self) -> None:
        T = readonly(self.T_tool0_tcp, float)
        if T.shape != (4, 4):
            raise RobotModelError(f"{self.path}: T_tool0_tcp must be (4, 4), got {T.shape}")
        object.__setattr__(self, "T_tool0_tcp", T)
        object.__setattr__(self, "shapes", tuple(self.shapes))
        object.__setattr__(self, "tip", tuple(self.tip))


def load_tool(name_or_path: str | Path, *, text: str | None = None) -> Tool:
    """Load a tool by bundled name (``"torch22"``, ``"flange"``) or by the path of its YAML file.

    With ``text`` (the YAML content, e.g. from a plan file) nothing is looked up: ``name_or_path``
    only names it.

    YAML keys: ``units``, ``name``, ``description`` (optional), ``tcp: {xyz: [m], rpy: [rad]}`` (URDF
    rpy, the pose of the TCP in ``tool0``), ``collision: [shapes in tool0]`` (optional; same shape
    format as robot links), ``tip: [shapes in tool0]`` (optional, same format: the part that touches
    the work while welding, checked only in the air; see :attr:`Tool.tip`). Any other key is an error.

    Raises:
        RobotModelError: unknown name (lists the bundled tools) or malformed file (one line naming the
            file, the key path and the line).
    """
    path = Path(name_or_path) if text is not None else resolve_model_file(name_or_path, "tool")
    data, rep = read_yaml(path, RobotModelError, "tool file", text=text)
    m: _ToolM = validate(_ToolM, data, rep, "tool file")
    shapes = _shapes(m.collision or [], "tool0", ("collision",), rep)
    tip = _shapes(m.tip or [], "tool0", ("tip",), rep)
    return Tool(
        name=m.name,
        path=rep.source,
        description=m.description,
        T_tool0_tcp=pose_xyz_rpy(_vec(m.tcp.xyz), _vec(m.tcp.rpy)),
        shapes=tuple(shapes),
        tip=tuple(tip),
    )


def robot_pairs(spec: RobotSpec) -> list[tuple[str, str]]:
    """Link pairs checked for self-collision: all pairs of links with shapes, minus disabled ones."""
    links = [ln for ln in spec.link_names if any(s.link == ln for s in spec.shapes)]
    off = {frozenset(p) for p in spec.disabled_pairs}
    return [(a, b) for i, a in enumerate(links) for b in links[i + 1 :] if frozenset((a, b)) not in off]


__all__: Sequence[str] = (
    "CALIBRATION_MAX_ANGLE",
    "CALIBRATION_MAX_OFFSET",
    "JOINT_NAMES",
    "LINK_NAMES",
    "ORIGIN_KEYS",
    "SI_UNITS",
    "T_BASE_LINK_BASE",
    "Calibration",
    "LinkShape",
    "RobotSpec",
    "Tool",
    "load_tool",
    "read_robot_spec",
    "resolve_model_file",
    "robot_pairs",
)
