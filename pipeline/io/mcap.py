"""Write a :class:`~pipeline.motion.trajectory.Trajectory` as a ROS 2-profile MCAP file, and read it back.

Topics (readable by Foxglove and by ``rosbags`` without ROS):

================================  ==============================================  ======================
topic                             type (encoding)                                  messages
================================  ==============================================  ======================
``/robot_description``            ``std_msgs/msg/String`` (cdr)                    1, at t=0
``/joint_trajectory``             ``trajectory_msgs/msg/JointTrajectory`` (cdr)    1, at t=0, all samples
``/joint_states``                 ``sensor_msgs/msg/JointState`` (cdr)             one per sample
``/tf``                           ``tf2_msgs/msg/TFMessage`` (cdr)                 per sample, <= tf_max_rate
``/tf_static``                    ``tf2_msgs/msg/TFMessage`` (cdr)                 1 if static frames given
``/seamplan/segments``            JSON (jsonschema ``seamplan.Segment``)           one per segment, at t0
``/seamplan/scene``               ``foxglove.SceneUpdate`` (protobuf)              1 if a scene is given
================================  ==============================================  ======================

Time: every stamp and log time is ``start_time_ns + round(t * 1e9)`` nanoseconds, where ``t`` is the
trajectory time [s] and ``start_time_ns`` defaults to **0** (t = 0 is the Unix epoch; a fixed
default keeps files byte-identical for identical plans). ``time_from_start`` in the JointTrajectory is
``t`` itself.

Metadata records: ``seamplan`` (the caller's string facts: spec, robot, versions, solver statistics),
``seamplan.trajectory`` (format version, rate, joint names, sample count, epoch, slowdowns as JSON),
``seamplan.summary`` (the caller's summary dict as JSON under key ``json``). The per-sample arc length
is stored as the attachment ``seamplan/arc_length.npy`` so :func:`read_mcap` restores it exactly.

CDR encoding is done here (vectorised templates for the per-sample topics; the generic encoder of
mcap-ros2-support costs ~50 us per JointState); the message definition texts below are the full
ROS 2 texts with dependencies after 80 ``=`` separator lines, as ``register_msgdef`` would store.
The tests decode every topic with the independent ``rosbags`` typestore.

Atomic writes: the file is written to an anonymous ``O_TMPFILE`` in the output directory (it
vanishes if the process is killed, even by SIGKILL) and linked to a hidden temp name and
``os.replace``-d into place only when complete. Where ``O_TMPFILE`` is unsupported a named hidden temp
file (``.<name>.<pid>.<random>.seamplan-tmp``) is used instead and removed on any exception or
KeyboardInterrupt (stale ones whose process is gone are removed on the next write).
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.errors import ExportError
from pipeline.io.atomic import check_writable, one_line, write_atomic
from pipeline.motion.trajectory import SegmentInfo, Slowdown, Trajectory

FORMAT_VERSION = "1"
_SEP = "=" * 80 + "\n"

_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"

#: Full ROS 2 definition of std_msgs/msg/String.
MSGDEF_STRING = "string data\n"

#: Full ROS 2 definition of sensor_msgs/msg/JointState (with dependencies).
MSGDEF_JOINT_STATE = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    + _SEP
    + "MSG: std_msgs/Header\n"
    + _HEADER
    + _SEP
    + "MSG: builtin_interfaces/Time\n"
    + _TIME
)

#: Full ROS 2 definition of trajectory_msgs/msg/JointTrajectory (with dependencies).
MSGDEF_JOINT_TRAJECTORY = (
    "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n"
    + _SEP
    + "MSG: std_msgs/Header\n"
    + _HEADER
    + _SEP
    + "MSG: builtin_interfaces/Time\n"
    + _TIME
    + _SEP
    + "MSG: trajectory_msgs/JointTrajectoryPoint\n"
    "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n"
    "builtin_interfaces/Duration time_from_start\n" + _SEP + "MSG: builtin_interfaces/Duration\n" + _TIME
)

#: Full ROS 2 definition of tf2_msgs/msg/TFMessage (with dependencies).
MSGDEF_TF_MESSAGE = (
    "geometry_msgs/TransformStamped[] transforms\n" + _SEP + "MSG: geometry_msgs/TransformStamped\n"
    "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    + _SEP
    + "MSG: std_msgs/Header\n"
    + _HEADER
    + _SEP
    + "MSG: builtin_interfaces/Time\n"
    + _TIME
    + _SEP
    + "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n"
    + _SEP
    + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    + _SEP
    + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
)

#: JSON schema of one /seamplan/segments message.
SEGMENT_JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "seamplan.Segment",
    "type": "object",
    "properties": {
        "index": {"type": "integer", "description": "position in the plan"},
        "kind": {"type": "string", "enum": ["track", "bridge"]},
        "t0": {"type": "number", "description": "start time [s]"},
        "t1": {"type": "number", "description": "end time [s]"},
        "seam": {"type": "string", "description": "seam id (tracks), '' for bridges"},
        "s0": {"type": ["number", "null"], "description": "start arc length [m] (tracks)"},
        "s1": {"type": ["number", "null"], "description": "end arc length [m] (tracks)"},
        "i0": {"type": ["integer", "null"], "description": "first waypoint index (tracks)"},
        "i1": {"type": ["integer", "null"], "description": "last waypoint index, inclusive (tracks)"},
        "label": {"type": "string"},
        "detail": {"type": "string", "description": "bridge reason"},
        "k0": {"type": "integer", "description": "first sample index owned"},
        "k1": {"type": "integer", "description": "one past the last sample index owned"},
    },
    "required": ["index", "kind", "t0", "t1", "seam", "s0", "s1", "i0", "i1", "k0", "k1"],
}

TOPICS = (
    "/robot_description",
    "/joint_trajectory",
    "/joint_states",
    "/tf",
    "/tf_static",
    "/seamplan/segments",
    "/seamplan/scene",
)
SCENE_TYPES = ("mesh", "line", "box", "sphere", "cylinder")
_ARC_ATTACHMENT = "seamplan/arc_length.npy"


# ----------------------------------------------------------------------------------------------
# Inputs
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TfFrames:
    """Frame poses to publish on /tf (per sample) and /tf_static (once).

    Attributes:
        parents: Parent frame of each moving transform. Length: n.
        children: Child frame of each moving transform. Length: n.
        Ts_parent_child: Pose of each child in its parent [m], one set per published sample.
            Shape: (K_tf, n, 4, 4).
        static_parents: Parent frame of each static transform. Length: m.
        static_children: Child frame of each static transform. Length: m.
        Ts_static: Pose of each static child in its parent [m]. Shape: (m, 4, 4).
    """

    parents: tuple[str, ...]
    children: tuple[str, ...]
    Ts_parent_child: np.ndarray
    static_parents: tuple[str, ...] = ()
    static_children: tuple[str, ...] = ()
    Ts_static: np.ndarray | None = None

    def __post_init__(self):
        n, m = len(self.parents), len(self.static_parents)
        if len(self.children) != n or len(self.static_children) != m:
            raise ExportError("TfFrames: parents/children or static_parents/static_children differ in length")
        T = np.array(self.Ts_parent_child, dtype=float)
        if T.ndim != 4 or T.shape[1:] != (n, 4, 4):
            raise ExportError(f"TfFrames.Ts_parent_child: shape {T.shape}, expected (K, {n}, 4, 4)")
        S = np.zeros((0, 4, 4)) if self.Ts_static is None else np.array(self.Ts_static, dtype=float)
        if S.shape != (m, 4, 4):
            raise ExportError(f"TfFrames.Ts_static: shape {S.shape}, expected ({m}, 4, 4)")
        T.setflags(write=False)
        S.setflags(write=False)
        object.__setattr__(self, "parents", tuple(map(str, self.parents)))
        object.__setattr__(self, "children", tuple(map(str, self.children)))
        object.__setattr__(self, "static_parents", tuple(map(str, self.static_parents)))
        object.__setattr__(self, "static_children", tuple(map(str, self.static_children)))
        object.__setattr__(self, "Ts_parent_child", T)
        object.__setattr__(self, "Ts_static", S)


def scene_mesh(id: str, vertices, faces, color=(0.7, 0.7, 0.75, 1.0), T_world=None) -> dict:
    """A triangle mesh scene entity (workpiece, obstacle). vertices (V, 3) [m], faces (F, 3) int."""
    return {
        "type": "mesh",
        "id": id,
        "vertices": vertices,
        "faces": faces,
        "color": color,
        "T_world": T_world,
    }


def scene_line(id: str, points, color=(1.0, 0.3, 0.0, 1.0), thickness: float = 0.002) -> dict:
    """A polyline scene entity (a seam). points (P, 3) [m] in the scene frame; thickness [m]."""
    return {"type": "line", "id": id, "points": points, "color": color, "thickness": thickness}


def scene_box(id: str, size, T_world=None, color=(0.5, 0.5, 0.5, 0.5)) -> dict:
    """A box scene entity: size (3,) [m], pose of its centre T_world (4, 4)."""
    return {"type": "box", "id": id, "size": size, "T_world": T_world, "color": color}


def scene_sphere(id: str, radius: float, T_world=None, color=(0.5, 0.5, 0.5, 0.5)) -> dict:
    """A sphere scene entity: radius [m], pose of its centre T_world (4, 4)."""
    return {"type": "sphere", "id": id, "radius": radius, "T_world": T_world, "color": color}


def scene_cylinder(id: str, radius: float, length: float, T_world=None, color=(0.5, 0.5, 0.5, 0.5)) -> dict:
    """A cylinder scene entity along its local z: radius, length [m], centre pose T_world (4, 4)."""
    return {
        "type": "cylinder",
        "id": id,
        "radius": radius,
        "length": length,
        "T_world": T_world,
        "color": color,
    }


@dataclass(frozen=True)
class LoadedPlan:
    """What :func:`read_mcap` returns.

    Attributes:
        trajectory: The trajectory, identical to the one written.
        urdf: The robot description (URDF text), '' if absent.
        metadata: The ``seamplan`` metadata record (string facts).
        summary: The summary dict written with the file.
    """

    trajectory: Trajectory
    urdf: str
    metadata: dict[str, str]
    summary: dict[str, Any]


# ----------------------------------------------------------------------------------------------
# CDR (little endian, classic CDR as used by ROS 2; alignment relative to the payload after the
# 4-byte encapsulation header)
# ----------------------------------------------------------------------------------------------


class _CdrWriter:
    def __init__(self):
        self.b = bytearray(b"\x00\x01\x00\x00")

    def align(self, n: int):
        self.b += b"\x00" * ((-(len(self.b) - 4)) % n)

    def u32(self, v: int) -> int:
        self.align(4)
        off = len(self.b)
        self.b += struct.pack("<I", v)
        return off

    def i32(self, v: int) -> int:
        self.align(4)
        off = len(self.b)
        self.b += struct.pack("<i", v)
        return off

    def f64(self, v: float) -> int:
        self.align(8)
        off = len(self.b)
        self.b += struct.pack("<d", v)
        return off

    def string(self, s: str):
        e = s.encode()
        self.u32(len(e) + 1)
        self.b += e + b"\x00"

    def strings(self, ss: Sequence[str]):
        self.u32(len(ss))
        for s in ss:
            self.string(s)

    def f64s(self, arr) -> int:
        arr = np.asarray(arr, dtype="<f8").reshape(-1)
        self.u32(arr.shape[0])
        if arr.shape[0]:
            self.align(8)
        off = len(self.b)
        self.b += arr.tobytes()
        return off

    def stamp(self, ns: int) -> int:
        sec, nsec = divmod(int(ns), 1_000_000_000)
        off = self.i32(sec)
        self.u32(nsec)
        return off


class _CdrReader:
    def __init__(self, data: bytes):
        if len(data) < 4 or data[1] != 1:
            raise ValueError("not a little-endian CDR payload")
        self.b = memoryview(data)
        self.o = 4

    def align(self, n: int):
        self.o += (-(self.o - 4)) % n

    def u32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from("<I", self.b, self.o)
        self.o += 4
        return v

    def i32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from("<i", self.b, self.o)
        self.o += 4
        return v

    def string(self) -> str:
        n = self.u32()
        s = bytes(self.b[self.o : self.o + n - 1]).decode()
        self.o += n
        return s

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def f64s(self) -> np.ndarray:
        n = self.u32()
        if n:
            self.align(8)
        arr = np.frombuffer(self.b, dtype="<f8", count=n, offset=self.o).astype(float)
        self.o += 8 * n
        return arr


def _split_ns(ns: np.ndarray):
    sec, nsec = np.divmod(ns.astype(np.int64), 1_000_000_000)
    return sec.astype("<i4"), nsec.astype("<u4")


def _put(msgs: np.ndarray, off: int, values: np.ndarray):
    """Write a (K, ...) little-endian array into bytes [off, off+itemsize*...) of each row of msgs."""
    v = np.ascontiguousarray(values)
    msgs[:, off : off + v[0].nbytes] = v.view(np.uint8).reshape(v.shape[0], -1)


def _encode_string(text: str) -> bytes:
    w = _CdrWriter()
    w.string(text)
    return bytes(w.b)


def _encode_joint_states(names, ns: np.ndarray, q, qd) -> np.ndarray:
    """All JointState messages as a (K, L) uint8 array (identical layout, vectorised fill)."""
    w = _CdrWriter()
    o_stamp = w.stamp(0)
    w.string("")
    w.strings(names)
    n = len(names)
    o_pos = w.f64s(np.zeros(n))
    o_vel = w.f64s(np.zeros(n))
    w.f64s(np.zeros(0))
    k = ns.shape[0]
    msgs = np.tile(np.frombuffer(bytes(w.b), dtype=np.uint8), (k, 1))
    sec, nsec = _split_ns(ns)
    _put(msgs, o_stamp, sec[:, None])
    _put(msgs, o_stamp + 4, nsec[:, None])
    _put(msgs, o_pos, np.asarray(q, dtype="<f8"))
    _put(msgs, o_vel, np.asarray(qd, dtype="<f8"))
    return msgs


def _point(w: _CdrWriter, q, qd, qdd, tns: int):
    """Append one JointTrajectoryPoint; returns (start, [data offsets of q, qd, qdd], stamp offset)."""
    w.align(4)
    start = len(w.b)
    offs = [w.f64s(q), w.f64s(qd), w.f64s(qdd)]
    w.f64s(())
    return start, offs, w.stamp(tns)


def _encode_joint_trajectory(names, stamp_ns: int, t, q, qd, qdd) -> bytes:
    """One JointTrajectory with every sample as a point.

    Points after the first all share one byte layout (a point always ends at the same 8-byte phase),
    so they are filled in vectorised from a template; the layout is checked on a third point.
    """
    w = _CdrWriter()
    w.stamp(stamp_ns)
    w.string("")
    w.strings(names)
    k = t.shape[0]
    w.u32(k)
    tns = np.rint(np.asarray(t) * 1e9).astype(np.int64)
    _point(w, q[0], qd[0], qdd[0], int(tns[0]))
    if k == 1:
        return bytes(w.b)
    head = len(w.b)
    start1, offs1, st1 = _point(w, q[1], qd[1], qdd[1], 0)
    size = len(w.b) - start1
    probe = _CdrWriter()
    probe.b = bytearray(w.b)
    start2, offs2, st2 = _point(probe, q[1], qd[1], qdd[1], 0)
    same = [o - start2 for o in offs2] == [o - start1 for o in offs1] and st2 - start2 == st1 - start1
    if start1 != head or start2 != start1 + size or not same:
        raise RuntimeError("JointTrajectoryPoint layout is not periodic")  # cannot happen for n_dof >= 1
    tmpl = np.frombuffer(bytes(w.b[start1:]), dtype=np.uint8)
    pts = np.tile(tmpl, (k - 1, 1))
    for off, arr in zip(offs1, (q, qd, qdd), strict=True):
        _put(pts, off - start1, np.asarray(arr[1:], dtype="<f8"))
    sec, nsec = _split_ns(tns[1:])
    _put(pts, st1 - start1, sec[:, None])
    _put(pts, st1 - start1 + 4, nsec[:, None])
    return bytes(w.b[:start1]) + pts.tobytes()


def _decode_joint_trajectory(data: bytes):
    """Inverse of :func:`_encode_joint_trajectory` (reads any valid layout; vectorised when periodic)."""
    r = _CdrReader(data)
    r.i32()
    r.u32()
    r.string()
    names = r.strings()
    k = r.u32()
    n = len(names)
    arrays = (np.empty((k, n)), np.empty((k, n)), np.empty((k, n)))
    tns = np.empty(k, dtype=np.int64)

    def one(i):
        """Decode point i; return (start, count offsets, data offsets, effort count offset, stamp offset)."""
        r.align(4)
        start = r.o
        cnts, offs = [], []
        for arr in arrays:
            r.align(4)
            cnts.append(r.o)
            arr[i] = r.f64s()
            offs.append(r.o - 8 * arr.shape[1])
        r.align(4)
        eff = r.o
        r.f64s()
        r.align(4)
        st = r.o
        sec = r.i32()
        tns[i] = sec * 1_000_000_000 + r.u32()
        return start, cnts, offs, eff, st

    first = 0
    if k > 2:
        one(0)
        start, cnts, offs, eff, st = one(1)
        size = r.o - start
        if start + (k - 1) * size == len(data):
            rows = np.frombuffer(data, dtype=np.uint8, count=(k - 1) * size, offset=start)
            rows = rows.reshape(k - 1, size)

            def col(off, nbytes, dtype):
                return np.ascontiguousarray(rows[:, off - start : off - start + nbytes]).view(dtype)

            counts = np.concatenate([col(c, 4, "<u4") for c in cnts] + [col(eff, 4, "<u4")], axis=1)
            if np.array_equal(counts, np.tile([n, n, n, 0], (k - 1, 1))):
                for arr, off in zip(arrays, offs, strict=True):
                    arr[1:] = col(off, 8 * n, "<f8")
                sec = col(st, 4, "<i4")[:, 0].astype(np.int64)
                tns[1:] = sec * 1_000_000_000 + col(st + 4, 4, "<u4")[:, 0]
                return names, tns, *arrays
        r.o = start
        first = 1
    for j in range(first, k):
        one(j)
    return names, tns, *arrays


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as (x, y, z, w), w >= 0, from rotation matrices (..., 3, 3)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    cands = np.stack(
        [
            np.stack(
                [
                    R[..., 2, 1] - R[..., 1, 2],
                    R[..., 0, 2] - R[..., 2, 0],
                    R[..., 1, 0] - R[..., 0, 1],
                    1.0 + tr,
                ],
                -1,
            ),
            np.stack(
                [
                    1.0 + m00 - m11 - m22,
                    R[..., 0, 1] + R[..., 1, 0],
                    R[..., 0, 2] + R[..., 2, 0],
                    R[..., 2, 1] - R[..., 1, 2],
                ],
                -1,
            ),
            np.stack(
                [
                    R[..., 0, 1] + R[..., 1, 0],
                    1.0 - m00 + m11 - m22,
                    R[..., 1, 2] + R[..., 2, 1],
                    R[..., 0, 2] - R[..., 2, 0],
                ],
                -1,
            ),
            np.stack(
                [
                    R[..., 0, 2] + R[..., 2, 0],
                    R[..., 1, 2] + R[..., 2, 1],
                    1.0 - m00 - m11 + m22,
                    R[..., 1, 0] - R[..., 0, 1],
                ],
                -1,
            ),
        ],
        -2,
    )  # (..., 4 candidates, 4): each is 4*q_big*q, best conditioned when its big entry is largest
    big = np.stack([1.0 + tr, 1.0 + m00 - m11 - m22, 1.0 - m00 + m11 - m22, 1.0 - m00 - m11 + m22], -1)
    pick = np.argmax(big, axis=-1)
    quat = np.take_along_axis(cands, pick[..., None, None], axis=-2)[..., 0, :]
    quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return np.where(quat[..., 3:4] < 0.0, -quat, quat)


def _encode_tf(parents, children, ns: np.ndarray, Ts: np.ndarray) -> np.ndarray:
    """All TFMessage messages as a (K, L) uint8 array; Ts (K, n, 4, 4)."""
    n = len(parents)
    w = _CdrWriter()
    w.u32(n)
    o_stamps, o_tr = [], []
    for p, c in zip(parents, children, strict=True):
        o_stamps.append(w.stamp(0))
        w.string(p)
        w.string(c)
        o_tr.append(w.f64(0.0))
        for _ in range(6):
            w.f64(0.0)
    k = ns.shape[0]
    msgs = np.tile(np.frombuffer(bytes(w.b), dtype=np.uint8), (k, 1))
    sec, nsec = _split_ns(ns)
    quat = quat_from_matrix(Ts[..., :3, :3])  # (K, n, 4)
    vals = np.concatenate([Ts[..., :3, 3], quat], axis=-1).astype("<f8")  # (K, n, 7)
    for i in range(n):
        _put(msgs, o_stamps[i], sec[:, None])
        _put(msgs, o_stamps[i] + 4, nsec[:, None])
        _put(msgs, o_tr[i], np.ascontiguousarray(vals[:, i, :]))
    return msgs


# ----------------------------------------------------------------------------------------------
# Scene (foxglove.SceneUpdate protobuf)
# ----------------------------------------------------------------------------------------------


def _file_descriptor_set(message_class) -> bytes:
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(fd):
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        fd.CopyToProto(fds.file.add())

    add(message_class.DESCRIPTOR.file)
    return fds.SerializeToString()


def _pose(msg_pose, T):
    T = np.eye(4) if T is None else np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"T_world has shape {T.shape}, expected (4, 4)")
    x, y, z, w = quat_from_matrix(T[:3, :3])
    msg_pose.position.x, msg_pose.position.y, msg_pose.position.z = (float(v) for v in T[:3, 3])
    msg_pose.orientation.x, msg_pose.orientation.y = float(x), float(y)
    msg_pose.orientation.z, msg_pose.orientation.w = float(z), float(w)


def _color(msg_color, c):
    c = [float(v) for v in c]
    if len(c) == 3:
        c.append(1.0)
    msg_color.r, msg_color.g, msg_color.b, msg_color.a = c


def _scene_update(scene: Sequence[Mapping], frame_id: str, stamp_ns: int) -> bytes:
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    upd = SceneUpdate()
    for i, item in enumerate(scene):
        kind = item.get("type")
        if kind not in SCENE_TYPES:
            raise ValueError(f"scene[{i}].type: {kind!r} is not one of {', '.join(SCENE_TYPES)}")
        ent = upd.entities.add()
        ent.timestamp.FromNanoseconds(stamp_ns)
        ent.frame_id = frame_id
        ent.id = str(item.get("id", f"{kind}{i}"))
        color = item.get("color", (0.6, 0.6, 0.6, 1.0))
        if kind == "mesh":
            v = np.asarray(item["vertices"], dtype=float).reshape(-1, 3)
            f = np.asarray(item["faces"], dtype=np.int64).reshape(-1, 3)
            if f.size and (f.min() < 0 or f.max() >= v.shape[0]):
                raise ValueError(f"scene[{i}].faces: index outside 0..{v.shape[0] - 1}")
            tri = ent.triangles.add()
            _pose(tri.pose, item.get("T_world"))
            for x, y, z in v.tolist():
                p = tri.points.add()
                p.x, p.y, p.z = x, y, z
            tri.indices.extend(f.reshape(-1).tolist())
            _color(tri.color, color)
        elif kind == "line":
            pts = np.asarray(item["points"], dtype=float).reshape(-1, 3)
            ln = ent.lines.add()
            ln.type = LinePrimitive.Type.LINE_STRIP
            _pose(ln.pose, item.get("T_world"))
            ln.thickness = float(item.get("thickness", 0.002))
            for x, y, z in pts.tolist():
                p = ln.points.add()
                p.x, p.y, p.z = x, y, z
            _color(ln.color, color)
        elif kind == "box":
            cube = ent.cubes.add()
            _pose(cube.pose, item.get("T_world"))
            cube.size.x, cube.size.y, cube.size.z = (float(v) for v in item["size"])
            _color(cube.color, color)
        elif kind == "sphere":
            sph = ent.spheres.add()
            _pose(sph.pose, item.get("T_world"))
            d = 2.0 * float(item["radius"])
            sph.size.x = sph.size.y = sph.size.z = d
            _color(sph.color, color)
        else:
            cyl = ent.cylinders.add()
            _pose(cyl.pose, item.get("T_world"))
            d = 2.0 * float(item["radius"])
            cyl.size.x, cyl.size.y, cyl.size.z = d, d, float(item["length"])
            cyl.bottom_scale = cyl.top_scale = 1.0
            _color(cyl.color, color)
    return upd.SerializeToString()


# ----------------------------------------------------------------------------------------------
# Writer
# ----------------------------------------------------------------------------------------------


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _finite_or_none(v: float):
    return None if v is None or not math.isfinite(v) else float(v)


def _segment_json(k: int, info: SegmentInfo) -> bytes:
    track = info.kind == "track"
    d = {
        "index": k,
        "kind": info.kind,
        "t0": info.t0,
        "t1": info.t1,
        "seam": info.seam,
        "s0": _finite_or_none(info.s0),
        "s1": _finite_or_none(info.s1),
        "i0": info.i0 if track else None,
        "i1": info.i1 if track else None,
        "label": info.label,
        "detail": info.detail,
        "k0": info.k0,
        "k1": info.k1,
    }
    return json.dumps(d, allow_nan=False).encode()


def _write(
    out,
    traj: Trajectory,
    urdf: str,
    tf_frames,
    scene,
    scene_frame: str,
    metadata: Mapping[str, str],
    summary: Mapping[str, Any],
    start_time_ns: int,
    tf_max_rate: float,
):
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    w = McapWriter(out, compression=CompressionType.ZSTD)
    w.start(profile="ros2", library="seamplan")
    ns = start_time_ns + np.rint(traj.t * 1e9).astype(np.int64)
    t0 = int(ns[0])

    def channel(topic, schema_name, encoding, text, msg_encoding="cdr"):
        data = text if isinstance(text, bytes) else text.encode()
        sid = w.register_schema(schema_name, encoding, data)
        return w.register_channel(topic, msg_encoding, sid)

    ch = channel("/robot_description", "std_msgs/msg/String", "ros2msg", MSGDEF_STRING)
    w.add_message(ch, t0, _encode_string(urdf), t0)

    ch = channel(
        "/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", "ros2msg", MSGDEF_JOINT_TRAJECTORY
    )
    msg = _encode_joint_trajectory(traj.joint_names, t0, traj.t, traj.q, traj.qd, traj.qdd)
    w.add_message(ch, t0, msg, t0)

    ch = channel(
        "/seamplan/segments", "seamplan.Segment", "jsonschema", json.dumps(SEGMENT_JSON_SCHEMA), "json"
    )
    for k, info in enumerate(traj.segments):
        tk = start_time_ns + round(info.t0 * 1e9)
        w.add_message(ch, tk, _segment_json(k, info), tk, sequence=k)

    if scene:
        ch = channel(
            "/seamplan/scene",
            "foxglove.SceneUpdate",
            "protobuf",
            _file_descriptor_set(SceneUpdate),
            "protobuf",
        )
        w.add_message(ch, t0, _scene_update(scene, scene_frame, t0), t0)

    frames = None
    stride = max(1, math.ceil(traj.rate / tf_max_rate - 1e-9))
    tf_idx = np.arange(0, len(traj), stride)
    if tf_idx[-1] != len(traj) - 1:
        tf_idx = np.append(tf_idx, len(traj) - 1)
    if tf_frames is not None:
        frames = tf_frames(traj.q[tf_idx]) if callable(tf_frames) else tf_frames
        if not isinstance(frames, TfFrames):
            raise TypeError("tf_frames must be a TfFrames or a callable returning one")
        if frames.Ts_parent_child.shape[0] == len(traj) and not callable(tf_frames):
            Ts = frames.Ts_parent_child[tf_idx]
        elif frames.Ts_parent_child.shape[0] == tf_idx.shape[0]:
            Ts = frames.Ts_parent_child
        else:
            raise ValueError(
                f"tf_frames has {frames.Ts_parent_child.shape[0]} pose sets, expected {len(traj)} (one per "
                f"sample) or {tf_idx.shape[0]} (one per published /tf sample)"
            )
        if frames.static_parents:
            ch = channel("/tf_static", "tf2_msgs/msg/TFMessage", "ros2msg", MSGDEF_TF_MESSAGE)
            msg = _encode_tf(frames.static_parents, frames.static_children, ns[:1], frames.Ts_static[None])
            w.add_message(ch, t0, msg[0].tobytes(), t0)

    ch_js = channel("/joint_states", "sensor_msgs/msg/JointState", "ros2msg", MSGDEF_JOINT_STATE)
    ch_tf = None
    tf_msgs = None
    if frames is not None and frames.parents:
        ch_tf = channel("/tf", "tf2_msgs/msg/TFMessage", "ros2msg", MSGDEF_TF_MESSAGE)
        tf_msgs = _encode_tf(frames.parents, frames.children, ns[tf_idx], Ts)
    js_msgs = _encode_joint_states(traj.joint_names, ns, traj.q, traj.qd)
    add = w.add_message
    j = 0
    n_tf = 0 if tf_msgs is None else tf_msgs.shape[0]
    ns_list = ns.tolist()
    tf_list = tf_idx.tolist()
    for k in range(len(traj)):
        tk = ns_list[k]
        add(ch_js, tk, js_msgs[k].tobytes(), tk, sequence=k)
        if j < n_tf and tf_list[j] == k:
            add(ch_tf, tk, tf_msgs[j].tobytes(), tk, sequence=j)
            j += 1

    arc = io.BytesIO()
    np.save(arc, np.asarray(traj.s, dtype="<f8"), allow_pickle=False)
    w.add_attachment(0, t0, _ARC_ATTACHMENT, "application/x-npy", arc.getvalue())
    w.add_metadata("seamplan", {str(k): str(v) for k, v in metadata.items()})
    w.add_metadata(
        "seamplan.trajectory",
        {
            "format_version": FORMAT_VERSION,
            "rate_hz": repr(traj.rate),
            "joint_names": json.dumps(list(traj.joint_names)),
            "n_samples": str(len(traj)),
            "start_time_ns": str(start_time_ns),
            "time_epoch": "stamp = start_time_ns + t*1e9 [ns]; start_time_ns 0 puts t=0 at the Unix epoch",
            "slowdowns": json.dumps([asdict(s) for s in traj.slowdowns], allow_nan=False),
        },
    )
    w.add_metadata("seamplan.summary", {"json": json.dumps(dict(summary), default=_json_default)})
    w.finish()


def write_mcap(
    path: str | os.PathLike,
    traj: Trajectory,
    *,
    urdf: str = "",
    tf_frames: TfFrames | Callable[[np.ndarray], TfFrames] | None = None,
    scene: Sequence[Mapping[str, Any]] | None = None,
    scene_frame: str = "world",
    metadata: Mapping[str, str] | None = None,
    summary: Mapping[str, Any] | None = None,
    start_time_ns: int = 0,
    tf_max_rate: float = 125.0,
) -> Path:
    """Write the trajectory and its context as a ROS 2-profile MCAP file, atomically.

    Args:
        path: Output file [path]; its directory must exist. Replaced atomically if it exists.
        traj: The trajectory.
        urdf: Robot description (URDF XML text) for /robot_description.
        tf_frames: Frame poses for /tf and /tf_static: a :class:`TfFrames` with one pose set per
            trajectory sample (or per published /tf sample), or a callable mapping the joint positions
            of the published /tf samples, (K_tf, n_dof) [rad], to a TfFrames (e.g. FK).
        scene: Scene entities for /seamplan/scene (see :func:`scene_mesh`, :func:`scene_line`,
            :func:`scene_box`, :func:`scene_sphere`, :func:`scene_cylinder`); poses in ``scene_frame``.
        scene_frame: Frame id of the scene entities.
        metadata: String facts for the ``seamplan`` metadata record (spec, robot, versions, statistics).
        summary: Summary dict (JSON-serialisable; numpy scalars/arrays allowed) stored with the file.
        start_time_ns: Epoch [ns] that trajectory time t = 0 maps to.
        tf_max_rate: Highest /tf publishing rate [Hz]; /tf uses every ceil(rate / tf_max_rate)-th sample
            (plus the last one).

    Returns:
        The output path.

    Raises:
        ExportError: The path is not writable or anything failed while writing (no partial file and no
            temp file are left behind). KeyboardInterrupt is re-raised after the same cleanup.
    """

    def write(f) -> None:
        _write(
            f,
            traj,
            urdf,
            tf_frames,
            scene or (),
            scene_frame,
            metadata or {},
            summary or {},
            int(start_time_ns),
            float(tf_max_rate),
        )

    return write_atomic(path, write)


# ----------------------------------------------------------------------------------------------
# Reader
# ----------------------------------------------------------------------------------------------


def _segment_from_json(d: Mapping) -> SegmentInfo:
    def num(v):
        return math.nan if v is None else float(v)

    return SegmentInfo(
        kind=d["kind"],
        t0=float(d["t0"]),
        t1=float(d["t1"]),
        seam=d["seam"],
        s0=num(d["s0"]),
        s1=num(d["s1"]),
        i0=-1 if d["i0"] is None else int(d["i0"]),
        i1=-1 if d["i1"] is None else int(d["i1"]),
        label=d.get("label", ""),
        detail=d.get("detail", ""),
        k0=int(d["k0"]),
        k1=int(d["k1"]),
    )


def read_mcap(path: str | os.PathLike) -> LoadedPlan:
    """Load a file written by :func:`write_mcap` back into a :class:`~pipeline.motion.trajectory.Trajectory`.

    Args:
        path: MCAP file [path].

    Returns:
        The trajectory (bit-identical arrays), URDF, metadata and summary.

    Raises:
        ExportError: The file is missing, not an MCAP file, corrupt, or lacks seamplan content.
    """
    from mcap.reader import make_reader

    p = Path(path)
    if not p.is_file():
        raise ExportError(f"{p}: no such file")
    try:
        with open(p, "rb") as f:
            reader = make_reader(f)
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            arc = None
            for att in reader.iter_attachments():
                if att.name == _ARC_ATTACHMENT:
                    arc = np.load(io.BytesIO(att.data), allow_pickle=False)
            urdf, jt, segs = "", None, []
            for _schema, channel, message in reader.iter_messages(
                topics=["/robot_description", "/joint_trajectory", "/seamplan/segments"]
            ):
                if channel.topic == "/robot_description":
                    r = _CdrReader(message.data)
                    urdf = r.string()
                elif channel.topic == "/joint_trajectory":
                    jt = _decode_joint_trajectory(message.data)
                else:
                    segs.append(json.loads(message.data))
    except ExportError:
        raise
    except Exception as err:
        raise ExportError(f"{p}: not a readable MCAP file ({one_line(err)})") from None
    if "seamplan.trajectory" not in meta:
        raise ExportError(f"{p}: metadata record 'seamplan.trajectory' missing (not written by seamplan?)")
    if jt is None:
        raise ExportError(f"{p}: topic /joint_trajectory missing")
    try:
        tmeta = meta["seamplan.trajectory"]
        rate = float(tmeta["rate_hz"])
        names, tns, q, qd, qdd = jt
        k = q.shape[0]
        t = np.arange(k) / rate
        if np.max(np.abs(tns - np.rint(t * 1e9).astype(np.int64)), initial=0) > 1:
            raise ExportError(f"{p}: /joint_trajectory time_from_start is not uniform at {rate} Hz")
        segs.sort(key=lambda d: d["index"])
        infos = tuple(_segment_from_json(d) for d in segs)
        if not infos:
            raise ExportError(f"{p}: topic /seamplan/segments missing or empty")
        seg_idx = np.zeros(k, dtype=np.int64)
        on_seam = np.zeros(k, dtype=bool)
        for i, info in enumerate(infos):
            seg_idx[info.k0 : info.k1] = i
            on_seam[info.k0 : info.k1] = info.kind == "track"
        s = np.full(k, np.nan) if arc is None else arc
        slowdowns = tuple(Slowdown(**d) for d in json.loads(tmeta.get("slowdowns", "[]")))
        traj = Trajectory(
            t=t,
            q=q,
            qd=qd,
            qdd=qdd,
            segment=seg_idx,
            on_seam=on_seam,
            s=s,
            segments=infos,
            joint_names=tuple(names),
            rate=rate,
            slowdowns=slowdowns,
        )
        summary = json.loads(meta.get("seamplan.summary", {}).get("json", "{}"))
    except ExportError:
        raise
    except Exception as err:
        raise ExportError(f"{p}: seamplan content is inconsistent ({one_line(err)})") from None
    return LoadedPlan(trajectory=traj, urdf=urdf, metadata=meta.get("seamplan", {}), summary=summary)


__all__ = [
    "FORMAT_VERSION",
    "MSGDEF_JOINT_STATE",
    "MSGDEF_JOINT_TRAJECTORY",
    "MSGDEF_STRING",
    "MSGDEF_TF_MESSAGE",
    "SCENE_TYPES",
    "SEGMENT_JSON_SCHEMA",
    "TOPICS",
    "LoadedPlan",
    "TfFrames",
    "check_writable",
    "quat_from_matrix",
    "read_mcap",
    "scene_box",
    "scene_cylinder",
    "scene_line",
    "scene_mesh",
    "scene_sphere",
    "write_mcap",
]
