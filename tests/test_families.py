"""Kinematic families (``kinematics: {type: ur | opw | numeric}``) behind one robot interface.

Oracles: yourdfpy (a URDF parser and FK we did not write) on the generated URDFs; the OPW FK of
:mod:`pipeline.robot.opw` (itself checked against py-opw-kinematics and published values in
tests/test_opw.py, and against the ROS-Industrial URDFs in tests/test_opw_rosi.py); FK of the
IK solutions; the joint values the poses came from; the UR closed form for the numeric family.
"""

from __future__ import annotations

import io
import json
import re

import numpy as np
import pytest
import yourdfpy
from conftest import TEE, assert_one_line_error, run_main, write

from pipeline.app.job import run_plan
from pipeline.resources import list_robots, robots_dir, workpieces_dir
from pipeline.robot.chain import chain_fk
from pipeline.robot.kinematics import base_to_tool0, parse_urdf_joints, z_chain
from pipeline.robot.model import load_robot
from pipeline.robot.opw import OpwParameters, opw_fk

TWO_PI = 2.0 * np.pi
OPW_ROBOTS = [n for n in list_robots() if load_robot(n).family == "opw"]
KR6 = robots_dir() / "kuka_kr6_r700" / "robot.yaml"


def _wrap(a):
    return (np.asarray(a) + np.pi) % TWO_PI - np.pi


def _yourdf_fk(urdf: str, joint_names, Q: np.ndarray, link: str = "tool0") -> np.ndarray:
    robot = yourdfpy.URDF.load(io.StringIO(urdf), build_scene_graph=True, load_meshes=False)
    out = []
    for q in Q:
        robot.update_cfg(dict(zip(joint_names, q, strict=True)))
        out.append(robot.get_transform(link, "base_link"))
    return np.array(out)


def _random_q(robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower, -np.pi)
    hi = np.minimum(robot.upper, np.pi)
    return rng.uniform(lo, hi, (n, 6))


def _opw_robot_file(tmp_path, params: OpwParameters):
    """The bundled KR6 file with other OPW parameters (links, limits and capsules kept)."""
    text = KR6.read_text()
    kin = (
        f"kinematics: {{type: opw, a1: {params.a1}, a2: {params.a2}, b: {params.b}, c1: {params.c1}, "
        f"c2: {params.c2}, c3: {params.c3}, c4: {params.c4}, offsets: {list(params.offsets)}, "
        f"sign_corrections: {[int(s) for s in params.sign_corrections]}}}"
    )
    text = re.sub(r"^kinematics:.*?\}\n(?=\S)", kin + "\n", text, count=1, flags=re.S | re.M)
    (tmp_path / "arm").mkdir(exist_ok=True)
    return write(tmp_path / "arm", text, "robot.yaml")


# a made-up arm with a lateral offset b != 0, mixed signs and offsets on every kind of joint
GENERIC = OpwParameters(
    a1=0.15, a2=-0.2, b=0.05, c1=0.45, c2=0.6, c3=0.64, c4=0.1,
    offsets=(0.3, 0.1, -np.pi / 2, 0.2, -0.4, np.pi), sign_corrections=(1, -1, -1, -1, 1, -1),
)  # fmt: skip


def test_bundled_arms_include_industrial_opw_arms():
    assert {"kuka_kr6_r700", "abb_irb2400"} <= set(OPW_ROBOTS)
    assert load_robot("ur5").family == "ur" and load_robot("ur5_numeric").family == "numeric"


@pytest.mark.parametrize("name", OPW_ROBOTS)
def test_generated_urdf_fk_equals_opw_fk(name):
    """yourdfpy FK of the checked-in URDF = OPW FK = the robot's chain FK and pinocchio FK (1e-9 m)."""
    r = load_robot(name)
    Q = _random_q(r, 60, 1)
    T_opw = opw_fk(r.opw, Q)
    T_urdf = _yourdf_fk(r.urdf, r.joint_names, Q)
    assert np.abs(T_urdf - T_opw).max() < 1e-9
    assert np.abs(r.fk_tool0_batch(Q) - T_opw).max() < 1e-12
    assert np.abs(r.fk_tool0_batch(Q, method="pinocchio") - T_opw).max() < 1e-12
    # ROS-I conventions: base_link, tool0 z out of the flange = flange x
    T_fl = _yourdf_fk(r.urdf, r.joint_names, Q[:5], "flange")
    assert np.allclose(T_fl[:, :3, 0], T_urdf[:5, :3, 2], atol=1e-12)
    assert np.allclose(T_fl[:, :3, 3], T_urdf[:5, :3, 3], atol=1e-12)


def test_generated_urdf_of_a_generic_opw_arm(tmp_path):
    """Offsets and sign corrections on every joint and b != 0: the generated chain is still the OPW FK."""
    r = load_robot(_opw_robot_file(tmp_path, GENERIC))
    Q = _random_q(r, 60, 2)
    assert np.abs(_yourdf_fk(r.urdf, r.joint_names, Q) - opw_fk(GENERIC, Q)).max() < 1e-9
    # the zero pose: every link frame parallel to base_link (ROS-I style)
    robot = yourdfpy.URDF.load(io.StringIO(r.urdf), build_scene_graph=True, load_meshes=False)
    robot.update_cfg(dict.fromkeys(r.joint_names, 0.0))
    for link in r.link_names:
        assert np.allclose(robot.get_transform(link, "base_link")[:3, :3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize("name", OPW_ROBOTS)
def test_opw_ik_round_trip_on_5000_poses(name):
    """FK(IK(T)) = T for every solution, and the generating q is among them (mod 2 pi)."""
    r = load_robot(name)
    Q = _random_q(r, 5000, 3)
    T = r.fk_tool0_batch(Q, ref="base")
    q, valid = r.ik_branches(T)
    assert q.shape == (5000, 8, 6) and np.isfinite(q).all()
    Tq = r.fk_tool0_batch(q[valid], ref="base")
    Tt = np.broadcast_to(T[:, None], (5000, 8, 4, 4))[valid]
    assert np.abs(Tq - Tt).max() < 1e-8
    d = np.abs(_wrap(q - Q[:, None])).max(axis=-1)
    found = (np.where(valid, d, np.inf).min(axis=1) < 1e-6).mean()
    assert found > 0.999  # all but poses at the reach boundary / wrist singularity


def test_z_chain_of_any_urdf_matches_yourdfpy():
    """A URDF with odd axes, rpy origins and fixed joints between the revolute ones."""
    joints = [
        ("j1", "revolute", "base_link", "l1", "0.1 0 0.3", "0.1 0.2 0.3", "0 0 1"),
        ("f1", "fixed", "l1", "l1b", "0 0.05 0", "0 0 0.5", None),
        ("j2", "revolute", "l1b", "l2", "0 0 0.1", "1.5707963 0 0", "0.6 0.8 0"),
        ("j3", "continuous", "l2", "l3", "0.4 0 0", "0 0 0", "0 -1 0"),
        ("j4", "revolute", "l3", "l4", "0.3 0.02 0", "0 0.4 0", "1 1 1"),
        ("j5", "revolute", "l4", "l5", "0 0 0.1", "0 0 0", "-1 0 0"),
        ("j6", "revolute", "l5", "l6", "0 0.08 0", "3.14159 0 0", "0 0 -1"),
        ("f2", "fixed", "l6", "tool0", "0 0 0.05", "0 1.5707963 0", None),
    ]
    links = {"base_link"} | {j[3] for j in joints}
    xml = ['<robot name="odd">', *(f'<link name="{n}"/>' for n in sorted(links))]
    for name, typ, parent, child, xyz, rpy, axis in joints:
        ax = f'<axis xyz="{axis}"/>' if axis else ""
        lim = '<limit lower="-3" upper="3" effort="1" velocity="1"/>' if typ == "revolute" else ""
        xml.append(
            f'<joint name="{name}" type="{typ}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{ax}{lim}</joint>'
        )
    urdf = "\n".join([*xml, "</robot>"])
    path = base_to_tool0(parse_urdf_joints(urdf), "odd")
    org, tail = z_chain(path)

    Q = np.random.default_rng(4).uniform(-3, 3, (40, 6))
    names = [j[0] for j in joints if j[1] != "fixed"]
    assert np.abs(chain_fk(org, Q) @ tail - _yourdf_fk(urdf, names, Q)).max() < 1e-12


def test_numeric_family_finds_the_closed_forms_configurations_on_a_seam():
    """ur5_numeric (multi-start + tracking on ur5.urdf) vs the UR closed form along a weld-like path."""
    ur, num = load_robot("ur5"), load_robot("ur5_numeric")
    s = np.linspace(0.0, 1.0, 150)[:, None]
    Q = np.array([0.3, -1.9, 1.6, -1.2, -1.5, 0.2]) + np.hstack(
        [0.8 * np.sin(2 * s), 0.3 * np.sin(3 * s), 0.4 * np.cos(2 * s), 0.6 * s, 0.9 * np.sin(s), 2.0 * s]
    )
    T = ur.fk_tool0_batch(Q)  # world = base_link for both
    qc, vc = ur.ik_branches(ur.fk_tool0_batch(Q, ref="base"))
    qn, vn = num.ik_branches(T)
    assert np.abs(num.fk_tool0_batch(qn[vn]) - np.broadcast_to(T[:, None], (150, 8, 4, 4))[vn]).max() < 1e-9
    hit = total = 0
    for i in range(150):
        for a in qc[i][vc[i]]:
            total += 1
            hit += bool((np.abs(_wrap(qn[i][vn[i]] - a)).max(axis=1) < 1e-6).any())
    assert hit / total >= 0.95
    assert vn.sum() <= vc.sum()  # nothing the closed form does not have (within limits)


def test_numeric_family_plans_the_tee_with_the_closed_forms_reconfigurations(tmp_path, tee_job):
    spec = write(tmp_path, TEE.read_text().replace("robot: ur5", "robot: ur5_numeric"), "tee.yaml")
    ur, num = tee_job.summary, run_plan(spec, tmp_path / "tee.mcap").summary
    assert (ur["kinematics"], num["kinematics"]) == ("ur", "numeric")
    for key in ("reconfigurations", "gaps", "num_optimal", "num_optimal_physical"):
        assert num[key] == ur[key], key
    assert abs(num["welded_length"] - ur["welded_length"]) < 1e-6


def test_kr6_plans_and_verifies(tmp_path, capsys):
    spec = workpieces_dir() / "kr6_fillet.yaml"
    code, _, err = run_main(["plan", spec, "-o", tmp_path / "p.mcap", "--quiet"], capsys)
    assert code == 0, err
    plan = json.loads((tmp_path / "p.plan.json").read_text())
    assert plan["robot"] == "kuka_kr6_r700" and plan["kinematics"] == "opw"
    code, out, err = run_main(["verify", tmp_path / "p.mcap"], capsys)
    assert code == 0, out + err


# ---- bad input: one line naming the file, the key and the valid choices ---------------------------


@pytest.mark.parametrize(
    "old, new, needles",
    [
        ("type: opw", "type: opx", ["kinematics", "'ur', 'opw', 'numeric'"]),
        (
            "sign_corrections: [-1,",
            "sign_corrections: [-2,",
            ["kinematics.opw.sign_corrections[0]", "1 or -1"],
        ),
        ("c4: 0.08,", "c4: 0.08, c5: 0.1,", ["kinematics.opw.c5: unknown key 'c5'"]),
        ("links: [", "linkz: [", ["linkz: unknown key 'linkz'; did you mean 'links'?"]),
        ("  link_6:", "  link_7:", ["collision.link_7: unknown key 'link_7'", "valid: base_link, link_1"]),
        (
            "units:",
            "dh: {d1: 0.1, a2: -0.4, a3: -0.4, d4: 0.1, d5: 0.1, d6: 0.1}\nunits:",
            ["dh: only for kinematics type 'ur'"],
        ),
        (
            "name: kuka_kr6_r700",
            "name: kuka_kr6_r700\ncalibration: {file: c.yaml}",
            ["calibration: only for kinematics type 'ur'"],
        ),
    ],
)
def test_bad_opw_robot_file_is_one_line(tmp_path, capsys, old, new, needles):
    text = KR6.read_text()
    assert old in text, old
    (tmp_path / "arm").mkdir()
    robot = write(tmp_path / "arm", text.replace(old, new, 1), "robot.yaml")
    spec = write(tmp_path, TEE.read_text().replace("robot: ur5", f"robot: {robot}"), "spec.yaml")
    res = run_main(["plan", spec, "-o", tmp_path / "out" / "x.mcap", "--quiet"], capsys)
    line = assert_one_line_error(res, 2, str(robot), *needles)
    assert "[line " in line
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.parametrize(
    "old, new, needles",
    [
        ("urdf: ../ur5/ur5.urdf", "urdf: nope.urdf", ["kinematics.urdf: URDF file not found", "nope.urdf"]),
        ("urdf: ../ur5/ur5.urdf", "urdf: ../ur5/robot.yaml", ["kinematics.urdf", "not a URDF"]),
        (
            "urdf: ../ur5/ur5.urdf, seeds: 32",
            "seeds: 32",
            ["kinematics: give exactly one of 'urdf'", "urdf, joints"],
        ),
        ("seeds: 32", "seeds: 0", ["kinematics.numeric.seeds", "greater than or equal to 1"]),
        (
            "  names: [shoulder_pan_joint,",
            "  names: [pan_joint,",
            ["joints.names: must be the URDF's 6 joint names"],
        ),
    ],
)
def test_bad_numeric_robot_file_is_one_line(tmp_path, capsys, old, new, needles):
    text = (robots_dir() / "ur5_numeric" / "robot.yaml").read_text()
    assert old in text, old
    arm = tmp_path / "robots" / "arm"
    arm.mkdir(parents=True)
    (tmp_path / "robots" / "ur5").mkdir()
    for f in ("ur5.urdf", "robot.yaml"):
        (tmp_path / "robots" / "ur5" / f).write_text((robots_dir() / "ur5" / f).read_text())
    robot = write(arm, text.replace(old, new, 1), "robot.yaml")
    spec = write(tmp_path, TEE.read_text().replace("robot: ur5", f"robot: {robot}"), "spec.yaml")
    res = run_main(["plan", spec, "-o", tmp_path / "out" / "x.mcap", "--quiet"], capsys)
    assert_one_line_error(res, 2, str(robot), *needles)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_urscript_export_refuses_an_industrial_arm(tmp_path, capsys):
    spec = workpieces_dir() / "kr6_fillet.yaml"
    code, _, err = run_main(["plan", spec, "-o", tmp_path / "p.mcap", "--quiet"], capsys)
    assert code == 0, err
    res = run_main(["export", tmp_path / "p.mcap", "--urscript", tmp_path / "p.script"], capsys)
    assert_one_line_error(res, 2, "opw kinematics", "--urscript is for Universal Robots arms")
    assert not (tmp_path / "p.script").exists()


def test_seamplan_robots_lists_every_family(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # rich shortens cells to the terminal width
    code, out, err = run_main(["robots"], capsys)
    assert code == 0, err
    for name in (
        "kuka_kr6_r700",
        "kuka_kr10_r1420",
        "abb_irb2400",
        "fanuc_m10ia",
        "yaskawa_mh12",
        "ur5_numeric",
    ):
        assert name in out, name
    for family in ("ur", "opw", "numeric"):
        assert f" {family} " in out
