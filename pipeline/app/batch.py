"""Part libraries: plan every spec of a folder (or glob), locally in a process pool or on Dask distributed.

``run_batch(source, out_dir)`` plans each spec with :func:`pipeline.app.job.run_plan` and writes, per part
(part = the spec file stem):

* ``OUTDIR/<part>.mcap`` and ``OUTDIR/<part>.plan.json`` (what ``seamplan plan`` writes);
* ``OUTDIR/<part>.hash``: a small JSON sidecar ``{"content_hash", "spec", "wall_time"}`` written
  atomically AFTER the other two. A part is complete only when all three exist and the sidecar's hash
  equals the current content hash, so a crash between files never looks complete;

and, at the end of every run (also after Ctrl-C), ``OUTDIR/summary.csv`` + ``OUTDIR/summary.json``
with one row per part (:data:`COLUMNS`). Every file goes through :func:`pipeline.io.atomic.write_atomic`
(``O_TMPFILE``: a file appears only when complete; SIGKILL leaves nothing partial).

Status of a part: ``ok`` (planned in this run), ``skipped`` (outputs of an earlier run are complete and
the content hash is unchanged: nothing is rewritten), ``failed`` (its one-line error is in ``error``:
the :class:`~pipeline.errors.SeamplanError` message, or ``Type: message`` for an unexpected exception;
stale outputs of that part are removed so OUTDIR matches the summary), ``cancelled`` (the batch was
interrupted before the part finished). A failing part never stops the batch.

Content hash (``sha256:<hex>``): the spec file bytes, every workpiece mesh file (``Solid.file``), every
obstacle mesh (the loaded :class:`~pipeline.cell.model.Cell` keeps no obstacle mesh path: its loaded
vertices/faces are hashed, plus the file bytes found from the spec's ``obstacles[i].mesh.file``),
the robot's ``robot.yaml`` and the URDF files next to it, the tool yaml, and the seamplan version.
Code changes under an unchanged version are not seen: use ``force=True`` (``--force``) to re-plan.

Backends: a local :class:`concurrent.futures.ProcessPoolExecutor` (spawn context, ``jobs`` workers,
default ``os.cpu_count()``; workers die with the batch process, even on SIGKILL); ``scheduler="tcp://host:port"``
connects a :class:`dask.distributed.Client` to a running scheduler (its workers must see the spec and
output folders at the same paths, e.g. a shared file system; ``jobs`` is ignored);
``scheduler="local-cluster"`` starts a :class:`dask.distributed.LocalCluster` (``jobs`` worker
processes, one thread each, loopback, no dashboard). The same task function, :func:`plan_part`, runs on
every backend; within one process it plans one part at a time (OMPL's RNG is process-global).

One batch at a time per OUTDIR: the folder itself is ``flock``-ed (no lock file; released on any death).

Exit codes of ``seamplan batch``: 0 every part ok or skipped; :data:`EXIT_PART_FAILED` (6) at least one
part failed (the others are complete); 2 bad batch input (nothing matched, name clash, bad
``--scheduler``/``--jobs``, scheduler unreachable); 4 OUTDIR not usable (a file, under a file, not
writable, in use by another batch); 130 interrupted (summary written, unfinished parts ``cancelled``).
"""

from __future__ import annotations

import csv
import glob
import hashlib
import io
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

from pipeline.errors import ExportError, SeamplanError
from pipeline.io.atomic import one_line, write_atomic

#: Exit code of ``seamplan batch`` when at least one part failed.
EXIT_PART_FAILED = 6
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
STATUSES = ("ok", "skipped", "failed", "cancelled")
LOCAL_CLUSTER = "local-cluster"
#: Dask settings for ``local-cluster``: each worker plans one part at a time in a thread while its event
#: loop shares the GIL, so its periodic chores are slowed down (defaults: profiler every 10 ms, loop tick
#: 20 ms, memory monitor 100 ms, system monitor 500 ms).
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
}
#: Seconds to wait for a ``--scheduler tcp://...`` connection.
CONNECT_TIMEOUT = 15.0

_PLAN_LOCK = threading.Lock()  # one plan at a time per process (OMPL seeds a process-global RNG)
_GLOB_CHARS = set("*?[")


class BatchError(SeamplanError):
    """The batch itself cannot start: nothing to plan, a part-name clash, a bad backend choice."""

    exit_code = 2


class PartsFailed(SeamplanError):
    """Some parts failed (the batch finished the others); the CLI exits :data:`EXIT_PART_FAILED`."""

    exit_code = EXIT_PART_FAILED


@dataclass(frozen=True)
class Part:
    """One spec of the library and where its outputs go.

    Attributes:
        name: part name (spec stem, made unique), the stem of every output file.
        spec: the spec file (absolute, as found; not symlink-resolved).
        out_dir: the output folder (absolute).
    """

    name: str
    spec: Path
    out_dir: Path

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

    def outputs(self) -> tuple[Path, Path, Path]:
        """The three files of a complete part."""
        return (self.mcap, self.plan_json, self.hash_file)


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


@dataclass(frozen=True)
class BatchResult:
    """What a batch run did.

    Attributes:
        rows: one result per part, in part-name order.
        summary: the ``summary.json`` content.
        summary_csv: path of ``summary.csv``.
        summary_json: path of ``summary.json``.
    """

    rows: tuple[PartResult, ...]
    summary: dict
    summary_csv: Path
    summary_json: Path

    def count(self, status: str) -> int:
        """Number of parts with ``status``."""
        return sum(r.status == status for r in self.rows)

    @property
    def exit_code(self) -> int:
        """0 if no part failed or was cancelled, else :data:`EXIT_PART_FAILED`."""
        return EXIT_PART_FAILED if any(r.status in ("failed", "cancelled") for r in self.rows) else 0

    def raise_for_failures(self) -> None:
        """Raise :class:`PartsFailed` (one line, exit code 6) if any part failed."""
        bad = [r.part for r in self.rows if r.status in ("failed", "cancelled")]
        if bad:
            shown = ", ".join(bad[:5]) + (f", ... (+{len(bad) - 5})" if len(bad) > 5 else "")
            raise PartsFailed(
                f"{self.summary_csv}: {len(bad)} of {len(self.rows)} parts failed ({shown}); "
                "their errors are in the 'error' column"
            )


# ----------------------------------------------------------------------------------------------
# discovery and naming
# ----------------------------------------------------------------------------------------------


def discover_specs(source: str | os.PathLike, *, recursive: bool = False) -> list[Path]:
    """The spec files of a folder (``*.yaml``/``*.yml``), a glob pattern, or a single spec file.

    Args:
        source: a folder, a glob (``**`` allowed) or one file.
        recursive: also search sub-folders of a folder source.

    Returns:
        Absolute paths, sorted, without duplicates (same real file). Entries that are not directories
        are kept even if unreadable (e.g. a symlink loop), so they are reported as failed parts.

    Raises:
        BatchError: nothing matched.
    """
    s = os.fspath(source)
    p = Path(s).expanduser()
    if p.is_dir():
        pattern = "**/*" if recursive else "*"
        found = [q for q in p.glob(pattern) if q.suffix.lower() in SPEC_SUFFIXES and not q.is_dir()]
        if not found:
            more = "" if recursive else " (add --recursive to search sub-folders)"
            raise BatchError(
                f"{p}: no spec files ({', '.join('*' + x for x in SPEC_SUFFIXES)}) in this folder{more}"
            )
    elif _GLOB_CHARS & set(s):
        found = [Path(m) for m in glob.glob(os.path.expanduser(s), recursive=True) if not Path(m).is_dir()]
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
    return sorted(out.values())


def name_parts(specs: Iterable[Path], out_dir: str | os.PathLike) -> list[Part]:
    """Give each spec a unique part name: its stem, or ``<parent dirs>__<stem>`` when stems collide.

    Colliding stems (same stem in different folders) are prefixed with their folder path relative to
    the colliding specs' common folder (``a/tee.yaml``, ``b/tee.yaml`` -> ``a__tee``, ``b__tee``).

    Raises:
        BatchError: two specs still map to one name (e.g. ``tee.yaml`` and ``tee.yml`` in one folder).
    """
    specs = list(specs)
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
                f"{sp}: part name '{n}' is also the name of {seen[n]}; rename one of the spec files"
            )
        seen[n] = sp
    return sorted((Part(names[sp], sp, out) for sp in specs), key=lambda p: p.name)


# ----------------------------------------------------------------------------------------------
# content hash
# ----------------------------------------------------------------------------------------------


def _robot_files(cell) -> list[Path]:
    from pipeline.robot.description import resolve_model_file

    robot_yaml = Path(resolve_model_file(cell.robot, "robot")).resolve()
    files = [robot_yaml, *sorted(robot_yaml.parent.glob("*.urdf"))]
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


def content_hash(spec: str | os.PathLike) -> str:
    """``sha256:<hex>`` over everything a plan of ``spec`` depends on (see the module docstring).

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
    return "sha256:" + h.hexdigest()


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


def _row_from_plan(part: Part, status: str, summary: dict, chash: str, wall: float | None) -> PartResult:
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


def _previous_wall(part: Part) -> float:
    side = _read_sidecar(part)
    w = side.get("wall_time") if side else None
    return float(w) if isinstance(w, int | float) else float("inf")


def cached_result(part: Part) -> PartResult | None:
    """The ``skipped`` row of a part whose outputs are complete and up to date, else None.

    Never raises: any doubt (missing file, unreadable sidecar, spec that no longer loads) means
    "re-plan".
    """
    if not all(f.is_file() for f in part.outputs()):
        return None
    side = _read_sidecar(part)
    summary = _read_plan(part)
    if side is None or summary is None:
        return None
    try:
        now = content_hash(part.spec)
        if now != side["content_hash"]:
            return None
        return _row_from_plan(part, "skipped", summary, now, side.get("wall_time"))
    except Exception:  # noqa: BLE001 - e.g. a spec that became invalid: the worker reports it
        return None


# ----------------------------------------------------------------------------------------------
# the task (runs in a worker process: pool or Dask)
# ----------------------------------------------------------------------------------------------

_PR_SET_PDEATHSIG = 1


def _die_with(parent_pid: int | None) -> None:
    """Linux: get SIGKILL when the batch process dies (if it is this process's parent)."""
    if not parent_pid or os.getppid() != parent_pid or not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def _init_worker(parent_pid: int) -> None:
    """Process-pool initializer: die with the batch, one BLAS thread, warm imports."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    _die_with(parent_pid)
    import pipeline.app.job  # noqa: F401 - import pinocchio/coal/OMPL once per worker


def _failed(part: Part, error: str, chash: str = "", wall: float | None = None) -> PartResult:
    return PartResult(
        part=part.name,
        spec=str(part.spec),
        status="failed",
        wall_time=None if wall is None else round(wall, 4),
        error=" ".join(str(error).split()) or "failed (no message)",
        content_hash=chash,
    )


def _remove_outputs(part: Part) -> None:
    for f in (part.hash_file, part.mcap, part.plan_json):
        try:
            f.unlink(missing_ok=True)
        except OSError:
            pass


def plan_part(part: Part, parent_pid: int | None = None) -> PartResult:
    """Plan one part and write its three files; never raises for a bad part (returns ``failed``).

    The old sidecar is removed first, so outputs that are being replaced never look complete.

    Args:
        part: the part to plan.
        parent_pid: pid of the batch process; a worker whose parent it is dies with it (Linux).
    """
    _die_with(parent_pid)
    from pipeline.app.job import run_plan

    t0 = time.perf_counter()
    chash = ""
    with _PLAN_LOCK:
        try:
            chash = content_hash(part.spec)
            part.hash_file.unlink(missing_ok=True)
            result = run_plan(part.spec, part.mcap)
            wall = time.perf_counter() - t0
            side = {"content_hash": chash, "spec": str(part.spec), "wall_time": round(wall, 4)}
            text = (json.dumps(side, indent=2) + "\n").encode()
            write_atomic(part.hash_file, lambda f: f.write(text))
            return _row_from_plan(part, "ok", result.summary, chash, wall)
        except SeamplanError as err:
            msg = str(err)
        except Exception as err:  # noqa: BLE001 - a failing part never stops the batch
            msg = one_line(err)
        _remove_outputs(part)
        return _failed(part, msg, chash, time.perf_counter() - t0)


# ----------------------------------------------------------------------------------------------
# backends
# ----------------------------------------------------------------------------------------------

Task = Callable[[Part, "int | None"], PartResult]
OnRow = Callable[[PartResult], None]


def _terminate_workers(ex) -> None:
    """SIGTERM the pool's worker processes (the executor has no public way; 3.11 keeps ``_processes``)."""
    for proc in list((getattr(ex, "_processes", None) or {}).values()):
        try:
            proc.terminate()
        except (OSError, AttributeError):
            pass


def _run_pool(parts: list[Part], jobs: int, on_row: OnRow, task: Task) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("spawn")
    me = os.getpid()
    crashed: list[Part] = []
    with ProcessPoolExecutor(
        max_workers=max(1, min(jobs, len(parts))), mp_context=ctx, initializer=_init_worker, initargs=(me,)
    ) as ex:
        futs = {ex.submit(task, p, me): p for p in parts}
        try:
            for f in as_completed(futs):
                p = futs[f]
                try:
                    on_row(f.result())
                except BrokenProcessPool:
                    crashed.append(p)
                except Exception as err:  # noqa: BLE001
                    on_row(_failed(p, one_line(err)))
        except BaseException:  # Ctrl-C: stop now (outputs are atomic), do not wait for running plans
            _terminate_workers(ex)
            ex.shutdown(wait=True, cancel_futures=True)
            raise
    # a worker died (segfault, OOM kill): every unfinished part got BrokenProcessPool; re-run each
    # alone in a fresh one-worker pool so only the culprit fails
    for p in sorted(crashed, key=lambda q: q.name):
        with ProcessPoolExecutor(
            max_workers=1, mp_context=ctx, initializer=_init_worker, initargs=(me,)
        ) as ex:
            try:
                on_row(ex.submit(task, p, me).result())
            except BrokenProcessPool as err:
                on_row(_failed(p, f"worker process died while planning this part ({one_line(err)})"))
            except Exception as err:  # noqa: BLE001
                on_row(_failed(p, one_line(err)))


def _dask_client(scheduler: str, jobs: int):
    try:
        from distributed import Client, LocalCluster
    except ImportError as err:
        raise BatchError(
            f"--scheduler {scheduler}: dask.distributed is not installed ({one_line(err)})"
        ) from None
    if scheduler == LOCAL_CLUSTER:
        import dask

        with dask.config.set(LOCAL_CLUSTER_CONFIG):
            cluster = LocalCluster(
                n_workers=jobs,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        return Client(cluster), cluster
    if "://" not in scheduler:
        raise BatchError(
            f"--scheduler {scheduler}: not a scheduler address (valid: tcp://HOST:PORT, tls://HOST:PORT, "
            f"{LOCAL_CLUSTER})"
        )
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError, ValueError) as err:
        raise BatchError(
            f"--scheduler {scheduler}: cannot connect to a Dask scheduler ({one_line(err)})"
        ) from None


def _run_dask(parts: list[Part], scheduler: str, jobs: int, on_row: OnRow, task: Task) -> None:
    from distributed import as_completed

    client, cluster = _dask_client(scheduler, jobs)
    me = os.getpid() if cluster is not None else None  # remote workers do not die with us
    try:
        token = f"{os.getpid()}-{time.time_ns()}"
        futs = {
            client.submit(task, p, me, key=f"seamplan-batch-{p.name}-{token}", pure=False): p for p in parts
        }
        try:
            for f in as_completed(futs):
                p = futs[f]
                try:
                    on_row(f.result())
                except Exception as err:  # noqa: BLE001 - e.g. KilledWorker after repeated worker deaths
                    on_row(_failed(p, one_line(err)))
        except BaseException:
            client.cancel(list(futs))
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ----------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------


def prepare_out_dir(out_dir: str | os.PathLike) -> Path:
    """Create OUTDIR if needed and check it is a writable folder; returns it absolute.

    Raises:
        ExportError: OUTDIR is a file, lies under a file, cannot be created or is not writable.
    """
    out = Path(os.path.abspath(os.path.expanduser(os.fspath(out_dir))))
    if out.exists() and not out.is_dir():
        raise ExportError(
            f"{out}: output folder path is an existing file (valid: a folder, created if missing)"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ExportError(f"{out}: output folder path is an existing file (valid: a folder)") from None
    except NotADirectoryError:
        raise ExportError(
            f"{out}: cannot create the output folder: a parent is a file, not a folder"
        ) from None
    except OSError as err:
        raise ExportError(f"{out}: cannot create the output folder ({one_line(err)})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ExportError(f"{out}: output folder is not writable")
    return out


def sweep_stale_temps(out_dir: Path) -> list[Path]:
    """Remove named temp files (``.<name>.<pid>.<hex>.seamplan-tmp``) of dead processes in OUTDIR.

    Only used where ``O_TMPFILE`` is unsupported; on ext4/tmpfs/xfs temp files are anonymous.
    """
    removed = []
    for cand in out_dir.glob(".*.seamplan-tmp"):
        bits = cand.name.split(".")
        try:
            pid = int(bits[-3])
            os.kill(pid, 0)
        except ProcessLookupError:
            cand.unlink(missing_ok=True)
            removed.append(cand)
        except (ValueError, IndexError, PermissionError, OSError):
            pass
    return removed


def write_summary(out_dir: Path, rows: list[PartResult], meta: dict) -> tuple[dict, Path, Path]:
    """Write ``summary.csv`` and ``summary.json`` atomically; returns (summary dict, csv path, json path)."""
    counts = {s: sum(r.status == s for r in rows) for s in STATUSES}
    summary = {**meta, "counts": counts, "columns": list(COLUMNS), "parts": [r.row() for r in rows]}
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.row().items()})
    csv_bytes = buf.getvalue().encode()
    json_bytes = (json.dumps(summary, indent=2) + "\n").encode()
    p_csv = write_atomic(out_dir / "summary.csv", lambda f: f.write(csv_bytes))
    p_json = write_atomic(out_dir / "summary.json", lambda f: f.write(json_bytes))
    return summary, p_csv, p_json


# ----------------------------------------------------------------------------------------------
# entry point
# ----------------------------------------------------------------------------------------------


def run_batch(
    source: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    recursive: bool = False,
    force: bool = False,
    on_start: Callable[[int, int], None] | None = None,
    on_row: OnRow | None = None,
    task: Task = plan_part,
) -> BatchResult:
    """Plan every spec of a library; resumable; one failing part never stops the others.

    Args:
        source: a folder of spec files, a glob, or one spec file.
        out_dir: output folder (created if missing).
        jobs: worker processes (process pool / local cluster); default ``os.cpu_count()``.
        scheduler: None (process pool), ``"tcp://host:port"`` (existing Dask scheduler) or
            ``"local-cluster"``.
        recursive: search sub-folders of a folder source.
        force: re-plan parts even when their outputs are up to date.
        on_start: called once with (number of parts, number skipped as up to date).
        on_row: called with each part's row as it completes (skipped parts first).
        task: the per-part function (tests may pass another top-level, picklable one).

    Returns:
        The rows (part-name order) and the summary written to OUTDIR.

    Raises:
        BatchError: nothing matched, a part-name clash, bad ``jobs``/``scheduler``, scheduler unreachable.
        ExportError: OUTDIR unusable or in use by another batch, or the summary could not be written.
        KeyboardInterrupt: after writing the summary (unfinished parts ``cancelled``).
    """
    t_all = time.perf_counter()
    if jobs is None:
        jobs = os.cpu_count() or 1
    if not isinstance(jobs, int) or jobs < 1:
        raise BatchError(
            f"--jobs {jobs}: must be a positive integer (valid: 1..{os.cpu_count() or 1} or more)"
        )
    if scheduler is not None and scheduler != LOCAL_CLUSTER and "://" not in scheduler:
        raise BatchError(
            f"--scheduler {scheduler}: not a scheduler address (valid: tcp://HOST:PORT, tls://HOST:PORT, "
            f"{LOCAL_CLUSTER})"
        )
    specs = discover_specs(source, recursive=recursive)
    out = prepare_out_dir(out_dir)
    parts = name_parts(specs, out)
    lock = lock_out_dir(out)
    try:
        return _run_locked(parts, out, source, jobs, scheduler, force, on_start, on_row, task, t_all)
    finally:
        os.close(lock)


def lock_out_dir(out: Path) -> int:
    """Take an exclusive ``flock`` on the OUTDIR folder itself (no lock file); returns the fd to close.

    The kernel drops it when the process dies (SIGKILL included). File systems without ``flock`` on
    directories are used unlocked.

    Raises:
        ExportError: another seamplan batch holds OUTDIR.
    """
    import fcntl

    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ExportError(
            f"{out}: another seamplan batch is writing to this output folder (wait for it or use another -o)"
        ) from None
    except OSError:
        pass
    return fd


def _run_locked(parts, out, source, jobs, scheduler, force, on_start, on_row, task, t_all) -> BatchResult:
    from pipeline import __version__

    sweep_stale_temps(out)
    done: dict[str, PartResult] = {}

    def record(r: PartResult) -> None:
        done[r.part] = r
        if on_row is not None:
            on_row(r)

    todo = []
    cached = []
    for p in parts:
        r = None if force else cached_result(p)
        if r is None:
            todo.append(p)
        else:
            cached.append(r)
    # longest first (wall time of the previous plan, from a sidecar left by an earlier run; unknown
    # counts as longest): a shorter tail when the workers run out of parts
    todo.sort(key=lambda p: -_previous_wall(p))
    if on_start is not None:
        on_start(len(parts), len(cached))
    for r in cached:
        record(r)
    backend = (
        "process-pool"
        if scheduler is None
        else ("dask-local-cluster" if scheduler == LOCAL_CLUSTER else "dask")
    )
    meta = {
        "seamplan_version": __version__,
        "source": os.fspath(source),
        "out_dir": str(out),
        "backend": backend,
        "scheduler": scheduler,
        "jobs": jobs,
    }
    try:
        if todo:
            if scheduler is None:
                _run_pool(todo, jobs, record, task)
            else:
                _run_dask(todo, scheduler, min(jobs, len(todo)), record, task)
    except BaseException:
        rows = [
            done.get(p.name) or PartResult(p.name, str(p.spec), "cancelled", error="interrupted")
            for p in parts
        ]
        meta["wall_time"] = round(time.perf_counter() - t_all, 4)
        try:
            write_summary(out, rows, meta)
        except SeamplanError:
            pass
        raise
    rows = [done[p.name] for p in parts]
    meta["wall_time"] = round(time.perf_counter() - t_all, 4)
    summary, p_csv, p_json = write_summary(out, rows, meta)
    return BatchResult(tuple(rows), summary, p_csv, p_json)


__all__ = [
    "COLUMNS",
    "EXIT_PART_FAILED",
    "LOCAL_CLUSTER",
    "STATUSES",
    "BatchError",
    "BatchResult",
    "Part",
    "PartResult",
    "PartsFailed",
    "cached_result",
    "content_hash",
    "discover_specs",
    "lock_out_dir",
    "name_parts",
    "plan_part",
    "prepare_out_dir",
    "run_batch",
    "sweep_stale_temps",
    "write_summary",
]
