"""``seamplan batch DIR --cell CELL.yaml``: CAD files of a folder planned next to its specs.

A CAD part must be planned exactly as ``seamplan plan PART --cell CELL`` plans it: the oracle for its
generated ``OUTDIR/<part>.spec.yaml`` is :func:`pipeline.app.cadcell.part_spec_text` (what ``plan``
writes), and for its plan, ``seamplan plan`` of that spec run on its own. Parts: the library's tjoint
(about 2 s at the cell's 4 mm spacing) and the bundled tee with 4 mm spacing.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, assert_one_line_error, seamplan
from test_batch import coarse_copy, listing

from pipeline.app.batch import EXIT_PART_FAILED, run_batch
from pipeline.app.cadcell import part_spec_text
from pipeline.app.parts import BatchError, discover_specs, name_parts, part_hash
from pipeline.io.mcap_read import read_mcap

CAD = REPO / "workpieces" / "cad"

#: The default cell with 4 mm waypoint spacing (fast) and millimetre STL files.
CELL = """\
# a cell for the tests: the default cell, coarser spacing
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece: {units: mm}
process: {travel_speed: 8, work_angle: 0, travel_angle: 10, spacing: 4}
obstacles: [{name: table, floor: {z: 0}}]
"""


def cad_files(name: str) -> set[str]:
    return {f"{name}{e}" for e in (".spec.yaml", ".mcap", ".plan.json", ".hash")}


def spec_files(name: str) -> set[str]:
    return {f"{name}{e}" for e in (".mcap", ".plan.json", ".hash")}


def mtimes(d: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in d.iterdir() if not p.name.startswith("summary.")}


@pytest.fixture(scope="module")
def cad_library(tmp_path_factory) -> tuple[Path, Path]:
    """A folder with tjoint.step, a coarse tee spec and the cell file itself; returns (folder, cell)."""
    lib = tmp_path_factory.mktemp("cadlib")
    shutil.copy(CAD / "tjoint.step", lib / "tjoint.step")
    coarse_copy("tee", lib / "tee.yaml")
    cell = lib / "cell.yaml"
    cell.write_text(CELL)
    return lib, cell


@pytest.fixture(scope="module")
def cad_run(cad_library, tmp_path_factory):
    lib, cell = cad_library
    out = tmp_path_factory.mktemp("cadout") / "out"
    return run_batch(lib, out, cell=cell, jobs=2), out


def test_cad_part_planned_like_seamplan_plan_with_the_cell(cad_library, cad_run, tmp_path):
    lib, cell = cad_library
    res, out = cad_run
    assert res.exit_code == 0
    by = {r.part: r for r in res.rows}
    assert sorted(by) == ["tee", "tjoint"]  # the cell file is no part
    assert {r.status for r in res.rows} == {"ok"}
    assert by["tjoint"].spec == str(lib / "tjoint.step")
    assert listing(out) == cad_files("tjoint") | spec_files("tee") | {"summary.csv", "summary.json"}
    # the generated spec is what `seamplan plan tjoint.step --cell cell.yaml` generates
    text = (out / "tjoint.spec.yaml").read_text()
    assert text == part_spec_text(lib / "tjoint.step", cell=cell)
    plan = json.loads((out / "tjoint.plan.json").read_text())
    assert Path(plan["spec"]).resolve() == (out / "tjoint.spec.yaml").resolve()
    assert plan["waypoints"] < 200  # the cell's 4 mm spacing is used (600 mm of seam)

    # a user re-plans the part alone from the generated spec: the same plan
    alone = seamplan("plan", out / "tjoint.spec.yaml", "-o", tmp_path / "alone.mcap", "--quiet", cwd=REPO)
    assert alone.returncode == 0, alone.stderr
    again = json.loads((tmp_path / "alone.plan.json").read_text())
    for key in ("reconfigurations", "gaps", "waypoints", "cycle_time", "welded_length"):
        assert again[key] == plan[key], key
    ta, tb = read_mcap(out / "tjoint.mcap").trajectory, read_mcap(tmp_path / "alone.mcap").trajectory
    assert np.array_equal(ta.q, tb.q)


def test_rerun_skips_and_cell_or_cad_changes_replan(cad_library, tmp_path):
    # not a copy of cad_run's folders: a CAD part's generated spec names the part and the cell by
    # their absolute paths, so a moved library is planned again
    lib0, _ = cad_library
    lib, out = tmp_path / "lib", tmp_path / "out"
    shutil.copytree(lib0, lib)
    cell = lib / "cell.yaml"
    assert {r.status for r in run_batch(lib, out, cell=cell, jobs=2).rows} == {"ok"}
    before = mtimes(out)

    res = run_batch(lib, out, cell=cell, jobs=2)
    assert {r.part: r.status for r in res.rows} == {"tee": "skipped", "tjoint": "skipped"}
    assert mtimes(out) == before

    # any byte of the cell (a comment) re-plans the CAD part only
    with cell.open("a") as f:
        f.write("# edited\n")
    res = run_batch(lib, out, cell=cell, jobs=2)
    assert {r.part: r.status for r in res.rows} == {"tee": "skipped", "tjoint": "ok"}
    now = mtimes(out)
    assert all(now[f] != before[f] for f in cad_files("tjoint"))
    assert all(now[f] == before[f] for f in spec_files("tee"))
    # the cell's planning settings reach the plan: 2 mm spacing, more waypoints
    cell.write_text(CELL.replace("spacing: 4", "spacing: 2"))
    w4 = json.loads((out / "tjoint.plan.json").read_text())["waypoints"]
    res = run_batch(lib, out, cell=cell, jobs=1)
    assert {r.part: r.status for r in res.rows} == {"tee": "skipped", "tjoint": "ok"}
    assert json.loads((out / "tjoint.plan.json").read_text())["waypoints"] > 1.5 * w4

    # another CAD file under the same name re-plans it; an edited generated spec too
    shutil.copy(CAD / "lap.step", lib / "tjoint.step")
    res = run_batch(lib, out, cell=cell, jobs=1)
    assert {r.part: r.status for r in res.rows} == {"tee": "skipped", "tjoint": "ok"}
    # the library's lap: two 200 mm fillets on each side of the overlap (tjoint: 2 x 300 mm)
    seam = json.loads((out / "tjoint.plan.json").read_text())["seam_length"]
    assert seam == pytest.approx(0.4, abs=1e-3)
    with (out / "tjoint.spec.yaml").open("a") as f:
        f.write("# hand edit\n")
    res = run_batch(lib, out, cell=cell, jobs=1)
    assert {r.part: r.status for r in res.rows} == {"tee": "skipped", "tjoint": "ok"}
    assert "# hand edit" not in (out / "tjoint.spec.yaml").read_text()


def test_part_hash_covers_cad_file_cell_and_at(tmp_path):
    shutil.copy(CAD / "tjoint.step", tmp_path / "tjoint.step")
    cell = tmp_path / "cell.yaml"
    cell.write_text(CELL)
    out = tmp_path / "out"
    out.mkdir()

    def h(at=None, cell_path=cell) -> str:
        (p,) = name_parts([tmp_path / "tjoint.step"], out, cell=cell_path, at=at)
        p.spec_file.write_text(p.spec_text())
        return part_hash(p)

    h0 = h()
    assert h() == h0
    assert h(cell_path=None) != h0  # the default cell
    assert h(at="450,0,0") != h0 and h(at="450,0,0") != h(at="450,0,0,90")
    cell.write_text(CELL + "# comment\n")
    assert h() != h0
    cell.write_text(CELL)
    assert h() == h0
    data = (tmp_path / "tjoint.step").read_bytes()
    (tmp_path / "tjoint.step").write_bytes((CAD / "lap.step").read_bytes())
    assert h() != h0
    (tmp_path / "tjoint.step").write_bytes(data)
    assert h() == h0


def test_default_cell_and_local_cluster(cad_library, cad_run, tmp_path):
    """Without --cell a CAD part is planned in the default cell; Dask's local cluster plans the same."""
    lib, cell = cad_library
    res_pool, out_pool = cad_run
    res = run_batch(lib, tmp_path / "lc", cell=cell, scheduler="local-cluster", jobs=1)
    assert res.summary["backend"] == "dask-local-cluster"
    assert {r.part: r.status for r in res.rows} == {"tee": "ok", "tjoint": "ok"}
    for name in ("tee", "tjoint"):
        a = read_mcap(out_pool / f"{name}.mcap").trajectory
        b = read_mcap(tmp_path / "lc" / f"{name}.mcap").trajectory
        assert np.array_equal(a.q, b.q), name
    assert (tmp_path / "lc" / "tjoint.spec.yaml").read_text() == (out_pool / "tjoint.spec.yaml").read_text()

    one = tmp_path / "one"
    one.mkdir()
    shutil.copy(CAD / "tjoint.step", one / "tjoint.step")
    r = seamplan("batch", one, "-o", tmp_path / "d", "--quiet", cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "d" / "tjoint.spec.yaml").read_text() == part_spec_text(one / "tjoint.step")


def test_bad_cad_parts_fail_alone_and_the_batch_goes_on(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    coarse_copy("tee", lib / "tee.yaml")
    (lib / "broken.stl").write_text("solid broken\n  facet normal 0 0 1\n    outer loop\nnonsense\n")
    (lib / "garbage.step").write_text("ISO-10303-21;\nHEADER;\nthis is no STEP file\n")
    cell = tmp_path / "cell.yaml"
    cell.write_text(CELL)
    out = tmp_path / "out"
    r = seamplan("batch", lib, "-o", out, "--cell", cell, "--quiet", cwd=REPO)
    assert r.returncode == EXIT_PART_FAILED, r.stderr
    rows = {x["part"]: x for x in json.loads((out / "summary.json").read_text())["parts"]}
    assert {k: v["status"] for k, v in rows.items()} == {"broken": "failed", "garbage": "failed", "tee": "ok"}
    assert "broken.stl: no triangles in the file" in rows["broken"]["error"]
    assert "garbage.step: cannot be read as .step" in rows["garbage"]["error"]
    assert all("\n" not in v["error"] for v in rows.values())
    assert "part broken failed: " in r.stderr and "part garbage failed: " in r.stderr
    assert listing(out) == spec_files("tee") | {"summary.csv", "summary.json"}  # nothing stale

    # a cell with a part of its own: every CAD part fails with the cell's one-line error
    shutil.copy(CAD / "tjoint.step", lib / "tjoint.step")
    (lib / "broken.stl").unlink()
    (lib / "garbage.step").unlink()
    cell.write_text(CELL.replace("workpiece: {units: mm}", "workpiece: {file: other.step}"))
    r = seamplan("batch", lib, "-o", out, "--cell", cell, "--quiet", cwd=REPO)
    assert r.returncode == EXIT_PART_FAILED, r.stderr
    rows = {x["part"]: x for x in json.loads((out / "summary.json").read_text())["parts"]}
    assert rows["tee"]["status"] == "skipped" and rows["tjoint"]["status"] == "failed"
    assert "cell.yaml" in rows["tjoint"]["error"] and "a cell spec gives no part" in rows["tjoint"]["error"]
    assert listing(out) == spec_files("tee") | {"summary.csv", "summary.json"}


def test_batch_input_errors_for_cad_parts(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    shutil.copy(CAD / "bracket.step", lib / "bracket.step")
    coarse_copy("tee", lib / "bracket.yaml")
    r = seamplan("batch", lib, "-o", tmp_path / "o1", cwd=REPO)
    line = assert_one_line_error(r, 2, "part name 'bracket'", "bracket.step", "bracket.yaml")
    assert "rename one" in line
    (lib / "bracket.yaml").unlink()
    shutil.copy(CAD / "bracket_fused.stl", lib / "bracket.stl")
    r = seamplan("batch", lib, "-o", tmp_path / "o2", cwd=REPO)
    assert_one_line_error(r, 2, "part name 'bracket'", "bracket.step", "bracket.stl")
    r = seamplan("batch", lib, "-o", tmp_path / "o3", "--cell", tmp_path / "missing.yaml", cwd=REPO)
    assert_one_line_error(r, 2, "--cell", "missing.yaml", "no such file")
    r = seamplan("batch", lib, "-o", tmp_path / "o4", "--at", "1,2", cwd=REPO)
    assert_one_line_error(r, 2, "--at '1,2'", "x,y,z[,yaw]")
    assert not any((tmp_path / o).exists() for o in ("o1", "o2", "o3", "o4"))


def test_discovery_of_cad_files(tmp_path):
    lib = tmp_path / "lib"
    (lib / "meshes").mkdir(parents=True)
    for rel in ("a.step", "b.STL", "c.yaml", "cell.yaml", "meshes/rib.stl", "notes.txt", "d.glb"):
        (lib / rel).write_text("x\n")
    (lib / "c.yaml").write_text("workpiece:\n  solids:\n    - {name: rib, mesh: {file: meshes/rib.stl}}\n")
    names = lambda ps: sorted(p.relative_to(lib).as_posix() for p in ps)  # noqa: E731
    assert names(discover_specs(lib)) == ["a.step", "b.STL", "c.yaml", "cell.yaml", "d.glb"]
    # the cell is no part; a mesh a spec names is its input, not a part
    assert names(discover_specs(lib, recursive=True, cell=lib / "cell.yaml")) == [
        "a.step",
        "b.STL",
        "c.yaml",
        "d.glb",
    ]
    # OUTDIR = the folder: the generated specs of its CAD parts are no parts on the next run
    (lib / "a.spec.yaml").write_text("x\n")
    (lib / "z.spec.yaml").write_text("x\n")  # a spec that merely looks generated stays
    got = names(discover_specs(lib, cell=lib / "cell.yaml", out_dir=lib))
    assert got == ["a.step", "b.STL", "c.yaml", "d.glb", "z.spec.yaml"]
    assert names(discover_specs(lib, cell=lib / "cell.yaml")) == [
        "a.spec.yaml",
        "a.step",
        "b.STL",
        "c.yaml",
        "d.glb",
        "z.spec.yaml",
    ]
    only = tmp_path / "only"
    only.mkdir()
    (only / "cell.yaml").write_text("x\n")
    with pytest.raises(BatchError, match="nothing to plan"):
        discover_specs(only, cell=only / "cell.yaml")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BatchError, match=r"no spec files .* or CAD files \(\*\.step"):
        discover_specs(empty)
    assert os.listdir(empty) == []
