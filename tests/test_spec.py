"""Spec loading: SI conversion, defaults, and one clear one-line error per kind of bad input."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh

import pipeline.cell.load as spec_mod
from pipeline.cell.load import load_spec
from pipeline.errors import MeshError, SpecError
from pipeline.resources import workpieces_dir

BUNDLED = ["tee", "lateral", "offset_tee", "sphere_ring", "rib_fillet", "paper_path"]


@pytest.fixture(autouse=True)
def _resources(monkeypatch):
    # robots/ and robots/tools/ belong to another stage: validate names against a fixed list here
    monkeypatch.setattr(spec_mod, "list_robots", lambda: ["ur10e", "ur5", "ur5e"])
    monkeypatch.setattr(spec_mod, "list_tools", lambda: ["flange", "torch22"])


TEE = """\
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [500, 0, 0], rpy: [0, 0, 90]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 120], axis: [1, 0, 0]}}
    - {name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 195], axis: [0, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process: {travel_speed: 8, travel_angle: 10, standoff: 15, spacing: 2}
"""


def write(tmp_path: Path, text: str, name: str = "cell.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def bad(tmp_path: Path, text: str, exc=SpecError) -> str:
    p = write(tmp_path, text)
    with pytest.raises(exc) as ei:
        load_spec(p)
    msg = str(ei.value)
    assert "\n" not in msg, msg
    assert str(p.resolve()) in msg, msg
    return msg


# --- good input ----------------------------------------------------------------------------------


def test_tee_converted_to_si(tmp_path):
    cell = load_spec(write(tmp_path, TEE))
    assert cell.name == "cell"  # file stem
    assert cell.robot == "ur5" and cell.tool == "torch22"
    # pose: 500 mm along x, yaw 90 deg -> part x axis along world y
    np.testing.assert_allclose(cell.T_world_part[:3, 3], [0.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(cell.T_world_part[:3, 0], [0, 1, 0], atol=1e-12)
    main = cell.solid("main")
    assert (
        main.kind == "cylinder" and main.radius == pytest.approx(0.06) and main.length == pytest.approx(0.5)
    )
    # main axis (part x) is world y; its centre (0, 0, 120) mm in the part is (0.5, 0, 0.12) m in the world
    np.testing.assert_allclose(main.T_world_solid[:3, 2], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(main.T_world_solid[:3, 3], [0.5, 0, 0.12], atol=1e-12)
    # faceting: sagitta r (1 - cos(pi/n)) within the default tolerance 0.05 mm
    for s in cell.solids:
        assert s.radius * (1 - math.cos(math.pi / s.segments)) <= 5e-5
    pr = cell.process
    assert pr.travel_speed == pytest.approx(0.008)
    assert pr.travel_angle == pytest.approx(math.radians(10))
    assert pr.standoff == pytest.approx(0.015) and pr.spacing == pytest.approx(0.002)
    assert pr.work_angle == 0.0
    pl = cell.planner
    assert (pl.eps_cont, pl.eps_sing, pl.tool_spin, pl.seed) == (0.1, 0.005, None, 0)
    assert (pl.clearance, pl.margin, pl.bridge_time, pl.home) == (0.03, 0.0, 5.0, None)
    assert cell.output.rate is None
    assert cell.obstacles == ()
    assert cell.T_world_part.flags.writeable is False


def test_planner_obstacles_and_units(tmp_path):
    text = TEE + textwrap.dedent("""\
        planner: {eps_cont: 5, tool_spin: [-90, 90, 15], seed: 3, clearance: 20, home: [0, -90, 90, 0, 90, 0]}
        output: {rate: 500}
        obstacles:
          - {floor: {z: -10}}
          - {name: post, box: {size: [100, 100, 1000], center: [300, 300, 500], rpy: [0, 0, 45]}}
          - {sphere: {radius: 50, center: [300, 0, 300]}}
          - {cylinder: {radius: 20, length: 400, center: [0, 400, 200], axis: [0, 0, 1]}}
        """)
    cell = load_spec(write(tmp_path, text))
    pl = cell.planner
    assert pl.eps_cont == pytest.approx(math.radians(5))
    np.testing.assert_allclose(pl.tool_spin, np.radians([-90, 90, 15]))
    assert pl.seed == 3 and pl.clearance == pytest.approx(0.02)
    np.testing.assert_allclose(pl.home, np.radians([0, -90, 90, 0, 90, 0]))
    assert cell.output.rate == 500
    floor, post, ball, cyl = cell.obstacles
    assert floor.kind == "halfspace" and floor.name == "floor"
    assert floor.T_world_shape[2, 3] == pytest.approx(-0.01)
    assert post.name == "post" and post.size == pytest.approx((0.1, 0.1, 1.0))
    np.testing.assert_allclose(post.T_world_shape[:3, 0], [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12)
    assert ball.kind == "sphere" and ball.radius == pytest.approx(0.05)
    np.testing.assert_allclose(ball.T_world_shape[:3, 3], [0.3, 0, 0.3])
    assert cyl.kind == "cylinder" and cyl.length == pytest.approx(0.4)
    assert len({o.name for o in cell.obstacles}) == 4


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_workpieces_load(name):
    cell = load_spec(workpieces_dir() / f"{name}.yaml")
    assert cell.robot == "ur5" and cell.tool == "torch22"
    assert cell.seams


def test_paper_path_waypoints_world_frame():
    cell = load_spec(workpieces_dir() / "paper_path.yaml")
    (seam,) = cell.seams
    assert seam.kind == "waypoints" and seam.samples == 301 and seam.interpolate == "cubic"
    Ts = seam.Ts_world_waypoint
    np.testing.assert_allclose(Ts[0, :3, 3], [0.45, -0.40, 0.03])
    # rpy (180, -20, 0) = Ry(-20 deg) Rx(180 deg): tool z down, tilted 20 deg towards +x
    a = math.radians(20)
    np.testing.assert_allclose(Ts[0, :3, 2], [math.sin(a), 0, -math.cos(a)], atol=1e-12)
    assert cell.solids == ()
    assert {o.kind for o in cell.obstacles} == {"halfspace", "sphere"}


def test_robot_and_mesh_paths_resolve_against_spec_folder(tmp_path):
    (tmp_path / "myrobot").mkdir()
    (tmp_path / "myrobot" / "robot.yaml").write_text("name: x\n")
    (tmp_path / "tools").mkdir()
    (tmp_path / "tools" / "t.yaml").write_text("name: t\n")
    (tmp_path / "m").mkdir()
    trimesh.creation.box((20, 20, 20)).export(tmp_path / "m" / "cube.stl")
    p = write(
        tmp_path,
        """\
        units: {length: mm}
        robot: myrobot
        tool: tools/t.yaml
        workpiece:
          solids: [{name: c, mesh: {file: m/cube.stl, scale: 2, pose: {xyz: [500, 0, 0]}}}]
        seams: [{name: r, on_surface: c, plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
        """,
    )
    cell = load_spec(p)
    assert cell.robot == (tmp_path / "myrobot").resolve()
    assert cell.tool == (tmp_path / "tools" / "t.yaml").resolve()
    (c,) = cell.solids
    assert c.file == (tmp_path / "m" / "cube.stl").resolve()
    assert np.ptp(c.vertices, axis=0) == pytest.approx([0.04, 0.04, 0.04])  # 20 mm x scale 2
    np.testing.assert_allclose(c.T_world_solid[:3, 3], [0.5, 0, 0])


# --- bad input: each one line naming file, key path and (where finite) the valid choices -----------


def test_yaml_syntax_error_has_line(tmp_path):
    msg = bad(tmp_path, "robot: ur5\ntool: torch22\nseams: [\n  {name: a, waypoints: [}\n")
    assert "YAML syntax error" in msg and "line 4" in msg


def test_unknown_key_did_you_mean(tmp_path):
    msg = bad(tmp_path, TEE.replace("radius: 30", "radus: 30"))
    assert "workpiece.solids[1].cylinder.radus" in msg
    assert "did you mean 'radius'" in msg and "valid: radius, length, center, axis, segments" in msg
    assert "[line 8]" in msg


def test_unknown_top_level_key(tmp_path):
    msg = bad(tmp_path, TEE + "procces: {spacing: 1}\n")
    assert "procces" in msg and "did you mean 'process'" in msg and "valid:" in msg


def test_wrong_type(tmp_path):
    msg = bad(tmp_path, TEE.replace("radius: 30", "radius: thirty"))
    assert "workpiece.solids[1].cylinder.radius" in msg and "valid number" in msg and "'thirty'" in msg


def test_wrong_vector_length(tmp_path):
    msg = bad(tmp_path, TEE.replace("center: [0, 0, 195]", "center: [0, 195]"))
    assert "workpiece.solids[1].cylinder.center" in msg and "at least 3" in msg


def test_negative_radius(tmp_path):
    msg = bad(tmp_path, TEE.replace("radius: 30", "radius: -30"))
    assert "workpiece.solids[1].cylinder.radius" in msg and "greater than 0" in msg


def test_zero_spacing(tmp_path):
    msg = bad(tmp_path, TEE.replace("spacing: 2", "spacing: 0"))
    assert "process.spacing" in msg and "greater than 0" in msg


def test_unknown_solid_in_seam(tmp_path):
    msg = bad(tmp_path, TEE.replace("intersection: [main, branch]", "intersection: [main, brnch]"))
    assert "seams[0].intersection[1]" in msg and "unknown solid 'brnch'" in msg
    assert "did you mean 'branch'" in msg and "valid: main, branch" in msg


def test_solid_with_two_kinds(tmp_path):
    msg = bad(
        tmp_path, TEE.replace("{name: main,   cylinder:", "{name: main, sphere: {radius: 5}, cylinder:")
    )
    assert "workpiece.solids[0]" in msg and "exactly one of cylinder, box, sphere, mesh" in msg


def test_unknown_unit(tmp_path):
    msg = bad(tmp_path, TEE.replace("length: mm", "length: mmm"))
    assert "units.length" in msg and "'mm'" in msg and "'in'" in msg


def test_unknown_robot(tmp_path):
    msg = bad(tmp_path, TEE.replace("robot: ur5", "robot: ur55"))
    assert "robot: unknown robot 'ur55'" in msg and "valid: ur10e, ur5, ur5e" in msg


def test_unknown_tool(tmp_path):
    msg = bad(tmp_path, TEE.replace("tool: torch22", "tool: torch"))
    assert "tool: unknown tool 'torch'" in msg and "did you mean 'torch22'" in msg and "flange" in msg


def test_missing_mesh_file(tmp_path):
    text = TEE.replace(
        "{name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 195], axis: [0, 0, 1]}}",
        "{name: branch, mesh: {file: nowhere/branch.stl}}",
    )
    msg = bad(tmp_path, text)
    assert "workpiece.solids[1].mesh.file" in msg and "file not found" in msg and "branch.stl" in msg


def test_non_watertight_mesh(tmp_path):
    m = trimesh.creation.box((50, 50, 50))
    trimesh.Trimesh(m.vertices, m.faces[:-2]).export(tmp_path / "open.stl")  # a hole in one side
    text = TEE.replace(
        "{name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 195], axis: [0, 0, 1]}}",
        "{name: branch, mesh: {file: open.stl}}",
    )
    msg = bad(tmp_path, text, MeshError)
    assert "workpiece.solids[1].mesh.file" in msg and "open.stl" in msg and "not watertight" in msg


def test_empty_mesh(tmp_path):
    (tmp_path / "empty.stl").write_text("solid empty\nendsolid empty\n")
    text = TEE.replace(
        "{name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 195], axis: [0, 0, 1]}}",
        "{name: branch, mesh: {file: empty.stl}}",
    )
    msg = bad(tmp_path, text, MeshError)
    assert "workpiece.solids[1].mesh.file" in msg and "empty.stl" in msg
    assert "empty" in msg or "cannot read" in msg


def test_corrupt_mesh(tmp_path):
    (tmp_path / "junk.ply").write_bytes(b"ply\nformat garbage\n\x00\x01\x02")
    text = TEE.replace(
        "{name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 195], axis: [0, 0, 1]}}",
        "{name: branch, mesh: {file: junk.ply}}",
    )
    msg = bad(tmp_path, text, MeshError)
    assert "workpiece.solids[1].mesh.file" in msg and "junk.ply" in msg


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_nan_inf(tmp_path, value):
    msg = bad(tmp_path, TEE.replace("center: [0, 0, 195]", f"center: [0, {value}, 195]"))
    assert "workpiece.solids[1].cylinder.center[1]" in msg and "finite number" in msg


def test_mm_written_as_m_is_too_large(tmp_path):
    msg = bad(tmp_path, TEE.replace("units: {length: mm, angle: deg}", "units: {angle: deg}"))
    assert "workpiece.pose.xyz" in msg and "wrong length unit" in msg and "length: mm" in msg


def test_part_larger_than_10_m(tmp_path):
    text = TEE.replace("units: {length: mm, angle: deg}", "units: {angle: deg}").replace(
        "xyz: [500, 0, 0]", "xyz: [0.5, 0, 0]"
    )
    msg = bad(tmp_path, text)
    assert "workpiece.solids" in msg and "m across" in msg and "length: mm" in msg


def test_m_written_as_mm_is_too_small(tmp_path):
    text = TEE.replace("radius: 60, length: 500", "radius: 0.06, length: 0.5").replace(
        "radius: 30, length: 150", "radius: 0.03, length: 0.15"
    )
    msg = bad(tmp_path, text)
    assert "workpiece.solids[0]" in msg and "mm across" in msg and "length: m" in msg


def test_waypoint_path_in_wrong_units(tmp_path):
    msg = bad(
        tmp_path,
        """\
        robot: ur5
        tool: flange
        seams:
          - {name: p, waypoints: [{xyz: [400, 0, 100]}, {xyz: [500, 100, 100]}]}
        """,
    )
    assert "seams[0].waypoints" in msg and "wrong length unit" in msg


def test_missing_required_key(tmp_path):
    msg = bad(tmp_path, TEE.replace("robot: ur5\n", ""))
    assert "robot: missing required key 'robot'" in msg


def test_seam_needs_workpiece(tmp_path):
    msg = bad(tmp_path, "robot: ur5\ntool: flange\nseams: [{name: s, intersection: [a, b]}]\n")
    assert "seams[0]" in msg and "workpiece" in msg


def test_plane_only_with_on_surface(tmp_path):
    msg = bad(
        tmp_path,
        TEE.replace(
            "{name: saddle, intersection: [main, branch]}",
            "{name: saddle, intersection: [main, branch], plane: {point: [0, 0, 0], normal: [0, 0, 1]}}",
        ),
    )
    assert "seams[0]" in msg and "plane is only used with on_surface" in msg


def test_zero_axis(tmp_path):
    msg = bad(tmp_path, TEE.replace("axis: [0, 0, 1]", "axis: [0, 0, 0]"))
    assert "workpiece.solids[1].cylinder.axis" in msg and "non-zero" in msg


def test_missing_spec_file(tmp_path):
    with pytest.raises(SpecError, match="file not found"):
        load_spec(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    ("text", "value"), [("2e-3", 2e-3), ("2E-3", 2e-3), ("+2e-3", 2e-3), ("0.002", 2e-3)]
)
def test_exponent_numbers_without_a_dot_are_numbers(tmp_path, text, value):
    """YAML 1.1 (PyYAML) reads ``2e-3`` as a string; users write it: it must be the number."""
    cell = load_spec(write(tmp_path, TEE.replace("spacing: 2}", f"spacing: 2, path_tolerance: {text}}}")))
    assert cell.process.path_tolerance == pytest.approx(value * 1e-3)  # mm -> m


def test_quoted_exponent_stays_a_string(tmp_path):
    msg = bad(tmp_path, TEE.replace("spacing: 2}", 'spacing: 2, path_tolerance: "2e-3"}'))
    assert "process.path_tolerance" in msg and "valid number" in msg
