"""Bad input, round 2 (issue 12): YAML bombs, broken meshes, device files, implausible numbers, escaping
names, a bad home and ``verify --spec`` of another part. Each: exit 2, one ``seamplan: error:`` line
naming the file, the key and the valid range, no traceback, nothing written.
"""

from __future__ import annotations

import os
import re
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import MINIMAL, TEE, assert_one_line_error, run_main, seamplan, write

from pipeline.validation import MAX_YAML_DEPTH, MAX_YAML_NODES


def plan_fails(tmp_path: Path, capsys, spec: Path, *needles: str, patterns: tuple[str, ...] = ()) -> str:
    """``seamplan plan SPEC -o DIR/x.mcap``: exit 2, one line naming the spec and every needle, DIR empty."""
    out_dir = tmp_path / "out"
    out_dir.mkdir(exist_ok=True)
    res = run_main(["plan", spec, "-o", out_dir / "x.mcap", "--quiet"], capsys)
    line = assert_one_line_error(res, 2, str(spec), *needles)
    for p in patterns:
        assert re.search(p, line), (p, line)
    assert list(out_dir.iterdir()) == []
    return line


# ------------------------------------------------------------------------------------ 1. YAML bombs


def billion_laughs() -> str:
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return "\n".join(lines) + "\n"


def test_billion_laughs_is_refused_at_once(tmp_path, capsys):
    text = billion_laughs()
    assert len(text) < 1100
    t0 = time.perf_counter()
    plan_fails(tmp_path, capsys, write(tmp_path, text), "<yaml>", "aliases", str(MAX_YAML_NODES), "line")
    assert time.perf_counter() - t0 < 5


def test_billion_laughs_in_a_robot_file(tmp_path, capsys):
    robot = write(tmp_path, billion_laughs(), "robot.yaml")
    spec = write(tmp_path, MINIMAL.replace("robot: ur5", f"robot: {robot}"))
    line = assert_one_line_error(run_main(["plan", spec, "-o", tmp_path / "x.mcap"], capsys), 2, "robot.yaml")
    assert str(MAX_YAML_NODES) in line
    assert not (tmp_path / "x.mcap").exists()


def test_deep_nesting_is_refused_without_recursion_error(tmp_path, capsys):
    text = "a: " + "[" * 100_000 + "]" * 100_000 + "\n"
    line = plan_fails(tmp_path, capsys, write(tmp_path, text), "<yaml>", f"deeper than {MAX_YAML_DEPTH}")
    assert "[line 1]" in line
    assert "RecursionError" not in line


def test_recursive_alias(tmp_path, capsys):
    plan_fails(tmp_path, capsys, write(tmp_path, MINIMAL + "x: &x [1, *x]\n"), "<yaml>", "recursive")


def test_aliases_that_stay_small_still_work(tmp_path, capsys):
    from pipeline.cell.load import load_spec

    text = MINIMAL.replace(
        "process: {travel_speed: 8, standoff: 15, spacing: 2}", "process: &p {travel_speed: 8}"
    )
    cell = load_spec(write(tmp_path, text + "planner: {home: &h [0, -100, 60, -50, -90, 0]}\n"))
    assert cell.process.travel_speed == pytest.approx(0.008)


# ------------------------------------------------------------------------------------------ 2. meshes


def mesh_spec(tmp_path: Path, mesh: Path) -> Path:
    return write(
        tmp_path,
        MINIMAL.replace(
            "    - {name: branch,",
            f"    - {{name: blob, mesh: {{file: {mesh}}}}}\n    - {{name: branch,",
        ),
    )


def binary_stl(tris: np.ndarray, count: int | None = None) -> bytes:
    out = bytearray(b"\0" * 80 + struct.pack("<I", len(tris) if count is None else count))
    for t in tris:
        out += struct.pack("<12fH", 0, 0, 0, *t.ravel(), 0)
    return bytes(out)


def cube_triangles() -> np.ndarray:
    import trimesh

    m = trimesh.creation.box(extents=(50, 50, 50))
    return np.asarray(m.vertices)[m.faces]


def test_binary_stl_with_a_wrong_triangle_count(tmp_path, capsys):
    tris = cube_triangles()
    (tmp_path / "bad.stl").write_bytes(binary_stl(tris, count=1000))
    line = plan_fails(
        tmp_path,
        capsys,
        mesh_spec(tmp_path, tmp_path / "bad.stl"),
        "workpiece.solids[1].mesh.file",
        "bad.stl",
    )
    assert "truncated or invalid binary STL" in line
    assert f"{84 + 50 * 1000} bytes" in line and f"found {84 + 50 * len(tris)} bytes" in line
    assert "charset_normalizer" not in line


def test_truncated_binary_stl(tmp_path, capsys):
    data = binary_stl(cube_triangles())
    (tmp_path / "cut.stl").write_bytes(data[: len(data) - 17])
    line = plan_fails(tmp_path, capsys, mesh_spec(tmp_path, tmp_path / "cut.stl"), "cut.stl", "truncated")
    assert f"found {len(data) - 17} bytes" in line


def test_stl_of_a_few_bytes(tmp_path, capsys):
    (tmp_path / "tiny.stl").write_bytes(b"\0" * 10)
    plan_fails(tmp_path, capsys, mesh_spec(tmp_path, tmp_path / "tiny.stl"), "tiny.stl", "at least 84 bytes")


def test_nan_vertices_are_named_not_called_leaky(tmp_path, capsys):
    tris = cube_triangles()
    tris[0, 0, 0] = np.nan
    tris[3, 1, 2] = np.inf
    (tmp_path / "nan.stl").write_bytes(binary_stl(tris))
    line = plan_fails(tmp_path, capsys, mesh_spec(tmp_path, tmp_path / "nan.stl"), "nan.stl", "NaN/inf")
    assert "watertight" not in line
    assert "valid: finite" in line


def test_good_binary_stl_still_loads(tmp_path):
    from pipeline.cell.load import load_spec

    (tmp_path / "cube.stl").write_bytes(binary_stl(cube_triangles()))
    cell = load_spec(mesh_spec(tmp_path, tmp_path / "cube.stl"))
    assert cell.solids[1].kind == "mesh" and len(cell.solids[1].faces) == 12


def test_device_as_mesh_is_refused(tmp_path, capsys):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    plan_fails(tmp_path, capsys, mesh_spec(tmp_path, Path("/dev/zero")), "/dev/zero", "not a regular file")


def test_fifo_as_mesh_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.stl"
    os.mkfifo(fifo)
    (tmp_path / "out").mkdir()
    # a subprocess, so that a regression (open() blocking on the FIFO) fails by timeout, not by hanging
    res = seamplan(
        "plan", mesh_spec(tmp_path, fifo), "-o", tmp_path / "out" / "x.mcap", "--quiet", timeout=120
    )
    assert_one_line_error(res, 2, "pipe.stl", "not a regular file", "mesh.file")
    assert list((tmp_path / "out").iterdir()) == []


def test_fifo_as_spec_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)
    res = seamplan("plan", fifo, "-o", tmp_path / "x.mcap", "--quiet", timeout=120)
    assert_one_line_error(res, 2, "spec.yaml", "not a regular file")


# ------------------------------------------------------------------------------ 3. plausibility bounds


MINIMAL_M = """\
units: {length: m, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [0.46, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: main,   cylinder: {radius: 0.06, length: 0.5, center: [0, 0, 0.06], axis: [1, 0, 0]}}
    - {name: branch, cylinder: {radius: 0.03, length: 0.15, center: [0, 0, 0.135], axis: [0, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process: {travel_speed: 8, standoff: 0.015, spacing: 0.002}
"""


def test_travel_speed_in_mm_written_in_metres(tmp_path, capsys):
    line = plan_fails(tmp_path, capsys, write(tmp_path, MINIMAL_M), "process.travel_speed", "8 m/s")
    assert "did you mean 8 mm/s?" in line and "units: {length: mm}" in line
    assert "0.5 to 100 mm/s" in line and "[line 11]" in line


def test_the_metre_spec_loads_at_a_plausible_speed(tmp_path):
    from pipeline.cell.load import load_spec

    cell = load_spec(write(tmp_path, MINIMAL_M.replace("travel_speed: 8", "travel_speed: 0.008")))
    assert cell.process.travel_speed == pytest.approx(0.008)


@pytest.mark.parametrize(
    ("old", "new", "needles"),
    [
        ("travel_speed: 8", "travel_speed: 0.008", ("0.008 mm/s", "did you mean 0.008 m/s?", "{length: m}")),
        ("travel_speed: 8", "travel_speed: 500", ("0.5 to 100 mm/s", "wrong value?")),
        ("spacing: 2", "spacing: 80", ("process.spacing", "0.001 to 50 mm")),
        ("spacing: 2", "spacing: 0.0005", ("process.spacing", "0.001 to 50 mm", "GB")),
        ("travel_speed: 8", "travel_speed: 8, path_acc: 500000", ("process.path_acc", "m/s^2")),
        ("travel_speed: 8", "travel_speed: 8, path_acc: 0.0001", ("process.path_acc", "did you mean")),
        ("travel_speed: 8", "travel_speed: 8, path_jerk: 50000000000", ("process.path_jerk", "m/s^3")),
    ],
)
def test_process_numbers_with_a_units_hint(tmp_path, capsys, old, new, needles):
    text = MINIMAL.replace(old, new)
    plan_fails(tmp_path, capsys, write(tmp_path, text), "process.", *needles, patterns=(r"\[line \d+\]",))


def test_eps_cont_in_degrees_written_as_radians(tmp_path, capsys):
    line = plan_fails(
        tmp_path, capsys, write(tmp_path, MINIMAL + "planner: {eps_cont: 0.1}\n"), "planner.eps_cont"
    )
    assert "did you mean 0.1 rad?" in line and "{angle: rad}" in line and "0.005 to 0.5 rad" in line


def test_eps_cont_too_large(tmp_path, capsys):
    text = MINIMAL.replace("angle: deg", "angle: rad") + "planner: {eps_cont: 5}\n"
    line = plan_fails(tmp_path, capsys, write(tmp_path, text), "planner.eps_cont", "0.005 to 0.5 rad")
    assert "did you mean 5 deg?" in line


@pytest.mark.parametrize("rate", [1, 0.125, 8000])
def test_output_rate_bounds(tmp_path, capsys, rate):
    line = plan_fails(
        tmp_path,
        capsys,
        write(tmp_path, MINIMAL + f"output: {{rate: {rate}}}\n"),
        "output.rate",
        "10 to 1000 Hz",
    )
    assert "125 Hz (CB3)" in line and "500 Hz (e-series)" in line


def test_bounds_leave_the_bundled_defaults_alone(tmp_path):
    from pipeline.cell.load import load_spec
    from pipeline.cell.model import DEFAULTS, PLAUSIBLE

    for key, (lo, hi, _unit) in PLAUSIBLE.items():
        if DEFAULTS.get(key) is not None:
            assert lo <= DEFAULTS[key] <= hi, key
    load_spec(write(tmp_path, MINIMAL + "planner: {eps_cont: 5}\noutput: {rate: 125}\n"))


# ------------------------------------------------------------------------------------- 4. cell names


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/abs", ".hidden", "a b", "sub/dir"])
def test_names_that_would_leave_outputs_are_refused(tmp_path, capsys, name):
    spec = write(tmp_path, f"name: {name!r}\n" + MINIMAL)
    (tmp_path / "outputs").mkdir()
    res = run_main(["plan", spec, "--quiet"], capsys, cwd=tmp_path)
    line = assert_one_line_error(res, 2, "spec.yaml: name:", "letters, digits")
    assert "[line 1]" in line
    assert list((tmp_path / "outputs").iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["outputs", "spec.yaml"]


def test_a_file_stem_is_made_safe(tmp_path):
    from pipeline.cell.load import load_spec

    assert load_spec(write(tmp_path, MINIMAL, "my part (v2).yaml")).name == "my_part__v2_"
    assert load_spec(write(tmp_path, MINIMAL, ".hidden.yaml")).name == "_hidden"
    assert load_spec(write(tmp_path, "name: tee-2.b_c\n" + MINIMAL)).name == "tee-2.b_c"


# -------------------------------------------------------------------------------------- 5. bad home


def test_home_outside_the_joint_limits(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL + "planner: {home: [0, -90, 200, 0, 0, 0]}\n")
    line = plan_fails(tmp_path, capsys, spec, "planner.home", "joint 3", "joint limits", "[-180, 180] deg")
    assert "collision-free" in line


def test_home_in_collision(tmp_path, capsys):
    spec = write(
        tmp_path, MINIMAL + "planner: {home: [0, 90, 0, 0, 0, 0]}\nobstacles:\n  - {floor: {z: 0}}\n"
    )
    plan_fails(tmp_path, capsys, spec, "planner.home", "in collision", "floor", "valid: collision-free")


def test_robot_file_home_in_collision_names_the_robot_file(tmp_path, capsys):
    # a block around the TCP of the UR5 file's home (about [321, 57, 378] mm)
    spec = write(
        tmp_path,
        MINIMAL + "obstacles:\n  - {name: block, box: {size: [150, 150, 150], center: [321, 57, 378]}}\n",
    )
    line = plan_fails(tmp_path, capsys, spec, "robot.yaml: home", "in collision", "block", "set planner.home")
    assert "ur5" in line


# ------------------------------------------------------------------------------ 6. verify --spec other


def test_verify_with_the_spec_of_another_part(tee_job, tmp_path, capsys):
    other = write(tmp_path, TEE.read_text().replace("{name: saddle,", "{name: other,"), "other.yaml")
    res = run_main(["verify", tee_job.mcap, "--spec", other], capsys)
    line = assert_one_line_error(res, 2, "other.yaml", "seams", "saddle", "other", str(tee_job.mcap))
    assert "KeyError" not in line
