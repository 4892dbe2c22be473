"""Robot and tool files: ``robot.yaml`` and tool YAML, validated into plain descriptions.

A robot lives in ``robots/<name>/robot.yaml`` (DH, joint limits, velocity/acceleration/jerk limits,
controller rate, home pose, collision primitives per link, disabled collision pairs); a tool in
``robots/tools/<name>.yaml`` (TCP pose in ``tool0``, collision primitives). This module reads and
validates them; it holds no kinematics library objects (:mod:`pipeline.robot.model` adds pinocchio,
:mod:`pipeline.robot.urdf` writes the URDF).

Frames follow the official ``ur_description`` (ROS 2): ``base_link`` is the world-facing mounting
frame (= the seamplan world frame); ``base`` = ``base_link`` rotated by Rz(pi) is the frame of the
DH chain and of the closed-form IK; ``tool0`` sits at the flange with z out of the flange.

Units: SI everywhere (m, rad, s, kg); YAML files declare ``units: {length: m, angle: rad, time: s}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from pipeline.errors import RobotModelError
from pipeline.geometry.arrays import readonly
from pipeline.geometry.transforms import make_T, pose_xyz_rpy, rot_z
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir
from pipeline.robot.ik import UrDH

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

T_BASE_LINK_BASE = make_T(rot_z(np.pi))
"""``base`` in ``base_link``: Rz(pi) (ur_description ``base_link-base_fixed_joint``)."""
T_BASE_LINK_BASE.setflags(write=False)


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
# YAML parsing helpers (every error names file and key path)


def _num(v: Any, where: str, src: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise RobotModelError(f"{src}: field '{where}' must be a number, got {v!r}")
    fv = float(v)
    if not np.isfinite(fv):
        raise RobotModelError(f"{src}: field '{where}' must be finite, got {v!r}")
    if positive and fv <= 0.0:
        raise RobotModelError(f"{src}: field '{where}' must be > 0, got {v!r}")
    if nonneg and fv < 0.0:
        raise RobotModelError(f"{src}: field '{where}' must be >= 0, got {v!r}")
    return fv


def _vec(v: Any, n: int, where: str, src: str, *, positive: bool = False) -> np.ndarray:
    if not isinstance(v, list | tuple) or len(v) != n:
        got = f"{len(v)} values" if isinstance(v, list | tuple) else repr(v)
        raise RobotModelError(f"{src}: field '{where}' must be a list of {n} numbers, got {got}")
    return readonly([_num(x, f"{where}[{i}]", src, positive=positive) for i, x in enumerate(v)])


def _get(m: Mapping, key: str, where: str, src: str) -> Any:
    if not isinstance(m, Mapping):
        raise RobotModelError(f"{src}: field '{where}' must be a mapping, got {type(m).__name__}")
    if key not in m:
        path = f"{where}.{key}" if where else key
        raise RobotModelError(f"{src}: missing field '{path}'")
    return m[key]


def _read_yaml(path: Path) -> dict:
    try:
        text = path.read_text()
    except OSError as err:
        raise RobotModelError(f"{path}: cannot read file ({err.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = " ".join(str(err).split())
        raise RobotModelError(f"{path}: not valid YAML ({msg})") from None
    if not isinstance(data, dict):
        raise RobotModelError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def _check_units(data: Mapping, src: str) -> None:
    units = _get(data, "units", "", src)
    if not isinstance(units, Mapping):
        raise RobotModelError(f"{src}: field 'units' must be a mapping like {SI_UNITS}")
    for k, v in units.items():
        if k not in SI_UNITS:
            raise RobotModelError(f"{src}: unknown key 'units.{k}'; valid: {', '.join(SI_UNITS)}")
        if v != SI_UNITS[k]:
            raise RobotModelError(f"{src}: field 'units.{k}' must be '{SI_UNITS[k]}' (SI only), got {v!r}")


def _parse_shapes(items: Any, link: str, where: str, src: str) -> list[LinkShape]:
    if not isinstance(items, list):
        raise RobotModelError(f"{src}: field '{where}' must be a list of shapes")
    out: list[LinkShape] = []
    names: set[str] = set()
    for i, it in enumerate(items):
        w = f"{where}[{i}]"
        if not isinstance(it, Mapping):
            raise RobotModelError(f"{src}: field '{w}' must be a mapping (name, type, radius, p0, p1)")
        name = _get(it, "name", w, src)
        if not isinstance(name, str) or not name or "/" in name:
            raise RobotModelError(f"{src}: field '{w}.name' must be a non-empty string without '/'")
        if name in names:
            raise RobotModelError(f"{src}: field '{w}.name' duplicates shape name '{name}' in '{where}'")
        names.add(name)
        kind = _get(it, "type", w, src)
        if kind not in _SHAPE_KINDS:
            raise RobotModelError(f"{src}: field '{w}.type' is {kind!r}; valid: {', '.join(_SHAPE_KINDS)}")
        r = _num(_get(it, "radius", w, src), f"{w}.radius", src, positive=True)
        p0 = _vec(_get(it, "p0", w, src), 3, f"{w}.p0", src)
        if kind == "sphere":
            p1 = p0
        else:
            p1 = _vec(_get(it, "p1", w, src), 3, f"{w}.p1", src)
            if np.linalg.norm(p1 - p0) < 1e-9:
                raise RobotModelError(f"{src}: field '{w}': {kind} needs p0 != p1 (use type: sphere)")
        out.append(LinkShape(name=name, link=link, kind=kind, radius=r, p0=p0, p1=p1))
    return out


# --------------------------------------------------------------------------------------------------
# robot


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """Everything a ``robot.yaml`` says, validated (no kinematics library objects).

    Attributes:
        name: robot name (folder name under ``robots/``).
        path: the ``robot.yaml`` file it was read from.
        description: one-line human description.
        dh: DH lengths [m] (standard DH, ``base`` to ``tool0``).
        joint_names: the 6 joint names, in order.
        lower: lower position limits (6,) [rad].
        upper: upper position limits (6,) [rad].
        vel: velocity limits (6,) [rad/s].
        acc: acceleration limits (6,) [rad/s^2].
        jerk: jerk limits (6,) [rad/s^3].
        effort: torque limits (6,) [N m] (URDF only).
        controller_rate: controller sampling rate [Hz].
        home: home configuration (6,) [rad].
        masses: link masses [kg] by link name (URDF inertials).
        shapes: collision primitives of the links (link frames of the URDF).
        disabled_pairs: link pairs never checked for self-collision (adjacent or provably apart).
    """

    name: str
    path: Path
    description: str
    dh: UrDH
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

    @property
    def T_base_link_base(self) -> np.ndarray:
        """Pose of ``base`` in ``base_link`` (4, 4): Rz(pi), read-only."""
        return T_BASE_LINK_BASE

    @property
    def T_world_base(self) -> np.ndarray:
        """Same as :attr:`T_base_link_base` (the world frame is ``base_link``)."""
        return T_BASE_LINK_BASE


def read_robot_spec(path: str | Path) -> RobotSpec:
    """Read and validate a ``robot.yaml``.

    Args:
        path: path of the ``robot.yaml`` file.

    Raises:
        RobotModelError: the file is unreadable or a field is missing, malformed or inconsistent
            (the message names the file and the field).
    """
    path = Path(path)
    src = str(path)
    d = _read_yaml(path)
    _check_units(d, src)
    name = _get(d, "name", "", src)
    if not isinstance(name, str) or not name:
        raise RobotModelError(f"{src}: field 'name' must be a non-empty string")
    desc = d.get("description", "")
    dh_raw = _get(d, "dh", "", src)
    if not isinstance(dh_raw, Mapping):
        raise RobotModelError(f"{src}: field 'dh' must be a mapping with keys {', '.join(_DH_KEYS)}")
    for k in _DH_KEYS:
        _num(_get(dh_raw, k, "dh", src), f"dh.{k}", src)
    dh = UrDH.from_mapping(dh_raw, source=f"{src}: field 'dh'")

    joints = _get(d, "joints", "", src)
    jn = _get(joints, "names", "joints", src)
    if not isinstance(jn, list) or tuple(jn) != JOINT_NAMES:
        raise RobotModelError(f"{src}: field 'joints.names' must be {list(JOINT_NAMES)}, got {jn!r}")
    lower = _vec(_get(joints, "lower", "joints", src), 6, "joints.lower", src)
    upper = _vec(_get(joints, "upper", "joints", src), 6, "joints.upper", src)
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        j = int(bad[0])
        raise RobotModelError(
            f"{src}: field 'joints.lower[{j}]' ({lower[j]}) > 'joints.upper[{j}]' ({upper[j]}) "
            f"for {JOINT_NAMES[j]}"
        )
    vel = _vec(_get(joints, "velocity", "joints", src), 6, "joints.velocity", src, positive=True)
    acc = _vec(_get(joints, "acceleration", "joints", src), 6, "joints.acceleration", src, positive=True)
    jerk = _vec(_get(joints, "jerk", "joints", src), 6, "joints.jerk", src, positive=True)
    effort = _vec(_get(joints, "effort", "joints", src), 6, "joints.effort", src, positive=True)
    rate = _num(_get(d, "controller_rate", "", src), "controller_rate", src, positive=True)
    home = _vec(_get(d, "home", "", src), 6, "home", src)
    if ((home < lower) | (home > upper)).any():
        raise RobotModelError(f"{src}: field 'home' {home.tolist()} is outside joints.lower/upper")

    masses_raw = _get(d, "masses", "", src)
    if not isinstance(masses_raw, Mapping):
        raise RobotModelError(f"{src}: field 'masses' must be a mapping link -> kg")
    masses: dict[str, float] = {}
    for link in LINK_NAMES:
        masses[link] = _num(_get(masses_raw, link, "masses", src), f"masses.{link}", src, positive=True)
    unknown = sorted(set(masses_raw) - set(LINK_NAMES))
    if unknown:
        raise RobotModelError(f"{src}: unknown link(s) {unknown} in 'masses'; valid: {', '.join(LINK_NAMES)}")

    coll = _get(d, "collision", "", src)
    if not isinstance(coll, Mapping):
        raise RobotModelError(f"{src}: field 'collision' must be a mapping link -> list of shapes")
    unknown = sorted(set(coll) - set(LINK_NAMES))
    if unknown:
        raise RobotModelError(
            f"{src}: unknown link(s) {unknown} in 'collision'; valid: {', '.join(LINK_NAMES)}"
        )
    shapes: list[LinkShape] = []
    for link in LINK_NAMES:
        if link in coll:
            shapes += _parse_shapes(coll[link], link, f"collision.{link}", src)

    pairs_raw = d.get("disabled_collision_pairs", [])
    if not isinstance(pairs_raw, list):
        raise RobotModelError(f"{src}: field 'disabled_collision_pairs' must be a list of [link, link]")
    pairs: list[tuple[str, str]] = []
    for i, p in enumerate(pairs_raw):
        w = f"disabled_collision_pairs[{i}]"
        if (
            not isinstance(p, list | tuple)
            or len(p) != 2
            or not all(x in LINK_NAMES for x in p)
            or p[0] == p[1]
        ):
            raise RobotModelError(
                f"{src}: field '{w}' must be two different links of {', '.join(LINK_NAMES)}"
            )
        pairs.append((str(p[0]), str(p[1])))

    return RobotSpec(
        name=name,
        path=path.resolve(),
        description=str(desc),
        dh=dh,
        joint_names=JOINT_NAMES,
        lower=lower,
        upper=upper,
        vel=vel,
        acc=acc,
        jerk=jerk,
        effort=effort,
        controller_rate=rate,
        home=home,
        masses=masses,
        shapes=tuple(shapes),
        disabled_pairs=tuple(pairs),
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
        shapes: collision primitives in the ``tool0`` frame (``link == "tool0"``).
    """

    name: str
    path: Path
    description: str
    T_tool0_tcp: np.ndarray
    shapes: tuple[LinkShape, ...] = ()

    def __post_init__(self) -> None:
        T = np.array(self.T_tool0_tcp, dtype=float)
        if T.shape != (4, 4):
            raise RobotModelError(f"{self.path}: T_tool0_tcp must be (4, 4), got {T.shape}")
        T.setflags(write=False)
        object.__setattr__(self, "T_tool0_tcp", T)
        object.__setattr__(self, "shapes", tuple(self.shapes))


def load_tool(name_or_path: str | Path) -> Tool:
    """Load a tool by bundled name (``"torch22"``, ``"flange"``) or by the path of its YAML file.

    YAML keys: ``units``, ``name``, ``description``, ``tcp: {xyz: [m], rpy: [rad]}`` (URDF rpy, the
    pose of the TCP in ``tool0``), ``collision: [shapes in tool0]`` (same shape format as robot links).

    Raises:
        RobotModelError: unknown name (lists the bundled tools) or malformed file (names the field).
    """
    path = resolve_model_file(name_or_path, "tool")
    src = str(path)
    d = _read_yaml(path)
    _check_units(d, src)
    name = _get(d, "name", "", src)
    if not isinstance(name, str) or not name:
        raise RobotModelError(f"{src}: field 'name' must be a non-empty string")
    tcp = _get(d, "tcp", "", src)
    xyz = _vec(_get(tcp, "xyz", "tcp", src), 3, "tcp.xyz", src)
    rpy = _vec(_get(tcp, "rpy", "tcp", src), 3, "tcp.rpy", src)
    shapes = _parse_shapes(d.get("collision", []) or [], "tool0", "collision", src)
    return Tool(
        name=name,
        path=path.resolve(),
        description=str(d.get("description", "")),
        T_tool0_tcp=pose_xyz_rpy(xyz, rpy),
        shapes=tuple(shapes),
    )


def robot_pairs(spec: RobotSpec) -> list[tuple[str, str]]:
    """Link pairs checked for self-collision: all pairs of links with shapes, minus disabled ones."""
    links = [ln for ln in LINK_NAMES if any(s.link == ln for s in spec.shapes)]
    off = {frozenset(p) for p in spec.disabled_pairs}
    return [(a, b) for i, a in enumerate(links) for b in links[i + 1 :] if frozenset((a, b)) not in off]



__all__: Sequence[str] = (
    "JOINT_NAMES",
    "LINK_NAMES",
    "SI_UNITS",
    "T_BASE_LINK_BASE",
    "LinkShape",
    "RobotSpec",
    "Tool",
    "load_tool",
    "read_robot_spec",
    "resolve_model_file",
    "robot_pairs",
)
