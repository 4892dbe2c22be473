"""``seamplan place``: the moved part scores exactly what planning the moved spec gives (the oracle),
best never worse than the spec pose, resume by counting work, Ctrl-C, Dask, bad input, determinism."""

from __future__ import annotations

import json
import signal

import numpy as np
import pytest
import yaml
from conftest import MINIMAL, TEE, assert_one_line_error, run_main, start_held, write

from pipeline.app.job import run_plan
from pipeline.app.place import (
    KEYS,
    SCORE,
    ZERO,
    Grid,
    PlaceError,
    _rank,
    base_context,
    best_spec_text,
    moved_cell,
    offset_transform,
    parse_range,
    run_place,
    score_point,
)
from pipeline.cell.load import load_spec
from pipeline.cell.workpiece import build_workpiece
from pipeline.errors import SpecError
from pipeline.resources import workpieces_dir
from pipeline.seams.extract import extract_seams, move_seams
from pipeline.validation import read_yaml

WP = workpieces_dir()


def _plan_moved(spec, offset, tmp_path) -> dict:
    """The slow path: write the moved spec (as <name>.best.yaml is written) and plan it for real.

    In the spec's weld order (``planner.order: given``): a placement is scored on the seams as the spec
    orders and orients them (sequencing every grid point would multiply its plans).
    """
    base = base_context(spec)
    raw, _ = read_yaml(base.cell.source)
    text = best_spec_text(base.cell, raw, offset, base.fixed, "x")
    data = yaml.safe_load(text)
    data.setdefault("planner", {})["order"] = "given"
    moved = write(tmp_path, yaml.safe_dump(data, sort_keys=False), "moved.yaml")
    s = run_plan(moved, tmp_path / "moved.mcap").summary
    return {k: s[k] for k in SCORE}


def _same_score(row: dict, ref: dict, rel: float = 1e-9) -> None:
    assert row["error"] is None, row["error"]
    assert row["reconfigurations"] == ref["reconfigurations"]
    assert row["gaps"] == ref["gaps"]
    assert row["unreachable_length"] == pytest.approx(ref["unreachable_length"], abs=1e-9)
    assert row["estimated_cycle_time"] == pytest.approx(ref["estimated_cycle_time"], rel=rel)


# --------------------------------------------------------------------------------------------------
# the oracle: a moved context scores what `seamplan plan` of the moved spec reports


@pytest.mark.parametrize(
    "name, offset",
    [
        ("tee", (15.0, 0.0, 0.0, 0.0)),
        ("tee", (-10.0, 10.0, 5.0, 30.0)),  # yaw: the loop starts elsewhere (largest-x rule)
        ("offset_tee", (0.0, -10.0, 0.0, -20.0)),
        ("lateral", (5.0, 0.0, 0.0, 10.0)),
        ("sphere_ring", (0.0, 20.0, 0.0, 45.0)),
        ("rib_fillet", (10.0, 0.0, 0.0, -135.0)),  # the two pieces swap order and names
        ("paper_path", (0.02, -0.03, 0.0, 15.0)),  # no workpiece: the path is the part
        ("cube_plate", (10.0, -5.0, 0.0, 30.0)),  # a CAD part, one seam with four corner pivots
    ],
)
def test_moved_context_scores_what_planning_the_moved_spec_gives(name, offset, tmp_path):
    base = base_context(WP / f"{name}.yaml")
    row = score_point(base, offset)
    # a CAD part's joints are detected again at the moved pose, on a 1 um grid (detect_joints' snap)
    _same_score(
        row, _plan_moved(WP / f"{name}.yaml", offset, tmp_path), 1e-5 if name == "cube_plate" else 1e-9
    )


def test_moved_seams_equal_seams_extracted_at_the_moved_pose(tmp_path):
    cases = (("tee", (-20.0, 0.0, 0.0, 37.0)), ("rib_fillet", (5.0, 0.0, 0.0, -135.0)))
    for name, offset in (*cases, ("cube_plate", (10.0, -5.0, 0.0, 30.0))):
        base = base_context(WP / f"{name}.yaml")
        raw, _ = read_yaml(base.cell.source)
        ref_cell = load_spec(write(tmp_path, best_spec_text(base.cell, raw, offset, base.fixed, "x")))
        ref = extract_seams(ref_cell, build_workpiece(ref_cell))
        T = offset_transform(base.cell, offset)
        got = move_seams(list(base.context.seams), moved_cell(base.cell, T), T)
        assert [s.name for s in got] == [s.name for s in ref]
        tol = 1e-5 if name == "cube_plate" else 1e-9  # CAD: detected again at the pose, on a 1 um grid
        for a, b in zip(got, ref, strict=True):
            assert np.allclose(a.pivots, b.pivots, atol=tol)
            assert np.allclose(a.s, b.s, atol=tol)
            assert np.allclose(a.T_world_tcp, b.T_world_tcp, atol=100 * tol)
        assert np.allclose(ref_cell.T_world_part, T @ base.cell.T_world_part, atol=1e-12)


# --------------------------------------------------------------------------------------------------
# a small grid end to end: best, the spec pose, best.yaml, resume, determinism


@pytest.fixture(scope="module")
def tee_grid(tmp_path_factory):
    out = tmp_path_factory.mktemp("place")
    res = run_place(TEE, out, Grid.parse(x="-10:10:3", yaw="0:20:2"), jobs=1)
    return res, out


def test_best_is_never_worse_than_the_spec_pose_and_the_spec_pose_is_the_plan(tee_grid, tee_job):
    res, out = tee_grid
    s = json.loads((out / "placement.json").read_text())
    assert s["complete"] and len(s["grid"]) == 6 and s["units"] == {"length": "mm", "angle": "deg"}
    zero = [r for r in s["grid"] if tuple(r[k] for k in KEYS) == ZERO]
    assert zero == [s["spec_pose"]]
    units = s["units"]
    assert _rank(s["best"], units, 0)[:5] <= _rank(s["spec_pose"], units, 0)[:5]
    ref = {k: tee_job.summary[k] for k in SCORE}
    _same_score(s["spec_pose"], ref)
    for r in s["grid"]:
        assert set(r) == {*KEYS, *SCORE, "error"}
    csv_lines = (out / "placement.csv").read_text().splitlines()
    assert csv_lines[0] == "dx,dy,dz,dyaw,unreachable_length,reconfigurations,gaps,estimated_cycle_time,error"
    assert len(csv_lines) == 7
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["heatmap_dz0_dyaw0.png", "heatmap_dz0_dyaw20.png"]
    assert all((out / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_planning_best_yaml_reproduces_the_reported_count(tee_grid, tmp_path):
    res, out = tee_grid
    s = run_plan(out / "tee.best.yaml", tmp_path / "best.mcap").summary
    _same_score(res.best, {k: s[k] for k in SCORE})


def test_rerun_resumes_and_is_deterministic(tee_grid, tmp_path):
    res, out = tee_grid
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    again = run_place(TEE, out, Grid.parse(x="-10:10:3", yaw="0:20:2"), jobs=1)
    assert (again.computed, again.reused) == (0, 6)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # same bytes, PNGs included
    # a wider grid scores only its new points (the 6 done ones and the spec pose are reused)
    wider = run_place(TEE, tmp_path / "w", Grid.parse(x="-10:10:3", yaw="0:20:2"), jobs=1)
    assert wider.computed == 6
    more = run_place(TEE, tmp_path / "w", Grid.parse(x="-10:10:3", y="0:10:2", yaw="0:20:2"), jobs=1)
    assert (more.computed, more.reused) == (6, 6)
    old = {tuple(r[k] for k in KEYS): r for r in res.rows}
    for r in more.rows:
        if tuple(r[k] for k in KEYS) in old:
            assert r == old[tuple(r[k] for k in KEYS)]


def test_a_changed_spec_is_scored_again(tmp_path):
    spec = write(tmp_path, MINIMAL.replace("spacing: 2", "spacing: 4"))
    first = run_place(spec, tmp_path / "o", Grid.parse(x="0:5:2"), jobs=1)
    assert first.computed == 2
    spec.write_text(MINIMAL.replace("spacing: 2", "spacing: 5"))
    second = run_place(spec, tmp_path / "o", Grid.parse(x="0:5:2"), jobs=1)
    assert (second.computed, second.reused) == (2, 0)


def test_process_pool_and_dask_local_cluster_give_the_same_rows(tee_grid, tmp_path):
    res, _ = tee_grid
    grid = Grid.parse(x="-10:10:3", yaw="0:20:2")
    pool = run_place(TEE, tmp_path / "pool", grid, jobs=2)
    assert pool.rows == res.rows and pool.best == res.best
    dask = run_place(TEE, tmp_path / "dask", Grid.parse(x="0:10:2"), jobs=2, scheduler="local-cluster")
    assert dask.computed == 2
    assert list(dask.rows) == [r for r in res.rows if r["dyaw"] == 0.0 and r["dx"] >= 0]


# --------------------------------------------------------------------------------------------------
# Ctrl-C keeps what is done; a re-run does only the rest


def test_ctrl_c_keeps_the_done_points_and_a_rerun_does_the_rest(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["place", TEE, "--x=-10:10:2", "--y=0:10:2", "-o", out, "--jobs", "1", "--quiet"]
    proc = start_held(args, "place:2/*")  # 4 grid points + the spec pose; held after the 2nd
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err.decode()
    s = json.loads((out / "placement.json").read_text())
    assert s["complete"] is False and s["done"] + (s["spec_pose"] is not None) == 2
    assert not list(out.glob("*.png")) and not (out / "tee.best.yaml").exists()
    rc, _, _ = run_main(args, capsys)
    assert rc == 0
    s = json.loads((out / "placement.json").read_text())
    assert s["complete"] and s["done"] == 4
    res = run_place(TEE, out, Grid.parse(x="-10:10:2", y="0:10:2"), jobs=1)
    assert res.computed == 0


def test_ctrl_c_with_the_process_pool_stops_the_workers_and_keeps_the_done_points(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["place", TEE, "--x=-10:10:3", "--y=0:10:2", "-o", out, "--jobs", "2", "--quiet"]
    proc = start_held(args, "place:*")  # held after the first chunk came back from a worker
    proc.send_signal(signal.SIGINT)  # the command's process only, as `kill -INT`
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    s = json.loads((out / "placement.json").read_text())  # 6 points, the spec pose among them
    assert s["complete"] is False and s["done"] == 1
    res = run_place(TEE, out, Grid.parse(x="-10:10:3", y="0:10:2"), jobs=1)
    assert (res.computed, res.reused) == (5, 1) and res.summary["complete"]


# --------------------------------------------------------------------------------------------------
# bad input: one line naming the flag and the valid form, nothing written


@pytest.mark.parametrize(
    "flag, value, needle",
    [
        ("--x", "1:2", "not of the form a:b:n"),
        ("--y", "a:2:3", "a and b must be numbers"),
        ("--z", "0:1:0", "n must be at least 1"),
        ("--yaw", "0:90:2.5", "n must be an integer"),
        ("--x", "0:inf:3", "finite"),
    ],
)
def test_malformed_range_is_a_one_line_error(flag, value, needle, tmp_path, capsys):
    r = run_main(["place", TEE, f"{flag}={value}", "-o", tmp_path / "o"], capsys)
    assert_one_line_error(r, 2, flag, needle, "valid: " + flag + " a:b:n")
    assert not (tmp_path / "o").exists()


def test_output_folder_that_is_a_file_is_a_one_line_error(tmp_path, capsys):
    f = write(tmp_path, "x", "not_a_dir")
    assert_one_line_error(run_main(["place", TEE, "--x=0:1:2", "-o", f], capsys), 4, "existing file")
    assert f.read_text() == "x"


@pytest.mark.parametrize(
    "args, code, needle",
    [
        (["--jobs", "0"], 2, "--jobs 0"),
        (["--scheduler", "nowhere"], 2, "--scheduler nowhere"),
    ],
)
def test_bad_backend_is_a_one_line_error(args, code, needle, tmp_path, capsys):
    r = run_main(["place", TEE, "--x=0:1:2", "-o", tmp_path / "o", *args], capsys)
    assert_one_line_error(r, code, needle)
    assert not (tmp_path / "o").exists()


def test_bad_spec_is_a_one_line_error(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("travel_speed", "travel_sped"))
    r = run_main(["place", spec, "--x=0:1:2", "-o", tmp_path / "o"], capsys)
    assert_one_line_error(r, 2, "travel_sped")
    assert not (tmp_path / "o").exists()


def test_parse_range_values():
    assert parse_range("--x", "-10:10:3") == (-10.0, 0.0, 10.0)
    assert parse_range("--x", "5:7:1") == (5.0,)
    assert Grid.parse(x="0:1:2", yaw="0:90:3").size == 6
    with pytest.raises(PlaceError, match="more than"):
        Grid.parse(x="0:1:1000", y="0:1:1000")


def test_a_point_that_cannot_be_planned_is_recorded_not_fatal(tmp_path):
    # the part moved onto the robot: the home pose's shoulder is inside it
    base = base_context(TEE)
    row = score_point(base, (-400.0, 0.0, 0.0, 0.0))
    assert "planner.home is in collision with the moved part" in row["error"]
    assert all(row[k] is None for k in SCORE)
    with pytest.raises(SpecError, match="planner.home.* is in collision"):  # as `seamplan plan` says
        _plan_moved(TEE, (-400.0, 0.0, 0.0, 0.0), tmp_path)
    res = run_place(TEE, tmp_path / "o", Grid.parse(x="-400:0:2"), jobs=1)
    assert res.best == res.spec_pose and res.rows[0]["error"]
    assert "-400" in (tmp_path / "o" / "placement.csv").read_text()


def test_refinement_looks_between_the_grid_points_and_resumes(tee_grid, tmp_path):
    res, _ = tee_grid
    units = res.summary["units"]
    grid = Grid.parse(x="-10:10:3", yaw="0:20:2")  # steps 10 mm and 20 deg
    ref = run_place(TEE, tmp_path / "r", grid, jobs=1, refine=2)
    s = ref.summary
    assert ref.rows == res.rows and s["refine"] == 2
    g = res.best
    first = {(g["dx"] + a, g["dyaw"] + b) for a in (-5.0, 0.0, 5.0) for b in (-10.0, 0.0, 10.0)} - {
        (g["dx"], g["dyaw"])
    }
    assert {(r["dx"], r["dyaw"]) for r in s["refined"][:8]} == first  # round 1: half a step around the best
    assert len(s["refined"]) == 16  # round 2: a quarter step around the new best
    assert _rank(ref.best, units, 0)[:5] <= _rank(g, units, 0)[:5]
    plan = run_plan(tmp_path / "r" / "tee.best.yaml", tmp_path / "best.mcap").summary
    _same_score(ref.best, {k: plan[k] for k in SCORE})
    again = run_place(TEE, tmp_path / "r", grid, jobs=1, refine=2)
    assert (again.computed, again.summary) == (0, s)
