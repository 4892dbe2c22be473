"""Atomic output files: written completely or not at all.

A file is written to an anonymous ``O_TMPFILE`` in the destination directory (it vanishes on any
crash, SIGKILL included), given a hidden name only when complete, fsync-ed and ``os.replace``-d into
place. Where ``O_TMPFILE`` is unsupported a named hidden temp file is used; stale ones left by dead
processes are removed on the next write.
"""

from __future__ import annotations

import errno
import os
import secrets
from collections.abc import Callable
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

    def commit(self):
        """Flush, fsync and move the finished file into place."""
        self.file.flush()
        os.fsync(self.file.fileno())
        if self.named is None:
            self.named = self.parent / self._tag
            # linkat(AT_SYMLINK_FOLLOW) through /proc gives the anonymous file a name (os.link uses
            # plain link(), which does not follow the magic symlink, unless a dir_fd is given)
            dfd = os.open(self.parent, os.O_RDONLY | os.O_DIRECTORY)
            try:
                src = f"/proc/self/fd/{self.file.fileno()}"
                os.link(src, self._tag, dst_dir_fd=dfd, follow_symlinks=True)
            finally:
                os.close(dfd)
        os.replace(self.named, self.path)
        self.named = None
        self.file.close()

    def discard(self):
        """Close and delete the temp file (the destination is untouched)."""
        try:
            self.file.close()
        finally:
            if self.named is not None:
                self.named.unlink(missing_ok=True)
                self.named = None


def write_atomic(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> Path:
    """Create ``path`` atomically: ``write(f)`` fills a temp file that replaces ``path`` only on success.

    Raises:
        ExportError: the path is not writable or writing failed (nothing is left behind);
            KeyboardInterrupt is re-raised after the same cleanup.
    """
    p = check_writable(path)
    try:
        atomic = AtomicFile(p)
    except OSError as err:
        raise ExportError(f"{p}: cannot create a file in {p.parent} ({one_line(err)})") from None
    try:
        write(atomic.file)
        checkpoint(f"write:{p.name}")
        atomic.commit()
    except ExportError:
        atomic.discard()
        raise
    except Exception as err:
        atomic.discard()
        raise ExportError(f"{p}: writing failed ({one_line(err)})") from err
    except BaseException:
        atomic.discard()
        raise
    return p


__all__ = ["AtomicFile", "check_writable", "one_line", "write_atomic"]
