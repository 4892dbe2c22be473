"""Where the bundled robots, tools and workpieces live.

``SEAMPLAN_DATA`` (or ``seamplan --data DIR``), a folder holding ``robots/`` and ``workpieces/``, wins
(a value without ``robots/`` in it is an error, never silently ignored). Otherwise: when the package
runs from a source checkout (``pip install -e .`` or ``python -m pipeline`` in the repository) the
checkout's ``robots/`` and ``workpieces/``; with a normal ``pip install .`` the copies shipped inside
the installed package (``pipeline/_data/``), which do not follow later edits of the checkout.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

from pipeline.errors import SpecError

_PKG = Path(__file__).resolve().parent


ENV = "SEAMPLAN_DATA"


@cache
def data_root() -> Path:
    """Folder that holds ``robots/`` and ``workpieces/`` (see the module docstring).

    Raises:
        SpecError: ``SEAMPLAN_DATA`` names a folder without ``robots/``.
    """
    env = os.environ.get(ENV)
    if env:
        root = Path(env).expanduser()
        if not (root / "robots").is_dir():
            raise SpecError(
                f"{ENV}={env}: no robots/ folder in it (valid: a folder holding robots/ and workpieces/, "
                "e.g. a seamplan checkout)"
            )
        return root.resolve()
    for root in (_PKG.parent, _PKG / "_data"):
        if (root / "robots").is_dir():
            return root
    return _PKG / "_data"


def use_data(folder: str | os.PathLike) -> Path:
    """Use ``folder`` (holding ``robots/`` and ``workpieces/``) for this process and its workers.

    Raises:
        SpecError: ``folder`` has no ``robots/`` folder.
    """
    if not (Path(folder).expanduser() / "robots").is_dir():
        raise SpecError(
            f"--data {folder}: no robots/ folder in it (valid: a folder holding robots/ and workpieces/, "
            "e.g. a seamplan checkout)"
        )
    os.environ[ENV] = str(folder)
    data_root.cache_clear()
    return data_root()


def robots_dir() -> Path:
    """Folder of robot models: one sub-folder per robot with a ``robot.yaml``."""
    return data_root() / "robots"


def tools_dir() -> Path:
    """Folder of tool YAML files (``<name>.yaml``)."""
    return robots_dir() / "tools"


def workpieces_dir() -> Path:
    """Folder of bundled workpiece spec files."""
    return data_root() / "workpieces"


def list_robots() -> list[str]:
    """Names of the bundled robots (sorted)."""
    d = robots_dir()
    return sorted(p.parent.name for p in d.glob("*/robot.yaml")) if d.is_dir() else []


def list_tools() -> list[str]:
    """Names of the bundled tools (sorted)."""
    d = tools_dir()
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


def list_workpieces() -> list[str]:
    """Names (file stems) of the bundled workpiece specs (sorted)."""
    d = workpieces_dir()
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


DEFAULT_WORKPIECE = "tee"


def default_spec() -> Path:
    """The spec ``seamplan plan`` uses when none is given: the pipe tee demo."""
    return workpieces_dir() / f"{DEFAULT_WORKPIECE}.yaml"


__all__ = [
    "DEFAULT_WORKPIECE",
    "ENV",
    "use_data",
    "data_root",
    "default_spec",
    "list_robots",
    "list_tools",
    "list_workpieces",
    "robots_dir",
    "tools_dir",
    "workpieces_dir",
]
