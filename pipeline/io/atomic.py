"""Atomic output files: written completely or not at all, alone or as a set.

A file is written to an anonymous ``O_TMPFILE`` in the destination directory (it vanishes on any
crash, SIGKILL included), given a hidden name only when complete, fsync-ed and ``os.replace``-d into
place. Where ``O_TMPFILE`` is unsupported a named hidden temp file is used; stale ones left by dead
processes are removed on the next write.

Inside ``with output_set():`` every :func:`write_atomic` only *stages* its file (content complete and
fsync-ed in a temp file); when the block ends without an exception the whole set is committed: under
an exclusive ``fcntl.flock`` per destination folder (a lock file keyed by the folder, in the temp
folder: concurrent writers of the same outputs on one machine serialise) with SIGINT/SIGTERM/SIGHUP
blocked, the files are renamed into place in the order they were written; if a rename fails, the ones
already renamed are rolled back (the previous files were kept as hidden hard links until the set was
complete). An exception in the block discards every staged file: the destinations are untouched.
Only a SIGKILL (or power loss) between two renames can leave a mixed set; ``seamplan inspect`` and
``verify`` detect that for an MCAP and its ``plan.json`` (the MCAP embeds the summary).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import secrets
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import BinaryIO

from pipeline.errors import ExportError
from pipeline.testhooks import checkpoint


def one_line(err: BaseException) -> str:
    """``Type: message`` of an exception on one line (for error messages)."""
    return f"{type(err).__name__}: {err}".replace("\n", " ")


def check_writable(path: str | os.PathLike) -> Path:
    """Fail fast if ``path`` cannot become an output file; returns it as a Path.

    Raises:
        ExportError: The path is a directory, its parent is missing or not a directory, or the parent
            is not writable.
    """
    p = Path(path)
    if p.is_dir():
        raise ExportError(f"{p}: is a directory, expected an output file path (e.g. {p / 'plan.mcap'})")
    parent = p.parent
    if not parent.exists():
        raise ExportError(f"{p}: output directory {parent} does not exist")
    if not parent.is_dir():
        raise ExportError(f"{p}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ExportError(f"{p}: output directory {parent} is not writable")
    return p


def _remove_stale_temps(parent: Path, name: str):
    for cand in parent.glob(f".{name}.*.seamplan-tmp"):
        try:
            pid = int(cand.name[len(name) + 2 :].split(".")[0])
            os.kill(pid, 0)
        except ProcessLookupError:
            cand.unlink(missing_ok=True)
        except (ValueError, PermissionError, OSError):
            pass


class AtomicFile:
    """Open an anonymous temp file next to ``path``; ``commit()`` puts it in place atomically."""

    def __init__(self, path: Path):
        self.path = path
        self.parent = path.parent
        self.named: Path | None = None
        self._tag = f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.seamplan-tmp"
        fd = None
        if hasattr(os, "O_TMPFILE"):
            try:
                fd = os.open(self.parent, os.O_TMPFILE | os.O_RDWR, 0o644)
            except OSError as err:
                if err.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                    raise
        if fd is None:
            _remove_stale_temps(self.parent, path.name)
            self.named = self.parent / self._tag
            fd = os.open(self.named, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o644)
        self.file = os.fdopen(fd, "w+b")

    def finish(self):
        """Flush and fsync the content (it stays in the temp file)."""
        self.file.flush()
        os.fsync(self.file.fileno())

    def name(self):
        """Give the finished temp file its hidden name in the destination folder."""
        if self.named is None:
            _remove_stale_temps(self.parent, self.path.name)  # named temps of writers killed meanwhile
            named = self.parent / self._tag
            # linkat(AT_SYMLINK_FOLLOW) through /proc gives the anonymous file a name (os.link uses
            # plain link(), which does not follow the magic symlink, unless a dir_fd is given)
            dfd = os.open(self.parent, os.O_RDONLY | os.O_DIRECTORY)
            try:
                src = f"/proc/self/fd/{self.file.fileno()}"
                os.link(src, self._tag, dst_dir_fd=dfd, follow_symlinks=True)
            finally:
                os.close(dfd)
            self.named = named

    def place(self):
        """Rename the named temp file onto the destination and close it."""
        os.replace(self.named, self.path)
        self.named = None
        self._close()

    def commit(self):
        """Flush, fsync and move the finished file into place."""
        self.finish()
        self.name()
        self.place()

    def _close(self):
        try:
            self.file.close()
        except OSError:  # a failed flush of buffered bytes (e.g. ENOSPC): the fd is closed anyway
            pass

    def discard(self):
        """Close and delete the temp file (the destination is untouched); never raises OSError."""
        self._close()
        if self.named is not None:
            with contextlib.suppress(OSError):
                self.named.unlink(missing_ok=True)
            self.named = None


_BLOCKED = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _lock_path(folder: Path) -> Path:
    """The lock file of one output folder, outside it.

    The folder keeps exactly its outputs, and a ``flock`` on the folder itself is ``seamplan batch``'s
    one-batch-per-OUTDIR lock (its workers write into that folder while the batch holds it).
    """
    base = Path(tempfile.gettempdir()) / f"seamplan-locks-{os.getuid()}"
    base.mkdir(mode=0o700, exist_ok=True)
    return base / (hashlib.sha256(os.fsencode(folder)).hexdigest()[:32] + ".lock")


@contextlib.contextmanager
def _locked(folders: list[Path]) -> Iterator[None]:
    """Exclusive ``flock`` per output folder (sorted: no deadlock between sets), then the signals blocked.

    The lock is a file keyed by the folder's real path in the temp folder, so concurrent writers on
    this machine serialise. Waiting for it stays interruptible (Ctrl-C then discards the set); where
    no lock can be taken (unwritable temp folder, no ``flock``) the set is committed without one.
    """
    fds = []
    old = None
    try:
        for d in sorted({f.resolve() for f in folders}):
            try:
                fd = os.open(_lock_path(d), os.O_RDWR | os.O_CREAT, 0o600)
            except OSError:
                continue
            fds.append(fd)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
            except OSError as err:
                if err.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL, errno.EBADF):
                    raise
        if threading.current_thread() is threading.main_thread():
            old = signal.pthread_sigmask(signal.SIG_BLOCK, _BLOCKED)
        yield
    finally:
        for fd in reversed(fds):
            os.close(fd)  # releases the lock
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)  # a pending Ctrl-C arrives now: set complete


class OutputSet:
    """Output files that change together or not at all (see the module docstring)."""

    def __init__(self):
        self.staged: list[AtomicFile] = []

    def stage(self, path: Path, write: Callable[[BinaryIO], None]) -> Path:
        """Write ``path``'s content to a temp file; it appears at :meth:`commit`.

        Raises:
            ExportError: not writable or writing failed (this file's temp is gone; the others stay
                staged until :meth:`discard`). KeyboardInterrupt after the same cleanup.
        """
        p = check_writable(path)
        if any(a.path == p for a in self.staged):
            raise ExportError(f"{p}: written twice in one output set")
        try:
            atomic = AtomicFile(p)
        except OSError as err:
            raise ExportError(f"{p}: cannot create a file in {p.parent} ({one_line(err)})") from None
        try:
            write(atomic.file)
            atomic.finish()
            checkpoint(f"write:{p.name}")
        except ExportError:
            atomic.discard()
            raise
        except Exception as err:
            atomic.discard()
            raise ExportError(f"{p}: writing failed ({one_line(err)})") from err
        except BaseException:
            atomic.discard()
            raise
        self.staged.append(atomic)
        return p

    def discard(self) -> None:
        """Drop every staged file; the destinations are untouched."""
        for a in self.staged:
            a.discard()
        self.staged = []

    def commit(self) -> list[Path]:
        """Rename every staged file into place, in staging order, under the folder locks.

        Raises:
            ExportError: a rename failed; the files renamed before it are rolled back.
        """
        staged, self.staged = self.staged, []
        if not staged:
            return []
        backups: list[Path | None] = []
        done: list[AtomicFile] = []
        try:
            with _locked([a.parent for a in staged]):
                try:
                    for a in staged:
                        a.name()
                    for a in staged:  # keep the old file under a hidden name until the set is in place
                        b = a.parent / a._tag.replace(".seamplan-tmp", "-old.seamplan-tmp")
                        try:
                            os.link(a.path, b, follow_symlinks=False)
                        except FileNotFoundError:
                            b = None
                        except OSError:  # no hard links here: no rollback for this file
                            b = None
                        backups.append(b)
                    for a in staged:
                        if a.path.is_dir():
                            raise IsADirectoryError(errno.EISDIR, "is a directory", str(a.path))
                        os.replace(a.named, a.path)
                        a.named = None
                        done.append(a)
                except OSError as err:
                    for a, b in zip(reversed(done), reversed(backups[: len(done)]), strict=True):
                        with contextlib.suppress(OSError):
                            if b is not None:
                                os.replace(b, a.path)
                            else:
                                a.path.unlink()
                    failed = staged[len(done)].path if len(done) < len(staged) else staged[-1].path
                    raise ExportError(
                        f"{failed}: cannot be put in place ({one_line(err)}); no output changed"
                    ) from None
                finally:
                    for b in backups:
                        if b is not None:
                            with contextlib.suppress(OSError):
                                b.unlink(missing_ok=True)
        finally:
            for a in staged:
                a.discard()
        return [a.path for a in staged]


_current: ContextVar[OutputSet | None] = ContextVar("seamplan_output_set", default=None)


@contextlib.contextmanager
def output_set() -> Iterator[OutputSet]:
    """Collect every :func:`write_atomic` in the block into one set, committed when the block ends.

    An exception in the block discards the set (nothing changes on disk) and propagates.
    """
    s = OutputSet()
    token = _current.set(s)
    try:
        yield s
    except BaseException:
        s.discard()
        raise
    finally:
        _current.reset(token)
    s.commit()


def write_atomic(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> Path:
    """Create ``path`` atomically: ``write(f)`` fills a temp file that replaces ``path`` only on success.

    Inside ``with output_set():`` the file is only staged; it appears with the rest of the set.

    Raises:
        ExportError: the path is not writable or writing failed (nothing is left behind);
            KeyboardInterrupt is re-raised after the same cleanup.
    """
    current = _current.get()
    if current is not None:
        return current.stage(Path(path), write)
    single = OutputSet()
    p = single.stage(Path(path), write)
    single.commit()
    return p


__all__ = ["AtomicFile", "OutputSet", "check_writable", "one_line", "output_set", "write_atomic"]
