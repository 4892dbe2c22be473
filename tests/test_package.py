"""Package surface: public names resolve, bundled data is found, transforms agree with scipy, CLI starts."""

import importlib
import pkgutil
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import seamplan
from scipy.spatial.transform import Rotation

import pipeline
from pipeline import resources
from pipeline.geometry import transforms


def _all_modules() -> list[str]:
    """Every module of the package, sub-packages and cli/ included (found on disk, not listed by hand)."""
    names = ["pipeline"]
    for info in pkgutil.walk_packages(pipeline.__path__, "pipeline."):
        if not info.name.startswith("pipeline._data") and not info.name.endswith("__main__"):
            names.append(info.name)
    return sorted(names)


MODULES = _all_modules()


def test_module_discovery_sees_every_layer():
    layers = {m.split(".")[1] for m in MODULES if m.count(".") >= 2}
    assert {"geometry", "cell", "robot", "seams", "planning", "motion", "io", "app", "cli"} <= layers
    assert "pipeline.cli.cmd_plan" in MODULES and len(MODULES) >= 40


@pytest.mark.parametrize("name", MODULES)
def test_all_names_resolve(name):
    mod = importlib.import_module(name)
    for attr in getattr(mod, "__all__", []):
        assert hasattr(mod, attr), f"{name}.__all__ lists missing {attr}"


def test_bundled_data_found():
    assert "ur5" in resources.list_robots()
    assert {"flange", "torch22"} <= set(resources.list_tools())
    assert resources.default_spec().is_file()


def test_errors_share_one_root_with_distinct_exit_codes():
    errs = [
        pipeline.SpecError,
        pipeline.MeshError,
        pipeline.RobotModelError,
        pipeline.PlanningError,
        pipeline.ExportError,
    ]
    assert all(issubclass(e, pipeline.SeamplanError) for e in errs)
    assert pipeline.PlanningError.exit_code != pipeline.SpecError.exit_code


def test_rpy_matches_scipy_extrinsic_xyz():
    rng = np.random.default_rng(1)
    for rpy in rng.uniform(-3, 3, size=(200, 3)):
        R = transforms.rpy_to_matrix(rpy)
        np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)
        np.testing.assert_allclose(transforms.rpy_to_matrix(transforms.matrix_to_rpy(R)), R, atol=1e-9)


def test_inv_T_and_rotation_angle():
    rng = np.random.default_rng(2)
    Rs = Rotation.random(50, random_state=3)
    T = np.repeat(np.eye(4)[None], 50, 0)
    T[:, :3, :3] = Rs.as_matrix()
    T[:, :3, 3] = rng.normal(size=(50, 3))
    np.testing.assert_allclose(transforms.inv_T(T) @ T, np.repeat(np.eye(4)[None], 50, 0), atol=1e-12)
    ang = transforms.rotation_angle(np.eye(3)[None].repeat(50, 0), Rs.as_matrix())
    np.testing.assert_allclose(ang, Rs.magnitude(), atol=1e-9)
    assert transforms.rotation_angle(np.eye(3), transforms.rot_x(1e-7)) == pytest.approx(1e-7, rel=1e-6)


def test_cli_help_and_version_subprocess():
    out = seamplan("--help")
    assert out.returncode == 0 and "plan" in out.stdout
    out = seamplan("--version")
    assert out.returncode == 0 and out.stdout.startswith("seamplan ")


def _strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm (iterative): the strongly connected components with more than one node."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        x = stack.pop()
                        on.discard(x)
                        comp.append(x)
                        if x == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
            elif w not in index:
                index[w] = low[w] = counter[0]
                counter[0] += 1
                stack.append(w)
                on.add(w)
                work.append((w, iter(sorted(graph[w]))))
            elif w in on:
                low[v] = min(low[v], index[w])
    return out


def test_no_import_cycles_function_level_imports_included():
    import grimp

    g = grimp.build_graph("pipeline")  # every import statement, inside functions too
    graph = {m: set(g.find_modules_directly_imported_by(m)) for m in g.modules}
    assert _strongly_connected(graph) == []


def test_cycle_finder_finds_a_planted_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _strongly_connected(graph) == [["a", "b", "c"]]


def test_public_tntp_import_is_the_planning_code():
    from pipeline.planning import baselines, cost, tntp
    from pipeline.tntp import best_by_cost, random_greedy_stats, solve_tntp

    assert solve_tntp is tntp.solve_tntp
    assert best_by_cost is cost.best_by_cost and random_greedy_stats is baselines.random_greedy_stats


def test_every_module_is_in_a_layer_of_the_import_contract():
    import tomllib

    cfg = tomllib.loads((Path(__file__).resolve().parent.parent / "pyproject.toml").read_text())
    (contract,) = [c for c in cfg["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    layers = [{m.strip() for m in row.split("|")} for row in contract["layers"]]
    named = set().union(*layers)
    assert len(layers) >= 5
    for mod in MODULES:
        if mod == "pipeline":
            continue
        top = ".".join(mod.split(".")[:2])
        assert top in named, f"{mod} is in no layer of the import-linter contract"


def test_readonly_copies_writable_input_and_freezes_the_result():
    from pipeline.geometry.arrays import readonly

    a = np.arange(6.0).reshape(2, 3)
    r = readonly(a)
    assert a.flags.writeable and not r.flags.writeable  # the caller's array is left alone
    a[0, 0] = 99.0
    assert r[0, 0] == 0.0
    with pytest.raises(ValueError):
        r[0, 0] = 1.0
    assert readonly(r) is r  # already frozen: no copy
    assert readonly(r, np.int64).dtype == np.int64 and readonly(a.T).flags.c_contiguous


def test_data_folder_from_option_and_environment(tmp_path):
    from conftest import assert_one_line_error

    data = tmp_path / "data"
    shutil.copytree(resources.robots_dir(), data / "robots")
    shutil.copytree(resources.workpieces_dir(), data / "workpieces")
    shutil.copy(data / "robots" / "tools" / "torch22.yaml", data / "robots" / "tools" / "mytorch.yaml")
    by_option = seamplan("--data", data, "tools", cwd=tmp_path)
    by_env = seamplan("tools", cwd=tmp_path, env={"SEAMPLAN_DATA": str(data)})
    default = seamplan("tools", cwd=tmp_path, env={"SEAMPLAN_DATA": ""})
    assert by_option.returncode == by_env.returncode == default.returncode == 0
    assert "mytorch" in by_option.stdout and "mytorch" in by_env.stdout and "mytorch" not in default.stdout
    assert_one_line_error(seamplan("--data", tmp_path / "nope", "robots"), 2, "--data", "robots/")
    assert_one_line_error(
        seamplan("robots", env={"SEAMPLAN_DATA": str(tmp_path)}), 2, "SEAMPLAN_DATA", "robots/"
    )


def test_readme_lists_every_exit_code_and_the_module_map_matches_the_tree():
    import re

    from pipeline.errors import ExitCode

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    para = readme[readme.index("Exit codes (every command") :].split("\n\n")[0]
    listed = {int(n) for n in re.findall(r"(?:^|[;:] )(\d+) ", para.replace("\n", " "))}
    assert listed == {int(c) for c in ExitCode}
    table = readme[readme.index("## Where things are (module map)") : readme.index("## Design notes")]
    named = set(re.findall(r"[`/]([a-z_0-9]+)\.py`", table))
    packages = {m for m in MODULES if hasattr(importlib.import_module(m), "__path__")}
    on_disk = {m.rsplit(".", 1)[-1] for m in set(MODULES) - packages}
    on_disk = {m for m in on_disk if not m.startswith("cmd_")}  # the map says "one cmd_*.py per command"
    assert "cmd_*.py" in table
    assert on_disk - named == set(), f"modules missing from the README map: {sorted(on_disk - named)}"
    assert named - on_disk == set(), f"README map names modules that do not exist: {sorted(named - on_disk)}"


def test_every_sub_package_is_in_the_wheel():
    """pyproject lists packages by hand (the data folders are mapped in): a missing one breaks the wheel."""
    import tomllib

    cfg = tomllib.loads((Path(__file__).resolve().parent.parent / "pyproject.toml").read_text())
    listed = set(cfg["tool"]["setuptools"]["packages"])
    packages = {m for m in MODULES if hasattr(importlib.import_module(m), "__path__")}
    assert packages <= listed, sorted(packages - listed)
    assert all(p.startswith("pipeline") and " " not in p for p in listed)
