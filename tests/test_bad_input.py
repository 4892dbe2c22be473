"""The bad-input corpus: every case gives ONE line on stderr naming file/field/choices, a documented exit
code, no traceback, and leaves nothing partial on disk.

Most cases run the real console entry point `pipeline.cli.main` in-process (fast); a few run it in a
subprocess to check what a shell user sees.
"""

import os
import re
import struct
from pathlib import Path

from conftest import MINIMAL, assert_one_line_error, run_main, seamplan, write

from pipeline.resources import robots_dir, tools_dir, workpieces_dir


def plan_fails(tmp_path, capsys, spec: Path, code: int, *patterns: str):
    out_dir = tmp_path / "out"
    line = assert_one_line_error(run_main(["plan", spec, "-o", out_dir / "x.mcap", "--quiet"], capsys), code)
    for p in patterns:
        assert re.search(p, line), f"{p!r} not in {line!r}"
    assert not out_dir.exists() or list(out_dir.iterdir()) == []
    return line


# ----------------------------------------------------------------------------------------------- spec


def test_yaml_syntax_error_names_file_and_line(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("robot: ur5", "robot: [ur5"))
    plan_fails(tmp_path, capsys, spec, 2, re.escape(str(spec)), r"line \d+")


def test_empty_yaml(tmp_path, capsys):
    plan_fails(tmp_path, capsys, write(tmp_path, ""), 2, "spec.yaml")


def test_yaml_not_a_mapping(tmp_path, capsys):
    plan_fails(tmp_path, capsys, write(tmp_path, "- just\n- a list\n"), 2, "spec.yaml")


def test_unknown_key_did_you_mean(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("process: {travel_speed", "process: {travel_sped"))
    plan_fails(tmp_path, capsys, spec, 2, "process", "travel_sped", "did you mean.*travel_speed")


def test_duplicate_key_is_refused(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL + "obstacles:\n  - {floor: {z: 0}}\nobstacles:\n  - {floor: {z: -1}}\n")
    plan_fails(tmp_path, capsys, spec, 2, "obstacles", "duplicate key", r"line \d+")


def test_wrong_units_lists_choices(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("length: mm", "length: inch"))
    plan_fails(tmp_path, capsys, spec, 2, r"units\.length", "mm")


def test_nan_value(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("radius: 60", "radius: .nan"))
    plan_fails(tmp_path, capsys, spec, 2, r"solids\[0\]", "radius")


def test_inf_value(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("travel_speed: 8", "travel_speed: .inf"))
    plan_fails(tmp_path, capsys, spec, 2, "travel_speed")


def test_negative_radius(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("radius: 30", "radius: -30"))
    plan_fails(tmp_path, capsys, spec, 2, r"solids\[1\]", "radius")


def test_zero_spacing(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("spacing: 2", "spacing: 0"))
    plan_fails(tmp_path, capsys, spec, 2, "spacing")


def test_wrong_type(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("travel_speed: 8", "travel_speed: fast"))
    plan_fails(tmp_path, capsys, spec, 2, "travel_speed")


def test_seam_names_unknown_solid(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("intersection: [main, branch]", "intersection: [main, brnch]"))
    plan_fails(tmp_path, capsys, spec, 2, "brnch", "main")


def test_solids_that_do_not_meet(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("center: [0, 0, 135]", "center: [0, 300, 135]"))
    plan_fails(tmp_path, capsys, spec, 2, "main", "branch")


def test_unknown_robot_lists_available(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("robot: ur5", "robot: ur55"))
    plan_fails(tmp_path, capsys, spec, 2, "ur55", "ur5e", "ur10e")


def test_unknown_tool_lists_available(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("tool: torch22", "tool: torch99"))
    plan_fails(tmp_path, capsys, spec, 2, "torch99", "torch22", "flange")


def _robot_file_with(tmp_path: Path, old: str, new: str) -> Path:
    """A copy of the bundled ur5 robot.yaml in tmp_path/myrobot/ with one edit."""
    text = (robots_dir() / "ur5" / "robot.yaml").read_text()
    assert old in text
    (tmp_path / "myrobot").mkdir()
    return write(tmp_path / "myrobot", text.replace(old, new, 1), "robot.yaml")


def test_robot_file_with_unknown_key(tmp_path, capsys):
    robot = _robot_file_with(tmp_path, "controller_rate:", "controler_rate:")
    spec = write(tmp_path, MINIMAL.replace("robot: ur5", "robot: myrobot/robot.yaml"))
    plan_fails(
        tmp_path,
        capsys,
        spec,
        2,
        re.escape(f"{robot}: controler_rate: unknown key 'controler_rate'; did you mean 'controller_rate'?"),
        r"\(valid: units, name, description, kinematics, dh, links, joints, controller_rate, .*\) "
        r"\[line 27\]$",
    )


def test_robot_folder_with_unknown_key_under_joints(tmp_path, capsys):
    robot = _robot_file_with(tmp_path, "  effort:", "  max_speed: [1, 1, 1, 1, 1, 1]\n  effort:")
    spec = write(tmp_path, MINIMAL.replace("robot: ur5", "robot: myrobot"))  # the folder
    plan_fails(
        tmp_path,
        capsys,
        spec,
        2,
        re.escape(f"{robot}: joints.max_speed: unknown key 'max_speed'"),
        r"valid: names, lower, upper, velocity, acceleration, jerk, effort",
        r"\[line 25\]$",
    )


def line_of(text: str, needle: str) -> int:
    """1-based number of the only line of ``text`` holding ``needle`` (what ``[line N]`` must name)."""
    (n,) = [k for k, ln in enumerate(text.splitlines(), 1) if needle in ln]
    return n


def test_tool_file_with_unknown_key(tmp_path, capsys):
    text = (tools_dir() / "torch22.yaml").read_text().replace("  rpy: [", "  rpz: [")
    tool = write(tmp_path, text, "mytorch.yaml")
    spec = write(tmp_path, MINIMAL.replace("tool: torch22", "tool: mytorch.yaml"))
    line = line_of(text, "  rpz: [")
    plan_fails(
        tmp_path,
        capsys,
        spec,
        2,
        re.escape(f"{tool}: tcp.rpz: unknown key 'rpz'; did you mean 'rpy'? (valid: xyz, rpy)"),
        rf"\[line {line}\]$",
    )


def test_tool_file_with_unknown_key_in_a_shape(tmp_path, capsys):
    text = (tools_dir() / "torch22.yaml").read_text()
    text = text.replace("{name: neck, type: capsule,", "{name: neck, kind: capsule,")
    tool = write(tmp_path, text, "t.yaml")
    spec = write(tmp_path, MINIMAL.replace("tool: torch22", "tool: t.yaml"))
    line = line_of(text, "{name: neck, kind: capsule,")
    plan_fails(
        tmp_path,
        capsys,
        spec,
        2,
        re.escape(f"{tool}: collision[1].kind: unknown key 'kind' (valid: name, type, radius, p0, p1)"),
        rf"\[line {line}\]$",
    )


def test_ten_metre_part_in_mm_by_mistake(tmp_path, capsys):
    # a part modelled in mm but the file says m: 500 "m" long pipes
    spec = write(
        tmp_path, MINIMAL.replace("units: {length: mm, angle: deg}", "units: {length: m, angle: deg}")
    )
    plan_fails(tmp_path, capsys, spec, 2, "spec.yaml", r"\bmm\b|units")


def test_enormous_sampling_is_refused_with_the_memory_it_would_need(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("spacing: 2", "spacing: 0.0001"))
    plan_fails(tmp_path, capsys, spec, 2, "process.spacing", "GB")


def test_enormous_samples_on_a_waypoint_path(tmp_path, capsys):
    text = (workpieces_dir() / "paper_path.yaml").read_text()
    text = re.sub(r"samples: \d+", "samples: 500000", text)
    assert "samples: 500000" in text
    plan_fails(tmp_path, capsys, write(tmp_path, text), 2, "samples", "GB")


def test_spec_symlink_loop(tmp_path, capsys):
    loop = tmp_path / "loop.yaml"
    os.symlink(loop, loop)
    plan_fails(tmp_path, capsys, loop, 2, "loop.yaml")


def test_spec_missing(tmp_path, capsys):
    plan_fails(tmp_path, capsys, tmp_path / "nope.yaml", 2, "nope.yaml")


# ----------------------------------------------------------------------------------------------- meshes

MESH_SPEC = MINIMAL.replace(
    "    - {name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 135], axis: [0, 0, 1]}}",
    "    - {name: branch, mesh: {file: part.stl}}",
)


def test_missing_mesh_file(tmp_path, capsys):
    plan_fails(tmp_path, capsys, write(tmp_path, MESH_SPEC), 2, "part.stl")


def test_truncated_stl(tmp_path, capsys):
    header = b"\0" * 80 + struct.pack("<I", 1000)  # claims 1000 triangles, has none
    (tmp_path / "part.stl").write_bytes(header + b"\0" * 60)
    plan_fails(tmp_path, capsys, write(tmp_path, MESH_SPEC), 2, "part.stl")


def test_binary_garbage_mesh(tmp_path, capsys):
    (tmp_path / "part.stl").write_bytes(os.urandom(3000))
    plan_fails(tmp_path, capsys, write(tmp_path, MESH_SPEC), 2, "part.stl")


def test_empty_mesh_file(tmp_path, capsys):
    (tmp_path / "part.stl").write_bytes(b"")
    plan_fails(tmp_path, capsys, write(tmp_path, MESH_SPEC), 2, "part.stl")


def test_non_manifold_mesh(tmp_path, capsys):
    import trimesh

    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])  # two triangles missing: not watertight
    open_box.export(tmp_path / "part.stl")
    plan_fails(tmp_path, capsys, write(tmp_path, MESH_SPEC), 2, "part.stl")


# ----------------------------------------------------------------------------------------------- outputs


def test_output_directory_under_a_regular_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert_one_line_error(run_main(["plan", "-o", blocker / "sub" / "x.mcap", "--quiet"], capsys), 4, "file")
    assert blocker.read_text() == "x"


def test_output_path_is_a_directory(tmp_path, capsys):
    d = tmp_path / "isdir.mcap"
    d.mkdir()
    assert_one_line_error(run_main(["plan", "-o", d, "--quiet"], capsys), 4, "isdir.mcap", "directory")
    assert list(d.iterdir()) == []


def test_candidates_path_is_a_directory_fails_before_planning(tmp_path, capsys):
    d = tmp_path / "c.npz"
    d.mkdir()
    args = ["plan", "-o", tmp_path / "o" / "x.mcap", "--candidates", d, "--quiet"]
    assert_one_line_error(run_main(args, capsys), 4, "c.npz")
    assert list((tmp_path / "o").iterdir()) == []


def test_disk_full_while_writing_leaves_nothing(tmp_path, capsys, monkeypatch):
    """A failing writer (ENOSPC on the MCAP stream) stands in for a full disk."""
    import errno

    import pipeline.io.mcap_write as ex

    real = ex._write

    def full(f, *a, **k):
        f.write(b"x" * 1000)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(ex, "_write", full)
    out = tmp_path / "o" / "x.mcap"
    assert_one_line_error(run_main(["plan", "-o", out, "--quiet"], capsys), 4, "No space left", "x.mcap")
    assert list(out.parent.iterdir()) == []
    assert real is not full


# ----------------------------------------------------------------------------------------------- planning


def test_fully_unreachable_seam_writes_the_report_and_exits_7(tmp_path, capsys):
    spec = write(tmp_path, MINIMAL.replace("xyz: [460, 0, 0]", "xyz: [3000, 0, 0]"))
    out = tmp_path / "o" / "far.mcap"
    rc, _, err = run_main(["plan", spec, "-o", out, "--quiet"], capsys)
    assert rc == 7 and "Traceback" not in err and "unreachable" in err
    import json

    summary = json.loads(out.with_name("far.plan.json").read_text())
    assert summary["welded_length"] == 0 and summary["unreachable"]
    assert summary["unreachable"][0]["reasons"].get("no_ik", 0) > 0
    assert out.is_file()


def test_tool_inside_the_part_at_every_waypoint(tmp_path, capsys):
    # a fixture block that swallows the whole joint region: the torch would be inside it everywhere
    spec = write(
        tmp_path, MINIMAL + "obstacles:\n  - {box: {size: [400, 400, 400], center: [460, 0, 120]}}\n"
    )
    out = tmp_path / "o" / "x.mcap"
    rc, _, err = run_main(["plan", spec, "-o", out, "--quiet"], capsys)
    assert rc == 7 and "Traceback" not in err
    import json

    summary = json.loads(out.with_name("x.plan.json").read_text())
    reasons = summary["unreachable"][0]["reasons"]
    assert any(k.startswith("collision:") for k in reasons)


# ----------------------------------------------------------------------------------------------- usage


def test_unknown_command_and_option_are_usage_errors(capsys):
    rc, _, err = run_main(["plann"], capsys)
    assert rc == 2 and "Traceback" not in err
    rc, _, err = run_main(["plan", "--bogus"], capsys)
    assert rc == 2 and "Traceback" not in err and "--bogus" in err


def test_verify_corrupt_file_subprocess(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + os.urandom(500))
    assert_one_line_error(seamplan("verify", bad), 4, "bad.mcap")
