"""A plain ``pip install .`` is enough: the commands never import a package outside the runtime closure.

The test environment has the test extras too (scipy, rosbags, yourdfpy, ...) and everything they pull
in, so a runtime import of one of them (trimesh's ``contains`` needs ``rtree``, which only a test
extra brought in) would pass every other test and fail for a user. Here the closure of seamplan's own
requirements (extras left out) is computed from the installed metadata, every other installed
distribution's modules are made unimportable, and the main commands run on the bundled tee.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from importlib.metadata import PackageNotFoundError, distribution, distributions

from packaging.requirements import Requirement


def _canon(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def runtime_closure() -> set[str]:
    """Canonical names of the distributions seamplan needs without extras (its requirement closure)."""
    seen: set[str] = set()
    todo: list[tuple[str, frozenset[str]]] = [("seamplan", frozenset())]
    while todo:
        name, extras = todo.pop()
        key = _canon(name)
        try:
            dist = distribution(name)
        except PackageNotFoundError:
            continue
        if (key, extras) in seen:
            continue
        seen.add((key, extras))
        for text in dist.requires or []:
            req = Requirement(text)
            if req.marker is not None and not any(req.marker.evaluate({"extra": e}) for e in ("", *extras)):
                continue
            todo.append((req.name, frozenset(req.extras)))
    return {k for k, _ in seen}


def top_level_modules(dist) -> set[str]:
    """Import names a distribution provides (top_level.txt, else the first part of its files)."""
    text = dist.read_text("top_level.txt")
    if text:
        return {line.strip() for line in text.splitlines() if line.strip()}
    names = set()
    for f in dist.files or ():
        part = f.parts[0]
        if part.endswith((".dist-info", ".data")) or part in ("..", "__pycache__") or "-" in part:
            continue
        names.add(part[:-3] if part.endswith(".py") else part.split(".")[0])
    return {n for n in names if n.isidentifier()}


def blocked_modules() -> set[str]:
    keep = runtime_closure() | {"pip", "setuptools", "wheel"}  # the installer itself
    allowed = set()
    for d in distributions():
        if _canon(d.metadata["Name"] or "") in keep:
            allowed |= top_level_modules(d)
    out = set()
    for d in distributions():
        if _canon(d.metadata["Name"] or "") not in keep:
            out |= top_level_modules(d)
    return out - allowed - {"pipeline"}


RUNNER = textwrap.dedent(
    """
    import importlib.machinery as m, json, sys
    BLOCKED = set(json.loads(sys.argv[1]))

    class Hidden(m.PathFinder):  # as if not installed: find_spec gives None, import raises ImportError
        @classmethod
        def find_spec(cls, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                return None
            return m.PathFinder.find_spec(name, path, target)

    sys.meta_path[:] = [Hidden if f is m.PathFinder else f for f in sys.meta_path]
    for name in [n for n in sys.modules if n.split(".")[0] in BLOCKED]:
        del sys.modules[name]
    sys.argv = ["seamplan", *sys.argv[2:]]
    from pipeline.cli import main
    sys.exit(main())
    """
)


def test_closure_is_what_pyproject_says():
    closure = runtime_closure()
    assert {"numpy", "trimesh", "rtree", "mcap", "pin", "ompl", "ruckig", "dask"} <= closure
    assert not {"rosbags", "yourdfpy", "hypothesis", "pytest"} & closure  # test extras stay out


def test_commands_run_without_the_test_extras(tmp_path):
    blocked = blocked_modules()
    assert {"rosbags", "yourdfpy", "hypothesis"} <= blocked  # the test extras are really hidden

    def run(*args):
        r = subprocess.run(
            [sys.executable, "-c", RUNNER, json.dumps(sorted(blocked)), *map(str, args)],
            cwd=tmp_path,
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, (args, r.stderr[-3000:])
        return r

    out = tmp_path / "outputs"
    run("plan", "-o", out / "tee.mcap", "-q")
    run("verify", out / "tee.mcap")
    run("export", out / "tee.mcap", "--csv", out / "tee.csv", "--urscript", out / "tee.script",
        "--ros2-goal", out / "tee.goal.yaml")  # fmt: skip
    run("report", out / "tee.mcap", "-o", out / "report")
    run("inspect", out / "tee.mcap")
    # CAD parts: STEP (cascadio), a fused STL split into bodies (no graph engine: networkx and scipy
    # come only with the test extras), joint detection and its picture
    from pipeline.resources import workpieces_dir

    cad = workpieces_dir() / "cad"
    assert "networkx" in blocked and "scipy" in blocked
    run("seams", cad / "cube_plate.step", "--json", "--png", out / "seams.png")
    run("plan", cad / "tube_plate.step", "-o", out / "tube.mcap", "-q")
    run("plan", cad / "lap_fused.stl", "--cell", cad / "cell.yaml", "-o", out / "lap.mcap", "-q")
    run("verify", out / "lap.mcap")
