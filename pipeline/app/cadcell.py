"""``seamplan plan PART.step``: a CAD part planned in a default cell (or ``--cell CELL.yaml``).

The spec is generated: the part (``workpiece: {file: PART, pose}``) with every weld joint found
automatically (``seams: [{name: joint, auto: {}}]``), in the default cell — the bundled UR5 with the
torch22 torch, a table at z = 0 (``obstacles: [{name: table, floor: {z: 0}}]``), process travel speed
8 mm/s, work angle 0, travel angle 10°, spacing 1 mm — or in the cell of ``--cell CELL.yaml``: a spec
without a workpiece file, whose robot, tool, process, obstacles, planner and output keys (and seams, if
it has any; else the automatic joints) are used, and whose ``workpiece.pose``, if given, places the part.
The cell's ``workpiece.units`` (``m``/``mm``) is the length unit of unit-less parts (STL/OBJ/PLY) and is
ignored for STEP/GLB/glTF/3MF, which carry their own; ``workpiece.scale`` and ``workpiece.tolerance``
are passed on to the part's spec.

Default placement: the part's lowest point on the table (z = 0) and the centre of its footprint (the
xy bounding box) :data:`DEFAULT_DISTANCE` in front of the robot (+x of ``base_link``), unrotated.
``--at x,y,z[,yaw]`` (mm, deg) puts the footprint centre's lowest point at (x, y, z) instead, the part
turned by yaw about the vertical through it. The generated spec is in mm and deg; it is written beside
the outputs as ``OUT.spec.yaml`` (and removed again if the plan fails), so it can be edited and
planned again; plan.json's ``spec`` names it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from pipeline.app.job import check_mcap_suffix
from pipeline.cell.cad import CAD_SUFFIXES, load_cad
from pipeline.errors import SpecError
from pipeline.geometry.transforms import rot_z
from pipeline.io.atomic import check_writable, write_atomic
from pipeline.validation import read_yaml

DEFAULT_DISTANCE = 0.45
"""Distance [m] of the part's footprint centre in front of the robot (default placement)."""

_CELL_KEYS = ("robot", "tool", "process", "obstacles", "planner", "output", "seams")


def is_cad_file(path: str | Path) -> bool:
    """True if ``path`` names a CAD part (by its suffix) rather than a spec."""
    return Path(path).suffix.lower().lstrip(".") in CAD_SUFFIXES


def parse_at(text: str) -> tuple[float, float, float, float]:
    """``--at x,y,z[,yaw]`` (mm, deg) -> (x, y, z [mm], yaw [deg]).

    Raises:
        SpecError: not 3 or 4 comma-separated finite numbers.
    """
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) not in (3, 4) or not all(math.isfinite(x) for x in v):
        raise SpecError(f"--at {text!r}: expected x,y,z[,yaw] in mm and deg (e.g. 450,0,0,90)")
    return (v[0], v[1], v[2], v[3] if len(v) == 4 else 0.0)


def _absolute(value, base: Path):
    """A path-like spec value resolved against ``base`` if it names an existing file there."""
    if isinstance(value, str) and ("/" in value or value.endswith((".yaml", ".yml"))):
        p = Path(value).expanduser()
        p = p if p.is_absolute() else base / p
        if p.exists():
            return str(p.resolve())
    return value


def part_spec_text(part: str | Path, *, cell: str | Path | None = None, at: str | None = None) -> str:
    """The generated spec (YAML text, mm/deg) that plans CAD file ``part`` (module docstring).

    Raises:
        SpecError: unreadable part (load_cad), a cell file with a workpiece file, a bad ``--at``.
    """
    part = Path(part).resolve()
    data, rep, wp = None, None, {}
    if cell is not None:
        cell = Path(cell)
        data, rep = read_yaml(cell, SpecError, "cell spec")
        if not isinstance(data, dict):
            raise SpecError(f"{cell}: a cell spec must be a mapping of keys (valid: {', '.join(_CELL_KEYS)})")
        wp = data.get("workpiece") or {}
        if not isinstance(wp, dict) or wp.get("file") is not None or wp.get("solids"):
            raise rep.error(
                ("workpiece",), "a cell spec gives no part (the part is the CAD file)", "workpiece.pose"
            )
    # the cell's workpiece.units is the unit of unit-less parts (STL/OBJ/PLY) only: STEP/GLB/3MF carry theirs
    units = wp.get("units") if not CAD_SUFFIXES.get(part.suffix.lower().lstrip("."), True) else None
    scale = wp.get("scale")
    cad = load_cad(
        part,
        units=units if isinstance(units, str) else None,
        scale=float(scale) if isinstance(scale, int | float) and not isinstance(scale, bool) else None,
    )
    lo, hi = cad.bounds
    c = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2]])  # footprint centre, lowest z [m]
    spec: dict = {
        "name": part.stem,
        "units": {"length": "mm", "angle": "deg"},
        "robot": "ur5",
        "tool": "torch22",
        "process": {"travel_speed": 8, "work_angle": 0, "travel_angle": 10, "spacing": 1},
        "obstacles": [{"name": "table", "floor": {"z": 0}}],
    }
    pose = None
    if cell is not None:
        base = cell.resolve().parent
        for k in _CELL_KEYS:
            if k in data:
                spec[k] = data[k]
        for k in ("robot", "tool"):
            spec[k] = _absolute(spec[k], base)
        for ob in spec.get("obstacles") or []:
            for v in ob.values() if isinstance(ob, dict) else ():
                if isinstance(v, dict) and "file" in v:
                    v["file"] = _absolute(v["file"], base)
        if "units" in data:
            spec["units"] = data["units"]
        pose = wp.get("pose")
    L = {"m": 1.0, "mm": 1e-3}.get(str((spec.get("units") or {}).get("length", "m")), 1e-3)
    if at is not None:
        x, y, z, yaw = parse_at(at)
        R = rot_z(math.radians(yaw))
        t = np.array([x, y, z]) * 1e-3 - R @ c
        pose = {"xyz": [round(float(v) / L, 9) for v in t], "rpy": [0, 0, yaw]}
    elif pose is None:
        t = np.array([DEFAULT_DISTANCE, 0.0, 0.0]) - c
        pose = {"xyz": [round(float(v) / L, 9) for v in t], "rpy": [0, 0, 0]}
    spec["workpiece"] = {"file": str(part), "pose": pose}
    if units is not None:
        spec["workpiece"]["units"] = units
    for k in ("scale", "tolerance"):  # passed on as given (the spec loader validates them)
        if wp.get(k) is not None:
            spec["workpiece"][k] = wp[k]
    spec.setdefault("seams", [{"name": "joint", "auto": {}}])
    order = [
        "name",
        "units",
        "robot",
        "tool",
        "workpiece",
        "seams",
        "process",
        "obstacles",
        "planner",
        "output",
    ]
    text = yaml.safe_dump({k: spec[k] for k in order if k in spec}, sort_keys=False, default_flow_style=None)
    head = (
        f"# generated by `seamplan plan {part.name}`"
        + (f" --cell {cell}" if cell else "")
        + (f" --at {at}" if at else "")
    )
    return head + "\n" + text


def write_part_spec(text: str, mcap: str | Path) -> Path:
    """The generated spec as ``OUT.spec.yaml`` beside the MCAP ``mcap``, written atomically.

    The default ``outputs/`` folder is created as the planner does. Returns the file's path.

    Raises:
        OutputPathError: ``mcap`` does not end in ``.mcap``.
        ExportError: the folder is missing or not writable (one line).
    """
    mcap = Path(mcap)
    check_mcap_suffix(mcap)
    if mcap.parent == Path("outputs"):
        mcap.parent.mkdir(exist_ok=True)
    path = check_writable(mcap.with_suffix(".spec.yaml"))
    return write_atomic(path, lambda fh: fh.write(text.encode("utf-8")))


__all__ = ["DEFAULT_DISTANCE", "is_cad_file", "parse_at", "part_spec_text", "write_part_spec"]
