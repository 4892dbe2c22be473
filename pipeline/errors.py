"""One exception root for everything seamplan raises on purpose.

Every message is one line that names the file, the field (key path) and, where there is a finite
set, the valid choices. The CLI catches :class:`SeamplanError`, prints ``str(err)`` and exits with
``err.exit_code``.
"""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """Every exit code of every ``seamplan`` command (the one home of these numbers)."""

    OK = 0
    INTERNAL = 1  # an unexpected internal error (a bug: please report it with SEAMPLAN_DEBUG=1)
    BAD_INPUT = 2  # spec, mesh, robot/tool file, usage
    PLANNING = 3  # planning failed (e.g. no bridge found within the time budget)
    IO = 4  # an output cannot be written or an input file cannot be read
    VIOLATIONS = 5  # ``verify`` found violations
    PARTS_FAILED = 6  # ``batch``: at least one part failed
    NOTHING_REACHABLE = 7  # ``plan``: every seam waypoint unreachable (the files still say why)
    INTERRUPTED = 130  # Ctrl-C / SIGINT


class SeamplanError(Exception):
    """Root of all seamplan errors. ``exit_code`` is what the CLI returns for it."""

    exit_code: int = ExitCode.INTERNAL


class SpecError(SeamplanError):
    """A spec file (YAML) is malformed, has unknown keys, wrong types, or impossible values."""

    exit_code = ExitCode.BAD_INPUT


class MeshError(SeamplanError):
    """A mesh file is missing, unreadable, empty, or not a closed manifold."""

    exit_code = ExitCode.BAD_INPUT


class RobotModelError(SeamplanError):
    """A robot or tool cannot be found or its files are malformed."""

    exit_code = ExitCode.BAD_INPUT


class PlanningError(SeamplanError):
    """The planner could not finish (unresolvable ambiguity, bridge not found, ...)."""

    exit_code = ExitCode.PLANNING


class ExportError(SeamplanError):
    """Writing or reading an output file failed (not writable, disk full, corrupt MCAP, ...)."""

    exit_code = ExitCode.IO


__all__ = [
    "ExitCode",
    "ExportError",
    "MeshError",
    "PlanningError",
    "RobotModelError",
    "SeamplanError",
    "SpecError",
]
