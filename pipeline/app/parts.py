"""A part library: which specs a batch plans, their output names, content hashes and up-to-date checks.

A *part* is one spec file, or one CAD file (the suffixes of :func:`pipeline.app.cadcell.is_cad_file`)
planned as ``seamplan plan PART --cell CELL [--at ...]`` would plan it. Its outputs in OUTDIR are
``<part>.mcap``, ``<part>.plan.json`` and the ``<part>.hash`` sidecar ``{"content_hash", "spec",
"wall_time"}`` (written last: a part is complete only when all its files exist and the sidecar's hash
equals the current content hash); a CAD part also has ``<part>.spec.yaml``, the spec generated from the
part and the cell (what its plan.json names; ``seamplan plan OUTDIR/<part>.spec.yaml`` re-plans it
alone), which must still equal the spec generated now.

Folder discovery takes spec files (``*.yaml``/``*.yml``) and CAD files, except the cell file itself, CAD
files that a discovered spec names (a spec's ``file:`` values: its workpiece or mesh files are inputs,
not parts) and generated ``OUTDIR/<part>.spec.yaml`` files of the batch's own CAD parts.

Content hash (``sha256:<hex>``) of a spec part: the spec file bytes, every workpiece mesh file
(``Solid.file``), every obstacle mesh (the loaded :class:`~pipeline.cell.model.Cell` keeps no
obstacle mesh path: its loaded vertices/faces are hashed, plus the file bytes found from the spec's
``obstacles[i].mesh.file``), the robot's ``robot.yaml`` and the URDF files next to it, the tool yaml,
and the seamplan version.
A CAD part's: the same over its generated spec (which names the CAD file, whose bytes are hashed as a
workpiece mesh file, and the cell's robot, tool and obstacle files, hashed as above), plus the cell
file's own bytes and the ``--at`` text. Code changes under an unchanged version are not seen: use
``force=True`` (``--force``) to re-plan.
"""

from __future__ import annotations

import fnmatch
import glob
import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

from pipeline.cell.cad import CAD_SUFFIXES
from pipeline.errors import ExitCode, SeamplanError

#: Spec file suffixes picked up from a folder.
SPEC_SUFFIXES = (".yaml", ".yml")
#: Summary columns, in order.
COLUMNS = (
    "part",
    "spec",
    "status",
    "reconfigurations",
    "gaps",
    "cycle_time",
    "unreachable_length",
    "wall_time",
    "error",
    "content_hash",
    "mcap",
    "plan_json",
)
STATUSES = ("ok", "skipped", "unreachable", "failed", "cancelled")
_GLOB_CHARS = set("*?[")


class BatchError(SeamplanError):
    """The batch itself cannot start: nothing to plan, a part-name clash, a bad backend choice."""

    exit_code = ExitCode.BAD_INPUT


@dataclass(frozen=True)
class Part:
    """One spec of the library and where its outputs go.

    Attributes:
        name: part name (file stem, made unique), the stem of every output file.
        spec: the spec or CAD file (absolute, as found; not symlink-resolved).
        out_dir: the output folder (absolute).
        cell: a CAD part's cell spec (``--cell``; None: the default cell). Unused for a spec part.
        at: a CAD part's ``--at x,y,z[,yaw]`` text (None: the default placement). Unused for a spec part.
    """

    name: str
    spec: Path
    out_dir: Path
    cell: Path | None = None
    at: str | None = None

    @property
    def is_cad(self) -> bool:
        """True if the part is a CAD file (planned through a generated spec) rather than a spec."""
        return Path(self.spec).suffix.lower().lstrip(".") in CAD_SUFFIXES

    @property
    def spec_file(self) -> Path:
        """What is planned: a CAD part's generated ``OUTDIR/<part>.spec.yaml``; a spec part's own spec."""
        return self.out_dir / f"{self.name}.spec.yaml" if self.is_cad else self.spec

    def spec_text(self) -> str:
        """A CAD part's generated spec text (from the CAD file, ``cell`` and ``at``).

        Raises:
            SpecError: the part does not load, a bad cell, a bad ``at``.
        """
        from pipeline.app.cadcell import part_spec_text

        return part_spec_text(self.spec, cell=self.cell, at=self.at)

    @property
    def mcap(self) -> Path:
        """``OUTDIR/<part>.mcap``."""
        return self.out_dir / f"{self.name}.mcap"

    @property
    def plan_json(self) -> Path:
        """``OUTDIR/<part>.plan.json``."""
        return self.out_dir / f"{self.name}.plan.json"

    @property
    def hash_file(self) -> Path:
        """``OUTDIR/<part>.hash`` (completion marker, written last)."""
        return self.out_dir / f"{self.name}.hash"

    def outputs(self) -> tuple[Path, ...]:
        """The files of a complete part (a CAD part's generated spec too)."""
        spec = (self.spec_file,) if self.is_cad else ()
        return (*spec, self.mcap, self.plan_json, self.hash_file)


@dataclass(frozen=True)
class PartResult:
    """One summary row.

    Attributes:
        part: part name.
        spec: spec file path.
        status: one of :data:`STATUSES`.
        reconfigurations: total arm reconfigurations (None unless ok/skipped).
        gaps: unreachable gaps in the seams (None unless ok/skipped).
        cycle_time: trajectory duration [s] (None unless ok/skipped).
        unreachable_length: seam length that cannot be welded [m] (None unless ok/skipped).
        wall_time: time the part's planning took [s] (skipped: the run that produced the outputs).
        error: one-line error message ("" unless failed/cancelled).
        content_hash: ``sha256:<hex>`` of the inputs ("" if it could not be computed).
        mcap: MCAP file name inside OUTDIR ("" unless ok/skipped).
        plan_json: plan.json file name inside OUTDIR ("" unless ok/skipped).
    """

    part: str
    spec: str
    status: str
    reconfigurations: int | None = None
    gaps: int | None = None
    cycle_time: float | None = None
    unreachable_length: float | None = None
    wall_time: float | None = None
    error: str = ""
    content_hash: str = ""
    mcap: str = ""
    plan_json: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"PartResult.status must be one of {', '.join(STATUSES)}, got {self.status!r}")

    def row(self) -> dict:
        """The row as a JSON-ready dict (keys = :data:`COLUMNS`)."""
        return asdict(self)


def is_part_file(path: Path) -> bool:
    """A spec (``*.yaml``/``*.yml``) or a CAD file (:data:`~pipeline.cell.cad.CAD_SUFFIXES`), by suffix."""
    suffix = path.suffix.lower()
    return suffix in SPEC_SUFFIXES or suffix.lstrip(".") in CAD_SUFFIXES


def _named_files(spec: Path) -> set[str]:
    """Real paths of the files a spec names (``file:`` values, relative to the spec); {} if unreadable."""
    import yaml

    try:
        data = yaml.safe_load(spec.read_text(encoding="utf-8"))
    except Exception:  # noqa: BLE001 - an unreadable spec names nothing (its part fails on its own)
        return set()
    out: set[str] = set()
    stack = [data]
    while stack:
        d = stack.pop()
        if isinstance(d, dict):
            for k, v in d.items():
                if k == "file" and isinstance(v, str):
                    q = Path(v).expanduser()
                    out.add(os.path.realpath(q if q.is_absolute() else spec.parent / q))
                else:
                    stack.append(v)
        elif isinstance(d, list):
            stack.extend(d)
    return out


def discover_specs(
    source: str | os.PathLike,
    *,
    recursive: bool = False,
    cell: str | os.PathLike | None = None,
    out_dir: str | os.PathLike | None = None,
) -> list[Path]:
    """The parts of a folder (spec files ``*.yaml``/``*.yml`` and CAD files), a glob, or a single file.

    Args:
        source: a folder, a glob (``**`` allowed) or one file.
        recursive: also search sub-folders of a folder source.
        cell: the batch's ``--cell`` file: never a part itself.
        out_dir: the batch's OUTDIR: its generated ``<part>.spec.yaml`` of a found CAD part are no parts.

    Returns:
        Absolute paths, sorted, without duplicates (same real file), without the CAD files a found spec
        names (``file:`` values: meshes of a spec are its inputs). Entries that are not directories are
        kept even if unreadable (e.g. a symlink loop), so they are reported as failed parts.

    Raises:
        BatchError: nothing matched.
    """
    s = os.fspath(source)
    p = Path(s).expanduser()
    if p.is_dir():
        pattern = "**/*" if recursive else "*"
        found = [q for q in p.glob(pattern) if is_part_file(q) and not q.is_dir()]
        if not found:
            more = "" if recursive else " (add --recursive to search sub-folders)"
            raise BatchError(
                f"{p}: no spec files ({', '.join('*' + x for x in SPEC_SUFFIXES)}) or CAD files "
                f"({', '.join('*.' + x for x in CAD_SUFFIXES)}) in this folder{more}"
            )
    elif _GLOB_CHARS & set(s):
        found = [Path(m) for m in _glob(os.path.expanduser(s)) if not Path(m).is_dir()]
        if not found:
            raise BatchError(f"{s}: the glob matched no spec file (valid: a folder, a glob, or a spec file)")
    elif p.is_file() or p.is_symlink():
        found = [p]
    else:
        raise BatchError(
            f"{s}: no such folder or file, and not a glob (valid: a folder, a glob, or a spec file)"
        )
    out: dict[str, Path] = {}
    for q in sorted(found):  # of two names for one file, the first in sort order is kept
        out.setdefault(os.path.realpath(q), Path(os.path.abspath(q)))
    drop: set[str] = set()
    if cell is not None:
        drop.add(os.path.realpath(cell))
    specs = [q for q in out.values() if q.suffix.lower() in SPEC_SUFFIXES]
    cad_stems = {q.stem for q in out.values() if q.suffix.lower() not in SPEC_SUFFIXES}
    if cad_stems:
        for q in specs:
            drop |= _named_files(q)
    if out_dir is not None:
        od = os.path.realpath(out_dir)
        for q in specs:
            if q.name.endswith(".spec.yaml") and q.name[: -len(".spec.yaml")] in cad_stems:
                if os.path.dirname(os.path.realpath(q)) == od:
                    drop.add(os.path.realpath(q))
    kept = sorted(q for r, q in out.items() if r not in drop)
    if not kept:
        raise BatchError(f"{s}: nothing to plan (the only files found are the cell or inputs of specs)")
    return kept


def _match(pat: list[str], names: list[str]) -> bool:
    """Do path components ``names`` match glob components ``pat`` (``**`` = zero or more folders)?"""
    if not pat:
        return not names
    if pat[0] == "**":
        return any(_match(pat[1:], names[i:]) for i in range(len(names) + 1))
    return bool(names) and fnmatch.fnmatchcase(names[0], pat[0]) and _match(pat[1:], names[1:])


def _glob(pattern: str) -> list[str]:
    """``glob.glob(pattern, recursive=True)``, but each real folder is visited once under ``**``.

    :func:`glob.glob` follows directory symlinks under ``**`` without noticing loops (a folder with a
    link to itself or a parent): it runs until paths get too long. Here a ``**`` pattern is matched
    while walking its fixed leading folder with ``os.walk(followlinks=True)``, skipping every folder
    whose real path was seen before, so each spec turns up once. Hidden names (``.x``) are not matched
    by wildcards, as in :mod:`glob`.
    """
    if "**" not in pattern:
        return glob.glob(pattern)
    parts = pattern.split(os.sep)
    k = next(i for i, q in enumerate(parts) if _GLOB_CHARS & set(q))
    root = os.sep.join(parts[:k]) or ("/" if pattern.startswith(os.sep) else ".")
    if pattern.startswith(os.sep) and k == 1:
        root = os.sep
    pat = [q for q in parts[k:] if q]
    seen: set[str] = set()
    out = []
    for d, dirs, files in os.walk(root, followlinks=True):
        real = os.path.realpath(d)
        if real in seen:
            dirs[:] = []
            continue
        seen.add(real)
        dirs[:] = sorted(x for x in dirs if not x.startswith("."))
        rel_dir = os.path.relpath(d, root)
        base = [] if rel_dir == "." else rel_dir.split(os.sep)
        for name in [*dirs, *files]:
            if not name.startswith(".") and _match(pat, [*base, name]):
                out.append(os.path.join(d, name))
    return out


def name_parts(
    specs: Iterable[Path],
    out_dir: str | os.PathLike,
    *,
    cell: str | os.PathLike | None = None,
    at: str | None = None,
) -> list[Part]:
    """Give each spec or CAD file a unique part name: its stem, or ``<dirs>__<stem>`` when stems collide.

    CAD parts get ``cell`` (absolute) and ``at``.

    Colliding stems (same stem in different folders) are prefixed with their folder path relative to
    the colliding specs' common folder (``a/tee.yaml``, ``b/tee.yaml`` -> ``a__tee``, ``b__tee``).

    Raises:
        BatchError: two files still map to one name (e.g. ``tee.yaml`` and ``tee.yml``, or ``tee.step``
            and ``tee.yaml``, in one folder).
    """
    specs = list(specs)
    cell = None if cell is None else Path(os.path.abspath(os.fspath(cell)))
    out = Path(os.path.abspath(os.fspath(out_dir)))
    by_stem: dict[str, list[Path]] = {}
    for sp in specs:
        by_stem.setdefault(sp.stem, []).append(sp)
    names: dict[Path, str] = {}
    for stem, group in by_stem.items():
        if len(group) == 1:
            names[group[0]] = stem
            continue
        common = Path(os.path.commonpath([str(g.parent) for g in group]))
        for g in group:
            rel = g.parent.relative_to(common).parts
            names[g] = "__".join([*rel, stem])
    seen: dict[str, Path] = {}
    for sp in specs:
        n = names[sp]
        if n in seen:
            raise BatchError(
                f"{sp}: part name '{n}' is also the name of {seen[n]}; rename one of the two files"
            )
        seen[n] = sp
    parts = (Part(names[sp], sp, out) for sp in specs)
    return sorted(
        (Part(p.name, p.spec, out, cell, at) if p.is_cad else p for p in parts), key=lambda p: p.name
    )


# ----------------------------------------------------------------------------------------------
# content hash
# ----------------------------------------------------------------------------------------------


def _robot_files(cell) -> list[Path]:
    from pipeline.errors import RobotModelError
    from pipeline.robot.description import read_robot_spec, resolve_model_file

    robot_yaml = Path(resolve_model_file(cell.robot, "robot")).resolve()
    files = [robot_yaml, *sorted(robot_yaml.parent.glob("*.urdf"))]
    try:  # a calibration file the robot file names (planning reports a bad robot file itself)
        cal = read_robot_spec(robot_yaml).calibration
    except RobotModelError:
        cal = None
    if cal is not None and cal.source is not None:
        files.append(cal.source)
    files.append(Path(resolve_model_file(cell.tool, "tool")).resolve())
    return files


def _obstacle_mesh_files(source: Path) -> list[Path]:
    """Obstacle mesh files named in a (valid) spec, resolved as spec.py does (relative to the spec)."""
    import yaml

    data = yaml.safe_load(source.read_text(encoding="utf-8")) or {}
    out = []
    for o in data.get("obstacles") or []:
        mesh = o.get("mesh") if isinstance(o, dict) else None
        if isinstance(mesh, dict) and isinstance(mesh.get("file"), str):
            p = Path(mesh["file"]).expanduser()
            out.append((p if p.is_absolute() else source.parent / p).resolve())
    return out


def content_hash(spec: str | os.PathLike, extra: Iterable[tuple[str, bytes]] = ()) -> str:
    """``sha256:<hex>`` over everything a plan of ``spec`` depends on (see the module docstring).

    Args:
        spec: the spec file.
        extra: more (tag, bytes) inputs (a CAD part's cell file and ``--at``).

    Raises:
        SeamplanError: the spec (or a file it names) cannot be loaded.
    """
    from pipeline import __version__
    from pipeline.cell.load import load_spec

    cell = load_spec(spec)
    h = hashlib.sha256()

    def add(tag: str, data: bytes) -> None:
        h.update(tag.encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)

    add("seamplan", __version__.encode())
    add("spec", Path(cell.source).read_bytes())
    for s in cell.solids:
        if s.file is not None:
            add(f"solid:{s.name}", Path(s.file).read_bytes())
    for o in cell.obstacles:
        if o.kind == "mesh":
            add(f"obstacle:{o.name}", o.vertices.tobytes() + o.faces.tobytes())
    for f in _obstacle_mesh_files(Path(cell.source)):
        add(f"obstacle-file:{f.name}", f.read_bytes())
    for f in _robot_files(cell):
        add(f"model:{f.name}", f.read_bytes())
    for tag, data in extra:
        add(tag, data)
    return "sha256:" + h.hexdigest()


def part_hash(part: Part) -> str:
    """The content hash of a part: its spec's; a CAD part's over its generated ``part.spec_file``.

    A CAD part's generated spec must already be written (:meth:`Part.spec_text`); the cell file's bytes
    and the ``--at`` text are added.

    Raises:
        SeamplanError: the spec (or a file it names) cannot be loaded.
        OSError: a CAD part's generated spec or cell file cannot be read.
    """
    if not part.is_cad:
        return content_hash(part.spec)
    extra = [("cad", Path(part.spec).read_bytes()), ("at", (part.at or "").encode())]
    if part.cell is not None:
        extra.append(("cell", Path(part.cell).read_bytes()))
    return content_hash(part.spec_file, extra)


def _read_sidecar(part: Part) -> dict | None:
    try:
        d = json.loads(part.hash_file.read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) and isinstance(d.get("content_hash"), str) else None


def _read_plan(part: Part) -> dict | None:
    try:
        d = json.loads(part.plan_json.read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) else None


def row_from_plan(part: Part, status: str, summary: dict, chash: str, wall: float | None) -> PartResult:
    """The summary row of a part from its plan.json content ``summary``."""
    return PartResult(
        part=part.name,
        spec=str(part.spec),
        status=status,
        reconfigurations=int(summary["reconfigurations"]),
        gaps=int(summary["gaps"]),
        cycle_time=float(summary["cycle_time"]),
        unreachable_length=float(summary["unreachable_length"]),
        wall_time=None if wall is None else round(float(wall), 4),
        content_hash=chash,
        mcap=part.mcap.name,
        plan_json=part.plan_json.name,
    )


def previous_wall(part: Part) -> float:
    """Wall time [s] of the part's last plan (from its sidecar), inf if unknown: slow parts start first."""
    side = _read_sidecar(part)
    w = side.get("wall_time") if side else None
    return float(w) if isinstance(w, int | float) else float("inf")


def embedded_summary(mcap: Path) -> dict | None:
    """The ``seamplan.summary`` metadata of a complete, readable MCAP file, else None.

    Cheap for any file size: reads the header, the footer and the summary section, checks that every
    chunk, attachment and metadata record the summary indexes lies inside the file before the summary
    section (a truncated or emptied file has no footer; a file cut and padded has indexes pointing past
    its data), then seeks to the metadata records only. Chunk contents are not read (a bit flip inside
    a chunk is not detected: ``seamplan verify`` reads everything).
    """
    from mcap.reader import FOOTER_SIZE, MAGIC_SIZE, make_reader
    from mcap.writer import MCAP0_MAGIC

    try:
        size = mcap.stat().st_size
        with mcap.open("rb") as f:
            reader = make_reader(f)
            reader.get_header()
            summ = reader.get_summary()
            if summ is None:
                return None
            f.seek(-(FOOTER_SIZE + MAGIC_SIZE), os.SEEK_END)
            tail = f.read(FOOTER_SIZE + MAGIC_SIZE)  # footer: opcode(1) length(8) summary_start(8) ...
            summary_start = int.from_bytes(tail[9:17], "little")
            if tail[-MAGIC_SIZE:] != MCAP0_MAGIC or not 0 < summary_start < size:
                return None
            spans = [(c.chunk_start_offset, c.chunk_length) for c in summ.chunk_indexes]
            spans += [(a.offset, a.length) for a in summ.attachment_indexes]
            spans += [(m.offset, m.length) for m in summ.metadata_indexes]
            if any(o < 8 or o + n > summary_start for o, n in spans):
                return None
            for rec in reader.iter_metadata():
                if rec.name == "seamplan.summary":
                    d = json.loads(rec.metadata["json"])
                    return d if isinstance(d, dict) else None
    except Exception:  # noqa: BLE001 - any read error: not a complete MCAP
        return None
    return None


def _plan_json_sha256(part: Part) -> str | None:
    try:
        return "sha256:" + hashlib.sha256(part.plan_json.read_bytes()).hexdigest()
    except OSError:
        return None


def sidecar(part: Part, chash: str, wall: float) -> dict:
    """The ``<part>.hash`` content for freshly written outputs.

    The content hash, the spec, the wall time, and what binds the three files together (the plan.json's
    sha256 and the MCAP's size).
    """
    return {
        "content_hash": chash,
        "spec": str(part.spec),
        "wall_time": round(float(wall), 4),
        "plan_json_sha256": _plan_json_sha256(part),
        "mcap_size": part.mcap.stat().st_size,
    }


def outputs_intact(part: Part, side: dict, summary: dict) -> bool:
    """Do the part's MCAP, plan.json and sidecar belong together and read completely?

    The sidecar records the plan.json sha256 and the MCAP size it was written with; the MCAP reads
    (header, footer, summary section, indexes inside the file) and embeds this plan.json's summary
    (:func:`pipeline.io.plan_json.without_timings` of it, as ``seamplan inspect`` checks).
    """
    from pipeline.io.plan_json import without_timings

    if side.get("plan_json_sha256") != _plan_json_sha256(part):
        return False
    try:
        if side.get("mcap_size") != part.mcap.stat().st_size:
            return False
    except OSError:
        return False
    embedded = embedded_summary(part.mcap)
    return embedded is not None and without_timings(summary) == embedded


def is_unreachable(summary: dict) -> bool:
    """A plan with nothing to weld (``seamplan plan`` exits 7): no seam length is welded."""
    return float(summary.get("welded_length", 0.0)) == 0.0 and float(summary.get("seam_length", 0.0)) > 0.0


def cached_result(part: Part) -> PartResult | None:
    """The row of a part whose outputs are complete and up to date, else None.

    Status ``skipped``, or ``unreachable`` if its plan welds nothing (it stays counted in the exit code).

    Complete: its files exist (:meth:`Part.outputs`), a CAD part's generated spec equals the one generated
    now, the sidecar reads and its content hash equals the current one, and
    the files are intact and belong together (:func:`outputs_intact`). Never raises: any doubt (missing,
    emptied or truncated file, another part's plan.json, spec that no longer loads) means "re-plan".
    """
    if not all(f.is_file() for f in part.outputs()):
        return None
    side = _read_sidecar(part)
    summary = _read_plan(part)
    if side is None or summary is None:
        return None
    try:
        if part.is_cad and part.spec_file.read_text(encoding="utf-8") != part.spec_text():
            return None  # the generated spec changed (part, cell or --at) or was edited
        now = part_hash(part)
        if now != side["content_hash"] or not outputs_intact(part, side, summary):
            return None
        status = "unreachable" if is_unreachable(summary) else "skipped"
        return row_from_plan(part, status, summary, now, side.get("wall_time"))
    except Exception:  # noqa: BLE001 - e.g. a spec that became invalid: the worker reports it
        return None


# ----------------------------------------------------------------------------------------------
# the task (runs in a worker process: pool or Dask)
# ----------------------------------------------------------------------------------------------


__all__ = [
    "COLUMNS",
    "SPEC_SUFFIXES",
    "STATUSES",
    "BatchError",
    "Part",
    "PartResult",
    "cached_result",
    "content_hash",
    "discover_specs",
    "embedded_summary",
    "is_part_file",
    "is_unreachable",
    "name_parts",
    "outputs_intact",
    "part_hash",
    "previous_wall",
    "row_from_plan",
    "sidecar",
]
