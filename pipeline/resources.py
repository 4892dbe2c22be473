"""Where the bundled robots, tools and workpieces live.

In a source checkout they are the repository's ``robots/`` and ``workpieces/`` folders; in an
installed wheel they are shipped inside the package as ``pipeline/_data/{robots,workpieces}``.
``SEAMPLAN_DATA`` (a folder holding ``robots/`` and ``workpieces/``) overrides both.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

_PKG = Path(__file__).resolve().parent


@cache
def data_root() -> Path:
    """Folder that holds ``robots/`` and ``workpieces/``."""
    env = os.environ.get("SEAMPLAN_DATA")
    candidates = [Path(env)] if env else []
    candidates += [_PKG.parent, _PKG / "_data"]
    for root in candidates:
        if (root / "robots").is_dir():
            return root
    return candidates[-1]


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
    "data_root",
    "default_spec",
    "list_robots",
    "list_tools",
    "list_workpieces",
    "robots_dir",
    "tools_dir",
    "workpieces_dir",
]
