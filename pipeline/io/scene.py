"""Scene entities (part, obstacles, seams) for ``/seamplan/scene``, encoded as foxglove.SceneUpdate.

Build entities with :func:`scene_mesh`, :func:`scene_line`, :func:`scene_box`, :func:`scene_sphere` and
:func:`scene_cylinder` (lengths [m], poses ``T_world`` (4, 4) in the scene frame, RGBA colours in 0..1);
:func:`encode_scene_update` turns a list of them into one protobuf message.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pipeline.geometry.quaternions import quat_from_matrix

SCENE_TYPES = ("mesh", "line", "box", "sphere", "cylinder")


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


# ----------------------------------------------------------------------------------------------
# Scene (foxglove.SceneUpdate protobuf)
# ----------------------------------------------------------------------------------------------


def file_descriptor_set(message_class) -> bytes:
    """Serialized FileDescriptorSet of a protobuf message class and its dependencies (MCAP schema data)."""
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


def encode_scene_update(scene: Sequence[Mapping], frame_id: str, stamp_ns: int) -> bytes:
    """One foxglove.SceneUpdate holding every entity of ``scene`` (in ``frame_id``, stamped ``stamp_ns``)."""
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


__all__ = [
    "SCENE_TYPES",
    "encode_scene_update",
    "file_descriptor_set",
    "scene_box",
    "scene_cylinder",
    "scene_line",
    "scene_mesh",
    "scene_sphere",
]
