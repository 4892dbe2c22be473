"""Robot models: URDF FK vs an independent DH FK, Jacobians vs finite differences, bad input."""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import placo
import pytest
import yaml

from pipeline.errors import RobotModelError
from pipeline.resources import list_robots, list_tools, robots_dir, tools_dir
from pipeline.robot.description import load_tool, read_robot_spec
from pipeline.robot.model import load_robot
from pipeline.robot.urdf import generate_urdf, main

ROBOTS = ["ur5", "ur5e", "ur10e"]


def dh_fk(dh: dict, q: np.ndarray) -> np.ndarray:
    """Standard DH FK base->tool0, written from the textbook formula (A = Rz Tz Tx Rx)."""
    d = [dh["d1"], 0.0, 0.0, dh["d4"], dh["d5"], dh["d6"]]
    a = [0.0, dh["a2"], dh["a3"], 0.0, 0.0, 0.0]
    alpha = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]
    T = np.eye(4)
    for th, di, ai, al in zip(q, d, a, alpha, strict=True):
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        A = np.array(
            [
                [ct, -st * ca, st * sa, ai * ct],
                [st, ct * ca, -ct * sa, ai * st],
                [0.0, sa, ca, di],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        T = T @ A
    return T


def raw_yaml(name: str) -> dict:
    return yaml.safe_load((robots_dir() / name / "robot.yaml").read_text())


def test_bundled_robots_and_tools_listed():
    assert set(ROBOTS) <= set(list_robots())
    assert {"flange", "torch22"} <= set(list_tools())


@pytest.mark.parametrize("name", ROBOTS)
def test_urdf_fk_equals_dh_fk(name):
    robot = load_robot(name)
    dh = raw_yaml(name)["dh"]
    rng = np.random.default_rng(1)
    Q = rng.uniform(-2 * np.pi, 2 * np.pi, (1000, 6))
    ref = np.stack([dh_fk(dh, q) for q in Q])
    single = np.stack([robot.fk_tool0(q, ref="base") for q in Q])
    assert np.abs(single - ref).max() < 1e-9
    assert np.abs(robot.fk_tool0_batch(Q, ref="base", method="pinocchio") - ref).max() < 1e-9
    assert np.abs(robot.fk_tool0_batch(Q, ref="base", method="dh") - ref).max() < 1e-9
    # base_link -> base is exactly Rz(pi), for every q (fixed joint)
    Rz_pi = np.array(
        [[-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )
    for q in Q[:5]:
        assert np.abs(robot.fk(q, "base") - Rz_pi).max() < 1e-15
    assert np.abs(robot.T_base_link_base - Rz_pi).max() < 1e-15
    # world (base_link) poses = Rz(pi) @ base poses
    assert np.abs(robot.fk_tool0_batch(Q[:50]) - Rz_pi @ ref[:50]).max() < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_placo_reads_same_kinematics(name):
    """placo (second URDF consumer) agrees with the DH FK on the checked-in URDF."""
    robot = load_robot(name)
    pw = placo.RobotWrapper(str(robot.urdf_path), placo.Flags.ignore_collisions)
    dh = raw_yaml(name)["dh"]
    rng = np.random.default_rng(2)
    for q in rng.uniform(-np.pi, np.pi, (20, 6)):
        for jn, v in zip(robot.joint_names, q, strict=True):
            pw.set_joint(jn, v)
        pw.update_kinematics()
        T = pw.get_T_world_frame("tool0")
        assert np.abs(T - robot.T_base_link_base @ dh_fk(dh, q)).max() < 1e-9


def test_zero_pose_matches_real_robot():
    """At q = 0 a UR stretches horizontally along +x of base_link (-x of base), tool0 along +y.

    Known UR5 zero pose in ``base``: tool0 at (a2 + a3, -(d4 + d6), d1 - d5) = (-0.817, -0.191, -0.005).
    """
    robot = load_robot("ur5")
    T = robot.fk_tool0(np.zeros(6))
    dh = raw_yaml("ur5")["dh"]
    assert np.allclose(
        T[:3, 3], [-(dh["a2"] + dh["a3"]), dh["d4"] + dh["d6"], dh["d1"] - dh["d5"]], atol=1e-12
    )
    elbow = robot.link_poses(np.zeros(6))["forearm_link"][:3, 3]
    assert np.allclose(elbow, [-dh["a2"], 0.0, dh["d1"]], atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_checked_in_urdf_is_generated_from_yaml(name, capsys):
    robot = load_robot(name)
    yml = robots_dir() / name / "robot.yaml"
    text = (robots_dir() / name / f"{name}.urdf").read_text()
    assert generate_urdf(yml) == text == robot.urdf
    assert main([str(yml)]) == 0
    assert capsys.readouterr().out == text


@pytest.mark.parametrize("name", ROBOTS)
def test_urdf_collision_elements_are_the_capsules(name):
    """pinocchio's URDF parser sees cylinder + 2 spheres exactly covering each YAML capsule."""
    robot = load_robot(name)
    gm = pin.buildGeomFromUrdfString(robot.model, robot.urdf, pin.GeometryType.COLLISION)
    gd = gm.createData()
    q = np.array([0.3, -1.1, 1.4, -0.6, 0.9, 2.0])
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), gm, gd, q)
    poses = robot.link_poses(q)
    cyls, sphs = [], []  # (radius, end a, end b) / (radius, centre) in the world
    for i, g in enumerate(gm.geometryObjects):
        M = gd.oMg[i]
        if isinstance(g.geometry, coal.Cylinder):
            h = g.geometry.halfLength * M.rotation[:, 2]
            cyls.append((g.geometry.radius, M.translation + h, M.translation - h))
        else:
            assert isinstance(g.geometry, coal.Sphere)
            sphs.append((g.geometry.radius, M.translation.copy()))
    n_cyl = n_sph = 0
    for s in robot.shapes:
        T = poses[s.link]
        p0, p1 = T[:3, :3] @ s.p0 + T[:3, 3], T[:3, :3] @ s.p1 + T[:3, 3]
        n_cyl += 1
        assert any(
            abs(r - s.radius) < 1e-12
            and min(np.abs(a - p0).max() + np.abs(b - p1).max(), np.abs(a - p1).max() + np.abs(b - p0).max())
            < 1e-9
            for r, a, b in cyls
        ), s.full_name
        if s.kind == "capsule":
            for p in (p0, p1):
                n_sph += 1
                assert any(abs(r - s.radius) < 1e-12 and np.abs(c - p).max() < 1e-9 for r, c in sphs)
    assert (len(cyls), len(sphs)) == (n_cyl, n_sph)


def _fd_jacobian(f, q, h=1e-6):
    """Central differences of a pose function -> (6, 6) [v; omega] in world axes."""
    J = np.zeros((6, 6))
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        Tp, Tm = f(q + dq), f(q - dq)
        J[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ f(q)[:3, :3].T  # skew(omega)
        J[3:, j] = [dR[2, 1], dR[0, 2], dR[1, 0]]
    return J


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobian_vs_finite_differences(name):
    robot = load_robot(name)
    torch = load_tool("torch22")
    rng = np.random.default_rng(3)
    Q = rng.uniform(-np.pi, np.pi, (20, 6))
    for q in Q:
        J = robot.jacobian(q)
        assert np.abs(J - _fd_jacobian(robot.fk_tool0, q)).max() < 1e-6
        Jt = robot.jacobian(q, torch)
        assert np.abs(Jt - _fd_jacobian(lambda x: robot.fk_tcp(x, torch), q)).max() < 1e-6
    Tt = robot.fk_tcp_batch(Q, torch)
    assert np.abs(Tt - np.stack([robot.fk_tcp(q, torch) for q in Q])).max() < 1e-12
    Jb = robot.jacobian_batch(Q)
    assert np.abs(Jb - np.stack([robot.jacobian(q) for q in Q])).max() < 1e-12
    Jbt = robot.jacobian_batch(Q, torch)
    assert np.abs(Jbt - np.stack([robot.jacobian(q, torch) for q in Q])).max() < 1e-12


def test_manipulability():
    robot = load_robot("ur5e")
    torch = load_tool("torch22")
    rng = np.random.default_rng(4)
    Q = rng.uniform(-np.pi, np.pi, (50, 6))
    ref = np.array([np.sqrt(max(np.linalg.det(J @ J.T), 0.0)) for J in (robot.jacobian(q) for q in Q)])
    got = np.array([robot.manipulability(q) for q in Q])
    assert np.allclose(got, ref, rtol=1e-7, atol=1e-12)
    assert np.allclose(robot.manipulability_batch(Q), ref, rtol=1e-7, atol=1e-12)
    # tool-independent (square J): TCP Jacobian has the same sqrt(det(J J^T))
    Jt = robot.jacobian(Q[0], torch)
    assert np.sqrt(np.linalg.det(Jt @ Jt.T)) == pytest.approx(ref[0], rel=1e-7)
    assert np.median(ref) > 1e-3  # random configurations are mostly far from singular
    # wrist singularity: q5 = 0 aligns joint axes 4 and 6
    qs = Q.copy()
    qs[:, 4] = 0.0
    assert np.abs(robot.manipulability_batch(qs)).max() < 1e-12
    assert robot.manipulability(qs[0]) < 1e-12


def test_limits_and_readonly_arrays():
    robot = load_robot("ur5")
    assert robot.lower[2] == pytest.approx(-np.pi) and robot.upper[0] == pytest.approx(2 * np.pi)
    Q = np.array([robot.home, robot.home + [0, 0, 3.2, 0, 0, 0], robot.home - [6.3, 0, 0, 0, 0, 0]])
    assert robot.within_limits(Q).tolist() == [True, False, False]
    assert robot.within_limits(robot.home) is np.True_
    for arr in (robot.lower, robot.upper, robot.vel, robot.acc, robot.jerk, robot.home):
        assert arr.shape == (6,)
        with pytest.raises(ValueError):
            arr[0] = 1.0
    assert robot.controller_rate == 125.0 and load_robot("ur5e").controller_rate == 500.0
    assert np.allclose(load_robot("ur10e").vel, [2 * np.pi / 3] * 2 + [np.pi] * 4)


def test_home_is_upright_and_above_floor():
    torch = load_tool("torch22")
    for name in ROBOTS:
        robot = load_robot(name)
        T = robot.fk_tcp(robot.home, torch)
        assert T[2, 3] > 0.05  # TCP clear of the floor
        assert robot.fk_tool0(robot.home)[2, 2] < -0.99  # tool0 z points down
        assert robot.manipulability(robot.home) > 1e-3


def test_load_by_path_and_pickle(tmp_path):
    p = robots_dir() / "ur5e" / "robot.yaml"
    a, b = load_robot(p), load_robot(p.parent)
    assert a.name == b.name == "ur5e"
    c = pickle.loads(pickle.dumps(a))
    q = np.array([0.1, -1.0, 1.2, 0.3, 0.4, 0.5])
    assert np.array_equal(c.fk_tool0(q), a.fk_tool0(q))
    # a robot.yaml without a checked-in URDF next to it: the URDF is generated in memory
    (tmp_path / "robot.yaml").write_text(p.read_text())
    r = load_robot(tmp_path / "robot.yaml")
    assert r.urdf_path is None and r.urdf == a.urdf


def test_tools():
    torch = load_tool("torch22")
    T = torch.T_tool0_tcp
    assert 0.28 < np.linalg.norm(T[:3, 3]) < 0.32
    axis = np.array([np.sin(np.radians(22)), 0.0, np.cos(np.radians(22))])
    assert np.allclose(T[:3, 2], axis, atol=1e-9)  # z_tcp along the bent nozzle, out of the nozzle
    assert {s.name for s in torch.shapes} == {"body", "neck"}
    # the neck capsule ends 25-30 mm short of the TCP along the nozzle axis
    neck = next(s for s in torch.shapes if s.name == "neck")
    short = (T[:3, 3] - neck.p1) @ T[:3, 2] - neck.radius
    assert 0.025 <= short <= 0.030
    flange = load_tool("flange")
    assert np.array_equal(flange.T_tool0_tcp, np.eye(4)) and flange.shapes == ()


# ---- bad input --------------------------------------------------------------------------------


def test_unknown_names():
    with pytest.raises(RobotModelError) as e:
        load_robot("ur99")
    assert "ur99" in str(e.value) and all(n in str(e.value) for n in ROBOTS)
    with pytest.raises(RobotModelError) as e:
        load_tool("laser")
    assert "laser" in str(e.value) and "torch22" in str(e.value) and "flange" in str(e.value)
    with pytest.raises(RobotModelError, match="not found"):
        load_robot("/nonexistent/robot.yaml")


def _write_variant(tmp_path: Path, mutate) -> Path:
    data = raw_yaml("ur5")
    mutate(data)
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["dh"].pop("a3"), "a3"),
        (lambda d: d["joints"]["lower"].__setitem__(1, 7.0), "joints.lower[1]"),
        (lambda d: d["joints"]["velocity"].pop(), "joints.velocity"),
        (lambda d: d["joints"]["upper"].__setitem__(0, "lots"), "joints.upper[0]"),
        (lambda d: d["dh"].__setitem__("d1", "tall"), "dh.d1"),
        (lambda d: d.pop("controller_rate"), "controller_rate"),
        (lambda d: d.__setitem__("units", {"length": "mm"}), "units.length"),
        (
            lambda d: d["collision"]["forearm_link"][0].__setitem__("type", "cone"),
            "collision.forearm_link[0].type",
        ),
        (lambda d: d["collision"]["forearm_link"][1].pop("radius"), "collision.forearm_link[1].radius"),
        (
            lambda d: d["disabled_collision_pairs"].append(["base_link", "hand"]),
            "disabled_collision_pairs[9]",
        ),
        (lambda d: d.__setitem__("home", [0.0] * 5), "home"),
    ],
)
def test_malformed_robot_yaml(tmp_path, mutate, field):
    p = _write_variant(tmp_path, mutate)
    with pytest.raises(RobotModelError) as e:
        load_robot(p)
    msg = str(e.value)
    assert str(p) in msg and field in msg and "\n" not in msg
    with pytest.raises(RobotModelError):
        read_robot_spec(p)


def test_stale_urdf_refused(tmp_path):
    src = robots_dir() / "ur5"
    (tmp_path / "robot.yaml").write_text((src / "robot.yaml").read_text().replace("d6: 0.0823", "d6: 0.09"))
    (tmp_path / "ur5.urdf").write_text((src / "ur5.urdf").read_text())
    with pytest.raises(RobotModelError, match="stale URDF"):
        load_robot(tmp_path / "robot.yaml")


def test_malformed_tool(tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text("units: {length: m, angle: rad, time: s}\nname: t\ntcp: {xyz: [0, 0], rpy: [0, 0, 0]}\n")
    with pytest.raises(RobotModelError) as e:
        load_tool(p)
    assert str(p) in str(e.value) and "tcp.xyz" in str(e.value)
    p.write_text(": not yaml : [")
    with pytest.raises(RobotModelError, match=r"t\.yaml: <yaml>: YAML syntax error at line 1, column 1"):
        load_tool(p)


# ---- bad input, one line each: <file>: <key.path>: <problem> (valid: ...) [line N] --------------

UR5_YAML = (robots_dir() / "ur5" / "robot.yaml").read_text()
TORCH_YAML = (tools_dir() / "torch22.yaml").read_text()
LINKS = "base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link"
TOP_KEYS = (
    "units, name, description, kinematics, dh, links, joints, controller_rate, home, masses, collision,"
    " disabled_collision_pairs, calibration"
)
SHAPE_KEYS = "(valid: name, type, radius, p0, p1)"
TORCH_BODY = "{name: body, type: capsule, radius: 0.030, p0: [0.0, 0.0, 0.02], p1: [0.0, 0.0, 0.17]}"
FOREARM_TUBE = "{name: tube, type: capsule, radius: 0.046"
HOME = "home: [0.0, -1.74532925199433, 1.047197551196598"
RATE = "controller_rate: 125.0"


def _line_of(text: str, marker: str) -> int:
    """Number of the first non-comment line containing ``marker``."""
    return next(i for i, ln in enumerate(text.splitlines(), 1) if marker in ln.split("#")[0])


def _one_line_error(load, text: str, path: Path, expected: list[str], marker: str | None) -> str:
    path.write_text(text)
    with pytest.raises(RobotModelError) as e:
        load(path)
    msg = str(e.value)
    assert "\n" not in msg and "Traceback" not in msg
    assert msg.startswith(f"{path}: "), msg
    for part in expected:
        assert part in msg, f"{part!r} not in {msg!r}"
    if marker is not None:
        assert msg.endswith(f"[line {_line_of(text, marker)}]"), msg
    return msg


@pytest.mark.parametrize(
    ("old", "new", "expected", "marker"),
    [
        pytest.param(  # unknown top-level key, did you mean, all valid keys
            RATE,
            "controler_rate: 125.0",
            [
                "controler_rate: unknown key 'controler_rate'; did you mean 'controller_rate'?",
                f"(valid: {TOP_KEYS})",
            ],
            "controler_rate:",
            id="top-level-typo",
        ),
        pytest.param(
            "  effort:",
            "  max_speed: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n  effort:",
            [
                "joints.max_speed: unknown key 'max_speed'",
                "(valid: names, lower, upper, velocity, acceleration, jerk, effort)",
            ],
            "max_speed:",
            id="unknown-key-under-joints",
        ),
        pytest.param(
            "  jerk: [",
            "  jrek: [",
            ["joints.jrek: unknown key 'jrek'; did you mean 'jerk'?"],
            "jrek:",
            id="typo-under-joints",
        ),
        pytest.param(
            FOREARM_TUBE,
            "{name: tube, type: capsule, colour: red, radius: 0.046",
            ["collision.forearm_link[1].colour: unknown key 'colour'", SHAPE_KEYS],
            "colour: red",
            id="unknown-key-in-shape",
        ),
        pytest.param(
            FOREARM_TUBE,
            "{name: tube, type: capsule, raduis: 0.046",
            ["collision.forearm_link[1].raduis: unknown key 'raduis'; did you mean 'radius'?", SHAPE_KEYS],
            "raduis:",
            id="typo-in-shape",
        ),
        pytest.param(
            "  wrist_3_link:    #",
            "  wrist_4_link:    #",
            [
                "collision.wrist_4_link: unknown key 'wrist_4_link'; did you mean 'wrist_3_link'?",
                f"(valid: {LINKS})",
            ],
            "wrist_4_link:",
            id="unknown-collision-link",
        ),
        pytest.param(
            RATE,
            "controller_rate: fast",
            ["controller_rate: Input should be a valid number, got 'fast'"],
            "controller_rate:",
            id="string-for-number",
        ),
        pytest.param(
            RATE,
            "controller_rate: '125'",
            ["controller_rate: Input should be a valid number, got '125'"],
            "controller_rate:",
            id="quoted-number",
        ),
        pytest.param(
            "jerk: [200.0,",
            "jerk: [true,",
            ["joints.jerk[0]: Input should be a valid number, got True"],
            "jerk:",
            id="bool-for-number-in-list",
        ),
        pytest.param(
            "dh: {d1: 0.089159,",
            "dh: {d1: yes,",
            ["dh.d1: Input should be a valid number, got True"],
            "dh:",
            id="bool-for-number-dh",
        ),
        pytest.param(
            "home: [0.0,",
            "home: [.nan,",
            ["home[0]: Input should be a finite number, got nan"],
            "home:",
            id="nan",
        ),
        pytest.param(
            RATE,
            "controller_rate: 0",
            ["controller_rate: Input should be greater than 0, got 0"],
            "controller_rate:",
            id="zero-rate",
        ),
        pytest.param(
            "velocity: [3.141592653589793,",
            "velocity: [-3.141592653589793,",
            ["joints.velocity[0]: Input should be greater than 0"],
            "velocity:",
            id="negative-velocity",
        ),
        pytest.param(
            "masses: {base_link: 4.0,",
            "masses: {base_link: 0.0,",
            ["masses.base_link: Input should be greater than 0"],
            "masses:",
            id="zero-mass",
        ),
        pytest.param(
            RATE,
            "",
            ["controller_rate: missing required key 'controller_rate'"],
            None,
            id="missing-top-level-key",
        ),
        pytest.param(
            FOREARM_TUBE,
            "{name: tube, type: capsule",
            ["collision.forearm_link[1].radius: missing required key 'radius'"],
            "{name: tube, type: capsule, p0",
            id="missing-shape-key",
        ),
        pytest.param(
            "{name: base, type: cylinder, radius: 0.077, p0: [0.0, 0.0, 0.0], p1: [0.0, 0.0, 0.089159]}",
            "{name: base, type: cylinder, radius: 0.077, p0: [0.0, 0.0, 0.0]}",
            ["collision.base_link[0].p1: missing required key 'p1' (a cylinder is the segment p0-p1)"],
            "{name: base,",
            id="cylinder-without-p1",
        ),
        pytest.param(
            HOME,
            "home: [-1.74532925199433, 1.047197551196598",
            ["home: List should have at least 6 items after validation, not 5"],
            "home:",
            id="list-too-short",
        ),
        pytest.param(
            "acceleration: [8.0,",
            "acceleration: [8.0, 8.0,",
            ["joints.acceleration: List should have at most 6 items after validation, not 7"],
            "acceleration:",
            id="list-too-long",
        ),
        pytest.param(
            "{name: elbow, type: capsule",
            "{name: elbow, type: cone",
            ["collision.forearm_link[0].type: Input should be 'capsule', 'cylinder' or 'sphere', got 'cone'"],
            "type: cone",
            id="bad-shape-type",
        ),
        pytest.param(
            "masses: {base_link: 4.0,",
            "masses: {base_link: 4.0, hand: 1.0,",
            ["masses.hand: unknown key 'hand'", f"(valid: {LINKS})"],
            "masses:",
            id="unknown-link-in-masses",
        ),
        pytest.param(
            "masses: {base_link: 4.0,",
            "masses: {bse_link: 4.0,",
            ["masses.bse_link: unknown key 'bse_link'; did you mean 'base_link'?", f"(valid: {LINKS})"],
            "masses:",
            id="typo-link-in-masses",
        ),
        pytest.param(
            ", wrist_3_link: 0.1879}",
            "}",
            ["masses.wrist_3_link: missing required key 'wrist_3_link'"],
            "masses:",
            id="link-missing-in-masses",
        ),
        pytest.param(
            RATE,
            "controller_rate: 125.0\ncontroller_rate: 500.0",
            ["controller_rate: duplicate key (first at line 27, again at line 28)"],
            None,
            id="duplicate-top-level-key",
        ),
        pytest.param(
            "  effort:",
            "  jerk: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n  effort:",
            ["joints.jerk: duplicate key (first at line 24, again at line 25)"],
            None,
            id="duplicate-key-under-joints",
        ),
        pytest.param(
            "units: {length: m,",
            "units: {length: mm,",
            ["units.length: must be 'm' (robot and tool files are SI only), got 'mm'"],
            "units:",
            id="non-si-units",
        ),
        pytest.param(
            "units: {length: m,",
            "units: {lenght: m,",
            ["units.lenght: unknown key 'lenght'; did you mean 'length'?", "(valid: length, angle, time)"],
            "units:",
            id="units-typo",
        ),
        pytest.param(
            "names: [shoulder_pan_joint,",
            "names: [pan_joint,",
            [
                "joints.names: must be the 6 joint names in this order, got ['pan_joint',",
                "(valid: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, "
                "wrist_3_joint)",
            ],
            "names:",
            id="joint-names",
        ),
        pytest.param(
            "lower: [-6.283185307179586, -6.283185307179586",
            "lower: [-6.283185307179586, 7.0",
            ["joints.lower[1]: 7.0 > joints.upper[1] (6.283185307179586) for shoulder_lift_joint"],
            "lower:",
            id="lower-above-upper",
        ),
        pytest.param(
            HOME,
            "home: [0.0, -1.74532925199433, 4.0",
            ["home[2]: 4.0 is outside joints.lower/upper [-3.141592653589793, 3.141592653589793] for elbow"],
            "home:",
            id="home-outside-limits",
        ),
        pytest.param(
            "  - [wrist_1_link, wrist_3_link]",
            "  - [wrist_1_link, wrist_1_link]",
            ["disabled_collision_pairs[8]: a pair needs two different links", f"(valid: {LINKS})"],
            "[wrist_1_link, wrist_1_link]",
            id="pair-same-link",
        ),
        pytest.param(
            "  - [wrist_1_link, wrist_3_link]",
            "  - [wrist_1_link, hand]",
            ["disabled_collision_pairs[8][1]: unknown link 'hand'", f"(valid: {LINKS})"],
            "[wrist_1_link, hand]",
            id="pair-unknown-link",
        ),
        pytest.param(
            FOREARM_TUBE,
            "{name: elbow, type: capsule, radius: 0.046",
            ["collision.forearm_link[1].name: duplicate shape name 'elbow' in collision.forearm_link"],
            "radius: 0.046",
            id="duplicate-shape-name",
        ),
        pytest.param(
            FOREARM_TUBE,
            "{name: fore/tube, type: capsule, radius: 0.046",
            ["collision.forearm_link[1].name: must be a name without '/'"],
            "fore/tube",
            id="slash-in-shape-name",
        ),
        pytest.param(
            "p1: [0.0, 0.0, 0.089159]}",
            "p1: [0.0, 0.0, 0.0]}",
            ["collision.base_link[0].p1: a cylinder needs p0 != p1 (use type: sphere for a ball)"],
            "{name: base,",
            id="zero-length-cylinder",
        ),
        pytest.param(
            "a3: -0.39225",
            "a3: 0",
            ["dh.a3: must be non-zero [m]"],
            "dh:",
            id="zero-a3",
        ),
    ],
)
def test_bad_robot_yaml_one_line(tmp_path, old, new, expected, marker):
    assert UR5_YAML.count(old) >= 1, old
    text = UR5_YAML.replace(old, new, 1)
    p = tmp_path / "robot.yaml"
    _one_line_error(read_robot_spec, text, p, expected, marker)
    with pytest.raises(RobotModelError, match=re.escape(str(p))):  # the loader reports the same line
        load_robot(p)


@pytest.mark.parametrize(
    ("old", "new", "expected", "marker"),
    [
        pytest.param(
            "description:",
            "colour: red\ndescription:",
            ["colour: unknown key 'colour'", "(valid: units, name, description, tcp, collision, tip)"],
            "colour:",
            id="unknown-top-level-key",
        ),
        pytest.param(
            "  rpy: [",
            "  rpz: [",
            ["tcp.rpz: unknown key 'rpz'; did you mean 'rpy'?", "(valid: xyz, rpy)"],
            "rpz:",
            id="tcp-typo",
        ),
        pytest.param(
            "{name: body, type: capsule,",
            "{name: body, type: capsule, color: red,",
            ["collision[0].color: unknown key 'color'", SHAPE_KEYS],
            "color: red",
            id="unknown-key-in-shape",
        ),
        pytest.param(
            "  rpy: [0.0, 0.3839724354387525, 0.0]\n",
            "",
            ["tcp.rpy: missing required key 'rpy'"],
            "xyz:",  # the line where the tcp mapping starts
            id="missing-rpy",
        ),
        pytest.param(
            "xyz: [0.05244492, 0.0, 0.29980574]",
            "xyz: [0.05244492, 0.29980574]",
            ["tcp.xyz: List should have at least 3 items after validation, not 2"],
            "xyz:",
            id="xyz-too-short",
        ),
        pytest.param(
            "xyz: [0.05244492, 0.0,",
            "xyz: [0.05244492, false,",
            ["tcp.xyz[1]: Input should be a valid number, got False"],
            "xyz:",
            id="bool-for-number",
        ),
        pytest.param(
            "{name: neck, type: capsule",
            "{name: neck, type: box",
            ["collision[1].type: Input should be 'capsule', 'cylinder' or 'sphere', got 'box'"],
            "type: box",
            id="bad-shape-type",
        ),
        pytest.param(
            "angle: rad",
            "angle: deg",
            ["units.angle: must be 'rad' (robot and tool files are SI only), got 'deg'"],
            "units:",
            id="non-si-angle",
        ),
        pytest.param(
            "name: torch22",
            "name: torch22\nname: torch23",
            ["name: duplicate key (first at line 5, again at line 6)"],
            None,
            id="duplicate-key",
        ),
    ],
)
def test_bad_tool_yaml_one_line(tmp_path, old, new, expected, marker):
    assert TORCH_YAML.count(old) == 1, old
    _one_line_error(load_tool, TORCH_YAML.replace(old, new), tmp_path / "t.yaml", expected, marker)


def test_optional_keys(tmp_path):
    """description and tool collision are optional; a sphere needs no p1 (and must not give another)."""
    p = tmp_path / "t.yaml"
    p.write_text("units: {length: m}\nname: bare\ntcp: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}\n")
    t = load_tool(p)
    assert t.description == "" and t.shapes == () and t.T_tool0_tcp[2, 3] == 0.1
    body_sphere = "{name: body, type: sphere, radius: 0.030, p0: [0.0, 0.0, 0.02]}"
    p.write_text(TORCH_YAML.replace(TORCH_BODY, body_sphere))
    body = load_tool(p).shapes[0]
    assert body.kind == "sphere" and np.array_equal(body.p0, body.p1) and body.length == 0.0
    q = tmp_path / "robot.yaml"
    text = UR5_YAML.replace("description:", "# description:")
    text = text[: text.index("# Link pairs never checked")]
    q.write_text(
        text.replace(
            "{name: elbow, type: capsule, radius: 0.060, p0: [0.0, 0.0, 0.01615], p1: [0.0, 0.0, 0.13585]}",
            "{name: elbow, type: sphere, radius: 0.060, p0: [0.0, 0.0, 0.01615]}",
        )
    )
    spec = read_robot_spec(q)
    assert spec.description == "" and spec.disabled_pairs == ()
    elbow = next(s for s in spec.shapes if s.full_name == "forearm_link/elbow")
    assert elbow.kind == "sphere" and np.array_equal(elbow.p0, elbow.p1)
    _one_line_error(
        load_tool,
        TORCH_YAML.replace("{name: body, type: capsule,", "{name: body, type: sphere,"),
        p,
        ["collision[0].p1: a sphere is centred at p0 and has no p1 (valid: omit p1, or use type: capsule)"],
        "{name: body,",
    )
