"""Part libraries: plan every spec and CAD file of a folder (or glob), in a process pool or on Dask.

``run_batch(source, out_dir, cell=None)`` plans each spec with :func:`pipeline.app.job.run_plan`, and each
CAD file (STEP/STP, GLB/glTF, 3MF, OBJ, STL, PLY) as ``seamplan plan PART --cell CELL`` does: in the
worker, its spec is generated from the part and the cell (default cell without one) and written
atomically to ``OUTDIR/<part>.spec.yaml`` (removed again if the part fails), then planned. Per part
(part = the file stem):

* ``OUTDIR/<part>.mcap`` and ``OUTDIR/<part>.plan.json`` (what ``seamplan plan`` writes);
* ``OUTDIR/<part>.hash``: a small JSON sidecar ``{"content_hash", "spec", "wall_time"}`` written
  atomically AFTER the other two. A part is complete only when all three exist and the sidecar's hash
  equals the current content hash, so a crash between files never looks complete;

and, at the end of every run (also after Ctrl-C), ``OUTDIR/summary.csv`` + ``OUTDIR/summary.json``
with one row per part (:data:`COLUMNS`). Every file goes through :func:`pipeline.io.atomic.write_atomic`
(``O_TMPFILE``: a file appears only when complete; SIGKILL leaves nothing partial).

Status of a part: ``ok`` (planned in this run), ``skipped`` (outputs of an earlier run are complete and
the content hash is unchanged: nothing is rewritten), ``unreachable`` (planned, or up to date, but
no seam waypoint is reachable: ``seamplan plan`` exits 7 for it; its three files are written as for
``ok`` and say why, and it makes the batch exit 6 like a failure), ``failed`` (its one-line error is
in ``error``: the :class:`~pipeline.errors.SeamplanError` message, or ``Type: message`` for an
unexpected exception; stale outputs of that part are removed so OUTDIR matches the summary),
``cancelled`` (the batch was interrupted before the part finished). A failing part never stops the batch.

Which specs, their names, content hashes and the up-to-date check: :mod:`pipeline.app.parts`.

Backends: a local :class:`concurrent.futures.ProcessPoolExecutor` (spawn context, ``jobs`` workers,
default ``os.cpu_count()``; workers die with the batch process, even on SIGKILL); ``scheduler="tcp://host:port"``
connects a :class:`dask.distributed.Client` to a running scheduler (its workers must see the spec and
output folders at the same paths, e.g. a shared file system; ``jobs`` is ignored);
``scheduler="local-cluster"`` starts a :class:`dask.distributed.LocalCluster` (``jobs`` worker
processes, one thread each, loopback, no dashboard). The same task function, :func:`plan_part`, runs on
every backend; within one process it plans one part at a time (OMPL's RNG is process-global).

One batch at a time per OUTDIR: the folder itself is ``flock``-ed (no lock file; released on any death).

Exit codes of ``seamplan batch``: 0 every part ok or skipped; :data:`EXIT_PART_FAILED` (6) at least one
part failed or is unreachable (the others are complete); 2 bad batch input (nothing matched, name clash, bad
``--scheduler``/``--jobs``, scheduler unreachable); 4 OUTDIR not usable (a file, under a file, not
writable, in use by another batch); 130 interrupted (summary written, unfinished parts ``cancelled``).
"""

from __future__ import annotations

import csv
import io
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pipeline.app.parts import (
    COLUMNS,
    STATUSES,
    BatchError,
    Part,
    PartResult,
    cached_result,
    discover_specs,
    is_unreachable,
    name_parts,
    part_hash,
    previous_wall,
    row_from_plan,
    sidecar,
)
from pipeline.errors import ExitCode, ExportError, SeamplanError
from pipeline.io.atomic import one_line, write_atomic

#: Exit code of ``seamplan batch`` when at least one part failed.
EXIT_PART_FAILED = ExitCode.PARTS_FAILED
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

_NOT_DONE = ("failed", "cancelled", "unreachable")  # statuses that make the batch exit 6
_PLAN_LOCK = threading.Lock()  # one plan at a time per process (OMPL seeds a process-global RNG)


class PartsFailed(SeamplanError):
    """Some parts failed (the batch finished the others); the CLI exits :data:`EXIT_PART_FAILED`."""

    exit_code = EXIT_PART_FAILED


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
        """0 if every part is ok or skipped, else :data:`EXIT_PART_FAILED` (failed/cancelled/unreachable)."""
        return EXIT_PART_FAILED if any(r.status in _NOT_DONE for r in self.rows) else 0

    def raise_for_failures(self) -> None:
        """Raise :class:`PartsFailed` (one line, exit code 6) if any part failed or welds nothing."""
        msgs = []
        for what, statuses, where in (
            ("failed", ("failed", "cancelled"), "their errors are in the 'error' column"),
            ("have nothing reachable", ("unreachable",), "their plan.json say why"),
        ):
            bad = [r.part for r in self.rows if r.status in statuses]
            if bad:
                shown = ", ".join(bad[:5]) + (f", ... (+{len(bad) - 5})" if len(bad) > 5 else "")
                msgs.append(f"{len(bad)} of {len(self.rows)} parts {what} ({shown}); {where}")
        if msgs:
            raise PartsFailed(f"{self.summary_csv}: " + "; ".join(msgs))


# ----------------------------------------------------------------------------------------------
# discovery and naming
# ----------------------------------------------------------------------------------------------


_PR_SET_PDEATHSIG = 1


def die_with(parent_pid: int | None) -> None:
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


def init_worker(parent_pid: int) -> None:
    """Process-pool initializer: die with the batch, one BLAS thread, warm imports."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    die_with(parent_pid)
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
    for f in (part.hash_file, *part.outputs()):
        try:
            f.unlink(missing_ok=True)
        except OSError:
            pass


def plan_part(part: Part, parent_pid: int | None = None) -> PartResult:
    """Plan one part and write its files; never raises for a bad part (returns ``failed``).

    The old sidecar is removed first, so outputs that are being replaced never look complete. A CAD
    part's spec is generated here (:meth:`Part.spec_text`) and written to ``OUTDIR/<part>.spec.yaml``
    before planning it, as ``seamplan plan PART --cell CELL`` does.

    Args:
        part: the part to plan.
        parent_pid: pid of the batch process; a worker whose parent it is dies with it (Linux).
    """
    die_with(parent_pid)
    from pipeline.app.job import run_plan

    t0 = time.perf_counter()
    chash = ""
    with _PLAN_LOCK:
        try:
            if part.is_cad:
                part.hash_file.unlink(missing_ok=True)
                text = part.spec_text()
                write_atomic(part.spec_file, lambda f: f.write(text.encode("utf-8")))
            chash = part_hash(part)
            part.hash_file.unlink(missing_ok=True)
            result = run_plan(part.spec_file, part.mcap)
            wall = time.perf_counter() - t0
            text = (json.dumps(sidecar(part, chash, wall), indent=2) + "\n").encode()
            write_atomic(part.hash_file, lambda f: f.write(text))
            status = "unreachable" if result.plan is None or is_unreachable(result.summary) else "ok"
            return row_from_plan(part, status, result.summary, chash, wall)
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


def terminate_workers(ex) -> None:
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
        max_workers=max(1, min(jobs, len(parts))), mp_context=ctx, initializer=init_worker, initargs=(me,)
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
            terminate_workers(ex)
            ex.shutdown(wait=True, cancel_futures=True)
            raise
    # a worker died (segfault, OOM kill): every unfinished part got BrokenProcessPool; re-run each
    # alone in a fresh one-worker pool so only the culprit fails
    for p in sorted(crashed, key=lambda q: q.name):
        with ProcessPoolExecutor(
            max_workers=1, mp_context=ctx, initializer=init_worker, initargs=(me,)
        ) as ex:
            try:
                on_row(ex.submit(task, p, me).result())
            except BrokenProcessPool as err:
                on_row(_failed(p, f"worker process died while planning this part ({one_line(err)})"))
            except Exception as err:  # noqa: BLE001
                on_row(_failed(p, one_line(err)))


def dask_client(scheduler: str, jobs: int):
    """A Dask ``(client, cluster)`` for ``--scheduler``.

    ``local-cluster`` starts one (cluster is then not None: close it after the client); an address
    connects to a running scheduler (cluster None).

    Raises:
        BatchError: dask.distributed missing, not an address, or the scheduler cannot be reached.
    """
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

    client, cluster = dask_client(scheduler, jobs)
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


def check_backend(jobs: int | None, scheduler: str | None) -> int:
    """Validate ``--jobs`` and ``--scheduler`` before anything runs; returns jobs (default: cores).

    Raises:
        BatchError: jobs not a positive integer, or a scheduler that is not an address or ``local-cluster``.
    """
    if jobs is None:
        jobs = os.cpu_count() or 1
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise BatchError(
            f"--jobs {jobs}: must be a positive integer (valid: 1..{os.cpu_count() or 1} or more)"
        )
    if scheduler is not None and scheduler != LOCAL_CLUSTER and "://" not in scheduler:
        raise BatchError(
            f"--scheduler {scheduler}: not a scheduler address (valid: tcp://HOST:PORT, tls://HOST:PORT, "
            f"{LOCAL_CLUSTER})"
        )
    return jobs


def run_batch(
    source: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    recursive: bool = False,
    force: bool = False,
    cell: str | os.PathLike | None = None,
    at: str | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_row: OnRow | None = None,
    task: Task = plan_part,
) -> BatchResult:
    """Plan every spec and CAD file of a library; resumable; one failing part never stops the others.

    Args:
        source: a folder of spec and CAD files, a glob, or one file.
        out_dir: output folder (created if missing).
        jobs: worker processes (process pool / local cluster); default ``os.cpu_count()``.
        scheduler: None (process pool), ``"tcp://host:port"`` (existing Dask scheduler) or
            ``"local-cluster"``.
        recursive: search sub-folders of a folder source.
        force: re-plan parts even when their outputs are up to date.
        cell: the cell spec CAD parts are planned in (as ``seamplan plan PART --cell CELL``); None: the
            default cell. Spec parts are planned as they are.
        at: ``x,y,z[,yaw]`` [mm, deg] placement of every CAD part (``--at``); None: the default placement.
        on_start: called once with (number of parts, number skipped as up to date).
        on_row: called with each part's row as it completes (skipped parts first).
        task: the per-part function (tests may pass another top-level, picklable one).

    Returns:
        The rows (part-name order) and the summary written to OUTDIR.

    Raises:
        BatchError: nothing matched, a part-name clash, bad ``jobs``/``scheduler``, scheduler unreachable,
            a missing ``cell`` file.
        SpecError: a bad ``at``.
        ExportError: OUTDIR unusable or in use by another batch, or the summary could not be written.
        KeyboardInterrupt: after writing the summary (unfinished parts ``cancelled``).
    """
    t_all = time.perf_counter()
    jobs = check_backend(jobs, scheduler)
    if cell is not None:
        cell = Path(os.path.abspath(os.path.expanduser(os.fspath(cell))))
        if not cell.is_file():
            raise BatchError(
                f"--cell {cell}: no such file (valid: a cell spec, a spec without a workpiece file)"
            )
    if at is not None:
        from pipeline.app.cadcell import parse_at

        parse_at(at)
    out_abs = os.path.abspath(os.path.expanduser(os.fspath(out_dir)))
    specs = discover_specs(source, recursive=recursive, cell=cell, out_dir=out_abs)
    parts = name_parts(specs, out_abs, cell=cell, at=at)  # a name clash creates no OUTDIR
    out = prepare_out_dir(out_dir)
    lock = lock_out_dir(out)
    try:
        return _run_locked(parts, out, source, jobs, scheduler, force, on_start, on_row, task, t_all)
    finally:
        os.close(lock)


def lock_out_dir(out: Path, command: str = "batch") -> int:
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
            f"{out}: another seamplan {command} is writing to this output folder (wait for it or use "
            "another -o)"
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
    todo.sort(key=lambda p: -previous_wall(p))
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
    "EXIT_PART_FAILED",
    "LOCAL_CLUSTER",
    "BatchResult",
    "PartsFailed",
    "check_backend",
    "dask_client",
    "die_with",
    "init_worker",
    "lock_out_dir",
    "plan_part",
    "prepare_out_dir",
    "run_batch",
    "sweep_stale_temps",
    "terminate_workers",
    "write_summary",
]
