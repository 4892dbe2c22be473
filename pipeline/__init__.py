"""seamplan: weld-seam tracking for 6-DoF UR arms with the fewest reconfigurations.

The import package is ``pipeline``; the distribution and the command are ``seamplan``.
"""

from importlib.metadata import PackageNotFoundError, version

from pipeline.errors import (
    ExitCode,
    ExportError,
    MeshError,
    PlanningError,
    RobotModelError,
    SeamplanError,
    SpecError,
)

try:
    __version__ = version("seamplan")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "ExitCode",
    "ExportError",
    "MeshError",
    "PlanningError",
    "RobotModelError",
    "SeamplanError",
    "SpecError",
    "__version__",
]
