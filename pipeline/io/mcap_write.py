"""Write a :class:`~pipeline.motion.trajectory.Trajectory` and its plan record as a ROS 2-profile MCAP file.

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
is stored as the attachment ``seamplan/arc_length.npy`` so :func:`read_mcap` restores it exactly; the
plan record (cell, seams, state charts) as the ``seamplan/record*`` attachments (:mod:`pipeline.io.record`).

The file is written through :func:`pipeline.io.atomic.write_atomic` (complete or not at all). Message
encoding lives in :mod:`pipeline.io.ros2` and :mod:`pipeline.io.scene`; :mod:`pipeline.io.mcap_read`
reads the file back.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.errors import ExportError
from pipeline.geometry.arrays import freeze
from pipeline.io.atomic import write_atomic
from pipeline.io.record import PlanRecord, encode_record
from pipeline.io.ros2 import (
    MSGDEF_JOINT_STATE,
    MSGDEF_JOINT_TRAJECTORY,
    MSGDEF_STRING,
    MSGDEF_TF_MESSAGE,
    encode_joint_states,
    encode_joint_trajectory,
    encode_string,
    encode_tf,
)
from pipeline.io.scene import encode_scene_update, file_descriptor_set
from pipeline.motion.trajectory import SegmentInfo, Trajectory

FORMAT_VERSION = "1"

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
        "reason": {"type": "string", "description": "why the bridge is there (bridges)"},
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
ARC_ATTACHMENT = "seamplan/arc_length.npy"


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
            raise ExportError(
                "pipeline.io.mcap_write.TfFrames: parents/children or static_parents/static_children "
                "differ in length"
            )
        T = np.array(self.Ts_parent_child, dtype=float)
        if T.ndim != 4 or T.shape[1:] != (n, 4, 4):
            raise ExportError(
                f"pipeline.io.mcap_write.TfFrames.Ts_parent_child: shape {T.shape}, expected (K, {n}, 4, 4)"
            )
        S = np.zeros((0, 4, 4)) if self.Ts_static is None else np.array(self.Ts_static, dtype=float)
        if S.shape != (m, 4, 4):
            raise ExportError(
                f"pipeline.io.mcap_write.TfFrames.Ts_static: shape {S.shape}, expected ({m}, 4, 4)"
            )
        freeze(T, S)
        object.__setattr__(self, "parents", tuple(map(str, self.parents)))
        object.__setattr__(self, "children", tuple(map(str, self.children)))
        object.__setattr__(self, "static_parents", tuple(map(str, self.static_parents)))
        object.__setattr__(self, "static_children", tuple(map(str, self.static_children)))
        object.__setattr__(self, "Ts_parent_child", T)
        object.__setattr__(self, "Ts_static", S)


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
        "reason": info.reason,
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
    record: PlanRecord | None,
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
    w.add_message(ch, t0, encode_string(urdf), t0)

    ch = channel(
        "/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", "ros2msg", MSGDEF_JOINT_TRAJECTORY
    )
    msg = encode_joint_trajectory(traj.joint_names, t0, traj.t, traj.q, traj.qd, traj.qdd)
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
            file_descriptor_set(SceneUpdate),
            "protobuf",
        )
        w.add_message(ch, t0, encode_scene_update(scene, scene_frame, t0), t0)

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
            msg = encode_tf(frames.static_parents, frames.static_children, ns[:1], frames.Ts_static[None])
            w.add_message(ch, t0, msg[0].tobytes(), t0)

    ch_js = channel("/joint_states", "sensor_msgs/msg/JointState", "ros2msg", MSGDEF_JOINT_STATE)
    ch_tf = None
    tf_msgs = None
    if frames is not None and frames.parents:
        ch_tf = channel("/tf", "tf2_msgs/msg/TFMessage", "ros2msg", MSGDEF_TF_MESSAGE)
        tf_msgs = encode_tf(frames.parents, frames.children, ns[tf_idx], Ts)
    js_msgs = encode_joint_states(traj.joint_names, ns, traj.q, traj.qd)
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
    w.add_attachment(0, t0, ARC_ATTACHMENT, "application/x-npy", arc.getvalue())
    if record is not None:
        for name, media_type, data in encode_record(record):
            w.add_attachment(0, t0, name, media_type, data)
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
    record: PlanRecord | None = None,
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
        record: The plan record (cell, seams, state charts; :mod:`pipeline.io.record`) stored as
            attachments, so that verify and report need nothing but the file.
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
            record,
        )

    return write_atomic(path, write)


__all__ = ["ARC_ATTACHMENT", "FORMAT_VERSION", "SEGMENT_JSON_SCHEMA", "TOPICS", "TfFrames", "write_mcap"]
