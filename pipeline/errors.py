"""One exception root for everything seamplan raises on purpose.

Every message is one line that names the file, the field (key path) and, where there is a finite
set, the valid choices. The CLI catches :class:`SeamplanError`, prints ``str(err)`` and exits with
``err.exit_code``.
"""

from __future__ import annotations


class SeamplanError(Exception):
    """Root of all seamplan errors. ``exit_code`` is what the CLI returns for it."""

    exit_code: int = 1


class SpecError(SeamplanError):
    """A spec file (YAML) is malformed, has unknown keys, wrong types, or impossible values."""

    exit_code = 2


class MeshError(SeamplanError):
    """A mesh file is missing, unreadable, empty, or not a closed manifold."""

    exit_code = 2


class RobotModelError(SeamplanError):
    """A robot or tool cannot be found or its files are malformed."""

    exit_code = 2


class PlanningError(SeamplanError):
    """The planner could not finish (unresolvable ambiguity, bridge not found, ...)."""

    exit_code = 3


class ExportError(SeamplanError):
    """Writing or reading an output file failed (not writable, disk full, corrupt MCAP, ...)."""

    exit_code = 4


__all__ = ["SeamplanError", "SpecError", "MeshError", "RobotModelError", "PlanningError", "ExportError"]
