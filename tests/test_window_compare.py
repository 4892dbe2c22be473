"""Torch-angle windows at the user's boundary: bad window keys through ``seamplan plan``, and
``seamplan compare``'s nominal-only vs windowed columns against what ``seamplan plan`` reports."""

import json
import math
import re

import pytest
from conftest import MINIMAL, assert_one_line_error, run_main, seamplan, write

import pipeline.app.compare as compare_mod

#: MINIMAL (the tee's solids, 2 mm spacing, no wall: a few seconds per plan) with ±5° windows.
WINDOWED = MINIMAL.replace("spacing: 2}", "spacing: 2, work_angle_tolerance: 5, travel_angle_tolerance: 5}")
assert WINDOWED != MINIMAL

ROW_KEYS = {
    "reconfigurations",
    "gaps",
    "seam_length",
    "welded_length",
    "unreachable_length",
    "estimated_cycle_time",
    "reachable_waypoints",
    "deviating_waypoints",
    "max_deviation",
    "max_work_deviation",
    "max_travel_deviation",
    "samples",
}


def test_all_names_resolve():
    for name in compare_mod.__all__:
        assert hasattr(compare_mod, name), name


# ------------------------------------------------------------------------------------ bad window keys


def with_keys(process: str = "", planner: str = "") -> str:
    text = MINIMAL.replace("spacing: 2}", f"spacing: 2{', ' + process if process else ''}}}")
    return text + (f"planner: {{{planner}}}\n" if planner else "")


BAD = [
    (
        "negative work tolerance",
        with_keys(process="work_angle_tolerance: -5"),
        "process.work_angle_tolerance",
    ),
    (
        "negative travel tolerance",
        with_keys(process="travel_angle_tolerance: -1"),
        "process.travel_angle_tolerance",
    ),
    ("zero angle step", with_keys(planner="angle_step: 0"), "planner.angle_step"),
    (
        "window past 90 deg",
        with_keys(process="work_angle: 80, work_angle_tolerance: 15"),
        "process.work_angle_tolerance",
    ),
    ("zero angle rate", with_keys(process="max_angle_rate: 0"), "process.max_angle_rate"),
    ("negative angle weight", with_keys(planner="angle_weight: -1"), "planner.angle_weight"),
    ("angle step not a number", with_keys(planner="angle_step: fine"), "planner.angle_step"),
]


@pytest.mark.parametrize(("text", "key"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_window_key_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, text, key):
    spec = write(tmp_path, text)
    out_dir = tmp_path / "out"
    line = assert_one_line_error(
        run_main(["plan", spec, "-o", out_dir / "x.mcap", "--quiet"], capsys), 2, str(spec), key
    )
    assert re.search(r"\[line \d+\]$", line), line  # points at the line of the spec
    assert not out_dir.exists() or list(out_dir.iterdir()) == []


def test_window_past_90_deg_says_the_bound(tmp_path, capsys):
    spec = write(tmp_path, with_keys(process="work_angle: -80, work_angle_tolerance: 10"))
    line = assert_one_line_error(
        run_main(["plan", spec, "--quiet"], capsys), 2, "process.work_angle_tolerance"
    )
    assert "90" in line
    # just inside: accepted by the loader (80 + 9.9 < 90)
    from pipeline.cell.load import load_spec

    ok = load_spec(
        write(tmp_path, with_keys(process="work_angle: -80, work_angle_tolerance: 9.9"), "ok.yaml")
    )
    assert ok.process.work_angle_tolerance == pytest.approx(math.radians(9.9))


# ---------------------------------------------------------------------- compare: nominal vs windowed


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    """``seamplan compare --json`` of the windowed spec, ``seamplan plan --json`` of it without windows
    and ``seamplan compare --json`` of that (as a user runs them)."""
    d = tmp_path_factory.mktemp("window")
    spec, nominal = write(d, WINDOWED, "win.yaml"), write(d, MINIMAL, "nom.yaml")
    runs = [
        seamplan("compare", spec, "--json"),
        seamplan("plan", nominal, "-o", d / "nom.mcap", "--json"),
        seamplan("compare", nominal, "--json"),
    ]
    for r in runs:
        assert r.returncode == 0, r.stderr
    return tuple(json.loads(r.stdout) for r in runs)


def test_compare_json_has_both_columns_with_stable_keys(compared):
    comp, _plan, _ = compared
    w = comp["window"]
    assert {
        "work_angle_tolerance",
        "travel_angle_tolerance",
        "angle_step",
        "max_angle_rate",
        "angle_weight",
    } <= set(w)
    assert w["work_angle_tolerance"] == pytest.approx(math.radians(5))
    assert w["travel_angle_tolerance"] == pytest.approx(math.radians(5))
    assert set(w["nominal"]) == ROW_KEYS == set(w["windowed"])
    assert w["nominal"]["samples"] == 1 and w["windowed"]["samples"] == 9  # 3 x 3 grid, no tool spin


def test_windowed_never_more_reconfigurations_than_nominal(compared):
    comp, _plan, _ = compared
    nom, win = comp["window"]["nominal"], comp["window"]["windowed"]
    assert win["reconfigurations"] <= nom["reconfigurations"]
    # the Table II optimum on the windowed spec is the windowed column's (one seam)
    assert sum(s["optimum"] for s in comp["seams"]) == win["reconfigurations"]


def test_nominal_column_is_what_plan_reports_without_windows(compared):
    comp, plan, _ = compared
    nom = comp["window"]["nominal"]
    for k in ("reconfigurations", "gaps"):
        assert nom[k] == plan[k], k
    for k in ("seam_length", "unreachable_length", "estimated_cycle_time"):
        assert nom[k] == pytest.approx(plan[k], rel=1e-9, abs=1e-12), k
    assert plan["hole_length"] == 0.0  # no hole: the column's welded length is the plan's
    assert nom["welded_length"] == pytest.approx(plan["welded_length"], rel=1e-9, abs=1e-9)
    assert nom["deviating_waypoints"] == 0 and nom["max_deviation"] == 0.0


def test_deviations_are_on_the_sampling_grid(compared):
    comp, _plan, _ = compared
    win = comp["window"]["windowed"]
    step = math.radians(5)
    for k in ("max_work_deviation", "max_travel_deviation"):
        assert win[k] <= step + 1e-12
        assert min(abs(win[k]), abs(win[k] - step)) < 1e-9  # 0 or one step (linspace(-5°, 5°, 3))
    assert win["max_deviation"] <= math.hypot(win["max_work_deviation"], win["max_travel_deviation"]) + 1e-12
    assert win["max_deviation"] >= max(win["max_work_deviation"], win["max_travel_deviation"]) - 1e-12
    assert 0 <= win["deviating_waypoints"] <= win["reachable_waypoints"]
    assert (win["deviating_waypoints"] == 0) == (win["max_deviation"] == 0.0)


def test_spec_without_windows_has_no_window_key(compared):
    _comp, _plan, plain = compared
    assert "window" not in plain


def test_compare_text_shows_the_window_table(tmp_path, capsys):
    spec = write(tmp_path, WINDOWED, "win.yaml")
    code, out, err = run_main(["compare", spec], capsys)
    assert code == 0, err
    flat = " ".join(out.split())
    for word in (
        "torch-angle windows",
        "nominal only",
        "windowed",
        "reconfigurations",
        "waypoints off nominal",
    ):
        assert word in flat, word
