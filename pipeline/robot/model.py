"""Robot and tool models: ``robot.yaml`` + generated URDF; FK, Jacobian, manipulability, limits.

A robot lives in ``robots/<name>/robot.yaml`` (DH, joint limits, velocity/acceleration/jerk limits,
controller rate, home pose, collision primitives per link, disabled collision pairs); its URDF
``robots/<name>/<name>.urdf`` is *generated* from the YAML by :mod:`pipeline.robot.urdf` and checked in.
The YAML is the source of truth: :func:`load_robot` regenerates the URDF text in memory and refuses
a checked-in URDF that differs from it (stale file).

Frames follow the official ``ur_description`` (ROS 2): ``base_link`` is the world-facing mounting
frame (= the seamplan world frame); ``base`` = ``base_link`` rotated by Rz(pi) is the frame of the
DH chain and of the closed-form IK; ``tool0`` sits at the flange with z out of the flange. The
link frames (``shoulder_link`` ... ``wrist_3_link``) are those of ``ur_description`` as well, so
collision primitives from other UR tools can be compared directly.

Kinematics: single-configuration FK and Jacobians use pinocchio directly on the generated URDF
(placo's ``RobotWrapper`` wraps the same pinocchio model but adds a floating base and a
state/update_kinematics round trip per query, measured 2-3x slower from Python; see
``benchmarks/bench_collision.py``). Batches use a vectorised numpy DH chain (``method="dh"``,
the default for batches) or loop over pinocchio (``method="pinocchio"``); both agree to 1e-12.

Units: SI everywhere (m, rad, s, kg); YAML files declare ``units: {length: m, angle: rad, time: s}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin
import yaml

from pipeline.errors import RobotModelError
from pipeline.geometry.transforms import inv_T, make_T, pose_xyz_rpy, rot_z
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir
from pipeline.robot.ik import UrDH, fk_dh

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


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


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
        object.__setattr__(self, "p0", _ro(self.p0))
        object.__setattr__(self, "p1", _ro(self.p1))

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
    return _ro([_num(x, f"{where}[{i}]", src, positive=positive) for i, x in enumerate(v)])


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


def _as_Q(Q: Any) -> tuple[np.ndarray, bool]:
    Qa = np.ascontiguousarray(Q, dtype=float)
    if Qa.shape == (6,):
        return Qa[None], True
    if Qa.ndim != 2 or Qa.shape[1] != 6:
        raise ValueError(
            f"pipeline.robot.model: joint configurations must have shape (M, 6) or (6,), got {Qa.shape}"
        )
    return Qa, False


def _skew(r: np.ndarray) -> np.ndarray:
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    o = np.zeros_like(x)
    return np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2)


@dataclass(frozen=True, eq=False)
class Robot(RobotSpec):
    """A loaded robot: the validated ``robot.yaml`` plus its kinematic model (pinocchio).

    All poses are expressed in ``base_link`` (= world) unless a method is asked for ``base``.
    The internal pinocchio ``Data`` is a scratch buffer: one ``Robot`` must not be used from
    several threads at once (processes are fine: a ``Robot`` pickles as its ``robot.yaml`` path).

    Attributes:
        urdf_path: the checked-in URDF next to ``robot.yaml`` (None if there is none; the model is
            then built from the URDF generated in memory).
    """

    urdf_path: Path | None = None
    _urdf_text: str = field(default="", repr=False)
    _model: Any = field(default=None, repr=False)
    _data: Any = field(default=None, repr=False)
    _fid: Mapping[str, int] = field(default_factory=dict, repr=False)
    _links: frozenset[str] = field(default=frozenset(), repr=False)
    _tool0: int = field(default=-1, repr=False)

    def __reduce__(self):
        return (load_robot, (str(self.path),))

    # ---- model access ------------------------------------------------------------------------
    @property
    def urdf(self) -> str:
        """URDF text of the robot (identical to the checked-in file when there is one)."""
        return self._urdf_text

    @property
    def model(self) -> Any:
        """The pinocchio ``Model`` (fixed base at ``base_link``, nq = 6)."""
        return self._model

    def frame_id(self, frame: str) -> int:
        """Pinocchio frame index of a URDF link/frame name (``tool0``, ``wrist_3_link``, ...)."""
        try:
            return self._fid[frame]
        except KeyError:
            raise RobotModelError(
                f"{self.path}: unknown frame '{frame}'; valid: {', '.join(sorted(self._fid))}"
            ) from None

    # ---- FK ----------------------------------------------------------------------------------
    def _frame_pose(self, q: Any, fid: int) -> np.ndarray:
        qa = np.asarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                f"pipeline.robot.model: q must have shape (6,), got {qa.shape}; use the *_batch methods"
            )
        pin.forwardKinematics(self._model, self._data, qa)
        return pin.updateFramePlacement(self._model, self._data, fid).homogeneous

    def _ref(self, T: np.ndarray, frame: str) -> np.ndarray:
        if frame == "base_link":
            return T
        if frame == "base":
            return inv_T(T_BASE_LINK_BASE) @ T
        raise ValueError(
            f"pipeline.robot.model: reference frame must be 'base_link' or 'base', got {frame!r}"
        )

    def fk(self, q: Any, link: str = "tool0", *, ref: str = "base_link") -> np.ndarray:
        """Pose (4, 4) of any URDF frame for one configuration.

        Args:
            q: joint angles (6,) [rad].
            link: URDF frame name (default ``tool0``).
            ref: ``"base_link"`` (world) or ``"base"`` (DH/IK frame).
        """
        T = self._frame_pose(q, self.frame_id(link))
        return T if ref == "base_link" else self._ref(T, ref)

    def fk_tool0(self, q: Any, *, ref: str = "base_link") -> np.ndarray:
        """``T_ref_tool0`` (4, 4) for q (6,) [rad]."""
        T = self._frame_pose(q, self._tool0)
        return T if ref == "base_link" else self._ref(T, ref)

    def fk_tcp(self, q: Any, tool: Tool, *, ref: str = "base_link") -> np.ndarray:
        """``T_ref_tcp`` (4, 4) = ``T_ref_tool0 @ tool.T_tool0_tcp`` for q (6,) [rad]."""
        return self.fk_tool0(q, ref=ref) @ tool.T_tool0_tcp

    def fk_batch(self, Q: Any, link: str = "tool0", *, ref: str = "base_link") -> np.ndarray:
        """Poses (M, 4, 4) of a URDF frame for Q (M, 6) [rad] (a loop over pinocchio calls)."""
        Qa, _ = _as_Q(Q)
        fid = self.frame_id(link)
        out = np.empty((Qa.shape[0], 4, 4))
        m, dat = self._model, self._data
        for i in range(Qa.shape[0]):  # pinocchio has no batch FK; each call is ~1 us
            pin.forwardKinematics(m, dat, Qa[i])
            out[i] = pin.updateFramePlacement(m, dat, fid).homogeneous
        return self._ref(out, ref)

    def fk_tool0_batch(self, Q: Any, *, ref: str = "base_link", method: str = "dh") -> np.ndarray:
        """``Ts_ref_tool0`` (M, 4, 4) for Q (M, 6) [rad].

        Args:
            Q: joint angles (M, 6) [rad].
            ref: ``"base_link"`` (world) or ``"base"``.
            method: ``"dh"`` (vectorised numpy, :func:`pipeline.robot.ik.fk_dh`) or ``"pinocchio"`` (loop).
        """
        Qa, _ = _as_Q(Q)
        if method == "dh":
            Ts = fk_dh(self.dh, Qa)
            return Ts if ref == "base" else self._ref(T_BASE_LINK_BASE @ Ts, ref)
        if method == "pinocchio":
            return self.fk_batch(Qa, "tool0", ref=ref)
        raise ValueError(f"pipeline.robot.model: method must be 'dh' or 'pinocchio', got {method!r}")

    def fk_tcp_batch(self, Q: Any, tool: Tool, *, ref: str = "base_link", method: str = "dh") -> np.ndarray:
        """``Ts_ref_tcp`` (M, 4, 4) for Q (M, 6) [rad]."""
        return self.fk_tool0_batch(Q, ref=ref, method=method) @ tool.T_tool0_tcp

    def link_poses(self, q: Any) -> dict[str, np.ndarray]:
        """Poses (4, 4) in ``base_link`` of every URDF link (for /tf export), q (6,) [rad]."""
        Qa, single = _as_Q(q)
        if not single:
            raise ValueError("pipeline.robot.model: link_poses() takes one configuration (6,)")
        pin.framesForwardKinematics(self._model, self._data, Qa[0])
        return {nm: self._data.oMf[i].homogeneous.copy() for nm, i in self._fid.items() if nm in self._links}

    # ---- Jacobians ---------------------------------------------------------------------------
    def jacobian(self, q: Any, tool: Tool | None = None) -> np.ndarray:
        """Geometric Jacobian (6, 6) of ``tool0`` (or of the TCP if ``tool`` is given).

        Rows are [v (3) [m/s]; omega (3) [rad/s]] of the frame origin, expressed in axes aligned with
        ``base_link`` (pinocchio ``LOCAL_WORLD_ALIGNED``); columns are the joints [per rad/s].
        """
        qa = np.asarray(q, dtype=float)
        if qa.shape != (6,):
            raise ValueError(
                f"pipeline.robot.model: jacobian() takes q (6,), got {qa.shape}; use jacobian_batch()"
            )
        fid = self._tool0
        J = pin.computeFrameJacobian(self._model, self._data, qa, fid, pin.LOCAL_WORLD_ALIGNED)
        if tool is not None:
            R = pin.updateFramePlacement(self._model, self._data, fid).rotation
            r = R @ tool.T_tool0_tcp[:3, 3]  # tool0 -> tcp in world axes
            J = J.copy()
            J[:3] -= _skew(r) @ J[3:]
        return J

    def _dh_frames(self, Qa: np.ndarray) -> np.ndarray:
        """DH frames 0..6 in ``base`` (M, 7, 4, 4), vectorised over M."""
        dh = self.dh
        d = (dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6)
        a = (0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0)
        alpha = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
        m = Qa.shape[0]
        F = np.empty((m, 7, 4, 4))
        F[:, 0] = np.eye(4)
        for j in range(6):  # 6 joints, vectorised over M
            ct, st = np.cos(Qa[:, j]), np.sin(Qa[:, j])
            ca, sa = np.cos(alpha[j]), np.sin(alpha[j])
            A = np.zeros((m, 4, 4))
            A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, a[j] * ct
            A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, a[j] * st
            A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, d[j]
            A[:, 3, 3] = 1.0
            F[:, j + 1] = F[:, j] @ A
        return F

    def jacobian_batch(self, Q: Any, tool: Tool | None = None) -> np.ndarray:
        """Geometric Jacobians (M, 6, 6) like :meth:`jacobian`, vectorised (numpy DH chain)."""
        Qa, _ = _as_Q(Q)
        F = self._dh_frames(Qa)
        R0 = T_BASE_LINK_BASE[:3, :3]
        z = F[:, :6, :3, 2] @ R0.T  # (M, 6, 3) joint axes in base_link
        p = F[:, :6, :3, 3] @ R0.T
        pe = F[:, 6, :3, 3] @ R0.T
        if tool is not None:
            pe = pe + np.einsum("ij,mjk,k->mi", R0, F[:, 6, :3, :3], tool.T_tool0_tcp[:3, 3])
        J = np.empty((Qa.shape[0], 6, 6))
        J[:, :3, :] = np.swapaxes(np.cross(z, pe[:, None, :] - p), 1, 2)
        J[:, 3:, :] = np.swapaxes(z, 1, 2)
        return J

    def manipulability(self, q: Any) -> float:
        """Yoshikawa manipulability sqrt(det(J J^T)) of the tool0 Jacobian for q (6,) [rad].

        For the square 6x6 Jacobian this equals |det J|; it does not depend on the tool (shifting the
        reference point multiplies J by a unit-determinant matrix) nor on the frame orientation.
        """
        return float(abs(np.linalg.det(self.jacobian(q))))

    def manipulability_batch(self, Q: Any) -> np.ndarray:
        """Manipulability (M,) for Q (M, 6) [rad], vectorised."""
        return np.abs(np.linalg.det(self.jacobian_batch(Q)))

    # ---- limits ------------------------------------------------------------------------------
    def within_limits(self, Q: Any, tol: float = 0.0) -> np.ndarray:
        """True where every joint of Q (M, 6) [rad] lies in [lower - tol, upper + tol] -> bool (M,)."""
        Qa, single = _as_Q(Q)
        ok = ((Qa >= self.lower - tol) & (Qa <= self.upper + tol)).all(axis=1)
        return ok[0] if single else ok


def _build_model(urdf_text: str, src: str) -> tuple[Any, Any, dict[str, int]]:
    try:
        model = pin.buildModelFromXML(urdf_text)
    except Exception as err:  # pinocchio raises plain RuntimeError/ValueError
        raise RobotModelError(f"{src}: URDF rejected by pinocchio ({err})") from None
    fids = {f.name: i for i, f in enumerate(model.frames) if f.name != "universe"}
    return model, model.createData(), fids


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


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a robot by bundled name (``"ur5"``) or by the path of a ``robot.yaml`` (or its folder).

    Raises:
        RobotModelError: unknown name (the message lists the bundled robots), malformed YAML,
            or a checked-in URDF that differs from the one generated from the YAML.
    """
    from pipeline.robot.urdf import urdf_from_spec

    path = resolve_model_file(name_or_path, "robot")
    spec = read_robot_spec(path)
    text = urdf_from_spec(spec)
    urdf_path: Path | None = spec.path.parent / f"{spec.name}.urdf"
    if urdf_path.is_file():
        if urdf_path.read_text() != text:
            raise RobotModelError(
                f"{urdf_path}: stale URDF, differs from {spec.path}; regenerate with "
                f"'python -m pipeline.robot.urdf --write {spec.path}'"
            )
    else:
        urdf_path = None
    model, data, fids = _build_model(text, str(urdf_path or spec.path))
    links = frozenset(f.name for f in model.frames if f.type == pin.FrameType.BODY)
    kw = {f: getattr(spec, f) for f in RobotSpec.__dataclass_fields__}
    return Robot(
        **kw,
        urdf_path=urdf_path,
        _urdf_text=text,
        _model=model,
        _data=data,
        _fid=fids,
        _links=links,
        _tool0=fids["tool0"],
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
    "Robot",
    "Tool",
    "read_robot_spec",
    "load_robot",
    "load_tool",
    "resolve_model_file",
    "robot_pairs",
)
